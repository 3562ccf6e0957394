"""xoshiro256** generator kept in a uint64[4] array per run.

Numba's built-in ``np.random`` is one stream per thread, so results would depend on
scheduling; every run instead owns its own state array, advanced only by its own kernel.
"""

import numpy as np
from numba import njit

from .options import INLINE_JIT

_U53 = np.float64(1.0 / 9007199254740992.0)  # 2**-53


@njit(**INLINE_JIT)
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@njit(**INLINE_JIT)
def next_u64(s):
    """Advance state ``s`` (uint64[4]) and return the next 64-bit output."""
    s0 = s[0]
    s1 = s[1]
    s2 = s[2]
    s3 = s[3]
    result = _rotl(s1 * np.uint64(5), 7) * np.uint64(9)
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    s[0] = s0
    s[1] = s1
    s[2] = s2
    s[3] = s3
    return result


@njit(**INLINE_JIT)
def uniform(s):
    """Uniform float64 in [0, 1) from the top 53 bits."""
    return np.float64(next_u64(s) >> np.uint64(11)) * _U53


@njit(**INLINE_JIT)
def below(s, n):
    """Integer in [0, n) for 0 < n < 2**32 (multiply-shift on the top 32 bits)."""
    return np.int64(((next_u64(s) >> np.uint64(32)) * np.uint64(n)) >> np.uint64(32))


@njit(**INLINE_JIT)
def coin(s):
    """A fair bit: True with probability 1/2 (the top bit)."""
    return (next_u64(s) >> np.uint64(63)) == np.uint64(1)
