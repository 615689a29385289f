"""A run folder's ``code.json``: which code made which of its generations, so that a run never
mixes code versions unnoticed.

``code.json`` holds ``{"segments": [{"from_generation": g, ...record}, ...]}``, one segment
per code that evolved the run (``antjax.provenance.record``: recorded bits, sources, Python,
library versions), each from the first generation it made. A new run writes one segment from
generation 0. A resume compares the last segment with this process's code: code that makes
other runs (``provenance.differences``) is refused, naming what differs, unless forced; a
forced resume by other code appends a segment from the first generation it makes, so the
folder says which generations which code made. A folder from before this file (or whose
writer was killed before it) gets its first segment at its resume, from the generation the
resume makes first: the generations before it were made by code nobody recorded.
"""

from __future__ import annotations

import json
from pathlib import Path

from antjax import provenance
from antjax.evolve.folder import replace_text

CODE_FILE = "code.json"


def segments(folder: str | Path) -> list[dict]:
    """The folder's segments, oldest first (empty when it has no ``code.json``)."""
    path = Path(folder) / CODE_FILE
    if not path.exists():
        return []
    try:
        found = json.loads(path.read_text())["segments"]
    except (ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{path} is not a code record ({err}): restore it, or remove it to "
                         "resume without knowing which code made the run so far") from None
    return found


def _write(folder: Path, found: list[dict]) -> None:
    replace_text(folder / CODE_FILE, json.dumps({"segments": found}, indent=1) + "\n")


def start(folder: str | Path) -> None:
    """Record this process's code as the maker of a new run (from generation 0)."""
    _write(Path(folder), [{"from_generation": 0, **provenance.record()}])


def check_resume(folder: str | Path, force: bool) -> None:
    """Refuse (``ValueError``, naming what differs: ``provenance.differences``) to resume the
    folder's run by code other than the one that made its last generations, unless
    ``force``. Nothing is written."""
    found = segments(folder)
    if not found:
        return
    diffs = provenance.differences(found[-1], provenance.record())
    if diffs and not force:
        raise ValueError(f"the run in {folder} was evolved by other code ({'; '.join(diffs)}; "
                         f"{Path(folder) / CODE_FILE}): a run must not mix code versions. "
                         "Start a new run, or resume with --force to continue it anyway "
                         f"({CODE_FILE} then records from which generation this code ran)")


def continue_from(folder: str | Path, generation: int) -> None:
    """Record this process's code as the maker of the run from ``generation`` on, unless the
    last segment's code makes the same runs (then the record stays as it is)."""
    folder = Path(folder)
    found = segments(folder)
    if found and not provenance.differences(found[-1], provenance.record()):
        return
    _write(folder, [*found, {"from_generation": generation, **provenance.record()}])
