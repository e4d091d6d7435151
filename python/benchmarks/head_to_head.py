"""Stable-Baselines3's TD3 on GeoNav-v0 against ``geonav train``, region A, the tuned setting.

    python python/benchmarks/head_to_head.py [--steps 40000] [--out results/head-to-head]

Both learners get configs/tuned.toml (observation, reward, the lost-vehicle guard
``train.lost_f`` as a wrapper for SB3, the actor's pre-activation penalty ``td3.
preactivation_l2`` added to SB3's actor loss) and geonav's TD3 hyperparameters, one
compute thread each, one after the other. Every ``--eval-every`` env steps the policy is
scored on the same 1000 tasks (``geonav eval --suite A --tasks 1000 --seed 0``); the table
gives the env steps and the training wall time (evaluation excluded) at which each first
reaches ``--target`` per mille SR. Writes ``OUT/head_to_head.json`` and prints a markdown table.
"""

import argparse
import json
import os
import re
import subprocess
import time
import tomllib
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import TD3
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import NormalActionNoise

import geonav

ROOT = Path(__file__).resolve().parents[2]


class LostVehicle(gym.Wrapper):
    """``train.lost_f``: a training episode ends as a failure once F exceeds ``lost_f``."""

    def __init__(self, env, lost_f, reward):
        super().__init__(env)
        self.lost_f, self.reward = lost_f, reward

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if not terminated and info["f"] > self.lost_f:
            return obs, self.reward, True, False, info
        return obs, reward, terminated, truncated, info


def add_preactivation_l2(model, l2):
    """geonav's ``td3.preactivation_l2``: ``l2 * mean(z^2)`` of the actor's pre-tanh output
    added to SB3's actor loss (its only use of ``critic.q1_forward``)."""
    store = {}
    model.actor.mu[-2].register_forward_hook(lambda module, inp, out: store.__setitem__("z", out))
    q1_forward = model.critic.q1_forward
    model.critic.q1_forward = lambda obs, actions: q1_forward(obs, actions) - l2 * store["z"].pow(2).mean()


class Scored(BaseCallback):
    """Scores the deterministic actor every ``every`` steps; stops at ``target`` SR."""

    def __init__(self, every, tasks, target, config):
        super().__init__()
        self.every, self.tasks, self.target, self.config = every, tasks, target, config
        self.rows, self.eval_s, self.start = [], 0.0, None

    def _on_training_start(self):
        self.start = time.perf_counter()

    def _on_step(self):
        if self.num_timesteps % self.every:
            return True
        t = time.perf_counter()
        s = geonav.evaluate(self.model.actor, suite="A", tasks=self.tasks, seed=0, config=self.config)
        self.eval_s += time.perf_counter() - t
        wall = time.perf_counter() - self.start - self.eval_s
        self.rows.append({"env_steps": self.num_timesteps, "wall_s": round(wall, 1), "sr": s["sr_permille"], "spl": s["spl_permille"]})
        print("sb3", self.rows[-1], flush=True)
        return s["sr_permille"] < self.target


def run_sb3(args, cfg):
    torch.set_num_threads(1)
    torch.set_flush_denormal(True)
    td3, train, reward = cfg["td3"], cfg["train"], cfg["reward"]
    env = LostVehicle(geonav.NavEnv("A", config=str(args.config)), train["lost_f"], reward["out_of_map_reward"])
    model = TD3(
        "MlpPolicy",
        env,
        learning_rate=td3["learning_rate"],
        buffer_size=td3["buffer_size"],
        learning_starts=td3["learning_starts"],
        batch_size=td3["batch_size"],
        gamma=td3["gamma"],
        tau=td3["tau"],
        policy_delay=td3["policy_frequency"],
        target_policy_noise=td3["policy_noise"],
        target_noise_clip=td3["noise_clip"],
        action_noise=NormalActionNoise(np.zeros(2), td3["exploration_noise"] * np.ones(2)),
        policy_kwargs={"net_arch": list(td3["hidden"])},
        seed=args.seed,
        device="cpu",
    )
    if td3["preactivation_l2"] > 0:
        add_preactivation_l2(model, td3["preactivation_l2"])
    scored = Scored(args.eval_every, args.tasks, args.target, str(args.config))
    model.learn(total_timesteps=args.steps, callback=scored)
    return scored.rows


def run_geonav(args):
    out = args.out / "geonav-train"
    start = time.time()
    subprocess.run(
        [args.geonav, "train", "--config", args.config, "--region", "A", "--steps", str(args.steps), "--seed", str(args.seed),
         "--out", out, "--eval-tasks", "10", "--set", f"train.checkpoint_every={args.eval_every}", "--set", "train.keep_checkpoints=1000",
         "--set", "train.eval_every=0", "--set", "train.threads=1"],
        check=True, capture_output=True, env={**os.environ, "RAYON_NUM_THREADS": "1"},
    )
    rows = []
    for ckpt in sorted((out / "checkpoints").glob("*.safetensors"), key=lambda p: p.stat().st_mtime):
        steps = int(re.search(r"(\d+)", ckpt.stem).group(1))
        s = json.loads(subprocess.run([args.geonav, "eval", "--config", args.config, "--policy", ckpt, "--suite", "A", "--tasks", str(args.tasks),
                                       "--seed", "0", "--json"], check=True, capture_output=True, text=True).stdout)
        rows.append({"env_steps": steps, "wall_s": round(ckpt.stat().st_mtime - start, 1), "sr": s["sr_permille"], "spl": s["spl_permille"]})
        print("geonav", rows[-1], flush=True)
    return rows


def first_reaching(rows, target):
    return next((r for r in rows if r["sr"] >= target), None)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=40_000)
    p.add_argument("--eval-every", type=int, default=2000)
    p.add_argument("--tasks", type=int, default=1000)
    p.add_argument("--target", type=float, default=950)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--config", type=Path, default=ROOT / "configs/tuned.toml")
    p.add_argument("--geonav", default=os.environ.get("GEONAV_BIN", "geonav"))
    p.add_argument("--out", type=Path, default=ROOT / "results/head-to-head")
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    cfg = effective_config(args)
    results = {"geonav": run_geonav(args), "sb3": run_sb3(args, cfg)}
    (args.out / "head_to_head.json").write_text(json.dumps(results, indent=1))
    print(f"| learner | env steps to {args.target:.0f} SR | training wall time to it | best SR / SPL |")
    print("|---|---|---|---|")
    for name, rows in results.items():
        hit = first_reaching(rows, args.target)
        best = max(rows, key=lambda r: (r["sr"], r["spl"])) if rows else None
        reached = f"{hit['env_steps']} | {hit['wall_s']} s" if hit else "not reached | -"
        print(f"| {name} | {reached} | {best['sr']:.0f} / {best['spl']:.0f} |" if best else f"| {name} | - | - | - |")


def effective_config(args):
    """The whole config geonav uses for ``--config`` (its ``config.toml`` of a 0-step run)."""
    out = args.out / "config-probe"
    subprocess.run([args.geonav, "train", "--config", args.config, "--region", "A", "--steps", "1", "--out", out, "--eval-tasks", "1"],
                   check=True, capture_output=True)
    return tomllib.loads((out / "config.toml").read_text())


if __name__ == "__main__":
    main()
