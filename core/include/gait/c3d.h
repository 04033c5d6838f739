/* gaitid core: C3D files (read and write).
 *
 * Format reference: the C3D User Guide (c3d.org), cross-checked against BTK
 * and ezc3d. A file is a sequence of 512-byte blocks:
 *   block 1        header: word 1 = parameter block (byte 1) and key 0x50
 *                  (byte 2); words 2-6 points, analog samples per frame (all
 *                  channels), first and last frame, max gap; 7-8 scale
 *                  (float; negative = float storage); 9 first data block;
 *                  10 analog samples per channel per frame; 11-12 frame
 *                  rate; 150 key 12345 when 4-char event labels, 151 event
 *                  count (<= 18), 153-188 event times (s), 189-197 display
 *                  flags, 199-234 labels.
 *   parameters     4 bytes (_, 0x50, block count, processor 83 + n:
 *                  84 Intel, 85 DEC, 86 SGI/MIPS), then records: int8
 *                  name length (negative = locked), int8 group id
 *                  (negative = a group, positive = a parameter of group
 *                  |id|), name, int16 offset to the next record (0 =
 *                  last); a group then has its description, a parameter its
 *                  type (-1 char, 1 byte, 2 int16, 4 float), dimension count
 *                  (0-7), dimensions (bytes), data (Fortran order: the first
 *                  dimension varies fastest), description.
 *   data           per frame, per point X Y Z and a residual word, then the
 *                  analog samples (sample-major, channel-minor), as int16
 *                  when POINT:SCALE >= 0 (coordinates x scale) or floats
 *                  when it is negative (coordinates as they are).
 * Intel files are little-endian IEEE; DEC files are little-endian integers
 * with VAX F floats (IEEE bits after swapping the 16-bit halves, over 4);
 * MIPS files are big-endian IEEE.
 *
 * What gait_c3d_read puts into the trial:
 *   - points in metres (POINT:UNITS mm, cm, m, in; mm when absent), except
 *     those named in POINT:ANGLES, FORCES, MOMENTS, POWERS, SCALARS (model
 *     outputs), kept in their own units and flagged with their kind
 *     (gait_trial_point_kind); a sample whose residual word is negative
 *     is invalid (NaN); labels from POINT:LABELS, LABELS2, ...
 *   - analog channels scaled: (raw - OFFSET) x GEN_SCALE x SCALE, raw read
 *     as unsigned 16-bit when ANALOG:FORMAT is "UNSIGNED"; labels and units
 *     from ANALOG:LABELS/LABELS2.. and UNITS/UNITS2..
 *   - force plates (FORCE_PLATFORM:USED, TYPE 1 to 4, CORNERS, ORIGIN,
 *     CHANNEL, CAL_MATRIX for type 4) processed at the analog rate into
 *     the lab frame (method of BTK's GroundReactionWrenchFilter: moments
 *     moved from the sensor origin to the surface centre with ORIGIN, COP
 *     where the moment has no horizontal part): the force of the ground
 *     on the subject (what the plate channels report, rotated by the frame
 *     of CORNERS), the centre of pressure on the plate surface (NaN, and
 *     free moment 0, when the vertical force is below 10 N) and the free
 *     moment about the upward vertical in N m. Plate moments are taken in
 *     N x POINT:UNITS (the C3D convention; ANALOG:UNITS is not trusted);
 *     corners in metres; FORCE_PLATFORM:ZERO is not applied.
 *   - events from EVENT:LABELS, CONTEXTS ("Left", "Right"), TIMES
 *     ([minutes, seconds] pairs, time since the start of the capture):
 *     "Foot Strike" -> heel strike, "Foot Off" -> toe off; else from the
 *     header's event block. Times are made relative to frame 0 of the
 *     trial, whose start time is (first frame - 1) / rate.
 *   - the up axis from POINT:Y_SCREEN ("+Z", "-Y", ...) when present.
 * Every offset and count is checked against the file size before use;
 * a malformed file is GAIT_EFORMAT with the byte offset or parameter
 * GROUP:NAME in the message, absurd sizes GAIT_ERANGE.
 */
#ifndef GAIT_C3D_H
#define GAIT_C3D_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/trial.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Processor types (parameter section byte 4). */
#define GAIT_C3D_INTEL 84
#define GAIT_C3D_DEC 85
#define GAIT_C3D_MIPS 86

/* Caps on a parameter section. */
#define GAIT_C3D_MAX_PARAMS 16384u
#define GAIT_C3D_MAX_GROUPS 256u

/* Read a C3D file into a trial. */
int gait_c3d_read(const char *path, gait_trial **out, gait_error *err);
/* The same from memory; name is used in messages and as the trial name. */
int gait_c3d_read_mem(const void *buf, size_t len, const char *name, gait_trial **out,
                      gait_error *err);

/* ---- header and parameters, for tools that need more than the trial ---- */

typedef struct gait_c3d gait_c3d;

typedef enum gait_c3d_type {
    GAIT_C3D_CHAR = -1,
    GAIT_C3D_BYTE = 1,
    GAIT_C3D_INT16 = 2,
    GAIT_C3D_FLOAT = 4
} gait_c3d_type;

typedef struct gait_c3d_param_info {
    const char *group;       /* upper case as stored, e.g. "POINT" */
    const char *name;        /* e.g. "LABELS" */
    const char *description;
    gait_c3d_type type;
    int n_dims;              /* 0 (scalar) to 7 */
    int dims[7];
    size_t n_elems;          /* product of dims (1 when scalar); for CHAR, bytes */
    int locked;              /* negative name length in the file */
} gait_c3d_param_info;

/* Parse the header and the parameter section (not the data). */
int gait_c3d_parse_mem(const void *buf, size_t len, const char *name, gait_c3d **out,
                       gait_error *err);
/* The same from a file (read whole, within the readers' size cap). */
int gait_c3d_parse(const char *path, gait_c3d **out, gait_error *err);
void gait_c3d_free(gait_c3d *c);

int gait_c3d_processor(const gait_c3d *c); /* GAIT_C3D_INTEL, _DEC or _MIPS */
size_t gait_c3d_n_params(const gait_c3d *c);
int gait_c3d_param_info_at(const gait_c3d *c, size_t i, gait_c3d_param_info *info);
/* Index of GROUP:NAME (case-insensitive), or GAIT_ENOTFOUND. */
int gait_c3d_find(const gait_c3d *c, const char *group, const char *name);
/* Element k of a numeric parameter as a double (NaN when out of range or
 * not numeric). */
double gait_c3d_number(const gait_c3d *c, int param, size_t k);
/* The subject's body mass (kg) and height (m) as a lab's model stores them
 * (PROCESSING:Bodymass and PROCESSING:Height of Vicon Plug-in Gait; a
 * height above 3 is taken as mm); NaN where absent or implausible (mass
 * 20..300 kg, height 0.5..2.5 m). Either pointer may be NULL. */
void gait_c3d_subject(const gait_c3d *c, double *mass_kg, double *height_m);
/* The Plug-in Gait subject measurements of PROCESSING (LLegLength,
 * RLegLength, LKneeWidth, RKneeWidth, LAnkleWidth, RAnkleWidth,
 * MarkerDiameter; a value above 2.5 is taken as mm), NaN where absent;
 * gait_trial_set_measures applies the plausible ranges. */
void gait_c3d_measures(const gait_c3d *c, gait_trial_measures *out);
/* Number of strings of a CHAR parameter (product of dims 2..n; 1 for a
 * 1-D or scalar string) and string k, blank-trimmed, into buf. */
size_t gait_c3d_n_strings(const gait_c3d *c, int param);
int gait_c3d_string(const gait_c3d *c, int param, size_t k, char *buf, size_t cap);
size_t gait_c3d_n_groups(const gait_c3d *c);
/* Name, description and locked flag of group i. */
int gait_c3d_group_at(const gait_c3d *c, size_t i, const char **name, const char **description,
                      int *locked);

/* ---- writer ---- */

/* Write a trial as an Intel C3D with float storage: points in mm
 * (POINT:UNITS "mm", invalid samples with residual -1), analog channels
 * (SCALE 1, OFFSET 0, GEN_SCALE 1), force plates as type 2 (6 channels
 * Fx Fy Fz Mx My Mz in N and N mm appended after the trial's analog
 * channels, computed back from the processed samples so that a reader finds
 * the same force, COP and free moment; the plate sample rate must be an
 * integer multiple of the frame rate, equal to the analog rate when the
 * trial has analog channels; a plate without corners (forces from a MOT
 * file) gets a 0.6 x 0.4 m horizontal plate centred on its mean COP),
 * EVENT parameters (at most 255) and header events (the first 18), and
 * POINT:Y_SCREEN from the up axis when known. Point kinds other than
 * markers go to POINT:ANGLES etc., in their own units. At most 65535
 * frames; the first frame number is start time x rate + 1. */
int gait_c3d_write(const char *path, const gait_trial *t, gait_error *err);
/* The same into a malloc'd buffer. */
int gait_c3d_write_mem(const gait_trial *t, unsigned char **buf, size_t *len, gait_error *err);

#ifdef __cplusplus
}
#endif

#endif
