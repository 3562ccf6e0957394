"""Atomic outputs: complete or absent, never partial; permissions as a plain open()."""

import os
import stat

import pytest

from minibots.atomic import atomic_dir, atomic_file, write_file

pytestmark = pytest.mark.unit


def listing(path):
    return sorted(p.name for p in path.iterdir())


def test_file_written_with_umask_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        write_file(tmp_path / "a.csv", "x,y\n")
    finally:
        os.umask(old)
    assert (tmp_path / "a.csv").read_text() == "x,y\n"
    assert stat.S_IMODE((tmp_path / "a.csv").stat().st_mode) == 0o644
    assert listing(tmp_path) == ["a.csv"]


def test_failed_file_write_keeps_the_old_file_and_no_temporary(tmp_path):
    write_file(tmp_path / "a.csv", "old\n")
    with pytest.raises(RuntimeError):
        with atomic_file(tmp_path / "a.csv") as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")
    assert (tmp_path / "a.csv").read_text() == "old\n"
    assert listing(tmp_path) == ["a.csv"]


def test_directory_replaced_whole_or_not_at_all(tmp_path):
    out = tmp_path / "run"
    old = os.umask(0o022)
    try:
        with atomic_dir(out) as tmp:
            (tmp / "summary.json").write_text("{}")
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o755
    assert stat.S_IMODE((out / "summary.json").stat().st_mode) == 0o644
    with pytest.raises(KeyboardInterrupt):
        with atomic_dir(out) as tmp:
            (tmp / "other.json").write_text("{}")
            raise KeyboardInterrupt
    assert listing(out) == ["summary.json"]
    with atomic_dir(out) as tmp:
        (tmp / "new.json").write_text("{}")
    assert listing(out) == ["new.json"]
    assert listing(tmp_path) == ["run"]


def test_remove_partials_clears_only_killed_writers_temporaries(tmp_path):
    from minibots.atomic import remove_partials

    (tmp_path / ".curve.csv.x1y2.partial").write_text("half")
    (tmp_path / ".run.z9.partial").mkdir()
    (tmp_path / ".run.z9.partial" / "summary.json").write_text("{")
    (tmp_path / ".keep").write_text("a user's file")
    (tmp_path / "curve.csv").write_text("whole")
    remove_partials(tmp_path)
    assert listing(tmp_path) == [".keep", "curve.csv"]
