"""Bucket brigades where they could pay (issue 26 item 2): Fig. 9 — ANT basis, ANT
primitives and FC, teams of 2 to 16 robots, the same relay rule, null and ablation — in a
world chosen by the pilot ``scripts/brigade_world_pilot.py`` (docs/benchmarks/
brigade_world_pilot.json) instead of the paper's.

In the paper's world no evolved brigade appears, and nothing asks for one: units lie at most
6 cells from the dump and the beacon guides a loaded robot home from anywhere. ``WORLD`` is a
40 × 40 grid with the dumping area one cell from an edge, 60 units, 600 steps, and a beacon
seen only within 12 cells: a robot that finds a unit far from the dump has no light to follow
home. The pilot's designer spends several times the paper world's robot-steps per unit that
ends in the dump there and collects well under half the units with any team, so there is
room, and a unit handed towards the dump by robots inside the beacon's range is help a
lone robot cannot give itself. Config only: the engines run it as any other world
(``world.beacon_range`` is the one knob this needed, tested in every implementation).
The project's own question, not a claim of the paper: shown apart, never tallied.
"""

from __future__ import annotations

from antjax.experiments.paper import brigades, settings

WORLD = ("world.width=40", "world.height=40", "world.dump_origin=[17, 1]",
         "world.n_resources=60", "world.timesteps=600", "world.beacon_range=12.0")


def teams() -> tuple[int, ...]:
    """The robot counts that can relay: Fig. 9's, without the lone robot."""
    return tuple(n for n in settings.ROBOTS if n > 1)


EXPERIMENT = brigades.experiment(
    "brigade_world", "Beyond the paper — bucket brigades in a world where they could pay "
    "(40 × 40, dump at an edge, beacon within 12 cells)", WORLD, teams, of_the_paper=False)
