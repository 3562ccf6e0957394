"""Every experiments/*.py script a user runs answers --help with its docstring and changes
nothing (before, several took --help for a path or a flag and ran)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.cli

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ("collect_paper", "metric_readings", "paper_budget", "paper_table", "physics_transfer",
           "readings_paper_table", "readings_table", "scaling_table", "shortest_paths",
           "transfer_table")


def test_every_script_is_listed():
    helpers = {"readme_block", "script_args"}   # imported by the scripts, not run
    assert {p.stem for p in (ROOT / "experiments").glob("*.py")} - helpers == set(SCRIPTS)


@pytest.mark.parametrize("script", SCRIPTS)
def test_help_prints_the_docstring_and_writes_nothing(script):
    before = subprocess.run(["git", "status", "--porcelain", "--", "experiments", "README.md"],
                            cwd=ROOT, capture_output=True, text=True).stdout
    done = subprocess.run([sys.executable, f"experiments/{script}.py", "--help"], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    first = (ROOT / "experiments" / f"{script}.py").read_text().split('"""')[1].split("\n")[0]
    assert first.strip() in done.stdout.replace("\n", " ")
    assert "usage:" in done.stdout
    after = subprocess.run(["git", "status", "--porcelain", "--", "experiments", "README.md"],
                           cwd=ROOT, capture_output=True, text=True).stdout
    assert after == before
