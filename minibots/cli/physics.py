"""The commands of the robot's dynamics: simulate (integrate motion patterns or headings)
and calibrate (measure the ode model for the surrogate)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..errors import MinibotsError
from .main import SET_HELP, app, command, set_threads
from .progress import Bar, simulation_note


@command(app)
def simulate(
    config: Path = typer.Option(..., "--config", "-c",
                                help="YAML config file; its robot: section is simulated "
                                     "(see configs/physics.yaml)."),
    out: Path = typer.Option(..., "--out", "-o", help="Simulation directory to create."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    pattern: Optional[list[str]] = typer.Option(
        None, help="Motion pattern(s): fwd, back, cw, ccw, D+, D-, E+, E-, stop, or a "
                   "sequence such as 'D+>E+' (equal shares of --seconds). Comma-separated "
                   "or repeated; each pattern is a case of its own. Default fwd."),
    heading: Optional[list[str]] = typer.Option(
        None, help="Instead of patterns: commanded world headings chi in degrees, one per "
                   "decision (robot.control.decision_s), the last one held; steered by "
                   "the rotate-then-translate logic."),
    omega: Optional[list[str]] = typer.Option(
        None, help="Motor speed(s) in rad/s, comma-separated or repeated; every pattern "
                   "runs at every speed (with --heading: the translation speed). Default "
                   "robot.control.omega_nom_rad_s."),
    seconds: Optional[float] = typer.Option(
        None, help="Simulated time in s (default one decision, or one per --heading)."),
    robots: int = typer.Option(1, help="Copies of every case, each with its own noise "
                                       "stream (copy k uses the stream of --seed, k)."),
    noise: Optional[bool] = typer.Option(
        None, "--noise/--no-noise", help="Speed noise on (robot.control.noise, the "
                                          "default) or off."),
    dt: Optional[float] = typer.Option(None, help="Integration step in s (sets "
                                                  "robot.solver.dt_s)."),
    seed: int = typer.Option(0, help="Seed of the noise streams."),
    sample_hz: float = typer.Option(1000.0, help="Trajectory samples per second in "
                                                 "trajectory.csv."),
    csv_robots: Optional[int] = typer.Option(None, help="Copies per case written to "
                                                        "trajectory.csv (default all)."),
    settle: float = typer.Option(0.5, help="Speeds and yaw rates are averaged from this "
                                           "time (s) to the end."),
    phase_deg: float = typer.Option(0.0, help="Initial phase offset theta_E(0) in degrees "
                                              "(free phase only)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace --out if it exists "
                                   "and minibots wrote it (or it is empty)."),
    threads: int = typer.Option(0, help="Numba threads (0 = all cores)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Integrate the robot's dynamics and write a simulation directory.

    For motion patterns or heading commands; the directory holds the trajectory, a summary,
    the motion-vs-speed table and a figure."""
    from ..config import load_config
    from ..physics.output import motion_table, write_sim
    from ..physics.simulate import build_spec, robot_for
    from ..physics.simulate import simulate as run_simulation
    from ..rundir import SIMULATION, check_destination

    overrides = list(set_ or []) + ([f"robot.solver.dt_s={dt!r}"] if dt is not None else [])
    try:
        cfg = robot_for(load_config(config, overrides), noise)
        check_destination(out, overwrite, SIMULATION)
        set_threads(threads)
        spec = build_spec(cfg.robot, pattern, omega, heading, seconds, robots, seed,
                          sample_hz, settle, phase_deg, csv_robots)
        with Bar("integration steps", quiet) as bar:
            result = run_simulation(cfg, spec,
                                    progress=None if bar is None else simulation_note(bar))
        options = {"config": str(config), "set": overrides, "pattern": pattern,
                   "heading": heading, "omega": omega, "seconds": seconds, "robots": robots,
                   "noise": noise, "seed": seed, "sample_hz": sample_hz,
                   "csv_robots": csv_robots, "settle": settle, "phase_deg": phase_deg}
        write_sim(out, result, overwrite=overwrite, options=options)
    except KeyboardInterrupt:
        typer.echo("interrupted; nothing written", err=True)
        raise typer.Exit(130) from None
    typer.echo(motion_table(result))
    rate = result.substeps / max(result.wall_seconds, 1e-9)
    typer.echo(f"{rate / 1e6:.1f} M robot-substeps/s; wrote {out}")


BUDGET_OPTIONS = {"cell": ("samples",), "hold": ("robots", "decisions")}


def _check_budget_options(action: str, **given) -> None:
    """Refuse --samples under held decisions and --robots / --decisions under cell moves:
    they would be ignored without a word."""
    unused = [f"--{name}" for name, value in given.items()
              if value is not None and name not in BUDGET_OPTIONS[action]]
    if unused:
        other = "hold" if action == "cell" else "cell"
        raise MinibotsError(f"{' and '.join(unused)}: not used under motion.action {action} "
                            f"(it takes {' and '.join('--' + n for n in BUDGET_OPTIONS[action])};"
                            f" or --set motion.action={other})")


@command(app)
def calibrate(
    config: Path = typer.Option(..., "--config", "-c", help="YAML config file; its robot: "
                                "section (and motion.decision_s) is calibrated (see "
                                "configs/physics.yaml)."),
    out: Path = typer.Option(..., "--out", "-o", help="Calibration YAML to write (for "
                             "motion.calibration)."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    samples: Optional[int] = typer.Option(None, help="motion.action cell: noisy moves per "
                                          "situation (default 32; the shipped calibration "
                                          "has 128, about 35 min on 2 cores, so that rare "
                                          "stalls show)."),
    robots: Optional[int] = typer.Option(None, help="motion.action hold: noisy robots per "
                                         "situation (default 64)."),
    decisions: Optional[int] = typer.Option(None, help="motion.action hold: steady "
                                            "decisions measured per robot, after one from "
                                            "rest (default 4)."),
    seed: int = typer.Option(0, help="Seed of the speed-noise streams."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace --out if it exists."),
    threads: int = typer.Option(0, help="Numba threads (0 = all cores)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Measure the ode model for motion.model: surrogate (a calibration file).

    As the config's motion.action uses it: cell (the default) the duration, path and side
    passes of cell moves in every (start heading, length) situation; hold the per-decision
    motion (forward travel, lateral drift, rotation; mean and std) of every heading-logic
    situation."""
    from ..atomic import check_output, write_file
    from ..config import load_config
    from ..motion import calibrate as cal
    from ..motion import calibrate_moves
    from ..motion import move_calibration as mc
    from ..seeding import check_seed

    try:
        cfg = load_config(config, set_ or [])
        check_seed(seed)
        cells = cfg.motion.action == "cell"
        _check_budget_options(cfg.motion.action, samples=samples, robots=robots,
                              decisions=decisions)
        samples = 32 if samples is None else samples
        robots = 64 if robots is None else robots
        decisions = 4 if decisions is None else decisions
        if cells:
            mc.check_budget(samples)
        else:
            cal.check_budget(robots, decisions)
        check_output(out, "--out", overwrite)
        set_threads(threads)
        with Bar("checks" if cells else "decisions", quiet) as bar:
            doc = (calibrate_moves.calibrate(cfg, samples, seed, progress=bar) if cells
                   else cal.calibrate(cfg, robots, decisions, seed, progress=bar))
        write_file(out, mc.dump(doc) if cells else cal.dump(doc))
    except KeyboardInterrupt:
        typer.echo("interrupted; nothing written", err=True)
        raise typer.Exit(130) from None
    if cells:
        typer.echo("\n".join(mc.summary(doc)))
    else:
        for name, row in doc["situations"].items():
            typer.echo(f"{name:17s} " + "  ".join(
                f"{m} {row[m]['mean']:9.4f} ± {row[m]['std']:.4f}" for m in cal.MEASURES))
    typer.echo(f"wrote {out}")
