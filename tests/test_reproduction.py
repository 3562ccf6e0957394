"""Slow reproduction checks of the shipped quick configs (`make test-all`; CI skips them).

The quick budgets are 0.8 % of the paper's; these are the scenarios they already solve
(experiments/README.md has the table for all of them).
"""

from pathlib import Path

import numpy as np
import pytest

from minibots.config import load_config
from minibots.training import train

pytestmark = pytest.mark.kernel

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


@pytest.mark.slow
@pytest.mark.parametrize("name, least", [("single", 1.0), ("scenario_a", 0.99),
                                         ("scenario_d", 0.99)])
def test_quick_config_solves_its_scenario(name, least):
    result = train(load_config(CONFIGS / f"{name}.yaml"))
    rates = [row["success_rate"] for row in result.test]
    assert len(rates) == 20
    assert np.mean(rates) >= least


PAPER = Path(__file__).resolve().parents[1] / "experiments" / "results" / "paper"


def committed_run(sweep: str, cell: str, run: int) -> Path:
    path = PAPER / sweep / "cells" / cell / "runs" / f"run-{run:03d}.json"
    if not path.is_file():
        pytest.skip(f"{path} is not committed yet")
    return path


@pytest.mark.slow
@pytest.mark.reproduce_check
def test_committed_paper_run_is_retrained_bit_for_bit():
    """Retrain run 0 of the committed paper-budget cell (scenario a, double Q) from its
    config and seed: the same final test, learning curve, robot-steps and recorded test
    episodes as committed, so the committed results come from the committed code."""
    import json

    from minibots import compact

    path = committed_run("table2", "algorithm=double,scenario=a", 0)
    cell = path.parents[1]
    want = json.loads(path.read_text())
    config = load_config(cell / "config.yaml")
    assert compact.config_sha256(config) == want["config_sha256"]
    result = train(config, runs=[0])
    got = compact.documents(result)[0]
    for key in ("run", "train_seed", "test_seed", "run_test_seed", "episodes", "robot_steps",
                "curve"):
        assert got[key] == want[key], key
    assert compact.same_test(got["test"], want["test"])
    recording = compact.record_test(result)
    with np.load(path.with_suffix(".npz")) as saved:
        for field in compact.RECORDING_FIELDS:
            got_field = getattr(recording, field)
            if field == "stats":   # later columns (the metric readings') postdate the file
                got_field = got_field[:, :saved[field].shape[1]]
            assert np.array_equal(got_field, saved[field]), field
