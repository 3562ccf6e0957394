"""Property tests (Hypothesis): the grid kernels against the pure-Python twin (tests/naive.py).

test_kernels_vs_naive.py checks the joint step on fixed numpy draws of a few scenarios; here
Hypothesis draws everything the step reads: the scenario (every built-in one, a six-robot
one and a small three-robot board), the reading switches (env.move_order, env.parked_obstacles,
env.goal_obstacles, reward.step_cost, reward.gradient) and the reward weights k, c, L,
carried into the kernels' World and Rules by minibots.world as in training; then positions,
parked flags, the previous distance and gradient sign and the actions. A disagreement is
shrunk to a small one. Integers must agree exactly and rewards with ==, for the reason the
twin test gives (both evaluate the same IEEE expression).

Positions reach situations no episode produces (a failure ends the episode): robots off the
board by one cell, in the zone, on a goal, overlapping. The step is a pure function and the
two must agree there too. The one limit is the kernel's own: distances are looked up in
tables sized for centres at most one cell off the board (World.closeness), so a draw whose
step would take a robot two cells off is discarded.
"""

import dataclasses
import functools
import os
import sys
from collections import Counter

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

sys.path.insert(0, os.path.dirname(__file__))

import naive  # noqa: E402
from conftest import HEXA_SCENARIO  # noqa: E402
from test_kernels_vs_naive import (HEADINGS, compare_step, earlier_mover_touches_later,  # noqa: E402
                                   kernel_step)
from minibots.config import builtin_scenarios, from_dict  # noqa: E402
from minibots.kernels import grid  # noqa: E402
from minibots.world import build_rules, build_world_for  # noqa: E402

pytestmark = [pytest.mark.kernel, pytest.mark.fast]

# A small board with three robots: edges, zone and goals are never far (13 x 13 points).
TRIO = {
    "name": "trio", "board_cm": 12, "zone": {"x": [5, 7], "y": [5, 7]},
    "goals": [[3, 6], [9, 6], [6, 11]],
    "starts": [{"x": "1 +- 1", "y": "1 +- 1"}, {"x": "11 +- 1", "y": "1 +- 1"},
               {"x": "1 +- 1", "y": "11 +- 1"}],
    "min_spacing_cm": 0.0,
}
SCENARIOS = {**{name: name for name in builtin_scenarios()}, "hexa": HEXA_SCENARIO,
             "trio": TRIO}

# Fixed examples, no example database: the same draws on every machine and every run.
# deadline=None: the first example compiles the kernels.
SETTINGS = settings(max_examples=300, deadline=None, derandomize=True, database=None)


# ------------------------------------------------------------------- worlds and rules

@functools.cache
def base_config(scenario):
    return from_dict({"scenario": SCENARIOS[scenario]})


@functools.cache
def worlds(scenario, goal_obstacles):
    """The kernels' World and the twin's world dict of a scenario and goal reading."""
    config = base_config(scenario)
    config = dataclasses.replace(
        config, env=dataclasses.replace(config.env, goal_obstacles=goal_obstacles))
    return build_world_for(config), naive.naive_world(config)


def rules_of(scenario, switches):
    """Rules of the base config with the drawn reward and env keys (Config -> Rules as in
    training: minibots.world.build_rules)."""
    config = base_config(scenario)
    reward = {k: switches[k] for k in ("k", "c", "L", "step_cost", "gradient")}
    env = {k: switches[k] for k in ("move_order", "goal_obstacles", "parked_obstacles")}
    config = dataclasses.replace(config, reward=dataclasses.replace(config.reward, **reward),
                                 env=dataclasses.replace(config.env, **env))
    return build_rules(config)


# ------------------------------------------------------------------------ strategies

weights = st.one_of(st.sampled_from([1.0, 0.5, 5.0, 10.0, 0.25, 0.75, 2.0, 3.0, 0.0]),
                    st.floats(0.0, 20.0, allow_nan=False, allow_infinity=False))
switch_sets = st.fixed_dictionaries({
    "move_order": st.sampled_from(["simultaneous", "sequential"]),
    "parked_obstacles": st.booleans(),
    "goal_obstacles": st.booleans(),
    "step_cost": st.sampled_from(["per_cm", "per_step"]),
    "gradient": st.sampled_from(["new", "old"]),
    "k": weights, "c": weights,
    "L": st.sampled_from([1000.0, 100.0, 1.0]),
})


def near(draw, px, py, radius):
    dx = draw(st.integers(-radius, radius))
    dy = draw(st.integers(-radius, radius))
    return px + dx, py + dy


@st.composite
def position(draw, w, i, placed):
    """Robot i's point: anywhere, at an edge (one cell off included), at or in the zone,
    at or next to its own goal or any goal, or near a robot placed before it."""
    top = w["board_cm"]
    kind = draw(st.sampled_from(["anywhere", "edge", "zone", "own goal", "goal", "neighbour"]))
    if kind == "anywhere" or (kind == "neighbour" and not placed):
        px, py = draw(st.integers(0, top)), draw(st.integers(0, top))
    elif kind == "edge":
        along, off = draw(st.integers(0, top)), draw(st.sampled_from([0, -1, 1]))
        side = draw(st.integers(0, 3))
        px, py = [(0 + off, along), (top + off, along), (along, 0 + off), (along, top + off)][side]
    elif kind == "zone":
        zx, zy = [p[0] for p in w["zone"]], [p[1] for p in w["zone"]]
        px = draw(st.integers(min(zx) - 1, max(zx) + 1))
        py = draw(st.integers(min(zy) - 1, max(zy) + 1))
    elif kind == "own goal":
        px, py = near(draw, *w["goals"][i], 1)
    elif kind == "goal":
        px, py = near(draw, *draw(st.sampled_from(w["goals"])), 1)
    else:   # collisions (<= 5 cm), near (<= 6) and medium (<= 10) neighbours
        px, py = near(draw, *draw(st.sampled_from(placed)), 7)
    return min(max(px, -1), top + 1), min(max(py, -1), top + 1)


@st.composite
def step_cases(draw):
    """(scenario, switches, situation); situation = (x, y, parked, d2_old, g_old, actions,
    order) as naive.naive_joint_step and kernel_step take it."""
    scenario = draw(st.sampled_from(list(SCENARIOS)))
    switches = draw(switch_sets)
    _, w = worlds(scenario, switches["goal_obstacles"])
    rules = rules_of(scenario, switches)
    n, top, none = len(w["goals"]), w["board_cm"], w["no_neighbour"]
    parked, points = [], []
    for i in range(n):
        parked.append(draw(st.sampled_from([False, False, True])))
        if parked[i] and draw(st.booleans()):
            points.append(tuple(w["goals"][i]))     # where a parked robot is in an episode
        else:
            points.append(draw(position(w, i, points)))
    x, y = [p[0] for p in points], [p[1] for p in points]
    actual = naive.nearest_d2(w, rules, x, y, parked)
    d2_old = []
    for i in range(n):
        kind = draw(st.sampled_from(["actual", "close", "none", "any"]))
        if kind == "actual":        # as in an episode: g = 0 when the distance is unchanged
            d2_old.append(actual[i])
        elif kind == "close":
            d2_old.append(min(max(actual[i] + draw(st.integers(-3, 3)), 0), none))
        elif kind == "none":
            d2_old.append(none)
        else:
            d2_old.append(draw(st.integers(0, none)))
    g_old = [draw(st.sampled_from([0, -1, 1])) for _ in range(n)]
    actions = []
    for i in range(n):
        a = draw(st.integers(0, 7))
        onto = [(gx - x[i], gy - y[i]) for gx, gy in w["goals"]]   # own goal first
        onto = [step for step in onto if step in HEADINGS]
        if onto and draw(st.booleans()):    # a step onto a goal one cell away
            a = HEADINGS.index(draw(st.sampled_from(onto)))
        actions.append(a)
    order = list(draw(st.permutations(range(n))))
    # The kernel's domain: after the step every centre is at most one cell off the board.
    for i in range(n):
        if not parked[i]:
            dx, dy = HEADINGS[actions[i]]
            assume(-1 <= x[i] + dx <= top + 1 and -1 <= y[i] + dy <= top + 1)
    return scenario, switches, (x, y, parked, d2_old, g_old, actions, order)


# ------------------------------------------------------------------------ joint step

def test_joint_step_matches_twin():
    """Every field of the kernel's joint step equals the twin's: new positions, failure
    flags, arrivals, d2, gradient signs, step lengths, rewards and any_fail."""
    seen = Counter()

    @SETTINGS
    @given(step_cases())
    def check(case):
        scenario, switches, situation = case
        world, w = worlds(scenario, switches["goal_obstacles"])
        rules = rules_of(scenario, switches)
        want = naive.naive_joint_step(w, rules, *situation)
        compare_step(situation, kernel_step(world, rules, *situation), want)

        x, y, parked = situation[:3]
        top = w["board_cm"]
        wfail, warr, wg = want[2], want[3], want[5]
        seen["examples"] += 1
        seen[switches["move_order"]] += 1
        if rules.sequential and earlier_mover_touches_later(w, rules, *situation):
            seen["earlier mover touches a later one"] += 1
        for i in range(len(parked)):
            if not (0 <= x[i] <= top and 0 <= y[i] <= top):
                seen["starts off the board"] += 1
            elif (x[i], y[i]) in w["zone"]:
                seen["starts in the zone"] += 1
            if parked[i]:
                seen["parked"] += 1
                continue
            for name, bit in [("off_board", naive.OFF_BOARD), ("zone", naive.IN_ZONE),
                              ("other_goal", naive.ON_OTHER_GOAL),
                              ("collision", naive.COLLISION)]:
                if wfail[i] & bit:
                    seen[name] += 1
            if warr[i] and not wfail[i]:
                seen["arrives"] += 1
            if not (warr[i] or wfail[i]):
                seen[f"shaped, g = {wg[i]}"] += 1

    check()
    # The strategies do reach every branch of the step (not just the shaped reward).
    assert seen["examples"] >= 250, seen
    for key in ("simultaneous", "sequential", "parked", "off_board", "zone", "other_goal",
                "collision", "arrives", "shaped, g = -1", "shaped, g = 0", "shaped, g = 1",
                "starts off the board", "starts in the zone",
                "earlier mover touches a later one"):
        assert seen[key] >= 5, (key, seen)


# ---------------------------------------------------------------------- state encoding

STATE_SCENARIOS = ["single", "a", "f", "hexa", "trio"]


def state_layout(world):
    """(size, stride, no_neighbour) of a World; stride 9 with neighbours, 1 alone."""
    return world.size, world.state_stride, world.no_neighbour


@st.composite
def states(draw):
    """A valid observation: a lattice point, a distance no collision has ended (d > 5 cm,
    class boundaries drawn often) and a gradient sign."""
    scenario = draw(st.sampled_from(STATE_SCENARIOS))
    world, _ = worlds(scenario, True)
    size, _, none = state_layout(world)
    x, y = draw(st.integers(0, size - 1)), draw(st.integers(0, size - 1))
    d2 = draw(st.one_of(st.sampled_from([26, 36, 37, 100, 101, none]),
                        st.integers(26, none)))
    g = draw(st.sampled_from([-1, 0, 1]))
    return scenario, x, y, d2, g


def decode(world, s):
    """(x, y, distance class, g) of a state index, the inverse of the documented layout."""
    size, stride, _ = state_layout(world)
    if stride == 1:
        return s // size, s % size, None, None
    cell, rest = divmod(s, 9)
    return cell // size, cell % size, rest // 3, rest % 3 - 1


@SETTINGS
@given(states())
def test_encode_state_matches_twin_and_is_injective(case):
    """encode_state is the twin's encode, lands in [0, n_states) and gives back the
    (x, y, distance class, g) it was built from (the lone robot: (x, y))."""
    scenario, x, y, d2, g = case
    world, w = worlds(scenario, True)
    s = grid.encode_state(world, x, y, d2, g)
    assert s == naive.encode(w, x, y, d2, g)
    assert 0 <= s < world.n_states
    size, stride, _ = state_layout(world)
    assert world.n_states == size * size * stride
    if stride == 1:
        assert decode(world, s)[:2] == (x, y)
    else:
        assert decode(world, s) == (x, y, naive.dist_class(d2), g)


@pytest.mark.parametrize("scenario", STATE_SCENARIOS)
def test_encode_state_is_a_bijection(scenario):
    """Over every (x, y, distance class, g) (a lone robot: every (x, y)), encode_state hits
    each index of [0, n_states) exactly once, the twin's index. Exhaustive: at most
    31 x 31 x 9 calls per scenario, cheaper than sampling them."""
    world, w = worlds(scenario, True)
    size, stride, none = state_layout(world)
    # One distance per class: near (5, 6], medium (6, 10], far (> 10 cm or no neighbour).
    observations = [(d2, g) for d2 in (36, 100, none) for g in (-1, 0, 1)]
    if stride == 1:
        observations = [(none, 0)]
    hit = []
    for x in range(size):
        for y in range(size):
            for d2, g in observations:
                s = grid.encode_state(world, x, y, d2, g)
                assert s == naive.encode(w, x, y, d2, g), (x, y, d2, g)
                hit.append(s)
    assert sorted(hit) == list(range(world.n_states))
