#include "testutil.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <time.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

const char *gait_test_data_dir(void)
{
    const char *d = getenv("GAIT_DATA");
    struct stat st;
    if (!d || !*d) {
        fprintf(stderr, "SKIP: GAIT_DATA is not set (point it at ../shared/data)\n");
        return NULL;
    }
    if (stat(d, &st) != 0 || !S_ISDIR(st.st_mode)) {
        fprintf(stderr, "SKIP: GAIT_DATA=%s is not a directory\n", d);
        return NULL;
    }
    return d;
}

const char *gait_test_data_path(char *buf, size_t cap, const char *rel)
{
    const char *d = gait_test_data_dir();
    if (!d)
        return NULL;
    snprintf(buf, cap, "%s/%s", d, rel);
    return buf;
}

void gait_test_require_data(void)
{
    if (!gait_test_data_dir())
        exit(GAIT_TEST_SKIP);
}

double gait_test_rand(unsigned long long *s, double lo, double hi)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    unsigned long long r = *s * 2685821657736338717ULL;
    return lo + (hi - lo) * (double)(r >> 11) / 9007199254740992.0;
}

int gait_test_run_gait(const char *args, char *out, size_t cap)
{
    const char *root = getenv("GAIT_BUILD_ROOT");
    size_t len = strlen(args) + (root ? strlen(root) : 1) + 32;
    char *cmd = malloc(len);
    if (!cmd)
        return -1;
    snprintf(cmd, len, "'%s/clients/gait' %s", root ? root : ".", args);
    FILE *f = popen(cmd, "r");
    free(cmd);
    if (!f)
        return -1;
    size_t n = cap ? fread(out, 1, cap - 1, f) : 0;
    if (cap)
        out[n] = 0;
    /* drain what did not fit, so that the child is not killed by SIGPIPE */
    char sink[4096];
    while (fread(sink, 1, sizeof sink, f) > 0)
        ;
    int st = pclose(f);
    return st != -1 && WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

double gait_test_json_number(const char *json, const char *name)
{
    char key[256];
    snprintf(key, sizeof key, "\"%s\":", name);
    const char *p = strstr(json, key);
    if (!p)
        return NAN;
    p += strlen(key);
    while (*p == ' ')
        p++;
    char *end;
    double v = strtod(p, &end);
    return end == p ? NAN : v;
}

/* one test program, one thread: the count of GAIT_CHECK failures */
static int n_failures;

void gait_test_fail(const char *file, int line, const char *fmt, ...)
{
    n_failures++;
    fprintf(stderr, "FAIL %s:%d: ", file, line);
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

int gait_test_report(void)
{
    if (n_failures)
        fprintf(stderr, "%d check(s) failed\n", n_failures);
    return n_failures ? 1 : 0;
}

double gait_test_corr(const double *a, const double *b, size_t n)
{
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    for (size_t i = 0; i < n; i++) {
        sa += a[i];
        sb += b[i];
        saa += a[i] * a[i];
        sbb += b[i] * b[i];
        sab += a[i] * b[i];
    }
    double k = (double)n;
    return (sab - sa * sb / k) / sqrt((saa - sa * sa / k) * (sbb - sb * sb / k));
}

static double clock_s(clockid_t c)
{
    struct timespec ts;
    clock_gettime(c, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double gait_test_cpu_s(void) { return clock_s(CLOCK_PROCESS_CPUTIME_ID); }
double gait_test_thread_cpu_s(void) { return clock_s(CLOCK_THREAD_CPUTIME_ID); }
double gait_test_wall_s(void) { return clock_s(CLOCK_MONOTONIC); }
