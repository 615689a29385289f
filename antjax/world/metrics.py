"""Episode metrics of SPEC §1.7 / §6.6, computed from a state's counters."""

from __future__ import annotations

import jax.numpy as jnp

from antjax.encoding import COUNTERS, COUNTS  # noqa: F401  (COUNTS: what episode_counts returns)
from antjax.world.state import WorldParams, WorldState


def episode_counts(params: WorldParams, state: WorldState) -> dict:
    """The integer totals of an episode (``COUNTS``, each int32[]): units on the floor of the
    dumping area (rings included), units in the world, and the state's counters."""
    inside = jnp.sum(jnp.where(params.in_dump, state.resources, 0))
    return {"inside": inside, "total_units": state.total_units,
            **{name: getattr(state, name) for name in COUNTERS}}


def metrics_from_counts(c: dict) -> dict:
    """Fitness, hand-offs (any), brigade ratio, antagonism (units removed), blocked ratio,
    relayed deliveries and their share of all deliveries (issue 13, docs/decisions.md) from
    the integer totals of ``episode_counts`` (any engine: the floats are computed here only)."""
    as_f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
    return {
        "fitness": c["inside"] / jnp.maximum(c["total_units"], 1).astype(jnp.float32),
        "handoffs": c["handoffs"],
        "delivered": c["delivered"],
        "removed": c["removed"],
        "brigade_ratio": as_f(c["handoffs"]) / jnp.maximum(c["delivered"], 1),
        "blocked_ratio": as_f(c["blocked"]) / jnp.maximum(c["attempted"], 1),
        "attempted": c["attempted"],
        "blocked": c["blocked"],
        "relayed": c["relayed"],
        "relay_share": as_f(c["relayed"]) / jnp.maximum(c["delivered"], 1),
    }


def fitness(params: WorldParams, state: WorldState):
    """float32[]: units on the floor of the dumping area (rings included) / units in the world."""
    return episode_metrics(params, state)["fitness"]


def episode_metrics(params: WorldParams, state: WorldState) -> dict:
    """The metrics of ``metrics_from_counts`` for a final state."""
    return metrics_from_counts(episode_counts(params, state))
