/* FGDI stride tables (gait/fgdi.h) on synthetic text: columns found by
 * name, quoted fields, strides keyed by subject, session, trial, side and
 * stride id, other variables and axes skipped, empty and NaN cells; every
 * malformed table an error that names the file and line, the output
 * untouched. The side tables (walker -> deviating side) alike. */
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
        /* SessionID: the table's column (1 in every row here), "" without one */
        assert_string_equal(l->session_id, shuffled ? "" : "1");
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

/* A spreadsheet's byte order mark before the header. */
static void test_bom(void **state)
{
    (void)state;
    buf b = { 0 };
    put(&b, "\xEF\xBB\xBF");
    header(&b, 0);
    row(&b, 0, 5, "S", "T", "R", "HipAngles", 2, "1", 3.0, NULL);
    gait_fgdi *t = NULL;
    gait_error e = { 0 };
    if (gait_fgdi_parse(b.p, b.n, "bom.csv", &t, &e))
        fail_msg("%s", e.msg);
    assert_int_equal(gait_fgdi_n(t), 1);
    assert_int_equal(gait_fgdi_get(t, 0)->subject, 5);
    gait_fgdi_free(t);
    free(b.p);
}

/* The side tables of the FGDI repository's layouts: the amputees'
 * (Amp_Info.csv: one "side" column) and the Parkinson's patients'
 * (PDGinfo.csv: a BOM, quoted fields with commas, ON and OFF asymmetry
 * columns, trailing blank rows). */
static void test_sides(void **state)
{
    (void)state;
    static const char amp[] =
        "Subject Code,Age(yrs),Gender,Mass(kg),Height(m),Amputation side,Etiology,Hand-rails?\n"
        "TF01,26,Male,64.9,1.78,Right,Traumatic,No\n"
        "TF02,79,Male,126.1,1.75,Right,Infection,\"Yes, All\"\n"
        "TF05,72,Male,79.4,1.65,left,Traumatic,No\n"
        "TF06,60,Male,86.6,1.7,Bilateral,Dysvascular,No\n"
        "TF07,49,Male,102.1,1.91\n";
    gait_fgdi_sides *t = NULL;
    gait_error e = { 0 };
    if (gait_fgdi_sides_parse(amp, sizeof amp - 1, "amp.csv", NULL, &t, &e))
        fail_msg("%s", e.msg);
    assert_int_equal(gait_fgdi_sides_n(t), 5);
    assert_int_equal(gait_fgdi_sides_lookup(t, "TF01"), 1);
    assert_int_equal(gait_fgdi_sides_lookup(t, "tf02"), 1); /* case-insensitive */
    assert_int_equal(gait_fgdi_sides_lookup(t, "TF05"), 0);
    assert_int_equal(gait_fgdi_sides_lookup(t, "TF05_visit2"), 0); /* up to the last '_' */
    assert_int_equal(gait_fgdi_sides_lookup(t, "TF06"), -1);       /* not a side */
    assert_int_equal(gait_fgdi_sides_lookup(t, "TF07"), -1);       /* a short row */
    assert_int_equal(gait_fgdi_sides_lookup(t, "TF99"), -1);
    assert_int_equal(gait_fgdi_sides_lookup(t, ""), -1);
    assert_int_equal(gait_fgdi_sides_lookup(t, NULL), -1);
    assert_int_equal(gait_fgdi_sides_lookup(NULL, "TF01"), -1);
    gait_fgdi_sides_free(t);

    static const char pd[] =
        "\xEF\xBB\xBFID,Gender,\"Other disease (cardiovascular, bone, etc.)\",ON - UPDRS-III asymmetry,"
        "ON - MoCA,OFF - UPDRS-III asymmetry,FGDI\n"
        "SUB01,M,\"Muscle, respiratory\",Left,27,Right,0.53\n"
        "SUB02,F,No,Right,30,-,0.62\n"
        "SUB03,F,No,Undetermined,30,L,0.62\n"
        "   \n"
        ",,,,,,\n";
    t = NULL;
    if (gait_fgdi_sides_parse(pd, sizeof pd - 1, "pd.csv", NULL, &t, &e))
        fail_msg("%s", e.msg);
    assert_int_equal(gait_fgdi_sides_n(t), 3);
    /* two side columns: the session's own by its suffix */
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB01_on"), 0);
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB01_off"), 1);
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB01_OFF"), 1);
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB02_on"), 1);
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB02_off"), -1);
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB03_off"), 0);
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB01"), -1);      /* which column? */
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB01_mid"), -1);  /* no column begins so */
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB01_o"), -1);    /* both do */
    gait_fgdi_sides_free(t);
    /* a named column, whatever the session */
    t = NULL;
    if (gait_fgdi_sides_parse(pd, sizeof pd - 1, "pd.csv", "off - updrs-iii asymmetry", &t, &e))
        fail_msg("%s", e.msg);
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB01_on"), 1);
    assert_int_equal(gait_fgdi_sides_lookup(t, "SUB01"), 1);
    gait_fgdi_sides_free(t);
    /* from a file */
    const char *path = iotest_write("amp.csv", amp, sizeof amp - 1);
    t = NULL;
    if (gait_fgdi_sides_read(path, "Amputation side", &t, &e))
        fail_msg("%s", e.msg);
    assert_int_equal(gait_fgdi_sides_lookup(t, "TF05"), 0);
    gait_fgdi_sides_free(t);
    gait_fgdi_sides_free(NULL);
    assert_int_equal(gait_fgdi_sides_n(NULL), 0);
    iotest_cleanup();
}

static void expect_sides(const char *text, const char *column, int code, const char *where)
{
    gait_fgdi_sides *sentinel = (gait_fgdi_sides *)&sentinel, *t = sentinel;
    gait_error e = { 0 };
    int rc = gait_fgdi_sides_parse(text, strlen(text), "s.csv", column, &t, &e);
    if (rc != code)
        fail_msg("expected %d, got %d (%s) for: %.80s", code, rc, e.msg, text);
    assert_ptr_equal(t, sentinel);
    if (where && !strstr(e.msg, where))
        fail_msg("message '%s' does not name '%s'", e.msg, where);
}

static void test_sides_malformed(void **state)
{
    (void)state;
    expect_sides("", NULL, GAIT_ENODATA, "s.csv: empty file");
    expect_sides("ID\nTF01\n", NULL, GAIT_EFORMAT, "s.csv:1: header: a key column and a side");
    expect_sides("ID,Age\nTF01,3\n", NULL, GAIT_EFORMAT, "no column whose name holds 'side'");
    expect_sides("ID,Side\nTF01,L\n", "Limb", GAIT_EFORMAT, "s.csv:1: header: no column 'Limb'");
    expect_sides("ID,Side,side\nTF01,L,R\n", "side", GAIT_EFORMAT, "named twice");
    expect_sides("ID,s1 side,s2 side,s3 side,s4 side,s5 side,s6 side,s7 side,s8 side,s9 side\n"
                 "TF01,L,L,L,L,L,L,L,L,L\n", NULL, GAIT_EFORMAT, "more than 8 columns");
    expect_sides("ID,Side\n,L\n\n", NULL, GAIT_ENODATA, "s.csv: no walker");
    expect_sides("ID,Side\nTF01,L\nTF02,R\ntf01,R\n", NULL, GAIT_EFORMAT,
                 "s.csv:4: walker 'tf01' again (line 2)");
    expect_sides("ID,Side\nTF01,\"L\n", NULL, GAIT_EFORMAT, "s.csv:2: unterminated quote");
    expect_sides("\"ID,Side\n", NULL, GAIT_EFORMAT, "s.csv:1: header: unterminated quote");
    gait_fgdi_sides *o = NULL;
    gait_error e;
    assert_int_equal(gait_fgdi_sides_parse(NULL, 3, "x", NULL, &o, &e), GAIT_EINVAL);
    assert_int_equal(gait_fgdi_sides_parse("", 0, "x", NULL, NULL, &e), GAIT_EINVAL);
    assert_int_equal(gait_fgdi_sides_read("/nonexistent/sides.csv", NULL, &o, &e), GAIT_EIO);
    assert_non_null(strstr(e.msg, "/nonexistent/sides.csv"));
    assert_null(o);
    /* the row cap */
    buf b = { 0 };
    put(&b, "ID,Side\n");
    for (unsigned i = 0; i <= GAIT_FGDI_MAX_SIDE_ROWS; i++)
        put(&b, "W%u,L\n", i);
    expect_sides(b.p, NULL, GAIT_ERANGE, "more than 10000 walkers");
    free(b.p);
    /* a full table with keys repeated out of order: the first repeating row
     * in file order is named, with its earlier row, as a plain scan of the
     * rows before each one finds it (the reader sorts) */
    for (int pass = 0; pass < 2; pass++) {
        buf d = { 0 };
        put(&d, "ID,Side\n");
        unsigned n = GAIT_FGDI_MAX_SIDE_ROWS, key[GAIT_FGDI_MAX_SIDE_ROWS];
        for (unsigned i = 0; i < n; i++) {
            key[i] = (i * 7919u) % 100003u; /* distinct */
            if (i == 9000)
                key[i] = key[pass ? 8999 : 17];
            if (i == 9500)
                key[i] = key[3]; /* a later repeat of an earlier key */
            put(&d, "w%u,%s\n", key[i], i % 2 ? "L" : "R");
        }
        unsigned rep = 0, of = 0;
        for (unsigned i = 0; i < n && !rep; i++)
            for (unsigned j = 0; j < i; j++)
                if (key[j] == key[i]) {
                    rep = i;
                    of = j;
                    break;
                }
        char want[96];
        snprintf(want, sizeof want, "s.csv:%u: walker 'w%u' again (line %u)", rep + 2, key[rep], of + 2);
        expect_sides(d.p, NULL, GAIT_EFORMAT, want);
        free(d.p);
    }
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
        cmocka_unit_test(test_bom),
        cmocka_unit_test(test_sides),
        cmocka_unit_test(test_sides_malformed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
