"""One recorded greedy test episode, as an animation shows it.

``load_episode`` picks an episode of ``DIR/test_episodes.npz`` (or
``test_episodes_<motion>.npz`` of a physical motion model) by index or as the first
success / failure (``select_episode``), and recomputes from the recorded positions the
state every robot had after every step: the distance to its nearest robot, that
distance's class and the gradient sign, by the kernels' rules (method.md 4.2; on
continuous centres under the physical motion models, as physics.md section 8; the
classes are ``minibots.rules.distance_class``). ``outcome`` words how it ended.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MinibotsError
from ..models import GRID, Family, check_model, family
from ..recording import is_success, load_recording, recording_file
from ..rules import distance_class
from ..table2 import CAUSE_LABELS

EPISODE_CHOICES = ("first-success", "first-failure")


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
    distance_class: np.ndarray    # int (steps + 1, robots): rules.NEAR, MEDIUM or FAR
    gradient: np.ndarray      # int (steps + 1, robots): -1, 0, 1

    @property
    def robots(self) -> int:
        return self.xs.shape[1]

    @property
    def family(self) -> Family:
        return family(self.motion)

    @property
    def unit(self) -> str:
        """What one frame advances: step (grid) or decision."""
        return self.family.step_unit

    def span(self, t: int) -> str:
        """'step t', or 'decision t (time s)'."""
        return f"{self.unit} {t}{self.took(t)}"

    def took(self, t: int) -> str:
        """The time t steps take, ' (time s)', where a step is a decision; else ''."""
        return f" ({t * self.decision_s:.1f} s)" if self.family.continuous else ""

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
    """The cause names set in ``flags``, by the recording's own table of cause bits."""
    return [str(name) for name, bit in zip(rec["causes"].tolist(), rec["cause_bits"].tolist())
            if flags & int(bit)]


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
                 motion: str = GRID) -> tuple[Episode, str]:
    """Recorded episode ``episode`` (see select_episode) of run ``run`` of DIR's
    recording under ``motion``, with the states of every step; and select_episode's
    note."""
    check_model(motion)
    rec = load_recording(run_dir, motion)
    rec["file"] = str(Path(run_dir) / recording_file(motion))
    continuous = family(motion).continuous
    if continuous and "decision_s" not in rec:
        raise MinibotsError(f"{rec['file']} holds no decision period or rewards (an older "
                            f"recording): rerun `minibots evaluate --run {run_dir} --out "
                            f"FILE.csv --motion {motion} --record 4`")
    run, e, note = select_episode(rec, run, episode)
    T = int(rec["steps"][run, e])
    dtype = np.float64 if continuous else np.int64
    xs = rec["xs"][run, e, :T + 1].astype(dtype)
    ys = rec["ys"][run, e, :T + 1].astype(dtype)
    arrival = rec["arrival"][run, e].astype(np.int64)
    d2, g = episode_states(xs, ys, arrival, _parked_obstacles(run_dir))
    ep = Episode(
        rec=rec, motion=motion, decision_s=float(rec["decision_s"]) if continuous else 0.0,
        run=run, episode=e, steps=T, xs=xs, ys=ys,
        rewards=rec["rewards"][run, e, :T].astype(np.float64), arrival=arrival,
        robot_causes=[_causes(rec, int(f)) for f in rec["robot_flags"][run, e]],
        step_limit="step_limit" in _causes(rec, int(rec["flags"][run, e])),
        nearest=np.sqrt(d2), distance_class=distance_class(d2), gradient=g)
    return ep, note


def outcome(ep: Episode, short: bool = False) -> str:
    """One line: success in T steps (decisions), or each failing robot with its causes
    (short: the causes alone)."""
    count = f"{ep.steps} {ep.unit}s"
    if ep.success:
        took = count + ep.took(ep.steps)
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
