"""The plain-Python twin of the integration step: slow, obvious, one robot at a time.

Not used by the simulator. It writes the equations of physics.md sections 2 and 4 out
once more with NumPy vectors and the ``math`` module, in the order of section 2.7, so
that the tests can compare it with the numba kernel (they agree to rounding: the same
operations in the same order) and ``minibots bench`` can quote the speed-up.
State is a dict keyed by layout.STATE_NAMES (plus 'mode', 'tick', 'noise_left').
"""

from __future__ import annotations

import math

import numpy as np

from ..kernels.rng import uniform
from .. import layout as L

def robot_dict(state: np.ndarray, istate: np.ndarray, r: int) -> dict:
    """Robot r of a batch's buffers as a twin state dict."""
    d = {name: float(state[i, r]) for i, name in enumerate(L.STATE_NAMES)}
    d.update(mode=int(istate[L.I_MODE, r]), tick=int(istate[L.I_TICK, r]),
             noise_left=int(istate[L.I_NOISE, r]))
    return d


def wrap(a: float) -> float:
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


def _pi(ref, eps, w, integ, p):
    """Section 4.1: returns (V, I)."""
    if ref == 0.0:
        return 0.0, 0.0
    target = ref * (1.0 + eps)
    e = target - w
    sign = 1.0 if target > 0.0 else -1.0
    v = (p["ke"] * target + p["res"] * (p["bm"] * target + p["cm"] * sign) / p["kt"]
         + p["kp"] * e + p["ki"] * integ)
    if abs(v) > p["vmax"]:
        return math.copysign(p["vmax"], v), integ
    return v, integ + e * p["tc"]


def _motor(v, w, sin_th, p):
    """Section 2.3: returns (alpha, new omega)."""
    dt, cm = p["dt"], p["cm"]
    inv_res, inv_jm = 1.0 / p["res"], 1.0 / p["jm"]
    tau = p["kt"] * (v - p["ke"] * w) * inv_res - p["bm"] * w - p["m"] * p["g"] * p["r"] * sin_th
    if w == 0.0:
        if abs(tau) <= cm:
            return 0.0, 0.0
        alpha = (tau - math.copysign(cm, tau)) * inv_jm
        return alpha, alpha * dt
    alpha = (tau - math.copysign(cm, w)) * inv_jm
    w_new = w + alpha * dt
    if (w_new > 0.0) != (w > 0.0) and abs(tau) <= cm:
        return -w * (1.0 / dt), 0.0
    return alpha, w_new


def _rotate(c, s, delta):
    """(cos, sin) of angle + delta from (cos, sin) of angle (series for small delta)."""
    d2 = delta * delta
    if d2 < 1e-3 * 1e-3:
        cos_d = 1.0 - d2 * (1 / 2 - d2 * (1 / 24))
        sin_d = delta * (1.0 - d2 * (1 / 6 - d2 * (1 / 120)))
    elif d2 < 0.05 * 0.05:
        cos_d = 1.0 - d2 * (1 / 2 - d2 * (1 / 24 - d2 * (1 / 720 - d2 * (1 / 40320))))
        sin_d = delta * (1.0 - d2 * (1 / 6 - d2 * (1 / 120 - d2 * (1 / 5040 - d2 * (1 / 362880)))))
    else:
        cos_d, sin_d = math.cos(delta), math.sin(delta)
    return c * cos_d - s * sin_d, s * cos_d + c * sin_d


def _clip(P, lim):
    n2 = P[0] * P[0] + P[1] * P[1]
    if n2 > lim * lim:
        return P * (lim / math.sqrt(n2))
    return P


def _warm(P, lim_old, lim):
    """Clip to the new disk; a leg that slipped (on its old disk's edge) goes to the new edge."""
    n2 = P[0] * P[0] + P[1] * P[1]
    if n2 > 0.0 and (n2 > lim * lim or n2 >= (1.0 - 1e-9) * (lim_old * lim_old)):
        return P * (lim / math.sqrt(n2))
    return P


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def step(s: dict, p: dict, command: np.ndarray, rng: np.ndarray) -> None:
    """Advance the twin state ``s`` by one step in place (rng: the robot's uint64[4])."""
    dt, m, r, g, mp, iz = p["dt"], p["m"], p["r"], p["g"], p["mp"], p["iz"]
    inv_mp, inv_iz = 1.0 / mp, 1.0 / iz   # the kernel multiplies by these, so do we
    # 1. control tick
    if s["tick"] == 0:
        s["tick"] = int(p["n_tick"])
        chi = command[L.C_CHI]
        if math.isnan(chi):
            s["ref_D"], s["ref_E"] = command[L.C_REF_D], command[L.C_REF_E]
        else:
            e, back = wrap(chi - s["psi"]), False
            if p["reverse"]:
                e_back = wrap(chi + math.pi - s["psi"])
                if abs(e_back) < abs(e):
                    e, back = e_back, True
            if s["mode"] == L.TRANSLATE and abs(e) > p["hi"]:
                s["mode"] = L.ROTATE
            elif s["mode"] == L.ROTATE and abs(e) < p["lo"]:
                s["mode"] = L.TRANSLATE
            wt, wr = command[L.C_W_TRANSLATE], command[L.C_W_ROTATE]
            if s["mode"] == L.TRANSLATE:
                s["ref_D"], s["ref_E"] = (-wt, wt) if back else (wt, -wt)
            else:
                s["ref_D"], s["ref_E"] = (-wr, -wr) if e > 0.0 else (wr, wr)
        if s["noise_left"] == 0:
            s["noise_left"] = int(p["n_noise"])
            if p["noise"] > 0.0:
                s["eps_D"] = p["noise"] * (2.0 * uniform(rng) - 1.0)
                s["eps_E"] = p["noise"] * (2.0 * uniform(rng) - 1.0)
            else:
                s["eps_D"] = s["eps_E"] = 0.0
        s["noise_left"] -= 1
        s["V_D"], s["I_D"] = _pi(s["ref_D"], s["eps_D"], s["omega_D"], s["I_D"], p)
        s["V_E"], s["I_E"] = _pi(s["ref_E"], s["eps_E"], s["omega_E"], s["I_E"], p)
        for i in ("D", "E"):   # cos/sin kept with the angles: exact at every tick
            s[f"cos_{i}"], s[f"sin_{i}"] = math.cos(s[f"theta_{i}"]), math.sin(s[f"theta_{i}"])
        s["cos_psi"], s["sin_psi"] = math.cos(s["psi"]), math.sin(s["psi"])
    s["tick"] -= 1
    lock = (p["phase_lock"] and s["ref_D"] != 0.0 and abs(s["ref_D"]) == abs(s["ref_E"]))

    # 2. motors and eccentric loads, sigma_D = -1, sigma_E = +1 (section 2.2)
    loads = {}
    for i, sigma in (("D", -1.0), ("E", 1.0)):
        w, cos_th, sin_th = s[f"omega_{i}"], s[f"cos_{i}"], s[f"sin_{i}"]
        alpha, w_new = _motor(s[f"V_{i}"], w, sin_th, p)
        fx = sigma * m * r * (alpha * cos_th - w * w * sin_th)
        fz = -m * g - m * r * (w * w * cos_th + alpha * sin_th)
        ny = -sigma * (p["jm"] * alpha + m * g * r * sin_th)
        loads[i] = (fx, fz, ny)
        th = s[f"theta_{i}"] + w_new * dt
        if th >= math.pi:
            th -= 2.0 * math.pi
        elif th < -math.pi:
            th += 2.0 * math.pi
        s[f"omega_{i}"], s[f"theta_{i}"] = w_new, th
        s[f"cos_{i}"], s[f"sin_{i}"] = _rotate(cos_th, sin_th, w_new * dt)
    if lock:
        sign = 1.0 if (s["ref_D"] > 0.0) == (s["ref_E"] > 0.0) else -1.0
        s["theta_E"] = sign * s["theta_D"]
        s["cos_E"], s["sin_E"] = s["cos_D"], sign * s["sin_D"]
    (fx_d, fz_d, ny_d), (fx_e, fz_e, ny_e) = loads["D"], loads["E"]

    # 3. leg loads G N = b with leg unloading (section 2.4)
    N_old = [s["N_A"], s["N_B"], s["N_C"]]
    d, h, zc, cx, cy = p["d"], p["h"], p["zc"], p["cx"], p["cy"]
    b = np.array([mp * g - fz_d - fz_e,
                  -d * fz_d + d * fz_e + mp * g * cy - zc * mp * s["a_y"],
                  h * (fx_d + fx_e) + ny_d + ny_e + mp * g * cx - zc * mp * s["a_x"]])
    ginv = np.array([p[f"g{i}{j}"] for i in range(3) for j in range(3)]).reshape(3, 3)
    N = np.array([ginv[k, 0] * b[0] + ginv[k, 1] * b[1] + ginv[k, 2] * b[2]
                  for k in range(3)])
    if b[0] <= 0.0:
        N[:] = 0.0
        s["unloaded"] = 1.0
    elif N.min() < 0.0:
        s["unloaded"] = 1.0
        k = int(np.argmin(N))          # first of equal minima, as in the kernel
        j, l = [i for i in range(3) if i != k]   # noqa: E741 (legs j and l, as the spec)
        ex, ey, sj, inv = (p[f"u{'abc'[k]}_{n}"] for n in ("ex", "ey", "sj", "inv"))
        nl = (ex * b[2] + ey * b[1] - sj * b[0]) * inv
        nj = b[0] - nl
        if nj < 0.0:
            nj, nl = 0.0, b[0]
        elif nl < 0.0:
            nj, nl = b[0], 0.0
        N[k], N[j], N[l] = 0.0, nj, nl

    # 4. free twist and friction (sections 2.5-2.6)
    c, sn = s["cos_psi"], s["sin_psi"]
    fx_body = fx_d + fx_e
    V0 = np.array([s["VX"], s["VY"]])
    V = V0 + np.array([dt * c * fx_body * inv_mp, dt * sn * fx_body * inv_mp])
    Om = s["omega"] + dt * (-((d - cy) * fx_d + (-d - cy) * fx_e)) * inv_iz
    levers = [np.array([c * p[f"lx{k}"] - sn * p[f"ly{k}"], sn * p[f"lx{k}"] + c * p[f"ly{k}"]])
              for k in "abc"]
    lim = [p[f"mu{k}"] * N[i] * dt for i, k in enumerate("abc")]
    inv_w = [p[f"inv_w{k}"] for k in "abc"]
    P = [_warm(np.array([s[f"P_{k}x"], s[f"P_{k}y"]]), p[f"mu{k.lower()}"] * N_old[i] * dt,
               lim[i]) for i, k in enumerate("ABC")]
    stuck = False
    total = lim[0] + lim[1] + lim[2]
    if p["stick"] and total > 0.0 and mp * mp * (V[0] * V[0] + V[1] * V[1]) <= total * total:
        # of the impulses that stop the body, the least in sum |P_k|^2 / lim_k:
        # P_k = lim_k A_k^T lambda, (sum_k lim_k A_k A_k^T) lambda = (-M_p V, -I_z Omega)
        res = np.array([-mp * V[0], -mp * V[1], -iz * Om])
        sx = lim[0] * levers[0][0] + lim[1] * levers[1][0] + lim[2] * levers[2][0]
        sy = lim[0] * levers[0][1] + lim[1] * levers[1][1] + lim[2] * levers[2][1]
        s2 = sum(lim[k] * (levers[k][0] * levers[k][0] + levers[k][1] * levers[k][1])
                 for k in range(3))
        inv = 1.0 / total
        lt = (res[2] + (sy * res[0] - sx * res[1]) * inv) / (s2 - (sx * sx + sy * sy) * inv)
        lx, ly = (res[0] + sy * lt) * inv, (res[1] - sx * lt) * inv
        Q = [np.array([lim[k] * (lx - levers[k][1] * lt), lim[k] * (ly + levers[k][0] * lt)])
             for k in range(3)]
        if all(Q[k][0] * Q[k][0] + Q[k][1] * Q[k][1] <= lim[k] * lim[k] for k in range(3)):
            stuck, P = True, Q
            V, Om = np.zeros(2), 0.0
    if not stuck:
        V = V + (P[0] + P[1] + P[2]) * inv_mp
        Om = Om + sum(_cross(levers[k], P[k]) for k in range(3)) * inv_iz
        if total > 0.0:
            # a Jacobi sweep (every leg from the same twist) that certifies the first
            # Gauss-Seidel sweep would stop (params.jacobi_margin) replaces that sweep
            tol2 = (p["tol"] * max(lim)) * (p["tol"] * max(lim))
            bound2 = tol2 * (p["jacobi_margin"] * p["jacobi_margin"])
            # (tried only after a step that needed at most one sweep)
            new = [_clip(P[k] - (V + Om * np.array([-levers[k][1], levers[k][0]])) * inv_w[k],
                         lim[k]) for k in range(3)]
            dP = [new[k] - P[k] for k in range(3)]
            sweeps, used = int(p["max_sweeps"]), 0
            if s["quick"] and max(d[0] * d[0] + d[1] * d[1] for d in dP) < bound2:
                V = V + (dP[0] + dP[1] + dP[2]) * inv_mp
                Om = Om + sum(_cross(levers[k], dP[k]) for k in range(3)) * inv_iz
                P, sweeps, used = new, 0, 1
            for _sweep in range(sweeps):
                used += 1
                biggest = 0.0
                for k in range(3):
                    u = V + Om * np.array([-levers[k][1], levers[k][0]])
                    new = _clip(P[k] - u * inv_w[k], lim[k])
                    dP = new - P[k]
                    V = V + dP * inv_mp
                    Om = Om + _cross(levers[k], dP) * inv_iz
                    P[k] = new
                    biggest = max(biggest, dP[0] * dP[0] + dP[1] * dP[1])
                if biggest < tol2:
                    break
            s["quick"] = 1.0 if used <= 1 else 0.0
        else:
            s["quick"] = 1.0
    else:
        s["quick"] = 1.0

    # 5. pose and the body-frame acceleration for the next step
    s["X"] += V[0] * dt
    s["Y"] += V[1] * dt
    a_world = (V - V0) * (1.0 / dt)
    s["a_x"] = c * a_world[0] + sn * a_world[1]
    s["a_y"] = -sn * a_world[0] + c * a_world[1]
    s["psi"] += Om * dt
    s["cos_psi"], s["sin_psi"] = _rotate(c, sn, Om * dt)
    P = [np.array(_rotate(q[0], q[1], Om * dt)) for q in P]   # impulses turn with the body
    s["VX"], s["VY"], s["omega"] = V[0], V[1], Om
    for i, k in enumerate("ABC"):
        s[f"P_{k}x"], s[f"P_{k}y"] = P[i][0], P[i][1]
        s[f"N_{k}"] = N[i]


def params_dict(packed: np.ndarray) -> dict:
    """The packed parameter vector as a dict keyed by layout.PARAM_NAMES."""
    return {name: float(packed[i]) for i, name in enumerate(L.PARAM_NAMES)}
