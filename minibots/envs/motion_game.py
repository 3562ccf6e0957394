"""The environments' engine under motion.model surrogate / ode (physics.md section 8).

``MotionGame`` has ``game.Game``'s public face but plays its episode in the motion models'
own lockstep kernels with one run and one slot: ``begin_decisions`` starts the episode
(its start draws and initial headings, or a hand-placed start with ``Slots.given_start``)
and takes the agents' actions (``Slots.given_actions``), the mover of
``lockstep.make_mover`` plays the decision with its checks inside (``lockstep.
play_decision``), and ``end_decisions`` (learn = False) scores it into ``Slots.reward``.
An action holds the heading a * 45 degrees for one decision period; a step is one
decision, and the step limit is motion.max_decisions (``lockstep.motion_rules``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..config import Config
from ..errors import ConfigError
from ..kernels.grid import N_ACTIONS
from ..motion import lockstep
from ..motion.kernels import (MOTION_STAT_COLUMNS, begin_decisions, continuous_state,
                              d2_index, end_decisions, make_slots, nearest_point)
from ..world import build_rules, build_world_for
from .game import StepResult, check_actions, check_starts, step_result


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
        self.counters = np.zeros((1, 3), np.int64)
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
        if self.counters[0, 2]:
            raise ConfigError("could not draw start positions satisfying scenario.starts")
        self.mover.start(s.fresh, s.x, s.y, s.psi0)
        self.steps = 0
        self.done[:] = False
        self.trails = [[tuple(p)] for p in self.positions().tolist()]

    def step(self, actions: np.ndarray) -> StepResult:
        """One decision; robots already done ignore their action."""
        if self.done.all():
            raise RuntimeError("the episode is over: call reset() first")
        s, m = self.slots, self.mover
        moving = ~self.done
        s.action[0, 0] = check_actions(actions, self.robots)
        begin_decisions(self.q, self.world, self.rules, self.geo, self.rng, s, 0, False,
                        m.moving, self.counters)      # last_episode 0: the live one only
        m.command(s.chi)
        lockstep.play_decision(m, self.world, self.rules, self.geo, s, self.checks)
        end_decisions(self.q, self.world, self.rules, self.geo, self.rng, s, False,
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
        """The nearest lattice point of robot i's centre (clamped to the board)."""
        s = self.slots
        return (int(nearest_point(s.x[0, 0, i], self.size)),
                int(nearest_point(s.y[0, 0, i], self.size)))

    def observation(self, i: int) -> np.ndarray:
        """Robot i's tabular state: the nearest lattice point, and with other robots the
        distance class of its continuous nearest distance and its gradient sign + 1."""
        x, y = self._point(i)
        if self.robots == 1:
            return np.array([x, y], np.int64)
        s = self.slots
        dist = self.world.dist_class[d2_index(self.world, s.d2[0, 0, i])]
        return np.array([x, y, dist, s.g[0, 0, i] + 1], np.int64)

    def state(self, i: int) -> int:
        """Flat index of robot i's observation (its row in a Q table)."""
        s = self.slots
        return int(continuous_state(self.world, s.x[0, 0, i], s.y[0, 0, i], s.d2[0, 0, i],
                                    s.g[0, 0, i]))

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
                "time_s": self.steps * self.geo.decision_s}

    @property
    def observation_shape(self) -> list[int]:
        """Sizes of the MultiDiscrete observation."""
        return [self.size, self.size] if self.robots == 1 else [self.size, self.size, 3, 3]
