"""Hand-designed baselines (``antjax.world.scripted``, ``antjax.evolve.baseline``): the greedy
controller's decisions on hand-made sensor readings, one hand-worked delivery in the world, its
level against SPEC §1.6's calibration, the native engine against the JAX one, and the
``antjax baseline`` command."""

from __future__ import annotations

import json

import jax
import numpy as np
import pytest

from antjax import cli
from antjax.config import WorldConfig, load_run
from antjax.evolve.baseline import baseline_table, evaluate_baseline
from antjax.evolve.champion import held_out_keys, summarise
from antjax.world.behaviours import NAMES
from antjax.world.layout import BLUE, FLOOR, RED
from antjax.world.scripted import baseline_policy, designer_policy, greedy_policy
from antjax.world.sensors import INPUT, LP_CENTER, LP_LEFT
from antjax.world.sim import rollout, rollout_from
from antjax.world.state import WorldParams, state_from_arrays

K = 12
B = {name: NAMES.index(name) for name in NAMES[:K]}
GREEDY = jax.jit(greedy_policy(K))
DESIGNER = jax.jit(designer_policy(K))
MOTIONS = ("dump", "move_forward", "turn_right", "turn_left")


def reading(v=(0, 0, 0, 0), c=(FLOOR,) * 4, s=(0, 0), lp=LP_CENTER, ld=0, m=(0, 0, 0, 0)):
    """The 41 input bits of one robot, laid out by hand from SPEC §1.4's encoding."""
    bits = np.zeros(INPUT.size, bool)
    bits[INPUT.V] = v
    for j, colour in enumerate(c):
        bits[INPUT.C.start + 4 * j + colour] = True
    bits[INPUT.S] = s
    bits[INPUT.LP.start + lp] = True
    bits[INPUT.LD.start + ld] = True
    bits[INPUT.M] = m
    bits[INPUT.BIAS] = True
    return bits


def decisions(obs, robots: int = 512, seed: int = 0, policy=GREEDY):
    """The bits of ``policy`` (the greedy controller by default) for ``robots`` copies of one
    reading (random words differ per robot): a list of the triggered behaviour names per
    robot."""
    out = np.asarray(policy(np.repeat(obs[None], robots, 0), jax.random.key(seed)))
    return [tuple(NAMES[k] for k in np.flatnonzero(row)) for row in out]


def test_loaded_on_red_dumps_and_forgets():
    got = set(decisions(reading(m=(1, 1, 0, 0), ld=2)))
    assert got == {("dump", "clear_bit_1", "clear_bit_2")}


def test_loaded_steps_onto_the_red_ring_and_arms_unless_blocked():
    assert set(decisions(reading(c=(BLUE, RED, RED, BLUE), ld=2, m=(1, 0, 0, 0)))) == {
        ("move_forward", "set_bit_2")}
    blocked = decisions(reading(c=(BLUE, RED, RED, BLUE), s=(0, 1), ld=2, m=(1, 0, 0, 0)))
    assert {d for d in blocked} == {("turn_right",), ("turn_left",)}


def test_unloaded_takes_a_unit_ahead_but_never_from_the_dump_rings():
    assert set(decisions(reading(v=(0, 1, 0, 0), ld=5))) == {("move_forward", "set_bit_1")}
    # the unit sits on the red ring, or on blue near the beacon (the outer ring): turn away
    for obs in (reading(v=(0, 0, 1, 0), c=(RED,) * 4, ld=1),
                reading(v=(0, 1, 0, 0), c=(FLOOR, BLUE, BLUE, FLOOR), ld=2)):
        assert set(decisions(obs)) == {("turn_right",), ("turn_left",)}
    # blue far from the beacon is a partition line: its units are fair game
    assert set(decisions(reading(v=(0, 1, 0, 0), c=(BLUE,) * 4, ld=6))) == {
        ("move_forward", "set_bit_1")}


def test_loaded_homes_toward_the_beacon():
    left = decisions(reading(lp=LP_LEFT, ld=4, m=(1, 0, 0, 0)))
    assert set(left) == {("move_forward",), ("turn_left",)}  # never away from the beacon
    share = np.mean([d == ("turn_left",) for d in left])
    assert 0.35 < share < 0.65
    ahead = decisions(reading(lp=LP_CENTER, ld=4, m=(1, 0, 0, 0)))
    assert set(ahead) == {("move_forward",)}


def test_search_is_a_random_walk_with_one_motion_per_step():
    walk = decisions(reading(ld=7), robots=4096)
    assert set(walk) == {("move_forward",), ("turn_left",), ("turn_right",)}
    forward = np.mean([d == ("move_forward",) for d in walk])
    assert 0.70 < forward < 0.80  # ¾ in expectation; 4096 robots give ± 0.02
    blocked = decisions(reading(s=(1, 0), ld=7))
    assert set(blocked) == {("turn_left",), ("turn_right",)}


def test_a_loaded_robot_below_the_dump_delivers_in_two_steps():
    # Dump box x, y in 7..12; the robot faces north with its block on rows 12–13 (row 12 is
    # the BLUE ring), the beacon (10, 10) straight ahead, the RED row 11 ahead of it.
    # Step 1: step onto red, set M2; step 2: drop onto (9, 11), back to (9, 12), turn west.
    params = WorldParams.from_config(WorldConfig(n_robots=1, n_resources=0, timesteps=2))
    start = state_from_arrays(np.zeros((20, 20)), [(9, 12)], [0], carried=[1],
                              memory=[[1, 0, 0, 0]])
    final, metrics, _ = rollout_from(params, start, greedy_policy(K), jax.random.key(1))
    assert np.asarray(final.resources)[11, 9] == 1
    assert np.asarray(final.resources).sum() == 1
    assert final.pos.tolist() == [[9, 12]] and final.heading.tolist() == [3]
    assert final.carried.tolist() == [0] and not np.asarray(final.memory).any()
    assert float(metrics["fitness"]) == 1.0 and int(metrics["delivered"]) == 1


def test_greedy_is_calibrated_and_random_is_not_a_forager():
    # SPEC §1.6: greedy about 0.22 with one robot, 0.70 with four (ours is lower at small
    # counts, docs/decisions.md); a random policy collects next to nothing.
    run = load_run(None)
    one = evaluate_baseline("greedy", run, 48, n_robots=1)["fitness"]["mean"]
    four = evaluate_baseline("greedy", run, 48)["fitness"]["mean"]
    rand = evaluate_baseline("random", run, 48)["fitness"]["mean"]
    assert 0.10 < one < 0.30 and 0.45 < four < 0.75 and rand < 0.08
    assert four > 2 * one


def _structured_readings(rng, n: int) -> np.ndarray:
    """bool[n, 41] random sensor readings with SPEC §1.4's structure (one-hot colours, LP, LD;
    the bias bit), light levels and dump-ring colours frequent enough for every branch."""
    obs = np.zeros((n, INPUT.size), bool)
    obs[:, INPUT.V] = rng.random((n, 4)) < 0.4
    colours = rng.choice([FLOOR, BLUE, RED, 3], (n, 4), p=[0.4, 0.25, 0.25, 0.1])
    obs[np.arange(n)[:, None], INPUT.C.start + 4 * np.arange(4) + colours] = True
    obs[:, INPUT.S] = rng.random((n, 2)) < 0.3
    obs[np.arange(n), INPUT.LP.start + rng.integers(0, 3, n)] = True
    obs[np.arange(n), INPUT.LD.start + rng.choice([0, 1, 2, 3, 6, 10], n)] = True
    obs[:, INPUT.M] = rng.random((n, 4)) < 0.5
    obs[:, INPUT.BIAS] = True
    return obs


def _native_agrees(policy, kernel, n: int, seed: int) -> np.ndarray:
    """``kernel`` (a ``kernels.designer`` step: sensor mask, random word → behaviour mask)
    against the JAX ``policy`` on ``n`` structured readings and the same random words; the
    policy's bits."""
    from antjax.world.sim import policy_words

    obs = _structured_readings(np.random.default_rng(seed), n)
    key = jax.random.key(seed + 1)
    want = np.asarray(policy(obs, key))
    words = np.asarray(policy_words(key, len(obs)))
    masks = (obs.astype(np.uint64) << np.arange(41, dtype=np.uint64)).sum(-1, dtype=np.uint64)
    got = np.array([kernel(m, w) for m, w in zip(masks, words, strict=True)])
    np.testing.assert_array_equal((got[:, None] >> np.arange(K, dtype=np.uint32)) & 1 == 1, want)
    return want


def test_native_greedy_decides_like_the_jax_greedy():
    """The native engine's greedy step (``kernels.designer.greedy_bits``) against
    ``greedy_policy`` on 4,096 structured readings and the same random words."""
    from antjax.engine.kernels import designer

    fired = _native_agrees(GREEDY, designer.greedy_bits, 4096, 5).mean(0)
    assert all(fired[B[name]] > 0.01 for name in (*MOTIONS, "set_bit_1", "set_bit_2"))


@pytest.mark.parametrize("name, overrides, robots", [
    ("greedy", ["world.partitions=16", "world.capacity=3"], 16),
    ("random", ["world.beacon_on=false", "world.handoffs=false"], 4),
])
def test_baselines_score_the_same_on_both_engines(name, overrides, robots):
    tables = {e: baseline_table(name, load_run(None, [*overrides, f'evaluation.engine="{e}"']),
                                12, n_robots=robots) for e in ("jax", "native")}
    for metric, want in tables["jax"].items():
        np.testing.assert_array_equal(tables["native"][metric], want, err_msg=metric)
    assert tables["jax"]["attempted"].mean() > 100  # the robots act


@pytest.mark.parametrize("name", ["random", "greedy", "designer"])
def test_a_baseline_is_scored_as_its_rollout_replays_it(name):
    """The evaluator's path for a gene-less controller (``controllers.baselines``, policy key
    per step) gives, scenario by scenario, the metrics of ``sim.rollout`` of the policy on the
    same held-out keys — the replay every baseline episode and GIF comes from."""
    run = load_run(None, ["world.timesteps=60", 'evaluation.engine="jax"'])
    table = baseline_table(name, run, 6)
    params, policy = WorldParams.from_config(run.world), baseline_policy(name, K)
    replayed = jax.jit(jax.vmap(lambda k: rollout(params, policy, k)[1]))(held_out_keys(run, 6))
    for metric, want in replayed.items():
        np.testing.assert_array_equal(table[metric], np.asarray(want), err_msg=metric)
    assert table["attempted"].sum() > 0


def test_unknown_baseline_and_too_few_behaviours_are_refused():
    with pytest.raises(ValueError, match="baseline = 'smart'.*random"):
        baseline_policy("smart", K)
    with pytest.raises(ValueError, match="baseline = 'smart'.*random"):
        baseline_table("smart", load_run(None))
    with pytest.raises(ValueError, match="greedy needs the 8 basis behaviours"):
        greedy_policy(4)
    with pytest.raises(ValueError, match="designer needs the 12 basis behaviours"):
        designer_policy(8)


def test_baseline_command_prints_the_evaluate_json(capsys):
    assert cli.main(["baseline", "random", "--robots", "2", "--scenarios", "5",
                     "--set", "world.timesteps=20"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["baseline"] == "random" and out["scenarios"] == 5
    assert out["world"] == {"n_robots": 2, "beacon_on": True, "timesteps": 20, "handoffs": True,
                            "relays": True, "relay_ring": 2}
    assert set(out) >= {"fitness", "handoffs", "brigade_ratio", "removed", "bucket_brigade"}
    assert cli.main(["baseline", "smart"]) == 2
    assert capsys.readouterr().err.startswith("antjax: error: antjax baseline: argument name")
    assert cli.main(["baseline", "greedy", "--scenarios", "0"]) == 2
    assert "scenarios = 0 is not allowed" in capsys.readouterr().err


def test_churn_passes_the_handoff_rule_but_no_null_controller_passes_the_relay_rule():
    run = load_run(None)
    churn = evaluate_baseline("random", run, 32, n_robots=16)
    assert churn["handoffs"]["mean"] > 50 and churn["handoff_brigade"]  # SPEC §1.7 is fooled
    assert not churn["bucket_brigade"] and churn["relayed"]["mean"] < 0.2
    assert not evaluate_baseline("greedy", run, 32, n_robots=8)["bucket_brigade"]
    # with primitives a random team relays a few units per episode, a small share of many
    prims = evaluate_baseline("random", load_run(None, ["world.behaviours=primitives"]), 32,
                              n_robots=16)
    assert prims["relayed"]["mean"] > 1 and not prims["bucket_brigade"]


def test_brigade_verdicts_follow_the_thresholds():
    run = load_run(None)  # relay_units 1, relay_share 0.1
    zeros = {k: np.zeros(4) for k in ("fitness", "handoffs", "brigade_ratio", "delivered",
                                      "removed", "blocked_ratio")}
    table = zeros | {"relayed": np.array([1.0, 1.0, 2.0, 0.0]),
                     "relay_share": np.full(4, 0.1)}
    assert summarise(table, run)["bucket_brigade"]
    assert not summarise(table | {"relay_share": np.full(4, 0.099)}, run)["bucket_brigade"]
    assert not summarise(table | {"relayed": np.array([1.0, 1.0, 1.0, 0.0])},
                         run)["bucket_brigade"]
    assert not summarise(table, run)["handoff_brigade"]  # no hand-offs at all


def designed(obs, robots: int = 512):
    """The designer's decisions on one reading (as ``decisions``), as a set."""
    return set(decisions(obs, robots, policy=DESIGNER))


def test_designer_marks_a_pickup_only_once_it_went():
    # unloaded, a unit straight ahead: step onto it, pickup pending (M3), not yet loaded
    assert designed(reading(v=(0, 1, 0, 0), ld=5)) == {("move_forward", "set_bit_3")}
    # next step, pending: nothing blocks the way, so the step (and the pickup) went: loaded,
    # homing (M3 now the side the beacon was last seen on: kept while it is ahead)
    went = designed(reading(lp=LP_CENTER, ld=4, m=(0, 0, 1, 0)))
    assert went == {("move_forward", "set_bit_1")}
    assert designed(reading(lp=LP_LEFT, ld=4, m=(0, 0, 1, 0))) == {
        ("move_forward", "set_bit_1", "clear_bit_3")}
    # blocked with the unit still ahead: the step did not go; try again later, not loaded
    stopped = designed(reading(v=(0, 1, 0, 0), s=(1, 0), ld=5, m=(0, 0, 1, 0)))
    assert stopped == {("turn_left", "clear_bit_3"), ("turn_right", "clear_bit_3")}


def test_designer_loaded_and_blind_turns_in_place_toward_where_the_beacon_was():
    # the beacon last seen on the right (M3): turn right in place, note the blind turn (M4)
    assert designed(reading(ld=0, m=(1, 0, 1, 0))) == {("turn_right", "set_bit_4")}
    assert designed(reading(ld=0, m=(1, 0, 0, 0))) == {("turn_left", "set_bit_4")}
    # still blind after that turn: the beacon is off (or behind) — search by walking
    walk = designed(reading(ld=0, m=(1, 0, 0, 1)), robots=2048)
    assert walk == {("move_forward",), ("turn_left",), ("turn_right",)}
    # seen again: home, remember its side, forget the blind turn
    assert designed(reading(lp=LP_LEFT, ld=4, m=(1, 0, 1, 1))) == {
        ("move_forward", "clear_bit_3", "clear_bit_4")}


def test_designer_dumps_only_with_its_front_left_cell_on_the_red_ring():
    # loaded, RED ahead of the front-left cell, at the rim (level 2): step onto it, arm (M2)
    assert designed(reading(c=(BLUE, RED, RED, BLUE), lp=LP_CENTER, ld=2, m=(1, 0, 0, 0))) == {
        ("move_forward", "set_bit_2")}
    # armed, the way was free: the step went, so the front-left cell is RED: dump, forget all
    assert designed(reading(c=(RED, FLOOR, FLOOR, RED), ld=1, m=(1, 1, 1, 0))) == {
        ("dump", "clear_bit_1", "clear_bit_2", "clear_bit_3")}
    # armed but blocked with RED still ahead: the step may have failed (front-left on the
    # BLUE ring): no dump there — disarm and turn away
    assert designed(reading(c=(BLUE, RED, RED, BLUE), s=(1, 1), ld=2, m=(1, 1, 0, 0))) == {
        ("turn_left", "clear_bit_2"), ("turn_right", "clear_bit_2")}


def test_designer_uses_units_at_the_sides_and_keeps_out_of_the_dump_unloaded():
    # a unit at V1: step forward (it is now beside the front row), then turn toward it
    assert designed(reading(v=(1, 0, 0, 0), ld=6)) == {("move_forward", "set_bit_4")}
    assert designed(reading(v=(0, 0, 0, 1), ld=6)) == {("move_forward", "set_bit_3",
                                                         "set_bit_4")}
    assert designed(reading(ld=6, m=(0, 0, 0, 1))) == {("turn_left", "clear_bit_4")}
    assert designed(reading(ld=6, m=(0, 0, 1, 1))) == {("turn_right", "clear_bit_3",
                                                        "clear_bit_4")}
    # the dump's rings ahead, from outside: turn, never step on (and no pickup from them)
    for obs in (reading(c=(FLOOR, BLUE, BLUE, FLOOR), ld=2),
                reading(v=(0, 1, 0, 0), c=(RED,) * 4, ld=2)):
        assert designed(obs) == {("turn_left",), ("turn_right",)}


def test_designer_bits_are_the_native_designers_on_structured_readings():
    """``kernels.designer.designer_bits`` against ``designer_policy`` on 8,192 structured
    readings and the same random words; every motion and memory write fires somewhere."""
    from antjax.engine.kernels import designer

    want = _native_agrees(DESIGNER, designer.designer_bits, 8192, 7)
    assert (want.mean(0) > 0.005).all()  # all 12 behaviours, set and clear of each bit


@pytest.mark.slow
@pytest.mark.parametrize("overrides, robots", [
    (["world.partitions=16", "world.capacity=3"], 8),
    (["world.beacon_on=false", "world.timesteps=100"], 4),
    (["world.behaviours=primitives", "world.handoffs=false"], 2),
])
def test_designer_scores_the_same_on_both_engines(overrides, robots):
    tables = {e: baseline_table("designer", load_run(None, [*overrides,
                                                            f'evaluation.engine="{e}"']),
                                8, n_robots=robots) for e in ("jax", "native")}
    for metric, want in tables["jax"].items():
        np.testing.assert_array_equal(tables["native"][metric], want, err_msg=metric)
    assert tables["jax"]["delivered"].mean() > 0  # the designer delivers


@pytest.mark.slow
def test_designer_beats_greedy_and_meets_its_floor():
    # the floor of issue 25 (paper world, T 300) on 48 held-out scenarios of seed 0
    run = load_run("configs/paper.toml")
    one = evaluate_baseline("designer", run, 48, n_robots=1)["fitness"]["mean"]
    four = evaluate_baseline("designer", run, 48)["fitness"]["mean"]
    greedy = evaluate_baseline("greedy", run, 48, n_robots=1)["fitness"]["mean"]
    assert one >= 0.33 and four >= 0.85 and one > 1.5 * greedy
