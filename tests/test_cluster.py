"""A study's runs as Dask tasks (``antjax.experiments.cluster``) on a local cluster of two
worker processes: the same JSON and the same run folders as the serial study, byte for byte,
and a worker killed with SIGKILL while it evolves a run costs nothing but time. One run's
population scored in chunks on the same workers (``antjax.engine.placement``): the same
metrics as scoring it in this process, a killed worker included."""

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

from distributed import get_task_stream  # noqa: E402
from tiny import metrics_lines, tiny  # noqa: E402

from antjax.engine import placement  # noqa: E402
from antjax.evolve import crashtest  # noqa: E402
from antjax.evolve import folder as run_folder  # noqa: E402
from antjax.evolve import run as runs  # noqa: E402
from antjax.experiments import cluster, registry  # noqa: E402
from antjax.experiments.paper import settings  # noqa: E402
from antjax.experiments.study import Scale, Study  # noqa: E402

QUICK = Path(__file__).resolve().parents[1] / "configs" / "quick.toml"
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
    mp.setattr(settings, "ROBOTS", (1,))
    out = tmp_path_factory.mktemp("serial")
    registry.run_experiment("fig5", Study(out, SCALE, config=None, progress=None))
    yield out
    mp.undo()


def _folders(out: Path) -> dict[str, dict]:
    """Every run folder of a study: its fingerprint (metrics without wall times, checkpoint
    steps, newest state's SHA-256), by path relative to the study."""
    return {str(f.relative_to(out)): crashtest.fingerprint(f)
            for f in sorted((out / "runs").glob("*/seed-*")) if f.is_dir()}  # not the locks


def test_a_study_on_a_local_cluster_equals_the_serial_study(serial, client, tmp_path,
                                                            monkeypatch):
    monkeypatch.setattr(settings, "ROBOTS", (1,))
    progress = io.StringIO()
    study = Study(tmp_path, SCALE, config=None, progress=progress, client=client)
    registry.run_experiment("fig5", study)
    text = (tmp_path / "fig5.json").read_text().replace(str(tmp_path), "OUT")
    assert text == (serial / "fig5.json").read_text().replace(str(serial), "OUT")
    assert _folders(tmp_path) == _folders(serial)
    done = [line for line in progress.getvalue().splitlines() if line.startswith("study: ")]
    assert len(done) == 2 and done[-1].startswith("study: 2/2 runs done")  # one per seed


def test_a_worker_killed_mid_run_is_replaced_and_its_run_resumed(serial, client, tmp_path,
                                                                 monkeypatch):
    """SIGKILL to the worker evolving a run once that run has a checkpoint: Dask runs the
    task again, which resumes the folder; every folder ends equal to the serial study's."""
    monkeypatch.setattr(settings, "ROBOTS", (1,))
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
    study.evolve(registry.EXPERIMENTS["fig5"].conditions(study))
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


# ------------------------------------------------------- one run's population on the cluster

def _spread_config(*extra: str):
    """A tiny native-engine run whose robots do something (150 steps; 9 individuals: an odd
    population, so the two chunks differ in size)."""
    return tiny('evaluation.engine="native"', "world.timesteps=150", "ga.population=9", *extra)


def _acted(folder) -> float:
    """What the robots of a run did: its mean fitness and the best individuals' attempted
    pick-ups and dumps, summed over its generations (0 would make equal metrics say
    nothing)."""
    return sum(r["mean_fitness"] + r["best_attempted"] for r in metrics_lines(folder))


@pytest.mark.parametrize("extra", [
    ["controller=fc"],
    # the golden run's size (16 individuals): its tissues deliver units from generation 2 on
    ['world.behaviours="primitives"', "cues.evolve=true", "ga.population=16"]],
    ids=["fc", "ant-cues"])
def test_a_population_scored_on_the_cluster_equals_one_scored_here(client, tmp_path, extra):
    """Each generation's scoring in chunks on two workers (co-evolved cues: a world per
    individual, sliced with it) gives the run of this process bit for bit."""
    cfg = _spread_config(*extra)
    runs.start(cfg, tmp_path / "here", 3, progress=None)
    with get_task_stream(client) as tasks, placement.spread(client):
        runs.start(cfg, tmp_path / "there", 3, progress=None)
    assert metrics_lines(tmp_path / "there") == metrics_lines(tmp_path / "here")
    assert _acted(tmp_path / "here") > 0
    chunks = [t for t in tasks.data if t["key"].startswith("chunk_counts")]
    assert len(chunks) == 4 * 2  # generations 0..3, a chunk per worker
    assert len({t["worker"] for t in chunks}) == 2


def test_a_worker_killed_while_it_scores_a_chunk_costs_nothing_but_time(client, tmp_path):
    """SIGKILL to a worker process while the generations' chunks are being scored: Dask
    scores the chunk again elsewhere (a chunk is a pure function of its arrays) and the run
    is the run of this process."""
    cfg = _spread_config("controller=fc", "ga.population=31", "evaluation.scenarios=6")
    runs.start(cfg, tmp_path / "here", 4, progress=None)
    pids = set(client.run(os.getpid).values())
    killed = []

    def kill_one_busy_worker():
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and not killed:
            busy = [w for w, keys in client.processing().items()
                    if any(str(k).startswith("chunk_counts") for k in keys)]
            if busy:
                pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                return
            time.sleep(0.005)

    watcher = threading.Thread(target=kill_one_busy_worker)
    with placement.spread(client):
        watcher.start()
        runs.start(cfg, tmp_path / "there", 4, progress=None)
    watcher.join()
    assert killed and killed[0] in pids, "no worker was caught scoring a chunk"
    assert metrics_lines(tmp_path / "there") == metrics_lines(tmp_path / "here")
    assert _acted(tmp_path / "here") > 0
    client.wait_for_workers(2, timeout=60)  # the nanny restarted it for the tests after


class _Threads:
    """A stand-in client with the given worker threads (``Spread.chunks`` reads only this)."""

    def __init__(self, *threads: int):
        self.threads = threads

    def nthreads(self) -> dict:
        return {f"tcp://w{i}": n for i, n in enumerate(self.threads)}


@pytest.mark.parametrize("p, threads, per_thread, bounds", [
    (9, (1, 1), 1, [(0, 5), (5, 9)]),
    (10, (2, 1), 1, [(0, 4), (4, 8), (8, 10)]),
    (3, (1, 1), 4, [(0, 1), (1, 2), (2, 3)]),  # never more chunks than individuals
    (100, (1,), 2, [(0, 50), (50, 100)]),
])
def test_chunks_cover_the_population_once_in_order(p, threads, per_thread, bounds):
    assert placement.Spread(_Threads(*threads), per_thread).chunks(p) == bounds


def test_spread_refuses_bad_settings_and_a_cluster_without_workers():
    with pytest.raises(ValueError, match="chunks_per_thread = 0 is not allowed: must be >= 1"):
        with placement.spread(_Threads(1), chunks_per_thread=0):
            pass
    with pytest.raises(ValueError, match="timeout_s = 0 is not allowed: must be > 0"):
        with placement.spread(_Threads(1), timeout_s=0):
            pass
    with pytest.raises(RuntimeError, match="has no workers"):
        placement.Spread(_Threads()).chunks(5)
    assert placement.current() is None
    with placement.spread(_Threads(1)) as outer:
        with placement.spread(_Threads(2)) as inner:
            assert placement.current() is inner
        assert placement.current() is outer
    assert placement.current() is None


def test_a_worker_that_cannot_score_is_one_line_and_leaves_no_half_run(tmp_path, monkeypatch,
                                                                       capsys):
    """``antjax evolve --workers``, a worker raising (here: it cannot import antjax) while it
    scores generation 0: one line naming the worker's error, exit 69, and the new run folder
    removed (it had no checkpoint yet)."""
    from distributed import Client, LocalCluster

    from antjax import cli
    from antjax.engine import native

    def cannot_import(*args):
        raise ModuleNotFoundError("No module named 'antjax'")

    monkeypatch.setattr(native, "chunk_counts", cannot_import)  # threads of this process below
    with LocalCluster(n_workers=2, processes=False, dashboard_address=None) as local:
        monkeypatch.setattr(cluster, "connect", lambda *where: Client(local))
        rc = cli.main(["evolve", str(QUICK), "--out", str(tmp_path / "run"), "--generations", "2",
                       "--no-render", "--workers", "2", "--set", 'controller="fc"',
                       "--set", 'evaluation.engine="native"', "--set", "ga.population=4",
                       "--set", "evaluation.scenarios=2", "--set", "world.timesteps=12"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 69, err
    assert err[-1] == ("antjax: error: a worker failed to score a chunk of the population: "
                       "ModuleNotFoundError: No module named 'antjax'; the run folder keeps "
                       "its last checkpoint (--resume it)")
    assert not (tmp_path / "run").exists()


def test_a_worker_that_cannot_evolve_a_run_stops_the_study_with_one_line(tmp_path, monkeypatch,
                                                                         capsys):
    """A study task whose worker raises (here: it cannot import antjax) stops the study with
    one line naming the run and the worker's error, exit 69 (the finished runs are kept)."""
    from distributed import Client, LocalCluster

    from antjax.experiments.common import script_exit_code

    def cannot_import(config, overrides, folder, generations):
        raise ModuleNotFoundError("No module named 'antjax'")

    monkeypatch.setattr(cluster, "evolve_run", cannot_import)  # threads of this process below
    folder = tmp_path / "runs" / "base" / "seed-0"
    with LocalCluster(n_workers=1, processes=False, dashboard_address=":0") as local, \
            Client(local) as threads:
        rc = script_exit_code(lambda: cluster.evolve_on(threads, [(None, [], folder, 3)], None))
    assert rc == 69
    assert capsys.readouterr().err.strip() == (
        f"error: a worker failed to evolve a run (evolve-{folder}): ModuleNotFoundError: No "
        "module named 'antjax'; run the same command again to go on")


_RELEASE = threading.Event()  # lets the stuck task below finish


def _stuck() -> bool:
    return _RELEASE.wait(60)


def test_waiting_on_a_cluster_always_ends():
    """``placement.as_done`` yields tasks as they finish, and stops with one clear error when
    they are not done in time or the cluster has had no workers for too long."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, processes=False, dashboard_address=":0") as local, \
            Client(local) as threads:
        quick = threads.submit(lambda: 1, pure=False)
        stuck = threads.submit(_stuck, pure=False)
        with pytest.raises(placement.ClusterFailure,
                           match="did not finish its tasks within 0.5 s"):
            assert [f.result() for f in placement.as_done(threads, [quick, stuck], 0.5)] == [1]
        with pytest.raises(placement.ClusterFailure, match="has had no workers for 0.5 s"):
            list(placement.as_done(_Threads(), [stuck], workerless_s=0.5))
        _RELEASE.set()
        assert [f.result() for f in placement.as_done(threads, [stuck, quick])] == [True, 1]


def test_slurm_jobs_are_one_single_threaded_worker_each(monkeypatch):
    """``--slurm JOBS``: dask-jobqueue's job script asks for one core and exports the
    one-thread settings, and JOBS jobs are asked for (nothing is submitted here: no SLURM)."""
    pytest.importorskip("dask_jobqueue")
    import dask
    from dask_jobqueue import SLURMCluster

    asked = []
    monkeypatch.setattr(SLURMCluster, "scale", lambda self, jobs: asked.append(jobs))
    with dask.config.set({"jobqueue.slurm.memory": "4GB", "jobqueue.slurm.walltime": "02:00:00",
                          "jobqueue.slurm.queue": "cpu"}):
        slurm = cluster.slurm_cluster(3)
        try:
            script = slurm.job_script()  # made from the settings when it is asked for
        finally:
            slurm.close()
    assert asked[0] == 3  # (closing scales to 0)
    for line in ("#SBATCH --cpus-per-task=1", "#SBATCH -p cpu", "#SBATCH -t 02:00:00",
                 "export NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1"):
        assert line in script.splitlines(), line
    assert "--nthreads 1" in script
    with pytest.raises(ValueError, match="--slurm = 0 is not allowed: must be >= 1"):
        cluster.slurm_cluster(0)
    with pytest.raises(ValueError, match="give one of --workers N, --scheduler ADDRESS or "
                                         "--slurm JOBS"):
        cluster.connect(workers=2, slurm=3)
