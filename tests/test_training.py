"""Training: determinism across threads and chunkings, seeds, and that learning works."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from minibots import seeding
from minibots.config import from_dict
from minibots.kernels.grid import N_ACTIONS
from minibots.kernels.learning import train_chunk, train_chunk_for
from minibots.training import train
from minibots.training.state import curve_episodes
from minibots.world import build_rules, build_world_for

pytestmark = [pytest.mark.kernel, pytest.mark.fast]

TINY = {"scenario": "f", "train": {"episodes": 3000, "runs": 4, "seed": 7,
                                   "epsilon": {"every": 10}},
        "eval": {"episodes": 50, "curve_points": 0}}


def tables_in_chunks(cfg, bounds, kernel=None):
    """Train with the training kernel of the robot count (or ``kernel``) called on the
    given episode boundaries."""
    world, rules = build_world_for(cfg), build_rules(cfg)
    t = cfg.train
    q = np.zeros((t.runs, len(cfg.scenario.goals), world.n_states, 2, N_ACTIONS))
    rng = seeding.states(t.seed, t.runs)
    counters = np.zeros((t.runs, 3), np.int64)
    kernel = kernel or train_chunk_for(len(cfg.scenario.goals))
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        kernel(q, rng, world, rules, lo, hi, counters)
    return q, counters


@pytest.mark.parametrize("scenario", ["single", "f"])
def test_the_kernels_compiled_for_a_robot_count_train_as_the_general_one(scenario):
    cfg = from_dict({**TINY, "scenario": scenario})
    assert train_chunk_for(len(cfg.scenario.goals)) is not train_chunk
    general, c1 = tables_in_chunks(cfg, [0, 3000], train_chunk)
    specific, c2 = tables_in_chunks(cfg, [0, 3000])
    assert np.array_equal(general, specific)
    assert np.array_equal(c1, c2)
    assert np.abs(specific).sum() > 0


THREADS_SCRIPT = """
import hashlib, sys
import numba
sys.path.insert(0, {tests!r})
from test_training import TINY, tables_in_chunks
from minibots.config import from_dict
digests = []
for threads in (1, 2):
    numba.set_num_threads(threads)
    assert numba.get_num_threads() == threads
    q, counters = tables_in_chunks(from_dict(TINY), [0, 3000])
    assert abs(q).sum() > 0
    digests.append(hashlib.sha256(q.tobytes() + counters.tobytes()).hexdigest())
print(*digests)
"""


def test_same_seed_same_tables_for_one_and_two_threads():
    """In a process with two numba threads forced (NUMBA_NUM_THREADS=2, even on a one-core
    machine), one and two threads train the same tables."""
    script = THREADS_SCRIPT.format(tests=str(Path(__file__).parent))
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=600, env={**os.environ, "NUMBA_NUM_THREADS": "2"})
    assert out.returncode == 0, out.stderr
    one, two = out.stdout.split()
    assert one == two


def test_same_tables_for_any_chunking():
    cfg = from_dict(TINY)
    whole, c1 = tables_in_chunks(cfg, [0, 3000])
    pieces, c2 = tables_in_chunks(cfg, [0, 1, 7, 500, 2999, 3000])
    assert np.array_equal(whole, pieces)
    assert np.array_equal(c1, c2)


def test_runs_differ_and_seeds_matter():
    cfg = from_dict(TINY)
    q, _ = tables_in_chunks(cfg, [0, 3000])
    assert not np.array_equal(q[0], q[1])
    other = from_dict({**TINY, "train": {**TINY["train"], "seed": 8}})
    q8, _ = tables_in_chunks(other, [0, 3000])
    assert not np.array_equal(q, q8)


def test_driver_is_deterministic_and_counts_steps():
    cfg = from_dict(TINY)
    a, b = train(cfg), train(cfg, chunk_seconds=0.001)
    assert np.array_equal(a.q, b.q)
    assert a.test == b.test
    assert a.episodes_done == b.episodes_done == 3000
    assert a.robot_steps == b.robot_steps
    assert a.robot_steps >= 3000 * 4  # every robot moves at least once per episode


def test_curve_points_are_even_and_end_at_the_budget():
    assert curve_episodes(1000, 4) == [250, 500, 750, 1000]
    assert curve_episodes(10, 20) == list(range(1, 11))
    assert curve_episodes(1000, 0) == []


def test_single_robot_learns_to_always_reach_its_goal():
    cfg = from_dict({"scenario": "single", "algorithm": "double",
                     "reward": {"L": 100.0, "c": 1.0},
                     "train": {"episodes": 100_000, "runs": 2,
                               "epsilon": {"every": 10}},
                     "eval": {"episodes": 500, "curve_points": 0}})
    result = train(cfg)
    assert [row["success_rate"] for row in result.test] == [1.0, 1.0]
    # Perimeter start to (15, 11): the shortest paths average well under 20 cm.
    assert all(5 < row["path_length_cm"] < 25 for row in result.test)


def test_scenario_a_reaches_99_percent():
    cfg = from_dict({"scenario": "a", "train": {"episodes": 20_000, "runs": 2,
                                                "epsilon": {"every": 4}},
                     "eval": {"episodes": 1000, "curve_points": 0}})
    result = train(cfg)
    assert all(row["success_rate"] >= 0.99 for row in result.test)


@pytest.mark.parametrize("algorithm", ["single", "double_paper"])
def test_other_algorithms_learn_scenario_a(algorithm):
    cfg = from_dict({"scenario": "a", "algorithm": algorithm,
                     "train": {"episodes": 20_000, "runs": 1, "epsilon": {"every": 4}},
                     "eval": {"episodes": 500, "curve_points": 0}})
    result = train(cfg)
    assert result.q.shape[3] == (1 if algorithm == "single" else 2)
    assert result.test[0]["success_rate"] >= 0.95


def test_compiled_kernels_are_cached_on_disk():
    import minibots.kernels

    train(from_dict({**TINY, "train": {**TINY["train"], "episodes": 10, "runs": 1}}))
    index = {p.name.split("-")[0] for p in minibots.kernels.CACHE_DIR.rglob("*.nbi")}
    assert {"learning.train_chunk_four", "learning.evaluate_runs"} <= index
