"""Fault injection for the crash tests: kill the process at a chosen write, on request only.

``ANTJAX_FAULT=WHERE:N`` in the environment makes the N-th :func:`fault_point` call with that
``WHERE`` kill the process with SIGKILL, the way a power cut or the OOM killer would:

- ``metrics``: while a line of ``metrics.jsonl`` is appended (half of a line is written
  first, as a full disk or a crash mid-write leaves it);
- ``checkpoint``: while a checkpoint is being saved (orbax's asynchronous write in flight).

Unset, as always outside the fault tests (``tests/test_faults.py``,
``scripts/fault_campaign.py``, through :mod:`antjax.evolve.crashtest`), a fault point reads
one environment variable and returns.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path

FAULT_ENV = "ANTJAX_FAULT"
_COUNTS: dict[str, int] = {}


def fault_point(where: str, path: Path) -> None:
    """Kill the process here if ``ANTJAX_FAULT`` asks for this call (see the module)."""
    name, _, count = os.environ.get(FAULT_ENV, "").partition(":")
    if name != where:
        return
    _COUNTS[where] = _COUNTS.get(where, 0) + 1
    if _COUNTS[where] != int(count or 1):
        return
    if where == "metrics":  # the crash tears the line being appended
        with open(path, "a") as fh:
            fh.write('{"generation": ')
            fh.flush()
    os.kill(os.getpid(), signal.SIGKILL)

