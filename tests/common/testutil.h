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
/* A deterministic uniform random number in [lo, hi) (xorshift64*). */
double gait_test_rand(unsigned long long *state, double lo, double hi);

#endif
