/* gaitd streams: per-stream validation and queueing (main thread), the
 * streaming kinematics and the stride handler (workers), live enrollment. */
#include "daemon.h"
#include "refine.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gait/error.h"
#include "gait/invdyn.h"

#define STREAM_BATCH 128
#define STRIDES_PER_PUSH 4
#define RING_INITIAL 32
#define AUDIT_MAX 4096
/* a restarted sender's clock went back: the kinematics' time jumps this
 * far ahead instead, past any gap they bridge (a new run) */
#define GD_RESYNC_JUMP_S 5.0

/* The identify audit records (gd_store_audit_rec) are queued here and
 * written by the trainer thread, a batch per transaction. */

/* Per worker thread (not per stream): the strides one push can emit
 * (gait_stride is large and stride handling ends within the task), the
 * raw signature, the matching scratch and the kinematics' analysis
 * buffers (the streams are created without their own: 0.7 MB each at
 * 100 Hz that hundreds of streams touched in turn, now one set that stays
 * in the worker's cache). Created when the thread starts (gd_worker_init,
 * a pool hook), so that nothing on a stride's path allocates; the
 * kinematics scratch grows once if a stream needs a longer window than any
 * before (a higher rate). */
typedef struct gd_worker {
    gait_stride out[STRIDES_PER_PUSH];
    double raw[GAIT_SIG_DIM];
    gd_engine_ws *ws;
    gait_kin_scratch *kin_ws;
    gait_dyn_stride_work *dyn; /* the strides' kinetics */
    double grf[GAIT_STRIDE_MAX_RAW * 2 * 3]; /* a stride's measured forces */
} gd_worker;

static _Thread_local gd_worker *tls_worker;

void gd_worker_init(void *arg)
{
    gd_daemon *d = arg;
    gd_worker *w = calloc(1, sizeof *w);
    /* 100 Hz with the default stride limits (6.5 s): grown when needed */
    if (w && (gd_engine_ws_create(d->engine, &w->ws) ||
              gait_kin_scratch_create(&w->kin_ws, 650, NULL) ||
              gait_dyn_stride_work_setup(&w->dyn, NULL))) {
        gd_engine_ws_free(w->ws);
        gait_kin_scratch_free(w->kin_ws);
        free(w);
        w = NULL;
    }
    if (!w)
        gd_log(GD_LOG_ERR, "worker: no scratch (out of memory): its streams' frames are dropped");
    tls_worker = w;
}

void gd_worker_fini(void *arg)
{
    (void) arg;
    if (tls_worker) {
        gd_engine_ws_free(tls_worker->ws);
        gait_kin_scratch_free(tls_worker->kin_ws);
        gait_dyn_stride_work_cleanup(tls_worker->dyn);
        free(tls_worker);
        tls_worker = NULL;
    }
}

gd_engine_ws *gd_worker_ws(void)
{
    return tls_worker ? tls_worker->ws : NULL;
}

/* FNV-1a of a stream id */
static size_t id_hash(const char *id)
{
    uint64_t h = 1469598103934665603ULL;
    for (const unsigned char *p = (const unsigned char *) id; *p; p++) {
        h ^= *p;
        h *= 1099511628211ULL;
    }
    return (size_t) (h ^ (h >> 29));
}

/* One stride's answer, everything of its IdentifyResult but the revision,
 * the final flag and the publication times. */
typedef struct stride_answer {
    gait_v1_IdentifyResult r;
    gait_v1_Candidate cand[gait_v1_TOPK_MAX];
    gait_v1_Deviation dev[gait_v1_DEVIATIONS_MAX];
    gd_match m;                  /* the match (n 0 without one): the audit's */
    const double *raw;           /* its signature; NULL when refused */
    gait_fit_body fit_body;      /* the stream's body as it was scored: the model fit's */
} stride_answer;

/* A live enrollment that was collecting when a held stride came: only the
 * same one takes it when it is settled. */
typedef struct enroll_tag {
    int on;
    uint64_t request_id;
    char client_id[64];
} enroll_tag;

typedef struct gd_held {
    gait_stride st;
    uint32_t index;
    int64_t arrival_ns;
    enroll_tag tag;
    stride_answer a;             /* revision 0's: final as it is when not rescored */
    double raw[GAIT_SIG_DIM];
} gd_held;

int gd_streams_init(gd_daemon *d)
{
    pthread_mutex_init(&d->held_lock, NULL); /* destroyed by gd_streams_fini */
    d->n_slots = (size_t) d->cfg.max_streams;
    d->streams = calloc(d->n_slots, sizeof *d->streams);
    d->waiting = calloc(d->n_slots, sizeof *d->waiting);
    d->waiting_stream = calloc(d->n_slots, sizeof *d->waiting_stream);
    size_t hs = 16;
    while (hs < 2 * d->n_slots)
        hs *= 2;
    d->hash = calloc(hs, sizeof *d->hash);
    d->hash_mask = hs - 1;
    d->dirty = calloc(d->n_slots, sizeof *d->dirty);
    d->dirty_args = calloc(d->n_slots, sizeof *d->dirty_args);
    d->urgent = calloc(d->n_slots, sizeof *d->urgent);
    d->urgent_args = calloc(d->n_slots, sizeof *d->urgent_args);
    d->closing = calloc(d->n_slots, sizeof *d->closing);
    d->n_closing = 0;
    d->n_dirty = 0;
    d->free_hint = 0;
    size_t np = d->cfg.rescore_strides ? (size_t) d->cfg.rescore_pool : 0;
    d->held_pool = np ? malloc(np * sizeof *d->held_pool) : NULL;
    d->held_free = np ? malloc(np * sizeof *d->held_free) : NULL;
    d->held_n_free = 0;
    if (!d->streams || !d->waiting || !d->waiting_stream || !d->hash || !d->dirty ||
        !d->dirty_args || !d->urgent || !d->urgent_args || !d->closing ||
        (np && (!d->held_pool || !d->held_free)))
        return GAIT_ENOMEM;
    for (size_t i = 0; i < np; i++)
        d->held_free[d->held_n_free++] = &d->held_pool[np - 1 - i];
    for (size_t i = 0; i < d->n_slots; i++) {
        gd_stream *s = &d->streams[i];
        pthread_mutex_init(&s->lock, NULL);
        atomic_init(&s->frames, 0);
        atomic_init(&s->dropped, 0);
        atomic_init(&s->strides, 0);
        s->task_arg[0] = d;
        s->task_arg[1] = s;
    }
    return 0;
}

static void live_enroll_clear(gd_live_enroll *e)
{
    free(e->raw);
    free(e->quality);
    free(e->side);
    memset(e, 0, sizeof *e);
}

/* A ring of cap frames' forces, none measured yet (NaN): frames queued
 * before a StreamInfo said has_forces have none. */
static double *fring_alloc(size_t cap)
{
    double *f = malloc(cap * GD_FRAME_FORCE_VALUES * sizeof *f);
    for (size_t i = 0; f && i < cap * GD_FRAME_FORCE_VALUES; i++)
        f[i] = NAN;
    return f;
}

static void held_give(gd_daemon *d, struct gd_held *h)
{
    pthread_mutex_lock(&d->held_lock);
    d->held_free[d->held_n_free++] = h;
    pthread_mutex_unlock(&d->held_lock);
}

static void stream_release(gd_daemon *d, gd_stream *s)
{
    /* the kinematics' state (most of a stream's memory) stays with the
     * slot for its next stream: reset, not reallocated, when the rate and
     * the up axis match (no page faults on the frame path of new streams) */
    if (s->kin) {
        gait_kin_stream_free(s->spare_kin);
        s->spare_kin = s->kin;
        s->spare_rate_hz = s->rate_hz;
        s->spare_up_axis = s->up_axis;
        s->spare_up_sign = s->up_sign;
        s->kin = NULL;
    }
    free(s->ring);
    s->ring = NULL;
    free(s->arrival);
    s->arrival = NULL;
    free(s->fring);
    s->fring = NULL;
    gd_force_hist_free(&s->fh);
    s->has_forces = 0;
    gd_engine_fusion_free(&s->fusion);
    live_enroll_clear(&s->enroll);
    for (size_t i = 0; i < s->n_held; i++)
        held_give(d, s->held[i]); /* gaitd stops: gd_streams_settle_all published them */
    s->n_held = 0;
    s->settled = 0;
    s->cap = s->head = s->count = 0;
}

void gd_streams_fini(gd_daemon *d)
{
    if (!d->streams)
        return;
    for (size_t i = 0; i < d->n_slots; i++) {
        stream_release(d, &d->streams[i]);
        gait_kin_stream_free(d->streams[i].spare_kin);
        d->streams[i].spare_kin = NULL;
        pthread_mutex_destroy(&d->streams[i].lock);
        if (d->waiting)
            live_enroll_clear(&d->waiting[i]);
    }
    free(d->streams);
    d->streams = NULL;
    free(d->held_pool);
    d->held_pool = NULL;
    free(d->held_free);
    d->held_free = NULL;
    pthread_mutex_destroy(&d->held_lock);
    free(d->waiting);
    d->waiting = NULL;
    free(d->waiting_stream);
    d->waiting_stream = NULL;
    free(d->hash);
    d->hash = NULL;
    free(d->dirty);
    free(d->dirty_args);
    free(d->urgent);
    free(d->urgent_args);
    free(d->closing);
    d->dirty = NULL;
    d->urgent = NULL;
    d->closing = NULL;
    d->n_closing = 0;
    pthread_mutex_lock(&d->audit_lock);
    free(d->audit);
    d->audit = NULL;
    d->audit_n = d->audit_cap = 0;
    pthread_mutex_unlock(&d->audit_lock);
}

/* The slot of a stream that is not free (main thread: ids and the hash
 * are written by the main thread only; the state under the slot's lock,
 * since a worker frees a closing slot). Slots found free on the way are
 * unlinked. */
static gd_stream *find_stream(gd_daemon *d, const char *id)
{
    gd_stream *closing = NULL;
    gd_stream **pp = &d->hash[id_hash(id) & d->hash_mask];
    while (*pp) {
        gd_stream *s = *pp;
        pthread_mutex_lock(&s->lock);
        gd_stream_state st = s->state;
        pthread_mutex_unlock(&s->lock);
        if (st == GD_STREAM_FREE) {
            *pp = s->hnext;
            s->hnext = NULL;
            s->in_hash = 0;
            continue;
        }
        if (!strcmp(s->id, id)) {
            if (st == GD_STREAM_ACTIVE)
                return s;
            closing = s;
        }
        pp = &s->hnext;
    }
    return closing;
}

static void hash_unlink(gd_daemon *d, gd_stream *s)
{
    if (!s->in_hash)
        return;
    gd_stream **pp = &d->hash[id_hash(s->id) & d->hash_mask];
    while (*pp && *pp != s)
        pp = &(*pp)->hnext;
    if (*pp)
        *pp = s->hnext;
    s->hnext = NULL;
    s->in_hash = 0;
}

static void hash_insert(gd_daemon *d, gd_stream *s)
{
    size_t b = id_hash(s->id) & d->hash_mask;
    s->hnext = d->hash[b];
    d->hash[b] = s;
    s->in_hash = 1;
}

static int stream_active(gd_stream *s)
{
    pthread_mutex_lock(&s->lock);
    int a = s->state == GD_STREAM_ACTIVE;
    pthread_mutex_unlock(&s->lock);
    return a;
}

size_t gd_streams_active(gd_daemon *d)
{
    size_t n = 0;
    for (size_t i = 0; i < d->n_slots; i++) {
        pthread_mutex_lock(&d->streams[i].lock);
        n += d->streams[i].state == GD_STREAM_ACTIVE;
        pthread_mutex_unlock(&d->streams[i].lock);
    }
    return n;
}

static void axis_of(gait_v1_Axis a, int *axis, int *sign)
{
    *axis = ((int) a - 1) / 2;
    *sign = (((int) a - 1) % 2) ? -1 : 1;
}

static int make_kin(gd_daemon *d, gd_stream *s, gait_kin_stream **out)
{
    if (s->spare_kin && s->spare_rate_hz == s->rate_hz && s->spare_up_axis == s->up_axis &&
        s->spare_up_sign == s->up_sign) {
        gait_kin_stream_reset(s->spare_kin);
        *out = s->spare_kin;
        s->spare_kin = NULL;
        return 0;
    }
    gait_kin_stream_free(s->spare_kin);
    s->spare_kin = NULL;
    gait_kin_options o;
    gd_kin_options(&o, s->up_axis, s->up_sign, d->cfg.foot_flat);
    gait_error err;
    gait_error_clear(&err);
    int rc = gait_kin_stream_create_shared(out, &o, s->rate_hz, 0, &err);
    if (rc)
        gd_log_limited(&d->rl_stream, GD_LOG_ERR, "stream %s: kinematics: %s", s->id, err.msg);
    return rc;
}

static void publish_enroll_reply(gd_daemon *d, const gd_live_enroll *e, gait_v1_Status st,
                                 const char *reason, uint32_t stored)
{
    gait_v1_EnrollReply rep;
    memset(&rep, 0, sizeof rep);
    gait_proto_set_string(rep.client_id, sizeof rep.client_id, e->client_id);
    rep.request_id = e->request_id;
    rep.status = st;
    snprintf(rep.reason, sizeof rep.reason, "%s", reason);
    gait_proto_set_string(rep.subject_id, sizeof rep.subject_id, e->subject_id);
    rep.strides_collected = e->collected;
    rep.strides_needed = e->needed;
    rep.templates_stored = stored;
    rep.verdicts._buffer = (gait_v1_StrideVerdict *) e->verdicts;
    rep.verdicts._length = e->n_verdicts;
    rep.verdicts._maximum = gait_v1_STRIDES_MAX;
    gd_reply_write(d, GAIT_TOPIC_ENROLL_REPLY, &rep, e->client_id, e->request_id);
}

static void stream_task(void *arg);
static void stream_cancel(void *arg);
static void enroll_refuse(gd_daemon *d, gd_live_enroll *e, gait_v1_Reason r, gait_v1_Status st,
                          const char *why);

static void settle(gd_daemon *d, gd_stream *s, const struct gait_body_dims *dims, int locked);

/* A closing stream's end, its strides all handled (under s->lock): a live
 * enrollment still collecting is answered, the slot released. */
static void stream_end(gd_daemon *d, gd_stream *s)
{
    /* held strides not settled by a task (the queue was full, or gaitd
     * stops): final as they were */
    settle(d, s, NULL, 1);
    if (s->enroll.active) {
        publish_enroll_reply(d, &s->enroll, gait_v1_STATUS_NOT_FOUND,
                             "the stream ended before enough strides", 0);
        live_enroll_clear(&s->enroll);
    }
    stream_release(d, s);
    s->state = GD_STREAM_FREE;
}

/* The end of an active stream (main thread): CLOSING, and a last task
 * that analyses its queued frames, flushes the strides the analysis
 * margin holds back and releases the slot. */
static void stream_close(gd_daemon *d, gd_stream *s)
{
    s->close_pending = 0;
    pthread_mutex_lock(&s->lock);
    if (s->state == GD_STREAM_ACTIVE) {
        s->state = GD_STREAM_CLOSING;
        /* a live enrollment on it takes the flushed strides too:
         * answered by the task (stream_end) */
        if (!s->scheduled) {
            /* nothing queued: a task on a worker all the same, for
             * the strides the analysis margin still holds back
             * (the last one or two of every walk), flushed and
             * answered there before the slot is released */
            s->scheduled = 1;
            pthread_mutex_unlock(&s->lock);
            void *args[1] = { s->task_arg };
            size_t queued = 0;
            if (!atomic_load(&d->stopping))
                gd_pool_submit_many(d->pool, stream_task, stream_cancel, args, 1, &queued);
            pthread_mutex_lock(&s->lock);
            if (queued != 1 && s->state == GD_STREAM_CLOSING) {
                /* the queue is full (or gaitd stops): release now,
                 * the held-back strides unanswered */
                if (!atomic_load(&d->stopping))
                    gd_log_limited(&d->rl_stream, GD_LOG_WARNING,
                                   "stream %s ended with the work queue full: its last "
                                   "strides not analysed",
                                   s->id);
                stream_end(d, s);
                s->scheduled = 0;
            }
        }
    }
    pthread_mutex_unlock(&s->lock);
    gd_log(GD_LOG_INFO, "stream %s ended", s->id);
}

void gd_streams_close_pending(gd_daemon *d)
{
    size_t n = d->n_closing;
    d->n_closing = 0;
    for (size_t i = 0; i < n; i++)
        if (d->closing[i]->close_pending)
            stream_close(d, d->closing[i]);
}

size_t gd_streams_closes_pending(const gd_daemon *d)
{
    return d->n_closing;
}

void gd_streams_on_info(gd_daemon *d, const gait_v1_StreamInfo *si, int valid)
{
    char why[256];
    if (!memchr(si->stream_id, 0, sizeof si->stream_id) || !gait_proto_id_valid(si->stream_id)) {
        gd_counters_add(&d->counters, gait_v1_REASON_BAD_ID, 1);
        gd_log_limited(&d->rl_stream, GD_LOG_WARNING, "StreamInfo with an invalid stream id refused");
        return;
    }
    gd_stream *s = find_stream(d, si->stream_id);
    if (!valid) {
        /* The end is taken with the StreamInfo samples, before the Frame
         * samples of the same wake (gaitd.c): closed now, the frames the
         * sender wrote before its dispose, in our reader already, would be
         * dropped as after the end. So the close waits for the frames
         * (gd_streams_close_pending, after they are taken); the stream
         * takes frames until then. */
        if (s && !s->close_pending && stream_active(s) && d->n_closing < d->n_slots) {
            s->close_pending = 1;
            d->closing[d->n_closing++] = s;
        } else if (s && !s->close_pending) {
            stream_close(d, s); /* not active: nothing happens but the log */
        }
        return;
    }
    if (s && s->close_pending) {
        /* a new StreamInfo for a stream whose end is still pending (its
         * sender restarted it at once): the old one ends now, the frames
         * from here on are the new one's */
        stream_close(d, s);
        s = find_stream(d, si->stream_id);
    }
    gait_v1_Reason r = gd_streaminfo_check(si, d->cfg.max_frame_rate, why, sizeof why);
    if (r != gait_v1_REASON_NONE) {
        gd_counters_add(&d->counters, r, 1);
        gd_log_limited(&d->rl_stream, GD_LOG_WARNING, "StreamInfo %s refused (%s): %s",
                       si->stream_id, gait_proto_reason_name(r), why);
        return;
    }
    int axis, sign;
    axis_of(si->up_axis, &axis, &sign);
    if (s) {
        pthread_mutex_lock(&s->lock);
        if (s->state == GD_STREAM_ACTIVE) {
            int changed = s->rate_hz != si->frame_rate_hz || s->up_axis != axis ||
                          s->up_sign != sign || s->check.joint_mask != si->joint_mask ||
                          s->check.unit_scale != gd_unit_scale(si->length_unit) ||
                          s->neck_from_pelvis != (si->neck_from_pelvis != 0);
            s->height_m = si->height_m;
            gd_body_hints_from_info(si, &s->body);
            if (si->has_forces && !s->fring)
                s->fring = fring_alloc(s->cap);
            s->has_forces = si->has_forces && s->fring;
            snprintf(s->claimed_subject, sizeof s->claimed_subject, "%s", si->claimed_subject_id);
            if (changed) {
                s->rate_hz = si->frame_rate_hz;
                s->up_axis = axis;
                s->up_sign = sign;
                s->neck_from_pelvis = si->neck_from_pelvis != 0;
                gd_frame_check_init(&s->check, si->joint_mask, gd_unit_scale(si->length_unit),
                                    d->cfg.max_frame_rate);
                s->have_t0 = 0;
                s->reconfigure = 1; /* the worker starts its kinematics, forces, plates again */
            }
            pthread_mutex_unlock(&s->lock);
            return;
        }
        pthread_mutex_unlock(&s->lock);
        /* closing: a new slot below */
    }
    gd_stream *slot = NULL;
    /* first a free slot that kept the kinematics of a stream like this one
     * (reset instead of allocated and faulted in again), else any */
    for (size_t i = 0; i < d->n_slots && !slot; i++) {
        gd_stream *c = &d->streams[i];
        pthread_mutex_lock(&c->lock);
        if (c->state == GD_STREAM_FREE && !c->dirty && c->spare_kin &&
            c->spare_rate_hz == si->frame_rate_hz && c->spare_up_axis == axis &&
            c->spare_up_sign == sign)
            slot = c;
        pthread_mutex_unlock(&c->lock);
    }
    for (size_t k = 0; k < d->n_slots && !slot; k++) {
        size_t i = (d->free_hint + k) % d->n_slots;
        pthread_mutex_lock(&d->streams[i].lock);
        if (d->streams[i].state == GD_STREAM_FREE && !d->streams[i].dirty) {
            slot = &d->streams[i];
            d->free_hint = i + 1;
        }
        pthread_mutex_unlock(&d->streams[i].lock);
    }
    if (!slot) {
        gd_counters_add(&d->counters, gait_v1_REASON_TOO_MANY_STREAMS, 1);
        gd_log_limited(&d->rl_stream, GD_LOG_WARNING,
                       "stream %s refused: max_streams (%ld) reached", si->stream_id,
                       d->cfg.max_streams);
        return;
    }
    s = slot;
    hash_unlink(d, s); /* freed by a worker since: its old id */
    pthread_mutex_lock(&s->lock);
    snprintf(s->id, sizeof s->id, "%s", si->stream_id);
    s->rate_hz = si->frame_rate_hz;
    s->up_axis = axis;
    s->up_sign = sign;
    s->neck_from_pelvis = si->neck_from_pelvis != 0;
    s->height_m = si->height_m;
    gd_body_hints_from_info(si, &s->body);
    snprintf(s->claimed_subject, sizeof s->claimed_subject, "%s", si->claimed_subject_id);
    gd_frame_check_init(&s->check, si->joint_mask, gd_unit_scale(si->length_unit),
                        d->cfg.max_frame_rate);
    gait_dyn_live_plates_init(&s->plates);
    s->have_t0 = 0;
    /* the ring grows up to queue_depth when a worker falls behind */
    s->cap = (size_t) d->cfg.queue_depth < RING_INITIAL ? (size_t) d->cfg.queue_depth : RING_INITIAL;
    s->ring = malloc(s->cap * sizeof *s->ring);
    s->arrival = malloc(s->cap * sizeof *s->arrival);
    /* the frames' forces per foot, only when the stream says it has them */
    s->fring = si->has_forces ? fring_alloc(s->cap) : NULL;
    s->has_forces = si->has_forces && s->fring;
    s->head = s->count = 0;
    s->stride_index = 0;
    s->up_warned = 0;
    s->last_audited[0] = '\0';
    s->base.resolved = 0;
    s->reconfigure = 0;
    s->due = 0;
    s->promoted = 0;
    atomic_store(&s->frames, 0);
    atomic_store(&s->dropped, 0);
    atomic_store(&s->strides, 0);
    s->frames_at_last_status = 0;
    s->last_status_ns = gd_now_mono_ns();
    s->measured_rate = 0;
    int rc = (s->ring && s->arrival) ? make_kin(d, s, &s->kin) : GAIT_ENOMEM;
    if (rc) {
        stream_release(d, s);
        pthread_mutex_unlock(&s->lock);
        gd_counters_add(&d->counters, gait_v1_REASON_INTERNAL, 1);
        return;
    }
    s->state = GD_STREAM_ACTIVE;
    hash_insert(d, s);
    /* an enrollment asked for before the stream appeared */
    for (size_t i = 0; i < d->n_slots; i++)
        if (d->waiting[i].active && !strcmp(d->waiting_stream[i], s->id)) {
            s->enroll = d->waiting[i];
            memset(&d->waiting[i], 0, sizeof d->waiting[i]);
            if (!s->enroll.subject_id[0])
                snprintf(s->enroll.subject_id, sizeof s->enroll.subject_id, "%s",
                         s->claimed_subject);
            if (!gait_proto_id_valid(s->enroll.subject_id)) {
                enroll_refuse(d, &s->enroll, gait_v1_REASON_BAD_ID, gait_v1_STATUS_INVALID,
                              "no subject id (request or StreamInfo.claimed_subject_id)");
            } else {
                if (!(s->enroll.height_m > 0))
                    s->enroll.height_m = s->height_m;
                publish_enroll_reply(d, &s->enroll, gait_v1_STATUS_IN_PROGRESS,
                                     "collecting strides", 0);
            }
            break;
        }
    pthread_mutex_unlock(&s->lock);
    gd_log(GD_LOG_INFO, "stream %s: %s at %.1f Hz, joints 0x%04x", s->id, si->source_system,
           si->frame_rate_hz, (unsigned) si->joint_mask);
}

/* ------------------------------------------------------------ worker side */

static void audit_identify(gd_daemon *d, gd_stream *s, uint32_t index, const gd_match *m)
{
    if (m->decision != gait_v1_DECISION_MATCH || !m->n ||
        !strcmp(s->last_audited, m->cand[0].subject_id))
        return;
    snprintf(s->last_audited, sizeof s->last_audited, "%s", m->cand[0].subject_id);
    /* queued: the store (synchronous=FULL, shared with the trainer) is
     * written by the trainer thread, never on the result's path */
    pthread_mutex_lock(&d->audit_lock);
    if (d->audit_n == d->audit_cap && d->audit_cap < AUDIT_MAX) {
        size_t nc = d->audit_cap ? 2 * d->audit_cap : 64;
        gd_store_audit_rec *a = realloc(d->audit, nc * sizeof *a);
        if (a) {
            d->audit = a;
            d->audit_cap = nc;
        }
    }
    if (d->audit_n < d->audit_cap) {
        gd_store_audit_rec *a = &d->audit[d->audit_n++];
        snprintf(a->subject_id, sizeof a->subject_id, "%s", m->cand[0].subject_id);
        snprintf(a->detail, sizeof a->detail, "stream=%s stride=%u score=%.3f", s->id, index,
                 (double) m->cand[0].score);
        a->at_ns = gd_now_real_ns();
    } else {
        d->audit_dropped++;
    }
    pthread_mutex_unlock(&d->audit_lock);
}

/* Retention (audit_retention_days): every 2 s at most 5000 records, the
 * oldest first, so that the store lock is held a few ms at a time; 2500 a
 * second is more than the records are written at. */
#define AUDIT_PRUNE_EVERY_NS 2000000000LL
#define AUDIT_PRUNE_ROWS 5000u
static void audit_retention(gd_daemon *d)
{
    int64_t now = gd_now_mono_ns();
    if (!d->cfg.audit_retention_days ||
        (d->audit_pruned_ns && now - d->audit_pruned_ns < AUDIT_PRUNE_EVERY_NS))
        return;
    d->audit_pruned_ns = now;
    int64_t before = gd_now_real_ns() - (int64_t) d->cfg.audit_retention_days * 86400000000000LL;
    uint32_t n = 0;
    char msg[256];
    pthread_mutex_lock(&d->store_lock);
    int rc = d->store ? gd_store_audit_prune(d->store, before, AUDIT_PRUNE_ROWS, &n, msg,
                                             sizeof msg)
                      : 0;
    pthread_mutex_unlock(&d->store_lock);
    if (rc) {
        gd_store_note(d, rc);
        gd_log_limited(&d->rl_worker, GD_LOG_ERR, "audit retention: %s", msg);
    } else if (n) {
        gd_store_note(d, 0); /* room made */
        gd_log(GD_LOG_DEBUG, "audit retention: %u records older than %ld days deleted", n,
               d->cfg.audit_retention_days);
    }
}

void gd_audit_flush(gd_daemon *d)
{
    audit_retention(d);
    pthread_mutex_lock(&d->audit_lock);
    gd_store_audit_rec *a = d->audit;
    size_t n = d->audit_n;
    unsigned long long dropped = d->audit_dropped;
    d->audit = NULL;
    d->audit_n = d->audit_cap = 0;
    d->audit_dropped = 0;
    pthread_mutex_unlock(&d->audit_lock);
    if (dropped)
        gd_log(GD_LOG_WARNING, "audit: %llu identify records dropped (queue full)", dropped);
    if (!n) {
        free(a);
        return;
    }
    char msg[256];
    int failed = 0;
    pthread_mutex_lock(&d->store_lock);
    if (d->store)
        failed = gd_store_audit_many(d->store, "identify", a, n, msg, sizeof msg);
    pthread_mutex_unlock(&d->store_lock);
    free(a);
    gd_store_note(d, failed);
    if (failed) {
        gd_log_limited(&d->rl_worker, failed == GAIT_ENOSPC ? GD_LOG_WARNING : GD_LOG_ERR,
                       "identify audit records not stored: %s", msg);
    }
}

/* the buffers of a copied answer are its own */
static void answer_bind(stride_answer *a)
{
    a->r.candidates._buffer = a->cand;
    a->r.deviations._buffer = a->dev;
}

/* The stride's kinetics: its own inverse dynamics with the forces the
 * stream measured (grf, or NULL) and the rest estimated, per kilogram,
 * with the stream's body (kinetics.c); NaN where the stride does not
 * tell, counted. */
static void stride_kinetics(gd_daemon *d, gd_worker *w, const gd_body_hints *h,
                            const gait_stride *st, const double *grf, gait_v1_StrideKinetics *k)
{
    gait_error err;
    gait_error_clear(&err);
    if (!d->cfg.kinetics) {
        /* switched off: unknown, not counted */
        gd_kinetics_nan(k);
        return;
    }
    if (gd_kinetics_fill(w->dyn, h, st, grf, k, &err)) {
        atomic_fetch_add_explicit(&d->counters.kinetics_unknown, 1, memory_order_relaxed);
        gd_log_limited(&d->rl_worker, GD_LOG_DEBUG, "a stride's kinetics unknown: %s", err.msg);
    }
}

/* prev: the stride's earlier answer (rescoring), whose refusal was
 * counted already */
static void refuse(gd_daemon *d, gait_v1_IdentifyResult *r, gait_v1_Reason why,
                   const stride_answer *prev)
{
    r->decision = gait_v1_DECISION_REJECTED;
    r->reason = why;
    if (!prev || prev->r.decision != gait_v1_DECISION_REJECTED || prev->r.reason != why)
        gd_counters_add(&d->counters, why, 1);
}

/* tag, when not NULL: the live enrollment collecting as the stride is
 * scored (taken with the rest of the stream's state, in one lock); grf:
 * the forces the stream measured at the stride's samples, or NULL; prev:
 * the stride's first answer when it is scored again (rescoring), whose
 * kinetics it keeps: they do not depend on the walk's dimensions, the
 * forces measured then are gone, and computing them again would count an
 * unknown stride twice */
static void score_stride(gd_daemon *d, gd_stream *s, const gait_stride *st, uint32_t index,
                         stride_answer *a, const stride_answer *prev, enroll_tag *tag,
                         const double *grf)
{
    gait_v1_IdentifyResult *r = &a->r;
    memset(r, 0, sizeof *r);
    a->raw = NULL;
    a->m.decision = gait_v1_DECISION_REJECTED;
    a->m.n = 0;
    gait_proto_set_string(r->stream_id, sizeof r->stream_id, s->id);
    r->stride_index = index;
    r->side = st->side == GAIT_SIDE_RIGHT ? gait_v1_SIDE_RIGHT : gait_v1_SIDE_LEFT;
    r->target_fmr = (float) d->cfg.target_fmr;
    r->threshold = NAN;
    r->gps_overall_deg = NAN;
    r->gdi = NAN;
    r->fit.rms_deg = NAN;
    r->fit.cost = NAN;
    /* the fitted parameters too: NaN until a refined revision says them */
    for (int l = 0; l < 3; l++)
        r->fit.mass_scale_log[l] = r->fit.mass_scale_log_sigma[l] = NAN;
    r->fit.track_effort_log10 = r->fit.track_effort_log10_sigma = NAN;
    for (int k = 0; k < 2; k++)
        r->fit.step_time_s[k] = r->fit.step_time_obs_s[k] = NAN;
    for (int q = 0; q < 4; q++)
        r->fit.segment_mass_kg[q] = NAN;
    r->fit.rms_pos_cm = NAN;
    r->baseline_gps_deg = NAN;
    float quality = gait_wire_stride_quality(st);
    r->stride_quality = quality;
    answer_bind(a);
    gd_worker *w = tls_worker; /* non-NULL: checked by stream_task */
    char msg[GAIT_ERROR_MSG_MAX + 64];
    /* what the StreamInfo says, taken once: the body (the kinetics) and
     * the subject it claims (the own-baseline deviations below) */
    gd_body_hints body;
    char claimed[64];
    pthread_mutex_lock(&s->lock);
    /* the stride's times on the sender's clock: the t0 of its run */
    int64_t t0 = st->start_time_s < s->resync_kin_s ? s->t0_prev_ns : s->t0_ns;
    r->stride_start_ns = gait_wire_ns_after(t0, st->start_time_s);
    r->stride_end_ns = gait_wire_ns_after(t0, st->end_time_s);
    body = s->body;
    snprintf(claimed, sizeof claimed, "%s", s->enroll.active ? "" : s->claimed_subject);
    if (tag && s->enroll.active) {
        tag->on = 1;
        tag->request_id = s->enroll.request_id;
        snprintf(tag->client_id, sizeof tag->client_id, "%s", s->enroll.client_id);
    }
    pthread_mutex_unlock(&s->lock);
    gd_fit_body(&body, &a->fit_body);
    if (prev)
        r->kinetics = prev->r.kinetics;
    else
        stride_kinetics(d, w, &body, st, grf, &r->kinetics);
    if (quality < d->cfg.min_stride_quality) {
        refuse(d, r, gait_v1_REASON_STRIDE_QUALITY, prev);
        return;
    }
    if (gd_engine_signature(st, s->height_m, w->raw, msg, sizeof msg)) {
        refuse(d, r, gait_v1_REASON_STRIDE_SHAPE, prev);
        gd_log_limited(&d->rl_worker, GD_LOG_WARNING, "stream %s stride %u: %s", s->id, index,
                       msg);
        return;
    }
    a->raw = w->raw;
    gd_match *m = &a->m;
    if (gd_engine_match(d->engine, w->ws, w->raw, (size_t) d->cfg.top_k, &s->fusion, m, msg,
                        sizeof msg)) {
        gd_log_limited(&d->rl_worker, GD_LOG_ERR, "stream %s stride %u: %s", s->id, index, msg);
        refuse(d, r, gait_v1_REASON_INTERNAL, prev);
    } else {
        r->decision = m->decision;
        r->threshold = m->threshold;
        for (size_t i = 0; i < m->n; i++) {
            memset(&a->cand[i], 0, sizeof a->cand[i]);
            gait_proto_set_string(a->cand[i].subject_id, sizeof a->cand[i].subject_id,
                                  m->cand[i].subject_id);
            a->cand[i].score = m->cand[i].score;
            a->cand[i].distance = m->cand[i].distance;
        }
        r->candidates._length = (uint32_t) m->n;
    }
    size_t nd = 0;
    if (gd_engine_deviation(d->engine, st, a->dev, gait_v1_DEVIATIONS_MAX, &nd,
                            &r->gps_overall_deg, &r->gdi, msg, sizeof msg) == 0) {
        /* against the walker's own enrolled strides too, after the
         * normative scores: the subject the stream claims (a clinic
         * session: who is walking is known), else the recognised one;
         * its baseline read from the store when this stream has not got
         * it for that subject's templates yet: store_lock waited 5 ms at
         * most (another stream's baseline read takes a fraction of
         * that; a retraining's load much longer: then the next stride
         * tries again) */
        const char *who = claimed[0] ? claimed
                          : r->decision == gait_v1_DECISION_MATCH && m->n ? m->cand[0].subject_id
                                                                          : NULL;
        size_t nb = 0;
        if (who) {
            int brc = gd_baseline_update(&s->base, d->engine, d->store, &d->store_lock, who,
                                         5000000, msg, sizeof msg);
            if (brc && brc != GAIT_ESTATE)
                gd_log_limited(&d->rl_worker, GD_LOG_WARNING, "stream %s: baseline of %s: %s",
                               s->id, who, msg);
            if (!brc)
                nb = gd_baseline_score(&s->base, st, r->side == gait_v1_SIDE_RIGHT, a->dev, nd,
                                       a->dev + nd, gait_v1_DEVIATIONS_MAX - nd,
                                       &r->baseline_gps_deg);
            if (nb)
                gait_proto_set_string(r->baseline_subject, sizeof r->baseline_subject, who);
        }
        r->deviations._length = (uint32_t) (nd + nb);
    }
}

static void write_result(gd_daemon *d, gd_stream *s, gait_v1_IdentifyResult *r)
{
    int64_t w0 = gd_now_mono_ns();
    dds_return_t wr = gait_proto_write(d->writer[GAIT_TOPIC_IDENTIFY_RESULT],
                                       &gait_v1_IdentifyResult_desc, r);
    if (wr == DDS_RETCODE_OK) {
        atomic_fetch_add(&d->counters.results, 1);
        dds_unregister_instance(d->writer[GAIT_TOPIC_IDENTIFY_RESULT], r);
        /* a reliable result reader that does not acknowledge fills the
         * writer's history: dds_write then blocks this worker (up to the
         * max blocking time), and every stream queued behind it waits */
        int64_t blocked = gd_now_mono_ns() - w0;
        if (blocked > 20000000LL)
            gd_log_limited(&d->rl_worker, GD_LOG_WARNING,
                           "stream %s: IdentifyResult write blocked %.0f ms (a result reader "
                           "is slow to acknowledge)", s->id, (double) blocked * 1e-6);
    } else {
        gd_log_limited(&d->rl_worker, GD_LOG_ERR, "stream %s: IdentifyResult not written: %s",
                       s->id, dds_strretcode(wr));
    }
}

static void enroll_stride(gd_daemon *d, gd_stream *s, const gait_stride *st, uint32_t index,
                          const stride_answer *a, const enroll_tag *tag);

/* Publication time and latency (from the arrival of the stride's last
 * frame); a revision 0 over the budget counts late. */
static void stamp(gd_daemon *d, gait_v1_IdentifyResult *r, int64_t arrival_ns)
{
    r->published_ns = gd_now_real_ns();
    int64_t lat = gd_now_mono_ns() - arrival_ns;
    r->latency_ms = (float) ((double) lat * 1e-6);
    if (!r->revision && lat > d->cfg.result_latency_ms * 1000000LL)
        atomic_fetch_add(&d->counters.late_results, 1);
}

/* A stride's answer goes out: revision 0 at once (final unless the model
 * fit follows), or, for a held stride, revision 1 (final: from here, or
 * from the refiner after the fit); it is audited, and a live enrollment
 * takes it. locked: under s->lock (a stream ended from the main thread):
 * no enrollment then (it is answered right after). */
static void finish_stride(gd_daemon *d, gd_stream *s, const gait_stride *st, uint32_t index,
                          int64_t arrival_ns, stride_answer *a, int revision, int rescored,
                          const enroll_tag *tag, int locked)
{
    gait_v1_IdentifyResult *r = &a->r;
    answer_bind(a);
    audit_identify(d, s, index, &a->m); /* a match only */
    /* A stride that was matched gets a (further) revision after the model
     * fit (refine.c); the others are final now. */
    int refine = d->refiner && a->raw && r->decision != gait_v1_DECISION_REJECTED &&
                 gd_refiner_reserve(d->refiner);
    r->revision = (uint16_t) revision;
    r->rescored = rescored != 0;
    r->refined = false;
    r->final = !refine;
    stamp(d, r, arrival_ns);
    /* a held stride's revision 1 with the fit to come is the refiner's */
    if (!(revision && refine))
        write_result(d, s, r);
    /* the model fit honours the body the StreamInfo declares (its
     * model and prosthesis, taken with the stream's state in score_stride) */
    if (refine)
        gd_refiner_submit(d->refiner, st, r, &a->fit_body);
    if (!locked)
        enroll_stride(d, s, st, index, a, tag);
}

/* The held strides answered again: with dims, the walk's body dimensions
 * (the fusion over the stream's strides starts again with them: they are
 * its first), else as they were (a new run, a new StreamInfo, gaitd
 * stopping). */
static void settle(gd_daemon *d, gd_stream *s, const gait_body_dims *dims, int locked)
{
    size_t n = s->n_held;
    s->n_held = 0;
    s->settled = 1;
    if (!n)
        return;
    if (dims)
        gd_engine_fusion_reset(&s->fusion);
    stride_answer a;
    for (size_t i = 0; i < n; i++) {
        gd_held *h = s->held[i];
        if (dims) {
            h->st.dims = *dims;
            /* the first answer's kinetics kept (score_stride, prev) */
            score_stride(d, s, &h->st, h->index, &a, &h->a, NULL, NULL);
            finish_stride(d, s, &h->st, h->index, h->arrival_ns, &a, 1, 1, &h->tag, locked);
            atomic_fetch_add(&d->rescored, 1);
        } else {
            if (h->a.raw)
                h->a.raw = h->raw;
            finish_stride(d, s, &h->st, h->index, h->arrival_ns, &h->a, 1, 0, &h->tag, locked);
        }
        held_give(d, h); /* the refiner copied what it needs */
    }
}

/* Settle the held strides when the walk's dimensions are known (end: the
 * stream ends; or its kinematics' buffer is full, so later frames no
 * longer add to them), when the list is full, or as they were at a new
 * run (a gap in time restarted the kinematics). */
static void maybe_settle(gd_daemon *d, gd_stream *s, int end)
{
    if (!s->n_held)
        return;
    if (!s->kin) {
        settle(d, s, NULL, 0);
        return;
    }
    size_t run = 0;
    gait_kin_stream_body_dims(s->kin, NULL, &run, NULL);
    if (gait_kin_stream_n_frames(s->kin) - run != s->held_base) {
        settle(d, s, NULL, 0); /* a new run: the old one's frames are gone */
        return;
    }
    if (!end && run < gait_kin_stream_window_frames(s->kin) &&
        s->n_held < (size_t) d->cfg.rescore_strides)
        return;
    gait_body_dims dims;
    gait_kin_stream_body_dims(s->kin, &dims, NULL, NULL);
    settle(d, s, dims.n_frames ? &dims : NULL, 0);
}

/* Whether the stride about to be answered is held: the stream's first
 * ones, while its buffer holds less than the walk; a slot of the pool. */
static gd_held *hold_slot(gd_daemon *d, gd_stream *s)
{
    if (!d->cfg.rescore_strides || !d->held_pool || s->settled || !s->kin)
        return NULL;
    maybe_settle(d, s, 0);
    if (s->settled)
        return NULL;
    size_t run = 0;
    gait_kin_stream_body_dims(s->kin, NULL, &run, NULL);
    if (run >= gait_kin_stream_window_frames(s->kin)) {
        /* the buffer is full before the first stride (a walker standing
         * first): the strides carry the dimensions they will keep */
        s->settled = 1;
        return NULL;
    }
    gd_held *h = NULL;
    pthread_mutex_lock(&d->held_lock);
    if (d->held_n_free)
        h = d->held_free[--d->held_n_free];
    pthread_mutex_unlock(&d->held_lock);
    if (!h) {
        /* every slot taken (many streams in their first seconds): this
         * stream's held strides rescored with the frames it has, the rest
         * of it answered at once, in order */
        atomic_fetch_add(&d->rescore_full, 1);
        maybe_settle(d, s, 1);
        s->settled = 1;
        return NULL;
    }
    s->held[s->n_held] = h;
    if (!s->n_held)
        s->held_base = gait_kin_stream_n_frames(s->kin) - run;
    return h;
}

static void handle_stride(gd_daemon *d, gd_stream *s, const gait_stride *st, int64_t arrival_ns)
{
    struct timespec c0;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
    gd_held *h = hold_slot(d, s);
    uint32_t index = s->stride_index++;
    if ((st->quality.flags & GAIT_STRIDE_UP_CONTRADICTED) && !s->up_warned) {
        /* the capture system's StreamInfo is wrong: said once per stream */
        s->up_warned = 1;
        gd_log(GD_LOG_WARNING,
               "stream %s: its StreamInfo.up_axis is contradicted by the walker (more than 60 deg "
               "from the feet-to-trunk direction): the lab axis nearest the body is used; correct "
               "the capture system's StreamInfo", s->id);
    }
    atomic_fetch_add(&s->strides, 1);
    atomic_fetch_add(&d->counters.strides, 1);

    stride_answer a;
    enroll_tag tag = { 0 };
    /* the forces the stream measured over the stride (worker's history) */
    const double *grf = NULL;
    if (s->fh.n && tls_worker && gd_force_hist_stride(&s->fh, st, tls_worker->grf))
        grf = tls_worker->grf;
    score_stride(d, s, st, index, &a, NULL, &tag, grf);
    if (h) {
        /* answered now with the frames so far, final later (settle) */
        a.r.final = false; /* revision 0, not rescored, not refined: score_stride's zeros */
        stamp(d, &a.r, arrival_ns);
        write_result(d, s, &a.r);
        h->st = *st;
        h->index = index;
        h->arrival_ns = arrival_ns;
        h->tag = tag;
        h->a = a;
        if (a.raw)
            memcpy(h->raw, a.raw, sizeof h->raw);
        s->n_held++;
    } else {
        finish_stride(d, s, st, index, arrival_ns, &a, 0, 0, &tag, 0);
    }
    struct timespec c1;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
    unsigned long long cpu = (unsigned long long) ((c1.tv_sec - c0.tv_sec) * 1000000000LL +
                                                   (c1.tv_nsec - c0.tv_nsec));
    atomic_fetch_add_explicit(&d->counters.stride_cpu_ns, cpu, memory_order_relaxed);
    atomic_fetch_add_explicit(&d->counters.stride_cpu_n, 1, memory_order_relaxed);
    unsigned long long mx = atomic_load_explicit(&d->counters.stride_cpu_max_ns, memory_order_relaxed);
    while (cpu > mx && !atomic_compare_exchange_weak(&d->counters.stride_cpu_max_ns, &mx, cpu))
        ;
}

/* A live enrollment on this stream takes the stride (the one that was
 * collecting when it came, for a held stride). */
static void enroll_stride(gd_daemon *d, gd_stream *s, const gait_stride *st, uint32_t index,
                          const stride_answer *a, const enroll_tag *tag)
{
    const double *raw = a->raw;
    float quality = a->r.stride_quality;
    pthread_mutex_lock(&s->lock);
    gd_live_enroll *e = &s->enroll;
    if (!e->active || !tag->on || e->request_id != tag->request_id ||
        strcmp(e->client_id, tag->client_id)) {
        pthread_mutex_unlock(&s->lock);
        return;
    }
    if (!raw) {
        e->n_rejected++;
        if (e->n_verdicts < gait_v1_STRIDES_MAX)
            e->verdicts[e->n_verdicts++] = (gait_v1_StrideVerdict) { index, a->r.reason, quality };
    } else if (e->collected < e->needed) {
        memcpy(e->raw + (size_t) e->collected * GAIT_SIG_DIM, raw, GAIT_SIG_DIM * sizeof *raw);
        e->quality[e->collected] = quality;
        e->side[e->collected] = st->side == GAIT_SIDE_RIGHT ? 1 : 0;
        e->collected++;
    }
    if (e->collected < e->needed) {
        /* progress: written without the stream lock (dds_write may block
         * up to the reliability's max blocking time) */
        gd_live_enroll progress = *e;
        progress.raw = NULL;
        progress.quality = NULL;
        progress.side = NULL;
        pthread_mutex_unlock(&s->lock);
        publish_enroll_reply(d, &progress, gait_v1_STATUS_IN_PROGRESS, "collecting strides", 0);
        return;
    }
    gd_live_enroll done = *e; /* take it out: the commit runs without the stream lock */
    memset(e, 0, sizeof *e);
    pthread_mutex_unlock(&s->lock);
    gait_v1_EnrollReply rep;
    gd_enroll_batch b = {
        .client_id = done.client_id,
        .request_id = done.request_id,
        .subject_id = done.subject_id,
        .display_name = done.display_name,
        .replace = done.replace,
        .baseline = done.baseline,
        .raw = done.raw,
        .quality = done.quality,
        .sides = done.side,
        .n = done.collected,
        .n_rejected = done.n_rejected,
        .source = s->id,
        .height_m = done.height_m,
        .body_mass_kg = done.body_mass_kg,
    };
    gd_enroll_commit(d, &b, &rep);
    rep.verdicts._buffer = done.verdicts;
    rep.verdicts._length = done.n_verdicts;
    rep.strides_collected = done.collected;
    rep.strides_needed = done.needed;
    gd_reply_write(d, GAIT_TOPIC_ENROLL_REPLY, &rep, done.client_id, done.request_id);
    live_enroll_clear(&done);
}

static void stream_task(void *arg);

/* Whether the frames queued on s make its next analysis run (under s->lock). */
static int analysis_due(const gd_stream *s)
{
    return s->due && s->count >= s->due;
}

static void stream_cancel(void *arg)
{
    gd_stream *s = ((void **) arg)[1];
    gd_daemon *d = ((void **) arg)[0];
    pthread_mutex_lock(&s->lock);
    gd_counters_add(&d->counters, gait_v1_REASON_SHUTDOWN, s->count);
    s->count = 0;
    s->scheduled = 0;
    pthread_mutex_unlock(&s->lock);
}

static void stream_task(void *arg)
{
    gd_daemon *d = ((void **) arg)[0];
    gd_stream *s = ((void **) arg)[1];
    gait_kin_frame batch[STREAM_BATCH];
    int64_t arrivals[STREAM_BATCH];
    double fbatch[STREAM_BATCH][GD_FRAME_FORCE_VALUES];
    int with_forces = 0;
    double rate = 0.0, up[3] = { 0.0, 0.0, 0.0 };
    gait_stride *out = tls_worker ? tls_worker->out : NULL;
    gait_kin_scratch *kws = tls_worker ? tls_worker->kin_ws : NULL;
    size_t n = 0;
    pthread_mutex_lock(&s->lock);
    s->running = 1;
    s->promoted = 0;
    if (s->reconfigure && s->state == GD_STREAM_ACTIVE && s->n_held && tls_worker) {
        /* a new StreamInfo: the strides held so far settled with the
         * kinematics that measured them */
        pthread_mutex_unlock(&s->lock);
        maybe_settle(d, s, 1);
        pthread_mutex_lock(&s->lock);
    }
    if (s->reconfigure && s->state == GD_STREAM_ACTIVE) {
        gait_kin_stream *k = NULL;
        gait_kin_stream_free(s->kin);
        s->kin = NULL;
        /* the stream's clock starts again: so do its forces */
        s->fh.n = s->fh.head = 0;
        gait_dyn_live_plates_init(&s->plates);
        if (make_kin(d, s, &k) == 0)
            s->kin = k;
        s->reconfigure = 0;
    }
    if (!out && s->count) {
        /* no stride buffer (out of memory): drop rather than spin */
        gd_counters_add(&d->counters, gait_v1_REASON_INTERNAL, s->count);
        atomic_fetch_add(&s->dropped, s->count);
        s->count = 0;
    }
    with_forces = s->fring != NULL;
    rate = s->rate_hz;
    up[s->up_axis] = (double) s->up_sign;
    while (out && n < STREAM_BATCH && s->count) {
        batch[n] = s->ring[s->head];
        arrivals[n] = s->arrival[s->head];
        if (with_forces)
            memcpy(fbatch[n], &s->fring[s->head * GD_FRAME_FORCE_VALUES], sizeof fbatch[n]);
        s->head = (s->head + 1) % s->cap;
        s->count--;
        n++;
    }
    pthread_mutex_unlock(&s->lock);
    if (n && !s->kin) {
        /* no kinematics (their creation failed at a new StreamInfo, said
         * then): the frames cannot be analysed; dropped and counted, not
         * taken as accepted and lost */
        gd_counters_add(&d->counters, gait_v1_REASON_INTERNAL, n);
        atomic_fetch_add(&s->dropped, n);
        gd_log_limited(&d->rl_worker, GD_LOG_ERR,
                       "stream %s: no kinematics: %zu frames dropped", s->id, n);
    }
    /* the frames' forces kept over the kinematics' longest stride and
     * more (the history is this worker's while it runs the stream; sized
     * once per stream, or when the rate rises) */
    if (n && with_forces && gd_force_hist_reserve(&s->fh, rate, 8.0)) {
        gd_log_limited(&d->rl_worker, GD_LOG_ERR,
                       "stream %s: no memory for its forces: its kinetics estimated", s->id);
        with_forces = 0;
    }

    if (n && s->kin) {
        gait_error err;
        gait_error_clear(&err);
        if (gait_kin_scratch_reserve(kws, gait_kin_stream_window_frames(s->kin), &err))
            gd_log_limited(&d->rl_worker, GD_LOG_ERR, "stream %s: kinematics: %s", s->id,
                           err.msg);
    }
    unsigned long contacts = s->plates.n_assigned, dropped = s->plates.n_dropped;
    for (size_t i = 0; i < n && s->kin; i++) {
        size_t n_out = 0;
        gait_error err;
        gait_error_clear(&err);
        if (with_forces) {
            /* the frame's plates given to the feet (in the frames' order,
             * here), a contact decided now given its undecided frames
             * before, as the offline rule gives it from its onset */
            static _Thread_local gait_dyn_live_backfill bf;
            double fv[GD_FOOT_VALUES];
            unsigned wire;
            gd_foot_values(fbatch[i], &batch[i], up, &s->plates, fv, &wire, &bf);
            gd_force_hist_backfill(&s->fh, &bf, up);
            gd_force_hist_push(&s->fh, batch[i].time_s, fv, wire);
        }
        int rc = gait_kin_stream_push_ws(s->kin, kws, &batch[i], out, STRIDES_PER_PUSH,
                                         &n_out, &err);
        if (rc) {
            gd_log_limited(&d->rl_worker, GD_LOG_WARNING, "stream %s: kinematics: %s", s->id,
                           err.msg);
            continue;
        }
        for (size_t k = 0; k < n_out; k++)
            handle_stride(d, s, &out[k], arrivals[i]);
    }
    if (s->plates.n_assigned != contacts)
        atomic_fetch_add_explicit(&d->counters.plate_contacts, s->plates.n_assigned - contacts,
                                  memory_order_relaxed);
    if (s->plates.n_dropped != dropped) {
        /* the sender's plates or axes disagree with the joints: said, counted */
        atomic_fetch_add_explicit(&d->counters.plate_contacts_dropped,
                                  s->plates.n_dropped - dropped, memory_order_relaxed);
        gd_log_limited(&d->rl_worker, GD_LOG_WARNING,
                       "stream %s: a plate's load with no foot within %.2f m of its centre of "
                       "pressure, not taken (plate positions, units or axes wrong?)",
                       s->id, s->plates.max_dist_m);
    }
    if (n && out)
        maybe_settle(d, s, 0);
    size_t due = gait_kin_stream_frames_to_analysis(s->kin);

    pthread_mutex_lock(&s->lock);
    s->due = due;
    s->running = 0;
    if (s->count && !atomic_load(&d->stopping)) {
        /* more frames: to the back of the queue (fairness between
         * streams), or to the urgent one when they run an analysis */
        int urgent = analysis_due(s);
        pthread_mutex_unlock(&s->lock);
        void *args[1] = { arg };
        size_t queued = 0;
        if (urgent)
            gd_pool_submit_urgent_many(d->pool, stream_task, stream_cancel, args, 1, &queued);
        else
            gd_pool_submit_many(d->pool, stream_task, stream_cancel, args, 1, &queued);
        if (queued == 1)
            return;
        pthread_mutex_lock(&s->lock);
        gd_counters_add(&d->counters, gait_v1_REASON_QUEUE_FULL, s->count);
        atomic_fetch_add(&s->dropped, s->count);
        s->count = 0;
    }
    if (s->state == GD_STREAM_CLOSING) {
        /* the strides the analysis margin held back, to the last one
         * (each flush gives at most STRIDES_PER_PUSH) */
        size_t n_out = 1;
        gait_error err;
        gait_error_clear(&err);
        if (s->kin && out && !atomic_load(&d->stopping) &&
            gait_kin_scratch_reserve(kws, gait_kin_stream_window_frames(s->kin), &err) == 0)
            for (int pass = 0; n_out && pass < 8; pass++) {
                if (gait_kin_stream_flush_ws(s->kin, kws, out, STRIDES_PER_PUSH, &n_out, &err))
                    break;
                pthread_mutex_unlock(&s->lock);
                for (size_t k = 0; k < n_out; k++)
                    handle_stride(d, s, &out[k], gd_now_mono_ns());
                pthread_mutex_lock(&s->lock);
            }
        if (err.code)
            gd_log_limited(&d->rl_worker, GD_LOG_WARNING, "stream %s: end of stream: %s", s->id,
                           err.msg);
        /* the walk is whole: its first strides answered again with its
         * body dimensions (as the batch analysis of its file has them) */
        if (s->n_held && out && !atomic_load(&d->stopping)) {
            pthread_mutex_unlock(&s->lock);
            maybe_settle(d, s, 1);
            pthread_mutex_lock(&s->lock);
        }
        stream_end(d, s);
    }
    s->scheduled = 0;
    pthread_mutex_unlock(&s->lock);
}

/* ------------------------------------------------------------ main side */

void gd_streams_on_frame(gd_daemon *d, const gait_v1_Frame *f, int64_t arrival_ns,
                         int64_t sent_ns)
{
    atomic_fetch_add(&d->counters.frames_received, 1);
    if (!memchr(f->stream_id, 0, sizeof f->stream_id) || !gait_proto_id_valid(f->stream_id)) {
        gd_counters_add(&d->counters, gait_v1_REASON_BAD_ID, 1);
        gd_log_limited(&d->rl_frame, GD_LOG_WARNING, "frame with an invalid stream id dropped");
        return;
    }
    gd_stream *s = find_stream(d, f->stream_id);
    if (!s) {
        gd_counters_add(&d->counters, gait_v1_REASON_UNKNOWN_STREAM, 1);
        gd_log_limited(&d->rl_frame, GD_LOG_WARNING,
                       "frame of stream %s without a valid StreamInfo dropped", f->stream_id);
        return;
    }
    uint64_t missing = 0;
    gait_v1_Reason r = gd_frame_check_run(&s->check, f, sent_ns, &missing);
    if (missing)
        gd_counters_add(&d->counters, gait_v1_REASON_SEQ_GAP, missing);
    if (r != gait_v1_REASON_NONE) {
        gd_counters_add(&d->counters, r, 1);
        atomic_fetch_add(&s->dropped, 1);
        gd_log_limited(&d->rl_frame, GD_LOG_WARNING, "stream %s: frame %llu dropped: %s",
                       s->id, (unsigned long long) f->seq, gait_proto_reason_name(r));
        return;
    }
    /* the stream's time 0: the main thread's to write (under the lock, as
     * the worker reads it), so read here without */
    int64_t t0 = s->t0_ns, t0_prev = s->t0_prev_ns;
    double resync_kin_s = s->resync_kin_s;
    int t0_moved = 0;
    if (!s->have_t0) {
        t0 = t0_prev = f->capture_time_ns;
        resync_kin_s = -INFINITY;
        t0_moved = 1;
        s->have_t0 = 1;
    } else if (s->check.resynced) {
        /* the sender started again: counted once, its frames taken from
         * here (gd_frame_check_run) */
        gd_counters_add(&d->counters, gait_v1_REASON_SEQ_REPEATED, 1);
        gd_log_limited(&d->rl_frame, GD_LOG_NOTICE,
                       "stream %s: seq stepped back to %llu, more than a burst: its sender "
                       "restarted; the sequence and time start again", s->id,
                       (unsigned long long) f->seq);
        if (f->capture_time_ns <= s->check.resync_prev_time_ns) {
            /* its clock went back too: the kinematics' time goes on
             * instead, GD_RESYNC_JUMP_S past the last frame's (a gap: they
             * start a new run), and the strides before keep their t0 */
            resync_kin_s = gait_wire_ns_span_s(t0, s->check.resync_prev_time_ns) +
                           GD_RESYNC_JUMP_S;
            t0_prev = t0;
            t0 = f->capture_time_ns - (int64_t) llround(resync_kin_s * 1e9);
            t0_moved = 1;
        }
    }
    gait_kin_frame kf;
    gd_frame_to_kin(f, s->check.unit_scale, t0, &kf);
    if (s->neck_from_pelvis)
        gd_frame_neck_as_pelvis_axis(&kf);
    pthread_mutex_lock(&s->lock);
    if (t0_moved) {
        s->t0_ns = t0;
        s->t0_prev_ns = t0_prev;
        s->resync_kin_s = resync_kin_s;
    }
    if (s->state != GD_STREAM_ACTIVE) {
        /* its StreamInfo was disposed: the frames still in flight */
        pthread_mutex_unlock(&s->lock);
        gd_counters_add(&d->counters, gait_v1_REASON_UNKNOWN_STREAM, 1);
        gd_log_limited(&d->rl_frame, GD_LOG_WARNING,
                       "frame of stream %s after its end dropped", f->stream_id);
        return;
    }
    if (s->count == s->cap && s->cap < (size_t) d->cfg.queue_depth) {
        /* grow the ring (unrolled so that the queued frames stay in order) */
        size_t nc = 2 * s->cap > (size_t) d->cfg.queue_depth ? (size_t) d->cfg.queue_depth
                                                              : 2 * s->cap;
        gait_kin_frame *nr = malloc(nc * sizeof *nr);
        int64_t *na = malloc(nc * sizeof *na);
        double *nf = s->fring ? fring_alloc(nc) : NULL;
        if (nr && na && (nf || !s->fring)) {
            for (size_t i = 0; i < s->count; i++) {
                size_t q = (s->head + i) % s->cap;
                nr[i] = s->ring[q];
                na[i] = s->arrival[q];
                if (nf)
                    memcpy(&nf[i * GD_FRAME_FORCE_VALUES], &s->fring[q * GD_FRAME_FORCE_VALUES],
                           GD_FRAME_FORCE_VALUES * sizeof *nf);
            }
            free(s->ring);
            free(s->arrival);
            free(s->fring);
            s->ring = nr;
            s->arrival = na;
            s->fring = nf;
            s->cap = nc;
            s->head = 0;
        } else {
            free(nr);
            free(na);
            free(nf);
        }
    }
    if (s->count == s->cap) {
        pthread_mutex_unlock(&s->lock);
        gd_counters_add(&d->counters, gait_v1_REASON_QUEUE_FULL, 1);
        atomic_fetch_add(&s->dropped, 1);
        gd_log_limited(&d->rl_frame, GD_LOG_WARNING, "stream %s: queue full, frame dropped", s->id);
        return;
    }
    size_t at = (s->head + s->count) % s->cap;
    s->ring[at] = kf;
    s->arrival[at] = arrival_ns;
    if (s->fring)
        gd_frame_forces_from_wire(f, s->check.unit_scale, &s->fring[at * GD_FRAME_FORCE_VALUES]);
    s->count++;
    int need = !s->scheduled || (!s->running && !s->promoted && analysis_due(s));
    pthread_mutex_unlock(&s->lock);
    atomic_fetch_add_explicit(&s->frames, 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&d->counters.frames_accepted, 1, memory_order_relaxed);
    /* the task is submitted once per batch of samples (gd_streams_flush),
     * not once per frame */
    if (need && !s->dirty) {
        s->dirty = 1;
        d->dirty[d->n_dirty++] = s;
    }
}

/* The streams ss[from..m) whose tasks did not fit in the pool queue (or
 * it is stopping): their frames stay queued on the stream and the next
 * batch schedules it again. */
static void unschedule(gd_stream *const *ss, size_t from, size_t m)
{
    for (size_t i = from; i < m; i++) {
        pthread_mutex_lock(&ss[i]->lock);
        ss[i]->scheduled = 0;
        pthread_mutex_unlock(&ss[i]->lock);
    }
}

void gd_streams_flush(gd_daemon *d)
{
    size_t m = 0, mu = 0, np = 0;
    for (size_t i = 0; i < d->n_dirty; i++) {
        gd_stream *s = d->dirty[i];
        s->dirty = 0;
        pthread_mutex_lock(&s->lock);
        int need = s->count && !s->scheduled && s->state != GD_STREAM_FREE;
        int urgent = analysis_due(s);
        /* a queued task whose frames now run an analysis: moved ahead
         * (below; its argument is kept at the end of urgent_args, the
         * urgent submissions fill it from the start) */
        int promote = !need && s->scheduled && !s->running && !s->promoted && urgent;
        if (need)
            s->scheduled = 1;
        if (promote)
            s->promoted = 1;
        pthread_mutex_unlock(&s->lock);
        if (need && urgent) {
            d->urgent[mu] = s;
            d->urgent_args[mu++] = s->task_arg;
        } else if (need) {
            d->dirty[m] = s;
            d->dirty_args[m++] = s->task_arg;
        } else if (promote) {
            d->urgent_args[d->n_slots - 1 - np++] = s->task_arg;
        }
    }
    d->n_dirty = 0;
    /* one queue operation for the whole batch (one lock, one wake per idle
     * worker) instead of one per stream */
    size_t queued = 0;
    if (mu) {
        gd_pool_submit_urgent_many(d->pool, stream_task, stream_cancel, d->urgent_args, mu,
                                   &queued);
        unschedule(d->urgent, queued, mu);
    }
    if (m) {
        gd_pool_submit_many(d->pool, stream_task, stream_cancel, d->dirty_args, m, &queued);
        unschedule(d->dirty, queued, m);
    }
    if (np)
        gd_pool_promote_many(d->pool, stream_task, d->urgent_args + d->n_slots - np, np);
}

/* A live enrollment refused: counted under r and logged (rate-limited),
 * as the request path refuses (requests.c), then answered. */
static void enroll_refuse(gd_daemon *d, gd_live_enroll *e, gait_v1_Reason r, gait_v1_Status st,
                          const char *why)
{
    gd_counters_add(&d->counters, r, 1);
    gd_log_limited(&d->rl_request, GD_LOG_NOTICE, "EnrollRequest %s/%llu refused: %s",
                   e->client_id, (unsigned long long) e->request_id, why);
    publish_enroll_reply(d, e, st, why, 0);
    live_enroll_clear(e);
}

void gd_streams_enroll(gd_daemon *d, const gait_v1_EnrollRequest *rq)
{
    gd_live_enroll e;
    memset(&e, 0, sizeof e);
    snprintf(e.client_id, sizeof e.client_id, "%s", rq->client_id);
    e.request_id = rq->request_id;
    snprintf(e.subject_id, sizeof e.subject_id, "%s", rq->subject_id);
    snprintf(e.display_name, sizeof e.display_name, "%s", rq->display_name);
    e.needed = rq->n_strides ? rq->n_strides : (uint32_t) d->cfg.enroll_strides;
    gd_stream *s = find_stream(d, rq->stream_id);
    if (s && !stream_active(s))
        s = NULL;
    if (s && !e.subject_id[0])
        snprintf(e.subject_id, sizeof e.subject_id, "%s", s->claimed_subject);
    if (s && !gait_proto_id_valid(e.subject_id)) {
        enroll_refuse(d, &e, gait_v1_REASON_BAD_ID, gait_v1_STATUS_INVALID,
                      "no subject id (request or StreamInfo.claimed_subject_id)");
        return;
    }
    if (e.needed > (uint32_t) d->cfg.max_request_strides) {
        enroll_refuse(d, &e, gait_v1_REASON_REQUEST_LIMIT, gait_v1_STATUS_LIMIT,
                      "n_strides above max_request_strides");
        return;
    }
    e.replace = rq->replace;
    e.baseline = rq->baseline;
    e.height_m = rq->height_m > 0 ? rq->height_m : (s ? s->height_m : 0);
    e.body_mass_kg = rq->body_mass_kg;
    int64_t timeout_ms = rq->timeout_ms ? (int64_t) rq->timeout_ms : d->cfg.enroll_timeout_ms;
    if (timeout_ms > 600000)
        timeout_ms = 600000;
    e.deadline_ns = gd_now_mono_ns() + timeout_ms * 1000000LL;
    e.raw = malloc((size_t) e.needed * GAIT_SIG_DIM * sizeof *e.raw);
    e.quality = malloc((size_t) e.needed * sizeof *e.quality);
    e.side = malloc(e.needed);
    if (!e.raw || !e.quality || !e.side) {
        enroll_refuse(d, &e, gait_v1_REASON_INTERNAL, gait_v1_STATUS_INTERNAL, "out of memory");
        return;
    }
    e.active = 1;
    if (!s) {
        /* the stream has not started yet: wait for it until the timeout */
        size_t slot = d->n_slots;
        for (size_t i = 0; i < d->n_slots; i++) {
            if (d->waiting[i].active && !strcmp(d->waiting_stream[i], rq->stream_id)) {
                slot = d->n_slots + 1;
                break;
            }
            if (!d->waiting[i].active && slot == d->n_slots)
                slot = i;
        }
        if (slot >= d->n_slots) {
            enroll_refuse(d, &e, gait_v1_REASON_REQUEST_LIMIT, gait_v1_STATUS_LIMIT,
                          slot == d->n_slots + 1 ? "an enrollment is already waiting for this stream"
                                                 : "too many enrollments waiting for streams");
            return;
        }
        d->waiting[slot] = e;
        snprintf(d->waiting_stream[slot], sizeof d->waiting_stream[slot], "%s", rq->stream_id);
        publish_enroll_reply(d, &d->waiting[slot], gait_v1_STATUS_IN_PROGRESS,
                             "waiting for the stream to start", 0);
        gd_log(GD_LOG_INFO, "enrollment of %s: waiting for stream %s (client %s, request %llu)",
               e.subject_id[0] ? e.subject_id : "(claimed subject)", rq->stream_id, e.client_id,
               (unsigned long long) e.request_id);
        return;
    }
    pthread_mutex_lock(&s->lock);
    if (s->enroll.active) {
        pthread_mutex_unlock(&s->lock);
        enroll_refuse(d, &e, gait_v1_REASON_REQUEST_LIMIT, gait_v1_STATUS_LIMIT,
                      "an enrollment is already collecting strides on this stream");
        return;
    }
    s->enroll = e;
    publish_enroll_reply(d, &s->enroll, gait_v1_STATUS_IN_PROGRESS, "collecting strides", 0);
    pthread_mutex_unlock(&s->lock);
    gd_log(GD_LOG_INFO, "enrollment of %s from stream %s: collecting %u strides (client %s, "
                        "request %llu)", e.subject_id, s->id, e.needed, e.client_id,
           (unsigned long long) e.request_id);
}

void gd_streams_tick(gd_daemon *d, int64_t now_ns)
{
    for (size_t i = 0; i < d->n_slots; i++)
        if (d->waiting[i].active && now_ns >= d->waiting[i].deadline_ns) {
            publish_enroll_reply(d, &d->waiting[i], gait_v1_STATUS_NOT_FOUND,
                                 "the stream did not start before the timeout", 0);
            gd_log(GD_LOG_NOTICE, "enrollment on stream %s: the stream never started",
                   d->waiting_stream[i]);
            live_enroll_clear(&d->waiting[i]);
        }
    for (size_t i = 0; i < d->n_slots; i++) {
        gd_stream *s = &d->streams[i];
        pthread_mutex_lock(&s->lock);
        if (s->enroll.active && now_ns >= s->enroll.deadline_ns) {
            publish_enroll_reply(d, &s->enroll, gait_v1_STATUS_TIMEOUT,
                                 "not enough good strides before the timeout", 0);
            gd_log(GD_LOG_NOTICE, "enrollment of %s on stream %s timed out (%u of %u strides)",
                   s->enroll.subject_id, s->id, s->enroll.collected, s->enroll.needed);
            live_enroll_clear(&s->enroll);
        }
        pthread_mutex_unlock(&s->lock);
    }
}

void gd_streams_shutdown(gd_daemon *d)
{
    for (size_t i = 0; i < d->n_slots; i++)
        if (d->waiting[i].active) {
            publish_enroll_reply(d, &d->waiting[i], gait_v1_STATUS_SHUTTING_DOWN,
                                 "gaitd is stopping", 0);
            live_enroll_clear(&d->waiting[i]);
        }
    for (size_t i = 0; i < d->n_slots; i++) {
        gd_stream *s = &d->streams[i];
        pthread_mutex_lock(&s->lock);
        if (s->count) {
            gd_counters_add(&d->counters, gait_v1_REASON_SHUTDOWN, s->count);
            s->count = 0;
        }
        if (s->enroll.active) {
            publish_enroll_reply(d, &s->enroll, gait_v1_STATUS_SHUTTING_DOWN,
                                 "gaitd is stopping", 0);
            live_enroll_clear(&s->enroll);
        }
        pthread_mutex_unlock(&s->lock);
    }
}

void gd_streams_settle_all(gd_daemon *d)
{
    for (size_t i = 0; d->streams && i < d->n_slots; i++) {
        gd_stream *s = &d->streams[i];
        pthread_mutex_lock(&s->lock);
        settle(d, s, NULL, 1);
        pthread_mutex_unlock(&s->lock);
    }
}

void gd_streams_status(gd_daemon *d, gait_v1_StreamStatus *out, size_t cap, size_t *n,
                       int64_t now_ns)
{
    *n = 0;
    for (size_t i = 0; i < d->n_slots; i++) {
        gd_stream *s = &d->streams[i];
        pthread_mutex_lock(&s->lock);
        if (s->state == GD_STREAM_ACTIVE && *n < cap) {
            gait_v1_StreamStatus *o = &out[(*n)++];
            memset(o, 0, sizeof *o);
            gait_proto_set_string(o->stream_id, sizeof o->stream_id, s->id);
            o->frames = atomic_load(&s->frames);
            o->dropped = atomic_load(&s->dropped);
            o->strides = (uint32_t) atomic_load(&s->strides);
            double dt = (double) (now_ns - s->last_status_ns) * 1e-9;
            if (dt > 0.05) {
                s->measured_rate = (float) ((double) (o->frames - s->frames_at_last_status) / dt);
                s->frames_at_last_status = o->frames;
                s->last_status_ns = now_ns;
            }
            o->frame_rate_hz = s->measured_rate;
        }
        pthread_mutex_unlock(&s->lock);
    }
}
