/* Shared DDS plumbing of the gait daemon commands (see ddsclient.h). */
#include "ddsclient.h"
#include "commands.h" /* gc_parse_choice */

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "gait_proto.h"

#include "commands.h"
#include "dynsession.h"
#include "gait/error.h"
#include "gait/io.h"
#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/kinect.h"
#include "gait_wire.h"

/* ------------------------------------------------------------ options */

void gc_opts_default(gc_opts *o)
{
    memset(o, 0, sizeof *o);
    o->domain = 0;
    const char *d = getenv("GAIT_DOMAIN");
    if (d && *d) {
        char *end;
        long v = strtol(d, &end, 10);
        if (!*end && v >= 0 && v <= 232)
            o->domain = (int)v;
    }
    o->timeout_s = GC_DEFAULT_TIMEOUT_S;
    o->progress = -1;
}

int gc_parse_double(const char *s, double lo, double hi, double *out, const char *what,
                    const char *cmd)
{
    char *end;
    errno = 0;
    double v = s ? strtod(s, &end) : NAN;
    if (!s || !*s || *end || errno || !isfinite(v) || v < lo || v > hi) {
        fprintf(stderr, "gait %s: %s must be a number in [%g, %g], got '%s'\n", cmd, what, lo,
                hi, s ? s : "");
        return -1;
    }
    *out = v;
    return 0;
}

int gc_parse_long(const char *s, long lo, long hi, long *out, const char *what, const char *cmd)
{
    char *end;
    errno = 0;
    long v = s ? strtol(s, &end, 10) : 0;
    if (!s || !*s || *end || errno || v < lo || v > hi) {
        fprintf(stderr, "gait %s: %s must be an integer in [%ld, %ld], got '%s'\n", cmd, what,
                lo, hi, s ? s : "");
        return -1;
    }
    *out = v;
    return 0;
}

int gc_parse_choice(const char *s, const char *const *names, int n, int *out, const char *what, const char *cmd)
{
    for (int k = 0; s && k < n; k++)
        if (!strcmp(s, names[k])) {
            *out = k;
            return 0;
        }
    fprintf(stderr, "gait %s: %s ", cmd, what);
    for (int k = 0; k < n; k++)
        fprintf(stderr, "%s%s", k ? "|" : "", names[k]);
    fprintf(stderr, ", not '%s'\n", s ? s : "");
    return -1;
}

int gc_parse_common(gc_opts *o, int argc, char **argv, int *i, const char *cmd)
{
    const char *a = argv[*i];
    if (!strcmp(a, "--json")) {
        o->json = 1;
        return 1;
    }
    if (!strcmp(a, "--progress")) {
        o->progress = 1;
        return 1;
    }
    if (!strcmp(a, "--no-progress")) {
        o->progress = 0;
        return 1;
    }
    if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
        o->quiet = 1;
        return 1;
    }
    if (!strcmp(a, "--domain") || !strcmp(a, "--timeout")) {
        if (*i + 1 >= argc) {
            fprintf(stderr, "gait %s: %s needs a value\n", cmd, a);
            return -1;
        }
        const char *v = argv[++*i];
        if (!strcmp(a, "--domain")) {
            long d;
            if (gc_parse_long(v, 0, 232, &d, "--domain", cmd) != 0)
                return -1;
            o->domain = (int)d;
        } else if (gc_parse_double(v, 0.01, 86400, &o->timeout_s, "--timeout", cmd) != 0) {
            return -1;
        }
        return 1;
    }
    return 0;
}

void gc_common_help(FILE *f)
{
    fprintf(f,
            "common options:\n"
            "  --domain N      DDS domain id of gaitd (default $GAIT_DOMAIN or 0)\n"
            "  --timeout S     seconds to wait for gaitd and its replies (default %g)\n"
            "  --json          machine-readable output, one JSON object per line\n"
            "  --progress      progress on stderr even when it is not a terminal\n"
            "  --no-progress   no progress line\n"
            "  -q, --quiet     only errors on stderr\n"
            "  -h, --help      this help\n"
            "DDS configuration: CYCLONEDDS_URI (e.g. file://.../deploy/cyclonedds/loopback.xml)\n"
            "exit codes: 0 ok, 1 failed, 2 usage, 3 no gaitd answered, 4 not found,\n"
            "            5 refused by gaitd, 6 walker not recognised\n",
            GC_DEFAULT_TIMEOUT_S);
}

int gc_progress_enabled(const gc_opts *o)
{
    if (o->quiet)
        return 0;
    if (o->progress >= 0)
        return o->progress;
    return isatty(2);
}

/* ------------------------------------------------------------ time */

double gc_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int64_t gc_realtime_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

void gc_sleep(double s)
{
    if (s <= 0)
        return;
    struct timespec ts = { (time_t)s, (long)((s - (double)(time_t)s) * 1e9) };
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

/* ------------------------------------------------------------ DDS */

#ifndef GAIT_LOOPBACK_XML
#define GAIT_LOOPBACK_XML ""
#endif

static int file_exists(const char *p)
{
    struct stat st;
    return p && *p && stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

const char *gc_loopback_path(void)
{
    static char buf[PATH_MAX + 64];
    if (file_exists(GAIT_LOOPBACK_XML))
        return GAIT_LOOPBACK_XML;
    /* build tree inside the source tree: <src>/<build>/clients/gait */
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n > 0) {
        exe[n] = 0;
        char *slash = strrchr(exe, '/');
        if (slash) {
            *slash = 0;
            const char *rel[] = { "/../../deploy/cyclonedds/loopback.xml",
                                  "/../deploy/cyclonedds/loopback.xml",
                                  "/../share/gaitid/cyclonedds/loopback.xml" };
            for (size_t i = 0; i < sizeof rel / sizeof rel[0]; i++) {
                snprintf(buf, sizeof buf, "%s%s", exe, rel[i]);
                if (file_exists(buf))
                    return buf;
            }
        }
    }
    return NULL;
}

int gc_check_dds_config(int set_loopback, const char *cmd)
{
    const char *uri = getenv("CYCLONEDDS_URI");
    if (uri && *uri)
        return 0;
    const char *p = set_loopback ? gc_loopback_path() : NULL;
    if (p) {
        char val[PATH_MAX + 80];
        snprintf(val, sizeof val, "file://%s", p);
        setenv("CYCLONEDDS_URI", val, 1);
        return 0;
    }
    fprintf(stderr,
            "gait %s: CYCLONEDDS_URI is not set%s; refusing to start DDS with Cyclone's default\n"
            "  configuration (it multicasts on the external interface). Set\n"
            "  CYCLONEDDS_URI=file://<gaitid>/deploy/cyclonedds/loopback.xml (or a site file).\n",
            cmd, set_loopback ? " and deploy/cyclonedds/loopback.xml was not found" : "");
    return -1;
}

void gc_host_id(char *out, size_t cap)
{
    snprintf(out, cap, "host");
    if (cap > 1 && gethostname(out, cap - 1) != 0)
        snprintf(out, cap, "host");
    out[cap - 1] = 0;
    for (char *p = out; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
              *p == '-' || *p == '.'))
            *p = '-';
}

int gc_open(gc_ctx *c, const gc_opts *o, const char *cmd)
{
    memset(c, 0, sizeof *c);
    c->opts = *o;
    const char *uri = getenv("CYCLONEDDS_URI");
    if (!(uri && *uri)) {
        if (gc_check_dds_config(1, cmd) != 0)
            return -1;
        if (!o->quiet && strcmp(cmd, "demo"))
            fprintf(stderr, "gait %s: CYCLONEDDS_URI is unset: using %s\n", cmd,
                    getenv("CYCLONEDDS_URI"));
    }
    char host[32];
    gc_host_id(host, sizeof host);
    snprintf(c->client_id, sizeof c->client_id, "gait-%s-%ld", host, (long)getpid());
    /* Request ids: unique across runs of the same pid (time-based start). */
    c->next_request_id = (uint64_t)gc_realtime_ns() / 1000u;
    c->pp = dds_create_participant((dds_domainid_t)o->domain, NULL, NULL);
    if (c->pp < 0) {
        fprintf(stderr,
                "gait %s: cannot create a DDS participant on domain %d: %s (Cyclone DDS says "
                "why above: its configuration, CYCLONEDDS_URI, or with DDS Security a file it "
                "could not read or verify)\n",
                cmd, o->domain, dds_strretcode(c->pp));
        return -1;
    }
    return 0;
}

void gc_close(gc_ctx *c)
{
    if (c->pp > 0)
        dds_delete(c->pp);
    c->pp = 0;
}

/* Access control refuses before anything is sent: say which topic and
 * what the identity lacks, which Cyclone's return code alone does not. */
static void security_refused(const char *topic, const char *what)
{
    fprintf(stderr,
            "gait: DDS Security: this participant's permissions do not allow it to %s %s "
            "(its identity lacks the role: gait-security-kit roles)\n",
            what, topic);
}

static void entity_failed(dds_entity_t topic, dds_return_t rc, int writer)
{
    char name[128] = "?";
    if (dds_get_name(topic, name, sizeof name) < 0)
        snprintf(name, sizeof name, "?");
    if (rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY)
        security_refused(name, writer ? "publish" : "subscribe to");
    else
        fprintf(stderr, "gait: cannot create a %s of %s: %s\n", writer ? "writer" : "reader", name,
                dds_strretcode(rc));
}

static gait_proto_topic topic_of_name(const char *name)
{
    for (int t = 0; t < GAIT_TOPIC_COUNT; t++) {
        const char *n = gait_proto_topic_name((gait_proto_topic)t);
        if (n && !strcmp(n, name))
            return (gait_proto_topic)t;
    }
    return GAIT_TOPIC_COUNT;
}

dds_entity_t gc_topic(gc_ctx *c, const dds_topic_descriptor_t *desc, const char *name)
{
    dds_entity_t t = dds_create_topic(c->pp, desc, name, NULL, NULL);
    if (t == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY)
        security_refused(name, "use");
    else if (t < 0)
        fprintf(stderr, "gait: cannot create topic %s: %s\n", name, dds_strretcode(t));
    return t;
}

static dds_qos_t *qos_for(dds_entity_t topic, int role)
{
    char name[128];
    if (dds_get_name(topic, name, sizeof name) < 0)
        return NULL;
    gait_proto_topic t = topic_of_name(name);
    if (t == GAIT_TOPIC_COUNT)
        return NULL;
    return gait_proto_qos(t, role ? GAIT_ROLE_WRITER : GAIT_ROLE_READER);
}

dds_entity_t gc_writer(gc_ctx *c, dds_entity_t topic, gc_qos kind)
{
    (void)kind;
    dds_qos_t *q = qos_for(topic, 1);
    dds_entity_t w = dds_create_writer(c->pp, topic, q, NULL);
    if (q)
        dds_delete_qos(q);
    if (w < 0)
        entity_failed(topic, w, 1);
    return w;
}

dds_entity_t gc_reader(gc_ctx *c, dds_entity_t topic, gc_qos kind)
{
    (void)kind;
    dds_qos_t *q = qos_for(topic, 0);
    dds_entity_t r = dds_create_reader(c->pp, topic, q, NULL);
    if (q)
        dds_delete_qos(q);
    if (r < 0)
        entity_failed(topic, r, 0);
    return r;
}

int gc_wait_matched(dds_entity_t w, dds_entity_t r, double timeout_s)
{
    double t_end = gc_now() + timeout_s;
    for (;;) {
        int ok = 1;
        if (w) {
            dds_publication_matched_status_t st;
            if (dds_get_publication_matched_status(w, &st) < 0 || st.current_count == 0)
                ok = 0;
        }
        if (ok && r) {
            dds_subscription_matched_status_t st;
            if (dds_get_subscription_matched_status(r, &st) < 0 || st.current_count == 0)
                ok = 0;
        }
        if (ok)
            return 0;
        if (gc_now() > t_end)
            return -1;
        gc_sleep(0.01);
    }
}

int gc_no_daemon(const gc_ctx *c, const char *cmd)
{
    fprintf(stderr, "gait %s: no gaitd answered on domain %d within %g s\n", cmd,
            c->opts.domain, c->opts.timeout_s);
    return GAIT_EXIT_NODAEMON;
}

int gc_rpc_open(gc_rpc *r, gc_ctx *c, const dds_topic_descriptor_t *req_desc,
                const char *req_topic, const dds_topic_descriptor_t *rep_desc,
                const char *rep_topic)
{
    memset(r, 0, sizeof *r);
    r->c = c;
    dds_entity_t tq = gc_topic(c, req_desc, req_topic);
    dds_entity_t tr = gc_topic(c, rep_desc, rep_topic);
    if (tq < 0 || tr < 0)
        return -1;
    r->req_w = gc_writer(c, tq, GC_QOS_REQUEST);
    r->rep_r = gc_reader(c, tr, GC_QOS_REPLY);
    if (r->req_w < 0 || r->rep_r < 0)
        return -1;
    r->ws = dds_create_waitset(c->pp);
    r->rc = dds_create_readcondition(r->rep_r, DDS_ANY_STATE);
    if (r->ws < 0 || r->rc < 0 || dds_waitset_attach(r->ws, r->rc, 0) < 0)
        return -1;
    return 0;
}

int gc_rpc_wait_daemon(gc_rpc *r, double timeout_s)
{
    if (gc_wait_matched(r->req_w, r->rep_r, timeout_s) != 0)
        return -1;
    /* Matching is seen from our side first; give the daemon's side the same
     * discovery round trip before the first request (replies are volatile). */
    gc_sleep(0.1);
    return 0;
}

int gc_rpc_wait_reply(gc_rpc *r, uint64_t request_id, void *out, size_t sz,
                      const dds_topic_descriptor_t *desc, double timeout_s)
{
    double t_end = gc_now() + timeout_s;
    void *buf = dds_alloc(sz);
    if (!buf)
        return -1;
    int got = -1;
    while (got < 0) {
        for (;;) {
            void *ptrs[1] = { buf };
            dds_sample_info_t info;
            int n = dds_take(r->rep_r, ptrs, &info, 1, 1);
            if (n <= 0)
                break;
            if (!info.valid_data)
                continue;
            /* Every reply type begins with client_id[64] then request_id. */
            const char *cid = (const char *)buf;
            uint64_t rid;
            memcpy(&rid, (const char *)buf + 64, sizeof rid);
            if (strcmp(cid, r->c->client_id) == 0 && rid == request_id) {
                memcpy(out, buf, sz);
                memset(buf, 0, sz); /* ownership of the contents moved to out */
                got = 0;
                break;
            }
            dds_sample_free(buf, desc, DDS_FREE_CONTENTS);
            memset(buf, 0, sz);
        }
        if (got == 0)
            break;
        double left = t_end - gc_now();
        if (left <= 0)
            break;
        dds_waitset_wait(r->ws, NULL, 0, DDS_SECS(1) < (dds_duration_t)(left * 1e9)
                                             ? DDS_SECS(1)
                                             : (dds_duration_t)(left * 1e9));
    }
    dds_free(buf);
    return got;
}

int gc_rpc_call(gc_rpc *r, const dds_topic_descriptor_t *req_desc, const void *req,
                uint64_t request_id, void *rep, size_t sz, const dds_topic_descriptor_t *rep_desc,
                const char *what, const char *cmd)
{
    memset(rep, 0, sz);
    dds_return_t wr = gait_proto_write(r->req_w, req_desc, req);
    if (wr < 0) {
        fprintf(stderr, "gait %s: cannot send the %s: %s\n", cmd, what, dds_strretcode(wr));
        return GAIT_EXIT_FAIL;
    }
    if (gc_rpc_wait_reply(r, request_id, rep, sz, rep_desc, r->c->opts.timeout_s) != 0) {
        fprintf(stderr, "gait %s: no reply from gaitd on domain %d within %g s\n", cmd,
                r->c->opts.domain, r->c->opts.timeout_s);
        return GAIT_EXIT_NODAEMON;
    }
    return 0;
}

void gc_rpc_close(gc_rpc *r)
{
    if (r->ws > 0)
        dds_delete(r->ws);
    if (r->rc > 0)
        dds_delete(r->rc);
    if (r->req_w > 0)
        dds_delete(r->req_w);
    if (r->rep_r > 0)
        dds_delete(r->rep_r);
    memset(r, 0, sizeof *r);
}

/* ------------------------------------------------------------ status, results */

/* Take gaitd's DaemonStatus samples until one is accepted (any valid one
 * when accept is NULL) or timeout_s passes; the last one taken stays in
 * *st (memset first; the caller frees its contents). 0 when accepted. */
static int status_until(gc_ctx *c, double timeout_s,
                        int (*accept)(const gait_v1_DaemonStatus *st, int64_t arg), int64_t arg,
                        gait_v1_DaemonStatus *st)
{
    memset(st, 0, sizeof *st);
    dds_entity_t t = gc_topic(c, &gait_v1_DaemonStatus_desc,
                              gait_proto_topic_name(GAIT_TOPIC_DAEMON_STATUS));
    if (t < 0)
        return -1;
    dds_entity_t rd = gc_reader(c, t, GC_QOS_STATUS);
    if (rd < 0)
        return -1;
    dds_entity_t ws = dds_create_waitset(c->pp);
    dds_entity_t cond = dds_create_readcondition(rd, DDS_ANY_STATE);
    dds_waitset_attach(ws, cond, 0);
    double t_end = gc_now() + timeout_s;
    int rc = -1;
    while (rc < 0 && gc_now() < t_end) {
        dds_waitset_wait(ws, NULL, 0, DDS_MSECS(100));
        void *ptrs[1] = { st };
        dds_sample_info_t info;
        while (dds_take(rd, ptrs, &info, 1, 1) > 0)
            if (info.valid_data && (!accept || accept(st, arg)))
                rc = 0;
    }
    dds_delete(ws);
    dds_delete(rd);
    return rc;
}

int gc_get_status(gc_ctx *c, gait_v1_DaemonStatus *out, double timeout_s)
{
    return status_until(c, timeout_s, NULL, 0, out);
}

void gc_print_candidates_json(FILE *f, const dds_sequence_gait_v1_Candidate *c)
{
    fputs("[", f);
    for (uint32_t i = 0; i < c->_length; i++) {
        fprintf(f, "%s{\"subject\":", i ? "," : "");
        gc_json_str(f, c->_buffer[i].subject_id);
        fprintf(f, ",\"score\":%.4f,\"distance\":%.4f}", (double)c->_buffer[i].score,
                (double)c->_buffer[i].distance);
    }
    fputs("]", f);
}

/* "name":value, with null for NaN */
static void json_num(FILE *f, const char *name, double v)
{
    fprintf(f, "\"%s\":", name);
    gc_json_num(f, "%.4g", v);
    fputc(',', f);
}

int gc_worst_deviation(const gait_v1_Deviation *dev, uint32_t n, gait_v1_DeviationReference ref)
{
    int worst = -1;
    double wv = -INFINITY;
    for (uint32_t i = 0; i < n; i++) {
        const gait_v1_Deviation *d = &dev[i];
        double v = ref == gait_v1_REFERENCE_OWN_BASELINE ? d->gps_deg : d->z;
        if (d->reference == ref && isfinite(v) && v > wv) {
            wv = v;
            worst = (int)i;
        }
    }
    return worst;
}

void gc_print_deviations_json(FILE *f, const gait_v1_Deviation *dev, uint32_t n)
{
    fputc('[', f);
    for (uint32_t i = 0; i < n; i++) {
        const gait_v1_Deviation *d = &dev[i];
        fprintf(f, "%s{\"reference\":\"%s\",\"channel\":\"%s\",\"side\":\"%s\",", i ? "," : "",
                d->reference == gait_v1_REFERENCE_OWN_BASELINE ? "own_baseline" : "normative",
                gc_channel_name(d->channel), gc_side_name(d->side));
        json_num(f, "gps_deg", (double)d->gps_deg);
        fprintf(f, "\"z\":");
        if (isfinite(d->z))
            fprintf(f, "%.3f}", (double)d->z);
        else
            fprintf(f, "null}");
    }
    fputc(']', f);
}

void gc_print_result(FILE *f, const gait_v1_IdentifyResult *r, int json)
{
    const gait_v1_Candidate *best = r->candidates._length ? &r->candidates._buffer[0] : NULL;
    int worst = gc_worst_deviation(r->deviations._buffer, r->deviations._length,
                                   gait_v1_REFERENCE_NORMATIVE);
    int own = gc_worst_deviation(r->deviations._buffer, r->deviations._length,
                                 gait_v1_REFERENCE_OWN_BASELINE);
    if (json) {
        fprintf(f, "{\"stream\":");
        gc_json_str(f, r->stream_id);
        fprintf(f,
                ",\"stride\":%u,\"revision\":%u,\"refined\":%s,\"rescored\":%s,\"final\":%s,"
                "\"side\":\"%s\",\"decision\":\"%s\",\"reason\":\"%s\",\"subject\":",
                r->stride_index, r->revision, r->refined ? "true" : "false",
                r->rescored ? "true" : "false", r->final ? "true" : "false",
                gc_side_name(r->side), gc_decision_name(r->decision),
                gc_reason_name(r->reason));
        gc_json_str(f, r->decision == gait_v1_DECISION_MATCH && best ? best->subject_id : "");
        fputc(',', f);
        json_num(f, "score", best ? (double)best->score : NAN);
        json_num(f, "threshold", (double)r->threshold);
        json_num(f, "latency_ms", (double)r->latency_ms);
        json_num(f, "quality", (double)r->stride_quality);
        json_num(f, "gps_deg", (double)r->gps_overall_deg);
        json_num(f, "gdi", (double)r->gdi);
        fprintf(f, "\"baseline_subject\":");
        gc_json_str(f, r->baseline_subject);
        fputc(',', f);
        json_num(f, "baseline_gps_deg", (double)r->baseline_gps_deg);
        {
            /* per kilogram; forces estimated (gait/v1 StrideKinetics);
             * per leg [left, right] */
            const gait_v1_StrideKinetics *k = &r->kinetics;
            const struct {
                const char *name;
                const float *v;
            } legs[] = { { "j2_hip", k->j2_hip },     { "j2_knee", k->j2_knee },
                         { "j2_ankle", k->j2_ankle }, { "work_pos", k->work_pos },
                         { "work_neg", k->work_neg } };
            fprintf(f, "\"kinetics\":{");
            for (size_t q = 0; q < sizeof legs / sizeof legs[0]; q++) {
                fprintf(f, "\"%s\":[", legs[q].name);
                gc_json_num(f, "%.4g", (double)legs[q].v[0]);
                fputc(',', f);
                gc_json_num(f, "%.4g", (double)legs[q].v[1]);
                fprintf(f, "],");
            }
            json_num(f, "j3_total", (double)k->j3_total);
            json_num(f, "j4_total", (double)k->j4_total);
            json_num(f, "com_loss", (double)k->com_loss);
            json_num(f, "measured", (double)k->measured);
            fprintf(f, "\"prosthesis\":%s},", k->prosthesis ? "true" : "false");
        }
        if (r->refined) {
            /* the model fit of a refined revision (gait/v1 FitSummary) */
            fprintf(f, "\"fit\":{\"model\":\"%s\",\"converged\":%s,",
                    r->fit.model == gait_v1_MODEL_5_LINK   ? "5-link"
                    : r->fit.model == gait_v1_MODEL_9_LINK ? "9-link"
                                                           : "7-link",
                    r->fit.converged ? "true" : "false");
            json_num(f, "rms_deg", (double)r->fit.rms_deg);
            json_num(f, "rms_pos_cm", (double)r->fit.rms_pos_cm);
            fprintf(f, "\"iterations\":%u,\"fine_control\":%s,", (unsigned)r->fit.iterations,
                    r->fit.fine_control ? "true" : "false");
            /* the parameters that ended on their bounds, by name */
            static const char *const pname[6] = { "thigh_mass", "shank_mass", "foot_mass", "track_effort",
                                                  "step_time_a", "step_time_b" };
            fprintf(f, "\"at_bound\":[");
            for (int q = 0, n = 0; q < 6; q++)
                if (r->fit.at_bound & (1u << q))
                    fprintf(f, "%s\"%s\"", n++ ? "," : "", pname[q]);
            fprintf(f, "],");
            /* the fitted parameters: arrays of thigh, shank, foot; steps A, B */
            const struct {
                const char *name;
                const float *v;
                int n;
            } arr[] = { { "mass_scale_log", r->fit.mass_scale_log, 3 },
                        { "mass_scale_log_sigma", r->fit.mass_scale_log_sigma, 3 },
                        { "step_time_s", r->fit.step_time_s, 2 },
                        { "step_time_obs_s", r->fit.step_time_obs_s, 2 } };
            for (size_t q = 0; q < sizeof arr / sizeof arr[0]; q++) {
                fprintf(f, "\"%s\":[", arr[q].name);
                for (int i = 0; i < arr[q].n; i++) {
                    gc_json_num(f, "%.5g", (double)arr[q].v[i]);
                    if (i + 1 < arr[q].n)
                        fputc(',', f);
                }
                fprintf(f, "],");
            }
            json_num(f, "track_effort_log10", (double)r->fit.track_effort_log10);
            json_num(f, "track_effort_log10_sigma", (double)r->fit.track_effort_log10_sigma);
            fprintf(f, "\"segment_mass_kg\":{");
            static const char *const segn[4] = { "trunk", "thigh", "shank", "foot" };
            for (int q = 0; q < 4; q++) {
                fprintf(f, "\"%s\":", segn[q]);
                gc_json_num(f, "%.5g", (double)r->fit.segment_mass_kg[q]);
                if (q < 3)
                    fputc(',', f);
            }
            fprintf(f, "}},");
        }
        fprintf(f, "\"candidates\":");
        gc_print_candidates_json(f, &r->candidates);
        fprintf(f, ",\"deviations\":");
        gc_print_deviations_json(f, r->deviations._buffer, r->deviations._length);
        fprintf(f, "}\n");
    } else {
        char dev[64] = "-";
        if (worst >= 0)
            snprintf(dev, sizeof dev, "%s/%s z=%.1f",
                     gc_channel_name(r->deviations._buffer[worst].channel),
                     gc_side_name(r->deviations._buffer[worst].side),
                     (double)r->deviations._buffer[worst].z);
        /* against the walker's own enrolled strides: overall, and the joint
         * furthest from them */
        char chg[128] = "", joint[48] = "";
        if (own >= 0)
            snprintf(joint, sizeof joint, ", %s %.1f",
                     gc_channel_name(r->deviations._buffer[own].channel),
                     (double)r->deviations._buffer[own].gps_deg);
        if (r->baseline_subject[0])
            snprintf(chg, sizeof chg, " own %s: GPS %.1f%s", r->baseline_subject,
                     (double)r->baseline_gps_deg, joint);
        /* F final; R rescored with the whole walk's body dimensions */
        fprintf(f, "%-20s stride %3u r%u%s%s %-5s %-9s %-20s score %.3f GPS %5.1f GDI %5.1f (%s)%s %.1f ms\n",
                r->stream_id, r->stride_index, r->revision, r->final ? "F" : " ",
                r->rescored ? "R" : " ",
                gc_side_name(r->side), gc_decision_name(r->decision),
                best ? best->subject_id : "-", best ? (double)best->score : 0.0,
                (double)r->gps_overall_deg, (double)r->gdi, dev, chg, (double)r->latency_ms);
    }
}

/* a status published after `after_ns` with no retraining pending */
static int trained_after(const gait_v1_DaemonStatus *st, int64_t after_ns)
{
    return st->now_ns > after_ns && st->model_pending == 0 && !st->retraining;
}

int gc_wait_trained(gc_ctx *c, double timeout_s)
{
    /* a status that reflects every enrollment acknowledged before now */
    gait_v1_DaemonStatus st;
    int rc = status_until(c, timeout_s, trained_after, gc_realtime_ns(), &st);
    dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    return rc;
}

int gc_wait_model(gc_ctx *c, const char *subject, const gait_v1_StrideRecord *strides, size_t n,
                  double timeout_s)
{
    (void)subject;
    (void)strides;
    (void)n;
    return gc_wait_trained(c, timeout_s);
}

/* ------------------------------------------------------------ names */

const char *gc_reason_name(int r)
{
    const char *n = gait_proto_reason_name((gait_v1_Reason)r);
    return n ? n : "?";
}

const char *gc_decision_name(int d)
{
    const char *n = gait_proto_decision_name((gait_v1_Decision)d);
    return n ? n : "?";
}

const char *gc_status_name(int s)
{
    const char *n = gait_proto_status_name((gait_v1_Status)s);
    return n ? n : "?";
}

const char *gc_health_name(int h)
{
    const char *n = gait_proto_health_name((gait_v1_Health)h);
    return n ? n : "?";
}

const char *gc_joint_name(int j)
{
    const char *n = gait_proto_joint_name((gait_v1_Joint)j);
    return n ? n : "?";
}

const char *gc_side_name(int s)
{
    switch (s) {
    case gait_v1_SIDE_LEFT:
        return "left";
    case gait_v1_SIDE_RIGHT:
        return "right";
    default:
        return "-";
    }
}

const char *gc_channel_name(int ch)
{
    static const char *names[] = { "trunk", "pelvis", "thigh", "shank",
                                   "foot",  "hip",    "knee",  "ankle" };
    return ch >= 0 && ch < (int)(sizeof names / sizeof names[0]) ? names[ch] : "?";
}

int gc_exit_for_status(int status)
{
    switch (status) {
    case gait_v1_STATUS_OK:
        return GAIT_EXIT_OK;
    case gait_v1_STATUS_NOT_FOUND:
        return GAIT_EXIT_NOTFOUND;
    case gait_v1_STATUS_INVALID:
    case gait_v1_STATUS_INTERNAL:
        return GAIT_EXIT_FAIL;
    default: /* EXISTS, REFUSED_QUALITY, LIMIT, TIMEOUT, SHUTTING_DOWN */
        return GAIT_EXIT_REFUSED;
    }
}

void gc_json_num(FILE *f, const char *fmt, double v)
{
    if (isfinite(v))
        fprintf(f, fmt, v);
    else
        fputs("null", f);
}

void gc_json_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (const unsigned char *p = (const unsigned char *)(s ? s : ""); *p; p++) {
        if (*p == '"' || *p == '\\')
            fprintf(f, "\\%c", *p);
        else if (*p < 0x20)
            fprintf(f, "\\u%04x", *p);
        else
            fputc(*p, f);
    }
    fputc('"', f);
}

int gc_valid_id(const char *s)
{
    size_t n = s ? strlen(s) : 0;
    if (n < 1 || n > gait_v1_ID_LEN)
        return 0;
    for (size_t i = 0; i < n; i++) {
        char ch = s[i];
        if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
              strchr("._:@/-", ch)))
            return 0;
    }
    return 1;
}

/* ------------------------------------------------------------ trials */

int gc_input_file(const char *cmd, const char *path, const char *what)
{
    struct stat sb;
    const char *why = NULL;
    int code = GAIT_EXIT_FAIL;
    if (!path || stat(path, &sb) != 0) {
        int e = path ? errno : ENOENT;
        why = strerror(e);
        if (e == ENOENT || e == ENOTDIR) {
            why = "no such file";
            code = GAIT_EXIT_NOTFOUND;
        }
    } else if (S_ISDIR(sb.st_mode)) {
        why = "a folder, not a file";
    } else if (!S_ISREG(sb.st_mode)) {
        why = S_ISFIFO(sb.st_mode) ? "a named pipe, not a regular file"
                                   : "not a regular file (a socket or device)";
    } else if (access(path, R_OK) != 0) {
        why = strerror(errno);
    }
    if (!why)
        return 0;
    fprintf(stderr, "gait %s: %s: %s%s%s%s\n", cmd, path ? path : "", why, what ? " (" : "",
            what ? what : "", what ? ")" : "");
    return code;
}

void gc_file_error(const char *cmd, const char *what, const char *path, const char *msg)
{
    const char *p = path ? path : "", *m = msg ? msg : "";
    const char *base = strrchr(p, '/') ? strrchr(p, '/') + 1 : p;
    const char *names[2] = { p, base };
    for (int k = 0; k < 2; k++) {
        size_t n = strlen(names[k]);
        if (n && !strncmp(m, names[k], n) && m[n] == ':') {
            m += n + 1;
            while (*m == ' ')
                m++;
            break;
        }
    }
    fprintf(stderr, "gait %s: %s%s%s: %s\n", cmd, what ? what : "", what ? " " : "", p, m);
}

int gc_input_files(const char *cmd, char *const *files, int n, const char *what)
{
    for (int i = 0; i < n; i++) {
        int rc = gc_input_file(cmd, files[i], what);
        if (rc)
            return rc;
    }
    return 0;
}

int gc_trial_read(const char *path, gait_trial **out, const char *cmd)
{
    int rc = gc_input_file(cmd, path, NULL);
    if (rc)
        return rc;
    gait_error err;
    gait_error_clear(&err);
    rc = gait_trial_read(path, out, &err);
    if (rc != 0) {
        fprintf(stderr, "gait %s: %s\n", cmd, err.msg[0] ? err.msg : gait_strerror(rc));
        return GAIT_EXIT_FAIL;
    }
    return 0;
}

void gc_strides_free(gait_v1_StrideRecord *s, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        dds_free(s[i].curves._buffer);
        s[i].curves._buffer = NULL;
        s[i].curves._length = s[i].curves._maximum = 0;
    }
}

/* The wire form of a stride: gait_wire_stride_to_record (proto/gait_wire.h),
 * gaitd's own, with the curves in memory the record releases. */
int gc_stride_record(const struct gait_stride *s, gait_v1_StrideRecord *r)
{
    gait_v1_AngleCurve *c = dds_alloc(sizeof *c * gait_v1_CURVES_MAX);
    if (!c)
        return -1;
    gait_wire_stride_to_record(s, 0, r, c, gait_v1_CURVES_MAX);
    r->curves._release = true;
    return 0;
}

int gc_trial_strides(const gait_trial *t, const gait_kin_options *ko, gait_v1_StrideRecord *out,
                     size_t cap, const char *cmd, const char *path)
{
    gait_kin_result *res = NULL;
    gait_error err;
    gait_error_clear(&err);
    int rc = gait_kin_analyse_trial(t, ko, &res, &err); /* NULL: the defaults */
    if (rc != 0) {
        gc_file_error(cmd, NULL, path, err.msg[0] ? err.msg : gait_strerror(rc));
        return -1;
    }
    size_t n = gait_kin_result_n_strides(res);
    size_t k = 0;
    for (; k < n && k < cap; k++)
        if (gc_stride_record(gait_kin_result_stride(res, k), &out[k])) {
            fprintf(stderr, "gait %s: %s: out of memory\n", cmd, path);
            gc_strides_free(out, k);
            gait_kin_result_free(res);
            return -1;
        }
    gait_kin_result_free(res);
    return (int)k;
}

/* Kinect labels -> wire joints (the by-label fallback and the joints the
 * canonical set of gait/kin.h does not have: spine mid, head). */
static const struct {
    const char *label;
    int joint;
} kinect_map[] = {
    { GAIT_KINECT_LABEL_SPINE_BASE, gait_v1_JOINT_PELVIS },
    { GAIT_KINECT_LABEL_SPINE_MID, gait_v1_JOINT_SPINE_MID },
    { GAIT_KINECT_LABEL_NECK, gait_v1_JOINT_NECK },
    { GAIT_KINECT_LABEL_HEAD, gait_v1_JOINT_HEAD },
    { GAIT_KINECT_LABEL_SHOULDER_L, gait_v1_JOINT_SHOULDER_L },
    { GAIT_KINECT_LABEL_SHOULDER_R, gait_v1_JOINT_SHOULDER_R },
    { GAIT_KINECT_LABEL_HIP_L, gait_v1_JOINT_HIP_L },
    { GAIT_KINECT_LABEL_HIP_R, gait_v1_JOINT_HIP_R },
    { GAIT_KINECT_LABEL_KNEE_L, gait_v1_JOINT_KNEE_L },
    { GAIT_KINECT_LABEL_KNEE_R, gait_v1_JOINT_KNEE_R },
    { GAIT_KINECT_LABEL_ANKLE_L, gait_v1_JOINT_ANKLE_L },
    { GAIT_KINECT_LABEL_ANKLE_R, gait_v1_JOINT_ANKLE_R },
    { GAIT_KINECT_LABEL_FOOT_L, gait_v1_JOINT_TOE_L },
    { GAIT_KINECT_LABEL_FOOT_R, gait_v1_JOINT_TOE_R },
};

int gc_wire_of_kin(int j)
{
    switch (j) {
    case GAIT_JOINT_PELVIS: return gait_v1_JOINT_PELVIS;
    case GAIT_JOINT_NECK: return gait_v1_JOINT_NECK;
    case GAIT_JOINT_HIP_L: return gait_v1_JOINT_HIP_L;
    case GAIT_JOINT_KNEE_L: return gait_v1_JOINT_KNEE_L;
    case GAIT_JOINT_ANKLE_L: return gait_v1_JOINT_ANKLE_L;
    case GAIT_JOINT_HEEL_L: return gait_v1_JOINT_HEEL_L;
    case GAIT_JOINT_TOE_L: return gait_v1_JOINT_TOE_L;
    case GAIT_JOINT_SHOULDER_L: return gait_v1_JOINT_SHOULDER_L;
    case GAIT_JOINT_HIP_R: return gait_v1_JOINT_HIP_R;
    case GAIT_JOINT_KNEE_R: return gait_v1_JOINT_KNEE_R;
    case GAIT_JOINT_ANKLE_R: return gait_v1_JOINT_ANKLE_R;
    case GAIT_JOINT_HEEL_R: return gait_v1_JOINT_HEEL_R;
    case GAIT_JOINT_TOE_R: return gait_v1_JOINT_TOE_R;
    case GAIT_JOINT_SHOULDER_R: return gait_v1_JOINT_SHOULDER_R;
    case GAIT_JOINT_PELVIS_UP: return gait_v1_JOINT_PELVIS_UP;
    default: return -1;
    }
}

static int axis_of(int axis, int sign)
{
    if (axis < 0 || axis > 2)
        return gait_v1_AXIS_UNKNOWN;
    return 1 + 2 * axis + (sign < 0 ? 1 : 0);
}

/* Whether joint j has a sample anywhere: a labelled point that is never
 * valid (gait synth's shoulders) is not streamed, else the replay would
 * have to send a made-up position for it in every frame. */
static int any_finite(const double *xyz, size_t nf, size_t stride, size_t j)
{
    for (size_t f = 0; f < nf; f++) {
        const double *p = xyz + (f * stride + j) * 3;
        if (isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]))
            return 1;
    }
    return 0;
}

int gc_frames_from_trial(const gait_trial *t, const gait_kin_options *ko, gc_frames *out,
                         const char *cmd, const char *path)
{
    memset(out, 0, sizeof *out);
    size_t nf = gait_trial_n_frames(t);
    if (nf == 0) {
        fprintf(stderr, "gait %s: %s: no frames\n", cmd, path);
        return -1;
    }
    out->n_frames = nf;
    out->rate_hz = gait_trial_rate(t);
    int sign = 0;
    int ax = gait_trial_up_axis(t, &sign);
    out->up_axis = axis_of(ax, sign);
    snprintf(out->name, sizeof out->name, "%s", path);
    out->xyz = malloc(nf * gait_v1_JOINT_COUNT * 3 * sizeof(double));
    if (!out->xyz) {
        fprintf(stderr, "gait %s: out of memory\n", cmd);
        return -1;
    }
    for (size_t i = 0; i < nf * gait_v1_JOINT_COUNT * 3; i++)
        out->xyz[i] = NAN;

    int done = 0, contradicted = 0;
    {
        gait_kin_joints *kj = NULL;
        gait_error err;
        gait_error_clear(&err);
        if (gait_kin_joints_from_trial(t, ko, &kj, &err) == 0 && kj->n_frames == nf) {
            for (int j = 0; j < GAIT_JOINT_COUNT; j++) {
                int w = gc_wire_of_kin(j);
                if (w < 0 || !kj->present[j] || !any_finite(kj->xyz, nf, GAIT_JOINT_COUNT, j))
                    continue;
                out->joint_mask |= 1u << w;
                for (size_t f = 0; f < nf; f++)
                    memcpy(&out->xyz[(f * gait_v1_JOINT_COUNT + (size_t)w) * 3],
                           &kj->xyz[(f * GAIT_JOINT_COUNT + (size_t)j) * 3], 3 * sizeof(double));
            }
            /* the joints' vertical where the trial's was a format's convention
             * the body contradicts (a Z-up lab's TRC): gaitd infers it when
             * no lab axis is */
            if (out->up_axis == gait_v1_AXIS_UNKNOWN || kj->up_contradicted)
                out->up_axis = axis_of(kj->up_axis, kj->up_sign);
            contradicted = kj->up_contradicted;
            done = 1;
        }
        gait_kin_joints_free(kj);
    }
    /* By label: the Kinect joints (all of them when the canonical mapping
     * fails, else the spine-mid and head it does not carry). */
    for (size_t k = 0; k < sizeof kinect_map / sizeof kinect_map[0]; k++) {
        int w = kinect_map[k].joint;
        if (done && w != gait_v1_JOINT_SPINE_MID && w != gait_v1_JOINT_HEAD)
            continue;
        int p = gait_trial_find(t, kinect_map[k].label);
        if (p < 0 || !any_finite(gait_trial_point(t, 0, 0), nf, gait_trial_n_points(t), (size_t)p))
            continue;
        out->joint_mask |= 1u << w;
        for (size_t f = 0; f < nf; f++) {
            const double *x = gait_trial_point(t, f, (size_t)p);
            memcpy(&out->xyz[(f * gait_v1_JOINT_COUNT + (size_t)w) * 3], x, 3 * sizeof(double));
        }
    }
    if (!out->joint_mask) {
        fprintf(stderr,
                "gait %s: %s: no canonical joint found (labels not recognised)\n", cmd, path);
        gc_frames_free(out);
        return -1;
    }
    if (out->up_axis == gait_v1_AXIS_UNKNOWN && !contradicted)
        out->up_axis = gait_v1_AXIS_Y_POS; /* Kinect, OpenSim convention */
    return 0;
}

void gc_frames_free(gc_frames *f)
{
    free(f->xyz);
    f->xyz = NULL;
    free(f->foot);
    f->foot = NULL;
    free(f->plates);
    f->plates = NULL;
    f->n_plates = 0;
}

int gc_frames_plates(const gait_trial *t, gc_frames *f, const char *cmd, const char *path)
{
    size_t np = gait_trial_n_plates(t);
    if (np == 0 || gait_trial_plate_samples(t) == 0)
        return 0;
    if (np > gait_v1_PLATES_MAX) {
        fprintf(stderr, "gait %s: %s: %zu force plates, a Frame carries %u (sent without forces)\n", cmd,
                path, np, (unsigned)gait_v1_PLATES_MAX);
        return -1;
    }
    double *pv = malloc(f->n_frames * np * GAIT_DYN_FOOT_VALUES * sizeof *pv);
    if (!pv) {
        fprintf(stderr, "gait %s: %s: out of memory for its plates\n", cmd, path);
        return -1;
    }
    /* the lab's up axis (gait_v1_Axis: +x, -x, +y, ...) */
    double up[3] = { 0.0, 0.0, 0.0 };
    int ax = f->up_axis > 0 ? (f->up_axis - 1) / 2 : 1;
    up[ax] = f->up_axis > 0 && (f->up_axis - 1) % 2 ? -1.0 : 1.0;
    double t0 = gait_trial_start_time(t), dt = 1.0 / f->rate_hz;
    for (size_t i = 0; i < f->n_frames; i++)
        for (size_t p = 0; p < np; p++) {
            double *v = &pv[(i * np + p) * GAIT_DYN_FOOT_VALUES], w;
            gait_error err;
            if (gait_dyn_plate_at(t, p, t0 + (double)i * dt, dt, up, v, &w, &err) || !(w > 0.0))
                for (int k = 0; k < GAIT_DYN_FOOT_VALUES; k++)
                    v[k] = NAN;
        }
    free(f->plates);
    f->plates = pv;
    f->n_plates = np;
    return 0;
}

int gc_frames_foot_forces(gait_trial *t, const gait_kin_options *ko, gc_frames *f,
                          const char *cmd, const char *path)
{
    gait_error err;
    gait_error_clear(&err);
    double *foot = NULL;
    if (dy_trial_foot_forces(t, ko, f->n_frames, f->rate_hz, &foot, &err)) {
        fprintf(stderr, "gait %s: %s: its force plates per foot: %s (sent without forces)\n",
                cmd, path, err.msg);
        return -1;
    }
    free(f->foot);
    f->foot = foot;
    return 0;
}

int gc_identify(gc_ctx *c, const char *cmd, gait_v1_StrideRecord *strides, uint32_t n,
                const gc_identify_args *a, gait_v1_IdentifyReply *rep)
{
    gc_rpc rpc;
    if (gc_rpc_open(&rpc, c, &gait_v1_IdentifyRequest_desc,
                    gait_proto_topic_name(GAIT_TOPIC_IDENTIFY_REQUEST), &gait_v1_IdentifyReply_desc,
                    gait_proto_topic_name(GAIT_TOPIC_IDENTIFY_REPLY)) != 0)
        return GAIT_EXIT_FAIL;
    int rc = GAIT_EXIT_FAIL;
    if (gc_rpc_wait_daemon(&rpc, c->opts.timeout_s) != 0) {
        rc = gc_no_daemon(c, cmd);
        goto out;
    }
    gait_v1_IdentifyRequest req;
    memset(&req, 0, sizeof req);
    snprintf(req.client_id, sizeof req.client_id, "%s", c->client_id);
    req.request_id = c->next_request_id++;
    req.strides._buffer = strides;
    req.strides._length = req.strides._maximum = n;
    req.top_k = a->top_k;
    req.height_m = a->height_m;
    req.body_mass_kg = a->body_mass_kg;
    gait_proto_set_string(req.claimed_subject_id, sizeof req.claimed_subject_id,
                          a->claimed ? a->claimed : "");
    rc = gc_rpc_call(&rpc, &gait_v1_IdentifyRequest_desc, &req, req.request_id, rep, sizeof *rep,
                     &gait_v1_IdentifyReply_desc, "request", cmd);
out:
    gc_rpc_close(&rpc);
    return rc;
}

int gc_take_results(dds_entity_t rd, gait_v1_IdentifyResult *buf,
                    void (*fn)(const gait_v1_IdentifyResult *r, void *arg), void *arg)
{
    int n = 0;
    for (;;) {
        void *ptrs[1] = { buf };
        dds_sample_info_t info;
        if (dds_take(rd, ptrs, &info, 1, 1) <= 0)
            break;
        if (!info.valid_data)
            continue;
        n++;
        fn(buf, arg);
    }
    return n;
}
