"""Hand-worked tests of the world of SPEC §1 / §6.

Every expected value below was worked out by hand from the SPEC text (the derivation is in the
comments), not by running the code. The tests that take the ``world_impl`` fixture run against
every implementation registered in ``tests/conftest.py`` (the reference, and later the JAX
simulator); the rest (reset, metrics, rollout) exercise reference-only helpers.

Conventions used throughout: grids are [y, x]; a pose (x, y) is the block's north-west cell;
headings N 0, E 1, S 2, W 3; f = N (0,−1), E (1,0), S (0,1), W (−1,0); r = f turned clockwise
= N (1,0), E (0,1), S (−1,0), W (0,−1). Front-left / front-right cells of a block at (x, y):
N (x, y) / (x+1, y); E (x+1, y) / (x+1, y+1); S (x+1, y+1) / (x, y+1); W (x, y+1) / (x, y).
The default world is 20 × 20, dumping area x, y ∈ 7..12 (ring 0 BLUE at 7 and 12, ring 1 RED at
8 and 11, FLOOR at 9..10), beacon at vertex (10, 10), fov 120°, centre ±15°, W² + H² = 800.
"""

from __future__ import annotations

import numpy as np
import pytest

from antjax.config import WorldConfig
from antjax.reference.world import (
    BLUE,
    FLOOR,
    ORANGE,
    RED,
    make_state,
    metrics,
    reset,
    rollout,
    world_from_config,
)

N, E, S, W = 0, 1, 2, 3
DUMP, FORWARD, RIGHT, LEFT = 0, 1, 2, 3
SET1, CLEAR1 = 4, 5
SLIDE_L, SLIDE_R, DIAG_L, DIAG_R = 12, 13, 14, 15
PIV_LF, PIV_RF, PIV_LR, PIV_RR = 16, 17, 18, 19


def world(**kw) -> dict:
    """A reference world dict; default config unless overridden."""
    return world_from_config(WorldConfig(**kw))


def grid(units: dict | None = None, value: int = 0, size: int = 20) -> np.ndarray:
    """int[size, size] resources: ``value`` everywhere, then ``units[(x, y)]`` units."""
    g = np.full((size, size), value, np.int64)
    for (x, y), n in (units or {}).items():
        g[y, x] = n
    return g


def state(pos, heading, units=None, **kw) -> dict:
    """A state with robots at ``pos`` (list of (x, y)) and ``heading`` (list)."""
    return make_state(grid(units), pos, heading, **kw)


def act(impl, w, st, triggered, robot_order=None, behaviour_order=None) -> dict:
    """One step in which robot i runs the behaviours ``triggered[i]``."""
    n, k = len(st["pos"]), w["n_behaviours"]
    bits = np.zeros((n, k), bool)
    for robot, behaviours in enumerate(triggered):
        bits[robot, list(behaviours)] = True
    robot_order = list(range(n)) if robot_order is None else robot_order
    behaviour_order = list(range(k)) if behaviour_order is None else behaviour_order
    return impl.step(w, st, bits, robot_order, behaviour_order)


def pose(st, robot=0) -> tuple[tuple[int, int], int]:
    """((x, y), heading) of a robot as Python ints."""
    return (int(st["pos"][robot][0]), int(st["pos"][robot][1])), int(st["heading"][robot])


def res(st, x, y) -> int:
    return int(st["resources"][y, x])


def counts(st) -> tuple[int, ...]:
    """(attempted, blocked, handoffs, delivered, removed)."""
    return tuple(int(st[k]) for k in ("attempted", "blocked", "handoffs", "delivered", "removed"))


# --------------------------------------------------------------------------------------------
# V / C: the row ahead (SPEC §6.2)
# --------------------------------------------------------------------------------------------

# Robot at (4, 4). N: row y−1 = 3, x = 3..6; E: column x+2 = 6, y = 3..6; S: row y+2 = 6,
# x = 6 down to 3; W: column x−1 = 3, y = 6 down to 3.
VIEW_CELLS = {
    N: [(3, 3), (4, 3), (5, 3), (6, 3)],
    E: [(6, 3), (6, 4), (6, 5), (6, 6)],
    S: [(6, 6), (5, 6), (4, 6), (3, 6)],
    W: [(3, 6), (3, 5), (3, 4), (3, 3)],
}


@pytest.mark.parametrize("heading", [N, E, S, W])
def test_view_cells_resources_each_heading(world_impl, heading):
    w = world()
    for j, cell in enumerate(VIEW_CELLS[heading]):
        st = state([(4, 4)], [heading], {cell: 1})
        expected = [0, 0, 0, 0]
        expected[j] = 1
        assert world_impl.sensors(w, st)[0]["V"] == expected


@pytest.mark.parametrize("heading", [N, E, S, W])
def test_view_cells_colours_each_heading(world_impl, heading):
    colour = np.zeros((20, 20), np.int8)
    for cell, c in zip(VIEW_CELLS[heading], [BLUE, RED, ORANGE, FLOOR], strict=True):
        colour[cell[1], cell[0]] = c
    w = dict(world(), colour=colour)
    st = state([(4, 4)], [heading])
    assert world_impl.sensors(w, st)[0]["C"] == [BLUE, RED, ORANGE, FLOOR]


def test_view_outside_grid_reads_no_units_and_orange(world_impl):
    # All-FLOOR map, one unit on every cell.
    w = dict(world(), colour=np.zeros((20, 20), np.int8))
    cases = [
        # N at (0, 1): row 0, x = −1..2 → (−1, 0) outside.
        (N, (0, 1), [0, 1, 1, 1], [ORANGE, FLOOR, FLOOR, FLOOR]),
        # E at (18, 5): column 20, wholly outside.
        (E, (18, 5), [0, 0, 0, 0], [ORANGE] * 4),
        # S at (0, 17): row 19, x = 2, 1, 0, −1 → the last is outside.
        (S, (0, 17), [1, 1, 1, 0], [FLOOR, FLOOR, FLOOR, ORANGE]),
        # W at (1, 0): column 0, y = 2, 1, 0, −1 → the last is outside.
        (W, (1, 0), [1, 1, 1, 0], [FLOOR, FLOOR, FLOOR, ORANGE]),
    ]
    for heading, p, v, c in cases:
        st = make_state(grid(value=1), [p], [heading])
        reading = world_impl.sensors(w, st)[0]
        assert (reading["V"], reading["C"]) == (v, c), (heading, p)


def test_view_colours_of_painted_layout(world_impl):
    w = world()
    # W at (11, 9): column 10, y = 11, 10, 9, 8. Column 10 is 2 from the east edge 12;
    # y = 11 and 8 are 1 from an edge → RED; y = 10, 9 are ≥ 2 from every edge → FLOOR.
    assert world_impl.sensors(w, state([(11, 9)], [W]))[0]["C"] == [RED, FLOOR, FLOOR, RED]
    # N at (7, 13): row 12 (the dump's south BLUE ring), x = 6..9; x = 6 is outside the dump.
    assert world_impl.sensors(w, state([(7, 13)], [N]))[0]["C"] == [FLOOR, BLUE, BLUE, BLUE]
    # N at (0, 1): row 0 is the ORANGE perimeter; x = −1 is outside (ORANGE too).
    assert world_impl.sensors(w, state([(0, 1)], [N]))[0]["C"] == [ORANGE] * 4


def test_view_sees_units_under_other_robots(world_impl):
    # A (N at (4, 6)) sees row 5, x = 3..6; B at (3, 4) covers (3..4, 4..5), so (4, 5) is under B.
    st = state([(4, 6), (3, 4)], [N, N], {(4, 5): 1})
    assert world_impl.sensors(world(), st)[0]["V"] == [0, 1, 0, 0]


# --------------------------------------------------------------------------------------------
# Sonar (SPEC §6.2)
# --------------------------------------------------------------------------------------------

# Robot at (8, 8), range 2. Sonar cells: N S1 (8,7),(8,6) S2 (9,7),(9,6); E S1 (10,8),(11,8)
# S2 (10,9),(11,9); S S1 (9,10),(9,11) S2 (8,10),(8,11); W S1 (7,9),(6,9) S2 (7,8),(6,8).
# The other robot's block covers (ox..ox+1, oy..oy+1).
SONAR_CASES = [
    (N, (7, 5), [1, 0]),  # covers (8, 6): S1 far
    (N, (9, 5), [0, 1]),  # covers (9, 6): S2 far
    (N, (8, 4), [0, 0]),  # rows 4..5: 3 cells ahead, out of range
    (N, (7, 6), [1, 0]),  # covers (8, 6), (8, 7): S1 near and far
    (N, (8, 6), [1, 1]),  # covers (8..9, 6..7): both columns
    (E, (11, 7), [1, 0]),  # covers (11, 8): S1 far
    (E, (11, 9), [0, 1]),  # covers (11, 9): S2 far
    (E, (12, 8), [0, 0]),  # columns 12..13: out of range
    (S, (9, 11), [1, 0]),  # covers (9, 11): S1 far
    (S, (7, 11), [0, 1]),  # covers (8, 11): S2 far
    (S, (8, 12), [0, 0]),  # rows 12..13: out of range
    (W, (5, 9), [1, 0]),  # covers (6, 9): S1 far
    (W, (5, 7), [0, 1]),  # covers (6, 8): S2 far
    (W, (4, 8), [0, 0]),  # columns 4..5: out of range
]


@pytest.mark.parametrize("heading, other, expected", SONAR_CASES)
def test_sonar_other_robots(world_impl, heading, other, expected):
    st = state([(8, 8), other], [heading, N])
    assert world_impl.sensors(world(), st)[0]["S"] == expected


@pytest.mark.parametrize("heading, p, expected", [
    (N, (5, 1), [1, 1]),  # S1 (5, 0), (5, −1): the second is wall
    (N, (5, 2), [0, 0]),  # (5, 1), (5, 0): inside (the ORANGE ring is not an obstacle)
    (E, (17, 5), [1, 1]),  # (19, 5), (20, 5)
    (E, (16, 5), [0, 0]),  # (18, 5), (19, 5)
    (S, (5, 17), [1, 1]),  # S1 (6, 19), (6, 20)
    (S, (5, 16), [0, 0]),  # (6, 18), (6, 19)
    (W, (1, 5), [1, 1]),  # S1 (0, 6), (−1, 6)
    (W, (2, 5), [0, 0]),  # (1, 6), (0, 6)
])
def test_sonar_walls(world_impl, heading, p, expected):
    assert world_impl.sensors(world(), state([p], [heading]))[0]["S"] == expected


def test_sonar_range_one(world_impl):
    w = world(sonar_range=1)
    # Only b = 3/2: N at (5, 1) checks (5, 0), inside; N at (5, 0) checks (5, −1), wall.
    assert world_impl.sensors(w, state([(5, 1)], [N]))[0]["S"] == [0, 0]
    assert world_impl.sensors(w, state([(5, 0)], [N]))[0]["S"] == [1, 1]
    # A robot covering only (8, 6) (2 ahead of the front row of N at (8, 8)) is out of range.
    assert world_impl.sensors(w, state([(8, 8), (7, 5)], [N, N]))[0]["S"] == [0, 0]


def test_sonar_ignores_units(world_impl):
    # N at (5, 2): sonar cells (5, 1), (5, 0), (6, 1), (6, 0), all holding units.
    units = {(5, 1): 3, (5, 0): 1, (6, 1): 2, (6, 0): 1}
    assert world_impl.sensors(world(), state([(5, 2)], [N], units))[0]["S"] == [0, 0]


# --------------------------------------------------------------------------------------------
# Light (SPEC §6.3): v = beacon − centre, φ = atan2(v·r, v·f)
# --------------------------------------------------------------------------------------------

LIGHT_CASES = [
    # centre (10, 4), v = (0, 6), d² = 36: 3600 > 2²·800 = 3200, ≤ 3²·800 → LD 3.
    ((9, 3), S, ("C", 3)),  # v·f = 6, v·r = 0 → φ = 0
    ((9, 3), N, ("C", 0)),  # v·f = −6, v·r = 0 → φ = 180: not visible
    ((9, 3), E, ("C", 0)),  # v·f = 0, v·r = 6 → φ = 90 > 60
    ((9, 3), W, ("C", 0)),  # v·r = −6 → φ = −90
    # centre (4, 4), v = (6, 6), d² = 72: 7200 = 3²·800 exactly → LD 3.
    ((3, 3), E, ("R", 3)),  # v·f = 6, v·r = 6 → φ = 45
    ((3, 3), S, ("L", 3)),  # v·f = 6, v·r = −6 → φ = −45
    ((3, 3), N, ("C", 0)),  # v·f = −6, v·r = 6 → φ = 135
    ((3, 3), W, ("C", 0)),  # φ = −135
    # centre (9, 14), v = (1, −4), heading N: v·f = 4, v·r = 1 → φ = 14.04° → Center;
    # d² = 17: 1700 > 800, ≤ 3200 → LD 2.
    ((8, 13), N, ("C", 2)),
    # centre (9, 13), v = (1, −3): φ = atan(1/3) = 18.43° → Right; d² = 10 → LD 2.
    ((8, 12), N, ("R", 2)),
    # centre (11, 13), v = (−1, −3): φ = −18.43° → Left.
    ((10, 12), N, ("L", 2)),
    # centre (11, 10), v = (−1, 0), heading W: v·f = 1 → φ = 0; d² = 1: 100 ≤ 800 → LD 1.
    ((10, 9), W, ("C", 1)),
    # centre (1, 1), v = (9, 9), heading E: φ = 45 → Right; d² = 162:
    # 16200 > 4²·800 = 12800, ≤ 5²·800 = 20000 → LD 5.
    ((0, 0), E, ("R", 5)),
]


@pytest.mark.parametrize("p, heading, expected", LIGHT_CASES)
def test_light(world_impl, p, heading, expected):
    reading = world_impl.sensors(world(), state([p], [heading]))[0]
    assert (reading["LP"], reading["LD"]) == expected


@pytest.mark.parametrize("heading", [N, E, S, W])
def test_light_robot_on_beacon(world_impl, heading):
    # Centre (10, 10) = beacon: d = 0 → Center, LD 1, for every heading.
    reading = world_impl.sensors(world(), state([(9, 9)], [heading]))[0]
    assert (reading["LP"], reading["LD"]) == ("C", 1)


def test_light_beacon_off(world_impl):
    # Facing the beacon (φ = 0) but switched off: Center, 0.
    reading = world_impl.sensors(world(beacon_on=False), state([(9, 3)], [S]))[0]
    assert (reading["LP"], reading["LD"]) == ("C", 0)


@pytest.mark.parametrize("p, heading, reach, expected", [
    ((9, 3), S, 0.0, ("C", 3)), ((9, 3), S, 6.0, ("C", 3)), ((9, 3), S, 5.99, ("C", 0)),
    ((3, 3), E, 8.49, ("R", 3)), ((3, 3), E, 8.48, ("C", 0)), ((3, 3), E, 2.0, ("C", 0))])
def test_light_beacon_range(world_impl, p, heading, reach, expected):
    # Centre (10, 4) facing S: v = (0, 6), d² = 36 → Center, LD 3 (above): seen within 6 cells
    # (36 ≤ ⌊6²⌋ = 36: the boundary counts as inside), not within 5.99 (⌊35.88⌋ = 35); 0 =
    # everywhere. Centre (4, 4) facing E: v = (6, 6), d² = 72 → Right, LD 3: seen within 8.49
    # (⌊72.08⌋ = 72), not within 8.48 (⌊71.91⌋ = 71) or 2. Out of reach reads as beacon off.
    reading = world_impl.sensors(world(beacon_range=reach), state([p], [heading]))[0]
    assert (reading["LP"], reading["LD"]) == expected


def test_light_boundaries_count_as_inside(world_impl):
    # φ = ±45 from centre (4, 4) facing E / S (see LIGHT_CASES).
    w = world(fov=90.0)  # |φ| = 45 = fov/2: visible
    assert world_impl.sensors(w, state([(3, 3)], [E]))[0]["LP"] == "R"
    assert world_impl.sensors(w, state([(3, 3)], [S]))[0]["LP"] == "L"
    w = world(fov=89.0)  # 45 > 44.5: not visible
    assert world_impl.sensors(w, state([(3, 3)], [E]))[0]["LD"] == 0
    w = world(center_halfwidth=45.0)  # |φ| = 45 = the centre half-width: Center
    assert world_impl.sensors(w, state([(3, 3)], [E]))[0]["LP"] == "C"
    # fov 180 and φ = ±90 from centre (10, 4) facing E / W: visible, LD 3.
    w = world(fov=180.0)
    east = world_impl.sensors(w, state([(9, 3)], [E]))[0]
    west = world_impl.sensors(w, state([(9, 3)], [W]))[0]
    assert (east["LP"], east["LD"], west["LP"], west["LD"]) == ("R", 3, "L", 3)


def test_light_far_corner_reads_ten(world_impl):
    # Beacon at vertex (0, 0), centre (19, 19): v = (−19, −19), heading N: v·f = 19,
    # v·r = −19 → φ = −45 → Left; d² = 722: 72200 > 9²·800 = 64800, ≤ 10²·800 → LD 10.
    reading = world_impl.sensors(world(beacon=(0, 0)), state([(18, 18)], [N]))[0]
    assert (reading["LP"], reading["LD"]) == ("L", 10)


def test_memory_is_sensed(world_impl):
    st = state([(4, 4)], [N], memory=[[True, False, False, True]])
    assert world_impl.sensors(world(), st)[0]["M"] == [1, 0, 0, 1]


def test_observe_bits(world_impl):
    # Robot 0, N at (4, 6), memory 0110: row ahead row 5, x 3..6, units at x = 3 and 6 →
    # V 1001 (bits 0, 3); all FLOOR → bits 4, 8, 12, 16; sonar cells (4, 5), (4, 4), (5, 5),
    # (5, 4) free → S 00; centre (5, 7), v = (5, 3): v·f = −3, v·r = 5 → φ = 121° > 60:
    # not visible → LP Center (bit 23), LD 0 (bit 25); M → bits 37, 38; bias 40.
    # Robot 1, W at (13, 9): column 12 (BLUE ring), y = 11..8 → BLUE bits 5, 9, 13, 17; a unit
    # at (12, 10) → V 0100 (bit 1); centre (14, 10), v = (−4, 0): v·f = 4 → φ = 0 → Center
    # (23); d² = 16: 1600 > 800, ≤ 3200 → LD 2 (bit 27); bias 40.
    st = state([(4, 6), (13, 9)], [N, W], {(3, 5): 1, (6, 5): 2, (12, 10): 1},
               memory=[[False, True, True, False], [False] * 4])
    obs = world_impl.observe(world(), st)
    expected = np.zeros((2, 41), np.uint8)
    expected[0, [0, 3, 4, 8, 12, 16, 23, 25, 37, 38, 40]] = 1
    expected[1, [1, 5, 9, 13, 17, 23, 27, 40]] = 1
    assert obs.dtype == np.uint8
    np.testing.assert_array_equal(obs, expected)


# --------------------------------------------------------------------------------------------
# Basis motions and collisions (SPEC §1.3, §6.5)
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("heading, expected", [(N, (4, 3)), (E, (5, 4)), (S, (4, 5)), (W, (3, 4))])
def test_move_forward_each_heading(world_impl, heading, expected):
    st = state([(4, 4)], [heading])
    new = act(world_impl, world(), st, [[FORWARD]])
    assert pose(new) == (expected, heading)
    assert counts(new)[:2] == (1, 0)
    assert int(new["t"]) == 1


@pytest.mark.parametrize("heading, p", [(N, (4, 0)), (E, (18, 4)), (S, (4, 18)), (W, (0, 4))])
def test_move_forward_blocked_by_wall(world_impl, heading, p):
    new = act(world_impl, world(), state([p], [heading]), [[FORWARD]])
    assert pose(new) == (p, heading)
    assert counts(new)[:2] == (1, 1)


def test_move_onto_perimeter_ring(world_impl):
    new = act(world_impl, world(), state([(4, 1)], [N]), [[FORWARD]])
    assert pose(new) == ((4, 0), N)


@pytest.mark.parametrize("other, moved", [
    ((5, 4), False),  # covers (5..6, 4..5); destination (4..5, 5..6) shares (5, 5)
    ((3, 4), False),  # covers (3..4, 4..5); shares (4, 5)
    ((6, 4), True),  # covers (6..7, 4..5): only touches diagonally
    ((2, 4), True),
])
def test_move_forward_blocked_by_robot(world_impl, other, moved):
    new = act(world_impl, world(), state([(4, 6), other], [N, N]), [[FORWARD], []])
    assert pose(new) == (((4, 5) if moved else (4, 6)), N)
    assert counts(new)[:2] == (1, 0 if moved else 1)


def test_collisions_use_positions_when_the_behaviour_runs(world_impl):
    w = world()
    # A (robot 0) N at (4, 6), B (robot 1) N at (4, 4), directly ahead and touching.
    st = state([(4, 6), (4, 4)], [N, N])
    both = [[FORWARD], [FORWARD]]
    first_b = act(world_impl, w, st, both, robot_order=[1, 0])  # B vacates row 5, A follows
    assert [pose(first_b, 0), pose(first_b, 1)] == [((4, 5), N), ((4, 3), N)]
    assert counts(first_b)[:2] == (2, 0)
    first_a = act(world_impl, w, st, both, robot_order=[0, 1])  # A bumps into B, B leaves
    assert [pose(first_a, 0), pose(first_a, 1)] == [((4, 6), N), ((4, 3), N)]
    assert counts(first_a)[:2] == (2, 1)
    # Head-on: A N at (4, 6), B S at (4, 3); whoever moves first takes row 5 or 4.
    st = state([(4, 6), (4, 3)], [N, S])
    first_b = act(world_impl, w, st, both, robot_order=[1, 0])  # B → (4, 4), rows 4..5
    assert [pose(first_b, 0), pose(first_b, 1)] == [((4, 6), N), ((4, 4), S)]
    first_a = act(world_impl, w, st, both, robot_order=[0, 1])  # A → (4, 5), rows 5..6
    assert [pose(first_a, 0), pose(first_a, 1)] == [((4, 5), N), ((4, 3), S)]


@pytest.mark.parametrize("heading, right, left", [(N, E, W), (E, S, N), (S, W, E), (W, N, S)])
def test_turns(world_impl, heading, right, left):
    w, st = world(), state([(4, 4)], [heading])
    assert pose(act(world_impl, w, st, [[RIGHT]])) == ((4, 4), right)
    assert pose(act(world_impl, w, st, [[LEFT]])) == ((4, 4), left)
    both = act(world_impl, w, st, [[RIGHT, LEFT]])
    assert pose(both) == ((4, 4), heading)  # turn left + turn right cancel
    assert counts(both)[:2] == (0, 0)  # turns are not translation attempts


def test_turn_at_wall_is_never_blocked(world_impl):
    # A 2 × 2 block turns onto itself, even in the corner.
    assert pose(act(world_impl, world(), state([(0, 0)], [N]), [[LEFT]])) == ((0, 0), W)


def test_basis_order_moves_before_turning(world_impl):
    # Basis execution order: Move forward (1) before Turn right (2).
    new = act(world_impl, world(), state([(4, 4)], [N]), [[FORWARD, RIGHT]])
    assert pose(new) == ((4, 3), E)


# --------------------------------------------------------------------------------------------
# Memory bits
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("bit", [0, 1, 2, 3])
def test_memory_set_and_clear(world_impl, bit):
    w = world()
    new = act(world_impl, w, state([(4, 4)], [N]), [[SET1 + 2 * bit]])
    assert new["memory"][0].tolist() == [i == bit for i in range(4)]
    new = act(world_impl, w, state([(4, 4)], [N], memory=[[True] * 4]), [[CLEAR1 + 2 * bit]])
    assert new["memory"][0].tolist() == [i != bit for i in range(4)]


def test_memory_later_in_execution_order_wins(world_impl):
    # Basis order: set bit 1 (4) then clear bit 1 (5) → cleared.
    new = act(world_impl, world(), state([(4, 4)], [N]), [[SET1, CLEAR1]])
    assert not new["memory"][0, 0]
    # Primitives with clear (5) before set (4) → set.
    order = [0, 1, 2, 3, 5, 4] + list(range(6, 20))
    new = act(world_impl, world(behaviours="primitives"), state([(4, 4)], [N]),
              [[SET1, CLEAR1]], behaviour_order=order)
    assert new["memory"][0, 0]


def test_memory_change_is_sensed_next_step(world_impl):
    w, st = world(), state([(4, 4)], [N])
    assert world_impl.sensors(w, st)[0]["M"] == [0, 0, 0, 0]
    new = act(world_impl, w, st, [[SET1 + 2 * 3]])
    assert world_impl.sensors(w, new)[0]["M"] == [0, 0, 0, 1]
    assert world_impl.observe(w, new)[0, 36:40].tolist() == [0, 0, 0, 1]


# --------------------------------------------------------------------------------------------
# Primitives: slides, diagonals, pivots
# --------------------------------------------------------------------------------------------

# From (4, 4): slide left = −r, slide right = +r, diagonal left = f − r, diagonal right = f + r.
# N: r (1,0) f (0,−1); E: r (0,1) f (1,0); S: r (−1,0) f (0,1); W: r (0,−1) f (−1,0).
TRANSLATION_CASES = [
    (SLIDE_L, N, (3, 4)), (SLIDE_L, E, (4, 3)), (SLIDE_L, S, (5, 4)), (SLIDE_L, W, (4, 5)),
    (SLIDE_R, N, (5, 4)), (SLIDE_R, E, (4, 5)), (SLIDE_R, S, (3, 4)), (SLIDE_R, W, (4, 3)),
    (DIAG_L, N, (3, 3)), (DIAG_L, E, (5, 3)), (DIAG_L, S, (5, 5)), (DIAG_L, W, (3, 5)),
    (DIAG_R, N, (5, 3)), (DIAG_R, E, (5, 5)), (DIAG_R, S, (3, 5)), (DIAG_R, W, (3, 3)),
]


@pytest.mark.parametrize("behaviour, heading, expected", TRANSLATION_CASES)
def test_slides_and_diagonals(world_impl, behaviour, heading, expected):
    new = act(world_impl, world(behaviours="primitives"), state([(4, 4)], [heading]),
              [[behaviour]])
    assert pose(new) == (expected, heading)
    assert counts(new)[:2] == (1, 0)


# Pivot-left-front = +f then left, pivot-right-front = +f then right, pivot-left-rear = −r then
# left, pivot-right-rear = +r then right. E.g. N at (4, 4), pivot-left-front: the front-left
# cell (4, 4) stays front-left: the new pose (4, 3) facing W has front-left (x, y+1) = (4, 4).
# N, pivot-left-rear: rear-left (4, 5) stays rear-left: new pose (3, 4) facing W has its rear
# column x+1 = 4 and left row y+1 = 5.
PIVOT_CASES = [
    (PIV_LF, N, ((4, 3), W)), (PIV_LF, E, ((5, 4), N)),
    (PIV_LF, S, ((4, 5), E)), (PIV_LF, W, ((3, 4), S)),
    (PIV_RF, N, ((4, 3), E)), (PIV_RF, E, ((5, 4), S)),
    (PIV_RF, S, ((4, 5), W)), (PIV_RF, W, ((3, 4), N)),
    (PIV_LR, N, ((3, 4), W)), (PIV_LR, E, ((4, 3), N)),
    (PIV_LR, S, ((5, 4), E)), (PIV_LR, W, ((4, 5), S)),
    (PIV_RR, N, ((5, 4), E)), (PIV_RR, E, ((4, 5), S)),
    (PIV_RR, S, ((3, 4), W)), (PIV_RR, W, ((4, 3), N)),
]


@pytest.mark.parametrize("behaviour, heading, expected", PIVOT_CASES)
def test_pivots_final_pose(world_impl, behaviour, heading, expected):
    new = act(world_impl, world(behaviours="primitives"), state([(4, 4)], [heading]),
              [[behaviour]])
    assert pose(new) == expected
    assert counts(new)[:2] == (1, 0)


@pytest.mark.parametrize("behaviour", [FORWARD, SLIDE_L, DIAG_L, DIAG_R, PIV_LF, PIV_RF, PIV_LR])
def test_blocked_primitives_neither_move_nor_turn(world_impl, behaviour):
    # N in the corner (0, 0): every one of these needs x − 1 or y − 1 (f = (0,−1), −r = (−1,0)).
    new = act(world_impl, world(behaviours="primitives"), state([(0, 0)], [N]), [[behaviour]])
    assert pose(new) == ((0, 0), N)
    assert counts(new)[:2] == (1, 1)


def test_free_primitives_in_corner(world_impl):
    # From the same corner +r = (1, 0) is free: slide right → (1, 0); pivot-right-rear → (1, 0) E.
    w, st = world(behaviours="primitives"), state([(0, 0)], [N])
    assert pose(act(world_impl, w, st, [[SLIDE_R]])) == ((1, 0), N)
    assert pose(act(world_impl, w, st, [[PIV_RR]])) == ((1, 0), E)


def test_pivot_blocked_by_robot(world_impl):
    # N at (4, 4), pivot-right-rear → (5, 4) covers (5..6, 4..5); a robot at (6, 4) blocks it.
    new = act(world_impl, world(behaviours="primitives"), state([(4, 4), (6, 4)], [N, S]),
              [[PIV_RR], []])
    assert pose(new) == ((4, 4), N)
    assert counts(new)[:2] == (1, 1)


def test_primitive_execution_order_is_respected(world_impl):
    w, st = world(behaviours="primitives"), state([(4, 4)], [N])
    assert pose(act(world_impl, w, st, [[FORWARD, RIGHT]])) == ((4, 3), E)
    # Turn right before moving: face E, then move to (5, 4).
    order = [0, 2, 1] + list(range(3, 20))
    assert pose(act(world_impl, w, st, [[FORWARD, RIGHT]], behaviour_order=order)) == ((5, 4), E)
    # Turns run where they stand in the order (§6.5: all triggered behaviours in execution
    # order): turn right, move (now facing E) to (5, 4), turn left back to N. The turns cancel
    # in the final heading but not in the direction of the move between them.
    order = [0, 2, 1, 3] + list(range(4, 20))
    new = act(world_impl, w, st, [[FORWARD, RIGHT, LEFT]], behaviour_order=order)
    assert pose(new) == ((5, 4), N)


# --------------------------------------------------------------------------------------------
# Pickup
# --------------------------------------------------------------------------------------------

# Moving forward from (4, 4): new pose and its front-left, front-right, rear-left, rear-right.
NEW_BLOCK_AFTER_FORWARD = {
    N: ((4, 3), [(4, 3), (5, 3), (4, 4), (5, 4)]),
    E: ((5, 4), [(6, 4), (6, 5), (5, 4), (5, 5)]),
    S: ((4, 5), [(5, 6), (4, 6), (5, 5), (4, 5)]),
    W: ((3, 4), [(3, 5), (3, 4), (4, 5), (4, 4)]),
}


@pytest.mark.parametrize("heading", [N, E, S, W])
@pytest.mark.parametrize("capacity, left", [(1, [1, 2, 2, 2]), (3, [0, 1, 2, 2])])
def test_pickup_order_and_capacity(world_impl, heading, capacity, left):
    # Two units on each new block cell. Capacity 1: one from front-left. Capacity 3: both from
    # front-left, then one from front-right. The rear cells keep theirs.
    p, cells = NEW_BLOCK_AFTER_FORWARD[heading]
    st = state([(4, 4)], [heading], dict.fromkeys(cells, 2))
    new = act(world_impl, world(capacity=capacity), st, [[FORWARD]])
    assert pose(new) == (p, heading)
    assert [res(new, *c) for c in cells] == left
    assert int(new["carried"][0]) == capacity


def test_pickup_fills_only_free_capacity(world_impl):
    # Capacity 3, carrying 2: one unit from the front-left (4, 3) of the new pose (4, 3).
    st = state([(4, 4)], [N], {(4, 3): 5, (5, 3): 5}, carried=[2])
    new = act(world_impl, world(capacity=3), st, [[FORWARD]])
    assert (res(new, 4, 3), res(new, 5, 3), int(new["carried"][0])) == (4, 5, 3)
    full = act(world_impl, world(capacity=2), st, [[FORWARD]])
    assert (res(full, 4, 3), res(full, 5, 3), int(full["carried"][0])) == (5, 5, 2)


def test_no_pickup_after_turn_or_blocked_move(world_impl):
    # N at (4, 0) stands on units at its front-left (4, 0) and front-right (5, 0).
    st = state([(4, 0)], [N], {(4, 0): 1, (5, 0): 1})
    w = world()
    assert int(act(world_impl, w, st, [[FORWARD]])["carried"][0]) == 0  # blocked by the wall
    assert int(act(world_impl, w, st, [[RIGHT]])["carried"][0]) == 0  # facing E: (5, 0) ahead


@pytest.mark.parametrize("behaviour, units, picked_from", [
    (SLIDE_R, {(5, 4): 1}, (5, 4)),  # N (4, 4) → (5, 4), front-left (5, 4)
    (DIAG_L, {(3, 3): 1}, (3, 3)),  # N (4, 4) → (3, 3), front-left (3, 3)
    # Pivot-left-front: N (4, 4) → (4, 3) W; front-left (4, 4) (the pivot cell), front-right
    # (4, 3). Capacity 1: the front-left unit is taken first.
    (PIV_LF, {(4, 4): 1, (4, 3): 1}, (4, 4)),
    (PIV_LF, {(4, 3): 1}, (4, 3)),
    # Pivot-right-rear: N (4, 4) → (5, 4) E; front-left (6, 4), front-right (6, 5).
    (PIV_RR, {(6, 5): 1}, (6, 5)),
])
def test_pickup_after_primitives(world_impl, behaviour, units, picked_from):
    new = act(world_impl, world(behaviours="primitives"), state([(4, 4)], [N], units),
              [[behaviour]])
    assert int(new["carried"][0]) == 1
    assert res(new, *picked_from) == 0
    assert int(new["resources"].sum()) == sum(units.values()) - 1


# --------------------------------------------------------------------------------------------
# Dump
# --------------------------------------------------------------------------------------------

def test_dump_alternates_moves_back_turns_left(world_impl):
    # N at (4, 6) carrying 3: units 0, 2 → front-left (4, 6), unit 1 → front-right (5, 6);
    # back along −f = (0, 1) → (4, 7); turn left → W. Outside the dumping area: delivered 0.
    st = state([(4, 6)], [N], carried=[3])
    new = act(world_impl, world(capacity=3), st, [[DUMP]])
    assert (res(new, 4, 6), res(new, 5, 6)) == (2, 1)
    assert (int(new["last_dropper"][6, 4]), int(new["last_dropper"][6, 5])) == (0, 0)
    assert int((new["last_dropper"] >= 0).sum()) == 2
    assert pose(new) == ((4, 7), W)
    assert int(new["carried"][0]) == 0
    assert counts(new) == (1, 0, 0, 0, 0)


@pytest.mark.parametrize("heading, drop, back, turned", [
    (N, (4, 4), (4, 5), W),
    (E, (5, 4), (3, 4), N),
    (S, (5, 5), (4, 3), E),
    (W, (4, 5), (5, 4), S),
])
def test_dump_each_heading(world_impl, heading, drop, back, turned):
    # One unit goes to the front-left cell; then −f; then turn left.
    new = act(world_impl, world(), state([(4, 4)], [heading], carried=[1]), [[DUMP]])
    assert res(new, *drop) == 1 and int(new["resources"].sum()) == 1
    assert int(new["last_dropper"][drop[1], drop[0]]) == 0
    assert pose(new) == (back, turned)


def test_dump_restarts_at_front_left(world_impl):
    # After dumping 3 (last unit to the front-left), a new dump of 1 goes to front-left again:
    # pose (4, 7) facing W → front-left (4, 8), not front-right (4, 7).
    w = world(capacity=3)
    first = act(world_impl, w, state([(4, 6)], [N], carried=[3]), [[DUMP]])
    again = make_state(first["resources"], first["pos"], first["heading"], carried=[1],
                       last_dropper=first["last_dropper"])
    second = act(world_impl, w, again, [[DUMP]])
    assert (res(second, 4, 8), res(second, 4, 7)) == (1, 0)


def test_dump_against_wall_still_turns(world_impl):
    # N at (4, 18): back to (4, 19) would need row 20 → blocked; still drops and turns left.
    new = act(world_impl, world(), state([(4, 18)], [N], carried=[1]), [[DUMP]])
    assert res(new, 4, 18) == 1
    assert pose(new) == ((4, 18), W)
    assert counts(new)[:2] == (1, 1)


def test_dump_blocked_by_robot(world_impl):
    # N at (4, 6) backing to (4, 7) (rows 7..8) meets a robot at (4, 8) (rows 8..9).
    new = act(world_impl, world(), state([(4, 6), (4, 8)], [N, N], carried=[1, 0]),
              [[DUMP], []])
    assert pose(new) == ((4, 6), W)
    assert counts(new)[:2] == (1, 1)


def test_empty_dump_moves_back_and_turns_without_pickup(world_impl):
    # N at (4, 6), empty. After the back move to (4, 7) its front row (4, 7), (5, 7) and after
    # the turn (W) its front-left (4, 8) hold units: none is picked up (no pickup after Dump).
    units = {(4, 7): 1, (5, 7): 1, (4, 8): 1}
    new = act(world_impl, world(), state([(4, 6)], [N], units), [[DUMP]])
    assert pose(new) == ((4, 7), W)
    assert int(new["carried"][0]) == 0
    np.testing.assert_array_equal(new["resources"], grid(units))
    assert (new["last_dropper"] == -1).all()
    assert counts(new) == (1, 0, 0, 0, 0)


def test_dump_delivered_counts_dumping_area_cells(world_impl):
    # N at (6, 12) carrying 3: front-left (6, 12) is outside the dump (column 6), front-right
    # (7, 12) inside: 2 units outside, 1 inside → delivered 1, fitness 1/3.
    w = world(capacity=3)
    new = act(world_impl, w, state([(6, 12)], [N], carried=[3]), [[DUMP]])
    assert (res(new, 6, 12), res(new, 7, 12)) == (2, 1)
    assert int(new["delivered"]) == 1
    assert pose(new) == ((6, 13), W)
    assert metrics(new, w)["fitness"] == pytest.approx(1 / 3)


def test_dump_then_move_in_one_step(world_impl):
    # N at (4, 6) carrying 1 runs Dump, Move forward, Turn right (basis order 0, 1, 2):
    # drop on (4, 6); back to (4, 7); left → W; forward → (3, 7) and pick up from its
    # front-left (3, 8); right → N.
    new = act(world_impl, world(), state([(4, 6)], [N], {(3, 8): 1}, carried=[1]),
              [[DUMP, FORWARD, RIGHT]])
    assert pose(new) == ((3, 7), N)
    assert (res(new, 4, 6), res(new, 3, 8), int(new["carried"][0])) == (1, 0, 1)
    assert counts(new)[:2] == (2, 0)


# --------------------------------------------------------------------------------------------
# Hand-offs and antagonism (SPEC §6.6)
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("dropper, handoffs", [(1, 2), (0, 0), (-1, 0)])
def test_handoff_needs_another_robots_drop(world_impl, dropper, handoffs):
    # Robot 0, N at (4, 6), capacity 2, moves to (4, 5) and takes 2 units from (4, 5).
    last = np.full((20, 20), -1)
    last[5, 4] = dropper
    st = state([(4, 6), (12, 15)], [N, N], {(4, 5): 2}, last_dropper=last)
    new = act(world_impl, world(capacity=2), st, [[FORWARD], []])
    assert int(new["carried"][0]) == 2
    assert counts(new)[2:] == (handoffs, 0, 0)
    assert int(new["last_dropper"][5, 4]) == dropper  # pickups do not clear it


def test_pickup_in_dumping_area_is_removal_not_handoff(world_impl):
    # N at (8, 11) → (8, 10), front-left (8, 10) inside the dump, dropped there by robot 1.
    last = np.full((20, 20), -1)
    last[10, 8] = 1
    st = state([(8, 11), (2, 2)], [N, N], {(8, 10): 1}, last_dropper=last)
    new = act(world_impl, world(), st, [[FORWARD], []])
    assert counts(new)[2:] == (0, 0, 1)


def test_handoff_within_one_step(world_impl):
    # Robot 1, W at (8, 4) carrying 1, dumps onto its front-left (8, 5), backs to (9, 4)
    # (+x, since f = (−1, 0)) and turns left to S. Robot 0, E at (6, 5), moves to (7, 5):
    # block (7..8, 5..6), front-left (8, 5).
    st = state([(6, 5), (8, 4)], [E, W], carried=[0, 1])
    triggered = [[FORWARD], [DUMP]]
    w = world()
    # Robot 1 first: robot 0's destination misses (9..10, 4..5); it picks up robot 1's unit.
    new = act(world_impl, w, st, triggered, robot_order=[1, 0])
    assert [pose(new, 0), pose(new, 1)] == [((7, 5), E), ((9, 4), S)]
    assert (res(new, 8, 5), int(new["carried"][0])) == (0, 1)
    assert int(new["last_dropper"][5, 8]) == 1
    assert counts(new) == (2, 0, 1, 0, 0)
    # Robot 0 first: its destination overlaps robot 1's block (8..9, 4..5) at (8, 5): blocked.
    new = act(world_impl, w, st, triggered, robot_order=[0, 1])
    assert [pose(new, 0), pose(new, 1)] == [((6, 5), E), ((9, 4), S)]
    assert (res(new, 8, 5), int(new["carried"][0])) == (1, 0)
    assert counts(new) == (2, 1, 0, 0, 0)


def test_step_returns_new_state(world_impl):
    st = state([(4, 6)], [N], {(4, 5): 1})
    before = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in st.items()}
    new = act(world_impl, world(), st, [[FORWARD]])
    for k, v in before.items():
        np.testing.assert_array_equal(st[k], v)
    assert int(new["t"]) == 1 and int(new["total_units"]) == 1


# --------------------------------------------------------------------------------------------
# Relays (issue 13, docs/decisions.md): offers, relay loads, relayed deliveries, the ablation
# --------------------------------------------------------------------------------------------

# Distances to the dumping area (x, y ∈ 7..12) along row 9: d(x) = 7 − x west of it, so
# d(1..6) = 6, 5, 4, 3, 2, 1. An offer is a drop on a cell with d ≥ 2 and load_from − d ≥ 2.
PARKED = (15, 2)  # a pose far from every case below, for robots that only stand by


def drops(dropped_by: dict, offered=()) -> dict:
    """``last_dropper`` [20, 20] from {(x, y): robot} and ``offered`` [20, 20] from cells."""
    last = np.full((20, 20), -1)
    flags = np.zeros((20, 20), bool)
    for (x, y), robot in dropped_by.items():
        last[y, x] = robot
    for x, y in offered:
        flags[y, x] = True
    return {"last_dropper": last, "offered": flags}


def run(impl, w, st, schedule):
    """Steps ``schedule`` (a list of per-robot behaviour lists, one per step) in turn."""
    for triggered in schedule:
        st = act(impl, w, st, triggered)
    return st


def relay(st, robot) -> tuple[int, int, int]:
    """(carried, load_from, relay_load) of a robot."""
    return tuple(int(st[k][robot]) for k in ("carried", "load_from", "relay_load"))


def totals(st) -> tuple[int, int, int]:
    """(handoffs, relayed, delivered)."""
    return tuple(int(st[k]) for k in ("handoffs", "relayed", "delivered"))


def test_distance_to_dumping_area():
    # Chebyshev distance to x, y ∈ 7..12: 0 inside, 1 on the ring around it (corners too).
    d = world()["dump_distance"]
    cells = {(7, 7): 0, (12, 12): 0, (9, 10): 0, (6, 9): 1, (6, 6): 1, (13, 6): 1, (5, 13): 2,
             (13, 14): 2, (3, 9): 4, (9, 1): 6, (0, 0): 7, (19, 19): 7, (0, 13): 7}
    assert {c: int(d[c[1], c[0]]) for c in cells} == cells
    d = world(width=24, dump_origin=(3, 1), dump_size=4)["dump_distance"]  # x 3..6, y 1..4
    assert (int(d[0, 0]), int(d[4, 23]), int(d[19, 5]), int(d[2, 2])) == (3, 17, 15, 1)


@pytest.mark.parametrize("unit_x, offered, relayed", [
    (2, True, 1),  # picked up at d = 5, dropped at d = 3: 2 cells nearer → a relay
    (3, False, 0),  # picked up at d = 4, dropped at d = 3: only 1 cell nearer → churn
])
def test_two_robot_relay(world_impl, unit_x, offered, relayed):
    # Robot 0 (the giver), E at (0, 9), walks east along row 9 (front cells (x + 1, 9) and
    # (x + 1, 10)) and picks the unit at (unit_x, 9) on the way; at (3, 9) it dumps onto
    # (4, 9) (d = 3), backs to (2, 9) and turns N. Robot 1 (the taker), S at (4, 5), comes
    # down column 4..5 to (4, 7) meanwhile (rows 7..8: clear of the giver's rows 9..10); then
    # forward to (4, 8) takes the unit from its front-right (4, 9) (front-left (5, 9) empty),
    # turn left → E, two steps to (6, 8), and its dump lands on (7, 8), inside.
    w = world()
    st = state([(0, 9), (4, 5)], [E, S], {(unit_x, 9): 1})
    st = run(world_impl, w, st, [[[FORWARD], []], [[FORWARD], [FORWARD]],
                                 [[FORWARD], [FORWARD]]])
    assert relay(st, 0) == (1, 7 - unit_x, 0) and pose(st, 0) == ((3, 9), E)
    st = act(world_impl, w, st, [[DUMP], []])
    assert (res(st, 4, 9), int(st["last_dropper"][9, 4]), bool(st["offered"][9, 4])) == \
        (1, 0, offered)
    assert relay(st, 0) == (0, -1, 0)  # the load is gone, and with it its origin
    st = act(world_impl, w, st, [[], [FORWARD, LEFT]])
    assert pose(st, 1) == ((4, 8), E) and relay(st, 1) == (1, 3, relayed)
    assert totals(st) == (1, 0, 0)  # a hand-off either way
    st = run(world_impl, w, st, [[[], [FORWARD]], [[], [FORWARD]], [[], [DUMP]]])
    assert res(st, 7, 8) == 1 and totals(st) == (1, relayed, 1)
    assert relay(st, 1) == (0, -1, 0)


@pytest.mark.parametrize("x, load_from, ring, offered", [
    (5, 5, 2, False),  # drop on (6, 9), d = 1: one cell outside the dump is no offer by default
    (5, 5, 1, True),  # ... but is with the ring next to the dump counted (relay_ring = 1)
    (5, 2, 1, False),  # (6, 9), d = 1, ring 1, load_from − d = 1
    (4, 4, 2, True),  # (5, 9), d = 2, load_from − d = 2: both bounds met exactly
    (4, 4, 3, False),  # (5, 9), d = 2 inside a third ring
    (4, 3, 2, False),  # (5, 9), d = 2, load_from − d = 1
    (3, -1, 2, False),  # (4, 9), d = 3, a load of unknown origin
    (6, 7, 1, False),  # (7, 9), inside the dump: a delivery, not an offer
])
def test_offer_needs_the_ring_out_and_two_nearer(world_impl, x, load_from, ring, offered):
    # E at (x, 9) carrying 1 dumps onto its front-left (x + 1, 9). Both front cells start
    # flagged offered by robot 1: the drop rewrites the flag of its cell (and its dropper), the
    # untouched front-right (x + 1, 10) keeps its own.
    cells = [(x + 1, 9), (x + 1, 10)]
    st = state([(x, 9), PARKED], [E, N], **drops(dict.fromkeys(cells, 1), cells),
               carried=[1, 0], load_from=[load_from, -1])
    new = act(world_impl, world(relay_ring=ring), st, [[DUMP], []])
    assert (bool(new["offered"][9, x + 1]), int(new["last_dropper"][9, x + 1])) == (offered, 0)
    assert (bool(new["offered"][10, x + 1]), int(new["last_dropper"][10, x + 1])) == (True, 1)
    assert relay(new, 0) == (0, -1, 0)


@pytest.mark.parametrize("taker, relay_load, handoffs", [(0, 0, 0), (1, 1, 1)])
def test_picking_up_ones_own_offer_is_no_relay(world_impl, taker, relay_load, handoffs):
    # An offer by robot 0 on (4, 9). The taker, E at (2, 9), steps to (3, 9) and takes it from
    # its front-left, then walks to (6, 9) and dumps onto (7, 9), inside. Robot 0 taking back
    # its own drop is neither a hand-off nor a relay.
    poses = [PARKED, PARKED]
    poses[taker] = (2, 9)
    st = state(poses, [E, E], {(4, 9): 1}, **drops({(4, 9): 0}, [(4, 9)]))
    moves = [[], []]
    moves[taker] = [FORWARD]
    st = act(world_impl, world(), st, moves)
    assert relay(st, taker) == (1, 3, relay_load)
    dump = [[], []]
    dump[taker] = [DUMP]
    st = run(world_impl, world(), st, [moves, moves, moves, dump])
    assert res(st, 7, 9) == 1 and totals(st) == (handoffs, relay_load, 1)


def test_unit_from_the_dump_is_never_offered(world_impl):
    # W at (8, 9) steps to (7, 9) and takes the unit on its front-right (7, 9), inside the dump
    # (a removal): load_from 0. Three steps west to (4, 9), then its dump lands on (4, 10),
    # d = 3: 0 − 3 < 2, no offer however far the unit went.
    w = world()
    st = state([(8, 9)], [W], {(7, 9): 1})
    st = act(world_impl, w, st, [[FORWARD]])
    assert relay(st, 0) == (1, 0, 0) and int(st["removed"]) == 1
    st = run(world_impl, w, st, [[[FORWARD]]] * 3 + [[[DUMP]]])
    assert res(st, 4, 10) == 1 and not st["offered"].any()
    assert int(st["last_dropper"][10, 4]) == 0


def test_relay_dropped_outside_again_delivers_nothing(world_impl):
    # Robot 1, E at (2, 9), takes robot 0's offer from (4, 9) (relay load 1, load_from 3),
    # steps to (4, 9) and dumps onto (5, 9), d = 2, outside: 3 − 2 < 2 is no new offer, and
    # no relayed delivery; the relay load goes with the load.
    w = world()
    st = state([PARKED, (2, 9)], [N, E], {(4, 9): 1}, **drops({(4, 9): 0}, [(4, 9)]))
    st = run(world_impl, w, st, [[[], [FORWARD]], [[], [FORWARD]]])
    assert relay(st, 1) == (1, 3, 1)
    st = act(world_impl, w, st, [[], [DUMP]])
    assert res(st, 5, 9) == 1 and not st["offered"][9, 5]
    assert relay(st, 1) == (0, -1, 0) and totals(st) == (1, 0, 0)


def test_multi_hop_relay(world_impl):
    # A (0), E at (2, 9) with a unit picked up 6 cells out, dumps onto (3, 9) (d = 4: an
    # offer), backs to (1, 9) and turns N. B (1), N at (3, 11), climbs to (3, 9) and takes the
    # offer from its front-left (3, 9) (relay load 1, load_from 4), turns right → E, steps to
    # (4, 9) and dumps onto (5, 9) (d = 2, 4 − 2 = 2: an offer again; its own dump delivers
    # nothing). C (2), S at (5, 7), steps to (5, 8): front-left (6, 9) is empty, front-right
    # (5, 9) holds B's offer (relay load 1, load_from 2); turn left → E, step to (6, 8), dump
    # onto (7, 8) inside: one relayed delivery after two hand-offs.
    w = world()
    st = state([(2, 9), (3, 11), (5, 7)], [E, N, S], carried=[1, 0, 0], load_from=[6, -1, -1])
    st = run(world_impl, w, st, [[[DUMP], [FORWARD], []], [[], [FORWARD, RIGHT], []]])
    assert bool(st["offered"][9, 3]) and relay(st, 1) == (1, 4, 1)
    assert pose(st, 1) == ((3, 9), E)
    st = run(world_impl, w, st, [[[], [FORWARD], []], [[], [DUMP], []]])
    assert bool(st["offered"][9, 5]) and int(st["last_dropper"][9, 5]) == 1
    assert totals(st) == (1, 0, 0)
    st = act(world_impl, w, st, [[], [], [FORWARD, LEFT]])
    assert pose(st, 2) == ((5, 8), E) and relay(st, 2) == (1, 2, 1)
    st = run(world_impl, w, st, [[[], [], [FORWARD]], [[], [], [DUMP]]])
    assert res(st, 7, 8) == 1 and totals(st) == (2, 1, 1)


def test_capacity_three_mixed_load(world_impl):
    # Robot 1, S at (4, 8), carries 1 unit picked up 6 cells out. Forward to (4, 9): its
    # front-left (5, 10) (d = 2) holds one of robot 0's offers, its front-right (4, 10)
    # (d = 3) a unit nobody dropped. It takes both, left first: load 3, load_from
    # min(6, 2, 3) = 2 (the nearest origin, conservatively), relay load 1, one hand-off.
    # Turn left → E, two steps to (6, 9), dump: 2 units onto (7, 9), 1 onto (7, 10), all
    # inside; only the relayed one counts.
    w = world(capacity=3)
    st = state([PARKED, (4, 8)], [N, S], {(5, 10): 1, (4, 10): 1},
               **drops({(5, 10): 0}, [(5, 10)]), carried=[0, 1], load_from=[-1, 6])
    st = act(world_impl, w, st, [[], [FORWARD, LEFT]])
    assert relay(st, 1) == (3, 2, 1) and pose(st, 1) == ((4, 9), E)
    st = run(world_impl, w, st, [[[], [FORWARD]], [[], [FORWARD]], [[], [DUMP]]])
    assert (res(st, 7, 9), res(st, 7, 10)) == (2, 1)
    assert totals(st) == (1, 1, 3) and relay(st, 1) == (0, -1, 0)


@pytest.mark.parametrize("carried, relay_load, relayed", [
    (3, 3, 1), (3, 2, 0), (3, 1, 0), (2, 2, 1), (2, 1, 0)])
def test_partial_dump_counts_relayed_units_conservatively(world_impl, carried, relay_load,
                                                          relayed):
    # N at (6, 12): units 0, 2 go to the front-left (6, 12), outside (d = 1), unit 1 to the
    # front-right (7, 12), inside. Of the relayed units, those beyond the ones left outside
    # (⌈carried / 2⌉) count: max(0, relay_load − outside).
    st = state([(6, 12)], [N], carried=[carried], load_from=[5], relay_load=[relay_load])
    new = act(world_impl, world(capacity=3), st, [[DUMP]])
    assert (res(new, 6, 12), res(new, 7, 12)) == ((carried + 1) // 2, carried // 2)
    assert (int(new["delivered"]), int(new["relayed"])) == (carried // 2, relayed)
    assert not new["offered"].any() and relay(new, 0) == (0, -1, 0)


@pytest.mark.parametrize("handoffs_on, taken_from, handoffs", [
    (True, (4, 9), 1),  # the front-left first: robot 1's drop, a hand-off
    (False, (5, 9), 0),  # robot 1's drop is skipped; robot 0 takes its own from the right
])
def test_ablation_blocks_foreign_pickups_outside_the_dump(world_impl, handoffs_on, taken_from,
                                                          handoffs):
    # Robot 0, N at (4, 10), forward to (4, 9): front-left (4, 9) holds a unit robot 1
    # dropped (an offer), front-right (5, 9) one robot 0 dropped itself. Capacity 1.
    st = state([(4, 10), PARKED], [N, N], {(4, 9): 1, (5, 9): 1},
               **drops({(4, 9): 1, (5, 9): 0}, [(4, 9)]))
    new = act(world_impl, world(handoffs=handoffs_on), st, [[FORWARD], []])
    assert int(new["carried"][0]) == 1 and res(new, *taken_from) == 0
    assert int(new["handoffs"]) == handoffs and int(new["relay_load"][0]) == handoffs


@pytest.mark.parametrize("relays_on, taken_from, relay_load", [
    (True, (4, 9), 1),  # the front-left first: robot 1's relay offer
    (False, (5, 9), 0),  # the offer is left; robot 1's other drop (no offer) is taken
])
def test_relay_ablation_blocks_only_pickups_from_offers(world_impl, relays_on, taken_from,
                                                        relay_load):
    # Robot 0, N at (4, 10), forward to (4, 9): both front cells hold a unit robot 1 dropped,
    # only the front-left (4, 9) as a relay offer. Capacity 1. Either way a hand-off.
    st = state([(4, 10), PARKED], [N, N], {(4, 9): 1, (5, 9): 1},
               **drops({(4, 9): 1, (5, 9): 1}, [(4, 9)]))
    new = act(world_impl, world(relays=relays_on), st, [[FORWARD], []])
    assert int(new["carried"][0]) == 1 and res(new, *taken_from) == 0
    assert int(new["handoffs"]) == 1 and int(new["relay_load"][0]) == relay_load


def test_ablation_allows_pickups_inside_the_dump(world_impl):
    # N at (8, 11) → (8, 10): front-left (8, 10), inside, dropped on by robot 1: taken
    # (a removal) even with hand-offs off.
    st = state([(8, 11), PARKED], [N, N], {(8, 10): 1}, **drops({(8, 10): 1}))
    new = act(world_impl, world(handoffs=False), st, [[FORWARD], []])
    assert int(new["carried"][0]) == 1 and counts(new)[2:] == (0, 0, 1)
    assert relay(new, 0) == (1, 0, 0)


# --------------------------------------------------------------------------------------------
# Reference-only: metrics, reset, rollout
# --------------------------------------------------------------------------------------------

def test_metrics():
    # 2 units on (9, 9) (inside the dump), 1 on (2, 2), 1 carried → total 4, fitness 2/4.
    w = world()
    st = state([(2, 3)], [N], {(9, 9): 2, (2, 2): 1}, carried=[1])
    st.update(handoffs=3, delivered=6, removed=1, attempted=8, blocked=2, relayed=2)
    m = metrics(st, w)
    assert (m["relayed"], m["relay_share"]) == (2, pytest.approx(1 / 3))  # 2 / 6
    assert m["fitness"] == pytest.approx(0.5)
    assert m["brigade_ratio"] == pytest.approx(0.5)  # 3 / 6
    assert m["blocked_ratio"] == pytest.approx(0.25)  # 2 / 8
    assert (m["handoffs"], m["delivered"], m["removed"], m["attempted"], m["blocked"]) == \
        (3, 6, 1, 8, 2)
    empty = metrics(state([(2, 3)], [N]), w)  # 0 / max(1, 0) everywhere
    assert (empty["fitness"], empty["brigade_ratio"], empty["blocked_ratio"],
            empty["relay_share"]) == (0, 0, 0, 0)


def test_reset_follows_placement_rules():
    w = world()
    for seed in range(20):
        st = reset(w, 8, 30, np.random.default_rng(seed))
        occupied = set()
        for x, y in st["pos"].tolist():
            assert 1 <= x <= 17 and 1 <= y <= 17  # block inside the perimeter ring
            block = {(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)}
            assert not any(w["in_dump"][cy, cx] for cx, cy in block)
            assert not occupied & block
            occupied |= block
        r = st["resources"]
        assert r.sum() == 30 and r.max() == 1
        assert r[0].sum() == r[-1].sum() == r[:, 0].sum() == r[:, -1].sum() == 0
        assert r[w["in_dump"]].sum() == 0
        assert all(r[cy, cx] == 0 for cx, cy in occupied)
        assert set(st["heading"].tolist()) <= {0, 1, 2, 3}
        assert not st["memory"].any() and not st["carried"].any()
        assert (st["last_dropper"] == -1).all() and not st["offered"].any()
        assert (st["load_from"] == -1).all() and not st["relay_load"].any()
        assert st["total_units"] == 30 and st["t"] == 0
    a = reset(w, 4, 30, np.random.default_rng(7))
    b = reset(w, 4, 30, np.random.default_rng(7))
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_rollout_conserves_units_and_never_overlaps():
    w = world(behaviours="primitives", capacity=2)

    def policy(obs, rng):
        return rng.random((obs.shape[0], 20)) < 0.3

    start = reset(w, 6, 30, np.random.default_rng(0))
    final, states = rollout(w, start, policy, np.random.default_rng(1), 40)
    assert len(states) == 41 and states[0] is start and states[-1] is final
    for t, st in enumerate(states):
        assert st["t"] == t
        assert st["resources"].sum() + st["carried"].sum() == 30
        assert (st["carried"] <= 2).all()
        cells = [(x + dx, y + dy) for x, y in st["pos"].tolist() for dx in (0, 1) for dy in (0, 1)]
        assert len(set(cells)) == len(cells)
        assert all(0 <= cx < 20 and 0 <= cy < 20 for cx, cy in cells)
    for a, b in zip(states, states[1:], strict=False):
        assert all(b[k] >= a[k] for k in ("handoffs", "delivered", "removed", "attempted",
                                          "blocked"))
    again, _ = rollout(w, start, policy, np.random.default_rng(1), 40)
    for k in final:
        np.testing.assert_array_equal(final[k], again[k])
