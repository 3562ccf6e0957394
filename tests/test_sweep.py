"""minibots sweep: cells, profiles, resume after a kill, failing cells, and a real Dask
cluster on loopback giving the same sweep.csv as local processes."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import invoke_cli, minibots_exe, run_cli
from minibots.errors import MinibotsError
from minibots.sweep import cell_id, load_sweep

pytestmark = pytest.mark.cli

ROOT = Path(__file__).resolve().parents[1]
TINY = {"train.runs": 2, "train.episodes": 300, "train.epsilon.every": 1,
        "eval.episodes": 20, "eval.curve_points": 2}


def write_sweep(path: Path, **data) -> Path:
    data.setdefault("base", str(ROOT / "configs" / "scenario_a.yaml"))
    data.setdefault("set", TINY)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def rows(out: Path) -> list[dict]:
    with open(out / "sweep.csv") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.fast
def test_cells_are_the_product_of_cells_and_grid(tmp_path):
    sweep = load_sweep(write_sweep(tmp_path / "s.yaml", cells=[{"algorithm": "double"},
                                                                {"algorithm": "single"}],
                                   grid={"reward.k": [0.5, 1], "reward.c": [2]}))
    assert [c.id for c in sweep.cells] == [
        "algorithm=double,reward.k=0.5,reward.c=2", "algorithm=double,reward.k=1,reward.c=2",
        "algorithm=single,reward.k=0.5,reward.c=2", "algorithm=single,reward.k=1,reward.c=2"]
    assert sweep.swept == ["algorithm", "reward.k", "reward.c"]
    last = sweep.cells[-1].config
    assert (last.algorithm, last.reward.k, last.reward.c, last.train.runs) == ("single", 1, 2, 2)


@pytest.mark.fast
def test_profiles_and_their_when_rules(tmp_path):
    path = write_sweep(tmp_path / "s.yaml", set={}, cells=[{"algorithm": "double"},
                                                           {"algorithm": "single"}],
                       grid={"scenario": ["a", "f"]},
                       profiles={"quick": {"set": {"train.episodes": 2000}},
                                 "paper": {"set": {"train.episodes": 25_000_000,
                                                   "train.epsilon.every": 2500},
                                           "when": [{"match": {"algorithm": "single"},
                                                     "set": {"train.episodes": 5_000_000,
                                                             "train.epsilon.every": 500}}]}})
    quick = load_sweep(path)
    assert quick.profile == "quick"
    assert {c.config.train.episodes for c in quick.cells} == {2000}
    paper = load_sweep(path, "paper")
    budgets = {c.id: (c.config.train.episodes, c.config.train.epsilon.every) for c in paper.cells}
    assert budgets == {"algorithm=double,scenario=a": (25_000_000, 2500),
                       "algorithm=double,scenario=f": (25_000_000, 2500),
                       "algorithm=single,scenario=a": (5_000_000, 500),
                       "algorithm=single,scenario=f": (5_000_000, 500)}
    with pytest.raises(MinibotsError, match="--profile huge"):
        load_sweep(path, "huge")


@pytest.mark.fast
def test_command_line_overrides_every_cell_but_not_its_own_keys(tmp_path):
    path = write_sweep(tmp_path / "s.yaml", grid={"train.runs": [1, 3]},
                       profiles={"quick": {"set": {"train.episodes": 500}}})
    sweep = load_sweep(path, None, ["train.episodes=700", "train.runs=5", "reward.k=2"])
    assert [(c.config.train.episodes, c.config.train.runs, c.config.reward.k)
            for c in sweep.cells] == [(700, 1, 2.0), (700, 3, 2.0)]


@pytest.mark.fast
@pytest.mark.parametrize("data, message", [
    ({"grid": {"reward.k": [1]}, "bogus": 1}, "unknown key 'bogus'"),
    ({"grid": {"reward.k": 1}}, "grid.reward.k = 1: expected a non-empty list"),
    ({"base": "missing.yaml", "grid": {"reward.k": [1]}}, "cannot read config file"),
    ({}, "defines no cells"),
])
def test_bad_sweep_files_exit_2(tmp_path, data, message):
    path = write_sweep(tmp_path / "s.yaml", **data)
    result = invoke_cli("sweep", "--config", path, "--out", tmp_path / "out")
    assert result.exit_code == 2, result.output
    assert message in result.stderr and "Traceback" not in result.output
    assert not (tmp_path / "out").exists()


def test_local_sweep_resume_and_rows_equal_evaluate(tmp_path):
    path = write_sweep(tmp_path / "s.yaml", grid={"reward.k": [0.5, 1], "reward.c": [2]})
    out = tmp_path / "out"
    first = invoke_cli("sweep", "--config", path, "--out", out, "--workers", "2", "--quiet")
    assert first.exit_code == 0, first.output
    assert "4 runs trained; 2 cells completed now, 0 were complete, 0 failed" in first.stdout
    table = rows(out)
    assert [r["cell"] for r in table] == ["reward.k=0.5,reward.c=2", "reward.k=1,reward.c=2"]
    assert [(r["reward.k"], r["k"], r["c"]) for r in table] == [("0.5", "0.5", "2.0"),
                                                                 ("1", "1.0", "2.0")]
    # The row is what `minibots evaluate` says about the cell's run directory.
    cell = out / "cells" / table[0]["cell"] / "run"
    evaluated = invoke_cli("evaluate", "--run", cell, "--episodes", "20", "--record", "0",
                           "--out", tmp_path / "t2.csv")
    assert evaluated.exit_code == 0, evaluated.output
    with open(tmp_path / "t2.csv") as fh:
        again = next(csv.DictReader(fh))
    for key in ("success_rate_mean", "no_failure_rate_mean", "zone_rate_mean", "runs"):
        assert again[key] == table[0][key]
    before = (out / "sweep.csv").read_text()
    second = invoke_cli("sweep", "--config", path, "--out", out, "--quiet")
    assert "0 runs trained; 0 cells completed now, 2 were complete" in second.stdout
    assert (out / "sweep.csv").read_text() == before


def test_the_progress_counts_runs_and_the_share_of_the_cost_done(tmp_path):
    from minibots.sweep_runs import run_sweep

    path = write_sweep(tmp_path / "s.yaml", grid={"train.episodes": [300, 900]})
    calls = []
    run_sweep(load_sweep(path, None, []), tmp_path / "out",
              progress=lambda *args: calls.append(args))
    assert calls[0] == ("", 0, 4, 0.0)
    # a run costs episodes x robots: a 900-episode run is 3/8 of the sweep, a 300 one 1/8
    steps = [(cell, done - was[1], share - was[3]) for was, (cell, done, _, share)
             in zip(calls, calls[1:])]
    assert sorted((cell, runs, round(share, 12)) for cell, runs, share in steps) == [
        ("train.episodes=300", 1, 0.125)] * 2 + [("train.episodes=900", 1, 0.375)] * 2
    assert calls[-1][1:] == (4, 4, 1.0)


def test_a_cell_failing_while_it_runs_is_reported_and_the_others_finish(tmp_path,
                                                                       monkeypatch):
    """A task that fails (its worker lost, say) gets error.txt; the other cells finish."""
    from typer.testing import CliRunner

    from minibots import sweep_runs as sw
    from minibots.cli import app

    def local(tasks, workers):   # in this process: cell reward.k=5 loses its worker
        for cell, data, runs in tasks:
            yield (sw.RunsResult(cell.id, runs, error="worker lost")
                   if cell.keys["reward.k"] == 5 else sw.run_task(cell.id, data, runs))

    monkeypatch.setattr(sw, "_local", local)
    path = write_sweep(tmp_path / "s.yaml", grid={"reward.k": [1, 5]})
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["sweep", "--config", str(path), "--out", str(out),
                                      "--quiet"])
    assert result.exit_code == 1, result.output
    assert "2 runs trained; 1 cells completed now, 0 were complete, 1 failed" in result.stdout
    assert "failed: cell reward.k=5: worker lost" in result.stderr
    assert [r["cell"] for r in rows(out)] == ["reward.k=1"]
    assert (out / "cells" / "reward.k=5" / "error.txt").read_text() == "worker lost\n"


def test_changed_sweep_refuses_the_old_directory(tmp_path):
    path = write_sweep(tmp_path / "s.yaml", grid={"reward.k": [1]})
    out = tmp_path / "out"
    assert invoke_cli("sweep", "--config", path, "--out", out, "--quiet").exit_code == 0
    write_sweep(path, grid={"reward.k": [1]}, set={**TINY, "train.episodes": 400})
    result = invoke_cli("sweep", "--config", path, "--out", out, "--quiet")
    assert result.exit_code == 2 and "pass a new --out" in result.stderr


def _kill_mid_sweep(cmd, out, runs_at_least):
    """Start a sweep, kill -9 it (and its workers) once ``runs_at_least`` runs are done;
    returns the runs done then."""
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 180
    while time.time() < deadline and len(finished_runs(out)) < runs_at_least:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)     # the sweep and its worker processes
    proc.wait()
    return finished_runs(out)


def finished_runs(out):
    return sorted(str(p.relative_to(out)) for p in out.glob("cells/*/runs/run-*.json"))


def _resumes_with_only_the_missing_runs(tmp_path, extra_args):
    """kill -9 a sweep while its runs train; the same command trains only the runs that
    had not finished, and gives the CSV of an uninterrupted sweep."""
    grid = {"reward.c": [0.25, 0.5, 1]}
    slow = {**TINY, "train.runs": 3, "train.episodes": 4000}
    path = write_sweep(tmp_path / "s.yaml", grid=grid, set=slow)
    out = tmp_path / "out"
    cmd = [minibots_exe(), "sweep", "--config", str(path), "--out", str(out), "--quiet",
           *extra_args]
    before = _kill_mid_sweep(cmd, out, 2)
    assert 2 <= len(before) < 9
    stamps = {run: (out / run).stat().st_mtime_ns for run in before}
    finish = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert finish.returncode == 0, finish.stderr
    assert f"{9 - len(before)} runs trained" in finish.stdout
    assert {run: (out / run).stat().st_mtime_ns for run in before} == stamps   # not redone
    assert len(finished_runs(out)) == 9
    assert sorted(r["cell"] for r in rows(out)) == sorted(cell_id({"reward.c": c})
                                                          for c in grid["reward.c"])
    assert not [p for p in out.rglob(".*")]   # no temporary leftovers
    reference = tmp_path / "reference"
    assert invoke_cli("sweep", "--config", path, "--out", reference, "--quiet").exit_code == 0
    assert (out / "sweep.csv").read_text() == (reference / "sweep.csv").read_text()


def test_killed_local_sweep_trains_only_the_missing_runs(tmp_path):
    _resumes_with_only_the_missing_runs(tmp_path, ["--workers", "1"])


@pytest.mark.fast
def test_runs_grouped_differently_give_identical_results(tmp_path):
    """Runs 0-2 trained together, alone, or as 0 and 1-2: the same tables, test rows and
    learning-curve rows, run by run."""
    from minibots.config import from_dict, to_dict
    from minibots.training import train

    config = load_sweep(write_sweep(tmp_path / "s.yaml", grid={"reward.k": [1]})).cells[0].config
    config = from_dict({**to_dict(config), "train": {**to_dict(config)["train"], "runs": 3}})
    together = train(config)
    for groups in ([[0], [1], [2]], [[0], [1, 2]]):
        parts = [train(config, runs=g) for g in groups]
        for part in parts:
            for k, run in enumerate(part.runs):
                assert np.array_equal(part.q[k], together.q[run])
                assert part.test[k] == together.test[run]
                assert ([row for row in part.curve if row["run"] == run]
                        == [row for row in together.curve if row["run"] == run])


@pytest.fixture
def dask_cluster(tmp_path):
    """A real Dask scheduler and two single-threaded worker processes on loopback."""
    pytest.importorskip("distributed")
    bin_dir = Path(sys.executable).parent
    scheduler_file = tmp_path / "scheduler.json"
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    procs = [subprocess.Popen([str(bin_dir / "dask"), "scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--no-dashboard", "--scheduler-file",
                               str(scheduler_file)], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)]
    try:
        deadline = time.time() + 60
        while not scheduler_file.exists() and time.time() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        procs.append(subprocess.Popen([str(bin_dir / "dask"), "worker", address, "--nworkers",
                                       "2", "--nthreads", "1", "--no-dashboard", "--host",
                                       "127.0.0.1"], env=env, cwd=tmp_path,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True))
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for proc in reversed(procs):
            os.killpg(proc.pid, signal.SIGTERM)
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)


def test_dask_cluster_gives_the_local_sweep_csv(tmp_path, dask_cluster):
    path = write_sweep(tmp_path / "s.yaml", cells=[{"algorithm": "double"},
                                                    {"algorithm": "single"}],
                       grid={"reward.k": [0.5, 5]})
    local, remote = tmp_path / "local", tmp_path / "remote"
    assert invoke_cli("sweep", "--config", path, "--out", local, "--quiet").exit_code == 0
    result = run_cli(*["sweep", "--config", str(path), "--out", str(remote), "--scheduler",
                      dask_cluster, "--quiet"])
    assert result.returncode == 0, result.stderr
    assert "8 runs trained; 4 cells completed now" in result.stdout
    assert (local / "sweep.csv").read_text() == (remote / "sweep.csv").read_text()
    assert len(rows(remote)) == 4


def test_killed_dask_sweep_trains_only_the_missing_runs(tmp_path, dask_cluster):
    _resumes_with_only_the_missing_runs(tmp_path, ["--scheduler", dask_cluster])


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    pytest.importorskip("distributed")
    path = write_sweep(tmp_path / "s.yaml", grid={"reward.k": [1]})
    result = run_cli(*["sweep", "--config", str(path), "--out", str(tmp_path / "out"),
                      "--scheduler", "tcp://127.0.0.1:9", "--quiet"])
    assert result.returncode == 2 and "cannot connect" in result.stderr


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_killing_the_sweep_alone_kills_its_workers(tmp_path):
    path = write_sweep(tmp_path / "s.yaml", grid={"reward.c": [0.5, 1]},
                       set={**TINY, "train.episodes": 10_000_000})
    proc = subprocess.Popen([minibots_exe(), "sweep", "--config", str(path), "--out",
                             str(tmp_path / "out"), "--workers", "2", "--quiet"], cwd=ROOT)
    deadline = time.time() + 60
    workers = []
    while time.time() < deadline and len(workers) < 2:
        time.sleep(0.2)
        workers = [p for p in Path("/proc").glob("[0-9]*")
                   if _parent(p) == proc.pid and b"spawn_main" in _cmdline(p)]
    assert len(workers) == 2, "the sweep's workers never started"
    proc.kill()
    proc.wait()
    deadline = time.time() + 10    # the kernel delivers the death signal at once; a
    while time.time() < deadline and [p for p in workers if p.exists() and _state(p) != "Z"]:
        time.sleep(0.1)            # loaded machine may take a moment to reap
    assert not [p for p in workers if p.exists() and _state(p) != "Z"]


def _parent(proc_dir: Path) -> int:
    try:
        return int((proc_dir / "stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return -1


def _state(proc_dir: Path) -> str:
    try:
        return (proc_dir / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return "gone"


def _cmdline(proc_dir: Path) -> bytes:
    try:
        return (proc_dir / "cmdline").read_bytes()
    except OSError:
        return b""


@pytest.mark.parametrize("tables", ["--no-tables", "--tables"])
def test_compact_results_alone_give_evaluate_and_the_figures(tmp_path, tables):
    """A sweep without tables (--no-tables), or whose cell tables are not committed (here:
    deleted): every cell's run directory is assembled from compact results; evaluate
    reports their final test (the sweep's row), refuses another test in one line, and the
    figures are drawn from them."""
    path = write_sweep(tmp_path / "s.yaml", grid={"reward.k": [1]})
    out = tmp_path / "out"
    assert invoke_cli("sweep", "--config", path, "--out", out, "--quiet",
                      tables).exit_code == 0
    cell = out / "cells" / "reward.k=1" / "run"
    assert (cell / "tables.npz").exists() == (tables == "--tables")
    (cell / "tables.npz").unlink(missing_ok=True)   # as in a clone of the committed results
    assert not (cell / "tables.npz").exists() and not list(out.rglob("*.tables.npy"))
    runs = sorted(p.name for p in (cell.parent / "runs").iterdir())
    assert runs == ["run-000.json", "run-000.npz", "run-001.json", "run-001.npz"]
    assert max((cell.parent / "runs" / r).stat().st_size for r in runs) < 100_000
    table = tmp_path / "t2.csv"
    again = invoke_cli("evaluate", "--run", cell, "--episodes", "20", "--out", table)
    assert again.exit_code == 0, again.output
    with open(table) as fh:
        row = next(csv.DictReader(fh))
    for key in ("success_rate_mean", "no_failure_rate_mean", "path_steps_mean", "runs"):
        assert row[key] == rows(out)[0][key]
    other = invoke_cli("evaluate", "--run", cell, "--episodes", "30", "--out",
                       tmp_path / "t3.csv")
    assert other.exit_code == 2 and "compact results without Q tables" in other.stderr
    assert other.stderr.count("\n") == 1 and not (tmp_path / "t3.csv").exists()
    for figure in (["curves", str(cell)], ["trajectories", str(cell)],
                   ["neighbours", str(cell)]):
        done = invoke_cli("plot", *figure, "--out", tmp_path / f"{figure[0]}.png")
        assert done.exit_code == 0, done.output
        assert (tmp_path / f"{figure[0]}.png").stat().st_size > 10_000
