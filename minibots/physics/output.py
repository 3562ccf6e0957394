"""The simulation directory written by ``minibots simulate``:

    config.yaml      the fully resolved config (the robot: section is what was simulated)
    summary.json     per case (pattern, motor speed): speed_mm_s, vx/vy_mm_s, yaw_rate_deg_s,
                     unloaded_share, per-decision dx/dy_um and dpsi_deg mean and std, ...;
                     the run's options, throughput, versions and git revision
    table.csv        the motion-vs-speed table (physics.md section 5.1 layout)
    trajectory.csv   case, pattern, omega_rad_s, robot, t_s, X_um, Y_um, psi_deg,
                     omega_D_rad_s, omega_E_rad_s, N_A_N, N_B_N, N_C_N, unloaded
                     (decimated to --sample-hz; unloaded = 1 if a leg unloaded at a step
                     since the previous sample)
    figure3.png      net displacement along +X against time, with a stick-slip zoom

Written with minibots.atomic.atomic_dir, like a training's run directory: a failure never
leaves a partial DIR.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..atomic import atomic_dir
from ..config import dump_yaml
from ..rundir import FORMATS, SIMULATION, check_destination, git_revision, versions
from .. import layout as L
from .figure import figure3
from .simulate import SimResult

SIMULATION_VERSION = 1   # format of a simulation directory's summary.json
TRAJECTORY_COLUMNS = ("case", "pattern", "omega_rad_s", "robot", "t_s", "X_um", "Y_um",
                      "psi_deg", "omega_D_rad_s", "omega_E_rad_s", "N_A_N", "N_B_N", "N_C_N",
                      "unloaded")
TABLE_COLUMNS = ("pattern", "omega_rad_s", "vx_mm_s", "vy_mm_s", "speed_mm_s",
                 "yaw_rate_deg_s", "step_per_cycle_um", "oracle_quantity", "oracle_value",
                 "unloaded_share", "dx_um_mean", "dx_um_std", "dpsi_deg_mean", "dpsi_deg_std")


def summary(result: SimResult, options: dict | None = None) -> dict:
    """The summary.json document."""
    import numba

    seconds = max(result.wall_seconds, 1e-9)
    robot_seconds = result.spec.seconds * len(result.spec.cases) * result.spec.robots
    spec = asdict(result.spec)
    spec["cases"] = [c.label for c in result.spec.cases]
    return {
        "format": FORMATS[SIMULATION],
        "format_version": SIMULATION_VERSION,
        "options": options or {},
        "spec": spec,
        "dt_s": result.config.robot.solver.dt_s,
        "noise": result.config.robot.control.noise,
        "noise_hold": result.config.robot.control.noise_hold,
        "phase_lock": result.config.robot.control.phase_lock,
        "cases": result.cases,
        "substeps": result.substeps,
        "wall_seconds": result.wall_seconds,
        "substeps_per_second": result.substeps / seconds,
        "robot_seconds_per_second": robot_seconds / seconds,
        "numba_threads": numba.get_num_threads(),
        "config": asdict(result.config.robot),
        "versions": versions(),
        "git_revision": git_revision(),
    }


def table_rows(result: SimResult) -> list[dict]:
    return [{k: row.get(k) for k in TABLE_COLUMNS} for row in result.cases]


def motion_table(result: SimResult) -> str:
    """The motion-vs-speed table as text (section 5.1 layout, one row per case)."""
    head = (f"{'pattern':<10} {'omega':>7} {'vx mm/s':>9} {'vy mm/s':>9} {'yaw deg/s':>10} "
            f"{'step um':>8} {'oracle':>8} {'unloaded':>9} {'dx um/dec':>16} {'dpsi deg/dec':>15}")
    lines = [head, "-" * len(head)]
    for row in result.cases:
        step = row.get("step_per_cycle_um") if row["speed_mm_s"] >= 1e-3 else None
        ref = row.get("oracle_value")
        dx = (f"{row['dx_um_mean']:8.1f} ± {row['dx_um_std']:<5.1f}" if row["decisions"]
              else "")
        dpsi = (f"{row['dpsi_deg_mean']:7.2f} ± {row['dpsi_deg_std']:<5.2f}" if row["decisions"]
                else "")
        lines.append(f"{row['pattern']:<10} {row['omega_rad_s']:>7g} {row['vx_mm_s']:>9.3f} "
                     f"{row['vy_mm_s']:>9.3f} {row['yaw_rate_deg_s']:>10.3f} "
                     f"{'' if step is None else f'{step:.1f}':>8} "
                     f"{'' if ref is None else f'{ref:.3f}':>8} "
                     f"{row['unloaded_share']:>9.1%} {dx:>16} {dpsi:>15}")
    return "\n".join(lines)


def _trajectory_frame(result: SimResult):
    import pandas as pd

    keep = result.spec.robots if result.spec.csv_robots is None else result.spec.csv_robots
    chosen = [i for i, (_, k) in enumerate(result.rec_ids) if k < keep]
    samples, cols = result.rec.shape[0], len(chosen)
    rec = result.rec[:, :, chosen]
    case_idx = np.repeat(np.array([result.rec_ids[i][0] for i in chosen], int), samples)
    robot_idx = np.repeat(np.array([result.rec_ids[i][1] for i in chosen], int), samples)
    cases = result.spec.cases

    def column(row):  # (samples, cols) -> flat, robot-major
        return rec[:, row, :].T.ravel()

    return pd.DataFrame({
        "case": case_idx,
        "pattern": np.array([c.pattern for c in cases], dtype=object)[case_idx],
        "omega_rad_s": np.array([c.omega_rad_s for c in cases])[case_idx],
        "robot": robot_idx,
        "t_s": np.tile(result.t_s, cols),
        "X_um": column(L.R_X) * 1e6, "Y_um": column(L.R_Y) * 1e6,
        "psi_deg": np.degrees(column(L.R_PSI)),
        "omega_D_rad_s": column(L.R_W_D), "omega_E_rad_s": column(L.R_W_E),
        "N_A_N": column(L.R_NA), "N_B_N": column(L.R_NB), "N_C_N": column(L.R_NC),
        "unloaded": column(L.R_UNLOADED).astype(np.int8),
    }, columns=list(TRAJECTORY_COLUMNS))


def _mean_x_um(result: SimResult) -> list[np.ndarray]:
    """Mean X (µm) over the sampled copies of each case."""
    out = []
    for c in range(len(result.spec.cases)):
        cols = [i for i, (case, _) in enumerate(result.rec_ids) if case == c]
        out.append(result.rec[:, L.R_X, cols].mean(axis=1) * 1e6)
    return out


def write_sim(out: Path, result: SimResult, overwrite: bool = False,
              options: dict | None = None) -> dict:
    """Write the simulation directory atomically; returns the summary written."""
    import pandas as pd

    out = Path(out)
    check_destination(out, overwrite, SIMULATION)
    doc = summary(result, options)
    with atomic_dir(out) as tmp:
        (tmp / "config.yaml").write_text(dump_yaml(result.config))
        (tmp / "summary.json").write_text(json.dumps(doc, indent=2) + "\n")
        pd.DataFrame(table_rows(result), columns=list(TABLE_COLUMNS)).to_csv(
            tmp / "table.csv", index=False, float_format="%.6g")
        _trajectory_frame(result).to_csv(tmp / "trajectory.csv", index=False,
                                         float_format="%.9g")
        figure3(tmp / "figure3.png", [c.label for c in result.spec.cases], result.t_s,
                _mean_x_um(result), result.zoom)
    return doc
