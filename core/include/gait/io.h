/* gaitid core: read any supported trial file.
 *
 * gait_trial_read() looks at the content first, the extension second:
 *   C3D      byte 2 of the file is 0x50 (the C3D key) and byte 1 a
 *            parameter block number, or the name ends in .c3d
 *   TRC      the first line starts with "PathFileType", or .trc
 *   MOT/STO  an "endheader" line in the first lines, or .mot / .sto: a
 *            trial with no points, one frame per row (rate from the time
 *            column, start time its first value), every other column as an
 *            analog channel (unit "deg" when inDegrees=yes and the column is
 *            not a force, position or torque), and force plates when the
 *            table has ground_force_v* columns (gait_table_to_plates)
 *   Winter   the first line starts with 'FRAME' 'TIME' (Winter's table A.1)
 *   Kinect   a comma separated file whose header names "Foot Left" or
 *            whose rows hold 54 or 62 numbers, or .csv
 * Everything else is GAIT_EUNSUPPORTED naming the file.
 */
#ifndef GAIT_IO_H
#define GAIT_IO_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/trial.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum gait_file_format {
    GAIT_FORMAT_UNKNOWN = 0,
    GAIT_FORMAT_C3D = 1,
    GAIT_FORMAT_TRC = 2,
    GAIT_FORMAT_MOT = 3, /* MOT and STO */
    GAIT_FORMAT_WINTER = 4,
    GAIT_FORMAT_KINECT = 5
} gait_file_format;

/* "c3d", "trc", "mot", "winter", "kinect", "unknown". */
const char *gait_format_name(gait_file_format f);

/* Format of a file from its first bytes (head, n bytes; 512 are plenty)
 * and, when the content does not tell, its name (may be NULL). */
gait_file_format gait_detect_format(const void *head, size_t n, const char *name);

/* Read a trial from any supported file (see above). */
int gait_trial_read(const char *path, gait_trial **out, gait_error *err);
/* The same from memory; name gives the extension fallback and messages. */
int gait_trial_read_mem(const void *buf, size_t len, const char *name, gait_trial **out,
                        gait_error *err);

/* Replace the force plates of t with those of an OpenSim GRF file
 * (MOT/STO with ground_force_* columns), aligned on t's start time. */
int gait_trial_attach_grf(gait_trial *t, const char *grf_path, gait_error *err);

#ifdef __cplusplus
}
#endif

#endif
