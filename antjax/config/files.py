"""TOML in and out: a run config from a file and ``--set`` overrides, and back to TOML text.
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import Any

from antjax.config.sections import SECTIONS, RunConfig, WorldConfig


def to_toml(config: dict[str, Any]) -> str:
    """A config dict (top-level scalars, then one table per section) as TOML text."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    lines = [f"{k} = {value(v)}" for k, v in config.items() if not isinstance(v, dict)]
    for name, table in config.items():
        if isinstance(table, dict):
            lines += ["", f"[{name}]"] + [f"{k} = {value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


# Settings that existed once, with why they went (a config that still sets one is refused).
REMOVED_KEYS = {("tissue", "tie_tolerance"): "SPEC §6.8 made concentration ties exact"}


def build_section(name: str, values: dict[str, Any]) -> Any:
    """Build a section dataclass from a TOML table, rejecting unknown keys by name."""
    if name not in SECTIONS:
        raise ValueError(f"unknown config section [{name}]: allowed are {sorted(SECTIONS)}")
    cls = SECTIONS[name]
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    for key in unknown:
        if (name, key) in REMOVED_KEYS:
            raise ValueError(f"{name}.{key} is no longer a setting: {REMOVED_KEYS[name, key]}; "
                             "delete it from the config")
    if unknown:
        raise ValueError(f"unknown key {name}.{unknown[0]}: allowed keys are {sorted(known)}")
    return cls(**values)


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file into a dict, with the file named in any syntax error."""
    if Path(path).is_dir():
        raise ValueError(f"{path} is a folder, not a TOML config file")
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{path}: invalid TOML: {err}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{path} is not a TOML text file (not UTF-8 text)") from None
    except OSError as err:
        if isinstance(err, FileNotFoundError):
            raise
        raise ValueError(f"{path}: cannot be read ({err.strerror})") from None


def load_world(path: str | Path) -> WorldConfig:
    """The ``[world]`` section of a TOML config file."""
    return build_section("world", load_toml(path).get("world", {}))


def parse_override(text: str) -> tuple[str, str, Any]:
    """``section.key=value`` (value in TOML syntax, bare words read as strings)."""
    name, sep, raw = text.partition("=")
    section, dot, key = name.strip().partition(".")
    if not sep or not dot or not key:
        raise ValueError(f"--set {text!r}: expected section.key=value, e.g. world.n_robots=8")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return section, key, value


TOP_LEVEL = ("controller", "algorithm", "seed")


def load_run(path: str | Path | None, overrides: list[str] = ()) -> RunConfig:
    """A ``RunConfig`` from a TOML file (defaults where absent) with ``--set`` overrides.

    Overrides are ``section.key=value``; the top-level keys are ``run.controller``,
    ``run.algorithm`` and ``run.seed`` (or plain ``controller=...``, ``seed=...``).
    """
    raw = dict(load_toml(path)) if path is not None else {}
    for name in SECTIONS:
        if not isinstance(raw.get(name, {}), dict):
            raise ValueError(f"{name} = {raw[name]!r} is not allowed: [{name}] must be a "
                             "table of settings")
    tables = {name: dict(raw.pop(name, {})) for name in SECTIONS}
    top = {k: raw.pop(k) for k in TOP_LEVEL if k in raw}
    if raw:
        key = sorted(raw)[0]
        raise ValueError(f"unknown config key or section {key!r}: allowed sections are "
                         f"{sorted(SECTIONS)} and top-level keys {list(TOP_LEVEL)}")
    for text in overrides:
        if "." not in text.partition("=")[0]:
            text = "run." + text
        section, key, value = parse_override(text)
        if section == "run":
            if key not in TOP_LEVEL:
                raise ValueError(f"--set {text!r}: top-level keys are {list(TOP_LEVEL)}")
            top[key] = value
        elif section in tables:
            tables[section][key] = value
        else:
            raise ValueError(f"--set {text!r}: unknown section {section!r}, "
                             f"allowed are {sorted(SECTIONS)} and run")
    sections = {name: build_section(name, values) for name, values in tables.items()}
    return RunConfig(**sections, **top)
