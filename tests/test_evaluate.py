"""minibots evaluate: known policies give known numbers, the CSV's schema, units and std,
the recorded episodes are the evaluated ones, and bad run directories are refused."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import TINY, invoke_cli, run_cli, sets, write_yaml
from minibots import evaluate as ev
from minibots import seeding, table2
from minibots.cli import app
from minibots.config import builtin_scenarios, from_dict
from minibots.kernels.grid import N_ACTIONS
from minibots.kernels.learning import STAT_COLUMNS, evaluate_runs
from minibots.recording import RECORDING_FILE, write_recording
from minibots.rules import REPORTED_CAUSES
from minibots.rundir import write_run
from minibots.training import start_state, train
from minibots.trajectories import NEIGHBOUR_BINS, record_runs
from minibots.world import build_rules, build_world_for

pytestmark = pytest.mark.kernel

SQRT2 = math.sqrt(2)
GOALS = [(11, 15), (15, 19), (19, 15), (15, 11)]  # scenario a (and every four-robot one)
# Headings: 0 = +x, 1 = +x+y, 2 = +y, 3 = -x+y, 4 = -x, 5 = -x-y, 6 = -y, 7 = +x-y.
FIXED_STARTS = [{"x": 1, "y": 13}, {"x": 17, "y": 29}, {"x": 29, "y": 17}, {"x": 13, "y": 1}]


def diagonal_first(i: int, x: int, y: int) -> int:
    """Scenario a: each robot heads for its goal's row (or column) diagonally, then goes
    straight; the four paths never come within 5 cm of each other."""
    gx, gy = GOALS[i]
    if i in (0, 2):                      # left and right robots: fix y while moving in x
        sx = 1 if gx > x else -1
        if y == gy:
            return 0 if sx > 0 else 4
        return {(1, 1): 1, (1, -1): 7, (-1, 1): 3, (-1, -1): 5}[(sx, 1 if gy > y else -1)]
    sy = 1 if gy > y else -1             # top and bottom robots: fix x while moving in y
    if x == gx:
        return 2 if sy > 0 else 6
    return {(1, 1): 1, (1, -1): 7, (-1, 1): 3, (-1, -1): 5}[(1 if gx > x else -1, sy)]


def off_board(i: int, x: int, y: int) -> int:
    """Robot 3 (starting at x 28..30) walks off the right edge; the others as above."""
    return 0 if i == 2 else diagonal_first(i, x, y)


def oscillate(i: int, x: int, y: int) -> int:
    """Every robot steps back and forth in place: the step limit ends every episode."""
    if i in (0, 2):
        return 2 if y % 2 == 0 else 6
    return 0 if x % 2 == 0 else 4


def policy_table(policy, robots: int = 4, size: int = 31) -> np.ndarray:
    """(robots, states, 8) table whose greedy action is policy(i, x, y) in every state
    (all 9 neighbour classes of a lattice point)."""
    q = np.zeros((robots, size * size * 9, N_ACTIONS))
    for i in range(robots):
        for x in range(size):
            for y in range(size):
                s = (x * size + y) * 9
                q[i, s:s + 9, policy(i, x, y)] = 1.0
    return q


def config(runs: int, algorithm: str = "single", starts=None, **extra):
    scenario = dict(builtin_scenarios()["a"])
    if starts is not None:
        scenario["starts"] = starts
    return from_dict({"scenario": scenario, "algorithm": algorithm,
                      "train": {"runs": runs, "episodes": 10, "seed": 5},
                      "eval": {"episodes": 50}, **extra})


def kernel_tables(policies, algorithm="single") -> np.ndarray:
    """(runs, robots, states, tables, 8): one policy per run; double keeps B at 0."""
    q = np.stack([policy_table(p) for p in policies])[:, :, :, None, :]
    if algorithm != "single":
        q = np.concatenate([q, np.zeros_like(q)], axis=3)
    return np.ascontiguousarray(q)


def make_run(directory: Path, policies, algorithm="single", starts=None, **extra) -> Path:
    """A run directory written by the real writer around hand-built tables."""
    cfg = config(len(policies), algorithm, starts, **extra)
    state = start_state(cfg)
    state.q[:] = kernel_tables(policies, algorithm)
    write_run(directory, state)
    return directory


def run_rows(run_dir: Path, episodes: int, seed=None, record=0):
    return ev.evaluate([run_dir], episodes, seed, record)[0]


# ------------------------------------------------------------------ known policies

@pytest.mark.fast
def test_known_policy_with_fixed_starts_gives_exact_numbers(tmp_path):
    run = make_run(tmp_path / "fixed", [diagonal_first], starts=FIXED_STARTS)
    row = table2.table_row(run_rows(run, 40))
    # Every robot: 2 diagonal moves then 8 straight ones.
    assert row["success_rate_mean"] == 100.0 and row["no_failure_rate_mean"] == 100.0
    assert row["path_steps_mean"] == 10.0
    assert row["path_length_mean"] == pytest.approx(8 + 2 * SQRT2, abs=1e-12)
    assert row["success_rate_std"] == 0.0 and row["path_length_std"] == 0.0
    assert all(row[f"{c}_rate_mean"] == 0.0 for c in REPORTED_CAUSES)


@pytest.mark.fast
@pytest.mark.parametrize("algorithm", ["single", "double"])
def test_known_policy_in_scenario_a(tmp_path, algorithm):
    run = make_run(tmp_path / algorithm, [diagonal_first], algorithm)
    evaluation = run_rows(run, 400)
    row = table2.table_row(evaluation)
    assert row["success_rate_mean"] == 100.0 and row["truncation_rate_mean"] == 0.0
    # Robot 1 starts at x in {0, 1, 2} and moves 11 - x times (|y - 15| of them diagonal,
    # |y - 15| uniform on {0, 1, 1, 2, 2}); by symmetry the same for every robot.
    assert row["path_steps_mean"] == pytest.approx(10.0, abs=0.15)
    assert row["path_length_mean"] == pytest.approx(10 + 1.2 * (SQRT2 - 1), abs=0.15)
    assert 8 <= row["path_steps_mean"] < row["path_length_mean"] <= 11 + 2 * (SQRT2 - 1)


def test_failure_breakdown_of_known_policies(tmp_path):
    broken = table2.table_row(run_rows(make_run(tmp_path / "off", [off_board]), 30))
    assert broken["success_rate_mean"] == 0.0 and broken["no_failure_rate_mean"] == 0.0
    assert broken["off_board_rate_mean"] == 100.0
    assert broken["collision_rate_mean"] == broken["zone_rate_mean"] == 0.0
    assert math.isnan(broken["path_length_mean"]) and broken["runs_with_success"] == 0

    looping = table2.table_row(run_rows(make_run(tmp_path / "loop", [oscillate]), 5))
    assert looping["success_rate_mean"] == 0.0
    assert looping["no_failure_rate_mean"] == 100.0  # truncations are not failures...
    assert looping["truncation_rate_mean"] == looping["step_limit_rate_mean"] == 100.0
    assert looping["off_board_rate_mean"] == looping["collision_rate_mean"] == 0.0


# ------------------------------------------------------------------ aggregation and CSV

@pytest.mark.fast
def test_aggregate_units_and_population_std():
    rows = [{"success_rate": 0.2, "no_failure_rate": 0.5, "truncation_rate": 0.3,
             "path_length_cm": 10.0, "path_steps": 8.0},
            {"success_rate": 0.4, "no_failure_rate": 0.5, "truncation_rate": 0.1,
             "path_length_cm": 14.0, "path_steps": 12.0},
            {"success_rate": 0.0, "no_failure_rate": 0.0, "truncation_rate": 0.0,
             "path_length_cm": math.nan, "path_steps": math.nan}]
    for row, off in zip(rows, (0.5, 0.5, 1.0)):
        row.update({f"{c}_rate": 0.0 for c in REPORTED_CAUSES}, off_board_rate=off)
    agg = table2.aggregate(rows)
    assert agg["success_rate_mean"] == pytest.approx(20.0)          # percent
    assert agg["success_rate_std"] == pytest.approx(math.sqrt(800 / 3))  # not sqrt(800 / 2)
    assert agg["path_length_mean"] == 12.0 and agg["path_length_std"] == 2.0  # cm, ddof 0
    assert agg["path_steps_mean"] == 10.0 and agg["path_steps_std"] == 2.0
    assert agg["off_board_rate_mean"] == pytest.approx(200 / 3)
    assert agg["runs_with_success"] == 2


TABLE_HEAD = ["scenario", "algorithm", "runs", "test_episodes", "test_seed",
              "success_rate_mean", "success_rate_std", "path_length_mean", "path_length_std",
              "no_failure_rate_mean", "no_failure_rate_std", "path_steps_mean",
              "path_steps_std", "truncation_rate_mean", "truncation_rate_std"]


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.fast
def test_table2_csv_end_to_end_with_known_numbers(tmp_path):
    """Run 0 always succeeds (10 moves, 8 + 2 sqrt 2 cm), run 1 always walks off the
    board: mean 50 %, population std 50 %, path from run 0 only."""
    run = make_run(tmp_path / "mixed", [diagonal_first, off_board], starts=FIXED_STARTS,
                   reward={"k": 2.0, "c": 0.25}, env={"move_order": "sequential"})
    out, per_run, md = tmp_path / "t" / "table.csv", tmp_path / "runs.csv", tmp_path / "t.md"
    done = invoke_cli("evaluate", "--run", run, "--episodes", 20, "--out", out,
                      "--per-run", per_run, "--markdown", md, "--seed", 9)
    assert done.exit_code == 0, done.output
    with open(out, newline="") as fh:
        header = next(csv.reader(fh))
    assert header[:len(TABLE_HEAD)] == TABLE_HEAD
    for column in ("collision_rate_mean", "zone_rate_mean", "off_board_rate_mean",
                   "other_goal_rate_mean", "step_limit_rate_mean", "k", "c",
                   "train_episodes", "env.move_order", "run_dir"):
        assert column in header
    assert "reward.step_cost" not in header  # reading switches at their default are left out
    (row,) = read_csv(out)
    assert row["scenario"] == "a" and row["algorithm"] == "single"
    assert int(row["runs"]) == 2 and int(row["test_episodes"]) == 20
    assert int(row["test_seed"]) == 9 and row["env.move_order"] == "sequential"
    assert float(row["success_rate_mean"]) == 50.0 and float(row["success_rate_std"]) == 50.0
    assert float(row["off_board_rate_mean"]) == 50.0
    assert float(row["path_length_mean"]) == pytest.approx(8 + 2 * SQRT2, abs=5e-5)  # 4 decimals
    assert float(row["path_length_std"]) == 0.0 and float(row["path_steps_mean"]) == 10.0
    assert int(row["runs_with_success"]) == 1
    assert (float(row["k"]), float(row["c"]), int(row["train_episodes"])) == (2.0, 0.25, 10)

    runs = read_csv(per_run)
    assert [int(r["run"]) for r in runs] == [0, 1]
    assert [float(r["success_rate"]) for r in runs] == [100.0, 0.0]
    assert runs[1]["path_length"] == ""  # no successful episode: no path
    assert [int(r["run_test_seed"]) for r in runs] == [
        seeding.run_seed(9, r, seeding.TEST) for r in (0, 1)]

    assert "50.0 ± 50.0" in done.stdout and "10.83 ± 0.00" in done.stdout
    text = md.read_text()
    assert "| scenario | Single Q success (%) | Single Q path (cm) |" in text
    assert "| a | 50.0 ± 50.0 | 10.83 ± 0.00 |" in text
    assert (run / RECORDING_FILE).exists()


def test_table2_layout_and_paper_metrics(tmp_path):
    good = make_run(tmp_path / "good", [diagonal_first], "double", starts=FIXED_STARTS)
    single = make_run(tmp_path / "single", [diagonal_first, off_board], starts=FIXED_STARTS)
    rows = [table2.table_row(e) for e in ev.evaluate([single, good], 10)]
    header, body = table2.table2(rows, "strict")
    assert header == ["scenario", "Double Q success (%)", "Double Q path (cm)",
                      "Single Q success (%)", "Single Q path (cm)"]
    assert body == [["a", "100.0 ± 0.0", "10.83 ± 0.00", "50.0 ± 50.0", "10.83 ± 0.00"]]
    header, body = table2.table2(rows, "paper")
    assert header[1:3] == ["Double Q no failure (%)", "Double Q path (moves)"]
    assert body[0][1:3] == ["100.0 ± 0.0", "10.00 ± 0.00"]
    # The metric readings. Every robot of diagonal_first moves 10 times and arrives; under
    # off_board robot 3 leaves the board on the second step, when no robot has arrived and
    # each has moved twice.
    header, body = table2.table2(rows, "robots")
    assert header[1:3] == ["Double Q robots at goal (%)", "Double Q path, all robots (moves)"]
    assert body == [["a", "100.0 ± 0.0", "10.00 ± 0.00", "50.0 ± 50.0", "6.00 ± 4.00"]]
    header, body = table2.table2(rows, "joint")
    assert header[3:5] == ["Single Q no failure (%)", "Single Q path (joint steps)"]
    assert body == [["a", "100.0 ± 0.0", "10.00 ± 0.00", "50.0 ± 50.0", "10.00 ± 0.00"]]


def test_results_without_the_metric_readings_keep_the_csv_they_had(tmp_path):
    """Compact results written before the metric readings lack them: their CSV has no
    metric-reading columns (as before), and a mix of runs with and without is NaN."""
    run = make_run(tmp_path / "run", [diagonal_first, off_board], starts=FIXED_STARTS)
    (evaluation,) = ev.evaluate([run], 10)
    assert "robot_success_rate_mean" in table2.csv_text([table2.table_row(evaluation)])
    old = [{k: v for k, v in row.items() if k not in table2.METRIC_READINGS}
           for row in evaluation.rows]
    evaluation.rows = old
    text = table2.csv_text([table2.table_row(evaluation)])
    assert not any(m in text for m in table2.METRIC_READINGS)
    evaluation.rows = [old[0], ev.evaluate([run], 10)[0].rows[1]]
    assert math.isnan(table2.table_row(evaluation)["robot_success_rate_mean"])


def test_default_seed_replays_the_training_test(tmp_path):
    cfg = from_dict({"scenario": "a", "train": {"episodes": 3000, "runs": 2, "seed": 11,
                                                "epsilon": {"every": 4}},
                     "eval": {"episodes": 60, "curve_points": 0}})
    result = train(cfg)
    write_run(tmp_path / "run", result)
    evaluation = run_rows(tmp_path / "run", 60)
    assert evaluation.seed == 11
    doc = json.loads((tmp_path / "run" / "summary.json").read_text())
    for mine, theirs in zip(evaluation.rows, doc["runs"]):
        for key in ("success_rate", "no_failure_rate", "truncation_rate"):
            assert mine[key] == theirs[key]
    other = run_rows(tmp_path / "run", 60, seed=12)
    assert other.seed == 12
    assert seeding.run_seed(11, 0, seeding.TEST) not in (seeding.run_seed(11, 0, seeding.TRAIN),
                                                         seeding.run_seed(11, 0, seeding.CURVE))


# ------------------------------------------------------------------ recorded episodes

@pytest.mark.parametrize("overrides", [{}, {"env": {"move_order": "sequential"}},
                                       {"algorithm": "single"}])
def test_recorded_episodes_are_the_evaluated_ones(overrides):
    """The recorder replays evaluate_runs' episodes: the same statistics, to the bit."""
    cfg = from_dict({"scenario": "f", "train": {"episodes": 1500, "runs": 2, "seed": 3,
                                                "epsilon": {"every": 3}},
                     "eval": {"episodes": 10, "curve_points": 0}, **overrides})
    result = train(cfg)
    world, rules = build_world_for(cfg), build_rules(cfg)
    rng = seeding.states(1, 2, seeding.TEST)
    stats = np.zeros((2, len(STAT_COLUMNS)))
    evaluate_runs(result.q, rng.copy(), world, rules, 300, stats)
    rec = record_runs(result.q, rng.copy(), world, rules, 300, 7)
    np.testing.assert_array_equal(rec.stats, stats)
    assert stats[:, STAT_COLUMNS.index("success")].sum() < 600  # some failures to compare
    # Recorded episodes end where their flags say.
    for r in range(2):
        for e in range(7):
            n = rec.steps[r, e]
            assert 1 <= n <= rules.max_steps
            if rec.flags[r, e] == 0:  # no failure, no step limit: all parked
                assert (rec.arrival[r, e] >= 0).all()
            assert (rec.xs[r, e, n:] == rec.xs[r, e, n]).all()


def test_a_long_replay_takes_several_calls_and_records_the_same(monkeypatch):
    """Replays longer than one kernel call (TEST_CALL_STEPS lowered to about 40 episodes)
    record the same episodes, neighbour bins and counts as one call, with progress."""
    from minibots import trajectories

    cfg = from_dict({"scenario": "f", "train": {"episodes": 1500, "runs": 2, "seed": 3,
                                                "epsilon": {"every": 3}},
                     "eval": {"episodes": 10, "curve_points": 0}})
    result = train(cfg)
    world, rules = build_world_for(cfg), build_rules(cfg)
    rng = seeding.states(1, 2, seeding.TEST)
    whole = record_runs(result.q, rng.copy(), world, rules, 300, 7)
    monkeypatch.setattr(trajectories, "TEST_CALL_STEPS", 2 * 4 * rules.max_steps * 40)
    seen = []
    parts = record_runs(result.q, rng.copy(), world, rules, 300, 7,
                        lambda done, total: seen.append((done, total)))
    assert seen[0] == (80, 600) and seen[-1] == (600, 600) and len(seen) == 8
    for name in ("xs", "ys", "rewards", "steps", "flags", "robot_flags", "arrival",
                 "neighbour_count"):
        np.testing.assert_array_equal(getattr(parts, name), getattr(whole, name), name)
    np.testing.assert_allclose(parts.neighbour_sum, whole.neighbour_sum, rtol=1e-12)
    counts = [STAT_COLUMNS.index(k) for k in ("episodes", "success", "no_failure")]
    np.testing.assert_array_equal(parts.stats[:, counts], whole.stats[:, counts])


def test_recorded_paths_and_neighbour_bins_of_a_known_policy(tmp_path):
    run = make_run(tmp_path / "fixed", [diagonal_first], starts=FIXED_STARTS)
    evaluation = run_rows(run, 12, record=3)
    rec = evaluation.recording
    assert rec.steps.tolist() == [[10, 10, 10]]
    assert (rec.arrival == 10).all() and (rec.flags == 0).all()
    path = [(1, 13), (2, 14), (3, 15)] + [(x, 15) for x in range(4, 12)]
    assert list(zip(rec.xs[0, 0, :11, 0], rec.ys[0, 0, :11, 0])) == path
    assert (rec.xs[0, 0, 11:, 0] == 11).all()
    # The four paths are rotations of each other: robot i at step t.
    rot = {0: lambda x, y: (x, y), 1: lambda x, y: (30 - y, 30 - x),
           2: lambda x, y: (30 - x, 30 - y), 3: lambda x, y: (y, x)}
    points = np.array([[rot[i](*p) for i in range(4)] for p in path], float)
    np.testing.assert_array_equal(rec.xs[0, 0, :11], points[:, :, 0])
    np.testing.assert_array_equal(rec.ys[0, 0, :11], points[:, :, 1])
    # Naive neighbour bins: point t of 10 moves falls in bin min(9, t); 12 episodes.
    want_sum = np.zeros((4, NEIGHBOUR_BINS))
    want_count = np.zeros((4, NEIGHBOUR_BINS), int)
    for t, row in enumerate(points):
        for i in range(4):
            d = min(np.hypot(*(row[i] - row[j])) for j in range(4) if j != i)
            want_sum[i, min(9, t)] += 12 * d
            want_count[i, min(9, t)] += 12
    np.testing.assert_allclose(rec.neighbour_sum[0], want_sum)
    np.testing.assert_array_equal(rec.neighbour_count[0], want_count)
    path_file = write_recording(evaluation)
    with np.load(path_file) as data:
        assert data["xs"].shape == (1, 3, 201, 4) and int(data["format_version"]) == 1
        assert data["zone"].sum() == 49 and data["starts"].sum() == 4
        assert data["goals"].tolist() == [list(g) for g in GOALS]


# ------------------------------------------------------------------ bad run directories

def corrupt(run: Path, case: str) -> str:
    """Damage a copy of a run directory; returns the file the error must name."""
    summary = run / "summary.json"
    if case == "missing-tables":
        (run / "tables.npz").unlink()
        return str(run / "tables.npz")
    if case == "missing-summary":
        summary.unlink()
        return str(summary)
    if case == "interrupted":
        doc = json.loads(summary.read_text())
        summary.write_text(json.dumps({**doc, "status": "interrupted"}))
        return "interrupted"
    if case == "other-version":
        doc = json.loads(summary.read_text())
        summary.write_text(json.dumps({**doc, "format_version": 2}))
        return "format_version 2"
    if case == "bad-json":
        summary.write_text("{not json")
        return str(summary)
    if case == "bad-yaml":
        (run / "config.yaml").write_text("train: {runs: [1\n")
        return str(run / "config.yaml")
    if case == "bad-config-value":
        (run / "config.yaml").write_text("train: {runs: 0}\n")
        return str(run / "config.yaml")
    if case == "garbage-npz":
        (run / "tables.npz").write_bytes(b"this is not a zip file at all")
        return str(run / "tables.npz")
    if case == "truncated-npz":
        data = (run / "tables.npz").read_bytes()
        (run / "tables.npz").write_bytes(data[:len(data) // 2])
        return str(run / "tables.npz")
    if case == "wrong-shape":
        np.savez(run / "tables.npz", q=np.zeros((1, 4, 10, 8)))
        return "shape"
    if case == "wrong-arrays":
        np.savez(run / "tables.npz", q_a=np.zeros((2, 4, 8649, 8)),
                 q_b=np.zeros((2, 4, 8649, 8)))
        return "q_a, q_b"
    raise AssertionError(case)


CASES = ["missing-tables", "missing-summary", "interrupted", "other-version", "bad-json",
         "bad-yaml", "bad-config-value", "garbage-npz", "truncated-npz", "wrong-shape",
         "wrong-arrays"]


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    base = tmp_path_factory.mktemp("pristine")
    return make_run(base / "run", [diagonal_first, oscillate])


def copy_run(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


def listing(directory: Path) -> set[str]:
    return {str(p.relative_to(directory)) for p in directory.rglob("*")}


@pytest.mark.fast
@pytest.mark.parametrize("case", CASES)
def test_bad_run_directory_exits_2_and_writes_nothing(tmp_path, pristine, case):
    good = copy_run(pristine, tmp_path / "good")
    bad = copy_run(pristine, tmp_path / "bad")
    fragment = corrupt(bad, case)
    before = listing(tmp_path)
    result = CliRunner().invoke(app, ["evaluate", "--run", str(good), "--run", str(bad),
                                      "--episodes", "5", "--out", str(tmp_path / "t.csv"),
                                      "--markdown", str(tmp_path / "t.md")])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert fragment in lines[0]
    assert result.stdout == ""
    assert listing(tmp_path) == before, "something was written"


@pytest.mark.fast
def test_missing_run_directory_and_bad_options(tmp_path, pristine):
    runner = CliRunner()
    base = ["evaluate", "--out", str(tmp_path / "t.csv")]
    cases = [(["--run", str(tmp_path / "nope")], "does not exist"),
             (["--run", str(pristine), "--episodes", "0"], "--episodes"),
             (["--run", str(pristine), "--metrics", "loose"], "--metrics"),
             (["--run", str(pristine), "--run", str(pristine)], "twice"),
             (["--run", str(pristine), "--per-run", str(tmp_path / "t.csv")], "different")]
    for args, fragment in cases:
        result = runner.invoke(app, base + args)
        assert result.exit_code == 2, (args, result.output)
        assert result.stderr.startswith("error: ") and fragment in result.stderr, args
    out_dir = tmp_path / "adir"
    out_dir.mkdir()
    result = runner.invoke(app, ["evaluate", "--run", str(pristine), "--out", str(out_dir)])
    assert result.exit_code == 2 and "is a directory" in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir"]


def test_evaluate_a_trained_run_through_the_console_script(tmp_path):
    cfg = write_yaml(tmp_path / "cfg.yaml", {"scenario": "a"})
    run = tmp_path / "run"
    proc = run_cli("train", "-c", cfg, "-o", run, "-q", *sets(TINY))
    assert proc.returncode == 0, proc.stderr
    proc = run_cli("evaluate", "--run", run, "--episodes", 20, "--out", tmp_path / "t.csv",
                   "--metrics", "paper")
    assert proc.returncode == 0, proc.stderr
    assert "paper reading" in proc.stdout and "no failure (%)" in proc.stdout
    assert "collision" in proc.stdout and "off board" in proc.stdout
    rows = read_csv(tmp_path / "t.csv")
    assert len(rows) == 1 and rows[0]["test_episodes"] == "20"
    summary = json.loads((run / "summary.json").read_text())
    assert float(rows[0]["success_rate_mean"]) == pytest.approx(
        100 * summary["aggregate"]["success_rate_mean"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg.yaml", "run", "t.csv"]


@pytest.mark.fast
def test_every_evaluate_and_plot_option_has_help_text():
    import typer

    command = typer.main.get_command(app)
    groups = [("evaluate", command.commands["evaluate"])]
    groups += [(f"plot {n}", c) for n, c in command.commands["plot"].commands.items()]
    assert {n for n, _ in groups} == {"evaluate", "plot curves", "plot trajectories",
                                      "plot neighbours", "plot sweep", "plot animate"}
    for name, cmd in groups:
        assert cmd.help, name
        for param in cmd.params:
            assert param.help and param.help.strip(), f"{name} {param.name} has no help"


def test_motion_line_says_so_when_no_episode_succeeded():
    """Times and joint steps are over successful episodes: with none, the line says so
    instead of printing nan; the in-move failure rates are still given."""
    row = {"scenario": "c", "motion": "ode", "motion_action": "cell",
           "time_to_goal_s_mean": math.nan, "time_to_goal_s_std": math.nan,
           "decisions_mean": math.nan, "decisions_std": math.nan,
           **{f"{key}_mean": 2.5 for key in table2.MOVE_RATES}}
    line = table2.motion_line(row)
    assert line.startswith("c on ode (cell moves): no successful episode; failed in the move:")
    assert "nan" not in line and "stalled 2.5 %" in line
    row.update(time_to_goal_s_mean=240.0, time_to_goal_s_std=3.0, decisions_mean=10.8,
               decisions_std=0.5)
    assert ("c on ode (cell moves): time to goal 240.0 ± 3.0 s, 10.8 ± 0.5 joint steps "
            "(successful episodes)") in table2.motion_line(row)
