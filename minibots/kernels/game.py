"""One game of the grid MDP stepped from Python, for the environment interfaces.

The rules are training's own (``grid.draw_starts``, ``grid.joint_step``: grid.move,
nearest and land on lattice coordinates; ``grid.encode_state``): these kernels only
replace ``learning.run_episode``'s loop with one call per joint step, so an environment
and the training kernels cannot drift apart.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .grid import draw_starts, encode_state, joint_step, pair_distances, shuffle_order
from .options import JIT


class Board(NamedTuple):
    """Per-robot arrays of one game: the current positions and states, and step outputs."""

    x: np.ndarray          # int64: current position (after the last step)
    y: np.ndarray
    d2: np.ndarray         # squared distance to the nearest counted robot
    g: np.ndarray          # gradient sign of the current state
    parked: np.ndarray     # bool: on its own goal, no longer moving
    order: np.ndarray      # move order (env.move_order = sequential)
    new_x: np.ndarray      # scratch of joint_step
    new_y: np.ndarray
    d2_new: np.ndarray
    g_new: np.ndarray
    fail: np.ndarray       # int64 failure flags of the last step
    arrived: np.ndarray    # bool: reached its goal in the last step
    step_len: np.ndarray   # float64 cm moved in the last step
    reward: np.ndarray     # float64 reward of the last step


def make_board(robots: int) -> Board:
    """Zeroed arrays for a game of ``robots`` robots."""
    ints = [np.zeros(robots, np.int64) for _ in range(4)]
    return Board(*ints, np.zeros(robots, np.bool_), np.arange(robots, dtype=np.int64),
                 *[np.zeros(robots, np.int64) for _ in range(5)],
                 np.zeros(robots, np.bool_), np.zeros(robots), np.zeros(robots))


@njit(**JIT)
def start_game(world, rules, rng, board, draw):
    """Start an episode: draw start points (or keep board.x, board.y if not ``draw``).

    Returns False when no start satisfying the scenario's rules could be drawn.
    """
    if draw and not draw_starts(world, rng, board.x, board.y):
        return False
    for i in range(board.x.shape[0]):
        board.parked[i] = False
        board.g[i] = 0
        board.order[i] = i
    pair_distances(world, rules, board.x, board.y, board.parked, board.d2, board.fail, False)
    return True


@njit(**JIT)
def step_game(world, rules, rng, board, actions):
    """One joint step (actions of parked robots are ignored); returns whether any failed.

    Afterwards board.x, y, d2, g, parked hold the new situation and board.reward, fail,
    arrived, step_len what the step did, as in one iteration of run_episode.
    """
    b = board
    if rules.sequential:
        shuffle_order(rng, b.order)
    any_fail = joint_step(world, rules, b.x, b.y, b.parked, b.d2, b.g, actions, b.order,
                          b.new_x, b.new_y, b.fail, b.arrived, b.d2_new, b.g_new,
                          b.step_len, b.reward)
    for i in range(b.x.shape[0]):
        if not b.parked[i]:
            b.g[i] = b.g_new[i]
        b.x[i] = b.new_x[i]
        b.y[i] = b.new_y[i]
        b.d2[i] = b.d2_new[i]
        if b.arrived[i]:
            b.parked[i] = True
    return any_fail


@njit(**JIT)
def state_index(world, x, y, d2, g):
    """Flat tabular state index (the row of a robot's Q table)."""
    return encode_state(world, x, y, d2, g)
