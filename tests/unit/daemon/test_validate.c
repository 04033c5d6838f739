/* gaitd input validation: every bad-input kind of the brief is refused with
 * its reason (and counted), good frames pass, the rate limit holds. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "gait_proto.h"
#include "validate.h"

#define MASK (GD_REQUIRED_JOINTS | (1u << gait_v1_JOINT_PELVIS) | (1u << gait_v1_JOINT_NECK))

typedef struct fr {
    gait_v1_Frame f;
    gait_v1_JointPosition j[gait_v1_JOINT_COUNT + 1];
    gait_v1_FootForce ff[3];
    gait_v1_PlateForce pf[gait_v1_PLATES_MAX + 1];
} fr;

static void make(fr *x, uint64_t seq, int64_t t)
{
    memset(x, 0, sizeof *x);
    gait_proto_set_string(x->f.stream_id, sizeof x->f.stream_id, "s1");
    x->f.seq = seq;
    x->f.capture_time_ns = t;
    uint32_t n = 0;
    for (unsigned j = 0; j < gait_v1_JOINT_COUNT; j++)
        if (MASK & (1u << j)) {
            x->j[n] = (gait_v1_JointPosition) { (gait_v1_Joint) j, 0.1 * j, 0.2, 0.9 };
            n++;
        }
    x->f.joints._buffer = x->j;
    x->f.joints._length = n;
    x->f.valid_mask = MASK;
    x->f.forces._buffer = x->ff;
    x->f.plates._buffer = x->pf;
}

#define MS 1000000LL

static void test_good_and_sequence(void **state)
{
    (void) state;
    gd_frame_check c;
    gd_frame_check_init(&c, MASK, 1.0, 200);
    fr x;
    uint64_t missing;
    int64_t now = 0;
    make(&x, 10, 1000 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing), gait_v1_REASON_NONE);
    assert_int_equal(missing, 0);
    make(&x, 11, 1010 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing), gait_v1_REASON_NONE);
    /* repeated sequence number */
    make(&x, 11, 1020 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing), gait_v1_REASON_SEQ_REPEATED);
    make(&x, 5, 1020 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing), gait_v1_REASON_SEQ_REPEATED);
    /* timestamp going backwards (and equal) */
    make(&x, 12, 1005 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing), gait_v1_REASON_TIME_BACKWARDS);
    make(&x, 12, 1010 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing), gait_v1_REASON_TIME_BACKWARDS);
    /* missing sequence numbers: accepted, the gap reported: 13 and 14
     * (12 came, refused for its time: counted for that, not as a gap) */
    make(&x, 15, 1040 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing), gait_v1_REASON_NONE);
    assert_int_equal(missing, 2);
    /* a refused frame did not move the state */
    make(&x, 16, 1050 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing), gait_v1_REASON_NONE);
    assert_int_equal(missing, 0);
}

/* A frame refused for its content (a value, its joints) came: it is
 * counted for that, and the next accepted frame does not count it again
 * as missing; frames that never came are, once, whether the frame after
 * the gap is accepted or not. Counted against the frames sent. */
static void test_refused_not_gap(void **state)
{
    (void) state;
    gd_frame_check c;
    gd_frame_check_init(&c, MASK, 1.0, 200);
    fr x;
    uint64_t missing, gaps = 0, refused = 0;
    int64_t now = 0;
    /* seq 1..30: 5, 6 non-finite, 9 out of range, 12 a joint short, 13
     * one too many; 20..22 and 27 never sent; 23 non-finite */
    for (uint64_t q = 1; q <= 30; q++) {
        if ((q >= 20 && q <= 22) || q == 27)
            continue;
        make(&x, q, (int64_t) q * 10 * MS);
        if (q == 5 || q == 6 || q == 23)
            x.j[1].x = NAN;
        if (q == 9)
            x.j[0].y = 500.0;
        if (q == 12)
            x.f.joints._length--;
        if (q == 13) {
            x.j[x.f.joints._length] = (gait_v1_JointPosition) { gait_v1_JOINT_HEAD, 0, 0, 1 };
            x.f.joints._length++;
        }
        gait_v1_Reason r = gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing);
        gaps += missing;
        refused += r != gait_v1_REASON_NONE;
        if (q == 5 || q == 6 || q == 23)
            assert_int_equal(r, gait_v1_REASON_NONFINITE);
        else if (q == 9)
            assert_int_equal(r, gait_v1_REASON_OUT_OF_RANGE);
        else if (q == 12)
            assert_int_equal(r, gait_v1_REASON_JOINT_COUNT);
        else if (q == 13)
            assert_int_equal(r, gait_v1_REASON_JOINT_COUNT);
        else
            assert_int_equal(r, gait_v1_REASON_NONE);
        if (q == 23)
            assert_int_equal(missing, 3); /* 20..22, said with the frame after them */
        if (q == 7 || q == 10 || q == 14 || q == 24)
            assert_int_equal(missing, 0); /* after refused ones: none */
    }
    assert_int_equal(refused, 6);
    assert_int_equal(gaps, 4);
}

/* A sender that restarts (its seq from 1 again, its clock perhaps too):
 * a step back of more than a burst (0.2 s at the rate limit, 40 frames at
 * 200 Hz) resynchronises at the first such frame, accepted, whatever its
 * time; the frames after it are accepted without a gap. A smaller step
 * back stays a repeat, and so does a frame at the old seq once more. */
static void test_seq_resync(void **state)
{
    (void) state;
    gd_frame_check c;
    gd_frame_check_init(&c, MASK, 1.0, 200);
    fr x;
    uint64_t missing;
    int64_t now = 0;
    for (uint64_t q = 1000; q < 1100; q++) {
        make(&x, q, (int64_t) q * 10 * MS);
        assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing),
                         gait_v1_REASON_NONE);
        assert_false(c.resynced);
    }
    /* 40 back (the burst): a repeat, refused */
    make(&x, 1059, 1099 * 10 * MS + 5 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing),
                     gait_v1_REASON_SEQ_REPEATED);
    assert_false(c.resynced);
    /* far back: seq 1 at an earlier time, the sender restarted */
    make(&x, 1, 5 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing), gait_v1_REASON_NONE);
    assert_true(c.resynced);
    assert_int_equal(missing, 0);
    assert_true(c.resync_prev_time_ns == 1099 * 10 * MS);
    for (uint64_t q = 2; q < 50; q++) {
        make(&x, q, 5 * MS + (int64_t) (q - 1) * 10 * MS);
        assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing),
                         gait_v1_REASON_NONE);
        assert_int_equal(missing, 0);
        assert_false(c.resynced);
    }
    /* the restarted sender's own repeats and gaps as before */
    make(&x, 49, 49 * 10 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing),
                     gait_v1_REASON_SEQ_REPEATED);
    make(&x, 53, 53 * 10 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 10 * MS, &missing), gait_v1_REASON_NONE);
    assert_int_equal(missing, 3);
}

/* The wire's joints onto the kinematics' own: the pelvis axis (the last
 * joint of each) among them, spine mid and head (no kinematics joint) not */
static void test_joint_map(void **state)
{
    (void) state;
    assert_int_equal(gd_wire_joint_to_kin(gait_v1_JOINT_PELVIS_UP), GAIT_JOINT_PELVIS_UP);
    assert_int_equal(gd_wire_joint_to_kin(gait_v1_JOINT_NECK), GAIT_JOINT_NECK);
    assert_int_equal(gd_wire_joint_to_kin(gait_v1_JOINT_TOE_R), GAIT_JOINT_TOE_R);
    assert_int_equal(gd_wire_joint_to_kin(gait_v1_JOINT_SPINE_MID), -1);
    assert_int_equal(gd_wire_joint_to_kin(gait_v1_JOINT_HEAD), -1);
    assert_int_equal(gd_wire_joint_to_kin((int) gait_v1_JOINT_COUNT), -1);
    /* every kinematics joint has exactly one wire joint */
    int seen[GAIT_JOINT_COUNT] = { 0 };
    for (int w = 0; w < (int) gait_v1_JOINT_COUNT; w++) {
        int k = gd_wire_joint_to_kin(w);
        if (k >= 0)
            seen[k]++;
    }
    for (int k = 0; k < GAIT_JOINT_COUNT; k++)
        assert_int_equal(seen[k], 1);
    /* a frame with the pelvis axis gives the kinematics' PELVIS_UP */
    fr x;
    make(&x, 1, 0);
    x.j[x.f.joints._length++] = (gait_v1_JointPosition) { gait_v1_JOINT_PELVIS_UP, 0.1, 1.4, 0.02 };
    x.f.valid_mask |= 1u << gait_v1_JOINT_PELVIS_UP;
    gait_kin_frame kf;
    gd_frame_to_kin(&x.f, 1.0, 0, &kf);
    assert_true(kf.valid & (1u << GAIT_JOINT_PELVIS_UP));
    assert_true(fabs(kf.xyz[GAIT_JOINT_PELVIS_UP][1] - 1.4) < 1e-12);
    /* an older writer's StreamInfo.neck_from_pelvis: its neck is the
     * pelvis axis; a PELVIS_UP sent beside it wins */
    gait_kin_frame k2 = kf;
    gd_frame_neck_as_pelvis_axis(&k2);
    assert_false(k2.valid & (1u << GAIT_JOINT_NECK));
    assert_true(isnan(k2.xyz[GAIT_JOINT_NECK][0]));
    assert_true(fabs(k2.xyz[GAIT_JOINT_PELVIS_UP][1] - 1.4) < 1e-12);
    fr y;
    make(&y, 1, 0);
    gd_frame_to_kin(&y.f, 1.0, 0, &k2);
    assert_true(k2.valid & (1u << GAIT_JOINT_NECK));
    assert_false(k2.valid & (1u << GAIT_JOINT_PELVIS_UP));
    double neck[3];
    memcpy(neck, k2.xyz[GAIT_JOINT_NECK], sizeof neck);
    gd_frame_neck_as_pelvis_axis(&k2);
    assert_true(k2.valid & (1u << GAIT_JOINT_PELVIS_UP));
    assert_false(k2.valid & (1u << GAIT_JOINT_NECK));
    assert_memory_equal(k2.xyz[GAIT_JOINT_PELVIS_UP], neck, sizeof neck);
}

static void test_bad_values(void **state)
{
    (void) state;
    gd_frame_check c;
    fr x;
    uint64_t missing;
    int64_t now = 0;
    uint64_t seq = 1;
#define CHECK(expect) do {                                                         \
        gd_frame_check_init(&c, MASK, 1.0, 200);                                   \
        assert_int_equal(gd_frame_check_run(&c, &x.f, now += 100 * MS, &missing), (expect)); \
    } while (0)
    make(&x, seq, 1);
    x.j[2].x = NAN;
    CHECK(gait_v1_REASON_NONFINITE);
    make(&x, seq, 1);
    x.j[0].z = INFINITY;
    CHECK(gait_v1_REASON_NONFINITE);
    make(&x, seq, 1);
    x.j[1].y = -HUGE_VAL;
    CHECK(gait_v1_REASON_NONFINITE);
    make(&x, seq, 1);
    x.j[1].y = 150.0; /* 150 m */
    CHECK(gait_v1_REASON_OUT_OF_RANGE);
    /* millimetre stream: 150 m is 150000 mm */
    make(&x, seq, 1);
    x.j[1].y = 1500.0;
    gd_frame_check_init(&c, MASK, 0.001, 200);
    assert_int_equal(gd_frame_check_run(&c, &x.f, now += 100 * MS, &missing), gait_v1_REASON_NONE);
    /* wrong joint count: one missing, one extra */
    make(&x, seq, 1);
    x.f.joints._length--;
    CHECK(gait_v1_REASON_JOINT_COUNT);
    make(&x, seq, 1);
    x.j[x.f.joints._length++] = (gait_v1_JointPosition) { gait_v1_JOINT_HEAD, 0, 0, 1.7 };
    CHECK(gait_v1_REASON_JOINT_COUNT);
    /* repeated joint id, unknown joint id */
    make(&x, seq, 1);
    x.j[1].joint = x.j[0].joint;
    CHECK(gait_v1_REASON_JOINT_ID);
    make(&x, seq, 1);
    x.j[1].joint = (gait_v1_Joint) 40;
    CHECK(gait_v1_REASON_JOINT_ID);
    make(&x, seq, 1);
    x.f.valid_mask |= 1u << gait_v1_JOINT_HEAD; /* valid bit of a joint not carried */
    CHECK(gait_v1_REASON_JOINT_ID);
    /* a joint not measured (valid bit clear) is fine */
    make(&x, seq, 1);
    x.f.valid_mask &= ~(1u << gait_v1_JOINT_NECK);
    CHECK(gait_v1_REASON_NONE);
    /* bad stream id */
    make(&x, seq, 1);
    strcpy(x.f.stream_id, "bad id");
    CHECK(gait_v1_REASON_BAD_ID);
    make(&x, seq, 1);
    memset(x.f.stream_id, 'a', sizeof x.f.stream_id); /* unterminated: oversize */
    CHECK(gait_v1_REASON_BAD_ID);
    /* forces */
    make(&x, seq, 1);
    x.ff[0] = (gait_v1_FootForce) { gait_v1_SIDE_LEFT, { 0, 0, 700 }, { 0.1, 0.2, 0 }, 1.0 };
    x.f.forces._length = 1;
    CHECK(gait_v1_REASON_NONE);
    x.ff[0].force[2] = NAN;
    CHECK(gait_v1_REASON_NONFINITE);
    x.ff[0].force[2] = 1e9;
    CHECK(gait_v1_REASON_OUT_OF_RANGE);
    x.ff[0].force[2] = 700;
    x.ff[1] = x.ff[0]; /* two left feet */
    x.f.forces._length = 2;
    CHECK(gait_v1_REASON_OUT_OF_RANGE);
    x.ff[1].side = gait_v1_SIDE_NONE;
    CHECK(gait_v1_REASON_OUT_OF_RANGE);
    /* plates (unassigned): each at most once, 0..7, finite, in range */
    make(&x, seq, 1);
    x.pf[0] = (gait_v1_PlateForce) { 0, { 0, 0, 700 }, { 0.1, 0.2, 0 }, 1.0 };
    x.pf[1] = (gait_v1_PlateForce) { 7, { 0, 0, 10 }, { 0.6, 0.2, 0 }, 0.0 };
    x.f.plates._length = 2;
    CHECK(gait_v1_REASON_NONE);
    x.pf[1].plate = 0;
    CHECK(gait_v1_REASON_OUT_OF_RANGE);
    x.pf[1].plate = gait_v1_PLATES_MAX;
    CHECK(gait_v1_REASON_OUT_OF_RANGE);
    x.pf[1].plate = 3;
    x.pf[1].cop[1] = NAN;
    CHECK(gait_v1_REASON_NONFINITE);
    x.pf[1].cop[1] = 1e9;
    CHECK(gait_v1_REASON_OUT_OF_RANGE);
    x.pf[1].cop[1] = 0.2;
    x.pf[1].free_moment = 1e9;
    CHECK(gait_v1_REASON_OUT_OF_RANGE);
    x.pf[1].free_moment = 0.0;
    x.f.plates._length = gait_v1_PLATES_MAX + 1;
    CHECK(gait_v1_REASON_OUT_OF_RANGE);
#undef CHECK
}

static void test_rate_flood(void **state)
{
    (void) state;
    gd_frame_check c;
    gd_frame_check_init(&c, MASK, 1.0, 100); /* 100 Hz, burst 20 */
    fr x;
    uint64_t missing;
    unsigned ok = 0, rate = 0;
    /* 1000 frames at once: the burst passes, the rest is dropped */
    for (unsigned i = 0; i < 1000; i++) {
        make(&x, i + 1, (int64_t) (i + 1) * 10 * MS);
        gait_v1_Reason r = gd_frame_check_run(&c, &x.f, 5 * MS, &missing);
        ok += r == gait_v1_REASON_NONE;
        rate += r == gait_v1_REASON_RATE;
    }
    assert_int_equal(ok, 20);
    assert_int_equal(rate, 980);
    /* frames dropped for the rate are not counted as a sequence gap later */
    make(&x, 1001, 1001 * 10 * MS);
    assert_int_equal(gd_frame_check_run(&c, &x.f, 5 * MS + 1000 * MS, &missing), gait_v1_REASON_NONE);
    assert_int_equal(missing, 0);
    /* at the allowed rate everything passes again */
    gd_frame_check_init(&c, MASK, 1.0, 100);
    ok = 0;
    for (unsigned i = 0; i < 500; i++) {
        make(&x, i + 1, (int64_t) (i + 1) * 10 * MS);
        ok += gd_frame_check_run(&c, &x.f, (int64_t) (i + 1) * 10 * MS, &missing) == gait_v1_REASON_NONE;
    }
    assert_int_equal(ok, 500);
    /* twice the rate: about half dropped */
    gd_frame_check_init(&c, MASK, 1.0, 100);
    ok = 0;
    for (unsigned i = 0; i < 1000; i++) {
        make(&x, i + 1, (int64_t) (i + 1) * 5 * MS);
        ok += gd_frame_check_run(&c, &x.f, (int64_t) (i + 1) * 5 * MS, &missing) == gait_v1_REASON_NONE;
    }
    assert_true(ok >= 500 && ok <= 530);
}

/* A backlog taken at one instant (frames that waited in the reader) is
 * judged on its send times; timestamps cannot buy more than the rate over
 * the wall time that passed. */
static void test_rate_backlog(void **state)
{
    (void) state;
    const int64_t real0 = 1700000000LL * 1000000000LL, mono0 = 5000 * MS;
    /* the clamp: the past maps back, the future (or no timestamp) is now */
    assert_int_equal(gd_frame_sent_ns(mono0, real0, real0 - 40 * MS), mono0 - 40 * MS);
    assert_int_equal(gd_frame_sent_ns(mono0, real0, real0 + 40 * MS), mono0);
    assert_int_equal(gd_frame_sent_ns(mono0, real0, 0), mono0);
    gd_frame_check c;
    gd_frame_check_init(&c, MASK, 1.0, 100); /* 100 Hz, burst 20 */
    fr x;
    uint64_t missing;
    /* 0.64 s of a 100 Hz stream, sent on time, all taken at mono0 */
    unsigned ok = 0;
    for (unsigned i = 0; i < 64; i++) {
        make(&x, i + 1, (int64_t) (i + 1) * 10 * MS);
        int64_t sent = gd_frame_sent_ns(mono0, real0, real0 - (int64_t) (64 - i) * 10 * MS);
        ok += gd_frame_check_run(&c, &x.f, sent, &missing) == gait_v1_REASON_NONE;
    }
    assert_int_equal(ok, 64);
    /* a flood that backdates its timestamps, 10 ms apart from an hour
     * ago, all at one instant: it gains GD_FRAME_MAX_WAIT_NS of the rate
     * once, then nothing but the wall time that passes */
    gd_frame_check_init(&c, MASK, 1.0, 100);
    ok = 0;
    for (unsigned i = 0; i < 1000; i++) {
        make(&x, i + 1, (int64_t) (i + 1) * 10 * MS);
        int64_t sent = gd_frame_sent_ns(mono0, real0, real0 - 3600000 * MS + (int64_t) i * 10 * MS);
        ok += gd_frame_check_run(&c, &x.f, sent, &missing) == gait_v1_REASON_NONE;
    }
    assert_true(ok <= 20 + 1); /* all map to mono0 - 3 s: the burst only */
    ok = 0;
    for (unsigned i = 0; i < 1000; i++) {
        make(&x, 1001 + i, (int64_t) (1001 + i) * 10 * MS);
        int64_t sent = gd_frame_sent_ns(mono0 + 50 * MS, real0 + 50 * MS,
                                        real0 + 50 * MS - 2990 * MS + (int64_t) i * 3 * MS);
        ok += gd_frame_check_run(&c, &x.f, sent, &missing) == gait_v1_REASON_NONE;
    }
    /* 3.05 s of wall time since the first send time: at most 305 + 20 */
    assert_true(ok <= 330);
}

static void test_streaminfo(void **state)
{
    (void) state;
    gait_v1_StreamInfo si;
    char why[256];
    memset(&si, 0, sizeof si);
    strcpy(si.stream_id, "lab/s1");
    strcpy(si.source_system, "vicon");
    si.frame_rate_hz = 100;
    si.up_axis = gait_v1_AXIS_Z_POS;
    si.forward_axis = gait_v1_AXIS_X_POS;
    si.joint_mask = MASK;
    assert_int_equal(gd_streaminfo_check(&si, 250, why, sizeof why), gait_v1_REASON_NONE);
    gait_v1_StreamInfo b = si;
    b.frame_rate_hz = 500;
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_RATE);
    b = si;
    b.frame_rate_hz = NAN;
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_NONFINITE);
    /* the rates the kinematics refuse are the client's error, refused here
     * (BAD_STREAMINFO, not an internal failure at the stream's creation):
     * checked against the streams the core creates with gaitd's options */
    static const double rates[] = { 1, 10, 12, 12.5, 13, 30 };
    for (size_t i = 0; i < sizeof rates / sizeof rates[0]; i++) {
        b = si;
        b.frame_rate_hz = rates[i];
        gait_kin_options ko;
        gd_kin_options(&ko, 2, 1, 0);
        gait_kin_stream *ks = NULL;
        gait_error ke;
        gait_error_clear(&ke);
        int made = gait_kin_stream_create_shared(&ks, &ko, rates[i], 0, &ke) == 0;
        gait_kin_stream_free(ks);
        gait_v1_Reason r = gd_streaminfo_check(&b, 250, why, sizeof why);
        assert_int_equal(r, made ? gait_v1_REASON_NONE : gait_v1_REASON_BAD_STREAMINFO);
        assert_int_equal(made, rates[i] > 12);
        if (!made)
            assert_non_null(strstr(why, "the kinematics need more than 12 Hz"));
    }
    b = si;
    b.up_axis = gait_v1_AXIS_UNKNOWN;
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_BAD_STREAMINFO);
    b = si;
    b.forward_axis = gait_v1_AXIS_Z_NEG;
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_BAD_STREAMINFO);
    b = si;
    b.joint_mask = 1u << gait_v1_JOINT_PELVIS;
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_JOINT_COUNT);
    b = si;
    b.joint_mask |= 1u << 20;
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_JOINT_ID);
    b = si;
    strcpy(b.stream_id, "");
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_BAD_ID);
    b = si;
    memset(b.source_detail, 'x', sizeof b.source_detail);
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_BAD_STREAMINFO);
    b = si;
    gait_v1_SegmentParams seg = { gait_v1_SEGMENT_SHANK, 0.4, 1.5, 0.4, 0.02 };
    b.prosthetic_segments._buffer = &seg;
    b.prosthetic_segments._length = 1;
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_BAD_STREAMINFO);
    b.prosthetic_side = gait_v1_SIDE_LEFT;
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_NONE);
    seg.com_fraction = 2;
    assert_int_equal(gd_streaminfo_check(&b, 250, why, sizeof why), gait_v1_REASON_OUT_OF_RANGE);
}

static void test_stride(void **state)
{
    (void) state;
    gait_v1_StrideRecord s;
    gait_v1_AngleCurve c[4];
    char why[256];
    memset(&s, 0, sizeof s);
    memset(c, 0, sizeof c);
    s.side = gait_v1_SIDE_LEFT;
    s.start_ns = 0;
    s.end_ns = 1100000000;
    s.stride_time_s = 1.1;
    s.quality = 0.9f;
    s.opp_foot_off = NAN; /* unknown: allowed */
    gait_v1_AngleChannel ch[3] = { gait_v1_ANGLE_HIP, gait_v1_ANGLE_KNEE, gait_v1_ANGLE_ANKLE };
    for (int i = 0; i < 3; i++) {
        c[i].channel = ch[i];
        c[i].side = gait_v1_SIDE_LEFT;
        for (int p = 0; p < 101; p++)
            c[i].deg[p] = (float) (10.0 * sin(p * 0.06));
    }
    s.curves._buffer = c;
    s.curves._length = 3;
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_NONE);
    s.quality = 0.3f;
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_STRIDE_QUALITY);
    s.quality = 0.9f;
    c[1].deg[50] = NAN;
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_NONFINITE);
    c[1].deg[50] = 0;
    s.speed_mps = INFINITY;
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_NONFINITE);
    s.speed_mps = 1.2;
    s.curves._length = 2; /* no ankle */
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_STRIDE_SHAPE);
    s.curves._length = 4;
    c[3] = c[0]; /* hip twice */
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_STRIDE_SHAPE);
    s.curves._length = 3;
    s.stride_time_s = 3.0;
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_STRIDE_SHAPE);
    s.stride_time_s = 1.1;
    /* the heel strikes' interval must be the stride time */
    s.end_ns = 1150000000;
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_NONE);
    s.end_ns = 1300000000;
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_STRIDE_SHAPE);
    /* times whose signed difference overflows (found by fuzz_strides) */
    s.start_ns = INT64_MIN + 1;
    s.end_ns = INT64_MAX;
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_STRIDE_SHAPE);
    s.start_ns = -550000000;
    s.end_ns = 550000000;
    assert_int_equal(gd_stride_check(&s, 0.5, why, sizeof why), gait_v1_REASON_NONE);
}

/* A sender's clock may use the whole int64 range: the time from the
 * stream's first frame and a stride's times back on that clock neither
 * overflow nor lose the ns of ordinary clocks. */
static void test_clock_range(void **state)
{
    (void) state;
    fr x;
    gait_kin_frame kf;
    make(&x, 1, INT64_MAX);
    gd_frame_to_kin(&x.f, 1.0, INT64_MIN + 1, &kf);
    assert_true(fabs(kf.time_s - 18446744073.709551614) < 1e-3);
    make(&x, 2, 1765000000123456789LL);
    gd_frame_to_kin(&x.f, 1.0, 1765000000000000000LL, &kf);
    assert_true(fabs(kf.time_s - 0.123456789) < 1e-12);
    assert_true(kf.valid != 0);
    assert_true(fabs(kf.xyz[GAIT_JOINT_KNEE_L][1] - 0.2) < 1e-12);
    /* back: exact for ordinary clocks, saturated at the ends */
    assert_true(gait_wire_ns_after(1765000000000000000LL, 1.25) == 1765000001250000000LL);
    assert_true(gait_wire_ns_after(-5, 1e-9) == -4);
    assert_true(gait_wire_ns_after(INT64_MAX - 10, 1.0) == INT64_MAX);
    assert_true(gait_wire_ns_after(INT64_MIN + 10, -1.0) == INT64_MIN);
    assert_true(gait_wire_ns_after(0, 1e30) == INT64_MAX);
    assert_true(gait_wire_ns_after(0, NAN) == INT64_MIN);
}

static void test_counters(void **state)
{
    (void) state;
    static gd_counters c;
    gd_counters_init(&c);
    gd_counters_add(&c, gait_v1_REASON_RATE, 5);
    gd_counters_add(&c, gait_v1_REASON_RATE, 1);
    gd_counters_add(&c, gait_v1_REASON_NONE, 7);      /* not counted */
    gd_counters_add(&c, (gait_v1_Reason) 999, 7);     /* out of range: ignored */
    assert_int_equal(gd_counters_get(&c, gait_v1_REASON_RATE), 6);
    assert_int_equal(gd_counters_get(&c, gait_v1_REASON_NONE), 0);
    assert_int_equal(gd_counters_get(&c, gait_v1_REASON_SHUTDOWN), 0);
    assert_string_equal(gait_proto_reason_name(gait_v1_REASON_RATE), "rate");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_good_and_sequence),
        cmocka_unit_test(test_refused_not_gap),
        cmocka_unit_test(test_seq_resync),
        cmocka_unit_test(test_joint_map),
        cmocka_unit_test(test_bad_values),
        cmocka_unit_test(test_rate_flood),
        cmocka_unit_test(test_rate_backlog),
        cmocka_unit_test(test_streaminfo),
        cmocka_unit_test(test_stride),
        cmocka_unit_test(test_clock_range),
        cmocka_unit_test(test_counters),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
