"""How a population is scored: the evaluation settings with the engine resolved, once.

``evaluation.engine`` ("auto", "jax" or "native") is resolved by :func:`resolve` and nowhere
else: an algorithm resolves it for its controller when it is first asked
(``Algorithm.scoring``; ``antjax.evolve.run`` asks before the memory check, so before any
work), champions read their run's algorithm's record, baselines resolve theirs with
:func:`resolve`. ``score``, the champions' tables, the baselines, ``--dry-run`` and the memory
check (``antjax.engine.memory``) read the record, so on an accelerator they all see the JAX
engine that ``"auto"`` means there.
"""

from __future__ import annotations

from dataclasses import dataclass

from antjax.config import AUTO, EvaluationConfig
from antjax.engine import choose as engines


@dataclass(frozen=True)
class Scoring:
    """The evaluation settings a score needs (``EvaluationConfig``'s meaning), the engine
    resolved. Hashable: it is a static argument of the compiled evaluations."""

    engine: str = "jax"  # "jax" or "native": who runs the episodes
    batch_size: int | str = 0  # individuals at a time: 0 all, "auto" from the free memory
    robot_unroll: int | str = AUTO  # the JAX engine's robot loop (``world.step.robot_unroll``)
    robot_counts: tuple[int, ...] = ()  # hybrid training: one score per robot count
    robot_weights: tuple[float, ...] = ()  # their weights (empty: all 1)
    robot_combine: str = "mean"  # "mean" or "min" over the weighted per-count fitness

    def __post_init__(self) -> None:
        check_engine(self.engine)


def check_engine(engine: str) -> None:
    """Refuse an engine that is not resolved (``"auto"``) or not an engine."""
    if engine not in ("jax", "native"):
        raise ValueError(f"engine = {engine!r} is not allowed: must be 'jax' or 'native' "
                         "(evaluation.engine resolved by antjax.evolve.scoring.resolve)")


def resolve(evaluation: EvaluationConfig, native_supported: bool) -> Scoring:
    """The record of ``evaluation`` for a controller the native engine covers or not
    (``antjax.engine.choose.resolve``: "auto" is native on one CPU device, JAX elsewhere)."""
    return Scoring(engines.resolve(evaluation.engine, native_supported), evaluation.batch_size,
                   evaluation.robot_unroll, evaluation.robot_counts, evaluation.robot_weights,
                   evaluation.robot_combine)


def for_controller(evaluation: EvaluationConfig, controller) -> Scoring:
    """The record of ``evaluation`` for ``controller``: native when the engine has its
    control step."""
    return resolve(evaluation, engines.native_supports(controller))
