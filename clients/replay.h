/* The frame publisher behind `gait replay` and `gait demo`: recorded trials
 * as live capture streams (StreamInfo first, then Frames at the trial's
 * rate times a speed factor, or as fast as gaitd takes them), many streams
 * at once from one participant, one writer per topic. */
#ifndef GAIT_CLIENT_REPLAY_H
#define GAIT_CLIENT_REPLAY_H

#include "ddsclient.h"

typedef struct gr_stream {
    char id[64];
    const gc_frames *src;
    char claimed_subject[64];   /* StreamInfo.claimed_subject_id ("" = none) */
    /* progress, filled by gr_run */
    size_t next_frame;          /* frames of the current loop sent */
    unsigned loop;
    uint64_t seq;
    double t_next;              /* scaled time of the next frame, s */
    int done;
} gr_stream;

/* The walker's body as StreamInfo declares it (--height, --body-mass,
 * --prosthesis): gaitd's signature takes the stature, its strides'
 * kinetics all three. */
typedef struct gr_body {
    int model;                       /* links of StreamInfo.model: 5, 7 (default) or 9 */
    double height_m, body_mass_kg;   /* 0: unknown */
    int prosthetic_side;             /* -1 none, 0 left, 1 right */
    uint32_t n_segments;
    gait_v1_SegmentParams segments[gait_v1_SEGMENTS_MAX];
} gr_body;

#define GR_BODY_USAGE                                                                        \
    "  --height M             the walker's stature (StreamInfo.height_m)\n"                  \
    "  --body-mass KG         the walker's body mass, a prosthesis included\n"               \
    "                         (StreamInfo.body_mass_kg: the strides' kinetics per kg)\n"     \
    "  --prosthesis SIDE,LINK,MASS,COM,INERTIA,LENGTH  a prosthetic segment (l or r; thigh,\n" \
    "                         shank, foot or toes; kg; centre of mass from the proximal\n"   \
    "                         joint, a fraction; kg m^2 about it; m), up to 4 of one side:\n" \
    "                         StreamInfo.prosthetic_segments, in the strides' kinetics\n"   \
    "                         and their model fit\n"                                          \
    "  --model 5|7|9          the body model (StreamInfo.model): gaitd fits 5 or 7 links\n"  \
    "                         (9: as 7, the prosthetic foot and toes one foot)\n"

void gr_body_init(gr_body *b);
/* argv[*i] one of the options above: 1 (its value taken and checked, *i
 * moved on), 0 not one of them, -1 a bad value (said on stderr). */
int gr_body_option(gr_body *b, const char *cmd, int argc, char **argv, int *i);
/* Into a StreamInfo (segments pointing into b: b outlives the write). */
void gr_body_apply(const gr_body *b, gait_v1_StreamInfo *si);

typedef struct gr_opts {
    double speed;               /* 1 = real time; <= 0 = as fast as possible */
    unsigned loops;             /* times each trial is played (>= 1) */
    double stagger_s;           /* start offset between consecutive streams */
    double linger_s;            /* keep the streams alive after the last frame */
    int progress;               /* progress line on stderr */
    int dispose;                /* dispose the StreamInfo instances at the end */
    const gr_body *body;        /* the walker's body for every stream, or NULL */
} gr_opts;

typedef struct gr_stats {
    uint64_t frames_sent;
    uint64_t write_errors;      /* dds_write failures (timeouts under back-pressure) */
    double elapsed_s;
    double frames_per_s;
} gr_stats;

/* Called once every StreamInfo is out and before the first frame. */
typedef int (*gr_ready_fn)(void *arg);

/* Publish the streams. Returns a GAIT_EXIT_* code (3 when no gaitd reader
 * matched within ctx->opts.timeout_s). */
int gr_run(gc_ctx *ctx, gr_stream *streams, size_t n, const gr_opts *o, gr_ready_fn ready,
           void *ready_arg, gr_stats *stats);

/* Stop an ongoing gr_run at the next frame (signal handler safe). */
void gr_request_stop(void);

/* The Frame and StreamInfo writers, gaitd's readers matched within the
 * context's timeout: GAIT_EXIT_OK, GAIT_EXIT_NODAEMON (said) or
 * GAIT_EXIT_FAIL; the writers made are in *wf, *wi (0 otherwise), the
 * caller's to delete. */
int gr_writers(gc_ctx *ctx, const char *cmd, dds_entity_t *wf, dds_entity_t *wi);
/* The stream id's StreamInfo instance disposed and unregistered: the
 * stream has ended. */
void gr_dispose(dds_entity_t wi, const char *id);
/* A stream's StreamInfo (metres, no forces, the 7-link model). */
void gr_stream_info(gait_v1_StreamInfo *si, const char *id, const char *system,
                    const char *detail, double rate_hz, int up_axis, uint32_t joint_mask,
                    const char *claimed);
/* fr's joints from xyz[gait_v1_JOINT_COUNT][3] (metres, NaN missing) for
 * the joints of mask, into jbuf: a missing joint is invalid in valid_mask
 * and carries its last position from last[JOINT_COUNT][3] (or 0). */
void gr_fill_joints(gait_v1_Frame *fr, gait_v1_JointPosition *jbuf, double *last, uint32_t mask,
                    const double *xyz);
/* The frame's forces per foot from fv ([side][GAIT_DYN_FOOT_VALUES] of
 * gait/invdyn.h, the centre of pressure in the stream's unit; a NaN force:
 * none), or
 * none (fv NULL), into fbuf (gait_v1_FOOT_COUNT). */
void gr_fill_forces(gait_v1_Frame *fr, gait_v1_FootForce *fbuf, const double *fv);
/* The frame's plates from pv ([n][GAIT_DYN_FOOT_VALUES], NaN: unloaded,
 * left out; NULL: none) into pbuf (gait_v1_PLATES_MAX). */
void gr_fill_plates(gait_v1_Frame *fr, gait_v1_PlateForce *pbuf, const double *pv, size_t n);

#endif
