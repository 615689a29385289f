"""Byte identity of evolution runs: every controller kind on both engines against golden files.

Each case of ``scripts/make_golden.py`` (ANT basis with hybrid robot counts, ANT primitives
with co-evolved cues, FC under ES, PC under the GA, NEAT) is evolved for a few generations as
``antjax evolve`` does, and its ``metrics.jsonl`` (wall-clock columns aside) must equal
``tests/golden/<case>.jsonl`` byte for byte (one file per case: the engines give the same
bits). A refactoring may not change a recorded bit; a change that is meant to regenerates the
files with the script and says so in its commit.

The JAX engine compiles each run's episode scan (~20 s a run on a 2-core CPU), so the default
run scores every case on the native engine and one case (the hybrid ANT, the JAX path with the
most branches) on JAX, in a child process at XLA's default optimisation, as users compile it
(the suite itself compiles with it off, tests/xla_compile.py, and its other JAX tests compare
those bits with the native engine's and the reference's); ``-m slow`` adds every JAX case in
this process.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from xla_compile import FAST_COMPILE, default_compile_env

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))
import make_golden  # noqa: E402

DEFAULT_JAX = ("ant-hybrid",)


def _params():
    for case in make_golden.CASES:
        for engine in make_golden.ENGINES:
            yield pytest.param(case, engine, id=f"{case}-{engine}",
                               marks=[pytest.mark.slow] if engine == "jax" else [])


@pytest.mark.parametrize(("case", "engine"), _params())
def test_metrics_are_byte_identical_to_golden(case, engine, tmp_path):
    want = make_golden.golden_path(case).read_text()
    got = make_golden.run_case(case, engine, tmp_path / "run")
    assert got == want, f"{case} on {engine}: metrics.jsonl differs from its golden file"


CHILD = """import sys
sys.path.insert(0, {scripts!r})
import make_golden
from pathlib import Path
sys.stdout.write(make_golden.run_case({case!r}, "jax", Path({folder!r})))
"""


@pytest.mark.parametrize("case", DEFAULT_JAX)
def test_jax_run_at_xla_default_optimisation_is_golden(case, tmp_path):
    """The same bits when XLA optimises as it does for users (the suite itself does not)."""
    env = default_compile_env()
    assert not set(FAST_COMPILE) & set(env["XLA_FLAGS"].split())
    code = CHILD.format(scripts=str(make_golden.GOLDEN.parents[1] / "scripts"), case=case,
                        folder=str(tmp_path / "run"))
    child = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=env, timeout=600)
    assert child.returncode == 0, child.stderr[-3000:]
    assert child.stdout == make_golden.golden_path(case).read_text()


def test_golden_files_record_evolution():
    """Every golden file holds one line per generation, no timing, and columns that change
    from generation to generation (a frozen population would compare only its start)."""
    import json

    for case in make_golden.CASES:
        rows = [json.loads(line) for line in
                make_golden.golden_path(case).read_text().splitlines()]
        assert [r["generation"] for r in rows] == list(range(make_golden.GENERATIONS + 1))
        assert not set(make_golden.TIMING) & set(rows[0])
        changing = {k for k in rows[0] if k != "generation" and len({r[k] for r in rows}) > 1}
        assert changing, case
