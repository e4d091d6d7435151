"""Steps per second of geonav's envs from Python: ``python -m geonav.bench``.

Measures the single ``NavEnv`` (one ``step`` call per step, random actions drawn beforehand)
and ``NavVectorEnv`` (one call per N steps), each over a fixed number of steps after a
warm-up, best of ``--repeats``; prints one JSON object. ``geonav bench python`` runs it.

With ``--train`` it trains instead, once, with ``geonav.train`` (a callback at every
validation, as a sweep has) and prints the call's wall time: ``geonav bench python-train``
times it beside ``geonav train``.
"""

import argparse
import json
import time

import numpy as np

import geonav


def bench_single(region, steps, repeats):
    env = geonav.NavEnv(region)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 2)).astype(np.float32)
    best = 0.0
    for r in range(repeats):
        env.reset(seed=r)
        step = env.step
        t = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = step(a)
            if terminated or truncated:
                env.reset()
        best = max(best, steps / (time.perf_counter() - t))
    return best


def bench_vector(region, num_envs, calls, repeats):
    env = geonav.NavVectorEnv(num_envs, region=region)
    actions = np.random.default_rng(0).uniform(-1, 1, (calls, num_envs, 2)).astype(np.float32)
    best = 0.0
    for r in range(repeats):
        env.reset(seed=r)
        step = env.step
        t = time.perf_counter()
        for a in actions:
            step(a)
        best = max(best, calls * num_envs / (time.perf_counter() - t))
    return best


def bench_train(region, steps, layers, sets, out):
    from geonav.sweep.layer import parse_set

    overrides = parse_set(sets)
    seen = []
    t = time.perf_counter()
    result = geonav.train(region, steps, config=layers or None, overrides=overrides, out=out, callback=lambda step, m: seen.append(step))
    wall = time.perf_counter() - t
    return {"region": region, "steps": steps, "call_s": wall, "loop_s": result.summary["wall_s"], "python_s": result.python_s, "evaluations": len(seen)}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--region", default="A")
    p.add_argument("--steps", type=int, default=200_000)
    p.add_argument("--num-envs", type=int, default=64)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--train", action="store_true", help="time one geonav.train call instead")
    p.add_argument("--config", action="append", default=[], help="a config layer (--train)")
    p.add_argument("--set", action="append", default=[], help="KEY=VALUE (--train)")
    p.add_argument("--out", help="the run directory (--train)")
    a = p.parse_args()
    if a.train:
        print(json.dumps(bench_train(a.region, a.steps, a.config, a.set, a.out)))
        return
    single = bench_single(a.region, a.steps, a.repeats)
    vector = bench_vector(a.region, a.num_envs, max(1, a.steps // a.num_envs), a.repeats)
    print(json.dumps({"region": a.region, "single_steps_per_s": round(single), "vector_num_envs": a.num_envs, "vector_steps_per_s": round(vector)}))


if __name__ == "__main__":
    main()
