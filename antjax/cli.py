"""Command line: ``antjax episode`` renders an episode of a random policy.

    antjax episode [CONFIG.toml] [--set world.n_robots=8 ...] [--out DIR] [--seed N]

writes ``DIR/episode.gif`` (the animated episode), ``DIR/snapshot.png`` (the final state with
the robots' trajectories) and ``DIR/metrics.json`` (the episode metrics of SPEC §1.7).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import jax
import numpy as np

from antjax.config import load_run
from antjax.world import render
from antjax.world.sim import random_policy, rollout
from antjax.world.state import WorldParams, to_numpy


def episode(args: argparse.Namespace) -> dict:
    """Roll out one random-policy episode and write its GIF, snapshot and metrics."""
    world = load_run(args.config, args.set).world
    params = WorldParams.from_config(world)
    run = jax.jit(lambda k: rollout(params, random_policy(world.n_behaviours, args.p), k,
                                    trajectory=True))
    _, metrics, traj = run(jax.random.key(args.seed))
    traj = to_numpy(traj)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    render.render_gif(params, traj, out / "episode.gif", every=args.every)
    final = jax.tree_util.tree_map(lambda a: a[-1], traj)
    render.render_png(params, final, out / "snapshot.png", trajectories=traj.pos)
    summary = {k: np.asarray(v).item() for k, v in metrics.items()}
    (out / "metrics.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="antjax", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    ep = sub.add_parser("episode", help="render a random-policy episode to GIF and PNG")
    ep.add_argument("config", nargs="?", help="TOML config (defaults of SPEC.md if omitted)")
    ep.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="override a config value (TOML syntax), repeatable")
    ep.add_argument("--out", default="runs/episode", help="output folder")
    ep.add_argument("--seed", type=int, default=0)
    ep.add_argument("--p", type=float, default=0.5, help="trigger probability per behaviour")
    ep.add_argument("--every", type=int, default=1, help="render every k-th state")
    ep.set_defaults(run=episode)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        result = args.run(args)
    except ValueError as err:  # bad config: one clear line, no traceback
        print(f"antjax: error: {err}", file=sys.stderr)
        return 2
    print(json.dumps(result, indent=2))
    return 0
