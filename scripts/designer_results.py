"""Add the designer's held-out scores to the committed experiment results.

    python scripts/designer_results.py [--figures docs/figures] [--scale cpu] [--cache results]

For every docs/figures/NAME_SCALE.json, computes the designer (``antjax baseline designer``) on
the held-out scenarios of every seed of every condition of the experiment — the scenarios its
champions were scored on, so the two pair by seed — and writes the JSON back with them
(``antjax.experiments.designer.with_designer``) and redraws its figure from it
(``Experiment.figure``). The baselines are cached under CACHE/baselines like an experiment's,
so a rerun is quick. Then rerun ``python scripts/results_report.py`` to regenerate
docs/results.md.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from antjax.experiments.common import write_json
from antjax.experiments.designer import with_designer
from antjax.experiments.registry import EXPERIMENTS
from antjax.experiments.study import Study


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figures", default="docs/figures")
    ap.add_argument("--scale", default="cpu")
    ap.add_argument("--cache", default="results", help="the experiments' output folder")
    args = ap.parse_args(argv)
    study = Study(args.cache, args.scale, progress=None)
    for name, experiment in EXPERIMENTS.items():
        path = Path(args.figures) / f"{name}_{args.scale}.json"
        if path.exists():
            result = with_designer(name, json.loads(path.read_text()), study)
            write_json(path, result)
            if experiment.figure is not None:
                experiment.figure(result).savefig(path.with_suffix(".png"), dpi=110)
            print(f"{path}: designer added", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
