"""Hand-built tissues checked against the NumPy reference, answers worked out from SPEC §2.3–2.4,
§6.7 and §6.8. Sites are given as (x, y, z) with z the tissue index 0..2 (lattice layers 1..3)."""

import itertools

import numpy as np
import pytest
from tissue_cases import AT_THRESHOLD, COUNTS, OTHER_BITS, WEIGHT, WINDOW_BITS

from antjax.config import N_INPUTS, TissueConfig
from antjax.reference import tissue as ref
from antjax.reference.tissue import DECISION, DITCH, DOWN, MOTOR, MOUND, UP

CFG = TissueConfig()
NX, NY, NZ = CFG.lattice
BIAS = N_INPUTS - 1


def units(value: float) -> int:
    """A value in grid units of 1/128 (SPEC §6.8), rounded to the nearest."""
    return round(value * 128)


def site(x: int, y: int, z: int) -> int:
    """Site index of (x, y, tissue index z)."""
    return z * NX * NY + y * NX + x


def empty_genome(n_behaviours: int = 12) -> dict:
    """A genome with every site empty."""
    s = CFG.n_sites
    return {
        "alive": np.zeros(s, dtype=bool),
        "kind": np.zeros(s, dtype=np.int32),
        "fn": np.zeros(s, dtype=np.int32),
        "theta": np.zeros((s, 2), dtype=np.float32),
        "w": np.zeros((s, 9), dtype=np.float32),
        "u": np.zeros((s, N_INPUTS), dtype=np.float32),
        "conc": np.zeros(s, dtype=np.float32),
        "radius": np.zeros(s, dtype=np.int32),
        "tag": np.full(s, -1, dtype=np.int32),
        "order": np.arange(n_behaviours, dtype=np.int32),
    }


def add_decision(g: dict, xyz: tuple, conc: float, radius: int, fires: bool = True) -> None:
    """A decision neuron with zero weights (net input 0): DOWN with θ1 = ±0.5 fires or not."""
    s = site(*xyz)
    g["alive"][s], g["kind"][s], g["fn"][s] = True, DECISION, DOWN
    g["theta"][s] = (0.5 if fires else -0.5, 0.0)
    g["conc"][s], g["radius"][s] = conc, radius


def add_motor(g: dict, xyz: tuple, fn: int = DOWN, theta: tuple = (0.5, 0.0),
              w: dict | None = None, tag: int = -1) -> None:
    """A motor neuron; ``w`` maps window offsets (dx, dy) to weights (others 0). By default it
    outputs 1 on an all-zero window (DOWN, θ1 = 0.5)."""
    s = site(*xyz)
    g["alive"][s], g["kind"][s], g["fn"][s], g["tag"][s] = True, MOTOR, fn, tag
    g["theta"][s] = theta
    for (dx, dy), weight in (w or {}).items():
        g["w"][s, 3 * (dy + 1) + (dx + 1)] = weight


def fill_motors(g: dict) -> None:
    """Put a default motor neuron on every empty site."""
    for x, y, z in itertools.product(range(NX), range(NY), range(NZ)):
        if not g["alive"][site(x, y, z)]:
            add_motor(g, (x, y, z))


def bias_only() -> np.ndarray:
    """The input vector with only the bias bit on."""
    inputs = np.zeros(N_INPUTS, dtype=bool)
    inputs[BIAS] = True
    return inputs


def cube(lo: tuple, hi: tuple) -> set:
    """Site indices of the box lo..hi (inclusive) in (x, y, z)."""
    ranges = (range(a, b + 1) for a, b in zip(lo, hi, strict=True))
    return {site(x, y, z) for x, y, z in itertools.product(*ranges)}


def active_set(g: dict, inputs: np.ndarray | None = None) -> set:
    _, active = ref.control_step(g, CFG, bias_only() if inputs is None else inputs)
    return set(np.flatnonzero(active).tolist())


# ---------------------------------------------------------------------------------- activation

@pytest.mark.parametrize(("fn", "theta", "x", "expected"), [
    # down uses only θ1: 0 iff x ≥ θ1
    (DOWN, (0.3, -0.9), 0.3, 0), (DOWN, (0.3, -0.9), 0.2, 1), (DOWN, (0.3, -0.9), 0.4, 0),
    # up uses only θ2: 0 iff x ≤ θ2
    (UP, (0.9, 0.3), 0.3, 0), (UP, (0.9, 0.3), 0.2, 0), (UP, (0.9, 0.3), 0.4, 1),
    # ditch, thresholds in either order: 0 on [lo, hi)
    (DITCH, (0.5, -0.2), -0.3, 1), (DITCH, (0.5, -0.2), -0.2, 0), (DITCH, (0.5, -0.2), 0.0, 0),
    (DITCH, (0.5, -0.2), 0.5, 1), (DITCH, (0.5, -0.2), 0.6, 1), (DITCH, (-0.2, 0.5), -0.2, 0),
    # mound: 1 on (lo, hi]
    (MOUND, (0.5, -0.2), -0.3, 0), (MOUND, (0.5, -0.2), -0.2, 0), (MOUND, (0.5, -0.2), 0.0, 1),
    (MOUND, (0.5, -0.2), 0.5, 1), (MOUND, (0.5, -0.2), 0.6, 0), (MOUND, (-0.2, 0.5), 0.5, 1),
    # equal thresholds: the ditch interval and the mound interval are empty
    (DITCH, (0.1, 0.1), 0.1, 1), (MOUND, (0.1, 0.1), 0.1, 0),
])
def test_activation_at_below_above_thresholds(fn, theta, x, expected):
    theta1, theta2 = (units(t) for t in theta)
    for n in (1, 7):  # x = (n·x) / n
        assert ref.activation(fn, n * units(x), n, theta1, theta2) == expected


@pytest.mark.parametrize("n", COUNTS)
@pytest.mark.parametrize(("fn", "theta", "expected"), AT_THRESHOLD)
def test_net_input_exactly_at_threshold(fn, theta, expected, n):
    """Decision (n input bits on, u = −0.75 on every bit) and motor (n of 9 window states on,
    w = −0.75): x = −0.75 exactly, compared without division."""
    g = empty_genome()
    add_decision(g, (7, 7, 2), conc=1.0, radius=0)
    s = site(7, 7, 2)
    g["fn"][s], g["theta"][s], g["u"][s] = fn, theta, WEIGHT
    inputs = np.zeros(N_INPUTS, dtype=bool)
    inputs[list(OTHER_BITS[-n:])] = True
    assert ref.decision_states(g, CFG, inputs)[s] == expected
    g = empty_genome()
    add_decision(g, (1, 1, 1), conc=1.0, radius=1)
    add_motor(g, (1, 1, 0), fn=fn, theta=theta, tag=0)
    g["w"][site(1, 1, 0)] = WEIGHT
    inputs = bias_only()
    inputs[list(WINDOW_BITS[:n])] = True
    bits, active = ref.control_step(g, CFG, inputs)
    assert active[site(1, 1, 0)] and bits[0] == expected


# ---------------------------------------------------------------------------------- net inputs

def test_net_input_is_the_exact_pair_sum_and_count():
    assert ref.net_input([102, 0, -64], [1, 1, 0]) == (102, 2)  # x = 0.8 / 2 in grid units
    assert ref.net_input([102, 26, -64], [0, 0, 0]) == (0, 1)  # no state on: x = 0 / 1


def test_genes_are_read_on_the_grid():
    np.testing.assert_array_equal(ref.weight_units([0.3, 1.7, -3.0, 1.5 / 128, 2.5 / 128]),
                                  [38, 128, -128, 2, 2])  # nearest, clipped, ties to even
    np.testing.assert_array_equal(ref.units([0.001, 0.5], 2, 128), [2, 64])


def test_decision_net_input_includes_the_bias_bit():
    g = empty_genome()
    s = site(0, 0, 0)
    add_decision(g, (0, 0, 0), conc=1.0, radius=1)
    g["fn"][s], g["theta"][s], g["u"][s, BIAS] = UP, (0.0, 0.5), 0.9
    assert ref.decision_states(g, CFG, bias_only())[s]  # 0.9 / 1 > 0.5
    inputs = bias_only()
    inputs[0] = True
    assert not ref.decision_states(g, CFG, inputs)[s]  # 0.9 / 2 ≤ 0.5


def test_sensor_bits_sit_row_major_in_layer_zero():
    inputs = np.zeros(N_INPUTS, dtype=bool)
    inputs[[0, 9, BIAS]] = True
    layer = ref.sensor_layer(CFG, inputs)
    assert layer.shape == (NY, NX)
    assert set(zip(*np.nonzero(layer), strict=True)) == {(0, 0), (1, 1), (5, 0)}


def test_window_outside_the_lattice_reads_zero():
    layer = np.ones((NY, NX), dtype=bool)
    corner = ref.window(layer, 0, 0)
    expected = [dx >= 0 and dy >= 0 for dx, dy in ref.WINDOW_OFFSETS]
    assert corner.tolist() == expected
    assert ref.window(layer, 3, 3).all()


def test_window_weight_order_matches_offsets():
    # Weight j = 3·(dy+1) + (dx+1): a single sensor bit to the north-east of (3, 3), i.e. at
    # (4, 2) = input 20, is read by weight 3·0 + 2 = 2 only.
    g = empty_genome()
    add_decision(g, (0, 0, 2), conc=1.0, radius=7)
    add_motor(g, (3, 3, 0), fn=UP, theta=(0.0, 0.5), w={(1, -1): 0.9, (0, 0): -0.9}, tag=0)
    inputs = bias_only()
    inputs[2 * NX + 4] = True
    bits, _ = ref.control_step(g, CFG, inputs)
    assert bits[0]  # net 0.9 > 0.5
    g["w"][site(3, 3, 0), 2] = -0.9
    bits, _ = ref.control_step(g, CFG, inputs)
    assert not bits[0]


# ---------------------------------------------------------------------------------- fields

@pytest.mark.parametrize(("centre", "radius"), [((1, 1, 0), 2), ((7, 0, 2), 3), ((4, 4, 1), 1)])
def test_lone_field_selects_exactly_its_clipped_cube(centre, radius):
    g = empty_genome()
    add_decision(g, centre, conc=0.7, radius=radius)
    fill_motors(g)
    lo = tuple(max(0, c - radius) for c in centre)
    hi = tuple(min(n - 1, c + radius) for c, n in zip(centre, CFG.lattice, strict=True))
    assert active_set(g) == cube(lo, hi) - {site(*centre)}


def test_concentration_is_the_clipped_cube_sum():
    g = empty_genome()
    add_decision(g, (0, 0, 0), conc=0.25, radius=1)
    add_decision(g, (1, 1, 0), conc=0.5, radius=0)
    conc = ref.concentration(g, CFG, bias_only())  # in grid units: 0.25 = 32/128
    expected = np.zeros(CFG.n_sites, dtype=np.int64)
    expected[list(cube((0, 0, 0), (1, 1, 1)))] = 32
    expected[site(1, 1, 0)] += 64
    np.testing.assert_array_equal(conc, expected)


@pytest.mark.parametrize(("conc_a", "conc_b"), [(0.5, 0.5), (0.3, 0.6), (0.9, 0.2)])
def test_two_overlapping_fields_select_exactly_the_overlap(conc_a, conc_b):
    # A covers x 1..3, y 1..3, z 0..1; B covers x 2..4, y 2..4, z 0..2. The overlap x 2..3,
    # y 2..3, z 0..1 holds both decision sites, which are not motor neurons.
    g = empty_genome()
    add_decision(g, (2, 2, 0), conc=conc_a, radius=1)
    add_decision(g, (3, 3, 1), conc=conc_b, radius=1)
    fill_motors(g)
    assert active_set(g) == cube((2, 2, 0), (3, 3, 1)) - {site(2, 2, 0), site(3, 3, 1)}


@pytest.mark.parametrize(("conc", "winners"), [(0.5, "AB"), (0.5 + 1 / 128, "B"),
                                                (0.5 - 1 / 128, "A"), (0.5 * (1 + 5e-7), "AB")])
def test_equal_concentrations_tie_exactly(conc, winners):
    # The last case is off the grid and read as 0.5 (SPEC §6.8): a tie.
    g = empty_genome()
    add_decision(g, (0, 0, 0), conc=0.5, radius=1)
    add_decision(g, (7, 7, 2), conc=np.float32(conc), radius=1)
    add_motor(g, (1, 0, 0))  # only in the first field: c = 0.5
    add_motor(g, (6, 7, 2))  # only in the second field
    sites = {"A": site(1, 0, 0), "B": site(6, 7, 2)}
    expected = {sites[w] for w in winners}
    assert active_set(g) == expected


def test_maximum_is_over_motor_sites_only():
    # The decision sites carry the highest concentration, yet the motor maximum decides.
    g = empty_genome()
    add_decision(g, (3, 3, 1), conc=0.9, radius=0)
    add_decision(g, (5, 5, 1), conc=0.2, radius=1)
    add_motor(g, (5, 6, 1))
    add_motor(g, (0, 0, 0))
    assert active_set(g) == {site(5, 6, 1)}


def test_no_firing_decision_neuron_inhibits_every_motor_neuron():
    g = empty_genome()
    add_decision(g, (3, 3, 1), conc=1.0, radius=3, fires=False)
    fill_motors(g)
    g["tag"][:24] = np.arange(24) % 12
    bits, active = ref.control_step(g, CFG, bias_only())
    assert not active.any() and not bits.any()


@pytest.mark.parametrize("radius", [0, 1])
def test_field_covering_no_motor_site_inhibits_every_motor_neuron(radius):
    g = empty_genome()
    add_decision(g, (0, 0, 0), conc=1.0, radius=radius)
    add_motor(g, (5, 5, 2), tag=0)
    bits, active = ref.control_step(g, CFG, bias_only())
    assert not active.any() and not bits.any()


def test_no_neurons_at_all():
    bits, active = ref.control_step(empty_genome(20), CFG, bias_only())
    assert bits.shape == (20,) and not bits.any() and not active.any()


# ---------------------------------------------------------------------------------- motor layers

def build_stack(feeder_active: bool) -> dict:
    """Feeder A at (3, 3, z0) outputs 1 on an all-zero window and votes for behaviour 1; B above
    it reads A with weight 1 (UP, θ2 = 0.5: 1 iff A fed it a 1) and votes for behaviour 0."""
    g = empty_genome()
    add_decision(g, (3, 3, 2), conc=1.0, radius=2 if feeder_active else 1)
    add_motor(g, (3, 3, 0), tag=1)
    add_motor(g, (3, 3, 1), fn=UP, theta=(0.0, 0.5), w={(0, 0): 1.0}, tag=0)
    return g


def test_inhibited_neuron_outputs_zero_and_does_not_feed_the_layer_above():
    bits, active = ref.control_step(build_stack(feeder_active=False), CFG, bias_only())
    assert set(np.flatnonzero(active)) == {site(3, 3, 1)}
    assert not bits[0] and not bits[1]


def test_active_feeder_drives_the_layer_above():
    bits, active = ref.control_step(build_stack(feeder_active=True), CFG, bias_only())
    assert set(np.flatnonzero(active)) == {site(3, 3, 0), site(3, 3, 1)}
    assert bits[0] and bits[1]


def test_decision_and_empty_sites_read_zero_in_a_window():
    g = empty_genome()
    add_decision(g, (3, 3, 0), conc=1.0, radius=1)
    add_motor(g, (3, 3, 1), fn=UP, theta=(0.0, -0.5), w={(0, 0): -1.0, (1, 0): -1.0}, tag=0)
    bits, _ = ref.control_step(g, CFG, bias_only())
    assert bits[0]  # net input 0 > −0.5


@pytest.mark.parametrize(("theta1", "out"), [(0.1, True), (-0.1, False), (0.0, False)])
def test_all_zero_window_gives_net_input_zero_and_fn_applies(theta1, out):
    # (7, 7) in layer 1 reads sensor positions 54, 55, 62, 63 (and off-lattice ones): all 0.
    g = empty_genome()
    add_decision(g, (7, 7, 1), conc=1.0, radius=1)
    add_motor(g, (7, 7, 0), fn=DOWN, theta=(theta1, 0.0), w={(0, 0): 0.9, (-1, -1): -0.9}, tag=3)
    bits, active = ref.control_step(g, CFG, np.ones(N_INPUTS, dtype=bool))
    assert active[site(7, 7, 0)]
    assert bits[3] == out


def test_output_neurons_may_sit_on_any_layer():
    g = empty_genome()
    add_decision(g, (0, 0, 0), conc=1.0, radius=3)
    for z in range(NZ):
        add_motor(g, (1, 1, z), tag=z)
    bits, _ = ref.control_step(g, CFG, bias_only())
    assert bits[:NZ].all() and not bits[NZ:].any()


# ---------------------------------------------------------------------------------- vote

@pytest.mark.parametrize(("n_on", "n_off", "triggered"), [
    (1, 1, True), (1, 2, False), (2, 1, True), (0, 1, False), (1, 0, True), (2, 2, True),
    (0, 0, False),
])
def test_vote_counts_half_or_more(n_on, n_off, triggered):
    # Outputs tagged 5 in layer 1 over an all-zero window (sensor row 7 and beyond the edge):
    # DOWN θ1 = 0.5 is on, θ1 = −0.5 off.
    g = empty_genome()
    add_decision(g, (7, 7, 2), conc=1.0, radius=7)
    for i in range(n_on + n_off):
        add_motor(g, (i, 7, 0), theta=(0.5 if i < n_on else -0.5, 0.0), tag=5)
    add_motor(g, (7, 0, 2), tag=4)
    bits, _ = ref.control_step(g, CFG, bias_only())
    assert bits[5] == triggered
    assert bits[4] and bits.sum() == 1 + triggered


def test_inhibited_output_neurons_do_not_vote():
    # One active "off" voter for behaviour 2 and many inhibited "on" voters: not triggered.
    g = empty_genome()
    add_decision(g, (0, 0, 0), conc=1.0, radius=1)
    add_motor(g, (1, 1, 0), theta=(-0.5, 0.0), tag=2)
    for x in range(4, 8):
        add_motor(g, (x, 7, 2), tag=2)
    bits, active = ref.control_step(g, CFG, bias_only())
    assert active.sum() == 1 and not bits[2]
