"""How the suite compiles: XLA's backend optimisation off, and its older CPU fusion emitters.

The suite is compile-bound (thousands of small programs, each run a few times), and XLA's CPU
backend spends most of a compilation optimising and emitting code. Two flags cut it:

* ``--xla_backend_optimization_level=0`` (LLVM's optimisation off): the default run takes
  about a third less time;
* ``--xla_cpu_use_fusion_emitters=false`` (XLA's older loop emitters instead of its MLIR
  fusion emitters): a tiny JAX-engine evolution (`quick.toml`, P 8, S 3, T 40, 2 generations,
  no cache) took 12.7 s of CPU at level 0 and 9.1–9.4 s with this flag too (2-core AMD EPYC,
  JAX 0.10.2, 2026-12-24).

The recorded bits do not depend on either (SPEC §6.8: integer worlds, tissue sums exact on
the 1/128 grid), which the suite checks: every test runs with both, and the golden JAX run
(tests/test_golden.py) runs again in a child process with XLA's defaults, the ones users
compile with, against the same golden file.
"""

from __future__ import annotations

import os

FAST_COMPILE = ("--xla_backend_optimization_level=0", "--xla_cpu_use_fusion_emitters=false")
# ``jax.jit(..., compiler_options=OPTIMISED)``: XLA's default level for the few test programs
# whose running, not their compiling, is the cost (200 scanned mutation steps of 40 genomes:
# 10.4 s to run at level 0, 1.7 s at the default, 2 s to compile either way)
OPTIMISED = {"xla_backend_optimization_level": 2}


def with_fast_compile(flags: str) -> str:
    """``XLA_FLAGS`` ``flags`` with the suite's compile flags added (each kept if present)."""
    given = flags.split()
    return " ".join([*given, *(f for f in FAST_COMPILE if f not in given)])


def default_compile_env() -> dict[str, str]:
    """This process's environment with XLA's default compilation (for a child)."""
    flags = " ".join(f for f in os.environ.get("XLA_FLAGS", "").split() if f not in FAST_COMPILE)
    return {**os.environ, "XLA_FLAGS": flags}
