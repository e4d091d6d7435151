"""A worker of a study: it runs trials until the study holds exactly ``n_trials`` finished
ones (complete or pruned), however many workers share it and whichever of them die.

Before claiming a trial the worker fails the trials whose worker stopped beating
(``optuna.storages.fail_stale_trials``; the storage's retry callback queues each again with
its parameters), then counts: it claims one when the finished, running and queued trials are
fewer than ``n_trials`` or a queued one waits; it waits while the rest are running elsewhere
(one of them may yet be found dead); it stops once ``n_trials`` are finished. Two workers may
claim at the same moment; the one whose trial is past the ``n_trials``-th live trial gives it
back at once, failed and marked ``surplus`` (never retried), so no trial beyond the count runs.
"""

from __future__ import annotations

import time


class Surplus(Exception):
    """A claimed trial beyond the study's count, given back before it ran."""


def _counts(study):
    from optuna.trial import TrialState

    trials = study.get_trials(deepcopy=False)
    finished = sum(t.state in (TrialState.COMPLETE, TrialState.PRUNED) for t in trials)
    running = sum(t.state == TrialState.RUNNING for t in trials)
    waiting = sum(t.state == TrialState.WAITING for t in trials)
    return finished, running, waiting


def surplus_check(study, n_trials):
    """Raises ``Surplus`` in a trial numbered past the ``n_trials``-th trial that is not failed."""
    from optuna.trial import TrialState

    def check(trial):
        live_before = sum(t.number < trial.number and t.state != TrialState.FAIL for t in study.get_trials(deepcopy=False))
        if live_before >= n_trials:
            trial.set_user_attr("surplus", True)
            raise Surplus(f"trial {trial.number}: the study already has {n_trials} trials")

    return check


def run_worker(study, objective, n_trials, poll_s, log=print):
    """Runs trials of ``study`` until it has ``n_trials`` finished ones; returns how many this
    worker ran."""
    import optuna

    ran = 0
    while True:
        optuna.storages.fail_stale_trials(study)
        finished, running, waiting = _counts(study)
        if finished >= n_trials:
            return ran
        if waiting or finished + running < n_trials:
            try:
                study.optimize(objective, n_trials=1, catch=())
                ran += 1
            except Surplus as e:
                log(f"geonav-sweep: {e}; giving it back")
        else:
            time.sleep(poll_s)
