"""physics_transfer.py takes a run's Q tables from metric_readings.py's retraining in the
same checkout instead of training the run again, and only when that retraining's final
test is the committed one."""

from __future__ import annotations

import io
import json
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.unit

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


@pytest.fixture
def scripts(monkeypatch, tmp_path):
    monkeypatch.syspath_prepend(str(EXPERIMENTS))
    for name in ("metric_readings", "physics_transfer"):
        sys.modules.pop(name, None)
    import metric_readings
    import physics_transfer

    monkeypatch.setattr(metric_readings, "OUT", tmp_path)
    return metric_readings, physics_transfer


def keep(metric_readings, run: int, test: dict, source: str = "retrained") -> np.ndarray:
    """A retrained run's document and tables as metric_readings.retrain leaves them."""
    cell = "algorithm=double,scenario=d"
    q = np.random.default_rng(run).random((1, 4, 3, 2, 8))
    doc = {"cell": cell, "run": run, "source": source, "train_seconds": 12.5, "test": test}
    path = metric_readings.result_path(metric_readings.OUT, cell, run)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc))
    buffer = io.BytesIO()
    np.save(buffer, q)
    metric_readings.tables_path(metric_readings.OUT, cell, run).write_bytes(buffer.getvalue())
    return q


def test_the_tables_of_a_retrained_run_are_taken_when_its_test_is_the_committed_one(scripts):
    metric_readings, physics_transfer = scripts
    test = {"success_rate": 1.0, "path_steps": 20.7, "robot_success_rate": 1.0}
    q = keep(metric_readings, 3, test)
    (got, grid), seconds = physics_transfer.retrained_tables("d", 3, {"success_rate": 1.0,
                                                                      "path_steps": 20.7})
    assert np.array_equal(got, q) and grid == test and seconds == 12.5


def test_tables_whose_test_differs_or_that_are_missing_are_not_taken(scripts):
    metric_readings, physics_transfer = scripts
    keep(metric_readings, 4, {"success_rate": 0.9, "path_steps": 20.7})
    assert physics_transfer.retrained_tables("d", 4, {"success_rate": 1.0,
                                                      "path_steps": 20.7}) is None
    keep(metric_readings, 5, {"success_rate": 1.0}, source="physics_transfer")
    assert physics_transfer.retrained_tables("d", 5, {"success_rate": 1.0}) is None
    assert physics_transfer.retrained_tables("d", 6, {"success_rate": 1.0}) is None
