"""``minibots calibrate``: per-decision statistics of the ode model for the surrogate.

Noisy robots of the config's ``robot:`` section are integrated for whole decisions in every
situation the rotate-then-translate heading logic (physics.md 4.3) produces, all in one
RobotBatch (one batched physics call per decision):

    translate       steady forward driving (a decision after one from rest)
    turn_ccw/cw     steady rotation on the spot, both senses
    rest_translate  the first decision from rest, translating
    rest_turn       the first decision from rest, rotating (CCW)
    switch_translate  a steady CCW turn switched to translation (motor D reverses)
    switch_ccw/cw   steady translation switched to a CCW / CW turn (one motor reverses)

Each decision's motion is measured in the body frame of its start: forward travel, lateral
drift (mm) and rotation (degrees); mean and std over robots and decisions. The surrogate
(``minibots.motion.surrogate``) draws its per-decision rates from the steady situations and
loses the dead times the others imply (``dead_times``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import yaml

from ..config import Config, decision_seconds, to_dict
from ..errors import MinibotsError
from .. import layout as L
from ..physics.batch import PATTERNS, RobotBatch

FORMAT = "minibots-calibration"
VERSION = 1
MEASURES = ("forward_mm", "lateral_mm", "rotation_deg")
STEADY = ("translate", "turn_ccw", "turn_cw")
SITUATIONS = STEADY + ("rest_translate", "rest_turn", "switch_translate", "switch_ccw",
                       "switch_cw")


def _robot(config: Config):
    from dataclasses import replace

    robot = config.robot
    if config.motion.decision_s is not None:
        robot = replace(robot, control=replace(robot.control,
                                               decision_s=config.motion.decision_s))
    return robot


def _body_motion(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """(forward mm, lateral mm, rotation deg) per robot between two (x, y, psi) poses."""
    dx, dy = end[0] - start[0], end[1] - start[1]
    c, s = np.cos(start[2]), np.sin(start[2])
    return np.stack([1e3 * (c * dx + s * dy), 1e3 * (-s * dx + c * dy),
                     np.degrees(end[2] - start[2])])


def check_budget(robots: int, decisions: int) -> None:
    """Refuse --robots / --decisions too small to measure a mean and a std."""
    if robots < 2:
        raise MinibotsError(f"--robots = {robots}: expected at least 2 per situation")
    if decisions < 1:
        raise MinibotsError(f"--decisions = {decisions}: expected at least 1")


def measure(config: Config, robots: int = 64, decisions: int = 4, seed: int = 0,
            progress: Callable[[int, int], None] | None = None) -> dict[str, np.ndarray]:
    """Per-decision motions (3, samples) of every situation (see the module docstring)."""
    check_budget(robots, decisions)
    robot = _robot(config)
    c = robot.control
    groups = ("translate", "turn_ccw", "turn_cw", "switch_translate", "switch_ccw",
              "switch_cw")
    batch = RobotBatch(robot, robots * len(groups), seed)
    sel = {g: np.arange(k * robots, (k + 1) * robots) for k, g in enumerate(groups)}
    w_r = c.omega_rotate_rad_s
    batch.set_heading(0.0, sel["translate"])
    batch.set_pattern(np.array(PATTERNS["ccw"], float) * w_r, sel["turn_ccw"])
    batch.set_pattern(np.array(PATTERNS["cw"], float) * w_r, sel["turn_cw"])
    batch.set_pattern(np.array(PATTERNS["ccw"], float) * w_r, sel["switch_translate"])
    batch.set_heading(0.0, sel["switch_ccw"])
    batch.set_heading(0.0, sel["switch_cw"])
    steps = round(decision_seconds(config) / robot.solver.dt_s)
    out: dict[str, list[np.ndarray]] = {s: [] for s in SITUATIONS}
    pose = lambda: batch.state[[L.S_X, L.S_Y, L.S_PSI]].copy()  # noqa: E731
    for k in range(decisions + 1):
        if k == 1:   # the switches, after one decision of the other motion
            psi = batch.state[L.S_PSI]
            s_t, s_ccw, s_cw = sel["switch_translate"], sel["switch_ccw"], sel["switch_cw"]
            batch.set_heading(psi[s_t] + math.radians(0.5 * c.heading_lo_deg), s_t)
            batch.set_heading(psi[s_ccw] + math.pi / 2, s_ccw)
            batch.set_heading(psi[s_cw] - math.pi / 2, s_cw)
        if k == 2:   # the switches are measured once; the rest keep going
            for g in ("switch_translate", "switch_ccw", "switch_cw"):
                batch.active[sel[g]] = False
        start = pose()
        batch.advance(steps)
        motion = _body_motion(start, pose())
        if k == 0:
            out["rest_translate"].append(motion[:, sel["translate"]])
            out["rest_turn"].append(motion[:, sel["turn_ccw"]])
        else:
            for g in STEADY:
                out[g].append(motion[:, sel[g]])
            if k == 1:
                for g in ("switch_translate", "switch_ccw", "switch_cw"):
                    out[g].append(motion[:, sel[g]])
        if progress is not None:
            progress(k + 1, decisions + 1)
    return {s: np.concatenate(v, axis=1) for s, v in out.items()}


def summarise(samples: dict[str, np.ndarray]) -> dict:
    """Mean, std (ddof 1) and count of every measure of every situation."""
    return {s: {"samples": int(v.shape[1]),
                **{m: {"mean": float(v[i].mean()), "std": float(v[i].std(ddof=1))}
                   for i, m in enumerate(MEASURES)}}
            for s, v in samples.items()}


def calibrate(config: Config, robots: int = 64, decisions: int = 4, seed: int = 0,
              progress: Callable[[int, int], None] | None = None) -> dict:
    """The calibration document: provenance and the per-situation statistics."""
    stats = summarise(measure(config, robots, decisions, seed, progress))
    return {"format": FORMAT, "version": VERSION,
            "decision_s": float(decision_seconds(config)),
            "robots": robots, "decisions": decisions, "seed": seed,
            "robot": to_dict(config.robot), "situations": stats}


def dump(doc: dict) -> str:
    head = ("# Per-decision statistics of the ode model (minibots calibrate), read by "
            "motion.model: surrogate.\n# Body frame of the decision's start: forward "
            "travel, lateral drift (mm), rotation (deg); mean, std over samples.\n")
    return head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def load(path) -> dict:
    """A calibration file, checked; MinibotsError names the file and the problem."""
    from ..config import read_yaml

    doc = read_yaml(path)
    if doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise MinibotsError(f"{path}: not a minibots calibration file of version {VERSION} "
                            f"(write one with `minibots calibrate`)")
    situations = doc.get("situations")
    try:
        for s in SITUATIONS:
            for m in MEASURES:
                entry = situations[s][m]
                if not all(math.isfinite(float(entry[k])) for k in ("mean", "std")):
                    raise ValueError
        decision = float(doc["decision_s"])
    except (KeyError, TypeError, ValueError):
        raise MinibotsError(f"{path}: incomplete calibration: every situation "
                            f"({', '.join(SITUATIONS)}) needs the mean and std of "
                            f"{', '.join(MEASURES)}") from None
    if not decision > 0:
        raise MinibotsError(f"{path}: decision_s = {decision!r}: expected > 0")
    return doc
