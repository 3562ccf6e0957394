"""Animated greedy test episodes (``minibots plot animate``), from files only.

An animation replays one recorded test episode of ``DIR/test_episodes.npz`` (written by
``minibots evaluate --record N``): the board with zone, start areas and goals, every
robot a disc of the body diameter (5 cm) in its goal's colour with a fading trail, the
step counter, and a side panel with each robot's tabular state (the distance class of
its nearest robot, the gradient sign) and the reward it just received. The last frame
is held (END_HOLD_S) with the outcome written on it: success, or the failure's causes.

``motion`` names the recording: ``grid`` (one lattice move per frame), or ``surrogate`` /
``ode``, whose ``DIR/test_episodes_<motion>.npz`` (``minibots evaluate --motion M
--record N``) holds the continuous centres once per decision: one frame per decision, the
discs at those centres, the counter showing the decision and the episode time (s).

Like ``minibots.plots`` this never runs a kernel (and imports neither numba nor
``minibots.kernels``): the state of every frame is recomputed from the recorded
positions by the rules of method.md 4.2 (on continuous centres under the physical motion
models, as physics.md section 8; the distance classes' bounds are copied from
``minibots.world``, and the tests check the copy and the states against the kernels).

Outputs: a GIF (matplotlib's PillowWriter), an MP4 (FFMpegWriter, when ffmpeg is on the
PATH) and / or one PNG per frame (``--frames DIR``), each written atomically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import atomic_dir, atomic_file, check_not_working_dir, check_writable
from .errors import MinibotsError
from .evaluate import ALGORITHM_LABELS, CAUSE_LABELS, recording_file
from .plots import DPI, _draw_board, load_recording, robot_colour
from .rules import distance_class

ANIMATION_SIZE = (8.0, 5.0)        # inches at plots.DPI: 800 x 500 pixels
FPS = 5.0
END_HOLD_S = 2.0                   # the last frame (success or failure) is held this long
TRAIL_STEPS = 8                    # a trail fades out over this many steps
TRAIL_DECISIONS = 60               # ... or decisions (about 3 mm each) of surrogate / ode
MOTIONS = ("grid", "surrogate", "ode")
OUT_FORMATS = (".gif", ".mp4")
FRAME_NAME = "frame_{:04d}.png"
EPISODE_CHOICES = ("first-success", "first-failure")
# Distance classes of the nearest robot (method.md 4.2; a copy of minibots.world's).
DISTANCE_CLASSES = ("near", "medium", "far")
GRADIENT_WORDS = {-1: "closer", 0: "same", 1: "farther"}
FAILURE_COLOUR = "#c0392b"
SUCCESS_COLOUR = "#1e8449"


# ---------------------------------------------------------------- the episode

@dataclass
class Episode:
    """One recorded test episode and the state of every robot at every step.

    Arrays are indexed (step, robot), step 0 the start and ``steps`` the last one; under
    a physical motion model a step is a decision.
    """

    rec: dict                 # the whole recording (board geometry, labels)
    motion: str               # grid, surrogate or ode
    decision_s: float         # a decision's period (s); 0 on grid
    run: int
    episode: int
    steps: int
    xs: np.ndarray            # (steps + 1, robots): lattice positions (int) or centres
    ys: np.ndarray            # (float, physical motion models), cm
    rewards: np.ndarray       # float (steps, robots): reward of step t + 1 (0 when parked)
    arrival: np.ndarray       # int (robots,): step at which a robot parked, -1 if never
    robot_causes: list[list[str]]   # each robot's failure causes (cause names)
    step_limit: bool          # ended by the step limit
    nearest: np.ndarray       # float (steps + 1, robots): distance to the nearest counted
                              # robot, cm (inf when none counts)
    distance_class: np.ndarray    # int (steps + 1, robots): index into DISTANCE_CLASSES
    gradient: np.ndarray      # int (steps + 1, robots): -1, 0, 1

    @property
    def robots(self) -> int:
        return self.xs.shape[1]

    @property
    def unit(self) -> str:
        """What one frame advances: step (grid) or decision."""
        return "step" if self.motion == "grid" else "decision"

    def span(self, t: int) -> str:
        """'step t', or 'decision t (time s)'."""
        if self.motion == "grid":
            return f"step {t}"
        return f"decision {t} ({t * self.decision_s:.1f} s)"

    @property
    def success(self) -> bool:
        return (not self.step_limit and not any(self.robot_causes)
                and bool((self.arrival >= 0).all()))

    def parked(self, t: int) -> np.ndarray:
        """Robots standing parked on their goals after step t."""
        return (self.arrival >= 0) & (self.arrival <= t)

    def failed(self, t: int) -> np.ndarray:
        """Robots that failed at step t (only the last step can have any)."""
        return np.array([bool(c) and t == self.steps for c in self.robot_causes])


def episode_states(xs: np.ndarray, ys: np.ndarray, arrival: np.ndarray,
                   parked_obstacles: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Squared nearest-robot distance (inf when no robot counts) and gradient sign of
    every robot after every step, shape (steps + 1, robots), by the kernels' rules.

    The distances after step t count the robots parked before it (arrived at a step
    < t): a pair of parked robots never counts, a parked robot counts as an obstacle
    if ``parked_obstacles``. The gradient is the sign of the change of that distance over
    the step, 0 at the start, and stays what it was once a robot has parked. Positions
    are lattice points or continuous centres (cm).
    """
    T1, n = xs.shape
    x, y = xs.astype(np.float64), ys.astype(np.float64)
    d2 = np.full((T1, n), np.inf)
    g = np.zeros((T1, n), np.int64)
    for t in range(T1):
        before = (arrival >= 0) & (arrival < t)
        for i in range(n):
            for j in range(i + 1, n):
                if before[i] and before[j]:
                    continue
                if not parked_obstacles and (before[i] or before[j]):
                    continue
                e = (x[t, i] - x[t, j]) ** 2 + (y[t, i] - y[t, j]) ** 2
                d2[t, i] = min(d2[t, i], e)
                d2[t, j] = min(d2[t, j], e)
        if t:
            with np.errstate(invalid="ignore"):  # inf - inf: no neighbour before and after
                change = np.nan_to_num(np.sign(d2[t] - d2[t - 1]), nan=0.0)
            g[t] = np.where(before, g[t - 1], change.astype(np.int64))
    return d2, g


def _parked_obstacles(run_dir: Path) -> bool:
    """env.parked_obstacles of the run's config.yaml (default true)."""
    import yaml

    try:
        doc = yaml.safe_load((Path(run_dir) / "config.yaml").read_text())
        value = doc.get("env", {}).get("parked_obstacles", True)
    except (OSError, ValueError, AttributeError, yaml.YAMLError):
        return True
    return value if isinstance(value, bool) else True


def _causes(rec: dict, flags: int) -> list[str]:
    return [str(name) for name, bit in zip(rec["causes"].tolist(), rec["cause_bits"].tolist())
            if flags & int(bit)]


def is_success(rec: dict, run: int, e: int) -> bool:
    return bool(rec["flags"][run, e] == 0 and (rec["arrival"][run, e] >= 0).all())


def select_episode(rec: dict, run: int, which: str | int) -> tuple[int, int, str]:
    """The run and recorded episode an --episode value names, and a note when it is not
    what was asked. ``which`` is an index into run ``run``'s recorded episodes, or
    first-success / first-failure: the first such episode of run ``run``, else of the
    runs after it (then the note says so), else episode 0 of run ``run``."""
    file = rec.get("file", recording_file())
    runs, recorded = rec["steps"].shape
    if not 0 <= run < runs:
        raise MinibotsError(f"--run {run}: {file} holds runs 0..{runs - 1}")
    if recorded == 0:
        raise MinibotsError(f"{file} holds no recorded episodes (rerun minibots evaluate "
                            f"with --record N)")
    text = str(which).strip()
    if text in EPISODE_CHOICES:
        want = text == "first-success"
        kind = "successful" if want else "failed"
        for r in [*range(run, runs), *range(run)]:
            for e in range(recorded):
                if is_success(rec, r, e) == want:
                    note = "" if r == run else (f"no {kind} episode among the {recorded} "
                                                f"recorded of run {run}; showing run {r}, "
                                                f"episode {e}")
                    return r, e, note
        return run, 0, (f"no {kind} episode among the {recorded} recorded of any run; "
                        f"showing run {run}, episode 0")
    try:
        e = int(text)
    except ValueError:
        raise MinibotsError(f"--episode {which!r}: expected an episode index 0..{recorded - 1}"
                            f", first-success or first-failure") from None
    if not 0 <= e < recorded:
        raise MinibotsError(f"--episode {e}: {file} holds {recorded} recorded episodes per "
                            f"run (0..{recorded - 1}; rerun minibots evaluate with a larger "
                            f"--record)")
    return run, e, ""


def load_episode(run_dir: Path, run: int = 0, episode: str | int = 0,
                 motion: str = "grid") -> tuple[Episode, str]:
    """Recorded episode ``episode`` (see select_episode) of run ``run`` of DIR's
    recording under ``motion``, with the states of every step; and select_episode's
    note."""
    check_motion(motion)
    rec = load_recording(run_dir, motion)
    rec["file"] = str(Path(run_dir) / recording_file(motion))
    physical = motion != "grid"
    if physical and "decision_s" not in rec:
        raise MinibotsError(f"{rec['file']} holds no decision period or rewards (an older "
                            f"recording): rerun `minibots evaluate --run {run_dir} --out "
                            f"FILE.csv --motion {motion} --record 4`")
    run, e, note = select_episode(rec, run, episode)
    T = int(rec["steps"][run, e])
    dtype = np.float64 if physical else np.int64
    xs = rec["xs"][run, e, :T + 1].astype(dtype)
    ys = rec["ys"][run, e, :T + 1].astype(dtype)
    arrival = rec["arrival"][run, e].astype(np.int64)
    d2, g = episode_states(xs, ys, arrival, _parked_obstacles(run_dir))
    step_bit = dict(zip(rec["causes"].tolist(), rec["cause_bits"].tolist()))["step_limit"]
    ep = Episode(
        rec=rec, motion=motion, decision_s=float(rec["decision_s"]) if physical else 0.0,
        run=run, episode=e, steps=T, xs=xs, ys=ys,
        rewards=rec["rewards"][run, e, :T].astype(np.float64), arrival=arrival,
        robot_causes=[_causes(rec, int(f)) for f in rec["robot_flags"][run, e]],
        step_limit=bool(rec["flags"][run, e] & step_bit), nearest=np.sqrt(d2),
        distance_class=distance_class(d2), gradient=g)
    return ep, note


def outcome(ep: Episode, short: bool = False) -> str:
    """One line: success in T steps (decisions), or each failing robot with its causes
    (short: the causes alone)."""
    count = f"{ep.steps} {ep.unit}s"
    if ep.success:
        took = count if ep.motion == "grid" else f"{count} ({ep.steps * ep.decision_s:.1f} s)"
        return (f"success in {took}" if short else
                f"success: every robot parked on its goal in {took}")
    if short:
        causes = dict.fromkeys(c for r in ep.robot_causes for c in r)
        if ep.step_limit:
            causes["step_limit"] = None
        return f"failed at {ep.span(ep.steps)}: " + ", ".join(CAUSE_LABELS.get(c, c)
                                                               for c in causes)
    groups: dict[str, list[int]] = {}
    for i, causes in enumerate(ep.robot_causes):
        if causes:
            groups.setdefault(", ".join(CAUSE_LABELS.get(c, c) for c in causes), []).append(i)
    parts = [f"robot{'s' if len(r) > 1 else ''} {', '.join(str(i + 1) for i in r)}: {why}"
             for why, r in groups.items()]
    if ep.step_limit:
        away = np.flatnonzero(ep.arrival < 0) + 1
        parts.append(f"step limit ({count}), robot{'s' if len(away) > 1 else ''} "
                     f"{', '.join(map(str, away))} not home")
    return f"failed at {ep.span(ep.steps)}: " + "; ".join(parts)


# ---------------------------------------------------------------- frames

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
    if ep.motion == "grid":
        labels = [f"step {t} / {ep.steps}" for t in steps]
    else:
        labels = [f"decision {t} / {ep.steps}, {t * ep.decision_s:.1f} s" for t in steps]
    return Frames(ep.xs.astype(float), ep.ys.astype(float), steps, labels)


def check_motion(motion: str) -> None:
    if motion not in MOTIONS:
        raise MinibotsError(f"--motion {motion!r}: expected grid, surrogate or ode")


# ---------------------------------------------------------------- drawing

class _Scene:
    """The figure and its artists; ``show(k)`` moves them to frame k."""

    def __init__(self, ep: Episode, frames: Frames):
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle, Rectangle

        self.ep, self.frames = ep, frames
        self.trail = TRAIL_STEPS if ep.motion == "grid" else TRAIL_DECISIONS
        rec, n = ep.rec, ep.robots
        self.fig = fig = Figure(figsize=ANIMATION_SIZE, dpi=DPI)
        width, height = ANIMATION_SIZE
        side = 0.82 * height                       # the square board axes, inches
        ax = fig.add_axes((0.55 / width, 0.105, side / width, side / height))
        _draw_board(ax, rec)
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
        on = "" if ep.motion == "grid" else f" on {ep.motion}"
        panel.text(0, 1, f"{label}, scenario {ep.rec['scenario']}{on}\nrun {ep.run}, greedy "
                   f"test episode {ep.episode}", fontsize=size + 1, fontweight="bold",
                   va="top", transform=panel.transAxes, linespacing=1.3)
        panel.text(0, 0.885, "state and last reward", fontsize=size, fontweight="bold",
                   va="top", transform=panel.transAxes, color="0.25")
        legend = ("nearest robot: near ≤ 6 cm < medium ≤ 10 cm < far\n"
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
            near = (f"nearest {d:4.1f} cm  {DISTANCE_CLASSES[ep.distance_class[t, i]]}"
                    if math.isfinite(d) else "nearest: none (far)")
            g = int(ep.gradient[t, i])
            lines = [near, f"gradient {g:+d} ({GRADIENT_WORDS[g]})" if g else
                     f"gradient  0 ({GRADIENT_WORDS[g]})"]
        elif ep.motion == "grid":
            lines = [f"at ({ep.xs[t, i]}, {ep.ys[t, i]})"]
        else:
            lines = [f"at ({ep.xs[t, i]:.1f}, {ep.ys[t, i]:.1f}) cm"]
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


# ---------------------------------------------------------------- outputs

@dataclass
class Animation:
    """What ``animate`` wrote."""

    paths: list[Path]
    run: int
    episode: int
    frames: int
    outcome: str
    note: str                 # set when first-success / first-failure found none


def check_outputs(out: Path | None, frames_dir: Path | None, fps: float) -> None:
    """Refuse bad output options before anything is read or drawn."""
    if out is None and frames_dir is None:
        raise MinibotsError("nothing to write: give --out FILE.gif / FILE.mp4 and / or "
                            "--frames DIR")
    if not (math.isfinite(fps) and 0 < fps <= 60):
        raise MinibotsError(f"--fps {fps:g}: expected frames per second in (0, 60]")
    if out is not None:
        out = Path(out)
        if out.suffix.lower() not in OUT_FORMATS:
            raise MinibotsError(f"--out {out}: expected a file name ending in .gif or .mp4")
        if out.is_dir():
            raise MinibotsError(f"--out {out} is a directory; expected a file name")
        check_writable(out)
        if out.suffix.lower() == ".mp4":
            from matplotlib.animation import FFMpegWriter

            if not FFMpegWriter.isAvailable():
                raise MinibotsError(f"--out {out}: an MP4 needs ffmpeg, which is not on the "
                                    f"PATH; install it or write a .gif")
    if frames_dir is not None:
        frames_dir = Path(frames_dir)
        if frames_dir.exists() and not frames_dir.is_dir():
            raise MinibotsError(f"--frames {frames_dir} is a file; expected a directory")
        if frames_dir.is_dir():
            other = [p.name for p in frames_dir.iterdir()
                     if not (p.name.startswith("frame_") and p.suffix == ".png")]
            if other:
                raise MinibotsError(f"--frames {frames_dir} holds other files than frame "
                                    f"PNGs ({other[0]}, ...); give a new or empty directory")
        check_not_working_dir(frames_dir)
        check_writable(frames_dir)


def _writer(out: Path, fps: float):
    """FFMpegWriter for .mp4, else a PillowWriter whose GIF frames share one palette."""
    from matplotlib.animation import FFMpegWriter, PillowWriter
    from PIL import Image

    if out.suffix.lower() == ".mp4":
        return FFMpegWriter(fps=fps, codec="h264", extra_args=["-pix_fmt", "yuv420p"])

    class SharedPaletteWriter(PillowWriter):
        """One undithered palette for every frame (from a sample of them), so the pixels
        a frame does not change stay identical and the GIF about halves in size; and a
        last frame held ``hold`` frames long without drawing it again."""

        def hold(self, frames: int) -> None:
            self.held = frames

        def finish(self):
            frames = [f.convert("RGB") for f in self._frames]
            pick = sorted({round(k) for k in np.linspace(0, len(frames) - 1, 9)})
            width, height = frames[0].size
            sample = Image.new("RGB", (width, height * len(pick)))
            for row, k in enumerate(pick):
                sample.paste(frames[k], (0, height * row))
            palette = sample.quantize(255, method=Image.Quantize.MEDIANCUT,
                                      dither=Image.Dither.NONE)
            frames = [f.quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
            duration = [round(1000 / self.fps)] * len(frames)
            duration[-1] *= getattr(self, "held", 1)
            frames[0].save(self.outfile, format="GIF", save_all=True,
                           append_images=frames[1:], duration=duration, loop=0)

    return SharedPaletteWriter(fps=fps)


def animate(run_dir: Path, out: Path | None = None, episode: str | int = 0, run: int = 0,
            motion: str = "grid", frames_dir: Path | None = None,
            fps: float = FPS) -> Animation:
    """Animate recorded test episode ``episode`` (an index, first-success or
    first-failure) of run ``run`` of DIR's recording under ``motion`` (grid, surrogate,
    ode) into ``out`` (.gif, .mp4) and / or one PNG per frame into ``frames_dir``; the
    last frame is held END_HOLD_S seconds in ``out``."""
    check_motion(motion)
    check_outputs(out, frames_dir, fps)
    ep, note = load_episode(run_dir, run, episode, motion)
    frames = frames_for(ep)
    scene = _Scene(ep, frames)
    count = len(frames.step)
    written = []
    if frames_dir is not None:
        frames_dir = Path(frames_dir)
        with atomic_dir(frames_dir) as tmp:
            for k in range(count):
                scene.show(k)
                scene.fig.savefig(tmp / FRAME_NAME.format(k), dpi=DPI, format="png")
        written.append(frames_dir)
    if out is not None:
        out = Path(out)
        hold = max(1, round(END_HOLD_S * fps))
        writer = _writer(out, fps)
        with atomic_file(out, suffix=out.suffix.lower()) as tmp:
            with writer.saving(scene.fig, str(tmp), dpi=DPI):
                for k in range(count):
                    scene.show(k)
                    writer.grab_frame()
                if hasattr(writer, "hold"):
                    writer.hold(hold)
                else:
                    for _ in range(hold - 1):
                        writer.grab_frame()
        written.insert(0, out)
    return Animation(written, ep.run, ep.episode, count, outcome(ep), note)
