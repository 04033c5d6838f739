/* Out of memory in gaitd's request paths, at every allocation: the work
 * behind an enrollment (the store opened, the templates committed,
 * closed), a start-up (the saved model loaded, a worker's scratch, a
 * match), the normative reference, a retraining (the model trained and
 * saved), a live enrollment into the in-memory gallery, an own-baseline
 * lookup and the configuration file. Each runs once to count its
 * allocation calls (SQLite's and OpenCV's included), then once per call
 * with that call failing. Every run must end with 0 (a failure worked
 * around) or GAIT_ENOMEM with a message, free what it took, and lose
 * nothing already accepted: the store holds the same subjects and
 * templates and passes its integrity check, a saved model still loads,
 * and the gallery still answers as before. Needs the counting allocator
 * (tests/common/alloc_count): skipped under AddressSanitizer. No DDS
 * here: the wire paths over DDS are the integration tests'. */
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "alloc_count.h"
#include "baseline.h"
#include "config.h"
#include "engine.h"
#include "fixture.h"
#include "store.h"
#include "gait/error.h"
#include "testutil.h"

enum { NS = 5, NT = 3 };

typedef struct fx {
    char dir[64], db[128], band[64], conf[128];
    double *means;
    double *probe;        /* a raw signature near subject 3 */
    double *newraw;       /* subject "new": 3 templates around a mean of its own */
    gait_stride *stride;  /* a stride for the deviation scores */
    gd_engine *e;         /* trained, with the normative band (persisting ops) */
    gd_store *st;         /* open on db while e's ops run; closed for the store's */
    gd_match ref;         /* the gallery's answer to probe before the sweeps */
    uint32_t n_subjects, n_templates;
} fx;

/* An operation: 0 or a negative GAIT_E* code with a message. */
typedef int (*op_fn)(fx *f, char *msg, size_t cap);
/* After every run, unarmed: what must hold whatever the run's outcome. */
typedef void (*check_fn)(fx *f, long k, int rc);

typedef struct run_out {
    int rc;
    long calls, live;
    int in_opencv;
    char msg[512];
} run_out;

static run_out run(fx *f, op_fn op, long k)
{
    run_out r;
    r.msg[0] = '\0';
    alloc_count_track(1);
    alloc_count_fail_at(k);
    alloc_count_arm();
    r.rc = op(f, r.msg, sizeof r.msg);
    r.calls = alloc_count_disarm();
    r.live = alloc_count_live();
    r.in_opencv = alloc_count_failed_in("libopencv");
    alloc_count_track(0);
    if (k == 0 && r.rc)
        fail_msg("the normal run failed (%s): %s", gait_strerror(r.rc), r.msg);
    return r;
}

static void sweep(fx *f, const char *name, op_fn op, check_fn check)
{
    double t0 = gait_test_wall_s();
    run_out ref = run(f, op, 0);
    if (check)
        check(f, 0, 0);
    long enomem = 0, survived = 0, foreign = 0;
    for (long k = 1; k <= ref.calls; k++) {
        run_out r = run(f, op, k);
        if (r.rc != 0 && r.rc != GAIT_ENOMEM)
            fail_msg("%s: allocation %ld of %ld failing gave %d (%s), not GAIT_ENOMEM: %s", name,
                     k, ref.calls, r.rc, gait_strerror(r.rc), r.msg);
        if (r.rc && !r.msg[0])
            fail_msg("%s: allocation %ld of %ld failing: an error without a message", name, k,
                     ref.calls);
        /* what the run allocated and did not free, beyond what the normal
         * run keeps (a gallery's new rows; OpenCV 4.6 leaks the buffer of a
         * cv::Mat whose header allocation throws: not ours, counted apart) */
        if (r.live > ref.live) {
            if (r.in_opencv)
                foreign++;
            else
                fail_msg("%s: allocation %ld of %ld failing (%s) left %ld allocations behind",
                         name, k, ref.calls, gait_strerror(r.rc), r.live - ref.live);
        }
        if (check)
            check(f, k, r.rc);
        enomem += r.rc == GAIT_ENOMEM;
        survived += r.rc == 0;
    }
    print_message("%s: %ld allocation calls, each failed in turn: %ld GAIT_ENOMEM, %ld worked "
                  "around, nothing lost; nothing of ours leaked (%ld leaks inside OpenCV; "
                  "%.1f s)\n", name, ref.calls, enomem, survived, foreign, gait_test_wall_s() - t0);
}

/* A match with a worker's scratch of its own (created and freed). */
static int match_once(gd_engine *e, const double *probe, gd_fusion_state *fs, gd_match *m,
                      char *msg, size_t cap)
{
    gd_engine_ws *ws = NULL;
    int rc = gd_engine_ws_create(e, &ws);
    if (rc) {
        snprintf(msg, cap, "worker scratch: %s", gait_strerror(rc));
        return rc;
    }
    rc = gd_engine_match(e, ws, probe, 5, fs, m, msg, cap);
    gd_engine_ws_free(ws);
    return rc;
}

/* ---- what must hold ------------------------------------------------- */

/* The store as accepted: same counts, integrity, and a model to load. */
static void check_store(fx *f, long k, int rc)
{
    (void)rc;
    char msg[512];
    gd_store *st = NULL;
    if (gd_store_open(&st, f->db, msg, sizeof msg))
        fail_msg("run %ld: the store no longer opens: %s", k, msg);
    uint32_t ns = 0, nt = 0;
    assert_int_equal(gd_store_count(st, &ns, &nt, msg, sizeof msg), 0);
    if (ns != f->n_subjects || nt != f->n_templates)
        fail_msg("run %ld: the store holds %u subjects, %u templates (accepted: %u, %u)", k, ns,
                 nt, f->n_subjects, f->n_templates);
    assert_int_equal(gd_store_integrity(st, msg, sizeof msg), 0);
    gd_store_close(st);
}

static void same_answer(const fx *f, const gd_match *m, long k, const char *what)
{
    if (m->decision != f->ref.decision || m->n != f->ref.n ||
        strcmp(m->cand[0].subject_id, f->ref.cand[0].subject_id) ||
        fabsf(m->cand[0].distance - f->ref.cand[0].distance) > 1e-4f * (1 + f->ref.cand[0].distance))
        fail_msg("run %ld: %s answers %s at %g (before: %s at %g)", k, what, m->cand[0].subject_id,
                 (double)m->cand[0].distance, f->ref.cand[0].subject_id,
                 (double)f->ref.cand[0].distance);
}

/* The saved model loads into a new engine and answers as before. */
static void check_model(fx *f, long k, int rc)
{
    check_store(f, k, rc);
    char msg[512];
    gd_store *st = NULL;
    assert_int_equal(gd_store_open(&st, f->db, msg, sizeof msg), 0);
    gd_engine *e = NULL;
    gd_engine_config cfg = { 0.01, "", "Free" };
    assert_int_equal(gd_engine_create(&e, &cfg, msg, sizeof msg), 0);
    if (gd_engine_load(e, st, msg, sizeof msg))
        fail_msg("run %ld: the saved model no longer loads: %s", k, msg);
    gd_match m;
    assert_int_equal(match_once(e, f->probe, NULL, &m, msg, sizeof msg), 0);
    same_answer(f, &m, k, "the saved model");
    gd_engine_free(e);
    gd_store_close(st);
}

/* The persisting engine answers as before. */
static void check_engine(fx *f, long k, int rc)
{
    (void)rc;
    char msg[512];
    gd_match m;
    assert_int_equal(match_once(f->e, f->probe, NULL, &m, msg, sizeof msg), 0);
    same_answer(f, &m, k, "the gallery");
}

/* ---- the operations ------------------------------------------------- */

/* An enrollment's store work: open, subject "new" (replacing its
 * templates: every run that commits leaves the same), close. */
static int op_enroll(fx *f, char *msg, size_t cap)
{
    gd_store *st = NULL;
    int rc = gd_store_open(&st, f->db, msg, cap);
    if (rc)
        return rc;
    unsigned char *blob = malloc(3 * gd_template_size());
    if (!blob) {
        gd_store_close(st);
        snprintf(msg, cap, "out of memory");
        return GAIT_ENOMEM;
    }
    gd_template_in t[3];
    for (int j = 0; j < 3; j++) {
        gd_template_encode(f->newraw + (size_t)j * GAIT_SIG_DIM,
                           blob + (size_t)j * gd_template_size());
        t[j] = (gd_template_in){ blob + (size_t)j * gd_template_size(), gd_template_size(),
                                 GAIT_SIG_VERSION, 1, 0.9, j % 2 };
    }
    gd_enroll_in in = { .subject_id = "new", .display_name = "New Walker", .height_m = 1.7,
                        .source = "request", .client_id = "test", .request_id = 7,
                        .replace = 1, .max_templates = 8, .baseline = 1 };
    uint32_t stored = 0;
    rc = gd_store_enroll(st, &in, t, 3, 1000, &stored, msg, cap);
    free(blob);
    gd_store_close(st);
    return rc;
}

/* Start-up: open, the saved model, a worker's scratch, a match, then
 * everything freed. */
static int op_startup(fx *f, char *msg, size_t cap)
{
    gd_store *st = NULL;
    gd_engine *e = NULL;
    gd_engine_ws *ws = NULL;
    int rc = gd_store_open(&st, f->db, msg, cap);
    if (rc)
        return rc;
    gd_engine_config cfg = { 0.01, "", "Free" };
    if ((rc = gd_engine_create(&e, &cfg, msg, cap)))
        goto out;
    if ((rc = gd_engine_load(e, st, msg, cap)))
        goto out;
    if ((rc = gd_engine_ws_create(e, &ws))) {
        snprintf(msg, cap, "worker scratch: %s", gait_strerror(rc));
        goto out;
    }
    gd_match m;
    if ((rc = gd_engine_match(e, ws, f->probe, 5, NULL, &m, msg, cap)))
        goto out;
    if (m.decision != f->ref.decision || strcmp(m.cand[0].subject_id, f->ref.cand[0].subject_id))
        fail_msg("start-up: another answer (%s)", m.cand[0].subject_id);
out:
    gd_engine_ws_free(ws);
    gd_engine_free(e);
    gd_store_close(st);
    return rc;
}

/* The normative reference read at start-up (the band file, the profile
 * and GDI-scale models), then a stride's deviation scores. */
static int op_normative(fx *f, char *msg, size_t cap)
{
    gd_engine *e = NULL;
    gd_engine_config cfg = { 0.01, f->band, "Free" };
    int rc = gd_engine_create(&e, &cfg, msg, cap);
    if (rc)
        return rc;
    gait_v1_Deviation dv[gait_v1_DEVIATIONS_MAX];
    size_t nd = 0;
    float gps, gdi;
    rc = gd_engine_deviation(e, f->stride, dv, gait_v1_DEVIATIONS_MAX, &nd, &gps, &gdi, msg, cap);
    if (rc == 0 && !(nd > 0 && isfinite(gps) && isfinite(gdi)))
        fail_msg("normative: %zu scores, GPS %g, GDI %g", nd, (double)gps, (double)gdi);
    gd_engine_free(e);
    return rc;
}

/* A retraining: open, train on the stored templates, save the model. */
static int op_retrain(fx *f, char *msg, size_t cap)
{
    gd_store *st = NULL;
    gd_engine *e = NULL;
    int rc = gd_store_open(&st, f->db, msg, cap);
    if (rc)
        return rc;
    gd_engine_config cfg = { 0.01, "", "Free" };
    if ((rc = gd_engine_create(&e, &cfg, msg, cap)) == 0)
        rc = gd_engine_rebuild(e, st, NULL, NULL, msg, cap);
    gd_engine_free(e);
    gd_store_close(st);
    return rc;
}

/* A live enrollment into the trained gallery: subject s00's templates
 * replaced by the same ones, then a match with a new stream's fusion. */
static int op_add(fx *f, char *msg, size_t cap)
{
    double *raw = malloc(2 * GAIT_SIG_DIM * sizeof *raw);
    if (!raw) {
        snprintf(msg, cap, "out of memory");
        return GAIT_ENOMEM;
    }
    for (size_t j = 0; j < 2; j++)
        memcpy(raw + j * GAIT_SIG_DIM, f->means, GAIT_SIG_DIM * sizeof *raw);
    int64_t rowid = 0;
    int rc = gd_store_subject_rowid(f->st, "s00", &rowid, msg, cap);
    if (rc == 0)
        rc = gd_engine_add(f->e, rowid, "s00", raw, 2, 1, msg, cap);
    free(raw);
    if (rc)
        return rc;
    gd_fusion_state fs = { 0 };
    gd_match m;
    rc = match_once(f->e, f->probe, &fs, &m, msg, cap);
    gd_engine_fusion_free(&fs);
    return rc;
}

/* An own-baseline lookup (the identify path's) and a score against it. */
static int op_baseline(fx *f, char *msg, size_t cap)
{
    gd_baseline *b = calloc(1, sizeof *b);
    if (!b) {
        snprintf(msg, cap, "out of memory");
        return GAIT_ENOMEM;
    }
    pthread_mutex_t lk = PTHREAD_MUTEX_INITIALIZER;
    int rc = gd_baseline_update(b, f->e, f->st, &lk, "s01", 1000000000, msg, cap);
    if (rc == 0) {
        gait_v1_Deviation dv[gait_v1_DEVIATIONS_MAX], bo[gait_v1_DEVIATIONS_MAX];
        size_t nd = 0;
        float o, x, bov;
        rc = gd_engine_deviation(f->e, f->stride, dv, gait_v1_DEVIATIONS_MAX, &nd, &o, &x, msg,
                                 cap);
        if (rc == 0)
            gd_baseline_score(b, f->stride, 0, dv, nd, bo, gait_v1_DEVIATIONS_MAX, &bov);
    }
    free(b);
    return rc;
}

static int op_config(fx *f, char *msg, size_t cap)
{
    gd_config *c = malloc(sizeof *c);
    if (!c) {
        snprintf(msg, cap, "out of memory");
        return GAIT_ENOMEM;
    }
    gd_config_default(c);
    int rc = gd_config_load(c, f->conf, msg, cap);
    if (rc == 0)
        rc = gd_config_validate(c, msg, cap);
    free(c);
    return rc;
}

/* ---- set-up --------------------------------------------------------- */

static int setup(void **state)
{
    fx *f = calloc(1, sizeof *f);
    assert_non_null(f);
    snprintf(f->dir, sizeof f->dir, "/tmp/gaitd-oom-XXXXXX");
    assert_non_null(mkdtemp(f->dir));
    snprintf(f->db, sizeof f->db, "%s/g.db", f->dir);
    snprintf(f->band, sizeof f->band, "/tmp/gaitd-oom-band-XXXXXX");
    dfx_write_band_rows(f->band, 20); /* 6 rows: fewer JSON nodes to fail */
    snprintf(f->conf, sizeof f->conf, "%s/gaitd.conf", f->dir);
    FILE *cf = fopen(f->conf, "w");
    assert_non_null(cf);
    fprintf(cf, "[daemon]\nstate_dir = %s\n", f->dir);
    fclose(cf);
    char msg[512];
    gd_engine_config cfg = { 0.01, f->band, "Free" };
    assert_int_equal(gd_engine_create(&f->e, &cfg, msg, sizeof msg), 0);
    f->means = malloc(NS * GAIT_SIG_DIM * sizeof *f->means);
    f->probe = malloc(GAIT_SIG_DIM * sizeof *f->probe);
    f->stride = malloc(sizeof *f->stride);
    assert_non_null(f->means);
    assert_non_null(f->probe);
    assert_non_null(f->stride);
    uint64_t seed = 11;
    f->st = dfx_gallery(f->e, f->dir, NS, NT, f->means, &seed);
    for (size_t i = 0; i < GAIT_SIG_DIM; i++)
        f->probe[i] = f->means[3 * GAIT_SIG_DIM + i] + 0.1 * dfx_gauss(&seed);
    dfx_make_stride(f->stride);
    f->newraw = malloc(3 * GAIT_SIG_DIM * sizeof *f->newraw);
    assert_non_null(f->newraw);
    for (size_t i = 0; i < GAIT_SIG_DIM; i++) {
        double m = dfx_gauss(&seed);
        for (size_t j = 0; j < 3; j++)
            f->newraw[j * GAIT_SIG_DIM + i] = m + 0.1 * dfx_gauss(&seed);
    }
    /* the store as the sweeps find it: subject "new" enrolled once (each
     * committed run of op_enroll replaces it with the same), the model
     * retrained and saved */
    gd_store_close(f->st);
    f->st = NULL;
    if (op_enroll(f, msg, sizeof msg))
        fail_msg("enroll: %s", msg);
    f->n_subjects = NS + 1;
    f->n_templates = NS * NT + 3;
    assert_int_equal(gd_store_open(&f->st, f->db, msg, sizeof msg), 0);
    if (gd_engine_rebuild(f->e, f->st, NULL, NULL, msg, sizeof msg))
        fail_msg("retrain: %s", msg);
    gd_store_close(f->st);
    f->st = NULL;
    if (match_once(f->e, f->probe, NULL, &f->ref, msg, sizeof msg))
        fail_msg("match: %s", msg);
    assert_string_equal(f->ref.cand[0].subject_id, "s03");
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fx *f = *state;
    if (!f)
        return 0;
    gd_engine_free(f->e);
    unlink(f->band);
    unlink(f->conf);
    dfx_gallery_free(f->st, f->dir, f->means); /* closes the store, removes dir */
    free(f->probe);
    free(f->newraw);
    free(f->stride);
    free(f);
    return 0;
}

static int need_counter(void)
{
    if (alloc_count_available())
        return 1;
    print_message("allocation counting unavailable (AddressSanitizer owns malloc): skipped\n");
    return 0;
}

static void test_enroll(void **state)
{
    if (!need_counter())
        skip();
    sweep(*state, "enrollment (store open, commit, close)", op_enroll, check_store);
}

static void test_startup(void **state)
{
    if (!need_counter())
        skip();
    sweep(*state, "start-up (saved model, scratch, match)", op_startup, check_model);
}

static void test_normative(void **state)
{
    if (!need_counter())
        skip();
    sweep(*state, "normative reference (band file, models, a stride's scores)", op_normative,
          NULL);
}

static void test_retrain(void **state)
{
    if (!need_counter())
        skip();
    sweep(*state, "retraining (train, save the model)", op_retrain, check_model);
}

static void with_store(fx *f, int open)
{
    char msg[512];
    if (open)
        assert_int_equal(gd_store_open(&f->st, f->db, msg, sizeof msg), 0);
    else {
        gd_store_close(f->st);
        f->st = NULL;
    }
}

static void test_live_add(void **state)
{
    if (!need_counter())
        skip();
    fx *f = *state;
    with_store(f, 1);
    sweep(f, "live enrollment (gallery rows, fusion)", op_add, check_engine);
    with_store(f, 0);
}

static void test_baseline(void **state)
{
    if (!need_counter())
        skip();
    fx *f = *state;
    with_store(f, 1);
    sweep(f, "own baseline (store read, scores)", op_baseline, check_engine);
    with_store(f, 0);
}

static void test_config(void **state)
{
    if (!need_counter())
        skip();
    sweep(*state, "configuration file", op_config, NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config),
        cmocka_unit_test(test_enroll),
        cmocka_unit_test(test_startup),
        cmocka_unit_test(test_normative),
        cmocka_unit_test(test_retrain),
        cmocka_unit_test(test_live_add),
        cmocka_unit_test(test_baseline),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
