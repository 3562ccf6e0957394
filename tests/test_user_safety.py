"""What the command line may touch: --overwrite replaces only what minibots wrote, a bad
option or cell creates nothing, outputs and recordings are not replaced silently, and
progress is readable in logs (issue 18)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from conftest import CONFIGS, sets, write_yaml
from minibots import rundir
from minibots.cli import app
from test_evaluate import diagonal_first, make_run

pytestmark = [pytest.mark.cli, pytest.mark.fast]

BUDGET = sets(["scenario=a", "train.runs=1", "train.episodes=50", "eval.episodes=5",
               "eval.curve_points=0"])


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def snapshot(root: Path) -> dict[str, bytes | None]:
    """Every path below root with its bytes (None for a directory)."""
    return {str(p.relative_to(root)): None if p.is_dir() else p.read_bytes()
            for p in sorted(root.rglob("*"))}


def assert_refused(result, *fragments: str) -> str:
    """Exit code 2, no traceback, exactly one stderr line 'error: ...' naming fragments."""
    assert isinstance(result.exception, SystemExit), result.exception
    assert result.exit_code == 2, (result.exit_code, result.output)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for fragment in fragments:
        assert fragment in lines[0], f"{fragment!r} missing from {lines[0]!r}"
    assert "Traceback" not in result.output
    return lines[0]


def fake_run_dir(path: Path) -> Path:
    """A directory carrying a run directory's marker (summary.json's format)."""
    path.mkdir(parents=True)
    (path / "config.yaml").write_text("")
    (path / "summary.json").write_text(json.dumps({"format": "minibots training run",
                                                   "format_version": 1,
                                                   "status": "complete"}))
    return path


@pytest.fixture
def empty_cfg(tmp_path) -> Path:
    path = tmp_path / "cfg.yaml"
    path.write_text("")
    return path


# ------------------------------------------------------------------ 1: --overwrite

def test_minibots_directories_are_recognised_by_their_markers_only(tmp_path):
    assert rundir.directory_kind(fake_run_dir(tmp_path / "run")) == rundir.TRAINING
    (tmp_path / "sweep").mkdir()
    (tmp_path / "sweep" / "sweep.yaml").write_text("# profile: quick\n# --set: []\nbase: x\n")
    assert rundir.directory_kind(tmp_path / "sweep") == rundir.SWEEP
    (tmp_path / "sim").mkdir()
    (tmp_path / "sim" / "summary.json").write_text(json.dumps({"format": "minibots simulation"}))
    assert rundir.directory_kind(tmp_path / "sim") == rundir.SIMULATION
    other = tmp_path / "other"
    other.mkdir()
    for text in (json.dumps({"status": "complete"}), json.dumps({"format_version": 1}),
                 "[1, 2]", json.dumps({"format": "minibots"})):
        (other / "summary.json").write_text(text)
        assert rundir.directory_kind(other) is None, text
    (other / "sweep.yaml").write_text("base: x.yaml\n")   # a sweep file copied by hand
    assert rundir.directory_kind(other) is None
    assert rundir.directory_kind(tmp_path / "missing") is None


@pytest.mark.parametrize("command", ["train", "simulate"])
def test_overwrite_refuses_a_directory_minibots_did_not_write(tmp_path, empty_cfg, command):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    (out / "data").mkdir()
    (out / "data" / "summary.json").write_text("{}")
    before = snapshot(tmp_path)
    args = (["train", "-c", empty_cfg, *BUDGET] if command == "train" else
            ["simulate", "-c", CONFIGS / "physics.yaml", "--seconds", "0.1"])
    assert_refused(invoke(*args, "-o", out, "--overwrite", "-q"), str(out),
                   "not a directory minibots wrote")
    assert snapshot(tmp_path) == before


def test_overwrite_replaces_an_empty_directory_and_a_run_directory(tmp_path, empty_cfg):
    out = tmp_path / "run"
    out.mkdir()
    for _ in range(2):   # empty, then the run directory the first training wrote
        result = invoke("train", "-c", empty_cfg, "-o", out, "--overwrite", "-q", *BUDGET)
        assert result.exit_code == 0, result.output
        assert json.loads((out / "summary.json").read_text())["status"] == "complete"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg.yaml", "run"]


def test_sweep_refuses_a_directory_that_is_not_a_sweep(tmp_path):
    sweep = write_yaml(tmp_path / "s.yaml", {"base": str(CONFIGS / "scenario_a.yaml"),
                                              "grid": {"reward.k": [1]}})
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep")
    before = snapshot(tmp_path)
    assert_refused(invoke("sweep", "-c", sweep, "-o", out, "-q"), str(out),
                   "not a sweep directory")
    assert snapshot(tmp_path) == before


# ------------------------------------------------------------------ 2: bad options

def interrupted_run(path: Path) -> Path:
    """A run directory that looks resumable, with a killed writer's temporary in it."""
    fake_run_dir(path)
    (path / "summary.json").write_text(json.dumps({"format": "minibots training run",
                                                   "format_version": 1,
                                                   "status": "interrupted"}))
    (path / "checkpoint.npz").write_bytes(b"not read before the options are checked")
    (path / ".checkpoint.npz.x1.partial").write_bytes(b"half")
    return path


BAD_OPTIONS = {
    "train-threads-negative": (["train", "-c", "{cfg}", "-o", "{tmp}/q3", "--threads", "-1",
                                *BUDGET], "--threads = -1"),
    "train-threads-too-many": (["train", "-c", "{cfg}", "-o", "{tmp}/q3", "--threads", "99",
                                *BUDGET], "--threads = 99"),
    "resume-threads": (["train", "--resume", "{tmp}/old", "--threads", "-1"], "--threads"),
    "evaluate-threads": (["evaluate", "--run", "{tmp}/old", "--out", "{tmp}/t.csv",
                          "--threads", "-1"], "--threads"),
    "simulate-threads": (["simulate", "-c", str(CONFIGS / "physics.yaml"), "-o", "{tmp}/sim",
                          "--threads", "-1"], "--threads"),
    "calibrate-threads": (["calibrate", "-c", str(CONFIGS / "physics.yaml"), "-o",
                           "{tmp}/cal.yaml", "--threads", "-1"], "--threads"),
    "calibrate-samples": (["calibrate", "-c", str(CONFIGS / "physics.yaml"), "-o",
                           "{tmp}/cal.yaml", "--samples", "1"], "--samples = 1"),
    "calibrate-robots": (["calibrate", "-c", str(CONFIGS / "physics.yaml"), "-o",
                          "{tmp}/cal.yaml", "--robots", "1", "--set", "motion.action=hold"],
                         "--robots = 1"),
    "sweep-workers": (["sweep", "-c", "{sweep}", "-o", "{tmp}/sw", "--workers", "-1"],
                      "--workers"),
    "sweep-scheduler": (["sweep", "-c", "{sweep}", "-o", "{tmp}/sw", "--scheduler",
                         "tcp://127.0.0.1:9"], "--scheduler tcp://127.0.0.1:9"),
}


@pytest.mark.parametrize("args, fragment", BAD_OPTIONS.values(), ids=BAD_OPTIONS)
def test_a_bad_option_creates_nothing(tmp_path, empty_cfg, args, fragment):
    interrupted_run(tmp_path / "old")
    sweep = write_yaml(tmp_path / "s.yaml", {"base": str(CONFIGS / "scenario_a.yaml"),
                                              "grid": {"reward.k": [1]}})
    before = snapshot(tmp_path)
    args = [a.format(cfg=empty_cfg, sweep=sweep, tmp=tmp_path) for a in args]
    assert_refused(invoke(*args, "-q"), fragment)
    assert snapshot(tmp_path) == before


# ------------------------------------------------------------------ 3: --out .

@pytest.mark.parametrize("out", [".", ".."])
def test_out_cannot_be_the_working_directory_or_its_parent(tmp_path, empty_cfg,
                                                          monkeypatch, out):
    inner = fake_run_dir(fake_run_dir(tmp_path / "outer") / "inner")
    monkeypatch.chdir(inner)
    before = snapshot(tmp_path)
    assert_refused(invoke("train", "-c", empty_cfg, "-o", out, "--overwrite", "-q", *BUDGET),
                   "current directory or one of its parents")
    assert snapshot(tmp_path) == before


# ------------------------------------------------------------------ 4: sweep cells

@pytest.mark.parametrize("grid, fragments", [
    ({"reward.kk": [1, 2]}, ["cell reward.kk=1", "unknown key reward.kk"]),
    ({"reward.k": [1, "lots"]}, ["cell reward.k=lots", "reward.k = 'lots'"]),
])
@pytest.mark.parametrize("dry_run", [False, True])
def test_a_bad_cell_stops_the_sweep_before_it_starts(tmp_path, grid, fragments, dry_run):
    sweep = write_yaml(tmp_path / "s.yaml", {"base": str(CONFIGS / "scenario_a.yaml"),
                                              "grid": grid})
    before = snapshot(tmp_path)
    result = invoke("sweep", "-c", sweep, "-o", tmp_path / "out", "-q",
                    *(["--dry-run"] if dry_run else []))
    assert_refused(result, str(sweep), *fragments)
    assert result.stdout == ""
    assert snapshot(tmp_path) == before


# ------------------------------------------------------------------ 5: evaluate outputs

@pytest.fixture
def run(tmp_path) -> Path:
    return make_run(tmp_path / "run", [diagonal_first])


@pytest.mark.parametrize("option", ["--out", "--per-run", "--markdown"])
def test_evaluate_refuses_an_existing_output_file(tmp_path, run, option):
    outputs = {"--out": tmp_path / "t.csv", "--per-run": tmp_path / "r.csv",
               "--markdown": tmp_path / "t.md"}
    outputs[option].write_text("someone's file\n")
    before = snapshot(tmp_path)
    args = [a for o, p in outputs.items() for a in (o, p)]
    assert_refused(invoke("evaluate", "--run", run, "--episodes", 5, *args),
                   option, str(outputs[option]), "--overwrite")
    assert snapshot(tmp_path) == before


def test_evaluate_replaces_a_recording_only_with_overwrite(tmp_path, run):
    recording = run / "test_episodes.npz"
    recording.write_bytes(b"an earlier recording")
    before = snapshot(tmp_path)
    assert_refused(invoke("evaluate", "--run", run, "--episodes", 5, "--out", tmp_path / "t.csv"),
                   str(recording), "--overwrite", "--record 0")
    assert snapshot(tmp_path) == before

    kept = invoke("evaluate", "--run", run, "--episodes", 5, "--record", 0, "--out",
                  tmp_path / "t.csv")
    assert kept.exit_code == 0, kept.output
    assert recording.read_bytes() == b"an earlier recording"
    assert "recorded" not in kept.stdout

    again = invoke("evaluate", "--run", run, "--episodes", 5, "--record", 3, "--out",
                   tmp_path / "t.csv", "--overwrite")
    assert again.exit_code == 0, again.output
    assert recording.read_bytes() != b"an earlier recording"
    assert (f"recorded 3 test episodes per run into the run directory: {recording}"
            in again.stdout)


# ------------------------------------------------------------------ 6: progress in logs

def test_training_logs_plain_progress_lines_when_stderr_is_not_a_terminal(tmp_path,
                                                                          empty_cfg):
    result = invoke("train", "-c", empty_cfg, "-o", tmp_path / "run", *BUDGET,
                    *sets(["train.episodes=20000", "eval.curve_points=10",
                           "eval.curve_episodes=5"]))
    assert result.exit_code == 0, result.output
    plan, *lines = result.stderr.splitlines()
    assert plan == (f"train: scenario a, double Q, 1 run x 20,000 episodes, then 5 test "
                    f"episodes per run, into {tmp_path / 'run'}")
    assert len(lines) >= 6 and all(line.startswith("training: ") for line in lines), lines
    assert all(" episodes (" in line and "train success" in line for line in lines)
    assert sum("episodes/s, ETA " in line for line in lines) >= 4, lines
    assert lines[-1].startswith("training: 20,000/20,000 episodes (100 %), ")
    assert ", in " in lines[-1]
    percents = [int(line.split("(")[1].split(" %")[0]) for line in lines]
    assert percents == sorted(percents) and len(set(p // 10 for p in percents)) >= 6
    assert "━" not in result.output


def test_progress_lines_come_every_tenth_or_every_30_seconds(capsys, monkeypatch):
    from minibots.cli import progress

    clock = iter([0.0, 0.0, 10.0, 31.0, 45.0, 50.0, 81.0, 90.0])   # entering, then updates
    monkeypatch.setattr(progress.time, "monotonic", lambda: next(clock))
    with progress.Bar("work", False, "items") as update:
        for done in (1, 2, 3, 4, 120, 121, 130):
            update(done, 1000, "")
    assert capsys.readouterr().err.splitlines() == [
        "work: 1/1,000 items (0 %)",                                      # the first update
        "work: 3/1,000 items (0 %), 0.065 items/s, ETA 4 h 17 min",       # 31 s later
        "work: 120/1,000 items (12 %), 2.4 items/s, ETA 6 min 10 s",      # a tenth more
        "work: 121/1,000 items (12 %), 1.5 items/s, ETA 9 min 53 s",      # 31 s later
        "work: 130/1,000 items (13 %), 1.4 items/s, ETA 10 min 07 s"]     # the last one


def test_the_eta_follows_the_share_of_the_work_when_items_differ_in_cost(capsys,
                                                                        monkeypatch):
    from minibots.cli import progress

    clock = iter([0.0, 0.0, 40.0, 100.0])   # entering, then updates
    monkeypatch.setattr(progress.time, "monotonic", lambda: next(clock))
    with progress.Bar("sweep", False, "runs") as update:
        update(2, 10, "", 0.1)    # two cheap runs were done before
        update(3, 10, "", 0.5)    # 40 % of the work in 40 s: 50 s for the other half
        update(10, 10, "", 1.0)
    assert capsys.readouterr().err.splitlines() == [
        "sweep: 2/10 runs (20 %)",
        "sweep: 3/10 runs (30 %), 0.025 runs/s, ETA 50 s",
        "sweep: 10/10 runs (100 %), 0.08 runs/s, in 1 min 40 s"]


# ------------------------------------------------------------------ 9: smaller ones

def test_csv_floats_are_rounded_to_the_measurements_precision():
    from minibots import evaluate as ev
    from minibots import table2
    from minibots.config import from_dict
    from minibots.rules import REPORTED_CAUSES

    run = ev.LoadedRun(path=Path("run"), config=from_dict({"reward": {"c": 0.1}}), q=None,
                       summary={})
    row = {"run": 0, "success_rate": 0.267, "no_failure_rate": 0.1 + 0.2,
           "truncation_rate": 0.033, "path_length_cm": 10.828427124746192,
           "path_steps": 2 / 3, **{f"{c}_rate": 0.0 for c in REPORTED_CAUSES}}
    evaluation = ev.Evaluation(run=run, seed=1, episodes=1000, rows=[row, row])
    per_run = table2.csv_text(table2.per_run_rows(evaluation), table2.PER_RUN_COLUMNS)
    values = dict(zip(*[line.split(",") for line in per_run.splitlines()[:2]]))
    assert values["success_rate"] == "26.7"                 # not 26.700000000000003
    assert values["no_failure_rate"] == "30.0"
    assert (values["path_length"], values["path_steps"]) == ("10.8284", "0.6667")
    assert values["c"] == "0.1"                             # a config value, as given
    table = table2.csv_text([table2.table_row(evaluation)])
    values = dict(zip(*[line.split(",") for line in table.splitlines()]))
    assert (values["success_rate_mean"], values["success_rate_std"]) == ("26.7", "0.0")
    assert values["path_length_mean"] == "10.8284"


def test_curves_say_so_when_no_test_episode_succeeded(tmp_path, monkeypatch):
    from minibots import plots

    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps({"format_version": 1, "scenario": "f",
                                                   "algorithm": "double"}))
    (run / "curve.csv").write_text(
        "run,episode,epsilon,success_rate,path_length_cm,no_failure_rate,path_steps\n"
        "0,100,0.5,0.0,,0.0,\n0,200,0.4,0.0,,0.1,\n")
    drawn = []
    monkeypatch.setattr(plots, "save", lambda fig, out: drawn.append(fig) or out)
    for metrics in ("strict", "paper"):
        result = invoke("plot", "curves", run, "--out", tmp_path / "c.png", "--metrics",
                        metrics)
        assert result.exit_code == 0, result.output
        path_panel = drawn[-1].axes[1]
        assert [t.get_text() for t in path_panel.texts] == [
            "no test episode succeeded:\nno path length to show"]
        assert list(path_panel.get_yticks()) == []
        assert len(drawn[-1].axes[0].texts) == 0


def test_every_option_help_is_shown_whole():
    """Rich markup must not eat text: 'minibots[dist]' stays in sweep --help."""
    import typer

    def commands(group, prefix):
        for name, command in group.commands.items():
            if hasattr(command, "commands"):
                yield from commands(command, prefix + [name])
            else:
                yield prefix + [name], command

    for path, command in commands(typer.main.get_command(app), []):
        result = CliRunner().invoke(app, path + ["--help"], env={"COLUMNS": "300"})
        assert result.exit_code == 0, result.output
        shown = " ".join(result.stdout.replace("│", " ").split())
        for param in command.params:
            if param.help:
                text = " ".join(param.help.replace("\\[", "[").split())
                assert text in shown, (path, param.name, text)
        if path == ["sweep"]:
            assert "(pip install 'minibots[dist]')" in shown


@pytest.mark.parametrize("args, fragment", [(["--motion", "warp"], "--motion = 'warp'"),
                                            (["--motion", "ode", "--episodes", "0"],
                                             "--episodes = 0")])
def test_a_bad_evaluate_option_draws_no_progress_bar(tmp_path, run, args, fragment):
    result = invoke("evaluate", "--run", run, "--out", tmp_path / "t.csv", *args)
    assert_refused(result, fragment)
    assert result.stdout == ""


def table_rows(*specs) -> list[dict]:
    """Table 2 rows of (scenario, algorithm, train episodes, run directory)."""
    from minibots import table2

    measures = {f"{stem}_{s}": 50.0 for stem, _ in table2.MEASURES.values()
                for s in ("mean", "std")}
    return [{"scenario": s, "algorithm": a, "train_episodes": n, "run_dir": d, "runs": 2,
             "test_episodes": 10, **measures} for s, a, n, d in specs]


def test_rows_of_one_scenario_are_labelled_alike_and_show_their_budgets():
    from minibots import table2

    def labels(rows):
        return [line[0] for line in table2.table2(rows)[1]]

    # One row per algorithm: the scenario alone, Double and Single Q on one line.
    rows = table_rows(("f", "double", 25_000_000, "runs/fd"), ("f", "single", 5_000_000,
                                                                "runs/fs"))
    assert labels(rows) == ["f"]
    # Two double rows: every row of f says its budget, or its directory if that is shared.
    rows = table_rows(("f", "double", 20_000, "runs/long"), ("f", "double", 5_000, "runs/short"),
                      ("f", "single", 5_000, "runs/single"), ("a", "double", 5_000, "runs/a"))
    assert labels(rows) == ["f (20,000 episodes)", "f (5,000 episodes)", "a"]
    rows = table_rows(("f", "double", 5_000, "runs/one"), ("f", "double", 5_000, "runs/two"),
                      ("f", "single", 5_000, "runs/single"))
    assert labels(rows) == ["f (runs/one)", "f (runs/two)", "f (runs/single)"]
    header, body = table2.failure_table(rows)
    assert header[3:5] == ["train episodes", "test episodes"]
    assert [line[3] for line in body] == ["5,000"] * 3


def test_the_license_is_an_spdx_string_for_a_setuptools_that_reads_it():
    """A TOML-table license makes setuptools >= 77 print ~30 lines of deprecation warnings
    at every install (make demo); the string form needs setuptools >= 77."""
    import tomllib

    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert project["project"]["license"] == "MIT"
    assert project["build-system"]["requires"] == ["setuptools>=77"]
