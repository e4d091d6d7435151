"""One trial: the trial's config keys on top of the sweep's base layers and fixed keys,
trained on ``seeds`` training seeds with ``geonav.train``; its value is the mean over seeds of
the best validation SPL (per mille) each run reached.

The validation tasks are drawn with the sweep's own seed (``train.eval_seed``), from the
validation stream, which never holds a task of an evaluation suite or of the report. The
pruner sees the first seed's validation curve (``trial.report`` at each evaluation's env
steps), so that trials are compared at equal training; the other seeds run only for trials
that survive it.
"""

from __future__ import annotations

import os
import socket
from dataclasses import dataclass
from pathlib import Path

import geonav


@dataclass
class TrialSetup:
    """What every trial of a sweep shares."""

    region: str
    steps: int
    seeds: int
    #: The sweep's seed: the validation tasks' seed, and the first training seed.
    seed: int
    layers: list
    fixed: dict
    out: Path
    params: list

    def overrides(self, values, training_seed):
        return {**self.fixed, **values, "train.eval_seed": self.seed, "train.seed": training_seed, "train.tensorboard": True}

    @property
    def target_name(self):
        """What a trial's value is, for the outputs' headers and figures."""
        return "validation SPL"

    def best_header(self, study):
        best = study.best_trial
        return (
            f"The best trial ({best.number}) of study {study.study_name!r}: validation SPL {best.value:.1f} per mille,\n"
            f"mean over {self.seeds} training seed(s) of {self.steps} env steps in region {self.region}.\n"
            "A config layer: put it after the sweep's base layers, e.g.\n"
            f"  geonav train {' '.join('--config ' + p for p in self.layers)} --config best.toml --region {self.region}"
        )

    def describe(self):
        return f"{self.steps} env steps in region {self.region}, {self.seeds} seed(s) each"


def start_trial(setup, surplus, trial):
    """What every trial of a sweep does first, whatever scores it: the surplus check, the
    trial's values of the swept keys, and its directory (``<out>/trial-NNNN``), recorded with
    the worker in the trial's user attributes. Returns ``(values, trial_dir)``."""
    surplus(trial)
    values = {p.key: p.suggest(trial) for p in setup.params}
    trial_dir = setup.out / f"trial-{trial.number:04d}"
    trial.set_user_attr("run_dir", str(trial_dir))
    trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
    return values, trial_dir


class Objective:
    """The callable ``study.optimize`` runs."""

    def __init__(self, setup: TrialSetup, surplus):
        self.setup = setup
        self.surplus = surplus

    def __call__(self, trial):
        import optuna

        s = self.setup
        values, trial_dir = start_trial(s, self.surplus, trial)
        pruned = []

        def report(env_steps, metrics):
            trial.report(metrics["eval/spl"], env_steps)
            if trial.should_prune():
                pruned.append(env_steps)
                return False
            return True

        spl = []
        for k in range(s.seeds):
            result = geonav.train(
                s.region,
                s.steps,
                s.seed + k,
                config=s.layers or None,
                overrides=s.overrides(values, s.seed + k),
                out=trial_dir / f"seed-{k}",
                callback=report if k == 0 else None,
            )
            if pruned:
                trial.set_user_attr("pruned_at_env_steps", pruned[0])
                raise optuna.TrialPruned(f"pruned at {pruned[0]} env steps")
            if result.metrics is None:
                raise RuntimeError(f"trial {trial.number}: no validation evaluation was made (train.eval_every)")
            spl.append(result.metrics["eval/spl"])
            trial.set_user_attr("seed_spl", spl)
        return sum(spl) / len(spl)
