"""physics_transfer.py writes a run's file after each of its two parts (the grid policy's
tests, then its training on the dynamics), so a stop during the second part keeps the
first, and a resumed run does only what its file lacks: a test whose row it holds is not
run again (an ode row only counts at today's ode step)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

pytestmark = pytest.mark.unit

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


class Stop(Exception):
    """A session's end in the middle of a run."""


@pytest.fixture
def transfer(monkeypatch):
    """physics_transfer with its training and tests replaced by records of their calls."""
    monkeypatch.syspath_prepend(str(EXPERIMENTS))
    sys.modules.pop("physics_transfer", None)
    import physics_transfer

    calls = {"grid_policy": 0, "tests": [], "continue": 0, "stop": False}

    def grid_policy(config, scenario, run, seconds):
        calls["grid_policy"] += 1
        seconds["train"] = 1.0
        return np.zeros(3), {"scenario": scenario, "run": run, "grid": {"success_rate": 1.0},
                             "ode_dt_s": physics_transfer.ode_step(config)}

    def run_tests(q, tests, master, run, seconds, prefix=""):
        calls["tests"].append(prefix + ",".join(tests))
        return {name: {"success_rate": 0.5, "test_episodes": episodes}
                for name, (_, episodes) in tests.items()}

    def continue_on_surrogate(q, config, run, episodes):
        calls["continue"] += 1
        if calls["stop"]:
            raise Stop
        return SimpleNamespace(q=q + 1, robot_steps=10, curve=[{"episode": episodes}])

    monkeypatch.setattr(physics_transfer, "grid_policy", grid_policy)
    monkeypatch.setattr(physics_transfer, "run_tests", run_tests)
    monkeypatch.setattr(physics_transfer, "continue_on_surrogate", continue_on_surrogate)
    monkeypatch.setattr(physics_transfer, "synchronous_calibration", lambda where: where)
    return physics_transfer, calls


def as_older_file(path: Path, drop: tuple[str, ...] = (), **values) -> dict:
    """Rewrite a run's file as an earlier version of the script left it: without the rows
    in ``drop``, with ``values`` set; the new document."""
    doc = json.loads(path.read_text())
    for key in drop:
        del doc[key]
    doc.update(values)
    path.write_text(json.dumps(doc))
    return doc


def test_a_stop_in_the_dynamics_part_keeps_the_grid_tests(transfer, tmp_path):
    physics_transfer, calls = transfer
    path = physics_transfer.result_path(tmp_path, "d", 3)
    calls["stop"] = True
    with pytest.raises(Stop):
        physics_transfer.transfer_run("d", 3, 2, True, tmp_path)
    kept = json.loads(path.read_text())
    assert kept["ode"]["test_episodes"] == 2 and "dynamics" not in kept
    assert physics_transfer.missing(kept, 2, kept["ode_dt_s"]) == []
    assert not physics_transfer.done(path, 2, True)
    assert physics_transfer.done(path, 2, False)

    calls.update(stop=False, tests=[])
    doc = physics_transfer.transfer_run("d", 3, 2, True, tmp_path)
    assert calls["tests"] == ["dynamics_surrogate,ode"]      # the grid tests not again
    assert calls["grid_policy"] == 2                          # the tables, once more
    assert doc["dynamics"]["ode"]["test_episodes"] == 2
    assert json.loads(path.read_text()) == doc
    assert physics_transfer.done(path, 2, True)


def test_more_ode_episodes_redo_the_ode_tests_and_the_dynamics(transfer, tmp_path):
    physics_transfer, calls = transfer
    path = physics_transfer.result_path(tmp_path, "d", 0)
    physics_transfer.transfer_run("d", 0, 2, True, tmp_path)
    assert physics_transfer.done(path, 2, True) and not physics_transfer.done(path, 3, True)
    calls["tests"] = []
    physics_transfer.transfer_run("d", 0, 3, True, tmp_path)
    assert calls["tests"] == ["ode", "dynamics_surrogate,ode"]   # surrogate rows kept
    assert physics_transfer.done(path, 3, True)


def test_a_scenario_without_a_dynamics_budget_has_one_part(transfer, tmp_path):
    physics_transfer, calls = transfer
    path = physics_transfer.result_path(tmp_path, "a", 0)
    physics_transfer.transfer_run("a", 0, 2, True, tmp_path)
    assert calls["continue"] == 0 and "dynamics" not in json.loads(path.read_text())
    assert physics_transfer.done(path, 2, True)


def test_a_pass_without_ode_adds_the_missing_tests_and_keeps_the_ode_row(transfer, tmp_path):
    physics_transfer, calls = transfer
    path = physics_transfer.result_path(tmp_path, "c", 0)
    physics_transfer.transfer_run("c", 0, 20, False, tmp_path)
    as_older_file(path, drop=("surrogate_synchronous",))   # before that test existed
    calls["tests"] = []
    physics_transfer.transfer_run("c", 0, 0, False, tmp_path)
    assert calls["tests"] == ["surrogate_synchronous"]
    kept = json.loads(path.read_text())
    assert kept["ode"]["test_episodes"] == 20 and "surrogate_synchronous" in kept
    assert physics_transfer.done(path, 20, False)


def test_an_ode_row_at_another_step_is_measured_again(transfer, tmp_path):
    physics_transfer, calls = transfer
    path = physics_transfer.result_path(tmp_path, "c", 1)
    physics_transfer.transfer_run("c", 1, 5, False, tmp_path)
    dt_s = json.loads(path.read_text())["ode_dt_s"]
    doc = as_older_file(path, ode_dt_s=2.5e-5)          # the step of the earliest ode tests
    assert physics_transfer.missing(doc, 5, dt_s) == ["ode"]
    assert physics_transfer.missing(doc, 0, dt_s) == []
    assert not physics_transfer.done(path, 5, False) and physics_transfer.done(path, 0, False)
    calls["tests"] = []
    physics_transfer.transfer_run("c", 1, 5, False, tmp_path)
    assert calls["tests"] == ["ode"]
    assert json.loads(path.read_text())["ode_dt_s"] == dt_s
    assert physics_transfer.done(path, 5, False)


def test_new_grid_tests_drop_an_ode_row_of_another_step(transfer, tmp_path):
    physics_transfer, calls = transfer
    path = physics_transfer.result_path(tmp_path, "c", 2)
    physics_transfer.transfer_run("c", 2, 5, False, tmp_path)
    as_older_file(path, drop=("surrogate_synchronous",), ode_dt_s=2.5e-5)
    calls["tests"] = []
    physics_transfer.transfer_run("c", 2, 0, False, tmp_path)
    assert calls["tests"] == ["surrogate_synchronous"]
    kept = json.loads(path.read_text())
    assert "ode" not in kept and kept["ode_dt_s"] != 2.5e-5   # the file stays consistent
    assert "ode" not in kept["seconds"]
