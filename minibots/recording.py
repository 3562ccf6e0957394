"""The recorded test episodes of a run directory (DIR/test_episodes.npz, or
test_episodes_<motion>.npz): the one owner of that file's name, arrays and version.

``minibots evaluate --record N`` and sweeps write it (``write_recording``); the figures
and animations read it back checked (``load_recording``).
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .atomic import write_file
from .config import decision_seconds
from .errors import MinibotsError
from .models import GRID, family
from .rundir import existing_run_dir

if TYPE_CHECKING:   # a type here; evaluate imports this module
    from .evaluate import Evaluation

RECORDING_FILE = family(GRID).recording_file
RECORDING_VERSION = 1


def recording_file(motion: str = GRID) -> str:
    """Name of the recorded test episodes in a run directory: test_episodes.npz on grid,
    test_episodes_<motion>.npz under a physical motion model."""
    return family(motion).recording_file


def recording_arrays(ev: Evaluation) -> dict[str, np.ndarray]:
    """The test_episodes.npz arrays: the recording, the board geometry and provenance."""
    from .rules import BODY_DIAMETER_CM, ZONE
    from .rules import CAUSES as CAUSE_BITS
    from .world import build_world_for

    rec, c = ev.recording, ev.run.config
    world = build_world_for(c) if ev.world is None else ev.world
    robots, size = world.cell.shape[0], world.size
    starts = np.zeros((robots, size, size), bool)
    for i in range(robots):
        points = world.start_points[i, :world.start_count[i]]
        starts[i, world.cell_x[points], world.cell_y[points]] = True
    return {
        "format_version": np.int64(RECORDING_VERSION),
        "scenario": np.str_(c.scenario.name), "algorithm": np.str_(c.algorithm),
        "test_seed": np.int64(ev.seed), "test_episodes": np.int64(ev.episodes),
        "board_cm": np.int64(c.scenario.board_cm),
        "body_diameter_cm": np.float64(BODY_DIAMETER_CM),
        "zone": world.cell[0] == ZONE,
        "goals": np.stack([world.goal_x, world.goal_y], axis=1),
        "starts": starts,
        "xs": rec.xs, "ys": rec.ys, "rewards": rec.rewards, "steps": rec.steps,
        "flags": rec.flags, "robot_flags": rec.robot_flags, "arrival": rec.arrival,
        "causes": np.array([name for name, _ in CAUSE_BITS]),
        "cause_bits": np.array([bit for _, bit in CAUSE_BITS], np.int64),
        "neighbour_sum": rec.neighbour_sum, "neighbour_count": rec.neighbour_count,
        "successes": rec.successes,
        "motion": np.str_(ev.motion),
        **({"decision_s": np.float64(decision_seconds(c))} if family(ev.motion).continuous
           else {}),
    }


def write_recording(ev: Evaluation) -> Path:
    """Write DIR/test_episodes.npz of an evaluation with a recording; returns its path."""
    path = ev.run.path / recording_file(ev.motion)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **recording_arrays(ev))
    write_file(path, buffer.getvalue())
    return path


def load_recording(path: Path, motion: str = GRID) -> dict:
    """The arrays of DIR/test_episodes.npz (or test_episodes_<motion>.npz), checked."""
    file = existing_run_dir(path) / recording_file(motion)
    if not file.is_file():
        raise MinibotsError(f"{file} is missing: run `minibots evaluate --run {path} --out "
                            f"FILE.csv{family(motion).record_hint}` first (it records test "
                            f"episodes there)")
    try:
        with np.load(file, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise MinibotsError(f"{file} is corrupt: {exc}") from None
    version = arrays.get("format_version")
    if version is None or int(version) != RECORDING_VERSION:
        raise MinibotsError(f"{file}: format_version {version}, expected {RECORDING_VERSION} "
                            f"(rerun minibots evaluate)")
    return arrays


def is_success(rec: dict, run: int, e: int) -> bool:
    """Whether recorded episode e of run ``run`` succeeded: no failure flag and every robot
    parked on its goal."""
    return bool(rec["flags"][run, e] == 0 and (rec["arrival"][run, e] >= 0).all())
