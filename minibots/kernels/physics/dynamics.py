"""Numba only: the robot's integration loop (physics.md sections 2.2-2.8, 4) and the
parallel batched kernel.

``advance`` moves N robots by ``steps`` integration steps each, one ``prange`` iteration per
robot; ``advance_robot`` is the serial unit of work. State lives in the caller's
struct-of-arrays buffers (rows named by ``minibots.layout``, imported as ``L``): a
robot's state is read into locals once per call, integrated, and written back, so nothing
is allocated inside the step loop. Each robot owns its noise stream, so results do not
depend on the thread count.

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

from numba import njit, prange

from ... import layout as L   # buffer indices, folded in as constants
from ..options import JIT, PARALLEL_JIT
from ..rng import uniform
from .angles import PI, advance_angle, cos_sin, wrap_angle
from .friction import contact, jacobi_check, leg_split, stick_impulses, warm_start
from .motors import lock_sign_of, motor_step, pi_tick



@njit(**JIT)
def advance_robot(p, state, istate, rng, command, r, steps, diag, rec, col, rec_first,
                  rec_every):
    """Integrate robot r by ``steps`` steps; when col >= 0, sample it into rec[:, :, col]
    after step rec_first and then every rec_every steps (sample j after step
    rec_first + j rec_every)."""
    # ---- parameters
    dt = p[L.P_DT]
    inv_dt = 1.0 / dt
    m, g, mp, iz = p[L.P_M], p[L.P_G], p[L.P_MP], p[L.P_IZ]
    h, d, zc, cx, cy = p[L.P_H], p[L.P_D], p[L.P_ZC], p[L.P_CX], p[L.P_CY]
    ke, kt, res, jm, bm, cm, vmax = (p[L.P_KE], p[L.P_KT], p[L.P_RES], p[L.P_JM], p[L.P_BM],
                                      p[L.P_CM], p[L.P_VMAX])
    kp, ki, tc = p[L.P_KP], p[L.P_KI], p[L.P_TC]
    n_tick = int(p[L.P_N_TICK])
    n_noise = int(p[L.P_N_NOISE])
    noise = p[L.P_NOISE]
    lock = p[L.P_PHASE_LOCK] != 0.0
    lo, hi = p[L.P_LO], p[L.P_HI]
    reverse = p[L.P_REVERSE] != 0.0
    max_sweeps = int(p[L.P_MAX_SWEEPS])
    tol = p[L.P_TOL]
    stick = p[L.P_STICK] != 0.0
    margin2 = p[L.P_JACOBI_MARGIN] * p[L.P_JACOBI_MARGIN]
    lxa, lya, lxb, lyb = p[L.P_LXA], p[L.P_LYA], p[L.P_LXB], p[L.P_LYB]
    lxc, lyc = p[L.P_LXC], p[L.P_LYC]
    mua, mub, muc = p[L.P_MUA], p[L.P_MUB], p[L.P_MUC]
    inv_wa, inv_wb, inv_wc = p[L.P_INV_WA], p[L.P_INV_WB], p[L.P_INV_WC]
    g00, g01, g02 = p[L.P_G00], p[L.P_G01], p[L.P_G02]
    g10, g11, g12 = p[L.P_G10], p[L.P_G11], p[L.P_G12]
    g20, g21, g22 = p[L.P_G20], p[L.P_G21], p[L.P_G22]
    mr = m * p[L.P_R]
    mg = m * g
    mgr = mg * p[L.P_R]
    mpg = mp * g
    zcmp = zc * mp
    inv_mp = 1.0 / mp
    inv_iz = 1.0 / iz
    inv_res = 1.0 / res
    inv_jm = 1.0 / jm
    lever_d = d - cy       # y_D - c_y
    lever_e = -d - cy      # y_E - c_y
    # ---- command
    chi = command[L.C_CHI, r]
    heading = chi == chi   # NaN: follow the references
    cmd_d = command[L.C_REF_D, r]
    cmd_e = command[L.C_REF_E, r]
    w_t = command[L.C_W_TRANSLATE, r]
    w_r = command[L.C_W_ROTATE, r]
    # ---- state
    x, y, psi = state[L.S_X, r], state[L.S_Y, r], state[L.S_PSI, r]
    vx, vy, om = state[L.S_VX, r], state[L.S_VY, r], state[L.S_OMEGA, r]
    th_d, th_e = state[L.S_TH_D, r], state[L.S_TH_E, r]
    w_d, w_e = state[L.S_W_D, r], state[L.S_W_E, r]
    int_d, int_e = state[L.S_INT_D, r], state[L.S_INT_E, r]
    v_d, v_e = state[L.S_V_D, r], state[L.S_V_E, r]
    eps_d, eps_e = state[L.S_EPS_D, r], state[L.S_EPS_E, r]
    ref_d, ref_e = state[L.S_REF_D, r], state[L.S_REF_E, r]
    ax, ay = state[L.S_AX, r], state[L.S_AY, r]
    pax, pay = state[L.S_PAX, r], state[L.S_PAY, r]
    pbx, pby = state[L.S_PBX, r], state[L.S_PBY, r]
    pcx, pcy = state[L.S_PCX, r], state[L.S_PCY, r]
    na, nb, nc = state[L.S_NA, r], state[L.S_NB, r], state[L.S_NC, r]
    cd, sd = state[L.S_COS_D, r], state[L.S_SIN_D, r]
    ce, se = state[L.S_COS_E, r], state[L.S_SIN_E, r]
    cps, sps = state[L.S_COS_PSI, r], state[L.S_SIN_PSI, r]
    mode = istate[L.I_MODE, r]
    tick = istate[L.I_TICK, r]
    noise_left = istate[L.I_NOISE, r]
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
    unloaded_since = state[L.S_UNLOADED, r]
    quick = state[L.S_QUICK, r] != 0.0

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
                if mode == L.TRANSLATE:
                    if abs(e) > hi:
                        mode = L.ROTATE
                elif abs(e) < lo:
                    mode = L.TRANSLATE
                if mode == L.TRANSLATE:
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
                k = L.P_UA_EX
                nb, nc = leg_split(b0, b1, b2, p[k], p[k + 1], p[k + 2], p[k + 3])
                na = 0.0
            elif nb <= nc:
                k = L.P_UB_EX
                na, nc = leg_split(b0, b1, b2, p[k], p[k + 1], p[k + 2], p[k + 3])
                nb = 0.0
            else:
                k = L.P_UC_EX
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
                rec[rec_i, L.R_X, col] = x
                rec[rec_i, L.R_Y, col] = y
                rec[rec_i, L.R_PSI, col] = psi
                rec[rec_i, L.R_W_D, col] = w_d
                rec[rec_i, L.R_W_E, col] = w_e
                rec[rec_i, L.R_NA, col] = na
                rec[rec_i, L.R_NB, col] = nb
                rec[rec_i, L.R_NC, col] = nc
                rec[rec_i, L.R_UNLOADED, col] = unloaded_since
                rec_i += 1
                rec_left = rec_every
                unloaded_since = 0.0

    # ---- write back
    state[L.S_X, r], state[L.S_Y, r], state[L.S_PSI, r] = x, y, psi
    state[L.S_VX, r], state[L.S_VY, r], state[L.S_OMEGA, r] = vx, vy, om
    state[L.S_TH_D, r], state[L.S_TH_E, r] = th_d, th_e
    state[L.S_W_D, r], state[L.S_W_E, r] = w_d, w_e
    state[L.S_INT_D, r], state[L.S_INT_E, r] = int_d, int_e
    state[L.S_V_D, r], state[L.S_V_E, r] = v_d, v_e
    state[L.S_EPS_D, r], state[L.S_EPS_E, r] = eps_d, eps_e
    state[L.S_REF_D, r], state[L.S_REF_E, r] = ref_d, ref_e
    state[L.S_AX, r], state[L.S_AY, r] = ax, ay
    state[L.S_PAX, r], state[L.S_PAY, r] = pax, pay
    state[L.S_PBX, r], state[L.S_PBY, r] = pbx, pby
    state[L.S_PCX, r], state[L.S_PCY, r] = pcx, pcy
    state[L.S_NA, r], state[L.S_NB, r], state[L.S_NC, r] = na, nb, nc
    state[L.S_COS_D, r], state[L.S_SIN_D, r] = cd, sd
    state[L.S_COS_E, r], state[L.S_SIN_E, r] = ce, se
    state[L.S_COS_PSI, r], state[L.S_SIN_PSI, r] = cps, sps
    state[L.S_UNLOADED, r] = unloaded_since
    state[L.S_QUICK, r] = 1.0 if quick else 0.0
    istate[L.I_MODE, r] = mode
    istate[L.I_TICK, r] = tick
    istate[L.I_NOISE, r] = noise_left
    diag[L.D_STEPS, r] += steps
    diag[L.D_UNLOADED, r] += n_unloaded
    diag[L.D_HOP, r] += n_hop
    diag[L.D_SWEEPS, r] += n_sweeps
    diag[L.D_SWEEP_CAP, r] += n_cap
    diag[L.D_STICK, r] += n_stick
    diag[L.D_JACOBI, r] += n_jacobi


@njit(**JIT)
def advance_serial(p, state, istate, rng, command, active, steps, diag, rec, rec_col,
                   rec_first, rec_every):
    """``advance`` on the calling thread (small batches: a parallel launch can cost more
    than the work, milliseconds when the other cores are busy)."""
    for r in range(state.shape[1]):
        if active[r]:
            advance_robot(p, state, istate, rng, command, r, steps, diag, rec, rec_col[r],
                          rec_first, rec_every)


@njit(**PARALLEL_JIT)
def advance(p, state, istate, rng, command, active, steps, diag, rec, rec_col, rec_first,
            rec_every):
    """Advance every robot r with active[r] by ``steps`` steps (prange over robots); robot
    r is sampled into rec[:, :, rec_col[r]] unless rec_col[r] < 0 (see advance_robot)."""
    for r in prange(state.shape[1]):
        if active[r]:
            advance_robot(p, state, istate, rng, command, r, steps, diag, rec, rec_col[r],
                          rec_first, rec_every)
