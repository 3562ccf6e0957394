"""Per-run seeds and generator states, derived from one config seed.

Streams are keyed by purpose (training, final test, learning curve) and run index through
NumPy's SeedSequence, so runs never share a stream and the test episodes are independent
of the training seeds.
"""

import numpy as np

from .errors import MinibotsError

TRAIN, TEST, CURVE = 0, 1, 2


def check_seed(seed: int) -> None:
    """--seed: an integer >= 0."""
    if seed < 0:
        raise MinibotsError(f"--seed = {seed}: expected an integer >= 0")


def final_test_seed(config) -> int:
    """The master seed of a config's final greedy test: eval.seed, else train.seed."""
    return config.train.seed if config.eval.seed is None else config.eval.seed


def run_seed(seed: int, run: int, purpose: int = TRAIN) -> int:
    """The 64-bit seed of one run's stream for one purpose."""
    seq = np.random.SeedSequence(seed, spawn_key=(purpose, run))
    return int(seq.generate_state(1, np.uint64)[0])


def states(seed: int, runs, purpose: int = TRAIN) -> np.ndarray:
    """xoshiro256** states, one independent stream per run: of runs 0 .. runs - 1 for an
    integer ``runs``, else of the run indices it lists (a stream depends only on its run's
    index, so a run trained alone or among others draws the same numbers)."""
    indices = range(runs) if isinstance(runs, (int, np.integer)) else list(runs)
    out = np.empty((len(indices), 4), np.uint64)
    for k, r in enumerate(indices):
        out[k] = np.random.SeedSequence(run_seed(seed, r, purpose)).generate_state(4, np.uint64)
    return out


def block_states(seed: int, n: int, purpose: int) -> np.ndarray:
    """n xoshiro256** states (n, 4) from one SeedSequence: for the many short-lived
    streams of a motion model's robots, where a sequence per stream costs more than the
    work it seeds."""
    words = np.random.SeedSequence(seed, spawn_key=(purpose,)).generate_state(4 * n, np.uint64)
    words = words.reshape(n, 4)
    words[~words.any(axis=1), 0] = 1   # the all-zero state never leaves zero
    return words
