"""The environments under motion.model surrogate / ode (envs.motion_game.MotionGame): API
conformance, the lockstep kernels' own episodes, arrivals, collisions inside a decision,
continuous poses and seeding."""

import math

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

from gymnasium.utils import seeding as gym_seeding  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import api_test, parallel_api_test  # noqa: E402
from pettingzoo.utils.conversions import parallel_to_aec  # noqa: E402

from minibots.config import from_dict  # noqa: E402
from minibots.envs import MiniBotGymEnv, MiniBotsParallelEnv  # noqa: E402
from minibots.envs.motion_game import MotionGame  # noqa: E402
from minibots.envs.render import COLOURS, BACKGROUND, Canvas  # noqa: E402
from minibots.motion import lockstep  # noqa: E402
from minibots.kernels.motion.slots import MOTION_STAT_COLUMNS, make_slots  # noqa: E402
from minibots.world import build_rules, build_world_for  # noqa: E402
from test_envs import rollout  # noqa: E402  (the grid env tests' seeded rollout)

pytestmark = [pytest.mark.kernel, pytest.mark.fast]

FAST = {"solver": {"dt_s": 5.0e-5}}   # physics.md 5.6: fine for rule tests, 5x cheaper
SURROGATE_A = {"scenario": "a", "motion": {"action": "hold", "model": "surrogate"}}


def test_parallel_api_under_surrogate():
    env = MiniBotsParallelEnv(config=SURROGATE_A)
    assert isinstance(env.game, MotionGame)
    parallel_api_test(env, num_cycles=1000)


@pytest.mark.filterwarnings("ignore:Observation space for each agent probably")
def test_aec_api_continuous_positions_in_their_space():
    env = MiniBotsParallelEnv(config=SURROGATE_A, observe_positions=True)
    api_test(parallel_to_aec(env), num_cycles=300)
    obs, _ = env.reset(seed=1)
    env.step({a: 0 for a in env.agents})
    obs, *_ = env.step({a: 0 for a in env.agents})
    pos = env.game.positions()
    assert obs["robot_1"][:2].tolist() == pos[1].astype(np.float32).tolist()
    assert (pos != np.round(pos)).any()                  # centres, not lattice points


def test_parallel_api_under_ode():
    env = MiniBotsParallelEnv(config={"scenario": "single", "robot": FAST,
                                      "motion": {"action": "hold",
                                                 "model": "ode", "max_decisions": 4}})
    parallel_api_test(env, num_cycles=8)
    # motion.max_decisions is the step limit: -L and terminated (train.truncation fail)
    env.reset(seed=0, options={"starts": [[15, 1]]})
    out = [env.step({"robot_0": 2}) for _ in range(4)]
    assert [o[1]["robot_0"] for o in out] == [-0.5, -0.5, -0.5, -1000.0]
    assert [o[2]["robot_0"] for o in out] == [False, False, False, True]
    assert not any(o[3]["robot_0"] for o in out) and env.agents == []
    assert [o[4]["robot_0"]["time_s"] for o in out] == [2.0, 4.0, 6.0, 8.0]


def test_gymnasium_env_checker_under_surrogate():
    env = MiniBotGymEnv(config={"scenario": "single", "motion": {"action": "hold",
                                                                 "model": "surrogate"}})
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=4)
    assert env.observation_space.contains(obs)
    assert info["state"] == obs[0] * 31 + obs[1]
    assert (info["x_cm"], info["y_cm"]) == tuple(float(v) for v in obs)   # a lattice start
    env = MiniBotGymEnv(config={"scenario": "single", "train": {"truncation": "bootstrap"},
                                "motion": {"action": "hold",
                                           "model": "surrogate", "max_decisions": 3}})
    env.reset(seed=0, options={"start": [15, 1]})
    out = [env.step(2) for _ in range(3)]
    assert [o[1:4] for o in out] == [(-0.5, False, False)] * 2 + [(-0.5, False, True)]


def constant_policy(world, actions):
    """Tables whose greedy action of robot i is actions[i] in every state."""
    q = np.zeros((1, len(actions), world.n_states, 2, 8))
    for i, a in enumerate(actions):
        q[0, i, :, :, a] = 1.0
    return q


# Random starts (robots leave the board), and hand-placed ones from which three robots
# park on their goals and the fourth heads off the board past them.
NEAR_GOALS = [[5, 15], [15, 25], [25, 15], [15, 8]]


@pytest.mark.parametrize("seed, starts, actions", [
    (0, None, [1, 3, 5, 7]), (1, None, [1, 3, 5, 7]),
    (0, NEAR_GOALS, [0, 6, 1, 2]), (1, NEAR_GOALS, [0, 6, 1, 2])])
def test_env_episode_is_the_lockstep_kernels_episode(seed, starts, actions):
    """Fixed headings through the env equal lockstep.play (the evaluation loop, unfused,
    with a Recorder) on tables choosing the same headings, from the same draws: every
    decision's centres and rewards, the failures and arrivals."""
    cfg = from_dict({**SURROGATE_A, "motion": {"action": "hold",
                                               "model": "surrogate", "max_decisions": 300}})
    env = MiniBotsParallelEnv(config=cfg)
    env.reset(seed=seed, options={"starts": starts})
    trace_x, trace_y, trace_r = [env.game.positions()[:, 0]], [env.game.positions()[:, 1]], []
    causes, ended_at = {}, {}
    while env.agents:
        _, rewards, terms, truncs, infos = env.step({a: actions[int(a[6:])] for a in env.agents})
        pos = env.game.positions()
        trace_x.append(pos[:, 0])
        trace_y.append(pos[:, 1])
        trace_r.append([rewards.get(f"robot_{i}", 0.0) for i in range(4)])
        for a in rewards:
            if terms[a] or truncs[a]:
                causes[a], ended_at[a] = infos[a]["failure"], len(trace_r)
    # The same episode straight from the kernels: reset's draws replayed.
    generator, _ = gym_seeding.np_random(seed)
    rng = generator.integers(0, 2**64, size=(1, 4), dtype=np.uint64, endpoint=False)
    mover_seed = int(generator.integers(0, 2**63))
    world = build_world_for(cfg)
    rules = lockstep.motion_rules(build_rules(cfg), cfg)
    shape = (1, 1, 4)
    slots = make_slots(*shape)
    if starts is not None:
        slots.xi[0, 0], slots.yi[0, 0] = np.array(starts).T
        slots.given_start[:] = True
    recorder = lockstep.Recorder(1, 4, 1)
    lockstep.play(constant_policy(world, actions), rng, world, rules, lockstep.geometry(cfg),
                  lockstep.make_mover(cfg, "surrogate", shape, mover_seed), slots, 1, False,
                  np.zeros((1, 3), np.int64), np.zeros((1, len(MOTION_STAT_COLUMNS))),
                  lockstep.checks_per_decision(cfg), recorder=recorder)
    rec = vars(recorder.recording())
    steps = int(rec["steps"][0, 0])
    assert len(trace_r) == steps > 5
    np.testing.assert_array_equal(np.array(trace_x), rec["xs"][0, 0, :steps + 1])
    np.testing.assert_array_equal(np.array(trace_y), rec["ys"][0, 0, :steps + 1])
    np.testing.assert_array_equal(np.array(trace_r), rec["rewards"][0, 0, :steps])
    from minibots.kernels.grid import CAUSES

    for i in range(4):
        flags = int(rec["robot_flags"][0, 0, i])
        assert causes[f"robot_{i}"] == [name for name, bit in CAUSES if flags & bit]
        arrival = int(rec["arrival"][0, 0, i])
        assert ended_at[f"robot_{i}"] == (arrival if arrival >= 0 else steps)
    assert rec["flags"][0, 0] != 0 and (rec["arrival"][0, 0] >= 0).any() == (starts is not None)


@pytest.mark.parametrize("model", ["surrogate", "ode"])
def test_a_single_robot_driven_at_its_goal_reaches_it(model):
    """From (15, 0) facing +y, heading +y every decision: -c per decision, then L when the
    nearest lattice point is the goal (15, 11), i.e. 10.5 cm up; drawn at its centre."""
    env = MiniBotGymEnv(config={"scenario": "single", "robot": FAST,
                                "motion": {"action": "hold",
                                           "model": model, "initial_heading": 90}},
                        render_mode="rgb_array")
    obs, info = env.reset(seed=0, options={"start": [15, 0]})
    assert obs.tolist() == [15, 0] and info["psi_rad"] == pytest.approx(math.pi / 2)
    rewards = []
    term = trunc = False
    while not (term or trunc):
        obs, reward, term, trunc, info = env.step(2)
        rewards.append(reward)
    assert term and not trunc and info["failure"] == []
    assert rewards[-1] == 1000.0 and set(rewards[:-1]) == {-0.5}
    assert obs.tolist() == [15, 11] and info["position"] == (15, 11)
    assert 32 <= len(rewards) <= 40                     # about 3 mm per 2-s decision
    assert info["time_s"] == 2.0 * len(rewards)
    assert 10.5 <= info["y_cm"] < 10.6 and abs(info["x_cm"] - 15.0) < 0.5
    # The parked robot's pale disc is centred on its continuous centre, not on (15, 11).
    img = env.render()
    pale = (0.5 * COLOURS[0].astype(float) + 0.5 * BACKGROUND).astype(np.uint8)
    rows, cols = np.nonzero((img == pale).all(axis=2))
    canvas = Canvas(31)
    row, col = canvas._px(info["x_cm"], info["y_cm"])
    assert abs(rows.mean() - row) < 1.0 and abs(cols.mean() - col) < 1.0
    assert abs(rows.mean() - canvas._px(15, 11)[0]) > 3.0


def test_two_robots_driven_at_each_other_collide_inside_a_decision():
    """Under surrogate, robot 0 heads +x at robot 1, which turns to -x: both fail with a
    collision found at a check inside a decision (centres just under 5 cm apart, where a
    check only at decision ends would let them overlap by up to a decision's travel)."""
    env = MiniBotsParallelEnv(config={
        "scenario": {"name": "pair", "goals": [[2, 2], [28, 2]],
                     "starts": [{"x": 9, "y": 25}, {"x": 15, "y": 25}]},
        "motion": {"action": "hold", "model": "surrogate", "initial_heading": 0}})
    env.reset(seed=0)
    gaps = [math.dist(*env.game.positions())]
    while env.agents:
        _, rewards, terms, _, infos = env.step({"robot_0": 0, "robot_1": 4})
        gaps.append(math.dist(*env.game.positions()))
    assert [infos[a]["failure"] for a in ("robot_0", "robot_1")] == [["collision"]] * 2
    assert rewards == {"robot_0": -1000.0, "robot_1": -1000.0} and all(terms.values())
    assert len(gaps) == 5 and 5.0 - 0.01 < gaps[-1] <= 5.0 < gaps[-2]
    # about 3 mm closer per decision, the last decision cut short well before its end
    closing = -np.diff(gaps)
    assert (0.25 < closing[:-1]).all() and closing[-1] < 0.5 * closing[-2]
    assert infos["robot_0"]["time_s"] == 8.0


def test_seeded_rollouts_are_identical():
    config = {**SURROGATE_A, "motion": {"action": "hold",
                                        "model": "surrogate", "max_decisions": 80},
              "train": {"truncation": "bootstrap"}}
    one = rollout(MiniBotsParallelEnv(config=config), seed=11, episodes=3)
    two = rollout(MiniBotsParallelEnv(config=config), seed=11, episodes=3)
    other = rollout(MiniBotsParallelEnv(config=config), seed=12, episodes=3)
    assert one == two
    assert one != other
    assert len(one) > 30
