/* gaitid core: return codes and error messages.
 *
 * Every fallible core function returns 0 (GAIT_OK) or a negative GAIT_E*
 * code, leaves its outputs untouched on failure and, when the caller passes a
 * gait_error, fills it with a message that names what failed and where (file,
 * frame, parameter), ready to show to a user. The core never logs.
 *
 * A solver's outcome (converged, iteration limit, infeasible, NaN met) is a
 * status in its result, not an error code.
 */
#ifndef GAIT_ERROR_H
#define GAIT_ERROR_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
    GAIT_OK = 0,
    GAIT_EINVAL = -1,       /* invalid argument (NULL, out of range, bad variant) */
    GAIT_ENOMEM = -2,       /* allocation failed */
    GAIT_EIO = -3,          /* read/write failed (open, short read) */
    GAIT_EFORMAT = -4,      /* malformed input file or sample */
    GAIT_ERANGE = -5,       /* a size or count beyond the documented caps */
    GAIT_ENOTFOUND = -6,    /* unknown label, subject, point, ... */
    GAIT_ENONFINITE = -7,   /* NaN or infinity where a finite number is needed */
    GAIT_EUNSUPPORTED = -8, /* valid but not supported (format variant, ...) */
    GAIT_ESTATE = -9,       /* call out of sequence (solve before setup, ...) */
    GAIT_ENODATA = -10,     /* not enough data (no stride, empty file, ...) */
    GAIT_ESINGULAR = -11,   /* singular or ill-posed numerical problem */
    GAIT_ENOSPC = -12       /* no space: a full disk, or a configured size cap reached */
};

#define GAIT_ERROR_MSG_MAX 512

/* Caller-owned error record; thread-safe because it is never global. */
typedef struct gait_error {
    int code;
    char msg[GAIT_ERROR_MSG_MAX];
} gait_error;

/* Fill err (when not NULL) and return code, so that callers can write
 * `return gait_error_set(err, GAIT_EFORMAT, "%s: frame %zu: ...", ...);` */
int gait_error_set(gait_error *err, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
#ifdef __clang_analyzer__
/* The static analyzer (scan-build) does not see across translation units
 * that the call returns code: without this it follows paths on which an
 * error return is 0. Analysis builds only. */
#define gait_error_set(err, code, ...) (gait_error_set((err), (code), __VA_ARGS__), (code))
#endif

/* Prefix an existing message with context ("file.c3d: " + old message). */
int gait_error_prefix(gait_error *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

void gait_error_clear(gait_error *err);

/* The code of a failed system call's errno: ENOMEM GAIT_ENOMEM, ENOSPC and
 * EDQUOT GAIT_ENOSPC, anything else GAIT_EIO (a file that would not open
 * for want of memory is not the file's fault). */
int gait_errno_code(int errnum);

/* Static name of a code: "invalid argument", "malformed input", ... */
const char *gait_strerror(int code);

/* Library version string, e.g. "0.1.0". */
const char *gait_version(void);

#ifdef __cplusplus
}
#endif

#endif
