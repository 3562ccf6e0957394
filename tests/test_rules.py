"""Exact expected values of the MDP rules: states, distance classes, rewards, schedule."""

import math

import numpy as np
import pytest

from minibots.config import from_dict
from minibots.kernels.grid import (COLLISION, IN_ZONE, OFF_BOARD, ON_OTHER_GOAL,
                                   encode_state, epsilon_at, joint_step, pair_distances)
from minibots.world import build_rules, build_world_for

pytestmark = pytest.mark.unit

D = 30 * math.sqrt(2)  # the board diagonal of the shaped reward

# Two robots: robot 0 heads for (11, 15), robot 1 for (19, 15).
PAIR = {"name": "pair", "goals": [[11, 15], [19, 15]], "starts": "perimeter"}


def setup(scenario=PAIR, **sections):
    cfg = from_dict({"scenario": scenario, **sections})
    return build_world_for(cfg), build_rules(cfg)


def step(world, rules, xs, ys, actions, parked=None, d2_old=None, g_old=None, order=None):
    """Run the kernel's joint step on hand-placed robots; returns its outputs as a dict."""
    n = len(xs)
    x, y = np.array(xs, np.int64), np.array(ys, np.int64)
    parked = np.array(parked or [False] * n)
    if d2_old is None:
        d2_old = np.zeros(n, np.int64)
        pair_distances(world, rules, x, y, parked, d2_old, np.zeros(n, np.int64), False)
    out = {k: np.zeros(n, np.int64) for k in ("new_x", "new_y", "fail", "d2_new", "g_new")}
    out["arrived"] = np.zeros(n, bool)
    out["step_len"], out["reward"] = np.zeros(n), np.zeros(n)
    out["any_fail"] = joint_step(
        world, rules, x, y, parked, np.asarray(d2_old, np.int64),
        np.array(g_old or [0] * n, np.int64), np.array(actions, np.int64),
        np.array(order or list(range(n)), np.int64), out["new_x"], out["new_y"], out["fail"],
        out["arrived"], out["d2_new"], out["g_new"], out["step_len"], out["reward"])
    return out


# Headings: 0 = +x, 1 = +x+y, 2 = +y, 3 = -x+y, 4 = -x, 5 = -x-y, 6 = -y, 7 = +x-y.
E, NE, N, NW, W, SW, S, SE = range(8)


def test_state_index_of_hand_placed_robots():
    world, rules = setup()
    # s = ((x * 31 + y) * 3 + distance class) * 3 + (g + 1)
    assert encode_state(world, 3, 4, 36, -1) == ((3 * 31 + 4) * 3 + 0) * 3 + 0 == 873
    assert encode_state(world, 3, 4, 37, 0) == ((3 * 31 + 4) * 3 + 1) * 3 + 1 == 877
    assert encode_state(world, 30, 30, 101, 1) == 8648 == world.n_states - 1
    assert world.n_states == 31 * 31 * 3 * 3 == 8649
    single, _ = setup("single")
    assert single.n_states == 961
    assert encode_state(single, 3, 4, single.no_neighbour, 0) == 3 * 31 + 4


def test_distance_classes_at_the_boundaries():
    world, _ = setup()
    near, medium, far = 0, 1, 2
    assert world.dist_class[26] == near        # just over 5 cm
    assert world.dist_class[36] == near        # exactly 6 cm
    assert world.dist_class[37] == medium      # just over 6 cm
    assert world.dist_class[100] == medium     # exactly 10 cm
    assert world.dist_class[101] == far
    assert world.dist_class[world.no_neighbour] == far


def test_states_after_a_step_see_the_nearest_robot():
    world, rules = setup()
    out = step(world, rules, [0, 8], [0, 0], [E, W])  # 8 cm apart -> 6 cm apart
    assert list(out["d2_new"]) == [36, 36]
    assert list(out["g_new"]) == [-1, -1]
    s0 = encode_state(world, out["new_x"][0], out["new_y"][0], out["d2_new"][0],
                      out["g_new"][0])
    assert s0 == ((1 * 31 + 0) * 3 + 0) * 3 + 0


def test_goal_zone_other_goal_and_off_board_rewards():
    world, rules = setup()
    # Robot 0 steps onto its goal (11, 15); robot 1 steps into the zone at (18, 15).
    out = step(world, rules, [10, 19], [15, 15], [E, W])
    assert out["arrived"][0] and out["fail"][0] == 0 and out["reward"][0] == 1000.0
    assert out["fail"][1] == IN_ZONE and out["reward"][1] == -1000.0
    assert out["any_fail"]
    # Robot 0 steps onto robot 1's goal (19, 15); robot 1 leaves the board.
    out = step(world, rules, [20, 30], [15, 0], [W, S])
    assert out["fail"][0] == ON_OTHER_GOAL and out["reward"][0] == -1000.0
    assert out["fail"][1] == OFF_BOARD and out["reward"][1] == -1000.0
    # With env.goal_obstacles false another robot's goal is a free cell.
    free_world, free_rules = setup(env={"goal_obstacles": False})
    out = step(free_world, free_rules, [20, 0], [15, 0], [W, E])
    assert out["fail"][0] == 0 and not out["any_fail"]


def test_collision_at_exactly_five_cm_fails_both():
    world, rules = setup()
    out = step(world, rules, [0, 7], [0, 0], [E, W])        # end 5 cm apart
    assert list(out["fail"]) == [COLLISION, COLLISION]
    assert list(out["reward"]) == [-1000.0, -1000.0]
    out = step(world, rules, [0, 7], [0, 1], [E, W])        # end sqrt(26) cm apart
    assert list(out["fail"]) == [0, 0]


def test_shaped_reward_with_b_of_one_and_a_half_and_one():
    world, rules = setup(reward={"k": 1.0, "c": 0.5})
    approaching = step(world, rules, [0, 8], [0, 0], [E, W])     # d: 8 -> 6, g = -1
    expected = -(1.5 * 1.0 * (1 - 6 / D) + 0.5)
    assert approaching["reward"] == pytest.approx([expected, expected], rel=1e-15)
    leaving = step(world, rules, [1, 7], [0, 0], [W, E])         # d: 6 -> 8, g = +1
    expected = -(1.0 * 1.0 * (1 - 8 / D) + 0.5)
    assert leaving["reward"] == pytest.approx([expected, expected], rel=1e-15)
    # per_cm: a diagonal step costs sqrt(2) times as much; per_step does not scale.
    diag = step(world, rules, [0, 20], [0, 0], [NE, W])          # d: 20 -> sqrt(18^2 + 1)
    d = math.sqrt(18 ** 2 + 1)
    assert diag["reward"][0] == pytest.approx(-(1.5 * (1 - d / D) + 0.5) * math.sqrt(2), rel=1e-15)
    literal_world, literal = setup(reward={"step_cost": "per_step"})
    diag = step(literal_world, literal, [0, 20], [0, 0], [NE, W])
    assert diag["reward"][0] == pytest.approx(-(1.5 * (1 - d / D) + 0.5), rel=1e-15)


def test_gradient_old_reading_uses_the_state_sign():
    world, rules = setup(reward={"gradient": "old"})
    out = step(world, rules, [0, 8], [0, 0], [E, W], g_old=[1, 1])  # approaching, old g = +1
    assert out["reward"][0] == pytest.approx(-(1.0 * (1 - 6 / D) + 0.5), rel=1e-15)


def test_parked_robots_count_unless_switched_off():
    world, rules = setup()
    # Robot 1 parked on its goal (19, 15); robot 0 moves from (24, 15) to (23, 15): 4 cm.
    out = step(world, rules, [24, 19], [15, 15], [W, E], parked=[False, True])
    assert out["fail"][0] == COLLISION and out["new_x"][1] == 19 and out["step_len"][1] == 0
    ghost_world, ghost = setup(env={"parked_obstacles": False})
    out = step(ghost_world, ghost, [24, 19], [15, 15], [W, E], parked=[False, True])
    assert out["fail"][0] == 0
    assert out["d2_new"][0] == ghost_world.no_neighbour
    assert out["reward"][0] == pytest.approx(-0.5)   # no moving neighbour: just -c


def test_single_robot_reward_is_minus_c_per_step():
    world, rules = setup("single", reward={"L": 100.0, "c": 1.0, "step_cost": "per_step"})
    out = step(world, rules, [0], [0], [NE])
    assert out["reward"][0] == -1.0
    out = step(world, rules, [12], [11], [N])              # onto the zone corner (12, 12)
    assert out["fail"][0] == IN_ZONE and out["reward"][0] == -100.0


def test_epsilon_schedule_values():
    _, rules = setup(train={"episodes": 25_000_000,
                            "epsilon": {"start": 0.9, "decay": 0.999, "every": 2500,
                                        "explore_fraction": 0.8}})
    assert epsilon_at(rules, 0) == 0.9
    assert epsilon_at(rules, 2499) == 0.9
    assert epsilon_at(rules, 2500) == pytest.approx(0.9 * 0.999, rel=1e-15)
    assert epsilon_at(rules, 7500) == pytest.approx(0.9 * 0.999 ** 3, rel=1e-15)
    assert epsilon_at(rules, 19_999_999) == pytest.approx(0.9 * 0.999 ** 7999, rel=1e-12)
    assert epsilon_at(rules, 20_000_000) == 0.0
    assert epsilon_at(rules, 24_999_999) == 0.0


def test_the_rules_of_a_config_by_hand():
    """build_rules against values written out by hand (independent of build_rules and of
    the twins, which read the same Rules): the defaults, then every reading switch and
    number flipped, so an inverted or swapped switch fails here."""
    defaults = build_rules(from_dict({}))
    assert defaults._asdict() == {
        "k": 1.0, "c": 0.5, "L": 1000.0, "gamma": 0.99, "eta": 0.01, "algorithm": 1,
        "max_steps": 200, "collision_d2": 25, "step_cost_per_cm": True, "gradient_new": True,
        "sequential": False, "parked_obstacles": True, "truncation_fail": True,
        "discount_per_cm": False, "eps_start": 0.9, "eps_decay": 0.999, "eps_every": 2500,
        "explore_end": 20_000_000}
    flipped = build_rules(from_dict({
        "algorithm": "single",
        "reward": {"k": 5, "c": 2, "L": 100, "step_cost": "per_step", "gradient": "old"},
        "train": {"episodes": 1000, "gamma": 0.9, "eta": 0.1, "max_steps": 50,
                  "truncation": "bootstrap", "discount": "per_cm",
                  "epsilon": {"start": 0.5, "decay": 0.99, "every": 10,
                              "explore_fraction": 0.5}},
        "env": {"move_order": "sequential", "parked_obstacles": False}}))
    assert flipped._asdict() == {
        "k": 5.0, "c": 2.0, "L": 100.0, "gamma": 0.9, "eta": 0.1, "algorithm": 0,
        "max_steps": 50, "collision_d2": 25, "step_cost_per_cm": False, "gradient_new": False,
        "sequential": True, "parked_obstacles": False, "truncation_fail": False,
        "discount_per_cm": True, "eps_start": 0.5, "eps_decay": 0.99, "eps_every": 10,
        "explore_end": 500}
    assert build_rules(from_dict({"algorithm": "double_paper"})).algorithm == 2
