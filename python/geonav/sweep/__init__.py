"""Sweeps with Optuna over geonav's trainer: ``geonav-sweep`` and ``geonav.sweep.run``.

- ``space``: the search-space file (each config key with ``float``, ``log``, ``int`` or
  ``categorical``), and the sweep's own settings beside it.
- ``objective``: one trial, trained with ``geonav.train`` on K seeds, scored by validation
  SPL on validation tasks of the sweep's seed; the pruner fed by the training's callback.
- ``eval_objective``: one trial of a sweep over a fixed policy's settings (``[sweep]
  policy``), scored by ``geonav eval`` on the sweep's suite and seeds; nothing trained.
- ``worker``: runs trials until the study holds exactly N finished ones, with any number of
  workers on any number of hosts, some of which may die.
- ``storage``: SQLite or PostgreSQL through Optuna's RDB storage, with a heartbeat and a
  retry of the trials of dead workers; one error line for a URL that cannot be used.
- ``outputs``: ``best.toml`` (a config layer), the trials' table, the figures.
- ``cli``: the ``geonav-sweep`` command.

See docs/sweeps.md in the repository.
"""

from geonav.sweep.cli import Sweep, main, run
from geonav.sweep.space import Space, SpaceError, load_space

__all__ = ["Space", "SpaceError", "Sweep", "load_space", "main", "run"]
