"""Robot parameters: the config's ``robot:`` section (spec physics.md section 3).

Every default is the spec's table value; units are in the names. ``pack`` turns a Robot
into the flat float64 vector the kernels read, with the derived constants (G^-1, leg
levers, PGS weights, leg-unloading splits) computed once here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..config_check import documented
from ..errors import ConfigError
from .. import layout as L


@dataclass(frozen=True)
class Motor:
    """DC motor of each eccentric, inductance neglected (section 2.3; constants chosen)."""

    resistance_ohm: float = documented("armature resistance R", "positive", default=10.0)
    torque_constant_n_m_per_a: float = documented(
        "torque constant k_t, equal to the back-emf constant k_e in V s/rad", "positive",
        default=1.0e-3)
    inertia_kg_m2: float = documented("rotor + eccentric inertia J (m r^2 = 6.6e-10 included)",
                                "positive", default=4.0e-9)
    viscous_loss_n_m_s: float = documented("viscous loss b", "non_negative", default=1.0e-8)
    coulomb_loss_n_m: float = documented("Coulomb loss c; a rotor at rest stays stuck while "
                                   "|k_t i - m g r sin(theta)| <= c", "non_negative",
                                   default=1.0e-5)
    supply_v: float = documented("H-bridge supply V_max, bidirectional: |V| <= supply_v",
                           "positive", default=3.0)


@dataclass(frozen=True)
class Control:
    """PI speed loops, speed noise, phase locking and heading logic (sections 2.8, 4)."""

    period_s: float = documented("PI period T_c; an integer multiple of robot.solver.dt_s",
                           "positive", default=1.0e-3)
    kp_v_s_per_rad: float = documented("PI proportional gain K_P", "non_negative", default=4.0e-3)
    ki_v_per_rad: float = documented("PI integral gain K_I", "non_negative", default=0.11)
    omega_nom_rad_s: float = documented("nominal motor speed of the motion primitives and of "
                                  "translation under heading control", "positive",
                                  default=1050.0)
    omega_rotate_rad_s: float = documented("motor speed while the heading logic rotates",
                                     "positive", default=1050.0)
    noise: float = documented("speed noise half-width: each motor's setpoint is multiplied by "
                        "1 + eps, eps ~ U(-noise, +noise) (0 = no noise)", "probability",
                        default=0.05)
    noise_hold: Literal["control", "decision"] = documented(
        "control: eps redrawn every control tick (white at 1/period_s); decision: held "
        "for each decision_s from the robot's reset", default="control")
    phase_lock: bool = documented("phase-locked motors: after each step theta_E = +-theta_D "
                            "whenever |ref_D| = |ref_E| != 0 (false: free phase)",
                            default=True)
    decision_s: float = documented("decision period T_dec; an integer multiple of period_s",
                             "positive", default=2.0)
    heading_lo_deg: float = documented("heading hysteresis: ROTATE switches to TRANSLATE when "
                                 "|error| < heading_lo_deg", "positive", default=1.5)
    heading_hi_deg: float = documented("heading hysteresis: TRANSLATE switches to ROTATE when "
                                 "|error| > heading_hi_deg", "positive", default=6.0)
    reverse_allowed: bool = documented("the heading logic may drive backwards when the reversed "
                                 "heading error is the smaller one", default=False)


@dataclass(frozen=True)
class Solver:
    """Time step and the friction solver (sections 2.6-2.7)."""

    dt_s: float = documented("integration step", "positive", default=1.0e-5)
    pgs_max_sweeps: int = documented("projected Gauss-Seidel sweep cap per step", "positive",
                               default=40)
    pgs_tolerance: float = documented("PGS stops when max |dP| < tolerance * max_k mu_k N_k dt",
                                "positive", default=1.0e-7)
    stick_test: bool = documented(
        "before PGS, try the exact all-legs-stick solution (the least change of the "
        "warm-start impulses that stops the body, kept if every impulse lies in its "
        "friction disk); the velocities are the same, it only saves sweeps", default=True)


@dataclass(frozen=True)
class Robot:
    """Vibration-motor mini-robot: body, legs, eccentrics (physics.md section 3)."""

    mass_kg: float = documented("total mass M (eccentrics included)", "positive", default=0.100)
    diameter_m: float = documented("base diameter b_d (not used by the dynamics)", "positive",
                             default=0.05)
    height_m: float = documented("height H (not used by the dynamics)", "positive", default=0.045)
    eccentric_mass_kg: float = documented("eccentric mass m per motor", "positive",
                                    default=0.00021)
    eccentricity_m: float = documented("eccentricity r", "positive", default=0.00177)
    axis_height_m: float = documented("motor-axis height h above the ground", "non_negative",
                                default=0.003)
    load_plane_y_m: float = documented("|y| = d of the eccentric-load plane (D at +d, E at -d)",
                                 "positive", default=0.022)
    leg_radius_m: float = documented("radius rho of the leg circle; legs A, B, C at +60, 180, "
                               "-60 degrees", "positive", default=0.023)
    yaw_inertia_kg_m2: float = documented("yaw inertia I_z about the CM", "positive",
                                    default=3.1e-5)
    cm_height_m: float = documented("CM height z_c (d'Alembert tilt terms of the leg loads only)",
                              "non_negative", default=0.004)
    cm_x_m: float = documented("CM offset c_x from the base centre", default=0.0)
    cm_y_m: float = documented("CM offset c_y from the base centre", default=0.0)
    mu_a: float = documented("Coulomb coefficient of leg A (static = kinetic)", "non_negative",
                       default=0.4)
    mu_b: float = documented("Coulomb coefficient of leg B", "non_negative", default=0.4)
    mu_c: float = documented("Coulomb coefficient of leg C", "non_negative", default=0.4)
    gravity_m_s2: float = documented("gravity g", "positive", default=9.81)
    motor: Motor = field(default_factory=Motor)
    control: Control = field(default_factory=Control)
    solver: Solver = field(default_factory=Solver)

    def __post_init__(self):
        check_robot(self)


# ------------------------------------------------------------------ derived quantities

def legs_m(robot: Robot) -> np.ndarray:
    """Body-frame leg positions A, B, C on the contact plane, shape (3, 2) (section 2.1)."""
    rho = robot.leg_radius_m
    s3 = math.sqrt(3.0) / 2.0
    return np.array([[rho / 2.0, rho * s3], [-rho, 0.0], [rho / 2.0, -rho * s3]])


def ticks(robot: Robot) -> tuple[int, int]:
    """(integration steps per control tick, control ticks per decision)."""
    c = robot.control
    return (round(c.period_s / robot.solver.dt_s), round(c.decision_s / c.period_s))


def _multiple(value: float, unit: float) -> bool:
    n = round(value / unit)
    return n >= 1 and abs(n * unit - value) <= 1e-9 * value


def check_robot(robot: Robot) -> None:
    """Cross-key checks (single keys are checked by the config loader)."""
    c, s = robot.control, robot.solver
    if 2 * robot.eccentric_mass_kg >= robot.mass_kg:
        raise ConfigError(f"robot.eccentric_mass_kg = {robot.eccentric_mass_kg!r}: expected "
                          f"2 m < robot.mass_kg = {robot.mass_kg!r}")
    if robot.eccentric_mass_kg * robot.eccentricity_m ** 2 >= robot.motor.inertia_kg_m2:
        raise ConfigError(f"robot.motor.inertia_kg_m2 = {robot.motor.inertia_kg_m2!r}: "
                          f"expected > m r^2 = "
                          f"{robot.eccentric_mass_kg * robot.eccentricity_m ** 2:.3g} "
                          f"(J includes the eccentric)")
    if not _multiple(c.period_s, s.dt_s):
        raise ConfigError(f"robot.control.period_s = {c.period_s!r}: expected an integer "
                          f"multiple (>= 1) of robot.solver.dt_s = {s.dt_s!r}")
    if not _multiple(c.decision_s, c.period_s):
        raise ConfigError(f"robot.control.decision_s = {c.decision_s!r}: expected an "
                          f"integer multiple of robot.control.period_s = {c.period_s!r}")
    if not c.heading_lo_deg < c.heading_hi_deg:
        raise ConfigError(f"robot.control.heading_lo_deg = {c.heading_lo_deg!r}: expected "
                          f"< robot.control.heading_hi_deg = {c.heading_hi_deg!r}")
    if c.heading_hi_deg >= 90.0:
        raise ConfigError(f"robot.control.heading_hi_deg = {c.heading_hi_deg!r}: expected "
                          f"< 90")
    rho = robot.leg_radius_m
    # The CM must lie inside the leg triangle (its inscribed circle has radius rho/2).
    if math.hypot(robot.cm_x_m, robot.cm_y_m) >= rho / 2.0:
        raise ConfigError(f"robot.cm_x_m, robot.cm_y_m = ({robot.cm_x_m!r}, "
                          f"{robot.cm_y_m!r}): expected the CM within rho/2 = {rho / 2:g} m "
                          f"of the base centre (inside the leg triangle)")


def jacobi_margin(levers: np.ndarray, mp: float, iz: float) -> float:
    """1 / (1 + r)^2, r the largest coupling ratio of two legs' PGS updates.

    A change dP_j of leg j's impulse moves leg k's slip velocity by at most
    |dP_j| (1/M_p + |rho_j| |rho_k| / I_z), so leg k's next PGS update by at most r |dP_j|,
    r = max over j, k of (1/M_p + |rho_j| |rho_k| / I_z) / (1/M_p + |rho_k|^2 / I_z) (the
    projection onto a disk does not lengthen distances). If the three updates computed from
    one twist are all below m = tol / (1 + r)^2, those of a Gauss-Seidel sweep are below
    m, m (1 + r) and m (1 + r)^2 = tol: the sweep would stop.
    """
    lengths = np.hypot(levers[:, 0], levers[:, 1])
    r = max((1.0 / mp + lj * lk / iz) / (1.0 / mp + lk * lk / iz)
            for lj in lengths for lk in lengths)
    return 1.0 / (1.0 + r) ** 2


def pack(robot: Robot) -> np.ndarray:
    """The packed float64 parameter vector of layout.P_* (read by the kernels)."""
    c, mo, s = robot.control, robot.motor, robot.solver
    p = np.zeros(L.P_COUNT)
    m, mp = robot.eccentric_mass_kg, robot.mass_kg - 2.0 * robot.eccentric_mass_kg
    n_tick, n_dec = ticks(robot)
    legs = legs_m(robot)
    cm = np.array([robot.cm_x_m, robot.cm_y_m])
    levers = legs - cm
    values = {
        L.P_DT: s.dt_s, L.P_M: m, L.P_R: robot.eccentricity_m, L.P_G: robot.gravity_m_s2,
        L.P_MP: mp, L.P_H: robot.axis_height_m, L.P_D: robot.load_plane_y_m,
        L.P_ZC: robot.cm_height_m, L.P_CX: robot.cm_x_m, L.P_CY: robot.cm_y_m,
        L.P_IZ: robot.yaw_inertia_kg_m2,
        L.P_KE: mo.torque_constant_n_m_per_a, L.P_KT: mo.torque_constant_n_m_per_a,
        L.P_RES: mo.resistance_ohm, L.P_JM: mo.inertia_kg_m2, L.P_BM: mo.viscous_loss_n_m_s,
        L.P_CM: mo.coulomb_loss_n_m, L.P_VMAX: mo.supply_v,
        L.P_KP: c.kp_v_s_per_rad, L.P_KI: c.ki_v_per_rad, L.P_TC: c.period_s,
        L.P_N_TICK: n_tick, L.P_N_NOISE: 1 if c.noise_hold == "control" else n_dec,
        L.P_NOISE: c.noise, L.P_PHASE_LOCK: 1.0 if c.phase_lock else 0.0,
        L.P_LO: math.radians(c.heading_lo_deg), L.P_HI: math.radians(c.heading_hi_deg),
        L.P_REVERSE: 1.0 if c.reverse_allowed else 0.0,
        L.P_MAX_SWEEPS: s.pgs_max_sweeps, L.P_TOL: s.pgs_tolerance,
        L.P_MUA: robot.mu_a, L.P_MUB: robot.mu_b, L.P_MUC: robot.mu_c,
        L.P_STICK: 1.0 if s.stick_test else 0.0,
    }
    for i, value in values.items():
        p[i] = value
    iz = robot.yaw_inertia_kg_m2
    for k, (ix, iw) in enumerate(((L.P_LXA, L.P_INV_WA), (L.P_LXB, L.P_INV_WB),
                                  (L.P_LXC, L.P_INV_WC))):
        p[ix], p[ix + 1] = levers[k]
        p[iw] = 1.0 / (1.0 / mp + float(levers[k] @ levers[k]) / iz)
    p[L.P_JACOBI_MARGIN] = jacobi_margin(levers, mp, iz)
    # Rows of G: sum N, sum y_k N_k, sum x_k N_k (moments about the body origin).
    g = np.array([[1.0, 1.0, 1.0], legs[:, 1], legs[:, 0]])
    p[L.P_G00:L.P_G22 + 1] = np.linalg.inv(g).ravel()
    for k, base in enumerate((L.P_UA_EX, L.P_UB_EX, L.P_UC_EX)):
        j, l = [i for i in range(3) if i != k]   # noqa: E741 (legs j and l, as the spec)
        e = legs[l] - legs[j]
        e = e / math.hypot(*e)
        sj, sl = float(legs[j] @ e), float(legs[l] @ e)
        p[base:base + 4] = (e[0], e[1], sj, 1.0 / (sl - sj))
    return p
