"""The validation machinery of the config sections: a field's allowed values live in its
metadata (``_spec``: ``lo``/``hi`` bounds or ``choices``), so one generic validator
(``_check_fields``) gives every bad value the same kind of message; ``_fail`` builds it.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import field
from typing import Any

from antjax.config.spec import AUTO


def _spec(default: Any, *, lo: float | None = None, hi: float | None = None,
          choices: tuple | None = None, doc: str = "") -> Any:
    """A dataclass field with validation metadata (inclusive bounds or a set of choices)."""
    meta = {"lo": lo, "hi": hi, "choices": choices, "doc": doc}
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata=meta)
    return field(default=default, metadata=meta)


def _fail(section: str, name: str, value: Any, allowed: str) -> ValueError:
    return ValueError(f"{section}.{name} = {value!r} is not allowed: {allowed}")


def _coerce(section: str, name: str, value: Any, annotation: Any) -> Any:
    """Check ``value`` against the field's type; ints are accepted where floats are expected,
    lists where tuples are expected. Returns the value in its canonical Python type."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(annotation)
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        if isinstance(value, str) and str in inner:  # e.g. int | str: a word such as "auto"
            return value
        return _coerce(section, name, value, inner[0])
    if origin is tuple:
        args = typing.get_args(annotation)
        if len(args) == 2 and args[1] is Ellipsis:  # tuple[T, ...]: any length
            if not isinstance(value, list | tuple):
                raise _fail(section, name, value, "must be a list")
            return tuple(_coerce(section, name, v, args[0]) for v in value)
        if not isinstance(value, list | tuple) or len(value) != len(args):
            raise _fail(section, name, value, f"must be a list of {len(args)} values")
        return tuple(_coerce(section, name, v, a) for v, a in zip(value, args, strict=True))
    if annotation is bool:
        if not isinstance(value, bool):
            raise _fail(section, name, value, "must be true or false")
        return value
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _fail(section, name, value, "must be an integer")
        return value
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise _fail(section, name, value, "must be a number")
        try:
            value = float(value)
        except OverflowError:  # an integer beyond any float
            raise _fail(section, name, value, "must be a finite number") from None
        if not math.isfinite(value):  # NaN passes every bound check, inf is never meant
            raise _fail(section, name, value, "must be a finite number")
        return value
    if annotation is str:
        if not isinstance(value, str):
            raise _fail(section, name, value, "must be a string")
        return value
    raise TypeError(f"unsupported config annotation {annotation!r} for {section}.{name}")


def _check_fields(section: str, obj: Any) -> None:
    """Per-field type, range and choice checks from the dataclass metadata."""
    hints = typing.get_type_hints(type(obj))
    for f in dataclasses.fields(obj):
        value = _coerce(section, f.name, getattr(obj, f.name), hints[f.name])
        object.__setattr__(obj, f.name, value)
        meta = f.metadata
        if value is None:
            continue
        items = value if isinstance(value, tuple) else (value,)
        for v in items:
            if meta.get("choices") is not None and v not in meta["choices"]:
                raise _fail(section, f.name, value, f"must be one of {meta['choices']}")
            lo, hi = meta.get("lo"), meta.get("hi")
            if isinstance(v, str):  # a word of an int | str field ("auto"): no bounds
                continue
            if lo is not None and v < lo or hi is not None and v > hi:
                rng = f"[{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]"
                raise _fail(section, f.name, value, f"must be in {rng}")


def _check_auto_or_int(section: str, obj: Any, name: str) -> None:
    """A field that is the word "auto" or an integer within its metadata's bounds; any other
    value is refused with one message naming both."""
    value = getattr(obj, name)
    meta = next(f.metadata for f in dataclasses.fields(obj) if f.name == name)
    lo, hi = meta.get("lo"), meta.get("hi")
    if value == AUTO:
        return
    if isinstance(value, bool) or not isinstance(value, int) or \
            lo is not None and value < lo or hi is not None and value > hi:
        rng = f" in [{lo}, {hi}]" if hi is not None else f" >= {lo}" if lo is not None else ""
        raise _fail(section, name, value, f'must be an integer{rng} or "auto"')
