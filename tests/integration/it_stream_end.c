/* Integration: a stream's frames and its end, from a sender of our own
 * (not gait replay, which waits for the frames' acknowledgements and
 * lingers before it disposes).
 *
 * 1. A sender that writes its last frames and disposes its StreamInfo at
 *    once: gaitd stopped (SIGSTOP, by PID) while the last 2 s of the
 *    walk and the dispose are written, so that they reach its readers
 *    together when it goes on (SIGCONT). Every frame is the stream's (no
 *    REASON_UNKNOWN_STREAM: "after its end"), and the stream is answered
 *    every stride the batch analysis finds in the walk's file.
 * 2. A StreamInfo at a rate the kinematics refuse (10 Hz: at most twice
 *    their 6 Hz low-pass cut-off) is the client's error: a new stream is
 *    refused and a running one keeps its StreamInfo, counted
 *    REASON_BAD_STREAMINFO, never REASON_INTERNAL; the running one's
 *    frames go on being accepted.
 * 3. Live enrollments refused by gaitd's stream side are counted as the
 *    request path counts its refusals: a second one waiting for the same
 *    stream and one asking more strides than max_request_strides
 *    (REASON_REQUEST_LIMIT), one on a stream without a claimed subject and
 *    without a subject of its own (REASON_BAD_ID).
 * 4. A lower-body stream (no neck, no shoulders: no trunk to estimate the
 *    ground's reaction by, no plates): every stride's kinetics unknown,
 *    each counted once, its held strides' rescoring included: gaitd's
 *    count at stop ("strides without kinetics") is the number of final
 *    results without kinetics it published.
 * 5. Frames refused for their values are counted for that only, not again
 *    as missing (REASON_SEQ_GAP), and a sender that restarts (its seq from
 *    1, its clock 100 s back) is resynchronised, counted once
 *    (REASON_SEQ_REPEATED), its frames accepted from the first: the walk
 *    it sends again is answered, every stride the batch analysis finds, on
 *    its new clock. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

#include "ithelp.h"
#include "commands.h"
#include "replay.h"

typedef struct finals {
    const char *stream;
    int n;
} finals;

/* every final result of the test: its kinetics known or not */
static int n_final, n_final_nan;

static void on_result(const gait_v1_IdentifyResult *r, void *arg)
{
    finals *f = arg;
    if (!r->final)
        return;
    n_final++;
    n_final_nan += isnan(r->kinetics.j2_hip[0]) && isnan(r->kinetics.j2_hip[1]) &&
                   isnan(r->kinetics.j3_total);
    if (!strcmp(r->stream_id, f->stream))
        f->n++;
}

/* The DaemonStatus published after now: its counter of reason r. */
static unsigned long long reason_now(gc_ctx *ctx, int r, gait_v1_DaemonStatus *keep)
{
    gait_v1_DaemonStatus st;
    if (it_status_after(ctx, &st, gc_realtime_ns(), 5) != 0)
        it_fail("no DaemonStatus");
    unsigned long long n = it_reason_count(&st, r);
    if (keep)
        *keep = st;
    else
        dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    return n;
}

/* A live enrollment of subject on stream (n_strides 0: gaitd's): the
 * status of its first reply, the reason in why. */
static int live_enroll(gc_rpc *rpc, const char *stream, const char *subject, uint32_t n_strides,
                       char *why, size_t cap)
{
    gait_v1_EnrollRequest req;
    memset(&req, 0, sizeof req);
    snprintf(req.client_id, sizeof req.client_id, "%s", rpc->c->client_id);
    req.request_id = rpc->c->next_request_id++;
    snprintf(req.subject_id, sizeof req.subject_id, "%s", subject);
    snprintf(req.stream_id, sizeof req.stream_id, "%s", stream);
    req.source = gait_v1_ENROLL_FROM_STREAM;
    req.n_strides = n_strides;
    req.timeout_ms = 60000;
    if (gait_proto_write(rpc->req_w, &gait_v1_EnrollRequest_desc, &req) < 0)
        it_fail("EnrollRequest not written");
    gait_v1_EnrollReply rep;
    memset(&rep, 0, sizeof rep);
    if (gc_rpc_wait_reply(rpc, req.request_id, &rep, sizeof rep, &gait_v1_EnrollReply_desc, 10))
        it_fail("no EnrollReply for stream %s", stream);
    int st = (int)rep.status;
    snprintf(why, cap, "%s", rep.reason);
    dds_sample_free(&rep, &gait_v1_EnrollReply_desc, DDS_FREE_CONTENTS);
    return st;
}

/* Frame k of fr as stream id with seq, capture time k / rate after t0_ns,
 * a joint's coordinate NaN when nan, written on wf. */
static void write_frame_as(dds_entity_t wf, const gc_frames *fr, const char *id, size_t k,
                           uint64_t seq, int64_t t0_ns, double *last, int nan)
{
    gait_v1_Frame f;
    memset(&f, 0, sizeof f);
    gait_v1_JointPosition jbuf[gait_v1_JOINT_COUNT];
    gait_v1_FootForce fbuf[gait_v1_FOOT_COUNT];
    gait_v1_PlateForce pbuf[gait_v1_PLATES_MAX];
    snprintf(f.stream_id, sizeof f.stream_id, "%s", id);
    f.seq = seq;
    f.capture_time_ns = t0_ns + (int64_t)llround((double)k / fr->rate_hz * 1e9);
    gr_fill_joints(&f, jbuf, last, fr->joint_mask, &fr->xyz[k * gait_v1_JOINT_COUNT * 3]);
    gr_fill_forces(&f, fbuf, NULL);
    gr_fill_plates(&f, pbuf, NULL, 0);
    if (nan)
        jbuf[0].x = NAN;
    if (dds_write(wf, &f) < 0)
        it_fail("frame %zu of %s not written", k, id);
}

/* Frame k of fr as stream id (seq k + 1, capture times at fr's rate from
 * t0_ns) written on wf. */
static void write_frame(dds_entity_t wf, const gc_frames *fr, const char *id, size_t k,
                        int64_t t0_ns, double *last)
{
    write_frame_as(wf, fr, id, k, (uint64_t)k + 1, t0_ns, last, 0);
}

/* The final results of stream "restart": on the first clock or the second */
/* The previous frame's joints of a sender (write_frame's), none yet. */
static double *last_joints(void)
{
    double *last = malloc(gait_v1_JOINT_COUNT * 3 * sizeof *last);
    if (!last)
        it_fail("out of memory");
    for (int i = 0; i < gait_v1_JOINT_COUNT * 3; i++)
        last[i] = NAN;
    return last;
}

/* Sleep until frame k of a send at 4 x rate, started at wall time w0, is due. */
static void pace(double w0, size_t k, double rate_hz)
{
    double due = w0 + (double)(k + 1) / (4.0 * rate_hz);
    if (due > it_now())
        it_sleep(due - it_now());
}

/* Results given to fn until *count reaches want (at least 3 s, at most
 * 20 s from now). */
static void take_until(dds_entity_t rd, void (*fn)(const gait_v1_IdentifyResult *r, void *arg), void *arg,
                       const int *count, int want)
{
    double t1 = it_now();
    gait_v1_IdentifyResult *buf = gait_v1_IdentifyResult__alloc();
    while (it_now() - t1 < 20 && (*count < want || it_now() - t1 < 3)) {
        gc_take_results(rd, buf, fn, arg);
        it_sleep(0.05);
    }
    gait_v1_IdentifyResult_free(buf, DDS_FREE_ALL);
}

typedef struct restart_seen {
    int64_t a0, a1, b0, b1; /* the two runs' capture times */
    int in_a, in_b, other;
} restart_seen;

static void on_restart(const gait_v1_IdentifyResult *r, void *arg)
{
    restart_seen *q = arg;
    finals none = { "", 0 };
    on_result(r, &none); /* the counts of part 4 */
    if (!r->final || strcmp(r->stream_id, "restart"))
        return;
    if (r->stride_start_ns >= q->a0 && r->stride_end_ns <= q->a1)
        q->in_a++;
    else if (r->stride_start_ns >= q->b0 && r->stride_end_ns <= q->b1)
        q->in_b++;
    else
        q->other++;
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "stream_end", 170);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "stream_end");
    char paths[1][2][IT_PATH_MAX];
    it_synth_population(dir, 1, 10.0, paths);
    const char *file = paths[0][1];
    int batch = it_batch_strides(file);
    gait_trial *t = NULL;
    gc_frames fr;
    memset(&fr, 0, sizeof fr);
    if (gc_trial_read(file, &t, "it") != 0 || gc_frames_from_trial(t, NULL, &fr, "it", file) != 0)
        it_fail("frames of %s", file);
    gait_trial_free(t);
    it_log("%s: %zu frames at %g Hz, %d strides by the batch analysis", file, fr.n_frames,
           fr.rate_hz, batch);

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    it_daemon d;
    /* the frames at 4 x their rate; no model fits (their revision 1 is not
     * what is counted here) */
    static const char *const extra[] = { "--max_frame_rate", "1000", "--refine", "false", NULL };
    it_gaitd_start(&d, &e, &ctx, state, extra, 30);
    dds_entity_t rd = it_result_reader(&ctx);
    dds_entity_t wf = 0, wi = 0;
    if (gr_writers(&ctx, "it", &wf, &wi) != GAIT_EXIT_OK)
        it_fail("no gaitd reader matched the Frame and StreamInfo writers");
    it_sleep(0.2);

    /* 1. the last 2 s and the dispose at once */
    {
        const char *id = "end-now";
        finals f = { id, 0 };
        gait_v1_StreamInfo si;
        gr_stream_info(&si, id, "it", "stream_end", fr.rate_hz, fr.up_axis, fr.joint_mask, "");
        if (gait_proto_write(wi, &gait_v1_StreamInfo_desc, &si) < 0)
            it_fail("StreamInfo of %s", id);
        dds_wait_for_acks(wi, DDS_SECS(2));
        it_sleep(0.2);
        unsigned long long unknown0 = reason_now(&ctx, gait_v1_REASON_UNKNOWN_STREAM, NULL);
        double *last = last_joints();
        int64_t t0_ns = gc_realtime_ns();
        size_t tail = (size_t)lround(2.0 * fr.rate_hz); /* the last 2 s */
        double w0 = it_now();
        for (size_t k = 0; k + tail < fr.n_frames; k++) {
            write_frame(wf, &fr, id, k, t0_ns, last);
            pace(w0, k, fr.rate_hz);
        }
        dds_wait_for_acks(wf, DDS_SECS(5));
        it_sleep(0.3);
        if (kill(d.pid, SIGSTOP) != 0)
            it_fail("SIGSTOP gaitd");
        for (size_t k = fr.n_frames - tail; k < fr.n_frames; k++)
            write_frame(wf, &fr, id, k, t0_ns, last);
        gr_dispose(wi, id);
        it_sleep(0.3);
        if (kill(d.pid, SIGCONT) != 0)
            it_fail("SIGCONT gaitd");
        free(last);
        take_until(rd, on_result, &f, &f.n, batch);
        unsigned long long unknown = reason_now(&ctx, gait_v1_REASON_UNKNOWN_STREAM, NULL) - unknown0;
        it_log("%s: %d final results, batch %d; %llu frames dropped as after its end", id, f.n,
               batch, unknown);
        if (unknown)
            it_fail("%llu frames written before the dispose dropped as after the stream's end",
                    unknown);
        if (f.n != batch)
            it_fail("%s: %d strides answered, the batch analysis finds %d", id, f.n, batch);
    }

    /* 2. rates the kinematics refuse */
    {
        gait_v1_DaemonStatus st0, st1;
        reason_now(&ctx, gait_v1_REASON_BAD_STREAMINFO, &st0);
        gait_v1_StreamInfo si;
        gr_stream_info(&si, "slow-new", "it", "stream_end", 10.0, fr.up_axis, fr.joint_mask, "");
        if (gait_proto_write(wi, &gait_v1_StreamInfo_desc, &si) < 0)
            it_fail("StreamInfo of slow-new");
        gr_stream_info(&si, "slow-upd", "it", "stream_end", fr.rate_hz, fr.up_axis,
                       fr.joint_mask, "");
        if (gait_proto_write(wi, &gait_v1_StreamInfo_desc, &si) < 0)
            it_fail("StreamInfo of slow-upd");
        dds_wait_for_acks(wi, DDS_SECS(2));
        it_sleep(0.3);
        double *last = last_joints();
        int64_t t0_ns = gc_realtime_ns();
        size_t half = (size_t)lround(fr.rate_hz); /* 1 s of frames, the update, 1 s more */
        for (size_t k = 0; k < 2 * half; k++) {
            if (k == half) {
                gr_stream_info(&si, "slow-upd", "it", "stream_end", 10.0, fr.up_axis,
                               fr.joint_mask, "");
                if (gait_proto_write(wi, &gait_v1_StreamInfo_desc, &si) < 0)
                    it_fail("StreamInfo update of slow-upd");
                dds_wait_for_acks(wi, DDS_SECS(2));
                it_sleep(0.2);
            }
            write_frame(wf, &fr, "slow-upd", k, t0_ns, last);
            it_sleep(0.5 / fr.rate_hz);
        }
        free(last);
        dds_wait_for_acks(wf, DDS_SECS(5));
        it_sleep(0.5);
        reason_now(&ctx, gait_v1_REASON_BAD_STREAMINFO, &st1);
        unsigned long long bad = it_reason_count(&st1, gait_v1_REASON_BAD_STREAMINFO) -
                                 it_reason_count(&st0, gait_v1_REASON_BAD_STREAMINFO);
        unsigned long long internal = it_reason_count(&st1, gait_v1_REASON_INTERNAL) -
                                      it_reason_count(&st0, gait_v1_REASON_INTERNAL);
        unsigned long long accepted = st1.frames_accepted - st0.frames_accepted;
        int has_new = 0, has_upd = 0;
        for (uint32_t i = 0; i < st1.stream_status._length; i++) {
            has_new |= !strcmp(st1.stream_status._buffer[i].stream_id, "slow-new");
            has_upd |= !strcmp(st1.stream_status._buffer[i].stream_id, "slow-upd");
        }
        it_log("10 Hz StreamInfos: %llu refused as bad_streaminfo, %llu internal; slow-upd %s, "
               "%llu of its %zu frames accepted; slow-new %s", bad, internal,
               has_upd ? "running" : "gone", accepted, 2 * half, has_new ? "created" : "refused");
        dds_sample_free(&st0, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        dds_sample_free(&st1, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        if (bad != 2 || internal != 0 || has_new || !has_upd || accepted != 2 * half)
            it_fail("10 Hz StreamInfos: %llu bad_streaminfo (2 expected), %llu internal (0), "
                    "slow-new %s, slow-upd %s, %llu of %zu frames accepted",
                    bad, internal, has_new ? "created" : "refused", has_upd ? "running" : "gone",
                    accepted, 2 * half);
        gr_dispose(wi, "slow-upd");
    }

    /* 3. live enrollments refused on the stream side, counted */
    {
        gait_v1_StreamInfo si;
        gr_stream_info(&si, "anon", "it", "stream_end", fr.rate_hz, fr.up_axis, fr.joint_mask,
                       "");
        if (gait_proto_write(wi, &gait_v1_StreamInfo_desc, &si) < 0)
            it_fail("StreamInfo of anon");
        dds_wait_for_acks(wi, DDS_SECS(2));
        it_sleep(0.3);
        gait_v1_DaemonStatus st0, st1;
        reason_now(&ctx, gait_v1_REASON_REQUEST_LIMIT, &st0);
        gc_rpc rpc;
        it_enroll_rpc_open(&rpc, &ctx);
        char why[256];
        int a = live_enroll(&rpc, "not-yet", "walker-a", 0, why, sizeof why);
        it_log("enrollment waiting for a stream: %s (%s)", gc_status_name(a), why);
        int b = live_enroll(&rpc, "not-yet", "walker-b", 0, why, sizeof why);
        it_log("a second one for the same stream: %s (%s)", gc_status_name(b), why);
        int c = live_enroll(&rpc, "anon", "walker-c", 33, why, sizeof why);
        it_log("33 strides: %s (%s)", gc_status_name(c), why);
        int n = live_enroll(&rpc, "anon", "", 0, why, sizeof why);
        it_log("no subject on a stream that claims none: %s (%s)", gc_status_name(n), why);
        gc_rpc_close(&rpc);
        it_sleep(0.2);
        reason_now(&ctx, gait_v1_REASON_REQUEST_LIMIT, &st1);
        unsigned long long lim = it_reason_count(&st1, gait_v1_REASON_REQUEST_LIMIT) -
                                 it_reason_count(&st0, gait_v1_REASON_REQUEST_LIMIT);
        unsigned long long bad_id = it_reason_count(&st1, gait_v1_REASON_BAD_ID) -
                                    it_reason_count(&st0, gait_v1_REASON_BAD_ID);
        dds_sample_free(&st0, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        dds_sample_free(&st1, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        it_log("live enrollments refused: %llu counted request_limit, %llu bad_id", lim, bad_id);
        if (a != gait_v1_STATUS_IN_PROGRESS || b != gait_v1_STATUS_LIMIT ||
            c != gait_v1_STATUS_LIMIT || n != gait_v1_STATUS_INVALID)
            it_fail("live enrollments: %s, %s, %s, %s (in_progress, limit, limit, invalid "
                    "expected)", gc_status_name(a), gc_status_name(b), gc_status_name(c),
                    gc_status_name(n));
        if (lim != 2 || bad_id != 1)
            it_fail("live enrollments refused: %llu request_limit (2 expected), %llu bad_id (1)",
                    lim, bad_id);
        gr_dispose(wi, "anon");
    }

    /* 4. a lower-body stream: its kinetics unknown, counted once a stride */
    int lower_n = 0;
    {
        const char *id = "lower";
        finals f = { id, 0 };
        uint32_t mask = fr.joint_mask & ~((1u << gait_v1_JOINT_NECK) | (1u << gait_v1_JOINT_HEAD) |
                                          (1u << gait_v1_JOINT_SHOULDER_L) |
                                          (1u << gait_v1_JOINT_SHOULDER_R) |
                                          (1u << gait_v1_JOINT_SPINE_MID));
        gait_v1_StreamInfo si;
        gr_stream_info(&si, id, "it", "stream_end", fr.rate_hz, fr.up_axis, mask, "");
        if (gait_proto_write(wi, &gait_v1_StreamInfo_desc, &si) < 0)
            it_fail("StreamInfo of %s", id);
        dds_wait_for_acks(wi, DDS_SECS(2));
        it_sleep(0.3);
        gc_frames lo = fr;
        lo.joint_mask = mask;
        double *last = last_joints();
        int64_t t0_ns = gc_realtime_ns();
        double w0 = it_now();
        for (size_t k = 0; k < lo.n_frames; k++) {
            write_frame(wf, &lo, id, k, t0_ns, last);
            pace(w0, k, lo.rate_hz);
        }
        free(last);
        dds_wait_for_acks(wf, DDS_SECS(5));
        gr_dispose(wi, id);
        take_until(rd, on_result, &f, &f.n, batch);
        lower_n = f.n;
        it_log("%s: %d final results", id, f.n);
        if (f.n < 4)
            it_fail("%s: %d strides answered", id, f.n);
    }

    /* 5. refused frames are no gaps; a restarted sender resynchronised */
    {
        const char *id = "restart";
        gait_v1_StreamInfo si;
        gr_stream_info(&si, id, "it", "stream_end", fr.rate_hz, fr.up_axis, fr.joint_mask, "");
        if (gait_proto_write(wi, &gait_v1_StreamInfo_desc, &si) < 0)
            it_fail("StreamInfo of %s", id);
        dds_wait_for_acks(wi, DDS_SECS(2));
        it_sleep(0.3);
        gait_v1_DaemonStatus st0, st1;
        reason_now(&ctx, gait_v1_REASON_SEQ_GAP, &st0);
        double *last = last_joints();
        /* the first run longer than a burst (0.2 s at max_frame_rate 1000:
         * 200 frames), so that the restart steps back by more */
        size_t half = fr.n_frames;
        int64_t ta = gc_realtime_ns(), tb = ta - 100000000000LL;
        restart_seen q = { ta, ta + (int64_t)((double)half / fr.rate_hz * 1e9), tb,
                           tb + (int64_t)((double)fr.n_frames / fr.rate_hz * 1e9), 0, 0, 0 };
        double w0 = it_now();
        size_t sent = 0;
        /* the walk, frames 40..42 with a NaN; then the sender restarts: the
         * walk again, seq from 1, its clock 100 s back */
        for (size_t i = 0; i < half + fr.n_frames; i++) {
            int second = i >= half;
            size_t k = second ? i - half : i;
            write_frame_as(wf, &fr, id, k, (uint64_t)k + 1, second ? tb : ta, last,
                           !second && k >= 40 && k <= 42);
            sent++;
            pace(w0, i, fr.rate_hz);
        }
        free(last);
        dds_wait_for_acks(wf, DDS_SECS(5));
        gr_dispose(wi, id);
        take_until(rd, on_restart, &q, &q.in_b, batch);
        reason_now(&ctx, gait_v1_REASON_SEQ_GAP, &st1);
        unsigned long long d_gap = it_reason_count(&st1, gait_v1_REASON_SEQ_GAP) -
                                   it_reason_count(&st0, gait_v1_REASON_SEQ_GAP);
        unsigned long long d_rep = it_reason_count(&st1, gait_v1_REASON_SEQ_REPEATED) -
                                   it_reason_count(&st0, gait_v1_REASON_SEQ_REPEATED);
        unsigned long long d_nan = it_reason_count(&st1, gait_v1_REASON_NONFINITE) -
                                   it_reason_count(&st0, gait_v1_REASON_NONFINITE);
        unsigned long long d_back = it_reason_count(&st1, gait_v1_REASON_TIME_BACKWARDS) -
                                    it_reason_count(&st0, gait_v1_REASON_TIME_BACKWARDS);
        unsigned long long d_acc = st1.frames_accepted - st0.frames_accepted;
        dds_sample_free(&st0, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        dds_sample_free(&st1, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        it_log("%s: %zu frames sent, %llu accepted; non-finite %llu, seq gap %llu, seq repeated "
               "%llu, time backwards %llu; final results %d on the first clock, %d on the "
               "second (batch %d), %d elsewhere", id, sent, d_acc, d_nan, d_gap, d_rep, d_back,
               q.in_a, q.in_b, batch, q.other);
        if (d_nan != 3 || d_gap != 0 || d_rep != 1 || d_back != 0 || d_acc != sent - 3)
            it_fail("%s: non-finite %llu (3), seq gap %llu (0), repeated %llu (1), backwards "
                    "%llu (0), accepted %llu (%zu)", id, d_nan, d_gap, d_rep, d_back, d_acc,
                    sent - 3);
        if (q.in_b != batch || q.other)
            it_fail("%s: %d strides answered on the restarted sender's clock (batch %d), %d "
                    "on neither clock", id, q.in_b, batch, q.other);
    }

    gc_frames_free(&fr);
    dds_delete(wf);
    dds_delete(wi);
    gc_close(&ctx);
    it_gaitd_stop_clean(&d, 10);
    /* gaitd's count of strides without kinetics against its results' */
    static char logt[1 << 20];
    it_read_text(d.log_path, logt, sizeof logt);
    const char *k = strstr(logt, "strides without kinetics");
    const char *c = k ? strstr(k, "): ") : NULL;
    unsigned long long unknown = 0, strides = 0;
    if (!c || sscanf(c, "): %llu of %llu", &unknown, &strides) != 2)
        it_fail("no count of strides without kinetics in gaitd's log");
    it_log("gaitd: %llu of %llu strides without kinetics; its final results: %d of %d without "
           "(the lower-body stream's %d)", unknown, strides, n_final_nan, n_final, lower_n);
    if (unknown != (unsigned long long)n_final_nan || n_final_nan < lower_n ||
        strides != (unsigned long long)n_final)
        it_fail("%llu strides counted without kinetics, %d final results without them (%llu "
                "kinematic results, %d final)", unknown, n_final_nan, strides, n_final);
    return 0;
}
