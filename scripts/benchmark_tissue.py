"""Benchmark the ANT tissue: control steps per second, develop cost, compile times.

    python scripts/benchmark_tissue.py [--individuals 100] [--robots 400] [--repeats 7]
                                       [--behaviours 12] [--out results.json]

Control steps/s are measured at a batch of individuals × robots (default 100 × 400 = 40,000:
100 individuals × 100 scenarios × 4 robots, one phenotype shared by the 400 robot-scenario
pairs of an individual) on the default 8 × 8 × 3 lattice, for three ways to call the tissue:
``act_population`` (``lax.map`` over individuals, the recommended path), ``vmap(act)``, and
``vmap(vmap(control_step))`` over individuals and robots. Each is timed as one call per step
and as ``--steps`` steps inside one jitted ``lax.fori_loop`` (as in an episode scan). Compile
time is reported separately; times are the best and the median of ``--repeats`` runs. If the
NumPy reference ``antjax/reference/tissue.py`` is present, its control steps/s and the speed-up
are reported too. Results go to stdout as JSON, and to ``--out`` if given.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from antjax import compilation_cache
from antjax.config import N_INPUTS, TissueConfig
from antjax.tissue import forward, variation
from antjax.tissue.develop import develop
from antjax.tissue.genome import n_decision, n_neurons
from antjax.tissue.init import init_genome
from antjax.world.sensors import INPUT, LD_LEVELS, N_COLOURS, N_VIEW


def timed(fn, *args, repeats: int) -> dict:
    """Compile once (timed), then ``repeats`` timed calls: best / median seconds."""
    t0 = time.perf_counter()
    compiled = jax.jit(fn).lower(*args).compile()
    compile_s = time.perf_counter() - t0
    jax.block_until_ready(compiled(*args))  # warm-up
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        runs.append(time.perf_counter() - t0)
    return {"compile_s": compile_s, "best_s": min(runs), "median_s": statistics.median(runs)}


def sensor_inputs(key: jax.Array, shape: tuple[int, ...]) -> jax.Array:
    """bool[..., 41] shaped like real sensor vectors (SPEC §6.4): V, S, M bits random, one-hot
    colours, LP and LD, bias on."""
    ks = jax.random.split(key, 4)
    bits = jax.random.bernoulli(ks[0], 0.5, shape + (N_INPUTS,))
    idx = jnp.arange(N_INPUTS)
    within = lambda sl: (idx >= sl.start) & (idx < sl.stop)  # noqa: E731
    free = within(INPUT.V) | within(INPUT.S) | within(INPUT.M)
    colour = (jax.random.randint(ks[1], shape + (N_VIEW,), 0, N_COLOURS) + INPUT.C.start
              + N_COLOURS * jnp.arange(N_VIEW))
    lp = jax.random.randint(ks[2], shape + (1,), 0, 3) + INPUT.LP.start
    ld = jax.random.randint(ks[3], shape + (1,), 0, LD_LEVELS) + INPUT.LD.start
    hot = jnp.concatenate([colour, lp, ld], axis=-1)
    one_hot = jnp.any(hot[..., :, None] == idx, axis=-2)
    return (bits & free) | one_hot | (idx == INPUT.BIAS)


def throughput(name: str, act, ph, inputs, steps: int, repeats: int) -> dict:
    """Control steps/s of ``act(ph, inputs)``: one call, and ``steps`` calls in a fori_loop."""
    batch = int(np.prod(inputs.shape[:-1]))
    one = timed(act, ph, inputs, repeats=repeats)

    def loop(ph, inputs):
        def body(t, acc):
            flip = (jnp.arange(N_INPUTS) == INPUT.V.start + t % N_VIEW) & (t % 2 == 1)  # vary V
            return acc ^ act(ph, inputs ^ flip)
        init = jnp.zeros(inputs.shape[:-1] + (ph.vote.shape[-2],), bool)
        return jax.lax.fori_loop(0, steps, body, init)

    many = timed(loop, ph, inputs, repeats=repeats)
    return {
        "method": name, "batch": batch,
        "compile_s": round(one["compile_s"], 3),
        "call_best_ms": round(one["best_s"] * 1e3, 3),
        "call_median_ms": round(one["median_s"] * 1e3, 3),
        "steps_per_s_call": round(batch / one["best_s"]),
        "loop_steps": steps,
        "loop_compile_s": round(many["compile_s"], 3),
        "loop_best_ms_per_step": round(many["best_s"] * 1e3 / steps, 3),
        "steps_per_s_loop": round(batch * steps / many["best_s"]),
        "steps_per_s_loop_median": round(batch * steps / many["median_s"]),
    }


def reference_speed(genomes, cfg: TissueConfig, inputs: np.ndarray, jax_bits: np.ndarray,
                    budget_s: float = 5.0) -> dict:
    """Control steps/s of the NumPy reference (one robot per call), and agreement."""
    try:
        from antjax.reference import tissue as ref
    except ImportError as err:
        return {"available": False, "reason": f"antjax.reference.tissue not importable: {err}"}
    host = {k: np.asarray(v) for k, v in genomes.to_dict().items()}
    n_ind, n_rob = inputs.shape[:2]
    done, agree, t0 = 0, 0, time.perf_counter()
    while time.perf_counter() - t0 < budget_s and done < n_ind * n_rob:
        i, r = done % n_ind, (done // n_ind) % n_rob
        g = {k: v[i] for k, v in host.items()}
        bits, _ = ref.control_step(g, cfg, inputs[i, r])
        agree += bool(np.array_equal(bits, jax_bits[i, r]))
        done += 1
    elapsed = time.perf_counter() - t0
    return {"available": True, "steps": done, "seconds": round(elapsed, 3),
            "steps_per_s": round(done / elapsed, 1), "agree": f"{agree}/{done}"}


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--individuals", type=int, default=100)
    p.add_argument("--robots", type=int, default=400, help="robot-scenario pairs per individual")
    p.add_argument("--behaviours", type=int, default=12, choices=(12, 20))
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--steps", type=int, default=10, help="control steps per fori_loop timing")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--reference-seconds", type=float, default=5.0)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    compilation_cache.disable()  # compile times are part of the measurement

    cfg = TissueConfig()
    n_ind, n_rob, k = args.individuals, args.robots, args.behaviours
    key = jax.random.key(args.seed)
    k_pop, k_in, k_var = jax.random.split(key, 3)
    pop_keys = jax.random.split(k_pop, n_ind)

    init = timed(jax.vmap(lambda kk: init_genome(kk, cfg, k)), pop_keys, repeats=args.repeats)
    genomes = jax.jit(jax.vmap(lambda kk: init_genome(kk, cfg, k)))(pop_keys)
    dev = timed(jax.vmap(lambda g: develop(g, cfg)), genomes, repeats=args.repeats)
    var_keys = jax.random.split(k_var, n_ind)
    mut = timed(jax.vmap(lambda kk, g: variation.mutate(kk, g, cfg)), var_keys, genomes,
                repeats=args.repeats)
    partners = jax.tree_util.tree_map(lambda x: jnp.roll(x, 1, axis=0), genomes)
    cross = timed(jax.vmap(lambda kk, a, b: variation.crossover(kk, a, b, cfg)), var_keys,
                  genomes, partners, repeats=args.repeats)
    ph = jax.jit(jax.vmap(lambda g: develop(g, cfg)))(genomes)
    inputs = jax.jit(lambda kk: sensor_inputs(kk, (n_ind, n_rob)))(k_in)

    methods = {
        "act_population": forward.act_population,
        "vmap(act)": jax.vmap(forward.act),
        "vmap(vmap(control_step))": jax.vmap(jax.vmap(lambda p, s: forward.control_step(p, s)[0],
                                                      (None, 0))),
    }
    results = [throughput(name, fn, ph, inputs, args.steps, args.repeats)
               for name, fn in methods.items()]
    jax_bits = np.asarray(jax.jit(forward.act_population)(ph, inputs))
    best = max(results, key=lambda r: r["steps_per_s_loop"])

    ref = reference_speed(genomes, cfg, np.asarray(inputs), jax_bits, args.reference_seconds)
    if ref.get("available"):
        ref["speedup_vs_best_jax"] = round(best["steps_per_s_loop"] / ref["steps_per_s"], 1)
    else:
        print(f"note: NumPy reference skipped ({ref['reason']})", file=sys.stderr)

    per_genome = lambda t: round(t["best_s"] / n_ind * 1e6, 2)  # noqa: E731
    report = {
        "benchmark": "tissue",
        "lattice": list(cfg.lattice), "max_decision": cfg.max_decision, "behaviours": k,
        "individuals": n_ind, "robots_per_individual": n_rob, "repeats": args.repeats,
        "mean_neurons": float(jnp.mean(n_neurons(genomes))),
        "mean_decision": float(jnp.mean(n_decision(genomes))),
        "control": results,
        "best_method": best["method"], "best_steps_per_s": best["steps_per_s_loop"],
        "develop_us_per_genome": per_genome(dev), "develop_compile_s": round(dev["compile_s"], 3),
        "init_us_per_genome": per_genome(init), "init_compile_s": round(init["compile_s"], 3),
        "mutate_us_per_genome": per_genome(mut), "mutate_compile_s": round(mut["compile_s"], 3),
        "crossover_us_per_genome": per_genome(cross),
        "crossover_compile_s": round(cross["compile_s"], 3),
        "reference": ref,
        "host": {"jax": jax.__version__, "backend": jax.default_backend(),
                 "devices": [str(d) for d in jax.devices()], "cpus": os.cpu_count(),
                 "machine": platform.processor() or platform.machine(),
                 "load_average": [round(x, 2) for x in os.getloadavg()]},
    }
    text = json.dumps(report, indent=2)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return report


if __name__ == "__main__":
    main()
