"""Numba kernels of the navigation rules on continuous poses (physics.md sections 8-9);
the Python drivers are ``minibots.motion``.

    slots.py                  lockstep slots of episodes and held decisions: starts,
                              checks inside a decision, scoring and Q updates
    cells.py                  cell moves: steering, checks, scoring by the grid's own step
    surrogate_kinematics.py   the held-decision surrogate's kinematic robot
    surrogate_decisions.py    a held decision of the surrogate in every slot, fused waves
    move_surrogate.py         the cell-move surrogate: whole moves drawn, checks in closed
                              form
"""
