"""Typed configuration: dataclasses with one documented default per key, YAML loading,
dotted ``--set`` overrides and validation that names the key, the value and what was
expected (per key in ``minibots.config_check``, across keys here).

Precedence: dataclass defaults < the YAML file < ``--set KEY=VALUE`` overrides.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import yaml

from .config_check import documented, from_mapping
from .errors import ConfigError
from .models import GRID, MODELS, family
from .physics.params import Robot

# Limits no sensible run reaches (docs/cli.md): far beyond the paper's budgets, and low
# enough that one call of a kernel stays short enough for Ctrl-C to be honoured soon.
MAX_TRAIN_EPISODES = 10**12      # the paper trains 25,000,000
MAX_STEPS = 100_000              # train.max_steps; the paper truncates at 200
MAX_TEST_EPISODES = 10**9        # eval.episodes and `evaluate --episodes`; the paper: 1,000
MAX_CURVE_EPISODES = 1_000_000   # eval.curve_episodes (one curve test is not stoppable)


@dataclass(frozen=True)
class Scenario:
    """Board, zone, goals and start rules (method.md sections 1-2); robots = len(goals)."""

    name: str = documented("scenario name, recorded with every result", default="custom")
    board_cm: int = documented("board side in cm; the lattice is 0..board_cm on both axes",
                         "positive", default=30)
    zone: dict = documented("restricted zone, inclusive lattice ranges {x: [lo, hi], y: [lo, hi]}",
                      default_factory=lambda: {"x": [12, 18], "y": [12, 18]})
    goals: list = documented("one goal point [x, y] per robot",
                       default_factory=lambda: [[11, 15], [15, 19], [19, 15], [15, 11]])
    starts: Any = documented("'perimeter' (uniform on the board's edge points) or one "
                       "{x: 'c +- r', y: 'c +- r'} per robot (integers in [c - r, c + r])",
                       default="perimeter")
    min_spacing_cm: float = documented("every pair of start points at least this far apart (cm); "
                                 "starts are always more than a body diameter apart",
                                 "non_negative", default=0.0)
    start_draw: Literal["rejection", "spaced"] = documented(
        "how start points are drawn: rejection (every robot at once, all redrawn until "
        "every pair is far enough apart; scenario f's) or spaced (starts: perimeter only; "
        "the same distribution in a few draws however crowded the edge, docs/method.md "
        "section 2)", default="rejection")


@dataclass(frozen=True)
class Reward:
    """Reward of method.md section 4 and its reading switches (section 7)."""

    k: float = documented("weight of the proximity penalty", "non_negative", default=1.0)
    c: float = documented("constant cost of a non-terminal step", "non_negative", default=0.5)
    L: float = documented("terminal reward magnitude: +L at the goal, -L on failure",
                    "positive", default=1000.0)
    step_cost: Literal["per_cm", "per_step"] = documented(
        "per_cm scales the non-terminal reward by the step length (sqrt 2 on diagonals)",
        default="per_cm")
    gradient: Literal["new", "old"] = documented(
        "gradient sign choosing b = 1.5: the one this step produced (new) or the state's (old)",
        default="new")


@dataclass(frozen=True)
class Epsilon:
    """Epsilon-greedy schedule: start * decay^(episode // every), 0 after the explore share."""

    start: float = documented("initial exploration rate", "probability", default=0.9)
    decay: float = documented("multiplier applied every `every` episodes", "probability",
                        default=0.999)
    every: int = documented("episodes between two decays", "positive", default=2500)
    explore_fraction: float = documented("share of the episodes with epsilon > 0", "probability",
                                   default=0.8)


@dataclass(frozen=True)
class Train:
    """Learning budget, rates and the training-side reading switches."""

    episodes: int = documented("training episodes per run (the paper: 25,000,000 double, "
                         "5,000,000 single)", "positive", MAX_TRAIN_EPISODES,
                               default=25_000_000)
    runs: int = documented("independent runs, each from its own seed", "positive", default=20)
    seed: int = documented("master seed; run r's stream derives from (seed, r)", "non_negative",
                     default=0)
    gamma: float = documented("discount factor", "probability", default=0.99)
    eta: float = documented("learning rate", "probability", default=0.01)
    max_steps: int = documented("joint steps before an episode is truncated", "positive",
                                MAX_STEPS, default=200)
    truncation: Literal["fail", "bootstrap"] = documented(
        "fail: reaching max_steps gives every moving robot -L and a terminal update",
        default="fail")
    discount: Literal["per_step", "per_cm"] = documented(
        "per_cm discounts the bootstrap by gamma^(step length)", default="per_step")
    parallel_episodes: int = documented(
        "motion.model surrogate / ode: episodes of a run stepped in lockstep (one batched "
        "physics call advances every robot of all of them; the Q updates are applied in a "
        "fixed order, so results do not depend on the thread count)", "positive",
        default=16)
    checkpoint_every_s: float = documented(
        "seconds of wall time between checkpoints of `minibots train` (tables, generator "
        "states, curve; 0: only on Ctrl-C / SIGTERM); results do not depend on it",
        "non_negative", default=300.0)
    epsilon: Epsilon = field(default_factory=Epsilon)


@dataclass(frozen=True)
class Env:
    """Environment reading switches (method.md section 7)."""

    move_order: Literal["simultaneous", "sequential"] = documented(
        "sequential: robots move one at a time in random order, each checked against the "
        "others' current positions", default="simultaneous")
    goal_obstacles: bool = documented("another robot's goal point is an obstacle", default=True)
    parked_obstacles: bool = documented(
        "robots parked on their goal count in distances and collisions", default=True)


@dataclass(frozen=True)
class Eval:
    """Greedy tests: the final one per run and the learning-curve points."""

    episodes: int = documented("test episodes per run after training", "positive",
                               MAX_TEST_EPISODES, default=1000)
    curve_points: int = documented("learning-curve points during training (0 = none)",
                             "non_negative", default=20)
    curve_episodes: int = documented("test episodes per run at each curve point", "positive",
                                     MAX_CURVE_EPISODES, default=100)
    seed: int | None = documented("seed of the test episodes (null: train.seed); always a stream "
                            "apart from the training streams", "non_negative", default=None)


@dataclass(frozen=True)
class Motion:
    """What an action does (physics.md section 8): a lattice move, or one decision period."""

    model: Literal[MODELS] = documented(
        "grid: one lattice point in the heading; ode: the robot: dynamics are integrated; "
        "surrogate: the robot's motion drawn from motion.calibration (statistics of ode)",
        default=GRID)
    action: Literal["cell", "hold"] = documented(
        "surrogate / ode: what an action does. cell: the robot drives to the neighbouring "
        "lattice point under closed-loop control, one action = one grid move (physics.md "
        "9); hold: it holds the heading a * 45 degrees for one decision period (section 8)",
        default="cell")
    decision_s: float | None = documented(
        "decision period of surrogate / ode in s (null: robot.control.decision_s)",
        "positive", default=None)
    check_s: float = documented(
        "interval of the failure, collision and goal checks inside a decision (s); an "
        "integer multiple of robot.solver.dt_s dividing the decision period", "positive",
        default=0.01)
    max_decisions: int = documented(
        "action hold: decisions before a surrogate / ode episode is truncated (a lattice "
        "cell takes 3-4 decisions, a 45 degree turn about 4; cell moves use train.max_steps)",
        "positive", default=2000)
    steer_s: float = documented(
        "action cell: the controller aims the heading at the move's target every steer_s "
        "(s); an integer multiple of check_s", "positive", default=0.1)
    arrive_mm: float = documented(
        "action cell: a robot has arrived when its centre is this close to its target (mm); "
        "then it stops and waits for the others", "positive", default=0.2)
    move_timeout_s: float = documented(
        "action cell: a joint step ends after this long (s); the robots not arrived fail "
        "with cause stalled", "positive", default=60.0)
    cell_solver: Literal["fast", "spec"] = documented(
        "ode, action cell: the integration of the moves. fast: dt 1/60 ms and PGS tolerance "
        "1e-3 in place of the spec's robot.solver.dt_s 1e-5 and pgs_tolerance 1e-7 (when "
        "both are at those values), every oracle of docs/robot.md within 1 % of the spec's "
        "setting; spec: robot.solver as configured (docs/robot.md, 'Step size')",
        default="fast")
    zone_check: Literal["region", "nearest_point"] = documented(
        "surrogate / ode: when a centre is in the zone. region: inside the rectangle the "
        "zone's lattice points span (physics.md 8-9); nearest_point: its nearest lattice "
        "point is a zone point, a reading that forbids the midpoint of a diagonal the grid "
        "allows past the zone's corner (docs/motion.md, 'The zone rule')", default="region")
    board_margin_cm: float = documented(
        "off board when a centre leaves [-margin, board_cm + margin]: robots start on the "
        "board's edge and their centre wobbles by microns while they turn in place",
        "non_negative", default=0.1)
    initial_heading: Any = documented(
        "each robot's heading psi at the start of an episode: random (uniform) or degrees",
        default="random")
    calibration: str | None = documented(
        "surrogate: per-decision statistics written by `minibots calibrate` (null: the "
        "file shipped for the default robot, minibots/motion/calibration_default.yaml)",
        default=None)

    def __post_init__(self):
        h = self.initial_heading
        if h != "random" and (isinstance(h, bool) or not isinstance(h, (int, float))
                              or not math.isfinite(h)):
            raise ConfigError(f"motion.initial_heading = {h!r}: expected random or a "
                              f"heading in degrees")


@dataclass(frozen=True)
class Config:
    """Everything one training needs; `config.yaml` in a run directory is this, resolved."""

    scenario: Scenario = documented(
        "a built-in name (single, a-f), a family ({family: ring, robots: n}, minibots/"
        "families.py) or an inline scenario mapping",
        default_factory=lambda: Scenario(**builtin_scenarios()[DEFAULT_SCENARIO]))
    algorithm: Literal["double", "double_paper", "single"] = documented(
        "double: van Hasselt's target; double_paper: the paper's printed max_a' B(s', a'); "
        "single: Q-learning", default="double")
    reward: Reward = field(default_factory=Reward)
    train: Train = field(default_factory=Train)
    env: Env = field(default_factory=Env)
    eval: Eval = field(default_factory=Eval)
    robot: Robot = field(default_factory=Robot)
    motion: Motion = field(default_factory=Motion)

    def __post_init__(self):
        check_motion(self)


def decision_seconds(config: Config) -> float:
    """The decision period of the surrogate / ode motion models (s)."""
    m = config.motion
    return config.robot.control.decision_s if m.decision_s is None else m.decision_s


def check_motion(config: Config) -> None:
    """Cross-key checks of the motion: section against the robot's time steps (those of
    the fast cell-move setting when it applies)."""
    from .motion.cell_solver import cell_robot

    m, dt = config.motion, cell_robot(config).solver.dt_s
    step = ("the dt_s of motion.cell_solver: fast" if dt != config.robot.solver.dt_s
            else "robot.solver.dt_s")
    n = round(m.check_s / dt)
    if n < 1 or abs(n * dt - m.check_s) > 1e-9 * m.check_s:
        raise ConfigError(f"motion.check_s = {m.check_s!r}: expected an integer multiple "
                          f"(>= 1) of {step} = {dt!r}")
    decision = decision_seconds(config)
    k = round(decision / m.check_s)
    if k < 1 or abs(k * m.check_s - decision) > 1e-9 * decision:
        raise ConfigError(f"motion.check_s = {m.check_s!r}: expected to divide the decision "
                          f"period {decision!r} s into whole intervals")
    if m.action != "cell":
        return
    for key in ("steer_s", "move_timeout_s"):
        value = getattr(m, key)
        k = round(value / m.check_s)
        if k < 1 or abs(k * m.check_s - value) > 1e-9 * value:
            raise ConfigError(f"motion.{key} = {value!r}: expected an integer multiple "
                              f"(>= 1) of motion.check_s = {m.check_s!r}")
    if family(m.model).continuous and config.env.move_order == "sequential":
        raise ConfigError("env.move_order = 'sequential': cell moves (motion.action: cell) "
                          "move every robot at once; expected simultaneous, or "
                          "motion.action: hold")


# ---------------------------------------------------------------------------- loading

DEFAULT_SCENARIO = "f"
# libyaml's parser when PyYAML has it (the same documents, ten times faster to read).
_BASE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Loader(_BASE_LOADER):
    """The safe loader, refusing a key given twice in one mapping (YAML keeps the last)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode) and key_node.tag != "tag:yaml.org,2002:merge":
                if key_node.value in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {key_node.value!r} is given twice",
                        key_node.start_mark)
                seen.add(key_node.value)
        return super().construct_mapping(node, deep)


_LOADER = _Loader
INLINE_REQUIRED = ("name", "goals", "starts")


def builtin_scenarios() -> dict[str, dict]:
    """The scenarios shipped with the package (minibots/scenarios.yaml), by name."""
    text = resources.files("minibots").joinpath("scenarios.yaml").read_text()
    return yaml.load(text, Loader=_LOADER)


def read_yaml(path: str | Path) -> dict:
    """A YAML file's top-level mapping, or a ConfigError saying why it cannot be read."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read config file {path}: {exc.strerror or exc}") from None
    text = _utf8(path, raw)
    try:
        data = yaml.load(text, Loader=_LOADER)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "malformed YAML"
        raise ConfigError(f"malformed YAML in {path}{where}: {problem}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of config keys at the top level, "
                          f"got {type(data).__name__}")
    return data


def _utf8(path: Path, raw: bytes) -> str:
    """The text of a config file, which must be UTF-8 (ASCII included)."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        utf16 = " (it looks like UTF-16)" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else ""
        raise ConfigError(f"{path} is not UTF-8 text: byte {raw[exc.start]:#04x} at offset "
                          f"{exc.start}{utf16}; save it as UTF-8") from None


def parse_override(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` with the value parsed as YAML."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"--set {text!r}: expected KEY=VALUE, e.g. --set reward.k=5")
    try:
        value = yaml.load(raw, Loader=_LOADER) if raw.strip() else None
    except yaml.YAMLError:
        raise ConfigError(f"--set {key}: cannot parse {raw!r} as a YAML value") from None
    return key, value


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply ``--set KEY=VALUE`` texts to a nested mapping (see set_keys)."""
    return set_keys(data, [parse_override(text) for text in overrides])


def set_keys(data: dict, pairs, where: str = "--set") -> dict:
    """Set dotted keys in a copy of a nested mapping (a built-in scenario name is expanded
    first); ``where`` names the source of the pairs in errors."""
    data = dict(data)
    for key, value in pairs:
        parts = key.split(".")
        if parts[0] == "scenario" and len(parts) > 1 and not isinstance(data.get("scenario"),
                                                                         dict):
            # Editing a named (or the default) scenario: start from its full mapping.
            data["scenario"] = dict(_scenario_mapping(data.get("scenario", DEFAULT_SCENARIO)))
        node = data
        for depth, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            elif not isinstance(child, dict):
                raise ConfigError(f"{where} {key}: {'.'.join(parts[:depth + 1])} is "
                                  f"{child!r}, not a mapping")
            else:
                child = node[part] = dict(child)
            node = child
        node[parts[-1]] = value
    return data


def load_config(path: str | Path | None = None, overrides: list[str] | None = None) -> Config:
    """Defaults, then the YAML file, then overrides; validated (geometry included)."""
    data = read_yaml(path) if path is not None else {}
    data = apply_overrides(data, overrides or [])
    config = from_dict(data)
    from .world import build_world  # numba-backed; imported only when a config is built

    build_world(config.scenario)
    return config


def from_dict(data: dict) -> Config:
    """A validated Config from a nested mapping (missing keys take their defaults)."""
    data = dict(data)
    if "scenario" in data:
        data["scenario"] = _scenario_mapping(data["scenario"])
    return from_mapping(Config, data)


def to_dict(config: Any) -> dict:
    """The fully resolved config as plain YAML-ready data."""
    return dataclasses.asdict(config)


def dump_yaml(config: Config) -> str:
    """The resolved config as YAML (what a run directory's config.yaml holds)."""
    return yaml.safe_dump(to_dict(config), sort_keys=False, default_flow_style=None)


def _scenario_mapping(value: Any) -> Any:
    """A built-in scenario's mapping by name, a family's (minibots.families), or a checked
    inline mapping as given."""
    if isinstance(value, str):
        known = builtin_scenarios()
        if value not in known:
            raise ConfigError(f"scenario = {value!r}: expected one of {', '.join(known)} "
                              f"or an inline scenario mapping")
        return known[value]
    if isinstance(value, dict) and "family" in value:
        from .families import expand

        return expand(value)
    if isinstance(value, dict):
        missing = [k for k in INLINE_REQUIRED if k not in value]
        if missing:
            raise ConfigError(f"scenario: an inline scenario needs {', '.join(INLINE_REQUIRED)}; "
                              f"missing {', '.join(missing)}")
    return value


def documented_defaults() -> str:
    """Every key with its default and its docstring as a comment (configs/defaults.yaml)."""
    lines = ["# Every config key with its default (generated by `minibots config --defaults`).",
             "# A config file sets only what differs; `--set KEY=VALUE` overrides any key.",
             "# Built-in scenarios: " + ", ".join(builtin_scenarios()) +
             " (minibots/scenarios.yaml); the default",
             "# below is scenario f written out inline, the form a new scenario takes; an inline",
             "# scenario must give name, goals and starts, the rest default to a 30 cm board,",
             "# the central 7 x 7 zone and min_spacing_cm 0.", ""]

    def emit(cls, obj, indent):
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            value = getattr(obj, f.name)
            pad = "  " * indent
            if dataclasses.is_dataclass(hints[f.name]):
                doc = (hints[f.name].__doc__ or "").strip().splitlines()[0]
                lines.append(f"{pad}{f.name}:  # {doc}")
                emit(hints[f.name], value, indent + 1)
                continue
            text = yaml.safe_dump({f.name: value}, default_flow_style=True, width=1000)
            text = text.strip()[1:-1]  # drop the flow mapping's braces
            lines.append(f"{pad}{text}  # {f.metadata.get('doc', '')}")

    emit(Config, Config(), 0)
    return "\n".join(lines) + "\n"
