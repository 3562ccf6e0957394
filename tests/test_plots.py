"""minibots plot: every figure from a tiny trained and evaluated run, its size, that it is
not blank, other formats, and clean errors when its input files are missing or wrong."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import invoke_cli, run_cli, sets, write_yaml
from minibots import plots
from minibots.recording import RECORDING_FILE, load_recording
from minibots.cli import app

pytestmark = pytest.mark.cli

# A tiny budget that still solves scenario a (about a second of training).
SOLVING = ["train.episodes=20000", "train.runs=2", "train.epsilon.every=4",
           "eval.episodes=50", "eval.curve_points=4"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Double and single Q on scenario a, trained and evaluated by the command line."""
    base = tmp_path_factory.mktemp("plots")
    cfg = write_yaml(base / "cfg.yaml", {"scenario": "a"})
    made = {}
    for algorithm in ("double", "single"):
        out = base / algorithm
        done = invoke_cli("train", "-c", cfg, "-o", out, "-q",
                          *sets(SOLVING + [f"algorithm={algorithm}"]))
        assert done.exit_code == 0, done.output
        made[algorithm] = out
    done = invoke_cli("evaluate", "--run", made["double"], "--run", made["single"],
                      "--episodes", 100, "--record", 6, "--out", base / "table.csv")
    assert done.exit_code == 0, done.output
    made["table"] = base / "table.csv"
    return made


def invoke(*args) -> object:
    return CliRunner().invoke(app, ["plot", *map(str, args)])


def assert_image(path: Path, size_in: tuple[float, float]) -> np.ndarray:
    """A PNG of size_in inches at plots.DPI with real content."""
    import matplotlib.image

    assert path.stat().st_size > 5_000
    pixels = matplotlib.image.imread(path)
    width, height = size_in
    assert pixels.shape[:2] == (round(height * plots.DPI), round(width * plots.DPI))
    rgb = pixels[..., :3]
    assert (rgb.min(axis=2) < 0.9).mean() > 0.03, "almost all white"
    packed = (np.round(rgb * 255).astype(np.uint32) * [65536, 256, 1]).sum(axis=2)
    assert len(np.unique(packed)) > 50, "too few colours"
    return rgb


def test_curves(runs, tmp_path):
    out = tmp_path / "fig" / "curves.png"   # a missing parent is created
    # Once through the console script: the installed `minibots plot` itself.
    proc = run_cli("plot", "curves", runs["double"], runs["single"], "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert f"wrote {out}" in proc.stdout
    assert_image(out, plots.CURVES_SIZE)
    paper = tmp_path / "paper.png"
    result = invoke("curves", runs["double"], "--metrics", "paper", "--label", "mine",
                    "--out", paper)
    assert result.exit_code == 0, result.output
    assert_image(paper, plots.CURVES_SIZE)


def test_trajectories(runs, tmp_path):
    out = tmp_path / "traj.png"
    result = invoke("trajectories", runs["double"], "--episodes", 3, "--out", out)
    assert result.exit_code == 0, result.output
    rgb = assert_image(out, plots.TRAJECTORIES_SIZE)
    # The robots' colours (C0..C3) are drawn: paths, goals and start areas.
    from matplotlib.colors import to_rgb

    for i in range(4):
        colour = np.array(to_rgb(plots.robot_colour(i)))
        assert (np.abs(rgb - colour).max(axis=2) < 0.02).sum() > 100, f"robot {i + 1}"
    other = tmp_path / "traj_run1.png"
    assert invoke("trajectories", runs["single"], "--run-index", 1, "--out",
                  other).exit_code == 0
    assert not np.array_equal(rgb, assert_image(other, plots.TRAJECTORIES_SIZE))


def test_neighbours(runs, tmp_path):
    out = tmp_path / "nn.png"
    result = invoke("neighbours", runs["double"], runs["single"], "--out", out)
    assert result.exit_code == 0, result.output
    assert_image(out, (plots.NEIGHBOURS_WIDTH, 2 * plots.NEIGHBOURS_ROW))
    rec = load_recording(runs["double"])
    mean, std = plots.neighbour_bins(rec)
    assert mean.shape == (4, 10) and np.isfinite(mean).all()
    # Robots never stand within a body diameter of each other on a successful path.
    assert (mean > 5).all() and (std >= 0).all()


def sweep_csv(path: Path, runs, dotted: bool = True) -> Path:
    """A Fig 7 style sweep CSV: evaluate's columns plus reward.k and reward.c."""
    with open(runs["table"], newline="") as fh:
        base = next(csv.DictReader(fh))
    rows = []
    for k in (0.5, 1, 5, 10):
        for c in (0.25, 0.5, 1, 3):
            row = dict(base, k=k, c=c, success_rate_mean=90 - 4 * k - 3 * c,
                       path_length_mean=40 + k + 2 * c)
            if dotted:
                row = {"reward.k": k, "reward.c": c, **row}
            rows.append(row)
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path


def test_sweep(runs, tmp_path):
    out = tmp_path / "sweep.png"
    result = invoke("sweep", sweep_csv(tmp_path / "sweep.csv", runs), "--out", out)
    assert result.exit_code == 0, result.output
    assert_image(out, plots.SWEEP_SIZE)
    plain = tmp_path / "plain.png"  # without the dotted swept keys: falls back to k and c
    assert invoke("sweep", sweep_csv(tmp_path / "kc.csv", runs, dotted=False), "--out",
                  plain, "--metrics", "paper").exit_code == 0
    assert_image(plain, plots.SWEEP_SIZE)


def test_pdf_and_svg_by_extension(runs, tmp_path):
    pdf, svg = tmp_path / "traj.pdf", tmp_path / "sweep.svg"
    assert invoke("trajectories", runs["double"], "--out", pdf).exit_code == 0
    assert pdf.read_bytes().startswith(b"%PDF")
    assert invoke("sweep", sweep_csv(tmp_path / "s.csv", runs), "--out", svg).exit_code == 0
    text = svg.read_text()
    assert "<svg" in text and 'width="864pt"' in text  # 12 in x 72 pt


def assert_plot_error(result, *fragments):
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


def test_plot_errors_write_nothing(runs, tmp_path):
    out = tmp_path / "x.png"
    trained_only = tmp_path / "trained_only"
    trained_only.mkdir()
    for name in ("config.yaml", "summary.json", "curve.csv"):
        (trained_only / name).write_bytes((runs["double"] / name).read_bytes())
    assert_plot_error(invoke("trajectories", trained_only, "--out", out),
                      str(trained_only / RECORDING_FILE), "minibots evaluate")
    assert_plot_error(invoke("neighbours", runs["double"], trained_only, "--out", out),
                      RECORDING_FILE)
    assert_plot_error(invoke("trajectories", runs["double"], "--episodes", 7, "--out", out),
                      "--episodes", "6 recorded")
    assert_plot_error(invoke("curves", runs["double"], "--out", tmp_path / "x.jpg"),
                      ".png", ".pdf", ".svg")
    assert_plot_error(invoke("curves", tmp_path / "nowhere", "--out", out), "does not exist")
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "summary.json").write_text('{"format_version": 1}')
    (broken / "curve.csv").write_text("run,episode\n0,1\n")
    assert_plot_error(invoke("curves", broken, "--out", out), "curve.csv", "missing columns")
    (broken / RECORDING_FILE).write_bytes(b"not an npz")
    assert_plot_error(invoke("trajectories", broken, "--out", out), "corrupt")
    bad_csv = tmp_path / "bad.csv"
    bad_csv.write_text("k,c\n1,2\n")
    assert_plot_error(invoke("sweep", bad_csv, "--out", out), "bad.csv", "success_rate_mean")
    assert not out.exists() and not (tmp_path / "x.jpg").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_plots_never_touch_the_kernels(runs, tmp_path):
    """Drawing every figure and an animation imports neither numba nor minibots.kernels."""
    import subprocess
    import sys

    sweep = sweep_csv(tmp_path / "s.csv", runs)
    code = f"""
import sys
from pathlib import Path
from minibots import plots
d, s, t = Path({str(runs['double'])!r}), Path({str(runs['single'])!r}), Path({str(tmp_path)!r})
plots.plot_curves([d, s], t / "c.png")
plots.plot_trajectories(d, t / "t.png")
plots.plot_neighbours([d], t / "n.png")
plots.plot_sweep(Path({str(sweep)!r}), t / "s.png")
from minibots import animation
animation.animate(d, t / "a.gif", frames_dir=t / "a")
print(sorted(m for m in sys.modules if m == "numba" or m.startswith("minibots.kernels")))
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
    assert all((tmp_path / f"{n}.png").exists() for n in "ctns")
    assert (tmp_path / "a.gif").exists() and (tmp_path / "a" / "frame_0000.png").exists()
