"""Numba kernels: arrays and scalars in, arrays out; no Python objects in hot loops.

Compiled kernels are cached on disk in a folder keyed by a hash of the sources they are
compiled from: this package and every other numba source of minibots (the recorder and
motion kernels, which inline these and share the folder, and the physics kernels, cached
apart by ``physics.jit``), so the key that stamps checkpoints covers every kernel a
training runs.
Numba checks only the caller's own file when it reuses a cached kernel, so a change to a
callee module (grid.py under learning.py, motion/kernels.py under motion/surrogate.py)
would otherwise run stale code.
"""

import hashlib
import os
from pathlib import Path

import numba

_HERE = Path(__file__).resolve().parent


# The numba sources outside this package (tests/test_cache_key.py checks the list): the
# rules' constants the kernels fold in, the recorder's and the motion models' kernels
# with the move calibration's layout they fold in (cached in this folder) and the physics
# kernels with what they fold in (cached apart, physics.jit).
_OTHER_SOURCES = ("rules.py", "trajectories.py", "motion/kernels.py", "motion/surrogate.py",
                  "motion/cells.py", "motion/move_surrogate.py", "motion/move_calibration.py",
                  "physics/jit.py", "physics/layout.py", "physics/dynamics.py")


def _source_key() -> str:
    digest = hashlib.sha256()
    paths = [f"kernels/{p.name}" for p in sorted(_HERE.glob("*.py"))] + list(_OTHER_SOURCES)
    for name in paths:
        digest.update(name.encode())
        digest.update((_HERE.parent / name).read_bytes())
    return digest.hexdigest()[:12]


SOURCE_KEY = _source_key()   # also stamps checkpoints: resuming needs the same kernels
_BASE = Path(os.environ.get("NUMBA_CACHE_DIR") or _HERE / "__pycache__")
CACHE_DIR = _BASE / f"minibots-{SOURCE_KEY}"
numba.config.CACHE_DIR = str(CACHE_DIR)
