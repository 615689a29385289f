"""Shared bits of the benchmark scripts in scripts/: machine facts and JSON output."""

from __future__ import annotations

import json
import platform

import jax


def machine() -> dict:
    """Where a benchmark ran: platform, processor, JAX devices and version."""
    return {"platform": platform.platform(), "processor": platform.processor(),
            "devices": [str(d) for d in jax.devices()], "jax": jax.__version__}


def emit(results: dict, out: str | None) -> None:
    """Print ``results`` as JSON and also write it to ``out`` when given."""
    text = json.dumps(results, indent=2)
    print(text)
    if out:
        with open(out, "w") as fh:
            fh.write(text + "\n")
