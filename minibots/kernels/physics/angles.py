"""Numba only: angle arithmetic of the integration, exact to rounding and cheap: wrapping,
and cos/sin of small increments by their series, so a step rotates (cos, sin) instead of
calling libm (physics.md 2.7)."""

import math

from numba import njit

from ..options import INLINE_JIT

PI = math.pi
TWO_PI = 2.0 * math.pi


@njit(**INLINE_JIT)
def wrap_angle(a):
    """a mapped to [-pi, pi)."""
    return a - TWO_PI * math.floor((a + PI) / TWO_PI)


# Taylor coefficients of cos and sin (the rotation by one step's small angle increment)
C2, C4, C6, C8 = 1.0 / 2.0, 1.0 / 24.0, 1.0 / 720.0, 1.0 / 40320.0
C10, C12 = 1.0 / 3628800.0, 1.0 / 479001600.0
S3, S5, S7, S9 = 1.0 / 6.0, 1.0 / 120.0, 1.0 / 5040.0, 1.0 / 362880.0
S11, S13 = 1.0 / 39916800.0, 1.0 / 6227020800.0
TINY_ANGLE2 = 1e-3 * 1e-3    # |delta| < 1e-3 rad (a yaw step): two terms are enough
SMALL_ANGLE2 = 0.05 * 0.05   # |delta| < 0.05 rad (a motor step): five terms
LARGE_ANGLE2 = 0.2 * 0.2     # |delta| < 0.2 rad (a surrogate turn segment): seven terms


@njit(**INLINE_JIT)
def cos_sinc(delta):
    """(cos, sin(delta) / delta) of a small angle (the series are exact to rounding: the
    first term left out is below 1e-19 relative)."""
    d2 = delta * delta
    if d2 < TINY_ANGLE2:
        return 1.0 - d2 * (C2 - d2 * C4), 1.0 - d2 * (S3 - d2 * S5)
    if d2 < SMALL_ANGLE2:
        return (1.0 - d2 * (C2 - d2 * (C4 - d2 * (C6 - d2 * C8))),
                1.0 - d2 * (S3 - d2 * (S5 - d2 * (S7 - d2 * S9))))
    if d2 < LARGE_ANGLE2:   # Estrin's scheme: a shorter chain of dependent operations
        d4 = d2 * d2
        d8 = d4 * d4
        return ((1.0 - C2 * d2) + d4 * (C4 - C6 * d2) + d8 * ((C8 - C10 * d2) + C12 * d4),
                (1.0 - S3 * d2) + d4 * (S5 - S7 * d2) + d8 * ((S9 - S11 * d2) + S13 * d4))
    return math.cos(delta), math.sin(delta) / delta


@njit(**INLINE_JIT)
def cos_sin(delta):
    """(cos, sin) of a small angle."""
    c, sinc = cos_sinc(delta)
    return c, delta * sinc


@njit(**INLINE_JIT)
def rotate(c, s, delta):
    """(cos, sin) of an angle advanced by delta, from its (cos, sin)."""
    cos_d, sin_d = cos_sin(delta)
    return c * cos_d - s * sin_d, s * cos_d + c * sin_d


@njit(**INLINE_JIT)
def advance_angle(th, c, s, delta):
    """theta + delta wrapped to [-pi, pi), with its rotated (cos, sin)."""
    th += delta
    if th >= PI:
        th -= TWO_PI
    elif th < -PI:
        th += TWO_PI
    c, s = rotate(c, s, delta)
    return th, c, s
