"""Crash-safe training: checkpoints on Ctrl-C / SIGTERM and on a timer, `--resume`, and
kill -9 at random moments: the resumed tables equal an uninterrupted run's, bit for bit,
and no truncated or temporary file is ever left behind."""

import json
import os
import random
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import minibots_exe, run_cli

pytestmark = pytest.mark.cli

ROOT = Path(__file__).resolve().parents[1]
# Scenario a, 2 runs: about 3 s of training on 2 threads once compiled (2026-12-24), so
# that a signal sent after the first checkpoint (0.2 s in) always finds it training.
EPISODES = 1_500_000
BUDGET = ["--set", "train.runs=2", "--set", f"train.episodes={EPISODES}", "--set",
          "train.epsilon.every=150", "--set", "eval.episodes=50", "--set",
          "eval.curve_points=4"]


def train_cmd(out, *extra):
    return [minibots_exe(), "train", "--config", "configs/scenario_a.yaml", "--out", str(out),
            "--quiet", *BUDGET, *extra]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run (also warms the kernel cache before any signal is sent)."""
    out = tmp_path_factory.mktemp("reference") / "run"
    subprocess.run(train_cmd(out), cwd=ROOT, check=True, capture_output=True, timeout=300)
    return out


def tables(run):
    with np.load(run / "tables.npz") as data:
        return {k: data[k] for k in data.files}


def assert_same_results(run, reference):
    mine, ref = tables(run), tables(reference)
    assert mine.keys() == ref.keys()
    for key in ref:
        assert np.array_equal(mine[key], ref[key])
    assert (run / "curve.csv").read_text() == (reference / "curve.csv").read_text()
    got, want = (json.loads((d / "summary.json").read_text()) for d in (run, reference))
    assert got["status"] == "complete" and got["runs"] == want["runs"]
    assert not (run / "checkpoint.npz").exists()


def no_leftovers(directory):
    return [p for p in Path(directory).rglob(".*")]


def only_partials(directory):
    """Hidden files a kill may leave are the writers' temporaries, never a real name."""
    return all(p.name.endswith(".partial") for p in no_leftovers(directory))


def wait_for(path, timeout=120, newer_than=None):
    """Until ``path`` exists (and, given a modification time, was written after it)."""
    def ready():
        return path.exists() and (newer_than is None or path.stat().st_mtime_ns > newer_than)
    deadline = time.time() + timeout
    while not ready() and time.time() < deadline:
        time.sleep(0.01)
    assert ready(), f"{path} never appeared"


def start_mid_training(out, *extra):
    """Start a training that checkpoints every 0.2 s and return once its first checkpoint
    is written: the training is then under way, with most of its episodes to go, so a
    signal sent now stops it midway whatever the machine's speed."""
    proc = subprocess.Popen(train_cmd(out, "--set", "train.checkpoint_every_s=0.2", *extra),
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    wait_for(out / "checkpoint.npz")
    return proc


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_checkpoints_and_resume_completes(tmp_path, reference, sig):
    out = tmp_path / "run"
    proc = start_mid_training(out)
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert f"minibots train --resume {out}" in stderr
    doc = json.loads((out / "summary.json").read_text())
    assert doc["status"] == "interrupted"
    assert 0 < doc["episodes_done"] < EPISODES
    assert (out / "checkpoint.npz").exists() and not (out / "tables.npz").exists()
    assert not no_leftovers(tmp_path)
    result = run_cli("train", "--resume", out, "--quiet", cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert_same_results(out, reference)


def test_kill_at_random_moments_then_resume(tmp_path, reference):
    """kill -9 three times, each at a random moment up to 0.3 s after the process wrote a
    checkpoint of its own (one every 0.2 s), so always mid-training and sometimes in the
    middle of writing the next; resuming each time."""
    out = tmp_path / "run"
    rng = random.Random(7)
    cmd = train_cmd(out, "--set", "train.checkpoint_every_s=0.2")
    stopped_midway = 0
    for _ in range(3):
        before = (out / "checkpoint.npz").stat().st_mtime_ns if (
            out / "checkpoint.npz").exists() else None
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        wait_for(out / "checkpoint.npz", newer_than=before)
        time.sleep(rng.uniform(0.0, 0.3))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        for path in out.iterdir():   # every file present is whole
            if path.suffix == ".npz":
                with np.load(path) as data:
                    [data[k] for k in data.files]
            elif path.suffix == ".json":
                json.loads(path.read_text())
        assert only_partials(tmp_path)
        stopped_midway += json.loads((out / "summary.json").read_text())["status"] != "complete"
        cmd = [minibots_exe(), "train", "--resume", str(out), "--quiet"]
    result = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert stopped_midway == 3
    assert_same_results(out, reference)
    assert not no_leftovers(out)    # the resume cleared any killed writer's temporary


def test_resume_with_one_thread_matches(tmp_path, reference):
    out = tmp_path / "run"
    proc = start_mid_training(out, "--threads", "2")
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=60) == 130
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    result = run_cli("train", "--resume", out, "--quiet", cwd=ROOT, env=env)
    assert result.returncode == 0, result.stderr
    assert json.loads((out / "summary.json").read_text())["numba_threads"] == 1
    assert_same_results(out, reference)


def test_resume_refusals(tmp_path, reference):
    done = run_cli("train", "--resume", reference, "--quiet", cwd=ROOT)
    assert done.returncode == 2 and "already complete" in done.stderr
    mixed = run_cli("train", "--resume", reference, "--config", "configs/scenario_a.yaml",
                    cwd=ROOT)
    assert mixed.returncode == 2 and "drop --config" in mixed.stderr
    missing = run_cli("train", "--resume", tmp_path / "nowhere", cwd=ROOT)
    assert missing.returncode == 2 and "not a run directory" in missing.stderr
    neither = run_cli("train", "--quiet", cwd=ROOT)
    assert neither.returncode == 2 and "--config FILE and --out DIR" in neither.stderr
    # A checkpoint from other kernels (or another version) is refused before training.
    out = tmp_path / "old"
    proc = start_mid_training(out)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=60) == 130
    with np.load(out / "checkpoint.npz") as data:
        saved = {k: data[k] for k in data.files}
    np.savez(out / "checkpoint.npz", **{**saved, "kernels": "0123456789ab"})
    stale = run_cli("train", "--resume", out, cwd=ROOT)
    assert stale.returncode == 2 and "other kernels" in stale.stderr
    doc = json.loads((out / "summary.json").read_text())
    (out / "summary.json").write_text(json.dumps({**doc, "format_version": 99}))
    future = run_cli("train", "--resume", out, cwd=ROOT)
    assert future.returncode == 2 and "format_version 99, expected 1" in future.stderr


def test_full_disk_is_refused_before_training(tmp_path, monkeypatch):
    import shutil

    from minibots import rundir
    from minibots.config import from_dict
    from minibots.errors import MinibotsError
    from minibots.training import start_state

    state = start_state(from_dict({"scenario": "f", "train": {"runs": 20}}))
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(rundir.shutil, "disk_usage",
                        lambda path: usage._replace(free=100 * 2**20))
    with pytest.raises(MinibotsError, match=r"has 100 MB free; this training needs about 170 MB"):
        rundir.start_run(tmp_path / "run", state)
    assert not (tmp_path / "run").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into read-only directories")
def test_read_only_location_is_refused_before_training(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        result = run_cli("train", "--config", "configs/scenario_a.yaml", "--out",
                         locked / "run", *BUDGET, cwd=ROOT)
    finally:
        locked.chmod(0o755)
    assert result.returncode == 2 and "cannot write" in result.stderr
    assert not list(locked.iterdir())
