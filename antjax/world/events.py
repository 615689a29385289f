"""Hand-off events of an episode, located from its trajectory (for Fig. 6-style pictures).

The simulator counts hand-offs exactly (SPEC §1.7 / §6.6) but keeps no event log, so that the
hot loop stays lean. The events are recovered from consecutive states: at a step where the
hand-off counter rose, a robot that picked up (its load grew) is the taker, and a cell of its
front row (after the step), outside the dumping area, whose last dropper is another robot and
that was picked from — it lost units, or was dropped on this step without gaining any — is
where the unit changed hands; that last dropper is the giver. Pickups never clear a cell's last
dropper, so this also finds a unit dropped and picked up within the same step; nor do they
clear its offered flag, which tells whether the hand-off took a relay offer (docs/decisions.md,
"Relays"). It can only
misplace an event when a robot moves again after picking up in the same step (several
behaviours triggered at once); the number of hand-offs per step is the counter's, always exact.
"""

from __future__ import annotations

import numpy as np

from antjax.world.geometry import FRONT_ROW_OFFSETS
from antjax.world.state import to_numpy


def handoff_events(params, trajectory) -> list[dict]:
    """Hand-off events ``{"t", "count", "x", "y", "giver", "taker", "offer"}`` of a trajectory
    (a ``WorldState`` with a leading time axis [T+1, ...]); ``t`` is the step after which the
    unit was in the taker's scoop, ``count`` the hand-offs the simulator counted that step
    (shared by the step's events), (x, y) the cell, ``offer`` whether the giver's drop there
    was a relay offer. A step whose taker cannot be located gives one event with
    x = y = taker = giver = −1 and ``offer`` False, so no counted hand-off is dropped."""
    traj = to_numpy(trajectory)
    in_dump = np.asarray(to_numpy(params).in_dump)
    counted = np.diff(np.asarray(traj.handoffs))
    carried, pos, heading = (np.asarray(a) for a in (traj.carried, traj.pos, traj.heading))
    dropper, units = np.asarray(traj.last_dropper), np.asarray(traj.resources)
    offered = np.asarray(traj.offered)
    events = []
    for t in np.flatnonzero(counted > 0) + 1:
        found = []
        for j in np.flatnonzero(carried[t] > carried[t - 1]):
            for dx, dy in FRONT_ROW_OFFSETS[heading[t, j]]:
                x, y = pos[t, j, 0] + dx, pos[t, j, 1] + dy
                giver, change = dropper[t, y, x], units[t, y, x] - units[t - 1, y, x]
                picked = change < 0 or (change == 0 and giver != dropper[t - 1, y, x])
                if picked and not in_dump[y, x] and giver >= 0 and giver != j:
                    found.append((int(x), int(y), int(giver), int(j), bool(offered[t, y, x])))
        for x, y, giver, taker, offer in found or [(-1, -1, -1, -1, False)]:
            events.append({"t": int(t), "count": int(counted[t - 1]), "x": x, "y": y,
                           "giver": giver, "taker": taker, "offer": offer})
    return events
