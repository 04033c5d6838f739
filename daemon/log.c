/* sem_clockwait, pthread_mutex_clocklock (glibc 2.30) */
#define _GNU_SOURCE
#include "log.h"

#include <errno.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static atomic_int log_level = GD_LOG_INFO;
static atomic_int log_journal = -1;

static const char *const level_names[8] = {
    "emerg", "alert", "crit", "err", "warning", "notice", "info", "debug",
};

void gd_log_set_level(int level)
{
    if (level < GD_LOG_ERR)
        level = GD_LOG_ERR;
    if (level > GD_LOG_DEBUG)
        level = GD_LOG_DEBUG;
    atomic_store(&log_level, level);
}

int gd_log_level(void)
{
    return atomic_load(&log_level);
}

void gd_log_set_journal(int on)
{
    if (on < 0)
        on = getenv("JOURNAL_STREAM") != NULL;
    atomic_store(&log_journal, on ? 1 : 0);
}

int gd_log_parse_level(const char *s)
{
    if (!s)
        return -1;
    for (int i = GD_LOG_ERR; i <= GD_LOG_DEBUG; i++)
        if (!strcmp(s, level_names[i]))
            return i;
    if (!strcmp(s, "error"))
        return GD_LOG_ERR;
    if (!strcmp(s, "warn"))
        return GD_LOG_WARNING;
    return -1;
}

const char *gd_log_level_name(int level)
{
    return level >= 0 && level < 8 ? level_names[level] : "?";
}

static void vlog(int level, const char *fmt, va_list ap)
{
    char line[1024];
    size_t n;
    if (atomic_load(&log_journal) < 0)
        gd_log_set_journal(-1);
    if (atomic_load(&log_journal))
        n = (size_t) snprintf(line, sizeof line, "<%d>", level);
    else
        n = (size_t) snprintf(line, sizeof line, "gaitd[%ld]: %s: ", (long) getpid(),
                              gd_log_level_name(level));
    if (n < sizeof line) {
        int m = vsnprintf(line + n, sizeof line - n, fmt, ap);
        if (m > 0)
            n += (size_t) m;
    }
    if (n >= sizeof line - 1)
        n = sizeof line - 2;
    /* one line: newlines inside a message (from client strings) become spaces */
    for (size_t i = 0; i < n; i++)
        if (line[i] == '\n' || line[i] == '\r')
            line[i] = ' ';
    line[n++] = '\n';
    line[n] = '\0';
    fputs(line, stderr);
}

void gd_log(int level, const char *fmt, ...)
{
    if (level > atomic_load(&log_level))
        return;
    va_list ap;
    va_start(ap, fmt);
    vlog(level, fmt, ap);
    va_end(ap);
}

void gd_ratelimit_init(gd_ratelimit *rl, unsigned burst, int64_t interval_ms)
{
    memset(rl, 0, sizeof *rl);
    pthread_mutex_init(&rl->lock, NULL);
    rl->burst = burst ? burst : 1;
    rl->interval_ns = (interval_ms > 0 ? interval_ms : 1) * 1000000;
    rl->window_start_ns = INT64_MIN;
}

void gd_ratelimit_destroy(gd_ratelimit *rl)
{
    pthread_mutex_destroy(&rl->lock);
}

int gd_ratelimit_allow(gd_ratelimit *rl, int64_t now_ns, unsigned long long *suppressed)
{
    int ok;
    pthread_mutex_lock(&rl->lock);
    if (rl->window_start_ns == INT64_MIN || now_ns - rl->window_start_ns >= rl->interval_ns) {
        rl->window_start_ns = now_ns;
        rl->count = 0;
    }
    if (rl->count < rl->burst) {
        rl->count++;
        if (suppressed)
            *suppressed = rl->suppressed;
        rl->suppressed = 0;
        ok = 1;
    } else {
        rl->suppressed++;
        ok = 0;
    }
    pthread_mutex_unlock(&rl->lock);
    return ok;
}

void gd_log_limited(gd_ratelimit *rl, int level, const char *fmt, ...)
{
    if (level > atomic_load(&log_level))
        return;
    unsigned long long sup = 0;
    if (!gd_ratelimit_allow(rl, gd_now_mono_ns(), &sup))
        return;
    if (sup)
        gd_log(level, "%llu similar messages suppressed", sup);
    va_list ap;
    va_start(ap, fmt);
    vlog(level, fmt, ap);
    va_end(ap);
}

int64_t gd_now_mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t) ts.tv_sec * 1000000000 + ts.tv_nsec;
}

int64_t gd_now_real_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t) ts.tv_sec * 1000000000 + ts.tv_nsec;
}

/* ThreadSanitizer (GCC 12's) intercepts neither sem_clockwait nor
 * pthread_mutex_clocklock: it would not see the synchronisation they make
 * and report races on what they hand over. Its builds wait on the
 * realtime calls, which it does intercept. */
#if defined(__SANITIZE_THREAD__)
#define GD_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define GD_TSAN 1
#endif
#endif

static struct timespec clock_in(clockid_t clk, int64_t ns)
{
    struct timespec ts;
    clock_gettime(clk, &ts);
    int64_t t = (int64_t) ts.tv_nsec + (ns > 0 ? ns : 0);
    ts.tv_sec += (time_t) (t / 1000000000);
    ts.tv_nsec = (long) (t % 1000000000);
    return ts;
}

struct timespec gd_monotonic_in(int64_t ns)
{
    return clock_in(CLOCK_MONOTONIC, ns);
}

int gd_cond_init(pthread_cond_t *cv)
{
    pthread_condattr_t a;
    int rc = pthread_condattr_init(&a);
    if (rc)
        return rc;
    rc = pthread_condattr_setclock(&a, CLOCK_MONOTONIC);
    if (!rc)
        rc = pthread_cond_init(cv, &a);
    pthread_condattr_destroy(&a);
    return rc;
}

int gd_sem_wait_for(sem_t *s, int64_t ns)
{
#ifdef GD_TSAN
    struct timespec ts = clock_in(CLOCK_REALTIME, ns);
    return sem_timedwait(s, &ts);
#else
    struct timespec ts = clock_in(CLOCK_MONOTONIC, ns);
    return sem_clockwait(s, CLOCK_MONOTONIC, &ts);
#endif
}

int gd_mutex_lock_for(pthread_mutex_t *m, int64_t ns)
{
#ifdef GD_TSAN
    struct timespec ts = clock_in(CLOCK_REALTIME, ns);
    return pthread_mutex_timedlock(m, &ts);
#else
    struct timespec ts = clock_in(CLOCK_MONOTONIC, ns);
    return pthread_mutex_clocklock(m, CLOCK_MONOTONIC, &ts);
#endif
}
