/* Lines per second through `gait bridge`'s text parser (clients/bridgein.c)
 * for a stream of 14 joints (time + 42 values, millimetres with three
 * decimals, as a capture script prints them), CPU time of the process;
 * prints JSON lines. What a 1 kHz stream costs the bridge before DDS.
 * Then a marker stream: 21 Plug-in Gait markers (wands, trunk) per line,
 * parsed and turned into joint centres (Harrington hip, chord knee and
 * ankle: gait_kin_markers_solve) frame by frame, beside the batch
 * reference (gait_kin_joints_from_trial over the same frames) as peer.
 * Then QTM's real-time data packets of 77 labelled markers (clients/qtmrt.c,
 * what `gait bridge --qtm` reads), beside the same frames as text lines
 * through the parser above (a script around QTM's SDK printing them) as
 * peer. Then QTM's force plates: packets of two plates of 16 samples each
 * (800 Hz plates under a 50 Hz capture), parsed (qrt_parse_force) and
 * windowed into the frame's plates in the lab (qpl_frame: the ring, the
 * plate's frame, the mean over the frame's interval), beside the bare
 * mean of the same samples already in the lab (gait_dyn_plate_mean) as
 * peer. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/trial.h"

#include "bridgein.h"
#include "qtmforce.h"
#include "qtmrt.h"
#include "testutil.h"

/* the marker stream: frames per second parsed and solved, beside batch */
static int markers(void)
{
    static const char *const lab[] = { "LASI", "RASI", "LPSI", "RPSI", "LTHI", "LKNE", "LTIB",
                                       "LANK", "LHEE", "LTOE", "RTHI", "RKNE", "RTIB", "RANK",
                                       "RHEE", "RTOE", "C7",   "LSHO", "RSHO", "LFIN", "RFIN" };
    static const double base[21][3] = {
        { 100, 125, 1000 }, { 100, -125, 1000 }, { -60, 50, 1020 }, { -60, -50, 1020 },
        { 80, 160, 750 },   { 50, 150, 520 },    { 60, 120, 300 },  { 20, 110, 90 },
        { -30, 100, 50 },   { 170, 100, 40 },    { 80, -160, 750 }, { 50, -150, 520 },
        { 60, -120, 300 },  { 20, -110, 90 },    { -30, -100, 50 }, { 170, -100, 40 },
        { -50, 0, 1450 },   { 0, 180, 1400 },    { 0, -180, 1400 }, { 200, 300, 900 },
        { 200, -300, 900 } };
    enum { M = 21, N = 2048 };
    char head[1024] = "time";
    for (int m = 0; m < M; m++)
        for (int a = 0; a < 3; a++)
            snprintf(head + strlen(head), sizeof head - strlen(head), ",%s.%c", lab[m], "xyz"[a]);
    static gb_format f;
    char msg[256];
    if (gb_header(&f, head, strlen(head), msg, sizeof msg) != 0 || !f.markers) {
        fprintf(stderr, "bench_bridge: markers: %s\n", msg);
        return 1;
    }
    f.scale = 1e-3;
    static char lines[N][1024];
    static size_t lens[N];
    gait_trial *t = NULL;
    if (gait_trial_create(&t, N, M, 100.0, NULL) != 0)
        return 1;
    for (int m = 0; m < M; m++)
        gait_trial_set_label(t, (size_t)m, lab[m], NULL);
    double *x = gait_trial_xyz(t);
    for (int i = 0; i < N; i++) {
        int n = snprintf(lines[i], sizeof lines[i], "%.4f", i / 100.0);
        for (int m = 0; m < M; m++)
            for (int a = 0; a < 3; a++) {
                double v = base[m][a] + (a == 0 ? 12.0 * i : 0.0) +
                           20.0 * sin(2.0 * 3.141592653589793 * i / 110.0 + 0.3 * m + a);
                n += snprintf(lines[i] + n, sizeof lines[i] - (size_t)n, ",%.3f", v);
                x[((size_t)i * M + (size_t)m) * 3 + (size_t)a] = 1e-3 * round(v * 1e3) / 1e3;
            }
        lines[i][n++] = '\n';
        lines[i][n] = 0;
        lens[i] = (size_t)n;
    }
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.knee_width_m[0] = o.knee_width_m[1] = 0.105;
    o.ankle_width_m[0] = o.ankle_width_m[1] = 0.07;
    const char *labp[M];
    for (int m = 0; m < M; m++)
        labp[m] = lab[m];
    gait_kin_markers *k = NULL;
    gait_error e;
    if (gait_kin_markers_setup(&k, labp, M, 100.0, &o, &e) != 0) {
        fprintf(stderr, "bench_bridge: markers: %s\n", e.msg);
        return 1;
    }
    static gb_row r;
    static double parsed[N][M * 3];
    gait_kin_frame kf;
    double best = INFINITY, best_solve = INFINITY, best_batch = INFINITY, valid = 0;
    for (int rep = 0; rep < 7; rep++) {
        /* the bridge's loop: a line parsed, its joint centres */
        double t0 = gait_test_cpu_s();
        for (int i = 0; i < N; i++) {
            if (gb_row_parse(&f, lines[i], lens[i], &r, msg, sizeof msg) != 0) {
                fprintf(stderr, "bench_bridge: markers: line %d: %s\n", i, msg);
                return 1;
            }
            gait_kin_markers_solve(k, &r.xyz[0][0], r.t, &kf);
            valid += __builtin_popcount(kf.valid);
            if (rep == 0)
                memcpy(parsed[i], r.xyz, sizeof parsed[i]);
        }
        double dt = gait_test_cpu_s() - t0;
        best = dt < best ? dt : best;
        /* the joint centres alone, and the batch's over the same frames */
        double t1 = gait_test_cpu_s();
        for (int i = 0; i < N; i++)
            gait_kin_markers_solve(k, parsed[i], i / 100.0, &kf);
        t1 = gait_test_cpu_s() - t1;
        best_solve = t1 < best_solve ? t1 : best_solve;
        double tb = gait_test_cpu_s();
        gait_kin_joints *J = NULL;
        if (gait_kin_joints_from_trial(t, &o, &J, &e) != 0)
            return 1;
        tb = gait_test_cpu_s() - tb;
        gait_kin_joints_free(J);
        best_batch = tb < best_batch ? tb : best_batch;
    }
    double us = 1e6 * best / N, us_solve = 1e6 * best_solve / N, us_batch = 1e6 * best_batch / N;
    printf("{\"name\":\"bridge_markers_us_per_frame\",\"value\":%.3f,\"unit\":\"us\","
           "\"markers\":%d,\"note\":\"parse and joint centres, best of 7, CPU time\"}\n",
           us, M);
    printf("{\"name\":\"bridge_markers_frames_per_s\",\"value\":%.0f,\"unit\":\"frames/s\"}\n",
           1e6 / us);
    printf("{\"name\":\"kin_markers_solve_us_per_frame\",\"value\":%.3f,\"unit\":\"us\","
           "\"peer\":\"gait_kin_joints_from_trial (batch, per frame)\",\"peer_value\":%.3f,"
           "\"ratio\":%.2f,\"valid_joints_per_frame\":%.1f}\n",
           us_solve, us_batch, us_solve / us_batch, valid / (7.0 * N));
    gait_kin_markers_cleanup(k);
    gait_trial_free(t);
    return 0;
}

static void put32(uint8_t *b, size_t *n, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        b[(*n)++] = (uint8_t)(v >> 8 * i);
}

/* QTM data packets against the same frames as text */
static int qtm(void)
{
    enum { M = 77, N = 1024 };
    static uint8_t pk[N][16 + 16 + 12 * M];
    static char lines[N][M * 3 * 12 + 32];
    static size_t lens[N];
    size_t plen = sizeof pk[0];
    char head[M * 3 * 12 + 16] = "time", msg[256];
    for (int m = 0; m < M; m++)
        for (int a = 0; a < 3; a++)
            snprintf(head + strlen(head), sizeof head - strlen(head), ",M%02d.%c", m, "xyz"[a]);
    gb_format f;
    if (gb_header(&f, head, strlen(head), msg, sizeof msg) != 0) {
        fprintf(stderr, "bench_bridge: qtm: %s\n", msg);
        return 1;
    }
    f.scale = 1e-3;
    for (int i = 0; i < N; i++) {
        size_t n = 0;
        put32(pk[i], &n, (uint32_t)(i * 10000));
        put32(pk[i], &n, 0);
        put32(pk[i], &n, (uint32_t)i + 1);
        put32(pk[i], &n, 1);
        put32(pk[i], &n, 16 + 12 * M);
        put32(pk[i], &n, 1);
        put32(pk[i], &n, M);
        put32(pk[i], &n, 0);
        int l = snprintf(lines[i], sizeof lines[i], "%.4f", i / 100.0);
        for (int m = 0; m < 3 * M; m++) {
            float v = (float)(1000.0 * sin(0.01 * i + m) + 10.0 * m);
            v = roundf(v * 1000.0f) / 1000.0f;
            uint32_t u;
            memcpy(&u, &v, sizeof u);
            put32(pk[i], &n, u);
            l += snprintf(lines[i] + l, sizeof lines[i] - (size_t)l, ",%.3f", (double)v);
        }
        lines[i][l++] = '\n';
        lines[i][l] = 0;
        lens[i] = (size_t)l;
    }
    static qrt_frame fr;
    static gb_row r;
    double best = INFINITY, best_text = INFINITY, check = 0;
    for (int rep = 0; rep < 7; rep++) {
        double t0 = gait_test_cpu_s();
        for (int loop = 0; loop < 10; loop++)
            for (int i = 0; i < N; i++) {
                if (qrt_parse_data(pk[i], plen, M, &fr, msg, sizeof msg) != 0) {
                    fprintf(stderr, "bench_bridge: qtm: packet %d: %s\n", i, msg);
                    return 1;
                }
                check += fr.xyz[5][1];
            }
        double dt = gait_test_cpu_s() - t0;
        best = dt < best ? dt : best;
        t0 = gait_test_cpu_s();
        for (int i = 0; i < N; i++) {
            if (gb_row_parse(&f, lines[i], lens[i], &r, msg, sizeof msg) != 0) {
                fprintf(stderr, "bench_bridge: qtm text: line %d: %s\n", i, msg);
                return 1;
            }
        }
        dt = gait_test_cpu_s() - t0;
        best_text = dt < best_text ? dt : best_text;
    }
    double us = 1e6 * best / (10.0 * N), us_text = 1e6 * best_text / N;
    printf("{\"name\":\"qtm_parse_us_per_packet\",\"value\":%.3f,\"unit\":\"us\","
           "\"markers\":%d,\"bytes_per_packet\":%zu,\"peer\":\"the same frame as a text line "
           "(gb_row_parse)\",\"peer_value\":%.3f,\"ratio\":%.3f,\"checksum\":%.3g,"
           "\"note\":\"best of 7, CPU time\"}\n",
           us, M, plen + 8, us_text, us / us_text, check);
    return 0;
}

/* QTM's force plates: per packet parsed and windowed */
static int qtm_forces(void)
{
    enum { N = 1024, P = 2, S = 16 };
    static uint8_t pk[N][16 + 16 + 12 + P * (12 + 36 * S)];
    static qrt_params qp;
    memset(&qp, 0, sizeof qp);
    qp.n_plates = qp.plates_total = P;
    qp.force_m = 1e-3;
    for (int p = 0; p < P; p++) {
        qp.plate[p].id = (uint32_t)p + 1;
        qp.plate[p].rate_hz = 800;
        snprintf(qp.plate[p].name, sizeof qp.plate[p].name, "FP%d", p + 1);
        /* 0.6 x 0.4 m, z down, centred at x = 0.6 p */
        const double c[4][2] = { { 0.3, -0.2 }, { -0.3, -0.2 }, { -0.3, 0.2 }, { 0.3, 0.2 } };
        for (int k = 0; k < 4; k++) {
            qp.plate[p].corners[3 * k] = 0.6 * p + c[k][0];
            qp.plate[p].corners[3 * k + 1] = c[k][1];
            qp.plate[p].corners[3 * k + 2] = 0.0;
        }
    }
    static gait_force_sample lab[N][P][S];
    for (int i = 0; i < N; i++) {
        size_t n = 0;
        put32(pk[i], &n, (uint32_t)(i * 20000));
        put32(pk[i], &n, 0);
        put32(pk[i], &n, (uint32_t)i + 1);
        put32(pk[i], &n, 2);
        put32(pk[i], &n, 16); /* an empty 3D component first */
        put32(pk[i], &n, 1);
        put32(pk[i], &n, 0);
        put32(pk[i], &n, 0);
        put32(pk[i], &n, (uint32_t)(12 + P * (12 + 36 * S)));
        put32(pk[i], &n, 4);
        put32(pk[i], &n, P);
        for (int p = 0; p < P; p++) {
            put32(pk[i], &n, (uint32_t)p + 1);
            put32(pk[i], &n, S);
            put32(pk[i], &n, (uint32_t)(i * S));
            for (int k = 0; k < S; k++) {
                double ph = 0.05 * (i * S + k) / S + p;
                double fz = 700.0 * fabs(sin(ph)), fx = 50.0 * cos(ph), x = 0.1 * sin(2 * ph);
                /* the force on the plate in its frame (x, -y, -z of the lab's) */
                const float v[9] = { (float)-fx, 0.0f, (float)fz, 0, 0, 0, (float)(1e3 * x), 0.0f, 0.0f };
                for (int a = 0; a < 9; a++) {
                    uint32_t u;
                    memcpy(&u, &v[a], sizeof u);
                    put32(pk[i], &n, u);
                }
                gait_force_sample *q = &lab[i][p][k];
                q->force[0] = fx;
                q->force[1] = 0.0;
                q->force[2] = fz;
                q->cop[0] = 0.6 * p + x;
                q->cop[1] = q->cop[2] = 0.0;
                q->free_moment = 0.0;
            }
        }
    }
    static qrt_force fo;
    static qpl_state qs;
    const double up[3] = { 0, 0, 1 };
    double best = INFINITY, best_peer = INFINITY, check = 0;
    char msg[256], note[1024];
    for (int rep = 0; rep < 7; rep++) {
        if (qpl_setup(&qs, &qp, QPL_AUTO, up, 50.0, 0.02, msg, sizeof msg) != 0) {
            fprintf(stderr, "bench_bridge: qtm forces: %s\n", msg);
            return 1;
        }
        double t0 = gait_test_cpu_s();
        for (int i = 0; i < N; i++) {
            if (qrt_parse_force(pk[i], sizeof pk[i], &qp, &fo, msg, sizeof msg) != 0) {
                fprintf(stderr, "bench_bridge: qtm forces: packet %d: %s\n", i, msg);
                return 1;
            }
            double out[QRT_PLATES_MAX][6];
            unsigned mask;
            qpl_frame(&qs, (uint32_t)i + 1, &fo, out, &mask, &qp, note, sizeof note);
            check += (mask & 1u) ? out[0][2] : 0.0;
        }
        double dt = gait_test_cpu_s() - t0;
        best = dt < best ? dt : best;
        t0 = gait_test_cpu_s();
        for (int i = 0; i < N; i++)
            for (int p = 0; p < P; p++) {
                double o[GAIT_DYN_FOOT_VALUES], load;
                (void)gait_dyn_plate_mean(lab[i][p], S, S, up, o, &load, NULL);
                check += o[2];
            }
        dt = gait_test_cpu_s() - t0;
        best_peer = dt < best_peer ? dt : best_peer;
    }
    double us = 1e6 * best / N, us_peer = 1e6 * best_peer / N;
    printf("{\"name\":\"qtm_forces_us_per_packet\",\"value\":%.3f,\"unit\":\"us\","
           "\"plates\":%d,\"samples_per_plate\":%d,\"peer\":\"the mean of the same samples in "
           "the lab (gait_dyn_plate_mean)\",\"peer_value\":%.3f,\"ratio\":%.3f,"
           "\"checksum\":%.6g,\"note\":\"best of 7, CPU time; parse, ring, frame, mean\"}\n",
           us, P, S, us_peer, us / us_peer, check);
    return 0;
}

int main(void)
{
    static const char *const joints[] = { "pelvis", "spine_mid", "neck", "head", "shoulder_l",
                                          "shoulder_r", "hip_l", "hip_r", "knee_l", "knee_r",
                                          "ankle_l", "ankle_r", "toe_l", "toe_r" };
    char head[2048] = "time";
    for (size_t j = 0; j < sizeof joints / sizeof joints[0]; j++)
        for (int a = 0; a < 3; a++)
            snprintf(head + strlen(head), sizeof head - strlen(head), ",%s.%c", joints[j], "xyz"[a]);
    gb_format f;
    char msg[256];
    if (gb_header(&f, head, strlen(head), msg, sizeof msg) != 0) {
        fprintf(stderr, "bench_bridge: %s\n", msg);
        return 1;
    }
    f.scale = 1e-3;
    enum { N = 4096 };
    static char lines[N][512];
    static size_t lens[N];
    size_t bytes = 0;
    for (int i = 0; i < N; i++) {
        int n = snprintf(lines[i], sizeof lines[i], "%.4f", i / 1000.0);
        for (int k = 0; k < 42; k++)
            n += snprintf(lines[i] + n, sizeof lines[i] - (size_t)n, ",%.3f",
                          1000.0 * sin(0.01 * i + k) + 50.0 * k);
        lines[i][n++] = '\n';
        lines[i][n] = 0;
        lens[i] = (size_t)n;
        bytes += (size_t)n;
    }
    gb_row r;
    double best = INFINITY, check = 0;
    for (int rep = 0; rep < 7; rep++) {
        double t0 = gait_test_cpu_s();
        for (int loop = 0; loop < 25; loop++)
            for (int i = 0; i < N; i++) {
                if (gb_row_parse(&f, lines[i], lens[i], &r, msg, sizeof msg) != 0) {
                    fprintf(stderr, "bench_bridge: line %d: %s\n", i, msg);
                    return 1;
                }
                check += r.xyz[6][1];
            }
        double dt = gait_test_cpu_s() - t0;
        best = dt < best ? dt : best;
    }
    double lines_s = 25.0 * N / best;
    printf("{\"name\":\"bridge_parse_lines_per_s\",\"value\":%.0f,\"unit\":\"lines/s\",\"joints\":14,"
           "\"bytes_per_line\":%.0f,\"note\":\"best of 7, CPU time\"}\n",
           lines_s, (double)bytes / N);
    printf("{\"name\":\"bridge_parse_us_per_line\",\"value\":%.3f,\"unit\":\"us\"}\n", 1e6 / lines_s);
    printf("{\"name\":\"bridge_parse_mb_per_s\",\"value\":%.1f,\"unit\":\"MB/s\",\"checksum\":%.3f}\n",
           lines_s * (double)bytes / N / 1e6, check);
    return markers() || qtm() || qtm_forces();
}
