"""The ``minibots`` command line, end to end: in process through Typer's CliRunner, and
through the installed console script where a real process is the point (its start-up
time, what importing the CLI loads)."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import CONFIGS, HEXA_SCENARIO, TINY, run_cli, sets, write_yaml
from conftest import invoke_cli as invoke
from minibots import seeding
from minibots.cli import app
from minibots.config import Config, builtin_scenarios, documented_defaults, load_config

pytestmark = [pytest.mark.cli, pytest.mark.fast]

CURVE_COLUMNS = ["run", "episode", "epsilon", "success_rate", "path_length_cm",
                 "no_failure_rate", "path_steps"]
RUN_KEYS = {"run", "train_seed", "success_rate", "no_failure_rate", "truncation_rate",
            "path_length_cm", "path_steps"}
SUMMARY_KEYS = {"runs", "train_seconds", "episodes_per_second", "robot_steps_per_second",
                "versions", "git_revision", "status"}
STATES = 31 * 31 * 9  # a 30 cm board's lattice points x 9 neighbour classes (several robots)


def assert_clean_error(result, *fragments: str) -> str:
    """Exit code 2 (a SystemExit, not an exception) and exactly one non-empty stderr line
    'error: ...' naming the fragments."""
    assert isinstance(result.exception, SystemExit), result.exception
    assert "Traceback" not in result.output, result.output
    assert result.exit_code == 2, (result.exit_code, result.stderr)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: "), lines[0]
    for fragment in fragments:
        assert fragment in lines[0], f"{fragment!r} missing from {lines[0]!r}"
    return lines[0]


def listing(directory: Path) -> set[str]:
    return {p.name for p in directory.iterdir()}


# ------------------------------------------------------------------ help

def test_help_is_fast_and_lists_the_commands():
    tic = time.perf_counter()
    proc = run_cli("--help")
    seconds = time.perf_counter() - tic
    assert proc.returncode == 0, proc.stderr
    for command in ("train", "config", "bench"):
        assert command in proc.stdout
    assert seconds < 1.5, f"minibots --help took {seconds:.2f} s"


def test_importing_the_cli_compiles_nothing():
    code = ("import sys, minibots.cli; "
            "print(sorted(m for m in ('numba', 'numpy') if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def test_every_train_option_has_help_text():
    import typer

    command = typer.main.get_command(app).commands["train"]
    options = [p for p in command.params if p.opts and p.opts[0].startswith("--")]
    assert {o.opts[0] for o in options} >= {"--config", "--out", "--set", "--overwrite",
                                             "--threads", "--quiet"}
    result = invoke("train", "--help", env={"COLUMNS": "250", "NO_COLOR": "1"})
    assert result.exit_code == 0, result.output
    text = " ".join(result.stdout.split())
    for option in options:
        assert option.help and option.help.strip(), f"{option.opts[0]} has no help"
        assert option.opts[0] in text
        assert " ".join(option.help.split()) in text, f"help of {option.opts[0]} not shown"
    # And every option row of the rendered table carries some text after its metavar.
    rows = [line for line in result.stdout.splitlines() if re.match(r"^\W*\*?\s*--\w", line)]
    assert len(rows) >= len(options)
    for row in rows:
        match = re.search(r"<[^>]+>\s+(.*?)\s*\W?$", row)
        assert match and re.search(r"\w", match.group(1)), f"option row without help: {row!r}"


# ------------------------------------------------------------------ config command

def test_config_defaults_is_the_shipped_file():
    result = invoke("config", "--defaults")
    assert result.exit_code == 0, result.output
    assert result.stdout == (CONFIGS / "defaults.yaml").read_text() == documented_defaults()


def test_config_resolves_every_override(empty_config):
    overrides = ["scenario=b", "algorithm=double_paper", "reward.k=2", "reward.c=0.25",
                 "reward.L=50", "train.episodes=1000", "train.runs=3", "train.seed=9",
                 "train.epsilon.start=0.7", "train.epsilon.decay=0.99",
                 "train.epsilon.every=5", "train.epsilon.explore_fraction=0.5",
                 "train.gamma=0.9", "train.eta=0.2", "train.max_steps=60",
                 "eval.episodes=11", "eval.curve_points=4", "reward.step_cost=per_step",
                 "train.truncation=bootstrap", "env.move_order=sequential",
                 "reward.gradient=old", "env.goal_obstacles=false",
                 "env.parked_obstacles=false", "train.discount=per_cm",
                 "train.checkpoint_every_s=60", "train.parallel_episodes=4"]
    result = invoke("config", "--config", empty_config, *sets(overrides))
    assert result.exit_code == 0, result.output
    got = yaml.safe_load(result.stdout)
    assert got["scenario"] == {**builtin_scenarios()["b"], "start_draw": "rejection"}
    assert got["algorithm"] == "double_paper"
    assert got["reward"] == {"k": 2.0, "c": 0.25, "L": 50.0, "step_cost": "per_step",
                             "gradient": "old"}
    assert got["train"] == {"episodes": 1000, "runs": 3, "seed": 9, "gamma": 0.9, "eta": 0.2,
                            "max_steps": 60, "truncation": "bootstrap", "discount": "per_cm",
                            "parallel_episodes": 4, "checkpoint_every_s": 60.0,
                            "epsilon": {"start": 0.7, "decay": 0.99, "every": 5,
                                        "explore_fraction": 0.5}}
    assert got["env"] == {"move_order": "sequential", "goal_obstacles": False,
                          "parked_obstacles": False}
    assert got["eval"]["episodes"] == 11 and got["eval"]["curve_points"] == 4
    assert isinstance(got["reward"]["k"], float) and isinstance(got["train"]["runs"], int)


def test_config_command_reports_errors_cleanly(empty_config):
    assert_clean_error(invoke("config", "-c", empty_config, "--set", "train.gamma=-0.1"),
                       "train.gamma", "-0.1", "[0, 1]")


# ------------------------------------------------------------------ train: bad input

HEXA_40 = {"scenario": dict(HEXA_SCENARIO, min_spacing_cm=40)}
GOAL_IN_ZONE = {"scenario": dict(builtin_scenarios()["a"],
                                 goals=[[11, 15], [15, 15], [19, 15], [15, 11]])}
START_OFF_BOARD = {"scenario": dict(builtin_scenarios()["a"], starts=[
    {"x": "-1 +- 1", "y": "15 +- 2.5"}, *builtin_scenarios()["a"]["starts"][1:]])}
START_IN_ZONE = {"scenario": dict(builtin_scenarios()["d"], starts=[
    {"x": "3 +- 1", "y": "1 +- 1"}, {"x": "15 +- 1", "y": "15 +- 1"},
    {"x": "19 +- 1", "y": "1 +- 1"}, {"x": "27 +- 1", "y": "1 +- 1"}])}

BAD_CLI = [
    # (id, file contents (dict, raw text, or None for the empty file), --set, fragments)
    ("unknown-top-key-file", {"colour": "red"}, [], ["unknown key colour"]),
    ("unknown-nested-key-file", {"train": {"epsilon": {"strat": 0.5}}}, [],
     ["unknown key train.epsilon.strat"]),
    ("unknown-top-key-set", None, ["colour=red"], ["unknown key colour"]),
    ("unknown-nested-key-set", None, ["reward.kk=1"], ["unknown key reward.kk"]),
    ("episodes-abc-file", 'train:\n  episodes: "abc"\n', [], ["train.episodes", "abc"]),
    ("goal-obstacles-3", None, ["env.goal_obstacles=3"], ["env.goal_obstacles", "3",
                                                          "true or false"]),
    ("reward-k-list", None, ["reward.k=[1]"], ["reward.k", "[1]"]),
    ("episodes-0", None, ["train.episodes=0"], ["train.episodes", "0", "> 0"]),
    ("episodes-neg", None, ["train.episodes=-5"], ["train.episodes", "-5", "> 0"]),
    ("runs-0", None, ["train.runs=0"], ["train.runs", "0", "> 0"]),
    ("eval-episodes-0", None, ["eval.episodes=0"], ["eval.episodes", "0", "> 0"]),
    ("max-steps-0", None, ["train.max_steps=0"], ["train.max_steps", "0", "> 0"]),
    ("epsilon-start", None, ["train.epsilon.start=1.5"], ["train.epsilon.start", "1.5",
                                                           "[0, 1]"]),
    ("eta-2", None, ["train.eta=2"], ["train.eta", "2", "[0, 1]"]),
    ("explore-fraction", {"train": {"epsilon": {"explore_fraction": 1.2}}}, [],
     ["train.epsilon.explore_fraction", "1.2", "[0, 1]"]),
    ("scenario-name", None, ["scenario=zz"], ["scenario", "zz", "expected one of"]),
    ("algorithm", {"algorithm": "triple"}, [], ["algorithm", "triple", "expected one of"]),
    ("goal-in-zone", GOAL_IN_ZONE, [], ["scenario.goals[1]", "[15, 15]", "zone"]),
    ("goal-off-board", None, ["scenario.goals=[[11, 15], [15, 19], [19, 15], [15, 40]]"],
     ["scenario.goals[3]", "[15, 40]", "off the board"]),
    ("start-in-zone", START_IN_ZONE, [], ["scenario.starts[1]", "restricted zone"]),
    ("start-off-board", START_OFF_BOARD, [], ["scenario.starts[0]", "-1 +- 1",
                                              "off the board"]),
    ("malformed-yaml", "train: {episodes: [1\n", [], ["malformed YAML", "cfg.yaml"]),
    ("top-level-list", "- train\n- runs\n", [], ["cfg.yaml", "mapping", "list"]),
    ("malformed-set", None, ["train.episodes"], ["--set", "train.episodes", "KEY=VALUE"]),
]


@pytest.mark.parametrize("contents, overrides, fragments",
                         [b[1:] for b in BAD_CLI], ids=[b[0] for b in BAD_CLI])
def test_train_rejects_bad_input(tmp_path, contents, overrides, fragments):
    config = tmp_path / "cfg.yaml"
    if isinstance(contents, dict):
        write_yaml(config, contents)
    else:
        config.write_text(contents or "")
    out = tmp_path / "out"
    before = listing(tmp_path)
    # The tiny budget, except for keys the file sets (a --set would hide the bad value).
    text = config.read_text()
    budget = [o for o in TINY if o.partition("=")[0].split(".")[-1] not in text]
    result = invoke("train", "-c", config, "-o", out, "-q", *sets(budget + overrides))
    assert_clean_error(result, *fragments)
    assert not out.exists()
    assert listing(tmp_path) == before, "something was written beside --out"
    assert result.stdout == ""


def test_train_rejects_a_missing_config_file(tmp_path):
    out = tmp_path / "out"
    missing = tmp_path / "missing.yaml"
    assert_clean_error(invoke("train", "-c", missing, "-o", out), "cannot read", str(missing))
    assert not out.exists() and listing(tmp_path) == set()


def test_unsatisfiable_start_rule_fails_fast(tmp_path):
    config = write_yaml(tmp_path / "hexa40.yaml", HEXA_40)
    out = tmp_path / "out"
    tic = time.perf_counter()
    result = invoke("train", "-c", config, "-o", out, "-q", *sets(TINY))
    seconds = time.perf_counter() - tic
    assert_clean_error(result, "scenario.starts", "6 robots", "40", "min_spacing_cm")
    assert seconds < 10, f"took {seconds:.1f} s"
    assert not out.exists() and listing(tmp_path) == {"hexa40.yaml"}


def test_existing_out_needs_overwrite(tmp_path, empty_config):
    out = tmp_path / "out"
    out.mkdir()
    (out / "marker.txt").write_text("keep me")
    base = ["train", "-c", empty_config, "-o", out, "-q"]
    tiny = sets(TINY + ["scenario=a", "train.runs=1"])

    assert_clean_error(invoke(*base, *tiny), str(out), "--overwrite")
    assert listing(out) == {"marker.txt"}
    # A bad config with --overwrite leaves the old directory alone too.
    assert_clean_error(invoke(*base, "--overwrite", *tiny, "--set", "train.runs=0"),
                       "train.runs")
    assert listing(out) == {"marker.txt"}

    # --overwrite replaces only what minibots wrote: not this directory.
    assert_clean_error(invoke(*base, "--overwrite", *tiny), str(out),
                       "not a directory minibots wrote")
    assert listing(out) == {"marker.txt"}

    (out / "marker.txt").unlink()
    for _ in range(2):   # an empty directory, then the run directory written into it
        result = invoke(*base, "--overwrite", *tiny)
        assert result.exit_code == 0, result.output
        assert listing(out) == {"config.yaml", "tables.npz", "curve.csv", "summary.json"}
    assert listing(tmp_path) == {"out", "empty.yaml"}, "temporary directory left behind"


def test_out_that_is_a_file_or_below_one(tmp_path, empty_config):
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert_clean_error(invoke("train", "-c", empty_config, "-o", afile, "--overwrite",
                              *sets(TINY)), str(afile), "not a directory")
    assert afile.read_text() == "x"
    assert_clean_error(invoke("train", "-c", empty_config, "-o", afile / "sub",
                              *sets(TINY)), "not a directory")


def test_missing_parents_are_created_only_for_a_good_run(tmp_path, empty_config):
    orphan = tmp_path / "no" / "such" / "out"
    bad = invoke("train", "-c", empty_config, "-o", orphan, *sets(TINY),
                 "--set", "train.runs=0")
    assert bad.exit_code == 2 and not (tmp_path / "no").exists()
    good = invoke("train", "-c", empty_config, "-o", orphan, *sets(TINY))
    assert good.exit_code == 0, good.output
    assert (orphan / "summary.json").exists()


# ------------------------------------------------------------------ train: end to end

def train_tiny(directory: Path, name: str, config: Path, *extra: str):
    out = directory / name
    result = invoke("train", "-c", config, "-o", out, "-q", *sets(TINY + list(extra)))
    assert result.exit_code == 0, result.output
    return out, result


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Tiny trainings shared by the end-to-end checks: double twice on seed 3, once on
    seed 4, and single on seed 3 (scenario a)."""
    base = tmp_path_factory.mktemp("runs")
    config = write_yaml(base / "cfg.yaml", {"scenario": "a", "train": {"epsilon": {"every": 4}}})
    made = {"config": config}
    for name, extra in [("double", ["train.seed=3"]), ("double_again", ["train.seed=3"]),
                        ("double_seed4", ["train.seed=4"]),
                        ("single", ["train.seed=3", "algorithm=single"])]:
        made[name] = train_tiny(base, name, config, *extra)
    return made


def test_run_directory_files(runs):
    out, _ = runs["double"]
    assert listing(out) == {"config.yaml", "tables.npz", "curve.csv", "summary.json"}


def test_config_yaml_reloads_to_the_same_config(runs):
    out, _ = runs["double"]
    written = load_config(out / "config.yaml")
    assert written == load_config(runs["config"], TINY + ["train.seed=3"])
    assert written != Config()
    assert written.scenario.name == "a" and written.train.episodes == 200


def test_double_tables(runs):
    out, _ = runs["double"]
    with np.load(out / "tables.npz") as tables:
        assert set(tables.files) == {"q_a", "q_b"}
        for key in ("q_a", "q_b"):
            assert tables[key].shape == (2, 4, STATES, 8)
            assert np.isfinite(tables[key]).all()
            assert np.abs(tables[key]).sum() > 0, "training left the table at zero"


def test_single_tables(runs):
    out, _ = runs["single"]
    with np.load(out / "tables.npz") as tables:
        assert set(tables.files) == {"q"}
        assert tables["q"].shape == (2, 4, STATES, 8)
        assert np.abs(tables["q"]).sum() > 0
    assert json.loads((out / "summary.json").read_text())["algorithm"] == "single"


def test_same_seed_same_tables(runs):
    with np.load(runs["double"][0] / "tables.npz") as a, \
            np.load(runs["double_again"][0] / "tables.npz") as b, \
            np.load(runs["double_seed4"][0] / "tables.npz") as c:
        for key in ("q_a", "q_b"):
            np.testing.assert_array_equal(a[key], b[key])
        assert not np.array_equal(a["q_a"], c["q_a"]), "the seed changes nothing"


def test_curve_csv(runs):
    out, _ = runs["double"]
    with open(out / "curve.csv", newline="") as fh:
        reader = csv.DictReader(fh)
        assert reader.fieldnames == CURVE_COLUMNS
        rows = list(reader)
    assert len(rows) == 2 * 2  # runs x curve points
    assert sorted((int(r["run"]), int(r["episode"])) for r in rows) == \
        [(0, 100), (0, 200), (1, 100), (1, 200)]
    for row in rows:
        assert 0 <= float(row["epsilon"]) <= 1
        assert 0 <= float(row["success_rate"]) <= 1
        assert 0 <= float(row["no_failure_rate"]) <= 1


def test_summary_json(runs):
    out, _ = runs["double"]
    doc = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(doc)
    assert doc["status"] == "complete"
    assert doc["scenario"] == "a" and doc["algorithm"] == "double"
    assert doc["episodes_done"] == 200 and doc["test_episodes"] == 20
    assert len(doc["runs"]) == 2
    assert [r["run"] for r in doc["runs"]] == [0, 1]
    for run in doc["runs"]:
        assert RUN_KEYS <= set(run)
        assert isinstance(run["train_seed"], int)
        for key in ("success_rate", "no_failure_rate", "truncation_rate"):
            assert 0 <= run[key] <= 1, (key, run[key])
        for key in ("path_length_cm", "path_steps"):
            assert run[key] is None or run[key] > 0
    assert doc["runs"][0]["train_seed"] != doc["runs"][1]["train_seed"]
    assert doc["runs"][0]["train_seed"] == seeding.run_seed(3, 0, seeding.TRAIN)
    assert doc["train_seconds"] > 0
    assert doc["episodes_per_second"] > 0 and doc["robot_steps_per_second"] > 0
    assert doc["versions"]["minibots"] and doc["versions"]["numba"]
    assert doc["git_revision"] is None or re.fullmatch(r"[0-9a-f]{40}(-dirty)?",
                                                       doc["git_revision"])


def test_train_prints_a_result_table(runs):
    out, result = runs["double"]
    assert "scenario a, double Q, 2 runs x 20 greedy test episodes" in result.stdout
    for label in ("success (%)", "no failure (%)", "truncated (%)", "path (cm)"):
        assert label in result.stdout
    assert f"wrote {out}" in result.stdout


def test_inline_six_robot_scenario_trains(tmp_path):
    config = write_yaml(tmp_path / "hexa.yaml", {"scenario": HEXA_SCENARIO})
    out, result = train_tiny(tmp_path, "hexa", config, "train.runs=1")
    assert "scenario hexa" in result.stdout
    with np.load(out / "tables.npz") as tables:
        assert tables["q_a"].shape == (1, 6, STATES, 8)
        assert tables["q_b"].shape == (1, 6, STATES, 8)
    assert load_config(out / "config.yaml").scenario.goals == HEXA_SCENARIO["goals"]


def test_bench_prints_throughput_on_a_tiny_budget():
    result = invoke("bench", "--runs", "2", "--episodes", "2000", "--every", "1",
                    "--single-episodes", "500")
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert "all cores" in lines[2] and "one thread" in lines[3]
    assert all("episodes/s" in line and "M robot-steps/s" in line for line in lines[2:4])
    # the C++ reference on the one-thread work: a ratio, or why it was skipped
    assert lines[4].startswith("  reference : ")
    assert "ratio reference/minibots training time = " in lines[4] or "skipped" in lines[4]
    assert "peak resident memory" in lines[5]
    assert_clean_error(invoke("bench", "--runs", "0"), "train.runs", "0")


def test_docs_cli_md_lists_every_option_of_every_command():
    """docs/cli.md names every option of every command in that command's section."""
    import typer

    text = (Path(__file__).parents[1] / "docs" / "cli.md").read_text()
    sections = dict(re.findall(r"^## minibots (\w+)\n(.*?)(?=^## |\Z)", text, re.M | re.S))
    missing = []
    for name, command in typer.main.get_command(app).commands.items():
        subcommands = getattr(command, "commands", {name: command})
        for sub in subcommands.values():
            for param in sub.params:
                for opt in getattr(param, "opts", []):
                    if opt.startswith("--") and opt != "--help" and \
                            f"`{opt}" not in sections.get(name, ""):
                        missing.append(f"{name} {sub.name} {opt}")
    assert not missing, missing
