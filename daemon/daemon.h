/* gaitd: the daemon context shared by the main (DDS waitset) thread and the
 * workers. The main thread takes every sample, validates frames and queues
 * them per stream, and dispatches requests; workers run the stream
 * analysis and the requests (pool.h); every DDS write goes through
 * gait_proto_write. */
#ifndef GAITD_DAEMON_H
#define GAITD_DAEMON_H

#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>

#include "dds/dds.h"
#include "gait_proto.h"

#include "gait/kin.h"

#include "baseline.h"
#include "config.h"
#include "engine.h"
#include "kinetics.h"
#include "log.h"
#include "pool.h"
#include "store.h"
#include "validate.h"

/* A live enrollment collecting strides on a stream. */
typedef struct gd_live_enroll {
    int active;
    char client_id[64];
    uint64_t request_id;
    char subject_id[64];
    char display_name[128];
    int replace, baseline;
    uint32_t needed;
    int64_t deadline_ns;   /* monotonic */
    double height_m, body_mass_kg;
    double *raw;           /* needed x GAIT_SIG_DIM */
    float *quality;
    signed char *side;     /* of each stride: 0 left, 1 right */
    uint32_t collected;
    uint32_t n_verdicts;
    gait_v1_StrideVerdict verdicts[gait_v1_STRIDES_MAX];
    uint32_t n_rejected;
} gd_live_enroll;

typedef enum gd_stream_state {
    GD_STREAM_FREE = 0,
    GD_STREAM_ACTIVE,
    GD_STREAM_CLOSING
} gd_stream_state;

#define GD_RESCORE_MAX 32 /* rescore_strides' bound */

typedef struct gd_stream {
    /* owned by the main thread (state under lock) */
    char id[64];
    gd_frame_check check;
    /* capture time of the kinematics' time 0 (the first frame's); after a
     * restarted sender whose clock went back (gd_frame_check.resynced),
     * moved so that the kinematics' time goes on, and the strides before
     * resync_kin_s (kinematics' time) keep t0_prev_ns. Written by the main
     * thread under lock, read by the worker under it (score_stride). */
    int64_t t0_ns, t0_prev_ns;
    double resync_kin_s;
    int have_t0;
    double rate_hz;
    int up_axis, up_sign;
    int neck_from_pelvis;        /* StreamInfo (deprecated): NECK is the pelvis axis */
    double height_m;
    gd_body_hints body;          /* StreamInfo: height, mass, prosthesis (the kinetics) */
    int has_forces;              /* StreamInfo.has_forces: frames' forces kept (fring) */
    double *fring;               /* [cap][GD_FRAME_FORCE_VALUES]: each queued frame's forces as the
                                    wire gave them, or NULL */
    gait_dyn_live_plates plates; /* the worker's: Frame.plates given to the feet */
    gd_force_hist fh;            /* the worker's: forces of the recent frames */
    char claimed_subject[64];
    /* shared, under lock */
    pthread_mutex_t lock;
    gd_stream_state state;
    int scheduled;               /* a task for this stream is queued or running */
    /* The urgent path (gd_streams_flush): frames that will make the
     * kinematics run their next analysis, which emits the strides, do not
     * wait behind every other stream's task; the task moves to the pool's
     * urgent queue. */
    int running;                 /* its task runs now */
    int promoted;                /* its queued task was moved to the urgent queue */
    size_t due;                  /* queued frames that run the next analysis (0 unknown) */
    int reconfigure;             /* worker recreates the kinematics (new StreamInfo) */
    gait_kin_frame *ring;
    int64_t *arrival;
    size_t cap, head, count;
    gd_live_enroll enroll;
    /* main thread only: the id hash chain and the deferred scheduling */
    struct gd_stream *hnext;
    int in_hash;
    int dirty;                   /* in d->dirty: frames queued since the last flush */
    int close_pending;           /* in d->closing: ended, closed once the wake's frames are in */
    void *task_arg[2];           /* { d, s }: the pool task of this stream */
    /* worker only */
    gait_kin_stream *kin;
    gait_kin_stream *spare_kin;  /* the last stream's, kept for the slot's next one */
    double spare_rate_hz;
    int spare_up_axis, spare_up_sign;
    uint32_t stride_index;
    int up_warned;               /* its StreamInfo's up axis said contradicted (once) */
    gd_fusion_state fusion;
    /* The strides answered early in the stream with the body dimensions of
     * its frames so far (revision 0, not final), scored again with the
     * walk's at its end or once the kinematics' buffer is full (settled);
     * at most rescore_strides, slots of the daemon's held pool. */
    struct gd_held *held[GD_RESCORE_MAX];
    size_t n_held;
    int settled;
    size_t held_base;            /* the kinematics' run start at the first held one */
    gd_baseline base;            /* the own baseline its strides compare with */
    char last_audited[64];
    /* statistics */
    atomic_ullong frames, dropped, strides;
    unsigned long long frames_at_last_status;
    int64_t last_status_ns;
    float measured_rate;
} gd_stream;

typedef struct gd_reply_key {
    int topic;
    char client_id[64];
    uint64_t request_id;
} gd_reply_key;

typedef struct gd_daemon {
    gd_config cfg;
    gd_counters counters;
    char version[32];
    int64_t started_real_ns;
    atomic_int stopping;
    atomic_int health_store_error;
    /* the store refused a write for want of room (GAIT_ENOSPC: its cap or
     * the disk); cleared by the next write that fits */
    atomic_int health_store_full;

    pthread_mutex_t store_lock;
    gd_store *store;
    gd_engine *engine;
    gd_pool *pool;
    struct gd_refiner *refiner;  /* model fits off the pool (refine.c), NULL when off */
    /* The strides held for rescoring (gd_stream.held): rescore_pool slots
     * allocated at start, so that no stride allocates and a thousand
     * streams in their first seconds hold no more than this; a free list
     * under held_lock (taken after a stream's lock, never before). */
    struct gd_held *held_pool;
    struct gd_held **held_free;
    size_t held_n_free;
    pthread_mutex_t held_lock;
    atomic_ullong rescored;      /* strides answered again with their walk's dimensions */
    atomic_ullong rescore_full;  /* strides of a stream's first seconds final at once: no slot */
    atomic_uint requests_queued;

    dds_entity_t pp, waitset, guard;
    int security;                           /* gait_v1_SecurityState, probed at start */
    dds_entity_t topic[GAIT_TOPIC_COUNT];
    dds_entity_t reader[GAIT_TOPIC_COUNT];  /* Frame, StreamInfo, request topics */
    dds_entity_t writer[GAIT_TOPIC_COUNT];  /* results, replies, status */

    gd_stream *streams;
    size_t n_slots;
    /* main thread: streams by id (chained hash of slots not free), the
     * streams with frames queued since the last gd_streams_flush */
    gd_stream **hash;
    size_t hash_mask;
    /* main thread: the Frame sample take_frames deserialises into (gaitd.c) */
    gait_v1_Frame *frame;
    gd_stream **dirty;
    void **dirty_args; /* their task arguments, one gd_pool_submit_many */
    gd_stream **urgent; /* gd_streams_flush: tasks for the urgent queue */
    void **urgent_args;
    /* streams whose end (a dispose, no writers) came with the StreamInfo
     * samples of this wake: closed after its Frame samples are taken */
    gd_stream **closing;
    size_t n_closing;
    size_t n_dirty;
    size_t free_hint;
    /* live enrollments waiting for their stream to appear (main thread) */
    gd_live_enroll *waiting;
    char (*waiting_stream)[64];

    pthread_mutex_t reply_lock;
    gd_reply_key *replies;
    size_t reply_head, reply_count;

    gd_ratelimit rl_frame, rl_stream, rl_request, rl_worker;

    /* the trainer thread: retrains the matching space after a gallery
     * change, coalescing changes that arrive while it trains */
    pthread_mutex_t train_lock;
    pthread_cond_t train_cv;
    uint64_t train_wanted, train_done;
    uint64_t train_generation;   /* retrains completed */
    void *deferred;              /* identify tasks waiting for a retrain (requests.c) */

    /* identify audit records, written to the store off the hot path (by
     * the trainer thread) */
    pthread_mutex_t audit_lock;
    struct gd_store_audit_rec *audit;
    size_t audit_n, audit_cap;
    unsigned long long audit_dropped;
    int64_t audit_pruned_ns; /* monotonic, last retention pass (trainer thread) */
    int train_stop, train_busy, train_started;
    pthread_t train_thread;
} gd_daemon;

/* streams.c */
int gd_streams_init(gd_daemon *d);
void gd_streams_fini(gd_daemon *d);
/* main thread: one StreamInfo sample (valid) or its disposal (valid == 0:
 * the stream ends at the next gd_streams_close_pending, so that the
 * frames in the reader already are taken first) */
void gd_streams_on_info(gd_daemon *d, const gait_v1_StreamInfo *si, int valid);
/* main thread: the ends taken since the last call, applied (after the
 * frames of the wake: the frames written before a stream's end are its
 * own, analysed); how many are pending */
void gd_streams_close_pending(gd_daemon *d);
size_t gd_streams_closes_pending(const gd_daemon *d);
/* main thread: one Frame (queued; its stream's task is submitted by
 * gd_streams_flush, once per batch of samples) */
/* arrival_ns: when the main thread took it (latency); sent_ns: its send
 * time on the same clock, not after arrival_ns (rate) */
void gd_streams_on_frame(gd_daemon *d, const gait_v1_Frame *f, int64_t arrival_ns,
                         int64_t sent_ns);
void gd_streams_flush(gd_daemon *d);
/* identify audit records queued by the workers, written by the trainer */
void gd_audit_flush(gd_daemon *d);
/* main thread: periodic (enrollment timeouts, rate measurement) */
void gd_streams_tick(gd_daemon *d, int64_t now_ns);
/* main thread: live enrollment request */
void gd_streams_enroll(gd_daemon *d, const gait_v1_EnrollRequest *rq);
/* shutdown: drop queued frames, answer pending enrollments */
void gd_streams_shutdown(gd_daemon *d);
/* After the workers have stopped: the strides still held for re-scoring
 * (streams that had not ended) published final as they were. */
void gd_streams_settle_all(gd_daemon *d);
size_t gd_streams_active(gd_daemon *d);
/* fill the stream part of DaemonStatus */
void gd_streams_status(gd_daemon *d, gait_v1_StreamStatus *out, size_t cap, size_t *n,
                       int64_t now_ns);

/* worker threads' scratch (pool hooks, arg = the daemon), and the
 * matching scratch of the calling worker (NULL outside the pool) */
void gd_worker_init(void *arg);
void gd_worker_fini(void *arg);
gd_engine_ws *gd_worker_ws(void);

/* requests.c */
void gd_requests_on_enroll(gd_daemon *d, gait_v1_EnrollRequest *rq);     /* takes ownership */
void gd_requests_on_identify(gd_daemon *d, gait_v1_IdentifyRequest *rq); /* takes ownership */
void gd_requests_on_gallery(gd_daemon *d, gait_v1_GalleryQuery *rq);     /* takes ownership */
void gd_requests_on_delete(gd_daemon *d, gait_v1_GalleryDelete *rq);     /* takes ownership */
/* main thread: resubmit the identify requests whose retraining is done,
 * timed out, or all of them when stopping */
void gd_requests_tick(gd_daemon *d);
/* An enrollment's strides, from a request or a stream: n raw signatures
 * with their quality and sides[i] (0 left, 1 right, -1 unknown; NULL: all
 * unknown). */
typedef struct gd_enroll_batch {
    const char *client_id;
    uint64_t request_id;
    const char *subject_id, *display_name;
    int replace, baseline;
    const double *raw;
    const float *quality;
    const signed char *sides;
    uint32_t n, n_rejected;
    const char *source; /* stream id or "request" */
    double height_m, body_mass_kg;
} gd_enroll_batch;
/* Commit an enrollment (worker); fills the reply. */
void gd_enroll_commit(gd_daemon *d, const gd_enroll_batch *b, gait_v1_EnrollReply *rep);
/* Write a reply (EnrollReply, IdentifyReply, GalleryReply) and remember its
 * instance; the oldest beyond reply_cache are unregistered. */
/* After a write to the store (under store_lock or not): 0 clears the
 * full state, GAIT_ENOSPC sets it, any other failure marks the store
 * faulty (DaemonStatus health). Logs nothing. */
void gd_store_note(gd_daemon *d, int rc);
void gd_reply_write(gd_daemon *d, gait_proto_topic t, const void *sample, const char *client_id,
                    uint64_t request_id);
void gd_replies_fini(gd_daemon *d);
/* Rebuild the engine from the store now (the trainer); logs a failure
 * once and returns it (the trainer then tries again later). */
int gd_engine_refresh(gd_daemon *d);
/* The trainer thread: start; ask for a retrain (returns its ticket); wait
 * until the retrain of a ticket is done (0, or GAIT_ESTATE on timeout);
 * stop (0, or GAIT_ESTATE when a training still runs at deadline_ns). */
int gd_trainer_start(gd_daemon *d);
uint64_t gd_trainer_request(gd_daemon *d);
int gd_trainer_wait(gd_daemon *d, uint64_t ticket, int64_t timeout_ns);
uint64_t gd_trainer_wanted(gd_daemon *d);
int gd_trainer_stop(gd_daemon *d, int64_t deadline_ns);

#endif
