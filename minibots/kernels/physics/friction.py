"""Numba only: the legs' loads and Coulomb friction impulses (physics.md 2.4-2.6): the
closed-form all-stick solve, the projected Gauss-Seidel update of one leg, the Jacobi
convergence check, and the load split when a leg unloads."""

import math

from numba import njit

from ..options import INLINE_JIT

SLIP_EDGE = 1.0 - 1e-9   # |P|^2 >= SLIP_EDGE lim^2: the leg slipped (on its disk's edge)


@njit(**INLINE_JIT)
def stick_impulses(vx, vy, om, rax, ray, rbx, rby, rcx, rcy, lim_a, lim_b, lim_c, mp, iz):
    """Impulses that stop the body, if all three fit in their friction disks.

    Of the impulses with sum_k P_k = -M_p V and sum_k rho_k x P_k = -I_z Omega, the one
    least in sum_k |P_k|^2 / lim_k, which shares the load in proportion to each leg's
    friction limit: P_k = lim_k A_k^T lambda with (sum_k lim_k A_k A_k^T) lambda =
    (-M_p V, -I_z Omega), a 3 x 3 system solved in closed form.
    Returns (fits, P_A, P_B, P_C).
    """
    res_x = -mp * vx
    res_y = -mp * vy
    res_t = -iz * om
    inv_sum = 1.0 / (lim_a + lim_b + lim_c)
    sx = lim_a * rax + lim_b * rbx + lim_c * rcx
    sy = lim_a * ray + lim_b * rby + lim_c * rcy
    s2 = (lim_a * (rax * rax + ray * ray) + lim_b * (rbx * rbx + rby * rby)
          + lim_c * (rcx * rcx + rcy * rcy))
    lam_t = (res_t + (sy * res_x - sx * res_y) * inv_sum) / (s2 - (sx * sx + sy * sy) * inv_sum)
    lam_x = (res_x + sy * lam_t) * inv_sum
    lam_y = (res_y - sx * lam_t) * inv_sum
    qax = lim_a * (lam_x - ray * lam_t)
    qay = lim_a * (lam_y + rax * lam_t)
    qbx = lim_b * (lam_x - rby * lam_t)
    qby = lim_b * (lam_y + rbx * lam_t)
    qcx = lim_c * (lam_x - rcy * lam_t)
    qcy = lim_c * (lam_y + rcx * lam_t)
    fits = (qax * qax + qay * qay <= lim_a * lim_a and qbx * qbx + qby * qby <= lim_b * lim_b
            and qcx * qcx + qcy * qcy <= lim_c * lim_c)
    return fits, qax, qay, qbx, qby, qcx, qcy


@njit(**INLINE_JIT)
def clip_disk(px, py, lim):
    """(px, py) scaled into the disk of radius lim."""
    q2 = px * px + py * py
    if q2 > lim * lim:
        f = lim / math.sqrt(q2)
        return px * f, py * f
    return px, py


@njit(**INLINE_JIT)
def warm_start(px, py, lim_old, lim):
    """The previous step's impulse as this step's first guess: clipped to the new disk, or,
    for a leg that slipped (its impulse on the boundary of its old disk), moved to the
    boundary of the new disk in the same direction."""
    q2 = px * px + py * py
    if q2 > 0.0 and (q2 > lim * lim or q2 >= SLIP_EDGE * (lim_old * lim_old)):
        f = lim / math.sqrt(q2)
        return px * f, py * f
    return px, py


@njit(**INLINE_JIT)
def contact(vx, vy, om, px, py, rx, ry, lim, inv_w, inv_mp, inv_iz):
    """One PGS update of one leg (section 2.6): new (V, Omega, P) and |dP|^2.

    The leg's slip velocity u = V + Omega z x rho is driven to zero by the impulse
    P' = P - u / w, projected onto the friction disk |P'| <= mu N dt.
    """
    ux = vx - om * ry
    uy = vy + om * rx
    qx, qy = clip_disk(px - ux * inv_w, py - uy * inv_w, lim)
    dx = qx - px
    dy = qy - py
    return (vx + dx * inv_mp, vy + dy * inv_mp, om + (rx * dy - ry * dx) * inv_iz, qx, qy,
            dx * dx + dy * dy)


@njit(**INLINE_JIT)
def jacobi_check(vx, vy, om, pax, pay, pbx, pby, pcx, pcy, rax, ray, rbx, rby, rcx, rcy,
                 lim_a, lim_b, lim_c, inv_wa, inv_wb, inv_wc, bound2):
    """The PGS updates of all three legs from the same twist: (all |dP_k|^2 < bound2,
    the new impulses P_k + dP_k, the changes dP_k)."""
    qax, qay = clip_disk(pax - (vx - om * ray) * inv_wa, pay - (vy + om * rax) * inv_wa, lim_a)
    qbx, qby = clip_disk(pbx - (vx - om * rby) * inv_wb, pby - (vy + om * rbx) * inv_wb, lim_b)
    qcx, qcy = clip_disk(pcx - (vx - om * rcy) * inv_wc, pcy - (vy + om * rcx) * inv_wc, lim_c)
    dax, day = qax - pax, qay - pay
    dbx, dby = qbx - pbx, qby - pby
    dcx, dcy = qcx - pcx, qcy - pcy
    small = max(dax * dax + day * day, dbx * dbx + dby * dby, dcx * dcx + dcy * dcy) < bound2
    return small, (qax, qay, qbx, qby, qcx, qcy), (dax, day, dbx, dby, dcx, dcy)


@njit(**INLINE_JIT)
def leg_split(b0, b1, b2, ex, ey, sj, inv):
    """Loads (N_j, N_l) of the two legs left when the third is unloaded (section 2.4):
    N_j + N_l = b0 and s_j N_j + s_l N_l = e_x b2 + e_y b1; a leg that would still pull
    is dropped too and the other carries b0."""
    nl = (ex * b2 + ey * b1 - sj * b0) * inv
    nj = b0 - nl
    if nj < 0.0:
        return 0.0, b0
    if nl < 0.0:
        return b0, 0.0
    return nj, nl
