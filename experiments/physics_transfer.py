"""Table 2 under the robot's dynamics, run by run (physics.md 9, cell moves).

    python experiments/physics_transfer.py [SCENARIO ...] [--workers 2] [--ode-episodes 5]

The paper-budget double-Q policies of experiments/results/paper/table2 keep no Q tables, so
each run r of a scenario's cell is trained again alone from the cell's committed config
(bit for bit: its final grid test must equal the committed compact result, else the task
fails) and then tested greedily, on the test starts of its own stream:

    grid                   its final test (eval.episodes, 1000)
    surrogate              the cell-move surrogate, 1000 episodes, motion.zone_check region
    surrogate_nearest      the same episodes under the earlier zone_check nearest_point
    ode                    ode cell moves, --ode-episodes per run (0: not tested),
                           robot.solver.dt_s 2.5e-5

Each finished run writes OUT/<scenario>/run-<r>.json (its rows, seeds, timings, commit);
runs whose file exists (with at least --ode-episodes ode episodes) are skipped, so the
computation resumes from the committed files on any machine. Tasks run on --workers
processes of one numba thread each (a run's results do not depend on it).
`python experiments/transfer_table.py` tabulates the files.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from multiprocessing import get_context
from pathlib import Path

ROOT = Path(__file__).resolve().parent
PAPER = ROOT / "results" / "paper" / "table2" / "cells"
OUT = ROOT / "results" / "physics_transfer" / "runs"
SCENARIOS = ("c", "a", "b", "e", "d", "f")
SURROGATE_EPISODES = 1000
ODE_DT_S = 2.5e-5        # speeds within 0.5 % of dt 1e-5; the move calibration's dt
ODE_PURPOSE = 7          # seeding purpose of a run's ode noise streams


def cell(scenario: str) -> Path:
    return PAPER / f"algorithm=double,scenario={scenario}"


def result_path(out: Path, scenario: str, run: int) -> Path:
    return out / scenario / f"run-{run:03d}.json"


def done(path: Path, ode_episodes: int) -> bool:
    """Whether a run's file exists with at least ode_episodes ode test episodes."""
    if not path.is_file():
        return False
    return json.loads(path.read_text()).get("ode", {}).get("test_episodes", 0) >= ode_episodes


def transfer_run(scenario: str, run: int, ode_episodes: int) -> dict:
    """Train run ``run`` of the scenario's cell again and test it on the three models."""
    import numba

    from minibots import compact, seeding
    from minibots.config import load_config
    from minibots.kernels import SOURCE_KEY
    from minibots.motion.lockstep import evaluate_motion
    from minibots.rundir import git_revision
    from minibots.training import train

    numba.set_num_threads(1)
    config = load_config(cell(scenario) / "config.yaml")
    committed = json.loads((cell(scenario) / "runs" / f"run-{run:03d}.json").read_text())
    seconds = {}
    t0 = time.perf_counter()
    result = train(config, runs=[run])
    seconds["train"] = time.perf_counter() - t0
    grid = compact.documents(result)[0]["test"]
    if grid != committed["test"]:
        raise RuntimeError(f"{scenario} run {run}: the retrained final test differs from "
                           f"the committed one ({grid} != {committed['test']})")
    master = seeding.final_test_seed(config)
    doc = {"scenario": scenario, "run": run, "git_revision": git_revision(),
           "kernels": SOURCE_KEY, "train_seed": committed["train_seed"],
           "run_test_seed": committed["run_test_seed"], "grid_equals_committed": True,
           "grid": grid}
    ode = replace(config, motion=replace(config.motion, model="ode"),
                  robot=replace(config.robot, solver=replace(config.robot.solver,
                                                             dt_s=ODE_DT_S)))
    tests = {
        "surrogate": (replace(config, motion=replace(config.motion, model="surrogate")),
                      SURROGATE_EPISODES),
        "surrogate_nearest": (replace(config, motion=replace(
            config.motion, model="surrogate", zone_check="nearest_point")),
            SURROGATE_EPISODES),
        **({"ode": (ode, ode_episodes)} if ode_episodes else {}),
    }
    for name, (cfg, episodes) in tests.items():
        t0 = time.perf_counter()
        rng = seeding.states(master, [run], seeding.TEST)
        noise = seeding.run_seed(master, run, ODE_PURPOSE)
        row = evaluate_motion(result.q, cfg, cfg.motion.model, episodes, rng, noise)[0]
        seconds[name] = time.perf_counter() - t0
        doc[name] = compact._clean({**row, "run": run, "test_episodes": episodes})
    doc["seconds"] = seconds
    doc["ode_dt_s"] = ODE_DT_S
    return doc


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="*", default=list(SCENARIOS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--ode-episodes", type=int, default=5)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    tasks = [(s, r) for s in args.scenarios for r in range(20)
             if not done(result_path(args.out, s, r), args.ode_episodes)]
    print(f"{len(tasks)} runs to do on {args.workers} workers", flush=True)
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(transfer_run, s, r, args.ode_episodes): (s, r)
                   for s, r in tasks}
        for k, future in enumerate(as_completed(futures), 1):
            s, r = futures[future]
            try:
                doc = future.result()
            except Exception as exc:   # noqa: BLE001 - report the run and go on
                print(f"[{k}/{len(tasks)}] {s} run {r} FAILED: {exc}", flush=True)
                continue
            path = result_path(args.out, s, r)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(".tmp")
            tmp.write_text(json.dumps(doc, indent=1) + "\n")
            tmp.replace(path)
            spent = " ".join(f"{k2} {v:.0f} s" for k2, v in doc["seconds"].items())
            rates = " ".join(f"{m} {doc[m]['success_rate']:.3f}" for m in
                             ("grid", "surrogate", "surrogate_nearest", "ode") if m in doc)
            print(f"[{k}/{len(tasks)}] {s} run {r}: {rates}; {spent}; "
                  f"{(time.perf_counter() - start) / 60:.1f} min in all", flush=True)


if __name__ == "__main__":
    sys.exit(main())
