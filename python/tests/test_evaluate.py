"""geonav.evaluate: the same tasks, episodes and metrics as ``geonav eval``."""

import math

import numpy as np
import pytest

import geonav


def wrap_angle(a):
    """geonav's wrap to (-pi, pi], operation for operation (Rust's % is C's fmod)."""
    w = math.fmod(a, 2.0 * math.pi)
    if w <= -math.pi:
        w += 2.0 * math.pi
    elif w > math.pi:
        w -= 2.0 * math.pi
    return w


def oracle(max_yaw, max_step_km):
    """The straight-line oracle of ``geonav eval --policy oracle`` in Python, from ``info`` alone
    (absolute motion references, the default): turn toward the goal, in place when it lies
    beyond the yaw limit, and step the remaining distance or the longest step."""

    def act(obs, info):
        heading = info["heading"]
        yaw = wrap_angle(info["bearing_to_goal"] - heading)
        step = 0.0 if abs(yaw) > max_yaw else min(info["distance_km"], max_step_km)
        turn = wrap_angle(heading + min(max(yaw, -max_yaw), max_yaw) - heading)
        a0 = min(max(turn / max_yaw, -1.0), 1.0)
        step = min(max(step, 0.0), max_step_km)
        a1 = min(max(2.0 * step / max_step_km - 1.0, -1.0), 1.0)
        return np.array([a0, a1], dtype=np.float32)

    return act


@pytest.mark.parametrize("suite", ["A", "unknown"])
def test_the_python_oracle_reproduces_geonav_eval_oracle_exactly(suite, run_geonav):
    env = geonav.NavEnv(suite)
    ours = geonav.evaluate(oracle(env.max_yaw, env.max_step_km), suite=suite, tasks=300, seed=0, name="oracle")
    theirs = run_geonav("eval", "--policy", "oracle", "--suite", suite, "--tasks", 300, "--seed", 0, "--json", json_out=True)
    assert ours == theirs
    assert ours["sr_permille"] == 1000


def test_a_learned_policy_scores_the_same_from_python_and_from_rust(trained_run, run_geonav):
    policy = geonav.Policy(trained_run)
    ours = geonav.evaluate(policy, suite="B", tasks=200, seed=3, name=str(trained_run))
    theirs = run_geonav("eval", "--policy", trained_run, "--suite", "B", "--tasks", 200, "--seed", 3, "--json", json_out=True)
    assert ours == theirs


def test_policies_of_obs_alone_sb3_style_tuples_and_reset_hooks_are_accepted():
    calls = {"reset": 0}

    class Straight:
        def reset(self):
            calls["reset"] += 1

        def __call__(self, obs):
            return np.array([0.0, 1.0], dtype=np.float32), None

    summary = geonav.evaluate(Straight(), suite="A", tasks=5, seed=1)
    assert summary["tasks"] == 5 and calls["reset"] == 5


def test_bad_policies_and_suites_are_named():
    with pytest.raises(TypeError, match="callable"):
        geonav.evaluate(42, suite="A", tasks=2)
    with pytest.raises(ValueError, match="2 components"):
        geonav.evaluate(lambda obs: [0.0], suite="A", tasks=2)
    with pytest.raises(ValueError, match="unknown suite"):
        geonav.evaluate(lambda obs: [0.0, 0.0], suite="nowhere", tasks=2)
