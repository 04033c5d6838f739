/* Exact segment kinematics of a body-model state (gait/model.h), for the
 * dyn tests: points, segment COM accelerations from z, z', z'' by
 *   a_P = a_ref + alpha perp(P - ref) - omega^2 (P - ref)
 * along the chain, link states for gait_dyn_chain and the whole-body load
 * F = sum m (a - g), M0 = sum [I alpha + c x m (a - g)]. */
#ifndef GAIT_TEST_DYN_EXACT_H
#define GAIT_TEST_DYN_EXACT_H

#include "gait/invdyn.h"
#include "gait/model.h"

typedef struct exact {
    double pts[GAIT_PT_COUNT][2];
    double acom[GAIT_MODEL_MAX_SEG][2]; /* segment COM accelerations */
} exact;

extern const int exact_leg_seg[2][4];
extern const int exact_leg_pt[2][5];

/* 0 on success (points from gait_model_points). */
int exact_state(const gait_model *m, gait_model_data *d, const double *z, const double *zd,
                const double *zdd, exact *e);
/* Link states of model leg L (0 = leg 1) with nl links. */
void exact_leg_states(size_t nl, const exact *e, const double *zd, const double *zdd, int L,
                      gait_dyn_link_state *st);
void exact_whole_body_load(const gait_model_spec *sp, size_t nseg, const exact *e,
                           const double *zdd, double ext[3]);

#endif
