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
 * quoted ("..."); a quoted field does not span lines. A UTF-8 byte order
 * mark before the header is skipped.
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
    char session_id[48]; /* SessionID (truncated; "" when the table has no such
                            column): the walker and visit, e.g. SUB01_off, TF01 */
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

/* ---- the side that deviates, per walker --------------------------------
 *
 * A table of walkers and the side their gait is expected to deviate on (an
 * amputation side, the clinically more affected side), for scoring the
 * deviation's side attribution: a CSV with a header line, such as the FGDI
 * repository's Amp_Info.csv ("Subject Code", ..., "Amputation side", ...)
 * or PDGinfo.csv ("ID", ..., "ON - UPDRS-III asymmetry", ..., "OFF - ...").
 *   key:   the first column (TF01, SUB01), matched against a stride's
 *          SessionID whole or up to its last '_' (SUB01_off -> SUB01),
 *          case-insensitively;
 *   side:  column `column` (matched case-insensitively) or, when column is
 *          NULL or "", every column other than the key whose header holds
 *          "side" or "asymmetry" (case-insensitive): with one such column
 *          it is the side; with several, a session takes the one whose
 *          header begins with the SessionID's part after its last '_'
 *          (SUB01_off: "OFF - UPDRS-III asymmetry"), and is unknown when
 *          none or several do;
 *   value: Left / L or Right / R (case-insensitive); anything else (blank,
 *          "-", "Undetermined", "Bilateral") is unknown.
 * Rows with an empty key are skipped; a key given twice is GAIT_EFORMAT
 * naming both lines; no side column is GAIT_EFORMAT. Caps: GAIT_FGDI_MAX_SIDE_ROWS
 * rows, GAIT_FGDI_MAX_SIDE_COLS side columns (auto), 512 columns. */
#define GAIT_FGDI_MAX_SIDE_ROWS 10000u
#define GAIT_FGDI_MAX_SIDE_COLS 8

typedef struct gait_fgdi_sides gait_fgdi_sides;

int gait_fgdi_sides_parse(const char *text, size_t len, const char *name, const char *column,
                          gait_fgdi_sides **out, gait_error *err);
int gait_fgdi_sides_read(const char *path, const char *column, gait_fgdi_sides **out,
                         gait_error *err);
void gait_fgdi_sides_free(gait_fgdi_sides *t);
size_t gait_fgdi_sides_n(const gait_fgdi_sides *t); /* rows with a key */
/* The side the table gives for a stride's SessionID: 0 left, 1 right, -1
 * unknown (not listed, no value, or no column for that session). */
int gait_fgdi_sides_lookup(const gait_fgdi_sides *t, const char *session_id);

#ifdef __cplusplus
}
#endif

#endif
