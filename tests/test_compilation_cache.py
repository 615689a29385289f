"""The persistent compilation cache: where ``ANTJAX_COMPILATION_CACHE`` puts it, and that a
fresh process with antjax imported really writes its compiled programs there (and only there)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import jax
import pytest

from antjax import compilation_cache as cc

VERSION = f"jax-{jax.__version__}"


@pytest.mark.parametrize("value", [None, "", "on", "ON", "1", "true", "yes"])
def test_on_is_the_user_cache_folder(value, tmp_path):
    env = {"XDG_CACHE_HOME": str(tmp_path)} | ({} if value is None else {cc.ENV: value})
    assert cc.folder(env) == tmp_path / "antjax" / VERSION


def test_without_xdg_it_is_under_the_home_folder():
    assert cc.folder({}) == Path.home() / ".cache" / "antjax" / VERSION


@pytest.mark.parametrize("value", ["off", "OFF", "0", "false", "no", " off "])
def test_off(value):
    assert cc.folder({cc.ENV: value}) is None


def test_a_path_is_the_folder(tmp_path):
    assert cc.folder({cc.ENV: str(tmp_path / "c")}) == tmp_path / "c"
    assert cc.folder({cc.ENV: "~/x"}) == Path.home() / "x"


PROBE = """
import jax, jax.numpy as jnp
import antjax
print(jax.config.jax_compilation_cache_dir)
jax.jit(lambda x: jnp.sin(x) @ x.T)(jnp.ones((8, 8))).block_until_ready()
"""


def _probe(tmp_path, **env) -> str:
    base = {k: v for k, v in os.environ.items()
            if k not in (cc.ENV, "JAX_COMPILATION_CACHE_DIR", "XDG_CACHE_HOME")}
    out = subprocess.run([sys.executable, "-c", PROBE], env=base | env, capture_output=True,
                         text=True, check=True, cwd=tmp_path)
    return out.stdout.strip()


def _files(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.is_file()] if folder.exists() else []


def test_import_turns_it_on_and_writes_there(tmp_path):
    home = tmp_path / "xdg"
    assert _probe(tmp_path, XDG_CACHE_HOME=str(home)) == str(home / "antjax" / VERSION)
    assert _files(home / "antjax" / VERSION)


def test_off_writes_nothing(tmp_path):
    home = tmp_path / "xdg"
    assert _probe(tmp_path, XDG_CACHE_HOME=str(home), **{cc.ENV: "off"}) == "None"
    assert not _files(tmp_path)


def test_a_folder_given_to_jax_is_kept(tmp_path):
    mine = tmp_path / "mine"
    assert _probe(tmp_path, XDG_CACHE_HOME=str(tmp_path / "xdg"),
                  JAX_COMPILATION_CACHE_DIR=str(mine),
                  JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS="0") == str(mine)
    assert _files(mine) and not _files(tmp_path / "xdg")
