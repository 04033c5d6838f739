/* OpenSim text formats: TRC markers, MOT/STO tables, GRF table -> force
 * plates. Formats: see gait/trc.h. */
#include "gait/trc.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/ioutil.h"

static int ieq_n(const char *a, size_t n, const char *b)
{
    size_t m = strlen(b);
    if (n != m)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (tolower((unsigned char)a[i]) != tolower((unsigned char)b[i]))
            return 0;
    return 1;
}

/* Tab-separated when the line has a tab, else blank-separated. */
static size_t split_row(const char *s, size_t n, const char **f, size_t *fn, size_t max)
{
    if (memchr(s, '\t', n))
        return gait_io_split(s, n, "\t", 0, f, fn, max);
    return gait_io_split(s, n, " \t", 1, f, fn, max);
}

/* split_row, then drop trailing empty fields (TRC and MOT rows often end
 * with a tab). max + 1 (too many fields) is returned unchanged. */
static size_t split_trim(const char *s, size_t n, const char **f, size_t *fn, size_t max)
{
    size_t k = split_row(s, n, f, fn, max);
    if (k > max)
        return k;
    while (k > 0 && fn[k - 1] == 0)
        k--;
    return k;
}

/* ---- TRC --------------------------------------------------------------- */

#define TRC_MAX_FIELDS (3u * GAIT_TRIAL_MAX_POINTS + 8u)

typedef struct fields {
    const char **f;
    size_t *fn;
} fields;

static int fields_alloc(fields *fl, size_t n)
{
    fl->f = malloc(n * sizeof *fl->f);
    fl->fn = malloc(n * sizeof *fl->fn);
    if (!fl->f || !fl->fn) {
        free(fl->f);
        free(fl->fn);
        return GAIT_ENOMEM;
    }
    return GAIT_OK;
}

static void fields_free(fields *fl)
{
    free(fl->f);
    free(fl->fn);
}

static int trc_parse(const char *text, size_t len, const char *name, gait_trial **out, gait_error *err)
{
    gait_io_lines c;
    const char *s;
    size_t n;
    fields fl;
    if (fields_alloc(&fl, TRC_MAX_FIELDS + 1))
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    const char **f = fl.f;
    size_t *fn = fl.fn;
    int rc = GAIT_OK;
    gait_trial *t = NULL;
    char (*labels)[GAIT_LABEL_MAX] = NULL;

    gait_io_lines_init(&c, text, len);
    /* line 1: PathFileType */
    if (!gait_io_next_line(&c, &s, &n) || n < 12 || !ieq_n(s, 12, "PathFileType")) {
        rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 1: not a TRC file (no PathFileType)", name);
        goto done;
    }
    /* lines 2 and 3: keys and values */
    double rate = NAN, scale = 0.0;
    long n_markers = -1, n_frames_hdr = -1;
    {
        char keys[16][32];
        size_t nk = 0;
        if (!gait_io_next_line(&c, &s, &n)) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 2: missing header keys", name);
            goto done;
        }
        size_t k = split_trim(s, n, f, fn, 16);
        if (k > 16)
            k = 16;
        for (size_t i = 0; i < k; i++)
            gait_io_copy_field(keys[i], sizeof keys[i], f[i], fn[i]);
        nk = k;
        if (!gait_io_next_line(&c, &s, &n)) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 3: missing header values", name);
            goto done;
        }
        k = split_trim(s, n, f, fn, 16);
        if (k > 16)
            k = 16;
        for (size_t i = 0; i < nk && i < k; i++) {
            double v = NAN;
            if (!strcmp(keys[i], "DataRate")) {
                if (gait_io_field_number(f[i], fn[i], &v) != 1 || !(v > 0.0) || !isfinite(v) || v > 1e6) {
                    rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 3: DataRate '%.*s' is not a positive rate",
                                        name, (int)(fn[i] > 32 ? 32 : fn[i]), f[i]);
                    goto done;
                }
                rate = v;
            } else if (!strcmp(keys[i], "NumMarkers")) {
                if (gait_io_field_number(f[i], fn[i], &v) != 1 || !(v >= 0.0) || v != floor(v)) {
                    rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 3: NumMarkers '%.*s' is not a count", name,
                                        (int)(fn[i] > 32 ? 32 : fn[i]), f[i]);
                    goto done;
                }
                if (v > GAIT_TRIAL_MAX_POINTS) {
                    rc = gait_error_set(err, GAIT_ERANGE, "%s: line 3: NumMarkers %g exceeds the limit of %u",
                                        name, v, GAIT_TRIAL_MAX_POINTS);
                    goto done;
                }
                n_markers = (long)v;
            } else if (!strcmp(keys[i], "NumFrames")) {
                if (gait_io_field_number(f[i], fn[i], &v) != 1 || !(v >= 0.0) || v != floor(v) ||
                    v > GAIT_TRIAL_MAX_FRAMES) {
                    rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 3: NumFrames '%.*s' is not a count", name,
                                        (int)(fn[i] > 32 ? 32 : fn[i]), f[i]);
                    goto done;
                }
                n_frames_hdr = (long)v;
            } else if (!strcmp(keys[i], "Units")) {
                if (ieq_n(f[i], fn[i], "mm"))
                    scale = 1e-3;
                else if (ieq_n(f[i], fn[i], "cm"))
                    scale = 1e-2;
                else if (ieq_n(f[i], fn[i], "m"))
                    scale = 1.0;
                else {
                    rc = gait_error_set(err, GAIT_EUNSUPPORTED, "%s: line 3: unknown Units '%.*s' (mm, cm, m)",
                                        name, (int)(fn[i] > 32 ? 32 : fn[i]), f[i]);
                    goto done;
                }
            }
        }
        if (scale == 0.0) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 3: no Units value", name);
            goto done;
        }
    }
    /* line 4: Frame# Time labels */
    if (!gait_io_next_line(&c, &s, &n)) {
        rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 4: missing marker labels", name);
        goto done;
    }
    size_t label_line = c.line;
    size_t nl = 0;
    {
        size_t k = gait_io_split(s, n, "\t", 0, f, fn, TRC_MAX_FIELDS);
        if (k > TRC_MAX_FIELDS) {
            rc = gait_error_set(err, GAIT_ERANGE, "%s: line 4: more than %u markers", name, GAIT_TRIAL_MAX_POINTS);
            goto done;
        }
        if (k < 2 || !ieq_n(f[0], fn[0], "Frame#") || !ieq_n(f[1], fn[1], "Time")) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 4: expected 'Frame#<TAB>Time<TAB>labels...'", name);
            goto done;
        }
        for (size_t i = 2; i < k; i++)
            nl += fn[i] > 0;
        if (nl > GAIT_TRIAL_MAX_POINTS) {
            rc = gait_error_set(err, GAIT_ERANGE, "%s: line 4: %zu markers exceed the limit of %u", name, nl,
                                GAIT_TRIAL_MAX_POINTS);
            goto done;
        }
        if (n_markers < 0)
            n_markers = (long)nl;
        if (nl > (size_t)n_markers) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 4: %zu labels for NumMarkers %ld", name, nl, n_markers);
            goto done;
        }
        labels = calloc((size_t)n_markers + 1, sizeof *labels);
        if (!labels) {
            rc = gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
            goto done;
        }
        size_t j = 0;
        for (size_t i = 2; i < k; i++)
            if (fn[i] > 0)
                gait_io_copy_field(labels[j++], GAIT_LABEL_MAX, f[i], fn[i]);
        for (; j < (size_t)n_markers; j++)
            snprintf(labels[j], GAIT_LABEL_MAX, "M%zu", j + 1);
    }
    /* line 5: X1 Y1 Z1 ... (coordinate names, not checked) */
    if (!gait_io_next_line(&c, &s, &n)) {
        rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 5: missing coordinate names", name);
        goto done;
    }
    size_t ncol = 2 + 3 * (size_t)n_markers;

    /* pass 1: count rows */
    gait_io_lines body = c;
    size_t rows = 0, last_line = c.line;
    while (gait_io_next_line(&c, &s, &n)) {
        if (gait_io_blank(s, n))
            continue;
        last_line = c.line;
        if (++rows > GAIT_TRIAL_MAX_FRAMES) {
            rc = gait_error_set(err, GAIT_ERANGE, "%s: line %zu: more than %u frames", name, c.line,
                                GAIT_TRIAL_MAX_FRAMES);
            goto done;
        }
    }
    if (rows == 0) {
        rc = gait_error_set(err, GAIT_ENODATA, "%s: no data rows after line %zu", name, label_line + 1);
        goto done;
    }
    /* The rate is needed before the trial exists: take it from the times
     * when DataRate was absent. */
    if (!isfinite(rate))
        rate = 0.0;
    double t_first = NAN, t_last = NAN;
    c = body;
    {
        /* pass 1b: first and last time, so that a missing DataRate can be
         * derived (and so that garbage in the time column is reported). */
        size_t r = 0;
        while (gait_io_next_line(&c, &s, &n)) {
            if (gait_io_blank(s, n))
                continue;
            size_t k = split_row(s, n, f, fn, 2);
            double tv = NAN;
            if (k < 2 || gait_io_field_number(f[1], fn[1], &tv) != 1 || !isfinite(tv)) {
                rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu: no time in column 2", name, c.line);
                goto done;
            }
            if (r == 0)
                t_first = tv;
            t_last = tv;
            r++;
        }
    }
    if (!(rate > 0.0)) {
        if (rows > 1 && t_last > t_first)
            rate = (double)(rows - 1) / (t_last - t_first);
        else {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: no DataRate and no usable time column", name);
            goto done;
        }
    }
    if ((rc = gait_trial_create(&t, rows, (size_t)n_markers, rate, err))) {
        gait_error_prefix(err, "%s: ", name);
        goto done;
    }
    for (size_t j = 0; j < (size_t)n_markers; j++)
        gait_trial_set_label(t, j, labels[j], NULL);
    double *xyz = gait_trial_xyz(t);
    c = body;
    size_t frame = 0;
    while (gait_io_next_line(&c, &s, &n)) {
        if (gait_io_blank(s, n))
            continue;
        /* the fields as written (a missing marker's are there, empty), then
         * without the trailing empty ones */
        size_t k = split_row(s, n, f, fn, TRC_MAX_FIELDS), written = k;
        while (k > 0 && k <= TRC_MAX_FIELDS && fn[k - 1] == 0)
            k--;
        /* tab separated, a missing marker's fields are there (empty): a
         * short row is a cut one. Space separated, runs of spaces are one
         * separator and a row whose last markers are missing can only stop
         * early: those are NaN, and truncation is told by NumFrames. */
        if (written < ncol && memchr(s, '\t', n)) {
            rc = gait_error_set(err, GAIT_EFORMAT,
                                "%s: line %zu (frame %zu): %zu fields, expected %zu (Frame#, Time and 3 for "
                                "each of %ld markers): the row stops early (truncated?)",
                                name, c.line, frame + 1, written, ncol, n_markers);
            goto done;
        }
        if (k > ncol) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu (frame %zu): %s%zu columns, expected %zu", name,
                                c.line, frame + 1, k > TRC_MAX_FIELDS ? "more than " : "",
                                k > TRC_MAX_FIELDS ? (size_t)TRC_MAX_FIELDS : k, ncol);
            goto done;
        }
        double *row = xyz + frame * 3 * (size_t)n_markers;
        for (size_t i = 2; i < k; i++) {
            double v = NAN;
            int r = gait_io_field_number(f[i], fn[i], &v);
            if (r < 0) {
                rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu (frame %zu), column %zu: '%.*s' is not a number",
                                    name, c.line, frame + 1, i + 1, (int)(fn[i] > 32 ? 32 : fn[i]), f[i]);
                goto done;
            }
            row[i - 2] = (r == 1 && isfinite(v)) ? v * scale : NAN;
        }
        for (size_t p = 0; p < (size_t)n_markers; p++) {
            double *q = row + 3 * p;
            if (isnan(q[0]) || isnan(q[1]) || isnan(q[2]))
                q[0] = q[1] = q[2] = NAN;
        }
        frame++;
    }
    /* Fewer rows than the header's NumFrames: the file ends early (a copy
     * cut short), as a C3D shorter than its frames is refused. A file
     * trimmed on purpose says so by its NumFrames. */
    if (n_frames_hdr >= 0 && rows < (size_t)n_frames_hdr) {
        rc = gait_error_set(err, GAIT_EFORMAT,
                            "%s: line %zu: the file ends after %zu frames, NumFrames (line 3) says %ld: "
                            "truncated? (a file trimmed on purpose: set NumFrames to %zu)",
                            name, last_line, rows, n_frames_hdr, rows);
        goto done;
    }
    gait_trial_set_start_time(t, t_first);
    gait_trial_set_up_axis(t, 1, +1);
    gait_trial_set_source(t, "trc");
    gait_trial_set_name(t, name);
    *out = t;
    t = NULL;
done:
    gait_trial_free(t);
    free(labels);
    fields_free(&fl);
    return rc;
}

int gait_trc_read_mem(const void *buf, size_t len, const char *name, gait_trial **out, gait_error *err)
{
    return gait_io_text_read_mem(trc_parse, "gait_trc_read_mem", buf, len, name, out, err);
}

int gait_trc_read(const char *path, gait_trial **out, gait_error *err)
{
    return gait_io_text_read_file(trc_parse, "gait_trc_read", path, out, err);
}

/* ---- MOT / STO --------------------------------------------------------- */

#define TABLE_MAX_HEADERS 64

struct gait_table {
    size_t rows, cols;
    double *data;
    char (*labels)[GAIT_LABEL_MAX];
    int in_degrees;
    char name[256];
    size_t n_headers;
    char keys[TABLE_MAX_HEADERS][32];
    char values[TABLE_MAX_HEADERS][128];
};

void gait_table_free(gait_table *t)
{
    if (!t)
        return;
    free(t->data);
    free(t->labels);
    free(t);
}

static int table_parse(const char *text, size_t len, const char *name, gait_table **out, gait_error *err)
{
    gait_io_lines c;
    const char *s;
    size_t n;
    fields fl;
    if (fields_alloc(&fl, GAIT_TABLE_MAX_COLS + 1))
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    const char **f = fl.f;
    size_t *fn = fl.fn;
    int rc = GAIT_OK;
    gait_table *t = calloc(1, sizeof *t);
    if (!t) {
        fields_free(&fl);
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    }
    t->in_degrees = -1;
    long n_rows_hdr = -1, n_cols_hdr = -1;

    /* header up to "endheader" */
    gait_io_lines_init(&c, text, len);
    int ended = 0;
    while (gait_io_next_line(&c, &s, &n)) {
        char line[256];
        gait_io_copy_field(line, sizeof line, s, n);
        /* header lines of some writers end with tabs */
        for (size_t m = strlen(line); m && (line[m - 1] == '\t' || line[m - 1] == ' '); m--)
            line[m - 1] = '\0';
        if (!strcmp(line, "endheader")) {
            ended = 1;
            break;
        }
        if (c.line == 1) {
            snprintf(t->name, sizeof t->name, "%s", line);
            continue;
        }
        char *eq = strchr(line, '=');
        if (eq && t->n_headers < TABLE_MAX_HEADERS) {
            *eq = '\0';
            gait_io_copy_field(t->keys[t->n_headers], sizeof t->keys[0], line, strlen(line));
            gait_io_copy_field(t->values[t->n_headers], sizeof t->values[0], eq + 1, strlen(eq + 1));
            const char *key = t->keys[t->n_headers], *val = t->values[t->n_headers];
            if (!strcmp(key, "inDegrees"))
                t->in_degrees = !strcmp(val, "yes") ? 1 : !strcmp(val, "no") ? 0 : -1;
            else if (!strcmp(key, "nRows") || !strcmp(key, "datarows"))
                n_rows_hdr = strtol(val, NULL, 10);
            else if (!strcmp(key, "nColumns") || !strcmp(key, "datacolumns"))
                n_cols_hdr = strtol(val, NULL, 10);
            t->n_headers++;
        }
        if (c.line > 1000) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: no 'endheader' line in the first 1000 lines", name);
            goto fail;
        }
    }
    if (!ended) {
        rc = gait_error_set(err, GAIT_EFORMAT, "%s: no 'endheader' line (%zu lines read)", name, c.line);
        goto fail;
    }
    (void)n_rows_hdr;
    /* column labels: the first non-blank line */
    do {
        if (!gait_io_next_line(&c, &s, &n)) {
            rc = gait_error_set(err, GAIT_ENODATA, "%s: no column labels after 'endheader' (line %zu)", name, c.line);
            goto fail;
        }
    } while (gait_io_blank(s, n));
    size_t label_line = c.line;
    size_t k = split_trim(s, n, f, fn, GAIT_TABLE_MAX_COLS);
    if (k > GAIT_TABLE_MAX_COLS) {
        rc = gait_error_set(err, GAIT_ERANGE, "%s: line %zu: more than %u columns", name, c.line, GAIT_TABLE_MAX_COLS);
        goto fail;
    }
    if (k == 0) {
        rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu: no column labels", name, c.line);
        goto fail;
    }
    if (n_cols_hdr > 0 && (size_t)n_cols_hdr != k) {
        rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu: %zu column labels but nColumns=%ld", name, c.line, k,
                            n_cols_hdr);
        goto fail;
    }
    t->cols = k;
    t->labels = calloc(k, sizeof *t->labels);
    if (!t->labels) {
        rc = gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
        goto fail;
    }
    for (size_t i = 0; i < k; i++)
        gait_io_copy_field(t->labels[i], GAIT_LABEL_MAX, f[i], fn[i]);

    gait_io_lines body = c;
    size_t rows = 0;
    while (gait_io_next_line(&c, &s, &n)) {
        if (gait_io_blank(s, n))
            continue;
        if (++rows > GAIT_TABLE_MAX_ROWS || rows > GAIT_TRIAL_MAX_VALUES / t->cols) {
            rc = gait_error_set(err, GAIT_ERANGE, "%s: line %zu: table larger than the limits (%u rows, %u values)",
                                name, c.line, GAIT_TABLE_MAX_ROWS, GAIT_TRIAL_MAX_VALUES);
            goto fail;
        }
    }
    t->data = malloc((rows ? rows : 1) * t->cols * sizeof *t->data);
    if (!t->data) {
        rc = gait_error_set(err, GAIT_ENOMEM, "%s: out of memory for %zu x %zu values", name, rows, t->cols);
        goto fail;
    }
    c = body;
    size_t r = 0;
    while (gait_io_next_line(&c, &s, &n)) {
        if (gait_io_blank(s, n))
            continue;
        k = split_trim(s, n, f, fn, GAIT_TABLE_MAX_COLS);
        if (k != t->cols) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu (row %zu): %s%zu values for %zu columns (labels on line %zu)",
                                name, c.line, r + 1, k > GAIT_TABLE_MAX_COLS ? "more than " : "",
                                k > GAIT_TABLE_MAX_COLS ? (size_t)GAIT_TABLE_MAX_COLS : k, t->cols, label_line);
            goto fail;
        }
        for (size_t i = 0; i < k; i++) {
            double v = NAN;
            int pr = gait_io_field_number(f[i], fn[i], &v);
            if (pr < 0) {
                rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu (row %zu), column %zu '%s': '%.*s' is not a number",
                                    name, c.line, r + 1, i + 1, t->labels[i], (int)(fn[i] > 32 ? 32 : fn[i]), f[i]);
                goto fail;
            }
            t->data[r * t->cols + i] = pr == 1 ? v : NAN;
        }
        r++;
    }
    t->rows = rows;
    fields_free(&fl);
    *out = t;
    return GAIT_OK;
fail:
    fields_free(&fl);
    gait_table_free(t);
    return rc;
}

int gait_table_read_mem(const void *buf, size_t len, const char *name, gait_table **out, gait_error *err)
{
    if (!out || (!buf && len))
        return gait_error_set(err, GAIT_EINVAL, "gait_table_read_mem: NULL argument");
    if (!name)
        name = "(memory)";
    if (len > GAIT_IO_MAX_TEXT_BYTES)
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu bytes is larger than the limit", name, len);
    char *text = gait_io_strndup(buf, len);
    if (!text)
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    int rc = table_parse(text, len, name, out, err);
    free(text);
    return rc;
}

int gait_table_read(const char *path, gait_table **out, gait_error *err)
{
    if (!path || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_table_read: NULL argument");
    unsigned char *buf = NULL;
    size_t len = 0;
    int rc = gait_io_slurp(path, GAIT_IO_MAX_TEXT_BYTES, &buf, &len, err);
    if (rc)
        return rc;
    rc = table_parse((const char *)buf, len, path, out, err);
    free(buf);
    return rc;
}

size_t gait_table_n_rows(const gait_table *t) { return t ? t->rows : 0; }
size_t gait_table_n_cols(const gait_table *t) { return t ? t->cols : 0; }
const char *gait_table_label(const gait_table *t, size_t col)
{
    return (t && col < t->cols) ? t->labels[col] : NULL;
}

int gait_table_find(const gait_table *t, const char *label)
{
    if (!t || !label)
        return GAIT_EINVAL;
    for (size_t i = 0; i < t->cols; i++)
        if (!strcmp(t->labels[i], label))
            return (int)i;
    for (size_t i = 0; i < t->cols; i++)
        if (ieq_n(t->labels[i], strlen(t->labels[i]), label))
            return (int)i;
    return GAIT_ENOTFOUND;
}

const double *gait_table_data(const gait_table *t) { return t ? t->data : NULL; }
double gait_table_value(const gait_table *t, size_t row, size_t col)
{
    return (t && row < t->rows && col < t->cols) ? t->data[row * t->cols + col] : NAN;
}
int gait_table_in_degrees(const gait_table *t) { return t ? t->in_degrees : -1; }
const char *gait_table_name(const gait_table *t) { return t ? t->name : ""; }
const char *gait_table_header(const gait_table *t, const char *key)
{
    if (!t || !key)
        return NULL;
    for (size_t i = 0; i < t->n_headers; i++)
        if (!strcmp(t->keys[i], key))
            return t->values[i];
    return NULL;
}

/* ---- GRF table -> force plates ------------------------------------------ */

#define COP_MIN_FORCE_N 10.0

typedef struct grf_cols {
    int v[3], p[3], m[3];
} grf_cols;

static int col_of(const gait_table *t, const char *prefix, const char *what)
{
    char lab[GAIT_LABEL_MAX * 2];
    snprintf(lab, sizeof lab, "%s%s", prefix, what);
    for (size_t i = 0; i < t->cols; i++)
        if (!strcmp(t->labels[i], lab))
            return (int)i;
    return -1;
}

int gait_table_to_plates(const gait_table *g, gait_trial *t, gait_error *err)
{
    if (!g || !t)
        return gait_error_set(err, GAIT_EINVAL, "gait_table_to_plates: NULL argument");
    const char *nm = g->name[0] ? g->name : "GRF table";
    int tc = gait_table_find(g, "time");
    if (tc < 0)
        return gait_error_set(err, GAIT_EFORMAT, "%s: no 'time' column", nm);
    if (g->rows < 2)
        return gait_error_set(err, GAIT_ENODATA, "%s: %zu rows, need at least 2", nm, g->rows);
    grf_cols pc[GAIT_TRIAL_MAX_PLATES];
    size_t np = 0;
    static const char suffix[] = "ground_force_vx";
    for (size_t i = 0; i < g->cols; i++) {
        size_t m = strlen(g->labels[i]), ms = sizeof suffix - 1;
        if (m < ms || strcmp(g->labels[i] + m - ms, suffix) != 0)
            continue;
        char prefix[GAIT_LABEL_MAX];
        memcpy(prefix, g->labels[i], m - ms);
        prefix[m - ms] = '\0';
        if (np >= GAIT_TRIAL_MAX_PLATES)
            return gait_error_set(err, GAIT_ERANGE, "%s: more than %u force plates", nm, GAIT_TRIAL_MAX_PLATES);
        grf_cols *q = &pc[np];
        static const char *const vn[3] = { "ground_force_vx", "ground_force_vy", "ground_force_vz" };
        static const char *const pn[3] = { "ground_force_px", "ground_force_py", "ground_force_pz" };
        static const char *const mn[3] = { "ground_torque_x", "ground_torque_y", "ground_torque_z" };
        for (int a = 0; a < 3; a++) {
            q->v[a] = col_of(g, prefix, vn[a]);
            q->p[a] = col_of(g, prefix, pn[a]);
            q->m[a] = col_of(g, prefix, mn[a]);
        }
        if (q->v[1] < 0 || q->v[2] < 0)
            return gait_error_set(err, GAIT_EFORMAT, "%s: column '%s' without %sground_force_vy/vz", nm, g->labels[i],
                                  prefix);
        np++;
    }
    if (np == 0)
        return gait_error_set(err, GAIT_ENOTFOUND, "%s: no ground_force_vx/vy/vz columns", nm);
    const double *d = g->data;
    size_t nc = g->cols;
    double t0 = d[tc], t1 = d[(g->rows - 1) * nc + (size_t)tc];
    for (size_t r = 1; r < g->rows; r++)
        if (!(d[r * nc + (size_t)tc] > d[(r - 1) * nc + (size_t)tc]))
            return gait_error_set(err, GAIT_EFORMAT, "%s: row %zu: time %g does not increase", nm, r + 1,
                                  d[r * nc + (size_t)tc]);
    double rate = (double)(g->rows - 1) / (t1 - t0);
    if (!isfinite(rate) || rate > 1e6)
        return gait_error_set(err, GAIT_EFORMAT, "%s: time span %g..%g s gives no usable rate", nm, t0, t1);
    /* Round to a whole rate when within 0.1 % (600 Hz written with 4
     * decimals gives 600.0000...). */
    if (fabs(rate - floor(rate + 0.5)) < 1e-3 * rate)
        rate = floor(rate + 0.5);
    double ts = gait_trial_start_time(t);
    if (t1 < ts)
        return gait_error_set(err, GAIT_ENODATA, "%s: the table ends (%g s) before the trial starts (%g s)", nm, t1, ts);
    double span = (t1 - ts) * rate;
    if (span > (double)GAIT_TRIAL_MAX_FRAMES)
        return gait_error_set(err, GAIT_ERANGE, "%s: %g samples exceed the limit", nm, span);
    size_t ns = (size_t)floor(span + 1e-6) + 1;
    int rc = gait_trial_set_plates(t, np, ns, rate, err);
    if (rc)
        return rc;
    for (size_t p = 0; p < np; p++) {
        gait_force_sample *fs = gait_trial_plate(t, p);
        gait_trial_set_plate_type(t, p, 0);
        size_t j = 0;
        for (size_t k = 0; k < ns; k++) {
            double x = ts + (double)k / rate;
            gait_force_sample *o = &fs[k];
            if (x < t0 - 1e-9 || x > t1 + 1e-9) {
                memset(o->force, 0, sizeof o->force);
                o->free_moment = 0.0;
                o->cop[0] = o->cop[1] = o->cop[2] = NAN;
                continue;
            }
            while (j + 2 < g->rows && d[(j + 1) * nc + (size_t)tc] <= x)
                j++;
            double ta = d[j * nc + (size_t)tc], tb = d[(j + 1) * nc + (size_t)tc];
            double w = (x - ta) / (tb - ta);
            if (w < 0.0)
                w = 0.0;
            if (w > 1.0)
                w = 1.0;
            const double *ra = d + j * nc, *rb = d + (j + 1) * nc;
#define LERP(col) ((col) < 0 ? 0.0 : ra[(col)] + w * (rb[(col)] - ra[(col)]))
            for (int a = 0; a < 3; a++) {
                o->force[a] = LERP(pc[p].v[a]);
                o->cop[a] = pc[p].p[a] < 0 ? NAN : LERP(pc[p].p[a]);
            }
            o->free_moment = LERP(pc[p].m[1]);
#undef LERP
            if (!(fabs(o->force[1]) >= COP_MIN_FORCE_N))
                o->cop[0] = o->cop[1] = o->cop[2] = NAN;
        }
    }
    return GAIT_OK;
}
