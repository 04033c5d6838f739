/* Signature input from a stride of the kinematics pipeline: its curves and
 * spatiotemporal parameters, and its body dimensions as the kinematics
 * measure them (gait_stride_body_dims, gait_kin_joints_body_dims). */
#include "gait/kin.h"
#include "gait/signature.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* 101 samples; a loop, not memcpy, keeps GCC's bounds analysis quiet
 * under the sanitizers (a false -Warray-bounds on the row index) */
static void copy_curve(double *dst, const double *src)
{
    for (size_t t = 0; t < GAIT_SIG_POINTS; t++)
        dst[t] = src[t];
}

/* The signature's body dimensions from the pipeline's. */
static void set_dims(gait_sig_input *in, const gait_body_dims *d)
{
    for (int sd = 0; sd < 2; sd++) {
        in->thigh_m[sd] = d->thigh_m[sd];
        in->shank_m[sd] = d->shank_m[sd];
        in->foot_m[sd] = d->foot_m[sd];
    }
    in->trunk_m = d->trunk_m;
    in->hip_width_m = d->hip_width_m;
    in->shoulder_width_m = d->shoulder_width_m;
}

int gait_sig_from_stride(const struct gait_stride *s, gait_sig_input *in, gait_error *err)
{
    if (!s || !in)
        return gait_error_set(err, GAIT_EINVAL, "gait_sig_from_stride: NULL argument");
    if (s->side != GAIT_SIDE_LEFT && s->side != GAIT_SIDE_RIGHT)
        return gait_error_set(err, GAIT_EINVAL, "gait_sig_from_stride: stride without a side");
    gait_sig_input_init(in);
    /* 3D over the trial or the stream's buffer, widths included (else
     * sagittal over the stride) */
    gait_body_dims d;
    gait_stride_body_dims(s, &d);
    set_dims(in, &d);
    in->stature_m = gait_body_dims_stature(&d);
    /* curves: [0] the stride's side, [1] the other side */
    for (int k = 0; k < 2; k++) {
        int left = (s->side == GAIT_SIDE_LEFT) == (k == 0);
        int ja = left ? 0 : 3;
        int seg_thigh = left ? GAIT_SEG_THIGH_L : GAIT_SEG_THIGH_R;
        int seg_shank = left ? GAIT_SEG_SHANK_L : GAIT_SEG_SHANK_R;
        copy_curve(in->curve[k][GAIT_SIG_HIP], s->joint_deg[ja + 0]);
        copy_curve(in->curve[k][GAIT_SIG_KNEE], s->joint_deg[ja + 1]);
        copy_curve(in->curve[k][GAIT_SIG_ANKLE], s->joint_deg[ja + 2]);
        copy_curve(in->curve[k][GAIT_SIG_TRUNK], s->segment_deg[GAIT_SEG_TRUNK]);
        copy_curve(in->curve[k][GAIT_SIG_THIGH], s->segment_deg[seg_thigh]);
        copy_curve(in->curve[k][GAIT_SIG_SHANK], s->segment_deg[seg_shank]);
    }
    const gait_spatiotemporal *st = &s->st;
    in->cadence_spm = st->cadence_steps_min;
    in->stride_length_m = st->stride_length_m;
    in->speed_mps = st->speed_m_s;
    in->stance_pct[0] = st->stance_pct;
    /* the other foot's swing is this side's single support */
    in->stance_pct[1] = isfinite(st->single_support_pct) ? 100.0 - st->single_support_pct : NAN;
    in->double_support_pct = st->double_support_pct;
    /* step-time symmetry: step time over the other step's time (1 = even) */
    if (isfinite(st->step_time_s) && isfinite(st->stride_time_s) &&
        st->stride_time_s > st->step_time_s && st->step_time_s > 0.0) {
        double a = st->step_time_s, b = st->stride_time_s - st->step_time_s;
        in->symmetry = a < b ? a / b : b / a;
    }
    in->stride_time_s = st->stride_time_s;
    return GAIT_OK;
}

int gait_sig_lengths_from_joints(const struct gait_kin_joints *j, size_t first, size_t n,
                                 gait_sig_input *in, gait_error *err)
{
    if (!j || !in || !j->xyz)
        return gait_error_set(err, GAIT_EINVAL, "gait_sig_lengths_from_joints: NULL argument");
    gait_body_dims d; /* which checks the frame range */
    int rc = gait_kin_joints_body_dims(j, first, n, &d, err);
    if (rc)
        return rc;
    set_dims(in, &d);
    if (isnan(in->stature_m)) {
        double leg = 0.5 * (in->thigh_m[0] + in->shank_m[0] + in->thigh_m[1] + in->shank_m[1]);
        in->stature_m = leg + in->trunk_m;
    }
    return GAIT_OK;
}
