/* Unit tests of the C3D reader and writer on synthetic files made by an
 * independent builder (c3dbuild.c): every parameter type, locked records,
 * the three processor formats, integer and float storage, scales, invalid
 * samples, events, force plates of types 2, 3 and 4, truncated and absurd
 * files, and a writer -> reader round trip. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "c3dbuild.h"
#include "gait/c3d.h"
#include "gait/io.h"
#include "io/c3d_internal.h"
#include "iotest.h"
#include "testutil.h"

#define NEAR(a, b, tol) assert_true(fabs((double)(a) - (double)(b)) <= (tol))

/* ---- DEC floats ---- */

static void test_vax_known_values(void **state)
{
    (void)state;
    /* VAX F_floating reference encodings (longword as stored, bytes in
     * file order): 1.0 = 00004080 -> 80 40 00 00; 0.5 -> 00 40 00 00;
     * -2.0 -> 00 c1 00 00; 0.38 as written by the c3d.org DEC sample
     * (dec_int.c3d header event 1) -> c2 3f 5c 8f. */
    static const unsigned char one[4] = { 0x80, 0x40, 0, 0 }, half[4] = { 0, 0x40, 0, 0 },
                               m2[4] = { 0, 0xc1, 0, 0 }, e038[4] = { 0xc2, 0x3f, 0x5c, 0x8f },
                               zero[4] = { 0, 0, 0, 0 };
    assert_true(gait_c3d_vax_to_double(one) == 1.0);
    assert_true(gait_c3d_vax_to_double(half) == 0.5);
    assert_true(gait_c3d_vax_to_double(m2) == -2.0);
    NEAR(gait_c3d_vax_to_double(e038), 0.38, 1e-7);
    assert_true(gait_c3d_vax_to_double(zero) == 0.0);
    /* VAX can hold 1.7e38, above IEEE float's largest finite: no overflow */
    static const unsigned char big[4] = { 0xff, 0x7f, 0xff, 0xff };
    assert_true(isfinite(gait_c3d_vax_to_double(big)) && gait_c3d_vax_to_double(big) > 1.7e38);
    /* builder (IEEE x 4, halves swapped) and library agree; library encoder
     * round-trips */
    unsigned long long s = 12345;
    for (int i = 0; i < 2000; i++) {
        double v = gait_test_rand(&s, -1e5, 1e5);
        unsigned char b[4];
        cb_vax(v, b);
        double back = gait_c3d_vax_to_double(b);
        assert_true(fabs(back - (double)(float)v) <= 1e-7 * fabs(v));
        unsigned char c[4];
        gait_c3d_double_to_vax(v, c);
        assert_true(fabs(gait_c3d_vax_to_double(c) - v) <= 1e-7 * fabs(v));
    }
}

/* ---- a small complete file ---- */

#define NF 3
#define FIRST 3
#define RATE 50.0

/* point p, frame f, axis k in mm */
static double pval(int p, int f, int k) { return 100.0 * (k + 1) + 10.0 * p + f + 0.5; }
/* raw analog value */
static double araw(int f, int s, int ch) { return 100.0 * f + 10.0 * s + ch; }

static const double an_scale[2] = { 0.5, 2.0 }, gen_scale = 0.1;
/* Offsets: signed files { 10, -3 }; unsigned files { 32768, 10 }, the first
 * written as the int16 -32768 (an unsigned word stored in a signed field). */
static double an_off(int unsigned_fmt, int ch)
{
    static const double s[2] = { 10, -3 }, u[2] = { 32768, 10 };
    return unsigned_fmt ? u[ch] : s[ch];
}

static void build_basic(cb *b, int proc, int is_float, int unsigned_fmt)
{
    cb_init(b, proc);
    double scale = is_float ? -0.1 : 0.1;
    cb_header(b, 2, 4, FIRST, FIRST + NF - 1, scale, 2, RATE);
    cb_params_begin(b);
    cb_group(b, "POINT", 1, 0, "points");
    cb_param_i16(b, "USED", 1, 2);
    cb_param_f32(b, "SCALE", 1, scale);
    cb_param_f32(b, "RATE", 1, RATE);
    cb_param_str(b, "UNITS", 1, "mm");
    const char *l1[] = { "LHEE" }, *l2[] = { "RHEE" };
    cb_param_strs(b, "LABELS", 1, 8, 1, l1);
    cb_param_strs(b, "LABELS2", 1, 8, 1, l2);
    cb_param_str(b, "Y_SCREEN", 1, "+Y");
    /* the ANALOG group comes after its parameters: ids resolve at the end */
    cb_param_i16(b, "USED", 2, 2);
    double sc[2] = { an_scale[0], an_scale[1] };
    double of[2] = { unsigned_fmt ? -32768 : an_off(0, 0), an_off(unsigned_fmt, 1) };
    int d2[1] = { 2 };
    cb_param(b, "SCALE", 2, 0, 4, 1, d2, sc, "");
    cb_param(b, "OFFSET", 2, 0, 2, 1, d2, of, "");
    cb_param_f32(b, "GEN_SCALE", 2, gen_scale);
    const char *al[] = { "EMG1", "FZ" }, *au[] = { "V", "N" };
    cb_param_strs(b, "LABELS", 2, 4, 2, al);
    cb_param_strs(b, "UNITS", 2, 2, 2, au);
    if (unsigned_fmt)
        cb_param_str(b, "FORMAT", 2, "UNSIGNED");
    cb_group(b, "ANALOG", 2, 0, "analog");
    cb_group(b, "EVENT", 3, 0, "");
    cb_param_i16(b, "USED", 3, 2);
    const char *el[] = { "Foot Strike", "Foot Off" }, *ec[] = { "Left", "Right" };
    cb_param_strs(b, "LABELS", 3, 16, 2, el);
    cb_param_strs(b, "CONTEXTS", 3, 8, 2, ec);
    double tm[4] = { 0, 0.04 + 0.02, 0, 0.04 + 0.04 }; /* first frame 3 at 50 Hz is 0.04 s */
    int dt[2] = { 2, 2 };
    cb_param(b, "TIMES", 3, 0, 4, 2, dt, tm, "");
    /* every type, locked flags, a multi-dimensional array */
    cb_group(b, "TEST", 5, 1, "locked group");
    double by[3] = { -5, 7, 100 };
    int d3[1] = { 3 };
    cb_param(b, "BYTES", 5, 0, 1, 1, d3, by, "bytes");
    double i3[12];
    for (int i = 0; i < 12; i++)
        i3[i] = i * 100 - 500;
    int d232[3] = { 2, 3, 2 };
    cb_param(b, "INTS", 5, 1, 2, 3, d232, i3, "locked int16");
    cb_param_f32(b, "FLOAT", 5, 3.25);
    const char *ss[] = { "ABCD", "EF" };
    cb_param_strs(b, "STRINGS", 5, 4, 2, ss);
    cb_params_end(b);
    for (int f = 0; f < NF; f++) {
        for (int p = 0; p < 2; p++) {
            int invalid = (p == 1 && f == 1);
            for (int k = 0; k < 3; k++) {
                double v = invalid ? 0.0 : pval(p, f, k);
                if (is_float)
                    cb_f32(b, v);
                else
                    cb_i16(b, (int)lround(v / 0.1));
            }
            /* residual word: 2 cameras (high byte), residual 5 x scale */
            if (is_float)
                cb_f32(b, invalid ? -1.0 : 0x0305);
            else
                cb_i16(b, invalid ? -1 : 0x0305);
        }
        for (int s = 0; s < 2; s++)
            for (int ch = 0; ch < 2; ch++) {
                double r = araw(f, s, ch);
                if (is_float)
                    cb_f32(b, r);
                else
                    cb_i16(b, unsigned_fmt ? (int)r + 40000 : (int)r);
            }
    }
    cb_pad(b);
}

static void check_basic(const unsigned char *buf, size_t len, int is_float, int unsigned_fmt)
{
    gait_trial *t = NULL;
    gait_error e = { 0 };
    int rc = gait_c3d_read_mem(buf, len, "basic.c3d", &t, &e);
    if (rc)
        fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(gait_trial_n_frames(t), NF);
    assert_int_equal(gait_trial_n_points(t), 2);
    assert_string_equal(gait_trial_label(t, 0), "LHEE");
    assert_string_equal(gait_trial_label(t, 1), "RHEE"); /* from POINT:LABELS2 */
    NEAR(gait_trial_rate(t), RATE, 0);
    NEAR(gait_trial_start_time(t), (FIRST - 1) / RATE, 1e-12);
    int sign;
    assert_int_equal(gait_trial_up_axis(t, &sign), 1);
    double tol = is_float ? 1e-7 : 0.05e-3; /* mm -> m, int: half the scale */
    for (int f = 0; f < NF; f++)
        for (int p = 0; p < 2; p++) {
            const double *q = gait_trial_point(t, (size_t)f, (size_t)p);
            if (p == 1 && f == 1) {
                assert_true(isnan(q[0]) && isnan(q[1]) && isnan(q[2]));
                continue;
            }
            for (int k = 0; k < 3; k++)
                NEAR(q[k], pval(p, f, k) * 1e-3, tol);
        }
    assert_int_equal(gait_trial_n_analog(t), 2);
    assert_int_equal(gait_trial_analog_per_frame(t), 2);
    assert_string_equal(gait_trial_analog_label(t, 1), "FZ");
    assert_string_equal(gait_trial_analog_unit(t, 1), "N");
    const double *an = gait_trial_analog_const(t);
    for (int f = 0; f < NF; f++)
        for (int s = 0; s < 2; s++)
            for (int ch = 0; ch < 2; ch++) {
                double raw = araw(f, s, ch) + (unsigned_fmt ? 40000 : 0);
                double want = (raw - an_off(unsigned_fmt, ch)) * an_scale[ch] * gen_scale;
                NEAR(an[(f * 2 + s) * 2 + ch], want, 1e-4 * fabs(want) + 1e-9);
            }
    assert_int_equal(gait_trial_n_events(t), 2);
    const gait_event *e0 = gait_trial_event(t, 0), *e1 = gait_trial_event(t, 1);
    assert_int_equal(e0->kind, GAIT_EVENT_HEEL_STRIKE);
    assert_int_equal(e0->side, GAIT_SIDE_LEFT);
    NEAR(e0->time_s, 0.02, 1e-6);
    assert_int_equal(e1->kind, GAIT_EVENT_TOE_OFF);
    assert_int_equal(e1->side, GAIT_SIDE_RIGHT);
    NEAR(e1->time_s, 0.04, 1e-6);
    gait_trial_free(t);

    /* parameters */
    gait_c3d *c = NULL;
    assert_int_equal(gait_c3d_parse_mem(buf, len, "basic.c3d", &c, &e), 0);
    int p = gait_c3d_find(c, "test", "bytes");
    assert_true(p >= 0);
    gait_c3d_param_info in;
    assert_int_equal(gait_c3d_param_info_at(c, (size_t)p, &in), 0);
    assert_int_equal(in.type, GAIT_C3D_BYTE);
    assert_string_equal(in.description, "bytes");
    assert_true(gait_c3d_number(c, p, 0) == -5 && gait_c3d_number(c, p, 2) == 100);
    assert_true(isnan(gait_c3d_number(c, p, 3)));
    p = gait_c3d_find(c, "TEST", "INTS");
    gait_c3d_param_info_at(c, (size_t)p, &in);
    assert_int_equal(in.type, GAIT_C3D_INT16);
    assert_int_equal(in.n_dims, 3);
    assert_int_equal(in.n_elems, 12);
    assert_true(in.locked);
    for (int i = 0; i < 12; i++)
        assert_true(gait_c3d_number(c, p, (size_t)i) == i * 100 - 500);
    p = gait_c3d_find(c, "TEST", "FLOAT");
    assert_true(gait_c3d_number(c, p, 0) == 3.25);
    p = gait_c3d_find(c, "TEST", "STRINGS");
    assert_int_equal(gait_c3d_n_strings(c, p), 2);
    char s[16];
    gait_c3d_string(c, p, 1, s, sizeof s);
    assert_string_equal(s, "EF");
    int found_locked_group = 0;
    for (size_t g = 0; g < gait_c3d_n_groups(c); g++) {
        const char *nm;
        int lk;
        gait_c3d_group_at(c, g, &nm, NULL, &lk);
        if (!strcmp(nm, "TEST"))
            found_locked_group = lk;
    }
    assert_true(found_locked_group);
    p = gait_c3d_find(c, "ANALOG", "SCALE"); /* group defined after it */
    assert_true(p >= 0);
    (void)is_float;
    gait_c3d_free(c);
}

static void test_processors_and_storage(void **state)
{
    (void)state;
    static const int procs[3] = { GAIT_C3D_INTEL, GAIT_C3D_DEC, GAIT_C3D_MIPS };
    for (int i = 0; i < 3; i++)
        for (int fl = 0; fl < 2; fl++) {
            cb b;
            build_basic(&b, procs[i], fl, 0);
            gait_c3d *c = NULL;
            gait_error e = { 0 };
            assert_int_equal(gait_c3d_parse_mem(b.p, b.n, "x", &c, &e), 0);
            assert_int_equal(gait_c3d_processor(c), procs[i]);
            gait_c3d_free(c);
            check_basic(b.p, b.n, fl, 0);
            cb_free(&b);
        }
    cb b;
    build_basic(&b, GAIT_C3D_INTEL, 0, 1); /* ANALOG:FORMAT UNSIGNED */
    check_basic(b.p, b.n, 0, 1);
    cb_free(&b);
}

/* The subject's mass and height as Plug-in Gait stores them (PROCESSING:
 * Bodymass in kg, Height in mm), on every processor; implausible values
 * and an absent group are NaN. */
static void test_subject(void **state)
{
    (void)state;
    static const int procs[3] = { GAIT_C3D_INTEL, GAIT_C3D_DEC, GAIT_C3D_MIPS };
    for (int i = 0; i < 4; i++) {
        cb b;
        cb_init(&b, procs[i % 3]);
        cb_header(&b, 0, 0, 1, 1, -1.0, 0, RATE);
        cb_params_begin(&b);
        cb_group(&b, "POINT", 1, 0, "points");
        cb_param_i16(&b, "USED", 1, 0);
        cb_param_f32(&b, "SCALE", 1, -1.0);
        cb_param_f32(&b, "RATE", 1, RATE);
        cb_group(&b, "PROCESSING", 2, 0, "the lab's model");
        cb_param_f32(&b, "Bodymass", 2, i < 3 ? 78.5 : 5.0);
        cb_param_f32(&b, "Height", 2, i < 3 ? 1812.0 : 1.62);
        cb_params_end(&b);
        gait_c3d *c = NULL;
        gait_error e = { 0 };
        assert_int_equal(gait_c3d_parse_mem(b.p, b.n, "s", &c, &e), 0);
        double m, h;
        gait_c3d_subject(c, &m, &h);
        if (i < 3) {
            assert_true(fabs(m - 78.5) < 1e-4);
            assert_true(fabs(h - 1.812) < 1e-6);
        } else {
            assert_true(isnan(m)); /* 5 kg */
            assert_true(fabs(h - 1.62) < 1e-6); /* already metres */
        }
        gait_c3d_subject(c, NULL, &h);
        gait_c3d_free(c);
        /* the trial carries the same, read once with it */
        gait_trial *t = NULL;
        assert_int_equal(gait_c3d_read_mem(b.p, b.n, "s", &t, &e), 0);
        double tm, th;
        gait_trial_subject(t, &tm, &th);
        assert_true(i < 3 ? fabs(tm - 78.5) < 1e-4 : isnan(tm));
        assert_true(fabs(th - (i < 3 ? 1.812 : 1.62)) < 1e-6);
        gait_trial_free(t);
        cb_free(&b);
    }
    cb b;
    build_basic(&b, GAIT_C3D_INTEL, 0, 0); /* no PROCESSING group */
    gait_c3d *c = NULL;
    gait_error e = { 0 };
    assert_int_equal(gait_c3d_parse_mem(b.p, b.n, "x", &c, &e), 0);
    double m = 0, h = 0;
    gait_c3d_subject(c, &m, &h);
    assert_true(isnan(m) && isnan(h));
    gait_c3d_subject(NULL, &m, &h);
    assert_true(isnan(m) && isnan(h));
    gait_c3d_free(c);
    cb_free(&b);
}

static void test_malformed(void **state)
{
    (void)state;
    cb b;
    build_basic(&b, GAIT_C3D_INTEL, 0, 0);
    gait_trial *t = NULL;
    gait_error e = { 0 };
    /* every truncation: an error (or, inside the final padding, success),
     * never a crash (ASan build) */
    size_t fails = 0;
    for (size_t n = 0; n < b.n; n += (n < 1100 ? 1 : 7)) {
        int rc = gait_c3d_read_mem(b.p, n, "cut.c3d", &t, &e);
        if (rc == 0) {
            gait_trial_free(t);
            t = NULL;
        } else {
            assert_true(rc < 0);
            assert_non_null(strstr(e.msg, "cut.c3d"));
            fails++;
        }
    }
    assert_true(fails > 500);
    assert_int_equal(gait_c3d_read_mem(b.p, 0, "empty.c3d", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "empty"));
    unsigned char *m = malloc(b.n);
    /* not a C3D key */
    memcpy(m, b.p, b.n);
    m[1] = 0x51;
    assert_int_equal(gait_c3d_read_mem(m, b.n, "k.c3d", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "byte 2"));
    /* processor type 90 */
    memcpy(m, b.p, b.n);
    m[512 + 3] = 90;
    assert_int_equal(gait_c3d_read_mem(m, b.n, "p.c3d", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "processor"));
    /* absurd point count */
    memcpy(m, b.p, b.n);
    m[2] = 0xff;
    m[3] = 0x7f;
    assert_int_equal(gait_c3d_read_mem(m, b.n, "n.c3d", &t, &e), GAIT_ERANGE);
    /* frames beyond the end of the file */
    memcpy(m, b.p, b.n);
    m[8] = 0x60;
    m[9] = 0xea; /* last frame 60000 */
    assert_int_equal(gait_c3d_read_mem(m, b.n, "f.c3d", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "data section"));
    /* parameter section beyond the file */
    memcpy(m, b.p, b.n);
    m[0] = 200;
    assert_int_equal(gait_c3d_read_mem(m, b.n, "s.c3d", &t, &e), GAIT_EFORMAT);
    /* a parameter whose dimensions run past the section: find POINT:UNITS
     * (type -1, 1 dim) and make its dimension 255 in a 1-block section */
    memcpy(m, b.p, b.n);
    for (size_t i = 512 + 4; i + 8 < 1024; i++)
        if (!memcmp(m + i, "UNITS", 5) && m[i + 7] == 0xff) {
            m[i + 9] = 255; /* dims[0]: 255 chars */
            m[512 + 2] = 1;
            m[16] = 0; /* data block unknown: only the declared section counts */
            break;
        }
    int rc = gait_c3d_read_mem(m, b.n, "d.c3d", &t, &e);
    assert_true(rc < 0);
    /* byte flips anywhere: no crash, errors carry the name */
    unsigned long long s = 99;
    for (int it = 0; it < 3000; it++) {
        memcpy(m, b.p, b.n);
        for (int k = 0; k < 4; k++) {
            size_t pos = (size_t)gait_test_rand(&s, 0, (double)b.n);
            m[pos] = (unsigned char)gait_test_rand(&s, 0, 256);
        }
        rc = gait_c3d_read_mem(m, b.n, "flip.c3d", &t, &e);
        if (rc == 0) {
            gait_trial_free(t);
            t = NULL;
        } else
            assert_non_null(strstr(e.msg, "flip.c3d"));
    }
    free(m);
    cb_free(&b);
}

/* ---- force plates ---- */

/* plate 600 x 400 mm, c1 (600,0,0) c2 (0,0,0) c3 (0,400,0) c4 (600,400,0):
 * plate x = lab X, y = -Y, z = -Z (down, as AMTI) */
static const double corners_mm[12] = { 600, 0, 0, 0, 0, 0, 0, 400, 0, 600, 400, 0 };

static void build_plate(cb *b, int type)
{
    cb_init(b, GAIT_C3D_INTEL);
    int nch = type == 3 ? 8 : 6;
    cb_header(b, 0, nch, 1, 1, -1.0, 1, 100.0);
    cb_params_begin(b);
    cb_group(b, "POINT", 1, 0, "");
    cb_param_i16(b, "USED", 1, 0);
    cb_param_f32(b, "SCALE", 1, -1.0);
    cb_param_f32(b, "RATE", 1, 100.0);
    cb_param_str(b, "UNITS", 1, "mm");
    cb_param_str(b, "Y_SCREEN", 1, "+Z");
    cb_group(b, "ANALOG", 2, 0, "");
    cb_param_i16(b, "USED", 2, nch);
    cb_param_f32(b, "GEN_SCALE", 2, 1.0);
    cb_param_f32(b, "RATE", 2, 100.0);
    cb_group(b, "FORCE_PLATFORM", 3, 0, "");
    cb_param_i16(b, "USED", 3, 1);
    double ty = type;
    int d1[1] = { 1 };
    cb_param(b, "TYPE", 3, 0, 2, 1, d1, &ty, "");
    int dc[3] = { 3, 4, 1 };
    cb_param(b, "CORNERS", 3, 0, 4, 3, dc, corners_mm, "");
    double org[3] = { 0, 0, 40 };
    if (type == 3) {
        org[0] = 210;
        org[1] = 130;
        org[2] = 45;
    }
    int d31[2] = { 3, 1 };
    cb_param(b, "ORIGIN", 3, 0, 4, 2, d31, org, "");
    double chn[8] = { 1, 2, 3, 4, 5, 6, 7, 8 };
    int dch[2] = { nch, 1 };
    cb_param(b, "CHANNEL", 3, 0, 2, 2, dch, chn, "");
    if (type == 4) {
        double cal[36] = { 0 };
        for (int i = 0; i < 6; i++)
            cal[i * 6 + i] = 2.0;
        cal[0 + 6 * 1] = 0.0;
        int d66[3] = { 6, 6, 1 };
        cb_param(b, "CAL_MATRIX", 3, 0, 4, 3, d66, cal, "");
    }
    cb_params_end(b);
    double v2[6] = { 10, 20, -700, 3000, -14000, 500 }; /* N, N mm at the sensor origin */
    if (type == 3) {
        /* equal vertical loads, no shear: COP at the centre, no moment */
        double k[8] = { 0, 0, 0, 0, -175, -175, -175, -175 };
        for (int i = 0; i < 8; i++)
            cb_f32(b, k[i]);
    } else
        for (int i = 0; i < 6; i++)
            cb_f32(b, type == 4 ? v2[i] / 2.0 : v2[i]);
    cb_pad(b);
}

static void test_plates(void **state)
{
    (void)state;
    for (int type = 2; type <= 4; type++) {
        cb b;
        build_plate(&b, type);
        gait_trial *t = NULL;
        gait_error e = { 0 };
        int rc = gait_c3d_read_mem(b.p, b.n, "plate.c3d", &t, &e);
        if (rc)
            fprintf(stderr, "%s\n", e.msg);
        assert_int_equal(rc, 0);
        assert_int_equal(gait_trial_n_plates(t), 1);
        assert_int_equal(gait_trial_plate_type(t, 0), type);
        const gait_force_sample *s = gait_trial_plate_const(t, 0);
        const double *cn = gait_trial_plate_corners_const(t, 0);
        NEAR(cn[9], 0.6, 1e-9);
        NEAR(cn[10], 0.4, 1e-9);
        if (type == 3) {
            NEAR(s->force[2], 700, 1e-9);
            NEAR(s->cop[0], 0.3, 1e-9);
            NEAR(s->cop[1], 0.2, 1e-9);
            NEAR(s->free_moment, 0, 1e-9);
        } else {
            /* Hand computation (see the derivation in the report): origin
             * (0, 0, 40) mm is taken as o = (0, 0, -0.04) m; M_s = M_o + F x o
             * = (2.2, -13.6, 0.5) N m; Px = -Ms_y/Fz = -0.0194286,
             * Py = Ms_x/Fz = -0.00314286; Tz = Ms_z - (Px Fy - Py Fx)
             * = 0.857143; lab: F = (10, -20, 700), COP = (0.3 + Px, 0.2 - Py,
             * 0), free moment about +Z = -Tz (plate z is down). */
            NEAR(s->force[0], 10, 1e-4);
            NEAR(s->force[1], -20, 1e-4);
            NEAR(s->force[2], 700, 1e-4);
            NEAR(s->cop[0], 0.3 - 13.6 / 700.0, 1e-6);
            NEAR(s->cop[1], 0.2 + 2.2 / 700.0, 1e-6);
            NEAR(s->cop[2], 0.0, 1e-9);
            NEAR(s->free_moment, -(0.5 + (13.6 / 700.0) * 20 - (2.2 / 700.0) * 10), 1e-5);
        }
        gait_trial_free(t);
        cb_free(&b);
    }
}

/* ---- writer round trip ---- */

static void test_roundtrip(void **state)
{
    (void)state;
    gait_trial *t = NULL;
    gait_error e = { 0 };
    size_t nf = 40, np = 5;
    assert_int_equal(gait_trial_create(&t, nf, np, 100.0, &e), 0);
    gait_trial_set_start_time(t, 0.25); /* first frame 26 */
    gait_trial_set_up_axis(t, 2, 1);
    unsigned long long s = 7;
    double *x = gait_trial_xyz(t);
    for (size_t i = 0; i < nf * np * 3; i++)
        x[i] = gait_test_rand(&s, -2.0, 2.0);
    for (int k = 0; k < 3; k++)
        x[(7 * np + 2) * 3 + (size_t)k] = NAN;
    gait_trial_set_label(t, 0, "LASI", NULL);
    gait_trial_set_label(t, 4, "LKneeAngles", NULL);
    gait_trial_set_point_kind(t, 4, GAIT_POINT_ANGLE);
    for (size_t f = 0; f < nf; f++)
        x[(f * np + 4) * 3] = 45.0 + (double)f; /* degrees, not scaled */
    assert_int_equal(gait_trial_set_analog(t, 2, 4, &e), 0);
    gait_trial_set_analog_label(t, 1, "EMG", "V", NULL);
    double *an = gait_trial_analog(t);
    for (size_t i = 0; i < nf * 4 * 2; i++)
        an[i] = gait_test_rand(&s, -5, 5);
    assert_int_equal(gait_trial_set_plates(t, 2, nf * 4, 400.0, &e), 0);
    for (size_t p = 0; p < 2; p++) {
        double *cn = gait_trial_plate_corners(t, p);
        for (int k = 0; k < 12; k++)
            cn[k] = corners_mm[k] * 1e-3 + (k % 3 == 0 ? 0.6 * (double)p : 0.0);
        gait_force_sample *fs = gait_trial_plate(t, p);
        for (size_t k = 0; k < nf * 4; k++) {
            fs[k].force[0] = gait_test_rand(&s, -50, 50);
            fs[k].force[1] = gait_test_rand(&s, -50, 50);
            fs[k].force[2] = k < 20 ? 2.0 : gait_test_rand(&s, 100, 900);
            if (k >= 20) {
                fs[k].cop[0] = 0.1 + 0.6 * (double)p + gait_test_rand(&s, 0, 0.4);
                fs[k].cop[1] = 0.1 + gait_test_rand(&s, 0, 0.2);
                fs[k].cop[2] = 0.0;
                fs[k].free_moment = gait_test_rand(&s, -3, 3);
            }
        }
    }
    gait_event ev = { GAIT_EVENT_HEEL_STRIKE, GAIT_SIDE_RIGHT, 0.1, "Foot Strike" };
    gait_trial_add_event(t, &ev, NULL);
    gait_event ev2 = { GAIT_EVENT_TOE_OFF, GAIT_SIDE_LEFT, 0.31, "Foot Off" };
    gait_trial_add_event(t, &ev2, NULL);
    gait_trial_set_name(t, "synthetic");
    double m0, h0;
    gait_trial_subject(t, &m0, &h0);
    assert_true(isnan(m0) && isnan(h0)); /* unknown until set */
    gait_trial_set_subject(t, 81.25, 1.785);
    /* Plug-in Gait's measurements, as Nexus stores them (PROCESSING, mm) */
    gait_trial_measures ms, mr;
    gait_trial_measures_get(t, &ms);
    assert_true(isnan(ms.knee_width_m[0]) && isnan(ms.marker_diameter_m));
    ms.leg_length_m[0] = 0.860, ms.leg_length_m[1] = 0.865;
    ms.knee_width_m[0] = 0.102, ms.knee_width_m[1] = 0.1034;
    ms.ankle_width_m[0] = 0.0753; /* the right one unknown */
    ms.marker_diameter_m = 0.014;
    gait_trial_set_measures(t, &ms);

    const char *path = iotest_write("rt.c3d", "", 0);
    assert_int_equal(gait_c3d_write(path, t, &e), 0);
    gait_trial *r = NULL;
    int rc = gait_trial_read(path, &r, &e);
    if (rc)
        fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(gait_trial_n_frames(r), nf);
    assert_int_equal(gait_trial_n_points(r), np);
    NEAR(gait_trial_start_time(r), 0.25, 1e-9);
    assert_string_equal(gait_trial_label(r, 0), "LASI");
    assert_int_equal(gait_trial_point_kind(r, 4), GAIT_POINT_ANGLE);
    const double *y = gait_trial_xyz_const(r);
    for (size_t i = 0; i < nf * np * 3; i++) {
        if (isnan(x[i]))
            assert_true(isnan(y[i]));
        else
            NEAR(y[i], x[i], 1e-6 * fabs(x[i]) + 1e-9);
    }
    assert_int_equal(gait_trial_n_analog(r), 2 + 12); /* + 6 channels per plate */
    assert_string_equal(gait_trial_analog_label(r, 1), "EMG");
    assert_string_equal(gait_trial_analog_label(r, 2), "Fx1");
    const double *ra = gait_trial_analog_const(r);
    for (size_t k = 0; k < nf * 4; k++)
        for (size_t c = 0; c < 2; c++)
            NEAR(ra[k * 14 + c], an[k * 2 + c], 1e-6 * 5);
    assert_int_equal(gait_trial_n_plates(r), 2);
    NEAR(gait_trial_plate_rate(r), 400.0, 1e-9);
    for (size_t p = 0; p < 2; p++) {
        const gait_force_sample *a = gait_trial_plate_const(t, p), *b = gait_trial_plate_const(r, p);
        for (size_t k = 0; k < nf * 4; k++) {
            for (int i = 0; i < 3; i++)
                NEAR(b[k].force[i], a[k].force[i], 1e-4);
            if (k < 20) {
                assert_true(isnan(b[k].cop[0])); /* below 10 N */
                continue;
            }
            for (int i = 0; i < 3; i++)
                NEAR(b[k].cop[i], a[k].cop[i], 1e-6);
            NEAR(b[k].free_moment, a[k].free_moment, 1e-3);
        }
    }
    assert_int_equal(gait_trial_n_events(r), 2);
    assert_int_equal(gait_trial_event(r, 0)->kind, GAIT_EVENT_HEEL_STRIKE);
    assert_int_equal(gait_trial_event(r, 0)->side, GAIT_SIDE_RIGHT);
    NEAR(gait_trial_event(r, 1)->time_s, 0.31, 1e-5);
    double m1, h1;
    gait_trial_subject(r, &m1, &h1); /* PROCESSING:Bodymass and Height (mm) */
    NEAR(m1, 81.25, 1e-4);
    NEAR(h1, 1.785, 1e-6);
    gait_trial_measures_get(r, &mr);
    NEAR(mr.leg_length_m[0], 0.860, 1e-7);
    NEAR(mr.leg_length_m[1], 0.865, 1e-7);
    NEAR(mr.knee_width_m[0], 0.102, 1e-7);
    NEAR(mr.knee_width_m[1], 0.1034, 1e-7);
    NEAR(mr.ankle_width_m[0], 0.0753, 1e-7);
    assert_true(isnan(mr.ankle_width_m[1]));
    NEAR(mr.marker_diameter_m, 0.014, 1e-7);
    gait_trial *cl = NULL;
    assert_int_equal(gait_trial_clone(r, &cl, &e), 0);
    gait_trial_subject(cl, &m1, NULL);
    NEAR(m1, 81.25, 1e-4);
    gait_trial_measures_get(cl, &ms);
    NEAR(ms.knee_width_m[1], 0.1034, 1e-7);
    ms.knee_width_m[1] = 1.0; /* a metre-wide knee: implausible, NaN */
    gait_trial_set_measures(cl, &ms);
    gait_trial_measures_get(cl, &ms);
    assert_true(isnan(ms.knee_width_m[1]) && ms.knee_width_m[0] > 0.1);
    gait_trial_free(cl);
    gait_trial_set_subject(r, 5.0, 1.7); /* implausible mass: NaN */
    gait_trial_subject(r, &m1, &h1);
    assert_true(isnan(m1));
    NEAR(h1, 1.7, 1e-12);
    gait_trial_free(r);
    gait_trial_free(t);
    iotest_cleanup();
}

/* A plate's frame from its corners (gait_plate_frame): a plate turned 30
 * degrees about the vertical, its z down (the corners' quadrant order
 * seen from below), its centre; coincident or non-finite corners refused,
 * the outputs untouched. */
static void test_plate_frame(void **state)
{
    (void)state;
    const double a = 30.0 * M_PI / 180.0, hx = 0.3, hy = 0.2, c[3] = { 1.0, 2.0, 0.01 };
    /* the plate's axes in the lab: x = (cos a, sin a, 0), y = (sin a, -cos a, 0), z = (0, 0, -1) */
    const double X[3] = { cos(a), sin(a), 0 }, Y[3] = { sin(a), -cos(a), 0 };
    static const int q[4][2] = { { 1, 1 }, { -1, 1 }, { -1, -1 }, { 1, -1 } };
    double cn[12], R[9], t[3];
    for (int k = 0; k < 4; k++)
        for (int i = 0; i < 3; i++)
            cn[3 * k + i] = c[i] + q[k][0] * hx * X[i] + q[k][1] * hy * Y[i];
    assert_int_equal(gait_plate_frame(cn, R, t), GAIT_OK);
    for (int i = 0; i < 3; i++) {
        assert_true(fabs(R[3 * i] - X[i]) < 1e-12);
        assert_true(fabs(R[3 * i + 1] - Y[i]) < 1e-12);
        assert_true(fabs(R[3 * i + 2] - (i == 2 ? -1.0 : 0.0)) < 1e-12);
        assert_true(fabs(t[i] - c[i]) < 1e-12);
    }
    double R0[9] = { 7 }, t0[3] = { 7 };
    double bad[12];
    memcpy(bad, cn, sizeof bad);
    memcpy(bad + 3, bad, 3 * sizeof bad[0]); /* corner 2 on corner 1 */
    assert_int_equal(gait_plate_frame(bad, R0, t0), GAIT_EINVAL);
    memcpy(bad, cn, sizeof bad);
    bad[7] = NAN;
    assert_int_equal(gait_plate_frame(bad, R0, t0), GAIT_EINVAL);
    assert_true(R0[0] == 7 && t0[0] == 7);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vax_known_values),
        cmocka_unit_test(test_processors_and_storage),
        cmocka_unit_test(test_subject),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_plates),
        cmocka_unit_test(test_plate_frame),
        cmocka_unit_test(test_roundtrip),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
