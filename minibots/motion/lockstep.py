"""Driver of the physical motion models: many episodes stepped in lockstep.

``play`` runs episodes of every run until each run has played its budget: per decision
one ``begin_decisions`` call (starts, actions), then the motion model advances every moving
robot of every episode check interval by check interval (``check_decisions`` after each),
then ``end_decisions`` (rewards, Q updates, ended episodes). A motion model ("mover") is an
object with

    moving      bool (runs, slots, robots), the robots it advances (written by the kernels)
    x_m, y_m    float (runs, slots, robots), the robots' centres (m)
    psi         float (runs * slots * robots,), the robots' headings (rad)
    start(fresh, x_cm, y_cm, psi_rad)   put the fresh robots at rest at their start poses
    command(chi_rad)                    the headings of this decision
    advance()                           advance the moving robots by one check interval
    decide(world, rules, geo, slots, checks)   (optional) the whole decision with its
                                        checks, instead of advance + check_decisions

``OdeMover`` is the ``ode`` model (one ``RobotBatch`` of all the robots: one batched physics
call per check interval); ``minibots.motion.surrogate`` has the ``surrogate`` one.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numba
import numpy as np

from ..config import Config, decision_seconds
from ..errors import MinibotsError, StartDrawError
from ..kernels.grid import Rules, World
from ..kernels.learning import COUNTER_COLUMNS, START_FAILED
from ..models import ODE, PHYSICAL_MODELS, SURROGATE
from .. import layout as L
from ..physics.batch import RobotBatch
from ..rules import MOVE_CAUSES
from .cell_solver import cell_robot
from ..kernels.motion.cells import aim, check_moves, end_moves, ode_moves
from ..kernels.motion.slots import (MOTION_STAT_COLUMNS, Geometry, Slots, begin_decisions,
                      check_decisions, end_decisions, make_slots)

POSE_ROWS = (L.S_X, L.S_Y, L.S_PSI, L.S_COS_PSI, L.S_SIN_PSI)   # kept by OdeMover.halt
EVAL_SLOTS = 256       # test episodes of a run played at once (enough robots for all cores)
# A fused mover.play call plays about this many robot-decisions (at least 50 decisions):
# each call ends with its threads waiting for the slowest run, so calls are long (about
# 50 ms of surrogate training on 2 cores; 3 % faster than at 100,000) but progress reports
# still several a second.
FUSED_ROBOT_DECISIONS = 400_000


def geometry(config: Config) -> Geometry:
    """The continuous rules' scalars of a config."""
    m = config.motion
    board = float(config.scenario.board_cm)
    random = m.initial_heading == "random"
    (x_lo, x_hi), (y_lo, y_hi) = config.scenario.zone["x"], config.scenario.zone["y"]
    return Geometry(board_lo=-m.board_margin_cm, board_hi=board + m.board_margin_cm,
                    zone_region=m.zone_check == "region", zone_x_lo=float(x_lo),
                    zone_x_hi=float(x_hi), zone_y_lo=float(y_lo), zone_y_hi=float(y_hi),
                    diagonal_cm=board * math.sqrt(2.0),
                    decision_s=float(decision_seconds(config)), check_s=float(m.check_s),
                    random_heading=random,
                    heading_rad=0.0 if random else math.radians(float(m.initial_heading)),
                    cell_moves=m.action == "cell", arrive_cm=float(m.arrive_mm) / 10.0,
                    steer_checks=round(m.steer_s / m.check_s),
                    timeout_checks=round(m.move_timeout_s / m.check_s))


def motion_rules(rules: Rules, config: Config) -> Rules:
    """The grid Rules, with the step limit motion.max_decisions when an action holds a
    heading (a cell move is a grid step: train.max_steps)."""
    if config.motion.action == "cell":
        return rules
    return rules._replace(max_steps=int(config.motion.max_decisions))


def checks_per_decision(config: Config) -> int:
    return round(decision_seconds(config) / config.motion.check_s)


class OdeMover:
    """The ``ode`` model: every robot of every slot in one RobotBatch, steered by the
    rotate-then-translate heading logic of physics.md section 4.3 (cell moves at the
    step and tolerance of motion.cell_solver, ``cell_solver.cell_robot``)."""

    def __init__(self, config: Config, shape: tuple[int, int, int], seed: int):
        robot = cell_robot(config)
        if config.motion.decision_s is not None:
            from dataclasses import replace

            robot = replace(robot, control=replace(robot.control,
                                                   decision_s=config.motion.decision_s))
        self.batch = RobotBatch(robot, int(np.prod(shape)), seed)
        self.batch.set_heading(0.0)
        self.check_steps = round(config.motion.check_s / robot.solver.dt_s)
        self.moving = self.batch.active.reshape(shape)
        self.x_m = self.batch.state[L.S_X].reshape(shape)
        self.y_m = self.batch.state[L.S_Y].reshape(shape)
        self.psi = self.batch.state[L.S_PSI]
        self.no_rec = np.zeros((0, L.R_COUNT, 1))     # ode_moves records nothing

    def start(self, fresh, x_cm, y_cm, psi_rad) -> None:
        mask = fresh.ravel()
        if not mask.any():
            return
        b = self.batch
        b.reset(mask)
        psi = psi_rad.ravel()[mask]
        b.state[L.S_X, mask] = x_cm.ravel()[mask] / 100.0
        b.state[L.S_Y, mask] = y_cm.ravel()[mask] / 100.0
        b.state[L.S_PSI, mask] = psi
        b.state[L.S_COS_PSI, mask] = np.cos(psi)
        b.state[L.S_SIN_PSI, mask] = np.sin(psi)

    def command(self, chi_rad) -> None:
        self.batch.command[L.C_CHI] = chi_rad.ravel()

    def move(self, world: World, rules: Rules, geo: Geometry, slots: Slots) -> None:
        """One joint step of cell moves from rest, fused (cells.ode_moves)."""
        self.halt()
        b = self.batch
        with numba.parallel_chunksize(1):
            ode_moves(world, rules, geo, slots, self.moving, self.x_m, self.y_m, b.params,
                      b.state, b.istate, b.rng, b.command, b.diag, self.check_steps,
                      self.no_rec)

    def halt(self) -> None:
        """Put the moving robots at rest where they stand (a cell move starts from rest:
        the motors stopped when the robot arrived; their spin-down is not modelled)."""
        mask = self.moving.ravel()
        if not mask.any():
            return
        b = self.batch
        kept = np.ix_(POSE_ROWS, np.flatnonzero(mask))
        pose = b.state[kept]
        b.reset(mask)
        b.state[kept] = pose

    def advance(self) -> None:
        self.batch.advance(self.check_steps)

    @property
    def substeps_per_check(self) -> int:
        return self.check_steps


def make_mover(config: Config, model: str, shape: tuple[int, int, int], seed: int):
    """The mover of motion model ``model`` for (runs, slots, robots) robots."""
    if model == ODE:
        return OdeMover(config, shape, seed)
    if model == SURROGATE and config.motion.action == "cell":
        from .move_surrogate import MoveSurrogateMover

        return MoveSurrogateMover(config, shape, seed)
    if model == SURROGATE:
        from .surrogate import SurrogateMover

        return SurrogateMover(config, shape, seed)
    raise MinibotsError(f"motion model {model!r}: expected one of {', '.join(PHYSICAL_MODELS)}")


def play_decision(mover, world: World, rules: Rules, geo: Geometry, slots: Slots,
                  checks: int) -> None:
    """The motion of one decision with its checks, after begin_decisions and the mover's
    start / command: a cell move (``play_moves``), the mover's own decide (surrogate),
    else advance + check_decisions per check interval until no robot moves."""
    if geo.cell_moves:
        play_moves(mover, world, rules, geo, slots)
        return
    if hasattr(mover, "decide"):
        mover.decide(world, rules, geo, slots, checks)
        return
    for k in range(checks):
        mover.advance()
        if check_decisions(world, rules, geo, slots, mover.moving, mover.x_m, mover.y_m,
                           (k + 1) * geo.check_s) == 0:
            return


def play_moves(mover, world: World, rules: Rules, geo: Geometry, slots: Slots,
               watch: Callable[[int], None] | None = None) -> None:
    """One joint step of cell moves (``cells``): the mover's own ``move`` (the surrogate),
    else, from rest, advance + check_moves per check interval, aiming every steer_checks,
    until every robot has arrived, an episode failed or the step timed out;
    ``watch(checks done)`` after every check (calibration)."""
    if watch is None and hasattr(mover, "move"):
        mover.move(world, rules, geo, slots)
        return
    mover.halt()
    for k in range(geo.timeout_checks):
        if k and k % geo.steer_checks == 0:
            aim(slots, mover.moving, mover.x_m, mover.y_m)
            mover.command(slots.chi)
        mover.advance()
        still = check_moves(world, rules, geo, slots, mover.moving, mover.x_m, mover.y_m,
                            (k + 1) * geo.check_s, k + 1 == geo.timeout_checks)
        if watch is not None:
            watch(k + 1)
        if still == 0:
            return


def end_step(q, world: World, rules: Rules, geo: Geometry, rng, slots: Slots, learn: bool,
             counters, stats) -> int:
    """Score the decision just played (cells.end_moves for cell moves, else
    kernels.end_decisions); the number of episodes that ended."""
    if geo.cell_moves:
        return end_moves(q, world, rules, rng, slots, learn, counters, stats)
    return end_decisions(q, world, rules, geo, rng, slots, learn, counters, stats)


def play(q: np.ndarray, rng: np.ndarray, world: World, rules: Rules, geo: Geometry,
         mover, slots: Slots, last_episode: int, learn: bool, counters: np.ndarray,
         stats: np.ndarray, checks: int,
         progress: Callable[[int], None] | None = None, recorder=None) -> None:
    """Play every run's episodes up to index last_episode (the slots' ``started`` counts
    where each run is), learning if ``learn``; ``progress(ended)`` after each decision
    (or, for a mover with a fused ``play``, after each of its calls)."""
    if hasattr(mover, "play") and recorder is None:
        finished = False
        per_call = max(50, FUSED_ROBOT_DECISIONS // slots.x.size)
        while not finished:
            ended, finished = mover.play(q, world, rules, geo, rng, slots, last_episode,
                                         learn, counters, stats, checks, per_call)
            if counters[:, START_FAILED].any():
                raise StartDrawError
            if progress is not None:
                progress(int(ended))
        return
    while True:
        live = begin_decisions(q, world, rules, geo, rng, slots, last_episode, learn,
                               mover.moving, counters)
        if counters[:, START_FAILED].any():
            raise StartDrawError
        if live == 0:
            return
        mover.start(slots.fresh, slots.x, slots.y, slots.psi0)
        mover.command(slots.chi)
        live_before = slots.live.copy()
        if recorder is not None:
            recorder.begin(slots)
        play_decision(mover, world, rules, geo, slots, checks)
        ended = end_step(q, world, rules, geo, rng, slots, learn, counters, stats)
        if recorder is not None:
            recorder.end(slots, live_before)
        if progress is not None:
            progress(int(ended))


class Recorder:
    """Centre paths and rewards of the first ``episodes`` test episodes of every run, one
    point per decision (and the start); what ``minibots plot trajectories --motion`` draws
    and ``minibots plot animate --motion`` replays."""

    def __init__(self, runs: int, robots: int, episodes: int):
        self.episodes = episodes
        self.paths: dict[tuple[int, int], list[np.ndarray]] = {}
        self.rewards: dict[tuple[int, int], list[np.ndarray]] = {}
        self.flags = np.zeros((runs, episodes), np.int64)
        self.robot_flags = np.zeros((runs, episodes, robots), np.int64)
        self.arrival = np.full((runs, episodes, robots), -1, np.int64)

    def _watched(self, slots, mask):
        for r, p in zip(*np.nonzero(mask & (slots.episode < self.episodes))):
            yield int(r), int(p), int(slots.episode[r, p])

    def begin(self, slots) -> None:
        fresh = slots.fresh.any(axis=2)
        for r, p, e in self._watched(slots, fresh):
            self.paths[(r, e)] = [np.stack([slots.x[r, p], slots.y[r, p]])]
            self.rewards[(r, e)] = []

    def end(self, slots, live_before) -> None:
        for r, p, e in self._watched(slots, live_before):
            self.paths[(r, e)].append(np.stack([slots.x[r, p], slots.y[r, p]]))
            self.rewards[(r, e)].append(slots.reward[r, p].copy())
            t = len(self.paths[(r, e)]) - 1
            self.arrival[r, e][slots.arrived[r, p] & (self.arrival[r, e] < 0)] = t
            if not slots.live[r, p]:
                self.flags[r, e] = slots.flags[r, p]
                self.robot_flags[r, e] = slots.fail[r, p]

    def recording(self):
        """The trajectories.Recording of the watched episodes: xs, ys (runs, episodes,
        longest + 1, robots; NaN-padded), rewards (runs, episodes, longest, robots; of each
        decision, 0 when parked), steps, flags, robot_flags, arrival (the decision a robot
        reached its goal in, -1 if not), and in stats their count and successes."""
        from ..kernels.learning import STAT_COLUMNS
        from ..trajectories import NEIGHBOUR_BINS, Recording

        runs, episodes, robots = self.robot_flags.shape
        longest = max((len(v) for v in self.paths.values()), default=1)
        xs = np.full((runs, episodes, longest, robots), np.nan)
        ys = xs.copy()
        rewards = np.zeros((runs, episodes, longest - 1, robots))
        steps = np.zeros((runs, episodes), np.int64)
        for (r, e), points in self.paths.items():
            a = np.stack(points)          # (decisions + 1, 2, robots)
            xs[r, e, :len(a)], ys[r, e, :len(a)] = a[:, 0], a[:, 1]
            steps[r, e] = len(a) - 1
            if steps[r, e]:
                rewards[r, e, :steps[r, e]] = np.stack(self.rewards[(r, e)])
        stats = np.zeros((runs, len(STAT_COLUMNS)))
        stats[:, STAT_COLUMNS.index("episodes")] = episodes
        stats[:, STAT_COLUMNS.index("success")] = (
            (self.flags == 0) & (self.arrival >= 0).all(axis=2)).sum(axis=1)
        return Recording(xs=xs, ys=ys, rewards=rewards, steps=steps, flags=self.flags,
                         robot_flags=self.robot_flags, arrival=self.arrival,
                         neighbour_sum=np.zeros((runs, robots, NEIGHBOUR_BINS)),
                         neighbour_count=np.zeros((runs, robots, NEIGHBOUR_BINS), np.int64),
                         stats=stats)


def stats_rows(stats: np.ndarray) -> list[dict]:
    """Per-run rows as ``train.stats_to_rows`` gives them, plus time_to_goal_s and
    decisions (means over successful episodes; a decision is a joint step under cell
    moves) and the rates of the in-move causes (fractions)."""
    from ..kernels.learning import STAT_COLUMNS
    from ..training.state import stats_to_rows

    rows = stats_to_rows(stats[:, :len(STAT_COLUMNS)])
    col = {name: k for k, name in enumerate(MOTION_STAT_COLUMNS)}
    for row, s in zip(rows, stats):
        w, n = s[col["success"]], s[col["episodes"]]
        row["time_to_goal_s"] = s[col["time_s_sum"]] / w if w else math.nan
        row["decisions"] = s[col["decisions_sum"]] / w if w else math.nan
        for name, _ in MOVE_CAUSES:
            row[f"{name}_rate"] = s[col[name]] / n
    return rows


def evaluate_motion(q: np.ndarray, config: Config, model: str, episodes: int,
                    rng: np.ndarray, noise_seed: int,
                    progress: Callable[[int, int], None] | None = None,
                    recorder: Recorder | None = None, world: World | None = None,
                    rules: Rules | None = None) -> list[dict]:
    """Greedy test of every run's tables on ``episodes`` episodes under a physical motion
    model; ``rng`` (runs, 4) are the runs' test streams (advanced), ``noise_seed`` seeds
    the robots' speed-noise streams. Up to EVAL_SLOTS episodes of every run are played at
    once (results depend on that constant, not on threads). progress(done, total, note)
    after every decision (the note counts them: an episode ends only after many); a
    ``recorder`` keeps the paths of its first episodes (the surrogate then runs unfused,
    with the same results). ``world`` and ``rules`` (motion_rules) are the config's, built
    here unless given."""
    from ..world import build_rules, build_world_for

    world = build_world_for(config) if world is None else world
    rules = motion_rules(build_rules(config), config) if rules is None else rules
    runs, robots = q.shape[0], q.shape[1]
    slots_per_run = max(1, min(episodes, EVAL_SLOTS))
    shape = (runs, slots_per_run, robots)
    slots = make_slots(*shape)
    mover = make_mover(config, model, shape, noise_seed)
    stats = np.zeros((runs, len(MOTION_STAT_COLUMNS)))
    counters = np.zeros((runs, len(COUNTER_COLUMNS)), np.int64)
    done = [0, 0]   # episodes ended, decisions played
    step = "joint step" if config.motion.action == "cell" else "decision"

    def note(ended):
        done[0] += ended
        done[1] += 1
        if progress is not None:
            progress(done[0], runs * episodes, f"{step} {done[1]:,}")
    play(q, rng, world, rules, geometry(config), mover, slots, episodes, False, counters,
         stats, checks_per_decision(config), note, recorder)
    return stats_rows(stats)
