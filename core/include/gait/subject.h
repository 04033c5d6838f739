/* gaitid core: a Vicon subject parameters file.
 *
 * Nexus keeps a subject's measurements beside a session's trials: a .mp
 * file ("$Name = value" lines) and the subject's .vsk (XML: its
 * <Parameter> and <StaticParameter> elements' NAME and VALUE attributes),
 * the values Plug-in Gait writes into each trial's C3D PROCESSING group. A
 * trial exported without PROCESSING (or from another program) takes them
 * from here. The content tells the format (XML from its first '<').
 *
 * Read: Bodymass (kg), Height, LeftLegLength, RightLegLength,
 * LeftKneeWidth, RightKneeWidth, LeftAnkleWidth, RightAnkleWidth,
 * MarkerDiameter (mm). 0 is Nexus's "not measured": NaN here. The wand
 * rotations and the tibial torsion (LeftThighRotation, ...) are not read:
 * Nexus measures them otherwise than gait_kin_options' offsets (see
 * gait_kin_static). A value outside its plausible range (a typing error:
 * a knee 1050 mm wide) is GAIT_EFORMAT naming the file, line and name, and
 * nothing is returned: a wrong width would move every knee centre.
 *
 * The .vsk goes through libxml2 (no network, no external entities, its
 * messages kept off stderr), which initialises itself on first use: a
 * program that reads .vsk files from several threads reads one first
 * from a single thread (or calls xmlInitParser).
 */
#ifndef GAIT_SUBJECT_H
#define GAIT_SUBJECT_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/trial.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gait_subject_params {
    double mass_kg, height_m;     /* NaN: not in the file */
    gait_trial_measures measures; /* leg lengths, knee and ankle widths, marker diameter (m) */
    size_t n_read;                /* parameters recognised and read */
    int vsk;                      /* 1 read as a .vsk (XML), 0 as a .mp */
} gait_subject_params;

/* From a file (at most 16 MiB). out untouched on failure. */
int gait_subject_params_read(const char *path, gait_subject_params *out, gait_error *err);
/* The same from memory; name for messages. */
int gait_subject_params_read_mem(const void *buf, size_t len, const char *name,
                                 gait_subject_params *out, gait_error *err);

/* The file's values into a trial: measurements and the walker's mass and
 * height where the file has them (they replace the trial's own). */
void gait_subject_params_apply(const gait_subject_params *p, gait_trial *t);

#ifdef __cplusplus
}
#endif

#endif
