"""Hand-built tissues with known answers (SPEC §2.3, §2.4, §6.7, §6.8) and jit/vmap checks."""

from __future__ import annotations

import itertools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from invariants import assert_trees_equal
from tissue_cases import AT_THRESHOLD, COUNTS, OTHER_BITS, WEIGHT, WINDOW_BITS

from antjax.config import N_INPUTS, TissueConfig
from antjax.controllers.ant import ANTController
from antjax.controllers.protocol import Controller
from antjax.tissue import forward
from antjax.tissue.develop import activation, apply_activation, develop
from antjax.tissue.genome import DECISION, DITCH, DOWN, MOTOR, MOUND, UP, Genome, to_grid
from antjax.tissue.init import init_genome

CFG = TissueConfig()
NX, NY, NZ = CFG.lattice
S = CFG.n_sites
K = 12
BIAS_ONLY = np.zeros(N_INPUTS, bool)
BIAS_ONLY[40] = True

FIRE = dict(kind=DECISION, fn=UP, theta=(0.0, -1.0))  # up(0) = 1: always fires on u = 0
SILENT = dict(kind=DECISION, fn=DOWN, theta=(-1.0, 0.0))  # down(0) = 0: never fires
ON = dict(kind=MOTOR, fn=UP, theta=(0.0, -1.0))  # outputs 1 when active (w = 0 -> x = 0)
OFF = dict(kind=MOTOR, fn=DOWN, theta=(-1.0, 0.0))  # outputs 0


def site(x: int, y: int, z: int) -> int:
    return z * NX * NY + y * NX + x


def build(neurons: dict[tuple[int, int, int], dict]) -> Genome:
    """A genome with the given neurons ({(x, y, z): genes}); unspecified genes are 0 / −1."""
    g = dict(alive=np.zeros(S, bool), kind=np.zeros(S, np.int32), fn=np.zeros(S, np.int32),
             theta=np.zeros((S, 2), np.float32), w=np.zeros((S, 9), np.float32),
             u=np.zeros((S, N_INPUTS), np.float32), conc=np.full(S, 0.5, np.float32),
             radius=np.zeros(S, np.int32), tag=np.full(S, -1, np.int32),
             order=np.arange(K, dtype=np.int32))
    for pos, genes in neurons.items():
        s = site(*pos)
        g["alive"][s] = True
        for name, value in genes.items():
            g[name][s] = value
    return Genome(**{k: jnp.asarray(v) for k, v in g.items()})


_trace = jax.jit(lambda g, s: forward.trace(develop(g, CFG), s))


def run(genome: Genome, inputs=BIAS_ONLY) -> dict[str, np.ndarray]:
    """develop + one control step (jitted once: every hand-built genome has the same shapes)."""
    return {k: np.asarray(v) for k, v in _trace(genome, jnp.asarray(inputs)).items()}


def cube(p, r) -> set[int]:
    return {site(x, y, z) for x, y, z in itertools.product(range(NX), range(NY), range(NZ))
            if max(abs(x - p[0]), abs(y - p[1]), abs(z - p[2])) <= r}


def fill_motor(neurons: dict, genes=None) -> dict:
    """Every site not in ``neurons`` becomes a hidden motor neuron."""
    out = {pos: dict(genes or OFF) for pos in itertools.product(range(NX), range(NY), range(NZ))}
    out.update(neurons)
    return out


def active_set(t) -> set[int]:
    return set(np.nonzero(t["active"])[0].tolist())


def test_lone_field_selects_its_cube():
    t = run(build(fill_motor({(4, 4, 1): dict(FIRE, radius=1)})))
    assert active_set(t) == cube((4, 4, 1), 1) - {site(4, 4, 1)}
    # clipped by the lattice, never below layer 1
    t = run(build(fill_motor({(0, 0, 0): dict(FIRE, radius=2)})))
    assert active_set(t) == cube((0, 0, 0), 2) - {site(0, 0, 0)}
    assert len(cube((0, 0, 0), 2)) == 3 * 3 * 3


def test_two_overlapping_fields_select_exactly_the_overlap():
    t = run(build(fill_motor({(1, 1, 0): dict(FIRE, radius=1, conc=0.5),
                              (3, 1, 0): dict(FIRE, radius=1, conc=0.5)})))
    overlap = cube((1, 1, 0), 1) & cube((3, 1, 0), 1)
    assert active_set(t) == overlap
    assert len(overlap) == 6  # x = 2, y in 0..2, z in 0..1


def test_maximum_is_over_motor_sites_only():
    # A covers only its own (decision) site with the highest concentration; B's cube wins.
    t = run(build(fill_motor({(5, 5, 1): dict(FIRE, radius=0, conc=1.0),
                              (1, 1, 0): dict(FIRE, radius=1, conc=0.3)})))
    assert active_set(t) == cube((1, 1, 0), 1) - {site(1, 1, 0)}


def test_concentration_ties_are_exact():
    """SPEC §6.8: active iff c > 0 and c == c_max, no tolerance."""
    a, b, b2 = (1, 1, 0), (6, 6, 2), (5, 5, 2)
    t = run(build(fill_motor({a: dict(FIRE, radius=1, conc=0.5),
                              b: dict(FIRE, radius=1, conc=0.5)})))
    assert active_set(t) == (cube(a, 1) | cube(b, 1)) - {site(*a), site(*b)}
    # one grid step (1/128) more wins alone
    t = run(build(fill_motor({a: dict(FIRE, radius=1, conc=0.5),
                              b: dict(FIRE, radius=1, conc=0.5 + 1 / 128)})))
    assert active_set(t) == cube(b, 1) - {site(*b)}
    # a sum of two fields, 3/8 + 1/8, ties exactly with a single 1/2
    t = run(build(fill_motor({a: dict(FIRE, radius=1, conc=0.5),
                              b: dict(FIRE, radius=1, conc=0.125),
                              b2: dict(FIRE, radius=1, conc=0.375)})))
    overlap = cube(b, 1) & cube(b2, 1)
    assert active_set(t) == (cube(a, 1) | overlap) - {site(*a), site(*b), site(*b2)}
    # off-grid genes are read on the grid: 0.5·(1 + 5e-7) is 0.5, a tie again
    t = run(build(fill_motor({a: dict(FIRE, radius=1, conc=0.5),
                              b: dict(FIRE, radius=1, conc=0.5 * (1 + 5e-7))})))
    assert active_set(t) == (cube(a, 1) | cube(b, 1)) - {site(*a), site(*b)}


@pytest.mark.parametrize("n", COUNTS)
@pytest.mark.parametrize("fn,theta,want", AT_THRESHOLD)
def test_decision_net_input_exactly_at_threshold(fn, theta, want, n):
    """n input bits on (bias included), u = −0.75 on every bit: x = −0.75 exactly."""
    inputs = np.zeros(N_INPUTS, bool)
    inputs[list(OTHER_BITS[-n:])] = True
    g = build({(7, 7, 2): dict(kind=DECISION, fn=fn, theta=theta, radius=0,
                               u=np.full(N_INPUTS, WEIGHT, np.float32))})
    assert run(g, inputs)["d"][0] == want


@pytest.mark.parametrize("n", COUNTS)
@pytest.mark.parametrize("fn,theta,want", AT_THRESHOLD)
def test_motor_net_input_exactly_at_threshold(fn, theta, want, n):
    """n of the 9 window states on, w = −0.75 on every one: x = −0.75 exactly."""
    inputs = BIAS_ONLY.copy()
    inputs[list(WINDOW_BITS[:n])] = True
    g = build({(1, 1, 1): dict(FIRE, radius=1),
               (1, 1, 0): dict(kind=MOTOR, fn=fn, theta=theta, tag=0,
                               w=np.full(9, WEIGHT, np.float32))})
    t = run(g, inputs)
    assert t["active"][site(1, 1, 0)]
    assert t["state"][site(1, 1, 0)] == want
    assert t["bits"][0] == want


def test_develop_reads_genes_on_the_grid():
    """Off-grid genes are clipped to their range and rounded to the nearest k/128, ties to
    even (SPEC §6.8); on-grid genes are unchanged."""
    x = jnp.asarray([0.3, 1.7, -3.0, 1.5 / 128, 2.5 / 128, -0.5 / 128, 0.1 / 128, 97 / 128])
    np.testing.assert_array_equal(to_grid(x, "w") * 128, [38, 128, -128, 2, 2, 0, 0, 97])
    np.testing.assert_array_equal(to_grid(x, "conc") * 128, [38, 128, 2, 2, 2, 2, 2, 97])
    u = np.zeros(N_INPUTS, np.float32)
    u[[0, 1]] = 0.3, 2 / 128
    g = build({(0, 0, 0): dict(kind=DECISION, fn=UP, theta=(0.1, -0.9), u=u, conc=0.001)})
    ph = develop(g, CFG)
    assert float(ph.dec_u[0, 0]) * 128 == 38 and float(ph.dec_u[0, 1]) * 128 == 2
    assert float(ph.dec_conc[0]) * 128 == 2
    np.testing.assert_array_equal(ph.dec_theta[0] * 128, [13, -115])


@pytest.mark.parametrize("decision", [SILENT, None])
def test_no_active_decision_neuron_means_no_behaviour(decision):
    neurons = {(4, 4, 1): dict(decision, radius=3)} if decision else {}
    t = run(build(fill_motor(neurons, genes=dict(ON, tag=0))))
    assert not t["active"].any() and not t["state"].any() and not t["bits"].any()


def test_inhibited_output_neurons_output_zero_and_do_not_vote():
    # active output tagged 0 in state 0, inhibited output tagged 0 that would be 1
    g = build({(1, 1, 0): dict(FIRE, radius=1), (0, 0, 0): dict(OFF, tag=0),
               (6, 6, 0): dict(ON, tag=0)})
    t = run(g)
    assert active_set(t) == {site(0, 0, 0)}
    assert not t["state"][site(6, 6, 0)]
    assert not t["bits"][0]  # with the inhibited vote it would be a 1-of-2 tie: triggered


@pytest.mark.parametrize("below_active", [False, True])
def test_inhibited_neuron_reads_zero_in_the_layer_above(below_active):
    dec = (4, 5, 1) if below_active else (4, 5, 2)  # r = 1: z in 0..2 or only 1..2
    w = np.zeros(9, np.float32)
    w[4] = 1.0  # centre of the window: the neuron directly below
    g = build({dec: dict(FIRE, radius=1), (5, 5, 0): dict(ON),
               (5, 5, 1): dict(kind=MOTOR, fn=UP, theta=(0.0, 0.5), w=w, tag=1)})
    t = run(g)
    assert t["active"][site(5, 5, 1)]
    assert t["active"][site(5, 5, 0)] == below_active
    assert t["bits"][1] == below_active  # x = 1 > 0.5 if the neuron below is on, else x = 0


@pytest.mark.parametrize("states,triggered", [((1, 0), True), ((1, 1, 0, 0), True),
                                              ((1, 0, 0), False), ((1, 1, 0), True),
                                              ((0,), False), ((1,), True)])
def test_vote_majority_and_ties(states, triggered):
    neurons = {(1, 1, 1): dict(FIRE, radius=2)}
    for i, on in enumerate(states):
        neurons[(i, 0, 0)] = dict(ON if on else OFF, tag=3)
    t = run(build(neurons))
    assert t["active"].sum() == len(states)
    assert t["bits"][3] == triggered
    assert t["bits"].sum() == triggered


def expected_fn(fn: int, t1: float, t2: float, x: float) -> bool:
    """SPEC §2.3 written out literally."""
    lo, hi = min(t1, t2), max(t1, t2)
    if fn == DOWN:
        return not x >= t1
    if fn == UP:
        return not x <= t2
    if fn == DITCH:
        return not (lo <= x < hi)
    return lo < x <= hi


XS = (-0.5, 0.25, 0.5, 0.75, 1.0, -1.0, 0.0, 0.7421875)
THETAS = ((0.25, 0.75), (0.75, 0.25), (0.5, 0.5))
CASES = list(itertools.product((DOWN, UP, DITCH, MOUND), THETAS, XS))


def test_activation_encoding_matches_spec():
    fn = jnp.asarray([c[0] for c in CASES], jnp.int32)
    theta = jnp.asarray([c[1] for c in CASES], jnp.float32)
    x = jnp.asarray([c[2] for c in CASES], jnp.float32)
    act, inv = activation(fn, theta)
    want = [expected_fn(f, t1, t2, xx) for f, (t1, t2), xx in CASES]
    for n in (1.0, 7.0, 41.0):  # x = (n·x) / n, compared without dividing
        got = np.asarray(apply_activation(n * x, jnp.float32(n), act, inv))
        assert got.tolist() == want, n
    # spot checks: at, below and above each threshold
    assert expected_fn(DOWN, 0.25, 0, 0.25) is False and expected_fn(DOWN, 0.25, 0, 0.2) is True
    assert expected_fn(UP, 0, 0.75, 0.75) is False and expected_fn(UP, 0, 0.75, 0.8) is True
    assert expected_fn(DITCH, 0.25, 0.75, 0.25) is False
    assert expected_fn(DITCH, 0.25, 0.75, 0.75) is True
    assert expected_fn(MOUND, 0.25, 0.75, 0.25) is False
    assert expected_fn(MOUND, 0.25, 0.75, 0.75) is True


@pytest.mark.parametrize("fn", [DOWN, UP, DITCH, MOUND])
@pytest.mark.parametrize("theta", THETAS)
def test_activation_through_the_tissue(fn, theta):
    """Decision net = u[40] and motor net = w[centre] when only the bias bit is on."""
    for x in XS:
        u = np.zeros(N_INPUTS, np.float32)
        u[40] = x
        w = np.zeros(9, np.float32)
        w[4] = x  # motor at (0, 5, 0) sits right above sensor bit 40 = (0, 5)
        g = build({(7, 7, 2): dict(kind=DECISION, fn=fn, theta=theta, u=u, radius=0),
                   (1, 5, 0): dict(FIRE, radius=1),
                   (0, 5, 0): dict(kind=MOTOR, fn=fn, theta=theta, w=w)})
        t = run(g)
        want = expected_fn(fn, *theta, x)
        assert t["d"][1] == want, (fn, theta, x)  # slot 1: site (7, 7, 2) has the higher index
        assert t["active"][site(0, 5, 0)]
        assert t["state"][site(0, 5, 0)] == want, (fn, theta, x)


def test_window_reads_sensor_bits_and_averages_over_on_states():
    w = np.arange(1, 10, dtype=np.float32) / 16  # w[j] = (j + 1) / 16
    inputs = BIAS_ONLY.copy()
    inputs[[0, 9, 18]] = True  # window positions j = 0, 4, 8 of site (1, 1): net = 15/16 / 3
    for theta1, want in ((0.3125, False), (0.3125 + 1 / 128, True)):
        g = build({(2, 2, 1): dict(FIRE, radius=1),
                   (1, 1, 0): dict(kind=MOTOR, fn=DOWN, theta=(theta1, 0.0), w=w)})
        assert run(g, inputs)["state"][site(1, 1, 0)] == want


def test_layer_above_reads_motor_states_not_decision_neurons():
    w = np.zeros(9, np.float32)
    w[0], w[8], w[1] = 0.25, 0.5, 1.0  # (0,0,0) output on, (2,2,0) hidden on, (1,0,0) decision
    for theta1, want in ((0.375 + 1 / 128, True), (0.375, False)):  # net = 0.75 / 2
        g = build({(1, 0, 0): dict(FIRE, radius=2), (0, 0, 0): dict(ON, tag=5),
                   (2, 2, 0): dict(ON), (1, 1, 1): dict(kind=MOTOR, fn=DOWN, theta=(theta1, 0),
                                                        w=w, tag=2)})
        t = run(g)
        assert t["state"][site(0, 0, 0)] and t["state"][site(2, 2, 0)]
        assert t["state"][site(1, 1, 1)] == want
        assert t["bits"][2] == want and t["bits"][5]


@pytest.mark.parametrize("fn,theta,want", [(UP, (0.0, -0.5), True), (DOWN, (0.5, 0.0), True),
                                           (DOWN, (0.0, 0.0), False), (MOUND, (-0.1, 0.0), True)])
def test_all_zero_window_still_applies_fn_at_zero(fn, theta, want):
    g = build({(4, 6, 1): dict(FIRE, radius=1),
               (4, 7, 0): dict(kind=MOTOR, fn=fn, theta=theta, w=np.ones(9, np.float32))})
    t = run(g)  # window of (4, 7) covers sensor rows 6..8: always 0
    assert t["active"][site(4, 7, 0)]
    assert t["state"][site(4, 7, 0)] == want


_init = jax.jit(jax.vmap(lambda k: init_genome(k, CFG, K)))


def _population(n):
    return _init(jax.random.split(jax.random.key(7), n))


def test_disable_jit_agrees_small():
    """The small jit vs ``jax.disable_jit`` check of every CI run: develop and two control
    steps of one genome, op by op (~10 s, nearly all of it first-call dispatch of each op);
    ``test_jit_vmap_and_disable_jit_agree`` (slow) does a population and more inputs."""
    g = jax.tree_util.tree_map(lambda a: a[1], _population(3))
    inputs = jax.random.bernoulli(jax.random.key(3), 0.3, (2, N_INPUTS)).at[..., 40].set(True)

    def run(g, inputs):
        ph = develop(g, CFG)
        return [forward.control_step(ph, inputs[r]) for r in range(2)]

    fast = jax.jit(run)(g, inputs)
    with jax.disable_jit():
        slow = run(g, inputs)
    assert_trees_equal(fast, slow, "jit vs disable_jit")
    assert any(bool(a.any()) for _, a in fast)  # some motor neuron is active


@pytest.mark.slow  # ~20 s of op-by-op execution; `pytest -m slow`
def test_jit_vmap_and_disable_jit_agree():
    pop = _population(3)
    inputs = jax.random.bernoulli(jax.random.key(3), 0.3, (3, 5, N_INPUTS)).at[..., 40].set(True)

    def step_all(pop, inputs):
        ph = jax.vmap(lambda g: develop(g, CFG))(pop)
        return jax.vmap(jax.vmap(forward.control_step, (None, 0)))(ph, inputs)

    bits, active = jax.jit(step_all)(pop, inputs)
    assert bits.shape == (3, 5, K) and active.shape == (3, 5, S)
    assert bits.any() and active.any()
    with jax.disable_jit():  # one genome, op by op (same shapes each call: compiled once)
        g = jax.tree_util.tree_map(lambda a: a[1], pop)
        ph = develop(g, CFG)
        for r in range(3):
            b, a = forward.control_step(ph, inputs[1, r])
            np.testing.assert_array_equal(b, bits[1, r])
            np.testing.assert_array_equal(a, active[1, r])

    ph = jax.jit(jax.vmap(lambda g: develop(g, CFG)))(pop)
    by_act = jax.jit(jax.vmap(forward.act))(ph, inputs)
    by_pop = jax.jit(forward.act_population)(ph, inputs)
    np.testing.assert_array_equal(by_act, bits)
    np.testing.assert_array_equal(by_pop, bits)
    # scenario x robot leading axes
    nested = jax.jit(jax.vmap(forward.act))(ph, inputs.reshape(3, 5, 1, N_INPUTS))
    np.testing.assert_array_equal(nested[:, :, 0], bits)


def test_ant_controller_protocol():
    ctl = ANTController(CFG, K)
    assert isinstance(ctl, Controller)
    g = jax.tree_util.tree_map(lambda a: a[0], _population(1))
    ph = jax.jit(ctl.develop)(g)
    inputs = jnp.asarray(BIAS_ONLY)
    bits = jax.jit(ctl.act)(ph, inputs)
    assert bits.shape == (K,)
    np.testing.assert_array_equal(ctl.behaviour_order(g), np.arange(K))
    desc = ctl.describe(g)
    assert int(desc["neurons"]) == int(g.alive.sum())
    assert int(desc["decision"]) <= CFG.max_decision
    pop_ph = jax.tree_util.tree_map(lambda a: a[None], ph)
    out = jax.jit(lambda p, i: ctl.act_population(p, i))(pop_ph, inputs[None, None])
    np.testing.assert_array_equal(out[0, 0], bits)
    prim = ANTController(CFG, 20, evolve_order=True)
    order = np.asarray(jax.jit(lambda k: prim.behaviour_order(prim.init(k)))(jax.random.key(1)))
    assert sorted(order.tolist()) == list(range(20))
