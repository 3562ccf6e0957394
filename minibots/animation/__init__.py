"""Animated greedy test episodes (``minibots plot animate``), from files only.

An animation replays one recorded test episode of ``DIR/test_episodes.npz`` (written by
``minibots evaluate --record N``), or of ``DIR/test_episodes_<motion>.npz`` (``minibots
evaluate --motion M --record N``) for the physical motion models surrogate and ode: one
frame per step (decision), the last one held END_HOLD_S with the outcome written on it.
``episode`` loads and selects the episode and recomputes its states, ``scene`` draws the
frames, and ``animate`` here checks the options and writes them: a GIF (matplotlib's
PillowWriter), an MP4 (FFMpegWriter, when ffmpeg is on the PATH) and / or one PNG per
frame (``--frames DIR``), each atomically.

Like ``minibots.plots`` this never runs a kernel (and imports neither numba nor
``minibots.kernels``); the tests check the recomputed states against the kernels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import (atomic_dir, atomic_file, check_file_out, check_not_working_dir,
                      check_writable)
from ..errors import MinibotsError
from ..plots import DPI
from ..models import GRID, check_model
from .episode import load_episode, outcome
from .scene import Scene, frames_for

FPS = 5.0
END_HOLD_S = 2.0                   # the last frame (success or failure) is held this long
OUT_FORMATS = (".gif", ".mp4")
FRAME_NAME = "frame_{:04d}.png"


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
        check_file_out(out)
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
            motion: str = GRID, frames_dir: Path | None = None,
            fps: float = FPS) -> Animation:
    """Animate recorded test episode ``episode`` (an index, first-success or
    first-failure) of run ``run`` of DIR's recording under ``motion`` (grid, surrogate,
    ode) into ``out`` (.gif, .mp4) and / or one PNG per frame into ``frames_dir``; the
    last frame is held END_HOLD_S seconds in ``out``."""
    check_model(motion)
    check_outputs(out, frames_dir, fps)
    ep, note = load_episode(run_dir, run, episode, motion)
    frames = frames_for(ep)
    scene = Scene(ep, frames)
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
