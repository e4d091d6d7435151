"""The TensorBoard event file of a run holds every tag and step of its progress.csv."""

import csv
import math

from tbparse import SummaryReader


def test_tensorboard_reads_back_every_tag_and_step_of_progress_csv(trained_run):
    events = list(trained_run.glob("events.out.tfevents.*"))
    assert len(events) == 1, events
    scalars = SummaryReader(str(events[0])).scalars
    got = {(row.tag, int(row.step)): row.value for row in scalars.itertuples()}
    with open(trained_run / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert rows
    expected = {}
    for row in rows:
        step = int(row["global_step"])
        for tag, cell in row.items():
            if tag == "global_step" or cell == "" or not math.isfinite(float(cell)):
                continue
            expected[(tag, step)] = float(cell)
    assert set(got) == set(expected)
    for key, value in expected.items():
        assert math.isclose(got[key], value, rel_tol=1e-6, abs_tol=1e-6), key
    assert {"losses/qf1_loss", "charts/SPS", "charts/episodic_return"} <= {tag for tag, _ in got}
