#include "testutil.h"

#include <ctype.h>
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

/* RFC 8259's grammar, recursive descent: *p moved past one value (and
 * the whitespace after it), 0 when the text there is none. */
static void json_ws(const char **p)
{
    while (**p == ' ' || **p == '\t' || **p == '\n' || **p == '\r')
        ++*p;
}

static int json_value(const char **p, int depth);

static int json_string(const char **p)
{
    if (**p != '"')
        return 0;
    for (++*p; **p != '"'; ++*p) {
        unsigned char c = (unsigned char)**p;
        if (c < 0x20) /* a raw control character (or the text's end) */
            return 0;
        if (c != '\\')
            continue;
        ++*p;
        if (**p == 'u') {
            for (int k = 1; k <= 4; k++)
                if (!isxdigit((unsigned char)(*p)[k]))
                    return 0;
            *p += 4;
        } else if (!strchr("\"\\/bfnrt", **p) || !**p) {
            return 0;
        }
    }
    ++*p;
    return 1;
}

static int json_number(const char **p)
{
    const char *q = *p;
    if (*q == '-')
        q++;
    if (*q == '0')
        q++;
    else if (*q >= '1' && *q <= '9')
        while (isdigit((unsigned char)*q))
            q++;
    else
        return 0;
    if (*q == '.') {
        if (!isdigit((unsigned char)*++q))
            return 0;
        while (isdigit((unsigned char)*q))
            q++;
    }
    if (*q == 'e' || *q == 'E') {
        q++;
        if (*q == '+' || *q == '-')
            q++;
        if (!isdigit((unsigned char)*q))
            return 0;
        while (isdigit((unsigned char)*q))
            q++;
    }
    *p = q;
    return 1;
}

static int json_members(const char **p, int depth, char close, int keyed)
{
    ++*p;
    json_ws(p);
    if (**p == close) {
        ++*p;
        return 1;
    }
    for (;;) {
        if (keyed) {
            if (!json_string(p))
                return 0;
            json_ws(p);
            if (**p != ':')
                return 0;
            ++*p;
            json_ws(p);
        }
        if (!json_value(p, depth + 1))
            return 0;
        if (**p == close) {
            ++*p;
            return 1;
        }
        if (**p != ',')
            return 0;
        ++*p;
        json_ws(p);
    }
}

static int json_literal(const char **p, const char *word)
{
    size_t n = strlen(word);
    if (strncmp(*p, word, n))
        return 0;
    *p += n;
    return 1;
}

static int json_value(const char **p, int depth)
{
    int ok;
    if (depth > 256)
        return 0;
    switch (**p) {
    case '{': ok = json_members(p, depth, '}', 1); break;
    case '[': ok = json_members(p, depth, ']', 0); break;
    case '"': ok = json_string(p); break;
    case 't': ok = json_literal(p, "true"); break;
    case 'f': ok = json_literal(p, "false"); break;
    case 'n': ok = json_literal(p, "null"); break;
    default: ok = json_number(p); break;
    }
    if (ok)
        json_ws(p);
    return ok;
}

int gait_test_json_valid(const char *text)
{
    const char *p = text;
    if (!p)
        return 0;
    json_ws(&p);
    return json_value(&p, 0) && *p == '\0';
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
