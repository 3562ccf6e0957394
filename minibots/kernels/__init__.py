"""Numba kernels: arrays and scalars in, arrays out; no Python objects in hot loops.

Compiled kernels are cached on disk in a folder keyed by a hash of the sources they are
compiled from: this package and ``minibots.motion`` (whose kernels inline these and share
the folder), plus ``minibots.physics`` (the ``ode`` model's kernels, cached apart by
``physics.jit``), so the key that stamps checkpoints covers every kernel a training runs.
Numba checks only the caller's own file when it reuses a cached kernel, so a change to a
callee module (grid.py under learning.py, motion/kernels.py under motion/surrogate.py)
would otherwise run stale code.
"""

import hashlib
import os
from pathlib import Path

import numba

_HERE = Path(__file__).resolve().parent


def _source_key() -> str:
    digest = hashlib.sha256()
    for package in ("kernels", "motion", "physics"):
        for path in sorted((_HERE.parent / package).glob("*.py")):
            digest.update(f"{package}/{path.name}".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


SOURCE_KEY = _source_key()   # also stamps checkpoints: resuming needs the same kernels
_BASE = Path(os.environ.get("NUMBA_CACHE_DIR") or _HERE / "__pycache__")
CACHE_DIR = _BASE / f"minibots-{SOURCE_KEY}"
numba.config.CACHE_DIR = str(CACHE_DIR)
