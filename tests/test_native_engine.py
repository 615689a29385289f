"""The native engine against the JAX engine: the same per-episode metrics for every controller
kind, and the same runs — byte-identical metrics logs, and resuming on the other engine
continues the run exactly.
"""

from __future__ import annotations

import jax
import numpy as np
import pytest
from tiny import TINY, metrics_lines
from xla_compile import OPTIMISED

from antjax.config import load_run
from antjax.engine import choose as engines
from antjax.evolve import run as runs
from antjax.evolve.evaluate import _episodes, evaluate
from antjax.evolve.registry import make_controller
from antjax.evolve.scoring import Scoring
from antjax.world.state import WorldParams

# controller, world and evaluation settings; 5 cases × 16 individuals × 16 scenarios = 1280
# episodes, busy enough (16 robots, capacity 3, partitions, cues, a beacon range, no relays,
# offers next to the dump) for every code path
CASES = {
    "ant-basis": ["world.n_robots=4", "world.relay_ring=1"],
    "ant-primitives": ["world.behaviours=\"primitives\"", "world.n_robots=16",
                       "world.capacity=3"],
    "fc": ["controller=\"fc\"", "world.n_robots=8", "world.partitions=16",
           "world.beacon_range=8.0"],
    "pc": ["controller=\"pc\"", "world.n_robots=2", "world.beacon_on=false"],
    "cues": ["cues.evolve=true", "world.n_robots=8", "world.relays=false"],
}
SHORT = ["world.timesteps=40", "world.n_resources=40"]
RUN_BOUND = {"ant-primitives"}  # its JAX episodes run 10 s at XLA level 0, 1.2 s optimised


def _episode_metrics(case, engine, population=16, scenarios=16):
    run = load_run(None, SHORT + CASES[case])
    controller = make_controller(run)
    params = WorldParams.from_config(run.world)
    genomes = jax.jit(jax.vmap(controller.init))(jax.random.split(jax.random.key(3), population))
    keys = jax.random.split(jax.random.key(4), scenarios)
    options = OPTIMISED if engine == "jax" and case in RUN_BOUND else None
    out = jax.jit(lambda g, k: _episodes(controller, params, g, k, engine),
                  compiler_options=options)(genomes, keys)
    return {k: np.asarray(v) for k, v in out.items()}


@pytest.mark.parametrize("case", sorted(CASES))
def test_native_episodes_equal_jax_episodes(case):
    want, got = _episode_metrics(case, "jax"), _episode_metrics(case, "native")
    assert set(got) == set(want)
    for name in want:
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)
    assert want["attempted"].mean() > 10  # the controllers act


@pytest.mark.slow
def test_hybrid_robot_counts_equal_on_both_engines():
    run = load_run(None, SHORT + ["evaluation.robot_counts=[1, 6]"])
    controller = make_controller(run)
    params = WorldParams.from_config(run.world)
    genomes = jax.jit(jax.vmap(controller.init))(jax.random.split(jax.random.key(5), 8))
    keys = jax.random.split(jax.random.key(6), 8)
    score = {e: jax.jit(lambda g, k, e=e: evaluate(controller, params, g, k,
                                                   Scoring(e, robot_counts=(1, 6))))
             for e in ("jax", "native")}
    want, got = score["jax"](genomes, keys), score["native"](genomes, keys)
    for name in want:
        np.testing.assert_array_equal(np.asarray(got[name]), np.asarray(want[name]))


def test_engine_choice_is_validated_and_resolved(monkeypatch):
    with pytest.raises(ValueError, match=r"evaluation\.engine = 'gpu' is not allowed"):
        load_run(None, ["evaluation.engine=\"gpu\""])
    assert engines.resolve("jax", True) == "jax"
    assert engines.resolve("auto", True) == "native"  # these tests run on a CPU
    assert engines.resolve("auto", False) == "jax"  # a controller without a native step
    with pytest.raises(ValueError, match="does not cover this controller"):
        engines.resolve("native", False)
    monkeypatch.setattr(jax, "device_count", lambda: 2)  # sharding over several devices
    assert engines.resolve("auto", True) == "jax"
    assert engines.resolve("native", True) == "native"


RUNS = {
    "ant-hybrid": ["evaluation.robot_counts=[1, 3]"],
    "primitives-cues": ["world.behaviours=\"primitives\"", "cues.evolve=true"],
    "fc": ["controller=\"fc\""],
}


# Slow (a JAX-engine run compiles for ~20 s each); the default run keeps the switched resume
# below, which has both engines in one hybrid run.
@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(RUNS))
def test_runs_are_identical_on_both_engines(case, tmp_path):
    logs = {}
    for engine in ("jax", "native"):
        cfg = load_run(None, TINY + RUNS[case] + [f"evaluation.engine=\"{engine}\""])
        runs.start(cfg, tmp_path / engine, 5, progress=None)
        logs[engine] = metrics_lines(tmp_path / engine)
    assert len(logs["jax"]) == 6
    assert logs["native"] == logs["jax"]


def test_resume_on_the_other_engine_equals_uninterrupted(tmp_path):
    cfg = load_run(None, TINY + RUNS["ant-hybrid"] + ["evaluation.engine=\"native\""])
    runs.start(cfg, tmp_path / "straight", 6, progress=None)
    runs.start(cfg, tmp_path / "switched", 2, progress=None)
    runs.resume(tmp_path / "switched", 4, ["evaluation.engine=\"jax\""], progress=None)
    runs.resume(tmp_path / "switched", 6, ["evaluation.engine=\"native\""], progress=None)
    assert metrics_lines(tmp_path / "switched") == metrics_lines(tmp_path / "straight")


def test_auto_falls_back_to_jax_with_one_warning_when_numba_is_missing(monkeypatch, capsys):
    monkeypatch.setattr(engines, "native_available", lambda: "ImportError: No module 'numba'")
    engines._warn_fallback.cache_clear()
    assert engines.resolve("auto", True) == "jax"
    assert engines.resolve("auto", True) == "jax"
    lines = capsys.readouterr().err.splitlines()
    assert lines == ["warning: native engine unavailable (ImportError: No module 'numba'); "
                     "scoring with the JAX engine"]
    with pytest.raises(ValueError, match="'native' is not available here: ImportError"):
        engines.resolve("native", True)
    engines._warn_fallback.cache_clear()
