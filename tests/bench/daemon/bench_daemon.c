/* Benchmark of gaitd over loopback DDS (one JSON object per line):
 *
 *  - ingest: N streams of synthetic walkers at 100 Hz from one participant
 *    (one writer per topic), N ramped up (each step adds streams to the
 *    running ones, as a site brings capture systems online); for each N
 *    the frames/s gaitd accepted and whether any frame was lost (accepted
 *    < sent, rejected for queue/rate/gap reasons, or a dds_write timeout)
 *    over the whole step, CPU time per frame and the publisher's pace over
 *    its last STEP_S (after a WARM_S warm-up); the largest N without loss;
 *  - latency: stride-to-result of the kinematic result (revision 0,
 *    IdentifyResult.latency_ms: arrival of the stride's last frame to
 *    publication) and of the refined one (not the rescored first strides of
 *    a stream, which wait for its walk), p50 / p99, plus the transport
 *    to this reader;
 *  - memory: gaitd's VmRSS (/proc/PID/status) per active stream.
 *
 * Bounded in time (about 90 s). Args: gaitd gait domain. */
#include <errno.h>
#include <malloc.h>
#include <sys/resource.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <time.h>
#include <unistd.h>

#include "dds/dds.h"
#include "dds/ddsc/dds_statistics.h"
#include "gait_proto.h"

#include "ithelp.h"
#include "synthwalk.h"
#include "testutil.h"

#define RATE_HZ 100.0
/* the target load (issue 8: >= 1000 streams at 100 Hz, kinematic p99 <= 10 ms); its
 * latency lines are named ..._at_1000_streams */
#define TARGET_STREAMS 1000
#define MAX_N 4096
#define N_WALKERS 16
#define STEP_S 4.0
/* Each step first runs WARM_S unmeasured (the step's new streams start in
 * it and fill their buffers: their first-touch page faults are a start-up
 * cost, not the sustained one); CPU time and the pace are measured over
 * the STEP_S after it, losses over the whole step. The streams persist
 * from step to step (a step adds streams to the running ones). */
#define WARM_S 1.0
#define BUDGET_S 85.0
/* lossless also means on time: no frame written later than this after its
 * 10 ms tick (else the publisher did not keep 100 Hz) */
#define LATE_BOUND_S 0.5

/* "secure_" before every name when the run is under DDS Security (argument
 * 4 "secure": the site kit's governance, every sample encrypted and its
 * submessages signed; "secure-payload", names "secure_payload_": the
 * frames' submessages not signed) */
static const char *pfx = "";

static long vmrss_kb(pid_t pid)
{
    char p[64], line[256];
    snprintf(p, sizeof p, "/proc/%d/status", (int)pid);
    FILE *f = fopen(p, "r");
    long kb = -1;
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, "VmRSS:", 6))
            kb = atol(line + 6);
    fclose(f);
    return kb;
}

/* CPU time of a process (user + system, all threads) in seconds, and per
 * thread name (Cyclone's "recvUC", "tev", gaitd's "gd-worker", ...):
 * accumulated into names / secs (cap entries). */
static double proc_cpu_s(pid_t pid)
{
    char p[64], buf[1024];
    snprintf(p, sizeof p, "/proc/%d/stat", (int)pid);
    FILE *f = fopen(p, "r");
    if (!f)
        return NAN;
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    char *q = strrchr(buf, ')');
    unsigned long ut = 0, st = 0;
    if (!q || sscanf(q + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &ut, &st) != 2)
        return NAN;
    return (double)(ut + st) / (double)sysconf(_SC_CLK_TCK);
}

typedef struct thr_cpu {
    char name[32];
    double s;
} thr_cpu;

static size_t threads_cpu(pid_t pid, thr_cpu *t, size_t cap)
{
    char p[64];
    snprintf(p, sizeof p, "/proc/%d/task", (int)pid);
    DIR *dir = opendir(p);
    size_t n = 0;
    if (!dir)
        return 0;
    struct dirent *de;
    while ((de = readdir(dir))) {
        if (de->d_name[0] == '.')
            continue;
        char path[320], buf[1024];
        snprintf(path, sizeof path, "/proc/%d/task/%s/stat", (int)pid, de->d_name);
        FILE *f = fopen(path, "r");
        if (!f)
            continue;
        size_t len = fread(buf, 1, sizeof buf - 1, f);
        fclose(f);
        buf[len] = 0;
        char *a = strchr(buf, '('), *b = strrchr(buf, ')');
        unsigned long ut = 0, st = 0;
        if (!a || !b || sscanf(b + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &ut, &st) != 2)
            continue;
        char name[32];
        size_t l = (size_t)(b - a - 1) < sizeof name - 1 ? (size_t)(b - a - 1) : sizeof name - 1;
        memcpy(name, a + 1, l);
        name[l] = 0;
        /* one entry per name (Cyclone's "recvMC"/"recvUC", the workers) */
        size_t k;
        for (k = 0; k < n; k++)
            if (!strcmp(t[k].name, name))
                break;
        if (k == n) {
            if (n == cap)
                continue;
            snprintf(t[n].name, sizeof t[n].name, "%s", name);
            t[n++].s = 0;
        }
        t[k].s += (double)(ut + st) / (double)sysconf(_SC_CLK_TCK);
    }
    closedir(dir);
    return n;
}

/* Seconds this thread has waited on a run queue (runnable, no CPU):
 * the second field of /proc/thread-self/schedstat; NAN when unknown. */
static double thread_runq_wait_s(void)
{
    FILE *f = fopen("/proc/thread-self/schedstat", "r");
    unsigned long long run = 0, wait = 0;
    int ok = f && fscanf(f, "%llu %llu", &run, &wait) == 2;
    if (f)
        fclose(f);
    return ok ? 1e-9 * (double)wait : NAN;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double pct(double *v, size_t n, double p)
{
    if (!n)
        return NAN;
    qsort(v, n, sizeof *v, cmp_double);
    size_t i = (size_t)ceil(p / 100.0 * (double)n) - 1;
    return v[i < n ? i : n - 1];
}

typedef struct lat {
    double *v;
    size_t n, cap;
} lat;

static void lat_add(lat *l, double x)
{
    if (l->n == l->cap) {
        l->cap = l->cap ? 2 * l->cap : 1024;
        l->v = realloc(l->v, l->cap * sizeof *l->v);
    }
    l->v[l->n++] = x;
}

/* Results are drained by a thread of their own, so that the time a result
 * waits in our reader does not count. */
typedef struct results {
    dds_entity_t rd, ws;
    atomic_int stop;
    pthread_mutex_t mu;
    lat l0, l1, lt, step0; /* all kinematic, refined, end to end; this step's kinematic */
} results;

static void *results_thread(void *arg)
{
    results *r = arg;
    gait_v1_IdentifyResult *res = gait_v1_IdentifyResult__alloc();
    while (!atomic_load(&r->stop)) {
        dds_waitset_wait(r->ws, NULL, 0, DDS_MSECS(50));
        for (;;) {
            void *ptrs[1] = { res };
            dds_sample_info_t info;
            if (dds_take(r->rd, ptrs, &info, 1, 1) <= 0)
                break;
            if (!info.valid_data)
                continue;
            double transport = (double)(gc_realtime_ns() - res->published_ns) * 1e-6;
            pthread_mutex_lock(&r->mu);
            if (res->revision == 0) {
                lat_add(&r->l0, res->latency_ms);
                lat_add(&r->step0, res->latency_ms);
                lat_add(&r->lt, res->latency_ms + transport);
            } else if (!res->rescored) {
                /* the refined ones (a stream's rescored first strides wait
                 * for its walk's body dimensions, seconds by design) */
                lat_add(&r->l1, res->latency_ms);
            }
            pthread_mutex_unlock(&r->mu);
        }
    }
    gait_v1_IdentifyResult_free(res, DDS_FREE_ALL);
    return NULL;
}

static void print_num(const char *name, double v)
{
    if (isfinite(v))
        printf("\"%s\":%.3f", name, v);
    else
        printf("\"%s\":null", name);
}

static gc_frames walkers[N_WALKERS];
static void frame_of(gait_v1_Frame *fr, gait_v1_JointPosition *jbuf, const char *id,
                     const gc_frames *f, size_t i, uint64_t seq, int64_t t_ns)
{
    snprintf(fr->stream_id, sizeof fr->stream_id, "%s", id);
    fr->seq = seq;
    fr->capture_time_ns = t_ns;
    uint32_t n = 0;
    size_t fi = i % f->n_frames;
    for (int j = 0; j < gait_v1_JOINT_COUNT; j++) {
        if (!(f->joint_mask & (1u << j)))
            continue;
        const double *x = &f->xyz[(fi * gait_v1_JOINT_COUNT + (size_t)j) * 3];
        jbuf[n].joint = (gait_v1_Joint)j;
        jbuf[n].x = x[0];
        jbuf[n].y = x[1];
        jbuf[n].z = x[2];
        n++;
    }
    fr->valid_mask = f->joint_mask;
    fr->joints._buffer = jbuf;
    fr->joints._length = n;
    fr->joints._maximum = gait_v1_JOINT_COUNT;
    fr->forces._length = 0;
}

#define PUB_MAX 8

/* One publisher thread: the streams idx, idx + nthr, ... at 100 Hz, one
 * flush per tick. */
typedef struct pub {
    dds_entity_t wf;
    int idx, nthr;
    long n;
    double w0;
    int64_t t0_ns;
    size_t tick0;   /* ticks sent in earlier steps (capture time goes on) */
    long n_old;     /* streams already running before this step */
    uint64_t *seq;
    char (*ids)[64];
    uint64_t sent, sent_meas, werr;
    double late_max, cpu_s;
    /* measured part: time the thread waited for a CPU, and the time in
     * dds_write beyond its CPU time and that wait (blocked: the writer's
     * history full of unacknowledged samples) */
    double runq_s, blocked_s;
} pub;

static void *pub_thread(void *arg)
{
    pub *p = arg;
    gait_v1_Frame fr;
    gait_v1_JointPosition jb[gait_v1_JOINT_COUNT];
    memset(&fr, 0, sizeof fr);
    size_t warm = (size_t)(WARM_S * RATE_HZ);
    size_t ticks = warm + (size_t)(STEP_S * RATE_HZ);
    double c0 = 0, q0 = 0, busy = 0;
    for (size_t i = 0; i < ticks; i++) {
        if (i == warm) {
            c0 = gait_test_thread_cpu_s();
            q0 = thread_runq_wait_s();
        }
        double b0 = it_now();
        for (long k = p->idx; k < p->n; k += p->nthr) {
            /* new streams start at their own time in the warm-up second
             * (capture systems do not start in the same 10 ms) */
            if (k >= p->n_old && i < (size_t)((k * 37) % (long)RATE_HZ))
                continue;
            size_t tick = p->tick0 + i;
            frame_of(&fr, jb, p->ids[k], &walkers[k % N_WALKERS], tick + (size_t)(k * 7),
                     p->seq[k]++, p->t0_ns + (int64_t)tick * 10000000LL);
            if (dds_write(p->wf, &fr) < 0)
                p->werr++;
            else {
                p->sent++;
                p->sent_meas += i >= warm;
            }
        }
        dds_write_flush(p->wf);
        if (i >= warm)
            busy += it_now() - b0;
        double due = p->w0 + (double)(i + 1) / RATE_HZ;
        double now = it_now();
        if (due > now)
            it_sleep(due - now);
        else if (i >= warm && now - due > p->late_max)
            p->late_max = now - due;
    }
    p->cpu_s = gait_test_thread_cpu_s() - c0;
    p->runq_s = thread_runq_wait_s() - q0;
    /* the sleeps between ticks are outside busy; what remains of the
     * writing time beyond CPU and run-queue wait was spent blocked */
    p->blocked_s = busy - p->cpu_s - p->runq_s;
    if (p->blocked_s < 0)
        p->blocked_s = 0;
    return NULL;
}

/* Cyclone's transport statistics of the frame writers (summed): what the
 * reliable protocol spent on retransmissions and how long it held the
 * writers back (their unacknowledged data above WhcHigh). */
static const char *const wstat_names[] = { "rexmit_bytes", "rexmit_lost_count", "throttle_count",
                                           "time_throttle" };
#define N_WSTAT 4
static void writer_stats(const dds_entity_t *wf, int n, uint64_t out[N_WSTAT])
{
    memset(out, 0, N_WSTAT * sizeof *out);
    for (int t = 0; t < n; t++) {
        struct dds_statistics *st = dds_create_statistics(wf[t]);
        if (!st)
            continue;
        for (int k = 0; k < N_WSTAT; k++) {
            const struct dds_stat_keyvalue *kv = dds_lookup_statistic(st, wstat_names[k]);
            if (kv && kv->kind == DDS_STAT_KIND_UINT64)
                out[k] += kv->u.u64;
            else if (kv && kv->kind == DDS_STAT_KIND_UINT32)
                out[k] += kv->u.u32;
        }
        dds_delete_statistics(st);
    }
}

static unsigned long long all_rejected(const gait_v1_DaemonStatus *st)
{
    unsigned long long n = 0;
    for (uint32_t i = 0; i < st->rejected._length; i++)
        n += st->rejected._buffer[i].count;
    return n;
}

/* "reason":delta for every counter that moved */
static void print_rejected_delta(const gait_v1_DaemonStatus *a, const gait_v1_DaemonStatus *b)
{
    printf("\"rejected\":{");
    int first = 1;
    for (uint32_t i = 0; i < b->rejected._length; i++) {
        unsigned long long d = b->rejected._buffer[i].count -
                               it_reason_count(a, (int)b->rejected._buffer[i].reason);
        if (d) {
            printf("%s\"%s\":%llu", first ? "" : ",", gc_reason_name(b->rejected._buffer[i].reason), d);
            first = 0;
        }
    }
    printf("}");
}

int main(int argc, char **argv)
{
    /* the publisher's malloc as gait replay's (clients/cmd_replay.c):
     * freed memory kept, one arena (a sample per write, freed at its
     * acknowledgement by another thread) */
    mallopt(M_MMAP_THRESHOLD, 4 << 20);
    mallopt(M_TRIM_THRESHOLD, 64 << 20);
    mallopt(M_TOP_PAD, 4 << 20);
    mallopt(M_ARENA_MAX, 1);
    it_env e;
    it_env_init(&e, argc, argv, "bench_daemon", 118);
    double t_begin = it_now();
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "bench");
    /* Under DDS Security (argument 4 "secure"): gaitd and this publisher
     * take identities of a kit made for the run; the rest is the plain
     * run's, so that the two compare. */
    static char gaitd_uri[3 * IT_PATH_MAX], kit[IT_PATH_MAX + 16];
    if (argc > 4 && (!strcmp(argv[4], "secure") || !strcmp(argv[4], "secure-payload"))) {
        /* secure-payload: the kit's --frames payload (the frames' payload
         * encrypted, their reliability submessages not signed) */
        const int light = !strcmp(argv[4], "secure-payload");
        pfx = light ? "secure_payload_" : "secure_";
        char dom[16];
        snprintf(dom, sizeof dom, "%d", e.domain);
        snprintf(kit, sizeof kit, "%s/kit", dir);
        it_kit_must((const char *const[]){ "init", kit, "--domains", dom, "--days", "2", "--frames",
                                           light ? "payload" : "full", NULL });
        it_kit_must((const char *const[]){ "add", kit, "gaitd", "gaitd", NULL });
        it_kit_must((const char *const[]){ "add", kit, "capture,operator", "bench", NULL });
        it_kit_uri(gaitd_uri, sizeof gaitd_uri, &e, kit, "gaitd", NULL);
        char pub_uri[3 * IT_PATH_MAX];
        it_kit_uri(pub_uri, sizeof pub_uri, &e, kit, "bench", NULL);
        size_t ul = strlen(pub_uri);
        if (ul >= sizeof e.uri)
            it_fail("CYCLONEDDS_URI too long for the secure run");
        memcpy(e.uri, pub_uri, ul + 1);
        setenv("CYCLONEDDS_URI", e.uri, 1);
    }

    for (int k = 0; k < N_WALKERS; k++) {
        gait_trial *t = NULL;
        if (gs_synth_walk_rate(k, 2, 10.0, RATE_HZ, &t) != 0 ||
            gc_frames_from_trial(t, NULL, &walkers[k], "bench", "synthetic") != 0)
            it_fail("synthetic walker %d", k);
        gait_trial_free(t);
    }

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    /* as many streams as gaitd allows: try high caps first */
    static const char *caps[] = { "4096", "1024", "256", "64", "16" };
    it_daemon d;
    long max_streams = 16;
    for (size_t c = 0; c < sizeof caps / sizeof caps[0]; c++) {
        /* BENCH_GAITD_SET="name=value": one more option (profiling runs) */
        const char *set = getenv("BENCH_GAITD_SET");
        const char *extra[] = { "--max_streams", caps[c], set ? "--set" : NULL, set, NULL };
        if (gaitd_uri[0])
            setenv("CYCLONEDDS_URI", gaitd_uri, 1);
        it_daemon_start(&d, e.gaitd, e.domain, state, extra);
        if (gaitd_uri[0])
            setenv("CYCLONEDDS_URI", e.uri, 1);
        it_sleep(0.3);
        if (it_daemon_alive(&d)) {
            max_streams = atol(caps[c]);
            break;
        }
    }
    if (!it_daemon_alive(&d))
        it_fail("gaitd does not start");
    if (it_daemon_wait_notify(&d, 20) != 0) {
        gait_v1_DaemonStatus st;
        if (it_status_after(&ctx, &st, 0, 20) != 0)
            it_fail("gaitd not ready");
        dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    }
    it_log("gaitd pid %d, max_streams %ld", (int)d.pid, max_streams);

    /* a gallery, so that results carry a real match */
    gc_rpc rpc;
    it_enroll_rpc_open(&rpc, &ctx);
    static gait_v1_StrideRecord strides[gait_v1_STRIDES_MAX];
    for (int k = 0; k < N_WALKERS; k++) {
        gait_trial *t = NULL;
        gs_synth_walk_rate(k, 1, 10.0, RATE_HZ, &t);
        int ns = gc_trial_strides(t, NULL, strides, 4, "bench", "synthetic");
        gait_trial_free(t);
        char id[32];
        snprintf(id, sizeof id, "w%02d", k);
        if (ns > 0)
            it_enroll_strides(&rpc, id, strides, (size_t)ns, 20);
        /* let gaitd finish (re)training its model before measuring */
        if (ns > 0 && k == N_WALKERS - 1 && gc_wait_trained(&ctx, 30) != 0)
            it_log("gaitd's model still lacks %s", id);
        gc_strides_free(strides, (size_t)(ns > 0 ? ns : 0));
    }
    gc_rpc_close(&rpc);

    /* The capture side as an efficient multi-stream gateway would be: one
     * writer for all the instances, and Cyclone's write batching (samples
     * of one tick packed into few datagrams, sent by dds_write_flush at
     * the end of the tick) on top of the loopback configuration. Batching
     * needs explicit flushes, so it is only on for this second participant
     * (the domain is recreated with the extended configuration). */
    gc_close(&ctx);
    /* The capture systems are other machines in a lab; here they share
     * gaitd's 2 cores, at the same priority by default. BENCH_PUB_NICE=-10
     * (root) runs the publisher above gaitd instead: a frame is then
     * written on time and gaitd, on what CPU is left, takes it or loses it
     * (counted). On Linux the nice value is per thread and inherited: it
     * is set here, after gaitd was started, before this participant's
     * threads and the publisher threads exist. */
    int pub_nice = getenv("BENCH_PUB_NICE") ? atoi(getenv("BENCH_PUB_NICE")) : 0;
    if (pub_nice && setpriority(PRIO_PROCESS, 0, pub_nice) != 0) {
        it_log("publisher priority: nice %d not permitted (%s): equal priority", pub_nice,
               strerror(errno));
        pub_nice = 0;
    }
    {
        static char uri[IT_PATH_MAX + 1024];
        const char *extra = getenv("BENCH_PUB_XML") ? getenv("BENCH_PUB_XML") : "";
        snprintf(uri, sizeof uri, "%s,<Internal><WriteBatch>true</WriteBatch>%s</Internal>", e.uri,
                 extra);
        setenv("CYCLONEDDS_URI", uri, 1);
    }
    it_ctx(&ctx, &e, 10);

    dds_entity_t tf = gc_topic(&ctx, &gait_v1_Frame_desc, gait_proto_topic_name(GAIT_TOPIC_FRAME));
    dds_entity_t ti = gc_topic(&ctx, &gait_v1_StreamInfo_desc,
                               gait_proto_topic_name(GAIT_TOPIC_STREAM_INFO));
    dds_entity_t tr = gc_topic(&ctx, &gait_v1_IdentifyResult_desc,
                               gait_proto_topic_name(GAIT_TOPIC_IDENTIFY_RESULT));
    /* BENCH_PUB_THREADS publisher threads (default 1), a writer each, the
     * streams dealt out round robin: one thread at ~9 us a write cannot
     * write 1000 frames in a 10 ms tick, but on 2 shared cores a second
     * one mostly takes CPU time from gaitd (measured: more sequence gaps at
     * 512 streams) */
    int n_pub = getenv("BENCH_PUB_THREADS") ? atoi(getenv("BENCH_PUB_THREADS")) : 1;
    if (n_pub < 1)
        n_pub = 1;
    if (n_pub > PUB_MAX)
        n_pub = PUB_MAX;
    dds_entity_t wf[PUB_MAX];
    for (int t = 0; t < n_pub; t++)
        wf[t] = gc_writer(&ctx, tf, GC_QOS_FRAME);
    dds_entity_t wi = gc_writer(&ctx, ti, GC_QOS_STREAMINFO);
    dds_entity_t rr = gc_reader(&ctx, tr, GC_QOS_RESULT);
    for (int t = 0; t < n_pub; t++)
        if (gc_wait_matched(wf[t], 0, 10))
            it_fail("gaitd's frame reader did not match");
    if (gc_wait_matched(wi, 0, 10) || gc_wait_matched(0, rr, 10))
        it_fail("gaitd's endpoints did not match");
    it_sleep(0.2);

    results R;
    memset(&R, 0, sizeof R);
    R.rd = rr;
    R.ws = dds_create_waitset(ctx.pp);
    dds_entity_t rcond = dds_create_readcondition(rr, DDS_ANY_STATE);
    dds_waitset_attach(R.ws, rcond, 0);
    pthread_mutex_init(&R.mu, NULL);
    pthread_t th;
    pthread_create(&th, NULL, results_thread, &R);

    long rss0 = vmrss_kb(d.pid);
    static long ramp[16] = { 1, 16, 64, 256, 512, 1000, 1500, 2000, 3000, 4096 };
    size_t n_ramp = 10;
    /* BENCH_RAMP=512,1000: only these steps (profiling runs) */
    if (getenv("BENCH_RAMP")) {
        n_ramp = 0;
        for (char *q = getenv("BENCH_RAMP"); *q && n_ramp < 16;) {
            ramp[n_ramp++] = strtol(q, &q, 10);
            while (*q == ',')
                q++;
        }
    }
    long best_n = 0;
    /* the kinematic result's latency at the target's load (TARGET_STREAMS):
     * the pooled figures below mix every step, overloaded ones included */
    double tgt_p50 = NAN, tgt_p99 = NAN;
    int tgt_lossless = 0;
    double best_fps = 0;
    double rss_slope_kb = NAN;
    static uint64_t seq[MAX_N];
    static char ids[MAX_N][64];
    gait_v1_Frame fr;
    memset(&fr, 0, sizeof fr);
    gait_v1_JointPosition jb[gait_v1_JOINT_COUNT];
    long n_old = 0;     /* streams running from earlier steps */
    size_t tick0 = 0;   /* ticks sent so far (capture time of the next) */
    for (size_t ri = 0; ri < n_ramp; ri++) {
        long n = ramp[ri];
        if (n > max_streams || n > MAX_N)
            break;
        if (it_now() - t_begin > BUDGET_S)
            break;
        gait_v1_DaemonStatus s0;
        if (it_status_after(&ctx, &s0, gc_realtime_ns(), 5) != 0)
            it_fail("no DaemonStatus");
        /* the step's new streams */
        for (long k = n_old; k < n; k++) {
            snprintf(ids[k], sizeof ids[k], "b-%ld", k);
            seq[k] = 1;
            gait_v1_StreamInfo si;
            memset(&si, 0, sizeof si);
            snprintf(si.stream_id, sizeof si.stream_id, "%s", ids[k]);
            snprintf(si.source_system, sizeof si.source_system, "bench");
            si.frame_rate_hz = RATE_HZ;
            si.up_axis = (gait_v1_Axis)walkers[0].up_axis;
            si.joint_mask = walkers[0].joint_mask;
            dds_write(wi, &si);
        }
        dds_write_flush(wi);
        dds_wait_for_acks(wi, DDS_SECS(5));
        it_sleep(0.3);
        pthread_mutex_lock(&R.mu);
        R.step0.n = 0;
        pthread_mutex_unlock(&R.mu);
        int64_t t0_ns = 1000000000LL;
        it_log("step %ld streams: sending", n);
        double w0 = it_now();
        thr_cpu tc0[32], tc1[32];
        pub P[PUB_MAX];
        for (int t = 0; t < n_pub; t++) {
            memset(&P[t], 0, sizeof P[t]);
            P[t].wf = wf[t];
            P[t].idx = t;
            P[t].nthr = n_pub;
            P[t].n = n;
            P[t].w0 = w0;
            P[t].t0_ns = t0_ns;
            P[t].tick0 = tick0;
            P[t].n_old = n_old;
            P[t].seq = seq;
            P[t].ids = ids;
        }
        pthread_t pth[PUB_MAX];
        for (int t = 0; t < n_pub; t++)
            pthread_create(&pth[t], NULL, pub_thread, &P[t]);
        /* CPU time from the end of the warm-up */
        it_sleep(w0 + WARM_S - it_now());
        double g0 = proc_cpu_s(d.pid), p0 = gait_test_cpu_s();
        size_t ntc0 = threads_cpu(d.pid, tc0, 32);
        uint64_t ws0[N_WSTAT], ws1[N_WSTAT];
        writer_stats(wf, n_pub, ws0);
        uint64_t sent = 0, sent_meas = 0, werr = 0;
        double late_max = 0, pub_cpu = 0, pub_runq = 0, pub_blocked = 0;
        for (int t = 0; t < n_pub; t++) {
            pthread_join(pth[t], NULL);
            sent += P[t].sent;
            sent_meas += P[t].sent_meas;
            werr += P[t].werr;
            pub_cpu += P[t].cpu_s;
            pub_runq += P[t].runq_s;
            pub_blocked += P[t].blocked_s;
            if (P[t].late_max > late_max)
                late_max = P[t].late_max;
        }
        double elapsed = it_now() - w0;
        for (int t = 0; t < n_pub; t++) {
            dds_write_flush(wf[t]);
            dds_wait_for_acks(wf[t], DDS_SECS(5));
        }
        double g1 = proc_cpu_s(d.pid), p1 = gait_test_cpu_s();
        size_t ntc1 = threads_cpu(d.pid, tc1, 32);
        writer_stats(wf, n_pub, ws1);
        it_sleep(0.5);
        long rss = vmrss_kb(d.pid);
        gait_v1_DaemonStatus s1;
        if (it_status_after(&ctx, &s1, gc_realtime_ns(), 5) != 0)
            it_fail("no DaemonStatus after step %ld", n);
        unsigned long long acc = s1.frames_accepted - s0.frames_accepted;
        unsigned long long rej = all_rejected(&s1) - all_rejected(&s0);
        /* the publisher kept the 100 Hz pace (else the rate is not what we claim) */
        int paced = late_max < LATE_BOUND_S;
        int lossless = acc >= sent && rej == 0 && werr == 0;
        /* the rate over the measured part (after the warm-up): its frames,
         * less the step's losses if any, over its duration (the pace) */
        double meas_s = elapsed - WARM_S;
        double fps = meas_s > 0 && sent ? (double)sent_meas * ((double)(acc < sent ? acc : sent) / (double)sent) / meas_s : 0.0;
        pthread_mutex_lock(&R.mu);
        double sp50 = pct(R.step0.v, R.step0.n, 50), sp99 = pct(R.step0.v, R.step0.n, 99);
        size_t sn = R.step0.n;
        pthread_mutex_unlock(&R.mu);
        printf("{\"name\":\"%sdaemon_ingest\",\"streams\":%ld,\"rate_hz\":%.0f,\"value\":%.1f,"
               "\"unit\":\"frames/s\",\"sent\":%llu,\"accepted\":%llu,\"write_errors\":%llu,",
               pfx, n, RATE_HZ, fps, (unsigned long long)sent, acc, (unsigned long long)werr);
        print_rejected_delta(&s0, &s1);
        printf(",\"publisher_threads\":%d,\"publisher_late_max_s\":%.3f,\"late_bound_s\":%.1f,\"lossless\":%s,\"rss_kb\":%ld,"
               "\"publisher_rss_kb\":%ld,\"results\":%zu,",
               n_pub, late_max, LATE_BOUND_S, lossless && paced ? "true" : "false", rss,
               vmrss_kb(getpid()), sn);
        print_num("latency_p50_ms", sp50);
        printf(",");
        print_num("latency_p99_ms", sp99);
        /* CPU per frame: gaitd (all threads), this process (the publisher
         * loop, Cyclone's threads, the result reader), the loop alone */
        printf(",\"gaitd_cpu_us_per_frame\":%.2f,\"publisher_cpu_us_per_frame\":%.2f,"
               "\"publisher_loop_cpu_us_per_frame\":%.2f,\"publisher_runq_wait_s\":%.3f,"
               "\"publisher_blocked_s\":%.3f,\"publisher_nice\":%d,",
               sent_meas ? 1e6 * (g1 - g0) / (double)sent_meas : 0.0,
               sent_meas ? 1e6 * (p1 - p0) / (double)sent_meas : 0.0,
               sent_meas ? 1e6 * pub_cpu / (double)sent_meas : 0.0, pub_runq, pub_blocked, pub_nice);
        printf("\"publisher_rexmit_bytes\":%llu,\"publisher_rexmit_lost\":%llu,"
               "\"publisher_throttled\":%llu,\"publisher_throttled_s\":%.3f,",
               (unsigned long long)(ws1[0] - ws0[0]), (unsigned long long)(ws1[1] - ws0[1]),
               (unsigned long long)(ws1[2] - ws0[2]), 1e-9 * (double)(ws1[3] - ws0[3]));
        printf("\"gaitd_threads_cpu_s\":{");
        for (size_t a = 0; a < ntc1; a++) {
            double before = 0;
            for (size_t b = 0; b < ntc0; b++)
                if (!strcmp(tc0[b].name, tc1[a].name))
                    before = tc0[b].s;
            printf("%s\"%s\":%.2f", a ? "," : "", tc1[a].name, tc1[a].s - before);
        }
        printf("}}\n");
        fflush(stdout);
        if (n == TARGET_STREAMS) {
            tgt_p50 = sp50;
            tgt_p99 = sp99;
            tgt_lossless = lossless && paced;
        }
        if (lossless && paced) {
            best_n = n;
            best_fps = fps;
            if (n >= 8 && rss > 0 && rss0 > 0)
                rss_slope_kb = (double)(rss - rss0) / (double)n;
        }
        n_old = n;
        tick0 += (size_t)((WARM_S + STEP_S) * RATE_HZ);
        dds_sample_free(&s0, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        dds_sample_free(&s1, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        it_sleep(1.0);
        if (!(lossless && paced))
            break;
    }
    /* end the streams: dispose the StreamInfo (frees gaitd's
     * slot) and unregister the Frame instance (frees the reader's
     * instance: its resource limits count instances) */
    for (long k = 0; k < n_old; k++) {
        gait_v1_StreamInfo si;
        memset(&si, 0, sizeof si);
        snprintf(si.stream_id, sizeof si.stream_id, "%s", ids[k]);
        dds_dispose(wi, &si);
        dds_unregister_instance(wi, &si);
        frame_of(&fr, jb, ids[k], &walkers[0], 0, 0, 0);
        dds_unregister_instance(wf[k % n_pub], &fr);
    }
    dds_write_flush(wi);
    for (int t = 0; t < n_pub; t++)
        dds_write_flush(wf[t]);
    dds_wait_for_acks(wi, DDS_SECS(5));
    it_sleep(0.5);
    atomic_store(&R.stop, 1);
    pthread_join(th, NULL);
    printf("{\"name\":\"%sdaemon_max_streams_lossless\",\"value\":%ld,\"unit\":\"streams\","
           "\"rate_hz\":%.0f,\"frames_per_s\":%.1f,\"target\":%d,\"max_streams_config\":%ld}\n",
           pfx, best_n, RATE_HZ, best_fps, TARGET_STREAMS, max_streams);
    if (!isnan(tgt_p99)) {
        printf("{\"name\":\"%sstride_result_latency_p50_at_1000_streams\",", pfx);
        print_num("value", tgt_p50);
        printf(",\"unit\":\"ms\",\"lossless\":%s}\n", tgt_lossless ? "true" : "false");
        printf("{\"name\":\"%sstride_result_latency_p99_at_1000_streams\",", pfx);
        print_num("value", tgt_p99);
        printf(",\"unit\":\"ms\",\"target\":10,\"lossless\":%s}\n", tgt_lossless ? "true" : "false");
    }
    /* pooled over every step of the ramp */
    static const struct {
        const char *name;
        int which;
        double p;
    } rows[] = { { "stride_result_latency_p50", 0, 50 }, { "stride_result_latency_p99", 0, 99 },
                 { "stride_result_latency_e2e_p99", 2, 99 },
                 { "refined_result_latency_p50", 1, 50 }, { "refined_result_latency_p99", 1, 99 } };
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        lat *l = rows[i].which == 0 ? &R.l0 : rows[i].which == 1 ? &R.l1 : &R.lt;
        printf("{\"name\":\"%s%s\",", pfx, rows[i].name);
        print_num("value", pct(l->v, l->n, rows[i].p));
        printf(",\"unit\":\"ms\",\"n\":%zu%s}\n", l->n,
               rows[i].which == 0 ? ",\"note\":\"all steps of the ramp\""
               : rows[i].which == 2 ? ",\"note\":\"gaitd latency_ms + transport to this reader\""
                                    : "");
    }
    printf("{\"name\":\"%sdaemon_rss_per_stream\",", pfx);
    print_num("value", rss_slope_kb);
    printf(",\"unit\":\"kB\",\"rss0_kb\":%ld}\n", rss0);
    fflush(stdout);
    free(R.l0.v);
    free(R.l1.v);
    free(R.lt.v);
    free(R.step0.v);
    double el;
    int ds = it_daemon_stop(&d, SIGTERM, 10, &el);
    printf("{\"name\":\"%sdaemon_sigterm_exit\",\"value\":%.3f,\"unit\":\"s\",\"status\":%d}\n", pfx, el,
           ds >= 0 && WIFEXITED(ds) ? WEXITSTATUS(ds) : -1);
    /* gaitd logs the CPU time of its kinematic results at stop */
    {
        FILE *lf = fopen(d.log_path, "r");
        char line[512];
        unsigned long long nres = 0;
        double mean = NAN, mx = NAN;
        while (lf && fgets(line, sizeof line, lf)) {
            const char *p = strstr(line, "kinematic results: ");
            if (p)
                sscanf(p, "kinematic results: %llu, CPU per stride %lf us mean, %lf us max", &nres,
                       &mean, &mx);
        }
        if (lf)
            fclose(lf);
        printf("{\"name\":\"%sstride_result_cpu\",", pfx);
        print_num("value", mean);
        printf(",\"unit\":\"us\",");
        print_num("max_us", mx);
        printf(",\"n\":%llu,\"note\":\"thread CPU time of a revision-0 result in gaitd\"}\n", nres);
    }
    for (int k = 0; k < N_WALKERS; k++)
        gc_frames_free(&walkers[k]);
    gc_close(&ctx);
    return 0;
}
