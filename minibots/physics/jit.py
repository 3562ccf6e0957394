"""The numba decorator of the physics kernels, with a disk cache keyed by their sources.

Numba's disk cache checks only the decorated function's own file before it reuses a
compiled kernel, so an edit to a callee in another file (the xoshiro256** helpers of
``minibots/kernels/rng.py`` inlined here, or the buffer indices of ``layout.py`` folded in
as constants) would otherwise run stale code. ``minibots.kernels`` solves this for its own
kernels with a cache folder named after a hash of its sources; the physics kernels get a
folder of their own, named after a hash of every file their compiled code depends on, and
``physics_jit`` points numba at it while it decorates a function (numba fixes a function's
cache folder when the decorator runs).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

_HERE = Path(__file__).resolve().parent
_KERNELS = _HERE.parent / "kernels"

# Every source the compiled physics kernels depend on: this package's numba files and the
# modules of minibots.kernels that dynamics.py imports (numba flags, inlined rng helpers).
KERNEL_SOURCES = tuple(_HERE / name for name in ("jit.py", "layout.py", "dynamics.py")) + tuple(
    _KERNELS / name for name in ("__init__.py", "options.py", "rng.py"))


def source_key(paths=KERNEL_SOURCES) -> str:
    """A short hash of the files' names and bytes."""
    digest = hashlib.sha256()
    for path in paths:
        digest.update(Path(path).name.encode())
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()[:12]


_BASE = Path(os.environ.get("NUMBA_CACHE_DIR") or _HERE / "__pycache__")
CACHE_DIR = _BASE / f"physics-{source_key()}"


def physics_jit(**options):
    """``numba.njit(**options)`` with the disk cache (when options ask for one) in CACHE_DIR."""
    def decorate(fn):
        saved = numba.config.CACHE_DIR
        numba.config.CACHE_DIR = str(CACHE_DIR)
        try:
            return numba.njit(**options)(fn)
        finally:
            numba.config.CACHE_DIR = saved
    return decorate
