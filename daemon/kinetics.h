/* gaitd: a stream's body for the kinetics of its strides (StreamInfo's
 * height, body mass and prosthesis) and a stride's StrideKinetics. */
#ifndef GD_KINETICS_H
#define GD_KINETICS_H

#include "gait/fit.h"
#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait_proto.h"

/* One frame's forces per foot in the lab: [side][GAIT_DYN_FOOT_VALUES]
 * (gait/invdyn.h); NaN: none. */
#define GD_FOOT_VALUES (2 * GAIT_DYN_FOOT_VALUES)

/* A frame's forces as the wire gave them, in metres: its FootForces per
 * foot (GD_FOOT_VALUES, NaN none), then each plate's values (plate p at
 * GD_FOOT_VALUES + p * GAIT_DYN_FOOT_VALUES, NaN: not in the frame). The
 * worker gives the plates to the feet, in the frames' order. */
#define GD_FRAME_FORCE_VALUES (GD_FOOT_VALUES + GAIT_DYN_LIVE_PLATES * GAIT_DYN_FOOT_VALUES)

/* The forces of a stream's recent frames, by time (the worker's alone):
 * room for cap frames, the oldest overwritten. */
typedef struct gd_force_hist {
    double *t;       /* [cap] frame time, s (the kinematics' clock) */
    double *v;       /* [cap][GD_FOOT_VALUES] */
    unsigned char *wire; /* [cap] bit s: foot s's a FootForce (the sender's: kept as it is) */
    size_t cap, head, n;
    double rate_hz;
} gd_force_hist;

/* Room for seconds s at rate_hz (0, or GAIT_ENOMEM leaving h as it was). */
int gd_force_hist_reserve(gd_force_hist *h, double rate_hz, double s);
void gd_force_hist_free(gd_force_hist *h);
void gd_force_hist_push(gd_force_hist *h, double t, const double v[GD_FOOT_VALUES],
                        unsigned wire);
/* The undecided frames of the contacts lp decided with the frame about to
 * be pushed (gait_dyn_live_plates_backfill: ages from it) given to their
 * foot in the history, unless the sender's FootForce holds it there. */
void gd_force_hist_backfill(gd_force_hist *h, const gait_dyn_live_backfill *bf, const double up[3]);
/* A frame's forces from the wire (unit_scale: metres per length unit)
 * into out, as they are. */
void gd_frame_forces_from_wire(const gait_v1_Frame *f, double unit_scale,
                               double out[GD_FRAME_FORCE_VALUES]);
/* A frame's forces per foot: its plates (in) given to the feet by lp (the
 * stream's state, the worker's; kf the frame's joints in metres, up the
 * lab's up axis), the FootForces over them; *wire the feet a FootForce
 * holds; bf (or NULL) what the contacts decided now had before. */
void gd_foot_values(const double in[GD_FRAME_FORCE_VALUES], const gait_kin_frame *kf,
                    const double up[3], gait_dyn_live_plates *lp, double out[GD_FOOT_VALUES],
                    unsigned *wire, gait_dyn_live_backfill *bf);
/* The stride's forces per foot at its samples (gait_dyn_stride_work_solve's
 * grf: GAIT_STRIDE_MAX_RAW x 2 x 3) from the frames of h nearest each
 * sample's time (within half a frame); the number of samples with a
 * force (0: grf all NaN). */
size_t gd_force_hist_stride(const gd_force_hist *h, const gait_stride *st, double *grf);

/* What a StreamInfo says about the walker's body (copied, no pointers). */
typedef struct gd_body_hints {
    int model;            /* links of StreamInfo.model: 5, 7 or 9 */
    double height_m;      /* 0: unknown (then from the stride's legs and trunk) */
    double body_mass_kg;  /* 0: unknown (then a nominal 70 kg) */
    int prosthetic_side;  /* -1 none, 0 left, 1 right */
    unsigned n_segments;
    struct {
        int link;                   /* 0 thigh, 1 shank, 2 foot, 3 toes */
        double length_m;
        gait_dyn_segment seg;
    } segment[4];
} gd_body_hints;

/* From a StreamInfo the checks accepted (validate.c). */
void gd_body_hints_from_info(const gait_v1_StreamInfo *si, gd_body_hints *h);

/* The body of one stride: Dempster and Winter's table scaled to the
 * stature (h, else the stride's legs and trunk) and the body mass (h, else
 * 70 kg), the prosthetic segments in place of the table's on their side
 * (TOES joins the FOOT given with it: the 7-link foot runs to the toe tip;
 * without a FOOT it is not used). *prosthesis: whether a segment was
 * replaced. GAIT_ENODATA when the stature is not known. */
int gd_kinetics_body(const gd_body_hints *h, const gait_stride *st, gait_dyn_body *body,
                     int *prosthesis, gait_error *err);

/* The body of the stride's model fit (refine.c): StreamInfo.model (9
 * links fit as 7, the prosthetic foot and toes as one foot, as the
 * kinetics merge them), the body mass when the fit takes it (10..400 kg,
 * else its nominal 70), the prosthetic segments. */
void gd_fit_body(const gd_body_hints *h, gait_fit_body *b);

/* k unknown: every figure NaN, measured 0, no prosthesis. */
void gd_kinetics_nan(gait_v1_StrideKinetics *k);

/* k from the stride's own inverse dynamics (w: the worker's) with the
 * forces measured per foot at its samples (grf as
 * gait_dyn_stride_work_solve's, or NULL: every force estimated); every
 * figure NaN when it fails (the error says why). No allocation. */
int gd_kinetics_fill(gait_dyn_stride_work *w, const gd_body_hints *h, const gait_stride *st,
                     const double *grf, gait_v1_StrideKinetics *k, gait_error *err);

#endif
