"""Which code makes a run (antjax.provenance): the recorded bits, the record of this process,
and what two records disagree on, by hand-made records."""

from __future__ import annotations

import importlib.metadata
import json
import platform

import jax
import pytest

from antjax import provenance


def test_recorded_bits_name_the_golden_files(tmp_path):
    golden = tmp_path / "golden"
    golden.mkdir()
    assert provenance.recorded_bits(golden) is None
    (golden / "a.jsonl").write_text('{"best": 0.5}\n')
    bits = provenance.recorded_bits(golden)
    (golden / "a.jsonl").write_text('{"best": 0.25}\n')
    assert provenance.recorded_bits(golden) not in (None, bits)
    (golden / "a.jsonl").write_text('{"best": 0.5}\n')
    (golden / "b.jsonl").write_text("")
    assert provenance.recorded_bits(golden) != bits  # one more case: other bits
    assert len(provenance.recorded_bits()) == 64  # the source tree's own golden files


def test_the_record_names_this_process_code_and_is_json():
    ours = provenance.record()
    assert json.loads(json.dumps(ours)) == ours
    assert ours["recorded_bits"] == provenance.recorded_bits()
    assert len(ours["sources"]) == 64
    assert ours["python"] == "{}.{}".format(*platform.python_version_tuple()[:2])
    assert ours["libraries"]["jax"] == jax.__version__
    assert ours["libraries"]["numba"] == importlib.metadata.version("numba")
    assert set(ours["libraries"]) == set(provenance.LIBRARIES)
    assert provenance.library_versions(("no-such-distribution",)) == {
        "no-such-distribution": provenance.ABSENT}
    assert provenance.differences(ours, ours) == []


BASE = {"recorded_bits": "a" * 64, "sources": "s" * 64, "python": "3.11",
        "libraries": {"jax": "0.10.2", "numba": "0.68.1"}}


@pytest.mark.parametrize(("change", "want"), [
    ({"sources": "t" * 64}, []),  # same recorded bits: the same runs, whatever the sources
    ({"recorded_bits": "b" * 64}, ["recorded bits aaaaaaaaaaaa… → bbbbbbbbbbbb…"]),
    ({"recorded_bits": None}, []),  # no bits on one side: the sources decide, and agree
    ({"recorded_bits": None, "sources": "t" * 64},
     ["antjax sources ssssssssssss… → tttttttttttt… (no recorded bits to compare)"]),
    ({"python": "3.12"}, ["Python 3.11 → 3.12"]),
    ({"libraries": {"jax": "0.10.2", "numba": "0.69.0"}}, ["numba 0.68.1 → 0.69.0"]),
    ({"libraries": {"jax": "0.10.2"}}, [f"numba 0.68.1 → {provenance.ABSENT}"]),
    ({"python": "3.12", "libraries": {"jax": "0.11.0", "numba": "0.68.1"}},
     ["Python 3.11 → 3.12", "jax 0.10.2 → 0.11.0"]),
])
def test_differences_name_what_makes_other_runs(change, want):
    assert provenance.differences(BASE, BASE | change) == want
