/* Lines per second through `gait bridge`'s text parser (clients/bridgein.c)
 * for a stream of 14 joints (time + 42 values, millimetres with three
 * decimals, as a capture script prints them), CPU time of the process;
 * prints JSON lines. What a 1 kHz stream costs the bridge before DDS. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bridgein.h"

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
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
        double t0 = cpu_s();
        for (int loop = 0; loop < 25; loop++)
            for (int i = 0; i < N; i++) {
                if (gb_row_parse(&f, lines[i], lens[i], &r, msg, sizeof msg) != 0) {
                    fprintf(stderr, "bench_bridge: line %d: %s\n", i, msg);
                    return 1;
                }
                check += r.xyz[6][1];
            }
        double dt = cpu_s() - t0;
        best = dt < best ? dt : best;
    }
    double lines_s = 25.0 * N / best;
    printf("{\"name\":\"bridge_parse_lines_per_s\",\"value\":%.0f,\"unit\":\"lines/s\",\"joints\":14,"
           "\"bytes_per_line\":%.0f,\"note\":\"best of 7, CPU time\"}\n",
           lines_s, (double)bytes / N);
    printf("{\"name\":\"bridge_parse_us_per_line\",\"value\":%.3f,\"unit\":\"us\"}\n", 1e6 / lines_s);
    printf("{\"name\":\"bridge_parse_mb_per_s\",\"value\":%.1f,\"unit\":\"MB/s\",\"checksum\":%.3f}\n",
           lines_s * (double)bytes / N / 1e6, check);
    return 0;
}
