"""The reference's own design in numba: how much of the gap to ``reference.cpp`` is design?

A line-for-line numba port of the training loop of ``../shared/bench/reference.cpp``
(scenario f, double Q, the default reading ``--steplen --truncfail``): its padded cell
index, per-robot cell-type table, state base per cell, shaped reward as a table lookup,
separate A and B tables with the next rows prefetched, int32 / uint8 lookup arrays, and its
generator, seeding and draws. It is draw for draw the reference: the script first checks
that both count the same training robot-steps (a reference built with
``-ffp-contract=off``, since g++ ``-march=native`` fuses multiply-adds and so rounds some
updates differently). Then it times, alternating, the reference as ``compare.sh`` builds
it, the port, and ``minibots train`` on the same one-thread work.

usage (repository root, after make install; needs g++ and ../shared/bench):
    .venv/bin/python benchmarks/reference_port.py [--episodes 1000000] [--every 100] [--reps 5]
"""

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from minibots.bench import REFERENCE, _reference_binary
from minibots.kernels.intrinsics import (lowest_bit, max_mask, popcount, stack_copy,
                                        stack_zeros)
from minibots.kernels.rng import next_u64 as _next   # xoshiro256**, the reference's Rng::next

G, P = 31, 33                 # lattice points per side, padded side
NCELL, NA, MAXD2 = P * P, 8, 2 * 32 * 32
FREE, OWN, FAIL = 0, 1, 2
DX = np.array([1, 1, 0, -1, -1, -1, 0, 1])
DY = np.array([0, 1, 1, 1, 0, -1, -1, -1])
_U53 = np.float64(2.0 ** -53)
_LO32 = np.uint64(0xFFFFFFFF)
_NON_NEGATIVE = np.int64(2**63 - 1)
JIT = dict(cache=True, _nrt=False, error_model="numpy")


def _pointer(context, builder, signature, args, k, o):
    """Address of element args[o] of the 1-D array args[k]."""
    ary = context.make_array(signature.args[k])(context, builder, args[k])
    offset = context.cast(builder, args[o], signature.args[o], types.intp)
    return builder.gep(ary.data, [offset])


@intrinsic
def _tie_mask(typingctx, qa, qb, off, two):
    """Bit mask of the maxima of qa[off:off + 8] (+ qb[off:off + 8] if two): the
    reference's maxMask, as kernels.intrinsics.tied_actions does it for 4-D tables."""
    sig = types.int64(qa, qb, off, two)

    def codegen(context, builder, signature, args):
        vec = ir.VectorType(ir.DoubleType(), NA)
        va, vb = (builder.load(builder.bitcast(_pointer(context, builder, signature, args, k, 2),
                                               vec.as_pointer()), align=8) for k in (0, 1))
        two_ = context.cast(builder, args[3], signature.args[3], types.boolean)
        return max_mask(builder, builder.select(two_, builder.fadd(va, vb), va))
    return sig, codegen


@intrinsic
def _prefetch(typingctx, a, off):
    """Prefetch a[off] of a 1-D array for reading (__builtin_prefetch)."""
    sig = types.void(a, off)

    def codegen(context, builder, signature, args):
        i8p, i32 = ir.IntType(8).as_pointer(), ir.IntType(32)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(
            ir.VoidType(), [i8p, i32, i32, i32]), "llvm.prefetch.p0")
        builder.call(fn, [builder.bitcast(_pointer(context, builder, signature, args, 0, 1), i8p),
                          ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()
    return sig, codegen


@njit(inline="always")
def _ix(v):
    return v & _NON_NEGATIVE


@njit(inline="always")
def _below(s, n):
    """Rng::below: the high 64 bits of next() * n for n < 2**32, exactly."""
    x = _next(s)
    m = np.uint64(n)
    return np.int64(((x >> np.uint64(32)) * m + (((x & _LO32) * m) >> np.uint64(32)))
                    >> np.uint64(32))


@njit(inline="always")
def _argmax(qa, qb, off, two, s):
    """argmaxRand: a tie draw only when several actions tie."""
    mask = _tie_mask(qa, qb, off, two)
    if (mask & (mask - 1)) == 0:
        return lowest_bit(mask)
    for _ in range(_below(s, popcount(mask))):
        mask &= mask - 1
    return lowest_bit(mask)


@njit(**JIT)
def train(qa, qb, state, cell_type, cell_base, cell_x, cell_y, delta, step_len, dcls,
          shaped, ring, nrob, n_states, episodes, every, big_l, gamma, eta, max_steps):
    """Sim::train<MULTI, DBL> and episode<..., TRAIN> of reference.cpp, for the ring starts
    of scenario f and the default reading; returns the training robot-steps."""
    s = stack_copy(state, 4)
    ints = stack_zeros(8, 11, np.int64)
    pos, d2, nd2, g, act, st = (ints[:, 0], ints[:, 1], ints[:, 2], ints[:, 3], ints[:, 4],
                                ints[:, 5])
    ngs, s2s, reached, failed, active = (ints[:, 6], ints[:, 7], ints[:, 8], ints[:, 9],
                                         ints[:, 10])
    eps = 0.9
    robot_steps = 0
    for e in range(episodes):
        if e > 0 and e % every == 0:
            eps *= 0.999
        eps_now = 0.0 if e * 5 >= episodes * 4 else eps
        while True:   # drawStarts, ring with min squared distance 100
            for i in range(nrob):
                pos[i] = ring[_below(s, ring.shape[0])]
            ok = True
            for i in range(nrob):
                for j in range(i + 1, nrob):
                    dx = cell_x[_ix(pos[i])] - cell_x[_ix(pos[j])]
                    dy = cell_y[_ix(pos[i])] - cell_y[_ix(pos[j])]
                    if dx * dx + dy * dy < 100:
                        ok = False
            if ok:
                break
        n_active = nrob
        for i in range(nrob):
            active[i] = 1
            g[i] = 0
            d2[i] = 1 << 30
        for i in range(nrob):
            for j in range(i + 1, nrob):
                dx = cell_x[_ix(pos[i])] - cell_x[_ix(pos[j])]
                dy = cell_y[_ix(pos[i])] - cell_y[_ix(pos[j])]
                d2[i] = min(d2[i], dx * dx + dy * dy)
                d2[j] = min(d2[j], dx * dx + dy * dy)
        explore = eps_now > 0.0
        for t in range(1, max_steps + 1):
            for i in range(nrob):   # choose actions and move
                if active[i] == 0:
                    continue
                si = cell_base[_ix(pos[i])] + dcls[_ix(d2[i])] * 3 + (g[i] + 1)
                st[i] = si
                a = -1
                if explore:
                    u = _next(s)
                    if np.float64(u >> np.uint64(11)) * _U53 < eps_now:
                        a = np.int64(u & np.uint64(7))
                if a < 0:
                    a = _argmax(qa, qb, (i * n_states + si) * NA, True, s)
                act[i] = a
            for i in range(nrob):
                if active[i] != 0:
                    pos[i] += delta[_ix(act[i])]
            robot_steps += n_active
            for i in range(nrob):
                nd2[i] = 1 << 30
            for i in range(nrob):
                xi, yi = cell_x[_ix(pos[i])], cell_y[_ix(pos[i])]
                for j in range(i + 1, nrob):
                    dx = xi - cell_x[_ix(pos[j])]
                    dy = yi - cell_y[_ix(pos[j])]
                    nd2[i] = min(nd2[i], dx * dx + dy * dy)
                    nd2[j] = min(nd2[j], dx * dx + dy * dy)
            any_fail = False
            for i in range(nrob):   # outcomes, next states, prefetched rows
                reached[i] = 0
                failed[i] = 0
                if active[i] == 0:
                    continue
                ct = cell_type[i * NCELL + _ix(pos[i])]
                reached[i] = ct == OWN
                f = ct == FAIL or nd2[i] <= 25
                failed[i] = f
                any_fail |= f
                ng = (nd2[i] > d2[i]) - (nd2[i] < d2[i])
                ngs[i] = ng
                s2 = cell_base[_ix(pos[i])] + dcls[_ix(nd2[i])] * 3 + (ng + 1)
                s2s[i] = s2
                _prefetch(qa, (i * n_states + s2) * NA)
                _prefetch(qb, (i * n_states + s2) * NA)
            for i in range(nrob):   # learning
                if active[i] == 0:
                    continue
                ng = ngs[i]
                if reached[i]:
                    r, term = big_l, True
                elif failed[i] or t == max_steps:
                    r, term = -big_l, True
                else:
                    r = shaped[_ix(ng < 0), _ix(nd2[i])] * step_len[_ix(act[i])]
                    term = any_fail
                off = (i * n_states + st[i]) * NA + act[i]
                off2 = (i * n_states + s2s[i]) * NA
                update_a = (_next(s) >> np.uint64(63)) != 0
                u_table = qa if update_a else qb
                e_table = qb if update_a else qa
                target = r
                if not term:
                    target += gamma * e_table[_ix(off2 + _argmax(u_table, u_table, off2,
                                                                 False, s))]
                u_table[_ix(off)] += eta * (target - u_table[_ix(off)])
                if reached[i]:
                    active[i] = 0
                    n_active -= 1
                g[i] = ng
            for i in range(nrob):
                d2[i] = nd2[i]
            if any_fail or n_active == 0:
                break
    state[0], state[1], state[2], state[3] = s[0], s[1], s[2], s[3]
    return robot_steps


def setup(seed: int = 1, k: float = 1.0, c: float = 0.5):
    """Sim's constructor for scenario f (4 robots) and Rng(seed): the kernel's arguments
    before the episode count."""
    goal_x, goal_y, nrob = [11, 15, 19, 15], [15, 19, 15, 11], 4
    n_states = G * G * 9
    cell_type = np.zeros(nrob * NCELL, np.uint8)
    cell_base, cell_x, cell_y = (np.zeros(NCELL, np.int32) for _ in range(3))
    for cx in range(-1, G + 1):
        for cy in range(-1, G + 1):
            cell = (cx + 1) * P + cy + 1
            cell_x[cell], cell_y[cell] = cx, cy
            inside = 0 <= cx < G and 0 <= cy < G
            cell_base[cell] = (cx * G + cy) * 9 if inside else 0
            for r in range(nrob):
                t = FREE if inside and not (12 <= cx <= 18 and 12 <= cy <= 18) else FAIL
                for j in range(nrob):
                    if (cx, cy) == (goal_x[j], goal_y[j]):
                        t = OWN if j == r else FAIL
                cell_type[r * NCELL + cell] = t
    delta = (DX * P + DY).astype(np.int32)
    step_len = np.where((DX != 0) & (DY != 0), math.sqrt(2.0), 1.0)
    d2 = np.arange(MAXD2 + 2)
    dcls = np.where(d2 <= 36, 0, np.where(d2 <= 100, 1, 2)).astype(np.uint8)
    pen = 1.0 - np.sqrt(d2) / (30.0 * math.sqrt(2.0))
    shaped = np.stack([-1.0 * k * pen - c, -1.5 * k * pen - c])
    ring = np.array([(x + 1) * P + y + 1 for x in range(G) for y in range(G)
                     if x in (0, G - 1) or y in (0, G - 1)], np.int32)
    state = np.zeros(4, np.uint64)
    z, mask = seed, (1 << 64) - 1
    for i in range(4):   # splitmix64
        z = (z + 0x9E3779B97F4A7C15) & mask
        t = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        t = ((t ^ (t >> 27)) * 0x94D049BB133111EB) & mask
        state[i] = t ^ (t >> 31)
    tables = [np.zeros(nrob * n_states * NA) for _ in range(2)]
    return (*tables, state, cell_type, cell_base, cell_x, cell_y, delta, step_len, dcls,
            shaped, ring, nrob, n_states)


def run_port(episodes: int, every: int) -> tuple[float, int]:
    """Seconds and training robot-steps of one port run (seed 1)."""
    args = setup()
    tic = time.perf_counter()
    steps = train(*args, episodes, every, 1000.0, 0.99, 0.01, 200)
    return time.perf_counter() - tic, steps


def run_reference(binary: Path, episodes: int, every: int) -> tuple[float, int]:
    """Seconds and training robot-steps of one reference run (seed 1, 10 test episodes)."""
    out = subprocess.run([str(binary), "f", "double", str(episodes), str(every), "1", "10",
                          "--steplen", "--truncfail"], check=True, capture_output=True,
                         text=True).stdout
    line = json.loads(out)
    return line["train_seconds"], line["train_robot_steps"]


def run_minibots(episodes: int, every: int, folder: Path) -> float:
    """Training seconds of one-thread ``minibots train`` on the same work."""
    minibots = Path(sys.executable).parent / "minibots"
    subprocess.run([str(minibots), "train", "--config", "configs/scenario_f.yaml",
                    "--out", str(folder), "--overwrite", "--quiet",
                    "--set", "train.runs=1", "--set", f"train.episodes={episodes}",
                    "--set", f"train.epsilon.every={every}", "--set", "eval.episodes=10",
                    "--set", "eval.curve_points=0"],
                   check=True, capture_output=True, env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    return json.loads((folder / "summary.json").read_text())["train_seconds"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1_000_000)
    parser.add_argument("--every", type=int, default=100, help="train.epsilon.every")
    parser.add_argument("--reps", type=int, default=5, help="alternating runs of each")
    args = parser.parse_args()
    binary = _reference_binary()
    if binary is None:
        raise SystemExit(f"needs g++ and {REFERENCE}")
    strict = binary.with_name("reference-no-fma")
    if not strict.exists() or strict.stat().st_mtime < REFERENCE.stat().st_mtime:
        subprocess.run(["g++", "-O3", "-march=native", "-ffp-contract=off", "-std=c++17",
                        "-o", str(strict), str(REFERENCE)], check=True)
    run_port(1000, args.every)   # compile (or load the cache) outside the clock
    _, port_steps = run_port(args.episodes, args.every)
    _, ref_steps = run_reference(strict, args.episodes, args.every)
    print(f"robot-steps: port {port_steps:,}, reference without FMA {ref_steps:,} "
          f"({'the same' if port_steps == ref_steps else 'DIFFERENT: the port is not faithful'})")
    times = {"reference": [], "port": [], "minibots": []}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.reps):
            times["reference"].append(run_reference(binary, args.episodes, args.every)[0])
            times["port"].append(run_port(args.episodes, args.every)[0])
            times["minibots"].append(run_minibots(args.episodes, args.every, Path(tmp) / "run"))
    best_ref, median_ref = min(times["reference"]), statistics.median(times["reference"])
    print(f"scenario f, double Q, {args.episodes:,} episodes, every {args.every}, one thread, "
          f"{args.reps} alternating runs (training seconds; ratio = reference / it)")
    for name, values in times.items():
        best, median = min(values), statistics.median(values)
        print(f"  {name:9s}  best {best:7.3f} s  median {median:7.3f} s  ratio "
              f"{best_ref / best:.2f} (best) {median_ref / median:.2f} (median)")


if __name__ == "__main__":
    main()
