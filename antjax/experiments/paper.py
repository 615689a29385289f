"""The paper's experiments (SPEC §5) as functions of a :class:`Study`.

Each experiment evolves (or resumes) the run folders it needs, evaluates their champions on
held-out scenarios, and returns a JSON-able result; ``figures.FIGURES[name](result)`` draws it
(``antjax.experiments.figures``: all matplotlib lives there). Means
over seeds come with 95 % Student-t intervals (one value per run: its champion's mean
held-out fitness), proportions over runs with 95 % Wilson intervals.

Conditions and the paper's reference values:

* ``fig5`` density — 1, 2, 4, 8, 16 robots, resources fixed: best fitness per generation and
  the optimal density (paper Fig. 5).
* ``fig7`` solutions — the probability that a run finds a solution (its champion's held-out
  fitness > ``evaluation.solution_threshold``, SPEC §1.7) per method: ANT with basis behaviours, ANT
  with primitives and an evolved order, FC, PC, NEAT, OpenAI-ES over FC, all with the study's
  budget (paper Fig. 7), compared seed by seed.
* ``fig8`` scalability — champions evolved with n robots, and by hybrid training on 1 and
  n_max robots together, each evaluated with 1..16 robots (paper Fig. 8).
* ``fig9`` bucket brigades — the fraction of runs whose champion is a bucket-brigade
  solution (SPEC §1.7) per robot count (paper Fig. 9).
* ``fig10`` beacon — beacon on / off × long (300) / short (100) episodes (paper Fig. 10).
* ``table3`` templates — 1, 4, 16 partitions with 4 robots (paper: 71 ± 3, 59 ± 3, 49 ± 3 %).
* ``fig6`` snapshots — a 4-robot champion's episode at chosen timesteps, hand-offs marked.
* ``cues`` — fixed cues vs cues co-evolved with the controller (beacon position, partition
  lines), long and short episodes.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import jax
import numpy as np

from antjax.evolve import champion as champions
from antjax.experiments.common import write_json
from antjax.experiments.figures import FIGURES, HYBRID
from antjax.experiments.study import Study, curve_summary
from antjax.stats import mean_ci, paired, wilson
from antjax.world import render
from antjax.world.events import handoff_events
from antjax.world.scripted import BASELINES

ROBOTS = (1, 2, 4, 8, 16)
TEAM = 4  # robots of the single-count experiments (Table 3, Fig. 6, Fig. 10, cues)
LONG, SHORT = 300, 100
PARTITIONS = (1, 4, 16)
PAPER_TABLE3 = {1: (71, 3), 4: (59, 3), 16: (49, 3)}  # fitness %, mean ± spread
PRIMITIVES = ["world.behaviours=primitives"]
METHODS = {  # Fig. 7: every method on the same world, budget and training scenarios
    "ANT basis": ["controller=ant", "world.behaviours=basis"],
    "ANT primitives": ["controller=ant", *PRIMITIVES],
    "FC": ["controller=fc"],
    "PC": ["controller=pc"],
    "NEAT": ["controller=neat"],
    "ES (FC)": ["controller=fc", "algorithm=es"],
}
NOT_IN_PAPER = ("ES (FC)",)  # Fig. 7 methods of ours: shown, but no claim of the paper on them
BRIGADE_CONTROLLERS = {  # Fig. 9: whose champions are searched for bucket brigades
    "ANT basis": [],
    "ANT primitives": PRIMITIVES,
    "FC": ["controller=fc"],
}
METRICS = ("fitness", "handoffs", "brigade_ratio", "delivered", "removed", "blocked_ratio")


def _robots(n: int) -> list[str]:
    return [f"world.n_robots={n}"]


def _hybrids(study: Study) -> dict[str, list[str]]:
    """Fig. 8's hybrid trainings on the fewest and most robots: the equal-weight mean over
    the two counts (the paper's), the minimum, and the mean of each count's fitness divided by
    the greedy baseline's at that count (so the one-robot term weighs as much as it is hard)."""
    lo, hi = min(ROBOTS), max(ROBOTS)
    both = [f"world.n_robots={hi}", f"evaluation.robot_counts=[{lo}, {hi}]"]
    greedy = [study.baseline("greedy", _robots(n), 0)["fitness"]["mean"] for n in (lo, hi)]
    weights = ", ".join(f"{_significant(1 / max(g, 1e-3))}" for g in greedy)
    return {f"{HYBRID} mean {lo}+{hi}": both,
            f"{HYBRID} min {lo}+{hi}": [*both, 'evaluation.robot_combine="min"'],
            f"{HYBRID} greedy-normalised {lo}+{hi}": [*both,
                                                      f"evaluation.robot_weights=[{weights}]"]}


def _significant(x: float, digits: int = 3) -> float:
    """``x`` rounded to ``digits`` significant digits (stable folder names)."""
    return float(f"{x:.{digits}g}")


def _held_out(study: Study, folders, **world) -> list[dict]:
    return [study.evaluate(f, **world) for f in folders]


def _per_run(evals: list[dict]) -> dict[str, list[float]]:
    """Each summary metric's per-run values (champions' held-out means), in seed order."""
    names = [k for k, v in evals[0].items() if isinstance(v, dict) and "mean" in v]
    return {k: [e[k]["mean"] for e in evals] for k in names}


def baseline_summary(study: Study, name: str, overrides: list[str], **world) -> dict:
    """Hand-designed controller ``name`` on each seed's held-out scenarios of a condition: the
    mean over seeds (95 % t-interval) and per-seed values of each metric."""
    evals = [study.baseline(name, overrides, seed, **world) for seed in range(study.seeds)]
    per_run = _per_run(evals)
    return {k: mean_ci(v) for k, v in per_run.items()} | {
        "per_run": per_run, "bucket_brigade": [e["bucket_brigade"] for e in evals]}


def _baselines(study: Study, overrides: list[str], **world) -> dict:
    """Every hand-designed controller (``scripted.BASELINES``) as ``baseline_summary``."""
    return {name: baseline_summary(study, name, overrides, **world) for name in BASELINES}


def _condition(study: Study, overrides: list[str], **world) -> dict:
    """Run a condition; its curves, its champions' held-out metrics, the baselines on the
    same scenarios, and the champions' paired difference from the greedy baseline."""
    folders = study.runs(overrides)
    return _summary(study, folders, _held_out(study, folders, **world),
                    _baselines(study, overrides, **world))


def _summary(study: Study, folders: list[Path], evals: list[dict], baselines: dict) -> dict:
    """Means over runs (95 % t-intervals) of the champions' held-out metrics, the training
    curves, how many champions are bucket-brigade solutions and how many solve the task on
    held-out scenarios, the baselines, and ``vs_designer`` / ``vs_greedy`` (champion − the
    designer / greedy, paired by seed)."""
    per_run = _per_run(evals)
    curves = study.curves(folders)
    threshold = study.base.evaluation.solution_threshold
    solved = int(sum(v > threshold for v in per_run["fitness"]))
    return {"folders": [str(f) for f in folders],
            "curve": curve_summary(curves),
            "plateau": plateau(curves),
            "final_training_best": mean_ci(curves[:, -1]),
            **{k: mean_ci(v) for k, v in per_run.items()},
            "per_run": per_run,
            "fitness_per_run": per_run["fitness"],
            "bucket_brigade_runs": int(sum(e["bucket_brigade"] for e in evals)),
            "held_out_solutions": solved,
            "held_out_solutions_ci95": list(wilson(solved, len(evals))),
            "baselines": baselines, **versus_baselines(per_run["fitness"], baselines)}


def versus_baselines(fitness: list[float], baselines: dict) -> dict:
    """``vs_designer`` and ``vs_greedy``: per-seed champion fitness − each of the two
    designed controllers' in ``baselines`` (``baselines[name]["per_run"]["fitness"]``),
    paired by seed."""
    return {f"vs_{name}": paired_lists(fitness, baselines[name]["per_run"]["fitness"])
            for name in ("designer", "greedy") if name in baselines}


def paired_lists(a: list[float], b: list[float]) -> dict | None:
    """``stats.paired`` of two per-seed lists (None with fewer than two seeds)."""
    return paired(a, b) if len(a) >= 2 else None



PLATEAU_GAIN = 0.02  # fitness gained over the last quarter below which a curve is flat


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


def _paired_runs(a: dict, b: dict, metric: str = "fitness") -> dict | None:
    """Two conditions' champions compared seed by seed (``stats.paired``, a − b)."""
    return paired_lists(a["per_run"][metric], b["per_run"][metric])


def _density_conditions() -> dict[str, list[str]]:
    return {str(n): _robots(n) for n in ROBOTS}


def density(study: Study) -> dict:
    """Fig. 5: best fitness per generation for each robot count; the optimal density, and the
    optimum's paired difference from every other count."""
    by_n = {n: _condition(study, overrides) for n, overrides in _density_conditions().items()}
    best = max(by_n, key=lambda n: by_n[n]["fitness"]["mean"])
    return {"robots": list(ROBOTS), "conditions": by_n, "optimal_robots": int(best),
            "optimum_vs": {n: _paired_runs(by_n[best], c) for n, c in by_n.items() if n != best}}


def solved_summary(curves: np.ndarray, threshold: float) -> dict:
    """Fig. 7 per method, from the runs' best-fitness curves [runs, generations + 1]: how many
    runs reached a solution on their training scenarios (best fitness > ``threshold``), with a
    95 % Wilson interval, and the best-so-far curve's mean and spread over runs."""
    finals = np.array([c.max() for c in curves])
    solved = int((finals > threshold).sum())
    stacked = np.stack([np.maximum.accumulate(c) for c in curves])
    return {"runs": len(curves), "solved": solved,
            "solved_fraction": solved / len(curves),
            "solved_ci95": list(wilson(solved, len(curves))),
            "final_best_mean": float(finals.mean()), "final_best": finals.tolist(),
            "curve_mean": stacked.mean(0).tolist(), "curve_std": stacked.std(0).tolist()}


def solutions(study: Study) -> dict:
    """Fig. 7: probability of a solution per method, every method with the study's budget
    (population, generations, training scenarios: the same number of episode evaluations).
    A run counts as solved when its champion's mean fitness on the held-out scenarios exceeds
    ``evaluation.solution_threshold`` (the training-scenario count is kept for reference).
    Champions of the same seed are scored on the same held-out scenarios, so methods are also
    compared seed by seed: ``wins[a][b]`` runs in which a's champion beat b's, and
    ``paired[a][b]`` the paired a − b; ``vs_designer`` and ``vs_greedy`` per method likewise."""
    threshold = study.base.evaluation.solution_threshold
    baselines = _baselines(study, [])
    out = {}
    for name, overrides in METHODS.items():
        folders = study.runs(overrides)
        held_out = [e["fitness"]["mean"] for e in _held_out(study, folders)]
        solved = int(sum(f > threshold for f in held_out))
        out[name] = solved_summary(study.curves(folders, "best_fitness"), threshold) | {
            "plateau": plateau(study.curves(folders)),
            "held_out_fitness": mean_ci(held_out), "held_out_per_run": held_out,
            "held_out_solved": solved, "held_out_solved_fraction": solved / len(folders),
            "held_out_solved_ci95": list(wilson(solved, len(folders))),
            **versus_baselines(held_out, baselines),
            "in_paper": name not in NOT_IN_PAPER, "folders": [str(f) for f in folders]}
        if study.progress is not None:
            print(f"{name:15s} solved {solved}/{len(folders)} held out "
                  f"({out[name]['solved']} on training scenarios)  held-out fitness "
                  f"{out[name]['held_out_fitness']['mean']:.3f}", file=study.progress, flush=True)
    per_run = {name: m["held_out_per_run"] for name, m in out.items()}
    return {"methods": out, "solution_threshold": threshold,
            "designer": baselines["designer"]["fitness"], "greedy": baselines["greedy"]["fitness"],
            "wins": {a: {b: int(sum(x > y for x, y in zip(per_run[a], per_run[b], strict=True)))
                         for b in per_run if b != a} for a in per_run},
            "paired": {a: {b: paired_lists(per_run[a], per_run[b]) for b in per_run if b != a}
                       for a in per_run}}


def _scalability_rows(study: Study, trained: dict[str, list[str]]) -> tuple[dict, list[str]]:
    """Fig. 8 rows: each trained condition's champions evaluated with every robot count; and
    the run folders they come from."""
    rows, runs = {}, []
    for label, overrides in trained.items():
        folders = study.runs(overrides)
        runs += [str(f) for f in folders]
        per_m = {str(m): [e["fitness"]["mean"] for e in _held_out(study, folders, n_robots=m)]
                 for m in ROBOTS}
        rows[label] = {m: mean_ci(v) | {"per_run": v} for m, v in per_m.items()}
    return rows, runs


def _scalability_conditions(study: Study) -> tuple[dict, dict]:
    """Fig. 8's trained conditions: label → overrides, basis behaviours (with the hybrids) and
    behaviour primitives."""
    return ({str(n): _robots(n) for n in ROBOTS} | _hybrids(study),
            {str(n): [*_robots(n), *PRIMITIVES] for n in ROBOTS})


def scalability(study: Study) -> dict:
    """Fig. 8: champions trained with n robots (basis behaviours and primitives) and by hybrid
    training on 1 and n_max robots (three weightings, basis behaviours), each evaluated with
    1..16 robots; the baselines at every count; each trained condition's scalability against
    the designer (``scalability_fields``); paired tests of the paper's claims — teams trained
    with more robots do worse alone, primitives beat basis behaviours, hybrids scale best — and
    of each hybrid against the specialist at 1 and at n_max robots; the hybrid weighting
    chosen."""
    trained_basis, trained_prims = _scalability_conditions(study)
    (basis, basis_runs), (prims, prims_runs) = (_scalability_rows(study, trained_basis),
                                                _scalability_rows(study, trained_prims))
    baselines = {kind: {name: {str(m): _baselines(study, [*_robots(m), *extra])[name]["fitness"]
                               for m in ROBOTS} for name in BASELINES}
                 for kind, extra in (("basis", []), ("primitives", PRIMITIVES))}
    alone = {name: {n: paired_lists(rows[n]["1"]["per_run"], rows["1"]["1"]["per_run"])
                    for n in map(str, ROBOTS[1:])}
             for name, rows in (("basis", basis), ("primitives", prims))}
    lo, hi = str(min(ROBOTS)), str(max(ROBOTS))
    hybrids = [label for label in basis if label.startswith(HYBRID)]
    hybrid_vs = {label: {m: paired_lists(basis[label][m]["per_run"], basis[m][m]["per_run"])
                         for m in (lo, hi)} for label in hybrids}
    return {"robots": list(ROBOTS), "folders": basis_runs + prims_runs, "trained": basis,
            "trained_primitives": prims, "greedy": baselines["basis"]["greedy"],
            "baselines": baselines, "trained_n_alone_vs_trained_1": alone,
            "primitives_vs_basis": {m: paired_lists(prims[m][m]["per_run"], basis[m][m]["per_run"])
                                    for m in map(str, ROBOTS)},
            "hybrid_vs_specialist": hybrid_vs,
            **scalability_fields(basis, prims, baselines["basis"]["designer"])}


def scalability_fields(basis: dict, prims: dict, reference: dict) -> dict:
    """Fig. 8's scalability against ``reference`` (a baseline's fitness per count, the
    designer's; scripted, so the same whatever the behaviour set): each trained condition's
    scores (``scalability_scores``), each hybrid's paired difference from every specialist's,
    and the hybrid weighting chosen."""
    hybrids = [label for label in basis if label.startswith(HYBRID)]
    specialists = [label for label in basis if label not in hybrids]
    scores = {kind: {label: scalability_scores(row, reference) for label, row in rows.items()}
              for kind, rows in (("basis", basis), ("primitives", prims))}
    return {"scalability_reference": "designer",
            "scalability": {kind: {label: mean_ci(v) | {"per_run": v}
                                   for label, v in by_label.items()}
                            for kind, by_label in scores.items()},
            "hybrid_vs_specialists_scalability": {
                h: {m: paired_lists(scores["basis"][h], scores["basis"][m]) for m in specialists}
                for h in hybrids},
            "hybrid_choice": hybrid_choice({h: scores["basis"][h] for h in hybrids})}


def scalability_scores(row: dict, reference: dict) -> list[float]:
    """A trained condition's scalability, per run: the worst over the evaluated robot counts
    of its champion's held-out fitness divided by a baseline's mean at that count
    (``row[m]["per_run"]``, ``reference[m]["mean"]`` per count ``m``; the designer's). Dividing
    by a designer puts a lone robot's 0.4 and a team's 0.99 on one scale; the worst count is
    what a controller meant for any team size is worth."""
    counts = list(row)
    return [min(row[m]["per_run"][i] / max(reference[m]["mean"], 1e-3) for m in counts)
            for i in range(len(row[counts[0]]["per_run"]))]


def hybrid_choice(scores: dict[str, list[float]]) -> dict:
    """Fig. 8's choice among hybrid weightings: the one with the highest mean scalability
    (``scalability_scores`` per run, by label)."""
    means = {label: float(np.mean(v)) for label, v in scores.items()}
    return {"scalability": means, "chosen": max(means, key=means.get) if means else None}


def _brigade_conditions() -> dict[tuple[str, int], list[str]]:
    """Fig. 9's conditions: (controller label, robots) → overrides."""
    return {(label, n): [*_robots(n), *extra] for label, extra in BRIGADE_CONTROLLERS.items()
            for n in ROBOTS}


def brigades(study: Study) -> dict:
    """Fig. 9: probability that a run's champion is a bucket-brigade solution per robot count,
    for each of ``BRIGADE_CONTROLLERS``: on relays (``bucket_brigade``: relayed deliveries,
    docs/decisions.md) and, for reference, by SPEC §1.7's rule on hand-offs of any kind, which
    churn passes; the baselines as the null reference (neither may qualify on relays); and the
    ablation: every champion re-scored in a world where no robot can pick up units another
    robot dropped outside the dump (``world.handoffs = false``), whose fitness loss (paired by
    seed) is what the hand-offs were worth."""
    out = {}
    for (label, n), overrides in _brigade_conditions().items():
        folders = study.runs(overrides)
        evals = _held_out(study, folders)
        c = _summary(study, folders, evals, _baselines(study, overrides))
        k, runs = c["bucket_brigade_runs"], len(folders)
        k_any = int(sum(e["handoff_brigade"] for e in evals))
        ablated = [e["fitness"]["mean"] for e in _held_out(study, folders, handoffs=False)]
        out.setdefault(label, {})[str(n)] = {
            "folders": c["folders"], "brigade_runs": k, "runs": runs, "probability": k / runs,
            "ci95": list(wilson(k, runs)),
            "handoff_brigade_runs": k_any, "handoff_probability": k_any / runs,
            "handoff_ci95": list(wilson(k_any, runs)),
            **{m: c[m] for m in c["per_run"]}, "per_run": c["per_run"],
            "baselines": c["baselines"],
            "no_handoffs_fitness": mean_ci(ablated), "no_handoffs_per_run": ablated,
            "handoffs_worth": paired_lists(c["per_run"]["fitness"], ablated)}
    return {"robots": list(ROBOTS), "controllers": out, "thresholds": _brigade_rules(study)}


def _brigade_rules(study: Study) -> dict[str, float]:
    """The study's bucket-brigade thresholds: the relay rule's and SPEC §1.7's (hand-offs)."""
    ev = study.base.evaluation
    return {"relay_units": ev.relay_units, "relay_share": ev.relay_share,
            "brigade_ratio": ev.brigade_ratio, "handoffs": ev.brigade_handoffs}


def _beacon_conditions() -> dict[tuple[bool, int], list[str]]:
    """Fig. 10's conditions: (beacon on, episode length) → overrides."""
    return {(on, t): [f"world.beacon_on={str(on).lower()}", f"world.timesteps={t}",
                      *_robots(TEAM)] for on, t in itertools.product((True, False), (LONG, SHORT))}


def beacon(study: Study) -> dict:
    """Fig. 10: beacon on / off for long and short episodes (4 robots); on vs off paired by
    seed at each episode length."""
    out = {}
    for (on, t), overrides in _beacon_conditions().items():
        out[f"beacon {'on' if on else 'off'}, T={t}"] = _condition(study, overrides) | {
            "beacon_on": on, "timesteps": t}
    on_vs_off = {str(t): _paired_runs(out[f"beacon on, T={t}"], out[f"beacon off, T={t}"])
                 for t in (LONG, SHORT)}
    return {"conditions": out, "on_vs_off": on_vs_off}


def _template_conditions() -> dict[int, list[str]]:
    return {p: [f"world.partitions={p}", *_robots(TEAM)] for p in PARTITIONS}


def templates(study: Study) -> dict:
    """Table 3: template partitions 1, 4, 16 with 4 robots, held-out fitness in %, with the
    greedy baseline per layout and the partitions compared pairwise, paired by seed."""
    out = {}
    for p, overrides in _template_conditions().items():
        c = _condition(study, overrides)
        f = c["fitness"]
        out[str(p)] = c | {"fitness_percent": {"mean": 100 * f["mean"],
                                               "ci95": [100 * v for v in f["ci95"]]},
                           "paper_percent": PAPER_TABLE3[p]}
    pairs = {f"{a} vs {b}": _paired_runs(out[str(a)], out[str(b)])
             for a, b in itertools.combinations(PARTITIONS, 2)}
    return {"conditions": out, "paired": pairs}


def snapshots(study: Study, candidates: int = 20) -> dict:
    """Fig. 6: the best 4-robot champion's held-out episode with the most relayed deliveries
    (then hand-offs, then fitness), as snapshots at 0, T/6, T/2 and T with trajectories and
    hand-off cells marked; which of the located hand-offs took a relay offer."""
    folders = study.runs(_robots(TEAM))
    evals = _held_out(study, folders)
    folder = folders[int(np.argmax([e["fitness"]["mean"] for e in evals]))]
    champ = champions.load_champion(folder)
    table = champions.scenario_table(champ, candidates)
    score = (table["relayed"] * 1e6 + table["handoffs"] * 1000.0
             + table["fitness"])  # most relays, then hand-offs, then fitness
    scenario = int(np.argmax(score))
    params, traj, metrics = champions.champion_episode(champ, scenario)
    events = handoff_events(params, traj)
    t = params.timesteps
    steps = [0, t // 6, t // 2, t]
    png = study.out / "fig6.png"
    render.snapshot_grid(params, traj, steps, png, marks=[(e["t"], e["x"], e["y"])
                                                          for e in events])
    gif = render.render_gif(params, traj, study.out / "fig6.gif", every=2)
    return {"run": str(folder), "scenario": scenario, "candidates": candidates,
            "timesteps": steps, "metrics": metrics,
            "handoff_events": events, "relay_offer_events": sum(e["offer"] for e in events),
            "thresholds": _brigade_rules(study), "png": str(png), "gif": str(gif)}


CUE_CONTROL = "fixed random layout"  # the control: cue genes that never mutate
CUE_BASE = "fixed designed cues"  # what every other cue condition is compared with
CUE_CONDITIONS = {  # condition label: overrides (4 robots; the episode length is added)
    CUE_BASE: [],
    "co-evolved from random": ["cues.evolve=true"],
    "co-evolved from designed": ["cues.evolve=true", 'cues.init="designed"'],
    CUE_CONTROL: ["cues.evolve=true", "cues.layout_seed=1", "cues.p_mutation=0.0"],
}


def _cue_conditions() -> dict[tuple[int, str], list[str]]:
    """The cue experiment's conditions: (episode length, condition label) → overrides."""
    return {(t, name): [f"world.timesteps={t}", *_robots(TEAM), *extra]
            for t in (LONG, SHORT) for name, extra in CUE_CONDITIONS.items()}


def cues(study: Study) -> dict:
    """Fixed designed cues vs cues co-evolved with the controller (beacon position and
    partition lines in the genome) from random layouts and from the designed one, with one
    fixed random layout as the control, for long and short episodes; the champions' layouts;
    each condition paired by seed with the fixed designed cues."""
    out, vs_fixed = {}, {}
    for (t, name), overrides in _cue_conditions().items():
        key, evolved = f"{name}, T={t}", bool(CUE_CONDITIONS[name])
        folders = study.runs(overrides)
        evals = _held_out(study, folders)
        out[key] = _summary(study, folders, evals, _baselines(study, overrides)) | {
            "evolved": evolved, "control": name == CUE_CONTROL, "timesteps": t,
            "layouts": [e["cues"] for e in evals] if evolved else None}
        if evolved:  # the fixed designed cues come first at each length
            vs_fixed[key] = _paired_runs(out[key], out[f"{CUE_BASE}, T={t}"])
    w = study.base.world
    return {"conditions": out, "vs_fixed_designed": vs_fixed, "grid": [w.width, w.height],
            "dump": [*w.dump_origin, w.dump_size]}


EXPERIMENTS = {"fig5": density, "fig7": solutions, "fig8": scalability, "fig9": brigades,
               "fig10": beacon, "table3": templates, "fig6": snapshots, "cues": cues}
CONDITIONS = {  # name: study → every condition (overrides) whose runs the experiment needs
    "fig5": lambda study: list(_density_conditions().values()),
    "fig7": lambda study: list(METHODS.values()),
    "fig8": lambda study: [o for rows in _scalability_conditions(study) for o in rows.values()],
    "fig9": lambda study: list(_brigade_conditions().values()),
    "fig10": lambda study: list(_beacon_conditions().values()),
    "table3": lambda study: list(_template_conditions().values()),
    "fig6": lambda study: [_robots(TEAM)],
    "cues": lambda study: list(_cue_conditions().values()),
}


def run_experiment(name: str, study: Study) -> dict:
    """Run one experiment; writes OUT/NAME.json and OUT/NAME.png (Fig. 6 writes its own)."""
    if name not in EXPERIMENTS:
        raise ValueError(f"experiment {name!r} is not known: choose from {sorted(EXPERIMENTS)}")
    study = study.for_experiment(name)
    base = study.base
    study.evolve(CONDITIONS[name](study))  # every free run first: processes meet at the end
    result = EXPERIMENTS[name](study) | {"scale": study.scale_name, "seeds": study.seeds,
                                         "generations": study.scale.generations,
                                         "held_out": study.scale.held_out,
                                         "budget": {"population": base.ga.population,
                                                    "scenarios": base.evaluation.scenarios,
                                                    "timesteps": base.world.timesteps},
                                         "device": jax.devices()[0].platform}
    write_json(study.out / f"{name}.json", result)
    if name in FIGURES:
        FIGURES[name](result).savefig(study.out / f"{name}.png", dpi=110)
    return result
