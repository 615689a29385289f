"""Co-evolution of task cues: the JAX line painter, the [cues] config, CuedController's
operators and world, per-individual evaluation, and a whole cued run (resume, champion)."""

from __future__ import annotations

import dataclasses
import functools
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from invariants import assert_rollout_invariants, assert_trees_equal

from antjax.config import CueConfig, FixedConfig, WorldConfig, load_run, to_toml
from antjax.controllers.ant import ANTController
from antjax.controllers.cued import CuedController, CuedGenome
from antjax.controllers.fixed import FCController
from antjax.evolve import champion, registry
from antjax.evolve import run as runs
from antjax.evolve.evaluate import evaluate
from antjax.world import layout
from antjax.world.layout import BLUE, FLOOR, ORANGE, RED, paint_colours, partition_lines
from antjax.world.state import WorldParams

WORLD = WorldConfig(timesteps=40, n_resources=20)
PARAMS = WorldParams.from_config(WORLD)
FC = FCController(FixedConfig(init_size=(4, 12), max_neurons=12), WORLD.n_behaviours)
CUES = CueConfig(evolve=True)
CUED = CuedController.for_world(FC, CUES, WORLD)
# every evaluation: P 4, S 3
PLAIN = jax.jit(jax.vmap(FC.init))(jax.random.split(jax.random.key(7), 4))
N = 4000  # genomes of the distribution tests


@dataclasses.dataclass(frozen=True)
class Tag:
    """A stand-in inner controller whose genome is one int (cheap to compile at P = N): the
    distribution tests look at the cue genes only, and see what the inner operators did."""

    n_behaviours: int = 12

    def init(self, key):
        return jax.random.randint(key, (), 0, 1 << 20)

    def mutate(self, key, g):
        return g + 1

    def crossover(self, key, a, b):
        return a - b

    def describe(self, g):
        return {"neurons": g}


TAGGED = CuedController.for_world(Tag(), CUES, WORLD)


def masks(width, height, cols, rows):
    return (np.isin(np.arange(width), cols), np.isin(np.arange(height), rows))


def painted(width, height, origin, size, cols, rows):
    return np.asarray(layout.paint_lines(width, height, origin, size,
                                         *masks(width, height, cols, rows)))


def numpy_lines(cols, rows):
    """The default 20 × 20 layout with BLUE lines at ``cols`` / ``rows``, painted in NumPy as
    ``paint_colours`` paints template lines (lines, perimeter, dumping area)."""
    colour = np.zeros((20, 20), np.int8)
    colour[1:19, list(cols)] = BLUE
    colour[list(rows), 1:19] = BLUE
    lines = colour == BLUE
    base = paint_colours(20, 20, (7, 7), 6, 1)
    lines[7:13, 7:13] = False
    return np.where(lines, np.int8(BLUE), base)


def genome(inner, beacon, cols=(), col_on=None, rows=(), row_on=None, slots=3):
    """A CuedGenome with the given cue genes (slots padded with off lines at position 1)."""
    def pad(pos, on):
        on = [True] * len(pos) if on is None else list(on)
        return (jnp.asarray(list(pos) + [1] * (slots - len(pos)), jnp.int32),
                jnp.asarray(on + [False] * (slots - len(on)), bool))

    c, c_on = pad(cols, col_on)
    r, r_on = pad(rows, row_on)
    return CuedGenome(controller=inner, beacon=jnp.asarray(beacon, jnp.int32), cols=c,
                      col_on=c_on, rows=r, row_on=r_on)


def stack(genomes):
    return jax.tree_util.tree_map(lambda *a: jnp.stack(a), *genomes)


def take(tree, i):
    return jax.tree_util.tree_map(lambda a: a[i], tree)


@functools.cache
def cue_ops(c: CuedController):
    return (jax.jit(jax.vmap(c.init)), jax.jit(jax.vmap(c.mutate)),
            jax.jit(jax.vmap(c.crossover)))


@pytest.fixture(scope="module")
def pop():
    return cue_ops(TAGGED)[0](jax.random.split(jax.random.key(0), N))


# --- painter ---------------------------------------------------------------------------------

@pytest.mark.parametrize("partitions", [4, 16])
@pytest.mark.parametrize("geometry", [(20, 20, (7, 7), 6), (23, 17, (3, 9), 4)])
def test_painter_equals_numpy_template_lines(partitions, geometry):
    w, h, origin, size = geometry
    cols, rows = partition_lines(w, h, partitions)
    np.testing.assert_array_equal(painted(w, h, origin, size, cols, rows),
                                  paint_colours(w, h, origin, size, partitions))
    np.testing.assert_array_equal(painted(w, h, origin, size, [], []),
                                  paint_colours(w, h, origin, size, 1))


def test_painter_hand_cases():
    w = h = 12
    base = paint_colours(w, h, (4, 4), 4, 1)
    # Lines on the perimeter columns / rows are not painted; lines through the dump only
    # outside it; adjacent lines are two lines.
    colour = painted(w, h, (4, 4), 4, [0, 11, 5, 2, 3], [0, 6])
    expect = base.copy()
    for c in (2, 3, 5):
        expect[1:h - 1, c] = BLUE
    expect[6, 1:w - 1] = BLUE
    expect[4:8, 4:8] = base[4:8, 4:8]
    np.testing.assert_array_equal(colour, expect)
    assert (colour[0] == ORANGE).all() and (colour[:, -1] == ORANGE).all()
    assert colour[5, 5] == RED and colour[6, 6] == RED and colour[4, 5] == BLUE
    assert colour[6, 9] == BLUE and colour[1, 5] == BLUE and colour[9, 9] == FLOOR
    # A slot that is off paints nothing; two on slots at one column paint one line.
    m = layout.line_mask(jnp.array([3, 3, 7]), jnp.array([True, True, False]), w)
    assert np.flatnonzero(np.asarray(m)).tolist() == [3]


# --- config ----------------------------------------------------------------------------------

@pytest.mark.parametrize("override, message", [
    ("cues.max_lines=16", "cues.max_lines = 16 is not allowed: must be in [0, 15]"),
    ("cues.beacon_margin=-1", "cues.beacon_margin = -1 is not allowed: must be in [0, inf]"),
    ("cues.p_mutation=1.5", "cues.p_mutation = 1.5 is not allowed: must be in [0.0, 1.0]"),
    ("cues.evolve=1", "cues.evolve = 1 is not allowed: must be true or false"),
    ('cues.init="best"', "cues.init = 'best' is not allowed"),
    ("cues.layout_seed=-2", "cues.layout_seed = -2 is not allowed"),
])
def test_cue_config_errors(override, message):
    with pytest.raises(ValueError) as err:
        load_run(None, [override])
    assert message in str(err.value)


@pytest.mark.parametrize("extra, word", [(["controller=neat"], "NEAT"),
                                         (["algorithm=es"], "ES")])
def test_cue_evolution_refused_with_neat_and_es(extra, word):
    with pytest.raises(ValueError, match=r"cues\.evolve = True is not allowed") as err:
        load_run(None, ["cues.evolve=true"] + extra)
    assert word in str(err.value)
    load_run(None, extra)  # fixed cues stay fine


def test_cue_config_defaults_and_round_trip(tmp_path):
    run = load_run(None, [])
    assert run.cues == CueConfig() and not run.cues.evolve
    assert (run.cues.beacon_margin, run.cues.max_lines, run.cues.p_mutation) == (3, 3, 0.1)
    assert isinstance(registry.make_controller(run), ANTController)
    cued = load_run(None, ["cues.evolve=true", "cues.max_lines=5", "controller=pc"])
    path = tmp_path / "c.toml"
    path.write_text(to_toml(cued.to_dict()))
    assert load_run(path) == cued
    c = registry.make_controller(cued)
    assert isinstance(c, CuedController) and c.inner.partial and c.cues.max_lines == 5
    assert c.dump_box == (7, 7, 13, 13)
    with pytest.raises(ValueError, match="unknown key cues.lines"):
        load_run(None, ["cues.lines=2"])


# --- operators -------------------------------------------------------------------------------

def in_ranges(c: CuedController, g: CuedGenome):
    (xl, xh), (yl, yh) = c.beacon_box
    b, cols, rows = np.asarray(g.beacon), np.asarray(g.cols), np.asarray(g.rows)
    assert b.dtype == cols.dtype == rows.dtype == np.int32
    assert (b[..., 0] >= xl).all() and (b[..., 0] <= xh).all()
    assert (b[..., 1] >= yl).all() and (b[..., 1] <= yh).all()
    assert ((cols >= 1) & (cols <= c.width - 2)).all()
    assert ((rows >= 1) & (rows <= c.height - 2)).all()


def test_beacon_box():
    assert CUED.beacon_box == ((4, 16), (4, 16))
    wide = dataclasses.replace(CUED, cues=CueConfig(beacon_margin=9))
    assert wide.beacon_box == ((0, 20), (0, 20))
    assert dataclasses.replace(CUED, cues=CueConfig(beacon_margin=0)).beacon_box == \
        ((7, 13), (7, 13))


def test_init_draws_uniform_cues(pop):
    in_ranges(TAGGED, pop)
    b = np.asarray(pop.beacon)
    assert set(b[:, 0].tolist()) == set(range(4, 17)) == set(b[:, 1].tolist())
    assert set(np.asarray(pop.cols).ravel().tolist()) == set(range(1, 19))
    assert set(np.asarray(pop.rows).ravel().tolist()) == set(range(1, 19))
    on = np.concatenate([np.asarray(pop.col_on).ravel(), np.asarray(pop.row_on).ravel()])
    assert abs(on.mean() - 0.5) < 0.02
    assert abs(b.mean() - 10) < 0.2
    # The controller part is the inner controller's genome for the same key.
    key = jax.random.key(3)
    assert_trees_equal(CUED.init(key).controller, FC.init(key))
    in_ranges(CUED, CUED.init(key))
    wide = dataclasses.replace(TAGGED, cues=CueConfig(beacon_margin=40, max_lines=0))
    g = cue_ops(wide)[0](jax.random.split(jax.random.key(1), 2000))
    in_ranges(wide, g)
    assert g.cols.shape == g.row_on.shape == (2000, 0)
    bw = np.asarray(g.beacon)
    assert bw.min() == 0 and bw.max() == 20


def changed(a, b):
    """Per cue gene: bool arrays, True where b differs from a."""
    return {name: np.asarray(getattr(a, name)) != np.asarray(getattr(b, name))
            for name in ("beacon", "cols", "col_on", "rows", "row_on")}


def test_mutation_rate_and_ranges(pop):
    c = dataclasses.replace(TAGGED, cues=CueConfig(p_mutation=0.25))
    child = cue_ops(c)[1](jax.random.split(jax.random.key(2), N), pop)
    in_ranges(c, child)
    ch = changed(pop, child)
    for name in ("col_on", "row_on"):  # every hit flips
        assert abs(ch[name].mean() - 0.25) < 0.015
    for name in ("beacon", "cols", "rows"):  # a hit at a range end may be clipped to no move
        assert 0.2 < ch[name].mean() < 0.25
    steps = np.abs(np.asarray(child.cols) - np.asarray(pop.cols))
    assert set(steps.ravel().tolist()) == {0, 1, 2}
    assert (steps[steps > 0] == 1).mean() == pytest.approx(0.5, abs=0.04)
    np.testing.assert_array_equal(np.asarray(child.controller), np.asarray(pop.controller) + 1)
    # p = 1 flips every on-bit and moves every position except those at a range end that
    # step outwards (1/18 of the line positions: at 1 or 18, half the steps leave the range).
    every = cue_ops(dataclasses.replace(TAGGED, cues=CueConfig(p_mutation=1.0)))[1](
        jax.random.split(jax.random.key(4), N), pop)
    ch = changed(pop, every)
    assert ch["col_on"].all() and ch["row_on"].all()
    assert ch["cols"].mean() == pytest.approx(1 - 1 / 18, abs=0.01)
    # FC inside: the controller part is exactly the inner mutation with the same key, and
    # p = 0 changes no cue gene.
    key, g = jax.random.key(3), genome(take(PLAIN, 0), (6, 12), cols=[1, 18], rows=[5])
    still = dataclasses.replace(CUED, cues=CueConfig(p_mutation=0.0)).mutate(key, g)
    assert_trees_equal(still.controller, FC.mutate(key, g.controller))
    assert not any(v.any() for v in changed(g, still).values())


def test_crossover_takes_whole_units(pop):
    a = pop
    b = dataclasses.replace(  # every cue gene differs from a's
        pop, beacon=jnp.where(pop.beacon < 10, pop.beacon + 1, pop.beacon - 1),
        cols=jnp.where(pop.cols < 10, pop.cols + 1, pop.cols - 1), col_on=~pop.col_on,
        rows=jnp.where(pop.rows < 10, pop.rows + 1, pop.rows - 1), row_on=~pop.row_on,
        controller=pop.controller + 7)
    child = cue_ops(TAGGED)[2](jax.random.split(jax.random.key(5), N), a, b)
    in_ranges(TAGGED, child)
    np.testing.assert_array_equal(np.asarray(child.controller), -7)
    from_b = {name: np.asarray(getattr(child, name)) == np.asarray(getattr(b, name))
              for name in ("beacon", "cols", "col_on", "rows", "row_on")}
    from_a = {name: np.asarray(getattr(child, name)) == np.asarray(getattr(a, name))
              for name in from_b}
    assert all((from_a[n] ^ from_b[n]).all() for n in from_b)
    assert (from_b["beacon"][:, 0] == from_b["beacon"][:, 1]).all()  # the beacon is one unit
    assert (from_b["cols"] == from_b["col_on"]).all() and (from_b["rows"] == from_b["row_on"]).all()
    for n in ("beacon", "cols", "rows"):
        assert abs(from_b[n].mean() - 0.5) < 0.02
    # Units are independent: a slot's source does not predict the beacon's.
    assert abs((from_b["cols"][:, 0] == from_b["beacon"][:, 0]).mean() - 0.5) < 0.03
    key = jax.random.key(6)
    ga, gb = genome(take(PLAIN, 0), (4, 4)), genome(take(PLAIN, 1), (16, 16))
    assert_trees_equal(CUED.crossover(key, ga, gb).controller,
                       FC.crossover(key, ga.controller, gb.controller))


def test_describe_reports_lines_and_beacon():
    g = genome(take(PLAIN, 0), (5, 14), cols=[3, 3, 9], col_on=[True, True, False],
               rows=[4], row_on=[True])
    d = CUED.describe(g)
    assert {k: int(d[k]) for k in ("lines", "beacon_x", "beacon_y")} == \
        {"lines": 3, "beacon_x": 5, "beacon_y": 14}
    assert all(d[k].dtype == jnp.int32 for k in ("lines", "beacon_x", "beacon_y"))
    inner = FC.describe(g.controller)
    assert {k: int(d[k]) for k in inner} == {k: int(v) for k, v in inner.items()}
    assert CUED.cue_layout(g) == {"beacon": [5, 14], "columns": [3], "rows": [4]}


def test_world_paints_the_genome_cues():
    g = genome(take(PLAIN, 0), (4, 15), cols=[3, 12, 3], col_on=[True, True, False],
               rows=[10, 17], row_on=[False, True])
    params = dataclasses.replace(PARAMS, beacon_on=jnp.asarray(False))
    w = jax.jit(CUED.world)(params, g)
    np.testing.assert_array_equal(np.asarray(w.colour), numpy_lines([3, 12], [17]))
    assert w.colour.dtype == jnp.int8
    assert np.asarray(w.beacon).tolist() == [4, 15] and w.beacon.dtype == jnp.int32
    assert not bool(w.beacon_on)
    np.testing.assert_array_equal(np.asarray(w.dump_box), np.asarray(PARAMS.dump_box))
    # The 4 × 4 template is one cue genome.
    g16 = genome(g.controller, (10, 10), cols=[5, 10, 15], rows=[15, 5, 10])
    np.testing.assert_array_equal(np.asarray(CUED.world(PARAMS, g16).colour),
                                  paint_colours(20, 20, (7, 7), 6, 16))
    with pytest.raises(ValueError, match="20 x 20"):
        CUED.world(plain_params(width=24), g)


# --- evaluation ------------------------------------------------------------------------------

KEYS = jax.random.split(jax.random.key(11), 3)
score = jax.jit(evaluate, static_argnums=0)


def plain_params(partitions=1, beacon=(10, 10), colour=None, **world):
    params = WorldParams.from_config(dataclasses.replace(WORLD, partitions=partitions,
                                                         beacon=beacon, **world))
    return params if colour is None else dataclasses.replace(params, colour=jnp.asarray(colour))


def row(scores, i):
    return {k: np.asarray(v)[i] for k, v in scores.items()}


def test_fixed_cue_genes_score_like_the_plain_controller():
    cols, rows = partition_lines(20, 20, 16)
    # Lines off and the default beacon: the fixed layout of partitions = 1.
    got = score(CUED, PARAMS, stack([genome(take(PLAIN, i), (10, 10)) for i in range(4)]), KEYS)
    want = score(FC, plain_params(), PLAIN, KEYS)
    assert_trees_equal(got, want, "cued (fixed cues) vs plain scores")
    assert float(np.asarray(got["attempted"]).sum()) > 0
    # The 4 × 4 template's lines: the fixed layout of partitions = 16.
    got = score(CUED, PARAMS, stack([genome(take(PLAIN, i), (10, 10), cols=cols, rows=rows)
                                     for i in range(4)]), KEYS)
    want = score(FC, plain_params(16), PLAIN, KEYS)
    assert_trees_equal(got, want, "cued (16-partition lines) vs plain scores")


@pytest.mark.parametrize("partitions", [1, 4, 16])
def test_designed_start_scores_like_the_plain_controller_in_the_designed_world(partitions):
    world = dataclasses.replace(WORLD, partitions=partitions)
    cued = CuedController.for_world(FC, CueConfig(evolve=True, init="designed"), world)
    pop = jax.jit(jax.vmap(cued.init))(jax.random.split(jax.random.key(7), 4))
    assert_trees_equal(pop.controller, PLAIN, "designed start keeps the plain controllers")
    layouts = {json.dumps(cued.cue_layout(take(pop, i))) for i in range(4)}
    cols, rows = partition_lines(20, 20, partitions)
    assert layouts == {json.dumps({"beacon": [10, 10], "columns": cols, "rows": rows})}
    got = score(cued, PARAMS, pop, KEYS)
    want = score(FC, plain_params(partitions), PLAIN, KEYS)
    assert_trees_equal(got, want, f"designed start vs plain, {partitions} partitions")


def test_designed_start_needs_a_slot_per_partition_line():
    with pytest.raises(ValueError, match="cues.max_lines = 2 is not allowed: must be >= 3"):
        load_run(None, ["cues.evolve=true", 'cues.init="designed"', "cues.max_lines=2",
                        "world.partitions=16"])


def test_a_layout_seed_gives_one_layout_that_p_mutation_0_keeps():
    cued = CuedController.for_world(FC, CueConfig(evolve=True, layout_seed=5, p_mutation=0.0),
                                    WORLD)
    pop = jax.jit(jax.vmap(cued.init))(jax.random.split(jax.random.key(7), 6))
    first = cued.cue_layout(take(pop, 0))
    assert all(cued.cue_layout(take(pop, i)) == first for i in range(6))
    other = CuedController.for_world(FC, CueConfig(evolve=True, layout_seed=6), WORLD)
    assert other.cue_layout(take(jax.vmap(other.init)(jax.random.split(jax.random.key(7), 1)),
                                 0)) != first
    keys = jax.random.split(jax.random.key(3), 6)
    children = jax.jit(jax.vmap(cued.crossover))(keys, pop, jax.tree_util.tree_map(
        lambda a: a[::-1], pop))
    children = jax.jit(jax.vmap(cued.mutate))(keys, children)
    assert all(cued.cue_layout(take(children, i)) == first for i in range(6))
    assert any(not np.array_equal(a, b) for a, b in zip(  # the controllers did change
        jax.tree_util.tree_leaves(children.controller), jax.tree_util.tree_leaves(pop.controller),
        strict=True))


def test_each_individual_is_scored_in_its_own_world():
    cues = [((10, 10), [], []), ((4, 16), [3], [14, 15]), ((16, 5), [], [2]),
            ((13, 7), [9, 10], [])]
    got = score(CUED, PARAMS, stack([genome(take(PLAIN, i), b, cols=c, rows=r)
                                     for i, (b, c, r) in enumerate(cues)]), KEYS)
    default = score(FC, plain_params(), PLAIN, KEYS)
    sensitive = 0
    for i, (beacon, cols, rows) in enumerate(cues):
        want = score(FC, plain_params(beacon=beacon, colour=numpy_lines(cols, rows)), PLAIN, KEYS)
        assert row(got, i) == row(want, i)
        sensitive += bool(i) and row(default, i) != row(want, i)
    assert sensitive >= 2  # the check has teeth: these individuals score otherwise by default


# --- a whole run -----------------------------------------------------------------------------

TINY = ["cues.evolve=true", "controller=fc", "fixed.init_size=[4, 12]", "fixed.max_neurons=12",
        "ga.population=8", "evaluation.scenarios=2", "world.timesteps=30", "ga.checkpoint_every=1",
        "evaluation.held_out=2", "world.n_resources=20", "world.n_robots=1"]


def test_cued_run_resumes_and_its_champion_shows_its_cues(tmp_path, monkeypatch):
    run = load_run(None, TINY)
    straight = runs.start(run, tmp_path / "a", 2, progress=None)
    runs.start(run, tmp_path / "b", 1, progress=None)
    resumed = runs.resume(tmp_path / "b", 2, progress=None)
    assert isinstance(straight.population, CuedGenome)
    assert_trees_equal(straight, resumed, "resumed vs straight cued run")
    rows, again = ([{k: v for k, v in json.loads(line).items() if k != "seconds"}
                    for line in (tmp_path / f / "metrics.jsonl").read_text().splitlines()]
                   for f in ("a", "b"))
    assert rows == again and len(rows) == 3
    assert {"best_lines", "mean_lines", "best_beacon_x", "mean_beacon_y"} <= set(rows[-1])

    cued, best = registry.make_controller(run), straight.best
    cues = cued.cue_layout(best)
    report = champion.evaluate_champion(tmp_path / "a", 2, beacon_on=False)
    assert report["cues"] == cues and report["world"]["beacon_on"] is False
    # The render draws the champion's own world: its lines and its beacon.
    drawn = []
    for name in ("render_gif", "render_png"):
        original = getattr(champion.render, name)
        monkeypatch.setattr(champion.render, name, lambda params, *a, f=original, **k:
                            drawn.append(params) or f(params, *a, **k))
    params, traj, m = champion.champion_episode(tmp_path / "a")  # in its own world
    assert_rollout_invariants(traj, width=20, height=20, n_resources=20, capacity=1, metrics=m)
    out = champion.render_champion(tmp_path / "a", tmp_path / "ep.gif", every=10)
    assert (tmp_path / "ep.gif").stat().st_size > 0 and (tmp_path / "ep.png").stat().st_size > 0
    assert out["scenario"] == 0 and len(drawn) == 2
    for params in drawn:
        assert np.asarray(params.beacon).tolist() == cues["beacon"]
        np.testing.assert_array_equal(np.asarray(params.colour),
                                      np.asarray(cued.world(PARAMS, best).colour))
