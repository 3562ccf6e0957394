"""Instruction profile of the grid training kernel: where its instructions per robot-step go.

Runs the serial training kernel that ``minibots train`` uses (``learning.train_run_for``;
scenario f, double Q by default; 1 run, one thread) under valgrind's callgrind, then maps
the per-instruction counts onto a disassembly of the jitted function (numba's code has no
symbols, so the script dumps the machine code and its address from inside the profiled
process). Prints the instructions and branch mispredictions per robot-step in the kernel,
a few overhead classes (negative-index wraparound fixes, multiplies by runtime strides,
stack traffic from spilled registers), the costliest straight-line blocks and the most
mispredicted branches.

usage (repository root, after make install; needs valgrind and objdump):
    .venv/bin/python benchmarks/profile_grid.py [--episodes 20000] [--every 2] [--top 20]
                                                [--scenario f] [--algorithm double]
                                                [--set KEY=VALUE ...]
The kernel is compiled natively first (valgrind's emulated CPU would change the target, so
both runs pin the host CPU name and features), in a private cache under the output folder.
"""

import argparse
import ctypes
import os
import re
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

CODE_BYTES = 1 << 15


def _readable(address: int) -> int:
    """How many of the CODE_BYTES from address lie in its memory mapping (/proc/self/maps),
    so the dump never reads past the JIT's pages."""
    for line in open("/proc/self/maps"):
        lo, hi = (int(v, 16) for v in line.split()[0].split("-"))
        if lo <= address < hi:
            return min(CODE_BYTES, hi - address)
    raise SystemExit(f"{address:#x} is in no mapping of this process")


def run_kernel(out: Path, episodes: int, every: int, scenario: str, algorithm: str,
               overrides: list[str]) -> None:
    """Inside the (profiled) process: dump the kernel's code and address, then train."""
    import numpy as np

    from minibots.bench import _config
    from minibots.config import apply_overrides, from_dict, to_dict
    from minibots.kernels import learning
    from minibots.training import start_state
    from minibots.world import build_rules, build_world_for

    cfg = _config(scenario, algorithm, 1, max(episodes, 10), every)
    cfg = from_dict(apply_overrides(to_dict(cfg), overrides))
    state = start_state(cfg)
    world, rules = build_world_for(cfg), build_rules(cfg)
    counters = np.zeros(3, np.int64)
    kernel = learning.train_run_for(state.q.shape[1])
    kernel(state.q[0], state.rng[0], world, rules, 0, 0, counters)
    overload = next(iter(kernel.overloads.values()))
    address = overload.library.get_pointer_to_function(overload.fndesc.llvm_func_name)
    (out / "code.bin").write_bytes(ctypes.string_at(address, _readable(address)))
    kernel(state.q[0], state.rng[0], world, rules, 0, episodes, counters)
    (out / "kernel.txt").write_text(f"{address:#x} {counters[0]}\n")


def self_costs(callgrind_out: Path, lo: int, hi: int) -> tuple[Counter, Counter]:
    """Instructions executed, and conditional branches mispredicted, at each address in
    [lo, hi) (callgrind with --dump-instr=yes --branch-sim=yes: events Ir Bc Bcm Bi Bim)."""
    costs: Counter = Counter()
    mispredicts: Counter = Counter()
    position = 0
    skip = False
    with open(callgrind_out) as f:
        for line in f:
            if line.startswith("calls="):
                skip = True       # the next cost line is the call's inclusive cost
                continue
            if not line or line[0] not in "0123456789+-*":
                continue
            fields = line.split()
            p = fields[0]
            if p.startswith("0x"):
                position = int(p, 16)
            elif p[0] in "+-":
                position += int(p)
            if skip:
                skip = False
                continue
            if lo <= position < hi and len(fields) > 2:
                costs[position] += int(fields[2])
                if len(fields) > 4:
                    mispredicts[position] += int(fields[4])
    return costs, mispredicts


CLASSES = {
    "sign shifts, mostly negative-index fixes":
        lambda op, args: op == "sar" and args.startswith("$0x3f"),
    "multiply (imul)": lambda op, args: op == "imul",
    "... by a stride spilled to the stack": lambda op, args: op == "imul" and "(%rsp)" in args,
    "load from the stack": lambda op, args: op.startswith("mov") and "(%rsp)," in args,
    "store to the stack": lambda op, args: op.startswith("mov") and args.endswith("(%rsp)"),
    "branch": lambda op, args: op.startswith("j"),
}


def report(out: Path, top: int) -> None:
    address, robot_steps = (int(v, 0) for v in (out / "kernel.txt").read_text().split())
    size = (out / "code.bin").stat().st_size
    costs, mispredicts = self_costs(out / "callgrind.out", address, address + size)
    listing = subprocess.run(
        ["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", f"--adjust-vma={address:#x}",
         str(out / "code.bin")], check=True, capture_output=True, text=True).stdout
    rows = []
    for line in listing.splitlines():
        m = re.match(r"\s*([0-9a-f]+):\t[^\t]*\t(\S+)\s*(.*)", line)
        if m:
            a = int(m.group(1), 16)
            rows.append((a, costs.get(a, 0) / robot_steps, m.group(2), m.group(3)))
    total = sum(r[1] for r in rows)
    missed = sum(mispredicts.values()) / robot_steps
    print(f"{robot_steps:,} robot-steps; per robot-step in the kernel: {total:.0f} "
          f"instructions, {missed:.2f} mispredicted conditional branches (callgrind's "
          f"simple predictor; a real one misses fewer loop exits)")
    for name, test in CLASSES.items():
        print(f"  {name:40s} {sum(c for _, c, op, args in rows if test(op, args)):6.1f}")
    with open(out / "annotated.txt", "w") as f:
        for a, c, op, args in rows:
            f.write(f"{a:#x} {c:7.3f}  {op} {args}\n")
    # Straight-line runs: consecutive instructions executed equally often (basic blocks).
    blocks = []
    for a, c, _op, _args in rows:
        if c > 0 and blocks and abs(blocks[-1][1] - c) < 1e-9:
            blocks[-1][2] += 1
        elif c > 0:
            blocks.append([a, c, 1])
    print(f"the {top} costliest blocks (start, instructions, executions and instructions "
          f"per robot-step; the listing is in annotated.txt):")
    for a, c, n in sorted(blocks, key=lambda b: -b[1] * b[2])[:top]:
        print(f"  {a:#x} {n:4d} x {c:6.3f} = {n * c:6.1f}")
    print(f"the {top} most mispredicted branches (mispredictions and executions per "
          f"robot-step):")
    text = {a: f"{op} {args}" for a, _, op, args in rows}
    for a, k in mispredicts.most_common(top):
        print(f"  {a:#x} {k / robot_steps:6.3f} of {costs[a] / robot_steps:6.3f}  {text.get(a)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20_000)
    parser.add_argument("--every", type=int, default=2, help="train.epsilon.every")
    parser.add_argument("--top", type=int, default=20)
    parser.add_argument("--scenario", default="f", help="a-f or single")
    parser.add_argument("--algorithm", default="double", help="single, double or double_paper")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        help="a config key, as minibots train --set (e.g. a reading)")
    parser.add_argument("--out", type=Path, help="folder for the dumps (default: a temp dir)")
    parser.add_argument("--inside", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="profile_grid_"))
    out.mkdir(parents=True, exist_ok=True)
    if args.inside:
        run_kernel(out, args.episodes, args.every, args.scenario, args.algorithm,
                   args.overrides)
        return
    from llvmlite import binding

    binding.initialize_native_target()
    env = dict(os.environ, NUMBA_CPU_NAME=binding.get_host_cpu_name(),
               NUMBA_CPU_FEATURES=binding.get_host_cpu_features().flatten(),
               NUMBA_CACHE_DIR=str(out / "numba_cache"), NUMBA_NUM_THREADS="1")
    inside = [sys.executable, __file__, "--inside", "--out", str(out),
              "--scenario", args.scenario, "--algorithm", args.algorithm,
              *(f"--set={o}" for o in args.overrides)]
    subprocess.run(inside + ["--episodes", "0"], check=True, env=env)   # compile natively
    subprocess.run(["valgrind", "--tool=callgrind", "--smc-check=all-non-file",
                    "--cache-sim=no", "--branch-sim=yes", "--dump-instr=yes",
                    f"--callgrind-out-file={out / 'callgrind.out'}", *inside,
                    "--episodes", str(args.episodes), "--every", str(args.every)],
                   check=True, env=env, stderr=subprocess.DEVNULL)
    report(out, args.top)
    print(f"dumps in {out}")


if __name__ == "__main__":
    main()
