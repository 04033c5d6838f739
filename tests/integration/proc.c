#define _XOPEN_SOURCE 700 /* nftw */
#include "proc.h"

#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define IT_MAX_CHILDREN 64
#define IT_MAX_TMPDIRS 16

static const char *it_name = "integration";
static volatile pid_t it_children[IT_MAX_CHILDREN];
static char it_tmpdirs[IT_MAX_TMPDIRS][IT_PATH_MAX];
static int it_n_tmpdirs;
static int it_failed;
static double it_t0;

static void it_register(pid_t pid)
{
    for (int i = 0; i < IT_MAX_CHILDREN; i++)
        if (it_children[i] == 0) {
            it_children[i] = pid;
            return;
        }
}

static void it_unregister(pid_t pid)
{
    for (int i = 0; i < IT_MAX_CHILDREN; i++)
        if (it_children[i] == pid)
            it_children[i] = 0;
}

/* Async-signal-safe: only kill() and waitpid(), on the PIDs we forked. */
static void it_kill_children(void)
{
    for (int i = 0; i < IT_MAX_CHILDREN; i++) {
        pid_t p = it_children[i];
        if (p > 0) {
            kill(p, SIGKILL);
            waitpid(p, NULL, 0);
            it_children[i] = 0;
        }
    }
}

static void it_atexit(void)
{
    it_kill_children();
    if ((!it_failed && !getenv("GAIT_IT_KEEP")) || getenv("GAIT_IT_CLEAN"))
        for (int i = 0; i < it_n_tmpdirs; i++)
            it_rmtree(it_tmpdirs[i]);
    else
        for (int i = 0; i < it_n_tmpdirs; i++)
            fprintf(stderr, "[%s] kept for inspection: %s\n", it_name, it_tmpdirs[i]);
}

static void it_on_signal(int sig)
{
    static const char msg[] = "integration harness: fatal signal or alarm, killing children\n";
    ssize_t r = write(2, msg, sizeof msg - 1);
    (void)r;
    it_kill_children();
    signal(sig, SIG_DFL);
    _exit(sig == SIGALRM ? 1 : 128 + sig);
}

void it_init(const char *test_name, unsigned alarm_s)
{
    it_name = test_name;
    it_t0 = it_now();
    atexit(it_atexit);
    int sigs[] = { SIGINT, SIGTERM, SIGALRM, SIGSEGV, SIGABRT, SIGHUP, SIGBUS };
    for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; i++)
        signal(sigs[i], it_on_signal);
    signal(SIGPIPE, SIG_IGN);
    if (alarm_s)
        alarm(alarm_s);
    setvbuf(stdout, NULL, _IOLBF, 0);
}

void it_log(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "[%s %6.2f] ", it_name, it_now() - it_t0);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

void it_fail(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "[%s] FAIL: ", it_name);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    it_failed = 1;
    exit(1);
}

void it_skip(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "[%s] SKIP: ", it_name);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(77);
}

double it_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void it_sleep(double s)
{
    if (s <= 0)
        return;
    struct timespec ts = { (time_t)s, (long)((s - (double)(time_t)s) * 1e9) };
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

void it_tmpdir(char *out, size_t cap, const char *tag)
{
    const char *base = getenv("TMPDIR");
    if (!base || !*base)
        base = "/tmp";
    snprintf(out, cap, "%s/gaitid-it-%s-XXXXXX", base, tag);
    if (!mkdtemp(out))
        it_fail("mkdtemp %s: %s", out, strerror(errno));
    if (it_n_tmpdirs < IT_MAX_TMPDIRS)
        snprintf(it_tmpdirs[it_n_tmpdirs++], IT_PATH_MAX, "%s", out);
}

void it_state_tmpdir(char dir[IT_PATH_MAX], char state[IT_STATE_MAX], const char *tag)
{
    it_tmpdir(dir, IT_PATH_MAX, tag);
    snprintf(state, IT_STATE_MAX, "%s/state", dir);
    if (mkdir(state, 0700) != 0)
        it_fail("mkdir %s: %s", state, strerror(errno));
}

static int rm_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(path);
}

void it_rmtree(const char *dir)
{
    if (dir && *dir)
        nftw(dir, rm_one, 16, FTW_DEPTH | FTW_PHYS);
}

pid_t it_spawn(const char *const *argv, const char *log_path)
{
    int logfd = -1;
    if (log_path) {
        logfd = open(log_path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (logfd < 0)
            it_fail("open %s: %s", log_path, strerror(errno));
    }
    pid_t pid = fork();
    if (pid < 0)
        it_fail("fork: %s", strerror(errno));
    if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL); /* never outlive the test */
        if (logfd >= 0) {
            dup2(logfd, 1);
            dup2(logfd, 2);
        }
        int devnull = open("/dev/null", O_RDONLY);
        if (devnull >= 0)
            dup2(devnull, 0);
        execv(argv[0], (char *const *)argv);
        fprintf(stderr, "exec %s: %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    if (logfd >= 0)
        close(logfd);
    it_register(pid);
    return pid;
}

static int decode_status(int st)
{
    if (WIFEXITED(st))
        return WEXITSTATUS(st);
    if (WIFSIGNALED(st))
        return 128 + WTERMSIG(st);
    return -1;
}

int it_wait(pid_t pid, double timeout_s)
{
    double t_end = it_now() + timeout_s;
    for (;;) {
        int st;
        pid_t r = waitpid(pid, &st, WNOHANG);
        if (r == pid) {
            it_unregister(pid);
            return decode_status(st);
        }
        if (r < 0 && errno != EINTR) {
            it_unregister(pid);
            return -1;
        }
        if (it_now() > t_end) {
            kill(pid, SIGKILL);
            waitpid(pid, NULL, 0);
            it_unregister(pid);
            return -1;
        }
        it_sleep(0.005);
    }
}

int it_run(const char *const *argv, double timeout_s, char *out, size_t out_cap, char *err,
           size_t err_cap)
{
    int po[2], pe[2];
    if (pipe(po) != 0 || pipe(pe) != 0)
        it_fail("pipe: %s", strerror(errno));
    pid_t pid = fork();
    if (pid < 0)
        it_fail("fork: %s", strerror(errno));
    if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        dup2(po[1], 1);
        dup2(pe[1], 2);
        close(po[0]);
        close(pe[0]);
        close(po[1]);
        close(pe[1]);
        int devnull = open("/dev/null", O_RDONLY);
        if (devnull >= 0)
            dup2(devnull, 0);
        execv(argv[0], (char *const *)argv);
        fprintf(stderr, "exec %s: %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    it_register(pid);
    close(po[1]);
    close(pe[1]);
    size_t no = 0, ne = 0;
    if (out && out_cap)
        out[0] = 0;
    if (err && err_cap)
        err[0] = 0;
    struct pollfd fds[2] = { { po[0], POLLIN, 0 }, { pe[0], POLLIN, 0 } };
    int open_fds = 2;
    double t_end = it_now() + timeout_s;
    int timed_out = 0;
    while (open_fds > 0) {
        double left = t_end - it_now();
        if (left <= 0) {
            timed_out = 1;
            break;
        }
        int r = poll(fds, 2, (int)(left * 1000) + 1);
        if (r < 0 && errno == EINTR)
            continue;
        for (int k = 0; k < 2; k++) {
            if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR)))
                continue;
            char buf[4096];
            ssize_t n = read(fds[k].fd, buf, sizeof buf);
            if (n <= 0) {
                close(fds[k].fd);
                fds[k].fd = -1;
                open_fds--;
                continue;
            }
            char *dst = k == 0 ? out : err;
            size_t cap = k == 0 ? out_cap : err_cap;
            size_t *len = k == 0 ? &no : &ne;
            if (dst && cap > 1) {
                size_t room = cap - 1 - *len;
                size_t m = (size_t)n < room ? (size_t)n : room;
                memcpy(dst + *len, buf, m);
                *len += m;
                dst[*len] = 0;
            } else if (k == 1) {
                ssize_t w = write(2, buf, (size_t)n);
                (void)w;
            }
        }
    }
    for (int k = 0; k < 2; k++)
        if (fds[k].fd >= 0)
            close(fds[k].fd);
    if (timed_out) {
        kill(pid, SIGKILL);
        waitpid(pid, NULL, 0);
        it_unregister(pid);
        return -1;
    }
    return it_wait(pid, t_end - it_now() + 1.0);
}

void it_daemon_start(it_daemon *d, const char *exe, int domain, const char *state_dir,
                     const char *const *extra)
{
    memset(d, 0, sizeof *d);
    d->domain = domain;
    d->notify_fd = -1;
    snprintf(d->exe, sizeof d->exe, "%s", exe);
    snprintf(d->state_dir, sizeof d->state_dir, "%s", state_dir);
    snprintf(d->log_path, sizeof d->log_path, "%.1000s.gaitd.log", state_dir);
    snprintf(d->notify_path, sizeof d->notify_path, "%.1000s.ntfy", state_dir);

    /* sd_notify readiness: a datagram socket of our own as NOTIFY_SOCKET. */
    struct sockaddr_un sa;
    memset(&sa, 0, sizeof sa);
    sa.sun_family = AF_UNIX;
    if (strlen(d->notify_path) < sizeof sa.sun_path) {
        unlink(d->notify_path);
        memcpy(sa.sun_path, d->notify_path, strlen(d->notify_path) + 1);
        int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        if (fd >= 0 && bind(fd, (struct sockaddr *)&sa, sizeof sa) == 0)
            d->notify_fd = fd;
        else if (fd >= 0)
            close(fd);
    }

    char dom[16];
    snprintf(dom, sizeof dom, "%d", domain);
    const char *argv[48];
    size_t n = 0;
    argv[n++] = exe;
    argv[n++] = "--no-config"; /* hermetic: never /etc/gaitid/gaitd.conf */
    /* gaitd takes every configuration key as --key value (daemon/config.h) */
    argv[n++] = "--domain_id";
    argv[n++] = dom;
    argv[n++] = "--state_dir";
    argv[n++] = state_dir;
    for (size_t i = 0; extra && extra[i] && n < 46; i++)
        argv[n++] = extra[i];
    argv[n] = NULL;

    int logfd = open(d->log_path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (logfd < 0)
        it_fail("open %s: %s", d->log_path, strerror(errno));
    pid_t pid = fork();
    if (pid < 0)
        it_fail("fork: %s", strerror(errno));
    if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL); /* never outlive the test */
        dup2(logfd, 1);
        dup2(logfd, 2);
        int devnull = open("/dev/null", O_RDONLY);
        if (devnull >= 0)
            dup2(devnull, 0);
        if (d->notify_fd >= 0)
            setenv("NOTIFY_SOCKET", d->notify_path, 1);
        else
            unsetenv("NOTIFY_SOCKET");
        execv(exe, (char *const *)argv);
        fprintf(stderr, "exec %s: %s\n", exe, strerror(errno));
        _exit(127);
    }
    close(logfd);
    d->pid = pid;
    it_register(pid);
}

int it_daemon_wait_notify(it_daemon *d, double timeout_s)
{
    if (d->notify_fd < 0)
        return -1;
    double t_end = it_now() + timeout_s;
    while (it_now() < t_end) {
        if (!it_daemon_alive(d))
            return -1;
        struct pollfd p = { d->notify_fd, POLLIN, 0 };
        if (poll(&p, 1, 50) > 0) {
            char buf[512];
            ssize_t n = recv(d->notify_fd, buf, sizeof buf - 1, 0);
            if (n > 0) {
                buf[n] = 0;
                if (strstr(buf, "READY=1"))
                    return 0;
            }
        }
    }
    return -1;
}

int it_daemon_alive(it_daemon *d)
{
    if (d->pid <= 0)
        return 0;
    int st;
    pid_t r = waitpid(d->pid, &st, WNOHANG);
    if (r == d->pid) {
        it_unregister(d->pid);
        it_log("gaitd (pid %d) exited with status %d", (int)d->pid, decode_status(st));
        d->pid = 0;
        return 0;
    }
    return 1;
}

static void close_notify(it_daemon *d)
{
    if (d->notify_fd >= 0) {
        close(d->notify_fd);
        d->notify_fd = -1;
        unlink(d->notify_path);
    }
}

int it_daemon_stop(it_daemon *d, int sig, double timeout_s, double *elapsed)
{
    double t0 = it_now();
    if (elapsed)
        *elapsed = 0;
    if (d->pid <= 0) {
        close_notify(d);
        return -1;
    }
    kill(d->pid, sig);
    double t_end = t0 + timeout_s;
    for (;;) {
        int st;
        pid_t r = waitpid(d->pid, &st, WNOHANG);
        if (r == d->pid) {
            if (elapsed)
                *elapsed = it_now() - t0;
            it_unregister(d->pid);
            d->pid = 0;
            close_notify(d);
            return st;
        }
        if (it_now() > t_end) {
            kill(d->pid, SIGKILL);
            waitpid(d->pid, NULL, 0);
            it_unregister(d->pid);
            d->pid = 0;
            close_notify(d);
            if (elapsed)
                *elapsed = it_now() - t0;
            return -1;
        }
        it_sleep(0.002);
    }
}

long it_read_text(const char *path, char *buf, size_t cap)
{
    buf[0] = '\0';
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    size_t n = fread(buf, 1, cap - 1, f);
    fclose(f);
    buf[n] = '\0';
    return (long)n;
}

void it_daemon_dump_log(const it_daemon *d, size_t max_bytes)
{
    FILE *f = fopen(d->log_path, "rb");
    if (!f)
        return;
    fseek(f, 0, SEEK_END);
    long sz = ftell(f);
    long from = sz > (long)max_bytes ? sz - (long)max_bytes : 0;
    fseek(f, from, SEEK_SET);
    fprintf(stderr, "---- %s (last %ld bytes) ----\n", d->log_path, sz - from);
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        fwrite(buf, 1, n, stderr);
    fprintf(stderr, "---- end of log ----\n");
    fclose(f);
}
