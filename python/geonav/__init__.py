"""geonav from Python: geomagnetic navigation with deep reinforcement learning.

- ``NavEnv``: one navigation env, a ``gymnasium.Env`` (``gymnasium.make("GeoNav-v0")``).
- ``NavVectorEnv``: N envs stepped in Rust in one call, a ``gymnasium.vector.VectorEnv``
  (``gymnasium.make_vec("GeoNav-v0", num_envs=64, vectorization_mode="vector_entry_point")``).
- ``field`` and ``field_grid``: IGRF-14 at points and over grids, as numpy arrays.
- ``evaluate``: a Python policy on geonav's seeded suites, scored as ``geonav eval`` scores.
- ``load_policy``: a geonav policy as a ``torch.nn.Module`` (or a numpy callable).
- ``Policy``: geonav's own inference of a policy file.
- ``train``: the Rust TD3 trainer of ``geonav train``, in this process, with a callback at
  every validation evaluation (``TrainResult``); ``geonav-sweep`` builds Optuna sweeps on it.

See docs/python.md in the repository.
"""

from geonav._geonav import OUTCOMES, Policy, __version__, suite_names
from geonav.env import NavEnv
from geonav.evaluation import evaluate
from geonav.field import ELEMENTS, field, field_grid
from geonav.policies import load_policy
from geonav.registration import register_envs
from geonav.training import TrainResult, train
from geonav.vector import NavVectorEnv

register_envs()

__all__ = [
    "ELEMENTS",
    "OUTCOMES",
    "NavEnv",
    "NavVectorEnv",
    "Policy",
    "TrainResult",
    "__version__",
    "evaluate",
    "field",
    "field_grid",
    "load_policy",
    "register_envs",
    "suite_names",
    "train",
]
