"""The reduced 1-DOF stick-slip models of physics.md section 2.9 (test oracles).

Both eccentrics turn at exactly omega from theta = 0 (no motor dynamics), in phase
(Delta = 0), so the symmetric robot reduces to one coordinate with Coulomb friction
mu N and N = (M_p + 2m) g + 2A cos(theta), A = m r omega^2:

* translation: M_p x'' = 2A sin(theta) - F_fr;
* rotation: the same with mass I_z / rho^2, force (d / rho) 2A sin(theta), coordinate
  rho psi.

Integrated like the full model (velocity-level impulses, dt steps); rates are averaged
after ``settle_s`` as in section 5.
"""

from __future__ import annotations

import math

from .params import Robot


def _mean_rate(mass: float, force_scale: float, robot: Robot, omega: float, seconds: float,
               settle_s: float) -> float:
    """Mean velocity (m/s) of the 1-DOF stick-slip model between settle_s and seconds."""
    m, g, r = robot.eccentric_mass_kg, robot.gravity_m_s2, robot.eccentricity_m
    mp = robot.mass_kg - 2.0 * m
    mu = (robot.mu_a + robot.mu_b + robot.mu_c) / 3.0
    dt = robot.solver.dt_s
    amp = m * r * omega * omega
    steps, start = round(seconds / dt), round(settle_s / dt)
    x = v = 0.0
    x_start = 0.0
    for k in range(steps):
        if k == start:
            x_start = x
        theta = omega * k * dt
        normal = max((mp + 2.0 * m) * g + 2.0 * amp * math.cos(theta), 0.0)
        v_free = v + dt * force_scale * 2.0 * amp * math.sin(theta) / mass
        slip = mu * normal * dt / mass        # the most friction can change v in one step
        v = 0.0 if abs(v_free) <= slip else v_free - math.copysign(slip, v_free)
        x += v * dt
    return (x - x_start) / ((steps - start) * dt)


def translation_speed_mm_s(robot: Robot, omega: float, seconds: float = 2.0,
                           settle_s: float = 0.5) -> float:
    """fwd speed of the reduced translation model (mm/s); back is its negative."""
    mp = robot.mass_kg - 2.0 * robot.eccentric_mass_kg
    return 1e3 * _mean_rate(mp, 1.0, robot, omega, seconds, settle_s)


def rotation_rate_deg_s(robot: Robot, omega: float, seconds: float = 2.0,
                        settle_s: float = 0.5) -> float:
    """|yaw rate| of the reduced rotation model (deg/s): CW is minus this, CCW plus."""
    rho = robot.leg_radius_m
    rate = _mean_rate(robot.yaw_inertia_kg_m2 / rho ** 2, robot.load_plane_y_m / rho, robot,
                      omega, seconds, settle_s)
    return math.degrees(rate / rho)


def oracle(pattern: str, robot: Robot, omega: float) -> tuple[str, float] | None:
    """(quantity, value) of the reduced model for a symmetric pattern, else None:
    ('vx_mm_s', v) for fwd/back, ('yaw_rate_deg_s', rate) for cw/ccw."""
    if pattern in ("fwd", "back"):
        v = translation_speed_mm_s(robot, omega)
        return "vx_mm_s", v if pattern == "fwd" else -v
    if pattern in ("cw", "ccw"):
        rate = rotation_rate_deg_s(robot, omega)
        return "yaw_rate_deg_s", -rate if pattern == "cw" else rate
    return None
