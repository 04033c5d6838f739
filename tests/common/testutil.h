#ifndef GAIT_TESTUTIL_H
#define GAIT_TESTUTIL_H

#include <stddef.h>

/* Exit status that meson counts as a skipped test. */
#define GAIT_TEST_SKIP 77

/* The real-data folder from GAIT_DATA, or NULL (after printing why) when it
 * is unset or not a directory: the caller then skips. */
const char *gait_test_data_dir(void);
/* Join GAIT_DATA and a relative path into buf; returns buf or NULL. */
const char *gait_test_data_path(char *buf, size_t cap, const char *rel);
/* Exit with GAIT_TEST_SKIP unless GAIT_DATA is usable. */
void gait_test_require_data(void);
/* Pearson's correlation of a[0..n) and b[0..n) (NaN when undefined). */
double gait_test_corr(const double *a, const double *b, size_t n);
/* A deterministic uniform random number in [lo, hi) (xorshift64*). */
double gait_test_rand(unsigned long long *state, double lo, double hi);
/* Clocks for timings (benchmarks, printed figures): CPU seconds of the
 * process or of the calling thread (the machine is shared: wall time
 * measures the neighbours too), and monotonic wall seconds. */
double gait_test_cpu_s(void);
double gait_test_thread_cpu_s(void);
double gait_test_wall_s(void);

/* Run `gait ARGS` through the shell (the built binary,
 * $GAIT_BUILD_ROOT/clients/gait; ARGS quoted by the caller and free to
 * redirect, e.g. "inspect F --json 2>&1 >/dev/full"), its stdout (at most
 * cap - 1 bytes) into out. Returns the exit code, -1 when it could not run
 * or ended by a signal. */
int gait_test_run_gait(const char *args, char *out, size_t cap);
/* The number after the first "name": (spaces allowed) in a JSON text;
 * NaN when absent or null. */
double gait_test_json_number(const char *json, const char *name);

/* 1 when text is one JSON value (RFC 8259: strings without raw control
 * characters, numbers without NaN, inf or a leading +), whitespace around
 * it allowed; else 0. */
int gait_test_json_valid(const char *text);
/* Non-fatal checks, for tests that compare many numbers and should show
 * every one that is off, not only the first: GAIT_CHECK prints
 * "FAIL file:line: message" to stderr and counts; gait_test_report prints
 * the count (when any) and gives the exit status, 0 or 1. */
#define GAIT_CHECK(c, ...)                                       \
    do {                                                         \
        if (!(c))                                                \
            gait_test_fail(__FILE__, __LINE__, __VA_ARGS__);     \
    } while (0)
void gait_test_fail(const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
int gait_test_report(void);

#endif
