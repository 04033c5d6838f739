/* Identification model, gallery, identify, fusion: independent checks
 * (closed-form normalisation and Fisher direction), synthetic walkers not
 * seen in training, serialisation round trips, no allocation per query. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "alloc_count.h"
#include "base/la.h"
#include "gait/ident.h"
#include "gait/match.h"
#include "synth.h"

/* Plain space, lengths only: the template is (x - mean) / sd per used
 * feature, in column order (stature first). */
static void test_plain_normalisation(void **state)
{
    (void)state;
    unsigned long long seed = 3;
    enum { S = 6, R = 5, N = S * R };
    double *raw = malloc(N * GAIT_SIG_DIM * sizeof *raw);
    int64_t subj[N];
    for (int s = 0; s < S; s++) {
        synth_subject ss;
        synth_subject_make(&ss, &seed);
        for (int r = 0; r < R; r++) {
            synth_stride(&ss, 1.0, &seed, raw + (s * R + r) * GAIT_SIG_DIM);
            subj[s * R + r] = 100 + s;
        }
    }
    gait_idmodel_config cfg;
    gait_idmodel_config_default(&cfg);
    cfg.groups = GAIT_FEAT_LENGTHS;
    cfg.space = GAIT_ID_SPACE_PLAIN;
    gait_idmodel *m = NULL;
    gait_error err;
    assert_int_equal(gait_idmodel_train(&cfg, raw, subj, N, &m, &err), 0);
    assert_int_equal(gait_idmodel_dim(m), GAIT_SIG_N_LENGTHS);
    float t[16];
    assert_int_equal(gait_idmodel_project(m, raw, t, NULL, &err), 0);
    for (int j = 0; j < GAIT_SIG_N_LENGTHS; j++) {
        double mu = 0, s2 = 0;
        for (int i = 0; i < N; i++)
            mu += raw[i * GAIT_SIG_DIM + j];
        mu /= N;
        for (int i = 0; i < N; i++)
            s2 += pow(raw[i * GAIT_SIG_DIM + j] - mu, 2);
        double sd = sqrt(s2 / (N - 1));
        assert_true(fabs(t[j] - (raw[j] - mu) / sd) < 1e-5);
    }
    for (int j = GAIT_SIG_N_LENGTHS; j < 16; j++)
        assert_true(t[j] == 0.0f);
    /* a NaN is imputed by the mean: contributes 0 and is counted */
    double x[GAIT_SIG_DIM];
    memcpy(x, raw, sizeof x);
    x[0] = NAN;
    size_t nn = 0;
    assert_int_equal(gait_idmodel_project(m, x, t, &nn, &err), 0);
    assert_int_equal(nn, 1);
    assert_true(t[0] == 0.0f);
    gait_idmodel_free(m);
    free(raw);
}

/* Two classes of r rows each (rows 0..r, r..n of raw, the first d
 * features): their means and scale x the pooled within-class scatter (d x d). */
static void two_class_scatter(const double *raw, int n, int r, size_t d, double scale, double *mu0,
                              double *mu1, double *S)
{
    double *mu[2] = { mu0, mu1 };
    memset(mu0, 0, d * sizeof *mu0);
    memset(mu1, 0, d * sizeof *mu1);
    memset(S, 0, d * d * sizeof *S);
    for (int i = 0; i < n; i++)
        for (size_t j = 0; j < d; j++)
            mu[i >= r][j] += raw[i * GAIT_SIG_DIM + j] / r;
    for (int i = 0; i < n; i++)
        for (size_t j = 0; j < d; j++)
            for (size_t k = 0; k < d; k++)
                S[j * d + k] += (raw[i * GAIT_SIG_DIM + j] - mu[i >= r][j]) *
                                (raw[i * GAIT_SIG_DIM + k] - mu[i >= r][k]) * scale;
}

/* |cos| between a one-dimensional model's direction in raw coordinates
 * (its response to small perturbations of each of the first d features of
 * raw, by finite differences) and Fisher's S^-1 (mu0 - mu1); S (d x d) is
 * overwritten by its Cholesky factor. */
static double fisher_cos(const gait_idmodel *m, const double *raw, size_t d, double *S,
                         const double *mu0, const double *mu1)
{
    double w[GAIT_SIG_DIM], dir[GAIT_SIG_DIM], x[GAIT_SIG_DIM];
    float t0[16], t1[16];
    gait_error err;
    for (size_t j = 0; j < d; j++)
        w[j] = mu0[j] - mu1[j];
    assert_int_equal(gait_la_chol(d, S), 0);
    gait_la_chol_solve(d, S, w);
    memcpy(x, raw, sizeof x);
    gait_idmodel_project(m, x, t0, NULL, &err);
    for (size_t j = 0; j < d; j++) {
        double h = 1e-3 * fabs(x[j]);
        x[j] += h;
        gait_idmodel_project(m, x, t1, NULL, &err);
        x[j] -= h;
        dir[j] = ((double)t1[0] - t0[0]) / h;
    }
    return fabs(gait_la_dot(d, dir, w) / (gait_la_norm2(d, dir) * gait_la_norm2(d, w)));
}

/* Two classes, no shrinkage: the single LDA direction is Fisher's
 * w ~ Sw^-1 (mu_1 - mu_2) in raw coordinates (scale-invariant). */
static void test_fisher_direction(void **state)
{
    (void)state;
    unsigned long long seed = 8;
    enum { R = 40, N = 2 * R, D = GAIT_SIG_N_LENGTHS };
    double *raw = malloc(N * GAIT_SIG_DIM * sizeof *raw);
    int64_t subj[N];
    synth_subject a, b;
    synth_subject_make(&a, &seed);
    synth_subject_make(&b, &seed);
    for (int i = 0; i < N; i++) {
        synth_stride(i < R ? &a : &b, 3.0, &seed, raw + i * GAIT_SIG_DIM);
        subj[i] = i < R ? 1 : 2;
    }
    gait_idmodel_config cfg;
    gait_idmodel_config_default(&cfg);
    cfg.groups = GAIT_FEAT_LENGTHS;
    cfg.reg = 0.0;
    cfg.calib_loso = 0;
    gait_idmodel *m = NULL;
    gait_error err;
    assert_int_equal(gait_idmodel_train(&cfg, raw, subj, N, &m, &err), 0);
    assert_int_equal(gait_idmodel_dim(m), 1);
    /* reference */
    double mu[2][D], Sw[D * D];
    two_class_scatter(raw, N, R, D, 1.0, mu[0], mu[1], Sw);
    assert_true(fabs(fisher_cos(m, raw, D, Sw, mu[0], mu[1]) - 1.0) < 1e-3);
    gait_idmodel_free(m);
    free(raw);
}

/* Nuisance scatter: two classes, no shrinkage; nuisance rows of both
 * subjects displaced along one direction. The LDA direction must be
 * Fisher's with the nuisance scatter added, w ~ (Sw / (n - 2) + Sn)^-1
 * (mu_1 - mu_2), Sn = sum_k (x_k - mu_c(k))(x_k - mu_c(k))^T / n_k in raw
 * coordinates (computed here independently, by Cholesky); rows of a
 * subject absent from the training change nothing. */
static void test_nuisance_direction(void **state)
{
    (void)state;
    unsigned long long seed = 21;
    enum { R = 40, N = 2 * R, D = GAIT_SIG_N_LENGTHS, K = 12 };
    double *raw = malloc(N * GAIT_SIG_DIM * sizeof *raw);
    double *nr = malloc((K + 4) * GAIT_SIG_DIM * sizeof *nr);
    int64_t subj[N], nsub[K + 4];
    synth_subject a, b;
    synth_subject_make(&a, &seed);
    synth_subject_make(&b, &seed);
    for (int i = 0; i < N; i++) {
        synth_stride(i < R ? &a : &b, 3.0, &seed, raw + i * GAIT_SIG_DIM);
        subj[i] = i < R ? 1 : 2;
    }
    /* nuisance: a condition lengthens the thigh and shortens the shank */
    for (int k = 0; k < K; k++) {
        synth_stride(k % 2 ? &b : &a, 3.0, &seed, nr + k * GAIT_SIG_DIM);
        double amt = gait_test_rand(&seed, 0.5, 1.5) * 0.03;
        nr[k * GAIT_SIG_DIM + 1] += amt; /* thigh L */
        nr[k * GAIT_SIG_DIM + 3] -= amt; /* shank L */
        nsub[k] = k % 2 ? 2 : 1;
    }
    gait_idmodel_config cfg;
    gait_idmodel_config_default(&cfg);
    cfg.groups = GAIT_FEAT_LENGTHS;
    cfg.reg = 0.0;
    cfg.calib_loso = 0;
    cfg.nuisance_raw = nr;
    cfg.nuisance_subject = nsub;
    cfg.n_nuisance = K;
    gait_idmodel *m = NULL;
    gait_error err;
    assert_int_equal(gait_idmodel_train(&cfg, raw, subj, N, &m, &err), 0);
    assert_int_equal(gait_idmodel_dim(m), 1);
    double mu[2][D], S[D * D];
    two_class_scatter(raw, N, R, D, 1.0 / (N - 2), mu[0], mu[1], S);
    for (int q = 0; q < K; q++) {
        const double *c = mu[nsub[q] == 2];
        for (int j = 0; j < D; j++)
            for (int k = 0; k < D; k++)
                S[j * D + k] += (nr[q * GAIT_SIG_DIM + j] - c[j]) * (nr[q * GAIT_SIG_DIM + k] - c[k]) / K;
    }
    assert_true(fabs(fisher_cos(m, raw, D, S, mu[0], mu[1]) - 1.0) < 1e-3);
    double x[GAIT_SIG_DIM];
    /* the nuisance direction (thigh up, shank down) weighs less than
     * without the nuisance */
    gait_idmodel *m0 = NULL;
    cfg.nuisance_raw = NULL;
    cfg.n_nuisance = 0;
    assert_int_equal(gait_idmodel_train(&cfg, raw, subj, N, &m0, &err), 0);
    float u0[16], u1[16], v0[16], v1[16];
    memcpy(x, raw, sizeof x);
    gait_idmodel_project(m, x, u0, NULL, &err);
    gait_idmodel_project(m0, x, v0, NULL, &err);
    x[1] += 0.03;
    x[3] -= 0.03;
    gait_idmodel_project(m, x, u1, NULL, &err);
    gait_idmodel_project(m0, x, v1, NULL, &err);
    /* relative to each model's class separation */
    float p0[16], p1[16], q0[16], q1[16];
    gait_idmodel_project(m, raw, p0, NULL, &err);
    gait_idmodel_project(m, raw + R * GAIT_SIG_DIM, p1, NULL, &err);
    gait_idmodel_project(m0, raw, q0, NULL, &err);
    gait_idmodel_project(m0, raw + R * GAIT_SIG_DIM, q1, NULL, &err);
    double with = fabs((double)u1[0] - u0[0]) / fabs((double)p1[0] - p0[0]);
    double without = fabs((double)v1[0] - v0[0]) / fabs((double)q1[0] - q0[0]);
    assert_true(with < 0.8 * without);
    gait_idmodel_free(m0);
    m0 = NULL;
    /* nuisance rows of subjects not in the training change nothing */
    for (int k = 0; k < 4; k++) {
        memcpy(nr + (K + k) * GAIT_SIG_DIM, nr, GAIT_SIG_DIM * sizeof *nr);
        nsub[K + k] = 77;
    }
    cfg.nuisance_raw = nr + K * GAIT_SIG_DIM;
    cfg.nuisance_subject = nsub + K;
    cfg.n_nuisance = 4;
    assert_int_equal(gait_idmodel_train(&cfg, raw, subj, N, &m0, &err), 0);
    gait_idmodel_project(m0, raw, u0, NULL, &err);
    gait_idmodel_project(m0, raw + R * GAIT_SIG_DIM, u1, NULL, &err);
    assert_true(fabs((double)u0[0] - q0[0]) < 1e-5 * (1 + fabs((double)q0[0])));
    assert_true(fabs((double)u1[0] - q1[0]) < 1e-5 * (1 + fabs((double)q1[0])));
    gait_idmodel_free(m0);
    gait_idmodel_free(m);
    free(nr);
    free(raw);
}

typedef struct setup {
    size_t n;
    double *raw;
    int64_t *subj;
} setup;

static setup make_set(int first_subject, int n_subj, int per, double noise, unsigned long long seed0)
{
    setup s;
    s.n = (size_t)n_subj * (size_t)per;
    s.raw = malloc(s.n * GAIT_SIG_DIM * sizeof *s.raw);
    s.subj = malloc(s.n * sizeof *s.subj);
    for (int i = 0; i < n_subj; i++) {
        unsigned long long seed = seed0 + 1000u * (unsigned)(first_subject + i);
        synth_subject ss;
        synth_subject_make(&ss, &seed);
        for (int r = 0; r < per; r++) {
            synth_stride(&ss, noise, &seed, s.raw + ((size_t)i * per + r) * GAIT_SIG_DIM);
            s.subj[i * per + r] = first_subject + i;
        }
    }
    return s;
}

/* Train on walkers 0..19; enroll 100..114 (never seen by training) with
 * 3 strides, probe with 3 other strides each; unknowns 200..214. */
/* The identification model with the default configuration, trained on s. */
static gait_idmodel *train_default(const setup *s)
{
    gait_idmodel *m = NULL;
    gait_error err;
    gait_idmodel_config cfg;
    gait_idmodel_config_default(&cfg);
    assert_int_equal(gait_idmodel_train(&cfg, s->raw, s->subj, s->n, &m, &err), 0);
    return m;
}

static void test_open_set_unseen(void **state)
{
    (void)state;
    setup train = make_set(0, 20, 4, 1.0, 1);
    gait_idmodel *m = train_default(&train);
    gait_error err;
    size_t stride = gait_idmodel_stride(m);
    assert_true(gait_idmodel_dim(m) >= 2 && gait_idmodel_dim(m) <= 19);
    double a, b;
    gait_idmodel_calibration(m, &a, &b);
    assert_true(b < 0.0); /* farther = less likely the same walker */
    assert_true(gait_idmodel_score(m, 0.0) > gait_idmodel_score(m, 10.0));

    setup all = make_set(100, 15, 6, 1.0, 1); /* strides 0-2 enrol, 3-5 probe */
    setup unk = make_set(200, 15, 3, 1.0, 1);
    gait_gallery *g = NULL;
    assert_int_equal(gait_gallery_create(stride, &g, &err), 0);
    float *t = gait_match_alloc(stride);
    for (size_t i = 0; i < all.n; i++)
        if (i % 6 < 3) {
            gait_idmodel_project(m, all.raw + i * GAIT_SIG_DIM, t, NULL, &err);
            assert_int_equal(gait_gallery_add(g, all.subj[i], t, &err), 0);
        }
    assert_int_equal(gait_gallery_n(g), 45);
    assert_int_equal(gait_gallery_n_subjects(g), 15);
    gait_ident_ws *ws = NULL;
    assert_int_equal(gait_ident_ws_create(64, 32, &ws, &err), 0);
    gait_candidate cand[5];
    gait_decision dec;
    size_t got, correct = 0, accepted_known = 0, accepted_unknown = 0, n_probe = 0;
    double sg = 0, si = 0;
    for (size_t i = 0; i < all.n; i++) {
        if (i % 6 < 3)
            continue;
        gait_idmodel_project(m, all.raw + i * GAIT_SIG_DIM, t, NULL, &err);
        assert_int_equal(gait_identify(m, g, t, 5, ws, cand, &got, &dec, &err), 0);
        assert_int_equal(got, 5);
        for (size_t k = 1; k < got; k++)
            assert_true(cand[k].distance >= cand[k - 1].distance);
        correct += cand[0].subject == all.subj[i];
        accepted_known += dec.accepted && dec.subject == all.subj[i];
        sg += cand[0].score;
        si += cand[4].score;
        n_probe++;
    }
    for (size_t i = 0; i < unk.n; i++) {
        gait_idmodel_project(m, unk.raw + i * GAIT_SIG_DIM, t, NULL, &err);
        assert_int_equal(gait_identify(m, g, t, 1, ws, cand, &got, &dec, &err), 0);
        accepted_unknown += dec.accepted;
    }
    print_message("unseen walkers: rank-1 %zu/%zu, accepted %zu, unknowns accepted %zu/%zu\n",
                  correct, n_probe, accepted_known, accepted_unknown, unk.n);
    assert_true(correct >= n_probe * 95 / 100);
    assert_true(accepted_known >= n_probe * 80 / 100);
    assert_true(accepted_unknown <= unk.n / 10); /* target FMR 1 % per comparison */
    assert_true(sg / n_probe > si / n_probe);

    /* no allocation per query */
    if (alloc_count_available()) {
        alloc_count_arm();
        for (int r = 0; r < 5; r++) {
            gait_idmodel_project(m, all.raw + 3 * GAIT_SIG_DIM, t, NULL, &err);
            gait_identify(m, g, t, 5, ws, cand, &got, &dec, &err);
        }
        assert_int_equal(alloc_count_disarm(), 0);
    } else {
        print_message("allocation count unavailable (sanitizer): skipped\n");
    }

    /* fusion: the mean of the per-subject distances of the last K = 2 */
    gait_fusion *f = NULL;
    assert_int_equal(gait_fusion_setup(&f, 2, 32, &err), 0);
    double keep[3][15];
    for (int r = 0; r < 3; r++) {
        gait_idmodel_project(m, all.raw + (size_t)(3 + r % 3) * GAIT_SIG_DIM, t, NULL, &err);
        gait_identify(m, g, t, 1, ws, cand, &got, &dec, &err);
        memcpy(keep[r], gait_ident_ws_subject_dist(ws), sizeof keep[r]);
        assert_int_equal(gait_fusion_update(f, g, ws, &err), 0);
    }
    assert_int_equal(gait_fusion_count(f), 2);
    gait_candidate fc[15];
    assert_int_equal(gait_fusion_solve(f, m, g, 15, fc, &got, &dec, &err), 0);
    assert_int_equal(got, 15);
    for (size_t k = 0; k < got; k++) {
        size_t s = 0;
        while (gait_gallery_subject_id(g, s) != fc[k].subject)
            s++;
        assert_true(fabs(fc[k].distance - 0.5 * (keep[1][s] + keep[2][s])) < 1e-9);
    }
    assert_int_equal(fc[0].subject, 100);
    gait_fusion_reset(f);
    assert_int_equal(gait_fusion_solve(f, m, g, 1, fc, &got, &dec, &err), GAIT_ESTATE);
    gait_fusion_cleanup(f);
    gait_fusion_cleanup(NULL);

    /* serialisation: same templates after a round trip, corruption caught */
    size_t len = 0;
    assert_int_equal(gait_idmodel_save(m, NULL, 0, &len, &err), 0);
    unsigned char *blob = malloc(len);
    assert_int_equal(gait_idmodel_save(m, blob, len, &len, &err), 0);
    gait_idmodel *m2 = NULL;
    assert_int_equal(gait_idmodel_load(blob, len, &m2, &err), 0);
    float *t2 = gait_match_alloc(stride);
    gait_idmodel_project(m, all.raw, t, NULL, &err);
    gait_idmodel_project(m2, all.raw, t2, NULL, &err);
    assert_memory_equal(t, t2, stride * sizeof *t);
    assert_true(gait_idmodel_threshold(m2) == gait_idmodel_threshold(m));
    blob[len / 2] ^= 1;
    gait_idmodel *m3 = NULL;
    assert_int_equal(gait_idmodel_load(blob, len, &m3, &err), GAIT_EFORMAT);
    assert_null(m3);
    free(blob);
    gait_idmodel_free(m2);

    assert_int_equal(gait_gallery_save(g, NULL, 0, &len, &err), 0);
    blob = malloc(len);
    assert_int_equal(gait_gallery_save(g, blob, len, &len, &err), 0);
    gait_gallery *g2 = NULL;
    assert_int_equal(gait_gallery_load(blob, len, &g2, &err), 0);
    assert_int_equal(gait_gallery_n(g2), gait_gallery_n(g));
    assert_memory_equal(gait_gallery_data(g2), gait_gallery_data(g), 45 * stride * sizeof(float));
    assert_int_equal(gait_gallery_load(blob, len - 1, &g2, &err), GAIT_EFORMAT);
    free(blob);
    assert_int_equal(gait_gallery_remove(g2, 101, &err), 0);
    assert_int_equal(gait_gallery_n(g2), 42);
    assert_int_equal(gait_gallery_n_subjects(g2), 14);
    assert_int_equal(gait_gallery_remove(g2, 101, &err), GAIT_ENOTFOUND);
    gait_idmodel_project(m, all.raw + 2 * 6 * GAIT_SIG_DIM, t, NULL, &err); /* subject 102 */
    assert_int_equal(gait_identify(m, g2, t, 1, ws, cand, &got, &dec, &err), 0);
    assert_int_equal(cand[0].subject, 102);
    gait_gallery_free(g2);

    gait_match_free(t);
    gait_match_free(t2);
    gait_ident_ws_free(ws);
    gait_gallery_free(g);
    gait_idmodel_free(m);
    free(train.raw); free(train.subj);
    free(all.raw); free(all.subj);
    free(unk.raw); free(unk.subj);
}

/* The open-set threshold of a small gallery (15 walkers, 3 strides: 45
 * held-out probes, too few for an empirical 1 % quantile) holds the target
 * on walkers it never saw: 600 unknown strides against the model's own
 * training gallery (as gaitd uses it), FPIR about 1 %. */
static void test_threshold_small_gallery(void **state)
{
    (void)state;
    setup train = make_set(300, 15, 3, 1.0, 1);
    gait_idmodel *m = train_default(&train);
    gait_error err;
    size_t stride = gait_idmodel_stride(m);
    gait_gallery *g = NULL;
    assert_int_equal(gait_gallery_create(stride, &g, &err), 0);
    float *t = gait_match_alloc(stride);
    for (size_t i = 0; i < train.n; i++) {
        gait_idmodel_project(m, train.raw + i * GAIT_SIG_DIM, t, NULL, &err);
        assert_int_equal(gait_gallery_add(g, train.subj[i], t, &err), 0);
    }
    gait_ident_ws *ws = NULL;
    assert_int_equal(gait_ident_ws_create(64, 32, &ws, &err), 0);
    setup unk = make_set(1000, 600, 1, 1.0, 1);
    size_t acc = 0;
    for (size_t i = 0; i < unk.n; i++) {
        gait_candidate cand[1];
        gait_decision dec;
        size_t got;
        gait_idmodel_project(m, unk.raw + i * GAIT_SIG_DIM, t, NULL, &err);
        assert_int_equal(gait_identify(m, g, t, 1, ws, cand, &got, &dec, &err), 0);
        acc += dec.accepted;
    }
    double fpir = (double)acc / (double)unk.n;
    print_message("small gallery: threshold %.3f, FPIR %.4f on %zu unknown strides (target 0.01)\n",
                  gait_idmodel_threshold(m), fpir, unk.n);
    assert_true(fpir <= 0.04);
    gait_ident_ws_free(ws);
    gait_match_free(t);
    gait_gallery_free(g);
    gait_idmodel_free(m);
    free(train.raw);
    free(train.subj);
    free(unk.raw);
    free(unk.subj);
}

static int cancel_after(void *arg)
{
    int *calls = arg;
    return ++*calls > 3;
}

/* A training whose cancel callback fires stops with GAIT_ESTATE and leaves
 * *out alone; the callback is polled once per projection (1 + one per
 * held-out subject). */
/* A feature constant over the training set to single precision (the wire
 * and the store hold floats; a simulated population shares its trunk
 * ratio): left out, so that rounding at 1e-7 moves no template, where 1 /
 * sd would have scaled it to the size of a real difference. */
static void test_float_constant_feature(void **state)
{
    (void)state;
    setup s = make_set(0, 6, 4, 1.0, 77);
    const int col = GAIT_SIG_OFF_LENGTHS + 7; /* trunk over stature */
    unsigned long long seed = 5;
    for (size_t i = 0; i < s.n; i++) {
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        double u = (double)(seed >> 11) / 9007199254740992.0 - 0.5;
        s.raw[i * GAIT_SIG_DIM + col] = (double)(float)0.4137 * (1.0 + 2e-8 * u);
    }
    gait_idmodel *m = train_default(&s);
    size_t st = gait_idmodel_stride(m);
    float *t0 = calloc(st, sizeof *t0), *t1 = calloc(st, sizeof *t1);
    double probe[GAIT_SIG_DIM];
    memcpy(probe, s.raw, sizeof probe);
    assert_int_equal(gait_idmodel_project(m, probe, t0, NULL, NULL), 0);
    probe[col] = (double)(float)0.4137 * (1.0 + 1.2e-7); /* the next float up */
    assert_int_equal(gait_idmodel_project(m, probe, t1, NULL, NULL), 0);
    double d2 = 0;
    for (size_t k = 0; k < st; k++)
        d2 += ((double)t0[k] - t1[k]) * ((double)t0[k] - t1[k]);
    assert_true(sqrt(d2) < 1e-6);
    free(t0);
    free(t1);
    gait_idmodel_free(m);
    free(s.raw);
    free(s.subj);
}

static void test_train_cancel(void **state)
{
    (void)state;
    setup train = make_set(500, 8, 3, 1.0, 1);
    gait_idmodel_config cfg;
    gait_idmodel_config_default(&cfg);
    int calls = 0;
    cfg.cancelled = cancel_after;
    cfg.cancel_arg = &calls;
    gait_idmodel *m = (gait_idmodel *)&calls; /* a sentinel: must stay */
    gait_error err;
    assert_int_equal(gait_idmodel_train(&cfg, train.raw, train.subj, train.n, &m, &err),
                     GAIT_ESTATE);
    assert_ptr_equal(m, (gait_idmodel *)&calls);
    assert_int_equal(calls, 4);
    calls = -100; /* never fires: a whole training polls 1 + 8 times */
    m = NULL;
    assert_int_equal(gait_idmodel_train(&cfg, train.raw, train.subj, train.n, &m, &err), 0);
    assert_int_equal(calls, -100 + 9);
    gait_idmodel_free(m);
    free(train.raw);
    free(train.subj);
}

static void test_errors(void **state)
{
    (void)state;
    double raw[2 * GAIT_SIG_DIM];
    int64_t subj[2] = { 1, 2 };
    for (size_t i = 0; i < 2 * GAIT_SIG_DIM; i++)
        raw[i] = (double)i;
    gait_idmodel *m = (gait_idmodel *)0x1;
    gait_error err;
    /* singletons only: no genuine pair */
    assert_int_equal(gait_idmodel_train(NULL, raw, subj, 2, &m, &err), GAIT_ENODATA);
    assert_true(m == (gait_idmodel *)0x1);
    unsigned g = 0;
    assert_int_equal(gait_sig_parse_groups("all,-angles", &g, &err), 0);
    assert_int_equal(g, GAIT_FEAT_ALL & ~GAIT_FEAT_ANGLES);
    assert_int_equal(gait_sig_parse_groups("lengths,st", &g, &err), 0);
    assert_int_equal(g, GAIT_FEAT_LENGTHS | GAIT_FEAT_SPATIOTEMPORAL);
    assert_int_equal(gait_sig_parse_groups("legs", &g, &err), GAIT_EINVAL);
    gait_gallery *gal = NULL;
    assert_int_equal(gait_gallery_create(20, &gal, &err), GAIT_EINVAL);
    gait_gallery_free(NULL);
    gait_idmodel_free(NULL);
    gait_ident_ws_free(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plain_normalisation),
        cmocka_unit_test(test_fisher_direction),
        cmocka_unit_test(test_open_set_unseen),
        cmocka_unit_test(test_threshold_small_gallery),
        cmocka_unit_test(test_float_constant_feature),
        cmocka_unit_test(test_train_cancel),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_nuisance_direction),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
