"""Hand-off events located from a trajectory (Fig. 6), on hand-worked steps."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from antjax.config import WorldConfig
from antjax.world.behaviours import DUMP, NAMES
from antjax.world.events import handoff_events
from antjax.world.state import WorldParams, state_from_arrays
from antjax.world.step import step

FORWARD = NAMES.index("move_forward")
N, E, S, W = 0, 1, 2, 3
PARAMS = WorldParams.from_config(WorldConfig(n_robots=2, n_resources=0))


def bits(*triggered):
    out = np.zeros((len(triggered), PARAMS.n_behaviours), bool)
    for i, ks in enumerate(triggered):
        out[i, list(ks)] = True
    return out


def trajectory(state, *steps):
    """Stack the initial state and the state after each (bits, robot order) step."""
    states = [state]
    for b, order in steps:
        states.append(step(PARAMS, states[-1], b, order=np.asarray(order, np.int32)))
    return jax.tree_util.tree_map(lambda *a: np.stack(a), *states)


@pytest.mark.parametrize("origin, offer", [(-1, False), (3, False), (4, True)])
def test_handoff_within_one_step_is_found_with_giver_and_taker(origin, offer):
    # SPEC §6.6 case: robot 1 (W at (8, 4), loaded) dumps onto (8, 5) and backs off; robot 0
    # (E at (6, 5)) then moves to (7, 5) and picks that unit up from its front-left cell.
    # (8, 5) lies 2 rows north of the dumping area (y 7..12): a relay offer when the load was
    # picked up at least 4 cells out (an unknown origin, −1, never offers).
    st = state_from_arrays(np.zeros((20, 20)), [(6, 5), (8, 4)], [E, W], carried=[0, 1],
                           load_from=[-1, origin])
    traj = trajectory(st, (bits([FORWARD], [DUMP]), [1, 0]))
    assert int(traj.handoffs[-1]) == 1
    assert handoff_events(PARAMS, traj) == [
        {"t": 1, "count": 1, "x": 8, "y": 5, "giver": 1, "taker": 0, "offer": offer}]
    assert int(traj.relay_load[-1, 0]) == offer


def test_pickup_of_own_drop_or_fresh_unit_is_no_event():
    last = np.full((20, 20), -1)
    last[5, 4] = 0  # robot 0's own earlier drop
    resources = np.zeros((20, 20), int)
    resources[5, 4] = 1
    resources[15, 12] = 1  # a unit placed at reset (no dropper)
    st = state_from_arrays(resources, [(4, 6), (12, 16)], [N, N], last_dropper=last)
    traj = trajectory(st, (bits([FORWARD], [FORWARD]), [0, 1]))
    assert traj.carried[-1].tolist() == [1, 1]
    assert int(traj.handoffs[-1]) == 0 and handoff_events(PARAMS, traj) == []


def test_handoff_from_an_earlier_step_is_located_when_it_happens():
    # Step 1: robot 1 (S at (4, 3)) drops on its front-left cell (5, 4) and backs away to
    # (4, 2); steps 2 and 3: robot 0 (N at (4, 6)) moves to (4, 5), then to (4, 4), where its
    # front row (4..5, 4) holds the unit.
    st = state_from_arrays(np.zeros((20, 20)), [(4, 6), (4, 3)], [N, S], carried=[0, 1])
    forward = bits([FORWARD], [])
    traj = trajectory(st, (bits([], [DUMP]), [0, 1]), (forward, [0, 1]), (forward, [0, 1]))
    assert traj.handoffs.tolist() == [0, 0, 0, 1]
    events = handoff_events(PARAMS, traj)
    assert [(e["t"], e["x"], e["y"], e["giver"], e["taker"]) for e in events] == [
        (3, 5, 4, 1, 0)]


def test_another_robots_untouched_drop_beside_the_pickup_is_not_an_event():
    # Robot 0 (N at (4, 6), capacity 1) moves to (4, 5) and picks robot 1's unit from its
    # front-left (4, 5); its front-right (5, 5) also holds a unit of robot 1, left untouched.
    resources, last = np.zeros((20, 20), int), np.full((20, 20), -1)
    resources[5, 4] = resources[5, 5] = 1
    last[5, 4] = last[5, 5] = 1
    st = state_from_arrays(resources, [(4, 6), (12, 16)], [N, N], last_dropper=last)
    traj = trajectory(st, (bits([FORWARD], []), [0, 1]))
    assert int(traj.handoffs[-1]) == 1
    assert [(e["x"], e["y"]) for e in handoff_events(PARAMS, traj)] == [(4, 5)]
