"""One writer per output directory: an exclusive lock on DIR/writer.lock, held by the
minibots process that writes DIR for as long as it writes.

The lock is an ``flock`` (released by the kernel when its holder dies, even by kill -9);
the file holds the holder's PID and command, so that a refused writer can name it. The
holder deletes the file when it is done.
"""

from __future__ import annotations

import fcntl
import os
import shlex
import sys
from pathlib import Path

from .errors import MinibotsError

LOCK_FILE = "writer.lock"


class DirLock:
    """A held lock on a directory; ``directory`` follows the directory if it is renamed."""

    def __init__(self, directory: Path, fd: int):
        self.directory, self.fd = Path(directory), fd

    def _ours(self) -> bool:
        """Whether DIR/writer.lock is still the file this lock holds."""
        try:
            return os.stat(self.directory / LOCK_FILE).st_ino == os.fstat(self.fd).st_ino
        except OSError:
            return False

    def release(self) -> None:
        """Delete the lock file (if it is still this one) and release the lock."""
        if self.fd < 0:
            return
        if self._ours():
            (self.directory / LOCK_FILE).unlink(missing_ok=True)
        os.close(self.fd)
        self.fd = -1


def _holder(fd: int) -> str:
    """'process PID (COMMAND)' from a lock file, as its holder wrote it."""
    text = os.pread(fd, 4096, 0).decode(errors="replace").strip()
    pid, _, command = text.partition(" ")
    return f"process {pid} ({command})" if pid.isdigit() else "another process"


def acquire(directory: Path) -> DirLock:
    """Lock ``directory`` (which exists) for this process, or a MinibotsError naming the
    process that holds it."""
    directory = Path(directory)
    path = directory / LOCK_FILE
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise MinibotsError(f"cannot write {path}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise MinibotsError(f"{directory} is being written by {holder}: wait for it to "
                                f"finish or stop it, then try again") from None
        lock = DirLock(directory, fd)
        if lock._ours():   # not a file its last holder deleted after we opened it
            break
        os.close(fd)
    command = shlex.join(["minibots", *sys.argv[1:]])
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()} {command}\n".encode(), 0)
    return lock
