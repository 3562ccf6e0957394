"""Numba only: the robot's integration loop (physics.md sections 2.2-2.8, 4) and the
parallel batched kernel.

``advance`` moves N robots by ``steps`` integration steps each, one ``prange`` iteration per
robot; ``advance_robot`` is the serial unit of work. State lives in the caller's
struct-of-arrays buffers (layout.py): a robot's state is read into locals once per call,
integrated, and written back, so nothing is allocated inside the step loop. Each robot owns
its noise stream, so results do not depend on the thread count.

One step (section 2.7): (1) at a control tick, the heading logic (if commanded) picks the
speed references, the speed noise is redrawn when due, and the PI loops set the held
voltages; (2) both motors: current, acceleration, eccentric loads from the speed at the
start of the step, then omega += alpha dt, theta += omega dt; (3) quasi-static leg loads
with leg-unloading handling; (4) free twist, then Coulomb friction impulses by warm-started
projected Gauss-Seidel; (5) X += V dt, psi += Omega dt, body acceleration kept for the next
step's tilt terms; phase locking sets theta_E = +-theta_D.

Two exact shortcuts keep the step cheap without changing its result beyond rounding:
cos/sin of the three angles are advanced by rotating them with each step's increment
(re-set from the angles at every control tick), and a step in which all three legs can
stick is solved in closed form before any PGS sweep (``solver.stick_test``; the contact
velocities are unique, so PGS would converge to the same V = 0, Omega = 0).
"""

import math

from numba import prange

from ..kernels.options import INLINE_JIT, JIT, PARALLEL_JIT
from ..kernels.rng import uniform
from .jit import physics_jit
from .layout import *  # noqa: F401,F403  (buffer indices, folded in as constants)

PI = math.pi
TWO_PI = 2.0 * math.pi
SLIP_EDGE = 1.0 - 1e-9   # |P|^2 >= SLIP_EDGE lim^2: the leg slipped (on its disk's edge)


@physics_jit(**INLINE_JIT)
def wrap_angle(a):
    """a mapped to [-pi, pi)."""
    return a - TWO_PI * math.floor((a + PI) / TWO_PI)


@physics_jit(**INLINE_JIT)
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


@physics_jit(**INLINE_JIT)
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


# Taylor coefficients of cos and sin (the rotation by one step's small angle increment)
C2, C4, C6, C8 = 1.0 / 2.0, 1.0 / 24.0, 1.0 / 720.0, 1.0 / 40320.0
C10, C12 = 1.0 / 3628800.0, 1.0 / 479001600.0
S3, S5, S7, S9 = 1.0 / 6.0, 1.0 / 120.0, 1.0 / 5040.0, 1.0 / 362880.0
S11, S13 = 1.0 / 39916800.0, 1.0 / 6227020800.0
TINY_ANGLE2 = 1e-3 * 1e-3    # |delta| < 1e-3 rad (a yaw step): two terms are enough
SMALL_ANGLE2 = 0.05 * 0.05   # |delta| < 0.05 rad (a motor step): five terms
LARGE_ANGLE2 = 0.2 * 0.2     # |delta| < 0.2 rad (a surrogate turn segment): seven terms


@physics_jit(**INLINE_JIT)
def cos_sinc(delta):
    """(cos, sin(delta) / delta) of a small angle (the series are exact to rounding: the
    first term left out is below 1e-19 relative)."""
    d2 = delta * delta
    if d2 < TINY_ANGLE2:
        return 1.0 - d2 * (C2 - d2 * C4), 1.0 - d2 * (S3 - d2 * S5)
    if d2 < SMALL_ANGLE2:
        return (1.0 - d2 * (C2 - d2 * (C4 - d2 * (C6 - d2 * C8))),
                1.0 - d2 * (S3 - d2 * (S5 - d2 * (S7 - d2 * S9))))
    if d2 < LARGE_ANGLE2:   # Estrin's scheme: a shorter chain of dependent operations
        d4 = d2 * d2
        d8 = d4 * d4
        return ((1.0 - C2 * d2) + d4 * (C4 - C6 * d2) + d8 * ((C8 - C10 * d2) + C12 * d4),
                (1.0 - S3 * d2) + d4 * (S5 - S7 * d2) + d8 * ((S9 - S11 * d2) + S13 * d4))
    return math.cos(delta), math.sin(delta) / delta


@physics_jit(**INLINE_JIT)
def cos_sin(delta):
    """(cos, sin) of a small angle."""
    c, sinc = cos_sinc(delta)
    return c, delta * sinc


@physics_jit(**INLINE_JIT)
def rotate(c, s, delta):
    """(cos, sin) of an angle advanced by delta, from its (cos, sin)."""
    cos_d, sin_d = cos_sin(delta)
    return c * cos_d - s * sin_d, s * cos_d + c * sin_d


@physics_jit(**INLINE_JIT)
def advance_angle(th, c, s, delta):
    """theta + delta wrapped to [-pi, pi), with its rotated (cos, sin)."""
    th += delta
    if th >= PI:
        th -= TWO_PI
    elif th < -PI:
        th += TWO_PI
    c, s = rotate(c, s, delta)
    return th, c, s


@physics_jit(**INLINE_JIT)
def lock_sign_of(lock, ref_d, ref_e):
    """+1 (theta_E = theta_D), -1 (theta_E = -theta_D) or 0 (free) for section 2.8."""
    if lock and ref_d != 0.0 and abs(ref_d) == abs(ref_e):
        return 1.0 if (ref_d > 0.0) == (ref_e > 0.0) else -1.0
    return 0.0


@physics_jit(**INLINE_JIT)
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


@physics_jit(**INLINE_JIT)
def clip_disk(px, py, lim):
    """(px, py) scaled into the disk of radius lim."""
    q2 = px * px + py * py
    if q2 > lim * lim:
        f = lim / math.sqrt(q2)
        return px * f, py * f
    return px, py


@physics_jit(**INLINE_JIT)
def warm_start(px, py, lim_old, lim):
    """The previous step's impulse as this step's first guess: clipped to the new disk, or,
    for a leg that slipped (its impulse on the boundary of its old disk), moved to the
    boundary of the new disk in the same direction."""
    q2 = px * px + py * py
    if q2 > 0.0 and (q2 > lim * lim or q2 >= SLIP_EDGE * (lim_old * lim_old)):
        f = lim / math.sqrt(q2)
        return px * f, py * f
    return px, py


@physics_jit(**INLINE_JIT)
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


@physics_jit(**INLINE_JIT)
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


@physics_jit(**INLINE_JIT)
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


@physics_jit(**JIT)
def advance_robot(p, state, istate, rng, command, r, steps, diag, rec, col, rec_first,
                  rec_every):
    """Integrate robot r by ``steps`` steps; when col >= 0, sample it into rec[:, :, col]
    after step rec_first and then every rec_every steps (sample j after step
    rec_first + j rec_every)."""
    # ---- parameters
    dt = p[P_DT]
    inv_dt = 1.0 / dt
    m, g, mp, iz = p[P_M], p[P_G], p[P_MP], p[P_IZ]
    h, d, zc, cx, cy = p[P_H], p[P_D], p[P_ZC], p[P_CX], p[P_CY]
    ke, kt, res, jm, bm, cm, vmax = (p[P_KE], p[P_KT], p[P_RES], p[P_JM], p[P_BM], p[P_CM],
                                      p[P_VMAX])
    kp, ki, tc = p[P_KP], p[P_KI], p[P_TC]
    n_tick = int(p[P_N_TICK])
    n_noise = int(p[P_N_NOISE])
    noise = p[P_NOISE]
    lock = p[P_PHASE_LOCK] != 0.0
    lo, hi = p[P_LO], p[P_HI]
    reverse = p[P_REVERSE] != 0.0
    max_sweeps = int(p[P_MAX_SWEEPS])
    tol = p[P_TOL]
    stick = p[P_STICK] != 0.0
    margin2 = p[P_JACOBI_MARGIN] * p[P_JACOBI_MARGIN]
    lxa, lya, lxb, lyb, lxc, lyc = p[P_LXA], p[P_LYA], p[P_LXB], p[P_LYB], p[P_LXC], p[P_LYC]
    mua, mub, muc = p[P_MUA], p[P_MUB], p[P_MUC]
    inv_wa, inv_wb, inv_wc = p[P_INV_WA], p[P_INV_WB], p[P_INV_WC]
    g00, g01, g02 = p[P_G00], p[P_G01], p[P_G02]
    g10, g11, g12 = p[P_G10], p[P_G11], p[P_G12]
    g20, g21, g22 = p[P_G20], p[P_G21], p[P_G22]
    mr = m * p[P_R]
    mg = m * g
    mgr = mg * p[P_R]
    mpg = mp * g
    zcmp = zc * mp
    inv_mp = 1.0 / mp
    inv_iz = 1.0 / iz
    inv_res = 1.0 / res
    inv_jm = 1.0 / jm
    lever_d = d - cy       # y_D - c_y
    lever_e = -d - cy      # y_E - c_y
    # ---- command
    chi = command[C_CHI, r]
    heading = chi == chi   # NaN: follow the references
    cmd_d = command[C_REF_D, r]
    cmd_e = command[C_REF_E, r]
    w_t = command[C_W_TRANSLATE, r]
    w_r = command[C_W_ROTATE, r]
    # ---- state
    x, y, psi = state[S_X, r], state[S_Y, r], state[S_PSI, r]
    vx, vy, om = state[S_VX, r], state[S_VY, r], state[S_OMEGA, r]
    th_d, th_e = state[S_TH_D, r], state[S_TH_E, r]
    w_d, w_e = state[S_W_D, r], state[S_W_E, r]
    int_d, int_e = state[S_INT_D, r], state[S_INT_E, r]
    v_d, v_e = state[S_V_D, r], state[S_V_E, r]
    eps_d, eps_e = state[S_EPS_D, r], state[S_EPS_E, r]
    ref_d, ref_e = state[S_REF_D, r], state[S_REF_E, r]
    ax, ay = state[S_AX, r], state[S_AY, r]
    pax, pay = state[S_PAX, r], state[S_PAY, r]
    pbx, pby = state[S_PBX, r], state[S_PBY, r]
    pcx, pcy = state[S_PCX, r], state[S_PCY, r]
    na, nb, nc = state[S_NA, r], state[S_NB, r], state[S_NC, r]
    cd, sd = state[S_COS_D, r], state[S_SIN_D, r]
    ce, se = state[S_COS_E, r], state[S_SIN_E, r]
    cps, sps = state[S_COS_PSI, r], state[S_SIN_PSI, r]
    mode = istate[I_MODE, r]
    tick = istate[I_TICK, r]
    noise_left = istate[I_NOISE, r]
    s = rng[r]
    lock_sign = lock_sign_of(lock, ref_d, ref_e)
    n_unloaded = 0
    n_hop = 0
    n_sweeps = 0
    n_cap = 0
    n_stick = 0
    n_jacobi = 0
    rec_left = rec_first
    rec_i = 0
    unloaded_since = state[S_UNLOADED, r]
    quick = state[S_QUICK, r] != 0.0

    for _ in range(steps):
        # ---- 1. control tick: heading logic, noise, PI; cos/sin re-set from the angles
        if tick == 0:
            tick = n_tick
            if heading:
                e = wrap_angle(chi - psi)
                back = False
                if reverse:
                    e_back = wrap_angle(chi + PI - psi)
                    if abs(e_back) < abs(e):
                        e = e_back
                        back = True
                if mode == TRANSLATE:
                    if abs(e) > hi:
                        mode = ROTATE
                elif abs(e) < lo:
                    mode = TRANSLATE
                if mode == TRANSLATE:
                    ref_d, ref_e = (-w_t, w_t) if back else (w_t, -w_t)
                elif e > 0.0:
                    ref_d, ref_e = -w_r, -w_r      # CCW
                else:
                    ref_d, ref_e = w_r, w_r        # CW
            else:
                ref_d, ref_e = cmd_d, cmd_e
            if noise_left == 0:
                noise_left = n_noise
                if noise > 0.0:
                    eps_d = noise * (2.0 * uniform(s) - 1.0)
                    eps_e = noise * (2.0 * uniform(s) - 1.0)
                else:
                    eps_d = 0.0
                    eps_e = 0.0
            noise_left -= 1
            v_d, int_d = pi_tick(ref_d, eps_d, w_d, int_d, ke, kt, res, bm, cm, kp, ki, vmax, tc)
            v_e, int_e = pi_tick(ref_e, eps_e, w_e, int_e, ke, kt, res, bm, cm, kp, ki, vmax, tc)
            lock_sign = lock_sign_of(lock, ref_d, ref_e)
            cd = math.cos(th_d)
            sd = math.sin(th_d)
            ce = math.cos(th_e)
            se = math.sin(th_e)
            cps = math.cos(psi)
            sps = math.sin(psi)
        tick -= 1

        # ---- 2. motors and eccentric loads (sigma_D = -1, sigma_E = +1)
        al_d, wn_d = motor_step(v_d, w_d, sd, ke, kt, inv_res, bm, cm, inv_jm, mgr, dt,
                                inv_dt)
        al_e, wn_e = motor_step(v_e, w_e, se, ke, kt, inv_res, bm, cm, inv_jm, mgr, dt,
                                inv_dt)
        wd2 = w_d * w_d
        we2 = w_e * w_e
        fx_d = -mr * (al_d * cd - wd2 * sd)
        fz_d = -mg - mr * (wd2 * cd + al_d * sd)
        ny_d = jm * al_d + mgr * sd
        fx_e = mr * (al_e * ce - we2 * se)
        fz_e = -mg - mr * (we2 * ce + al_e * se)
        ny_e = -(jm * al_e + mgr * se)
        w_d = wn_d
        w_e = wn_e
        th_d, cd, sd = advance_angle(th_d, cd, sd, w_d * dt)
        if lock_sign != 0.0:
            th_e = lock_sign * th_d
            ce = cd
            se = lock_sign * sd
        else:
            th_e, ce, se = advance_angle(th_e, ce, se, w_e * dt)

        # ---- 3. leg loads: G N = b (moments about the body origin on the ground)
        na0 = na
        nb0 = nb
        nc0 = nc
        b0 = mpg - fz_d - fz_e
        b1 = -d * fz_d + d * fz_e + mpg * cy - zcmp * ay
        b2 = h * (fx_d + fx_e) + ny_d + ny_e + mpg * cx - zcmp * ax
        na = g00 * b0 + g01 * b1 + g02 * b2
        nb = g10 * b0 + g11 * b1 + g12 * b2
        nc = g20 * b0 + g21 * b1 + g22 * b2
        if b0 <= 0.0:
            na = 0.0
            nb = 0.0
            nc = 0.0
            n_hop += 1
            unloaded_since = 1.0
        elif na < 0.0 or nb < 0.0 or nc < 0.0:
            n_unloaded += 1
            unloaded_since = 1.0
            if na <= nb and na <= nc:
                k = P_UA_EX
                nb, nc = leg_split(b0, b1, b2, p[k], p[k + 1], p[k + 2], p[k + 3])
                na = 0.0
            elif nb <= nc:
                k = P_UB_EX
                na, nc = leg_split(b0, b1, b2, p[k], p[k + 1], p[k + 2], p[k + 3])
                nb = 0.0
            else:
                k = P_UC_EX
                na, nb = leg_split(b0, b1, b2, p[k], p[k + 1], p[k + 2], p[k + 3])
                nc = 0.0

        # ---- 4. free twist, then the friction impulses
        fxb = fx_d + fx_e
        tau = -(lever_d * fx_d + lever_e * fx_e)
        vx0 = vx
        vy0 = vy
        vx += dt * cps * fxb * inv_mp
        vy += dt * sps * fxb * inv_mp
        om += dt * tau * inv_iz
        rax = cps * lxa - sps * lya
        ray = sps * lxa + cps * lya
        rbx = cps * lxb - sps * lyb
        rby = sps * lxb + cps * lyb
        rcx = cps * lxc - sps * lyc
        rcy = sps * lxc + cps * lyc
        lim_a = mua * na * dt
        lim_b = mub * nb * dt
        lim_c = muc * nc * dt
        lim_sum = lim_a + lim_b + lim_c
        pax, pay = warm_start(pax, pay, mua * na0 * dt, lim_a)
        pbx, pby = warm_start(pbx, pby, mub * nb0 * dt, lim_b)
        pcx, pcy = warm_start(pcx, pcy, muc * nc0 * dt, lim_c)
        stuck = False
        # Stopping the body takes a total impulse M_p |V|, at most sum_k lim_k.
        if stick and lim_sum > 0.0 and mp * mp * (vx * vx + vy * vy) <= lim_sum * lim_sum:
            stuck, qax, qay, qbx, qby, qcx, qcy = stick_impulses(
                vx, vy, om, rax, ray, rbx, rby, rcx, rcy, lim_a, lim_b, lim_c, mp, iz)
            if stuck:
                n_stick += 1
                pax, pay, pbx, pby, pcx, pcy = qax, qay, qbx, qby, qcx, qcy
                vx = 0.0
                vy = 0.0
                om = 0.0
        if not stuck:
            vx += (pax + pbx + pcx) * inv_mp
            vy += (pay + pby + pcy) * inv_mp
            om += ((rax * pay - ray * pax) + (rbx * pby - rby * pbx)
                   + (rcx * pcy - rcy * pcx)) * inv_iz
            if lim_sum > 0.0:
                lim_max = max(lim_a, lim_b, lim_c)
                tol2 = (tol * lim_max) * (tol * lim_max)
                # The three contact updates from the same twist (a Jacobi sweep): if all
                # are below tol / (1 + r)^2, the Gauss-Seidel sweep would stop at once (see
                # params.jacobi_margin); keep this sweep instead of running it in sequence.
                # Tried only after a step that needed at most one sweep (else it rarely holds).
                converged = False
                if quick:
                    converged, new, change = jacobi_check(
                        vx, vy, om, pax, pay, pbx, pby, pcx, pcy, rax, ray, rbx, rby, rcx,
                        rcy, lim_a, lim_b, lim_c, inv_wa, inv_wb, inv_wc, tol2 * margin2)
                sweeps0 = n_sweeps
                if converged:
                    n_sweeps += 1
                    n_jacobi += 1
                    dax, day, dbx, dby, dcx, dcy = change
                    vx += (dax + dbx + dcx) * inv_mp
                    vy += (day + dby + dcy) * inv_mp
                    om += ((rax * day - ray * dax) + (rbx * dby - rby * dbx)
                           + (rcx * dcy - rcy * dcx)) * inv_iz
                    pax, pay, pbx, pby, pcx, pcy = new
                for _sweep in range(0 if converged else max_sweeps):
                    vx, vy, om, pax, pay, da = contact(vx, vy, om, pax, pay, rax, ray, lim_a,
                                                       inv_wa, inv_mp, inv_iz)
                    vx, vy, om, pbx, pby, db = contact(vx, vy, om, pbx, pby, rbx, rby, lim_b,
                                                       inv_wb, inv_mp, inv_iz)
                    vx, vy, om, pcx, pcy, dc = contact(vx, vy, om, pcx, pcy, rcx, rcy, lim_c,
                                                       inv_wc, inv_mp, inv_iz)
                    n_sweeps += 1
                    if max(da, db, dc) < tol2:
                        converged = True
                        break
                if not converged:
                    n_cap += 1
                quick = n_sweeps - sweeps0 <= 1
            else:
                quick = True
        else:
            quick = True

        # ---- 5. pose; body-frame acceleration for the next step's tilt terms
        x += vx * dt
        y += vy * dt
        axw = (vx - vx0) * inv_dt
        ayw = (vy - vy0) * inv_dt
        ax = cps * axw + sps * ayw
        ay = -sps * axw + cps * ayw
        dpsi = om * dt
        psi += dpsi
        cos_d, sin_d = cos_sin(dpsi)
        cps, sps = cps * cos_d - sps * sin_d, sps * cos_d + cps * sin_d
        # the impulses turn with the body: the next warm start in the body's own frame
        pax, pay = pax * cos_d - pay * sin_d, pay * cos_d + pax * sin_d
        pbx, pby = pbx * cos_d - pby * sin_d, pby * cos_d + pbx * sin_d
        pcx, pcy = pcx * cos_d - pcy * sin_d, pcy * cos_d + pcx * sin_d

        if col >= 0:
            rec_left -= 1
            if rec_left == 0:
                rec[rec_i, R_X, col] = x
                rec[rec_i, R_Y, col] = y
                rec[rec_i, R_PSI, col] = psi
                rec[rec_i, R_W_D, col] = w_d
                rec[rec_i, R_W_E, col] = w_e
                rec[rec_i, R_NA, col] = na
                rec[rec_i, R_NB, col] = nb
                rec[rec_i, R_NC, col] = nc
                rec[rec_i, R_UNLOADED, col] = unloaded_since
                rec_i += 1
                rec_left = rec_every
                unloaded_since = 0.0

    # ---- write back
    state[S_X, r], state[S_Y, r], state[S_PSI, r] = x, y, psi
    state[S_VX, r], state[S_VY, r], state[S_OMEGA, r] = vx, vy, om
    state[S_TH_D, r], state[S_TH_E, r] = th_d, th_e
    state[S_W_D, r], state[S_W_E, r] = w_d, w_e
    state[S_INT_D, r], state[S_INT_E, r] = int_d, int_e
    state[S_V_D, r], state[S_V_E, r] = v_d, v_e
    state[S_EPS_D, r], state[S_EPS_E, r] = eps_d, eps_e
    state[S_REF_D, r], state[S_REF_E, r] = ref_d, ref_e
    state[S_AX, r], state[S_AY, r] = ax, ay
    state[S_PAX, r], state[S_PAY, r] = pax, pay
    state[S_PBX, r], state[S_PBY, r] = pbx, pby
    state[S_PCX, r], state[S_PCY, r] = pcx, pcy
    state[S_NA, r], state[S_NB, r], state[S_NC, r] = na, nb, nc
    state[S_COS_D, r], state[S_SIN_D, r] = cd, sd
    state[S_COS_E, r], state[S_SIN_E, r] = ce, se
    state[S_COS_PSI, r], state[S_SIN_PSI, r] = cps, sps
    state[S_UNLOADED, r] = unloaded_since
    state[S_QUICK, r] = 1.0 if quick else 0.0
    istate[I_MODE, r] = mode
    istate[I_TICK, r] = tick
    istate[I_NOISE, r] = noise_left
    diag[D_STEPS, r] += steps
    diag[D_UNLOADED, r] += n_unloaded
    diag[D_HOP, r] += n_hop
    diag[D_SWEEPS, r] += n_sweeps
    diag[D_SWEEP_CAP, r] += n_cap
    diag[D_STICK, r] += n_stick
    diag[D_JACOBI, r] += n_jacobi


@physics_jit(**JIT)
def advance_serial(p, state, istate, rng, command, active, steps, diag, rec, rec_col,
                   rec_first, rec_every):
    """``advance`` on the calling thread (small batches: a parallel launch can cost more
    than the work, milliseconds when the other cores are busy)."""
    for r in range(state.shape[1]):
        if active[r]:
            advance_robot(p, state, istate, rng, command, r, steps, diag, rec, rec_col[r],
                          rec_first, rec_every)


@physics_jit(**PARALLEL_JIT)
def advance(p, state, istate, rng, command, active, steps, diag, rec, rec_col, rec_first,
            rec_every):
    """Advance every robot r with active[r] by ``steps`` steps (prange over robots); robot
    r is sampled into rec[:, :, rec_col[r]] unless rec_col[r] < 0 (see advance_robot)."""
    for r in prange(state.shape[1]):
        if active[r]:
            advance_robot(p, state, istate, rng, command, r, steps, diag, rec, rec_col[r],
                          rec_first, rec_every)
