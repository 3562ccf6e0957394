"""The one home for numba compilation flags used by every kernel."""

# cache=True: compiled kernels are written next to their modules and reused on the next
# start. fastmath stays off so results do not depend on instruction reassociation.
JIT = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")
PARALLEL_JIT = dict(JIT, parallel=True)
# Helpers called in the step loop are inlined at numba-IR level: a plain call passes every
# array with an atomic reference-count update, which threads sharing the World arrays
# contend on.
INLINE_JIT = dict(JIT, inline="always")
