"""Load a geonav policy in PyTorch and fly one task of the unknown region with it.

    python examples/torch_student.py [POLICY]

POLICY is a run's student (``results/<run>/student``), a teacher's run directory, or a file
exported with ``geonav export --format torch``. Without one, a small teacher is trained
first with ``geonav train`` (the binary on PATH, or GEONAV_BIN).
"""

import os
import shutil
import subprocess
import sys
import tempfile

import torch

import geonav

if len(sys.argv) > 1:
    policy_path = sys.argv[1]
else:
    binary = os.environ.get("GEONAV_BIN") or shutil.which("geonav")
    policy_path = os.path.join(tempfile.mkdtemp(), "teacher")
    subprocess.run([binary, "train", "--region", "A", "--steps", "3000", "--seed", "2", "--out", policy_path,
                    "--eval-tasks", "10", "--set", "td3.learning_starts=1000"], check=True, capture_output=True)

policy = geonav.load_policy(policy_path)  # a torch.nn.Module
print(policy)
env = geonav.NavEnv("unknown")
obs, info = env.reset(seed=7)
print(f"start {info['position']}, goal {info['goal']}, {info['distance_km']:.1f} km")
done = False
while not done:
    with torch.no_grad():
        action = policy(torch.from_numpy(obs)).numpy()
    obs, reward, terminated, truncated, info = env.step(action)
    done = terminated or truncated
print(f"outcome {info['outcome']} after {info['steps']} steps, {info['distance_km']:.1f} km from the goal")
