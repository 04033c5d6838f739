#include "store.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <sqlite3.h>

#include "gait/error.h"

struct gd_store {
    sqlite3 *db;
    int version;
};

/* Migration i takes the schema from version i to i + 1. */
static const char *const migrations[GD_STORE_SCHEMA_VERSION] = {
    /* 0 -> 1 */
    "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);"
    "CREATE TABLE subjects("
    "  id INTEGER PRIMARY KEY,"
    "  subject_id TEXT NOT NULL UNIQUE,"
    "  display_name TEXT NOT NULL DEFAULT '',"
    "  height_m REAL NOT NULL DEFAULT 0,"
    "  enrolled_ns INTEGER NOT NULL,"
    "  updated_ns INTEGER NOT NULL);"
    "CREATE TABLE templates("
    "  id INTEGER PRIMARY KEY,"
    "  subject INTEGER NOT NULL REFERENCES subjects(id) ON DELETE CASCADE,"
    "  created_ns INTEGER NOT NULL,"
    "  sig_version INTEGER NOT NULL,"
    "  n_strides INTEGER NOT NULL,"
    "  quality REAL NOT NULL,"
    "  source TEXT NOT NULL,"
    "  data BLOB NOT NULL);"
    "CREATE TABLE enrollments("
    "  id INTEGER PRIMARY KEY,"
    "  subject INTEGER NOT NULL REFERENCES subjects(id) ON DELETE CASCADE,"
    "  time_ns INTEGER NOT NULL,"
    "  source TEXT NOT NULL,"
    "  n_templates INTEGER NOT NULL,"
    "  n_rejected INTEGER NOT NULL,"
    "  client_id TEXT NOT NULL,"
    "  request_id INTEGER NOT NULL);"
    "CREATE TABLE normalisation("
    "  id INTEGER PRIMARY KEY CHECK (id = 1),"
    "  trained_ns INTEGER NOT NULL,"
    "  n_subjects INTEGER NOT NULL,"
    "  n_templates INTEGER NOT NULL,"
    "  data BLOB NOT NULL);"
    "CREATE TABLE audit("
    "  id INTEGER PRIMARY KEY,"
    "  time_ns INTEGER NOT NULL,"
    "  op TEXT NOT NULL,"
    "  subject_id TEXT NOT NULL,"
    "  client_id TEXT NOT NULL,"
    "  request_id INTEGER NOT NULL,"
    "  detail TEXT NOT NULL);"
    "INSERT INTO meta(key, value) VALUES('created_by', 'gaitd');",
    /* 1 -> 2: body mass of a subject, indexes */
    "ALTER TABLE subjects ADD COLUMN body_mass_kg REAL NOT NULL DEFAULT 0;"
    "CREATE INDEX templates_subject ON templates(subject);"
    "CREATE INDEX enrollments_subject ON enrollments(subject);"
    "CREATE INDEX audit_time ON audit(time_ns);",
    /* 2 -> 3: the side of a template's stride (the own baseline per side) */
    "ALTER TABLE templates ADD COLUMN side INTEGER NOT NULL DEFAULT -1;",
    /* 3 -> 4: templates enrolled as the subject's own baseline */
    "ALTER TABLE templates ADD COLUMN baseline INTEGER NOT NULL DEFAULT 0;",
};

/* A full disk and the max_page_count cap (gd_store_set_max_bytes) are
 * both SQLITE_FULL: GAIT_ENOSPC, so that gaitd can say so to the client
 * and recover once there is room; out of memory GAIT_ENOMEM (transient,
 * not the store's fault); every other failure GAIT_EIO. */
static int sql_code(sqlite3 *db)
{
    int x = db ? sqlite3_extended_errcode(db) : SQLITE_ERROR, c = x & 0xff;
    if (x == SQLITE_IOERR_NOMEM)
        return GAIT_ENOMEM;
    return c == SQLITE_FULL ? GAIT_ENOSPC : c == SQLITE_NOMEM ? GAIT_ENOMEM : GAIT_EIO;
}

static int fail(sqlite3 *db, int code, char *msg, size_t cap, const char *what)
{
    if (msg && cap)
        snprintf(msg, cap, "%s: %s", what, db ? sqlite3_errmsg(db) : "no database");
    return code == GAIT_EIO ? sql_code(db) : code;
}

static int exec(gd_store *s, const char *sql, char *msg, size_t cap)
{
    char *e = NULL;
    if (sqlite3_exec(s->db, sql, NULL, NULL, &e) != SQLITE_OK) {
        if (msg && cap)
            snprintf(msg, cap, "%s", e ? e : sqlite3_errmsg(s->db));
        sqlite3_free(e);
        return sql_code(s->db);
    }
    return 0;
}

static int get_int(gd_store *s, const char *sql, int64_t *out)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(s->db, sql, -1, &st, NULL) != SQLITE_OK)
        return sql_code(s->db);
    int rc = 0;
    if (sqlite3_step(st) == SQLITE_ROW)
        *out = sqlite3_column_int64(st, 0);
    else
        rc = sql_code(s->db);
    sqlite3_finalize(st);
    return rc;
}

int gd_store_schema_version(gd_store *s)
{
    return s ? s->version : -1;
}

static int integrity_once(gd_store *s, char *msg, size_t cap)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(s->db, "PRAGMA integrity_check", -1, &st, NULL) != SQLITE_OK)
        return fail(s->db, GAIT_EIO, msg, cap, "integrity_check");
    int rc = GAIT_EFORMAT;
    if (sqlite3_step(st) == SQLITE_ROW) {
        const char *r = (const char *) sqlite3_column_text(st, 0);
        if (r && !strcmp(r, "ok"))
            rc = 0;
        else if (msg && cap)
            snprintf(msg, cap, "integrity_check: %s", r ? r : "(null)");
    } else {
        rc = fail(s->db, GAIT_EIO, msg, cap, "integrity_check");
    }
    sqlite3_finalize(st);
    return rc;
}

/* integrity_check reports a page it could not fetch for want of memory
 * ("failed to get page N", and the pages below it as never used) as it
 * reports corruption: a report is believed when a second check agrees
 * (corruption stays; a transient failure does not). */
int gd_store_integrity(gd_store *s, char *msg, size_t cap)
{
    int rc = integrity_once(s, msg, cap);
    if (rc == GAIT_EFORMAT)
        rc = integrity_once(s, msg, cap);
    return rc;
}

int gd_store_checkpoint(gd_store *s, char *msg, size_t cap)
{
    int logn = 0, ckpt = 0;
    int rc = sqlite3_wal_checkpoint_v2(s->db, NULL, SQLITE_CHECKPOINT_TRUNCATE, &logn, &ckpt);
    if (rc != SQLITE_OK)
        return fail(s->db, GAIT_EIO, msg, cap, "wal_checkpoint(TRUNCATE)");
    return 0;
}

/* src -> dst page by page (sqlite3_backup); both open. */
static int copy_db(sqlite3 *src, sqlite3 *dst, char *msg, size_t cap, const char *what)
{
    sqlite3_backup *b = sqlite3_backup_init(dst, "main", src, "main");
    if (!b)
        return fail(dst, GAIT_EIO, msg, cap, what);
    int r;
    /* 256 pages a step: gaitd's writers wait at most one step (busy timeout).
     * Busy or locked steps are retried for at most COPY_BUSY_MS in all: a
     * source that another connection keeps locked (or, for a backup from
     * another process, keeps changing: the copy restarts) ends in an error,
     * not a hang. */
    enum { COPY_BUSY_MS = 30000, COPY_WAIT_MS = 10 };
    int waited = 0;
    while ((r = sqlite3_backup_step(b, 256)) == SQLITE_OK ||
           ((r == SQLITE_BUSY || r == SQLITE_LOCKED) && waited < COPY_BUSY_MS))
        if (r != SQLITE_OK) {
            sqlite3_sleep(COPY_WAIT_MS);
            waited += COPY_WAIT_MS;
        }
    sqlite3_backup_finish(b);
    if (r == SQLITE_BUSY || r == SQLITE_LOCKED) {
        snprintf(msg, cap, "%s: the database stayed busy for %d s", what, COPY_BUSY_MS / 1000);
        return GAIT_EIO;
    }
    if (r != SQLITE_DONE)
        return fail(dst, GAIT_EIO, msg, cap, what);
    return 0;
}

/* integrity_check, schema version and counts of the database at path */
static int check_copy(const char *path, uint32_t *subjects, uint32_t *templates, char *msg,
                      size_t cap)
{
    gd_store t = { 0 };
    if (sqlite3_open_v2(path, &t.db, SQLITE_OPEN_READONLY, NULL) != SQLITE_OK) {
        int rc = fail(t.db, GAIT_EIO, msg, cap, path);
        sqlite3_close(t.db);
        return rc;
    }
    int64_t v = -1;
    int rc = gd_store_integrity(&t, msg, cap);
    if (!rc && get_int(&t, "PRAGMA user_version", &v))
        rc = fail(t.db, GAIT_EIO, msg, cap, "user_version");
    if (!rc && (v < 1 || v > GD_STORE_SCHEMA_VERSION)) {
        snprintf(msg, cap, "%s: schema version %lld, this gaitd reads 1..%d", path, (long long) v,
                 GD_STORE_SCHEMA_VERSION);
        rc = GAIT_EUNSUPPORTED;
    }
    if (!rc)
        rc = gd_store_count(&t, subjects, templates, msg, cap);
    sqlite3_close(t.db);
    return rc;
}

static int sync_path(const char *path)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    int r = fsync(fd);
    close(fd);
    return r;
}

int gd_store_backup(const char *src_path, const char *dst_path, uint32_t *subjects,
                    uint32_t *templates, char *msg, size_t cap)
{
    if (access(dst_path, F_OK) == 0) {
        snprintf(msg, cap, "%s exists: a backup never overwrites a file", dst_path);
        return GAIT_EINVAL;
    }
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp", dst_path) >= (int) sizeof tmp) {
        snprintf(msg, cap, "backup path too long");
        return GAIT_EINVAL;
    }
    unlink(tmp);
    sqlite3 *src = NULL, *dst = NULL;
    int rc = 0;
    if (sqlite3_open_v2(src_path, &src, SQLITE_OPEN_READONLY, NULL) != SQLITE_OK)
        rc = fail(src, GAIT_EIO, msg, cap, src_path);
    else
        sqlite3_busy_timeout(src, 2000);
    if (!rc && sqlite3_open_v2(tmp, &dst, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, NULL) !=
                   SQLITE_OK)
        rc = fail(dst, GAIT_EIO, msg, cap, tmp);
    if (!rc)
        rc = copy_db(src, dst, msg, cap, "backup");
    /* the copy is a single file: no WAL beside it */
    if (!rc && sqlite3_exec(dst, "PRAGMA journal_mode=DELETE", NULL, NULL, NULL) != SQLITE_OK)
        rc = fail(dst, GAIT_EIO, msg, cap, "backup: journal_mode");
    sqlite3_close(dst);
    sqlite3_close(src);
    if (!rc)
        rc = check_copy(tmp, subjects, templates, msg, cap);
    if (!rc && (sync_path(tmp) || rename(tmp, dst_path))) {
        snprintf(msg, cap, "%s: %s", dst_path, strerror(errno));
        rc = errno == ENOSPC ? GAIT_ENOSPC : GAIT_EIO;
    }
    if (rc)
        unlink(tmp);
    return rc;
}

int gd_store_restore(const char *src_path, const char *dst_path, uint32_t *subjects,
                     uint32_t *templates, char *msg, size_t cap)
{
    char m[512];
    int rc = check_copy(src_path, subjects, templates, m, sizeof m);
    if (rc) {
        snprintf(msg, cap, "%s is not a usable backup: %s", src_path, m);
        return rc;
    }
    /* into the store through SQLite (its WAL and locks stay coherent),
     * then a checkpoint so that the file alone holds the result */
    gd_store *s = NULL;
    rc = gd_store_open(&s, dst_path, m, sizeof m);
    if (rc || !s) {
        snprintf(msg, cap, "%s: %s", dst_path, m);
        return rc ? rc : GAIT_EIO;
    }
    sqlite3 *src = NULL;
    if (sqlite3_open_v2(src_path, &src, SQLITE_OPEN_READONLY, NULL) != SQLITE_OK)
        rc = fail(src, GAIT_EIO, msg, cap, src_path);
    if (!rc)
        rc = copy_db(src, s->db, msg, cap, "restore");
    sqlite3_close(src);
    gd_store_close(s);
    return rc;
}

int gd_store_set_max_bytes(gd_store *s, int64_t max_bytes, char *msg, size_t cap)
{
    int64_t page = 0;
    if (max_bytes < 0 || get_int(s, "PRAGMA page_size", &page) || page <= 0)
        return fail(s->db, GAIT_EINVAL, msg, cap, "max size");
    /* SQLite's own default cap, 4294967294 pages */
    int64_t pages = max_bytes ? (max_bytes + page - 1) / page : 4294967294LL;
    char sql[64];
    snprintf(sql, sizeof sql, "PRAGMA max_page_count = %lld", (long long) pages);
    int64_t got = 0;
    if (get_int(s, sql, &got))
        return fail(s->db, GAIT_EIO, msg, cap, "max_page_count");
    return 0;
}

int64_t gd_store_bytes(gd_store *s)
{
    int64_t n = 0, page = 0;
    if (get_int(s, "PRAGMA page_count", &n) || get_int(s, "PRAGMA page_size", &page))
        return -1;
    return n * page;
}

static int migrate(gd_store *s, int target, char *msg, size_t cap)
{
    int64_t v = 0;
    if (get_int(s, "PRAGMA user_version", &v))
        return fail(s->db, GAIT_EIO, msg, cap, "user_version");
    if (v > GD_STORE_SCHEMA_VERSION || v < 0) {
        snprintf(msg, cap, "schema version %" PRId64 " is newer than this gaitd's (%d)", v,
                 GD_STORE_SCHEMA_VERSION);
        return GAIT_EUNSUPPORTED;
    }
    while (v < target) {
        char m[256];
        char sql[64];
        int e;
        if ((e = exec(s, "BEGIN IMMEDIATE", m, sizeof m)) || (e = exec(s, migrations[v], m, sizeof m))) {
            snprintf(msg, cap, "migration %" PRId64 " -> %" PRId64 ": %s", v, v + 1, m);
            sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
            return e;
        }
        snprintf(sql, sizeof sql, "PRAGMA user_version = %d", (int) v + 1);
        if ((e = exec(s, sql, m, sizeof m)) || (e = exec(s, "COMMIT", m, sizeof m))) {
            snprintf(msg, cap, "migration %" PRId64 " -> %" PRId64 ": %s", v, v + 1, m);
            sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
            return e;
        }
        v++;
    }
    s->version = (int) v;
    return 0;
}

int gd_store_open_version(gd_store **out, const char *path, int version, char *msg, size_t cap)
{
    *out = NULL;
    if (version < 1 || version > GD_STORE_SCHEMA_VERSION) {
        snprintf(msg, cap, "schema version %d is not supported", version);
        return GAIT_EINVAL;
    }
    gd_store *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(msg, cap, "out of memory");
        return GAIT_ENOMEM;
    }
    int orc = sqlite3_open_v2(path, &s->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, NULL);
    if (orc != SQLITE_OK) {
        /* without memory for its handle SQLite has no db to ask */
        int rc = fail(s->db, GAIT_EIO, msg, cap, path);
        if (orc == SQLITE_NOMEM)
            rc = GAIT_ENOMEM;
        sqlite3_close(s->db);
        free(s);
        return rc;
    }
    sqlite3_busy_timeout(s->db, 2000);
    sqlite3_extended_result_codes(s->db, 1);
    char m[512];
    int rc = 0;
    sqlite3_stmt *st;
    /* WAL: readers never block the writer; FULL: a COMMIT is on disk when it returns. */
    if (sqlite3_prepare_v2(s->db, "PRAGMA journal_mode=WAL", -1, &st, NULL) == SQLITE_OK) {
        if (sqlite3_step(st) != SQLITE_ROW ||
            strcmp((const char *) sqlite3_column_text(st, 0), "wal")) {
            snprintf(m, sizeof m, "journal_mode=WAL refused: %s", sqlite3_errmsg(s->db));
            rc = sql_code(s->db);
        }
        sqlite3_finalize(st);
    } else {
        snprintf(m, sizeof m, "%s", sqlite3_errmsg(s->db));
        rc = sql_code(s->db);
    }
    if (!rc)
        rc = exec(s, "PRAGMA synchronous=FULL; PRAGMA secure_delete=ON; PRAGMA foreign_keys=ON;"
                     "PRAGMA journal_size_limit=0;",
                  m, sizeof m);
    if (rc) {
        snprintf(msg, cap, "%s: %s", path, m);
        sqlite3_close(s->db);
        free(s);
        return rc;
    }
    rc = gd_store_integrity(s, m, sizeof m);
    if (!rc)
        rc = migrate(s, version, m, sizeof m);
    if (rc) {
        snprintf(msg, cap, "%s: %s", path, m);
        sqlite3_close(s->db);
        free(s);
        return rc;
    }
    *out = s;
    return 0;
}

int gd_store_open(gd_store **out, const char *path, char *msg, size_t cap)
{
    return gd_store_open_version(out, path, GD_STORE_SCHEMA_VERSION, msg, cap);
}

void gd_store_close(gd_store *s)
{
    if (!s)
        return;
    gd_store_checkpoint(s, NULL, 0);
    sqlite3_close(s->db);
    free(s);
}

/* Every statement is prepared, bound, stepped and finalized within one
 * function while the values bound are alive: text and blobs are bound
 * SQLITE_STATIC, without SQLite's copy, so that a binding cannot fail for
 * want of memory (a failed SQLITE_TRANSIENT copy leaves the parameter NULL:
 * a lookup that finds nothing, a row stored without its value). */
static int prep(gd_store *s, sqlite3_stmt **st, const char *sql, char *msg, size_t cap)
{
    if (sqlite3_prepare_v2(s->db, sql, -1, st, NULL) != SQLITE_OK)
        return fail(s->db, GAIT_EIO, msg, cap, "prepare");
    return 0;
}

static int step_done(gd_store *s, sqlite3_stmt *st, char *msg, size_t cap, const char *what)
{
    int r = sqlite3_step(st);
    sqlite3_finalize(st);
    if (r != SQLITE_DONE)
        return fail(s->db, GAIT_EIO, msg, cap, what);
    return 0;
}

static int audit_insert(gd_store *s, const char *op, const char *subject_id,
                        const char *client_id, uint64_t request_id, const char *detail,
                        int64_t now_ns, char *msg, size_t cap)
{
    sqlite3_stmt *st;
    if (prep(s, &st, "INSERT INTO audit(time_ns, op, subject_id, client_id, request_id, detail) "
                     "VALUES(?, ?, ?, ?, ?, ?)", msg, cap))
        return sql_code(s->db);
    sqlite3_bind_int64(st, 1, now_ns);
    sqlite3_bind_text(st, 2, op, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 3, subject_id ? subject_id : "", -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 4, client_id ? client_id : "", -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 5, (int64_t) request_id);
    sqlite3_bind_text(st, 6, detail ? detail : "", -1, SQLITE_STATIC);
    return step_done(s, st, msg, cap, "audit");
}

int gd_store_audit(gd_store *s, const char *op, const char *subject_id, const char *client_id,
                   uint64_t request_id, const char *detail, int64_t now_ns, char *msg,
                   size_t cap)
{
    return audit_insert(s, op, subject_id, client_id, request_id, detail, now_ns, msg, cap);
}

int gd_store_audit_many(gd_store *s, const char *op, const gd_store_audit_rec *r, size_t n,
                        char *msg, size_t cap)
{
    if (!n)
        return 0;
    char m[512];
    int rc;
    if ((rc = exec(s, "BEGIN IMMEDIATE", m, sizeof m)) != 0) {
        snprintf(msg, cap, "audit: %s", m);
        return rc;
    }
    /* the per-record insert of gd_store_audit; the COMMIT is the cost */
    for (size_t i = 0; !rc && i < n; i++)
        rc = audit_insert(s, op, r[i].subject_id, "", 0, r[i].detail, r[i].at_ns, msg, cap);
    if (!rc && (rc = exec(s, "COMMIT", m, sizeof m)) != 0)
        snprintf(msg, cap, "audit: COMMIT: %s", m);
    if (rc)
        sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
    return rc;
}

int gd_store_audit_prune(gd_store *s, int64_t before_ns, uint32_t max_rows, uint32_t *n_deleted,
                         char *msg, size_t cap)
{
    sqlite3_stmt *st;
    int rc = prep(s, &st, "DELETE FROM audit WHERE id IN (SELECT id FROM audit WHERE time_ns < ?1 "
                          "ORDER BY time_ns LIMIT ?2)", msg, cap);
    if (rc)
        return rc;
    sqlite3_bind_int64(st, 1, before_ns);
    sqlite3_bind_int64(st, 2, max_rows);
    rc = step_done(s, st, msg, cap, "audit retention");
    if (!rc && n_deleted)
        *n_deleted = (uint32_t) sqlite3_changes(s->db);
    return rc;
}

static int subject_rowid(gd_store *s, const char *subject_id, int64_t *rowid, char *msg,
                         size_t cap)
{
    sqlite3_stmt *st;
    if (prep(s, &st, "SELECT id FROM subjects WHERE subject_id = ?", msg, cap))
        return sql_code(s->db);
    sqlite3_bind_text(st, 1, subject_id, -1, SQLITE_STATIC);
    int r = sqlite3_step(st);
    int rc;
    if (r == SQLITE_ROW) {
        *rowid = sqlite3_column_int64(st, 0);
        rc = 0;
    } else if (r == SQLITE_DONE) {
        rc = GAIT_ENOTFOUND;
    } else {
        rc = fail(s->db, GAIT_EIO, msg, cap, "subject");
    }
    sqlite3_finalize(st);
    return rc;
}

static int count_templates(gd_store *s, int64_t subject, uint32_t *n, char *msg, size_t cap)
{
    sqlite3_stmt *st;
    if (prep(s, &st, "SELECT count(*) FROM templates WHERE subject = ?", msg, cap))
        return sql_code(s->db);
    sqlite3_bind_int64(st, 1, subject);
    int rc = GAIT_EIO;
    if (sqlite3_step(st) == SQLITE_ROW) {
        *n = (uint32_t) sqlite3_column_int64(st, 0);
        rc = 0;
    }
    sqlite3_finalize(st);
    if (rc)
        rc = fail(s->db, rc, msg, cap, "count");
    return rc;
}

int gd_store_enroll(gd_store *s, const gd_enroll_in *in, const gd_template_in *t, size_t n,
                    int64_t now_ns, uint32_t *n_stored, char *msg, size_t cap)
{
    if (!in || !in->subject_id || !in->subject_id[0] || (n && !t)) {
        snprintf(msg, cap, "enroll: invalid arguments");
        return GAIT_EINVAL;
    }
    for (size_t i = 0; i < n; i++)
        if (!t[i].data || !t[i].len || t[i].len > GD_STORE_MAX_BLOB) {
            snprintf(msg, cap, "enroll: template %zu has an invalid size %zu", i, t[i].len);
            return GAIT_EINVAL;
        }
    char m[512];
    int rc;
    if ((rc = exec(s, "BEGIN IMMEDIATE", m, sizeof m)) != 0) {
        snprintf(msg, cap, "enroll: %s", m);
        return rc;
    }
    int64_t subj = 0;
    int dropped = 0;
    sqlite3_stmt *st;
    rc = subject_rowid(s, in->subject_id, &subj, msg, cap);
    if (rc == GAIT_ENOTFOUND && in->max_subjects) {
        /* the cap on the gallery's subjects, in the transaction that would
         * add one (a scan of the subjects' index, for new subjects only) */
        int64_t have = 0;
        if ((rc = get_int(s, "SELECT count(*) FROM subjects", &have)) != 0)
            snprintf(msg, cap, "enroll: count subjects: %s", sqlite3_errmsg(s->db));
        else if (have >= (int64_t) in->max_subjects) {
            snprintf(msg, cap, "the gallery holds %lld subjects, max_subjects is %u: a new "
                               "subject is refused", (long long) have, in->max_subjects);
            rc = GAIT_ERANGE;
        } else {
            rc = GAIT_ENOTFOUND;
        }
    }
    if (rc == GAIT_ENOTFOUND) {
        rc = prep(s, &st, "INSERT INTO subjects(subject_id, display_name, height_m, body_mass_kg, "
                          "enrolled_ns, updated_ns) VALUES(?, ?, ?, ?, ?, ?)", msg, cap);
        if (!rc) {
            sqlite3_bind_text(st, 1, in->subject_id, -1, SQLITE_STATIC);
            sqlite3_bind_text(st, 2, in->display_name ? in->display_name : "", -1,
                              SQLITE_STATIC);
            sqlite3_bind_double(st, 3, in->height_m > 0 ? in->height_m : 0);
            sqlite3_bind_double(st, 4, in->body_mass_kg > 0 ? in->body_mass_kg : 0);
            sqlite3_bind_int64(st, 5, now_ns);
            sqlite3_bind_int64(st, 6, now_ns);
            rc = step_done(s, st, msg, cap, "insert subject");
            subj = sqlite3_last_insert_rowid(s->db);
        }
    } else if (!rc) {
        rc = prep(s, &st, "UPDATE subjects SET updated_ns = ?,"
                          " display_name = CASE WHEN ? <> '' THEN ? ELSE display_name END,"
                          " height_m = CASE WHEN ? > 0 THEN ? ELSE height_m END,"
                          " body_mass_kg = CASE WHEN ? > 0 THEN ? ELSE body_mass_kg END"
                          " WHERE id = ?", msg, cap);
        if (!rc) {
            const char *dn = in->display_name ? in->display_name : "";
            sqlite3_bind_int64(st, 1, now_ns);
            sqlite3_bind_text(st, 2, dn, -1, SQLITE_STATIC);
            sqlite3_bind_text(st, 3, dn, -1, SQLITE_STATIC);
            sqlite3_bind_double(st, 4, in->height_m);
            sqlite3_bind_double(st, 5, in->height_m);
            sqlite3_bind_double(st, 6, in->body_mass_kg);
            sqlite3_bind_double(st, 7, in->body_mass_kg);
            sqlite3_bind_int64(st, 8, subj);
            rc = step_done(s, st, msg, cap, "update subject");
        }
        if (!rc && in->replace) {
            rc = prep(s, &st, "DELETE FROM templates WHERE subject = ?", msg, cap);
            if (!rc) {
                sqlite3_bind_int64(st, 1, subj);
                rc = step_done(s, st, msg, cap, "replace templates");
                dropped = sqlite3_changes(s->db) > 0;
            }
        }
    }
    /* one baseline per subject: the latest enrolled as such (a new
     * baseline after a treatment demotes the old one, which still serves
     * identification) */
    if (!rc && in->baseline && n) {
        rc = prep(s, &st, "UPDATE templates SET baseline = 0 WHERE subject = ? AND baseline <> 0",
                  msg, cap);
        if (!rc) {
            sqlite3_bind_int64(st, 1, subj);
            rc = step_done(s, st, msg, cap, "demote baseline");
        }
    }
    for (size_t i = 0; !rc && i < n; i++) {
        rc = prep(s, &st, "INSERT INTO templates(subject, created_ns, sig_version, n_strides, "
                          "quality, source, data, side, baseline) VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?)",
                  msg, cap);
        if (rc)
            break;
        sqlite3_bind_int64(st, 1, subj);
        sqlite3_bind_int64(st, 2, now_ns);
        sqlite3_bind_int64(st, 3, t[i].sig_version);
        sqlite3_bind_int64(st, 4, t[i].n_strides);
        sqlite3_bind_double(st, 5, t[i].quality);
        sqlite3_bind_text(st, 6, in->source ? in->source : "", -1, SQLITE_STATIC);
        sqlite3_bind_blob(st, 7, t[i].data, (int) t[i].len, SQLITE_STATIC);
        sqlite3_bind_int(st, 8, t[i].side == 0 || t[i].side == 1 ? t[i].side : -1);
        sqlite3_bind_int(st, 9, in->baseline != 0);
        rc = step_done(s, st, msg, cap, "insert template");
    }
    /* the cap drops the oldest templates that are not the baseline first:
     * a clinic's baseline session outlives the follow-ups enrolled later */
    if (!rc && in->max_templates) {
        rc = prep(s, &st, "DELETE FROM templates WHERE subject = ?1 AND id NOT IN "
                          "(SELECT id FROM templates WHERE subject = ?1 "
                          "ORDER BY baseline DESC, id DESC LIMIT ?2)",
                  msg, cap);
        if (!rc) {
            sqlite3_bind_int64(st, 1, subj);
            sqlite3_bind_int64(st, 2, in->max_templates);
            rc = step_done(s, st, msg, cap, "cap templates");
            if (sqlite3_changes(s->db) > 0)
                dropped = 1;
        }
    }
    if (!rc) {
        rc = prep(s, &st, "INSERT INTO enrollments(subject, time_ns, source, n_templates, "
                          "n_rejected, client_id, request_id) VALUES(?, ?, ?, ?, ?, ?, ?)", msg, cap);
        if (!rc) {
            sqlite3_bind_int64(st, 1, subj);
            sqlite3_bind_int64(st, 2, now_ns);
            sqlite3_bind_text(st, 3, in->source ? in->source : "", -1, SQLITE_STATIC);
            sqlite3_bind_int64(st, 4, (int64_t) n);
            sqlite3_bind_int64(st, 5, in->n_rejected);
            sqlite3_bind_text(st, 6, in->client_id ? in->client_id : "", -1, SQLITE_STATIC);
            sqlite3_bind_int64(st, 7, (int64_t) in->request_id);
            rc = step_done(s, st, msg, cap, "insert enrollment");
        }
    }
    uint32_t total = 0;
    if (!rc)
        rc = count_templates(s, subj, &total, msg, cap);
    if (!rc) {
        char detail[256];
        snprintf(detail, sizeof detail, "templates_added=%zu templates=%u rejected=%u source=%s%s%s",
                 n, total, in->n_rejected, in->source ? in->source : "",
                 in->replace ? " replace" : "", in->baseline ? " baseline" : "");
        rc = audit_insert(s, "enroll", in->subject_id, in->client_id, in->request_id, detail,
                          now_ns, msg, cap);
    }
    if (!rc && (rc = exec(s, "COMMIT", m, sizeof m)) != 0)
        snprintf(msg, cap, "enroll: COMMIT: %s", m);
    if (rc) {
        sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
        return rc;
    }
    if (n_stored)
        *n_stored = total;
    /* Templates replaced or dropped: erase their bytes from the WAL too. */
    if (dropped)
        gd_store_checkpoint(s, NULL, 0);
    return 0;
}

int gd_store_delete(gd_store *s, const char *subject_id, const char *client_id,
                    uint64_t request_id, const char *reason, int64_t now_ns, uint32_t *n_deleted,
                    int64_t *rowid_out, char *msg, size_t cap)
{
    char m[512];
    int rc;
    if ((rc = exec(s, "BEGIN IMMEDIATE", m, sizeof m)) != 0) {
        snprintf(msg, cap, "delete: %s", m);
        return rc;
    }
    int64_t subj = 0;
    uint32_t n = 0;
    rc = subject_rowid(s, subject_id, &subj, msg, cap);
    if (rc == GAIT_ENOTFOUND)
        snprintf(msg, cap, "no subject '%s'", subject_id);
    if (!rc)
        rc = count_templates(s, subj, &n, msg, cap);
    sqlite3_stmt *st;
    if (!rc && !(rc = prep(s, &st, "DELETE FROM subjects WHERE id = ?", msg, cap))) {
        sqlite3_bind_int64(st, 1, subj);
        rc = step_done(s, st, msg, cap, "delete subject");
    }
    /* The trained model holds statistics of every subject's templates: it
     * goes too (gaitd retrains and saves a new one). */
    if (!rc && (rc = exec(s, "DELETE FROM normalisation", m, sizeof m)) != 0)
        snprintf(msg, cap, "delete: normalisation: %s", m);
    if (!rc) {
        char detail[64 + 256]; /* the reason: GalleryDelete.reason, 255 at most */
        snprintf(detail, sizeof detail, "templates_deleted=%u%s%s", n,
                 reason && reason[0] ? " reason=" : "", reason ? reason : "");
        rc = audit_insert(s, "delete", subject_id, client_id, request_id, detail, now_ns, msg,
                          cap);
    }
    if (!rc && (rc = exec(s, "COMMIT", m, sizeof m)) != 0)
        snprintf(msg, cap, "delete: COMMIT: %s", m);
    if (rc) {
        sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
        return rc;
    }
    if (n_deleted)
        *n_deleted = n;
    if (rowid_out)
        *rowid_out = subj;
    /* secure_delete zeroed the freed pages in their new versions; the
     * checkpoint writes them over the database file and truncates the WAL
     * that still held the old versions. The subject is gone at COMMIT:
     * a checkpoint that fails (a reader holding an old snapshot, an I/O
     * error) leaves the old pages in the WAL until the next one (the next
     * delete, replacement or close), and is said in msg, not returned. */
    if (msg && cap)
        msg[0] = '\0';
    char cm[512];
    if (gd_store_checkpoint(s, cm, sizeof cm))
        snprintf(msg, cap, "deleted; the checkpoint that erases its pages from the WAL "
                           "failed (retried at the next delete or close): %s", cm);
    return 0;
}

int gd_store_subject_rowid(gd_store *s, const char *subject_id, int64_t *rowid, char *msg,
                           size_t cap)
{
    return subject_rowid(s, subject_id, rowid, msg, cap);
}

int gd_store_count(gd_store *s, uint32_t *subjects, uint32_t *templates, char *msg, size_t cap)
{
    int64_t a = 0, b = 0;
    if (get_int(s, "SELECT count(*) FROM subjects", &a) ||
        get_int(s, "SELECT count(*) FROM templates", &b))
        return fail(s->db, GAIT_EIO, msg, cap, "count");
    if (subjects)
        *subjects = (uint32_t) a;
    if (templates)
        *templates = (uint32_t) b;
    return 0;
}

static void copy_text(char *dst, size_t cap, const unsigned char *src)
{
    snprintf(dst, cap, "%s", src ? (const char *) src : "");
}

#define SUBJECT_COLS                                                                       \
    "s.id, s.subject_id, s.display_name, s.height_m, s.body_mass_kg, s.enrolled_ns, "      \
    "s.updated_ns, (SELECT count(*) FROM templates t WHERE t.subject = s.id)"

static void read_subject(sqlite3_stmt *st, gd_subject_info *si)
{
    memset(si, 0, sizeof *si);
    si->rowid = sqlite3_column_int64(st, 0);
    copy_text(si->subject_id, sizeof si->subject_id, sqlite3_column_text(st, 1));
    copy_text(si->display_name, sizeof si->display_name, sqlite3_column_text(st, 2));
    si->height_m = sqlite3_column_double(st, 3);
    si->body_mass_kg = sqlite3_column_double(st, 4);
    si->enrolled_ns = sqlite3_column_int64(st, 5);
    si->updated_ns = sqlite3_column_int64(st, 6);
    si->n_templates = (uint32_t) sqlite3_column_int64(st, 7);
}

int gd_store_list(gd_store *s, uint32_t offset, uint32_t limit,
                  int (*fn)(const gd_subject_info *, void *), void *arg, char *msg, size_t cap)
{
    sqlite3_stmt *st;
    if (prep(s, &st, "SELECT " SUBJECT_COLS " FROM subjects s ORDER BY s.subject_id LIMIT ? OFFSET ?",
             msg, cap))
        return sql_code(s->db);
    sqlite3_bind_int64(st, 1, limit);
    sqlite3_bind_int64(st, 2, offset);
    int r, rc = 0;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        gd_subject_info si;
        read_subject(st, &si);
        if ((rc = fn(&si, arg)) != 0)
            break;
    }
    if (!rc && r != SQLITE_DONE)
        rc = fail(s->db, GAIT_EIO, msg, cap, "list");
    sqlite3_finalize(st);
    return rc;
}

static void read_template(sqlite3_stmt *st, gd_template_info *ti)
{
    memset(ti, 0, sizeof *ti);
    ti->template_id = sqlite3_column_int64(st, 0);
    ti->subject_rowid = sqlite3_column_int64(st, 1);
    ti->created_ns = sqlite3_column_int64(st, 2);
    ti->sig_version = (uint32_t) sqlite3_column_int64(st, 3);
    ti->n_strides = (uint32_t) sqlite3_column_int64(st, 4);
    ti->quality = sqlite3_column_double(st, 5);
    copy_text(ti->source, sizeof ti->source, sqlite3_column_text(st, 6));
    int side = sqlite3_column_int(st, 7);
    ti->side = side == 0 || side == 1 ? side : -1;
    ti->baseline = sqlite3_column_int(st, 8) != 0;
}

int gd_store_show(gd_store *s, const char *subject_id, gd_subject_info *out,
                  int (*fn)(const gd_template_info *, void *), void *arg, char *msg, size_t cap)
{
    sqlite3_stmt *st;
    if (prep(s, &st, "SELECT " SUBJECT_COLS " FROM subjects s WHERE s.subject_id = ?", msg, cap))
        return sql_code(s->db);
    sqlite3_bind_text(st, 1, subject_id, -1, SQLITE_STATIC);
    int r = sqlite3_step(st);
    if (r != SQLITE_ROW) {
        sqlite3_finalize(st);
        if (r == SQLITE_DONE) {
            snprintf(msg, cap, "no subject '%s'", subject_id);
            return GAIT_ENOTFOUND;
        }
        return fail(s->db, GAIT_EIO, msg, cap, "show");
    }
    read_subject(st, out);
    sqlite3_finalize(st);
    if (!fn)
        return 0;
    if (prep(s, &st, "SELECT id, subject, created_ns, sig_version, n_strides, quality, source, "
                     "side, baseline FROM templates WHERE subject = ? ORDER BY id", msg, cap))
        return sql_code(s->db);
    sqlite3_bind_int64(st, 1, out->rowid);
    int rc = 0;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        gd_template_info ti;
        read_template(st, &ti);
        if ((rc = fn(&ti, arg)) != 0)
            break;
    }
    if (!rc && r != SQLITE_DONE)
        rc = fail(s->db, GAIT_EIO, msg, cap, "show templates");
    sqlite3_finalize(st);
    return rc;
}

static int each_template(gd_store *s, const char *subject_id,
                         int (*fn)(const gd_template_info *, const char *subject_id,
                                   const void *data, size_t len, void *),
                         void *arg, char *msg, size_t cap)
{
    sqlite3_stmt *st;
    if (prep(s, &st, subject_id
                         ? "SELECT t.id, t.subject, t.created_ns, t.sig_version, t.n_strides, "
                           "t.quality, t.source, t.side, t.baseline, s.subject_id, t.data FROM templates t "
                           "JOIN subjects s ON s.id = t.subject WHERE s.subject_id = ? "
                           "ORDER BY t.id"
                         : "SELECT t.id, t.subject, t.created_ns, t.sig_version, t.n_strides, "
                           "t.quality, t.source, t.side, t.baseline, s.subject_id, t.data FROM templates t "
                           "JOIN subjects s ON s.id = t.subject ORDER BY t.id",
             msg, cap))
        return sql_code(s->db);
    if (subject_id)
        sqlite3_bind_text(st, 1, subject_id, -1, SQLITE_STATIC);
    int r, rc = 0, any = 0;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        gd_template_info ti;
        read_template(st, &ti);
        const char *sid = (const char *) sqlite3_column_text(st, 9);
        const void *data = sqlite3_column_blob(st, 10);
        size_t len = (size_t) sqlite3_column_bytes(st, 10);
        any = 1;
        if ((!sid || (!data && len)) && (sqlite3_errcode(s->db) & 0xff) == SQLITE_NOMEM) {
            rc = fail(s->db, GAIT_EIO, msg, cap, "templates"); /* a column not fetched */
            break;
        }
        if ((rc = fn(&ti, sid ? sid : "", data, len, arg)) != 0) {
            snprintf(msg, cap, "template %" PRId64 " of '%s': %s", ti.template_id, sid ? sid : "",
                     gait_strerror(rc));
            break;
        }
    }
    if (!rc && r != SQLITE_DONE)
        rc = fail(s->db, GAIT_EIO, msg, cap, "templates");
    sqlite3_finalize(st);
    if (!rc && subject_id && !any) {
        int64_t rowid;
        rc = gd_store_subject_rowid(s, subject_id, &rowid, msg, cap);
    }
    return rc;
}

int gd_store_each_template(gd_store *s,
                           int (*fn)(const gd_template_info *, const char *subject_id,
                                     const void *data, size_t len, void *),
                           void *arg, char *msg, size_t cap)
{
    return each_template(s, NULL, fn, arg, msg, cap);
}

int gd_store_each_template_of(gd_store *s, const char *subject_id,
                              int (*fn)(const gd_template_info *, const char *subject_id,
                                        const void *data, size_t len, void *),
                              void *arg, char *msg, size_t cap)
{
    return each_template(s, subject_id, fn, arg, msg, cap);
}

int gd_store_save_model(gd_store *s, const void *data, size_t len, uint32_t n_subjects,
                        uint32_t n_templates, int64_t now_ns, char *msg, size_t cap)
{
    if (!data || !len || len > GD_STORE_MAX_BLOB * 4u) {
        snprintf(msg, cap, "model: invalid size %zu", len);
        return GAIT_EINVAL;
    }
    sqlite3_stmt *st;
    if (prep(s, &st, "INSERT OR REPLACE INTO normalisation(id, trained_ns, n_subjects, "
                     "n_templates, data) VALUES(1, ?, ?, ?, ?)", msg, cap))
        return sql_code(s->db);
    sqlite3_bind_int64(st, 1, now_ns);
    sqlite3_bind_int64(st, 2, n_subjects);
    sqlite3_bind_int64(st, 3, n_templates);
    sqlite3_bind_blob(st, 4, data, (int) len, SQLITE_STATIC);
    return step_done(s, st, msg, cap, "save model");
}

int gd_store_load_model(gd_store *s, void **data, size_t *len, char *msg, size_t cap)
{
    sqlite3_stmt *st;
    *data = NULL;
    *len = 0;
    if (prep(s, &st, "SELECT data FROM normalisation WHERE id = 1", msg, cap))
        return sql_code(s->db);
    int r = sqlite3_step(st), rc;
    if (r == SQLITE_ROW) {
        size_t n = (size_t) sqlite3_column_bytes(st, 0);
        const void *p = sqlite3_column_blob(st, 0);
        void *buf = n ? malloc(n) : NULL;
        if (!buf) {
            rc = GAIT_ENOMEM;
            snprintf(msg, cap, "model: out of memory");
        } else {
            memcpy(buf, p, n);
            *data = buf;
            *len = n;
            rc = 0;
        }
    } else if (r == SQLITE_DONE) {
        rc = GAIT_ENOTFOUND;
        snprintf(msg, cap, "no trained model");
    } else {
        rc = fail(s->db, GAIT_EIO, msg, cap, "load model");
    }
    sqlite3_finalize(st);
    return rc;
}

int gd_store_model_counts(gd_store *s, uint32_t *n_subjects, uint32_t *n_templates, char *msg,
                          size_t cap)
{
    sqlite3_stmt *st;
    if (prep(s, &st, "SELECT n_subjects, n_templates FROM normalisation WHERE id = 1", msg, cap))
        return sql_code(s->db);
    int r = sqlite3_step(st), rc = 0;
    if (r == SQLITE_ROW) {
        *n_subjects = (uint32_t) sqlite3_column_int64(st, 0);
        *n_templates = (uint32_t) sqlite3_column_int64(st, 1);
    } else if (r == SQLITE_DONE) {
        rc = GAIT_ENOTFOUND;
        snprintf(msg, cap, "no trained model");
    } else {
        rc = fail(s->db, GAIT_EIO, msg, cap, "model counts");
    }
    sqlite3_finalize(st);
    return rc;
}

int gd_store_clear_model(gd_store *s, char *msg, size_t cap)
{
    return exec(s, "DELETE FROM normalisation", msg, cap);
}

int gd_store_each_audit(gd_store *s, int (*fn)(const char *op, const char *subject,
                                                const char *detail, void *),
                        void *arg, char *msg, size_t cap)
{
    sqlite3_stmt *st;
    if (prep(s, &st, "SELECT op, subject_id, detail FROM audit ORDER BY id", msg, cap))
        return sql_code(s->db);
    int r, rc = 0;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        if ((rc = fn((const char *) sqlite3_column_text(st, 0),
                     (const char *) sqlite3_column_text(st, 1),
                     (const char *) sqlite3_column_text(st, 2), arg)) != 0)
            break;
    }
    if (!rc && r != SQLITE_DONE)
        rc = fail(s->db, GAIT_EIO, msg, cap, "audit");
    sqlite3_finalize(st);
    return rc;
}
