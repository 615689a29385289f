"""The hand-designed controllers in numba: the greedy controller and the designer of
``antjax.world.scripted`` (its rules in docs/decisions.md), decided from a robot's input mask
(``antjax.encoding.INPUT``) and its random word of the step, one robot at a time. The same
decisions as ``scripted.greedy_policy`` / ``scripted.designer_policy`` (tests/test_baselines.py);
every number is taken from those modules.
"""

from __future__ import annotations

import numpy as np

from antjax.encoding import INPUT, LD_LEVELS, LP_CENTER, LP_LEFT, LP_RIGHT, N_COLOURS
from antjax.engine.kernels.cache import kernel
from antjax.world.layout import BLUE, RED
from antjax.world.scripted import (
    CLEAR_LOADED,
    CLEAR_ON_RED,
    DUMP,
    FORWARD,
    NEAR_BEACON,
    SET_LOADED,
    SET_ON_RED,
    TOWARD_EIGHTHS,
    TURN_LEFT,
    TURN_RIGHT,
    WALK_TURN_EIGHTHS,
)

MEMORY_BIT, SONAR_BIT, COLOUR_BIT = INPUT.M.start, INPUT.S.start, INPUT.C.start
LP_BIT, LD_BIT = INPUT.LP.start, INPUT.LD.start


@kernel(inline="always")
def _bit(mask, i):
    """Input bit ``i`` of ``mask`` as 0 / 1."""
    return int((mask >> np.uint64(i)) & np.uint64(1))


@kernel(inline="always")
def _one_hot_index(mask, start, size):
    """The index of the first set bit of the one-hot field [start, start + size), else 0
    (``argmax`` of the field)."""
    for k in range(size):
        if _bit(mask, start + k):
            return k
    return 0


@kernel()
def greedy_bits(mask, word):
    """Behaviour mask uint32 of the greedy controller (``antjax.world.scripted``) for input
    ``mask`` and the robot's random word of the step (bits 0–2 a coin of eight, bit 3 the
    side of an obstacle turn), the same decisions as ``scripted.greedy_policy``."""
    coin = int(word & np.uint32(7))
    turn_right = int((word >> np.uint32(3)) & np.uint32(1))
    loaded, on_red = _bit(mask, MEMORY_BIT), _bit(mask, MEMORY_BIT + 1)
    blocked = _bit(mask, SONAR_BIT) | _bit(mask, SONAR_BIT + 1)
    lp = _one_hot_index(mask, LP_BIT, 3)
    level = _one_hot_index(mask, LD_BIT, LD_LEVELS)
    cell1, cell2 = COLOUR_BIT + N_COLOURS, COLOUR_BIT + 2 * N_COLOURS  # V2, V3's cells
    red_ahead = _bit(mask, cell1 + RED) | _bit(mask, cell2 + RED)
    blue_ahead = _bit(mask, cell1 + BLUE) | _bit(mask, cell2 + BLUE)
    in_rings = red_ahead | (blue_ahead & int(level >= 1) & int(level <= NEAR_BEACON))
    unit_ahead = _bit(mask, 1) | _bit(mask, 2)
    dump = loaded & on_red
    arm = loaded & (1 - on_red) & red_ahead & (1 - blocked)
    homing = loaded & (1 - on_red) & (1 - arm) & int(level > 0)
    toward = homing & int(lp != LP_CENTER) & (blocked | int(coin < 4))
    take = (1 - loaded) & unit_ahead & (1 - in_rings) & (1 - blocked)
    walk = (1 - dump) & (1 - arm) & (1 - take) & (1 - homing)
    keep_out = (1 - loaded) & unit_ahead & in_rings
    forward = arm | take | (homing & (1 - toward) & (1 - blocked)) | (
        walk & (1 - blocked) & (1 - keep_out) & int(coin >= 2))
    aside = (homing & (1 - toward) & blocked) | walk
    forced = blocked | keep_out
    walk_left = aside & ((forced & (1 - turn_right)) | ((1 - forced) & int(coin == 0)))
    walk_right = aside & ((forced & turn_right) | ((1 - forced) & int(coin == 1)))
    left = (toward & int(lp == LP_LEFT)) | walk_left
    right = (toward & int(lp == LP_RIGHT)) | walk_right
    bits = (dump << DUMP) | (forward << FORWARD) | (left << TURN_LEFT)
    bits |= (right << TURN_RIGHT) | (take << SET_LOADED) | (dump << CLEAR_LOADED)
    bits |= (arm << SET_ON_RED) | (dump << CLEAR_ON_RED)
    return np.uint32(bits)


@kernel(inline="always")
def _ring(mask, j, level):
    """1 when cell j of the row ahead is one of the dump's rings as the designer sees it: RED,
    or BLUE at light level 1..NEAR_BEACON."""
    colour = _one_hot_index(mask, COLOUR_BIT + N_COLOURS * j, N_COLOURS)
    return int(colour == RED) | (int(colour == BLUE) & int(1 <= level <= NEAR_BEACON))


@kernel()
def designer_bits(mask, word):
    """Behaviour mask uint32 of the designer (``antjax.world.scripted.designer_policy``, its
    rules in docs/decisions.md) for input ``mask`` and the robot's random word of the step
    (bits 0–2 a coin of eight, bit 3 the side of a turn not aimed at anything): the same
    decisions, one robot at a time; memory bits are written only where they change."""
    coin = int(word & np.uint32(7))
    side_right = int((word >> np.uint32(3)) & np.uint32(1))
    m1, m2 = _bit(mask, MEMORY_BIT), _bit(mask, MEMORY_BIT + 1)
    m3, m4 = _bit(mask, MEMORY_BIT + 2), _bit(mask, MEMORY_BIT + 3)
    blocked = _bit(mask, SONAR_BIT) | _bit(mask, SONAR_BIT + 1)
    lp = _one_hot_index(mask, LP_BIT, 3)
    level = _one_hot_index(mask, LD_BIT, LD_LEVELS)
    visible, inside = int(level > 0), int(level == 1)
    ring = (_ring(mask, 0, level), _ring(mask, 1, level), _ring(mask, 2, level),
            _ring(mask, 3, level))
    unit = (_bit(mask, 0) & (1 - ring[0]), _bit(mask, 1) & (1 - ring[1]),
            _bit(mask, 2) & (1 - ring[2]), _bit(mask, 3) & (1 - ring[3]))
    red_left = int(_one_hot_index(mask, COLOUR_BIT + N_COLOURS, N_COLOURS) == RED)
    got = (1 - m1) & m3 & (1 - m4) & (1 - (blocked & (unit[1] | unit[2])))
    loaded = m1 | got
    dump = loaded & m2 & ((1 - blocked) | (1 - red_left))
    give_way = loaded & m2 & blocked & red_left
    arm = loaded & (1 - m2) & red_left & (1 - inside) & (1 - blocked)
    cross = loaded & (1 - m2) & inside
    home = loaded & (1 - m2) & (1 - arm) & (1 - cross) & visible
    toward = home & int(lp != LP_CENTER) & (blocked | int(coin < TOWARD_EIGHTHS))
    home_aside = home & (1 - toward) & blocked
    search = loaded & (1 - m2) & (1 - arm) & (1 - visible) & (1 - m4)
    lost = loaded & (1 - m2) & (1 - arm) & (1 - visible) & m4
    seen_right = (m3 & int(lp == LP_CENTER)) | int(lp == LP_RIGHT)
    take = (1 - loaded) & (unit[1] | unit[2]) & (1 - blocked)
    ring_ahead = ring[1] | ring[2]
    ring_unit = (_bit(mask, 1) & ring[1]) | (_bit(mask, 2) & ring[2])
    keep_out = (1 - loaded) & (1 - take) & (ring_unit | int(ring_ahead != inside))
    free = (1 - loaded) & (1 - take) & (1 - keep_out)
    turn_to = free & m4
    sidestep = free & (1 - m4) & (unit[0] | unit[3]) & (1 - blocked)
    walk = lost | cross | (free & (1 - m4) & (1 - sidestep))
    walk_turn = walk & (blocked | int(coin < WALK_TURN_EIGHTHS))
    aside = give_way | home_aside | keep_out | walk_turn
    left = (toward & int(lp == LP_LEFT)) | ((search | turn_to) & (1 - m3)) | (
        aside & (1 - side_right))
    right = (toward & int(lp == LP_RIGHT)) | ((search | turn_to) & m3) | (aside & side_right)
    forward = arm | (home & (1 - toward) & (1 - blocked)) | take | sidestep | (
        walk & (1 - walk_turn))
    kept = loaded & (1 - dump)
    want = (kept, arm,
            take | (sidestep & (1 - unit[0])) | (kept & (1 - visible) & m3) | (
                kept & visible & seen_right),
            sidestep | search | lost)
    bits = (dump << DUMP) | (forward << FORWARD) | (left << TURN_LEFT)
    bits |= right << TURN_RIGHT
    for b, now in enumerate((m1, m2, m3, m4)):
        bits |= (want[b] & (1 - now)) << (SET_LOADED + 2 * b)
        bits |= (now & (1 - want[b])) << (SET_LOADED + 2 * b + 1)
    return np.uint32(bits)


# controller kinds; GIVEN: behaviour bits given per step; GREEDY / DESIGNER: the greedy
# controller / the designer with one random word per robot and step given
ANT, FIXED, NEAT, GIVEN, GREEDY, DESIGNER = 0, 1, 2, 3, 4, 5
