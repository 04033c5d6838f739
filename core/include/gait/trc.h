/* gaitid core: OpenSim text formats, TRC (markers) and MOT/STO (tables).
 *
 * TRC (OpenSim "PathFileType 4 (X/Y/Z)"), tab separated:
 *   line 1  PathFileType 4 (X/Y/Z) <name>
 *   line 2  DataRate CameraRate NumFrames NumMarkers Units OrigDataRate ...
 *   line 3  the values of line 2 (Units: mm, cm or m)
 *   line 4  Frame# Time <label> "" "" <label> "" "" ...
 *   line 5  "" "" X1 Y1 Z1 X2 ...
 *   then (after an optional blank line) one row per frame: frame number,
 *   time in s, 3 coordinates per marker. An empty field or "NaN" is a
 *   missing marker (NaN); a tab-separated row with fewer fields than
 *   2 + 3 NumMarkers (empty ones counted), or fewer rows than NumFrames
 *   (when given), is a truncated file: GAIT_EFORMAT naming the line. A
 *   space-separated row (runs of blanks one separator, so a missing
 *   marker cannot be written empty) that stops early has its last markers
 *   missing (NaN).
 * The trial is in metres, rate DataRate, start time the first row's Time,
 * up axis +Y (OpenSim's ground frame: gravity along -Y), source "trc".
 *
 * MOT/STO (OpenSim storage): header lines (name, version=1, nRows=...,
 * nColumns=..., inDegrees=yes|no, free text) up to a line "endheader",
 * then a line of column labels (tab or blank separated) and rows of numbers.
 * The first column is usually "time". nRows/nColumns, when present, are
 * checked against the actual table only as upper bounds (files in the wild
 * disagree with themselves); the table holds what the rows hold.
 */
#ifndef GAIT_TRC_H
#define GAIT_TRC_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/trial.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Read a TRC marker file into a trial (metres). */
int gait_trc_read(const char *path, gait_trial **out, gait_error *err);
/* The same from memory; name is used in messages and as the trial name. */
int gait_trc_read_mem(const void *buf, size_t len, const char *name, gait_trial **out,
                      gait_error *err);

/* Caps of the table reader. */
#define GAIT_TABLE_MAX_COLS 4096u
#define GAIT_TABLE_MAX_ROWS (10u * 1000u * 1000u)

typedef struct gait_table gait_table;

/* Read a MOT or STO file (rows x columns of doubles, NaN where a field is
 * empty or "nan"). */
int gait_table_read(const char *path, gait_table **out, gait_error *err);
int gait_table_read_mem(const void *buf, size_t len, const char *name, gait_table **out,
                        gait_error *err);
void gait_table_free(gait_table *t);

size_t gait_table_n_rows(const gait_table *t);
size_t gait_table_n_cols(const gait_table *t);
/* Column label, NULL when out of range. */
const char *gait_table_label(const gait_table *t, size_t col);
/* Column index by label (exact, then case-insensitive), or GAIT_ENOTFOUND. */
int gait_table_find(const gait_table *t, const char *label);
/* Row-major values: data[row * n_cols + col]. */
const double *gait_table_data(const gait_table *t);
/* One value (NaN when out of range). */
double gait_table_value(const gait_table *t, size_t row, size_t col);
/* inDegrees from the header: 1 yes, 0 no, -1 absent. */
int gait_table_in_degrees(const gait_table *t);
/* First header line (the storage's name, e.g. "Coordinates"). */
const char *gait_table_name(const gait_table *t);
/* Value of a "key=value" header line (e.g. "version"), NULL when absent. */
const char *gait_table_header(const gait_table *t, const char *key);

/* Force plates from a ground reaction table (subject01_walk_grf.mot).
 * Every column triple <prefix>ground_force_v{x,y,z} is one plate (prefix
 * "", "1_", "l_", "r_", ... in order of appearance); with it
 * <prefix>ground_force_p{x,y,z} (centre of pressure, m) and
 * <prefix>ground_torque_{x,y,z} (N m) when present. Forces are taken as
 * acting on the subject (OpenSim external loads), Y up; the free moment is
 * the torque about Y. The table is resampled linearly on a uniform grid at
 * its mean rate ((rows - 1) / time span) starting at the trial's start time,
 * so that plate sample 0 is at trial frame 0; samples outside the table's
 * time span are zero force with NaN COP. COP is NaN when |Fy| < 10 N.
 * Replaces the trial's plates (corners NaN, type 0). GAIT_ENOTFOUND when no
 * ground_force_vx/vy/vz triple exists, GAIT_EFORMAT without a time column
 * or with times that do not increase. */
int gait_table_to_plates(const gait_table *grf, gait_trial *t, gait_error *err);

#ifdef __cplusplus
}
#endif

#endif
