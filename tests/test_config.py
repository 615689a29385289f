"""Config loading and validation: bad values raise ValueError naming field, value, range."""

from __future__ import annotations

import pytest

from antjax.config import TissueConfig, WorldConfig, build_section, load_run, load_world


@pytest.mark.parametrize("values, needle", [
    ({"partitions": 9}, "world.partitions = 9"),
    ({"capacity": 0}, "world.capacity = 0"),
    ({"timesteps": 0}, "world.timesteps = 0"),
    ({"n_robots": 40}, "world.n_robots = 40"),
    ({"n_resources": 1000}, "world.n_resources = 1000"),
    ({"dump_size": 5}, "world.dump_size = 5"),
    ({"dump_origin": [15, 7]}, "world.dump_origin"),
    ({"dump_size": 18}, "world.dump_origin"),
    ({"width": 20.5}, "must be an integer"),
    ({"beacon_on": 1}, "must be true or false"),
    ({"behaviours": "all"}, "world.behaviours = 'all'"),
    ({"fov": 400}, "[0.0, 360.0]"),
    ({"beacon_range": -1.0}, "world.beacon_range = -1.0"),
    ({"dump_origin": [7]}, "list of 2 values"),
    ({"colour": 1}, "unknown key world.colour"),
])
def test_world_rejects_bad_values(values, needle):
    with pytest.raises(ValueError) as err:
        build_section("world", values)
    assert needle in str(err.value)


@pytest.mark.parametrize("values, needle", [
    ({"lattice": [2, 8, 3]}, "tissue.lattice"),
    ({"lattice": [8, 8]}, "list of 3 values"),
    ({"init_size": [50, 20]}, "tissue.init_size"),
    ({"init_size": [10, 500]}, "max must be <= 192"),
    ({"p_mutation": 1.5}, "tissue.p_mutation = 1.5"),
    ({"mutation_unit": "site"}, "tissue.mutation_unit = 'site' is not allowed: must be one of "
                                "('gene', 'neuron')"),
    ({"max_decision": 0}, "tissue.max_decision = 0"),
])
def test_tissue_rejects_bad_values(values, needle):
    with pytest.raises(ValueError) as err:
        build_section("tissue", values)
    assert needle in str(err.value)


def test_defaults_follow_spec():
    w = WorldConfig()
    assert (w.width, w.height, w.dump_size, w.dump_origin, w.n_resources, w.n_robots) == (
        20, 20, 6, (7, 7), 30, 4)
    assert w.beacon_vertex == (10, 10) and w.n_behaviours == 12 and w.timesteps == 300
    assert WorldConfig(behaviours="primitives").n_behaviours == 20
    t = TissueConfig()
    assert t.lattice == (8, 8, 3) and t.n_sites == 192 and t.max_decision == 16


def test_load_world_from_toml(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[world]\nn_robots = 8\npartitions = 4\n")
    cfg = load_world(path)
    assert cfg.n_robots == 8 and cfg.partitions == 4
    path.write_text("[world\n")
    with pytest.raises(ValueError, match="invalid TOML"):
        load_world(path)


def test_removed_tie_tolerance_is_refused_by_name(tmp_path):
    """SPEC §6.8 made concentration ties exact: a config (e.g. an old run folder's) that still
    sets tissue.tie_tolerance is refused with a message naming the key and the reason."""
    path = tmp_path / "old.toml"
    path.write_text("[tissue]\ntie_tolerance = 1e-06\n")
    for load in (lambda: load_run(path), lambda: load_run(None, ["tissue.tie_tolerance=0"])):
        with pytest.raises(ValueError, match=r"tissue\.tie_tolerance is no longer a setting: "
                                             r"SPEC §6\.8"):
            load()


def test_unknown_section():
    with pytest.raises(ValueError, match="unknown config section"):
        build_section("wrld", {})


def test_solution_threshold_is_a_bounded_evaluation_value():
    from antjax.config import load_run

    ev = build_section("evaluation", {})
    assert (ev.solution_threshold, ev.brigade_ratio, ev.brigade_handoffs) == (0.9, 0.1, 1.0)
    assert load_run(None, ["evaluation.solution_threshold=0.5"]).evaluation.solution_threshold \
        == 0.5
    for bad in (1.5, -0.1):
        with pytest.raises(ValueError, match=f"evaluation.solution_threshold = {bad}"):
            build_section("evaluation", {"solution_threshold": bad})
