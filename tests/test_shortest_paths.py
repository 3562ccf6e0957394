"""The lone-robot shortest lattice paths that Table 2's paths are read against
(experiments/shortest_paths.py), by hand."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.unit

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "experiments"))
import shortest_paths  # noqa: E402


def test_the_way_around_a_blocked_point_takes_one_more_move():
    blocked = np.zeros((5, 5), bool)
    blocked[2, 2] = True
    dist = shortest_paths.lattice_distances(blocked, (4, 4))
    assert dist[0, 0] == 5 and dist[0, 4] == 4 and dist[2, 2] == -1 and dist[4, 4] == 0


def test_a_and_b_are_their_chebyshev_distances():
    """a: from x in 0-2 (y 13-17) to (11, 15), 11 - x moves: 10 on average, and likewise
    for every robot; b: from y in 0-2 (x 13-17) to (11, 15), 15 - y moves: 14, the zone's
    corner passed by diagonals."""
    assert shortest_paths.lone_shortest("a") == pytest.approx(10.0)
    assert shortest_paths.lone_shortest("b") == pytest.approx(14.0)


def test_f_s_joint_start_draws_keep_every_pair_10_cm_apart():
    from minibots.config import from_dict
    from minibots.world import build_world_for

    world = build_world_for(from_dict({"scenario": "f"}))
    picks = shortest_paths.start_draws(world, np.random.default_rng(1), 2000)
    xy = [np.stack(shortest_paths.start_points(world, i), 1)[picks[i]] for i in range(4)]
    for i in range(4):
        assert len(picks[i]) == 2000
        for j in range(i):
            assert (((xy[i] - xy[j]) ** 2).sum(1) >= 100).all()
