"""The run folder's format: its file names, the metrics log, cached evaluations and the lock.

A run folder holds::

    config.toml       the resolved config (every value, defaults included)
    code.json         which code made which generations (:mod:`antjax.evolve.code_record`)
    metrics.jsonl     one JSON line per generation (0 = the initial population)
    checkpoints/      the algorithm's checkpoints (orbax steps: arrays for GA / ES, JSON for NEAT)
                      every ga.checkpoint_every generations, at the end, and on SIGINT / SIGTERM
    evaluations.json  champion evaluations on held-out scenarios (experiments), by settings
    fitness.png       fitness curves and tissue size (``antjax plot``)

and beside it ``<folder>.lock``, which every writer of the folder holds (:func:`locked`):
evolve, resume, the cached evaluations. Everything in it is data (TOML, JSON, arrays), never
code. ``config.toml`` and ``evaluations.json`` are replaced atomically; a crash can tear only
the last line of ``metrics.jsonl``, which readers skip and a resume cuts back, with a warning
naming the file.

Nothing is ever written through a link: a folder that holds a symbolic link is refused
(:func:`check_no_links`), files are replaced by a temporary sibling created exclusively and
renamed over them (:func:`replaced`), the log is appended without following a link, and the
lock file is created exclusively and never followed. Every other module reads and writes
these through this one (no matplotlib here: reading the metrics of a study must not import a
plotting library).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import socket
import stat
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from antjax.config import RunConfig, load_run, to_toml
from antjax.evolve.faults import fault_point
from antjax.evolve.processes import check_writer

CONFIG_FILE, METRICS_FILE, CHECKPOINTS = "config.toml", "metrics.jsonl", "checkpoints"
# meta["tissue_arithmetic"] of every checkpoint written since SPEC §6.8 (genes on the grid)
EXACT_TISSUE = "SPEC 6.8"
EVALUATIONS_FILE, PLOT_FILE = "evaluations.json", "fitness.png"
# The champion alone (its genome as arrays), kept when a study stores a finished run without
# its checkpoints (antjax.evolve.champion.export_champion).
CHAMPION_FILE = "champion.npz"


class Busy(Exception):
    """Another process holds the run folder's lock (the message names it)."""


NOT_IDENTITY = {"ga": ("generations",),
                "evaluation": ("engine", "batch_size", "robot_unroll")}


def config_hash(run: RunConfig) -> str:
    """Hash of the config values that shape the run and differ from their defaults.

    Left out: the run's length (``ga.generations``), how it is scored (``evaluation.engine``,
    ``batch_size``, ``robot_unroll``: every engine, chunking and unrolling gives the same
    bits), and every value equal to its default, so a release that adds a config field with
    a default keeps the hashes, and the checkpoints, of existing run folders valid.
    """
    ours, default = run.to_dict(), RunConfig().to_dict()
    d = {}
    for name, value in ours.items():
        if isinstance(value, dict):
            skip = NOT_IDENTITY.get(name, ())
            value = {k: v for k, v in value.items()
                     if k not in skip and v != default[name].get(k)}
            if value:
                d[name] = value
        elif value != default[name]:
            d[name] = value
    return hashlib.sha256(to_toml(d).encode()).hexdigest()[:16]


class LinkRefused(ValueError):
    """A run folder (or a file antjax would write) that is a symbolic link."""


def _links(folder: Path) -> list[Path]:
    """The symbolic links inside ``folder`` (at any depth; none followed)."""
    found = []
    for root, dirs, names in os.walk(folder):
        found += [Path(root, n) for n in dirs + names if os.path.islink(os.path.join(root, n))]
    return sorted(found)


def check_no_links(folder: str | Path) -> None:
    """Refuse a run folder that holds symbolic links (``LinkRefused`` naming them): a write
    through one (the log, a checkpoint, a plot) would land outside the folder. The folder
    itself may be a link (a run kept on another disk): everything below it is checked."""
    links = _links(Path(folder))
    if links:
        names = ", ".join(str(p.relative_to(folder)) for p in links[:3])
        more = f" and {len(links) - 3} more" if len(links) > 3 else ""
        raise LinkRefused(f"run folder {folder} holds symbolic links ({names}{more}): antjax "
                          "never writes through a link (it would write outside the folder); "
                          "replace them with the files or folders themselves")


def _exclusive(path: Path) -> int:
    """A descriptor of ``path``, a new file created exclusively (never a link's target): a
    leftover of a crashed writer of the same name is removed first. Only a run's writer
    process creates files (``processes.check_writer``)."""
    check_writer(path)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW
    try:
        return os.open(path, flags, 0o644)
    except FileExistsError:
        path.unlink()
        return os.open(path, flags, 0o644)


@contextlib.contextmanager
def replaced(path: str | Path):
    """Yield a temporary sibling of ``path`` (same suffix, so writers that pick the format
    by the name keep it; created exclusively, never through a link) for the caller to write;
    it is fsynced and renamed over ``path`` (which replaces a link there, never follows it)
    when the block ends, removed if it raises. A crash leaves the old file or the new one; a
    failed write (a full disk: the writers' own errors name no file) names ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    os.close(_exclusive(tmp))
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY | os.O_NOFOLLOW)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        tmp.replace(path)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise OSError(err.errno, err.strerror or str(err), str(path)) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def replace_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`replaced`)."""
    with replaced(path) as tmp, open(tmp, "w") as fh:
        fh.write(text)


def write_config(folder: str | Path, run: RunConfig) -> None:
    """Write ``run`` as the folder's ``config.toml`` (atomically)."""
    replace_text(Path(folder) / CONFIG_FILE, to_toml(run.to_dict()))


def is_run(folder: str | Path) -> bool:
    """Whether ``folder`` holds a run (its ``config.toml``)."""
    return (Path(folder) / CONFIG_FILE).exists()


def read_config(folder: str | Path, overrides: list[str] = (), force: bool = False) -> RunConfig:
    """A run folder's config; ``overrides`` may change it only with ``force``."""
    path = Path(folder) / CONFIG_FILE
    if not path.exists():
        raise ValueError(f"{folder} is not a run folder: {CONFIG_FILE} is missing")
    check_no_links(folder)
    if not path.read_bytes().endswith(b"\n"):
        raise ValueError(f"{path} is truncated (its last line is cut short): restore the "
                         "config the run was started with")
    saved = load_run(path)
    run = load_run(path, list(overrides))
    if config_hash(run) != config_hash(saved) and not force:
        raise ValueError(f"the overrides change the config of the run in {folder}; "
                         "resuming with a different config is refused (use --force)")
    return run


# ---------------------------------------------------------------------------- metrics log

def _metrics_path(path: str | Path) -> Path:
    """``path`` itself, or its ``metrics.jsonl`` when it is a folder."""
    path = Path(path)
    return path / METRICS_FILE if path.is_dir() else path


def append_metrics(path: str | Path, metrics: dict, seconds: float) -> None:
    """Append one generation's record (scalars) and its wall time as a line of
    ``metrics.jsonl`` (``path``: the file or its run folder), in one write, on disk (fsynced)
    when this returns: its checkpoint, written next, never outlives it. A log that is a
    symbolic link is refused (``LinkRefused``), not followed."""
    line = {k: np.asarray(v).item() for k, v in metrics.items()} | {"seconds": seconds}
    path = _metrics_path(path)
    check_writer(path)
    fault_point("metrics", path)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise LinkRefused(f"{path} is a symbolic link: antjax never appends through a "
                              "link; replace it with the file itself") from None
        raise
    try:
        data = (json.dumps(line) + "\n").encode()
        if os.write(fd, data) != len(data):
            raise OSError(errno.ENOSPC, f"{path}: the line was written only in part")
        os.fsync(fd)
    finally:
        os.close(fd)


def _records(path: Path) -> tuple[list[dict], bool]:
    """(records, torn) of a metrics.jsonl: a last line cut short by a crash (no newline, or
    not a JSON record) is left out and reported as torn; a bad line before it, or a record
    out of sequence (line n must be generation n − 1: none missing, duplicated or out of
    order), is an error naming the file and the line."""
    text = path.read_text()
    lines = text.split("\n")
    complete, tail = lines[:-1], lines[-1]  # tail: after the last newline ("" when none)
    rows = []
    for n, line in enumerate(complete, 1):
        row = _record(line)
        if row is None:
            if n == len(complete) and not tail:
                return rows, True
            raise ValueError(f"{path}, line {n}: not a metrics record (a JSON object with an "
                             "integer generation); repair or remove the line")
        if row["generation"] != len(rows):
            raise ValueError(f"{path}, line {n}: generation {row['generation']} where "
                             f"{len(rows)} was expected (a record is missing, duplicated or "
                             "out of order); repair the log, or start the run again")
        rows.append(row)
    return rows, bool(tail)


def _record(line: str) -> dict | None:
    try:
        row = json.loads(line)
    except ValueError:
        return None
    ok = isinstance(row, dict) and type(row.get("generation")) is int
    return row if ok else None


def _warn_torn(path: Path) -> None:
    warnings.warn(f"{path}: its last line is torn (cut short by a crash or a full disk); "
                  "it is left out", stacklevel=3)


def read_metrics(path: str | Path, require: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Columns of a metrics.jsonl file (or of its run folder's) as arrays, one entry per
    generation; a torn last line is skipped with a warning. ``require``: columns that must be
    there (``ValueError`` naming the file and the missing ones)."""
    path = _metrics_path(path)
    rows, torn = _records(path)
    if torn:
        _warn_torn(path)
    if not rows:
        raise ValueError(f"{path} holds no generations yet")
    columns = list(rows[0])
    missing = [k for k in require if k not in columns]
    if missing:
        raise ValueError(f"{path} lacks the column(s) {', '.join(missing)}: not the metrics "
                         "of an antjax run")
    for n, row in enumerate(rows, 1):
        if list(row) != columns:
            raise ValueError(f"{path}, line {n}: its columns differ from line 1's")
    return {k: np.array([r[k] for r in rows]) for k in columns}


def last_generation(path: str | Path) -> int:
    """The last generation logged in a metrics.jsonl (or its run folder's); −1 for none."""
    path = _metrics_path(path)
    if not path.exists():
        return -1
    return max((r["generation"] for r in _records(path)[0]), default=-1)


def truncate_metrics(path: str | Path, generation: int) -> None:
    """Cut a metrics.jsonl back to ``generation`` (the checkpoint a run resumes from): lines
    past it, and a torn last line (with a warning naming the file), are dropped, so a resumed
    run's log equals the uninterrupted run's. Atomic: a crash here loses nothing."""
    path = _metrics_path(path)
    if not path.exists():
        return
    rows, torn = _records(path)
    if torn:
        _warn_torn(path)
    keep = [r for r in rows if r["generation"] <= generation]
    if torn or len(keep) < len(rows):
        replace_text(path, "".join(json.dumps(r) + "\n" for r in keep))


def clear_metrics(path: str | Path) -> None:
    """Remove a metrics.jsonl (a run that starts from generation 0)."""
    check_writer(_metrics_path(path))
    _metrics_path(path).unlink(missing_ok=True)


def progress_line(metrics: dict, generations: int, seconds: float, eta: float) -> str:
    """The one-line report of a generation (``species`` shown where the algorithm has them)."""
    species = f"  species {int(metrics['species'])}" if "species" in metrics else ""
    return (f"gen {int(metrics['generation']):4d}/{generations}"
            f"  best {float(metrics['best_fitness']):.3f}"
            f"  mean {float(metrics['mean_fitness']):.3f}"
            f"  neurons {float(metrics['mean_neurons']):5.1f}{species}"
            f"  {seconds:5.2f} s/gen  ETA {eta:6.0f} s")


# ---------------------------------------------------------------------- cached evaluations

def cached_evaluation(folder: str | Path, key: dict, evaluate) -> dict:
    """``evaluate()``'s result, cached in the folder's ``evaluations.json`` under ``key`` (the
    evaluation settings, JSON-serialisable). The cache is re-read and replaced under the
    folder's lock (:func:`locked`), so evaluations written at once by several processes are
    all kept; ``evaluate`` itself runs unlocked."""
    path = Path(folder) / EVALUATIONS_FILE
    name = json.dumps(key)
    cache = json.loads(path.read_text()) if path.exists() else {}
    if name in cache:
        return cache[name]
    result = evaluate()
    with locked(folder):
        cache = json.loads(path.read_text()) if path.exists() else {}
        cache.setdefault(name, result)
        replace_text(path, json.dumps(cache, indent=1) + "\n")
    return cache[name]


# -------------------------------------------------------------------------------- lock

_HELD: dict[str, int] = {}  # lock files this process holds, with their nesting depth


def lock_path(folder: str | Path) -> Path:
    """The lock file of a run folder: ``<folder>.lock`` beside it (``.`` and ``..``
    resolved first, so every spelling of a folder names one lock)."""
    folder = Path(os.path.abspath(folder))
    if not folder.name:
        raise ValueError(f"{folder} cannot be a run folder (it has no name)")
    return folder.with_name(folder.name + ".lock")


def _holder(fd: int) -> str:
    """Who holds a lock, as written in its file by :func:`locked` ("another process" if it
    has not written yet)."""
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode())
        return (f"pid {info['pid']} on {info['host']} ({info['command']}, since "
                f"{time.strftime('%Y-%m-%d %H:%M', time.localtime(info['since']))})")
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        return "another process"


class Lock:
    """A held run-folder lock; :meth:`discard` removes its file when it is released (a new
    run that failed before its first checkpoint leaves nothing behind)."""

    def __init__(self, outermost: bool):
        self.outermost, self.discarded = outermost, False

    def discard(self) -> None:
        self.discarded = self.outermost  # an inner holder's caller still holds the file


def _open_lock(path: Path) -> tuple[int, bool]:
    """(descriptor, created) of the lock file ``path``: an existing one opened without
    following a link, else a new one created exclusively (never a link's target). A link,
    a hard-linked file or anything but a plain file there is refused (``LinkRefused``): the
    holder writes into the lock, which must not land outside the results tree."""
    check_writer(path)
    while True:
        try:
            fd, created = os.open(path, os.O_RDWR | os.O_NOFOLLOW), False
        except FileNotFoundError:
            try:
                fd, created = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL
                                      | os.O_NOFOLLOW, 0o644), True
            except FileExistsError:
                continue  # another process made it in between: open theirs
        except OSError as err:
            if err.errno != errno.ELOOP:
                raise
            fd = None
        info = None if fd is None else os.fstat(fd)
        if info is None or not stat.S_ISREG(info.st_mode) or info.st_nlink != 1:
            if fd is not None:
                os.close(fd)
            raise LinkRefused(f"lock file {path} is a symbolic link, a hard link or not a "
                              "plain file: antjax never writes through one; remove it")
        return fd, created


def _acquire(path: Path, folder, wait: bool) -> tuple[int, bool]:
    """(descriptor, created) of ``path`` holding its flock (checked to be the file that is
    at ``path`` now: a holder that discarded it may have unlinked the one we waited on)."""
    while True:
        fd, created = _open_lock(path)  # no truncation: the holder's info
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise Busy(f"run folder {folder} is in use by {holder}; wait for it to finish "
                       "or stop it") from None
        try:
            if os.stat(path, follow_symlinks=False).st_ino == os.fstat(fd).st_ino:
                return fd, created
        except FileNotFoundError:
            pass
        os.close(fd)


def _write_holder(fd: int, path: Path) -> None:
    """Write this process's pid, host, command and start time into the lock file ``fd``; a
    failed write (a full disk) names the lock file."""
    info = {"pid": os.getpid(), "host": socket.gethostname(),
            "command": " ".join(sys.argv)[:200], "since": time.time()}
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(info).encode(), 0)
    except OSError as err:
        raise OSError(err.errno, err.strerror, str(path)) from None


@contextlib.contextmanager
def locked(folder: str | Path, wait: bool = True):
    """Hold the exclusive lock of run folder ``folder`` (``flock`` on ``<folder>.lock``,
    released when the process dies, so a crash never leaves a stale lock); yields a
    :class:`Lock`. A lock file this holder created is removed when it is released (a refused
    command leaves no ``<folder>.lock``; a waiter on the removed file tries again). Every
    writer of a run folder holds it: evolve and resume for the whole run, the cached
    evaluations while they are replaced. The holder writes its pid, host and command into
    the lock file.

    Re-entrant within a process (an experiment that holds it can resume the run). ``wait``
    False: raise :class:`Busy`, naming the holder, at once instead of waiting for it."""
    path = lock_path(folder)
    name = str(path)
    if name in _HELD:
        _HELD[name] += 1
        try:
            yield Lock(outermost=False)
        finally:
            _HELD[name] -= 1
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, created = _acquire(path, folder, wait)
    lock = Lock(outermost=True)
    try:
        _HELD[name] = 1
        try:
            _write_holder(fd, path)
            yield lock
        finally:
            del _HELD[name]
            if lock.discarded or created:  # a lock it made: leave nothing behind
                path.unlink(missing_ok=True)
            else:
                os.ftruncate(fd, 0)
    finally:
        os.close(fd)  # releases the flock
