"""Training speed under the surrogate of cell moves, with a fingerprint of the tables.

Trains RUNS runs of a scenario (double Q) for EPISODES episodes each under
motion.model surrogate, motion.action cell, three times after one compile, and prints the
robot-moves per second and the sha256 of the Q tables. Run it in two checkouts (or before
and after a change) to see a kernel change's speed and that it leaves the tables bit for
bit as they were.

usage (repository root): .venv/bin/python benchmarks/cell_move_training.py \
    [--scenario f] [--runs 2] [--episodes 20000] [--threads 1]
"""

import argparse
import hashlib

import numba

from minibots.bench import _config, _rates
from minibots.models import SURROGATE
from minibots.training import train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="f")
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--episodes", type=int, default=20_000)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    numba.set_num_threads(args.threads)
    train(_config(args.scenario, "double", 1, 2, 1, SURROGATE, "cell"))   # compile or load
    for _ in range(3):
        result = train(_config(args.scenario, "double", args.runs, args.episodes, 1,
                               SURROGATE, "cell"))
        _, moves = _rates(result)
        digest = hashlib.sha256(result.q.tobytes()).hexdigest()[:16]
        print(f"scenario {args.scenario}: {moves / 1e6:.2f} M robot-moves/s "
              f"({result.train_seconds:.2f} s), tables sha256 {digest}", flush=True)


if __name__ == "__main__":
    main()
