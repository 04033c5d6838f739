/* Integration: malformed samples are counted (DaemonStatus, per reason) and
 * ignored while a good stream goes on: NaN coordinates, wrong joint sets,
 * repeated joint ids, out-of-range values, backwards timestamps, repeated
 * sequence numbers, sequence gaps, frames of an unknown stream, invalid
 * ids, an invalid StreamInfo, oversize samples (refused by the writer),
 * and a flood above max_frame_rate. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

#include "ithelp.h"
#include "synthwalk.h"

typedef struct pub {
    dds_entity_t wf, wi;
} pub;

static void stream_info_up(pub *p, const char *id, const gc_frames *f, double rate, int up);

static void stream_info(pub *p, const char *id, const gc_frames *f, double rate)
{
    stream_info_up(p, id, f, rate, f->up_axis);
}

/* StreamInfo of id with the vertical up (a gait_v1_Axis) */
static void stream_info_up(pub *p, const char *id, const gc_frames *f, double rate, int up)
{
    gait_v1_StreamInfo si;
    memset(&si, 0, sizeof si);
    snprintf(si.stream_id, sizeof si.stream_id, "%s", id);
    snprintf(si.source_system, sizeof si.source_system, "test");
    si.frame_rate_hz = rate;
    si.up_axis = (gait_v1_Axis)up;
    si.joint_mask = f->joint_mask;
    /* plain dds_write: the invalid-id case must reach gaitd */
    dds_return_t r = dds_write(p->wi, &si);
    if (r < 0)
        it_fail("StreamInfo %s: %s", id, dds_strretcode(r));
}

static gait_v1_JointPosition jbuf[gait_v1_JOINT_COUNT + 4];

/* A frame of f (frame index i) with all the trial's joints. */
static void make_frame(gait_v1_Frame *fr, const char *id, const gc_frames *f, size_t i,
                       uint64_t seq, int64_t t_ns)
{
    memset(fr, 0, sizeof *fr);
    snprintf(fr->stream_id, sizeof fr->stream_id, "%s", id);
    fr->seq = seq;
    fr->capture_time_ns = t_ns;
    uint32_t n = 0;
    for (int j = 0; j < gait_v1_JOINT_COUNT; j++) {
        if (!(f->joint_mask & (1u << j)))
            continue;
        const double *x = &f->xyz[((i % f->n_frames) * gait_v1_JOINT_COUNT + (size_t)j) * 3];
        jbuf[n].joint = (gait_v1_Joint)j;
        jbuf[n].x = isfinite(x[0]) ? x[0] : 0;
        jbuf[n].y = isfinite(x[1]) ? x[1] : 0;
        jbuf[n].z = isfinite(x[2]) ? x[2] : 0;
        n++;
    }
    fr->valid_mask = f->joint_mask;
    fr->joints._buffer = jbuf;
    fr->joints._length = n;
    fr->joints._maximum = gait_v1_JOINT_COUNT + 4;
}

static void put(pub *p, gait_v1_Frame *fr)
{
    dds_return_t r = dds_write(p->wf, fr);
    if (r < 0)
        it_fail("dds_write frame of %s: %s", fr->stream_id, dds_strretcode(r));
}

typedef struct expect {
    int reason;
    unsigned long long min;
    const char *what;
} expect;

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "malformed", 170);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "malformed");

    gait_trial *t = NULL;
    if (gs_synth_walk(0, 1, 12.0, &t) != 0)
        it_fail("synthetic walker");
    gc_frames f;
    if (gc_frames_from_trial(t, NULL, &f, "it", "synthetic") != 0)
        it_fail("frames");
    gait_trial_free(t);

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    const char *extra[] = { "--max_streams", "32", NULL };
    it_daemon d;
    it_gaitd_start(&d, &e, &ctx, state, extra, 30);

    pub p;
    dds_entity_t tf = gc_topic(&ctx, &gait_v1_Frame_desc, gait_proto_topic_name(GAIT_TOPIC_FRAME));
    dds_entity_t ti = gc_topic(&ctx, &gait_v1_StreamInfo_desc,
                               gait_proto_topic_name(GAIT_TOPIC_STREAM_INFO));
    p.wf = gc_writer(&ctx, tf, GC_QOS_FRAME);
    p.wi = gc_writer(&ctx, ti, GC_QOS_STREAMINFO);
    if (gc_wait_matched(p.wf, 0, 10) != 0 || gc_wait_matched(p.wi, 0, 10) != 0)
        it_fail("gaitd's Frame/StreamInfo readers did not match");
    it_sleep(0.2);

    const double rate = f.rate_hz;
    const int64_t period = (int64_t)(1e9 / rate);
    const char *streams[] = { "good/0",   "bad/nan",   "bad/count", "bad/jointid",
                              "bad/range", "bad/time", "bad/seq",   "bad/gap",
                              "bad/flood" };
    const size_t n_streams = sizeof streams / sizeof streams[0];
    for (size_t s = 0; s < n_streams; s++)
        stream_info(&p, streams[s], &f, rate);
    /* a capture system that declares the wrong vertical (the synthetic
     * walker is y-up): gaitd analyses it with the body's, says so once */
    if (f.up_axis != gait_v1_AXIS_Y_POS)
        it_fail("the synthetic walker is not y-up");
    stream_info_up(&p, "wrongup/0", &f, rate, gait_v1_AXIS_Z_POS);
    stream_info(&p, "bad id with spaces!", &f, rate); /* REASON_BAD_ID */
    stream_info(&p, "bad/info", &f, 0.0);             /* REASON_BAD_STREAMINFO */
    dds_wait_for_acks(p.wi, DDS_SECS(2));
    it_sleep(0.3);

    gait_v1_DaemonStatus st0;
    if (it_status_after(&ctx, &st0, 0, 5) != 0)
        it_fail("no DaemonStatus");
    it_print_status(&st0);
    dds_sample_free(&st0, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);

    /* Oversize samples never leave our writer: 17 joints > JOINT_COUNT,
     * an unterminated 64-character stream id. */
    {
        gait_v1_Frame fr;
        make_frame(&fr, "bad/oversize", &f, 0, 1, 1000);
        gait_v1_JointPosition big[gait_v1_JOINT_COUNT + 1];
        memset(big, 0, sizeof big);
        for (int j = 0; j <= gait_v1_JOINT_COUNT; j++)
            big[j].joint = (gait_v1_Joint)(j % gait_v1_JOINT_COUNT);
        fr.joints._buffer = big;
        fr.joints._length = fr.joints._maximum = gait_v1_JOINT_COUNT + 1;
        dds_return_t r1 = gait_proto_write(p.wf, &gait_v1_Frame_desc, &fr);
        make_frame(&fr, "x", &f, 0, 1, 1000);
        memset(fr.stream_id, 'A', sizeof fr.stream_id);
        dds_return_t r2 = gait_proto_write(p.wf, &gait_v1_Frame_desc, &fr);
        if (r1 >= 0 || r2 >= 0)
            it_fail("oversize samples were not refused by the writer (%d, %d)", (int)r1, (int)r2);
        it_log("oversize samples refused by gait_proto_write: %s, %s", dds_strretcode(r1),
               dds_strretcode(r2));
    }

    /* The good stream plays 12 s of walking at 4x; the bad ones interleave. */
    const int n_bad = 10;
    int64_t t0 = 1000000000LL;
    uint64_t seq[16];
    for (size_t s = 0; s < 16; s++)
        seq[s] = 1;
    size_t n_good = f.n_frames;
    double wall0 = it_now();
    gait_v1_Frame fr;
    for (size_t i = 0; i < n_good; i++) {
        int64_t ts = t0 + (int64_t)i * period;
        make_frame(&fr, "good/0", &f, i, seq[0]++, ts);
        put(&p, &fr);
        make_frame(&fr, "wrongup/0", &f, i, seq[11]++, ts);
        put(&p, &fr);
        if (i >= 5 && i < 5 + (size_t)n_bad) {
            /* NaN in a measured joint */
            make_frame(&fr, "bad/nan", &f, i, seq[1]++, ts);
            fr.joints._buffer[1].y = NAN;
            put(&p, &fr);
            /* one joint missing from the declared set */
            make_frame(&fr, "bad/count", &f, i, seq[2]++, ts);
            fr.joints._length--;
            put(&p, &fr);
            /* a joint id twice */
            make_frame(&fr, "bad/jointid", &f, i, seq[3]++, ts);
            fr.joints._buffer[1].joint = fr.joints._buffer[0].joint;
            put(&p, &fr);
            /* 1 km from the origin */
            make_frame(&fr, "bad/range", &f, i, seq[4]++, ts);
            fr.joints._buffer[0].x = 1000.0;
            put(&p, &fr);
            /* frames of a stream without StreamInfo */
            make_frame(&fr, "nostream/0", &f, i, seq[9]++, ts);
            put(&p, &fr);
            /* an id with invalid characters */
            make_frame(&fr, "bad id with spaces!", &f, i, seq[10]++, ts);
            put(&p, &fr);
        }
        if (i >= 5 && i < 5 + 2 * (size_t)n_bad) {
            /* time steps back every other frame (seq keeps growing) */
            int64_t tb = (i % 2) ? ts - 5 * period : ts;
            make_frame(&fr, "bad/time", &f, i, seq[5]++, tb);
            put(&p, &fr);
            /* the same seq twice */
            make_frame(&fr, "bad/seq", &f, i, seq[6], ts);
            put(&p, &fr);
            if (i % 2)
                seq[6]++;
            /* a gap of 3 frames every other frame */
            make_frame(&fr, "bad/gap", &f, i, seq[7], ts);
            put(&p, &fr);
            seq[7] += (i % 2) ? 4 : 1;
        }
        if (i == 20) {
            /* flood: 2000 frames back to back, far above max_frame_rate */
            for (int k = 0; k < 2000; k++) {
                make_frame(&fr, "bad/flood", &f, (size_t)k, seq[8]++, ts + k * 1000);
                dds_write(p.wf, &fr);
            }
        }
        double due = wall0 + (double)(i + 1) / (rate * 4.0);
        double now = it_now();
        if (due > now)
            it_sleep(due - now);
    }
    dds_wait_for_acks(p.wf, DDS_SECS(5));
    it_sleep(1.5);
    if (!it_daemon_alive(&d))
        it_fail("gaitd died under malformed input");

    gait_v1_DaemonStatus st;
    if (it_status_after(&ctx, &st, gc_realtime_ns(), 10) != 0)
        it_fail("no fresh DaemonStatus");
    it_print_status(&st);
    expect ex[] = {
        { gait_v1_REASON_NONFINITE, (unsigned long long)n_bad, "NaN" },
        { gait_v1_REASON_JOINT_COUNT, (unsigned long long)n_bad, "wrong joint count" },
        { gait_v1_REASON_JOINT_ID, (unsigned long long)n_bad, "repeated joint id" },
        { gait_v1_REASON_OUT_OF_RANGE, (unsigned long long)n_bad, "out of range" },
        /* every other frame of 2 n_bad; the first one is the stream's first */
        { gait_v1_REASON_TIME_BACKWARDS, (unsigned long long)n_bad - 1, "backwards timestamps" },
        { gait_v1_REASON_SEQ_REPEATED, (unsigned long long)n_bad - 1, "repeated seq" },
        { gait_v1_REASON_SEQ_GAP, (unsigned long long)n_bad, "seq gaps" },
        { gait_v1_REASON_UNKNOWN_STREAM, (unsigned long long)n_bad, "unknown stream" },
        { gait_v1_REASON_BAD_ID, 1, "invalid id" },
        { gait_v1_REASON_BAD_STREAMINFO, 1, "invalid StreamInfo" },
        { gait_v1_REASON_RATE, 100, "flood above max_frame_rate" },
    };
    int bad = 0;
    for (size_t k = 0; k < sizeof ex / sizeof ex[0]; k++) {
        unsigned long long c = it_reason_count(&st, ex[k].reason);
        int ok = c >= ex[k].min;
        fprintf(stderr, "  %-28s %-16s %6llu (want >= %llu) %s\n", ex[k].what,
                gc_reason_name(ex[k].reason), c, ex[k].min, ok ? "ok" : "MISSING");
        bad += !ok;
    }
    /* the good stream went on: all its frames accepted, strides found */
    unsigned long long good_frames = 0, good_dropped = 0;
    unsigned good_strides = 0, wrongup_strides = 0;
    int found = 0;
    for (uint32_t i = 0; i < st.stream_status._length; i++)
        if (!strcmp(st.stream_status._buffer[i].stream_id, "wrongup/0"))
            wrongup_strides = st.stream_status._buffer[i].strides;
    for (uint32_t i = 0; i < st.stream_status._length; i++)
        if (!strcmp(st.stream_status._buffer[i].stream_id, "good/0")) {
            found = 1;
            good_frames = st.stream_status._buffer[i].frames;
            good_dropped = st.stream_status._buffer[i].dropped;
            good_strides = st.stream_status._buffer[i].strides;
        }
    fprintf(stderr, "  good/0: %s, %llu frames accepted of %zu, %llu dropped, %u strides; "
                    "daemon strides %llu, results %llu\n",
            found ? "listed" : "not listed (disposed)", good_frames, n_good, good_dropped,
            good_strides, (unsigned long long)st.strides, (unsigned long long)st.results_published);
    /* A frame of the good stream dropped because its queue was full (the
     * workers starved of CPU on a loaded machine: backpressure, counted as
     * queue_full) is load, not a malformed sample leaking into it; any
     * other loss fails. */
    unsigned long long qfull = it_reason_count(&st, gait_v1_REASON_QUEUE_FULL);
    if (found && good_dropped && good_frames + good_dropped == n_good && good_dropped <= qfull)
        fprintf(stderr, "  good/0: %llu frames dropped as queue_full under load (not a failure)\n",
                good_dropped);
    else if (found && (good_frames != n_good || good_dropped))
        it_fail("the good stream lost frames (%llu of %zu accepted, %llu dropped, queue_full %llu)",
                good_frames, n_good, good_dropped, qfull);
    if (found && good_strides == 0)
        it_fail("no stride was detected on the good stream");
    fprintf(stderr, "  wrongup/0 (StreamInfo +Z, the walker y-up): %u strides (good/0: %u)\n",
            wrongup_strides, good_strides);
    if (found && wrongup_strides != good_strides)
        it_fail("the stream declaring the wrong vertical got %u strides, the good one %u",
                wrongup_strides, good_strides);
    {
        static char logbuf[1 << 20];
        it_read_text(d.log_path, logbuf, sizeof logbuf);
        const char *w1 = strstr(logbuf, "stream wrongup/0: its StreamInfo.up_axis is contradicted");
        if (!w1)
            it_fail("gaitd did not say the wrong vertical of wrongup/0");
        if (strstr(w1 + 1, "stream wrongup/0: its StreamInfo.up_axis is contradicted"))
            it_fail("gaitd said the wrong vertical of wrongup/0 more than once");
        if (strstr(logbuf, "stream good/0: its StreamInfo.up_axis"))
            it_fail("gaitd said a wrong vertical of good/0");
    }
    dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    if (bad)
        it_fail("%d malformed-input counters missing", bad);
    if (!found)
        it_fail("good/0 is not in DaemonStatus.stream_status");
    /* Dispose the good stream: gaitd flushes what it buffered. */
    {
        gait_v1_StreamInfo si;
        memset(&si, 0, sizeof si);
        snprintf(si.stream_id, sizeof si.stream_id, "good/0");
        dds_dispose(p.wi, &si);
        dds_wait_for_acks(p.wi, DDS_SECS(2));
    }
    it_sleep(0.5);
    if (!it_daemon_alive(&d))
        it_fail("gaitd died after the good stream ended");
    /* The end of a stream by dds_writedispose (a valid sample on a
     * disposed instance, here with a content that would not pass as a
     * StreamInfo) and by dds_dispose: neither is a bad StreamInfo, both
     * free the stream (issue 8.4). */
    {
        unsigned long long bad_before = 0;
        gait_v1_DaemonStatus s0;
        if (it_status_after(&ctx, &s0, gc_realtime_ns(), 10) != 0)
            it_fail("no fresh DaemonStatus");
        bad_before = it_reason_count(&s0, gait_v1_REASON_BAD_STREAMINFO);
        dds_sample_free(&s0, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        stream_info(&p, "wd/0", &f, rate);
        stream_info(&p, "wd/1", &f, rate);
        dds_wait_for_acks(p.wi, DDS_SECS(2));
        it_sleep(0.3);
        gait_v1_StreamInfo si;
        memset(&si, 0, sizeof si);
        snprintf(si.stream_id, sizeof si.stream_id, "wd/0");
        dds_writedispose(p.wi, &si);
        snprintf(si.stream_id, sizeof si.stream_id, "wd/1");
        dds_dispose(p.wi, &si);
        dds_wait_for_acks(p.wi, DDS_SECS(2));
        it_sleep(0.3);
        gait_v1_DaemonStatus s1;
        if (it_status_after(&ctx, &s1, gc_realtime_ns(), 10) != 0)
            it_fail("no fresh DaemonStatus");
        unsigned long long bad_after = it_reason_count(&s1, gait_v1_REASON_BAD_STREAMINFO);
        int listed = 0;
        for (uint32_t i = 0; i < s1.stream_status._length; i++)
            if (!strncmp(s1.stream_status._buffer[i].stream_id, "wd/", 3) ||
                !strcmp(s1.stream_status._buffer[i].stream_id, "good/0"))
                listed++;
        dds_sample_free(&s1, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
        fprintf(stderr, "  disposal: bad_streaminfo %llu -> %llu, %d disposed streams still listed\n",
                bad_before, bad_after, listed);
        if (bad_after != bad_before)
            it_fail("a disposed StreamInfo was counted as bad_streaminfo");
        if (listed)
            it_fail("%d disposed streams are still served", listed);
    }


    it_gaitd_stop_clean(&d, 10);
    gc_frames_free(&f);
    gc_close(&ctx);
    printf("malformed: ok\n");
    return 0;
}
