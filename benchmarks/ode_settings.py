"""Accuracy of the robot's integration at coarser steps and looser friction tolerances.

For every candidate (robot.solver.dt_s, robot.solver.pgs_tolerance): the oracles of
docs/robot.md section 6 (forward speed and clockwise yaw rate at 900-1100 rad/s, the
single motors D+ and E+ at 1050, the V shape, one decision from rest; no noise), the
noisy per-decision motion (16 phase-locked robots, white noise, fwd and cw), and ode cell
moves (the 32 situations of the move calibration, SAMPLES moves each, on the same noise
streams) against the fine setting dt 1e-5 s / tolerance 1e-7. Oracles are compared with
the spec setting (the same values as the fine one), cell moves with the fine setting.
Cell moves are measured at the settings of MOVES. Deterministic: no timing (``minibots
bench --ode-robots`` measures the speed). Prints Markdown tables.

usage (repository root): .venv/bin/python benchmarks/ode_settings.py [--samples 4]
"""

import argparse
import math
import sys
from dataclasses import replace

import numpy as np

from minibots.config import Config
from minibots.motion import calibrate_moves
from minibots.move_situations import SITUATIONS, name
from minibots.physics import layout as L
from minibots.physics.batch import PATTERNS, RobotBatch
from minibots.physics.params import Robot
from minibots.physics.simulate import build_spec, simulate

STEPS = (("1e-5", 1e-5), ("1/60 ms", 1e-3 / 60), ("2.5e-5", 2.5e-5), ("5e-5", 5e-5))
TOLERANCES = (1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2)
# Cell moves are measured at these settings (the rest: tolerances that change nothing
# measurable, or an oracle broken); 2.5e-5 s is the step the ode evaluations used to set.
MOVES = (("1e-5", 1e-5), ("1e-5", 1e-4), ("1e-5", 1e-3), ("1/60 ms", 1e-7),
         ("1/60 ms", 1e-3), ("2.5e-5", 1e-7))
WITHIN = 0.01                        # the accuracy asked of a setting (1 %)
OMEGAS = (900.0, 1000.0, 1050.0, 1100.0)
W_NOM = 1050.0


def robot(dt: float, tol: float, noise: float = 0.0) -> Robot:
    base = Robot()
    return replace(base, control=replace(base.control, noise=noise),
                   solver=replace(base.solver, dt_s=dt, pgs_tolerance=tol))


def refs(pattern: str, omega: float) -> tuple[float, float]:
    s_d, s_e = PATTERNS[pattern]
    return s_d * omega, s_e * omega


def oracles(dt: float, tol: float) -> dict[str, float]:
    """The deterministic oracles of docs/robot.md section 6 (mm/s, deg/s, um, deg)."""
    cases = [(p, w) for w in OMEGAS for p in ("fwd", "cw")] + [("D+", W_NOM), ("E+", W_NOM)]
    batch = RobotBatch(robot(dt, tol), len(cases))
    batch.set_pattern(np.array([refs(p, w) for p, w in cases]).T)
    settle, total = round(0.5 / dt), round(2.0 / dt)
    batch.advance(settle)
    start = batch.state[[L.S_X, L.S_Y, L.S_PSI]].copy()
    batch.advance(total - settle)
    end = batch.state[[L.S_X, L.S_Y, L.S_PSI]]
    span = (total - settle) * dt
    v = (end[:2] - start[:2]) / span * 1e3
    yaw = np.degrees(end[2] - start[2]) / span
    out = {}
    for i, (p, w) in enumerate(cases):
        if p == "fwd":
            out[f"fwd {w:g}: v_x mm/s"] = v[0, i]
        elif p == "cw":
            out[f"cw {w:g}: yaw deg/s"] = yaw[i]
        else:
            out[f"{p} {w:g}: v_x mm/s"] = v[0, i]
            out[f"{p} {w:g}: v_y mm/s"] = v[1, i]
            out[f"{p} {w:g}: yaw deg/s"] = yaw[i]
    k_fwd, k_cw = cases.index(("fwd", W_NOM)), cases.index(("cw", W_NOM))
    out["decision fwd: dX um"] = end[0, k_fwd] * 1e6
    out["decision cw: dpsi deg"] = math.degrees(end[2, k_cw])
    vee = RobotBatch(robot(dt, tol), 1)
    vee.set_pattern(refs("D+", W_NOM))
    vee.advance(round(1.0 / dt))
    vee.set_pattern(refs("E+", W_NOM))
    vee.advance(round(1.0 / dt))
    x, y, psi = vee.state[[L.S_X, L.S_Y, L.S_PSI], 0]
    out["V shape: X um"], out["V shape: Y um"] = x * 1e6, y * 1e6
    out["V shape: psi deg"] = math.degrees(psi)
    return {k: float(val) for k, val in out.items()}


def noisy(dt: float, tol: float, robots: int = 16) -> dict[str, float]:
    """Per-decision motion under the default noise (phase-locked, white at 1 kHz)."""
    cfg = Config()
    cfg = replace(cfg, robot=robot(dt, tol, cfg.robot.control.noise))
    spec = build_spec(cfg.robot, ["fwd", "cw"], None, None, 2.0, robots, 0, 10.0)
    fwd, cw = simulate(cfg, spec).cases
    return {"noisy fwd: dX um (mean)": fwd["dx_um_mean"],
            "noisy fwd: dX um (std)": fwd["dx_um_std"],
            "noisy cw: dpsi deg (mean)": cw["dpsi_deg_mean"],
            "noisy cw: dpsi deg (std)": cw["dpsi_deg_std"]}


def moves(dt: float, tol: float, samples: int) -> dict[str, np.ndarray]:
    """Every calibration situation's noisy cell moves at (dt, tol) (cell_solver: spec)."""
    cfg = Config()
    cfg = replace(cfg, robot=robot(dt, tol, cfg.robot.control.noise),
                  motion=replace(cfg.motion, cell_solver="spec"))
    return calibrate_moves.measure(cfg, samples=samples, seed=0)


def worst(values: dict[str, float], ref: dict[str, float]) -> tuple[float, str]:
    """The largest relative deviation from ref and its key, over the entries the spec
    setting gives as non-zero (noisy stds aside: they are printed, not held to 1 %)."""
    devs = {k: abs(values[k] / ref[k] - 1.0) for k in ref
            if abs(ref[k]) > 1e-9 and "(std)" not in k}
    key = max(devs, key=devs.get)
    return devs[key], key


def move_deviation(got: dict[str, np.ndarray], fine: dict[str, np.ndarray]) -> dict:
    """Cell moves against the fine setting: the largest deviation of a situation's mean
    duration, in % and in standard errors of its paired differences, the situations within
    1 %, the deviation of all moves' mean duration, the mean |duration difference| of
    paired moves, the largest deviation of a situation's mean path, and how many moves
    ended differently (arrived or not)."""
    dur, dur0 = got["duration_s"], fine["duration_s"]
    diff = dur - dur0
    per_sit = np.abs(dur.mean(axis=1) / dur0.mean(axis=1) - 1.0)
    error = diff.std(axis=1, ddof=1) / math.sqrt(diff.shape[1])
    sigmas = np.abs(diff.mean(axis=1)) / np.where(error > 0.0, error, np.inf)
    path = np.abs(got["path_cm"].mean(axis=1) / fine["path_cm"].mean(axis=1) - 1.0)
    k = int(per_sit.argmax())
    return {"duration": float(per_sit.max()), "where": name(SITUATIONS[k]),
            "sigmas": float(sigmas.max()), "within": int((per_sit <= WITHIN).sum()),
            "mean_duration": float(np.abs(dur.mean() / dur0.mean() - 1.0)),
            "paired_s": float(np.abs(dur - dur0).mean()), "path": float(path.max()),
            "outcome": int(((got["progress"] >= 1.0) != (fine["progress"] >= 1.0)).sum())}


def pct(x: float) -> str:
    return f"{100.0 * x:.2f} %"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=4,
                        help="cell moves per calibration situation (default 4)")
    args = parser.parse_args()
    spec = oracles(1e-5, 1e-7) | noisy(1e-5, 1e-7)
    fine = moves(1e-5, 1e-7, args.samples)
    rows, detail = [], {}
    for label, dt in STEPS:
        for tol in TOLERANCES:
            got = oracles(dt, tol) | noisy(dt, tol)
            detail[(label, tol)] = got
            dev, key = worst(got, spec)
            holds = dev <= WITHIN
            mv = None
            if (dt, tol) == (1e-5, 1e-7):
                mv = move_deviation(fine, fine)
            elif (label, tol) in MOVES:
                mv = move_deviation(moves(dt, tol, args.samples), fine)
            rows.append((label, tol, dev, key, holds, mv))
            print(f"measured dt {label}, tolerance {tol:g}", file=sys.stderr, flush=True)
    print(f"\n### Every setting ({len(SITUATIONS)} situations x {args.samples} noisy cell "
          f"moves; `benchmarks/ode_settings.py --samples {args.samples}`)\n")
    print("| dt (s) | PGS tol | worst oracle vs spec setting | oracles within 1 % | "
          "cell moves: worst situation's mean duration vs fine | its largest paired "
          "difference in standard errors | situations within 1 % | all moves' mean duration "
          "| mean paired duration difference (abs.) | worst mean path | moves arrived "
          "differently |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for label, tol, dev, key, holds, mv in rows:
        cells = ("-",) * 7 if mv is None else (
            f"{pct(mv['duration'])} ({mv['where']})", f"{mv['sigmas']:.1f}",
            f"{mv['within']} of {len(SITUATIONS)}", pct(mv["mean_duration"]),
            f"{mv['paired_s']:.2f} s", pct(mv["path"]), str(mv["outcome"]))
        print(f"| {label} | {tol:g} | {pct(dev)} ({key}) | {'yes' if holds else 'no'} | "
              + " | ".join(cells) + " |")
    shown = [("1e-5", 1e-3), ("1e-5", 1e-2), ("1/60 ms", 1e-3), ("1/60 ms", 1e-2),
             ("2.5e-5", 1e-7), ("5e-5", 1e-7)]
    print("\n### Every oracle: the spec setting's value and the deviation of other settings\n")
    print("| oracle | dt 1e-5, tol 1e-7 | " + " | ".join(f"dt {d}, tol {t:g}" for d, t in shown)
          + " |")
    print("|---|---|" + "---|" * len(shown))
    for key, value in spec.items():
        devs = " | ".join(f"{100.0 * (detail[s][key] / value - 1.0):+.2f} %"
                          if abs(value) > 1e-9 else "-" for s in shown)
        print(f"| {key} | {value:.4g} | {devs} |")


if __name__ == "__main__":
    main()
