"""What a sweep leaves in its directory: ``best.toml`` (the best trial's keys as a config
layer), ``trials.csv`` and ``trials.md`` (every trial: number, state, value, parameters,
duration, run directory, and the trial it retried), and the figures: the optimisation
history, the parameter importances, and a slice plot of the (up to) four most important
parameters."""

from __future__ import annotations

import csv
import math

from geonav.sweep.layer import layer_toml


def best_layer(study, setup):
    """``best.toml``'s text: the sweep's fixed keys and the best trial's parameters, under a
    header that says what the value is and how to use the layer."""
    return layer_toml({**setup.fixed, **study.best_trial.params}, setup.best_header(study))


def _row(t, keys):
    from optuna.storages import RetryHeartbeatStaleTrialCallback

    duration = (t.datetime_complete - t.datetime_start).total_seconds() if t.datetime_complete and t.datetime_start else None
    return {
        "number": t.number,
        "state": t.state.name.lower() + (" (surplus)" if t.user_attrs.get("surplus") else ""),
        "value": "" if t.value is None else f"{t.value:.1f}",
        **{k: t.params.get(k, "") for k in keys},
        "duration_s": "" if duration is None else f"{duration:.0f}",
        "retry_of": RetryHeartbeatStaleTrialCallback.retried_trial_number(t) if t.system_attrs.get("failed_trial") is not None else "",
        "run_dir": t.user_attrs.get("run_dir", ""),
    }


def write_trials(study, setup, out):
    """``trials.csv`` and ``trials.md``."""
    keys = [p.key for p in setup.params]
    rows = [_row(t, keys) for t in study.get_trials(deepcopy=False)]
    columns = ["number", "state", "value", *keys, "duration_s", "retry_of", "run_dir"]
    with open(out / "trials.csv", "w", newline="") as f:
        w = csv.DictWriter(f, columns)
        w.writeheader()
        w.writerows(rows)
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        cells = [f"{v:.4g}" if isinstance(v, float) else str(v) for v in (r[c] for c in columns)]
        lines.append("| " + " | ".join(cells) + " |")
    (out / "trials.md").write_text("\n".join(lines) + "\n")


def write_figures(study, out, log=print, target_name="validation SPL"):
    """The figures (PNG, matplotlib); returns the files written. A figure Optuna cannot draw
    from these trials (importances need two complete trials that differ) is left out with a
    line saying why."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import optuna
    from optuna.visualization import matplotlib as ovm

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    names = sorted({k for t in complete for k in t.params})
    written = []

    def save(name, draw, width=7.0):
        try:
            ax = draw()
        except (ValueError, RuntimeError, ZeroDivisionError) as e:
            log(f"geonav-sweep: {name}: not drawn ({e})")
            return
        fig = ax.flat[0].figure if hasattr(ax, "flat") else ax.figure
        fig.set_size_inches(max(fig.get_size_inches()[0], width), max(fig.get_size_inches()[1], 4.5))
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        written.append(out / name)

    save("optimization_history.png", lambda: ovm.plot_optimization_history(study, target_name=target_name))
    importances = {}
    if len(complete) >= 2 and names:
        try:
            importances = optuna.importance.get_param_importances(study)
        except (ValueError, RuntimeError) as e:
            log(f"geonav-sweep: parameter importances: not computed ({e})")
    if importances and not any(math.isnan(v) for v in importances.values()):
        save("param_importances.png", lambda: ovm.plot_param_importances(study, target_name=target_name))
    # A slice plot, not a contour: Optuna's matplotlib contour interpolates with scipy, which
    # the package does not otherwise need.
    ranked = list(importances) or names
    if ranked:
        shown = ranked[: min(4, len(ranked))]
        save("slice.png", lambda: ovm.plot_slice(study, params=shown, target_name=target_name), width=4.5 * len(shown) + 2)
    return written
