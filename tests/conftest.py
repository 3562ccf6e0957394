"""Shared helpers for the config and CLI tests, and the check that every test has a tier."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / "configs"

# A budget that trains in about a second once the kernels are compiled (cached on disk).
TINY = ["train.episodes=200", "train.runs=2", "eval.episodes=20", "eval.curve_points=2"]

# Six robots, their own goals, starts anywhere on the perimeter: a scenario no code knows.
HEXA_SCENARIO = {
    "name": "hexa",
    "board_cm": 30,
    "zone": {"x": [12, 18], "y": [12, 18]},
    "goals": [[11, 15], [15, 19], [19, 15], [15, 11], [8, 8], [22, 22]],
    "starts": "perimeter",
    "min_spacing_cm": 6.0,
}


TIERS = ("unit", "kernel", "cli")


def pytest_collection_modifyitems(config, items):
    """Every test belongs to exactly one tier (``pytestmark = pytest.mark.<tier>`` at the top
    of its file), so that -m unit, -m kernel and -m cli split the suite between them."""
    wrong = sorted({f"{item.path.name} ({', '.join(tiers) or 'no tier'})" for item in items
                    if len(tiers := [t for t in TIERS if item.get_closest_marker(t)]) != 1})
    if wrong:
        raise pytest.UsageError(f"tests need exactly one of the markers {', '.join(TIERS)}: "
                                f"{'; '.join(wrong)}")


def write_yaml(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def minibots_exe() -> str:
    beside = Path(sys.executable).parent / "minibots"
    exe = str(beside) if beside.exists() else shutil.which("minibots")
    assert exe, "the minibots console script is not installed"
    return exe


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 120,
            env: dict | None = None) -> subprocess.CompletedProcess:
    """Run the installed ``minibots`` console script; text output captured."""
    return subprocess.run([minibots_exe(), *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, env=env)


def invoke_cli(*args, env: dict | None = None):
    """Run a ``minibots`` command in this process through Typer's CliRunner (no numba
    import per call, unlike run_cli); a click Result with exit_code, stdout and stderr."""
    from typer.testing import CliRunner

    from minibots.cli import app

    return CliRunner().invoke(app, [str(a) for a in args], env=env)


def sets(overrides: list[str]) -> list[str]:
    """``--set`` arguments of a list of KEY=VALUE strings."""
    return [a for o in overrides for a in ("--set", o)]


@pytest.fixture
def empty_config(tmp_path: Path) -> Path:
    """An empty config file: every key at its default."""
    path = tmp_path / "empty.yaml"
    path.write_text("")
    return path
