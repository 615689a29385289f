"""The scripts and the pages they write: every script starts, the generated pages of docs/ are
what their generators make of the committed JSON (numbers in the docs come from files, never by
hand), and the benchmarks' own probes still run against the library they measure."""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "scripts"


def _script(name: str):
    """The module of scripts/NAME.py (its ``main`` not run)."""
    spec = importlib.util.spec_from_file_location(f"script_{name}", SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", sorted(p.stem for p in SCRIPTS.glob("*.py")
                                        if "argparse" in p.read_text()))
def test_every_script_answers_help(name, monkeypatch, capsys):
    """Imports resolve and the command line parses (a renamed import or option fails here)."""
    monkeypatch.setattr(sys, "argv", [f"{name}.py", "--help"])
    with pytest.raises(SystemExit) as done:
        _script(name).main()
    assert done.value.code == 0 and "usage:" in capsys.readouterr().out


def test_results_page_is_what_its_json_renders(tmp_path):
    """docs/results.md = ``results_report`` of the JSON in docs/figures (no results folder: the
    committed copies only). Fails when the page is edited by hand or the report code changes
    without the page being regenerated (``python scripts/results_report.py``)."""
    figures = tmp_path / "figures"
    shutil.copytree(ROOT / "docs" / "figures", figures)
    out = tmp_path / "results.md"
    args = ["--results", str(tmp_path / "no-results"), "--figures", str(figures),
            "--out", str(out)]
    assert _script("results_report").main(args) == 0
    assert out.read_text() == (ROOT / "docs" / "results.md").read_text()


def test_performance_page_is_what_its_json_renders():
    """The engine section of docs/performance.md = ``perf_report.report()`` of
    docs/benchmarks/*.json (regenerate with ``python scripts/perf_report.py``)."""
    perf = _script("perf_report")
    text = (ROOT / "docs" / "performance.md").read_text()
    section = text.split(perf.BEGIN)[1].split(perf.END)[0]
    assert section == f"\n{perf.report()}\n"


def test_startup_probe_runs_against_the_kernels():
    """benchmark_startup's probe calls the native engine's internals directly; it broke once
    when their arguments changed. Run it as the benchmark does (the numba cache as it is)."""
    probe = _script("benchmark_startup").PROBE
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert set(out) == {"imports_and_jax_s", "first_native_call_s"}
    assert all(v > 0 for v in out.values())


def test_experiment_script_evolves_all_named_experiments_before_summarising(tmp_path,
                                                                             monkeypatch):
    """``experiment.py fig9 fig5``: one pass over the free runs of both experiments' conditions
    (each with its own seeds) comes first, then each experiment in the order named."""
    script = _script("experiment")
    calls = []

    class Recording:
        def __init__(self, out, *args, **kwargs):
            self.out, self.name = Path(out), None

        def for_experiment(self, name):
            view = Recording(self.out)
            view.name = name
            return view

        def evolve(self, conditions):
            calls.append(("evolve", self.name, conditions))

    monkeypatch.setattr(script, "Study", Recording)
    monkeypatch.setattr(script, "run_experiment", lambda name, study: calls.append(("run", name)))
    assert script.main(["fig9", "fig5", "--out", str(tmp_path), "--quiet"]) == 0
    experiments = script.EXPERIMENTS
    assert calls == [("evolve", "fig9", experiments["fig9"].conditions(None)),
                     ("evolve", "fig5", experiments["fig5"].conditions(None)),
                     ("run", "fig9"), ("run", "fig5")]


def test_the_native_benchmarks_kernel_clock_times_the_kernel_the_engine_runs(monkeypatch):
    """scripts/benchmark_native.py's clock stands in for ``driver.episodes``: the engine's
    calls (its first-call compile under the lock included) go through it and are timed."""
    from native_world import probe_call

    from antjax.engine.kernels import driver

    monkeypatch.setattr(driver, "episodes", driver.episodes)  # restored after the test
    clock = _script("benchmark_native").KernelClock()
    probe_call()
    assert driver.episodes is clock and clock.signatures and clock.seconds > 0


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc) on this machine")
def test_the_c_twin_of_the_world_computes_the_native_engines_bits(capsys):
    """scripts/world_twin.c, built with the constants of the Python modules, ends the C twin
    benchmark's random episodes in the native engine's final worlds, every bit: the speed it
    reports is the speed of the same world (a change to ``act`` that the twin lacks fails)."""
    results = _script("benchmark_c_twin").main(["--worlds", "24", "--repeats", "1"])
    capsys.readouterr()
    assert results["same_bits"] is True
    assert results["c"]["robot_steps_per_s"] > 0 and results["numba"]["robot_steps_per_s"] > 0


def test_suite_seconds_sums_each_test_files_cases(tmp_path):
    """A hand-made junit report: a file's seconds are the sum of its cases (a test class's
    included), heaviest file first; a report of other tests is refused by name; the committed
    table names only test files that exist."""
    report = tmp_path / "suite.xml"
    report.write_text(
        '<testsuites><testsuite name="pytest">'
        '<testcase classname="tests.test_a" name="one" time="1.25"/>'
        '<testcase classname="tests.test_b.TestB" name="two" time="3.0"/>'
        '<testcase classname="tests.test_a" name="three" time="0.5"/>'
        '</testsuite></testsuites>')
    table = _script("suite_seconds").file_seconds(report)
    assert list(table.items()) == [("test_b.py", 3.0), ("test_a.py", 1.8)]
    report.write_text('<testsuites><testcase classname="other.suite" name="x" time="1"/>'
                      '</testsuites>')
    with pytest.raises(ValueError, match="classname 'other.suite' names no test_"):
        _script("suite_seconds").file_seconds(report)
    committed = json.loads((ROOT / "tests" / "file_seconds.json").read_text())
    assert set(committed) <= {p.name for p in (ROOT / "tests").glob("test_*.py")}
