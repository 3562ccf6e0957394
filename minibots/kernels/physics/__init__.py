"""Numba kernels of the robot's physics (physics.md sections 2-7); the Python side
(parameters, batches, simulations) is ``minibots.physics``.

    angles.py     wrapping and cheap exact cos/sin of small increments
    motors.py     the motors, their PI speed control and the phase lock
    friction.py   leg loads and Coulomb friction impulses
    dynamics.py   one robot's integration loop (reads best whole: it keeps the state in
                  locals for the whole call) and the parallel batched kernel
"""
