"""``evaluation.batch_size = "auto"`` (``antjax.engine.memory``): the estimate's arithmetic on
hand-worked cases, the estimate against XLA's own buffer assignment, chunked evaluations equal
to unchunked ones bit for bit, the config's checks, and ``antjax evolve --dry-run``."""

from __future__ import annotations

import json
from pathlib import Path

import jax
import numpy as np
import pytest

from antjax import cli
from antjax.config import EvaluationConfig, load_run
from antjax.controllers import protocol
from antjax.engine import memory
from antjax.evolve import registry
from antjax.evolve import run as runs
from antjax.evolve.evaluate import evaluate
from antjax.evolve.scoring import Scoring

PAPER = "configs/paper.toml"


def _case(form):
    return memory.Estimate(population=10, scenarios=4, robots=2, form=form, per_individual=100,
                           per_pair=10, tissue_per_robot=7)


def test_chunk_bytes_hand_worked():
    # 5 individuals: 5·100 + 5·4·10 = 700, plus the tissue of 4·2 robots (map: one individual
    # at a time) or of 5·4·2 robots (vmap), 7 bytes each
    assert _case("map").chunk_bytes(5) == 700 + 56
    assert _case("vmap").chunk_bytes(5) == 700 + 280
    assert _case("map").pair_bytes == (1000 + 400 + 56) // 40


@pytest.mark.parametrize(("budget", "batch"), [(1456, 0), (1455, 5), (756, 5), (755, 2),
                                                (336, 2), (335, 1), (10, 1)])
def test_auto_batch_size_is_the_largest_divisor_that_fits(budget, batch):
    # map form: all 10 take 1000 + 400 + 56 = 1456 bytes; b = 5: 756; b = 2: 336; b = 1: 196
    assert memory.auto_batch_size(_case("map"), budget) == batch


def test_estimate_of_the_paper_ant_hand_worked():
    alg = registry.make_algorithm(load_run(PAPER))
    pop, _ = jax.eval_shape(alg.ask_init, jax.random.key(0))
    est = memory.estimate(alg.controller, alg.params,
                          memory.phenotype_shape(alg.controller, pop), 100, 100, form="map")
    assert (est.population, est.scenarios, est.robots) == (100, 100, 4)
    # phenotype (D = 16 decision slots, 192 sites, 12 behaviours): dec_valid 16, dec_site 64,
    # dec_u 2624, dec_fn 64, dec_theta 128, dec_conc 64, dec_act 192, dec_inv 16,
    # field 12288, motor 192, w 6912, mot_act 2304, mot_inv 192, tag 768, vote 9216
    assert est.per_individual == 35040
    # world state: cells 20·20·4 = 1600, pos 32, heading 16, carried 16, memory 16, relay
    # load origin 16, relay load 16, and 8 int32 counters 32; twice (scan carry), plus
    # 4 robots · 8 · (41 + 12)
    assert est.per_pair - 4 * 8 * 53 == 2 * (1600 + 32 + 16 + 16 + 16 + 16 + 16 + 32)
    assert est.tissue_per_robot == 16 * 192
    assert est.chunk_bytes(100) == 100 * 35040 + 100 * 100 * est.per_pair + 100 * 4 * 3072


@pytest.mark.parametrize("form", protocol.POPULATION_FORMS)
def test_estimate_is_within_2x_of_xla_buffers(form, monkeypatch):
    """XLA's buffer assignment (temporaries of the compiled evaluation) on this CPU."""
    monkeypatch.setattr(protocol, "population_form", lambda: form)
    run = load_run(PAPER, ['evaluation.engine="jax"', "ga.population=8",
                           "evaluation.scenarios=6", "ga.tournament=0.3"])
    alg = registry.make_algorithm(run)
    pop, pending = jax.eval_shape(alg.ask_init, jax.random.key(0))
    temp = jax.jit(alg.score).lower(pop, pending.scenarios).compile().memory_analysis()
    est = memory.estimate(alg.controller, alg.params,
                          memory.phenotype_shape(alg.controller, pop), 8, 6).chunk_bytes(8)
    assert 0.5 < est / temp.temp_size_in_bytes < 2.0


def test_chunked_equals_unchunked(monkeypatch):
    run = load_run(None, ["controller=fc", "ga.population=4", "evaluation.scenarios=2",
                          "world.timesteps=30", "world.n_resources=20"])
    alg = registry.make_algorithm(run)
    pop = jax.jit(jax.vmap(alg.controller.init))(jax.random.split(jax.random.key(4), 4))
    keys = jax.random.split(jax.random.key(5), 2)
    monkeypatch.setattr(memory, "free_bytes", lambda: (1, "host"))  # nothing fits: b = 1
    out = {b: jax.jit(lambda g, b=b: evaluate(alg.controller, alg.params, g, keys,
                                              Scoring("jax", b)))(pop) for b in (0, 2, "auto")}
    assert float(out[0]["attempted"].max()) > 0
    for b in (2, "auto"):
        for k in out[0]:
            np.testing.assert_array_equal(np.asarray(out[b][k]), np.asarray(out[0][k]))


def test_auto_is_all_at_once_on_the_native_engine(monkeypatch):
    monkeypatch.setattr(memory, "free_bytes", lambda: (1, "host"))
    assert memory.resolve_batch_size("auto", _case("vmap"), "native") == 0
    assert memory.resolve_batch_size("auto", _case("vmap"), "jax") == 1
    assert memory.resolve_batch_size(3, _case("vmap"), "jax") == 3


def test_batch_size_config():
    assert EvaluationConfig().batch_size == "auto"
    assert EvaluationConfig(batch_size=0).batch_size == 0
    for bad in ("many", -1, 1.5, True):
        with pytest.raises(ValueError, match=r'^evaluation.batch_size = .* is not allowed: '
                                             r'must be an integer >= 0 or "auto"$'):
            EvaluationConfig(batch_size=bad)


def test_dry_run_prints_the_plan_and_writes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(memory, "free_bytes", lambda: (60_000_000, "host"))
    config = str(Path(__file__).parent.parent / PAPER)
    assert cli.main(["evolve", config, "--dry-run", "--set", 'evaluation.engine="jax"']) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["engine"] == "jax" and plan["shapes"]["inputs"] == [100, 100, 4, 41]
    assert plan["bytes_per_generation"] > 30_000_000  # 50 % of 60 MB does not hold it all
    chosen = plan["batch_size"]["chosen"]
    assert 0 < chosen < 100 and 100 % chosen == 0 and plan["bytes_per_chunk"] <= 30_000_000
    assert plan["batch_size"]["chunks"] * chosen == 100
    assert plan["robot_unroll"] == {"config": "auto", "chosen": 1}  # rolled on this CPU
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("overrides, engine", [
    (['controller="neat"'], "native"),  # neat-python's host state: no abstract trace
    (['controller="fc"', 'algorithm="es"'], "native"),
    (['controller="pc"', "cues.evolve=true"], "native"),
])
def test_dry_run_plans_every_algorithm(tmp_path, monkeypatch, capsys, overrides, engine):
    monkeypatch.chdir(tmp_path)
    config = str(Path(__file__).parent.parent / PAPER)
    sets = [x for o in overrides for x in ("--set", o)]
    assert cli.main(["evolve", config, "--dry-run", *sets]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["engine"] == engine and plan["shapes"]["worlds"] == [100, 100]
    assert not list(tmp_path.iterdir())


def test_on_an_accelerator_auto_scores_with_jax_and_the_memory_check_counts_its_states(
        monkeypatch, tmp_path):
    """``evaluation.engine = "auto"`` is resolved once, by the algorithm: on this CPU it is the
    native engine, whose episodes hold six counters; with the backend reported as a GPU it is
    the JAX engine, whose episodes hold a whole world state, and the run's memory check (which
    reads the resolved engine) counts those."""
    run = load_run(None, ["ga.population=8", "evaluation.scenarios=3", "world.timesteps=40",
                          "evaluation.batch_size=0", "evaluation.held_out=1"])
    controller = registry.make_controller(run)
    native, on_jax = (memory.run_bytes(run, controller, e) for e in ("native", "jax"))
    assert on_jax > native
    monkeypatch.setattr(memory, "physical_memory", lambda: native)  # the native bound fits
    assert registry.make_algorithm(run).scoring.engine == "native"
    runs._checked_algorithm(run)  # no refusal
    monkeypatch.setattr(jax, "default_backend", lambda: "gpu")
    assert registry.make_algorithm(run).scoring.engine == "jax"
    with pytest.raises(ValueError, match=r"^ga.population = 8 and evaluation.scenarios = 3 "
                                         r"need at least .* of memory"):
        runs.start(run, tmp_path / "run", 1, progress=None)
    assert not (tmp_path / "run").exists()


def test_the_scoring_record_takes_a_resolved_engine_only():
    assert Scoring("native").engine == "native"
    with pytest.raises(ValueError, match="engine = 'auto' is not allowed: must be 'jax' or "
                                         "'native'"):
        Scoring("auto")


@pytest.mark.parametrize("overrides", [[], ['controller="fc"'], ["cues.evolve=true"]])
def test_the_run_bound_counts_each_developed_phenotype_of_a_chunk(overrides):
    """The lower bound holds one developed genome per individual of an evaluation chunk: its
    bytes are those of a genome really developed, and a chunk of 10 instead of the whole
    population of 1,000 lowers the bound by 990 phenotypes and their episodes' totals
    (``ga.population = 250000`` on 4 scenarios passed the bound without them)."""
    base = [*overrides, "ga.population=1000", "evaluation.scenarios=4"]
    run, chunked = load_run(None, base), load_run(None, [*base, "evaluation.batch_size=10"])
    controller = registry.make_controller(run)
    developed = controller.develop(controller.init(jax.random.key(3)))
    real = sum(np.asarray(a).nbytes for a in jax.tree_util.tree_leaves(developed))
    assert memory.developed_bytes(controller) == real > 0
    gap = memory.run_bytes(run, controller, "native") - memory.run_bytes(chunked, controller,
                                                                         "native")
    assert gap == 990 * (real + 4 * 7 * 4)  # native: units inside + six counters, int32
