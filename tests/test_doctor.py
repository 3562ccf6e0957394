"""minibots doctor: versions, threading, and the kernel cache's state."""

import os

import pytest

from conftest import invoke_cli, run_cli

pytestmark = pytest.mark.cli


def test_doctor_warm_reports_layer_and_cache():
    result = invoke_cli("doctor", "--warm")
    assert result.exit_code == 0, result.output
    out = result.stdout
    assert out.startswith("minibots ")
    assert "numba 0." in out and "NUMBA_NUM_THREADS=" in out
    assert "threading layer " in out
    assert "(warm)" in out


def test_doctor_on_a_cold_cache(tmp_path):
    # A real process: numba reads NUMBA_CACHE_DIR when it is first imported.
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    proc = run_cli("doctor", env=env)
    assert proc.returncode == 0, proc.stderr
    assert f"kernel cache: {tmp_path}/minibots-" in proc.stdout
    assert "cold: the first training compiles the kernels" in proc.stdout
    assert not list(tmp_path.rglob("*.nbi"))   # reporting compiled nothing
