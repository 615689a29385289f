"""A run's exported champion (``champion.npz``): what a committed study keeps of a finished
run instead of its checkpoints. Read back, it scores every held-out scenario exactly as the
champion of the checkpoints does; a file of another run, of another shape or damaged is
refused by name."""

from __future__ import annotations

import shutil

import jax
import numpy as np
import pytest
from tiny import tiny

from antjax.evolve import champion as champions
from antjax.evolve import run as runs
from antjax.evolve.folder import CHAMPION_FILE
from antjax.evolve.registry import make_algorithm


@pytest.fixture(scope="module", params=[[], ["controller=neat"]], ids=["ant", "neat"])
def exported(request, tmp_path_factory):
    """(a finished tiny run exported and its checkpoints removed, its champion's per-scenario
    table scored from the checkpoints before)."""
    folder = tmp_path_factory.mktemp("run") / "r"
    runs.start(tiny(*request.param), folder, 2, progress=None)
    table = champions.scenario_table(folder)
    assert champions.exported_generation(folder) is None
    champions.export_champion(folder)
    shutil.rmtree(folder / "checkpoints")
    return folder, table


def test_the_exported_champion_scores_as_the_checkpoints_one(exported):
    folder, table = exported
    again = champions.scenario_table(folder)
    assert table.keys() == again.keys()
    for k in table:
        np.testing.assert_array_equal(again[k], table[k], err_msg=k)
    champ = champions.load_champion(folder)
    assert champ.generation == champions.exported_generation(folder) == 2


def _rewritten(folder, **changes):
    """A copy of ``folder`` whose champion.npz has ``changes`` (name: array) applied."""
    copy = folder.parent / f"copy-{len(list(folder.parent.iterdir()))}"
    shutil.copytree(folder, copy)
    with np.load(folder / CHAMPION_FILE) as f:
        data = {k: f[k] for k in f.files}
    np.savez(copy / CHAMPION_FILE, **(data | changes))
    return copy


def test_a_champion_file_of_another_config_is_refused(exported):
    folder, _ = exported
    copy = _rewritten(folder, config_hash=np.str_("0" * 64))
    with pytest.raises(ValueError, match="written for another config"):
        champions.load_champion(copy)


def test_a_champion_file_without_a_genome_array_is_refused(exported):
    folder, _ = exported
    with np.load(folder / CHAMPION_FILE) as f:
        first = next(k for k in f.files if k.startswith("genome"))
    copy = _rewritten(folder)
    with np.load(copy / CHAMPION_FILE) as f:
        data = {k: f[k] for k in f.files if k != first}
    np.savez(copy / CHAMPION_FILE, **data)
    with pytest.raises(ValueError, match=f"lacks {first}"):
        champions.load_champion(copy)


def test_a_damaged_champion_file_is_refused_by_name(exported):
    folder, _ = exported
    copy = _rewritten(folder)
    raw = (copy / CHAMPION_FILE).read_bytes()
    (copy / CHAMPION_FILE).write_bytes(raw[: len(raw) // 2])
    assert champions.exported_generation(copy) is None  # a damaged file counts as none
    with pytest.raises(ValueError, match=f"{CHAMPION_FILE} cannot be read"):
        champions.load_champion(copy)


def test_a_fixed_shape_genome_of_another_shape_is_refused(exported, request):
    if request.node.callspec.id == "neat":
        pytest.skip("a NEAT genome keeps the file's shapes (its run's capacity)")
    folder, _ = exported
    with np.load(folder / CHAMPION_FILE) as f:
        name = next(k for k in f.files if k.startswith("genome") and f[k].ndim)
        bigger = np.concatenate([f[name], f[name]])
    copy = _rewritten(folder, **{name: bigger})
    with pytest.raises(ValueError, match="this run's genome has"):
        champions.load_champion(copy)


@pytest.mark.parametrize("overrides", [[], ['algorithm="es"', 'controller="fc"'],
                                       ["cues.evolve=true"]], ids=["ga-ant", "es-fc", "cued"])
def test_the_abstract_state_is_the_scored_initial_states(overrides):
    """What checkpoints and champion files are read against (traced without scoring) is
    exactly the state ``init`` scores: the same tree, shapes and dtypes, for the GA, ES and
    a cued genome."""
    algorithm = make_algorithm(tiny(*overrides))
    want, _ = jax.eval_shape(algorithm.init, jax.random.key(0))
    got = algorithm.like()
    assert jax.tree_util.tree_structure(got) == jax.tree_util.tree_structure(want)
    assert jax.tree_util.tree_leaves(got) == jax.tree_util.tree_leaves(want)
