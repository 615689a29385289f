"""Crash tests (issue 12): a run killed with SIGKILL during a checkpoint save or during a
metrics write resumes to exactly the run that was never interrupted (metrics, checkpoint
steps, newest state). The kills come from the fault-injection hook of
:mod:`antjax.evolve.faults` in a child ``antjax evolve``; the wider campaign is
``scripts/fault_campaign.py`` (docs/reliability.md)."""

from __future__ import annotations

import signal
import warnings

import pytest
from tiny import TINY

from antjax.config import load_run, to_toml
from antjax.evolve import crashtest
from antjax.evolve import run as runs

GENERATIONS = 5


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    base = tmp_path_factory.mktemp("faults")
    config = base / "tiny.toml"
    config.write_text(to_toml(load_run(None, TINY).to_dict()))
    runs.start(load_run(config), base / "straight", GENERATIONS, progress=None)
    return config, crashtest.fingerprint(base / "straight")


@pytest.mark.parametrize("fault", [
    "checkpoint:2",  # the save of generation 2, its write in flight
    "metrics:4",  # generation 3's line, half written
])
def test_a_killed_run_resumes_to_the_uninterrupted_result(straight, tmp_path, fault):
    config, want = straight
    folder = tmp_path / "killed"
    status = crashtest.killed_run(config, folder, GENERATIONS, fault)  # shares the cache
    assert status == -signal.SIGKILL
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the torn line's warning
        runs.resume(folder, GENERATIONS, progress=None)
    assert crashtest.fingerprint(folder) == want
