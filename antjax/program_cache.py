"""Traced programs cached on disk, so that a second process skips Python tracing too.

JAX's persistent compilation cache (:mod:`antjax.compilation_cache`) skips XLA's compilation
in a later process, but every process still traces and lowers its programs in Python first
(about half of a second run's start-up, docs/performance.md). Here each of a generation's
calls is exported once (``jax.export``: the traced, lowered StableHLO with its argument and
result structure) and stored beside the compilation cache; a later process with the same code
and the same call loads it and lowers only the stored module, which the compilation cache then
recognises.

A stored program is used only for exactly the same computation. Its key is a SHA-256 of

- the code: every ``.py`` file of the antjax package, and the jax, jaxlib and numpy versions;
- the environment: the backend, the devices, and every ``jax.config`` value;
- the callee: the function's qualified name and the object it is bound to (an algorithm:
  its configs, controller and world parameters, arrays by their bytes), described field by
  field; an object that cannot be described so is not cached;
- the arguments: their tree structure, shapes, dtypes and weak types.

Calls whose arguments span several devices (a sharded population) are jitted as usual, and so
are functions that cannot be exported (the native engine's host callbacks), but their jitted
call is kept in the process for the next callee with the same key: a study's worker then
traces and compiles a condition's native ``score`` once, not once per run. Nothing of this
changes a result (``tests/test_program_cache.py``: the same bits with and without it); it is
on wherever the compilation cache is, in ``<compilation cache>/programs``, and off with it
(``ANTJAX_COMPILATION_CACHE=off``). A function patched at run time (a test's monkeypatch) is
not part of the key: the test suite runs with the program cache off.
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import hashlib
import json
import os
import sys
from pathlib import Path

import jax
import numpy as np
from jax import export

from antjax import compilation_cache, provenance

ENTRY_VERSION = 1
_EXPORT_ERRORS = (ValueError, TypeError, NotImplementedError, ImportError)


class Uncacheable(Exception):
    """The callee or its arguments cannot be described for a key."""


def folder() -> Path | None:
    """Where programs are stored: ``programs`` in JAX's compilation cache folder; None (no
    program cache) when there is none or ``ANTJAX_COMPILATION_CACHE`` is off — as in the
    test suite, whose tests may patch functions that a stored program would not see."""
    if compilation_cache.folder() is None or not jax.config.jax_enable_compilation_cache:
        return None
    cache = jax.config.jax_compilation_cache_dir
    return Path(cache) / "programs" if cache else None


@functools.cache
def code_digest() -> str:
    """SHA-256 of the antjax sources and the versions of the libraries that trace them."""
    h = hashlib.sha256(provenance.source_digest().encode() + b"\0")
    for lib, version in provenance.library_versions(("jax", "jaxlib", "numpy")).items():
        h.update(f"{lib}={version}\0".encode())
    return h.hexdigest()


def environment() -> str:
    """The backend, the devices and every ``jax.config`` value, as text."""
    devices = [(d.platform, d.device_kind) for d in jax.devices()]
    flags = sorted((k, repr(v)) for k, v in jax.config.values.items())
    return repr((jax.default_backend(), devices, flags))


def describe(x) -> object:
    """A JSON-able description of ``x`` that determines it: dataclasses field by field,
    arrays by dtype, shape and the SHA-256 of their bytes; ``Uncacheable`` for anything else
    (functions, open objects)."""
    if x is None or isinstance(x, bool | int | str):
        return x
    if isinstance(x, float):
        return repr(x)  # exact: repr round-trips
    if isinstance(x, tuple | list):
        return [type(x).__name__, [describe(v) for v in x]]
    if isinstance(x, dict):
        return ["dict", [[describe(k), describe(v)] for k, v in sorted(x.items(), key=str)]]
    if isinstance(x, jax.Array | np.ndarray | np.generic):
        if isinstance(x, jax.Array) and jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
            x = jax.random.key_data(x)
        a = np.asarray(x)
        return ["array", str(a.dtype), list(a.shape), hashlib.sha256(a.tobytes()).hexdigest()]
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return [f"{type(x).__module__}.{type(x).__qualname__}",
                [[f.name, describe(getattr(x, f.name))] for f in dataclasses.fields(x)]]
    raise Uncacheable(f"cannot describe a {type(x).__qualname__}")


def signature(args) -> str:
    """The arguments' tree structure, shapes, dtypes and weak types, as text."""
    leaves, tree = jax.tree_util.tree_flatten(args)
    avals = [(tuple(np.shape(a)), str(jax.typeof(a).dtype), jax.typeof(a).weak_type)
             for a in leaves]
    return repr((str(tree), avals))


def _single_device(args) -> bool:
    return all(len(a.devices()) == 1 for a in jax.tree_util.tree_leaves(args)
               if isinstance(a, jax.Array))


def _node_types(tree) -> list[type]:
    """The custom pytree node types (dataclasses) in a tree structure."""
    out, stack = [], [tree]
    while stack:
        t = stack.pop()
        data = t.node_data()
        if data is not None and dataclasses.is_dataclass(data[0]) and data[0] not in out:
            out.append(data[0])
        stack.extend(t.children())
    return out


def _encode(aux):
    if isinstance(aux, tuple | list):
        return {"tuple" if isinstance(aux, tuple) else "list": [_encode(v) for v in aux]}
    if aux is None or isinstance(aux, bool | int | float | str):
        return aux
    raise Uncacheable(f"pytree metadata of type {type(aux).__qualname__}")


def _decode(v):
    if isinstance(v, dict):
        kind, items = next(iter(v.items()))
        items = [_decode(x) for x in items]
        return tuple(items) if kind == "tuple" else items
    return v


_registered: set[type] = set()


def _register(cls: type) -> None:
    """Let ``jax.export`` serialise the pytree node type ``cls`` (its metadata as JSON)."""
    if cls in _registered:
        return
    export.register_pytree_node_serialization(
        cls, serialized_name=f"{cls.__module__}.{cls.__qualname__}",
        serialize_auxdata=lambda aux: json.dumps(_encode(aux)).encode(),
        deserialize_auxdata=lambda data: _decode(json.loads(data)))
    _registered.add(cls)


def _resolve(name: str) -> type | None:
    """An already imported antjax class by its qualified name (nothing is imported)."""
    module, _, qualname = name.rpartition(".")
    if not module.startswith("antjax.") or module not in sys.modules:
        return None
    obj = sys.modules[module]
    for part in qualname.split("."):
        obj = getattr(obj, part, None)
    return obj if isinstance(obj, type) and dataclasses.is_dataclass(obj) else None


def _write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


def _load(path: Path) -> export.Exported | None:
    """The stored program at ``path`` (None when there is none or it cannot be read)."""
    try:
        head = json.loads(path.with_suffix(".json").read_text())
        if head.get("version") != ENTRY_VERSION:
            return None
        types = [_resolve(n) for n in head["types"]]
        if None in types:
            return None
        for cls in types:
            _register(cls)
        return export.deserialize(bytearray(path.read_bytes()))
    except Exception:  # noqa: BLE001 — a torn or foreign entry, any parse error: a miss
        return None


def _store(fn, args, path: Path) -> export.Exported:
    """Export ``fn`` for ``args`` and store it at ``path`` (its node types beside it)."""
    exported = export.export(jax.jit(fn))(*args)
    types = _node_types(exported.in_tree)
    types += [t for t in _node_types(exported.out_tree) if t not in types]
    for cls in types:
        _register(cls)
    blob = exported.serialize()
    path.parent.mkdir(parents=True, exist_ok=True)
    _write(path, bytes(blob))
    _write(path.with_suffix(".json"), json.dumps(
        {"version": ENTRY_VERSION, "types": [f"{t.__module__}.{t.__qualname__}" for t in types],
         "function": fn.__qualname__}).encode())
    return exported


def key(fn, args) -> str:
    """The stored program's key for ``fn(*args)`` (module docstring); ``Uncacheable``."""
    callee = describe(getattr(fn, "__self__", None))
    text = json.dumps([ENTRY_VERSION, code_digest(), environment(), fn.__qualname__, callee,
                       signature(args)])
    return hashlib.sha256(text.encode()).hexdigest()


# Programs that cannot be stored (the native engine's host callbacks), by key: the jitted call
# of the first callee with that key, kept for equal callees in this process (the runs of a
# study's worker share one config but for the seed), so that a later one skips its tracing and
# XLA's compilation too (XLA's cache does not keep programs with host callbacks). The newest
# UNSTORABLE_KEPT, least recently used dropped first.
_unstorable: collections.OrderedDict[str, object] = collections.OrderedDict()
UNSTORABLE_KEPT = 16


def _kept_unstorable(k: str, fn):
    """The jitted call kept for key ``k``, made from ``fn`` when there is none yet."""
    jitted = _unstorable.pop(k, None) or jax.jit(fn)
    _unstorable[k] = jitted
    while len(_unstorable) > UNSTORABLE_KEPT:
        _unstorable.popitem(last=False)
    return jitted


class Program:
    """``jax.jit(fn)``, with the traced program taken from and kept in :func:`folder`."""

    def __init__(self, fn):
        self.fn = fn
        self._by_signature: dict[str, object] = {}
        self.loaded = 0  # programs read from the cache (tests, benchmarks)

    def _build(self, args):
        where = folder()
        if where is None or not _single_device(args):
            return jax.jit(self.fn)
        try:
            k = key(self.fn, args)
        except Uncacheable:
            return jax.jit(self.fn)
        if k in _unstorable:
            return _kept_unstorable(k, self.fn)
        path = where / f"{k}.bin"
        exported = _load(path)
        if exported is not None:
            self.loaded += 1
        else:
            try:
                exported = _store(self.fn, args, path)
            except (*_EXPORT_ERRORS, Uncacheable, OSError):
                return _kept_unstorable(k, self.fn)
        return jax.jit(exported.call)

    def jitted(self, *args):
        """The jitted callable for arguments like ``args`` (arrays or ``ShapeDtypeStruct``s,
        for ahead-of-time ``.trace(*args).lower().compile()``)."""
        sig = signature(args)
        if sig not in self._by_signature:
            self._by_signature[sig] = self._build(args)
        return self._by_signature[sig]

    def __call__(self, *args):
        return self.jitted(*args)(*args)
