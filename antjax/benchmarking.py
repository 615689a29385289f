"""Shared bits of the benchmark scripts in scripts/: machine facts and JSON output."""

from __future__ import annotations

import json
import os
import platform

import jax

from antjax.engine import choose


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo ("" where there is none): ``platform`` names
    only the kernel, which two machine classes of very different speed can share."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return ""


def machine() -> dict:
    """Where a benchmark ran: platform, processor and CPU model, CPU count, JAX devices and
    version, and numba's version and threads (the native engine) when it imports."""
    out = {"platform": platform.platform(), "processor": platform.processor(),
           "cpu_model": cpu_model(), "cpus": os.cpu_count(),
           "devices": [str(d) for d in jax.devices()], "jax": jax.__version__}
    if choose.native_available() is None:
        import numba

        out |= {"numba": numba.__version__, "numba_threads": numba.get_num_threads()}
    return out


def emit(results: dict, out: str | None) -> None:
    """Print ``results`` as JSON and also write it to ``out`` when given."""
    text = json.dumps(results, indent=2)
    print(text)
    if out:
        with open(out, "w") as fh:
            fh.write(text + "\n")
