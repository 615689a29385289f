"""Write the golden ``metrics.jsonl`` files of the byte-identity test (tests/test_golden.py).

One short run per case (``CASES``: every controller kind) on each engine (``ENGINES``), started
as ``antjax evolve`` starts it (:func:`antjax.evolve.run.start`), its ``metrics.jsonl`` without
the wall-clock columns (``TIMING``) stored as ``tests/golden/<case>.jsonl``: one file per case,
since both engines must give the same bits (the script refuses to write a case on which they
differ). The test reruns every case and compares the lines byte for byte, so a refactoring
that changes any recorded bit of an evolution run fails it. Regenerate only when a change is
*meant* to change the recorded bits (and say so in the commit):

    python scripts/make_golden.py            # all cases
    python scripts/make_golden.py fc neat    # some
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

GOLDEN = Path(__file__).resolve().parent.parent / "tests" / "golden"
ENGINES = ("jax", "native")
GENERATIONS = 3
TIMING = ("seconds",)  # wall-clock columns of metrics.jsonl: not part of the recorded bits
TINY = ["ga.population=16", "evaluation.scenarios=3", "world.timesteps=150",
        "ga.checkpoint_every=2", "evaluation.held_out=4"]
# Every controller kind the registry builds and what wraps or scores them, folded into five
# runs (each run compiles its own programs, ~20 s on a 2-core CPU): ANT basis with hybrid
# (weighted) robot counts, ANT primitives with co-evolved cues, FC under ES,
# PC under the GA, NEAT.
CASES = {
    "ant-hybrid": ["evaluation.robot_counts=[1, 3]", "evaluation.robot_weights=[2.0, 1.0]"],
    "ant-primitives-cues": ['world.behaviours="primitives"', "cues.evolve=true"],
    "fc-es": ['controller="fc"', 'algorithm="es"'],
    "pc": ['controller="pc"'],
    "neat": ['controller="neat"'],
}


def overrides(case: str, engine: str) -> list[str]:
    """The ``--set`` overrides of one golden run."""
    return TINY + CASES[case] + [f'evaluation.engine="{engine}"']


def metrics_text(folder: Path) -> str:
    """``folder``'s metrics.jsonl, one canonical JSON line per generation, timing left out."""
    lines = []
    for line in (folder / "metrics.jsonl").read_text().splitlines():
        row = {k: v for k, v in json.loads(line).items() if k not in TIMING}
        lines.append(json.dumps(row, sort_keys=True))
    return "\n".join(lines) + "\n"


def run_case(case: str, engine: str, folder: Path) -> str:
    """Evolve one golden run into ``folder`` (absent or empty); its metrics text."""
    from antjax.config import load_run
    from antjax.evolve import run as runs

    runs.start(load_run(None, overrides(case, engine)), folder, GENERATIONS, progress=None)
    return metrics_text(folder)


def golden_path(case: str) -> Path:
    return GOLDEN / f"{case}.jsonl"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", metavar="CASE",
                        help=f"cases to regenerate, of {', '.join(CASES)} (default: all)")
    args = parser.parse_args(argv)
    unknown = [c for c in args.cases if c not in CASES]
    if unknown:
        parser.error(f"unknown case(s) {', '.join(unknown)}: must be of {', '.join(CASES)}")
    GOLDEN.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.cases or CASES:
            texts = {run_case(case, e, Path(tmp) / f"{case}-{e}") for e in ENGINES}
            if len(texts) > 1:
                print(f"antjax: error: {case}: the engines differ; nothing written for it",
                      file=sys.stderr)
                return 1
            golden_path(case).write_text(texts.pop())
            print(f"wrote {golden_path(case)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
