"""Numba only: the two eccentric motors, their PI speed control (physics.md 2.3, 4.1) and
the phase lock of section 2.8."""

import math

from numba import njit

from ..options import INLINE_JIT


@njit(**INLINE_JIT)
def pi_tick(ref, eps, w, integ, ke, kt, res, bm, cm, kp, ki, vmax, tc):
    """One PI tick of one motor (section 4.1): (held voltage V, new integrator I).

    Setpoint w* = ref (1 + eps); V = V_ff + K_P e + K_I I with the inverse-dynamics feed
    forward V_ff; |V| <= V_max, and I integrates only while V is not saturated. A zero
    reference brakes on the back-emf: V = 0, I = 0.
    """
    if ref == 0.0:
        return 0.0, 0.0
    target = ref * (1.0 + eps)
    e = target - w
    sign = 1.0 if target > 0.0 else -1.0
    v = ke * target + res * (bm * target + cm * sign) / kt + kp * e + ki * integ
    if v > vmax:
        return vmax, integ
    if v < -vmax:
        return -vmax, integ
    return v, integ + e * tc


@njit(**INLINE_JIT)
def motor_step(v, w, sin_th, ke, kt, inv_res, bm, cm, inv_jm, mgr, dt, inv_dt):
    """(alpha, new speed) of one motor over one step (section 2.3).

    J alpha = k_t i - b w - c sgn(w) - m g r sin(theta), i = (V - k_e w) / R. A rotor at
    rest stays stuck while the other torques are within the Coulomb loss; a rotor that the
    Coulomb loss alone would carry through zero speed stops at zero.
    """
    tau = kt * (v - ke * w) * inv_res - bm * w - mgr * sin_th
    if w == 0.0:
        if abs(tau) <= cm:
            return 0.0, 0.0
        alpha = (tau - math.copysign(cm, tau)) * inv_jm
        return alpha, alpha * dt
    if w > 0.0:
        alpha = (tau - cm) * inv_jm
    else:
        alpha = (tau + cm) * inv_jm
    w_new = w + alpha * dt
    if (w_new > 0.0) != (w > 0.0) and abs(tau) <= cm:
        return -w * inv_dt, 0.0
    return alpha, w_new


@njit(**INLINE_JIT)
def lock_sign_of(lock, ref_d, ref_e):
    """+1 (theta_E = theta_D), -1 (theta_E = -theta_D) or 0 (free) for section 2.8."""
    if lock and ref_d != 0.0 and abs(ref_d) == abs(ref_e):
        return 1.0 if (ref_d > 0.0) == (ref_e > 0.0) else -1.0
    return 0.0
