"""Train Stable-Baselines3's TD3 on GeoNav-v0 and score it on geonav's own suite.

    python examples/sb3_td3.py [--steps 10000]

The env is geonav's `residual` setting (configs/tuned.toml, then
configs/presets/residual.toml; docs/learning.md): the action is a residual on the map-free
parallel-approach controller, acting only on the turns of its two blind probing steps. The
controller flies the rest, so the agent navigates from its first episode and what TD3 learns
is where to probe (worth up to some 26 per mille of SPL). The script prints the trained
agent's score beside the controller's own (the zero action) on the same tasks, and fails
unless the agent reaches 90% of its goals. ``--steps 2000`` is the test suite's short run.
"""

import argparse
import os

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import TD3
from stable_baselines3.common.noise import NormalActionNoise

import geonav  # registers GeoNav-v0

parser = argparse.ArgumentParser()
parser.add_argument("--steps", type=int, default=10_000)
parser.add_argument("--seed", type=int, default=1)
args = parser.parse_args()

configs = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "configs")
config = [os.path.join(configs, "tuned.toml"), os.path.join(configs, "presets", "residual.toml")]
torch.set_num_threads(1)
torch.set_flush_denormal(True)
env = gym.make("GeoNav-v0", region="A", config=config)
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
# Validation tasks of our own seed (not the report's).
agent = geonav.evaluate(model, suite="A", tasks=200, seed=99, config=config, name="sb3-td3")
controller = geonav.evaluate(lambda obs: np.zeros(2, dtype=np.float32), suite="A", tasks=200, seed=99, config=config, name="controller")
for s in (agent, controller):
    print(f"{s['policy']} on 200 tasks of region A: SR {s['sr_permille']:.0f}, SPL {s['spl_permille']:.0f} per mille")
assert agent["sr_permille"] >= 900, "the agent should navigate"
