/* Unit tests of the text readers: TRC, MOT/STO tables, GRF -> plates,
 * Winter's table and the format dispatch of gait_trial_read. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gait/io.h"
#include "gait/trc.h"
#include "gait/winter.h"
#include "iotest.h"
#include "testutil.h"

#define NEAR(a, b, tol) assert_true(fabs((double)(a) - (double)(b)) <= (tol))

static const char trc[] =
    "PathFileType\t4\t(X/Y/Z)\ttest.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
    "100.00\t100.00\t3\t2\tmm\t100.00\t1\t3\n"
    "Frame#\tTime\tR.ASIS\t\t\tL.Heel\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
    "\n"
    "1\t0.500\t100.0\t1000.0\t-50.5\t110\t20\t30\t\n"
    "2\t0.510\t101.0\t1001.0\t-51.5\t\t\t\t\n"
    "3\t0.520\t102.0\t1002.0\t-52.5\tNaN\t21\t31\n";

static void test_trc(void **state)
{
    (void)state;
    gait_trial *t = NULL;
    gait_error e = { 0 };
    assert_int_equal(gait_trc_read_mem(trc, strlen(trc), "test.trc", &t, &e), 0);
    assert_int_equal(gait_trial_n_frames(t), 3);
    assert_int_equal(gait_trial_n_points(t), 2);
    assert_string_equal(gait_trial_label(t, 1), "L.Heel");
    NEAR(gait_trial_rate(t), 100, 0);
    NEAR(gait_trial_start_time(t), 0.5, 1e-12);
    int sign;
    assert_int_equal(gait_trial_up_axis(t, &sign), 1);
    const double *p = gait_trial_point(t, 2, 0);
    NEAR(p[0], 0.102, 1e-12);
    NEAR(p[1], 1.002, 1e-12);
    NEAR(p[2], -0.0525, 1e-12);
    NEAR(gait_trial_point(t, 0, 1)[2], 0.030, 1e-12);
    assert_true(isnan(gait_trial_point(t, 1, 1)[0])); /* empty fields */
    assert_true(isnan(gait_trial_point(t, 2, 1)[1])); /* NaN in X: whole marker */
    gait_trial_free(t);

    /* metres; a row with too many values; a bad number; bad units */
    char buf[2048];
    snprintf(buf, sizeof buf, "%s", trc);
    char *u = strstr(buf, "\tmm\t");
    memcpy(u, "\tm \t", 4);
    assert_int_equal(gait_trc_read_mem(buf, strlen(buf), "m.trc", &t, &e), 0);
    NEAR(gait_trial_point(t, 0, 0)[1], 1000.0, 1e-9);
    gait_trial_free(t);
    snprintf(buf, sizeof buf, "%s7\t8\t9\n", trc);
    size_t n = strlen(buf);
    buf[n - 7] = '\t'; /* "...31\t7\t8\t9": 11 columns */
    assert_int_equal(gait_trc_read_mem(buf, n, "x.trc", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "line 9"));
    snprintf(buf, sizeof buf, "%s", trc);
    *strstr(buf, "1001.0") = 'x';
    assert_int_equal(gait_trc_read_mem(buf, strlen(buf), "b.trc", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "line 8"));
    assert_non_null(strstr(e.msg, "column 4"));
    snprintf(buf, sizeof buf, "%s", trc);
    memcpy(strstr(buf, "\tmm\t"), "\tft\t", 4);
    assert_int_equal(gait_trc_read_mem(buf, strlen(buf), "u.trc", &t, &e), GAIT_EUNSUPPORTED);
    assert_int_equal(gait_trc_read_mem("hello\n", 6, "h.trc", &t, &e), GAIT_EFORMAT);
    /* header only */
    const char *h = strstr(trc, "\n\n");
    assert_int_equal(gait_trc_read_mem(trc, (size_t)(h - trc) + 2, "h.trc", &t, &e), GAIT_ENODATA);
    /* truncated: a row cut short (the last marker's Y and Z gone; its
     * empty fields written as tabs are a missing marker, not this), and a
     * file that ends a frame before its NumFrames; each named by line */
    t = NULL;
    snprintf(buf, sizeof buf, "%s", trc);
    n = strlen(buf);
    buf[n - 6] = '\0'; /* "3\t0.520\t...\tNaN\t": 7 fields of 8, the last empty */
    assert_int_equal(gait_trc_read_mem(buf, strlen(buf), "c.trc", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "c.trc: line 9 (frame 3): 7 fields, expected 8"));
    assert_non_null(strstr(e.msg, "truncated"));
    assert_null(t);
    snprintf(buf, sizeof buf, "%s", trc);
    *(strstr(buf, "\n3\t0.520") + 1) = '\0'; /* two complete frames of NumFrames 3 */
    assert_int_equal(gait_trc_read_mem(buf, strlen(buf), "e.trc", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "e.trc: line 8: the file ends after 2 frames, NumFrames (line 3) says 3"));
    assert_null(t);
    /* ... which a NumFrames of 2 (a file trimmed on purpose) reads */
    memcpy(strstr(buf, "\t3\t2\tmm"), "\t2\t2\tmm", 7);
    assert_int_equal(gait_trc_read_mem(buf, strlen(buf), "e.trc", &t, &e), 0);
    assert_int_equal(gait_trial_n_frames(t), 2);
    gait_trial_free(t);
    t = NULL;
    /* rows space separated (runs of blanks one separator): a row whose
     * last marker is missing can only stop early, and reads as that marker
     * NaN */
    static const char sp[] = "PathFileType\t4\t(X/Y/Z)\tsp.trc\n"
                             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
                             "100\t100\t2\t2\tmm\n"
                             "Frame#\tTime\tA\t\t\tB\t\t\n"
                             "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
                             "\n"
                             "1 0.5 1 2 3 4 5 6\n"
                             "2 0.51 1 2 3\n";
    assert_int_equal(gait_trc_read_mem(sp, strlen(sp), "sp.trc", &t, &e), 0);
    assert_int_equal(gait_trial_n_frames(t), 2);
    NEAR(gait_trial_point(t, 1, 0)[2], 0.003, 1e-12);
    assert_true(isnan(gait_trial_point(t, 1, 1)[0]));
    gait_trial_free(t);
    t = NULL;
    /* absurd marker count */
    snprintf(buf, sizeof buf, "%s", trc);
    memcpy(strstr(buf, "\t3\t2\tmm"), "\t3\t9999", 7); /* NumMarkers 9999, Units gone */
    t = NULL;
    assert_int_equal(gait_trc_read_mem(buf, strlen(buf), "n.trc", &t, &e), GAIT_ERANGE);
    assert_non_null(strstr(e.msg, "NumMarkers"));
    assert_null(t);
}

static const char grf[] =
    "test_grf.mot\n"
    "version=1\n"
    "nRows=5\n"
    "nColumns=13\n"
    "inDegrees=yes\n"
    "endheader\n"
    "time\tground_force_vx\tground_force_vy\tground_force_vz\tground_force_px\tground_force_py\tground_force_pz\t"
    "1_ground_force_vx\t1_ground_force_vy\t1_ground_force_vz\tground_torque_x\tground_torque_y\tground_torque_z\n"
    "0.0\t10\t700\t-5\t0.30\t0\t0.10\t0\t5\t0\t0\t2.0\t0\n"
    "0.1\t20\t800\t-5\t0.40\t0\t0.10\t0\t5\t0\t0\t4.0\t0\n"
    "0.2\t30\t900\t-5\t0.50\t0\t0.10\t0\t5\t0\t0\t6.0\t0\n"
    "0.3\t40\t1000\t-5\t0.60\t0\t0.10\t0\t5\t0\t0\t8.0\t0\n"
    "0.4\t50\t1100\t-5\t0.70\t0\t0.10\t0\t5\t0\t0\t10.0\t0\n";

static void test_table_and_plates(void **state)
{
    (void)state;
    gait_table *g = NULL;
    gait_error e = { 0 };
    assert_int_equal(gait_table_read_mem(grf, strlen(grf), "grf.mot", &g, &e), 0);
    assert_int_equal(gait_table_n_rows(g), 5);
    assert_int_equal(gait_table_n_cols(g), 13);
    assert_int_equal(gait_table_in_degrees(g), 1);
    assert_string_equal(gait_table_name(g), "test_grf.mot");
    assert_string_equal(gait_table_header(g, "version"), "1");
    assert_int_equal(gait_table_find(g, "GROUND_FORCE_VY"), 2);
    NEAR(gait_table_value(g, 3, 2), 1000, 0);
    assert_true(isnan(gait_table_value(g, 9, 0)));

    /* plates on a trial starting at 0.05 s: resampled at 10 Hz from there */
    gait_trial *t = NULL;
    assert_int_equal(gait_trial_create(&t, 4, 1, 10.0, &e), 0);
    gait_trial_set_start_time(t, 0.05);
    assert_int_equal(gait_table_to_plates(g, t, &e), 0);
    assert_int_equal(gait_trial_n_plates(t), 2);
    NEAR(gait_trial_plate_rate(t), 10.0, 1e-12);
    assert_int_equal(gait_trial_plate_samples(t), 4); /* 0.05 .. 0.35 */
    const gait_force_sample *s = gait_trial_plate_const(t, 0);
    NEAR(s[0].force[0], 15, 1e-9);   /* halfway between rows 1 and 2 */
    NEAR(s[0].force[1], 750, 1e-9);
    NEAR(s[0].cop[0], 0.35, 1e-12);
    NEAR(s[0].free_moment, 3.0, 1e-12);
    NEAR(s[3].force[1], 1050, 1e-9);
    const gait_force_sample *s1 = gait_trial_plate_const(t, 1);
    NEAR(s1[0].force[1], 5, 1e-12);
    assert_true(isnan(s1[0].cop[0])); /* no COP columns, and |Fy| < 10 N */
    assert_true(isnan(gait_trial_plate_corners_const(t, 0)[0]));
    gait_trial_free(t);
    gait_table_free(g);

    /* malformed tables */
    char buf[4096];
    assert_int_equal(gait_table_read_mem("a\nb\n", 4, "x.mot", &g, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "endheader"));
    snprintf(buf, sizeof buf, "%s0.5\t1\t2\n", grf);
    assert_int_equal(gait_table_read_mem(buf, strlen(buf), "short.mot", &g, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "line 13"));
    snprintf(buf, sizeof buf, "%s", grf);
    memcpy(strstr(buf, "nColumns=13"), "nColumns=12", 11);
    assert_int_equal(gait_table_read_mem(buf, strlen(buf), "c.mot", &g, &e), GAIT_EFORMAT);
    /* decreasing time: plates refused */
    snprintf(buf, sizeof buf, "%s", grf);
    memcpy(strstr(buf, "0.3\t40"), "0.1\t40", 6);
    assert_int_equal(gait_table_read_mem(buf, strlen(buf), "d.mot", &g, &e), 0);
    assert_int_equal(gait_trial_create(&t, 4, 1, 10.0, &e), 0);
    assert_int_equal(gait_table_to_plates(g, t, &e), GAIT_EFORMAT);
    gait_trial_free(t);
    gait_table_free(g);

    /* gait_trial_read on a MOT: analog channels and plates */
    const char *path = iotest_write("walk_grf.mot", grf, strlen(grf));
    assert_int_equal(gait_trial_read(path, &t, &e), 0);
    assert_string_equal(gait_trial_source(t), "mot");
    assert_int_equal(gait_trial_n_frames(t), 5);
    assert_int_equal(gait_trial_n_analog(t), 12);
    assert_string_equal(gait_trial_analog_unit(t, 1), "N");
    assert_int_equal(gait_trial_n_plates(t), 2);
    gait_trial_free(t);
    iotest_cleanup();
}

static const char winter[] =
    "'FRAME' 'TIME' 'RIB CAGE' 'RIGHT TOE'\n"
    " 'N' 'S' 'X' 'Y' 'X' 'Y'\n"
    "1 0 46.98 104.41 11.73 3.63\n"
    "2 0.014 49.22 104.79 13.72 4.77\n"
    "3 0.029 51.1 105.17 17.63 6.43\n";

static void test_winter(void **state)
{
    (void)state;
    gait_trial *t = NULL;
    gait_error e = { 0 };
    assert_int_equal(gait_winter_read_mem(winter, strlen(winter), "w.txt", &t, &e), 0);
    assert_int_equal(gait_trial_n_frames(t), 3);
    assert_int_equal(gait_trial_n_points(t), 2);
    assert_string_equal(gait_trial_label(t, 0), "RIB CAGE");
    NEAR(gait_trial_rate(t), 2.0 / 0.029, 1e-9);
    NEAR(gait_trial_point(t, 2, 1)[0], 0.1763, 1e-12);
    NEAR(gait_trial_point(t, 2, 1)[1], 0.0643, 1e-12);
    NEAR(gait_trial_point(t, 2, 1)[2], 0.0, 0);
    gait_trial_free(t);
    char buf[1024];
    snprintf(buf, sizeof buf, "%s4 0.043 1 2 3\n", winter);
    assert_int_equal(gait_winter_read_mem(buf, strlen(buf), "w.txt", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "line 6"));
    assert_int_equal(gait_winter_read_mem("'FRAME'\n", 8, "w.txt", &t, &e), GAIT_EFORMAT);
}

static void test_dispatch(void **state)
{
    (void)state;
    assert_int_equal(gait_detect_format(trc, strlen(trc), NULL), GAIT_FORMAT_TRC);
    assert_int_equal(gait_detect_format(grf, strlen(grf), "x.txt"), GAIT_FORMAT_MOT);
    assert_int_equal(gait_detect_format(winter, strlen(winter), NULL), GAIT_FORMAT_WINTER);
    unsigned char c3d[4] = { 2, 0x50, 0, 0 };
    assert_int_equal(gait_detect_format(c3d, 4, NULL), GAIT_FORMAT_C3D);
    assert_int_equal(gait_detect_format("", 0, "a.C3D"), GAIT_FORMAT_C3D);
    assert_int_equal(gait_detect_format("x", 1, "a.bin"), GAIT_FORMAT_UNKNOWN);
    assert_string_equal(gait_format_name(GAIT_FORMAT_KINECT), "kinect");
    gait_trial *t = NULL;
    gait_error e = { 0 };
    assert_int_equal(gait_trial_read_mem("zzz", 3, "a.bin", &t, &e), GAIT_EUNSUPPORTED);
    assert_non_null(strstr(e.msg, "a.bin"));
    assert_int_equal(gait_trial_read_mem(trc, strlen(trc), "t", &t, &e), 0);
    assert_string_equal(gait_trial_source(t), "trc");
    /* attach a GRF file to the TRC trial (starts at 0.5 s: after the table) */
    const char *path = iotest_write("g.mot", grf, strlen(grf));
    assert_int_equal(gait_trial_attach_grf(t, path, &e), GAIT_ENODATA);
    gait_trial_set_start_time(t, 0.0);
    assert_int_equal(gait_trial_attach_grf(t, path, &e), 0);
    assert_int_equal(gait_trial_n_plates(t), 2);
    gait_trial_free(t);
    assert_int_equal(gait_trial_read("/nonexistent.c3d", &t, &e), GAIT_EIO);
    iotest_cleanup();
}

/* Not a regular file: a named pipe is refused at once (no open that waits
 * for a writer), a folder too, each said; the trial left untouched. The
 * readers of every format go through the same open. */
static void test_not_regular(void **state)
{
    (void)state;
    const char *any = iotest_write("any.c3d", "", 0);
    assert_non_null(any);
    char fifo[600], folder[600];
    snprintf(fifo, sizeof fifo, "%.*s/pipe.c3d", (int)(strrchr(any, '/') - any), any);
    snprintf(folder, sizeof folder, "%.*s/folder.trc", (int)(strrchr(any, '/') - any), any);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    assert_int_equal(mkdir(folder, 0700), 0);
    gait_trial *t = NULL;
    gait_error e = { 0 };
    assert_int_equal(gait_trial_read(fifo, &t, &e), GAIT_EIO);
    assert_non_null(strstr(e.msg, "pipe.c3d: not a regular file (a named pipe)"));
    assert_null(t);
    assert_int_equal(gait_trc_read(fifo, &t, &e), GAIT_EIO);
    gait_table *tb = NULL;
    assert_int_equal(gait_table_read(fifo, &tb, &e), GAIT_EIO);
    assert_null(tb);
    assert_int_equal(gait_trial_read(folder, &t, &e), GAIT_EIO);
    assert_non_null(strstr(e.msg, "folder.trc: not a regular file (a folder)"));
    assert_null(t);
    unlink(fifo);
    rmdir(folder);
    iotest_cleanup();
}

/* Mutations of each fixture: no crash, errors name the input. */
static void test_mutations(void **state)
{
    (void)state;
    const char *fx[3] = { trc, grf, winter };
    unsigned long long s = 5;
    char buf[4096];
    for (int k = 0; k < 3; k++) {
        size_t n = strlen(fx[k]);
        for (int it = 0; it < 2000; it++) {
            memcpy(buf, fx[k], n);
            size_t m = it < 500 ? (size_t)it % (n + 1) : n;
            if (it >= 500)
                for (int j = 0; j < 3; j++)
                    buf[(size_t)gait_test_rand(&s, 0, (double)n)] = (char)gait_test_rand(&s, 0, 256);
            gait_trial *t = NULL;
            gait_error e = { 0 };
            int rc = gait_trial_read_mem(buf, m, "mut", &t, &e);
            if (rc == 0)
                gait_trial_free(t);
            else
                assert_true(rc < 0 && e.msg[0]);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_trc),
        cmocka_unit_test(test_table_and_plates),
        cmocka_unit_test(test_winter),
        cmocka_unit_test(test_dispatch),
        cmocka_unit_test(test_not_regular),
        cmocka_unit_test(test_mutations),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
