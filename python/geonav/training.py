"""Training a TD3 teacher from Python: ``geonav.train``, the Rust trainer of ``geonav train``.

The trainer runs in this process on the calling thread, with the GIL released, so other
Python threads (Optuna's heartbeat, say) keep running. At every scheduled validation
(``train.eval_every``) it calls ``callback(env_steps, metrics)`` with the numbers of the
``eval/sr`` and ``eval/spl`` columns of ``progress.csv`` (per mille, on the validation set);
a callback that returns ``False`` stops the run after a checkpoint of that step (resume it
with ``resume=True``). An exception raised by the callback, or a Ctrl-C, stops it the same
way and is then raised here.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from geonav import _geonav


@dataclass
class TrainResult:
    """What ``geonav.train`` returns."""

    #: The run directory: config.toml, progress.csv, episodes.csv, checkpoints/, summary.json.
    run_dir: Path
    #: ``best.safetensors``: the policy of the best validation evaluation, if one was made.
    best_policy: Optional[Path]
    #: The best evaluation: ``{"env_steps", "eval/sr", "eval/spl"}``, or ``None``.
    metrics: Optional[dict]
    #: Every validation evaluation, in order, as ``metrics`` is.
    evaluations: list = field(default_factory=list)
    #: The callback (or a Ctrl-C) stopped the run before its budget.
    stopped_early: bool = False
    #: The run's ``summary.json``: env steps, updates, episodes, wall time, steps per second...
    summary: dict = field(default_factory=dict)
    #: Seconds the training loop spent in Python (taking the GIL, the callback, signal checks):
    #: all the Python path adds to the loop of ``geonav train``.
    python_s: float = 0.0

    @property
    def final_policy(self) -> Path:
        """The newest checkpoint (a policy path ``geonav.Policy`` and ``geonav eval`` accept)."""
        return Path(self.summary["checkpoint"])


def _metrics(e):
    return None if e is None else {"env_steps": e["env_steps"], "eval/sr": e["sr_permille"], "eval/spl": e["spl_permille"]}


def train(
    region: str,
    steps: Optional[int] = None,
    seed: Optional[int] = None,
    *,
    config=None,
    overrides: Optional[dict] = None,
    out=None,
    callback: Optional[Callable[[int, dict], Optional[bool]]] = None,
    resume: bool = False,
) -> TrainResult:
    """Train a TD3 teacher of ``region`` as ``geonav train`` does (without its final evaluation).

    ``steps`` and ``seed`` default to ``train.total_timesteps`` and ``train.seed``; ``config``
    is a TOML path or a list of them (layers, as ``--config`` repeated), ``overrides`` a dict
    of dotted keys (``{"td3.tau": 0.01}``, as ``--set``); ``out`` the run directory (default
    ``results/train-<region>-<reward>-s<seed>``). Bad config keys or values raise
    ``ValueError`` with geonav's own message.
    """
    if callback is not None and not callable(callback):
        raise TypeError(f"callback must be callable as callback(env_steps, metrics); got {type(callback).__name__}")
    out = None if out is None else str(out)
    raw = json.loads(_geonav.train(region, steps, seed, config, overrides, out, callback, resume))
    s = raw["summary"]
    return TrainResult(
        run_dir=Path(raw["run_dir"]),
        best_policy=None if raw["best_policy"] is None else Path(raw["best_policy"]),
        metrics=_metrics(s.get("best")),
        evaluations=[_metrics(e) for e in s.get("evaluations", [])],
        stopped_early=bool(s.get("stopped_early", False)),
        summary=s,
        python_s=float(raw["python_s"]),
    )
