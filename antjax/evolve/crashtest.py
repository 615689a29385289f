"""The crash-test harness: run ``antjax evolve`` in a child process with a fault armed
(:mod:`antjax.evolve.faults`), and fingerprint a run folder's result, which a resumed folder
must share with the run that was never interrupted. Used by ``tests/test_faults.py`` and
``scripts/fault_campaign.py``."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import jax
import numpy as np

from antjax.evolve import folder as run_folder
from antjax.evolve.checkpoint import Document
from antjax.evolve.faults import FAULT_ENV
from antjax.evolve.run import open_run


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
