"""Read a geonav run's TensorBoard scalars (the same tags as its progress.csv).

    python examples/read_tensorboard.py [RUN_DIR]

RUN_DIR is a ``geonav train`` directory or a teacher's directory of ``geonav run``
(``results/<run>/A``). Without one, a short run is trained first with ``geonav train``
(the binary on PATH, or GEONAV_BIN). ``tensorboard --logdir RUN_DIR`` shows the same.
"""

import os
import shutil
import subprocess
import sys
import tempfile

from tbparse import SummaryReader

if len(sys.argv) > 1:
    run_dir = sys.argv[1]
else:
    binary = os.environ.get("GEONAV_BIN") or shutil.which("geonav")
    run_dir = os.path.join(tempfile.mkdtemp(), "run")
    subprocess.run([binary, "train", "--region", "A", "--steps", "2000", "--seed", "3", "--out", run_dir,
                    "--eval-tasks", "10", "--set", "td3.learning_starts=1000"], check=True, capture_output=True)

scalars = SummaryReader(run_dir).scalars
print(f"{len(scalars)} scalars, tags: {sorted(scalars.tag.unique())}")
returns = scalars[scalars.tag == "charts/episodic_return"]
print(returns[["step", "value"]].to_string(index=False))
assert not scalars.empty
