"""Scoring a Python policy on geonav's seeded suites, as ``geonav eval`` scores."""

from __future__ import annotations

import inspect
import json

import numpy as np

from geonav import _geonav


def _takes_info(fn):
    """Whether ``fn`` takes ``(obs, info)`` rather than ``(obs)``."""
    try:
        params = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):
        return False
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    return len(positional) >= 2 or any(p.kind == p.VAR_POSITIONAL for p in params)


def _as_act(policy):
    """``policy`` as ``act(obs, info) -> float32 action``.

    Accepted: a Stable-Baselines3 model (its deterministic ``predict``), a ``torch.nn.Module``
    (from ``geonav.load_policy``, say), or a callable of ``(obs)`` or ``(obs, info)`` whose
    result is an action or an ``(action, state)`` tuple.
    """
    if hasattr(policy, "predict") and callable(policy.predict):
        return lambda obs, info: np.asarray(policy.predict(obs, deterministic=True)[0], dtype=np.float32)
    try:
        import torch
    except ImportError:
        torch = None
    if torch is not None and isinstance(policy, torch.nn.Module):

        def act_module(obs, info):
            with torch.no_grad():
                return policy(torch.from_numpy(obs)).numpy()

        return act_module
    if not callable(policy):
        raise TypeError(f"a policy is a callable, an SB3 model or a torch module; got {type(policy).__name__}")
    with_info = _takes_info(policy)

    def act(obs, info):
        out = policy(obs, info) if with_info else policy(obs)
        if isinstance(out, tuple):
            out = out[0]
        return np.asarray(out, dtype=np.float32)

    return act


def evaluate(policy, suite="unknown", tasks=1000, seed=0, config=None, overrides=None, name="python"):
    """Runs ``policy`` once on each of ``tasks`` tasks of ``suite`` drawn with ``seed``.

    The tasks are exactly those of ``geonav eval --suite SUITE --tasks TASKS --seed SEED``
    with the same config, and the result is that command's JSON summary as a dict:
    ``sr_permille``, ``spl_permille``, ``distributions`` (heading MAE and RMSE, TNT, NE),
    ``outcomes``. A policy with a ``reset()`` method is reset before each task.
    """
    reset = getattr(policy, "reset", None)
    reset = reset if callable(reset) and not hasattr(policy, "predict") else None
    summary = _geonav.evaluate(_as_act(policy), suite, int(tasks), int(seed), config, overrides, name, reset)
    return json.loads(summary)
