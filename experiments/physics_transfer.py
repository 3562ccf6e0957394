"""Table 2 under the robot's dynamics, run by run (physics.md 9, cell moves).

    python experiments/physics_transfer.py [SCENARIO ...] [--workers 2] [--ode-episodes 20]
    python experiments/physics_transfer.py --pilot SCENARIO RUN EPISODES POINTS

The paper-budget double-Q policies of experiments/results/paper/table2 keep no Q tables, so
each run r of a scenario's cell is trained again alone from the cell's committed config
(bit for bit: its final grid test must equal the committed compact result, else the task
fails) and then tested greedily, on the test starts of its own stream:

    grid                   its final test (eval.episodes, 1000)
    surrogate              the cell-move surrogate, 1000 episodes, motion.zone_check region
    surrogate_nearest      the same episodes under the earlier zone_check nearest_point
    surrogate_synchronous  the same episodes with every move timed alike (departing at
                           once, one duration, no stalls: synchronous_calibration)
    ode                    ode cell moves, --ode-episodes per run (0: not tested), at
                           the default motion.cell_solver (fast: dt 1/60 ms, PGS
                           tolerance 1e-3; the runs of 2026-12-22 made before it: dt 2.5e-5)
    dynamics               for the scenarios of DYNAMICS_EPISODES: the policy trained on
                           under the surrogate (continue_on_surrogate), with its learning
                           curve, then tested under the surrogate and ode as above

A run that metric_readings.py retrained in this checkout is not trained again: its tables
(metric_readings.tables_path) and its final test, checked there to equal the committed
one, are taken from there.

A run writes OUT/<scenario>/run-<r>.json (its rows, seeds, timings, and the commit and
kernels of its latest grid tests) when its grid policy's tests end and again when its
dynamics stage ends. A test whose row the file holds (for ode: with at least
--ode-episodes episodes at today's ode step) is not run again, nor a dynamics stage with
all of its tests, so the computation resumes from the committed files on any machine.
Tasks run on --workers processes of one numba thread each (a run's results do not depend
on it).
`python experiments/transfer_table.py` tabulates the files.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from multiprocessing import get_context
from pathlib import Path

import numpy as np

import script_args

ROOT = Path(__file__).resolve().parent
PAPER = ROOT / "results" / "paper" / "table2" / "cells"
OUT = ROOT / "results" / "physics_transfer" / "runs"
SCENARIOS = ("c", "a", "b", "e", "d", "f")
SURROGATE_EPISODES = 1000
SURROGATE_TESTS = ("surrogate", "surrogate_nearest", "surrogate_synchronous")   # tests_of's
ODE_PURPOSE = 7          # seeding purpose of a run's ode noise streams
DYNAMICS_EPSILON = 0.05  # exploration while a grid policy goes on learning on the surrogate
DYNAMICS_SEED = 1_000_000
# Episodes of training on the surrogate per scenario (where a grid policy loses more than
# 3 points under the dynamics), past the plateau of a pilot's learning curve on the
# surrogate: d's run 0 is within 1 point of its final success from 130,000 episodes on;
# b's run 10, its worst (64.3 %), reaches 96 % at 80,000 and stays at 99-100 % from
# 140,000. f's run 0 (83.2 % as trained on the grid) stays at 58-80 % while it explores
# and rises in the last fifth, without exploration: to 84 % after 3,000,000 episodes, to
# 88-93.5 % from 8,200,000 of 10,000,000 (within 3 points of its end from 8,800,000). The
# pilots' curves: results/physics_transfer/pilots/ (--pilot, 2026-12-24).
DYNAMICS_EPISODES = {"b": 200_000, "d": 200_000, "f": 10_000_000}


def cell(scenario: str) -> Path:
    return PAPER / f"algorithm=double,scenario={scenario}"


def result_path(out: Path, scenario: str, run: int) -> Path:
    return out / scenario / f"run-{run:03d}.json"


def on_surrogate(config, run: int, episodes: int, curve_points: int = 20):
    """The config that continues a grid policy's training under the cell-move surrogate:
    one run of ``episodes`` episodes, exploring at DYNAMICS_EPSILON throughout but the
    last fifth, its learning curve of ``curve_points`` greedy surrogate tests of 1000
    episodes, its stream from seed DYNAMICS_SEED + run."""
    t = config.train
    return replace(
        config, motion=replace(config.motion, model="surrogate"),
        train=replace(t, episodes=episodes, runs=1, seed=DYNAMICS_SEED + run,
                      epsilon=replace(t.epsilon, start=DYNAMICS_EPSILON, decay=1.0)),
        eval=replace(config.eval, curve_points=curve_points, curve_episodes=1000))


def continue_on_surrogate(q, config, run: int, episodes: int, curve_points: int = 20):
    """Train tables q (one run) further under the surrogate (on_surrogate); the result."""
    from minibots.training import train
    from minibots.training.state import start_state

    cfg = on_surrogate(config, run, episodes, curve_points)
    state = start_state(cfg)
    state.q[:] = q
    return train(cfg, resume=state)


def missing(doc: dict, ode_episodes: int, dt_s: float, nearest: bool = True) -> list[str]:
    """The tests of tests_of(config, ode_episodes, nearest) whose rows a run's document
    (nearest) or its dynamics part (not nearest) lacks; an ode row counts only with at
    least ode_episodes episodes at the ode step dt_s."""
    names = list(SURROGATE_TESTS if nearest else SURROGATE_TESTS[:1])
    if ode_episodes:
        names.append("ode")
    ode = doc.get("ode", {})
    return [n for n in names if n not in doc or n == "ode" and not (
        ode["test_episodes"] >= ode_episodes and doc.get("ode_dt_s") == dt_s)]


def ode_step(config) -> float:
    """The step (s) at which ode cell moves integrate for this config."""
    from minibots.motion.cell_solver import cell_robot

    return cell_robot(config).solver.dt_s


def done(path: Path, ode_episodes: int, dynamics: bool) -> bool:
    """Whether a run's file exists with every test of the grid policy and, if asked for
    (and planned for its scenario), the dynamics stage with its tests (missing)."""
    from minibots.config import load_config

    if not path.is_file():
        return False
    doc = json.loads(path.read_text())
    dt_s = ode_step(load_config(cell(doc["scenario"]) / "config.yaml"))
    if (dynamics and doc["scenario"] in DYNAMICS_EPISODES
            and missing(doc.get("dynamics", {}), ode_episodes, dt_s, nearest=False)):
        return False
    return not missing(doc, ode_episodes, dt_s)


def synchronous_calibration(where: Path) -> Path:
    """The shipped move calibration with the moves' timing taken out, written to
    ``where``: every sample departs at once and takes the mean duration of all arrived
    samples, none stalls or passes a side cell; the paths are as drawn. Under it the robots
    of a joint step move in lockstep along straight segments, so what still fails in the
    move is the geometry of the grid's plan, and what fails only under the calibrated
    timing comes from moves that take different times (their turns)."""
    from minibots.motion import move_calibration as mc
    from minibots.motion.move_surrogate import default_calibration

    doc = mc.load(default_calibration())
    arrived = [d for row in doc["situations"].values()
               for d, p in zip(row["duration_s"], row["progress"]) if p >= 1.0]
    duration = float(np.mean(arrived))
    for row in doc["situations"].values():
        n = len(row["duration_s"])
        row.update(duration_s=[duration] * n, depart_s=[0.0] * n, progress=[1.0] * n,
                   side=[0.0] * n)
    where.write_text(mc.dump(doc))
    return where


def tests_of(config, ode_episodes: int, nearest: bool = True) -> dict:
    """The tests of a policy trained for ``config``: name -> (config, episodes); with
    ``nearest`` also the grid policy's readings of the surrogate (the earlier zone rule,
    moves in lockstep)."""
    ode = replace(config, motion=replace(config.motion, model="ode"))
    tests = {"surrogate": (replace(config, motion=replace(config.motion, model="surrogate")),
                           SURROGATE_EPISODES)}
    if nearest:
        tests["surrogate_nearest"] = (replace(config, motion=replace(
            config.motion, model="surrogate", zone_check="nearest_point")),
            SURROGATE_EPISODES)
        lockstep = synchronous_calibration(Path(tempfile.mkdtemp()) / "synchronous.yaml")
        tests["surrogate_synchronous"] = (replace(config, motion=replace(
            config.motion, model="surrogate", calibration=str(lockstep))),
            SURROGATE_EPISODES)
    if ode_episodes:
        tests["ode"] = (ode, ode_episodes)
    return tests


def run_tests(q, tests: dict, master: int, run: int, seconds: dict, prefix: str = "") -> dict:
    """Greedy tests of run ``run``'s tables q from its own test stream (and ode noise
    seed), rows by test name; their wall times into ``seconds``."""
    from minibots import seeding
    from minibots.compact import clean
    from minibots.motion.lockstep import evaluate_motion

    rows = {}
    for name, (cfg, episodes) in tests.items():
        t0 = time.perf_counter()
        rng = seeding.states(master, [run], seeding.TEST)
        noise = seeding.run_seed(master, run, ODE_PURPOSE)
        row = evaluate_motion(q, cfg, cfg.motion.model, episodes, rng, noise)[0]
        seconds[prefix + name] = time.perf_counter() - t0
        rows[name] = clean({**row, "run": run, "test_episodes": episodes})
    return rows


def transfer_run(scenario: str, run: int, ode_episodes: int, dynamics: bool,
                 out: Path) -> dict:
    """Train run ``run`` of the scenario's cell again and test it on every model; with
    ``dynamics`` (and a budget for the scenario) continue it on the surrogate and test
    that policy too. The run's file is written after each of the two parts; a test whose
    row the file already holds is not run again, nor the dynamics part if it has all of
    its own (a stop loses at most the part under way)."""
    import numba

    from minibots import seeding
    from minibots.atomic import write_file
    from minibots.compact import clean
    from minibots.config import load_config
    from minibots.rundir import git_revision

    numba.set_num_threads(1)
    config = load_config(cell(scenario) / "config.yaml")
    master, dt_s = seeding.final_test_seed(config), ode_step(config)
    path = result_path(out, scenario, run)
    doc = json.loads(path.read_text()) if path.is_file() else {}
    budget = DYNAMICS_EPISODES.get(scenario, 0) if dynamics else 0
    q = None
    todo = missing(doc, ode_episodes, dt_s)
    if todo:
        seconds = doc.get("seconds", {})
        q, head = grid_policy(config, scenario, run, seconds)
        if doc.get("ode_dt_s") != dt_s:   # measured at another ode step
            doc.pop("ode", None)
            seconds.pop("ode", None)
        tests = {n: t for n, t in tests_of(config, ode_episodes).items() if n in todo}
        doc = {**doc, **head} | run_tests(q, tests, master, run, seconds)
        doc["seconds"] = seconds
        write_file(path, json.dumps(doc, indent=1) + "\n")
    if budget and missing(doc.get("dynamics", {}), ode_episodes, dt_s, nearest=False):
        seconds = doc["seconds"]
        if q is None:
            q, _ = grid_policy(config, scenario, run, seconds)
        t0 = time.perf_counter()
        more = continue_on_surrogate(q, config, run, budget)
        seconds["dynamics_train"] = time.perf_counter() - t0
        doc["dynamics"] = {
            "git_revision": git_revision(), "ode_dt_s": dt_s,
            "episodes": budget, "epsilon": DYNAMICS_EPSILON, "seed": DYNAMICS_SEED + run,
            "robot_steps": more.robot_steps,
            "curve": [clean(row) for row in more.curve],
            **run_tests(more.q, tests_of(config, ode_episodes, nearest=False), master, run,
                        seconds, "dynamics_")}
        write_file(path, json.dumps(doc, indent=1) + "\n")
    return doc


def grid_policy(config, scenario: str, run: int, seconds: dict):
    """(q, the run document's head) of the run's grid policy: metric_readings.py's tables
    if this checkout has them (retrained_tables), else trained again; its final grid test
    checked against the committed one. The training time goes into ``seconds``."""
    from minibots import compact
    from minibots.kernels import SOURCE_KEY
    from minibots.rundir import git_revision
    from minibots.training import train

    committed = json.loads((cell(scenario) / "runs" / f"run-{run:03d}.json").read_text())
    kept = retrained_tables(scenario, run, committed["test"])
    if kept is None:
        t0 = time.perf_counter()
        result = train(config, runs=[run])
        seconds["train"] = time.perf_counter() - t0
        q, grid = result.q, compact.documents(result)[0]["test"]
    else:
        (q, grid), seconds["train_by_metric_readings"] = kept
    if not compact.same_test(grid, committed["test"]):
        raise RuntimeError(f"{scenario} run {run}: the retrained final test differs from "
                           f"the committed one ({grid} != {committed['test']})")
    return q, {"scenario": scenario, "run": run, "git_revision": git_revision(),
               "kernels": SOURCE_KEY, "train_seed": committed["train_seed"],
               "run_test_seed": committed["run_test_seed"], "grid_equals_committed": True,
               "grid": grid, "ode_dt_s": ode_step(config)}


def retrained_tables(scenario: str, run: int, want: dict):
    """((q, final test), training seconds) of the run as metric_readings.py retrained it
    in this checkout, if its tables are here and its test is the committed one; else None."""
    from minibots.compact import same_test

    from metric_readings import OUT as READINGS, result_path, tables_path

    cell_name = cell(scenario).name
    path, doc_path = tables_path(READINGS, cell_name, run), result_path(READINGS, cell_name, run)
    if not (path.is_file() and doc_path.is_file()):
        return None
    doc = json.loads(doc_path.read_text())
    if doc.get("source") != "retrained" or not same_test(doc["test"], want):
        return None
    return (np.load(path), doc["test"]), doc["train_seconds"]


def pilot(scenario: str, run: int, episodes: int, points: int) -> dict:
    """Run ``run`` of the scenario's cell trained again, then on under the surrogate for
    ``episodes`` with ``points`` learning-curve points: where its curve plateaus is the
    budget DYNAMICS_EPISODES takes."""
    import numba

    from minibots import compact
    from minibots.config import load_config
    from minibots.rundir import git_revision
    from minibots.training import train

    numba.set_num_threads(1)
    config = load_config(cell(scenario) / "config.yaml")
    t0 = time.perf_counter()
    result = train(config, runs=[run])
    t1 = time.perf_counter()
    more = continue_on_surrogate(result.q, config, run, episodes, points)
    return {"scenario": scenario, "run": run, "episodes": episodes, "curve_points": points,
            "git_revision": git_revision(), "train_s": t1 - t0,
            "dynamics_s": time.perf_counter() - t1, "robot_steps": more.robot_steps,
            "curve": [compact.clean(row) for row in more.curve]}


def main(argv: list[str] | None = None) -> None:
    parser = script_args.parser(__doc__)
    parser.add_argument("scenarios", nargs="*", default=list(SCENARIOS),
                        help="scenarios of Table 2 to compute (default: all, c a b e d f)")
    parser.add_argument("--workers", type=int, default=2,
                        help="processes, one numba thread each (default 2)")
    parser.add_argument("--ode-episodes", type=int, default=20,
                        help="ode test episodes per run, 0 for none (default 20, as the "
                             "committed columns)")
    parser.add_argument("--no-dynamics", dest="dynamics", action="store_false",
                        help="skip the training on the surrogate (DYNAMICS_EPISODES)")
    parser.add_argument("--out", type=Path, default=OUT,
                        help="directory of the run files (default results/physics_transfer/runs)")
    parser.add_argument("--pilot", nargs=4, type=str, metavar=("SCENARIO", "RUN", "EPISODES",
                                                               "POINTS"),
                        help="instead: one run's learning curve on the surrogate, written to "
                             "OUT/../pilots/SCENARIO-run-RUN-EPISODES.json")
    args = parser.parse_args(argv)
    from minibots.atomic import write_file

    if args.pilot:
        scenario, run, episodes, points = args.pilot[0], *map(int, args.pilot[1:])
        doc = pilot(scenario, run, episodes, points)
        path = args.out.parent / "pilots" / f"{scenario}-run-{run:03d}-{episodes}.json"
        write_file(path, json.dumps(doc, indent=1) + "\n")
        for row in doc["curve"]:
            print(f"{row['episode']:>10,} episodes: {100 * row['success_rate']:5.1f} %")
        print(f"wrote {path} ({doc['train_s']:.0f} s training, {doc['dynamics_s']:.0f} s on "
              f"the surrogate)")
        return
    tasks = [(s, r) for s in args.scenarios for r in range(20)
             if not done(result_path(args.out, s, r), args.ode_episodes, args.dynamics)]
    print(f"{len(tasks)} runs to do on {args.workers} workers", flush=True)
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(transfer_run, s, r, args.ode_episodes, args.dynamics,
                               args.out): (s, r) for s, r in tasks}
        for k, future in enumerate(as_completed(futures), 1):
            s, r = futures[future]
            try:
                doc = future.result()
            except Exception as exc:   # noqa: BLE001 - report the run and go on
                print(f"[{k}/{len(tasks)}] {s} run {r} FAILED: {exc}", flush=True)
                continue
            spent = " ".join(f"{k2} {v:.0f} s" for k2, v in doc["seconds"].items())
            rates = " ".join(f"{m} {doc[m]['success_rate']:.3f}" for m in
                             ("grid", "surrogate", "surrogate_nearest", "ode") if m in doc)
            if "dynamics" in doc:
                rates += " | on the surrogate: " + " ".join(
                    f"{m} {doc['dynamics'][m]['success_rate']:.3f}" for m in ("surrogate", "ode")
                    if m in doc["dynamics"])
            print(f"[{k}/{len(tasks)}] {s} run {r}: {rates}; {spent}; "
                  f"{(time.perf_counter() - start) / 60:.1f} min in all", flush=True)


if __name__ == "__main__":
    sys.exit(main())
