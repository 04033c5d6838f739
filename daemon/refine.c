#include "refine.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <semaphore.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "daemon.h"

#ifndef SCHED_IDLE
#define SCHED_IDLE 5 /* Linux (<sched.h> names it under _GNU_SOURCE only) */
#endif
#include "gait/fit.h"
#include "log.h"

typedef struct job {
    gait_stride stride;
    gait_v1_IdentifyResult res;
    gait_v1_Candidate cand[gait_v1_TOPK_MAX];
    gait_v1_Deviation dev[gait_v1_DEVIATIONS_MAX];
    gait_fit_body body; /* the stream's: model, mass, prosthesis */
    int64_t rev0_mono_ns; /* monotonic, when its kinematic result was handed over: the wait
                             for the fit (shedding) and the latency are measured from it,
                             never on the wall clock, which may step */
} job;

/* Two threads. The refine thread (normal priority) owns the queue with the
 * workers and the main loop, decides when a fit may start or must be
 * abandoned, and publishes revision 1. The fit thread (SCHED_IDLE) only
 * computes: it takes no lock and calls no DDS, because a SCHED_IDLE thread
 * preempted inside a critical section may not run again for seconds while
 * other processes keep the CPUs busy, and every thread waiting for that
 * lock (the queue's, or Cyclone's writer lock in dds_write) would wait as
 * long. The two hand a job over through semaphores (sem_post never waits). */
struct gd_refiner {
    gd_daemon *d;
    pthread_t thread, fitter;
    int orphaned;        /* the fit thread outlived gd_refiner_stop */
    pthread_mutex_t lock; /* the queue: never held by the fit thread */
    pthread_cond_t cv;
    int stop;
    int done;            /* the refine thread has left its loop */
    job *slots;          /* cap + 1 jobs, allocated once */
    job **ring;          /* cap of them waiting, in order */
    size_t cap, head, count;
    size_t reserved;     /* slots promised by gd_refiner_reserve, not filled yet */
    job *current;        /* the one being fitted: swapped with a ring slot */
    /* the hand-over: go (a job in current, or quit), fitted (the fit's
     * answer in fit_rc, fit_res, fit_err); cancel is the fit's cancel poll */
    sem_t go, fitted;
    int sems;
    atomic_int cancel, quit, fitter_done;
    int fit_rc;
    gait_fit_result fit_res;
    gait_error fit_err;
    gait_fit *fit;
    atomic_ullong refined, dropped;
    /* CPU pressure at the last poll (refine thread only) */
    int poll_ok;
    unsigned long long poll_n;
    int64_t poll_t;
};

static void write_rev1(gd_refiner *r, gait_v1_IdentifyResult *res, int64_t rev0_mono_ns);

/* The fits are optional work: under load they are shed. SCHED_IDLE alone
 * does not make them free: measured at 512 streams, the fits made the
 * capture publisher wait 4x longer for a CPU (0.30 s against 0.07 s in
 * 4 s), and at 1500 streams gaitd's reader lost frames that it kept
 * without them. So a fit starts only while the kernel's CPU pressure (the
 * share of time some task waited for a CPU, /proc/pressure/cpu "some",
 * over a 100 ms probe before the fit) is at most refine_max_cpu_pressure;
 * else the refine thread probes again 200 ms later, its queue fills and new
 * strides go out final, unrefined
 * (gd_refiner_reserve). Without PSI (old kernels) the fits are not shed.
 * 1 when stopping. */
static int read_cpu_pressure_us(unsigned long long *total)
{
    FILE *f = fopen("/proc/pressure/cpu", "r");
    if (!f)
        return -1;
    char line[256];
    int rc = -1;
    if (fgets(line, sizeof line, f)) {
        const char *t = strstr(line, "total=");
        if (!strncmp(line, "some", 4) && t && sscanf(t + 6, "%llu", total) == 1)
            rc = 0;
    }
    fclose(f);
    return rc;
}

/* wait up to ms milliseconds (woken by stop): 1 when stopping */
static int nap(gd_refiner *r, long ms)
{
    struct timespec ts = gd_monotonic_in((int64_t) ms * 1000000);
    pthread_mutex_lock(&r->lock);
    if (!r->stop)
        pthread_cond_timedwait(&r->cv, &r->lock, &ts);
    int stop = r->stop;
    pthread_mutex_unlock(&r->lock);
    return stop;
}

static int stopping(gd_refiner *r)
{
    pthread_mutex_lock(&r->lock);
    int stop = r->stop;
    pthread_mutex_unlock(&r->lock);
    return stop;
}

/* Set the pressure mark (r->poll_*) to now: 0, or -1 without PSI. */
static int pressure_mark(gd_refiner *r)
{
    r->poll_ok = read_cpu_pressure_us(&r->poll_n) == 0;
    r->poll_t = gd_now_mono_ns();
    return r->poll_ok ? 0 : -1;
}

/* The CPU pressure since the mark, p = stall us / wall ns x 1e3, and the
 * mark moved to now: 0, or -1 (no mark, PSI unreadable). */
static int pressure_since_mark(gd_refiner *r, double *p)
{
    unsigned long long n0 = r->poll_n;
    int64_t t0 = r->poll_t;
    if (!r->poll_ok || pressure_mark(r) || r->poll_t <= t0)
        return -1;
    *p = (double) (r->poll_n - n0) * 1e3 / (double) (r->poll_t - t0);
    return 0;
}

static int wait_for_quiet(gd_refiner *r)
{
    double max_p = r->d->cfg.refine_max_cpu_pressure;
    for (;;) {
        if (max_p >= 1.0 || pressure_mark(r))
            return stopping(r);
        /* the pressure while the fit thread does not compete: over a
         * 100 ms probe before the fit; shorter probes caught the moments
         * when a loaded machine's threads all blocked at once, and every
         * fit so started ran its start-up (a few tens of ms of simulation)
         * before its first cancel poll. The mark then stays for
         * fit_loaded. */
        if (nap(r, 100))
            return 1;
        double p;
        if (pressure_since_mark(r, &p) || p <= max_p)
            return 0;
        if (nap(r, 200))
            return 1;
    }
}

/* Load arrived while a fit runs (a SCHED_IDLE thread still takes CPU time
 * from it, and gets none once the CPUs are busy): the pressure since the
 * last poll above refine_max_cpu_pressure. */
static int fit_loaded(gd_refiner *r)
{
    double p;
    if (r->d->cfg.refine_max_cpu_pressure >= 1.0 || !r->poll_ok ||
        gd_now_mono_ns() - r->poll_t < 20000000LL || pressure_since_mark(r, &p))
        return 0;
    return p > r->d->cfg.refine_max_cpu_pressure;
}

/* the fit's cancel poll (gait_fit_options.cancelled, every iteration):
 * set by the refine thread, read here without a lock */
static int fit_cancelled(void *arg)
{
    gd_refiner *r = arg;
    return atomic_load_explicit(&r->cancel, memory_order_relaxed);
}

static void publish(gd_refiner *r, job *j, const gait_fit_result *fr)
{
    gait_v1_IdentifyResult *res = &j->res;
    res->refined = fr != NULL;
    res->candidates._buffer = j->cand;
    res->deviations._buffer = j->dev;
    if (fr) {
        res->fit.model = (fr->flags & GAIT_FIT_FLAG_5_LINK) ? gait_v1_MODEL_5_LINK : gait_v1_MODEL_7_LINK;
        res->fit.converged = fr->status == GAIT_FIT_CONVERGED;
        res->fit.rms_deg = (float) fr->rms_angle_deg;
        res->fit.cost = (float) fr->cost;
        res->fit.iterations = (uint32_t) (fr->iterations > 0 ? fr->iterations : 0);
        for (int l = 0; l < 3; l++) {
            int p = GAIT_FIT_P_THIGH_MASS + l;
            res->fit.mass_scale_log[l] = fr->fitted[p] ? (float) fr->theta[p] : NAN;
            res->fit.mass_scale_log_sigma[l] = fr->fitted[p] ? (float) fr->sigma[p] : NAN;
        }
        res->fit.track_effort_log10 = (float) fr->theta[GAIT_FIT_P_TRACK_EFFORT];
        res->fit.track_effort_log10_sigma = (float) fr->sigma[GAIT_FIT_P_TRACK_EFFORT];
        for (int k = 0; k < 2; k++) {
            res->fit.step_time_s[k] = (float) fr->step_time_s[k];
            res->fit.step_time_obs_s[k] = (float) fr->step_time_obs_s[k];
        }
        for (int q = 0; q < 4; q++)
            res->fit.segment_mass_kg[q] = (float) fr->seg_mass_kg[q];
        res->fit.rms_pos_cm = (float) fr->rms_pos_cm;
        res->fit.fine_control = (fr->flags & GAIT_FIT_FLAG_FINE_CONTROL) != 0;
        res->fit.at_bound = 0;
        for (int p = 0; p <= GAIT_FIT_P_STEP_TIME_B; p++)
            if (fr->at_bound[p])
                res->fit.at_bound |= (uint16_t) (1u << p);
    }
    write_rev1(r, res, j->rev0_mono_ns);
}

static void write_rev1(gd_refiner *r, gait_v1_IdentifyResult *res, int64_t rev0_mono_ns)
{
    res->revision = 1;
    res->final = true;
    /* latency_ms: still from the arrival of the stride's last frame, now to
     * this publication (revision 0's plus the time since it, monotonic) */
    int64_t since = gd_now_mono_ns() - rev0_mono_ns;
    if (since > 0)
        res->latency_ms += (float) ((double) since * 1e-6);
    res->published_ns = gd_now_real_ns();
    dds_return_t wr = gait_proto_write(r->d->writer[GAIT_TOPIC_IDENTIFY_RESULT],
                                       &gait_v1_IdentifyResult_desc, res);
    if (wr == DDS_RETCODE_OK) {
        atomic_fetch_add(&r->d->counters.results, 1);
        dds_unregister_instance(r->d->writer[GAIT_TOPIC_IDENTIFY_RESULT], res);
    } else {
        gd_log_limited(&r->d->rl_worker, GD_LOG_ERR, "refined IdentifyResult not written: %s",
                       dds_strretcode(wr));
    }
}

static void set_idle_priority(void)
{
    /* below everything: the kinematic results come first. nice 10 still
     * takes about a tenth of a CPU that a nice-0 worker wants (and far more
     * on a machine loaded by other processes); SCHED_IDLE runs the fits only
     * on CPU time nobody else wants (a thread's policy and nice value are
     * its own on Linux). */
    struct sched_param sp = { .sched_priority = 0 };
    if (pthread_setschedparam(pthread_self(), SCHED_IDLE, &sp) != 0) {
        errno = 0;
        if (setpriority(PRIO_PROCESS, (id_t) syscall(SYS_gettid), 19) != 0 && errno)
            gd_log(GD_LOG_DEBUG, "refiner: nice 19: %s", strerror(errno));
    }
}

static void sem_wait_intr(sem_t *s)
{
    while (sem_wait(s) != 0 && errno == EINTR)
        ;
}

/* The fit thread: one job at a time from the refine thread, answered
 * through fitted. Its own memory only (current's stride, the workspace,
 * fit_*) while it holds a job. */
static void *fit_thread(void *arg)
{
    gd_refiner *r = arg;
    prctl(PR_SET_NAME, "gd-fit", 0, 0, 0);
    set_idle_priority();
    for (;;) {
        sem_wait_intr(&r->go);
        if (atomic_load(&r->quit))
            break;
        const job *j = r->current;
        r->fit_rc = gait_fit_set_body(r->fit, &j->body, &r->fit_err);
        if (r->fit_rc == 0)
            r->fit_rc = gait_fit_update(r->fit, &j->stride, &r->fit_err);
        if (r->fit_rc == 0)
            r->fit_rc = gait_fit_solve(r->fit, &r->fit_res, &r->fit_err);
        sem_post(&r->fitted);
    }
    atomic_store(&r->fitter_done, 1);
    return NULL;
}

enum { FIT_ANSWERED, FIT_ABANDONED, FIT_STOPPING };

/* Wait for the fit of current. When load arrives (fit_loaded) or gaitd
 * stops, the stride goes out final, unrefined, at once, from here: the fit
 * thread is told to stop (cancel), but it may not get the CPU to notice
 * for as long as the load lasts. After an abandon the fit thread's answer
 * is still awaited (it reads current until then); when stopping it is
 * not (gd_refiner_stop waits for it). */
static int await_fit(gd_refiner *r)
{
    int abandoned = 0;
    for (;;) {
        if (gd_sem_wait_for(&r->fitted, 25000000) == 0)
            return abandoned ? FIT_ABANDONED : FIT_ANSWERED;
        if (errno != ETIMEDOUT && errno != EINTR)
            return FIT_STOPPING; /* not a semaphore: cannot happen */
        int stop = stopping(r);
        if (!abandoned && (stop || fit_loaded(r))) {
            atomic_store(&r->cancel, 1);
            atomic_fetch_add(&r->dropped, 1);
            publish(r, r->current, NULL);
            abandoned = 1;
        }
        if (stop)
            return FIT_STOPPING;
    }
}

static void *refine_thread(void *arg)
{
    gd_refiner *r = arg;
    prctl(PR_SET_NAME, "gd-refine", 0, 0, 0);
    /* said once: without PSI the load shedding is off, and a sandbox that
     * hides /proc's system files (systemd ProcSubset=pid) is one way to
     * lose it */
    unsigned long long psi;
    errno = 0;
    if (r->d->cfg.refine_max_cpu_pressure < 1.0 && read_cpu_pressure_us(&psi) != 0)
        gd_log(GD_LOG_WARNING, "refiner: /proc/pressure/cpu unreadable (%s): model fits are not "
                               "shed under load, refine_max_cpu_pressure has no effect",
               errno ? strerror(errno) : "no 'some' line");
    for (;;) {
        /* a stride waits; then the quiet CPU, probed just before its fit
         * (a probe made before the stride arrived says nothing of the load
         * it arrives in). Meanwhile the main loop sheds what waits too
         * long (gd_refiner_shed_late). */
        pthread_mutex_lock(&r->lock);
        while (!r->stop && r->count == 0)
            pthread_cond_wait(&r->cv, &r->lock);
        int stop = r->stop;
        pthread_mutex_unlock(&r->lock);
        if (stop || wait_for_quiet(r))
            break;
        pthread_mutex_lock(&r->lock);
        if (r->stop) {
            pthread_mutex_unlock(&r->lock);
            break;
        }
        if (r->count == 0) { /* shed while the probe ran */
            pthread_mutex_unlock(&r->lock);
            continue;
        }
        job *j = r->ring[r->head];
        r->ring[r->head] = r->current;
        r->current = j;
        r->head = (r->head + 1) % r->cap;
        r->count--;
        pthread_mutex_unlock(&r->lock);

        atomic_store(&r->cancel, 0);
        sem_post(&r->go);
        int how = await_fit(r);
        if (how == FIT_STOPPING)
            break;
        if (how == FIT_ABANDONED) {
            /* the load is not gone in a moment */
            if (nap(r, 200))
                break;
            continue;
        }
        const gait_fit_result *fr = &r->fit_res;
        if (r->fit_rc == 0 && fr->status == GAIT_FIT_CANCELLED) {
            /* cannot happen without an abandon; final, unrefined */
            atomic_fetch_add(&r->dropped, 1);
            publish(r, j, NULL);
        } else if (r->fit_rc == 0 && fr->status != GAIT_FIT_SIM_FAILED) {
            atomic_fetch_add(&r->refined, 1);
            if (fr->flags & GAIT_FIT_FLAG_FINE_CONTROL)
                gd_log(GD_LOG_DEBUG, "stream %s stride %u: fitted at the fine control rate (%.0f Hz): "
                       "it diverged at every planned step time at the usual one",
                       j->res.stream_id, j->res.stride_index, fr->control_hz);
            publish(r, j, fr);
        } else {
            /* the fit is data: a stride it cannot fit still gets its final
             * revision, unrefined, and the reason once in the log */
            gd_log_limited(&r->d->rl_worker, GD_LOG_INFO, "stream %s stride %u: no model fit: %s",
                           j->res.stream_id, j->res.stride_index,
                           r->fit_rc ? r->fit_err.msg : gait_fit_status_name(fr->status));
            publish(r, j, NULL);
        }
    }
    pthread_mutex_lock(&r->lock);
    r->done = 1;
    pthread_cond_broadcast(&r->cv);
    pthread_mutex_unlock(&r->lock);
    return NULL;
}

void gd_refiner_free(gd_refiner *r)
{
    if (!r || r->orphaned)
        return;
    gait_fit_cleanup(r->fit);
    if (r->sems) {
        sem_destroy(&r->go);
        sem_destroy(&r->fitted);
    }
    pthread_mutex_destroy(&r->lock);
    pthread_cond_destroy(&r->cv);
    free(r->slots);
    free(r->ring);
    free(r);
}

int gd_refiner_start(gd_daemon *d, gd_refiner **out)
{
    gd_refiner *r = calloc(1, sizeof *r);
    if (!r)
        return GAIT_ENOMEM;
    r->d = d;
    r->cap = (size_t) d->cfg.refine_queue;
    r->slots = calloc(r->cap + 1, sizeof *r->slots);
    r->ring = calloc(r->cap, sizeof *r->ring);
    pthread_mutex_init(&r->lock, NULL);
    gd_cond_init(&r->cv); /* timed waits on CLOCK_MONOTONIC deadlines */
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.stance_knee_held = d->cfg.refine_stance_knee_held;
    o.cancelled = fit_cancelled;
    o.cancel_arg = r;
    gait_error err;
    if (!r->slots || !r->ring || gait_fit_setup(&r->fit, &o, &err)) {
        gd_log(GD_LOG_ERR, "refiner: %s", r->slots && r->ring ? err.msg : "out of memory");
        gd_refiner_free(r);
        return GAIT_ENOMEM;
    }
    if (sem_init(&r->go, 0, 0) == 0) {
        if (sem_init(&r->fitted, 0, 0) == 0)
            r->sems = 1;
        else
            sem_destroy(&r->go);
    }
    for (size_t i = 0; i < r->cap; i++)
        r->ring[i] = &r->slots[i];
    r->current = &r->slots[r->cap];
    atomic_init(&r->cancel, 0);
    atomic_init(&r->quit, 0);
    atomic_init(&r->fitter_done, 0);
    atomic_init(&r->refined, 0);
    atomic_init(&r->dropped, 0);
    if (!r->sems || pthread_create(&r->fitter, NULL, fit_thread, r)) {
        gd_refiner_free(r);
        return GAIT_ENOMEM;
    }
    if (pthread_create(&r->thread, NULL, refine_thread, r)) {
        atomic_store(&r->quit, 1);
        sem_post(&r->go);
        pthread_join(r->fitter, NULL);
        gd_refiner_free(r);
        return GAIT_ENOMEM;
    }
    *out = r;
    return 0;
}

int gd_refiner_reserve(gd_refiner *r)
{
    pthread_mutex_lock(&r->lock);
    int ok = !r->stop && r->count + r->reserved < r->cap;
    if (ok)
        r->reserved++;
    pthread_mutex_unlock(&r->lock);
    if (!ok)
        atomic_fetch_add(&r->dropped, 1);
    return ok;
}

/* A stride that will not be refined: its final revision, unrefined. */
static void shed(gd_refiner *r, gait_v1_IdentifyResult *res, int64_t rev0_mono_ns)
{
    res->refined = false;
    atomic_fetch_add(&r->dropped, 1);
    write_rev1(r, res, rev0_mono_ns);
}

size_t gd_refiner_shed_late(gd_refiner *r)
{
    if (!r || r->d->cfg.refine_max_cpu_pressure >= 1.0) /* 1: never shed */
        return 0;
    const int64_t lim = (int64_t) r->d->cfg.refine_max_delay_ms * 1000000LL;
    gait_v1_Candidate cand[gait_v1_TOPK_MAX];
    gait_v1_Deviation dev[gait_v1_DEVIATIONS_MAX];
    size_t n = 0;
    while (n < 64) {
        pthread_mutex_lock(&r->lock);
        if (r->stop || r->count == 0 || gd_now_mono_ns() - r->ring[r->head]->rev0_mono_ns <= lim) {
            pthread_mutex_unlock(&r->lock);
            break;
        }
        /* the oldest waiting stride leaves the queue; its buffer stays in
         * the ring as a free slot */
        const job *j = r->ring[r->head];
        gait_v1_IdentifyResult res = j->res;
        int64_t rev0 = j->rev0_mono_ns;
        memcpy(cand, j->cand, sizeof cand);
        memcpy(dev, j->dev, sizeof dev);
        r->head = (r->head + 1) % r->cap;
        r->count--;
        pthread_mutex_unlock(&r->lock);
        res.candidates._buffer = cand;
        res.deviations._buffer = dev;
        shed(r, &res, rev0);
        n++;
    }
    return n;
}

void gd_refiner_submit(gd_refiner *r, const gait_stride *st, const gait_v1_IdentifyResult *rev0,
                       const gait_fit_body *body)
{
    /* right after revision 0's stamp (finish_stride) */
    int64_t now = gd_now_mono_ns();
    pthread_mutex_lock(&r->lock);
    /* the reservation is used now, whichever way the stride goes */
    r->reserved--;
    if (r->stop) {
        pthread_mutex_unlock(&r->lock);
        return;
    }
    if (r->count == r->cap) { /* not with a reservation: final, unrefined */
        pthread_mutex_unlock(&r->lock);
        gait_v1_IdentifyResult res = *rev0;
        shed(r, &res, now);
        return;
    }
    job *j = r->ring[(r->head + r->count) % r->cap];
    j->stride = *st;
    j->res = *rev0;
    j->rev0_mono_ns = now;
    size_t nc = rev0->candidates._length, nd = rev0->deviations._length;
    if (nc > gait_v1_TOPK_MAX)
        nc = gait_v1_TOPK_MAX;
    if (nd > gait_v1_DEVIATIONS_MAX)
        nd = gait_v1_DEVIATIONS_MAX;
    if (nc)
        memcpy(j->cand, rev0->candidates._buffer, nc * sizeof *j->cand);
    if (nd)
        memcpy(j->dev, rev0->deviations._buffer, nd * sizeof *j->dev);
    j->res.candidates._length = (uint32_t) nc;
    j->res.deviations._length = (uint32_t) nd;
    j->res.candidates._release = false;
    j->res.deviations._release = false;
    if (body)
        j->body = *body;
    else
        gait_fit_body_default(&j->body);
    r->count++;
    pthread_cond_signal(&r->cv);
    pthread_mutex_unlock(&r->lock);
}

int gd_refiner_stop(gd_refiner *r, int64_t deadline_ns)
{
    if (!r)
        return 0;
    pthread_mutex_lock(&r->lock);
    r->stop = 1;
    /* what waits is answered now: final, unrefined */
    while (r->count) {
        job *old = r->ring[r->head];
        r->head = (r->head + 1) % r->cap;
        r->count--;
        atomic_fetch_add(&r->dropped, 1);
        publish(r, old, NULL);
    }
    pthread_cond_broadcast(&r->cv);
    pthread_mutex_unlock(&r->lock);
    /* the fit in progress is cancelled; the fit thread leaves at its next
     * hand-over */
    atomic_store(&r->cancel, 1);
    atomic_store(&r->quit, 1);
    sem_post(&r->go);
    pthread_mutex_lock(&r->lock);
    while (!r->done && gd_now_mono_ns() < deadline_ns) {
        struct timespec ts = gd_monotonic_in(20000000);
        pthread_cond_timedwait(&r->cv, &r->lock, &ts);
    }
    int done = r->done;
    pthread_mutex_unlock(&r->lock);
    if (!done)
        return GAIT_ESTATE;
    /* A fit thread that gets the CPU sees the cancel within an iteration
     * (tens of ms); at SCHED_IDLE it may not get it for as long as the load
     * lasts, and the process cannot end before it (each thread runs its own
     * exit). Back to the normal policy, then, where RLIMIT_NICE allows
     * (the systemd unit's LimitNICE does), and the shutdown's deadline for
     * it; else 200 ms. */
    struct sched_param sp = { .sched_priority = 0 };
    int64_t fit_deadline = deadline_ns;
    if (!atomic_load(&r->fitter_done) && pthread_setschedparam(r->fitter, SCHED_OTHER, &sp) != 0 &&
        gd_now_mono_ns() + 200000000LL < deadline_ns)
        fit_deadline = gd_now_mono_ns() + 200000000LL;
    while (!atomic_load(&r->fitter_done) && gd_now_mono_ns() < fit_deadline) {
        struct timespec ts = { 0, 10000000 };
        nanosleep(&ts, NULL);
    }
    pthread_join(r->thread, NULL);
    if (!atomic_load(&r->fitter_done)) {
        /* the fit thread has had no CPU to see the cancel (other
         * processes keep the CPUs busy): it writes nothing that gaitd
         * still needs, so the shutdown goes on without it and r stays
         * allocated for it (gd_refiner_free) */
        gd_log(GD_LOG_INFO, "refiner: the model fit thread has had no CPU to see its cancel: "
                            "left to finish");
        pthread_detach(r->fitter);
        r->orphaned = 1;
        return 0;
    }
    pthread_join(r->fitter, NULL);
    return 0;
}

unsigned long long gd_refiner_refined(const gd_refiner *r)
{
    return r ? atomic_load(&((gd_refiner *) r)->refined) : 0;
}

unsigned long long gd_refiner_dropped(const gd_refiner *r)
{
    return r ? atomic_load(&((gd_refiner *) r)->dropped) : 0;
}
