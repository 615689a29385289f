"""Adapter: the native engine's world behind the reference's dict interface (tests/conftest.py).

``step`` is a one-step episode of the native kernels with the given behaviour bits and robot
order; ``observe`` reads the kernels' input masks; ``sensors`` decodes those bits into the
reference's readings, so the hand-worked sensor tests check the native bits one by one.
"""

from __future__ import annotations

import jax
import numpy as np
from jax_world import LP_NAMES, jax_state, params_from_world, ref_state

from antjax.config import WorldConfig
from antjax.engine import native
from antjax.engine.kernels import driver
from antjax.world.sensors import INPUT, N_COLOURS, N_VIEW
from antjax.world.sim import reset
from antjax.world.state import WorldParams, WorldState


def _batched(state: WorldState) -> WorldState:
    return jax.tree_util.tree_map(lambda a: np.asarray(a)[None], state)


class NativeWorld:
    """The native world with the reference's ``observe`` / ``sensors`` / ``step`` signatures."""

    @staticmethod
    def observe(world, state):
        s = jax_state(state)
        return native.observe_host(params_from_world(world, s.n_robots), s)

    @staticmethod
    def sensors(world, state):
        bits = NativeWorld.observe(world, state)
        one = lambda row: int(np.argmax(row))  # noqa: E731
        ints = lambda row: [int(b) for b in row]  # noqa: E731
        colours = lambda c: c.reshape(N_VIEW, N_COLOURS)  # noqa: E731
        return [{"V": ints(o[INPUT.V]), "C": [one(cell) for cell in colours(o[INPUT.C])],
                 "S": ints(o[INPUT.S]), "LP": LP_NAMES[one(o[INPUT.LP])], "LD": one(o[INPUT.LD]),
                 "M": ints(o[INPUT.M])} for o in bits]

    @staticmethod
    def step(world, state, bits, robot_order, behaviour_order):
        s = jax_state(state)
        params = params_from_world(world, s.n_robots)
        final = native.rollout_given(params, _batched(s), np.asarray(bits, bool)[None, None],
                                     np.asarray(robot_order)[None, None],
                                     np.asarray(behaviour_order))
        return ref_state(jax.tree_util.tree_map(lambda a: a[0], final))


def probe_call() -> None:
    """``native.run_host`` on one start state of a 2-step world (the start-up probe's call):
    the cheapest real call of the kernels."""
    params = WorldParams.from_config(WorldConfig(timesteps=2))
    start = np.asarray(native.world_buffer(params, reset(params, jax.random.key(0))))[None]
    native.run_host(driver.GIVEN, native.EMPTY, *native._world_arrays(params), start,
                    np.zeros((1, 2, 4), np.int32), np.arange(12)[None],
                    given=np.zeros((1, 2, 4), np.uint32))
