"""Generate learner/tests/data/pendulum_gymnasium.csv from gymnasium's own Pendulum-v1.

Run once (the output is committed), with gymnasium installed (e.g. the SB3 anchors venv):
    python tools/make_pendulum_vectors.py > learner/tests/data/pendulum_gymnasium.csv

First data line: the initial state (theta, theta_dot) after reset(seed=0). Then one line per
step: torque, reward, cos theta, sin theta, theta_dot (float64 from the env's state; the
observation gymnasium returns is float32 of these).
"""
import math

import gymnasium as gym
import numpy as np

env = gym.make("Pendulum-v1")
obs, _ = env.reset(seed=0)
u = env.unwrapped
print(f"# gymnasium {gym.__version__} Pendulum-v1, reset(seed=0), torques u_k = 2 sin(0.37 k) * cos(0.11 k)")
print(f"{float(u.state[0])!r},{float(u.state[1])!r}")
for k in range(200):
    torque = 2.0 * math.sin(0.37 * k) * math.cos(0.11 * k)
    obs, reward, terminated, truncated, _ = env.step(np.array([torque], dtype=np.float32))
    th, thdot = u.state
    print(f"{float(np.float32(torque))!r},{float(reward)!r},{math.cos(th)!r},{math.sin(th)!r},{float(thdot)!r}")
