"""The typed config: keys, overrides, validation messages, shipped files (in-process)."""

from __future__ import annotations

import dataclasses
import re
import time
import typing
from pathlib import Path

import pytest
import yaml

from conftest import CONFIGS, HEXA_SCENARIO, write_yaml
from minibots.config import (Config, Scenario, apply_overrides, builtin_scenarios,
                             documented_defaults, dump_yaml, from_dict, load_config, to_dict)
from minibots.errors import ConfigError, MinibotsError

pytestmark = pytest.mark.unit


def resolved(config: Config, dotted: str):
    node = config
    for part in dotted.split("."):
        node = getattr(node, part)
    return node


def leaf_keys(cls, prefix: str = "") -> set[str]:
    """Every dotted leaf key of a config dataclass."""
    hints = typing.get_type_hints(cls)
    keys = set()
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(hints[f.name]):
            keys |= leaf_keys(hints[f.name], f"{prefix}{f.name}.")
        else:
            keys.add(prefix + f.name)
    return keys


def flatten(data: dict, prefix: str = "") -> set[str]:
    """Dotted leaf keys of nested YAML data (scenario.zone is one value)."""
    keys = set()
    for key, value in data.items():
        if isinstance(value, dict) and key != "zone":
            keys |= flatten(value, f"{prefix}{key}.")
        else:
            keys.add(prefix + key)
    return keys


def config_error(overrides=None, path=None) -> str:
    """The message of the ConfigError that loading raises; it must be one line."""
    with pytest.raises(ConfigError) as info:
        load_config(path, overrides or [])
    message = str(info.value)
    assert message and "\n" not in message, f"not a one-line message: {message!r}"
    return message


# ------------------------------------------------------------------ overrides land, typed

OVERRIDES = [
    # (--set text, dotted key, expected value, expected type)
    ("algorithm=single", "algorithm", "single", str),
    ("algorithm=double", "algorithm", "double", str),
    ("algorithm=double_paper", "algorithm", "double_paper", str),
    ("reward.k=5", "reward.k", 5.0, float),
    ("reward.c=0.25", "reward.c", 0.25, float),
    ("reward.L=100", "reward.L", 100.0, float),
    ("train.episodes=1234", "train.episodes", 1234, int),
    ("train.runs=3", "train.runs", 3, int),
    ("train.seed=42", "train.seed", 42, int),
    ("train.epsilon.start=0.5", "train.epsilon.start", 0.5, float),
    ("train.epsilon.start=1", "train.epsilon.start", 1.0, float),
    ("train.epsilon.decay=0.9", "train.epsilon.decay", 0.9, float),
    ("train.epsilon.every=7", "train.epsilon.every", 7, int),
    ("train.epsilon.explore_fraction=0.3", "train.epsilon.explore_fraction", 0.3, float),
    ("train.gamma=0.95", "train.gamma", 0.95, float),
    ("train.eta=0.1", "train.eta", 0.1, float),
    ("train.max_steps=50", "train.max_steps", 50, int),
    ("eval.episodes=17", "eval.episodes", 17, int),
    ("eval.curve_points=3", "eval.curve_points", 3, int),
    ("eval.curve_points=0", "eval.curve_points", 0, int),
    ("reward.step_cost=per_step", "reward.step_cost", "per_step", str),
    ("reward.step_cost=per_cm", "reward.step_cost", "per_cm", str),
    ("train.truncation=bootstrap", "train.truncation", "bootstrap", str),
    ("train.truncation=fail", "train.truncation", "fail", str),
    ("env.move_order=sequential", "env.move_order", "sequential", str),
    ("env.move_order=simultaneous", "env.move_order", "simultaneous", str),
    ("reward.gradient=old", "reward.gradient", "old", str),
    ("reward.gradient=new", "reward.gradient", "new", str),
    ("env.goal_obstacles=false", "env.goal_obstacles", False, bool),
    ("env.goal_obstacles=true", "env.goal_obstacles", True, bool),
    ("env.parked_obstacles=false", "env.parked_obstacles", False, bool),
    ("train.discount=per_cm", "train.discount", "per_cm", str),
    ("train.discount=per_step", "train.discount", "per_step", str),
]


@pytest.mark.parametrize("text, key, value, kind", OVERRIDES, ids=[o[0] for o in OVERRIDES])
def test_override_lands_with_its_type(text, key, value, kind):
    config = load_config(None, [text])
    got = resolved(config, key)
    assert got == value and type(got) is kind
    # Nothing else moved.
    default = to_dict(Config())
    changed = to_dict(config)
    for section in ("reward", "train", "env", "eval"):
        for name, v in changed[section].items():
            if f"{section}.{name}" != key and name != "epsilon":
                assert v == default[section][name], f"{section}.{name} changed"


@pytest.mark.parametrize("name", list(builtin_scenarios()))
def test_scenario_override_by_name(name):
    config = load_config(None, [f"scenario={name}"])
    assert isinstance(config.scenario, Scenario)
    assert config.scenario == Scenario(**builtin_scenarios()[name])
    assert config.scenario.name == name


def test_every_issue_key_is_a_config_key():
    keys = leaf_keys(Config)
    wanted = {"algorithm", "reward.k", "reward.c", "reward.L", "train.episodes", "train.runs",
              "train.seed", "train.epsilon.start", "train.epsilon.decay", "train.epsilon.every",
              "train.epsilon.explore_fraction", "train.gamma", "train.eta", "train.max_steps",
              "eval.episodes", "eval.curve_points", "reward.step_cost", "train.truncation",
              "env.move_order", "reward.gradient", "env.goal_obstacles", "env.parked_obstacles",
              "train.discount"}
    assert wanted <= keys
    assert "scenario.goals" in keys and "scenario.min_spacing_cm" in keys


def test_overrides_beat_the_file_and_stack(tmp_path):
    path = write_yaml(tmp_path / "c.yaml", {"scenario": "a", "algorithm": "single",
                                            "train": {"episodes": 10, "runs": 4,
                                                      "epsilon": {"every": 3}}})
    config = load_config(path, ["train.episodes=20", "train.epsilon.start=0.4",
                                "scenario.min_spacing_cm=2", "train.episodes=30"])
    assert config.train.episodes == 30          # the last --set wins
    assert config.train.runs == 4               # from the file
    assert config.train.epsilon.every == 3      # from the file, sibling of an override
    assert config.train.epsilon.start == 0.4
    assert config.algorithm == "single"
    assert config.scenario.name == "a"          # a named scenario is expanded, then edited
    assert config.scenario.min_spacing_cm == 2.0
    assert config.scenario.starts == builtin_scenarios()["a"]["starts"]


def test_override_values_are_yaml():
    config = load_config(None, ["scenario.goals=[[11, 15], [15, 19], [19, 15], [15, 11]]",
                                "eval.seed=7", "train.epsilon.decay=1"])
    assert config.scenario.goals == [[11, 15], [15, 19], [19, 15], [15, 11]]
    assert config.eval.seed == 7 and config.train.epsilon.decay == 1.0
    assert load_config(None, ["eval.seed=null"]).eval.seed is None
    # apply_overrides alone: nested dicts are created, the input is not mutated.
    data = {"train": {"runs": 2}}
    out = apply_overrides(data, ["train.epsilon.start=0.3", "reward.k=2"])
    assert out == {"train": {"runs": 2, "epsilon": {"start": 0.3}}, "reward": {"k": 2}}
    assert data == {"train": {"runs": 2}}


@pytest.mark.parametrize("text", ["train.episodes", "=3", "train.episodes=[1"])
def test_malformed_override(text):
    message = config_error([text])
    assert "--set" in message and text.partition("=")[0] in message


# ------------------------------------------------------------------ validation messages

BAD = [
    # (overrides, fragments every message must contain)
    (["trian.episodes=3"], ["unknown key trian", "train"]),
    (["foo=1"], ["unknown key foo", "scenario, algorithm"]),
    (["train.foo=1"], ["unknown key train.foo", "episodes"]),
    (["train.epsilon.strat=0.5"], ["unknown key train.epsilon.strat", "start"]),
    (["scenario.colour=red"], ["unknown key scenario.colour", "goals"]),
    (["train.episodes=abc"], ["train.episodes", "abc", "expected an integer"]),
    (["train.episodes=2.5"], ["train.episodes", "2.5", "expected an integer"]),
    (["env.goal_obstacles=3"], ["env.goal_obstacles", "3", "expected true or false"]),
    (["env.parked_obstacles=maybe"], ["env.parked_obstacles", "maybe", "true or false"]),
    (["reward.k=[1]"], ["reward.k", "[1]", "expected a number"]),
    (["reward.L=0"], ["reward.L", "0", "> 0"]),
    (["train.episodes=0"], ["train.episodes", "0", "> 0"]),
    (["train.episodes=-5"], ["train.episodes", "-5", "> 0"]),
    (["train.runs=0"], ["train.runs", "0", "> 0"]),
    (["eval.episodes=0"], ["eval.episodes", "0", "> 0"]),
    (["train.max_steps=0"], ["train.max_steps", "0", "> 0"]),
    (["train.epsilon.every=0"], ["train.epsilon.every", "0", "> 0"]),
    (["train.seed=-1"], ["train.seed", "-1", ">= 0"]),
    (["train.epsilon.start=1.5"], ["train.epsilon.start", "1.5", "[0, 1]"]),
    (["train.gamma=-0.1"], ["train.gamma", "-0.1", "[0, 1]"]),
    (["train.eta=2"], ["train.eta", "2", "[0, 1]"]),
    (["train.epsilon.explore_fraction=1.2"], ["train.epsilon.explore_fraction", "1.2",
                                              "[0, 1]"]),
    (["reward.k=.nan"], ["reward.k", "nan", "expected a number"]),
    (["scenario=zz"], ["scenario", "zz", "expected one of", "single", "f"]),
    (["algorithm=triple"], ["algorithm", "triple", "double, double_paper, single"]),
    (["reward.step_cost=per_mm"], ["reward.step_cost", "per_mm", "per_cm, per_step"]),
    (["train.truncation=stop"], ["train.truncation", "stop", "fail, bootstrap"]),
    (["env.move_order=random"], ["env.move_order", "random", "simultaneous, sequential"]),
    (["reward.gradient=both"], ["reward.gradient", "both", "new, old"]),
    (["train.discount=none"], ["train.discount", "none", "per_step, per_cm"]),
    (["train.epsilon=3"], ["train.epsilon", "3", "mapping"]),
]


@pytest.mark.parametrize("overrides, fragments", BAD, ids=[b[0][0] for b in BAD])
def test_bad_override_is_named(overrides, fragments):
    message = config_error(overrides)
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} missing from {message!r}"


def test_config_error_is_a_minibots_error():
    assert issubclass(ConfigError, MinibotsError)


def test_unknown_keys_in_a_file(tmp_path):
    top = write_yaml(tmp_path / "top.yaml", {"train": {"runs": 2}, "colour": "red"})
    assert "unknown key colour" in config_error(path=top)
    nested = write_yaml(tmp_path / "nested.yaml", {"train": {"epsilon": {"strat": 0.5}}})
    message = config_error(path=nested)
    assert "unknown key train.epsilon.strat" in message
    assert "did you mean train.epsilon.start" in message


def test_wrong_types_in_a_file(tmp_path):
    path = tmp_path / "types.yaml"
    path.write_text('train:\n  episodes: "abc"\n')
    assert "train.episodes = 'abc'" in config_error(path=path)
    write_yaml(path, {"env": {"goal_obstacles": 3}})
    assert "env.goal_obstacles = 3: expected true or false" in config_error(path=path)
    write_yaml(path, {"reward": {"k": [1]}})
    assert "reward.k = [1]" in config_error(path=path)


# ------------------------------------------------------------------ scenario geometry

def scenario_a(**changes) -> dict:
    data = dict(builtin_scenarios()["a"])
    data.update(changes)
    return data


def test_goal_inside_the_zone():
    message = config_error(["scenario.goals=[[15, 15], [15, 19], [19, 15], [15, 11]]"])
    assert "scenario.goals[0]" in message and "[15, 15]" in message and "zone" in message


def test_goal_off_the_board():
    message = config_error(["scenario.goals=[[11, 15], [15, 19], [31, 15], [15, 11]]"])
    assert "scenario.goals[2]" in message and "[31, 15]" in message
    assert "off the board" in message and "0..30" in message
    assert "scenario.goals[0]" in config_error(["scenario.goals=[[-1, 4]]"])


def test_start_range_inside_the_zone(tmp_path):
    starts = scenario_a()["starts"][:]
    starts[1] = {"x": "15 +- 1", "y": "17 +- 1"}
    path = write_yaml(tmp_path / "s.yaml", {"scenario": scenario_a(starts=starts)})
    message = config_error(path=path)
    assert "scenario.starts[1]" in message and "restricted zone" in message
    assert re.search(r"start point \(1[4-6], 1[6-8]\)", message)


def test_start_range_off_the_board(tmp_path):
    starts = scenario_a()["starts"][:]
    starts[2] = {"x": "30 +- 2", "y": "15 +- 2.5"}
    path = write_yaml(tmp_path / "s.yaml", {"scenario": scenario_a(starts=starts)})
    message = config_error(path=path)
    assert "scenario.starts[2]" in message and "30 +- 2" in message
    assert "off the board" in message


def test_start_rule_count_must_match_goals(tmp_path):
    path = write_yaml(tmp_path / "s.yaml",
                      {"scenario": scenario_a(starts=scenario_a()["starts"][:3])})
    message = config_error(path=path)
    assert "scenario.starts" in message and "4" in message


@pytest.mark.parametrize("scenario, robots", [("f", 4), ("hexa", 6)])
def test_unsatisfiable_start_rule_fails_fast(tmp_path, scenario, robots):
    data = {"scenario": scenario if scenario == "f" else HEXA_SCENARIO}
    path = write_yaml(tmp_path / "s.yaml", data)
    tic = time.perf_counter()
    message = config_error(["scenario.min_spacing_cm=40"], path=path)
    assert time.perf_counter() - tic < 5
    assert "scenario.starts" in message and f"{robots} robots" in message
    assert "40" in message and "min_spacing_cm" in message


def test_a_satisfiable_spacing_is_accepted():
    cfg = load_config(None, ["scenario=f", "scenario.min_spacing_cm=12"])
    assert cfg.scenario.min_spacing_cm == 12


# ------------------------------------------------------------------ unreadable files

def test_missing_config_file(tmp_path):
    missing = tmp_path / "nope.yaml"
    message = config_error(path=missing)
    assert str(missing) in message and "cannot read" in message


def test_malformed_yaml(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("train:\n  episodes: [1\n  runs: 2\n")
    message = config_error(path=path)
    assert "malformed YAML" in message and str(path) in message and "line" in message


def test_top_level_list(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- train\n- episodes\n")
    message = config_error(path=path)
    assert str(path) in message and "mapping" in message and "list" in message


def test_empty_file_is_all_defaults(tmp_path):
    path = tmp_path / "empty.yaml"
    path.write_text("# nothing\n")
    assert load_config(path) == Config()


def test_from_dict_rejects_a_non_mapping():
    with pytest.raises(ConfigError, match="expected a mapping"):
        from_dict({"train": [1, 2]})


# ------------------------------------------------------------------ inline scenarios

def test_inline_six_robot_scenario(tmp_path):
    from minibots.world import build_world

    path = write_yaml(tmp_path / "hexa.yaml", {"scenario": HEXA_SCENARIO, "algorithm": "single"})
    config = load_config(path)
    assert config.scenario == Scenario(**HEXA_SCENARIO)
    assert build_world(config.scenario).cell.shape[0] == 6


def test_inline_scenario_with_own_start_ranges(tmp_path):
    from minibots.world import build_world

    scenario = dict(HEXA_SCENARIO, starts=[
        {"x": "1 +- 1", "y": "15 +- 2"}, {"x": "15 +- 2", "y": "29 +- 1"},
        {"x": "29 +- 1", "y": "15 +- 2"}, {"x": "15 +- 2", "y": "1 +- 1"},
        {"x": "2 +- 1", "y": "2 +- 1"}, {"x": 28, "y": 28}])
    config = load_config(write_yaml(tmp_path / "own.yaml", {"scenario": scenario}))
    world = build_world(config.scenario)
    assert world.cell.shape[0] == 6
    assert list(world.start_count) == [15, 15, 15, 15, 9, 1]


# ------------------------------------------------------------------ shipped files

def test_defaults_yaml_is_the_generated_text():
    assert (CONFIGS / "defaults.yaml").read_text() == documented_defaults()


def test_defaults_yaml_loads_as_the_defaults():
    assert load_config(CONFIGS / "defaults.yaml") == Config()


def test_defaults_yaml_documents_every_key():
    text = (CONFIGS / "defaults.yaml").read_text()
    data = yaml.safe_load(text)
    documented = flatten(data)
    assert documented == leaf_keys(Config)
    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        key_part, sep, comment = line.partition("  # ")
        assert sep and comment.strip(), f"undocumented line: {line!r}"


def test_round_trip_through_yaml():
    config = load_config(None, ["scenario=c", "algorithm=single", "reward.k=3",
                                "env.move_order=sequential", "eval.seed=5"])
    assert from_dict(yaml.safe_load(dump_yaml(config))) == config


SHIPPED = sorted(CONFIGS.glob("*.yaml"))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_config_loads(path: Path):
    config = load_config(path)
    assert isinstance(config, Config)
    raw = yaml.safe_load(path.read_text())
    if isinstance(raw.get("scenario"), str):
        assert config.scenario.name == raw["scenario"]
    if "train" in raw and "episodes" in raw["train"]:
        assert config.train.episodes == raw["train"]["episodes"]


def test_the_shipped_config_set():
    names = {p.name for p in SHIPPED}
    assert {"defaults.yaml", "demo.yaml", "single.yaml"} <= names
    assert {f"scenario_{s}.yaml" for s in "abcdef"} <= names


def test_editing_the_default_scenario_keeps_its_values():
    cfg = load_config(None, ["scenario.name=mine"])
    assert cfg.scenario.name == "mine" and cfg.scenario.min_spacing_cm == 10.0
    assert cfg.scenario.starts == "perimeter"


def test_inline_scenario_must_name_goals_and_starts():
    with pytest.raises(ConfigError, match="missing goals, starts"):
        from_dict({"scenario": {"name": "x"}})


def test_oversized_board_and_tables_are_clear_errors():
    with pytest.raises(ConfigError, match="scenario.board_cm = 100000"):
        load_config(None, ["scenario.board_cm=100000"])
    from minibots.training import train

    with pytest.raises(MinibotsError, match="lower train.runs"):
        train(load_config(None, ["train.runs=100000000", "train.episodes=1"]))
