"""``antjax.program_cache``: a generation's calls stored as exported programs give the same bits
as jitting them, are read back by a later ``Program`` instead of traced, are keyed by exactly
what determines them, and fall back to plain jit where they cannot be stored."""

from __future__ import annotations

import dataclasses
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from invariants import assert_trees_equal

from antjax import program_cache
from antjax.config import load_run
from antjax.evolve.registry import make_algorithm
from antjax.program_cache import Program, Uncacheable, describe, key

SMALL = ['evaluation.engine="jax"', 'controller="fc"', "ga.population=6", "evaluation.scenarios=3",
         "world.timesteps=20", "evaluation.batch_size=0"]


@pytest.fixture
def store(tmp_path, monkeypatch):
    """An empty program folder for the test (and none of the process's kept programs)."""
    monkeypatch.setattr(program_cache, "folder", lambda: tmp_path)
    monkeypatch.setattr(program_cache, "_unstorable", type(program_cache._unstorable)())
    return tmp_path


def _generation(calls):
    """Outputs of ask_init, score, tell and ask run one after another."""
    population, pending = calls[0](jax.random.key(4))
    scores = calls[2](population, pending.scenarios)
    state, metrics = calls[3](pending, population, scores)
    return (population, pending), scores, (state, metrics), calls[1](state)


def _keys_as_data(tree):
    return jax.tree_util.tree_map(lambda a: jax.random.key_data(a) if jax.dtypes.issubdtype(
        a.dtype, jax.dtypes.prng_key) else a, tree)


def _methods(alg):
    return (alg.ask_init, alg.ask, alg.score, alg.tell)


def test_stored_programs_give_the_same_bits_and_are_read_back(store):
    alg = make_algorithm(load_run(None, SMALL))
    plain = _generation([jax.jit(f) for f in _methods(alg)])
    first = [Program(f) for f in _methods(alg)]
    stored = _generation(first)
    assert [p.loaded for p in first] == [0, 0, 0, 0]
    assert len(list(store.glob("*.bin"))) == 4 and len(list(store.glob("*.json"))) == 4
    again = [Program(f) for f in _methods(make_algorithm(load_run(None, SMALL)))]
    read = _generation(again)
    assert [p.loaded for p in again] == [1, 1, 1, 1]  # an equal algorithm: every call read
    for got in (stored, read):
        assert_trees_equal(_keys_as_data(plain), _keys_as_data(got), "program cache vs jit")
    assert float(np.asarray(plain[1]["attempted"]).sum()) > 0


def test_the_key_is_what_determines_the_program(monkeypatch):
    alg = make_algorithm(load_run(None, SMALL))
    args = jax.eval_shape(alg.ask_init, jax.random.key(0))
    population, pending = args
    k = key(alg.score, (population, pending.scenarios))
    same = make_algorithm(load_run(None, SMALL))
    assert key(same.score, (population, pending.scenarios)) == k
    longer = make_algorithm(load_run(None, [*SMALL, "world.timesteps=21"]))
    assert key(longer.score, (population, pending.scenarios)) != k  # the callee
    assert key(alg.tell, (population, pending.scenarios)) != k  # the function
    fewer = jax.eval_shape(lambda s: s[:2], pending.scenarios)
    assert key(alg.score, (population, fewer)) != k  # the arguments' shapes
    monkeypatch.setattr(program_cache, "code_digest", lambda: "edited")
    assert key(alg.score, (population, pending.scenarios)) != k  # the code


def test_what_cannot_be_described_is_not_cached(store):
    @dataclasses.dataclass(frozen=True)
    class Holder:
        f: object

        def call(self, x):
            return self.f(x) + 1

    with pytest.raises(Uncacheable):
        describe(Holder(jnp.sin))
    program = Program(Holder(jnp.sin).call)
    assert float(program(np.float32(0.0))) == 1.0 and not list(store.iterdir())
    assert describe(1.0) != describe(1.0 + 2 ** -40)  # floats by their exact value


def test_unreadable_and_foreign_entries_are_ignored(store):
    alg = make_algorithm(load_run(None, SMALL))
    population, pending = jax.jit(alg.ask_init)(jax.random.key(4))
    want = jax.jit(alg.score)(population, pending.scenarios)
    Program(alg.score)(population, pending.scenarios)
    (entry,) = store.glob("*.bin")
    head = entry.with_suffix(".json")
    types = json.loads(head.read_text())["types"]
    head.write_text(json.dumps({"version": 1, "types": ["os.path.Foreign", *types]}))
    foreign = Program(alg.score)  # a type outside antjax: never imported, the entry redone
    assert_trees_equal(want, foreign(population, pending.scenarios), "foreign entry")
    assert foreign.loaded == 0
    entry.write_bytes(b"not a program")
    torn = Program(alg.score)
    assert_trees_equal(want, torn(population, pending.scenarios), "torn entry")
    assert torn.loaded == 0


def test_the_native_engine_falls_back_to_jit_kept_for_equal_runs(store, monkeypatch):
    """Its host callback cannot be exported: the call is jitted and nothing stored for it, but
    the jitted call is kept for the next equal callee in this process (another seed's run of
    the same config), not for one that differs, and the oldest goes when too many are kept."""
    native = [*SMALL, 'evaluation.engine="native"']
    alg = make_algorithm(load_run(None, native))
    population, pending = jax.jit(alg.ask_init)(jax.random.key(4))
    args = (population, pending.scenarios)
    want = jax.jit(alg.score)(*args)
    first = Program(alg.score)
    assert_trees_equal(want, first(*args), "native")
    assert not list(store.glob("*.bin"))
    other_seed = Program(make_algorithm(load_run(None, [*native, "seed=7"])).score)
    assert other_seed.jitted(*args) is first.jitted(*args)
    assert_trees_equal(want, other_seed(*args), "native, kept")
    longer = Program(make_algorithm(load_run(None, [*native, "world.timesteps=21"])).score)
    assert longer.jitted(*args) is not first.jitted(*args)
    monkeypatch.setattr(program_cache, "UNSTORABLE_KEPT", 1)  # the longer run's is newer
    shorter = Program(make_algorithm(load_run(None, [*native, "world.timesteps=19"])).score)
    assert shorter.jitted(*args) is not first.jitted(*args)
    assert Program(alg.score).jitted(*args) is not first.jitted(*args)  # dropped: made anew


def test_off_with_the_compilation_cache(monkeypatch):
    monkeypatch.setenv("ANTJAX_COMPILATION_CACHE", "off")
    assert program_cache.folder() is None
    monkeypatch.setenv("ANTJAX_COMPILATION_CACHE", "on")
    assert program_cache.folder() is not None  # the suite's own compilation cache folder
