"""One JAX run over two processes (``jax.distributed`` with CPU collectives,
``antjax.evolve.processes``): the population sharded over both processes' devices gives the
single-process run bit for bit, started and resumed; process 0 alone writes the run folder,
and any other process that tries to write is refused."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import jax
import pytest
from tiny import TINY, tiny

from antjax.evolve import crashtest, processes
from antjax.evolve import folder as run_folder
from antjax.evolve import run as runs
from antjax.evolve.checkpoint import CheckpointStore

QUICK = Path(__file__).resolve().parents[1] / "configs" / "quick.toml"
RUN = [*TINY, "controller=\"fc\"", "evaluation.engine=\"auto\""]  # auto: JAX on 2 devices


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _two_processes(folder: Path, generations: int, resume: bool = False) -> list[dict]:
    """``antjax evolve`` as processes 0 and 1 of one run; each one's JSON result (after
    the lines Gloo prints when it connects)."""
    port, where = _free_port(), ["--resume", str(folder)] if resume else [str(QUICK), "--out",
                                                                         str(folder)]
    sets = [] if resume else [x for o in RUN for x in ("--set", o)]
    children = [subprocess.Popen(
        [sys.executable, "-m", "antjax", "evolve", *where, "--generations", str(generations),
         "--no-render", *sets, "--coordinator", f"127.0.0.1:{port}", "--num-processes", "2",
         "--process-id", str(i)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "JAX_PLATFORMS": "cpu"}) for i in (0, 1)]
    results = []
    for child in children:
        out, err = child.communicate(timeout=600)
        assert child.returncode == 0, err[-3000:]
        results.append(json.loads(out[out.index("\n{") + 1:] if out[0] != "{" else out))
    return results


def _single(folder: Path, generations: int) -> Path:
    runs.start(tiny("controller=\"fc\"", "evaluation.engine=\"auto\""), folder, generations,
               progress=None)
    return folder


def test_a_run_over_two_processes_is_the_single_process_run(tmp_path):
    """Two processes, 2 generations (a checkpoint every 2): metrics, checkpoint steps and the
    newest state's bytes equal one process's run; process 1 reports only which it was."""
    both = tmp_path / "both"
    results = _two_processes(both, 2)
    assert results[1] == {"run": str(both), "process": 1}
    assert results[0]["generation"] == 2
    assert crashtest.fingerprint(both) == crashtest.fingerprint(_single(tmp_path / "one", 2))
    assert not run_folder.lock_path(both).exists()


@pytest.mark.slow
def test_a_run_over_two_processes_resumes_as_the_single_process_run(tmp_path):
    """Started for 2 generations and resumed to 4 by two processes: the single-process
    4-generation run, byte for byte."""
    both = tmp_path / "both"
    _two_processes(both, 2)
    _two_processes(both, 4, resume=True)
    assert crashtest.fingerprint(both) == crashtest.fingerprint(_single(tmp_path / "one", 4))


@pytest.fixture
def second_process(monkeypatch):
    """This process seen as process 1 of 2."""
    monkeypatch.setattr(jax, "process_index", lambda: 1)
    monkeypatch.setattr(jax, "process_count", lambda: 2)


def test_a_second_process_may_not_write_a_run_folder(tmp_path, second_process):
    refused = "process 1 of 2 may not write .*: in a multi-process run only process 0 writes"
    writes = {
        "a file": lambda: run_folder.replace_text(tmp_path / "config.toml", "x"),
        "the log": lambda: run_folder.append_metrics(tmp_path, {"best": 1.0}, 0.5),
        "the lock": lambda: run_folder.locked(tmp_path / "run").__enter__(),
        "a checkpoint": lambda: CheckpointStore(tmp_path / "checkpoints").save(
            0, {"x": jax.numpy.zeros(2)}, {}),
    }
    for name, write in writes.items():
        with pytest.raises(PermissionError, match=refused):
            write()
        assert list(tmp_path.iterdir()) == [], name


IMPORT_EVERYTHING = """
import importlib, pkgutil, antjax
from jax._src import xla_bridge
for module in pkgutil.walk_packages(antjax.__path__, "antjax."):
    importlib.import_module(module.name)
    assert not xla_bridge.backends_are_initialized(), module.name
"""


def test_importing_antjax_never_starts_the_backend():
    """``jax.distributed.initialize`` must come before any JAX call that starts the backend,
    so no module of antjax may touch a device at import (an array constant built with
    ``jnp`` does): every module imported in a fresh interpreter leaves the backend unstarted."""
    child = subprocess.run([sys.executable, "-c", IMPORT_EVERYTHING], capture_output=True,
                           text=True, env={**os.environ, "JAX_PLATFORMS": "cpu"}, timeout=300)
    assert child.returncode == 0, child.stderr[-2000:]


def test_several_processes_refuse_bad_settings():
    with pytest.raises(ValueError, match="--num-processes = 1 is not allowed: must be >= 2"):
        processes.initialize("127.0.0.1:1234", 1, 0)
    with pytest.raises(ValueError, match=r"--process-id = 2 is not allowed: must be in \[0, 1\]"):
        processes.initialize("127.0.0.1:1234", 2, 2)
    with pytest.raises(ValueError, match="--coordinator = 'head' is not allowed: must be "
                                         "HOST:PORT"):
        processes.initialize("head", 2, 0)


def test_the_cli_wants_all_three_settings_of_several_processes(tmp_path, capsys):
    from antjax import cli

    rc = cli.main(["evolve", str(QUICK), "--out", str(tmp_path / "r"), "--num-processes", "2"])
    assert rc == 2
    assert capsys.readouterr().err.strip() == (
        "antjax: error: a run over several processes needs --coordinator, --num-processes "
        "and --process-id together")
    assert not (tmp_path / "r").exists()
