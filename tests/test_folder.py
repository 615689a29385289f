"""The run folder's format, the registry of names, and the one loop for every algorithm."""

from __future__ import annotations

import json

import numpy as np
import pytest

from antjax import config
from antjax.config import load_run
from antjax.controllers.neat import NEATController
from antjax.evolve import folder, registry
from antjax.evolve import neat as neat_runs
from antjax.evolve import run as runs
from antjax.evolve.es import ES
from antjax.evolve.ga import GA

# --- folder ----------------------------------------------------------------------------------


def test_metrics_append_read_truncate_round_trip(tmp_path):
    assert folder.last_generation(tmp_path) == -1
    for g in range(4):
        folder.append_metrics(tmp_path, {"generation": np.int32(g), "best_fitness":
                                         np.float32(g / 8)}, seconds=0.5)
    lines = (tmp_path / folder.METRICS_FILE).read_text().splitlines()
    assert json.loads(lines[1]) == {"generation": 1, "best_fitness": 0.125, "seconds": 0.5}
    cols = folder.read_metrics(tmp_path)  # the folder or its metrics file
    assert cols.keys() == {"generation", "best_fitness", "seconds"}
    np.testing.assert_array_equal(cols["generation"], [0, 1, 2, 3])
    np.testing.assert_array_equal(folder.read_metrics(tmp_path / folder.METRICS_FILE)
                                  ["best_fitness"], [0, 0.125, 0.25, 0.375])
    folder.truncate_metrics(tmp_path, 1)
    assert folder.last_generation(tmp_path) == 1
    assert (tmp_path / folder.METRICS_FILE).read_text().splitlines() == lines[:2]
    folder.clear_metrics(tmp_path)
    assert folder.last_generation(tmp_path) == -1
    folder.truncate_metrics(tmp_path, 3)  # no log: nothing to do
    (tmp_path / folder.METRICS_FILE).write_text("")
    with pytest.raises(ValueError, match="no generations yet"):
        folder.read_metrics(tmp_path)


def test_progress_line_and_cached_evaluation(tmp_path):
    m = {"generation": 3, "best_fitness": 0.5, "mean_fitness": 0.25, "mean_neurons": 12.0}
    assert folder.progress_line(m, 10, 1.5, 7.0) == (
        "gen    3/10  best 0.500  mean 0.250  neurons  12.0   1.50 s/gen  ETA      7 s")
    assert "neurons  12.0  species 4   1.50 s/gen" in folder.progress_line(m | {"species": 4},
                                                                          10, 1.5, 7.0)
    calls = []
    key = {"scenarios": 5, "generation": 3}
    for _ in range(2):
        out = folder.cached_evaluation(tmp_path, key, lambda: calls.append(1) or {"fitness": 1})
        assert out == {"fitness": 1}
    assert len(calls) == 1
    assert json.loads((tmp_path / folder.EVALUATIONS_FILE).read_text()) == {
        json.dumps(key): {"fitness": 1}}


# --- registry --------------------------------------------------------------------------------


def test_registry_names_every_kind_and_refuses_unknown_ones():
    assert set(registry.CONTROLLERS) == set(config.TRAINERS)
    assert {t for by in config.TRAINERS.values() for t in by.values()} <= set(registry.ALGORITHMS)
    with pytest.raises(ValueError, match=r"controller = 'lstm' is not allowed: must be one of "
                                         r"'ant', 'fc', 'pc', 'neat'"):
        registry.CONTROLLERS["lstm"]
    with pytest.raises(ValueError, match=r"algorithm = 'cmaes' is not allowed: must be one of "
                                         r"'ga', 'es', 'neat'"):
        registry.ALGORITHMS["cmaes"]
    with pytest.raises(ValueError, match=r"run.controller = 'lstm' is not allowed"):
        load_run(None, ["controller=lstm"])
    with pytest.raises(ValueError, match=r"controller = 'neat' trains with algorithm = 'ga'"):
        load_run(None, ["controller=neat", "algorithm=es"])


@pytest.mark.parametrize("extra, kind", [([], GA), (["algorithm=es"], ES),
                                         (["controller=fc", "algorithm=es"], ES),
                                         (["controller=neat"], neat_runs.NEAT)])
def test_each_kind_trains_with_its_algorithm(extra, kind):
    run = load_run(None, extra)
    algorithm = registry.make_algorithm(run)
    assert isinstance(algorithm, kind) and run.trainer in registry.ALGORITHMS
    assert algorithm.controller == registry.make_controller(run)
    assert isinstance(registry.make_controller(load_run(None, ["controller=neat"])),
                      NEATController)


# --- the one loop ----------------------------------------------------------------------------

NEAT_TINY = ["controller=neat", "ga.population=8", "evaluation.scenarios=2",
             "world.timesteps=20", "ga.checkpoint_every=2"]


def lines(path):
    return [{k: v for k, v in json.loads(line).items() if k != "seconds"}
            for line in (path / folder.METRICS_FILE).read_text().splitlines()]


def test_neat_resumes_equal_to_uninterrupted_through_the_run_loop(tmp_path):
    run = load_run(None, NEAT_TINY)
    straight = runs.start(run, tmp_path / "a", 4, progress=None)
    runs.start(run, tmp_path / "b", 1, progress=None)
    # generation 0 and the end, as for the GA, in the GA's store
    assert runs.open_run(tmp_path / "b").store.steps() == [0, 1]
    resumed = runs.resume(tmp_path / "b", 4, progress=None)
    assert lines(tmp_path / "a") == lines(tmp_path / "b")
    assert [r["generation"] for r in lines(tmp_path / "a")] == [0, 1, 2, 3, 4]
    assert int(straight.generation) == int(resumed.generation) == 4
    assert straight.best_fitness == resumed.best_fitness
    assert sorted(straight.population.population) == sorted(resumed.population.population)
    champ = runs.open_run(tmp_path / "b").load_latest()
    assert champ.best_fitness == resumed.best_fitness


def test_config_hash_ignores_defaults_length_and_scoring_but_not_identity(tmp_path):
    base = load_run(None)
    same = ["ga.generations=7", "evaluation.engine=jax", "evaluation.batch_size=4",
            "world.n_robots=4", "seed=0"]
    for text in same:
        assert folder.config_hash(load_run(None, [text])) == folder.config_hash(base), text
    for text in ("seed=1", "world.n_robots=8", "evaluation.scenarios=7", "controller=fc"):
        assert folder.config_hash(load_run(None, [text])) != folder.config_hash(base), text
    # a config.toml written before a field existed (the field absent) hashes like one that
    # states the field's default: a release adding a defaulted field keeps old checkpoints
    full = tmp_path / "full.toml"
    full.write_text(config.to_toml(load_run(None, ["seed=3"]).to_dict()))
    short = tmp_path / "short.toml"
    short.write_text("\n".join(line for line in full.read_text().splitlines()
                               if not line.startswith(("sonar_range", "brigade_ratio"))))
    assert folder.config_hash(load_run(short)) == folder.config_hash(load_run(full))
