/* gaitd's stride kinetics (daemon/kinetics.c): the stream's body from its
 * StreamInfo (height, body mass, prosthesis) and a stride's
 * StrideKinetics, on strides of the synthetic walker of the kinematics
 * tests. Checked against physics and an independent construction:
 *   - without a prosthesis the table's segments are proportional to the
 *     body mass, so every figure per kilogram is the same at 50 and 90 kg;
 *   - with a 1.2 kg prosthetic shank they are not, and the figures equal
 *     those of core's gait_dyn_stride_energy_body on a body built here by
 *     hand (the table, that shank put in);
 *   - a 9-link foot and toes merged into the 7-link foot: mass, centre of
 *     mass and inertia by the parallel axis theorem, worked out here;
 *   - a stride without the neck and no force measured: every figure NaN
 *     and an error; with the reaction measured (the one the whole body's
 *     solve estimated, given back), each leg's figures as that solve's,
 *     the trunk not entering a leg solved from the ground up; with the
 *     left foot's only, the left's, the right's NaN;
 *   - the forces of the recent frames found at a stride's samples and
 *     projected into its frame, the overwritten ones not; a contact's
 *     undecided frames given back to its foot (merged with another
 *     plate's by vertical force, the sender's FootForce left as it is). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gait/invdyn.h"
#include "gait/kin.h"
#include "kin_synth.h"
#include "kinetics.h"

static gait_kin_result *walk(void)
{
    kin_synth p;
    kin_synth_default(&p);
    p.n_frames = 1000;
    gait_kin_joints *j = NULL;
    assert_int_equal(gait_kin_joints_create(&j, p.n_frames, p.rate_hz, NULL), GAIT_OK);
    kin_synth_fill(&p, j);
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.up_axis = 1;
    o.up_sign = 1;
    gait_kin_result *k = NULL;
    gait_error err;
    assert_int_equal(gait_kin_analyse_joints(j, &o, &k, &err), GAIT_OK);
    gait_kin_joints_free(j);
    assert_true(gait_kin_result_n_strides(k) >= 4);
    return k;
}

static gait_v1_SegmentParams seg(gait_v1_Segment s, double len, double m, double c, double i)
{
    return (gait_v1_SegmentParams){ .segment = s, .length_m = len, .mass_kg = m,
                                    .com_fraction = c, .inertia_kgm2 = i };
}

static void hints(gd_body_hints *h, double height, double mass, int side,
                  gait_v1_SegmentParams *segs, uint32_t n)
{
    gait_v1_StreamInfo si;
    memset(&si, 0, sizeof si);
    si.height_m = height;
    si.body_mass_kg = mass;
    si.prosthetic_side = side < 0 ? gait_v1_SIDE_NONE : side ? gait_v1_SIDE_RIGHT : gait_v1_SIDE_LEFT;
    si.prosthetic_segments._buffer = segs;
    si.prosthetic_segments._length = si.prosthetic_segments._maximum = n;
    gd_body_hints_from_info(&si, h);
}

static double rel(double a, double b)
{
    return fabs(a - b) / (fabs(b) > 1e-12 ? fabs(b) : 1.0);
}

static void test_mass_invariance_and_prosthesis(void **state)
{
    (void)state;
    gait_kin_result *k = walk();
    gait_dyn_stride_work *w = NULL;
    gait_error err;
    assert_int_equal(gait_dyn_stride_work_setup(&w, &err), GAIT_OK);
    const gait_stride *st = gait_kin_result_stride(k, 1);
    gd_body_hints h50, h90, hp;
    hints(&h50, 1.75, 50.0, -1, NULL, 0);
    hints(&h90, 1.75, 90.0, -1, NULL, 0);
    gait_v1_SegmentParams shank = seg(gait_v1_SEGMENT_SHANK, 0.42, 1.2, 0.35, 0.012);
    hints(&hp, 1.75, 75.0, 1, &shank, 1);
    gait_v1_StrideKinetics a, b, c;
    assert_int_equal(gd_kinetics_fill(w, &h50, st, NULL, &a, &err), GAIT_OK);
    assert_int_equal(gd_kinetics_fill(w, &h90, st, NULL, &b, &err), GAIT_OK);
    assert_int_equal(gd_kinetics_fill(w, &hp, st, NULL, &c, &err), GAIT_OK);
    assert_false(a.prosthesis);
    assert_true(c.prosthesis);
    double worst = 0.0;
    for (int s = 0; s < 2; s++) {
        assert_true(isfinite(a.j2_hip[s]) && a.j2_knee[s] > 0.0 && a.j2_ankle[s] > 0.0);
        worst = fmax(worst, rel(a.j2_hip[s], b.j2_hip[s]));
        worst = fmax(worst, rel(a.j2_knee[s], b.j2_knee[s]));
        worst = fmax(worst, rel(a.j2_ankle[s], b.j2_ankle[s]));
        worst = fmax(worst, rel(a.work_pos[s], b.work_pos[s]));
    }
    worst = fmax(worst, rel(a.j4_total, b.j4_total));
    worst = fmax(worst, rel(a.com_loss, b.com_loss));
    print_message("per kg at 50 and 90 kg: within %.2g relative\n", worst);
    assert_true(worst < 1e-5); /* float on the wire */
    /* the prosthetic shank (right) against the table's at 75 kg */
    print_message("right knee J2/kg: table %.4f, prosthetic shank %.4f\n", (double)a.j2_knee[1],
                  (double)c.j2_knee[1]);
    assert_true(rel(c.j2_knee[1], a.j2_knee[1]) > 1e-3);
    /* the same figures from core on a body built here */
    gait_dyn_body body;
    assert_int_equal(gait_dyn_body_default(&body, 7, 2, 1.75, 75.0, &err), GAIT_OK);
    body.leg[1][1] = (gait_dyn_segment){ 1.2, 0.35, 0.0, 0.012 };
    double sum = body.trunk.mass;
    for (int s = 0; s < 2; s++)
        for (int l = 0; l < 3; l++)
            sum += body.leg[s][l].mass;
    body.mass = 75.0 >= sum ? 75.0 : sum;
    double ev[GAIT_DYN_N_SIG_ENERGY];
    gait_dyn_stride_summary ss;
    assert_int_equal(gait_dyn_stride_energy_body(w, st, &body, NULL, ev, &ss, &err), GAIT_OK);
    for (int s = 0; s < 2; s++) {
        assert_true(rel(c.j2_knee[s], ss.joint[s][GAIT_DYN_KNEE].crit.J2 / body.mass) < 1e-6);
        assert_true(rel(c.j2_hip[s], ss.joint[s][GAIT_DYN_HIP].crit.J2 / body.mass) < 1e-6);
    }
    assert_true(rel(c.j4_total, ev[4]) < 1e-6);
    assert_true(rel(c.com_loss, ev[7]) < 1e-6);

    /* no stature in the hints: the stride's legs and trunk */
    gd_body_hints h0;
    hints(&h0, 0.0, 0.0, -1, NULL, 0);
    gait_v1_StrideKinetics d;
    assert_int_equal(gd_kinetics_fill(w, &h0, st, NULL, &d, &err), GAIT_OK);
    assert_true(isfinite(d.j4_total));

    /* a stride without the neck: NaN, said */
    static gait_stride bad;
    bad = *st;
    for (size_t i = 0; i < bad.n_raw; i++)
        bad.raw_xy[i][GAIT_JOINT_NECK][0] = NAN;
    assert_int_equal(gd_kinetics_fill(w, &h50, &bad, NULL, &d, &err), GAIT_ENODATA);
    assert_true(isnan(d.j2_hip[0]) && isnan(d.j4_total) && isnan(d.com_loss) && !d.prosthesis);
    print_message("without the neck: %s\n", err.msg);
    gait_dyn_stride_work_cleanup(w);
    gait_kin_result_free(k);
}

static void test_foot_and_toes(void **state)
{
    (void)state;
    gait_kin_result *k = walk();
    const gait_stride *st = gait_kin_result_stride(k, 0);
    gait_v1_SegmentParams ft[2] = { seg(gait_v1_SEGMENT_FOOT, 0.16, 0.8, 0.4, 0.002),
                                    seg(gait_v1_SEGMENT_TOES, 0.06, 0.1, 0.5, 0.0001) };
    gd_body_hints h;
    hints(&h, 1.70, 68.0, 0, ft, 2);
    gait_dyn_body b;
    int pro = 0;
    gait_error err;
    assert_int_equal(gd_kinetics_body(&h, st, &b, &pro, &err), GAIT_OK);
    assert_true(pro);
    /* foot centre at 0.4 x 0.16 = 0.064 m from the ankle, toes' at
     * 0.16 + 0.5 x 0.06 = 0.19 m: together (0.8 x 0.064 + 0.1 x 0.19) / 0.9
     * = 0.07800 m, over the 0.22 m of ankle to tip = 0.354545; inertia
     * 0.002 + 0.8 x 0.014^2 + 0.0001 + 0.1 x 0.112^2 = 0.0035112 kg m^2 */
    assert_true(fabs(b.leg[0][2].mass - 0.9) < 1e-12);
    assert_true(fabs(b.leg[0][2].com_long - 0.078 / 0.22) < 1e-9);
    assert_true(fabs(b.leg[0][2].inertia - 0.0035112) < 1e-9);
    /* the other leg is the table's; the body mass the given one */
    gait_dyn_body t;
    assert_int_equal(gait_dyn_body_default(&t, 7, 2, 1.70, 68.0, &err), GAIT_OK);
    assert_true(b.leg[1][2].mass == t.leg[1][2].mass && b.leg[0][1].mass == t.leg[0][1].mass);
    assert_true(b.mass == 68.0);
    /* toes alone: not used (no foot to join) */
    hints(&h, 1.70, 68.0, 0, &ft[1], 1);
    assert_int_equal(gd_kinetics_body(&h, st, &b, &pro, &err), GAIT_OK);
    assert_false(pro);
    assert_true(b.leg[0][2].mass == t.leg[0][2].mass);
    gait_kin_result_free(k);
}

/* The model fit's body (gd_fit_body): StreamInfo.model (9 links fit as 7,
 * its foot and toes the kinetics' merged foot), the mass when the fit takes
 * it, the prosthetic links; what the core fit accepts. */
static void test_fit_body(void **state)
{
    (void)state;
    gait_v1_SegmentParams pro[3] = { seg(gait_v1_SEGMENT_SHANK, 0.42, 1.2, 0.3, 0.012),
                                     seg(gait_v1_SEGMENT_FOOT, 0.16, 0.8, 0.4, 0.002),
                                     seg(gait_v1_SEGMENT_TOES, 0.06, 0.1, 0.5, 0.0001) };
    gd_body_hints h;
    hints(&h, 1.70, 68.0, 1, pro, 3);
    assert_int_equal(h.model, 7); /* MODEL_7_LINK (0) */
    h.model = 9;
    gait_fit_body b;
    gd_fit_body(&h, &b);
    assert_int_equal(b.variant, 7);
    assert_true(b.mass_kg == 68.0);
    assert_int_equal(b.prosthetic_side, GAIT_SIDE_RIGHT);
    assert_int_equal(b.prosthetic_mask, (1u << GAIT_FIT_LINK_SHANK) | (1u << GAIT_FIT_LINK_FOOT));
    assert_true(b.prosthetic[GAIT_FIT_LINK_SHANK].mass_kg == 1.2);
    /* the merged foot of test_foot_and_toes */
    assert_true(fabs(b.prosthetic[GAIT_FIT_LINK_FOOT].mass_kg - 0.9) < 1e-12);
    assert_true(fabs(b.prosthetic[GAIT_FIT_LINK_FOOT].com_fraction - 0.078 / 0.22) < 1e-9);
    assert_true(fabs(b.prosthetic[GAIT_FIT_LINK_FOOT].inertia_kgm2 - 0.0035112) < 1e-9);
    gait_error err;
    gait_fit *f = NULL;
    assert_int_equal(gait_fit_setup(&f, NULL, &err), GAIT_OK);
    assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_OK);
    /* 5 links, a mass the fit does not take (nominal then), no prosthesis */
    hints(&h, 1.70, 8.0, -1, NULL, 0);
    h.model = 5;
    gd_fit_body(&h, &b);
    assert_int_equal(b.variant, 5);
    assert_true(b.mass_kg == 0.0);
    assert_int_equal(b.prosthetic_mask, 0u);
    assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_OK);
    gait_fit_cleanup(f);
}

/* The worker's history of a stream's forces: a stride's samples take the
 * frame nearest in time (within half a frame), projected into the
 * stride's frame (M0 = x Fy - y Fx); frames overwritten by newer ones are
 * not found (NaN). */
static void test_force_history(void **state)
{
    (void)state;
    gait_kin_result *k = walk();
    const gait_stride *st = gait_kin_result_stride(k, 2);
    gd_force_hist h;
    memset(&h, 0, sizeof h);
    /* 100 Hz, the stride's frames exactly and 3 s of room */
    assert_int_equal(gd_force_hist_reserve(&h, 100.0, 3.0), GAIT_OK);
    for (size_t f = 0; f < 400; f++) {
        double t = st->start_time_s - 1.0 + (double)f * 0.01, v[GD_FOOT_VALUES];
        for (int q = 0; q < GD_FOOT_VALUES; q++)
            v[q] = NAN;
        /* the left foot only: 700 N up, 50 N along the heading, its centre
         * of pressure 0.3 m along the heading and on the floor */
        for (int c = 0; c < 3; c++) {
            v[c] = 700.0 * st->up[c] + 50.0 * st->heading[c];
            v[3 + c] = 0.3 * st->heading[c] + st->floor_y * st->up[c];
        }
        v[6] = 0.0;
        gd_force_hist_push(&h, t, v, 0);
    }
    static double grf[GAIT_STRIDE_MAX_RAW * 2 * 3];
    size_t got = gd_force_hist_stride(&h, st, grf);
    assert_int_equal(got, st->n_raw);
    for (size_t i = 0; i < st->n_raw; i++) {
        const double *g = &grf[i * 6];
        assert_true(fabs(g[0] - 50.0) < 1e-9 && fabs(g[1] - 700.0) < 1e-9);
        assert_true(fabs(g[2] - 0.3 * 700.0) < 1e-9); /* x Fy - y Fx, y = 0 */
        assert_true(isnan(grf[i * 6 + 3])); /* the right foot: none */
    }
    /* 2 s more: the stride's frames are overwritten (3 s of room) */
    for (size_t f = 400; f < 700; f++) {
        double v[GD_FOOT_VALUES];
        for (int q = 0; q < GD_FOOT_VALUES; q++)
            v[q] = 1.0;
        gd_force_hist_push(&h, st->start_time_s - 1.0 + (double)f * 0.01, v, 0);
    }
    assert_int_equal(gd_force_hist_stride(&h, st, grf), 0);
    assert_true(isnan(grf[0]));
    /* a contact's undecided frames given back (gait_dyn_live_plates_backfill):
     * to a foot without a force, merged where another plate has one (the
     * centres of pressure by vertical force), not where the sender's
     * FootForce holds it */
    {
        const double up[3] = { 0, 0, 1 };
        double v[GD_FOOT_VALUES];
        for (int q = 0; q < GD_FOOT_VALUES; q++)
            v[q] = NAN;
        gd_force_hist_push(&h, 10.00, v, 0);
        gd_force_hist_push(&h, 10.01, v, 2); /* the right foot a FootForce's (NaN here) */
        for (int q = 0; q < GAIT_DYN_FOOT_VALUES; q++)
            v[GAIT_DYN_FOOT_VALUES + q] = q < 3 ? (q == 2 ? 300.0 : 0.0) : q < 6 ? (q == 3 ? 1.0 : 0.0) : 0.0;
        gd_force_hist_push(&h, 10.02, v, 0); /* another plate under the right foot */
        static gait_dyn_live_backfill bf;
        bf.n = 3;
        for (int i = 0; i < 3; i++) {
            bf.e[i].age = 3u - (unsigned)i;
            bf.e[i].side = 1;
            const double w[GAIT_DYN_FOOT_VALUES] = { 0, 0, 100, 2.0, 0, 0, 0 };
            memcpy(bf.e[i].v, w, sizeof w);
        }
        gd_force_hist_backfill(&h, &bf, up);
        size_t n = h.n;
        const double *a = &h.v[((h.head + n - 3) % h.cap) * GD_FOOT_VALUES + GAIT_DYN_FOOT_VALUES];
        const double *b = &h.v[((h.head + n - 2) % h.cap) * GD_FOOT_VALUES + GAIT_DYN_FOOT_VALUES];
        const double *c = &h.v[((h.head + n - 1) % h.cap) * GD_FOOT_VALUES + GAIT_DYN_FOOT_VALUES];
        assert_true(a[2] == 100.0 && a[3] == 2.0); /* given */
        assert_true(isnan(b[2]));                  /* the sender's: kept */
        assert_true(c[2] == 400.0 && fabs(c[3] - (300.0 * 1.0 + 100.0 * 2.0) / 400.0) < 1e-12);
        assert_true(isnan(h.v[((h.head + n - 3) % h.cap) * GD_FOOT_VALUES])); /* the left: none */
    }
    gd_force_hist_free(&h);
    gd_force_hist_free(&h);
    gait_kin_result_free(k);
}

/* A lower-body set (no neck): nothing to estimate the ground's reaction
 * by, so a leg's kinetics only where it is measured. Given as measured
 * the reaction the whole body's solve estimated, each leg's moments are
 * those of that solve (a leg is solved from the ground up: the trunk does
 * not enter); given the left foot's only, the left's figures, the right's
 * NaN, the totals NaN. */
static void test_lower_body(void **state)
{
    (void)state;
    gait_kin_result *k = walk();
    gait_dyn_stride_work *w = NULL;
    gait_error err;
    assert_int_equal(gait_dyn_stride_work_setup(&w, &err), GAIT_OK);
    const gait_stride *st = gait_kin_result_stride(k, 1);
    gd_body_hints h;
    hints(&h, 1.75, 70.0, -1, NULL, 0);
    gait_v1_StrideKinetics full, both, left;
    assert_int_equal(gd_kinetics_fill(w, &h, st, NULL, &full, &err), GAIT_OK);
    const gait_dyn_result *r = gait_dyn_stride_work_result(w);
    assert_non_null(r);
    static double grf[GAIT_STRIDE_MAX_RAW * 2 * 3], grf_l[GAIT_STRIDE_MAX_RAW * 2 * 3];
    for (size_t i = 0; i < st->n_raw; i++)
        for (int sd = 0; sd < 2; sd++)
            for (int q = 0; q < 3; q++) {
                double v = r->source[i * 2 + (size_t)sd] != GAIT_DYN_SRC_NONE
                               ? r->grf[(i * 2 + (size_t)sd) * 3 + (size_t)q]
                               : NAN;
                grf[(i * 2 + (size_t)sd) * 3 + (size_t)q] = v;
                grf_l[(i * 2 + (size_t)sd) * 3 + (size_t)q] = sd == 0 ? v : NAN;
            }
    static gait_stride lower;
    lower = *st;
    for (size_t i = 0; i < lower.n_raw; i++)
        lower.raw_xy[i][GAIT_JOINT_NECK][0] = lower.raw_xy[i][GAIT_JOINT_NECK][1] = NAN;
    assert_int_equal(gd_kinetics_fill(w, &h, &lower, grf, &both, &err), GAIT_OK);
    assert_true(both.measured == 1.0f);
    double worst = 0.0;
    for (int sd = 0; sd < 2; sd++) {
        worst = fmax(worst, rel(both.j2_hip[sd], full.j2_hip[sd]));
        worst = fmax(worst, rel(both.j2_knee[sd], full.j2_knee[sd]));
        worst = fmax(worst, rel(both.j2_ankle[sd], full.j2_ankle[sd]));
    }
    print_message("a lower-body stride given the estimated reaction: J2 within %.2g\n", worst);
    assert_true(worst < 1e-5);
    assert_int_equal(gd_kinetics_fill(w, &h, &lower, grf_l, &left, &err), GAIT_OK);
    assert_true(rel(left.j2_knee[0], full.j2_knee[0]) < 1e-5 &&
                rel(left.j2_ankle[0], full.j2_ankle[0]) < 1e-5);
    assert_true(isnan(left.j2_hip[1]) && isnan(left.j2_knee[1]) && isnan(left.work_pos[1]));
    assert_true(isnan(left.j3_total) && isnan(left.j4_total) && isnan(left.com_loss));
    assert_true(left.measured > 0.0f && left.measured < 1.0f);
    /* core's summary: the right leg down without a force, its joints NaN */
    gait_dyn_body body;
    assert_int_equal(gait_dyn_body_default(&body, 7, 2, 1.75, 70.0, &err), GAIT_OK);
    double ev[GAIT_DYN_N_SIG_ENERGY];
    gait_dyn_stride_summary ss;
    assert_int_equal(gait_dyn_stride_energy_body(w, &lower, &body, grf_l, ev, &ss, &err), GAIT_OK);
    assert_true(ss.no_force[0] == 0 && ss.no_force[1] > st->n_raw / 10);
    assert_true(ss.legs_unknown == 2u);
    assert_true((ss.flags & GAIT_DYN_STRIDE_LEG_UNKNOWN) && isnan(ss.joint[1][GAIT_DYN_KNEE].crit.J2) &&
                isnan(ss.total.J2) && isfinite(ss.joint[0][GAIT_DYN_KNEE].crit.J2));
    print_message("the left foot's only: right foot down %zu of %zu samples without a force, "
                  "measured share %.3f\n", ss.no_force[1], st->n_raw, (double)left.measured);
    gait_dyn_stride_work_cleanup(w);
    gait_kin_result_free(k);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mass_invariance_and_prosthesis),
        cmocka_unit_test(test_foot_and_toes),
        cmocka_unit_test(test_fit_body),
        cmocka_unit_test(test_force_history),
        cmocka_unit_test(test_lower_body),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
