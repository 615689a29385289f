"""Fig. 6, snapshots: the best champion of the ``settings.TEAM``-robot runs, one held-out
episode at chosen timesteps with trajectories and hand-offs marked (its own PNG and GIF)."""

from __future__ import annotations

import math

import numpy as np

from antjax.evolve import champion as champions
from antjax.experiments.experiment import Experiment
from antjax.experiments.paper import settings
from antjax.experiments.study import Study
from antjax.experiments.summaries import brigade_rules, held_out
from antjax.experiments.tables import num
from antjax.experiments.verdicts import INCONCLUSIVE, REPRODUCED, claims
from antjax.world import render
from antjax.world.events import handoff_events


def conditions(study: Study) -> list[list[str]]:
    """The one condition the experiment evolves: the team's."""
    return [settings.robots(settings.TEAM)]


def run(study: Study, candidates: int = 20) -> dict:
    """The best champion's held-out episode with the most relayed deliveries (then hand-offs,
    then fitness), as snapshots at 0, T/6, T/2 and T with trajectories and hand-off cells
    marked (OUT/fig6.png, and OUT/fig6.gif); which of the located hand-offs took a relay
    offer."""
    folders = study.runs(settings.robots(settings.TEAM))
    evals = held_out(study, folders)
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
            "thresholds": brigade_rules(study), "png": str(png), "gif": str(gif)}


def section(r: dict) -> list[str]:
    """The episode shown, and the paper's "evidence for bucket-brigade behaviour" as the relay
    rule applied to that one episode."""
    m, t = r["metrics"], r["thresholds"]
    brigade = m["relayed"] >= t["relay_units"] and m["relay_share"] >= t["relay_share"]
    share = f"{num(100 * m['relay_share'], 1)} %"
    return [f"Champion `{r['run']}`, held-out scenario {r['scenario']}, snapshots at "
            f"t = {', '.join(map(str, r['timesteps']))}: fitness {num(m['fitness'])}; "
            f"hand-offs (any): {m['handoffs']}; units delivered: {m['delivered']}, of them "
            f"relayed: {m['relayed']}; located hand-off events: {len(r['handoff_events'])}, "
            f"of them taking a relay offer: {r['relay_offer_events']}.", "",
            *claims([("a 4-robot champion's episode shows a bucket brigade", "at t = 271",
                      f"relayed {m['relayed']} of {m['delivered']} deliveries ({share}); the "
                      f"relay rule: ≥ {t['relay_units']} and ≥ "
                      f"{num(100 * t['relay_share'], 0)} %",
                      (REPRODUCED, "the episode passes the relay rule", math.nan) if brigade
                      else (INCONCLUSIVE, f"the episode richest in relays of "
                            f"{r['candidates']} held-out scenarios fails the relay rule (one "
                            "episode cannot refute that some show it)", math.nan))])]


EXPERIMENT = Experiment(name="fig6", title="Fig. 6 — snapshots of a 4-robot champion",
                        conditions=conditions, run=run, section=section)
