"""The robot's physics against shared/spec/physics.md section 5 (the reference integration's
numbers), its own symmetries, the reduced 1-DOF oracles, and the plain-Python twin."""

from __future__ import annotations

import math
from dataclasses import replace

import numba
import numpy as np
import pytest

from minibots.config import load_config
from minibots.errors import ConfigError
from minibots import layout as L
from minibots.physics import oracles, reference
from minibots.physics.batch import PATTERNS, RobotBatch
from minibots.physics.params import Robot, pack

pytestmark = [pytest.mark.kernel, pytest.mark.fast]

W_NOM = 1050.0
STEPS_2S = 200_000          # one decision at dt = 1e-5
SETTLE = 50_000             # rates are averaged after 0.5 s (section 5)


def robot(noise=0.0, **changes) -> Robot:
    """The spec's robot, noise off unless asked; changes: top-level keys or control_*/solver_*."""
    base = Robot()
    control = {k[8:]: v for k, v in changes.items() if k.startswith("control_")}
    solver = {k[7:]: v for k, v in changes.items() if k.startswith("solver_")}
    top = {k: v for k, v in changes.items() if not k.startswith(("control_", "solver_"))}
    return replace(base, **top, control=replace(base.control, noise=noise, **control),
                   solver=replace(base.solver, **solver))


def rates(bot: Robot, refs: list[tuple[float, float]], seconds: float = 2.0,
          settle_s: float = 0.5, theta_e: list[float] | None = None) -> dict:
    """Run one robot per (ref_D, ref_E) from rest; mean rates after settle_s (mm/s, deg/s)."""
    batch = RobotBatch(bot, len(refs))
    batch.set_pattern(np.array(refs, float).T)
    if theta_e is not None:
        batch.state[L.S_TH_E] = theta_e
    total, settle = round(seconds / bot.solver.dt_s), round(settle_s / bot.solver.dt_s)
    batch.advance(settle)
    start = batch.state[[L.S_X, L.S_Y, L.S_PSI]].copy()
    batch.advance(total - settle)
    end = batch.state[[L.S_X, L.S_Y, L.S_PSI]]
    span = (total - settle) * bot.solver.dt_s
    return {"vx": (end[0] - start[0]) / span * 1e3, "vy": (end[1] - start[1]) / span * 1e3,
            "yaw": np.degrees(end[2] - start[2]) / span,
            "dx_um": end[0] * 1e6, "dy_um": end[1] * 1e6, "dpsi_deg": np.degrees(end[2]),
            "unloaded": batch.diag[L.D_UNLOADED] / batch.diag[L.D_STEPS],
            "capped": batch.diag[L.D_SWEEP_CAP] / batch.diag[L.D_STEPS]}


def refs_of(pattern: str, omega: float = W_NOM) -> tuple[float, float]:
    s_d, s_e = PATTERNS[pattern]
    return s_d * omega, s_e * omega


# One batch for every deterministic pattern check (about a second once compiled).
CASES = ([(p, w) for w in (900.0, 1000.0, 1050.0, 1100.0) for p in ("fwd", "cw")]
         + [(p, W_NOM) for p in ("back", "ccw", "D+", "E+", "D-", "E-")]
         + [("D+", 950.0), ("fwd", 0.0), ("fwd", 600.0), ("fwd", 800.0), ("cw", 600.0)])


@pytest.fixture(scope="module")
def table():
    out = rates(robot(), [refs_of(p, w) for p, w in CASES])
    return {case: {k: float(v[i]) for k, v in out.items()} for i, case in enumerate(CASES)}


def close(value, expected, rel=0.02):
    return abs(value - expected) <= rel * abs(expected)


# ------------------------------------------------------------------ section 5.1

SPEED_TABLE = [  # omega, fwd v_x (mm/s), CW yaw rate (deg/s), step per cycle (um)
    (900.0, 0.228, -0.667, 1.6), (1000.0, 0.988, -3.572, 6.2),
    (1050.0, 1.469, -5.479, 8.8), (1100.0, 1.985, -7.543, 11.3)]


@pytest.mark.parametrize("omega, vx, yaw, step_um", SPEED_TABLE)
def test_translation_speed_and_yaw_rate_match_the_spec(table, omega, vx, yaw, step_um):
    fwd, cw = table[("fwd", omega)], table[("cw", omega)]
    assert close(fwd["vx"], vx), fwd["vx"]
    assert close(cw["yaw"], yaw), cw["yaw"]
    assert abs(fwd["vx"] * 1e3 / (omega / (2 * math.pi)) - step_um) < 0.06
    # no cross-motion, no leg unloading in the symmetric patterns
    assert abs(fwd["vy"]) < 1e-6 and abs(fwd["yaw"]) < 1e-5
    assert abs(cw["vx"]) < 1e-6 and abs(cw["vy"]) < 1e-6
    assert fwd["unloaded"] == 0 and cw["unloaded"] == 0


@pytest.mark.parametrize("omega", [900.0, 1000.0, 1050.0, 1100.0])
def test_reduced_one_dof_oracles_within_two_percent(table, omega):
    bot = robot()
    assert close(table[("fwd", omega)]["vx"], oracles.translation_speed_mm_s(bot, omega))
    assert close(table[("cw", omega)]["yaw"], -oracles.rotation_rate_deg_s(bot, omega))


def test_oracle_formulas_by_hand():
    """Section 2.9's critical and hop speeds from the parameters."""
    bot = robot()
    m, r, g, mass, mu = bot.eccentric_mass_kg, bot.eccentricity_m, 9.81, bot.mass_kg, 0.4
    omega_c = math.sqrt(mu * mass * g / (2 * m * r * math.sqrt(1 + mu * mu)))
    assert round(omega_c, -1) == 700
    assert round(math.sqrt(mass * g / (2 * m * r))) == 1149
    # below the critical speed the reduced model does not move at all
    assert oracles.translation_speed_mm_s(bot, 650.0, seconds=0.6, settle_s=0.1) == 0.0


def test_one_decision_from_rest(table):
    assert close(table[("fwd", W_NOM)]["dx_um"], 2933, rel=0.005)
    assert close(table[("cw", W_NOM)]["dpsi_deg"], -10.94, rel=0.005)


def test_reversal_symmetries_are_exact(table):
    fwd, back = table[("fwd", W_NOM)], table[("back", W_NOM)]
    cw, ccw = table[("cw", W_NOM)], table[("ccw", W_NOM)]
    assert back["vx"] == pytest.approx(-fwd["vx"], rel=1e-5)
    assert ccw["yaw"] == pytest.approx(-cw["yaw"], rel=1e-9)


@pytest.mark.parametrize("single, mirror", [("D+", "E-"), ("E+", "D-")])
def test_mirror_of_a_single_motor(table, single, mirror):
    """Reflecting y -> -y maps motor D onto E with the speed reversed: (x, y, psi) ->
    (x, -y, -psi)."""
    a, b = table[(single, W_NOM)], table[(mirror, W_NOM)]
    assert b["vx"] == pytest.approx(a["vx"], rel=1e-3)
    assert b["vy"] == pytest.approx(-a["vy"], rel=1e-3)
    assert b["yaw"] == pytest.approx(-a["yaw"], rel=1e-3)
    assert b["unloaded"] == pytest.approx(a["unloaded"], abs=2e-3)


SIGNS = [  # section 4.2: motion signs of every primitive (x, y, psi)
    ("fwd", (+1, 0, 0)), ("back", (-1, 0, 0)), ("cw", (0, 0, -1)), ("ccw", (0, 0, +1)),
    ("D+", (+1, +1, None)), ("E+", (-1, +1, None)), ("D-", (-1, -1, None)),
    ("E-", (+1, -1, None))]


@pytest.mark.parametrize("pattern, signs", SIGNS, ids=[s[0] for s in SIGNS])
def test_motion_signs_table(table, pattern, signs):
    got = table[(pattern, W_NOM)]
    for key, sign, tiny in zip(("vx", "vy", "yaw"), signs, (1e-6, 1e-6, 1e-5)):
        if sign is None:
            continue
        if sign == 0:
            assert abs(got[key]) < tiny, (key, got[key])
        else:
            assert np.sign(got[key]) == sign and abs(got[key]) > 0.05, (key, got[key])


@pytest.mark.parametrize("pattern, v, yaw, unloaded", [
    ("D+", (0.393, 0.237), -1.18, 0.13), ("E+", (-0.311, 0.152), -0.92, 0.16)])
def test_single_motor_modes(table, pattern, v, yaw, unloaded):
    got = table[(pattern, W_NOM)]
    assert close(got["vx"], v[0]) and close(got["vy"], v[1]) and close(got["yaw"], yaw)
    assert abs(got["unloaded"] - unloaded) < 0.01
    slow = table[("D+", 950.0)]
    assert 0.05 < math.hypot(slow["vx"], slow["vy"]) < 0.15   # "only about 0.1 mm/s"


def test_zero_and_subcritical_speeds_do_not_move(table):
    assert table[("fwd", 0.0)]["dx_um"] == 0.0 and table[("fwd", 0.0)]["dpsi_deg"] == 0.0
    assert table[("fwd", 600.0)]["dx_um"] == 0.0
    assert abs(table[("cw", 600.0)]["dpsi_deg"]) < 1e-6
    assert abs(table[("fwd", 800.0)]["vx"]) < 0.005            # negligible below ~850


def test_translation_speed_against_mu():
    for mu, speed in ((0.3, 2.28), (0.5, 0.92)):
        got = rates(robot(mu_a=mu, mu_b=mu, mu_c=mu), [refs_of("fwd")])["vx"][0]
        assert close(got, speed), (mu, got)


def test_v_shaped_sideways_step():
    bot = robot()
    batch = RobotBatch(bot, 1)
    batch.set_pattern(refs_of("D+"))
    batch.advance(STEPS_2S // 2)
    batch.set_pattern(refs_of("E+"))
    batch.advance(STEPS_2S // 2)
    x, y, psi = batch.state[[L.S_X, L.S_Y, L.S_PSI], 0]
    assert abs(x * 1e6 - 81) < 3 and close(y * 1e6, 398) and abs(math.degrees(psi) + 2.1) < 0.1


# ------------------------------------------------------------------ section 5.3, dt

def test_phase_sensitivity_in_free_phase():
    """Section 5.3: free phase from a fixed initial offset Delta = theta_E(0)."""
    offsets = [math.radians(a) for a in (90.0, 180.0, 270.0)]
    offsets = [math.remainder(a, 2 * math.pi) for a in offsets]
    got = rates(robot(control_phase_lock=False), [refs_of("fwd")] * 3 + [refs_of("cw")] * 3,
                theta_e=offsets * 2)
    fwd = [(1.553, 4.36), (1.384, 0.21), (1.556, -4.38)]
    cw = [(-4.64, 0.54), (-3.06, 0.08), (-4.81, -0.26)]
    for i, (vx, yaw) in enumerate(fwd):
        assert close(got["vx"][i], vx) and abs(got["yaw"][i] - yaw) < 0.05
    for i, (yaw, vx) in enumerate(cw):
        assert close(got["yaw"][3 + i], yaw) and abs(got["vx"][3 + i] - vx) < 0.02


def test_halving_dt_changes_speeds_by_less_than_half_a_percent(table):
    fine = rates(robot(solver_dt_s=5e-6), [refs_of("fwd"), refs_of("cw")])
    assert abs(fine["vx"][0] / table[("fwd", W_NOM)]["vx"] - 1) < 0.005
    assert abs(fine["yaw"][1] / table[("cw", W_NOM)]["yaw"] - 1) < 0.005


@pytest.mark.parametrize("dt, within", [(2e-5, True), (2.5e-5, True), (5e-5, False)])
def test_coarse_dt_changes_speeds_by_less_than_one_percent(table, dt, within):
    """The ode evaluations may use dt up to 2.5e-5 (measured +0.43 % fwd, +0.46 % cw;
    section 5.6: 2e-5 -> +0.3 %): under 1 % of dt = 1e-5. 5e-5 (+1.2 %) is not."""
    coarse = rates(robot(solver_dt_s=dt), [refs_of("fwd"), refs_of("cw")])
    errors = (abs(coarse["vx"][0] / table[("fwd", W_NOM)]["vx"] - 1),
              abs(coarse["yaw"][1] / table[("cw", W_NOM)]["yaw"] - 1))
    assert (max(errors) < 0.01) == within, errors


# ------------------------------------------------------------------ control (section 4)

def test_pi_spin_up_and_reversal():
    """Within 2 % of 1050 rad/s 25 ms after a start from rest; a reversal takes ~50 ms."""
    batch = RobotBatch(robot(), 1)
    batch.set_pattern(refs_of("fwd"))
    batch.advance(2_500)
    assert abs(batch.state[L.S_W_D, 0] / W_NOM - 1) < 0.02
    assert abs(batch.state[L.S_W_E, 0] / -W_NOM - 1) < 0.02
    batch.advance(50_000)
    batch.set_pattern(refs_of("back"))
    times = []
    for _ in range(100):
        batch.advance(100)
        times.append(batch.state[L.S_W_D, 0])
    settled = next(i for i, w in enumerate(times) if abs(w / -W_NOM - 1) < 0.02)
    assert 30 <= settled <= 70, settled     # ms
    assert np.all(np.abs(batch.state[[L.S_V_D, L.S_V_E]]) <= 3.0)


def test_zero_reference_brakes_to_a_standstill():
    batch = RobotBatch(robot(), 1)
    batch.set_pattern(refs_of("fwd"))
    batch.advance(30_000)
    batch.set_pattern((0.0, 0.0))
    batch.advance(100_000)
    assert batch.state[L.S_W_D, 0] == 0.0 and batch.state[L.S_W_E, 0] == 0.0
    assert batch.state[L.S_V_D, 0] == 0.0 and batch.state[L.S_INT_D, 0] == 0.0
    x = batch.state[L.S_X, 0]
    batch.advance(10_000)
    assert batch.state[L.S_X, 0] == x


def test_speed_noise_bounds_and_hold():
    """eps in [-noise, noise]; white: redrawn every tick; held: constant per decision."""
    for hold, changes in (("control", True), ("decision", False)):
        batch = RobotBatch(robot(noise=0.05, control_noise_hold=hold), 3, seed=5)
        batch.set_pattern(refs_of("fwd"))
        seen = []
        for _ in range(20):
            batch.advance(100)
            seen.append(batch.state[[L.S_EPS_D, L.S_EPS_E]].copy())
        seen = np.array(seen)
        assert np.all(np.abs(seen) <= 0.05) and np.all(seen != 0)
        assert (len(np.unique(seen[:, 0, 0])) > 15) == changes
    batch = RobotBatch(robot(noise=0.05, control_noise_hold="decision"), 1, seed=5)
    batch.set_pattern(refs_of("fwd"))
    batch.advance(STEPS_2S - 1)
    first = batch.state[L.S_EPS_D, 0]
    batch.advance(2)
    assert batch.state[L.S_EPS_D, 0] != first


def test_phase_lock_keeps_theta_e_on_theta_d():
    batch = RobotBatch(robot(), 3)
    batch.set_pattern(np.array([refs_of("fwd"), refs_of("cw"), refs_of("D+")]).T)
    batch.advance(12_345)
    th_d, th_e = batch.state[L.S_TH_D], batch.state[L.S_TH_E]
    assert th_e[0] == -th_d[0] and th_e[1] == th_d[1] and th_e[2] == 0.0


# ------------------------------------------------------------------ the plain-Python twin

TWIN_CASES = {
    "fwd, white noise": (dict(noise=0.05), dict(refs=refs_of("fwd"))),
    "D+ (leg unloading)": (dict(), dict(refs=refs_of("D+"))),
    "free phase, held noise": (dict(noise=0.05, control_phase_lock=False,
                                    control_noise_hold="decision"), dict(refs=refs_of("cw"))),
    "heading with reverse, CM offset": (dict(noise=0.05, control_reverse_allowed=True,
                                             cm_x_m=0.002, cm_y_m=-0.001, mu_b=0.3),
                                        dict(chi=math.radians(150.0))),
}


@pytest.mark.parametrize("name", list(TWIN_CASES))
def test_kernel_equals_the_plain_python_twin(name):
    changes, command = TWIN_CASES[name]
    batch = RobotBatch(robot(**changes), 1, seed=11)
    if "chi" in command:
        batch.set_heading(command["chi"])
    else:
        batch.set_pattern(command["refs"])
    batch.advance(29_950)        # mid-tick: the twin starts between two control ticks
    twin = reference.robot_dict(batch.state, batch.istate, 0)
    rng = batch.rng[0].copy()
    params = reference.params_dict(batch.params)
    cmd = batch.command[:, 0].copy()
    for _ in range(1_000):
        reference.step(twin, params, cmd, rng)
    diag = batch.diag.copy()
    batch.advance(1_000)
    kernel = reference.robot_dict(batch.state, batch.istate, 0)
    assert (rng == batch.rng[0]).all()
    for key in kernel:
        assert twin[key] == pytest.approx(kernel[key], rel=1e-12, abs=1e-300), key
    sweeps = batch.diag[L.D_SWEEPS, 0] - diag[L.D_SWEEPS, 0]
    assert sweeps > 0   # the friction solver ran, not only the stick test
    if name.startswith("D+"):
        assert batch.diag[L.D_UNLOADED, 0] > diag[L.D_UNLOADED, 0]


def test_the_stick_test_gives_the_motion_of_plain_pgs():
    """solver.stick_test only saves sweeps: the motion is that of plain PGS (which differs
    by its unconverged steps: about 1 % of them stop at the 40-sweep cap, 2e-4 in speed)."""
    plain = rates(robot(solver_stick_test=False), [refs_of("fwd"), refs_of("cw")])
    fast = rates(robot(), [refs_of("fwd"), refs_of("cw")])
    assert fast["vx"][0] == pytest.approx(plain["vx"][0], rel=5e-4)
    assert fast["yaw"][1] == pytest.approx(plain["yaw"][1], rel=5e-4)


# ------------------------------------------------------------------ determinism

def _noisy_batch(seed: int) -> RobotBatch:
    bot = robot(noise=0.05, control_phase_lock=False)
    batch = RobotBatch(bot, 7, seed=seed)
    batch.set_pattern(np.array([refs_of(p) for p in ("fwd", "cw", "D+", "E-", "back", "ccw",
                                                     "fwd")]).T)
    batch.set_heading(math.radians(60.0), robots=slice(6, 7))
    return batch


def test_results_do_not_depend_on_the_thread_count_or_chunking(monkeypatch):
    from minibots.physics import batch as batch_module

    threads = numba.get_num_threads()
    out = []
    try:
        # parallel kernel on one thread, on all threads in two chunks, the serial kernel
        for n_threads, chunks, parallel_from in ((1, [20_000], 0),
                                                 (max(2, threads), [7_001, 12_999], 0),
                                                 (threads, [20_000], 10 ** 12)):
            monkeypatch.setattr(batch_module, "PARALLEL_MIN_SUBSTEPS", parallel_from)
            numba.set_num_threads(min(n_threads, numba.config.NUMBA_NUM_THREADS))
            batch = _noisy_batch(3)
            for steps in chunks:
                batch.advance(steps)
            out.append((batch.state.copy(), batch.istate.copy(), batch.rng.copy(),
                        batch.diag.copy()))
    finally:
        numba.set_num_threads(threads)
    for run in out[1:]:
        for a, b in zip(out[0], run):
            assert np.array_equal(a, b)


def test_seeds_decide_the_noise():
    runs = []
    for seed in (3, 3, 4):
        batch = _noisy_batch(seed)
        batch.advance(5_000)
        runs.append(batch.state.copy())
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0][L.S_X], runs[2][L.S_X])


def test_inactive_robots_are_left_alone():
    batch = _noisy_batch(1)
    batch.active[[1, 4]] = False
    before = batch.state.copy()
    batch.advance(3_000)
    assert np.array_equal(batch.state[:, 1], before[:, 1])
    assert not np.array_equal(batch.state[:, 0], before[:, 0])
    assert batch.diag[L.D_STEPS].tolist() == [3000, 0, 3000, 3000, 0, 3000, 3000]


def test_reset_robots_start_again_from_rest():
    """reset(mask) puts the chosen robots back at rest (noise off: then they retrace a
    fresh robot bit for bit) and leaves the others alone."""
    batch = RobotBatch(robot(), 3)
    batch.set_pattern(refs_of("cw"))
    batch.advance(20_000)
    others = batch.state[:, 1:].copy()
    batch.reset(np.array([True, False, False]))
    assert np.array_equal(batch.state[:, 1:], others) and batch.diag[L.D_STEPS, 0] == 0
    batch.active[1:] = False
    batch.advance(15_000)
    fresh = RobotBatch(robot(), 1)
    fresh.set_pattern(refs_of("cw"))
    fresh.advance(15_000)
    assert np.array_equal(batch.state[:, 0], fresh.state[:, 0])


# ------------------------------------------------------------------ parameters

def test_robot_parameters_are_config_keys_with_the_spec_defaults():
    cfg = load_config(None, ["robot.mu_b=0.5", "robot.control.phase_lock=false",
                             "robot.solver.dt_s=2e-5"])
    assert cfg.robot.mu_b == 0.5 and cfg.robot.control.phase_lock is False
    assert cfg.robot.solver.dt_s == 2e-5
    bot = Robot()
    assert (bot.mass_kg, bot.eccentric_mass_kg, bot.eccentricity_m) == (0.1, 0.00021, 0.00177)
    assert (bot.axis_height_m, bot.load_plane_y_m, bot.leg_radius_m) == (0.003, 0.022, 0.023)
    assert (bot.yaw_inertia_kg_m2, bot.cm_height_m, bot.mu_a) == (3.1e-5, 0.004, 0.4)
    assert bot.control.kp_v_s_per_rad == 4e-3 and bot.control.ki_v_per_rad == 0.11
    assert bot.motor.supply_v == 3.0 and bot.solver.dt_s == 1e-5
    p = pack(bot)
    assert p[L.P_N_TICK] == 100 and p[L.P_MP] == pytest.approx(0.09958)


@pytest.mark.parametrize("override, fragments", [
    (["robot.solver.dt_s=3e-5"], ["robot.control.period_s", "multiple", "dt_s"]),
    (["robot.control.decision_s=2.0005"], ["robot.control.decision_s", "multiple"]),
    (["robot.control.heading_lo_deg=7"], ["heading_lo_deg", "7", "heading_hi_deg"]),
    (["robot.mu_a=-0.1"], ["robot.mu_a", "-0.1", ">= 0"]),
    (["robot.control.noise=1.5"], ["robot.control.noise", "1.5", "[0, 1]"]),
    (["robot.control.noise_hold=sometimes"], ["noise_hold", "control, decision"]),
    (["robot.cm_x_m=0.02"], ["robot.cm_x_m", "leg triangle"]),
    (["robot.eccentric_mass_kg=0.06"], ["robot.eccentric_mass_kg", "robot.mass_kg"]),
    (["robot.solver.pgs_max_sweeps=0"], ["robot.solver.pgs_max_sweeps", "> 0"]),
    (["robot.motr.supply_v=3"], ["unknown key robot.motr", "did you mean robot.motor"]),
])
def test_bad_robot_parameters_are_named(override, fragments):
    with pytest.raises(ConfigError) as info:
        load_config(None, override)
    message = str(info.value)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_physics_kernels_are_cached_with_the_other_kernels():
    """The physics kernels live in minibots.kernels and share its source-keyed cache."""
    from minibots import kernels
    from minibots.kernels.physics import dynamics

    RobotBatch(robot(), 1).advance(1)
    assert any(kernels.CACHE_DIR.rglob("dynamics.advance_robot-*.nbi"))
    assert dynamics.advance_serial.stats.cache_hits or dynamics.advance_serial.stats.cache_misses


def test_small_angle_cos_sin_series_are_exact_to_rounding():
    """The series of every tier (|delta| < 1e-3, 0.05, 0.2) and the libm fallback agree
    with math.cos / math.sin to within an ulp, sinc = sin / delta included."""
    from minibots.kernels.physics.angles import cos_sin, cos_sinc

    for delta in np.concatenate([np.linspace(-0.3, 0.3, 20_001), [1e-300, -2e-9, 0.7]]):
        c, s = cos_sin(delta)
        assert abs(c - math.cos(delta)) <= 2.3e-16 and abs(s - math.sin(delta)) <= 2.3e-16
        if delta != 0.0:
            assert abs(cos_sinc(delta)[1] * delta - math.sin(delta)) <= 2.3e-16
