"""The floors of docs/architecture.md as import contracts (``[tool.importlinter]`` in
pyproject.toml), checked with import-linter: the tree keeps them, every module of antjax is
on a floor, and a real breach of each kind is caught."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINT = [sys.executable, "-c", "from importlinter.cli import lint_imports_command as c; c()"]


def _lint(root: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` with ``root``'s pyproject.toml over the antjax package under ``root``."""
    env = os.environ | {"PYTHONPATH": str(root)}
    return subprocess.run([*LINT, "--no-cache", "--no-logo", "--config",
                           str(root / "pyproject.toml")],
                          cwd=root, env=env, capture_output=True, text=True, timeout=120)


def _contracts() -> list[dict]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"][
        "contracts"]


def test_the_tree_keeps_every_contract():
    done = _lint(ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout


def test_every_module_of_antjax_is_on_a_floor():
    """A new top-level module or subpackage must be placed in the floors contract (the
    reference has its own contracts)."""
    floors = next(c for c in _contracts() if c["id"] == "floors")
    placed = {m.strip() for layer in floors["layers"] for m in layer.replace(":", "|").split("|")}
    have = {f"antjax.{p.stem if p.is_file() else p.name}" for p in (ROOT / "antjax").iterdir()
            if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").exists()}
    assert have - {"antjax.reference"} == placed


# A breach of each contract, added to a copy of the tree: module -> the module it imports
# there (import-linter reports an external package by its top-level name).
BREACHES = {
    "antjax.world.layout": "antjax.evolve.loop",  # world below evolve
    "antjax.tissue.develop": "antjax.world.state",  # world and tissue independent
    "antjax.stats": "antjax.config",  # the ground modules independent
    "antjax.reference.world": "jax",  # the reference: plain NumPy
    "antjax.evolve.champion": "antjax.reference.world",  # the reference: tests only
    "antjax.evolve.loop": "matplotlib",  # matplotlib: render / plot / figures only
}


def test_every_kind_of_breach_is_caught(tmp_path):
    """One breach of each contract in a copy of the tree: every contract breaks, and the
    report names each added import."""
    shutil.copytree(ROOT / "antjax", tmp_path / "antjax",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    for module, target in BREACHES.items():
        with open(tmp_path / (module.replace(".", "/") + ".py"), "a") as fh:
            fh.write(f"\nimport {target}  # noqa\n")
    done = _lint(tmp_path)
    assert done.returncode == 1, done.stdout + done.stderr
    assert f"Contracts: 0 kept, {len(_contracts())} broken." in done.stdout, done.stdout
    for module, target in BREACHES.items():
        assert f"{module} -> {target} (l." in done.stdout, (module, done.stdout)
