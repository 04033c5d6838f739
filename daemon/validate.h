/* gaitd input validation: pure functions over wire samples, no DDS, no
 * threads, no logs. Every refusal has a gait_v1_Reason that gaitd counts in
 * DaemonStatus. */
#ifndef GAITD_VALIDATE_H
#define GAITD_VALIDATE_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include "gait.h"
#include "gait/kin.h"
#include "gait_wire.h"

#define GD_REASON_COUNT ((unsigned) gait_v1_REASON_SHUTDOWN + 1u)
/* |coordinate| beyond this (metres) is REASON_OUT_OF_RANGE. */
#define GD_MAX_ABS_POSITION_M 100.0
/* |force component| beyond this is REASON_OUT_OF_RANGE. */
#define GD_MAX_ABS_FORCE_N 50000.0
#define GD_MAX_ABS_MOMENT_NM 5000.0
/* Joints every stream needs: both hips, knees, ankles. */
#define GD_REQUIRED_JOINTS ((1u << gait_v1_JOINT_HIP_L) | (1u << gait_v1_JOINT_HIP_R) |   \
                            (1u << gait_v1_JOINT_KNEE_L) | (1u << gait_v1_JOINT_KNEE_R) | \
                            (1u << gait_v1_JOINT_ANKLE_L) | (1u << gait_v1_JOINT_ANKLE_R))
#define GD_ALL_JOINTS ((1u << gait_v1_JOINT_COUNT) - 1u)

/* Counters shared by the DDS thread and the workers. */
typedef struct gd_counters {
    atomic_ullong reason[GD_REASON_COUNT];
    atomic_ullong frames_received, frames_accepted, strides, results, late_results;
    /* CPU time (thread clock) of the kinematic result of a stride: quality,
     * signature, match, deviation, publication (ns, sum and max) */
    atomic_ullong stride_cpu_ns, stride_cpu_max_ns, stride_cpu_n;
    atomic_ullong requests, enrollments;
    /* strides whose kinetics could not be estimated (a joint, the neck
     * or a foot event missing): their StrideKinetics are NaN */
    atomic_ullong kinetics_unknown;
    /* the streams' plate contacts (Frame.plates) given to a foot, and
     * dropped: a load with no foot near its centre of pressure */
    atomic_ullong plate_contacts, plate_contacts_dropped;
} gd_counters;

void gd_counters_init(gd_counters *c);
void gd_counters_add(gd_counters *c, gait_v1_Reason r, unsigned long long n);
unsigned long long gd_counters_get(const gd_counters *c, gait_v1_Reason r);

/* Per-stream state of the frame checks. */
typedef struct gd_frame_check {
    uint32_t joint_mask;      /* from StreamInfo */
    double unit_scale;        /* metres per unit */
    double max_rate_hz;       /* arrival rate allowed */
    double burst;             /* frames allowed at once above the rate */
    double tokens;
    int64_t last_arrival_ns;
    int have_last;
    uint64_t last_seq;        /* of the last accepted frame: repeats, time */
    int64_t last_time_ns;
    /* The highest seq of any frame that came, refused ones included (they
     * arrived: not missing): the reference of the gaps. */
    uint64_t seen_seq;
    int have_seen;
    /* Set by the last gd_frame_check_run that accepted a frame whose seq
     * stepped back by more than a burst (a restarted sender): the sequence
     * and time started again from it; resync_prev_time_ns is the capture
     * time of the last frame accepted before. */
    int resynced;
    int64_t resync_prev_time_ns;
} gd_frame_check;

void gd_frame_check_init(gd_frame_check *c, uint32_t joint_mask, double unit_scale,
                         double max_rate_hz);

/* Check one frame that arrived at arrival_ns (monotonic; the rate is
 * judged on it: the caller passes the frame's send time on that clock,
 * never later than its arrival, so that frames that waited in our own
 * reader are not a flood, while a sender's timestamps can never earn more
 * than the configured rate over the wall time that passed). Returns
 * REASON_NONE when it is accepted (and updates the state); *missing gets
 * the number of frames skipped before it (sequence gap, counted by the
 * caller as REASON_SEQ_GAP), accepted or not: the gaps are measured from
 * the highest seq that came, so that a refused frame (its values, its
 * joints) is counted for its refusal only, not again as a gap. Order:
 * rate, stream id, joints, values, forces, sequence, time. A refused frame
 * leaves the accepted sequence and time as they were (a rate-dropped one
 * still counts against the rate). A seq more than a burst (the rate
 * limit's, 0.2 s of frames, at least 4) below the last accepted one is a
 * restarted sender, not a repeat: the frame is accepted, whatever its
 * time, the sequence and time start again from it and c->resynced says so
 * (the caller counts it once, REASON_SEQ_REPEATED); a smaller step back is
 * REASON_SEQ_REPEATED, refused. */
/* The send time of a sample taken at arrival_ns (monotonic) and now_real
 * (realtime), written at source_ns (the writer's realtime clock): on the
 * monotonic clock, never after arrival_ns nor more than
 * GD_FRAME_MAX_WAIT_NS before it (the frame reader's history holds 2.56 s
 * of a 100 Hz stream). */
#define GD_FRAME_MAX_WAIT_NS 3000000000LL
int64_t gd_frame_sent_ns(int64_t arrival_ns, int64_t now_real_ns, int64_t source_ns);
gait_v1_Reason gd_frame_check_run(gd_frame_check *c, const gait_v1_Frame *f, int64_t arrival_ns,
                                  uint64_t *missing);

/* The kinematics options of a live stream: the defaults, the StreamInfo's
 * up axis (up_axis 0..2, up_sign +-1; -1: unknown) and gaitd's foot_flat.
 * One place, so that the rate the StreamInfo check admits is the one
 * the stream's kinematics take. */
void gd_kin_options(gait_kin_options *o, int up_axis, int up_sign, int foot_flat);

/* StreamInfo checks: id, 1 <= rate <= max_rate and above the lowest rate
 * the kinematics take (gait_kin_stream_min_rate_hz), up axis known, forward axis
 * not collinear with up, unit, model, joint mask with the required joints
 * and no unknown bits, finite hints, prosthetic segments consistent.
 * REASON_NONE or the reason, with a message. */
gait_v1_Reason gd_streaminfo_check(const gait_v1_StreamInfo *si, double max_rate_hz, char *why,
                                   size_t cap);

/* end_ns - start_ns against stride_time_s, s */
#define GD_STRIDE_SPAN_TOL_S 0.1
/* Stride record checks (requests): finite curves, known channels, each
 * (channel, side) once, hip/knee/ankle of its side present, 0.4..2.5 s,
 * times ordered and end_ns - start_ns within GD_STRIDE_SPAN_TOL_S of the
 * stride time (a frame at 10 Hz), quality >= min_quality. REASON_NONE, REASON_STRIDE_SHAPE,
 * REASON_NONFINITE or REASON_STRIDE_QUALITY. */
gait_v1_Reason gd_stride_check(const gait_v1_StrideRecord *s, double min_quality, char *why,
                               size_t cap);

/* An accepted frame (gd_frame_check_run) as the kinematics take it: time
 * from the stream's first frame t0_ns, positions in metres, the joints
 * gait/kin.h has and valid_mask marks. */
void gd_frame_to_kin(const gait_v1_Frame *f, double unit_scale, int64_t t0_ns, gait_kin_frame *out);
/* A sender of StreamInfo.neck_from_pelvis (deprecated: JOINT_PELVIS_UP
 * says it) puts a lower-body set's pelvis axis in JOINT_NECK: it moves to
 * PELVIS_UP, where no PELVIS_UP was sent, and the neck is absent. */
void gd_frame_neck_as_pelvis_axis(gait_kin_frame *kf);

/* The gait/kin.h joint of a wire joint (gait_v1_Joint), -1 when gait/kin.h
 * has none (spine mid, head) or the value is out of range. */
int gd_wire_joint_to_kin(int joint);

/* Scale of a length unit to metres (0 when unknown). */
double gd_unit_scale(gait_v1_LengthUnit u);

#endif
