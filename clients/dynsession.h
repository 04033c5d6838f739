/* The inverse-dynamics pipeline of one trial (gait invdyn, gait report):
 * read it (with an OpenSim GRF file when given), the kinematics, the
 * sagittal motion, the 7-link body from the segment tables, the bottom-up
 * Newton-Euler solution with its plates or estimated forces, and the
 * summary of every stride with a length. */
#ifndef GAIT_CLIENT_DYNSESSION_H
#define GAIT_CLIENT_DYNSESSION_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/trial.h"

#define DY_MAX_OVERRIDES 8
#define DY_MAX_STRIDES 256

/* --segment SIDE,LINK,MASS,COM,INERTIA: a stump-prosthesis link, say */
typedef struct dy_override {
    int side, link;
    gait_dyn_segment seg;
} dy_override;

typedef struct dy_opts {
    const char *forces;          /* GRF file replacing the plates, or NULL */
    double mass, height, cutoff; /* NaN: from the subject file, else the C3D's
                                    PROCESSING:Bodymass / Height; else the mass from the
                                    plates (70 kg, assumed), height 1.75 */
    double file_mass, file_height; /* a subject file's (--subject-file), NaN: none */
    int table;                   /* 0 de Leva male, 1 de Leva female, 2 Dempster */
    size_t n_over;
    dy_override over[DY_MAX_OVERRIDES];
    gait_kin_options kin;        /* hip centre, subject measurements (kinopts.h); cutoff above */
} dy_opts;

/* mass and height NaN (from the file), cutoff 6 Hz, de Leva male, no overrides */
void dy_opts_default(dy_opts *o);

/* --segment SIDE,LINK,MASS,COM,INERTIA of gait invdyn, report and fit: one
 * parser, one set of rules, one message. The bounds are gaitd's for a
 * live stream's prosthetic segments (gait replay --prosthesis). */
#define DY_SEGMENT_MASS_MAX 50.0    /* kg */
#define DY_SEGMENT_INERTIA_MAX 10.0 /* kg m^2 */
#define DY_SEGMENT_SYNTAX                                                                 \
    "SIDE,LINK,MASS,COM,INERTIA (e.g. r,shank,2.1,0.30,0.015: side l|r, link "            \
    "thigh|shank|foot, mass in (0, 50] kg, COM in [0, 1] of the length from the proximal " \
    "joint, inertia in [0, 10] kg m^2 about the COM), each link of a side once"
/* v into o: 0, or -1 with what is wrong (the field and its value) in why. */
int dy_parse_override(const char *v, dy_override *o, char *why, size_t cap);
/* The value of a --segment given to cmd appended to over[*n] (at most
 * DY_MAX_OVERRIDES, a side's link once): 0, or -1 after the message
 * "gait CMD: --segment 'V': why; --segment SYNTAX" on stderr. */
int dy_segment_option(const char *cmd, const char *v, dy_override *over, size_t *n);

typedef struct dy_session {
    const char *path;
    gait_trial *t;
    gait_kin_result *k;
    gait_dyn_motion m;
    gait_dyn_plane plane;    /* the lab's sagittal plane of m */
    gait_dyn_body body;
    gait_dyn_result *r;
    int mass_assumed, treadmill;
    const char *mass_source; /* "given", "subject file", "file" (C3D PROCESSING), "plates",
                                "assumed" */
    double height_m;         /* the stature used */
    size_t n;
    gait_dyn_stride_summary s[DY_MAX_STRIDES];
    gait_side side[DY_MAX_STRIDES];
    size_t n_rejected;
    char first_reject[GAIT_ERROR_MSG_MAX];
} dy_session;

/* The walker's body mass (kg) for trial t: given (> 0), else the subject
 * file's (file_mass > 0), else the C3D's PROCESSING:Bodymass, else (pl
 * not NULL: the lab's plane) the plates' mean load when they carry the
 * walker throughout, else 70 kg; *source says which: "given", "subject
 * file", "file", "plates" or "assumed". */
double dy_body_mass(const gait_trial *t, double given, double file_mass, const gait_dyn_plane *pl,
                    const char **source);

/* Run the pipeline on s->path (s zeroed but for path). */
int dy_run(dy_session *s, const dy_opts *o, gait_error *err);
/* The kinematics options the pipeline analyses a trial with. */
void dy_kin_options(const dy_opts *o, gait_kin_options *ko);
/* The same on a trial the caller already read and analysed with
 * dy_kin_options (s zeroed but for path, which names it): s takes t and k
 * (dy_free frees them, whatever the outcome). Not with o->forces: a GRF
 * file changes the trial, and so its kinematics. */
int dy_run_trial(dy_session *s, gait_trial *t, gait_kin_result *k, const dy_opts *o,
                 gait_error *err);
void dy_free(dy_session *s);

/* A trial's force plates per foot at n_frames frames from its start at
 * rate_hz, as a capture system that assigns its plates to the feet
 * streams them: the pipeline's dynamics of t (its kinematics by ko, NULL:
 * the defaults) and gait_dyn_foot_forces. *out (malloc'd: n_frames x 2 x
 * GAIT_DYN_FOOT_VALUES, NaN where a foot has none), NULL for a trial
 * without plates. t stays the caller's. */
int dy_trial_foot_forces(gait_trial *t, const gait_kin_options *ko, size_t n_frames,
                         double rate_hz, double **out, gait_error *err);

#endif
