"""Property test (issue 28): a bad value for any command-line flag of any command (another
type, out of its range, not one of its choices) is one ``antjax: error:`` line naming the
flag, exit status 2, no usage block, no traceback and no file. The flags and their ranges are
read from the parser itself, so a new flag is covered as soon as it exists; config fields
(``--set``) are ``tests/test_config_property.py``'s."""

from __future__ import annotations

import argparse
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from antjax import cli

NOT_A_NUMBER = st.text("abcxyz-_.", min_size=1).filter(lambda t: not _parses(float, t))


def _parses(kind, text: str) -> bool:
    try:
        kind(text)
    except ValueError:
        return False
    return True


def bad_values(action: argparse.Action):
    """A strategy of strings that ``action``'s own type or choices must refuse."""
    if action.choices is not None:
        return st.text("abcdefghijklmnopqrstuvwxyz", min_size=1).filter(
            lambda t: t not in action.choices)
    kind = getattr(action.type, "kind", action.type)
    bad = [NOT_A_NUMBER]
    if kind is int:
        bad.append(st.floats(allow_nan=False, allow_infinity=False)
                   .filter(lambda x: x != int(x)).map(repr))
    lo, hi = getattr(action.type, "lo", None), getattr(action.type, "hi", None)
    if lo is not None:
        bad.append(st.integers(max_value=math.ceil(lo) - 1).map(str) if kind is int
                   else st.floats(max_value=lo, exclude_max=True).map(repr))
    if hi is not None:
        bad.append(st.integers(min_value=math.floor(hi) + 1).map(str) if kind is int
                   else st.floats(min_value=hi, exclude_min=True).map(repr))
    if kind is float:
        bad.append(st.sampled_from(["nan", "inf", "-inf"]))
    return st.one_of(bad)


def flags() -> list[tuple[str, list[str], argparse.Action]]:
    """(command, its required positionals, flag) for every flag that takes a typed value."""
    sub = next(a for a in cli.build_parser()._actions
               if isinstance(a, argparse._SubParsersAction))
    out = []
    for command, parser in sub.choices.items():
        positionals = [a.choices[0] if a.choices else "DIR" for a in parser._actions
                       if not a.option_strings and a.nargs is None]
        out += [(command, positionals, a) for a in parser._actions
                if a.option_strings and (a.type is not None or a.choices is not None)]
    return out


FLAGS = flags()


def test_every_typed_flag_is_covered():
    names = {(c, a.option_strings[0]) for c, _, a in FLAGS}
    assert {("episode", "--seed"), ("episode", "--p"), ("render", "--every"),
            ("evaluate", "--scenarios"), ("baseline", "--beacon")} <= names
    assert len(FLAGS) >= 15


@pytest.mark.parametrize("command, positionals, action", FLAGS,
                         ids=[f"{c} {a.option_strings[0]}" for c, _, a in FLAGS])
@settings(max_examples=15, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_bad_flag_value_is_one_line_naming_the_flag(command, positionals, action, data,
                                                      tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    value = data.draw(bad_values(action))
    flag = action.option_strings[0]
    assert cli.main([command, *positionals, f"{flag}={value}"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"antjax: error: antjax {command}: argument {flag}") and "\n" not in err
    assert "usage:" not in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
