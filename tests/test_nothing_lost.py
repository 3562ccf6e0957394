"""Nothing lost, round two (issue 32): one writer per directory, a stop during the final
test keeps the training, errors found after the start are one line that says what was
kept, --overwrite trusts only minibots' markers, and no output is replaced silently."""

from __future__ import annotations

import pytest

from conftest import CONFIGS, invoke_cli
from test_user_safety import assert_refused

pytestmark = pytest.mark.cli


# ------------------------------------------------------------------ 3: one line each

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


# ------------------------------------------------------------------ 5: calibrate --out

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
