/* Deviation curves of a stride of the kinematics pipeline (gait/kin.h). */
#include <math.h>
#include <string.h>

#include "gait/deviation.h"
#include "gait/kin.h"

/* The pelvis slot: the pelvic tilt where the pelvis markers measured it
 * (GAIT_STRIDE_PELVIS_TILT), else the trunk's tilt stands in (markerless
 * trackers and the joint-centre sets have no pelvis orientation). */
static const double *pelvis_curve(const struct gait_stride *st)
{
    return (st->quality.flags & GAIT_STRIDE_PELVIS_TILT) ? st->pelvis_tilt_deg
                                                         : st->segment_deg[GAIT_SEG_TRUNK];
}

void gait_dev_curves_from_stride(const struct gait_stride *st, double *curves)
{
    int left = st->side == GAIT_SIDE_LEFT;
    memcpy(curves + GAIT_DEV_PELVIS * GAIT_DEV_POINTS, pelvis_curve(st),
           GAIT_DEV_POINTS * sizeof *curves);
    memcpy(curves + GAIT_DEV_HIP * GAIT_DEV_POINTS,
           st->joint_deg[left ? GAIT_ANGLE_HIP_L : GAIT_ANGLE_HIP_R],
           GAIT_DEV_POINTS * sizeof *curves);
    memcpy(curves + GAIT_DEV_KNEE * GAIT_DEV_POINTS,
           st->joint_deg[left ? GAIT_ANGLE_KNEE_L : GAIT_ANGLE_KNEE_R],
           GAIT_DEV_POINTS * sizeof *curves);
    memcpy(curves + GAIT_DEV_ANKLE * GAIT_DEV_POINTS,
           st->joint_deg[left ? GAIT_ANGLE_ANKLE_L : GAIT_ANGLE_ANKLE_R],
           GAIT_DEV_POINTS * sizeof *curves);
}

/* The opposite leg's cycle within the stride: from its strike at the
 * fraction opp_foot_strike, wrapped around the stride (a stride is one
 * cycle of both legs; the wrap joins 100 % to 0 %, the same instant of the
 * next cycle in steady walking), linearly interpolated at 0..100 % of that
 * leg's cycle. */
int gait_dev_curves_opposite(const struct gait_stride *st, double *curves)
{
    for (size_t i = 0; i < (size_t)GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS; i++)
        curves[i] = NAN;
    double ofs = st->opp_foot_strike;
    if (!isfinite(ofs) || ofs <= 0.0 || ofs >= 1.0)
        return -1;
    int left = st->side != GAIT_SIDE_LEFT; /* the opposite leg */
    const double *src[GAIT_DEV_N_JOINTS] = {
        pelvis_curve(st),
        st->joint_deg[left ? GAIT_ANGLE_HIP_L : GAIT_ANGLE_HIP_R],
        st->joint_deg[left ? GAIT_ANGLE_KNEE_L : GAIT_ANGLE_KNEE_R],
        st->joint_deg[left ? GAIT_ANGLE_ANKLE_L : GAIT_ANGLE_ANKLE_R],
    };
    const int last = GAIT_DEV_POINTS - 1; /* 100: the same instant as 0 */
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        for (int t = 0; t < GAIT_DEV_POINTS; t++) {
            double u = ofs * last + (double)t; /* stride sample, wraps at 100 */
            if (u >= last)
                u -= last;
            int i0 = (int)u;
            double f = u - i0;
            double a = src[j][i0], b = src[j][i0 + 1 <= last ? i0 + 1 : last];
            curves[(size_t)j * GAIT_DEV_POINTS + (size_t)t] = f > 0.0 ? a + f * (b - a) : a;
        }
    return 0;
}
