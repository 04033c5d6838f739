#define _XOPEN_SOURCE 700 /* nftw */
/* gait demo: the end-to-end demonstration (README command 1).
 *
 * Starts gaitd (the built binary next to this one, or $GAITD) in a
 * temporary state directory on loopback DDS, enrolls a population (Run1 of
 * every Kinect subject when GAIT_DATA is set; otherwise built-in synthetic
 * walkers, clearly marked), replays the probe walks (Run2) as live streams,
 * prints who was recognised with scores and deviations, and stops gaitd
 * cleanly (SIGTERM to its PID, wait, remove the directory). */
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <limits.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include "gait_proto.h"

#include "commands.h"
#include "normbuild.h"
#include "ddsclient.h"
#include "gait/kinect.h"
#include "replay.h"
#include "synthwalk.h"

#define DEMO_DOMAIN 17
#define DEMO_MAX 64

typedef struct demo_subject {
    char id[64];          /* gallery id ("sub3", "synth03") */
    gait_trial *gallery;  /* enrollment walk */
    gait_trial *probe;    /* probe walk (NULL when missing) */
    char gallery_path[GAIT_KINECT_PATH_MAX];
    char probe_path[GAIT_KINECT_PATH_MAX];
    int enrolled;
    int n_enroll_strides;
    double gallery_until_s; /* > 0: enroll only the strides ending before (one long walk) */
    double probe_from_s;    /* > 0: the probe walk starts there (one long walk) */
    uint64_t gallery_hash;  /* of the walk's samples: the dataset repeats some */
    int same_as;            /* index of an earlier subject with the same walk, -1 */
    /* aggregated live results of the probe stream */
    int n_results, n_match;
    int n_rejected, reject_reason; /* strides gaitd refused (quality, shape) */
    /* the stream's latest answer: gaitd fuses it over the last strides
     * (fusion_strides), so it is the stream's decision */
    long last_index;
    int last_decision;
    char last_id[64];
    double last_score;
    double gps_sum, gdi_sum;
    int n_gps, n_gdi;
    double own_sum;       /* GPS against the own baseline (strides that have one) */
    int n_own;
    double dev_z[8][3];   /* channel x side: sum of z */
    int dev_n[8][3];
} demo_subject;

static pid_t demo_gaitd_pid;
static char demo_dir[PATH_MAX];
static int demo_keep;

static void demo_help(FILE *f)
{
    fprintf(f,
            "usage: gait demo [OPTIONS]\n"
            "End-to-end demo: start gaitd in a temporary state directory on loopback DDS,\n"
            "enroll a population, replay probe walks as live streams, print who was\n"
            "recognised (scores, deviations), stop gaitd. Uses the Kinect data of\n"
            "$GAIT_DATA/kinect-ucalgary (Run1 enrolled, Run2 probes) when present,\n"
            "otherwise the simulator's population (`gait synth`), else built-in synthetic\n"
            "walkers (a marked fallback).\n"
            "  --domain N        DDS domain (default %d)\n"
            "  --data DIR        kinect-ucalgary folder (default $GAIT_DATA/kinect-ucalgary)\n"
            "  --synthetic       use the synthetic population even when data exists\n"
            "                    (`gait synth`, else the built-in walkers)\n"
            "  --builtin         use the built-in synthetic walkers (not the simulator)\n"
            "  --subjects N      at most N subjects (default all, synthetic: 12)\n"
            "  --rate X          probe replay speed (default 1 = real time)\n"
            "  --gaitd PATH      the daemon binary (default $GAITD, else ../daemon/gaitd\n"
            "                    next to this binary)\n"
            "  --keep            keep the state directory\n"
            "  --report FILE     also write a gait report (gait report) of the first\n"
            "                    enrolled walker's probe walk against its enrollment walk\n"
            "  --json            one JSON object per probe on stdout, then a summary\n"
            "  --timeout S       wait for gaitd and replies (default 20)\n"
            "Without CYCLONEDDS_URI the demo uses deploy/cyclonedds/loopback.xml and refuses\n"
            "to start DDS when that file cannot be found.\n"
            "exit: 0 when gaitd ran, enrolled and answered for the probes and stopped cleanly.\n",
            DEMO_DOMAIN);
}

/* ------------------------------------------------------------ gaitd child */

static int rm_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(path);
}

static void demo_cleanup(void)
{
    if (demo_gaitd_pid > 0) {
        kill(demo_gaitd_pid, SIGKILL);
        waitpid(demo_gaitd_pid, NULL, 0);
        demo_gaitd_pid = 0;
    }
    if (demo_dir[0] && !demo_keep)
        nftw(demo_dir, rm_one, 16, FTW_DEPTH | FTW_PHYS);
    demo_dir[0] = 0;
}

static void demo_on_signal(int sig)
{
    gr_request_stop();
    if (demo_gaitd_pid > 0)
        kill(demo_gaitd_pid, SIGTERM);
    signal(sig, SIG_DFL);
}

static int find_gaitd(const char *opt, char *out, size_t cap)
{
    const char *env = getenv("GAITD");
    if (opt && *opt) {
        snprintf(out, cap, "%s", opt);
    } else if (env && *env) {
        snprintf(out, cap, "%s", env);
    } else {
        char exe[PATH_MAX];
        ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
        if (n <= 0)
            return -1;
        exe[n] = 0;
        char *slash = strrchr(exe, '/');
        if (!slash)
            return -1;
        *slash = 0;
        snprintf(out, cap, "%.4000s/../daemon/gaitd", exe);
        if (access(out, X_OK) != 0)
            snprintf(out, cap, "%.4000s/gaitd", exe); /* installed side by side */
    }
    return access(out, X_OK) == 0 ? 0 : -1;
}

/* Start gaitd; readiness comes on our NOTIFY_SOCKET (sd_notify READY=1). */
static int start_gaitd(const char *exe, int domain, const char *dir, const char *normative,
                       double max_frame_rate, int *notify_fd)
{
    char state[PATH_MAX + 32], logp[PATH_MAX + 32], sock[PATH_MAX + 32], dom[16], mfr[32];
    snprintf(mfr, sizeof mfr, "%.0f", max_frame_rate);
    snprintf(state, sizeof state, "%s/state", dir);
    snprintf(logp, sizeof logp, "%s/gaitd.log", dir);
    snprintf(sock, sizeof sock, "%s/notify", dir);
    snprintf(dom, sizeof dom, "%d", domain);
    if (mkdir(state, 0700) != 0)
        return -1;
    *notify_fd = -1;
    struct sockaddr_un sa;
    memset(&sa, 0, sizeof sa);
    sa.sun_family = AF_UNIX;
    if (strlen(sock) < sizeof sa.sun_path) {
        snprintf(sa.sun_path, sizeof sa.sun_path, "%s", sock);
        int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        if (fd >= 0 && bind(fd, (struct sockaddr *)&sa, sizeof sa) == 0)
            *notify_fd = fd;
        else if (fd >= 0)
            close(fd);
    }
    int logfd = open(logp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (logfd < 0)
        return -1;
    pid_t pid = fork();
    if (pid < 0) {
        close(logfd);
        return -1;
    }
    if (pid == 0) {
        /* gaitd must not outlive the demo, whatever kills the demo */
        prctl(PR_SET_PDEATHSIG, SIGTERM);
        dup2(logfd, 1);
        dup2(logfd, 2);
        if (*notify_fd >= 0)
            setenv("NOTIFY_SOCKET", sock, 1);
        else
            unsetenv("NOTIFY_SOCKET");
        const char *argv[] = { exe, "--no-config", "--domain_id", dom, "--state_dir", state,
                               "--max_streams", "64", "--max_frame_rate", mfr,
                               /* the daemon's default, said out loud: the
                                * summary line names it */
                               "--target_fmr", "0.01",
                               normative ? "--normative_file" : NULL, normative, NULL };
        execv(exe, (char *const *)argv);
        fprintf(stderr, "exec %s: %s\n", exe, strerror(errno));
        _exit(127);
    }
    close(logfd);
    demo_gaitd_pid = pid;
    return 0;
}

static void dump_log(void)
{
    char logp[PATH_MAX + 32];
    snprintf(logp, sizeof logp, "%s/gaitd.log", demo_dir);
    FILE *f = fopen(logp, "r");
    if (!f)
        return;
    fseek(f, 0, SEEK_END);
    long sz = ftell(f);
    fseek(f, sz > 4000 ? sz - 4000 : 0, SEEK_SET);
    fprintf(stderr, "---- gaitd log (%s, last lines) ----\n", logp);
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        fwrite(buf, 1, n, stderr);
    fprintf(stderr, "---- end of gaitd log ----\n");
    fclose(f);
}

static int gaitd_alive(void)
{
    if (demo_gaitd_pid <= 0)
        return 0;
    int st;
    if (waitpid(demo_gaitd_pid, &st, WNOHANG) == demo_gaitd_pid) {
        fprintf(stderr, "gait demo: gaitd exited early (status %d)\n",
                WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st));
        demo_gaitd_pid = 0;
        return 0;
    }
    return 1;
}

static int wait_ready(gc_ctx *ctx, int notify_fd, double timeout_s)
{
    double t_end = gc_now() + timeout_s;
    /* sd_notify first (cheap); a DaemonStatus with health OK as well */
    while (gc_now() < t_end && notify_fd >= 0) {
        if (!gaitd_alive())
            return -1;
        struct pollfd p = { notify_fd, POLLIN, 0 };
        if (poll(&p, 1, 100) > 0) {
            char buf[512];
            ssize_t n = recv(notify_fd, buf, sizeof buf - 1, 0);
            if (n > 0) {
                buf[n] = 0;
                if (strstr(buf, "READY=1"))
                    return 0;
            }
        }
    }
    gait_v1_DaemonStatus st;
    double left = t_end - gc_now();
    while (left > 0) {
        if (!gaitd_alive())
            return -1;
        if (gc_get_status(ctx, &st, left < 1 ? left : 1) == 0) {
            int ok = st.health == gait_v1_HEALTH_OK || st.health == gait_v1_HEALTH_DEGRADED;
            dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
            if (ok)
                return 0;
        }
        left = t_end - gc_now();
    }
    return -1;
}

static int stop_gaitd(double *elapsed, int *exit_status)
{
    if (demo_gaitd_pid <= 0)
        return -1;
    double t0 = gc_now();
    kill(demo_gaitd_pid, SIGTERM);
    for (;;) {
        int st;
        pid_t r = waitpid(demo_gaitd_pid, &st, WNOHANG);
        if (r == demo_gaitd_pid) {
            *elapsed = gc_now() - t0;
            *exit_status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
            demo_gaitd_pid = 0;
            return 0;
        }
        if (gc_now() - t0 > 10.0) {
            kill(demo_gaitd_pid, SIGKILL);
            waitpid(demo_gaitd_pid, NULL, 0);
            demo_gaitd_pid = 0;
            *elapsed = gc_now() - t0;
            *exit_status = -1;
            return -1;
        }
        gc_sleep(0.01);
    }
}

/* ------------------------------------------------------------ population */

static uint64_t trial_hash(const gait_trial *t)
{
    uint64_t h = 1469598103934665603ULL;
    const unsigned char *p = (const unsigned char *)gait_trial_xyz_const(t);
    size_t n = gait_trial_n_frames(t) * gait_trial_n_points(t) * 3 * sizeof(double);
    for (size_t i = 0; i < n; i++)
        h = (h ^ p[i]) * 1099511628211ULL;
    return h;
}

static void mark_duplicates(demo_subject *subs, int n)
{
    for (int k = 0; k < n; k++) {
        subs[k].same_as = -1;
        if (!subs[k].gallery)
            continue;
        subs[k].gallery_hash = trial_hash(subs[k].gallery);
        for (int j = 0; j < k; j++)
            if (subs[j].gallery && subs[j].gallery_hash == subs[k].gallery_hash) {
                subs[k].same_as = j;
                fprintf(stderr, "gait demo: note: %s and %s have identical enrollment walks in the "
                                "dataset (%s)\n",
                        subs[j].id, subs[k].id, subs[k].gallery_path);
                break;
            }
    }
}

static int load_kinect(const char *dir, demo_subject *subs, int max, int *n_out)
{
    gait_kinect_entry *e = NULL;
    size_t n = 0;
    gait_error err;
    gait_error_clear(&err);
    if (gait_kinect_dataset_scan(dir, &e, &n, &err) != 0) {
        fprintf(stderr, "gait demo: %s\n", err.msg);
        return -1;
    }
    int ns = 0;
    for (size_t i = 0; i < n; i++) {
        if (e[i].condition != GAIT_KINECT_NORMAL || (e[i].run != 1 && e[i].run != 2))
            continue;
        char id[64];
        snprintf(id, sizeof id, "sub%d", e[i].subject);
        int k;
        for (k = 0; k < ns; k++)
            if (!strcmp(subs[k].id, id))
                break;
        if (k == ns) {
            if (ns >= max)
                continue;
            memset(&subs[ns], 0, sizeof subs[ns]);
            snprintf(subs[ns].id, sizeof subs[ns].id, "%s", id);
            ns++;
        }
        if (e[i].bytes == 0) {
            fprintf(stderr, "gait demo: %s: empty file, skipped\n", e[i].path);
            continue;
        }
        gait_trial *t = NULL;
        if (gc_trial_read(e[i].path, &t, "demo") != 0)
            continue;
        if (e[i].run == 1) {
            subs[k].gallery = t;
            snprintf(subs[k].gallery_path, sizeof subs[k].gallery_path, "%s", e[i].path);
        } else {
            subs[k].probe = t;
            snprintf(subs[k].probe_path, sizeof subs[k].probe_path, "%s", e[i].path);
        }
    }
    gait_kinect_entries_free(e);
    *n_out = ns;
    return 0;
}

/* The simulator's population: `gait synth` (this binary) writes one long
 * walk per subject; its first half is enrolled, the second half replayed
 * as the probe. -1 when it is unavailable or its output unusable. */
static int load_simulated(demo_subject *subs, int n, const char *dir)
{
    char exe[PATH_MAX], out[PATH_MAX + 16], logp[PATH_MAX + 32], nsub[16];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len <= 0)
        return -1;
    exe[len] = 0;
    snprintf(out, sizeof out, "%s/synth", dir);
    snprintf(logp, sizeof logp, "%s/synth.log", dir);
    snprintf(nsub, sizeof nsub, "%d", n);
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        int fd = open(logp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
            dup2(fd, 1);
            dup2(fd, 2);
        }
        const char *argv[] = { exe, "synth", "--subjects", nsub, "--strides", "10", "--out", out,
                               "--seed", "17", NULL };
        execv(exe, (char *const *)argv);
        _exit(127);
    }
    double t0 = gc_now();
    int st = 0;
    for (;;) {
        pid_t r = waitpid(pid, &st, WNOHANG);
        if (r == pid)
            break;
        if (gc_now() - t0 > 60) {
            kill(pid, SIGKILL);
            waitpid(pid, NULL, 0);
            fprintf(stderr, "gait demo: gait synth took more than 60 s, not used\n");
            return -1;
        }
        gc_sleep(0.05);
    }
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        fprintf(stderr, "gait demo: gait synth is not available (exit %d, see %s)\n",
                WIFEXITED(st) ? WEXITSTATUS(st) : -1, logp);
        return -1;
    }
    gait_v1_StrideRecord *strides = calloc(gait_v1_STRIDES_MAX, sizeof *strides);
    if (!strides)
        return -1;
    int rc = 0;
    for (int k = 0; k < n && rc == 0; k++) {
        memset(&subs[k], 0, sizeof subs[k]);
        snprintf(subs[k].id, sizeof subs[k].id, "sim%02d", k + 1);
        snprintf(subs[k].gallery_path, sizeof subs[k].gallery_path, "%.900s/synth_%03d.c3d", out,
                 k);
        snprintf(subs[k].probe_path, sizeof subs[k].probe_path, "%s", subs[k].gallery_path);
        gait_trial *t = NULL;
        if (gc_trial_read(subs[k].gallery_path, &t, "demo") != 0) {
            rc = -1;
            break;
        }
        int ns = gc_trial_strides(t, NULL, strides, gait_v1_STRIDES_MAX, "demo", subs[k].gallery_path);
        double dur = (double)gait_trial_n_frames(t) / gait_trial_rate(t);
        if (ns < 4) {
            fprintf(stderr, "gait demo: gait synth output unusable: %s has %d strides (%.2f s)\n",
                    subs[k].gallery_path, ns, dur);
            gait_trial_free(t);
            rc = -1;
        } else {
            subs[k].gallery = t;
            subs[k].gallery_until_s = dur / 2;
            subs[k].probe_from_s = dur / 2;
            gait_trial_clone(t, &subs[k].probe, NULL);
        }
        if (ns > 0)
            gc_strides_free(strides, (size_t)ns);
    }
    free(strides);
    if (rc != 0)
        for (int k = 0; k < n; k++) {
            gait_trial_free(subs[k].gallery);
            gait_trial_free(subs[k].probe);
            subs[k].gallery = subs[k].probe = NULL;
        }
    return rc;
}

static int load_synthetic(demo_subject *subs, int n)
{
    for (int k = 0; k < n; k++) {
        memset(&subs[k], 0, sizeof subs[k]);
        snprintf(subs[k].id, sizeof subs[k].id, "synth%02d", k + 1);
        if (gs_synth_walk(k, 1, 8.0, &subs[k].gallery) != 0 ||
            gs_synth_walk(k, 2, 8.0, &subs[k].probe) != 0)
            return -1;
        snprintf(subs[k].gallery_path, sizeof subs[k].gallery_path, "built-in:%s/run1",
                 subs[k].id);
        snprintf(subs[k].probe_path, sizeof subs[k].probe_path, "built-in:%s/run2", subs[k].id);
    }
    return 0;
}

/* ------------------------------------------------------------ enroll */

static int enroll_all(gc_ctx *ctx, demo_subject *subs, int n, double timeout_s, int quiet)
{
    gc_rpc rpc;
    int rc = GAIT_EXIT_FAIL;
    if (gc_rpc_open(&rpc, ctx, &gait_v1_EnrollRequest_desc,
                    gait_proto_topic_name(GAIT_TOPIC_ENROLL_REQUEST), &gait_v1_EnrollReply_desc,
                    gait_proto_topic_name(GAIT_TOPIC_ENROLL_REPLY)) != 0)
        goto out;
    if (gc_rpc_wait_daemon(&rpc, timeout_s) != 0) {
        rc = gc_no_daemon(ctx, "demo");
        goto out;
    }
    gait_v1_StrideRecord *strides = calloc(gait_v1_STRIDES_MAX, sizeof *strides);
    if (!strides)
        goto out;
    int ok = 0;
    for (int k = 0; k < n; k++) {
        if (!subs[k].gallery)
            continue;
        /* A second identity with byte-identical walks (UCalgary sub10 =
         * sub4) is not enrolled: its copy would sit at distance 0 from an
         * "impostor" and the open-set calibration would reject everyone. */
        if (subs[k].same_as >= 0) {
            fprintf(stderr, "gait demo: %s not enrolled (same walks as %s)\n", subs[k].id,
                    subs[subs[k].same_as].id);
            continue;
        }
        int ns = gc_trial_strides(subs[k].gallery, NULL, strides, gait_v1_STRIDES_MAX, "demo",
                                  subs[k].gallery_path);
        if (ns > 0 && subs[k].gallery_until_s > 0) {
            /* one long simulated walk: its first half is the enrollment */
            int kept = 0;
            for (int i = 0; i < ns; i++) {
                if ((double)strides[i].end_ns * 1e-9 <= subs[k].gallery_until_s) {
                    gait_v1_StrideRecord tmp = strides[kept];
                    strides[kept] = strides[i];
                    strides[i] = tmp;
                    kept++;
                }
            }
            gc_strides_free(strides + kept, (size_t)(ns - kept));
            ns = kept;
        }
        if (ns <= 0) {
            fprintf(stderr, "gait demo: %s: no stride in %s, not enrolled\n", subs[k].id,
                    subs[k].gallery_path);
            continue;
        }
        gait_v1_EnrollRequest req;
        memset(&req, 0, sizeof req);
        snprintf(req.client_id, sizeof req.client_id, "%s", ctx->client_id);
        req.request_id = ctx->next_request_id++;
        snprintf(req.subject_id, sizeof req.subject_id, "%s", subs[k].id);
        snprintf(req.display_name, sizeof req.display_name, "%s", subs[k].id);
        req.replace = true;
        req.source = gait_v1_ENROLL_FROM_STRIDES;
        req.strides._buffer = strides;
        req.strides._length = req.strides._maximum = (uint32_t)ns;
        dds_return_t wr = gait_proto_write(rpc.req_w, &gait_v1_EnrollRequest_desc, &req);
        gait_v1_EnrollReply rep;
        memset(&rep, 0, sizeof rep);
        if (wr < 0 || gc_rpc_wait_reply(&rpc, req.request_id, &rep, sizeof rep,
                                        &gait_v1_EnrollReply_desc, timeout_s) != 0) {
            fprintf(stderr, "gait demo: %s: no enrollment reply\n", subs[k].id);
            gc_strides_free(strides, (size_t)ns);
            continue;
        }
        subs[k].n_enroll_strides = ns;
        if (rep.status == gait_v1_STATUS_OK) {
            subs[k].enrolled = 1;
            ok++;
            if (!quiet)
                fprintf(stderr, "  enrolled %-8s %2d strides -> %u used\n", subs[k].id, ns,
                        rep.strides_collected);
        } else {
            fprintf(stderr, "  %-8s refused: %s %s\n", subs[k].id, gc_status_name(rep.status),
                    rep.reason);
        }
        dds_sample_free(&rep, &gait_v1_EnrollReply_desc, DDS_FREE_CONTENTS);
        gc_strides_free(strides, (size_t)ns);
    }
    /* gaitd retrains its model in the background: wait until it includes
     * the last subject enrolled */
    for (int k = n - 1; k >= 0 && ok > 1; k--) {
        if (!subs[k].enrolled)
            continue;
        int ns = gc_trial_strides(subs[k].gallery, NULL, strides, gait_v1_STRIDES_MAX, "demo",
                                  subs[k].gallery_path);
        if (ns > 0) {
            double t0 = gc_now();
            if (gc_wait_model(ctx, subs[k].id, strides, (size_t)ns, 60) != 0)
                fprintf(stderr, "gait demo: gaitd's model still lacks %s after 60 s\n",
                        subs[k].id);
            else if (!quiet)
                fprintf(stderr, "gait demo: gaitd's model covers the gallery (%.1f s)\n",
                        gc_now() - t0);
            gc_strides_free(strides, (size_t)ns);
        }
        break;
    }
    free(strides);
    rc = ok > 0 ? GAIT_EXIT_OK : GAIT_EXIT_FAIL;
out:
    gc_rpc_close(&rpc);
    return rc;
}

/* ------------------------------------------------------------ results */

typedef struct demo_collect {
    demo_subject *subs;
    int n, json;
} demo_collect;

/* One result into its walker's tallies. */
static void demo_result(const gait_v1_IdentifyResult *buf, void *arg)
{
    demo_collect *dc = arg;
    demo_subject *subs = dc->subs;
    int n = dc->n, json = dc->json;
    /* The kinematic result (revision 0) and the refined one both count
     * once per stride: keep the final revision when it comes. */
    if (!buf->final)
        return;
    int k;
    for (k = 0; k < n; k++) {
        char sid[80];
        snprintf(sid, sizeof sid, "demo/%s", subs[k].id);
        if (!strcmp(sid, buf->stream_id))
            break;
    }
    if (k == n)
        return;
    if (json > 1)
        gc_print_result(stdout, buf, 1);
    demo_subject *s = &subs[k];
    s->n_results++;
    if (buf->decision == gait_v1_DECISION_REJECTED) {
        s->n_rejected++;
        s->reject_reason = (int)buf->reason;
    }
    if (isfinite(buf->gps_overall_deg)) {
        s->gps_sum += buf->gps_overall_deg;
        s->n_gps++;
    }
    if (isfinite(buf->gdi)) {
        s->gdi_sum += buf->gdi;
        s->n_gdi++;
    }
    if (buf->baseline_subject[0] && isfinite(buf->baseline_gps_deg)) {
        s->own_sum += buf->baseline_gps_deg;
        s->n_own++;
    }
    for (uint32_t i = 0; i < buf->deviations._length; i++) {
        const gait_v1_Deviation *d = &buf->deviations._buffer[i];
        if (d->reference == gait_v1_REFERENCE_NORMATIVE && (unsigned)d->channel < 8 &&
            (unsigned)d->side < 3 && isfinite(d->z)) {
            s->dev_z[d->channel][d->side] += d->z;
            s->dev_n[d->channel][d->side]++;
        }
    }
    /* the walk's decision: its latest stride's, fused over the
     * strides before it; a refused stride (no evidence either way)
     * only while no stride was accepted */
    int first = s->n_results == 1, later = (long)buf->stride_index >= s->last_index;
    int have_accepted = !first && s->last_decision != gait_v1_DECISION_REJECTED;
    int refused = buf->decision == gait_v1_DECISION_REJECTED;
    if (first || (refused ? !have_accepted && later : !have_accepted || later)) {
        s->last_index = (long)buf->stride_index;
        s->last_decision = (int)buf->decision;
        snprintf(s->last_id, sizeof s->last_id, "%s",
                 buf->candidates._length ? buf->candidates._buffer[0].subject_id : "");
        s->last_score = buf->candidates._length ? buf->candidates._buffer[0].score : NAN;
    }
    /* strides matched on their own (MATCH/N) */
    s->n_match += buf->decision == gait_v1_DECISION_MATCH;
}

static void collect_results(dds_entity_t rd, demo_subject *subs, int n, int json)
{
    demo_collect dc = { subs, n, json };
    gait_v1_IdentifyResult *buf = gait_v1_IdentifyResult__alloc();
    gc_take_results(rd, buf, demo_result, &dc);
    gait_v1_IdentifyResult_free(buf, DDS_FREE_ALL);
}

/* ------------------------------------------------------------ main */

/* `gait report` of the first enrolled walker's probe walk against its
 * enrollment walk (the demo's normative reference, when there is one): what
 * a clinic prints after a session. A failure is reported, not fatal. */
static void demo_report(const demo_subject *subs, int n, const char *normative, const char *out,
                        int json)
{
    for (int k = 0; k < n; k++) {
        const demo_subject *s = &subs[k];
        if (!s->enrolled || !s->gallery_path[0] || !s->probe_path[0])
            continue;
        char title[160];
        snprintf(title, sizeof title, "gait demo: %s, probe walk against the enrollment walk", s->id);
        char *av[14];
        int ac = 0;
        av[ac++] = "report";
        if (normative && normative[0]) {
            av[ac++] = "--normative";
            av[ac++] = (char *)normative;
        }
        av[ac++] = "--baseline";
        av[ac++] = (char *)s->gallery_path;
        av[ac++] = "--title";
        av[ac++] = title;
        av[ac++] = "--out";
        av[ac++] = (char *)out;
        av[ac++] = "--quiet"; /* stdout is the demo's table or JSON */
        av[ac++] = (char *)s->probe_path;
        av[ac] = NULL;
        int rc = gait_cmd_report(ac, av);
        if (rc != GAIT_EXIT_OK)
            fprintf(stderr, "gait demo: the report of %s failed (exit %d)\n", s->id, rc);
        else if (!json)
            printf("Report of %s's walk: %s\n", s->id, out);
        return;
    }
    fprintf(stderr, "gait demo: no enrolled walker with a probe walk to report\n");
}

int gait_cmd_demo(int argc, char **argv)
{
    const char *cmd = "demo";
    gc_opts o;
    gc_opts_default(&o);
    o.domain = DEMO_DOMAIN;
    o.timeout_s = 20;
    const char *data_opt = NULL, *gaitd_opt = NULL, *report_opt = NULL;
    int synthetic = 0, builtin = 0;
    long max_subjects = 0;
    double rate = 1.0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int c = gc_parse_common(&o, argc, argv, &i, cmd);
        if (c < 0)
            return GAIT_EXIT_USAGE;
        if (c)
            continue;
        int has_val = i + 1 < argc;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            demo_help(stdout);
            return GAIT_EXIT_OK;
        } else if (!strcmp(a, "--data") && has_val) {
            data_opt = argv[++i];
        } else if (!strcmp(a, "--gaitd") && has_val) {
            gaitd_opt = argv[++i];
        } else if (!strcmp(a, "--synthetic")) {
            synthetic = 1;
        } else if (!strcmp(a, "--builtin")) {
            synthetic = builtin = 1;
        } else if (!strcmp(a, "--keep")) {
            demo_keep = 1;
        } else if (!strcmp(a, "--report") && has_val) {
            report_opt = argv[++i];
        } else if (!strcmp(a, "--subjects") && has_val) {
            if (gc_parse_long(argv[++i], 1, DEMO_MAX, &max_subjects, "--subjects", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--rate") && has_val) {
            if (gc_parse_double(argv[++i], 0.1, 100, &rate, "--rate", cmd))
                return GAIT_EXIT_USAGE;
        } else {
            fprintf(stderr, "gait %s: unknown option or missing value: %s\n", cmd, a);
            return GAIT_EXIT_USAGE;
        }
    }
    double t_start = gc_now();
    if (gc_check_dds_config(1, cmd) != 0)
        return GAIT_EXIT_FAIL;
    char gaitd[PATH_MAX] = "";
    if (find_gaitd(gaitd_opt, gaitd, sizeof gaitd) != 0) {
        fprintf(stderr,
                "gait demo: the gaitd binary was not found (%s); build it (ninja -C build) or\n"
                "  point GAITD at it\n",
                gaitd[0] ? gaitd : "../daemon/gaitd");
        return GAIT_EXIT_FAIL;
    }

    const char *tmp = getenv("TMPDIR");
    snprintf(demo_dir, sizeof demo_dir, "%s/gait-demo-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(demo_dir)) {
        fprintf(stderr, "gait demo: mkdtemp: %s\n", strerror(errno));
        return GAIT_EXIT_FAIL;
    }
    atexit(demo_cleanup);
    signal(SIGINT, demo_on_signal);
    signal(SIGTERM, demo_on_signal);
    signal(SIGHUP, demo_on_signal);
    signal(SIGPIPE, SIG_IGN); /* a closed pipe on stdout/stderr must not skip the cleanup */

    /* population */
    demo_subject *subs = calloc(DEMO_MAX, sizeof *subs);
    if (!subs)
        return GAIT_EXIT_FAIL;
    int n = 0;
    char data_dir[PATH_MAX] = "";
    const char *gd = getenv("GAIT_DATA");
    if (data_opt)
        snprintf(data_dir, sizeof data_dir, "%s", data_opt);
    else if (gd && *gd)
        snprintf(data_dir, sizeof data_dir, "%s/kinect-ucalgary", gd);
    const char *population = "kinect-ucalgary (Run1 enrolled, Run2 probes)";
    struct stat sb;
    if (!synthetic && data_dir[0] && stat(data_dir, &sb) == 0 && S_ISDIR(sb.st_mode)) {
        if (load_kinect(data_dir, subs, max_subjects ? (int)max_subjects : DEMO_MAX, &n) != 0)
            n = 0;
    }
    if (n == 0) {
        if (!synthetic)
            fprintf(stderr, "gait demo: no real data (GAIT_DATA unset or without kinect-ucalgary)\n");
        /* the simulator's population (`gait synth`), else the built-in
         * kinematic walkers */
        n = max_subjects ? (int)max_subjects : 12;
        population = "simulated population (gait synth: MPC 7-link model; first half of each "
                     "walk enrolled, second half probed)";
        int simulated = !builtin && load_simulated(subs, n, demo_dir) == 0;
        if (!simulated)
            population = "BUILT-IN SYNTHETIC FALLBACK walkers (not real data, not the simulator)";
        if (!simulated && load_synthetic(subs, n) != 0) {
            fprintf(stderr, "gait demo: cannot make the synthetic walkers\n");
            free(subs);
            return GAIT_EXIT_FAIL;
        }
    }
    fprintf(stderr, "gait demo: population: %s, %d subjects\n", population, n);
    mark_duplicates(subs, n);

    /* gaitd */
    int notify_fd = -1;
    double t_gaitd = gc_now();
    fprintf(stderr, "gait demo: starting %s on domain %d (state in %s, DDS %s)\n", gaitd,
            o.domain, demo_dir, getenv("CYCLONEDDS_URI"));
    /* Deviation scores need a normative reference. The published table
     * (GAIT_DATA/normative, Schwartz 2008) is for marker-based 3D labs: a
     * Kinect or the simulator measures the joints with offsets of its own,
     * so the demo builds one from its enrolled (healthy) walks, as a lab
     * would from its own healthy walkers (`gait normative`); the table only
     * when that fails. */
    char normative[PATH_MAX + 64] = "";
    {
        gn_builder nb;
        memset(&nb, 0, sizeof nb);
        for (int k = 0; k < n; k++)
            if (subs[k].gallery && subs[k].same_as < 0)
                gn_add_trial(&nb, subs[k].gallery, subs[k].gallery_until_s, subs[k].gallery_path);
        snprintf(normative, sizeof normative, "%.*s/normative.json", PATH_MAX, demo_dir);
        gait_normative ref;
        if (gn_write(&nb, "Free", normative, &ref) == 0) {
            fprintf(stderr, "gait demo: deviation reference: %zu strides of the enrolled walks "
                            "(%zu refused)\n", nb.n, nb.n_refused);
        } else {
            normative[0] = 0;
            if (gd && *gd) {
                snprintf(normative, sizeof normative, "%s/normative/Schwartz2008.json", gd);
                if (access(normative, R_OK) != 0)
                    normative[0] = 0;
            }
        }
        gn_free(&nb);
    }
    /* faster than real time, a 100 Hz walk arrives at rate x 100 frames/s:
     * above gaitd's default flood limit (250) it would be cut */
    double mfr = fmin(2000.0, fmax(250.0, 125.0 * rate));
    if (start_gaitd(gaitd, o.domain, demo_dir, normative[0] ? normative : NULL, mfr,
                    &notify_fd) != 0) {
        fprintf(stderr, "gait demo: cannot start gaitd: %s\n", strerror(errno));
        free(subs);
        return GAIT_EXIT_FAIL;
    }
    int rc = GAIT_EXIT_FAIL;
    gc_ctx ctx;
    memset(&ctx, 0, sizeof ctx);
    if (gc_open(&ctx, &o, cmd) != 0)
        goto out;
    if (wait_ready(&ctx, notify_fd, o.timeout_s) != 0) {
        fprintf(stderr, "gait demo: gaitd did not become ready within %g s\n", o.timeout_s);
        dump_log();
        goto out;
    }
    fprintf(stderr, "gait demo: gaitd ready after %.1f s (pid %d)\n", gc_now() - t_gaitd,
            (int)demo_gaitd_pid);

    /* enrollment */
    fprintf(stderr, "gait demo: enrolling %d subjects from their strides\n", n);
    if (enroll_all(&ctx, subs, n, o.timeout_s, o.quiet) != GAIT_EXIT_OK) {
        fprintf(stderr, "gait demo: enrollment failed\n");
        dump_log();
        goto out;
    }

    /* probes: live streams */
    dds_entity_t tr = gc_topic(&ctx, &gait_v1_IdentifyResult_desc,
                               gait_proto_topic_name(GAIT_TOPIC_IDENTIFY_RESULT));
    dds_entity_t rd = tr < 0 ? tr : gc_reader(&ctx, tr, GC_QOS_RESULT);
    gc_frames *frames = calloc((size_t)n, sizeof *frames);
    gr_stream *streams = calloc((size_t)n, sizeof *streams);
    size_t ns = 0;
    if (rd < 0 || !frames || !streams)
        goto out_probe;
    int *stream_subject = calloc((size_t)n, sizeof *stream_subject);
    if (!stream_subject)
        goto out_probe;
    for (int k = 0; k < n; k++) {
        if (!subs[k].probe)
            continue;
        if (gc_frames_from_trial(subs[k].probe, NULL, &frames[ns], cmd, subs[k].probe_path) != 0)
            continue;
        if (subs[k].probe_from_s > 0) {
            size_t from = (size_t)(subs[k].probe_from_s * frames[ns].rate_hz);
            gc_frames *f = &frames[ns];
            if (from < f->n_frames) {
                memmove(f->xyz, f->xyz + from * gait_v1_JOINT_COUNT * 3,
                        (f->n_frames - from) * gait_v1_JOINT_COUNT * 3 * sizeof(double));
                f->n_frames -= from;
            }
        }
        snprintf(streams[ns].id, sizeof streams[ns].id, "demo/%s", subs[k].id);
        streams[ns].src = &frames[ns];
        stream_subject[ns] = k;
        ns++;
    }
    fprintf(stderr, "gait demo: replaying %zu probe walks as live streams (x%.1f)\n", ns, rate);
    gr_opts ro = { .speed = rate, .loops = 1, .stagger_s = 0, .linger_s = 0.3, .dispose = 1,
                   .progress = gc_progress_enabled(&o) };
    gr_stats st;
    int prc = gr_run(&ctx, streams, ns, &ro, NULL, NULL, &st);
    if (prc != GAIT_EXIT_OK) {
        fprintf(stderr, "gait demo: replay failed\n");
        free(stream_subject);
        goto out_probe;
    }
    /* results: wait until every probe stream has produced its final
     * results (a quiet period) or the deadline */
    double t_end = gc_now() + o.timeout_s, last_change = gc_now();
    int last_total = -1;
    while (gc_now() < t_end) {
        collect_results(rd, subs, n, o.json > 1 ? 2 : 0);
        int total = 0;
        for (int k = 0; k < n; k++)
            total += subs[k].n_results;
        if (total != last_total) {
            last_total = total;
            last_change = gc_now();
        }
        if (total > 0 && gc_now() - last_change > 3.0)
            break;
        gc_sleep(0.2);
    }
    free(stream_subject);

    /* table. The open-set answer is judged against who is enrolled: for a
     * walker not in the gallery "unknown" is the right answer; a walk whose
     * recording is an enrolled subject's (the dataset repeats sub4 as sub10)
     * is expected to match that subject. */
    int n_probe = 0, n_answered = 0;
    int e_probe = 0, e_rank1 = 0, e_accept = 0, e_reject = 0, e_wrong = 0;
    int u_probe = 0, u_reject = 0, u_false = 0, n_same = 0, n_refused = 0;
    if (!o.json) {
        printf("\n%s\n", population);
        printf("%-12s %-8s %-9s %-8s %6s %8s %6s %6s %6s  %s\n", "STREAM", "TRUE", "DECISION",
               "RANK-1", "SCORE", "MATCH/N", "GPS", "GDI", "OWN", "MOST DEVIATING (mean z)");
    }
    for (int k = 0; k < n; k++) {
        demo_subject *s = &subs[k];
        if (!s->probe)
            continue;
        n_probe++;
        /* the stream's answer is gaitd's latest, fused over its last
         * strides; MATCH/N counts the strides matched on their own */
        int answered_stream = s->n_results > 0 && s->last_decision != gait_v1_DECISION_REJECTED;
        const char *best = answered_stream && s->last_id[0] ? s->last_id : "-";
        double score = answered_stream ? s->last_score : NAN;
        int matched = answered_stream && s->last_decision == gait_v1_DECISION_MATCH;
        const char *decision = s->n_results == 0  ? "no-result"
                               : !answered_stream ? "rejected"
                               : matched          ? "match"
                                                  : "unknown";
        const char *expect = s->enrolled ? s->id : s->same_as >= 0 ? subs[s->same_as].id : NULL;
        int rank1 = best[0] != '-' && expect && !strcmp(best, expect);
        int correct = matched && rank1;
        char note[160] = "";
        if (s->n_results)
            n_answered++;
        if (s->n_results && !answered_stream) {
            n_refused++;
            snprintf(note, sizeof note, "  <- its strides refused (%s)",
                     gc_reason_name(s->reject_reason));
        } else if (s->enrolled) {
            e_probe++;
            e_rank1 += rank1;
            e_accept += correct;
            e_wrong += matched && !rank1;
            e_reject += !matched;
            if (matched && !rank1)
                snprintf(note, sizeof note, "  <- wrong match");
            else if (!matched)
                snprintf(note, sizeof note, "  <- not recognised%s",
                         rank1 ? "" : ", rank-1 wrong");
        } else if (s->same_as >= 0) {
            n_same++;
            snprintf(note, sizeof note, "  (not enrolled: same recording as %s%s)",
                     subs[s->same_as].id, correct ? ", matched it" : "");
        } else {
            u_probe++;
            u_reject += !matched;
            u_false += matched;
            snprintf(note, sizeof note, "  (not enrolled: %s)",
                     matched ? "false match" : "unknown is right");
        }
        int wc = -1, wsd = 0;
        double wz = -INFINITY;
        for (int c = 0; c < 8; c++)
            for (int sd = 0; sd < 3; sd++)
                if (s->dev_n[c][sd] && s->dev_z[c][sd] / s->dev_n[c][sd] > wz) {
                    wz = s->dev_z[c][sd] / s->dev_n[c][sd];
                    wc = c;
                    wsd = sd;
                }
        char dev[48] = "-";
        if (wc >= 0)
            snprintf(dev, sizeof dev, "%s %s (%.1f)", gc_channel_name(wc), gc_side_name(wsd), wz);
        double gps = s->n_gps ? s->gps_sum / s->n_gps : NAN;
        double gdi = s->n_gdi ? s->gdi_sum / s->n_gdi : NAN;
        double own = s->n_own ? s->own_sum / s->n_own : NAN;
        if (o.json) {
            printf("{\"stream\":\"demo/%s\",\"true_subject\":\"%s\",\"enrolled\":%s,"
                   "\"decision\":\"%s\",\"rank1\":\"%s\",\"rank1_correct\":%s,\"recognised\":%s,"
                   "\"strides\":%d,\"strides_match\":%d,\"strides_refused\":%d,",
                   s->id, s->id, s->enrolled ? "true" : "false", decision, best,
                   rank1 ? "true" : "false", correct ? "true" : "false", s->n_results,
                   s->n_match, s->n_rejected);
            printf(isfinite(score) ? "\"score\":%.3f," : "\"score\":null,", score);
            printf(isfinite(gps) ? "\"gps_deg\":%.2f," : "\"gps_deg\":null,", gps);
            printf(isfinite(gdi) ? "\"gdi\":%.1f," : "\"gdi\":null,", gdi);
            printf(isfinite(own) ? "\"gps_own_deg\":%.2f," : "\"gps_own_deg\":null,", own);
            printf("\"most_deviating\":\"%s\"}\n", dev);
        } else {
            char mn[16];
            snprintf(mn, sizeof mn, "%d/%d", s->n_match, s->n_results);
            char os[16] = "-";
            if (isfinite(own))
                snprintf(os, sizeof os, "%.1f", own);
            printf("demo/%-7s %-8s %-9s %-8s %6.3f %8s %6.1f %6.1f %6s  %s%s\n", s->id, s->id,
                   decision, best, score, mn, gps, gdi, os, dev, note);
        }
    }
    double elapsed = gc_now() - t_start;
    if (o.json)
        printf("{\"summary\":true,\"population\":\"%s\",\"subjects\":%d,\"probes\":%d,"
               "\"answered\":%d,\"enrolled_probes\":%d,\"rank1_correct\":%d,"
               "\"correct_accepts\":%d,\"false_rejects\":%d,\"wrong_matches\":%d,"
               "\"unenrolled_probes\":%d,\"correct_rejects\":%d,\"false_matches\":%d,"
               "\"refused_walks\":%d,\"frames_sent\":%llu,\"elapsed_s\":%.1f}\n",
               population, n, n_probe, n_answered, e_probe, e_rank1, e_accept, e_reject, e_wrong,
               u_probe, u_reject, u_false, n_refused, (unsigned long long)st.frames_sent,
               elapsed);
    else {
        printf("\n%d probe walks (%llu frames replayed live, %.1f s), %d answered.\n", n_probe,
               (unsigned long long)st.frames_sent, elapsed, n_answered);
        printf("Enrolled walkers (%d): rank-1 candidate right for %d; open-set decision at\n"
               "gaitd's threshold (target FMR 1 %%): %d recognised, %d not recognised, %d wrong match.\n",
               e_probe, e_rank1, e_accept, e_reject, e_wrong);
        if (u_probe || n_same)
            printf("Walkers not enrolled (%d): %d answered unknown (right), %d false match%s.\n",
                   u_probe + n_same, u_reject, u_false,
                   n_same ? "; a repeated recording is expected to match its original" : "");
        if (n_refused)
            printf("%d walk%s with every stride refused by gaitd's quality checks.\n", n_refused,
                   n_refused == 1 ? "" : "s");
        printf("GPS: sagittal gait profile score (deg), GDI: 100 = normal; OWN: the profile score\n"
               "against the recognised walker's own enrolled strides (deg); MOST DEVIATING: the\n"
               "joint and side with the largest mean z against the normative reference (built\n"
               "from the enrolled walks: the people are their own healthy cohort here)\n");
    }
    fflush(stdout);
    if (report_opt)
        demo_report(subs, n, normative, report_opt, o.json);
    rc = n_answered > 0 ? GAIT_EXIT_OK : GAIT_EXIT_FAIL;
    if (rc != GAIT_EXIT_OK) {
        fprintf(stderr, "gait demo: gaitd published no result for the probes\n");
        dump_log();
    }
out_probe:
    for (size_t i = 0; i < ns; i++)
        gc_frames_free(&frames[i]);
    free(frames);
    free(streams);
out:
    gc_close(&ctx);
    if (notify_fd >= 0)
        close(notify_fd);
    if (demo_gaitd_pid > 0) {
        double el = 0;
        int ex = 0;
        int s = stop_gaitd(&el, &ex);
        fprintf(stderr, "gait demo: gaitd stopped (SIGTERM) in %.2f s, exit status %d\n", el, ex);
        if (s != 0 || ex != 0) {
            if (rc == GAIT_EXIT_OK)
                dump_log();
            rc = GAIT_EXIT_FAIL;
        }
    }
    for (int k = 0; k < n; k++) {
        gait_trial_free(subs[k].gallery);
        gait_trial_free(subs[k].probe);
    }
    free(subs);
    if (demo_keep)
        fprintf(stderr, "gait demo: state kept in %s\n", demo_dir);
    demo_cleanup();
    return rc;
}
