/* gaitd refiner: the second revision of a stride's IdentifyResult.
 *
 * A worker publishes the kinematic result of a stride at once (revision 0,
 * final = false when refinement is on) and hands the stride to the refiner,
 * which fits the subject-specific 7-link model to it by MPC-driven
 * simulation (core gait/fit.h, ~0.1-0.5 s a stride) and publishes revision
 * 1 of the same (stream_id, stride_index) instance with refined = true and
 * the fit's figures. The fit runs off the worker pool so that it never
 * delays the kinematic results of any stream: on a fit thread at
 * SCHED_IDLE that only computes (no lock, no DDS), driven by a refine
 * thread at normal priority that owns the queue, decides when a fit may
 * start (the CPU pressure) or must be abandoned (load arrived, gaitd
 * stops), and publishes.
 *
 * The queue is bounded (refine_queue slots, allocated once). A worker
 * reserves a slot before it publishes revision 0: when none is free (the
 * fits fall behind, as they do beyond a few streams: a fit takes 0.1-0.5 s
 * and every stream completes a stride a second) the stride is not queued,
 * its revision 0 is final and it is counted (refine_dropped). Under
 * overload this costs nothing per stride, where evicting the oldest
 * waiting stride cost a second IdentifyResult (its final revision 1) and
 * a copy of the stride. At shutdown the waiting ones are published final
 * without refinement. */
#ifndef GAITD_REFINE_H
#define GAITD_REFINE_H

#include <stdint.h>

#include "gait/fit.h"
#include "gait/kin.h"
#include "gait.h"

struct gd_daemon;
typedef struct gd_refiner gd_refiner;

int gd_refiner_start(struct gd_daemon *d, gd_refiner **out);
/* Reserve a queue slot for a stride about to be published: 1, or 0 when
 * the queue is full or stopping (the stride is then not refined: its
 * revision 0 is final). Never waits for the fit: the queue's lock is held
 * for O(1) work by threads of normal priority only. */
int gd_refiner_reserve(gd_refiner *r);
/* Copy a stride, its revision-0 result (candidates and deviations too)
 * and the body to fit it with (gd_fit_body of the stream's StreamInfo;
 * NULL: the default 7-link body) into the slot reserved for it. Never
 * blocks on the fit. */
void gd_refiner_submit(gd_refiner *r, const gait_stride *st, const gait_v1_IdentifyResult *rev0,
                       const gait_fit_body *body);
/* Strides whose fit has not started refine_max_delay_ms after their
 * revision 0 go out final, unrefined (counted as dropped), from the
 * caller's thread: the daemon's main loop, every 100 ms. While other
 * processes keep the CPUs busy no fit starts (and one that runs is
 * abandoned), and a client waiting for a stride's final result would wait
 * as long. Never waits for the fit thread; nothing to do when
 * refine_max_cpu_pressure is 1 (never shed). Returns the strides shed. */
size_t gd_refiner_shed_late(gd_refiner *r);
/* Cancel the fit in progress, publish it and the waiting strides
 * unrefined, join. 0, or GAIT_ESTATE when the refine thread (it writes
 * results) still runs at deadline_ns; a fit thread that has had no CPU to
 * see the cancel by then is left running (it writes nothing gaitd still
 * needs) and r stays allocated for it. */
int gd_refiner_stop(gd_refiner *r, int64_t deadline_ns);
void gd_refiner_free(gd_refiner *r);
unsigned long long gd_refiner_refined(const gd_refiner *r);
unsigned long long gd_refiner_dropped(const gd_refiner *r);

#endif
