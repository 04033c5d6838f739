/* gait bridge --qtm's force plates (clients/qtmforce.c), alone: a plate
 * whose z points down, a walker's ground reaction and centre of pressure
 * known in the lab, sent as QTM sends them (the force on the plate, in the
 * plate's frame or the lab's, 1000 Hz under a 100 Hz capture); checked
 * against those lab values: the frame and the sign found, each frame's
 * mean over its interval (the first frame's half before the first sample
 * unloaded, as gait_dyn_plate_at counts a recording's start), a load
 * below the deciding one before any above (dropped, counted), a plate
 * without its Location (the lab's frame; refused with mode plate). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "qtmforce.h"

/* the plate: centre (1, 2, 0) m, 0.6 m along the lab's x, 0.4 m along y;
 * its x = lab x, its y = lab -y, its z = lab -z (down) */
static const double corners[12] = { 1.3, 1.8, 0, 0.7, 1.8, 0, 0.7, 2.2, 0, 1.3, 2.2, 0 };
/* the walker's ground reaction and its centre of pressure, lab frame */
static const double F_lab[3] = { 30, 10, 700 }, P_lab[3] = { 1.1, 2.05, 0 };
static const double up[3] = { 0, 0, 1 };

static void setup_params(qrt_params *p, int with_corners)
{
    memset(p, 0, sizeof *p);
    p->n_plates = p->plates_total = 1;
    p->force_m = 1e-3;
    p->plate[0].id = 1;
    p->plate[0].rate_hz = 1000;
    snprintf(p->plate[0].name, sizeof p->plate[0].name, "FP1");
    for (int i = 0; i < 12; i++)
        p->plate[0].corners[i] = with_corners ? corners[i] : NAN;
}

/* frame's packet: 10 samples numbered from first, load scale times the
 * walker's (scale 0: unloaded), as QTM sends them (lab: in the lab's
 * frame) */
/* One plate with its corners, a fresh state (its counters zero) set up
 * for it: QPL_AUTO, 100 Hz frames of 10 ms. */
static void start(qrt_params *p, qpl_state *s)
{
    char msg[256];
    setup_params(p, 1);
    memset(s, 0, sizeof *s);
    assert_int_equal(qpl_setup(s, p, QPL_AUTO, up, 100.0, 0.01, msg, sizeof msg), 0);
}

static void packet(qrt_force *f, uint32_t first, double scale, int lab)
{
    /* the force on the plate: -F; the plate's frame: (x, -y, -z) */
    double Fq[3] = { -F_lab[0] * scale, -F_lab[1] * scale, -F_lab[2] * scale };
    double Pq[3] = { P_lab[0], P_lab[1], P_lab[2] };
    if (!lab) {
        Fq[1] = -Fq[1];
        Fq[2] = -Fq[2];
        Pq[0] = P_lab[0] - 1.0;
        Pq[1] = -(P_lab[1] - 2.0);
        Pq[2] = 0.0;
    }
    f->plate[0].n = 10;
    f->plate[0].first = first;
    for (int i = 0; i < 10; i++)
        for (int a = 0; a < 3; a++) {
            f->plate[0].v[i][a] = (float)Fq[a];
            f->plate[0].v[i][3 + a] = scale > 0 ? (float)Pq[a] : NAN;
        }
}

static void check_frames(int lab)
{
    static qrt_params p;
    static qpl_state s;
    static qrt_force f;
    char note[512];
    double out[QRT_PLATES_MAX][6];
    unsigned mask;
    start(&p, &s);
    /* frame 5: its interval [-5, 5) samples about the first, half of it
     * before the measurement: half the load */
    packet(&f, 50, 1.0, lab);
    qpl_frame(&s, 5, &f, out, &mask, &p, note, sizeof note);
    assert_non_null(strstr(note, lab ? "values in the lab's frame" : "values in the plate's frame"));
    assert_non_null(strstr(note, "the force on the plate (turned into the reaction"));
    assert_int_equal(mask, 1);
    for (int a = 0; a < 3; a++) {
        assert_true(fabs(out[0][a] - 0.5 * F_lab[a]) < 1e-3);
        assert_true(fabs(out[0][3 + a] - P_lab[a]) < 1e-6);
    }
    /* frame 6: the whole interval */
    packet(&f, 60, 1.0, lab);
    qpl_frame(&s, 6, &f, out, &mask, &p, note, sizeof note);
    assert_string_equal(note, "");
    assert_int_equal(mask, 1);
    for (int a = 0; a < 3; a++) {
        assert_true(fabs(out[0][a] - F_lab[a]) < 1e-3);
        assert_true(fabs(out[0][3 + a] - P_lab[a]) < 1e-6);
    }
    /* a frame without a force component: its interval from the samples so
     * far (5 of 10 beyond them: cut, counted) */
    qpl_frame(&s, 7, NULL, out, &mask, &p, note, sizeof note);
    assert_int_equal(mask, 1);
    assert_true(s.cut == 1);
    /* unloaded: nothing */
    packet(&f, 70, 0.0, lab);
    qpl_frame(&s, 8, &f, out, &mask, &p, note, sizeof note);
    packet(&f, 80, 0.0, lab);
    qpl_frame(&s, 9, &f, out, &mask, &p, note, sizeof note);
    assert_int_equal(mask, 0);
    assert_true(s.loaded == 3 && s.undecided == 0);
}

static void test_plate_frame(void **state)
{
    (void)state;
    check_frames(0);
}

static void test_lab_frame(void **state)
{
    (void)state;
    check_frames(1);
}

static void test_undecided(void **state)
{
    (void)state;
    static qrt_params p;
    static qpl_state s;
    static qrt_force f;
    char msg[256], note[512];
    double out[QRT_PLATES_MAX][6];
    unsigned mask;
    start(&p, &s);
    /* 7 % of the walker's 700 N: below the 100 N that decides */
    packet(&f, 0, 0.07, 0);
    qpl_frame(&s, 1, &f, out, &mask, &p, note, sizeof note);
    assert_int_equal(mask, 0);
    assert_string_equal(note, "");
    assert_true(s.undecided == 1);
    packet(&f, 10, 1.0, 0);
    qpl_frame(&s, 2, &f, out, &mask, &p, note, sizeof note);
    assert_non_null(strstr(note, "values in the plate's frame"));
    assert_int_equal(mask, 1);
    /* the interval's samples all taken once decided: 5 at 7 %, 5 full */
    assert_true(fabs(out[0][2] - 0.5 * (0.07 + 1.0) * F_lab[2]) < 1e-2);
    /* mode plate: a plate without its Location refused; auto: the lab's */
    setup_params(&p, 0);
    assert_int_equal(qpl_setup(&s, &p, QPL_PLATE, up, 100.0, 0.01, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "'FP1' has no Location"));
    assert_int_equal(qpl_setup(&s, &p, QPL_AUTO, up, 100.0, 0.01, msg, sizeof msg), 0);
    packet(&f, 0, 1.0, 1);
    qpl_frame(&s, 1, &f, out, &mask, &p, note, sizeof note);
    packet(&f, 10, 1.0, 1);
    qpl_frame(&s, 2, &f, out, &mask, &p, note, sizeof note);
    assert_int_equal(mask, 1);
    for (int a = 0; a < 3; a++)
        assert_true(fabs(out[0][a] - F_lab[a]) < 1e-3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plate_frame),
        cmocka_unit_test(test_lab_frame),
        cmocka_unit_test(test_undecided),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
