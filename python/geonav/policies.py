"""geonav policies in PyTorch (or numpy): ``load_policy``."""

from __future__ import annotations

import json

import numpy as np

from geonav import _geonav


class NumpyPolicy:
    """A geonav policy in numpy: ``policy(obs)`` for ``[obs_dim]`` or ``[n, obs_dim]``."""

    def __init__(self, weights, meta):
        self.weights = {k: np.asarray(v, dtype=np.float32) for k, v in weights.items()}
        self.meta = meta

    def __call__(self, obs):
        w = self.weights
        x = np.asarray(obs, dtype=np.float32)
        h = np.maximum(x @ w["fc1.weight"].T + w["fc1.bias"], 0.0)
        h = np.maximum(h @ w["fc2.weight"].T + w["fc2.bias"], 0.0)
        return np.tanh(h @ w["fc3.weight"].T + w["fc3.bias"])


def _torch_module(weights, meta):
    import torch
    from torch import nn

    class GeonavPolicy(nn.Module):
        """``action = tanh(fc3(relu(fc2(relu(fc1(obs))))))``, geonav's actor."""

        def __init__(self, obs_dim, hidden, act_dim):
            super().__init__()
            self.fc1 = nn.Linear(obs_dim, hidden[0])
            self.fc2 = nn.Linear(hidden[0], hidden[1])
            self.fc3 = nn.Linear(hidden[1], act_dim)

        def forward(self, obs):
            x = torch.relu(self.fc1(obs))
            x = torch.relu(self.fc2(x))
            return torch.tanh(self.fc3(x))

    shape = meta["shape"]
    module = GeonavPolicy(shape["obs_dim"], shape["hidden"], shape["act_dim"])
    module.load_state_dict({k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in weights.items()})
    module.eval()
    module.geonav_meta = meta
    return module


def load_policy(path, backend="auto"):
    """A policy from a checkpoint, a run or checkpoint directory (its newest usable
    checkpoint), a distilled student's directory, or a policy file (geonav's own or one
    written by ``geonav export --format torch``).

    ``backend``: ``"torch"`` (a ``torch.nn.Module``), ``"numpy"`` (a ``NumpyPolicy``), or
    ``"auto"`` (torch when it is installed). Either takes the env's observations as they are
    and returns actions in ``[-1, 1]``; ``.geonav_meta`` / ``.meta`` holds the shape and,
    for exported files, the observation and motion settings.
    """
    if backend not in ("auto", "torch", "numpy"):
        raise ValueError(f"backend {backend!r}: one of 'auto', 'torch', 'numpy'")
    weights, meta = _geonav.policy_weights(str(path))
    meta = json.loads(meta)
    if backend == "numpy":
        return NumpyPolicy(weights, meta)
    try:
        return _torch_module(weights, meta)
    except ImportError:
        if backend == "torch":
            raise
        return NumpyPolicy(weights, meta)
