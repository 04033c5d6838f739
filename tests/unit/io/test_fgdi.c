/* FGDI stride tables (gait/fgdi.h) on synthetic text: columns found by
 * name, quoted fields, strides keyed by subject, session, trial, side and
 * stride id, other variables and axes skipped, empty and NaN cells; every
 * malformed table an error that names the file and line, the output
 * untouched. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gait/fgdi.h"
#include "iotest.h"

typedef struct buf {
    char *p;
    size_t n, cap;
} buf;

static void put(buf *b, const char *fmt, ...)
{
    va_list ap;
    for (;;) {
        va_start(ap, fmt);
        int k = vsnprintf(b->p + b->n, b->cap - b->n, fmt, ap);
        va_end(ap);
        if (k >= 0 && (size_t)k < b->cap - b->n) {
            b->n += (size_t)k;
            return;
        }
        b->cap = b->cap ? 2 * b->cap : 4096;
        b->p = realloc(b->p, b->cap);
        assert_non_null(b->p);
    }
}

/* header: the FGDI order, or (shuffled) the variable first and an extra
 * column at the end */
static void header(buf *b, int shuffled)
{
    if (shuffled)
        put(b, "\"VariableName\",Dim,Side,StrideID,TrialName,SessionName,SubjectStudyID");
    else
        put(b, "SubjectStudyID,GLID,SessionID,SessionName,TrialName,Side,VariableName,Dim,"
               "StrideID");
    for (int p = 0; p <= 100; p++)
        put(b, ",GCpc_%d", p);
    put(b, shuffled ? ",Note\n" : "\n");
}

/* one row: value at point p = base + p / 10 (or cell text when given) */
static void row(buf *b, int shuffled, int subject, const char *sess, const char *trial,
                const char *side, const char *var, int dim, const char *sid, double base,
                const char *cell50)
{
    if (shuffled)
        put(b, "\"%s\",%d,%s,%s,\"%s\",%s,%d", var, dim, side, sid, trial, sess, subject);
    else
        put(b, "%d,G%d,1,%s,%s,%s,%s,%d,%s", subject, subject, sess, trial, side, var, dim, sid);
    for (int p = 0; p <= 100; p++) {
        if (p == 50 && cell50)
            put(b, ",%s", cell50);
        else
            put(b, ",%.4f", base + p / 10.0);
    }
    put(b, shuffled ? ",x\n" : "\n");
}

static void test_read(void **state)
{
    (void)state;
    for (int shuffled = 0; shuffled < 2; shuffled++) {
        buf b = { 0 };
        header(&b, shuffled);
        static const char *vars[4] = { "PelvisAngles", "HipAngles", "KneeAngles", "AnkleAngles" };
        for (int j = 0; j < 4; j++) {
            row(&b, shuffled, 3, "S1", "T1", "L", vars[j], 2, "1", 10.0 * j, NULL);
            row(&b, shuffled, 3, "S1", "T1", "L", vars[j], 1, "1", -99.0, NULL); /* frontal */
            row(&b, shuffled, 3, "S1", "T1", "R", vars[j], 2, "1", 10.0 * j + 1, j == 2 ? "" : NULL);
        }
        row(&b, shuffled, 3, "S1", "T1", "L", "FootProgressAngles", 3, "1", 5.0, NULL);
        /* another trial, its knee only, a NaN cell; a blank line */
        put(&b, "\n");
        row(&b, shuffled, 44, "S2_off", "T9", "R", "KneeAngles", 2, "7", 20.0, "NaN");
        gait_fgdi *t = NULL;
        gait_error e = { 0 };
        int rc = gait_fgdi_parse(b.p, b.n, "t.csv", &t, &e);
        if (rc)
            fail_msg("%s", e.msg);
        assert_int_equal(gait_fgdi_n(t), 3);
        const gait_fgdi_stride *l = gait_fgdi_get(t, 0), *r = gait_fgdi_get(t, 1),
                               *o = gait_fgdi_get(t, 2);
        assert_null(gait_fgdi_get(t, 3));
        assert_int_equal(l->subject, 3);
        assert_int_equal(l->side, 0);
        assert_int_equal(r->side, 1);
        assert_string_equal(l->trial, "T1");
        assert_string_equal(o->session, "S2_off");
        assert_string_equal(o->stride_id, "7");
        assert_int_equal(l->line, 2);
        for (int j = 0; j < 4; j++) {
            assert_true(fabs(l->curves[j][0] - 10.0 * j) < 1e-9);
            assert_true(fabs(l->curves[j][100] - (10.0 * j + 10.0)) < 1e-9);
            assert_true(fabs(r->curves[j][37] - (10.0 * j + 1 + 3.7)) < 1e-9);
        }
        assert_true(isnan(r->curves[2][50])); /* an empty cell */
        assert_true(isnan(o->curves[2][50])); /* NaN */
        assert_true(fabs(o->curves[2][51] - 25.1) < 1e-9);
        assert_true(isnan(o->curves[0][0]) && isnan(o->curves[3][100])); /* no rows */
        gait_fgdi_free(t);
        free(b.p);
    }
    gait_fgdi_free(NULL);
    assert_int_equal(gait_fgdi_n(NULL), 0);
}

/* Each malformed table: the code, a message with "name:line", *out kept. */
static void expect(const char *text, int code, const char *where)
{
    gait_fgdi *sentinel = (gait_fgdi *)&sentinel, *t = sentinel;
    gait_error e = { 0 };
    int rc = gait_fgdi_parse(text, strlen(text), "bad.csv", &t, &e);
    if (rc != code)
        fail_msg("expected %d, got %d (%s) for: %.80s", code, rc, e.msg, text);
    assert_ptr_equal(t, sentinel);
    if (where && !strstr(e.msg, where))
        fail_msg("message '%s' does not name '%s'", e.msg, where);
}

static char *table_with(const char *bad_row)
{
    buf b = { 0 };
    header(&b, 0);
    row(&b, 0, 1, "S", "T", "L", "KneeAngles", 2, "1", 0.0, NULL);
    put(&b, "%s", bad_row);
    return b.p;
}

static void test_malformed(void **state)
{
    (void)state;
    expect("", GAIT_ENODATA, "bad.csv");
    expect("\n  \n", GAIT_ENODATA, "bad.csv");
    expect("SubjectStudyID,Side\n1,L\n", GAIT_EFORMAT, "bad.csv:1: header: no column SessionName");
    expect("\"SubjectStudyID,Side\n", GAIT_EFORMAT, "unterminated quote");
    {
        buf b = { 0 };
        header(&b, 0);
        row(&b, 0, 1, "S", "T", "L", "HipAngles", 1, "1", 0.0, NULL); /* frontal only */
        expect(b.p, GAIT_ENODATA, "no sagittal");
        free(b.p);
    }
    struct {
        const char *cell, *side, *subject;
        int dim;
        const char *msg;
    } cases[] = {
        { "abc", "L", "2", 2, "bad.csv:3: GCpc_50: not a number" },
        { "400", "L", "2", 2, "bad.csv:3: GCpc_50: not an angle" },
        { "inf", "L", "2", 2, "bad.csv:3: GCpc_50" },
        { NULL, "X", "2", 2, "bad.csv:3: Side is not L or R" },
        { NULL, "L", "two", 2, "bad.csv:3: SubjectStudyID is not an integer" },
        { NULL, "L", "1.5", 2, "bad.csv:3: SubjectStudyID" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        buf r = { 0 };
        put(&r, "%s,G,1,S,T,%s,KneeAngles,%d,1", cases[i].subject, cases[i].side, cases[i].dim);
        for (int p = 0; p <= 100; p++)
            put(&r, ",%s", p == 50 && cases[i].cell ? cases[i].cell : "1.0");
        put(&r, "\n");
        char *t = table_with(r.p);
        expect(t, GAIT_EFORMAT, cases[i].msg);
        free(t);
        free(r.p);
    }
    /* too few fields; a second knee row for the stride of line 2 */
    char *t = table_with("1,G,1,S,T,L,KneeAngles,2,1,0.5\n");
    expect(t, GAIT_EFORMAT, "bad.csv:3: 10 fields, the header has 110");
    free(t);
    buf r = { 0 };
    row(&r, 0, 1, "S", "T", "L", "KneeAngles", 2, "1", 0.0, NULL);
    t = table_with(r.p);
    expect(t, GAIT_EFORMAT, "bad.csv:3: a second KneeAngles row for the stride of line 2");
    free(t);
    free(r.p);
    /* arguments; a file that is not there */
    gait_fgdi *o = NULL;
    gait_error e;
    assert_int_equal(gait_fgdi_parse(NULL, 4, "x", &o, &e), GAIT_EINVAL);
    assert_int_equal(gait_fgdi_parse("", 0, "x", NULL, &e), GAIT_EINVAL);
    assert_int_equal(gait_fgdi_read("/nonexistent/fgdi.csv", &o, &e), GAIT_EIO);
    assert_non_null(strstr(e.msg, "/nonexistent/fgdi.csv"));
    assert_null(o);
}

/* Many strides (the key table grows and rehashes), read from a file. */
static void test_many(void **state)
{
    (void)state;
    buf b = { 0 };
    header(&b, 0);
    enum { N = 3000 };
    for (int i = 0; i < N; i++) {
        char sid[16];
        snprintf(sid, sizeof sid, "%d", i % 7);
        row(&b, 0, 1 + i / 14, "S", i % 2 ? "Ta" : "Tb", i % 14 < 7 ? "L" : "R", "KneeAngles", 2,
            sid, (double)(i % 300), NULL);
    }
    const char *path = iotest_write("many.csv", b.p, b.n);
    gait_fgdi *t = NULL;
    gait_error e;
    int rc = gait_fgdi_read(path, &t, &e);
    if (rc)
        fail_msg("%s", e.msg);
    assert_int_equal(gait_fgdi_n(t), N);
    for (size_t i = 0; i < N; i += 97)
        assert_true(fabs(gait_fgdi_get(t, i)->curves[2][0] - (double)(i % 300)) < 1e-9);
    gait_fgdi_free(t);
    free(b.p);
    iotest_cleanup();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_read),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_many),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
