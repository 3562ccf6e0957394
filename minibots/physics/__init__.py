"""The vibration-motor mini-robot's physics (physics.md sections 1-7); its numba kernels
(the integration loop, the batched kernel) are ``minibots.kernels.physics``, the row
indices of their buffers ``minibots.layout``.

    params.py     typed robot parameters (the config's ``robot:`` section) and their packing
                  into the flat float64 vector the kernels read
    batch.py      RobotBatch: preallocated buffers for N robots and ``advance(steps)``
    reference.py  the slow, obvious plain-Python twin of one step (tests, benchmark ratio)
    oracles.py    the reduced 1-DOF stick-slip models of section 2.9
    simulate.py   the ``minibots simulate`` driver: motion patterns / heading sequences
    output.py     the simulation directory (trajectory CSV, summary.json, table, figure)
    figure.py     the Figure-3-like plot
    bench.py      integration throughput (``minibots bench --physics-robots N``)

Importing this package (or ``params``) loads no numba: the config imports ``params``.
"""
