"""``geonav.train``: the Rust trainer of ``geonav train`` in this process, with a callback at
every validation evaluation that may stop it, and the GIL released while it runs."""

import csv
import threading
import time
from pathlib import Path

import pytest

import geonav

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
# The smoke preset's training: small networks, a validation every 500 env steps from the end
# of a 500-step warm-up.
LAYERS = [str(CONFIGS / "tuned.toml"), str(CONFIGS / "presets" / "smoke.toml")]


def eval_columns(run_dir):
    with open(Path(run_dir) / "progress.csv") as f:
        return [(int(r["global_step"]), float(r["eval/sr"]), float(r["eval/spl"])) for r in csv.DictReader(f) if r["eval/spl"]]


def test_the_callback_sees_every_validation_as_progress_csv_logs_it_and_the_run_is_the_clis(tmp_path, run_geonav):
    seen = []
    result = geonav.train("A", 2000, seed=5, config=LAYERS, out=tmp_path / "py", callback=lambda step, m: seen.append((step, m)))
    assert [s for s, _ in seen] == [500, 1000, 1500, 2000]
    logged = eval_columns(result.run_dir)
    assert [(s, m["eval/sr"]) for s, m in seen] == [(s, sr) for s, sr, _ in logged]
    # progress.csv prints SPL to one decimal.
    assert all(abs(m["eval/spl"] - spl) <= 0.05 + 1e-9 for (_, m), (_, _, spl) in zip(seen, logged))
    assert result.best_policy == tmp_path / "py" / "best.safetensors" and result.best_policy.is_file()
    best = max(seen, key=lambda e: (e[1]["eval/spl"], e[1]["eval/sr"]))
    assert result.metrics["eval/spl"] == best[1]["eval/spl"] and result.metrics["env_steps"] == best[0]
    assert [e["env_steps"] for e in result.evaluations] == [500, 1000, 1500, 2000]
    assert not result.stopped_early and result.summary["env_steps"] == 2000 and result.final_policy.is_file()
    # The same training from the command line: the same validations, the same best policy.
    cli = tmp_path / "cli"
    run_geonav(*[a for layer in LAYERS for a in ("--config", layer)], "train", "--region", "A", "--steps", 2000, "--seed", 5, "--out", cli, "--eval-tasks", 0)
    assert eval_columns(cli) == logged
    assert (cli / "best.safetensors").read_bytes() == result.best_policy.read_bytes()


def test_a_callback_that_returns_false_stops_the_run_at_a_checkpoint_and_it_resumes(tmp_path):
    out = tmp_path / "run"
    stopped = geonav.train("A", 2000, seed=6, config=LAYERS, out=out, callback=lambda step, m: step < 1000)
    assert stopped.stopped_early and stopped.summary["env_steps"] == 1000
    assert [e["env_steps"] for e in stopped.evaluations] == [500, 1000]
    assert stopped.final_policy.name == "step-000000001000.safetensors" and stopped.final_policy.is_file()
    resumed = geonav.train("A", 2000, seed=6, config=LAYERS, out=out, resume=True)
    assert not resumed.stopped_early and resumed.summary["env_steps"] == 2000
    assert [e["env_steps"] for e in resumed.evaluations] == [1500, 2000]


def test_the_time_in_python_counts_the_callbacks_and_not_the_training(tmp_path):
    # Each of the four validations' callbacks takes at least 0.2 s; the training itself is Rust.
    result = geonav.train("A", 2000, seed=8, config=LAYERS, out=tmp_path / "run", callback=lambda step, m: time.sleep(0.2))
    assert 4 * 0.2 <= result.python_s < result.summary["wall_s"]
    quiet = geonav.train("A", 1000, seed=8, config=LAYERS, out=tmp_path / "quiet")
    assert 0.0 <= quiet.python_s < 0.2


class Enough(Exception):
    pass


def test_an_exception_in_the_callback_stops_the_run_after_a_checkpoint_and_reaches_the_caller(tmp_path):
    def callback(step, metrics):
        if step == 1000:
            raise Enough(f"stop at {step}")

    with pytest.raises(Enough, match="stop at 1000"):
        geonav.train("A", 2000, seed=7, config=LAYERS, out=tmp_path / "run", callback=callback)
    assert (tmp_path / "run" / "checkpoints" / "step-000000001000.safetensors").is_file()


def test_the_gil_is_released_while_training(tmp_path):
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(1)
            time.sleep(0.005)

    t = threading.Thread(target=tick)
    t.start()
    evaluations_seen_by_the_thread = []
    try:
        geonav.train("A", 2000, seed=8, config=LAYERS, out=tmp_path / "run", callback=lambda s, m: evaluations_seen_by_the_thread.append(len(ticks)))
    finally:
        done.set()
        t.join()
    # The other thread ran between every two evaluations: it held the GIL while Rust trained.
    gaps = [b - a for a, b in zip(evaluations_seen_by_the_thread, evaluations_seen_by_the_thread[1:])]
    assert gaps and min(gaps) > 0, (evaluations_seen_by_the_thread, len(ticks))


def test_bad_overrides_raise_geonavs_message(tmp_path):
    with pytest.raises(ValueError, match="td3.taux"):
        geonav.train("A", 100, config=LAYERS, overrides={"td3.taux": 0.01}, out=tmp_path / "a")
    with pytest.raises(ValueError, match="td3.tau"):
        geonav.train("A", 100, config=LAYERS, overrides={"td3.tau": -1.0}, out=tmp_path / "b")
    with pytest.raises(ValueError, match="region Z|Z"):
        geonav.train("Z", 100, config=LAYERS, out=tmp_path / "c")
    with pytest.raises(TypeError, match="callback"):
        geonav.train("A", 100, config=LAYERS, out=tmp_path / "d", callback=3)


def test_ctrl_c_stops_the_training_at_a_checkpoint_and_raises_keyboard_interrupt(tmp_path):
    import signal
    import subprocess
    import sys

    out = tmp_path / "run"
    # Python turns SIGINT into KeyboardInterrupt only if its parent did not ignore the signal,
    # and a shell's background job (a CI runner's, say) starts with it ignored: the child
    # restores Python's own handler first, so the test reads geonav's handling, not the runner's.
    script = (
        "import signal, sys, geonav\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "try:\n"
        f"    geonav.train('A', 200_000, seed=3, config={LAYERS!r}, out=sys.argv[1])\n"
        "except KeyboardInterrupt:\n"
        "    sys.exit(3)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", script, str(out)])
    try:
        deadline = time.monotonic() + 120
        while not ((out / "progress.csv").is_file() and (out / "progress.csv").read_text().count("\n") >= 3):
            assert time.monotonic() < deadline and p.poll() is None, "the training did not get under way"
            time.sleep(0.05)
        p.send_signal(signal.SIGINT)
        assert p.wait(timeout=60) == 3
    finally:
        if p.poll() is None:
            p.kill()
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["stopped_early"] and 0 < summary["env_steps"] < 200_000, summary
    assert Path(summary["checkpoint"]).is_file()
