"""experiments/scaling_table.py: a cell's row from hand-made compact results, and a sweep
without finished runs."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.unit

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
CAUSES = ("collision", "step_limit", "zone", "off_board", "other_goal")


@pytest.fixture
def scaling_table(monkeypatch):
    monkeypatch.syspath_prepend(str(EXPERIMENTS))
    sys.modules.pop("scaling_table", None)
    import scaling_table

    return scaling_table


def run_doc(success: float, curve: list[float], seconds: float) -> dict:
    test = {"success_rate": success, "no_failure_rate": success + 0.01, "path_steps": 12.0,
            "path_length_cm": 14.0, **{f"{c}_rate": 0.0 for c in CAUSES}}
    test["collision_rate"] = 1.0 - success
    return {"test": test, "episodes": 1000, "train_seconds": seconds, "robot_steps": 50_000,
            "curve": [{"episode": 200 * (k + 1), "success_rate": s}
                      for k, s in enumerate(curve)]}


def make_cell(sweep: Path, robots: int, docs: list[dict], runs: int = 2,
              algorithm: str = "double") -> None:
    cell = sweep / "cells" / f"algorithm={algorithm},scenario.robots={robots}"
    (cell / "runs").mkdir(parents=True)
    config = {"algorithm": algorithm, "train": {"runs": runs},
              "scenario": {"board_cm": 30, "goals": [[k, 0] for k in range(robots)]}}
    (cell / "config.yaml").write_text(yaml.safe_dump(config))
    for k, doc in enumerate(docs):
        (cell / "runs" / f"run-{k:03d}.json").write_text(json.dumps(doc))


def test_a_cell_s_row_is_its_runs_means(scaling_table, tmp_path):
    make_cell(tmp_path, 6, [run_doc(0.9, [0.2, 0.85, 0.9, 0.9, 0.9], 10.0),
                            run_doc(0.7, [0.1, 0.65, 0.7, 0.7, 0.7], 30.0)])
    (row,) = scaling_table.rows_of(tmp_path)
    assert row["robots"] == 6 and row["runs"] == 2 and row["budget"] == 1000
    assert row["success"] == pytest.approx(80.0)
    assert row["success_std"] == pytest.approx(10.0)
    assert row["no_failure"] == pytest.approx(81.0)
    assert row["collision"] == pytest.approx(20.0)
    assert row["run_s"] == pytest.approx(20.0)
    assert row["steps_per_episode"] == pytest.approx(50.0)
    # mean curve 15, 75, 80, 80, 80: within 1 point of the final 80 from episode 600 on;
    # its last fifth (one point of five) at 80, no lag
    assert row["settled"] == 600 and row["lag"] == pytest.approx(0.0) and row["plateau"]
    scaling_table.main(tmp_path)
    assert (tmp_path / "scaling.png").stat().st_size > 0
    text = (tmp_path / "scaling.md").read_text()
    assert "| 30 | double | 6 | 0.001 M | 2 | 80.0 ± 10.0 | 81.0 |" in text and "| 0.0 |\n" in text


def test_a_curve_still_rising_is_not_a_plateau(scaling_table, tmp_path):
    curve = [0.1 * k for k in range(10)]      # 0-90 %: its last fifth at 80 and 90
    make_cell(tmp_path, 2, [run_doc(0.9, curve, 1.0)])
    (row,) = scaling_table.rows_of(tmp_path)
    assert row["lag"] == pytest.approx(5.0) and not row["plateau"]
    assert row["settled"] == 2000                # only its last point is within 1 point


def test_a_noisy_curve_at_its_final_level_is_a_plateau(scaling_table, tmp_path):
    curve = [0.5, 0.9, 0.92, 0.88, 0.91, 0.89, 0.92, 0.88, 0.91, 0.89]
    make_cell(tmp_path, 2, [run_doc(0.9, curve, 1.0)])
    (row,) = scaling_table.rows_of(tmp_path)
    assert row["settled"] == 1800 and row["plateau"]   # late by point-by-point settling


def test_a_sweep_without_finished_runs_says_so(scaling_table, tmp_path, capsys):
    (tmp_path / "cells" / "algorithm=double,scenario.robots=8").mkdir(parents=True)
    scaling_table.main(tmp_path)
    assert capsys.readouterr().out == "(no cell finished yet)\n"
    assert not (tmp_path / "scaling.png").exists() and not (tmp_path / "scaling.md").exists()


RISING = [0.1 * k for k in range(10)]
FLAT = [0.9] * 10


def in_tmp(scaling_table, tmp_path: Path, monkeypatch) -> Path:
    """The study's results and the rounds' sweep files under tmp_path; its sweep dir."""
    monkeypatch.setattr(scaling_table, "SWEEP", tmp_path / "scaling")
    monkeypatch.setattr(scaling_table, "extend_sweep_file",
                        lambda factor: tmp_path / f"scaling{scaling_table.ROUNDS[factor]}.yaml")
    return tmp_path / "scaling"


def test_the_extension_sweep_holds_the_rising_cells_at_twice_the_budget(
        scaling_table, tmp_path, monkeypatch):
    from minibots.sweep import load_sweep

    sweep, path = in_tmp(scaling_table, tmp_path, monkeypatch), tmp_path / "scaling_extended.yaml"
    make_cell(sweep, 3, [run_doc(0.9, FLAT, 1.0)], runs=1)
    make_cell(sweep, 5, [run_doc(0.9, RISING, 1.0)], runs=2, algorithm="single")
    with pytest.raises(SystemExit, match="still lacks runs"):
        scaling_table.write_extend_sweep(2)             # the 5-robot cell has 1 of 2 runs
    assert not path.exists()
    (sweep / "cells" / "algorithm=single,scenario.robots=5" / "runs" / "run-001.json"
     ).write_text(json.dumps(run_doc(0.9, RISING, 1.0)))
    scaling_table.write_extend_sweep(2)
    doc = yaml.safe_load(path.read_text())
    assert doc["cells"] == [{"algorithm": "single", "scenario.board_cm": 30,
                             "scenario.robots": 5}]
    doc["base"] = str(EXPERIMENTS / doc["base"])
    path.write_text(yaml.safe_dump(doc))
    (cell,) = load_sweep(path, profile="paper").cells
    assert cell.id == "algorithm=single,scenario.board_cm=30,scenario.robots=5"
    assert cell.config.scenario.board_cm == 30 and len(cell.config.scenario.goals) == 5
    assert (cell.config.train.episodes, cell.config.train.epsilon.every) == (10_000_000, 1000)
    assert cell.config.train.runs == 10


def test_the_second_round_holds_the_cells_still_rising_at_twice_the_budget(
        scaling_table, tmp_path, monkeypatch):
    from minibots.sweep import load_sweep

    sweep = in_tmp(scaling_table, tmp_path, monkeypatch)
    first, path = tmp_path / "scaling_extended", tmp_path / "scaling_extended_4x.yaml"
    for robots in (5, 6):
        make_cell(sweep, robots, [run_doc(0.9, RISING, 1.0)], runs=1, algorithm="single")
    with pytest.raises(SystemExit, match="no 2 x round yet"):
        scaling_table.write_extend_sweep(4)
    scaling_table.write_extend_sweep(2)
    make_cell(first, 5, [run_doc(0.9, FLAT, 2.0)], runs=1, algorithm="single")
    with pytest.raises(SystemExit, match="scaling_extended still lacks runs"):
        scaling_table.write_extend_sweep(4)             # no run of the 6-robot cell at 2 x
    assert not path.exists()
    make_cell(first, 6, [run_doc(0.9, RISING, 2.0)], runs=1, algorithm="single")
    scaling_table.write_extend_sweep(4)
    text = path.read_text()
    assert "# The cells of experiments/scaling_extended.yaml" in text
    assert "plateau at 2 times the paper's budget" in text
    doc = yaml.safe_load(text)
    assert doc["cells"] == [{"algorithm": "single", "scenario.board_cm": 30,
                             "scenario.robots": 6}]
    doc["base"] = str(EXPERIMENTS / doc["base"])
    path.write_text(yaml.safe_dump(doc))
    (cell,) = load_sweep(path, profile="paper").cells
    assert (cell.config.train.episodes, cell.config.train.epsilon.every) == (20_000_000, 2000)
    assert doc["profiles"]["paper"]["set"]["train.episodes"] == 100_000_000   # double Q


def test_every_cell_at_its_plateau_extends_nothing(scaling_table, tmp_path, monkeypatch):
    sweep, path = in_tmp(scaling_table, tmp_path, monkeypatch), tmp_path / "scaling_extended.yaml"
    make_cell(sweep, 3, [run_doc(0.9, FLAT, 1.0)], runs=1)
    with pytest.raises(SystemExit, match="nothing to extend"):
        scaling_table.write_extend_sweep(2)
    assert not path.exists()
    with pytest.raises(SystemExit, match="expected a budget factor in 2, 4"):
        scaling_table.write_extend_sweep(3)


def test_the_longer_budget_s_rows_join_the_table(scaling_table, tmp_path):
    sweep = tmp_path / "scaling"
    make_cell(sweep, 5, [run_doc(0.8, RISING, 1.0)])
    longer = run_doc(0.95, FLAT, 2.0) | {"episodes": 2000}
    make_cell(tmp_path / "scaling_extended", 5, [longer])
    make_cell(tmp_path / "scaling_extended_4x", 5, [run_doc(0.97, FLAT, 4.0) | {"episodes": 4000}])
    scaling_table.main(sweep)
    text = (sweep / "scaling.md").read_text()
    assert "| 30 | double | 5 | 0.001 M | 1 | 80.0 ± 0.0 |" in text
    assert "| 30 | double | 5 | 0.002 M | 1 | 95.0 ± 0.0 |" in text
    assert "| 30 | double | 5 | 0.004 M | 1 | 97.0 ± 0.0 |" in text
    assert (sweep / "scaling.png").stat().st_size > 0


def test_every_round_can_be_collected(scaling_table):
    """collect_paper.py (collect_long.sh) knows each round's results and sweep file."""
    sys.modules.pop("collect_paper", None)
    import collect_paper

    for suffix in scaling_table.ROUNDS.values():
        assert collect_paper.SWEEPS[f"scaling{suffix}"] == f"scaling{suffix}"
        assert (EXPERIMENTS / f"scaling{suffix}.yaml").is_file()
