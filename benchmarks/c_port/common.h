/* What the C ports share: the reader of the text dumps that compare.py and
 * compare_physics.py write (lines `NAME COUNT v1 v2 ...`, floats in C99 hex) and the
 * xoshiro256** generator of minibots/kernels/rng.py. Include after the C headers. */
#ifndef C_PORT_COMMON_H
#define C_PORT_COMMON_H

/* ---- dump reader ---- */
typedef struct { char name[64]; long n; char **v; } item_t;
static item_t items[64];
static int n_items;

static void read_dump(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) { perror(path); exit(1); }
    char name[64];
    long n;
    while (n_items < 64 && fscanf(f, "%63s %ld", name, &n) == 2) {
        item_t *it = &items[n_items++];
        strcpy(it->name, name);
        it->n = n;
        it->v = malloc(sizeof(char *) * (n > 0 ? n : 1));
        char buf[128];
        for (long k = 0; k < n; k++) {
            if (fscanf(f, "%127s", buf) != 1) { fprintf(stderr, "bad dump\n"); exit(1); }
            it->v[k] = strdup(buf);
        }
    }
    fclose(f);
}
static item_t *get(const char *name, long n) {
    for (int k = 0; k < n_items; k++)
        if (!strcmp(items[k].name, name)) {
            if (n >= 0 && items[k].n != n) {
                fprintf(stderr, "%s: %ld values, expected %ld\n", name, items[k].n, n);
                exit(1);
            }
            return &items[k];
        }
    fprintf(stderr, "missing %s\n", name);
    exit(1);
}
static inline long geti(const char *name) { return strtol(get(name, 1)->v[0], NULL, 10); }
static inline double getd(const char *name) { return strtod(get(name, 1)->v[0], NULL); }
static inline void getd_array(const char *name, long n, double *out) {
    item_t *it = get(name, n);
    for (long k = 0; k < n; k++) out[k] = strtod(it->v[k], NULL);
}
static inline void geti_array(const char *name, long n, int64_t *out) {
    item_t *it = get(name, n);
    for (long k = 0; k < n; k++) out[k] = strtoll(it->v[k], NULL, 10);
}
static inline void getu_array(const char *name, long n, uint64_t *out) {
    item_t *it = get(name, n);
    for (long k = 0; k < n; k++) out[k] = strtoull(it->v[k], NULL, 10);
}

/* ---- xoshiro256** (minibots/kernels/rng.py) ---- */
typedef struct { uint64_t s0, s1, s2, s3; } rng_t;
static inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
static inline uint64_t next_u64(rng_t *r) {
    uint64_t result = rotl(r->s1 * 5, 7) * 9;
    uint64_t t = r->s1 << 17;
    r->s2 ^= r->s0;
    r->s3 ^= r->s1;
    r->s1 ^= r->s2;
    r->s0 ^= r->s3;
    r->s2 ^= t;
    r->s3 = rotl(r->s3, 45);
    return result;
}
static inline double uniform(rng_t *r) { return (double)(next_u64(r) >> 11) * 0x1p-53; }

#endif
