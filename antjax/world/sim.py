"""Episodes: random reset (SPEC §1.2–1.3, §6.1), rollout over timesteps, and random policies.

``rollout`` is a ``lax.scan`` of ``observe → policy → step``; everything is a pure function of
(params, key), so it jits and vmaps over scenarios and over a population of controllers.
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from antjax.draws import threefry2x32, threefry_key
from antjax.world.metrics import episode_metrics
from antjax.world.scenarios import episode_keys
from antjax.world.sensors import observe
from antjax.world.state import NO_DROPPER, NO_LOAD, WorldParams, WorldState, pack_cells
from antjax.world.step import step

Policy = Callable[[jax.Array, jax.Array], jax.Array]  # (obs bool[N, 41], key) -> bool[N, K]


def _interior(params: WorldParams):
    """bool[H, W]: cells that are neither on the perimeter ring nor in the dumping area."""
    h, w = params.height, params.width
    ring = jnp.zeros((h, w), bool).at[1:h - 1, 1:w - 1].set(True)
    return ring & ~params.in_dump


def _block_ok(cells_ok):
    """bool[H, W]: north-west cells whose whole 2 × 2 block lies on ``cells_ok`` cells."""
    ok = cells_ok & jnp.roll(cells_ok, -1, 0) & jnp.roll(cells_ok, -1, 1)
    ok = ok & jnp.roll(jnp.roll(cells_ok, -1, 0), -1, 1)
    return ok.at[-1, :].set(False).at[:, -1].set(False)


@jax.jit  # one trace per world shape for every program that starts episodes
def reset(params: WorldParams, key) -> WorldState:
    """A random initial state: robots first, uniformly one by one, then the resources."""
    h, w, n = params.height, params.width, params.n_robots
    k_pos, k_head, k_res = jax.random.split(key, 3)
    spawn = _block_ok(_interior(params)).reshape(-1)
    ys, xs = jnp.divmod(jnp.arange(h * w), w)

    def place(i, carry):
        pos, free = carry
        cell = jax.random.categorical(jax.random.fold_in(k_pos, i), jnp.where(free, 0.0, -jnp.inf))
        x, y = xs[cell], ys[cell]
        pos = pos.at[i].set(jnp.stack([x, y]))
        near = (jnp.abs(xs - x) <= 1) & (jnp.abs(ys - y) <= 1)
        return pos, free & ~near

    pos, _ = jax.lax.fori_loop(0, n, place, (jnp.zeros((n, 2), jnp.int32), spawn))
    under = jnp.zeros((h, w), bool)
    for dy in (0, 1):
        for dx in (0, 1):
            under = under.at[pos[:, 1] + dy, pos[:, 0] + dx].set(True)
    allowed = (_interior(params) & ~under).reshape(-1)
    scores = jnp.where(allowed, jax.random.uniform(k_res, (h * w,)), -1.0)
    _, cells = jax.lax.top_k(scores, params.n_resources)
    resources = jnp.zeros(h * w, jnp.int32).at[cells].set(1).reshape(h, w)
    zero = jnp.zeros((), jnp.int32)
    return WorldState(
        cells=pack_cells(resources, NO_DROPPER), pos=pos,
        heading=jax.random.randint(k_head, (n,), 0, 4, jnp.int32),
        carried=jnp.zeros(n, jnp.int32), load_from=jnp.full(n, NO_LOAD, jnp.int32),
        relay_load=jnp.zeros(n, jnp.int32), memory=jnp.zeros((n, 4), bool), t=zero,
        total_units=jnp.asarray(params.n_resources, jnp.int32), handoffs=zero, delivered=zero,
        removed=zero, attempted=zero, blocked=zero, relayed=zero)


def step_keys(key, timesteps: int):
    """Per-timestep (policy key, robot-order key), each a key array [T], from a run key.

    Equal to ``jax.vmap(jax.random.split)(jax.random.split(key, T))``, computed with one
    fused Threefry hash per split for the default PRNG.
    """
    fast = threefry_key(key)
    if fast is None:
        parts = jax.vmap(jax.random.split)(jax.random.split(key, timesteps))
        return parts[:, 0], parts[:, 1]
    data, wrap = fast
    t = jnp.arange(timesteps, dtype=jnp.uint32)
    zero = jnp.zeros_like(t)
    a1, a2 = threefry2x32(data[0], data[1], zero, t)  # split(key, T)
    halves = [threefry2x32(a1, a2, zero, zero + np.uint32(j)) for j in range(2)]  # split(k)
    return tuple(wrap(jnp.stack(h, axis=-1)) for h in halves)


def rollout_from(params: WorldParams, state: WorldState, policy: Policy, key,
                 behaviour_order=None, trajectory: bool = False, unroll: int | None = None):
    """Run ``params.timesteps`` steps from ``state``.

    Returns (final state, episode metrics dict, trajectory) where the trajectory is a
    ``WorldState`` with a leading time axis [T + 1] (initial state first) when requested,
    else None. The keys of every step come from ``step_keys(key, T)``. ``unroll``: robots
    per unrolled iteration of the step's robot loop (``step.robot_unroll``; never changes bits).
    """
    def body(s, keys):
        k_policy, k_order = keys
        bits = policy(observe(params, s), k_policy)
        s = step(params, s, bits, key=k_order, behaviour_order=behaviour_order, unroll=unroll)
        return s, (s if trajectory else None)

    final, states = jax.lax.scan(body, state, step_keys(key, params.timesteps))
    if trajectory:
        states = jax.tree_util.tree_map(
            lambda first, rest: jnp.concatenate([first[None], rest]), state, states)
    return final, episode_metrics(params, final), states


@jax.jit  # one trace per world shape and scenario count for every evaluator
def scenario_streams(params: WorldParams, keys):
    """What ``rollout`` derives from scenario keys [S]: start states [S], and per-step policy
    and robot-order keys, each [S, T] — for evaluators that run the time loop elsewhere (the
    population evaluator, the native engine)."""
    k_reset, k_run = jax.vmap(episode_keys)(keys)
    start = jax.vmap(lambda k: reset(params, k))(k_reset)
    policy_keys, order_keys = jax.vmap(lambda k: step_keys(k, params.timesteps))(k_run)
    return start, policy_keys, order_keys


def rollout(params: WorldParams, policy: Policy, key, behaviour_order=None,
            trajectory: bool = False, unroll: int | None = None):
    """A whole episode of one scenario: ``reset`` from the key, then ``rollout_from``."""
    k_reset, k_run = episode_keys(key)
    return rollout_from(params, reset(params, k_reset), policy, k_run, behaviour_order,
                        trajectory, unroll)


def policy_words(key, n: int):
    """uint32[N]: one random word per robot from a step's policy key — what the random
    policy (p = ½) and the greedy controller (``scripted``) draw each step, and what the
    native engine is given to replay them."""
    return jax.random.bits(key, (n,), jnp.uint32)


def random_policy(n_behaviours: int, p: float = 0.5) -> Policy:
    """Each behaviour of each robot triggered independently with probability ``p``.

    For p = ½ the bits of one random 32-bit word per robot are used (K ≤ 32), which is an
    order of magnitude cheaper than one uniform draw per behaviour.
    """
    def policy(obs, key):
        n = obs.shape[0]
        if p == 0.5 and n_behaviours <= 32:
            words = policy_words(key, n)
            return (words[:, None] >> jnp.arange(n_behaviours, dtype=jnp.uint32)) & 1 == 1
        return jax.random.bernoulli(key, p, (n, n_behaviours))
    return policy
