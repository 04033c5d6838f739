/* Helpers for the io unit tests: temporary files written by the test. */
#ifndef GAIT_TEST_IOTEST_H
#define GAIT_TEST_IOTEST_H

#include <stddef.h>

/* Write len bytes to a fresh file in a private temp folder; returns its path
 * (static storage, overwritten by the next call) or NULL. */
const char *iotest_write(const char *name, const void *data, size_t len);
/* Remove the files written so far and the folder. */
void iotest_cleanup(void);

#endif
