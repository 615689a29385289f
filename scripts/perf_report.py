"""Write the engine tables of docs/performance.md from the benchmark JSON in docs/benchmarks/.

Numbers in the docs come from result files, never by hand: run the benchmarks with ``--out``
into docs/benchmarks/, then this script, which replaces the text between the ``engines:begin``
and ``engines:end`` markers of docs/performance.md.

    python scripts/benchmark.py --generations 3 --out docs/benchmarks/generation.json
    python scripts/benchmark.py --rows NEAT --reference-episodes 0 --generations 3 \
        --out docs/benchmarks/generation_neat.json
    python scripts/benchmark_world.py --out docs/benchmarks/world.json
    python scripts/benchmark_startup.py --out docs/benchmarks/startup.json
    (cd CHECKOUT-OF-e519d46 && python /path/to/benchmark_startup.py \
        --out docs/benchmarks/startup_before_keep.json)
    python scripts/benchmark_compile.py --repeats 3 --out docs/benchmarks/compile.json
    python scripts/benchmark_compile.py --repeats 3 --set evaluation.robot_unroll=4 \
        --label "robot loop unrolled 4" --out docs/benchmarks/compile_robot_unroll_4.json
    python scripts/benchmark_world.py --robot-unroll 4 \
        --out docs/benchmarks/world_robot_unroll_4.json
    python scripts/benchmark_world.py --robots 16 --worlds 1 100 1000 --reference-episodes 0 \
        --out docs/benchmarks/world_16_robots.json
    python scripts/device_check.py --small --out docs/benchmarks/device_check_cpu_dry_run.json
    python scripts/benchmark_native.py --out docs/benchmarks/native_generation.json
    python scripts/benchmark.py --rows paper NEAT --engines native --reference-episodes 0 \
        --generations 3 --out docs/benchmarks/generation_native_now.json
    python scripts/benchmark_spread.py --repeats 2 --out docs/benchmarks/spread.json
    python scripts/benchmark_c_twin.py --repeats 9 --out docs/benchmarks/c_twin.json
    python scripts/perf_report.py

``startup_before_keep.json`` is today's ``benchmark_startup.py`` run in a checkout of e519d46,
the commit before the native ``score`` was kept in the process (``antjax.program_cache``),
so that its probes import that code. ``generation_native_before.json`` is that last
``benchmark.py`` command run on the commit before an earlier sitting's engine work (3748112),
in the same session as
``generation_native_now.json``, so the two compare on one machine.
``compile_before.json`` is ``benchmark_compile.py --source`` of the commit before the compile
work (an export of it); ``compile_robot_unroll_4.json`` and ``world_robot_unroll_4.json`` the
same benchmarks with the robot loop unrolled (``--set evaluation.robot_unroll=4``,
``--robot-unroll 4``), the accelerators' default, measured on this CPU;
``world_16_robots_before.json`` the 16-robot world benchmark of the commit before the robot
order by counting (1a7552b); ``device_check.json``
the accelerator run of ``scripts/device_check.sh`` (copied from its ``$OUT``) once a GPU
session has made one.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent / "docs"
BEGIN, END = "<!-- engines:begin -->", "<!-- engines:end -->"


def _load(name: str) -> dict | None:
    path = DOCS / "benchmarks" / f"{name}.json"
    return json.loads(path.read_text()) if path.exists() else None


def _machine(m: dict) -> str:
    """A benchmark's machine in words; results written before the CPU model was recorded are
    marked as from the earlier sittings' Sapphire Rapids class (docs/performance.md)."""
    model = m.get("cpu_model") or "Sapphire Rapids class, an earlier sitting"
    return (f"{m['cpus']} CPUs ({model}; {m['processor'] or m['platform']}), JAX {m['jax']}, "
            f"numba {m.get('numba', '–')} with {m.get('numba_threads', '–')} threads")


def generation_table(g: dict) -> list[str]:
    lines = ["| run | P | S | robots | T | native s / gen | JAX s / gen | native ÷ JAX | "
             "native start-up s | JAX start-up s |", "|---|---:|---:|---:|---:|---:|---:|---:|"
             "---:|---:|"]
    for label, row in g["table"].items():
        nat, jx = row.get("native"), row.get("jax")
        ref = nat or jx
        cells = [label, ref["population"], ref["scenarios"], ref["robots"], ref["timesteps"]]
        cells += [f"{nat['s_per_generation']:.3f}" if nat else "–",
                  f"{jx['s_per_generation']:.2f}" if jx else "–",
                  f"{row['native_over_jax']:.0f}×" if "native_over_jax" in row else "–",
                  f"{nat['startup_s']:.1f}" if nat else "–",
                  f"{jx['startup_s']:.1f}" if jx else "–"]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return lines


def world_table(w: dict) -> list[str]:
    lines = ["| worlds | native M robot-steps / s | JAX M robot-steps / s | native ÷ JAX |",
             "|---:|---:|---:|---:|"]
    for nat, jx, ratio in zip(w["native"], w["jax"], w["native_over_jax"], strict=True):
        lines.append(f"| {nat['n_worlds']:,} | {nat['robot_steps_per_s'] / 1e6:.3g} | "
                     f"{jx['robot_steps_per_s'] / 1e6:.3g} | {ratio:.0f}× |")
    return lines


def _twin(t: dict) -> str:
    """The C twin benchmark in one cell: both speeds, their ratio, whether the bits agree."""
    return (f"numba {t['numba']['robot_steps_per_s'] / 1e6:.1f} M, C "
            f"{t['c']['robot_steps_per_s'] / 1e6:.1f} M robot-steps / s (numba ÷ C "
            f"{t['numba_over_c']:.2f}; {'same bits' if t['same_bits'] else 'BITS DIFFER'})")


def twin_section(t: dict | None) -> list[str]:
    """``benchmark_c_twin.py``: the world's kernel against the same world in C."""
    if not t:
        return []
    return ["### The world alone against a hand-written C twin", "",
            f"`scripts/benchmark_c_twin.py`: `scripts/world_twin.c` (the native world's "
            f"actuation in C) built with `{t['compiler']}` and `{' '.join(t['flags'])}`, "
            f"{t['threads']} OpenMP threads, against the numba kernel with {t['threads']} "
            f"threads on the same {t['worlds']:,} random episodes (4 robots × 300 steps), "
            f"both timed alone, alternating, best of each (median in brackets): "
            f"numba {t['numba']['run_s_best']:.3f} s ({t['numba']['run_s_median']:.3f} s), "
            f"C {t['c']['run_s_best']:.3f} s ({t['c']['run_s_median']:.3f} s); "
            f"{_twin(t)}. Machine: {_machine(t['machine'])}.", ""]


def _model(m: dict) -> str:
    """The CPU model a result was measured on (older results: the earlier sittings' class)."""
    return m.get("cpu_model") or "Sapphire Rapids class"


def targets(g: dict | None, w: dict | None, s: dict | None,
            c: dict | None = None, n: dict | None = None, t: dict | None = None) -> list[str]:
    """The engine, speed (issue 23) and accelerator issues' targets against the measurements
    (those that were run), each with the machine it was measured on."""
    rows = []
    if g:
        paper = g["table"]["paper"]
        rows.append(("paper generation, native", "≤ 1.0 s",
                     f"{paper['native']['s_per_generation']:.3f} s", g))
        if "native_over_jax" in paper:
            rows.append(("native ÷ JAX, paper generation", "≥ 15×",
                         f"{paper['native_over_jax']:.0f}×", g))
        rows.append(("peak memory (benchmark process)", "≤ 2 GiB",
                     f"{g['peak_rss_mib'] / 1024:.2f} GiB", g))
    if n:
        total = lambda row: f"{row['seconds']['total_s']:.3f} s"  # noqa: E731
        rows.append(("issue 23: paper generation, native, evolved population", "≤ 0.15 s",
                     total(n["paper"]), n))
        sec = n["paper"]["seconds"]
        rows.append(("issue 23: the same generation outside the kernels (ask + JAX side of "
                     "score + tell)", "≤ 0.03 s",
                     f"{sec['ask_s'] + sec['score_jax_s'] + sec['tell_s']:.3f} s", n))
        for label, wanted in (("robots=16", "≤ 0.6 s"), ("NEAT", "≤ 0.5 s"),
                              ("FC", "≤ 0.15 s")):
            if label in n["table"]:
                rows.append((f"issue 23: {label} generation, native", wanted,
                             total(n["table"][label]), n))
        if "paper_peak_rss_mib" in n:
            rows.append(("issue 23: peak memory, paper benchmark (its process after the paper "
                         "row)", "≤ 1 GiB", f"{n['paper_peak_rss_mib'] / 1024:.2f} GiB", n))
    if w:
        best = max(r["robot_steps_per_s"] for r in w["native"])
        rows.append(("world alone, native, 10,000 worlds", "≥ 25 M robot-steps / s "
                     "(issue 23: ≥ 50 M)", f"{best / 1e6:.1f} M", w))
    if t:
        rows.append(("world alone, 10,000 worlds: the numba kernel against its C twin, same "
                     "inputs and machine", "–", _twin(t), t))
    if s:
        rows += [("first use, fresh environment (numba compiles)", "≤ 20 s",
                  f"{s['fresh_compile_s']:.1f} s", s),
                 ("later processes (numba cache)", "≤ 3 s", f"{s['cached_load_s']:.2f} s", s)]
        if "runs_in_one_process" in s:
            r, kept = s["runs_in_one_process"], _load("startup_before_keep")
            before = (f"; before the native score was kept in the process: "
                      f"{kept['runs_in_one_process']['later_start_s']:.1f} s" if kept else "")
            rows.append(("a later run started in the same process (a study's worker), paper "
                         "config, native: to its scored generation 0", "–",
                         f"{r['later_start_s']:.1f} s (the process's first run: "
                         f"{r['start_s'][0]:.1f} s{before})", s))
    if c:
        rows += [("JAX engine: paper generation compiles in", "≤ 10 s",
                  _stat(c["cold_compile_s"]), c),
                 ("JAX engine: a second process is ready to run it in (cache)", "≤ 3 s",
                  _stat(c["warm_ready_s"]), c)]
    return (["| target | wanted | measured | on |", "|---|---|---|---|"]
            + [f"| {a} | {b} | {v} | {_model(m['machine'])} |" for a, b, v, m in rows] + [""])


def _stat(d: dict) -> str:
    return f"{d['min']:.1f} s (median {d['median']:.1f} s)"


def compile_section(now: dict, before: dict | None, variant: dict | None) -> list[str]:
    """The JAX engine's compile time of a generation, cold and warm cache: one row each for
    the code before the compile work, the current code (``now``, also split per program) and
    its variant with the robot loop unrolled, where measured."""
    lines = ["### JAX engine: compile time of the paper generation", "",
             f"`scripts/benchmark_compile.py`, {len(now['cold'])} fresh processes per "
             "row (an empty persistent cache, then a second process on it); min (median) "
             "over them. The machine is 2 cores shared with other jobs; the load column is "
             "the 1-minute load average during the row (compile times grow with it). "
             f"Machine: {_machine(now['machine'])}.", "",
             "| code | load | compile, empty cache (wall) | compile (CPU s) | "
             "ready, empty cache | ready, second process (cache) |",
             "|---|---:|---:|---:|---:|---:|"]
    for d in (before, now, variant):
        if d:
            load = d["load_average_1min"]
            lines.append(f"| {d['label']} | {min(load):.1f}–{max(load):.1f} | "
                         f"{_stat(d['cold_compile_s'])} | {_stat(d['cold_compile_cpu_s'])} | "
                         f"{_stat(d['cold_ready_s'])} | {_stat(d['warm_ready_s'])} |")
    lines += ["", "Per program (first cold process of the current code): " + "; ".join(
        f"`{name}` {c['lower_s']:.1f} s to trace and lower, {c['compile_s']:.1f} s to compile"
        + (f", {c['hlo_chars'] / 1e6:.2f} M chars of optimised HLO" if "hlo_chars" in c
           else "") for name, c in now["cold"][0]["calls"].items()) + ".", ""]
    warm = now["warm"]
    parts = {"Python start-up and imports": [w["imports_s"] for w in warm],
             "tracing and lowering": [sum(c["lower_s"] for c in w["calls"].values())
                                      for w in warm],
             "loading the compiled programs from the cache": [
                 sum(c["compile_s"] for c in w["calls"].values()) for w in warm]}
    lines += ["Where the second process's time goes (median over its processes): " + "; ".join(
        f"{what} {statistics.median(v):.2f} s" for what, v in parts.items()) + ".", ""]
    return lines


def world_comparison(title: str, note: str, labels: tuple[str, str], a: dict, b: dict,
                     ) -> list[str]:
    """Two runs of ``benchmark_world.py`` side by side: the JAX world's compile time and speed
    at each batch size, and the speed ratio a ÷ b."""
    la, lb = labels
    lines = [f"### {title}", "", note, "",
             f"| worlds | {la}: compile (s) | {la}: M robot-steps / s | {lb}: compile (s) | "
             f"{lb}: M robot-steps / s | {la} ÷ {lb} |",
             "|---:|---:|---:|---:|---:|---:|"]
    for x, y in zip(a["jax"], b["jax"], strict=True):
        lines.append(f"| {x['n_worlds']:,} | {x['compile_s']:.1f} | "
                     f"{x['robot_steps_per_s'] / 1e6:.3g} | {y['compile_s']:.1f} | "
                     f"{y['robot_steps_per_s'] / 1e6:.3g} | "
                     f"{x['robot_steps_per_s'] / y['robot_steps_per_s']:.3g}× |")
    return lines + [""]


def device_section(gpu: dict | None, dry: dict | None) -> list[str]:
    """scripts/device_check.sh: the accelerator figures, or the note that there are none."""
    lines = ["### Accelerator check (`scripts/device_check.sh`)", ""]
    runs = [(gpu, "GPU run")] if gpu else []
    if not gpu:
        lines += ["**No GPU run has been made yet**: no machine with an accelerator was "
                  "available to this project's sessions so far. The figures below are the "
                  "script's CPU dry run (`--small`: smaller sizes), which shows what the GPU "
                  "run will report; they are not GPU figures.", ""]
    if dry:
        runs.append((dry, "CPU dry run"))
    for d, what in runs:
        lines += [f"{what}: backend `{d['backend']}`, devices {d['machine']['devices']}, "
                  f"1-minute load average {d['load_average_1min']:.1f} at its start."]
        gen = d.get("generation", {})
        if gen.get("ok"):
            g = gen["generation"]
            lines.append(f"- generation (JAX engine, P {g['population']}, S {g['scenarios']}, "
                         f"{g['robots']} robots, T {g['timesteps']}): "
                         f"{g['s_per_generation']:.3f} s (target on an H100 at the paper "
                         f"size: ≤ 0.2 s); compile {gen['compile_cold']['compile_s']:.1f} s "
                         f"cold, ready in {gen['compile_warm']['ready_s']:.1f} s with the "
                         "cache")
        world = d.get("world", {})
        if world.get("ok"):
            lines.append("- world alone: " + ", ".join(
                f"{r['n_worlds']:,} worlds {r['robot_steps_per_s'] / 1e6:.1f} M robot-steps/s"
                + (f" (robot loop unrolled {r['robot_unroll']})" if "robot_unroll" in r else "")
                for r in world["jax"]) + " (target on an H100: ≥ 200 M at 100,000 worlds)")
        same = d.get("same_run", {})
        if same.get("ok"):
            lines.append(f"- same seed on `{same['backend']}` and `{same['reference_backend']}`"
                         f": metrics {'identical' if same['identical'] else 'DIFFERENT'} "
                         f"({same['generations']} generations and "
                         f"{len(same['fitness'])} individuals' scores compared)")
        tests = d.get("tests", {})
        if tests.get("ok"):
            c = tests["counts"]
            lines.append(f"- tests (pytest on the default backend): {c['tests']} run, "
                         f"{c['failures']} failed, {c['errors']} errors")
        failed = [name for name in ("plan", "same_run", "generation", "world", "tests")
                  if name in d and not d[name]["ok"]]
        if failed:
            lines.append(f"- steps that failed: {', '.join(failed)} (see the JSON)")
        lines.append("")
    return lines


def _split(sec: dict) -> str:
    return " | ".join(f"{sec[k]:.3f}" for k in ("total_s", "ask_s", "score_jax_s", "kernels_s",
                                                "tell_s"))


def _paper_peak(n: dict) -> str:
    """The paper row's peak memory, when the benchmark recorded it apart."""
    return (f"{n['paper_peak_rss_mib']:.0f} MiB after the paper row, "
            if "paper_peak_rss_mib" in n else "")


def native_section(n: dict | None, before: dict | None, now: dict | None) -> list[str]:
    """A native generation part by part (``benchmark_native.py``), memo hit rates, the scaling
    table, and the paper / NEAT generation before and after this code (``benchmark.py``)."""
    if not n:
        return []
    paper = n["paper"]
    lines = ["### A native generation, part by part", "",
             "`scripts/benchmark_native.py`: the paper run evolved to generation "
             f"{paper['generation']} (best training fitness {paper['best_fitness']:.3f}), then "
             "timed; the fastest of the timed generations. Seconds. "
             f"Machine: {_machine(n['machine'])}. Peak memory of the benchmark process: "
             f"{_paper_peak(n)}{n['peak_rss_mib']:.0f} MiB after the whole table (P = 10,000 "
             "its largest).", "",
             "| run | P | robots | generation | total | ask (breed) | score, JAX side | kernels "
             "| tell | memo hit rate, generation 0 | memo hit rate, timed |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for label, row in [("paper (evolved)", paper), *n["table"].items()]:
        rates = [f"{row[k]['hit_rate']:.2%}" if k in row else "–"
                 for k in ("memo_generation_0", "memo_timed")]
        lines.append(f"| {label} | {row['population']} | {row['robots']} | {row['generation']} "
                     f"| {_split(row['seconds'])} | {rates[0]} | {rates[1]} |")
    lines.append("")
    if before and now:
        lines += ["Whole generations (`scripts/benchmark.py --engines native`, generations 2–4 "
                  "from the seed), the commit before this engine work and now, same machine and "
                  f"session ({_machine(now['machine'])}):", "",
                  "| run | before s / gen | now s / gen | before ÷ now |", "|---|---:|---:|---:|"]
        for label, row in now["table"].items():
            b, a = before["table"][label]["native"], row["native"]
            lines.append(f"| {label} | {b['s_per_generation']:.3f} | {a['s_per_generation']:.3f}"
                         f" | {b['s_per_generation'] / a['s_per_generation']:.2f}× |")
        lines.append("")
    return lines


def spread_section(sp: dict | None) -> list[str]:
    """One run's population scored here or in chunks on a local Dask cluster (issue 24)."""
    if not sp:
        return []
    out = ["### One run's population on a local Dask cluster (`antjax evolve --workers`)", "",
           f"`scripts/benchmark_spread.py`: one paper generation's `score` (development and "
           f"packing here, the native kernels here with numba's threads or in chunks on "
           f"{sp['workers']} single-threaded workers), fastest of {sp['repeats']} after a "
           f"warm-up, the same fitness bits both ways. Machine: {_machine(sp['machine'])}; "
           "the cluster has no more cores than this process, so the difference is the "
           "cluster's overhead per generation.", "",
           "| P | scenarios | chunks | here (s) | cluster (s) | overhead (s) | overhead | "
           "same bits |", "|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in sp["rows"]:
        out.append(f"| {r['population']:,} | {r['scenarios']} | {r['chunks']} | "
                   f"{r['in_process_s']:.3f} | {r['cluster_s']:.3f} | {r['overhead_s']:+.3f} | "
                   f"{r['overhead_s'] / r['in_process_s']:+.0%} | "
                   f"{'yes' if r['same_fitness_bits'] else 'NO'} |")
    return out + [""]


def report() -> str:
    g, w, s, c = _load("generation"), _load("world"), _load("startup"), _load("compile")
    out = ["Generated by `python scripts/perf_report.py` from `docs/benchmarks/*.json`; the "
           "commands are in that script's docstring.", ""]
    out += targets(g, w, s, c, _load("native_generation"), _load("c_twin"))
    if g:
        out += ["### A GA generation, both engines", "", f"Machine: {_machine(g['machine'])}.",
                f"Peak memory of the whole benchmark process: {g['peak_rss_mib']:.0f} MiB.", ""]
        out += generation_table(g) + [""]
    out += native_section(_load("native_generation"), _load("generation_native_before"),
                          _load("generation_native_now"))
    neat = _load("generation_neat")
    if neat:
        out += ["### A NEAT generation, both engines", "",
                "`scripts/benchmark.py --rows NEAT --reference-episodes 0 --generations 3`, "
                "quiet (NEAT on the native engine since its genes are read on a 2⁻¹⁰ grid, "
                "docs/decisions.md). "
                f"Machine: {_machine(neat['machine'])}.", ""]
        out += generation_table(neat) + [""]
    if w:
        out += ["### The world alone (random bits, 4 robots, 300 steps), both engines", "",
                f"Machine: {_machine(w['machine'])}.", ""] + world_table(w) + [""]
    out += twin_section(_load("c_twin"))
    if s:
        out += ["### Native engine start-up", "",
                f"First call in a fresh environment (numba compiles the kernels): "
                f"{s['fresh_compile_s']:.1f} s; in a later process (cache): "
                f"{s['cached_load_s']:.2f} s. Machine: {_machine(s['machine'])}.", ""]
    if c:
        out += compile_section(c, _load("compile_before"), _load("compile_robot_unroll_4"))
    w4 = _load("world_robot_unroll_4")
    if w and w4:
        out += world_comparison(
            "JAX engine: the robot loop rolled or unrolled (`evaluation.robot_unroll`)",
            "`scripts/benchmark_world.py` (and `--robot-unroll 4`), same machine and session; "
            "same bits either way (tests/test_robot_unroll.py).", ("rolled", "unrolled 4"), w, w4)
    order, order_before = _load("world_16_robots"), _load("world_16_robots_before")
    if order and order_before:
        out += world_comparison(
            "JAX engine: the robot order by counting, 16 robots",
            "`scripts/benchmark_world.py --robots 16 --worlds 1 100 1000 --reference-episodes 0`"
            ", before and after the step's random robot order became one [N, N] comparison "
            "instead of N² scalar ones (same bits: the stable argsort, tests/test_world.py), "
            f"same machine and session ({_machine(order['machine'])}).", ("now", "before"),
            order, order_before)
    out += spread_section(_load("spread"))
    out += device_section(_load("device_check"), _load("device_check_cpu_dry_run"))
    return "\n".join(out)


def main() -> None:
    path = DOCS / "performance.md"
    text = path.read_text()
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    path.write_text(f"{head}{BEGIN}\n{report()}\n{END}{tail}")


if __name__ == "__main__":
    main()
