"""What every experiment reads off its runs: summaries over seeds of the champions' held-out
metrics, the hand-designed baselines on the same scenarios, and paired comparisons.

A condition's runs are one per seed, and every champion of a seed is scored on that seed's
held-out scenarios (as are the baselines), so conditions are compared seed by seed. Means
over seeds come with 95 % Student-t intervals (one value per run: its champion's mean
held-out fitness), proportions over runs with 95 % Wilson intervals.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from antjax.experiments.study import Study, curve_summary
from antjax.stats import mean_ci, paired, wilson
from antjax.world.scripted import BASELINES

DESIGNER = "designer"  # the hand-designed controller evolution is measured against
PLATEAU_GAIN = 0.02  # fitness gained over the last quarter below which a curve is flat


def held_out(study: Study, folders, **world) -> list[dict]:
    """Each run's champion scored on its seed's held-out scenarios (``world``: changes to
    the world it is scored in, e.g. ``n_robots``)."""
    return [study.evaluate(f, **world) for f in folders]


def per_run(evals: list[dict]) -> dict[str, list[float]]:
    """Each summary metric's per-run values (champions' held-out means), in seed order."""
    names = [k for k, v in evals[0].items() if isinstance(v, dict) and "mean" in v]
    return {k: [e[k]["mean"] for e in evals] for k in names}


def baseline_summary(study: Study, name: str, overrides: list[str], **world) -> dict:
    """Hand-designed controller ``name`` on each seed's held-out scenarios of a condition: the
    mean over seeds (95 % t-interval) and per-seed values of each metric."""
    evals = [study.baseline(name, overrides, seed, **world) for seed in range(study.seeds)]
    runs = per_run(evals)
    return {k: mean_ci(v) for k, v in runs.items()} | {
        "per_run": runs, "bucket_brigade": [e["bucket_brigade"] for e in evals]}


def all_baselines(study: Study, overrides: list[str], **world) -> dict:
    """Every hand-designed controller (``scripted.BASELINES``) as ``baseline_summary``."""
    return {name: baseline_summary(study, name, overrides, **world) for name in BASELINES}


def condition(study: Study, overrides: list[str], **world) -> dict:
    """Run a condition; its curves, its champions' held-out metrics, the baselines on the
    same scenarios, and the champions' paired difference from the greedy baseline."""
    folders = study.runs(overrides)
    return summary(study, folders, held_out(study, folders, **world),
                   all_baselines(study, overrides, **world))


def summary(study: Study, folders: list[Path], evals: list[dict], baselines: dict) -> dict:
    """Means over runs (95 % t-intervals) of the champions' held-out metrics, the training
    curves, how many champions are bucket-brigade solutions and how many solve the task on
    held-out scenarios, the baselines, and ``vs_designer`` / ``vs_greedy`` (champion − the
    designer / greedy, paired by seed)."""
    runs = per_run(evals)
    curves = study.curves(folders)
    threshold = study.base.evaluation.solution_threshold
    solved = int(sum(v > threshold for v in runs["fitness"]))
    return {"folders": [str(f) for f in folders],
            "curve": curve_summary(curves),
            "plateau": plateau(curves),
            "final_training_best": mean_ci(curves[:, -1]),
            **{k: mean_ci(v) for k, v in runs.items()},
            "per_run": runs,
            "fitness_per_run": runs["fitness"],
            "bucket_brigade_runs": int(sum(e["bucket_brigade"] for e in evals)),
            "held_out_solutions": solved,
            "held_out_solutions_ci95": list(wilson(solved, len(evals))),
            "baselines": baselines, **versus_baselines(runs["fitness"], baselines)}


def versus_baselines(fitness: list[float], baselines: dict) -> dict:
    """``vs_designer`` and ``vs_greedy``: per-seed champion fitness − each of the two
    designed controllers' in ``baselines`` (``baselines[name]["per_run"]["fitness"]``),
    paired by seed."""
    return {f"vs_{name}": paired_lists(fitness, baselines[name]["per_run"]["fitness"])
            for name in (DESIGNER, "greedy") if name in baselines}


def paired_lists(a: list[float], b: list[float]) -> dict | None:
    """``stats.paired`` of two per-seed lists (None with fewer than two seeds)."""
    return paired(a, b) if len(a) >= 2 else None


def paired_runs(a: dict, b: dict, metric: str = "fitness") -> dict | None:
    """Two conditions' champions compared seed by seed (``stats.paired``, a − b)."""
    return paired_lists(a["per_run"][metric], b["per_run"][metric])


def plateau(curves: np.ndarray, window: float = 0.25, tolerance: float = PLATEAU_GAIN) -> dict:
    """Whether best-so-far training fitness still rose at the end of the runs: its gain over
    the last ``window`` of the generations (per run, then the mean with a 95 % t-interval),
    and the ``trend`` it shows: "rising" when the interval lies above 0, "plateau" when it
    lies below ``tolerance`` (the runs gain less than that, with confidence), else "unclear"
    (some runs may still rise; the seeds cannot tell). One run: its gain against
    ``tolerance``."""
    best = np.maximum.accumulate(np.asarray(curves, np.float64), axis=1)
    g = best.shape[1] - 1
    start = max(0, g - max(1, int(round(window * g))))
    gain = mean_ci(best[:, -1] - best[:, start])
    lo, hi = gain["ci95"]
    if math.isnan(lo):
        lo = hi = gain["mean"]
    trend = "rising" if lo > 0 and hi >= tolerance else "plateau" if hi < tolerance else \
        "unclear"
    return {"from_generation": start, "to_generation": g, "gain": gain, "trend": trend}


def brigade_rules(study: Study) -> dict[str, float]:
    """The study's bucket-brigade thresholds: the relay rules' (against net deliveries and a
    random team, and the gross one of each champion's evaluation) and SPEC §1.7's
    (hand-offs)."""
    ev = study.base.evaluation
    return {"relay_units": ev.relay_units, "relay_share": ev.relay_share,
            "relay_net_share": ev.relay_net_share, "relay_null_ratio": ev.relay_null_ratio,
            "brigade_ratio": ev.brigade_ratio, "handoffs": ev.brigade_handoffs}


def relay_brigades(relayed: list[float], fitness: list[float], null_relayed: list[float],
                   units: int, rules: dict[str, float]) -> dict:
    """Fig. 9's bucket-brigade rule per run (issue 26, docs/decisions.md), from each run's
    held-out means: relayed units per episode ``relayed``, fitness (the share of the
    ``units`` that end in the dump) and a random team's relayed units on the same scenarios
    ``null_relayed``. A run is a brigade when it relays at least ``relay_units`` per episode,
    at least ``relay_net_share`` per unit that ends in the dump (net deliveries: reshuffling
    inside the dump inflates gross ones) and at least ``relay_null_ratio`` times the random
    team. Returns the per-run verdicts and net shares."""
    net = [max(f * units, 1.0) for f in fitness]  # units in the dump (at least one)
    share = [r / d for r, d in zip(relayed, net, strict=True)]
    ratio = [r / n if n > 0 else math.inf if r > 0 else 0.0
             for r, n in zip(relayed, null_relayed, strict=True)]
    ok = [bool(r >= rules["relay_units"] and s >= rules["relay_net_share"]
               and q >= rules["relay_null_ratio"]) for r, s, q in zip(relayed, share, ratio,
                                                                      strict=True)]
    return {"brigade": ok, "net_share": share}


def add_designer(study: Study, conditions: dict[str, dict],
                 overrides: dict[str, list[str]]) -> None:
    """The designer's summary into each condition of a result made before it existed
    (``conditions[key]["baselines"]``, from the condition's ``overrides[key]``) and its
    ``vs_designer`` (from the champions' per-run fitness, ``conditions[key]["per_run"]``)."""
    for key, o in overrides.items():
        cond = conditions[key]
        cond["baselines"][DESIGNER] = baseline_summary(study, DESIGNER, o)
        cond.update(versus_baselines(cond["per_run"]["fitness"], cond["baselines"]))
