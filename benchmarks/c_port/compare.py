"""The C port (grid.c) against minibots' numba kernel on one thread: scenario f, double Q,
1 run, the same seed; prints both speeds and checks that the Q tables are bit-identical.

usage: python benchmarks/c_port/compare.py BINARY [BINARY ...] [--episodes N]
(run.sh builds the binaries and calls this).
"""

import argparse
import subprocess
import tempfile
from pathlib import Path

import numba
import numpy as np

from minibots.bench import _config
from minibots.train import start_state, train
from minibots.world import build_rules, build_world_for


def write_items(items: dict, path: Path) -> None:
    """The dump the C ports read (common.h): one text line `NAME COUNT v1 v2 ...` per item
    (floats in C99 hex, exact)."""
    with open(path, "w") as f:
        for name, value in items.items():
            values = np.asarray(value).ravel().tolist()
            text = [v.hex() if isinstance(v, float) else str(int(v)) for v in values]
            f.write(f"{name} {len(values)} {' '.join(text)}\n")


def write_dump(cfg, path: Path) -> None:
    """World, Rules and run 0's generator state, for grid.c."""
    state = start_state(cfg)
    write_items({**build_world_for(cfg)._asdict(), **build_rules(cfg)._asdict(),
                 "q_shape": state.q[0].shape, "rng": state.rng[0]}, path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binaries", nargs="+")
    parser.add_argument("--episodes", type=int, default=200_000)
    args = parser.parse_args()
    every = max(1, round(200 * args.episodes / 2_000_000))   # make bench's schedule shape
    cfg = _config("f", "double", 1, args.episodes, every)
    numba.set_num_threads(1)
    train(_config("f", "double", 1, 10, 1))                  # compile or load the kernels
    result = min((train(cfg) for _ in range(3)), key=lambda r: r.train_seconds)
    ns = result.train_seconds * 1e9 / result.robot_steps
    print(f"numba, one thread: {ns:6.2f} ns/robot-step ({1e3 / ns:.2f} M robot-steps/s, "
          f"best of 3)")
    with tempfile.TemporaryDirectory() as tmp:
        dump = Path(tmp) / "world.txt"
        write_dump(cfg, dump)
        for binary in args.binaries:
            table = Path(tmp) / "q.bin"
            best = None
            for _ in range(3):
                out = subprocess.run([binary, str(dump), str(args.episodes), str(table)],
                                     check=True, capture_output=True, text=True).stdout
                c_ns = float(out.split("ns/robot-step")[1].split()[0])
                best = c_ns if best is None else min(best, c_ns)
            q = np.fromfile(table, np.float64).reshape(result.q[0].shape)
            same = np.array_equal(q.view(np.uint64), result.q[0].view(np.uint64))
            print(f"{Path(binary).name:>16}: {best:6.2f} ns/robot-step (best of 3); "
                  f"Q tables bit-identical to numba's: {same}")


if __name__ == "__main__":
    main()
