"""Atomic outputs: a file or directory appears complete under its name, or not at all.

Each is written under a temporary name beside its destination, flushed to disk, given
the permissions a plain ``open`` would give (the umask) and renamed into place, so a
killed process leaves either the old output or the new one, never a truncated one. A
process killed mid-write can leave its hidden temporary (``.NAME.<random>.partial``);
``remove_partials`` clears them when the directory is next written.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path
from collections.abc import Iterator

from .errors import MinibotsError, OutputError


PARTIAL = ".partial"


def remove_partials(directory: Path) -> None:
    """Delete the temporaries that killed writers left directly inside ``directory``."""
    for path in Path(directory).glob(f".*{PARTIAL}*"):
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)


def check_writable(path: Path) -> None:
    """Refuse a path whose nearest existing ancestor is not a writable directory (missing
    parents are fine: writing creates them)."""
    ancestor = Path(path).resolve().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise MinibotsError(f"cannot create {path}: {ancestor} is not a directory")
    if not os.access(ancestor, os.W_OK):
        raise MinibotsError(f"cannot write {path}: {ancestor} is not writable")


def check_file_out(out: Path) -> None:
    """--out of a figure or animation: not a directory, and writable."""
    if Path(out).is_dir():
        raise MinibotsError(f"--out {out} is a directory; expected a file name")
    check_writable(out)


def check_output(path: Path, option: str, overwrite: bool) -> None:
    """A file path that can be written: not a directory, not an existing file unless
    overwrite, below a writable directory (missing parents are created when writing)."""
    path = Path(path)
    if path.is_dir():
        raise MinibotsError(f"{option} {path} is a directory; expected a file name")
    if path.exists() and not overwrite:
        raise MinibotsError(f"{option} {path} exists; pass --overwrite to replace it")
    check_writable(path)


def check_not_working_dir(path: Path) -> None:
    """Refuse to replace the working directory or one of its parents: it cannot be renamed
    away from under the running process."""
    target, cwd = Path(path).resolve(), Path.cwd().resolve()
    if target == cwd or target in cwd.parents:
        raise MinibotsError(f"{path} is the current directory or one of its parents: it "
                            f"cannot be replaced; pass another directory")


def _mode(base: int) -> int:
    """``base`` permissions minus the process umask."""
    mask = os.umask(0)
    os.umask(mask)
    return base & ~mask


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_file(path: Path, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``path`` to write; it replaces ``path`` on success."""
    path = Path(path)
    parent = path.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=PARTIAL + suffix, dir=parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        _fsync(tmp)
        os.chmod(tmp, _mode(0o666))
        os.replace(tmp, path)
        _fsync(parent)
    except OSError as exc:   # a full disk, say: name the file meant, not its temporary
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_file(path: Path, data: str | bytes) -> None:
    """Write text or bytes to ``path`` atomically."""
    with atomic_file(path) as tmp:
        tmp.write_bytes(data.encode() if isinstance(data, str) else data)


@contextlib.contextmanager
def atomic_dir(out: Path, replace: bool = True) -> Iterator[Path]:
    """Yield a temporary directory beside ``out`` to fill; it replaces ``out`` on success.

    An existing ``out`` is moved aside first and deleted only after the new one is in place.
    Without ``replace`` an ``out`` that another process made meanwhile is refused (the
    rename cannot replace a directory that holds files).
    """
    out = Path(out)
    parent = out.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=PARTIAL, dir=parent))
    try:
        yield tmp
        for path in tmp.rglob("*"):
            if path.is_file():
                os.chmod(path, _mode(0o666))
                _fsync(path)
        os.chmod(tmp, _mode(0o777))
        old = None
        if replace and out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", suffix=PARTIAL, dir=parent))
            out.rename(old / out.name)
        try:
            tmp.rename(out)
        except OSError:
            if replace or not out.is_dir():
                raise
            raise MinibotsError(f"{out} was created by another process meanwhile: pass "
                                f"another directory, or --overwrite once it is done") from None
        _fsync(parent)
        if old is not None:
            shutil.rmtree(old)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise OutputError(f"cannot write {out}: {exc.strerror or exc}") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
