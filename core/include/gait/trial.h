/* gaitid core: a recorded trial in memory, whatever file it came from.
 *
 * A gait_trial holds point trajectories (markers or joint centres) in metres
 * in the laboratory frame of the recording, analog channels, processed force
 * plate data, events and a little metadata. Readers (C3D, TRC/MOT, Kinect
 * CSV) fill one; the kinematics pipeline and inverse dynamics read it.
 *
 * Invalid or missing point samples are NaN (all three coordinates). Sizes are
 * capped (GAIT_TRIAL_MAX_*) so that a hostile file cannot make us allocate
 * absurd amounts.
 */
#ifndef GAIT_TRIAL_H
#define GAIT_TRIAL_H

#include <stddef.h>

#include "gait/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GAIT_TRIAL_MAX_FRAMES   (10u * 1000u * 1000u)
#define GAIT_TRIAL_MAX_POINTS   4096u
#define GAIT_TRIAL_MAX_ANALOG   1024u
#define GAIT_TRIAL_MAX_PLATES   32u
#define GAIT_TRIAL_MAX_EVENTS   4096u
/* Upper bound on doubles held by one trial (points + analog): 2^28 = 2 GiB. */
#define GAIT_TRIAL_MAX_VALUES   (1u << 28)
#define GAIT_LABEL_MAX          64

typedef enum gait_side {
    GAIT_SIDE_NONE = 0,
    GAIT_SIDE_LEFT = 1,
    GAIT_SIDE_RIGHT = 2
} gait_side;

typedef enum gait_event_kind {
    GAIT_EVENT_OTHER = 0,
    GAIT_EVENT_HEEL_STRIKE = 1, /* "Foot Strike" in C3D */
    GAIT_EVENT_TOE_OFF = 2      /* "Foot Off" in C3D */
} gait_event_kind;

typedef struct gait_event {
    gait_event_kind kind;
    gait_side side;
    double time_s;              /* seconds from the first frame of the trial */
    char label[GAIT_LABEL_MAX]; /* as stored in the file */
} gait_event;

/* One processed force plate sample in the laboratory frame. */
typedef struct gait_force_sample {
    double force[3];     /* ground reaction force on the subject, N */
    double cop[3];       /* centre of pressure, m (NaN when |F| is too small) */
    double free_moment;  /* moment about the plate normal at the COP, N m */
} gait_force_sample;

typedef struct gait_trial gait_trial;

/* A trial with n_frames x n_points points, all NaN, labels "P1".."Pn". */
int gait_trial_create(gait_trial **out, size_t n_frames, size_t n_points,
                      double rate_hz, gait_error *err);
void gait_trial_free(gait_trial *t);
/* Deep copy. */
int gait_trial_clone(const gait_trial *t, gait_trial **out, gait_error *err);
/* Deep copy with n_extra more points after t's (unmeasured, NaN, labelled
 * P<index> until set): a working copy to which derived points are added. */
int gait_trial_clone_points(const gait_trial *t, size_t n_extra, gait_trial **out,
                            gait_error *err);

size_t gait_trial_n_frames(const gait_trial *t);
size_t gait_trial_n_points(const gait_trial *t);
double gait_trial_rate(const gait_trial *t);        /* point frames per second */
/* Time of frame 0 in seconds (C3D first_frame - 1 over the rate; else 0). */
double gait_trial_start_time(const gait_trial *t);
void gait_trial_set_start_time(gait_trial *t, double s);

/* The walker, as the recording stored it (C3D PROCESSING:Bodymass, kg, and
 * PROCESSING:Height, m, as Plug-in Gait writes them; mm heights are
 * converted): NaN when unknown or implausible (mass outside 20..300 kg,
 * height outside 0.5..2.5 m), which the setter also stores as NaN. Read
 * once with the trial, so that no caller parses its file again. */
void gait_trial_set_subject(gait_trial *t, double mass_kg, double height_m);
void gait_trial_subject(const gait_trial *t, double *mass_kg, double *height_m);

/* The walker's Plug-in Gait subject measurements, metres, [left, right]:
 * C3D PROCESSING:LLegLength/RLegLength (ASIS to medial malleolus),
 * LKneeWidth/RKneeWidth, LAnkleWidth/RAnkleWidth and MarkerDiameter, as
 * Vicon Nexus stores them (mm; metres are taken as such). NaN unknown or
 * implausible (leg 0.3..1.4 m, knee width 0.04..0.25 m, ankle width
 * 0.03..0.20 m, marker diameter 3..50 mm), which the setter also stores
 * as NaN. The kinematics take them where its options leave them NaN: the
 * Davis hip centre, the knee and ankle centres (chord function). */
typedef struct gait_trial_measures {
    double leg_length_m[2];
    double knee_width_m[2];
    double ankle_width_m[2];
    double marker_diameter_m;
} gait_trial_measures;

void gait_trial_measures_unknown(gait_trial_measures *m); /* all NaN */
void gait_trial_set_measures(gait_trial *t, const gait_trial_measures *m);
void gait_trial_measures_get(const gait_trial *t, gait_trial_measures *out);

int gait_trial_set_label(gait_trial *t, size_t point, const char *label, gait_error *err);
const char *gait_trial_label(const gait_trial *t, size_t point);
/* Index of a point by label, case-insensitive; "LASI" also matches a label
 * with a subject prefix such as "Bob:LASI". GAIT_ENOTFOUND when absent. */
int gait_trial_find(const gait_trial *t, const char *label);

/* What a point holds. Markers and joint centres are in metres; the model
 * outputs some C3D files store as points (Plug-in Gait angles, moments,
 * ...) keep the units of the file. */
typedef enum gait_point_kind {
    GAIT_POINT_MARKER = 0,
    GAIT_POINT_ANGLE = 1,
    GAIT_POINT_FORCE = 2,
    GAIT_POINT_MOMENT = 3,
    GAIT_POINT_POWER = 4,
    GAIT_POINT_SCALAR = 5
} gait_point_kind;

void gait_trial_set_point_kind(gait_trial *t, size_t point, gait_point_kind kind);
/* GAIT_POINT_MARKER unless set (and for an out-of-range point). */
gait_point_kind gait_trial_point_kind(const gait_trial *t, size_t point);

/* Positions [frame][point][xyz] in metres; NaN marks an invalid sample. */
double *gait_trial_xyz(gait_trial *t);
const double *gait_trial_xyz_const(const gait_trial *t);
/* Pointer to the 3 coordinates of one sample (NULL when out of range). */
const double *gait_trial_point(const gait_trial *t, size_t frame, size_t point);

/* Vertical axis of the lab frame: 0, 1, 2 for x, y, z and its sign (+1 up),
 * or axis -1 when the file does not say (the kinematics will infer it). */
void gait_trial_set_up_axis(gait_trial *t, int axis, int sign);
int gait_trial_up_axis(const gait_trial *t, int *sign);

/* Analog channels: samples_per_frame analog samples per point frame.
 * Data [frame * samples_per_frame + k][channel], in the channel's units
 * after scaling (volts, newtons, ...). */
int gait_trial_set_analog(gait_trial *t, size_t n_channels, size_t samples_per_frame,
                          gait_error *err);
size_t gait_trial_n_analog(const gait_trial *t);
size_t gait_trial_analog_per_frame(const gait_trial *t);
double *gait_trial_analog(gait_trial *t);
const double *gait_trial_analog_const(const gait_trial *t);
int gait_trial_set_analog_label(gait_trial *t, size_t ch, const char *label,
                                const char *unit, gait_error *err);
const char *gait_trial_analog_label(const gait_trial *t, size_t ch);
const char *gait_trial_analog_unit(const gait_trial *t, size_t ch);

/* Force plates: n_samples processed samples per plate at rate_hz (for C3D,
 * the analog rate), time 0 at frame 0. corners: 4 x 3 in metres, lab frame
 * (NaN when unknown, e.g. forces from a MOT file). */
int gait_trial_set_plates(gait_trial *t, size_t n_plates, size_t n_samples, double rate_hz,
                          gait_error *err);
size_t gait_trial_n_plates(const gait_trial *t);
size_t gait_trial_plate_samples(const gait_trial *t);
double gait_trial_plate_rate(const gait_trial *t);
gait_force_sample *gait_trial_plate(gait_trial *t, size_t plate);
const gait_force_sample *gait_trial_plate_const(const gait_trial *t, size_t plate);
double *gait_trial_plate_corners(gait_trial *t, size_t plate);
const double *gait_trial_plate_corners_const(const gait_trial *t, size_t plate);
/* A plate's frame from its corners (4 x 3, lab frame, numbered by the
 * quadrants of the plate's own x-y plane: +x+y, -x+y, -x-y, +x-y, as C3D's
 * FORCE_PLATFORM:CORNERS and QTM's force plate Location give them): R
 * (row-major; its columns the plate's axes in the lab: x along c1 - c2,
 * y along c1 - c4, z = x cross y, normalised but not made orthogonal,
 * since measured corners are not) and the surface centre (the mean of c1
 * and c3). GAIT_EINVAL when the corners make no plane (coincident,
 * collinear, not finite); R and centre untouched then. */
int gait_plate_frame(const double corners[12], double R[9], double centre[3]);
void gait_trial_set_plate_type(gait_trial *t, size_t plate, int type);
int gait_trial_plate_type(const gait_trial *t, size_t plate);

int gait_trial_add_event(gait_trial *t, const gait_event *ev, gait_error *err);
size_t gait_trial_n_events(const gait_trial *t);
const gait_event *gait_trial_event(const gait_trial *t, size_t i);
/* Sort events by time. */
void gait_trial_sort_events(gait_trial *t);

/* Free-form metadata. source: "c3d", "trc", "kinect", "winter", ...;
 * name: file name or subject; both are copied (truncated to 255 chars). */
void gait_trial_set_source(gait_trial *t, const char *source);
const char *gait_trial_source(const gait_trial *t);
void gait_trial_set_name(gait_trial *t, const char *name);
const char *gait_trial_name(const gait_trial *t);

#ifdef __cplusplus
}
#endif

#endif
