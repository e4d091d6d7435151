"""Steps per second of geonav's envs from Python: ``python -m geonav.bench``.

Measures the single ``NavEnv`` (one ``step`` call per step, random actions drawn beforehand)
and ``NavVectorEnv`` (one call per N steps), each over a fixed number of steps after a
warm-up, best of ``--repeats``; prints one JSON object. ``geonav bench python`` runs it.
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


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--region", default="A")
    p.add_argument("--steps", type=int, default=200_000)
    p.add_argument("--num-envs", type=int, default=64)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    single = bench_single(a.region, a.steps, a.repeats)
    vector = bench_vector(a.region, a.num_envs, max(1, a.steps // a.num_envs), a.repeats)
    print(json.dumps({"region": a.region, "single_steps_per_s": round(single), "vector_num_envs": a.num_envs, "vector_steps_per_s": round(vector)}))


if __name__ == "__main__":
    main()
