/* The text stream of `gait bridge` (clients/bridgein.c): headers in every
 * separator and spelling, joint and marker headers, the refusals that
 * name the column or field, and rows against the numbers written (units,
 * missing values). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "bridgein.h"

static int header(gb_format *f, const char *s, char *msg)
{
    return gb_header(f, s, strlen(s), msg, 256);
}

static void test_header(void **state)
{
    (void)state;
    gb_format f;
    char msg[256];
    assert_int_equal(header(&f, "time,hip_l.x,hip_l.y,hip_l.z\r\n", msg), 0);
    assert_int_equal(f.sep, ',');
    assert_int_equal(f.n_cols, 4);
    assert_int_equal(f.time_col, 0);
    assert_int_equal(f.joint_mask, 1u << gait_v1_JOINT_HIP_L);
    assert_true(f.scale == 1.0);
    /* semicolons, tabs, blanks; _x and :X; frame ignored; no time */
    assert_int_equal(header(&f, "frame;KNEE_R_X;knee_r_y;Knee_R:z", msg), 0);
    assert_int_equal(f.sep, ';');
    assert_int_equal(f.time_col, -1);
    assert_int_equal(f.joint_mask, 1u << gait_v1_JOINT_KNEE_R);
    assert_int_equal(f.item[0], -1);
    assert_int_equal(f.axis[3], 2);
    assert_int_equal(header(&f, "t\tpelvis.x\tpelvis.y\tpelvis.z\tpelvis_up.x\tpelvis_up.y\tpelvis_up.z", msg), 0);
    assert_int_equal(f.sep, '\t');
    assert_int_equal(f.joint_mask, (1u << gait_v1_JOINT_PELVIS) | (1u << gait_v1_JOINT_PELVIS_UP));
    assert_int_equal(header(&f, "  time_s   toe_l.x toe_l.y  toe_l.z  ", msg), 0);
    assert_int_equal(f.sep, ' ');
    assert_int_equal(f.n_cols, 4);
    /* refusals name what is wrong */
    assert_int_equal(header(&f, "time,hip_l.x,hip_l.y,hip_l.z,elbow.x", msg), -1);
    assert_non_null(strstr(msg, "column 5 'elbow.x'"));
    assert_int_equal(header(&f, "time,hip_l.x,hip_l.z", msg), -1);
    assert_non_null(strstr(msg, "hip_l lacks its y column"));
    assert_int_equal(header(&f, "hip_l.x,hip_l.y,hip_l.z,hip_l.y", msg), -1);
    assert_non_null(strstr(msg, "column 4 'hip_l.y' repeats"));
    assert_int_equal(header(&f, "time,t,hip_l.x,hip_l.y,hip_l.z", msg), -1);
    assert_non_null(strstr(msg, "second time column"));
    assert_int_equal(header(&f, "time,frame", msg), -1);
    assert_non_null(strstr(msg, "no joint or marker column"));
    assert_int_equal(header(&f, "time,hip_l.w,hip_l.y,hip_l.z", msg), -1);
    assert_int_equal(header(&f, "time,.x", msg), -1);
    /* more columns than time, frame and every joint's three */
    static char big[16384] = "time";
    for (int k = 0; k < GB_COLS_MAX; k++)
        strcat(big, ",hip_l.x");
    assert_int_equal(header(&f, big, msg), -1);
    assert_non_null(strstr(msg, "more than"));
}

static void test_rows(void **state)
{
    (void)state;
    gb_format f;
    gb_row r;
    char msg[256];
    assert_int_equal(header(&f, "time;hip_l.x;hip_l.y;hip_l.z;knee_l.x;knee_l.y;knee_l.z", msg), 0);
    f.scale = 1e-3;
    const char *row = "0.0333; 91.25;887.5 ;120.0;101;;450\n";
    assert_int_equal(gb_row_parse(&f, row, strlen(row), &r, msg, sizeof msg), 0);
    assert_true(r.t == 0.0333);
    assert_true(fabs(r.xyz[gait_v1_JOINT_HIP_L][0] - 0.09125) < 1e-15);
    assert_true(fabs(r.xyz[gait_v1_JOINT_HIP_L][1] - 0.8875) < 1e-15);
    assert_true(isnan(r.xyz[gait_v1_JOINT_KNEE_L][1]));
    assert_true(isnan(r.xyz[gait_v1_JOINT_ANKLE_L][0])); /* not in the stream */
    assert_int_equal(r.valid_mask, 1u << gait_v1_JOINT_HIP_L);
    row = "0.1;nan;-;NaN;1;2;3";
    assert_int_equal(gb_row_parse(&f, row, strlen(row), &r, msg, sizeof msg), 0);
    assert_int_equal(r.valid_mask, 1u << gait_v1_JOINT_KNEE_L);
    /* refusals, each naming the field */
    static const char *const bad[][2] = {
        { "0.1;1;2;3;4;5", "6 fields, the header has 7" },
        { "0.1;1;2;3;4;5;6;", "8 fields" },
        { "0.1;1;2x;3;4;5;6", "field 3 (hip_l.y) '2x' is not a finite number" },
        { "0.1;1;2;inf;4;5;6", "field 4 (hip_l.z)" },
        { ";1;2;3;4;5;6", "field 1: no time" },
        { "zz;1;2;3;4;5;6", "field 1 (time)" },
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        msg[0] = 0;
        assert_int_equal(gb_row_parse(&f, bad[k][0], strlen(bad[k][0]), &r, msg, sizeof msg), -1);
        if (!strstr(msg, bad[k][1]))
            fail_msg("'%s': '%s' lacks '%s'", bad[k][0], msg, bad[k][1]);
    }
    char longf[200];
    memset(longf, '1', sizeof longf - 1);
    longf[sizeof longf - 1] = 0;
    char line[512];
    snprintf(line, sizeof line, "0;%s;2;3;4;5;6", longf);
    assert_int_equal(gb_row_parse(&f, line, strlen(line), &r, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "characters long"));
    /* blanks: runs of them separate, no empty fields */
    assert_int_equal(header(&f, "hip_r.x hip_r.y hip_r.z", msg), 0);
    row = "  1   2\t3  ";
    assert_int_equal(gb_row_parse(&f, row, strlen(row), &r, msg, sizeof msg), 0);
    assert_true(isnan(r.t));
    assert_true(r.xyz[gait_v1_JOINT_HIP_R][2] == 3.0);
}

/* Marker headers: no column names a joint; labels kept as written (a
 * Vicon subject prefix, inspect --csv's _x), in column order; rows by
 * marker. */
static void test_markers(void **state)
{
    (void)state;
    gb_format f;
    gb_row r;
    char msg[256];
    assert_int_equal(header(&f, "frame,time,Bob:LASI_x,Bob:LASI_y,Bob:LASI_z,RASI.x,RASI.y,RASI.z", msg), 0);
    assert_int_equal(f.markers, 1);
    assert_int_equal(f.n_items, 2);
    assert_string_equal(f.label[0], "Bob:LASI");
    assert_string_equal(f.label[1], "RASI");
    assert_int_equal(f.joint_mask, 0);
    assert_int_equal(f.item[0], -1);
    assert_int_equal(f.item[1], -1);
    assert_int_equal(f.item[5], 1);
    assert_int_equal(f.axis[7], 2);
    f.scale = 1e-3;
    const char *row = "3,0.03,100,200,300,,5,6";
    assert_int_equal(gb_row_parse(&f, row, strlen(row), &r, msg, sizeof msg), 0);
    assert_true(fabs(r.xyz[0][2] - 0.3) < 1e-15);
    assert_true(isnan(r.xyz[1][0]));
    assert_true(fabs(r.xyz[1][2] - 0.006) < 1e-15);
    row = "3,0.03,100,x,300,4,5,6";
    assert_int_equal(gb_row_parse(&f, row, strlen(row), &r, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "field 4 (Bob:LASI.y) 'x'"));
    /* axes in any order, interleaved markers */
    assert_int_equal(header(&f, "A.z A.y B.x A.x B.y B.z", msg), 0);
    assert_int_equal(f.n_items, 2);
    assert_int_equal(f.item[3], 0);
    assert_int_equal(f.axis[3], 0);
    /* refusals */
    assert_int_equal(header(&f, "time,A.x,A.y", msg), -1);
    assert_non_null(strstr(msg, "A lacks its z column"));
    assert_int_equal(header(&f, "A.x,A.y,A.z,A.x", msg), -1);
    assert_non_null(strstr(msg, "repeats"));
    assert_int_equal(header(&f, "time,A.x,A.y,A.z,junk", msg), -1);
    assert_non_null(strstr(msg, "column 5 'junk'"));
    /* one joint among markers: a joint header, the marker column named */
    assert_int_equal(header(&f, "time,hip_l.x,hip_l.y,hip_l.z,LASI.x", msg), -1);
    assert_non_null(strstr(msg, "column 5 'LASI.x'"));
    static char big[GB_LINE_MAX];
    char lab[GB_LABEL_MAX + 8];
    memset(lab, 'M', GB_LABEL_MAX);
    lab[GB_LABEL_MAX] = 0;
    snprintf(big, sizeof big, "%s.x,%s.y,%s.z", lab, lab, lab);
    assert_int_equal(header(&f, big, msg), -1);
    assert_non_null(strstr(msg, "longer than"));
    /* the most markers, and one more */
    big[0] = 0;
    for (int k = 0; k <= GB_MARKERS_MAX; k++) {
        char c[64];
        snprintf(c, sizeof c, "%sm%d.x,m%d.y,m%d.z", k ? "," : "", k, k, k);
        strcat(big, c);
        if (k == GB_MARKERS_MAX - 1) {
            assert_int_equal(header(&f, big, msg), 0);
            assert_int_equal(f.n_items, GB_MARKERS_MAX);
        }
    }
    assert_int_equal(header(&f, big, msg), -1);
    assert_non_null(strstr(msg, "more than"));
}

/* The ground reaction per foot beside joints or markers: force_l|r.x|y|z
 * (N) and cop_l|r.x|y|z (the positions' unit); a side whole or refused;
 * a missing value: no force on that foot in that frame. */
static void test_forces(void **state)
{
    (void)state;
    static gb_format f;
    static gb_row r;
    char msg[256];
    const char *h = "time,hip_l.x,hip_l.y,hip_l.z,force_l.x,force_l.y,force_l.z,cop_l.x,cop_l.y,"
                    "cop_l.z";
    assert_int_equal(header(&f, h, msg), 0);
    assert_int_equal(f.force_sides, 1u);
    assert_int_equal(f.joint_mask, 1u << gait_v1_JOINT_HIP_L);
    f.scale = 1e-3; /* millimetres */
    const char *row = "0.01,100,900,50,12.5,700,-3,250,0,40";
    assert_int_equal(gb_row_parse(&f, row, strlen(row), &r, msg, 256), 0);
    assert_int_equal(r.force_mask, 1u);
    assert_true(r.force[0][1] == 700.0 && r.force[0][0] == 12.5); /* newtons, not scaled */
    assert_true(fabs(r.force[0][3] - 0.25) < 1e-12 && fabs(r.force[0][5] - 0.04) < 1e-12);
    assert_true(fabs(r.xyz[gait_v1_JOINT_HIP_L][1] - 0.9) < 1e-12);
    const char *off = "0.02,100,900,50,,,,,,";
    assert_int_equal(gb_row_parse(&f, off, strlen(off), &r, msg, 256), 0);
    assert_int_equal(r.force_mask, 0u);
    const char *bad = "0.03,100,900,50,12,x,3,250,0,40";
    assert_int_equal(gb_row_parse(&f, bad, strlen(bad), &r, msg, 256), -1);
    assert_non_null(strstr(msg, "force_l.y"));
    /* a side without its centre of pressure; a repeated column */
    assert_int_equal(header(&f, "hip_l.x,hip_l.y,hip_l.z,force_r.x,force_r.y,force_r.z", msg), -1);
    assert_non_null(strstr(msg, "right foot"));
    assert_int_equal(header(&f, "hip_l.x,hip_l.y,hip_l.z,cop_l.x,cop_l.x", msg), -1);
    assert_non_null(strstr(msg, "repeats"));
    /* beside markers */
    assert_int_equal(header(&f, "LASI.x,LASI.y,LASI.z,force_r.x,force_r.y,force_r.z,cop_r.x,"
                                "cop_r.y,cop_r.z", msg), 0);
    assert_true(f.markers && f.n_items == 1 && f.force_sides == 2u);
    /* plates as they are (plate1 .. plate8): item 2 + p, an unloaded plate empty */
    const char *hp = "time,hip_l.x,hip_l.y,hip_l.z,plate3_force.x,plate3_force.y,plate3_force.z,"
                     "plate3_cop.x,plate3_cop.y,plate3_cop.z,plate1_force.x,plate1_force.y,"
                     "plate1_force.z,plate1_cop.x,plate1_cop.y,plate1_cop.z";
    assert_int_equal(header(&f, hp, msg), 0);
    assert_int_equal(f.force_sides, (1u << 2) | (1u << 4));
    f.scale = 1e-3;
    const char *rp = "0.01,100,900,50,1,2,650,300,10,0,,,,,,";
    assert_int_equal(gb_row_parse(&f, rp, strlen(rp), &r, msg, 256), 0);
    assert_int_equal(r.force_mask, 1u << 4);
    assert_true(r.force[4][2] == 650.0 && fabs(r.force[4][3] - 0.3) < 1e-12);
    const char *bp = "0.02,100,900,50,1,2,650,300,10,0,5,5,z,0,0,0";
    assert_int_equal(gb_row_parse(&f, bp, strlen(bp), &r, msg, 256), -1);
    assert_non_null(strstr(msg, "plate1_force.z"));
    assert_int_equal(header(&f, "hip_l.x,hip_l.y,hip_l.z,plate2_force.x,plate2_force.y,plate2_force.z", msg),
                     -1);
    assert_non_null(strstr(msg, "plate 2"));
    /* plate9 is not a column */
    assert_int_equal(header(&f, "hip_l.x,hip_l.y,hip_l.z,plate9_cop.x", msg), -1);
}

static void test_skip(void **state)
{
    (void)state;
    assert_true(gb_skip("\n", 1));
    assert_true(gb_skip("  \t \r\n", 6));
    assert_true(gb_skip("# comment\n", 10));
    assert_true(gb_skip("", 0));
    assert_false(gb_skip(" 0,1\n", 5));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_header),
        cmocka_unit_test(test_rows),
        cmocka_unit_test(test_markers),
        cmocka_unit_test(test_skip),
        cmocka_unit_test(test_forces),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
