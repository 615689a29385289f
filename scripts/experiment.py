"""The paper's experiments, one command each.

    python scripts/experiment.py fig5 --out results          # density (1..16 robots)
    python scripts/experiment.py fig7 --out results          # P(solution) per method
    python scripts/experiment.py fig8 --out results          # scalability, hybrid training
    python scripts/experiment.py fig9 --out results          # bucket-brigade probability
    python scripts/experiment.py fig10 --out results         # beacon on / off, long / short
    python scripts/experiment.py table3 --out results        # template partitions 1 / 4 / 16
    python scripts/experiment.py fig6 --out results          # snapshots with hand-offs
    python scripts/experiment.py cues --out results          # fixed vs co-evolved task cues
    python scripts/experiment.py all --out results           # every one of them
    python scripts/experiment.py fig5 fig9 --out results     # several, in this order
    python scripts/experiment.py fig5 --scale paper          # the paper's budget (a GPU job)
    python scripts/experiment.py all --seeds 20 --status     # runs finished so far, per condition,
                                                             # and the generation time left
    python scripts/experiment.py fig8 --set world.behaviours=primitives   # as in the paper
    python scripts/experiment.py all --workers 2      # runs as Dask tasks, 2 local workers
    python scripts/experiment.py all --scheduler tcp://head:8786   # on an existing cluster
    python scripts/experiment.py all --slurm 20       # on 20 SLURM jobs (dask-jobqueue)

Every experiment is made of ordinary run folders under OUT/runs/<condition>/seed-<k>, shared
between experiments (Fig. 5, 8 and 9 use the same robot-count runs). Interrupt it at any time
and run the same command again: unfinished runs resume from their last checkpoint, finished
runs and champion evaluations are reused. Every free run of all the experiments named is
evolved before any of them is summarised, so processes that share the work (several commands
on one OUT) wait for each other's runs only at the end. Writes OUT/NAME.json (means with 95 %
confidence intervals over seeds) and OUT/NAME.png.
"""

from __future__ import annotations

import argparse
import contextlib
import sys

from antjax.experiments import cluster
from antjax.experiments.common import script_exit_code
from antjax.experiments.registry import EXPERIMENTS, run_experiment, summary_path
from antjax.experiments.study import SCALES, Study, remaining


def print_status(views: dict) -> None:
    """Finished runs per condition folder of the experiments (name: its study view), then
    per experiment with whether its summary (OUT/NAME.json) is written; a folder shared by
    experiments counts with the most seeds any of them asks for."""
    status, experiments = {}, []
    for name, view in views.items():
        mine = view.status(EXPERIMENTS[name].conditions(view))
        for folder, s in mine.items():
            if s["seeds"] >= status.get(folder, s)["seeds"]:
                status[folder] = s
        summary = summary_path(view.out, name)
        experiments.append(f"{name}: {sum(s['finished'] for s in mine.values())} / "
                           f"{sum(s['seeds'] for s in mine.values())} runs finished; {summary} "
                           + ("written" if summary.exists() else "not written yet"))
    for folder, s in status.items():
        print(f"{s['finished']:3d} / {s['seeds']} finished, {s['started']} started  {folder}")
    print("\n".join(experiments))
    done = sum(s["finished"] for s in status.values())
    print(f"{done} / {sum(s['seeds'] for s in status.values())} runs finished")
    left = remaining(status)
    if left["seconds"] is not None:
        rates = ", ".join(f"{kind} {1e9 * r:.0f}" for kind, r in sorted(left["rates"].items()))
        guessed = (f"; no finished run yet, so at their mean: {', '.join(left['unmeasured'])}"
                   if left["unmeasured"] else "")
        print(f"about {left['seconds'] / 3600:.1f} h of generation time left in one process "
              f"(with N workers about 1/N of it), at the finished runs' ns per robot-step: "
              f"{rates}{guessed}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("experiments", nargs="+", choices=[*EXPERIMENTS, "all"], metavar="NAME",
                    help=f"one or more of {', '.join(EXPERIMENTS)}, or all")
    ap.add_argument("--out", default="results", help="results folder (runs are kept in OUT/runs)")
    ap.add_argument("--scale", choices=sorted(SCALES), default="cpu")
    ap.add_argument("--config", default="configs/paper.toml",
                    help="base config; the scale's overrides apply on top")
    ap.add_argument("--seeds", type=int, help="independent runs per condition (default: scale's)")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="config override for every run of the study (repeatable), e.g. "
                         "world.behaviours=primitives; its runs get their own folders")
    ap.add_argument("--quiet", action="store_true", help="no per-generation progress lines")
    ap.add_argument("--status", action="store_true",
                    help="print how many runs of each condition are finished, evolve nothing")
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N",
                       help="run the study's runs as Dask tasks on a local cluster of N worker "
                            "processes (one core each; progress per finished run)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run them on the existing Dask cluster at ADDRESS (tcp://host:port); "
                            "its workers must see --out")
    where.add_argument("--slurm", type=int, metavar="JOBS",
                       help="run them on JOBS SLURM jobs of one worker each (dask-jobqueue; "
                            "queue, account, memory, walltime from ~/.config/dask/"
                            "jobqueue.yaml); the jobs' nodes must see --out")
    args = ap.parse_args(argv)

    names = list(EXPERIMENTS) if "all" in args.experiments else args.experiments

    def job():
        on_cluster = any(x is not None for x in (args.workers, args.scheduler, args.slurm))
        with (cluster.session(args.workers, args.scheduler, args.slurm)
              if on_cluster and not args.status else contextlib.nullcontext()) as client:
            study = Study(args.out, args.scale, args.config, args.seeds, tuple(args.set),
                          progress=None if args.quiet or args.status else sys.stderr,
                          client=client)
            views = {name: study.for_experiment(name) for name in names}
            if args.status:
                print_status(views)
                return
            for name, view in views.items():  # every free run of every experiment first
                view.evolve(EXPERIMENTS[name].conditions(view))
            for name in names:
                run_experiment(name, study)
                print(f"{name}: wrote {summary_path(study.out, name)}", flush=True)

    return script_exit_code(job)

if __name__ == "__main__":
    sys.exit(main())
