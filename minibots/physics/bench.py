"""Integration throughput of the physics kernels (``minibots bench --physics-robots N``).

The workload is what training with the ``ode`` motion model will do: robots under the
heading logic of section 4.3, each steering from psi = 0 to one of the eight headings
(so most of them turn, some translate), speed noise on, at the configured dt. Reported:
robot-substeps per second (one robot advanced by one integration step) for N robots on
all cores and for one turning robot on one thread, robot-seconds simulated per second,
and the speed-up over the plain-Python twin (``reference.py``). One more all-core line
shows what a looser PGS tolerance would buy (and how little it moves the robots).
"""

from __future__ import annotations

import time
from dataclasses import replace
from collections.abc import Iterator

import numpy as np

from ..errors import MinibotsError
from .. import layout as L
from . import reference
from .batch import RobotBatch
from .params import Robot

RELAXED_TOLERANCE = 1e-4


def _heading_batch(robot: Robot, n: int, seed: int = 0) -> RobotBatch:
    batch = RobotBatch(robot, n, seed=seed)
    chi = np.radians(45.0 * (np.arange(n) % 8))
    batch.set_heading(chi)
    return batch


def _rate(batch: RobotBatch, steps: int) -> tuple[float, float]:
    """(robot-substeps/s, seconds) of one advance of every robot by ``steps``."""
    tic = time.perf_counter()
    batch.advance(steps)
    seconds = time.perf_counter() - tic
    return batch.n * steps / seconds, seconds


def run_physics_bench(robot: Robot | None = None, robots: int = 1000, seconds: float = 0.2,
                      single_seconds: float = 1.0, twin_steps: int = 1000) -> Iterator[str]:
    """Yield report lines: all cores, one robot on one thread, the Python twin."""
    import numba

    robot = robot or Robot()
    if robots < 1 or seconds <= 0:
        raise MinibotsError(f"--physics-robots {robots}: expected a positive robot count")
    dt = robot.solver.dt_s
    steps = max(1, round(seconds / dt))
    threads = numba.get_num_threads()
    yield (f"physics: {robots} robots under heading control (8 headings from psi = 0), "
           f"dt {dt:g} s, noise {robot.control.noise:g} ({robot.control.noise_hold}), "
           f"{'phase-locked' if robot.control.phase_lock else 'free phase'}, {threads} threads")
    tic = time.perf_counter()
    _heading_batch(robot, 1).advance(1)
    yield f"  kernels ready in {time.perf_counter() - tic:.1f} s"
    batch = _heading_batch(robot, robots)
    batch.advance(round(0.05 / dt))      # past the spin-up
    rate, wall = _rate(batch, steps)
    sweeps = batch.diag[L.D_SWEEPS].sum() / batch.diag[L.D_STEPS].sum()
    yield (f"  all cores : {rate / 1e6:7.1f} M robot-substeps/s, {rate * dt:8.1f} robot-s/s "
           f"({robots} robots x {steps * dt:g} s in {wall:.1f} s; {sweeps:.2f} PGS sweeps/step)")
    relaxed = replace(robot, solver=replace(robot.solver, pgs_tolerance=RELAXED_TOLERANCE))
    fast = _heading_batch(relaxed, robots)
    fast.advance(round(0.05 / dt))
    rate_r, wall_r = _rate(fast, steps)
    moved = float(np.abs(fast.state[[L.S_X, L.S_Y]] - batch.state[[L.S_X, L.S_Y]]).max())
    yield (f"  all cores, robot.solver.pgs_tolerance={RELAXED_TOLERANCE:g} (not the spec's "
           f"1e-7): {rate_r / 1e6:.1f} M robot-substeps/s; positions differ by at most "
           f"{moved * 1e9:.1f} nm")
    numba.set_num_threads(1)
    try:
        one = _heading_batch(robot, 3)   # robot 2 turns towards 90 degrees the whole time
        one.active[:2] = False
        one.advance(round(0.05 / dt))
        single_steps = max(1, round(single_seconds / dt))
        rate1, wall1 = _rate(one, single_steps)
        rate1 /= 3                       # two of the three robots were inactive
    finally:
        numba.set_num_threads(threads)
    yield (f"  one thread: {rate1 / 1e6:7.1f} M robot-substeps/s, {rate1 * dt:8.1f} robot-s/s "
           f"(1 robot turning to 90 deg, {single_steps * dt:g} s in {wall1:.2f} s)")
    if twin_steps:
        twin = _heading_batch(robot, 3)      # robot 2 turns towards 90 degrees
        twin.advance(round(0.05 / dt))
        state = reference.robot_dict(twin.state, twin.istate, 2)
        params = reference.params_dict(twin.params)
        rng, command = twin.rng[2].copy(), twin.command[:, 2].copy()
        tic = time.perf_counter()
        for _ in range(twin_steps):
            reference.step(state, params, command, rng)
        twin_rate = twin_steps / (time.perf_counter() - tic)
        yield (f"  python twin: {twin_rate / 1e3:5.1f} k substeps/s; one numba thread is "
               f"{rate1 / twin_rate:,.0f}x faster, all cores {rate / twin_rate:,.0f}x")
    decision = robot.control.decision_s
    yield (f"  one {decision:g}-s decision of 1000 robots: about "
           f"{1000 * decision / dt / rate:.1f} s on all cores")
