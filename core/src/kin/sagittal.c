/* The sagittal frame: vertical and direction of progression from the data. */
#include <math.h>
#include <string.h>

#include "gait/kin.h"
#include "kin/kin_internal.h"


static const int foot_joints[] = {GAIT_JOINT_ANKLE_L, GAIT_JOINT_HEEL_L, GAIT_JOINT_TOE_L,
                                  GAIT_JOINT_ANKLE_R, GAIT_JOINT_HEEL_R, GAIT_JOINT_TOE_R};

double kin_jump_limit(double rate)
{
    double d = 8.0 / rate;
    return d > 0.15 ? d : 0.15;
}

void kin_stats_disp(kin_stats *st, const double *prev, const double *row, double jump, double sign)
{
    const double *p = row + 3 * GAIT_JOINT_PELVIS, *q = prev + 3 * GAIT_JOINT_PELVIS;
    if (!kin_fin3(p) || !kin_fin3(q))
        return;
    double d[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
    if (kin_dot3(d, d) > jump * jump)
        return;
    for (int k = 0; k < 3; k++)
        st->disp[k] += sign * d[k];
    st->n_disp += sign;
}

void kin_stats_points(kin_stats *st, const double *row, double sign)
{
    kin_stats_points_up(st, row, sign);
    kin_stats_foot_dir(st, row, sign);
}

void kin_stats_points_up(kin_stats *st, const double *row, double sign)
{
    /* the trunk's points: the pelvis and the neck, else the pelvis axis'
     * top (a lower-body set: up the pelvis as the neck would be) */
    static const int trunk[] = {GAIT_JOINT_PELVIS, GAIT_JOINT_NECK};
    for (int q = 0; q < 2; q++) {
        const double *t = row + 3 * trunk[q];
        if (q == 1 && !kin_fin3(t))
            t = row + 3 * GAIT_JOINT_PELVIS_UP;
        if (kin_fin3(t)) {
            for (int k = 0; k < 3; k++)
                st->trunk[k] += sign * t[k];
            st->n_trunk += sign;
        }
    }
    for (size_t q = 0; q < sizeof foot_joints / sizeof *foot_joints; q++) {
        const double *f = row + 3 * foot_joints[q];
        if (kin_fin3(f)) {
            for (int k = 0; k < 3; k++)
                st->feet[k] += sign * f[k];
            st->n_feet += sign;
        }
    }
}

void kin_stats_foot_dir(kin_stats *st, const double *row, double sign)
{
    for (int s = 0; s < 2; s++) {
        int off = s * GAIT_JOINT_SIDE_OFFSET;
        const double *h = row + 3 * (GAIT_JOINT_HEEL_L + off), *t = row + 3 * (GAIT_JOINT_TOE_L + off);
        if (!kin_fin3(h))
            h = row + 3 * (GAIT_JOINT_ANKLE_L + off);
        if (kin_fin3(h) && kin_fin3(t)) {
            for (int k = 0; k < 3; k++)
                st->foot_dir[k] += sign * (t[k] - h[k]);
            st->n_foot_dir += sign;
        }
    }
}

void kin_stats_range(kin_stats *st, const kin_src *src, size_t first, size_t n, double rate)
{
    memset(st, 0, sizeof *st);
    double jump = kin_jump_limit(rate);
    for (size_t a = first; a < first + n; a++) {
        if (a > first)
            kin_stats_disp(st, kin_src_at(src, a - 1), kin_src_at(src, a), jump, 1.0);
        kin_stats_points(st, kin_src_at(src, a), 1.0);
    }
}

int kin_frame_from_stats(const kin_stats *st, int up_axis, int up_sign, gait_sagittal_frame *out,
                         gait_error *err)
{
    gait_sagittal_frame F;
    memset(&F, 0, sizeof F);
    /* Progression: the mean velocity of the pelvis (sum of its plausible
     * frame-to-frame displacements), whose sway averages out over a step. */
    double disp[3];
    memcpy(disp, st->disp, sizeof disp);
    /* Vertical: given, or the mean direction from the feet to the trunk
     * (pelvis and neck) less its component along the progression (toes and
     * ankles are ahead of the trunk on average): robust to any lab axes and
     * to walking towards a camera. */
    int given = up_axis >= 0 && up_axis <= 2 && (up_sign == 1 || up_sign == -1);
    if (given && st->n_trunk > 0.5 && st->n_feet > 0.5) {
        /* a given vertical the body contradicts (a capture system's
         * StreamInfo, a format's convention): replaced by the lab axis
         * nearest the feet-to-trunk direction b, else inferred below */
        double b[3];
        for (int k = 0; k < 3; k++)
            b[k] = st->trunk[k] / st->n_trunk - st->feet[k] / st->n_feet;
        if (kin_up_check(b, &up_axis, &up_sign)) {
            F.up_contradicted = 1;
            given = up_axis >= 0;
        }
    }
    if (given) {
        F.up[up_axis] = (double)up_sign;
    } else {
        if (!(st->n_trunk > 0.5) || !(st->n_feet > 0.5))
            return gait_error_set(err, GAIT_ENODATA,
                                  "sagittal frame: no valid trunk and foot points to infer the "
                                  "vertical");
        for (int k = 0; k < 3; k++)
            F.up[k] = st->trunk[k] / st->n_trunk - st->feet[k] / st->n_feet;
        double pa[3];
        memcpy(pa, disp, sizeof pa);
        if (sqrt(kin_dot3(pa, pa)) >= 0.3 && kin_unit3(pa) == 0) {
            double d = kin_dot3(F.up, pa);
            for (int k = 0; k < 3; k++)
                F.up[k] -= d * pa[k];
        }
        if (kin_unit3(F.up) != 0)
            return gait_error_set(err, GAIT_ENODATA, "sagittal frame: trunk and feet coincide");
        F.up_inferred = 1;
    }
    double du = kin_dot3(disp, F.up);
    double h[3];
    for (int k = 0; k < 3; k++)
        h[k] = disp[k] - du * F.up[k];
    F.path_length_m = sqrt(kin_dot3(h, h));
    if (F.path_length_m < 0.3) {
        /* Treadmill or walking on the spot: the feet point forward. */
        double fd = kin_dot3(st->foot_dir, F.up);
        for (int k = 0; k < 3; k++)
            h[k] = st->foot_dir[k] - fd * F.up[k];
        F.treadmill = 1;
    }
    if (kin_unit3(h) != 0)
        return gait_error_set(err, GAIT_ENODATA,
                              "sagittal frame: no progression (the pelvis does not move and no "
                              "heel->toe direction is known)");
    memcpy(F.forward, h, sizeof h);
    kin_cross3(F.forward, F.up, F.lateral);
    F.floor_up = 0.0;
    *out = F;
    return GAIT_OK;
}

int kin_frame_estimate(const kin_src *src, size_t first, size_t n, double rate, int up_axis,
                       int up_sign, gait_sagittal_frame *out, gait_error *err)
{
    kin_stats st;
    kin_stats_range(&st, src, first, n, rate);
    return kin_frame_from_stats(&st, up_axis, up_sign, out, err);
}

int gait_sagittal_frame_estimate(const gait_kin_joints *j, size_t first, size_t n,
                                 const gait_kin_options *o, gait_sagittal_frame *out,
                                 gait_error *err)
{
    if (!j || !out || first + n > j->n_frames || n == 0)
        return gait_error_set(err, GAIT_EINVAL, "sagittal frame: frames %zu..%zu out of %zu",
                              first, first + n, j ? j->n_frames : 0);
    kin_src src = {j->xyz, j->n_frames};
    int ax = o && o->up_axis >= 0 ? o->up_axis : j->up_axis;
    int sg = o && o->up_axis >= 0 ? o->up_sign : j->up_sign;
    gait_sagittal_frame F;
    int rc = kin_frame_estimate(&src, first, n, j->rate_hz, ax, sg, &F, err);
    if (rc != GAIT_OK)
        return gait_error_prefix(err, "frames %zu..%zu: ", first, first + n), rc;
    /* Floor: the lowest valid foot point of the window along up. */
    double fl = INFINITY;
    for (size_t a = first; a < first + n; a++) {
        const double *row = j->xyz + a * KIN_J * 3;
        for (size_t q = 0; q < sizeof foot_joints / sizeof *foot_joints; q++) {
            const double *p = row + 3 * foot_joints[q];
            if (kin_fin3(p) && kin_dot3(p, F.up) < fl)
                fl = kin_dot3(p, F.up);
        }
    }
    F.floor_up = isfinite(fl) ? fl : 0.0;
    *out = F;
    return GAIT_OK;
}

void gait_sagittal_project(const gait_sagittal_frame *f, const double p[3], double xy[2])
{
    xy[0] = kin_dot3(p, f->forward);
    xy[1] = kin_dot3(p, f->up) - f->floor_up;
}
