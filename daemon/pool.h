/* gaitd worker pool: a fixed number of threads and one bounded FIFO of
 * tasks. A task has a run function and a cancel function (called instead
 * of run for tasks still queued at shutdown, e.g. to send a "shutting down"
 * reply). */
#ifndef GAITD_POOL_H
#define GAITD_POOL_H

#include <stddef.h>
#include <stdint.h>

typedef struct gd_pool gd_pool;
typedef void (*gd_task_fn)(void *arg);

int gd_pool_create(gd_pool **out, size_t threads, size_t capacity);
/* The same, with hooks run in each worker thread: init(arg) before its
 * first task (per-thread scratch is created there, once), fini(arg) when
 * it leaves. Threads are named `name` (at most 15 characters). */
int gd_pool_create_ex(gd_pool **out, size_t threads, size_t capacity, const char *name,
                      void (*init)(void *), void (*fini)(void *), void *arg);
/* Queue a task: 0, or GAIT_ERANGE when the queue is full, GAIT_ESTATE when
 * stopping (the task is then not queued: the caller handles arg). */
int gd_pool_submit(gd_pool *p, gd_task_fn run, gd_task_fn cancel, void *arg);
/* Queue args[0..n) with one lock acquisition (the tasks of one batch of
 * samples): *queued = how many fit, in order (the caller handles the rest);
 * GAIT_ESTATE when stopping (none queued). */
int gd_pool_submit_many(gd_pool *p, gd_task_fn run, gd_task_fn cancel, void *const *args,
                        size_t n, size_t *queued);
/* The same into the urgent queue: its tasks run before any of the other
 * queue, one per worker at a time (work that a result waits for). */
int gd_pool_submit_urgent_many(gd_pool *p, gd_task_fn run, gd_task_fn cancel,
                               void *const *args, size_t n, size_t *queued);
/* Move the queued tasks (run, args[k]) from the other queue to the
 * urgent one, each at most once and keeping the others' order; a task not
 * found (taken already) is left alone. Returns how many moved. O(queue)
 * per task. */
size_t gd_pool_promote_many(gd_pool *p, gd_task_fn run, void *const *args, size_t n);
size_t gd_pool_queued(gd_pool *p);
size_t gd_pool_capacity(gd_pool *p);
/* Stop: cancel queued tasks, let running ones finish, join the threads.
 * Returns 0, or GAIT_ESTATE when some task still runs at deadline_ns
 * (monotonic); the pool then stays allocated (threads detached) and
 * gd_pool_free must not be called. */
int gd_pool_stop(gd_pool *p, int64_t deadline_ns);
void gd_pool_free(gd_pool *p);

#endif
