/* Fixtures of the daemon's unit tests (test_engine, test_oom): a made-up
 * stride, Gaussian draws, a Schwartz-like normative band file and a store
 * with a trained engine over random signatures. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "fixture.h"
#include "gait/signature.h"

void dfx_make_stride(gait_stride *s)
{
    memset(s, 0, sizeof *s);
    s->side = GAIT_SIDE_LEFT;
    s->start_time_s = 1.0;
    s->end_time_s = 2.1;
    s->foot_off = 0.62;
    s->opp_foot_off = 0.12;
    s->opp_foot_strike = 0.5;
    for (int p = 0; p < GAIT_STRIDE_POINTS; p++) {
        double x = 2 * M_PI * p / 100.0;
        for (int k = 0; k < GAIT_SEG_COUNT; k++)
            s->segment_deg[k][p] = 20 * sin(x + k) + (k == GAIT_SEG_FOOT_L || k == GAIT_SEG_FOOT_R ? 80 : 0);
        s->joint_deg[GAIT_ANGLE_HIP_L][p] = 10 + 25 * cos(x);
        s->joint_deg[GAIT_ANGLE_KNEE_L][p] = 30 + 30 * sin(x);
        s->joint_deg[GAIT_ANGLE_ANKLE_L][p] = 5 * sin(2 * x);
        s->joint_deg[GAIT_ANGLE_HIP_R][p] = 10 + 25 * cos(x + M_PI);
        s->joint_deg[GAIT_ANGLE_KNEE_R][p] = 30 + 30 * sin(x + M_PI);
        s->joint_deg[GAIT_ANGLE_ANKLE_R][p] = NAN; /* an unknown curve is not sent */
    }
    s->st.stride_time_s = 1.1;
    s->st.stride_length_m = 1.3;
    s->st.speed_m_s = 1.2;
    s->st.cadence_steps_min = 109;
    s->st.step_length_m = 0.65;
    s->st.step_time_s = 0.55;
    s->st.stance_pct = 61;
    s->st.swing_pct = 39;
    s->st.double_support_pct = 22;
    s->quality.filled_fraction = 0.1;
    s->quality.nan_count = 0;
}

/* The same splitmix64 / Box-Muller as the core's band index
 * (gait_devmodel_gdi_from_normative), another seed: strides drawn from the
 * band independently of the ones the index was built on. */
static uint64_t t_sm64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

double dfx_gauss(uint64_t *x)
{
    double u = ((double) (t_sm64(x) >> 11) + 0.5) * 0x1p-53;
    double v = ((double) (t_sm64(x) >> 11) + 0.5) * 0x1p-53;
    return sqrt(-2.0 * log(u)) * cos(2.0 * M_PI * v);
}

/* Random raw signatures around per-subject means: ns subjects x nt
 * templates into the store (the last n_old of them under the previous
 * signature version), then the engine trained on them. */
gd_store *dfx_gallery_v(gd_engine *e, const char *dir, size_t ns, size_t nt,
                                  double *means, uint64_t *seed, size_t n_old)
{
    char path[512], msg[512];
    snprintf(path, sizeof path, "%s/g.db", dir);
    gd_store *st = NULL;
    assert_int_equal(gd_store_open(&st, path, msg, sizeof msg), 0);
    double *raw = malloc(GAIT_SIG_DIM * sizeof *raw);
    unsigned char *blob = malloc(nt * gd_template_size());
    gd_template_in *t = calloc(nt, sizeof *t);
    assert_non_null(raw);
    assert_non_null(blob);
    assert_non_null(t);
    for (size_t k = 0; k < ns; k++) {
        for (size_t i = 0; i < GAIT_SIG_DIM; i++)
            means[k * GAIT_SIG_DIM + i] = dfx_gauss(seed);
        for (size_t j = 0; j < nt; j++) {
            for (size_t i = 0; i < GAIT_SIG_DIM; i++)
                raw[i] = means[k * GAIT_SIG_DIM + i] + 0.1 * dfx_gauss(seed);
            gd_template_encode(raw, blob + j * gd_template_size());
            t[j] = (gd_template_in) { blob + j * gd_template_size(), gd_template_size(),
                                      k + n_old >= ns ? GAIT_SIG_VERSION - 1 : GAIT_SIG_VERSION,
                                      1, 1.0, (int) (j % 2) };
        }
        char id[24];
        snprintf(id, sizeof id, "s%02zu", k);
        gd_enroll_in in = { .subject_id = id, .source = "request", .client_id = "test" };
        uint32_t stored = 0;
        assert_int_equal(gd_store_enroll(st, &in, t, nt, 1, &stored, msg, sizeof msg), 0);
    }
    assert_int_equal(gd_engine_rebuild(e, st, NULL, NULL, msg, sizeof msg), 0);
    free(raw);
    free(blob);
    free(t);
    return st;
}

gd_store *dfx_gallery(gd_engine *e, const char *dir, size_t ns, size_t nt,
                                double *means, uint64_t *seed)
{
    return dfx_gallery_v(e, dir, ns, nt, means, seed, 0);
}

/* close and delete what dfx_gallery made (the store's files, dir) */
void dfx_gallery_free(gd_store *st, const char *dir, double *means)
{
    gd_store_close(st);
    char path[600], side[640];
    snprintf(path, sizeof path, "%s/g.db", dir);
    unlink(path);
    snprintf(side, sizeof side, "%s-wal", path);
    unlink(side);
    snprintf(side, sizeof side, "%s-shm", path);
    unlink(side);
    rmdir(dir);
    free(means);
}

/* A Schwartz-like normative band (rows [percent, lo, hi]) into a new
 * temporary file (path: a mkstemp template, filled in). */
void dfx_write_band(char *path)
{
    dfx_write_band_rows(path, 2);
}

void dfx_write_band_rows(char *path, int step)
{
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    assert_non_null(f);
    fprintf(f, "{\"Schwartz2008\":{\"Free\":{");
    static const char *names[4] = { "PelvisAngles", "HipAngles", "KneeAngles", "AnkleAngles" };
    for (int j = 0; j < 4; j++) {
        fprintf(f, "%s\"%s\":{\"X\":[", j ? "," : "", names[j]);
        for (int p = 0; p <= 100; p += step) {
            double x = 2 * M_PI * p / 100.0;
            double mean = j == 0 ? 10 + 2 * sin(2 * x) : j == 1 ? 15 + 25 * cos(x)
                        : j == 2 ? 30 - 28 * cos(x) + 8 * sin(2 * x) : 5 * sin(2 * x);
            double sd = 3 + 1.5 * sin(x) * sin(x);
            fprintf(f, "%s[%d,%.6f,%.6f]", p ? "," : "", p, mean - sd, mean + sd);
        }
        fprintf(f, "]}");
    }
    fprintf(f, "}}}");
    fclose(f);
}

