"""Shared fixtures: the geonav binary (``GEONAV_BIN``, set by scripts/test) and a small
trained policy made with it once per session."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def geonav_bin():
    path = os.environ.get("GEONAV_BIN") or shutil.which("geonav")
    assert path and Path(path).exists(), "set GEONAV_BIN to the geonav binary (scripts/test does)"
    return path


@pytest.fixture(scope="session")
def run_geonav(geonav_bin):
    def run(*args, json_out=False):
        out = subprocess.run([geonav_bin, *map(str, args)], check=True, capture_output=True, text=True)
        return json.loads(out.stdout) if json_out else out.stdout

    return run


@pytest.fixture(scope="session")
def trained_run(tmp_path_factory, run_geonav):
    """A run directory of ``geonav train`` (3000 env steps in region A, seed 5): its
    checkpoints and progress logs."""
    out = tmp_path_factory.mktemp("train") / "run"
    run_geonav(
        "train", "--region", "A", "--steps", 3000, "--seed", 5, "--out", out, "--eval-tasks", 20,
        "--set", "td3.learning_starts=1000", "--set", "train.checkpoint_every=1000", "--set", "train.eval_every=0",
    )
    return out
