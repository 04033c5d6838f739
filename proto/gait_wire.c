/* gaitwire: gait_stride <-> StrideRecord (gait_wire.h). */
#include "gait_wire.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

double gait_wire_ns_span_s(int64_t from_ns, int64_t to_ns)
{
    return (double) ((uint64_t) to_ns - (uint64_t) from_ns) * 1e-9;
}

int64_t gait_wire_ns_after(int64_t t0_ns, double s)
{
    double d = s * 1e9;
    int64_t r;
    /* 9.2e18 < 2^63: llround stays defined */
    if (!(fabs(d) < 9.2e18) || __builtin_add_overflow(t0_ns, (int64_t) llround(d), &r))
        return d > 0 ? INT64_MAX : INT64_MIN;
    return r;
}

float gait_wire_stride_quality(const gait_stride *s)
{
    double q = 1.0 - 2.0 * s->quality.filled_fraction;
    if (s->quality.nan_count)
        q *= 0.5;
    if (!isfinite(q) || q < 0)
        q = 0;
    if (q > 1)
        q = 1;
    return (float) q;
}

static double known(double v)
{
    return isfinite(v) && v > 0 ? v : NAN;
}

static void fill_nan(double *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        x[i] = NAN;
}

int gait_wire_stride_from_record(const gait_v1_StrideRecord *w, gait_stride *s)
{
    memset(s, 0, offsetof(gait_stride, raw_xy));
    s->side = w->side == gait_v1_SIDE_RIGHT ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
    s->start_time_s = 0.0;
    /* a record gaitd's checks have not seen may hold any two times */
    s->end_time_s = w->end_ns > w->start_ns ? gait_wire_ns_span_s(w->start_ns, w->end_ns)
                                            : w->stride_time_s;
    s->foot_off = w->foot_off;
    s->opp_foot_off = w->opp_foot_off;
    s->opp_foot_strike = w->opp_foot_strike;
    s->source = GAIT_EVSRC_COORD;
    fill_nan(&s->segment_deg[0][0], GAIT_SEG_COUNT * GAIT_STRIDE_POINTS);
    fill_nan(&s->joint_deg[0][0], GAIT_ANGLE_COUNT * GAIT_STRIDE_POINTS);
    fill_nan(s->pelvis_tilt_deg, GAIT_STRIDE_POINTS);
    int have_pelvis = 0;
    for (uint32_t i = 0; i < w->curves._length; i++) {
        const gait_v1_AngleCurve *c = &w->curves._buffer[i];
        int right = c->side == gait_v1_SIDE_RIGHT;
        double *dst = NULL;
        switch (c->channel) {
        case gait_v1_ANGLE_TRUNK: dst = s->segment_deg[GAIT_SEG_TRUNK]; break;
        case gait_v1_ANGLE_THIGH: dst = s->segment_deg[right ? GAIT_SEG_THIGH_R : GAIT_SEG_THIGH_L]; break;
        case gait_v1_ANGLE_SHANK: dst = s->segment_deg[right ? GAIT_SEG_SHANK_R : GAIT_SEG_SHANK_L]; break;
        case gait_v1_ANGLE_FOOT: dst = s->segment_deg[right ? GAIT_SEG_FOOT_R : GAIT_SEG_FOOT_L]; break;
        case gait_v1_ANGLE_HIP: dst = s->joint_deg[right ? GAIT_ANGLE_HIP_R : GAIT_ANGLE_HIP_L]; break;
        case gait_v1_ANGLE_KNEE: dst = s->joint_deg[right ? GAIT_ANGLE_KNEE_R : GAIT_ANGLE_KNEE_L]; break;
        case gait_v1_ANGLE_ANKLE: dst = s->joint_deg[right ? GAIT_ANGLE_ANKLE_R : GAIT_ANGLE_ANKLE_L]; break;
        case gait_v1_ANGLE_PELVIS:
            dst = s->pelvis_tilt_deg;
            have_pelvis = 1;
            break;
        }
        if (dst)
            for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
                dst[p] = c->deg[p];
    }
    s->n_raw = 0;
    s->raw_dt_s = 0;
    /* the sender's body dimensions (0 from an older sender: unknown) */
    gait_body_dims *d = &s->dims;
    d->trunk_m = known(w->trunk_m);
    for (int k = 0; k < 2; k++) {
        d->thigh_m[k] = known(w->thigh_m[k]);
        d->shank_m[k] = known(w->shank_m[k]);
        d->foot_m[k] = known(w->foot_m[k]);
    }
    d->hip_width_m = known(w->hip_width_m);
    d->shoulder_width_m = known(w->shoulder_width_m);
    d->n_frames = 1;
    s->st.stride_time_s = w->stride_time_s;
    s->st.stride_length_m = w->stride_length_m;
    s->st.speed_m_s = w->speed_mps;
    s->st.cadence_steps_min = w->cadence_spm;
    s->st.step_length_m = w->step_length_m;
    s->st.step_time_s = w->step_time_s;
    s->st.stance_pct = w->stance_pct;
    s->st.swing_pct = 100.0 - w->stance_pct;
    s->st.double_support_pct = w->double_support_pct;
    s->st.single_support_pct = NAN;
    s->quality.filled_fraction = w->filled_fraction;
    s->quality.nan_count = w->nan_count;
    /* the pelvic tilt is measured when its curve came, whatever the flag */
    s->quality.flags = (w->flags & ~(uint32_t)GAIT_STRIDE_PELVIS_TILT) |
                       (have_pelvis ? (uint32_t)GAIT_STRIDE_PELVIS_TILT : 0u);
    /* no lab frame: a record carries no positions */
    memset(s->heading, 0, sizeof s->heading);
    memset(s->up, 0, sizeof s->up);
    s->floor_y = 0.0;
    return 0;
}

void gait_wire_stride_to_record(const gait_stride *s, int64_t t0_ns, gait_v1_StrideRecord *w,
                       gait_v1_AngleCurve *curves, size_t cap_curves)
{
    memset(w, 0, sizeof *w);
    w->side = s->side == GAIT_SIDE_RIGHT ? gait_v1_SIDE_RIGHT : gait_v1_SIDE_LEFT;
    w->start_ns = gait_wire_ns_after(t0_ns, s->start_time_s);
    w->end_ns = gait_wire_ns_after(t0_ns, s->end_time_s);
    w->foot_off = (float) s->foot_off;
    w->opp_foot_off = (float) s->opp_foot_off;
    w->opp_foot_strike = (float) s->opp_foot_strike;
    /* a stride built elsewhere may lack the spatiotemporal block */
    w->stride_time_s = isfinite(s->st.stride_time_s) ? s->st.stride_time_s
                                                     : s->end_time_s - s->start_time_s;
    w->stride_length_m = s->st.stride_length_m;
    w->speed_mps = s->st.speed_m_s;
    w->cadence_spm = s->st.cadence_steps_min;
    w->step_length_m = s->st.step_length_m;
    w->step_time_s = s->st.step_time_s;
    w->stance_pct = s->st.stance_pct;
    w->double_support_pct = s->st.double_support_pct;
    gait_body_dims d;
    gait_stride_body_dims(s, &d);
    w->trunk_m = (float) d.trunk_m;
    for (int k = 0; k < 2; k++) {
        w->thigh_m[k] = (float) d.thigh_m[k];
        w->shank_m[k] = (float) d.shank_m[k];
        w->foot_m[k] = (float) d.foot_m[k];
    }
    w->hip_width_m = (float) d.hip_width_m;
    w->shoulder_width_m = (float) d.shoulder_width_m;
    w->filled_fraction = (float) s->quality.filled_fraction;
    w->nan_count = (uint32_t) s->quality.nan_count;
    w->flags = s->quality.flags;
    w->quality = gait_wire_stride_quality(s);
    static const struct { gait_v1_AngleChannel ch; int side; int seg; int joint; } map[] = {
        { gait_v1_ANGLE_TRUNK, 0, GAIT_SEG_TRUNK, -1 },
        { gait_v1_ANGLE_PELVIS, 0, -1, -1 },
        { gait_v1_ANGLE_THIGH, 1, GAIT_SEG_THIGH_L, -1 },
        { gait_v1_ANGLE_SHANK, 1, GAIT_SEG_SHANK_L, -1 },
        { gait_v1_ANGLE_FOOT, 1, GAIT_SEG_FOOT_L, -1 },
        { gait_v1_ANGLE_THIGH, 2, GAIT_SEG_THIGH_R, -1 },
        { gait_v1_ANGLE_SHANK, 2, GAIT_SEG_SHANK_R, -1 },
        { gait_v1_ANGLE_FOOT, 2, GAIT_SEG_FOOT_R, -1 },
        { gait_v1_ANGLE_HIP, 1, -1, GAIT_ANGLE_HIP_L },
        { gait_v1_ANGLE_KNEE, 1, -1, GAIT_ANGLE_KNEE_L },
        { gait_v1_ANGLE_ANKLE, 1, -1, GAIT_ANGLE_ANKLE_L },
        { gait_v1_ANGLE_HIP, 2, -1, GAIT_ANGLE_HIP_R },
        { gait_v1_ANGLE_KNEE, 2, -1, GAIT_ANGLE_KNEE_R },
        { gait_v1_ANGLE_ANKLE, 2, -1, GAIT_ANGLE_ANKLE_R },
    };
    size_t n = 0;
    for (size_t i = 0; i < sizeof map / sizeof map[0] && n < cap_curves; i++) {
        const double *src = map[i].seg >= 0     ? s->segment_deg[map[i].seg]
                            : map[i].joint >= 0 ? s->joint_deg[map[i].joint]
                                                : s->pelvis_tilt_deg;
        int ok = map[i].seg >= 0 || map[i].joint >= 0 || (s->quality.flags & GAIT_STRIDE_PELVIS_TILT);
        for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
            if (!isfinite(src[p]))
                ok = 0;
        if (!ok)
            continue;
        curves[n].channel = map[i].ch;
        curves[n].side = (gait_v1_Side) map[i].side;
        for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
            curves[n].deg[p] = (float) src[p];
        n++;
    }
    w->curves._buffer = curves;
    w->curves._length = (uint32_t) n;
    w->curves._maximum = (uint32_t) cap_curves;
    w->curves._release = false;
}
