"""Which code makes a run: its recorded bits, the antjax sources, and the libraries that compute
a run's bits.

A run must never mix code versions: generations made by code that gives other bits would make
one run of two. Three things decide a run's bits besides its config:

* antjax itself, named by its **recorded bits**: the SHA-256 of the golden metrics files
  (``tests/golden/*.jsonl``, names and bytes). tests/test_golden.py checks every controller
  kind against them, and a change that alters a run's bits must regenerate them, so code with
  the same recorded bits makes the same runs. An antjax installed without its tests has none;
  it is then named by the SHA-256 of its sources (every module, names and bytes), which any
  edit changes.
* the libraries that compute the bits (``LIBRARIES``: JAX and XLA, NumPy, numba's kernels,
  optax's ES, neat-python's breeding), by version; a new dependency that computes any of a
  run's bits belongs there;
* Python (major.minor: neat-python draws with its ``random``).

``record()`` is this process's; ``differences`` says what two records disagree on.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import platform
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
# The golden metrics of the byte-identity test (tests/test_golden.py), in the source tree.
GOLDEN = PACKAGE.parent / "tests" / "golden"
LIBRARIES = ("jax", "jaxlib", "numpy", "numba", "optax", "neat-python")
ABSENT = "not installed"


def recorded_bits(golden: Path = GOLDEN) -> str | None:
    """SHA-256 (hex) over the golden metrics files (``golden/*.jsonl``, names and bytes) of
    the source tree antjax runs from; None when it runs without that tree's tests."""
    files = sorted(golden.glob("*.jsonl"))
    if not files:
        return None
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


@functools.cache
def source_digest() -> str:
    """SHA-256 (hex) of the antjax sources: every module's path in the package and bytes."""
    h = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        h.update(str(path.relative_to(PACKAGE)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def library_versions(names: tuple[str, ...] = LIBRARIES) -> dict[str, str]:
    """The installed version of each distribution in ``names`` (``ABSENT`` when it is not)."""
    versions = {}
    for name in names:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = ABSENT
    return versions


@functools.cache
def record() -> dict:
    """This process's code: recorded bits (None without the tests), sources digest, Python
    (major.minor) and ``library_versions()``. JSON-able; the same for every call."""
    return {"recorded_bits": recorded_bits(), "sources": source_digest(),
            "python": ".".join(platform.python_version_tuple()[:2]),
            "libraries": library_versions()}


def _short(value) -> str:
    return "none" if value is None else str(value)[:12] + ("…" if len(str(value)) > 12 else "")


def differences(theirs: dict, ours: dict) -> list[str]:
    """What makes the code of record ``theirs`` other than that of ``ours``, one phrase each
    ("recorded bits 1a2b3c… → 4d5e6f…", "numba 0.68.1 → 0.69.0"); empty when they make the
    same runs. antjax is compared by its recorded bits when both records name them (the same
    bits, whatever else changed in the sources), by its sources otherwise."""
    out = []
    a, b = theirs.get("recorded_bits"), ours.get("recorded_bits")
    if a is not None and b is not None:
        if a != b:
            out.append(f"recorded bits {_short(a)} → {_short(b)}")
    elif theirs.get("sources") != ours.get("sources"):
        out.append(f"antjax sources {_short(theirs.get('sources'))} → "
                   f"{_short(ours.get('sources'))} (no recorded bits to compare)")
    if theirs.get("python") != ours.get("python"):
        out.append(f"Python {theirs.get('python')} → {ours.get('python')}")
    libs_a, libs_b = theirs.get("libraries", {}), ours.get("libraries", {})
    for name in sorted(set(libs_a) | set(libs_b)):
        va, vb = libs_a.get(name, ABSENT), libs_b.get(name, ABSENT)
        if va != vb:
            out.append(f"{name} {va} → {vb}")
    return out
