#include "kin_synth.h"

#include <math.h>
#include <string.h>

#include "testutil.h"
#include "gait/trial.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

void kin_synth_default(kin_synth *s)
{
    memset(s, 0, sizeof *s);
    s->rate_hz = 100.0;
    s->n_frames = 600;
    s->stride_s = 1.1;
    s->stance = 0.6;
    s->speed = 1.1;
    s->phase_s = 0.23;
    s->R[0] = s->R[4] = s->R[8] = 1.0;
    s->seed = 12345;
}

void kin_synth_rotation(const double a[3], double th, double R[9])
{
    /* Rodrigues: R = I cos + (1 - cos) a a^T + sin [a]x */
    double c = cos(th), s = sin(th), C = 1.0 - c;
    R[0] = c + a[0] * a[0] * C;
    R[1] = a[0] * a[1] * C - a[2] * s;
    R[2] = a[0] * a[2] * C + a[1] * s;
    R[3] = a[1] * a[0] * C + a[2] * s;
    R[4] = c + a[1] * a[1] * C;
    R[5] = a[1] * a[2] * C - a[0] * s;
    R[6] = a[2] * a[0] * C - a[1] * s;
    R[7] = a[2] * a[1] * C + a[0] * s;
    R[8] = c + a[2] * a[2] * C;
}

/* Foot (heel) forward position and lift at time t for a foot whose strikes
 * are at phase + k T. Stance [HS, HS + stance T): planted; swing: forward
 * with x' = (L / Tsw)(1 - 0.15 cos(2 pi s)) > speed throughout. */
static void foot_at(const kin_synth *p, double t, double first_hs, double *x, double *lift)
{
    double T = p->stride_s, L = p->speed * T;
    double k = floor((t - first_hs) / T);
    double u = (t - first_hs) - k * T; /* time since the last strike, [0, T) */
    /* heel at the strike k: ahead of the pelvis by 0.3 L (see the header) */
    double xk = p->speed * (first_hs + k * T) + 0.5 * p->stance * L;
    double tst = p->stance * T, tsw = T - tst;
    if (u < tst) {
        *x = xk;
        *lift = 0.0;
        return;
    }
    /* swing from the previous plant position xk to xk + L */
    double s = (u - tst) / tsw;
    *x = xk + L * (s - 0.15 * sin(2.0 * M_PI * s) / (2.0 * M_PI));
    *lift = 0.06 * sin(M_PI * s);
}

static void put(const kin_synth *p, gait_kin_joints *j, size_t f, int joint, double x, double y,
                double z, unsigned long long *seed)
{
    double v[3] = {x, y, z};
    double *o = j->xyz + (f * GAIT_JOINT_COUNT + (size_t)joint) * 3;
    for (int r = 0; r < 3; r++) {
        o[r] = p->origin[r] + p->R[3 * r] * v[0] + p->R[3 * r + 1] * v[1] + p->R[3 * r + 2] * v[2];
        if (p->noise_m > 0) {
            /* Box-Muller normal */
            double u1 = gait_test_rand(seed, 1e-12, 1.0), u2 = gait_test_rand(seed, 0.0, 1.0);
            o[r] += p->noise_m * sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
        }
    }
}

void kin_synth_fill(const kin_synth *p, gait_kin_joints *j)
{
    const double l1 = 0.46, l2 = 0.45, hip_h = 0.88;
    unsigned long long seed = p->seed;
    for (int k = 0; k < GAIT_JOINT_COUNT; k++)
        j->present[k] = 1;
    j->markerset = GAIT_MARKERSET_CANONICAL;
    j->up_axis = -1;
    j->up_sign = 0;
    for (size_t f = 0; f < p->n_frames && f < j->n_frames; f++) {
        double t = (double)f / p->rate_hz;
        double px = p->speed * t;
        double py = hip_h + 0.02 * cos(4.0 * M_PI * (t - p->phase_s) / p->stride_s);
        put(p, j, f, GAIT_JOINT_PELVIS, px, py, 0.0, &seed);
        put(p, j, f, GAIT_JOINT_NECK, px + 0.03, py + 0.52, 0.0, &seed);
        for (int s = 0; s < 2; s++) {
            double z = s == 0 ? -0.09 : 0.09; /* z to the right */
            gait_side side = s == 0 ? GAIT_SIDE_LEFT : GAIT_SIDE_RIGHT;
            double hs0 = p->phase_s + (s == 0 ? 0.0 : 0.5 * p->stride_s);
            double hx, lift;
            foot_at(p, t, hs0 - 4.0 * p->stride_s, &hx, &lift);
            double hy = 0.03 + lift;
            double ax = hx + 0.05, ay = hy + 0.06;
            double tx = hx + 0.22, ty = 0.02 + lift;
            /* knee by the two-link triangle, in front of the hip-ankle line */
            double dx = ax - px, dy = ay - py, d = sqrt(dx * dx + dy * dy);
            if (d > l1 + l2 - 1e-3)
                d = l1 + l2 - 1e-3;
            double a = acos((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d));
            double base = atan2(dy, dx);
            double kx = px + l1 * cos(base + a), ky = py + l1 * sin(base + a);
            put(p, j, f, gait_joint_side(GAIT_JOINT_HIP_L, side), px, py, z, &seed);
            put(p, j, f, gait_joint_side(GAIT_JOINT_KNEE_L, side), kx, ky, z, &seed);
            put(p, j, f, gait_joint_side(GAIT_JOINT_ANKLE_L, side), ax, ay, z, &seed);
            put(p, j, f, gait_joint_side(GAIT_JOINT_HEEL_L, side), hx, hy, z, &seed);
            put(p, j, f, gait_joint_side(GAIT_JOINT_TOE_L, side), tx, ty, z, &seed);
            put(p, j, f, gait_joint_side(GAIT_JOINT_SHOULDER_L, side), px + 0.03, py + 0.45,
                1.8 * z, &seed);
        }
    }
}

size_t kin_synth_events(const kin_synth *p, gait_side side, gait_event_kind kind, double *t,
                        size_t cap)
{
    double dur = (double)p->n_frames / p->rate_hz;
    double hs0 = p->phase_s + (side == GAIT_SIDE_RIGHT ? 0.5 * p->stride_s : 0.0);
    double off = kind == GAIT_EVENT_TOE_OFF ? p->stance * p->stride_s : 0.0;
    size_t m = 0;
    for (int k = -5; k < 1000 && m < cap; k++) {
        double e = hs0 + off + k * p->stride_s;
        if (e >= 0.0 && e < dur)
            t[m++] = e;
    }
    return m;
}

const char *const kin_synth_osim_labels[KIN_SYNTH_OSIM_N] = {
    "R.ASIS",        "L.ASIS",        "V.Sacral", "L.Thigh.Upper", "L.Thigh.Front",
    "L.Thigh.Rear",  "L.Shank.Upper", "L.Shank.Front", "L.Shank.Rear", "R.Heel",
    "L.Heel",        "R.Toe.Tip",     "L.Toe.Tip", "R.Shank.Upper"};

gait_trial *kin_synth_osim_knee(const double knee[3], size_t nf)
{
    const size_t np = KIN_SYNTH_OSIM_N;
    static const double pel[3][3] = {{0.1, -0.12, 1.0}, {0.1, 0.12, 1.0}, {-0.08, 0.0, 1.02}};
    static const double thi[3][3] = {{0.02, 0.13, 0.80}, {0.08, 0.12, 0.65}, {-0.05, 0.12, 0.66}};
    /* the shank markers relative to the knee */
    static const double shk[3][3] = {{0.03, 0.14, -0.08}, {0.07, 0.11, -0.22}, {-0.04, 0.12, -0.20}};
    gait_trial *t = NULL;
    if (gait_trial_create(&t, nf, np, 100.0, NULL) != GAIT_OK)
        return NULL;
    for (size_t i = 0; i < np; i++)
        gait_trial_set_label(t, i, kin_synth_osim_labels[i], NULL);
    double *x = gait_trial_xyz(t);
    for (size_t f = 0; f < nf; f++) {
        double a = 0.6 * sin(2.0 * M_PI * (double)f / 30.0);
        double b = 0.3 * cos(2.0 * M_PI * (double)f / 20.0);
        for (size_t m = 0; m < np; m++) {
            const double *p = m < 3 ? pel[m] : m < 6 ? thi[m - 3] : pel[m % 3];
            memcpy(x + (f * np + m) * 3, p, 3 * sizeof *p);
        }
        for (int m = 0; m < 3; m++) {
            /* knee + Ry(a) Rx(b) q */
            const double *q = shk[m];
            double y1 = cos(b) * q[1] - sin(b) * q[2], z1 = sin(b) * q[1] + cos(b) * q[2];
            double x2 = cos(a) * q[0] + sin(a) * z1, z2 = -sin(a) * q[0] + cos(a) * z1;
            double *o = x + (f * np + 6 + (size_t)m) * 3;
            o[0] = knee[0] + x2;
            o[1] = knee[1] + y1;
            o[2] = knee[2] + z2;
        }
    }
    return t;
}
