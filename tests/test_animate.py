"""minibots plot animate: a tiny trained and evaluated run renders a GIF with one frame per
step of the expected size, frames that differ, a failure frame unlike a success's, PNG
frames, the states the kernels would encode, and clean errors; a surrogate evaluation's
recording renders one frame per decision at the continuous centres."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import invoke_cli, run_cli, sets, write_yaml
from minibots.animation import END_HOLD_S, FPS, FRAME_NAME
from minibots.animation.episode import episode_states, load_episode, outcome, select_episode
from minibots.animation.scene import ANIMATION_SIZE, FAILURE_COLOUR, SUCCESS_COLOUR, frames_for
from minibots import evaluate as ev
from minibots.cli import app
from minibots.plots import DPI, robot_colour
from minibots.recording import RECORDING_FILE, write_recording
from minibots.rules import distance_class
from test_evaluate import FIXED_STARTS, diagonal_first, make_run, off_board

pytestmark = pytest.mark.cli

# A tiny budget that still solves scenario a (about a second of training).
SOLVING = ["train.episodes=20000", "train.runs=2", "train.epsilon.every=4",
           "eval.episodes=50", "eval.curve_points=2"]
PIXELS = (round(ANIMATION_SIZE[0] * DPI), round(ANIMATION_SIZE[1] * DPI))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A trained and evaluated scenario a run, and a hand-built one whose run 0 always
    succeeds in 10 steps and whose run 1 always walks robot 3 off the board at step 2."""
    base = tmp_path_factory.mktemp("animate")
    trained = base / "trained"
    done = invoke_cli("train", "-c", write_yaml(base / "cfg.yaml", {"scenario": "a"}), "-o",
                      trained, "-q", *sets(SOLVING))
    assert done.exit_code == 0, done.output
    done = invoke_cli("evaluate", "--run", trained, "--episodes", 20, "--record", 3, "--out",
                      base / "table.csv")
    assert done.exit_code == 0, done.output
    known = make_run(base / "known", [diagonal_first, off_board], starts=FIXED_STARTS)
    write_recording(ev.evaluate([known], 2, None, 2)[0])
    return {"trained": trained, "known": known}


def invoke(*args):
    return CliRunner().invoke(app, ["plot", "animate", *map(str, args)])


def gif_frames(path: Path) -> tuple[list[np.ndarray], list[int]]:
    """Every frame of a GIF as an RGB array, and each frame's duration (ms)."""
    from PIL import Image, ImageSequence

    with Image.open(path) as im:
        assert im.format == "GIF"
        frames = [(np.asarray(f.convert("RGB")), f.info["duration"])
                  for f in ImageSequence.Iterator(im)]
    return [f for f, _ in frames], [d for _, d in frames]


def colour_pixels(rgb: np.ndarray, colour: str) -> int:
    """Pixels within 12 levels of a colour."""
    from matplotlib.colors import to_rgb

    target = np.array(to_rgb(colour)) * 255
    return int((np.abs(rgb.astype(float) - target).max(axis=2) < 12).sum())


def test_gif_has_a_frame_per_step_of_the_expected_size(runs, tmp_path):
    rec = ev_recording(runs["trained"])
    out = tmp_path / "sub" / "a.gif"  # a missing parent is created
    result = invoke(runs["trained"], "--episode", 1, "--run", 1, "--out", out)
    assert result.exit_code == 0, result.output
    steps = int(rec["steps"][1, 1])
    assert f"wrote {out}" in result.stdout and f"{steps + 1} frames" in result.stdout
    frames, durations = gif_frames(out)
    assert len(frames) == steps + 1                      # step 0 (the start) to the last
    assert all(f.shape == (PIXELS[1], PIXELS[0], 3) for f in frames)
    assert all(not np.array_equal(a, b) for a, b in zip(frames, frames[1:]))
    assert not np.array_equal(frames[0], frames[-1])
    assert durations[:-1] == [200] * steps               # 5 fps
    assert durations[-1] == 200 * round(END_HOLD_S * FPS)   # the end is held
    assert out.stat().st_size < 40_000 * (steps + 1)     # small: shared palette
    for i in range(4):                                   # every robot's colour is drawn
        assert colour_pixels(frames[-1], robot_colour(i)) > 200, f"robot {i + 1}"
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]


def test_failed_episode_ends_on_its_failure(runs, tmp_path):
    ok, bad = tmp_path / "ok.gif", tmp_path / "bad.gif"
    result = invoke(runs["known"], "--run", 0, "--out", ok, "--fps", 10)
    assert result.exit_code == 0, result.output
    assert "success" in result.stdout and "11 frames" in result.stdout
    result = invoke(runs["known"], "--run", 1, "--episode", "first-failure", "--out", bad)
    assert result.exit_code == 0, result.output
    assert "failed at step 2: robot 3: off board" in result.stdout
    good, durations = gif_frames(ok)
    failed, _ = gif_frames(bad)
    assert len(good) == 11 and len(failed) == 3 and durations[0] == 100
    assert not np.array_equal(good[-1], failed[-1])
    # The outcome banner: green on a success, red on the failure; not before the end.
    green, red = SUCCESS_COLOUR, FAILURE_COLOUR
    assert colour_pixels(good[-1], green) > colour_pixels(good[-2], green) + 3000
    assert colour_pixels(failed[-1], red) > colour_pixels(failed[-2], red) + 3000
    assert colour_pixels(failed[-1], green) < 500 < colour_pixels(good[-1], green)
    episode, _ = load_episode(runs["known"], 1, 0)
    assert not episode.success and episode.robot_causes == [[], [], ["off_board"], []]
    assert episode.failed(2).tolist() == [False, False, True, False]
    assert episode.xs[-1, 2] == 31                       # just off the 30 cm board
    rec = episode.rec
    assert select_episode(rec, 0, "first-failure") == (
        1, 0, "no failed episode among the 2 recorded of run 0; showing run 1, episode 0")
    assert select_episode(rec, 1, "first-success") == (
        0, 0, "no successful episode among the 2 recorded of run 1; showing run 0, episode 0")
    assert select_episode(rec, 1, "first-failure") == (1, 0, "")
    assert select_episode(rec, 1, "1") == (1, 1, "")
    rec = {**rec, "flags": rec["flags"][:1], "steps": rec["steps"][:1]}   # run 0 alone
    assert select_episode(rec, 0, "first-failure") == (
        0, 0, "no failed episode among the 2 recorded of any run; showing run 0, episode 0")
    result = invoke(runs["known"], "--run", 1, "--episode", "first-success", "--out", ok)
    assert result.exit_code == 0 and "showing run 0, episode 0" in result.stderr
    assert result.stdout.startswith("run 0, episode 0, 11 frames: success")


def test_frames_writes_one_png_per_frame(runs, tmp_path):
    import matplotlib.image

    frames = tmp_path / "frames"
    result = invoke(runs["known"], "--run", 0, "--frames", frames)   # no --out: PNGs only
    assert result.exit_code == 0, result.output
    names = sorted(p.name for p in frames.iterdir())
    assert names == [FRAME_NAME.format(k) for k in range(11)]
    first = matplotlib.image.imread(frames / names[0])
    assert first.shape[:2] == (PIXELS[1], PIXELS[0])
    assert not np.array_equal(first, matplotlib.image.imread(frames / names[-1]))
    # Rewriting the directory with a shorter episode leaves no stale frames.
    gif = tmp_path / "both.gif"
    assert invoke(runs["known"], "--run", 1, "--frames", frames, "--out",
                  gif).exit_code == 0
    assert len(list(frames.iterdir())) == 3 and len(gif_frames(gif)[0]) == 3
    # A directory holding anything else is refused.
    (frames / "notes.txt").write_text("mine")
    assert_error(invoke(runs["known"], "--frames", frames), "--frames", "notes.txt")
    assert (frames / "notes.txt").exists()


def assert_error(result, *fragments):
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


def test_missing_recording_and_bad_options(runs, tmp_path, monkeypatch):
    out = tmp_path / "x.gif"
    trained_only = tmp_path / "trained_only"
    trained_only.mkdir()
    for name in ("config.yaml", "summary.json", "curve.csv"):
        (trained_only / name).write_bytes((runs["trained"] / name).read_bytes())
    proc = run_cli("plot", "animate", trained_only, "--out", out)  # the console script
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("error: ") and len(proc.stderr.splitlines()) == 1
    assert str(trained_only / RECORDING_FILE) in proc.stderr
    assert f"minibots evaluate --run {trained_only}" in proc.stderr
    known = runs["known"]
    assert_error(invoke(known, "--out", out, "--motion", "surrogate"),
                 "test_episodes_surrogate.npz is missing", "--motion surrogate --record")
    assert_error(invoke(known, "--out", out, "--motion", "ode"), "test_episodes_ode.npz")
    assert_error(invoke(known, "--out", out, "--motion", "walk"), "--motion",
                 "grid, surrogate or ode")
    assert_error(invoke(known, "--out", out, "--episode", 2), "--episode 2",
                 "2 recorded episodes", "--record")
    assert_error(invoke(known, "--out", out, "--episode", "best"), "first-success")
    assert_error(invoke(known, "--out", out, "--run", 2), "--run 2", "runs 0..1")
    assert_error(invoke(known, "--out", tmp_path / "x.png"), ".gif", ".mp4")
    assert_error(invoke(known, "--out", out, "--fps", 0), "--fps")
    assert_error(invoke(known), "--out", "--frames")
    from matplotlib.animation import FFMpegWriter

    monkeypatch.setattr(FFMpegWriter, "isAvailable", classmethod(lambda cls: False))
    assert_error(invoke(known, "--out", tmp_path / "x.mp4"), "x.mp4", "ffmpeg", ".gif")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trained_only"]


def ev_recording(run_dir: Path) -> dict:
    from minibots.recording import load_recording

    return load_recording(run_dir)


def test_states_and_rewards_are_the_kernels(runs):
    """Replaying the recorded moves in the kernels' own game (envs.game.Game) gives, at
    every step, the nearest distance, gradient and reward the panel shows."""
    from minibots.config import load_config
    from minibots.envs.game import Game
    from minibots.kernels.grid import ACTION_DX, ACTION_DY
    from minibots import world
    from minibots.animation import episode as animation_episode

    assert animation_episode.distance_class is world.distance_class   # one copy of the rules
    heading = {(int(dx), int(dy)): a for a, (dx, dy) in enumerate(zip(ACTION_DX, ACTION_DY))}
    checked = 0
    for run_dir in (runs["trained"], runs["known"]):
        game = Game(load_config(run_dir / "config.yaml"))
        rec = ev_recording(run_dir)
        runs_, recorded = rec["steps"].shape
        for r in range(runs_):
            for e in range(recorded):
                ep, _ = load_episode(run_dir, r, e)
                game.reset(np.random.default_rng(0), np.stack([ep.xs[0], ep.ys[0]], 1))
                for t in range(ep.steps + 1):
                    if t:
                        moves = [heading.get((int(ep.xs[t, i] - ep.xs[t - 1, i]),
                                              int(ep.ys[t, i] - ep.ys[t - 1, i])), 0)
                                 for i in range(ep.robots)]
                        step = game.step(np.array(moves))
                        moved = ~ep.parked(t - 1)
                        assert np.allclose(step.reward[moved], ep.rewards[t - 1, moved])
                    b = game.board
                    assert (b.x == ep.xs[t]).all() and (b.y == ep.ys[t]).all()
                    d2 = np.where(b.d2 == game.world.no_neighbour, np.inf, b.d2)
                    assert np.allclose(ep.nearest[t] ** 2, d2), (r, e, t)
                    assert np.array_equal(ep.distance_class[t],
                                          game.world.dist_class[b.d2])
                    assert np.array_equal(ep.gradient[t], b.g), (r, e, t)
                    checked += 1
    assert checked > 30


def test_episode_states_without_parked_obstacles():
    """Two robots: robot 0 parks at step 1; without parked obstacles robot 1 then has no
    neighbour (inf, far) and its gradient is 0 from inf to inf."""
    xs = np.array([[0, 10], [1, 10], [1, 9], [1, 8]])
    ys = np.zeros_like(xs)
    arrival = np.array([1, -1])
    d2, g = episode_states(xs, ys, arrival, parked_obstacles=False)
    assert d2[:, 1].tolist() == [100, 81, np.inf, np.inf]
    assert g[:, 1].tolist() == [0, -1, 1, 0]
    assert g[:, 0].tolist() == [0, -1, -1, -1]          # kept once parked
    d2, g = episode_states(xs, ys, arrival, parked_obstacles=True)
    assert d2[:, 1].tolist() == [100, 81, 64, 49] and g[:, 1].tolist() == [0, -1, -1, -1]
    assert distance_class(np.array([25, 36, 37, 100, 101, np.inf])).tolist() == [
        0, 0, 1, 1, 2, 2]


# ------------------------------------------------------------------ physical motion models

@pytest.fixture(scope="module")
def surrogate_run(tmp_path_factory):
    """A tiny grid-trained scenario a run whose test was recorded under surrogate (2
    episodes of each run, at most 15 decisions each)."""
    from conftest import TINY

    base = tmp_path_factory.mktemp("animate_surrogate")
    run = base / "run"
    done = invoke_cli("train", "-c", write_yaml(base / "cfg.yaml", {"scenario": "a"}), "-o",
                      run, "-q", *sets(TINY))
    assert done.exit_code == 0, done.output
    done = invoke_cli("evaluate", "--run", run, "--motion", "surrogate", "--record", 2,
                      "--episodes", 2, "--out", base / "table.csv", "-q",
                      *sets(["motion.action=hold", "motion.max_decisions=15"]))
    assert done.exit_code == 0, done.output
    return run


def test_surrogate_recording_animates_one_frame_per_decision(surrogate_run, tmp_path):
    rec = ev_recording_of(surrogate_run, "surrogate")
    decisions = int(rec["steps"][0, 1])
    gif, frames = tmp_path / "s.gif", tmp_path / "frames"
    result = invoke(surrogate_run, "--motion", "surrogate", "--episode", 1, "--out", gif,
                    "--frames", frames)
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith(f"run 0, episode 1, {decisions + 1} frames: ")
    images, durations = gif_frames(gif)
    assert len(images) == decisions + 1 and decisions >= 1
    assert durations[-1] == 200 * round(END_HOLD_S * FPS)   # the end is held
    assert sorted(p.name for p in frames.iterdir()) == [FRAME_NAME.format(k)
                                                        for k in range(decisions + 1)]
    for image in (images[0], images[-1]):
        assert image.shape == (PIXELS[1], PIXELS[0], 3)
        assert len(np.unique(image.reshape(-1, 3), axis=0)) > 20       # not blank
        for i in range(4):
            assert colour_pixels(image, robot_colour(i)) > 200, f"robot {i + 1}"
    assert not np.array_equal(images[0], images[-1])
    ep, _ = load_episode(surrogate_run, 0, 1, "surrogate")
    fr = frames_for(ep)
    assert fr.label[0] == f"decision 0 / {decisions}, 0.0 s"
    assert fr.label[-1] == f"decision {decisions} / {decisions}, {2.0 * decisions:.1f} s"
    assert (fr.x[1:] != np.round(fr.x[1:])).any()                   # continuous centres
    np.testing.assert_array_equal(fr.x, rec["xs"][0, 1, :decisions + 1])
    took = f"{decisions} decisions ({2.0 * decisions:.1f} s)"
    assert outcome(ep) == f"success: every robot parked on its goal in {took}" if (
        ep.success) else outcome(ep).startswith(
            f"failed at decision {decisions} ({2.0 * decisions:.1f} s): ")


def test_surrogate_states_and_rewards_are_the_kernels(surrogate_run):
    """Every recorded decision's nearest distances (continuous centres) are the motion
    kernels' own; its rewards are the kernels': L on arrival, -L for a failed robot (and
    at the step limit), 0 when parked, else minus the step cost and proximity term."""
    from minibots.config import load_config
    from minibots.kernels.motion.slots import nearest_d2
    from minibots.world import build_rules, build_world_for

    cfg = load_config(surrogate_run / "config.yaml")
    world, rules = build_world_for(cfg), build_rules(cfg)
    rec = ev_recording_of(surrogate_run, "surrogate")
    checked = 0
    for r in range(2):
        for e in range(2):
            ep, _ = load_episode(surrogate_run, r, e, "surrogate")
            for t in range(ep.steps + 1):
                d2 = np.zeros(ep.robots)
                nearest_d2(world, rules, ep.xs[t], ep.ys[t], ep.parked(t - 1), d2)
                d2 = np.where(d2 == world.no_neighbour, np.inf, d2)
                np.testing.assert_allclose(ep.nearest[t] ** 2, d2, rtol=1e-12)
                if t:
                    reward = ep.rewards[t - 1]
                    failed, before = ep.failed(t), ep.parked(t - 1)
                    arrived = ep.parked(t) & ~before
                    assert (reward[failed] == -1000.0).all()
                    assert (reward[arrived] == 1000.0).all() and (reward[before] == 0).all()
                    rest = reward[~(failed | arrived | before)]
                    if ep.step_limit and t == ep.steps:     # train.truncation: fail
                        assert (rest == -1000.0).all()
                    else:
                        assert ((-1.5 * 1.0 - 0.5 <= rest) & (rest <= -0.5)).all(), rest
                checked += 1
            assert rec["motion"] == "surrogate" and float(rec["decision_s"]) == 2.0
    assert checked > 8


def test_surrogate_animation_reads_files_only(surrogate_run, tmp_path):
    import subprocess
    import sys

    code = f"""
import sys
from pathlib import Path
from minibots import animation
t = Path({str(tmp_path)!r})
animation.animate(Path({str(surrogate_run)!r}), t / "a.gif", motion="surrogate")
print(sorted(m for m in sys.modules if m == "numba" or m.startswith("minibots.kernels")))
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]" and (tmp_path / "a.gif").stat().st_size > 1000
    # a recording without the decision period (written before it was recorded) is refused
    old = tmp_path / "old"
    old.mkdir()
    for name in ("config.yaml", "summary.json", "curve.csv"):
        (old / name).write_bytes((surrogate_run / name).read_bytes())
    arrays = {k: v for k, v in ev_recording_of(surrogate_run, "surrogate").items()
              if k != "decision_s"}
    np.savez(old / "test_episodes_surrogate.npz", **arrays)
    assert_error(invoke(old, "--motion", "surrogate", "--out", tmp_path / "x.gif"),
                 "holds no decision period", "--motion surrogate --record")


def ev_recording_of(run_dir: Path, motion: str) -> dict:
    from minibots.recording import load_recording

    return load_recording(run_dir, motion)
