#include "validate.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gait_proto.h"

void gd_counters_init(gd_counters *c)
{
    for (unsigned i = 0; i < GD_REASON_COUNT; i++)
        atomic_init(&c->reason[i], 0);
    atomic_init(&c->frames_received, 0);
    atomic_init(&c->frames_accepted, 0);
    atomic_init(&c->strides, 0);
    atomic_init(&c->results, 0);
    atomic_init(&c->late_results, 0);
    atomic_init(&c->requests, 0);
    atomic_init(&c->enrollments, 0);
    atomic_init(&c->stride_cpu_ns, 0);
    atomic_init(&c->stride_cpu_max_ns, 0);
    atomic_init(&c->stride_cpu_n, 0);
    atomic_init(&c->kinetics_unknown, 0);
    atomic_init(&c->plate_contacts, 0);
    atomic_init(&c->plate_contacts_dropped, 0);
}

void gd_counters_add(gd_counters *c, gait_v1_Reason r, unsigned long long n)
{
    if ((unsigned) r < GD_REASON_COUNT && r != gait_v1_REASON_NONE)
        atomic_fetch_add(&c->reason[r], n);
}

unsigned long long gd_counters_get(const gd_counters *c, gait_v1_Reason r)
{
    return (unsigned) r < GD_REASON_COUNT ? atomic_load(&c->reason[r]) : 0;
}

double gd_unit_scale(gait_v1_LengthUnit u)
{
    switch (u) {
    case gait_v1_UNIT_METRE: return 1.0;
    case gait_v1_UNIT_MILLIMETRE: return 0.001;
    }
    return 0.0;
}

void gd_frame_check_init(gd_frame_check *c, uint32_t joint_mask, double unit_scale,
                         double max_rate_hz)
{
    memset(c, 0, sizeof *c);
    c->joint_mask = joint_mask;
    c->unit_scale = unit_scale > 0 ? unit_scale : 1.0;
    c->max_rate_hz = max_rate_hz > 0 ? max_rate_hz : 1.0;
    /* a burst of 0.2 s worth of frames (at least 4): scheduling jitter of
     * the publisher and the network, not a flood */
    c->burst = fmax(4.0, 0.2 * c->max_rate_hz);
    c->tokens = c->burst;
    c->last_arrival_ns = INT64_MIN;
}

static int finite3(const double *v, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

int64_t gd_frame_sent_ns(int64_t arrival_ns, int64_t now_real_ns, int64_t source_ns)
{
    /* a writer's clock ahead of ours (or a timestamp in the future) is
     * taken as "now": a sender never earns tokens beyond the wall time */
    if (source_ns <= 0 || source_ns >= now_real_ns)
        return arrival_ns;
    /* and never more than GD_FRAME_MAX_WAIT_NS in the past: what a
     * sender that backdates its timestamps can gain is that much of the
     * rate, once (the bucket then runs on the last send time) */
    int64_t waited = now_real_ns - source_ns;
    return arrival_ns - (waited < GD_FRAME_MAX_WAIT_NS ? waited : GD_FRAME_MAX_WAIT_NS);
}

gait_v1_Reason gd_frame_check_run(gd_frame_check *c, const gait_v1_Frame *f, int64_t arrival_ns,
                                  uint64_t *missing)
{
    *missing = 0;
    c->resynced = 0;
    /* Gaps: from the highest seq that came (a refused frame came) */
    if (!c->have_seen || f->seq > c->seen_seq) {
        if (c->have_seen)
            *missing = f->seq - c->seen_seq - 1;
        c->seen_seq = f->seq;
        c->have_seen = 1;
    }
    /* Rate: token bucket on arrival time. */
    if (c->last_arrival_ns != INT64_MIN && arrival_ns > c->last_arrival_ns) {
        c->tokens += (double) (arrival_ns - c->last_arrival_ns) * 1e-9 * c->max_rate_hz;
        if (c->tokens > c->burst)
            c->tokens = c->burst;
    }
    if (c->last_arrival_ns == INT64_MIN || arrival_ns > c->last_arrival_ns)
        c->last_arrival_ns = arrival_ns;
    if (c->tokens < 1.0) {
        /* dropped by us, not missing (seen_seq moved on above); the
         * accepted sequence and time move on too, as before */
        if (c->have_last && f->seq > c->last_seq && f->capture_time_ns > c->last_time_ns) {
            c->last_seq = f->seq;
            c->last_time_ns = f->capture_time_ns;
        }
        return gait_v1_REASON_RATE;
    }
    c->tokens -= 1.0;

    if (!gait_proto_id_valid(f->stream_id))
        return gait_v1_REASON_BAD_ID;

    /* Joints: known ids, each once, exactly the declared set. */
    uint32_t seen = 0;
    if (f->joints._length > gait_v1_JOINT_COUNT || (f->joints._length && !f->joints._buffer))
        return gait_v1_REASON_JOINT_COUNT;
    for (uint32_t i = 0; i < f->joints._length; i++) {
        const gait_v1_JointPosition *j = &f->joints._buffer[i];
        if ((unsigned) j->joint >= gait_v1_JOINT_COUNT || (seen & (1u << j->joint)))
            return gait_v1_REASON_JOINT_ID;
        seen |= 1u << j->joint;
    }
    if (seen != c->joint_mask)
        return gait_v1_REASON_JOINT_COUNT;
    if (f->valid_mask & ~c->joint_mask)
        return gait_v1_REASON_JOINT_ID;
    for (uint32_t i = 0; i < f->joints._length; i++) {
        const gait_v1_JointPosition *j = &f->joints._buffer[i];
        double v[3] = { j->x, j->y, j->z };
        if (!finite3(v, 3))
            return gait_v1_REASON_NONFINITE;
        for (int k = 0; k < 3; k++)
            if (fabs(v[k] * c->unit_scale) > GD_MAX_ABS_POSITION_M)
                return gait_v1_REASON_OUT_OF_RANGE;
    }

    /* Forces: at most one per side. */
    if (f->forces._length > gait_v1_FOOT_COUNT || (f->forces._length && !f->forces._buffer))
        return gait_v1_REASON_OUT_OF_RANGE;
    unsigned sides = 0;
    for (uint32_t i = 0; i < f->forces._length; i++) {
        const gait_v1_FootForce *ff = &f->forces._buffer[i];
        if (ff->side != gait_v1_SIDE_LEFT && ff->side != gait_v1_SIDE_RIGHT)
            return gait_v1_REASON_OUT_OF_RANGE;
        if (sides & (1u << ff->side))
            return gait_v1_REASON_OUT_OF_RANGE;
        sides |= 1u << ff->side;
        if (!finite3(ff->force, 3) || !finite3(ff->cop, 3) || !isfinite(ff->free_moment))
            return gait_v1_REASON_NONFINITE;
        for (int k = 0; k < 3; k++)
            if (fabs(ff->force[k]) > GD_MAX_ABS_FORCE_N ||
                fabs(ff->cop[k] * c->unit_scale) > GD_MAX_ABS_POSITION_M)
                return gait_v1_REASON_OUT_OF_RANGE;
        if (fabs(ff->free_moment) > GD_MAX_ABS_MOMENT_NM)
            return gait_v1_REASON_OUT_OF_RANGE;
    }

    /* Plates: each at most once, in range. */
    if (f->plates._length > gait_v1_PLATES_MAX || (f->plates._length && !f->plates._buffer))
        return gait_v1_REASON_OUT_OF_RANGE;
    unsigned plates = 0;
    for (uint32_t i = 0; i < f->plates._length; i++) {
        const gait_v1_PlateForce *pf = &f->plates._buffer[i];
        if (pf->plate >= gait_v1_PLATES_MAX || (plates & (1u << pf->plate)))
            return gait_v1_REASON_OUT_OF_RANGE;
        plates |= 1u << pf->plate;
        if (!finite3(pf->force, 3) || !finite3(pf->cop, 3) || !isfinite(pf->free_moment))
            return gait_v1_REASON_NONFINITE;
        for (int k = 0; k < 3; k++)
            if (fabs(pf->force[k]) > GD_MAX_ABS_FORCE_N ||
                fabs(pf->cop[k] * c->unit_scale) > GD_MAX_ABS_POSITION_M)
                return gait_v1_REASON_OUT_OF_RANGE;
        if (fabs(pf->free_moment) > GD_MAX_ABS_MOMENT_NM)
            return gait_v1_REASON_OUT_OF_RANGE;
    }

    /* Sequence and time. */
    if (c->have_last && f->seq <= c->last_seq && c->last_seq - f->seq > (uint64_t) c->burst) {
        /* far behind: the sender started again (its seq from 1, its clock
         * perhaps too); refusing it would refuse every frame until its
         * seq passes the old one. Restarted from this frame. */
        c->resynced = 1;
        c->resync_prev_time_ns = c->last_time_ns;
        c->seen_seq = f->seq;
        *missing = 0;
        c->have_last = 0;
    }
    if (c->have_last) {
        if (f->seq <= c->last_seq)
            return gait_v1_REASON_SEQ_REPEATED;
        if (f->capture_time_ns <= c->last_time_ns)
            return gait_v1_REASON_TIME_BACKWARDS;
    }
    c->have_last = 1;
    c->last_seq = f->seq;
    c->last_time_ns = f->capture_time_ns;
    return gait_v1_REASON_NONE;
}

void gd_kin_options(gait_kin_options *o, int up_axis, int up_sign, int foot_flat)
{
    gait_kin_options_default(o);
    o->up_axis = up_axis;
    o->up_sign = up_sign;
    o->foot_flat = foot_flat;
}

static int axis_dir(gait_v1_Axis a)
{
    return a == gait_v1_AXIS_UNKNOWN ? -1 : (int) (a - 1) / 2;
}

gait_v1_Reason gd_streaminfo_check(const gait_v1_StreamInfo *si, double max_rate_hz, char *why,
                                   size_t cap)
{
#define BAD(r, ...) do { snprintf(why, cap, __VA_ARGS__); return (r); } while (0)
    if (!gait_proto_id_valid(si->stream_id))
        BAD(gait_v1_REASON_BAD_ID, "invalid stream id");
    if (!memchr(si->source_system, 0, sizeof si->source_system) ||
        !memchr(si->source_detail, 0, sizeof si->source_detail) ||
        !memchr(si->claimed_subject_id, 0, sizeof si->claimed_subject_id))
        BAD(gait_v1_REASON_BAD_STREAMINFO, "unterminated string");
    if (si->claimed_subject_id[0] && !gait_proto_id_valid(si->claimed_subject_id))
        BAD(gait_v1_REASON_BAD_ID, "invalid claimed_subject_id");
    if (!isfinite(si->frame_rate_hz) || !isfinite(si->height_m) || !isfinite(si->body_mass_kg))
        BAD(gait_v1_REASON_NONFINITE, "non-finite rate or hint");
    if (si->frame_rate_hz < 1.0 || si->frame_rate_hz > 2000.0)
        BAD(gait_v1_REASON_BAD_STREAMINFO, "frame_rate_hz %g outside 1..2000", si->frame_rate_hz);
    if (si->frame_rate_hz > max_rate_hz)
        BAD(gait_v1_REASON_RATE, "frame_rate_hz %g above max_frame_rate %g", si->frame_rate_hz,
            max_rate_hz);
    /* the streaming kinematics refuse such a rate (their low-pass): the
     * client's input, said here, not a failure of ours at the stream's
     * creation */
    gait_kin_options ko;
    gd_kin_options(&ko, -1, 0, 0);
    double lo = gait_kin_stream_min_rate_hz(&ko);
    if (!(si->frame_rate_hz > lo))
        BAD(gait_v1_REASON_BAD_STREAMINFO,
            "frame_rate_hz %g: the kinematics need more than %g Hz (twice their low-pass "
            "cut-off of %g Hz)", si->frame_rate_hz, lo, ko.cutoff_hz);
    if ((unsigned) si->up_axis > gait_v1_AXIS_Z_NEG || si->up_axis == gait_v1_AXIS_UNKNOWN)
        BAD(gait_v1_REASON_BAD_STREAMINFO, "up_axis must be given");
    if ((unsigned) si->forward_axis > gait_v1_AXIS_Z_NEG ||
        (si->forward_axis != gait_v1_AXIS_UNKNOWN &&
         axis_dir(si->forward_axis) == axis_dir(si->up_axis)))
        BAD(gait_v1_REASON_BAD_STREAMINFO, "forward_axis collinear with up_axis");
    if (gd_unit_scale(si->length_unit) == 0.0)
        BAD(gait_v1_REASON_BAD_STREAMINFO, "unknown length unit");
    if ((unsigned) si->model > gait_v1_MODEL_9_LINK)
        BAD(gait_v1_REASON_BAD_STREAMINFO, "unknown body model");
    if (si->joint_mask & ~GD_ALL_JOINTS)
        BAD(gait_v1_REASON_JOINT_ID, "joint_mask has unknown bits");
    if ((si->joint_mask & GD_REQUIRED_JOINTS) != GD_REQUIRED_JOINTS)
        BAD(gait_v1_REASON_JOINT_COUNT, "joint_mask lacks hips, knees or ankles");
    if (si->height_m < 0 || si->height_m > 3.0 || si->body_mass_kg < 0 || si->body_mass_kg > 500)
        BAD(gait_v1_REASON_OUT_OF_RANGE, "height or mass out of range");
    if ((unsigned) si->prosthetic_side > gait_v1_SIDE_RIGHT)
        BAD(gait_v1_REASON_BAD_STREAMINFO, "unknown prosthetic side");
    if (si->prosthetic_segments._length > gait_v1_SEGMENTS_MAX ||
        (si->prosthetic_segments._length && !si->prosthetic_segments._buffer))
        BAD(gait_v1_REASON_BAD_STREAMINFO, "too many prosthetic segments");
    if (si->prosthetic_segments._length && si->prosthetic_side == gait_v1_SIDE_NONE)
        BAD(gait_v1_REASON_BAD_STREAMINFO, "prosthetic segments without a prosthetic side");
    for (uint32_t i = 0; i < si->prosthetic_segments._length; i++) {
        const gait_v1_SegmentParams *p = &si->prosthetic_segments._buffer[i];
        if (!isfinite(p->length_m) || !isfinite(p->mass_kg) || !isfinite(p->com_fraction) ||
            !isfinite(p->inertia_kgm2))
            BAD(gait_v1_REASON_NONFINITE, "non-finite prosthetic segment %u", i);
        if ((unsigned) p->segment > gait_v1_SEGMENT_TOES || p->length_m <= 0 || p->length_m > 1.5 ||
            p->mass_kg <= 0 || p->mass_kg > 50 || p->com_fraction < 0 || p->com_fraction > 1 ||
            p->inertia_kgm2 < 0 || p->inertia_kgm2 > 10)
            BAD(gait_v1_REASON_OUT_OF_RANGE, "prosthetic segment %u out of range", i);
    }
    why[0] = '\0';
    return gait_v1_REASON_NONE;
}

gait_v1_Reason gd_stride_check(const gait_v1_StrideRecord *s, double min_quality, char *why,
                               size_t cap)
{
    if (s->side != gait_v1_SIDE_LEFT && s->side != gait_v1_SIDE_RIGHT)
        BAD(gait_v1_REASON_STRIDE_SHAPE, "side must be left or right");
    if (!isfinite(s->stride_time_s) || !isfinite(s->quality) || !isfinite(s->filled_fraction))
        BAD(gait_v1_REASON_NONFINITE, "non-finite stride time or quality");
    const double opt[] = { s->foot_off, s->opp_foot_off, s->opp_foot_strike, s->stride_length_m,
                           s->speed_mps, s->cadence_spm, s->step_length_m, s->step_time_s,
                           s->stance_pct, s->double_support_pct, s->trunk_m, s->thigh_m[0],
                           s->thigh_m[1], s->shank_m[0], s->shank_m[1], s->foot_m[0],
                           s->foot_m[1], s->hip_width_m, s->shoulder_width_m };
    for (size_t i = 0; i < sizeof opt / sizeof opt[0]; i++)
        if (isinf(opt[i]) || (isfinite(opt[i]) && fabs(opt[i]) > 1000.0))
            BAD(gait_v1_REASON_NONFINITE, "infinite or absurd value in field %zu", i);
    if (s->stride_time_s < 0.4 || s->stride_time_s > 2.5)
        BAD(gait_v1_REASON_STRIDE_SHAPE, "stride time %.3f s outside 0.4..2.5 s", s->stride_time_s);
    if (s->end_ns <= s->start_ns)
        BAD(gait_v1_REASON_STRIDE_SHAPE, "end_ns not after start_ns");
    /* the heel strikes' interval is the stride time */
    double span_s = gait_wire_ns_span_s(s->start_ns, s->end_ns);
    if (fabs(span_s - s->stride_time_s) > GD_STRIDE_SPAN_TOL_S)
        BAD(gait_v1_REASON_STRIDE_SHAPE, "end_ns - start_ns is %.3f s, the stride time %.3f s",
            span_s, s->stride_time_s);
    if (s->curves._length > gait_v1_CURVES_MAX || (s->curves._length && !s->curves._buffer))
        BAD(gait_v1_REASON_STRIDE_SHAPE, "too many curves");
    uint32_t seen[3] = { 0, 0, 0 };
    for (uint32_t i = 0; i < s->curves._length; i++) {
        const gait_v1_AngleCurve *c = &s->curves._buffer[i];
        if ((unsigned) c->channel > gait_v1_ANGLE_ANKLE || (unsigned) c->side > gait_v1_SIDE_RIGHT)
            BAD(gait_v1_REASON_STRIDE_SHAPE, "curve %u: unknown channel or side", i);
        if (seen[c->side] & (1u << c->channel))
            BAD(gait_v1_REASON_STRIDE_SHAPE, "curve %u: repeated channel", i);
        seen[c->side] |= 1u << c->channel;
        for (int k = 0; k < (int) gait_v1_CURVE_POINTS; k++)
            if (!isfinite(c->deg[k]) || fabs(c->deg[k]) > 360.0f)
                BAD(gait_v1_REASON_NONFINITE, "curve %u: point %d non-finite or beyond 360 deg",
                    i, k);
    }
    uint32_t need = (1u << gait_v1_ANGLE_HIP) | (1u << gait_v1_ANGLE_KNEE) |
                    (1u << gait_v1_ANGLE_ANKLE);
    if ((seen[s->side] & need) != need)
        BAD(gait_v1_REASON_STRIDE_SHAPE, "hip, knee and ankle curves of the stride's side needed");
    if (s->quality < min_quality)
        BAD(gait_v1_REASON_STRIDE_QUALITY, "quality %.2f below %.2f", s->quality, min_quality);
    why[0] = '\0';
    return gait_v1_REASON_NONE;
#undef BAD
}

static const int wire_to_kin[gait_v1_JOINT_COUNT] = {
    [gait_v1_JOINT_PELVIS] = GAIT_JOINT_PELVIS,
    [gait_v1_JOINT_SPINE_MID] = -1,
    [gait_v1_JOINT_NECK] = GAIT_JOINT_NECK,
    [gait_v1_JOINT_HEAD] = -1,
    [gait_v1_JOINT_SHOULDER_L] = GAIT_JOINT_SHOULDER_L,
    [gait_v1_JOINT_SHOULDER_R] = GAIT_JOINT_SHOULDER_R,
    [gait_v1_JOINT_HIP_L] = GAIT_JOINT_HIP_L,
    [gait_v1_JOINT_HIP_R] = GAIT_JOINT_HIP_R,
    [gait_v1_JOINT_KNEE_L] = GAIT_JOINT_KNEE_L,
    [gait_v1_JOINT_KNEE_R] = GAIT_JOINT_KNEE_R,
    [gait_v1_JOINT_ANKLE_L] = GAIT_JOINT_ANKLE_L,
    [gait_v1_JOINT_ANKLE_R] = GAIT_JOINT_ANKLE_R,
    [gait_v1_JOINT_HEEL_L] = GAIT_JOINT_HEEL_L,
    [gait_v1_JOINT_HEEL_R] = GAIT_JOINT_HEEL_R,
    [gait_v1_JOINT_TOE_L] = GAIT_JOINT_TOE_L,
    [gait_v1_JOINT_TOE_R] = GAIT_JOINT_TOE_R,
    [gait_v1_JOINT_PELVIS_UP] = GAIT_JOINT_PELVIS_UP,
};

void gd_frame_to_kin(const gait_v1_Frame *f, double unit_scale, int64_t t0_ns, gait_kin_frame *out)
{
    /* accepted times only increase from t0_ns */
    out->time_s = gait_wire_ns_span_s(t0_ns, f->capture_time_ns);
    out->valid = 0;
    for (int j = 0; j < GAIT_JOINT_COUNT; j++)
        out->xyz[j][0] = out->xyz[j][1] = out->xyz[j][2] = NAN;
    for (uint32_t i = 0; i < f->joints._length; i++) {
        const gait_v1_JointPosition *jp = &f->joints._buffer[i];
        int k = gd_wire_joint_to_kin(jp->joint);
        if (k < 0 || !(f->valid_mask & (1u << jp->joint)))
            continue;
        out->xyz[k][0] = jp->x * unit_scale;
        out->xyz[k][1] = jp->y * unit_scale;
        out->xyz[k][2] = jp->z * unit_scale;
        out->valid |= 1u << k;
    }
}

void gd_frame_neck_as_pelvis_axis(gait_kin_frame *kf)
{
    const unsigned neck = 1u << GAIT_JOINT_NECK, up = 1u << GAIT_JOINT_PELVIS_UP;
    if ((kf->valid & neck) && !(kf->valid & up)) {
        memcpy(kf->xyz[GAIT_JOINT_PELVIS_UP], kf->xyz[GAIT_JOINT_NECK], sizeof kf->xyz[0]);
        kf->valid |= up;
    }
    kf->xyz[GAIT_JOINT_NECK][0] = kf->xyz[GAIT_JOINT_NECK][1] = kf->xyz[GAIT_JOINT_NECK][2] = NAN;
    kf->valid &= ~neck;
}

int gd_wire_joint_to_kin(int joint)
{
    return joint >= 0 && joint < (int) gait_v1_JOINT_COUNT ? wire_to_kin[joint] : -1;
}

