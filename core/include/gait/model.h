/* gaitid core: planar (sagittal) multi-link body model, 5, 7 and 9 links.
 *
 * After Ovchinnikov, Minh, Kovalenko, "Modeling human gait based on model
 * predictive control" (5- and 7-link models, Lagrange equations (5)) and the
 * 9-link chain of "Investigation of amputee walking on the above-knee
 * prosthesis" (trunk, and per leg thigh, shank, foot, toes).
 *
 * Equations of motion, in the paper's symbols:
 *
 *     B(z) z'' + g A f1(z) + D(z) f2(z') = C w  (+ Q_ext)
 *
 * B(z) the mass matrix, g A f1(z) the gravity terms (dV/dz), D(z) f2(z') the
 * Coriolis and centrifugal terms (with absolute angles they are purely
 * centrifugal: f2(z') holds the squared angular velocities), C the constant
 * input map, w = u the inputs (joint torques, optional ground torque) and
 * Q_ext the generalised forces of external point forces.
 *
 * Frames and signs
 * ----------------
 * World: x along the progression, y up, gravity -g y; the third axis points
 * to the subject's right, so an angle is positive counter-clockwise as seen
 * from the subject's right side (a forward swing of a hanging thigh is
 * positive).
 *
 * Generalised coordinates z: the absolute angle of every segment from its
 * reference direction, index = gait_segment:
 *     z = [phi, alpha1, alpha2, beta1, beta2, gamma1, gamma2, delta1, delta2]
 *     (trunk, thighs, shanks, feet (7, 9 links), toes (9 links))
 * then, in the floating configuration only, the root (hip) position x, y in
 * metres: z[nseg], z[nseg + 1]. Leg 1 is the stance leg in single support.
 * Reference directions (angle 0):
 *   trunk (HAT, head-arms-trunk as one link): from the hip straight up;
 *   thigh, shank: from the proximal joint straight down (hip->knee,
 *                 knee->ankle), i.e. the paper's "slope from the vertical";
 *   foot, toes:   heel->toe line horizontal, pointing forward (+x); a
 *                 positive angle lifts the toes.
 * A segment's local frame: origin at its anatomical proximal joint (hip for
 * trunk and thighs, knee, ankle, metatarsophalangeal joint MTP for toes),
 * first axis along the reference direction rotated with the segment, second
 * axis the first rotated +90 degrees. For trunk, thigh, shank and toes the
 * distal point is (length, 0). For a foot, heel = heel[0..1] (local, m) and
 * the distal point (toe tip with 7 links, MTP with 9 links) is heel + (length,
 * 0): the sole line is parallel to the first axis.
 *
 * Topology: the hip is one point shared by trunk and both thighs.
 * Contact configurations:
 *   GAIT_CONTACT_PINNED: single support. The stance (leg 1) ankle (5 links)
 *     or a point of the stance foot's sole (7, 9 links: heel + fraction *
 *     length along the sole, spec.contact_fraction) is a hinge fixed at
 *     spec.ground; nq = nseg.
 *   GAIT_CONTACT_FLOATING: root = hip point, x and y free; nq = nseg + 2.
 *
 * Inputs u (Q = C u), in this order, entries present for the variant only:
 *   hip1, hip2, knee1, knee2, ankle1, ankle2 (7, 9), mtp1, mtp2 (9),
 *   then in the pinned configuration with spec.contact_torque_input = 1 the
 *   ground torque P2 on the stance segment (stance shank for 5 links, stance
 *   foot otherwise).
 * A joint torque acts +u on the distal segment (thigh, shank, foot, toes)
 * and -u on the proximal one (trunk, thigh, shank, foot): C has entries 0,
 * +1, -1; root rows are zero. nu = nseg - 1 (+1 with the ground torque).
 * Clinical reading: joint angles are differences of absolute angles,
 * hip flexion = alpha_i - phi, knee flexion = alpha_i - beta_i, ankle
 * dorsiflexion = gamma_i - beta_i, MTP (toe) extension = delta_i - gamma_i.
 * A positive torque turns the distal segment counter-clockwise relative to
 * the proximal one: positive hip = flexor moment, positive knee = extensor
 * moment, positive ankle = dorsiflexor moment, positive MTP = toe extensor.
 *
 * External forces: a point force on a segment, applied at a world point
 * (taken as the material point of the segment that is there in the current
 * configuration), plus a free moment. For linearisation the force and
 * moment are constant in the world frame and the point moves with the
 * segment.
 *
 * Thread safety: a gait_model is immutable after creation and may be shared;
 * a gait_model_data is per thread/stream. Nothing allocates after creation.
 */
#ifndef GAIT_MODEL_H
#define GAIT_MODEL_H

#include <stddef.h>

#include "gait/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GAIT_MODEL_MAX_SEG   9
#define GAIT_MODEL_MAX_NQ    (GAIT_MODEL_MAX_SEG + 2)
#define GAIT_MODEL_MAX_JOINT (GAIT_MODEL_MAX_SEG - 1)
#define GAIT_MODEL_MAX_NU    (GAIT_MODEL_MAX_JOINT + 1)
#define GAIT_MODEL_MAX_FORCES 16
#define GAIT_MODEL_MAX_CONTACTS 2

typedef enum gait_model_variant {
    GAIT_MODEL_5LINK = 5,
    GAIT_MODEL_7LINK = 7,
    GAIT_MODEL_9LINK = 9
} gait_model_variant;

typedef enum gait_model_contact {
    GAIT_CONTACT_PINNED = 0,   /* single support, stance contact hinged to ground */
    GAIT_CONTACT_FLOATING = 1  /* hip x, y free */
} gait_model_contact;

/* Segment indices = index of its angle in z. Leg 1 = stance leg. */
typedef enum gait_segment {
    GAIT_SEG_TRUNK = 0,
    GAIT_SEG_THIGH1 = 1,
    GAIT_SEG_THIGH2 = 2,
    GAIT_SEG_SHANK1 = 3,
    GAIT_SEG_SHANK2 = 4,
    GAIT_SEG_FOOT1 = 5,
    GAIT_SEG_FOOT2 = 6,
    GAIT_SEG_TOE1 = 7,
    GAIT_SEG_TOE2 = 8
} gait_segment;

/* Joint indices (= input index for the joint torques). Joint j connects
 * segment j + 1 (distal) to its proximal neighbour. */
typedef enum gait_joint {
    GAIT_JOINT_HIP1 = 0,
    GAIT_JOINT_HIP2 = 1,
    GAIT_JOINT_KNEE1 = 2,
    GAIT_JOINT_KNEE2 = 3,
    GAIT_JOINT_ANKLE1 = 4,
    GAIT_JOINT_ANKLE2 = 5,
    GAIT_JOINT_MTP1 = 6,
    GAIT_JOINT_MTP2 = 7
} gait_joint;

/* Named points (gait_model_points). Absent ones (feet with 5 links, ...)
 * are NaN. */
typedef enum gait_model_point {
    GAIT_PT_HIP = 0,
    GAIT_PT_TRUNK_TOP,
    GAIT_PT_KNEE1, GAIT_PT_KNEE2,
    GAIT_PT_ANKLE1, GAIT_PT_ANKLE2,
    GAIT_PT_HEEL1, GAIT_PT_HEEL2,
    GAIT_PT_MTP1, GAIT_PT_MTP2,     /* 9 links only */
    GAIT_PT_TOE1, GAIT_PT_TOE2,     /* toe tip, 7 and 9 links */
    GAIT_PT_CONTACT,                /* pinned: the stance contact point */
    GAIT_PT_COM,                    /* whole-body centre of mass */
    GAIT_PT_SEG_COM0,               /* + segment index: segment COMs */
    GAIT_PT_COUNT = GAIT_PT_SEG_COM0 + GAIT_MODEL_MAX_SEG
} gait_model_point;

/* Body-segment parameter tables for gait_model_spec_default. */
typedef enum gait_bsp_table {
    GAIT_BSP_DELEVA_MALE = 0,    /* de Leva 1996, J Biomech 29:1223, male */
    GAIT_BSP_DELEVA_FEMALE = 1,  /* de Leva 1996, female */
    GAIT_BSP_DEMPSTER_WINTER = 2 /* Dempster via Winter, Biomechanics and Motor
                                    Control of Human Movement, Table 4.1 */
} gait_bsp_table;

/* Parameters of one rigid segment, local frame as described above. */
typedef struct gait_segment_params {
    double mass;     /* kg, > 0 */
    double length;   /* m, > 0: proximal joint to distal point (feet: along the sole) */
    double com[2];   /* centre of mass in the local frame, m */
    double inertia;  /* moment of inertia about the COM, sagittal plane, kg m^2, >= 0 */
    double heel[2];  /* feet only: heel in the local frame (ankle origin), m */
} gait_segment_params;

/* Everything that defines a model. Fill with gait_model_spec_default, then
 * override freely (e.g. spec.seg[GAIT_SEG_SHANK2] for a prosthetic side). */
typedef struct gait_model_spec {
    gait_model_variant variant;
    gait_model_contact contact;
    int contact_torque_input;  /* pinned: 1 = ground torque P2 is the last input */
    double contact_fraction;   /* pinned 7/9: 0 = heel, 1 = distal end of the sole */
    double ground[2];          /* pinned: world position of the contact point, m */
    double gravity;            /* m/s^2, >= 0 (9.81) */
    gait_segment_params seg[GAIT_MODEL_MAX_SEG]; /* by gait_segment; unused ones ignored */
} gait_model_spec;

/* Point force on a segment (ground reaction force on a foot, ...). */
typedef struct gait_model_force {
    int segment;        /* gait_segment present in the variant */
    double point[2];    /* world point of application, m */
    double force[2];    /* world force on the segment, N */
    double moment;      /* free moment on the segment, N m, counter-clockwise */
} gait_model_force;

/* Inverse dynamics output (gait_model_inverse). */
typedef struct gait_model_id {
    /* Generalised forces the motion needs beyond gravity, Coriolis and the
     * external forces: Q = B z'' + g A f1 + D f2 - Q_ext (nq entries). */
    double Q[GAIT_MODEL_MAX_NQ];
    /* Newton-Euler joint torques, same signs and order as the inputs (njoint). */
    double torque[GAIT_MODEL_MAX_JOINT];
    /* Joint reaction forces on the distal segment from the proximal one,
     * world frame, N (njoint x 2). */
    double reaction[GAIT_MODEL_MAX_JOINT][2];
    /* Pinned: ground force on the stance segment at the contact (N) and the
     * ground torque P2 (N m). Floating: residual force and moment on the
     * trunk at the hip that the motion and external forces leave
     * unexplained (zero for consistent data). */
    double root_force[2];
    double root_moment;
    /* Inputs u (nu entries) reproducing Q: joint torques, then P2 when it is
     * an input. */
    double u[GAIT_MODEL_MAX_NU];
} gait_model_id;

typedef struct gait_model gait_model;
typedef struct gait_model_data gait_model_data;

/* --- parameters ------------------------------------------------------- */

/* Fill spec for a subject of height_m and mass_kg from table (segment
 * lengths from height, masses, COM and radii of gyration from the table),
 * HAT as one link, both sides equal, contact_fraction 0.5 (7/9 links),
 * contact_torque_input 1, ground (0, 0), gravity 9.81. With 5 links the
 * foot mass is lumped at the ankle into the shank (parallel-axis theorem),
 * so the total mass is always mass_kg. Foot geometry (heel 0.2 foot
 * lengths behind the ankle, ankle 0.039 H above the sole) and, for 9
 * links, the toe split (MTP at 0.75 of the foot length, toes 15 % of the
 * foot mass) are documented assumptions; sources in core/src/model/bsp.c.
 * Segment and point positions: hip height at z = 0 is thigh + shank
 * length (+ ankle height with feet). */
int gait_model_spec_default(gait_model_spec *spec, gait_model_variant variant,
                            gait_model_contact contact, gait_bsp_table table,
                            double height_m, double mass_kg, gait_error *err);

/* A point mass at a segment's distal point (length, 0) lumped into it
 * (a 5-link shank taking its foot at the ankle), along the first axis:
 *   m' = m + m_p,  c' = (m c + m_p L) / m',
 *   I' = I + m (c - c')^2 + m_p (L - c')^2. */
void gait_model_segment_lump_distal(gait_segment_params *p, double mass);

/* --- lifecycle -------------------------------------------------------- */

/* Validate spec (variant, contact, masses and lengths > 0, inertias >= 0,
 * all finite) and build the model. */
int gait_model_create(const gait_model_spec *spec, gait_model **out, gait_error *err);
void gait_model_free(gait_model *m);
/* Per-stream scratch for m; all the dynamics calls below need one. */
int gait_model_data_create(const gait_model *m, gait_model_data **out, gait_error *err);
void gait_model_data_free(gait_model_data *d);

/* --- queries ---------------------------------------------------------- */

size_t gait_model_nseg(const gait_model *m);   /* 5, 7, 9 */
size_t gait_model_nq(const gait_model *m);     /* nseg, or nseg + 2 floating */
size_t gait_model_njoint(const gait_model *m); /* nseg - 1 */
size_t gait_model_nu(const gait_model *m);     /* njoint (+1 ground torque) */
gait_model_variant gait_model_get_variant(const gait_model *m);
gait_model_contact gait_model_get_contact(const gait_model *m);
const gait_model_spec *gait_model_get_spec(const gait_model *m);
double gait_model_total_mass(const gait_model *m);
/* Static names: "trunk", "thigh1", ...; "hip1", ...; "hip", "knee1", ...;
 * "?" when out of range. */
const char *gait_segment_name(int seg);
const char *gait_joint_name(int joint);
const char *gait_model_point_name(int point);
/* Segment index from its name ("shank2", case-insensitive), or
 * GAIT_ENOTFOUND. */
int gait_segment_index(const char *name);
/* Input map C (nq x nu, row-major): Q = C u. */
void gait_model_input_map(const gait_model *m, double *C);

/* --- kinematics ------------------------------------------------------- */

/* All named points (GAIT_PT_COUNT x 2, world, m) for configuration z. */
int gait_model_points(const gait_model *m, gait_model_data *d, const double *z,
                      double pts[][2], gait_error *err);
/* World position of a local point of a segment. */
int gait_model_segment_point(const gait_model *m, gait_model_data *d, const double *z,
                             int seg, const double local[2], double out[2], gait_error *err);
/* Jacobian (2 x nq, row-major) of the material point of seg that is at the
 * world point p in configuration z: p' = J z'. */
int gait_model_point_jacobian(const gait_model *m, gait_model_data *d, const double *z,
                              int seg, const double p[2], double *J, gait_error *err);
/* Acceleration of the material point of seg at world point p:
 * p'' = J z'' + J' z'. zdd may be NULL (= 0), giving the velocity-product
 * term J' z' (for contact constraints, e.g. a second foot on the ground). */
int gait_model_point_acc(const gait_model *m, gait_model_data *d, const double *z,
                         const double *zd, const double *zdd, int seg, const double p[2],
                         double acc[2], gait_error *err);
/* Whole-body COM position and velocity (vel may be NULL, zd then unused). */
int gait_model_com(const gait_model *m, gait_model_data *d, const double *z,
                   const double *zd, double pos[2], double vel[2], gait_error *err);

/* --- dynamics (all allocation-free; outputs untouched on failure) ----- */

/* Kinetic T = 1/2 z'^T B z' and potential V = g sum m_i y_i (y = 0 ground). */
int gait_model_energy(const gait_model *m, gait_model_data *d, const double *z,
                      const double *zd, double *T, double *V, gait_error *err);
/* B(z), nq x nq row-major, symmetric positive definite. */
int gait_model_mass_matrix(const gait_model *m, gait_model_data *d, const double *z,
                           double *B, gait_error *err);
/* D(z) f2(z'): Coriolis and centrifugal generalised forces (nq). */
int gait_model_coriolis(const gait_model *m, gait_model_data *d, const double *z,
                        const double *zd, double *c, gait_error *err);
/* g A f1(z) = dV/dz (nq). */
int gait_model_gravity(const gait_model *m, gait_model_data *d, const double *z,
                       double *g, gait_error *err);
/* h = D(z) f2(z') + g A f1(z) (nq); MuJoCo's qfrc_bias. */
int gait_model_bias(const gait_model *m, gait_model_data *d, const double *z,
                    const double *zd, double *h, gait_error *err);
/* Generalised forces of external forces (nq); f may be NULL when nf = 0. */
int gait_model_external(const gait_model *m, gait_model_data *d, const double *z,
                        const gait_model_force *f, size_t nf, double *Q, gait_error *err);
/* Forward dynamics: z'' = B^-1 (C u + Q_ext - h). u (nu) may be NULL = 0;
 * nf <= GAIT_MODEL_MAX_FORCES. */
int gait_model_forward(const gait_model *m, gait_model_data *d, const double *z,
                       const double *zd, const double *u, const gait_model_force *f,
                       size_t nf, double *zdd, gait_error *err);
/* Inverse dynamics by a Newton-Euler recursion from the free ends to the
 * root: joint torques, joint reactions, root wrench, Q and u. */
int gait_model_inverse(const gait_model *m, gait_model_data *d, const double *z,
                       const double *zd, const double *zdd, const gait_model_force *f,
                       size_t nf, gait_model_id *out, gait_error *err);
/* Analytic linearisation of the forward dynamics about (z, z', u, f):
 * A (nq x 2nq, row-major) = d z'' / d(z, z'), Bu (nq x nu) = d z'' / du.
 * Either output may be NULL. zdd (nq, may be NULL) receives z''. */
int gait_model_linearize(const gait_model *m, gait_model_data *d, const double *z,
                         const double *zd, const double *u, const gait_model_force *f,
                         size_t nf, double *A, double *Bu, double *zdd, gait_error *err);

/* Rigid plastic impact (heel strike): nc (1..GAIT_MODEL_MAX_CONTACTS)
 * contact points, each the material point of segment seg[k] at world point
 * p[k], stick from the impact on; z does not change. Solves
 *   B (z'+ - z'-) = J^T Lambda,  J z'+ = 0
 * for the post-impact velocities zd_plus (nq) and, when impulse is not
 * NULL, the ground impulses Lambda (2 nc: x, y per contact, N s). Use the
 * floating configuration for a heel strike with the old stance foot free
 * (the pinned one keeps its pin as an extra implicit contact).
 * GAIT_ESINGULAR when the contacts are not independent. */
int gait_model_impact(const gait_model *m, gait_model_data *d, const double *z,
                      const double *zd_minus, const int *seg, const double (*p)[2], size_t nc,
                      double *zd_plus, double *impulse, gait_error *err);

/* A point held on the ground: the material point local (segment frame) of
 * segment, held at the world point anchor. */
typedef struct gait_model_contact_point {
    int segment;
    double local[2];
    double anchor[2];
} gait_model_contact_point;

/* Forward dynamics with nc (1..GAIT_MODEL_MAX_CONTACTS) points held, e.g.
 * both feet in double support on the floating configuration (a closed
 * chain): B z'' = C u - h + J^T lambda with the constraint acceleration
 * J z'' = -J' z' - 2 w e' - w^2 e (e: the points' distance from their
 * anchors; w >= 0 rad/s, Baumgarte's stabilisation, 0 = exact). zdd (nq);
 * lambda (2 nc, may be NULL): ground forces on the body, world x, y, N. */
int gait_model_forward_contact(const gait_model *m, gait_model_data *d, const double *z,
                               const double *zd, const double *u,
                               const gait_model_contact_point *c, size_t nc, double w,
                               double *zdd, double *lambda, gait_error *err);

#ifdef __cplusplus
}
#endif

#endif
