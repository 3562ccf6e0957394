"""Training throughput benchmark (``minibots bench`` / ``make bench``)."""

from __future__ import annotations

import json
import resource
import shutil
import subprocess
import time
from pathlib import Path
from collections.abc import Iterator

from .config import Config, from_dict
from .models import GRID, SURROGATE
from .training import TrainResult, train


def _config(scenario: str, algorithm: str, runs: int, episodes: int, every: int,
            motion: str = GRID, action: str = "hold") -> Config:
    """A bench training config; under the surrogate an action holds a heading for one
    decision by default (the first surrogate measurement predates cell moves, so its
    figures stay comparable), or with ``action`` cell is a cell move."""
    return from_dict({"scenario": scenario, "algorithm": algorithm,
                      "motion": {"model": motion, "action": action},
                      "train": {"runs": runs, "episodes": episodes, "epsilon": {"every": every}},
                      "eval": {"curve_points": 0, "episodes": 1}})


def _rates(result: TrainResult) -> tuple[float, float]:
    """(episodes/s, robot-steps/s) of a training, test time excluded."""
    runs = result.config.train.runs
    return (result.episodes_done * runs / result.train_seconds,
            result.robot_steps / result.train_seconds)


# The independent C++ implementation of the grid rules, beside a source checkout.
REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "bench" / "reference.cpp"


def _reference_binary() -> Path | None:
    """reference.cpp built (once per change of it) into the user cache, or None when the
    source or g++ is missing."""
    if not REFERENCE.is_file() or shutil.which("g++") is None:
        return None
    binary = Path.home() / ".cache" / "minibots-reference" / "reference"
    if not binary.exists() or binary.stat().st_mtime < REFERENCE.stat().st_mtime:
        binary.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(["g++", "-O3", "-march=native", "-std=c++17", "-o", str(binary),
                        str(REFERENCE)], check=True, capture_output=True)
    return binary


def reference_line(scenario: str, algorithm: str, episodes: int, every: int,
                   minibots_seconds: float) -> str:
    """The reference's training time on the one-thread work (default reading), as a ratio
    to minibots' (>= 1: minibots is faster), or why it was skipped."""
    binary = _reference_binary()
    if binary is None:
        return f"  reference : skipped (needs g++ and {REFERENCE})"
    if algorithm not in ("single", "double"):
        return f"  reference : skipped (it has no algorithm {algorithm})"
    done = subprocess.run([str(binary), scenario, algorithm, str(episodes), str(every), "1",
                           "10", "--steplen", "--truncfail"], capture_output=True, text=True)
    if done.returncode != 0:
        return f"  reference : skipped ({done.stderr.strip() or 'it failed'})"
    seconds = json.loads(done.stdout)["train_seconds"]
    return (f"  reference : {episodes / seconds:>10,.0f} episodes/s, one thread, the same "
            f"work; ratio reference/minibots training time = {seconds / minibots_seconds:.2f}")


def run_bench(scenario: str, algorithm: str, runs: int, episodes: int, every: int,
              single_episodes: int, surrogate_episodes: int = 0) -> Iterator[str]:
    """Yield report lines: aggregate throughput on all cores, then one run on one thread,
    then (surrogate_episodes > 0) training under motion.model surrogate on all cores, the
    same runs with the schedule scaled to its budget; its robot-steps are decisions."""
    import numba

    measured = _config(scenario, algorithm, runs, episodes, every)  # validates the options
    threads = numba.get_num_threads()
    yield (f"scenario {scenario}, {algorithm} Q, {runs} runs x {episodes:,} episodes, "
           f"epsilon.every {every}, {threads} threads")
    tic = time.perf_counter()
    train(_config(scenario, algorithm, 1, 10, 1))  # compile, or load the cached kernels
    yield f"  kernels ready in {time.perf_counter() - tic:.1f} s"
    result = train(measured)
    eps, steps = _rates(result)
    yield (f"  all cores : {eps:>10,.0f} episodes/s {steps / 1e6:7.1f} M robot-steps/s "
           f"({result.train_seconds:.1f} s training)")
    if single_episodes:
        scaled_every = max(1, round(every * single_episodes / episodes))
        numba.set_num_threads(1)
        try:
            one = train(_config(scenario, algorithm, 1, single_episodes, scaled_every))
        finally:
            numba.set_num_threads(threads)
        eps1, steps1 = _rates(one)
        yield (f"  one thread: {eps1:>10,.0f} episodes/s {steps1 / 1e6:7.1f} M robot-steps/s "
               f"(1 run x {single_episodes:,} episodes, epsilon.every {scaled_every})")
        yield reference_line(scenario, algorithm, single_episodes, scaled_every,
                             one.train_seconds)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    yield (f"  tables {result.q.nbytes / 2**20:.0f} MB, peak resident memory {peak_mb:.0f} MB "
           f"(grid training)")
    if surrogate_episodes:
        scaled_every = max(1, round(every * surrogate_episodes / episodes))
        train(_config(scenario, algorithm, 1, 2, 1, SURROGATE))   # compile or load
        motion = train(_config(scenario, algorithm, runs, surrogate_episodes, scaled_every,
                               SURROGATE))
        eps_m, steps_m = _rates(motion)
        yield (f"  surrogate : {eps_m:>10,.0f} episodes/s {steps_m / 1e6:7.1f} M robot-steps/s "
               f"({runs} runs x {surrogate_episodes:,} episodes, epsilon.every {scaled_every}, "
               f"{motion.robot_steps / (motion.episodes_done * runs):.0f} robot-decisions per "
               f"episode; {steps_m / steps:.2f}x the grid's robot-steps/s)")
        train(_config(scenario, algorithm, 1, 2, 1, SURROGATE, "cell"))
        cells = train(_config(scenario, algorithm, runs, surrogate_episodes, scaled_every,
                              SURROGATE, "cell"))
        eps_c, steps_c = _rates(cells)
        yield (f"  cell moves: {eps_c:>10,.0f} episodes/s {steps_c / 1e6:7.2f} M robot-moves/s "
               f"(the surrogate of cell moves, the same work; {steps_c / steps:.3f}x the "
               f"grid's robot-steps/s)")
