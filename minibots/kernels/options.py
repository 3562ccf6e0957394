"""The one home for numba compilation flags used by every kernel."""

# cache=True: compiled kernels are written to disk (kernels/__init__.py picks the folder)
# and reused on the next start. fastmath stays off so results do not depend on
# instruction reassociation.
JIT = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")
PARALLEL_JIT = dict(JIT, parallel=True)
# Helpers of the step loop are inlined at numba-IR level into the serial kernels: a call
# would pass the World and buffer arrays by value on every step.
INLINE_JIT = dict(JIT, inline="always")
# The serial per-run kernels compile without numba's reference counting (an internal but
# long-standing flag): they allocate nothing, every array they touch is owned by their
# caller, and refcount updates on arrays shared by all runs would contend across threads.
# Any allocation inside them fails to compile, which keeps the hot loops allocation-free.
SERIAL_JIT = dict(JIT, _nrt=False)
