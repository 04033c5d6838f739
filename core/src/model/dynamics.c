/* Planar body model: mass matrix, bias, forward and inverse dynamics,
 * analytic linearisation.
 *
 *     B(z) z'' + g A f1(z) + D(z) f2(z') = C u + Q_ext
 *
 * With absolute angles th_i and zero-pose levers a_si (model_int.h), the
 * COM of segment s is r_s = r0 + sum_k R(th_k) a_sk, its Jacobian column k
 * is R(th_k) S a_sk (S = +90 degree rotation), and since
 * (R(th_i) S a)^T (R(th_j) S b) = a^T R(th_j - th_i) b:
 *
 *     B_ij = P_ij cos(th_j - th_i) - X_ij sin(th_j - th_i)      (angles)
 *     B_i,r = R(th_i) S A_i,  B_rr = M I2                       (root x, y)
 *     h_i  = -sum_j th_j'^2 [X_ij cos(th_j - th_i) + P_ij sin(th_j - th_i)]
 *            + g (R(th_i) S A_i)_y                              (= D f2 + g A f1)
 *     h_r  = -sum_j th_j'^2 R(th_j) A_j + (0, g M)
 *
 * P_ij = sum_s m_s a_si . a_sj (+ I_i on the diagonal), X_ij = sum_s m_s
 * a_si x a_sj, A_i = sum_s m_s a_si are constants of the model, so the
 * whole mass matrix costs n sincos and n^2/2 multiply-adds.
 */
#include <math.h>
#include <string.h>

#include "model/model_int.h"

/* cos(th_j - th_i) and sin(th_j - th_i) from the cached cos/sin. */
#define CD(d, i, j) ((d)->c[j] * (d)->c[i] + (d)->s[j] * (d)->s[i])
#define SD(d, i, j) ((d)->s[j] * (d)->c[i] - (d)->c[j] * (d)->s[i])

static void trig(const gait_model *m, gait_model_data *d, const double *z)
{
    gm_trig(m, d, z);
}

/* D(z) f2(z') into c (nq). */
static void coriolis(const gait_model *m, const gait_model_data *d, const double *zd, double *c)
{
    int n = m->nseg;
    for (int i = 0; i < n; i++) {
        double acc = 0.0;
        for (int j = 0; j < n; j++) {
            if (j == i)
                continue; /* X_ii = 0, sin 0 = 0 */
            double w2 = zd[j] * zd[j];
            acc -= w2 * (m->X[i][j] * CD(d, i, j) + m->P[i][j] * SD(d, i, j));
        }
        c[i] = acc;
    }
    if (m->floating) {
        double fx = 0.0, fy = 0.0;
        for (int j = 0; j < n; j++) {
            double w2 = zd[j] * zd[j];
            double ax = m->Am[j][0], ay = m->Am[j][1];
            fx -= w2 * (d->c[j] * ax - d->s[j] * ay);
            fy -= w2 * (d->s[j] * ax + d->c[j] * ay);
        }
        c[n] = fx;
        c[n + 1] = fy;
    }
}

/* g A f1(z) = dV/dz into g_out (nq). */
static void gravity(const gait_model *m, const gait_model_data *d, double *g_out)
{
    int n = m->nseg;
    double g = m->spec.gravity;
    for (int i = 0; i < n; i++)
        g_out[i] = g * (d->c[i] * m->Am[i][0] - d->s[i] * m->Am[i][1]);
    if (m->floating) {
        g_out[n] = 0.0;
        g_out[n + 1] = g * m->total_mass;
    }
}

#if defined(__GNUC__)
#define GM_INLINE static inline __attribute__((always_inline))
#else
#define GM_INLINE static inline
#endif
/* complete unrolling of the fixed-size kernels below (n constant at the
 * call); GCC does not do it by itself for the triangular pair loops */
#if defined(__GNUC__) && !defined(__clang__)
#define GM_UNROLL _Pragma("GCC unroll 12")
#else
#define GM_UNROLL
#endif

/* B(z) into B and h(z, z') = D f2 + g A f1 into h (either may be NULL), in
 * one pass over the pairs i < j: every entry needs c = cos(th_j - th_i),
 * s = sin(th_j - th_i), and since P, c are symmetric and X, s antisymmetric,
 *     B_ij = B_ji = P_ij c - X_ij s
 *     g_ij = X_ij c + P_ij s = -g_ji,   h_i = -sum_j th_j'^2 g_ij + g (R S A_i)_y
 * so each pair costs one cos/sin difference and feeds both h_i and h_j.
 * Hand-written hot kernel (the plant's forward dynamics, 4 calls per RK4
 * step); cos/sin already in d. */
GM_INLINE void mass_bias_n(int n, const gait_model *m, const gait_model_data *d,
                           const double *zd, double *B, double *h)
{
    int nq = m->nq;
    double w2[GM_NS];
    double gr = m->spec.gravity;
    for (int i = 0; i < n; i++) {
        if (B)
            B[i * nq + i] = m->P[i][i];
        if (h) {
            w2[i] = zd[i] * zd[i];
            h[i] = gr * (d->c[i] * m->Am[i][0] - d->s[i] * m->Am[i][1]);
        }
    }
    GM_UNROLL
    for (int i = 0; i < n; i++) {
        double ci = d->c[i], si = d->s[i];
        GM_UNROLL
        for (int j = i + 1; j < n; j++) {
            double c = d->c[j] * ci + d->s[j] * si;
            double sn = d->s[j] * ci - d->c[j] * si;
            if (B) {
                double b = m->P[i][j] * c - m->X[i][j] * sn;
                B[i * nq + j] = b;
                B[j * nq + i] = b;
            }
            if (h) {
                double g = m->X[i][j] * c + m->P[i][j] * sn;
                h[i] -= w2[j] * g;
                h[j] += w2[i] * g;
            }
        }
    }
    if (m->floating) {
        int x = n, y = n + 1;
        double fx = 0.0, fy = gr * m->total_mass;
        for (int i = 0; i < n; i++) {
            double ax = m->Am[i][0], ay = m->Am[i][1];
            double rax = d->c[i] * ax - d->s[i] * ay, ray = d->s[i] * ax + d->c[i] * ay;
            if (B) { /* R(th_i) S A_i = (-ray, rax) */
                B[i * nq + x] = B[x * nq + i] = -ray;
                B[i * nq + y] = B[y * nq + i] = rax;
            }
            if (h) { /* h_r = -sum_j th_j'^2 R(th_j) A_j + (0, g M) */
                fx -= w2[i] * rax;
                fy -= w2[i] * ray;
            }
        }
        if (B) {
            B[x * nq + x] = B[y * nq + y] = m->total_mass;
            B[x * nq + y] = B[y * nq + x] = 0.0;
        }
        if (h) {
            h[x] = fx;
            h[y] = fy;
        }
    }
}

/* The pinned 7-link model (the simulator's plant) with n constant, so the
 * pair loop unrolls; the other sizes as they come. */
GM_INLINE void mass_bias(const gait_model *m, const gait_model_data *d, const double *zd,
                         double *B, double *h)
{
    if (m->nseg == 7 && !m->floating)
        mass_bias_n(7, m, d, zd, B, h);
    else
        mass_bias_n(m->nseg, m, d, zd, B, h);
}

/* B = L D L^T in place: unit lower L below the diagonal, D on it (the
 * upper triangle is left as it was), dinv = 1 / D. Rather than Cholesky's
 * L L^T: no square roots, and the solves multiply by dinv instead of
 * dividing (with L L^T the chain of dependent sqrt and divisions was most
 * of the factorisation's and solve's time at n = 7). Row j, with
 * w_jk = L_jk D_k:
 *     w_ji = B_ji - sum_{k<i} w_jk L_ik,  L_ji = w_ji / D_i,
 *     D_j  = B_jj - sum_{k<j} w_jk L_jk
 * Hand-written kernel: called with a constant n from ldl_fixed, so the
 * loops unroll. Returns -1 when B is not positive definite. */
GM_INLINE int ldl_n(int n, double *L, double *dinv)
{
    for (int j = 0; j < n; j++) {
        double w[GM_NQ];
        double dj = L[j * n + j];
        for (int i = 0; i < j; i++) {
            double t = L[j * n + i];
            for (int k = 0; k < i; k++)
                t -= w[k] * L[i * n + k];
            w[i] = t;
            double l = t * dinv[i];
            L[j * n + i] = l;
            dj -= t * l;
        }
        if (!(dj > 0.0))
            return -1;
        L[j * n + j] = dj;
        dinv[j] = 1.0 / dj;
    }
    return 0;
}

/* L D L^T X = Y in place, Y n x nrhs row-major: forward with the unit L,
 * scale by dinv, back with L^T; whole rows at a time, so the inner loops
 * run along the right-hand sides. */
GM_INLINE void ldl_solve_n(int n, int nrhs, const double *L, const double *dinv, double *Y)
{
    for (int i = 1; i < n; i++)
        for (int k = 0; k < i; k++) {
            double l = L[i * n + k];
            for (int c = 0; c < nrhs; c++)
                Y[i * nrhs + c] -= l * Y[k * nrhs + c];
        }
    for (int i = 0; i < n; i++)
        for (int c = 0; c < nrhs; c++)
            Y[i * nrhs + c] *= dinv[i];
    for (int i = n - 2; i >= 0; i--)
        for (int k = i + 1; k < n; k++) {
            double l = L[k * n + i];
            for (int c = 0; c < nrhs; c++)
                Y[i * nrhs + c] -= l * Y[k * nrhs + c];
        }
}

/* The common sizes (5, 7, 9 links pinned; 7 floating) with n constant. */
static int ldl_fixed(int n, double *L, double *dinv)
{
    switch (n) {
    case 5: return ldl_n(5, L, dinv);
    case 7: return ldl_n(7, L, dinv);
    case 9: return ldl_n(9, L, dinv);
    default: return ldl_n(n, L, dinv);
    }
}

static void ldl_solve_fixed(int n, int nrhs, const double *L, const double *dinv, double *Y)
{
    if (nrhs == 1) {
        switch (n) {
        case 5: ldl_solve_n(5, 1, L, dinv, Y); return;
        case 7: ldl_solve_n(7, 1, L, dinv, Y); return;
        case 9: ldl_solve_n(9, 1, L, dinv, Y); return;
        default: break;
        }
    }
    ldl_solve_n(n, nrhs, L, dinv, Y);
}

/* Q_ext: a force F at material point p of segment s contributes, for every
 * ancestor-or-self k of s, v_k x F (v_k: world vector from E_k to the next
 * entry on the path, or to p for k = s), F to the root rows, and its free
 * moment to Q_s. Needs gm_prepare. Adds into Q. */
static void external(const gait_model *m, const gait_model_data *d, const gait_model_force *f,
                     size_t nf, double *Q)
{
    for (size_t i = 0; i < nf; i++) {
        int s = f[i].segment;
        double fx = f[i].force[0], fy = f[i].force[1];
        double nx = f[i].point[0], ny = f[i].point[1];
        for (int k = s; k >= 0; k = m->parent[k]) {
            double vx = nx - d->E[k][0], vy = ny - d->E[k][1];
            Q[k] += vx * fy - vy * fx;
            nx = d->E[k][0];
            ny = d->E[k][1];
        }
        Q[s] += f[i].moment;
        if (m->floating) {
            Q[m->nseg] += fx;
            Q[m->nseg + 1] += fy;
        }
    }
}

#define CHECK_MD(fn)                                                          \
    do {                                                                      \
        if (!m || !d)                                                         \
            return gait_error_set(err, GAIT_EINVAL, fn ": NULL model or data"); \
        if (d->m != m)                                                        \
            return gait_error_set(err, GAIT_EINVAL, fn ": data belongs to another model"); \
    } while (0)

int gait_model_mass_matrix(const gait_model *m, gait_model_data *d, const double *z, double *B,
                           gait_error *err)
{
    CHECK_MD("gait_model_mass_matrix");
    if (!B)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_mass_matrix: NULL output");
    int rc = gm_check_state(m, z, NULL, "gait_model_mass_matrix", err);
    if (rc)
        return rc;
    trig(m, d, z);
    mass_bias(m, d, NULL, B, NULL);
    return GAIT_OK;
}

int gait_model_coriolis(const gait_model *m, gait_model_data *d, const double *z,
                        const double *zd, double *c, gait_error *err)
{
    CHECK_MD("gait_model_coriolis");
    if (!c || !zd)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_coriolis: NULL argument");
    int rc = gm_check_state(m, z, zd, "gait_model_coriolis", err);
    if (rc)
        return rc;
    trig(m, d, z);
    coriolis(m, d, zd, c);
    return GAIT_OK;
}

int gait_model_gravity(const gait_model *m, gait_model_data *d, const double *z, double *g,
                       gait_error *err)
{
    CHECK_MD("gait_model_gravity");
    if (!g)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_gravity: NULL output");
    int rc = gm_check_state(m, z, NULL, "gait_model_gravity", err);
    if (rc)
        return rc;
    trig(m, d, z);
    gravity(m, d, g);
    return GAIT_OK;
}

int gait_model_bias(const gait_model *m, gait_model_data *d, const double *z, const double *zd,
                    double *h, gait_error *err)
{
    CHECK_MD("gait_model_bias");
    if (!h || !zd)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_bias: NULL argument");
    int rc = gm_check_state(m, z, zd, "gait_model_bias", err);
    if (rc)
        return rc;
    trig(m, d, z);
    mass_bias(m, d, zd, NULL, h);
    return GAIT_OK;
}

int gait_model_energy(const gait_model *m, gait_model_data *d, const double *z, const double *zd,
                      double *T, double *V, gait_error *err)
{
    CHECK_MD("gait_model_energy");
    int rc = gm_check_state(m, z, zd, "gait_model_energy", err);
    if (rc)
        return rc;
    if (T && !zd)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_energy: T wanted, zd NULL");
    gm_prepare(m, d, z);
    if (T) {
        /* T = 1/2 z'^T B z' */
        mass_bias(m, d, NULL, d->B, NULL);
        int nq = m->nq;
        double t = 0.0;
        for (int i = 0; i < nq; i++) {
            double r = 0.0;
            for (int j = 0; j < nq; j++)
                r += d->B[i * nq + j] * zd[j];
            t += zd[i] * r;
        }
        *T = 0.5 * t;
    }
    if (V) {
        /* V = g (M y0 + sum_i (R(th_i) A_i)_y) */
        double y = m->total_mass * d->E[m->root][1];
        for (int i = 0; i < m->nseg; i++)
            y += d->s[i] * m->Am[i][0] + d->c[i] * m->Am[i][1];
        *V = m->spec.gravity * y;
    }
    return GAIT_OK;
}

int gait_model_external(const gait_model *m, gait_model_data *d, const double *z,
                        const gait_model_force *f, size_t nf, double *Q, gait_error *err)
{
    CHECK_MD("gait_model_external");
    if (!Q)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_external: NULL output");
    int rc = gm_check_state(m, z, NULL, "gait_model_external", err);
    if (!rc)
        rc = gm_check_forces(m, f, nf, "gait_model_external", err);
    if (rc)
        return rc;
    gm_prepare(m, d, z);
    for (int i = 0; i < m->nq; i++)
        Q[i] = 0.0;
    external(m, d, f, nf, Q);
    return GAIT_OK;
}

static int check_u(const gait_model *m, const double *u, const char *fn, gait_error *err)
{
    if (!u)
        return GAIT_OK;
    for (int j = 0; j < m->nu; j++)
        if (!isfinite(u[j]))
            return gait_error_set(err, GAIT_ENONFINITE, "%s: input u[%d] (%s) is not finite",
                                  fn, j, j < m->nj ? gait_joint_name(j) : "ground torque");
    return GAIT_OK;
}

/* rhs = C u + Q_ext - h; B and its L D L^T factor in d->L, d->dinv. Needs gm_prepare. */
static int fd_core(const gait_model *m, gait_model_data *d, const double *zd, const double *u,
                   const gait_model_force *f, size_t nf, const char *fn, gait_error *err)
{
    int nq = m->nq;
    mass_bias(m, d, zd, d->B, d->h);
    for (int i = 0; i < nq; i++) {
        double r = -d->h[i];
        if (u)
            for (int j = 0; j < m->nu; j++)
                r += m->C[i][j] * u[j];
        d->rhs[i] = r;
    }
    external(m, d, f, nf, d->rhs);
    memcpy(d->L, d->B, sizeof(double) * (size_t)(nq * nq));
    if (ldl_fixed(nq, d->L, d->dinv) != 0)
        return gait_error_set(err, GAIT_ESINGULAR, "%s: mass matrix not positive definite", fn);
    memcpy(d->q, d->rhs, sizeof(double) * (size_t)nq);
    ldl_solve_fixed(nq, 1, d->L, d->dinv, d->q);
    return GAIT_OK;
}

int gait_model_forward(const gait_model *m, gait_model_data *d, const double *z,
                       const double *zd, const double *u, const gait_model_force *f, size_t nf,
                       double *zdd, gait_error *err)
{
    CHECK_MD("gait_model_forward");
    if (!zdd || !zd)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_forward: NULL argument");
    int rc = gm_check_state(m, z, zd, "gait_model_forward", err);
    if (!rc)
        rc = check_u(m, u, "gait_model_forward", err);
    if (!rc)
        rc = gm_check_forces(m, f, nf, "gait_model_forward", err);
    if (rc)
        return rc;
    if (nf) /* the entry points serve only the external forces */
        gm_prepare(m, d, z);
    else
        gm_trig(m, d, z);
    rc = fd_core(m, d, zd, u, f, nf, "gait_model_forward", err);
    if (rc)
        return rc;
    memcpy(zdd, d->q, sizeof(double) * (size_t)m->nq);
    return GAIT_OK;
}

/* Newton-Euler, in absolute angles.
 * Outward pass (root to leaves): acceleration of each entry point E_s and
 * of each COM,
 *     a_E(s) = a_E(p) + R(th_p) (S l th_p'' - l th_p'^2),  l = lever of p to s
 *     a_c(s) = a_E(s) + R(th_s) (S r th_s'' - r th_s'^2),  r = COM - entry
 * Inward pass (leaves to root): force F_s and moment tau_s on s from its
 * tree parent at E_s,
 *     F_s   = m_s (a_c + g y^) + sum_children F_c - sum_ext f
 *     tau_s = I_s th_s'' - (E_s - c_s) x F_s
 *             + sum_children [tau_c + (E_c - c_s) x F_c]
 *             - sum_ext [(p - c_s) x f + M]
 * At the root, (F, tau) is the ground wrench (pinned) or the residual on
 * the trunk at the hip (floating). */
int gait_model_inverse(const gait_model *m, gait_model_data *d, const double *z,
                       const double *zd, const double *zdd, const gait_model_force *f,
                       size_t nf, gait_model_id *out, gait_error *err)
{
    CHECK_MD("gait_model_inverse");
    if (!zd || !zdd || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_inverse: NULL argument");
    int rc = gm_check_state(m, z, zd, "gait_model_inverse", err);
    for (int i = 0; !rc && i < m->nq; i++)
        if (!isfinite(zdd[i]))
            rc = gait_error_set(err, GAIT_ENONFINITE,
                                "gait_model_inverse: acceleration z''[%d] (%s) is not finite", i,
                                i < m->nseg ? gait_segment_name(i)
                                            : (i == m->nseg ? "root x" : "root y"));
    if (!rc)
        rc = gm_check_forces(m, f, nf, "gait_model_inverse", err);
    if (rc)
        return rc;
    int n = m->nseg, nq = m->nq;
    gm_prepare(m, d, z);

    double aE[GM_NS][2], ac[GM_NS][2], cw[GM_NS][2];
    double F[GM_NS][2], tau[GM_NS];
    int r = m->root;
    aE[r][0] = m->floating ? zdd[n] : 0.0;
    aE[r][1] = m->floating ? zdd[n + 1] : 0.0;
    for (int i = 0; i < n; i++) {
        int s = m->order[i];
        if (i > 0) {
            int p = m->parent[s];
            const double *l = m->a[s][p];
            double wx = d->c[p] * l[0] - d->s[p] * l[1]; /* R(th_p) l */
            double wy = d->s[p] * l[0] + d->c[p] * l[1];
            double w2 = zd[p] * zd[p];
            aE[s][0] = aE[p][0] - wy * zdd[p] - wx * w2;
            aE[s][1] = aE[p][1] + wx * zdd[p] - wy * w2;
        }
        const double *rr = m->a[s][s];
        double wx = d->c[s] * rr[0] - d->s[s] * rr[1];
        double wy = d->s[s] * rr[0] + d->c[s] * rr[1];
        double w2 = zd[s] * zd[s];
        ac[s][0] = aE[s][0] - wy * zdd[s] - wx * w2;
        ac[s][1] = aE[s][1] + wx * zdd[s] - wy * w2;
        cw[s][0] = d->E[s][0] + wx;
        cw[s][1] = d->E[s][1] + wy;
    }
    double g = m->spec.gravity;
    for (int i = n - 1; i >= 0; i--) {
        int s = m->order[i];
        double fx = m->mass[s] * ac[s][0];
        double fy = m->mass[s] * (ac[s][1] + g);
        double t = m->inertia[s] * zdd[s];
        /* children: later in order with parent s */
        for (int k = i + 1; k < n; k++) {
            int c = m->order[k];
            if (m->parent[c] != s)
                continue;
            fx += F[c][0];
            fy += F[c][1];
            double ex = d->E[c][0] - cw[s][0], ey = d->E[c][1] - cw[s][1];
            t += tau[c] + (ex * F[c][1] - ey * F[c][0]);
        }
        for (size_t e = 0; e < nf; e++) {
            if (f[e].segment != s)
                continue;
            fx -= f[e].force[0];
            fy -= f[e].force[1];
            double px = f[e].point[0] - cw[s][0], py = f[e].point[1] - cw[s][1];
            t -= px * f[e].force[1] - py * f[e].force[0] + f[e].moment;
        }
        F[s][0] = fx;
        F[s][1] = fy;
        double ex = d->E[s][0] - cw[s][0], ey = d->E[s][1] - cw[s][1];
        /* I th'' = tau + (E - c) x F + ...  =>  tau = ... - (E - c) x F */
        t -= ex * fy - ey * fx;
        tau[s] = t;
    }

    gait_model_id res;
    memset(&res, 0, sizeof res);
    for (int s = 0; s < n; s++) {
        if (s == r)
            continue;
        int j = m->joint_of[s];
        /* Normal edge: s is the distal side, (F, tau) act on it. Reversed:
         * s is the proximal side; the distal side gets the opposite. */
        double sg = m->reversed[s] ? -1.0 : 1.0;
        res.torque[j] = sg * tau[s];
        res.reaction[j][0] = sg * F[s][0];
        res.reaction[j][1] = sg * F[s][1];
    }
    res.root_force[0] = F[r][0];
    res.root_force[1] = F[r][1];
    res.root_moment = tau[r];
    for (int j = 0; j < m->nj; j++)
        res.u[j] = res.torque[j];
    if (m->has_p2)
        res.u[m->nu - 1] = res.root_moment;

    /* Q = B z'' + h - Q_ext */
    double h[GM_NQ];
    mass_bias(m, d, zd, d->B, h);
    for (int i = 0; i < nq; i++) /* scratch: Q_ext */
        d->rhs[i] = 0.0;
    external(m, d, f, nf, d->rhs);
    for (int i = 0; i < nq; i++) {
        double q = h[i] - d->rhs[i];
        for (int j = 0; j < nq; j++)
            q += d->B[i * nq + j] * zdd[j];
        res.Q[i] = q;
    }
    *out = res;
    return GAIT_OK;
}

/* Linearisation: z'' = B^-1 r, r = C u + Q_ext(z) - h(z, z'):
 *     d z''/d z_k  = B^-1 (dQ_ext/dz_k - dh/dz_k - (dB/dz_k) z'')
 *     d z''/d z'_k = -B^-1 dh/dz'_k
 *     d z''/d u    = B^-1 C
 * with, writing c = cos(th_j - th_i), s = sin(th_j - th_i),
 *     dB_ij/dth_j = -(P_ij s + X_ij c) = -dB_ij/dth_i
 *     dB_i,r/dth_i = -R(th_i) A_i
 *     h_i terms  g_ij = X_ij c + P_ij s,  dg_ij/dth_j = P_ij c - X_ij s = -dg_ij/dth_i
 *     d(g R(th_i) S A_i)_y / dth_i = -g (R(th_i) A_i)_y
 *     dh_r/dth_k = -th_k'^2 R(th_k) S A_k,  dh_i/dth_j' = -2 th_j' g_ij,
 *     dh_r/dth_j' = -2 th_j' R(th_j) A_j
 *     dQ_ext,k/dth_k = -(v_k . F)  (material point; only the diagonal). */
int gait_model_linearize(const gait_model *m, gait_model_data *d, const double *z,
                         const double *zd, const double *u, const gait_model_force *f,
                         size_t nf, double *A, double *Bu, double *zdd, gait_error *err)
{
    CHECK_MD("gait_model_linearize");
    if (!zd)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_linearize: NULL velocity");
    int rc = gm_check_state(m, z, zd, "gait_model_linearize", err);
    if (!rc)
        rc = check_u(m, u, "gait_model_linearize", err);
    if (!rc)
        rc = gm_check_forces(m, f, nf, "gait_model_linearize", err);
    if (rc)
        return rc;
    int n = m->nseg, nq = m->nq;
    gm_prepare(m, d, z);
    rc = fd_core(m, d, zd, u, f, nf, "gait_model_linearize", err);
    if (rc)
        return rc;
    const double *w = d->q; /* z'' */
    double *G = d->G;       /* nq x nq: columns d r / d z_k - (dB/dz_k) w */
    double *H = d->H;       /* nq x nq: d r / d z'_k */
    memset(G, 0, sizeof(double) * (size_t)(nq * nq));
    memset(H, 0, sizeof(double) * (size_t)(nq * nq));
    double gr = m->spec.gravity;

    for (int i = 0; i < n; i++) {
        double diagB = 0.0, diagh = 0.0;
        for (int j = 0; j < n; j++) {
            if (j == i)
                continue;
            double c = CD(d, i, j), s = SD(d, i, j);
            double dBj = -(m->P[i][j] * s + m->X[i][j] * c); /* dB_ij/dth_j */
            double gij = m->X[i][j] * c + m->P[i][j] * s;
            double dgj = m->P[i][j] * c - m->X[i][j] * s;   /* dg_ij/dth_j */
            double w2 = zd[j] * zd[j];
            /* (dB/dth_j w)_i = dB_ij/dth_j w_j; r = ... - h - B w terms */
            G[i * nq + j] -= dBj * w[j];
            diagB += -dBj * w[j];
            /* h_i = -sum_j w2 g_ij: dh_i/dth_j = -w2 dgj, dh_i/dth_i += w2 dgj */
            G[i * nq + j] -= -w2 * dgj;
            diagh += w2 * dgj;
            H[i * nq + j] -= -2.0 * zd[j] * gij;
        }
        double ax = m->Am[i][0], ay = m->Am[i][1];
        double rax = d->c[i] * ax - d->s[i] * ay, ray = d->s[i] * ax + d->c[i] * ay;
        if (m->floating) /* d B_i,r / dth_i = -R(th_i) A_i, times w_r */
            diagB += -(rax * w[n] + ray * w[n + 1]);
        diagh += -gr * ray;
        G[i * nq + i] -= diagB + diagh;
    }
    if (m->floating) {
        for (int k = 0; k < n; k++) {
            double ax = m->Am[k][0], ay = m->Am[k][1];
            double rax = d->c[k] * ax - d->s[k] * ay, ray = d->s[k] * ax + d->c[k] * ay;
            /* R S A = (-ray, rax) */
            double w2 = zd[k] * zd[k];
            for (int rr = 0; rr < 2; rr++) {
                double ra = rr == 0 ? rax : ray;
                double rsa = rr == 0 ? -ray : rax;
                double dB = -ra * w[k];          /* (dB_r,k/dth_k) w_k */
                double dh = -w2 * rsa;           /* dh_r/dth_k */
                G[(n + rr) * nq + k] -= dB + dh;
                H[(n + rr) * nq + k] -= -2.0 * zd[k] * ra;
            }
        }
    }
    /* External forces: dQ_k/dth_k = -(v_k . F) */
    for (size_t e = 0; e < nf; e++) {
        int s = f[e].segment;
        double fx = f[e].force[0], fy = f[e].force[1];
        double nx = f[e].point[0], ny = f[e].point[1];
        for (int k = s; k >= 0; k = m->parent[k]) {
            double vx = nx - d->E[k][0], vy = ny - d->E[k][1];
            G[k * nq + k] -= vx * fx + vy * fy;
            nx = d->E[k][0];
            ny = d->E[k][1];
        }
    }

    ldl_solve_fixed(nq, nq, d->L, d->dinv, G);
    ldl_solve_fixed(nq, nq, d->L, d->dinv, H);
    if (A) {
        for (int i = 0; i < nq; i++)
            for (int k = 0; k < nq; k++) {
                A[i * 2 * nq + k] = G[i * nq + k];
                A[i * 2 * nq + nq + k] = H[i * nq + k];
            }
    }
    if (Bu) {
        int nu = m->nu;
        for (int i = 0; i < nq; i++)
            for (int j = 0; j < nu; j++)
                Bu[i * nu + j] = m->C[i][j];
        ldl_solve_fixed(nq, nu, d->L, d->dinv, Bu);
    }
    if (zdd)
        memcpy(zdd, w, sizeof(double) * (size_t)nq);
    return GAIT_OK;
}
