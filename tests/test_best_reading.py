"""The rule that picks the f reading nearest the paper (experiments/readings_paper_table.py):
distances in units of 1 point and 5 %, no pick while a reading lacks runs, and the sweep
file of Table 2's a-e in the picked reading."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.unit

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


@pytest.fixture
def table(monkeypatch, tmp_path):
    """readings_paper_table with its results read from tmp_path/results/paper."""
    monkeypatch.syspath_prepend(str(EXPERIMENTS))
    sys.modules.pop("readings_paper_table", None)
    import readings_paper_table as module

    monkeypatch.setattr(module, "RESULTS", tmp_path / "results" / "paper")
    monkeypatch.setattr(module, "BEST_SWEEP", tmp_path / "table2_best_reading.yaml")
    return module


def write_runs(runs_dir: Path, count: int, no_failure: float, path: float) -> None:
    runs_dir.mkdir(parents=True)
    for run in range(count):
        test = {"no_failure_rate": no_failure, "path_steps": path}
        (runs_dir / f"run-{run:03d}.json").write_text(json.dumps({"test": test}))


def f_readings(results: Path, readings: dict[str, tuple[float, float, float, float]]) -> None:
    """Runs of Table 2's f cells and of reading cells: reading -> (double no failure,
    double path, single no failure, single path)."""
    for reading, (d_ok, d_path, s_ok, s_path) in readings.items():
        for algorithm, ok, path in (("double", d_ok, d_path), ("single", s_ok, s_path)):
            if reading in ("table2", "table2_unparked"):
                where = results / reading / "cells" / f"algorithm={algorithm},scenario=f"
                count = 20
            else:
                where = results / "readings" / "cells" / f"{reading},algorithm={algorithm}"
                count = 10 if algorithm == "double" else 20
            write_runs(where / "runs", count, ok, path)


def test_the_distance_is_the_worst_cell_and_metric_in_units_of_1_point_and_5_percent(table):
    assert table.worst_distance([(-0.05, 11.6), (0.19, -0.2)]) == pytest.approx(11.6 / 5)
    assert table.worst_distance([(0.5, 4.0), (-0.9, 1.0)]) == pytest.approx(0.9)
    assert table.worst_distance([(-3.0, 1.0)]) == pytest.approx(3.0)


def test_the_reading_nearest_the_paper_is_picked_once_every_reading_has_its_runs(
        table, tmp_path):
    results = tmp_path / "results" / "paper"
    # paper f: double 97.77 / 32.15, single 96.97 / 33.71
    f_readings(results, {
        "table2": (0.9635, 39.30, 0.9308, 43.54),                          # 22 % long: 5.8
        "table2_unparked": (0.958, 34.53, 0.933, 32.88),                   # 3.7 points
        "env.parked_obstacles=false,train.truncation=bootstrap":
            (0.975, 33.00, 0.968, 34.00),                                  # 2.6 % long: 0.53
        "train.max_steps=400": (0.977, 32.15, 0.90, 33.71)})               # 6.97 points
    reading, keys, rows, score = table.best_reading()
    assert reading == "env.parked_obstacles: false, train.truncation: bootstrap"
    assert keys == {"env.parked_obstacles": False, "train.truncation": "bootstrap"}
    assert len(rows["double"]) == 10 and len(rows["single"]) == 20
    assert score == pytest.approx(100 * (33.00 - 32.15) / 32.15 / 5)

    table.write_best_sweep()
    sweep = yaml.safe_load(table.BEST_SWEEP.read_text())
    assert sweep["set"] == {"env.parked_obstacles": False, "train.truncation": "bootstrap"}
    assert sweep["grid"] == {"scenario": ["a", "b", "c", "d", "e"]}
    table2 = yaml.safe_load((EXPERIMENTS / "table2.yaml").read_text())
    assert sweep["profiles"] == table2["profiles"] and sweep["cells"] == table2["cells"]


def test_no_reading_is_picked_while_one_lacks_runs(table, tmp_path):
    results = tmp_path / "results" / "paper"
    f_readings(results, {"table2": (0.9635, 39.30, 0.9308, 43.54),
                         "table2_unparked": (0.958, 34.53, 0.933, 32.88)})
    write_runs(results / "readings" / "cells" / "train.max_steps=400,algorithm=double" / "runs",
               9, 0.977, 32.15)
    assert table.best_reading() is None
    with pytest.raises(SystemExit, match="lacks runs"):
        table.write_best_sweep()
    assert not table.BEST_SWEEP.exists()
