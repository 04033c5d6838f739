#include "notify.h"

#include <errno.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#ifdef GAITD_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>

int gd_notify(const char *state)
{
    int r = sd_notify(0, state);
    return r < 0 ? r : 0;
}

int64_t gd_watchdog_ns(void)
{
    uint64_t usec = 0;
    if (sd_watchdog_enabled(0, &usec) <= 0)
        return 0;
    return (int64_t) usec * 1000;
}
#else
int gd_notify(const char *state)
{
    const char *path = getenv("NOTIFY_SOCKET");
    if (!path || !path[0])
        return 0;
    struct sockaddr_un sa;
    memset(&sa, 0, sizeof sa);
    sa.sun_family = AF_UNIX;
    size_t n = strlen(path);
    if (n >= sizeof sa.sun_path)
        return -EINVAL;
    memcpy(sa.sun_path, path, n);
    if (sa.sun_path[0] == '@')
        sa.sun_path[0] = '\0'; /* abstract socket */
    int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return -errno;
    socklen_t len = (socklen_t) (offsetof(struct sockaddr_un, sun_path) + n);
    ssize_t w = sendto(fd, state, strlen(state), MSG_NOSIGNAL, (struct sockaddr *) &sa, len);
    int e = errno;
    close(fd);
    return w < 0 ? -e : 0;
}

int64_t gd_watchdog_ns(void)
{
    const char *u = getenv("WATCHDOG_USEC");
    if (!u)
        return 0;
    const char *pid = getenv("WATCHDOG_PID");
    if (pid && strtol(pid, NULL, 10) != (long) getpid())
        return 0;
    long long v = strtoll(u, NULL, 10);
    return v > 0 ? (int64_t) v * 1000 : 0;
}
#endif
