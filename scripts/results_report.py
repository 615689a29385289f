"""docs/results.md from the experiments' results, with the JSON and figures copied beside it.

    python scripts/results_report.py                      # results/ → docs/figures, docs/results.md
    python scripts/results_report.py --results OUT --scale cpu

Copies OUT/NAME.json and OUT/NAME.png of every experiment that has run into
docs/figures/NAME_SCALE.json / .png, then renders docs/results.md from the copied JSON
(``antjax.experiments.report``): every number and verdict in it comes from those files.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from antjax.experiments.paper import EXPERIMENTS
from antjax.experiments.report import render


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="results", help="the experiments' output folder")
    ap.add_argument("--scale", default="cpu", help="only results made at this scale")
    ap.add_argument("--figures", default="docs/figures")
    ap.add_argument("--out", default="docs/results.md")
    args = ap.parse_args(argv)
    src, figures = Path(args.results), Path(args.figures)
    figures.mkdir(parents=True, exist_ok=True)
    results = {}
    for name in EXPERIMENTS:
        path = src / f"{name}.json"
        if path.exists() and json.loads(path.read_text()).get("scale") == args.scale:
            shutil.copyfile(path, figures / f"{name}_{args.scale}.json")
            if (src / f"{name}.png").exists():
                shutil.copyfile(src / f"{name}.png", figures / f"{name}_{args.scale}.png")
        copied = figures / f"{name}_{args.scale}.json"
        if copied.exists():
            result = json.loads(copied.read_text())
            if result.get("scale") == args.scale:
                png = figures / f"{name}_{args.scale}.png"
                results[name] = result | ({"png_name": png.name} if png.exists() else {})
    Path(args.out).write_text(render(results) + "\n")
    print(f"wrote {args.out} from {len(results)} experiment(s): {', '.join(results)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
