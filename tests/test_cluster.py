"""A study's runs as Dask tasks (``antjax.experiments.cluster``) on a local cluster of two
worker processes: the same JSON and the same run folders as the serial study, byte for byte,
and a worker killed with SIGKILL while it evolves a run costs nothing but time."""

from __future__ import annotations

import io
import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")

from antjax.evolve import crashtest  # noqa: E402
from antjax.evolve import folder as run_folder  # noqa: E402
from antjax.experiments import cluster, paper  # noqa: E402
from antjax.experiments.study import Scale, Study  # noqa: E402

# FC: compiles in seconds in every worker; a checkpoint every generation, so a killed run
# resumes from the middle.
SCALE = Scale(seeds=2, generations=6, held_out=4,
              overrides=("controller=fc", "ga.population=4", "evaluation.scenarios=2",
                         "world.timesteps=12", "world.n_resources=12", "ga.checkpoint_every=1"))


@pytest.fixture(scope="module")
def client():
    c = cluster.connect(workers=2)
    yield c
    c.close()
    c.cluster.close()


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """Fig. 5 of a tiny study (1 robot, 2 seeds) run in this process."""
    mp = pytest.MonkeyPatch()
    mp.setattr(paper, "ROBOTS", (1,))
    out = tmp_path_factory.mktemp("serial")
    paper.run_experiment("fig5", Study(out, SCALE, config=None, progress=None))
    yield out
    mp.undo()


def _folders(out: Path) -> dict[str, dict]:
    """Every run folder of a study: its fingerprint (metrics without wall times, checkpoint
    steps, newest state's SHA-256), by path relative to the study."""
    return {str(f.relative_to(out)): crashtest.fingerprint(f)
            for f in sorted((out / "runs").glob("*/seed-*")) if f.is_dir()}  # not the locks


def test_a_study_on_a_local_cluster_equals_the_serial_study(serial, client, tmp_path,
                                                            monkeypatch):
    monkeypatch.setattr(paper, "ROBOTS", (1,))
    progress = io.StringIO()
    study = Study(tmp_path, SCALE, config=None, progress=progress, client=client)
    paper.run_experiment("fig5", study)
    text = (tmp_path / "fig5.json").read_text().replace(str(tmp_path), "OUT")
    assert text == (serial / "fig5.json").read_text().replace(str(serial), "OUT")
    assert _folders(tmp_path) == _folders(serial)
    done = [line for line in progress.getvalue().splitlines() if line.startswith("study: ")]
    assert len(done) == 2 and done[-1].startswith("study: 2/2 runs done")  # one per seed


def test_a_worker_killed_mid_run_is_replaced_and_its_run_resumed(serial, client, tmp_path,
                                                                 monkeypatch):
    """SIGKILL to the worker evolving a run once that run has a checkpoint: Dask runs the
    task again, which resumes the folder; every folder ends equal to the serial study's."""
    monkeypatch.setattr(paper, "ROBOTS", (1,))
    study = Study(tmp_path, SCALE, config=None, progress=None, client=client)
    killed = []

    def kill_the_first_that_checkpoints():
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and not killed:
            for folder in sorted((tmp_path / "runs").glob("*/seed-*")):
                lock = run_folder.lock_path(folder)
                try:
                    holder = json.loads(lock.read_text())
                except (OSError, ValueError):
                    continue
                if run_folder.is_run(folder) and run_folder.last_generation(folder) >= 1:
                    os.kill(holder["pid"], signal.SIGKILL)
                    killed.append((folder, run_folder.last_generation(folder)))
                    return
            time.sleep(0.02)

    watcher = threading.Thread(target=kill_the_first_that_checkpoints)
    watcher.start()
    study.evolve(paper.CONDITIONS["fig5"](study))
    watcher.join()
    assert killed, "no run was caught with a checkpoint in progress"
    assert killed[0][1] < SCALE.generations  # killed in the middle of its run
    assert _folders(tmp_path) == _folders(serial)


def test_a_run_finished_where_the_driver_cannot_see_it_is_one_clear_error(tmp_path,
                                                                          monkeypatch):
    """A worker whose ``--out`` is a disk of its own (here: a task that reports a finished
    run but writes nothing the driver sees) stops the study with one line, instead of the
    driver quietly evolving the run again."""
    from distributed import Client, LocalCluster

    def elsewhere(config, overrides, folder, generations):
        return {"folder": folder, "generations": generations, "evolved": generations + 1,
                "host": "node7"}

    monkeypatch.setattr(cluster, "evolve_run", elsewhere)  # threads of this process below
    with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as local, \
            Client(local) as threads:
        with pytest.raises(ValueError, match="a worker on node7 evolved .*seed-0 but this "
                                             "driver does not see it there: --out must be"):
            cluster.evolve_on(threads, [(None, [], tmp_path / "runs" / "base" / "seed-0", 3)],
                              None)
