"""``minibots simulate``: end to end on tiny budgets, its outputs, and bad input."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from conftest import CONFIGS, run_cli
from minibots.cli import app
from minibots.config import Config, load_config
from minibots import layout as L
from minibots.physics.output import TRAJECTORY_COLUMNS
from minibots.physics.simulate import build_spec, simulate

pytestmark = pytest.mark.cli

PHYSICS = CONFIGS / "physics.yaml"
CASE_KEYS = {"pattern", "omega_rad_s", "speed_mm_s", "vx_mm_s", "vy_mm_s", "yaw_rate_deg_s",
             "unloaded_share", "dx_um_mean", "dx_um_std", "dy_um_mean", "dy_um_std",
             "dpsi_deg_mean", "dpsi_deg_std", "decisions"}


def invoke(*args: str):
    """Run the app in-process; (exit code, stdout, stderr)."""
    result = CliRunner().invoke(app, ["simulate", *map(str, args)])
    return result.exit_code, result.stdout, result.stderr


def test_simulate_end_to_end(tmp_path):
    out = tmp_path / "sim"
    proc = run_cli("simulate", "--config", PHYSICS, "--out", out, "--pattern", "fwd,D+",
                   "--omega", "1050", "--omega", "1100", "--seconds", "2.2", "--robots", "2",
                   "--sample-hz", "200", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "vx mm/s" in proc.stdout and "yaw deg/s" in proc.stdout and "D+" in proc.stdout
    assert {p.name for p in out.iterdir()} == {"config.yaml", "summary.json", "table.csv",
                                               "trajectory.csv", "figure3.png"}
    doc = json.loads((out / "summary.json").read_text())
    assert [(c["pattern"], c["omega_rad_s"]) for c in doc["cases"]] == [
        ("fwd", 1050.0), ("fwd", 1100.0), ("D+", 1050.0), ("D+", 1100.0)]
    for case in doc["cases"]:
        assert CASE_KEYS <= set(case) and case["decisions"] == 1
    fwd = doc["cases"][0]
    assert fwd["dx_um_std"] > 0 and 1.3 < fwd["vx_mm_s"] < 1.7      # noisy by default
    assert doc["cases"][2]["unloaded_share"] > 0.05
    assert doc["versions"]["numba"] and "git_revision" in doc and doc["noise"] == 0.05
    assert doc["substeps"] == 4 * 2 * 220_000 and doc["substeps_per_second"] > 0
    traj = pd.read_csv(out / "trajectory.csv")
    assert tuple(traj.columns) == TRAJECTORY_COLUMNS
    assert len(traj) == 4 * 2 * (440 + 1)
    first = traj[(traj.case == 0) & (traj.robot == 1)]
    assert np.allclose(np.diff(first.t_s), 0.005) and first.X_um.iloc[-1] > 2500
    assert set(traj.unloaded.unique()) <= {0, 1} and traj[traj.pattern == "D+"].unloaded.max() == 1
    assert (out / "figure3.png").stat().st_size > 10_000
    table = pd.read_csv(out / "table.csv")
    assert list(table.pattern) == ["fwd", "fwd", "D+", "D+"]
    assert load_config(out / "config.yaml").robot == load_config(PHYSICS).robot


def test_heading_sequence_and_options(tmp_path):
    out = tmp_path / "heading"
    code, stdout, stderr = invoke("--config", PHYSICS, "--out", out, "--heading", "30,-30",
                                  "--no-noise", "--seconds", "3", "--dt", "2e-5",
                                  "--csv-robots", "0", "--quiet")
    assert code == 0, stderr
    doc = json.loads((out / "summary.json").read_text())
    (case,) = doc["cases"]
    assert case["pattern"] == "heading" and doc["noise"] == 0.0 and doc["dt_s"] == 2e-5
    assert case["decision_ends"][0]["psi_deg"] > 9           # turning towards +30 deg
    assert len(pd.read_csv(out / "trajectory.csv")) == 0
    assert "heading" in stdout


def test_zoom_rerun_is_the_same_trajectory():
    cfg = Config()
    spec = build_spec(cfg.robot, ["cw>fwd"], ["1050"], None, 1.2, 3, 4, 1000.0)
    result = simulate(cfg, spec)
    zoom = result.zoom[0]
    steps = np.round(zoom["t_s"] / 1e-5).astype(int)
    assert np.all(np.diff(steps) == 1) and len(steps) > 1000   # every step of ~3 cycles
    on_sample = steps % 100 == 0                                # the 1-kHz samples
    assert on_sample.sum() >= 10
    assert np.array_equal(zoom["X_um"][on_sample],
                          result.rec[steps[on_sample] // 100, L.R_X, 0] * 1e6)


@pytest.mark.fast
def test_simulate_help_explains_every_option():
    import typer

    command = typer.main.get_command(app).commands["simulate"]
    options = [p for p in command.params if p.opts and p.opts[0].startswith("--")]
    names = {o.opts[0] for o in options}
    assert {"--config", "--out", "--set", "--pattern", "--omega", "--seconds", "--robots",
            "--noise", "--dt", "--heading", "--sample-hz", "--overwrite"} <= names
    result = CliRunner().invoke(app, ["simulate", "--help"],
                                env={"COLUMNS": "250", "NO_COLOR": "1"})
    assert result.exit_code == 0, result.output
    for option in options:
        assert option.help and option.help.strip(), option.opts[0]


BAD = [
    (["--pattern", "sideways"], ["--pattern", "sideways", "fwd, back, cw"]),
    (["--pattern", "fwd,,cw"], ["--pattern", "empty"]),
    (["--pattern", "fwd,fwd"], ["--pattern", "twice"]),
    (["--omega", "-5"], ["--omega", "-5", ">= 0"]),
    (["--omega", "fast"], ["--omega", "fast", "number"]),
    (["--seconds", "0"], ["--seconds", "0", "> 0"]),
    (["--robots", "0"], ["--robots", "0"]),
    (["--dt", "3e-5"], ["robot.control.period_s", "robot.solver.dt_s", "multiple"]),
    (["--set", "robot.mu_a=-1"], ["robot.mu_a", "-1", ">= 0"]),
    (["--set", "robot.control.heading_lo_deg=7"], ["heading_lo_deg", "heading_hi_deg"]),
    (["--set", "robot.colour=red"], ["unknown key robot.colour"]),
    (["--heading", "45", "--pattern", "fwd"], ["--heading", "--pattern"]),
    (["--heading", "north"], ["--heading", "north", "number"]),
    (["--phase-deg", "90"], ["--phase-deg", "phase_lock=false"]),
    (["--sample-hz", "1e6"], ["--sample-hz", "1000000", "100000"]),
    (["--settle", "3"], ["--settle", "--seconds"]),
    (["--csv-robots", "5"], ["--csv-robots", "5", "--robots"]),
    (["--noise", "--set", "robot.control.noise=0"], ["--noise", "robot.control.noise"]),
    (["--threads", "99"], ["--threads", "99"]),
]


@pytest.mark.fast
@pytest.mark.parametrize("extra, fragments", BAD, ids=[" ".join(b[0]) for b in BAD])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, extra, fragments):
    out = tmp_path / "sim"
    code, stdout, stderr = invoke("--config", PHYSICS, "--out", out, "--seconds", "2",
                                  "--quiet", *extra)
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_existing_out_needs_overwrite(tmp_path):
    out = tmp_path / "sim"
    out.mkdir()
    (out / "keep").write_text("x")
    code, _, stderr = invoke("--config", PHYSICS, "--out", out, "--seconds", "0.6", "-q")
    assert code == 2 and "--overwrite" in stderr and (out / "keep").exists()
    code, _, stderr = invoke("--config", PHYSICS, "--out", out, "--seconds", "0.6",
                             "--overwrite", "-q")
    assert code == 2 and "not a directory minibots wrote" in stderr and (out / "keep").exists()
    (out / "keep").unlink()
    for _ in range(2):   # an empty directory, then the simulation directory written into it
        code, _, stderr = invoke("--config", PHYSICS, "--out", out, "--seconds", "0.6",
                                 "--overwrite", "-q", "--no-noise", "--sample-hz", "50")
        assert code == 0, stderr
        assert (out / "summary.json").exists() and (out / "trajectory.csv").exists()


@pytest.mark.fast
def test_missing_config_file(tmp_path):
    code, _, stderr = invoke("--config", tmp_path / "nope.yaml", "--out", tmp_path / "o")
    assert code == 2 and "nope.yaml" in stderr and not (tmp_path / "o").exists()


def test_bench_measures_the_physics_integration():
    result = CliRunner().invoke(app, ["bench", "--no-training", "--physics-robots", "16"])
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert "16 robots under heading control" in lines[0]
    assert "all cores" in lines[2] and "M robot-substeps/s" in lines[2] and "robot-s/s" in lines[2]
    assert "one thread" in lines[4] and "python twin" in lines[5] and "faster" in lines[5]


def test_bench_measures_ode_cell_moves_under_the_spec_and_the_fast_setting():
    """2 lone robots, one move each (straight, diagonal): about 6.8-45 simulated s each,
    under every setting of motion.bench.SETTINGS side by side."""
    result = CliRunner().invoke(app, ["bench", "--no-training", "--ode-robots", "2"])
    assert result.exit_code == 0, result.stderr
    head, spec, fast, coarse = result.stdout.strip().splitlines()
    assert head.startswith("ode cell moves: 2 lone robots") and "best of 3" in head
    assert spec.lstrip().startswith("spec (dt 1e-5 s, tol 1e-7)") and "1.00x the spec's" in spec
    assert fast.lstrip().startswith("fast (dt 1/60 ms") and coarse.lstrip().startswith("dt 2.5e-5")
    for line in (spec, fast, coarse):
        assert "simulated robot-s per wall s" in line
        robot_s = float(line.split("; ")[1].split(" robot-s")[0].replace(",", ""))
        assert 2 * 6.5 < robot_s < 2 * 60.0
