"""Numba kernels: arrays and scalars in, arrays out; no Python objects in hot loops.

Compiled kernels are cached on disk in a folder keyed by a hash of this package's
sources. Numba checks only the caller's own file when it reuses a cached kernel, so a
change to a callee module (grid.py under learning.py, say) would otherwise run stale code.
"""

import hashlib
import os
from pathlib import Path

import numba

_HERE = Path(__file__).resolve().parent


def _source_key() -> str:
    digest = hashlib.sha256()
    for path in sorted(_HERE.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


SOURCE_KEY = _source_key()   # also stamps checkpoints: resuming needs the same kernels
_BASE = Path(os.environ.get("NUMBA_CACHE_DIR") or _HERE / "__pycache__")
CACHE_DIR = _BASE / f"minibots-{SOURCE_KEY}"
numba.config.CACHE_DIR = str(CACHE_DIR)
