"""The single env: Gymnasium's checker, seeding, info, errors."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import geonav

# Every observation mode, and the gradient estimate (which only direction_heading takes).
MODES = [("strict", False), ("heading", False), ("gaps_heading", False), ("direction_heading", False), ("direction_heading", True)]


@pytest.mark.parametrize("mode,gradient_estimate", MODES)
def test_check_env_passes_for_every_observation_mode(mode, gradient_estimate):
    env = geonav.NavEnv("A", overrides={"observation.mode": mode, "observation.gradient_estimate": gradient_estimate})
    check_env(env, skip_render_check=True)
    # Every bound finite (the field's physical range), so the checker has nothing to warn of.
    assert np.isfinite(env.observation_space.low).all() and np.isfinite(env.observation_space.high).all()
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == (env.obs_dim,)


def test_make_gives_the_env_and_the_same_seed_gives_the_same_episode():
    a = gym.make("GeoNav-v0", region="B", reward="shaped")
    b = geonav.NavEnv("B", reward="shaped")
    oa, ia = a.reset(seed=11)
    ob, ib = b.reset(seed=11)
    np.testing.assert_array_equal(oa, ob)
    rng = np.random.default_rng(0)
    for _ in range(40):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        ra, rb = a.step(action), b.step(action)
        np.testing.assert_array_equal(ra[0], rb[0])
        assert ra[1:4] == rb[1:4]
        assert ra[4] == rb[4]
        if ra[2] or ra[3]:
            break


def test_an_episode_ends_with_an_outcome_and_info_names_it():
    env = geonav.NavEnv("A")
    obs, info = env.reset(seed=1)
    assert set(info) == {"position", "goal", "heading", "bearing_to_goal", "distance_km", "f", "steps", "success", "outcome"}
    assert info["outcome"] == "running" and info["steps"] == 0
    steps = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.array([0.0, 1.0], dtype=np.float32))
        steps += 1
        if terminated or truncated:
            break
    assert info["steps"] == steps
    assert info["outcome"] in ("success", "out_of_map", "time_limit")
    assert truncated == (info["outcome"] == "time_limit")


def test_actions_may_be_lists_or_float64_and_bad_ones_are_named():
    env = geonav.NavEnv("A")
    env.reset(seed=2)
    env.step([0.1, 0.2])
    env.step(np.array([0.1, 0.2]))
    with pytest.raises(ValueError, match="2 components"):
        env.step([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="numpy array or a sequence"):
        env.step("left")


def test_bad_settings_are_clear_errors():
    with pytest.raises(ValueError, match="unknown suite"):
        geonav.NavEnv("Z")
    with pytest.raises(ValueError, match="not_a_key"):
        geonav.NavEnv("A", overrides={"reward.not_a_key": 1})
    with pytest.raises(FileNotFoundError, match="no-such.toml"):
        geonav.NavEnv("A", config="/nonexistent/no-such.toml")
    with pytest.raises(TypeError, match="not a config value"):
        geonav.NavEnv("A", overrides={"reward.alpha": object()})
    with pytest.raises(ValueError, match="reset takes no options"):
        geonav.NavEnv("A").reset(options={"task": 3})


def test_overrides_reach_the_env():
    env = geonav.NavEnv("A", overrides={"motion.max_step_km": 8.0, "motion.max_yaw_deg": 45, "task.max_steps": 7})
    assert env.max_step_km == 8.0 and env.max_steps == 7
    assert abs(env.max_yaw - 0.7853981633974483) < 1e-15
