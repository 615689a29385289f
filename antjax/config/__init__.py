"""Configuration: frozen dataclasses loaded from TOML and validated.

Every number of SPEC.md is a default here, never a constant in code. Each section is a frozen
dataclass; a field's allowed values live in its metadata (``lo``/``hi`` bounds or ``choices``),
so one generic validator gives every bad value the same kind of message::

    ValueError: world.partitions = 9 is not allowed: must be one of (1, 4, 16)

Cross-field rules (a dumping area that must fit the grid, robots that must all be placeable) are
checked by each section's ``check`` method after the per-field checks.

One module per idea, every public name importable from here (``from antjax.config import X``):
``spec`` (SPEC constants), ``validation`` (the field metadata and its checks), ``sections`` (the
sections and the whole run), ``files`` (TOML in and out, ``--set`` overrides); what each
controller kind and algorithm can do is ``antjax.capabilities``, re-exported here.
"""

from antjax.capabilities import (
    ALGORITHMS,
    CONTROLLERS,
    HYBRID_TRAINERS,
    NO_CUE_COEVOLUTION,
    TRAINERS,
)
from antjax.config.files import (
    REMOVED_KEYS,
    TOP_LEVEL,
    build_section,
    load_run,
    load_toml,
    load_world,
    parse_override,
    to_toml,
)
from antjax.config.sections import (
    SECTIONS,
    CueConfig,
    ESConfig,
    EvaluationConfig,
    FixedConfig,
    GAConfig,
    RunConfig,
    TissueConfig,
    WorldConfig,
)
from antjax.config.spec import (
    AUTO,
    BASIS,
    CONC_UNITS,
    FIXED_MAX_FAN_IN,
    GENE,
    GENE_GRID,
    MAX_SEED,
    N_BEHAVIOURS,
    N_INPUTS,
    NEURON,
    PRIMITIVES,
    WEIGHT_UNITS,
)

__all__ = [
    "ALGORITHMS", "AUTO", "BASIS", "CONC_UNITS", "CONTROLLERS", "FIXED_MAX_FAN_IN", "GENE",
    "GENE_GRID", "HYBRID_TRAINERS", "MAX_SEED", "NEURON", "NO_CUE_COEVOLUTION", "N_BEHAVIOURS",
    "N_INPUTS", "PRIMITIVES",
    "REMOVED_KEYS", "SECTIONS", "TOP_LEVEL", "TRAINERS", "WEIGHT_UNITS", "CueConfig", "ESConfig",
    "EvaluationConfig", "FixedConfig", "GAConfig", "RunConfig", "TissueConfig", "WorldConfig",
    "build_section", "load_run", "load_toml", "load_world", "parse_override", "to_toml",
]
