"""``geonav-sweep`` over a fixed policy's settings (``[sweep] policy``): each trial scored by
``geonav eval``, its value what the command prints, its outputs a layer ``geonav eval`` reads;
bad settings refused by name."""

import csv
import json

import optuna
import pytest
from optuna.trial import TrialState
from sweep_helpers import run_sweep

SPACE = """
[sweep]
policy = "parallel+search"
suite = "unknown"
tasks = 30
eval_seeds = [5, 6]
[sweep.set]
"world.level" = "L2"
"baselines.parallel_wide_turn" = "flying"
[space]
"baselines.parallel_search_jump_km" = { float = [10.0, 40.0] }
"baselines.parallel_search_stall_steps" = { int = [8, 30] }
"""


@pytest.fixture(scope="module")
def three_trials(tmp_path_factory, geonav_bin):
    root = tmp_path_factory.mktemp("eval-sweep")
    space = root / "bar.toml"
    space.write_text(SPACE)
    out = root / "bar"
    run_sweep("--space", space, "--trials", 3, "--out", out, "--sampler-seed", 4, "--geonav", geonav_bin)
    return out


def test_each_trial_is_the_mean_sr_that_geonav_eval_prints_for_its_keys(three_trials, run_geonav):
    study = optuna.load_study(study_name="bar", storage=f"sqlite:///{three_trials / 'study.db'}")
    assert [t.state for t in study.trials] == [TrialState.COMPLETE] * 3
    assert study.user_attrs["policy"] == "parallel+search" and study.user_attrs["eval_seeds"] == [5, 6]
    for t in study.trials:
        jump, stall = t.params["baselines.parallel_search_jump_km"], t.params["baselines.parallel_search_stall_steps"]
        assert 10.0 <= jump <= 40.0 and 8 <= stall <= 30
        srs = []
        for seed in (5, 6):
            kept = json.loads((three_trials / f"trial-{t.number:04d}" / f"seed-{seed}.json").read_text())
            again = run_geonav(
                "--set", "world.level=L2", "--set", 'baselines.parallel_wide_turn="flying"',
                "--set", f"baselines.parallel_search_jump_km={jump!r}", "--set", f"baselines.parallel_search_stall_steps={stall}",
                "eval", "--suite", "unknown", "--tasks", 30, "--seed", seed, "--json", "--policy", "parallel+search", json_out=True,
            )
            assert kept == again, f"trial {t.number}, seed {seed}"
            srs.append(again["sr_permille"])
        assert t.user_attrs["seed_sr"] == srs
        assert t.value == pytest.approx(sum(srs) / 2)


def test_best_toml_is_a_layer_geonav_eval_reads_and_the_table_lists_every_trial(three_trials, run_geonav):
    best = (three_trials / "best.toml").read_text()
    assert "[baselines]" in best and "parallel_search_jump_km = " in best and 'level = "L2"' in best, best
    assert "mean SR" in best.splitlines()[0]
    out = run_geonav("--config", three_trials / "best.toml", "eval", "--suite", "unknown", "--tasks", 30, "--seed", 5, "--json",
                     "--policy", "parallel+search", json_out=True)
    study = optuna.load_study(study_name="bar", storage=f"sqlite:///{three_trials / 'study.db'}")
    assert out["sr_permille"] == study.best_trial.user_attrs["seed_sr"][0]
    with open(three_trials / "trials.csv") as f:
        assert [int(r["number"]) for r in csv.DictReader(f)] == [0, 1, 2]
    assert (three_trials / "optimization_history.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "sweep, named",
    [
        ('policy = "parallel+serch"\neval_seeds = [1]', "parallel+serch"),
        ('policy = "parallel"', "eval_seeds"),
        ('policy = "parallel"\neval_seeds = [1]\nmetric = "ne"', "'ne'"),
        ('policy = "parallel"\neval_seeds = [1]\nsteps = 100', "steps"),
        ('eval_seeds = [1]', "policy"),
    ],
)
def test_an_eval_sweeps_bad_settings_are_one_line_naming_them(tmp_path, geonav_bin, sweep, named):
    space = tmp_path / "bad.toml"
    space.write_text(f'[sweep]\n{sweep}\n[space]\n"baselines.parallel_trust" = {{ log = [0.01, 0.5] }}\n')
    out = run_sweep("--space", space, "--trials", 1, "--out", tmp_path / "s", "--geonav", geonav_bin, check=False)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and named in lines[0], out.stderr
