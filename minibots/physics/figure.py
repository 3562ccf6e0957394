"""The simulation's Figure-3-like plot: net displacement along +X against time, with a
zoom on the stick-slip steps of single motor cycles (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def figure3(path: Path, labels: list[str], t_s: np.ndarray, x_um: list[np.ndarray],
            zoom: list[dict]) -> None:
    """Write the figure: left, mean X(t) - X(0) per case (one line per case, µm against s);
    right, copy 0 of each case at full rate inside its zoom window (µm against ms,
    relative to the window's start)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, az) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [3, 2]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (label, x) in enumerate(zip(labels, x_um)):
        ax.plot(t_s, x - x[0], color=colors[i % len(colors)], lw=1.2, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("net displacement along +X (µm)")
    ax.set_title("Displacement")
    ax.grid(alpha=0.3)
    if labels:
        ax.legend(fontsize=8, loc="best")
    for i, z in enumerate(zoom):
        if len(z["t_s"]) == 0:
            continue
        t_ms = (z["t_s"] - z["t_s"][0]) * 1e3
        az.plot(t_ms, z["X_um"] - z["X_um"][0], color=colors[i % len(colors)], lw=1.2,
                label=f"{labels[z['case']]} from t = {z['t_s'][0]:.3f} s")
    az.set_xlabel("time in window (ms)")
    az.set_ylabel("X - X(window start) (µm)")
    az.set_title("Zoom: stick-slip steps of single motor cycles")
    az.grid(alpha=0.3)
    if zoom:
        az.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
