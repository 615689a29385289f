"""One JAX run over several processes (``jax.distributed``, issue 24): who writes the run
folder, and the host copies that every process takes part in.

Every process runs the same command on the same (shared) run folder; JAX makes one mesh of
all their devices, the population is sharded over it (``algorithm.shard_population``) and
every generation is one SPMD program across the processes. Process 0 alone writes: the
folder's lock, config, metrics log and checkpoints, its plot and GIF. Any other process that
tries to write a file of a run folder is refused (:func:`check_writer`, called by every
writer of ``antjax.evolve.folder`` and of the checkpoint store), so a run never has two
writers. A checkpoint's arrays are gathered to the host by every process (a collective) and
written by process 0; a resume reads the checkpoint in every process.
"""

from __future__ import annotations

import jax
import numpy as np

CPU_COLLECTIVES = "gloo"  # JAX's collectives between CPU processes (GPUs bring their own)


def initialize(coordinator: str, num_processes: int, process_id: int) -> None:
    """Join the run of ``num_processes`` processes whose process 0 listens at
    ``coordinator`` (``host:port``) as process ``process_id``; before any JAX work."""
    if num_processes < 2:
        raise ValueError(f"--num-processes = {num_processes} is not allowed: must be >= 2")
    if not 0 <= process_id < num_processes:
        raise ValueError(f"--process-id = {process_id} is not allowed: must be in "
                         f"[0, {num_processes - 1}]")
    host, _, port = coordinator.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"--coordinator = {coordinator!r} is not allowed: must be HOST:PORT")
    jax.config.update("jax_cpu_collectives_implementation", CPU_COLLECTIVES)
    jax.distributed.initialize(coordinator, num_processes, process_id)


def is_writer() -> bool:
    """Whether this process writes run folders: always, unless it is a process other than
    0 of a multi-process run."""
    return jax.process_index() == 0


def check_writer(path) -> None:
    """Refuse a write to ``path`` from a process that is not the run's writer."""
    if not is_writer():
        raise PermissionError(f"process {jax.process_index()} of {jax.process_count()} may not "
                              f"write {path}: in a multi-process run only process 0 writes "
                              "the run folder")


def host(tree):
    """``tree`` with every array that spans other processes' devices gathered to this
    process (arrays it holds whole stay as they are); in a multi-process run a collective,
    which every process must call."""
    if jax.process_count() == 1:
        return tree
    from jax.experimental import multihost_utils

    def gathered(x):
        if not isinstance(x, jax.Array) or x.is_fully_addressable:
            return x
        if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
            data = multihost_utils.process_allgather(jax.random.key_data(x), tiled=True)
            return jax.random.wrap_key_data(np.asarray(data), impl=jax.random.key_impl(x))
        return np.asarray(multihost_utils.process_allgather(x, tiled=True))

    return jax.tree_util.tree_map(gathered, tree)
