"""Benchmark the native engine's start-up: numba compilation in a fresh environment (empty
cache), loading the cache in a later process, and runs started one after another in one
process (a study's worker).

Each of the first two measurements is a new Python process that runs the native kernels once
on a tiny world and reports the seconds of that first call (the kernels' compilation, or
loading them from the cache), apart from the imports and JAX work before it.
``NUMBA_CACHE_DIR`` points at a temporary folder, so the first process starts from nothing.
The third is one process (numba's cache warm, JAX's compilation cache in a temporary folder)
that starts ``--runs`` runs of ``configs/paper.toml`` on the native engine, one seed each, and
reports the seconds of each ``start`` to its scored generation 0: the first traces and
compiles its programs, the later ones find the native ``score`` kept in the process
(``antjax.program_cache``) and the others in the caches.

    python scripts/benchmark_startup.py --out docs/benchmarks/startup.json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

from antjax.benchmarking import emit, machine

PROBE = r"""
import json, time
t0 = time.perf_counter()
import jax
import numpy as np
from antjax.config import WorldConfig
from antjax.engine import native
from antjax.engine.kernels import driver
from antjax.world.sim import reset
from antjax.world.state import WorldParams
params = WorldParams.from_config(WorldConfig(timesteps=2))
start = reset(params, jax.random.key(0))
buffers = np.asarray(native.world_buffer(params, start))[None]
arrays = native._world_arrays(params)
t1 = time.perf_counter()
native.run_host(driver.GIVEN, native.EMPTY, *arrays, buffers, np.zeros((1, 2, 4), np.int32),
                np.arange(12)[None], given=np.zeros((1, 2, 4), np.uint32))
t2 = time.perf_counter()
print(json.dumps({"imports_and_jax_s": t1 - t0, "first_native_call_s": t2 - t1}))
"""


RUNS_CONFIG = "configs/paper.toml"
RUNS = r"""
import json, sys, tempfile, time
from pathlib import Path
from antjax.config import load_run
from antjax.evolve import run as runs
seconds = []
with tempfile.TemporaryDirectory() as tmp:
    for seed in range(int(sys.argv[1])):
        run = load_run(sys.argv[2], [f"seed={seed}", 'evaluation.engine="native"'])
        t0 = time.perf_counter()
        runs.start(run, Path(tmp) / f"seed-{seed}", 0, progress=None)
        seconds.append(time.perf_counter() - t0)
print(json.dumps({"start_s": seconds}))
"""


def probe(cache: str, code: str = PROBE, *argv: str, env: dict | None = None) -> dict:
    """The JSON last printed by a new Python process running ``code`` with ``argv``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, **(env or {})}
    out = subprocess.run([sys.executable, "-c", code, *argv], env=env, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="later (cached) processes")
    ap.add_argument("--runs", type=int, default=3, help="runs started in one process")
    ap.add_argument("--out")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as xdg:
        fresh = probe(cache)
        later = [probe(cache) for _ in range(args.repeats)]
        in_one = probe(cache, RUNS, str(args.runs), RUNS_CONFIG,
                       env={"XDG_CACHE_HOME": xdg, "ANTJAX_COMPILATION_CACHE": "on"})
    emit({"benchmark": "startup", "machine": machine(), "fresh": fresh, "cached": later,
          "fresh_compile_s": fresh["first_native_call_s"],
          "cached_load_s": min(r["first_native_call_s"] for r in later),
          "runs_in_one_process": {"config": RUNS_CONFIG, **in_one,
                                  "later_start_s": min(in_one["start_s"][1:])}}, args.out)


if __name__ == "__main__":
    main()
