/* Integration harness, DDS part: readiness, DaemonStatus counters, the
 * gallery, enrollments, synthetic Kinect CSV files, built on the client's
 * plumbing (clients/ddsclient.h). Every test passes the built gaitd and gait
 * binaries as arguments and a domain id of its own. */
#ifndef GAIT_IT_HELP_H
#define GAIT_IT_HELP_H

#include "ddsclient.h"
#include "gait_proto.h"
#include "proc.h"

#include <signal.h>
#include <sys/wait.h>

typedef struct it_env {
    const char *gaitd;     /* argv[1] */
    const char *gait;      /* argv[2] */
    int domain;            /* argv[3] */
    char uri[IT_PATH_MAX]; /* CYCLONEDDS_URI */
} it_env;

/* Parse "TEST gaitd gait domain", check CYCLONEDDS_URI (loopback), init. */
void it_env_init(it_env *e, int argc, char **argv, const char *name, unsigned alarm_s);

/* Start gaitd on e->domain in state_dir with extra options (NULL-terminated
 * "--key", "value" pairs) and wait until it is ready (sd_notify READY=1 or
 * a DaemonStatus with health OK); fails the test otherwise. */
void it_gaitd_start(it_daemon *d, const it_env *e, gc_ctx *ctx, const char *state_dir,
                    const char *const *extra, double timeout_s);

/* SIGTERM gaitd and wait up to timeout_s for it to exit with status 0;
 * fails the test (gaitd's log printed) otherwise. */
void it_gaitd_stop_clean(it_daemon *d, double timeout_s);

/* Open a DDS context on e->domain. */
void it_ctx(gc_ctx *ctx, const it_env *e, double timeout_s);

/* The next DaemonStatus published after `after_ns` (UTC), 0 when one came. */
int it_status_after(gc_ctx *ctx, gait_v1_DaemonStatus *st, int64_t after_ns, double timeout_s);
unsigned long long it_reason_count(const gait_v1_DaemonStatus *st, int reason);
void it_print_status(const gait_v1_DaemonStatus *st);

/* Write a trial with Kinect labels as a UCalgary GeometricPositions CSV. */
void it_write_kinect_csv(const char *path, const gait_trial *t);
/* Synthetic walkers: dir/synthNN_runR.csv for subjects 0..n-1 and runs 1, 2
 * (duration_s each); paths[k][r-1] filled (caller-sized IT_PATH_MAX). */
void it_synth_population(const char *dir, int n, double duration_s,
                         char (*paths)[2][IT_PATH_MAX]);

/* The enrollment request/reply endpoints, gaitd's found within 10 s;
 * fails the test otherwise. */
void it_enroll_rpc_open(gc_rpc *rpc, gc_ctx *ctx);
/* Up to cap strides of synthetic walker `walker`, walk `run` (10 s, 30 Hz):
 * their number (> 0); fails the test otherwise. gc_strides_free them. */
int it_synth_strides(int walker, int run, gait_v1_StrideRecord *out, int cap);

/* Enroll subject from strides: the EnrollReply status, -1 without a reply. */
int it_enroll_strides(gc_rpc *rpc, const char *subject, const gait_v1_StrideRecord *s,
                      size_t n, double timeout_s);
/* Enroll walker k of a synthetic population (it_synth_population) as
 * ids[k] from the strides of its run 1, for k < n, then wait until gaitd's
 * model includes the last one; fails the test otherwise. */
void it_enroll_population(gc_ctx *ctx, char (*paths)[2][IT_PATH_MAX], int n, char (*ids)[64]);
/* Start `gait replay` of the n walkers' run 2 as streams prefix0..,
 * at rate x real time: its PID. */
pid_t it_replay_spawn(const it_env *e, char (*paths)[2][IT_PATH_MAX], int n, const char *prefix,
                      const char *rate);

/* A reader of gaitd's IdentifyResults (the result QoS); fails the test
 * otherwise. */
dds_entity_t it_result_reader(gc_ctx *ctx);

/* The set-up of the tests of live streams: gaitd started on state with
 * the extra options (NULL-terminated, or NULL), walker k of the n in paths
 * enrolled as ids[k] = id_fmt % (k + 1) from its run 1 (it_enroll_population),
 * and a reader of the results opened before any stream starts: the
 * reader. Fails the test otherwise. */
dds_entity_t it_gaitd_with_population(it_daemon *d, const it_env *e, gc_ctx *ctx,
                                      const char *state, const char *const *extra,
                                      char (*paths)[2][IT_PATH_MAX], int n, const char *id_fmt,
                                      char (*ids)[64]);

/* Take IdentifyResults from rd while `gait replay` (rp) runs, then until
 * none has come for quiet_s (early_s instead once done(arg) says every
 * expected result is in; done may be NULL), at most limit_s in all: fn for
 * each valid sample. Fails the test when the replay fails or does not
 * finish. The seconds from the call to the replay's end. */
/* The IdentifyResults rd holds now, each to fn; their number. */
int it_take_available(dds_entity_t rd, void (*fn)(const gait_v1_IdentifyResult *r, void *arg),
                      void *arg);
double it_take_results(dds_entity_t rd, pid_t rp, double limit_s, double quiet_s, double early_s,
                       void (*fn)(const gait_v1_IdentifyResult *r, void *arg),
                       int (*done)(void *arg), void *arg);

/* Gallery LIST into ids (at most cap); number listed, -1 without a reply. */
int it_gallery_list(gc_ctx *ctx, char (*ids)[64], int cap, double timeout_s);
/* A deletion of subject as a raw request (the id unchecked): topic
 * GAIT_TOPIC_GALLERY_DELETE, or GAIT_TOPIC_GALLERY_QUERY's older
 * GALLERY_DELETE (gaitd's gallery_query_delete). The reply's status, its
 * reason in reason; -1 without a reply. */
int it_delete_request(gc_ctx *ctx, gait_proto_topic topic, const char *subject, char *reason,
                      size_t cap, double timeout_s);
/* 1 when id is one of the n ids */
int it_in_list(char (*ids)[64], int n, const char *id);

/* The final results of one stream by stride index: how many, the top
 * candidate and its score. */
#define IT_MAX_STRIDES 64
typedef struct it_seen {
    int n;
    double score[IT_MAX_STRIDES];
    char top[IT_MAX_STRIDES][64];
    int has[IT_MAX_STRIDES];
} it_seen;
/* r into s when it is final and has candidates (a stride counted once). */
void it_seen_add(it_seen *s, const gait_v1_IdentifyResult *r);

/* The strides the batch analysis (gait_kin_analyse_trial, default
 * options) finds in the trial file: what a live stream of it must answer,
 * every one; fails the test when the file cannot be analysed. */
int it_batch_strides(const char *path);

/* `gait enroll --subject ids[k] files[k]` for each of the n, then until
 * gaitd's model (retrained in the background) holds a template of each,
 * at most 60 s: the templates in it. Fails the test otherwise. */
unsigned it_enroll_files(const it_env *e, gc_ctx *ctx, const char *const *ids,
                         const char *const *files, int n);

/* Run `gait ARGS...` (NULL-terminated, without the binary) with --domain
 * added, capture stdout; returns the exit code. */
int it_gait(const it_env *e, double timeout_s, char *out, size_t cap, ...);

/* DDS Security with the site kit (deploy/security/gait-security-kit, from
 * $GAIT_SOURCE_ROOT): `gait-security-kit ARGS...` (NULL-terminated), its
 * exit code; stdout into out (may be NULL), stderr to ours. Skips the test
 * (exit 77) when the machine has no openssl command. */
int it_kit(char *out, size_t cap, const char *const *args);
/* The same, failing the test unless it exits 0. */
void it_kit_must(const char *const *args);
/* CYCLONEDDS_URI of a kit identity: e->uri, then kit/name/fragment
 * (fragment NULL: cyclonedds.xml). */
void it_kit_uri(char *out, size_t cap, const it_env *e, const char *kit, const char *name,
                const char *fragment);

#endif
