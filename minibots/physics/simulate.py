"""The ``minibots simulate`` driver: motion patterns or heading sequences for many robots.

``build_spec`` checks the command line's choices and names the flag of anything wrong;
``simulate`` integrates every (pattern or heading sequence, motor speed) case for
``robots`` copies at once in one RobotBatch, records a decimated trajectory, and measures
what physics.md section 5 tabulates. No printing: progress goes to a callback, results
come back as a SimResult for ``output.write_sim``.

Noise streams: copy k of every case uses the stream of (seed, k), so cases are compared
on common random numbers, and robot 0 of a case can be rerun alone bit for bit (the
figure's full-rate zoom does exactly that).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from collections.abc import Callable

import numpy as np

from ..config import Config
from ..errors import MinibotsError
from .. import layout as L
from .batch import PATTERNS, RobotBatch, noise_states, record_count
from .oracles import oracle
from .params import Robot, ticks

PATTERN_HELP = "fwd, back, cw, ccw, D+, D-, E+, E-, stop"
HEADING = "heading"
ZOOM_CYCLES = 3
PROGRESS_CHUNK_S = 0.05


@dataclass(frozen=True)
class Case:
    """One simulated condition: a pattern (or heading sequence) at one motor speed."""

    pattern: str                                   # 'fwd', 'D+>E+', or 'heading'
    omega_rad_s: float
    signs: tuple[tuple[int, int], ...] = ()        # (s_D, s_E) per equal-length segment
    headings_deg: tuple[float, ...] = ()           # chi per decision (heading mode)

    @property
    def label(self) -> str:
        return f"{self.pattern}@{self.omega_rad_s:g}"


@dataclass(frozen=True)
class SimSpec:
    """What to simulate (validated by build_spec)."""

    cases: tuple[Case, ...]
    seconds: float
    robots: int = 1
    seed: int = 0
    sample_hz: float = 1000.0
    settle_s: float = 0.5
    phase_deg: float = 0.0
    csv_robots: int | None = None      # copies per case written to the CSV (None: all)


@dataclass
class SimResult:
    """Trajectories and measurements of one ``simulate`` call."""

    config: Config
    spec: SimSpec
    t_s: np.ndarray                    # (samples,) sample times, t = 0 included
    rec: np.ndarray                    # (samples, R_COUNT, columns) recorded robots
    rec_ids: list[tuple[int, int]]     # (case, copy) of each column of rec
    cases: list[dict] = field(default_factory=list)
    zoom: list[dict] = field(default_factory=list)
    substeps: int = 0
    wall_seconds: float = 0.0


def parse_list(flag: str, values: list[str] | None) -> list[str]:
    """Comma-separated and repeated values of one flag, in order."""
    out = [v.strip() for text in values or [] for v in str(text).split(",")]
    if any(not v for v in out):
        raise MinibotsError(f"{flag} {','.join(values)!r}: expected comma-separated values "
                            f"without empty entries")
    return out


def parse_pattern(text: str) -> tuple[str, tuple[tuple[int, int], ...]]:
    """A pattern name or a '>'-joined sequence of them (each runs an equal share)."""
    names = []
    for part in text.split(">"):
        key = part.strip()
        key = key.lower() if key.lower() in ("fwd", "back", "cw", "ccw", "stop") else key.upper()
        if key not in PATTERNS:
            raise MinibotsError(f"--pattern {text!r}: expected one of {PATTERN_HELP} or a "
                                f"sequence such as 'D+>E+'")
        names.append(key)
    return ">".join(names), tuple(PATTERNS[n] for n in names)


def _number(flag: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise MinibotsError(f"{flag} {text!r}: expected a number")
    return value


def build_spec(robot: Robot, patterns: list[str] | None = None,
               omegas: list[str] | None = None, headings: list[str] | None = None,
               seconds: float | None = None, robots: int = 1, seed: int = 0,
               sample_hz: float = 1000.0, settle_s: float = 0.5, phase_deg: float = 0.0,
               csv_robots: int | None = None) -> SimSpec:
    """Check the command line's choices against the robot; MinibotsError names the flag."""
    c = robot.control
    dt = robot.solver.dt_s
    omega_texts = parse_list("--omega", omegas)
    speeds = [_number("--omega", o) for o in omega_texts] or [c.omega_nom_rad_s]
    for text, w in zip(omega_texts, speeds):
        if w < 0:
            raise MinibotsError(f"--omega {text}: expected a motor speed >= 0 rad/s (the "
                                f"pattern gives the signs)")
    if len(set(speeds)) != len(speeds):
        raise MinibotsError(f"--omega {','.join(omega_texts)}: the same speed is listed twice")
    heading_texts = parse_list("--heading", headings)
    pattern_texts = parse_list("--pattern", patterns)
    if heading_texts and pattern_texts:
        raise MinibotsError("--heading and --pattern: give one or the other")
    if heading_texts:
        chis = tuple(_number("--heading", h) for h in heading_texts)
        cases = tuple(Case(HEADING, w, headings_deg=chis) for w in speeds)
        if seconds is None:
            seconds = len(chis) * c.decision_s
    else:
        parsed = [parse_pattern(p) for p in pattern_texts or ["fwd"]]
        if len({name for name, _ in parsed}) != len(parsed):
            raise MinibotsError(f"--pattern {','.join(pattern_texts)}: a pattern is listed twice")
        cases = tuple(Case(name, w, signs=signs) for name, signs in parsed for w in speeds)
        if seconds is None:
            seconds = c.decision_s
    if not math.isfinite(seconds) or seconds <= 0:
        raise MinibotsError(f"--seconds {seconds}: expected a duration > 0")
    if round(seconds / dt) > 10 ** 10:
        raise MinibotsError(f"--seconds {seconds}: more than 1e10 integration steps")
    if robots < 1 or robots > 100_000:
        raise MinibotsError(f"--robots {robots}: expected 1 to 100000 copies per case")
    if len(cases) * robots > 1_000_000:
        raise MinibotsError(f"--robots {robots}: {len(cases)} cases x {robots} copies is more "
                            f"than 1,000,000 robots")
    if seed < 0:
        raise MinibotsError(f"--seed {seed}: expected an integer >= 0")
    if not (math.isfinite(sample_hz) and 0 < sample_hz <= 1.0 / dt):
        raise MinibotsError(f"--sample-hz {sample_hz}: expected a rate in (0, {1 / dt:g}] "
                            f"(1 / robot.solver.dt_s)")
    if not (math.isfinite(settle_s) and 0 <= settle_s < seconds):
        raise MinibotsError(f"--settle {settle_s}: expected 0 <= settle < --seconds = {seconds}")
    if not math.isfinite(phase_deg):
        raise MinibotsError(f"--phase-deg {phase_deg}: expected a number")
    if phase_deg != 0.0 and c.phase_lock:
        raise MinibotsError(f"--phase-deg {phase_deg}: an initial phase offset needs free "
                            f"phase (--set robot.control.phase_lock=false)")
    if csv_robots is not None and not 0 <= csv_robots <= robots:
        raise MinibotsError(f"--csv-robots {csv_robots}: expected 0 to --robots = {robots}")
    return SimSpec(cases, float(seconds), robots, seed, float(sample_hz), float(settle_s),
                   float(phase_deg), csv_robots)


# ------------------------------------------------------------------ integration

@dataclass
class _Plan:
    """Step counts of every event of a run."""

    total: int
    settle: int
    decision: int                      # steps per decision
    segments: list[list[int]]          # per case: steps at which each segment starts


def _plan(robot: Robot, spec: SimSpec) -> _Plan:
    dt = robot.solver.dt_s
    n_tick, n_dec_ticks = ticks(robot)
    total = round(spec.seconds / dt)
    segments = []
    for case in spec.cases:
        if case.pattern == HEADING:
            starts = [k * n_tick * n_dec_ticks for k in range(len(case.headings_deg))]
        else:
            starts = [round(k * total / len(case.signs)) for k in range(len(case.signs))]
        segments.append([s for s in starts if s < total] or [0])
    return _Plan(total, round(spec.settle_s / dt), n_tick * n_dec_ticks, segments)


def _command(batch: RobotBatch, case: Case, robots: slice, segment: int) -> None:
    if case.pattern == HEADING:
        batch.set_heading(math.radians(case.headings_deg[segment]), robots,
                          omega_translate=case.omega_rad_s)
    else:
        s_d, s_e = case.signs[segment]
        batch.set_pattern((s_d * case.omega_rad_s, s_e * case.omega_rad_s), robots)


def _integrate(batch: RobotBatch, spec: SimSpec, plan: _Plan, copies: int, begin: int,
               until: int, rec: np.ndarray | None = None, rec_cols: np.ndarray | None = None,
               rec_every: int = 1, snapshots: frozenset[int] = frozenset(),
               on_chunk: Callable[[int], None] | None = None) -> dict[int, np.ndarray]:
    """Run ``copies`` robots per case from step ``begin`` to ``until``, applying each
    case's segment commands on time. With ``rec``, row 0 gets the state at ``begin`` and
    row j the state j * rec_every steps later. Returns (X, Y, psi) of every robot at the
    snapshot steps."""
    chunk = max(1, round(PROGRESS_CHUNK_S / batch.dt))
    events = {begin, until} | {s for s in snapshots if begin <= s <= until}
    for segs in plan.segments:
        events |= {s for s in segs if begin <= s <= until}
    events = sorted(events | set(range(begin, until, chunk)))
    taken = {}
    sample = 1
    if rec is not None:
        _record_now(batch, rec, rec_cols, 0)
    for a, b in zip(events, events[1:] + [None]):
        for c, case in enumerate(spec.cases):
            if a in plan.segments[c]:
                _command(batch, case, slice(c * copies, (c + 1) * copies),
                         plan.segments[c].index(a))
        if a in snapshots:
            taken[a] = batch.state[[L.S_X, L.S_Y, L.S_PSI]].copy()
        if b is None:
            break
        if rec is None:
            batch.advance(b - a)
        else:
            first = rec_every - (a - begin) % rec_every
            count = record_count(b - a, rec_every, first)
            batch.advance(b - a, rec[sample:sample + count], rec_cols, rec_every, first)
            sample += count
        if on_chunk is not None:
            on_chunk(b)
    return taken


def _record_now(batch: RobotBatch, rec: np.ndarray, rec_cols: np.ndarray, row: int) -> None:
    """Write the batch's current state into rec[row] (the t = 0 sample)."""
    rows = [L.S_X, L.S_Y, L.S_PSI, L.S_W_D, L.S_W_E, L.S_NA, L.S_NB, L.S_NC, L.S_UNLOADED]
    cols = np.flatnonzero(rec_cols >= 0)
    rec[row][:, rec_cols[cols]] = batch.state[rows][:, cols]


def _new_batch(robot: Robot, spec: SimSpec, copies: int) -> RobotBatch:
    streams = noise_states(spec.seed, spec.robots)[:copies]
    batch = RobotBatch(robot, len(spec.cases) * copies, rng=np.tile(streams, (len(spec.cases), 1)))
    if spec.phase_deg:
        batch.state[L.S_TH_E] = math.remainder(math.radians(spec.phase_deg), 2 * math.pi)
    return batch


def simulate(config: Config, spec: SimSpec,
             progress: Callable[[int, int, int], None] | None = None) -> SimResult:
    """Integrate every case of ``spec`` for the robot of ``config``; measure section 5.
    ``progress(steps done, steps in all, robots)`` is called after every chunk."""
    robot = config.robot
    plan = _plan(robot, spec)
    dt = robot.solver.dt_s
    n_cases, copies = len(spec.cases), spec.robots
    batch = _new_batch(robot, spec, copies)
    # copies whose trajectory is sampled: those of the CSV, at least copy 0 (the figure)
    csv_copies = copies if spec.csv_robots is None else spec.csv_robots
    rec_ids = [(c, k) for c in range(n_cases) for k in range(max(csv_copies, 1))]
    rec_cols = np.full(batch.n, -1, np.int64)
    for col, (c, k) in enumerate(rec_ids):
        rec_cols[c * copies + k] = col
    rec_every = max(1, round(1.0 / (spec.sample_hz * dt)))
    samples = 1 + plan.total // rec_every
    rec = np.zeros((samples, L.R_COUNT, len(rec_ids)))
    decisions = plan.total // plan.decision
    snapshots = frozenset({0, plan.settle, plan.total}
                          | {k * plan.decision for k in range(decisions + 1)})
    report = (lambda step: progress(step, plan.total, batch.n)) if progress else None
    batch.advance(0)  # load (or compile) the kernel before the clock starts
    tic = time.perf_counter()
    taken = _integrate(batch, spec, plan, copies, 0, plan.total, rec, rec_cols, rec_every,
                       snapshots, report)
    wall = time.perf_counter() - tic
    result = SimResult(config, spec, np.arange(samples) * rec_every * dt, rec, rec_ids,
                       substeps=plan.total * batch.n, wall_seconds=wall)
    result.cases = [_measure(robot, spec, plan, c, batch, taken) for c in range(n_cases)]
    result.zoom = _zoom(robot, spec, plan, batch)
    return result


# ------------------------------------------------------------------ measurements

def _measure(robot: Robot, spec: SimSpec, plan: _Plan, c: int, batch: RobotBatch,
             taken: dict[int, np.ndarray]) -> dict:
    """Section-5 quantities of case c over its copies."""
    case = spec.cases[c]
    sel = slice(c * spec.robots, (c + 1) * spec.robots)
    dt = robot.solver.dt_s
    start, end = taken[plan.settle][:, sel], taken[plan.total][:, sel]
    span = (plan.total - plan.settle) * dt
    vx = (end[0] - start[0]) / span * 1e3
    vy = (end[1] - start[1]) / span * 1e3
    yaw = np.degrees(end[2] - start[2]) / span
    diag = batch.diag[:, sel].astype(float)
    steps = diag[L.D_STEPS]
    row = {
        "pattern": case.pattern, "omega_rad_s": case.omega_rad_s, "robots": spec.robots,
        "seconds": spec.seconds, "settle_s": spec.settle_s,
        "vx_mm_s": float(vx.mean()), "vy_mm_s": float(vy.mean()),
        "speed_mm_s": float(np.hypot(vx, vy).mean()),
        "yaw_rate_deg_s": float(yaw.mean()),
        "speed_mm_s_std": _std(np.hypot(vx, vy)), "yaw_rate_deg_s_std": _std(yaw),
        "unloaded_share": float((diag[L.D_UNLOADED] / steps).mean()),
        "hop_share": float((diag[L.D_HOP] / steps).mean()),
        "stick_share": float((diag[L.D_STICK] / steps).mean()),
        "pgs_sweeps_per_step": float((diag[L.D_SWEEPS] / steps).mean()),
        "pgs_capped_share": float((diag[L.D_SWEEP_CAP] / steps).mean()),
    }
    if case.pattern != HEADING and case.omega_rad_s > 0:
        cycles_per_s = case.omega_rad_s / (2 * math.pi)
        row["step_per_cycle_um"] = row["speed_mm_s"] * 1e3 / cycles_per_s
    if len(case.signs) == 1:
        ref = oracle(case.pattern, robot, case.omega_rad_s) if case.omega_rad_s > 0 else None
        if ref is not None:
            row["oracle_quantity"], row["oracle_value"] = ref
    decisions = plan.total // plan.decision
    dx, dy, dpsi, ends = [], [], [], []
    for k in range(decisions):
        a, b = taken[k * plan.decision][:, sel], taken[(k + 1) * plan.decision][:, sel]
        cos, sin = np.cos(a[2]), np.sin(a[2])      # displacement in the start heading's frame
        ddx, ddy = b[0] - a[0], b[1] - a[1]
        dx.append((cos * ddx + sin * ddy) * 1e6)
        dy.append((-sin * ddx + cos * ddy) * 1e6)
        dpsi.append(np.degrees(b[2] - a[2]))
        ends.append({"t_s": (k + 1) * plan.decision * dt, "X_um": float(b[0].mean() * 1e6),
                     "Y_um": float(b[1].mean() * 1e6), "psi_deg": float(np.degrees(b[2]).mean())})
    row["decisions"] = decisions
    if decisions:
        for key, values in (("dx_um", dx), ("dy_um", dy), ("dpsi_deg", dpsi)):
            flat = np.concatenate(values)
            row[f"{key}_mean"] = float(flat.mean())
            row[f"{key}_std"] = _std(flat)
        row["decision_ends"] = ends
    row["final_X_um_mean"] = float(end[0].mean() * 1e6)
    row["final_Y_um_mean"] = float(end[1].mean() * 1e6)
    row["final_psi_deg_mean"] = float(np.degrees(end[2]).mean())
    return row


def _std(values: np.ndarray) -> float:
    """Sample standard deviation (0 for a single value)."""
    return float(np.std(values, ddof=1)) if len(values) > 1 else 0.0


def zoom_window(case: Case, robot: Robot, seconds: float) -> tuple[float, float]:
    """(start, end) in s of the figure's full-rate zoom: a few motor cycles around t = 1 s."""
    span = ZOOM_CYCLES * 2 * math.pi / case.omega_rad_s if case.omega_rad_s > 0 else 0.02
    span = min(span, 0.06, seconds)
    start = min(max(0.0, 1.0 - span / 2), seconds - span)
    return start, start + span


def _zoom(robot: Robot, spec: SimSpec, plan: _Plan, batch: RobotBatch) -> list[dict]:
    """Copy 0 of every case rerun alone, sampled at every step inside its zoom window."""
    dt = robot.solver.dt_s
    windows = [(round(a / dt), round(b / dt))
               for a, b in (zoom_window(case, robot, spec.seconds) for case in spec.cases)]
    begin = min(a for a, _ in windows)
    until = min(plan.total, max(b for _, b in windows))
    single = _new_batch(robot, spec, 1)
    _integrate(single, spec, plan, 1, 0, begin)
    rec = np.zeros((until - begin + 1, L.R_COUNT, len(spec.cases)))
    cols = np.arange(len(spec.cases), dtype=np.int64)
    _integrate(single, spec, plan, 1, begin, until, rec, cols)
    out = []
    for c, (a, b) in enumerate(windows):
        i, j = a - begin, min(b, until) - begin
        out.append({"case": c, "t_s": np.arange(a, a + j - i + 1) * dt,
                    "X_um": rec[i:j + 1, L.R_X, c] * 1e6, "Y_um": rec[i:j + 1, L.R_Y, c] * 1e6,
                    "psi_deg": np.degrees(rec[i:j + 1, L.R_PSI, c])})
    return out


def robot_for(config: Config, noise: bool | None) -> Config:
    """The config with the --noise/--no-noise choice applied."""
    if noise is None or noise:
        if noise and config.robot.control.noise == 0.0:
            raise MinibotsError("--noise: robot.control.noise is 0; set the amplitude with "
                                "--set robot.control.noise=0.05")
        return config
    control = replace(config.robot.control, noise=0.0)
    return replace(config, robot=replace(config.robot, control=control))
