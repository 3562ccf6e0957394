"""The motion models' names, and what the code after training needs to know of each.

The lattice (``grid``) and the physical models (``surrogate``, ``ode``: continuous centres,
one decision at a time) differ in how their tests are recorded, tabulated and drawn. A
``Family`` says so in plain fields, so that evaluation, recordings, tables, figures and
animations read what they need from ``family(model)`` and never compare model names;
``training.driver.backend_for`` chooses how a model trains and tests.
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import MinibotsError

GRID, SURROGATE, ODE = "grid", "surrogate", "ode"
PHYSICAL_MODELS = (SURROGATE, ODE)
MODELS = (GRID,) + PHYSICAL_MODELS


@dataclass(frozen=True)
class Family:
    """What recording, tabulating and drawing a motion model's test episodes needs."""

    model: str
    recording_file: str       # the recorded test episodes in a run directory
    record_hint: str          # the evaluate options that write that recording
    continuous: bool          # positions are centres in cm (floats) once per decision, in
                              # time decision_s, and the zone a region; else lattice points
    step_unit: str            # what one recorded step is: step (a lattice move) or decision
    title_suffix: str         # after the scenario in titles: "" or " on <model>"
    trail: int                # recorded steps over which an animation's trail fades out
    motion_measures: bool     # its test rows carry time to goal, decisions and the in-move
                              # causes (table2.MOTION_MEASURES)
    independent_runs: bool    # the runs of a training share no stream: a subset trains
                              # alone (--runs, one sweep task per run), and its final test
                              # can be replayed to record it
    test_episodes: int        # evaluate's default greedy test episodes per run
    record: int               # evaluate's default recorded test episodes per run
    progress_episodes: int    # evaluate shows its progress from this many episodes per run


def _physical(model: str) -> Family:
    return Family(model=model, recording_file=f"test_episodes_{model}.npz",
                  record_hint=f" --motion {model} --record 4", continuous=True,
                  step_unit="decision", title_suffix=f" on {model}", trail=60,
                  motion_measures=True, independent_runs=False, test_episodes=100, record=0,
                  progress_episodes=1)


FAMILIES = {GRID: Family(model=GRID, recording_file="test_episodes.npz", record_hint="",
                         continuous=False, step_unit="step", title_suffix="", trail=8,
                         motion_measures=False, independent_runs=True, test_episodes=1000,
                         record=10, progress_episodes=100_000),
            **{model: _physical(model) for model in PHYSICAL_MODELS}}


def check_model(model: str) -> None:
    """--motion: one of MODELS."""
    if model not in MODELS:
        raise MinibotsError(f"--motion = {model!r}: expected {', '.join(MODELS[:-1])} or "
                            f"{MODELS[-1]}")


def family(model: str) -> Family:
    """The Family of motion model ``model`` (checked as check_model does)."""
    check_model(model)
    return FAMILIES[model]
