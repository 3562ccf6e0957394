/* Tight single-threaded C port of minibots.kernels.learning.train_run for scenario f,
 * double Q (DOUBLE), default reading switches (simultaneous moves, parked obstacles,
 * per-cm step cost, new gradient, truncation = fail, per-step discount).
 * The numbers (board, cells, starts, closeness, rewards, schedule, rng state) come
 * from the dump written by compare.py (run.sh builds and runs everything).
 *
 * usage: ./grid DUMP.txt EPISODES [Q_OUT.bin]
 * Prints robot-steps, successes, final rng state, training seconds and rates.
 * Build: gcc -O3 -march=native -ffp-contract=off -o grid grid.c -lm
 * (-DSIMD_ARGMAX: the greedy argmax with AVX instructions, the same tie mask)
 * (-ffp-contract=off is required for bit-identity: GNU C mode otherwise fuses
 *  q + eta*(target-q) etc. into FMAs, which numba/LLVM without fastmath does not do.)
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "common.h"

#define NR 4            /* robots (scenario f), a compile-time constant */
#define PREFETCH(p) __builtin_prefetch((p), 0, 3)
#define NA 8            /* actions */
#define MAX_START_DRAWS 100000
#define OFF_BOARD 1
#define IN_ZONE 2
#define ON_OTHER_GOAL 4
#define COLLISION 8
#define STEP_LIMIT 16
#define ZONE 1
#define OTHER_GOAL 2
#define OWN_GOAL 3

static const int ACTION_DX[NA] = {1, 1, 0, -1, -1, -1, 0, 1};
static const int ACTION_DY[NA] = {0, 1, 1, 1, 0, -1, -1, -1};

/* ---- world / rules (from the dump) ---- */
static int size, n_states, no_neighbour, state_stride, min_spacing2, start_w;
static int8_t *cell;            /* (NR, size, size) */
static int *start_cells;        /* (NR, start_w) */
static int start_count[NR];
static double *closeness;       /* (no_neighbour + 1) */
static int *dist_class;         /* (no_neighbour + 1) */
static double K, C, L, GAMMA, ETA, EPS_START, EPS_DECAY;
static int MAX_STEPS, CD2, EPS_EVERY, EXPLORE_END;
static double SQRT2;

static void require(const char *name, long want) {
    if (geti(name) != want) { fprintf(stderr, "%s != %ld: not the hard-coded case\n", name, want); exit(1); }
}

/* ---- draws (next_u64 and uniform in common.h) ---- */
static inline int below(rng_t *r, uint64_t n) { return (int)(((next_u64(r) >> 32) * n) >> 32); }
static inline int coin(rng_t *r) { return (next_u64(r) >> 63) == 1; }

/* numba's float ** int64: exponentiation by squaring (math.pow above 0x10000) */
static double int_power(double a, long b) {
    double r = 1.0;
    int invert = b < 0;
    long e = invert ? -b : b;
    if (e > 0x10000) return pow(a, (double)b);
    while (e != 0) {
        if (e & 1) r *= a;
        e >>= 1;
        a *= a;
    }
    return invert ? 1.0 / r : r;
}
static double epsilon_at(long episode) {
    if (episode >= EXPLORE_END) return 0.0;
    return EPS_START * int_power(EPS_DECAY, episode / EPS_EVERY);
}

/* ---- Q: (NR, n_states, 2, NA) ---- */
static double *Q;
static inline double *row(int i, int s) { return Q + ((size_t)i * n_states + s) * (2 * NA); }

/* tie mask -> pick: drop the lowest tied action below(count) times, take the lowest */
static inline int pick(unsigned tied, rng_t *r) {
    int count = __builtin_popcount(tied);
    if (count > 1)
        for (int k = below(r, count); k > 0; k--) tied &= tied - 1;
    return __builtin_ctz(tied);
}
static inline double mx(double a, double b) { return b > a ? b : a; }
#ifdef SIMD_ARGMAX
#include <immintrin.h>
static inline unsigned tied_of(__m256d v0, __m256d v1) {
    __m256d m = _mm256_max_pd(v0, v1);
    __m128d h = _mm_max_pd(_mm256_castpd256_pd128(m), _mm256_extractf128_pd(m, 1));
    h = _mm_max_sd(h, _mm_unpackhi_pd(h, h));
    __m256d best = _mm256_broadcastsd_pd(h);
    unsigned lo = _mm256_movemask_pd(_mm256_cmp_pd(v0, best, _CMP_EQ_OQ));
    unsigned hi = _mm256_movemask_pd(_mm256_cmp_pd(v1, best, _CMP_EQ_OQ));
    return lo | (hi << 4);
}
static inline int argmax_sum(const double *q, rng_t *r) {
    __m256d v0 = _mm256_add_pd(_mm256_loadu_pd(q), _mm256_loadu_pd(q + 8));
    __m256d v1 = _mm256_add_pd(_mm256_loadu_pd(q + 4), _mm256_loadu_pd(q + 12));
    return pick(tied_of(v0, v1), r);
}
static inline int argmax_one(const double *q, rng_t *r) {
    return pick(tied_of(_mm256_loadu_pd(q), _mm256_loadu_pd(q + 4)), r);
}
#else
/* argmax of A + B */
static inline int argmax_sum(const double *q, rng_t *r) {
    double best = q[0] + q[NA];
    for (int a = 1; a < NA; a++) { double v = q[a] + q[NA + a]; best = v > best ? v : best; }
    unsigned tied = 0;
    for (int a = 0; a < NA; a++) tied |= (unsigned)((q[a] + q[NA + a]) == best) << a;
    return pick(tied, r);
}
/* argmax of one table (q points at its 8 values) */
static inline int argmax_one(const double *q, rng_t *r) {
    double best = q[0];
    for (int a = 1; a < NA; a++) best = q[a] > best ? q[a] : best;
    unsigned tied = 0;
    for (int a = 0; a < NA; a++) tied |= (unsigned)(q[a] == best) << a;
    return pick(tied, r);
}

#endif
static inline int encode_state(int x, int y, int d2, int g) {
    int s = x * size + y;
    if (state_stride == 1) return s;
    return (s * 3 + dist_class[d2]) * 3 + (g + 1);
}

/* one episode, learning; returns robot-steps (sets *success), -1 if no start */
static long run_episode(rng_t *rng, double eps, int *success) {
    int x[NR], y[NR], nx[NR], ny[NR], d2[NR], d2n[NR], gn[NR] = {0};
    int state[NR], state_new[NR], action[NR], fail[NR];
    int parked[NR], arrived[NR];
    double step_len[NR], reward[NR];

    /* draw_starts */
    int ok = 0;
    for (int tries = 0; tries < MAX_START_DRAWS && !ok; tries++) {
        for (int i = 0; i < NR; i++) {
            int p = start_cells[i * start_w + below(rng, start_count[i])];
            x[i] = p / size;
            y[i] = p % size;
        }
        ok = 1;
        for (int i = 0; i < NR && ok; i++)
            for (int j = i + 1; j < NR; j++) {
                int dx = x[i] - x[j], dy = y[i] - y[j];
                if (dx * dx + dy * dy < min_spacing2) { ok = 0; break; }
            }
    }
    if (!ok) return -1;
    for (int i = 0; i < NR; i++) { parked[i] = 0; d2[i] = no_neighbour; }
    for (int i = 0; i < NR; i++)
        for (int j = i + 1; j < NR; j++) {
            int dx = x[i] - x[j], dy = y[i] - y[j], e = dx * dx + dy * dy;
            if (e < d2[i]) d2[i] = e;
            if (e < d2[j]) d2[j] = e;
        }
    for (int i = 0; i < NR; i++) {
        state[i] = encode_state(x[i], y[i], d2[i], 0);
        PREFETCH(row(i, state[i]));
        PREFETCH(row(i, state[i]) + NA);
    }
    long robot_steps = 0;
    int n_parked = 0;
    *success = 0;
    for (int t = 0; t < MAX_STEPS; t++) {
        /* actions */
        for (int i = 0; i < NR; i++) {
            if (parked[i]) continue;
            if (eps > 0.0 && uniform(rng) < eps) action[i] = below(rng, NA);
            else action[i] = argmax_sum(row(i, state[i]), rng);
        }
        /* joint_step, simultaneous */
        for (int i = 0; i < NR; i++) {
            nx[i] = x[i]; ny[i] = y[i]; fail[i] = 0; arrived[i] = 0; step_len[i] = 0.0;
        }
        for (int i = 0; i < NR; i++) {
            if (parked[i]) continue;
            int a = action[i];
            int px = x[i] + ACTION_DX[a], py = y[i] + ACTION_DY[a];
            nx[i] = px; ny[i] = py;
            step_len[i] = (a & 1) ? SQRT2 : 1.0;
            if (px < 0 || py < 0 || px >= size || py >= size) { fail[i] |= OFF_BOARD; continue; }
            int code = cell[(i * size + px) * size + py];
            if (code == ZONE) fail[i] |= IN_ZONE;
            else if (code == OTHER_GOAL) fail[i] |= ON_OTHER_GOAL;
            else arrived[i] = code == OWN_GOAL;
        }
        for (int i = 0; i < NR; i++) d2n[i] = no_neighbour;
        for (int i = 0; i < NR; i++)
            for (int j = i + 1; j < NR; j++) {
                if (parked[i] && parked[j]) continue;   /* parked_obstacles: otherwise counted */
                int dx = nx[i] - nx[j], dy = ny[i] - ny[j], e = dx * dx + dy * dy;
                if (e < d2n[i]) d2n[i] = e;
                if (e < d2n[j]) d2n[j] = e;
                if (e <= CD2) { fail[i] |= COLLISION; fail[j] |= COLLISION; }
            }
        int any_fail = 0;
        for (int i = 0; i < NR; i++) {
            if (parked[i]) continue;
            int gg = (d2n[i] > d2[i]) - (d2n[i] < d2[i]);
            gn[i] = gg;
            if (fail[i]) { any_fail = 1; reward[i] = -L; }
            else if (arrived[i]) reward[i] = L;
            else {
                double b = gg < 0 ? 1.5 : 1.0;          /* gradient_new */
                double r = -(b * K * closeness[d2n[i]] + C);
                r *= step_len[i];                       /* step_cost_per_cm */
                reward[i] = r;
            }
        }
        int last = t == MAX_STEPS - 1;
        for (int i = 0; i < NR; i++) {
            state_new[i] = 0;
            if (!(parked[i] || any_fail || arrived[i])) {
                state_new[i] = encode_state(nx[i], ny[i], d2n[i], gn[i]);
                PREFETCH(row(i, state_new[i]));
                PREFETCH(row(i, state_new[i]) + NA);
            }
        }
        /* updates */
        for (int i = 0; i < NR; i++) {
            if (parked[i]) continue;
            robot_steps++;
            int terminal = any_fail || arrived[i];
            double rew = reward[i];
            if (last && !terminal) { rew = -L; terminal = 1; }   /* truncation_fail */
            int s2 = state_new[i];
            /* double Q update; discount per step */
            int tb = coin(rng) ? 0 : 1;
            double target = rew;
            if (!terminal) {
                const double *q2 = row(i, s2);
                int a2 = argmax_one(q2 + tb * NA, rng);
                target += GAMMA * q2[(1 - tb) * NA + a2];
            }
            double *qa = row(i, state[i]) + tb * NA + action[i];
            *qa += ETA * (target - *qa);
            state[i] = s2;
        }
        for (int i = 0; i < NR; i++) {
            x[i] = nx[i]; y[i] = ny[i]; d2[i] = d2n[i];
            if (arrived[i]) { parked[i] = 1; n_parked++; }
        }
        if (any_fail) break;
        if (n_parked == NR) { *success = 1; break; }
    }
    return robot_steps;
}

int main(int argc, char **argv) {
    if (argc < 3) { fprintf(stderr, "usage: %s DUMP.txt EPISODES [Q_OUT.bin]\n", argv[0]); return 2; }
    read_dump(argv[1]);
    long episodes = strtol(argv[2], NULL, 10);
    SQRT2 = sqrt(2.0);

    size = geti("size");
    if (get("goal_x", -1)->n != NR) { fprintf(stderr, "robots != %d\n", NR); return 1; }
    item_t *it = get("cell", (long)NR * size * size);
    cell = malloc(it->n);
    for (long k = 0; k < it->n; k++) cell[k] = (int8_t)strtol(it->v[k], NULL, 10);
    it = get("start_cells", -1);
    start_w = it->n / NR;
    start_cells = malloc(sizeof(int) * it->n);
    for (long k = 0; k < it->n; k++) start_cells[k] = strtol(it->v[k], NULL, 10);
    it = get("start_count", NR);
    for (int k = 0; k < NR; k++) start_count[k] = strtol(it->v[k], NULL, 10);
    min_spacing2 = geti("min_spacing2");
    no_neighbour = geti("no_neighbour");
    it = get("closeness", no_neighbour + 1);
    closeness = malloc(sizeof(double) * it->n);
    for (long k = 0; k < it->n; k++) closeness[k] = strtod(it->v[k], NULL);
    it = get("dist_class", no_neighbour + 1);
    dist_class = malloc(sizeof(int) * it->n);
    for (long k = 0; k < it->n; k++) dist_class[k] = strtol(it->v[k], NULL, 10);
    state_stride = geti("state_stride");
    n_states = geti("n_states");
    K = getd("k"); C = getd("c"); L = getd("L"); GAMMA = getd("gamma"); ETA = getd("eta");
    EPS_START = getd("eps_start"); EPS_DECAY = getd("eps_decay");
    MAX_STEPS = geti("max_steps"); CD2 = geti("collision_d2");
    EPS_EVERY = geti("eps_every"); EXPLORE_END = geti("explore_end");
    require("algorithm", 1);           /* DOUBLE */
    require("step_cost_per_cm", 1);
    require("gradient_new", 1);
    require("sequential", 0);
    require("parked_obstacles", 1);
    require("truncation_fail", 1);
    require("discount_per_cm", 0);
    it = get("q_shape", 4);
    if (strtol(it->v[0], 0, 10) != NR || strtol(it->v[1], 0, 10) != n_states ||
        strtol(it->v[2], 0, 10) != 2 || strtol(it->v[3], 0, 10) != NA) {
        fprintf(stderr, "unexpected q shape\n"); return 1;
    }
    it = get("rng", 4);
    rng_t rng = {strtoull(it->v[0], 0, 10), strtoull(it->v[1], 0, 10),
                 strtoull(it->v[2], 0, 10), strtoull(it->v[3], 0, 10)};

    size_t qn = (size_t)NR * n_states * 2 * NA;
    Q = aligned_alloc(64, qn * sizeof(double));
    if (!Q) return 1;
    memset(Q, 0, qn * sizeof(double));

    long robot_steps = 0, wins = 0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long e = 0; e < episodes; e++) {
        int success;
        long steps = run_episode(&rng, epsilon_at(e), &success);
        if (steps < 0) { fprintf(stderr, "start draw failed\n"); return 1; }
        robot_steps += steps;
        wins += success;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double sec = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);

    printf("episodes %ld robot_steps %ld wins %ld\n", episodes, robot_steps, wins);
    printf("rng %llu %llu %llu %llu\n", (unsigned long long)rng.s0, (unsigned long long)rng.s1,
           (unsigned long long)rng.s2, (unsigned long long)rng.s3);
    printf("seconds %.4f episodes/s %.0f M robot-steps/s %.2f ns/robot-step %.2f\n", sec,
           episodes / sec, robot_steps / sec / 1e6, sec * 1e9 / robot_steps);
    if (argc > 3) {
        FILE *f = fopen(argv[3], "wb");
        fwrite(Q, sizeof(double), qn, f);
        fclose(f);
    }
    return 0;
}
