"""The physical motion models of the navigation task (physics.md section 8).

``grid`` is the paper's lattice move and runs in ``minibots.kernels``; ``ode`` holds each
commanded heading for one decision period while ``minibots.physics`` integrates the robots;
``surrogate`` draws each decision's motion from statistics calibrated on ``ode``. The two
physical models share one episode logic (``minibots.kernels.motion``: continuous poses,
checks inside a decision or a cell move, the method's rewards and Q updates) and one driver
(``lockstep``) that steps many episodes at once, so one batched physics call advances every
robot of all of them. This package holds the Python side: the driver, the movers, the
surrogates' calibrations and their measurement.
"""
