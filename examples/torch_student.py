"""Load a geonav policy in PyTorch and fly tasks of the unknown region with it.

    python examples/torch_student.py [--policy DIR --config FILE] [--steps N] [--tasks N]

Without --policy, a teacher is trained first with ``geonav train`` (the binary on PATH, or
GEONAV_BIN) in geonav's `residual` setting (configs/tuned.toml, then
configs/presets/residual.toml): a TD3 residual on the map-free parallel-approach controller,
whose untrained actor flies that controller and whose training learns where the controller's
two blind probing steps should point (docs/learning.md). 20,000 env steps take about four
minutes on one core; ``--steps 3000`` (what the test suite runs) keeps the controller's own
policy. With --policy (a run's student, ``results/<run>/student``, or a teacher's run
directory), --config is that run's ``config.toml``: the env must observe and move as the
policy was trained to.

The flight ends in the success it teaches: the example fails unless at least 90% of the
tasks reach their goal.
"""

import argparse
import os
import shutil
import subprocess
import tempfile

import torch

import geonav

parser = argparse.ArgumentParser()
parser.add_argument("--policy", help="a trained policy (a run, checkpoint or student directory)")
parser.add_argument("--config", help="the config the policy was trained with (its run's config.toml)")
parser.add_argument("--steps", type=int, default=20_000, help="env steps of the teacher trained without --policy")
parser.add_argument("--tasks", type=int, default=20, help="tasks of the unknown region to fly")
args = parser.parse_args()

if args.policy:
    policy_path, config = args.policy, args.config
else:
    binary = os.environ.get("GEONAV_BIN") or shutil.which("geonav")
    configs = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "configs")
    policy_path = os.path.join(tempfile.mkdtemp(), "teacher")
    print(f"training a residual teacher in region A for {args.steps} env steps ...", flush=True)
    subprocess.run(
        [binary, "--config", os.path.join(configs, "tuned.toml"), "--config", os.path.join(configs, "presets", "residual.toml"),
         "train", "--region", "A", "--steps", str(args.steps), "--seed", "1", "--out", policy_path, "--eval-tasks", "0", "--json"],
        check=True, stdout=subprocess.DEVNULL,
    )
    config = os.path.join(policy_path, "config.toml")

policy = geonav.load_policy(policy_path)  # a torch.nn.Module
print(policy)
env = geonav.NavEnv("unknown", config=config)
successes = 0
for task in range(args.tasks):
    obs, info = env.reset(seed=1000 + task) if task == 0 else env.reset()
    done = False
    while not done:
        with torch.no_grad():
            action = policy(torch.from_numpy(obs)).numpy()
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    successes += info["success"]
    if task < 3:
        print(f"task {task}: {info['outcome']} after {info['steps']} steps, {info['distance_km']:.2f} km from the goal")
print(f"{successes} of {args.tasks} tasks of the unknown region reached their goal")
assert successes >= 0.9 * args.tasks, "the policy should navigate: see docs/learning.md"
