/* Brute-force nearest-template search (gait/match.h).
 *
 * The distance kernel streams the template array once; it is written so that
 * GCC vectorises it on its own (16 independent lanes per row, no aliasing,
 * rows a multiple of 16 floats) and is cloned for AVX-512, AVX2 and the
 * baseline, picked at load time, so that one binary runs everywhere. Built
 * at -O3 (see meson.build). Nothing here allocates per query.
 */
#include "gait/match.h"

#include <stdlib.h>
#include <string.h>

#define LANES 16
#define BLOCK 512 /* rows per distance block in the knn scan (2 KiB on the stack) */

size_t gait_match_stride(size_t dim)
{
    if (dim == 0)
        return GAIT_MATCH_ALIGN_FLOATS;
    return (dim + GAIT_MATCH_ALIGN_FLOATS - 1) / GAIT_MATCH_ALIGN_FLOATS * GAIT_MATCH_ALIGN_FLOATS;
}

float *gait_match_alloc(size_t n)
{
    if (n == 0 || n > ((size_t)-1) / sizeof(float) - GAIT_MATCH_ALIGN_BYTES)
        return NULL;
    size_t bytes = (n * sizeof(float) + GAIT_MATCH_ALIGN_BYTES - 1) / GAIT_MATCH_ALIGN_BYTES *
                   GAIT_MATCH_ALIGN_BYTES;
    float *p = aligned_alloc(GAIT_MATCH_ALIGN_BYTES, bytes);
    if (p)
        memset(p, 0, bytes);
    return p;
}

void gait_match_free(float *p)
{
    free(p);
}

/* not under ASan or TSan: GCC instruments the clones' resolver, which runs
 * while the program is relocated, before the sanitizer's runtime is up */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define GAIT_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define GAIT_CLONES
#endif

/* 16 floats in GCC's generic vectors: lowered to one AVX-512, two AVX or
 * four SSE registers by the clone being compiled. */
typedef float v16 __attribute__((vector_size(64)));

/* Unaligned load of 16 floats (vmovups); a macro, not a function, since
 * passing 64-byte vectors by value changes the ABI between the clones. */
#define LOAD16(dst, p) memcpy(&(dst), (p), sizeof(v16))

/* Sums of the 16 lanes of four accumulators, with whole-register shuffles
 * (log2 16 = 4 steps for all four rows at once) instead of 60 scalar adds:
 *   h = [a0 lo+hi | a1 lo+hi], [a2 .. | a3 ..]  (8 lanes per row)
 *   k = [a0 | a1 | a2 | a3]                      (4 lanes per row)
 *   then two in-group folds leave each row's sum in lane 4 r. */
#define HSUM4(a0, a1, a2, a3, out)                                                              \
    do {                                                                                        \
        v16 h0_ = __builtin_shufflevector(a0, a1, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20,  \
                                          21, 22, 23) +                                         \
                  __builtin_shufflevector(a0, a1, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, \
                                          28, 29, 30, 31);                                      \
        v16 h1_ = __builtin_shufflevector(a2, a3, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20,  \
                                          21, 22, 23) +                                         \
                  __builtin_shufflevector(a2, a3, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, \
                                          28, 29, 30, 31);                                      \
        v16 k_ = __builtin_shufflevector(h0_, h1_, 0, 1, 2, 3, 8, 9, 10, 11, 16, 17, 18, 19,    \
                                         24, 25, 26, 27) +                                      \
                 __builtin_shufflevector(h0_, h1_, 4, 5, 6, 7, 12, 13, 14, 15, 20, 21, 22, 23,  \
                                         28, 29, 30, 31);                                       \
        k_ += __builtin_shufflevector(k_, k_, 2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, \
                                      13);                                                      \
        k_ += __builtin_shufflevector(k_, k_, 1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, \
                                      14);                                                      \
        (out)[0] = k_[0];                                                                       \
        (out)[1] = k_[4];                                                                       \
        (out)[2] = k_[8];                                                                       \
        (out)[3] = k_[12];                                                                      \
    } while (0)

/* d2_i = sum_j (g_ij - q_j)^2 over the padded row (padding is zero in both).
 * Four rows at a time, each into its own accumulator register, then one
 * shuffle reduction for the four (HSUM4): the reduction costs a quarter
 * of a per-row one and the rows are read in address order. */
GAIT_CLONES
static void dist2_rows(const float *restrict G, size_t n, size_t stride, const float *restrict q,
                       float *restrict d2)
{
    size_t i = 0;
    for (; i + 4 <= n; i += 4) {
        const float *g0 = G + i * stride;
        v16 a0 = { 0 }, a1 = { 0 }, a2 = { 0 }, a3 = { 0 };
        /* rows one after the other: the loads walk memory in address
         * order, which the hardware prefetchers follow best */
#define ROW_ACC(acc, r)                                     \
        for (size_t j = 0; j < stride; j += LANES) {        \
            v16 t_, q_;                                      \
            LOAD16(t_, g0 + (r) * stride + j);               \
            LOAD16(q_, q + j);                               \
            t_ -= q_;                                        \
            acc += t_ * t_;                                  \
        }
        ROW_ACC(a0, 0)
        ROW_ACC(a1, 1)
        ROW_ACC(a2, 2)
        ROW_ACC(a3, 3)
#undef ROW_ACC
        HSUM4(a0, a1, a2, a3, d2 + i);
    }
    for (; i < n; i++) {
        const float *g = G + i * stride;
        v16 a = { 0 }, z = { 0 };
        for (size_t j = 0; j < stride; j += LANES) {
            v16 t, qv;
            LOAD16(t, g + j);
            LOAD16(qv, q + j);
            t -= qv;
            a += t * t;
        }
        float o[4];
        HSUM4(a, z, z, z, o);
        d2[i] = o[0];
    }
}

void gait_match_dist2(const float *gallery, size_t n, size_t stride, const float *query, float *d2)
{
    if (!gallery || !query || !d2 || n == 0)
        return;
    dist2_rows(gallery, n, stride, query, d2);
}

/* Max-heap on (score, index) kept in the caller's output arrays: the root
 * is the worst of the best k so far, so a new row enters only when it beats
 * it (one comparison for most rows). */
static int worse(float da, uint32_t ia, float db, uint32_t ib)
{
    return da > db || (da == db && ia > ib);
}

static void sift_down(float *d, uint32_t *ix, size_t n, size_t i)
{
    for (;;) {
        size_t l = 2 * i + 1, r = l + 1, m = i;
        if (l < n && worse(d[l], ix[l], d[m], ix[m]))
            m = l;
        if (r < n && worse(d[r], ix[r], d[m], ix[m]))
            m = r;
        if (m == i)
            return;
        float td = d[i];
        uint32_t ti = ix[i];
        d[i] = d[m];
        ix[i] = ix[m];
        d[m] = td;
        ix[m] = ti;
        i = m;
    }
}

static void sift_up(float *d, uint32_t *ix, size_t i)
{
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (!worse(d[i], ix[i], d[p], ix[p]))
            return;
        float td = d[i];
        uint32_t ti = ix[i];
        d[i] = d[p];
        ix[i] = ix[p];
        d[p] = td;
        ix[p] = ti;
        i = p;
    }
}

typedef struct topk {
    float *d;
    uint32_t *ix;
    size_t k, n;
} topk;

static void topk_push(topk *t, float s, uint32_t i)
{
    /* NaN never enters: it would poison the ordering. */
    if (s != s)
        return;
    if (t->n < t->k) {
        t->d[t->n] = s;
        t->ix[t->n] = i;
        sift_up(t->d, t->ix, t->n);
        t->n++;
    } else if (worse(t->d[0], t->ix[0], s, i)) {
        t->d[0] = s;
        t->ix[0] = i;
        sift_down(t->d, t->ix, t->n, 0);
    }
}

/* Heap sort in place: ascending. */
static void topk_finish(topk *t)
{
    for (size_t m = t->n; m > 1; m--) {
        float td = t->d[0];
        uint32_t ti = t->ix[0];
        t->d[0] = t->d[m - 1];
        t->ix[0] = t->ix[m - 1];
        t->d[m - 1] = td;
        t->ix[m - 1] = ti;
        sift_down(t->d, t->ix, m - 1, 0);
    }
}

size_t gait_match_topk(const float *score, size_t n, size_t k, uint32_t *idx, float *best)
{
    if (!score || !idx || !best || k == 0)
        return 0;
    topk t = { best, idx, k, 0 };
    for (size_t i = 0; i < n; i++)
        topk_push(&t, score[i], (uint32_t)i);
    topk_finish(&t);
    return t.n;
}

size_t gait_match_knn(const float *gallery, size_t n, size_t stride, const float *query, size_t k,
                      uint32_t *idx, float *d2)
{
    if (!gallery || !query || !idx || !d2 || k == 0 || n == 0)
        return 0;
    float blk[BLOCK];
    topk t = { d2, idx, k, 0 };
    for (size_t b = 0; b < n; b += BLOCK) {
        size_t m = n - b < BLOCK ? n - b : BLOCK;
        dist2_rows(gallery + b * stride, m, stride, query, blk);
        for (size_t i = 0; i < m; i++) {
            /* cheap reject first: most rows lose against the current k-th */
            if (t.n == t.k && !(blk[i] <= t.d[0]))
                continue;
            topk_push(&t, blk[i], (uint32_t)(b + i));
        }
    }
    topk_finish(&t);
    return t.n;
}
