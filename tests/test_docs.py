"""What the README promises: its commands and its inline scenario example."""

import re
from pathlib import Path

import pytest
import yaml

from minibots.config import from_dict
from minibots.world import build_world

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parents[1]


def test_readme_gives_the_two_quick_start_commands():
    text = (ROOT / "README.md").read_text()
    assert "make demo" in text and "make test" in text
    assert "make test" in (ROOT / ".ci" / "run").read_text()


def test_readme_inline_scenario_is_valid():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```yaml\n(scenario:.*?)```", text, re.S).group(1)
    cfg = from_dict(yaml.safe_load(block))
    world = build_world(cfg.scenario)
    assert world.cell.shape[0] == 6 and cfg.scenario.name == "six"
