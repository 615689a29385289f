"""Hand-designed controllers, no evolution: the reference lines of every experiment.

``random`` triggers each behaviour with probability ½ (``sim.random_policy``). ``greedy`` is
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


def greedy_policy(n_behaviours: int) -> Policy:
    """The greedy controller above as a ``Policy`` (obs bool[N, 41], key) → bool[N, K]."""
    if n_behaviours < SET_ON_RED + 2:
        raise ValueError(f"greedy needs the {SET_ON_RED + 2} basis behaviours, not "
                         f"{n_behaviours}")

    def policy(obs, key):
        n = obs.shape[0]
        word = policy_words(key, n)
        coin = (word & 7).astype(jnp.int32)  # 0..7: 0 turn left, 1 turn right, else forward
        turn_right = (word >> 3) & 1 == 1  # side of an obstacle turn
        loaded, on_red = obs[:, INPUT.M.start], obs[:, INPUT.M.start + 1]
        blocked = obs[:, INPUT.S].any(-1)
        lp = jnp.argmax(obs[:, INPUT.LP], -1)
        level = jnp.argmax(obs[:, INPUT.LD], -1)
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


BASELINES = {"random": random_policy, "greedy": greedy_policy}


def baseline_policy(name: str, n_behaviours: int) -> Policy:
    """The hand-designed controller ``name`` (``BASELINES``) for a world of K behaviours."""
    if name not in BASELINES:
        raise ValueError(f"baseline = {name!r} is not allowed: must be one of "
                         f"{sorted(BASELINES)}")
    return BASELINES[name](n_behaviours)
