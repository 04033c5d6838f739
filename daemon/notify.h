/* systemd notifications (sd_notify): READY=1, WATCHDOG=1, STOPPING=1,
 * STATUS=...; no-ops when NOTIFY_SOCKET is unset. With libsystemd when the
 * build found it, else a datagram to $NOTIFY_SOCKET. */
#ifndef GAITD_NOTIFY_H
#define GAITD_NOTIFY_H

#include <stdint.h>

int gd_notify(const char *state);
/* Watchdog period from WATCHDOG_USEC (and WATCHDOG_PID), ns; 0 when off. */
int64_t gd_watchdog_ns(void);

#endif
