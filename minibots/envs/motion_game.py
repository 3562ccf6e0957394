"""The environments' engine under motion.model surrogate / ode (physics.md section 8).

``MotionGame`` has ``game.Game``'s public face but plays its episode in the motion models'
own lockstep kernels with one run and one slot: ``begin_decisions`` starts the episode
(its start draws and initial headings, or a hand-placed start with ``Slots.given_start``)
and takes the agents' actions (``Slots.given_actions``), the mover of
``lockstep.make_mover`` plays the decision with its checks inside (``lockstep.
play_decision``), and ``end_decisions`` (learn = False) scores it into ``Slots.reward``.
With motion.action cell (the default) an action is a cell move to the neighbouring lattice
point (physics.md 9): a step is a joint step, scored by the grid's rules on the lattice
points (``lockstep.end_step``), and the step limit is train.max_steps. With hold it holds
the heading a * 45 degrees for one decision period, and the step limit is
motion.max_decisions (``lockstep.motion_rules``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..config import Config
from ..errors import StartDrawError
from ..kernels.grid import N_ACTIONS
from ..kernels.learning import COUNTER_COLUMNS, START_FAILED
from ..motion import lockstep
from ..kernels.grid import encode_state
from ..kernels.motion.slots import (MOTION_STAT_COLUMNS, begin_decisions, d2_index, make_slots,
                              nearest_point)
from ..world import build_rules, build_world_for
from .game import EPISODE_OVER, StepResult, check_actions, check_starts, step_result


class MotionGame:
    """One episode at a time of a minibots config under its physical motion model."""

    def __init__(self, config: Config):
        self.config = config
        self.world = build_world_for(config)
        self.rules = lockstep.motion_rules(build_rules(config), config)
        self.geo = lockstep.geometry(config)
        self.checks = lockstep.checks_per_decision(config)
        self.robots = self.world.cell.shape[0]
        self.size = self.world.size
        self.shape = (1, 1, self.robots)
        self.slots = make_slots(*self.shape)
        self.slots.given_actions[:] = True
        self.q = np.zeros((1, self.robots, 1, 2, N_ACTIONS))   # unread: actions are given
        self.rng = np.ones((1, 4), np.uint64)
        self.counters = np.zeros((1, len(COUNTER_COLUMNS)), np.int64)
        self.stats = np.zeros((1, len(MOTION_STAT_COLUMNS)))
        self.mover = None
        self.steps = 0
        self.done = np.ones(self.robots, bool)
        self.trails: list[list[tuple[float, float]]] = []

    def reset(self, np_random: np.random.Generator, starts: Any = None) -> None:
        """Start an episode from random starts or given lattice starts; np_random seeds
        the start draws and headings, then the motion model's noise."""
        self.rng[0] = np_random.integers(0, 2**64, size=4, dtype=np.uint64, endpoint=False)
        if not self.rng.any():
            self.rng[0, 0] = 1
        self.mover = lockstep.make_mover(self.config, self.config.motion.model, self.shape,
                                         int(np_random.integers(0, 2**63)))
        s = self.slots
        s.live[:] = False
        s.given_start[:] = starts is not None
        if starts is not None:
            points = check_starts(starts, self.robots, self.size)
            s.xi[0, 0], s.yi[0, 0] = points[:, 0], points[:, 1]
        self.counters[:] = 0
        begin_decisions(self.q, self.world, self.rules, self.geo, self.rng, s,
                        s.started[0] + 1, False, self.mover.moving, self.counters)
        if self.counters[0, START_FAILED]:
            raise StartDrawError
        self.mover.start(s.fresh, s.x, s.y, s.psi0)
        self.steps = 0
        self.done[:] = False
        self.trails = [[tuple(p)] for p in self.positions().tolist()]

    def step(self, actions: np.ndarray) -> StepResult:
        """One decision; robots already done ignore their action."""
        if self.done.all():
            raise RuntimeError(EPISODE_OVER)
        s, m = self.slots, self.mover
        moving = ~self.done
        s.action[0, 0] = check_actions(actions, self.robots)
        begin_decisions(self.q, self.world, self.rules, self.geo, self.rng, s, 0, False,
                        m.moving, self.counters)      # last_episode 0: the live one only
        m.command(s.chi)
        lockstep.play_decision(m, self.world, self.rules, self.geo, s, self.checks)
        lockstep.end_step(self.q, self.world, self.rules, self.geo, self.rng, s, False,
                          self.counters, self.stats)
        self.steps += 1
        result = step_result(self.rules, self.steps, moving, s.reward[0, 0].copy(),
                             s.arrived[0, 0], bool(s.fail[0, 0].any()), s.fail[0, 0])
        for i, p in enumerate(self.positions().tolist()):
            if moving[i]:
                self.trails[i].append(tuple(p))
        self.done |= result.terminated | result.truncated
        return result

    def _point(self, i: int) -> tuple[int, int]:
        """Robot i's lattice point: the one it stands on (cell moves), else the nearest to
        its centre (clamped to the board)."""
        s = self.slots
        if self.geo.cell_moves:
            return int(s.xi[0, 0, i]), int(s.yi[0, 0, i])
        return (int(nearest_point(s.x[0, 0, i], self.size)),
                int(nearest_point(s.y[0, 0, i], self.size)))

    def _d2(self, i: int) -> int:
        """The squared nearest-robot distance of robot i's state: between lattice points
        (cell moves), else between centres (as its distance class sees it)."""
        s = self.slots
        if self.geo.cell_moves:
            return int(s.d2_grid[0, 0, i])
        return int(d2_index(self.world, s.d2[0, 0, i]))

    def observation(self, i: int) -> np.ndarray:
        """Robot i's tabular state: its lattice point (_point), and with other robots the
        distance class of its nearest distance (_d2) and its gradient sign + 1."""
        x, y = self._point(i)
        if self.robots == 1:
            return np.array([x, y], np.int64)
        dist = self.world.dist_class[self._d2(i)]
        return np.array([x, y, dist, self.slots.g[0, 0, i] + 1], np.int64)

    def state(self, i: int) -> int:
        """Flat index of robot i's observation (its row in a Q table)."""
        x, y = self._point(i)
        return int(encode_state(self.world, x, y, self._d2(i), self.slots.g[0, 0, i]))

    def positions(self) -> np.ndarray:
        """(robots, 2) continuous centres in cm."""
        return np.stack([self.slots.x[0, 0], self.slots.y[0, 0]], axis=1)

    @property
    def parked(self) -> np.ndarray:
        """Robots standing on their goals."""
        return self.slots.parked[0, 0]

    def info(self, i: int) -> dict:
        """Robot i's flat state, nearest lattice point, continuous pose (cm, rad in
        [0, 2 pi)) and the episode's time after the decisions so far (s)."""
        s = self.slots
        return {"state": self.state(i), "position": self._point(i),
                "x_cm": float(s.x[0, 0, i]), "y_cm": float(s.y[0, 0, i]),
                "psi_rad": float(self.mover.psi[i]) % (2.0 * math.pi),
                "time_s": (float(s.clock_s[0, 0]) if self.geo.cell_moves
                           else self.steps * self.geo.decision_s)}

    @property
    def observation_shape(self) -> list[int]:
        """Sizes of the MultiDiscrete observation."""
        return [self.size, self.size] if self.robots == 1 else [self.size, self.size, 3, 3]
