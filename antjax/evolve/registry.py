"""The names of a run config resolved to objects: controller kinds and search algorithms.

``CONTROLLERS[run.controller](run)`` builds the controller, ``ALGORITHMS[run.trainer](run,
controller, params)`` the algorithm that trains it; ``run.trainer`` is the search algorithm a
kind trains with for the config's ``algorithm`` (``antjax.capabilities.TRAINERS``: ant / fc /
pc with "ga" or "es", neat with "neat"). A new kind or algorithm is one entry here (and one in
``antjax.capabilities``, where the config's validation reads what each can do); nothing else
compares these names.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

from antjax.config import RunConfig
from antjax.controllers.ant import ANTController
from antjax.controllers.cued import CuedController
from antjax.controllers.fixed import FCController
from antjax.controllers.neat import NEATController
from antjax.controllers.protocol import Controller
from antjax.evolve.algorithm import Algorithm
from antjax.evolve.es import ES
from antjax.evolve.ga import GA
from antjax.evolve.neat import NEAT
from antjax.world.state import WorldParams


class Registry:
    """Factories by name; an unknown name is a ``ValueError`` naming the config field and the
    allowed names."""

    def __init__(self, field: str, factories: dict[str, Callable[..., Any]]):
        self.field, self._factories = field, dict(factories)

    def __getitem__(self, name: str) -> Callable[..., Any]:
        try:
            return self._factories[name]
        except KeyError:
            allowed = ", ".join(repr(n) for n in self._factories)
            raise ValueError(f"{self.field} = {name!r} is not allowed: must be one of "
                             f"{allowed}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._factories

    def __iter__(self) -> Iterator[str]:
        return iter(self._factories)


CONTROLLERS = Registry("controller", {
    "ant": lambda run: ANTController(run.tissue, run.world.n_behaviours,
                                     evolve_order=run.world.behaviours == "primitives"),
    "fc": lambda run: FCController(run.fixed, run.world.n_behaviours),
    "pc": lambda run: FCController(run.fixed, run.world.n_behaviours, partial=True),
    "neat": lambda run: NEATController(run.world.n_behaviours),
})

ALGORITHMS = Registry("algorithm", {
    "ga": lambda run, controller, params: GA(controller, params, run.ga, run.evaluation),
    "es": lambda run, controller, params: ES(controller, params, run.ga, run.evaluation,
                                             run.es),
    "neat": lambda run, controller, params: NEAT(controller, params, run.evaluation,
                                                 run.ga.population, run.seed),
})


def make_controller(run: RunConfig) -> Controller:
    """The controller named by ``run.controller`` for this world's behaviours, wrapped in a
    ``CuedController`` when the cue layout co-evolves (``cues.evolve``)."""
    controller = CONTROLLERS[run.controller](run)
    if run.cues.evolve:
        return CuedController.for_world(controller, run.cues, run.world)
    return controller


def make_algorithm(run: RunConfig) -> Algorithm:
    """The search algorithm that trains the run's controller on its world (``run.trainer``:
    GA, ES or NEAT)."""
    return ALGORITHMS[run.trainer](run, make_controller(run), WorldParams.from_config(run.world))
