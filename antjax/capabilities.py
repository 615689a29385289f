"""What each controller kind and search algorithm can do, by name: the one table of them.

``antjax.config`` validates a run against these tables (it is the floor above: this module
imports nothing of antjax), and ``antjax.evolve.registry`` builds the objects behind the names
(every name here has its factory there; ``tests/test_folder.py`` checks both ways). A new kind
or algorithm is one entry here and one there.
"""

from __future__ import annotations

ALGORITHMS = ("ga", "es")  # values of ``algorithm``
# Controller kind → {value of ``algorithm``: the search algorithm that trains it}. The kinds
# with genome operators of their own (``controllers.protocol.Breedable``) train with this
# package's GA or ES; NEAT breeds with neat-python ("neat", a speciated GA, chosen by the
# default algorithm = "ga").
TRAINERS: dict[str, dict[str, str]] = {
    "ant": {"ga": "ga", "es": "es"},
    "fc": {"ga": "ga", "es": "es"},
    "pc": {"ga": "ga", "es": "es"},
    "neat": {"ga": "neat"},
}
CONTROLLERS = tuple(TRAINERS)  # values of ``controller``
# What the search algorithms can do beyond breeding a controller.
HYBRID_TRAINERS = ("ga", "es")  # evaluation.robot_counts (hybrid training)
NO_CUE_COEVOLUTION = {  # why cues.evolve is refused, by trainer
    "neat": "cue co-evolution is available for the ant, fc and pc controllers, not NEAT (it "
            "breeds with neat-python)",
    "es": "cue co-evolution needs algorithm = \"ga\": ES only searches float genes and the cue "
          "genes are integers and bits",
}
