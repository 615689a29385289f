"""Scenario keys: the one home of every random stream an episode of a run is drawn from.

A scenario is one JAX key; everything random about an episode — its start state (SPEC §1.3,
§6.1) and every step's policy and robot-order keys — is a pure function of it, so an episode
replayed from its key (``antjax world render``, the champion's GIF) is the one that was scored.
The streams, from a run's key ``jax.random.key(seed)``:

- **training**: ``split(fold_in(run key, TRAINING_STREAM), S)`` — drawn once by every trainer
  (GA, ES, NEAT) when a run starts; kept for the whole run unless ``evaluation.resample``,
  which draws ``split(k, S)`` from the generation's own scenario key (:func:`resampled_keys`);
- **held out**: ``split(fold_in(run key, HELD_OUT_STREAM), n)`` — champions and baselines;
  a different ``fold_in`` tag, so they never overlap the training scenarios;
- **one episode**: a scenario key splits into (reset key, run key) (:func:`episode_keys`);
  ``antjax.world.sim`` resets from the first and derives the per-step keys from the second,
  both in ``rollout`` (one episode) and in ``scenario_streams`` (the evaluators' batches).
"""

from __future__ import annotations

import jax

TRAINING_STREAM = 1  # fold_in tag of the training scenarios
HELD_OUT_STREAM = 2  # fold_in tag of the held-out scenarios


def training_keys(run_key, n: int):
    """The run's ``n`` training scenario keys [n] (``run_key``: ``jax.random.key(seed)``)."""
    return jax.random.split(jax.random.fold_in(run_key, TRAINING_STREAM), n)


def resampled_keys(key, n: int):
    """``n`` fresh training scenario keys [n] from a generation's scenario key
    (``evaluation.resample``)."""
    return jax.random.split(key, n)


def held_out_keys(seed: int, n: int):
    """The ``n`` held-out scenario keys [n] of the run with ``seed``."""
    return jax.random.split(jax.random.fold_in(jax.random.key(seed), HELD_OUT_STREAM), n)


def episode_keys(key):
    """(reset key, run key) of one scenario key: the start state comes from the first, the
    per-step policy and robot-order keys (``antjax.world.sim.step_keys``) from the second."""
    parts = jax.random.split(key)
    return parts[0], parts[1]
