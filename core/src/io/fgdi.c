/* FGDI stride tables (gait/fgdi.h). */
#include "gait/fgdi.h"

#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "io/ioutil.h"

struct gait_fgdi {
    gait_fgdi_stride *s;
    unsigned char *have; /* per stride: bit j when joint j's row was read */
    size_t n, cap;
    size_t *slot; /* open addressing: stride index + 1, 0 empty */
    size_t n_slot;
};

void gait_fgdi_free(gait_fgdi *t)
{
    if (!t)
        return;
    free(t->s);
    free(t->have);
    free(t->slot);
    free(t);
}

size_t gait_fgdi_n(const gait_fgdi *t) { return t ? t->n : 0; }

const gait_fgdi_stride *gait_fgdi_get(const gait_fgdi *t, size_t i)
{
    return t && i < t->n ? &t->s[i] : NULL;
}

/* ---- fields ----------------------------------------------------------- */

#define MAX_COLS 512

/* Split one line at commas; a field that begins (after blanks) with '"'
 * runs to the closing quote ("" inside stands for one quote and is kept as
 * two characters: no name or number here contains one). Fields are
 * trimmed, quotes removed. The number of fields, MAX_COLS + 1 when more,
 * 0 with *bad set for an unterminated quote. */
static size_t split_csv(const char *s, size_t n, const char **f, size_t *fn, int *bad)
{
    size_t k = 0, i = 0;
    *bad = 0;
    for (;;) {
        while (i < n && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r'))
            i++;
        size_t b = i, e;
        if (i < n && s[i] == '"') {
            b = ++i;
            for (;;) {
                while (i < n && s[i] != '"')
                    i++;
                if (i >= n) {
                    *bad = 1;
                    return 0;
                }
                if (i + 1 < n && s[i + 1] == '"') {
                    i += 2;
                    continue;
                }
                break;
            }
            e = i++;
            while (i < n && s[i] != ',')
                i++;
        } else {
            while (i < n && s[i] != ',')
                i++;
            e = i;
            while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r'))
                e--;
        }
        if (k >= MAX_COLS)
            return MAX_COLS + 1;
        f[k] = s + b;
        fn[k] = e - b;
        k++;
        if (i >= n)
            return k;
        i++; /* the comma */
    }
}

static int field_is(const char *f, size_t n, const char *name)
{
    return strlen(name) == n && strncasecmp(f, name, n) == 0;
}

/* The header: the first line that is not blank, after a UTF-8 byte order
 * mark (a CSV saved by a spreadsheet). 0 when there is none. */
static int header_line(gait_io_lines *c, const char **s, size_t *n)
{
    while (gait_io_next_line(c, s, n)) {
        if (c->line == 1 && *n >= 3 && !memcmp(*s, "\xEF\xBB\xBF", 3)) {
            *s += 3;
            *n -= 3;
        }
        if (!gait_io_blank(*s, *n))
            return 1;
    }
    return 0;
}

/* The whole field as an integer. */
static int field_int(const char *f, size_t n, int *v)
{
    double x;
    if (gait_io_field_number(f, n, &x) != 1 || !(fabs(x) < 2e9) || x != floor(x))
        return -1;
    *v = (int)x;
    return 0;
}

/* ---- strides by key --------------------------------------------------- */

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *c = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ c[i]) * 0x100000001b3ULL;
    return h;
}

static uint64_t key_hash(int subject, int side, const char *sess, const char *trial,
                         const char *sid)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    h = fnv(h, &subject, sizeof subject);
    h = fnv(h, &side, sizeof side);
    h = fnv(h, sess, strlen(sess) + 1);
    h = fnv(h, trial, strlen(trial) + 1);
    return fnv(h, sid, strlen(sid) + 1);
}

static int same_key(const gait_fgdi_stride *a, int subject, int side, const char *sess,
                    const char *trial, const char *sid)
{
    return a->subject == subject && a->side == side && !strcmp(a->session, sess) &&
           !strcmp(a->trial, trial) && !strcmp(a->stride_id, sid);
}

/* Room for one more stride and a table at most half full. */
static int reserve(gait_fgdi *t)
{
    if (t->n == t->cap) {
        size_t nc = t->cap ? 2 * t->cap : 256;
        gait_fgdi_stride *s = realloc(t->s, nc * sizeof *s);
        if (!s)
            return GAIT_ENOMEM;
        t->s = s;
        unsigned char *h = realloc(t->have, nc);
        if (!h)
            return GAIT_ENOMEM;
        t->have = h;
        t->cap = nc;
    }
    if (2 * (t->n + 1) > t->n_slot) {
        size_t ns = t->n_slot ? 2 * t->n_slot : 1024;
        size_t *sl = calloc(ns, sizeof *sl);
        if (!sl)
            return GAIT_ENOMEM;
        for (size_t i = 0; i < t->n; i++) {
            const gait_fgdi_stride *a = &t->s[i];
            size_t h = (size_t)key_hash(a->subject, a->side, a->session, a->trial, a->stride_id) &
                       (ns - 1);
            while (sl[h])
                h = (h + 1) & (ns - 1);
            sl[h] = i + 1;
        }
        free(t->slot);
        t->slot = sl;
        t->n_slot = ns;
    }
    return GAIT_OK;
}

/* The stride of that key, created (curves NaN) when new: its index, or
 * (size_t)-1 for want of memory. */
static size_t stride_of(gait_fgdi *t, int subject, int side, const char *sess, const char *trial,
                        const char *sid, size_t line)
{
    if (reserve(t))
        return (size_t)-1;
    size_t h = (size_t)key_hash(subject, side, sess, trial, sid) & (t->n_slot - 1);
    while (t->slot[h]) {
        size_t i = t->slot[h] - 1;
        if (same_key(&t->s[i], subject, side, sess, trial, sid))
            return i;
        h = (h + 1) & (t->n_slot - 1);
    }
    gait_fgdi_stride *a = &t->s[t->n];
    memset(a, 0, sizeof *a);
    a->subject = subject;
    a->side = side;
    snprintf(a->session, sizeof a->session, "%s", sess);
    snprintf(a->trial, sizeof a->trial, "%s", trial);
    snprintf(a->stride_id, sizeof a->stride_id, "%s", sid);
    a->line = line;
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        for (int p = 0; p < GAIT_DEV_POINTS; p++)
            a->curves[j][p] = NAN;
    t->have[t->n] = 0;
    t->slot[h] = t->n + 1;
    return t->n++;
}

/* ---- the table -------------------------------------------------------- */

enum { C_SUBJECT, C_SESSION, C_TRIAL, C_SIDE, C_VAR, C_DIM, C_STRIDE, C_N };
static const char *const col_names[C_N] = { "SubjectStudyID", "SessionName", "TrialName", "Side",
                                            "VariableName", "Dim", "StrideID" };
static const char *const var_names[GAIT_DEV_N_JOINTS] = { "PelvisAngles", "HipAngles",
                                                          "KneeAngles", "AnkleAngles" };

static int parse_text(const char *text, size_t len, const char *name, gait_fgdi **out,
                      gait_error *err)
{
    const char *fv[MAX_COLS + 1];
    size_t fn[MAX_COLS + 1];
    gait_io_lines c;
    gait_io_lines_init(&c, text, len);
    const char *s;
    size_t n;
    int col[C_N], val[GAIT_DEV_POINTS], n_cols = 0, bad;
    if (!header_line(&c, &s, &n))
        return gait_error_set(err, GAIT_ENODATA, "%s: empty file", name);
    size_t k = split_csv(s, n, fv, fn, &bad);
    if (bad || k > MAX_COLS)
        return gait_error_set(err, GAIT_EFORMAT, "%s:%zu: header: %s", name, c.line,
                              bad ? "unterminated quote" : "more than 512 columns");
    n_cols = (int)k;
    for (int q = 0; q < C_N; q++) {
        col[q] = -1;
        for (int i = 0; i < n_cols && col[q] < 0; i++)
            if (field_is(fv[i], fn[i], col_names[q]))
                col[q] = i;
        if (col[q] < 0)
            return gait_error_set(err, GAIT_EFORMAT, "%s:%zu: header: no column %s (not the FGDI "
                                  "layout)", name, c.line, col_names[q]);
    }
    int col_sid = -1; /* SessionID: optional */
    for (int i = 0; i < n_cols && col_sid < 0; i++)
        if (field_is(fv[i], fn[i], "SessionID"))
            col_sid = i;
    for (int p = 0; p < GAIT_DEV_POINTS; p++) {
        char nm[16];
        snprintf(nm, sizeof nm, "GCpc_%d", p);
        val[p] = -1;
        for (int i = 0; i < n_cols && val[p] < 0; i++)
            if (field_is(fv[i], fn[i], nm))
                val[p] = i;
        if (val[p] < 0)
            return gait_error_set(err, GAIT_EFORMAT, "%s:%zu: header: no column %s", name, c.line,
                                  nm);
    }
    gait_fgdi *t = calloc(1, sizeof *t);
    if (!t)
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    int rc = GAIT_OK;
    while (rc == GAIT_OK && gait_io_next_line(&c, &s, &n)) {
        if (gait_io_blank(s, n))
            continue;
        k = split_csv(s, n, fv, fn, &bad);
        if (bad) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s:%zu: unterminated quote", name, c.line);
            break;
        }
        if ((int)k != n_cols) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s:%zu: %s%zu fields, the header has %d",
                                name, c.line, k > MAX_COLS ? "more than " : "",
                                k > MAX_COLS ? (size_t)MAX_COLS : k, n_cols);
            break;
        }
        int dim, joint = -1;
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
            if (field_is(fv[col[C_VAR]], fn[col[C_VAR]], var_names[j]))
                joint = j;
        if (joint < 0)
            continue; /* another variable */
        if (field_int(fv[col[C_DIM]], fn[col[C_DIM]], &dim)) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s:%zu: Dim is not an integer", name, c.line);
            break;
        }
        if (dim != 2)
            continue; /* frontal or transverse */
        int subject, side;
        if (field_int(fv[col[C_SUBJECT]], fn[col[C_SUBJECT]], &subject)) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s:%zu: SubjectStudyID is not an integer",
                                name, c.line);
            break;
        }
        const char *sd = fv[col[C_SIDE]];
        size_t sdn = fn[col[C_SIDE]];
        if (field_is(sd, sdn, "L") || field_is(sd, sdn, "Left"))
            side = 0;
        else if (field_is(sd, sdn, "R") || field_is(sd, sdn, "Right"))
            side = 1;
        else {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s:%zu: Side is not L or R", name, c.line);
            break;
        }
        char sess[48], trial[48], sid[24];
        gait_io_copy_field(sess, sizeof sess, fv[col[C_SESSION]], fn[col[C_SESSION]]);
        gait_io_copy_field(trial, sizeof trial, fv[col[C_TRIAL]], fn[col[C_TRIAL]]);
        gait_io_copy_field(sid, sizeof sid, fv[col[C_STRIDE]], fn[col[C_STRIDE]]);
        double v[GAIT_DEV_POINTS];
        for (int p = 0; p < GAIT_DEV_POINTS && rc == GAIT_OK; p++) {
            int r = gait_io_field_number(fv[val[p]], fn[val[p]], &v[p]);
            if (r == 0)
                v[p] = NAN;
            else if (r < 0 || isinf(v[p]) || fabs(v[p]) > GAIT_FGDI_MAX_ABS_DEG)
                rc = gait_error_set(err, GAIT_EFORMAT, "%s:%zu: GCpc_%d: %s", name, c.line, p,
                                    r < 0 ? "not a number" : "not an angle within 360 deg");
        }
        if (rc)
            break;
        if (t->n >= GAIT_FGDI_MAX_STRIDES) {
            rc = gait_error_set(err, GAIT_ERANGE, "%s:%zu: more than %u strides", name, c.line,
                                GAIT_FGDI_MAX_STRIDES);
            break;
        }
        size_t i = stride_of(t, subject, side, sess, trial, sid, c.line);
        if (i == (size_t)-1) {
            rc = gait_error_set(err, GAIT_ENOMEM, "%s:%zu: out of memory", name, c.line);
            break;
        }
        if (col_sid >= 0 && !t->have[i])
            gait_io_copy_field(t->s[i].session_id, sizeof t->s[i].session_id, fv[col_sid],
                               fn[col_sid]);
        if (t->have[i] & (1u << joint)) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s:%zu: a second %s row for the stride of "
                                "line %zu", name, c.line, var_names[joint], t->s[i].line);
            break;
        }
        t->have[i] |= (unsigned char)(1u << joint);
        memcpy(t->s[i].curves[joint], v, sizeof v);
    }
    if (rc == GAIT_OK && t->n == 0)
        rc = gait_error_set(err, GAIT_ENODATA, "%s: no sagittal (Dim 2) row of PelvisAngles, "
                            "HipAngles, KneeAngles or AnkleAngles", name);
    if (rc) {
        gait_fgdi_free(t);
        return rc;
    }
    *out = t;
    return GAIT_OK;
}

/* The entry points' common part. From memory: the text copied and
 * NUL-terminated (capped at GAIT_IO_MAX_TEXT_BYTES), *name defaulted. From
 * a file: read whole. fn names the public function in argument errors; the
 * caller parses *text and frees it. */
static int text_of_mem(const char *fn, int out_ok, const char *text, size_t len, const char **name,
                       char **copy, gait_error *err)
{
    if (!out_ok || (!text && len))
        return gait_error_set(err, GAIT_EINVAL, "%s: NULL argument", fn);
    if (!*name)
        *name = "(memory)";
    if (len > GAIT_IO_MAX_TEXT_BYTES)
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu bytes is larger than the limit of %zu",
                              *name, len, GAIT_IO_MAX_TEXT_BYTES);
    *copy = gait_io_strndup(text, len);
    if (!*copy)
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", *name);
    return GAIT_OK;
}

static int text_of_file(const char *fn, int out_ok, const char *path, char **text, size_t *len,
                        gait_error *err)
{
    if (!path || !out_ok)
        return gait_error_set(err, GAIT_EINVAL, "%s: NULL argument", fn);
    unsigned char *buf = NULL;
    int rc = gait_io_slurp(path, GAIT_IO_MAX_TEXT_BYTES, &buf, len, err);
    *text = (char *)buf;
    return rc;
}

int gait_fgdi_parse(const char *text, size_t len, const char *name, gait_fgdi **out,
                    gait_error *err)
{
    char *copy = NULL;
    int rc = text_of_mem("gait_fgdi_parse", out != NULL, text, len, &name, &copy, err);
    if (!rc)
        rc = parse_text(copy, len, name, out, err);
    free(copy);
    return rc;
}

int gait_fgdi_read(const char *path, gait_fgdi **out, gait_error *err)
{
    char *text = NULL;
    size_t len = 0;
    int rc = text_of_file("gait_fgdi_read", out != NULL, path, &text, &len, err);
    if (!rc)
        rc = parse_text(text, len, path, out, err);
    free(text);
    return rc;
}

/* ---- the side that deviates, per walker ------------------------------- */

typedef struct side_row {
    char key[48];
    size_t line;
    signed char side[GAIT_FGDI_MAX_SIDE_COLS]; /* per side column: 0, 1, -1 */
} side_row;

struct gait_fgdi_sides {
    side_row *r;
    size_t n, cap;
    int n_side;                                /* side columns */
    char header[GAIT_FGDI_MAX_SIDE_COLS][64];  /* their names, for the session rule */
};

void gait_fgdi_sides_free(gait_fgdi_sides *t)
{
    if (!t)
        return;
    free(t->r);
    free(t);
}

size_t gait_fgdi_sides_n(const gait_fgdi_sides *t) { return t ? t->n : 0; }

/* Case-insensitive "contains". */
static int has_word(const char *f, size_t n, const char *w)
{
    size_t m = strlen(w);
    for (size_t i = 0; i + m <= n; i++)
        if (!strncasecmp(f + i, w, m))
            return 1;
    return 0;
}

static signed char side_value(const char *f, size_t n)
{
    if (field_is(f, n, "L") || field_is(f, n, "Left"))
        return 0;
    if (field_is(f, n, "R") || field_is(f, n, "Right"))
        return 1;
    return -1;
}

static int side_row_cmp(const void *a, const void *b)
{
    const side_row *x = *(const side_row *const *)a, *y = *(const side_row *const *)b;
    int c = strcasecmp(x->key, y->key);
    return c ? c : (x->line > y->line) - (x->line < y->line);
}

/* A walker's key on two rows is an error at the first row (in file order)
 * that repeats an earlier one: sorted by key and line, each key's second
 * row is a candidate, the lowest line of them the one named. O(n log n). */
static int sides_check_unique(const gait_fgdi_sides *t, const char *name, gait_error *err)
{
    const side_row **ix = malloc(t->n * sizeof *ix);
    if (!ix)
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    for (size_t i = 0; i < t->n; i++)
        ix[i] = &t->r[i];
    qsort(ix, t->n, sizeof *ix, side_row_cmp);
    const side_row *again = NULL, *first = NULL;
    for (size_t i = 1; i < t->n; i++)
        if (!strcasecmp(ix[i]->key, ix[i - 1]->key) && (i < 2 || strcasecmp(ix[i]->key, ix[i - 2]->key)) &&
            (!again || ix[i]->line < again->line)) {
            again = ix[i];
            first = ix[i - 1];
        }
    int rc = again ? gait_error_set(err, GAIT_EFORMAT, "%s:%zu: walker '%s' again (line %zu)", name, again->line,
                                    again->key, first->line)
                   : GAIT_OK;
    free(ix);
    return rc;
}

static int parse_sides(const char *text, size_t len, const char *name, const char *column,
                       gait_fgdi_sides **out, gait_error *err)
{
    const char *fv[MAX_COLS + 1];
    size_t fn[MAX_COLS + 1];
    gait_io_lines c;
    gait_io_lines_init(&c, text, len);
    const char *s;
    size_t n;
    int bad, cols[GAIT_FGDI_MAX_SIDE_COLS], nc = 0;
    if (!header_line(&c, &s, &n))
        return gait_error_set(err, GAIT_ENODATA, "%s: empty file", name);
    size_t k = split_csv(s, n, fv, fn, &bad);
    if (bad || k > MAX_COLS)
        return gait_error_set(err, GAIT_EFORMAT, "%s:%zu: header: %s", name, c.line,
                              bad ? "unterminated quote" : "more than 512 columns");
    if (k < 2)
        return gait_error_set(err, GAIT_EFORMAT, "%s:%zu: header: a key column and a side "
                              "column are needed", name, c.line);
    gait_fgdi_sides *t = calloc(1, sizeof *t);
    if (!t)
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    int use_name = column && *column;
    for (size_t i = 1; i < k; i++) {
        int take = use_name ? field_is(fv[i], fn[i], column)
                            : has_word(fv[i], fn[i], "side") || has_word(fv[i], fn[i], "asymmetry");
        if (!take)
            continue;
        if (nc == GAIT_FGDI_MAX_SIDE_COLS || (use_name && nc == 1)) {
            gait_fgdi_sides_free(t);
            return gait_error_set(err, GAIT_EFORMAT, "%s:%zu: header: %s", name, c.line,
                                  use_name ? "the side column is named twice"
                                           : "more than 8 columns name a side (give one)");
        }
        gait_io_copy_field(t->header[nc], sizeof t->header[nc], fv[i], fn[i]);
        cols[nc++] = (int)i;
    }
    if (!nc) {
        gait_fgdi_sides_free(t);
        if (use_name)
            return gait_error_set(err, GAIT_EFORMAT, "%s:%zu: header: no column '%s'", name, c.line,
                                  column);
        return gait_error_set(err, GAIT_EFORMAT, "%s:%zu: header: no column whose name holds "
                              "'side' or 'asymmetry' (name the side column)", name, c.line);
    }
    t->n_side = nc;
    int rc = GAIT_OK;
    while (rc == GAIT_OK && gait_io_next_line(&c, &s, &n)) {
        if (gait_io_blank(s, n))
            continue;
        size_t m = split_csv(s, n, fv, fn, &bad);
        if (bad) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s:%zu: unterminated quote", name, c.line);
            break;
        }
        if (m > MAX_COLS) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s:%zu: more than 512 fields", name, c.line);
            break;
        }
        if (!fn[0])
            continue; /* no walker: a spreadsheet's trailing rows */
        if (t->n >= GAIT_FGDI_MAX_SIDE_ROWS) {
            rc = gait_error_set(err, GAIT_ERANGE, "%s:%zu: more than %u walkers", name, c.line,
                                GAIT_FGDI_MAX_SIDE_ROWS);
            break;
        }
        char key[48];
        gait_io_copy_field(key, sizeof key, fv[0], fn[0]);
        if (t->n == t->cap) {
            size_t ncap = t->cap ? 2 * t->cap : 64;
            side_row *r = realloc(t->r, ncap * sizeof *r);
            if (!r) {
                rc = gait_error_set(err, GAIT_ENOMEM, "%s:%zu: out of memory", name, c.line);
                break;
            }
            t->r = r;
            t->cap = ncap;
        }
        side_row *r = &t->r[t->n++];
        memcpy(r->key, key, sizeof key);
        r->line = c.line;
        /* a short row (a spreadsheet drops trailing empty cells) has no side */
        for (int j = 0; j < nc; j++)
            r->side[j] = (size_t)cols[j] < m ? side_value(fv[cols[j]], fn[cols[j]]) : -1;
    }
    if (rc == GAIT_OK && t->n == 0)
        rc = gait_error_set(err, GAIT_ENODATA, "%s: no walker", name);
    if (rc == GAIT_OK)
        rc = sides_check_unique(t, name, err);
    if (rc) {
        gait_fgdi_sides_free(t);
        return rc;
    }
    *out = t;
    return GAIT_OK;
}

int gait_fgdi_sides_parse(const char *text, size_t len, const char *name, const char *column,
                          gait_fgdi_sides **out, gait_error *err)
{
    char *copy = NULL;
    int rc = text_of_mem("gait_fgdi_sides_parse", out != NULL, text, len, &name, &copy, err);
    if (!rc)
        rc = parse_sides(copy, len, name, column, out, err);
    free(copy);
    return rc;
}

int gait_fgdi_sides_read(const char *path, const char *column, gait_fgdi_sides **out,
                         gait_error *err)
{
    char *text = NULL;
    size_t len = 0;
    int rc = text_of_file("gait_fgdi_sides_read", out != NULL, path, &text, &len, err);
    if (!rc)
        rc = parse_sides(text, len, path, column, out, err);
    free(text);
    return rc;
}

int gait_fgdi_sides_lookup(const gait_fgdi_sides *t, const char *session_id)
{
    if (!t || !session_id || !*session_id)
        return -1;
    const char *us = strrchr(session_id, '_');
    size_t whole = strlen(session_id), stem = us ? (size_t)(us - session_id) : whole;
    const side_row *r = NULL;
    for (size_t i = 0; i < t->n && !r; i++)
        if (!strcasecmp(t->r[i].key, session_id))
            r = &t->r[i];
    for (size_t i = 0; i < t->n && !r && us; i++)
        if (strlen(t->r[i].key) == stem && !strncasecmp(t->r[i].key, session_id, stem))
            r = &t->r[i];
    if (!r)
        return -1;
    if (t->n_side == 1)
        return r->side[0];
    /* several side columns: the session's own (SUB01_off: "OFF - ...") */
    if (!us || !us[1])
        return -1;
    size_t sl = strlen(us + 1);
    int pick = -1;
    for (int j = 0; j < t->n_side; j++)
        if (!strncasecmp(t->header[j], us + 1, sl)) {
            if (pick >= 0)
                return -1;
            pick = j;
        }
    return pick < 0 ? -1 : r->side[pick];
}
