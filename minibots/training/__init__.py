"""Training: one loop (``driver.train``) over a back-end chosen by ``driver.backend_for``:
``grid.GridBackend`` (the lattice, chunked parallel kernel calls) or
``motion.MotionBackend`` (surrogate / ode, waves of lock-step episodes). ``state`` holds
the TrainResult every back-end fills, the run indices and the test rows' format.
"""

from .driver import backend_for, check_backend, train
from .state import Progress, TrainResult, start_state

__all__ = ["Progress", "TrainResult", "backend_for", "check_backend", "start_state", "train"]
