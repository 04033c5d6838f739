/* Internal helpers shared by the dyn sources. */
#ifndef GAIT_DYN_INTERNAL_H
#define GAIT_DYN_INTERNAL_H

#include <stddef.h>

#include "gait/invdyn.h"

/* Centre of mass of a link defined on its proximal and distal points:
 * c = p + com_long (d - p) + com_perp perp(d - p), perp = +90 degrees. */
void dyn_link_com(const gait_dyn_segment *s, const double p[2], const double d[2], double c[2]);
/* Point indices (GAIT_DYN_PT_*) of the proximal and distal ends of link i
 * of a leg with n links. */
void dyn_link_points(size_t n, size_t i, int *p, int *d);

struct gait_stride;

/* Motion of one stride (gait_dyn_stride_work): m's arrays preallocated
 * for GAIT_STRIDE_MAX_RAW frames with contact; the trunk in trunk_store
 * (m->trunk_xy NULL for a lower-body set: no neck in any sample), the
 * pelvis axis in axis_store (pelvis_axis_xy NULL when the stride has
 * none); *com_shift gets S. No allocation. */
int dyn_motion_from_stride(const struct gait_stride *st, gait_dyn_motion *m, double *trunk_store,
                           double *axis_store, double *com_shift, gait_error *err);

/* gait_dyn_stride with caller scratch: buf holds 11 (f1 - f0 + 1) doubles
 * (NULL: allocated). */
int dyn_stride_summarise(const gait_dyn_result *r, const gait_dyn_body *body, size_t f0,
                         size_t f1, double step_length_m, double com_shift_m, double *buf,
                         gait_dyn_stride_summary *out, gait_error *err);

#endif
