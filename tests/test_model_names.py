"""Only the choosers compare a motion model's name: evaluation, recordings, tables, figures
and animations read ``minibots.models.family`` instead, and the back-ends are chosen in
``training.driver.backend_for``."""

import re
from pathlib import Path

import pytest

import minibots

pytestmark = pytest.mark.unit

PACKAGE = Path(minibots.__file__).parent
CHOOSERS = ("training/driver.py",    # backend_for: grid or a physical back-end
            "motion/lockstep.py")    # make_mover: the physical model's mover
_NAME = r"""(?:["'](?:grid|surrogate|ode)["']|\b(?:GRID|SURROGATE|ODE)\b)"""
COMPARISON = re.compile(rf"[=!]=\s*{_NAME}|{_NAME}\s*[=!]=|\bin\s*[(\[{{]\s*{_NAME}"
                        rf"|\bcase\s+{_NAME}")


def comparisons(text: str) -> list[str]:
    """The lines of ``text`` that compare a model name."""
    return [line.strip() for line in text.splitlines() if COMPARISON.search(line)]


def test_no_module_outside_the_choosers_compares_a_model_name():
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        name = path.relative_to(PACKAGE).as_posix()
        if name not in CHOOSERS and comparisons(path.read_text()):
            found[name] = comparisons(path.read_text())
    assert found == {}


@pytest.mark.parametrize("line", [
    'if motion == "grid":', "elif config.motion.model != 'ode':", 'x = "surrogate" == m',
    'if m in ("grid", "ode"):', "if model == GRID:", "if ODE != model:",
    "if model in [SURROGATE]:", 'case "grid":'])
def test_the_grep_sees_each_form_of_comparison(line):
    assert comparisons(line) == [line]


@pytest.mark.parametrize("line", [
    'motion: str = "grid"', "model: str = GRID", "check_model(motion)",
    'sweep = _mapping(data.get("grid"), "grid")', "if motion not in MODELS:",
    "WAVE_SLOTS = {SURROGATE: 32, ODE: 4}"])
def test_the_grep_leaves_names_that_are_not_compared(line):
    assert comparisons(line) == []
