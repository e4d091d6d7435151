"""``NavVectorEnv``: N geonav envs stepped in Rust in one call, a ``gymnasium.vector.VectorEnv``."""

from __future__ import annotations

import numpy as np
import gymnasium as gym
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from geonav._geonav import VectorCore


class NavVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` envs of one suite (arguments as ``geonav.NavEnv``'s).

    ``step`` takes actions ``[num_envs, 2]`` and returns observations ``[num_envs, obs_dim]``
    (float32), rewards, ``terminated`` and ``truncated`` (bool), and ``info`` as arrays
    (``position`` ``[num_envs, 2]``, ``distance_km``, ``f``, ``steps``, ``success``,
    ``outcome`` as codes into ``geonav.OUTCOMES``), each with its ``_key`` mask.

    Autoreset is ``NEXT_STEP``: the step after an episode ends resets that env. A reset
    with an int ``seed`` seeds env ``i`` with ``seed + i``, as ``SyncVectorEnv`` does, so
    the vector steps exactly as N ``NavEnv``s seeded alike.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs=1, region="A", reward=None, config=None, overrides=None, render_mode=None):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: geonav envs do not render")
        self._core = VectorCore(num_envs, region, reward, config, overrides)
        self.num_envs = num_envs
        self.render_mode = None
        low, high = np.array(self._core.obs_bounds, dtype=np.float32).T
        self.single_observation_space = spaces.Box(low, high, (self._core.obs_dim,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    def reset(self, *, seed=None, options=None):
        if isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
            super().reset(seed=seed)
        elif seed is None:
            seeds = None
        else:
            seeds = [int(s) for s in seed]
        return self._core.reset(seeds=seeds, options=options)

    def step(self, actions):
        return self._core.step(actions)

    @property
    def suite(self):
        return self._core.suite

    def __repr__(self):
        return f"<NavVectorEnv suite={self.suite!r} num_envs={self.num_envs}>"
