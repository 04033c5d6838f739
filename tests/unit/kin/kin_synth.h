/* A synthetic walker for the kinematics tests and benchmark: canonical
 * joints of a planar gait with known events, embedded in any lab frame.
 *
 * The feet are rigid and planted during stance; in swing they move forward
 * with a velocity above the walking speed until the strike (and from the
 * toe off), so that heel - pelvis has its maximum exactly at the heel
 * strike and toe - pelvis its minimum exactly at the toe off: the events of
 * Zeni's coordinate method are known by construction. */
#ifndef KIN_SYNTH_H
#define KIN_SYNTH_H

#include <stddef.h>

#include "gait/kin.h"

typedef struct kin_synth {
    double rate_hz;     /* sampling rate */
    size_t n_frames;
    double stride_s;    /* stride time T */
    double stance;      /* stance fraction (0.6) */
    double speed;       /* m/s */
    double phase_s;     /* time of the first left heel strike */
    double R[9];        /* sagittal (x fwd, y up, z right) -> lab rotation, row-major */
    double origin[3];   /* lab position of the sagittal origin */
    double noise_m;     /* white noise sd added to every coordinate */
    unsigned long long seed;
} kin_synth;

/* Defaults: 100 Hz, 600 frames, T = 1.1 s, stance 0.6, 1.1 m/s, identity. */
void kin_synth_default(kin_synth *s);

/* Fill j (created by the caller with s->n_frames frames at s->rate_hz);
 * marks every joint present, markerset canonical, up unknown. */
void kin_synth_fill(const kin_synth *s, gait_kin_joints *j);

/* True event times (s) of a side and kind in [0, duration): returns the
 * count written to t (at most cap). */
size_t kin_synth_events(const kin_synth *s, gait_side side, gait_event_kind kind, double *t,
                        size_t cap);

/* Rotation matrix from an axis (unit) and angle (rad). */
void kin_synth_rotation(const double axis[3], double angle, double R[9]);

/* OpenSim's labels for a functional knee: the set's required ones (pelvis,
 * heels, toe tips, shank tops) and the left thigh and shank clusters. */
#define KIN_SYNTH_OSIM_N 14
extern const char *const kin_synth_osim_labels[KIN_SYNTH_OSIM_N];
/* A calibration trial of them (100 Hz, n_frames): the left shank cluster
 * swings about the point knee on two axes (a hinge alone leaves its axis
 * undetermined), everything else still; NULL when out of memory. */
struct gait_trial *kin_synth_osim_knee(const double knee[3], size_t n_frames);

#endif
