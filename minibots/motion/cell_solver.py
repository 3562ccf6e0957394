"""The step and friction tolerance of ode cell moves (``motion.cell_solver``).

``fast`` integrates cell moves at dt 1/60 ms with PGS tolerance FAST_PGS_TOLERANCE: every
oracle of docs/robot.md section 6 within 1 % of the spec's setting and the calibration
moves' mean duration within 0.3 % of it (``benchmarks/README.md``, "ode settings"); it replaces
robot.solver's step and tolerance only while both are the spec's (1e-5 s, 1e-7). ``spec``
keeps ``robot.solver`` as configured. The ``robot:`` defaults stay the spec's.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from ..physics.params import Robot, Solver

if TYPE_CHECKING:
    from ..config import Config

FAST_DT_S = 1e-3 / 60            # 60 steps per control period of 1 ms
FAST_PGS_TOLERANCE = 1e-3


def fast_robot(robot: Robot) -> Robot:
    """``robot`` with the fast setting's step and PGS tolerance."""
    return replace(robot, solver=replace(robot.solver, dt_s=FAST_DT_S,
                                         pgs_tolerance=FAST_PGS_TOLERANCE))


def cell_robot(config: Config) -> Robot:
    """The robot the ode model integrates: for cell moves under ``motion.cell_solver:
    fast`` with robot.solver's step and tolerance at the spec's values, the fast setting;
    else ``config.robot`` (a step or tolerance set in robot.solver is used as set)."""
    m, solver, spec = config.motion, config.robot.solver, Solver()
    at_spec = (solver.dt_s, solver.pgs_tolerance) == (spec.dt_s, spec.pgs_tolerance)
    if m.action == "cell" and m.cell_solver == "fast" and at_spec:
        return fast_robot(config.robot)
    return config.robot
