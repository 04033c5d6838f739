/* Integration harness: a fake Qualisys Track Manager real-time server
 * (QTM RT protocol 1.x, little-endian port) run as a thread inside a test.
 *
 * It plays recorded trials back as "RT from file" measurements to one TCP
 * client at a time on 127.0.0.1, so that `gait bridge --qtm` can be tested
 * without QTM. It was written from the protocol's description alone, not
 * from the bridge's QTM client, so that a misreading of the
 * protocol on one side is not silently shared by the other.
 *
 * Served: the "QTM RT Interface connected" greeting, Version, GetParameters
 * (General, 3D, Skeleton, Force, All), StreamFrames
 * AllFrames|Frequency:n|FrequencyDivisor:n 3D|3DRes|Skeleton [Force] (the
 * divisor: every n-th frame) and
 * StreamFrames Stop; everything else gets an Error "Parse error". After a
 * measurement's last frame: NoMoreData, Event 9 (RT from file stopped),
 * gap_s later Event 8 (RT from file started) when another trial remains,
 * which streams on the client's next StreamFrames. A StreamFrames with no
 * measurement to play (during the gap, after the last trial) is answered
 * by NoMoreData alone, as QTM does when it has nothing running.
 *
 * Faults are injected once, in the first measurement, at frame fault_frame:
 *   QF_FAULT_COMPONENT_SIZE  the 3D component's size field says 1,000,000
 *   QF_FAULT_MARKER_COUNT    the frame carries one marker fewer (the size
 *                            fields agree with it)
 *   QF_FAULT_NAN_FRAME       every marker of the frame is NaN
 *   QF_FAULT_CLOSE           the connection is closed instead of sending the
 *                            frame; the measurement counts as ended, so a
 *                            later connection is served the next trial
 */
#ifndef GAIT_IT_QTMFAKE_H
#define GAIT_IT_QTMFAKE_H

#include <stddef.h>

#include "gait/io.h"

typedef enum {
    QF_FAULT_NONE = 0,
    QF_FAULT_COMPONENT_SIZE,
    QF_FAULT_MARKER_COUNT,
    QF_FAULT_CLOSE,
    QF_FAULT_NAN_FRAME
} qf_fault;

typedef struct qf_options {
    const gait_trial *const *trials; /* one trial per measurement, served in turn */
    size_t n_trials;
    double speed;   /* pace: frames at rate*speed per second; <= 0: as fast as possible */
    double gap_s;   /* pause between measurements (default when 0: 0.5 s) */
    int residual;   /* 1: answer 3D requests with component 9 (3D + residuals) regardless */
    qf_fault fault; /* injected once, in the first measurement, at frame fault_frame */
    size_t fault_frame;
    /* not NULL: a skeleton of that name too (GetParameters Skeleton,
     * StreamFrames Skeleton[:global]), its segments at the trial's joint
     * centres (gait_kin_joints_from_trial): Hips, LeftUpLeg, LeftLeg,
     * LeftFoot, LeftToeBase, the right's, Spine (no joint: between the
     * pelvis and the neck), Neck, LeftArm, RightArm, nested as QTM 1.21
     * on writes them, ids not in their order */
    const char *skeleton;
    /* A trial's force plates (gait_trial_plates with their corners) are
     * served as QTM's: GetParameters Force (millimetres and newtons; each
     * plate's Plate_ID (1, 2, ...), Frequency, Name, Length, Width and the
     * corners of its Location), and with StreamFrames ... Force a Force
     * component (type 4) after the 3D one: per plate the samples of the
     * frame, C3D's analog samples of it (those from the frame's time to
     * the next's), numbered from 0 at the measurement's first frame, each
     * the force on the plate (the reaction's opposite, as QTM's documents
     * say it gives) and its application point, in the plate's own frame
     * (QTM's default Local setting: the plate's x along corner 1 - corner
     * 2, y along corner 1 - corner 4, from the centre of its surface) or,
     * force_lab 1, in the lab's; the moments zero. A plate without corners
     * gets no Location. */
    int force_lab;
    /* 1: GetParameters asking for Force answered by Error "Parse error"
     * (a QTM that will not give them) */
    int refuse_force;
} qf_options;

/* frames_sent[i]: Data packets queued to the client for measurement i
 * (i < 8), restarts included (a client that stops reading may not have
 * read the last ones); measurements: measurements whose streaming began,
 * each once; commands: Command packets received; stream_requests:
 * StreamFrames asking to stream (not Stop); param_requests: valid
 * GetParameters; last_error: the last Error sent or failure met ("" when
 * none). */
typedef struct qf_stats {
    size_t frames_sent[8];
    size_t measurements;
    size_t commands;
    size_t stream_requests;
    size_t param_requests;
    char last_error[256];
} qf_stats;

typedef struct qf_server qf_server;

/* Bind 127.0.0.1 on a free port, start the server thread; *port receives
 * the port. The trials (not the array, which is copied) must outlive the
 * server. 0, or -1 on bad options or a socket/thread failure. */
int qf_start(qf_server **out, const qf_options *o, int *port);
/* Close the connection and the socket, join the thread, free; the counters
 * go to *stats when stats is not NULL. NULL s is accepted. */
void qf_stop(qf_server *s, qf_stats *stats);

#endif
