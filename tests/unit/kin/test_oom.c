/* Out of memory, at every allocation: core's entry points on a synthetic
 * walker (writing a C3D file in memory; reading it, and the walker as TRC
 * and Kinect CSV text; an FGDI stride table; the kinematics pipeline; the
 * fit's and the simulation's set-up; the identification and deviation
 * models, the GDI index of a band, a set of strides for an own baseline, a
 * report's plot encoded in memory) each run once to count their
 * allocation calls, then once per call with that call failing. Every run
 * must end with 0 (a failure the code works around) or GAIT_ENOMEM, with
 * the output pointer untouched on failure, and never crash; OpenCV's
 * operator new failing inside the models must come back as an error too
 * (the C shim catches what C++ throws). Needs the counting allocator
 * (tests/common/alloc_count): skipped under AddressSanitizer. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "alloc_count.h"
#include "gait/c3d.h"
#include "gait/deviation.h"
#include "gait/error.h"
#include "gait/fgdi.h"
#include "gait/fit.h"
#include "gait/ident.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "gait/subject.h"
#include "gait/kinect.h"
#include "gait/normative.h"
#include "gait/plot.h"
#include "gait/trial.h"
#include "gait/signature.h"
#include "gait/sim.h"
#include "kin_synth.h"

/* An operation under test: 0 or a GAIT_E* code; *out set on success. */
typedef int (*op_fn)(void *ctx, void **out);
typedef void (*free_fn)(void *out);
/* The output's bytes (malloc'd, *len), to compare a run that worked around
 * a failure with the normal one; NULL: not compared. */
typedef unsigned char *(*bytes_fn)(const void *out, size_t *len);

typedef struct result {
    unsigned char *bytes;
    size_t len;
    long leaked; /* allocations of the run still live after fr (-1 unknown) */
    int in_opencv; /* the failed allocation was OpenCV's */
} result;

/* One run of op with allocation call k failing (0: none); its count, and
 * in *res the output's bytes when it worked and bytes is given. */
static long run(op_fn op, free_fn fr, bytes_fn bytes, void *ctx, long k, int *rc_out,
                result *res)
{
    void *out = (void *)&out; /* a sentinel: must stay on failure */
    alloc_count_track(1);
    alloc_count_fail_at(k);
    alloc_count_arm();
    int rc = op(ctx, &out);
    long n = alloc_count_disarm();
    res->bytes = NULL;
    res->len = 0;
    if (rc == GAIT_OK) {
        assert_true(out != (void *)&out);
        if (bytes) {
            res->bytes = bytes(out, &res->len);
        }
        fr(out);
    } else {
        assert_true(out == (void *)&out);
    }
    /* what op allocated and neither it nor fr freed */
    res->leaked = alloc_count_live();
    res->in_opencv = alloc_count_failed_in("libopencv");
    alloc_count_track(0);
    *rc_out = rc;
    return n;
}

/* Every allocation call of op, failed in turn; a run that works around
 * the failure must give the normal run's output. */
static void sweep(const char *name, op_fn op, free_fn fr, bytes_fn bytes, void *ctx)
{
    int rc;
    result ref, got;
    long n = run(op, fr, bytes, ctx, 0, &rc, &ref);
    assert_int_equal(rc, GAIT_OK);
    long enomem = 0, survived = 0, foreign = 0;
    for (long k = 1; k <= n; k++) {
        run(op, fr, bytes, ctx, k, &rc, &got);
        /* a run that failed must free what it took (the normal run's
         * count: one-time set-ups of the libraries it calls). OpenCV 4.6
         * leaks the buffer of a cv::Mat whose header allocation throws
         * (Mat::create): not ours to free, counted apart */
        if (got.leaked > ref.leaked) {
            if (got.in_opencv)
                foreign++;
            else
                fail_msg("%s: allocation %ld of %ld failing (%s) left %ld allocations behind",
                         name, k, n, gait_strerror(rc), got.leaked - ref.leaked);
        }
        if (rc != GAIT_OK && rc != GAIT_ENOMEM)
            fail_msg("%s: allocation %ld of %ld failing gave %d (%s), not GAIT_ENOMEM", name, k, n,
                     rc, gait_strerror(rc));
        if (rc == GAIT_OK && bytes &&
            (got.len != ref.len || memcmp(got.bytes, ref.bytes, ref.len)))
            fail_msg("%s: allocation %ld of %ld failing gave another result", name, k, n);
        free(got.bytes);
        enomem += rc == GAIT_ENOMEM;
        survived += rc == GAIT_OK;
    }
    free(ref.bytes);
    print_message("%s: %ld allocation calls, each failed in turn: %ld GAIT_ENOMEM, %ld worked "
                  "around; nothing of ours leaked (%ld kept by the normal run, %ld leaks inside "
                  "OpenCV)\n", name, n, enomem, survived, ref.leaked, foreign);
}

/* ---- the walker ---------------------------------------------------- */

static gait_trial *walker_trial(double stride_s, double speed)
{
    kin_synth p;
    kin_synth_default(&p);
    p.n_frames = 500;
    p.stride_s = stride_s;
    p.speed = speed;
    p.noise_m = 0.001;
    gait_kin_joints *j = NULL;
    assert_int_equal(gait_kin_joints_create(&j, p.n_frames, p.rate_hz, NULL), GAIT_OK);
    kin_synth_fill(&p, j);
    gait_trial *t = NULL;
    assert_int_equal(gait_trial_create(&t, p.n_frames, GAIT_JOINT_COUNT, p.rate_hz, NULL),
                     GAIT_OK);
    for (int k = 0; k < GAIT_JOINT_COUNT; k++)
        gait_trial_set_label(t, (size_t)k, gait_kin_joint_name(k), NULL);
    memcpy(gait_trial_xyz(t), j->xyz, p.n_frames * GAIT_JOINT_COUNT * 3 * sizeof(double));
    gait_trial_set_up_axis(t, 1, 1);
    gait_kin_joints_free(j);
    return t;
}

/* The walker as the text formats a capture system writes: a UCalgary
 * Kinect CSV (18 joints, metres; the spine, head and arms made up from the
 * trunk) and a TRC file (canonical labels, mm). malloc'd, NUL-terminated. */
static char *kinect_csv(const gait_trial *t, size_t *len)
{
    static const int map[18] = { GAIT_JOINT_TOE_L, GAIT_JOINT_ANKLE_L, GAIT_JOINT_KNEE_L,
                                 GAIT_JOINT_HIP_L, GAIT_JOINT_TOE_R, GAIT_JOINT_ANKLE_R,
                                 GAIT_JOINT_KNEE_R, GAIT_JOINT_HIP_R, GAIT_JOINT_PELVIS,
                                 -1 /* spine mid */, GAIT_JOINT_NECK, -2 /* head */,
                                 GAIT_JOINT_SHOULDER_L, GAIT_JOINT_SHOULDER_R,
                                 GAIT_JOINT_SHOULDER_L, GAIT_JOINT_SHOULDER_R,
                                 GAIT_JOINT_SHOULDER_L, GAIT_JOINT_SHOULDER_R };
    size_t nf = gait_trial_n_frames(t), cap = 64 + nf * 18 * 3 * 16;
    char *b = malloc(cap);
    assert_non_null(b);
    size_t n = (size_t)snprintf(b, cap, "Foot Left X, Y, Z, ... (generated)\n");
    for (size_t f = 0; f < nf; f++) {
        const double *pel = gait_trial_point(t, f, GAIT_JOINT_PELVIS);
        const double *neck = gait_trial_point(t, f, GAIT_JOINT_NECK);
        for (int j = 0; j < 18; j++)
            for (int c = 0; c < 3; c++) {
                double v = map[j] >= 0 ? gait_trial_point(t, f, (size_t)map[j])[c]
                           : map[j] == -1 ? 0.5 * (pel[c] + neck[c])
                                          : neck[c] + (c == 1 ? 0.2 : 0.0);
                n += (size_t)snprintf(b + n, cap - n, "%s%.5f", j || c ? "," : "", v);
            }
        n += (size_t)snprintf(b + n, cap - n, "\n");
    }
    *len = n;
    return b;
}

static char *trc_text(const gait_trial *t, size_t *len)
{
    size_t nf = gait_trial_n_frames(t), np = gait_trial_n_points(t);
    size_t cap = 4096 + nf * (np * 3 * 14 + 32);
    char *b = malloc(cap);
    assert_non_null(b);
    size_t n = (size_t)snprintf(b, cap,
                                "PathFileType\t4\t(X/Y/Z)\twalker.trc\n"
                                "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
                                "OrigDataStartFrame\tOrigNumFrames\n"
                                "%.2f\t%.2f\t%zu\t%zu\tmm\t%.2f\t1\t%zu\nFrame#\tTime",
                                gait_trial_rate(t), gait_trial_rate(t), nf, np, gait_trial_rate(t),
                                nf);
    for (size_t p = 0; p < np; p++)
        n += (size_t)snprintf(b + n, cap - n, "\t%s\t\t", gait_trial_label(t, p));
    n += (size_t)snprintf(b + n, cap - n, "\n\t");
    for (size_t p = 0; p < np; p++)
        n += (size_t)snprintf(b + n, cap - n, "\tX%zu\tY%zu\tZ%zu", p + 1, p + 1, p + 1);
    n += (size_t)snprintf(b + n, cap - n, "\n\n");
    for (size_t f = 0; f < nf; f++) {
        n += (size_t)snprintf(b + n, cap - n, "%zu\t%.4f", f + 1, (double)f / gait_trial_rate(t));
        for (size_t p = 0; p < np; p++) {
            const double *x = gait_trial_point(t, f, p);
            n += (size_t)snprintf(b + n, cap - n, "\t%.2f\t%.2f\t%.2f", 1e3 * x[0], 1e3 * x[1],
                                  1e3 * x[2]);
        }
        n += (size_t)snprintf(b + n, cap - n, "\n");
    }
    *len = n;
    return b;
}

/* ---- operations ---------------------------------------------------- */

typedef struct mem {
    unsigned char *buf;
    size_t len;
} mem;

static int op_c3d_write(void *ctx, void **out)
{
    mem *m = malloc(sizeof *m);
    if (!m)
        return GAIT_ENOMEM;
    int rc = gait_c3d_write_mem(ctx, &m->buf, &m->len, NULL);
    if (rc) {
        free(m);
        return rc;
    }
    *out = m;
    return 0;
}

static void free_mem(void *p)
{
    mem *m = p;
    free(m->buf);
    free(m);
}

typedef struct named_mem {
    const void *buf;
    size_t len;
    const char *name; /* the format comes from its extension */
} named_mem;

static int op_trial_read(void *ctx, void **out)
{
    const named_mem *m = ctx;
    gait_trial *t = NULL;
    int rc = gait_trial_read_mem(m->buf, m->len, m->name, &t, NULL);
    if (!rc)
        *out = t;
    return rc;
}

static int op_kinect_read(void *ctx, void **out)
{
    const named_mem *m = ctx;
    gait_trial *t = NULL;
    int rc = gait_kinect_read_mem(m->buf, m->len, m->name, &t, NULL);
    if (!rc)
        *out = t;
    return rc;
}

static void free_trial(void *p)
{
    gait_trial_free(p);
}

/* An FGDI table of n knee strides (600: the stride array and the key
 * table grow several times). */
static char *fgdi_text(size_t n, size_t *len)
{
    size_t cap = 2048 + n * (48 + 101 * 8);
    char *b = malloc(cap);
    assert_non_null(b);
    size_t k = (size_t)snprintf(b, cap, "SubjectStudyID,GLID,SessionID,SessionName,TrialName,"
                                        "Side,VariableName,Dim,StrideID");
    for (int p = 0; p <= 100; p++)
        k += (size_t)snprintf(b + k, cap - k, ",GCpc_%d", p);
    k += (size_t)snprintf(b + k, cap - k, "\n");
    for (size_t i = 0; i < n; i++) {
        k += (size_t)snprintf(b + k, cap - k, "%zu,G,1,S,T,%c,KneeAngles,2,%zu", 1 + i / 2,
                              i % 2 ? 'R' : 'L', i);
        for (int p = 0; p <= 100; p++)
            k += (size_t)snprintf(b + k, cap - k, ",%.2f", 30.0 + 0.3 * p);
        k += (size_t)snprintf(b + k, cap - k, "\n");
    }
    *len = k;
    return b;
}

static int op_fgdi(void *ctx, void **out)
{
    const named_mem *m = ctx;
    gait_fgdi *t = NULL;
    int rc = gait_fgdi_parse(m->buf, m->len, m->name, &t, NULL);
    if (!rc)
        *out = t;
    return rc;
}

static void free_fgdi(void *p)
{
    gait_fgdi_free(p);
}

/* A side table of n walkers (300: the row array grows several times). */
static char *sides_text(size_t n, size_t *len)
{
    size_t cap = 128 + n * 32;
    char *b = malloc(cap);
    assert_non_null(b);
    size_t k = (size_t)snprintf(b, cap, "\xEF\xBB\xBFSubject Code,Age,Amputation side\n");
    for (size_t i = 0; i < n; i++)
        k += (size_t)snprintf(b + k, cap - k, "TF%03zu,50,%s\n", i, i % 2 ? "Right" : "Left");
    *len = k;
    return b;
}

static int op_sides(void *ctx, void **out)
{
    const named_mem *m = ctx;
    gait_fgdi_sides *t = NULL;
    int rc = gait_fgdi_sides_parse(m->buf, m->len, m->name, NULL, &t, NULL);
    if (!rc)
        *out = t;
    return rc;
}

static void free_sides(void *p)
{
    gait_fgdi_sides_free(p);
}

typedef struct subject_ctx {
    const char *text;
    gait_subject_params p;
} subject_ctx;

static int op_subject(void *ctx, void **out)
{
    subject_ctx *c = ctx;
    int rc = gait_subject_params_read_mem(c->text, strlen(c->text), "Subject", &c->p, NULL);
    if (!rc)
        *out = &c->p;
    return rc;
}

/* A plain struct result's bytes, compared run to run. */
static unsigned char *struct_bytes(const void *p, size_t n, size_t *len)
{
    unsigned char *b = malloc(n);
    if (b)
        memcpy(b, p, n);
    *len = b ? n : 0;
    return b;
}

static unsigned char *subject_bytes(const void *p, size_t *len)
{
    return struct_bytes(p, sizeof(gait_subject_params), len);
}

static int op_kin(void *ctx, void **out)
{
    gait_kin_result *r = NULL;
    int rc = gait_kin_analyse_trial(ctx, NULL, &r, NULL);
    if (!rc)
        *out = r;
    return rc;
}

static void free_kin(void *p)
{
    gait_kin_result_free(p);
}

/* A standing Plug-in Gait subject with medial markers (test_static.c has
 * the exact construction; here only the allocations matter). */
static gait_trial *static_pig_trial(void)
{
    static const char *const lab[] = {"LASI", "RASI", "LPSI", "RPSI", "LKNE", "RKNE", "LKNM",
                                      "RKNM", "LTHI", "RTHI", "LANK", "RANK", "LMED", "RMED",
                                      "LTIB", "RTIB", "LTOE", "RTOE", "LHEE", "RHEE"};
    static const double p[20][3] = {
        {0.10, 0.125, 1.00}, {0.10, -0.125, 1.00}, {-0.06, 0.05, 1.00}, {-0.06, -0.05, 1.00},
        {0.06, 0.16, 0.50}, {0.06, -0.16, 0.50}, {0.06, 0.04, 0.50}, {0.06, -0.04, 0.50},
        {0.07, 0.17, 0.70}, {0.07, -0.17, 0.70}, {0.03, 0.13, 0.08}, {0.03, -0.13, 0.08},
        {0.03, 0.05, 0.09}, {0.03, -0.05, 0.09}, {0.04, 0.14, 0.25}, {0.04, -0.14, 0.25},
        {0.20, 0.10, 0.03}, {0.20, -0.10, 0.03}, {-0.02, 0.09, 0.04}, {-0.02, -0.09, 0.04}};
    gait_trial *t = NULL;
    assert_int_equal(gait_trial_create(&t, 10, 20, 100.0, NULL), GAIT_OK);
    for (size_t i = 0; i < 20; i++)
        gait_trial_set_label(t, i, lab[i], NULL);
    for (size_t f = 0; f < 10; f++)
        memcpy(gait_trial_xyz(t) + f * 60, p, sizeof p);
    gait_trial_set_up_axis(t, 2, 1);
    return t;
}

/* The same with a knee alignment device in place of the knee markers
 * (its apex where KNE was, arms 80 mm), the knee widths measured: the
 * calibration's copy of the trial allocates too. */
static gait_trial *static_kad_trial(void)
{
    gait_trial *s = static_pig_trial(), *t = NULL;
    assert_int_equal(gait_trial_create(&t, 10, 22, 100.0, NULL), GAIT_OK);
    static const char *const kad[6] = {"LKAX", "LKD1", "LKD2", "RKAX", "RKD1", "RKD2"};
    size_t n = 0;
    for (size_t i = 0; i < 20; i++) {
        if (i >= 4 && i < 8) /* LKNE, RKNE, LKNM, RKNM: the device instead */
            continue;
        gait_trial_set_label(t, n, gait_trial_label(s, i), NULL);
        for (size_t f = 0; f < 10; f++)
            memcpy(gait_trial_xyz(t) + (f * 22 + n) * 3, gait_trial_point(s, f, i), 3 * sizeof(double));
        n++;
    }
    for (int side = 0; side < 2; side++) {
        const double sg = side ? -1.0 : 1.0, arm[3][3] = {{0, sg * 0.08, 0}, {0.08, 0, 0}, {0, 0, 0.08}};
        for (int m = 0; m < 3; m++, n++) {
            gait_trial_set_label(t, n, kad[3 * side + m], NULL);
            for (size_t f = 0; f < 10; f++)
                for (int k = 0; k < 3; k++)
                    gait_trial_xyz(t)[(f * 22 + n) * 3 + (size_t)k] =
                        gait_trial_point(s, f, (size_t)(4 + side))[k] + arm[m][k];
        }
    }
    gait_trial_measures ms;
    gait_trial_measures_unknown(&ms);
    ms.knee_width_m[0] = ms.knee_width_m[1] = 0.10;
    ms.ankle_width_m[0] = ms.ankle_width_m[1] = 0.07;
    gait_trial_set_measures(t, &ms);
    gait_trial_set_up_axis(t, 2, 1);
    gait_trial_free(s);
    return t;
}

typedef struct static_ctx {
    gait_trial *t;
    gait_kin_static cal;
} static_ctx;

static int op_static(void *ctx, void **out)
{
    static_ctx *c = ctx;
    int rc = gait_kin_static_calibrate(c->t, NULL, &c->cal, NULL);
    if (!rc)
        *out = &c->cal;
    return rc;
}

static void free_none(void *p)
{
    (void)p;
}

static unsigned char *static_bytes(const void *p, size_t *len)
{
    return struct_bytes(p, sizeof(gait_kin_static), len);
}

static int op_kin_stream(void *ctx, void **out)
{
    (void)ctx;
    gait_kin_stream *k = NULL;
    int rc = gait_kin_stream_create(&k, NULL, 100.0, 0.0, NULL);
    if (!rc)
        *out = k;
    return rc;
}

static void free_kin_stream(void *p)
{
    gait_kin_stream_free(p);
}

static int op_kin_markers(void *ctx, void **out)
{
    (void)ctx;
    static const char *const lab[] = {"LASI", "RASI", "LPSI", "RPSI", "LTHI", "LKNE", "LTIB",
                                      "LANK", "RTHI", "RKNE", "RTIB", "RANK", "C7"};
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.knee_width_m[0] = o.knee_width_m[1] = 0.1;
    gait_kin_markers *k = NULL;
    int rc = gait_kin_markers_setup(&k, lab, sizeof lab / sizeof lab[0], 100.0, &o, NULL);
    if (!rc)
        *out = k;
    return rc;
}

static void free_kin_markers(void *p)
{
    gait_kin_markers_cleanup(p);
}

static int op_kin_markers_calibrate(void *ctx, void **out)
{
    gait_kin_markers *k = NULL;
    int rc = gait_kin_markers_setup(&k, kin_synth_osim_labels, KIN_SYNTH_OSIM_N, 100.0, NULL,
                                    NULL);
    if (!rc)
        rc = gait_kin_markers_calibrate(k, ctx, NULL);
    if (!rc)
        *out = k;
    else
        gait_kin_markers_cleanup(k);
    return rc;
}

static int op_fit_setup(void *ctx, void **out)
{
    (void)ctx;
    gait_fit *f = NULL;
    int rc = gait_fit_setup(&f, NULL, NULL);
    if (!rc)
        *out = f;
    return rc;
}

static void free_fit(void *p)
{
    gait_fit_cleanup(p);
}

static const gait_sim_body BODY = { 70.0, 0.50, 0.42, 0.42, 0.25, { 0.05, 0.07 } };

static int op_sim_model(void *ctx, void **out)
{
    (void)ctx;
    gait_model *m = NULL;
    int rc = gait_sim_model_create(&m, 7, &BODY, 0.5, 1, NULL);
    if (!rc)
        *out = m;
    return rc;
}

static void free_sim_model(void *p)
{
    gait_sim_model_free(p);
}

static int op_sim_setup(void *ctx, void **out)
{
    gait_sim *s = NULL;
    int rc = gait_sim_setup(&s, ctx, NULL, NULL);
    if (!rc)
        *out = s;
    return rc;
}

static void free_sim(void *p)
{
    gait_sim_cleanup(p);
}

typedef struct train_set {
    double *raw;     /* n x GAIT_SIG_DIM */
    double *curves;  /* n x GAIT_DEV_N_JOINTS x GAIT_DEV_POINTS */
    int64_t *label;
    size_t n;
} train_set;

static int op_idmodel(void *ctx, void **out)
{
    const train_set *s = ctx;
    gait_idmodel_config c;
    gait_idmodel_config_default(&c);
    c.groups = GAIT_FEAT_LENGTHS | GAIT_FEAT_ANGLES | GAIT_FEAT_SPATIOTEMPORAL;
    gait_idmodel *m = NULL;
    int rc = gait_idmodel_train(&c, s->raw, s->label, s->n, &m, NULL);
    if (!rc)
        *out = m;
    return rc;
}

static void free_idmodel(void *p)
{
    gait_idmodel_free(p);
}

static unsigned char *idmodel_bytes(const void *p, size_t *len)
{
    size_t n = 0;
    assert_int_equal(gait_idmodel_save(p, NULL, 0, &n, NULL), GAIT_OK);
    unsigned char *b = malloc(n);
    assert_non_null(b);
    assert_int_equal(gait_idmodel_save(p, b, n, &n, NULL), GAIT_OK);
    *len = n;
    return b;
}

static unsigned char *mem_bytes(const void *p, size_t *len)
{
    const mem *m = p;
    unsigned char *b = malloc(m->len);
    assert_non_null(b);
    memcpy(b, m->buf, m->len);
    *len = m->len;
    return b;
}

static int op_devmodel(void *ctx, void **out)
{
    const train_set *s = ctx;
    gait_devmodel_config c;
    gait_devmodel_config_default(&c);
    gait_devmodel *m = NULL;
    int rc = gait_devmodel_train(&c, s->curves, s->n, &m, NULL);
    if (!rc)
        *out = m;
    return rc;
}

static void free_devmodel(void *p)
{
    gait_devmodel_free(p);
}

/* the band of the strides, and its GDI index (gait report, gaitd) */
static int op_gdi_band(void *ctx, void **out)
{
    const train_set *s = ctx;
    gait_normative ref;
    int rc = gait_normative_from_strides(s->curves, s->n, &ref, NULL);
    gait_devmodel_config c;
    gait_devmodel_config_default(&c);
    gait_devmodel *m = NULL;
    if (!rc)
        rc = gait_devmodel_gdi_from_normative(&c, &ref, &m, NULL);
    if (!rc)
        *out = m;
    return rc;
}

static unsigned char *devmodel_bytes(const void *p, size_t *len)
{
    size_t n = 0;
    assert_int_equal(gait_devmodel_save(p, NULL, 0, &n, NULL), GAIT_OK);
    unsigned char *b = malloc(n);
    assert_non_null(b);
    assert_int_equal(gait_devmodel_save(p, b, n, &n, NULL), GAIT_OK);
    *len = n;
    return b;
}

/* the strides gathered one by one (an own baseline's input) */
static int op_strides(void *ctx, void **out)
{
    const train_set *s = ctx;
    gait_dev_strides *set = calloc(1, sizeof *set);
    if (!set)
        return GAIT_ENOMEM;
    for (size_t i = 0; i < s->n; i++) {
        int rc = gait_dev_strides_add(set, s->curves + i * GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS,
                                      (int)(i % 2), NULL, NULL);
        if (rc) {
            gait_dev_strides_free(set);
            free(set);
            return rc;
        }
    }
    *out = set;
    return GAIT_OK;
}

static void free_strides(void *p)
{
    gait_dev_strides_free(p);
    free(p);
}

static unsigned char *strides_bytes(const void *p, size_t *len)
{
    const gait_dev_strides *set = p;
    *len = set->n * GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS * sizeof(double);
    unsigned char *b = malloc(*len);
    assert_non_null(b);
    memcpy(b, set->curves, *len);
    return b;
}

/* a report's figure: a band, bars, lines, named ticks, the legend outside */
static int op_plot(void *ctx, void **out)
{
    const train_set *s = ctx;
    double x[GAIT_DEV_POINTS], lo[GAIT_DEV_POINTS], hi[GAIT_DEV_POINTS];
    const double *knee = s->curves + GAIT_DEV_KNEE * GAIT_DEV_POINTS;
    for (int p = 0; p < GAIT_DEV_POINTS; p++) {
        x[p] = p;
        lo[p] = knee[p] - 5;
        hi[p] = knee[p] + 5;
    }
    double at[2] = { 0, 1 }, bars[2] = { 3, 4 };
    const char *names[2] = { "hip", "knee" };
    gait_plot *pl = NULL;
    int rc = gait_plot_create(&pl, 320, 200, NULL);
    if (rc)
        return rc;
    gait_plot_set_title(pl, "Knee");
    gait_plot_set_legend_outside(pl, 1);
    rc = gait_plot_add_band(pl, x, lo, hi, GAIT_DEV_POINTS, 0x707070, "band", NULL);
    if (!rc)
        rc = gait_plot_add_line(pl, x, knee, GAIT_DEV_POINTS, 0xd62728, 2, GAIT_PLOT_DASHED,
                                "left", NULL);
    if (!rc)
        rc = gait_plot_add_bars(pl, at, bars, 2, 0.3, 0x2ca02c, "bars", NULL);
    if (!rc)
        rc = gait_plot_set_xticks(pl, at, names, 2, NULL);
    mem *m = rc ? NULL : calloc(1, sizeof *m);
    if (!rc && !m)
        rc = GAIT_ENOMEM;
    if (!rc)
        rc = gait_plot_encode_png(pl, &m->buf, &m->len, NULL);
    gait_plot_free(pl);
    if (rc) {
        free(m);
        return rc;
    }
    *out = m;
    return GAIT_OK;
}

static void free_png(void *p)
{
    mem *m = p;
    free(m->buf);
    free(m);
}

/* ---- tests --------------------------------------------------------- */

static int need_counter(void)
{
    if (alloc_count_available())
        return 1;
    print_message("allocation counting unavailable (AddressSanitizer owns malloc): skipped\n");
    return 0;
}

static void test_oom_io_kin(void **state)
{
    (void)state;
    if (!need_counter())
        skip();
    gait_trial *t = walker_trial(1.1, 1.1);
    sweep("gait_c3d_write_mem", op_c3d_write, free_mem, mem_bytes, t);
    mem m;
    assert_int_equal(gait_c3d_write_mem(t, &m.buf, &m.len, NULL), GAIT_OK);
    named_mem c3d = { m.buf, m.len, "walker.c3d" };
    sweep("gait_trial_read_mem (C3D)", op_trial_read, free_trial, NULL, &c3d);
    size_t len;
    char *trc = trc_text(t, &len);
    named_mem tm = { trc, len, "walker.trc" };
    sweep("gait_trial_read_mem (TRC)", op_trial_read, free_trial, NULL, &tm);
    char *csv = kinect_csv(t, &len);
    named_mem km = { csv, len, "walker_GeometricPositions_N.csv" };
    sweep("gait_kinect_read_mem", op_kinect_read, free_trial, NULL, &km);
    char *fg = fgdi_text(600, &len);
    named_mem fm = { fg, len, "strides.csv" };
    sweep("gait_fgdi_parse", op_fgdi, free_fgdi, NULL, &fm);
    free(fg);
    char *sd = sides_text(300, &len);
    named_mem sdm = { sd, len, "Amp_Info.csv" };
    sweep("gait_fgdi_sides_parse", op_sides, free_sides, NULL, &sdm);
    free(sd);
    /* the subject files: the .mp read here, the .vsk through libxml2 */
    subject_ctx sub;
    memset(&sub, 0, sizeof sub);
    sub.text = "$Bodymass = 70\n$LeftKneeWidth = 101\n";
    sweep("gait_subject_params_read_mem (.mp)", op_subject, free_none, subject_bytes, &sub);
    sub.text = "<KinematicModel><Parameters><Parameter NAME=\"Bodymass\" VALUE=\"70\"/>"
               "<StaticParameter NAME=\"LeftKneeWidth\" VALUE=\"101\"/></Parameters></KinematicModel>";
    sweep("gait_subject_params_read_mem (.vsk)", op_subject, free_none, subject_bytes, &sub);
    sweep("gait_kin_analyse_trial", op_kin, free_kin, NULL, t);
    sweep("gait_kin_stream_create", op_kin_stream, free_kin_stream, NULL, NULL);
    sweep("gait_kin_markers_setup", op_kin_markers, free_kin_markers, NULL, NULL);
    static const double knee[3] = { 0.02, 0.1, 0.5 };
    gait_trial *oc = kin_synth_osim_knee(knee, 60);
    sweep("gait_kin_markers_calibrate (OpenSim)", op_kin_markers_calibrate, free_kin_markers, NULL,
          oc);
    gait_trial_free(oc);
    static_ctx sc = { static_pig_trial(), { 0 } };
    sweep("gait_kin_static_calibrate", op_static, free_none, static_bytes, &sc);
    gait_trial_free(sc.t);
    sc.t = static_kad_trial();
    sweep("gait_kin_static_calibrate (KAD)", op_static, free_none, static_bytes, &sc);
    gait_trial_free(sc.t);
    sweep("gait_fit_setup", op_fit_setup, free_fit, NULL, NULL);
    /* the 7-link model and the MPC-driven simulation's workspace */
    sweep("gait_sim_model_create", op_sim_model, free_sim_model, NULL, NULL);
    gait_model *sm = NULL;
    assert_int_equal(gait_sim_model_create(&sm, 7, &BODY, 0.5, 1, NULL), GAIT_OK);
    sweep("gait_sim_setup", op_sim_setup, free_sim, NULL, sm);
    gait_sim_model_free(sm);
    free(csv);
    free(trc);
    free(m.buf);
    gait_trial_free(t);
}

static void test_oom_models(void **state)
{
    (void)state;
    if (!need_counter())
        skip();
    /* four walkers (stride time and speed), the strides of each */
    enum { NW = 4, CAP = 64 };
    train_set s = { malloc(CAP * GAIT_SIG_DIM * sizeof(double)),
                    malloc(CAP * GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS * sizeof(double)),
                    malloc(CAP * sizeof(int64_t)), 0 };
    assert_non_null(s.raw);
    assert_non_null(s.curves);
    assert_non_null(s.label);
    for (int w = 0; w < NW; w++) {
        gait_trial *t = walker_trial(0.95 + 0.1 * w, 0.9 + 0.15 * w);
        gait_kin_result *r = NULL;
        assert_int_equal(gait_kin_analyse_trial(t, NULL, &r, NULL), GAIT_OK);
        for (size_t i = 0; i < gait_kin_result_n_strides(r) && s.n < CAP; i++) {
            const gait_stride *st = gait_kin_result_stride(r, i);
            gait_sig_input in;
            if (gait_sig_from_stride(st, &in, NULL))
                continue;
            assert_int_equal(gait_sig_build(&in, GAIT_FEAT_ALL, s.raw + s.n * GAIT_SIG_DIM, NULL,
                                            NULL), GAIT_OK);
            gait_dev_curves_from_stride(st, s.curves + s.n * GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS);
            s.label[s.n++] = w + 1;
        }
        gait_kin_result_free(r);
        gait_trial_free(t);
    }
    assert_true(s.n >= 2 * NW);
    sweep("gait_idmodel_train", op_idmodel, free_idmodel, idmodel_bytes, &s);
    sweep("gait_devmodel_train", op_devmodel, free_devmodel, NULL, &s);
    sweep("gait_devmodel_gdi_from_normative", op_gdi_band, free_devmodel, devmodel_bytes, &s);
    sweep("gait_dev_strides_add", op_strides, free_strides, strides_bytes, &s);
    sweep("gait_plot_encode_png", op_plot, free_png, mem_bytes, &s);
    free(s.raw);
    free(s.curves);
    free(s.label);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_oom_io_kin),
        cmocka_unit_test(test_oom_models),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
