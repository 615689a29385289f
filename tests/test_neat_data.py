"""NEAT checkpoints are data (issue 12 item 1): JSON documents in the GA's checkpoint store,
exact round trips, integrity fallback, and a crafted pickle in a run folder is never run."""

from __future__ import annotations

import json
import os
import pickle
import shutil
import warnings

import pytest

from antjax import cli
from antjax.config import load_run, to_toml
from antjax.evolve import folder as run_folder
from antjax.evolve import neat as neat_runs
from antjax.evolve import neat_data
from antjax.evolve import run as runs
from antjax.evolve.checkpoint import CheckpointStore, Document

NEAT_TINY = ["controller=neat", "ga.population=8", "evaluation.scenarios=2",
             "world.timesteps=20", "ga.checkpoint_every=1", "evaluation.held_out=2"]


@pytest.fixture(scope="module")
def neat_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("neat") / "run"
    return folder, runs.start(load_run(None, NEAT_TINY), folder, 3, progress=None)


def document(folder):
    return CheckpointStore(folder / run_folder.CHECKPOINTS).restore_latest(Document)[1]


def test_document_round_trips_exactly_and_keeps_shared_genomes(neat_run):
    folder, state = neat_run
    r = runs.open_run(folder)
    data = document(folder)
    assert json.loads(json.dumps(data)) == data  # plain JSON, nothing else
    restored = r.algorithm.decode(data)
    again = r.algorithm.encode(restored)
    assert again == data
    pop = restored.population
    for s in pop.species.species.values():  # species hold the population's own genomes
        assert all(pop.population[k] is g for k, g in s.members.items())
        assert pop.population[s.representative.key] is s.representative
    assert restored.best_fitness == state.best_fitness
    assert restored.rng == state.rng and restored.capacity == state.capacity


def test_malformed_document_is_one_clear_line(neat_run, tmp_path):
    """A checkpoint whose checksum is right but whose content is not what encode writes (a
    crafted one) is refused with one line naming what is wrong."""
    folder, _ = neat_run
    r = runs.open_run(folder)
    data = document(folder)
    bad = json.loads(json.dumps(data))
    bad["population"][0]["nodes"][0][1] = "__import__('os')"
    with pytest.raises(neat_data.Malformed, match=r"genome \d+ node 0 bias must be a number"):
        r.algorithm.decode(bad)
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    store = CheckpointStore(copy / run_folder.CHECKPOINTS)
    store.save(9, Document(bad), {"generation": 9})
    assert cli.main(["evaluate", str(copy), "--scenarios", "1"]) == 2


def test_truncated_neat_checkpoint_falls_back_to_the_previous_step(neat_run, tmp_path, capsys):
    folder, _ = neat_run
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    store = CheckpointStore(copy / run_folder.CHECKPOINTS)
    newest = store.steps()[-1]
    stored = copy / run_folder.CHECKPOINTS / str(newest) / "document" / "metadata"
    stored.write_bytes(stored.read_bytes()[: stored.stat().st_size // 2])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        state = runs.open_run(copy).load_latest()
    assert int(state.generation) == newest - 1
    assert any(f"step {newest}" in str(w.message) for w in caught)
    flipped = copy / run_folder.CHECKPOINTS / str(newest - 1) / "document" / "metadata"
    text = flipped.read_text()
    i = text.index('"best_fitness": ') + len('"best_fitness": ')
    flipped.write_text(text[:i] + "7" + text[i + 1:])  # one digit: valid JSON, wrong sum
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        state = runs.open_run(copy).load_latest()
    assert int(state.generation) == newest - 2
    assert any("document checksum mismatch" in str(w.message) for w in caught)


class Payload:
    """What a hostile run folder would ship: unpickling it runs a command."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


@pytest.mark.parametrize("command", [["evaluate"], ["render"], ["evolve", "--resume"]])
def test_a_crafted_pickle_in_a_run_folder_is_never_run(tmp_path, capsys, command):
    folder = tmp_path / "shared"
    (folder / run_folder.CHECKPOINTS).mkdir(parents=True)
    (folder / run_folder.CONFIG_FILE).write_text(to_toml(load_run(None, NEAT_TINY).to_dict()))
    marker = tmp_path / "payload-ran"
    pkl = folder / run_folder.CHECKPOINTS / "gen-000001.pkl"
    pkl.write_bytes(pickle.dumps(Payload(marker)))
    assert cli.main([*command, str(folder), *(["--no-render"] if "evolve" in command else [])]
                    ) == 2
    assert not marker.exists()
    err = capsys.readouterr().err.strip()
    assert err.startswith("antjax: error:") and "pickles" in err and "\n" not in err
    assert sorted(p.name for p in (folder / run_folder.CHECKPOINTS).iterdir()) == [pkl.name]


def test_capacity_limit_hand_worked(neat_run):
    """41 inputs, 12 outputs, no hidden node: 12 nodes and (41 + 12) · 12 = 636 connections
    at first, one node and three connections more a generation, rounded to 16 / 128."""
    folder, state = neat_run
    config = runs.open_run(folder).algorithm._config()
    assert config.genome_config.num_outputs == 12
    assert neat_runs.capacity_limit(config, 0) == (16, 640)
    assert neat_runs.capacity_limit(config, 4) == (16, 768)  # 16 nodes, 648 connections
    assert neat_runs.capacity_limit(config, 21) == (48, 768)  # 33 nodes, 699 connections
    limit = neat_runs.capacity_limit(config, state.population.generation)
    assert all(c <= m for c, m in zip(state.capacity, limit, strict=True))  # a real run fits


@pytest.mark.parametrize("change, needle", [
    (lambda d: d.update(capacity=[10**9, 10**9]), "capacity [1000000000, 1000000000] is not "
                                                   "allowed: a NEAT run at generation 4 needs "
                                                   "at most [16, 768]"),
    (lambda d: d.update(generation=10**9), "it holds generation 999999999"),
])
def test_a_forged_capacity_or_generation_is_refused_before_it_allocates(neat_run, tmp_path,
                                                                        capsys, change, needle):
    """The document's SHA-256 is unkeyed: a forged one passes the integrity check, so its
    numbers are bounded by what a run can reach (issue 28 item 2)."""
    folder, _ = neat_run
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    data = json.loads(json.dumps(document(folder)))
    change(data)
    store = CheckpointStore(copy / run_folder.CHECKPOINTS)
    step = store.steps()[-1]
    store.save(step, Document(data), {"generation": step})
    assert cli.main(["evaluate", str(copy), "--scenarios", "1"]) == 2
    one_line = capsys.readouterr().err.strip()
    assert one_line.startswith("antjax: error: NEAT checkpoint") and "\n" not in one_line
    assert needle in one_line
