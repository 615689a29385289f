"""Tests for antjax.evolve.checkpoint: round trips, pruning, corruption fallback, signals."""

from __future__ import annotations

import os
import shutil
import signal
import sys
import time
import types
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from antjax.config import load_run
from antjax.evolve import run as runs
from antjax.evolve.checkpoint import CheckpointError, CheckpointStore, GracefulExit


@jax.tree_util.register_dataclass
@dataclass
class Inner:
    weights: jax.Array
    mask: jax.Array


@jax.tree_util.register_dataclass
@dataclass
class State:
    key: jax.Array
    inner: Inner
    generation: jax.Array
    fitness: jax.Array
    extra: dict


def make_state(seed: int) -> State:
    key = jax.random.key(seed)
    k1, k2 = jax.random.split(key)
    return State(
        key=k1,
        inner=Inner(
            weights=jax.random.normal(k2, (4, 3), jnp.float32),
            mask=jax.random.bernoulli(k2, 0.5, (7,)),
        ),
        generation=jnp.int32(seed),
        fitness=jnp.float32(np.nan) if seed == 99 else jnp.float32(seed) / 3,
        extra={"genes": jnp.arange(seed, seed + 5, dtype=jnp.int32), "scalar": jnp.uint8(seed)},
    )


def assert_bit_identical(a, b) -> None:
    la, ta = jax.tree_util.tree_flatten(a)
    lb, tb = jax.tree_util.tree_flatten(b)
    assert ta == tb
    for x, y in zip(la, lb, strict=True):
        assert x.dtype == y.dtype and x.shape == y.shape
        if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
            assert jax.random.key_impl(x) == jax.random.key_impl(y)
            x, y = jax.random.key_data(x), jax.random.key_data(y)
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes()


def save_steps(directory, steps, keep=3):
    with CheckpointStore(directory, keep=keep) as store:
        for s in steps:
            store.save(s, make_state(s), {"generation": s, "hash": "abc"})


def corrupt_step(directory, step) -> None:
    """Overwrite every array data file of a step with garbage of the same size."""
    data = [
        p
        for p in (directory / str(step) / "state").rglob("*")
        if p.is_file() and p.parent.name == "d"
    ]
    assert data
    for p in data:
        p.write_bytes(b"\xff" * p.stat().st_size)


def test_round_trip_bit_identical(tmp_path):
    directory = tmp_path / "run" / "checkpoints"
    state = make_state(99)  # NaN fitness: compared by bytes
    with CheckpointStore(directory) as store:
        store.save(5, state, {"generation": 5, "wall": 1.25, "nested": {"a": [1, 2]}})
        assert directory.is_dir()
        step, restored, meta = store.restore_latest(make_state(0))
    assert step == 5
    assert meta == {"generation": 5, "wall": 1.25, "nested": {"a": [1, 2]}}
    assert_bit_identical(state, restored)
    # The restored key is a usable typed key.
    assert_bit_identical(jax.random.split(state.key), jax.random.split(restored.key))


def test_restore_from_shape_dtype_structs_and_numpy(tmp_path):
    state = {
        "k": jax.random.key(3),
        "x": np.arange(6, dtype=np.int16).reshape(2, 3),
        "b": np.array(False),
    }
    like = jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype), state)
    with CheckpointStore(tmp_path) as store:
        store.save(1, state, {})
        step, restored, meta = store.restore_latest(like)
    assert (step, meta) == (1, {})
    assert_bit_identical(state, restored)


def test_steps_and_keep_last_k(tmp_path):
    with CheckpointStore(tmp_path, keep=2) as store:
        assert store.steps() == []
        for s in (10, 20, 30, 40):
            store.save(s, make_state(s), {"generation": s})
        assert store.steps() == [30, 40]
        step, restored, meta = store.restore_latest(make_state(0))
    assert (step, meta) == (40, {"generation": 40})
    assert_bit_identical(make_state(40), restored)
    # A fresh store over the same directory sees the same steps.
    with CheckpointStore(tmp_path, keep=2) as store:
        assert store.steps() == [30, 40]


def test_saving_an_earlier_step_discards_later_ones(tmp_path):
    save_steps(tmp_path, [1, 2, 3])
    with CheckpointStore(tmp_path) as store:
        store.save(2, make_state(7), {"generation": 7})
        assert store.steps() == [1, 2]
        step, restored, meta = store.restore_latest(make_state(0))
    assert (step, meta) == (2, {"generation": 7})
    assert_bit_identical(make_state(7), restored)


def test_corrupted_data_falls_back_with_warning(tmp_path):
    save_steps(tmp_path, [1, 2, 3])
    corrupt_step(tmp_path, 3)
    with CheckpointStore(tmp_path) as store:
        with pytest.warns(UserWarning, match="step 3"):
            step, restored, meta = store.restore_latest(make_state(0))
    assert (step, meta["generation"]) == (2, 2)
    assert_bit_identical(make_state(2), restored)


def test_falling_back_prints_no_event_loop_tracebacks(tmp_path, monkeypatch):
    """A corrupted manifest fails one array's read; orbax then closes its asyncio loop while
    tensorstore still holds the other reads' callbacks, which hit the closed loop ("Event
    loop is closed", through sys.unraisablehook, a traceback each). Those are dropped; other
    unraisable exceptions still reach the hook."""
    save_steps(tmp_path, [1, 2])
    for manifest in (tmp_path / "2" / "state").rglob("manifest.ocdbt"):
        manifest.write_bytes(b"x")
    seen = []
    monkeypatch.setattr(sys, "unraisablehook", seen.append)
    with CheckpointStore(tmp_path) as store:
        with pytest.warns(UserWarning, match="step 2"):
            assert store.restore_latest(make_state(0))[0] == 1
    time.sleep(1.0)  # the stragglers' callbacks run on tensorstore's threads
    assert seen == []
    sys.unraisablehook(types.SimpleNamespace(exc_value=RuntimeError("other"),
                                             exc_traceback=None))
    assert len(seen) == 1


def test_tampered_leaf_fails_checksum(tmp_path, monkeypatch):
    """Orbax reads the checkpoint fine, but the bytes differ from what was saved."""
    save_steps(tmp_path, [1, 2])
    import orbax.checkpoint as ocp

    real_restore = ocp.CheckpointManager.restore

    def tampering_restore(self, step, *args, **kwargs):
        out = real_restore(self, step, *args, **kwargs)
        if step == 2:
            state = dict(out["state"])
            first = sorted(state)[0]
            state[first] = np.asarray(state[first]) ^ np.uint32(1)
            out = {"state": state, "meta": out["meta"]}
        return out

    monkeypatch.setattr(ocp.CheckpointManager, "restore", tampering_restore)
    with CheckpointStore(tmp_path) as store:
        with pytest.warns(UserWarning, match=r"step 2.*checksum"):
            step, restored, _ = store.restore_latest(make_state(0))
    assert step == 1
    assert_bit_identical(make_state(1), restored)


def test_missing_metadata_and_truncated_files_fall_back(tmp_path):
    save_steps(tmp_path, [1, 2, 3])
    (tmp_path / "3" / "meta" / "metadata").unlink()
    manifest = tmp_path / "2" / "state" / "manifest.ocdbt"
    manifest.write_bytes(manifest.read_bytes()[:5])
    with CheckpointStore(tmp_path) as store:
        with pytest.warns(UserWarning) as record:
            step, restored, _ = store.restore_latest(make_state(0))
    messages = " ".join(str(w.message) for w in record)
    assert "step 3" in messages and "step 2" in messages
    assert step == 1
    assert_bit_identical(make_state(1), restored)


def test_half_written_checkpoints_are_ignored_or_skipped(tmp_path):
    save_steps(tmp_path, [1, 2])
    (tmp_path / "5.orbax-checkpoint-tmp-123" / "state").mkdir(parents=True)  # orbax tmp dir
    (tmp_path / "4" / "state").mkdir(parents=True)  # a step directory missing its files
    shutil.copytree(tmp_path / "2" / "state", tmp_path / "3" / "state")  # no meta item
    with CheckpointStore(tmp_path) as store:
        assert 5 not in store.steps()
        with pytest.warns(UserWarning) as record:
            step, restored, meta = store.restore_latest(make_state(0))
        messages = " ".join(str(w.message) for w in record)
        assert "step 4" in messages and "step 3" in messages
        assert (step, meta["generation"]) == (2, 2)
        assert_bit_identical(make_state(2), restored)
        # Resuming at step 2 and saving step 3 replaces the broken later steps.
        store.save(3, make_state(3), {"generation": 3})
        assert store.steps()[-1] == 3
        assert store.restore_latest(make_state(0))[0] == 3


def test_all_corrupted_raises_clear_error(tmp_path):
    save_steps(tmp_path, [1, 2])
    corrupt_step(tmp_path, 1)
    corrupt_step(tmp_path, 2)
    with CheckpointStore(tmp_path) as store:
        with pytest.warns(UserWarning), pytest.raises(CheckpointError) as info:
            store.restore_latest(make_state(0))
    message = str(info.value)
    assert str(tmp_path) in message and "step 1" in message and "step 2" in message
    assert "\n" not in message


def test_wrong_structure_is_rejected(tmp_path):
    save_steps(tmp_path, [1])
    with CheckpointStore(tmp_path) as store:
        with pytest.warns(UserWarning), pytest.raises(CheckpointError):
            store.restore_latest({"other": jnp.zeros(3)})


def test_empty_directory_raises(tmp_path):
    with CheckpointStore(tmp_path / "checkpoints") as store:
        with pytest.raises(CheckpointError, match="no checkpoints found in .*checkpoints"):
            store.restore_latest(make_state(0))


def test_graceful_exit_sets_flag_and_restores_handlers():
    previous_int = signal.getsignal(signal.SIGINT)
    previous_term = signal.getsignal(signal.SIGTERM)
    with GracefulExit() as stop:
        assert not stop.requested
        os.kill(os.getpid(), signal.SIGINT)  # would raise KeyboardInterrupt by default
        assert stop.requested and stop.signum == signal.SIGINT
    assert signal.getsignal(signal.SIGINT) is previous_int
    assert signal.getsignal(signal.SIGTERM) is previous_term
    with GracefulExit() as stop:
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop.requested and stop.signum == signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is previous_term


def test_a_run_folder_with_square_brackets_is_refused_before_any_work(tmp_path):
    # orbax 0.12 / tensorstore write checkpoints under such a path but never read them back
    # (measured): the run would lose its work at the first resume.
    folder = tmp_path / "runs" / "counts=[1,16]"
    with pytest.raises(ValueError, match="square brackets"):
        runs.start(load_run(None, ["ga.population=4"]), folder, 1)
    assert not folder.exists()
    with pytest.raises(ValueError, match=r"contains \[ \]"):
        CheckpointStore(folder / "checkpoints")
