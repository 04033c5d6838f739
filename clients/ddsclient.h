/* Shared DDS plumbing of the `gait` daemon commands, replay and demo:
 * common options, the participant, topics with the QoS of proto/README.md,
 * waiting for gaitd, request/reply with client-chosen request ids, names of
 * the wire enumerations, trial -> strides / frames conversion. */
#ifndef GAIT_CLIENT_DDSCLIENT_H
#define GAIT_CLIENT_DDSCLIENT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "dds/dds.h"
#include "gait.h"

#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/trial.h"

/* Topic names (proto/README.md). */
#define GC_TOPIC_FRAME "gait/v1/Frame"
#define GC_TOPIC_STREAMINFO "gait/v1/StreamInfo"
#define GC_TOPIC_ENROLL_REQ "gait/v1/EnrollRequest"
#define GC_TOPIC_ENROLL_REP "gait/v1/EnrollReply"
#define GC_TOPIC_IDENT_REQ "gait/v1/IdentifyRequest"
#define GC_TOPIC_IDENT_REP "gait/v1/IdentifyReply"
#define GC_TOPIC_RESULT "gait/v1/IdentifyResult"
#define GC_TOPIC_GALLERY_REQ "gait/v1/GalleryQuery"
#define GC_TOPIC_GALLERY_REP "gait/v1/GalleryReply"
#define GC_TOPIC_STATUS "gait/v1/DaemonStatus"

#define GC_DEFAULT_TIMEOUT_S 5.0

typedef struct gc_opts {
    int domain;         /* --domain N (default: $GAIT_DOMAIN, else 0) */
    double timeout_s;   /* --timeout S */
    int json;           /* --json: one JSON object per line on stdout */
    int progress;       /* --progress: 1, --no-progress: 0, -1: when stderr is a tty */
    int quiet;          /* -q */
} gc_opts;

void gc_opts_default(gc_opts *o);
/* Consume one common option at argv[*i] (and its value): 1 when consumed,
 * 0 when not a common option, -1 on a bad value (message printed). */
int gc_parse_common(gc_opts *o, int argc, char **argv, int *i, const char *cmd);
/* Help text of the common options. */
void gc_common_help(FILE *f);
int gc_progress_enabled(const gc_opts *o);

/* Parse a number option value; -1 (message printed) when invalid. */
int gc_parse_double(const char *s, double lo, double hi, double *out, const char *what,
                    const char *cmd);
int gc_parse_long(const char *s, long lo, long hi, long *out, const char *what, const char *cmd);

typedef enum gc_qos {
    GC_QOS_FRAME,       /* live samples */
    GC_QOS_STREAMINFO,  /* stream descriptions: transient-local, keep last 1 */
    GC_QOS_REQUEST,     /* requests: reliable, keep all, volatile */
    GC_QOS_REPLY,       /* replies: reliable, keep last per instance */
    GC_QOS_RESULT,      /* IdentifyResult: reliable */
    GC_QOS_STATUS       /* DaemonStatus: reliable, transient-local, keep last 1 */
} gc_qos;

dds_qos_t *gc_qos_create(gc_qos kind);

typedef struct gc_ctx {
    dds_entity_t pp;
    gc_opts opts;
    char client_id[64];
    uint64_t next_request_id;
} gc_ctx;

/* Refuse to run DDS without a configuration: when CYCLONEDDS_URI is unset,
 * use the loopback file when it can be found (set_loopback), else fail.
 * Returns 0 when DDS may start. */
int gc_check_dds_config(int set_loopback, const char *cmd);
/* Path of deploy/cyclonedds/loopback.xml (compiled-in or next to the
 * build tree), NULL when not found. */
const char *gc_loopback_path(void);

int gc_open(gc_ctx *c, const gc_opts *o, const char *cmd);
void gc_close(gc_ctx *c);
dds_entity_t gc_topic(gc_ctx *c, const dds_topic_descriptor_t *desc, const char *name);
dds_entity_t gc_writer(gc_ctx *c, dds_entity_t topic, gc_qos kind);
dds_entity_t gc_reader(gc_ctx *c, dds_entity_t topic, gc_qos kind);

/* This machine's name, as ids take it ([A-Za-z0-9.-], "host" without one). */
void gc_host_id(char *out, size_t cap);
double gc_now(void);           /* monotonic seconds */
int64_t gc_realtime_ns(void);  /* CLOCK_REALTIME */
void gc_sleep(double s);

/* Wait until writer w has at least one matched reader (and reader r, when
 * not 0, a matched writer); 0 when matched, -1 on timeout. */
int gc_wait_matched(dds_entity_t w, dds_entity_t r, double timeout_s);
/* The standard message and exit code when nothing answered. */
int gc_no_daemon(const gc_ctx *c, const char *cmd);

/* Request/reply: a writer of the request topic and a reader of the reply
 * topic, waiting for the daemon's endpoints first. */
typedef struct gc_rpc {
    gc_ctx *c;
    dds_entity_t req_w, rep_r, ws, rc;
} gc_rpc;

int gc_rpc_open(gc_rpc *r, gc_ctx *c, const dds_topic_descriptor_t *req_desc,
                const char *req_topic, const dds_topic_descriptor_t *rep_desc,
                const char *rep_topic);
/* Wait for the daemon's reader and writer (0), or -1 after timeout. */
int gc_rpc_wait_daemon(gc_rpc *r, double timeout_s);
/* Take the next reply for (client_id, request_id) into out (a sample of the
 * reply type of size sz, freed with dds_sample_free(..., DDS_FREE_CONTENTS)
 * by the caller); 0 when one came, -1 on timeout. Replies of other
 * requests are dropped. client_id and request_id are the first fields of
 * every reply type. */
int gc_rpc_wait_reply(gc_rpc *r, uint64_t request_id, void *out, size_t sz,
                      const dds_topic_descriptor_t *desc, double timeout_s);
/* Write req (what: "request", "query", for the message) and wait for its
 * reply into rep (sz bytes of rep_desc's type, zeroed first) within the
 * context's timeout: 0, GAIT_EXIT_FAIL when it cannot be sent, or
 * GAIT_EXIT_NODAEMON when no reply came, each said on stderr. */
int gc_rpc_call(gc_rpc *r, const dds_topic_descriptor_t *req_desc, const void *req,
                uint64_t request_id, void *rep, size_t sz, const dds_topic_descriptor_t *rep_desc,
                const char *what, const char *cmd);
void gc_rpc_close(gc_rpc *r);

/* One IdentifyResult as a line of text or a JSON object (gait watch). */
void gc_print_result(FILE *f, const gait_v1_IdentifyResult *r, int json);
/* Every valid IdentifyResult rd holds now, taken one by one into buf (the
 * caller's, reused) and each given to fn: their number. */
int gc_take_results(dds_entity_t rd, gait_v1_IdentifyResult *buf,
                    void (*fn)(const gait_v1_IdentifyResult *r, void *arg), void *arg);
/* Index of the deviation with the largest finite z, -1 when none. */
/* The deviation of dev[0..n) against ref that stands out most: the
 * largest z (normative), the largest gps_deg (own baseline); -1 when none. */
int gc_worst_deviation(const gait_v1_Deviation *dev, uint32_t n, gait_v1_DeviationReference ref);
/* Candidates as a JSON array (subject, score, distance). */
void gc_print_candidates_json(FILE *f, const dds_sequence_gait_v1_Candidate *c);
/* dev[0..n) as a JSON array (reference, channel, side, gps_deg, z). */
void gc_print_deviations_json(FILE *f, const gait_v1_Deviation *dev, uint32_t n);
/* Wait for one DaemonStatus (out: caller frees the contents); 0 when one came. */
int gc_get_status(gc_ctx *c, gait_v1_DaemonStatus *out, double timeout_s);

/* gaitd retrains its identification model in the background after
 * enrollments; wait until a DaemonStatus published after this call says
 * that every gallery change is in the trained model (model_pending 0, no
 * retraining running). 0 then, -1 after timeout_s. */
int gc_wait_trained(gc_ctx *c, double timeout_s);
/* The same, for callers that enrolled `subject` with `strides` (kept for
 * their symmetry; the status alone decides). */
int gc_wait_model(gc_ctx *c, const char *subject, const gait_v1_StrideRecord *strides, size_t n,
                  double timeout_s);

/* Names of the wire enumerations. */
const char *gc_reason_name(int r);
const char *gc_decision_name(int d);
const char *gc_status_name(int s);
const char *gc_side_name(int s);
const char *gc_channel_name(int ch);
const char *gc_health_name(int h);
const char *gc_joint_name(int j);
/* Exit code for a reply status. */
int gc_exit_for_status(int status);

/* JSON string escaping to f. */
void gc_json_str(FILE *f, const char *s);
/* A JSON number in printf format fmt, or null when v is not finite. */
void gc_json_num(FILE *f, const char *fmt, double v);

/* Whether an id is 1..63 chars of [A-Za-z0-9._:@/-]. */
int gc_valid_id(const char *s);

/* ---- trials ---- */

/* An input file named on the command line (what: how the message names
 * it, "the static trial", "--forces", or NULL): 0 when it is a regular
 * file that can be read; else "gait CMD: PATH: why (what)" on stderr and
 * the exit code: GAIT_EXIT_NOTFOUND when it does not exist,
 * GAIT_EXIT_FAIL when it does but cannot be used (a folder, a pipe or
 * device, no permission). Checked before any blocking open. */
int gc_input_file(const char *cmd, const char *path, const char *what);
/* "gait CMD: [WHAT ]PATH: MSG" on stderr, the file named once: the
 * core's messages begin with the file they read ("x.c3d: ..." or the
 * whole path), and such a MSG is shown from there after PATH. */
void gc_file_error(const char *cmd, const char *what, const char *path, const char *msg);
/* The same for files[0..n): the first one's code that is not 0. */
int gc_input_files(const char *cmd, char *const *files, int n, const char *what);
/* Read a trial file (C3D, TRC, Kinect CSV): 0, else the exit code
 * (gc_input_file's, GAIT_EXIT_FAIL for one that cannot be read), the
 * message printed. */
int gc_trial_read(const char *path, gait_trial **out, const char *cmd);

/* The strides of a trial as wire records (at most cap); returns the number
 * (0 when none), -1 on failure (message printed). */
int gc_trial_strides(const gait_trial *t, const gait_kin_options *o, gait_v1_StrideRecord *out,
                     size_t cap, const char *cmd, const char *path);
/* Free the curve buffers of records made by gc_trial_strides. */
void gc_strides_free(gait_v1_StrideRecord *s, size_t n);
/* One stride as a wire record (gait_wire_stride_to_record), its curves in
 * memory gc_strides_free releases: 0, or -1 when out of memory. */
struct gait_stride;
int gc_stride_record(const struct gait_stride *s, gait_v1_StrideRecord *r);

/* What an IdentifyRequest asks besides the strides. */
typedef struct gc_identify_args {
    const char *claimed;           /* who is walking, when known ("" none) */
    uint32_t top_k;                /* candidates (0: gaitd's) */
    double height_m, body_mass_kg; /* hints (0 unknown) */
} gc_identify_args;
/* Ask gaitd (c open) to identify the walker of strides[0..n): 0 with *rep
 * filled (the caller frees its contents: dds_sample_free with
 * DDS_FREE_CONTENTS), else an exit code after a message on stderr
 * (GAIT_EXIT_NODAEMON when no gaitd answered within the timeout). */
int gc_identify(gc_ctx *c, const char *cmd, gait_v1_StrideRecord *strides, uint32_t n,
                const gc_identify_args *a, gait_v1_IdentifyReply *rep);

/* A trial as canonical wire frames: n_frames x GC_JOINTS positions (metres,
 * NaN for missing), the joint mask present in the trial, the up axis. */
typedef struct gc_frames {
    size_t n_frames;
    double rate_hz;
    uint32_t joint_mask;           /* joints the trial provides */
    int up_axis;                   /* gait_v1_Axis */
    double *xyz;                   /* [frame][gait_v1_JOINT_COUNT][3] */
    double *foot;                  /* [frame][2][GAIT_DYN_FOOT_VALUES] the plates per foot
                                      (gait/invdyn.h; NaN none), or NULL */
    double *plates;                /* [frame][n_plates][GAIT_DYN_FOOT_VALUES] the plates as
                                      they are (NaN: unloaded), or NULL */
    size_t n_plates;
    char name[128];
} gc_frames;

int gc_frames_from_trial(const gait_trial *t, const gait_kin_options *o, gc_frames *out,
                         const char *cmd, const char *path);
void gc_frames_free(gc_frames *f);
/* The trial's force plates per foot and frame into f->foot, as a capture
 * system that assigns its plates to the feet streams them
 * (dy_trial_foot_forces of dynsession.h); f->foot stays NULL without
 * plates. 0, or -1 (said). */
int gc_frames_foot_forces(gait_trial *t, const gait_kin_options *ko, gc_frames *f,
                          const char *cmd, const char *path);
/* The trial's force plates as they are, per frame, into f->plates (as a
 * capture system that leaves the assignment to gaitd streams them:
 * Frame.plates): each plate's mean over the frame's interval
 * (gait_dyn_plate_at). f->plates stays NULL without plates. 0, or -1
 * (said: more plates than a Frame carries). */
int gc_frames_plates(const gait_trial *t, gc_frames *f, const char *cmd, const char *path);
/* The wire joint (gait_v1_Joint) of a canonical joint (gait_kin_joint), -1
 * for none. */
int gc_wire_of_kin(int j);

#endif
