"""Durable, self-checking checkpoints of evolution state, and graceful interruption.

:class:`CheckpointStore` wraps an orbax ``CheckpointManager`` over ``RUN/checkpoints``. Each
step directory holds two items: ``state`` (the pytree's leaves, flattened to a dict of numpy
arrays; typed PRNG keys are stored as their raw key data) and ``meta`` (JSON: the caller's meta
dict plus an integrity record — a SHA-256 over every leaf's dtype, shape and bytes, the leaves'
tree paths and the PRNG implementation of each key leaf). A state that is a :class:`Document`
(JSON data, e.g. NEAT's host-side population) is stored as a third item, ``document``, with a
SHA-256 over its canonical JSON in the integrity record; nothing in a checkpoint is ever code.
:meth:`CheckpointStore.restore_latest` walks back from the newest step until one restores *and*
passes the integrity check, warning about each bad step it skips.

:class:`GracefulExit` turns SIGINT / SIGTERM into a flag that the run loop polls between
generation chunks, so that an interrupted run saves and exits cleanly.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import signal
import sys
import threading
import warnings
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import orbax.checkpoint as ocp

from antjax.evolve.faults import fault_point
from antjax.evolve.processes import check_writer

_FORMAT = 1
LIST_TRIES = 5  # listings of the steps before a step vanishing under them is an error
TMP_MARK = ".orbax-checkpoint-tmp"  # orbax's name for a step still being written


class CheckpointError(RuntimeError):
    """No readable checkpoint could be restored."""


class CheckpointWriteError(OSError):
    """A checkpoint could not be written (e.g. the disk is full); the message says why."""


class Document(dict):
    """A checkpoint state that is JSON data (str keys; lists, numbers, strings, bools, None;
    floats round-trip exactly, ±inf and NaN included) instead of a pytree of arrays."""

    def canonical(self) -> bytes:
        """The bytes its digest covers: sorted keys, no whitespace."""
        return json.dumps(self, sort_keys=True, separators=(",", ":")).encode()


def _is_key(x) -> bool:
    return hasattr(x, "dtype") and jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key)


def _flatten(tree):
    """(paths, leaves) of a pytree, paths as ``jax.tree_util.keystr`` strings."""
    pairs, treedef = jax.tree_util.tree_flatten_with_path(tree)
    return [jax.tree_util.keystr(p) for p, _ in pairs], [x for _, x in pairs], treedef


def _digest(arrays: list[np.ndarray], impls: list[str | None]) -> str:
    """SHA-256 over each leaf's dtype, shape, PRNG implementation and bytes."""
    h = hashlib.sha256()
    for a, impl in zip(arrays, impls, strict=True):
        h.update(f"{a.dtype.str}|{a.shape}|{impl}|".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _sha256(document: Document) -> str:
    return hashlib.sha256(document.canonical()).hexdigest()


def _reason(e: Exception) -> str:
    """One short line describing an exception."""
    lines = str(e).strip().splitlines()
    return f"{type(e).__name__}: {lines[0][:200]}" if lines else type(e).__name__


def _leaf_spec(x) -> tuple[tuple[int, ...], np.dtype]:
    """Stored (shape, dtype) for a leaf of ``like``: key data for typed keys."""
    if _is_key(x):
        x = jax.eval_shape(jax.random.key_data, x)
    dtype = x.dtype if hasattr(x, "dtype") else np.asarray(x).dtype
    return tuple(np.shape(x)), np.dtype(dtype)


def _is_closed_loop_straggler(unraisable) -> bool:
    """Whether an unraisable exception is a straggler of a failed orbax restore: orbax runs
    the reads of all arrays in one asyncio loop and closes it as soon as one read fails; the
    other reads' tensorstore callbacks then call ``call_soon_threadsafe`` on the closed loop
    (``RuntimeError: Event loop is closed``, reported through ``sys.unraisablehook``)."""
    err, tb = unraisable.exc_value, unraisable.exc_traceback
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    return (isinstance(err, RuntimeError) and str(err) == "Event loop is closed"
            and tb is not None and tb.tb_frame.f_code.co_name == "_check_closed")


def _silence_closed_loop_stragglers() -> None:
    """Drop :func:`_is_closed_loop_straggler` reports from now on (a failed step is reported
    as one warning instead); every other unraisable goes to the previous hook."""
    previous = sys.unraisablehook
    if getattr(previous, "drops_closed_loop_stragglers", False):
        return

    def hook(unraisable):
        if not _is_closed_loop_straggler(unraisable):
            previous(unraisable)

    hook.drops_closed_loop_stragglers = True
    sys.unraisablehook = hook


UNSAFE_PATH_CHARACTERS = "[]"  # tensorstore reads them as index syntax: saves would not load


def check_directory(directory: str | Path) -> None:
    """Refuse a checkpoint directory whose path orbax can write but never read back
    (measured with orbax-checkpoint 0.12 / tensorstore: a ``[`` or ``]`` anywhere in the
    absolute path leaves every checkpoint unreadable), before any work is done."""
    path = str(Path(directory).absolute())
    bad = sorted({c for c in path if c in UNSAFE_PATH_CHARACTERS})
    if bad:
        raise ValueError(f"run folder {path} is not allowed: its path contains "
                         f"{' '.join(bad)}, which the checkpoint library cannot read back; "
                         "choose a path without square brackets")


class CheckpointStore:
    """The last ``keep`` checkpoints of a run, in ``directory`` (created if missing).

    Saving step ``s`` first discards any checkpoints at steps ``>= s``: they belong to a
    timeline abandoned by resuming from an earlier step (e.g. after falling back past a
    corrupted checkpoint), and orbax refuses to overwrite a step.
    """

    def __init__(self, directory: str | Path, keep: int = 3):
        if keep < 1:
            raise ValueError(f"keep must be >= 1, got {keep}")
        check_directory(directory)
        self.directory = Path(directory).absolute()
        self.keep = keep
        self._opened = None  # the orbax manager, made (and the directory) at the first need

    @property
    def _manager(self) -> ocp.CheckpointManager:
        """The orbax manager over :attr:`directory`, which it creates: only a writer (a save)
        or a directory that exists makes one, so a reader leaves no ``checkpoints/`` behind."""
        if self._opened is None:
            self.directory.mkdir(parents=True, exist_ok=True)
            # Pruning is done here, by step number: orbax's max_to_keep prunes by save time.
            # Each process uses orbax alone (in a multi-process run only process 0 writes,
            # and the others only read: antjax.evolve.processes), so none waits on a barrier.
            alone = ocp.options.MultiprocessingOptions(primary_host=jax.process_index(),
                                                       active_processes={jax.process_index()})
            self._opened = ocp.CheckpointManager(
                self.directory, options=ocp.CheckpointManagerOptions(
                    create=True, multiprocessing_options=alone))
        return self._opened

    def steps(self) -> list[int]:
        """All steps present on disk (readable or not), ascending; listed again when a step
        vanishes while it is listed (a writer pruning it under this reader)."""
        if not self.directory.is_dir():
            return []
        for attempt in range(LIST_TRIES):
            try:
                self._manager.reload()
                return sorted(int(s) for s in self._manager.all_steps())
            except FileNotFoundError:
                if attempt == LIST_TRIES - 1:
                    raise

    def clean_temporaries(self) -> list[str]:
        """Remove the unfinished steps a killed writer left (orbax's
        ``*.orbax-checkpoint-tmp-*`` directories); only a writer holding the folder's lock
        may call it (a reader would delete a save in flight). Returns their names."""
        if not self.directory.is_dir():
            return []
        check_writer(self.directory)
        leftovers = sorted(p for p in self.directory.iterdir() if TMP_MARK in p.name)
        for p in leftovers:
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            else:
                p.unlink()
        return [p.name for p in leftovers]

    def save(self, step: int, state, meta: dict) -> None:
        """Write ``state`` (a pytree of arrays, or a :class:`Document`) and ``meta`` as
        ``step``; durable when this returns. Only a run's writer process saves
        (``processes.check_writer``)."""
        check_writer(self.directory)
        step = int(step)
        document = state if isinstance(state, Document) else None
        paths, leaves, _ = _flatten(() if document is not None else state)
        impls = [str(jax.random.key_impl(x)) if _is_key(x) else None for x in leaves]
        arrays = [
            np.asarray(jax.random.key_data(x) if impl else x)
            for x, impl in zip(leaves, impls, strict=True)
        ]
        record = {
            "meta": meta,
            "integrity": {
                "format": _FORMAT,
                "sha256": _digest(arrays, impls),
                "paths": paths,
                "key_impls": impls,
            },
        }
        items = {}
        if document is not None:
            record["integrity"]["document_sha256"] = _sha256(document)
            items["document"] = ocp.args.JsonSave(dict(document))
        if arrays:  # orbax refuses an empty item
            items["state"] = ocp.args.StandardSave(
                {f"leaf_{i:05d}": a for i, a in enumerate(arrays)})
        for s in self.steps():
            if s >= step:
                self._manager.delete(s)
        try:
            self._manager.save(step, args=ocp.args.Composite(meta=ocp.args.JsonSave(record),
                                                             **items), force=True)
            fault_point("checkpoint", self.directory)  # tests: killed with the write in flight
            self._manager.wait_until_finished()
        except Exception as e:  # a full disk, a quota, an unwritable folder: one line
            raise CheckpointWriteError(f"checkpoint step {step} could not be written to "
                                       f"{self.directory} ({_reason(e)}); the earlier "
                                       "checkpoints are kept") from None
        for s in self.steps()[: -self.keep]:
            self._manager.delete(s)

    def _restore(self, step: int, like):
        """(state, meta) of ``step``, or raise if it is unreadable or fails its checks."""
        document = like is Document or isinstance(like, Document)
        paths, leaves, treedef = _flatten(() if document else like)
        specs = [_leaf_spec(x) for x in leaves]
        target = {f"leaf_{i:05d}": np.zeros(s, d) for i, (s, d) in enumerate(specs)}
        items = {"meta": ocp.args.JsonRestore()}
        if target:
            items["state"] = ocp.args.StandardRestore(target)
        if document:
            items["document"] = ocp.args.JsonRestore()
        out = self._manager.restore(step, args=ocp.args.Composite(**items))
        record = out["meta"]
        integrity = record["integrity"]
        if integrity["paths"] != paths:
            raise ValueError("tree structure differs from `like`")
        if document:
            data = Document(out["document"])
            if _sha256(data) != integrity.get("document_sha256"):
                raise ValueError("document checksum mismatch")
            return data, record["meta"]
        arrays = [np.asarray(out["state"][k]) for k in target]
        for a, (shape, dtype) in zip(arrays, specs, strict=True):
            if a.shape != shape or a.dtype != dtype:
                raise ValueError(f"leaf {a.dtype}{list(a.shape)} != {dtype}{list(shape)}")
        impls = integrity["key_impls"]
        if _digest(arrays, impls) != integrity["sha256"]:
            raise ValueError("checksum mismatch")
        restored = []
        for a, impl, x in zip(arrays, impls, leaves, strict=True):
            if _is_key(x) != (impl is not None):
                raise ValueError("PRNG key leaves differ from `like`")
            if impl is not None:
                restored.append(jax.random.wrap_key_data(jnp.asarray(a), impl=impl))
            elif jax.dtypes.canonicalize_dtype(a.dtype) == a.dtype:
                restored.append(jnp.asarray(a))
            else:  # e.g. float64 with x64 disabled: keep numpy to keep the dtype
                restored.append(a)
        return jax.tree_util.tree_unflatten(treedef, restored), record["meta"]

    def meta(self, step: int) -> dict | None:
        """The caller's meta dict of ``step`` (read alone, without the state), or None when
        it is unreadable."""
        try:
            record = self._manager.restore(step, args=ocp.args.Composite(
                meta=ocp.args.JsonRestore()))["meta"]
            return record["meta"] if isinstance(record.get("meta"), dict) else None
        except Exception:  # any failure at all means "not readable"
            return None

    def restore_latest(self, like, at_most: int | None = None) -> tuple[int, object, dict]:
        """(step, state, meta) of the newest checkpoint that restores and checks out.

        ``like`` is a pytree (arrays or ``jax.ShapeDtypeStruct``) with the saved structure,
        shapes and dtypes, or :class:`Document` for a document checkpoint; ``at_most``: the
        newest step that may be restored (None: any). Bad steps are
        skipped with a warning; a step that vanished since it was listed (a writer pruned it
        under this reader) is skipped without one, and the steps are listed again when none
        of the listed ones restored (a writer may have added a newer one meanwhile). If none
        is readable, raise :class:`CheckpointError`.
        """
        failures: dict[int, str] = {}  # bad step: why
        tried: set[int] = set()
        _silence_closed_loop_stragglers()  # before the reads: stragglers come at once
        for _ in range(LIST_TRIES):  # listed again while a writer adds steps under us
            fresh = [s for s in reversed(self.steps())
                     if s not in tried and (at_most is None or s <= at_most)]
            if not fresh:
                break
            for step in fresh:
                tried.add(step)
                try:
                    state, meta = self._restore(step, like)
                except Exception as e:  # any failure at all means "not readable"
                    failures[step] = _reason(e)
                    continue
                self._warn(failures)
                return step, state, meta
        bad = self._warn(failures)
        if not bad:
            raise CheckpointError(f"no checkpoints found in {self.directory}")
        raise CheckpointError(f"no readable checkpoint in {self.directory}: "
                              + "; ".join(f"step {s} ({r})" for s, r in bad.items()))

    def _warn(self, failures: dict[int, str]) -> dict[int, str]:
        """Warn (one line each) about the failed steps that are still there, and return them:
        a step that is gone was pruned under the reader by a writer, not damaged."""
        bad = {s: r for s, r in failures.items() if (self.directory / str(s)).exists()}
        for step, reason in bad.items():
            warnings.warn(f"checkpoint step {step} in {self.directory} is unreadable or "
                          f"corrupted ({reason}); falling back to an earlier step",
                          stacklevel=3)
        return bad

    def close(self) -> None:
        """Finish pending writes and release the orbax manager."""
        if self._opened is not None:
            self._opened.close()

    def __enter__(self) -> CheckpointStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class StopNow(KeyboardInterrupt):
    """A second SIGINT / SIGTERM inside :class:`GracefulExit`: stop at once."""

    def __init__(self, signum: int):
        super().__init__(f"signal {signum} again")
        self.signum = signum


class GracefulExit:
    """Context manager: SIGINT / SIGTERM set :attr:`requested` instead of interrupting; a
    second one raises :class:`StopNow` (a ``KeyboardInterrupt``: stop at once, without
    waiting for the generation).

    ``notice``: a stream that is told, at the first signal, that the run stops after the
    current generation. The previous handlers are restored on exit. Outside the main thread
    (where Python cannot install signal handlers) it installs nothing and :attr:`requested`
    stays False.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, notice=None):
        self._requested = False
        self.signum: int | None = None
        self.notice = notice
        self._previous: dict[int, object] = {}

    @property
    def requested(self) -> bool:
        """Whether a SIGINT or SIGTERM arrived inside the context."""
        return self._requested

    def _handle(self, signum, frame) -> None:
        if self._requested:
            raise StopNow(signum)
        self._requested = True
        self.signum = signum
        if self.notice is not None:
            print(f"{signal.Signals(signum).name}: stopping after the current generation and "
                  "saving it (send it again to stop at once, without saving)",
                  file=self.notice, flush=True)

    def __enter__(self) -> GracefulExit:
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()
