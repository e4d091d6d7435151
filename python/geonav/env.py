"""``NavEnv``: one geonav navigation env as a ``gymnasium.Env``.

The class derives from the Rust core ``geonav._geonav.EnvCore`` first, so ``step`` is the
core's own method: one call into Rust per step, no Python frame in between.
"""

from __future__ import annotations

import numpy as np
import gymnasium as gym
from gymnasium import spaces
from gymnasium.utils import seeding

from geonav._geonav import EnvCore


class NavEnv(EnvCore, gym.Env):
    """A geonav navigation env.

    Args:
        region: the suite tasks come from: a training region (``"A"`` .. ``"D"``),
            ``"unknown"``, ``"long"`` or ``"atlantic"``.
        reward: the reward mode (``"sparse"``, ``"extrinsic"``, ``"shaped"``); default the
            config's.
        config: a geonav TOML config file (docs/config.md); default the paper's setting.
        overrides: dotted config keys and values, as ``geonav --set`` takes them, for
            example ``{"reward.alpha": 20, "observation.mode": "heading"}``.

    Observations are float32 vectors (``observation.mode``); actions ``[turn, step]`` in
    ``[-1, 1]``. ``info`` holds ``position`` and ``goal`` (lon, lat degrees), ``heading``
    and ``bearing_to_goal`` (radians from east, counter-clockwise), ``distance_km``, ``f``
    (the objective F), ``steps``, ``success`` and ``outcome``. An episode terminates on
    success or on leaving the map and is truncated at ``task.max_steps``.
    """

    metadata = {"render_modes": []}

    def __init__(self, region="A", reward=None, config=None, overrides=None, render_mode=None):
        # EnvCore.__new__ has already built the env from these same arguments.
        low, high = np.array(self.obs_bounds, dtype=np.float32).T
        self.observation_space = spaces.Box(low, high, (self.obs_dim,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.render_mode = render_mode

    def reset(self, *, seed=None, options=None):
        """Starts an episode on the next task of the env's stream; a seed restarts the stream."""
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        return EnvCore.reset(self, seed=seed, options=options)

    def __repr__(self):
        return f"<NavEnv suite={self.suite!r} obs_dim={self.obs_dim}>"
