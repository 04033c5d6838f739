/* Internal helpers shared by the readers of core/src/io: whole-file reads
 * with a size cap, a line cursor over a NUL-terminated text buffer, and
 * number parsing that never reads past the end of a line.
 *
 * Text readers work on a private NUL-terminated copy of their input, so
 * strtod() can be used safely on from-memory buffers (fuzzing) that are not
 * terminated. Line numbers are 1-based, as an editor shows them.
 */
#ifndef GAIT_IO_IOUTIL_H
#define GAIT_IO_IOUTIL_H

#include <stddef.h>
#include <stdint.h>

#include "gait/error.h"
#include "gait/trial.h"

/* Largest file a reader loads: 1 GiB. A C3D of 10^7 frames x 4096 points
 * would be larger than the trial caps anyway; this bounds the read itself. */
#define GAIT_IO_MAX_FILE_BYTES ((size_t)1 << 30)
/* Text formats (TRC, MOT, CSV) hold far less; 256 MiB is already absurd. */
#define GAIT_IO_MAX_TEXT_BYTES ((size_t)256 << 20)

/* Read a whole file into a malloc'd buffer with one extra NUL byte after
 * the data (so text can be parsed in place). GAIT_EIO when it cannot be
 * opened or read or is not a regular file (a folder, a named pipe: found
 * without blocking), GAIT_ERANGE when larger than max. */
int gait_io_slurp(const char *path, size_t max, unsigned char **buf, size_t *len, gait_error *err);

/* Malloc'd NUL-terminated copy of len bytes. NULL when out of memory. */
char *gait_io_strndup(const void *p, size_t len);

/* A parser of one whole NUL-terminated text (TRC, Kinect CSV, Winter's
 * table): name is the file or "(memory)" for messages. */
typedef int (*gait_io_text_parser)(const char *text, size_t len, const char *name,
                                   gait_trial **out, gait_error *err);
/* The two entry points every text reader shares: from memory (copied and
 * NUL-terminated, capped at GAIT_IO_MAX_TEXT_BYTES) and from a file (read
 * whole, the trial named after the file's basename). fn names the public
 * function in argument errors. */
int gait_io_text_read_mem(gait_io_text_parser parse, const char *fn, const void *buf, size_t len,
                          const char *name, gait_trial **out, gait_error *err);
int gait_io_text_read_file(gait_io_text_parser parse, const char *fn, const char *path,
                           gait_trial **out, gait_error *err);

/* A walker's mass (kg) and height (m) as a file states them, NaN when
 * implausible (outside 20..300 kg, 0.5..2.5 m): gait_trial_set_subject,
 * gait_c3d_subject. */
double gait_io_plausible_mass(double kg);
double gait_io_plausible_height(double m);

/* The last component of a path ("a/b/c.c3d" -> "c.c3d"). */
const char *gait_io_basename(const char *path);

/* Case-insensitive "ends with". */
int gait_io_has_suffix(const char *s, const char *suffix);

typedef struct gait_io_lines {
    const char *p;   /* next unread character */
    const char *end; /* the terminating NUL */
    size_t line;     /* number of the line last returned (1-based) */
} gait_io_lines;

void gait_io_lines_init(gait_io_lines *c, const char *text, size_t len);
/* Next line (without its "\n" or "\r\n"); returns 0 at the end. */
int gait_io_next_line(gait_io_lines *c, const char **s, size_t *n);

/* True when the line holds only blanks (spaces, tabs, CR). */
int gait_io_blank(const char *s, size_t n);

/* Parse one number from *s (leading blanks skipped, s bounded by end).
 * Returns 1 and advances *s past it, or 0 when no number starts there. */
int gait_io_number(const char **s, const char *end, double *v);

/* Split [s, s+n) at any of the characters of seps into at most max fields
 * (pointers and lengths, not NUL-terminated, blanks trimmed). When
 * collapse is set, runs of separators count as one (whitespace-separated
 * formats). Returns the number of fields, or max + 1 when there were more. */
size_t gait_io_split(const char *s, size_t n, const char *seps, int collapse, const char **f,
                     size_t *fn, size_t max);

/* Parse a whole field as a number (blanks around allowed). 1 ok, 0 empty
 * field, -1 not a number. */
int gait_io_field_number(const char *f, size_t n, double *v);

/* Copy a field into dst (cap bytes, NUL-terminated, blanks trimmed). */
void gait_io_copy_field(char *dst, size_t cap, const char *f, size_t n);

#endif
