"""A study's runs as Dask tasks: one task per run folder (a condition × seed), placed by Dask
on a local cluster of worker processes or on an existing cluster (issue 24).

Nothing here schedules, retries or talks over sockets itself: Dask distributed does. A task
is :func:`evolve_run`, which evolves, resumes or skips one run folder exactly as a serial
study does (``common.run_or_resume``, holding the folder's lock), so a run is the same bits
wherever it runs, and a task whose worker dies is run again by Dask on another worker, which
resumes the folder from its last checkpoint (the lock dies with the process). Run folders
live on a filesystem every worker sees (this machine's disk for a local cluster; NFS or Lustre
on a cluster: docs/scaling.md). The driver only submits, reports progress at the level of the
study and, afterwards, summarises as a serial study does.

Dask is an optional dependency (``pip install 'antjax[cluster]'``; the test extra includes it);
it is imported only when a cluster is asked for.
"""

from __future__ import annotations

import contextlib
import os
import socket
import time
from pathlib import Path

from antjax.engine.placement import ClusterFailure, as_done

WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}  # one core per worker process
CONNECT_TIMEOUT_S = 30  # an existing scheduler that does not answer in this time: one error


def connect(workers: int | None = None, scheduler: str | None = None,
            slurm: int | None = None):
    """A Dask client: on a new local cluster of ``workers`` single-threaded worker processes
    (their numba and BLAS on one core each), on the existing cluster at ``scheduler``
    (``tcp://host:port``), or on ``slurm`` SLURM jobs of one such worker each (dask-jobqueue;
    the queue, account, memory and walltime come from Dask's ``jobqueue.slurm`` settings,
    e.g. ``~/.config/dask/jobqueue.yaml``). The caller closes it (``client.close()``, and its
    ``cluster``)."""
    if sum(x is not None for x in (workers, scheduler, slurm)) != 1:
        raise ValueError("give one of --workers N, --scheduler ADDRESS or --slurm JOBS")
    # Dask's own progress lines (cluster start, every connection) at WARNING, not INFO: the
    # study prints its own; set before distributed is imported, and inherited by workers.
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "warning")
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # the optional extra is missing
        raise ValueError("a cluster needs Dask distributed: pip install 'antjax[cluster]'"
                         ) from None
    if scheduler is not None:
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as err:
            raise ValueError(f"scheduler {scheduler} did not answer within "
                             f"{CONNECT_TIMEOUT_S} s ({err})") from None
    if slurm is not None:
        return Client(slurm_cluster(slurm))
    if workers < 1:
        raise ValueError(f"--workers = {workers} is not allowed: must be >= 1")
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=":0",  # a free port (None: 8787, warning if taken)
                           env=WORKER_ENV)
    return Client(cluster)


def slurm_cluster(jobs: int):
    """A dask-jobqueue ``SLURMCluster`` asking for ``jobs`` jobs of one core and one
    single-threaded worker each (``WORKER_ENV`` exported in the job script); everything else
    from Dask's ``jobqueue.slurm`` settings."""
    if jobs < 1:
        raise ValueError(f"--slurm = {jobs} is not allowed: must be >= 1")
    try:
        from dask_jobqueue import SLURMCluster
    except ImportError:
        raise ValueError("--slurm needs dask-jobqueue: pip install 'antjax[cluster]'") from None
    exports = " ".join(f"{k}={v}" for k, v in WORKER_ENV.items())
    cluster = SLURMCluster(cores=1, processes=1, job_script_prologue=[f"export {exports}"],
                           scheduler_options={"dashboard_address": ":0"})
    cluster.scale(jobs=jobs)
    return cluster


@contextlib.contextmanager
def session(workers: int | None = None, scheduler: str | None = None,
            slurm: int | None = None):
    """:func:`connect`'s client for the block; closed after it (with its cluster)."""
    client = connect(workers, scheduler, slurm)
    try:
        yield client
    finally:
        client.close()
        if getattr(client, "cluster", None) is not None:
            client.cluster.close()


def evolve_run(config: str | None, overrides: list[str], folder: str, generations: int) -> dict:
    """One study run, on a worker: evolve, resume or skip ``folder`` (``run_or_resume``,
    waiting for its lock); what was done (generations asked for and evolved here, the
    worker's host)."""
    from antjax.evolve import folder as run_folder
    from antjax.experiments.common import run_or_resume

    path = Path(folder)
    before = run_folder.last_generation(path) + 1 if run_folder.is_run(path) else 0
    run_or_resume(config, list(overrides), path, generations, progress=None, wait=True)
    return {"folder": folder, "generations": generations,
            "evolved": max(generations + 1 - before, 0), "host": socket.gethostname()}


def check_visible(folder: Path, generations: int, host: str) -> None:
    """Refuse a run a worker finished where this driver cannot see it (``--out`` on a disk
    of the worker's own, not one they share): the study would otherwise evolve it again."""
    from antjax.evolve import folder as run_folder

    if not run_folder.is_run(folder) or run_folder.last_generation(folder) < generations:
        raise ValueError(f"a worker on {host} evolved {folder} but this driver does not see "
                         "it there: --out must be on a filesystem the driver and every worker "
                         "share")


def evolve_on(client, jobs: list[tuple[str | None, list[str], Path, int]], progress) -> None:
    """Run every job (config, overrides, folder, generations) as one Dask task and wait for
    all; one line per finished run to ``progress`` (runs done / total, generations per second
    over the cluster, ETA). A task's error is raised here (after Dask's own retries of a task
    whose worker died), and a cluster left without workers stops the study
    (``placement.as_done``)."""
    from antjax.experiments.common import Interrupted

    futures = [client.submit(evolve_run, config, list(overrides), str(folder), generations,
                             key=f"evolve-{folder}", pure=False)
               for config, overrides, folder, generations in jobs]
    t0, done, evolved = time.perf_counter(), 0, 0
    for future in as_done(client, futures):
        try:
            result = future.result()
        except (Interrupted, ValueError):  # a stopped run, a refused config: as serially
            raise
        except Exception as err:  # the worker's own failure, e.g. it cannot import antjax
            raise ClusterFailure(f"a worker failed to evolve a run ({future.key}): "
                                 f"{type(err).__name__}: {err}") from None
        check_visible(Path(result["folder"]), result["generations"], result["host"])
        done += 1
        evolved += result["evolved"]
        if progress is not None:
            elapsed = time.perf_counter() - t0
            eta = elapsed / done * (len(futures) - done)
            print(f"study: {done}/{len(futures)} runs done, {evolved / elapsed:.1f} "
                  f"generations/s over the cluster, ETA {eta / 60:.1f} min "
                  f"({Path(result['folder']).parent.name}/{Path(result['folder']).name})",
                  file=progress, flush=True)
