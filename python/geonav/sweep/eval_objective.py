"""One trial of a sweep over a policy's settings: the trial's config keys on top of the sweep's
base layers and fixed keys, the sweep's policy scored by ``geonav eval`` on ``tasks`` tasks of
``suite`` for each of ``eval_seeds``; its value is the mean over those seeds of the ``metric``
(SR or SPL, per mille).

No training: what is swept is what a fixed policy reads from the config (``[baselines]`` for
the map-free controller and the bionic methods, ``[world]`` for the world it flies). Each eval
is the ``geonav`` binary itself (``--geonav``, else ``$GEONAV_BIN``, else ``geonav`` on the
``PATH``), so a trial scores exactly what the command scores. A trial's summaries are kept in
its directory, one JSON file per seed. Nothing is pruned: a trial is a few evals.

Pick ``eval_seeds`` of your own, never the report's seed: the suites' tasks are the same for
every trial, and a sweep fitted to the report's tasks would say nothing of new ones.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from geonav.sweep.layer import toml_value
from geonav.sweep.objective import start_trial

METRICS = {"sr": "sr_permille", "spl": "spl_permille"}


class EvalError(RuntimeError):
    """An eval that failed; the message is geonav's own error line."""


def geonav_binary(given=None):
    """The ``geonav`` binary a sweep's evals run: ``given``, ``$GEONAV_BIN`` or ``geonav`` on the
    ``PATH``."""
    path = given or os.environ.get("GEONAV_BIN") or shutil.which("geonav")
    if not path:
        raise FileNotFoundError("geonav-sweep: no geonav binary on the PATH (give --geonav PATH or set GEONAV_BIN)")
    if not Path(path).is_file():
        raise FileNotFoundError(f"geonav-sweep: no geonav binary at {str(path)!r} (give --geonav PATH or set GEONAV_BIN)")
    return str(Path(path).resolve())


@dataclass
class EvalSetup:
    """What every trial of an eval sweep shares."""

    policy: str
    suite: str
    tasks: int
    eval_seeds: list
    metric: str
    layers: list
    fixed: dict
    out: Path
    params: list
    geonav: str

    @property
    def target_name(self):
        """What a trial's value is, for the outputs' headers and figures."""
        return f"mean {self.metric.upper()}"

    def command(self, values, seed, tasks):
        """The ``geonav eval`` command of one seed of a trial with ``values``, on ``tasks`` tasks."""
        cmd = [self.geonav]
        for layer in self.layers:
            cmd += ["--config", str(layer)]
        for key, value in {**self.fixed, **values}.items():
            cmd += ["--set", f"{key}={toml_value(value)}"]
        return cmd + ["eval", "--suite", self.suite, "--tasks", str(tasks), "--seed", str(seed), "--json", "--policy", self.policy]

    def evaluate(self, values, seed, tasks=None):
        """``geonav eval --json``'s summary of one seed (of ``tasks`` tasks, else the sweep's),
        as a dict."""
        out = subprocess.run(self.command(values, seed, tasks or self.tasks), capture_output=True, text=True)
        if out.returncode != 0:
            lines = out.stderr.strip().splitlines()
            raise EvalError(f"geonav-sweep: the eval of [sweep] policy {self.policy!r} failed: {lines[-1] if lines else f'exit {out.returncode}'}")
        return json.loads(out.stdout)

    def check(self, values):
        """One task of the first seed with ``values``: an ``EvalError`` naming geonav's error if
        the policy, the suite or a key cannot be used."""
        self.evaluate(values, self.eval_seeds[0], tasks=1)

    def best_header(self, study):
        best = study.best_trial
        seeds = ", ".join(map(str, self.eval_seeds))
        return (
            f"The best trial ({best.number}) of study {study.study_name!r}: {self.target_name} {best.value:.2f} per mille\n"
            f"of `{self.policy}` on {self.tasks} tasks of suite {self.suite} for each of seeds {seeds}.\n"
            "A config layer: put it after the sweep's base layers, e.g.\n"
            f"  geonav {''.join(f'--config {p} ' for p in self.layers)}--config best.toml eval --suite {self.suite} "
            f"--seed SEED --policy '{self.policy}'"
        )

    def describe(self):
        return f"`{self.policy}` on {self.tasks} tasks of suite {self.suite}, seeds {self.eval_seeds}, its mean {self.metric.upper()}"


class EvalObjective:
    """The callable ``study.optimize`` runs for an eval sweep."""

    def __init__(self, setup: EvalSetup, surplus):
        self.setup = setup
        self.surplus = surplus

    def __call__(self, trial):
        s = self.setup
        values, trial_dir = start_trial(s, self.surplus, trial)
        trial_dir.mkdir(parents=True, exist_ok=True)
        sr, spl = [], []
        for seed in s.eval_seeds:
            summary = s.evaluate(values, seed)
            (trial_dir / f"seed-{seed}.json").write_text(json.dumps(summary) + "\n")
            sr.append(summary["sr_permille"])
            spl.append(summary["spl_permille"])
        trial.set_user_attr("seed_sr", sr)
        trial.set_user_attr("seed_spl", spl)
        chosen = sr if s.metric == "sr" else spl
        return sum(chosen) / len(chosen)
