/* Fuzz target: what a capture system can put on the wire for gaitd's
 * ingest. The input describes a StreamInfo and a walk of Frames; they go
 * through the daemon's own checks (daemon/validate.c) and, when accepted,
 * through the path of a worker: the streaming kinematics, then for every
 * stride the quality, the signature, and the stride's wire form back
 * through the request checks and the signature from the wire.
 *
 * Cyclone checks the CDR of a sample itself (bounds of sequences and
 * strings, enum ranges), so the samples are filled directly, with anything
 * a well-formed sample can hold: NaN, infinities, huge values, repeated or
 * unknown joints, sequence numbers and times in any order.
 *
 * So that the fuzzer reaches stride detection, the frames are a real
 * synthetic walk (clients/synthwalk.c, 100 Hz) that the input perturbs:
 * byte 0..15 set the stream (rate, axes, unit, joints, height, body mass
 * and a prosthetic segment), then each frame
 * takes one operation byte (most values: the frame as it is) and its
 * operands. When the input ends, the walk goes on unperturbed to its end,
 * so that the empty input is a clean 6 s walk. Each stride's signature is
 * also taken again with the stream's body dimensions of the moment (gaitd's
 * rescoring, gait_kin_stream_body_dims), and its kinetics (the stride's own
 * inverse dynamics, forces estimated: gaitd's StrideKinetics). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine.h"
#include "fuzz.h"
#include "kinetics.h"
#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/signature.h"
#include "gait_proto.h"
#include "synthwalk.h"
#include "validate.h"

const char *const fuzz_corpus_dir = "-";
const char *const fuzz_corpus_suffix = "-";
const size_t fuzz_corpus_max = 0;
/* a stream in millimetres with the Z axis up, then a few perturbed frames */
const char fuzz_seed[] = "\x03\x05\x01\x01\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00"
                         "\xf0\x02\xf1\x05\xf2\x07\x00\x00\xf3\x01\xf4\xf5\x03\xf6\x02\xf7";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;
unsigned char *fuzz_extra_seed(size_t *len)
{
    *len = 0;
    return NULL;
}

#define N_STRIDES 8
#define WALK_S 6.0
#define WALK_HZ 100.0

/* The canonical joints of the walk, once (the walker is deterministic). */
static gait_kin_joints *walk_joints(void)
{
    static gait_kin_joints *j;
    if (j)
        return j;
    gait_trial *t = NULL;
    gait_kin_options o;
    gait_kin_options_default(&o);
    gait_error e;
    if (gs_synth_walk_rate(0, 1, WALK_S, WALK_HZ, &t) == 0)
        gait_kin_joints_from_trial(t, &o, &j, &e);
    gait_trial_free(t);
    return j;
}

/* gaitd's rescoring: a stride's signature again with the stream's body
 * dimensions now (whatever frames the input made of them) */
static void check_rescore(const gait_kin_stream *ks, const gait_stride *st, size_t n)
{
    static gait_stride re;
    gait_body_dims dims;
    size_t run = 0;
    if (gait_kin_stream_body_dims(ks, &dims, &run, NULL) || run > gait_kin_stream_n_frames(ks))
        abort();
    for (size_t i = 0; i < n && dims.n_frames; i++) {
        double raw[GAIT_SIG_DIM];
        char msg[256];
        re = st[i];
        re.dims = dims;
        (void) gd_engine_signature(&re, 0.0, raw, msg, sizeof msg);
    }
}

static gd_body_hints hints; /* the stream's body, from its StreamInfo */
static gd_force_hist fhist; /* the frames' forces, as a worker keeps them */

static void check_strides(const gait_stride *st, size_t n, int64_t t0)
{
    static gait_dyn_stride_work *dw; /* one per process, as one per worker */
    if (!dw && gait_dyn_stride_work_setup(&dw, NULL))
        abort();
    for (size_t i = 0; i < n; i++) {
        double raw[GAIT_SIG_DIM];
        char msg[256];
        gait_v1_StrideKinetics kk;
        gait_error e2;
        static double grf[GAIT_STRIDE_MAX_RAW * 2 * 3];
        size_t ng = gd_force_hist_stride(&fhist, &st[i], grf);
        if (gd_kinetics_fill(dw, &hints, &st[i], ng ? grf : NULL, &kk, &e2) == 0 &&
            !(kk.measured >= 0.0f && kk.measured <= 1.0f))
            abort();
        if (gd_kinetics_fill(dw, &hints, &st[i], NULL, &kk, &e2) == 0)
            for (int q = 0; q < 2; q++)
                if (kk.j2_hip[q] < 0.0f || kk.j2_knee[q] < 0.0f || kk.j2_ankle[q] < 0.0f)
                    abort(); /* J2 is an integral of |M|: never negative */
        (void) gait_wire_stride_quality(&st[i]);
        (void) gd_engine_signature(&st[i], 0.0, raw, msg, sizeof msg);
        static gait_v1_AngleCurve curves[gait_v1_CURVES_MAX];
        gait_v1_StrideRecord w;
        memset(&w, 0, sizeof w);
        gait_wire_stride_to_record(&st[i], t0, &w, curves, gait_v1_CURVES_MAX);
        if (gd_stride_check(&w, 0.0, msg, sizeof msg) == gait_v1_REASON_NONE) {
            (void) gd_signature_from_wire(&w, 1.75, raw, msg, sizeof msg);
            static gait_stride back;
            (void) gait_wire_stride_from_record(&w, &back);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gait_kin_joints *wj = walk_joints();
    if (!wj)
        return 0;
    fuzz_in b = { data, size };

    /* the stream */
    static const double rates[8] = { 100, 30, 60, 120, 200, 250, 1, 2000 };
    gait_v1_StreamInfo si;
    memset(&si, 0, sizeof si);
    strcpy(si.stream_id, "fuzz");
    unsigned h0 = fuzz_u8(&b);
    si.frame_rate_hz = h0 < 8 ? rates[h0] : (h0 == 8 ? fuzz_f64(&b) : 100.0);
    unsigned up = fuzz_u8(&b), fwd = fuzz_u8(&b);
    si.up_axis = (gait_v1_Axis) (up % 7 ? up % 7 : gait_v1_AXIS_Y_POS);
    si.forward_axis = (gait_v1_Axis) (fwd % 7);
    si.length_unit = (gait_v1_LengthUnit) (fuzz_u8(&b) & 1);
    unsigned jm = fuzz_u8(&b);
    si.joint_mask = jm == 0xff ? (uint32_t) fuzz_u64(&b) : GD_ALL_JOINTS & ~((jm & 0x0f) << 12);
    si.height_m = (fuzz_u8(&b) & 1) ? fuzz_f64(&b) : 0.0;
    /* the walker's body (the kinetics): a mass, one prosthetic segment */
    unsigned bm = fuzz_u8(&b), pr = fuzz_u8(&b);
    si.body_mass_kg = bm ? 20.0 + bm : 0.0;
    static gait_v1_SegmentParams pseg;
    pseg.segment = (gait_v1_Segment) ((pr >> 2) & 3);
    pseg.mass_kg = fuzz_u8(&b) / 5.0;
    pseg.com_fraction = fuzz_u8(&b) / 255.0;
    pseg.inertia_kgm2 = fuzz_u8(&b) / 1000.0;
    pseg.length_m = fuzz_u8(&b) / 200.0;
    if (pr & 1) {
        si.prosthetic_side = (pr & 2) ? gait_v1_SIDE_RIGHT : gait_v1_SIDE_LEFT;
        si.prosthetic_segments._buffer = &pseg;
        si.prosthetic_segments._length = si.prosthetic_segments._maximum = 1;
    }
    char why[256];
    if (gd_streaminfo_check(&si, 2000.0, why, sizeof why) != gait_v1_REASON_NONE)
        return 0;
    gd_body_hints_from_info(&si, &hints);
    fhist.n = fhist.head = 0;
    if (gd_force_hist_reserve(&fhist, si.frame_rate_hz, 8.0))
        return 0;
    double scale = gd_unit_scale(si.length_unit);
    int up_axis = ((int) si.up_axis - 1) / 2, up_sign = (((int) si.up_axis - 1) % 2) ? -1 : 1;
    for (int k = 0; k < 4; k++)
        (void) fuzz_u8(&b);

    gait_kin_options o;
    gait_kin_options_default(&o);
    o.up_axis = up_axis;
    o.up_sign = up_sign;
    gait_kin_stream *ks = NULL;
    gait_error err;
    if (gait_kin_stream_create(&ks, &o, si.frame_rate_hz, 0, &err))
        return 0;
    gd_frame_check chk;
    gd_frame_check_init(&chk, si.joint_mask, scale, si.frame_rate_hz);

    static gait_v1_JointPosition jp[gait_v1_JOINT_COUNT + 4];
    static gait_v1_FootForce ff[gait_v1_FOOT_COUNT];
    static gait_v1_PlateForce pf[gait_v1_PLATES_MAX + 1];
    gait_v1_Frame f;
    memset(&f, 0, sizeof f);
    strcpy(f.stream_id, "fuzz");
    f.joints._buffer = jp;
    f.forces._buffer = ff;
    f.plates._buffer = pf;
    gait_dyn_live_plates lplates; /* the stream's, as streams.c keeps it */
    gait_dyn_live_plates_init(&lplates);
    double upv[3] = { 0.0, 0.0, 0.0 };
    upv[up_axis] = up_sign;
    static gait_stride st[N_STRIDES]; /* large: not on the stack */
    int64_t period = (int64_t) (1e9 / si.frame_rate_hz), t = 1000000000LL, arrival = 0, t0 = 0;
    uint64_t seq = 1;
    int have_t0 = 0;
    /* the walk's frames map to the stream's axes: the walker's up axis
     * (its own, from the trial) goes to the stream's */
    int wup = wj->up_axis >= 0 ? wj->up_axis : 1;
    for (size_t fr = 0; fr < wj->n_frames; fr++) {
        unsigned op = fuzz_u8(&b);
        const double *x = &wj->xyz[fr * GAIT_JOINT_COUNT * 3];
        f.seq = seq;
        f.capture_time_ns = t;
        f.joints._length = 0;
        f.valid_mask = 0;
        for (int w = 0; w < gait_v1_JOINT_COUNT; w++) {
            if (!(si.joint_mask & (1u << w)))
                continue;
            gait_v1_JointPosition *p = &jp[f.joints._length++];
            p->joint = (gait_v1_Joint) w;
            int k = gd_wire_joint_to_kin(w);
            double v[3] = { 0, 0, 0 };
            if (k >= 0 && wj->present[k])
                memcpy(v, &x[k * 3], sizeof v);
            /* walker axes -> stream axes: swap the up axes, flip for sign */
            double a[3] = { v[0], v[1], v[2] };
            a[up_axis] = v[wup] * up_sign;
            a[wup] = up_axis == wup ? a[wup] : v[up_axis];
            p->x = a[0] / scale;
            p->y = a[1] / scale;
            p->z = a[2] / scale;
            if (isfinite(v[0]))
                f.valid_mask |= 1u << w;
        }
        f.forces._length = 0;
        f.plates._length = 0;
        /* the perturbation of this frame */
        unsigned j = fuzz_u8(&b) % (f.joints._length ? f.joints._length : 1);
        switch (op) {
        case 0xf0: /* a coordinate as raw bits (NaN, inf, denormal, huge) */
            if (f.joints._length)
                (&jp[j].x)[fuzz_u8(&b) % 3] = fuzz_f64(&b);
            break;
        case 0xf1: /* the sender's sequence jumps: a gap, a repeat, a restart */
            seq += (uint64_t) (int64_t) (int8_t) fuzz_u8(&b);
            f.seq = seq;
            break;
        case 0xf2: /* time jitter or a step back */
            f.capture_time_ns = t + (int64_t) (int8_t) fuzz_u8(&b) * (period / 16 + 1);
            break;
        case 0xf3: /* a joint missing from the list, or marked invalid */
            if (f.joints._length) {
                if (fuzz_u8(&b) & 1)
                    jp[j] = jp[--f.joints._length];
                else
                    f.valid_mask &= ~(1u << jp[j].joint);
            }
            break;
        case 0xf4: /* a joint twice, or an unknown one */
            if (f.joints._length && f.joints._length < gait_v1_JOINT_COUNT) {
                jp[f.joints._length] = jp[j];
                if (fuzz_u8(&b) & 1)
                    jp[f.joints._length].joint = (gait_v1_Joint) fuzz_u8(&b);
                f.joints._length++;
            }
            break;
        case 0xf5: /* foot forces */
            f.forces._length = fuzz_u8(&b) % (gait_v1_FOOT_COUNT + 1);
            for (uint32_t k = 0; k < f.forces._length; k++) {
                ff[k].side = (gait_v1_Side) (fuzz_u8(&b) % 3);
                ff[k].force[0] = fuzz_f64(&b);
                ff[k].force[1] = fuzz_f64(&b);
                ff[k].force[2] = 700.0;
                ff[k].cop[0] = ff[k].cop[1] = ff[k].cop[2] = 0.0;
                ff[k].free_moment = 0.0;
            }
            break;
        case 0xfb: /* plates, unassigned: indices, loads and centres of
                    * pressure as raw bits, near a foot or not */
            f.plates._length = fuzz_u8(&b) % (gait_v1_PLATES_MAX + 2);
            for (uint32_t k = 0; k < f.plates._length; k++) {
                pf[k].plate = (unsigned short) (fuzz_u8(&b) % (gait_v1_PLATES_MAX + 1));
                for (int c = 0; c < 3; c++) {
                    pf[k].force[c] = (c == up_axis ? 700.0 * up_sign : 0.0) + fuzz_f64(&b);
                    pf[k].cop[c] = f.joints._length ? (&jp[j].x)[c] + fuzz_f64(&b) : fuzz_f64(&b);
                }
                pf[k].free_moment = fuzz_f64(&b);
            }
            break;
        case 0xf6: /* a dropout of several frames (the sender skips them) */
            fr += fuzz_u8(&b) % 32;
            break;
        case 0xf7: /* a spike on one joint */
            if (f.joints._length)
                (&jp[j].x)[fuzz_u8(&b) % 3] += ((int8_t) fuzz_u8(&b)) * 0.01 / scale;
            break;
        case 0xf8: /* a burst: arrival ahead of the pace */
            arrival -= period * (int64_t) fuzz_u8(&b);
            break;
        case 0xf9: /* valid_mask as raw bits */
            f.valid_mask = (uint32_t) fuzz_u64(&b);
            break;
        case 0xfa: /* the sender's clock jumps anywhere (the walk goes on from there) */
            t = (int64_t) fuzz_u64(&b);
            f.capture_time_ns = t;
            break;
        default:
            break;
        }
        arrival += period;
        uint64_t missing = 0;
        if (gd_frame_check_run(&chk, &f, arrival, &missing) == gait_v1_REASON_NONE) {
            if (!have_t0) {
                t0 = f.capture_time_ns;
                have_t0 = 1;
            }
            gait_kin_frame kf;
            gd_frame_to_kin(&f, scale, t0, &kf);
            double fin[GD_FRAME_FORCE_VALUES], fv[GD_FOOT_VALUES];
            static gait_dyn_live_backfill bf;
            unsigned wire;
            gd_frame_forces_from_wire(&f, scale, fin);
            gd_foot_values(fin, &kf, upv, &lplates, fv, &wire, &bf);
            for (int q = 0; q < GD_FOOT_VALUES; q++)
                if (isinf(fv[q]))
                    abort(); /* NaN: no force; never infinite */
            for (size_t q = 0; q < bf.n; q++)
                if (bf.e[q].age < 1 || bf.e[q].age > GAIT_DYN_LIVE_PENDING || bf.e[q].side < 0 ||
                    bf.e[q].side > 1)
                    abort();
            gd_force_hist_backfill(&fhist, &bf, upv);
            gd_force_hist_push(&fhist, kf.time_s, fv, wire);
            size_t n = 0;
            if (gait_kin_stream_push(ks, &kf, st, N_STRIDES, &n, &err) == 0) {
                check_strides(st, n, t0);
                check_rescore(ks, st, n);
            }
        }
        seq++;
        t = (int64_t) ((uint64_t) t + (uint64_t) period); /* wraps like a hostile clock */
    }
    size_t n = 0;
    do {
        n = 0;
        if (gait_kin_stream_flush(ks, st, N_STRIDES, &n, &err))
            break;
        check_strides(st, n, t0);
        check_rescore(ks, st, n);
    } while (n == N_STRIDES);
    gait_kin_stream_free(ks);
    return 0;
}
