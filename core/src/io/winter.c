/* Winter's Table A.1 reader. Layout: see gait/winter.h. */
#include "gait/winter.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/ioutil.h"

#define MAX_MARKERS 256
#define CM 0.01

/* Quoted labels of line 1: 'A' 'B C' ... Returns the count or -1. */
static int quoted_labels(const char *s, size_t n, char (*lab)[GAIT_LABEL_MAX], int max)
{
    int k = 0;
    size_t i = 0;
    for (;;) {
        while (i < n && (s[i] == ' ' || s[i] == '\t'))
            i++;
        if (i >= n)
            return k;
        if (s[i] != '\'')
            return -1;
        size_t b = ++i;
        while (i < n && s[i] != '\'')
            i++;
        if (i >= n || k >= max)
            return -1;
        gait_io_copy_field(lab[k++], GAIT_LABEL_MAX, s + b, i - b);
        i++;
    }
}

static int parse(const char *text, size_t len, const char *name, gait_trial **out, gait_error *err)
{
    gait_io_lines c;
    const char *s;
    size_t n;
    char (*lab)[GAIT_LABEL_MAX] = calloc(MAX_MARKERS + 2, sizeof *lab);
    if (!lab)
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    int rc = GAIT_OK;
    gait_trial *t = NULL;
    gait_io_lines_init(&c, text, len);
    int k = -1;
    if (gait_io_next_line(&c, &s, &n))
        k = quoted_labels(s, n, lab, MAX_MARKERS + 2);
    if (k < 3 || strcmp(lab[0], "FRAME") != 0 || strcmp(lab[1], "TIME") != 0) {
        rc = gait_error_set(err, GAIT_EFORMAT,
                            "%s: line 1: expected quoted labels 'FRAME' 'TIME' '<marker>' ... (at most %d markers)",
                            name, MAX_MARKERS);
        goto done;
    }
    size_t nm = (size_t)k - 2;
    if (!gait_io_next_line(&c, &s, &n) || !memchr(s, '\'', n)) {
        rc = gait_error_set(err, GAIT_EFORMAT, "%s: line 2: expected the quoted units line", name);
        goto done;
    }
    gait_io_lines body = c;
    size_t rows = 0;
    double t0 = NAN, t1 = NAN;
    while (gait_io_next_line(&c, &s, &n)) {
        if (gait_io_blank(s, n))
            continue;
        const char *p = s, *e = s + n;
        double fr, tm;
        if (!gait_io_number(&p, e, &fr) || !gait_io_number(&p, e, &tm) || !isfinite(tm)) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu: no frame number and time", name, c.line);
            goto done;
        }
        if (rows == 0)
            t0 = tm;
        else if (!(tm > t1)) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu: time %g does not increase", name, c.line, tm);
            goto done;
        }
        t1 = tm;
        if (++rows > GAIT_TRIAL_MAX_FRAMES) {
            rc = gait_error_set(err, GAIT_ERANGE, "%s: line %zu: more than %u frames", name, c.line,
                                GAIT_TRIAL_MAX_FRAMES);
            goto done;
        }
    }
    if (rows < 2) {
        rc = gait_error_set(err, GAIT_ENODATA, "%s: %zu data rows, need at least 2 (for the rate)", name, rows);
        goto done;
    }
    double rate = (double)(rows - 1) / (t1 - t0);
    if ((rc = gait_trial_create(&t, rows, nm, rate, err))) {
        gait_error_prefix(err, "%s: ", name);
        goto done;
    }
    for (size_t i = 0; i < nm; i++)
        gait_trial_set_label(t, i, lab[i + 2], NULL);
    double *xyz = gait_trial_xyz(t);
    c = body;
    size_t r = 0;
    while (gait_io_next_line(&c, &s, &n)) {
        if (gait_io_blank(s, n))
            continue;
        const char *p = s, *e = s + n;
        double v;
        gait_io_number(&p, e, &v);
        gait_io_number(&p, e, &v);
        for (size_t i = 0; i < nm; i++) {
            double x, y;
            if (!gait_io_number(&p, e, &x) || !gait_io_number(&p, e, &y)) {
                rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu (frame %zu): marker %zu '%s': missing X or Y",
                                    name, c.line, r + 1, i + 1, lab[i + 2]);
                goto done;
            }
            double *q = xyz + (r * nm + i) * 3;
            if (isfinite(x) && isfinite(y)) {
                q[0] = x * CM;
                q[1] = y * CM;
                q[2] = 0.0;
            }
        }
        if (!gait_io_blank(p, (size_t)(e - p))) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu (frame %zu): more than %zu values", name, c.line,
                                r + 1, 2 + 2 * nm);
            goto done;
        }
        r++;
    }
    gait_trial_set_start_time(t, t0);
    gait_trial_set_up_axis(t, 1, +1);
    gait_trial_set_source(t, "winter");
    gait_trial_set_name(t, name);
    *out = t;
    t = NULL;
done:
    gait_trial_free(t);
    free(lab);
    return rc;
}

int gait_winter_read_mem(const void *buf, size_t len, const char *name, gait_trial **out, gait_error *err)
{
    return gait_io_text_read_mem(parse, "gait_winter_read_mem", buf, len, name, out, err);
}

int gait_winter_read(const char *path, gait_trial **out, gait_error *err)
{
    return gait_io_text_read_file(parse, "gait_winter_read", path, out, err);
}
