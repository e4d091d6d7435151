"""The vector env: Gymnasium's make_vec, and equality with N single envs step by step."""

import gymnasium as gym
import numpy as np
import pytest

import geonav


def test_make_vec_with_the_vector_entry_point_gives_the_rust_vector_env():
    envs = gym.make_vec("GeoNav-v0", num_envs=8, vectorization_mode="vector_entry_point", region="unknown")
    assert isinstance(envs.unwrapped, geonav.NavVectorEnv)
    obs, info = envs.reset(seed=0)
    assert obs.shape == (8, envs.unwrapped.single_observation_space.shape[0]) and obs.dtype == np.float32
    obs, rewards, terminated, truncated, info = envs.step(envs.action_space.sample())
    assert rewards.shape == (8,) and terminated.dtype == bool and info["position"].shape == (8, 2)


def test_the_vector_steps_exactly_as_n_single_envs_with_next_step_autoreset():
    n, seed = 5, 21
    vec = geonav.NavVectorEnv(n, region="A", overrides={"task.max_steps": 30})
    singles = [geonav.NavEnv("A", overrides={"task.max_steps": 30}) for _ in range(n)]
    vobs, _ = vec.reset(seed=seed)
    sobs = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(singles)])
    np.testing.assert_array_equal(vobs, sobs)
    ended = [False] * n
    rng = np.random.default_rng(4)
    episodes_ended = 0
    for _ in range(200):
        actions = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        vobs, vrew, vterm, vtrunc, vinfo = vec.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:
                obs, info = env.reset()
                rew, term, trunc = 0.0, False, False
                ended[i] = False
            else:
                obs, rew, term, trunc, info = env.step(actions[i])
                ended[i] = term or trunc
                episodes_ended += ended[i]
            np.testing.assert_array_equal(vobs[i], obs)
            assert (vrew[i], vterm[i], vtrunc[i]) == (rew, term, trunc)
            assert vinfo["distance_km"][i] == info["distance_km"]
            assert geonav.OUTCOMES[vinfo["outcome"][i]] == info["outcome"]
    assert episodes_ended >= n, "the run should cover autoresets"


def test_bad_vector_input_is_named():
    vec = geonav.NavVectorEnv(3, region="A")
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(3, 2\)"):
        vec.step(np.zeros((2, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="one per env"):
        vec.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="at least 1"):
        geonav.NavVectorEnv(0)
