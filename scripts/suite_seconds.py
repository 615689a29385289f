"""tests/file_seconds.json from a measured run of the suite: the seconds each test file took.

    python -m pytest --junitxml=/tmp/suite.xml      # the default run, as .ci/run runs it
    python scripts/suite_seconds.py /tmp/suite.xml

tests/conftest.py hands the files to pytest-xdist's two workers heaviest first by this table
(longest processing time first), so no heavy file starts last while the other worker idles.
The table only orders the files: a stale one costs a little time, never a result; a file it
does not name goes first. A file's seconds are the sum of its tests' setup, call and teardown
(junit's ``time``), rounded to 0.1 s.
"""

from __future__ import annotations

import argparse
import json
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

TABLE = Path(__file__).resolve().parents[1] / "tests" / "file_seconds.json"


def file_seconds(junit: Path) -> dict[str, float]:
    """{test file name: seconds} from a junit XML report, heaviest first."""
    seconds = Counter()
    for case in ET.parse(junit).getroot().iter("testcase"):
        # classname: tests.test_x (or tests.test_x.TestY for a test class)
        classname = case.get("classname", "")
        module = next((p for p in classname.split(".") if p.startswith("test_")), None)
        if module is None:
            raise ValueError(f"{junit}: testcase classname {classname!r} names no test_*.py "
                             "module (a report of this project's tests/ is expected)")
        seconds[f"{module}.py"] += float(case.get("time", 0.0))
    return {name: round(s, 1) for name, s in seconds.most_common()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("junit", type=Path, help="pytest --junitxml report of the suite")
    parser.add_argument("--out", type=Path, default=TABLE, help=f"default: {TABLE}")
    args = parser.parse_args(argv)
    args.out.write_text(json.dumps(file_seconds(args.junit), indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
