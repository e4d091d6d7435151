"""``geonav-sweep --space SPACE.toml --trials N --storage URL --study NAME``: an Optuna study
over geonav's trainer (TPE sampler, median or successive-halving pruner), or with ``[sweep]
policy`` over a fixed policy's settings scored by ``geonav eval``, run by this worker until
the study holds N finished trials; then ``best.toml``, the trials' table and the figures in
the sweep's directory. Start the same command on several hosts with one PostgreSQL URL and
they share the study."""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from geonav.sweep.layer import flatten, parse_set
from geonav.sweep.space import SpaceError, load_space

PRUNERS = ("median", "halving", "none")


@dataclass
class Sweep:
    """A sweep's settings (the command line over the space file's ``[sweep]`` table)."""

    space: Path
    trials: int
    storage: Optional[str] = None
    study: Optional[str] = None
    region: Optional[str] = None
    steps: Optional[int] = None
    seeds: Optional[int] = None
    seed: Optional[int] = None
    pruner: Optional[str] = None
    config: list = field(default_factory=list)
    set: dict = field(default_factory=dict)
    out: Optional[Path] = None
    sampler_seed: Optional[int] = None
    heartbeat_s: int = 10
    grace_s: int = 30
    max_retry: int = 3
    report_only: bool = False
    geonav: Optional[str] = None


def _parser():
    p = argparse.ArgumentParser(prog="geonav-sweep", description=__doc__.splitlines()[0].strip("`"))
    p.add_argument("--space", required=True, type=Path, help="the search-space TOML file")
    p.add_argument("--trials", type=int, help="finished trials the study ends with (complete or pruned), over all workers")
    p.add_argument("--storage", help="Optuna storage URL (default: sqlite:///<out>/study.db; postgresql://... for several hosts)")
    p.add_argument("--study", help="study name (default: the space file's name)")
    p.add_argument("--region", help="training region (default: [sweep].region, else A)")
    p.add_argument("--steps", type=int, help="env steps per training (default: [sweep].steps, else train.total_timesteps)")
    p.add_argument("--seeds", type=int, help="training seeds per trial, averaged (default 1)")
    p.add_argument("--seed", type=int, help="the sweep's seed: validation tasks and first training seed (default 1000)")
    p.add_argument("--pruner", choices=PRUNERS, help="median (default), halving (successive halving) or none")
    p.add_argument("--config", action="append", default=[], help="a base config layer (repeatable; after [sweep].config)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a fixed config key (repeatable)")
    p.add_argument("--out", type=Path, help="the sweep's directory (default: results/sweeps/<study>)")
    p.add_argument("--sampler-seed", type=int, help="seed of the TPE sampler (default: random; give it for a repeatable one-worker sweep)")
    p.add_argument("--heartbeat-s", type=int, default=10, help="seconds between a running trial's heartbeats")
    p.add_argument("--grace-s", type=int, default=30, help="seconds without a heartbeat before a trial is failed and queued again")
    p.add_argument("--max-retry", type=int, default=3, help="times a trial of a dead worker is queued again")
    p.add_argument("--report-only", action="store_true", help="run no trial: write best.toml, the table and the figures of the study")
    p.add_argument("--geonav", help="the geonav binary an eval sweep ([sweep] policy) runs (default: $GEONAV_BIN, else geonav on the PATH)")
    return p


def _resolve(a: Sweep, log):
    """The setup every trial shares, the study's name, the pruner's and the trials to end with
    (``None``: not given), from the command line over the space file; every key is checked
    against geonav's config before a trial runs (a typo fails here, named)."""
    from geonav import _geonav
    from geonav.sweep.objective import TrialSetup
    from geonav.sweep.space import tomllib

    space = load_space(a.space)
    st = space.settings
    layers = space.base_layers() + [str(Path(c).resolve()) for c in a.config]
    fixed = {**flatten(st.get("set", {})), **a.set}
    swept = [p.key for p in space.params]
    clash = [k for k in swept if k in fixed]
    if clash:
        raise SpaceError(f"{a.space}: {clash[0]!r} is both swept and fixed (--set or [sweep].set)")
    corner = {p.key: p.corner() for p in space.params}
    resolved = tomllib.loads(_geonav.config_toml(layers or None, {**fixed, **corner}))
    study = a.study or a.space.stem
    out = (a.out or Path("results/sweeps") / study).resolve()
    if "policy" in st:
        return _eval_setup(a, st, layers, fixed, out, space.params), study, "none", a.trials or st.get("trials")
    steps = a.steps or st.get("steps") or resolved["train"]["total_timesteps"]
    if resolved["train"]["eval_every"] == 0:
        fixed["train.eval_every"] = max(steps // 10, 1)
        log(f"geonav-sweep: train.eval_every is 0; validating every {fixed['train.eval_every']} env steps (a tenth of the budget)")
    seeds = a.seeds or st.get("seeds") or 1
    if seeds < 1 or steps < 1:
        raise SpaceError(f"--seeds {seeds} and --steps {steps} must be at least 1")
    pruner = a.pruner or st.get("pruner", "median")
    if pruner not in PRUNERS:
        raise SpaceError(f"{a.space}: [sweep] pruner {pruner!r} is not one of {', '.join(PRUNERS)}")
    setup = TrialSetup(
        region=a.region or st.get("region", "A"),
        steps=int(steps),
        seeds=int(seeds),
        seed=int(a.seed if a.seed is not None else st.get("seed", 1000)),
        layers=layers,
        fixed=fixed,
        out=out,
        params=space.params,
    )
    return setup, study, pruner, a.trials or st.get("trials")


def _eval_setup(a: Sweep, st, layers, fixed, out, params):
    """The setup of a sweep over ``[sweep] policy``'s settings, its ``[sweep]`` keys checked."""
    from geonav.sweep.eval_objective import METRICS, EvalSetup, geonav_binary

    policy, suite = st["policy"], st.get("suite", "unknown")
    tasks, seeds, metric = st.get("tasks", 1000), st.get("eval_seeds"), st.get("metric", "sr")
    if not isinstance(policy, str) or not policy.strip():
        raise SpaceError(f"{a.space}: [sweep] policy is a geonav eval --policy expression, e.g. \"parallel+search\"")
    if not isinstance(suite, str):
        raise SpaceError(f"{a.space}: [sweep] suite is a suite's name, e.g. \"unknown\"")
    if isinstance(tasks, bool) or not isinstance(tasks, int) or tasks < 1:
        raise SpaceError(f"{a.space}: [sweep] tasks must be a whole number of at least 1, got {tasks!r}")
    if not isinstance(seeds, list) or not seeds or not all(isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in seeds):
        raise SpaceError(f"{a.space}: [sweep] eval_seeds must be a non-empty list of suite seeds (whole numbers), got {seeds!r}")
    if metric not in METRICS:
        raise SpaceError(f"{a.space}: [sweep] metric {metric!r} is not one of {', '.join(METRICS)}")
    for key in ("region", "steps", "seeds", "seed", "pruner"):
        if key in st or getattr(a, key) is not None:
            raise SpaceError(f"{a.space}: {key} is a training sweep's setting; a sweep over [sweep] policy trains nothing")
    setup = EvalSetup(policy, suite, tasks, seeds, metric, layers, fixed, out, params, geonav_binary(a.geonav))
    # The policy and the suite as geonav reads them, at a corner of the space: one task, so that
    # a typo fails here with geonav's own line rather than in every trial.
    setup.check({p.key: p.corner() for p in params})
    return setup


def _pruner(name, steps):
    import optuna

    if name == "median":
        return optuna.pruners.MedianPruner(n_startup_trials=4, n_warmup_steps=steps // 4)
    if name == "halving":
        return optuna.pruners.SuccessiveHalvingPruner(reduction_factor=3)
    return optuna.pruners.NopPruner()


def _write_atomic(path, text):
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def run(a: Sweep, log=print):
    """Runs (or with ``report_only`` only reports) a sweep; returns the study."""
    try:
        import optuna
    except ImportError:
        raise SystemExit("geonav-sweep: Optuna is not installed (pip install optuna)") from None
    from geonav.sweep.eval_objective import EvalObjective, EvalSetup
    from geonav.sweep.objective import Objective
    from geonav.sweep.outputs import best_layer, write_figures, write_trials
    from geonav.sweep.storage import open_storage
    from geonav.sweep.worker import run_worker, surplus_check

    setup, name, pruner_name, n = _resolve(a, log)
    setup.out.mkdir(parents=True, exist_ok=True)
    url = a.storage or f"sqlite:///{setup.out / 'study.db'}"
    storage = open_storage(url, a.heartbeat_s, a.grace_s, a.max_retry)
    study = optuna.create_study(
        study_name=name,
        storage=storage,
        direction="maximize",
        sampler=optuna.samplers.TPESampler(seed=a.sampler_seed, constant_liar=True),
        pruner=_pruner(pruner_name, getattr(setup, "steps", 0)),
        load_if_exists=True,
    )
    evaluating = isinstance(setup, EvalSetup)
    if evaluating:
        for key in ("policy", "suite", "tasks", "eval_seeds", "metric"):
            study.set_user_attr(key, getattr(setup, key))
    else:
        for key in ("region", "steps", "seeds", "seed"):
            study.set_user_attr(key, getattr(setup, key))
    if not a.report_only:
        if not n or n < 1:
            raise SpaceError("--trials: how many finished trials the study should end with (at least 1)")
        log(f"geonav-sweep: study {name!r} at {url}: {n} trials of {setup.describe()}; runs in {setup.out}")
        objective = (EvalObjective if evaluating else Objective)(setup, surplus_check(study, n))
        ran = run_worker(study, objective, n, a.heartbeat_s, log)
        log(f"geonav-sweep: the study has {n} finished trials ({ran} run by this worker)")
    if not any(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials):
        log("geonav-sweep: no complete trial yet: no best.toml")
        return study
    _write_atomic(setup.out / "best.toml", best_layer(study, setup))
    write_trials(study, setup, setup.out)
    figures = write_figures(study, setup.out, log, setup.target_name)
    log(f"geonav-sweep: best trial {study.best_trial.number}: {setup.target_name} {study.best_value:.1f}; wrote {setup.out / 'best.toml'}, trials.csv, trials.md, {len(figures)} figures")
    return study


def main(argv=None):
    """The ``geonav-sweep`` console entry point."""
    from geonav.sweep.eval_objective import EvalError
    from geonav.sweep.storage import StorageError

    args = _parser().parse_args(argv)
    try:
        # The options are the settings' fields, by name; only --set needs parsing.
        sweep = Sweep(**{**vars(args), "set": parse_set(args.set)})
        run(sweep, log=lambda m: print(m, file=sys.stderr, flush=True))
    except (SpaceError, StorageError, EvalError, ValueError, FileNotFoundError) as e:
        message = " ".join(str(e).split())  # one line, whatever the cause printed
        print(message if message.startswith("geonav-sweep") else f"geonav-sweep: {message}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
