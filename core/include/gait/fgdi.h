/* gaitid core: stride tables in the FGDI layout (repository mcareyucd/FGDI;
 * Fukuchi et al. 2018 healthy adults, Parkinson's patients off and on
 * medication): one CSV row per stride, variable and axis, with the
 * variable's 101 values over the gait cycle.
 *
 *   SubjectStudyID,GLID,SessionID,SessionName,TrialName,Side,VariableName,
 *   Dim,StrideID,GCpc_0,...,GCpc_100
 *
 * Columns are found by name in the header (any order, others ignored).
 * The sagittal axis is Dim 2 (hip and knee flexion, ankle dorsiflexion,
 * pelvic tilt); a stride is the rows sharing subject, session, trial, side
 * and stride id, and holds GAIT_DEV_N_JOINTS curves (gait/normative.h),
 * NaN where the table has no row (or an empty or NaN cell). Fields may be
 * quoted ("..."); a quoted field does not span lines.
 */
#ifndef GAIT_FGDI_H
#define GAIT_FGDI_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/normative.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Caps: a larger table is GAIT_ERANGE. */
#define GAIT_FGDI_MAX_STRIDES 1000000u
#define GAIT_FGDI_MAX_ABS_DEG 360.0 /* a value beyond is GAIT_EFORMAT */

typedef struct gait_fgdi_stride {
    int subject;       /* SubjectStudyID */
    int side;          /* 0 left, 1 right */
    char session[48];  /* SessionName (truncated) */
    char trial[48];    /* TrialName (truncated) */
    char stride_id[24];
    size_t line;       /* of the stride's first row, for messages */
    double curves[GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS]; /* deg, NaN absent */
} gait_fgdi_stride;

typedef struct gait_fgdi gait_fgdi;

/* Read a table (text, len bytes, need not be NUL-terminated; name for
 * messages "name:line: ..."). Rows of other variables or axes are skipped;
 * a row of a sagittal variable must have a subject id, a side L or R and
 * 101 values (numbers, empty or NaN, |v| <= GAIT_FGDI_MAX_ABS_DEG). A
 * second row for the same stride and variable is GAIT_EFORMAT. No stride:
 * GAIT_ENODATA. *out untouched on failure. */
int gait_fgdi_parse(const char *text, size_t len, const char *name, gait_fgdi **out,
                    gait_error *err);
int gait_fgdi_read(const char *path, gait_fgdi **out, gait_error *err);
void gait_fgdi_free(gait_fgdi *t);

size_t gait_fgdi_n(const gait_fgdi *t);                            /* strides, in file order */
const gait_fgdi_stride *gait_fgdi_get(const gait_fgdi *t, size_t i); /* NULL out of range */

#ifdef __cplusplus
}
#endif

#endif
