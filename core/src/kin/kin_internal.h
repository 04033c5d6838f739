/* Internal to the kinematics area: the analysis shared by the batch and
 * the streaming pipeline, so that both give the same strides. */
#ifndef GAIT_KIN_INTERNAL_H
#define GAIT_KIN_INTERNAL_H

#include <math.h>
#include <stddef.h>

#include "gait/kin.h"

/* Small 3-vector helpers of the kinematics (joint centres, the sagittal
 * frame, the static calibration); kin_unit3 fails (-1, a untouched) on a
 * vector shorter than 1e-12. */
static inline int kin_fin3(const double *p)
{
    return p && isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]);
}
static inline void kin_sub3(const double *a, const double *b, double *r)
{
    r[0] = a[0] - b[0];
    r[1] = a[1] - b[1];
    r[2] = a[2] - b[2];
}
static inline double kin_dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static inline void kin_cross3(const double *a, const double *b, double *r)
{
    r[0] = a[1] * b[2] - a[2] * b[1];
    r[1] = a[2] * b[0] - a[0] * b[2];
    r[2] = a[0] * b[1] - a[1] * b[0];
}
static inline int kin_unit3(double *a)
{
    double n = sqrt(kin_dot3(a, a));
    if (!(n > 1e-12))
        return -1;
    a[0] /= n;
    a[1] /= n;
    a[2] /= n;
    return 0;
}

/* The next label of a '|'-separated alias list "lkne|lknee" into want
 * (cap bytes), *p advanced past it; 0 when the list is spent. */
static inline int kin_alias_next(const char **p, char *want, size_t cap)
{
    if (!**p)
        return 0;
    size_t k = 0;
    while (**p && **p != '|' && k + 1 < cap)
        want[k++] = *(*p)++;
    want[k] = '\0';
    while (**p && **p != '|')
        (*p)++; /* past what did not fit */
    if (**p == '|')
        (*p)++;
    return 1;
}

#define KIN_J GAIT_JOINT_COUNT
#define KIN_SEGC (GAIT_SEG_COUNT + 1) /* cached angles per frame: segments, pelvis axis */

/* Small allocation-free hot kernels (the lane loops of the filter and the
 * projection of a window) are compiled twice, for AVX2 and for the
 * baseline x86-64, and the loader picks one by the CPU (function
 * multiversioning, GCC and clang on x86-64 ELF): the loops over the 42
 * lanes of a frame run 4 doubles wide instead of 2. The same IEEE
 * operations lane by lane (AVX2 alone brings no FMA, and contraction is off
 * in C11 mode anyway), so the results are bit for bit those of the
 * baseline. -DKIN_NO_CLONES builds the baseline alone (to measure it). */
/* Not under GCC's TSan: it instruments the resolver, which runs during
 * relocation, before its runtime is up (a crash at load). */
#if defined(__x86_64__) && defined(__ELF__) && defined(__has_attribute) && !defined(KIN_NO_CLONES) && \
    !defined(__SANITIZE_THREAD__)
#if __has_attribute(target_clones)
#define KIN_HOT_CLONES __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef KIN_HOT_CLONES
#define KIN_HOT_CLONES
#endif

typedef struct kin_filter {
    double b[3], a[3];
    size_t pad;
} kin_filter;

void kin_butter2_k(double K, double b[3], double a[3]);
/* Set up the forward-backward filter (-3 dB at fc overall). */
int kin_filter_setup(kin_filter *f, double fc_hz, double rate_hz);
/* n finite samples x[i * stride], work of gait_filtfilt_work_size(n). */
void kin_filtfilt_run(const kin_filter *f, double *x, size_t n, size_t stride, double *work);
/* KIN_LANES interleaved series x[i * KIN_LANES + l] (a frame of joints);
 * work (n + 2 pad) * KIN_LANES. */
#define KIN_LANES (KIN_J * 3)
void kin_filtfilt_lanes(const kin_filter *f, double *x, size_t n, double *work);

/* gait_time_normalise of many series of one length n >= 1 to m points: the
 * sample positions s_i = i (n - 1) / (m - 1) (k_i = floor s_i, u_i = s_i -
 * k_i) once in a table, then y_i = (1 - u_i) x[k_i] + u_i x[k_i + 1] per
 * series: the same numbers as gait_time_normalise, one division per table
 * instead of one per point and series. */
typedef struct kin_tn_table {
    size_t n, m;
    size_t k[GAIT_STRIDE_POINTS];
    double u[GAIT_STRIDE_POINTS];
} kin_tn_table;
void kin_tn_setup(kin_tn_table *t, size_t n, size_t m);
void kin_tn_apply(const kin_tn_table *t, const double *x, size_t stride, double *y);

/* Frame source: frame a (absolute index) is at base + (a % cap) * KIN_J * 3;
 * the batch uses cap = n_frames, the stream its ring. */
typedef struct kin_src {
    const double *base;
    size_t cap;
} kin_src;

static inline const double *kin_src_at(const kin_src *s, size_t abs_frame)
{
    return s->base + (abs_frame % s->cap) * KIN_J * 3;
}

/* Sums from which the sagittal frame follows: the plausible frame-to-frame
 * displacements of the pelvis (a jump of the tracker to another body is
 * left out), the trunk and foot points, the heel->toe vectors. Sums, so
 * that the stream keeps them over its ring by adding the new frame and
 * removing the one overwritten. */
typedef struct kin_stats {
    double disp[3];
    double trunk[3], feet[3], foot_dir[3];
    double n_disp, n_trunk, n_feet, n_foot_dir;
} kin_stats;

/* Largest plausible pelvis displacement between frames at rate: 8 m/s
 * (faster than running) but at least 0.15 m. */
double kin_jump_limit(double rate);
/* Add (sign +1) or remove (-1) the displacement prev -> row (when
 * plausible), or the points of a frame. */
void kin_stats_disp(kin_stats *st, const double *prev, const double *row, double jump, double sign);
void kin_stats_points(kin_stats *st, const double *row, double sign);
/* Its two parts: the trunk and foot points (the vertical when it is
 * inferred, unused when it is given) and the heel->toe vectors. */
void kin_stats_points_up(kin_stats *st, const double *row, double sign);
void kin_stats_foot_dir(kin_stats *st, const double *row, double sign);
void kin_stats_range(kin_stats *st, const kin_src *src, size_t first, size_t n, double rate);

/* Sagittal frame from the sums (floor_up left 0). */
int kin_frame_from_stats(const kin_stats *st, int up_axis, int up_sign, gait_sagittal_frame *out,
                         gait_error *err);
/* Sagittal frame from frames [first, first + n) of a source. */
int kin_frame_estimate(const kin_src *src, size_t first, size_t n, double rate, int up_axis,
                       int up_sign, gait_sagittal_frame *out, gait_error *err);

/* Body dimensions over frames [first, first + n) of src (gait_body_dims).
 * No allocation: the stream calls it per analysis. */
void kin_body_dims(const kin_src *src, size_t first, size_t n, gait_body_dims *out);
void kin_body_dims_unknown(gait_body_dims *out);

/* Stride sink: called with each stride found (ctx->stride). Return < 0 to
 * stop with that code. */
typedef int (*kin_emit_fn)(void *user, const gait_stride *s);

/* Buffers of one analysis, sized for up to cap frames: scratch, dead
 * between analyses, so that the streams of one thread can share one set
 * (gait_kin_scratch) instead of touching 0.7 MB each. */
typedef struct kin_bufs {
    size_t cap;
    double *sag;            /* cap * KIN_J * 2: sagittal, filled, filtered */
    double *lab;            /* cap * KIN_J * 3: lab, filled, filtered */
    double *fwd;            /* cap * 3: local heading per frame */
    double *xsh;            /* cap: x shift per frame, x = p . fwd + xsh (analyse.c) */
    double *org;            /* cap * 3: the point the shift is about (0 where xsh is 0) */
    unsigned char *filled;  /* cap * KIN_J */
    unsigned char *ok;      /* cap: essential joints valid */
    double *work;           /* filtfilt work */
    double *tmp;            /* (GAIT_SEG_COUNT + 1) * cap scratch */
    /* Segment angles of the window frames (cap * KIN_SEGC: the seven
     * segments and the pelvis axis, NaN without PELVIS_UP; raw atan2 values
     * before unwrapping), computed on first use by a stride of the analysis
     * (segc_ok[i]): the strides of both sides overlap, and the stream emits
     * both from one analysis. Cleared by kin_analyse. */
    double *segc;
    unsigned char *segc_ok;
    gait_stride *stride;    /* one stride being built */
} kin_bufs;

int kin_bufs_init(kin_bufs *b, size_t cap);
void kin_bufs_cleanup(kin_bufs *b);

/* Workspace of one analysis: parameters, the events of the last analysis
 * (the stream schedules from them) and the buffers b, its own (own, freed
 * by cleanup) or lent by a scratch for one analysis (cap <= b.cap). */
typedef struct kin_ctx {
    gait_kin_options o;
    double rate;
    size_t cap;
    kin_filter filt;
    int filter_on;
    size_t heading_h;       /* heading over +-h frames */
    kin_bufs b, own;
    gait_kin_event *ev;
    size_t ev_cap, n_ev;
    unsigned char present[KIN_J];
    gait_sagittal_frame frame;
    size_t n_filled, n_nan; /* over the last window, used joints */
} kin_ctx;

int kin_ctx_init(kin_ctx *c, const gait_kin_options *o, double rate, size_t cap, gait_error *err);
/* The same, with own buffers only when own_bufs (else b must be lent
 * before each analysis). */
int kin_ctx_init_params(kin_ctx *c, const gait_kin_options *o, double rate, size_t cap,
                        int own_bufs, gait_error *err);
void kin_ctx_cleanup(kin_ctx *c);

/* Analyse frames [first, first + n) of src: project on the sagittal frame
 * (estimated on the window unless frame is given), fill, filter, find
 * events and strides. times: optional time of each frame (indexed
 * absolute % cap like src), else t0 + (a - first0) / rate where a is the
 * absolute frame index and time_of_frame0 is the time of absolute frame 0.
 * Events go to c->ev (absolute frames); each stride is passed to emit. */
typedef struct kin_window {
    const kin_src *src;
    size_t first, n;
    const double *times;    /* optional, same indexing as src frames */
    double time0;           /* time of absolute frame 0 when times is NULL */
    const gait_sagittal_frame *frame; /* given (floor included), else: */
    const kin_stats *stats; /* sums to estimate it from, else the window's own */
    /* optional: return 0 to skip building the stride a0..a1 of side */
    int (*want)(void *user, gait_side side, size_t a0, size_t a1);
    /* optional: where to build the stride just wanted (the caller's
     * output slot, which emit then finds filled: a gait_stride is 68 kB,
     * so this saves its copy), else NULL to build in c->stride */
    gait_stride *(*slot)(void *user);
} kin_window;

int kin_analyse(kin_ctx *c, const kin_window *w, kin_emit_fn emit, void *user, gait_error *err);

/* Pair heel strikes of one side into strides over the window analysed
 * last (c->sag), events sorted by frame; each stride goes to emit. */
int kin_pair_strides(kin_ctx *c, const kin_window *w, const gait_kin_event *ev, size_t nev,
                     gait_event_source src, kin_emit_fn emit, void *user);
void kin_sort_events(gait_kin_event *ev, size_t n);

/* Whether point idx of t (-1: absent) is measured in any frame: a label
 * whose samples are all missing is no marker. */
int kin_measured(const gait_trial *t, int idx);

/* A declared vertical (*axis, *sign) against the body's direction b (feet
 * or ankles to the trunk, any length): when
 *   b . u < cos 60 deg
 * the body contradicts it: replaced by the lab axis nearest b when b lies
 * within about 37 deg of one (|b_k| >= 0.8 of unit b: a levelled lab),
 * else *axis -1, *sign 0 (to be inferred); returns 1 then, 0 when kept (or
 * nothing to check: b zero, axis not given). */
int kin_up_check(const double b[3], int *axis, int *sign);

/* gait_kin_centres of recorded joints: markers, NaN measurements. */
void kin_centres_unknown(gait_kin_centres *c);

/* Plug-in Gait's chord function: the joint centre J of a distal joint from
 * the proximal centre P, the lateral marker M and a wand marker W, at the
 * offset d (half the joint width plus the marker radius) from M, with the
 * angle P-J-M a right angle and J in the plane of P, M, W turned by beta
 * (radians, right-handed about P - M: a static trial's wand rotation
 * offset: turn = {cos beta, sin beta}, kin_wand_turn; NULL none), on the
 * side of the unit direction medial. 0, or
 * -1 (J untouched) when the points are missing, collinear or d >= |P - M|. */
int kin_chord(const double P[3], const double M[3], const double W[3], double d,
              const double medial[3], const double turn[2], double J[3]);
/* A joint centre as a node of the chord's frame at M (e1 along P - M, e2
 * medial across it in the P, M, W plane, e3 = e1 x e2): kin_node_of
 * measures it from a known centre C (a static trial's), kin_node puts it
 * back. 0, or -1 (output untouched) when points are missing or collinear. */
int kin_node(const double P[3], const double M[3], const double W[3], const double medial[3],
             const double node[3], double J[3]);
int kin_node_of(const double P[3], const double M[3], const double W[3], const double medial[3],
                const double C[3], double node[3]);
/* The chord's turn {cos beta, sin beta} of a wand rotation offset alpha
 * (degrees, the wand posterior of the joint's flexion axis positive on
 * either side, gait_kin_options.thigh_rotation_deg). */
void kin_wand_turn(double alpha_deg, int left, double turn[2]);

/* Foot joints (ankle, heel, toe of both sides) and the joints used by
 * angles and events (all but the shoulders), as bit masks. */
#define KIN_FOOT_MASK                                                                      \
    ((1u << GAIT_JOINT_ANKLE_L) | (1u << GAIT_JOINT_HEEL_L) | (1u << GAIT_JOINT_TOE_L) |   \
     (1u << GAIT_JOINT_ANKLE_R) | (1u << GAIT_JOINT_HEEL_R) | (1u << GAIT_JOINT_TOE_R))
#define KIN_USED_MASK \
    (((1u << GAIT_JOINT_COUNT) - 1u) & ~((1u << GAIT_JOINT_SHOULDER_L) | (1u << GAIT_JOINT_SHOULDER_R)))
static inline int kin_is_foot(int j)
{
    return (int)((KIN_FOOT_MASK >> j) & 1u);
}
/* Half width of the event neighbourhood, frames. */
size_t kin_event_halfwidth(const gait_kin_options *o, double rate);
/* 1 when joint j takes part in angles/events. */
static inline int kin_joint_used(int j)
{
    return (int)((KIN_USED_MASK >> j) & 1u);
}

#endif
