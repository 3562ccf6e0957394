"""Cell moves (physics.md section 9): one action drives the robot to the neighbouring
lattice point under closed-loop control, under ode and the surrogate."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from minibots import seeding
from minibots.config import from_dict, to_dict
from minibots.envs.game import Game
from minibots.envs.motion_game import MotionGame
from minibots.errors import ConfigError
from minibots.motion import lockstep
from minibots import move_situations as ms
from minibots.motion import move_calibration as mc
from minibots.physics import batch as batch_module
from minibots.rules import COLLISION, COLLISION_IN_MOVE, STALLED, STEP_LIMIT, ZONE_IN_MOVE
from minibots.trajectories import record_runs
from minibots.world import build_rules, build_world_for

pytestmark = pytest.mark.kernel

QUIET = {"control": {"noise": 0.0}, "solver": {"dt_s": 2.5e-5}}   # within 0.5 % of the speeds
V_MM_S = 1.469   # section 5.1: forward speed at 1050 rad/s (mm/s)
SPIN_UP_S = 0.025


def cell_config(scenario="single", robot=QUIET, model="ode", heading=0, **motion):
    return from_dict({"scenario": scenario, "robot": robot,
                      "motion": {"model": model, "action": "cell", "initial_heading": heading,
                                 **motion}})


def one_step(cfg, starts, actions, seed=0):
    """A MotionGame episode from lattice starts, one joint step of the given actions."""
    game = MotionGame(cfg)
    game.reset(np.random.default_rng(seed), starts=starts)
    return game, game.step(np.array(actions))


# physics.md 9's prototype measurements of moves after a turn from rest (noise on): 45
# degrees then diagonal 20.0-20.7 s, 90 then straight 24.8-25.0 s
PROTOTYPE_S = {(1, 0): 20.35, (2, 0): 24.9}


@pytest.mark.parametrize("action, heading", [(0, 0), (1, 45), (1, 0), (2, 0)])
def test_a_lone_robot_arrives_in_the_time_the_speed_oracles_give(action, heading):
    """From rest facing the move: the segment less arrive_mm at the forward speed of
    section 5.1 (plus the spin-up); after a turn, the prototype's times. The robot stops
    within arrive_mm of the target."""
    cfg = cell_config(heading=heading)
    game, result = one_step(cfg, [[10, 10]], [action])
    s = game.slots
    length_mm = 10.0 * math.hypot(s.tx[0, 0, 0] - 10, s.ty[0, 0, 0] - 10)
    assert length_mm == pytest.approx(10.0 * (math.sqrt(2.0) if action % 2 else 1.0))
    if action * 45 == heading:
        assert s.step_s[0, 0] == pytest.approx(SPIN_UP_S + (length_mm - 0.2) / V_MM_S,
                                               rel=0.02)
    else:
        assert s.step_s[0, 0] == pytest.approx(PROTOTYPE_S[action, heading], rel=0.06)
    miss_mm = 10.0 * math.hypot(s.x[0, 0, 0] - s.tx[0, 0, 0], s.y[0, 0, 0] - s.ty[0, 0, 0])
    assert miss_mm <= 0.2
    assert s.fail[0, 0, 0] == 0 and not result.terminated[0]
    assert 10.0 * s.path_cm[0, 0, 0] == pytest.approx(length_mm - 0.2, rel=0.1)
    # the step is the grid's: the reward of a move of that length (per_cm step cost)
    rules = build_rules(cfg)
    assert result.reward[0] == pytest.approx(-rules.c * length_mm / 10.0)
    # the state is that of the target lattice point
    assert game.info(0)["position"] == (s.tx[0, 0, 0], s.ty[0, 0, 0])


def test_a_move_past_its_timeout_stalls():
    """A 90-degree turn and a move need about 23 s: a 10 s timeout stops it, cause
    stalled, -L, the episode over."""
    cfg = cell_config(move_timeout_s=10.0)
    game, result = one_step(cfg, [[10, 10]], [2])
    assert game.slots.fail[0, 0, 0] == STALLED
    assert game.slots.step_s[0, 0] == pytest.approx(10.0)
    assert result.terminated[0] and result.reward[0] == -1000.0


CROSSING = {"name": "crossing", "board_cm": 30, "zone": {"x": [28, 29], "y": [28, 29]},
            "goals": [[2, 2], [28, 2]], "starts": [{"x": 10, "y": 15}, {"x": 11, "y": 10}]}


@pytest.mark.parametrize("model", ["ode", "surrogate"])
def test_robots_crossing_in_a_step_collide_in_the_move_although_the_grid_allows_it(model):
    """Robot 1 at (11, 10) drives straight up into (11, 11) while robot 0 at (10, 15),
    facing up too, first turns 45 degrees before it leaves for (9, 16), away from robot 1:
    on the grid the step ends with them 5.4 cm apart (5.1 at its start), but robot 1 comes
    within a body diameter of robot 0 while robot 0 is still turning."""
    starts, actions = [[10, 15], [11, 10]], [3, 2]
    grid = Game(from_dict({"scenario": CROSSING}))
    grid.reset(np.random.default_rng(0), starts=starts)
    assert not grid.step(np.array(actions)).terminated.any()
    robot = QUIET if model == "ode" else {}
    cfg = cell_config(CROSSING, robot=robot, model=model, heading=90)
    game, result = one_step(cfg, starts, actions)
    fail = game.slots.fail[0, 0]
    assert list(fail & COLLISION_IN_MOVE) == [COLLISION_IN_MOVE] * 2
    assert not (fail & COLLISION).any()
    assert result.terminated.all() and list(result.reward) == [-1000.0, -1000.0]


PAPER_ZONE = {"x": [12, 18], "y": [12, 18]}
# Two moves ending with the diagonal (11, 12) -> (12, 11) past the zone's corner (12, 12),
# a move the grid allows: after a move east the robot's centre passes the midpoint on the
# corner's side, after a move south on the other (the shipped calibration: 128 of 128
# samples each way).
CORNER_HISTORIES = {"east": ([10, 12], 0, 0), "south": ([11, 13], 270, 6)}


def corner_scenario(start):
    return {"name": "corner", "board_cm": 30, "zone": PAPER_ZONE, "goals": [[2, 2]],
            "starts": [{"x": start[0], "y": start[1]}]}


@pytest.mark.parametrize("model", ["ode", "surrogate"])
@pytest.mark.parametrize("zone_check", ["region", "nearest_point"])
@pytest.mark.parametrize("history", ["east", "south"])
def test_the_diagonal_past_the_zone_corner(model, zone_check, history):
    """Under the region rule the move arrives whatever side of the midpoint the centre
    takes; under nearest_point it fails zone_in_move exactly when the centre passes on the
    corner's side (after the move east), the same under ode and the surrogate."""
    start, heading, first = CORNER_HISTORIES[history]
    grid = Game(from_dict({"scenario": corner_scenario(start)}))
    grid.reset(np.random.default_rng(0), starts=[start])
    assert not any(grid.step(np.array([a])).terminated.any() for a in (first, 7))
    cfg = cell_config(corner_scenario(start), robot=QUIET if model == "ode" else {},
                      model=model, heading=heading, zone_check=zone_check)
    game, result = one_step(cfg, [start], [first])
    assert game.slots.fail[0, 0, 0] == 0 and not result.terminated[0]
    result = game.step(np.array([7]))
    fails = zone_check == "nearest_point" and history == "east"
    assert int(game.slots.fail[0, 0, 0]) == (ZONE_IN_MOVE if fails else 0)
    assert bool(result.terminated[0]) == fails
    if not fails:
        assert game.info(0)["position"] == (12, 11)


def _around_the_zone(x0=12, x1=18):
    """Every lattice move between two points outside the paper's zone that starts next to
    it: (start, action)."""
    from minibots.rules import ACTION_DX, ACTION_DY

    def outside(x, y):
        return not (x0 <= x <= x1 and y0 <= y <= y1) and 0 <= x <= 30 and 0 <= y <= 30
    y0, y1 = x0, x1
    ring = [(x, y) for x in range(x0 - 1, x1 + 2) for y in range(y0 - 1, y1 + 2)
            if outside(x, y)]
    return [((x, y), a) for x, y in ring for a in range(8)
            if outside(x + ACTION_DX[a], y + ACTION_DY[a])]


@pytest.mark.parametrize("zone_check, touching", [("region", 0), ("nearest_point", 8)])
def test_the_surrogate_s_path_meets_the_zone_only_under_nearest_point(zone_check, touching):
    """Over every move between two points outside the zone that starts next to it, and
    either side of a diagonal: under the region rule no drawn path enters the zone; under
    nearest_point the 8 diagonals past a corner do, on their corner's side only."""
    from minibots.kernels.motion.move_surrogate import zone_entry

    cfg = cell_config(corner_scenario([11, 12]), robot={}, model="surrogate",
                      zone_check=zone_check)
    world, geo = build_world_for(cfg), lockstep.geometry(cfg)
    moves = _around_the_zone()
    hits = [(start, a) for start, a in moves
            if zone_entry(world, geo, 0, start[0], start[1], a, 1.0) < math.inf
            or zone_entry(world, geo, 0, start[0], start[1], a, -1.0) < math.inf]
    assert len(moves) == 176 and len(hits) == touching
    for (x, y), a in hits:
        sides = [zone_entry(world, geo, 0, x, y, a, side) < math.inf for side in (1.0, -1.0)]
        assert sorted(sides) == [False, True]


def test_the_surrogate_s_pair_test_rules_out_no_pair_that_meets_mid_move():
    """move_slot skips the contact solve of a pair whose segments' boxes are more than a
    body apart (_apart). Random pairs of drawn moves near each other, one or both moving:
    every pair a fine time sampling (the obvious twin) finds within a body of each other
    is neither ruled out nor missed by the closed-form solve, and a pair ruled out keeps
    apart at every sample."""
    from minibots.kernels.motion.move_surrogate import _apart, _pair_contact

    rng = np.random.default_rng(7)
    d2, t_end, met, ruled_out = 25.0, 60.0, 0, 0
    for _ in range(3000):
        sx, sy = rng.integers(0, 10, 2).astype(float), rng.integers(0, 10, 2).astype(float)
        ux, uy = rng.integers(-1, 2, 2).astype(float), rng.integers(-1, 2, 2).astype(float)
        moves = np.array([True, rng.random() < 0.7])
        dur = rng.uniform(7.0, 56.0, 2)
        dep = dur * rng.uniform(0.0, 0.5, 2)
        prog = np.where(rng.random(2) < 0.9, 1.0, rng.uniform(0.2, 1.0, 2))
        t = np.linspace(0.0, t_end, 6001)
        xy = []
        for i in range(2):
            phase = np.clip((t - dep[i]) / (dur[i] - dep[i]), 0.0, 1.0) * prog[i] * moves[i]
            xy.append((sx[i] + ux[i] * phase, sy[i] + uy[i] * phase))
        closest = ((xy[0][0] - xy[1][0]) ** 2 + (xy[0][1] - xy[1][1]) ** 2).min()
        apart = _apart(sx, sy, ux, uy, prog, moves, 0, 1, d2)
        contact = _pair_contact(sx, sy, ux, uy, dep, dur, prog, moves, 0, 1, d2, t_end)
        if closest < d2 - 1e-3:
            met += 1
            assert not apart and contact < math.inf
        if apart:
            ruled_out += 1
            assert closest > d2
    assert met > 300 and ruled_out > 300


def _in_paper_zone(x, y):
    return 12 <= x <= 18 and 12 <= y <= 18


def test_noisy_ode_moves_past_the_zone_corners_never_fail_in_the_zone():
    """The default robot (noise on), under the region rule: the 8 diagonals past the
    zone's corners (one side point in the zone), each after a straight move from either
    side, all arrive: the centre keeps 7 mm from the zone's rectangle."""
    from minibots.rules import ACTION_DX, ACTION_DY

    cases = [((x, y), a) for (x, y), a in _around_the_zone() if a % 2
             and _in_paper_zone(x + ACTION_DX[a], y) != _in_paper_zone(x, y + ACTION_DY[a])]
    assert len(cases) == 8
    for k, ((x, y), a) in enumerate(cases):
        for b in ((a - 1) % 8, (a + 1) % 8):      # the straight moves that end at (x, y)
            start = [int(x - ACTION_DX[b]), int(y - ACTION_DY[b])]
            cfg = cell_config(corner_scenario(start), robot=NOISY, heading=45 * b)
            game, _ = one_step(cfg, [start], [b], seed=k)
            assert game.slots.fail[0, 0, 0] == 0
            game.step(np.array([a]))
            assert game.slots.fail[0, 0, 0] == 0, ((x, y), a, b)
            assert game.info(0)["position"] == (x + ACTION_DX[a], y + ACTION_DY[a])


def goal_seeking_policy(world, runs, seed=0):
    """Tables whose greedy action takes each robot to the lattice point nearest its goal
    (a tiny random part breaks ties): typical moves, few reversals."""
    from minibots.rules import ACTION_DX, ACTION_DY

    point = np.arange(world.n_states) // world.state_stride
    x, y = point // world.size, point % world.size
    robots = world.cell.shape[0]
    q = np.random.default_rng(seed).normal(scale=1e-6,
                                           size=(runs, robots, world.n_states, 2, 8))
    for i in range(robots):
        for a in range(8):
            q[:, i, :, :, a] -= np.hypot(x + ACTION_DX[a] - world.goal_x[i],
                                         y + ACTION_DY[a] - world.goal_y[i])[None, :, None]
    return q


def test_ode_cell_moves_visit_the_grid_episode_lattice_points():
    """Noise off, the grid episode drawn from the same test stream: every joint step ends
    on the grid episode's lattice points, with its failures, until a failure only motion
    sees stops it (a failing step's robots stop where they are)."""
    cfg = from_dict({"scenario": "a", "train": {"max_steps": 8},
                     "robot": {"control": {"noise": 0.0}, "solver": {"dt_s": 5e-5}},
                     "motion": {"model": "ode", "action": "cell", "initial_heading": 0}})
    world, rules = build_world_for(cfg), build_rules(cfg)
    runs, robots = 3, world.cell.shape[0]
    q = goal_seeking_policy(world, runs)
    rng = seeding.states(11, runs, seeding.TEST)
    grid = record_runs(q, rng.copy(), world, rules, 1, 1)
    rec = lockstep.Recorder(runs, robots, 1)
    lockstep.evaluate_motion(q, cfg, "ode", 1, rng.copy(), 0, recorder=rec)
    ode = rec.recording()
    compared = 0
    for r in range(runs):
        steps, flags = int(ode.steps[r, 0]), int(ode.flags[r, 0])
        motion_only = flags & (COLLISION_IN_MOVE | ZONE_IN_MOVE | STALLED)
        if not motion_only:
            assert steps == grid.steps[r, 0] and flags == grid.flags[r, 0]
        whole = steps if (flags & ~STEP_LIMIT) == 0 else steps - 1   # steps that ended
        points = np.floor(np.stack([ode.xs[r, 0, :whole + 1],
                                    ode.ys[r, 0, :whole + 1]]) + 0.5)
        expected = np.stack([grid.xs[r, 0, :whole + 1], grid.ys[r, 0, :whole + 1]])
        assert (points == expected).all()
        compared += whole
    assert compared >= 12


def test_the_fused_ode_step_equals_the_check_by_check_loop(monkeypatch):
    """OdeMover.move (cells.ode_moves, one call per joint step, slots in parallel) gives
    the results of lockstep.play_moves' Python loop of advance and check_moves calls."""
    cfg = from_dict({"scenario": "a", "train": {"max_steps": 3},
                     "robot": {"solver": {"dt_s": 1e-4}},
                     "motion": {"model": "ode", "action": "cell"}})
    q = goal_seeking_policy(build_world_for(cfg), 2)
    out = []
    for fused in (True, False):
        if not fused:   # (serial physics calls: a parallel launch per check is slow)
            monkeypatch.delattr(lockstep.OdeMover, "move")
            monkeypatch.setattr(batch_module, "PARALLEL_MIN_SUBSTEPS", 2**62)
        rec = lockstep.Recorder(2, q.shape[1], 3)
        rows = lockstep.evaluate_motion(q, cfg, "ode", 3, seeding.states(4, 2, seeding.TEST),
                                        7, recorder=rec)
        out.append((rows, vars(rec.recording())))
    assert out[0][0] == out[1][0]
    for key, value in out[0][1].items():
        np.testing.assert_array_equal(value, out[1][1][key], err_msg=key)


def _calibration(config, duration, progress=1.0, side=0.0):
    """A move calibration whose every sample has the given duration (s) and path 1 cm."""
    doc = {"format": mc.FORMAT, "version": mc.VERSION, "samples": 1, "seed": 0,
           "motion": {"check_s": config.motion.check_s, "steer_s": config.motion.steer_s,
                      "arrive_mm": config.motion.arrive_mm,
                      "move_timeout_s": config.motion.move_timeout_s},
           "robot": to_dict(config.robot), "situations": {}}
    for k, sit in enumerate(ms.SITUATIONS):
        d = duration(k, sit) if callable(duration) else duration
        doc["situations"][ms.name(sit)] = {"duration_s": [d], "depart_s": [d / 2],
                                           "path_cm": [1.0], "progress": [progress],
                                           "side": [side]}
    return doc


def test_surrogate_moves_take_their_situation_s_calibrated_time(monkeypatch):
    """The first move's situation is its start heading's sector, a later move's the turn
    from the last move; each takes its situation's drawn duration."""
    from minibots.motion import move_surrogate

    cfg = cell_config(model="surrogate", robot={}, heading=90)
    doc = _calibration(cfg, lambda k, sit: 10.0 + k)
    monkeypatch.setattr(move_surrogate, "_load", lambda path: doc)
    game = MotionGame(cfg)
    game.reset(np.random.default_rng(0), starts=[[10, 10]])
    times = []
    for action in (0, 1, 5):      # from heading 90 to 0: the first move, turn 2 (clockwise)
        game.step(np.array([action]))
        times.append(game.slots.step_s[0, 0])
    assert times == [10.0 + ms.situation_index(True, 6, False),
                     10.0 + ms.situation_index(False, 1, True),
                     10.0 + ms.situation_index(False, 4, True)]
    assert game.positions()[0].tolist() == [11.0, 10.0]    # +x, +x+y, -x-y
    assert game.slots.path_cm[0, 0, 0] == pytest.approx(3.0)


def test_a_surrogate_sample_that_did_not_arrive_stalls(monkeypatch):
    from minibots.motion import move_surrogate

    cfg = cell_config(model="surrogate", robot={})
    monkeypatch.setattr(move_surrogate, "_load",
                        lambda path: _calibration(cfg, 60.0, progress=0.3))
    game, result = one_step(cfg, [[10, 10]], [0])
    assert game.slots.fail[0, 0, 0] == STALLED and result.terminated[0]
    assert game.positions()[0] == pytest.approx([10.3, 10.0])


@pytest.mark.parametrize("key, value, message", [
    ("motion.steer_s", 0.015, "motion.steer_s = 0.015: expected an integer multiple"),
    ("motion.move_timeout_s", 0.005, "motion.move_timeout_s = 0.005: expected an integer"),
    ("env.move_order", "sequential", "cell moves (motion.action: cell) move every robot"),
])
def test_bad_cell_move_settings(key, value, message):
    section, leaf = key.split(".")
    data = {"motion": {"model": "ode"}}
    data.setdefault(section, {})[leaf] = value
    with pytest.raises(ConfigError, match=re.escape(message)):
        from_dict(data)


def test_calibration_moves_start_within_their_sector_and_after_a_realistic_previous_move():
    """A first move starts within 22.5 degrees of the heading its situation names; an
    'after' situation's previous move starts within 22.5 degrees of its own direction,
    drawn, not exactly along it (an exact one made reversals dither: docs/motion.md)."""
    from minibots.motion.calibrate_moves import setup

    samples = 64
    first, move, before, psi0 = setup(samples, np.random.default_rng(0))
    assert first.size == len(ms.SITUATIONS) * samples
    for k, (phase, turn, length) in enumerate(ms.SITUATIONS):
        rows = slice(k * samples, (k + 1) * samples)
        assert (first[rows] == (phase == "first")).all()
        assert (move[rows] == int(length == "diagonal")).all()
        assert (before[rows] == (move[rows] - turn) % ms.TURNS).all()
        centre = 45.0 * ((move[rows] - turn) % ms.TURNS if phase == "first" else before[rows])
        offset = (np.degrees(psi0[rows]) - centre + 180.0) % 360.0 - 180.0
        assert np.abs(offset).max() <= 22.5 and offset.std() > 5.0


def test_the_shipped_move_calibration_loads_and_fits_the_default_robot():
    from minibots.motion.move_surrogate import MoveSurrogateMover

    mover = MoveSurrogateMover(cell_config(model="surrogate", robot={}), (1, 1, 1), 0)
    durations = mover.table[0]
    straight = durations[ms.situation_index(False, 0, False)]
    # Most moves after an aligned one first turn off the previous move's residual heading
    # error; the fastest ones translate at once, at the oracle's speed (6.67 s for 9.8 mm).
    assert straight.min() == pytest.approx((10.0 - 0.2) / V_MM_S, rel=0.03)
    assert (durations[ms.situation_index(False, 2, False)].mean()
            > durations[ms.situation_index(False, 1, False)].mean() > straight.mean())


def test_cli_calibrate_cell_moves_and_evaluate_under_them(tmp_path):
    """`minibots calibrate` measures cell moves by default; a surrogate evaluation with
    that calibration reports the in-move failures; the robots' numbers are plausible."""
    from conftest import CONFIGS, TINY, invoke_cli, sets

    cal = tmp_path / "moves.yaml"
    fast = ["robot.solver.dt_s=1e-4", "motion.move_timeout_s=20"]
    done = invoke_cli("calibrate", "--config", CONFIGS / "physics.yaml", "--out", cal, "-q",
                      "--samples", "2", *sets(fast))
    assert done.exit_code == 0, done.output
    doc = mc.load(cal)
    assert doc["motion"]["move_timeout_s"] == 20.0 and doc["samples"] == 2
    aligned = doc["situations"]["after_turn0_straight"]
    assert aligned["progress"] == [1.0, 1.0]
    # the oracle's 6.7 s of translation, plus a few seconds of turning off the previous
    # move's residual heading error (the shipped 128 samples: 6.8-15.8 s)
    assert all(6.5 <= d <= 17.0 for d in aligned["duration_s"]), aligned["duration_s"]
    assert "after_turn0_straight" in done.stdout and f"wrote {cal}" in done.stdout
    run = tmp_path / "run"
    done = invoke_cli("train", "--config", CONFIGS / "single.yaml", "--out", run, "-q",
                      *sets(TINY))
    assert done.exit_code == 0, done.output
    out = tmp_path / "sur.csv"
    done = invoke_cli("evaluate", "--run", run, "--out", out, "--motion", "surrogate",
                      "--episodes", "20", *sets(fast + [f"motion.calibration={cal}"]))
    assert done.exit_code == 0, done.output
    assert "testing: 40/40 episodes (100 %)" in done.stderr   # progress counts joint steps
    assert "joint step " in done.stderr
    assert "single on surrogate (cell moves): no successful episode" in done.stdout
    assert "failed in the move: collision in move" in done.stdout
    import csv

    row = next(csv.DictReader(out.open()))
    assert row["motion_action"] == "cell"
    assert {"collision_in_move_rate_mean", "zone_in_move_rate_mean", "stalled_rate_mean"} \
        <= set(row)
    # a calibration made for other move settings is refused
    done = invoke_cli("evaluate", "--run", run, "--out", tmp_path / "x.csv", "--motion",
                      "surrogate", "--episodes", "2", "-q",
                      *sets(["robot.solver.dt_s=1e-4", f"motion.calibration={cal}"]))
    assert done.exit_code == 2
    assert "calibrated with motion.move_timeout_s = 20.0, the config has 60.0" in done.stderr


@pytest.mark.parametrize("model", ["surrogate", "ode"])
def test_a_move_off_the_board_fails_off_board_as_on_the_grid(model):
    """A diagonal from the board's edge outwards: the grid's off_board, seen in the move."""
    from minibots.rules import OFF_BOARD

    robot = QUIET if model == "ode" else {}
    game, result = one_step(cell_config(robot=robot, model=model, heading=135), [[0, 5]], [3])
    assert game.slots.fail[0, 0, 0] == OFF_BOARD and result.terminated[0]
    assert game.positions()[0][0] < -0.1      # it got past the margin, not all the way


# The agreement test's situations (the calibration's 'after' ones, set up as
# calibrate_moves does): a lone robot at rest on (5, 20) of the single board, facing within
# 22.5 degrees of its previous move `before`, makes that move, then the measured move
# `action`, after a turn of 45 (action - before) degrees. Measured (AGREEMENT_MOVES = 100
# each, dt 2.5e-5 s; mean duration of the moves that arrived +- its standard error, s; all
# 600 moves arrived):
#   situation                 ode               surrogate         shipped calibration (128)
#   aligned straight (0, 0)   10.090 +- 0.135   10.005 +- 0.122   10.015 +- 0.121
#   45 then diagonal (0, 1)   20.661 +- 0.210   20.461 +- 0.177   20.745 +- 0.168
#   90 then straight (6, 0)   25.042 +- 0.208   25.178 +- 0.225   25.371 +- 0.192
# |ode - surrogate| against the bound: 0.085 <= 0.875, 0.200 <= 1.288, 0.136 <= 1.446; the
# arrival rates 1.000 = 1.000 (bound 0.064). ode: 136 s of CPU for the 300 moves (33, 48
# and 55 s), the surrogate well under a second per situation; the test 2 min 17 s wall on a
# loaded 2-core machine, once compiled. Durations scaled by 1.2 would move the surrogate's
# means by 2.0, 4.1 and 5.0 s, far outside the bounds; a stall rate of about 7 % or more
# fails the arrival check.
AGREEMENT = {"aligned straight": (0, 0), "45 then diagonal": (0, 1),
             "90 then straight": (6, 0)}
AGREEMENT_MOVES = 100       # per situation and model
AGREEMENT_SEED = 2718       # the calibration used 0 (its noise streams, its headings)
NOISY = {"solver": {"dt_s": 2.5e-5}}   # the default robot (noise on), the calibration's dt


def measured_moves(model, before, action, moves, seed):
    """Durations (s) and arrivals of `moves` measured moves, each robot in its own episode
    (MotionGame.reset draws each episode's noise or surrogate seed from `seed`'s stream)."""
    from minibots.motion.calibrate_moves import START

    draw = np.random.default_rng(seed)
    duration_s, arrived = np.empty(moves), np.empty(moves, bool)
    for k in range(moves):
        heading = 45 * before + draw.uniform(-22.5, 22.5)
        game = MotionGame(cell_config(robot=NOISY, model=model, heading=float(heading)))
        game.reset(draw, starts=[list(START)])
        game.step(np.array([before]))
        assert game.slots.fail[0, 0, 0] == 0
        game.step(np.array([action]))
        duration_s[k] = game.slots.step_s[0, 0]
        arrived[k] = game.slots.fail[0, 0, 0] == 0
    return duration_s, arrived


def mean_se(values):
    return values.mean(), values.std(ddof=1) / math.sqrt(values.size)


def rate_se(arrived):
    """Binomial standard error of an arrival rate, at the add-one estimate (k + 1) / (n + 2):
    not 0 when every move arrived (32 calibration samples that all arrived do not show a
    rate of exactly 1)."""
    p = (arrived.sum() + 1) / (arrived.size + 2)
    return math.sqrt(p * (1.0 - p) / arrived.size)


@pytest.mark.slow
@pytest.mark.parametrize("situation", list(AGREEMENT))
def test_the_move_surrogate_agrees_with_ode_on_duration_and_arrival(situation):
    """AGREEMENT_MOVES ode moves of a situation, their noise independent of the shipped
    calibration's (other seeds), and as many surrogate moves agree in the mean duration of
    the moves that arrived and in the arrival rate, within 4 combined standard errors (the
    numbers above AGREEMENT). The surrogate resamples the calibration's 128 ode moves, so
    its mean is off the true one by their standard error as well as by its own: the bound
    adds the calibration's standard error to the two (no absolute slack: both models end a
    move at a check instant)."""
    from minibots.motion.move_surrogate import default_calibration

    before, action = AGREEMENT[situation]
    situation_key = ms.name(("after", (action - before) % ms.TURNS, ms.LENGTHS[action % 2]))
    cal = mc.load(default_calibration())["situations"][situation_key]
    cal_arrived = np.array(cal["progress"]) >= 1.0
    _, cal_se = mean_se(np.array(cal["duration_s"])[cal_arrived])
    ode_s, ode_ok = measured_moves("ode", before, action, AGREEMENT_MOVES, AGREEMENT_SEED)
    sur_s, sur_ok = measured_moves("surrogate", before, action, AGREEMENT_MOVES,
                                   AGREEMENT_SEED)
    (ode_mean, ode_se), (sur_mean, sur_se) = mean_se(ode_s[ode_ok]), mean_se(sur_s[sur_ok])
    bound_s = 4.0 * math.sqrt(ode_se**2 + sur_se**2 + cal_se**2)
    assert abs(ode_mean - sur_mean) <= bound_s, (ode_mean, ode_se, sur_mean, sur_se, cal_se)
    bound = 4.0 * math.sqrt(rate_se(ode_ok)**2 + rate_se(sur_ok)**2 + rate_se(cal_arrived)**2)
    assert abs(ode_ok.mean() - sur_ok.mean()) <= bound, (ode_ok.mean(), sur_ok.mean())


def _arriving_surrogate(monkeypatch, base: dict):
    """``base`` under the cell-move surrogate with a fixed start heading and a calibration
    whose every move arrives in 1 s, tests played one episode at a time: a cell move is
    then a lattice step (until two robots meet mid-move)."""
    from minibots.motion import move_surrogate

    cfg = from_dict({**base, "motion": {"model": "surrogate", "action": "cell",
                                        "initial_heading": 0}})
    doc = _calibration(cfg, 1.0)
    monkeypatch.setattr(move_surrogate, "_load", lambda path: doc)
    monkeypatch.setattr(lockstep, "EVAL_SLOTS", 1)
    return cfg


@pytest.mark.parametrize("algorithm", ["single", "double"])
def test_training_under_cell_moves_learns_the_grid_s_tables_when_every_move_arrives(
        monkeypatch, algorithm):
    """The motion models' Q update against the grid's: under the surrogate with a
    calibration whose every move arrives (1 s, no stalls) and a fixed start heading, a
    cell move is a lattice step, so training scenario a (one episode at a time per run)
    draws and learns exactly what the grid trainer does, table for table, and tests the
    same. It holds while no two robots meet mid-move: run 0 of a 1903-episode training
    parts from the grid in episode 1649, where two straight moves between points 5.1 cm
    apart pass 5.0 cm apart halfway (collision_in_move, as the robot would)."""
    from minibots.training import train

    base = {"scenario": "a", "algorithm": algorithm, "eval": {"episodes": 10},
            "train": {"episodes": 300, "runs": 2, "parallel_episodes": 1, "seed": 3}}
    grid = train(from_dict(base))
    cfg = _arriving_surrogate(monkeypatch, base)
    moved = train(cfg)
    assert np.count_nonzero(grid.q) > 1000
    np.testing.assert_array_equal(moved.q, grid.q)
    np.testing.assert_array_equal(moved.counters, grid.counters)
    # and its final test, played one episode at a time, is the grid's test: every rate,
    # path and metric reading
    for mine, theirs in zip(moved.test, grid.test):
        assert {k: mine[k] for k in theirs} == pytest.approx(theirs, nan_ok=True, rel=0,
                                                             abs=0)


def test_a_test_under_cell_moves_that_all_arrive_tallies_what_the_grid_s_test_does(
        monkeypatch):
    """The motion models' test statistics against the grid's: a partly trained policy of
    scenario a tested on the same episodes (one at a time), every cell move arriving and
    none meeting another robot on the way, gives the grid's rows exactly, the metric
    readings (robots at their goal, joint steps, every robot's moves) included."""
    from minibots.training import train
    from minibots.training.grid import evaluate_tables
    from minibots.world import build_rules, build_world_for

    base = {"scenario": "a", "eval": {"episodes": 10, "curve_points": 0},
            "train": {"episodes": 20000, "runs": 2, "seed": 3, "epsilon": {"every": 40}}}
    grid = train(from_dict(base))
    cfg = _arriving_surrogate(monkeypatch, base)
    rng = seeding.states(9, 2, seeding.TEST)
    want = evaluate_tables(grid.q, build_world_for(cfg), build_rules(cfg), 200, rng.copy())
    got = lockstep.evaluate_motion(grid.q, cfg, "surrogate", 200, rng.copy(), 0)
    for mine, theirs in zip(got, want):
        assert 0 < theirs["success_rate"] < theirs["robot_success_rate"] < 1
        assert mine["collision_in_move_rate"] == 0
        del theirs["path_length_cm"]   # the calibration's every move is 1 cm long
        assert {k: mine[k] for k in theirs} == pytest.approx(theirs, nan_ok=True, rel=0,
                                                             abs=0)


@pytest.mark.parametrize("algorithm", ["single", "double"])
def test_fused_cell_move_training_is_the_python_loop_s(monkeypatch, algorithm):
    """move_play (one kernel call for many joint steps, the runs in parallel) trains and
    tests exactly as lockstep.play's Python loop of begin_decisions, surrogate_moves and
    end_moves: scenario d under the shipped calibration, failures in the move included."""
    from minibots.motion.move_surrogate import MoveSurrogateMover
    from minibots.training import train

    cfg = from_dict({"scenario": "d", "algorithm": algorithm,
                     "eval": {"episodes": 40, "curve_points": 2, "curve_episodes": 20},
                     "train": {"episodes": 600, "runs": 2, "seed": 5},
                     "motion": {"model": "surrogate", "action": "cell"}})
    fused = train(cfg)
    monkeypatch.delattr(MoveSurrogateMover, "play")
    loop = train(cfg)
    np.testing.assert_array_equal(fused.q, loop.q)
    np.testing.assert_array_equal(fused.counters, loop.counters)
    np.testing.assert_array_equal(fused.rng, loop.rng)
    assert fused.test == loop.test and fused.curve == loop.curve
    assert sum(row["collision_in_move_rate"] + row["stalled_rate"] + row["zone_rate"]
               + row["off_board_rate"] for row in loop.test) > 0


def test_moves_in_lockstep_all_take_the_same_time(tmp_path):
    """physics_transfer.synchronous_calibration: a valid move calibration in which every
    move departs at once and takes one duration without stalling or passing a side cell,
    whatever its turn, so the robots of a joint step move in lockstep."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "experiments"))
    from physics_transfer import synchronous_calibration

    path = synchronous_calibration(tmp_path / "lockstep.yaml")
    doc = mc.load(path)
    rows = list(doc["situations"].values())
    (duration,) = {d for row in rows for d in row["duration_s"]}
    assert len(rows) == len(ms.SITUATIONS) and 5.0 < duration < 60.0
    assert all(set(row["depart_s"]) == {0.0} and set(row["progress"]) == {1.0}
               and set(row["side"]) == {0.0} for row in rows)
    cfg = cell_config(model="surrogate", robot={}, heading=90, calibration=str(path))
    game = MotionGame(cfg)
    game.reset(np.random.default_rng(0), starts=[[10, 10]])
    times = []
    for action in (0, 1, 5, 5):     # a first move, a turn, a reversal, straight on
        game.step(np.array([action]))
        times.append(game.slots.step_s[0, 0])
    assert times == [duration] * 4
