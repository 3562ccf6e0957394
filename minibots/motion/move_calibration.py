"""The move calibration of the surrogate's cell moves: its situations and its file.

A cell move starts from rest (physics.md 9), so what it takes depends on the heading the
robot starts with relative to the move, and on the move's length. A situation is
(phase, turn, length): ``after`` a move whose direction is ``turn`` x 45 degrees clockwise
of this one's (the robot then faces about that way), or the ``first`` move of an episode
from a heading uniform in the 45-degree sector ``turn`` x 45 degrees clockwise of the move;
length straight (1 cm) or diagonal. Each sample (``FIELDS``) is one ode move: its
duration, the time the centre first got ``DEPART`` of the way (``depart_s``), the centre's
path, how far along it got (1 unless stalled), and for diagonal moves the side point its
centre passed over first (+1 left, -1 right, 0 none). ``calibrate_moves`` measures them;
the surrogate (``move_surrogate``) draws whole samples.
"""

from __future__ import annotations

import math

import numpy as np
import yaml

from ..errors import MinibotsError

FORMAT = "minibots-move-calibration"
VERSION = 1
PHASES = ("first", "after")
LENGTHS = ("straight", "diagonal")
TURNS = 8
SITUATIONS = tuple((phase, turn, length) for phase in PHASES for turn in range(TURNS)
                   for length in LENGTHS)
FIELDS = ("duration_s", "depart_s", "path_cm", "progress", "side")
DEPART = 0.05          # depart_s: the centre has gone this fraction of the way


def situation_index(first: bool, turn: int, diagonal: bool) -> int:
    """Row of a situation in SITUATIONS (and in the surrogate's tables)."""
    return ((0 if first else 1) * TURNS + turn % TURNS) * 2 + int(diagonal)


def name(situation) -> str:
    phase, turn, length = situation
    return f"{phase}_turn{turn * 45}_{length}"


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
