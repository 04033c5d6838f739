/* gaitd requests: enrollment, identification and gallery queries. The main
 * thread checks what is cheap and queues the rest for a worker; every
 * request gets exactly one final reply. */
#include "daemon.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "gait/error.h"

/* ------------------------------------------------------------ replies */

static void key_sample(gait_proto_topic t, const gd_reply_key *k, void *buf)
{
    /* every reply type starts with client_id, request_id (the keys) */
    switch (t) {
    case GAIT_TOPIC_ENROLL_REPLY: {
        gait_v1_EnrollReply *r = buf;
        memset(r, 0, sizeof *r);
        snprintf(r->client_id, sizeof r->client_id, "%s", k->client_id);
        r->request_id = k->request_id;
        break;
    }
    case GAIT_TOPIC_IDENTIFY_REPLY: {
        gait_v1_IdentifyReply *r = buf;
        memset(r, 0, sizeof *r);
        snprintf(r->client_id, sizeof r->client_id, "%s", k->client_id);
        r->request_id = k->request_id;
        break;
    }
    default: {
        gait_v1_GalleryReply *r = buf;
        memset(r, 0, sizeof *r);
        snprintf(r->client_id, sizeof r->client_id, "%s", k->client_id);
        r->request_id = k->request_id;
        break;
    }
    }
}

void gd_reply_write(gd_daemon *d, gait_proto_topic t, const void *sample, const char *client_id,
                    uint64_t request_id)
{
    dds_return_t rc = gait_proto_write(d->writer[t], gait_proto_topic_desc(t), sample);
    if (rc != DDS_RETCODE_OK) {
        gd_log_limited(&d->rl_request, GD_LOG_ERR, "%s to %s/%llu not written: %s",
                       gait_proto_topic_name(t), client_id, (unsigned long long) request_id,
                       dds_strretcode(rc));
        return;
    }
    gd_reply_key old;
    int evict = 0;
    pthread_mutex_lock(&d->reply_lock);
    size_t cap = (size_t) d->cfg.reply_cache;
    if (d->reply_count == cap) {
        old = d->replies[d->reply_head];
        d->reply_head = (d->reply_head + 1) % cap;
        d->reply_count--;
        evict = 1;
    }
    gd_reply_key *k = &d->replies[(d->reply_head + d->reply_count) % cap];
    k->topic = (int) t;
    snprintf(k->client_id, sizeof k->client_id, "%s", client_id);
    k->request_id = request_id;
    d->reply_count++;
    pthread_mutex_unlock(&d->reply_lock);
    if (evict) {
        union {
            gait_v1_EnrollReply e;
            gait_v1_IdentifyReply i;
            gait_v1_GalleryReply g;
        } u;
        key_sample((gait_proto_topic) old.topic, &old, &u);
        dds_unregister_instance(d->writer[old.topic], &u);
    }
}

void gd_replies_fini(gd_daemon *d)
{
    free(d->replies);
    d->replies = NULL;
}

/* ------------------------------------------------------------ engine */

static int store_lock_fn(void *arg, int lock)
{
    gd_daemon *d = arg;
    if (lock)
        pthread_mutex_lock(&d->store_lock);
    else
        pthread_mutex_unlock(&d->store_lock);
    return 0;
}

int gd_engine_refresh(gd_daemon *d)
{
    char msg[GAIT_ERROR_MSG_MAX + 128];
    int64_t t0 = gd_now_mono_ns();
    int rc = gd_engine_rebuild(d->engine, d->store, store_lock_fn, d, msg, sizeof msg);
    uint32_t ns = 0, nt = 0;
    int trained = 0;
    gd_engine_size(d->engine, &ns, &nt, &trained);
    size_t bad = gd_engine_bad_templates(d->engine);
    if (bad)
        gd_log(GD_LOG_WARNING, "gallery: %zu stored templates of another signature version or layout "
                               "ignored (re-enroll those subjects)", bad);
    if (rc && atomic_load(&d->stopping))
        gd_log(GD_LOG_NOTICE, "identification model: %s after %.0f ms", msg,
               (double) (gd_now_mono_ns() - t0) * 1e-6);
    else if (rc)
        /* GAIT_ESTATE: a deletion during the training, retrained at once */
        gd_log(rc == GAIT_ESTATE ? GD_LOG_NOTICE : GD_LOG_ERR, "identification model: %s", msg);
    else if (msg[0])
        gd_log(GD_LOG_WARNING, "identification model: %s", msg);
    if (!rc)
        gd_log(GD_LOG_INFO, "gallery: %u subjects, %u templates, model %s (%.0f ms)", ns, nt,
               trained ? "trained" : "not trained (fewer than 2 subjects)",
               (double) (gd_now_mono_ns() - t0) * 1e-6);
    return rc;
}

/* ------------------------------------------------------------ trainer */

/* train_cv waits on CLOCK_MONOTONIC (gd_cond_init, gaitd.c) */
static void abs_deadline(struct timespec *ts, int64_t rel_ns)
{
    *ts = gd_monotonic_in(rel_ns);
}

static void *trainer(void *arg)
{
    gd_daemon *d = arg;
    prctl(PR_SET_NAME, "gd-train", 0, 0, 0);
    /* background work: below the workers that publish live results (a
     * thread's nice value is its own on Linux) */
    errno = 0;
    if (setpriority(PRIO_PROCESS, (id_t) syscall(SYS_gettid), 10) != 0 && errno)
        gd_log(GD_LOG_DEBUG, "trainer: nice 10: %s", strerror(errno));
    /* A retraining that failed (the store, memory) is tried again after
     * a pause, doubling from 1 s to 1 min while it keeps failing: the
     * space in use may still be trained on a deleted subject's templates
     * (they are out of the gallery, not out of the model's statistics),
     * and without a new request nobody would retrain. */
    int64_t retry_ns = 0, backoff_ns = 1000000000LL;
    pthread_mutex_lock(&d->train_lock);
    for (;;) {
        while (!d->train_stop && d->train_done >= d->train_wanted) {
            /* identify audit records queued by the workers, every 200 ms */
            pthread_mutex_unlock(&d->train_lock);
            gd_audit_flush(d);
            pthread_mutex_lock(&d->train_lock);
            if (d->train_stop || d->train_done < d->train_wanted)
                break;
            if (retry_ns && gd_now_mono_ns() >= retry_ns) {
                d->train_wanted++; /* model_pending says it */
                retry_ns = 0;
                break;
            }
            struct timespec ts;
            abs_deadline(&ts, 200000000);
            pthread_cond_timedwait(&d->train_cv, &d->train_lock, &ts);
        }
        if (d->train_stop)
            break;
        uint64_t w = d->train_wanted;
        d->train_busy = 1;
        pthread_mutex_unlock(&d->train_lock);
        int rc = gd_engine_refresh(d);
        /* A failure the gallery's data makes (too few templates, a
         * singular scatter, a bad argument) comes back the same until an
         * enrollment or deletion changes the gallery, which asks again: no
         * retry. Others (memory, the store's I/O, a deletion during the
         * training) are worth another try. */
        int transient = rc != GAIT_ENODATA && rc != GAIT_EINVAL && rc != GAIT_ESINGULAR;
        if (rc && transient && !atomic_load(&d->stopping)) {
            retry_ns = gd_now_mono_ns() + backoff_ns;
            gd_log(GD_LOG_NOTICE, "identification model: retraining again in %.0f s",
                   (double) backoff_ns * 1e-9);
            backoff_ns = backoff_ns < 30000000000LL ? 2 * backoff_ns : 60000000000LL;
        } else if (!rc || !transient) {
            retry_ns = 0;
            backoff_ns = 1000000000LL;
        }
        gd_audit_flush(d);
        pthread_mutex_lock(&d->train_lock);
        d->train_done = w;
        d->train_generation++;
        d->train_busy = 0;
        pthread_cond_broadcast(&d->train_cv);
    }
    d->train_busy = 0;
    pthread_cond_broadcast(&d->train_cv);
    pthread_mutex_unlock(&d->train_lock);
    return NULL;
}

int gd_trainer_start(gd_daemon *d)
{
    if (pthread_create(&d->train_thread, NULL, trainer, d))
        return GAIT_ENOMEM;
    d->train_started = 1;
    return 0;
}

uint64_t gd_trainer_request(gd_daemon *d)
{
    pthread_mutex_lock(&d->train_lock);
    uint64_t t = ++d->train_wanted;
    pthread_cond_broadcast(&d->train_cv);
    pthread_mutex_unlock(&d->train_lock);
    return t;
}

uint64_t gd_trainer_wanted(gd_daemon *d)
{
    pthread_mutex_lock(&d->train_lock);
    uint64_t t = d->train_wanted;
    pthread_mutex_unlock(&d->train_lock);
    return t;
}

int gd_trainer_wait(gd_daemon *d, uint64_t ticket, int64_t timeout_ns)
{
    struct timespec ts;
    abs_deadline(&ts, timeout_ns);
    int rc = 0;
    pthread_mutex_lock(&d->train_lock);
    while (d->train_done < ticket && !d->train_stop && d->train_started)
        if (pthread_cond_timedwait(&d->train_cv, &d->train_lock, &ts)) {
            rc = GAIT_ESTATE;
            break;
        }
    pthread_mutex_unlock(&d->train_lock);
    return rc;
}

int gd_trainer_stop(gd_daemon *d, int64_t deadline_ns)
{
    if (!d->train_started)
        return 0;
    pthread_mutex_lock(&d->train_lock);
    d->train_stop = 1;
    pthread_cond_broadcast(&d->train_cv);
    int rc = 0;
    while (d->train_busy) {
        int64_t left = deadline_ns - gd_now_mono_ns();
        if (left <= 0) {
            rc = GAIT_ESTATE;
            break;
        }
        struct timespec ts;
        abs_deadline(&ts, left < 100000000 ? left : 100000000);
        pthread_cond_timedwait(&d->train_cv, &d->train_lock, &ts);
    }
    pthread_mutex_unlock(&d->train_lock);
    if (rc == 0)
        pthread_join(d->train_thread, NULL);
    else
        pthread_detach(d->train_thread);
    d->train_started = 0;
    return rc;
}

/* ------------------------------------------------------------ enrollment */

void gd_enroll_commit(gd_daemon *d, const gd_enroll_batch *b, gait_v1_EnrollReply *rep)
{
    const char *subject_id = b->subject_id;
    uint32_t n = b->n;
    memset(rep, 0, sizeof *rep);
    gait_proto_set_string(rep->client_id, sizeof rep->client_id, b->client_id);
    rep->request_id = b->request_id;
    gait_proto_set_string(rep->subject_id, sizeof rep->subject_id, subject_id);
    rep->strides_collected = n;
    size_t tsz = gd_template_size();
    unsigned char *blobs = malloc((size_t) n * tsz + 1);
    gd_template_in *t = calloc(n ? n : 1, sizeof *t);
    if (!blobs || !t) {
        free(blobs);
        free(t);
        rep->status = gait_v1_STATUS_INTERNAL;
        snprintf(rep->reason, sizeof rep->reason, "out of memory");
        return;
    }
    for (uint32_t i = 0; i < n; i++) {
        gd_template_encode(b->raw + (size_t) i * GAIT_SIG_DIM, blobs + i * tsz);
        t[i] = (gd_template_in) { blobs + i * tsz, tsz, GAIT_SIG_VERSION, 1,
                                  b->quality ? b->quality[i] : 1.0, b->sides ? b->sides[i] : -1 };
    }
    gd_enroll_in in = {
        .subject_id = subject_id,
        .display_name = b->display_name,
        .height_m = b->height_m,
        .body_mass_kg = b->body_mass_kg,
        .source = b->source,
        .client_id = b->client_id,
        .request_id = b->request_id,
        .n_rejected = b->n_rejected,
        .replace = b->replace,
        .max_templates = (uint32_t) d->cfg.max_templates,
        .max_subjects = (uint32_t) d->cfg.max_subjects,
        .baseline = b->baseline,
    };
    char msg[512];
    uint32_t stored = 0;
    int64_t rowid = 0;
    char amsg[512];
    int arc = 0;
    pthread_mutex_lock(&d->store_lock);
    int rc = gd_store_enroll(d->store, &in, t, n, gd_now_real_ns(), &stored, msg, sizeof msg);
    if (!rc)
        gd_store_subject_rowid(d->store, subject_id, &rowid, msg, sizeof msg);
    /* into the in-memory gallery under the store lock, as a deletion
     * leaves it: a deletion committed after this enrollment cannot be
     * undone by it (the subject matched again, not in the store) */
    if (!rc && rowid)
        arc = gd_engine_add(d->engine, rowid, subject_id, b->raw, n, b->replace, amsg,
                            sizeof amsg);
    pthread_mutex_unlock(&d->store_lock);
    free(blobs);
    free(t);
    if (rc == GAIT_ERANGE) {
        /* max_subjects: the client's limit, not the store's state */
        gd_counters_add(&d->counters, gait_v1_REASON_REQUEST_LIMIT, 1);
        gd_log_limited(&d->rl_request, GD_LOG_WARNING, "enrollment of %s refused: %s", subject_id,
                       msg);
        rep->status = gait_v1_STATUS_LIMIT;
        snprintf(rep->reason, sizeof rep->reason,
                 "the gallery holds max_subjects (%ld) subjects: a new subject is refused; "
                 "nothing was stored", d->cfg.max_subjects);
        return;
    }
    gd_store_note(d, rc);
    if (rc == GAIT_ENOSPC) {
        gd_counters_add(&d->counters, gait_v1_REASON_REQUEST_LIMIT, 1);
        gd_log_limited(&d->rl_request, GD_LOG_WARNING, "enrollment of %s refused: %s", subject_id,
                       msg);
        rep->status = gait_v1_STATUS_LIMIT;
        snprintf(rep->reason, sizeof rep->reason,
                 "the gallery store is full (store_max_mb or the disk); nothing was stored");
        return;
    }
    if (rc) {
        gd_log(GD_LOG_ERR, "enrollment of %s: store: %s", subject_id, msg);
        rep->status = gait_v1_STATUS_INTERNAL;
        snprintf(rep->reason, sizeof rep->reason, "%s; nothing was stored",
                 rc == GAIT_ENOMEM ? "gaitd is out of memory" : "the gallery store failed");
        return;
    }
    atomic_fetch_add(&d->counters.enrollments, 1);
    gd_log(GD_LOG_INFO, "enrolled %s: %u templates added (%u refused)%s, %u stored (client %s, "
                        "request %llu)", subject_id, n, b->n_rejected,
           b->baseline ? " as its baseline" : "", stored, b->client_id,
           (unsigned long long) b->request_id);
    /* acknowledged after COMMIT; the matching space is retrained in the
     * background (identify requests wait for it, see identify_task) */
    if (arc)
        gd_log(GD_LOG_WARNING, "enrollment of %s: %s (the retraining will include it)",
               subject_id, amsg);
    gd_trainer_request(d);
    rep->status = gait_v1_STATUS_OK;
    rep->templates_stored = stored;
    snprintf(rep->reason, sizeof rep->reason, "committed");
}

typedef struct req_task {
    gd_daemon *d;
    gait_proto_topic topic;
    void *sample;
    /* identify: the retraining it waits for (0: not yet asked) and until
     * when; while it waits it is parked in d->deferred, not on a worker */
    uint64_t ticket;
    int64_t deadline_ns;
    struct req_task *next;
} req_task;

static void req_free(req_task *t)
{
    dds_sample_free(t->sample, gait_proto_topic_desc(t->topic), DDS_FREE_ALL);
    atomic_fetch_sub(&t->d->requests_queued, 1);
    free(t);
}

static void enroll_reply_simple(gd_daemon *d, const gait_v1_EnrollRequest *rq, gait_v1_Status st,
                                const char *reason)
{
    gait_v1_EnrollReply rep;
    memset(&rep, 0, sizeof rep);
    gait_proto_set_string(rep.client_id, sizeof rep.client_id, rq->client_id);
    rep.request_id = rq->request_id;
    rep.status = st;
    snprintf(rep.reason, sizeof rep.reason, "%s", reason);
    if (memchr(rq->subject_id, 0, sizeof rq->subject_id))
        gait_proto_set_string(rep.subject_id, sizeof rep.subject_id, rq->subject_id);
    gd_reply_write(d, GAIT_TOPIC_ENROLL_REPLY, &rep, rq->client_id, rq->request_id);
}

static void identify_reply_simple(gd_daemon *d, const gait_v1_IdentifyRequest *rq,
                                  gait_v1_Status st, const char *reason)
{
    gait_v1_IdentifyReply rep;
    memset(&rep, 0, sizeof rep);
    gait_proto_set_string(rep.client_id, sizeof rep.client_id, rq->client_id);
    rep.request_id = rq->request_id;
    rep.status = st;
    rep.decision = gait_v1_DECISION_REJECTED;
    rep.threshold = NAN;
    rep.target_fmr = (float) d->cfg.target_fmr;
    rep.gps_overall_deg = rep.gdi = rep.baseline_gps_deg = NAN;
    snprintf(rep.reason, sizeof rep.reason, "%s", reason);
    gd_reply_write(d, GAIT_TOPIC_IDENTIFY_REPLY, &rep, rq->client_id, rq->request_id);
}

/* A GalleryReply without content, to a GalleryQuery or a GalleryDelete */
static void gallery_reply_simple(gd_daemon *d, const char *client_id, uint64_t request_id,
                                 gait_v1_Status st, const char *reason)
{
    gait_v1_GalleryReply rep;
    memset(&rep, 0, sizeof rep);
    gait_proto_set_string(rep.client_id, sizeof rep.client_id, client_id);
    rep.request_id = request_id;
    rep.status = st;
    snprintf(rep.reason, sizeof rep.reason, "%s", reason);
    gd_reply_write(d, GAIT_TOPIC_GALLERY_REPLY, &rep, client_id, request_id);
}

static void req_cancel(void *arg)
{
    req_task *t = arg;
    switch (t->topic) {
    case GAIT_TOPIC_ENROLL_REQUEST:
        enroll_reply_simple(t->d, t->sample, gait_v1_STATUS_SHUTTING_DOWN, "gaitd is stopping");
        break;
    case GAIT_TOPIC_IDENTIFY_REQUEST:
        identify_reply_simple(t->d, t->sample, gait_v1_STATUS_SHUTTING_DOWN, "gaitd is stopping");
        break;
    case GAIT_TOPIC_GALLERY_DELETE: {
        const gait_v1_GalleryDelete *rq = t->sample;
        gallery_reply_simple(t->d, rq->client_id, rq->request_id, gait_v1_STATUS_SHUTTING_DOWN,
                             "gaitd is stopping");
        break;
    }
    default: {
        const gait_v1_GalleryQuery *rq = t->sample;
        gallery_reply_simple(t->d, rq->client_id, rq->request_id, gait_v1_STATUS_SHUTTING_DOWN,
                             "gaitd is stopping");
        break;
    }
    }
    gd_counters_add(&t->d->counters, gait_v1_REASON_SHUTDOWN, 1);
    req_free(t);
}

static void enroll_task(void *arg)
{
    req_task *t = arg;
    gd_daemon *d = t->d;
    gait_v1_EnrollRequest *rq = t->sample;
    uint32_t n = rq->strides._length;
    double *raw = malloc((size_t) (n ? n : 1) * GAIT_SIG_DIM * sizeof *raw);
    float *q = malloc((n ? n : 1) * sizeof *q);
    signed char *sd = malloc(n ? n : 1);
    gait_v1_StrideVerdict verdicts[gait_v1_STRIDES_MAX];
    uint32_t n_good = 0, n_bad = 0;
    char why[GAIT_ERROR_MSG_MAX + 64];
    if (!raw || !q || !sd) {
        enroll_reply_simple(d, rq, gait_v1_STATUS_INTERNAL, "out of memory");
        goto out;
    }
    for (uint32_t i = 0; i < n; i++) {
        const gait_v1_StrideRecord *s = &rq->strides._buffer[i];
        gait_v1_Reason r = gd_stride_check(s, d->cfg.min_stride_quality, why, sizeof why);
        if (r == gait_v1_REASON_NONE &&
            gd_signature_from_wire(s, rq->height_m, raw + (size_t) n_good * GAIT_SIG_DIM, why,
                                   sizeof why))
            r = gait_v1_REASON_STRIDE_SHAPE;
        verdicts[i] = (gait_v1_StrideVerdict) { i, r, s->quality };
        if (r == gait_v1_REASON_NONE) {
            sd[n_good] = s->side == gait_v1_SIDE_RIGHT ? 1 : s->side == gait_v1_SIDE_LEFT ? 0 : -1;
            q[n_good++] = s->quality;
        } else {
            n_bad++;
            gd_counters_add(&d->counters, r, 1);
            gd_log_limited(&d->rl_request, GD_LOG_NOTICE, "enroll %s/%llu: stride %u refused: %s",
                           rq->client_id, (unsigned long long) rq->request_id, i, why);
        }
    }
    gait_v1_EnrollReply rep;
    if (!n_good) {
        memset(&rep, 0, sizeof rep);
        gait_proto_set_string(rep.client_id, sizeof rep.client_id, rq->client_id);
        rep.request_id = rq->request_id;
        gait_proto_set_string(rep.subject_id, sizeof rep.subject_id, rq->subject_id);
        rep.status = gait_v1_STATUS_REFUSED_QUALITY;
        snprintf(rep.reason, sizeof rep.reason, "no stride of sufficient quality (%u refused)",
                 n_bad);
    } else {
        gd_enroll_batch b = {
            .client_id = rq->client_id,
            .request_id = rq->request_id,
            .subject_id = rq->subject_id,
            .display_name = rq->display_name,
            .replace = rq->replace,
            .baseline = rq->baseline,
            .raw = raw,
            .quality = q,
            .sides = sd,
            .n = n_good,
            .n_rejected = n_bad,
            .source = "request",
            .height_m = rq->height_m,
            .body_mass_kg = rq->body_mass_kg,
        };
        gd_enroll_commit(d, &b, &rep);
    }
    rep.strides_collected = n_good;
    rep.strides_needed = n;
    rep.verdicts._buffer = verdicts;
    rep.verdicts._length = n;
    gd_reply_write(d, GAIT_TOPIC_ENROLL_REPLY, &rep, rq->client_id, rq->request_id);
out:
    free(raw);
    free(q);
    free(sd);
    req_free(t);
}

static void fill_candidates(const gd_match *m, gait_v1_Candidate *c)
{
    for (size_t i = 0; i < m->n; i++) {
        memset(&c[i], 0, sizeof c[i]);
        gait_proto_set_string(c[i].subject_id, sizeof c[i].subject_id, m->cand[i].subject_id);
        c[i].score = m->cand[i].score;
        c[i].distance = m->cand[i].distance;
    }
}

/* The walk's deviation for an IdentifyReply: per joint and side the mean
 * over the strides that passed (per[i] not rejected) of their normative
 * scores and of their scores against who's own baseline (who NULL: none),
 * into out (DEVIATIONS_MAX entries) and rep's summary fields. The request
 * path may wait for the store longer than a live stride (100 ms): there is
 * no next stride to try again. */
static void walk_deviation(gd_daemon *d, const gait_v1_IdentifyRequest *rq,
                           const gait_v1_StrideMatch *per, const char *who,
                           gait_v1_IdentifyReply *rep, gait_v1_Deviation *out)
{
    enum { NCH = 8 };
    double g[2][2][NCH] = { { { 0 } } }, z[2][2][NCH] = { { { 0 } } }; /* [ref][side][channel] */
    int n[2][2][NCH] = { { { 0 } } };
    double ov[2] = { 0, 0 }, gdi = 0;
    int n_ov[2] = { 0, 0 }, n_gdi = 0;
    rep->gps_overall_deg = rep->gdi = rep->baseline_gps_deg = NAN;
    if (!gd_engine_normative(d->engine))
        return;
    gait_stride *st = malloc(sizeof *st);
    gd_baseline *b = who ? calloc(1, sizeof *b) : NULL;
    char msg[GAIT_ERROR_MSG_MAX + 64];
    if (!st || (who && !b)) {
        free(st);
        free(b);
        return;
    }
    if (b) {
        int brc = gd_baseline_update(b, d->engine, d->store, &d->store_lock, who, 100000000, msg,
                                     sizeof msg);
        if (brc) {
            gd_log_limited(&d->rl_request, GD_LOG_WARNING, "identify %s/%llu: baseline of %s: %s",
                           rq->client_id, (unsigned long long) rq->request_id, who, msg);
            free(b);
            b = NULL;
        }
    }
    for (uint32_t i = 0; i < rq->strides._length; i++) {
        if (per[i].decision == gait_v1_DECISION_REJECTED)
            continue;
        gait_wire_stride_from_record(&rq->strides._buffer[i], st);
        int side = st->side == GAIT_SIDE_RIGHT;
        gait_v1_Deviation dv[gait_v1_DEVIATIONS_MAX], bo[gait_v1_DEVIATIONS_MAX];
        size_t nd = 0, nb = 0;
        float o, x, bov = NAN;
        if (gd_engine_deviation(d->engine, st, dv, gait_v1_DEVIATIONS_MAX, &nd, &o, &x, msg,
                                sizeof msg))
            continue;
        if (b)
            nb = gd_baseline_score(b, st, side, dv, nd, bo, gait_v1_DEVIATIONS_MAX, &bov);
        for (int ref = 0; ref < 2; ref++) {
            const gait_v1_Deviation *src = ref ? bo : dv;
            for (size_t k = 0; k < (ref ? nb : nd); k++) {
                unsigned ch = (unsigned) src[k].channel;
                if (ch >= NCH || !isfinite(src[k].gps_deg))
                    continue;
                g[ref][side][ch] += src[k].gps_deg;
                if (isfinite(src[k].z))
                    z[ref][side][ch] += src[k].z;
                n[ref][side][ch]++;
            }
        }
        if (isfinite(o)) {
            ov[0] += o;
            n_ov[0]++;
        }
        if (isfinite(bov)) {
            ov[1] += bov;
            n_ov[1]++;
        }
        if (isfinite(x)) {
            gdi += x;
            n_gdi++;
        }
    }
    uint32_t m = 0;
    for (int ref = 0; ref < 2; ref++)
        for (int side = 0; side < 2; side++)
            for (int ch = 0; ch < NCH && m < gait_v1_DEVIATIONS_MAX; ch++)
                if (n[ref][side][ch])
                    out[m++] = (gait_v1_Deviation) {
                        (gait_v1_AngleChannel) ch, side ? gait_v1_SIDE_RIGHT : gait_v1_SIDE_LEFT,
                        (float) (g[ref][side][ch] / n[ref][side][ch]),
                        (float) (z[ref][side][ch] / n[ref][side][ch]),
                        ref ? gait_v1_REFERENCE_OWN_BASELINE : gait_v1_REFERENCE_NORMATIVE
                    };
    rep->deviations._buffer = out;
    rep->deviations._length = m;
    rep->gps_overall_deg = n_ov[0] ? (float) (ov[0] / n_ov[0]) : NAN;
    rep->gdi = n_gdi ? (float) (gdi / n_gdi) : NAN;
    if (n_ov[1]) {
        rep->baseline_gps_deg = (float) (ov[1] / n_ov[1]);
        gait_proto_set_string(rep->baseline_subject, sizeof rep->baseline_subject, who);
    }
    free(st);
    free(b);
}

static void identify_task(void *arg)
{
    req_task *t = arg;
    gd_daemon *d = t->d;
    gait_v1_IdentifyRequest *rq = t->sample;
    uint32_t n = rq->strides._length;
    size_t k = rq->top_k && rq->top_k < (uint32_t) d->cfg.top_k ? rq->top_k : (size_t) d->cfg.top_k;
    gait_v1_StrideMatch per[gait_v1_STRIDES_MAX];
    gait_v1_Candidate cand[gait_v1_TOPK_MAX];
    gd_fusion_state fs;
    memset(&fs, 0, sizeof fs);
    gd_match fused;
    memset(&fused, 0, sizeof fused);
    fused.decision = gait_v1_DECISION_REJECTED;
    fused.threshold = NAN;
    fused.target_fmr = (float) d->cfg.target_fmr;
    double *raw = malloc(GAIT_SIG_DIM * sizeof *raw);
    char why[GAIT_ERROR_MSG_MAX + 64];
    uint32_t n_good = 0;
    int failed = 0;
    if (!raw) {
        identify_reply_simple(d, rq, gait_v1_STATUS_INTERNAL, "out of memory");
        goto out;
    }
    /* match against every enrollment committed before this request: wait
     * (bounded) for the retraining they asked for, parked off the workers
     * (a worker blocked here would stall the live streams) */
    {
        int64_t now = gd_now_mono_ns();
        if (!t->ticket) {
            t->ticket = gd_trainer_wanted(d);
            t->deadline_ns = now + 20000000000LL;
        }
        pthread_mutex_lock(&d->train_lock);
        int wait = d->train_done < t->ticket && !d->train_stop && d->train_started &&
                   now < t->deadline_ns;
        int late = d->train_done < t->ticket;
        if (wait) {
            t->next = d->deferred;
            d->deferred = t;
        }
        pthread_mutex_unlock(&d->train_lock);
        if (wait) {
            free(raw);
            return; /* resubmitted by gd_requests_tick */
        }
        if (late)
            gd_log_limited(&d->rl_request, GD_LOG_WARNING,
                           "identify %s/%llu: the matching space is still being retrained; "
                           "using the previous one", rq->client_id,
                           (unsigned long long) rq->request_id);
    }
    for (uint32_t i = 0; i < n; i++) {
        const gait_v1_StrideRecord *s = &rq->strides._buffer[i];
        memset(&per[i], 0, sizeof per[i]);
        per[i].index = i;
        per[i].score = NAN;
        gait_v1_Reason r = gd_stride_check(s, d->cfg.min_stride_quality, why, sizeof why);
        if (r == gait_v1_REASON_NONE && gd_signature_from_wire(s, rq->height_m, raw, why, sizeof why))
            r = gait_v1_REASON_STRIDE_SHAPE;
        if (r != gait_v1_REASON_NONE) {
            per[i].decision = gait_v1_DECISION_REJECTED;
            per[i].reason = r;
            gd_counters_add(&d->counters, r, 1);
            gd_log_limited(&d->rl_request, GD_LOG_NOTICE, "identify %s/%llu: stride %u refused: %s",
                           rq->client_id, (unsigned long long) rq->request_id, i, why);
            continue;
        }
        gd_match m;
        if (gd_engine_match(d->engine, gd_worker_ws(), raw, k, NULL, &m, why, sizeof why) ||
            gd_engine_match(d->engine, gd_worker_ws(), raw, k, &fs, &fused, why, sizeof why)) {
            gd_log_limited(&d->rl_request, GD_LOG_ERR, "identify %s/%llu: %s", rq->client_id,
                           (unsigned long long) rq->request_id, why);
            failed = 1;
            break;
        }
        n_good++;
        per[i].decision = m.decision;
        if (m.n) {
            gait_proto_set_string(per[i].subject_id, sizeof per[i].subject_id, m.cand[0].subject_id);
            per[i].score = m.cand[0].score;
        }
    }
    gd_engine_fusion_free(&fs);
    if (failed) {
        identify_reply_simple(d, rq, gait_v1_STATUS_INTERNAL, "identification failed");
        goto out;
    }
    gait_v1_IdentifyReply rep;
    memset(&rep, 0, sizeof rep);
    gait_proto_set_string(rep.client_id, sizeof rep.client_id, rq->client_id);
    rep.request_id = rq->request_id;
    rep.target_fmr = (float) d->cfg.target_fmr;
    rep.strides._buffer = per;
    rep.strides._length = n;
    if (!n_good) {
        rep.status = gait_v1_STATUS_REFUSED_QUALITY;
        rep.decision = gait_v1_DECISION_REJECTED;
        rep.threshold = NAN;
        snprintf(rep.reason, sizeof rep.reason, "no stride of sufficient quality");
    } else {
        rep.status = gait_v1_STATUS_OK;
        rep.decision = fused.decision;
        rep.threshold = fused.threshold;
        fill_candidates(&fused, cand);
        rep.candidates._buffer = cand;
        rep.candidates._length = (uint32_t) fused.n;
        snprintf(rep.reason, sizeof rep.reason, "%s over %u strides",
                 gait_proto_decision_name(fused.decision), n_good);
    }
    gait_v1_Deviation walk_dev[gait_v1_DEVIATIONS_MAX];
    if (n_good)
        walk_deviation(d, rq, per, rq->claimed_subject_id[0] ? rq->claimed_subject_id
                                   : fused.decision == gait_v1_DECISION_MATCH && fused.n
                                       ? fused.cand[0].subject_id
                                       : NULL,
                       &rep, walk_dev);
    else
        rep.gps_overall_deg = rep.gdi = rep.baseline_gps_deg = NAN;
    {
        char detail[160], msg[256];
        snprintf(detail, sizeof detail, "decision=%s strides=%u score=%.3f",
                 gait_proto_decision_name(rep.decision), n_good,
                 fused.n ? (double) fused.cand[0].score : -1.0);
        pthread_mutex_lock(&d->store_lock);
        int rc = gd_store_audit(d->store, "identify", fused.n ? fused.cand[0].subject_id : "",
                                rq->client_id, rq->request_id, detail, gd_now_real_ns(), msg,
                                sizeof msg);
        pthread_mutex_unlock(&d->store_lock);
        gd_store_note(d, rc);
        if (rc)
            gd_log_limited(&d->rl_worker, rc == GAIT_ENOSPC ? GD_LOG_WARNING : GD_LOG_ERR,
                           "identify audit record not stored: %s", msg);
    }
    gd_reply_write(d, GAIT_TOPIC_IDENTIFY_REPLY, &rep, rq->client_id, rq->request_id);
out:
    free(raw);
    req_free(t);
}

typedef struct list_ctx {
    gait_v1_SubjectSummary *subjects;
    uint32_t n, cap;
    gait_v1_TemplateSummary *templates;
    uint32_t n_t, cap_t;
} list_ctx;

static void to_summary(const gd_subject_info *si, gait_v1_SubjectSummary *o)
{
    memset(o, 0, sizeof *o);
    snprintf(o->subject_id, sizeof o->subject_id, "%s", si->subject_id);
    snprintf(o->display_name, sizeof o->display_name, "%s", si->display_name);
    o->n_templates = si->n_templates;
    o->enrolled_ns = si->enrolled_ns;
    o->updated_ns = si->updated_ns;
    o->height_m = si->height_m;
    o->body_mass_kg = si->body_mass_kg;
}

static int list_cb(const gd_subject_info *si, void *arg)
{
    list_ctx *c = arg;
    if (c->n < c->cap)
        to_summary(si, &c->subjects[c->n++]);
    return 0;
}

static int tmpl_cb(const gd_template_info *ti, void *arg)
{
    list_ctx *c = arg;
    if (c->n_t < c->cap_t) {
        gait_v1_TemplateSummary *o = &c->templates[c->n_t++];
        memset(o, 0, sizeof *o);
        o->template_id = (uint64_t) ti->template_id;
        o->created_ns = ti->created_ns;
        o->n_strides = ti->n_strides;
        o->quality = (float) ti->quality;
        snprintf(o->source, sizeof o->source, "%s", ti->source);
        o->side = ti->side == 0   ? gait_v1_SIDE_LEFT
                  : ti->side == 1 ? gait_v1_SIDE_RIGHT
                                  : gait_v1_SIDE_NONE;
        o->baseline = ti->baseline != 0;
    }
    return 0;
}

/* A subject erased, its templates and the trained model with them (the
 * store's secure delete and checkpoint), an audit record with the reason
 * given; the model retrained; the reply (total: the subjects left). */
static void gallery_delete(gd_daemon *d, const char *client_id, uint64_t request_id,
                           const char *subject_id, const char *reason)
{
    gait_v1_GalleryReply rep;
    memset(&rep, 0, sizeof rep);
    gait_proto_set_string(rep.client_id, sizeof rep.client_id, client_id);
    rep.request_id = request_id;
    char msg[512];
    uint32_t nd = 0, n_subj = 0;
    int64_t rowid = 0;
    pthread_mutex_lock(&d->store_lock);
    int rc = gd_store_delete(d->store, subject_id, client_id, request_id, reason,
                             gd_now_real_ns(), &nd, &rowid, msg, sizeof msg);
    /* Gone from the store: gone from matching too, before the reply and
     * not at the end of the retraining (seconds on a large gallery, and it
     * may fail), under the store lock so that a retraining loading the
     * store sees both or neither, and an enrollment's gd_engine_add (made
     * under it too) cannot put the subject back after this */
    if (!rc)
        gd_engine_remove(d->engine, rowid);
    if (!rc)
        gd_store_note(d, 0); /* room made */
    /* committed, the checkpoint failed: said, the store is sound */
    char ckpt[512];
    snprintf(ckpt, sizeof ckpt, "%s", !rc ? msg : "");
    if (!rc || rc == GAIT_ENOTFOUND)
        gd_store_count(d->store, &n_subj, NULL, msg, sizeof msg);
    pthread_mutex_unlock(&d->store_lock);
    rep.total = n_subj;
    if (!rc) {
        gd_log(GD_LOG_INFO, "deleted subject %s: %u templates (client %s, request %llu%s%s)",
               subject_id, nd, client_id, (unsigned long long) request_id,
               reason && reason[0] ? ", reason: " : "", reason ? reason : "");
        if (ckpt[0])
            gd_log(GD_LOG_WARNING, "gallery delete of %s: %s", subject_id, ckpt);
        gd_trainer_request(d);
        rep.status = gait_v1_STATUS_OK;
        snprintf(rep.reason, sizeof rep.reason, "ok");
        rep.deleted_templates = nd;
    } else if (rc == GAIT_ENOTFOUND) {
        rep.status = gait_v1_STATUS_NOT_FOUND;
        snprintf(rep.reason, sizeof rep.reason, "no subject '%s'", subject_id);
    } else {
        gd_store_note(d, rc);
        gd_log(GD_LOG_ERR, "gallery delete: %s", msg);
        rep.status = gait_v1_STATUS_INTERNAL;
        snprintf(rep.reason, sizeof rep.reason, "the gallery store failed");
    }
    gd_reply_write(d, GAIT_TOPIC_GALLERY_REPLY, &rep, client_id, request_id);
}

static void delete_task(void *arg)
{
    req_task *t = arg;
    const gait_v1_GalleryDelete *rq = t->sample;
    gallery_delete(t->d, rq->client_id, rq->request_id, rq->subject_id, rq->reason);
    req_free(t);
}

static void gallery_task(void *arg)
{
    req_task *t = arg;
    gd_daemon *d = t->d;
    gait_v1_GalleryQuery *rq = t->sample;
    if (rq->op == gait_v1_GALLERY_DELETE) {
        gallery_delete(d, rq->client_id, rq->request_id, rq->subject_id, "");
        req_free(t);
        return;
    }
    gait_v1_GalleryReply rep;
    memset(&rep, 0, sizeof rep);
    gait_proto_set_string(rep.client_id, sizeof rep.client_id, rq->client_id);
    rep.request_id = rq->request_id;
    list_ctx c;
    memset(&c, 0, sizeof c);
    c.cap = gait_v1_PAGE_MAX;
    c.cap_t = gait_v1_TEMPLATES_MAX;
    c.subjects = calloc(c.cap, sizeof *c.subjects);
    c.templates = calloc(c.cap_t, sizeof *c.templates);
    char msg[512];
    int rc = (c.subjects && c.templates) ? 0 : GAIT_ENOMEM;
    uint32_t n_subj = 0;
    if (!rc) {
        pthread_mutex_lock(&d->store_lock);
        switch (rq->op) {
        case gait_v1_GALLERY_LIST: {
            uint32_t limit = rq->limit && rq->limit < gait_v1_PAGE_MAX ? rq->limit : gait_v1_PAGE_MAX;
            rc = gd_store_list(d->store, rq->offset, limit, list_cb, &c, msg, sizeof msg);
            break;
        }
        case gait_v1_GALLERY_SHOW: {
            gd_subject_info si;
            rc = gd_store_show(d->store, rq->subject_id, &si, tmpl_cb, &c, msg, sizeof msg);
            if (!rc)
                to_summary(&si, &c.subjects[c.n++]);
            break;
        }
        case gait_v1_GALLERY_DELETE: /* above */
            break;
        }
        if (!rc || rc == GAIT_ENOTFOUND)
            gd_store_count(d->store, &n_subj, NULL, msg, sizeof msg);
        pthread_mutex_unlock(&d->store_lock);
    }
    rep.total = n_subj;
    if (!rc) {
        rep.status = gait_v1_STATUS_OK;
        snprintf(rep.reason, sizeof rep.reason, "ok");
        rep.subjects._buffer = c.subjects;
        rep.subjects._length = c.n;
        rep.templates._buffer = c.templates;
        rep.templates._length = c.n_t;
    } else if (rc == GAIT_ENOTFOUND) {
        rep.status = gait_v1_STATUS_NOT_FOUND;
        snprintf(rep.reason, sizeof rep.reason, "no subject '%s'", rq->subject_id);
    } else {
        gd_store_note(d, rc);
        gd_log(GD_LOG_ERR, "gallery query: %s", msg);
        rep.status = gait_v1_STATUS_INTERNAL;
        snprintf(rep.reason, sizeof rep.reason, "the gallery store failed");
    }
    gd_reply_write(d, GAIT_TOPIC_GALLERY_REPLY, &rep, rq->client_id, rq->request_id);
    free(c.subjects);
    free(c.templates);
    req_free(t);
}

/* ------------------------------------------------------------ dispatch */

void gd_requests_tick(gd_daemon *d)
{
    int64_t now = gd_now_mono_ns();
    req_task *ready = NULL;
    pthread_mutex_lock(&d->train_lock);
    req_task **pp = (req_task **) &d->deferred;
    while (*pp) {
        req_task *t = *pp;
        if (d->train_done >= t->ticket || d->train_stop || now >= t->deadline_ns) {
            *pp = t->next;
            t->next = ready;
            ready = t;
        } else {
            pp = &t->next;
        }
    }
    pthread_mutex_unlock(&d->train_lock);
    while (ready) {
        req_task *t = ready;
        ready = t->next;
        t->next = NULL;
        if (gd_pool_submit(d->pool, identify_task, req_cancel, t))
            req_cancel(t);
    }
}

static int queue_request(gd_daemon *d, gait_proto_topic topic, void *sample, gd_task_fn run)
{
    if (atomic_load(&d->stopping))
        return gait_v1_STATUS_SHUTTING_DOWN;
    if (atomic_fetch_add(&d->requests_queued, 1) >= (unsigned) d->cfg.request_queue) {
        atomic_fetch_sub(&d->requests_queued, 1);
        return gait_v1_STATUS_LIMIT;
    }
    req_task *t = malloc(sizeof *t);
    if (!t) {
        atomic_fetch_sub(&d->requests_queued, 1);
        return gait_v1_STATUS_INTERNAL;
    }
    *t = (req_task) { d, topic, sample, 0, 0, NULL };
    int rc = gd_pool_submit(d->pool, run, req_cancel, t);
    if (rc) {
        free(t);
        atomic_fetch_sub(&d->requests_queued, 1);
        return rc == GAIT_ESTATE ? gait_v1_STATUS_SHUTTING_DOWN : gait_v1_STATUS_LIMIT;
    }
    return gait_v1_STATUS_OK;
}

static int client_ok(gd_daemon *d, const char *client_id, const char *what)
{
    if (memchr(client_id, 0, gait_v1_ID_LEN + 1) && gait_proto_id_valid(client_id))
        return 1;
    gd_counters_add(&d->counters, gait_v1_REASON_BAD_ID, 1);
    gd_log_limited(&d->rl_request, GD_LOG_WARNING, "%s with an invalid client id dropped", what);
    return 0;
}

static void refuse(gd_daemon *d, gait_v1_Reason r, const char *what, const char *client_id,
                   uint64_t request_id, const char *why)
{
    gd_counters_add(&d->counters, r, 1);
    gd_log_limited(&d->rl_request, GD_LOG_NOTICE, "%s %s/%llu refused: %s", what, client_id,
                   (unsigned long long) request_id, why);
}

/* Subject hints a client may send: 0 (unknown) or a plausible human. */
static int hints_ok(double height_m, double body_mass_kg)
{
    return isfinite(height_m) && isfinite(body_mass_kg) && height_m >= 0 && height_m <= 3 &&
           body_mass_kg >= 0 && body_mass_kg <= 500;
}

/* A request the pool did not take (queue full, or stopping): counted and
 * logged; the caller sends the reply of its own type. */
static void refuse_queued(gd_daemon *d, int q, const char *what, const char *client_id,
                          uint64_t request_id)
{
    refuse(d, q == gait_v1_STATUS_LIMIT ? gait_v1_REASON_REQUEST_LIMIT : gait_v1_REASON_SHUTDOWN,
           what, client_id, request_id, "request queue full or stopping");
}

void gd_requests_on_enroll(gd_daemon *d, gait_v1_EnrollRequest *rq)
{
    const dds_topic_descriptor_t *desc = &gait_v1_EnrollRequest_desc;
    atomic_fetch_add(&d->counters.requests, 1);
    if (!client_ok(d, rq->client_id, "EnrollRequest")) {
        dds_sample_free(rq, desc, DDS_FREE_ALL);
        return;
    }
    const char *bad = NULL;
    gait_v1_Status st = gait_v1_STATUS_INVALID;
    gait_v1_Reason reason = gait_v1_REASON_BAD_REQUEST;
    if (rq->source == gait_v1_ENROLL_FROM_STRIDES) {
        if (!gait_proto_id_valid(rq->subject_id)) {
            bad = "invalid subject id";
            reason = gait_v1_REASON_BAD_ID;
        } else if (!memchr(rq->display_name, 0, sizeof rq->display_name))
            bad = "display name too long";
        else if (rq->strides._length == 0)
            bad = "no strides in the request";
        else if (rq->strides._length > (uint32_t) d->cfg.max_request_strides) {
            bad = "more strides than max_request_strides";
            st = gait_v1_STATUS_LIMIT;
            reason = gait_v1_REASON_REQUEST_LIMIT;
        }
    } else if (rq->source == gait_v1_ENROLL_FROM_STREAM) {
        if (!gait_proto_id_valid(rq->stream_id)) {
            bad = "invalid stream id";
            reason = gait_v1_REASON_BAD_ID;
        } else if (rq->subject_id[0] && !gait_proto_id_valid(rq->subject_id)) {
            bad = "invalid subject id";
            reason = gait_v1_REASON_BAD_ID;
        } else if (rq->strides._length) {
            bad = "strides given with ENROLL_FROM_STREAM";
        }
    } else {
        bad = "unknown source";
    }
    if (!bad && !hints_ok(rq->height_m, rq->body_mass_kg)) {
        bad = "height or mass out of range";
        reason = gait_v1_REASON_OUT_OF_RANGE;
    }
    if (bad) {
        refuse(d, reason, "EnrollRequest", rq->client_id, rq->request_id, bad);
        enroll_reply_simple(d, rq, st, bad);
        dds_sample_free(rq, desc, DDS_FREE_ALL);
        return;
    }
    if (rq->source == gait_v1_ENROLL_FROM_STREAM) {
        if (atomic_load(&d->stopping)) {
            refuse(d, gait_v1_REASON_SHUTDOWN, "EnrollRequest", rq->client_id, rq->request_id,
                   "gaitd is stopping");
            enroll_reply_simple(d, rq, gait_v1_STATUS_SHUTTING_DOWN, "gaitd is stopping");
        } else {
            gd_streams_enroll(d, rq);
        }
        dds_sample_free(rq, desc, DDS_FREE_ALL);
        return;
    }
    int q = queue_request(d, GAIT_TOPIC_ENROLL_REQUEST, rq, enroll_task);
    if (q != gait_v1_STATUS_OK) {
        refuse_queued(d, q, "EnrollRequest", rq->client_id, rq->request_id);
        enroll_reply_simple(d, rq, (gait_v1_Status) q, "request queue full or gaitd stopping");
        dds_sample_free(rq, desc, DDS_FREE_ALL);
    }
}

void gd_requests_on_identify(gd_daemon *d, gait_v1_IdentifyRequest *rq)
{
    const dds_topic_descriptor_t *desc = &gait_v1_IdentifyRequest_desc;
    atomic_fetch_add(&d->counters.requests, 1);
    if (!client_ok(d, rq->client_id, "IdentifyRequest")) {
        dds_sample_free(rq, desc, DDS_FREE_ALL);
        return;
    }
    const char *bad = NULL;
    gait_v1_Status st = gait_v1_STATUS_INVALID;
    gait_v1_Reason reason = gait_v1_REASON_BAD_REQUEST;
    if (rq->strides._length == 0)
        bad = "no strides in the request";
    else if (rq->strides._length > (uint32_t) d->cfg.max_request_strides) {
        bad = "more strides than max_request_strides";
        st = gait_v1_STATUS_LIMIT;
        reason = gait_v1_REASON_REQUEST_LIMIT;
    } else if (!hints_ok(rq->height_m, rq->body_mass_kg)) {
        bad = "height or mass out of range";
        reason = gait_v1_REASON_OUT_OF_RANGE;
    } else if (!memchr(rq->claimed_subject_id, 0, sizeof rq->claimed_subject_id) ||
               (rq->claimed_subject_id[0] && !gait_proto_id_valid(rq->claimed_subject_id))) {
        bad = "invalid claimed_subject_id";
        reason = gait_v1_REASON_BAD_ID;
    }
    if (bad) {
        refuse(d, reason, "IdentifyRequest", rq->client_id, rq->request_id, bad);
        identify_reply_simple(d, rq, st, bad);
        dds_sample_free(rq, desc, DDS_FREE_ALL);
        return;
    }
    int q = queue_request(d, GAIT_TOPIC_IDENTIFY_REQUEST, rq, identify_task);
    if (q != gait_v1_STATUS_OK) {
        refuse_queued(d, q, "IdentifyRequest", rq->client_id, rq->request_id);
        identify_reply_simple(d, rq, (gait_v1_Status) q, "request queue full or gaitd stopping");
        dds_sample_free(rq, desc, DDS_FREE_ALL);
    }
}

/* A gallery request (GalleryQuery, GalleryDelete: rq of topic t) refused
 * with the reason bad (NULL: none), else queued for run; refused, or not
 * queued, it is answered and freed here. */
static void gallery_admit(gd_daemon *d, gait_proto_topic t, void *rq, const char *client_id,
                          uint64_t request_id, const char *bad, gd_task_fn run)
{
    const char *what = t == GAIT_TOPIC_GALLERY_DELETE ? "GalleryDelete" : "GalleryQuery";
    int q = gait_v1_STATUS_INVALID;
    if (bad)
        refuse(d, gait_v1_REASON_BAD_REQUEST, what, client_id, request_id, bad);
    else if ((q = queue_request(d, t, rq, run)) == gait_v1_STATUS_OK)
        return;
    else
        refuse_queued(d, q, what, client_id, request_id);
    gallery_reply_simple(d, client_id, request_id, (gait_v1_Status) q,
                         bad ? bad : "request queue full or gaitd stopping");
    dds_sample_free(rq, gait_proto_topic_desc(t), DDS_FREE_ALL);
}

void gd_requests_on_gallery(gd_daemon *d, gait_v1_GalleryQuery *rq)
{
    const dds_topic_descriptor_t *desc = &gait_v1_GalleryQuery_desc;
    atomic_fetch_add(&d->counters.requests, 1);
    if (!client_ok(d, rq->client_id, "GalleryQuery")) {
        dds_sample_free(rq, desc, DDS_FREE_ALL);
        return;
    }
    const char *bad = NULL;
    if ((unsigned) rq->op > gait_v1_GALLERY_DELETE)
        bad = "unknown operation";
    else if (rq->op != gait_v1_GALLERY_LIST && !gait_proto_id_valid(rq->subject_id))
        bad = "invalid subject id";
    else if (rq->op == gait_v1_GALLERY_DELETE && !d->cfg.gallery_query_delete)
        /* where permissions are per topic, erasing has its own */
        bad = "GALLERY_DELETE on GalleryQuery is off here (gallery_query_delete = false): "
              "deletions go through gait/v1/GalleryDelete";
    gallery_admit(d, GAIT_TOPIC_GALLERY_QUERY, rq, rq->client_id, rq->request_id, bad,
                  gallery_task);
}

void gd_requests_on_delete(gd_daemon *d, gait_v1_GalleryDelete *rq)
{
    atomic_fetch_add(&d->counters.requests, 1);
    if (!client_ok(d, rq->client_id, "GalleryDelete")) {
        dds_sample_free(rq, &gait_v1_GalleryDelete_desc, DDS_FREE_ALL);
        return;
    }
    const char *bad = !gait_proto_id_valid(rq->subject_id)     ? "invalid subject id"
                      : !memchr(rq->reason, 0, sizeof rq->reason) ? "reason not terminated"
                                                                  : NULL;
    gallery_admit(d, GAIT_TOPIC_GALLERY_DELETE, rq, rq->client_id, rq->request_id, bad,
                  delete_task);
}

void gd_store_note(gd_daemon *d, int rc)
{
    if (!rc)
        atomic_store(&d->health_store_full, 0);
    else if (rc == GAIT_ENOSPC)
        atomic_store(&d->health_store_full, 1);
    else if (rc != GAIT_ENOMEM) /* out of memory passes; the store is sound */
        atomic_store(&d->health_store_error, 1);
}
