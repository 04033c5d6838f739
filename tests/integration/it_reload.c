/* Integration: SIGHUP. gaitd started with a configuration file rereads it
 * on SIGHUP: a new log_level takes effect at once (gaitd says so), a
 * changed option that sizes the daemon is reported as taking effect at
 * the next start, a file with errors changes nothing, and gaitd goes on
 * serving and stops cleanly. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

#include "ithelp.h"

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f || fputs(text, f) < 0 || fclose(f) != 0)
        it_fail("write %s", path);
}

/* wait until the log holds needle (up to timeout_s) */
static int log_has(const char *log, const char *needle, double timeout_s)
{
    double t0 = it_now();
    static char buf[1 << 20];
    do {
        it_read_text(log, buf, sizeof buf);
        if (strstr(buf, needle))
            return 1;
        it_sleep(0.1);
    } while (it_now() - t0 < timeout_s);
    return 0;
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "reload", 120);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX], conf[IT_PATH_MAX + 16], log[IT_PATH_MAX + 16];
    it_state_tmpdir(dir, state, "reload");
    snprintf(conf, sizeof conf, "%s/gaitd.conf", dir);
    snprintf(log, sizeof log, "%s/gaitd.log", dir);
    write_file(conf, "[daemon]\nlog_level = info\nworkers = 3\n");
    char dom[16];
    snprintf(dom, sizeof dom, "%d", e.domain);
    const char *argv_d[] = { e.gaitd, "-c", conf, "--state-dir", state, "--domain-id", dom, NULL };
    pid_t pid = it_spawn(argv_d, log);

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    gait_v1_DaemonStatus st;
    if (it_status_after(&ctx, &st, 0, 20) != 0)
        it_fail("gaitd not serving");
    dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);

    /* log_level at once, workers at the next start */
    write_file(conf, "[daemon]\nlog_level = debug\nworkers = 5\n");
    kill(pid, SIGHUP);
    if (!log_has(log, "SIGHUP: log_level info -> debug", 5))
        it_fail("no log_level change after SIGHUP");
    if (!log_has(log, "SIGHUP: workers 3 -> 5 takes effect at the next start", 5))
        it_fail("the workers change not reported");
    /* a file with errors changes nothing */
    write_file(conf, "[daemon]\nworkers = 0\n");
    kill(pid, SIGHUP);
    if (!log_has(log, "SIGHUP: the configuration has errors (above): nothing changed", 5))
        it_fail("a bad file on SIGHUP not refused");
    /* the same file again: nothing changed */
    write_file(conf, "[daemon]\nlog_level = debug\nworkers = 3\n");
    kill(pid, SIGHUP);
    if (!log_has(log, "reread, nothing changed", 5))
        it_fail("an unchanged file not reported as such");
    if (it_status_after(&ctx, &st, gc_realtime_ns(), 10) != 0)
        it_fail("gaitd stopped serving after SIGHUP");
    if (st.health != gait_v1_HEALTH_OK)
        it_fail("health %d after SIGHUP", (int) st.health);
    dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    kill(pid, SIGTERM);
    int rc = it_wait(pid, 10);
    if (rc != 0)
        it_fail("gaitd exit %d after SIGTERM", rc);
    gc_close(&ctx);
    it_log("ok");
    return 0;
}
