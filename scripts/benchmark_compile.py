"""Benchmark the JAX engine's compile time for a GA generation, without and with the cache.

Each measurement is a new Python process that builds the run of ``--config`` (JAX engine) and
compiles the four programs of a generation (``Algorithm.compiled``: ask_init, ask, score,
tell) ahead of time for the run's shapes; it reports, per program, the seconds to trace and
lower it (or to load its traced program, ``antjax.program_cache``) and to compile it (wall
clock and the process's CPU seconds, which a loaded machine disturbs less), its StableHLO and
optimised-HLO sizes, and ``ready_s``: from the process's first line to all four programs
compiled, i.e. the moment generation 0 starts running.

Per repeat, two processes share a fresh persistent-cache folder (``antjax.compilation_cache``):
``cold`` traces and compiles everything (an empty cache), ``warm`` is the second process with
the same shapes, which loads the traced and the compiled programs from the cache.
``--source`` measures another checkout (e.g. an older commit exported with ``git archive``)
with the same script.

    python scripts/benchmark_compile.py --repeats 3 --out docs/benchmarks/compile.json
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from antjax.benchmarking import emit, machine

ROOT = Path(__file__).resolve().parent.parent

PROBE = r"""
import time
t_start, cpu_start = time.perf_counter(), time.process_time()
import json, sys
import jax
from jax import monitoring
from antjax.config import load_run
from antjax.evolve.registry import make_algorithm

hits = []
monitoring.register_event_listener(
    lambda event, **_: hits.append(event) if event == "/jax/compilation_cache/cache_hits" else None)
run = load_run(sys.argv[1], json.loads(sys.argv[2]))
alg = make_algorithm(run)
programs = alg.compiled()
t_imports = time.perf_counter() - t_start
calls = {}


def compile_call(name, *args):
    # trace once (or load the traced program): the output shapes feed the next call
    t0, c0 = time.perf_counter(), time.process_time()
    program = getattr(programs, name)
    traced = program.jitted(*args).trace(*args)
    lowered = traced.lower()
    t1, c1 = time.perf_counter(), time.process_time()
    compiled = lowered.compile()
    t2, c2 = time.perf_counter(), time.process_time()
    calls[name] = {"lower_s": t1 - t0, "compile_s": t2 - t1, "compile_cpu_s": c2 - c1,
                   "lower_cpu_s": c1 - c0, "program_loaded": program.loaded}
    if sys.argv[3] == "sizes":
        calls[name] |= {"stablehlo_chars": len(lowered.as_text()),
                        "hlo_chars": len(compiled.as_text())}
    return traced.out_info


population, pending = compile_call("ask_init", jax.random.key(0))
scores = compile_call("score", population, pending.scenarios)
state, _ = compile_call("tell", pending, population, scores)
compile_call("ask", state)
ready = time.perf_counter() - t_start
print(json.dumps({"imports_s": t_imports, "ready_s": ready,
                  "ready_cpu_s": time.process_time() - cpu_start,
                  "compile_s": sum(c["lower_s"] + c["compile_s"] for c in calls.values()),
                  "compile_cpu_s": sum(c["lower_cpu_s"] + c["compile_cpu_s"]
                                       for c in calls.values()),
                  "cache_hits": len(hits), "calls": calls}))
"""


def probe(source: Path, config: str, overrides: list[str], cache: str, sizes: bool) -> dict:
    """One fresh process's measurement (see the module docstring)."""
    env = {**os.environ, "PYTHONPATH": str(source), "ANTJAX_COMPILATION_CACHE": cache}
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", PROBE, config, json.dumps(overrides),
                          "sizes" if sizes else "-"], env=env, capture_output=True, text=True,
                         check=True, cwd=source)
    return json.loads(out.stdout.strip().splitlines()[-1])


def summary(rows: list[dict], key: str) -> dict:
    values = [r[key] for r in rows]
    return {"min": min(values), "median": statistics.median(values)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/paper.toml")
    ap.add_argument("--set", action="append", default=[], help="extra config overrides")
    ap.add_argument("--repeats", type=int, default=3, help="cold + warm process pairs")
    ap.add_argument("--source", default=str(ROOT), help="checkout to measure (PYTHONPATH)")
    ap.add_argument("--label", default="", help="what was measured (e.g. a commit)")
    ap.add_argument("--out")
    args = ap.parse_args()
    source = Path(args.source).resolve()
    overrides = ['evaluation.engine="jax"', *args.set]
    load = [os.getloadavg()[0]]
    cold, warm = [], []
    for r in range(args.repeats):
        with tempfile.TemporaryDirectory() as cache:
            cold.append(probe(source, args.config, overrides, cache, sizes=r == 0))
            warm.append(probe(source, args.config, overrides, cache, sizes=False))
        load.append(os.getloadavg()[0])
    emit({"benchmark": "compile", "config": args.config, "overrides": overrides,
          "label": args.label, "machine": machine(), "load_average_1min": load,
          "cold": cold, "warm": warm,
          "cold_compile_s": summary(cold, "compile_s"),
          "cold_compile_cpu_s": summary(cold, "compile_cpu_s"),
          "cold_ready_s": summary(cold, "ready_s"),
          "warm_ready_s": summary(warm, "ready_s")}, args.out)


if __name__ == "__main__":
    main()
