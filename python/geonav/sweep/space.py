"""The search space of a sweep: a TOML file whose ``[space]`` table names geonav config keys.

Each key has exactly one distribution::

    [space]
    "td3.tau" = { log = [0.001, 0.05] }          # log-uniform float
    "reward.alpha" = { float = [1.0, 20.0] }     # uniform float (optional step = 0.5)
    "td3.policy_delay" = { int = [1, 4] }        # integer (optional step = 1)
    "td3.batch_size" = { categorical = [128, 256, 512] }

An optional ``[sweep]`` table holds the sweep's own settings, each of which the command line
overrides: ``region``, ``steps``, ``seeds``, ``seed``, ``pruner``, ``trials``, ``config`` (base
config layers, paths relative to the space file) and ``set`` (fixed config keys, as a table of
dotted keys). With ``policy`` (a ``geonav eval --policy`` expression) the sweep trains nothing:
each trial scores that policy with ``geonav eval`` on ``tasks`` tasks (default 1000) of
``suite`` (default ``unknown``) for each of ``eval_seeds``, its value the mean ``metric``
(``sr``, the default, or ``spl``).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.9 and 3.10
    import tomli as tomllib


KINDS = ("float", "log", "int", "categorical")
SWEEP_KEYS = ("region", "steps", "seeds", "seed", "pruner", "trials", "config", "set")
#: The ``[sweep]`` keys of a sweep over a fixed policy's settings, scored by ``geonav eval``
#: (``policy`` makes a sweep one).
EVAL_KEYS = ("policy", "suite", "tasks", "eval_seeds", "metric")


class SpaceError(ValueError):
    """A search-space file that cannot be used; the message names the file and the key."""


@dataclass
class Param:
    """One config key and its distribution."""

    key: str
    kind: str
    low: Any = None
    high: Any = None
    step: Any = None
    choices: list = field(default_factory=list)

    def suggest(self, trial):
        """The trial's value of this key (Optuna's ``suggest_*``)."""
        if self.kind == "categorical":
            return trial.suggest_categorical(self.key, self.choices)
        if self.kind == "int":
            return trial.suggest_int(self.key, self.low, self.high, step=self.step or 1)
        if self.kind == "log":
            return trial.suggest_float(self.key, self.low, self.high, log=True)
        return trial.suggest_float(self.key, self.low, self.high, step=self.step)

    def corner(self):
        """A value inside the range (to check the key against geonav's config up front)."""
        return self.choices[0] if self.kind == "categorical" else self.low


@dataclass
class Space:
    """A parsed space file."""

    path: Path
    params: list
    settings: dict

    def base_layers(self):
        """The ``[sweep].config`` layers, resolved against the space file's directory."""
        layers = self.settings.get("config", [])
        if isinstance(layers, str):
            layers = [layers]
        return [str((self.path.parent / p).resolve()) for p in layers]


def _number(path, key, v, integer):
    ok = isinstance(v, int) if integer else isinstance(v, (int, float))
    if isinstance(v, bool) or not ok or (not integer and not math.isfinite(v)):
        kind = "an integer" if integer else "a finite number"
        raise SpaceError(f"{path}: space key {key!r}: {v!r} is not {kind}")
    return v


def _param(path, key, spec):
    if not isinstance(spec, dict):
        raise SpaceError(f"{path}: space key {key!r}: expected a table such as {{ float = [0.0, 1.0] }}, got {spec!r}")
    kinds = [k for k in spec if k in KINDS]
    unknown = [k for k in spec if k not in KINDS and k != "step"]
    if unknown:
        raise SpaceError(f"{path}: space key {key!r}: unknown field {unknown[0]!r} (fields: {', '.join(KINDS)}, step)")
    if len(kinds) != 1:
        raise SpaceError(f"{path}: space key {key!r}: give exactly one of {', '.join(KINDS)}; got {kinds or 'none'}")
    kind = kinds[0]
    value = spec[kind]
    if kind == "categorical":
        if not isinstance(value, list) or not value:
            raise SpaceError(f"{path}: space key {key!r}: categorical needs a non-empty list of choices")
        if "step" in spec:
            raise SpaceError(f"{path}: space key {key!r}: a categorical key has no step")
        return Param(key, kind, choices=value)
    if not isinstance(value, list) or len(value) != 2:
        raise SpaceError(f"{path}: space key {key!r}: {kind} needs [low, high]")
    integer = kind == "int"
    low, high = (_number(path, key, v, integer) for v in value)
    if not low < high:
        raise SpaceError(f"{path}: space key {key!r}: low {low} is not below high {high}")
    if kind == "log" and low <= 0:
        raise SpaceError(f"{path}: space key {key!r}: a log range needs low > 0, got {low}")
    step = spec.get("step")
    if step is not None:
        if kind == "log":
            raise SpaceError(f"{path}: space key {key!r}: a log range has no step")
        step = _number(path, key, step, integer)
        if step <= 0:
            raise SpaceError(f"{path}: space key {key!r}: step must be positive, got {step}")
    return Param(key, kind, low, high, step)


def load_space(path) -> Space:
    """Parses and checks a space file (not yet against geonav's config: see ``check``)."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise SpaceError(f"{path}: no such search-space file") from None
    except OSError as e:
        raise SpaceError(f"{path}: cannot read the search-space file: {e.strerror}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SpaceError(f"{path}: not valid TOML: {e}") from None
    unknown = [k for k in doc if k not in ("space", "sweep")]
    if unknown:
        raise SpaceError(f"{path}: unknown table {unknown[0]!r} (tables: space, sweep)")
    space = doc.get("space")
    if not isinstance(space, dict) or not space:
        raise SpaceError(f"{path}: no [space] table with at least one config key")
    settings = doc.get("sweep", {})
    bad = [k for k in settings if k not in SWEEP_KEYS + EVAL_KEYS]
    if bad:
        raise SpaceError(f"{path}: unknown [sweep] key {bad[0]!r} (keys: {', '.join(SWEEP_KEYS + EVAL_KEYS)})")
    if "policy" not in settings and any(k in settings for k in EVAL_KEYS):
        key = next(k for k in EVAL_KEYS if k in settings)
        raise SpaceError(f"{path}: [sweep] {key} belongs to a sweep over a policy's settings: give [sweep] policy too")
    if not isinstance(settings.get("set", {}), dict):
        raise SpaceError(f"{path}: [sweep] set is a table of dotted config keys")
    return Space(path, [_param(path, k, v) for k, v in space.items()], settings)
