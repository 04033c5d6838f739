/* Frame round trip through Cyclone DDS on loopback (its own domain id):
 * every field arrives unchanged; samples beyond the IDL bounds are refused
 * by the writer with an error, never truncated; the bound checker walks
 * nested types of every topic. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "gait_proto.h"

#define DOMAIN_ID 41u

/* The same test may run at once from another build folder on the same
 * host and domain: samples carry ids with our pid, others are ignored. */
static char my_tag[24], my_stream[64], my_late[64];

typedef struct fixture {
    dds_entity_t pp, topic, reader, writer, ws, rc;
} fixture;

static int setup(void **state)
{
    snprintf(my_tag, sizeof my_tag, "p%ld", (long) getpid());
    snprintf(my_stream, sizeof my_stream, "lab1/vicon:walkway-%s", my_tag);
    snprintf(my_late, sizeof my_late, "late-%s", my_tag);
    fixture *f = calloc(1, sizeof *f);
    if (!f)
        return -1;
    f->pp = dds_create_participant(DOMAIN_ID, NULL, NULL);
    if (f->pp < 0) {
        fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(f->pp));
        free(f);
        return -1;
    }
    f->topic = dds_create_topic(f->pp, gait_proto_topic_desc(GAIT_TOPIC_FRAME),
                                gait_proto_topic_name(GAIT_TOPIC_FRAME), NULL, NULL);
    dds_qos_t *rq = gait_proto_qos(GAIT_TOPIC_FRAME, GAIT_ROLE_READER);
    dds_qos_t *wq = gait_proto_qos(GAIT_TOPIC_FRAME, GAIT_ROLE_WRITER);
    f->reader = dds_create_reader(f->pp, f->topic, rq, NULL);
    f->writer = dds_create_writer(f->pp, f->topic, wq, NULL);
    dds_delete_qos(rq);
    dds_delete_qos(wq);
    f->ws = dds_create_waitset(f->pp);
    f->rc = dds_create_readcondition(f->reader, DDS_ANY_STATE);
    dds_waitset_attach(f->ws, f->rc, 0);
    if (f->topic < 0 || f->reader < 0 || f->writer < 0 || f->ws < 0 || f->rc < 0) {
        dds_delete(f->pp);
        free(f);
        return -1;
    }
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    dds_delete(f->pp);
    free(f);
    return 0;
}

static void fill_frame(gait_v1_Frame *fr, gait_v1_JointPosition *joints, gait_v1_FootForce *forces)
{
    memset(fr, 0, sizeof *fr);
    assert_int_equal(gait_proto_set_string(fr->stream_id, sizeof fr->stream_id, my_stream), 0);
    fr->seq = UINT64_C(0xfedcba9876543210);
    fr->capture_time_ns = INT64_C(1765640000123456789);
    for (unsigned j = 0; j < gait_v1_JOINT_COUNT; j++) {
        joints[j].joint = (gait_v1_Joint) (gait_v1_JOINT_COUNT - 1 - j);
        joints[j].x = 1.0 / 3.0 + j;
        joints[j].y = -0.0 - 1e-300 * j;           /* -0.0 and subnormal-ish values */
        joints[j].z = 1e6 * j + 0.000123456789012345;
    }
    fr->joints._buffer = joints;
    fr->joints._length = gait_v1_JOINT_COUNT;
    fr->joints._maximum = gait_v1_JOINT_COUNT;
    fr->joints._release = false;
    fr->valid_mask = 0xbeefu;
    for (unsigned k = 0; k < 2; k++) {
        forces[k].side = k ? gait_v1_SIDE_RIGHT : gait_v1_SIDE_LEFT;
        for (unsigned a = 0; a < 3; a++) {
            forces[k].force[a] = 700.25 * (k + 1) - 100.5 * a;
            forces[k].cop[a] = 0.125 * a - 0.5 * k;
        }
        forces[k].free_moment = -3.75 + k;
    }
    fr->forces._buffer = forces;
    fr->forces._length = 2;
    fr->forces._maximum = 2;
    fr->forces._release = false;
}

/* Take one sample within timeout; returns 1 and copies it, 0 on timeout. */
static int take_one(fixture *f, gait_v1_Frame *out,
                    gait_v1_JointPosition *joints, gait_v1_FootForce *forces,
                    dds_duration_t timeout)
{
    dds_time_t deadline = dds_time() + timeout;
    for (;;) {
        void *buf[1] = { NULL };
        dds_sample_info_t si;
        int n = dds_take(f->reader, buf, &si, 1, 1);
        assert_true(n >= 0);
        if (n == 1) {
            int valid = si.valid_data;
            const char *id = ((const gait_v1_Frame *) buf[0])->stream_id;
            if (valid && !(memchr(id, 0, gait_v1_ID_LEN + 1) && strstr(id, my_tag)))
                valid = 0; /* another process's sample */
            if (valid) {
                const gait_v1_Frame *s = buf[0];
                *out = *s;
                /* the plates (Frame.plates, appended) into the caller's */
                static gait_v1_PlateForce plates[gait_v1_PLATES_MAX];
                assert_true(s->plates._length <= gait_v1_PLATES_MAX);
                if (s->plates._length)
                    memcpy(plates, s->plates._buffer, s->plates._length * sizeof *plates);
                out->plates._buffer = plates;
                assert_true(s->joints._length <= gait_v1_JOINT_COUNT);
                assert_true(s->forces._length <= gait_v1_FOOT_COUNT);
                if (s->joints._length)
                    memcpy(joints, s->joints._buffer, s->joints._length * sizeof *joints);
                if (s->forces._length)
                    memcpy(forces, s->forces._buffer, s->forces._length * sizeof *forces);
                out->joints._buffer = joints;
                out->forces._buffer = forces;
            }
            dds_return_loan(f->reader, buf, n);
            if (valid)
                return 1;
            continue;
        }
        dds_time_t now = dds_time();
        if (now >= deadline)
            return 0;
        dds_waitset_wait(f->ws, NULL, 0, deadline - now);
    }
}

static void test_roundtrip_every_field(void **state)
{
    fixture *f = *state;
    gait_v1_JointPosition joints[gait_v1_JOINT_COUNT];
    gait_v1_FootForce forces[2];
    gait_v1_Frame fr;
    fill_frame(&fr, joints, forces);
    fr.joints._buffer[3].x = INFINITY; /* the wire carries it; gaitd rejects it */
    fr.joints._buffer[4].y = NAN;
    gait_v1_PlateForce pl[3];
    for (unsigned k = 0; k < 3; k++) {
        pl[k].plate = (unsigned short) (7 - 2 * k);
        for (unsigned a = 0; a < 3; a++) {
            pl[k].force[a] = 812.5 * (k + 1) - 10.25 * a;
            pl[k].cop[a] = -0.375 * a + k;
        }
        pl[k].free_moment = 1.5 - k;
    }
    fr.plates._buffer = pl;
    fr.plates._length = fr.plates._maximum = 3;
    assert_int_equal(gait_proto_write(f->writer, &gait_v1_Frame_desc, &fr), DDS_RETCODE_OK);

    gait_v1_Frame got;
    gait_v1_JointPosition gj[gait_v1_JOINT_COUNT];
    gait_v1_FootForce gf[2];
    assert_int_equal(take_one(f, &got, gj, gf, DDS_SECS(5)), 1);
    assert_string_equal(got.stream_id, fr.stream_id);
    assert_true(got.seq == fr.seq);
    assert_true(got.capture_time_ns == fr.capture_time_ns);
    assert_int_equal(got.valid_mask, fr.valid_mask);
    assert_int_equal(got.joints._length, gait_v1_JOINT_COUNT);
    for (unsigned j = 0; j < gait_v1_JOINT_COUNT; j++) {
        assert_int_equal(gj[j].joint, joints[j].joint);
        /* bit-exact, including -0.0, infinity and NaN */
        assert_memory_equal(&gj[j].x, &joints[j].x, sizeof(double));
        assert_memory_equal(&gj[j].y, &joints[j].y, sizeof(double));
        assert_memory_equal(&gj[j].z, &joints[j].z, sizeof(double));
    }
    assert_int_equal(got.forces._length, 2);
    for (unsigned k = 0; k < 2; k++) {
        assert_int_equal(gf[k].side, forces[k].side);
        assert_memory_equal(gf[k].force, forces[k].force, sizeof forces[k].force);
        assert_memory_equal(gf[k].cop, forces[k].cop, sizeof forces[k].cop);
        assert_memory_equal(&gf[k].free_moment, &forces[k].free_moment, sizeof(double));
    }
    assert_int_equal(got.plates._length, 3);
    for (unsigned k = 0; k < 3; k++) {
        assert_int_equal(got.plates._buffer[k].plate, pl[k].plate);
        assert_memory_equal(got.plates._buffer[k].force, pl[k].force, sizeof pl[k].force);
        assert_memory_equal(got.plates._buffer[k].cop, pl[k].cop, sizeof pl[k].cop);
        assert_memory_equal(&got.plates._buffer[k].free_moment, &pl[k].free_moment, sizeof(double));
    }
    fr.plates._length = 0;

    /* Empty sequences round-trip as empty. */
    fr.joints._length = 0;
    fr.forces._length = 0;
    fr.seq++;
    assert_int_equal(gait_proto_write(f->writer, &gait_v1_Frame_desc, &fr), DDS_RETCODE_OK);
    assert_int_equal(take_one(f, &got, gj, gf, DDS_SECS(5)), 1);
    assert_true(got.seq == fr.seq);
    assert_int_equal(got.joints._length, 0);
    assert_int_equal(got.forces._length, 0);
}

static void test_oversize_refused(void **state)
{
    fixture *f = *state;
    gait_v1_JointPosition joints[gait_v1_JOINT_COUNT + 1];
    gait_v1_FootForce forces[3];
    gait_v1_Frame fr;
    char why[256];
    fill_frame(&fr, joints, forces);

    /* A sequence longer than its bound: dds_write itself refuses it. */
    memcpy(&joints[gait_v1_JOINT_COUNT], &joints[0], sizeof joints[0]);
    fr.joints._length = gait_v1_JOINT_COUNT + 1;
    fr.joints._maximum = gait_v1_JOINT_COUNT + 1;
    assert_true(dds_write(f->writer, &fr) < 0);
    assert_int_equal(gait_proto_write(f->writer, &gait_v1_Frame_desc, &fr), DDS_RETCODE_BAD_PARAMETER);
    assert_int_equal(gait_proto_check(&gait_v1_Frame_desc, &fr, why, sizeof why), DDS_RETCODE_BAD_PARAMETER);
    assert_non_null(strstr(why, "beyond its bound"));
    fr.joints._length = gait_v1_JOINT_COUNT;

    memcpy(&forces[2], &forces[0], sizeof forces[0]);
    fr.forces._length = 3;
    fr.forces._maximum = 3;
    assert_true(dds_write(f->writer, &fr) < 0);
    assert_int_equal(gait_proto_write(f->writer, &gait_v1_Frame_desc, &fr), DDS_RETCODE_BAD_PARAMETER);
    fr.forces._length = 2;

    /* A string longer than its bound: in C it is a char[64] without a
     * terminator. Plain dds_write would send 63 characters (a truncation);
     * gait_proto_write refuses it. */
    memset(fr.stream_id, 'x', sizeof fr.stream_id);
    memcpy(fr.stream_id, my_tag, strlen(my_tag)); /* a truncated copy would be ours */
    assert_int_equal(gait_proto_write(f->writer, &gait_v1_Frame_desc, &fr), DDS_RETCODE_BAD_PARAMETER);
    assert_int_equal(gait_proto_check(&gait_v1_Frame_desc, &fr, why, sizeof why), DDS_RETCODE_BAD_PARAMETER);
    assert_non_null(strstr(why, "longer than its bound"));
    char big[100];
    memset(big, 'y', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    assert_int_equal(gait_proto_set_string(fr.stream_id, sizeof fr.stream_id, big), DDS_RETCODE_BAD_PARAMETER);
    big[gait_v1_ID_LEN] = '\0'; /* exactly at the bound: accepted */
    memcpy(big + gait_v1_ID_LEN - strlen(my_tag), my_tag, strlen(my_tag));
    assert_int_equal(gait_proto_set_string(fr.stream_id, sizeof fr.stream_id, big), DDS_RETCODE_OK);
    assert_int_equal(gait_proto_check(&gait_v1_Frame_desc, &fr, NULL, 0), DDS_RETCODE_OK);

    /* An enumerator out of range inside a sequence element. */
    joints[5].joint = (gait_v1_Joint) 99;
    assert_int_equal(gait_proto_write(f->writer, &gait_v1_Frame_desc, &fr), DDS_RETCODE_BAD_PARAMETER);
    joints[5].joint = gait_v1_JOINT_HEAD;

    /* Sequence length without a buffer. */
    gait_v1_JointPosition *saved = fr.joints._buffer;
    fr.joints._buffer = NULL;
    assert_int_equal(gait_proto_write(f->writer, &gait_v1_Frame_desc, &fr), DDS_RETCODE_BAD_PARAMETER);
    fr.joints._buffer = saved;

    /* Nothing refused reached the reader: the next sample is the sentinel. */
    fr.seq = 424242;
    assert_int_equal(gait_proto_write(f->writer, &gait_v1_Frame_desc, &fr), DDS_RETCODE_OK);
    gait_v1_Frame got;
    gait_v1_JointPosition gj[gait_v1_JOINT_COUNT];
    gait_v1_FootForce gf[2];
    assert_int_equal(take_one(f, &got, gj, gf, DDS_SECS(5)), 1);
    assert_true(got.seq == 424242);
    assert_string_equal(got.stream_id, big);
    assert_int_equal(take_one(f, &got, gj, gf, DDS_MSECS(200)), 0);
}

/* The checker on nested types: a bounded string inside a struct inside a
 * sequence (DaemonStatus.stream_status[i].stream_id), a sequence inside a
 * struct inside a sequence (StrideRecord.curves), a nested struct member
 * (IdentifyResult.fit.model), and a zeroed sample of every topic. */
static void test_check_nested(void **state)
{
    (void) state;
    char why[256];
    for (int t = 0; t < GAIT_TOPIC_COUNT; t++) {
        const dds_topic_descriptor_t *d = gait_proto_topic_desc((gait_proto_topic) t);
        assert_non_null(d);
        assert_non_null(gait_proto_topic_name((gait_proto_topic) t));
        void *zero = calloc(1, d->m_size);
        assert_non_null(zero);
        assert_int_equal(gait_proto_check(d, zero, why, sizeof why), DDS_RETCODE_OK);
        free(zero);
        dds_qos_t *q = gait_proto_qos((gait_proto_topic) t, GAIT_ROLE_READER);
        assert_non_null(q);
        dds_delete_qos(q);
    }
    assert_null(gait_proto_topic_desc(GAIT_TOPIC_COUNT));

    gait_v1_DaemonStatus st;
    memset(&st, 0, sizeof st);
    gait_v1_StreamStatus ss[2];
    memset(ss, 0, sizeof ss);
    st.stream_status._buffer = ss;
    st.stream_status._length = 2;
    assert_int_equal(gait_proto_check(&gait_v1_DaemonStatus_desc, &st, why, sizeof why), DDS_RETCODE_OK);
    memset(ss[1].stream_id, 'z', sizeof ss[1].stream_id);
    assert_int_equal(gait_proto_check(&gait_v1_DaemonStatus_desc, &st, why, sizeof why), DDS_RETCODE_BAD_PARAMETER);
    assert_non_null(strstr(why, "longer than its bound"));

    gait_v1_IdentifyRequest rq;
    memset(&rq, 0, sizeof rq);
    gait_v1_StrideRecord sr;
    memset(&sr, 0, sizeof sr);
    gait_v1_AngleCurve curves[gait_v1_CURVES_MAX + 1];
    memset(curves, 0, sizeof curves);
    rq.strides._buffer = &sr;
    rq.strides._length = 1;
    sr.curves._buffer = curves;
    sr.curves._length = gait_v1_CURVES_MAX;
    assert_int_equal(gait_proto_check(&gait_v1_IdentifyRequest_desc, &rq, why, sizeof why), DDS_RETCODE_OK);
    sr.curves._length = gait_v1_CURVES_MAX + 1;
    assert_int_equal(gait_proto_check(&gait_v1_IdentifyRequest_desc, &rq, why, sizeof why), DDS_RETCODE_BAD_PARAMETER);
    sr.curves._length = 1;
    curves[0].channel = (gait_v1_AngleChannel) 8;
    assert_int_equal(gait_proto_check(&gait_v1_IdentifyRequest_desc, &rq, why, sizeof why), DDS_RETCODE_BAD_PARAMETER);

    gait_v1_IdentifyResult res;
    memset(&res, 0, sizeof res);
    assert_int_equal(gait_proto_check(&gait_v1_IdentifyResult_desc, &res, why, sizeof why), DDS_RETCODE_OK);
    res.fit.model = (gait_v1_BodyModel) 3;
    assert_int_equal(gait_proto_check(&gait_v1_IdentifyResult_desc, &res, why, sizeof why), DDS_RETCODE_BAD_PARAMETER);
}

static void test_id_rule(void **state)
{
    (void) state;
    char id[gait_v1_ID_LEN + 1];
    assert_true(gait_proto_id_valid("lab1/vicon:walkway-2_a.b@x"));
    assert_false(gait_proto_id_valid(""));
    assert_false(gait_proto_id_valid("has space"));
    assert_false(gait_proto_id_valid("semi;colon"));
    assert_false(gait_proto_id_valid("quote'"));
    memset(id, 'a', sizeof id);
    assert_false(gait_proto_id_valid(id)); /* no terminator within the bound */
    id[gait_v1_ID_LEN] = '\0';
    assert_true(gait_proto_id_valid(id));
    assert_string_equal(gait_proto_reason_name(gait_v1_REASON_SHUTDOWN), "shutdown");
    assert_string_equal(gait_proto_status_name(gait_v1_STATUS_INTERNAL), "internal");
    assert_string_equal(gait_proto_joint_name(gait_v1_JOINT_TOE_R), "toe_r");
}

/* StreamInfo is transient-local: a reader created after the write gets it. */
static void test_streaminfo_late_joiner(void **state)
{
    fixture *f = *state;
    dds_entity_t tp = dds_create_topic(f->pp, &gait_v1_StreamInfo_desc,
                                       gait_proto_topic_name(GAIT_TOPIC_STREAM_INFO), NULL, NULL);
    assert_true(tp > 0);
    dds_qos_t *wq = gait_proto_qos(GAIT_TOPIC_STREAM_INFO, GAIT_ROLE_WRITER);
    dds_entity_t w = dds_create_writer(f->pp, tp, wq, NULL);
    dds_delete_qos(wq);
    assert_true(w > 0);
    gait_v1_StreamInfo si;
    memset(&si, 0, sizeof si);
    gait_proto_set_string(si.stream_id, sizeof si.stream_id, my_late);
    gait_proto_set_string(si.source_system, sizeof si.source_system, "vicon");
    si.frame_rate_hz = 100.0;
    si.up_axis = gait_v1_AXIS_Z_POS;
    si.forward_axis = gait_v1_AXIS_X_POS;
    si.length_unit = gait_v1_UNIT_MILLIMETRE;
    si.joint_mask = 0xffffu;
    si.height_m = 1.78;
    si.model = gait_v1_MODEL_9_LINK;
    gait_v1_SegmentParams seg = { gait_v1_SEGMENT_SHANK, 0.43, 1.2, 0.4, 0.02 };
    si.prosthetic_side = gait_v1_SIDE_LEFT;
    si.prosthetic_segments._buffer = &seg;
    si.prosthetic_segments._length = 1;
    assert_int_equal(gait_proto_write(w, &gait_v1_StreamInfo_desc, &si), DDS_RETCODE_OK);

    dds_qos_t *rq = gait_proto_qos(GAIT_TOPIC_STREAM_INFO, GAIT_ROLE_READER);
    dds_entity_t r = dds_create_reader(f->pp, tp, rq, NULL);
    dds_delete_qos(rq);
    assert_true(r > 0);
    int got = 0;
    for (int i = 0; i < 500 && !got; i++) {
        void *buf[1] = { NULL };
        dds_sample_info_t info;
        int n = dds_take(r, buf, &info, 1, 1);
        if (n == 1 && info.valid_data && !strcmp(((const gait_v1_StreamInfo *) buf[0])->stream_id, my_late)) {
            const gait_v1_StreamInfo *s = buf[0];
            assert_string_equal(s->stream_id, my_late);
            assert_string_equal(s->source_system, "vicon");
            assert_true(s->frame_rate_hz == 100.0);
            assert_int_equal(s->up_axis, gait_v1_AXIS_Z_POS);
            assert_int_equal(s->length_unit, gait_v1_UNIT_MILLIMETRE);
            assert_int_equal(s->model, gait_v1_MODEL_9_LINK);
            assert_int_equal(s->prosthetic_segments._length, 1);
            assert_true(s->prosthetic_segments._buffer[0].length_m == 0.43);
            got = 1;
        }
        if (n > 0)
            dds_return_loan(r, buf, n);
        if (!got)
            dds_sleepfor(DDS_MSECS(10));
    }
    assert_int_equal(got, 1);
    dds_delete(r);
    dds_delete(w);
    dds_delete(tp);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip_every_field),
        cmocka_unit_test(test_oversize_refused),
        cmocka_unit_test(test_check_nested),
        cmocka_unit_test(test_id_rule),
        cmocka_unit_test(test_streaminfo_late_joiner),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
