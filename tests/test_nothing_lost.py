"""Nothing lost, round two (issue 32): one writer per directory, a stop during the final
test keeps the training, errors found after the start are one line that says what was
kept, --overwrite trusts only minibots' markers, and no output is replaced silently."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import CONFIGS, REPO, invoke_cli, minibots_exe, run_cli, sets, write_yaml
from minibots import atomic, rundir
from test_interrupt import assert_same_results, wait_for
from test_user_safety import BUDGET, assert_refused, snapshot

pytestmark = pytest.mark.cli

# Scenario a, 2 runs: a second of training, then a final test of about ten seconds.
LONG_TEST = ["--set", "train.runs=2", "--set", "train.episodes=300000", "--set",
             "train.epsilon.every=30", "--set", "eval.episodes=6000000", "--set",
             "eval.curve_points=4"]


def train_cmd(out, *extra):
    return [minibots_exe(), "train", "--config", "configs/scenario_a.yaml", "--out", str(out),
            "--quiet", *extra]


def holder(out: Path) -> str:
    """The PID a running writer put into DIR/writer.lock."""
    wait_for(out / "writer.lock")
    return (out / "writer.lock").read_text().split()[0]


def stop(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=120)


# ------------------------------------------------------------------ 1: one writer

def test_a_running_training_refuses_a_second_writer(tmp_path):
    out = tmp_path / "run"
    first = subprocess.Popen(train_cmd(out, *sets(["train.runs=2", "train.episodes=50000000"])),
                             cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert holder(out) == str(first.pid)
        config = (out / "config.yaml").read_text()
        for args in (["train", "-c", "configs/scenario_a.yaml", "-o", out, "--overwrite",
                      "--set", "train.seed=7", "-q"], ["train", "--resume", out, "-q"]):
            second = run_cli(*args, cwd=REPO)
            lines = second.stderr.splitlines()
            assert second.returncode == 2 and len(lines) == 1, second.stderr
            assert lines[0].startswith(f"error: {out} is being written by process "
                                       f"{first.pid} (minibots train"), lines[0]
        assert (out / "config.yaml").read_text() == config
        assert first.poll() is None   # the first training goes on
    finally:
        stop(first)
    assert first.returncode == 130
    assert not (out / "writer.lock").exists()   # released: --resume may lock it now


def test_a_locked_sweep_directory_is_refused(tmp_path):
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "sweep.yaml").write_text("# profile: None\n# --set: []\nbase: x.yaml\n")
    code = ("import sys, time; from minibots import dirlock; dirlock.acquire(sys.argv[1]); "
            "print('locked', flush=True); time.sleep(120)")
    other = subprocess.Popen([sys.executable, "-c", code, str(out)], stdout=subprocess.PIPE,
                             text=True)
    try:
        assert other.stdout.readline() == "locked\n"
        sweep = write_yaml(tmp_path / "s.yaml", {"base": str(CONFIGS / "scenario_a.yaml"),
                                                  "grid": {"reward.k": [1]}})
        result = invoke_cli("sweep", "-c", sweep, "-o", out, "-q")
        assert_refused(result, f"{out} is being written by process {other.pid}")
        assert sorted(p.name for p in out.iterdir()) == ["sweep.yaml", "writer.lock"]
    finally:
        other.kill()
        other.wait()


@pytest.mark.fast
def test_a_run_directory_made_meanwhile_by_another_process_is_not_replaced(tmp_path,
                                                                          monkeypatch):
    from minibots.config import load_config
    from minibots.errors import MinibotsError
    from minibots.training import start_state

    out = tmp_path / "run"

    def another_writer(path, table_bytes):   # between the checks and the rename
        out.mkdir()
        (out / "theirs.txt").write_text("theirs\n")
    monkeypatch.setattr(rundir, "check_space", another_writer)
    state = start_state(load_config(CONFIGS / "demo.yaml"))
    with pytest.raises(MinibotsError, match=f"{out} was created by another process meanwhile"):
        rundir.start_run(out, state)
    assert snapshot(tmp_path) == {"run": None, "run/theirs.txt": b"theirs\n"}


# ------------------------------------------------------------------ 2: the final test

@pytest.fixture(scope="module")
def long_test_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference") / "run"
    subprocess.run(train_cmd(out, *LONG_TEST), cwd=REPO, check=True, capture_output=True,
                   timeout=600)
    return out


def test_ctrl_c_during_the_final_test_keeps_the_training(tmp_path, long_test_reference):
    out = tmp_path / "run"
    proc = subprocess.Popen(train_cmd(out, *LONG_TEST), cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    wait_for(out / "checkpoint.npz", timeout=300)   # written when the training ends
    proc.send_signal(signal.SIGINT)
    asked = time.monotonic()
    _, stderr = proc.communicate(timeout=120)
    assert time.monotonic() - asked < 5, "the final test did not stop within seconds"
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert "interrupted during the final test" in stderr
    assert f"{out} keeps the whole training" in stderr
    assert f"minibots train --resume {out}" in stderr
    doc = json.loads((out / "summary.json").read_text())
    assert doc["status"] == "interrupted" and doc["episodes_done"] == 300_000
    assert not (out / "tables.npz").exists()

    resumed = run_cli("train", "--resume", out, "--quiet", cwd=REPO, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    assert_same_results(out, long_test_reference)
    # Only the test ran: the training clock is the checkpoint's.
    assert json.loads((out / "summary.json").read_text())["train_seconds"] == \
        doc["train_seconds"]


# ------------------------------------------------------------------ 3: one line each

def checkpointed_run(out: Path, *overrides: str) -> Path:
    """A run directory stopped after its first checkpoint (written by the real writer)."""
    from minibots.config import load_config
    from minibots.training import start_state

    state = start_state(load_config(CONFIGS / "scenario_a.yaml",
                                    ["train.runs=2", "train.episodes=1000", *overrides]))
    rundir.start_run(out, state).release()
    state.interrupted = True
    rundir.write_checkpoint(out, state)
    return out


@pytest.mark.fast
def test_a_truncated_checkpoint_is_one_line(tmp_path):
    out = checkpointed_run(tmp_path / "run")
    with open(out / "checkpoint.npz", "r+b") as fh:
        fh.truncate(100)
    before = snapshot(tmp_path)
    assert_refused(invoke_cli("train", "--resume", out, "-q"),
                   f"{out / 'checkpoint.npz'} is damaged", "--overwrite")
    assert snapshot(tmp_path) == before


@pytest.mark.fast
@pytest.mark.parametrize("overrides, fragment", [
    (["motion.calibration=missing.yaml"], "motion.calibration = missing.yaml: no such file"),
    (["robot.mass_kg=0.2"], "robot.mass_kg"),
])
def test_a_bad_calibration_is_refused_before_anything_is_written(tmp_path, overrides,
                                                                 fragment):
    before = snapshot(tmp_path)
    result = invoke_cli("train", "-c", CONFIGS / "scenario_a.yaml", "-o", tmp_path / "run",
                        "-q", *sets(["motion.model=surrogate", "train.runs=1", *overrides]))
    assert_refused(result, fragment)
    assert snapshot(tmp_path) == before


@pytest.mark.fast
@pytest.mark.parametrize("key, limit", [("train.episodes", "1,000,000,000,000"),
                                        ("train.epsilon.every", "9,223,372,036,854,775,807"),
                                        ("eval.curve_episodes", "1,000,000"),
                                        ("train.max_steps", "100,000")])
def test_integers_out_of_range_are_refused_at_load(tmp_path, key, limit):
    big = "100000000000000000000000"
    result = invoke_cli("train", "-c", CONFIGS / "demo.yaml", "-o", tmp_path / "run",
                        "--set", f"{key}={big}")
    assert_refused(result, f"{key} = {big}: expected an integer from 1 to {limit}")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.fast
@pytest.mark.parametrize("encoding, fragment", [("utf-16", "(it looks like UTF-16)"),
                                                ("latin-1", "byte 0xe9 at offset 3")])
def test_a_config_not_in_utf8_is_one_line(tmp_path, encoding, fragment):
    path = tmp_path / "cfg.yaml"
    path.write_text("# réglé\nscenario: a\n", encoding=encoding)
    result = invoke_cli("train", "-c", path, "-o", tmp_path / "run")
    assert_refused(result, f"{path} is not UTF-8 text", fragment, "save it as UTF-8")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg.yaml"]


@pytest.mark.fast
def test_a_key_given_twice_is_refused(tmp_path):
    path = tmp_path / "cfg.yaml"
    path.write_text("train:\n  runs: 2\n  runs: 3\n")
    assert_refused(invoke_cli("config", "-c", path),
                   f"{path} at line 3, column 3: key 'runs' is given twice")


def sweep_file(tmp_path: Path) -> Path:
    return write_yaml(tmp_path / "s.yaml", {"base": str(CONFIGS / "scenario_a.yaml"),
                                            "set": {"train.runs": 1, "train.episodes": 50,
                                                    "eval.episodes": 5,
                                                    "eval.curve_points": 0},
                                            "grid": {"reward.k": [1, 2]}})


@pytest.mark.fast
def test_sweep_into_a_read_only_place_writes_nothing(tmp_path, monkeypatch):
    locked = tmp_path / "locked"
    locked.mkdir()
    real = atomic.os.access
    monkeypatch.setattr(atomic.os, "access",
                        lambda path, mode: Path(path) != locked and real(path, mode))
    sweep = sweep_file(tmp_path)
    before = snapshot(tmp_path)
    assert_refused(invoke_cli("sweep", "-c", sweep, "-o", locked / "sw", "-q"),
                   f"cannot write {locked / 'sw' / 'sweep.yaml'}: {locked} is not writable")
    assert snapshot(tmp_path) == before


def full_disk_at(monkeypatch, name: str) -> None:
    """Writing the file ``name`` fails as on a full disk (at its flush)."""
    import errno

    real = atomic._fsync

    def fsync(path):
        if Path(path).name.startswith(f".{name}."):
            raise OSError(errno.ENOSPC, "No space left on device")
        real(path)
    monkeypatch.setattr(atomic, "_fsync", fsync)


@pytest.mark.fast
def test_a_full_disk_during_a_sweep_is_one_line_saying_what_was_kept(tmp_path, monkeypatch):
    full_disk_at(monkeypatch, "sweep.csv")
    out = tmp_path / "sw"
    result = invoke_cli("sweep", "-c", sweep_file(tmp_path), "-o", out, "-q", "--workers", 1)
    assert_refused(result, f"cannot write {out / 'sweep.csv'}: No space left on device",
                   f"the runs finished before are kept in {out}")
    assert not (out / "writer.lock").exists()
    monkeypatch.undo()
    again = invoke_cli("sweep", "-c", sweep_file(tmp_path), "-o", out, "-q", "--workers", 1)
    assert again.exit_code == 0, again.output
    assert len((out / "sweep.csv").read_text().splitlines()) == 3   # a header, two cells


@pytest.mark.fast
def test_a_full_disk_at_the_results_keeps_the_training(tmp_path, empty_config, monkeypatch):
    full_disk_at(monkeypatch, "tables.npz")
    out = tmp_path / "run"
    result = invoke_cli("train", "-c", empty_config, "-o", out, "-q", *BUDGET)
    assert_refused(result, f"cannot write {out / 'tables.npz'}: No space left on device",
                   f"{out} keeps the whole training", f"minibots train --resume {out}")
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    monkeypatch.undo()
    resumed = invoke_cli("train", "--resume", out, "-q")
    assert resumed.exit_code == 0, resumed.output
    assert json.loads((out / "summary.json").read_text())["status"] == "complete"


@pytest.mark.fast
def test_a_full_disk_before_the_first_checkpoint_leaves_nothing(tmp_path, empty_config,
                                                                monkeypatch):
    full_disk_at(monkeypatch, "checkpoint.npz")
    out = tmp_path / "run"
    result = invoke_cli("train", "-c", empty_config, "-o", out, "-q", *BUDGET)
    assert_refused(result, f"cannot write {out / 'checkpoint.npz'}: No space left on device",
                   f"nothing was kept ({out} is removed)")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty.yaml"]


# ------------------------------------------------------------------ 4: markers and kinds

@pytest.mark.fast
def test_a_users_folder_with_a_sweep_file_survives_overwrite(tmp_path, empty_config):
    sweep = sweep_file(tmp_path)
    study = tmp_path / "study"
    study.mkdir()
    (study / "sweep.yaml").write_text((REPO / "experiments" / "fig7_kc.yaml").read_text())
    (study / "notes.md").write_text("notes\n")
    before = snapshot(tmp_path)
    assert_refused(invoke_cli("train", "-c", empty_config, "-o", study, "--overwrite", "-q",
                              *BUDGET), f"--overwrite {study}: not a directory minibots wrote")
    assert_refused(invoke_cli("sweep", "-c", sweep, "-o", study, "-q"),
                   "not a sweep directory")
    assert snapshot(tmp_path) == before


@pytest.mark.fast
def test_overwrite_refuses_to_replace_another_kind(tmp_path, empty_config):
    sweep = tmp_path / "sweep"
    done = invoke_cli("sweep", "-c", sweep_file(tmp_path), "-o", sweep, "-q", "--workers", 1)
    assert done.exit_code == 0, done.output
    run = tmp_path / "run"
    assert invoke_cli("train", "-c", empty_config, "-o", run, "-q", *BUDGET).exit_code == 0
    before = snapshot(tmp_path)
    assert_refused(invoke_cli("train", "-c", empty_config, "-o", sweep, "--overwrite", "-q",
                              *BUDGET), f"--overwrite {sweep}: a sweep directory, not a "
                                        f"training run")
    assert_refused(invoke_cli("simulate", "-c", CONFIGS / "physics.yaml", "--seconds", 0.1,
                              "-o", run, "--overwrite", "-q"),
                   f"--overwrite {run}: a training run directory, not a simulation")
    assert snapshot(tmp_path) == before


# ------------------------------------------------------------------ 5: calibrate --out

@pytest.mark.fast
def test_calibrate_refuses_an_existing_out_without_overwrite(tmp_path):
    out = tmp_path / "README.md"
    out.write_text("someone's file\n")
    args = ["calibrate", "-c", CONFIGS / "physics.yaml", "--out", out, "--samples"]
    assert_refused(invoke_cli(*args, 2), f"--out {out} exists; pass --overwrite")
    # With --overwrite the file passes; the next check (of --samples) then refuses.
    assert_refused(invoke_cli(*args, 1, "--overwrite"), "--samples = 1")
    assert out.read_text() == "someone's file\n"


# ------------------------------------------------------------------ 6: limits, chunks

@pytest.mark.fast
def test_evaluate_refuses_episodes_beyond_the_limit(tmp_path):
    from test_evaluate import diagonal_first, make_run

    run = make_run(tmp_path / "run", [diagonal_first])
    assert_refused(invoke_cli("evaluate", "--run", run, "--out", tmp_path / "t.csv",
                              "--episodes", 100_000_000_000),
                   "--episodes = 100000000000: expected an integer from 1 to 1,000,000,000")
    assert not (tmp_path / "t.csv").exists()


@pytest.mark.fast
def test_a_long_grid_test_takes_short_calls_with_progress(monkeypatch):
    from minibots import seeding
    from minibots.kernels.learning import STAT_COLUMNS, evaluate_runs
    from minibots import trajectories
    from minibots.training import grid
    from minibots.training.state import stats_to_rows
    from minibots.world import build_rules, build_world_for
    from test_evaluate import config, diagonal_first, kernel_tables, off_board, oscillate

    cfg = config(3)
    q = kernel_tables([diagonal_first, off_board, oscillate])
    world, rules = build_world_for(cfg), build_rules(cfg)
    assert trajectories.test_call_episodes(np.empty((20, 4, 1, 1, 1)), rules) == 12_500
    rng = seeding.states(1, 3, seeding.TEST)
    # A test of one call gives what one kernel call gives, bit for bit.
    stats = np.zeros((3, len(STAT_COLUMNS)))
    evaluate_runs(q, rng.copy(), world, rules, 1000, stats)
    expected = stats_to_rows(stats)
    assert json.dumps(grid.evaluate_tables(q, world, rules, 1000, rng.copy())) == \
        json.dumps(expected)
    monkeypatch.setattr(trajectories, "TEST_CALL_STEPS", 3 * 4 * 200 * 300)   # 300 a call
    seen = []
    rows = grid.evaluate_tables(q, world, rules, 1000, rng.copy(),
                                progress=lambda done, total: seen.append((done, total)))
    assert seen == [(900, 3000), (1800, 3000), (2700, 3000), (3000, 3000)]
    counts = [k for k in expected[0] if k.endswith("_rate")]
    assert [[r[k] for k in counts] for r in rows] == [[r[k] for k in counts] for r in expected]
    assert 0 < expected[0]["success_rate"] and 0 < expected[1]["off_board_rate"]


# ------------------------------------------------------------------ 7: --resume's config

@pytest.mark.fast
@pytest.mark.parametrize("edit", [("runs: 2", "runs: 3"), ("episodes: 1000", "episodes: 900")])
def test_resume_refuses_an_edited_config(tmp_path, edit):
    out = checkpointed_run(tmp_path / "run")
    path = out / "config.yaml"
    assert edit[0] in path.read_text()
    path.write_text(path.read_text().replace(*edit))
    before = snapshot(tmp_path)
    assert_refused(invoke_cli("train", "--resume", out, "-q"),
                   f"{path} is not the config {out / 'checkpoint.npz'} was trained with")
    assert snapshot(tmp_path) == before


# ------------------------------------------------------------------ 8: --runs

@pytest.mark.fast
def test_a_training_of_some_runs_is_evaluated_as_those_runs(tmp_path, empty_config):
    out = tmp_path / "run"
    budget = sets(["scenario=a", "train.runs=4", "train.episodes=200", "eval.episodes=30",
                   "eval.curve_points=0"])
    trained = invoke_cli("train", "-c", empty_config, "-o", out, "--runs", "1-3", "-q", *budget)
    assert trained.exit_code == 0, trained.output
    doc = json.loads((out / "summary.json").read_text())
    assert doc["trained_runs"] == [1, 2, 3]
    result = invoke_cli("evaluate", "--run", out, "--out", tmp_path / "t.csv", "--per-run",
                        tmp_path / "r.csv", "--episodes", 30, "--record", 0)
    assert result.exit_code == 0, result.output
    lines = (tmp_path / "r.csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = [dict(zip(header, line.split(","))) for line in lines[1:]]
    assert [int(r["run"]) for r in rows] == [1, 2, 3]
    # The evaluation replays each run's own final test.
    assert [float(r["success_rate"]) for r in rows] == [
        round(100 * r["success_rate"], 1) for r in doc["runs"]]


@pytest.mark.fast
def test_an_empty_run_range_names_it(tmp_path, empty_config):
    assert_refused(invoke_cli("train", "-c", empty_config, "-o", tmp_path / "run", "--runs",
                              "2-1", *BUDGET), "--runs = '2-1': the range 2-1 is empty")
    assert list(tmp_path.iterdir()) == [empty_config]


# ------------------------------------------------------------------ also

@pytest.mark.fast
def test_doctor_says_partly_warm_when_some_kernels_are_cached(monkeypatch):
    from minibots import doctor

    monkeypatch.setattr(doctor, "cache_state", lambda: ("/cache", ["learning.evaluate_runs"], 0))
    assert list(doctor.report())[-1] == (
        "kernel cache: /cache (partly warm: 1 of 3 entry points cached; the first training "
        "compiles the others (`minibots doctor --warm` does it now))")


@pytest.mark.fast
@pytest.mark.parametrize("option", ["--physics-robots", "--ode-robots", "--single-episodes"])
def test_bench_checks_its_options_before_measuring(option):
    result = invoke_cli("bench", option, -1)
    assert_refused(result, f"{option} = -1: expected an integer >= 0")
    assert result.stdout == ""


@pytest.mark.fast
def test_version():
    from minibots import __version__

    result = invoke_cli("--version")
    assert result.exit_code == 0 and result.stdout == f"minibots {__version__}\n"


@pytest.mark.fast
def test_an_empty_config_says_what_it_will_train(tmp_path, empty_config, monkeypatch):
    from minibots import doctor
    from minibots.cli.training_writer import TrainingWriter
    from minibots.config import load_config
    from minibots.training import backend_for, start_state

    writer = TrainingWriter(tmp_path / "run")
    writer.state = start_state(load_config(empty_config))
    writer.backend = backend_for(writer.state.config)
    monkeypatch.setattr(doctor, "cache_state", lambda: ("/cache", [], 0))
    assert writer.plan() == [
        f"train: scenario f, double Q, 20 runs x 25,000,000 episodes, then 1,000 test "
        f"episodes per run, into {tmp_path / 'run'}",
        "train: compiling the kernels first (once after installing, about 40 s)"]


@pytest.mark.fast
def test_the_progress_bar_keeps_the_count_and_the_eta_on_80_columns():
    import io

    from rich.console import Console

    from minibots.cli.progress import rich_bar

    console = Console(width=80, record=True, file=io.StringIO(), color_system=None)
    bar = rich_bar("training", console)
    task = bar.add_task("training", total=25_000_000,
                        note="81,000 episodes/s  train success 45%", eta="-")
    bar.update(task, completed=12_345_678, eta="2 h 03 min")
    console.print(bar.make_tasks_table(bar.tasks))
    line = console.export_text().splitlines()[0]
    assert "12345678/25000000" in line and " ETA 2 h 03 min" in line and "81,000" in line


@pytest.mark.fast
@pytest.mark.parametrize("args, fragment", [
    (["--robots", 3], "--robots: not used under motion.action cell (it takes --samples"),
    (["--decisions", 2, "--set", "motion.action=hold", "--samples", 3],
     "--samples: not used under motion.action hold (it takes --robots and --decisions"),
])
def test_calibrate_refuses_the_options_of_the_other_action(tmp_path, args, fragment):
    result = invoke_cli("calibrate", "-c", CONFIGS / "physics.yaml", "--out",
                        tmp_path / "cal.yaml", *args)
    assert_refused(result, fragment)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.fast
def test_a_long_grid_evaluation_shows_its_progress(tmp_path):
    from test_evaluate import diagonal_first, make_run

    run = make_run(tmp_path / "run", [diagonal_first])
    result = invoke_cli("evaluate", "--run", run, "--out", tmp_path / "t.csv", "--episodes",
                        100_000, "--record", 0)
    assert result.exit_code == 0, result.output
    assert result.stderr.splitlines()[-1].startswith(
        "testing: 100,000/100,000 episodes (100 %)")
    short = invoke_cli("evaluate", "--run", run, "--out", tmp_path / "t.csv", "--episodes",
                       1000, "--record", 0, "--overwrite")
    assert short.exit_code == 0 and short.stderr == ""
