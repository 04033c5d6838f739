/* Fuzz target: the body-model fit (gait/fit.h) on a damaged stride, as
 * gaitd's refinement and `gait fit` hand it the strides of a live stream or
 * a file. The stride starts as the synthetic normal stride of the unit
 * tests (tests/unit/fit); each input byte pair then overwrites one field
 * (events, times, the belt's speed, the side, the flags, the raw sample
 * count and step), one curve point or one joint position, with raw bits
 * when the operation says so (NaN, infinities, denormals), or sets the body
 * (variant, mass, a prosthetic segment). Then gait_fit_update and, when the
 * first byte asks, gait_fit_solve (one iteration: a fit costs tens of
 * simulated steps; the MPC at 10 Hz when it asks, so that the fine control
 * rate takes over) and gait_fit_predict: every outcome must be a code or a
 * status, finite residuals or NaN, never a crash. When the first byte says
 * so (0x20), the damaged stride is also fitted as a walk with the clean
 * one (gait_fit_walk: the body shared); 0x40 holds the stance knee in the
 * reference (options.stance_knee_held). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../unit/fit/fit_synth.h"
#include "fuzz.h"
#include "gait/fit.h"
#include "gait/kin.h"

const char *const fuzz_corpus_dir = "-";
const char *const fuzz_corpus_suffix = "-";
const size_t fuzz_corpus_max = 0;
/* mode 0x86 (solve, two keyframes, the fine rate), the stride time kept (x 16/16), a
 * curve point moved, a joint unobserved, the treadmill flag */
const char fuzz_seed[] = "\x86\x00\x00\x10\x01\x02\x30\x03\x06\x05\x04\x07";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;
/* mode 0x96: solve at a 10 Hz MPC, which the synthetic stride diverges at,
 * so that the fine control rate's scan runs (50 Hz); with 0x20 (0xB6) the
 * walk of both strides too, the damaged one's step time moved */
unsigned char *fuzz_extra_seed(size_t *len)
{
    static const unsigned char seed[] = { 0xB6, 0x00, 0x00, 0x0E };
    unsigned char *b = malloc(sizeof seed);
    if (b)
        memcpy(b, seed, sizeof seed);
    *len = b ? sizeof seed : 0;
    return b;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static gait_stride s, pred;
    fit_synth_stride(&s);
    fuzz_in b = { data, size };
    unsigned mode = fuzz_u8(&b);
    gait_fit_body body;
    gait_fit_body_default(&body);
    for (int k = 0; k < 128 && b.n; k++) {
        unsigned op = fuzz_u8(&b), arg = fuzz_u8(&b);
        double *dfield[] = { &s.st.stride_time_s, &s.raw_dt_s, &s.foot_off, &s.opp_foot_off,
                             &s.opp_foot_strike, &s.st.belt_speed_m_s };
        switch (op & 0x07) {
        case 0: /* a double field, raw or scaled */
            *dfield[arg % 6] = (op & 0x10) ? fuzz_f64(&b) : *dfield[arg % 6] * ((int8_t) fuzz_u8(&b)) / 16.0;
            break;
        case 1: { /* one curve point */
            double *c = &s.segment_deg[arg % GAIT_SEG_COUNT][fuzz_u8(&b) % GAIT_STRIDE_POINTS];
            *c = (op & 0x10) ? fuzz_f64(&b) : *c + (int8_t) fuzz_u8(&b);
            break;
        }
        case 2: { /* one joint position */
            size_t hi = fuzz_u8(&b), lo = fuzz_u8(&b); /* in this order, whatever the compiler */
            size_t i = (hi << 8 | lo) % GAIT_STRIDE_MAX_RAW;
            double *x = &s.raw_xy[i][arg % GAIT_JOINT_COUNT][op >> 7];
            *x = (op & 0x10) ? fuzz_f64(&b) : *x + (int8_t) fuzz_u8(&b) / 64.0;
            break;
        }
        case 3: /* the raw sample count */
            s.n_raw = ((size_t) arg << 8 | (size_t) fuzz_u8(&b)) % (GAIT_STRIDE_MAX_RAW + 1);
            break;
        case 4: /* quality flags (treadmill, no heel, ...) */
            s.quality.flags ^= 1u << (arg % 16);
            break;
        case 5: /* the side, any value */
            s.side = (gait_side) (int8_t) arg;
            break;
        case 6: /* a joint unobserved over the whole stride */
            for (size_t i = 0; i < GAIT_STRIDE_MAX_RAW; i++)
                s.raw_xy[i][arg % GAIT_JOINT_COUNT][0] = s.raw_xy[i][arg % GAIT_JOINT_COUNT][1] = NAN;
            break;
        case 7: /* the body: variant, mass, a prosthetic segment */
            body.variant = (op & 0x10) ? 5 : (op & 0x20) ? 7 : (int) (arg % 11);
            body.mass_kg = (op & 0x40) ? fuzz_f64(&b) : 0.0;
            if (op & 0x80) {
                body.prosthetic_side = (int) (arg % 3);
                body.prosthetic_mask = fuzz_u8(&b) & 7u;
                gait_fit_prosthetic_segment *p = &body.prosthetic[arg % GAIT_FIT_N_LINKS];
                p->mass_kg = fuzz_f64(&b);
                p->com_fraction = (int8_t) fuzz_u8(&b) / 100.0;
                p->inertia_kgm2 = (int8_t) fuzz_u8(&b) / 1000.0;
            }
            break;
        }
    }
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.max_iter = 1;
    o.mid_keyframe = (int) (mode & 3);
    o.fine_control = (mode & 0x04) ? 5 : 1;
    o.limits = (mode & 0x08) != 0;
    if (mode & 0x10)
        o.control_hz = 10.0; /* too slow for the stride: the fine rate's path */
    o.stance_knee_held = (mode & 0x40) != 0;
    gait_fit *f = NULL;
    gait_error e;
    if (gait_fit_setup(&f, &o, &e))
        abort(); /* the defaults must set up */
    (void) gait_fit_set_body(f, &body, &e);
    int rc = gait_fit_update(f, &s, &e);
    if (rc == 0 && (mode & 0x80)) {
        gait_fit_result r;
        if (gait_fit_solve(f, &r, &e))
            abort(); /* loaded: the outcome is a status */
        if (r.status != GAIT_FIT_SIM_FAILED && !(r.rms_angle_deg >= 0) && r.n_rows)
            abort();
        (void) gait_fit_predict(f, r.theta, &pred, &e);
        float feat[GAIT_FIT_N_FEATURES];
        (void) gait_fit_features(&r, feat, GAIT_FIT_N_FEATURES);
    } else if (rc != 0 && (rc >= 0 || !e.msg[0])) {
        abort(); /* a failure is a negative code with a message */
    }
    if (mode & 0x20) {
        static gait_stride clean;
        fit_synth_stride(&clean);
        gait_fit_walk *w = NULL;
        if (gait_fit_walk_setup(&w, &o, &e))
            abort();
        (void) gait_fit_walk_set_body(w, &body, &e);
        if (gait_fit_walk_add(w, &clean, &e) == 0)
            (void) gait_fit_walk_add(w, &s, &e);
        static gait_fit_walk_result wr;
        rc = gait_fit_walk_solve(w, &wr, &e);
        if (gait_fit_walk_n(w) ? rc != 0 : rc != GAIT_ESTATE)
            abort(); /* strides added: the outcome is a status; none: the state */
        if (rc == 0) {
            if (wr.n_used > wr.n_strides || wr.n_strides != gait_fit_walk_n(w))
                abort();
            int simulated = wr.status != GAIT_FIT_SIM_FAILED && wr.status != GAIT_FIT_CANCELLED;
            if (simulated && wr.n_rows && !(wr.rms_angle_deg >= 0))
                abort();
            for (int i = 0; i < GAIT_FIT_N_SHARED; i++)
                if (wr.sigma[i] < 0)
                    abort();
        }
        gait_fit_walk_cleanup(w);
    }
    gait_fit_cleanup(f);
    return 0;
}
