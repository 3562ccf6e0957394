"""A slow, obvious, pure-Python twin of the grid MDP and the learning loop.

Written from /work/shared/spec/method.md (sections 1-5 and 7), not from the kernels, so the
kernel tests can compare two independent implementations. Only the conventions the spec
leaves to the implementation are taken from the kernels' documented contracts: the state
index layout, the failure bit flags, the ``no_neighbour`` sentinel, the order in which
random numbers are drawn and the xoshiro256** output functions.
"""

import math

import numpy as np

# Failure flags (bits), as in minibots.kernels.grid.
OFF_BOARD, IN_ZONE, ON_OTHER_GOAL, COLLISION, STEP_LIMIT = 1, 2, 4, 8, 16

BODY_CM = 5.0            # body diameter: centres <= 5 cm apart have collided
NEAR_CM, MEDIUM_CM = 6.0, 10.0
SINGLE, DOUBLE, DOUBLE_PAPER = "single", "double", "double_paper"
MAX_START_DRAWS = 100_000


def heading(a):
    """Lattice step (dx, dy) of action a: heading a * 45 degrees, 0 = +x, 90 = +y."""
    angle = math.radians(45 * a)
    return round(math.cos(angle)), round(math.sin(angle))


# ----------------------------------------------------------------------------- world

def _int_range(spec):
    """Integers in [c - r, c + r] of a start coordinate 'c +- r' (or a plain number)."""
    parts = str(spec).replace("±", "+-").replace("+/-", "+-").split("+-")
    c = float(parts[0])
    r = float(parts[1]) if len(parts) > 1 else 0.0
    return list(range(math.ceil(c - r), math.floor(c + r) + 1))


def naive_world(config):
    """The scenario of a config as a plain dict (geometry, goals, start candidates)."""
    sc = config.scenario
    n_pts = sc.board_cm + 1
    zone = {(x, y) for x in range(sc.zone["x"][0], sc.zone["x"][1] + 1)
            for y in range(sc.zone["y"][0], sc.zone["y"][1] + 1)}
    goals = [tuple(g) for g in sc.goals]
    n = len(goals)
    if sc.starts == "perimeter":
        ring = [(x, y) for x in range(n_pts) for y in range(n_pts)
                if x in (0, sc.board_cm) or y in (0, sc.board_cm)]
        starts = [ring] * n
    else:
        starts = [[(x, y) for x in _int_range(rule["x"]) for y in _int_range(rule["y"])]
                  for rule in sc.starts]
    size = n_pts
    return {
        "board_cm": sc.board_cm,
        "zone": zone,
        "goals": goals,
        "goal_obstacles": bool(config.env.goal_obstacles),
        "starts": starts,
        "min_spacing_cm": float(sc.min_spacing_cm),
        "start_draw": sc.start_draw,
        "edge": edge_walk(sc.board_cm),
        "D": sc.board_cm * math.sqrt(2.0),
        # Kernel convention: the d2 value meaning "no other robot counts".
        "no_neighbour": 2 * (size + 1) ** 2 + 1,
    }


def edge_walk(board_cm):
    """The board's edge points walked once round from (0, 0): east, north, west, south."""
    x, y, walk = 0, 0, []
    for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1)):
        for _ in range(board_cm):
            walk.append((x, y))
            x, y = x + dx, y + dy
    return walk


def dist_class(d2):
    """0 near (d <= 6), 1 medium (6 < d <= 10), 2 far (d > 10) of a squared distance."""
    d = math.sqrt(d2)
    if d <= NEAR_CM:
        return 0
    if d <= MEDIUM_CM:
        return 1
    return 2


def encode(w, x, y, d2, g):
    """State index: x, y, then (with other robots) distance class and gradient sign."""
    size = w["board_cm"] + 1
    s = x * size + y
    if len(w["goals"]) == 1:
        return s
    return (s * 3 + dist_class(d2)) * 3 + (g + 1)


def sign(v):
    return (v > 0) - (v < 0)


def counts(rules, parked, i, j):
    """Whether robots i and j see each other (distances and collisions)."""
    if parked[i] and parked[j]:
        return False
    if parked[i] or parked[j]:
        return bool(rules.parked_obstacles)
    return True


def nearest_d2(w, rules, x, y, parked):
    """Squared distance from each robot to its nearest counted other robot."""
    n = len(x)
    out = []
    for i in range(n):
        best = w["no_neighbour"]
        for j in range(n):
            if j != i and counts(rules, parked, i, j):
                best = min(best, (x[i] - x[j]) ** 2 + (y[i] - y[j]) ** 2)
        out.append(best)
    return out


def place(w, i, px, py):
    """(failure flag, arrived) of robot i standing at (px, py)."""
    if not (0 <= px <= w["board_cm"] and 0 <= py <= w["board_cm"]):
        return OFF_BOARD, False
    if (px, py) in w["zone"]:
        return IN_ZONE, False
    for j, goal in enumerate(w["goals"]):
        if (px, py) == goal:
            if j == i:
                return 0, True
            if w["goal_obstacles"]:
                return ON_OTHER_GOAL, False
    return 0, False


def touching(ax, ay, bx, by):
    return math.sqrt((ax - bx) ** 2 + (ay - by) ** 2) <= BODY_CM


# ------------------------------------------------------------------------ joint step

def naive_joint_step(w, rules, x, y, parked, d2_old, g_old, actions, order):
    """One joint step; returns (new_x, new_y, fail, arrived, d2_new, g_new, step_len,
    reward, any_fail) as lists. g_new and reward are None for parked robots."""
    n = len(x)
    nx, ny = list(x), list(y)
    fail = [0] * n
    arrived = [False] * n
    step_len = [0.0] * n
    movers = list(order) if rules.sequential else list(range(n))
    for i in movers:
        if parked[i]:
            continue
        dx, dy = heading(actions[i])
        nx[i], ny[i] = x[i] + dx, y[i] + dy
        step_len[i] = math.sqrt(dx * dx + dy * dy)
        flag, arr = place(w, i, nx[i], ny[i])
        fail[i] |= flag
        arrived[i] = arr
        if rules.sequential:
            # Checked against everyone's position right now (moved or not yet).
            for j in range(n):
                if j != i and counts(rules, parked, i, j) and touching(nx[i], ny[i], nx[j], ny[j]):
                    fail[i] |= COLLISION
                    fail[j] |= COLLISION
    if not rules.sequential:
        for i in range(n):
            for j in range(i + 1, n):
                if counts(rules, parked, i, j) and touching(nx[i], ny[i], nx[j], ny[j]):
                    fail[i] |= COLLISION
                    fail[j] |= COLLISION
    d2_new = nearest_d2(w, rules, nx, ny, parked)
    any_fail = any(fail[i] for i in range(n) if not parked[i])
    g_new = [None] * n
    reward = [None] * n
    for i in range(n):
        if parked[i]:
            continue
        g_new[i] = sign(d2_new[i] - d2_old[i])
        if fail[i]:
            reward[i] = -rules.L
        elif arrived[i]:
            reward[i] = rules.L
        else:
            # max_j (1 - dist_ij / D) over counted robots j, 0 if none counts.
            closeness = 0.0
            if d2_new[i] != w["no_neighbour"]:
                closeness = max(
                    1.0 - math.sqrt((nx[i] - nx[j]) ** 2 + (ny[i] - ny[j]) ** 2) / w["D"]
                    for j in range(n) if j != i and counts(rules, parked, i, j))
            g_used = g_new[i] if rules.gradient_new else g_old[i]
            b = 1.5 if g_used < 0 else 1.0
            r = -b * rules.k * closeness - rules.c
            if rules.step_cost_per_cm:
                r = r * step_len[i]
            reward[i] = r
    return nx, ny, fail, arrived, d2_new, g_new, step_len, reward, any_fail


# ------------------------------------------------------------------------------ rng

MASK64 = (1 << 64) - 1


class Xoshiro:
    """xoshiro256** on Python ints, seeded from a uint64[4] array."""

    def __init__(self, state):
        self.s = [int(v) for v in state]

    @staticmethod
    def _rotl(v, k):
        return ((v << k) | (v >> (64 - k))) & MASK64

    def next_u64(self):
        s = self.s
        result = (self._rotl((s[1] * 5) & MASK64, 7) * 9) & MASK64
        t = (s[1] << 17) & MASK64
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = self._rotl(s[3], 45)
        return result

    def uniform(self):
        """Float in [0, 1) from the top 53 bits."""
        return (self.next_u64() >> 11) * 2.0 ** -53

    def below(self, n):
        """Integer in [0, n): the top 32 bits times n, shifted down 32."""
        return ((self.next_u64() >> 32) * n) >> 32

    def coin(self):
        """True iff the top bit is set."""
        return (self.next_u64() >> 63) == 1

    def normal(self, x_tab, k_tab, f_tab):
        """Marsaglia-Tsang ziggurat on layer tables (widths, accept ratios, densities):
        layer from the low 7 bits, a signed uniform from the top 53."""
        r = x_tab[-1]
        while True:
            u = self.next_u64()
            i = u & 127
            w = ((u >> 11) - 2 ** 52) / 2.0 ** 52
            x = w * x_tab[i]
            if abs(w) < k_tab[i]:
                return x
            if i == 0:
                while True:
                    t = -math.log(1.0 - self.uniform()) / r
                    e = -math.log(1.0 - self.uniform())
                    if 2 * e >= t * t:
                        return r + t if w > 0 else -(r + t)
            if f_tab[i] + self.uniform() * (f_tab[i - 1] - f_tab[i]) < math.exp(-x * x / 2):
                return x

    def state(self):
        return np.array(self.s, dtype=np.uint64)


# ------------------------------------------------------------------------- learning

def far_apart(w, pts):
    """Every pair at least min_spacing_cm and more than a body diameter apart."""
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            d = math.sqrt((pts[i][0] - pts[j][0]) ** 2 + (pts[i][1] - pts[j][1]) ** 2)
            if d < w["min_spacing_cm"] or d <= BODY_CM:
                return False
    return True


def draw_starts(w, rng):
    """The scenario's start draw: joint rejection, or placements spaced round the edge."""
    draw = spaced_placement if w["start_draw"] == "spaced" else joint_placement
    n = len(w["goals"])
    for _ in range(MAX_START_DRAWS):
        pts = draw(w, rng, n)
        if far_apart(w, pts):
            return [p[0] for p in pts], [p[1] for p in pts]
    raise RuntimeError("no start placement found")


def joint_placement(w, rng, n):
    """Every robot a uniform one of its candidates."""
    return [w["starts"][i][rng.below(len(w["starts"][i]))] for i in range(n)]


def spaced_placement(w, rng, n):
    """Robot 0 on a uniform edge point; going round, each next robot at least `gap` steps
    on, the slack spread as a uniform composition (Floyd's draw of n - 1 bar places), and
    robots 1.. n-1 in a uniform order (Fisher-Yates from the last)."""
    edge = w["edge"]
    gap = 1
    while gap < w["min_spacing_cm"] or gap <= BODY_CM:
        gap += 1
    bars = n - 1
    places = len(edge) - n * gap + bars
    first = rng.below(len(edge))
    chosen = []
    for top in range(places - bars, places):
        t = rng.below(top + 1)
        chosen.append(top if t in chosen else t)
    chosen.sort()
    stars_before = [b - k for k, b in enumerate(chosen)]
    order = [first] + [first + (k + 1) * gap + stars_before[k] for k in range(bars)]
    pts = [edge[i % len(edge)] for i in order]
    for i in range(bars, 1, -1):
        j = 1 + rng.below(i)
        pts[i], pts[j] = pts[j], pts[i]
    return pts


def epsilon(config, episode):
    """start * decay^(episode // every), 0 from the first episode after the explore share."""
    e = config.train.epsilon
    if episode >= math.floor(e.explore_fraction * config.train.episodes):
        return 0.0
    return e.start * math.pow(e.decay, episode // e.every)


class Tables:
    """Q tables of every robot: Q[(robot, table)][state] is a list of 8 values."""

    def __init__(self, n_robots, n_tables):
        self.n_robots, self.n_tables = n_robots, n_tables
        self.q = {(i, t): {} for i in range(n_robots) for t in range(n_tables)}

    def row(self, i, t, s):
        return self.q[(i, t)].setdefault(s, [0.0] * 8)

    @classmethod
    def from_array(cls, q):
        """Tables holding a kernel run's q (robots, states, tables, actions)."""
        tables = cls(q.shape[0], q.shape[2])
        for (i, t), rows in tables.q.items():
            for s in np.flatnonzero(q[i, :, t, :].any(axis=1)):
                rows[int(s)] = [float(v) for v in q[i, s, t, :]]
        return tables

    def to_array(self, n_states):
        out = np.zeros((self.n_robots, n_states, self.n_tables, 8))
        for (i, t), rows in self.q.items():
            for s, values in rows.items():
                out[i, s, t, :] = values
        return out


def argmax_random(values, rng):
    """Index of the largest value; one rng.below(count) draw if several tie."""
    best = max(values)
    tied = [a for a, v in enumerate(values) if v == best]
    if len(tied) == 1:
        return tied[0]
    return tied[rng.below(len(tied))]


def choose(tables, i, s, eps, rng):
    """Epsilon-greedy on Q (single) or on (A + B) / 2 (double)."""
    if eps > 0.0:
        u = rng.next_u64()
        if (u >> 11) * 2.0**-53 < eps:   # one draw: explore on its top 53 bits,
            return u % 8                 # the action from its low 3
    if tables.n_tables == 1:
        values = tables.row(i, 0, s)
    else:
        a_row, b_row = tables.row(i, 0, s), tables.row(i, 1, s)
        values = [(a_row[a] + b_row[a]) / 2 for a in range(8)]
    return argmax_random(values, rng)


def learn(tables, config, i, s, a, r, s2, terminal, gamma, rng):
    """One Q-learning (single), van Hasselt (double) or paper-literal (double_paper) update."""
    alg = config.algorithm
    t = 0
    if alg != SINGLE:
        t = 0 if rng.coin() else 1      # coin: A learns on heads, B on tails
    target = r
    if not terminal:
        if alg == SINGLE:
            target = r + gamma * max(tables.row(i, 0, s2))
        elif alg == DOUBLE:
            best = argmax_random(tables.row(i, t, s2), rng)
            target = r + gamma * tables.row(i, 1 - t, s2)[best]
        else:
            target = r + gamma * max(tables.row(i, 1 - t, s2))
    row = tables.row(i, t, s)
    row[a] = row[a] + config.train.eta * (target - row[a])


def naive_episode(tables, w, config, rules, rng, eps, learning=True):
    """Play one episode and, if ``learning``, learn from it.

    Returns (robot-steps, success, failure flags, parked flags at the end, moves per
    robot)."""
    n = len(w["goals"])
    max_steps = config.train.max_steps
    L = config.reward.L
    gamma = config.train.gamma
    gamma_diag = gamma ** math.sqrt(2.0) if config.train.discount == "per_cm" else gamma
    x, y = draw_starts(w, rng)
    parked = [False] * n
    g = [0] * n
    d2 = nearest_d2(w, rules, x, y, parked)
    state = [encode(w, x[i], y[i], d2[i], 0) for i in range(n)]
    order = list(range(n))              # kept (and reshuffled) from step to step
    actions = [0] * n
    moves = [0] * n
    robot_steps = 0
    for step in range(max_steps):
        for i in range(n):
            if not parked[i]:
                actions[i] = choose(tables, i, state[i], eps, rng)
        if rules.sequential:
            for k in range(n - 1, 0, -1):   # Fisher-Yates
                j = rng.below(k + 1)
                order[k], order[j] = order[j], order[k]
        nx, ny, fail, arrived, d2n, gn, step_len, reward, any_fail = naive_joint_step(
            w, rules, x, y, parked, d2, g, actions, order)
        last = step == max_steps - 1
        for i in range(n):
            if parked[i]:
                continue
            robot_steps += 1
            moves[i] += 1
            ends = any_fail or arrived[i]
            r, terminal = reward[i], ends
            if last and not ends and config.train.truncation == "fail":
                r, terminal = -L, True
            s2 = 0 if ends else encode(w, nx[i], ny[i], d2n[i], gn[i])
            disc = gamma_diag if step_len[i] > 1.0 else gamma
            if learning:
                learn(tables, config, i, state[i], actions[i], r, s2, terminal, disc, rng)
            state[i] = s2
            g[i] = gn[i]
        x, y, d2 = nx, ny, d2n
        flags = 0
        for i in range(n):
            flags |= fail[i]
            if arrived[i]:
                parked[i] = True
        if any_fail:
            return robot_steps, False, flags, parked, moves
        if all(parked):
            return robot_steps, True, 0, parked, moves
    return robot_steps, False, STEP_LIMIT, parked, moves


def naive_test(q, config, state, episodes):
    """Greedy test of one run's kernel tables q from generator state ``state``: the sums
    of the metric readings (method.md 8) with the episodes and successes, by name."""
    from minibots.world import build_rules

    rules, w = build_rules(config), naive_world(config)
    tables, rng = Tables.from_array(q), Xoshiro(state)
    sums = dict.fromkeys(("episodes", "success", "robots_at_goal_sum", "joint_steps_sum",
                          "all_path_steps_sum"), 0.0)
    for _ in range(episodes):
        _, ok, _, parked, moves = naive_episode(tables, w, config, rules, rng, 0.0,
                                                learning=False)
        sums["episodes"] += 1
        sums["success"] += ok
        sums["robots_at_goal_sum"] += sum(parked) / len(parked)
        sums["all_path_steps_sum"] += sum(moves) / len(moves)
        if ok:
            sums["joint_steps_sum"] += max(moves)
    return sums


def naive_train(config, episodes=None, run_states=None):
    """Train every run of a config from its seeds (seeding.TRAIN streams).

    Returns per run (q, robot-steps, successes, final rng state, events), q in the kernel
    layout (robots, states, tables, actions) and events counting episode outcomes
    (failure causes by flag, "parked" = episodes ending with some robot parked).
    """
    from minibots import seeding
    from minibots.world import build_rules   # reading switches as booleans

    rules = build_rules(config)
    w = naive_world(config)
    episodes = config.train.episodes if episodes is None else episodes
    if run_states is None:
        run_states = seeding.states(config.train.seed, config.train.runs, seeding.TRAIN)
    n = len(w["goals"])
    n_states = (w["board_cm"] + 1) ** 2 * (9 if n > 1 else 1)
    n_tables = 1 if config.algorithm == SINGLE else 2
    results = []
    for state in run_states:
        rng = Xoshiro(state)
        tables = Tables(n, n_tables)
        steps = wins = 0
        events = {flag: 0 for flag in (OFF_BOARD, IN_ZONE, ON_OTHER_GOAL, COLLISION, STEP_LIMIT)}
        events["parked"] = 0
        for e in range(episodes):
            s, ok, flags, parked, _ = naive_episode(tables, w, config, rules, rng,
                                                    epsilon(config, e))
            n_parked = sum(parked)
            steps += s
            wins += ok
            events["parked"] += n_parked > 0
            for flag in events:
                if flag != "parked" and flags & flag:
                    events[flag] += 1
        results.append((tables.to_array(n_states), steps, wins, rng.state(), events))
    return results
