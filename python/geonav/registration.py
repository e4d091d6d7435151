"""Registers ``GeoNav-v0`` with Gymnasium (single and vector entry points)."""

import gymnasium as gym

ENV_ID = "GeoNav-v0"


def register_envs():
    """Registers ``GeoNav-v0``; called on ``import geonav`` (``gym.make("geonav:GeoNav-v0")``
    imports it first)."""
    if ENV_ID in gym.registry:
        return
    gym.register(
        id=ENV_ID,
        entry_point="geonav.env:NavEnv",
        vector_entry_point="geonav.vector:NavVectorEnv",
        # The env truncates at task.max_steps itself.
        max_episode_steps=None,
        disable_env_checker=False,
    )
