/* gaitd refiner: the second revision of a stride's IdentifyResult.
 *
 * A worker publishes the kinematic result of a stride at once (revision 0,
 * final = false when refinement is on) and hands the stride to the refiner:
 * one low-priority thread that fits the subject-specific 7-link model to it
 * by MPC-driven simulation (core gait/fit.h, ~0.1-0.5 s a stride) and
 * publishes revision 1 of the same (stream_id, stride_index) instance with
 * refined = true and the fit's figures. The fit runs off the worker pool so
 * that it never delays the kinematic results of any stream.
 *
 * The queue is bounded (refine_queue slots, allocated once): when it is
 * full, the oldest waiting stride is published final without refinement
 * and counted (refine_dropped); at shutdown the waiting ones likewise. */
#ifndef GAITD_REFINE_H
#define GAITD_REFINE_H

#include <stdint.h>

#include "gait/kin.h"
#include "gait.h"

struct gd_daemon;
typedef struct gd_refiner gd_refiner;

int gd_refiner_start(struct gd_daemon *d, gd_refiner **out);
/* Copy a stride and its revision-0 result (candidates and deviations too)
 * into the queue. Never blocks on the fit. */
void gd_refiner_submit(gd_refiner *r, const gait_stride *st, const gait_v1_IdentifyResult *rev0,
                       double body_mass_kg);
/* Finish the fit in progress (or give up at deadline_ns), publish the
 * waiting strides unrefined, join. 0, or GAIT_ESTATE when the thread still
 * runs at the deadline (then r stays allocated). */
int gd_refiner_stop(gd_refiner *r, int64_t deadline_ns);
void gd_refiner_free(gd_refiner *r);
unsigned long long gd_refiner_refined(const gd_refiner *r);
unsigned long long gd_refiner_dropped(const gd_refiner *r);

#endif
