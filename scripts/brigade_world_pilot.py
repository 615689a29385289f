"""Pilot for issue 26 item 2: in which world could bucket brigades pay?

    python scripts/brigade_world_pilot.py --out docs/benchmarks/brigade_world_pilot.json

Scores the hand-designed controller and a random team (``antjax baseline``; no evolution) with
1–16 robots in candidate worlds — the paper's, a beacon seen only nearby, a larger grid with
the dumping area at an edge, both — on held-out scenarios, and reports per world and team size
the fitness, the relayed units (the random team's are Fig. 9's matched null), deliveries and
the robot-steps spent per unit that ends in the dump (how dear a delivered unit is: what a
brigade would have to save). JSON on stdout and, with ``--out``, in a file.
"""

from __future__ import annotations

import argparse

from antjax.benchmarking import emit, machine
from antjax.config import load_run
from antjax.evolve.baseline import evaluate_baseline

WORLDS = {  # candidate → world overrides
    "paper": [],
    "beacon within 8 cells": ["world.beacon_range=8.0"],
    "40×40, dump at an edge": ["world.width=40", "world.height=40", "world.dump_origin=[17, 1]",
                               "world.n_resources=60", "world.timesteps=600"],
    "40×40, dump at an edge, beacon within 12": [
        "world.width=40", "world.height=40", "world.dump_origin=[17, 1]",
        "world.n_resources=60", "world.timesteps=600", "world.beacon_range=12.0"],
}
ROBOTS = (1, 2, 4, 8, 16)
TEAMS = ("designer", "random")


def row(world: list[str], robots: int, scenarios: int) -> dict:
    """Both teams in one world with ``robots`` robots: their held-out means."""
    run = load_run(None, [*world, f"world.n_robots={robots}"])
    out = {}
    for team in TEAMS:
        e = evaluate_baseline(team, run, scenarios)
        units = e["fitness"]["mean"] * run.world.n_resources
        out[team] = {"fitness": e["fitness"]["mean"], "relayed": e["relayed"]["mean"],
                     "delivered": e["delivered"]["mean"], "handoffs": e["handoffs"]["mean"],
                     "robot_steps_per_unit_in_dump":
                         robots * run.world.timesteps / max(units, 1e-9)}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=200, help="held-out scenarios per row")
    ap.add_argument("--out")
    args = ap.parse_args(argv)
    results = {"benchmark": "brigade_world_pilot", "machine": machine(),
               "scenarios": args.scenarios, "worlds": WORLDS,
               "rows": {name: {str(n): row(world, n, args.scenarios) for n in ROBOTS}
                        for name, world in WORLDS.items()}}
    emit(results, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
