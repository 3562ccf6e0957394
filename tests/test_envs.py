"""PettingZoo and Gymnasium interfaces: API conformance, determinism, and the same
transitions as the pure-Python twin of the rules (tests/naive.py)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import api_test, parallel_api_test  # noqa: E402
from pettingzoo.utils.conversions import parallel_to_aec  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))

import naive  # noqa: E402
from minibots.config import from_dict  # noqa: E402
from minibots.envs import MiniBotGymEnv, MiniBotsParallelEnv  # noqa: E402
from minibots.errors import ConfigError  # noqa: E402
from minibots.world import build_rules  # noqa: E402

pytestmark = [pytest.mark.kernel, pytest.mark.fast]

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {
    "a": {"scenario": "a"},
    "f": {"scenario": "f"},
    "f-sequential-bootstrap": {"scenario": "f", "env": {"move_order": "sequential"},
                               "train": {"truncation": "bootstrap", "max_steps": 15}},
}


@pytest.mark.parametrize("name", list(CONFIGS))
def test_parallel_api(name):
    parallel_api_test(MiniBotsParallelEnv(config=CONFIGS[name]), num_cycles=1000)


# api_test suggests Box or Discrete observations; a tabular state is MultiDiscrete.
@pytest.mark.filterwarnings("ignore:Observation space for each agent probably")
@pytest.mark.parametrize("observe_positions", [False, True])
def test_aec_api_observations_in_spaces(observe_positions):
    env = MiniBotsParallelEnv(config={"scenario": "f", "train": {"max_steps": 30}},
                              observe_positions=observe_positions)
    api_test(parallel_to_aec(env), num_cycles=500)


def test_spaces_are_the_same_object_every_call():
    env = MiniBotsParallelEnv(config={"scenario": "a"})
    for agent in env.possible_agents:
        assert env.observation_space(agent) is env.observation_space(agent)
        assert env.action_space(agent) is env.action_space(agent)
    assert list(env.observation_space("robot_0").nvec) == [31, 31, 3, 3]


def rollout(env, seed, episodes=5):
    """Observations, rewards and flags of seeded episodes with seeded random actions."""
    actions_rng = np.random.default_rng(seed)
    trace = []
    for episode in range(episodes):
        obs, infos = env.reset(seed=seed + episode)
        trace.append(({a: o.tolist() for a, o in obs.items()}, infos))
        while env.agents:
            actions = {a: int(actions_rng.integers(8)) for a in env.agents}
            obs, rewards, terms, truncs, infos = env.step(actions)
            trace.append(({a: o.tolist() for a, o in obs.items()}, rewards, terms, truncs, infos))
    return trace


@pytest.mark.parametrize("name", ["f", "f-sequential-bootstrap"])
def test_seeded_rollouts_are_identical(name):
    one = rollout(MiniBotsParallelEnv(config=CONFIGS[name]), seed=11)
    two = rollout(MiniBotsParallelEnv(config=CONFIGS[name]), seed=11)
    other = rollout(MiniBotsParallelEnv(config=CONFIGS[name]), seed=12)
    assert one == two
    assert one != other
    assert len(one) > 10


def goal_seeking(rng, w, x, y, i):
    """Mostly the heading towards robot i's goal, sometimes a random one."""
    if rng.random() < 0.3:
        return int(rng.integers(8))
    dx = int(np.sign(w["goals"][i][0] - x[i]))
    dy = int(np.sign(w["goals"][i][1] - y[i]))
    return naive_headings().index((dx, dy)) if (dx, dy) != (0, 0) else 0


def naive_headings():
    return [naive.heading(a) for a in range(8)]


@pytest.mark.parametrize("name", list(CONFIGS))
def test_transitions_equal_the_naive_twin(name):
    """Starts and every step of goal-seeking episodes against tests/naive.py on the same
    draws: arrivals, parked robots, collisions and every failure cause occur."""
    config = from_dict(CONFIGS[name])
    w, rules = naive.naive_world(config), build_rules(config)
    env = MiniBotsParallelEnv(config=config)
    actions_rng = np.random.default_rng(5)
    steps, arrivals = 0, 0
    for episode in range(60):
        env.reset(seed=episode)
        twin_rng = naive.Xoshiro(env.game.rng)  # state right after reset's draws
        # Redo reset's draws from the state it started with.
        start_rng = naive.Xoshiro(np.random.default_rng(episode).integers(
            0, 2**64, size=4, dtype=np.uint64))
        x, y = naive.draw_starts(w, start_rng)
        assert start_rng.state().tolist() == twin_rng.state().tolist()
        n = len(x)
        parked, g, order = [False] * n, [0] * n, list(range(n))
        d2 = naive.nearest_d2(w, rules, x, y, parked)
        assert [env.game.observation(i).tolist() for i in range(n)] == [
            [x[i], y[i], naive.dist_class(d2[i]), 1] for i in range(n)]
        for t in range(config.train.max_steps):
            live = list(env.agents)
            actions = {a: goal_seeking(actions_rng, w, x, y, int(a.split("_")[1])) for a in live}
            joint = [actions.get(f"robot_{i}", 0) for i in range(n)]
            if rules.sequential:
                for k in range(n - 1, 0, -1):
                    j = twin_rng.below(k + 1)
                    order[k], order[j] = order[j], order[k]
            nx, ny, fail, arrived, d2n, gn, _, reward, any_fail = naive.naive_joint_step(
                w, rules, x, y, parked, d2, g, joint, order)
            obs, rewards, terms, truncs, infos = env.step(actions)
            steps += 1
            last = t == config.train.max_steps - 1
            for a in live:
                i = int(a.split("_")[1])
                ends = any_fail or arrived[i]
                r = reward[i]
                if last and not ends and config.train.truncation == "fail":
                    r, ends = -config.reward.L, True
                assert rewards[a] == r
                assert terms[a] == ends
                assert truncs[a] == (last and not ends)
                assert infos[a]["position"] == (nx[i], ny[i])
                assert bool(infos[a]["failure"]) == bool(fail[i])
                if 0 <= nx[i] <= w["board_cm"] and 0 <= ny[i] <= w["board_cm"]:
                    assert obs[a].tolist() == [nx[i], ny[i], naive.dist_class(d2n[i]), gn[i] + 1]
                    assert infos[a]["state"] == naive.encode(w, nx[i], ny[i], d2n[i], gn[i])
                g[i] = gn[i]
                arrivals += arrived[i]
            x, y, d2 = nx, ny, d2n
            parked = [parked[i] or arrived[i] for i in range(n)]
            if not env.agents:
                break
    assert steps > 200 and arrivals >= 3


def test_hand_placed_starts_arrivals_and_a_collision_with_a_parked_robot():
    env = MiniBotsParallelEnv(config={"scenario": "a"})
    obs, infos = env.reset(options={"starts": [[10, 15], [15, 20], [20, 15], [15, 10]]})
    # robot_0 and robot_3 are sqrt(50) = 7.07 cm apart: medium; gradient sign 0.
    assert obs["robot_0"].tolist() == [10, 15, 1, 1]
    assert infos["robot_0"]["state"] == ((10 * 31 + 15) * 3 + 1) * 3 + 1
    # Robots 0, 1, 2 step onto their goals; robot 3 steps left to (14, 10), 5.83 cm
    # from robot 0: near, and the distance shrank (gradient -1).
    obs, rewards, terms, _, infos = env.step({"robot_0": 0, "robot_1": 6, "robot_2": 4,
                                              "robot_3": 4})
    assert [rewards[f"robot_{i}"] for i in range(3)] == [1000.0] * 3
    assert obs["robot_3"].tolist() == [14, 10, 0, 0]
    closeness = 1 - np.sqrt(34.0) / (30 * np.sqrt(2.0))
    assert rewards["robot_3"] == -(1.5 * 1.0 * closeness + 0.5)
    assert infos["robot_3"]["failure"] == [] and not terms["robot_3"]
    assert env.agents == ["robot_3"]
    # Up to (14, 11): exactly 5 cm from the parked robot 0, a collision.
    _, rewards, terms, _, infos = env.step({"robot_3": 2})
    assert infos["robot_3"]["failure"] == ["collision"] and rewards["robot_3"] == -1000.0
    assert terms["robot_3"] and env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_a_failure_ends_the_episode_for_every_robot():
    env = MiniBotsParallelEnv(config={"scenario": "a"})
    env.reset(options={"starts": [[0, 15], [15, 30], [30, 15], [13, 11]]})
    _, rewards, terms, truncs, infos = env.step({"robot_0": 4, "robot_1": 2, "robot_2": 0,
                                                 "robot_3": 2})
    assert infos["robot_0"]["failure"] == ["off_board"]
    assert infos["robot_3"]["failure"] == ["zone"]
    assert infos["robot_1"]["failure"] == ["off_board"]
    assert infos["robot_2"]["failure"] == ["off_board"]
    assert all(terms.values()) and not any(truncs.values()) and env.agents == []
    env.reset(options={"starts": [[0, 15], [15, 30], [30, 15], [13, 11]]})
    _, rewards, terms, _, infos = env.step({"robot_0": 0, "robot_1": 6, "robot_2": 4,
                                            "robot_3": 2})
    assert [infos[f"robot_{i}"]["failure"] for i in range(4)] == [[], [], [], ["zone"]]
    assert rewards["robot_3"] == -1000.0 and -1000.0 < rewards["robot_0"] < 0
    assert all(terms.values()) and env.agents == []
    with pytest.raises(ValueError, match="starts"):
        env.reset(options={"starts": [[0, 0]]})


def test_rgb_frames():
    env = MiniBotsParallelEnv(config={"scenario": "a"}, render_mode="rgb_array")
    env.reset(seed=3)
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert first.shape[0] == first.shape[1] > 200
    env.step({a: 0 for a in env.agents})
    second = env.render()
    assert (first != second).any()
    colours = {tuple(c) for c in second.reshape(-1, 3)}
    assert len(colours) > 8     # background, grid, zone, four robot colours and rims
    assert MiniBotsParallelEnv(config={"scenario": "a"}).render() is None


def test_gymnasium_env_checker():
    env = MiniBotGymEnv()
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=4)
    assert env.observation_space.contains(obs)
    assert info["state"] == obs[0] * 31 + obs[1]


def test_gymnasium_env_rules():
    env = MiniBotGymEnv(config={"scenario": "single", "reward": {"L": 100, "c": 1}})
    obs, _ = env.reset(options={"start": [15, 9]})
    obs, reward, term, trunc, info = env.step(2)     # +y: (15, 10)
    assert obs.tolist() == [15, 10] and reward == -1.0 and not term
    obs, reward, term, trunc, info = env.step(1)     # +x+y: (16, 11), sqrt(2) cm
    assert reward == -np.sqrt(2.0)
    obs, reward, term, trunc, info = env.step(4)     # -x: (15, 11) is the goal
    assert reward == 100.0 and term and not trunc


def test_gymnasium_env_seeding_and_truncation():
    config = {"scenario": "single", "train": {"max_steps": 3, "truncation": "bootstrap"}}
    one, two = MiniBotGymEnv(config=config), MiniBotGymEnv(config=config)
    assert one.reset(seed=9)[0].tolist() == two.reset(seed=9)[0].tolist()
    starts = {tuple(one.reset(seed=s)[0]) for s in range(20)}
    assert len(starts) > 5
    env = MiniBotGymEnv(config=config)
    env.reset(options={"start": [0, 0]})
    out = [env.step(a) for a in (0, 2, 4)]            # (1,0), (1,1), (0,1): no failure
    assert [o[3] for o in out] == [False, False, True] and not any(o[2] for o in out)


def test_gymnasium_env_rejects_many_robots():
    with pytest.raises(ConfigError, match="one-robot"):
        MiniBotGymEnv(config={"scenario": "a"})


def test_example_trains_through_pettingzoo():
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "independent_q_pettingzoo.py"),
                          "--episodes", "300", "--tests", "5"],
                         capture_output=True, text=True, check=True, timeout=300)
    match = re.search(r"greedy success rate ([\d.]+)% over 5 test episodes", out.stdout)
    assert match, out.stdout


@pytest.mark.slow
def test_example_learns_scenario_a():
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "independent_q_pettingzoo.py"),
                          "--episodes", "3000", "--tests", "100"],
                         capture_output=True, text=True, check=True, timeout=600)
    rate = float(re.search(r"success rate ([\d.]+)%", out.stdout).group(1))
    assert rate >= 90.0
