/* Tight single-threaded C port of minibots.physics.dynamics.advance_robot (the serial
 * integration loop of one robot, physics.md sections 2.2-2.8, 4), with the inlined
 * helpers it calls (wrap_angle, pi_tick, motor_step, cos_sinc/cos_sin/rotate/
 * advance_angle, lock_sign_of, stick_impulses, clip_disk, warm_start, contact,
 * jacobi_check, leg_split); the xoshiro256** uniform of minibots/kernels/rng.py is in common.h.
 * Every arithmetic operation is written in the same order as the numba code, so the
 * results are bit-identical to numba's (compare_physics.py checks this).
 *
 * Covered: heading control and reference following (chi NaN), speed noise on or off,
 * phase-locked or free phase, reverse driving, the stick test, the Jacobi check, PGS,
 * leg unloading and hops. Not covered: trajectory recording (numba's col >= 0 path);
 * this port always runs as col = -1.
 *
 * The inputs (packed params p, each robot's state / istate column, rng state and command
 * column) come from the dump written by compare_physics.py, as text lines
 * `NAME COUNT v1 v2 ...` with floats in C99 hex (exact). The robots of the dump are
 * advanced one after the other, each by STEPS steps, on the calling thread.
 *
 * usage: ./physics DUMP.txt STEPS [OUT.bin]
 * OUT.bin (raw, native endianness): for each robot, state float64[S_COUNT], then for
 * each robot istate int64[I_COUNT], rng uint64[4], diag int64[D_COUNT] (the counters
 * of this call only).
 *
 * Build: gcc -O3 -march=native -ffp-contract=off -o physics physics.c -lm
 * (-ffp-contract=off is required for bit-identity: GNU C mode otherwise fuses a * b + c
 *  into FMA instructions, which numba/LLVM without fastmath does not do.)
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "common.h"

/* ---- buffer indices (minibots/physics/layout.py) ---- */
enum {
    S_X, S_Y, S_PSI, S_VX, S_VY, S_OMEGA, S_TH_D, S_TH_E, S_W_D, S_W_E, S_INT_D, S_INT_E,
    S_V_D, S_V_E, S_EPS_D, S_EPS_E, S_REF_D, S_REF_E, S_AX, S_AY, S_PAX, S_PAY, S_PBX,
    S_PBY, S_PCX, S_PCY, S_NA, S_NB, S_NC, S_COS_D, S_SIN_D, S_COS_E, S_SIN_E, S_COS_PSI,
    S_SIN_PSI, S_UNLOADED, S_QUICK, S_COUNT
};
enum { I_MODE, I_TICK, I_NOISE, I_COUNT };
enum { TRANSLATE, ROTATE };
enum { C_REF_D, C_REF_E, C_CHI, C_W_TRANSLATE, C_W_ROTATE, C_COUNT };
enum { D_STEPS, D_UNLOADED, D_HOP, D_SWEEPS, D_SWEEP_CAP, D_STICK, D_JACOBI, D_COUNT };
enum {
    P_DT, P_M, P_R, P_G, P_MP, P_H, P_D, P_ZC, P_CX, P_CY, P_IZ, P_KE, P_KT, P_RES, P_JM,
    P_BM, P_CM, P_VMAX, P_KP, P_KI, P_TC, P_N_TICK, P_N_NOISE, P_NOISE, P_PHASE_LOCK, P_LO,
    P_HI, P_REVERSE, P_MAX_SWEEPS, P_TOL, P_LXA, P_LYA, P_LXB, P_LYB, P_LXC, P_LYC, P_MUA,
    P_MUB, P_MUC, P_INV_WA, P_INV_WB, P_INV_WC, P_G00, P_G01, P_G02, P_G10, P_G11, P_G12,
    P_G20, P_G21, P_G22, P_UA_EX, P_UA_EY, P_UA_SJ, P_UA_INV, P_UB_EX, P_UB_EY, P_UB_SJ,
    P_UB_INV, P_UC_EX, P_UC_EY, P_UC_SJ, P_UC_INV, P_STICK, P_JACOBI_MARGIN, P_COUNT
};

/* ---- constants of dynamics.py (folded exactly as Python computes them) ---- */
#define PI 3.141592653589793
#define TWO_PI (2.0 * PI)
#define SLIP_EDGE (1.0 - 1e-9)
#define C2 (1.0 / 2.0)
#define C4 (1.0 / 24.0)
#define C6 (1.0 / 720.0)
#define C8 (1.0 / 40320.0)
#define C10 (1.0 / 3628800.0)
#define C12 (1.0 / 479001600.0)
#define S3 (1.0 / 6.0)
#define S5 (1.0 / 120.0)
#define S7 (1.0 / 5040.0)
#define S9 (1.0 / 362880.0)
#define S11 (1.0 / 39916800.0)
#define S13 (1.0 / 6227020800.0)
#define TINY_ANGLE2 (1e-3 * 1e-3)
#define SMALL_ANGLE2 (0.05 * 0.05)
#define LARGE_ANGLE2 (0.2 * 0.2)

/* ---- helpers of dynamics.py ---- */
static inline double max3(double a, double b, double c) {
    double m = a;            /* Python's max: the first of the largest */
    if (b > m) m = b;
    if (c > m) m = c;
    return m;
}

static inline double wrap_angle(double a) { return a - TWO_PI * floor((a + PI) / TWO_PI); }

/* held voltage *v and new integrator *integ_out */
static inline void pi_tick(double ref, double eps, double w, double integ, double ke, double kt,
                           double res, double bm, double cm, double kp, double ki, double vmax,
                           double tc, double *v_out, double *integ_out) {
    if (ref == 0.0) { *v_out = 0.0; *integ_out = 0.0; return; }
    double target = ref * (1.0 + eps);
    double e = target - w;
    double sign = target > 0.0 ? 1.0 : -1.0;
    double v = ke * target + res * (bm * target + cm * sign) / kt + kp * e + ki * integ;
    if (v > vmax) { *v_out = vmax; *integ_out = integ; return; }
    if (v < -vmax) { *v_out = -vmax; *integ_out = integ; return; }
    *v_out = v;
    *integ_out = integ + e * tc;
}

/* (alpha, new speed) of one motor over one step */
static inline void motor_step(double v, double w, double sin_th, double ke, double kt,
                              double inv_res, double bm, double cm, double inv_jm, double mgr,
                              double dt, double inv_dt, double *alpha_out, double *w_out) {
    double tau = kt * (v - ke * w) * inv_res - bm * w - mgr * sin_th;
    double alpha;
    if (w == 0.0) {
        if (fabs(tau) <= cm) { *alpha_out = 0.0; *w_out = 0.0; return; }
        alpha = (tau - copysign(cm, tau)) * inv_jm;
        *alpha_out = alpha;
        *w_out = alpha * dt;
        return;
    }
    if (w > 0.0) alpha = (tau - cm) * inv_jm;
    else alpha = (tau + cm) * inv_jm;
    double w_new = w + alpha * dt;
    if ((w_new > 0.0) != (w > 0.0) && fabs(tau) <= cm) {
        *alpha_out = -w * inv_dt;
        *w_out = 0.0;
        return;
    }
    *alpha_out = alpha;
    *w_out = w_new;
}

/* (cos, sin(delta) / delta) of a small angle */
static inline void cos_sinc(double delta, double *c, double *sinc) {
    double d2 = delta * delta;
    if (d2 < TINY_ANGLE2) {
        *c = 1.0 - d2 * (C2 - d2 * C4);
        *sinc = 1.0 - d2 * (S3 - d2 * S5);
    } else if (d2 < SMALL_ANGLE2) {
        *c = 1.0 - d2 * (C2 - d2 * (C4 - d2 * (C6 - d2 * C8)));
        *sinc = 1.0 - d2 * (S3 - d2 * (S5 - d2 * (S7 - d2 * S9)));
    } else if (d2 < LARGE_ANGLE2) {
        double d4 = d2 * d2;
        double d8 = d4 * d4;
        *c = (1.0 - C2 * d2) + d4 * (C4 - C6 * d2) + d8 * ((C8 - C10 * d2) + C12 * d4);
        *sinc = (1.0 - S3 * d2) + d4 * (S5 - S7 * d2) + d8 * ((S9 - S11 * d2) + S13 * d4);
    } else {
        *c = cos(delta);
        *sinc = sin(delta) / delta;
    }
}

static inline void cos_sin(double delta, double *c, double *s) {
    double sinc;
    cos_sinc(delta, c, &sinc);
    *s = delta * sinc;
}

/* theta + delta wrapped to [-pi, pi), with its rotated (cos, sin) */
static inline void advance_angle(double *th, double *c, double *s, double delta) {
    double t = *th + delta;
    if (t >= PI) t -= TWO_PI;
    else if (t < -PI) t += TWO_PI;
    *th = t;
    double cos_d, sin_d;
    cos_sin(delta, &cos_d, &sin_d);
    double c0 = *c, s0 = *s;
    *c = c0 * cos_d - s0 * sin_d;
    *s = s0 * cos_d + c0 * sin_d;
}

static inline double lock_sign_of(int lock, double ref_d, double ref_e) {
    if (lock && ref_d != 0.0 && fabs(ref_d) == fabs(ref_e))
        return (ref_d > 0.0) == (ref_e > 0.0) ? 1.0 : -1.0;
    return 0.0;
}

/* impulses that stop the body, if all three fit in their friction disks; q[6] */
static inline int stick_impulses(double vx, double vy, double om, double rax, double ray,
                                 double rbx, double rby, double rcx, double rcy, double lim_a,
                                 double lim_b, double lim_c, double mp, double iz, double *q) {
    double res_x = -mp * vx;
    double res_y = -mp * vy;
    double res_t = -iz * om;
    double inv_sum = 1.0 / (lim_a + lim_b + lim_c);
    double sx = lim_a * rax + lim_b * rbx + lim_c * rcx;
    double sy = lim_a * ray + lim_b * rby + lim_c * rcy;
    double s2 = (lim_a * (rax * rax + ray * ray) + lim_b * (rbx * rbx + rby * rby)
                 + lim_c * (rcx * rcx + rcy * rcy));
    double lam_t = (res_t + (sy * res_x - sx * res_y) * inv_sum)
                   / (s2 - (sx * sx + sy * sy) * inv_sum);
    double lam_x = (res_x + sy * lam_t) * inv_sum;
    double lam_y = (res_y - sx * lam_t) * inv_sum;
    q[0] = lim_a * (lam_x - ray * lam_t);
    q[1] = lim_a * (lam_y + rax * lam_t);
    q[2] = lim_b * (lam_x - rby * lam_t);
    q[3] = lim_b * (lam_y + rbx * lam_t);
    q[4] = lim_c * (lam_x - rcy * lam_t);
    q[5] = lim_c * (lam_y + rcx * lam_t);
    return q[0] * q[0] + q[1] * q[1] <= lim_a * lim_a && q[2] * q[2] + q[3] * q[3] <= lim_b * lim_b
           && q[4] * q[4] + q[5] * q[5] <= lim_c * lim_c;
}

/* (px, py) scaled into the disk of radius lim */
static inline void clip_disk(double px, double py, double lim, double *qx, double *qy) {
    double q2 = px * px + py * py;
    if (q2 > lim * lim) {
        double f = lim / sqrt(q2);
        *qx = px * f;
        *qy = py * f;
    } else {
        *qx = px;
        *qy = py;
    }
}

static inline void warm_start(double *px, double *py, double lim_old, double lim) {
    double q2 = *px * *px + *py * *py;
    if (q2 > 0.0 && (q2 > lim * lim || q2 >= SLIP_EDGE * (lim_old * lim_old))) {
        double f = lim / sqrt(q2);
        *px = *px * f;
        *py = *py * f;
    }
}

/* one PGS update of one leg: V, Omega and P updated in place, returns |dP|^2 */
static inline double contact(double *vx, double *vy, double *om, double *px, double *py,
                             double rx, double ry, double lim, double inv_w, double inv_mp,
                             double inv_iz) {
    double ux = *vx - *om * ry;
    double uy = *vy + *om * rx;
    double qx, qy;
    clip_disk(*px - ux * inv_w, *py - uy * inv_w, lim, &qx, &qy);
    double dx = qx - *px;
    double dy = qy - *py;
    *vx = *vx + dx * inv_mp;
    *vy = *vy + dy * inv_mp;
    *om = *om + (rx * dy - ry * dx) * inv_iz;
    *px = qx;
    *py = qy;
    return dx * dx + dy * dy;
}

static inline void leg_split(double b0, double b1, double b2, double ex, double ey, double sj,
                             double inv, double *nj_out, double *nl_out) {
    double nl = (ex * b2 + ey * b1 - sj * b0) * inv;
    double nj = b0 - nl;
    if (nj < 0.0) { *nj_out = 0.0; *nl_out = b0; return; }
    if (nl < 0.0) { *nj_out = b0; *nl_out = 0.0; return; }
    *nj_out = nj;
    *nl_out = nl;
}

/* ---- advance_robot (col = -1: no recording) ----
 * st: the robot's state column (S_COUNT), ist: its istate column (I_COUNT), s: its rng,
 * cmd: its command column (C_COUNT), diag: its counters (D_COUNT, accumulated). */
static void advance_robot(const double *p, double *st, int64_t *ist, rng_t *s,
                          const double *cmd, long steps, int64_t *diag) {
    /* ---- parameters */
    const double dt = p[P_DT];
    const double inv_dt = 1.0 / dt;
    const double m = p[P_M], g = p[P_G], mp = p[P_MP], iz = p[P_IZ];
    const double h = p[P_H], d = p[P_D], zc = p[P_ZC], cx = p[P_CX], cy = p[P_CY];
    const double ke = p[P_KE], kt = p[P_KT], res = p[P_RES], jm = p[P_JM], bm = p[P_BM],
                 cm = p[P_CM], vmax = p[P_VMAX];
    const double kp = p[P_KP], ki = p[P_KI], tc = p[P_TC];
    const int64_t n_tick = (int64_t)p[P_N_TICK];
    const int64_t n_noise = (int64_t)p[P_N_NOISE];
    const double noise = p[P_NOISE];
    const int lock = p[P_PHASE_LOCK] != 0.0;
    const double lo = p[P_LO], hi = p[P_HI];
    const int reverse = p[P_REVERSE] != 0.0;
    const int64_t max_sweeps = (int64_t)p[P_MAX_SWEEPS];
    const double tol = p[P_TOL];
    const int stick = p[P_STICK] != 0.0;
    const double margin2 = p[P_JACOBI_MARGIN] * p[P_JACOBI_MARGIN];
    const double lxa = p[P_LXA], lya = p[P_LYA], lxb = p[P_LXB], lyb = p[P_LYB],
                 lxc = p[P_LXC], lyc = p[P_LYC];
    const double mua = p[P_MUA], mub = p[P_MUB], muc = p[P_MUC];
    const double inv_wa = p[P_INV_WA], inv_wb = p[P_INV_WB], inv_wc = p[P_INV_WC];
    const double g00 = p[P_G00], g01 = p[P_G01], g02 = p[P_G02];
    const double g10 = p[P_G10], g11 = p[P_G11], g12 = p[P_G12];
    const double g20 = p[P_G20], g21 = p[P_G21], g22 = p[P_G22];
    const double mr = m * p[P_R];
    const double mg = m * g;
    const double mgr = mg * p[P_R];
    const double mpg = mp * g;
    const double zcmp = zc * mp;
    const double inv_mp = 1.0 / mp;
    const double inv_iz = 1.0 / iz;
    const double inv_res = 1.0 / res;
    const double inv_jm = 1.0 / jm;
    const double lever_d = d - cy;
    const double lever_e = -d - cy;
    /* ---- command */
    const double chi = cmd[C_CHI];
    const int heading = chi == chi;   /* NaN: follow the references */
    const double cmd_d = cmd[C_REF_D], cmd_e = cmd[C_REF_E];
    const double w_t = cmd[C_W_TRANSLATE], w_r = cmd[C_W_ROTATE];
    /* ---- state */
    double x = st[S_X], y = st[S_Y], psi = st[S_PSI];
    double vx = st[S_VX], vy = st[S_VY], om = st[S_OMEGA];
    double th_d = st[S_TH_D], th_e = st[S_TH_E];
    double w_d = st[S_W_D], w_e = st[S_W_E];
    double int_d = st[S_INT_D], int_e = st[S_INT_E];
    double v_d = st[S_V_D], v_e = st[S_V_E];
    double eps_d = st[S_EPS_D], eps_e = st[S_EPS_E];
    double ref_d = st[S_REF_D], ref_e = st[S_REF_E];
    double ax = st[S_AX], ay = st[S_AY];
    double pax = st[S_PAX], pay = st[S_PAY];
    double pbx = st[S_PBX], pby = st[S_PBY];
    double pcx = st[S_PCX], pcy = st[S_PCY];
    double na = st[S_NA], nb = st[S_NB], nc = st[S_NC];
    double cd = st[S_COS_D], sd = st[S_SIN_D];
    double ce = st[S_COS_E], se = st[S_SIN_E];
    double cps = st[S_COS_PSI], sps = st[S_SIN_PSI];
    int64_t mode = ist[I_MODE];
    int64_t tick = ist[I_TICK];
    int64_t noise_left = ist[I_NOISE];
    double lock_sign = lock_sign_of(lock, ref_d, ref_e);
    int64_t n_unloaded = 0, n_hop = 0, n_sweeps = 0, n_cap = 0, n_stick = 0, n_jacobi = 0;
    double unloaded_since = st[S_UNLOADED];
    int quick = st[S_QUICK] != 0.0;

    for (long step = 0; step < steps; step++) {
        /* ---- 1. control tick: heading logic, noise, PI; cos/sin re-set from the angles */
        if (tick == 0) {
            tick = n_tick;
            if (heading) {
                double e = wrap_angle(chi - psi);
                int back = 0;
                if (reverse) {
                    double e_back = wrap_angle(chi + PI - psi);
                    if (fabs(e_back) < fabs(e)) { e = e_back; back = 1; }
                }
                if (mode == TRANSLATE) {
                    if (fabs(e) > hi) mode = ROTATE;
                } else if (fabs(e) < lo) {
                    mode = TRANSLATE;
                }
                if (mode == TRANSLATE) {
                    if (back) { ref_d = -w_t; ref_e = w_t; }
                    else { ref_d = w_t; ref_e = -w_t; }
                } else if (e > 0.0) {
                    ref_d = -w_r; ref_e = -w_r;      /* CCW */
                } else {
                    ref_d = w_r; ref_e = w_r;        /* CW */
                }
            } else {
                ref_d = cmd_d;
                ref_e = cmd_e;
            }
            if (noise_left == 0) {
                noise_left = n_noise;
                if (noise > 0.0) {
                    eps_d = noise * (2.0 * uniform(s) - 1.0);
                    eps_e = noise * (2.0 * uniform(s) - 1.0);
                } else {
                    eps_d = 0.0;
                    eps_e = 0.0;
                }
            }
            noise_left -= 1;
            pi_tick(ref_d, eps_d, w_d, int_d, ke, kt, res, bm, cm, kp, ki, vmax, tc, &v_d, &int_d);
            pi_tick(ref_e, eps_e, w_e, int_e, ke, kt, res, bm, cm, kp, ki, vmax, tc, &v_e, &int_e);
            lock_sign = lock_sign_of(lock, ref_d, ref_e);
            cd = cos(th_d);
            sd = sin(th_d);
            ce = cos(th_e);
            se = sin(th_e);
            cps = cos(psi);
            sps = sin(psi);
        }
        tick -= 1;

        /* ---- 2. motors and eccentric loads (sigma_D = -1, sigma_E = +1) */
        double al_d, wn_d, al_e, wn_e;
        motor_step(v_d, w_d, sd, ke, kt, inv_res, bm, cm, inv_jm, mgr, dt, inv_dt, &al_d, &wn_d);
        motor_step(v_e, w_e, se, ke, kt, inv_res, bm, cm, inv_jm, mgr, dt, inv_dt, &al_e, &wn_e);
        double wd2 = w_d * w_d;
        double we2 = w_e * w_e;
        double fx_d = -mr * (al_d * cd - wd2 * sd);
        double fz_d = -mg - mr * (wd2 * cd + al_d * sd);
        double ny_d = jm * al_d + mgr * sd;
        double fx_e = mr * (al_e * ce - we2 * se);
        double fz_e = -mg - mr * (we2 * ce + al_e * se);
        double ny_e = -(jm * al_e + mgr * se);
        w_d = wn_d;
        w_e = wn_e;
        advance_angle(&th_d, &cd, &sd, w_d * dt);
        if (lock_sign != 0.0) {
            th_e = lock_sign * th_d;
            ce = cd;
            se = lock_sign * sd;
        } else {
            advance_angle(&th_e, &ce, &se, w_e * dt);
        }

        /* ---- 3. leg loads: G N = b (moments about the body origin on the ground) */
        double na0 = na, nb0 = nb, nc0 = nc;
        double b0 = mpg - fz_d - fz_e;
        double b1 = -d * fz_d + d * fz_e + mpg * cy - zcmp * ay;
        double b2 = h * (fx_d + fx_e) + ny_d + ny_e + mpg * cx - zcmp * ax;
        na = g00 * b0 + g01 * b1 + g02 * b2;
        nb = g10 * b0 + g11 * b1 + g12 * b2;
        nc = g20 * b0 + g21 * b1 + g22 * b2;
        if (b0 <= 0.0) {
            na = 0.0;
            nb = 0.0;
            nc = 0.0;
            n_hop += 1;
            unloaded_since = 1.0;
        } else if (na < 0.0 || nb < 0.0 || nc < 0.0) {
            n_unloaded += 1;
            unloaded_since = 1.0;
            if (na <= nb && na <= nc) {
                const double *k = p + P_UA_EX;
                leg_split(b0, b1, b2, k[0], k[1], k[2], k[3], &nb, &nc);
                na = 0.0;
            } else if (nb <= nc) {
                const double *k = p + P_UB_EX;
                leg_split(b0, b1, b2, k[0], k[1], k[2], k[3], &na, &nc);
                nb = 0.0;
            } else {
                const double *k = p + P_UC_EX;
                leg_split(b0, b1, b2, k[0], k[1], k[2], k[3], &na, &nb);
                nc = 0.0;
            }
        }

        /* ---- 4. free twist, then the friction impulses */
        double fxb = fx_d + fx_e;
        double tau = -(lever_d * fx_d + lever_e * fx_e);
        double vx0 = vx;
        double vy0 = vy;
        vx += dt * cps * fxb * inv_mp;
        vy += dt * sps * fxb * inv_mp;
        om += dt * tau * inv_iz;
        double rax = cps * lxa - sps * lya;
        double ray = sps * lxa + cps * lya;
        double rbx = cps * lxb - sps * lyb;
        double rby = sps * lxb + cps * lyb;
        double rcx = cps * lxc - sps * lyc;
        double rcy = sps * lxc + cps * lyc;
        double lim_a = mua * na * dt;
        double lim_b = mub * nb * dt;
        double lim_c = muc * nc * dt;
        double lim_sum = lim_a + lim_b + lim_c;
        warm_start(&pax, &pay, mua * na0 * dt, lim_a);
        warm_start(&pbx, &pby, mub * nb0 * dt, lim_b);
        warm_start(&pcx, &pcy, muc * nc0 * dt, lim_c);
        int stuck = 0;
        /* Stopping the body takes a total impulse M_p |V|, at most sum_k lim_k. */
        if (stick && lim_sum > 0.0 && mp * mp * (vx * vx + vy * vy) <= lim_sum * lim_sum) {
            double q[6];
            stuck = stick_impulses(vx, vy, om, rax, ray, rbx, rby, rcx, rcy, lim_a, lim_b,
                                   lim_c, mp, iz, q);
            if (stuck) {
                n_stick += 1;
                pax = q[0]; pay = q[1]; pbx = q[2]; pby = q[3]; pcx = q[4]; pcy = q[5];
                vx = 0.0;
                vy = 0.0;
                om = 0.0;
            }
        }
        if (!stuck) {
            vx += (pax + pbx + pcx) * inv_mp;
            vy += (pay + pby + pcy) * inv_mp;
            om += ((rax * pay - ray * pax) + (rbx * pby - rby * pbx)
                   + (rcx * pcy - rcy * pcx)) * inv_iz;
            if (lim_sum > 0.0) {
                double lim_max = max3(lim_a, lim_b, lim_c);
                double tol2 = (tol * lim_max) * (tol * lim_max);
                int converged = 0;
                int64_t sweeps0 = n_sweeps;
                if (quick) {
                    /* jacobi_check: the three contact updates from the same twist */
                    double bound2 = tol2 * margin2;
                    double qax, qay, qbx, qby, qcx, qcy;
                    clip_disk(pax - (vx - om * ray) * inv_wa, pay - (vy + om * rax) * inv_wa,
                              lim_a, &qax, &qay);
                    clip_disk(pbx - (vx - om * rby) * inv_wb, pby - (vy + om * rbx) * inv_wb,
                              lim_b, &qbx, &qby);
                    clip_disk(pcx - (vx - om * rcy) * inv_wc, pcy - (vy + om * rcx) * inv_wc,
                              lim_c, &qcx, &qcy);
                    double dax = qax - pax, day = qay - pay;
                    double dbx = qbx - pbx, dby = qby - pby;
                    double dcx = qcx - pcx, dcy = qcy - pcy;
                    converged = max3(dax * dax + day * day, dbx * dbx + dby * dby,
                                     dcx * dcx + dcy * dcy) < bound2;
                    if (converged) {
                        n_sweeps += 1;
                        n_jacobi += 1;
                        vx += (dax + dbx + dcx) * inv_mp;
                        vy += (day + dby + dcy) * inv_mp;
                        om += ((rax * day - ray * dax) + (rbx * dby - rby * dbx)
                               + (rcx * dcy - rcy * dcx)) * inv_iz;
                        pax = qax; pay = qay; pbx = qbx; pby = qby; pcx = qcx; pcy = qcy;
                    }
                }
                if (!converged) {
                    for (int64_t sweep = 0; sweep < max_sweeps; sweep++) {
                        double da = contact(&vx, &vy, &om, &pax, &pay, rax, ray, lim_a, inv_wa,
                                            inv_mp, inv_iz);
                        double db = contact(&vx, &vy, &om, &pbx, &pby, rbx, rby, lim_b, inv_wb,
                                            inv_mp, inv_iz);
                        double dc = contact(&vx, &vy, &om, &pcx, &pcy, rcx, rcy, lim_c, inv_wc,
                                            inv_mp, inv_iz);
                        n_sweeps += 1;
                        if (max3(da, db, dc) < tol2) {
                            converged = 1;
                            break;
                        }
                    }
                }
                if (!converged) n_cap += 1;
                quick = n_sweeps - sweeps0 <= 1;
            } else {
                quick = 1;
            }
        } else {
            quick = 1;
        }

        /* ---- 5. pose; body-frame acceleration for the next step's tilt terms */
        x += vx * dt;
        y += vy * dt;
        double axw = (vx - vx0) * inv_dt;
        double ayw = (vy - vy0) * inv_dt;
        ax = cps * axw + sps * ayw;
        ay = -sps * axw + cps * ayw;
        double dpsi = om * dt;
        psi += dpsi;
        double cos_d, sin_d;
        cos_sin(dpsi, &cos_d, &sin_d);
        double t0, t1;
        t0 = cps * cos_d - sps * sin_d; t1 = sps * cos_d + cps * sin_d; cps = t0; sps = t1;
        /* the impulses turn with the body: the next warm start in the body's own frame */
        t0 = pax * cos_d - pay * sin_d; t1 = pay * cos_d + pax * sin_d; pax = t0; pay = t1;
        t0 = pbx * cos_d - pby * sin_d; t1 = pby * cos_d + pbx * sin_d; pbx = t0; pby = t1;
        t0 = pcx * cos_d - pcy * sin_d; t1 = pcy * cos_d + pcx * sin_d; pcx = t0; pcy = t1;
    }

    /* ---- write back */
    st[S_X] = x; st[S_Y] = y; st[S_PSI] = psi;
    st[S_VX] = vx; st[S_VY] = vy; st[S_OMEGA] = om;
    st[S_TH_D] = th_d; st[S_TH_E] = th_e;
    st[S_W_D] = w_d; st[S_W_E] = w_e;
    st[S_INT_D] = int_d; st[S_INT_E] = int_e;
    st[S_V_D] = v_d; st[S_V_E] = v_e;
    st[S_EPS_D] = eps_d; st[S_EPS_E] = eps_e;
    st[S_REF_D] = ref_d; st[S_REF_E] = ref_e;
    st[S_AX] = ax; st[S_AY] = ay;
    st[S_PAX] = pax; st[S_PAY] = pay;
    st[S_PBX] = pbx; st[S_PBY] = pby;
    st[S_PCX] = pcx; st[S_PCY] = pcy;
    st[S_NA] = na; st[S_NB] = nb; st[S_NC] = nc;
    st[S_COS_D] = cd; st[S_SIN_D] = sd;
    st[S_COS_E] = ce; st[S_SIN_E] = se;
    st[S_COS_PSI] = cps; st[S_SIN_PSI] = sps;
    st[S_UNLOADED] = unloaded_since;
    st[S_QUICK] = quick ? 1.0 : 0.0;
    ist[I_MODE] = mode;
    ist[I_TICK] = tick;
    ist[I_NOISE] = noise_left;
    diag[D_STEPS] += steps;
    diag[D_UNLOADED] += n_unloaded;
    diag[D_HOP] += n_hop;
    diag[D_SWEEPS] += n_sweeps;
    diag[D_SWEEP_CAP] += n_cap;
    diag[D_STICK] += n_stick;
    diag[D_JACOBI] += n_jacobi;
}

int main(int argc, char **argv) {
    if (argc < 3) { fprintf(stderr, "usage: %s DUMP.txt STEPS [OUT.bin]\n", argv[0]); return 2; }
    read_dump(argv[1]);
    long steps = strtol(argv[2], NULL, 10);
    if (geti("S_COUNT") != S_COUNT || geti("I_COUNT") != I_COUNT || geti("C_COUNT") != C_COUNT
        || geti("D_COUNT") != D_COUNT || geti("P_COUNT") != P_COUNT) {
        fprintf(stderr, "buffer layout differs from layout.py\n");
        return 1;
    }
    long n = geti("robots");
    double p[P_COUNT];
    getd_array("p", P_COUNT, p);
    /* robot-major copies: robot k's columns are contiguous */
    double *state = malloc(sizeof(double) * S_COUNT * n);
    int64_t *istate = malloc(sizeof(int64_t) * I_COUNT * n);
    uint64_t *rngw = malloc(sizeof(uint64_t) * 4 * n);
    double *command = malloc(sizeof(double) * C_COUNT * n);
    int64_t *diag = calloc(D_COUNT * n, sizeof(int64_t));
    getd_array("state", S_COUNT * n, state);
    geti_array("istate", I_COUNT * n, istate);
    getu_array("rng", 4 * n, rngw);
    getd_array("command", C_COUNT * n, command);
    rng_t *rng = malloc(sizeof(rng_t) * n);
    for (long k = 0; k < n; k++)
        rng[k] = (rng_t){rngw[4 * k], rngw[4 * k + 1], rngw[4 * k + 2], rngw[4 * k + 3]};

    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 0; k < n; k++)
        advance_robot(p, state + S_COUNT * k, istate + I_COUNT * k, &rng[k],
                      command + C_COUNT * k, steps, diag + D_COUNT * k);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double sec = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);

    long sweeps = 0;
    for (long k = 0; k < n; k++) sweeps += diag[D_COUNT * k + D_SWEEPS];
    printf("robots %ld steps %ld sweeps/step %.3f\n", n, steps, (double)sweeps / (n * steps));
    printf("seconds %.4f M robot-substeps/s %.2f ns/robot-substep %.2f\n", sec,
           n * steps / sec / 1e6, sec * 1e9 / (n * steps));
    if (argc > 3) {
        FILE *f = fopen(argv[3], "wb");
        if (!f) { perror(argv[3]); return 1; }
        for (long k = 0; k < n; k++) {
            rngw[4 * k] = rng[k].s0; rngw[4 * k + 1] = rng[k].s1;
            rngw[4 * k + 2] = rng[k].s2; rngw[4 * k + 3] = rng[k].s3;
        }
        fwrite(state, sizeof(double), S_COUNT * n, f);
        fwrite(istate, sizeof(int64_t), I_COUNT * n, f);
        fwrite(rngw, sizeof(uint64_t), 4 * n, f);
        fwrite(diag, sizeof(int64_t), D_COUNT * n, f);
        fclose(f);
    }
    return 0;
}
