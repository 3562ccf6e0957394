"""The C port (physics.c) of the serial physics kernel against minibots' numba kernel on one
thread: the one-thread workload of ``minibots bench --physics-robots`` (one robot turning
from psi = 0 towards 90 degrees under heading control, speed noise on, phase-locked, past
the 0.05 s spin-up), then an 8-robot batch (the 8 headings); prints both speeds in ns per
robot-substep (best of 3) and whether the final states are bit-identical.

usage: python benchmarks/c_port/compare_physics.py BINARY [--steps N]
(run_physics.sh builds the binary and calls this).
"""

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from compare import write_items   # this folder: the dump format of the C ports
from minibots.physics import layout as L
from minibots.physics.bench import _heading_batch
from minibots.physics.params import Robot

REPEATS = 3


def spun_up(n: int):
    """The benchmark's batch of n robots (8 headings from psi = 0) past the spin-up."""
    robot = Robot()
    batch = _heading_batch(robot, n)
    if n == 3:
        batch.active[:2] = False        # robot 2 turns towards 90 degrees the whole time
    batch.advance(round(0.05 / robot.solver.dt_s))
    return batch


def snapshot(batch):
    return batch.state.copy(), batch.istate.copy(), batch.rng.copy(), batch.diag.copy()


def restore(batch, snap) -> None:
    for buf, saved in zip((batch.state, batch.istate, batch.rng, batch.diag), snap):
        buf[...] = saved


def time_numba(batch, steps: int, robots: int):
    """Best-of-REPEATS ns/robot-substep of batch.advance(steps) from the same start (after
    one warm-up run), and the final buffers (checked equal over the repeats)."""
    snap = snapshot(batch)
    best, final = None, None
    for k in range(REPEATS + 1):
        restore(batch, snap)
        tic = time.perf_counter()
        batch.advance(steps)
        ns = (time.perf_counter() - tic) * 1e9 / (robots * steps)
        result = snapshot(batch)
        if final is not None and not all(np.array_equal(a, b) for a, b in zip(result, final)):
            raise SystemExit("numba results differ between repeats")
        final = result
        if k > 0:
            best = ns if best is None else min(best, ns)
    restore(batch, snap)
    return best, final, snap


def write_dump(batch, cols, path: Path) -> None:
    """Params and the columns `cols` of the batch (robot-major), for physics.c."""
    write_items({"S_COUNT": L.S_COUNT, "I_COUNT": L.I_COUNT, "C_COUNT": L.C_COUNT,
                 "D_COUNT": L.D_COUNT, "P_COUNT": L.P_COUNT, "robots": len(cols),
                 "p": batch.params, "state": batch.state[:, cols].T,
                 "istate": batch.istate[:, cols].T, "rng": batch.rng[cols],
                 "command": batch.command[:, cols].T}, path)


def run_c(binary: str, batch, cols, steps: int):
    """Best-of-REPEATS ns/robot-substep of the C port on the columns cols, and its final
    (state, istate, rng, diag) for those robots, shaped like the batch's rows."""
    n = len(cols)
    with tempfile.TemporaryDirectory() as tmp:
        dump, out = Path(tmp) / "robots.txt", Path(tmp) / "out.bin"
        write_dump(batch, cols, dump)
        best, final = None, None
        for _ in range(REPEATS):
            text = subprocess.run([binary, str(dump), str(steps), str(out)], check=True,
                                  capture_output=True, text=True).stdout
            ns = float(text.split("ns/robot-substep")[1].split()[0])
            best = ns if best is None else min(best, ns)
            raw = out.read_bytes()
            sizes = (L.S_COUNT, L.I_COUNT, 4, L.D_COUNT)
            dtypes = (np.float64, np.int64, np.uint64, np.int64)
            parts, at = [], 0
            for size, dtype in zip(sizes, dtypes):
                parts.append(np.frombuffer(raw, dtype, size * n, at).reshape(n, size))
                at += 8 * size * n
            result = (parts[0].T, parts[1].T, parts[2], parts[3].T)
            if final is not None and not all(np.array_equal(a, b) for a, b in zip(result, final)):
                raise SystemExit("C results differ between repeats")
            final = result
    return best, final


def agreement(numba_final, numba_start, c_final, cols) -> str:
    """'bit-identical' or the max differences of the final state (and the other buffers)."""
    state, istate, rng, diag = numba_final
    c_state, c_istate, c_rng, c_diag = c_final
    ns = state[:, cols]
    same_state = np.array_equal(ns.view(np.uint64), c_state.view(np.uint64))
    same_rest = (np.array_equal(istate[:, cols], c_istate) and np.array_equal(rng[cols], c_rng)
                 and np.array_equal(diag[:, cols] - numba_start[3][:, cols], c_diag))
    if same_state and same_rest:
        return "final state, istate, rng and counters bit-identical to numba's"
    diff = np.abs(ns - c_state)
    rel = diff / np.maximum(np.abs(ns), 1e-300)
    row = int(np.unravel_index(np.argmax(diff), diff.shape)[0])
    return (f"NOT bit-identical: state max abs difference {diff.max():.3g} "
            f"(row {L.STATE_NAMES[row]}), max relative {rel.max():.3g}; istate/rng/counters "
            f"{'equal' if same_rest else 'differ'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary")
    parser.add_argument("--steps", type=int, default=100_000)
    args = parser.parse_args()
    steps = args.steps
    numba.set_num_threads(1)
    dt = Robot().solver.dt_s
    print(f"physics C port vs numba, one thread: {steps} steps ({steps * dt:g} s of robot "
          f"time at dt {dt:g} s) after the 0.05 s spin-up, best of {REPEATS}")

    one = spun_up(3)
    ns_numba, final, start = time_numba(one, steps, 1)
    sweeps = (final[3][L.D_SWEEPS, 2] - start[3][L.D_SWEEPS, 2]) / steps
    print(f"  1 robot turning to 90 deg: numba {ns_numba:6.1f} ns/robot-substep "
          f"({sweeps:.2f} PGS sweeps/step)")
    ns_c, c_final = run_c(args.binary, one, [2], steps)
    print(f"  1 robot turning to 90 deg: C     {ns_c:6.1f} ns/robot-substep "
          f"(numba / C = {ns_numba / ns_c:.2f}); "
          f"{agreement(final, start, c_final, [2])}")

    eight = spun_up(8)
    ns_numba8, final8, start8 = time_numba(eight, steps, 8)
    sweeps8 = ((final8[3][L.D_SWEEPS] - start8[3][L.D_SWEEPS]).sum() / (8 * steps))
    print(f"  8 robots (8 headings)   : numba {ns_numba8:6.1f} ns/robot-substep "
          f"(parallel kernel on 1 thread; {sweeps8:.2f} PGS sweeps/step)")
    cols = list(range(8))
    ns_c8, c_final8 = run_c(args.binary, eight, cols, steps)
    print(f"  8 robots (8 headings)   : C     {ns_c8:6.1f} ns/robot-substep "
          f"(robots one after the other; numba / C = {ns_numba8 / ns_c8:.2f}); "
          f"{agreement(final8, start8, c_final8, cols)}")


if __name__ == "__main__":
    main()
