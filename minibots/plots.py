"""The paper's figures, one function each, from files only (never a kernel call).

    curves        DIR/curve.csv + DIR/summary.json      Figs 5, 8, 9
    trajectories  DIR/test_episodes.npz                 Figs 6, 10
    neighbours    DIR/test_episodes.npz                 Fig 11
    sweep         a CSV with the `minibots evaluate` columns plus the swept keys   Fig 7

``test_episodes.npz`` is written by ``minibots evaluate`` (``--record``). Figures are
drawn on a bare matplotlib ``Figure`` (Agg; no pyplot state) of a fixed size in inches
at DPI dots per inch, and saved as PNG, PDF or SVG after the file name's extension,
through a temporary file and a rename.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from .atomic import atomic_file, check_file_out
from .errors import MinibotsError
from .models import GRID, family
from .recording import RECORDING_FILE, is_success, load_recording, recording_file
from .rundir import existing_run_dir, load_summary
from .table2 import ALGORITHM_LABELS, check_metrics

DPI = 100
FORMATS = (".png", ".pdf", ".svg")
CURVES_SIZE = (11.0, 4.2)                 # inches
TRAJECTORIES_SIZE = (7.0, 7.0)
NEIGHBOURS_WIDTH, NEIGHBOURS_ROW = 10.0, 3.4   # one row of axes per run directory
SWEEP_SIZE = (12.0, 9.0)
CURVE_METRICS = {"strict": (("success_rate", "success rate (%)", 100.0),
                            ("path_length_cm", "path length (cm)", 1.0)),
                 "paper": (("no_failure_rate", "no-failure rate (%)", 100.0),
                           ("path_steps", "path length (moves)", 1.0))}
SWEEP_METRICS = {"strict": (("success_rate", "success rate (%)"),
                            ("path_length", "path length (cm)")),
                 "paper": (("no_failure_rate", "no-failure rate (%)"),
                           ("path_steps", "path length (moves)"))}


def robot_colour(i: int) -> str:
    """The colour of robot i (and of its goal and start area) in every figure."""
    return f"C{i % 10}"


# ---------------------------------------------------------------- files

def check_image_path(out: Path) -> None:
    """An image file name with a known extension, below a writable directory."""
    out = Path(out)
    if out.suffix.lower() not in FORMATS:
        raise MinibotsError(f"--out {out}: expected a file name ending in "
                            f"{', '.join(FORMATS)}")
    check_file_out(out)


def _new_figure(size: tuple[float, float]):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    return Figure(figsize=size, dpi=DPI, layout="constrained")


def save(fig, out: Path) -> Path:
    """Save a figure atomically in the format its extension names."""
    out = Path(out)
    check_image_path(out)
    with atomic_file(out, suffix=out.suffix) as tmp:
        fig.savefig(tmp, dpi=DPI, format=out.suffix[1:].lower())
    return out


def _label(path: Path, scenario: str, algorithm: str) -> str:
    return f"{ALGORITHM_LABELS.get(algorithm, algorithm)}, scenario {scenario} ({path.name})"


# ---------------------------------------------------------------- Figs 5, 8, 9

def _curve(path: Path):
    import pandas as pd

    file = path / "curve.csv"
    if not file.is_file():
        raise MinibotsError(f"{file} is missing: not a run directory")
    try:
        frame = pd.read_csv(file)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise MinibotsError(f"{file} is corrupt: {exc}") from None
    need = {"run", "episode", "success_rate", "path_length_cm", "no_failure_rate",
            "path_steps"}
    if not need <= set(frame.columns):
        missing = ", ".join(sorted(need - set(frame.columns)))
        raise MinibotsError(f"{file}: missing columns {missing}")
    if frame.empty:
        raise MinibotsError(f"{file} has no learning-curve points (trained with "
                            f"eval.curve_points = 0)")
    return frame


def plot_curves(run_dirs: list[Path], out: Path, metrics: str = "strict",
                labels: list[str] | None = None) -> Path:
    """Learning curves: mean and std band over runs of success rate and path length
    against training episodes, one colour per run directory."""
    check_metrics(metrics)
    if labels and len(labels) != len(run_dirs):
        raise MinibotsError(f"{len(labels)} --label for {len(run_dirs)} run directories")
    check_image_path(out)
    data = []
    for path in map(existing_run_dir, run_dirs):
        doc = load_summary(path)
        data.append((path, doc, _curve(path)))
    fig = _new_figure(CURVES_SIZE)
    axes = fig.subplots(1, 2)
    for n, (path, doc, frame) in enumerate(data):
        label = labels[n] if labels else _label(path, doc.get("scenario", "?"),
                                                 doc.get("algorithm", "?"))
        for ax, (column, title, scale) in zip(axes, CURVE_METRICS[metrics]):
            stats = (frame[column] * scale).groupby(frame["episode"]).agg(
                mean="mean", std=lambda v: float(np.std(v.dropna())) if v.notna().any()
                else math.nan)
            x = stats.index.to_numpy()
            mean, std = stats["mean"].to_numpy(float), stats["std"].to_numpy(float)
            ax.plot(x, mean, color=f"C{n}", label=label, marker="o", markersize=3)
            ax.fill_between(x, mean - std, mean + std, color=f"C{n}", alpha=0.2, lw=0)
            ax.set_xlabel("training episodes")
            ax.set_ylabel(title)
    axes[0].set_ylim(-2, 102)
    path_column = CURVE_METRICS[metrics][1][0]
    if not any(frame[path_column].notna().any() for _, _, frame in data):
        axes[1].set_yticks([])
        axes[1].text(0.5, 0.5, "no test episode succeeded:\nno path length to show",
                     transform=axes[1].transAxes, ha="center", va="center", color="0.35")
    axes[0].legend(loc="best", fontsize="small")
    fig.suptitle("Learning curves: greedy tests during training, mean ± std over runs")
    return save(fig, out)


# ---------------------------------------------------------------- Figs 6, 10

def draw_board(ax, rec: dict, region: bool = False) -> None:
    """Board, zone, start areas (tinted per robot) and goals (coloured per robot). The zone
    is its lattice points' cells, or with ``region`` (continuous motion) the rectangle
    the points span, where a centre fails (motion.zone_check region)."""
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Circle, Rectangle

    board = int(rec["board_cm"])
    size = board + 1
    image = np.ones((size, size, 4))
    for i, mask in enumerate(rec["starts"]):
        image[mask.T] = to_rgba(robot_colour(i), 0.25)
    if not region:
        image[rec["zone"].T] = to_rgba("0.45")
    ax.imshow(image, origin="lower", extent=(-0.5, board + 0.5, -0.5, board + 0.5),
              interpolation="nearest", zorder=0)
    if region:
        xs, ys = np.nonzero(rec["zone"])
        ax.add_patch(Rectangle((xs.min(), ys.min()), xs.max() - xs.min(), ys.max() - ys.min(),
                               fc="0.45", ec="none", zorder=0.5))
    radius = float(rec["body_diameter_cm"]) / 2
    for i, (gx, gy) in enumerate(rec["goals"]):
        ax.add_patch(Circle((gx, gy), radius, fill=False, ec=robot_colour(i), lw=1, ls=":"))
        ax.plot(gx, gy, marker="*", ms=14, color=robot_colour(i), mec="k", mew=0.6,
                zorder=5)
    ax.set_xlim(-1, board + 1)
    ax.set_ylim(-1, board + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("y (cm)")


def plot_trajectories(run_dir: Path, out: Path, episodes: int = 4, run: int = 0,
                      motion: str = GRID, instants: int = 4) -> Path:
    """The board with zone, goals and start areas, and the robots' paths in the first
    ``episodes`` recorded test episodes of run ``run``; under a physical motion model
    (recorded by ``evaluate --motion``) also the robots as 5 cm discs at ``instants``
    evenly spaced decisions of each episode (Fig 10 style)."""
    check_image_path(out)
    rec = load_recording(run_dir, motion)
    file = Path(run_dir) / recording_file(motion)
    runs, recorded = rec["steps"].shape
    if not 0 <= run < runs:
        raise MinibotsError(f"--run-index {run}: {file} holds runs 0..{runs - 1}")
    if not 1 <= episodes <= recorded:
        raise MinibotsError(f"--episodes {episodes}: {file} holds {recorded} recorded "
                            f"episodes per run (expected 1..{recorded}; rerun minibots "
                            f"evaluate with a larger --record)")
    fig = _new_figure(TRAJECTORIES_SIZE)
    ax = fig.subplots()
    fam = family(motion)
    draw_board(ax, rec, region=fam.continuous)
    robots = rec["xs"].shape[-1]
    step_limit = dict(zip(rec["causes"].tolist(), rec["cause_bits"].tolist()))["step_limit"]
    wins = 0
    for e in range(episodes):
        length = int(rec["steps"][run, e])
        wins += is_success(rec, run, e)
        for i in range(robots):
            xs = rec["xs"][run, e, :length + 1, i]
            ys = rec["ys"][run, e, :length + 1, i]
            ax.plot(xs, ys, color=robot_colour(i), lw=1.6, alpha=0.8, zorder=3,
                    label=f"robot {i + 1}" if e == 0 else None)
            ax.plot(xs[0], ys[0], marker="o", ms=5, color=robot_colour(i), mec="k",
                    mew=0.5, zorder=4)
            if fam.continuous:
                from matplotlib.patches import Circle

                radius = float(rec["body_diameter_cm"]) / 2
                for k in range(1, instants + 1):
                    t = round(k * length / (instants + 1))
                    ax.add_patch(Circle((xs[t], ys[t]), radius, fc=robot_colour(i),
                                        alpha=0.12, ec=robot_colour(i), lw=0.6, zorder=2))
            if rec["robot_flags"][run, e, i]:
                ax.plot(xs[-1], ys[-1], marker="X", ms=9, color=robot_colour(i), mec="k",
                        zorder=6)
            elif rec["flags"][run, e] & step_limit and rec["arrival"][run, e, i] < 0:
                ax.plot(xs[-1], ys[-1], marker="s", ms=6, color=robot_colour(i), mec="k",
                        zorder=6)
    ax.legend(loc="upper right", fontsize="small", framealpha=0.9)
    ax.set_title(f"{ALGORITHM_LABELS.get(str(rec['algorithm']), rec['algorithm'])}, "
                 f"scenario {rec['scenario']}{fam.title_suffix}, run {run}: {episodes} greedy "
                 f"test episodes, {wins} successful\n(o start, * goal, X failure, square: step "
                 f"limit; shaded: start areas, grey: zone)", fontsize="medium")
    return save(fig, out)


# ---------------------------------------------------------------- Fig 11

def neighbour_bins(rec: dict) -> tuple[np.ndarray, np.ndarray]:
    """Mean and population std over runs of each robot's mean nearest-robot distance
    per path bin, shape (robots, bins); runs without a successful episode are left out."""
    total, count = rec["neighbour_sum"], rec["neighbour_count"]
    with np.errstate(invalid="ignore", divide="ignore"):
        per_run = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    ok = ~np.isnan(per_run).all(axis=(1, 2))
    if not ok.any():
        nan = np.full(per_run.shape[1:], np.nan)
        return nan, nan
    with warnings.catch_warnings():  # a bin no run reached stays NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(per_run[ok], axis=0), np.nanstd(per_run[ok], axis=0)


def plot_neighbours(run_dirs: list[Path], out: Path) -> Path:
    """Distance to the nearest robot along each robot's path (10 equal bins of the path,
    successful test episodes), bars per robot, mean ± std over runs."""
    check_image_path(out)
    recs = []
    for path in run_dirs:
        rec = load_recording(path)
        if rec["xs"].shape[-1] < 2:
            raise MinibotsError(f"{Path(path) / RECORDING_FILE}: scenario {rec['scenario']} "
                                f"has one robot, so no neighbour distances")
        recs.append((Path(path), rec))
    fig = _new_figure((NEIGHBOURS_WIDTH, NEIGHBOURS_ROW * len(recs)))
    axes = np.atleast_1d(fig.subplots(len(recs), 1, squeeze=False)[:, 0])
    for ax, (path, rec) in zip(axes, recs):
        mean, std = neighbour_bins(rec)
        robots, bins = mean.shape
        width = 0.8 / robots
        centres = np.arange(1, bins + 1)
        for i in range(robots):
            ax.bar(centres + (i - (robots - 1) / 2) * width, np.nan_to_num(mean[i]),
                   width, yerr=np.nan_to_num(std[i]), color=robot_colour(i),
                   error_kw={"lw": 0.8}, label=f"robot {i + 1}")
        body = float(rec["body_diameter_cm"])
        ax.axhline(body, color="k", ls="--", lw=1, label=f"body diameter ({body:g} cm)")
        wins = int(rec["successes"].sum())
        ax.set_title(f"{_label(path, str(rec['scenario']), str(rec['algorithm']))}: "
                     f"{wins} successful test episodes", fontsize="medium")
        if not wins:
            ax.text(0.5, 0.5, "no successful test episodes", transform=ax.transAxes,
                    ha="center", va="center")
        ax.set_xticks(centres)
        ax.set_xlabel("part of the path (tenths, start to goal)")
        ax.set_ylabel("nearest robot (cm)")
        top = np.nanmax(np.concatenate([(mean + std).ravel(), [body]]))
        ax.set_ylim(0, 1.3 * top)  # room for the legend above the bars
        ax.legend(loc="upper right", fontsize="small", ncols=robots + 1)
    return save(fig, out)


# ---------------------------------------------------------------- Fig 7

def _sweep_frame(file: Path, x: str, line: str, metrics: str):
    import pandas as pd

    file = Path(file)
    if not file.is_file():
        raise MinibotsError(f"sweep file {file} does not exist")
    try:
        frame = pd.read_csv(file)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise MinibotsError(f"{file} is corrupt: {exc}") from None

    def column(key: str) -> str:
        for name in (key, key.split(".")[-1]):
            if name in frame.columns:
                return name
        raise MinibotsError(f"{file} has no column {key}")

    x, line = column(x), column(line)
    needed = [f"{stem}_{s}" for stem, _ in SWEEP_METRICS[metrics] for s in ("mean", "std")]
    missing = [c for c in needed if c not in frame.columns]
    if missing:
        raise MinibotsError(f"{file}: missing columns {', '.join(missing)}")
    if frame.empty:
        raise MinibotsError(f"{file} has no rows")
    duplicated = frame.duplicated([line, x])
    if duplicated.any():
        row = frame[duplicated].iloc[0]
        raise MinibotsError(f"{file} has several rows for {line} = {row[line]}, "
                            f"{x} = {row[x]}; give one row per pair (e.g. one algorithm "
                            f"per file)")
    return frame, x, line


def plot_sweep(file: Path, out: Path, x: str = "reward.c", line: str = "reward.k",
               metrics: str = "strict") -> Path:
    """Success rate and path length against ``x`` (c), one line per ``line`` value (k),
    with the std over runs as error bars, and both as heatmaps."""
    check_metrics(metrics)
    check_image_path(out)
    frame, x, line = _sweep_frame(file, x, line, metrics)
    frame = frame.sort_values([line, x])
    fig = _new_figure(SWEEP_SIZE)
    axes = fig.subplots(2, 2)
    xs = sorted(frame[x].unique())
    ls = sorted(frame[line].unique())
    for col, (stem, title) in enumerate(SWEEP_METRICS[metrics]):
        ax = axes[0, col]
        for n, value in enumerate(ls):
            part = frame[frame[line] == value]
            ax.errorbar(part[x], part[f"{stem}_mean"], yerr=part[f"{stem}_std"].fillna(0),
                        color=f"C{n}", marker="o", capsize=3, label=f"{line} = {value:g}")
        ax.set_xlabel(x)
        ax.set_ylabel(title)
        ax.legend(fontsize="small")
        grid = (frame.pivot(index=line, columns=x, values=f"{stem}_mean")
                .reindex(index=ls, columns=xs).to_numpy(float))
        hm = axes[1, col]
        image = hm.imshow(grid, origin="lower", aspect="auto",
                          cmap="viridis" if col == 0 else "magma_r")
        hm.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
        hm.set_yticks(range(len(ls)), [f"{v:g}" for v in ls])
        hm.set_xlabel(x)
        hm.set_ylabel(line)
        for (r, c), v in np.ndenumerate(grid):
            if not math.isnan(v):
                hm.text(c, r, f"{v:.1f}", ha="center", va="center", fontsize="small",
                        color="w" if (col == 0) == (v < np.nanmean(grid)) else "k")
        fig.colorbar(image, ax=hm, label=title)
    fig.suptitle(f"Reward parameters: mean (± std) over runs, {Path(file).name}")
    return save(fig, out)
