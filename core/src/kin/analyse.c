/* The analysis of one window of canonical joints, shared by the batch and
 * the streaming pipeline: sagittal projection, gap filling, zero-lag
 * filter, Zeni events, strides with angles and spatiotemporal parameters. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/kin.h"
#include "base/la.h"
#include "kin/kin_internal.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define RAD2DEG (180.0 / M_PI)

/* Least drop of heel - pelvis after a heel strike (rise of toe - pelvis
 * after a toe off) within the neighbourhood, metres: rejects the wobbles of
 * a noisy foot point while the smallest real excursion (slow walking, about
 * 0.6 m/s over 0.2 s) is over 0.1 m. */
#define KIN_EVENT_MIN_EXCURSION 0.02

static const char *const seg_names[GAIT_SEG_COUNT] = {"trunk",   "thigh_l", "shank_l", "foot_l",
                                                      "thigh_r", "shank_r", "foot_r"};
static const char *const angle_names[GAIT_ANGLE_COUNT] = {
    "hip_flexion_l", "knee_flexion_l", "ankle_dorsiflexion_l",
    "hip_flexion_r", "knee_flexion_r", "ankle_dorsiflexion_r"};

const char *gait_kin_segment_name(int seg)
{
    return (seg >= 0 && seg < GAIT_SEG_COUNT) ? seg_names[seg] : NULL;
}

const char *gait_kin_angle_name(int angle)
{
    return (angle >= 0 && angle < GAIT_ANGLE_COUNT) ? angle_names[angle] : NULL;
}

size_t kin_event_halfwidth(const gait_kin_options *o, double rate)
{
    /* Neighbourhood of an extremum: 0.2 s each side (at most half the
     * shortest stride, so that two strikes of one foot never fall in one
     * neighbourhood): wide enough to pass over the jitter of a Kinect foot
     * after the low-pass, narrow enough to see the events 0.2 s from the
     * ends of a trial. */
    double w = 0.2 * rate, wmax = 0.5 * o->min_stride_s * rate;
    if (w > wmax)
        w = wmax;
    return w < 2.0 ? 2 : (size_t)lround(w);
}

int kin_ctx_init(kin_ctx *c, const gait_kin_options *o, double rate, size_t cap, gait_error *err)
{
    return kin_ctx_init_params(c, o, rate, cap, 1, err);
}

int kin_ctx_init_params(kin_ctx *c, const gait_kin_options *o, double rate, size_t cap,
                        int own_bufs, gait_error *err)
{
    memset(c, 0, sizeof *c);
    c->o = *o;
    c->rate = rate;
    c->cap = cap;
    if (o->cutoff_hz > 0.0) {
        if (kin_filter_setup(&c->filt, o->cutoff_hz, rate) != GAIT_OK)
            return gait_error_set(err, GAIT_EINVAL,
                                  "kinematics: cut-off %g Hz must lie in (0, %g) at %g Hz",
                                  o->cutoff_hz, 0.5 * rate, rate);
        c->filter_on = 1;
    }
    size_t w = kin_event_halfwidth(o, rate);
    c->ev_cap = 4 * (cap / w + 2);
    /* heading over +-0.5 s: about half a stride each side */
    c->heading_h = (size_t)lround(0.5 * rate);
    c->ev = malloc(c->ev_cap * sizeof *c->ev);
    if (!c->ev || (own_bufs && kin_bufs_init(&c->b, cap) != GAIT_OK)) {
        kin_ctx_cleanup(c);
        return gait_error_set(err, GAIT_ENOMEM, "kinematics: no memory for a %zu-frame window",
                              cap);
    }
    c->own = c->b;
    return GAIT_OK;
}

int kin_bufs_init(kin_bufs *b, size_t cap)
{
    memset(b, 0, sizeof *b);
    b->cap = cap;
    b->sag = malloc(cap * KIN_J * 2 * sizeof *b->sag);
    b->lab = malloc(cap * KIN_J * 3 * sizeof *b->lab);
    b->fwd = malloc(cap * 3 * sizeof *b->fwd);
    b->xsh = malloc(cap * sizeof *b->xsh);
    b->org = malloc(cap * 3 * sizeof *b->org);
    b->filled = malloc(cap * KIN_J);
    b->ok = malloc(cap);
    /* kin_filtfilt_lanes: (n + 2 pad) rows and 2 of state; pad is at most
     * n - 1 (kin_filtfilt_run's reflection) */
    b->work = malloc((3 * cap + 4) * KIN_J * 3 * sizeof *b->work);
    b->tmp = malloc((GAIT_SEG_COUNT + 2) * cap * sizeof *b->tmp);
    b->stride = malloc(sizeof *b->stride);
    b->segc = malloc(cap * KIN_SEGC * sizeof *b->segc);
    b->segc_ok = calloc(cap ? cap : 1, 1);
    if (!b->sag || !b->lab || !b->fwd || !b->xsh || !b->org || !b->filled || !b->ok || !b->work || !b->tmp ||
        !b->stride || !b->segc || !b->segc_ok) {
        kin_bufs_cleanup(b);
        return GAIT_ENOMEM;
    }
    return GAIT_OK;
}

void kin_bufs_cleanup(kin_bufs *b)
{
    if (!b)
        return;
    free(b->sag);
    free(b->lab);
    free(b->fwd);
    free(b->xsh);
    free(b->org);
    free(b->filled);
    free(b->ok);
    free(b->work);
    free(b->tmp);
    free(b->stride);
    free(b->segc);
    free(b->segc_ok);
    memset(b, 0, sizeof *b);
}

void kin_ctx_cleanup(kin_ctx *c)
{
    if (!c)
        return;
    free(c->ev);
    kin_bufs_cleanup(&c->own);
    memset(c, 0, sizeof *c);
}

/* ---- events ------------------------------------------------------------ */

static void add_event(kin_ctx *c, gait_event_kind kind, gait_side side, size_t abs_frame,
                      double t, gait_event_source src)
{
    if (c->n_ev >= c->ev_cap)
        return;
    gait_kin_event *e = &c->ev[c->n_ev++];
    e->kind = kind;
    e->side = side;
    e->frame = abs_frame;
    e->time_s = t;
    e->source = src;
    e->plate = -1;
}

/* Extrema of sig[0..n) (sign +1: maxima, -1: minima) whose full
 * neighbourhood [i - w, i + w] lies in the series, strictly above the
 * samples before within w and not below those after (the first of a
 * plateau), and with an excursion of at least KIN_EVENT_MIN_EXCURSION on
 * the side `after` (+1 after, -1 before). Writes indices to idx. */
static size_t extrema(const double *sig, size_t n, size_t w, int sign, size_t *idx, size_t cap)
{
    size_t m = 0;
    if (n < 2 * w + 1)
        return 0;
    for (size_t i = w; i + w < n; i++) {
        double v = sign * sig[i];
        /* quick reject: not above the previous or below the next sample */
        if (sign * sig[i - 1] >= v || sign * sig[i + 1] > v)
            continue;
        int is = 1;
        double far = v;
        for (size_t k = i - w; k < i && is; k++)
            if (sign * sig[k] >= v)
                is = 0;
        for (size_t k = i + 1; k <= i + w && is; k++) {
            double u = sign * sig[k];
            if (u > v)
                is = 0;
            if (u < far)
                far = u;
        }
        if (!is || v - far < KIN_EVENT_MIN_EXCURSION)
            continue;
        if (m < cap)
            idx[m++] = i;
        i += w; /* the next extremum is at least w + 1 later */
    }
    return m;
}

/* Velocity variant (Zeni et al. 2008): the frame where the velocity of the
 * foot point relative to the pelvis along progression changes sign
 * (+ to - for a strike, - to + for a toe off), the frame of the two whose
 * velocity is nearer zero, kept when it is an extremum of the coordinate
 * over the neighbourhood within one frame. */
static size_t zero_cross(const double *sig, size_t n, size_t w, int sign, size_t *idx, size_t cap,
                         double *vel)
{
    size_t m = 0;
    if (n < 2 * w + 1)
        return 0;
    /* Central difference v_i = (x_{i+1} - x_{i-1}) / 2 (per frame). */
    vel[0] = sig[1] - sig[0];
    vel[n - 1] = sig[n - 1] - sig[n - 2];
    for (size_t i = 1; i + 1 < n; i++)
        vel[i] = 0.5 * (sig[i + 1] - sig[i - 1]);
    size_t cand[512];
    size_t nc = extrema(sig, n, w, sign, cand, sizeof cand / sizeof *cand);
    for (size_t q = 0; q < nc; q++) {
        size_t i = cand[q];
        size_t best = i;
        /* search the sign change within one frame of the extremum */
        size_t lo = i > w ? i - 1 : i, hi = i + 1 < n - 1 ? i + 1 : i;
        for (size_t k = lo; k < hi; k++) {
            double a = sign * vel[k], b = sign * vel[k + 1];
            if (a >= 0.0 && b < 0.0) {
                best = fabs(a) <= fabs(b) ? k : k + 1;
                break;
            }
        }
        if (m < cap)
            idx[m++] = best;
    }
    return m;
}

/* ---- angles -------------------------------------------------------------- */

static double leg_angle(const double *p, const double *q)
{
    /* theta = atan2(u_x, -u_y): 0 pointing down, CCW (x forward, y up) + */
    return atan2(q[0] - p[0], -(q[1] - p[1])) * RAD2DEG;
}

static double trunk_angle(const double *p, const double *q)
{
    /* theta = atan2(-u_x, u_y): 0 pointing up, CCW + (forward lean -) */
    return atan2(-(q[0] - p[0]), q[1] - p[1]) * RAD2DEG;
}

/* Angle series of one kind over frames [s0, s0 + n) of the window. */
enum { A_SEG, A_HIP, A_KNEE, A_ANKLE };

static double foot_angle(const double *p, const double *q)
{
    /* theta = atan2(u_y, u_x): 0 horizontal forward, + lifts the toes */
    return atan2(q[1] - p[1], q[0] - p[0]) * RAD2DEG;
}

/* The joints, offset and angle kind of a segment, once per stride rather
 * than per frame: the foot from the heel, else the ankle with the offset. */
typedef struct seg_def {
    int j0, j1, kind; /* kind: 0 leg, 1 trunk, 2 foot */
    double off;
} seg_def;

static seg_def seg_setup(const kin_ctx *c, int seg)
{
    seg_def d;
    switch (seg) {
    case GAIT_KIN_SEG_TRUNK: d.j0 = GAIT_JOINT_PELVIS; d.j1 = GAIT_JOINT_NECK; break;
    case GAIT_SEG_THIGH_L: d.j0 = GAIT_JOINT_HIP_L; d.j1 = GAIT_JOINT_KNEE_L; break;
    case GAIT_SEG_SHANK_L: d.j0 = GAIT_JOINT_KNEE_L; d.j1 = GAIT_JOINT_ANKLE_L; break;
    case GAIT_SEG_FOOT_L: d.j0 = GAIT_JOINT_HEEL_L; d.j1 = GAIT_JOINT_TOE_L; break;
    case GAIT_SEG_THIGH_R: d.j0 = GAIT_JOINT_HIP_R; d.j1 = GAIT_JOINT_KNEE_R; break;
    case GAIT_SEG_SHANK_R: d.j0 = GAIT_JOINT_KNEE_R; d.j1 = GAIT_JOINT_ANKLE_R; break;
    default: d.j0 = GAIT_JOINT_HEEL_R; d.j1 = GAIT_JOINT_TOE_R; break;
    }
    int foot = seg == GAIT_SEG_FOOT_L || seg == GAIT_SEG_FOOT_R;
    int side = seg == GAIT_SEG_FOOT_R;
    d.off = foot ? c->o.heel_offset_deg[side] : 0.0;
    if (foot && !c->present[d.j0]) {
        /* no heel: the ankle->toe line, offset by the option (or
         * levelled per stride: level_feet) */
        d.j0 = side ? GAIT_JOINT_ANKLE_R : GAIT_JOINT_ANKLE_L;
        d.off = c->o.foot_flat ? 0.0 : c->o.foot_offset_deg[side];
    }
    d.kind = foot ? 2 : seg == GAIT_KIN_SEG_TRUNK ? 1 : 0;
    return d;
}

/* The segment's angle in a row of sagittal positions (NaN where a point is
 * missing). */
static double seg_angle(const seg_def *d, const double *row)
{
    const double *p = row + 2 * d->j0, *q = row + 2 * d->j1;
    if (!isfinite(p[0]) || !isfinite(q[0]) || !isfinite(p[1]) || !isfinite(q[1]))
        return NAN;
    if (d->kind == 2)
        return foot_angle(p, q) + d->off;
    return d->kind == 1 ? trunk_angle(p, q) : leg_angle(p, q);
}

/* ---- strides ------------------------------------------------------------- */

/* Continuous angle series: the first finite value in (-180, 180], each
 * next one within 180 deg of its predecessor (atan2 wraps at +-180 when a
 * noisy foot point passes behind the ankle). */
static void unwrap_deg(double *a, size_t n)
{
    double prev = NAN;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(a[i]))
            continue;
        double v = a[i];
        if (!isfinite(prev)) {
            v = remainder(v, 360.0);
        } else {
            while (v - prev > 180.0)
                v -= 360.0;
            while (v - prev < -180.0)
                v += 360.0;
        }
        a[i] = prev = v;
    }
}

static double frame_time(const kin_window *w, double rate, size_t a)
{
    return w->times ? w->times[a % w->src->cap] : w->time0 + (double)a / rate;
}

/* First event of kind/side in (a, b) (absolute frames), or SIZE_MAX. */
static size_t first_event(const gait_kin_event *ev, size_t n, gait_event_kind kind,
                          gait_side side, size_t a, size_t b)
{
    for (size_t i = 0; i < n; i++)
        if (ev[i].kind == kind && ev[i].side == side && ev[i].frame > a && ev[i].frame < b)
            return ev[i].frame;
    return (size_t)-1;
}

/* Foot flat without a heel point: theta_foot(t) -= mean theta_foot over
 * the middle half of the foot's single support (the other foot in swing:
 * [opp_foot_off, opp_foot_strike] of the stride's own foot, [foot_off, 1]
 * of the other), where a walking foot lies flat; of 10-40 % (60-90 %) of
 * the cycle when those events are missing. seg holds the stride's n unwrapped
 * segment angles per segment. */
static void level_feet(const kin_ctx *c, gait_stride *s, double *seg, size_t n)
{
    for (int fs = 0; fs < 2; fs++) {
        gait_side fside = fs ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        if (c->present[gait_joint_side(GAIT_JOINT_HEEL_L, fside)])
            continue;
        int own = fside == s->side;
        double lo = own ? s->opp_foot_off : s->foot_off, hi = own ? s->opp_foot_strike : 1.0;
        if (!(lo >= 0.0 && hi <= 1.0 && hi > lo + 0.05)) {
            lo = own ? 0.10 : 0.60;
            hi = own ? 0.40 : 0.90;
        }
        double q = 0.25 * (hi - lo);
        size_t i0 = (size_t)ceil((lo + q) * (double)(n - 1));
        size_t i1 = (size_t)floor((hi - q) * (double)(n - 1));
        double *f = seg + (size_t)(fs ? GAIT_SEG_FOOT_R : GAIT_SEG_FOOT_L) * n;
        double sum = 0.0;
        size_t m = 0;
        for (size_t i = i0; i <= i1 && i < n; i++)
            if (isfinite(f[i])) {
                sum += f[i];
                m++;
            }
        if (!m)
            continue;
        double mean = sum / (double)m;
        for (size_t i = 0; i < n; i++)
            f[i] -= mean;
        s->quality.flags |= GAIT_STRIDE_FOOT_FLAT;
    }
}

static int build_stride(kin_ctx *c, const kin_window *w, gait_side side, size_t a0, size_t a1,
                        const gait_kin_event *ev, size_t nev, gait_event_source src)
{
    gait_stride *s = c->b.stride;
    const size_t first = w->first;
    const double rate = c->rate;
    size_t n = a1 - a0 + 1;
    gait_side opp = side == GAIT_SIDE_LEFT ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
    double T = (double)(a1 - a0);
    memset(s, 0, sizeof *s);
    kin_body_dims_unknown(&s->dims); /* the pipeline measures them over more than the stride */
    s->side = side;
    s->start_frame = a0;
    s->end_frame = a1;
    s->start_time_s = frame_time(w, rate, a0);
    s->end_time_s = frame_time(w, rate, a1);
    s->source = src;
    size_t to = first_event(ev, nev, GAIT_EVENT_TOE_OFF, side, a0, a1);
    size_t oto = first_event(ev, nev, GAIT_EVENT_TOE_OFF, opp, a0, a1);
    size_t ohs = first_event(ev, nev, GAIT_EVENT_HEEL_STRIKE, opp, a0, a1);
    s->foot_off = to != (size_t)-1 ? (double)(to - a0) / T : NAN;
    s->opp_foot_off = oto != (size_t)-1 ? (double)(oto - a0) / T : NAN;
    s->opp_foot_strike = ohs != (size_t)-1 ? (double)(ohs - a0) / T : NAN;
    if (to == (size_t)-1)
        s->quality.flags |= GAIT_STRIDE_NO_FOOT_OFF;
    if (oto == (size_t)-1 || ohs == (size_t)-1)
        s->quality.flags |= GAIT_STRIDE_NO_OPPOSITE;
    int heel = gait_joint_side(GAIT_JOINT_HEEL_L, side);
    int oheel = gait_joint_side(GAIT_JOINT_HEEL_L, opp);
    if (!c->present[heel]) {
        heel = gait_joint_side(GAIT_JOINT_ANKLE_L, side);
        oheel = gait_joint_side(GAIT_JOINT_ANKLE_L, opp);
        s->quality.flags |= GAIT_STRIDE_NO_HEEL;
    }
    if (!c->present[GAIT_JOINT_NECK])
        s->quality.flags |= GAIT_STRIDE_NO_TRUNK;
    if (!c->present[GAIT_JOINT_HIP_L] || !c->present[GAIT_JOINT_HIP_R])
        s->quality.flags |= GAIT_STRIDE_ONE_SIDE;

    const double *sag0 = c->b.sag + (a0 - first) * KIN_J * 2;
    /* Curves: per frame value, then linear time normalisation. */
    /* Segment angles once per frame (7 atan2), unwrapped; joint angles are
     * their differences, unwrapped again. */
    double *tmp = c->b.tmp;
    double *seg = c->b.tmp + c->cap; /* GAIT_SEG_COUNT x n */
    kin_tn_table tn;
    kin_tn_setup(&tn, n, GAIT_STRIDE_POINTS);
    /* A pelvis frame (marker sets with pelvis markers): the pelvis axis'
     * angle theta_pelvis = theta(PELVIS -> PELVIS_UP), against which hip
     * flexion is measured, as the clinical models define it; a trunk, when
     * measured, keeps its own angle. */
    const int pelvis_axis = c->present[GAIT_JOINT_PELVIS_UP];
    double *pel = pelvis_axis ? seg + (size_t)GAIT_SEG_COUNT * n : NULL;
    {
        /* raw angles of the stride's frames, from the analysis' cache */
        seg_def d[KIN_SEGC];
        for (int g = 0; g < GAIT_SEG_COUNT; g++)
            d[g] = seg_setup(c, g);
        d[GAIT_SEG_COUNT] = (seg_def){GAIT_JOINT_PELVIS, GAIT_JOINT_PELVIS_UP, 1, 0.0};
        const int ng = pelvis_axis ? KIN_SEGC : GAIT_SEG_COUNT;
        const size_t i0 = a0 - first;
        for (size_t i = 0; i < n; i++) {
            double *cv = c->b.segc + (i0 + i) * KIN_SEGC;
            if (!c->b.segc_ok[i0 + i]) {
                const double *row = sag0 + i * KIN_J * 2;
                for (int g = 0; g < ng; g++)
                    cv[g] = seg_angle(&d[g], row);
                c->b.segc_ok[i0 + i] = 1;
            }
            for (int g = 0; g < ng; g++)
                seg[(size_t)g * n + i] = cv[g];
        }
        for (int g = 0; g < ng; g++)
            unwrap_deg(seg + (size_t)g * n, n);
    }
    if (c->o.foot_flat)
        level_feet(c, s, seg, n);
    for (int g = 0; g < GAIT_SEG_COUNT; g++)
        kin_tn_apply(&tn, seg + (size_t)g * n, 1, s->segment_deg[g]);
    for (int g = 0; g < GAIT_ANGLE_COUNT; g++) {
        int right = g >= GAIT_ANGLE_HIP_R;
        int base = right ? GAIT_SEG_THIGH_R : GAIT_SEG_THIGH_L;
        const double *p, *q;
        switch (g % 3) {
        case 0: /* hip flexion = theta_thigh - theta_trunk (theta_pelvis) */
            p = seg + (size_t)base * n;
            q = pel ? pel : seg + (size_t)GAIT_KIN_SEG_TRUNK * n;
            break;
        case 1: /* knee flexion = theta_thigh - theta_shank */
            p = seg + (size_t)base * n;
            q = seg + (size_t)(base + 1) * n;
            break;
        default: /* dorsiflexion = theta_foot - theta_shank */
            p = seg + (size_t)(base + 2) * n;
            q = seg + (size_t)(base + 1) * n;
            break;
        }
        for (size_t i = 0; i < n; i++)
            tmp[i] = p[i] - q[i];
        unwrap_deg(tmp, n);
        kin_tn_apply(&tn, tmp, 1, s->joint_deg[g]);
    }
    /* The pelvic tilt, tilt = -theta(pelvis -> axis top) (anterior +). */
    if (pel) {
        kin_tn_apply(&tn, pel, 1, s->pelvis_tilt_deg);
        for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
            s->pelvis_tilt_deg[p] = -s->pelvis_tilt_deg[p];
        s->quality.flags |= GAIT_STRIDE_HIP_PELVIS | GAIT_STRIDE_PELVIS_TILT;
    } else {
        for (int p = 0; p < GAIT_STRIDE_POINTS; p++)
            s->pelvis_tilt_deg[p] = NAN;
    }
    /* A stride's own x axis: its middle sample's heading f_m in place of
     * the window's F (x = (p - o) . f_i + o . f_m, i.e. the window's x plus
     * o . (f_m - F)), so that a stride record is the same whichever window
     * (a stream's, the whole trial's) it came from, and its x at the middle
     * sample is p . f_m (gait_stride.heading). */
    const size_t mid = (a0 - first) + (n - 1) / 2;
    const double *fmid = c->b.fwd + 3 * mid, *Fw = c->frame.forward;
    const double df[3] = { fmid[0] - Fw[0], fmid[1] - Fw[1], fmid[2] - Fw[2] };
#define KIN_STRIDE_DX(i) (c->b.org[3 * (a0 - first + (i))] * df[0] + \
                          c->b.org[3 * (a0 - first + (i)) + 1] * df[1] + \
                          c->b.org[3 * (a0 - first + (i)) + 2] * df[2])
    /* Raw-time positions, resampled when the stride is longer than the
     * record holds. */
    if (n <= GAIT_STRIDE_MAX_RAW) {
        s->n_raw = n;
        s->raw_dt_s = 1.0 / rate;
        for (size_t i = 0; i < n; i++) {
            memcpy(s->raw_xy[i], sag0 + i * KIN_J * 2, KIN_J * 2 * sizeof(double));
            double dx = KIN_STRIDE_DX(i);
            for (int j = 0; j < KIN_J; j++)
                s->raw_xy[i][j][0] += dx;
            const double *fi = c->b.fwd + 3 * (a0 - first + i);
            memcpy(s->raw_frame[i], fi, 3 * sizeof *fi);
            s->raw_frame[i][3] = c->b.xsh[a0 - first + i] + dx;
        }
    } else {
        s->n_raw = GAIT_STRIDE_MAX_RAW;
        s->raw_dt_s = T / rate / (double)(GAIT_STRIDE_MAX_RAW - 1);
        s->quality.flags |= GAIT_STRIDE_RAW_RESAMPLED;
        for (int j = 0; j < KIN_J; j++)
            for (int k = 0; k < 2; k++) {
                gait_time_normalise(sag0 + 2 * j + k, n, KIN_J * 2, tmp, GAIT_STRIDE_MAX_RAW);
                for (size_t i = 0; i < GAIT_STRIDE_MAX_RAW; i++)
                    s->raw_xy[i][j][k] = tmp[i];
            }
        /* the stride's own x axis, the shift interpolated to the samples */
        for (size_t i = 0; i < GAIT_STRIDE_MAX_RAW; i++) {
            double u = (double)i * (double)(n - 1) / (double)(GAIT_STRIDE_MAX_RAW - 1);
            size_t i0 = (size_t)u < n - 1 ? (size_t)u : n - 2;
            double wu = u - (double)i0, dx = (1 - wu) * KIN_STRIDE_DX(i0) + wu * KIN_STRIDE_DX(i0 + 1);
            for (int j = 0; j < KIN_J; j++)
                s->raw_xy[i][j][0] += dx;
            /* the projection between the two frames: the time-normalised
             * x is their blend, (1 - w) x0 + w x1 = p . h + shift */
            const double *f0 = c->b.fwd + 3 * (a0 - first + i0), *f1 = f0 + 3;
            for (int k = 0; k < 3; k++)
                s->raw_frame[i][k] = (1 - wu) * f0[k] + wu * f1[k];
            s->raw_frame[i][3] = (1 - wu) * c->b.xsh[a0 - first + i0] + wu * c->b.xsh[a0 - first + i0 + 1] + dx;
        }
    }
    /* Raw heights above the stride's own floor (its lowest foot point), so
     * that a record does not depend on the frames around it. */
    double lowest = INFINITY;
    for (size_t i = 0; i < s->n_raw; i++)
        for (int j = 0; j < KIN_J; j++)
            if (kin_is_foot(j) && isfinite(s->raw_xy[i][j][1]) && s->raw_xy[i][j][1] < lowest)
                lowest = s->raw_xy[i][j][1];
    if (isfinite(lowest))
        for (size_t i = 0; i < s->n_raw; i++)
            for (int j = 0; j < KIN_J; j++)
                s->raw_xy[i][j][1] -= lowest;
    /* the frame of raw_xy in the lab: the middle sample's heading */
    {
        for (int k = 0; k < 3; k++) {
            s->heading[k] = fmid[k];
            s->up[k] = c->frame.up[k];
        }
        s->floor_y = isfinite(lowest) ? lowest : 0.0;
    }
    /* Spatiotemporal parameters. */
    const double *r0 = sag0, *r1 = sag0 + (n - 1) * KIN_J * 2;
    gait_spatiotemporal *st = &s->st;
    st->stride_time_s = T / rate;
    const double dx01 = KIN_STRIDE_DX(n - 1) - KIN_STRIDE_DX(0); /* in the stride's own x */
    st->stride_length_m = r1[2 * heel] - r0[2 * heel] + dx01;
    st->speed_m_s = (r1[2 * GAIT_JOINT_PELVIS] - r0[2 * GAIT_JOINT_PELVIS] + dx01) / st->stride_time_s;
    st->cadence_steps_min = 120.0 / st->stride_time_s;
    /* On a treadmill the feet hardly progress in the lab: the belt carries
     * the stance foot back at the walking speed,
     *   v = -(x_heel(t_b) - x_heel(t_a)) / (t_b - t_a)
     * over 15..45 % of the stance (foot flat), and L = v T, speed = v, each
     * plus what the walker moved in the lab. The step length, taken at one
     * instant (the strike), is the same in the belt's frame and the lab's. */
    st->belt_speed_m_s = 0.0;
    if (c->frame.treadmill) {
        st->belt_speed_m_s = NAN;
        double fo = isfinite(s->foot_off) ? s->foot_off : 0.6;
        size_t ia = (size_t)(0.15 * fo * (double)(n - 1)), ib = (size_t)(0.45 * fo * (double)(n - 1));
        double xa = sag0[ia * KIN_J * 2 + 2 * (size_t)heel];
        double xb = sag0[ib * KIN_J * 2 + 2 * (size_t)heel];
        double v = ib > ia ? -(xb - xa + KIN_STRIDE_DX(ib) - KIN_STRIDE_DX(ia)) * rate / (double)(ib - ia) : NAN;
        if (isfinite(v) && v > 0.0) {
            st->stride_length_m += v * st->stride_time_s;
            st->speed_m_s += v;
            st->belt_speed_m_s = v;
            s->quality.flags |= GAIT_STRIDE_TREADMILL;
        }
    }
    if (c->frame.up_contradicted)
        s->quality.flags |= GAIT_STRIDE_UP_CONTRADICTED;
    st->step_length_m = c->present[oheel] ? r1[2 * heel] - r1[2 * oheel] : NAN;
    st->step_time_s = (1.0 - s->opp_foot_strike) * st->stride_time_s;
    st->stance_pct = 100.0 * s->foot_off;
    st->swing_pct = 100.0 - st->stance_pct;
    st->double_support_pct = 100.0 * (s->opp_foot_off + (s->foot_off - s->opp_foot_strike));
    st->single_support_pct = 100.0 * (s->opp_foot_strike - s->opp_foot_off);
    /* Quality over the joints used. */
    size_t used = 0, nfill = 0, nnan = 0;
    for (size_t i = 0; i < n; i++) {
        const unsigned char *fl = c->b.filled + (a0 - first + i) * KIN_J;
        const double *row = sag0 + i * KIN_J * 2;
        for (int j = 0; j < KIN_J; j++) {
            if (!c->present[j] || !kin_joint_used(j))
                continue;
            used++;
            nfill += fl[j] != 0;
            nnan += !isfinite(row[2 * j]);
        }
    }
#undef KIN_STRIDE_DX
    s->quality.filled_fraction = used ? (double)nfill / (double)used : 0.0;
    s->quality.nan_count = nnan;
    if (nfill)
        s->quality.flags |= GAIT_STRIDE_FILLED;
    return GAIT_OK;
}

/* ---- the window ---------------------------------------------------------- */

static int side_has_events(const kin_ctx *c, gait_side side)
{
    int hip = gait_joint_side(GAIT_JOINT_HIP_L, side);
    int heel = gait_joint_side(GAIT_JOINT_HEEL_L, side);
    int ank = gait_joint_side(GAIT_JOINT_ANKLE_L, side);
    int toe = gait_joint_side(GAIT_JOINT_TOE_L, side);
    return c->present[hip] && (c->present[heel] || c->present[ank]) && c->present[toe];
}

static int ev_cmp(const void *a, const void *b)
{
    const gait_kin_event *x = a, *y = b;
    if (x->frame != y->frame)
        return x->frame < y->frame ? -1 : 1;
    if (x->side != y->side)
        return (int)x->side - (int)y->side;
    return (int)x->kind - (int)y->kind;
}

/* Insertion sort: small arrays, no allocation, stable. */
void kin_sort_events(gait_kin_event *ev, size_t n)
{
    for (size_t i = 1; i < n; i++) {
        gait_kin_event e = ev[i];
        size_t k = i;
        while (k > 0 && ev_cmp(&ev[k - 1], &e) > 0) {
            ev[k] = ev[k - 1];
            k--;
        }
        ev[k] = e;
    }
}

static int segment_events_and_strides(kin_ctx *c, const kin_window *w, size_t s0, size_t s1,
                                      kin_emit_fn emit, void *user)
{
    const size_t n = s1 - s0, hw = kin_event_halfwidth(&c->o, c->rate);
    const size_t first = w->first;
    size_t ev_begin = c->n_ev;
    gait_event_source src =
        c->o.events == GAIT_EVENTS_VELOCITY ? GAIT_EVSRC_VELOCITY : GAIT_EVSRC_COORD;
    double *sig = c->b.tmp, *vel = c->b.tmp + c->cap;
    size_t idx[512];
    for (int sd = 0; sd < 2; sd++) {
        gait_side side = sd == 0 ? GAIT_SIDE_LEFT : GAIT_SIDE_RIGHT;
        if (!side_has_events(c, side))
            continue;
        int heel = gait_joint_side(GAIT_JOINT_HEEL_L, side);
        if (!c->present[heel])
            heel = gait_joint_side(GAIT_JOINT_ANKLE_L, side);
        int toe = gait_joint_side(GAIT_JOINT_TOE_L, side);
        int pel = c->present[GAIT_JOINT_PELVIS] ? GAIT_JOINT_PELVIS
                                                : gait_joint_side(GAIT_JOINT_HIP_L, side);
        /* Zeni et al. 2008, coordinate method: heel strike at the maxima of
         * x_heel - x_pelvis, toe off at the minima of x_toe - x_pelvis
         * (x along progression). */
        for (int kind = 0; kind < 2; kind++) {
            int jt = kind == 0 ? heel : toe;
            for (size_t i = 0; i < n; i++) {
                const double *row = c->b.sag + (s0 + i) * KIN_J * 2;
                sig[i] = row[2 * jt] - row[2 * pel];
            }
            int sign = kind == 0 ? 1 : -1;
            size_t m = c->o.events == GAIT_EVENTS_VELOCITY
                           ? zero_cross(sig, n, hw, sign, idx, 512, vel)
                           : extrema(sig, n, hw, sign, idx, 512);
            for (size_t q = 0; q < m; q++) {
                size_t a = first + s0 + idx[q];
                add_event(c, kind == 0 ? GAIT_EVENT_HEEL_STRIKE : GAIT_EVENT_TOE_OFF, side, a,
                          frame_time(w, c->rate, a), src);
            }
        }
    }
    gait_kin_event *ev = c->ev + ev_begin;
    size_t nev = c->n_ev - ev_begin;
    kin_sort_events(ev, nev);
    if (!emit)
        return GAIT_OK;
    return kin_pair_strides(c, w, ev, nev, src, emit, user);
}

int kin_pair_strides(kin_ctx *c, const kin_window *w, const gait_kin_event *ev, size_t nev,
                     gait_event_source src, kin_emit_fn emit, void *user)
{
    /* Strides: consecutive strikes of one side, within the plausible
     * duration. */
    size_t lo = (size_t)ceil(c->o.min_stride_s * c->rate);
    size_t hi = (size_t)floor(c->o.max_stride_s * c->rate);
    for (size_t i = 0; i < nev; i++) {
        if (ev[i].kind != GAIT_EVENT_HEEL_STRIKE)
            continue;
        size_t k = i + 1;
        while (k < nev && !(ev[k].kind == GAIT_EVENT_HEEL_STRIKE && ev[k].side == ev[i].side))
            k++;
        if (k >= nev)
            continue;
        size_t d = ev[k].frame - ev[i].frame;
        if (d < lo || d > hi || ev[i].frame < w->first || ev[k].frame >= w->first + w->n)
            continue;
        if (w->want && !w->want(user, ev[i].side, ev[i].frame, ev[k].frame))
            continue;
        gait_stride *own = c->b.stride, *dst = w->slot ? w->slot(user) : NULL;
        if (dst)
            c->b.stride = dst;
        int rc = build_stride(c, w, ev[i].side, ev[i].frame, ev[k].frame, ev, nev, src);
        c->b.stride = own;
        if (rc == GAIT_OK)
            rc = emit(user, dst ? dst : own);
        if (rc < 0)
            return rc;
    }
    return GAIT_OK;
}

KIN_HOT_CLONES
static int analyse(kin_ctx *c, const kin_window *w, kin_emit_fn emit, void *user, gait_error *err)
{
    const size_t n = w->n, first = w->first;
    if (n > c->cap)
        return gait_error_set(err, GAIT_ERANGE, "kinematics: window of %zu frames over %zu", n,
                              c->cap);
    c->n_ev = 0;
    c->n_filled = c->n_nan = 0;
    /* new sagittal positions: no segment angle known yet */
    memset(c->b.segc_ok, 0, n);
    /* Joints present in the window (a joint never valid is absent). */
    memset(c->present, 0, sizeof c->present);
    {
        /* only the joints not yet seen are looked at: a joint the marker
         * set lacks (PELVIS_UP of a Kinect) would otherwise cost a check
         * of every joint in every frame */
        int missing[KIN_J], nm = KIN_J;
        for (int j = 0; j < KIN_J; j++)
            missing[j] = j;
        for (size_t a = first; a < first + n && nm > 0; a++) {
            const double *row = kin_src_at(w->src, a);
            for (int q = 0; q < nm;) {
                int j = missing[q];
                if (isfinite(row[3 * j]) && isfinite(row[3 * j + 1]) && isfinite(row[3 * j + 2])) {
                    c->present[j] = 1;
                    missing[q] = missing[--nm];
                } else {
                    q++;
                }
            }
        }
    }
    if (w->frame) {
        c->frame = *w->frame;
    } else {
        kin_stats own, chk;
        const kin_stats *st = w->stats;
        if (!st) {
            kin_stats_range(&own, w->src, first, n, c->rate);
            st = &own;
        }
        if (c->o.up_axis >= 0 && c->o.up_axis <= 2 && !(st->n_trunk > 0.5)) {
            /* a stream given the vertical keeps no trunk and foot sums (two
             * thirds of their per-frame cost): every 8th frame of the window
             * is plenty to see a vertical the body contradicts */
            chk = *st;
            for (size_t i = 0; i < n; i += 8)
                kin_stats_points_up(&chk, kin_src_at(w->src, first + i), 1.0);
            st = &chk;
        }
        int rc = kin_frame_from_stats(st, c->o.up_axis, c->o.up_sign, &c->frame, err);
        if (rc != GAIT_OK)
            return rc;
    }
    /* Lab coordinates of the window, NaN where invalid (filled[] marks the
     * missing samples; cleared below for those that stay missing). */
    unsigned char lane_on[KIN_LANES]; /* 1: a joint present in the window */
    for (int l = 0; l < KIN_LANES; l++)
        lane_on[l] = c->present[l / 3];
    for (size_t i = 0; i < n; i++) {
        const double *row = kin_src_at(w->src, first + i);
        double *o = c->b.lab + i * KIN_J * 3;
        unsigned char *fl = c->b.filled + i * KIN_J;
        /* x - x is 0 for a finite x and NaN for NaN or infinity: a frame
         * all finite (the common case) is copied by a vector loop, no
         * library memcpy (a 336-byte copy per frame went through rep movs),
         * and has no flag set. The joints absent from the window (all NaN:
         * a marker set without them) do not count: they stay NaN, and
         * nothing reads their flags. An OR of the lanes' tests, not a sum:
         * it vectorises (a sum of doubles is one dependent chain). */
        unsigned char bad = 0;
        for (int l = 0; l < KIN_LANES; l++)
            bad |= (unsigned char)(lane_on[l] & !(row[l] - row[l] == 0.0));
        if (!bad) {
            for (int l = 0; l < KIN_LANES; l++)
                o[l] = row[l];
            memset(fl, 0, KIN_J);
            continue;
        }
        /* a joint with one coordinate invalid is invalid (rare: sources
         * write NaN to all three) */
        for (int j = 0; j < KIN_J; j++) {
            const double *p = row + 3 * j;
            double x = p[0], y = p[1], z = p[2];
            int ok = (x - x) + (y - y) + (z - z) == 0.0;
            fl[j] = (unsigned char)!ok;
            if (!ok)
                x = y = z = NAN;
            o[3 * j] = x;
            o[3 * j + 1] = y;
            o[3 * j + 2] = z;
        }
    }
    /* Tracker jumps: a pelvis displacement beyond the plausible splits the
     * window (brk[i] = 1: frame i starts a new run). */
    unsigned char *brk = c->b.ok;
    {
        const double jump = kin_jump_limit(c->rate);
        const double *prev = NULL;
        for (size_t i = 0; i < n; i++) {
            const double *p = c->b.lab + (i * KIN_J + GAIT_JOINT_PELVIS) * 3;
            brk[i] = 0;
            if (!isfinite(p[0]))
                continue;
            if (prev) {
                double d0 = p[0] - prev[0], d1 = p[1] - prev[1], d2 = p[2] - prev[2];
                if (d0 * d0 + d1 * d1 + d2 * d2 > jump * jump)
                    brk[i] = 1;
            }
            prev = p;
        }
    }
    /* Fill and filter each run between jumps: all 42 coordinates at once
     * (interleaved lanes); a coordinate that keeps a NaN after filling is
     * redone alone, each run of finite samples on its own. */
    {
        const size_t L = KIN_J * 3;
        size_t b0 = 0;
        while (b0 < n) {
            size_t b1 = b0 + 1;
            while (b1 < n && !brk[b1])
                b1++;
            size_t nb = b1 - b0;
            double *xb = c->b.lab + b0 * L;
            unsigned lane_nan[KIN_J] = {0}; /* bit k: coordinate k of joint j has NaN */
            /* the lanes with gaps (only those are filled and checked
             * again): a joint missing in any frame of the run, from the
             * flags of the copy above (a missing joint is NaN in all three
             * lanes, a present one finite in all three) */
            unsigned char miss[KIN_J] = {0};
            for (size_t i = 0; i < nb; i++) {
                const unsigned char *fl = c->b.filled + (b0 + i) * KIN_J;
                for (int j = 0; j < KIN_J; j++)
                    miss[j] |= fl[j];
            }
            unsigned char has_nan[KIN_LANES];
            for (int j = 0; j < KIN_J; j++)
                has_nan[3 * j] = has_nan[3 * j + 1] = has_nan[3 * j + 2] = miss[j];
            for (int j = 0; j < KIN_J; j++) {
                if (!c->present[j])
                    continue;
                for (int k = 0; k < 3; k++) {
                    if (!has_nan[3 * j + k])
                        continue;
                    double *x = xb + 3 * j + k;
                    gait_fill_gaps(x, nb, L, c->o.max_gap_frames, NULL);
                    for (size_t i = 0; i < nb; i++)
                        if (!isfinite(x[i * L])) {
                            lane_nan[j] |= 1u << k;
                            break;
                        }
                }
            }
            if (c->filter_on && nb >= 3) {
                kin_filtfilt_lanes(&c->filt, xb, nb, c->b.work);
                for (int j = 0; j < KIN_J; j++)
                    for (int k = 0; k < 3 && lane_nan[j]; k++) {
                        if (!(lane_nan[j] >> k & 1u))
                            continue;
                        double *x = xb + 3 * j + k;
                        for (size_t i = 0; i < nb; i++) {
                            const double *p = kin_src_at(w->src, first + b0 + i) + 3 * j;
                            x[i * L] = isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]) ? p[k] : NAN;
                        }
                        gait_fill_gaps(x, nb, L, c->o.max_gap_frames, NULL);
                        size_t i = 0;
                        while (i < nb) {
                            while (i < nb && !isfinite(x[i * L]))
                                i++;
                            size_t r0 = i;
                            while (i < nb && isfinite(x[i * L]))
                                i++;
                            if (i - r0 >= 3)
                                kin_filtfilt_run(&c->filt, x + r0 * L, i - r0, L, c->b.work);
                        }
                    }
            }
            b0 = b1;
        }
    }
    /* Local heading: the horizontal displacement of the filtered pelvis over
     * +-h (half a typical stride, so that the lateral sway of a stride
     * cancels), within the run; when the pelvis moved less than 0.1 m
     * (standing, treadmill), the mean heel->toe direction over the same
     * frames. Local, so that a window
     * and the whole trial give the same heading wherever the window holds
     * +-h around the frame; curved walks follow. */
    const gait_sagittal_frame *F = &c->frame;
    {
        size_t h = c->heading_h;
        size_t r0 = 0, rend = 0; /* run [r0, rend) holding frame i */
        for (size_t i = 0; i < n; i++) {
            if (brk[i] || i == 0) {
                r0 = i;
                rend = i + 1;
                while (rend < n && !brk[rend])
                    rend++;
            }
            size_t ia = i > r0 + h ? i - h : r0;
            size_t ib = i + h < rend ? i + h : rend - 1;
            double *fw = c->b.fwd + 3 * i;
            memcpy(fw, F->forward, 3 * sizeof *fw);
            c->b.xsh[i] = 0.0;
            double *org = c->b.org + 3 * i;
            org[0] = org[1] = org[2] = 0.0;
            /* nearest valid pelvis samples inside [ia, ib] */
            while (ia < i && !isfinite(c->b.lab[(ia * KIN_J + GAIT_JOINT_PELVIS) * 3]))
                ia++;
            while (ib > i && !isfinite(c->b.lab[(ib * KIN_J + GAIT_JOINT_PELVIS) * 3]))
                ib--;
            const double *pa = c->b.lab + (ia * KIN_J + GAIT_JOINT_PELVIS) * 3;
            const double *pb = c->b.lab + (ib * KIN_J + GAIT_JOINT_PELVIS) * 3;
            if (ib <= ia || !isfinite(pa[0]) || !isfinite(pb[0]))
                continue;
            double d[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
            double du = d[0] * F->up[0] + d[1] * F->up[1] + d[2] * F->up[2];
            for (int k = 0; k < 3; k++)
                d[k] -= du * F->up[k];
            double nd = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            if (nd < 0.1) {
                /* standing or on a treadmill: the feet over the same
                 * frames point forward (heel, else ankle, -> toe) */
                d[0] = d[1] = d[2] = 0.0;
                for (size_t q = ia; q <= ib; q++)
                    for (int sd = 0; sd < 2; sd++) {
                        const double *row = c->b.lab + q * KIN_J * 3;
                        int off = sd * GAIT_JOINT_SIDE_OFFSET;
                        const double *hh = row + 3 * (GAIT_JOINT_HEEL_L + off);
                        const double *tt = row + 3 * (GAIT_JOINT_TOE_L + off);
                        if (!isfinite(hh[0]))
                            hh = row + 3 * (GAIT_JOINT_ANKLE_L + off);
                        if (isfinite(hh[0]) && isfinite(tt[0]))
                            for (int k = 0; k < 3; k++)
                                d[k] += tt[k] - hh[k];
                    }
                du = d[0] * F->up[0] + d[1] * F->up[1] + d[2] * F->up[2];
                for (int k = 0; k < 3; k++)
                    d[k] -= du * F->up[k];
                nd = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                if (!(nd > 1e-6))
                    continue;
            }
            for (int k = 0; k < 3; k++)
                fw[k] = d[k] / nd;
            /* Projected about a point that moves with the walker, o (the
             * midpoint of the heading's pelvis samples), placed on the
             * trial's axis:
             *   x(p) = (p - o) . f_i + o . F  =  p . f_i + xsh_i,
             *   xsh_i = o . (F - f_i).
             * Why: with p . f_i alone a lab origin at distance d across
             * the walkway adds d sin(f_i - F) to every x, which moves as
             * the heading turns: false accelerations in the dynamics
             * (moments 15-40 % off with the origin 1 m aside), and a
             * heading that flips (a walker turning, or nearly standing)
             * made x jump by twice the distance to the origin. Now a
             * translation of the lab moves every x by the same constant
             * o-independent amount, and with f_i = F it is p . F as
             * before. */
            double sh = 0.0;
            for (int k = 0; k < 3; k++) {
                org[k] = 0.5 * (pa[k] + pb[k]);
                sh += org[k] * (F->forward[k] - fw[k]);
            }
            c->b.xsh[i] = sh;
        }
    }
    /* Projection, then filled flags, counts, essential validity per frame
     * and floor, in one pass over the frames. The frame's axes in locals:
     * the stores to sag could alias them otherwise, which kept the joint
     * loop from vectorising. Per joint masks instead of branches: the
     * same sums, in the same order. */
    double fl_min = INFINITY;
    size_t nfill = 0, nnan = 0;
    unsigned char cons[KIN_J], need[KIN_J], footm[KIN_J];
    for (int j = 0; j < KIN_J; j++) {
        /* present and used joints; all but the neck essential */
        cons[j] = (unsigned char)(c->present[j] && kin_joint_used(j));
        need[j] = (unsigned char)(cons[j] && j != GAIT_JOINT_NECK && j != GAIT_JOINT_PELVIS_UP);
        footm[j] = (unsigned char)(cons[j] && kin_is_foot(j));
    }
    unsigned char sag_on[KIN_J * 2]; /* 1: a lane of a joint present in the window */
    for (int l = 0; l < KIN_J * 2; l++)
        sag_on[l] = c->present[l / 2];
    const double u0 = F->up[0], u1 = F->up[1], u2 = F->up[2];
    for (size_t i = 0; i < n; i++) {
        const double *row = c->b.lab + i * KIN_J * 3;
        const double f0 = c->b.fwd[3 * i], f1 = c->b.fwd[3 * i + 1], f2 = c->b.fwd[3 * i + 2];
        const double xs = c->b.xsh[i];
        double *restrict o = c->b.sag + i * KIN_J * 2;
        for (int j = 0; j < KIN_J; j++) {
            const double *p = row + 3 * j;
            o[2 * j] = p[0] * f0 + p[1] * f1 + p[2] * f2 + xs;
            o[2 * j + 1] = p[0] * u0 + p[1] * u1 + p[2] * u2;
        }
        unsigned char *fl = c->b.filled + i * KIN_J;
        int ok = 1;
        /* a frame all finite (the common case; the joints absent from the
         * window aside, which count for nothing below): no flag changes,
         * nothing missing, only the floor */
        unsigned char bad = 0;
        for (int l = 0; l < KIN_J * 2; l++)
            bad |= (unsigned char)(sag_on[l] & !(o[l] - o[l] == 0.0));
        for (int j = 0; j < KIN_J; j++)
            bad |= (unsigned char)(c->present[j] & fl[j]);
        if (!bad) {
            for (int j = 0; j < KIN_J; j++) {
                double y = o[2 * j + 1];
                if (footm[j])
                    fl_min = y < fl_min ? y : fl_min;
            }
            c->b.ok[i] = (unsigned char)!brk[i];
            continue;
        }
        for (int j = 0; j < KIN_J; j++) {
            /* x - x + y - y is 0 for finite x, y, NaN otherwise */
            int fin = (o[2 * j] - o[2 * j]) + (o[2 * j + 1] - o[2 * j + 1]) == 0.0;
            unsigned char f = (unsigned char)(fl[j] & fin); /* still missing: not filled */
            fl[j] = f;
            nfill += (size_t)(f & cons[j]);
            nnan += (size_t)((!fin) & cons[j]);
            ok &= fin | !need[j];
            double y = o[2 * j + 1];
            if (footm[j] & fin)
                fl_min = y < fl_min ? y : fl_min;
        }
        /* a jump ends the segment before it: frame i is not usable as the
         * continuation of i - 1 (kept as a break: ok = 0 at i) */
        c->b.ok[i] = (unsigned char)(ok && !brk[i]);
    }
    c->n_filled = nfill;
    c->n_nan = nnan;
    /* The floor is reported, not subtracted here: events and angles do not
     * depend on it and a stride record takes its own (the batch result
     * subtracts it from its copy of the sagittal positions). */
    if (!w->frame)
        c->frame.floor_up = isfinite(fl_min) ? fl_min : 0.0;
    /* Segments of essential validity; events and strides in each. */
    size_t i = 0;
    while (i < n) {
        while (i < n && !c->b.ok[i])
            i++;
        size_t s0 = i;
        while (i < n && c->b.ok[i])
            i++;
        if (i > s0) {
            int rc = segment_events_and_strides(c, w, s0, i, emit, user);
            if (rc < 0)
                return gait_error_set(err, rc, "kinematics: stride output failed at frame %zu",
                                      first + s0);
        }
    }
    return GAIT_OK;
}

/* The clones are dispatched inside this file: clang before 17 names the
 * dispatcher of a cloned function "<name>.ifunc", so that other files
 * could not call it by its name. */
int kin_analyse(kin_ctx *c, const kin_window *w, kin_emit_fn emit, void *user, gait_error *err)
{
    return analyse(c, w, emit, user, err);
}

/* ---- summary --------------------------------------------------------------- */

int gait_spatiotemporal_summarise(const gait_stride *strides, size_t n,
                                  gait_spatiotemporal_summary *out, gait_error *err)
{
    if (!out || (n && !strides))
        return gait_error_set(err, GAIT_EINVAL, "spatiotemporal summary: NULL argument");
    gait_spatiotemporal_summary S;
    memset(&S, 0, sizeof S);
    enum { NF = sizeof(gait_spatiotemporal) / sizeof(double) };
    double sum[2][NF], cnt[2][NF];
    memset(sum, 0, sizeof sum);
    memset(cnt, 0, sizeof cnt);
    double sp = 0, cad = 0;
    size_t nall = 0;
    for (size_t i = 0; i < n; i++) {
        int s = strides[i].side == GAIT_SIDE_RIGHT;
        const double *v = (const double *)&strides[i].st;
        S.n_strides[s]++;
        for (size_t k = 0; k < NF; k++)
            if (isfinite(v[k])) {
                sum[s][k] += v[k];
                cnt[s][k] += 1;
            }
        if (isfinite(strides[i].st.speed_m_s) && isfinite(strides[i].st.cadence_steps_min)) {
            sp += strides[i].st.speed_m_s;
            cad += strides[i].st.cadence_steps_min;
            nall++;
        }
    }
    for (int s = 0; s < 2; s++) {
        double *m = (double *)&S.side[s];
        for (size_t k = 0; k < NF; k++)
            m[k] = cnt[s][k] > 0 ? sum[s][k] / cnt[s][k] : NAN;
    }
    S.speed_m_s = nall ? sp / (double)nall : NAN;
    S.cadence_steps_min = nall ? cad / (double)nall : NAN;
    /* Symmetry index SI = 100 (L - R) / (0.5 (L + R)) (Robinson 1987). */
#define SYM(field) (100.0 * (S.side[0].field - S.side[1].field) / \
                    (0.5 * (S.side[0].field + S.side[1].field)))
    S.symmetry_step_length_pct = SYM(step_length_m);
    S.symmetry_stance_pct = SYM(stance_pct);
    S.symmetry_stride_time_pct = SYM(stride_time_s);
#undef SYM
    *out = S;
    return GAIT_OK;
}

double gait_stride_segment_length(const gait_stride *s, gait_kin_joint a, gait_kin_joint b)
{
    if (!s || (unsigned)a >= GAIT_JOINT_COUNT || (unsigned)b >= GAIT_JOINT_COUNT)
        return NAN;
    /* median of the per-frame lengths by selection (n_raw <= 256, on the
     * stack; gaitd computes this for every segment of every live stride) */
    double v[GAIT_STRIDE_MAX_RAW];
    size_t n = 0;
    for (size_t i = 0; i < s->n_raw && i < GAIT_STRIDE_MAX_RAW; i++) {
        double dx = s->raw_xy[i][a][0] - s->raw_xy[i][b][0];
        double dy = s->raw_xy[i][a][1] - s->raw_xy[i][b][1];
        double d = sqrt(dx * dx + dy * dy);
        if (isfinite(d))
            v[n++] = d;
    }
    return gait_la_median(v, n);
}

double gait_body_dims_stature(const gait_body_dims *d)
{
    double leg = 0.5 * (d->thigh_m[0] + d->shank_m[0] + d->thigh_m[1] + d->shank_m[1]);
    if (!isfinite(leg)) /* one leg known */
        leg = isfinite(d->thigh_m[0] + d->shank_m[0]) ? d->thigh_m[0] + d->shank_m[0]
                                                       : d->thigh_m[1] + d->shank_m[1];
    return leg + d->trunk_m;
}

void gait_stride_body_dims(const gait_stride *s, gait_body_dims *out)
{
    if (s->dims.n_frames > 0) {
        *out = s->dims;
        return;
    }
    kin_body_dims_unknown(out);
    for (int sd = 0; sd < 2; sd++) {
        gait_side side = sd ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        int hip = gait_joint_side(GAIT_JOINT_HIP_L, side), knee = gait_joint_side(GAIT_JOINT_KNEE_L, side);
        int ank = gait_joint_side(GAIT_JOINT_ANKLE_L, side), toe = gait_joint_side(GAIT_JOINT_TOE_L, side);
        out->thigh_m[sd] = gait_stride_segment_length(s, hip, knee);
        out->shank_m[sd] = gait_stride_segment_length(s, knee, ank);
        out->foot_m[sd] = gait_stride_segment_length(s, ank, toe);
    }
    out->trunk_m = gait_stride_segment_length(s, GAIT_JOINT_PELVIS, GAIT_JOINT_NECK);
    out->n_frames = s->n_raw;
}
