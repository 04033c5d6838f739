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

#endif
