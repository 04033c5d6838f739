/* gaitd engine and pool: template bytes, wire <-> kinematics strides, the
 * empty gallery, the worker pool's cancel-at-stop and deadline. */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <semaphore.h>
#include <stdatomic.h>
#include <time.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "alloc_count.h"
#include "baseline.h"
#include "engine.h"
#include "fixture.h"
#include "store.h"
#include "gait/error.h"
#include "gait/normative.h"
#include "gait_proto.h"
#include "log.h"
#include "pool.h"
#include "validate.h"

static void test_template_bytes(void **state)
{
    (void) state;
    double *raw = malloc(GAIT_SIG_DIM * sizeof *raw), *back = malloc(GAIT_SIG_DIM * sizeof *back);
    unsigned char *buf = malloc(gd_template_size());
    assert_non_null(raw);
    assert_non_null(back);
    assert_non_null(buf);
    for (size_t i = 0; i < GAIT_SIG_DIM; i++)
        raw[i] = i % 7 ? 0.5 * (double) i : NAN;
    gd_template_encode(raw, buf);
    assert_int_equal(gd_template_decode(buf, gd_template_size(), back), 0);
    assert_memory_equal(raw, back, GAIT_SIG_DIM * sizeof *raw);
    assert_int_equal(gd_template_decode(buf, gd_template_size() - 1, back), GAIT_EFORMAT);
    buf[0] ^= 0xff; /* another layout */
    assert_int_equal(gd_template_decode(buf, gd_template_size(), back), GAIT_EFORMAT);
    free(raw);
    free(back);
    free(buf);
}

static void test_stride_wire(void **state)
{
    (void) state;
    gait_stride *s = malloc(sizeof *s), *b = malloc(sizeof *b);
    assert_non_null(s);
    assert_non_null(b);
    dfx_make_stride(s);
    gait_v1_StrideRecord w;
    gait_v1_AngleCurve curves[gait_v1_CURVES_MAX];
    gait_wire_stride_to_record(s, 1000000000LL, &w, curves, gait_v1_CURVES_MAX);
    assert_int_equal(w.side, gait_v1_SIDE_LEFT);
    assert_true(w.start_ns == 2000000000LL);
    assert_true(w.end_ns == 3100000000LL);
    assert_int_equal(w.curves._length, 12); /* 13 channels less the NaN one */
    assert_true(fabsf(w.quality - 0.8f) < 1e-6f);
    assert_true(isnan(w.thigh_m[0])); /* no raw positions: unknown */
    assert_int_equal(gait_proto_check(&gait_v1_StrideRecord_desc, &w, NULL, 0), 0);
    char why[256];
    assert_int_equal(gd_stride_check(&w, 0.5, why, sizeof why), gait_v1_REASON_NONE);
    gait_wire_stride_from_record(&w, b);
    assert_int_equal(b->side, GAIT_SIDE_LEFT);
    for (int p = 0; p < GAIT_STRIDE_POINTS; p++) {
        assert_true(fabs(b->joint_deg[GAIT_ANGLE_KNEE_L][p] - s->joint_deg[GAIT_ANGLE_KNEE_L][p]) < 1e-4);
        assert_true(fabs(b->segment_deg[GAIT_SEG_SHANK_R][p] - s->segment_deg[GAIT_SEG_SHANK_R][p]) < 1e-4);
        assert_true(isnan(b->joint_deg[GAIT_ANGLE_ANKLE_R][p]));
    }
    assert_true(b->st.stride_time_s == 1.1);
    assert_true(fabs(b->st.swing_pct - 39) < 1e-9);
    assert_false(b->quality.flags & GAIT_STRIDE_PELVIS_TILT);
    /* a measured pelvic tilt travels as ANGLE_PELVIS, and only then is
     * the stride's flag set on arrival */
    s->quality.flags |= GAIT_STRIDE_PELVIS_TILT;
    for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
        s->pelvis_tilt_deg[p] = 10.0 + 2.0 * sin(0.06 * p);
    gait_wire_stride_to_record(s, 1000000000LL, &w, curves, gait_v1_CURVES_MAX);
    assert_int_equal(w.curves._length, 13);
    assert_int_equal(w.curves._buffer[1].channel, gait_v1_ANGLE_PELVIS);
    gait_wire_stride_from_record(&w, b);
    assert_true(b->quality.flags & GAIT_STRIDE_PELVIS_TILT);
    for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
        assert_true(fabs(b->pelvis_tilt_deg[p] - s->pelvis_tilt_deg[p]) < 1e-5);
    w.curves._length = 1; /* the flag without the curve: not measured */
    gait_wire_stride_from_record(&w, b);
    assert_false(b->quality.flags & GAIT_STRIDE_PELVIS_TILT);
    assert_true(isnan(b->pelvis_tilt_deg[50]));
    free(s);
    free(b);
}

/* an engine with the tests' configuration (target FMR 1 %, no normative
 * reference) */
static gd_engine *new_engine(void)
{
    gd_engine *e = NULL;
    char msg[512];
    gd_engine_config cfg = { 0.01, "", "Free" };
    assert_int_equal(gd_engine_create(&e, &cfg, msg, sizeof msg), 0);
    return e;
}

static void test_empty_gallery(void **state)
{
    (void) state;
    gd_engine *e = new_engine();
    char msg[512];
    double *raw = calloc(GAIT_SIG_DIM, sizeof *raw);
    assert_non_null(raw);
    gd_match m;
    assert_int_equal(gd_engine_match(e, NULL, raw, 5, NULL, &m, msg, sizeof msg), 0);
    assert_int_equal(m.decision, gait_v1_DECISION_NO_GALLERY);
    assert_int_equal(m.n, 0);
    /* no normative reference: no deviation scores */
    gait_stride *s = malloc(sizeof *s);
    assert_non_null(s);
    dfx_make_stride(s);
    gait_v1_Deviation dev[4];
    size_t n;
    float gps, gdi;
    assert_int_equal(gd_engine_deviation(e, s, dev, 4, &n, &gps, &gdi, msg, sizeof msg),
                     GAIT_EUNSUPPORTED);
    assert_true(isnan(gps));
    /* a missing normative file is an error at creation */
    gd_engine *e2 = NULL;
    gd_engine_config bad = { 0.01, "/nonexistent/Schwartz2008.json", "Free" };
    assert_true(gd_engine_create(&e2, &bad, msg, sizeof msg) < 0);
    assert_null(e2);
    free(s);
    free(raw);
    gd_engine_free(e);
}

/* A template stored under another signature version has the right size
 * but features that mean something else (version 1: sagittal lengths):
 * the gallery leaves it out and counts it, the others still train. */
static void test_old_sig_version_ignored(void **state)
{
    (void) state;
    char dir[] = "/tmp/gaitd-engine-XXXXXX";
    assert_non_null(mkdtemp(dir));
    gd_engine *e = new_engine();
    enum { NS = 5, NT = 3, NOLD = 2 };
    double *means = malloc(NS * GAIT_SIG_DIM * sizeof *means);
    assert_non_null(means);
    uint64_t seed = 7;
    gd_store *st = dfx_gallery_v(e, dir, NS, NT, means, &seed, NOLD);
    uint32_t ns = 0, nt = 0;
    int trained = 0;
    gd_engine_size(e, &ns, &nt, &trained);
    assert_int_equal(ns, NS - NOLD);
    assert_int_equal(nt, (NS - NOLD) * NT);
    assert_true(trained);
    assert_int_equal(gd_engine_bad_templates(e), NOLD * NT);
    gd_engine_free(e);
    dfx_gallery_free(st, dir, means);
}

/* The raws of one subject's stored templates, in order. */
typedef struct grab_raws {
    double (*out)[GAIT_SIG_DIM];
    size_t n;
    int64_t rowid;
} grab_raws;

static int grab_cb(const gd_template_info *ti, const char *sid, const void *data, size_t len,
                   void *arg)
{
    (void) sid;
    grab_raws *g = arg;
    if (ti->subject_rowid == g->rowid)
        assert_int_equal(gd_template_decode(data, len, g->out[g->n++]), 0);
    return 0;
}

/* The normative deviations of a stride whose own-side curves are those of
 * raw (side 0 left, 1 right), through the engine's live-stride path. */
static size_t dev_of_raw(gd_engine *e, const double *raw, int side, gait_v1_Deviation *dv,
                         float *overall)
{
    gait_stride *st = malloc(sizeof *st);
    assert_non_null(st);
    dfx_make_stride(st);
    st->side = side ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
    int off = side ? 3 : 0;
    static const int sig[3] = { GAIT_SIG_HIP, GAIT_SIG_KNEE, GAIT_SIG_ANKLE };
    for (int j = 0; j < 3; j++)
        for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
            st->joint_deg[GAIT_ANGLE_HIP_L + off + j][p] =
                raw[GAIT_SIG_OFF_ANGLES + (size_t) sig[j] * GAIT_SIG_POINTS + (size_t) p];
    size_t n = 0;
    float gdi;
    char msg[256];
    assert_int_equal(gd_engine_deviation(e, st, dv, 16, &n, overall, &gdi, msg, sizeof msg), 0);
    free(st);
    return n;
}

/* The own baseline of a subject (daemon/baseline.c): resolved from its
 * stored templates, per side of the stride; checked against a slow
 * reference computed here from the same stored raws (mean curves point by
 * point, the normative z of each template through the live-stride path,
 * gd_engine_deviation). A stride's own-baseline GPS per joint is the RMS
 * of its curve minus the mean curve; its z the normative z minus the
 * mean. An unknown subject and a subject whose templates are of another
 * signature version have no baseline; the subject's enrollment makes its
 * cached baseline stale, not another's. */
static void test_own_baseline(void **state)
{
    (void) state;
    char dir[] = "/tmp/gaitd-engine-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char band[] = "/tmp/gaitd-normative-XXXXXX";
    dfx_write_band(band);
    gd_engine *e = NULL;
    char msg[512];
    gd_engine_config cfg = { 0.01, band, "Free" };
    assert_int_equal(gd_engine_create(&e, &cfg, msg, sizeof msg), 0);
    unlink(band);
    enum { NS = 4, NT = 5 };
    double *means = malloc(NS * GAIT_SIG_DIM * sizeof *means);
    assert_non_null(means);
    uint64_t seed = 11;
    /* templates j of subject k: side j % 2; s03 under the old version */
    gd_store *st = dfx_gallery_v(e, dir, NS, NT, means, &seed, 1);
    int64_t rowid = 0;
    assert_int_equal(gd_store_subject_rowid(st, "s01", &rowid, msg, sizeof msg), 0);
    double (*stored)[GAIT_SIG_DIM] = malloc(NT * sizeof *stored);
    assert_non_null(stored);
    grab_raws grab = { stored, 0, rowid };
    assert_int_equal(gd_store_each_template(st, grab_cb, &grab, msg, sizeof msg), 0);
    assert_int_equal(grab.n, NT);

    /* the reference */
    static const int sigc[3] = { GAIT_SIG_HIP, GAIT_SIG_KNEE, GAIT_SIG_ANKLE };
    static double ref_mean[2][3][GAIT_SIG_POINTS];
    double ref_z[2][3] = { { 0 } };
    int ref_n[2] = { 0, 0 };
    memset(ref_mean, 0, sizeof ref_mean);
    for (size_t j = 0; j < NT; j++) {
        int sd = (int) (j % 2);
        for (int c = 0; c < 3; c++)
            for (int p = 0; p < GAIT_SIG_POINTS; p++)
                ref_mean[sd][c][p] +=
                    stored[j][GAIT_SIG_OFF_ANGLES + (size_t) sigc[c] * GAIT_SIG_POINTS + (size_t) p];
        gait_v1_Deviation dv[16];
        float ov;
        assert_int_equal(dev_of_raw(e, stored[j], sd, dv, &ov), 3); /* hip, knee, ankle */
        for (int c = 0; c < 3; c++)
            ref_z[sd][c] += dv[c].z;
        ref_n[sd]++;
    }
    for (int sd = 0; sd < 2; sd++)
        for (int c = 0; c < 3; c++) {
            ref_z[sd][c] /= ref_n[sd];
            for (int p = 0; p < GAIT_SIG_POINTS; p++)
                ref_mean[sd][c][p] /= ref_n[sd];
        }

    gd_baseline *b = calloc(1, sizeof *b);
    assert_non_null(b);
    uint64_t gen = gd_engine_subject_version(e, "s01");
    assert_true(gen != 0);
    assert_int_equal(gd_baseline_resolve(b, st, gd_engine_normative(e), "s01", gen, msg,
                                         sizeof msg), 0);
    assert_true(gd_baseline_current(b, "s01", gen));
    assert_int_equal(b->own.n[0], 3);
    assert_int_equal(b->own.n[1], 2);
    /* a probe stride of either side from template 1's curves */
    gait_stride *pst = malloc(sizeof *pst);
    assert_non_null(pst);
    for (int side = 0; side < 2; side++) {
        gait_v1_Deviation dv[16], out[16];
        float ov, own = 0;
        size_t n = dev_of_raw(e, stored[1], side, dv, &ov);
        dfx_make_stride(pst);
        for (int c = 0; c < 3; c++)
            for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
                pst->joint_deg[GAIT_ANGLE_HIP_L + (side ? 3 : 0) + c][p] =
                    stored[1][GAIT_SIG_OFF_ANGLES + (size_t) sigc[c] * GAIT_SIG_POINTS + (size_t) p];
        size_t nb = gd_baseline_score(b, pst, side, dv, n, out, 16, &own);
        assert_int_equal(nb, 3);
        double sq = 0;
        for (int c = 0; c < 3; c++) {
            assert_int_equal(out[c].reference, gait_v1_REFERENCE_OWN_BASELINE);
            assert_int_equal(out[c].channel, dv[c].channel);
            double ss = 0;
            for (int p = 0; p < GAIT_SIG_POINTS; p++) {
                double dl = pst->joint_deg[GAIT_ANGLE_HIP_L + (side ? 3 : 0) + c][p] -
                            ref_mean[side][c][p];
                ss += dl * dl;
            }
            double g = sqrt(ss / GAIT_SIG_POINTS);
            sq += g * g;
            assert_true(fabs(out[c].gps_deg - g) < 1e-3 * (1 + g));
            double wz = dv[c].z - ref_z[side][c];
            assert_true(fabs(out[c].z - wz) < 1e-3 * (1 + fabs(wz)));
        }
        assert_true(fabs(own - sqrt(sq / 3)) < 1e-3 * (1 + own));
        /* template 1 is a right one: the closest to the right baseline */
        if (side == 1)
            assert_true(out[1].gps_deg < dv[1].gps_deg);
    }
    /* no such subject, or only templates of the old version: resolved, empty */
    gait_v1_Deviation dv[16], out[16];
    float ov, own;
    size_t n = dev_of_raw(e, stored[0], 0, dv, &ov);
    assert_int_equal(gd_baseline_resolve(b, st, gd_engine_normative(e), "nobody", gen, msg,
                                         sizeof msg), 0);
    assert_int_equal(b->own.n[0] + b->own.n[1], 0);
    assert_int_equal(gd_baseline_score(b, pst, 0, dv, n, out, 16, &own), 0);
    assert_true(isnan(own));
    assert_int_equal(gd_baseline_resolve(b, st, gd_engine_normative(e), "s03", gen, msg,
                                         sizeof msg), 0);
    assert_int_equal(b->own.n[0] + b->own.n[1], 0);
    /* gaitd's path (gd_baseline_update): reads the store once, then not
     * again while nothing changed (a NULL store would not be touched),
     * and a busy store is GAIT_ESTATE, the baseline as it was */
    {
        pthread_mutex_t lk = PTHREAD_MUTEX_INITIALIZER;
        gd_baseline *c = calloc(1, sizeof *c);
        assert_non_null(c);
        assert_int_equal(gd_baseline_update(c, e, st, &lk, "s01", 1000000, msg, sizeof msg), 0);
        assert_int_equal(c->own.n[0], 3);
        assert_int_equal(gd_baseline_update(c, e, NULL, &lk, "s01", 1000000, msg, sizeof msg), 0);
        pthread_mutex_lock(&lk);
        assert_int_equal(gd_baseline_update(c, e, st, &lk, "s02", 1000000, msg, sizeof msg),
                         GAIT_ESTATE);
        pthread_mutex_unlock(&lk);
        assert_true(gd_baseline_current(c, "s01", gen));
        free(c);
    }
    /* s01 enrolls again: its cached baseline is stale, another subject's
     * is not (its templates did not change) */
    uint64_t v2 = gd_engine_subject_version(e, "s02");
    assert_int_equal(gd_baseline_resolve(b, st, gd_engine_normative(e), "s01", gen, msg,
                                         sizeof msg), 0);
    assert_int_equal(gd_engine_add(e, rowid, "s01", stored[0], 1, 0, msg, sizeof msg), 0);
    assert_false(gd_baseline_current(b, "s01", gd_engine_subject_version(e, "s01")));
    assert_true(gd_engine_subject_version(e, "s02") == v2);
    assert_true(gd_engine_subject_version(e, "nobody") == 0);
    /* the version is that of the stored templates: a retraining from the
     * store (which this test did not enroll into) gives s01's old one back */
    assert_int_equal(gd_engine_rebuild(e, st, NULL, NULL, msg, sizeof msg), 0);
    assert_true(gd_engine_subject_version(e, "s02") == v2);
    assert_true(gd_engine_subject_version(e, "s01") == gen);
    /* s01 enrolls a baseline session (templates 0, left, and 3, right,
     * again): from then on its baseline is those two, not all seven */
    {
        size_t tsz = gd_template_size();
        unsigned char *blob = malloc(2 * tsz);
        assert_non_null(blob);
        gd_template_encode(stored[0], blob);
        gd_template_encode(stored[3], blob + tsz);
        gd_template_in ti[2] = { { blob, tsz, GAIT_SIG_VERSION, 1, 1.0, 0 },
                                 { blob + tsz, tsz, GAIT_SIG_VERSION, 1, 1.0, 1 } };
        gd_enroll_in in = { .subject_id = "s01", .source = "request", .client_id = "t",
                            .baseline = 1 };
        uint32_t n_stored = 0;
        assert_int_equal(gd_store_enroll(st, &in, ti, 2, 1, &n_stored, msg, sizeof msg), 0);
        assert_int_equal(n_stored, NT + 2);
        free(blob);
        assert_int_equal(gd_baseline_resolve(b, st, gd_engine_normative(e), "s01", gen + 1, msg,
                                             sizeof msg), 0);
        assert_int_equal(b->marked, 1);
        assert_int_equal(b->own.n[0], 1);
        assert_int_equal(b->own.n[1], 1);
        for (int c = 0; c < 3; c++)
            for (int p = 0; p < GAIT_SIG_POINTS; p += 10)
                for (int sd = 0; sd < 2; sd++) {
                    double want = stored[sd ? 3 : 0][GAIT_SIG_OFF_ANGLES +
                                                     (size_t) sigc[c] * GAIT_SIG_POINTS +
                                                     (size_t) p];
                    assert_true(fabs(b->own.mean[sd][c + 1][p] - want) < 1e-4 * (1 + fabs(want)));
                }
        /* a stride with template 3's curves is at 0 deg from that baseline */
        gait_v1_Deviation dv3[16], out3[16];
        float ov3, own3 = -1;
        size_t n3 = dev_of_raw(e, stored[3], 1, dv3, &ov3);
        dfx_make_stride(pst);
        for (int c = 0; c < 3; c++)
            for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
                pst->joint_deg[GAIT_ANGLE_HIP_R + c][p] =
                    stored[3][GAIT_SIG_OFF_ANGLES + (size_t) sigc[c] * GAIT_SIG_POINTS + (size_t) p];
        assert_int_equal(gd_baseline_score(b, pst, 1, dv3, n3, out3, 16, &own3), 3);
        assert_true(own3 < 1e-3);
        assert_true(fabs(out3[1].z) < 1e-3);
    }
    free(pst);
    free(b);
    free(stored);
    gd_engine_free(e);
    dfx_gallery_free(st, dir, means);
}

/* The engine's subject index (hash lookups by subject id and row id):
 * 500 subjects enrolled one by one after the training (the index grows
 * several times), row ids far apart with equal low bits; every subject's
 * version is found and distinct from the others', an unknown id has none,
 * the candidate names of a match are the enrolled ones, and the same
 * holds after a retraining swaps in a freshly indexed gallery. */
static void test_subject_index(void **state)
{
    (void) state;
    char dir[] = "/tmp/gaitd-engine-XXXXXX";
    assert_non_null(mkdtemp(dir));
    gd_engine *e = new_engine();
    char msg[512];
    enum { NS = 6, NT = 3, NA = 500 };
    double *means = malloc(NS * GAIT_SIG_DIM * sizeof *means);
    double *raw = malloc(GAIT_SIG_DIM * sizeof *raw);
    double *probe = malloc(GAIT_SIG_DIM * sizeof *probe);
    uint64_t *ver = calloc(NA, sizeof *ver);
    assert_non_null(means);
    assert_non_null(raw);
    assert_non_null(probe);
    assert_non_null(ver);
    uint64_t seed = 7;
    gd_store *st = dfx_gallery(e, dir, NS, NT, means, &seed);
    for (int k = 0; k < NA; k++) {
        char id[16];
        snprintf(id, sizeof id, "a%04d", k);
        for (size_t i = 0; i < GAIT_SIG_DIM; i++)
            raw[i] = means[(size_t) (k % NS) * GAIT_SIG_DIM + i] + 2.0 * dfx_gauss(&seed);
        if (k == 321)
            memcpy(probe, raw, GAIT_SIG_DIM * sizeof *raw);
        assert_int_equal(gd_engine_add(e, 1000000 + (int64_t) k * 4096, id, raw, 1, 0, msg,
                                       sizeof msg), 0);
    }
    uint32_t n_subjects = 0;
    gd_engine_size(e, &n_subjects, NULL, NULL);
    assert_int_equal(n_subjects, NS + NA);
    for (int k = 0; k < NA; k++) {
        char id[16];
        snprintf(id, sizeof id, "a%04d", k);
        ver[k] = gd_engine_subject_version(e, id);
        assert_true(ver[k] != 0);
        if (k)
            assert_true(ver[k] != ver[k - 1]);
    }
    assert_true(gd_engine_subject_version(e, "s00") != 0);
    assert_true(gd_engine_subject_version(e, "a0500") == 0);
    assert_true(gd_engine_subject_version(e, "") == 0);
    gd_match m;
    gd_engine_ws *ws = NULL;
    assert_int_equal(gd_engine_ws_create(e, &ws), 0);
    assert_int_equal(gd_engine_match(e, ws, probe, 5, NULL, &m, msg, sizeof msg), 0);
    assert_true(m.n >= 1);
    assert_string_equal(m.cand[0].subject_id, "a0321");
    /* re-enrolling one (replace) finds its slot: no new subject */
    assert_int_equal(gd_engine_add(e, 1000000 + 321 * 4096, "a0321", probe, 1, 1, msg,
                                   sizeof msg), 0);
    gd_engine_size(e, &n_subjects, NULL, NULL);
    assert_int_equal(n_subjects, NS + NA);
    assert_true(gd_engine_subject_version(e, "a0321") != ver[321]);
    /* a retraining from the store (which holds only the NS trained ones) */
    assert_int_equal(gd_engine_rebuild(e, st, NULL, NULL, msg, sizeof msg), 0);
    gd_engine_size(e, &n_subjects, NULL, NULL);
    assert_int_equal(n_subjects, NS);
    assert_true(gd_engine_subject_version(e, "a0321") == 0);
    for (int k = 0; k < NS; k++) {
        char id[16];
        snprintf(id, sizeof id, "s%02d", k);
        assert_true(gd_engine_subject_version(e, id) != 0);
    }
    assert_int_equal(gd_engine_match(e, ws, means + 2 * GAIT_SIG_DIM, 3, NULL, &m, msg,
                                     sizeof msg), 0);
    assert_string_equal(m.cand[0].subject_id, "s02");
    gd_engine_ws_free(ws);
    free(ver);
    free(probe);
    free(raw);
    gd_engine_free(e);
    dfx_gallery_free(st, dir, means);
}

/* Whether a match of probe names subject id among its candidates. */
static int match_names(gd_engine *e, gd_engine_ws *ws, const double *probe, const char *id)
{
    gd_match m;
    char msg[512];
    assert_int_equal(gd_engine_match(e, ws, probe, 10, NULL, &m, msg, sizeof msg), 0);
    for (size_t i = 0; i < m.n; i++)
        if (!strcmp(m.cand[i].subject_id, id))
            return 1;
    return 0;
}

/* The delete of rm_id in the middle of a retraining: after its load (the
 * first unlock of the store), as gaitd's gallery_delete does it (store,
 * then engine, under the store lock). */
typedef struct delete_during {
    gd_engine *e;
    gd_store *st;
    const char *rm_id;
    int unlocks;
    size_t removed;
} delete_during;

static int delete_during_lock(void *arg, int lock)
{
    delete_during *a = arg;
    if (!lock && a->unlocks++ == 0) {
        char msg[512];
        uint32_t nd = 0;
        int64_t row = 0;
        assert_int_equal(gd_store_delete(a->st, a->rm_id, "test", 1, "", 2000, &nd, &row, msg,
                                         sizeof msg), 0);
        assert_true(row > 0);
        a->removed = gd_engine_remove(a->e, row);
    }
    return 0;
}

/* A deleted subject is out of matching at once (gd_engine_remove), not
 * after the retraining: its templates gone from the gallery, its name
 * from every candidate list, its version 0, the others still found by
 * name (the slot index rebuilt). A retraining that loaded the store
 * before a deletion does not bring the subject back, nor saves a model
 * holding its statistics; the next one saves. Counts against the
 * gallery as built: NS subjects of NT templates each. */
static void test_remove(void **state)
{
    (void) state;
    char dir[] = "/tmp/gaitd-remove-XXXXXX";
    assert_non_null(mkdtemp(dir));
    gd_engine *e = new_engine();
    char msg[512];
    enum { NS = 8, NT = 3 };
    double *means = malloc(NS * GAIT_SIG_DIM * sizeof *means);
    assert_non_null(means);
    uint64_t seed = 11;
    gd_store *st = dfx_gallery(e, dir, NS, NT, means, &seed);
    gd_engine_ws *ws = NULL;
    assert_int_equal(gd_engine_ws_create(e, &ws), 0);
    uint32_t ns = 0, nt = 0;
    int trained = 0;
    gd_engine_size(e, &ns, &nt, &trained);
    assert_true(trained);
    assert_int_equal(ns, NS);
    assert_int_equal(nt, NS * NT);
    const double *m2 = means + 2 * GAIT_SIG_DIM, *m4 = means + 4 * GAIT_SIG_DIM;
    assert_true(match_names(e, ws, m2, "s02"));
    assert_true(gd_engine_subject_version(e, "s02") != 0);

    /* a deletion: out of the gallery before any retraining */
    uint64_t gen = gd_engine_generation(e);
    uint32_t nd = 0;
    int64_t row = 0;
    assert_int_equal(gd_store_delete(st, "s02", "test", 1, "", 2000, &nd, &row, msg, sizeof msg),
                     0);
    assert_int_equal(nd, NT);
    assert_int_equal(gd_engine_remove(e, row), NT);
    assert_true(gd_engine_generation(e) > gen);
    gd_engine_size(e, &ns, &nt, &trained);
    assert_int_equal(ns, NS - 1);
    assert_int_equal(nt, (NS - 1) * NT);
    assert_true(gd_engine_subject_version(e, "s02") == 0);
    assert_false(match_names(e, ws, m2, "s02"));
    for (int k = 0; k < NS; k++) {
        char id[16];
        snprintf(id, sizeof id, "s%02d", k);
        if (k == 2)
            continue;
        /* every other subject still found by name, and as its own match */
        assert_true(gd_engine_subject_version(e, id) != 0);
        gd_match m;
        assert_int_equal(gd_engine_match(e, ws, means + (size_t) k * GAIT_SIG_DIM, 3, NULL, &m,
                                         msg, sizeof msg), 0);
        assert_true(m.n >= 1);
        assert_string_equal(m.cand[0].subject_id, id);
    }
    /* a second removal of the same subject changes nothing but the generation */
    assert_int_equal(gd_engine_remove(e, row), 0);
    gd_engine_size(e, &ns, &nt, NULL);
    assert_int_equal(ns, NS - 1);

    /* s04 deleted while a retraining trains on templates loaded before */
    assert_true(match_names(e, ws, m4, "s04"));
    delete_during dd = { e, st, "s04", 0, 0 };
    assert_int_equal(gd_engine_rebuild(e, st, delete_during_lock, &dd, msg, sizeof msg), 0);
    print_message("retraining across a deletion: %s\n", msg);
    assert_int_equal(dd.removed, NT);
    assert_non_null(strstr(msg, "not saved"));
    uint32_t ms = 0, mt = 0;
    assert_int_equal(gd_store_model_counts(st, &ms, &mt, msg, sizeof msg), GAIT_ENOTFOUND);
    gd_engine_size(e, &ns, &nt, &trained);
    assert_true(trained);
    assert_int_equal(ns, NS - 2);
    assert_int_equal(nt, (NS - 2) * NT);
    assert_true(gd_engine_subject_version(e, "s04") == 0);
    assert_false(match_names(e, ws, m4, "s04"));
    assert_false(match_names(e, ws, m2, "s02"));

    /* the next retraining loads the store as it is: saved */
    assert_int_equal(gd_engine_rebuild(e, st, NULL, NULL, msg, sizeof msg), 0);
    assert_string_equal(msg, "");
    assert_int_equal(gd_store_model_counts(st, &ms, &mt, msg, sizeof msg), 0);
    assert_int_equal(ms, NS - 2);
    assert_int_equal(mt, (NS - 2) * NT);
    gd_engine_size(e, &ns, &nt, NULL);
    assert_int_equal(ns, NS - 2);
    assert_false(match_names(e, ws, m4, "s04"));
    gd_engine_ws_free(ws);
    gd_engine_free(e);
    dfx_gallery_free(st, dir, means);
}

/* Matching on the result path allocates nothing: the probe and the
 * identification workspace are the worker's (gd_engine_ws, created once),
 * the stream's fusion state is set up at its first stride. */
static void test_match_no_alloc(void **state)
{
    (void) state;
    char dir[] = "/tmp/gaitd-engine-XXXXXX";
    assert_non_null(mkdtemp(dir));
    gd_engine *e = new_engine();
    char msg[512];
    enum { NS = 6, NT = 4 };
    double *means = malloc(NS * GAIT_SIG_DIM * sizeof *means);
    assert_non_null(means);
    uint64_t seed = 42;
    gd_store *st = dfx_gallery(e, dir, NS, NT, means, &seed);
    gd_engine_ws *ws = NULL;
    assert_int_equal(gd_engine_ws_create(e, &ws), 0);
    double *probe = malloc(GAIT_SIG_DIM * sizeof *probe);
    assert_non_null(probe);
    gd_fusion_state fs;
    memset(&fs, 0, sizeof fs);
    gd_match m;
    for (size_t i = 0; i < GAIT_SIG_DIM; i++)
        probe[i] = means[3 * GAIT_SIG_DIM + i] + 0.1 * dfx_gauss(&seed);
    /* the stream's first stride sets up its fusion state */
    assert_int_equal(gd_engine_match(e, ws, probe, 5, &fs, &m, msg, sizeof msg), 0);
    /* and a stride against a resolved own baseline */
    gd_baseline *b = calloc(1, sizeof *b);
    gait_stride *pst = malloc(sizeof *pst);
    assert_non_null(b);
    assert_non_null(pst);
    dfx_make_stride(pst);
    b->resolved = 1;
    b->own.n[0] = 1;
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        b->own.z[0][j] = 0.5f;
        for (int p = 0; p < GAIT_DEV_POINTS; p++)
            b->own.mean[0][j][p] = (float) p;
    }
    gait_v1_Deviation dv[4] = { { gait_v1_ANGLE_KNEE, gait_v1_SIDE_LEFT, 5.0f, 1.0f,
                                  gait_v1_REFERENCE_NORMATIVE } }, bdv[4];
    float own = 0;
    size_t nb = 0;
    /* the matches run either way (m ends as a top-3 answer); they are
     * counted when the allocator can be (not under AddressSanitizer) */
    int counting = alloc_count_available();
    if (!counting)
        print_message("allocation count unavailable (sanitizer): structural check only\n");
    else
        alloc_count_arm();
    for (int r = 0; r < 20; r++) {
        gd_engine_match(e, ws, probe, 5, &fs, &m, msg, sizeof msg);
        gd_engine_match(e, ws, probe, 3, NULL, &m, msg, sizeof msg);
        nb += gd_baseline_score(b, pst, 0, dv, 1, bdv, 4, &own);
    }
    if (counting) {
        long n = alloc_count_disarm();
        assert_int_equal(n, 0);
    }
    assert_int_equal(gd_engine_ws_grown(ws), 0);
    assert_int_equal(nb, 20);
    assert_true(isfinite(own));
    free(b);
    free(pst);
    assert_int_equal(m.n, 3);
    assert_string_equal(m.cand[0].subject_id, "s03");
    /* a gallery that outgrows the workspace regrows it (once), then the
     * matching is allocation-free again */
    enum { NADD = 1100 };
    double *more = malloc(NADD * GAIT_SIG_DIM * sizeof *more);
    assert_non_null(more);
    for (size_t i = 0; i < NADD * GAIT_SIG_DIM; i++)
        more[i] = means[(i % GAIT_SIG_DIM)] + 0.1 * dfx_gauss(&seed);
    assert_int_equal(gd_engine_add(e, 999, "s99", more, NADD, 0, msg, sizeof msg), 0);
    free(more);
    assert_int_equal(gd_engine_match(e, ws, probe, 5, NULL, &m, msg, sizeof msg), 0);
    assert_true(gd_engine_ws_grown(ws) >= 1);
    size_t grown = gd_engine_ws_grown(ws);
    assert_int_equal(gd_engine_match(e, ws, probe, 5, NULL, &m, msg, sizeof msg), 0);
    assert_int_equal(gd_engine_ws_grown(ws), grown);
    gd_engine_fusion_free(&fs);
    gd_engine_ws_free(ws);
    dfx_gallery_free(st, dir, means);
    free(probe);
    gd_engine_free(e);
}

/* Live results carry a finite GDI-scale index built from the normative
 * band alone: strides drawn from the band (independently of the engine's
 * draw) score 100 on average with 10 points per SD, the band's mean
 * scores above 100, a stiff knee far below. */
/* An engine whose normative reference is the fixture's band (ref: the
 * band as read), and a stride of the fixture's (*st, to free). */
static gd_engine *band_engine(gait_normative *ref, gait_stride **st)
{
    *st = malloc(sizeof **st);
    assert_non_null(*st);
    dfx_make_stride(*st);
    char path[] = "/tmp/gaitd-normative-XXXXXX";
    dfx_write_band(path);
    gd_engine *e = NULL;
    char msg[512];
    gd_engine_config cfg = { 0.01, path, "Free" };
    assert_int_equal(gd_engine_create(&e, &cfg, msg, sizeof msg), 0);
    gait_error err;
    assert_int_equal(gait_normative_load_schwartz(path, "Free", ref, &err), 0);
    unlink(path);
    return e;
}

static void test_gdi_from_band(void **state)
{
    (void) state;
    gait_normative ref;
    char msg[512];
    gait_stride *s;
    gd_engine *e = band_engine(&ref, &s);
    gait_v1_Deviation dev[4];
    size_t n;
    float gps, gdi;
    static const int ang[3] = { GAIT_ANGLE_HIP_L, GAIT_ANGLE_KNEE_L, GAIT_ANGLE_ANKLE_L };
    /* the band's mean */
    for (int k = 0; k < 3; k++)
        for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
            s->joint_deg[ang[k]][p] = ref.mean[k + 1][p];
    assert_int_equal(gd_engine_deviation(e, s, dev, 4, &n, &gps, &gdi, msg, sizeof msg), 0);
    assert_true(isfinite(gdi));
    assert_true(gdi > 100);
    assert_true(gps < 1e-6f);
    /* strides from the band: smooth unit-variance deviations per joint */
    enum { N = 400 };
    uint64_t seed = 7;
    double sum = 0, sq = 0;
    for (int i = 0; i < N; i++) {
        for (int k = 0; k < 3; k++) {
            double a[6], b[6], w[6], sw = 0;
            for (int h = 0; h < 6; h++) {
                w[h] = 1.0 / (1.0 + h);
                sw += w[h] * w[h];
                a[h] = dfx_gauss(&seed);
                b[h] = dfx_gauss(&seed);
            }
            for (int p = 0; p < GAIT_STRIDE_POINTS; p++) {
                double t = p / 100.0, g = w[0] * a[0];
                for (int h = 1; h < 6; h++)
                    g += w[h] * (a[h] * cos(2 * M_PI * h * t) + b[h] * sin(2 * M_PI * h * t));
                s->joint_deg[ang[k]][p] = ref.mean[k + 1][p] + ref.sd[k + 1][p] * g / sqrt(sw);
            }
        }
        assert_int_equal(gd_engine_deviation(e, s, dev, 4, &n, &gps, &gdi, msg, sizeof msg), 0);
        assert_true(isfinite(gdi));
        sum += gdi;
        sq += (double) gdi * gdi;
    }
    double mean = sum / N, sd = sqrt(sq / N - mean * mean);
    print_message("GDI of strides drawn from the band: mean %.2f, SD %.2f\n", mean, sd);
    assert_true(fabs(mean - 100) < 3);
    assert_true(fabs(sd - 10) < 3);
    /* a stiff knee: flexion held at its mean value over the cycle (the
     * band's knee swings about 60 degrees with an SD of 3 to 4.5) */
    double km = 0;
    for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
        km += ref.mean[GAIT_DEV_KNEE][p] / GAIT_STRIDE_POINTS;
    for (int k = 0; k < 3; k++)
        for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
            s->joint_deg[ang[k]][p] = k == 1 ? km : ref.mean[k + 1][p];
    assert_int_equal(gd_engine_deviation(e, s, dev, 4, &n, &gps, &gdi, msg, sizeof msg), 0);
    print_message("GDI of a stiff knee: %.2f\n", (double) gdi);
    assert_true(isfinite(gdi));
    assert_true(gdi < 70);
    free(s);
    gd_engine_free(e);
}

/* A measured pelvic tilt (a lower-body marker set) is scored as one more
 * deviation against the reference's pelvic band; the overall score and the
 * index stay those of hip, knee and ankle. */
static void test_pelvic_tilt(void **state)
{
    (void) state;
    gait_normative ref;
    char msg[512];
    gait_stride *s;
    gd_engine *e = band_engine(&ref, &s);
    gait_v1_Deviation dev[8];
    size_t n, n2;
    float gps, gdi, gps2, gdi2;
    assert_int_equal(gd_engine_deviation(e, s, dev, 8, &n, &gps, &gdi, msg, sizeof msg), 0);
    for (size_t i = 0; i < n; i++)
        assert_int_not_equal(dev[i].channel, gait_v1_ANGLE_PELVIS);
    /* 3 degrees more anterior tilt than the band's mean all through */
    double zref = 0;
    for (int p = 0; p < GAIT_STRIDE_POINTS; p++) {
        s->pelvis_tilt_deg[p] = ref.mean[GAIT_DEV_PELVIS][p] + 3.0;
        zref += pow(3.0 / ref.sd[GAIT_DEV_PELVIS][p], 2) / GAIT_STRIDE_POINTS;
    }
    s->quality.flags |= GAIT_STRIDE_PELVIS_TILT;
    assert_int_equal(gd_engine_deviation(e, s, dev, 8, &n2, &gps2, &gdi2, msg, sizeof msg), 0);
    assert_int_equal(n2, n + 1);
    assert_int_equal(dev[n].channel, gait_v1_ANGLE_PELVIS);
    assert_int_equal(dev[n].reference, gait_v1_REFERENCE_NORMATIVE);
    print_message("pelvic tilt 3 deg off the band's mean: GPS %.3f deg, z %.3f (RMS of 3/SD %.3f)\n",
                  (double) dev[n].gps_deg, (double) dev[n].z, sqrt(zref));
    assert_true(fabsf(dev[n].gps_deg - 3.0f) < 1e-4f);
    assert_true(fabs(dev[n].z - sqrt(zref)) < 1e-3);
    assert_true(gps2 == gps);
    assert_true(gdi2 == gdi || (isnan(gdi) && isnan(gdi2)));
    free(s);
    gd_engine_free(e);
}

typedef struct rebuild_arg {
    gd_engine *e;
    gd_store *st;
    int rc;
    double seconds;
} rebuild_arg;

static double mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double) ts.tv_sec + 1e-9 * (double) ts.tv_nsec;
}

static void *rebuild_thread(void *arg)
{
    rebuild_arg *a = arg;
    char msg[512];
    double t0 = mono_s();
    a->rc = gd_engine_rebuild(a->e, a->st, NULL, NULL, msg, sizeof msg);
    a->seconds = mono_s() - t0;
    return NULL;
}

/* A retraining (seconds on a large gallery) gives up within one projection of the
 * cancel flag; the engine keeps its previous space. */
static void test_rebuild_cancel(void **state)
{
    (void) state;
    char dir[] = "/tmp/gaitd-cancel-XXXXXX";
    assert_non_null(mkdtemp(dir));
    gd_engine *e = new_engine();
    enum { NS = 50, NT = 3 };
    double *means = malloc(NS * GAIT_SIG_DIM * sizeof *means);
    assert_non_null(means);
    uint64_t seed = 9;
    double t0 = mono_s();
    gd_store *st = dfx_gallery(e, dir, NS, NT, means, &seed);
    double full = mono_s() - t0;
    uint64_t gen = gd_engine_generation(e);
    atomic_int stop;
    atomic_init(&stop, 0);
    gd_engine_set_cancel(e, &stop);
    rebuild_arg a = { e, st, 1, 0 };
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, rebuild_thread, &a), 0);
    usleep(200000);
    atomic_store(&stop, 1);
    pthread_join(th, NULL);
    print_message("store + training %.2f s; cancelled after %.3f s\n", full, a.seconds);
    if (a.rc == 0) {
        /* finished before the flag: nothing to cancel on this machine */
        assert_true(a.seconds < 0.25);
    } else {
        assert_int_equal(a.rc, GAIT_ESTATE);
        assert_true(a.seconds < 0.2 + 0.5);
        assert_true(gd_engine_generation(e) == gen);
    }
    uint32_t ns = 0;
    int trained = 0;
    gd_engine_size(e, &ns, NULL, &trained);
    assert_true(trained);
    assert_int_equal(ns, NS);
    dfx_gallery_free(st, dir, means);
    gd_engine_free(e);
}

static int ran, cancelled;

static void run_fn(void *arg)
{
    usleep((useconds_t) (uintptr_t) arg);
    __atomic_add_fetch(&ran, 1, __ATOMIC_SEQ_CST);
}

static void cancel_fn(void *arg)
{
    (void) arg;
    __atomic_add_fetch(&cancelled, 1, __ATOMIC_SEQ_CST);
}

static int record_seq;

/* a task that notes when it ran (1, 2, ...) in the int it points to */
static void record_fn(void *arg)
{
    *(int *) arg = __atomic_add_fetch(&record_seq, 1, __ATOMIC_SEQ_CST);
}

static void test_pool(void **state)
{
    (void) state;
    gd_pool *p;
    ran = cancelled = 0;
    assert_int_equal(gd_pool_create(&p, 2, 8), 0);
    for (int i = 0; i < 8; i++)
        assert_int_equal(gd_pool_submit(p, run_fn, cancel_fn, (void *) (uintptr_t) 1000), 0);
    while (gd_pool_queued(p))
        usleep(1000);
    usleep(20000);
    assert_int_equal(ran, 8);
    /* a full queue refuses */
    for (int i = 0; i < 2; i++)
        gd_pool_submit(p, run_fn, cancel_fn, (void *) (uintptr_t) 200000);
    usleep(20000); /* both workers busy for 0.2 s */
    int full = 0, queued = 0;
    for (int i = 0; i < 20; i++) {
        int rc = gd_pool_submit(p, run_fn, cancel_fn, (void *) (uintptr_t) 1000);
        full += rc == GAIT_ERANGE;
        queued += rc == 0;
    }
    assert_int_equal(queued, 8);
    assert_int_equal(full, 12);
    /* stop: queued tasks are cancelled, running ones finish */
    assert_int_equal(gd_pool_stop(p, gd_now_mono_ns() + 2000000000LL), 0);
    assert_int_equal(cancelled, 8);
    assert_int_equal(ran, 10);
    assert_int_equal(gd_pool_submit(p, run_fn, cancel_fn, NULL), GAIT_ESTATE);
    gd_pool_free(p);

    /* a batch: queued in order with one call, as many as fit */
    static int order[16];
    record_seq = 0;
    ran = cancelled = 0;
    assert_int_equal(gd_pool_create(&p, 1, 8), 0);
    gd_pool_submit(p, run_fn, cancel_fn, (void *) (uintptr_t) 100000);
    usleep(20000); /* the worker is busy */
    void *args[12];
    for (int i = 0; i < 12; i++)
        args[i] = &order[i];
    size_t nq = 99;
    assert_int_equal(gd_pool_submit_many(p, record_fn, cancel_fn, args, 12, &nq), 0);
    assert_int_equal(nq, 8);
    while (gd_pool_queued(p))
        usleep(1000);
    usleep(20000);
    for (int i = 0; i < 8; i++)
        assert_int_equal(order[i], i + 1); /* FIFO */
    assert_int_equal(order[8], 0);
    assert_int_equal(gd_pool_stop(p, gd_now_mono_ns() + 2000000000LL), 0);
    assert_int_equal(gd_pool_submit_many(p, record_fn, cancel_fn, args, 1, &nq), GAIT_ESTATE);
    assert_int_equal(nq, 0);
    gd_pool_free(p);

    /* the urgent queue runs first; a promoted task leaves the other queue
     * (each at most once, the others keep their order) */
    memset(order, 0, sizeof order);
    record_seq = 0;
    assert_int_equal(gd_pool_create(&p, 1, 8), 0);
    gd_pool_submit(p, run_fn, cancel_fn, (void *) (uintptr_t) 100000);
    usleep(20000); /* the worker is busy */
    assert_int_equal(gd_pool_submit_many(p, record_fn, cancel_fn, args, 5, &nq), 0);
    assert_int_equal(nq, 5);
    assert_int_equal(gd_pool_submit_urgent_many(p, record_fn, cancel_fn, args + 5, 1, &nq), 0);
    assert_int_equal(nq, 1);
    void *promote[3] = { args[3], args[1], args[9] }; /* args[9] is not queued */
    assert_int_equal(gd_pool_promote_many(p, record_fn, promote, 3), 2);
    assert_int_equal(gd_pool_promote_many(p, record_fn, promote, 1), 0); /* moved already */
    assert_int_equal(gd_pool_queued(p), 6);
    while (gd_pool_queued(p))
        usleep(1000);
    usleep(20000);
    assert_int_equal(order[5], 1); /* the urgent one, then the promoted ones in turn */
    assert_int_equal(order[3], 2);
    assert_int_equal(order[1], 3);
    assert_int_equal(order[0], 4); /* then the rest in order */
    assert_int_equal(order[2], 5);
    assert_int_equal(order[4], 6);
    assert_int_equal(order[9], 0);
    assert_int_equal(gd_pool_stop(p, gd_now_mono_ns() + 2000000000LL), 0);
    gd_pool_free(p);

    /* a task longer than the deadline: stop reports it */
    assert_int_equal(gd_pool_create(&p, 1, 2), 0);
    gd_pool_submit(p, run_fn, cancel_fn, (void *) (uintptr_t) 500000);
    usleep(20000);
    int64_t t0 = gd_now_mono_ns();
    assert_int_equal(gd_pool_stop(p, t0 + 100000000LL), GAIT_ESTATE);
    int64_t dt = gd_now_mono_ns() - t0;
    assert_true(dt >= 90000000LL && dt < 400000000LL);
    usleep(600000); /* the detached worker has finished by now */
    gd_pool_free(p);
}

static void *hold_for(void *arg)
{
    pthread_mutex_t *m = arg;
    pthread_mutex_lock(m);
    usleep(300000);
    pthread_mutex_unlock(m);
    return NULL;
}

/* The timed waits of gaitd's threads (trainer, pool, refiner, a stride's
 * store lock) run on CLOCK_MONOTONIC, so that a step of the wall clock
 * cannot stretch them: a condition variable of gd_cond_init waits the
 * 50 ms of a gd_monotonic_in deadline (on CLOCK_REALTIME that instant,
 * the time since boot, lies decades in the past: no wait at all), and
 * gd_sem_wait_for / gd_mutex_lock_for time out after their 50 ms. */
static void test_monotonic_waits(void **state)
{
    (void) state;
    pthread_mutex_t m = PTHREAD_MUTEX_INITIALIZER;
    pthread_cond_t cv;
    assert_int_equal(gd_cond_init(&cv), 0);
    pthread_mutex_lock(&m);
    struct timespec ts = gd_monotonic_in(50000000);
    double t0 = mono_s();
    int rc = 0;
    while (rc == 0)
        rc = pthread_cond_timedwait(&cv, &m, &ts); /* 0: spurious */
    double w = mono_s() - t0;
    pthread_mutex_unlock(&m);
    print_message("condition variable: %.3f s for a 0.050 s deadline\n", w);
    assert_int_equal(rc, ETIMEDOUT);
    assert_true(w >= 0.045 && w < 1.0);
    pthread_cond_destroy(&cv);

    sem_t sem;
    assert_int_equal(sem_init(&sem, 0, 0), 0);
    t0 = mono_s();
    while ((rc = gd_sem_wait_for(&sem, 50000000)) != 0 && errno == EINTR)
        ;
    w = mono_s() - t0;
    assert_int_equal(rc, -1);
    assert_int_equal(errno, ETIMEDOUT);
    assert_true(w >= 0.045 && w < 1.0);
    sem_post(&sem);
    assert_int_equal(gd_sem_wait_for(&sem, 50000000), 0);
    sem_destroy(&sem);

    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, hold_for, &m), 0);
    usleep(50000);
    t0 = mono_s();
    rc = gd_mutex_lock_for(&m, 50000000);
    w = mono_s() - t0;
    assert_int_equal(rc, ETIMEDOUT);
    assert_true(w >= 0.045 && w < 0.25);
    pthread_join(th, NULL);
    assert_int_equal(gd_mutex_lock_for(&m, 50000000), 0);
    pthread_mutex_unlock(&m);
}

static void test_ratelimit(void **state)
{
    (void) state;
    gd_ratelimit rl;
    gd_ratelimit_init(&rl, 3, 1000);
    unsigned long long sup = 0;
    int ok = 0;
    for (int i = 0; i < 10; i++)
        ok += gd_ratelimit_allow(&rl, 1000 + i, &sup);
    assert_int_equal(ok, 3);
    assert_int_equal(gd_ratelimit_allow(&rl, 1000 + 2000000000LL, &sup), 1);
    assert_int_equal(sup, 7); /* reported once the window reopens */
    gd_ratelimit_destroy(&rl);
    assert_int_equal(gd_log_parse_level("warning"), GD_LOG_WARNING);
    assert_int_equal(gd_log_parse_level("error"), GD_LOG_ERR);
    assert_int_equal(gd_log_parse_level("loud"), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_template_bytes),
        cmocka_unit_test(test_stride_wire),
        cmocka_unit_test(test_empty_gallery),
        cmocka_unit_test(test_old_sig_version_ignored),
        cmocka_unit_test(test_own_baseline),
        cmocka_unit_test(test_subject_index),
        cmocka_unit_test(test_remove),
        cmocka_unit_test(test_match_no_alloc),
        cmocka_unit_test(test_gdi_from_band),
        cmocka_unit_test(test_pelvic_tilt),
        cmocka_unit_test(test_rebuild_cancel),
        cmocka_unit_test(test_pool),
        cmocka_unit_test(test_ratelimit),
        cmocka_unit_test(test_monotonic_waits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
