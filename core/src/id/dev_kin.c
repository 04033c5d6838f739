/* Deviation curves of a stride of the kinematics pipeline (gait/kin.h). */
#include <string.h>

#include "gait/deviation.h"
#include "gait/kin.h"

void gait_dev_curves_from_stride(const struct gait_stride *st, double *curves)
{
    int left = st->side == GAIT_SIDE_LEFT;
    /* the trunk's tilt stands in for the pelvis (markerless trackers and
     * the joint-centre sets have no pelvis orientation) */
    memcpy(curves + GAIT_DEV_PELVIS * GAIT_DEV_POINTS, st->segment_deg[GAIT_SEG_TRUNK],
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
