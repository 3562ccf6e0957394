"""The navigation task's fixed vocabulary (docs/method.md): actions, cell codes, failure
causes, distance classes and algorithms. Numba-free, so the kernels, evaluation, plots and
animation all take them from this one place.
"""

import numpy as np

# Headings 0, 45, ..., 315 degrees (0 = +x, 90 = +y), as lattice steps.
ACTION_DX = np.array([1, 1, 0, -1, -1, -1, 0, 1], np.int64)
ACTION_DY = np.array([0, 1, 1, 1, 0, -1, -1, -1], np.int64)
N_ACTIONS = 8
SQRT2 = np.sqrt(2.0)

# Cell codes of World.cell, per robot.
FREE, ZONE, OTHER_GOAL, OWN_GOAL = 0, 1, 2, 3

# Failure causes: the kernels' bit flags (an episode may have several), and their names.
OFF_BOARD, IN_ZONE, ON_OTHER_GOAL, COLLISION, STEP_LIMIT = 1, 2, 4, 8, 16
CAUSES = (("off_board", OFF_BOARD), ("zone", IN_ZONE), ("other_goal", ON_OTHER_GOAL),
          ("collision", COLLISION), ("step_limit", STEP_LIMIT))
# Cell moves (physics.md 9) add the failures only continuous motion sees: centres within
# a body diameter, a centre in the zone, or a centre off the board, during a move the grid
# step allows; and a move not finished within motion.move_timeout_s.
STALLED, COLLISION_IN_MOVE, ZONE_IN_MOVE, OFF_BOARD_IN_MOVE = 32, 64, 128, 256
MOVE_CAUSES = (("collision_in_move", COLLISION_IN_MOVE), ("zone_in_move", ZONE_IN_MOVE),
               ("off_board_in_move", OFF_BOARD_IN_MOVE), ("stalled", STALLED))
# The order in which tables and CSVs list the causes: the most frequent first.
REPORTED_CAUSES = ("collision", "zone", "off_board", "other_goal", "step_limit")

# Bodies and distance classes of d_i (method.md 4.2): a collision at centres <= 5 cm,
# then near (5, 6], medium (6, 10], far > 10.
BODY_DIAMETER_CM = 5
NEAR_CM, MEDIUM_CM = 6, 10
NEAR, MEDIUM, FAR = 0, 1, 2

# Algorithms.
SINGLE, DOUBLE, DOUBLE_PAPER = 0, 1, 2


def distance_class(d2):
    """NEAR / MEDIUM / FAR of squared distances (cm^2), element-wise."""
    return np.where(d2 <= NEAR_CM ** 2, NEAR, np.where(d2 <= MEDIUM_CM ** 2, MEDIUM, FAR))
