"""What several of the paper's experiments share: the robot counts, the team of the
single-count experiments, the two episode lengths and the behaviour primitives.

The experiments read ``settings.ROBOTS`` and ``settings.TEAM`` when they run, not at import,
so a tiny study can set smaller ones for all of them at once.
"""

from __future__ import annotations

ROBOTS = (1, 2, 4, 8, 16)  # robot counts of Fig. 5, 8 and 9
TEAM = 4  # robots of the single-count experiments (Table 3, Fig. 6, Fig. 10, cues)
LONG, SHORT = 300, 100  # episode lengths of Fig. 10 and the cues
PRIMITIVES = ["world.behaviours=primitives"]


def robots(n: int) -> list[str]:
    """The overrides of a condition with ``n`` robots."""
    return [f"world.n_robots={n}"]
