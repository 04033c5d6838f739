/* Internal to core/src/fit: the stride fit's workspace and the parts of
 * its least-squares problem the walk's fit (fit_walk.c) builds on. */
#ifndef GAIT_FIT_INTERNAL_H
#define GAIT_FIT_INTERNAL_H

#include <math.h>
#include <stddef.h>

#include "gait/fit.h"
#include "gait/kin.h"
#include "gait/model.h"
#include "gait/sim.h"

#define NQ 7
#define NPT GAIT_SIM_PT_COUNT
#define NP GAIT_FIT_N_PARAMS
#define ROWS_PER_SAMPLE (NQ + 2 * NPT)
#define DEG (M_PI / 180.0)

typedef struct fit_step {
    gait_side stance, swing;
    double phi0, phi1;     /* stride fractions of the single-support phase */
    double t0, D;          /* start (s from the stride's start) and duration */
    size_t n;              /* control samples compared: k / control_hz <= D */
    double z0[NQ], zd0[NQ], zT[NQ];
    double zM[3][NQ];      /* observed poses inside single support (keyframes) */
    double *ang;           /* n x NQ observed angles, rad (NaN: no row) */
    double *pos;           /* n x NPT x 2 observed positions, m (NaN: no row) */
    size_t row0;           /* first row in the residual vector */
    size_t n_ang, n_pos;   /* valid rows */
    int ref_velocity;      /* 1: start at the reference's rates (observed ones diverged) */
} fit_step;

struct gait_fit {
    gait_fit_options o;
    /* for the strides loaded from now on (gait_fit_set_body unloads, so it
     * is also the loaded stride's): variant 5 or 7; a prosthetic_mask makes
     * the legs differ, a model per step */
    gait_fit_body body;
    int loaded;
    gait_model_spec base;
    gait_stride *stride;   /* copy of the loaded stride (for _predict) */
    gait_stride *pred;     /* _predict's scratch: out stays untouched on failure */
    fit_step st[2];
    unsigned flags;
    double lengths[4], leg_m;
    size_t n_max;          /* sample capacity per step */
    double *obs_mem, *scratch;
    /* the model and MPC of the current shared parameters (theta 0..3):
     * one, or with asym one per step (slot k: leg 1 = step k's stance);
     * m, sim: the slot of the step being simulated */
    gait_model *ms[2];
    gait_sim *sims[2];
    double cache[2][4];
    int cache_valid[2];
    gait_model *m;
    gait_sim *sim;
    /* the simulation's control rate over options.control_hz (1, or the
     * fine rate's factor for the loaded stride); the compared samples stay
     * those of control_hz: rows, weights and J are the same at any rate */
    int mult;
    size_t n_sims, n_failed;
    /* least squares */
    size_t rows;           /* data rows (fixed layout) + NP prior rows */
    double *r, *rt, *rp, *J;
};


/* Priors and bounds of parameter i (gait/fit.h); whether f fits it. */
int fit_is_free(const gait_fit *f, size_t i);
double fit_prior_mean(const gait_fit *f, size_t i);
double fit_prior_sd(const gait_fit *f, size_t i);
void fit_bounds(size_t i, double *lo, double *hi);
/* 1/2 |r|^2 over n rows */
double fit_half_sq(size_t n, const double *r);
/* The loaded stride's residuals at theta into r (f->rows: both steps'
 * data rows, then the NP prior rows); -1 when a simulation failed. */
int fit_eval_all(gait_fit *f, const double *theta, double *r);
/* Forward-difference Jacobian into f->J (column-major, f->rows each) of
 * the np parameters idx at theta, r its residuals there. */
void fit_jacobian(gait_fit *f, const double *theta, const double *r, const size_t *idx, size_t np);
/* RMS of the data rows of r in degrees and cm; per model angle. */
void fit_rms_of(const gait_fit *f, const double *r, double *ang_deg, double *pos_cm);
void fit_rms_by_angle(const gait_fit *f, const double *r, double *out);
/* The residuals' serial correlation (fit.c): the lag-1 sums of f's data
 * rows r added to *sxy, *sxx (a walk pools its strides'), and tau of such
 * sums. */
void fit_tau_sums(const gait_fit *f, const double *r, double *sxy, double *sxx);
double fit_tau_of(double sxy, double sxx);
/* The physical reading of theta (masses, lengths, step times) into res. */
void fit_fill_physical(const gait_fit *f, const double *theta, gait_fit_result *res);
/* options.cancelled, polled */
int fit_cancel_poll(const gait_fit *f);

#endif
