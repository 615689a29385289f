"""docs/results.md from the experiments' results, with the JSON and figures copied beside it.

    python scripts/results_report.py                      # results/ → docs/figures, docs/results.md
    python scripts/results_report.py --results OUT --scale cpu

Copies OUT/NAME.json (with the generation time of its runs added, from their metrics) and
OUT/NAME.png of every experiment that has run at the scale into docs/figures/NAME_SCALE.json /
.png, then renders docs/results.md from the copied JSON
(``antjax.experiments.report``): every number and verdict in it comes from those files. A
result counts only when it was made with the scale's current budget (seeds, generations,
held-out scenarios, as in ``study.SCALES``): one from an older definition of the same scale
name is left out and named, and its copy in docs/figures removed.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from antjax.experiments.common import write_json
from antjax.experiments.registry import EXPERIMENTS, summary_path
from antjax.experiments.report import render
from antjax.experiments.study import SCALES, generation_seconds


def made_at(result: dict, scale: str, name: str) -> bool:
    """Whether ``result`` of experiment ``name`` was made at ``scale`` as the scale is
    defined now (a study's own scale, not in ``SCALES``, by its name only)."""
    want = SCALES.get(scale)
    if want is None:
        return result.get("scale") == scale
    return (result.get("scale") == scale and "budget" in result
            and (result.get("seeds"), result.get("generations"), result.get("held_out"))
            == (want.seeds_for(name), want.generations, want.held_out))


def _folders(tree) -> list[str]:
    """Every run folder named in a result (its ``folders`` lists, at any depth)."""
    if isinstance(tree, dict):
        own = [f for f in tree.get("folders", []) if isinstance(f, str)]
        return own + [f for v in tree.values() for f in _folders(v)]
    if isinstance(tree, list):
        return [f for v in tree for f in _folders(v)]
    return []


def evolution_time(result: dict) -> dict:
    """The runs behind ``result`` and their generation time: each run's
    (``study.generation_seconds``, by folder, so the page can count a run that several
    experiments share once) and their sum."""
    folders = sorted({f for f in _folders(result) if Path(f).is_dir()})
    per_run = {f: generation_seconds(Path(f)) for f in folders}
    return {"runs": len(folders), "seconds": float(sum(per_run.values())), "per_run": per_run}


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
        path = summary_path(src, name)
        copied = figures / f"{name}_{args.scale}.json"
        png = figures / f"{name}_{args.scale}.png"
        fresh = json.loads(path.read_text()) if path.exists() else None
        if fresh is not None and made_at(fresh, args.scale, name):
            write_json(copied, fresh | {"evolution": evolution_time(fresh)})
            if (src / f"{name}.png").exists():
                shutil.copyfile(src / f"{name}.png", png)
        if not copied.exists():
            continue
        result = json.loads(copied.read_text())
        if made_at(result, args.scale, name):
            results[name] = result | ({"png_name": png.name} if png.exists() else {})
        else:
            print(f"left out {copied} (made at an older definition of --scale {args.scale}); "
                  "removed with its figure")
            copied.unlink()
            png.unlink(missing_ok=True)
    Path(args.out).write_text(render(results) + "\n")
    print(f"wrote {args.out} from {len(results)} experiment(s): {', '.join(results)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
