"""xoshiro256** generator kept in a uint64[4] array per run.

Numba's built-in ``np.random`` is one stream per thread, so results would depend on
scheduling; every run instead owns its own state array, advanced only by its own kernel.
"""

import math

import numpy as np
from numba import njit

from .options import INLINE_JIT, SERIAL_JIT

_U53 = np.float64(1.0 / 9007199254740992.0)  # 2**-53


@njit(**INLINE_JIT)
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@njit(**INLINE_JIT)
def _step(s0, s1, s2, s3):
    """One xoshiro256** step of the four state words: (output, the new words)."""
    result = _rotl(s1 * np.uint64(5), 7) * np.uint64(9)
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    return result, s0, s1, s2, s3


@njit(**INLINE_JIT)
def store_words(s, s0, s1, s2, s3):
    """Write the four state words back into the state array s."""
    s[0] = s0
    s[1] = s1
    s[2] = s2
    s[3] = s3


@njit(**INLINE_JIT)
def next_u64(s):
    """Advance state ``s`` (uint64[4]) and return the next 64-bit output."""
    result, s0, s1, s2, s3 = _step(s[0], s[1], s[2], s[3])
    store_words(s, s0, s1, s2, s3)
    return result


@njit(**INLINE_JIT)
def u53(u):
    """The uniform float64 in [0, 1) of a 64-bit output: its top 53 bits."""
    return np.float64(u >> np.uint64(11)) * _U53


@njit(**INLINE_JIT)
def uniform(s):
    """Uniform float64 in [0, 1) from the top 53 bits of the next output."""
    return u53(next_u64(s))


@njit(**INLINE_JIT)
def below(s, n):
    """Integer in [0, n) for 0 < n < 2**32 (multiply-shift on the top 32 bits)."""
    return np.int64(((next_u64(s) >> np.uint64(32)) * np.uint64(n)) >> np.uint64(32))


@njit(**INLINE_JIT)
def bit(s):
    """A fair bit, 0 or 1 as an int64 (the top bit): usable as an index without a branch."""
    return np.int64(next_u64(s) >> np.uint64(63))


def _ziggurat_tables(layers: int = 128, r: float = 3.442619855899, v: float = 9.91256303526217e-3):
    """Marsaglia & Tsang's ziggurat for the standard normal (J. Stat. Softw. 5(8), 2000):
    layer widths X, fast-accept ratios K and density values F of ``layers`` strips of
    area v, the base strip (layer 0) holding the tail beyond r."""
    f = lambda x: np.exp(-0.5 * x * x)   # noqa: E731 (the unnormalised density)
    X = np.zeros(layers)
    F = np.zeros(layers)
    K = np.zeros(layers)
    X[0] = v / f(r)
    X[-1] = r
    F[0], F[-1] = 1.0, f(r)
    K[0] = r / X[0]
    edge = r
    for i in range(layers - 2, 0, -1):
        inner = np.sqrt(-2.0 * np.log(v / edge + f(edge)))
        K[i + 1] = inner / edge
        X[i] = inner
        F[i] = f(inner)
        edge = inner
    return X, K, F


ZIG_X, ZIG_K, ZIG_F = _ziggurat_tables()
ZIG_R = ZIG_X[-1]                       # where the tail starts
_ZIG_MASK = np.uint64(ZIG_X.shape[0] - 1)
_U52 = np.float64(1.0 / 4503599627370496.0)  # 2**-52


@njit(**INLINE_JIT)
def _split(u):
    """One output split for the ziggurat: (layer index from the low 7 bits, signed uniform
    in (-1, 1) from the top 53)."""
    return (np.int64(u & _ZIG_MASK),
            np.float64(np.int64(u >> np.uint64(11)) - np.int64(4503599627370496)) * _U52)


@njit(**INLINE_JIT)
def _layer_draw(s):
    """_split of the next output of s."""
    return _split(next_u64(s))


@njit(**INLINE_JIT)
def normal(s):
    """A standard normal draw (ziggurat, 128 layers): the low 7 bits of one output pick
    the layer, its top 53 bits a signed uniform; about 99 % of draws take one output and
    no transcendental function. That case is inlined; the rest is a call (_normal_edge),
    whose loops would swell every caller's compile time."""
    z, s0, s1, s2, s3 = normal_words(s, s[0], s[1], s[2], s[3])
    store_words(s, s0, s1, s2, s3)
    return z


@njit(**INLINE_JIT)
def normal_words(s, s0, s1, s2, s3):
    """normal(s) with s's state words held by the caller (s0-s3; s itself is stale until
    the caller stores them): (the draw, the new words). Draws in a row keep the state in
    registers instead of storing and reloading it each time."""
    u, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
    i, w = _split(u)
    if abs(w) < ZIG_K[i]:
        return w * ZIG_X[i], s0, s1, s2, s3
    store_words(s, s0, s1, s2, s3)
    z = _normal_edge(s, i, w)
    return z, s[0], s[1], s[2], s[3]


@njit(**SERIAL_JIT)
def _normal_edge(s, i, w):
    """normal's draw when its first output fell outside layer i's rectangle core: the
    tail beyond ZIG_R (Marsaglia's exponential method), the wedge test, or a fresh
    start."""
    while True:
        x = w * ZIG_X[i]
        if i == 0:
            while True:
                t = -math.log(1.0 - uniform(s)) / ZIG_R
                e = -math.log(1.0 - uniform(s))
                if e + e >= t * t:
                    return ZIG_R + t if w > 0.0 else -(ZIG_R + t)
        if ZIG_F[i] + uniform(s) * (ZIG_F[i - 1] - ZIG_F[i]) < math.exp(-0.5 * x * x):
            return x
        i, w = _layer_draw(s)
        if abs(w) < ZIG_K[i]:
            return w * ZIG_X[i]
