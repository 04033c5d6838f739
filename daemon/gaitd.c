/* gaitd: the gaitid daemon. main = options, configuration, DDS entities,
 * one waitset loop; signals only wake the loop (a signalfd thread triggers
 * a guard condition); one cleanup path. */
#include <dirent.h>
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/eventfd.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <unistd.h>

/* the serdata interface (dds_takecdr, see take_frames); Cyclone's atomics
 * header in it writes the GNU keyword asm, which strict C11 lacks */
#define asm __asm__
#include <dds/ddsi/ddsi_serdata.h>
#undef asm

#include "daemon.h"
#include "refine.h"
#include "notify.h"

#include "gait/error.h"

#ifndef GAITD_SYSCONFDIR
#define GAITD_SYSCONFDIR "/etc"
#endif
#define DEFAULT_CONFIG GAITD_SYSCONFDIR "/gaitid/gaitd.conf"

enum { EXIT_OK = 0, EXIT_FAIL = 1, EXIT_USAGE = 2 };

#define FRAME_BATCH 256
#define FRAME_BATCHES_PER_WAKE 64
#define INFO_BATCH 64
#define GD_FRAME_READER_DEPTH 256
#define REQUESTS_PER_WAKE 32

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gaitd [OPTIONS]\n"
            "\n"
            "The gaitid daemon: identifies walkers from live DDS capture streams.\n"
            "\n"
            "  -c, --config FILE      configuration file (default %s, when it exists)\n"
            "      --no-config        do not read any configuration file\n"
            "      --set KEY=VALUE    override one option (repeatable)\n"
            "      --KEY VALUE        the same, e.g. --domain-id 42 or --state-dir /tmp/g\n"
            "      --check-config [FILE]  check the configuration and exit (0 valid, 2 not)\n"
            "      --dump-config      print the configuration in effect as INI and exit\n"
            "      --backup FILE      copy the gallery store to FILE (online: while gaitd runs) and exit\n"
            "      --restore FILE     replace the gallery store with the backup FILE (gaitd stopped) and exit\n"
            "      --version          print the version and exit\n"
            "  -h, --help             this help\n"
            "\n"
            "Options (see deploy/gaitd.conf for meanings and bounds):\n",
            DEFAULT_CONFIG);
    size_t n;
    const gd_option *o = gd_config_options(&n);
    for (size_t i = 0; i < n; i++)
        fprintf(f, "  [%s] %s (default %s)\n", o[i].section, o[i].name,
                o[i].def[0] ? o[i].def : "\"\"");
    fprintf(f, "\nSignals: SIGTERM, SIGINT stop gracefully; SIGHUP rereads the configuration "
               "(log_level at once, other options at the next start, as gaitd logs). Exit codes: "
               "0 ok, 1 failure, 2 usage or invalid configuration.\n");
}

typedef struct cli {
    const char *config;
    int no_config, check, dump;
    const char *backup, *restore;
    int n_set;
    char **set_key, **set_val;
} cli;

static int parse_cli(int argc, char **argv, cli *c)
{
    memset(c, 0, sizeof *c);
    c->set_key = calloc((size_t) argc, sizeof *c->set_key);
    c->set_val = calloc((size_t) argc, sizeof *c->set_val);
    if (!c->set_key || !c->set_val)
        return -1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            usage(stdout);
            return 1;
        }
        if (!strcmp(a, "--version")) {
            printf("gaitd %s (interface gait::v1, store schema %d)\n", gait_version(),
                   GD_STORE_SCHEMA_VERSION);
            return 1;
        }
        if (!strcmp(a, "-c") || !strcmp(a, "--config")) {
            if (++i >= argc) {
                fprintf(stderr, "gaitd: %s needs a file\n", a);
                return -1;
            }
            c->config = argv[i];
        } else if (!strncmp(a, "--config=", 9)) {
            c->config = a + 9;
        } else if (!strcmp(a, "--no-config")) {
            c->no_config = 1;
        } else if (!strcmp(a, "--check-config")) {
            c->check = 1;
            if (i + 1 < argc && argv[i + 1][0] != '-')
                c->config = argv[++i];
        } else if (!strcmp(a, "--dump-config")) {
            c->dump = 1;
        } else if (!strcmp(a, "--backup") || !strcmp(a, "--restore")) {
            if (++i >= argc) {
                fprintf(stderr, "gaitd: %s needs a file\n", a);
                return -1;
            }
            if (!strcmp(a, "--backup"))
                c->backup = argv[i];
            else
                c->restore = argv[i];
        } else if (!strcmp(a, "--set")) {
            if (++i >= argc || !strchr(argv[i], '=')) {
                fprintf(stderr, "gaitd: --set needs KEY=VALUE\n");
                return -1;
            }
            char *eq = strchr(argv[i], '=');
            *eq = '\0';
            c->set_key[c->n_set] = argv[i];
            c->set_val[c->n_set++] = eq + 1;
        } else if (!strncmp(a, "--", 2) && a[2]) {
            /* --key value or --key=value, '-' and '_' alike */
            static char keys[64][64];
            if (c->n_set >= 64) {
                fprintf(stderr, "gaitd: too many options\n");
                return -1;
            }
            char *k = keys[c->n_set];
            snprintf(k, 64, "%s", a + 2);
            char *eq = strchr(k, '=');
            const char *val = NULL;
            if (eq) {
                *eq = '\0';
                val = strchr(a, '=') + 1;
            }
            for (char *p = k; *p; p++)
                if (*p == '-')
                    *p = '_';
            if (!gd_config_find(k)) {
                fprintf(stderr, "gaitd: unknown option '%s' (see --help)\n", a);
                return -1;
            }
            if (!val) {
                if (++i >= argc) {
                    fprintf(stderr, "gaitd: %s needs a value\n", a);
                    return -1;
                }
                val = argv[i];
            }
            c->set_key[c->n_set] = k;
            c->set_val[c->n_set++] = (char *) val;
        } else {
            fprintf(stderr, "gaitd: unexpected argument '%s' (see --help)\n", a);
            return -1;
        }
    }
    return 0;
}

static int build_config(const cli *c, gd_config *cfg, const char **used_file)
{
    char msg[512];
    gd_config_default(cfg);
    *used_file = NULL;
    /* systemd's StateDirectory= replaces the default state_dir (a file or
     * an override still wins) */
    const char *sd = getenv("STATE_DIRECTORY");
    if (sd && sd[0] && !c->dump) {
        char first[GD_PATH_MAX];
        snprintf(first, sizeof first, "%s", sd);
        char *colon = strchr(first, ':');
        if (colon)
            *colon = '\0';
        if (gd_config_set(cfg, "state_dir", first, msg, sizeof msg))
            fprintf(stderr, "gaitd: STATE_DIRECTORY ignored: %s\n", msg);
    }
    const char *file = c->config;
    if (!file && !c->no_config && access(DEFAULT_CONFIG, F_OK) == 0)
        file = DEFAULT_CONFIG;
    if (c->no_config && c->config) {
        fprintf(stderr, "gaitd: --no-config and a configuration file given\n");
        return -1;
    }
    if (file) {
        if (gd_config_load(cfg, file, msg, sizeof msg)) {
            fprintf(stderr, "gaitd: %s\n", msg);
            return -1;
        }
        *used_file = file;
    }
    for (int i = 0; i < c->n_set; i++)
        if (gd_config_set(cfg, c->set_key[i], c->set_val[i], msg, sizeof msg)) {
            fprintf(stderr, "gaitd: %s\n", msg);
            return -1;
        }
    if (gd_config_validate(cfg, msg, sizeof msg)) {
        fprintf(stderr, "gaitd: %s\n", msg);
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------ signals */

typedef struct sigctx {
    int sfd, efd;
    dds_entity_t guard;
    atomic_int *stop, *reload;
    pthread_t thread;
} sigctx;

static void *signal_thread(void *arg)
{
    sigctx *s = arg;
    struct pollfd p[2] = { { s->sfd, POLLIN, 0 }, { s->efd, POLLIN, 0 } };
    for (;;) {
        if (poll(p, 2, -1) < 0) {
            if (errno == EINTR)
                continue;
            break;
        }
        if (p[1].revents)
            break;
        if (p[0].revents & POLLIN) {
            struct signalfd_siginfo si;
            if (read(s->sfd, &si, sizeof si) != (ssize_t) sizeof si)
                continue;
            if (si.ssi_signo == SIGTERM || si.ssi_signo == SIGINT) {
                atomic_store(s->stop, (int) si.ssi_signo);
                dds_set_guardcondition(s->guard, true);
            } else if (si.ssi_signo == SIGHUP) {
                atomic_store(s->reload, 1);
                dds_set_guardcondition(s->guard, true);
            }
        }
    }
    return NULL;
}

/* ------------------------------------------------------------ DDS */

/* Cyclone's receive threads (recv, recvUC, recvMC) and its event thread
 * (tev: it sends the acknowledgements) above the workers; they exist once
 * the participant does. A receive thread that waits for a CPU lets the
 * socket buffer overflow, and late acknowledgements fill the writer's
 * history: a reliable stream then spends its retransmissions, or loses
 * frames for good once the writer's history moved on; a worker that waits
 * only delays a result. A thread's nice value is its own on Linux.
 * Without the right to lower it, the threads stay as they are (said
 * once). */
static int is_receive_thread(const char *comm)
{
    static const char *const names[] = { "recv", "recvUC", "recvMC", "tev" };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (!strcmp(comm, names[i]))
            return 1;
    return 0;
}

static void receive_threads_nice(long nice)
{
    DIR *dir = opendir("/proc/self/task");
    if (!dir)
        return;
    int set = 0, denied = 0;
    struct dirent *e;
    while ((e = readdir(dir))) {
        char path[300], comm[32] = "";
        if (e->d_name[0] == '.')
            continue;
        snprintf(path, sizeof path, "/proc/self/task/%s/comm", e->d_name);
        FILE *f = fopen(path, "r");
        if (!f)
            continue;
        if (!fgets(comm, sizeof comm, f))
            comm[0] = 0;
        fclose(f);
        comm[strcspn(comm, "\n")] = 0;
        if (!is_receive_thread(comm))
            continue;
        if (setpriority(PRIO_PROCESS, (id_t) atol(e->d_name), (int) nice) == 0)
            set++;
        else
            denied++;
    }
    closedir(dir);
    if (denied)
        gd_log(GD_LOG_NOTICE, "DDS receive threads: nice %ld not permitted (%d of %d threads; "
                              "CAP_SYS_NICE or LimitNICE=%ld allows it): left at the process's",
               nice, denied, set + denied, nice);
    else if (set)
        gd_log(GD_LOG_DEBUG, "DDS receive threads: %d at nice %ld", set, nice);
}

/* What a refusal by DDS Security means for gaitd: Cyclone says only
 * "Not Allowed By Security". */
static const char *security_hint(dds_return_t rc)
{
    return rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY
               ? " (the DDS Security permissions of gaitd's identity do not grant it: "
                 "it needs role gaitd, deploy/security/gait-security-kit)"
               : "";
}

static int make_entities(gd_daemon *d)
{
    d->pp = dds_create_participant((dds_domainid_t) d->cfg.domain_id, NULL, NULL);
    if (d->pp < 0) {
        /* Cyclone prints the cause itself (to stderr, the journal) */
        gd_log(GD_LOG_ERR, "DDS participant on domain %ld: %s (the cause is in Cyclone DDS's "
                           "message before this: its configuration, CYCLONEDDS_URI, or with DDS "
                           "Security a file it could not read or verify)",
               d->cfg.domain_id, dds_strretcode(d->pp));
        return GAIT_EIO;
    }
    receive_threads_nice(d->cfg.receive_nice);
    for (int t = 0; t < GAIT_TOPIC_COUNT; t++) {
        d->topic[t] = dds_create_topic(d->pp, gait_proto_topic_desc((gait_proto_topic) t),
                                       gait_proto_topic_name((gait_proto_topic) t), NULL, NULL);
        if (d->topic[t] == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY && t == GAIT_TOPIC_GALLERY_DELETE) {
            /* an identity made by an older kit: served without it */
            gd_log(GD_LOG_WARNING, "topic %s: gaitd's DDS Security permissions do not include "
                                   "it: deletions only through GalleryQuery (gallery_query_delete); "
                                   "a gaitd identity from gait-security-kit add ... gaitd has it",
                   gait_proto_topic_name((gait_proto_topic) t));
            d->topic[t] = 0;
            continue;
        }
        if (d->topic[t] < 0) {
            gd_log(GD_LOG_ERR, "topic %s: %s%s", gait_proto_topic_name((gait_proto_topic) t),
                   dds_strretcode(d->topic[t]), security_hint(d->topic[t]));
            return GAIT_EIO;
        }
    }
    /* Does DDS Security's access control guard the domain? A topic no
     * permissions grant (the kit's governance access-controls every
     * topic) is refused under it and created without it: the state goes
     * into DaemonStatus, so that a site can check from any client that
     * gaitd runs secured. */
    {
        dds_entity_t probe = dds_create_topic(d->pp, &gait_v1_DaemonStatus_desc,
                                              "gait/v1/SecurityProbe", NULL, NULL);
        d->security = probe == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY ? gait_v1_SECURITY_ACCESS_CONTROLLED
                      : probe > 0                                  ? gait_v1_SECURITY_OPEN
                                                                   : gait_v1_SECURITY_UNKNOWN;
        if (probe > 0)
            dds_delete(probe);
        gd_log(GD_LOG_NOTICE, "DDS Security: %s",
               d->security == gait_v1_SECURITY_ACCESS_CONTROLLED
                   ? "access control on (topics not granted by gaitd's permissions are refused)"
               : d->security == gait_v1_SECURITY_OPEN
                   ? "off: any participant on the domain may read the frames and results and "
                     "send requests (deploy/security for a shared network)"
                   : "unknown");
    }
    static const gait_proto_topic readers[] = { GAIT_TOPIC_FRAME, GAIT_TOPIC_STREAM_INFO,
                                                GAIT_TOPIC_ENROLL_REQUEST,
                                                GAIT_TOPIC_IDENTIFY_REQUEST,
                                                GAIT_TOPIC_GALLERY_QUERY,
                                                GAIT_TOPIC_GALLERY_DELETE };
    static const gait_proto_topic writers[] = { GAIT_TOPIC_IDENTIFY_RESULT, GAIT_TOPIC_ENROLL_REPLY,
                                                GAIT_TOPIC_IDENTIFY_REPLY, GAIT_TOPIC_GALLERY_REPLY,
                                                GAIT_TOPIC_DAEMON_STATUS };
    d->waitset = dds_create_waitset(d->pp);
    d->guard = dds_create_guardcondition(d->pp);
    if (d->waitset < 0 || d->guard < 0 || dds_waitset_attach(d->waitset, d->guard, 0) < 0) {
        gd_log(GD_LOG_ERR, "DDS waitset: failed");
        return GAIT_EIO;
    }
    for (size_t i = 0; i < sizeof readers / sizeof readers[0]; i++) {
        gait_proto_topic t = readers[i];
        if (!d->topic[t])
            continue; /* not permitted (above) */
        dds_qos_t *q = gait_proto_qos(t, GAIT_ROLE_READER);
        if (t == GAIT_TOPIC_FRAME) {
            /* a deeper history than the writers' 64 (a reader's history is
             * its own): 2.5 s at 100 Hz absorb a burst, or a moment when
             * the main thread does not get the CPU, without a gap */
            int32_t inst = (int32_t) d->cfg.max_streams + 16;
            dds_qset_history(q, DDS_HISTORY_KEEP_LAST, GD_FRAME_READER_DEPTH);
            dds_qset_resource_limits(q, inst * GD_FRAME_READER_DEPTH, inst, GD_FRAME_READER_DEPTH);
        } else if (t != GAIT_TOPIC_STREAM_INFO) {
            int32_t inst = (int32_t) d->cfg.max_clients;
            dds_qset_resource_limits(q, inst * GAIT_PROTO_REQUEST_PER_CLIENT, inst,
                                     GAIT_PROTO_REQUEST_PER_CLIENT);
        } else {
            int32_t inst = (int32_t) d->cfg.max_streams * 4;
            dds_qset_resource_limits(q, inst, inst, 1);
        }
        d->reader[t] = dds_create_reader(d->pp, d->topic[t], q, NULL);
        dds_delete_qos(q);
        if (d->reader[t] < 0) {
            gd_log(GD_LOG_ERR, "reader %s: %s%s", gait_proto_topic_name(t),
                   dds_strretcode(d->reader[t]), security_hint(d->reader[t]));
            return GAIT_EIO;
        }
        dds_entity_t rc = dds_create_readcondition(d->reader[t], DDS_ANY_STATE);
        if (rc < 0 || dds_waitset_attach(d->waitset, rc, (dds_attach_t) t) < 0) {
            gd_log(GD_LOG_ERR, "read condition %s: failed", gait_proto_topic_name(t));
            return GAIT_EIO;
        }
    }
    for (size_t i = 0; i < sizeof writers / sizeof writers[0]; i++) {
        gait_proto_topic t = writers[i];
        dds_qos_t *q = gait_proto_qos(t, GAIT_ROLE_WRITER);
        d->writer[t] = dds_create_writer(d->pp, d->topic[t], q, NULL);
        dds_delete_qos(q);
        if (d->writer[t] < 0) {
            gd_log(GD_LOG_ERR, "writer %s: %s%s", gait_proto_topic_name(t),
                   dds_strretcode(d->writer[t]), security_hint(d->writer[t]));
            return GAIT_EIO;
        }
    }
    return 0;
}

static void take_stream_infos(gd_daemon *d)
{
    void *buf[INFO_BATCH] = { NULL };
    dds_sample_info_t si[INFO_BATCH];
    for (;;) {
        memset(buf, 0, sizeof buf);
        int n = dds_take(d->reader[GAIT_TOPIC_STREAM_INFO], buf, si, INFO_BATCH, INFO_BATCH);
        if (n <= 0)
            return;
        for (int i = 0; i < n; i++) {
            /* A disposal (dds_dispose: an invalid sample; dds_writedispose:
             * a valid one whose instance is already NOT_ALIVE_DISPOSED) or
             * the last writer gone (NOT_ALIVE_NO_WRITERS) ends the stream;
             * its content is not a StreamInfo to check: only the key
             * counts. */
            if (si[i].instance_state != DDS_IST_ALIVE)
                gd_streams_on_info(d, buf[i], 0);
            else if (si[i].valid_data)
                gd_streams_on_info(d, buf[i], 1);
        }
        dds_return_loan(d->reader[GAIT_TOPIC_STREAM_INFO], buf, n);
        if (n < INFO_BATCH)
            return;
    }
}

/* The Frame sample owned by the main thread, its sequences at their
 * bounds: take_frames deserialises each frame into it and the joint and
 * force buffers are reused (a loan would allocate and free both sequences
 * of every frame). */
static int frame_buf_init(gd_daemon *d)
{
    gait_v1_Frame *f = d->frame = calloc(1, sizeof *d->frame);
    if (!f)
        return GAIT_ENOMEM;
    f->joints._buffer = dds_alloc(gait_v1_JOINT_COUNT * sizeof *f->joints._buffer);
    f->joints._maximum = gait_v1_JOINT_COUNT;
    f->joints._release = true;
    f->forces._buffer = dds_alloc(gait_v1_FOOT_COUNT * sizeof *f->forces._buffer);
    f->forces._maximum = gait_v1_FOOT_COUNT;
    f->forces._release = true;
    return f->joints._buffer && f->forces._buffer ? 0 : GAIT_ENOMEM;
}

static void frame_buf_fini(gd_daemon *d)
{
    if (!d->frame)
        return;
    dds_sample_free(d->frame, &gait_v1_Frame_desc, DDS_FREE_CONTENTS);
    free(d->frame);
    d->frame = NULL;
}

/* Frames are taken as serialised samples (dds_takecdr) and deserialised
 * here, after the reader's lock is released: dds_take deserialises under
 * the lock that Cyclone's receive thread needs for every sample it
 * delivers, and at hundreds of streams the two threads then spent more
 * time waking each other (futex calls) than deserialising. */
/* 1 when the reader was emptied, 0 when FRAME_BATCHES_PER_WAKE batches
 * were taken and more may be waiting (the next wake takes them) */
static int take_frames(gd_daemon *d)
{
    dds_sample_info_t si[FRAME_BATCH];
    struct ddsi_serdata *sd[FRAME_BATCH];
    for (int b = 0; b < FRAME_BATCHES_PER_WAKE; b++) {
        int n = dds_takecdr(d->reader[GAIT_TOPIC_FRAME], sd, FRAME_BATCH, si, DDS_ANY_STATE);
        if (n <= 0)
            return 1;
        int64_t now = gd_now_mono_ns(), now_real = gd_now_real_ns();
        for (int i = 0; i < n; i++) {
            if (si[i].valid_data) {
                /* the rate on the send time: a backlog in this reader (a
                 * stall here, a burst of retransmissions) is the sender's
                 * pace, not a flood */
                int64_t sent = gd_frame_sent_ns(now, now_real, si[i].source_timestamp);
                if (ddsi_serdata_to_sample(sd[i], d->frame, NULL, NULL))
                    gd_streams_on_frame(d, d->frame, now, sent);
                else
                    gd_counters_add(&d->counters, gait_v1_REASON_INTERNAL, 1);
            }
            ddsi_serdata_unref(sd[i]);
        }
        /* one task submission per stream and batch */
        gd_streams_flush(d);
        if (n < FRAME_BATCH)
            return 1;
    }
    return 0;
}

static int take_requests(gd_daemon *d, gait_proto_topic t)
{
    const dds_topic_descriptor_t *desc = gait_proto_topic_desc(t);
    int handled = 0;
    if (d->reader[t] <= 0)
        return 0; /* a topic gaitd's permissions do not include */
    for (int k = 0; k < REQUESTS_PER_WAKE; k++) {
        void *s = dds_alloc(desc->m_size);
        if (!s)
            return handled;
        memset(s, 0, desc->m_size);
        void *buf[1] = { s };
        dds_sample_info_t si;
        int n = dds_take(d->reader[t], buf, &si, 1, 1);
        if (n <= 0 || !si.valid_data) {
            dds_sample_free(s, desc, DDS_FREE_ALL);
            if (n <= 0)
                return handled;
            continue;
        }
        handled++;
        switch (t) {
        case GAIT_TOPIC_ENROLL_REQUEST: gd_requests_on_enroll(d, s); break;
        case GAIT_TOPIC_IDENTIFY_REQUEST: gd_requests_on_identify(d, s); break;
        case GAIT_TOPIC_GALLERY_QUERY: gd_requests_on_gallery(d, s); break;
        case GAIT_TOPIC_GALLERY_DELETE: gd_requests_on_delete(d, s); break;
        default: dds_sample_free(s, desc, DDS_FREE_ALL); break;
        }
    }
    return handled;
}

static void publish_status(gd_daemon *d, gait_v1_Health health, const char *reason)
{
    gait_v1_DaemonStatus st;
    memset(&st, 0, sizeof st);
    gait_proto_set_string(st.daemon_id, sizeof st.daemon_id, d->cfg.daemon_id);
    gait_proto_set_string(st.version, sizeof st.version, d->version);
    st.health = health;
    snprintf(st.health_reason, sizeof st.health_reason, "%s", reason);
    st.security = (gait_v1_SecurityState) d->security;
    st.started_ns = d->started_real_ns;
    st.now_ns = gd_now_real_ns();
    st.streams = (uint32_t) gd_streams_active(d);
    st.workers = (uint32_t) d->cfg.workers;
    st.queue_used = (uint32_t) (d->pool ? gd_pool_queued(d->pool) : 0);
    st.queue_capacity = (uint32_t) (d->pool ? gd_pool_capacity(d->pool) : 0);
    gd_engine_size(d->engine, &st.gallery_subjects, &st.gallery_templates, NULL);
    st.frames_received = atomic_load(&d->counters.frames_received);
    st.frames_accepted = atomic_load(&d->counters.frames_accepted);
    st.strides = atomic_load(&d->counters.strides);
    st.results_published = atomic_load(&d->counters.results);
    st.requests = atomic_load(&d->counters.requests);
    st.enrollments = atomic_load(&d->counters.enrollments);
    st.results_late = atomic_load(&d->counters.late_results);
    pthread_mutex_lock(&d->train_lock);
    st.model_generation = d->train_generation;
    st.model_pending = (uint32_t) (d->train_wanted - d->train_done);
    st.retraining = d->train_busy != 0;
    pthread_mutex_unlock(&d->train_lock);
    st.model_templates = st.gallery_templates;
    st.results_refined = gd_refiner_refined(d->refiner);
    st.refine_dropped = gd_refiner_dropped(d->refiner);
    st.results_rescored = atomic_load(&d->rescored);
    st.rescore_no_slot = atomic_load(&d->rescore_full);
    gait_v1_ReasonCount rc[gait_v1_REASONS_MAX];
    uint32_t nr = 0;
    for (unsigned r = 1; r < GD_REASON_COUNT && nr < gait_v1_REASONS_MAX; r++) {
        unsigned long long v = gd_counters_get(&d->counters, (gait_v1_Reason) r);
        if (v)
            rc[nr++] = (gait_v1_ReasonCount) { (gait_v1_Reason) r, v };
    }
    st.rejected._buffer = rc;
    st.rejected._length = nr;
    gait_v1_StreamStatus ss[gait_v1_STATUS_STREAMS_MAX];
    size_t ns = 0;
    gd_streams_status(d, ss, gait_v1_STATUS_STREAMS_MAX, &ns, gd_now_mono_ns());
    st.stream_status._buffer = ss;
    st.stream_status._length = (uint32_t) ns;
    dds_return_t w = gait_proto_write(d->writer[GAIT_TOPIC_DAEMON_STATUS], &gait_v1_DaemonStatus_desc,
                                      &st);
    if (w != DDS_RETCODE_OK)
        gd_log_limited(&d->rl_worker, GD_LOG_ERR, "DaemonStatus not written: %s", dds_strretcode(w));
}

static gait_v1_Health current_health(gd_daemon *d, char *reason, size_t cap)
{
    if (atomic_load(&d->health_store_error)) {
        snprintf(reason, cap, "gallery store errors (see the log)");
        return gait_v1_HEALTH_DEGRADED;
    }
    if (atomic_load(&d->health_store_full)) {
        snprintf(reason, cap, "gallery store full (store_max_mb or the disk): enrollments refused");
        return gait_v1_HEALTH_DEGRADED;
    }
    size_t used = gd_pool_queued(d->pool), capq = gd_pool_capacity(d->pool);
    if (used * 10 > capq * 9) {
        snprintf(reason, cap, "work queue %zu of %zu: overloaded", used, capq);
        return gait_v1_HEALTH_DEGRADED;
    }
    snprintf(reason, cap, "serving");
    return gait_v1_HEALTH_OK;
}

/* ------------------------------------------------------------ main */

static int ensure_dir(const char *path)
{
    struct stat st;
    if (stat(path, &st) == 0)
        return S_ISDIR(st.st_mode) ? 0 : GAIT_EIO;
    if (mkdir(path, 0700) == 0)
        return 0;
    return GAIT_EIO;
}

/* One gaitd per state directory: an exclusive flock on state_dir/gaitd.lock
 * (holding the owner's pid), kept until the process ends, so that it goes
 * with a kill -9 too. A second gaitd, or a restore while gaitd runs, is
 * refused with the owner named. Returns the fd, or -1 with msg. */
static int state_lock(const char *dir, char *msg, size_t cap)
{
    char path[GD_PATH_MAX + 16];
    snprintf(path, sizeof path, "%.1023s/gaitd.lock", dir);
    int fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0600);
    if (fd < 0) {
        snprintf(msg, cap, "%.400s: %s", path, strerror(errno));
        return -1;
    }
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        char pid[32] = "";
        ssize_t n = pread(fd, pid, sizeof pid - 1, 0);
        pid[n > 0 ? n : 0] = '\0';
        pid[strcspn(pid, "\n")] = '\0';
        if (e == EWOULDBLOCK)
            snprintf(msg, cap, "state directory %.400s is in use by gaitd pid %s", dir,
                     pid[0] ? pid : "?");
        else
            snprintf(msg, cap, "%.400s: flock: %s", path, strerror(e));
        close(fd);
        return -1;
    }
    char pid[32];
    int n = snprintf(pid, sizeof pid, "%ld\n", (long) getpid());
    if (ftruncate(fd, 0) != 0 || pwrite(fd, pid, (size_t) n, 0) != n) {
        snprintf(msg, cap, "%.400s: %s", path, strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

/* The gallery store's file: state_dir/store_file. */
#define STORE_PATH_MAX (GD_PATH_MAX + GD_NAME_MAX + 2)
static void store_path(const gd_config *cfg, char *path)
{
    snprintf(path, STORE_PATH_MAX, "%.1023s/%.63s", cfg->state_dir, cfg->store_file);
}

/* --backup / --restore: the store of the configuration, then exit. */
static int store_copy_cmd(const gd_config *cfg, const char *backup, const char *restore)
{
    char path[STORE_PATH_MAX], msg[2 * GD_PATH_MAX + 512];
    store_path(cfg, path);
    uint32_t ns = 0, nt = 0;
    int rc;
    if (backup) {
        rc = gd_store_backup(path, backup, &ns, &nt, msg, sizeof msg);
    } else {
        if (ensure_dir(cfg->state_dir)) {
            fprintf(stderr, "gaitd: state directory %s: %s\n", cfg->state_dir, strerror(errno));
            return EXIT_FAIL;
        }
        int lock = state_lock(cfg->state_dir, msg, sizeof msg);
        if (lock < 0) {
            fprintf(stderr, "gaitd: restore refused: %s (stop it first)\n", msg);
            return EXIT_FAIL;
        }
        rc = gd_store_restore(restore, path, &ns, &nt, msg, sizeof msg);
        close(lock);
    }
    if (rc) {
        fprintf(stderr, "gaitd: %s of %s failed: %s\n", backup ? "backup" : "restore",
                backup ? path : restore, msg);
        return EXIT_FAIL;
    }
    printf("gaitd: %s %s to %s: %u subjects, %u templates, integrity ok\n",
           backup ? "backed up" : "restored", backup ? path : restore, backup ? backup : path, ns,
           nt);
    return EXIT_OK;
}

/* SIGHUP: the configuration rebuilt from the same file and overrides.
 * log_level takes effect at once; any other change at the next start (the
 * options size threads, queues, the store and the DDS participant), and
 * gaitd says which. A configuration with errors changes nothing. */
static void reload_config(gd_daemon *d, const cli *c)
{
    static gd_config n;
    const char *file = NULL;
    if (build_config(c, &n, &file)) {
        gd_log(GD_LOG_ERR, "SIGHUP: the configuration has errors (above): nothing changed");
        return;
    }
    size_t no;
    const gd_option *o = gd_config_options(&no);
    int changed = 0;
    for (size_t i = 0; i < no; i++) {
        char a[GD_PATH_MAX + 32], b[GD_PATH_MAX + 32];
        gd_config_format(&d->cfg, &o[i], a, sizeof a);
        gd_config_format(&n, &o[i], b, sizeof b);
        if (!strcmp(a, b))
            continue;
        changed++;
        if (!strcmp(o[i].name, "log_level")) {
            gd_log_set_level(gd_log_parse_level(n.log_level));
            snprintf(d->cfg.log_level, sizeof d->cfg.log_level, "%s", n.log_level);
            gd_log(GD_LOG_NOTICE, "SIGHUP: log_level %s -> %s", a, b);
        } else {
            gd_log(GD_LOG_NOTICE, "SIGHUP: %s %s -> %s takes effect at the next start", o[i].name,
                   a, b);
        }
    }
    if (!changed)
        gd_log(GD_LOG_NOTICE, "SIGHUP: %s reread, nothing changed", file ? file : "configuration");
}

int main(int argc, char **argv)
{
    /* static: kept for SIGHUP, which rebuilds the configuration from it */
    static cli c;
    int prc = parse_cli(argc, argv, &c);
    if (prc) {
        free(c.set_key);
        free(c.set_val);
        return prc > 0 ? EXIT_OK : EXIT_USAGE;
    }
    static gd_daemon dm;
    gd_daemon *d = &dm;
    const char *file = NULL;
    if (build_config(&c, &d->cfg, &file)) {
        free(c.set_key);
        free(c.set_val);
        return EXIT_USAGE;
    }
    if (c.check) {
        printf("%s: valid\n", file ? file : "(built-in defaults)");
        return EXIT_OK;
    }
    if (c.dump) {
        gd_config_dump(&d->cfg, stdout);
        return fflush(stdout) == 0 ? EXIT_OK : EXIT_FAIL;
    }
    if (c.backup || c.restore)
        return store_copy_cmd(&d->cfg, c.backup, c.restore);

    int status = EXIT_FAIL;
    gd_log_set_journal(-1);
    gd_log_set_level(gd_log_parse_level(d->cfg.log_level));
    snprintf(d->version, sizeof d->version, "%s", gait_version());
    d->started_real_ns = gd_now_real_ns();
    gd_counters_init(&d->counters);
    atomic_init(&d->stopping, 0);
    atomic_init(&d->health_store_error, 0);
    atomic_init(&d->health_store_full, 0);
    atomic_init(&d->requests_queued, 0);
    atomic_init(&d->rescored, 0);
    atomic_init(&d->rescore_full, 0);
    pthread_mutex_init(&d->store_lock, NULL);
    pthread_mutex_init(&d->reply_lock, NULL);
    pthread_mutex_init(&d->train_lock, NULL);
    pthread_mutex_init(&d->audit_lock, NULL);
    gd_cond_init(&d->train_cv); /* timed waits on CLOCK_MONOTONIC deadlines */
    gd_ratelimit_init(&d->rl_frame, (unsigned) d->cfg.log_burst, d->cfg.log_interval_ms);
    gd_ratelimit_init(&d->rl_stream, (unsigned) d->cfg.log_burst, d->cfg.log_interval_ms);
    gd_ratelimit_init(&d->rl_request, (unsigned) d->cfg.log_burst, d->cfg.log_interval_ms);
    gd_ratelimit_init(&d->rl_worker, (unsigned) d->cfg.log_burst, d->cfg.log_interval_ms);
    gd_engine_set_fusion_strides((size_t) d->cfg.fusion_strides);
    atomic_int stop_signal, reload_signal;
    atomic_init(&stop_signal, 0);
    atomic_init(&reload_signal, 0);
    sigctx sig = { -1, -1, 0, &stop_signal, &reload_signal, 0 };
    int sig_thread = 0;

    gd_log(GD_LOG_INFO, "gaitd %s starting: domain %ld, state %s, %ld workers, config %s",
           d->version, d->cfg.domain_id, d->cfg.state_dir, d->cfg.workers,
           file ? file : "(defaults)");
    if (!getenv("CYCLONEDDS_URI"))
        gd_log(GD_LOG_WARNING, "CYCLONEDDS_URI is not set: Cyclone's defaults (multicast on the "
                               "first interface) apply");

    /* Signals: blocked in every thread (set before any thread starts) and
     * read from a signalfd by one thread that only wakes the loop. */
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGTERM);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &mask, NULL);
    signal(SIGPIPE, SIG_IGN);

    char msg[GAIT_ERROR_MSG_MAX + 256];
    char path[STORE_PATH_MAX];
    if (ensure_dir(d->cfg.state_dir)) {
        gd_log(GD_LOG_ERR, "state directory %s: %s", d->cfg.state_dir, strerror(errno));
        goto cleanup;
    }
    if (state_lock(d->cfg.state_dir, msg, sizeof msg) < 0) {
        gd_log(GD_LOG_ERR, "%s", msg);
        goto cleanup;
    }
    store_path(&d->cfg, path);
    if (gd_store_open(&d->store, path, msg, sizeof msg)) {
        gd_log(GD_LOG_ERR, "gallery store: %s", msg);
        goto cleanup;
    }
    if (gd_store_set_max_bytes(d->store, (int64_t) d->cfg.store_max_mb << 20, msg, sizeof msg)) {
        gd_log(GD_LOG_ERR, "gallery store: %s", msg);
        goto cleanup;
    }
    gd_log(GD_LOG_INFO, "gallery store %s: schema %d, integrity ok, %.1f MiB%s", path,
           gd_store_schema_version(d->store), (double) gd_store_bytes(d->store) / 1048576.0,
           d->cfg.store_max_mb ? " (capped by store_max_mb)" : "");
    gd_engine_config ec = { d->cfg.target_fmr, d->cfg.normative_file, d->cfg.normative_speed };
    if (gd_engine_create(&d->engine, &ec, msg, sizeof msg)) {
        gd_log(GD_LOG_ERR, "%s", msg);
        goto cleanup;
    }
    /* a retraining still running at SIGTERM is abandoned at once */
    gd_engine_set_cancel(d->engine, &d->stopping);
    /* Ready without training: the saved model, retrained in the background
     * when it does not cover the stored templates (after a crash). */
    {
        int lrc = gd_engine_load(d->engine, d->store, msg, sizeof msg);
        uint32_t ns = 0, nt = 0;
        gd_engine_size(d->engine, &ns, &nt, NULL);
        if (gd_trainer_start(d)) {
            gd_log(GD_LOG_ERR, "cannot start the trainer thread");
            goto cleanup;
        }
        if (gd_engine_bad_templates(d->engine))
            gd_log(GD_LOG_WARNING, "gallery: %zu stored templates of another signature version or layout "
                                   "ignored (re-enroll those subjects)",
                   gd_engine_bad_templates(d->engine));
        uint32_t stored_subjects = 0;
        char cmsg[256];
        gd_store_count(d->store, &stored_subjects, NULL, cmsg, sizeof cmsg);
        if (lrc == 0) {
            gd_log(GD_LOG_INFO, "gallery: %u subjects, %u templates, saved model loaded", ns, nt);
        } else if (stored_subjects < 2) {
            gd_log(GD_LOG_INFO, "gallery: %u subjects: no model needed yet", stored_subjects);
        } else {
            /* missing or stale is the normal case after a crash; anything
             * else (a damaged model, the store failing) is worth a warning */
            gd_log(lrc == GAIT_ENODATA ? GD_LOG_INFO : GD_LOG_WARNING,
                   "gallery: %s: retraining in the background", msg);
            gd_trainer_request(d);
        }
    }
    d->replies = calloc((size_t) d->cfg.reply_cache, sizeof *d->replies);
    if (!d->replies || gd_streams_init(d) || frame_buf_init(d)) {
        gd_log(GD_LOG_ERR, "out of memory");
        goto cleanup;
    }
    if (gd_pool_create_ex(&d->pool, (size_t) d->cfg.workers,
                          (size_t) (d->cfg.max_streams + d->cfg.request_queue + 8), "gd-worker",
                          gd_worker_init, gd_worker_fini, d)) {
        gd_log(GD_LOG_ERR, "worker pool: cannot start %ld threads", d->cfg.workers);
        goto cleanup;
    }
    /* after the pool (the fits wait for it to be idle), before the DDS
     * entities (no stride can reach a worker yet) */
    if (d->cfg.refine && gd_refiner_start(d, &d->refiner)) {
        gd_log(GD_LOG_ERR, "cannot start the refiner thread");
        goto cleanup;
    }
    if (make_entities(d))
        goto cleanup;

    sig.guard = d->guard;
    sig.sfd = signalfd(-1, &mask, SFD_CLOEXEC);
    sig.efd = eventfd(0, EFD_CLOEXEC);
    if (sig.sfd < 0 || sig.efd < 0 || pthread_create(&sig.thread, NULL, signal_thread, &sig)) {
        gd_log(GD_LOG_ERR, "signal handling: %s", strerror(errno));
        goto cleanup;
    }
    sig_thread = 1;

    int64_t period = d->cfg.status_period_ms * 1000000LL;
    int64_t wd = gd_watchdog_ns();
    int64_t now = gd_now_mono_ns();
    int64_t next_status = now, next_wd = now, next_tick = now;
    int64_t closes_since = 0; /* monotonic: the oldest stream end not yet applied */
    char hreason[128];
    uint64_t status_gen = 0;
    publish_status(d, gait_v1_HEALTH_OK, "serving");
    gd_notify("READY=1\nSTATUS=serving");
    gd_log(GD_LOG_NOTICE, "ready: serving %s on domain %ld", "gait/v1", d->cfg.domain_id);

    while (!atomic_load(&stop_signal)) {
        now = gd_now_mono_ns();
        int64_t until = next_status;
        if (wd && next_wd < until)
            until = next_wd;
        if (next_tick < until)
            until = next_tick;
        int64_t timeout = until > now ? until - now : 0;
        dds_waitset_wait(d->waitset, NULL, 0, timeout);
        bool trig = false;
        dds_take_guardcondition(d->guard, &trig);
        if (atomic_load(&stop_signal))
            break;
        if (atomic_exchange(&reload_signal, 0))
            reload_config(d, &c);
        take_stream_infos(d);
        /* Streams that ended in this wake close after its frames: a
         * sender's last frames, written before its dispose and in the
         * reader already, are the stream's (analysed), not frames after its
         * end. Behind a backlog longer than a wake takes, the close waits
         * for the reader to be emptied, 1 s at most. */
        if (gd_streams_closes_pending(d) && !closes_since)
            closes_since = gd_now_mono_ns();
        if ((take_frames(d) || gd_now_mono_ns() - closes_since > 1000000000LL) &&
            gd_streams_closes_pending(d)) {
            gd_streams_close_pending(d);
            closes_since = 0;
        }
        take_requests(d, GAIT_TOPIC_ENROLL_REQUEST);
        take_requests(d, GAIT_TOPIC_IDENTIFY_REQUEST);
        take_requests(d, GAIT_TOPIC_GALLERY_QUERY);
        take_requests(d, GAIT_TOPIC_GALLERY_DELETE);
        gd_requests_tick(d);
        now = gd_now_mono_ns();
        if (now >= next_tick) {
            gd_streams_tick(d, now);
            gd_refiner_shed_late(d->refiner);
            next_tick = now + 100000000LL;
        }
        /* a retraining that ended is told at once (clients wait for it
         * on DaemonStatus.model_pending) */
        pthread_mutex_lock(&d->train_lock);
        uint64_t gen = d->train_generation;
        pthread_mutex_unlock(&d->train_lock);
        if (now >= next_status || gen != status_gen) {
            gait_v1_Health h = current_health(d, hreason, sizeof hreason);
            publish_status(d, h, hreason);
            next_status = now + period;
            status_gen = gen;
        }
        if (wd && now >= next_wd) {
            gd_notify("WATCHDOG=1");
            next_wd = now + wd / 2;
        }
    }
    status = EXIT_OK;
    gd_log(GD_LOG_NOTICE, "%s: stopping", strsignal(atomic_load(&stop_signal)));

cleanup:
    /* The one cleanup path: stop input, finish or drop the work with a
     * reply, flush and checkpoint the store, leave the domain. */
    atomic_store(&d->stopping, 1);
    {
        int64_t deadline = gd_now_mono_ns() + d->cfg.shutdown_timeout_ms * 1000000LL;
        gd_notify("STOPPING=1\nSTATUS=stopping");
        if (d->pp > 0 && d->writer[GAIT_TOPIC_DAEMON_STATUS] > 0 && d->engine)
            publish_status(d, gait_v1_HEALTH_STOPPING, "stopping");
        for (int t = 0; t < GAIT_TOPIC_COUNT; t++)
            if (d->reader[t] > 0) {
                dds_delete(d->reader[t]);
                d->reader[t] = 0;
            }
        int joined = 1, pool_joined = 1;
        /* release identify requests waiting for a retrain */
        pthread_mutex_lock(&d->train_lock);
        d->train_stop = 1;
        pthread_cond_broadcast(&d->train_cv);
        pthread_mutex_unlock(&d->train_lock);
        if (d->pool)
            gd_requests_tick(d); /* parked identify requests: answered by the pool's cancel */
        if (d->pool) {
            if (d->streams)
                gd_streams_shutdown(d);
            if (gd_pool_stop(d->pool, deadline)) {
                joined = pool_joined = 0;
                gd_log(GD_LOG_WARNING, "work still running after %ld ms: dropped",
                       d->cfg.shutdown_timeout_ms);
            }
        }
        if (pool_joined && d->streams)
            gd_streams_settle_all(d); /* before the refiner stops: it takes them */
        /* the refiner writes results: it leaves before the participant */
        if (d->refiner && gd_refiner_stop(d->refiner, deadline)) {
            joined = pool_joined = 0;
            gd_log(GD_LOG_WARNING, "model fit still running after %ld ms: dropped",
                   d->cfg.shutdown_timeout_ms);
        }
        if (gd_trainer_stop(d, deadline)) {
            joined = 0;
            gd_log(GD_LOG_WARNING, "retraining still running after %ld ms: dropped",
                   d->cfg.shutdown_timeout_ms);
        }
        if (d->store) {
            if (joined) {
                gd_audit_flush(d);
                gd_store_close(d->store);
            } else {
                /* a worker may still hold the store: checkpoint when it lets go */
                int locked = 0;
                for (int i = 0; i < 50 && !(locked = !pthread_mutex_trylock(&d->store_lock)); i++)
                    usleep(10000);
                if (locked)
                    gd_store_checkpoint(d->store, NULL, 0);
            }
            d->store = joined ? NULL : d->store;
        }
        if (d->pp > 0 && d->writer[GAIT_TOPIC_DAEMON_STATUS] > 0) {
            gait_v1_DaemonStatus key;
            memset(&key, 0, sizeof key);
            gait_proto_set_string(key.daemon_id, sizeof key.daemon_id, d->cfg.daemon_id);
            dds_dispose(d->writer[GAIT_TOPIC_DAEMON_STATUS], &key);
        }
        if (sig_thread) {
            uint64_t one = 1;
            if (write(sig.efd, &one, sizeof one) < 0)
                gd_log(GD_LOG_WARNING, "signal thread: %s", strerror(errno));
            pthread_join(sig.thread, NULL);
        }
        if (sig.sfd >= 0)
            close(sig.sfd);
        if (sig.efd >= 0)
            close(sig.efd);
        /* the trainer never touches DDS: with the workers joined the
         * participant can leave the domain cleanly */
        if (pool_joined && d->pp > 0) {
            dds_delete(d->pp);
            d->pp = 0;
        }
        if (joined) {
            gd_streams_fini(d);
            gd_pool_free(d->pool);
            gd_refiner_free(d->refiner);
            gd_engine_free(d->engine);
            gd_replies_fini(d);
            frame_buf_fini(d);
            gd_ratelimit_destroy(&d->rl_frame);
            gd_ratelimit_destroy(&d->rl_stream);
            gd_ratelimit_destroy(&d->rl_request);
            gd_ratelimit_destroy(&d->rl_worker);
        }
        unsigned long long scn = atomic_load(&d->counters.stride_cpu_n);
        if (scn)
            gd_log(GD_LOG_INFO, "kinematic results: %llu, CPU per stride %.1f us mean, %.1f us max",
                   scn, 1e-3 * (double) atomic_load(&d->counters.stride_cpu_ns) / (double) scn,
                   1e-3 * (double) atomic_load(&d->counters.stride_cpu_max_ns));
        if (scn)
            gd_log(GD_LOG_INFO, "strides without kinetics (a joint, the neck or a foot event "
                   "missing): %llu of %llu",
                   (unsigned long long) atomic_load(&d->counters.kinetics_unknown), scn);
        if (atomic_load(&d->counters.plate_contacts) || atomic_load(&d->counters.plate_contacts_dropped))
            gd_log(atomic_load(&d->counters.plate_contacts_dropped) ? GD_LOG_NOTICE : GD_LOG_INFO,
                   "plate contacts given to a foot: %llu; dropped (no foot near): %llu",
                   (unsigned long long) atomic_load(&d->counters.plate_contacts),
                   (unsigned long long) atomic_load(&d->counters.plate_contacts_dropped));
        if (atomic_load(&d->rescored) || atomic_load(&d->rescore_full))
            gd_log(atomic_load(&d->rescore_full) ? GD_LOG_NOTICE : GD_LOG_INFO,
                   "rescored with their walk's body dimensions: %llu strides; %llu streams found "
                   "no free rescore slot (rescore_pool)",
                   (unsigned long long) atomic_load(&d->rescored),
                   (unsigned long long) atomic_load(&d->rescore_full));
        gd_log(GD_LOG_INFO, "stopped: %llu frames, %llu strides, %llu results, %llu requests",
               (unsigned long long) atomic_load(&d->counters.frames_accepted),
               (unsigned long long) atomic_load(&d->counters.strides),
               (unsigned long long) atomic_load(&d->counters.results),
               (unsigned long long) atomic_load(&d->counters.requests));
        if (!joined)
            _exit(status); /* workers still run: do not tear down under them */
    }
    return status;
}
