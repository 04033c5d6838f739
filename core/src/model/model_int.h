/* Internal layout of gait_model and gait_model_data (core/src/model only).
 *
 * The model is stored as a tree rooted at the ground hinge (pinned) or at
 * the hip (floating). Every vector below is a "zero-pose vector": a local
 * point rotated into the world frame of the pose z = 0, so that in pose z
 * the world vector is R(theta_s) v. With absolute angles the position of a
 * point of segment s is
 *
 *     p = r0 + sum_{k strict ancestor of s} R(theta_k) lev[k -> s] + R(theta_s) (v - entry_s)
 *
 * and every kinetic quantity reduces to constants times cos/sin of angle
 * differences (see dynamics.c).
 */
#ifndef GAIT_MODEL_INT_H
#define GAIT_MODEL_INT_H

#include "gait/model.h"

#define GM_NS GAIT_MODEL_MAX_SEG
#define GM_NQ GAIT_MODEL_MAX_NQ

struct gait_model {
    gait_model_spec spec;
    int nseg, nq, nj, nu;
    int floating;       /* 1: z[nseg], z[nseg + 1] are the hip x, y */
    int has_p2;         /* 1: the ground torque is input nu - 1 */
    int root;           /* segment at the root (hinged to ground or floating) */
    int order[GM_NS];   /* segments, parents before children */
    int parent[GM_NS];  /* tree parent, -1 for the root */
    int reversed[GM_NS];/* 1 when the tree parent is the anatomical distal neighbour */
    int joint_of[GM_NS];/* joint between s and its tree parent, -1 for root */
    int anat_parent[GM_NS]; /* anatomical proximal neighbour, -1 for the trunk */
    /* ancestor-or-self: anc[s][k] = 1 when k is on the path root..s */
    unsigned char anc[GM_NS][GM_NS];
    double entry[GM_NS][2];  /* zero-pose vector of the entry point (from the anatomical origin) */
    double com0[GM_NS][2];   /* zero-pose COM (from the anatomical origin) */
    /* a[s][k]: zero-pose lever of segment k towards the COM of s: for k a
     * strict ancestor, the vector from k's entry to the entry of the next
     * segment on the path; for k = s, COM - entry; else 0. */
    double a[GM_NS][GM_NS][2];
    /* Constants of the mass matrix:
     *   P[i][j] = sum_s m_s a_si . a_sj  (+ I_i on the diagonal)
     *   X[i][j] = sum_s m_s a_si x a_sj  (antisymmetric)
     *   Am[i]   = sum_s m_s a_si */
    double P[GM_NS][GM_NS];
    double X[GM_NS][GM_NS];
    double Am[GM_NS][2];
    double mass[GM_NS];
    double inertia[GM_NS];
    double total_mass;
    double C[GM_NQ][GAIT_MODEL_MAX_NU];
    /* Zero-pose vectors of the named points on their segment (from the
     * anatomical origin); pt_seg = -1 when absent. */
    int pt_seg[GAIT_PT_SEG_COM0];
    double pt0[GAIT_PT_SEG_COM0][2];
};

struct gait_model_data {
    const gait_model *m;
    double c[GM_NS], s[GM_NS];     /* cos, sin of the angles */
    double E[GM_NS][2];            /* world entry points */
    double B[GM_NQ * GM_NQ];
    double L[GM_NQ * GM_NQ];
    double h[GM_NQ];
    double q[GM_NQ];
    double rhs[GM_NQ];
    double dinv[GM_NQ];            /* 1 / D of the L D L^T factor in L (dynamics.c) */
    double G[GM_NQ * GM_NQ];
    double H[GM_NQ * GM_NQ];
};

/* Zero-pose rotation of the local frame of segment s (radians). */
double gm_zero_angle(int seg);
/* Check z (nq) and optionally zd (nq) for finite values. */
int gm_check_state(const gait_model *m, const double *z, const double *zd, const char *fn,
                   gait_error *err);
/* sin x, cos x (below 1 ulp; model.c). */
void gm_sincos(double x, double *sn, double *cs);
/* cos/sin of every angle into d (no entry points). */
void gm_trig(const gait_model *m, gait_model_data *d, const double *z);
/* cos/sin of every angle and the world entry points into d. */
void gm_prepare(const gait_model *m, gait_model_data *d, const double *z);
/* World position of the zero-pose vector v of segment s (after gm_prepare). */
void gm_world_point(const gait_model *m, const gait_model_data *d, int s, const double v[2],
                    double out[2]);
int gm_check_forces(const gait_model *m, const gait_model_force *f, size_t nf, const char *fn,
                    gait_error *err);

#endif
