/* Streaming pipeline: frames pushed one at a time into a ring buffer; every
 * hop the window that holds the pending strides is analysed exactly as the
 * batch pipeline analyses a trial (kin_analyse), and the strides that lie
 * far enough inside the window are emitted once. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/kin.h"
#include "kin/kin_internal.h"

#define NONE ((size_t)-1)

struct gait_kin_stream {
    gait_kin_options o;
    double rate;
    size_t cap;          /* ring frames */
    double *ring;        /* cap * KIN_J * 3 */
    double *times;       /* cap */
    kin_ctx ctx;
    size_t n_pushed;     /* absolute index of the next frame */
    size_t base;         /* first frame of the current run (reset, time jump) */
    size_t hop, margin;
    size_t next_analysis;
    size_t last_start[2]; /* start of the last stride emitted per side */
    size_t need[2];       /* the next stride of a side starts at or after this frame */
    size_t last_dur[2];   /* frames of the last stride emitted per side (0: none) */
    int per_analysis;     /* strides per side that one analysis waits for (1, 2) */
    double last_t;
    size_t n_invalid, n_strides;
    /* Sums of the sagittal frame over the frames of the current run held in
     * the ring (added when pushed, removed when overwritten). */
    kin_stats stats;
    double jump;
    double gap_s;        /* a time jump over this starts a new run */
    /* output of the current push */
    gait_stride *out;
    size_t out_cap, n_out;
    size_t win_first;
    int flushing;
    int analysed;        /* the push's analysis ran (ctx.ev is its events) */
    int up_given;        /* options give the vertical (as kin_frame_from_stats takes it) */
};

static int stream_create(gait_kin_stream **out, const gait_kin_options *o, double rate_hz,
                         double buffer_s, int own_bufs, gait_error *err)
{
    gait_kin_options def;
    if (!out || !(rate_hz > 0.0))
        return gait_error_set(err, GAIT_EINVAL, "kin stream: NULL output or rate %g Hz", rate_hz);
    if (!o) {
        gait_kin_options_default(&def);
        o = &def;
    }
    if (o->events != GAIT_EVENTS_AUTO && o->events != GAIT_EVENTS_COORD &&
        o->events != GAIT_EVENTS_VELOCITY)
        return gait_error_set(err, GAIT_EUNSUPPORTED,
                              "kin stream: event method %d needs force plates (batch only)",
                              (int)o->events);
    if (!(o->min_stride_s > 0.0) || !(o->max_stride_s > o->min_stride_s))
        return gait_error_set(err, GAIT_EINVAL, "kin stream: stride limits %g..%g s",
                              o->min_stride_s, o->max_stride_s);
    double need_s = 2.0 * o->max_stride_s + 1.0;
    if (buffer_s <= 0.0)
        buffer_s = 2.0 * o->max_stride_s + 1.5;
    if (buffer_s < need_s)
        return gait_error_set(err, GAIT_EINVAL,
                              "kin stream: buffer of %g s below 2 x max stride + 1 s = %g s",
                              buffer_s, need_s);
    double capd = ceil(buffer_s * rate_hz);
    if (capd > 1e6)
        return gait_error_set(err, GAIT_ERANGE, "kin stream: buffer of %g frames over 1e6", capd);
    gait_kin_stream *s = calloc(1, sizeof *s);
    if (!s)
        return gait_error_set(err, GAIT_ENOMEM, "kin stream: no memory");
    s->o = *o;
    s->rate = rate_hz;
    s->cap = (size_t)capd;
    s->ring = malloc(s->cap * KIN_J * 3 * sizeof *s->ring);
    s->times = malloc(s->cap * sizeof *s->times);
    if (!s->ring || !s->times) {
        size_t cap = s->cap;
        gait_kin_stream_free(s);
        return gait_error_set(err, GAIT_ENOMEM, "kin stream: no memory for %zu frames", cap);
    }
    /* Touch the ring once here: left to the pushes, its pages fault in one
     * by one over the stream's first seconds (a few microseconds each, the
     * largest cost of a new stream's pushes in gaitd), in the hot path. */
    memset(s->ring, 0, s->cap * KIN_J * 3 * sizeof *s->ring);
    memset(s->times, 0, s->cap * sizeof *s->times);
    int rc = kin_ctx_init_params(&s->ctx, o, rate_hz, s->cap, own_bufs, err);
    if (rc != GAIT_OK) {
        gait_kin_stream_free(s);
        return rc;
    }
    /* Margin: the strikes of a stride must lie this far inside the window
     * so that their neighbourhood (half the shortest stride), the local
     * heading (+-0.5 s) and the settling of the zero-lag filter (3 cut-off
     * periods, 0.5 s at 6 Hz) are the same as in the whole trial: 0.5 s +
     * 0.2 s + 2 frames by default. Hop: the longest time between analyses
     * (schedule: or 1.1 x the last stride). */
    s->margin = s->ctx.heading_h + kin_event_halfwidth(o, rate_hz) + 2;
    s->jump = kin_jump_limit(rate_hz);
    /* the gap that filling bridges (once here: no division per frame) */
    s->gap_s = ((double)o->max_gap_frames + 1.5) / rate_hz;
    s->per_analysis = 1;
    s->up_given = o->up_axis >= 0 && o->up_axis <= 2 && (o->up_sign == 1 || o->up_sign == -1);
    s->hop = (size_t)ceil(1.0 * rate_hz);
    gait_kin_stream_reset(s);
    *out = s;
    return GAIT_OK;
}

double gait_kin_stream_min_rate_hz(const gait_kin_options *o)
{
    gait_kin_options def;
    if (!o) {
        gait_kin_options_default(&def);
        o = &def;
    }
    /* kin_filter_setup's condition, fc < rate / 2 (doubling is exact) */
    return o->cutoff_hz > 0.0 ? 2.0 * o->cutoff_hz : 0.0;
}

int gait_kin_stream_create(gait_kin_stream **out, const gait_kin_options *o, double rate_hz,
                           double buffer_s, gait_error *err)
{
    return stream_create(out, o, rate_hz, buffer_s, 1, err);
}

int gait_kin_stream_create_shared(gait_kin_stream **out, const gait_kin_options *o,
                                  double rate_hz, double buffer_s, gait_error *err)
{
    return stream_create(out, o, rate_hz, buffer_s, 0, err);
}

size_t gait_kin_stream_window_frames(const gait_kin_stream *s)
{
    return s ? s->cap : 0;
}

/* Body dimensions over the whole buffer of the run, not an analysis
 * window (a stride or two): the batch takes the whole trial. What the
 * strides of an analysis carry, and gait_kin_stream_body_dims. */
static void buffer_dims(const gait_kin_stream *s, gait_body_dims *out)
{
    size_t end = s->n_pushed;
    size_t d0 = end - s->base > s->cap ? end - s->cap : s->base;
    if (end > d0) {
        kin_src src = {s->ring, s->cap};
        kin_body_dims(&src, d0, end - d0, out);
    } else {
        kin_body_dims_unknown(out);
    }
}

int gait_kin_stream_body_dims(const gait_kin_stream *s, gait_body_dims *out, size_t *run_frames,
                              gait_error *err)
{
    if (!s || (!out && !run_frames))
        return gait_error_set(err, GAIT_EINVAL, "gait_kin_stream_body_dims: NULL argument");
    if (out)
        buffer_dims(s, out);
    if (run_frames)
        *run_frames = s->n_pushed - s->base;
    return GAIT_OK;
}

/* ---- scratch shared by the streams of one thread --------------------------- */

struct gait_kin_scratch {
    kin_bufs b;
};

int gait_kin_scratch_create(gait_kin_scratch **out, size_t frames, gait_error *err)
{
    if (!out)
        return gait_error_set(err, GAIT_EINVAL, "kin scratch: NULL output");
    gait_kin_scratch *ws = calloc(1, sizeof *ws);
    if (!ws || kin_bufs_init(&ws->b, frames ? frames : 1) != GAIT_OK) {
        free(ws);
        return gait_error_set(err, GAIT_ENOMEM, "kin scratch: no memory for %zu frames", frames);
    }
    *out = ws;
    return GAIT_OK;
}

int gait_kin_scratch_reserve(gait_kin_scratch *ws, size_t frames, gait_error *err)
{
    if (!ws)
        return gait_error_set(err, GAIT_EINVAL, "kin scratch: NULL scratch");
    if (frames <= ws->b.cap)
        return GAIT_OK;
    kin_bufs nb;
    if (kin_bufs_init(&nb, frames) != GAIT_OK)
        return gait_error_set(err, GAIT_ENOMEM, "kin scratch: no memory for %zu frames", frames);
    kin_bufs_cleanup(&ws->b);
    ws->b = nb;
    return GAIT_OK;
}

void gait_kin_scratch_free(gait_kin_scratch *ws)
{
    if (!ws)
        return;
    kin_bufs_cleanup(&ws->b);
    free(ws);
}

void gait_kin_stream_free(gait_kin_stream *s)
{
    if (!s)
        return;
    kin_ctx_cleanup(&s->ctx);
    free(s->ring);
    free(s->times);
    free(s);
}

static void restart(gait_kin_stream *s)
{
    s->base = s->n_pushed;
    memset(&s->stats, 0, sizeof s->stats);
    s->next_analysis = s->n_pushed + s->hop;
    for (int k = 0; k < 2; k++) {
        s->last_start[k] = NONE;
        s->need[k] = s->n_pushed;
        s->last_dur[k] = 0;
    }
}

void gait_kin_stream_reset(gait_kin_stream *s)
{
    if (!s)
        return;
    s->n_pushed = 0;
    s->n_invalid = 0;
    s->n_strides = 0;
    s->last_t = NAN;
    restart(s);
}

/* Which strides of the window the stream emits: those whose end strike is
 * a margin inside the newest frame (or any at the end of the stream), whose
 * start is a margin inside the oldest frame of the window (unless that is
 * the start of the run, as in the batch), not emitted before, while there is
 * room in the output. */
static int stream_want(void *user, gait_side side, size_t a0, size_t a1)
{
    gait_kin_stream *s = user;
    int k = side == GAIT_SIDE_RIGHT;
    size_t last = s->n_pushed - 1;
    if (!s->flushing && a1 + s->margin > last)
        return 0;
    if (a0 < s->win_first + s->margin && s->win_first != s->base)
        return 0;
    if (s->last_start[k] != NONE && a0 <= s->last_start[k])
        return 0;
    return s->n_out < s->out_cap;
}

/* The stride is built in place in the caller's output (want made sure
 * there is room). */
static gait_stride *stream_slot(void *user)
{
    gait_kin_stream *s = user;
    return &s->out[s->n_out];
}

static int stream_emit(void *user, const gait_stride *st)
{
    gait_kin_stream *s = user;
    int k = st->side == GAIT_SIDE_RIGHT;
    if (st != &s->out[s->n_out])
        s->out[s->n_out] = *st;
    s->n_out++;
    s->last_start[k] = st->start_frame;
    s->need[k] = st->end_frame;
    s->last_dur[k] = st->end_frame - st->start_frame;
    s->n_strides++;
    return GAIT_OK;
}

/* When the next analysis can emit a stride: for each side, the first pair
 * of strikes after its last emitted stride, as the last analysis saw them,
 * is emittable once its end strike is a margin old; without such a pair the
 * next strike is expected within 1.05 of the last stride after the last one (or,
 * before the first stride, is not yet visible: not before the margin less
 * the neighbourhood). The later of the two sides is taken, so that one
 * analysis emits the strides of both (the windows of consecutive steps
 * overlap by most of their length): a stride comes out 0.7 to 1.3 s after
 * its end strike. At most a hop later, at least the next frame. The
 * schedule only saves work: any analysis that holds a stride with its
 * margins emits the same stride. */
static void schedule(gait_kin_stream *s)
{
    const kin_ctx *c = &s->ctx;
    size_t now = s->n_pushed;
    size_t lo = (size_t)ceil(s->o.min_stride_s * s->rate), hi = (size_t)floor(s->o.max_stride_s * s->rate);
    size_t hw = kin_event_halfwidth(&s->o, s->rate);
    size_t next = 0;
    int any = s->last_dur[0] || s->last_dur[1];
    for (int k = 0; k < 2; k++) {
        gait_side side = k ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        /* a side without strides while the other has some (one-legged
         * marker set, a foot out of view) does not hold the other back */
        if (any && !s->last_dur[k])
            continue;
        size_t cand = now + (s->margin > hw ? s->margin - hw : 1);
        if (s->last_dur[k]) {
            size_t pred = s->need[k] + (size_t)(1.05 * (double)s->last_dur[k]) + s->margin + 1;
            if (pred > cand)
                cand = pred;
        }
        size_t prev = NONE;
        for (size_t i = 0; i < c->n_ev; i++) {
            const gait_kin_event *e = &c->ev[i];
            if (e->kind != GAIT_EVENT_HEEL_STRIKE || e->side != side || e->frame < s->need[k])
                continue;
            if (s->last_start[k] != NONE && e->frame <= s->last_start[k])
                continue;
            if (prev != NONE && e->frame - prev >= lo && e->frame - prev <= hi) {
                /* A pair the analysis just done held with its margins and
                 * did not emit though it had room is no stride (a tracker
                 * jump or a gap between the strikes splits the window
                 * there) and stays none: without this its time would be
                 * past and every frame would be analysed until the
                 * strides after the split are due. */
                if (s->analysed && e->frame + s->margin < now && s->n_out < s->out_cap) {
                    prev = e->frame;
                    continue;
                }
                cand = e->frame + s->margin + 1;
                break;
            }
            prev = e->frame;
        }
        /* waiting for one more stride of the side: its end a stride later */
        if (s->per_analysis > 1 && s->last_dur[k])
            cand += (size_t)(1.05 * (double)s->last_dur[k]);
        /* the later of the two sides: one analysis emits both strides */
        if (cand > next)
            next = cand;
    }
    /* At most a hop, or a stride (1.1 x the longer last one, over the 1.05
     * of the predictions) when that is longer: a hop shorter than the
     * stride cut every other analysis short of the later side's stride (at
     * 1.1 s strides a third of the analyses then emitted one stride, not
     * two). */
    size_t hop = s->hop;
    size_t dur = s->last_dur[0] > s->last_dur[1] ? s->last_dur[0] : s->last_dur[1];
    if ((size_t)(1.1 * (double)dur) > hop)
        hop = (size_t)(1.1 * (double)dur);
    hop *= (size_t)s->per_analysis;
    if (next > now + hop)
        next = now + hop;
    /* before the oldest pending stride start (less the margin) leaves the
     * ring */
    size_t oldest = s->need[0] < s->need[1] ? s->need[0] : s->need[1];
    oldest = oldest > s->margin ? oldest - s->margin : 0;
    if (oldest < s->base)
        oldest = s->base;
    if (next > oldest + s->cap)
        next = oldest + s->cap;
    s->next_analysis = next > now ? next : now + 1;
}

static int analyse_window(gait_kin_stream *s, gait_kin_scratch *ws, gait_error *err)
{
    size_t end = s->n_pushed;
    s->analysed = 0;
    size_t first = s->need[0] < s->need[1] ? s->need[0] : s->need[1];
    first = first > s->margin ? first - s->margin : 0;
    if (first < s->base)
        first = s->base;
    if (end - first > s->cap)
        first = end - s->cap;
    size_t hw = kin_event_halfwidth(&s->o, s->rate);
    if (end - first < 2 * hw + 2)
        return GAIT_OK;
    kin_src src = {s->ring, s->cap};
    kin_window w = {&src, first, end - first, s->times, 0.0, NULL, &s->stats, stream_want,
                    stream_slot};
    s->win_first = first;
    gait_error e2;
    /* the scratch's buffers for this analysis only (the next one may be on
     * another thread's) */
    if (ws)
        s->ctx.b = ws->b;
    size_t n_before = s->n_out;
    int rc = kin_analyse(&s->ctx, &w, stream_emit, s, &e2);
    if (rc == GAIT_OK && s->n_out > n_before) {
        gait_body_dims dims;
        buffer_dims(s, &dims);
        for (size_t i = n_before; i < s->n_out; i++)
            s->out[i].dims = dims;
    }
    s->ctx.b = s->ctx.own;
    s->analysed = rc == GAIT_OK;
    if (rc == GAIT_ENODATA)
        return GAIT_OK; /* nothing usable in the window yet */
    if (rc != GAIT_OK) {
        if (err)
            *err = e2;
        return rc;
    }
    return GAIT_OK;
}

/* Buffers for the analysis: the scratch's (large enough) or the stream's
 * own. */
static int check_bufs(const gait_kin_stream *s, const gait_kin_scratch *ws, gait_error *err)
{
    if (ws ? ws->b.cap < s->cap : !s->ctx.own.sag)
        return gait_error_set(err, ws ? GAIT_ERANGE : GAIT_EINVAL,
                              "kin stream: %s (the stream needs %zu frames)",
                              ws ? "scratch too small" : "shared stream without a scratch", s->cap);
    return GAIT_OK;
}

/* The sums of the frame's points that the sagittal frame will use: with
 * the vertical given (kin_frame_from_stats then reads neither), not the
 * trunk and foot points (two thirds of the per-frame cost of the sums). */
static void stats_points(gait_kin_stream *s, const double *row, double sign)
{
    if (!s->up_given)
        kin_stats_points_up(&s->stats, row, sign);
    kin_stats_foot_dir(&s->stats, row, sign);
}

int gait_kin_stream_push(gait_kin_stream *s, const gait_kin_frame *f, gait_stride *out,
                         size_t cap, size_t *n_out, gait_error *err)
{
    return gait_kin_stream_push_ws(s, NULL, f, out, cap, n_out, err);
}

int gait_kin_stream_push_ws(gait_kin_stream *s, gait_kin_scratch *ws, const gait_kin_frame *f,
                            gait_stride *out, size_t cap, size_t *n_out, gait_error *err)
{
    if (!s || !f || !n_out || (cap && !out))
        return gait_error_set(err, GAIT_EINVAL, "kin stream: NULL argument");
    int brc = check_bufs(s, ws, err);
    if (brc != GAIT_OK)
        return brc;
    *n_out = 0;
    /* A jump in time over the gap that filling bridges: a new run. */
    if (isfinite(s->last_t) && isfinite(f->time_s) &&
        f->time_s - s->last_t > s->gap_s)
        restart(s);
    s->last_t = f->time_s;
    size_t slot = s->n_pushed % s->cap;
    double *row = s->ring + slot * KIN_J * 3;
    /* The frame about to be overwritten leaves the sums, with the
     * displacement to its successor (still in the ring). */
    if (s->n_pushed >= s->base + s->cap) {
        size_t old = s->n_pushed - s->cap;
        stats_points(s, row, -1.0);
        if (old + 1 < s->n_pushed)
            kin_stats_disp(&s->stats, row, s->ring + ((old + 1) % s->cap) * KIN_J * 3, s->jump,
                           -1.0);
    }
    /* x - x is 0 for a finite x and NaN otherwise: a frame all valid and
     * finite (the common case) is copied by a vector loop, without a branch
     * per joint */
    const double *xyz = &f->xyz[0][0];
    double all = 0.0;
    for (int l = 0; l < KIN_J * 3; l++)
        all += xyz[l] - xyz[l];
    int all_ok = all == 0.0 && (f->valid & ((1u << KIN_J) - 1u)) == (1u << KIN_J) - 1u;
    for (int l = 0; all_ok && l < KIN_J * 3; l++)
        row[l] = xyz[l];
    for (int j = 0; !all_ok && j < KIN_J; j++) {
        const double *p = f->xyz[j];
        if ((f->valid >> j & 1u) && isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2])) {
            row[3 * j] = p[0];
            row[3 * j + 1] = p[1];
            row[3 * j + 2] = p[2];
        } else {
            row[3 * j] = row[3 * j + 1] = row[3 * j + 2] = NAN;
            s->n_invalid++;
        }
    }
    s->times[slot] = f->time_s;
    if (s->n_pushed > s->base)
        kin_stats_disp(&s->stats, s->ring + ((s->n_pushed - 1) % s->cap) * KIN_J * 3, row,
                       s->jump, 1.0);
    stats_points(s, row, 1.0);
    s->n_pushed++;
    if (s->n_pushed < s->next_analysis)
        return GAIT_OK;
    s->out = out;
    s->out_cap = cap;
    s->n_out = 0;
    s->flushing = 0;
    int rc = analyse_window(s, ws, err);
    schedule(s);
    *n_out = s->n_out;
    return rc;
}

int gait_kin_stream_flush(gait_kin_stream *s, gait_stride *out, size_t cap, size_t *n_out,
                          gait_error *err)
{
    return gait_kin_stream_flush_ws(s, NULL, out, cap, n_out, err);
}

int gait_kin_stream_flush_ws(gait_kin_stream *s, gait_kin_scratch *ws, gait_stride *out,
                             size_t cap, size_t *n_out, gait_error *err)
{
    if (!s || !n_out || (cap && !out))
        return gait_error_set(err, GAIT_EINVAL, "kin stream: NULL argument");
    int brc = check_bufs(s, ws, err);
    if (brc != GAIT_OK)
        return brc;
    *n_out = 0;
    if (s->n_pushed == s->base)
        return GAIT_OK;
    s->out = out;
    s->out_cap = cap;
    s->n_out = 0;
    s->flushing = 1;
    int rc = analyse_window(s, ws, err);
    s->flushing = 0;
    *n_out = s->n_out;
    return rc;
}

int gait_kin_stream_set_strides_per_analysis(gait_kin_stream *s, int n, gait_error *err)
{
    if (!s || n < 1 || n > 2)
        return gait_error_set(err, GAIT_EINVAL, "kin stream: %d strides per analysis (1 or 2)", n);
    s->per_analysis = n;
    return GAIT_OK;
}

size_t gait_kin_stream_n_frames(const gait_kin_stream *s)
{
    return s ? s->n_pushed : 0;
}
size_t gait_kin_stream_frames_to_analysis(const gait_kin_stream *s)
{
    if (!s)
        return 0;
    return s->next_analysis > s->n_pushed ? s->next_analysis - s->n_pushed : 1;
}
size_t gait_kin_stream_n_invalid(const gait_kin_stream *s)
{
    return s ? s->n_invalid : 0;
}
size_t gait_kin_stream_n_strides(const gait_kin_stream *s)
{
    return s ? s->n_strides : 0;
}
