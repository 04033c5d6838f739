/* gaitd gallery store: one SQLite file (WAL, synchronous=FULL,
 * secure_delete=ON, foreign keys) under the state directory.
 *
 * Tables: subjects; templates (several per subject, BLOBs); enrollments
 * (metadata of each enrollment; a template may be marked as the subject's
 * own baseline, which max_templates drops last); normalisation (the trained identification
 * model with its normalisation statistics, a BLOB); audit (enroll, delete,
 * identify: ids and counts, never template bytes). The schema version is
 * PRAGMA user_version, upgraded by migrations at open, each in its own
 * transaction. integrity_check runs at open; a checkpoint (TRUNCATE) at
 * close and after every delete, so a deleted subject's bytes are gone from
 * both the database and the WAL file.
 *
 * A gd_store is used by one thread at a time (gaitd serialises access with
 * its own mutex). Functions return 0 or a negative GAIT_E* code and fill msg.
 */
#ifndef GAITD_STORE_H
#define GAITD_STORE_H

#include <stddef.h>
#include <stdint.h>

#define GD_STORE_SCHEMA_VERSION 4
#define GD_STORE_MAX_BLOB (4u << 20)

typedef struct gd_store gd_store;

/* Open (creating when absent) and migrate to GD_STORE_SCHEMA_VERSION, or to
 * `version` with gd_store_open_version (tests of migrations). A file of a
 * newer schema is GAIT_EUNSUPPORTED; a failed integrity_check GAIT_EFORMAT. */
int gd_store_open(gd_store **out, const char *path, char *msg, size_t cap);
int gd_store_open_version(gd_store **out, const char *path, int version, char *msg, size_t cap);
/* Checkpoint (TRUNCATE) and close. */
void gd_store_close(gd_store *s);

int gd_store_schema_version(gd_store *s);
/* PRAGMA integrity_check: 0 when "ok". */
int gd_store_integrity(gd_store *s, char *msg, size_t cap);
/* PRAGMA wal_checkpoint(TRUNCATE). */
int gd_store_checkpoint(gd_store *s, char *msg, size_t cap);
/* Online backup (SQLite's backup API: a consistent copy while gaitd
 * writes, page by page): the store at src_path copied to dst_path, which
 * must not exist (written as dst_path.tmp, checked with integrity_check,
 * synced, then renamed). *subjects, *templates (optional) of the copy. */
int gd_store_backup(const char *src_path, const char *dst_path, uint32_t *subjects,
                    uint32_t *templates, char *msg, size_t cap);
/* Restore: the store at dst_path replaced by the backup at src_path, after
 * the backup passed integrity_check and has a schema this gaitd reads
 * (older ones are migrated at the next start). gaitd must not be running
 * on dst_path (the caller holds the state directory's lock). */
int gd_store_restore(const char *src_path, const char *dst_path, uint32_t *subjects,
                     uint32_t *templates, char *msg, size_t cap);

/* Cap the database file at max_bytes (PRAGMA max_page_count; 0: no cap
 * but the disk). A write that would grow it further fails with
 * GAIT_ENOSPC, as on a full disk, and changes nothing; deletes still work
 * and make room. A file already larger stays as it is (full). */
int gd_store_set_max_bytes(gd_store *s, int64_t max_bytes, char *msg, size_t cap);
/* Size of the database file in use (pages x page size), bytes. */
int64_t gd_store_bytes(gd_store *s);

typedef struct gd_template_in {
    const void *data;       /* template bytes (BLOB) */
    size_t len;
    uint32_t sig_version;
    uint32_t n_strides;
    double quality;
    int side;               /* of the stride: 0 left, 1 right, -1 unknown */
} gd_template_in;

typedef struct gd_enroll_in {
    const char *subject_id;
    const char *display_name;   /* may be NULL */
    double height_m, body_mass_kg; /* 0: unknown (kept when already known) */
    const char *source;         /* stream id, or "request" */
    const char *client_id;
    uint64_t request_id;
    uint32_t n_rejected;        /* strides refused */
    int replace;                /* drop the subject's existing templates first */
    uint32_t max_templates;     /* keep at most this many (oldest dropped); 0 = no cap */
    int baseline;               /* these templates become the subject's own baseline (the
                                 * deviation reference): the previous baseline's templates
                                 * are kept as ordinary ones */
    uint32_t max_subjects;      /* a new subject is refused (GAIT_ERANGE, nothing stored) while
                                 * the gallery holds this many; 0 = no cap */
} gd_enroll_in;

/* Add templates to a subject (created when new) and log the enrollment and
 * an audit record, in one transaction; returns 0 only after COMMIT.
 * *n_stored: templates of the subject after the enrollment. GAIT_ERANGE:
 * a new subject beyond in->max_subjects (nothing stored). */
int gd_store_enroll(gd_store *s, const gd_enroll_in *in, const gd_template_in *t, size_t n,
                    int64_t now_ns, uint32_t *n_stored, char *msg, size_t cap);

/* Delete a subject with all its templates and enrollments, log it (the
 * audit record keeps reason, NULL or "" for none), then checkpoint
 * (TRUNCATE). GAIT_ENOTFOUND when absent. 0 once committed: msg is then
 * empty, or says that the checkpoint failed (a warning: the subject is
 * gone, its old pages stay in the WAL until the next checkpoint). *n_deleted (optional): its
 * templates; *rowid_out (optional): the row id it had (the label of
 * its templates in the engine). */
int gd_store_delete(gd_store *s, const char *subject_id, const char *client_id,
                    uint64_t request_id, const char *reason, int64_t now_ns, uint32_t *n_deleted,
                    int64_t *rowid_out, char *msg, size_t cap);

typedef struct gd_subject_info {
    int64_t rowid;
    char subject_id[64];
    char display_name[128];
    uint32_t n_templates;
    int64_t enrolled_ns, updated_ns;
    double height_m, body_mass_kg;
} gd_subject_info;

typedef struct gd_template_info {
    int64_t template_id;
    int64_t subject_rowid;
    int64_t created_ns;
    uint32_t sig_version, n_strides;
    double quality;
    char source[64];
    int side;               /* of the stride: 0 left, 1 right, -1 unknown (schema < 3) */
    int baseline;           /* enrolled as the own baseline (0 from schema < 4) */
} gd_template_info;

/* Row id of a subject (the label of its templates); GAIT_ENOTFOUND. */
int gd_store_subject_rowid(gd_store *s, const char *subject_id, int64_t *rowid, char *msg,
                           size_t cap);

int gd_store_count(gd_store *s, uint32_t *subjects, uint32_t *templates, char *msg, size_t cap);
/* Subjects ordered by subject_id, offset/limit; fn called per subject. */
int gd_store_list(gd_store *s, uint32_t offset, uint32_t limit,
                  int (*fn)(const gd_subject_info *, void *), void *arg, char *msg, size_t cap);
/* One subject and (fn, may be NULL) its templates' metadata. GAIT_ENOTFOUND. */
int gd_store_show(gd_store *s, const char *subject_id, gd_subject_info *out,
                  int (*fn)(const gd_template_info *, void *), void *arg, char *msg, size_t cap);
/* Every template with its bytes (loading the gallery at start and after a
 * change): fn(info, subject_id, data, len, arg). */
int gd_store_each_template(gd_store *s,
                           int (*fn)(const gd_template_info *, const char *subject_id,
                                     const void *data, size_t len, void *),
                           void *arg, char *msg, size_t cap);
/* The same for the templates of one subject (by its index): GAIT_ENOTFOUND
 * when there is no such subject. */
int gd_store_each_template_of(gd_store *s, const char *subject_id,
                              int (*fn)(const gd_template_info *, const char *subject_id,
                                        const void *data, size_t len, void *),
                              void *arg, char *msg, size_t cap);

/* The trained identification model (normalisation statistics) as one BLOB. */
int gd_store_save_model(gd_store *s, const void *data, size_t len, uint32_t n_subjects,
                        uint32_t n_templates, int64_t now_ns, char *msg, size_t cap);
/* *data malloc'ed (caller frees); GAIT_ENOTFOUND when none. */
int gd_store_load_model(gd_store *s, void **data, size_t *len, char *msg, size_t cap);
int gd_store_clear_model(gd_store *s, char *msg, size_t cap);
/* Subjects and templates the saved model was trained on; GAIT_ENOTFOUND. */
int gd_store_model_counts(gd_store *s, uint32_t *n_subjects, uint32_t *n_templates, char *msg,
                          size_t cap);

/* Audit record of an operation ("identify", ...); never template bytes. */
int gd_store_audit(gd_store *s, const char *op, const char *subject_id, const char *client_id,
                   uint64_t request_id, const char *detail, int64_t now_ns, char *msg,
                   size_t cap);
/* Audit records of one operation in one transaction (one fsync for the
 * lot: the identify records a busy daemon queues, about a thousand a
 * second at 1000 streams, each its own COMMIT were as many fsyncs). All
 * or none: on failure nothing of the batch is stored. */
typedef struct gd_store_audit_rec {
    char subject_id[64];
    char detail[160];
    int64_t at_ns;
} gd_store_audit_rec;
int gd_store_audit_many(gd_store *s, const char *op, const gd_store_audit_rec *r, size_t n,
                        char *msg, size_t cap);
/* Retention: delete the audit records written before before_ns (wall
 * clock), the oldest first, at most max_rows in this call (a bounded
 * transaction: the caller comes back for the rest); *n_deleted. Works on a
 * full store and makes room. */
int gd_store_audit_prune(gd_store *s, int64_t before_ns, uint32_t max_rows, uint32_t *n_deleted,
                         char *msg, size_t cap);
/* Audit records (oldest first) for tests and `gait show`: fn(op, subject, detail). */
int gd_store_each_audit(gd_store *s, int (*fn)(const char *op, const char *subject,
                                                const char *detail, void *),
                        void *arg, char *msg, size_t cap);

#endif
