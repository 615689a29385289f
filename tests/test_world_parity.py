"""The JAX simulator against the NumPy reference, cell by cell, at every step.

216 random episodes: 1, 4 and 16 robots; capacity 1 and 3; basis behaviours (static execution
order) and behaviour primitives (a random evolved order per episode); partitions 1, 4, 16;
beacon on and off. Initial states come from the JAX ``reset`` (two of every three given busy
loads and floors by ``relay_starts.busy_starts``, so that the relay tracking is exercised);
behaviour bits and robot orders are drawn here and fed to both implementations. Invariants
(units conserved, robots inside the grid and never overlapping, relays consistent) are checked
on every state too.
"""

from __future__ import annotations

import itertools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from invariants import assert_rollout_invariants
from relay_starts import busy_starts

from antjax.config import WorldConfig
from antjax.reference import world as ref
from antjax.world.sensors import observe
from antjax.world.sim import reset
from antjax.world.state import WorldParams, state_dict
from antjax.world.step import step

STEPS = 40
# partitions, beacon_on, beacon_range, relays, relay_ring: each partition count with the beacon
# on everywhere, and with it off or seen only within 6 cells; with the beacon off and one
# partition, pickups from relay offers forbidden (issue 26's ablation); once offers counted
# from the ring next to the dump
LAYOUTS = [(1, True, 0.0, True, 2), (1, False, 0.0, False, 2), (4, True, 0.0, True, 2),
           (4, True, 6.0, True, 2), (16, True, 0.0, True, 2), (16, True, 6.0, True, 1),
           (16, False, 0.0, True, 2)]
SEEDS = 3
BUSY_SEEDS = 2  # of the SEEDS per layout start from busy_starts
# Per-behaviour trigger probabilities: busy enough for pickups, dumps and hand-offs.
P_TRIGGER = np.array([0.35, 0.7, 0.3, 0.3] + [0.3] * 8 + [0.3] * 8)


def _episode_inputs(rng, n_robots, k, primitives):
    bits = rng.random((STEPS, n_robots, k)) < P_TRIGGER[:k]
    orders = np.stack([rng.permutation(n_robots) for _ in range(STEPS)]).astype(np.int32)
    behaviour_order = rng.permutation(k).astype(np.int32) if primitives else None
    return bits, orders, behaviour_order


def _jax_episode(params, s0, bits, orders, behaviour_order):
    """Initial state, then the states and observations of every step (leading axis T + 1)."""
    def body(s, x):
        s = step(params, s, x[0], order=x[1], behaviour_order=behaviour_order)
        return s, s

    _, states = jax.lax.scan(body, s0, (bits, orders))
    traj = jax.tree_util.tree_map(lambda a, b: jnp.concatenate([a[None], b]), s0, states)
    return traj, jax.vmap(lambda s: observe(params, s))(traj)


# Three of the four 16-robot cases (about 9 s each) run with `-m slow`; 16 robots stay covered
# by the capacity-1 basis case in the default run.
PARITY_CASES = [pytest.param(*case, marks=[pytest.mark.slow]
                             if case[0] == 16 and case != (16, 1, "basis") else [])
                for case in itertools.product([1, 4, 16], [1, 3], ["basis", "primitives"])]


@pytest.mark.parametrize("n_robots, capacity, behaviours", PARITY_CASES)
def test_jax_matches_reference_every_step(n_robots, capacity, behaviours):
    rng = np.random.default_rng([n_robots, capacity, len(behaviours)])
    base = WorldConfig(n_robots=n_robots, capacity=capacity, behaviours=behaviours,
                       n_resources=60)
    k, primitives = base.n_behaviours, behaviours == "primitives"
    episodes = [(WorldConfig(**{**base.__dict__, "partitions": p, "beacon_on": b,
                                "beacon_range": r, "relays": relays, "relay_ring": ring}),
                 seed)
                for (p, b, r, relays, ring), seed in itertools.product(LAYOUTS, range(SEEDS))]
    inputs = [_episode_inputs(rng, n_robots, k, primitives) for _ in episodes]
    stacked = [WorldParams.from_config(c) for c, _ in episodes]
    params = jax.tree_util.tree_map(lambda *a: jnp.stack(a), *stacked)
    keys = jax.random.split(jax.random.key(n_robots * 10 + capacity), len(episodes))
    start = jax.jit(jax.vmap(reset))(params, keys)
    busy = busy_starts(start, capacity, rng)
    pick = np.array([seed < BUSY_SEEDS for _, seed in episodes])
    start = jax.tree_util.tree_map(lambda b, s: np.where(
        pick.reshape((-1,) + (1,) * (np.ndim(s) - 1)), b, s), busy, start)
    bits = jnp.asarray(np.stack([i[0] for i in inputs]))
    orders = jnp.asarray(np.stack([i[1] for i in inputs]))
    run = jax.jit(jax.vmap(_jax_episode, in_axes=(0, 0, 0, 0, 0 if primitives else None)))
    border = jnp.asarray(np.stack([i[2] for i in inputs])) if primitives else None
    traj, obs = run(params, start, bits, orders, border)
    traj, obs = state_dict(traj), np.asarray(obs)

    handoffs = delivered = relayed = 0
    for e, (cfg, _) in enumerate(episodes):
        world = ref.world_from_config(cfg)
        jax_traj = {name: v[e] for name, v in traj.items()}
        assert_rollout_invariants(jax_traj, width=cfg.width, height=cfg.height,
                                  capacity=cfg.capacity)  # busy starts add carried units
        assert (jax_traj["total_units"] == cfg.n_resources + jax_traj["carried"][0].sum()).all()
        at = lambda t: {name: v[t] for name, v in jax_traj.items()}  # noqa: B023, E731
        state = ref.make_state(**{f: at(0)[f] for f in
                                  ("resources", "pos", "heading", "carried", "memory",
                                   "last_dropper", "offered", "load_from", "relay_load")})
        order = inputs[e][2] if primitives else np.arange(k)
        for t in range(STEPS):
            np.testing.assert_array_equal(obs[e, t], ref.observe(world, state),
                                          err_msg=f"observation, episode {e}, step {t}")
            state = ref.step(world, state, inputs[e][0][t], inputs[e][1][t], order)
            expected = at(t + 1)
            for name, value in state.items():
                np.testing.assert_array_equal(
                    expected[name], value, err_msg=f"{name}, episode {e}, after step {t}")
        handoffs += state["handoffs"]
        delivered += state["delivered"]
        relayed += state["relayed"]
    # The episodes must exercise the interesting paths, not only wander about.
    offers = (traj["offered"][:, 1:] & ~traj["offered"][:, :-1]).sum()
    assert delivered > 0 and offers > 0
    if n_robots > 1:
        assert handoffs > 0 and relayed > 0


LAYOUT_CASES = [(20, 20, (7, 7), 6, p) for p in (1, 4, 16)] + [
    (17, 23, (3, 9), 4, 4), (23, 17, (12, 2), 8, 16), (9, 11, (1, 5), 4, 16),
    (32, 20, (2, 1), 6, 4)]


@pytest.mark.parametrize("width, height, origin, size, partitions", LAYOUT_CASES)
def test_floor_layout_matches_reference_painter(width, height, origin, size, partitions):
    """Two painters (reference cell by cell, JAX side with array slices) agree, and the
    simulator's params carry that layout and the same distances to the dumping area."""
    from antjax.world import layout

    cfg = WorldConfig(width=width, height=height, dump_origin=origin, dump_size=size,
                      partitions=partitions, n_robots=1, n_resources=0)
    world = ref.world_from_config(cfg)
    np.testing.assert_array_equal(
        layout.paint_colours(width, height, origin, size, partitions), world["colour"])
    np.testing.assert_array_equal(layout.dump_mask(width, height, origin, size),
                                  world["in_dump"])
    params = WorldParams.from_config(cfg)
    np.testing.assert_array_equal(np.asarray(params.colour), world["colour"])
    ys, xs = np.mgrid[0:height, 0:width]
    np.testing.assert_array_equal(np.asarray(params.dump_distance_xy(xs, ys)),
                                  world["dump_distance"])
    cols, rows = layout.partition_lines(width, height, partitions)
    assert (cols, rows) == (ref.line_positions(width, partitions),
                            ref.line_positions(height, partitions))


def test_reference_painter_hand_worked():
    """SPEC §1.1 / §6.1 on a 12 × 12 grid, dumping area 4 × 4 at (1, 1), 4 partitions: the
    lines at column and row 6 run inside the perimeter, cross, and the dump covers them."""
    rows = ["OOOOOOOOOOOO",
            "OBBBBFBFFFFO",
            "OBRRBFBFFFFO",
            "OBRRBFBFFFFO",
            "OBBBBFBFFFFO",
            "OFFFFFBFFFFO",
            "OBBBBBBBBBBO",
            "OFFFFFBFFFFO",
            "OFFFFFBFFFFO",
            "OFFFFFBFFFFO",
            "OFFFFFBFFFFO",
            "OOOOOOOOOOOO"]
    code = {"F": ref.FLOOR, "B": ref.BLUE, "R": ref.RED, "O": ref.ORANGE}
    want = np.array([[code[c] for c in row] for row in rows], np.int8)
    np.testing.assert_array_equal(ref.paint_floor(12, 12, (1, 1), 4, 4), want)
    # A 6 × 6 dumping area has a FLOOR interior (ring index ≥ 2).
    dump = ref.paint_floor(20, 20, (7, 7), 6, 1)[7:13, 7:13]
    b, r, f = ref.BLUE, ref.RED, ref.FLOOR
    assert dump[0].tolist() == [b] * 6 and dump[1].tolist() == [b, r, r, r, r, b]
    assert dump[2].tolist() == [b, r, f, f, r, b]
