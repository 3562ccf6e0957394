"""The drawing of an animation's frames: ``frames_for`` says what each frame shows,
``Scene.show(k)`` moves the figure's artists to frame k.

The figure is the board with zone, start areas and goals, every robot a disc of the body
diameter (5 cm) in its goal's colour with a fading trail, the step counter, and a side
panel with each robot's tabular state (the distance class of its nearest robot, the
gradient sign) and the reward it just received. The last frame carries the outcome:
success, or the failure's causes. Under a physical motion model a frame is a decision,
the discs at its continuous centres and the counter showing the episode time (s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..plots import DPI, draw_board, robot_colour
from ..rules import FAR, MEDIUM, MEDIUM_CM, NEAR, NEAR_CM
from ..table2 import ALGORITHM_LABELS, CAUSE_LABELS
from .episode import Episode, outcome

ANIMATION_SIZE = (8.0, 5.0)        # inches at plots.DPI: 800 x 500 pixels
DISTANCE_WORDS = {NEAR: "near", MEDIUM: "medium", FAR: "far"}
GRADIENT_WORDS = {-1: "closer", 0: "same", 1: "farther"}
FAILURE_COLOUR = "#c0392b"
SUCCESS_COLOUR = "#1e8449"


@dataclass
class Frames:
    """What each frame shows: robot positions (cm, float), the recorded step (decision)
    whose state and reward the panel shows, and the counter's label."""

    x: np.ndarray             # (frames, robots)
    y: np.ndarray
    step: np.ndarray          # int (frames,)
    label: list[str]


def frames_for(ep: Episode) -> Frames:
    """The frames of an episode: one per recorded step (decision), the start first."""
    steps = np.arange(ep.steps + 1)
    if ep.family.continuous:
        labels = [f"decision {t} / {ep.steps}, {t * ep.decision_s:.1f} s" for t in steps]
    else:
        labels = [f"step {t} / {ep.steps}" for t in steps]
    return Frames(ep.xs.astype(float), ep.ys.astype(float), steps, labels)


class Scene:
    """The figure and its artists; ``show(k)`` moves them to frame k."""

    def __init__(self, ep: Episode, frames: Frames):
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle, Rectangle

        self.ep, self.frames = ep, frames
        self.trail = ep.family.trail
        rec, n = ep.rec, ep.robots
        self.fig = fig = Figure(figsize=ANIMATION_SIZE, dpi=DPI)
        width, height = ANIMATION_SIZE
        side = 0.82 * height                       # the square board axes, inches
        ax = fig.add_axes((0.55 / width, 0.105, side / width, side / height))
        draw_board(ax, rec, region=ep.family.continuous)
        board = int(rec["board_cm"])
        radius = float(rec["body_diameter_cm"]) / 2
        margin = radius + 1                        # room for a robot just off the board
        ax.set_xlim(-margin, board + margin)
        ax.set_ylim(-margin, board + margin)
        ax.add_patch(Rectangle((-0.5, -0.5), board + 1, board + 1, fill=False, ec="0.3",
                               lw=1, zorder=1))
        self.counter = ax.set_title(" ", fontsize=12, fontweight="bold")
        self.trails, self.discs, self.numbers = [], [], []
        for i in range(n):
            trail = LineCollection([], linewidths=2.2, capstyle="round", zorder=4)
            ax.add_collection(trail)
            disc = Circle((0, 0), radius, fc=robot_colour(i), ec="k", lw=1.0, alpha=0.9,
                          zorder=6)
            ax.add_patch(disc)
            number = ax.text(0, 0, str(i + 1), ha="center", va="center", color="w",
                             fontsize=9, fontweight="bold", zorder=7)
            self.trails.append(trail)
            self.discs.append(disc)
            self.numbers.append(number)
        (self.crosses,) = ax.plot([], [], ls="", marker="X", ms=16, color=FAILURE_COLOUR,
                                  mec="w", mew=1.2, zorder=8)
        self.banner = ax.text(0.5, 0.015, "", transform=ax.transAxes, ha="center",
                              va="bottom", fontsize=9, color="w", fontweight="bold",
                              zorder=10, visible=False,
                              bbox={"fc": FAILURE_COLOUR, "ec": "none"})
        self.ax = ax
        self._panel(fig, width, side, height)

    def _panel(self, fig, width, side, height):
        ep, n = self.ep, self.ep.robots
        left = (0.55 + side + 0.35) / width
        panel = fig.add_axes((left, 0.02, 1 - left - 0.01, 0.96))
        panel.set_axis_off()
        size = 9
        label = ALGORITHM_LABELS.get(str(ep.rec["algorithm"]), str(ep.rec["algorithm"]))
        panel.text(0, 1, f"{label}, scenario {ep.rec['scenario']}{ep.family.title_suffix}\n"
                   f"run {ep.run}, greedy test episode {ep.episode}", fontsize=size + 1,
                   fontweight="bold", va="top", transform=panel.transAxes, linespacing=1.3)
        panel.text(0, 0.885, "state and last reward", fontsize=size, fontweight="bold",
                   va="top", transform=panel.transAxes, color="0.25")
        legend = (f"nearest robot: near ≤ {NEAR_CM} cm < medium ≤ {MEDIUM_CM} cm < far\n"
                  f"gradient: sign of its change over the {ep.unit}" if n > 1 else
                  "one robot: its state is its position")
        panel.text(0, 0.85, legend, fontsize=size - 1.5, color="0.3", va="top",
                   transform=panel.transAxes, linespacing=1.3)
        # One block per robot between 0.76 and 0.11 of the panel: a header line, the body
        # (3 lines, 2 for a lone robot) and a gap; the font shrinks to fit many robots.
        top, room, lines = 0.76, 0.65, 4.6 if n > 1 else 3.6
        panel_px = 0.96 * height * DPI
        line = DPI / 72 * 1.3 / panel_px             # one line per point of font size
        rsize = max(4.0, min(9.0, room / (n * lines * line)))
        block = lines * line * rsize
        self.headers, self.bodies = [], []
        for i in range(n):
            y = top - i * block
            panel.plot([0.01], [y - 0.45 * line * rsize], marker="o", ms=rsize + 2,
                       color=robot_colour(i), mec="k", mew=0.6, transform=panel.transAxes,
                       clip_on=False)
            self.headers.append(panel.text(0.06, y, "", fontsize=rsize, fontweight="bold",
                                           va="top", color=robot_colour(i),
                                           transform=panel.transAxes))
            self.bodies.append(panel.text(0.06, y - 1.1 * line * rsize, "",
                                          fontsize=rsize - 0.5, va="top", family="monospace",
                                          linespacing=1.2, transform=panel.transAxes))
        self.note = panel.text(0, 0.0, "", fontsize=size - 0.5, va="bottom",
                               transform=panel.transAxes, wrap=True, fontweight="bold")

    def _robot_text(self, i: int, t: int) -> tuple[str, str]:
        ep = self.ep
        if ep.failed(t)[i]:
            status = "failed: " + ", ".join(CAUSE_LABELS.get(c, c) for c in ep.robot_causes[i])
        elif ep.parked(t)[i]:
            status = (f"parked ({ep.unit} {ep.arrival[i]})" if t > ep.arrival[i]
                      else "arrived at its goal")
        elif ep.step_limit and t == ep.steps:
            status = "stopped: step limit"
        else:
            status = "moving"
        head = f"robot {i + 1}: {status}"
        if ep.robots > 1:
            d = ep.nearest[t, i]
            near = (f"nearest {d:4.1f} cm  {DISTANCE_WORDS[int(ep.distance_class[t, i])]}"
                    if math.isfinite(d) else "nearest: none (far)")
            g = int(ep.gradient[t, i])
            lines = [near, f"gradient {g:+d} ({GRADIENT_WORDS[g]})" if g else
                     f"gradient  0 ({GRADIENT_WORDS[g]})"]
        elif ep.family.continuous:
            lines = [f"at ({ep.xs[t, i]:.1f}, {ep.ys[t, i]:.1f}) cm"]
        else:
            lines = [f"at ({ep.xs[t, i]}, {ep.ys[t, i]})"]
        moved = t > 0 and not (ep.arrival[i] >= 0 and ep.arrival[i] < t)
        lines.append(f"reward {ep.rewards[t - 1, i]:+.2f}" if moved else "reward  -")
        return head, "\n".join(lines)

    def show(self, k: int) -> None:
        ep, fr = self.ep, self.frames
        t = int(fr.step[k])
        from matplotlib.colors import to_rgba

        for i in range(ep.robots):
            x, y = fr.x[k, i], fr.y[k, i]
            self.discs[i].center = (x, y)
            self.numbers[i].set_position((x, y))
            first = max(0, k - self.trail)
            px, py = fr.x[first:k + 1, i], fr.y[first:k + 1, i]
            segments = [((px[s], py[s]), (px[s + 1], py[s + 1])) for s in range(len(px) - 1)]
            age = np.arange(len(segments))[::-1]        # 0 = the newest segment
            colour = to_rgba(robot_colour(i))
            self.trails[i].set_segments(segments)
            self.trails[i].set_color([(*colour[:3], 0.85 * (1 - a / self.trail))
                                      for a in age])
            self.discs[i].set_alpha(0.55 if ep.parked(t)[i] and t > ep.arrival[i] else 0.9)
            head, body = self._robot_text(i, t)
            self.headers[i].set_text(head)
            self.bodies[i].set_text(body)
        self.counter.set_text(fr.label[k])
        failed = ep.failed(t)
        self.crosses.set_data(fr.x[k, failed], fr.y[k, failed])
        last = k == len(fr.step) - 1
        if last:
            text = outcome(ep)
            colour = SUCCESS_COLOUR if ep.success else FAILURE_COLOUR
            self.banner.set_text(outcome(ep, short=True))
            self.banner.get_bbox_patch().set_facecolor(colour)
            self.note.set_text(text)
            self.note.set_color(colour)
        self.banner.set_visible(last)
        self.note.set_visible(last)
