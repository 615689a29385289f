"""Command line (``antjax`` or ``python -m antjax``).

    antjax evolve CONFIG [--set section.key=value ...] [--out DIR] [--generations N]
    antjax evolve --resume DIR [--generations N] [--force --set ...]
    antjax evolve (CONFIG | --resume DIR) --dry-run      (shapes, memory, chunking, engine)
    antjax evolve … --workers N | --scheduler ADDRESS    (the population on a Dask cluster)
    antjax evolve … --coordinator HOST:PORT --num-processes N --process-id I   (JAX processes)
    antjax evaluate DIR [--scenarios N] [--robots N] [--beacon on|off] [--timesteps T]
    antjax render DIR [--out FILE.gif] [--scenario K]
    antjax plot DIR
    antjax baseline random|greedy|designer [CONFIG] [--set ...] [--scenarios N] [--robots N] ...
    antjax episode [CONFIG] [--set ...] [--out DIR]     (a random-policy episode)

Bad input (config values, folders, checkpoints) ends with one clear ``antjax: error:`` line and
exit status 2, never a traceback; a run folder another process is writing, with one line
naming it and exit status 75; a Dask cluster that did not score a generation, with one line
and exit status 69. SIGINT / SIGTERM stop ``evolve`` after the current generation,
saved, with exit status 130 / 143 (a second one stops at once, also 130 / 143).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import signal
import sys
import warnings
from pathlib import Path

import jax
import numpy as np

from antjax.config import MAX_SEED, load_run
from antjax.engine import placement
from antjax.evolve import baseline, champion, plot, processes
from antjax.evolve import run as runs
from antjax.evolve.folder import Busy, replace_text
from antjax.evolve.loop import Stopped
from antjax.evolve.plan import dry_run
from antjax.evolve.registry import make_algorithm
from antjax.world.scripted import BASELINES
from antjax.world.sim import random_policy, rollout
from antjax.world.state import WorldParams, to_numpy


def cmd_evolve(args) -> dict:
    several = (args.coordinator, args.num_processes, args.process_id)
    if any(x is not None for x in several):
        if any(x is None for x in several):
            raise ValueError("a run over several processes needs --coordinator, "
                             "--num-processes and --process-id together")
        if args.workers is not None or args.scheduler is not None:
            raise ValueError("--workers / --scheduler (the native engine on a Dask cluster) "
                             "and a run over several JAX processes exclude each other")
        processes.initialize(args.coordinator, args.num_processes, args.process_id)
    if args.resume:
        if args.config:
            raise ValueError("give either CONFIG (a new run) or --resume DIR, not both")
        folder = Path(args.resume)
        read = lambda: runs.read_config(folder, args.set, args.force)  # noqa: E731
        if args.dry_run:
            return dry_run(read())
        with _scoring_place(args, read):
            runs.resume(folder, args.generations, args.set, args.force,
                        on_stop=Stopped.raise_for)
    else:
        if not args.config:
            raise ValueError("evolve needs a CONFIG file (or --resume DIR)")
        cfg = load_run(args.config, args.set)
        if args.dry_run:
            return dry_run(cfg)
        folder = Path(args.out or Path("runs") / Path(args.config).stem)
        with _scoring_place(args, lambda: cfg):
            runs.start(cfg, folder, args.generations, on_stop=Stopped.raise_for)
    if not processes.is_writer():  # process 0 reports, plots and renders the run
        return {"run": str(folder), "process": jax.process_index()}
    champ = champion.load_champion(folder)
    out = {"run": str(folder), "generation": champ.generation,
           "best_fitness": champ.training_fitness, "plot": str(plot.plot_run(folder))}
    if not args.no_render:
        out["episode"] = champion.render_champion(folder, every=args.every)["gif"]
    return out


@contextlib.contextmanager
def _scoring_place(args, config):
    """``--workers`` / ``--scheduler``: score the run's populations (``config()``: its
    config) on a Dask cluster (``antjax.engine.placement``); otherwise in this process."""
    if args.workers is None and args.scheduler is None:
        yield
        return
    cfg = config()
    engine = make_algorithm(cfg).scoring.engine
    if engine != "native":
        raise ValueError(f"--workers / --scheduler score on the native engine, and this run's "
                         f"evaluation.engine = {cfg.evaluation.engine!r} resolves to {engine!r}: "
                         "set evaluation.engine = \"native\" (one CPU device)")
    from antjax.experiments import cluster

    with cluster.session(args.workers, args.scheduler) as client, placement.spread(client):
        yield


def cmd_evaluate(args) -> dict:
    return champion.evaluate_champion(args.dir, args.scenarios, **_world_overrides(args))


def _world_overrides(args) -> dict:
    """The ``--robots / --beacon / --timesteps`` options as ``with_world`` changes."""
    beacon = None if args.beacon is None else args.beacon == "on"
    return {"n_robots": args.robots, "beacon_on": beacon, "timesteps": args.timesteps}


def cmd_baseline(args) -> dict:
    """A hand-designed controller on the held-out scenarios of CONFIG (seed included)."""
    return baseline.evaluate_baseline(args.name, load_run(args.config, args.set), args.scenarios,
                                      **_world_overrides(args))


def cmd_render(args) -> dict:
    return champion.render_champion(args.dir, args.out, args.scenario, args.every)


def cmd_plot(args) -> dict:
    return {"plot": str(plot.plot_run(args.dir, args.out))}


def cmd_episode(args) -> dict:
    """Roll out one random-policy episode and write its GIF, snapshot and metrics."""
    world = load_run(args.config, args.set).world
    params = WorldParams.from_config(world)
    run = jax.jit(lambda k: rollout(params, random_policy(world.n_behaviours, args.p), k,
                                    trajectory=True))
    _, metrics, traj = run(jax.random.key(args.seed))
    traj = to_numpy(traj)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    champion.write_episode(params, traj, out / "episode.gif", out / "snapshot.png", args.every)
    summary = {k: np.asarray(v).item() for k, v in metrics.items()}
    replace_text(out / "metrics.json", json.dumps(summary, indent=2) + "\n")
    return summary


class _Parser(argparse.ArgumentParser):
    """argparse with its errors (a missing argument, a flag that is not a number, a value out
    of its range) as one ``antjax: error:`` line and exit status 2, not the usage block."""

    def error(self, message):
        self.exit(2, f"antjax: error: {self.prog}: {message} (see {self.prog} --help)\n")

    def _get_values(self, action, arg_strings):
        # argparse drops a lone '--' from an option's value (``--robots=--``) and then hands
        # the option an empty list without calling its type: refuse it as a bad value
        if action.option_strings and action.nargs is None and arg_strings == ["--"]:
            self.error(f"argument {action.option_strings[0]}: '--' is not a value")
        return super()._get_values(action, arg_strings)


def _number(kind, lo: float, hi: float | None = None):
    """An argparse type: a finite ``kind`` (int or float) in ``[lo, hi]``, else an error
    naming the range."""
    name = "an integer" if kind is int else "a number"
    allowed = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {name}; must be {name} "
                                             f"{allowed}") from None
        if not math.isfinite(value) or value < lo or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"{text} is not allowed: must be {name} "
                                             f"{allowed}")
        return value

    parse.kind, parse.lo, parse.hi = kind, lo, hi  # the range, for the property test
    return parse


POSITIVE = _number(int, 1)  # --every: every k-th state, k >= 1
NATURAL = _number(int, 0)  # --process-id: 0, 1, ...


def _overrides(p):
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a config value (TOML syntax), repeatable")


def _world_options(p):
    p.add_argument("--scenarios", type=int, help="held-out scenarios (evaluation.held_out)")
    p.add_argument("--robots", type=int)
    p.add_argument("--beacon", choices=["on", "off"])
    p.add_argument("--timesteps", type=int)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="antjax", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    ev = sub.add_parser("evolve", help="evolve a population (new run or --resume)")
    ev.add_argument("config", nargs="?", help="TOML config of a new run")
    ev.add_argument("--resume", metavar="DIR", help="continue the run in DIR")
    ev.add_argument("--out", help="run folder (default runs/CONFIG-NAME)")
    ev.add_argument("--generations", type=int, help="the run's total number of generations")
    ev.add_argument("--force", action="store_true",
                    help="resume with a changed config, or by code other than the run's "
                         "(its code.json)")
    ev.add_argument("--dry-run", action="store_true", help="print shapes, memory estimate, "
                    "chunking and engine as JSON; run nothing, write nothing")
    ev.add_argument("--no-render", action="store_true", help="skip the champion's GIF")
    ev.add_argument("--every", type=POSITIVE, default=1, help="GIF: render every k-th state")
    where = ev.add_mutually_exclusive_group()
    where.add_argument("--workers", type=POSITIVE, metavar="N",
                       help="score each generation in chunks of the population on a local "
                            "Dask cluster of N worker processes (native engine; breeding "
                            "stays here)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="the same on the existing Dask cluster at ADDRESS (tcp://host:port)")
    ev.add_argument("--coordinator", metavar="HOST:PORT",
                    help="one JAX run over several processes (jax.distributed): process 0's "
                         "address; start the same command in every process")
    ev.add_argument("--num-processes", type=_number(int, 2), metavar="N",
                    help="the run's number of processes (with --coordinator)")
    ev.add_argument("--process-id", type=NATURAL, metavar="I",
                    help="this process's index, 0..N-1; process 0 alone writes the folder")
    _overrides(ev)
    ev.set_defaults(run=cmd_evolve)

    ea = sub.add_parser("evaluate", help="champion on held-out scenarios, as JSON")
    ea.add_argument("dir")
    _world_options(ea)
    ea.set_defaults(run=cmd_evaluate)

    ba = sub.add_parser("baseline", help="a hand-designed controller on held-out scenarios")
    ba.add_argument("name", choices=sorted(BASELINES))
    ba.add_argument("config", nargs="?", help="TOML config (defaults of SPEC.md if omitted)")
    _world_options(ba)
    _overrides(ba)
    ba.set_defaults(run=cmd_baseline)

    re = sub.add_parser("render", help="champion's episode as GIF + PNG")
    re.add_argument("dir")
    re.add_argument("--out", help="GIF path (default DIR/episode.gif)")
    re.add_argument("--scenario", type=int, default=0, help="held-out scenario index")
    re.add_argument("--every", type=POSITIVE, default=1, help="render every k-th state")
    re.set_defaults(run=cmd_render)

    pl = sub.add_parser("plot", help="fitness curves and tissue size of a run")
    pl.add_argument("dir")
    pl.add_argument("--out", help="PNG path (default DIR/fitness.png)")
    pl.set_defaults(run=cmd_plot)

    ep = sub.add_parser("episode", help="render a random-policy episode to GIF and PNG")
    ep.add_argument("config", nargs="?", help="TOML config (defaults of SPEC.md if omitted)")
    ep.add_argument("--out", default="runs/episode", help="output folder")
    ep.add_argument("--seed", type=_number(int, 0, MAX_SEED), default=0)
    ep.add_argument("--p", type=_number(float, 0, 1), default=0.5,
                    help="trigger probability per behaviour")
    ep.add_argument("--every", type=POSITIVE, default=1, help="render every k-th state")
    _overrides(ep)
    ep.set_defaults(run=cmd_episode)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"antjax: warning: {message}", file=sys.stderr if file is None else file)


def _first_line(err: BaseException) -> str:
    """An error's message cut to its first line (the promise is one line)."""
    lines = str(err).strip().splitlines()
    return lines[0] if lines else type(err).__name__


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as done:  # --help (0) or a bad argument (2, one line written)
        return done.code
    logging.getLogger("absl").setLevel(logging.CRITICAL)  # orbax's own reports of a failed
    # save (a full disk, a second signal): the one line below says what happened instead
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _one_line_warning
            result = args.run(args)
    except (ValueError, OSError) as err:  # bad input, unwritable path, full disk: one line
        print(f"antjax: error: {_first_line(err)}", file=sys.stderr)
        return 2
    except jax.errors.JaxRuntimeError as err:
        failure = placement.failure_in(err)
        if failure is not None:  # --workers / --scheduler: the cluster did not score
            print(f"antjax: error: {failure}; the run folder keeps its last checkpoint "
                  "(--resume it)", file=sys.stderr)
            return 69
        if "RESOURCE_EXHAUSTED" not in str(err):
            raise
        print(f"antjax: error: out of memory ({_first_line(err)}); lower ga.population, "
              "evaluation.scenarios or evaluation.batch_size", file=sys.stderr)
        return 2
    except Busy as err:  # another writer holds the run folder: try again later
        print(f"antjax: error: {err}", file=sys.stderr)
        return 75
    except Stopped as err:  # saved; the progress stream has said how to resume
        return 128 + err.signum
    except KeyboardInterrupt as err:  # a second signal, or Ctrl-C outside the generations
        print("antjax: interrupted: stopped at once; a run folder keeps its last checkpoint "
              "(a new run stopped before its first one is removed)", file=sys.stderr)
        return 128 + getattr(err, "signum", signal.SIGINT)
    print(json.dumps(result, indent=2))
    return 0
