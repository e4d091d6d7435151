"""``geonav-sweep`` on SQLite: the README's six-trial sweep, its outputs, and its errors."""

import csv
import subprocess

import optuna
import pytest
from sweep_helpers import REPO, SMOKE_SPACE, run_sweep
from optuna.trial import TrialState

from geonav.sweep.layer import layer_toml
from geonav.sweep.space import SpaceError, load_space


@pytest.fixture(scope="module")
def six_trials(tmp_path_factory):
    """The README's command (``geonav-sweep --space configs/sweeps/smoke.toml --trials 6``)
    with its directory in a temporary place."""
    out = tmp_path_factory.mktemp("sweep") / "smoke"
    run_sweep("--space", SMOKE_SPACE, "--trials", 6, "--out", out, "--sampler-seed", 3)
    return out


def test_six_trials_finish_each_with_its_run_directory_its_scalars_and_its_record(six_trials):
    study = optuna.load_study(study_name="smoke", storage=f"sqlite:///{six_trials / 'study.db'}")
    finished = [t for t in study.trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]
    assert len(finished) == 6 and len(study.trials) == 6, [t.state for t in study.trials]
    for t in finished:
        assert set(t.params) == {"td3.tau", "td3.exploration_noise"}
        assert 0.002 <= t.params["td3.tau"] <= 0.02
        run = REPO / t.user_attrs["run_dir"] / "seed-0"
        assert (run / "progress.csv").is_file() and list(run.glob("events.out.tfevents.*")), run
        # The pruner is fed at every validation (500, 1000, ... env steps).
        assert min(t.intermediate_values) == 500, t.intermediate_values
        config = (run / "config.toml").read_text()
        assert f"tau = {t.params['td3.tau']}" in config and "eval_seed = 1000" in config
    for t in finished:
        if t.state == TrialState.COMPLETE:
            assert t.value == pytest.approx(t.user_attrs["seed_spl"][0])


def test_the_table_the_figures_and_best_toml_which_geonav_train_accepts(six_trials, run_geonav):
    with open(six_trials / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["number"]) for r in rows] == list(range(6))
    assert {r["state"] for r in rows} <= {"complete", "pruned"}
    assert (six_trials / "trials.md").read_text().count("\n") == 8
    for name in ("optimization_history.png", "param_importances.png", "slice.png"):
        png = six_trials / name
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    best = (six_trials / "best.toml").read_text()
    assert "[td3]" in best and "tau = " in best and "exploration_noise = " in best
    layers = [a for p in load_space(SMOKE_SPACE).base_layers() for a in ("--config", p)]
    out = run_geonav(*layers, "--config", six_trials / "best.toml", "train", "--region", "A", "--steps", 600, "--out", six_trials / "again", "--eval-tasks", 0, "--json")
    assert '"env_steps":600' in out.replace(" ", "")


def test_a_space_with_a_typo_is_refused_by_name(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[space]\n"td3.tau" = { logg = [0.001, 0.01] }\n')
    with pytest.raises(SpaceError, match="'td3.tau'.*unknown field 'logg'"):
        load_space(bad)
    bad.write_text('[space]\n"td3.taux" = { log = [0.001, 0.01] }\n')
    out = run_sweep("--space", bad, "--trials", 1, "--out", tmp_path / "s", check=False)
    assert out.returncode == 2 and "td3.taux" in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr
    out = run_sweep("--space", tmp_path / "missing.toml", "--trials", 1, check=False)
    assert out.returncode == 2 and "missing.toml" in out.stderr, out.stderr


@pytest.mark.parametrize("url", ["postgresql://geonav@127.0.0.1:1/none", "sqlite:////nonexistent-dir/study.db"])
def test_a_refused_or_unreachable_storage_is_one_clear_line(tmp_path, url):
    out = run_sweep("--space", SMOKE_SPACE, "--trials", 1, "--storage", url, "--out", tmp_path / "s", check=False, timeout=120)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and url in lines[0] and "storage" in lines[0], out.stderr


def test_a_layer_is_toml_geonav_reads():
    text = layer_toml({"td3.tau": 0.01, "td3.hidden": [64, 64], "reward.mode": "sparse", "train.tensorboard": True}, "a header")
    assert text.splitlines()[0] == "# a header"
    assert "[td3]\nhidden = [64, 64]\ntau = 0.01" in text and '[reward]\nmode = "sparse"' in text and "tensorboard = true" in text
