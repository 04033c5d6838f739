/* gaitd gallery store: schema and migrations, integrity check, enrollment
 * committed, delete leaves no template bytes in the database, WAL or shm
 * file (scanned for a marker), audit without template bytes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include <sqlite3.h>

#include "gait/error.h"
#include "alloc_count.h"
#include "store.h"

#define TSIZE 5000 /* larger than a page: overflow pages too */

static char dir[256];

static int setup(void **state)
{
    (void) state;
    snprintf(dir, sizeof dir, "/tmp/gaitd-store-XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void) state;
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

static void path_of(char *buf, size_t cap, const char *name)
{
    snprintf(buf, cap, "%s/%s", dir, name);
}

/* A template whose every 16-byte window at offset 16k is the marker (15
 * characters and its NUL). */
static void make_template(unsigned char *t, const char *marker16)
{
    for (size_t i = 0; i < TSIZE; i++)
        t[i] = (unsigned char) marker16[i % 16];
}

/* Occurrences of marker in a file (0 when the file is absent or empty). */
static size_t count_in_file(const char *path, const char *marker)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    size_t hits = 0;
    if (n > 0) {
        unsigned char *buf = malloc((size_t) n);
        assert_non_null(buf);
        assert_int_equal(fread(buf, 1, (size_t) n, f), (size_t) n);
        size_t m = strlen(marker);
        for (long i = 0; i + (long) m <= n; i++)
            if (!memcmp(buf + i, marker, m))
                hits++;
        free(buf);
    }
    fclose(f);
    return hits;
}

static size_t count_all(const char *db, const char *marker)
{
    char p[600];
    size_t n = count_in_file(db, marker);
    snprintf(p, sizeof p, "%s-wal", db);
    n += count_in_file(p, marker);
    snprintf(p, sizeof p, "%s-shm", db);
    n += count_in_file(p, marker);
    snprintf(p, sizeof p, "%s-journal", db);
    n += count_in_file(p, marker);
    return n;
}

/* the cap on subjects of enroll_as (0: none) */
static uint32_t max_subjects;

static int enroll_as(gd_store *s, const char *subject, const char *marker, size_t n, int replace,
                     uint32_t cap, int baseline, uint32_t *stored)
{
    unsigned char (*blobs)[TSIZE] = malloc(n * TSIZE);
    gd_template_in *t = calloc(n, sizeof *t);
    assert_non_null(blobs);
    assert_non_null(t);
    for (size_t i = 0; i < n; i++) {
        make_template(blobs[i], marker);
        t[i] = (gd_template_in) { blobs[i], TSIZE, 1, 1, 0.9, (int) (i % 2) };
    }
    gd_enroll_in in = { subject, "Display", 1.75, 70.0, "request", "client-1", 7, 1, replace, cap,
                        baseline, max_subjects };
    char msg[512];
    int rc = gd_store_enroll(s, &in, t, n, 1000, stored, msg, sizeof msg);
    if (rc)
        fprintf(stderr, "enroll: %s\n", msg);
    free(blobs);
    free(t);
    return rc;
}

static int enroll(gd_store *s, const char *subject, const char *marker, size_t n, int replace,
                  uint32_t cap, uint32_t *stored)
{
    return enroll_as(s, subject, marker, n, replace, cap, 0, stored);
}

static int list_cb(const gd_subject_info *si, void *arg)
{
    char *out = arg;
    strcat(out, si->subject_id);
    strcat(out, ",");
    return 0;
}

static int audit_cb(const char *op, const char *subject, const char *detail, void *arg)
{
    char *out = arg;
    strcat(out, op);
    strcat(out, ":");
    strcat(out, subject);
    strcat(out, ":");
    strcat(out, detail);
    strcat(out, "\n");
    return 0;
}

static void add_side(char *out, int side)
{
    size_t n = strlen(out);
    out[n] = side == 0 ? 'L' : side == 1 ? 'R' : '?';
    out[n + 1] = '\0';
}

static int side_cb(const gd_template_info *ti, void *arg)
{
    add_side(arg, ti->side);
    return 0;
}

static int side_data_cb(const gd_template_info *ti, const char *sid, const void *data,
                        size_t len, void *arg)
{
    (void) sid;
    assert_non_null(data);
    assert_true(len == TSIZE);
    add_side(arg, ti->side);
    return 0;
}

/* 'B' for a template enrolled as the baseline, '-' for another */
static int mark_cb(const gd_template_info *ti, void *arg)
{
    strcat(arg, ti->baseline ? "B" : "-");
    return 0;
}

static int mark_data_cb(const gd_template_info *ti, const char *sid, const void *data,
                        size_t len, void *arg)
{
    (void) sid;
    (void) data;
    (void) len;
    return mark_cb(ti, arg);
}

/* The own baseline: an enrollment marked as such becomes the subject's
 * baseline and demotes the previous one (kept, for identification); the
 * template cap drops ordinary templates before the baseline's; a replace
 * drops everything. */
static void test_baseline_marks(void **state)
{
    (void) state;
    char db[600], msg[512], marks[64];
    path_of(db, sizeof db, "baseline.db");
    gd_store *s;
    uint32_t stored;
    gd_subject_info si;
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    assert_int_equal(enroll_as(s, "p1", "FIRST-VISIT-001", 2, 0, 0, 0, &stored), 0);
    assert_int_equal(enroll_as(s, "p1", "BASELINE-000001", 2, 0, 0, 1, &stored), 0);
    marks[0] = '\0';
    assert_int_equal(gd_store_show(s, "p1", &si, mark_cb, marks, msg, sizeof msg), 0);
    assert_string_equal(marks, "--BB");
    /* a follow-up (not marked), then a new baseline after a treatment */
    assert_int_equal(enroll_as(s, "p1", "FOLLOW-UP-00001", 1, 0, 0, 0, &stored), 0);
    assert_int_equal(enroll_as(s, "p1", "BASELINE-000002", 2, 0, 0, 1, &stored), 0);
    marks[0] = '\0';
    assert_int_equal(gd_store_each_template_of(s, "p1", mark_data_cb, marks, msg, sizeof msg), 0);
    assert_string_equal(marks, "-----BB");
    assert_int_equal(stored, 7);
    /* cap 4: the baseline and the two newest others (the follow-ups, one
     * older than the baseline) are kept */
    assert_int_equal(enroll_as(s, "p1", "FOLLOW-UP-00002", 1, 0, 4, 0, &stored), 0);
    assert_int_equal(stored, 4);
    marks[0] = '\0';
    assert_int_equal(gd_store_show(s, "p1", &si, mark_cb, marks, msg, sizeof msg), 0);
    assert_string_equal(marks, "-BB-");
    /* another subject's baseline is its own */
    assert_int_equal(enroll_as(s, "p2", "OTHER-BASE-0001", 1, 0, 0, 1, &stored), 0);
    marks[0] = '\0';
    assert_int_equal(gd_store_show(s, "p1", &si, mark_cb, marks, msg, sizeof msg), 0);
    assert_string_equal(marks, "-BB-");
    /* the audit record says which enrollment was a baseline */
    char audit[4096] = "";
    assert_int_equal(gd_store_each_audit(s, audit_cb, audit, msg, sizeof msg), 0);
    assert_non_null(strstr(audit, "source=request baseline"));
    /* replace: only the new ones */
    assert_int_equal(enroll_as(s, "p1", "REPLACED-000001", 1, 1, 0, 0, &stored), 0);
    marks[0] = '\0';
    assert_int_equal(gd_store_show(s, "p1", &si, mark_cb, marks, msg, sizeof msg), 0);
    assert_string_equal(marks, "-");
    assert_int_equal(gd_store_integrity(s, msg, sizeof msg), 0);
    gd_store_close(s);
}

static void test_enroll_delete_no_bytes(void **state)
{
    (void) state;
    char db[600], msg[512];
    path_of(db, sizeof db, "gallery.db");
    gd_store *s;
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    assert_int_equal(gd_store_schema_version(s), GD_STORE_SCHEMA_VERSION);
    assert_int_equal(gd_store_integrity(s, msg, sizeof msg), 0);

    const char *MA = "@@ALICE-MARK-01@";
    const char *MB = "@@BOB---MARK-02@";
    uint32_t stored = 0;
    assert_int_equal(enroll(s, "alice", MA, 3, 0, 0, &stored), 0);
    assert_int_equal(stored, 3);
    assert_int_equal(enroll(s, "bob", MB, 2, 0, 0, &stored), 0);
    assert_int_equal(stored, 2);
    uint32_t ns = 0, nt = 0;
    assert_int_equal(gd_store_count(s, &ns, &nt, msg, sizeof msg), 0);
    assert_int_equal(ns, 2);
    assert_int_equal(nt, 5);
    char names[256] = "";
    assert_int_equal(gd_store_list(s, 0, 10, list_cb, names, msg, sizeof msg), 0);
    assert_string_equal(names, "alice,bob,");
    names[0] = '\0';
    assert_int_equal(gd_store_list(s, 1, 10, list_cb, names, msg, sizeof msg), 0);
    assert_string_equal(names, "bob,");
    gd_subject_info si;
    assert_int_equal(gd_store_show(s, "alice", &si, NULL, NULL, msg, sizeof msg), 0);
    assert_int_equal(si.n_templates, 3);
    assert_true(si.height_m == 1.75);
    assert_true(si.body_mass_kg == 70.0);
    assert_int_equal(gd_store_show(s, "carol", &si, NULL, NULL, msg, sizeof msg), GAIT_ENOTFOUND);
    /* the side of each template's stride comes back (enroll(): i % 2), for
     * one subject's templates with their bytes too */
    char sides[16] = "";
    assert_int_equal(gd_store_show(s, "alice", &si, side_cb, sides, msg, sizeof msg), 0);
    assert_string_equal(sides, "LRL");
    sides[0] = '\0';
    assert_int_equal(gd_store_each_template_of(s, "bob", side_data_cb, sides, msg, sizeof msg), 0);
    assert_string_equal(sides, "LR");
    assert_int_equal(gd_store_each_template_of(s, "carol", side_data_cb, sides, msg, sizeof msg),
                     GAIT_ENOTFOUND);

    /* committed: the bytes are in the files (the scanner works) */
    assert_int_equal(gd_store_checkpoint(s, msg, sizeof msg), 0);
    assert_true(count_all(db, MA) > 0);
    assert_true(count_all(db, MB) > 0);

    uint32_t nd = 0;
    assert_int_equal(gd_store_delete(s, "alice", "client-2", 9, "erasure request 17", 2000, &nd, NULL,
                                     msg, sizeof msg),
                     0);
    assert_int_equal(nd, 3);
    assert_int_equal(count_all(db, MA), 0); /* not in db, -wal, -shm */
    assert_true(count_all(db, MB) > 0);
    assert_int_equal(gd_store_delete(s, "alice", "client-2", 10, NULL, 2000, &nd, NULL, msg, sizeof msg),
                     GAIT_ENOTFOUND);

    /* replace: bob's old templates are gone from the files as well */
    const char *MC = "@@BOB---MARK-03@";
    assert_int_equal(enroll(s, "bob", MC, 1, 1, 0, &stored), 0);
    assert_int_equal(stored, 1);
    assert_int_equal(count_all(db, MB), 0);
    assert_true(count_all(db, MC) > 0);

    /* cap: at most 2 templates kept */
    const char *MD = "@@DAVE--MARK-04@";
    assert_int_equal(enroll(s, "dave", MD, 5, 0, 2, &stored), 0);
    assert_int_equal(stored, 2);

    char audit[4096] = "";
    assert_int_equal(gd_store_each_audit(s, audit_cb, audit, msg, sizeof msg), 0);
    assert_non_null(strstr(audit, "enroll:alice:"));
    assert_non_null(strstr(audit, "delete:alice:templates_deleted=3 reason=erasure request 17"));
    assert_non_null(strstr(audit, "enroll:bob:"));
    assert_int_equal(gd_store_audit(s, "identify", "bob", "c", 3, "decision=match", 3000, msg,
                                    sizeof msg), 0);
    /* a batch: one transaction, every record in order */
    gd_store_audit_rec batch[3];
    memset(batch, 0, sizeof batch);
    for (int i = 0; i < 3; i++) {
        snprintf(batch[i].subject_id, sizeof batch[i].subject_id, "bob");
        snprintf(batch[i].detail, sizeof batch[i].detail, "stride=%d", i);
        batch[i].at_ns = 4000 + i;
    }
    assert_int_equal(gd_store_audit_many(s, "identify", batch, 3, msg, sizeof msg), 0);
    assert_int_equal(gd_store_audit_many(s, "identify", batch, 0, msg, sizeof msg), 0);
    audit[0] = 0;
    assert_int_equal(gd_store_each_audit(s, audit_cb, audit, msg, sizeof msg), 0);
    const char *b0 = strstr(audit, "identify:bob:stride=0"), *b2 = strstr(audit, "identify:bob:stride=2");
    assert_non_null(b0);
    assert_non_null(b2);
    assert_true(b0 < b2);
    gd_store_close(s);

    /* reopen: integrity ok, contents as left */
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    assert_int_equal(gd_store_show(s, "alice", &si, NULL, NULL, msg, sizeof msg), GAIT_ENOTFOUND);
    assert_int_equal(gd_store_show(s, "bob", &si, NULL, NULL, msg, sizeof msg), 0);
    assert_int_equal(si.n_templates, 1);
    assert_int_equal(gd_store_count(s, &ns, &nt, msg, sizeof msg), 0);
    assert_int_equal(ns, 2);
    assert_int_equal(nt, 3);
    gd_store_close(s);
    /* the audit records never held template bytes */
    assert_int_equal(count_all(db, MA), 0);
    assert_int_equal(count_all(db, MB), 0);
}

/* A delete whose COMMIT succeeded is a success even when the checkpoint
 * after it fails (another connection holds a read snapshot from before
 * it: TRUNCATE waits the busy timeout, then gives up): 0, the checkpoint's
 * failure said in msg, the subject gone; the next checkpoint, once the
 * reader lets go, erases its bytes from the WAL too. */
static void test_delete_checkpoint_fails(void **state)
{
    (void) state;
    char db[512], msg[512];
    path_of(db, sizeof db, "ckpt.db");
    gd_store *s = NULL;
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    const char *MA = "@@ERIN---MARK-05@", *MB = "@@FRED---MARK-06@";
    uint32_t stored = 0;
    assert_int_equal(enroll(s, "erin", MA, 2, 0, 0, &stored), 0);
    assert_int_equal(enroll(s, "fred", MB, 1, 0, 0, &stored), 0);
    sqlite3 *rd = NULL;
    assert_int_equal(sqlite3_open_v2(db, &rd, SQLITE_OPEN_READONLY, NULL), SQLITE_OK);
    sqlite3_stmt *st = NULL;
    assert_int_equal(sqlite3_exec(rd, "BEGIN", NULL, NULL, NULL), SQLITE_OK);
    assert_int_equal(sqlite3_prepare_v2(rd, "SELECT count(*) FROM templates", -1, &st, NULL),
                     SQLITE_OK);
    assert_int_equal(sqlite3_step(st), SQLITE_ROW);
    assert_int_equal(sqlite3_column_int(st, 0), 3); /* the snapshot before the delete */
    uint32_t nd = 0;
    int64_t row = 0;
    msg[0] = '\0';
    assert_int_equal(gd_store_delete(s, "erin", "c", 1, "", 2000, &nd, &row, msg, sizeof msg), 0);
    print_message("delete with a reader holding an old snapshot: '%s'\n", msg);
    assert_int_equal(nd, 2);
    assert_true(row > 0);
    assert_non_null(strstr(msg, "checkpoint"));
    gd_subject_info si;
    assert_int_equal(gd_store_show(s, "erin", &si, NULL, NULL, msg, sizeof msg), GAIT_ENOTFOUND);
    uint32_t ns = 0, nt = 0;
    assert_int_equal(gd_store_count(s, &ns, &nt, msg, sizeof msg), 0);
    assert_int_equal(ns, 1);
    assert_int_equal(nt, 1);
    sqlite3_finalize(st);
    sqlite3_exec(rd, "COMMIT", NULL, NULL, NULL);
    sqlite3_close(rd);
    /* the reader gone: a delete's checkpoint is clean again, msg empty,
     * and neither subject's bytes are left in any of the files */
    assert_int_equal(gd_store_delete(s, "fred", "c", 2, "", 2000, &nd, NULL, msg, sizeof msg), 0);
    assert_string_equal(msg, "");
    assert_int_equal(count_all(db, MA), 0);
    assert_int_equal(count_all(db, MB), 0);
    gd_store_close(s);
}

/* max_subjects: at the cap a new subject is refused (GAIT_ERANGE) and
 * nothing of it stored; the enrolled ones still add and replace
 * templates; a delete makes room. Counts against what was enrolled. */
static void test_max_subjects(void **state)
{
    (void) state;
    char db[512], msg[512];
    path_of(db, sizeof db, "cap.db");
    gd_store *s = NULL;
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    uint32_t stored = 0, ns = 0, nt = 0, nd = 0;
    max_subjects = 2;
    assert_int_equal(enroll(s, "ann", "@@ANN----MARK-07@", 2, 0, 0, &stored), 0);
    assert_int_equal(enroll(s, "ben", "@@BEN----MARK-08@", 1, 0, 0, &stored), 0);
    assert_int_equal(enroll(s, "cid", "@@CID----MARK-09@", 3, 0, 0, &stored), GAIT_ERANGE);
    assert_int_equal(count_all(db, "@@CID----MARK-09@"), 0);
    assert_int_equal(gd_store_count(s, &ns, &nt, msg, sizeof msg), 0);
    assert_int_equal(ns, 2);
    assert_int_equal(nt, 3);
    gd_subject_info si;
    assert_int_equal(gd_store_show(s, "cid", &si, NULL, NULL, msg, sizeof msg), GAIT_ENOTFOUND);
    /* at the cap, the enrolled subjects' own enrollments go on */
    assert_int_equal(enroll(s, "ann", "@@ANN----MARK-07@", 2, 0, 0, &stored), 0);
    assert_int_equal(stored, 4);
    assert_int_equal(enroll(s, "ben", "@@BEN----MARK-08@", 2, 1, 0, &stored), 0);
    assert_int_equal(stored, 2);
    /* a delete makes room */
    assert_int_equal(gd_store_delete(s, "ben", "c", 3, "", 2000, &nd, NULL, msg, sizeof msg), 0);
    assert_int_equal(enroll(s, "cid", "@@CID----MARK-09@", 3, 0, 0, &stored), 0);
    assert_int_equal(gd_store_count(s, &ns, &nt, msg, sizeof msg), 0);
    assert_int_equal(ns, 2);
    assert_int_equal(nt, 7);
    max_subjects = 0;
    assert_int_equal(enroll(s, "dee", "@@DEE----MARK-10@", 1, 0, 0, &stored), 0);
    gd_store_close(s);
}

static void test_model_blob(void **state)
{
    (void) state;
    char db[600], msg[512];
    path_of(db, sizeof db, "model.db");
    gd_store *s;
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    void *data;
    size_t len;
    assert_int_equal(gd_store_load_model(s, &data, &len, msg, sizeof msg), GAIT_ENOTFOUND);
    const char blob[] = "normalisation statistics";
    assert_int_equal(gd_store_save_model(s, blob, sizeof blob, 2, 4, 5, msg, sizeof msg), 0);
    assert_int_equal(gd_store_load_model(s, &data, &len, msg, sizeof msg), 0);
    assert_int_equal(len, sizeof blob);
    assert_memory_equal(data, blob, len);
    free(data);
    gd_store_close(s);
}

static void exec_sql(const char *db, const char *sql)
{
    sqlite3 *h;
    assert_int_equal(sqlite3_open(db, &h), SQLITE_OK);
    char *e = NULL;
    int rc = sqlite3_exec(h, sql, NULL, NULL, &e);
    if (rc != SQLITE_OK)
        fprintf(stderr, "sql: %s\n", e ? e : "?");
    sqlite3_free(e);
    assert_int_equal(rc, SQLITE_OK);
    sqlite3_close(h);
}

/* Out of memory at every allocation of an enrollment (SQLite's included,
 * tests/common/alloc_count): each attempt is stored whole or not at all,
 * says so (0, or GAIT_ENOMEM: SQLITE_NOMEM is not an I/O failure), leaves nothing allocated behind, and the store stays sound:
 * integrity_check ok, every acknowledged subject there with its templates,
 * and an enrollment works again once memory is back. */
static void test_enroll_oom(void **state)
{
    (void) state;
    if (!alloc_count_available()) {
        print_message("allocation counting unavailable (AddressSanitizer): skipped\n");
        skip();
    }
    char db[600], msg[512];
    path_of(db, sizeof db, "oom.db");
    gd_store *s;
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    uint32_t stored = 0;
    assert_int_equal(enroll(s, "base", "BASE-MARK-00001", 2, 0, 0, &stored), 0);
    /* two templates, made before the allocator is armed */
    static unsigned char blobs[2][TSIZE];
    gd_template_in t[2];
    for (int i = 0; i < 2; i++) {
        make_template(blobs[i], "OOM-MARK-000001");
        t[i] = (gd_template_in) { blobs[i], TSIZE, 1, 1, 0.9, i };
    }
    gd_enroll_in in = { "count", "Display", 1.75, 70.0, "request", "client-1", 7, 1, 0, 0, 0, 0 };
    /* the allocations of one enrollment */
    alloc_count_arm();
    assert_int_equal(gd_store_enroll(s, &in, t, 2, 1000, &stored, msg, sizeof msg), 0);
    long n = alloc_count_disarm();
    int ok = 2; /* base, count */
    long failed = 0;
    for (long k = 1; k <= n; k++) {
        char id[32];
        snprintf(id, sizeof id, "oom%03ld", k);
        in.subject_id = id;
        alloc_count_track(1);
        alloc_count_fail_at(k);
        alloc_count_arm();
        int rc = gd_store_enroll(s, &in, t, 2, 1000, &stored, msg, sizeof msg);
        alloc_count_disarm();
        long live = alloc_count_live();
        alloc_count_track(0);
        if (rc != 0 && rc != GAIT_ENOMEM)
            fail_msg("allocation %ld of %ld failing: enrollment gave %d", k, n, rc);
        /* SQLite keeps its page cache and statement caches: what stays
         * allocated is the connection's, bounded, not one leak per try */
        if (live > 64)
            fail_msg("allocation %ld of %ld failing: %ld allocations left behind", k, n, live);
        gd_subject_info si;
        int shown = gd_store_show(s, id, &si, NULL, NULL, msg, sizeof msg);
        if (rc == 0) {
            ok++;
            assert_int_equal(shown, 0);
            assert_int_equal(si.n_templates, 2);
        } else {
            failed++;
            assert_int_equal(shown, GAIT_ENOTFOUND); /* all or nothing */
        }
    }
    assert_int_equal(gd_store_integrity(s, msg, sizeof msg), 0);
    uint32_t ns = 0, nt = 0;
    assert_int_equal(gd_store_count(s, &ns, &nt, msg, sizeof msg), 0);
    assert_int_equal(ns, (uint32_t) ok);
    assert_int_equal(nt, (uint32_t) (2 * ok));
    assert_int_equal(enroll(s, "after", "AFTER-MARK-0001", 2, 0, 0, &stored), 0);
    print_message("enrollment: %ld allocation calls, each failed in turn: %ld refused whole, "
                  "%ld stored\n", n, failed, (long) ok - 2);
    gd_store_close(s);
    unlink(db);
}

static void test_migrations(void **state)
{
    (void) state;
    char db[600], msg[512];
    path_of(db, sizeof db, "old.db");
    gd_store *s;
    /* a gallery written by schema 1 (no body mass, no indexes) */
    assert_int_equal(gd_store_open_version(&s, db, 1, msg, sizeof msg), 0);
    assert_int_equal(gd_store_schema_version(s), 1);
    gd_store_close(s);
    exec_sql(db, "INSERT INTO subjects(subject_id, display_name, height_m, enrolled_ns, updated_ns) "
                 "VALUES('old', 'Old One', 1.6, 1, 1);"
                 "INSERT INTO templates(subject, created_ns, sig_version, n_strides, quality, "
                 "source, data) VALUES(1, 1, 1, 1, 0.5, 'request', x'00112233');");
    /* opening migrates to the current schema and keeps the data */
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    assert_int_equal(gd_store_schema_version(s), GD_STORE_SCHEMA_VERSION);
    gd_subject_info si;
    assert_int_equal(gd_store_show(s, "old", &si, NULL, NULL, msg, sizeof msg), 0);
    assert_string_equal(si.display_name, "Old One");
    assert_int_equal(si.n_templates, 1);
    assert_true(si.body_mass_kg == 0.0);
    /* a template stored before schema 3: its side is unknown */
    char sides[16] = "";
    assert_int_equal(gd_store_show(s, "old", &si, side_cb, sides, msg, sizeof msg), 0);
    assert_string_equal(sides, "?");
    /* and before schema 4 it was no baseline */
    char marks[16] = "";
    assert_int_equal(gd_store_show(s, "old", &si, mark_cb, marks, msg, sizeof msg), 0);
    assert_string_equal(marks, "-");
    gd_store_close(s);
    /* idempotent */
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    assert_int_equal(gd_store_schema_version(s), GD_STORE_SCHEMA_VERSION);
    gd_store_close(s);

    /* a newer schema is refused, the file untouched */
    exec_sql(db, "PRAGMA user_version = 99");
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), GAIT_EUNSUPPORTED);
    assert_non_null(strstr(msg, "newer"));
}

/* A full store (the size cap; a full disk is the same SQLITE_FULL): the
 * enrollment that does not fit is GAIT_ENOSPC and changes nothing, every
 * acknowledged one is still there, integrity holds, an audit record that
 * does not fit is refused the same way, a delete makes room and enrolling
 * works again. */
static void test_full(void **state)
{
    (void) state;
    char db[600], msg[512];
    path_of(db, sizeof db, "full.db");
    gd_store *s = NULL;
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    int64_t base = gd_store_bytes(s);
    assert_true(base > 0);
    /* room for a few enrollments of 4 templates of TSIZE bytes */
    assert_int_equal(gd_store_set_max_bytes(s, base + 6 * 4 * TSIZE, msg, sizeof msg), 0);
    char id[32];
    int k = 0, rc = 0;
    uint32_t stored = 0;
    for (; k < 50; k++) {
        snprintf(id, sizeof id, "s%02d", k);
        if ((rc = enroll(s, id, "FULLFULLFULLFULL", 4, 0, 0, &stored)) != 0)
            break;
    }
    assert_int_equal(rc, GAIT_ENOSPC);
    assert_true(k >= 2 && k < 50);
    uint32_t subjects = 0, templates = 0;
    assert_int_equal(gd_store_count(s, &subjects, &templates, msg, sizeof msg), 0);
    assert_int_equal(subjects, (uint32_t) k); /* the refused one left nothing */
    assert_int_equal(templates, (uint32_t) (4 * k));
    assert_int_equal(gd_store_integrity(s, msg, sizeof msg), 0);
    /* audit records: refused too once nothing fits */
    gd_store_audit_rec a[64];
    for (int i = 0; i < 64; i++)
        a[i] = (gd_store_audit_rec) { "s00", "x", 1000 };
    int arc = 0;
    for (int i = 0; i < 200 && !arc; i++)
        arc = gd_store_audit_many(s, "identify", a, 64, msg, sizeof msg);
    assert_int_equal(arc, GAIT_ENOSPC);
    assert_non_null(strstr(msg, "full"));
    for (arc = 0; !arc;)
        arc = gd_store_audit(s, "identify", "s00", "c", 1, "x", 1000, msg, sizeof msg);
    assert_int_equal(arc, GAIT_ENOSPC); /* not even one record fits now */
    /* deletes still work when nothing fits (the subject's pages are freed
     * before its audit record is written) and make room (two subjects: the
     * first one's room goes to the audit records) */
    uint32_t nd = 0;
    assert_int_equal(gd_store_delete(s, "s00", "c", 1, "", 2000, &nd, NULL, msg, sizeof msg), 0);
    assert_int_equal(nd, 4u);
    assert_int_equal(gd_store_delete(s, "s01", "c", 2, "", 2000, &nd, NULL, msg, sizeof msg), 0);
    assert_int_equal(enroll(s, "again", "FULLFULLFULLFULL", 4, 0, 0, &stored), 0);
    /* no cap: the disk only */
    assert_int_equal(gd_store_set_max_bytes(s, 0, msg, sizeof msg), 0);
    assert_int_equal(enroll(s, id, "FULLFULLFULLFULL", 4, 0, 0, &stored), 0);
    gd_store_close(s);
    /* everything acknowledged is there after reopening */
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    assert_int_equal(gd_store_count(s, &subjects, &templates, msg, sizeof msg), 0);
    assert_int_equal(subjects, (uint32_t) k);
    assert_int_equal(gd_store_integrity(s, msg, sizeof msg), 0);
    gd_store_close(s);
}

/* Audit retention: the records before the cut go, the oldest first and at
 * most max_rows a call; the others stay. */
static void test_audit_prune(void **state)
{
    (void) state;
    char db[600], msg[512];
    path_of(db, sizeof db, "prune.db");
    gd_store *s = NULL;
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    gd_store_audit_rec a[100];
    for (int i = 0; i < 100; i++) {
        snprintf(a[i].subject_id, sizeof a[i].subject_id, "s%03d", i);
        snprintf(a[i].detail, sizeof a[i].detail, "n=%d", i);
        a[i].at_ns = 1000 + i; /* i = 0..99 in time order */
    }
    assert_int_equal(gd_store_audit_many(s, "identify", a, 100, msg, sizeof msg), 0);
    uint32_t n = 0;
    /* before t = 1060: 60 records, 25 a call */
    assert_int_equal(gd_store_audit_prune(s, 1060, 25, &n, msg, sizeof msg), 0);
    assert_int_equal(n, 25u);
    assert_int_equal(gd_store_audit_prune(s, 1060, 25, &n, msg, sizeof msg), 0);
    assert_int_equal(n, 25u);
    assert_int_equal(gd_store_audit_prune(s, 1060, 25, &n, msg, sizeof msg), 0);
    assert_int_equal(n, 10u);
    assert_int_equal(gd_store_audit_prune(s, 1060, 25, &n, msg, sizeof msg), 0);
    assert_int_equal(n, 0u);
    static char out[16384];
    out[0] = '\0';
    assert_int_equal(gd_store_each_audit(s, audit_cb, out, msg, sizeof msg), 0);
    assert_null(strstr(out, "s059"));
    assert_non_null(strstr(out, "identify:s060:n=60\n"));
    assert_non_null(strstr(out, "identify:s099:n=99\n"));
    gd_store_close(s);
}

/* Backup while the store is open and written, restore into a store that
 * changed since: the restored store is the backup's (subjects, templates,
 * integrity); a backup never overwrites a file; a damaged or foreign file
 * is not restored and the store keeps what it had. */
static void test_backup_restore(void **state)
{
    (void) state;
    char db[600], bk[600], bad[600], msg[512];
    path_of(db, sizeof db, "live.db");
    path_of(bk, sizeof bk, "backup.db");
    path_of(bad, sizeof bad, "bad.db");
    gd_store *s = NULL;
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    uint32_t stored = 0, ns = 0, nt = 0;
    assert_int_equal(enroll(s, "anna", "BACKUPBACKUPBACK", 3, 0, 0, &stored), 0);
    assert_int_equal(enroll(s, "ben", "BACKUPBACKUPBACK", 2, 0, 0, &stored), 0);
    /* online: the store stays open (a WAL with uncheckpointed frames) */
    assert_int_equal(gd_store_backup(db, bk, &ns, &nt, msg, sizeof msg), 0);
    assert_int_equal(ns, 2u);
    assert_int_equal(nt, 5u);
    assert_int_equal(gd_store_backup(db, bk, NULL, NULL, msg, sizeof msg), GAIT_EINVAL);
    assert_non_null(strstr(msg, "exists"));
    /* the store moves on */
    assert_int_equal(enroll(s, "carl", "BACKUPBACKUPBACK", 4, 0, 0, &stored), 0);
    uint32_t nd = 0;
    assert_int_equal(gd_store_delete(s, "anna", "c", 1, NULL, 2000, &nd, NULL, msg, sizeof msg), 0);
    gd_store_close(s);
    /* a damaged file is refused, the store is untouched */
    FILE *f = fopen(bad, "wb");
    assert_non_null(f);
    fputs("SQLite format 3", f);
    for (int i = 0; i < 8192; i++)
        fputc(i * 7, f);
    fclose(f);
    assert_int_not_equal(gd_store_restore(bad, db, NULL, NULL, msg, sizeof msg), 0);
    assert_non_null(strstr(msg, "not a usable backup"));
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    assert_int_equal(gd_store_count(s, &ns, &nt, msg, sizeof msg), 0);
    assert_int_equal(ns, 2u); /* ben, carl */
    gd_store_close(s);
    /* restore: the backup's content */
    assert_int_equal(gd_store_restore(bk, db, &ns, &nt, msg, sizeof msg), 0);
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    assert_int_equal(gd_store_count(s, &ns, &nt, msg, sizeof msg), 0);
    assert_int_equal(ns, 2u);
    assert_int_equal(nt, 5u);
    int64_t row = 0;
    assert_int_equal(gd_store_subject_rowid(s, "anna", &row, msg, sizeof msg), 0);
    assert_int_equal(gd_store_subject_rowid(s, "carl", &row, msg, sizeof msg), GAIT_ENOTFOUND);
    assert_int_equal(gd_store_integrity(s, msg, sizeof msg), 0);
    assert_int_equal(gd_store_schema_version(s), GD_STORE_SCHEMA_VERSION);
    /* and it is writable as before */
    assert_int_equal(enroll(s, "dora", "BACKUPBACKUPBACK", 1, 0, 0, &stored), 0);
    gd_store_close(s);
}

static void test_corrupt_refused(void **state)
{
    (void) state;
    char db[600], msg[512];
    path_of(db, sizeof db, "corrupt.db");
    gd_store *s;
    assert_int_equal(gd_store_open(&s, db, msg, sizeof msg), 0);
    uint32_t stored;
    assert_int_equal(enroll(s, "x", "@@XXXXX-MARK-05@", 4, 0, 0, &stored), 0);
    gd_store_close(s);
    /* scribble over the pages after the first */
    FILE *f = fopen(db, "r+b");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    assert_true(n > 8192);
    unsigned char junk[4096];
    for (size_t i = 0; i < sizeof junk; i++)
        junk[i] = (unsigned char) (i * 7 + 3);
    for (long off = 4096; off + 4096 <= n; off += 8192) {
        fseek(f, off, SEEK_SET);
        fwrite(junk, 1, sizeof junk, f);
    }
    fclose(f);
    int rc = gd_store_open(&s, db, msg, sizeof msg);
    assert_true(rc < 0);
    fprintf(stderr, "corrupt store refused as expected: %s\n", msg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_enroll_delete_no_bytes),
        cmocka_unit_test(test_delete_checkpoint_fails),
        cmocka_unit_test(test_max_subjects),
        cmocka_unit_test(test_model_blob),
        cmocka_unit_test(test_baseline_marks),
        cmocka_unit_test(test_migrations),
        cmocka_unit_test(test_enroll_oom),
        cmocka_unit_test(test_corrupt_refused),
        cmocka_unit_test(test_full),
        cmocka_unit_test(test_audit_prune),
        cmocka_unit_test(test_backup_restore),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
