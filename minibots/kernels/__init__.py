"""Numba kernels, all of them: arrays and scalars in, arrays out; no Python objects in hot
loops.

    options.py, rng.py, intrinsics.py   numba flags, the generator, LLVM intrinsics
    grid.py, learning.py, game.py       the grid MDP, Q-learning over runs, one game
    recorder.py                         greedy test episodes recorded for the figures
    physics/                            the robot's integration (physics.md 2-7)
    motion/                             the rules on continuous poses: held decisions,
                                        cell moves, the two surrogates

Compiled kernels are cached on disk in a folder keyed by a hash of the sources they are
compiled from: every file of this package and the numba-free modules of constants they fold
in (FOLDED_CONSTANTS). Numba checks only the caller's own file when it reuses a cached
kernel, so a change to a callee module would otherwise run stale code. The same key stamps
checkpoints: resuming needs the same kernels.
"""

import hashlib
import os
from pathlib import Path

import numba

_HERE = Path(__file__).resolve().parent
_PACKAGE = _HERE.parent

# Numba-free modules whose constants the kernels fold in (tests/test_cache_key.py checks
# that the kernels import nothing else from outside this package).
FOLDED_CONSTANTS = ("rules.py", "layout.py", "move_situations.py")


def _source_key() -> str:
    digest = hashlib.sha256()
    paths = sorted(_HERE.rglob("*.py")) + [_PACKAGE / name for name in FOLDED_CONSTANTS]
    for path in paths:
        digest.update(path.relative_to(_PACKAGE).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


SOURCE_KEY = _source_key()
_BASE = Path(os.environ.get("NUMBA_CACHE_DIR") or _HERE / "__pycache__")
CACHE_DIR = _BASE / f"minibots-{SOURCE_KEY}"
numba.config.CACHE_DIR = str(CACHE_DIR)
