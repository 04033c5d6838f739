/* gaitd logging: one line per message on stderr, with a level. Under
 * systemd (JOURNAL_STREAM set) each line starts with a "<N>" syslog priority
 * prefix that journald turns into the message priority; otherwise
 * "gaitd[pid]: level: ". Thread-safe. The core never logs: gaitd logs once
 * where it calls the core. */
#ifndef GAITD_LOG_H
#define GAITD_LOG_H

#include <stdint.h>
#include <pthread.h>
#include <semaphore.h>
#include <time.h>

enum {
    GD_LOG_ERR = 3,
    GD_LOG_WARNING = 4,
    GD_LOG_NOTICE = 5,
    GD_LOG_INFO = 6,
    GD_LOG_DEBUG = 7
};

/* Messages above level are discarded (default GD_LOG_INFO). */
void gd_log_set_level(int level);
int gd_log_level(void);
/* 1: "<N>" prefixes (journald); 0: plain; -1: decide from JOURNAL_STREAM. */
void gd_log_set_journal(int on);
/* "err", "warning", "notice", "info", "debug" -> level; -1 when unknown. */
int gd_log_parse_level(const char *s);
const char *gd_log_level_name(int level);

void gd_log(int level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* A rate limiter for messages caused by client input: at most burst
 * messages per interval; the first message after a suppressed window says
 * how many were suppressed. Zero-initialise, then gd_ratelimit_init. */
typedef struct gd_ratelimit {
    pthread_mutex_t lock;
    int64_t interval_ns;
    unsigned burst;
    int64_t window_start_ns;
    unsigned count;
    unsigned long long suppressed;
} gd_ratelimit;

void gd_ratelimit_init(gd_ratelimit *rl, unsigned burst, int64_t interval_ms);
void gd_ratelimit_destroy(gd_ratelimit *rl);
/* 1 when a message may be logged now (and *suppressed, when not NULL, gets
 * the number of messages dropped since the last one allowed), else 0. */
int gd_ratelimit_allow(gd_ratelimit *rl, int64_t now_ns, unsigned long long *suppressed);

void gd_log_limited(gd_ratelimit *rl, int level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* CLOCK_MONOTONIC and CLOCK_REALTIME in ns. */
int64_t gd_now_mono_ns(void);
int64_t gd_now_real_ns(void);
/* Timed waits measured on CLOCK_MONOTONIC: a step of the wall clock (NTP,
 * an operator's date) cannot stretch them, as it stretches a wait on an
 * absolute CLOCK_REALTIME deadline (a step back of an hour: an hour).
 * gd_cond_init makes a condition variable whose pthread_cond_timedwait
 * takes such deadlines (0 or an errno); gd_monotonic_in gives the
 * CLOCK_MONOTONIC instant ns from now (ns < 0: now). */
int gd_cond_init(pthread_cond_t *cv);
struct timespec gd_monotonic_in(int64_t ns);
/* sem_wait / pthread_mutex_lock for at most ns: 0, else -1 with errno
 * ETIMEDOUT (or EINTR) / an errno (ETIMEDOUT). */
int gd_sem_wait_for(sem_t *s, int64_t ns);
int gd_mutex_lock_for(pthread_mutex_t *m, int64_t ns);

#endif
