#include "ithelp.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

#include "gait/io.h"
#include "gait/kin.h"
#include "gait/kinect.h"
#include "synthwalk.h"

/* Whether anything publishes DaemonStatus on domain d (another run of the
 * same test from another build folder, a developer's gaitd). */
static int domain_busy(int d)
{
    gc_opts o;
    gc_opts_default(&o);
    o.domain = d;
    o.quiet = 1;
    gc_ctx c;
    if (gc_open(&c, &o, "it") != 0)
        return 1;
    int busy = 1;
    dds_entity_t t = gc_topic(&c, &gait_v1_DaemonStatus_desc,
                              gait_proto_topic_name(GAIT_TOPIC_DAEMON_STATUS));
    dds_entity_t r = t < 0 ? t : gc_reader(&c, t, GC_QOS_STATUS);
    if (r > 0)
        busy = gc_wait_matched(0, r, 1.0) == 0;
    gc_close(&c);
    return busy;
}

void it_env_init(it_env *e, int argc, char **argv, const char *name, unsigned alarm_s)
{
    it_init(name, alarm_s);
    if (argc < 4)
        it_fail("usage: %s GAITD GAIT DOMAIN", argv[0]);
    e->gaitd = argv[1];
    e->gait = argv[2];
    e->domain = atoi(argv[3]);
    const char *uri = getenv("CYCLONEDDS_URI");
    if (!uri || !*uri)
        it_fail("CYCLONEDDS_URI is not set: refusing to run DDS without the loopback configuration");
    snprintf(e->uri, sizeof e->uri, "%s", uri);
    /* the domain id is ours alone only if nobody else runs this test now */
    int d = e->domain;
    for (int k = 1; k <= 3 && domain_busy(d); k++) {
        it_log("domain %d is in use by another gaitd: trying %d", d, e->domain + 20 * k);
        d = e->domain + 20 * k;
    }
    if (d != e->domain && domain_busy(d))
        it_fail("domains %d..%d are all in use by other gaitd processes", e->domain, d);
    e->domain = d;
    it_log("gaitd %s, gait %s, domain %d, %s", e->gaitd, e->gait, e->domain, e->uri);
}

void it_ctx(gc_ctx *ctx, const it_env *e, double timeout_s)
{
    gc_opts o;
    gc_opts_default(&o);
    o.domain = e->domain;
    o.timeout_s = timeout_s;
    if (gc_open(ctx, &o, "it") != 0)
        it_fail("cannot open a DDS participant on domain %d", e->domain);
}

int it_status_after(gc_ctx *ctx, gait_v1_DaemonStatus *st, int64_t after_ns, double timeout_s)
{
    double t_end = gc_now() + timeout_s;
    while (gc_now() < t_end) {
        double left = t_end - gc_now();
        if (gc_get_status(ctx, st, left) != 0)
            return -1;
        if (st->now_ns > after_ns)
            return 0;
        dds_sample_free(st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        gc_sleep(0.1);
    }
    return -1;
}

void it_gaitd_start(it_daemon *d, const it_env *e, gc_ctx *ctx, const char *state_dir,
                    const char *const *extra, double timeout_s)
{
    it_daemon_start(d, e->gaitd, e->domain, state_dir, extra);
    double t0 = it_now();
    if (it_daemon_wait_notify(d, timeout_s) == 0) {
        it_log("gaitd pid %d ready (sd_notify) after %.2f s", (int)d->pid, it_now() - t0);
        return;
    }
    if (!it_daemon_alive(d)) {
        it_daemon_dump_log(d, 4000);
        it_fail("gaitd exited before it was ready");
    }
    double left = timeout_s - (it_now() - t0);
    gait_v1_DaemonStatus st;
    while (left > 0) {
        if (gc_get_status(ctx, &st, left < 1 ? left : 1) == 0) {
            int ok = st.health == gait_v1_HEALTH_OK || st.health == gait_v1_HEALTH_DEGRADED;
            dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
            if (ok) {
                it_log("gaitd pid %d ready (DaemonStatus) after %.2f s", (int)d->pid,
                       it_now() - t0);
                return;
            }
        }
        if (!it_daemon_alive(d))
            break;
        left = timeout_s - (it_now() - t0);
    }
    it_daemon_dump_log(d, 4000);
    it_fail("gaitd was not ready within %g s", timeout_s);
}

unsigned long long it_reason_count(const gait_v1_DaemonStatus *st, int reason)
{
    for (uint32_t i = 0; i < st->rejected._length; i++)
        if ((int)st->rejected._buffer[i].reason == reason)
            return st->rejected._buffer[i].count;
    return 0;
}

void it_print_status(const gait_v1_DaemonStatus *st)
{
    fprintf(stderr, "  status: health %s, streams %u, frames %llu received %llu accepted, strides %llu, "
                    "results %llu, enrollments %llu, gallery %u\n",
            gc_health_name(st->health), st->streams, (unsigned long long)st->frames_received,
            (unsigned long long)st->frames_accepted, (unsigned long long)st->strides,
            (unsigned long long)st->results_published, (unsigned long long)st->enrollments,
            st->gallery_subjects);
    for (uint32_t i = 0; i < st->rejected._length; i++)
        fprintf(stderr, "    rejected %-18s %llu\n", gc_reason_name(st->rejected._buffer[i].reason),
                (unsigned long long)st->rejected._buffer[i].count);
}

void it_write_kinect_csv(const char *path, const gait_trial *t)
{
    FILE *f = fopen(path, "w");
    if (!f)
        it_fail("cannot write %s", path);
    for (int j = 0; j < GAIT_KINECT_N_JOINTS; j++)
        fprintf(f, "%s%sX,%sY,%sZ", j ? "," : "", gait_kinect_joint_label(j),
                gait_kinect_joint_label(j), gait_kinect_joint_label(j));
    for (int k = 0; k < GAIT_KINECT_N_DISTANCES; k++)
        fprintf(f, ",%s", gait_kinect_distance_label(k));
    fputc('\n', f);
    for (size_t fr = 0; fr < gait_trial_n_frames(t); fr++) {
        for (int j = 0; j < GAIT_KINECT_N_JOINTS; j++) {
            const double *p = gait_trial_point(t, fr, (size_t)j);
            fprintf(f, "%s%.5f,%.5f,%.5f", j ? "," : "", p[0], p[1], p[2]);
        }
        for (int k = 0; k < GAIT_KINECT_N_DISTANCES; k++)
            fprintf(f, ",%.4f", 0.3);
        fputc('\n', f);
    }
    fclose(f);
}

void it_synth_population(const char *dir, int n, double duration_s,
                         char (*paths)[2][IT_PATH_MAX])
{
    for (int k = 0; k < n; k++)
        for (int r = 1; r <= 2; r++) {
            gait_trial *t = NULL;
            if (gs_synth_walk(k, r, duration_s, &t) != 0)
                it_fail("synthetic walker %d", k);
            snprintf(paths[k][r - 1], IT_PATH_MAX, "%s/synth%02d_run%d.csv", dir, k + 1, r);
            it_write_kinect_csv(paths[k][r - 1], t);
            gait_trial_free(t);
        }
}

void it_enroll_rpc_open(gc_rpc *rpc, gc_ctx *ctx)
{
    if (gc_rpc_open(rpc, ctx, &gait_v1_EnrollRequest_desc,
                    gait_proto_topic_name(GAIT_TOPIC_ENROLL_REQUEST), &gait_v1_EnrollReply_desc,
                    gait_proto_topic_name(GAIT_TOPIC_ENROLL_REPLY)) != 0 ||
        gc_rpc_wait_daemon(rpc, 10) != 0)
        it_fail("no enrollment endpoints");
}

void it_enroll_population(gc_ctx *ctx, char (*paths)[2][IT_PATH_MAX], int n, char (*ids)[64])
{
    gc_rpc rpc;
    it_enroll_rpc_open(&rpc, ctx);
    static gait_v1_StrideRecord strides[gait_v1_STRIDES_MAX];
    for (int k = 0; k < n; k++) {
        gait_trial *t = NULL;
        if (gc_trial_read(paths[k][0], &t, "it") != 0)
            it_fail("read %s", paths[k][0]);
        int ns = gc_trial_strides(t, NULL, strides, gait_v1_STRIDES_MAX, "it", paths[k][0]);
        gait_trial_free(t);
        if (ns <= 0)
            it_fail("no stride in %s", paths[k][0]);
        int st = it_enroll_strides(&rpc, ids[k], strides, (size_t)ns, 20);
        if (st != gait_v1_STATUS_OK)
            it_fail("enroll %s: status %d", ids[k], st);
        if (k == n - 1) {
            /* the model is retrained in the background: wait until it
             * knows the last walker */
            it_log("enrolled %d walkers; waiting for gaitd's model", n);
            if (gc_wait_model(ctx, ids[k], strides, (size_t)ns, 60) != 0)
                it_fail("gaitd's model did not include %s within 60 s", ids[k]);
            it_log("model ready");
        }
        gc_strides_free(strides, (size_t)ns);
    }
    gc_rpc_close(&rpc);
}

pid_t it_replay_spawn(const it_env *e, char (*paths)[2][IT_PATH_MAX], int n, const char *prefix,
                      const char *rate)
{
    char dom[16];
    snprintf(dom, sizeof dom, "%d", e->domain);
    const char **av = calloc((size_t)n + 16, sizeof *av);
    if (!av)
        it_fail("out of memory");
    size_t na = 0;
    av[na++] = e->gait;
    av[na++] = "replay";
    av[na++] = "--domain";
    av[na++] = dom;
    av[na++] = "--rate";
    av[na++] = rate;
    av[na++] = "--stream-prefix";
    av[na++] = prefix;
    av[na++] = "--timeout";
    av[na++] = "20";
    for (int k = 0; k < n; k++)
        av[na++] = paths[k][1];
    av[na] = NULL;
    pid_t rp = it_spawn(av, NULL);
    free(av);
    return rp;
}

int it_synth_strides(int walker, int run, gait_v1_StrideRecord *out, int cap)
{
    gait_trial *t = NULL;
    if (gs_synth_walk(walker, run, 10.0, &t) != 0)
        it_fail("synthetic walker %d", walker);
    int ns = gc_trial_strides(t, NULL, out, cap, "it", "synthetic");
    gait_trial_free(t);
    if (ns <= 0)
        it_fail("no stride in the walk of synthetic walker %d", walker);
    return ns;
}

int it_enroll_strides(gc_rpc *rpc, const char *subject, const gait_v1_StrideRecord *s,
                      size_t n, double timeout_s)
{
    gait_v1_EnrollRequest req;
    memset(&req, 0, sizeof req);
    snprintf(req.client_id, sizeof req.client_id, "%s", rpc->c->client_id);
    req.request_id = rpc->c->next_request_id++;
    snprintf(req.subject_id, sizeof req.subject_id, "%s", subject);
    req.replace = true;
    req.source = gait_v1_ENROLL_FROM_STRIDES;
    req.strides._buffer = (gait_v1_StrideRecord *)s;
    req.strides._length = req.strides._maximum = (uint32_t)n;
    if (gait_proto_write(rpc->req_w, &gait_v1_EnrollRequest_desc, &req) < 0)
        return -1;
    gait_v1_EnrollReply rep;
    memset(&rep, 0, sizeof rep);
    if (gc_rpc_wait_reply(rpc, req.request_id, &rep, sizeof rep, &gait_v1_EnrollReply_desc,
                          timeout_s) != 0)
        return -1;
    int status = rep.status;
    if (status != gait_v1_STATUS_OK)
        it_log("enroll %s: %s %s", subject, gc_status_name(status), rep.reason);
    dds_sample_free(&rep, &gait_v1_EnrollReply_desc, DDS_FREE_CONTENTS);
    return status;
}

int it_delete_request(gc_ctx *ctx, gait_proto_topic topic, const char *subject, char *reason,
                      size_t cap, double timeout_s)
{
    const dds_topic_descriptor_t *desc = gait_proto_topic_desc(topic);
    gc_rpc rpc;
    int st = -1;
    if (gc_rpc_open(&rpc, ctx, desc, gait_proto_topic_name(topic), &gait_v1_GalleryReply_desc,
                    gait_proto_topic_name(GAIT_TOPIC_GALLERY_REPLY)) == 0 &&
        gc_rpc_wait_daemon(&rpc, timeout_s) == 0) {
        gait_v1_GalleryQuery q;
        gait_v1_GalleryDelete del;
        memset(&q, 0, sizeof q);
        memset(&del, 0, sizeof del);
        uint64_t id = ctx->next_request_id++;
        snprintf(q.client_id, sizeof q.client_id, "%s", ctx->client_id);
        snprintf(del.client_id, sizeof del.client_id, "%s", ctx->client_id);
        q.request_id = del.request_id = id;
        q.op = gait_v1_GALLERY_DELETE;
        snprintf(q.subject_id, sizeof q.subject_id, "%s", subject);
        snprintf(del.subject_id, sizeof del.subject_id, "%s", subject);
        gait_v1_GalleryReply rep;
        memset(&rep, 0, sizeof rep);
        if (gait_proto_write(rpc.req_w, desc, topic == GAIT_TOPIC_GALLERY_DELETE ? (void *)&del
                                                                                 : (void *)&q) >= 0 &&
            gc_rpc_wait_reply(&rpc, id, &rep, sizeof rep, &gait_v1_GalleryReply_desc,
                              timeout_s) == 0) {
            st = (int)rep.status;
            snprintf(reason, cap, "%s", rep.reason);
            dds_sample_free(&rep, &gait_v1_GalleryReply_desc, DDS_FREE_CONTENTS);
        }
    }
    gc_rpc_close(&rpc);
    return st;
}

int it_gallery_list(gc_ctx *ctx, char (*ids)[64], int cap, double timeout_s)
{
    gc_rpc rpc;
    if (gc_rpc_open(&rpc, ctx, &gait_v1_GalleryQuery_desc,
                    gait_proto_topic_name(GAIT_TOPIC_GALLERY_QUERY), &gait_v1_GalleryReply_desc,
                    gait_proto_topic_name(GAIT_TOPIC_GALLERY_REPLY)) != 0 ||
        gc_rpc_wait_daemon(&rpc, timeout_s) != 0) {
        gc_rpc_close(&rpc);
        return -1;
    }
    int n = 0;
    uint32_t offset = 0, total = 0;
    do {
        gait_v1_GalleryQuery q;
        memset(&q, 0, sizeof q);
        snprintf(q.client_id, sizeof q.client_id, "%s", ctx->client_id);
        q.request_id = ctx->next_request_id++;
        q.op = gait_v1_GALLERY_LIST;
        q.offset = offset;
        q.limit = gait_v1_PAGE_MAX;
        gait_v1_GalleryReply rep;
        memset(&rep, 0, sizeof rep);
        if (gait_proto_write(rpc.req_w, &gait_v1_GalleryQuery_desc, &q) < 0 ||
            gc_rpc_wait_reply(&rpc, q.request_id, &rep, sizeof rep, &gait_v1_GalleryReply_desc,
                              timeout_s) != 0) {
            gc_rpc_close(&rpc);
            return -1;
        }
        total = rep.total;
        for (uint32_t i = 0; i < rep.subjects._length && n < cap; i++)
            snprintf(ids[n++], 64, "%s", rep.subjects._buffer[i].subject_id);
        uint32_t got = rep.subjects._length;
        dds_sample_free(&rep, &gait_v1_GalleryReply_desc, DDS_FREE_CONTENTS);
        if (!got)
            break;
        offset += got;
    } while (offset < total);
    gc_rpc_close(&rpc);
    return n;
}

int it_gait(const it_env *e, double timeout_s, char *out, size_t cap, ...)
{
    const char *argv[64];
    char dom[16];
    snprintf(dom, sizeof dom, "%d", e->domain);
    size_t n = 0;
    argv[n++] = e->gait;
    va_list ap;
    va_start(ap, cap);
    const char *a = va_arg(ap, const char *);
    if (a)
        argv[n++] = a; /* the subcommand */
    argv[n++] = "--domain";
    argv[n++] = dom;
    while (a && (a = va_arg(ap, const char *)) != NULL && n < 62)
        argv[n++] = a;
    va_end(ap);
    argv[n] = NULL;
    char err[8192];
    int rc = it_run(argv, timeout_s, out, cap, err, sizeof err);
    fprintf(stderr, "  $ gait");
    for (size_t i = 1; i < n; i++)
        fprintf(stderr, " %s", argv[i]);
    fprintf(stderr, "  -> exit %d\n", rc);
    if (err[0])
        fprintf(stderr, "%s", err);
    return rc;
}

int it_in_list(char (*ids)[64], int n, const char *id)
{
    for (int i = 0; i < n; i++)
        if (!strcmp(ids[i], id))
            return 1;
    return 0;
}

int it_take_available(dds_entity_t rd, void (*fn)(const gait_v1_IdentifyResult *r, void *arg),
                      void *arg)
{
    gait_v1_IdentifyResult *buf = gait_v1_IdentifyResult__alloc();
    int n = gc_take_results(rd, buf, fn, arg);
    gait_v1_IdentifyResult_free(buf, DDS_FREE_ALL);
    return n;
}

double it_take_results(dds_entity_t rd, pid_t rp, double limit_s, double quiet_s, double early_s,
                       void (*fn)(const gait_v1_IdentifyResult *r, void *arg),
                       int (*done)(void *arg), void *arg)
{
    double t0 = it_now(), t_end = -1, t_quiet = 0;
    gait_v1_IdentifyResult *buf = gait_v1_IdentifyResult__alloc();
    while (it_now() - t0 < limit_s) {
        int got = gc_take_results(rd, buf, fn, arg) > 0;
        if (t_end < 0) {
            int st;
            if (waitpid(rp, &st, WNOHANG) == rp) {
                int rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
                t_end = it_now() - t0;
                it_log("gait replay exited %d after %.1f s", rc, t_end);
                if (rc != 0) {
                    gait_v1_IdentifyResult_free(buf, DDS_FREE_ALL);
                    it_fail("gait replay failed (exit %d)", rc);
                }
                t_quiet = it_now();
            }
        }
        if (got && t_end >= 0)
            t_quiet = it_now();
        if (t_end >= 0) {
            double q = it_now() - t_quiet;
            if (q > quiet_s || (done && done(arg) && q > early_s))
                break;
        }
        it_sleep(0.05);
    }
    gait_v1_IdentifyResult_free(buf, DDS_FREE_ALL);
    if (t_end < 0) {
        it_wait(rp, 1);
        it_fail("gait replay did not finish");
    }
    return t_end;
}

dds_entity_t it_result_reader(gc_ctx *ctx)
{
    dds_entity_t tr = gc_topic(ctx, &gait_v1_IdentifyResult_desc,
                               gait_proto_topic_name(GAIT_TOPIC_IDENTIFY_RESULT));
    dds_entity_t rd = gc_reader(ctx, tr, GC_QOS_RESULT);
    if (rd < 0)
        it_fail("result reader");
    return rd;
}

void it_gaitd_stop_clean(it_daemon *d, double timeout_s)
{
    double el;
    int ds = it_daemon_stop(d, SIGTERM, timeout_s, &el);
    if (ds < 0 || !WIFEXITED(ds) || WEXITSTATUS(ds) != 0) {
        it_daemon_dump_log(d, 4000);
        it_fail("gaitd did not stop cleanly");
    }
}

dds_entity_t it_gaitd_with_population(it_daemon *d, const it_env *e, gc_ctx *ctx,
                                      const char *state, const char *const *extra,
                                      char (*paths)[2][IT_PATH_MAX], int n, const char *id_fmt,
                                      char (*ids)[64])
{
    it_gaitd_start(d, e, ctx, state, extra, 30);
    for (int k = 0; k < n; k++)
        snprintf(ids[k], sizeof ids[k], id_fmt, k + 1);
    it_enroll_population(ctx, paths, n, ids);
    return it_result_reader(ctx);
}

int it_kit(char *out, size_t cap, const char *const *args)
{
    static char script[IT_PATH_MAX + 64];
    const char *src = getenv("GAIT_SOURCE_ROOT");
    if (!src)
        it_fail("GAIT_SOURCE_ROOT is not set: no deploy/security/gait-security-kit");
    if (system("command -v openssl >/dev/null 2>&1") != 0)
        it_skip("no openssl command (Debian package openssl): no DDS Security kit can be made");
    snprintf(script, sizeof script, "%s/deploy/security/gait-security-kit", src);
    const char *argv[24] = { "/bin/bash", script };
    size_t n = 2;
    for (size_t i = 0; args[i] && n < 23; i++)
        argv[n++] = args[i];
    argv[n] = NULL;
    static char o[16384], err[8192];
    int rc = it_run(argv, 60, o, sizeof o, err, sizeof err);
    if (err[0])
        fprintf(stderr, "%s", err);
    if (out)
        snprintf(out, cap, "%s", o);
    return rc;
}

void it_kit_must(const char *const *args)
{
    char out[4096];
    if (it_kit(out, sizeof out, args) != 0)
        it_fail("gait-security-kit %s %s failed", args[0], args[1] ? args[1] : "");
    fputs(out, stderr);
}

void it_kit_uri(char *out, size_t cap, const it_env *e, const char *kit, const char *name,
                const char *fragment)
{
    int n = snprintf(out, cap, "%s,file://%s/%s/%s", e->uri, kit, name,
                     fragment ? fragment : "cyclonedds.xml");
    if (n < 0 || (size_t)n >= cap)
        it_fail("CYCLONEDDS_URI of %s/%s: too long", kit, name);
}

int it_batch_strides(const char *path)
{
    gait_trial *t = NULL;
    gait_kin_result *r = NULL;
    gait_error e;
    gait_error_clear(&e);
    if (gait_trial_read(path, &t, &e) != 0 || gait_kin_analyse_trial(t, NULL, &r, &e) != 0)
        it_fail("batch analysis of %s: %s", path, e.msg);
    int n = (int)gait_kin_result_n_strides(r);
    gait_kin_result_free(r);
    gait_trial_free(t);
    return n;
}

void it_seen_add(it_seen *s, const gait_v1_IdentifyResult *r)
{
    if (!r->final || r->stride_index >= IT_MAX_STRIDES || !r->candidates._length)
        return;
    unsigned k = r->stride_index;
    s->n += !s->has[k];
    s->has[k] = 1;
    s->score[k] = r->candidates._buffer[0].score;
    snprintf(s->top[k], sizeof s->top[k], "%s", r->candidates._buffer[0].subject_id);
}

unsigned it_enroll_files(const it_env *e, gc_ctx *ctx, const char *const *ids,
                         const char *const *files, int n)
{
    char out[8192];
    for (int k = 0; k < n; k++) {
        int rc = it_gait(e, 60, out, sizeof out, "enroll", "--subject", ids[k], files[k], NULL);
        if (rc != 0)
            it_fail("enroll %s from %s: exit %d: %s", ids[k], files[k], rc, out);
    }
    double t_end = it_now() + 60;
    for (;;) {
        gait_v1_DaemonStatus st;
        if (it_status_after(ctx, &st, gc_realtime_ns(), 5) == 0) {
            unsigned got = st.model_templates;
            int ready = st.model_pending == 0 && got >= (unsigned)n;
            dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
            if (ready)
                return got;
        }
        if (it_now() > t_end)
            it_fail("gaitd's model did not take the %d walkers within 60 s", n);
        it_sleep(0.2);
    }
}
