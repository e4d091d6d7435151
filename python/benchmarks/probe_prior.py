"""What the parallel-approach controller's two blind probes cost, and whether a policy could aim them.

    python python/benchmarks/probe_prior.py [--config configs/presets/residual.toml] [--tasks 1000] [--seed 99]
                                            [--policy CHECKPOINT ...]

Three measurements on validation tasks (never the report's suite seed 0):

1. **Upper bound.** The controller as it is (the zero action under the ``"controller"``
   references), and the same controller whose two probes are aimed from the true bearing to
   the goal (the first at the goal, or an L at 45 degrees either side of it), every later step
   the controller's. The bearing is not something a vehicle measures; this only says how much
   SPL the probes' directions are worth.
2. **Learnability.** From the first observation alone (the field where the vehicle is, the
   direction of the gaps to the goal's values, the heading), a least-squares fit of the
   bearing's (cos, sin) on regions A-D, scored on each region and on the unknown region:
   a linear map of the gap direction, and a bilinear one (the gap direction times the field
   where the vehicle is, which locates it on the map). Mean angular errors well below 45
   degrees mean the observation holds what a learned residual needs to aim the probes.
3. **Aim** (each ``--policy``, and the controller): how far the heading of each of the two
   probing steps is from the goal's bearing, over 500 tasks of A and of the unknown region.
   The controller's first probe goes straight ahead, so about 90 degrees off on average.
"""

import argparse
import math

import numpy as np

import geonav


def wrap(angle):
    return (angle + math.pi) % (2 * math.pi) - math.pi


def zero_action(obs):
    """Under the "controller" references, the controller itself."""
    return np.zeros(2, np.float32)


def aimed_probes(first_offset, second_offset):
    """The controller, its two probes turned to the goal's bearing plus the two offsets."""

    def act(obs, info):
        step, heading, bearing = int(info["steps"]), info["heading"], info["bearing_to_goal"]
        if step == 0:  # the controller's first probe goes straight ahead
            return [wrap(bearing + first_offset - heading) / math.pi, 0.0]
        if step == 1:  # its second probe after the largest turn, +90 degrees
            return [wrap(bearing + second_offset - (heading + math.pi / 2)) / math.pi, 0.0]
        return [0.0, 0.0]

    return act


def first_observations(config, region, count, seed):
    env = geonav.NavEnv(region=region, config=config)
    obs, bearings = [], []
    for i in range(count):
        o, info = env.reset(seed=seed + i)
        obs.append(o[:9].copy())
        bearings.append(info["bearing_to_goal"])
    b = np.array(bearings)
    return np.array(obs), np.stack([np.cos(b), np.sin(b)], axis=1)


def aim(config, policy, suite, count, seed):
    """Mean and median angle, degrees, between each probe's heading and the goal's bearing."""
    env = geonav.NavEnv(region=suite, config=config)
    off = [[], []]
    for i in range(count):
        obs, info = env.reset(seed=seed + i)
        for probe in range(2):
            bearing = info["bearing_to_goal"]
            obs, _, _, _, info = env.step(np.asarray(policy(obs), dtype=np.float32).ravel())
            off[probe].append(abs(wrap(info["heading"] - bearing)))
    return [(np.degrees(np.mean(o)), np.degrees(np.median(o))) for o in off]


def features(obs, kind):
    gaps = obs[:, 3:6]
    if kind == "linear":
        return gaps
    here = obs[:, 0:3]
    return np.hstack([gaps] + [gaps * here[:, [k]] for k in range(3)])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="configs/presets/residual.toml")
    ap.add_argument("--tasks", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=99)
    ap.add_argument("--policy", nargs="*", default=[], help="checkpoints whose probes' aim to measure")
    args = ap.parse_args()

    print("| probes | suite | SR | SPL | heading MAE |")
    print("|---|---|---|---|---|")
    variants = [
        ("the controller's", zero_action),
        ("first at the goal", aimed_probes(0.0, math.pi / 2)),
        ("an L at 45 degrees either side of the goal", aimed_probes(-math.pi / 4, math.pi / 4)),
    ]
    for suite in ["A", "unknown"]:
        for name, policy in variants:
            r = geonav.evaluate(policy, suite=suite, tasks=args.tasks, seed=args.seed, config=args.config)
            mae = r["distributions"]["heading_mae_deg"]["mean"]
            print(f"| {name} | {suite} | {r['sr_permille']:.0f} | {r['spl_permille']:.1f} | {mae:.1f} |")

    train = [first_observations(args.config, region, 1500, 1000) for region in "ABCD"]
    x = np.vstack([t[0] for t in train])
    y = np.vstack([t[1] for t in train])
    print()
    print("| fit | suite | mean error (deg) | median | 90th percentile |")
    print("|---|---|---|---|---|")
    for kind in ["linear", "bilinear"]:
        m, *_ = np.linalg.lstsq(features(x, kind), y, rcond=None)
        for suite in ["A", "B", "C", "D", "unknown"]:
            obs, truth = first_observations(args.config, suite, args.tasks, 5000)
            p = features(obs, kind) @ m
            err = np.degrees(np.abs(np.angle((p[:, 0] + 1j * p[:, 1]) / (truth[:, 0] + 1j * truth[:, 1]))))
            print(f"| {kind} | {suite} | {err.mean():.1f} | {np.median(err):.1f} | {np.percentile(err, 90):.1f} |")

    print()
    print("| policy | suite | first probe off the bearing, mean / median (deg) | second probe |")
    print("|---|---|---|---|")
    policies = [("the controller", zero_action)]
    policies += [(path, geonav.load_policy(path, backend="numpy")) for path in args.policy]
    for name, policy in policies:
        for suite in ["A", "unknown"]:
            (m1, d1), (m2, d2) = aim(args.config, policy, suite, 500, 7000)
            print(f"| {name} | {suite} | {m1:.0f} / {d1:.0f} | {m2:.0f} / {d2:.0f} |")


if __name__ == "__main__":
    main()
