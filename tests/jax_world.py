"""Adapter: the JAX simulator behind the reference's dict interface (see tests/conftest.py).

Converts the reference's world and state dicts to ``WorldParams`` / ``WorldState``, runs the
jitted JAX functions, and converts back, so the same hand-worked tests and parity checks run
against both implementations.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from antjax.reference.world import COUNTERS
from antjax.world import sensors as jax_sensors
from antjax.world.state import WorldParams, WorldState, state_dict, state_from_arrays
from antjax.world.step import step as jax_step

LP_NAMES = ("L", "C", "R")


def params_from_world(world: dict, n_robots: int, n_resources: int = 0,
                      timesteps: int = 1) -> WorldParams:
    """``WorldParams`` equal to a reference world dict (dumping area from its mask)."""
    ys, xs = np.nonzero(world["in_dump"])
    return WorldParams(
        width=world["width"], height=world["height"], n_robots=n_robots,
        n_resources=n_resources, capacity=world["capacity"],
        n_behaviours=world["n_behaviours"], sonar_range=world["sonar_range"],
        timesteps=timesteps, colour=jnp.asarray(world["colour"], jnp.int8),
        dump_box=jnp.asarray([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], jnp.int32),
        beacon=jnp.asarray(world["beacon"], jnp.int32),
        beacon_on=jnp.asarray(world["beacon_on"]),
        handoffs_on=jnp.asarray(world["handoffs_on"]),
        relays_on=jnp.asarray(world["relays_on"]),
        relay_ring=jnp.asarray(world["relay_ring"], jnp.int32),
        fov_half=jnp.asarray(world["fov"] / 2, jnp.float32),
        center_half=jnp.asarray(world["center_halfwidth"], jnp.float32),
        beacon_reach2=jnp.asarray(world["beacon_reach2"], jnp.int32))


def jax_state(state: dict) -> WorldState:
    """A reference state dict as a ``WorldState`` (counters and t carried over)."""
    s = state_from_arrays(state["resources"], state["pos"], state["heading"], state["carried"],
                          state["memory"], state["last_dropper"], state["offered"],
                          state["load_from"], state["relay_load"])
    scalars = {name: jnp.asarray(state[name], jnp.int32)
               for name in (*COUNTERS, "t", "total_units")}
    return dataclasses.replace(s, **scalars)


def ref_state(state: WorldState) -> dict:
    """A ``WorldState`` as a reference state dict (ints for scalars)."""
    out = state_dict(state)
    return {k: (int(v) if np.ndim(v) == 0 else v) for k, v in out.items()}


_step = jax.jit(jax_step)
_observe = jax.jit(jax_sensors.observe)


def _readings(params, state):
    v, c = jax_sensors.vision(params, state)
    lp, ld = jax_sensors.light(params, state)
    return v, c, jax_sensors.sonar(params, state), lp, ld


_readings_jit = jax.jit(_readings)


class JaxWorld:
    """The JAX simulator with the reference's ``observe`` / ``sensors`` / ``step`` signatures."""

    @staticmethod
    def observe(world, state):
        s = jax_state(state)
        return np.asarray(_observe(params_from_world(world, s.n_robots), s)).astype(np.uint8)

    @staticmethod
    def sensors(world, state):
        s = jax_state(state)
        params = params_from_world(world, s.n_robots)
        v, c, sonar, lp, ld = map(np.asarray, _readings_jit(params, s))
        return [{"V": [int(b) for b in v[i]], "C": [int(b) for b in c[i]],
                 "S": [int(b) for b in sonar[i]], "LP": LP_NAMES[int(lp[i])], "LD": int(ld[i]),
                 "M": [int(b) for b in state["memory"][i]]} for i in range(s.n_robots)]

    @staticmethod
    def step(world, state, bits, robot_order, behaviour_order):
        s = jax_state(state)
        params = params_from_world(world, s.n_robots)
        order = jnp.asarray(np.asarray(robot_order), jnp.int32)
        behaviour_order = jnp.asarray(np.asarray(behaviour_order), jnp.int32)
        out = _step(params, s, jnp.asarray(np.asarray(bits), bool), order=order,
                    behaviour_order=behaviour_order)
        return ref_state(out)
