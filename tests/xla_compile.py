"""How the suite compiles: XLA's backend optimisation off.

The suite is compile-bound (hundreds of small programs, each run a few times), and XLA's CPU
backend spends most of a compilation optimising; with optimisation level 0 the default run
takes about a third less time. The recorded bits do not depend on it (SPEC §6.8: integer
worlds, tissue sums exact on the 1/128 grid), which the suite checks: every test runs at level
0, and the golden JAX run (tests/test_golden.py) runs again in a child process at XLA's
default level, the one users compile with, against the same golden file.
"""

from __future__ import annotations

import os

FAST_COMPILE = "--xla_backend_optimization_level=0"
# ``jax.jit(..., compiler_options=OPTIMISED)``: XLA's default level for the few test programs
# whose running, not their compiling, is the cost (200 scanned mutation steps of 40 genomes:
# 10.4 s to run at level 0, 1.7 s at the default, 2 s to compile either way)
OPTIMISED = {"xla_backend_optimization_level": 2}


def with_fast_compile(flags: str) -> str:
    """``XLA_FLAGS`` ``flags`` with the suite's optimisation level added (kept if present)."""
    return flags if FAST_COMPILE in flags.split() else f"{flags} {FAST_COMPILE}".strip()


def default_compile_env() -> dict[str, str]:
    """This process's environment with XLA's default optimisation level (for a child)."""
    flags = " ".join(f for f in os.environ.get("XLA_FLAGS", "").split() if f != FAST_COMPILE)
    return {**os.environ, "XLA_FLAGS": flags}
