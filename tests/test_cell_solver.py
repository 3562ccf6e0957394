"""motion.cell_solver: ode cell moves at the fast setting keep every deterministic oracle of
docs/robot.md section 6 within 1 % of the spec setting, and the spec setting stays
selectable (benchmarks/ode_settings.py has the full measurement)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from minibots.config import from_dict
from minibots.motion.cell_solver import FAST_DT_S, FAST_PGS_TOLERANCE, cell_robot, fast_robot
from minibots.motion.lockstep import OdeMover
from minibots import layout as L
from minibots.physics.batch import PATTERNS, RobotBatch
from minibots.physics.params import Robot

pytestmark = [pytest.mark.kernel, pytest.mark.fast]

W_NOM = 1050.0
CASES = ([(p, w) for w in (900.0, 1000.0, 1050.0, 1100.0) for p in ("fwd", "cw")]
         + [("D+", W_NOM), ("E+", W_NOM)])


def quiet(robot: Robot) -> Robot:
    """``robot`` with the speed noise off (the oracles are deterministic)."""
    return replace(robot, control=replace(robot.control, noise=0.0))


def oracle_values(robot: Robot) -> np.ndarray:
    """Rates after 0.5 s of every case (v_x, v_y mm/s, yaw deg/s), one decision of fwd
    and cw from rest, and the end of the V shape (1 s of D+, then 1 s of E+)."""
    dt = robot.solver.dt_s
    refs = np.array([[PATTERNS[p][0] * w, PATTERNS[p][1] * w] for p, w in CASES]).T
    batch = RobotBatch(robot, len(CASES) + 1)
    batch.set_pattern(np.column_stack([refs, [W_NOM, 0.0]]))
    batch.advance(round(0.5 / dt))
    start = batch.state[[L.S_X, L.S_Y, L.S_PSI]].copy()
    batch.advance(round(0.5 / dt))
    batch.set_pattern((0.0, W_NOM), robots=-1)                      # the V shape: E+
    batch.advance(round(1.0 / dt))
    end = batch.state[[L.S_X, L.S_Y, L.S_PSI]]
    rates = (end - start)[:, :-1] / 1.5
    rates[:2] *= 1e3
    rates[2] = np.degrees(rates[2])
    k_fwd, k_cw = CASES.index(("fwd", W_NOM)), CASES.index(("cw", W_NOM))
    values = [rates[0, i] if p == "fwd" else rates[2, i] for i, (p, _) in enumerate(CASES[:8])]
    values += list(rates[:, 8:].T.ravel())                          # D+ and E+
    values += [end[0, k_fwd] * 1e6, math.degrees(end[2, k_cw])]     # one decision
    values += [end[0, -1] * 1e6, end[1, -1] * 1e6, math.degrees(end[2, -1])]
    return np.array(values)


def test_the_fast_setting_keeps_every_oracle_within_one_percent_of_the_spec_setting():
    spec = oracle_values(quiet(Robot()))
    fast = oracle_values(quiet(fast_robot(Robot())))
    assert spec[0] == pytest.approx(0.228, rel=0.01) and spec[4] == pytest.approx(1.469, rel=1e-3)
    assert spec[-3:] == pytest.approx([81, 398, -2.1], rel=0.02)     # the V shape
    assert np.abs(fast / spec - 1.0).max() < 0.01, fast / spec - 1.0


def test_cell_moves_default_to_the_fast_setting_and_the_spec_one_stays_selectable():
    def mover_solver(**motion):
        cfg = from_dict({"scenario": "single", "motion": {"model": "ode", **motion}})
        params = OdeMover(cfg, (1, 1, 1), 0).batch.params
        return params[L.P_DT], params[L.P_TOL]

    assert Robot().solver.dt_s == 1e-5 and Robot().solver.pgs_tolerance == 1e-7
    assert mover_solver() == (FAST_DT_S, FAST_PGS_TOLERANCE)
    assert mover_solver(cell_solver="spec") == (1e-5, 1e-7)
    assert mover_solver(action="hold") == (1e-5, 1e-7)           # held decisions: robot:
    for cell_solver in ("fast", "spec"):     # a step set in robot.solver is used as set
        cfg = from_dict({"motion": {"model": "ode", "cell_solver": cell_solver},
                         "robot": {"solver": {"dt_s": 2.5e-5}}})
        assert cell_robot(cfg).solver == cfg.robot.solver
