#include "pool.h"

#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/prctl.h>
#include <time.h>

#include "gait/error.h"
#include "log.h"

/* tasks a worker takes per lock acquisition (see worker) */
#define POOL_TAKE 8

typedef struct task {
    gd_task_fn run, cancel;
    void *arg;
} task;

struct gd_pool {
    pthread_mutex_t lock;
    pthread_cond_t work, idle;
    pthread_t *threads;
    size_t n_threads, started;
    task *q;
    size_t cap, head, count;
    /* the urgent queue: run before the other (work that a result waits for) */
    task *uq;
    size_t uhead, ucount;
    size_t sleeping; /* threads in pthread_cond_wait(work) */
    int stopping;
    size_t running; /* threads alive */
    char name[16];
    void (*init)(void *), (*fini)(void *);
    void *hook_arg;
};

/* The next task, the urgent queue's first (under the lock, one queued). */
static task pop(gd_pool *p)
{
    task t;
    if (p->ucount) {
        t = p->uq[p->uhead];
        p->uhead = (p->uhead + 1) % p->cap;
        p->ucount--;
    } else {
        t = p->q[p->head];
        p->head = (p->head + 1) % p->cap;
        p->count--;
    }
    return t;
}

static void *worker(void *arg)
{
    gd_pool *p = arg;
    if (p->name[0])
        prctl(PR_SET_NAME, p->name, 0, 0, 0);
    if (p->init)
        p->init(p->hook_arg);
    pthread_mutex_lock(&p->lock);
    for (;;) {
        while (!p->count && !p->ucount && !p->stopping) {
            p->sleeping++;
            pthread_cond_wait(&p->work, &p->lock);
            p->sleeping--;
        }
        if (p->stopping)
            break;
        /* Take a share of the queue at once, not one task per lock: with
         * hundreds of streams a batch of samples queues one short task per
         * stream, and one lock round trip (and its contention with the
         * submitting thread, a futex wait on this 2-core machine) per task
         * cost as much as the task. A share (count / threads, at most
         * POOL_TAKE) keeps the other workers busy too. */
        task t[POOL_TAKE];
        /* urgent work one task at a time: it is what results wait for,
         * and the other workers may take the next */
        size_t n = p->ucount ? 1 : p->count / p->n_threads;
        n = n < 1 ? 1 : n > POOL_TAKE ? POOL_TAKE : n;
        for (size_t i = 0; i < n; i++)
            t[i] = pop(p);
        pthread_mutex_unlock(&p->lock);
        for (size_t i = 0; i < n; i++)
            t[i].run(t[i].arg);
        pthread_mutex_lock(&p->lock);
    }
    pthread_mutex_unlock(&p->lock);
    if (p->fini)
        p->fini(p->hook_arg);
    pthread_mutex_lock(&p->lock);
    p->running--;
    pthread_cond_broadcast(&p->idle);
    pthread_mutex_unlock(&p->lock);
    return NULL;
}

int gd_pool_create(gd_pool **out, size_t threads, size_t capacity)
{
    return gd_pool_create_ex(out, threads, capacity, NULL, NULL, NULL, NULL);
}

int gd_pool_create_ex(gd_pool **out, size_t threads, size_t capacity, const char *name,
                      void (*init)(void *), void (*fini)(void *), void *arg)
{
    *out = NULL;
    if (!threads || !capacity)
        return GAIT_EINVAL;
    gd_pool *p = calloc(1, sizeof *p);
    if (!p)
        return GAIT_ENOMEM;
    p->threads = calloc(threads, sizeof *p->threads);
    p->q = calloc(capacity, sizeof *p->q);
    p->uq = calloc(capacity, sizeof *p->uq);
    if (!p->threads || !p->q || !p->uq) {
        free(p->threads);
        free(p->q);
        free(p->uq);
        free(p);
        return GAIT_ENOMEM;
    }
    p->cap = capacity;
    p->n_threads = threads;
    if (name)
        snprintf(p->name, sizeof p->name, "%s", name);
    p->init = init;
    p->fini = fini;
    p->hook_arg = arg;
    pthread_mutex_init(&p->lock, NULL);
    gd_cond_init(&p->work); /* timed waits on CLOCK_MONOTONIC deadlines */
    gd_cond_init(&p->idle);
    for (size_t i = 0; i < threads; i++) {
        pthread_mutex_lock(&p->lock);
        p->running++;
        pthread_mutex_unlock(&p->lock);
        if (pthread_create(&p->threads[i], NULL, worker, p) != 0) {
            pthread_mutex_lock(&p->lock);
            p->running--;
            pthread_mutex_unlock(&p->lock);
            gd_pool_stop(p, INT64_MAX);
            gd_pool_free(p);
            return GAIT_ENOMEM;
        }
        p->started++;
    }
    *out = p;
    return 0;
}

int gd_pool_submit(gd_pool *p, gd_task_fn run, gd_task_fn cancel, void *arg)
{
    size_t queued = 0;
    int rc = gd_pool_submit_many(p, run, cancel, &arg, 1, &queued);
    return rc ? rc : queued == 1 ? 0 : GAIT_ERANGE;
}

static int submit(gd_pool *p, int urgent, gd_task_fn run, gd_task_fn cancel, void *const *args,
                  size_t n, size_t *queued)
{
    *queued = 0;
    pthread_mutex_lock(&p->lock);
    if (p->stopping) {
        pthread_mutex_unlock(&p->lock);
        return GAIT_ESTATE;
    }
    task *q = urgent ? p->uq : p->q;
    size_t head = urgent ? p->uhead : p->head, *count = urgent ? &p->ucount : &p->count;
    size_t k = 0;
    for (; k < n && *count < p->cap; k++) {
        q[(head + *count) % p->cap] = (task) { run, cancel, args[k] };
        ++*count;
    }
    /* wake only as many sleeping workers as there are new tasks: each wake
     * is a futex system call */
    size_t wake = k < p->sleeping ? k : p->sleeping;
    if (wake >= p->n_threads)
        pthread_cond_broadcast(&p->work);
    else
        for (size_t i = 0; i < wake; i++)
            pthread_cond_signal(&p->work);
    pthread_mutex_unlock(&p->lock);
    *queued = k;
    return 0;
}

int gd_pool_submit_many(gd_pool *p, gd_task_fn run, gd_task_fn cancel, void *const *args,
                        size_t n, size_t *queued)
{
    return submit(p, 0, run, cancel, args, n, queued);
}

int gd_pool_submit_urgent_many(gd_pool *p, gd_task_fn run, gd_task_fn cancel,
                               void *const *args, size_t n, size_t *queued)
{
    return submit(p, 1, run, cancel, args, n, queued);
}

size_t gd_pool_promote_many(gd_pool *p, gd_task_fn run, void *const *args, size_t n)
{
    size_t moved = 0;
    pthread_mutex_lock(&p->lock);
    for (size_t k = 0; k < n && !p->stopping && p->ucount < p->cap; k++)
        for (size_t i = 0; i < p->count; i++) {
            size_t at = (p->head + i) % p->cap;
            if (p->q[at].run != run || p->q[at].arg != args[k])
                continue;
            p->uq[(p->uhead + p->ucount++) % p->cap] = p->q[at];
            /* close the gap: the tasks before it move up one place */
            for (size_t j = i; j > 0; j--)
                p->q[(p->head + j) % p->cap] = p->q[(p->head + j - 1) % p->cap];
            p->head = (p->head + 1) % p->cap;
            p->count--;
            moved++;
            break;
        }
    pthread_mutex_unlock(&p->lock);
    return moved;
}

size_t gd_pool_queued(gd_pool *p)
{
    pthread_mutex_lock(&p->lock);
    size_t n = p->count + p->ucount;
    pthread_mutex_unlock(&p->lock);
    return n;
}

size_t gd_pool_capacity(gd_pool *p)
{
    return p->cap;
}

int gd_pool_stop(gd_pool *p, int64_t deadline_ns)
{
    pthread_mutex_lock(&p->lock);
    p->stopping = 1;
    pthread_cond_broadcast(&p->work);
    /* cancel what is queued, outside the lock (cancel may submit nothing) */
    while (p->count || p->ucount) {
        task t = pop(p);
        pthread_mutex_unlock(&p->lock);
        if (t.cancel)
            t.cancel(t.arg);
        pthread_mutex_lock(&p->lock);
    }
    int rc = 0;
    while (p->running) {
        if (deadline_ns == INT64_MAX) {
            pthread_cond_wait(&p->idle, &p->lock);
            continue;
        }
        struct timespec now, ts;
        clock_gettime(CLOCK_MONOTONIC, &now);
        int64_t now_ns = (int64_t) now.tv_sec * 1000000000 + now.tv_nsec;
        if (now_ns >= deadline_ns) {
            rc = GAIT_ESTATE;
            break;
        }
        /* idle waits on CLOCK_MONOTONIC (gd_cond_init), as deadline_ns is */
        int64_t left = deadline_ns - now_ns;
        ts = gd_monotonic_in(left > 100000000 ? 100000000 : left);
        pthread_cond_timedwait(&p->idle, &p->lock, &ts);
    }
    pthread_mutex_unlock(&p->lock);
    if (rc == 0)
        for (size_t i = 0; i < p->started; i++)
            pthread_join(p->threads[i], NULL);
    else
        for (size_t i = 0; i < p->started; i++)
            pthread_detach(p->threads[i]);
    p->started = 0;
    return rc;
}

void gd_pool_free(gd_pool *p)
{
    if (!p)
        return;
    pthread_mutex_destroy(&p->lock);
    pthread_cond_destroy(&p->work);
    pthread_cond_destroy(&p->idle);
    free(p->threads);
    free(p->q);
    free(p->uq);
    free(p);
}
