"""Optuna over geonav's trainer, as a library: TPE proposes TD3's tau and exploration noise,
``geonav.train`` trains a teacher of region A in this process, and its callback feeds the
median pruner at every validation. ``geonav-sweep`` does the same from a TOML space file, with
several workers on a shared database (docs/sweeps.md).

    python optuna_sweep.py --trials 8 --steps 20000
"""

import argparse
from pathlib import Path

import optuna

import geonav

configs = Path(__file__).resolve().parents[1] / "configs"
p = argparse.ArgumentParser()
p.add_argument("--trials", type=int, default=8)
p.add_argument("--steps", type=int, default=2000)
args = p.parse_args()


def objective(trial):
    overrides = {"td3.tau": trial.suggest_float("td3.tau", 0.002, 0.02, log=True),
                 "td3.exploration_noise": trial.suggest_float("td3.exploration_noise", 0.05, 0.3),
                 "train.eval_seed": 1000}  # validation tasks of our own, never a report suite
    layers = [str(configs / "tuned.toml"), str(configs / "presets" / "smoke.toml")]

    def report(step, metrics):  # at every validation: False stops the run (with a checkpoint)
        trial.report(metrics["eval/spl"], step)
        return not trial.should_prune()

    result = geonav.train("A", args.steps, seed=trial.number, config=layers, overrides=overrides,
                          out=f"results/optuna-example/trial-{trial.number}", callback=report)
    if result.stopped_early:
        raise optuna.TrialPruned()
    return result.metrics["eval/spl"]


study = optuna.create_study(direction="maximize", pruner=optuna.pruners.MedianPruner(n_startup_trials=2))
study.optimize(objective, n_trials=args.trials)
print(f"best of {len(study.trials)} trials: validation SPL {study.best_value:.1f} with {study.best_params}")
