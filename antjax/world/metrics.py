"""Episode metrics of SPEC §1.7 / §6.6, computed from a state's counters."""

from __future__ import annotations

import jax.numpy as jnp

from antjax.world.state import WorldParams, WorldState


def fitness(params: WorldParams, state: WorldState):
    """float32[]: units on the floor of the dumping area (rings included) / units in the world."""
    inside = jnp.sum(jnp.where(params.in_dump, state.resources, 0))
    return inside / jnp.maximum(state.total_units, 1).astype(jnp.float32)


def episode_metrics(params: WorldParams, state: WorldState) -> dict:
    """Fitness, hand-offs, brigade ratio, antagonism (units removed), blocked ratio."""
    as_f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
    return {
        "fitness": fitness(params, state),
        "handoffs": state.handoffs,
        "delivered": state.delivered,
        "removed": state.removed,
        "brigade_ratio": as_f(state.handoffs) / jnp.maximum(state.delivered, 1),
        "blocked_ratio": as_f(state.blocked) / jnp.maximum(state.attempted, 1),
        "attempted": state.attempted,
        "blocked": state.blocked,
    }
