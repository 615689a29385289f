"""Benchmark the native world against a hand-written C twin of it, on this machine.

``scripts/world_twin.c`` is the native world's actuation (``antjax.engine.kernels.world.act``
in the driver's loop with behaviour bits given per step) written in C; this script builds it
(``--cc``, default ``cc``, with -O3 -march=native and OpenMP, every constant passed from the
Python modules that own it), gives it the episodes of ``benchmark_world.py``'s native row
(random bits and robot orders, 4 robots × 300 steps), checks that its final worlds equal the
native engine's bit for bit, then times both kernels alone on the same inputs with the same
thread count (the twin's loop inside its process; numba's ``run_host`` on host arrays made
once), alternating (the machine's speed drifts), best and median of each. The question it answers:
how far the numba kernel is from what C reaches on this machine (issue 23's world target).

    python scripts/benchmark_c_twin.py --out docs/benchmarks/c_twin.json
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jax
import numba
import numpy as np

from antjax.benchmarking import emit, machine
from antjax.config import WorldConfig
from antjax.encoding import COUNTERS
from antjax.engine import native
from antjax.engine.kernels import world as kworld

sys.path.insert(0, str(Path(__file__).resolve().parent))  # benchmark_world, beside this file
SOURCE = Path(__file__).with_name("world_twin.c")
FLAGS = ("-O3", "-march=native", "-fopenmp")
# the names ``act`` compiles in, read from kernels.world (which imports them from their owners)
CONSTANTS = ("W_WIDTH", "W_HEIGHT", "W_ROBOTS", "W_CAPACITY", "W_X0", "W_Y0", "W_X1", "W_Y1",
             "W_HANDOFFS", "W_RELAYS", "W_RING", "G_FORWARD", "G_RIGHT", "G_FRONT", "FAR",
             "UNIT_SHIFT", "OFFERED", "MAX_ROBOTS", "NO_LOAD", "RELAY_MIN", "DUMP",
             "N_MEMORY_BITS")


def defines() -> list[str]:
    """-D flags for every constant of the twin, and the counters' indices."""
    values = {name: int(getattr(kworld, name)) for name in CONSTANTS}
    values |= {name.upper(): k for k, name in enumerate(COUNTERS)}
    return [f"-D{name}={value}" for name, value in values.items()]


def build(cc: str, folder: Path) -> tuple[Path, str]:
    """The twin compiled into ``folder``; (its path, the compiler's version line)."""
    if shutil.which(cc) is None:
        raise SystemExit(f"--cc {cc}: no such C compiler on PATH (the twin needs one with "
                         f"OpenMP, e.g. gcc)")
    exe = folder / "world_twin"
    subprocess.run([cc, *FLAGS, *defines(), "-o", str(exe), str(SOURCE)], check=True)
    version = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout
    return exe, version.splitlines()[0]


def write_inputs(folder: Path, params, run: dict) -> None:
    """The twin's *.bin inputs (int32 / uint32, C order) for ``native.given_run``'s episodes
    ``run`` (the very arrays the numba kernel is given)."""
    worlds, length = run["start"].shape
    n_steps, n = run["orders"].shape[1:]
    rows, n_rows, set_last = native.motion_rows(run["behaviour_orders"])
    geo = native.geometry_table(params.sonar_range)
    occ, rx, *_, cnt, _ = kworld.layout(params.height * params.width, n)
    set_mask = sum(int(on) << bit for bit, on in enumerate(set_last[0]))
    meta = [worlds, length, n_steps, n, geo.shape[1], n_rows, set_mask, occ, rx, cnt]
    arrays = {"meta": meta, "wc": run["wc"], "geo": geo, "rows": rows[0],
              "start": run["start"], "orders": run["orders"], "given": run["given"]}
    for name, a in arrays.items():
        dtype = np.uint32 if name == "given" else np.int32
        np.ascontiguousarray(np.asarray(a), dtype).tofile(folder / f"{name}.bin")


def same_worlds(a, b) -> bool:
    """Whether two ``WorldState`` batches are equal in every leaf."""
    pairs = zip(jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b), strict=True)
    return all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in pairs)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=5, help="timed runs of each, alternating")
    ap.add_argument("--cc", default="cc", help="C compiler with OpenMP (gcc, clang)")
    ap.add_argument("--out", help="also write the JSON here")
    args = ap.parse_args(argv)
    from benchmark_world import random_episodes

    cfg = WorldConfig(n_robots=4, timesteps=300)
    params, start, bits, orders = random_episodes(cfg, args.worlds)
    threads = numba.get_num_threads()
    env = os.environ | {"OMP_NUM_THREADS": str(threads)}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        exe, compiler = build(args.cc, folder)
        run = native.given_run(params, start, bits, orders)
        write_inputs(folder, params, run)
        reference = native.rollout_given(params, start, bits, orders)  # also compiles numba

        def twin() -> float:
            out = subprocess.run([str(exe), tmp, "1"], capture_output=True, text=True,
                                 env=env, check=True)
            return json.loads(out.stdout)["run_s_best"]

        def numba_run() -> float:
            t0 = time.perf_counter()
            native.run_host(**run)
            return time.perf_counter() - t0

        twin()  # warm-up: page cache, CPU frequency
        c_times, numba_times = [], []
        for _ in range(args.repeats):
            c_times.append(twin())
            numba_times.append(numba_run())
        final = np.fromfile(folder / "final.bin", np.int32).reshape(args.worlds, -1)
    got = native.state_from_buffers(params, final, np.asarray(start.t) + cfg.timesteps,
                                    np.asarray(start.total_units))
    robot_steps = args.worlds * cfg.n_robots * cfg.timesteps

    def row(times: list[float]) -> dict:
        return {"run_s_best": min(times), "run_s_median": statistics.median(times),
                "robot_steps_per_s": robot_steps / min(times)}

    c, nb = row(c_times), row(numba_times)
    results = {"benchmark": "c_twin", "machine": machine(), "worlds": args.worlds,
               "config": {"n_robots": cfg.n_robots, "timesteps": cfg.timesteps,
                          "behaviours": cfg.behaviours},
               "threads": threads, "compiler": compiler, "flags": list(FLAGS),
               "same_bits": same_worlds(got, reference), "c": c, "numba": nb,
               "numba_over_c": nb["robot_steps_per_s"] / c["robot_steps_per_s"]}
    emit(results, args.out)
    return results


if __name__ == "__main__":
    main()
