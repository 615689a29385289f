"""Where the native engine's kernels run: in this process, or — inside :func:`spread` — in
chunks of the population on the workers of a Dask cluster (issue 24).

An individual's episodes depend on its own packed arrays and the shared world only, and the
kernels' work split (scenario groups, memo tables) never changes a result, so scoring a
population in chunks on other processes gives the same bits as scoring it here; breeding,
development and everything else of a generation stays in this process. The placement is read
when the kernels are called, not when a program is traced, so the same compiled programs
serve both (and the compilation caches hold one entry).

Nothing here imports Dask: the client is any object with Dask's ``submit`` / ``gather`` and
``nthreads``; ``antjax.experiments.cluster.connect`` makes one.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass

CHUNK_TIMEOUT_S = 3600.0  # one generation's chunks not scored in this time: one clear error
WORKERLESS_TIMEOUT_S = 120.0  # a cluster without a single worker for this long: one error
POLL_S = 1.0  # how often a wait looks at the cluster's workers


@dataclass(frozen=True)
class Spread:
    """A Dask client to score on, the number of chunks per worker thread, and how long a
    generation's chunks may take before the run stops with an error."""

    client: object
    chunks_per_thread: int = 1
    timeout_s: float = CHUNK_TIMEOUT_S

    def chunks(self, p: int) -> list[tuple[int, int]]:
        """[lo, hi) bounds of ``p`` individuals in near-equal contiguous chunks, one per
        chunk slot of the cluster's worker threads (fewer when ``p`` is small)."""
        threads = sum(self.client.nthreads().values())
        if threads < 1:
            raise ClusterFailure("the Dask cluster has no workers to score the population on")
        n = max(1, min(p, threads * self.chunks_per_thread))
        size = math.ceil(p / n)
        return [(lo, min(lo + size, p)) for lo in range(0, p, size)]


class ClusterFailure(RuntimeError):
    """The cluster did not score a generation (no answer in time, or a worker's error, which
    the message names). Raised inside the kernels' host callback, so it reaches the caller
    wrapped in JAX's runtime error: :func:`failure_in` reads it back."""


def failure_in(err: BaseException) -> str | None:
    """The message of the :class:`ClusterFailure` that ``err`` (JAX's error from a host
    callback) carries, or None."""
    tag = f"{ClusterFailure.__name__}: "
    lines = [line for line in str(err).splitlines() if tag in line]
    return lines[-1].split(tag, 1)[1].strip() if lines else None


def as_done(client, futures: list, timeout_s: float | None = None,
            workerless_s: float = WORKERLESS_TIMEOUT_S):
    """``futures`` as they finish (Dask's), never a wait without end: a
    :class:`ClusterFailure` when they are not all done within ``timeout_s`` (None: no limit)
    or the cluster has had no worker for ``workerless_s`` (all lost, none coming back)."""
    from distributed import wait  # Dask is an optional dependency: imported when used

    pending, t0 = set(futures), time.monotonic()
    no_workers_since = None
    while pending:
        try:
            done = wait(pending, timeout=POLL_S, return_when="FIRST_COMPLETED").done
        except TimeoutError:  # none finished in this poll
            done = set()
        pending -= done
        yield from (f for f in futures if f in done)
        now = time.monotonic()
        if timeout_s is not None and pending and now - t0 > timeout_s:
            raise ClusterFailure(f"the cluster did not finish its tasks within {timeout_s:g} s")
        if sum(client.nthreads().values()):
            no_workers_since = None
        elif no_workers_since is None:
            no_workers_since = now
        elif pending and now - no_workers_since > workerless_s:
            raise ClusterFailure(f"the cluster has had no workers for {workerless_s:g} s")


_CURRENT: list[Spread] = []  # innermost last; module-wide: XLA may call back on any thread


@contextlib.contextmanager
def spread(client, chunks_per_thread: int = 1, timeout_s: float = CHUNK_TIMEOUT_S):
    """Inside this block the native engine scores populations in chunks on ``client``'s
    workers (which need antjax installed and nothing else: the arrays travel with the
    tasks)."""
    if chunks_per_thread < 1:
        raise ValueError(f"chunks_per_thread = {chunks_per_thread} is not allowed: must be >= 1")
    if not timeout_s > 0:
        raise ValueError(f"timeout_s = {timeout_s} is not allowed: must be > 0")
    _CURRENT.append(Spread(client, chunks_per_thread, timeout_s))
    try:
        yield _CURRENT[-1]
    finally:
        _CURRENT.pop()


def current() -> Spread | None:
    """The innermost :func:`spread` in force, or None: score in this process."""
    return _CURRENT[-1] if _CURRENT else None
