"""Train Stable-Baselines3's TD3 on GeoNav-v0 and score it on geonav's own suite.

    python examples/sb3_td3.py [--steps 2000]

The hyperparameters are geonav's tuned setting where SB3 has them (docs/python.md); a few
thousand steps only show the loop working, not a navigator (geonav's teachers train 40k+).
"""

import argparse

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import TD3
from stable_baselines3.common.noise import NormalActionNoise

import geonav  # registers GeoNav-v0

parser = argparse.ArgumentParser()
parser.add_argument("--steps", type=int, default=2000)
parser.add_argument("--seed", type=int, default=1)
args = parser.parse_args()

torch.set_num_threads(1)
torch.set_flush_denormal(True)
env = gym.make("GeoNav-v0", region="A", reward="shaped")
model = TD3(
    "MlpPolicy",
    env,
    learning_rate=3e-4,
    buffer_size=100_000,
    learning_starts=min(1000, args.steps // 2),
    batch_size=256,
    gamma=0.99,
    tau=0.005,
    policy_delay=2,
    action_noise=NormalActionNoise(np.zeros(2), 0.1 * np.ones(2)),
    policy_kwargs={"net_arch": [400, 300]},
    seed=args.seed,
    verbose=0,
)
model.learn(total_timesteps=args.steps)
summary = geonav.evaluate(model, suite="A", tasks=100, seed=0, name="sb3-td3")
print(f"SB3 TD3 after {args.steps} steps on suite A: SR {summary['sr_permille']:.0f}, SPL {summary['spl_permille']:.0f} per mille")
assert summary["tasks"] == 100
