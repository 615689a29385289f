"""Property test (issue 12): an invalid value for any config field, given to ``antjax evolve``
as ``--set``, is one ``antjax: error:`` line naming the field, exit status 2, no traceback,
and no file created. Values are drawn from each field's own metadata (type, bounds, choices),
so a new field is covered as soon as it exists."""

from __future__ import annotations

import dataclasses
import math
import types
import typing

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from antjax import cli
from antjax.config import MAX_SEED, SECTIONS, TOP_LEVEL, RunConfig

# A TOML value of another type than the field's.
WRONG = {
    int: st.one_of(st.booleans(), st.floats(allow_nan=False, allow_infinity=False)
                   .filter(lambda x: x != int(x)), st.text("abcxyz", min_size=1)),
    float: st.one_of(st.booleans(), st.text("abcxyz", min_size=1), st.just([1.0])),
    bool: st.one_of(st.integers(), st.floats(allow_nan=False), st.text("abcxyz", min_size=1)),
    str: st.one_of(st.integers(), st.booleans(), st.floats(allow_nan=False)),
}


def _scalar(kind, lo, hi, choices):
    """Invalid values of one scalar of type ``kind`` with bounds / choices."""
    bad = [WRONG[kind]]
    if choices is not None:
        bad.append(st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1)
                   .filter(lambda v: v not in choices) if kind is str
                   else st.integers().filter(lambda v: v not in choices))
    if kind is int:
        if lo is not None:
            bad.append(st.integers(max_value=int(lo) - 1))
        if hi is not None:
            bad.append(st.integers(min_value=int(hi) + 1))
    if kind is float:
        bad.append(st.sampled_from([math.nan, math.inf, -math.inf]))
        if lo is not None:
            bad.append(st.floats(max_value=lo, exclude_max=True, allow_infinity=False))
        if hi is not None:
            bad.append(st.floats(min_value=hi, exclude_min=True, allow_infinity=False))
    return st.one_of(bad)


def invalid_values(annotation, meta):
    """A strategy of values that the field's own checks must refuse."""
    lo, hi, choices = meta.get("lo"), meta.get("hi"), meta.get("choices")
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        annotation = next(a for a in typing.get_args(annotation) if a is not type(None))
    if typing.get_origin(annotation) is tuple:
        args = typing.get_args(annotation)
        inner = args[0]
        element = _scalar(inner, lo, hi, choices)
        good = st.just(lo if lo is not None else (hi if hi is not None else 1))
        if len(args) == 2 and args[1] is Ellipsis:
            return st.one_of(WRONG[inner].filter(lambda v: not isinstance(v, list)),
                             st.lists(element, min_size=1, max_size=3))
        n = len(args)
        wrong_length = st.lists(good.map(inner), max_size=n + 2).filter(lambda v: len(v) != n)
        one_bad = st.tuples(st.integers(0, n - 1), element).map(
            lambda ie: [ie[1] if i == ie[0] else inner(lo if lo is not None else 1)
                        for i in range(n)])
        return st.one_of(wrong_length, one_bad, st.text("abc", min_size=1))
    return _scalar(annotation, lo, hi, choices)


def toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value + '"'
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") \
            if math.isinf(value) else repr(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml(v) for v in value) + "]"
    return str(value)


def _fields():
    """(name as --set takes it, name the error must give, strategy) of every config field."""
    out = []
    for section, cls in SECTIONS.items():
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            out.append((f"{section}.{f.name}", f"{section}.{f.name}",
                        invalid_values(hints[f.name], f.metadata)))
    hints = typing.get_type_hints(RunConfig)
    tops = {"controller": st.text("abcdefghijklmnopqrstuvwxyz", min_size=1)
            .filter(lambda v: v not in ("ant", "fc", "pc", "neat")) | WRONG[str],
            "algorithm": st.text("abcdefghijklmnopqrstuvwxyz", min_size=1)
            .filter(lambda v: v not in ("ga", "es")) | WRONG[str],
            "seed": st.integers(max_value=-1) | st.integers(min_value=MAX_SEED + 1)
            | WRONG[int]}
    assert set(tops) == set(TOP_LEVEL) and set(TOP_LEVEL) <= set(hints)
    out += [(f"run.{name}", f"run.{name}", s) for name, s in tops.items()]
    return out


FIELDS = _fields()


def test_every_config_field_is_drawn():
    names = {name for name, _, _ in FIELDS}
    assert len(names) == sum(len(dataclasses.fields(c)) for c in SECTIONS.values()) + 3


@pytest.fixture(scope="module")
def config(tmp_path_factory):
    """A config file of defaults only (in its own folder: the checks look at tmp_path)."""
    path = tmp_path_factory.mktemp("config") / "defaults.toml"
    path.write_text("# every value at its default\n")
    return path


@pytest.mark.parametrize("name, needle, values", FIELDS, ids=[f[0] for f in FIELDS])
@settings(max_examples=12, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_an_invalid_value_is_one_line_naming_the_field(config, tmp_path, capsys, name,
                                                       needle, values, data):
    value = data.draw(values)
    out = tmp_path / "out"
    status = cli.main(["evolve", str(config), "--out", str(out), "--no-render", "--set",
                       f"{name}={toml(value)}"])
    err = capsys.readouterr().err.strip()
    assert status == 2, (name, value, err)
    assert err.startswith("antjax: error:") and "\n" not in err, err
    assert "Traceback" not in err and needle in err, (needle, err)
    assert not out.exists() and list(tmp_path.iterdir()) == []
