"""ode cell-move throughput (``minibots bench --ode-robots N``): the spec's solver against
``motion.cell_solver: fast``, measured side by side in one process."""

from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np

from ..config import Config, from_dict
from ..models import ODE

# (label, motion.cell_solver, robot.solver overrides): the spec's setting, the default, and
# the step the ode evaluations set before the fast setting (dt 2.5e-5 s, tolerance 1e-7).
SETTINGS = (("spec (dt 1e-5 s, tol 1e-7)", "spec", {}),
            ("fast (dt 1/60 ms, tol 1e-3)", "fast", {}),
            ("dt 2.5e-5 s, tol 1e-7", "spec", {"dt_s": 2.5e-5}))


def move_config(cell_solver: str, solver: dict) -> Config:
    """The single scenario under ode cell moves with a cell solver and robot.solver keys."""
    return from_dict({"scenario": "single", "robot": {"solver": solver},
                      "motion": {"model": ODE, "action": "cell", "cell_solver": cell_solver}})


def one_move(cfg: Config, n: int, seed: int = 0) -> tuple[float, float, float]:
    """n lone robots (one slot each) make one cell move from rest (random heading, the 8
    actions in turn) in one fused joint step: (simulated robot-s, wall s, PGS sweeps per
    step)."""
    from ..kernels.motion.slots import MOTION_STAT_COLUMNS, begin_decisions, make_slots
    from .. import layout as L
    from ..kernels.learning import COUNTER_COLUMNS
    from ..world import build_rules, build_world_for, table_shape
    from . import lockstep

    world, rules, geo = build_world_for(cfg), build_rules(cfg), lockstep.geometry(cfg)
    shape = (1, n, 1)
    s = make_slots(*shape)
    s.given_start[:] = True
    s.given_actions[:] = True
    s.xi[:], s.yi[:] = 5, 20
    s.action[0, :, 0] = np.arange(n) % 8
    mover = lockstep.OdeMover(cfg, shape, seed)
    q = np.zeros(table_shape(cfg, 1))
    counters = np.zeros((1, len(COUNTER_COLUMNS)), np.int64)
    begin_decisions(q, world, rules, geo, np.array([[1, 2, 3, 4]], np.uint64), s, n, False,
                    mover.moving, counters)
    mover.start(s.fresh, s.x, s.y, s.psi0)
    mover.command(s.chi)
    tic = time.perf_counter()
    lockstep.play_moves(mover, world, rules, geo, s)
    wall = time.perf_counter() - tic
    lockstep.end_step(q, world, rules, geo, np.ones((1, 4), np.uint64), s, False, counters,
                      np.zeros((1, len(MOTION_STAT_COLUMNS))))
    diag = mover.batch.diag
    steps = float(diag[L.D_STEPS].sum())
    return steps * mover.batch.dt, wall, float(diag[L.D_SWEEPS].sum()) / steps


def run_ode_moves_bench(robots: int, seed: int = 0, rounds: int = 3) -> Iterator[str]:
    """Yield one line per setting of SETTINGS: simulated robot-seconds per wall second,
    best of ``rounds`` runs taken in turn (A B C A B C ...) and their spread, and the ratio
    of each best to the spec's; compile time excluded."""
    configs = [move_config(cell, solver) for _, cell, solver in SETTINGS]
    for cfg in configs:
        one_move(cfg, 2, seed)     # compile, or load the cached kernels
    rates: list[list[float]] = [[] for _ in SETTINGS]
    done = [(0.0, 0.0)] * len(SETTINGS)
    for _ in range(rounds):
        for k, cfg in enumerate(configs):
            robot_s, wall, sweeps = one_move(cfg, robots, seed)
            rates[k].append(robot_s / wall)
            done[k] = (robot_s, sweeps)
    spec_best = max(rates[0])
    yield (f"  ode cell moves: {robots} lone robots, one move each from rest, best of "
           f"{rounds} runs taken in turn (spread: worst/best)")
    for (label, _, _), rate, (robot_s, sweeps) in zip(SETTINGS, rates, done):
        best = max(rate)
        yield (f"    {label:<28}: {best:7,.0f} simulated robot-s per wall s (spread "
               f"{min(rate) / best:.2f}; {robot_s:,.0f} robot-s, {sweeps:.2f} PGS "
               f"sweeps/step), {best / spec_best:.2f}x the spec's")
