#include "fit_synth.h"

#include <math.h>
#include <string.h>

/* keypoints every 10 % of the cycle, degrees */
static const double thigh_k[10] = { 25, 22, 14, 5, -4, -12, -10, 5, 20, 27 };
static const double knee_k[10] = { 3, 15, 12, 6, 4, 10, 35, 58, 40, 12 };
static const double ankle_k[10] = { 0, -6, 2, 7, 10, 5, -15, -8, 0, 0 };

/* periodic Catmull-Rom through 10 keypoints */
static double periodic(const double *k, double phi)
{
    phi -= floor(phi);
    double u = phi * 10.0;
    int i = (int)u;
    double t = u - i;
    double p0 = k[(i + 9) % 10], p1 = k[i % 10], p2 = k[(i + 1) % 10], p3 = k[(i + 2) % 10];
    return 0.5 * ((2 * p1) + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t * t +
                  (-p0 + 3 * p1 - 3 * p2 + p3) * t * t * t);
}

static void angles(double phi, double *trunk, double *thigh, double *shank, double *foot)
{
    *thigh = periodic(thigh_k, phi);
    *shank = *thigh - periodic(knee_k, phi);
    *foot = *shank + periodic(ankle_k, phi);
    *trunk = -3.0 + 1.5 * cos(4 * M_PI * phi);
}

void fit_synth_stride(gait_stride *s)
{
    memset(s, 0, sizeof *s);
    const double T = 1.1, v = 1.25, Lt = 0.42, Ls = 0.42, Lf = 0.25, Ltr = 0.5;
    const double heel_l[2] = { -0.05, -0.07 }; /* foot frame, from the ankle */
    s->side = GAIT_SIDE_RIGHT;
    s->start_time_s = 0;
    s->end_time_s = T;
    s->foot_off = 0.62;
    s->opp_foot_off = 0.12;
    s->opp_foot_strike = 0.5;
    for (size_t j = 0; j < GAIT_STRIDE_POINTS; j++) {
        double phi = (double)j / (GAIT_STRIDE_POINTS - 1);
        for (int side = 0; side < 2; side++) {
            /* right = the stride side (phase phi), left half a cycle later */
            double tr, th, sh, ft;
            angles(side == 0 ? phi : phi + 0.5, &tr, &th, &sh, &ft);
            int base = side == 0 ? GAIT_SEG_THIGH_R : GAIT_SEG_THIGH_L;
            s->segment_deg[base][j] = th;
            s->segment_deg[base + 1][j] = sh;
            s->segment_deg[base + 2][j] = ft;
            s->segment_deg[GAIT_KIN_SEG_TRUNK][j] = tr;
        }
    }
    s->n_raw = 111;
    s->raw_dt_s = 0.01;
    for (size_t i = 0; i < s->n_raw; i++) {
        double t = (double)i * s->raw_dt_s, phi = t / T;
        double hip[2] = { v * t, 0.92 + 0.02 * cos(4 * M_PI * phi) };
        for (int j = 0; j < GAIT_JOINT_COUNT; j++)
            s->raw_xy[i][j][0] = s->raw_xy[i][j][1] = NAN;
        for (int side = 0; side < 2; side++) {
            double tr, th, sh, ft;
            angles(side == 0 ? phi : phi + 0.5, &tr, &th, &sh, &ft);
            th *= M_PI / 180;
            sh *= M_PI / 180;
            ft *= M_PI / 180;
            gait_side sd = side == 0 ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
            double knee[2] = { hip[0] + Lt * sin(th), hip[1] - Lt * cos(th) };
            double ank[2] = { knee[0] + Ls * sin(sh), knee[1] - Ls * cos(sh) };
            double ux = cos(ft), uy = sin(ft);
            double heel[2] = { ank[0] + heel_l[0] * ux - heel_l[1] * uy, ank[1] + heel_l[0] * uy + heel_l[1] * ux };
            double toe[2] = { heel[0] + Lf * ux, heel[1] + Lf * uy };
            const double *p[5] = { hip, knee, ank, heel, toe };
            int jl[5] = { GAIT_JOINT_HIP_L, GAIT_JOINT_KNEE_L, GAIT_JOINT_ANKLE_L, GAIT_JOINT_HEEL_L, GAIT_JOINT_TOE_L };
            for (int q = 0; q < 5; q++) {
                int j = gait_joint_side(jl[q], sd);
                s->raw_xy[i][j][0] = p[q][0];
                s->raw_xy[i][j][1] = p[q][1];
            }
            if (side == 0) {
                s->raw_xy[i][GAIT_JOINT_PELVIS][0] = hip[0];
                s->raw_xy[i][GAIT_JOINT_PELVIS][1] = hip[1];
                s->raw_xy[i][GAIT_JOINT_NECK][0] = hip[0] - Ltr * sin(tr * M_PI / 180);
                s->raw_xy[i][GAIT_JOINT_NECK][1] = hip[1] + Ltr * cos(tr * M_PI / 180);
            }
        }
    }
    s->st.stride_time_s = T;
    s->st.stride_length_m = v * T;
    s->st.speed_m_s = v;
    s->st.cadence_steps_min = 120 / T;
}
