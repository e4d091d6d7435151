"""Two ``geonav-sweep`` workers share one study on a real PostgreSQL server that this test
starts; one worker is killed with SIGKILL mid-trial. Optuna's heartbeat marks its trial
failed, the retry callback queues it again with its parameters, and the study ends with
exactly the asked number of finished trials, none run twice to completion."""

import glob
import os
import pwd
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import optuna
import pytest

# The heartbeat's retry callback is experimental in Optuna; the sweep rests on it, and this
# test is what checks it.
pytestmark = pytest.mark.filterwarnings("ignore::optuna.exceptions.ExperimentalWarning")
from optuna.storages import RetryHeartbeatStaleTrialCallback
from optuna.trial import TrialState
from sweep_helpers import SMOKE_SPACE, spawn_sweep

TRIALS = 6


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def pg_bin(name):
    found = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}")) or [shutil.which(name)]
    assert found[-1], f"PostgreSQL's {name} is not installed (scripts/install-deps installs postgresql)"
    return found[-1]


@pytest.fixture
def postgres():
    """A PostgreSQL server on 127.0.0.1 with a database ``geonav``; as root, run as the
    ``postgres`` user (the server refuses to run as root), in a directory of its own that
    user can reach."""
    as_user = []
    data = Path(tempfile.mkdtemp(prefix="geonav-pg-"))
    if os.geteuid() == 0:
        user = pwd.getpwnam("postgres")
        as_user = ["runuser", "-u", "postgres", "--"]
        os.chown(data, user.pw_uid, user.pw_gid)
    port = free_port()
    subprocess.run([*as_user, pg_bin("initdb"), "-D", str(data), "-U", "postgres", "--auth=trust", "-E", "UTF8"], check=True, capture_output=True)
    log = data / "server.log"
    subprocess.run(
        [*as_user, pg_bin("pg_ctl"), "-D", str(data), "-l", str(log), "-w", "-o", f"-p {port} -k {data} -c listen_addresses=127.0.0.1", "start"],
        check=True,
        capture_output=True,
    )
    try:
        subprocess.run([*as_user, pg_bin("createdb"), "-h", "127.0.0.1", "-p", str(port), "-U", "postgres", "geonav"], check=True, capture_output=True)
        yield f"postgresql://postgres@127.0.0.1:{port}/geonav"
    finally:
        subprocess.run([*as_user, pg_bin("pg_ctl"), "-D", str(data), "-m", "immediate", "stop"], capture_output=True)
        shutil.rmtree(data, ignore_errors=True)


def wait_for(what, timeout_s, predicate):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        got = predicate()
        if got:
            return got
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


def test_two_workers_one_killed_mid_trial_end_with_exactly_n_finished_trials(tmp_path, postgres):
    args = ["--space", SMOKE_SPACE, "--trials", TRIALS, "--storage", postgres, "--study", "two-workers", "--out", tmp_path / "sweep"]
    args += ["--heartbeat-s", 1, "--grace-s", 4, "--steps", 3000]
    logs = [open(tmp_path / f"worker-{i}.log", "w") for i in range(2)]
    # Both start at once on a fresh database: which creates the tables is theirs to settle.
    a = spawn_sweep(*args, "--sampler-seed", 1, log=logs[0])
    b = spawn_sweep(*args, "--sampler-seed", 2, log=logs[1])
    try:
        study = wait_for("the study", 60, lambda: _load(postgres))

        def b_mid_trial():
            for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
                if t.user_attrs.get("worker", "").endswith(f":{b.pid}") and t.intermediate_values:
                    return t.number
            return None

        killed = wait_for("worker B to be mid-trial", 240, b_mid_trial)
        b.send_signal(signal.SIGKILL)
        b.wait()
        assert a.wait(timeout=600) == 0, (tmp_path / "worker-0.log").read_text()
    finally:
        for p in (a, b):
            if p.poll() is None:
                p.kill()
                p.wait()
        for f in logs:
            f.close()

    trials = _load(postgres).get_trials(deepcopy=False)
    by_number = {t.number: t for t in trials}
    finished = [t for t in trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]
    assert len(finished) == TRIALS, [(t.number, t.state) for t in trials]
    # The killed worker's trial failed through its missing heartbeat, and its retry, with
    # the same parameters, finished.
    assert by_number[killed].state == TrialState.FAIL
    retries = [t for t in trials if RetryHeartbeatStaleTrialCallback.retried_trial_number(t) == killed]
    assert len(retries) == 1 and retries[0].state in (TrialState.COMPLETE, TrialState.PRUNED), [(t.number, t.state) for t in retries]
    assert retries[0].params == by_number[killed].params
    # Nothing ran twice to completion: no finished trial is a retry of another finished one;
    # every failed trial is the killed one or a surplus claim given back before it ran.
    for t in finished:
        original = RetryHeartbeatStaleTrialCallback.retried_trial_number(t)
        assert original is None or by_number[original].state == TrialState.FAIL, (t.number, original)
    failed = [t for t in trials if t.state == TrialState.FAIL]
    assert all(t.number == killed or t.user_attrs.get("surplus") for t in failed), [(t.number, t.user_attrs) for t in failed]
    assert not [t for t in trials if t.state in (TrialState.RUNNING, TrialState.WAITING)]
    assert (tmp_path / "sweep" / "best.toml").is_file()
    print(f"killed trial {killed}; trials: " + ", ".join(f"{t.number} {t.state.name.lower()}" + (f" (retry of {RetryHeartbeatStaleTrialCallback.retried_trial_number(t)})" if t.system_attrs.get("failed_trial") is not None else "") for t in trials))


def test_workers_opening_a_fresh_database_at_once_all_get_the_storage(tmp_path, postgres):
    """Six processes open the storage of a database without tables at the same moment; each
    gets it and sees the same study. Without the schema lock PostgreSQL refuses all but one
    ``CREATE TABLE`` with a unique violation."""
    go = tmp_path / "go"
    opener = (
        "import sys, time, pathlib, optuna\n"
        "from geonav.sweep.storage import open_storage\n"
        f"while not pathlib.Path({str(go)!r}).exists(): time.sleep(0.001)\n"
        "s = open_storage(sys.argv[1])\n"
        "optuna.create_study(study_name='race', storage=s, load_if_exists=True)\n"
        "print(len(optuna.get_all_study_summaries(s)))\n"
    )
    procs = [subprocess.Popen([sys.executable, "-c", opener, postgres], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path) for _ in range(6)]
    time.sleep(3.0)  # every interpreter has imported Optuna and waits for the signal
    go.touch()
    outs = [p.communicate(timeout=120) for p in procs]
    for p, (out, err) in zip(procs, outs):
        assert p.returncode == 0, err
        assert out.strip() == "1", out


def _load(url):
    from geonav.sweep.storage import open_storage

    try:
        return optuna.load_study(study_name="two-workers", storage=open_storage(url))
    except KeyError:
        return None
