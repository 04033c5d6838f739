/* Contacts of the planar body model with the ground: the rigid plastic
 * impact of a heel strike, and forward dynamics with feet held on the
 * ground (double support: a closed chain).
 *
 * Impact.
 * At a heel strike the new stance foot stops dead in a time too short for
 * the joint torques and gravity to act (impulsive ground force only). With
 * nc contact points k (a material point of segment seg[k] at world point
 * p[k]) that stick from the impact on (Hurmuzlu & Marghitu 1994, Int J
 * Robotics Res 13:82; Grizzle, Abba & Plestan 2001, IEEE TAC 46:51):
 *
 *   B(z) (z'+ - z'-) = J^T Lambda        (impulse-momentum)
 *   J z'+ = 0                            (the contacts stick)
 *
 * with J the 2 nc x nq stacked point Jacobians and Lambda the 2 nc ground
 * impulses (N s, world x and y). Eliminating z'+:
 *
 *   G = J B^-1 J^T,   Lambda = -G^-1 J z'-,   z'+ = z'- + B^-1 J^T Lambda
 *
 * The configuration does not change. Angular momentum about a single
 * contact point is conserved (the impulse acts through it) and kinetic
 * energy can only be lost: both are checked in tests/unit/model.
 *
 * Not a hot loop (once per step); the small solves use base/la.h because
 * they must stay allocation-free like the rest of the model's calls. */
#include <math.h>
#include <string.h>

#include "base/la.h"
#include "gait/model.h"

#define NQ GAIT_MODEL_MAX_NQ
#define NC2 (2 * GAIT_MODEL_MAX_CONTACTS)

/* The contact-space factors both contact problems share: B = L L^T in
 * place, X = B^-1 J^T (nq x nr), G = J X (the inverse inertia the contacts
 * see) factorised in place. what names the caller in the messages. */
static int contact_factor(size_t nq, size_t nr, double *B, const double *J, double *X,
                          double *G, const char *what, gait_error *err)
{
    if (gait_la_chol(nq, B))
        return gait_error_set(err, GAIT_ESINGULAR, "%s: mass matrix not positive definite", what);
    for (size_t i = 0; i < nq; i++)
        for (size_t j = 0; j < nr; j++)
            X[i * nr + j] = J[j * nq + i];
    gait_la_chol_solve_mat(nq, nr, B, X);
    gait_la_gemm(nr, nq, nr, J, X, G);
    if (gait_la_chol(nr, G))
        return gait_error_set(err, GAIT_ESINGULAR,
                              "%s: contacts not independent (J B^-1 J^T singular)", what);
    return GAIT_OK;
}

int gait_model_impact(const gait_model *m, gait_model_data *d, const double *z,
                      const double *zd_minus, const int *seg, const double (*p)[2], size_t nc,
                      double *zd_plus, double *impulse, gait_error *err)
{
    if (!m || !d || !z || !zd_minus || !seg || !p || !zd_plus)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_impact: NULL argument");
    if (nc < 1 || nc > GAIT_MODEL_MAX_CONTACTS)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_impact: %zu contacts (1..%d)", nc,
                              GAIT_MODEL_MAX_CONTACTS);
    size_t nq = gait_model_nq(m), nr = 2 * nc;
    for (size_t i = 0; i < nq; i++)
        if (!isfinite(zd_minus[i]))
            return gait_error_set(err, GAIT_ENONFINITE,
                                  "gait_model_impact: velocity %zu not finite", i);
    double B[NQ * NQ], J[NC2 * NQ], X[NQ * NC2], G[NC2 * NC2], lam[NC2], r[NC2];
    int rc = gait_model_mass_matrix(m, d, z, B, err);
    if (rc)
        return rc;
    for (size_t k = 0; k < nc; k++) {
        rc = gait_model_point_jacobian(m, d, z, seg[k], p[k], J + 2 * k * nq, err);
        if (rc)
            return rc;
    }
    rc = contact_factor(nq, nr, B, J, X, G, "gait_model_impact", err);
    if (rc)
        return rc;
    gait_la_gemv(nr, nq, J, zd_minus, r);
    for (size_t j = 0; j < nr; j++)
        lam[j] = -r[j];
    gait_la_chol_solve(nr, G, lam);
    double out[NQ];
    memcpy(out, zd_minus, nq * sizeof *out);
    gait_la_gemv_acc(nq, nr, 1.0, X, lam, out);
    for (size_t i = 0; i < nq; i++)
        if (!isfinite(out[i]))
            return gait_error_set(err, GAIT_ENONFINITE, "gait_model_impact: no finite solution");
    memcpy(zd_plus, out, nq * sizeof *out);
    if (impulse)
        memcpy(impulse, lam, nr * sizeof *lam);
    return GAIT_OK;
}

/* Forward dynamics with nc points held (double support). Each contact k is
 * the material point c[k].local of segment c[k].segment, held at the world
 * point c[k].anchor by a force lambda_k:
 *
 *   B z'' = C u - h + J^T lambda
 *   J z'' = -J' z' - 2 w e' - w^2 e,    e = p(z) - anchor, e' = J z'
 *
 * (the second line: the holonomic constraint p(z) = anchor differentiated
 * twice, with Baumgarte's stabilisation at w rad/s against the drift of a
 * numerical integration; w = 0 gives the exact constraint acceleration).
 * With y = B^-1 (C u - h), X = B^-1 J^T, G = J X:
 *
 *   lambda = G^-1 (r - J y),   z'' = y + X lambda
 *
 * lambda are the ground forces on the body (world x, y; N): a contact
 * that pulls (lambda_y < 0) is the caller's to release. */
int gait_model_forward_contact(const gait_model *m, gait_model_data *d, const double *z,
                               const double *zd, const double *u,
                               const gait_model_contact_point *c, size_t nc, double w,
                               double *zdd, double *lambda, gait_error *err)
{
    if (!m || !d || !z || !zd || !c || !zdd)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_forward_contact: NULL argument");
    if (nc < 1 || nc > GAIT_MODEL_MAX_CONTACTS || !(w >= 0) || !isfinite(w))
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_forward_contact: %zu contacts (1..%d), w = %g", nc,
                              GAIT_MODEL_MAX_CONTACTS, w);
    size_t nq = gait_model_nq(m), nu = gait_model_nu(m), nr = 2 * nc;
    double B[NQ * NQ], h[NQ], Cm[NQ * GAIT_MODEL_MAX_NU], y[NQ], J[NC2 * NQ], X[NQ * NC2];
    double G[NC2 * NC2], r[NC2], lam[NC2];
    int rc = gait_model_mass_matrix(m, d, z, B, err);
    if (!rc)
        rc = gait_model_bias(m, d, z, zd, h, err);
    if (rc)
        return rc;
    if (u) {
        for (size_t j = 0; j < nu; j++)
            if (!isfinite(u[j]))
                return gait_error_set(err, GAIT_ENONFINITE,
                                      "gait_model_forward_contact: input %zu not finite", j);
        gait_model_input_map(m, Cm);
        gait_la_gemv(nq, nu, Cm, u, y);
    } else {
        memset(y, 0, nq * sizeof *y);
    }
    for (size_t i = 0; i < nq; i++)
        y[i] -= h[i];
    for (size_t k = 0; k < nc; k++) {
        double p[2], a[2], e[2], ed[2] = { 0, 0 };
        double *Jk = J + 2 * k * nq;
        rc = gait_model_segment_point(m, d, z, c[k].segment, c[k].local, p, err);
        if (!rc)
            rc = gait_model_point_jacobian(m, d, z, c[k].segment, p, Jk, err);
        if (!rc)
            rc = gait_model_point_acc(m, d, z, zd, NULL, c[k].segment, p, a, err);
        if (rc)
            return rc;
        for (size_t i = 0; i < nq; i++) {
            ed[0] += Jk[i] * zd[i];
            ed[1] += Jk[nq + i] * zd[i];
        }
        e[0] = p[0] - c[k].anchor[0];
        e[1] = p[1] - c[k].anchor[1];
        for (int q = 0; q < 2; q++)
            r[2 * k + (size_t)q] = -a[q] - 2.0 * w * ed[q] - w * w * e[q];
    }
    rc = contact_factor(nq, nr, B, J, X, G, "gait_model_forward_contact", err);
    if (rc)
        return rc;
    gait_la_chol_solve(nq, B, y);
    gait_la_gemv(nr, nq, J, y, lam);
    for (size_t j = 0; j < nr; j++)
        lam[j] = r[j] - lam[j];
    gait_la_chol_solve(nr, G, lam);
    gait_la_gemv_acc(nq, nr, 1.0, X, lam, y);
    for (size_t i = 0; i < nq; i++)
        if (!isfinite(y[i]))
            return gait_error_set(err, GAIT_ENONFINITE,
                                  "gait_model_forward_contact: no finite solution");
    memcpy(zdd, y, nq * sizeof *y);
    if (lambda)
        memcpy(lambda, lam, nr * sizeof *lam);
    return GAIT_OK;
}
