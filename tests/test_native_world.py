"""The native engine's world and control steps against the JAX engine's, bit for bit.

The hand-worked world tests of tests/test_reference_world.py run against the native world too
(``native`` in tests/conftest.py). Here: random episodes with explicit behaviour bits and robot
orders (busy enough for dumps, pickups and hand-offs; most from ``relay_starts.busy_starts``,
for relays) must end in the same states as JAX's ``step``, and random-policy episodes keep
relayed ≤ hand-offs and ≤ delivered; the native ANT / FC / PC control steps must give JAX's
bits for random genomes on random inputs, including genomes built so that exact ties are
everywhere (SPEC §6.8); and the hand-worked net inputs exactly at a threshold
(tests/tissue_cases.py) must come out as worked."""

from __future__ import annotations

import itertools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from invariants import assert_rollout_invariants
from relay_starts import busy_starts
from test_tissue import FIRE, ON, build
from tissue_cases import AT_THRESHOLD, COUNTS, OTHER_BITS, WEIGHT, WINDOW_BITS

from antjax.config import N_INPUTS, FixedConfig, TissueConfig, WorldConfig
from antjax.controllers.ant import ANTController
from antjax.controllers.fixed import FCController
from antjax.engine import native
from antjax.tissue.genome import DECISION, MOTOR
from antjax.world.sim import reset
from antjax.world.state import WorldParams, state_dict
from antjax.world.step import step

STEPS = 40
EPISODES = 24  # per configuration
BUSY = 20  # of them start from busy_starts
P_TRIGGER = np.array([0.35, 0.7, 0.3, 0.3] + [0.3] * 16)


def _jax_final(params, start, bits, orders, behaviour_order):
    def body(s, x):
        return step(params, s, x[0], order=x[1], behaviour_order=behaviour_order), None

    return jax.lax.scan(body, start, (bits, orders))[0]


DEFAULT_CASES = {(1, 3, "primitives"), (4, 1, "basis"), (4, 3, "primitives"), (16, 1, "basis")}
WORLD_CASES = [pytest.param(*case, marks=[] if case in DEFAULT_CASES else [pytest.mark.slow])
               for case in itertools.product([1, 4, 16], [1, 3], ["basis", "primitives"])]


# Four of the twelve cases run by default (each compiles a JAX rollout); all with -m slow.
@pytest.mark.parametrize("n_robots, capacity, behaviours", WORLD_CASES)
def test_native_world_matches_jax(n_robots, capacity, behaviours):
    rng = np.random.default_rng([n_robots, capacity, len(behaviours)])
    cfg = WorldConfig(n_robots=n_robots, capacity=capacity, behaviours=behaviours,
                      n_resources=60, partitions=int(rng.choice([1, 4, 16])),
                      beacon_on=bool(rng.random() < 0.5))
    params = WorldParams.from_config(cfg)
    k = cfg.n_behaviours
    bits = rng.random((EPISODES, STEPS, n_robots, k)) < P_TRIGGER[:k]
    orders = np.stack([[rng.permutation(n_robots) for _ in range(STEPS)]
                       for _ in range(EPISODES)]).astype(np.int32)
    order = rng.permutation(k).astype(np.int32) if behaviours == "primitives" else None
    keys = jax.random.split(jax.random.key(n_robots * 10 + capacity), EPISODES)
    start = jax.vmap(lambda key: reset(params, key))(keys)
    busy = busy_starts(jax.tree_util.tree_map(lambda a: a[:BUSY], start), capacity, rng)
    start = jax.tree_util.tree_map(lambda b, a: jnp.concatenate([b, a[BUSY:]]), busy, start)
    expected = jax.jit(jax.vmap(_jax_final, in_axes=(None, 0, 0, 0, None)))(
        params, start, jnp.asarray(bits), jnp.asarray(orders), order)
    got = native.rollout_given(params, start, bits, orders, order)
    want, have = state_dict(expected), state_dict(got)
    for name in want:
        np.testing.assert_array_equal(have[name], want[name], err_msg=name)
    assert want["delivered"].sum() > 0 and want["offered"].any()
    assert n_robots == 1 or (want["handoffs"].sum() > 0 and want["relayed"].sum() > 0)


@pytest.mark.parametrize("capacity", [1, 3])
def test_random_policy_relays_are_handoffs_and_deliveries(capacity):
    """Over whole random-policy episodes (every behaviour bit ½, 16 robots, 300 steps) from
    ``reset``: relayed ≤ hand-offs and ≤ delivered and the other invariants, on the native
    world (checked against JAX above); some units are relayed, so the check is not empty."""
    cfg = WorldConfig(n_robots=16, capacity=capacity, behaviours="primitives")
    params = WorldParams.from_config(cfg)
    rng = np.random.default_rng(capacity)
    episodes, n, t = 32, cfg.n_robots, cfg.timesteps
    bits = rng.integers(0, 1 << cfg.n_behaviours, (episodes, t, n), dtype=np.uint32)
    orders = np.argsort(rng.random((episodes, t, n)), axis=-1).astype(np.int32)
    start = jax.vmap(lambda key: reset(params, key))(jax.random.split(jax.random.key(9),
                                                                      episodes))
    final = state_dict(native.rollout_given(params, start, bits, orders))
    assert_rollout_invariants(final, width=cfg.width, height=cfg.height,
                              n_resources=cfg.n_resources, capacity=capacity)
    assert final["relayed"].sum() > 0
    assert (final["relayed"] < final["handoffs"]).mean() > 0.9  # churn far exceeds relays


def _random_masks(rng, n: int) -> np.ndarray:
    """uint64[n] random input masks with SPEC §6.4's structure (one-hot C, LP, LD; bias)."""
    bit = lambda i: np.uint64(1) << np.uint64(i)  # noqa: E731
    out = np.zeros(n, np.uint64)
    for m in range(n):
        v = bit(40)
        for i in np.flatnonzero(rng.random(4) < 0.3):
            v |= bit(i)
        for c in range(4):
            v |= bit(4 + 4 * c + rng.integers(4))
        for i in np.flatnonzero(rng.random(2) < 0.3):
            v |= bit(20 + i)
        v |= bit(22 + rng.integers(3)) | bit(25 + rng.integers(11))
        for i in np.flatnonzero(rng.random(4) < 0.5):
            v |= bit(36 + i)
        out[m] = v
    return out


def _bits_of(masks: np.ndarray) -> np.ndarray:
    return ((masks[..., None] >> np.arange(41, dtype=np.uint64)) & np.uint64(1)).astype(bool)


def _coarse(genome, step: float):
    """An ANT genome with every float gene on the coarse grid ``step`` (a multiple of 1/128):
    many net inputs then equal thresholds exactly, and many concentrations tie."""
    q = lambda x: jnp.round(x / step) * step  # noqa: E731
    return genome.replace(theta=q(genome.theta), w=q(genome.w), u=q(genome.u),
                          conc=jnp.maximum(q(genome.conc), step))


CONTROLLERS = {
    "ant": lambda: ANTController(TissueConfig(), 12),
    "ant-primitives": lambda: ANTController(TissueConfig(), 20, evolve_order=True),
    "ant-ties": lambda: ANTController(TissueConfig(max_decision=16), 12),
    "fc": lambda: FCController(FixedConfig(), 12),
    "pc": lambda: FCController(FixedConfig(), 12, partial=True),
}


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_native_control_step_matches_jax(name):
    controller = CONTROLLERS[name]()
    rng = np.random.default_rng(len(name))
    population = jax.jit(jax.vmap(controller.init))(jax.random.split(jax.random.key(7), 24))
    if name == "ant-ties":
        population = _coarse(population, 0.25)
    masks = np.stack([_random_masks(rng, 64) for _ in range(24)])  # [P, M]
    phenotypes = jax.jit(jax.vmap(controller.develop))(population)
    want = jax.jit(jax.vmap(controller.act))(phenotypes, jnp.asarray(_bits_of(masks)))
    got = native.control_bits_host(controller, phenotypes, masks)
    np.testing.assert_array_equal(_bits_of(got)[..., :controller.n_behaviours],
                                  np.asarray(want))
    assert 0.05 < np.asarray(want).mean() < 0.95  # neither silent nor saturated


def _native_bits(genome, inputs) -> int:
    """The native control step's behaviour mask for one hand-built ANT genome."""
    controller = ANTController(TissueConfig(), 12)
    ph = jax.tree_util.tree_map(lambda a: a[None], controller.develop(genome))
    mask = np.bitwise_or.reduce(np.uint64(1) << np.flatnonzero(inputs).astype(np.uint64))
    return int(native.control_bits_host(controller, ph, np.array([[mask]], np.uint64))[0, 0])


@pytest.mark.parametrize("n", COUNTS)
@pytest.mark.parametrize("fn,theta,want", AT_THRESHOLD)
def test_native_net_inputs_exactly_at_threshold(fn, theta, want, n):
    """The hand-worked threshold cases of tests/tissue_cases.py (x = −0.75 exactly, SPEC §6.8)
    in the native control step: a decision neuron whose net input is on its threshold drives a
    motor output neuron that always fires when active (bit 0 = the decision), and a motor
    output neuron with its window net input on its threshold (bit 1 = its output)."""
    decision = np.zeros(N_INPUTS, bool)
    decision[list(OTHER_BITS[-n:])] = True
    g = build({(6, 6, 1): dict(kind=DECISION, fn=fn, theta=theta, radius=1,
                               u=np.full(N_INPUTS, WEIGHT, np.float32)),
               (6, 6, 0): dict(ON, tag=0)})
    assert _native_bits(g, decision) & 1 == want
    window = np.zeros(N_INPUTS, bool)
    window[[40, *WINDOW_BITS[:n]]] = True
    g = build({(1, 1, 1): dict(FIRE, radius=1),
               (1, 1, 0): dict(kind=MOTOR, fn=fn, theta=theta, tag=1,
                               w=np.full(9, WEIGHT, np.float32))})
    assert _native_bits(g, window) >> 1 & 1 == want
