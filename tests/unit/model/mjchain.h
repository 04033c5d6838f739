/* Test helper: the same planar chain as a gait_model_spec, written as MJCF
 * for MuJoCo, built from the spec alone (not from the model's internal
 * tree), so that MuJoCo is an independent oracle.
 *
 * MuJoCo frame: the model's world plane is MuJoCo's x-y plane, gravity
 * along -y, every hinge about +z (counter-clockwise seen from +z = seen
 * from the subject's right). Joint angles in MuJoCo are relative to the
 * parent body; the model's are absolute: z = J q. */
#ifndef GAIT_TEST_MJCHAIN_H
#define GAIT_TEST_MJCHAIN_H

#include <stddef.h>

#include "gait/model.h"

typedef struct mjchain {
    int nq;                      /* = model nq = MuJoCo nv */
    int nseg;
    int body_seg[GAIT_MODEL_MAX_SEG]; /* segment of MuJoCo body k + 1 */
    /* z = J q: J is nq x nq, row-major, rows = model coordinates, columns =
     * MuJoCo dofs. */
    double J[GAIT_MODEL_MAX_NQ * GAIT_MODEL_MAX_NQ];
} mjchain;

/* Write the MJCF of spec into buf (cap bytes) and fill ch. Returns 0, or -1
 * when buf is too small. */
int mjchain_xml(const gait_model_spec *spec, char *buf, size_t cap, mjchain *ch);
/* Write buf to a fresh temporary file; path (cap >= 64) receives its name. */
int mjchain_write_temp(const char *xml, char *path, size_t cap);

/* B_rel = J^T B_abs J (n x n), h_rel = J^T h_abs, q' = J^-1 z' (J is unit
 * lower-triangular in tree order; solved generally here). */
void mjchain_to_rel_matrix(const mjchain *ch, const double *Babs, double *Brel);
void mjchain_to_rel_vector(const mjchain *ch, const double *habs, double *hrel);
void mjchain_abs_to_rel_coords(const mjchain *ch, const double *zabs, double *qrel);

#endif
