"""The evolution engine: GA operators, evaluation, runs, checkpoints, resume, CLI."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from invariants import assert_trees_equal
from tiny import TINY, metrics_lines, tiny

from antjax import cli
from antjax.config import load_run, to_toml
from antjax.evolve import evaluate as evaluation_module
from antjax.evolve import registry
from antjax.evolve import run as runs
from antjax.evolve.evaluate import episode_table, evaluate
from antjax.evolve.ga import tournament
from antjax.evolve.scoring import Scoring
from antjax.world.sim import rollout
from antjax.world.state import WorldParams


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    folder = tmp_path_factory.mktemp("runs") / "straight"
    return folder, runs.start(tiny(), folder, 6, progress=None)


def test_tournament_of_whole_population_picks_the_best():
    fitness = jnp.array([0.1, 0.7, 0.3, 0.7])
    winners = tournament(jax.random.key(0), fitness, 64, 50)
    assert set(np.asarray(winners).tolist()) <= {1, 3}
    sizes = np.asarray(tournament(jax.random.key(1), jnp.arange(100.0), 2, 5000))
    assert abs(sizes.mean() - 66) < 2  # E[max of 2 uniform picks] ≈ 2P/3


def test_resume_equals_uninterrupted_run(straight, tmp_path):
    folder, a = straight
    b_folder = tmp_path / "halves"
    runs.start(tiny(), b_folder, 3, progress=None)
    b = runs.resume(b_folder, 6, progress=None)
    assert_trees_equal(a, b, "resumed vs straight run")
    assert metrics_lines(folder) == metrics_lines(b_folder)
    assert [r["generation"] for r in metrics_lines(folder)] == list(range(7))


@pytest.mark.parametrize("algorithm", ["ga", "es"])
def test_generation_step_is_traced_once(tmp_path, algorithm):
    r = runs.make_run(tmp_path, tiny("controller=fc", f"algorithm={algorithm}"))
    count = {"ask_init": 0, "ask": 0, "score": 0, "tell": 0}

    def counted(name):
        def call(*args):
            count[name] += 1
            return getattr(r.algorithm, name)(*args)
        return jax.jit(call)

    # A generation is ask → score → tell, each compiled once for the whole run, generation
    # 0's tell (no best genome yet) included.
    r.calls = r.calls._replace(**{name: counted(name) for name in count})
    r.start(5, progress=None)
    assert count == {"ask_init": 1, "ask": 1, "score": 1, "tell": 1}


def test_elite_survives_and_best_is_kept(straight):
    folder, state = straight
    rows = metrics_lines(folder)
    best = [r["best_fitness"] for r in rows]
    assert all(b2 >= b1 - 1e-7 for b1, b2 in zip(best, best[1:], strict=False))  # elite = 1
    assert float(state.best_fitness) == pytest.approx(max(best))


# Golden values of ANT, P 32, 6 scenarios, 150 steps, seed 1, 15 generations (measured
# 2026-12, CPU, with the exact 1/128 genes of SPEC §6.8; the same on both engines). They change
# whenever the tissue's arithmetic or RNG streams change: rerun this test and paste the values.
ANT_GOLDEN = {"first": (0.005555556155741215, 0.00017361112986691296),
              "last": (0.04444444924592972, 0.00920139066874981)}  # (best, mean) fitness


def test_evolution_improves_fitness(tmp_path):
    run = load_run(None, ["ga.population=32", "evaluation.scenarios=6", "world.timesteps=150",
                          "seed=1"])
    runs.start(run, tmp_path / "improve", 15, progress=None)
    rows = metrics_lines(tmp_path / "improve")
    for which, row in (("first", rows[0]), ("last", rows[-1])):
        got = (row["best_fitness"], row["mean_fitness"])
        assert got == pytest.approx(ANT_GOLDEN[which], abs=1e-7), (which, got)
    assert ANT_GOLDEN["last"][0] > 5 * ANT_GOLDEN["first"][0]  # the pinned run does improve


def test_chunked_evaluation_and_rollout_agree():
    # FC: the evaluator is controller-agnostic, and FC compiles in a fraction of ANT's time
    # (ANT's own act_population is checked against vmap(act) in tests/test_tissue.py).
    run = tiny("controller=fc")
    ga = registry.make_algorithm(run)
    pop = jax.jit(jax.vmap(ga.controller.init))(jax.random.split(jax.random.key(4), 8))
    keys = jax.random.split(jax.random.key(5), 3)
    full = jax.jit(lambda g: evaluate(ga.controller, ga.params, g, keys))(pop)
    chunked = jax.jit(lambda g: evaluate(ga.controller, ga.params, g, keys,
                                         Scoring(batch_size=4)))(pop)
    for k in full:
        np.testing.assert_array_equal(np.asarray(full[k]), np.asarray(chunked[k]))
    # The individual that moves most, replayed scenario by scenario with ``rollout``.
    i = int(jnp.argmax(full["attempted"]))
    assert float(full["attempted"][i]) > 0
    genome = jax.tree_util.tree_map(lambda a: a[i], pop)
    # compiled, as `antjax evaluate` runs it (op by op, it is hundreds of small compiles)
    table = jax.jit(lambda g: episode_table(ga.controller, ga.params, g, keys))(genome)
    ph = jax.jit(ga.controller.develop)(genome)  # once, not in every step of the episode
    replay = jax.jit(lambda k: rollout(ga.params, lambda obs, _: ga.controller.act(ph, obs), k,
                                       ga.controller.behaviour_order(genome))[1])
    for s in range(3):
        m = replay(keys[s])
        for k in ("fitness", "attempted", "blocked", "delivered"):
            assert float(m[k]) == float(table[k][s])


def test_corrupted_latest_checkpoint_falls_back(straight, tmp_path):
    import shutil

    folder = tmp_path / "copy"
    shutil.copytree(straight[0], folder)
    steps = sorted(int(p.name) for p in (folder / "checkpoints").iterdir() if p.name.isdigit())
    newest = folder / "checkpoints" / str(steps[-1])
    for f in newest.rglob("*"):
        if f.is_file():
            f.write_bytes(b"garbage")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = runs.open_run(folder)
        state = runs.load_latest(r)
    assert int(state.generation) == steps[-2]
    assert any(str(steps[-1]) in str(w.message) for w in caught)


def test_checkpoint_from_before_exact_tissue_arithmetic_is_refused(straight, tmp_path):
    """An ANT checkpoint without the SPEC §6.8 mark (as every older one) is refused on resume
    and when its champion is loaded, with one clear line; the run's own checkpoints carry it."""
    from antjax.evolve.champion import load_champion
    from antjax.evolve.checkpoint import CheckpointStore

    folder, state = straight
    old = tmp_path / "old"
    old.mkdir()
    (old / runs.CONFIG_FILE).write_text((folder / runs.CONFIG_FILE).read_text())
    with CheckpointStore(old / runs.CHECKPOINTS) as store:
        store.save(6, state, {"generation": 6, "config_hash": runs.config_hash(tiny()),
                              "saved_at": 0.0})
        assert store.restore_latest(state)[2]["generation"] == 6  # readable, just old
    for load in (lambda: runs.resume(old, 8, progress=None), lambda: load_champion(old)):
        with pytest.raises(ValueError, match=r"predates SPEC §6\.8 exact tissue arithmetic "
                                             r"\(genes off the 1/128 grid\); start a new run"):
            load()
    _, _, meta = runs.open_run(folder).store.restore_latest(state)
    assert meta["tissue_arithmetic"] == runs.EXACT_TISSUE


def test_resume_refuses_other_config_unless_forced(straight, tmp_path):
    import shutil

    folder = tmp_path / "cfg"
    shutil.copytree(straight[0], folder)
    with pytest.raises(ValueError, match="refused"):
        runs.open_run(folder, ["ga.p_crossover=0.5"])
    assert runs.open_run(folder, ["ga.p_crossover=0.5"], force=True).config.ga.p_crossover == 0.5
    assert runs.open_run(folder, ["ga.generations=50"]).config.ga.generations == 50


def test_sigint_saves_and_stops(tmp_path):
    class KillAfterFirst:
        def __init__(self):
            self.lines = []

        def write(self, text):
            self.lines.append(text)
            if len(self.lines) == 1:
                os.kill(os.getpid(), signal.SIGINT)

        def flush(self):
            pass

    out = KillAfterFirst()
    state = runs.start(tiny("ga.checkpoint_every=100"), tmp_path / "sig", 6, progress=out)
    assert int(state.generation) == 1
    r = runs.open_run(tmp_path / "sig")
    assert int(runs.load_latest(r).generation) == 1
    assert "stopped by signal" in "".join(out.lines)


def test_resume_before_first_checkpoint_starts_over(straight, tmp_path):
    """A run killed while its initial population was being scored has only config.toml;
    resuming it is the uninterrupted run."""
    folder = tmp_path / "early"
    folder.mkdir()
    (folder / "config.toml").write_text(to_toml(tiny().to_dict()))
    state = runs.resume(folder, 6, progress=None)
    assert_trees_equal(state, straight[1], "started over vs straight run")
    assert metrics_lines(folder) == metrics_lines(straight[0])


def test_cli_errors_are_one_line(tmp_path, capsys):
    assert cli.main(["evolve", "--resume", str(tmp_path / "nothing")]) == 2
    assert "not a run folder" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "config.toml").write_text(to_toml(tiny().to_dict()))
    assert cli.main(["evaluate", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("antjax: error:") and "checkpoint" in err and "Traceback" not in err
    assert cli.main(["evolve", "configs/quick.toml", "--set", "ga.population=1"]) == 2


def _image(path):
    from PIL import Image

    with Image.open(path) as im:
        return im.size, getattr(im, "n_frames", 1), im.format


def test_cli_evaluate_render_plot(straight, tmp_path, capsys):
    folder = straight[0]
    assert cli.main(["evaluate", str(folder), "--scenarios", "5", "--robots", "2",
                     "--beacon", "off", "--timesteps", "30"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["scenarios"] == 5 and result["world"] == {
        "n_robots": 2, "beacon_on": False, "timesteps": 30, "handoffs": True, "relays": True,
        "relay_ring": 2}
    # Independently: replay each held-out scenario with ``rollout`` in the changed world, and
    # the t-interval from its textbook formula (t_{0.975, 4} = 2.776 from the tables).
    run = runs.read_config(folder)
    genome = runs.load_latest(runs.open_run(folder)).best
    c = registry.make_controller(run)
    world = dataclasses.replace(run.world, n_robots=2, beacon_on=False, timesteps=30)
    params = WorldParams.from_config(world)
    keys = jax.random.split(jax.random.fold_in(jax.random.key(run.seed), 2), 5)
    replay = jax.jit(lambda k: rollout(params, lambda obs, _: c.act(c.develop(genome), obs), k,
                                       c.behaviour_order(genome))[1])
    table = [replay(k) for k in keys]
    for name in ("fitness", "delivered", "blocked_ratio"):
        x = np.array([float(m[name]) for m in table])
        half = 2.776 * np.sqrt(((x - x.mean()) ** 2).sum() / 4) / np.sqrt(5)
        assert result[name]["mean"] == pytest.approx(x.mean(), abs=1e-6), name
        assert result[name]["ci95"] == pytest.approx([x.mean() - half, x.mean() + half],
                                                     abs=1e-6), name
    assert result["solved_fraction"] == np.mean([float(m["fitness"]) > 0.9 for m in table])
    assert result["fitness"]["n"] == 5

    gif = tmp_path / "champ.gif"
    assert cli.main(["render", str(folder), "--out", str(gif), "--every", "10"]) == 0
    rendered = json.loads(capsys.readouterr().out)
    # 40 timesteps: states 0..40, every 10th → frames at t = 0, 10, 20, 30, 40. A 20 × 20
    # world's panel is 5.5 in square plus margins of 0.5 in across and 0.9 in down; GIFs at
    # 80 dpi, PNG snapshots at 110 dpi.
    assert _image(gif) == ((round(6.0 * 80), round(6.4 * 80)), 5, "GIF")
    assert _image(gif.with_suffix(".png")) == ((round(6.0 * 110), round(6.4 * 110)), 1, "PNG")
    assert rendered["scenario"] == 0 and rendered["gif"] == str(gif)
    assert cli.main(["plot", str(folder)]) == 0
    assert _image(folder / "fitness.png") == ((1000, 400), 1, "PNG")  # 10 × 4 in at 100 dpi


SHARDED = """
import sys, json, numpy as np, jax
from antjax.config import load_run
from antjax.evolve import run as runs
state = runs.start(load_run(None, sys.argv[3:]), sys.argv[1], int(sys.argv[2]), progress=None)
leaf = jax.tree_util.tree_leaves(state.population)[0]
print(json.dumps({"fitness": np.asarray(state.fitness).tolist(), "devices": len(jax.devices()),
                  "sharded": len(leaf.sharding.device_set)}))
"""


def _sharded_equals_single_device(tmp_path, overrides, generations):
    env = {**os.environ, "XLA_FLAGS": "--xla_force_host_platform_device_count=2",
           "JAX_PLATFORMS": "cpu"}
    proc = subprocess.run([sys.executable, "-c", SHARDED, str(tmp_path / "sharded"),
                           str(generations), *overrides],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    sharded = json.loads(proc.stdout.strip().splitlines()[-1])
    single = runs.start(load_run(None, overrides), tmp_path / "single", generations,
                        progress=None)
    assert sharded["devices"] == 2 and sharded["sharded"] == 2
    np.testing.assert_array_equal(np.asarray(single.fitness), sharded["fitness"])
    assert metrics_lines(tmp_path / "single") == metrics_lines(tmp_path / "sharded")


def test_sharded_run_equals_single_device_small(tmp_path):
    """The promise of docs/scaling.md on every CI run: the population sharded over 2 (host)
    devices gives the single-device run bit for bit. FC, tiny world: seconds, not minutes.
    The 2-device flag must be set before JAX starts, hence the subprocess. With ``engine =
    "auto"`` the sharded run is scored by the JAX engine and the single-device one by the
    native engine, so this is also an engine-equality check."""
    _sharded_equals_single_device(tmp_path, [*TINY, "controller=fc", "world.timesteps=12"], 1)


@pytest.mark.slow  # a 2-device subprocess compiles the ANT run again (~30 s); `pytest -m slow`
def test_sharded_run_equals_single_device(tmp_path):
    _sharded_equals_single_device(tmp_path, TINY, 3)


def test_world_params_follow_config():
    """Hand-worked from SPEC §1.1 / §6.1: a 24 × 16 grid, an 8 × 8 dumping area at (5, 4),
    4 partitions (lines at column 12 and row 8), 90° field of view."""
    run = load_run(None, ["world.n_robots=2", "world.width=24", "world.height=16",
                          "world.dump_origin=[5, 4]", "world.dump_size=8", "world.partitions=4",
                          "world.fov=90", "world.center_halfwidth=10", "world.capacity=3",
                          "world.sonar_range=3", "world.timesteps=77", "world.n_resources=25",
                          "world.behaviours=primitives"])
    p = WorldParams.from_config(run.world)
    assert (p.width, p.height, p.n_robots, p.n_resources, p.capacity, p.n_behaviours,
            p.sonar_range, p.timesteps) == (24, 16, 2, 25, 3, 20, 3, 77)
    assert np.asarray(p.dump_box).tolist() == [5, 4, 13, 12]  # end exclusive
    assert np.asarray(p.beacon).tolist() == [9, 8]  # (5 + 8/2, 4 + 8/2)
    assert bool(p.beacon_on) and float(p.fov_half) == 45.0 and float(p.center_half) == 10.0
    colour = np.asarray(p.colour)
    floor, blue, red, orange = 0, 1, 2, 3
    assert colour[0].tolist() == [orange] * 24 and colour[:, 23].tolist() == [orange] * 16
    assert colour[1:4, 12].tolist() == [blue] * 3 and colour[12:15, 12].tolist() == [blue] * 3
    assert colour[8, 1:5].tolist() == [blue] * 4 and colour[8, 13:23].tolist() == [blue] * 10
    assert colour[1, 11] == floor and colour[7, 2] == floor  # beside the lines
    assert colour[4, 5:13].tolist() == [blue] * 8  # the dumping area's outer ring
    assert colour[5, 5:13].tolist() == [blue] + [red] * 6 + [blue]
    assert colour[8, 5:13].tolist() == [blue, red] + [floor] * 4 + [red, blue]  # no line here
    assert int(np.asarray(p.in_dump).sum()) == 64
    with_beacon = WorldParams.from_config(dataclasses.replace(run.world, beacon=(3, 14)))
    assert np.asarray(with_beacon.beacon).tolist() == [3, 14]


def test_cli_random_episode(tmp_path, capsys):
    out = tmp_path / "ep"
    assert cli.main(["episode", "--set", "world.timesteps=12", "--set", "world.n_robots=3",
                     "--out", str(out), "--every", "4"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert json.loads(capsys.readouterr().out) == metrics
    # The same episode (seed 0) replayed by the NumPy reference from the same start state,
    # with the same behaviour bits and robot orders (drawn from the episode's step keys).
    from antjax.reference import world as ref
    from antjax.world.sim import random_policy, reset, step_keys
    from antjax.world.state import state_dict
    from antjax.world.step import robot_order_from

    cfg = load_run(None, ["world.timesteps=12", "world.n_robots=3"]).world
    params = WorldParams.from_config(cfg)
    k_reset, k_run = jax.random.split(jax.random.key(0))
    start = state_dict(reset(params, k_reset))
    state = ref.make_state(**{k: start[k] for k in ("resources", "pos", "heading")})
    world, policy = ref.world_from_config(cfg), random_policy(cfg.n_behaviours)
    for k_policy, k_order in zip(*step_keys(k_run, cfg.timesteps), strict=True):
        bits = np.asarray(policy(jnp.asarray(ref.observe(world, state), bool), k_policy))
        order = np.asarray(robot_order_from(k_order, cfg.n_robots))
        state = ref.step(world, state, bits, order, range(cfg.n_behaviours))
    want = ref.metrics(state, world)
    assert set(metrics) == set(want)
    for name, value in want.items():
        assert metrics[name] == pytest.approx(value, abs=1e-6), name
    assert metrics["attempted"] > 0
    # Frames at t = 0, 4, 8, 12 of a 20 × 20 world (80 dpi); the snapshot at 110 dpi.
    assert _image(out / "episode.gif") == ((480, 512), 4, "GIF")
    assert _image(out / "snapshot.png") == ((660, 704), 1, "PNG")


def test_hybrid_training_scores_each_robot_count_and_averages():
    # Paper Fig. 8's hybrid training: every individual scored with 1 and with 3 robots on the
    # same scenario keys; each metric = mean of the two per-count means. Checked against
    # rollouts replayed one episode at a time (attempted moves: never 0 here, unlike fitness).
    run = tiny("controller=fc", "world.timesteps=12", "evaluation.robot_counts=[1, 3]")
    ga = registry.make_algorithm(run)
    pop = jax.jit(jax.vmap(ga.controller.init))(jax.random.split(jax.random.key(7), 3))
    keys = jax.random.split(jax.random.key(8), 2)
    hybrid = jax.jit(lambda g: ga.score(g, keys))(pop)
    c = ga.controller
    expected = {"fitness": 0.0, "attempted": 0.0}
    for n in (1, 3):
        params = WorldParams.from_config(dataclasses.replace(run.world, n_robots=n))

        def episode(genome, key, params=params):
            ph = c.develop(genome)
            return rollout(params, lambda obs, _: c.act(ph, obs), key,
                           c.behaviour_order(genome))[1]

        per_episode = jax.jit(jax.vmap(jax.vmap(episode, (None, 0)), (0, None)))(pop, keys)
        for k in expected:
            expected[k] = expected[k] + np.asarray(per_episode[k], np.float64).mean(1) / 2
    for k, v in expected.items():
        np.testing.assert_allclose(np.asarray(hybrid[k]), v, rtol=1e-6)
    assert expected["attempted"].min() > 0
    single = jax.jit(lambda g: evaluate(ga.controller, ga.params, g, keys))(pop)
    assert not np.array_equal(np.asarray(single["attempted"]), np.asarray(hybrid["attempted"]))


@pytest.mark.parametrize("weights, combine", [((), "mean"), ((2.0, 0.5), "mean"),
                                              ((3.0, 1.0), "min"), ((), "min")])
def test_hybrid_fitness_is_the_weighted_mean_or_min_over_counts(monkeypatch, weights, combine):
    # Episodes stubbed with a fitness that depends on the robot count, individual and scenario
    # (random controllers deliver nothing in a test-sized run): the combination alone, vs NumPy.
    def fake(controller, params, genomes, keys, engine="jax", robot_unroll="auto"):
        p, s = genomes.shape[0], keys.shape[0]
        grid = jnp.arange(p)[:, None] * 0.1 + jnp.arange(s)[None, :] * 0.01
        table = {"fitness": jnp.sin(grid * params.n_robots) ** 2, "attempted": grid + 1}
        return table

    monkeypatch.setattr(evaluation_module, "_episodes", fake)
    params = WorldParams.from_config(tiny().world)
    genomes, keys = jnp.zeros((4, 2)), jnp.zeros((3, 2))
    got = evaluate(None, params, genomes, keys, Scoring(robot_counts=(1, 3),
                                                        robot_weights=weights,
                                                        robot_combine=combine))
    grid = np.arange(4)[:, None] * 0.1 + np.arange(3)[None, :] * 0.01
    per_count = np.stack([(np.sin(grid * n) ** 2).mean(1) for n in (1, 3)], -1)
    weighted = per_count * np.asarray(weights or (1.0, 1.0))
    expected = weighted.min(-1) if combine == "min" else weighted.mean(-1)
    np.testing.assert_allclose(np.asarray(got["fitness"]), expected, rtol=1e-5)
    np.testing.assert_allclose(np.asarray(got["attempted"]), (grid + 1).mean(1), rtol=1e-6)


def test_robot_weights_need_one_weight_per_count():
    with pytest.raises(ValueError, match="evaluation.robot_weights.*one weight per robot count"):
        load_run(None, ["evaluation.robot_counts=[1, 4]", "evaluation.robot_weights=[1.0]"])
    with pytest.raises(ValueError, match="evaluation.robot_combine"):
        load_run(None, ["evaluation.robot_combine=\"max\""])


@pytest.mark.parametrize("counts, message", [
    ("[0, 4]", "evaluation.robot_counts"),
    ("[1, 200]", "200 robots do not fit"),
    ("4", "must be a list"),
])
def test_bad_robot_counts_are_refused_by_name(counts, message):
    with pytest.raises(ValueError, match=message):
        load_run(None, [f"evaluation.robot_counts={counts}"])


def test_hybrid_training_is_refused_for_neat():
    with pytest.raises(ValueError, match="not NEAT"):
        load_run(None, ["controller=neat", "evaluation.robot_counts=[1, 4]"])
