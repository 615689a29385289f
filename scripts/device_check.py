"""The accelerator check: tests, benchmarks and a CPU comparison in one run, one JSON.

Run by ``scripts/device_check.sh`` on a machine with a GPU (under 5 minutes on an H100), or on
a CPU with ``--small`` as a dry run of the script itself. Steps, each timed, each recorded
even when it fails:

1. ``plan``: ``antjax evolve configs/paper.toml --dry-run`` (engine, chunking, memory);
2. ``same_run``: a small JAX-engine run's per-generation metrics, and the per-individual
   scores of a mutated population, against the CPU's for the same seed and the same code
   (a ``JAX_PLATFORMS=cpu`` process of this script, run alongside): ``identical`` means
   bit-identical;
3. ``generation``: the paper generation on the JAX engine (``scripts/benchmark.py``'s
   ``bench_generation``) and its compile time (``scripts/benchmark_compile.py``'s probe,
   cold and warm cache);
4. ``world``: the JAX world alone at 10,000 and 100,000 worlds (``scripts/benchmark_world.py``);
5. ``tests``: the parity and resume tests that matter on a device (``TESTS``), pytest in one
   process on the default backend (``JAX_PLATFORMS`` unset), JUnit counts.

    bash scripts/device_check.sh                       # on the GPU machine: JSON to $OUT
    python scripts/device_check.py --small --out docs/benchmarks/device_check_cpu_dry_run.json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import traceback
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))

TESTS = ["tests/test_population_form.py", "tests/test_same_on_every_device.py",
         "tests/test_robot_unroll.py",
         "tests/test_tissue_parity.py",
         "tests/test_world_parity.py::test_jax_matches_reference_every_step[4-3-basis]",
         "tests/test_world_parity.py::test_jax_matches_reference_every_step[16-1-primitives]",
         "tests/test_native_engine.py::test_native_episodes_equal_jax_episodes[ant-basis]",
         "tests/test_memory.py::test_chunked_equals_unchunked",
         "tests/test_evolve.py::test_resume_equals_uninterrupted_run"]
# Step 4's run: small enough for a CPU, every part of a generation (ANT, GA, JAX engine).
SAME_RUN = ["ga.population=16", "evaluation.scenarios=8", "world.timesteps=100",
            "ga.tournament=0.2", 'evaluation.engine="jax"', "seed=3"]
SAME_RUN_GENERATIONS = 3
ROBOT_UNROLLS = (1, 4)  # the world benchmarked with its robot loop rolled and unrolled
MUTATIONS = 12
SIZES = {"full": {"worlds": [10_000, 100_000], "generation": []},
         "small": {"worlds": [1_000, 10_000],
                   "generation": ["ga.population=20", "evaluation.scenarios=20"]}}


def timed(name: str, results: dict, fn) -> None:
    """Run one step; its result (or its error) and its seconds go into ``results[name]``."""
    t0 = time.perf_counter()
    try:
        results[name] = {"ok": True, **fn()}
    except Exception as err:  # a failed step is recorded; the others still run
        results[name] = {"ok": False, "error": f"{type(err).__name__}: {err}",
                         "traceback": traceback.format_exc()[-4000:]}
    results[name]["seconds"] = time.perf_counter() - t0
    print(f"device_check: {name} {'ok' if results[name]['ok'] else 'FAILED'} "
          f"({results[name]['seconds']:.0f} s)", file=sys.stderr, flush=True)


def run_tests(out_dir: Path, timeout_s: int) -> dict:
    xml = out_dir / "device_check_tests.xml"
    env = {k: v for k, v in os.environ.items() if k != "JAX_PLATFORMS"}
    env |= {"XLA_PYTHON_CLIENT_PREALLOCATE": "false", "PYTHONPATH": str(ROOT)}
    try:
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "0", "-p",
                               "no:cacheprovider", f"--junitxml={xml}", *TESTS], cwd=ROOT,
                              env=env, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired as err:
        raise RuntimeError(f"the tests ran past {timeout_s} s (--tests-timeout)") from err
    suite = ET.parse(xml).getroot()
    suite = suite if suite.tag == "testsuite" else suite[0]
    counts = {k: int(suite.get(k, 0)) for k in ("tests", "failures", "errors", "skipped")}
    failed = [f"{c.get('classname')}::{c.get('name')}" for c in suite.iter("testcase")
              if c.find("failure") is not None or c.find("error") is not None]
    return {"passed": proc.returncode == 0, "returncode": proc.returncode, "counts": counts,
            "failed": failed, "tail": proc.stdout[-2000:], "files": TESTS}


def run_generation(overrides: list[str], cache: Path) -> dict:
    """Compile-time probes (cold, then warm on the fresh cache folder ``cache``), then the
    generation benchmark in this process on that cache (its start-up loads the programs
    instead of compiling them a third time; JAX keeps the folder for the process's later
    programs)."""
    import benchmark
    import benchmark_compile
    import jax

    overrides = overrides + ['evaluation.engine="jax"']
    probes = [benchmark_compile.probe(ROOT, "configs/paper.toml", overrides, str(cache),
                                      sizes=False) for _ in range(2)]
    jax.config.update("jax_compilation_cache_dir", str(cache))
    row = benchmark.bench_generation("configs/paper.toml", overrides, 3)
    return {"generation": row, "startup_from_cache": True, "compile_cold": probes[0],
            "compile_warm": probes[1]}


def run_world(worlds: list[int]) -> dict:
    import benchmark_world

    from antjax.config import WorldConfig

    cfg = WorldConfig(n_robots=4, timesteps=300)
    return {"jax": [benchmark_world.bench_jax(cfg, n, 3, unroll) for n in worlds
                    for unroll in ROBOT_UNROLLS]}


def same_run_metrics() -> dict:
    """``run``: per-generation metrics (``seconds`` left out) of the SAME_RUN run; ``scores``:
    the per-individual metrics of its initial population after MUTATIONS rounds of mutation
    (larger tissues that move, collide and deliver), scored on 300-step episodes."""
    import jax

    from antjax.config import load_run
    from antjax.evolve import folder as run_folder
    from antjax.evolve import run as runs
    from antjax.evolve.registry import make_algorithm

    config = load_run("configs/paper.toml", SAME_RUN)
    with tempfile.TemporaryDirectory() as tmp:
        runs.start(config, Path(tmp) / "run", SAME_RUN_GENERATIONS, progress=None)
        lines = (Path(tmp) / "run" / run_folder.METRICS_FILE).read_text().splitlines()
    alg = make_algorithm(load_run("configs/paper.toml", [*SAME_RUN, "world.timesteps=300"]))
    population, pending = jax.jit(alg.ask_init)(jax.random.key(config.seed))
    mutate = jax.jit(jax.vmap(alg.controller.mutate))
    for key in jax.random.split(jax.random.key(1), MUTATIONS):
        population = mutate(jax.random.split(key, config.ga.population), population)
    scores = jax.jit(alg.score)(population, pending.scenarios)
    return {"run": [{k: v for k, v in json.loads(line).items() if k != "seconds"}
                    for line in lines],
            "scores": {k: [float(x) for x in v] for k, v in sorted(scores.items())}}


def compare_same_run(out_dir: Path) -> dict:
    """The device's ``same_run_metrics`` against the CPU's, computed at the same time by a
    ``JAX_PLATFORMS=cpu`` process of this script on the same code (``--write-reference``)."""
    import jax

    cpu_file = out_dir / "device_check_cpu_reference.json"
    env = {**os.environ, "JAX_PLATFORMS": "cpu"}
    cpu = subprocess.Popen([sys.executable, __file__, "--write-reference", str(cpu_file)],
                           cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True)
    mine = same_run_metrics()
    _, err = cpu.communicate()
    if cpu.returncode:
        raise RuntimeError(f"the CPU reference failed: {err[-1000:]}")
    reference = json.loads(cpu_file.read_text())
    diffs = [{"generation": a.get("generation"), "key": k, "device": a.get(k), "cpu": b.get(k)}
             for a, b in zip(mine["run"], reference["run"], strict=False)
             for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    diffs += [{"scores": k, "individuals": [i for i, (a, b) in enumerate(zip(
        mine["scores"][k], reference["scores"].get(k, []), strict=False)) if a != b]}
              for k in sorted(set(mine["scores"]) | set(reference["scores"]))
              if mine["scores"].get(k) != reference["scores"].get(k)]
    return {"identical": not diffs and len(mine["run"]) == len(reference["run"]),
            "backend": jax.default_backend(), "reference_backend": reference["backend"],
            "overrides": SAME_RUN, "generations": len(mine["run"]),
            "fitness": mine["scores"]["fitness"], "differences": diffs[:20]}


def plan() -> dict:
    from antjax.config import load_run
    from antjax.evolve.plan import dry_run

    return dry_run(load_run("configs/paper.toml"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="JSON path (default $OUT/device_check.json)")
    ap.add_argument("--small", action="store_true", help="CPU dry run: smaller sizes")
    ap.add_argument("--skip", nargs="*", default=[], choices=["tests", "generation", "world",
                                                              "same_run", "plan"])
    ap.add_argument("--tests-timeout", type=int, default=120, help="seconds for the tests")
    ap.add_argument("--write-reference", metavar="PATH",
                    help="only write step 2's metrics (the CPU reference) to PATH")
    args = ap.parse_args()
    os.chdir(ROOT)
    # compile times are measured: no persistent cache in this process (the probes of
    # scripts/benchmark_compile.py get their own)
    os.environ["ANTJAX_COMPILATION_CACHE"] = "off"
    import jax

    from antjax.benchmarking import emit, machine

    if args.write_reference:
        emit({"backend": jax.default_backend(), "overrides": SAME_RUN, "machine": machine(),
              **same_run_metrics()}, args.write_reference)
        return
    if not args.out and not os.environ.get("OUT"):
        raise SystemExit("give --out PATH or set $OUT")
    out = Path(args.out or Path(os.environ["OUT"]) / "device_check.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    sizes = SIZES["small" if args.small else "full"]
    results = {"benchmark": "device_check", "backend": jax.default_backend(),
               "cpu_dry_run": jax.default_backend() == "cpu", "sizes": sizes,
               "machine": machine(), "load_average_1min": os.getloadavg()[0]}
    # the headline figures first, the tests last
    scratch = Path(tempfile.mkdtemp(prefix="device_check-"))  # the steps' side files
    steps = {"plan": plan, "same_run": lambda: compare_same_run(scratch),
             "generation": lambda: run_generation(sizes["generation"], scratch / "jax-cache"),
             "world": lambda: run_world(sizes["worlds"]),
             "tests": lambda: run_tests(scratch, args.tests_timeout)}
    for name, fn in steps.items():
        if name not in args.skip:
            timed(name, results, fn)
    emit(results, str(out))


if __name__ == "__main__":
    main()
