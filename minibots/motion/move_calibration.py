"""The move calibration file of the surrogate's cell moves: per situation of
``minibots.move_situations``, every sample of its FIELDS. ``calibrate_moves`` measures
them; the surrogate (``move_surrogate``) draws whole samples.
"""

from __future__ import annotations

import math

import numpy as np
import yaml

from ..errors import MinibotsError
from ..move_situations import FIELDS, SITUATIONS, name

FORMAT = "minibots-move-calibration"
VERSION = 1


def check_budget(samples: int) -> None:
    if samples < 2:
        raise MinibotsError(f"--samples = {samples}: expected at least 2 per situation")


def summary(doc: dict) -> list[str]:
    """One line per situation: mean duration, stalls, path, side passes."""
    lines = []
    for key, row in doc["situations"].items():
        d = np.array(row["duration_s"])
        stalled = np.array(row["progress"]) < 1.0
        lines.append(f"{key:28s} {d.mean():6.2f} ± {d.std(ddof=1):5.2f} s  stalled "
                     f"{stalled.mean():4.0%}  path {np.mean(row['path_cm']) * 10:5.2f} mm  "
                     f"side {np.mean(np.abs(row['side'])):4.0%}")
    return lines


def dump(doc: dict) -> str:
    head = ("# Cell moves of the ode model (minibots calibrate, motion.action: cell), read by "
            "motion.model: surrogate.\n# Per situation, every sample: duration, departure "
            "(s), centre path (cm), progress (1 = arrived), side cell passed (+1 left, -1 "
            "right, 0 none).\n")
    return head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)


def load(path) -> dict:
    """A move calibration file, checked; MinibotsError names the file and the problem."""
    from ..config import read_yaml

    doc = read_yaml(path)
    if doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise MinibotsError(f"{path}: not a minibots move calibration file of version "
                            f"{VERSION} (write one with `minibots calibrate` and "
                            f"motion.action: cell)")
    try:
        rows = [doc["situations"][name(sit)] for sit in SITUATIONS]
        size = len(rows[0]["duration_s"])
        ok = size >= 1 and all(len(row[f]) == size and all(math.isfinite(float(v))
                                                            for v in row[f])
                               for row in rows for f in FIELDS)
    except (KeyError, TypeError, ValueError):
        ok = False
    if not ok:
        raise MinibotsError(f"{path}: incomplete move calibration: every situation needs "
                            f"the same number of finite samples of {', '.join(FIELDS)}")
    return doc


def tables(doc: dict) -> np.ndarray:
    """The samples as one float64 array (FIELDS, situations, samples) for the kernels."""
    rows = [doc["situations"][name(sit)] for sit in SITUATIONS]
    return np.array([[row[f] for row in rows] for f in FIELDS], np.float64)
