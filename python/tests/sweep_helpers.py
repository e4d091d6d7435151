"""What the sweep tests share: running ``geonav-sweep`` as a user does, and reading a study."""

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SMOKE_SPACE = REPO / "configs" / "sweeps" / "smoke.toml"


def sweep_command():
    """The ``geonav-sweep`` console script of this interpreter's environment."""
    script = Path(sys.executable).with_name("geonav-sweep")
    assert script.is_file(), f"{script}: the package's console script is not installed"
    return [str(script)]


def run_sweep(*args, check=True, **kw):
    out = subprocess.run([*sweep_command(), *map(str, args)], capture_output=True, text=True, cwd=REPO, **kw)
    if check:
        assert out.returncode == 0, out.stderr
    return out


def spawn_sweep(*args, log):
    return subprocess.Popen([*sweep_command(), *map(str, args)], stdout=log, stderr=subprocess.STDOUT, cwd=REPO, env=os.environ.copy())
