"""``minibots calibrate`` for cell moves: every situation's moves, measured under ode.

Noisy robots of the config's robot: section (integrated as motion.cell_solver says; the
document records the solver used) make every situation of ``move_calibration``
(``samples`` moves each) in one RobotBatch, with the lockstep kernels of ``motion.action:
cell`` (``lockstep.play_moves``) on the empty part of the built-in single scenario's board:
the ``after`` situations make the previous move first (from rest, facing it), the
``first`` ones start at rest from a heading drawn in their sector.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..config import Config, Scenario, builtin_scenarios, to_dict
from ..kernels.grid import ACTION_DX, ACTION_DY
from ..models import ODE
from .cell_solver import cell_robot
from ..move_situations import DEPART, FIELDS, SITUATIONS, TURNS, name
from .move_calibration import FORMAT, VERSION, check_budget

START = (5, 20)        # lattice point of the measured moves' start (empty part of the board)


def _move_config(config: Config) -> Config:
    """The config's robot and motion: section, ode cell moves, on the built-in single
    scenario's board (the measured moves stay far from its zone and goal)."""
    scenario = Scenario(**builtin_scenarios()["single"])
    motion = replace(config.motion, model=ODE, action="cell", initial_heading=0.0)
    return replace(config, scenario=scenario, motion=motion,
                   env=replace(config.env, move_order="simultaneous"))


def setup(samples: int, draw: np.random.Generator):
    """Every slot's set-up, SITUATIONS in order, ``samples`` slots each: whether it measures
    a first move, the measured move (action 0, straight, or 1, diagonal), the move the
    'after' situations make before it, and the start heading (rad).

    A first move starts from a heading uniform in its 45-degree sector. An 'after'
    situation's previous move does too, around its own direction, as a move within an
    episode does; it then ends with the heading logic's residual error. Started exactly
    aligned, it would end facing almost exactly along itself, and a reversal after it
    would begin at exactly 180 degrees, where the heading logic can dither.
    """
    sit = np.repeat(np.arange(len(SITUATIONS)), samples)
    first = np.array([SITUATIONS[k][0] == "first" for k in sit])
    turn = np.array([SITUATIONS[k][1] for k in sit])
    move = np.array([int(SITUATIONS[k][2] == "diagonal") for k in sit])
    before = (move - turn) % TURNS
    sector = draw.uniform(-22.5, 22.5, sit.size)
    history = draw.uniform(-22.5, 22.5, sit.size)
    psi0 = np.radians(np.where(first, 45.0 * (move - turn) + sector, 45.0 * before + history))
    return first, move, before, psi0


def measure(config: Config, samples: int = 32, seed: int = 0,
            progress: Callable[[int, int], None] | None = None) -> dict[str, np.ndarray]:
    """Every situation's samples: FIELDS -> (situations, samples) arrays."""
    from ..kernels.grid import N_ACTIONS
    from ..kernels.learning import COUNTER_COLUMNS
    from ..world import build_rules, build_world_for
    from . import lockstep
    from ..kernels.motion.slots import begin_decisions, make_slots

    check_budget(samples)
    cfg = _move_config(config)
    world, rules = build_world_for(cfg), build_rules(cfg)
    geo = lockstep.geometry(cfg)
    n = len(SITUATIONS) * samples
    shape = (1, n, 1)
    s = make_slots(*shape)
    s.given_start[:] = True
    s.given_actions[:] = True
    s.xi[:], s.yi[:] = START
    mover = lockstep.OdeMover(cfg, shape, seed)
    q = np.zeros((1, 1, world.n_states, 2, N_ACTIONS))
    rng = np.ones((1, 4), np.uint64)
    counters = np.zeros((1, len(COUNTER_COLUMNS)), np.int64)
    stats = np.zeros((1, len(lockstep.MOTION_STAT_COLUMNS)))
    draw = np.random.default_rng(seed)

    first, move, before, psi0 = setup(samples, draw)

    out = {f: np.zeros(n) for f in FIELDS}
    total = 2 * geo.timeout_checks
    state = {"base": 0, "measuring": first.copy()}

    def step(actions, measured):
        """One joint step of every slot that moves, watching the measured ones."""
        s.action[0, :, 0] = actions
        begin_decisions(q, world, rules, geo, rng, s, n, False, mover.moving, counters)
        if state["base"] == 0:
            s.psi0[0, :, 0] = psi0
            mover.start(s.fresh, s.x, s.y, s.psi0)
        mover.command(s.chi)
        x0, y0 = s.x[0, :, 0].copy(), s.y[0, :, 0].copy()
        tx, ty = s.tx[0, :, 0].astype(float), s.ty[0, :, 0].astype(float)
        ux, uy = tx - x0, ty - y0
        length2 = ux * ux + uy * uy
        path0 = s.path_cm[0, :, 0].copy()
        depart = np.full(n, np.nan)
        side = np.zeros(n)
        # the side cells of a diagonal move: left (counter-clockwise) and right of it
        dx, dy = ACTION_DX[actions], ACTION_DY[actions]
        left_x = np.where(dx * dy > 0, s.xi[0, :, 0], s.xi[0, :, 0] + dx)
        left_y = np.where(dx * dy > 0, s.yi[0, :, 0] + dy, s.yi[0, :, 0])
        right_x = np.where(dx * dy > 0, s.xi[0, :, 0] + dx, s.xi[0, :, 0])
        right_y = np.where(dx * dy > 0, s.yi[0, :, 0], s.yi[0, :, 0] + dy)
        diagonal = (actions % 2) == 1

        def watch(k):
            cx, cy = s.x[0, :, 0], s.y[0, :, 0]
            along = ((cx - x0) * ux + (cy - y0) * uy) / length2
            new = np.isnan(depart) & (along >= DEPART)
            depart[new] = k * geo.check_s
            px, py = np.floor(cx + 0.5), np.floor(cy + 0.5)
            unseen = diagonal & (side == 0)
            side[unseen & (px == left_x) & (py == left_y)] = 1
            side[unseen & (px == right_x) & (py == right_y)] = -1
            if progress is not None:
                progress(state["base"] + k, total)

        lockstep.play_moves(mover, world, rules, geo, s, watch)
        cx, cy = s.x[0, :, 0], s.y[0, :, 0]
        m = measured
        out["duration_s"][m] = s.step_s[0, m]
        out["depart_s"][m] = np.where(np.isnan(depart[m]), s.step_s[0, m], depart[m])
        out["path_cm"][m] = s.path_cm[0, m, 0] - path0[m]
        out["progress"][m] = np.minimum(
            1.0, ((cx - x0) * ux + (cy - y0) * uy)[m] / length2[m])
        out["progress"][m & ~mover.moving[0, :, 0] & (s.fail[0, :, 0] == 0)] = 1.0
        out["side"][m] = side[m]
        lockstep.end_step(q, world, rules, geo, rng, s, False, counters, stats)
        state["base"] += geo.timeout_checks

    step(np.where(first, move, before), first)
    s.live[0, first] = False          # the first-move situations are measured
    step(move, ~first)
    if progress is not None:
        progress(total, total)
    return {f: v.reshape(len(SITUATIONS), samples) for f, v in out.items()}


def calibrate(config: Config, samples: int = 32, seed: int = 0,
              progress: Callable[[int, int], None] | None = None) -> dict:
    """The move calibration document: provenance, the motion settings and every sample."""
    data = measure(config, samples, seed, progress)
    m = config.motion
    return {"format": FORMAT, "version": VERSION, "samples": samples, "seed": seed,
            "motion": {"check_s": m.check_s, "steer_s": m.steer_s, "arrive_mm": m.arrive_mm,
                       "move_timeout_s": m.move_timeout_s},
            "robot": to_dict(cell_robot(_move_config(config))),
            "situations": {name(sit): {f: [round(float(v), 6) for v in data[f][k]]
                                       for f in FIELDS}
                           for k, sit in enumerate(SITUATIONS)}}
