"""Statistics, and the paper's experiments on a tiny study: shared run folders, cached
champion evaluations, summaries over seeds."""

from __future__ import annotations

import importlib.util
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from antjax.config import load_run
from antjax.evolve import champion as champions
from antjax.evolve import folder as run_folder
from antjax.evolve import run as run_module
from antjax.evolve.baseline import evaluate_baseline
from antjax.experiments import registry, summaries, tables, verdicts
from antjax.experiments import study as study_module
from antjax.experiments.common import Busy, locked, run_or_resume
from antjax.experiments.paper import brigades, scalability, settings, solutions
from antjax.experiments.study import Scale, Study, condition_name
from antjax.stats import mean_ci, paired, t95, t_two_sided_p, welch, wilson


@pytest.mark.parametrize("k, n, lo, hi", [
    (0, 10, 0.0, 0.2775),   # hand-worked: z²/(n+z²) = 3.8416/13.8416
    (10, 10, 0.7225, 1.0),
    (5, 10, 0.2366, 0.7634),
])
def test_wilson_interval(k, n, lo, hi):
    a, b = wilson(k, n)
    assert a == pytest.approx(lo, abs=1e-4) and b == pytest.approx(hi, abs=1e-4)


def test_wilson_interval_holds_the_proportion():
    """At 0 and n the formula's float arithmetic missed the exact bound by one rounding (0 of
    3 gave a lower bound of 5.6e-17, 10 of 10 an upper one below 1), and matplotlib refuses
    the negative error bar that makes."""
    for n in range(1, 60):
        assert wilson(0, n)[0] == 0.0 and wilson(n, n)[1] == 1.0
        for k in range(n + 1):
            lo, hi = wilson(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_wilson_without_runs_is_uninformative():
    assert wilson(0, 0) == (0.0, 1.0)


def test_t_quantiles_match_tables_and_normal_limit():
    assert t95(1) == 12.706 and t95(2) == 4.303 and t95(30) == 2.042
    assert t95(40) == pytest.approx(2.021, abs=2e-3)  # table value
    assert t95(120) == pytest.approx(1.980, abs=2e-3)
    assert t95(100_000) == pytest.approx(1.95996, abs=1e-4)
    with pytest.raises(ValueError, match="degrees of freedom"):
        t95(0)


def test_mean_ci_hand_worked():
    # x = 1, 2, 3: mean 2, s = 1, half width = t(2) · 1 / √3 = 4.303 / 1.7321 = 2.4843.
    out = mean_ci([1.0, 2.0, 3.0])
    assert out["mean"] == 2.0 and out["n"] == 3
    assert out["ci95"] == pytest.approx([2 - 2.4843, 2 + 2.4843], abs=1e-4)
    single = mean_ci([0.5])
    assert single["mean"] == 0.5 and all(v != v for v in single["ci95"])  # NaN: no spread


def test_t_p_values_match_tables():
    for df in range(1, 31):  # the table's 0.975 quantiles have two-sided p = 0.05
        assert t_two_sided_p(t95(df), df) == pytest.approx(0.05, abs=1.5e-4)
    assert t_two_sided_p(2.0, 10) == pytest.approx(0.07339, abs=1e-5)  # tables
    assert t_two_sided_p(1.0, 1) == pytest.approx(0.5, abs=1e-12)  # Cauchy: 1 − 2·atan(1)/π
    assert t_two_sided_p(0.0, 7) == 1.0


def test_paired_comparison_hand_worked():
    # d = 1..5: mean 3, s = 1.5811, t = 3 / (s / √5) = 4.2426; p(t, 4) = 0.01324 (tables);
    # every difference positive: only the all-plus and all-minus sign patterns reach |Σd|.
    out = paired([1, 2, 3, 4, 5], [0, 0, 0, 0, 0])
    assert out["mean_difference"] == 3.0 and out["t"] == pytest.approx(4.24264, abs=1e-5)
    assert out["p_t"] == pytest.approx(0.01324, abs=1e-5)
    assert out["p_sign_flip"] == 2 / 32
    # d = 1, −2, 3: |±1 ± 2 ± 3| is 6, 0, 2, 4 twice each; 6 of 8 are ≥ |Σd| = 2.
    assert paired([1, -2, 3], [0, 0, 0])["p_sign_flip"] == 0.75
    with pytest.raises(ValueError, match="at least 2 pairs"):
        paired([1.0], [0.0])
    # as the page prints it: 20 differences of one sign, t₁₉ huge and sign-flip p = 2 / 2²⁰
    text = tables.pair(paired(np.arange(1.0, 21.0), np.zeros(20)))
    assert text.endswith(", p < 0.001, sign-flip p < 0.001") and "0.000" not in text
    assert [tables.p_value(p) for p in (0.0243, 0.0006, 0.0004, math.nan)] == [
        "p = 0.024", "p = 0.001", "p < 0.001", "p = n/a"]


def test_welch_hand_worked():
    # a: mean 3, s²/n = 0.5; b: mean 2, s²/n = 0.1; t = 1 / √0.6; df = 0.36 / 0.065.
    out = welch([1, 2, 3, 4, 5], [2, 2, 2, 3, 1])
    assert out["t"] == pytest.approx(1.29099, abs=1e-5)
    assert out["df"] == pytest.approx(5.53846, abs=1e-5)
    half = t95(5) * 0.6 ** 0.5  # df rounded down to 5
    assert out["ci95"] == pytest.approx([1 - half, 1 + half], abs=1e-9)


# ------------------------------------------------------------------ studies and experiments

# FC: the study machinery is controller-agnostic and FC compiles far faster than ANT.
FLAT = {"trend": "plateau", "gain": mean_ci([0.0, 0.0])}  # a hand-made flat curve
TINY = Scale(seeds=2, generations=1, held_out=4,
             overrides=("controller=fc", "ga.population=4", "evaluation.scenarios=2",
                        "world.timesteps=12", "world.n_resources=12", "ga.checkpoint_every=1"))


def test_condition_names_share_equal_configs():
    study_base = load_run(None, ["world.n_robots=4"])
    name = lambda *o: condition_name(load_run(None, list(o)), study_base)  # noqa: E731
    assert name() == "base" == name("world.n_robots=4", "seed=3", "evaluation.engine=jax")
    assert name("ga.generations=7") == "ga.generations=7"  # a longer run is not a shorter's
    assert name("world.n_robots=8") == "world.n_robots=8"
    assert (name("evaluation.robot_counts=[1, 16]", "world.n_robots=16")
            == "evaluation.robot_counts=1+16__world.n_robots=16")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """A tiny study with robot counts 1 and 2, Fig. 5 already run."""
    mp = pytest.MonkeyPatch()
    mp.setattr(settings, "ROBOTS", (1, 2))
    mp.setattr(settings, "TEAM", 2)
    s = Study(tmp_path_factory.mktemp("study"), TINY, config=None, progress=None)
    result = registry.run_experiment("fig5", s)
    yield s, result
    mp.undo()


def _run_checking_conditions(name: str, s: Study, monkeypatch) -> dict:
    """``registry.run_experiment`` that also checks that the experiment's ``conditions``
    declare every condition it evolves (the runs evolved first, before any summary waits)."""
    used, runs = [], s.runs
    monkeypatch.setattr(s, "runs", lambda overrides: used.append(overrides) or runs(overrides))
    result = registry.run_experiment(name, s)
    declared = {s.folder(o, 0) for o in registry.EXPERIMENTS[name].conditions(s)}
    assert used and {s.folder(o, 0) for o in used} <= declared
    return result


def test_every_experiment_declares_distinct_loadable_conditions(study):
    s, _ = study
    expected = {"fig5": 2, "fig7": 6, "fig8": 2 + 3 + 2 + 2, "fig9": 3 * 2, "fig10": 4,  # tiny:
                "table3": 3, "fig6": 1, "cues": 8, "readings": 5, "longer": 6,  # 1, 2 robots
                "brigade_world": 3}
    assert set(registry.EXPERIMENTS) == set(expected)
    for name, experiment in registry.EXPERIMENTS.items():
        folders = [s.folder(o, 0) for o in experiment.conditions(s)]  # each config loads
        assert len(folders) == expected[name], name
    # distinct within an experiment, except where conditions coincide by design (Fig. 9's
    # ANT basis counts are Fig. 5's runs; in the tiny study FC is the base controller)
    cues = registry.EXPERIMENTS["cues"].conditions(s)
    assert len(set(map(str, (s.folder(o, 0) for o in cues)))) == 8


def test_an_experiment_evolves_every_free_run_before_it_waits(study, monkeypatch):
    """Two conditions, seed 0 of the first busy in another process: the free runs of both
    come first, then the wait for the busy one — not a wait at the end of each condition."""
    s, _ = study
    order = []

    def fake(config, overrides, folder, generations, progress=None, wait=True):
        order.append((folder.parent.name, folder.name, wait))
        if (folder.parent.name, folder.name) == ("world.n_robots=1", "seed-0") and not wait:
            raise Busy(str(folder))

    monkeypatch.setattr(study_module, "run_or_resume", fake)
    one, two = ["world.n_robots=1"], ["world.n_robots=2"]
    s.evolve([one, two])
    s.runs(one)
    s.runs(two)
    free = [("world.n_robots=1", "seed-0", False), ("world.n_robots=1", "seed-1", False),
            ("world.n_robots=2", "seed-0", False), ("world.n_robots=2", "seed-1", False)]
    assert order[:4] == free and order[4:7] == free[:2] + [("world.n_robots=1", "seed-0", True)]


def test_density_experiment_summarises_seeds(study):
    s, r = study
    saved = json.loads((s.out / "fig5.json").read_text())
    assert saved["optimal_robots"] == r["optimal_robots"] in (1, 2)
    assert (s.out / "fig5.png").stat().st_size > 10_000
    # compiled programs live in the user's cache folder, never in a results folder
    assert not [p for p in s.out.rglob("*") if "cache" in p.name and p.is_dir()]
    for n in ("1", "2"):
        c = saved["conditions"][n]
        assert len(c["folders"]) == 2 and len(c["curve"]["mean"]) == TINY.generations + 1
        per_run = np.array(c["fitness_per_run"])
        assert c["fitness"]["mean"] == pytest.approx(per_run.mean())
        # each run's value is its champion's mean over the held-out scenarios
        ev = champions.evaluate_champion(c["folders"][1], TINY.held_out)
        assert per_run[1] == pytest.approx(ev["fitness"]["mean"])
        # the baselines are scored on the same seed's held-out scenarios, and paired with it
        cfg = s.config([f"world.n_robots={n}"], 1)
        greedy = evaluate_baseline("greedy", cfg, TINY.held_out)["fitness"]["mean"]
        assert c["baselines"]["greedy"]["per_run"]["fitness"][1] == pytest.approx(greedy)
        diffs = per_run - np.array(c["baselines"]["greedy"]["per_run"]["fitness"])
        assert c["vs_greedy"]["mean_difference"] == pytest.approx(diffs.mean())
        assert set(c["baselines"]) == {"designer", "greedy", "random"}
        designer = np.array(c["baselines"]["designer"]["per_run"]["fitness"])
        assert c["vs_designer"]["mean_difference"] == pytest.approx((per_run - designer).mean())
        assert c["plateau"]["to_generation"] == TINY.generations


def test_experiments_share_runs_and_cached_evaluations(study, monkeypatch):
    s, _ = study
    before = sorted(p for p in (s.out / "runs").rglob("metrics.jsonl"))
    stamps = [p.stat().st_mtime_ns for p in before]

    real = champions.evaluate_champion

    def no_evaluation(*a, **k):
        if False in (k.get("handoffs"), k.get("relays")) or k.get("relay_ring") == 1:
            return real(*a, **k)  # Fig. 9's ablations and ring 1: new evaluations
        raise AssertionError("evaluated again instead of using the cache")

    monkeypatch.setattr(champions, "evaluate_champion", no_evaluation)
    monkeypatch.setattr(brigades, "CONTROLLERS", {"FC": []})  # the tiny study's base
    r = _run_checking_conditions("fig9", s, monkeypatch)  # Fig. 5's runs and evaluations
    assert sorted((s.out / "runs").rglob("metrics.jsonl")) == before
    assert [p.stat().st_mtime_ns for p in before] == stamps
    assert set(r["controllers"]["FC"]) == {"1", "2"}
    c = r["controllers"]["FC"]["2"]
    assert c["ci95"] == list(wilson(c["brigade_runs"], c["runs"]))
    assert r["relay_rule"] == brigades.RELAY_RULE and set(c["null_brigades"]) == {
        "designer", "greedy"}
    assert c["brigade_runs"] == sum(c["brigade_per_run"]) and len(c["brigade_per_run"]) == 2
    units = s.config(["world.n_robots=2"]).world.n_resources
    share = [rel / max(f * units, 1) for rel, f in zip(c["per_run"]["relayed"],
                                                       c["per_run"]["fitness"], strict=True)]
    assert c["net_relay_share"]["mean"] == pytest.approx(np.mean(share))
    assert set(c["baselines"]) == {"designer", "greedy", "random"}
    assert c["folders"] == [str(f) for f in s.runs(["world.n_robots=2"])]  # evolution time
    no_relays = [s.evaluate(Path(f), relays=False) for f in c["folders"]]  # cached by then
    assert all(e["world"]["relays"] is False for e in no_relays)
    assert c["relays_worth"] == paired(c["per_run"]["fitness"],
                                       [e["fitness"]["mean"] for e in no_relays])
    # ring 1 counted: bookkeeping only (the same episodes, fitness), never fewer relays
    ring = [s.evaluate(Path(f), relay_ring=1) for f in c["folders"]]
    assert [e["fitness"]["mean"] for e in ring] == c["per_run"]["fitness"]
    assert all(a >= b for a, b in zip(c["ring1_relayed_per_run"], c["per_run"]["relayed"],
                                      strict=True))
    assert sum(line.startswith("| FC | ") for line in brigades._ring_table(r)) == 2


def test_fig9_in_another_world_evolves_there_and_is_never_tallied(study, monkeypatch):
    """Beyond the paper: Fig. 9 made in another world (``brigades.experiment``) puts that
    world into every condition, its baselines and its random null, leaves out the lone robot
    (``brigade_world.teams``), and its section says where it ran; the page shows it apart."""
    from antjax.experiments import report
    from antjax.experiments.beyond import brigade_world

    s, _ = study
    assert brigade_world.teams() == (2,)  # the tiny study's robot counts are 1 and 2
    for o in brigade_world.EXPERIMENT.conditions(s):
        w = s.config(o).world
        assert (w.width, w.height, w.dump_origin, w.beacon_range) == (40, 40, (17, 1), 12.0)
    world = ("world.beacon_range=3.0",)
    monkeypatch.setattr(brigades, "CONTROLLERS", {"FC": []})  # the tiny study's base
    exp = brigades.experiment("brigade_world", "somewhere else", world, brigade_world.teams,
                              of_the_paper=False)
    monkeypatch.setitem(registry.EXPERIMENTS, "brigade_world", exp)
    r = _run_checking_conditions("brigade_world", s, monkeypatch)
    assert r["robots"] == [2] and r["world"] == list(world) and set(r["controllers"]["FC"]) == {
        "2"}
    c = r["controllers"]["FC"]["2"]
    assert c["folders"] == [str(f) for f in s.runs([*world, "world.n_robots=2"])]
    assert "beacon_range=3.0" in c["folders"][0]
    rnd = s.baseline("random", [*world, "world.n_robots=2"], 1)["relayed"]["mean"]
    assert c["baselines"]["random"]["per_run"]["relayed"][1] == rnd  # the null in that world
    assert brigades.section(r)[0].startswith("Every condition in the world `world.beacon_range")
    page = report.render({"brigade_world": r})
    assert "## somewhere else" in page and "Claims of the paper per result" not in page


def test_snapshots_mark_handoffs_of_the_best_champion(study, monkeypatch):
    s, _ = study
    r = _run_checking_conditions("fig6", s, monkeypatch)
    assert r["timesteps"] == [0, 2, 6, 12] and Path(r["png"]).exists()
    assert r["metrics"]["handoffs"] == sum(e["count"] for e in {e["t"]: e for e in
                                                                 r["handoff_events"]}.values())


def test_scalability_rows_hybrids_and_paired_claims(study, monkeypatch):
    s, _ = study
    hybrids = scalability._hybrids(s)
    assert list(hybrids) == ["hybrid mean 1+2", "hybrid min 1+2",
                             "hybrid designer-normalised 1+2"]
    # one hybrid evolved (each is a run like any other; evolving all three adds only time)
    normalised = "hybrid designer-normalised 1+2"
    monkeypatch.setattr(scalability, "_hybrids", lambda study: {normalised: hybrids[normalised]})
    r = _run_checking_conditions("fig8", s, monkeypatch)
    assert list(r["trained"]) == ["1", "2", normalised]
    assert set(r["hybrid_vs_specialist"]) == {normalised}
    row, designer_at = r["trained"][normalised], r["baselines"]["basis"]["designer"]
    worst = [min(row[m]["per_run"][i] / max(designer_at[m]["mean"], 1e-3) for m in ("1", "2"))
             for i in range(TINY.seeds)]
    assert r["scalability"]["basis"][normalised]["per_run"] == pytest.approx(worst)
    assert r["hybrid_choice"] == {"chosen": normalised,
                                  "scalability": {normalised: pytest.approx(np.mean(worst))}}
    assert set(r["hybrid_vs_specialists_scalability"][normalised]) == {"1", "2"}
    assert set(r["scalability"]["primitives"]) == set(r["primitives_vs_basis"]) == {"1", "2"}
    assert len(set(r["folders"])) == TINY.seeds * 5  # trained 1, 2, the hybrid; prims 1, 2
    assert r["baselines"]["basis"]["greedy"] == r["greedy"] and set(r["greedy"]) == {"1", "2"}
    for kind, extra in (("basis", []), ("primitives", settings.PRIMITIVES)):  # each world's own
        assert r["baselines"][kind]["random"]["2"]["mean"] == pytest.approx(np.mean(
            [s.baseline("random", ["world.n_robots=2", *extra], k)["fitness"]["mean"]
             for k in range(TINY.seeds)]))
    assert f"chosen: **{normalised}**" in "\n".join(scalability.section(r))
    weighted = s.config(hybrids[normalised])
    designer = [s.baseline("designer", [f"world.n_robots={n}"], 0)["fitness"]["mean"]
                for n in (1, 2)]
    assert weighted.evaluation.robot_weights == pytest.approx(
        [1 / max(g, 1e-3) for g in designer], rel=5e-3)
    assert s.config(hybrids["hybrid min 1+2"]).evaluation.robot_combine == "min"
    two, one = r["trained"]["2"]["1"]["per_run"], r["trained"]["1"]["1"]["per_run"]
    claim = r["trained_n_alone_vs_trained_1"]["basis"]["2"]
    assert claim["mean_difference"] == pytest.approx(np.mean(np.subtract(two, one)))
    assert set(r["trained_primitives"]) == {"1", "2"}
    assert s.config(["world.n_robots=2", *settings.PRIMITIVES]).world.behaviours == "primitives"
    # FC trained with 1 and 2: in the tiny study FC is the base controller, so its folders
    # are the basis specialists' and ANT basis − FC is 0 (a plain test of the plumbing)
    assert r["trained_fc"] == {m: r["trained"][m] for m in ("1", "2")}
    assert [d["mean_difference"] for d in r["ant_vs_fc_scalability"].values()] == [0, 0]
    blocked = [[e["blocked_ratio"]["mean"] for e in summaries.held_out(
        s, s.runs([f"world.n_robots={n}"]), n_robots=2)] for n in (1, 2)]
    assert r["one_robot_blocked_vs_team"]["basis"] == paired(*blocked)
    assert any(line.startswith("**fixed networks (FC), basis behaviours**")
               for line in scalability.section(r))
    assert (s.out / "fig8.png").exists()


def test_scalability_is_the_worst_count_over_greedy_and_picks_the_hybrid():
    """Hand-worked: greedy 0.2 (1 robot) and 0.8 (16). Per run, "mean" 0.3 / 0.9 → 1.5×,
    1.125× (worst 1.125) and 0.2 / 0.8 → 1; "norm" 0.4 / 0.7 → 2×, 0.875× and 0.5 / 0.8 →
    2.5×, 1: mean scalability 1.0625 vs 0.9375, so "mean" is chosen although "norm" is the
    better one-robot controller in both runs."""
    def row(one, sixteen):
        return {"1": {"per_run": one}, "16": {"per_run": sixteen}}

    greedy = {"1": {"mean": 0.2}, "16": {"mean": 0.8}}
    scores = {"mean": scalability.scalability_scores(row([0.3, 0.2], [0.9, 0.8]), greedy),
              "norm": scalability.scalability_scores(row([0.4, 0.5], [0.7, 0.8]), greedy)}
    assert scores == {"mean": pytest.approx([1.125, 1.0]), "norm": pytest.approx([0.875, 1.0])}
    out = scalability.hybrid_choice(scores)
    assert out == {"chosen": "mean", "scalability": pytest.approx({"mean": 1.0625,
                                                                   "norm": 0.9375})}
    assert scalability.hybrid_choice({})["chosen"] is None


def test_fig8_claims_primitives_and_the_best_scaling_hybrid():
    """Fig. 8's page from a hand-made result (3 seeds, 1 and 16 robots): the scalability
    column, "primitives beat basis", and "a hybrid shows the best scalability" reproduced only
    when it is above every specialist with every paired interval excluding 0; "fixed networks
    show limited scalability" per trained count, and the page's untested line for it only
    while the result has no FC runs."""
    from antjax.experiments import report

    def row(one, sixteen):
        return {"1": mean_ci(one) | {"per_run": one}, "16": mean_ci(sixteen) | {"per_run": sixteen}}

    # with 16 robots the 1-robot controller's moves are blocked 0.30, 0.32, 0.31 of the time,
    # the 16-robot one's 0.20, 0.25, 0.22 (basis); primitives 0.2 both, ± 0.01
    blocked = {"basis": paired([0.30, 0.32, 0.31], [0.20, 0.25, 0.22]),
               "primitives": paired([0.21, 0.19, 0.20], [0.20, 0.20, 0.20])}

    greedy = {"1": mean_ci([0.2] * 3), "16": mean_ci([0.8] * 3)}
    basis = {"1": row([0.30, 0.32, 0.28], [0.60, 0.62, 0.58]),
             "16": row([0.10, 0.12, 0.08], [0.90, 0.92, 0.88]),
             "hybrid mean 1+16": row([0.40, 0.44, 0.42], [0.88, 0.90, 0.86])}
    prims = {"1": row([0.35, 0.36, 0.33], [0.7, 0.7, 0.7]), "16": row([0.2] * 3, [0.5] * 3)}
    # FC trained 1: 0.30 / 0.2, 0.40 / 0.8 … → 0.5, 0.55, 0.5 (ANT basis 0.75, 0.775, 0.725:
    # ANT − FC 0.25, 0.225, 0.225); trained 16: 0.16 / 0.2 → 0.8 (ANT 0.5, 0.6, 0.4)
    fc = {"1": row([0.30] * 3, [0.40, 0.44, 0.40]), "16": row([0.16] * 3, [0.90, 0.92, 0.88])}
    scores = {k: scalability.scalability_scores(v, greedy) for k, v in basis.items()}
    hybrid = "hybrid mean 1+16"
    fields = scalability.scalability_fields({"basis": basis, "primitives": prims, "fc": fc},
                                            greedy)
    assert fields["scalability"]["fc"]["1"]["per_run"] == pytest.approx([0.5, 0.55, 0.5])
    assert fields["ant_vs_fc_scalability"]["1"]["mean_difference"] == pytest.approx(0.7 / 3)
    r = {"robots": [1, 16], "trained": basis, "trained_primitives": prims, "greedy": greedy,
         "baselines": {kind: {"greedy": greedy, "random": {"1": mean_ci([0.01] * 3),
                                                           "16": mean_ci([0.06] * 3)}}
                       for kind in ("basis", "primitives")},
         "trained_n_alone_vs_trained_1": {"basis": {"16": paired(basis["16"]["1"]["per_run"],
                                                                 basis["1"]["1"]["per_run"])}},
         "primitives_vs_basis": {m: paired(prims[m][m]["per_run"], basis[m][m]["per_run"])
                                 for m in ("1", "16")},
         "hybrid_vs_specialist": {},
         "scalability": {"basis": {k: mean_ci(v) for k, v in scores.items()},
                         "primitives": {k: mean_ci(scalability.scalability_scores(v, greedy))
                                        for k, v in prims.items()}},
         "hybrid_vs_specialists_scalability": {hybrid: {m: paired(scores[hybrid], scores[m])
                                                        for m in ("1", "16")}},
         "hybrid_choice": scalability.hybrid_choice({hybrid: scores[hybrid]}),
         "scale": "cpu", "seeds": 3, "generations": 200, "held_out": 1000, "device": "cpu"}
    untested = "\"fixed neural networks show limited scalability\" — needs FC champions"
    assert untested in report.render({"fig8": r})  # a result made before its FC runs
    assert "to develop robot collision avoidance\" — needs" in report.render({"fig8": r})
    r |= {"trained_fc": fc, "ant_vs_fc_scalability": fields["ant_vs_fc_scalability"],
          "one_robot_blocked_vs_team": blocked}
    r["scalability"]["fc"] = fields["scalability"]["fc"]
    assert untested not in report.render({"fig8": r})
    assert "to develop robot collision avoidance\" — needs" not in report.render({"fig8": r})
    lines = scalability.section(r)
    claims = {line.split(" | ")[0][2:]: line for line in lines if "**" in line}
    # scalability: trained 1 → 0.75, 0.775, 0.725 (at 16 robots: 0.60 / 0.8 …), trained
    # 16 → 0.5 (at 1 robot: 0.10 / 0.2 …), the hybrid 1.1, 1.125, 1.075
    assert any(line.startswith("| 1 | 0.300") and line.endswith("| 0.75 [0.69, 0.81] |")
               for line in lines)
    assert "**reproduced** | 0.0052 | the hybrid − each specialist: every test" in claims[
        f"{hybrid} shows the best scalability"]  # its p: the larger of the two paired tests
    assert "the best-scaling specialist (trained 1)" in claims[f"{hybrid} shows the best "
                                                              "scalability"]
    assert "**reproduced**" in claims["behaviour primitives beat basis behaviours (1 robot)"]
    assert "**contradicted**" in claims["behaviour primitives beat basis behaviours (16 "
                                        "robots)"]
    assert "**reproduced**" in claims["teams trained with 16 robots do worse alone (basis)"]
    # §5.2: 1 robot understaffed (trained 16 at 16 − trained 1 at 1 > 0); the 1-robot
    # controller below the 16-robot one in a team of 16 (0.60 vs 0.90)
    assert "**reproduced**" in claims["few robots are understaffed (basis)"]
    assert "**reproduced**" in claims["a 1-robot controller gains little in a team of 16 "
                                      "(basis)"]
    assert "**reproduced**" in claims["fixed networks show limited scalability (trained with 1 "
                                      "robot)"]
    alone = "a controller trained alone lacks collision avoidance"
    assert "**reproduced**" in claims[f"{alone} (basis)"]
    assert "**inconclusive**" in claims[f"{alone} (primitives)"]
    assert "**contradicted**" in claims["fixed networks show limited scalability (trained with "
                                        "16 robots)"]
    assert any(line.startswith("| 16 | 0.160") and line.endswith("| 0.80 [0.80, 0.80] |")
               for line in lines)  # FC's table
    assert f"chosen: **{hybrid}**" in "\n".join(lines)
    assert "| random (baseline) | 0.010 [0.010, 0.010] | 0.060 [0.060, 0.060] | — |" in lines
    tests = [verdicts.order_verdict(paired([1.0, 0.5, 0.9], [0.75, 0.75, 0.75])),
             verdicts.order_verdict(None)]
    verdict = verdicts.all_of(tests, "x")
    assert verdict[0] == verdicts.INCONCLUSIVE and math.isnan(verdict[2])  # one has no p
    tests[1] = verdicts.order_verdict(paired([0.4, 0.5, 0.45], [0.5, 0.6, 0.55]))
    assert verdicts.all_of(tests, "x")[0] == verdicts.CONTRADICTED  # one excludes 0 against


def test_plateau_reads_the_last_quarter_of_best_so_far():
    rising = np.array([[0.1, 0.2, 0.3, 0.4, 0.6], [0.0, 0.1, 0.2, 0.3, 0.51]])
    out = summaries.plateau(rising)
    assert (out["from_generation"], out["to_generation"]) == (3, 4)
    assert out["gain"]["mean"] == pytest.approx(0.205) and out["trend"] == "rising"
    noisy = np.array([[0.1, 0.2, 0.3, 0.4, 0.5], [0.0, 0.1, 0.2, 0.3, 0.6]])
    assert summaries.plateau(noisy)["trend"] == "unclear"  # gains 0.1 and 0.3: t₁ says little
    flat = np.array([[0.1, 0.5, 0.5, 0.5, 0.4], [0.2, 0.6, 0.6, 0.6, 0.6]])
    assert summaries.plateau(flat)["trend"] == "plateau"
    assert summaries.plateau(flat)["gain"]["mean"] == 0
    # gains 0.005, 0.01, 0: mean 0.005, half width 4.303 · 0.005 / √3 = 0.0124 → below 0.02
    small = np.array([[0.5, 0.5, 0.5, 0.5, 0.505], [0.4, 0.4, 0.4, 0.4, 0.41],
                      [0.3, 0.3, 0.3, 0.3, 0.3]])
    assert summaries.plateau(small)["trend"] == "plateau"
    assert summaries.plateau(small, tolerance=0.01)["trend"] == "unclear"
    assert summaries.plateau(rising[:1])["trend"] == "rising"  # one run: 0.2 ≥ 0.02


def test_study_rejects_bad_scale_and_seeds(tmp_path):
    with pytest.raises(ValueError, match="scale = 'huge' is not allowed"):
        Study(tmp_path, "huge")
    with pytest.raises(ValueError, match="seeds = 0 is not allowed"):
        Study(tmp_path, "cpu", seeds=0)


def test_study_overrides_get_their_own_folders(tmp_path):
    plain = Study(tmp_path, TINY, config=None, progress=None)
    prims = Study(tmp_path, TINY, config=None, overrides=("world.behaviours=primitives",),
                  progress=None)
    assert plain.folder([], 0).parent.name == "base"
    assert prims.folder(["world.n_robots=2"], 1) == (
        tmp_path / "runs" / "world.behaviours=primitives__world.n_robots=2" / "seed-1")
    assert prims.config([]).world.behaviours == "primitives"


def test_a_folder_with_another_config_is_refused(study):
    s, r = study
    folder = Path(r["conditions"]["1"]["folders"][0])
    with pytest.raises(ValueError, match="another config"):
        run_or_resume(None, [*TINY.overrides, "world.n_robots=1", "seed=0", "ga.elite=2"],
                      folder, TINY.generations)


def test_a_busy_seed_is_left_for_later(study, monkeypatch):
    # Another process holds seed 0's lock: the study first does seed 1, then waits for 0.
    s, _ = study
    order = []

    def fake(config, overrides, folder, generations, progress=None, wait=True):
        order.append((folder.name, wait))
        if folder.name == "seed-0" and not wait:
            raise Busy(str(folder))

    monkeypatch.setattr(study_module, "run_or_resume", fake)
    s.runs(["world.n_robots=1"])
    assert order == [("seed-0", False), ("seed-1", False), ("seed-0", True)]


def test_lock_is_exclusive_between_processes(tmp_path):
    folder = tmp_path / "run"
    code = ("import fcntl, sys, time; fh = open(sys.argv[1], 'w'); "
            "fcntl.flock(fh, fcntl.LOCK_EX); print('held', flush=True); time.sleep(30)")
    other = subprocess.Popen([sys.executable, "-c", code, str(tmp_path / "run.lock")],
                             stdout=subprocess.PIPE, text=True)
    try:
        assert other.stdout.readline().strip() == "held"
        with pytest.raises(Busy), locked(folder, wait=False):
            pass
    finally:
        other.kill()
        other.wait()
    with locked(folder, wait=False):  # released when the holder died
        pass


def test_solved_summary_hand_worked():
    curves = np.array([[0.1, 0.95, 0.5], [0.2, 0.3, 0.4], [0.0, 0.9, 0.9]])
    r = solutions.solved_summary(curves, 0.9)  # 0.9 itself is not a solution (fitness > 0.9)
    assert (r["runs"], r["solved"], r["solved_fraction"]) == (3, 1, 1 / 3)
    assert r["solved_ci95"] == list(wilson(1, 3)) and r["final_best"] == [0.95, 0.4, 0.9]
    assert r["curve_mean"] == pytest.approx([0.3 / 3, 2.15 / 3, 2.25 / 3])  # best so far
    assert solutions.solved_summary(curves, 0.35)["solved"] == 3


def test_cpu_scale_is_the_papers_generation():
    """``--scale cpu`` (docs/results.md): the paper's population, scenarios and episode length
    for its 200 generations, with at least five seeds and 1,000 held-out scenarios."""
    s = Study("unused", "cpu", progress=None)
    run = s.config([])
    assert (run.ga.population, run.evaluation.scenarios, run.world.timesteps) == (100, 100, 300)
    assert s.scale.generations == run.ga.generations == 200
    assert s.seeds >= 5 and s.scale.held_out == 1000


def test_solution_probability_experiment(study, monkeypatch):
    from PIL import Image

    s, _ = study
    # Two "methods" whose runs Fig. 5 already evolved: the experiment only reads their curves.
    methods = {"one robot": ["world.n_robots=1"], "two robots": ["world.n_robots=2"]}
    monkeypatch.setattr(solutions, "METHODS", methods)
    r = _run_checking_conditions("fig7", s, monkeypatch)
    assert list(r["methods"]) == list(methods) and r["solution_threshold"] == 0.9
    for name, overrides in methods.items():
        folders = s.runs(overrides)
        curves = Study.curves(folders, "best_fitness")
        m = r["methods"][name]
        assert m["final_best"] == curves.max(1).tolist() and m["runs"] == TINY.seeds
        assert m["folders"] == [str(f) for f in folders]  # results_report's generation time
        assert m["plateau"] == summaries.plateau(Study.curves(folders))
        assert m["solved"] == int((curves.max(1) > 0.9).sum())
        held = [champions.evaluate_champion(f, TINY.held_out)["fitness"]["mean"]
                for f in folders]
        assert m["held_out_per_run"] == pytest.approx(held)
        assert m["held_out_solved"] == sum(h > 0.9 for h in held)
        greedy = [s.baseline("greedy", [], seed)["fitness"]["mean"] for seed in range(TINY.seeds)]
        assert m["vs_greedy"] == paired(held, greedy)
    one, two = (r["methods"][k]["held_out_per_run"] for k in methods)
    assert r["wins"]["one robot"]["two robots"] == np.sum(np.greater(one, two))
    assert r["wins"]["two robots"]["one robot"] == np.sum(np.greater(two, one))
    assert r["paired"]["two robots"]["one robot"] == paired(two, one)
    assert json.loads((s.out / "fig7.json").read_text())["methods"] == r["methods"]
    with Image.open(s.out / "fig7.png") as png:
        assert png.size == (int(16.5 * 110), 4 * 110)  # three 5.5 x 4 in panels at 110 dpi


def test_report_renders_the_experiments_json(study, tmp_path):
    from antjax.experiments import report

    s, _ = study
    results = {p.stem: json.loads(p.read_text()) for p in s.out.glob("*.json")
               if p.stem in registry.EXPERIMENTS}  # not the study's bits.json
    assert "fig5" in results  # the fixture ran it; others when their tests ran first
    text = report.render(results)
    fig5 = results["fig5"]
    for c in fig5["conditions"].values():  # every number is the JSON's, formatted
        assert tables.ci(c["fitness"]) in text and tables.pair(c["vs_greedy"]) in text
    assert f"optimum at {fig5['optimal_robots']} robots" in text
    missing = set(registry.EXPERIMENTS) - set(results)
    for name in missing:  # a custom scale: no --scale to name
        assert f"`python scripts/experiment.py {name}`" in text
    cpu20 = report.render({"fig5": fig5 | {"scale": "cpu20"}})  # a named scale: its flag
    assert all(f"`python scripts/experiment.py {name} --scale cpu20`" in cpu20 for name in missing)
    episodes = TINY.generations + 1
    assert f"P 4 × ({TINY.generations} + 1) generations × S 2 = {4 * episodes * 2:,}" in text
    # the script copies the JSON and figures, and writes the page from the copies
    spec = importlib.util.spec_from_file_location(
        "results_report", Path(__file__).parents[1] / "scripts" / "results_report.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    out, figures = tmp_path / "results.md", tmp_path / "figures"
    assert script.main(["--results", str(s.out), "--scale", "custom", "--figures",
                        str(figures), "--out", str(out)]) == 0
    assert (figures / "fig5_custom.json").exists() and (figures / "fig5_custom.png").exists()
    spent = json.loads((figures / "fig5_custom.json").read_text())["evolution"]
    runs = {f for c in fig5["conditions"].values() for f in c["folders"]}
    assert spent["runs"] == len(runs) == TINY.seeds * 2 and spent["seconds"] > 0
    assert f"Evolution: {len(runs)} runs" in out.read_text()
    assert spent["per_run"] == {f: pytest.approx(study_module.generation_seconds(Path(f)))
                                for f in sorted(runs)}
    every = {}  # the page's runs: those of every result copied (others ran in this process)
    for copy in figures.glob("*_custom.json"):
        every |= json.loads(copy.read_text())["evolution"]["per_run"]
    hours = tables.num(sum(every.values()) / 3600, 1)
    assert f"In all, the page rests on {len(every)} runs (a run several experiments share " \
        f"counted once) and {hours} h" in out.read_text()
    copied = json.loads((figures / "fig5_custom.json").read_text())
    twice = report._budget({"fig5": copied, "fig10": copied})  # the same runs in two results
    assert f"rests on {len(runs)} runs" in twice[-1]  # are counted once
    assert "![Fig. 5" in out.read_text() and tables.ci(fig5["conditions"]["1"]["fitness"]) in \
        out.read_text()
    # a result of an older definition of a named scale is left out and its copy removed
    stale = figures / "fig5_cpu.json"
    stale.write_text(json.dumps(fig5 | {"scale": "cpu", "generations": 20}))
    assert script.main(["--results", str(tmp_path / "none"), "--scale", "cpu", "--figures",
                        str(figures), "--out", str(out)]) == 0
    assert not stale.exists() and "`python scripts/experiment.py fig5`" in out.read_text()


def test_baselines_are_cached_by_world_and_rules_not_by_condition(tmp_path, monkeypatch):
    """A baseline depends on the world, the evaluation's rules and the seed only: conditions
    that differ in the controller or the GA share one cached evaluation; another world, rule
    or seed is scored anew."""
    calls = []

    def fake(name, run, scenarios, **world):
        calls.append((name, run.world.n_robots, run.evaluation.relay_share, run.seed))
        return {"baseline": name, "fitness": {"mean": 0.25}}

    monkeypatch.setattr(study_module, "evaluate_baseline", fake)
    s = Study(tmp_path, TINY, config=None, progress=None)
    for overrides in ([], ['controller="pc"'], ["ga.population=6"]):
        assert s.baseline("greedy", overrides, 0)["fitness"]["mean"] == 0.25
    assert calls == [("greedy", 4, 0.1, 0)]
    s.baseline("greedy", ["world.n_robots=2"], 0)
    s.baseline("greedy", ["evaluation.relay_share=0.2"], 0)
    s.baseline("greedy", ['controller="pc"'], 1)
    s.baseline("random", [], 0)
    assert calls[1:] == [("greedy", 2, 0.1, 0), ("greedy", 4, 0.2, 0), ("greedy", 4, 0.1, 1),
                         ("random", 4, 0.1, 0)]
    assert sorted(p.name for p in (tmp_path / "baselines").iterdir()) == [
        "base", "evaluation.relay_share=0.2", "world.n_robots=2"]


def test_table3_section_compares_partitions_and_the_designer():
    """Table 3's page from a hand-made result: the paired claims, the paper's three levels,
    and "evolution beats a designer" per partition count with its verdict (greedy beside)."""
    from antjax.experiments.paper import templates

    def cond(values, level, greedy=0.58, designer=0.65):
        runs = np.array(values)
        n = len(runs)
        return {"fitness": mean_ci(runs), "fitness_per_run": list(runs),
                "baselines": {"greedy": {"fitness": mean_ci([greedy] * n)},
                              "designer": {"fitness": mean_ci([designer] * n)}},
                "paper_percent": [level, 3], "plateau": FLAT,
                "vs_greedy": paired(runs, [greedy] * n),
                "vs_designer": paired(runs, [designer] * n)}

    conditions = {"1": cond([0.70, 0.72, 0.74], 71), "4": cond([0.50, 0.62, 0.55], 59),
                  "16": cond([0.60, 0.61, 0.59], 49)}
    r = {"conditions": conditions,
         "paired": {"1 vs 4": paired([0.70, 0.72, 0.74], [0.50, 0.62, 0.55])}}
    text = "\n".join(templates.section(r))
    assert "| 1 | 72 [67, 77] | 70, 72, 74 | 74 | 65 [65, 65] | 58 [58, 58] |" in text
    rows = {line.split(" | ")[0][2:]: line for line in text.splitlines() if "**" in line}
    # 72 [67.0, 77.0] % holds 71 and neither 59 nor 49: reproduced; 55.7 [40.6, 70.7] holds
    # 59 and 49 (uninformative); 60 [57.5, 62.5] % excludes 49
    assert "| 72.0 [67.0, 77.0] | **reproduced** |" in rows["4 robots, 1 partition: 71 %"]
    assert "**inconclusive**" in rows["4 robots, 4 partitions: 59 %"]
    assert "**contradicted**" in rows["4 robots, 16 partitions: 49 %"]
    one = rows["evolution beats a designer (1 partition)"]
    assert "ANT − designer: +0.070" in one and "− greedy: +0.140" in one
    assert "best run 0.740" in one and "**reproduced**" in one  # +0.05, +0.07, +0.09
    assert "**inconclusive**" in rows["evolution beats a designer (4 partitions)"]


def test_fig7_section_compares_methods_seed_by_seed():
    """Fig. 7's page from a hand-made result (3 seeds): the wins table, the paper's claims on
    its own methods with their verdicts, and no claim on a method of ours (ES)."""
    per_run = {"ANT basis": [0.50, 0.56, 0.60], "ANT primitives": [0.92, 0.70, 0.80],
               "FC": [0.60, 0.65, 0.70], "PC": [0.40, 0.45, 0.50], "ES (FC)": [0.1, 0.2, 0.3]}

    def method(v, in_paper=True):
        solved = sum(x > 0.9 for x in v)
        return {"runs": 3, "solved": solved, "held_out_per_run": v,
                "held_out_solved": solved, "held_out_solved_ci95": list(wilson(solved, 3)),
                "held_out_fitness": mean_ci(v), "vs_greedy": paired(v, [0.5] * 3),
                "in_paper": in_paper, "plateau": FLAT}

    r = {"methods": {k: method(v, k != "ES (FC)") for k, v in per_run.items()},
         "greedy": mean_ci([0.5] * 3),
         "wins": {a: {b: int(np.sum(np.greater(va, vb))) for b, vb in per_run.items()
                      if b != a} for a, va in per_run.items()},
         "paired": {a: {b: paired(va, vb) for b, vb in per_run.items() if b != a}
                    for a, va in per_run.items()}}
    text = "\n".join(solutions.section(r))
    assert "| FC | 3 | 0 | — | 3 | 3 |" in text  # FC beat ANT basis in all 3 runs
    assert "| ANT basis beats FC | higher | ANT basis − FC: −0.097 [−0.111, −0.082]" in text
    claims = {line.split(" | ")[0][2:]: line for line in text.splitlines()
              if "**" in line}
    most_likely = "ANT, particularly with primitives, is the most likely to find a solution"
    assert "**inconclusive** | 1 |" in claims[most_likely]  # 1 of 3 vs 0 of 3: Fisher p = 1
    for m in r["methods"].values():  # 5/5 against 0/5 each: Fisher p = 2/252
        m |= {"runs": 5, "held_out_solved": 0}
    r["methods"]["ANT primitives"] |= {"held_out_solved": 5}
    again = {line.split(" | ")[0][2:]: line for line in solutions.section(r) if "**" in line}
    assert "**reproduced** | 0.0079 |" in again[most_likely]
    assert "**contradicted**" in claims["ANT basis beats FC"]
    assert "**reproduced**" in claims["ANT basis beats PC"]  # +0.10, +0.11, +0.10
    assert "**contradicted**" in claims["FC is the worst method"]  # ANT basis < FC
    assert "2 test(s) against the paper" in claims["FC is the worst method"]  # ANT basis, PC
    assert "**reproduced**" in claims["FC finds no solution"]
    assert not any("ES" in k for k in claims)  # shown in the tables, no paper claim on it
    assert "| ES (FC) | 0/3 [0.00, 0.56] | 0/3 |" in text


def test_cue_claims_read_the_control_the_other_way():
    """docs/results.md's cue claims: a co-evolved layout should beat the fixed designed cues,
    the control (a fixed random layout) should lose to them — the same paired difference
    reads as reproduced for one and not for the other."""
    from antjax.experiments.paper import cues

    def condition(per_run, control=False):
        return {"fitness": mean_ci(per_run), "fitness_per_run": per_run,
                "held_out_solutions": 0, "vs_greedy": None, "control": control,
                "layouts": None, "plateau": FLAT}

    base, higher, lower = [0.5, 0.6, 0.7], [0.6, 0.75, 0.8], [0.3, 0.45, 0.5]
    r = {"conditions": {"fixed designed cues, T=100": condition(base),
                        "co-evolved from random, T=100": condition(higher),
                        "fixed random layout, T=100": condition(lower, control=True)},
         "vs_fixed_designed": {"co-evolved from random, T=100": paired(higher, base),
                               "fixed random layout, T=100": paired(lower, base)},
         "dump": [8, 8, 4]}
    lines = cues.section(r)
    rows = [line for line in lines if "vs fixed designed cues" in line]
    assert len(rows) == 2 and "**reproduced**" in rows[0] and "(control)" not in rows[0]
    # the control is the project's own check: shown apart, after the claims, not a verdict
    assert "(control)" in rows[1] and "| passed |" in rows[1] and "**" not in rows[1]
    assert lines.index(rows[1]) > lines.index(next(x for x in lines if "own checks" in x))
    r["vs_fixed_designed"]["fixed random layout, T=100"] = paired(higher, base)
    control = [line for line in cues.section(r) if "(control)" in line]
    assert len(control) == 1 and "| failed |" in control[0]


def test_fig9_claims_compare_brigade_counts_by_fisher():
    """Fig. 9's page from a hand-made result (5 seeds): "more robots, more brigades" and the
    controller comparisons count brigade champions and call a difference reproduced only
    when Fisher's exact p < 0.05; the efficiency claim reads the relay ablation's paired loss
    (a result made before it: the hand-off ablation's)."""
    def cell(k, worth, relays=None):
        one = mean_ci([0.01, 0.02])
        return {"brigade_runs": k, "runs": 5, "ci95": list(wilson(k, 5)),
                "handoff_brigade_runs": 5, "handoff_ci95": list(wilson(5, 5)),
                "relayed": one, "relay_share": one, "handoffs": one,
                "baselines": {"random": {"handoffs": {"mean": 3.0}, "relayed": {"mean": 0.0},
                                         "bucket_brigade": [False] * 5}},
                "handoffs_worth": paired(worth, [0.5] * 5)} | (
                    {"relays_worth": paired(relays, [0.5] * 5)} if relays else {})

    # fitness with hand-offs vs 0.5 without them: hand-offs help, or hurt
    helps, hurts = [0.7, 0.8, 0.75, 0.72, 0.78], [0.4, 0.5, 0.45, 0.42, 0.48]
    flat = [0.52, 0.47, 0.55, 0.46, 0.51]  # without relays about as good: they were not worth it
    r = {"thresholds": {"relay_units": 3, "relay_share": 0.1, "brigade_ratio": 0.1,
                        "handoffs": 1},
         "controllers": {"ANT basis": {"1": cell(0, helps), "2": cell(1, helps),
                                       "4": cell(1, helps), "16": cell(3, helps)},
                         "ANT relays": {"2": cell(1, helps), "16": cell(3, helps, flat)},
                         "ANT primitives": {"1": cell(0, helps), "2": cell(0, helps),
                                            "4": cell(2, helps), "16": cell(5, hurts)},
                         "FC": {n: cell(0, helps) for n in ("1", "2", "4", "16")}}}
    claims = {line.split(" | ")[0][2:]: line for line in brigades.section(r) if "**" in line}
    assert "**reproduced** | 0.0079 | more often; Fisher's exact p = 0.008" in \
        claims["more robots, more brigades (ANT primitives)"]  # 0/5 → 5/5: 2/252
    assert "**inconclusive**" in claims["more robots, more brigades (ANT basis)"]  # 1/5 → 3/5
    assert "**inconclusive** | 1 | no brigade champion in either" in \
        claims["more robots, more brigades (FC)"]
    # pooled over teams of 2+ robots: primitives 7/15, basis 5/15, FC 0/15
    assert "ANT primitives 7/15 vs ANT basis 5/15 | **inconclusive**" in \
        claims["ANT primitives forms more brigades than ANT basis"]
    assert "ANT primitives 7/15 vs FC 0/15 | **reproduced**" in \
        claims["fixed networks fail to use brigades"]  # Fisher p = 0.0063
    worth = "a bucket brigade makes the team more efficient ({}, 16 robots)"
    assert "**reproduced**" in claims[worth.format("ANT basis")]  # 3/5 brigades; they help
    # hand-offs help, relays do not: the claim reads the relays
    assert "**inconclusive**" in claims[worth.format("ANT relays")]
    assert f"without relays: {tables.pair(paired(flat, [0.5] * 5))}" in claims[worth.format(
        "ANT relays")]
    assert "**inconclusive**" in claims[worth.format("ANT primitives")]  # hurt, p = 0.053
    assert "(the opposite direction)" in claims[worth.format("ANT primitives")]
    assert "**inconclusive** | n/a | no brigade champion: an ablation's loss" in \
        claims[worth.format("FC")]  # they help, but no brigade
    assert "Null controllers that pass the relay rule: none." in brigades.section(r)


RULES = {"relay_units": 1.0, "relay_net_share": 0.1, "relay_null_ratio": 5.0}


@pytest.mark.parametrize("relayed, fitness, null, brigade, why", [
    (4.97, 0.9, 0.006, True, "the issue's 8-robot champion: 18 % of 27 units, 800× random"),
    (0.9, 0.2, 0.0, False, "under one relayed unit per episode"),
    (2.0, 0.8, 0.1, False, "2 of 24 units in the dump: 8 % < 10 %"),
    (2.0, 0.5, 0.5, False, "4× the random team's relays < 5×"),
    (2.0, 0.5, 0.25, True, "8× the random team, 13 % of 15 units"),
    (1.0, 0.0, 0.0, True, "an empty dump counts as one unit: 1 relay = 100 %"),
])
def test_the_relay_rule_counts_net_deliveries_and_a_random_team(relayed, fitness, null,
                                                                 brigade, why):
    """Hand-worked (30 units): Fig. 9's rule needs the floor, the share of the units that end
    in the dump and the ratio to a random team on the same scenarios, all three."""
    got = summaries.relay_brigades([relayed], [fitness], [null], 30, RULES)
    assert got["brigade"] == [brigade], why
    assert got["net_share"][0] == pytest.approx(relayed / max(fitness * 30, 1))


def test_fig9_page_names_the_rule_its_result_was_made_with():
    """A result made with issue 26's rule shows it and the gross rule beside it; an older
    result keeps the gross rule's description (docs/figures made before it render as they
    were)."""
    one = mean_ci([0.5, 1.5])
    cell = {"brigade_runs": 1, "runs": 2, "ci95": list(wilson(1, 2)), "gross_brigade_runs": 0,
            "gross_ci95": list(wilson(0, 2)), "handoff_brigade_runs": 2,
            "handoff_ci95": list(wilson(2, 2)), "relayed": one, "relay_share": one,
            "net_relay_share": mean_ci([0.2, 0.3]), "handoffs": one,
            "null_brigades": {"designer": [False, False], "greedy": [False, True]},
            "baselines": {"random": {"handoffs": {"mean": 3.0}, "relayed": {"mean": 0.01},
                                     "bucket_brigade": [False, False]}},
            "handoffs_worth": paired([0.6, 0.7], [0.5, 0.5])}
    r = {"thresholds": {**RULES, "relay_share": 0.1, "brigade_ratio": 0.1, "handoffs": 1},
         "controllers": {"ANT basis": {"1": cell, "2": cell}}, "relay_rule": brigades.RELAY_RULE}
    text = "\n".join(brigades.section(r))
    assert "≥ 5.0× a random team in the same world" in text
    assert "| ANT basis | 2 | 1/2 [0.09, 0.91] | 0/2 [0.00, 0.66] | 2/2" in text
    assert "| 0.250 [−0.385, 0.885] |" in text  # relays per net delivery
    assert "Null controllers that pass the relay rule: greedy with 1 robots, greedy with 2" in text
    old = {k: v for k, v in r.items() if k != "relay_rule"}
    assert "the gross rule of the results made before issue 26" in "\n".join(brigades.section(old))


def test_fig6_claim_applies_the_relay_rule_to_the_episode_shown():
    """Fig. 6's "evidence for a bucket brigade": the relay rule on the one episode shown —
    1 relayed of 59 deliveries fails the 10 % share, 8 of 40 passes."""
    from antjax.experiments import report
    from antjax.experiments.paper import snapshots

    r = {"scale": "cpu", "seeds": 5, "generations": 200, "held_out": 1000, "device": "cpu",
         "run": "runs/base/seed-2", "scenario": 2, "candidates": 20, "timesteps": [0, 50],
         "handoff_events": [{"offer": True}], "relay_offer_events": 1,
         "thresholds": {"relay_units": 1.0, "relay_share": 0.1},
         "metrics": {"fitness": 0.9, "handoffs": 4, "delivered": 59, "relayed": 1,
                     "relay_share": 1 / 59}}
    row = next(line for line in snapshots.section(r) if "**" in line)
    assert "relayed 1 of 59 deliveries (1.7 %)" in row and "**inconclusive**" in row
    assert "of 20 held-out scenarios" in row
    page = report.render({"fig6": r})
    assert "| Fig. 6 — snapshots of a 4-robot champion | 0 | 1 | 0 |" in page
    assert "| all | **0** | **1** | **0** |" in page
    r["metrics"] |= {"delivered": 40, "relayed": 8, "relay_share": 0.2}
    assert "**reproduced** | n/a | the episode passes" in "\n".join(snapshots.section(r))
    assert "| all | **1** | **0** | **0** |" in report.render({"fig6": r})


def _paired_of(diffs) -> dict:
    return paired(np.asarray(diffs, float), np.zeros(len(diffs)))


def test_three_labels_on_paired_differences():
    from antjax.experiments.verdicts import CONTRADICTED, INCONCLUSIVE, REPRODUCED, order_verdict

    clear = _paired_of([0.10, 0.12, 0.11, 0.09, 0.13])
    assert order_verdict(clear)[0] == REPRODUCED
    assert order_verdict(clear, -1)[0] == CONTRADICTED  # the paper said "lower"
    # an interval that includes 0 is inconclusive whatever the mean's sign, and says how many
    # seeds would settle it: mean 0.02, sd 0.1 → the first n with t·0.1/√n < 0.02 (n = 99)
    noisy = _paired_of([0.15, -0.1, 0.12, -0.08, 0.01])
    for direction in (1, -1):
        verdict, why, p = order_verdict(noisy, direction)
        assert verdict == INCONCLUSIVE and p == pytest.approx(noisy["p_t"])
        sd = float(np.std([0.15, -0.1, 0.12, -0.08, 0.01], ddof=1))
        from antjax.stats import seeds_to_settle
        assert f"about {seeds_to_settle(0.02, sd)} seeds would settle it" in why
    assert "the paper's direction" in order_verdict(noisy)[1]
    assert "the opposite direction" in order_verdict(noisy, -1)[1]
    assert order_verdict(None)[0] == INCONCLUSIVE


def test_three_labels_on_proportions_by_fisher():
    from antjax.experiments.verdicts import (
        CONTRADICTED,
        INCONCLUSIVE,
        REPRODUCED,
        proportion_verdict,
    )

    assert proportion_verdict((5, 5), (0, 5))[0] == REPRODUCED  # p = 2/252
    assert proportion_verdict((0, 5), (5, 5))[0] == CONTRADICTED
    verdict, why, p = proportion_verdict((4, 5), (1, 5))  # p = 52/252 = 0.206
    assert verdict == INCONCLUSIVE and p == pytest.approx(52 / 252)
    assert "about 7 runs each would settle it" in why


def test_three_labels_on_levels_and_their_information():
    from antjax.experiments.verdicts import CONTRADICTED, INCONCLUSIVE, REPRODUCED, level_verdict

    narrow = mean_ci([0.70, 0.72, 0.71, 0.69, 0.73])  # 71 [69.0, 73.0] %
    assert level_verdict(71, narrow, [59, 49], 100)[0] == REPRODUCED
    wide = mean_ci([0.50, 0.90, 0.71, 0.60, 0.84])  # 71 [51, 91] %: holds 59 as well
    assert level_verdict(71, wide, [59, 49], 100)[0] == INCONCLUSIVE
    verdict, why, p = level_verdict(59, narrow, [71, 49], 100)
    assert verdict == CONTRADICTED and "outside" in why and p < 0.001


def test_fig5_optimum_at_the_boundary_is_no_optimum_inside():
    from antjax.experiments.paper.density import _optimum_rows
    from antjax.experiments.verdicts import CONTRADICTED, INCONCLUSIVE, REPRODUCED

    rising = _paired_of([0.1, 0.12, 0.11, 0.09, 0.13])  # 16 − 8 > 0: still rising at 16
    r = {"robots": [1, 2, 4, 8, 16], "optimum_vs": {"8": rising, "1": rising}}
    (row,) = _optimum_rows(r, "16", "1", "16")
    assert row[3][0] == CONTRADICTED and "boundary" in row[3][1]
    flat = _paired_of([0.1, -0.1, 0.05, -0.04, 0.0])
    (row,) = _optimum_rows(r | {"optimum_vs": {"8": flat}}, "16", "1", "16")
    assert row[3][0] == INCONCLUSIVE
    inside = _optimum_rows({"robots": [1, 2, 4, 8, 16], "optimum_vs": {"1": rising,
                                                                       "16": rising}},
                           "8", "1", "16")
    assert [x[3][0] for x in inside] == [REPRODUCED, REPRODUCED]


def test_readings_compare_each_reading_with_specs_and_are_never_tallied(study, monkeypatch):
    """Beyond the paper: every reading is a condition of the team, compared with SPEC's
    reading seed by seed; its section is on the page but not in the claims' tally."""
    from antjax.experiments import report
    from antjax.experiments.beyond import readings

    s, _ = study
    every = readings._by_reading()
    unit = s.config(every["p_m 0.005 per neuron"]).tissue
    assert (unit.mutation_unit, unit.p_mutation) == ("neuron", 0.005)
    assert s.config(every["tournament 2"]).ga.tournament_size == 2
    two = {k: readings.READINGS[k] for k in (readings.SPEC_READING, "p_m 0.005 per neuron")}
    monkeypatch.setattr(readings, "READINGS", two)  # one reading run end to end is enough
    r = _run_checking_conditions("readings", s, monkeypatch)
    assert list(r["conditions"]) == list(two)
    spec, other = r["conditions"][readings.SPEC_READING], r["conditions"]["p_m 0.005 per neuron"]
    assert spec["folders"][0].endswith("seed-0") and "neuron" in other["folders"][0]
    want = np.subtract(other["fitness_per_run"], spec["fitness_per_run"]).mean()
    assert r["vs_spec"]["p_m 0.005 per neuron"]["mean_difference"] == pytest.approx(want)
    page = report.render({"readings": r})
    assert "## Beyond the paper — our reading of the paper" in page
    assert "Claims of the paper per result" not in page  # nothing of it is tallied
    assert sum(line.startswith("| p_m 0.005 per neuron | ") for line in page.splitlines()) == 1


def test_readings_say_whether_fitness_depends_on_the_reading():
    from antjax.experiments.beyond.readings import _depends

    assert _depends(paired([0.6, 0.7, 0.65], [0.5, 0.58, 0.56])).startswith("yes: higher")
    assert _depends(paired([0.5, 0.58, 0.56], [0.6, 0.7, 0.65])).startswith("yes: lower")
    assert _depends(paired([0.6, 0.5, 0.7], [0.55, 0.6, 0.62])).startswith(
        "not shown: about ")


def test_longer_runs_extend_the_same_lineages_in_their_own_folders(study, monkeypatch):
    """Beyond the paper: each method's long runs (LONGER × the study's generations) are
    folders of their own whose first generations are the short runs' line for line (a run
    does not depend on its length), long − short is paired by seed, and a study asking the
    long folder for fewer generations is refused instead of reading a later champion."""
    from antjax.experiments import report
    from antjax.experiments.beyond import longer

    s, _ = study
    # three "methods" that are Fig. 5's 2-robot runs (the tiny study's FC), twice as long: the
    # machinery is the same for any, and two long runs are all there is to evolve
    cheap = dict.fromkeys(longer.METHODS, [])
    monkeypatch.setattr(longer, "PAPER_METHODS", cheap)
    monkeypatch.setattr(longer, "LONGER", 2)
    r = _run_checking_conditions("longer", s, monkeypatch)
    g = TINY.generations
    assert r["lengths"] == {"short": g, "long": longer.LONGER * g}
    for m in r["methods"].values():
        short, long = m["short"]["folders"], m["long"]["folders"]
        assert f"ga.generations={longer.LONGER * g}" in long[0] and short[0] not in long
        for a, b in zip(short, long, strict=True):
            ra, rb = (run_folder.read_metrics(f) for f in (a, b))
            assert len(ra["generation"]) == g + 1 and len(rb["generation"]) == longer.LONGER * g + 1
            for column in set(ra) - {"seconds"}:
                np.testing.assert_array_equal(ra[column], rb[column][:g + 1], err_msg=column)
        assert m["long_vs_short"] == paired(m["long"]["fitness_per_run"],
                                            m["short"]["fitness_per_run"])
    fc, basis = (r["methods"][k]["long"]["fitness_per_run"] for k in ("FC", "ANT basis"))
    assert r["between"]["long"]["ANT basis vs FC"] == paired(basis, fc)
    with pytest.raises(ValueError, match=f"holds a run of {longer.LONGER * g} generations"):
        run_or_resume(None, s._overrides(longer._by_method(s)["FC"]["long"], 0),
                      Path(r["methods"]["FC"]["long"]["folders"][0]), g)
    page = report.render({"longer": r})
    assert "## Beyond the paper — longer evolution" in page
    assert "Claims of the paper per result" not in page  # nothing of it is tallied
    rows = [line for line in page.splitlines() if " beats " in line and line.startswith("| ")]
    assert len(rows) == len(longer.METHODS) + len(longer.BETWEEN)


def test_longer_marks_the_verdicts_that_change():
    from antjax.experiments.beyond.longer import _changes
    from antjax.experiments.verdicts import INCONCLUSIVE, REPRODUCED

    up, flat = paired([0.6, 0.7, 0.65], [0.5, 0.58, 0.56]), paired([0.6, 0.5, 0.7],
                                                                   [0.55, 0.6, 0.62])
    assert _changes(flat, flat) == "no" and _changes(up, up) == "no"
    assert _changes(flat, up) == f"**yes**: {INCONCLUSIVE} → {REPRODUCED}"
    assert _changes(up, None) == f"**yes**: {REPRODUCED} → n/a"


def test_fig10_is_tested_as_the_interaction():
    from antjax.experiments.paper.beacon import section
    from antjax.experiments.verdicts import REPRODUCED

    def cond(fitness):
        return {"per_run": {"fitness": fitness}, "fitness_per_run": fitness,
                "fitness": mean_ci(fitness), "held_out_solutions": 0, "baselines": {},
                "plateau": {"trend": "unclear", "gain": mean_ci([0.0, 0.1])}}
    on300, off300 = [0.8, 0.7, 0.9, 0.75, 0.85], [0.78, 0.69, 0.87, 0.74, 0.83]
    on100, off100 = [0.5, 0.45, 0.55, 0.52, 0.48], [0.3, 0.28, 0.33, 0.3, 0.27]
    conds = {"beacon on, T=300": cond(on300), "beacon on, T=100": cond(on100),
             "beacon off, T=300": cond(off300), "beacon off, T=100": cond(off100)}
    r = {"conditions": conds, "on_vs_off": {"300": paired(on300, off300),
                                            "100": paired(on100, off100)}}
    rows = [line for line in section(r) if line.startswith("| it helps more")]
    inter = paired(np.subtract(on100, off100), np.subtract(on300, off300))
    assert len(rows) == 1 and f"+{inter['mean_difference']:.3f}" in rows[0]
    assert f"**{REPRODUCED}**" in rows[0]


def test_each_paired_comparison_is_counted_once_and_checks_apart():
    from antjax.experiments.report import _tally
    from antjax.experiments.tables import pair
    from antjax.experiments.verdicts import (
        INCONCLUSIVE,
        REPRODUCED,
        check_verdict,
        claims,
        order_verdict,
    )

    d = _paired_of([0.1, 0.12, 0.11, 0.09, 0.13])
    rows = [("a beats b", "—", pair(d), order_verdict(d)),
            ("few brigades", "more", "0/5 → 0/5", (INCONCLUSIVE, "none", 1.0)),
            ("no worse", "—", "x", check_verdict(True, "reaches 0"))]
    seen: dict = {}
    lines, counts, ps = _tally(claims(rows), seen, "Fig. 5")
    assert counts == {REPRODUCED: 1, INCONCLUSIVE: 1, "contradicted": 0}
    assert ps == pytest.approx([d["p_t"], 1.0], rel=0.05)  # as shown: 2 significant digits
    assert any("own checks" in line for line in lines)  # shown apart, not counted
    again, counts, _ = _tally(claims(rows[:2]), seen, "Table 3")
    assert counts[REPRODUCED] == 0 and counts[INCONCLUSIVE] == 1  # counts of runs: own tests
    assert any("counted there" in line and "Fig. 5" in line for line in again)


def test_with_designer_adds_scores_and_pairs_them_with_the_committed_champions():
    """``experiments.designer.with_designer`` on a hand-made Fig. 5 result: the designer's
    per-seed scores (from ``Study.baseline``, here a stand-in: 0.5 + seed / 100 for 1 robot)
    land in each condition's baselines, and vs_designer pairs them with the champions' per-run
    fitness read from the result, which stays as it was."""
    from types import SimpleNamespace

    from antjax.experiments.designer import with_designer

    asked = []

    def baseline(name, overrides, seed):
        asked.append((name, tuple(overrides), seed))
        n = int(overrides[0].split("=")[1])
        return {"fitness": {"mean": 0.5 + n / 100 + seed / 1000}, "bucket_brigade": False}

    study = SimpleNamespace(seeds=3, scale=SimpleNamespace(held_out=10), baseline=baseline)
    champions = {str(n): [0.6, 0.7, 0.8] for n in settings.ROBOTS}
    result = {"seeds": 3, "held_out": 10, "conditions": {
        n: {"per_run": {"fitness": list(v)}, "baselines": {}} for n, v in champions.items()}}
    with_designer("fig5", result, study)
    one = result["conditions"]["1"]
    assert one["baselines"]["designer"]["per_run"]["fitness"] == pytest.approx(
        [0.51, 0.511, 0.512])
    assert one["vs_designer"]["mean_difference"] == pytest.approx(0.7 - 0.511)
    assert one["per_run"]["fitness"] == [0.6, 0.7, 0.8]
    assert {a[0] for a in asked} == {"designer"} and len(asked) == 3 * len(settings.ROBOTS)
    with pytest.raises(ValueError, match="the study has 3 seeds"):
        with_designer("fig5", result | {"seeds": 5}, study)


def _committed_copy(out: Path, to: Path) -> Path:
    """``out`` as a clone of the repository holds it: without what .gitignore keeps out of a
    committed results folder (its ``/results/**/`` patterns)."""
    rules = (Path(__file__).resolve().parents[1] / ".gitignore").read_text().splitlines()
    patterns = [r.removeprefix("/results/**/").rstrip("/") for r in rules
                if r.startswith("/results/**/")]
    assert "checkpoints" in patterns
    shutil.copytree(out, to, ignore=shutil.ignore_patterns(*patterns))
    return to


def test_a_committed_study_gives_the_same_results_without_evolving(study, tmp_path, monkeypatch):
    """A study folder without checkpoints (as committed) summarises to the same JSON, its
    champions re-evaluated from their champion.npz, and evolves nothing again."""
    s, result = study
    clone = _committed_copy(s.out, tmp_path / "clone")
    assert not list(clone.rglob("checkpoints")) and list(clone.rglob("champion.npz"))
    for cache in clone.rglob("evaluations.json"):
        cache.unlink()  # the champions are scored again, from their exported files

    def evolving(*args, **kw):
        raise AssertionError("a finished run of a committed study was evolved again")

    monkeypatch.setattr(run_module, "start", evolving)
    monkeypatch.setattr(run_module, "resume", evolving)
    again = registry.run_experiment("fig5", Study(clone, TINY, config=None, progress=None))
    assert (json.dumps(again, sort_keys=True)
            == json.dumps(result, sort_keys=True).replace(str(s.out), str(clone)))


def test_a_study_refuses_a_folder_of_code_with_other_bits(tmp_path, monkeypatch):
    out, ours, theirs = tmp_path / "out", "a" * 64, "b" * 64
    study_module.check_bits(out, ours, write=False)
    assert not out.exists()  # only evolving writes the record
    study_module.check_bits(out, ours, write=True)
    assert json.loads((out / "bits.json").read_text()) == {"recorded_bits": ours}
    study_module.check_bits(out, ours, write=True)
    study_module.check_bits(out, None, write=True)  # no golden files: nothing to compare
    with pytest.raises(ValueError, match=r"bits\.json: a{12}…\) differ from this code's \(b{12}…"):
        study_module.check_bits(out, theirs, write=False)
    monkeypatch.setattr(study_module, "recorded_bits", lambda: theirs)
    with pytest.raises(ValueError, match="must not mix code versions"):
        Study(out, TINY, config=None, progress=None)


def test_status_counts_finished_and_started_runs_without_evolving(study, tmp_path, monkeypatch,
                                                                  capsys):
    s, _ = study
    clone = _committed_copy(s.out, tmp_path / "clone")
    cut = clone / "runs" / "world.n_robots=2" / "seed-1"
    (cut / "champion.npz").unlink()  # not finished, and only its generation 0 of 0..1 logged
    metrics = cut / "metrics.jsonl"
    metrics.write_text(metrics.read_text().splitlines(keepends=True)[0])
    monkeypatch.setattr(run_module, "start", None)  # evolving anything would fail
    again = Study(clone, TINY, config=None, progress=None)
    conditions = registry.EXPERIMENTS["fig5"].conditions(again)
    status = again.status(conditions + conditions[:1])
    assert {name: {k: s[k] for k in ("finished", "started", "seeds")}
            for name, s in status.items()} == {  # each folder once
        "world.n_robots=1": {"finished": 2, "started": 0, "seeds": 2},
        "world.n_robots=2": {"finished": 1, "started": 1, "seeds": 2}}
    # P 4 × S 2 × T 12 × robots × (1 + 1) generations; seed 1 of 2 robots has 1 of its 2
    # generations left: half a run
    assert [s["robot_steps"] for s in status.values()] == [4 * 2 * 12 * n * 2 for n in (1, 2)]
    assert [s["left"] for s in status.values()] == [0, 0.5] and status["world.n_robots=1"][
        "kind"] == "fc (ga)"
    one = clone / "runs" / "world.n_robots=1"
    assert status["world.n_robots=1"]["seconds"] == pytest.approx(sum(
        np.median(sec) * len(sec) for sec in (run_folder.read_metrics(one / f"seed-{k}")[
            "seconds"] for k in (0, 1))))
    spec = importlib.util.spec_from_file_location(  # the command's --status prints it all
        "experiment_script", Path(__file__).parents[1] / "scripts" / "experiment.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    script.print_status({"fig5": again})
    printed = capsys.readouterr().out.splitlines()
    assert printed[:4] == ["  2 / 2 finished, 0 started  world.n_robots=1",
                           "  1 / 2 finished, 1 started  world.n_robots=2",
                           f"fig5: 3 / 4 runs finished; {clone / 'fig5.json'} written",
                           "3 / 4 runs finished"]
    (clone / "fig5.json").unlink()
    script.print_status({"fig5": again})
    assert capsys.readouterr().out.splitlines()[2].endswith("fig5.json not written yet")
    left = 0.5 * status["world.n_robots=2"]["robot_steps"] * study_module.remaining(status)[
        "rates"]["fc (ga)"]
    assert study_module.remaining(status)["seconds"] == pytest.approx(left) and left > 0
    assert printed[4].startswith(f"about {left / 3600:.1f} h of generation time left in one "
                                 "process") and \
        printed[4].endswith("ns per robot-step: fc (ga) " + str(round(1e9 * study_module.remaining(
            status)["rates"]["fc (ga)"])))


def test_remaining_time_is_each_kinds_rate_times_the_robot_steps_left():
    """Hand-made: ant's finished runs took 10 s for 1e8 robot-steps (1e-7 s each), fc's 6 s
    for 2e7 (3e-7); left: half an ant run of 1e8 (5 s), a whole fc run of 1e7 (3 s), and two
    neat runs of 1e7 with no finished neat run, at the mean rate 2e-7 (4 s)."""
    status = {"a": {"kind": "ant", "finished": 1, "robot_steps": 1e8, "seconds": 10.0,
                    "left": 0.5},
              "b": {"kind": "fc", "finished": 2, "robot_steps": 1e7, "seconds": 6.0, "left": 1},
              "c": {"kind": "neat", "finished": 0, "robot_steps": 1e7, "seconds": 0, "left": 2}}
    out = study_module.remaining(status)
    assert out["rates"] == pytest.approx({"ant": 1e-7, "fc": 3e-7})
    assert out["seconds"] == pytest.approx(5 + 3 + 4) and out["unmeasured"] == ["neat"]
    assert study_module.remaining({"c": status["c"]})["seconds"] is None


def test_a_scale_gives_each_experiment_its_seeds(tmp_path):
    from antjax.experiments import report

    scale = Scale(seeds=3, generations=1, held_out=4, overrides=TINY.overrides,
                  experiment_seeds=(("fig5", 5),))
    s = Study(tmp_path, scale, config=None, progress=None)
    assert (s.seeds, s.for_experiment("fig5").seeds, s.for_experiment("fig9").seeds) == (3, 5, 3)
    assert s.seeds == 3  # a view does not change the study
    asked = Study(tmp_path, scale, config=None, seeds=2, progress=None)
    assert asked.for_experiment("fig5").seeds == 2  # --seeds is every experiment's
    cpu20 = study_module.SCALES["cpu20"]
    assert [cpu20.seeds_for(n) for n in ("fig5", "fig7", "fig10", "table3", "cues")] == [20] * 5
    assert [cpu20.seeds_for(n) for n in ("fig6", "fig8", "fig9")] == [10] * 3
    common = {"scale": "cpu20", "generations": 200, "held_out": 1000, "device": "cpu"}
    header = report._budget({"fig5": common | {"seeds": 20}, "fig8": common | {"seeds": 10},
                             "cues": common | {"seeds": 20}})[0]
    assert header == ("Scale `cpu20`: 20 seeds (fig5, cues), 10 seeds (fig8) per condition × "
                      "200 generations, champions scored on 1000 held-out scenarios, device "
                      "`cpu`.")
    spec = importlib.util.spec_from_file_location(
        "results_report", Path(__file__).parents[1] / "scripts" / "results_report.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    made = common | {"seeds": 20, "budget": {}}
    assert script.made_at(made, "cpu20", "fig5") and not script.made_at(made, "cpu20", "fig8")
