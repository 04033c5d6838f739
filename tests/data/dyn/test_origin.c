/* Inverse dynamics do not depend on where the lab's origin is, nor on
 * which way its axes point about the vertical: the same walk moved across
 * the walkway by 1 m or 5 m, or turned by 30 deg about a vertical axis
 * through a point 3 m away, must give the same joint moments, forces and
 * stride lengths (to rounding and the filters' edge handling). The check is
 * independent of our numbers: it is the physics' invariance under a rigid
 * motion of the lab, applied to every input (markers, the plates' centres
 * of pressure, force vectors and corners).
 *
 * Why a test: the sagittal x was once p . f_i with a heading f_i of its own
 * per frame; a lab origin d across the walkway then added d sin(f_i - F) to
 * every x, a fixed point appeared to move as the heading wandered, and the
 * moments of gait-pig.c3d's right stride changed by 15 % with the origin
 * 1 m aside (peak ankle 80.1 N m -> 91.8), subject01's with estimated
 * forces by 40 % (kinematics, core/src/kin/analyse.c).
 *
 * Trials: gait-pig.c3d with its plates (a lower-body Plug-in Gait set) and
 * UCalgary Kinect sub1 Run1 (forces estimated from the whole body). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait/invdyn.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "gait/model.h"
#include "gait/trial.h"
#include "testutil.h"

typedef struct moved {
    double R[9], d[3]; /* p' = R p + d */
} moved;

/* a turn by deg about the vertical axis `up` (0, 1, 2) and a shift */
static moved make(int up, double deg, double dx, double dy, double dz)
{
    moved m;
    memset(&m, 0, sizeof m);
    int a = (up + 1) % 3, b = (up + 2) % 3;
    double c = cos(deg * M_PI / 180.0), s = sin(deg * M_PI / 180.0);
    m.R[up * 3 + up] = 1.0;
    m.R[a * 3 + a] = c;
    m.R[a * 3 + b] = -s;
    m.R[b * 3 + a] = s;
    m.R[b * 3 + b] = c;
    m.d[0] = dx;
    m.d[1] = dy;
    m.d[2] = dz;
    return m;
}

static void apply(const moved *m, double *p, int translate)
{
    double q[3];
    for (int i = 0; i < 3; i++)
        q[i] = m->R[i * 3] * p[0] + m->R[i * 3 + 1] * p[1] + m->R[i * 3 + 2] * p[2] + (translate ? m->d[i] : 0.0);
    memcpy(p, q, sizeof q);
}

static void move_trial(gait_trial *t, const moved *m)
{
    double *xyz = gait_trial_xyz(t);
    size_t np = gait_trial_n_frames(t) * gait_trial_n_points(t);
    for (size_t i = 0; i < np; i++)
        if (isfinite(xyz[3 * i]))
            apply(m, xyz + 3 * i, 1);
    for (size_t p = 0; p < gait_trial_n_plates(t); p++) {
        gait_force_sample *fs = gait_trial_plate(t, p);
        for (size_t k = 0; k < gait_trial_plate_samples(t); k++) {
            apply(m, fs[k].force, 0);
            if (isfinite(fs[k].cop[0]))
                apply(m, fs[k].cop, 1);
        }
        double *c = gait_trial_plate_corners(t, p);
        for (int k = 0; c && k < 4; k++)
            if (isfinite(c[3 * k]))
                apply(m, c + 3 * k, 1);
    }
}

typedef struct run {
    gait_dyn_result *r;
    size_t n_strides;
    double stride_len[32];
} run;

static int analyse(const char *path, const moved *m, run *out)
{
    gait_error err;
    gait_trial *t = NULL;
    gait_kin_result *k = NULL;
    gait_dyn_motion mo;
    gait_dyn_plane pl;
    gait_dyn_body body;
    memset(&mo, 0, sizeof mo);
    memset(out, 0, sizeof *out);
    int rc = gait_trial_read(path, &t, &err);
    if (!rc && m)
        move_trial(t, m);
    if (!rc)
        rc = gait_kin_analyse_trial(t, NULL, &k, &err);
    if (!rc)
        rc = gait_dyn_motion_from_kin(k, &mo, &pl, &err);
    if (!rc)
        rc = gait_dyn_body_default(&body, 7, GAIT_BSP_DEMPSTER_WINTER, 1.75, 70.0, &err);
    if (!rc)
        rc = gait_dyn_solve(&body, &mo, gait_trial_n_plates(t) ? t : NULL, &pl, NULL, &out->r, &err);
    if (!rc) {
        out->n_strides = gait_kin_result_n_strides(k);
        for (size_t i = 0; i < out->n_strides && i < 32; i++)
            out->stride_len[i] = gait_kin_result_stride(k, i)->st.stride_length_m;
    }
    if (rc)
        fprintf(stderr, "%s: %s\n", path, err.msg);
    gait_dyn_motion_release(&mo);
    gait_kin_result_free(k);
    gait_trial_free(t);
    return rc;
}

/* the largest difference of the sagittal moments over the frames both have,
 * over the largest moment of the reference */
static double moment_diff(const gait_dyn_result *a, const gait_dyn_result *b, double *peak)
{
    double dmax = 0, pmax = 0;
    size_t n = a->n_frames < b->n_frames ? a->n_frames : b->n_frames;
    for (size_t q = 0; q < n * 2 * GAIT_DYN_MAX_JOINTS; q++) {
        double x = a->moment[q], y = b->moment[q];
        if (isfinite(x) && isfinite(y)) {
            dmax = fmax(dmax, fabs(x - y));
            pmax = fmax(pmax, fabs(x));
        }
    }
    *peak = pmax;
    return pmax > 0 ? dmax / pmax : NAN;
}

static void check(const char *rel, int up)
{
    char path[4096];
    if (!gait_test_data_path(path, sizeof path, rel))
        return;
    run base;
    if (analyse(path, NULL, &base)) {
        GAIT_CHECK(0, "%s: analysis failed", rel);
        return;
    }
    /* across the walkway (the lateral axis of a walk along the first
     * horizontal axis), further, and turned about a vertical axis 3 m away */
    int lat = (up + 2) % 3, fwd = (up + 1) % 3;
    double s1[3] = { 0, 0, 0 }, s5[3] = { 0, 0, 0 }, s3[3] = { 0, 0, 0 };
    s1[lat] = 1.0;
    s5[lat] = 5.0;
    s5[fwd] = -2.0;
    s3[lat] = 3.0;
    moved ms[3] = { make(up, 0, s1[0], s1[1], s1[2]), make(up, 0, s5[0], s5[1], s5[2]),
                    make(up, 30, s3[0], s3[1], s3[2]) };
    static const char *what[3] = { "1 m across", "5 m across, 2 m back", "turned 30 deg, 3 m across" };
    for (int i = 0; i < 3; i++) {
        run mv;
        if (analyse(path, &ms[i], &mv)) {
            GAIT_CHECK(0, "%s %s: analysis failed", rel, what[i]);
            continue;
        }
        double peak, d = moment_diff(base.r, mv.r, &peak);
        double dl = 0;
        GAIT_CHECK(mv.n_strides == base.n_strides, "%s %s: %zu strides, %zu unmoved", rel, what[i], mv.n_strides,
                   base.n_strides);
        for (size_t s = 0; s < base.n_strides && s < mv.n_strides && s < 32; s++)
            dl = fmax(dl, fabs(mv.stride_len[s] - base.stride_len[s]));
        printf("%s, %s: moments differ by %.2g of the peak (%.1f N m), stride lengths by %.2g m\n", rel, what[i], d,
               peak, dl);
        GAIT_CHECK(d < 1e-6, "%s %s: moments differ by %.3g of the peak", rel, what[i], d);
        GAIT_CHECK(dl < 1e-6, "%s %s: stride lengths differ by %.3g m", rel, what[i], dl);
        gait_dyn_result_free(mv.r);
    }
    gait_dyn_result_free(base.r);
}

int main(void)
{
    gait_test_require_data();
    check("c3d/gait-pig.c3d", 2); /* +Z up */
    check("kinect-ucalgary/sub1/Run1/subject1_Seq_1_Gen_F_GeometricPositions_N.csv", 1); /* +Y up */
    return gait_test_report();
}
