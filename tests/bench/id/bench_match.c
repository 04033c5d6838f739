/* Benchmark of the brute-force matcher: one query against 1e3..1e6
 * templates of dimension 64, k = 10, against the machine's streaming read
 * bandwidth (measured here: a vectorised sum over a 256 MiB buffer) and
 * against OpenCV's BFMatcher (NORM_L2, knnMatch) and FlannBasedMatcher
 * (KD-trees; built up to 1e5 rows, its training time is not counted),
 * BFMatcher both single-threaded (cv::setNumThreads(0), the fair peer of
 * this single-thread scan) and with OpenCV's default threads. Every rep
 * times a streaming read of the same rows, ours and the peers back to
 * back, so that the ratios hold under a shared machine's varying load.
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
        double t0 = gait_test_wall_s();
        sink += stream_sum(buf, nb);
        double t = gait_test_wall_s() - t0;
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
    enum { MAXR = 41 };
    for (size_t si = 0; si < 4; si++) {
        size_t n = sizes[si];
        int reps = n >= 1000000 ? 11 : n >= 100000 ? 21 : MAXR;
        /* peers trained first, so that every rep below times the stream
         * read, ours and the peers back to back under the same load */
        gait_cv_matcher *pm[3] = { NULL, NULL, NULL };
        const char *pname[3] = { "cv_bfmatcher_l2_knn_1thread", "cv_bfmatcher_l2_knn",
                                 "cv_flann_knn" };
        const gait_cv_matcher_kind pk[3] = { GAIT_CV_BF_L2, GAIT_CV_BF_L2, GAIT_CV_FLANN };
        gait_error err;
        for (int p = 0; p < 3; p++) {
            if (pk[p] == GAIT_CV_FLANN && n > 100000)
                continue; /* KD-tree build of 1e6 x 64 takes minutes */
            if (p == 1 && pm[0]) /* the same BFMatcher, OpenCV's default threads */
                continue;
            if (gait_cv_matcher_setup(&pm[p], pk[p], g, n, dim, stride, &err))
                fprintf(stderr, "%s: %s\n", pname[p], err.msg);
        }
        double ts[MAXR], to[MAXR], tp[3][MAXR];
        uint32_t idx[10];
        float d2[10];
        int ci[10];
        float cd[10];
        size_t got;
        int prev = gait_cv_set_threads(-1);
        for (int r = 0; r < reps; r++) {
            double t0 = gait_test_wall_s();
            sink += stream_sum(g, n * stride);
            double t1 = gait_test_wall_s();
            gait_match_knn(g, n, stride, q, k, idx, d2);
            double t2 = gait_test_wall_s();
            ts[r] = t1 - t0;
            to[r] = t2 - t1;
            for (int p = 0; p < 3; p++) {
                gait_cv_matcher *m = p == 1 ? pm[0] : pm[p];
                tp[p][r] = NAN;
                if (!m)
                    continue;
                gait_cv_set_threads(p == 0 ? 0 : prev);
                double t3 = gait_test_wall_s();
                int bad = gait_cv_matcher_knn(m, q, k, ci, cd, &got, &err);
                tp[p][r] = bad ? NAN : gait_test_wall_s() - t3;
                if (bad)
                    fprintf(stderr, "%s: %s\n", pname[p], err.msg);
                else if (pk[p] == GAIT_CV_BF_L2 && got && (uint32_t)ci[0] != idx[0])
                    fprintf(stderr, "warning: BFMatcher nearest %d, ours %u\n", ci[0], idx[0]);
            }
            gait_cv_set_threads(prev);
        }
        qsort(ts, (size_t)reps, sizeof ts[0], cmp_d);
        qsort(to, (size_t)reps, sizeof to[0], cmp_d);
        double bytes = (double)n * stride * sizeof(float);
        double bw_n = bytes / ts[reps / 2] / 1e9, t_ours = to[reps / 2];
        double gbs = bytes / t_ours / 1e9;
        char name[96];
        snprintf(name, sizeof name, "match_knn_%s_d64_bandwidth", tags[si]);
        line(name, gbs, "GB/s", "stream_read_same_buffer", bw_n, gbs / bw_n);
        snprintf(name, sizeof name, "match_knn_%s_d64_bandwidth_vs_large_stream", tags[si]);
        line(name, gbs, "GB/s", "memory_stream_read_bandwidth", bw, gbs / bw);
        for (int p = 0; p < 3; p++) {
            if (!pm[p == 1 ? 0 : p])
                continue;
            qsort(tp[p], (size_t)reps, sizeof tp[p][0], cmp_d);
            double t_peer = tp[p][reps / 2];
            snprintf(name, sizeof name, "match_knn_%s_d64_time", tags[si]);
            line(name, t_ours * 1e3, "ms", pname[p], t_peer * 1e3, t_peer / t_ours);
        }
        gait_cv_matcher_cleanup(pm[0]);
        gait_cv_matcher_cleanup(pm[2]);
    }
    gait_match_free(g);
    gait_match_free(q);
    (void)sink;
    return 0;
}
