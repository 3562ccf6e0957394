"""The physical motion models (physics.md section 8): continuous-pose episodes under ode."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from minibots import seeding
from minibots.config import from_dict
from minibots.errors import ConfigError
from minibots.kernels.grid import COLLISION
from minibots.motion import lockstep
from minibots.kernels.motion.slots import (MOTION_STAT_COLUMNS, begin_decisions, check_decisions,
                                     end_decisions, make_slots)
from minibots.physics import batch as batch_module
from minibots.world import build_rules, build_world_for

pytestmark = pytest.mark.kernel

FAST = {"solver": {"dt_s": 5e-5}}   # physics.md 5.6: +1.2 % speed, fine for rule tests


def line_config(start=(15, 1), heading=90, goal=(15, 11), **motion):
    return from_dict({"scenario": {"name": "line", "goals": [list(goal)],
                                   "starts": [{"x": start[0], "y": start[1]}]},
                      "robot": FAST, "train": {"parallel_episodes": 2},
                      "motion": {"action": "hold",
                                 "model": "ode", "initial_heading": heading, **motion}})


def constant_policy(world, actions):
    """Tables whose greedy action of robot i is actions[i] in every state."""
    q = np.zeros((1, len(actions), world.n_states, 2, 8))
    for i, a in enumerate(actions):
        q[0, i, :, :, a] = 1.0
    return q


@pytest.mark.parametrize("heading", [90, "random"])
def test_straight_to_goal_under_ode(heading):
    """Heading straight up from (15, 1): the robot stops when its nearest lattice point is
    the goal (15, 11), i.e. after 9.5 cm, having travelled about that far."""
    cfg = line_config(heading=heading)
    world = build_world_for(cfg)
    rows = lockstep.evaluate_motion(constant_policy(world, [2]), cfg, "ode", 2,
                                    seeding.states(0, 1, seeding.TEST), 0)
    row = rows[0]
    assert row["success_rate"] == 1.0
    assert row["path_length_cm"] == pytest.approx(9.5, rel=0.03)
    # about 3 mm per 2-s decision (physics.md 5.1), plus the turn from a random heading
    assert 30 <= row["decisions"] <= (34 if heading == 90 else 52)
    assert row["time_to_goal_s"] == pytest.approx(2.0 * row["decisions"], abs=2.0)


def _play_one_decision_at_a_time(cfg, q, slots_per_run=1):
    world = build_world_for(cfg)
    rules = lockstep.motion_rules(build_rules(cfg), cfg)
    geo = lockstep.geometry(cfg)
    shape = (1, slots_per_run, q.shape[1])
    slots = make_slots(*shape)
    mover = lockstep.make_mover(cfg, "ode", shape, 0)
    stats = np.zeros((1, len(MOTION_STAT_COLUMNS)))
    counters = np.zeros((1, 3), np.int64)
    rng = seeding.states(0, 1, seeding.TEST)
    return world, rules, geo, slots, mover, stats, counters, rng


@pytest.mark.fast
def test_collision_inside_a_decision_is_caught():
    """Two robots driven at each other stop within one check interval of touching."""
    cfg = from_dict({"scenario": {"name": "pair", "goals": [[2, 2], [28, 2]],
                                  "starts": [{"x": 9, "y": 25}, {"x": 15, "y": 25}]},
                     "robot": FAST, "motion": {"action": "hold",
                                               "model": "ode", "initial_heading": 0}})
    world = build_world_for(cfg)
    q = constant_policy(world, [0, 4])   # robot 0 heads +x (at robot 1), robot 1 turns to -x
    world, rules, geo, slots, mover, stats, counters, rng = _play_one_decision_at_a_time(cfg, q)
    checks = lockstep.checks_per_decision(cfg)
    for _ in range(40):
        assert begin_decisions(q, world, rules, geo, rng, slots, 1, False, mover.moving,
                               counters) == 1
        mover.start(slots.fresh, slots.x, slots.y, slots.psi0)
        mover.command(slots.chi)
        for k in range(checks):
            mover.advance()
            if check_decisions(world, rules, geo, slots, mover.moving, mover.x_m, mover.y_m,
                               (k + 1) * geo.check_s) == 0:
                break
        stopped_at = k
        if end_decisions(q, world, rules, geo, rng, slots, False, counters, stats):
            break
    assert slots.flags[0, 0] == COLLISION
    d = math.hypot(slots.x[0, 0, 0] - slots.x[0, 0, 1], slots.y[0, 0, 0] - slots.y[0, 0, 1])
    # robot 0 alone closes about 1.5 mm/s: 15 um per 10-ms check, 3 mm per decision
    assert 5.0 - 0.01 < d <= 5.0
    assert stopped_at < checks - 1   # caught inside the decision, not at its end


def test_off_board_and_zone_by_continuous_pose():
    """Heading off the bottom edge from (15, 1) fails off board after about 1 cm."""
    cfg = line_config(start=(15, 1), heading=270)
    world = build_world_for(cfg)
    rows = lockstep.evaluate_motion(constant_policy(world, [6]), cfg, "ode", 1,
                                    seeding.states(0, 1, seeding.TEST), 0)
    assert rows[0]["off_board_rate"] == 1.0 and rows[0]["success_rate"] == 0.0
    cfg = line_config(start=(15, 8), heading=90, goal=(8, 8))
    world = build_world_for(cfg)
    rows = lockstep.evaluate_motion(constant_policy(world, [2]), cfg, "ode", 1,
                                    seeding.states(0, 1, seeding.TEST), 0)
    assert rows[0]["zone_rate"] == 1.0


def _on_one_and_all_threads(monkeypatch, run):
    """run() on one thread with the serial physics kernel, then on all threads with the
    parallel one."""
    results = []
    for threads, parallel_min in ((1, 10 ** 12), (numba.config.NUMBA_NUM_THREADS, 0)):
        monkeypatch.setattr(batch_module, "PARALLEL_MIN_SUBSTEPS", parallel_min)
        saved = numba.get_num_threads()
        numba.set_num_threads(threads)
        try:
            results.append(run())
        finally:
            numba.set_num_threads(saved)
    return results


def test_thread_count_does_not_change_results(monkeypatch):
    """Same seeds, same results with 1 or 2 threads, serial or parallel physics kernel."""
    cfg = from_dict({"scenario": "a", "robot": FAST, "train": {"parallel_episodes": 3},
                     "motion": {"action": "hold", "model": "ode", "max_decisions": 6}})
    world = build_world_for(cfg)
    q = np.random.default_rng(1).normal(size=(2, 4, world.n_states, 2, 8))
    results = _on_one_and_all_threads(monkeypatch, lambda: lockstep.evaluate_motion(
        q, cfg, "ode", 4, seeding.states(3, 2, seeding.TEST), 5))
    a, b = ([[v for v in row.values()] for row in rows] for rows in results)
    np.testing.assert_array_equal(np.array(a, float), np.array(b, float))
    assert results[0][0]["step_limit_rate"] + results[0][0]["collision_rate"] > 0


@pytest.mark.fast
@pytest.mark.parametrize("key, value, message", [
    ("motion.model", "odee", "motion.model = 'odee': expected one of grid, surrogate, ode"),
    ("motion.check_s", 0.003, "motion.check_s = 0.003: expected to divide"),
    ("motion.check_s", 1.5e-5, "expected an integer multiple"),
    ("motion.initial_heading", "north", "motion.initial_heading = 'north'"),
    ("motion.max_decisions", 0, "motion.max_decisions = 0: expected an integer > 0"),
])
def test_bad_motion_keys(key, value, message):
    section, leaf = key.split(".")
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(".", r"\.")):
        from_dict({section: {leaf: value}})


def test_cli_evaluate_under_ode(tmp_path):
    from conftest import CONFIGS, TINY, invoke_cli, sets

    run = tmp_path / "run"
    done = invoke_cli("train", "--config", CONFIGS / "single.yaml", "--out", run, "-q",
                      *sets(TINY))
    assert done.exit_code == 0, done.output
    out = tmp_path / "ode.csv"
    done = invoke_cli("evaluate", "--run", run, "--out", out, "--motion", "ode", "--episodes",
                      "2", "-q", *sets(["robot.solver.dt_s=5e-5",
                                        "motion.action=hold", "motion.max_decisions=3"]))
    assert done.exit_code == 0, done.output
    import csv

    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 1 and rows[0]["motion"] == "ode" and rows[0]["test_episodes"] == "2"
    assert {"time_to_goal_s_mean", "decisions_mean"} <= set(rows[0])
    assert "on ode (held headings): no successful episode" in done.stdout   # tiny budget
    done = invoke_cli("evaluate", "--run", run, "--out", out, "--motion", "surrogate",
                      "--episodes", "3", "--record", "2", "-q", "--overwrite",
                      *sets(["motion.action=hold", "motion.max_decisions=30"]))
    assert done.exit_code == 0, done.output
    with np.load(run / "test_episodes_surrogate.npz") as rec:
        assert rec["xs"].shape[:2] == (2, 2) and str(rec["motion"]) == "surrogate"
        assert (rec["steps"] >= 1).all() and np.isfinite(rec["xs"][:, :, 0]).all()
    png = tmp_path / "paths.png"
    done = invoke_cli("plot", "trajectories", run, "--out", png, "--motion", "surrogate",
                      "--episodes", "2")
    assert done.exit_code == 0 and png.stat().st_size > 10_000, done.output
    for args, message in [
        (["--motion", "rk4"], "error: --motion = 'rk4': expected grid, surrogate or ode"),
        (["--motion", "ode", "--set", "reward.k=3"], "error: --set reward.k: evaluate may "
                                                     "change only robot.*, motion.*"),
        (["--motion", "ode", "--set", "motion.check_s=0.003"], "error: motion.check_s"),
    ]:
        done = invoke_cli("evaluate", "--run", run, "--out", tmp_path / "x.csv",
                          "--episodes", "1", "-q", *args)
        assert done.exit_code == 2 and done.stderr.startswith(message), done.output
        assert len(done.stderr.strip().splitlines()) == 1


# ------------------------------------------------------------------ surrogate

@pytest.fixture(scope="module")
def fast_calibration():
    """A small calibration at the tests' dt (16 robots, 2 steady decisions each)."""
    from minibots.motion import calibrate as cal

    cfg = from_dict({"robot": FAST})
    return cfg, cal.calibrate(cfg, robots=16, decisions=2, seed=0)


def _surrogate_decisions(cfg, doc, chi_of_psi, robots=400, decisions=2):
    """Per-decision (forward mm, lateral mm, rotation deg) of the last of ``decisions``
    surrogate decisions from rest at psi = 0, heading commanded by chi_of_psi(psi0)."""
    from minibots.motion.calibrate import _body_motion
    from minibots.motion.surrogate import SurrogateMover

    shape = (1, robots, 1)
    mover = SurrogateMover(cfg, shape, seed=7, calibration=doc)
    zeros = np.zeros(shape)
    mover.start(np.ones(shape, bool), zeros, zeros, zeros)
    mover.moving[:] = True
    chi = np.full(shape, chi_of_psi(0.0))
    checks = lockstep.checks_per_decision(cfg)
    for _ in range(decisions):
        start = np.stack([mover.x.copy(), mover.y.copy(), mover.psi.copy()])
        mover.command(chi)
        for _ in range(checks):
            mover.advance()
    return _body_motion(start, np.stack([mover.x, mover.y, mover.psi])), mover


@pytest.mark.parametrize("situation, chi, measure", [
    ("translate", 0.0, 0), ("turn_ccw", math.pi / 2, 2), ("turn_cw", -math.pi / 2, 2)])
def test_surrogate_matches_fresh_ode_statistics(fast_calibration, situation, chi, measure):
    """The surrogate's per-decision motion agrees with a fresh ode measurement (another
    noise seed) within the standard errors (3 sigma of the difference, the calibration's
    own sampling error included), and with the calibration it was drawn from."""
    from minibots.motion import calibrate as cal

    cfg, doc = fast_calibration
    got = _surrogate_decisions(cfg, doc, lambda psi: chi)[0][measure]
    fresh = cal.measure(cfg, robots=16, decisions=2, seed=1)[situation][measure]
    calibrated = doc["situations"][situation][cal.MEASURES[measure]]
    se = math.sqrt(got.var(ddof=1) / got.size + fresh.var(ddof=1) / fresh.size
                   + calibrated["std"] ** 2 / doc["situations"][situation]["samples"])
    assert abs(got.mean() - fresh.mean()) < 3 * se + 1e-9
    assert abs(got.mean() - calibrated["mean"]) < 3 * got.std(ddof=1) / math.sqrt(got.size)
    assert got.std(ddof=1) == pytest.approx(fresh.std(ddof=1), rel=0.5, abs=1e-4)


def test_surrogate_turn_stops_in_the_hysteresis_band(fast_calibration):
    """Commanded 20 degrees from psi = 0: the turn stops within heading_lo of chi and the
    robot then translates along it (physics.md 4.3)."""
    cfg, doc = fast_calibration
    motion, mover = _surrogate_decisions(cfg, doc, lambda psi: math.radians(20.0),
                                         robots=50, decisions=3)
    lo, hi = cfg.robot.control.heading_lo_deg, cfg.robot.control.heading_hi_deg
    error = np.degrees(mover.psi) - 20.0
    offset = doc["situations"]["switch_translate"]["rotation_deg"]["mean"] - doc[
        "situations"]["translate"]["rotation_deg"]["mean"]
    assert np.all(np.abs(error) < hi)                # stays in TRANSLATE
    # the turn stops at -lo, then the switch transient's rotation (mean, jitter) is added
    assert error.mean() == pytest.approx(-lo + offset, abs=0.15)
    assert np.all(mover.mode == 0)                   # TRANSLATE
    assert motion[0].mean() > 2.0                    # translating through the third decision


@pytest.mark.fast
def test_straight_to_goal_under_surrogate():
    """The shipped calibration: the same straight run as under ode."""
    cfg = line_config(heading="random")
    cfg = from_dict({**__import__("minibots.config", fromlist=["to_dict"]).to_dict(cfg),
                     "motion": {**__import__("dataclasses").asdict(cfg.motion),
                                "model": "surrogate"}})
    world = build_world_for(cfg)
    rows = lockstep.evaluate_motion(constant_policy(world, [2]), cfg, "surrogate", 4,
                                    seeding.states(0, 1, seeding.TEST), 0)
    row = rows[0]
    assert row["success_rate"] == 1.0
    assert row["path_length_cm"] == pytest.approx(9.5, rel=0.03)
    assert 30 <= row["decisions"] <= 52


def test_cli_calibrate_and_surrogate_checks(tmp_path):
    from conftest import CONFIGS, invoke_cli, sets

    out = tmp_path / "cal.yaml"
    done = invoke_cli("calibrate", "--config", CONFIGS / "physics.yaml", "--out", out, "-q",
                      "--robots", "2", "--decisions", "1",
                      *sets(["robot.solver.dt_s=5e-5", "motion.action=hold"]))
    assert done.exit_code == 0, done.output
    from minibots.motion import calibrate as cal

    doc = cal.load(out)
    assert doc["situations"]["translate"]["samples"] == 2
    assert 2.5 < doc["situations"]["translate"]["forward_mm"]["mean"] < 3.5
    done = invoke_cli("calibrate", "--config", CONFIGS / "physics.yaml", "--out", out, "-q",
                      "--robots", "1", *sets(["motion.action=hold"]))
    assert done.exit_code == 2 and done.stderr == ("error: --robots = 1: expected at least "
                                                   "2 per situation\n")
    # a robot the shipped calibration does not describe
    from minibots.motion.surrogate import SurrogateMover

    cfg = from_dict({"robot": {"mu_a": 0.3}, "motion": {"action": "hold", "model": "surrogate"}})
    with pytest.raises(Exception, match=r"calibrated for robot\.mu_a = 0\.4, the config "
                                        r"has 0\.3: write a calibration"):
        SurrogateMover(cfg, (1, 1, 1), 0)
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: minibots-calibration\nversion: 1\nsituations: {}\n")
    with pytest.raises(Exception, match="incomplete calibration"):
        cal.load(bad)


# ------------------------------------------------------------------ training

def _tiny_motion_config(model, **train):
    return from_dict({"scenario": "single", "robot": FAST,
                      "train": {"episodes": 6, "runs": 2, "parallel_episodes": 3,
                                "epsilon": {"every": 2}, **train},
                      "eval": {"episodes": 2, "curve_points": 1, "curve_episodes": 2},
                      "motion": {"action": "hold", "model": model, "max_decisions": 5}})


@pytest.mark.parametrize("model", ["ode", "surrogate"])
def test_motion_training_is_thread_count_independent(monkeypatch, model):
    """ode: serial or parallel physics kernel; surrogate: the runs' prange on 1 or 2
    threads."""
    from minibots.training import train

    results = _on_one_and_all_threads(monkeypatch, lambda: train(_tiny_motion_config(model)))
    a, b = results
    assert np.abs(a.q).sum() > 0
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.rng, b.rng)
    assert a.test == b.test and a.curve == b.curve
    assert a.robot_steps == b.robot_steps > 0


@pytest.mark.fast
def test_fused_surrogate_play_equals_the_python_loop():
    """The surrogate's fused numba loop draws and decides exactly as lockstep.play's
    Python loop over its start / command / advance."""
    from minibots.motion import surrogate

    cfg = from_dict({"scenario": "a", "train": {"parallel_episodes": 3},
                     "motion": {"action": "hold", "model": "surrogate", "max_decisions": 40}})
    world = build_world_for(cfg)
    q = np.random.default_rng(2).normal(size=(2, 4, world.n_states, 2, 8))

    class Unfused(surrogate.SurrogateMover):
        @property
        def play(self):          # hasattr(mover, "play") is False: the Python loop
            raise AttributeError("play")

    out = []
    for cls in (surrogate.SurrogateMover, Unfused):
        mover_of = lockstep.make_mover
        try:
            lockstep.make_mover = lambda c, m, shape, seed, cls=cls: cls(c, shape, seed)
            out.append(lockstep.evaluate_motion(q, cfg, "surrogate", 5,
                                                seeding.states(1, 2, seeding.TEST), 3))
        finally:
            lockstep.make_mover = mover_of
    assert out[0] == out[1]
    assert any(row["success_rate"] < 1 for row in out[0])


@pytest.mark.fast
def test_surrogate_training_resumes_bit_identically():
    """A checkpoint between waves resumes to the uninterrupted result, bit for bit."""
    import copy

    from minibots.training import train

    cfg = _tiny_motion_config("surrogate", episodes=300, checkpoint_every_s=1e-9)
    cfg = from_dict({**__import__("minibots.config", fromlist=["to_dict"]).to_dict(cfg),
                     "motion": {"action": "hold", "model": "surrogate", "max_decisions": 60}})
    saved = []
    whole = train(cfg, checkpoint=lambda r: saved.append(copy.deepcopy(r)))
    assert len(saved) >= 2 and 0 < saved[0].episodes_done < 300
    resumed = train(cfg, resume=copy.deepcopy(saved[0]))
    np.testing.assert_array_equal(whole.q, resumed.q)
    np.testing.assert_array_equal(whole.rng, resumed.rng)
    assert whole.test == resumed.test and whole.curve == resumed.curve
    assert np.abs(whole.q).sum() > 0


def _target_policy(world, runs, seed, code):
    """Tables steering every robot towards its nearest cell of ``code`` (own goal, zone,
    another robot's goal) in every distance class and gradient; noise breaks ties."""
    n, size = world.cell.shape[0], world.size
    q = np.random.default_rng(seed).normal(scale=0.1, size=(runs, n, size * size, 9, 2, 8))
    for i in range(n):
        cells = np.argwhere(world.cell[i] == code)
        for x in range(size):
            for y in range(size):
                tx, ty = cells[np.argmin(np.hypot(*(cells - (x, y)).T))]
                a = round(math.degrees(math.atan2(ty - y, tx - x)) / 45.0) % 8
                q[:, i, x * size + y, :, :, a] += 1.0
    return q.reshape(runs, n, world.n_states, 2, 8)


@pytest.mark.parametrize("policy, scenario", [("up-right", "a"), ("own_goal", "a"),
                                              ("zone", "a"), ("other_goal", "b")])
def test_surrogate_check_skipping_changes_no_event(policy, scenario):
    """Advancing several check intervals at once where no check can fire gives the
    events, times and paths of checking after every interval (max_horizon 1)."""
    from minibots.motion import surrogate

    cfg = from_dict({"scenario": scenario,
                     "motion": {"action": "hold", "model": "surrogate", "max_decisions": 150}})
    world = build_world_for(cfg)
    if policy == "up-right":   # robots meet, leave the board, park
        q = np.random.default_rng(4).normal(size=(2, 4, world.n_states, 2, 8))
        q[:, :, :, :, 1] += 0.8
    else:                      # arrivals, zone and other-goal failures
        from minibots.kernels import grid

        q = _target_policy(world, 2, 4, getattr(grid, policy.upper()))
    out, recorded = [], []
    for dense in (False, True):
        mover_of = lockstep.make_mover

        def make(c, m, shape, seed, dense=dense):
            mover = surrogate.SurrogateMover(c, shape, seed)
            if dense:
                mover.max_horizon = 1
            return mover
        recorder = lockstep.Recorder(2, world.cell.shape[0], 12)
        try:
            lockstep.make_mover = make
            out.append(lockstep.evaluate_motion(q, cfg, "surrogate", 12,
                                                seeding.states(5, 2, seeding.TEST), 6,
                                                recorder=recorder))
        finally:
            lockstep.make_mover = mover_of
        recorded.append(recorder)
    for sparse_row, dense_row in zip(*out):
        for key, value in sparse_row.items():
            assert value == pytest.approx(dense_row[key], rel=1e-9, nan_ok=True), key
    sparse, dense = recorded     # where every robot was after every decision (cm)
    assert sparse.paths.keys() == dense.paths.keys()
    for key, path in sparse.paths.items():
        np.testing.assert_allclose(np.array(path), np.array(dense.paths[key]), rtol=0,
                                   atol=1e-9)
    for key, rewards in sparse.rewards.items():   # scored with the last check's distances
        np.testing.assert_allclose(np.array(rewards), np.array(dense.rewards[key]), rtol=0,
                                   atol=1e-9)
    np.testing.assert_array_equal(sparse.arrival, dense.arrival)
    np.testing.assert_array_equal(sparse.robot_flags, dense.robot_flags)
    if policy == "up-right":
        assert sum(r["collision_rate"] + r["off_board_rate"] for r in out[0]) > 0
        assert sum(r["success_rate"] + r["truncation_rate"] for r in out[0]) > 0
    else:
        event = {"own_goal": "success_rate", "zone": "zone_rate",
                 "other_goal": "other_goal_rate"}[policy]
        assert sum(r[event] for r in out[0]) > 0


@pytest.mark.fast
def test_surrogate_draws_every_rate_set_a_decision_uses():
    """draw_rates predicts the situations each robot can be in during a decision: after
    every decision of random policies the rates hold no set it left undrawn (a set drawn
    later, by advance_body's fallback, would show as one), and the prediction does skip
    sets (translation while a long turn lasts, the turns while driving straight)."""
    from minibots.kernels.motion import surrogate_kinematics as kin
    from minibots.motion import surrogate

    cfg = from_dict({"scenario": "f", "motion": {"action": "hold",
                                                 "model": "surrogate", "max_decisions": 80}})
    world = build_world_for(cfg)
    q = np.random.default_rng(3).normal(size=(2, world.cell.shape[0], world.n_states, 2, 8))
    seen = {"decisions": 0, "skipped": np.zeros(3, np.int64)}

    class Checked(surrogate.SurrogateMover):
        @property
        def play(self):          # the Python loop, so decide() is called per decision
            raise AttributeError("play")

        def decide(self, world, rules, geo, slots, checks):
            predicted = self.rates.copy()
            kin.draw_decision(self.params, self.rng.copy(), self.active, predicted,
                                    self.chi, self.psi, self.mode, self.lo, self.hi,
                                    self.reverse, self.decision_s)
            moving = self.active.copy()
            super().decide(world, rules, geo, slots, checks)
            undrawn = np.isnan(predicted[moving, :kin.SPEED_BOUND:3])
            np.testing.assert_array_equal(
                np.isnan(self.rates[moving, :kin.SPEED_BOUND:3]), undrawn)
            seen["decisions"] += int(moving.sum())
            seen["skipped"] += undrawn.sum(axis=0)

    mover_of = lockstep.make_mover
    try:
        lockstep.make_mover = lambda c, m, shape, seed: Checked(c, shape, seed)
        lockstep.evaluate_motion(q, cfg, "surrogate", 16, seeding.states(2, 2, seeding.TEST),
                                 8)
    finally:
        lockstep.make_mover = mover_of
    assert seen["decisions"] > 1000
    assert np.all(seen["skipped"] > 0.05 * seen["decisions"]), seen


@pytest.mark.parametrize("actions", [[0, 4], [4, 0]])
def test_held_decision_reward_is_the_method_s_shaped_reward(actions):
    """Two robots 8 cm apart driving towards (gradient -1: weight 1.5) or away from each
    other: each decision's reward is -(b k (1 - d / D) + c) of the centres' distance d
    after it (D the board's diagonal), computed here from the poses as method.md writes it."""
    from minibots.envs.motion_game import MotionGame

    scenario = {"name": "pair", "board_cm": 30, "zone": {"x": [28, 29], "y": [28, 29]},
                "goals": [[2, 2], [28, 2]], "starts": [{"x": 11, "y": 15}, {"x": 19, "y": 15}]}
    cfg = from_dict({"scenario": scenario, "reward": {"k": 2.0, "c": 0.5},
                     "motion": {"action": "hold", "model": "surrogate", "initial_heading": 0}})
    game = MotionGame(cfg)
    game.reset(np.random.default_rng(1), starts=[[11, 15], [19, 15]])
    d_before = 8.0
    for _ in range(2):
        result = game.step(np.array(actions))
        (x0, y0), (x1, y1) = game.positions()
        d = math.hypot(x1 - x0, y1 - y0)
        b = 1.5 if d < d_before else 1.0
        expected = -(b * 2.0 * (1.0 - d / (30.0 * math.sqrt(2.0))) + 0.5)
        assert result.reward == pytest.approx([expected, expected], rel=1e-12)
        d_before = d
