/* The text stream of `gait bridge`: a capture system's joint positions, one
 * frame per line, as a script around a vendor's SDK (Vicon DataStream,
 * QTM RT, a Kinect body tracker) prints them into a pipe.
 *
 *   time,hip_l.x,hip_l.y,hip_l.z,knee_l.x,...        header: the columns
 *   0.000,0.0912,0.8871,0.1204,0.1010,...            a frame per line
 *
 * Columns: `time` (or `t`, `time_s`: seconds, strictly increasing; optional),
 * `frame` (ignored), and JOINT.x / JOINT.y / JOINT.z for each joint sent
 * (also JOINT_x or JOINT:x; case-insensitive), JOINT one of gait/v1's
 * joints (pelvis, spine_mid, neck, head, shoulder_l, shoulder_r, hip_l,
 * hip_r, knee_l, knee_r, ankle_l, ankle_r, heel_l, heel_r, toe_l, toe_r,
 * pelvis_up), each with its three axes. Fields are separated as the header
 * is: by commas, semicolons, tabs, or else blanks. A missing value (an
 * occluded joint) is an empty field, `nan` or `-`: that joint is then
 * invalid in that frame. Empty lines and lines starting with '#' are
 * skipped.
 *
 * Or the columns name markers instead, MARKER.x / .y / .z (LASI.x,
 * Bob:RKNE_x, ... as `gait inspect --csv` writes them, or a script prints
 * Vicon DataStream's or QTM's labelled markers): a header with no column
 * naming a gait/v1 joint is a marker header, its markers in the order of
 * the columns, and the joint centres are computed frame by frame
 * (gait_kin_markers).
 *
 * Either header may add the ground reaction on each foot, as a capture
 * system that assigns its force plates to the feet gives it:
 * force_l.x|y|z (N, on the foot) and cop_l.x|y|z (the centre of pressure,
 * in the positions' unit), and the same with _r; a side's six columns
 * together. A missing value in them: no force on that foot in that frame.
 * Or the force plates as they are, for gaitd to give to the feet (Vicon
 * DataStream's and QTM's plates are not assigned): plate1_force.x|y|z and
 * plate1_cop.x|y|z, ... up to plate8 (gait/v1 Frame.plates); a missing
 * value: that plate unloaded.
 * No allocation: a format and a row are plain structs. */
#ifndef GAIT_CLIENT_BRIDGEIN_H
#define GAIT_CLIENT_BRIDGEIN_H

#include <stddef.h>
#include <stdint.h>

#include "gait.h"

#define GB_LINE_MAX 65536                           /* bytes per line */
#define GB_MARKERS_MAX 256                          /* markers of a marker header */
#define GB_LABEL_MAX 64                             /* bytes of a marker's label, NUL included */
#define GB_ITEMS_MAX GB_MARKERS_MAX                 /* joints or markers (>= the joints) */
#define GB_PLATES 8                                 /* plate columns: plate1 .. plate8 */
#define GB_FORCE_ITEMS (2 + GB_PLATES)              /* the feet, then the plates */
#define GB_COLS_MAX (2 + 3 * GB_ITEMS_MAX + 6 * GB_FORCE_ITEMS) /* time, frame, joints or markers, forces */

typedef struct gb_format {
    int n_cols;
    int time_col;                /* -1 when the stream has no time column */
    int markers;                 /* 1: the columns name markers (label[]), 0: gait/v1 joints */
    int n_items;                 /* gait_v1_JOINT_COUNT, or the markers */
    short item[GB_COLS_MAX];     /* joint or marker of column c, -1 for time / frame */
    signed char axis[GB_COLS_MAX];  /* 0..2 */
    uint32_t joint_mask;         /* joints with their three columns (joints only) */
    /* force column: item * 6 + (0..2 force, 3..5 cop), item 0 left foot, 1
     * right foot, 2 + p plate p; -1 */
    signed char fvalue[GB_COLS_MAX];
    unsigned force_sides;        /* bit item: its six force columns (bits 0, 1 the feet) */
    char sep;                    /* ',', ';', '\t' or ' ' (runs of blanks) */
    double scale;                /* metres per unit of the values (1: m) */
    char label[GB_MARKERS_MAX][GB_LABEL_MAX]; /* the markers, in column order */
} gb_format;

typedef struct gb_row {
    double t;                                  /* seconds; NaN without a time column */
    double xyz[GB_ITEMS_MAX][3];               /* metres, [joint] or [marker]; NaN where missing */
    uint32_t valid_mask;                       /* joints with three finite values (joints only) */
    double force[GB_FORCE_ITEMS][6];           /* per foot, then plate: force N, centre of pressure m */
    unsigned force_mask;                       /* bit item: its six values finite */
} gb_row;

/* 1 for a line to skip (empty, blank, '#' comment), else 0. */
int gb_skip(const char *line, size_t len);

/* The header line into f (f->scale set to 1): 0, or -1 with the reason
 * (naming the column) in msg. */
int gb_header(gb_format *f, const char *line, size_t len, char *msg, size_t cap);

/* One data line into r (values times f->scale; xyz[0 .. f->n_items)): 0,
 * or -1 with the reason (naming the field and column) in msg; r is then
 * unspecified. */
int gb_row_parse(const gb_format *f, const char *line, size_t len, gb_row *r, char *msg,
                 size_t cap);

#endif
