"""Ctrl-C during training: a clean stop, partial tables marked interrupted, exit 130."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

MINIBOTS = str(Path(sys.executable).parent / "minibots")


def test_sigint_stops_training_cleanly(tmp_path):
    out = tmp_path / "run"
    base = [MINIBOTS, "train", "--config", "configs/scenario_f.yaml", "--quiet"]
    root = Path(__file__).resolve().parents[1]
    # Warm the kernel cache first so the signal lands during training, not compilation.
    subprocess.run(base + ["--out", str(tmp_path / "warm"), "--set", "train.runs=1",
                           "--set", "train.episodes=10", "--set", "eval.episodes=1",
                           "--set", "eval.curve_points=0"],
                   cwd=root, check=True, capture_output=True)
    cmd = base + ["--out", str(out), "--set", "train.runs=2",
                  "--set", "train.episodes=50000000"]
    proc = subprocess.Popen(cmd, cwd=root, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    time.sleep(6)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted" in stderr
    doc = json.loads((out / "summary.json").read_text())
    assert doc["status"] == "interrupted"
    assert 0 < doc["episodes_done"] < 50_000_000
    assert (out / "tables.npz").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp dir left
