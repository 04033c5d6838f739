/* Body dimensions from raw 3D joint centres (gait_body_dims of gait/kin.h),
 * shared by the batch pipeline, the stream and the signature's
 * gait_sig_lengths_from_joints, so that a template enrolled from a file and
 * a live probe measure a walker the same way. */
#include <math.h>

#include "base/la.h"
#include "kin_internal.h"

/* L_ab = median_f |p_a(f) - p_b(f)|, over the frames f in which both joints
 * are finite (the ring and the batch hold NaN for a joint not measured).
 * The median, not the mean: a markerless tracker puts a joint on the wrong
 * limb for a few frames of a walk. Over at most GAIT_BODY_DIMS_FRAMES
 * frames evenly spread over the range (f_i = first + floor(i n / m)): the
 * stream measures its whole buffer at every analysis (650 frames at
 * 100 Hz), and that took as long as the rest of the analysis: 128 frames
 * cost 0.16 us per frame pushed at 100 Hz, and the median's standard error over them
 * is 0.11 of the tracker's noise (1.25 sigma / sqrt(m)). */
static double median_dist3(const kin_src *src, size_t first, size_t n, int a, int b)
{
    double v[GAIT_BODY_DIMS_FRAMES];
    size_t m = n < GAIT_BODY_DIMS_FRAMES ? n : GAIT_BODY_DIMS_FRAMES, c = 0;
    for (size_t i = 0; i < m; i++) {
        const double *row = kin_src_at(src, first + i * n / m);
        const double *p = row + 3 * a, *q = row + 3 * b;
        double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
        double d = sqrt(dx * dx + dy * dy + dz * dz);
        if (isfinite(d))
            v[c++] = d;
    }
    return c ? gait_la_median(v, c) : NAN;
}

void kin_body_dims(const kin_src *src, size_t first, size_t n, gait_body_dims *out)
{
    for (int sd = 0; sd < 2; sd++) {
        gait_side side = sd ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        int hip = gait_joint_side(GAIT_JOINT_HIP_L, side), knee = gait_joint_side(GAIT_JOINT_KNEE_L, side);
        int ank = gait_joint_side(GAIT_JOINT_ANKLE_L, side), toe = gait_joint_side(GAIT_JOINT_TOE_L, side);
        out->thigh_m[sd] = median_dist3(src, first, n, hip, knee);
        out->shank_m[sd] = median_dist3(src, first, n, knee, ank);
        out->foot_m[sd] = median_dist3(src, first, n, ank, toe);
    }
    out->trunk_m = median_dist3(src, first, n, GAIT_JOINT_PELVIS, GAIT_JOINT_NECK);
    out->hip_width_m = median_dist3(src, first, n, GAIT_JOINT_HIP_L, GAIT_JOINT_HIP_R);
    out->shoulder_width_m = median_dist3(src, first, n, GAIT_JOINT_SHOULDER_L, GAIT_JOINT_SHOULDER_R);
    out->n_frames = n;
}

void kin_body_dims_unknown(gait_body_dims *out)
{
    for (int sd = 0; sd < 2; sd++)
        out->thigh_m[sd] = out->shank_m[sd] = out->foot_m[sd] = NAN;
    out->trunk_m = out->hip_width_m = out->shoulder_width_m = NAN;
    out->n_frames = 0;
}

int gait_kin_joints_body_dims(const gait_kin_joints *j, size_t first, size_t n,
                              gait_body_dims *out, gait_error *err)
{
    if (!j || !out || !j->xyz)
        return gait_error_set(err, GAIT_EINVAL, "gait_kin_joints_body_dims: NULL argument");
    if (first > j->n_frames || n > j->n_frames - first || n == 0)
        return gait_error_set(err, GAIT_EINVAL, "gait_kin_joints_body_dims: frames %zu+%zu of %zu",
                              first, n, j->n_frames);
    kin_src src = { j->xyz, j->n_frames };
    kin_body_dims(&src, first, n, out);
    /* a joint the marker set lacks: unknown, whatever its samples hold */
    const unsigned char *pr = j->present;
    for (int sd = 0; sd < 2; sd++) {
        gait_side side = sd ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        int hip = gait_joint_side(GAIT_JOINT_HIP_L, side), knee = gait_joint_side(GAIT_JOINT_KNEE_L, side);
        int ank = gait_joint_side(GAIT_JOINT_ANKLE_L, side), toe = gait_joint_side(GAIT_JOINT_TOE_L, side);
        if (!pr[hip] || !pr[knee])
            out->thigh_m[sd] = NAN;
        if (!pr[knee] || !pr[ank])
            out->shank_m[sd] = NAN;
        if (!pr[ank] || !pr[toe])
            out->foot_m[sd] = NAN;
    }
    if (!pr[GAIT_JOINT_PELVIS] || !pr[GAIT_JOINT_NECK])
        out->trunk_m = NAN;
    if (!pr[GAIT_JOINT_HIP_L] || !pr[GAIT_JOINT_HIP_R])
        out->hip_width_m = NAN;
    if (!pr[GAIT_JOINT_SHOULDER_L] || !pr[GAIT_JOINT_SHOULDER_R])
        out->shoulder_width_m = NAN;
    return GAIT_OK;
}
