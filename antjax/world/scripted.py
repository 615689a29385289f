"""Hand-designed controllers, no evolution: the reference lines of every experiment.

``random`` triggers each behaviour with probability ½ (``sim.random_policy``); ``designer``
(``designer_policy``, below ``greedy``) is the careful roboticist's controller every "evolution
vs a designer" comparison is made against; ``greedy`` is
SPEC §1.6's calibration controller, written from the robot's own sensor bits (``INPUT``) and
basis behaviours only, so it runs in any world (with behaviour primitives it simply never
triggers them):

- memory bit M1 means "loaded", M2 "my front row stands on the RED ring";
- loaded and M2: Dump (units land on the red ring), clear M1 and M2;
- loaded: beacon homing — turn towards the beacon (LP Left / Right); when it is ahead (LP
  Center) step forward, and when the row ahead is RED step onto it and set M2; when the beacon
  is not visible (LD = 0: facing away, or switched off) search as below;
- not loaded: a unit in the two cells that become the front row after a step (V2, V3) and no
  obstacle ahead: step forward (the world's automatic pickup takes it) and set M1 — unless
  those cells are the dump's rings (RED, or BLUE within light level 2 of the beacon): no
  pickups from the dump;
- otherwise a random walk: an obstacle ahead (S1, S2) turns left or right at random; else
  forward with probability ¾, turn left or right with ⅛ each.

The random choices come from the policy key of the step (one 32-bit word per robot), so the
greedy controller is a ``sim.Policy`` and its episodes replay exactly like a champion's.
"""

from __future__ import annotations

import jax.numpy as jnp

from antjax.world import behaviours
from antjax.world.layout import BLUE, RED
from antjax.world.sensors import INPUT, LP_CENTER, LP_LEFT, LP_RIGHT, N_COLOURS
from antjax.world.sim import Policy, policy_words, random_policy

DUMP, FORWARD, TURN_RIGHT, TURN_LEFT = (behaviours.NAMES.index(n) for n in (
    "dump", "move_forward", "turn_right", "turn_left"))
SET_LOADED, CLEAR_LOADED, SET_ON_RED, CLEAR_ON_RED = (behaviours.NAMES.index(n) for n in (
    "set_bit_1", "clear_bit_1", "set_bit_2", "clear_bit_2"))
NEAR_BEACON = 2  # light levels 1..2: BLUE there is the dump's outer ring, not a partition line


def _front_colours(obs):
    """bool[N, 2, 4]: one-hot colours of the two cells ahead of the block (V2, V3's cells)."""
    c = obs[:, INPUT.C].reshape(obs.shape[0], -1, N_COLOURS)
    return c[:, 1:3]


def _readings(obs, key):
    """What both hand-designed controllers read each step, for robots [N]: (coin int32 0..7 and
    side bool from the robot's random word, bit 3; blocked (either sonar), LP and LD indices)."""
    word = policy_words(key, obs.shape[0])
    return ((word & 7).astype(jnp.int32), (word >> 3) & 1 == 1, obs[:, INPUT.S].any(-1),
            jnp.argmax(obs[:, INPUT.LP], -1), jnp.argmax(obs[:, INPUT.LD], -1))


def _need_basis(who: str, n_behaviours: int, need: int) -> None:
    """Refuse a world with fewer than the ``need`` basis behaviours ``who`` triggers."""
    if n_behaviours < need:
        raise ValueError(f"{who} needs the {need} basis behaviours, not {n_behaviours}")


def greedy_policy(n_behaviours: int) -> Policy:
    """The greedy controller above as a ``Policy`` (obs bool[N, 41], key) → bool[N, K]."""
    _need_basis("greedy", n_behaviours, SET_ON_RED + 2)

    def policy(obs, key):
        # coin 0..7: 0 turn left, 1 turn right, else forward; turn_right: an obstacle turn's side
        n = obs.shape[0]
        coin, turn_right, blocked, lp, level = _readings(obs, key)
        loaded, on_red = obs[:, INPUT.M.start], obs[:, INPUT.M.start + 1]
        ahead = _front_colours(obs)
        red_ahead = ahead[:, :, RED].any(-1)
        in_rings = red_ahead | (ahead[:, :, BLUE].any(-1) & (level >= 1) & (level <= NEAR_BEACON))
        unit_ahead = obs[:, INPUT.V.start + 1] | obs[:, INPUT.V.start + 2]

        dump = loaded & on_red
        arm = loaded & ~on_red & red_ahead & ~blocked  # step onto the red ring, dump next
        homing = loaded & ~on_red & ~arm & (level > 0)
        toward = homing & (lp != LP_CENTER) & (blocked | (coin < 4))  # turn to the beacon
        take = ~loaded & unit_ahead & ~in_rings & ~blocked
        walk = ~dump & ~arm & ~take & ~homing
        keep_out = ~loaded & unit_ahead & in_rings  # a step would pick up from the dump
        forward = arm | take | (homing & ~toward & ~blocked) | (
            walk & ~blocked & ~keep_out & (coin >= 2))
        aside = (homing & ~toward & blocked) | walk  # a random turn where no forward step
        forced = blocked | keep_out
        walk_left = aside & jnp.where(forced, ~turn_right, coin == 0)
        walk_right = aside & jnp.where(forced, turn_right, coin == 1)

        bits = jnp.zeros((n, n_behaviours), bool)
        bits = bits.at[:, DUMP].set(dump)
        bits = bits.at[:, FORWARD].set(forward)
        bits = bits.at[:, TURN_LEFT].set((toward & (lp == LP_LEFT)) | walk_left)
        bits = bits.at[:, TURN_RIGHT].set((toward & (lp == LP_RIGHT)) | walk_right)
        bits = bits.at[:, SET_LOADED].set(take)
        bits = bits.at[:, CLEAR_LOADED].set(dump)
        bits = bits.at[:, SET_ON_RED].set(arm)
        return bits.at[:, CLEAR_ON_RED].set(dump)

    return policy


# the designer's tuned probabilities in eighths (docs/decisions.md, "the designer"; tuned on
# training scenarios by scripts/tune_designer.py); the native designer kernel reads them here
TOWARD_EIGHTHS = 0  # loaded, beacon to one side: turn toward it, else step forward
WALK_TURN_EIGHTHS = 1  # searching, nothing ahead: turn (left or right), else step forward


def designer_policy(n_behaviours: int, toward_eighths: int = TOWARD_EIGHTHS,
                    walk_turn_eighths: int = WALK_TURN_EIGHTHS) -> Policy:
    """The designer as a ``Policy`` (obs bool[N, 41], key) → bool[N, K]: the rules of
    docs/decisions.md ("the designer"), from the robot's sensor bits and basis behaviours.

    Memory: M1 loaded, M2 armed (a step onto the RED ring was taken with the load); unloaded,
    (M3, M4) = (1, 0) a pickup step is pending confirmation, (·, 1) a unit was seen at V1
    (M3 = 0) or V4 (M3 = 1) and the robot turns toward it next; loaded, M3 the side the beacon
    was last seen on (1 right), M4 a blind turn toward it was made. Each step computes one
    motion and the next memory, and writes only the bits that change (so no set and clear of
    one bit meet in a step). ``toward_eighths`` and ``walk_turn_eighths`` are the tuned
    probabilities; the native engine has the defaults."""
    _need_basis("designer", n_behaviours, CLEAR_ON_RED + 5)

    def policy(obs, key):
        # side_right: the side of a turn not aimed at anything
        n = obs.shape[0]
        coin, side_right, blocked, lp, level = _readings(obs, key)
        m1, m2, m3, m4 = (obs[:, INPUT.M.start + b] for b in range(4))
        colour = jnp.argmax(obs[:, INPUT.C].reshape(n, -1, N_COLOURS), -1)  # [N, 4]
        visible, inside = level > 0, level == 1  # level 1: the block overlaps the RED ring
        ring = (colour == RED) | ((colour == BLUE) & visible[:, None] & (level[:, None]
                                                                         <= NEAR_BEACON))
        unit = obs[:, INPUT.V] & ~ring  # units a pickup may take (none from the dump's rings)
        red_left = colour[:, 1] == RED  # the cell ahead of the front-left one (a Dump's)

        got = ~m1 & m3 & ~m4 & ~(blocked & (unit[:, 1] | unit[:, 2]))  # the pickup step went
        loaded = m1 | got

        # the armed step went (front-left now on that RED cell) unless a robot stopped it,
        # which then stands ahead; with RED still ahead and blocked it may not have: disarm
        # and turn away (never dump from the BLUE ring)
        dump = loaded & m2 & (~blocked | ~red_left)
        give_way = loaded & m2 & blocked & red_left
        arm = loaded & ~m2 & red_left & ~inside & ~blocked
        cross = loaded & ~m2 & inside  # in the dump, not at its rim: drive out, come back
        home = loaded & ~m2 & ~arm & ~cross & visible
        toward = home & (lp != LP_CENTER) & (blocked | (coin < toward_eighths))
        home_aside = home & ~toward & blocked
        search = loaded & ~m2 & ~arm & ~visible & ~m4  # turn in place toward where it was
        lost = loaded & ~m2 & ~arm & ~visible & m4  # still blind: off, or behind; walk
        seen_right = jnp.where(lp == LP_CENTER, m3, lp == LP_RIGHT)

        take = ~loaded & (unit[:, 1] | unit[:, 2]) & ~blocked
        # unloaded, never onto the dump's rings from outside nor deeper in from its rim
        # (level 1), and never onto a unit there; from inside, out over the empty rings
        ring_ahead = ring[:, 1] | ring[:, 2]
        ring_unit = (obs[:, INPUT.V] & ring)[:, 1:3].any(-1)
        keep_out = ~loaded & ~take & (ring_unit | (ring_ahead != inside))
        free = ~loaded & ~take & ~keep_out
        turn_to = free & m4  # the unit seen at V1 / V4 lies beside the front row now
        sidestep = free & ~m4 & (unit[:, 0] | unit[:, 3]) & ~blocked
        walk = lost | cross | (free & ~m4 & ~sidestep)
        walk_turn_now = walk & (blocked | (coin < walk_turn_eighths))
        aside = give_way | home_aside | keep_out | walk_turn_now  # a turn to a random side

        left = (toward & (lp == LP_LEFT)) | ((search | turn_to) & ~m3) | (aside & ~side_right)
        right = (toward & (lp == LP_RIGHT)) | ((search | turn_to) & m3) | (aside & side_right)
        forward = arm | (home & ~toward & ~blocked) | take | sidestep | (
            walk & ~walk_turn_now)
        keep_side = loaded & ~dump & ~visible
        nxt = (loaded & ~dump, arm,
               take | (sidestep & ~unit[:, 0]) | (keep_side & m3) | (
                   loaded & ~dump & visible & seen_right),
               sidestep | search | lost)

        bits = jnp.zeros((n, n_behaviours), bool)
        bits = bits.at[:, DUMP].set(dump)
        bits = bits.at[:, FORWARD].set(forward)
        bits = bits.at[:, TURN_LEFT].set(left)
        bits = bits.at[:, TURN_RIGHT].set(right)
        for b, (now, want) in enumerate(zip((m1, m2, m3, m4), nxt, strict=True)):
            bits = bits.at[:, SET_LOADED + 2 * b].set(want & ~now)
            bits = bits.at[:, SET_LOADED + 2 * b + 1].set(now & ~want)
        return bits

    return policy


BASELINES = {"random": random_policy, "greedy": greedy_policy, "designer": designer_policy}


def baseline_policy(name: str, n_behaviours: int) -> Policy:
    """The hand-designed controller ``name`` (``BASELINES``) for a world of K behaviours."""
    if name not in BASELINES:
        raise ValueError(f"baseline = {name!r} is not allowed: must be one of "
                         f"{sorted(BASELINES)}")
    return BASELINES[name](n_behaviours)
