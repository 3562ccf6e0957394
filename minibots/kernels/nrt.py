"""``hold``: keep an array alive to the end of a kernel so numba can drop its refcounts.

Numba frees a variable right after its last use. An array argument used only inside a
branch is then released on two paths, a pattern its reference-count pruning misses, and
the leftover atomic increments sit in the hot loop (and contend across threads when the
arrays are views of one parent). One unconditional use at the function's single exit
restores the prunable shape. ``tests/test_kernels_refcount.py`` checks the result.
"""

from numba import njit

from .options import INLINE_JIT


@njit(**INLINE_JIT)
def hold(a):
    """Do nothing with ``a``; see the module docstring."""
