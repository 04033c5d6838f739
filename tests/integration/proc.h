/* Integration harness, process part: start gaitd (or any program) as a
 * child, wait for it, stop it by PID, capture a command's output. Every
 * child started here is remembered and killed (SIGKILL, by PID) at exit,
 * on a fatal signal and on SIGALRM (the harness arms an alarm as a last
 * resort), so that a failing test never leaves a daemon behind. */
#ifndef GAIT_IT_PROC_H
#define GAIT_IT_PROC_H

#include <stddef.h>
#include <sys/types.h>

#define IT_PATH_MAX 1024

typedef struct it_daemon {
    pid_t pid;
    int domain;
    char exe[IT_PATH_MAX];
    char state_dir[IT_PATH_MAX];
    char log_path[IT_PATH_MAX];
    char notify_path[IT_PATH_MAX];
    int notify_fd;            /* NOTIFY_SOCKET we give the child (-1 if none) */
} it_daemon;

/* Install the cleanup handlers and a hard alarm (seconds). Call first. */
void it_init(const char *test_name, unsigned alarm_s);
/* Print a failure message, kill every child, exit 1. */
void it_fail(const char *fmt, ...) __attribute__((format(printf, 1, 2), noreturn));
/* Print a skip message, kill every child, exit 77. */
void it_skip(const char *fmt, ...) __attribute__((format(printf, 1, 2), noreturn));
void it_log(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
double it_now(void);
void it_sleep(double s);

/* A fresh temporary directory (removed at exit unless the test failed). */
void it_tmpdir(char *out, size_t cap, const char *tag);
/* it_tmpdir, and its subfolder "state" (0700) for gaitd's --state_dir. */
#define IT_STATE_MAX (IT_PATH_MAX + 16)
void it_state_tmpdir(char dir[IT_PATH_MAX], char state[IT_STATE_MAX], const char *tag);
/* The file's first cap - 1 bytes into buf, NUL-terminated: their number,
 * -1 (buf "") when it cannot be opened. */
long it_read_text(const char *path, char *buf, size_t cap);
/* rm -rf of a directory we created. */
void it_rmtree(const char *dir);

/* Start gaitd: exe --domain_id N --state_dir DIR [extra...]; stderr/stdout
 * go to DIR.gaitd.log. Readiness is waited for separately. */
void it_daemon_start(it_daemon *d, const char *exe, int domain, const char *state_dir,
                     const char *const *extra);
/* Wait until gaitd says READY=1 on its NOTIFY_SOCKET or timeout; 0 when ready. */
int it_daemon_wait_notify(it_daemon *d, double timeout_s);
/* Send sig, wait up to timeout_s; returns the wait status, -1 on timeout
 * (the child is then SIGKILLed). *elapsed gets the time taken. */
int it_daemon_stop(it_daemon *d, int sig, double timeout_s, double *elapsed);
/* Whether the child is still running (reaps it when it is not). */
int it_daemon_alive(it_daemon *d);
/* Print the last lines of the daemon's log to stderr. */
void it_daemon_dump_log(const it_daemon *d, size_t max_bytes);

/* Run argv (argv[0] a path) with a timeout, capturing stdout (and stderr
 * into err when not NULL). Returns the exit code, 128+sig when killed, -1
 * on timeout. */
int it_run(const char *const *argv, double timeout_s, char *out, size_t out_cap, char *err,
           size_t err_cap);
/* Start argv in the background (stdout/stderr to log_path, or inherited when
 * NULL); the pid is registered for cleanup. */
pid_t it_spawn(const char *const *argv, const char *log_path);
/* Wait for a spawned child; exit code, 128+sig, or -1 on timeout (killed). */
int it_wait(pid_t pid, double timeout_s);

#endif
