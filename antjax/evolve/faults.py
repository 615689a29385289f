"""Fault injection for the crash tests: kill the process at a chosen write, on request only.

``ANTJAX_FAULT=WHERE:N`` in the environment makes the N-th :func:`fault_point` call with that
``WHERE`` kill the process with SIGKILL, the way a power cut or the OOM killer would:

- ``metrics``: while a line of ``metrics.jsonl`` is appended (half of a line is written
  first, as a full disk or a crash mid-write leaves it);
- ``checkpoint``: while a checkpoint is being saved (orbax's asynchronous write in flight).

Unset, as always outside the fault tests (``tests/test_faults.py``,
``scripts/fault_campaign.py``), a fault point reads one environment variable and returns.
:func:`killed_run` runs the CLI in a child process with a fault armed; :func:`fingerprint`
is what a resumed folder must share with the run that was never interrupted.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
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


def killed_run(config: Path, folder: Path, generations: int, fault: str,
               env: dict | None = None, timeout: float = 900) -> int:
    """Start a run with ``antjax evolve CONFIG --out FOLDER`` in a child process with
    ``ANTJAX_FAULT=fault``; its exit status (``-SIGKILL`` when the fault fired)."""
    command = [sys.executable, "-m", "antjax", "evolve", str(config), "--out", str(folder),
               "--generations", str(generations), "--no-render"]
    child_env = {**os.environ, **(env or {}), FAULT_ENV: fault}
    return subprocess.run(command, env=child_env, capture_output=True, timeout=timeout
                          ).returncode


def fingerprint(folder: Path) -> dict:
    """What a run folder's result is: its metrics lines (wall times left out), its checkpoint
    steps and a SHA-256 of its newest checkpoint's state (NEAT: of its JSON document)."""
    import jax  # here: the fault points above are imported by every writer, cheaply
    import numpy as np

    from antjax.evolve import folder as run_folder
    from antjax.evolve.checkpoint import Document
    from antjax.evolve.run import open_run

    lines = [{k: v for k, v in json.loads(line).items() if k != "seconds"}
             for line in (folder / run_folder.METRICS_FILE).read_text().splitlines()]
    r = open_run(folder)
    state = r.load_latest()
    h = hashlib.sha256()
    if r.algorithm.like() is Document:
        h.update(Document(r.algorithm.encode(state)).canonical())
    else:
        for leaf in jax.tree_util.tree_leaves(state):
            if jax.dtypes.issubdtype(leaf.dtype, jax.dtypes.prng_key):
                leaf = jax.random.key_data(leaf)
            h.update(np.asarray(leaf).tobytes())
    return {"metrics": lines, "steps": r.store.steps(), "state_sha256": h.hexdigest()}
