"""The numba kernels against the pure-Python twin in tests/naive.py.

joint_step: integers (positions, flags, distances, gradient signs) must agree exactly and
rewards with ==: both sides evaluate the same IEEE expression -(b*k*closeness) - c (times
the correctly rounded sqrt(2) when per_cm), with closeness 1 - sqrt(d2)/D from correctly
rounded sqrt and division, so no tolerance is needed.
Training: the Q tables must be bitwise identical (np.array_equal).
"""

import itertools
import math
import os
import sys

import numpy as np
import pytest
from numba import njit

sys.path.insert(0, os.path.dirname(__file__))

import naive  # noqa: E402
from minibots import seeding  # noqa: E402
from minibots.config import builtin_scenarios, from_dict  # noqa: E402
from minibots.errors import ConfigError  # noqa: E402
from minibots.kernels import grid, intrinsics, learning, rng as krng  # noqa: E402
from minibots.world import build_rules, build_world_for  # noqa: E402

pytestmark = pytest.mark.kernel

# A 2-robot scenario on a smaller board (20 cm): goals left of and below the zone, starts
# crowded in the corner between them.
DUO = {
    "name": "duo", "board_cm": 20, "zone": {"x": [8, 12], "y": [8, 12]},
    "goals": [[7, 11], [11, 7]],
    "starts": [{"x": "3 +- 2", "y": "9 +- 3"}, {"x": "7 +- 3", "y": "3 +- 2"}],
    "min_spacing_cm": 0.0,
}
SCENARIOS = {"a": "a", "f": "f", "duo": DUO}
STEP_SWITCHES = list(itertools.product(
    ["per_cm", "per_step"], ["new", "old"], ["simultaneous", "sequential"],
    [True, False], [True, False]))
SITUATIONS = 300
HEADINGS = [(int(dx), int(dy)) for dx, dy in zip(grid.ACTION_DX, grid.ACTION_DY)]


def make_config(scenario, step_cost="per_cm", gradient="new", move_order="simultaneous",
                goal_obstacles=True, parked_obstacles=True, **extra):
    data = {
        "scenario": scenario,
        "reward": {"step_cost": step_cost, "gradient": gradient},
        "env": {"move_order": move_order, "goal_obstacles": goal_obstacles,
                "parked_obstacles": parked_obstacles},
    }
    for key, value in extra.items():
        node = data
        *path, leaf = key.split("__")
        for part in path:
            node = node.setdefault(part, {})
        node[leaf] = value
    return from_dict(data)


# ------------------------------------------------------------------------- geometry

@pytest.mark.fast
@pytest.mark.parametrize("scenario", ["a", "f", "single", "duo"])
def test_naive_world_matches_world_arrays(scenario):
    """The twin's own reading of the scenario agrees with the kernel's World."""
    config = make_config(DUO if scenario == "duo" else scenario)
    world = build_world_for(config)
    w = naive.naive_world(config)
    size = w["board_cm"] + 1
    assert world.size == size and world.no_neighbour == w["no_neighbour"]
    for i, cells in enumerate(w["starts"]):
        assert world.start_count[i] == len(cells)
        assert list(world.start_points[i, :len(cells)]) == [
            (x + 1) * (size + 2) + y + 1 for x, y in cells]
    for x in range(size):
        for y in range(size):
            for d2 in (25, 26, 36, 37, 100, 101, w["no_neighbour"]):
                for g in (-1, 0, 1):
                    assert grid.encode_state(world, x, y, d2, g) == naive.encode(w, x, y, d2, g)


@pytest.mark.fast
def test_headings():
    assert [naive.heading(a) for a in range(8)] == list(zip(grid.ACTION_DX, grid.ACTION_DY))


# ----------------------------------------------------------------------- start draws

# Three robots on a 10 cm board, starts on its 40 edge points 10 cm apart: 600 ordered
# placements are valid, 0.94 % of the joint draws, and the spacing along the edge (10
# steps) lets through pairs across a corner that the plane rejects, (0, 5) and (5, 0).
CROWDED = {"name": "crowded", "board_cm": 10, "zone": {"x": [4, 6], "y": [4, 6]},
           "goals": [[1, 1], [9, 1], [5, 9]], "starts": "perimeter", "min_spacing_cm": 10.0}


@njit
def _draws(world, state, count):
    n = world.goal_x.shape[0]
    x, y = np.zeros(n, np.int64), np.zeros(n, np.int64)
    out = np.zeros((count, n, 2), np.int64)
    for k in range(count):
        if not grid.draw_starts(world, state, x, y):
            out[k] = -1
        out[k, :, 0], out[k, :, 1] = x, y
    return out


@pytest.mark.fast
@pytest.mark.parametrize("scenario", ["f", "crowded", "ring8"])
@pytest.mark.parametrize("draw", ["rejection", "spaced"])
def test_start_draws_match_naive(scenario, draw):
    """Both start draws give the twin's points and leave its generator state."""
    if scenario == "ring8":
        from minibots.families import expand
        mapping = expand({"family": "ring", "robots": 8})
    else:
        mapping = CROWDED if scenario == "crowded" else dict(builtin_scenarios()["f"])
    config = make_config({**mapping, "start_draw": draw})
    state = seeding.states(5, 1, seeding.TRAIN)[0].copy()
    twin = naive.Xoshiro(state.copy())
    w = naive.naive_world(config)
    got = _draws(build_world_for(config), state, 20 if scenario == "ring8" else 300)
    for points in got:
        assert [tuple(p) for p in points] == list(zip(*naive.draw_starts(w, twin)))
    assert np.array_equal(state, twin.state())


@pytest.mark.parametrize("draw", ["rejection", "spaced"])
def test_start_draws_are_uniform_over_the_valid_placements(draw):
    """Every valid ordered placement of CROWDED (enumerated) as likely, and no other:
    chi-square over the 600 within 6 standard deviations of its mean. Leaving out the
    spaced draw's shuffle of who stands where, or its Euclidean check, fails it."""
    config = make_config({**CROWDED, "start_draw": draw})
    edge = naive.edge_walk(10)
    valid = [t for t in itertools.permutations(edge, 3)
             if all((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 >= 100
                    for a, b in itertools.combinations(t, 2))]
    assert len(valid) == 600
    per = 200
    got = _draws(build_world_for(config), seeding.states(9, 1, seeding.TRAIN)[0],
                 per * len(valid))
    counts = {}
    for points in got:
        key = tuple(map(tuple, points))
        counts[key] = counts.get(key, 0) + 1
    assert set(counts) <= set(valid)
    chi2 = sum((counts.get(t, 0) - per) ** 2 / per for t in valid)
    dof = len(valid) - 1
    assert abs(chi2 - dof) < 6 * math.sqrt(2 * dof), chi2


def test_spaced_draw_needs_perimeter_starts():
    with pytest.raises(ConfigError, match="start_draw = spaced: needs starts: perimeter"):
        build_world_for(make_config({**DUO, "start_draw": "spaced"}))


# ------------------------------------------------------------------------------ rng

@pytest.mark.fast
def test_xoshiro_matches_kernel_rng():
    state = seeding.states(7, 3, seeding.TRAIN)[2].copy()
    twin = naive.Xoshiro(state)
    for k in range(2000):
        kind = k % 4
        if kind == 0:
            assert int(krng.next_u64(state)) == twin.next_u64()
        elif kind == 1:
            assert krng.uniform(state) == twin.uniform()
        elif kind == 2:
            n = 1 + k % 9 if k % 8 else 4_000_000_000
            assert krng.below(state, n) == twin.below(n)
        else:
            assert krng.bit(state) == (1 if twin.coin() else 0)
    assert np.array_equal(state, twin.state())


@njit
def _choose_many(q, eps, state, count):
    out = np.zeros(8, np.int64)
    for _ in range(count):
        out[learning.choose_action(q, 0, 0, eps, state)] += 1
    return out


@pytest.mark.parametrize("eps", [1.0, 0.3, 0.0])
def test_one_draw_epsilon_greedy_has_the_specified_distribution(eps):
    """Explore with probability eps and then pick each of the 8 actions with probability
    1/8 (the draw's low bits), else the greedy action: frequencies within 5 sigma."""
    q = np.zeros((1, 1, 2, 8))
    q[0, 0, 0, 5] = 1.0   # a unique greedy action
    count = 200_000
    got = _choose_many(q, eps, seeding.states(3, 1, seeding.TRAIN)[0].copy(), count)
    want = np.full(8, eps / 8)
    want[5] += 1.0 - eps
    sigma = np.sqrt(count * want * (1 - want))
    assert np.all(np.abs(got - count * want) <= 5 * sigma + 1e-9), (got, count * want)


@njit
def _tied_actions(q, i, s, t, two):
    return intrinsics.tied_actions(q, i, s, t, two)


@pytest.mark.fast
@pytest.mark.parametrize("tables", [1, 2])
def test_tied_actions_is_the_mask_of_a_plain_argmax(tables):
    """The vector argmax mask against a loop, on rows with ties (values drawn from a few
    levels, -0.0 and 0.0 among them), for each table and for A + B."""
    gen = np.random.default_rng(5)
    levels = np.array([-0.0, 0.0, -1.5, 0.25, -0.75, 1e-300, -3.0])
    q = gen.choice(levels, size=(2, 40, tables, 8))
    q[1, 3] = 0.0    # every action tied
    for i, s in itertools.product(range(2), range(40)):
        for t, two in [(t, False) for t in range(tables)] + [(0, True)] * (tables == 2):
            values = q[i, s, t] + (q[i, s, 1] if two else 0.0)
            want = sum(1 << a for a in range(8) if values[a] == values.max())
            assert _tied_actions(q, i, s, t, two) == want, (i, s, t, two)


@njit
def _stack_copy_then_draw(state):
    s = intrinsics.stack_copy(state, 4)
    first = krng.next_u64(s)
    second = krng.next_u64(s)
    return first, second, s[0], s[1], s[2], s[3]


@pytest.mark.fast
def test_stack_copy_draws_like_the_array_and_leaves_it_alone():
    state = seeding.states(3, 1, seeding.TRAIN)[0].copy()
    before = state.copy()
    first, second, *words = _stack_copy_then_draw(state)
    assert np.array_equal(state, before)
    assert (first, second) == (krng.next_u64(state), krng.next_u64(state))
    assert np.array_equal(np.array(words, np.uint64), state)


@pytest.mark.fast
def test_ziggurat_layers_have_equal_areas():
    """Every strip of the normal ziggurat (density exp(-x^2/2)) has area v: the base
    (tail included) x_0 f(r), the top x_1 (1 - f(x_1)), the others x_i (f(x_{i-1}) - f(x_i))."""
    x, k, f = krng.ZIG_X, krng.ZIG_K, krng.ZIG_F
    v = x[0] * f[-1]
    areas = [x[i] * (f[i - 1] - f[i]) for i in range(1, len(x))]
    assert np.allclose(areas, v, rtol=1e-8) and v == pytest.approx(9.91256303526217e-3)
    assert np.all(np.diff(x[1:]) > 0) and k[1] == 0 and x[-1] == krng.ZIG_R
    assert np.allclose(f[1:], np.exp(-0.5 * x[1:] ** 2))


def test_normal_matches_naive_ziggurat_and_is_standard_normal():
    """Same draws as the Python twin (tail and wedge cases included), then moments, the
    tail share and a Kolmogorov-Smirnov distance of 200,000 draws."""
    state = seeding.states(11, 1, seeding.TRAIN)[0].copy()
    twin = naive.Xoshiro(state)
    tables = (krng.ZIG_X, krng.ZIG_K, krng.ZIG_F)
    draws = [krng.normal(state) for _ in range(20_000)]
    assert draws == [twin.normal(*tables) for _ in range(20_000)]
    assert np.array_equal(state, twin.state())
    assert max(abs(d) for d in draws) > krng.ZIG_R       # the tail was drawn

    x = np.sort(_normals(seeding.states(12, 1, seeding.TRAIN)[0].copy(), 200_000))
    assert abs(x.mean()) < 0.01 and abs(x.var() - 1) < 0.01
    assert abs(np.mean(x ** 4) - 3) < 0.05
    tail = np.mean(np.abs(x) > krng.ZIG_R)
    assert tail == pytest.approx(math.erfc(krng.ZIG_R / math.sqrt(2)), rel=0.25)
    cdf = np.array([0.5 * (1 + math.erf(v / math.sqrt(2))) for v in x])
    n = len(x)
    ks = max(np.max(np.arange(1, n + 1) / n - cdf), np.max(cdf - np.arange(n) / n))
    assert ks < 1.63 / math.sqrt(n)      # 1 % critical value


@njit
def _normals(state, n):
    out = np.empty(n)
    for i in range(n):
        out[i] = krng.normal(state)
    return out


@njit
def _normals_in_registers(state, n, run):
    """n draws of normal_words, the state words stored back every ``run`` draws."""
    out = np.empty(n)
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    for i in range(n):
        out[i], s0, s1, s2, s3 = krng.normal_words(state, s0, s1, s2, s3)
        if (i + 1) % run == 0:
            state[0], state[1], state[2], state[3] = s0, s1, s2, s3
    return out


@pytest.mark.parametrize("run", [1, 3, 7])
def test_normal_words_draws_as_normal(run):
    """Draws with the state in registers equal normal's, edge cases (tail, wedge) included,
    and the stored-back state is normal's."""
    a = seeding.states(13, 1, seeding.TRAIN)[0].copy()
    b = a.copy()
    n = 21 * 1000
    words = _normals_in_registers(a, n, run)
    plain = _normals(b, n)
    assert np.array_equal(words, plain) and np.array_equal(a, b)
    assert np.abs(plain).max() > krng.ZIG_R     # the tail case was taken


# ------------------------------------------------------------------------ joint step

def _near(rnd, px, py, radius):
    return px + int(rnd.integers(-radius, radius + 1)), py + int(rnd.integers(-radius, radius + 1))


def random_situation(rnd, w, rules):
    """Positions (on board, outside the zone), parked set, d2_old, g_old, actions, order.

    Robots are put uniformly, next to an edge, next to the zone, next to a goal or next
    to an earlier robot; parked robots sit on their goal.
    """
    n = len(w["goals"])
    top = w["board_cm"]
    zx = [p[0] for p in w["zone"]]
    zy = [p[1] for p in w["zone"]]
    while True:
        parked = [bool(rnd.random() < 0.3) for _ in range(n)]
        x, y = [], []
        for i in range(n):
            if parked[i]:
                px, py = w["goals"][i]
            else:
                while True:
                    mode = int(rnd.integers(5))
                    if mode == 0:
                        px, py = int(rnd.integers(top + 1)), int(rnd.integers(top + 1))
                    elif mode == 1:
                        edge = [0, top][int(rnd.integers(2))]
                        other = int(rnd.integers(top + 1))
                        px, py = (edge, other) if rnd.random() < 0.5 else (other, edge)
                        px, py = _near(rnd, px, py, 1)
                    elif mode == 2:
                        px = int(rnd.integers(min(zx) - 1, max(zx) + 2))
                        py = int(rnd.integers(min(zy) - 1, max(zy) + 2))
                    elif mode == 3:
                        j = i if rnd.random() < 0.5 else int(rnd.integers(n))
                        px, py = _near(rnd, *w["goals"][j], 1)
                    else:
                        j = int(rnd.integers(max(i, 1)))
                        base = (x[j], y[j]) if i > 0 else w["goals"][0]
                        px, py = _near(rnd, *base, 7)
                    if 0 <= px <= top and 0 <= py <= top and (px, py) not in w["zone"]:
                        break
            x.append(px)
            y.append(py)
        # No pre-existing overlap among robots that see each other (as in an episode).
        if all(naive.counts(rules, parked, i, j) is False
               or (x[i] - x[j]) ** 2 + (y[i] - y[j]) ** 2 > 25
               for i in range(n) for j in range(i + 1, n)):
            break
    d2_old = naive.nearest_d2(w, rules, x, y, parked)
    for i in range(n):
        r = rnd.random()
        if r < 0.2:
            d2_old[i] = w["no_neighbour"]
        elif r < 0.5:
            d2_old[i] = max(26, d2_old[i] + int(rnd.integers(-3, 4)))
    g_old = [int(rnd.integers(-1, 2)) for _ in range(n)]
    actions = [int(rnd.integers(8)) for _ in range(n)]
    for i in range(n):
        # Often take the step onto the own goal when it is one step away.
        step = (w["goals"][i][0] - x[i], w["goals"][i][1] - y[i])
        if not parked[i] and step in HEADINGS and rnd.random() < 0.7:
            actions[i] = HEADINGS.index(step)
    order = [int(v) for v in rnd.permutation(n)]
    return x, y, parked, d2_old, g_old, actions, order


def kernel_step(world, rules, x, y, parked, d2_old, g_old, actions, order):
    n = len(x)
    i64 = lambda v: np.array(v, np.int64)  # noqa: E731
    out_i = [np.zeros(n, np.int64) for _ in range(5)]
    arrived = np.zeros(n, np.bool_)
    step_len = np.zeros(n)
    reward = np.full(n, np.nan)
    new_x, new_y, fail, d2_new, g_new = out_i
    any_fail = grid.joint_step(world, rules, i64(x), i64(y), np.array(parked, np.bool_),
                               i64(d2_old), i64(g_old), i64(actions), i64(order),
                               new_x, new_y, fail, arrived, d2_new, g_new, step_len, reward)
    return new_x, new_y, fail, arrived, d2_new, g_new, step_len, reward, bool(any_fail)


def compare_step(situation, got, want):
    """Kernel vs twin outputs: all integers exactly, rewards with ==."""
    parked = situation[2]
    where = f"situation (x, y, parked, d2_old, g_old, actions, order) = {situation}"
    nx, ny, fail, arrived, d2n, gn, step_len, reward, any_fail = got
    wx, wy, wfail, warr, wd2, wg, wlen, wrew, wany = want
    assert list(nx) == wx and list(ny) == wy, where
    assert list(fail) == wfail, f"fail {list(fail)} != {wfail}; {where}"
    assert list(arrived) == warr, where
    assert list(d2n) == wd2, where
    assert list(step_len) == wlen, where
    assert any_fail == wany, where
    for i in range(len(parked)):
        if not parked[i]:
            assert gn[i] == wg[i], where
            assert reward[i] == wrew[i], f"robot {i}: {reward[i]!r} != {wrew[i]!r}; {where}"


def earlier_mover_touches_later(w, rules, x, y, parked, d2_old, g_old, actions, order):
    """Sequential: some robot steps within a body diameter of a robot that moves later
    (the collision must survive the later robot's own move)."""
    for m, i in enumerate(order):
        if parked[i]:
            continue
        dx, dy = naive.heading(actions[i])
        for j in order[m + 1:]:
            if (not parked[j] and naive.counts(rules, parked, i, j)
                    and naive.touching(x[i] + dx, y[i] + dy, x[j], y[j])):
                return True
    return False


def step_cases(scenario, switches):
    """World, Rules, twin world and the SITUATIONS random situations of one test case."""
    step_cost, gradient, move_order, goal_obstacles, parked_obstacles = switches
    config = make_config(SCENARIOS[scenario], step_cost, gradient, move_order,
                         goal_obstacles, parked_obstacles)
    world, rules = build_world_for(config), build_rules(config)
    w = naive.naive_world(config)
    seed = STEP_SWITCHES.index(switches) * 10 + list(SCENARIOS).index(scenario)
    rnd = np.random.default_rng(seed)
    return world, rules, w, [random_situation(rnd, w, rules) for _ in range(SITUATIONS)]


@pytest.mark.parametrize("scenario", [  # make test-fast: every switch on the small board
    pytest.param(s, marks=pytest.mark.fast) if s == "duo" else s for s in SCENARIOS])
@pytest.mark.parametrize("switches", STEP_SWITCHES, ids=lambda s: "-".join(map(str, s)))
def test_joint_step_matches_naive(scenario, switches):
    """Every situation of every step switch combination."""
    world, rules, w, situations = step_cases(scenario, switches)
    seen_fail = seen_arrive = seen_shaped = checked = earlier_touches = 0
    for situation in situations:
        if rules.sequential:
            earlier_touches += earlier_mover_touches_later(w, rules, *situation)
        want = naive.naive_joint_step(w, rules, *situation)
        compare_step(situation, kernel_step(world, rules, *situation), want)
        checked += 1
        parked, wfail, warr = situation[2], want[2], want[3]
        for i in range(len(parked)):
            if not parked[i]:
                seen_fail += wfail[i] != 0
                seen_arrive += warr[i] and not wfail[i]
                seen_shaped += not (warr[i] or wfail[i])
    # Enough situations, and the generator does reach every branch.
    assert checked >= 0.9 * SITUATIONS
    assert seen_fail > 10 and seen_arrive > 3 and seen_shaped > 100
    assert earlier_touches > 0 or not rules.sequential


@pytest.mark.fast
def test_sequential_earlier_mover_collision_is_kept():
    """Sequential order [0, 1]: robot 0 steps next to robot 1 (collision), then robot 1
    steps away. The collision happened, so both robots fail (method.md 4.2, 7)."""
    config = make_config(DUO, move_order="sequential")
    world, rules = build_world_for(config), build_rules(config)
    w = naive.naive_world(config)
    situation = ([2, 8], [2, 2], [False, False], [36, 36], [0, 0], [0, 0], [0, 1])
    want = naive.naive_joint_step(w, rules, *situation)
    assert want[2] == [naive.COLLISION, naive.COLLISION]
    got = kernel_step(world, rules, *situation)
    assert list(got[2]) == want[2]
    assert list(got[7]) == want[7]


# -------------------------------------------------------------------------- training

TRAIN_CASES = {
    # name: (scenario, algorithm, overrides)
    "a-double": ("a", "double", {}),
    "a-single": ("a", "single", {}),
    "a-double_paper": ("a", "double_paper", {}),
    "a-double-sequential-cm": ("a", "double", {"move_order": "sequential",
                                               "train__discount": "per_cm",
                                               "train__episodes": 300}),
    "duo-double-sequential": (DUO, "double", {"move_order": "sequential"}),
    "crowded-double-spaced": ({**CROWDED, "start_draw": "spaced"}, "double",
                              {"train__max_steps": 8}),
    "duo-single-bootstrap-cm": (DUO, "single", {"train__truncation": "bootstrap",
                                                 "train__discount": "per_cm"}),
    "duo-double-unparked-literal": (DUO, "double", {
        "parked_obstacles": False, "step_cost": "per_step", "gradient": "old",
        "train__truncation": "bootstrap"}),
    "duo-paper-seq-cm-nogoals": (DUO, "double_paper", {"move_order": "sequential",
                                                        "train__discount": "per_cm",
                                                        "goal_obstacles": False}),
    "f-double-bootstrap": ("f", "double", {"train__truncation": "bootstrap",
                                           "train__max_steps": 8}),
    "single-double": ("single", "double", {"reward__L": 100.0, "reward__c": 1.0,
                                           "train__max_steps": 60}),
}


def tiny_config(scenario, algorithm, overrides, episodes=None, runs=2, max_steps=30):
    """A tiny training; a, f and the single robot get more episodes so that robots park."""
    if episodes is None:
        episodes = 1500 if scenario in ("a", "f", "single") else 500
    settings = dict(algorithm=algorithm, train__episodes=episodes, train__runs=runs,
                    train__seed=11, train__max_steps=max_steps, train__epsilon__every=5)
    settings.update(overrides)
    return make_config(scenario, **settings)


def kernel_train(config):
    world, rules = build_world_for(config), build_rules(config)
    runs = config.train.runs
    states = seeding.states(config.train.seed, runs, seeding.TRAIN)
    tables = 1 if config.algorithm == "single" else 2
    out = []
    for r in range(runs):
        q = np.zeros((world.cell.shape[0], world.n_states, tables, grid.N_ACTIONS))
        counters = np.zeros(3, np.int64)
        learning.train_run_for(q.shape[0])(q, states[r], world, rules, 0,
                                           config.train.episodes, counters)
        assert counters[2] == 0
        out.append((q, int(counters[0]), int(counters[1]), states[r]))
    return out


# make test-fast trains these few (each well under a second): single, double and double_paper,
# both move orders, both truncations, both discounts, goal obstacles on and off.
QUICK_TRAIN_CASES = {"duo-double-sequential", "duo-single-bootstrap-cm",
                     "duo-paper-seq-cm-nogoals"}


@pytest.mark.parametrize("case", [
    pytest.param(case, id=name, marks=[pytest.mark.fast] if name in QUICK_TRAIN_CASES else [])
    for name, case in TRAIN_CASES.items()])
def test_training_matches_naive(case):
    scenario, algorithm, overrides = case
    config = tiny_config(scenario, algorithm, overrides)
    got = kernel_train(config)
    want = naive.naive_train(config)
    events = {k: sum(run[4][k] for run in want) for k in want[0][4]}
    # The tiny budget does reach truncation, failures and (but in f) parked robots.
    assert events[naive.STEP_LIMIT] > 0
    assert events["parked"] > 0 or scenario == "f"
    assert events[naive.OFF_BOARD] + events[naive.IN_ZONE] > 0
    if scenario != "single":
        assert events[naive.COLLISION] > 0
    for (q, steps, wins, state), (wq, wsteps, wwins, wstate, _) in zip(got, want):
        assert q.shape == wq.shape
        assert np.count_nonzero(q) > 0
        assert (steps, wins) == (wsteps, wwins)
        assert np.array_equal(q, wq), f"{np.count_nonzero(q != wq)} entries differ"
        assert np.array_equal(state, wstate)


@pytest.mark.fast
def test_train_driver_matches_naive():
    """minibots.training.train (chunked, parallel) gives the twin's tables from the TRAIN seeds."""
    from minibots.training import train

    config = tiny_config("a", "double", {"eval__episodes": 5, "eval__curve_points": 2},
                         episodes=200)
    result = train(config)
    want = naive.naive_train(config)
    for r, (wq, *_) in enumerate(want):
        assert np.array_equal(result.q[r], wq)


@pytest.mark.fast
@pytest.mark.parametrize("scenario, algorithm, episodes", [
    ("duo", "single", 3000), ("duo", "double", 3000), ("f", "single", 30000)])
def test_greedy_test_s_metric_readings_match_naive(scenario, algorithm, episodes):
    """evaluate_runs' metric-reading sums (robots at their goal, the slowest robot's moves
    of successful episodes, every robot's moves) equal the twin's greedy test of the same
    tables from the same generator, to the bit."""
    config = tiny_config(SCENARIOS[scenario], algorithm, {}, episodes=episodes, runs=1,
                         max_steps=100)
    world, rules = build_world_for(config), build_rules(config)
    (q, *_), = kernel_train(config)
    state = seeding.states(5, 1, seeding.TEST)
    stats = np.zeros((1, len(learning.STAT_COLUMNS)))
    learning.evaluate_runs(q[None], state.copy(), world, rules, 200, stats)
    want = naive.naive_test(q, config, state[0], 200)
    got = dict(zip(learning.STAT_COLUMNS, stats[0]))
    assert 0 < want["robots_at_goal_sum"] < 200        # some robots park, not all
    assert want["success"] > 0 or scenario == "f"      # f: none succeeds at this budget
    for key, value in want.items():
        assert got[key] == value, key
