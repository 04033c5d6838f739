/* Benchmark of the brute-force matcher: one query against 1e3..1e6
 * templates of dimension 64, k = 10, against the machine's streaming read
 * bandwidth (measured here: a vectorised sum over a 256 MiB buffer) and
 * against OpenCV's BFMatcher (NORM_L2, knnMatch) and FlannBasedMatcher
 * (KD-trees; built up to 1e5 rows, its training time is not counted).
 * One JSON object per line: name, value, unit, peer, peer_value, ratio. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gait/cvstats.h"
#include "gait/match.h"
#include "testutil.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* sum with 16 independent accumulators: a pure streaming read */
static float stream_sum(const float *restrict x, size_t n)
{
    float acc[16] = { 0 };
    for (size_t i = 0; i + 16 <= n; i += 16)
        for (size_t l = 0; l < 16; l++)
            acc[l] += x[i + l];
    float s = 0.0f;
    for (size_t l = 0; l < 16; l++)
        s += acc[l];
    return s;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void line(const char *name, double v, const char *unit, const char *peer, double pv,
                 double ratio)
{
    printf("{\"name\": \"%s\", \"value\": %.6g, \"unit\": \"%s\", \"peer\": \"%s\", "
           "\"peer_value\": %.6g, \"ratio\": %.4g}\n", name, v, unit, peer, pv, ratio);
    fflush(stdout);
}

int main(void)
{
    const size_t dim = 64, stride = gait_match_stride(dim), k = 10;
    const size_t nmax = 1000000;
    /* bandwidth: best of 5 passes over 256 MiB */
    size_t nb = (256u << 20) / sizeof(float);
    float *buf = gait_match_alloc(nb);
    if (!buf)
        return 1;
    for (size_t i = 0; i < nb; i++)
        buf[i] = (float)(i & 1023) * 1e-3f;
    double bw = 0.0;
    volatile float sink = 0.0f;
    for (int r = 0; r < 5; r++) {
        double t0 = now();
        sink += stream_sum(buf, nb);
        double t = now() - t0;
        double g = (double)nb * sizeof(float) / t / 1e9;
        if (g > bw)
            bw = g;
    }
    gait_match_free(buf);
    line("memory_stream_read_bandwidth", bw, "GB/s", "none", 0.0, 1.0);

    unsigned long long seed = 1;
    float *g = gait_match_alloc(nmax * stride);
    float *q = gait_match_alloc(stride);
    if (!g || !q)
        return 1;
    for (size_t i = 0; i < nmax * stride; i++)
        g[i] = (i % stride) < dim ? (float)gait_test_rand(&seed, -1, 1) : 0.0f;
    for (size_t i = 0; i < dim; i++)
        q[i] = (float)gait_test_rand(&seed, -1, 1);
    const size_t sizes[] = { 1000, 10000, 100000, 1000000 };
    const char *tags[] = { "1e3", "1e4", "1e5", "1e6" };
    for (size_t si = 0; si < 4; si++) {
        size_t n = sizes[si];
        int reps = n >= 1000000 ? 9 : n >= 100000 ? 21 : 101;
        double tm[101];
        uint32_t idx[10];
        float d2[10];
        for (int r = 0; r < reps; r++) {
            double t0 = now();
            gait_match_knn(g, n, stride, q, k, idx, d2);
            tm[r] = now() - t0;
        }
        qsort(tm, (size_t)reps, sizeof tm[0], cmp_d);
        double t_ours = tm[reps / 2];
        double gbs = (double)n * stride * sizeof(float) / t_ours / 1e9;
        char name[96];
        snprintf(name, sizeof name, "match_knn_%s_d64_bandwidth", tags[si]);
        line(name, gbs, "GB/s", "memory_stream_read_bandwidth", bw, gbs / bw);
        /* peers */
        const gait_cv_matcher_kind kinds[2] = { GAIT_CV_BF_L2, GAIT_CV_FLANN };
        const char *pname[2] = { "cv_bfmatcher_l2_knn", "cv_flann_knn" };
        for (int kk = 0; kk < 2; kk++) {
            if (kinds[kk] == GAIT_CV_FLANN && n > 100000)
                continue;
            gait_cv_matcher *m = NULL;
            gait_error err;
            if (gait_cv_matcher_setup(&m, kinds[kk], g, n, dim, stride, &err)) {
                fprintf(stderr, "%s\n", err.msg);
                continue;
            }
            int ci[10];
            float cd[10];
            size_t got;
            int preps = reps > 21 ? 21 : reps;
            double pt[21];
            int bad = 0;
            for (int r = 0; r < preps && !bad; r++) {
                double t0 = now();
                bad = gait_cv_matcher_knn(m, q, k, ci, cd, &got, &err);
                pt[r] = now() - t0;
            }
            if (bad) {
                fprintf(stderr, "%s: %s\n", pname[kk], err.msg);
                gait_cv_matcher_cleanup(m);
                continue;
            }
            qsort(pt, (size_t)preps, sizeof pt[0], cmp_d);
            double t_peer = pt[preps / 2];
            /* the exact peer must agree on the nearest template */
            if (kinds[kk] == GAIT_CV_BF_L2 && got && (uint32_t)ci[0] != idx[0])
                fprintf(stderr, "warning: BFMatcher nearest %d, ours %u\n", ci[0], idx[0]);
            snprintf(name, sizeof name, "match_knn_%s_d64_time", tags[si]);
            line(name, t_ours * 1e3, "ms", pname[kk], t_peer * 1e3, t_peer / t_ours);
            gait_cv_matcher_cleanup(m);
        }
    }
    gait_match_free(g);
    gait_match_free(q);
    (void)sink;
    return 0;
}
