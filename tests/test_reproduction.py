"""Slow reproduction checks of the shipped quick configs (`make test-all`; CI skips them).

The quick budgets are 0.8 % of the paper's; these are the scenarios they already solve
(experiments/README.md has the table for all of them).
"""

from pathlib import Path

import numpy as np
import pytest

from minibots.config import load_config
from minibots.train import train

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


@pytest.mark.slow
@pytest.mark.parametrize("name, least", [("single", 1.0), ("scenario_a", 0.99),
                                         ("scenario_d", 0.99)])
def test_quick_config_solves_its_scenario(name, least):
    result = train(load_config(CONFIGS / f"{name}.yaml"))
    rates = [row["success_rate"] for row in result.test]
    assert len(rates) == 20
    assert np.mean(rates) >= least
