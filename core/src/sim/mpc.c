/* Structured MPC QP: primal-dual interior point with Riccati Newton steps.
 * See gait/mpc.h for the problem. The Riccati kernels below are written by
 * hand on purpose: they run allocation-free inside the control loop on
 * matrices of at most (nu + nx) = a few dozen rows, where a LAPACK call
 * costs more than the arithmetic. */
#include "gait/mpc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim/kernels.h"

/* The hot kernels (Riccati factorisation and solves, the interior-point
 * vector updates) are compiled twice, for x86-64-v3 (AVX2 + FMA; with
 * -ffp-contract=fast from meson.build the FMAs are used) and for the
 * portable baseline, and picked at load time by an ifunc: the portable
 * build flags stay as they are. GCC on x86-64 Linux only (clang's
 * target_clones syntax differs); elsewhere plain functions. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(GAIT_NO_MULTIVERSION) && !defined(__SANITIZE_THREAD__)
#define HOT __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define HOT
#endif

/* dst[0..n) = src[0..n), inline: the vectors of the Riccati passes are a
 * few dozen bytes, where a libc memcpy call costs more than the copy
 * (fixed-size memcpy of one vector compiles to a load and a store) */
static inline ALWAYS_INLINE void copy_vec(size_t n, double *restrict dst,
                                          const double *restrict src)
{
    size_t j = 0;
#if defined(__GNUC__)
    for (; j + 4 <= n; j += 4) {
        v4d t;
        memcpy(&t, src + j, sizeof t);
        memcpy(dst + j, &t, sizeof t);
    }
#endif
    for (; j < n; j++)
        dst[j] = src[j];
}

typedef struct stage {
    double *b;                  /* dynamics: x+ = [B A] [u; x] + b */
    double *BA;                 /* [B A], nx x nz, contiguous rows for the kernels */
    double *H;                  /* [R S; S^T Q], nz x nz, both triangles from the lower */
    double *hd;                 /* nz: diag(H) (stage N: Q_N in the x part) */
    int hdiag;                  /* H (stage N: Q_N) is diagonal: the objective reads hd only */
    double *Q, *S, *R, *q, *r;  /* cost */
    double *D, *E;              /* general rows */
    double *lo, *hi;            /* nc = nu + ng row bounds (box rows first) */
    size_t nfin_box, nfin_gen;  /* finite one-sided bounds of the box / general rows */
    int bad_box, bad_gen;       /* some row with lo > hi or a NaN bound */
    double *x, *u;              /* current iterate (x = u + nu: z = [u; x] contiguous) */
    double *xp, *up;            /* Newton target (Riccati solution), xp = up + nu */
    double *L;                  /* (nu+nx)^2 Cholesky factor of the stage KKT block */
    double *Ldi;                /* nu+nx: 1 / diag(L), the solves multiply */
    double *y1;                 /* L11^{-1} g_u */
    double *p;                  /* linear term of the cost-to-go at this stage */
    double *sl, *su, *ll, *lu;  /* slacks and multipliers, nc each */
    double *dsl, *dsu, *dll, *dlu; /* affine step */
    double *sig, *gam, *v;      /* barrier weights, linear corrections, row values */
    double *wc;                 /* nz: W_{:,F} u_F, the fixed inputs' coupling (active-set solve) */
    signed char *act;
    signed char *fix;           /* nu: -1 / +1 input fixed at its lower / upper bound, 0 free */
    signed char *gact;          /* nu: box activity of the last solve that had bounds */
    signed char *pfix;          /* nu: the interior point's active set at the last iterate */
    signed char *lfix;          /* nu: the fixed inputs L was computed with (lmode 2) */
    int lmode;                  /* what L holds: -1 nothing reusable, 0 plain (also mode 2
                                 * with no input of this stage fixed), 2 the inputs lfix
                                 * fixed; consistent with the L of stage k + 1 */
} stage;

struct gait_mpc {
    size_t nx, nu, N, ng, nc, nz;
    size_t ld;            /* row stride of BA, H, L, M: nz rounded up to 4, zero padded */
    gait_mpc_settings set;
    stage *st;            /* N + 1 stages (stage N: Q, q, x, L = chol(Q_N)) */
    double *M;            /* nx x nz scratch */
    double *gz;           /* nz scratch */
    double *pe;           /* nx scratch */
    double *tmp;          /* nx scratch */
    int have_warm;
    int n_factor;         /* factorisations (whole or partial) in this solve */
    double *block;
    signed char *cblock;
};

void gait_mpc_settings_default(gait_mpc_settings *s)
{
    s->max_iter = 50;
    s->tol = 1e-9;
    s->warm_start = 1;
    s->active_set = 1;
}

const char *gait_mpc_status_name(gait_mpc_status s)
{
    switch (s) {
    case GAIT_MPC_SOLVED: return "solved";
    case GAIT_MPC_MAX_ITER: return "iteration limit";
    case GAIT_MPC_INFEASIBLE: return "infeasible";
    case GAIT_MPC_NONFINITE: return "non-finite";
    case GAIT_MPC_NOT_PD: return "not positive definite";
    }
    return "?";
}

int gait_mpc_setup(gait_mpc **out, size_t nx, size_t nu, size_t N, size_t ng,
                   const gait_mpc_settings *s, gait_error *err)
{
    if (!out || nx == 0 || nu == 0 || N == 0 || nx > GAIT_MPC_MAX_NX || nu > GAIT_MPC_MAX_NU ||
        N > GAIT_MPC_MAX_N || ng > GAIT_MPC_MAX_NG)
        return gait_error_set(err, GAIT_EINVAL,
                              "mpc setup: sizes nx=%zu nu=%zu N=%zu ng=%zu outside 1..%d, 1..%d, 1..%d, 0..%d",
                              nx, nu, N, ng, GAIT_MPC_MAX_NX, GAIT_MPC_MAX_NU, GAIT_MPC_MAX_N,
                              GAIT_MPC_MAX_NG);
    gait_mpc *m = calloc(1, sizeof *m);
    if (!m)
        return gait_error_set(err, GAIT_ENOMEM, "mpc setup: out of memory");
    m->nx = nx;
    m->nu = nu;
    m->N = N;
    m->ng = ng;
    m->nc = nu + ng;
    m->nz = nu + nx;
    /* whole 4-wide vectors in the kernels: the padding columns are zero
     * in BA and H, so they stay zero in M, W and U (no scalar tails) */
    m->ld = (m->nz + 3) & ~(size_t)3;
    if (s)
        m->set = *s;
    else
        gait_mpc_settings_default(&m->set);
    if (m->set.max_iter < 1)
        m->set.max_iter = 1;
    if (!(m->set.tol > 0))
        m->set.tol = 1e-9;
    size_t nc = m->nc, nz = m->nz, ld = m->ld;
    size_t per = nx                              /* b */
                 + nx * ld                       /* BA */
                 + nz * ld + nz                  /* H hd */
                 + nx * nx + nu * nx + nu * nu + nx + nu /* Q S R q r */
                 + ng * nx + ng * nu + 2 * nc    /* D E lo hi */
                 + 2 * (nx + nu)                 /* x u xp up */
                 + nz * ld + nz + nu + nx        /* L Ldi y1 p */
                 + 11 * nc                       /* sl su ll lu, 4 affine, sig gam v */
                 + nz;                           /* wc */
    size_t total = per * (N + 1) + nx * ld + ld + 2 * nx;
    m->block = calloc(total, sizeof(double));
    m->cblock = calloc((nc + 4 * nu) * (N + 1), 1);
    m->st = calloc(N + 1, sizeof *m->st);
    if (!m->block || !m->cblock || !m->st) {
        gait_mpc_cleanup(m);
        return gait_error_set(err, GAIT_ENOMEM, "mpc setup: out of memory");
    }
    double *p = m->block;
#define TAKE(ptr, n) do { (ptr) = p; p += (n); } while (0)
    for (size_t k = 0; k <= N; k++) {
        stage *g = &m->st[k];
        TAKE(g->b, nx); TAKE(g->BA, nx * ld); TAKE(g->H, nz * ld); TAKE(g->hd, nz);
        TAKE(g->Q, nx * nx); TAKE(g->S, nu * nx); TAKE(g->R, nu * nu); TAKE(g->q, nx); TAKE(g->r, nu);
        TAKE(g->D, ng * nx); TAKE(g->E, ng * nu); TAKE(g->lo, nc); TAKE(g->hi, nc);
        TAKE(g->u, nu); TAKE(g->x, nx); TAKE(g->up, nu); TAKE(g->xp, nx);
        TAKE(g->L, nz * ld); TAKE(g->Ldi, nz); TAKE(g->y1, nu); TAKE(g->p, nx);
        TAKE(g->sl, nc); TAKE(g->su, nc); TAKE(g->ll, nc); TAKE(g->lu, nc);
        TAKE(g->dsl, nc); TAKE(g->dsu, nc); TAKE(g->dll, nc); TAKE(g->dlu, nc);
        TAKE(g->sig, nc); TAKE(g->gam, nc); TAKE(g->v, nc); TAKE(g->wc, nz);
        g->act = m->cblock + k * (nc + 4 * nu);
        g->fix = g->act + nc;
        g->gact = g->fix + nu;
        g->pfix = g->gact + nu;
        g->lfix = g->pfix + nu;
        g->lmode = -1;
        for (size_t i = 0; i < nx; i++) {
            g->BA[i * ld + nu + i] = 1.0;
            g->Q[i * nx + i] = 1.0;
        }
        for (size_t i = 0; i < nu; i++)
            g->R[i * nu + i] = 1.0;
        for (size_t i = 0; i < nz; i++)
            g->H[i * ld + i] = 1.0;
        for (size_t i = 0; i < nz; i++)
            g->hd[i] = k < N || i >= nu ? 1.0 : 0.0;
        g->hdiag = 1;
        for (size_t i = 0; i < nc; i++) {
            g->lo[i] = -INFINITY;
            g->hi[i] = INFINITY;
        }
    }
    TAKE(m->M, nx * ld); TAKE(m->gz, ld); TAKE(m->pe, nx); TAKE(m->tmp, nx);
#undef TAKE
    *out = m;
    return GAIT_OK;
}

void gait_mpc_cleanup(gait_mpc *m)
{
    if (!m)
        return;
    free(m->block);
    free(m->cblock);
    free(m->st);
    free(m);
}

size_t gait_mpc_nx(const gait_mpc *m) { return m->nx; }
size_t gait_mpc_nu(const gait_mpc *m) { return m->nu; }
size_t gait_mpc_N(const gait_mpc *m) { return m->N; }

int gait_mpc_update_dynamics(gait_mpc *m, size_t k, const double *A, const double *B,
                             const double *b)
{
    if (!m || k >= m->N || !A || !B)
        return GAIT_EINVAL;
    stage *g = &m->st[k];
    /* b enters the solve only: the factorisation stays valid unless A or B change */
    size_t nx = m->nx, nu = m->nu, ld = m->ld;
    int same = 1;
    for (size_t i = 0; i < nx && same; i++)
        same = !memcmp(g->BA + i * ld, B + i * nu, nu * sizeof *B) &&
               !memcmp(g->BA + i * ld + nu, A + i * nx, nx * sizeof *A);
    if (!same)
        g->lmode = -1;
    if (b)
        memcpy(g->b, b, nx * sizeof *b);
    else
        memset(g->b, 0, nx * sizeof *g->b);
    if (same)
        return GAIT_OK;
    for (size_t i = 0; i < nx; i++) {
        memcpy(g->BA + i * ld, B + i * nu, nu * sizeof *B);
        memcpy(g->BA + i * ld + nu, A + i * nx, nx * sizeof *A);
    }
    return GAIT_OK;
}

int gait_mpc_shift_dynamics(gait_mpc *m)
{
    if (!m)
        return GAIT_EINVAL;
    /* the stages' [B A] and b buffers rotate one place (pointers only:
     * a copy of every stage's [B A] per control step was ~3 % of a
     * simulated step); every factorisation made with them is void */
    size_t N = m->N;
    if (N == 1) {
        m->st[0].lmode = -1;
        return GAIT_OK;
    }
    double *BA0 = m->st[0].BA, *b0 = m->st[0].b;
    for (size_t k = 0; k + 1 < N; k++) {
        m->st[k].BA = m->st[k + 1].BA;
        m->st[k].b = m->st[k + 1].b;
        m->st[k].lmode = -1;
    }
    m->st[N - 1].BA = BA0;
    m->st[N - 1].b = b0;
    m->st[N - 1].lmode = -1;
    /* stage N - 1 now holds the old stage 0's data: copy the old last one
     * into it, so that it keeps its own as documented */
    memcpy(BA0, m->st[N - 2].BA, m->nx * m->ld * sizeof *BA0);
    memcpy(b0, m->st[N - 2].b, m->nx * sizeof *b0);
    return GAIT_OK;
}

int gait_mpc_update_cost(gait_mpc *m, size_t k, const double *Q, const double *S,
                         const double *R, const double *q, const double *r)
{
    if (!m || k > m->N || !Q || (k < m->N && !R))
        return GAIT_EINVAL;
    size_t nx = m->nx, nu = m->nu;
    stage *g = &m->st[k];
    g->lmode = -1;
    int diag = 1; /* no off-diagonal entry in the lower triangles read */
    memcpy(g->Q, Q, nx * nx * sizeof *Q);
    if (k < m->N) {
        memcpy(g->R, R, nu * nu * sizeof *R);
        if (S)
            memcpy(g->S, S, nu * nx * sizeof *S);
        else
            memset(g->S, 0, nu * nx * sizeof *g->S);
        /* the stage Hessian with both triangles, mirrored from the lower
         * one (only the lower triangles of R and Q are read) */
        size_t nz = m->nz, ld = m->ld;
        for (size_t i = 0; i < nz; i++)
            for (size_t j = 0; j <= i; j++) {
                double v = i < nu ? g->R[i * nu + j]
                           : j < nu ? g->S[j * nx + (i - nu)]
                                    : g->Q[(i - nu) * nx + (j - nu)];
                g->H[i * ld + j] = g->H[j * ld + i] = v;
                if (i == j)
                    g->hd[i] = v;
                else
                    diag &= v == 0;
            }
    } else {
        /* stage N: Q_N mirrored into the x block of H, for the objective */
        size_t ld = m->ld;
        double *Hx = g->H + nu * ld + nu;
        for (size_t i = 0; i < nx; i++)
            for (size_t j = 0; j <= i; j++) {
                Hx[i * ld + j] = Hx[j * ld + i] = g->Q[i * nx + j];
                if (i == j)
                    g->hd[nu + i] = g->Q[i * nx + j];
                else
                    diag &= g->Q[i * nx + j] == 0;
            }
    }
    g->hdiag = diag;
    return gait_mpc_update_linear(m, k, q, r);
}

int gait_mpc_update_linear(gait_mpc *m, size_t k, const double *q, const double *r)
{
    if (!m || k > m->N)
        return GAIT_EINVAL;
    stage *g = &m->st[k];
    if (q)
        memcpy(g->q, q, m->nx * sizeof *q);
    else
        memset(g->q, 0, m->nx * sizeof *g->q);
    if (k < m->N) {
        if (r)
            memcpy(g->r, r, m->nu * sizeof *r);
        else
            memset(g->r, 0, m->nu * sizeof *g->r);
    }
    return GAIT_OK;
}

/* Counts of finite bounds and inconsistent rows, kept by the _update
 * calls so that a solve need not scan every bound of every stage. */
static void scan_rows(const double *lo, const double *hi, size_t n, size_t *nfin, int *bad)
{
    *nfin = 0;
    *bad = 0;
    for (size_t i = 0; i < n; i++) {
        *nfin += (size_t)isfinite(lo[i]) + (size_t)isfinite(hi[i]);
        *bad |= lo[i] > hi[i] || isnan(lo[i]) || isnan(hi[i]);
    }
}

int gait_mpc_update_bounds(gait_mpc *m, size_t k, const double *lbu, const double *ubu)
{
    if (!m || k >= m->N)
        return GAIT_EINVAL;
    stage *g = &m->st[k];
    for (size_t i = 0; i < m->nu; i++) {
        double lo = lbu ? lbu[i] : -INFINITY, hi = ubu ? ubu[i] : INFINITY;
        /* a factor with fixed inputs carries their bounds in wc */
        if (g->lmode == 2 && (lo != g->lo[i] || hi != g->hi[i]))
            g->lmode = -1;
        g->lo[i] = lo;
        g->hi[i] = hi;
    }
    scan_rows(g->lo, g->hi, m->nu, &g->nfin_box, &g->bad_box);
    return GAIT_OK;
}

int gait_mpc_update_general(gait_mpc *m, size_t k, const double *D, const double *E,
                            const double *lg, const double *ug)
{
    if (!m || k >= m->N || m->ng == 0 || !D || !E)
        return GAIT_EINVAL;
    stage *g = &m->st[k];
    memcpy(g->D, D, m->ng * m->nx * sizeof *D);
    memcpy(g->E, E, m->ng * m->nu * sizeof *E);
    for (size_t i = 0; i < m->ng; i++) {
        g->lo[m->nu + i] = lg ? lg[i] : -INFINITY;
        g->hi[m->nu + i] = ug ? ug[i] : INFINITY;
    }
    scan_rows(g->lo + m->nu, g->hi + m->nu, m->ng, &g->nfin_gen, &g->bad_gen);
    return GAIT_OK;
}

void gait_mpc_reset_warm_start(gait_mpc *m)
{
    if (m)
        m->have_warm = 0;
}

const double *gait_mpc_u(const gait_mpc *m, size_t k) { return k < m->N ? m->st[k].u : NULL; }
const double *gait_mpc_x(const gait_mpc *m, size_t k) { return k <= m->N ? m->st[k].x : NULL; }
const signed char *gait_mpc_active(const gait_mpc *m, size_t k)
{
    return k < m->N ? m->st[k].act : NULL;
}

/* ---- hot kernels ------------------------------------------------------ */

/* Four rows at once: w[i ldw + 0..n) = s[i ldw + 0..n) + alpha sum_{l < nl} c[i ci + l cl] r[l ld + 0..n)
 * for i < ni (ni <= 4), with s = w (in place) or another matrix of the
 * same leading dimension (so that W = H + M^T M needs no copy of H first),
 * or NULL for zero. Hand-written hot kernel (register blocking, as
 * BLASFEO's): the row-at-a-time row_accum keeps 4 FMA chains of length nl
 * in flight at best and 2 on the last 4 columns, so it is bound by the FMA
 * latency; a 4 x 8 block keeps 8 independent chains and loads each r
 * vector once for four rows. Sums start at zero and are added to w at the
 * end, so alpha (a constant after inlining) costs nothing per term. */
static inline ALWAYS_INLINE void block4_accum(size_t ni, size_t n, double *w, size_t ldw,
                                              const double *s, size_t nl, double alpha,
                                              const double *restrict c, size_t ci, size_t cl,
                                              const double *restrict r, size_t ld)
{
#if defined(__GNUC__)
    if (ni == 4) {
        size_t j = 0;
        for (; j + 8 <= n; j += 8) {
            v4d a00 = { 0, 0, 0, 0 }, a01 = a00, a10 = a00, a11 = a00, a20 = a00, a21 = a00,
                a30 = a00, a31 = a00, r0, r1;
            for (size_t l = 0; l < nl; l++) {
                const double *cc = c + l * cl;
                memcpy(&r0, r + l * ld + j, sizeof r0);
                memcpy(&r1, r + l * ld + j + 4, sizeof r1);
                v4d c0 = { cc[0], cc[0], cc[0], cc[0] };
                a00 += c0 * r0;
                a01 += c0 * r1;
                v4d c1 = { cc[ci], cc[ci], cc[ci], cc[ci] };
                a10 += c1 * r0;
                a11 += c1 * r1;
                v4d c2 = { cc[2 * ci], cc[2 * ci], cc[2 * ci], cc[2 * ci] };
                a20 += c2 * r0;
                a21 += c2 * r1;
                v4d c3 = { cc[3 * ci], cc[3 * ci], cc[3 * ci], cc[3 * ci] };
                a30 += c3 * r0;
                a31 += c3 * r1;
            }
            v4d acc[8] = { a00, a01, a10, a11, a20, a21, a30, a31 };
            for (size_t i = 0; i < 4; i++)
                for (size_t h = 0; h < 2; h++) {
                    v4d t = { 0, 0, 0, 0 };
                    if (s)
                        memcpy(&t, s + i * ldw + j + 4 * h, sizeof t);
                    t += alpha * acc[2 * i + h];
                    memcpy(w + i * ldw + j + 4 * h, &t, sizeof t);
                }
        }
        for (; j + 4 <= n; j += 4) {
            v4d a0 = { 0, 0, 0, 0 }, a1 = a0, a2 = a0, a3 = a0, r0;
            for (size_t l = 0; l < nl; l++) {
                const double *cc = c + l * cl;
                memcpy(&r0, r + l * ld + j, sizeof r0);
                v4d c0 = { cc[0], cc[0], cc[0], cc[0] };
                v4d c1 = { cc[ci], cc[ci], cc[ci], cc[ci] };
                v4d c2 = { cc[2 * ci], cc[2 * ci], cc[2 * ci], cc[2 * ci] };
                v4d c3 = { cc[3 * ci], cc[3 * ci], cc[3 * ci], cc[3 * ci] };
                a0 += c0 * r0;
                a1 += c1 * r0;
                a2 += c2 * r0;
                a3 += c3 * r0;
            }
            v4d acc[4] = { a0, a1, a2, a3 };
            for (size_t i = 0; i < 4; i++) {
                v4d t = { 0, 0, 0, 0 };
                if (s)
                    memcpy(&t, s + i * ldw + j, sizeof t);
                t += alpha * acc[i];
                memcpy(w + i * ldw + j, &t, sizeof t);
            }
        }
        if (j < n)
            for (size_t i = 0; i < 4; i++) {
                for (size_t q = j; q < n; q++)
                    w[i * ldw + q] = s ? s[i * ldw + q] : 0;
                row_accum(n - j, w + i * ldw + j, nl, alpha, c + i * ci, cl, r + j, ld);
            }
        return;
    }
#endif
    for (size_t i = 0; i < ni; i++) {
        if (s != w)
            for (size_t q = 0; q < n; q++)
                w[i * ldw + q] = s ? s[i * ldw + q] : 0;
        row_accum(n, w + i * ldw, nl, alpha, c + i * ci, cl, r, ld);
    }
}

/* y[i] = y0[i] + sum_{l < n} A[i lda + l] x[l] for i < m (y0 NULL: 0): four
 * rows at once, four columns at a time, the four sums reduced together at
 * the end. Hand-written hot kernel: GCC's vectorised dot product per row
 * spends more on its prologue, epilogue and reduction than on the ~20
 * products of these rows. */
static inline ALWAYS_INLINE void matvec(size_t m, size_t n, const double *restrict A, size_t lda,
                                        const double *restrict x, const double *y0,
                                        double *restrict y)
{
    size_t i = 0;
#if defined(__GNUC__)
    for (; i + 4 <= m; i += 4) {
        const double *a0 = A + i * lda, *a1 = a0 + lda, *a2 = a1 + lda, *a3 = a2 + lda;
        v4d s0 = { 0, 0, 0, 0 }, s1 = s0, s2 = s0, s3 = s0, xv, r;
        size_t l = 0;
        for (; l + 4 <= n; l += 4) {
            memcpy(&xv, x + l, sizeof xv);
            memcpy(&r, a0 + l, sizeof r);
            s0 += r * xv;
            memcpy(&r, a1 + l, sizeof r);
            s1 += r * xv;
            memcpy(&r, a2 + l, sizeof r);
            s2 += r * xv;
            memcpy(&r, a3 + l, sizeof r);
            s3 += r * xv;
        }
        double t[4] = { (s0[0] + s0[1]) + (s0[2] + s0[3]), (s1[0] + s1[1]) + (s1[2] + s1[3]),
                        (s2[0] + s2[1]) + (s2[2] + s2[3]), (s3[0] + s3[1]) + (s3[2] + s3[3]) };
        for (; l < n; l++) {
            t[0] += a0[l] * x[l];
            t[1] += a1[l] * x[l];
            t[2] += a2[l] * x[l];
            t[3] += a3[l] * x[l];
        }
        for (size_t q = 0; q < 4; q++)
            y[i + q] = (y0 ? y0[i + q] : 0) + t[q];
    }
#endif
    for (; i < m; i++) {
        const double *ai = A + i * lda;
        double s = 0;
        for (size_t l = 0; l < n; l++)
            s += ai[l] * x[l];
        y[i] = (y0 ? y0[i] : 0) + s;
    }
}

/* In-place Cholesky W = L L^T = U^T U of the n x n (leading dimension ld)
 * symmetric matrix given by its upper triangle (diagonal included; the
 * strict lower triangle is not read), left as U = L^T in the upper
 * triangle, with dinv = 1 / diag(U). The strict lower triangle of the
 * factorised rows is left zero (it is only written inside the 4 x 4
 * diagonal blocks, which are cleared), so that the solves can take rows of
 * U whole.
 * With ncol < n only the first ncol rows of U are computed (stage 0: U11
 * and U12, the cost-to-go of the fixed x_0 is not needed). Returns -1 on a
 * non-positive pivot.
 *
 * Row by row (left-looking), in panels of four rows:
 *   U_k,k:n = (W_k,k:n - sum_{l<k} U_l,k U_l,k:n) / sqrt(pivot),
 * whose inner loops run along contiguous rows (row_accum, block4_accum).
 * The rest of the solver reads U (rows of U are columns of L), so L is
 * never formed. (The row-major lower variant is all dot products of
 * varying length, which vectorise poorly.) */
/* 1/sqrt(d) = sqrt(d) (1/d): the square root and the division run side by
 * side, not one after the other (the chain of pivots is the
 * factorisation's critical path). */
static inline ALWAYS_INLINE double inv_sqrt(double d, double *sq)
{
    double rd = 1.0 / d;
#if defined(__GNUC__) && defined(__x86_64__)
    __asm__("" : "+x"(rd)); /* else GCC folds sq * (1/d) into sq / d, after the sqrt */
#endif
    *sq = sqrt(d);
    return *sq * rd;
}

/* the same with 1/d returned too (the unscaled elimination of the 4 x 4
 * pivot block) */
static inline ALWAYS_INLINE double inv_sqrt_r(double d, double *sq, double *rd_out)
{
    double rd = 1.0 / d;
#if defined(__GNUC__) && defined(__x86_64__)
    __asm__("" : "+x"(rd));
#endif
    *rd_out = rd;
    *sq = sqrt(d);
    return *sq * rd;
}

HOT static int chol_lower(size_t n, size_t ncol, size_t ld, double *W, double *dinv)
{
    for (size_t kb = 0; kb < ncol; kb += 4) {
        size_t nb = ncol - kb < 4 ? ncol - kb : 4;
        /* rows kb..kb+nb: first the update from the finished rows l < kb,
         * four rows at once (block4_accum), from column kb on: the entries
         * left of the diagonal inside the 4 x 4 block become junk, which is
         * never read (rows are read from their diagonal on, or at columns
         * >= kb by later rows) and cleared at the end */
        block4_accum(nb, n - kb, W + kb * ld + kb, ld, W + kb * ld + kb, kb, -1.0, W + kb, 1, ld,
                     W + kb, ld);
#if defined(__GNUC__)
        if (nb == 4) {
            /* the 4 x 4 diagonal block in registers (hand-written hot kernel:
             * no loads or stores, no loops of varying length between the
             * four pivots), then the panel right of it, four columns at a
             * time: U_k,j = (W_k,j - sum_{kb <= l < k} U_l,k U_l,j) / U_k,k */
            double *w0 = W + kb * ld + kb, *w1 = w0 + ld, *w2 = w1 + ld, *w3 = w2 + ld;
            double s0, s1, s2, s3, rd0, rd1, rd2, rd3;
            /* The pivots by unscaled elimination, a_kj = W_kj - sum_{l<k}
             * a_lk a_lj / p_l, p_k = a_kk: the chain from one pivot to the
             * next runs through a division only; the square roots (U_kj =
             * a_kj / sqrt(p_k)) are off it. */
            double p0 = w0[0];
            if (!(p0 > 0))
                return -1;
            double i0 = inv_sqrt_r(p0, &s0, &rd0);
            double a01 = w0[1], a02 = w0[2], a03 = w0[3];
            double l01 = a01 * rd0, l02 = a02 * rd0, l03 = a03 * rd0;
            double p1 = w1[1] - l01 * a01;
            if (!(p1 > 0))
                return -1;
            double i1 = inv_sqrt_r(p1, &s1, &rd1);
            double a12 = w1[2] - l01 * a02, a13 = w1[3] - l01 * a03;
            double l12 = a12 * rd1, l13 = a13 * rd1;
            double p2 = w2[2] - l02 * a02 - l12 * a12;
            if (!(p2 > 0))
                return -1;
            double i2 = inv_sqrt_r(p2, &s2, &rd2);
            double a23 = w2[3] - l02 * a03 - l12 * a13;
            double l23 = a23 * rd2;
            double p3 = w3[3] - l03 * a03 - l13 * a13 - l23 * a23;
            if (!(p3 > 0))
                return -1;
            double i3 = inv_sqrt_r(p3, &s3, &rd3);
            (void)rd3;
            double u01 = a01 * i0, u02 = a02 * i0, u03 = a03 * i0;
            double u12 = a12 * i1, u13 = a13 * i1, u23 = a23 * i2;
            w0[0] = s0; w0[1] = u01; w0[2] = u02; w0[3] = u03;
            w1[0] = 0; w1[1] = s1; w1[2] = u12; w1[3] = u13;
            w2[0] = 0; w2[1] = 0; w2[2] = s2; w2[3] = u23;
            w3[0] = 0; w3[1] = 0; w3[2] = 0; w3[3] = s3;
            dinv[kb] = i0; dinv[kb + 1] = i1; dinv[kb + 2] = i2; dinv[kb + 3] = i3;
            size_t j = 4, nr = n - kb;
            for (; j + 4 <= nr; j += 4) {
                v4d r0, r1, r2, r3;
                memcpy(&r0, w0 + j, sizeof r0);
                memcpy(&r1, w1 + j, sizeof r1);
                memcpy(&r2, w2 + j, sizeof r2);
                memcpy(&r3, w3 + j, sizeof r3);
                r0 *= i0;
                r1 = (r1 - u01 * r0) * i1;
                r2 = (r2 - u02 * r0 - u12 * r1) * i2;
                r3 = (r3 - u03 * r0 - u13 * r1 - u23 * r2) * i3;
                memcpy(w0 + j, &r0, sizeof r0);
                memcpy(w1 + j, &r1, sizeof r1);
                memcpy(w2 + j, &r2, sizeof r2);
                memcpy(w3 + j, &r3, sizeof r3);
            }
            for (; j < nr; j++) {
                double r0 = w0[j] * i0;
                double r1 = (w1[j] - u01 * r0) * i1;
                double r2 = (w2[j] - u02 * r0 - u12 * r1) * i2;
                double r3 = (w3[j] - u03 * r0 - u13 * r1 - u23 * r2) * i3;
                w0[j] = r0; w1[j] = r1; w2[j] = r2; w3[j] = r3;
            }
            continue;
        }
#endif
        for (size_t k = kb; k < kb + nb; k++) {
            double *wk = W + k * ld + k;
            /* then the rows of this block above k */
            row_accum(n - kb, W + k * ld + kb, k - kb, -1.0, W + kb * ld + k, ld,
                      W + kb * ld + kb, ld);
            double d = wk[0];
            if (!(d > 0))
                return -1;
            double sq, inv = inv_sqrt(d, &sq);
            dinv[k] = inv;
            /* the row from column kb (junk left of k, d inv = sqrt(d) on the
             * diagonal) in the same 4-wide pieces as the next row's loads:
             * stores and loads of different offsets would defeat the
             * store-to-load forwarding on this critical path */
            double *wr = W + k * ld + kb;
            size_t j = 0;
#if defined(__GNUC__)
            v4d iv = { inv, inv, inv, inv };
            for (; j + 4 <= n - kb; j += 4) {
                v4d t;
                memcpy(&t, wr + j, sizeof t);
                t *= iv;
                memcpy(wr + j, &t, sizeof t);
            }
#endif
            for (; j < n - kb; j++)
                wr[j] *= inv;
            wk[0] = sq;
            for (j = kb; j < k; j++)
                W[k * ld + j] = 0;
        }
    }
    return 0;
}

/* Row value of constraint i at stage g: v = a_i^T [u; x]. */
static double row_value(const gait_mpc *m, const stage *g, size_t i, const double *u,
                        const double *x)
{
    if (i < m->nu)
        return u[i];
    size_t r = i - m->nu;
    double s = 0;
    for (size_t j = 0; j < m->nu; j++)
        s += g->E[r * m->nu + j] * u[j];
    for (size_t j = 0; j < m->nx; j++)
        s += g->D[r * m->nx + j] * x[j];
    return s;
}

/* Backward Riccati factorisation. Stage block, [u; x] order:
 *   W_k = [R S; S^T Q] + sum_i sig_i a_i a_i^T + [B A]^T P_{k+1} [B A] = L L^T
 * with P_{k+1} = L22_{k+1} L22_{k+1}^T, so that L22_k = chol(P_k) (the
 * Schur complement) falls out of the same factorisation.
 * mode: 0 plain, 1 with the barrier terms, 2 with the inputs u_F of
 * stage k fixed (g->fix) at their bounds c_F, eliminated exactly: the
 * stage problem min 1/2 z^T W z + g^T z s.t. z_F = c_F has the free part
 *   W_ff z_f = -(g_f + W_fF c_F),
 * so row and column F of W become unit vectors (L_FF = I, no coupling, and
 * the Schur complement is that of W_ff) and wc = W_{:F} c_F is added to the
 * gradient in riccati_solve, where g_F = -c_F then gives u_F = c_F.
 *
 * Partial refactorisation: W_k depends on stage k's data and on P_{k+1}
 * only, so the stages from N down to the first one whose data or fixed
 * inputs differ from those its L was made with (lmode, lfix) keep their L,
 * exactly; the recursion restarts there. An active-set round that fixes
 * inputs of the first few stages only (saturation comes from the current
 * deviation, at the start of the horizon) then refactorises those few.
 * Counted in n_factor when any stage is recomputed. */
static int stage_kept(const gait_mpc *m, const stage *g, int mode)
{
    if (mode == 1 || g->lmode < 0)
        return 0;
    int anyfix = 0;
    if (mode == 2)
        for (size_t i = 0; i < m->nu; i++)
            anyfix |= g->fix[i];
    if (!anyfix)
        return g->lmode == 0;
    return g->lmode == 2 && !memcmp(g->lfix, g->fix, m->nu);
}

HOT static int factorize(gait_mpc *m, int mode)
{
    int barrier = mode == 1;
    size_t nx = m->nx, nu = m->nu, nz = m->nz, N = m->N, ng = m->ng, ld = m->ld;
    /* terminal: P_N = Q_N (does not depend on the mode) */
    stage *t = &m->st[N];
    int redo = t->lmode < 0;
    if (redo) {
        m->n_factor++;
        for (size_t i = 0; i < nx; i++)
            for (size_t j = i; j < nx; j++)
                t->L[i * ld + j] = t->Q[j * nx + i]; /* upper from the lower of Q_N */
        if (chol_lower((nx + 3) & ~(size_t)3, nx, ld, t->L, t->Ldi)) /* zero padded: see gait_mpc_setup */
            return -1;
        t->lmode = 0;
    }
    size_t ldp = ld;
    for (size_t kk = N; kk-- > 0;) {
        stage *g = &m->st[kk];
        if (!redo && stage_kept(m, g, mode))
            continue;
        if (!redo)
            m->n_factor++;
        redo = 1;
        g->lmode = -1; /* until the factorisation below succeeds */
        /* U_{k+1} = Lp^T in the upper triangle, nx x nx, leading dimension ld */
        const double *Lp = kk + 1 == N ? t->L : m->st[kk + 1].L + nu * ld + nu;
        double *M = m->M;
        /* M = Lp^T [B A] (nx x nz): M[i][j] = sum_{l >= i} U[i][l] BA[l][j],
         * four rows of M at a time along the contiguous rows of BA, from
         * l = i for all four (U is zero below its diagonal: chol_lower) */
        for (size_t i = 0; i < nx; i += 4) {
            size_t ni = nx - i < 4 ? nx - i : 4;
            block4_accum(ni, ld, M + i * ld, ld, NULL, nx - i, 1.0, Lp + i * ldp + i, ldp, 1,
                         g->BA + i * ld, ld);
        }
        /* W = H + M^T M, upper triangle (chol_lower reads rows from the
         * diagonal on), four rows at a time from the 4-column block holding
         * the diagonal (the few entries left of it are not read). H: see
         * gait_mpc_update_cost. */
        double *W = g->L;
        /* stage 0: rows of U11 and U12 only (chol_lower's ncol below), in
         * whole blocks of four */
        size_t nrow = kk == 0 && ((nu + 3) & ~(size_t)3) < nz ? (nu + 3) & ~(size_t)3 : nz;
        for (size_t i = 0; i < nrow; i += 4) {
            size_t ni = nrow - i < 4 ? nrow - i : 4;
            block4_accum(ni, ld - i, W + i * ld + i, ld, g->H + i * ld + i, nx, 1.0, M + i, 1, ld,
                         M + i, ld);
        }
        if (barrier) {
            for (size_t i = 0; i < nu; i++)
                W[i * ld + i] += g->sig[i];
            for (size_t r = 0; r < ng; r++) {
                double sg = g->sig[nu + r];
                if (sg == 0)
                    continue;
                const double *E = g->E + r * nu, *D = g->D + r * nx;
                for (size_t i = 0; i < nz; i++) {
                    double ai = i < nu ? E[i] : D[i - nu];
                    if (ai == 0)
                        continue;
                    for (size_t j = i; j < nz; j++) { /* the upper triangle: chol_lower */
                        double aj = j < nu ? E[j] : D[j - nu];
                        W[i * ld + j] += sg * ai * aj;
                    }
                }
            }
        }
        int anyfix = 0;
        if (mode == 2)
            for (size_t i = 0; i < nu; i++)
                anyfix |= g->fix[i];
        if (anyfix) {
            double *wc = g->wc;
            for (size_t j = 0; j < nz; j++)
                wc[j] = 0;
            for (size_t i = 0; i < nu; i++) {
                if (!g->fix[i])
                    continue;
                double c = g->fix[i] < 0 ? g->lo[i] : g->hi[i];
                /* upper triangle: W_ji = W[j][i] for j < i, W[i][j] for j > i */
                for (size_t j = 0; j < i; j++) {
                    wc[j] += W[j * ld + i] * c;
                    W[j * ld + i] = 0;
                }
                for (size_t j = i + 1; j < nz; j++) {
                    wc[j] += W[i * ld + j] * c;
                    W[i * ld + j] = 0;
                }
                W[i * ld + i] = 1.0;
            }
        }
        if (chol_lower(ld, kk == 0 ? nu : nz, ld, W, g->Ldi))
            return -1;
        g->lmode = barrier ? -1 : anyfix ? 2 : 0;
        if (anyfix)
            memcpy(g->lfix, g->fix, nu);
    }
    return 0;
}

/* out = P v + p with P = U^T U (U upper n x n, leading dimension ld, zero
 * below the diagonal: see chol_lower): t = U v along the whole rows, then
 * out = p + U^T t accumulated in registers over them (axpys from the
 * diagonal on store and reload out at shifting offsets, which defeats
 * store-to-load forwarding). */
static inline ALWAYS_INLINE void p_times(size_t n, const double *U, size_t ld, const double *v,
                                         const double *p, double *restrict t,
                                         double *restrict out)
{
    matvec(n, n, U, ld, v, NULL, t);
    copy_vec(n, out, p);
    row_accum(n, out, n, 1.0, t, 1, U, ld);
}

/* The two triangular solves with U11 (nu x nu, stride ld, dinv = 1 /
 * diag): y <- U11^{-T} y (forward, column-wise along the rows of U11) and
 * y <- U11^{-1} y (back substitution). Each step needs the one before, so
 * they are latency bound; written for a constant n (TRI_CASES below) GCC
 * unrolls them and keeps y in registers: with a run-time n every y_j went
 * through a store and a reload per step, and the short inner loops were
 * mostly prologue. */
static inline ALWAYS_INLINE void tri_solve_t_n(size_t n, const double *U, size_t ld,
                                               const double *dinv, double *y)
{
    double v[GAIT_MPC_MAX_NU];
#pragma GCC unroll 8
    for (size_t i = 0; i < n; i++)
        v[i] = y[i];
#pragma GCC unroll 8
    for (size_t i = 0; i < n; i++) {
        double yi = v[i] * dinv[i];
        v[i] = yi;
#pragma GCC unroll 8
        for (size_t j = i + 1; j < n; j++)
            v[j] -= U[i * ld + j] * yi;
    }
#pragma GCC unroll 8
    for (size_t i = 0; i < n; i++)
        y[i] = v[i];
}

static inline ALWAYS_INLINE void tri_solve_n(size_t n, const double *U, size_t ld,
                                             const double *dinv, double *y)
{
    double v[GAIT_MPC_MAX_NU];
#pragma GCC unroll 8
    for (size_t i = 0; i < n; i++)
        v[i] = y[i];
#pragma GCC unroll 8
    for (size_t i = n; i-- > 0;) {
        double s = v[i];
#pragma GCC unroll 8
        for (size_t l = i + 1; l < n; l++)
            s -= U[i * ld + l] * v[l];
        v[i] = s * dinv[i];
    }
#pragma GCC unroll 8
    for (size_t i = 0; i < n; i++)
        y[i] = v[i];
}

#define TRI_CASES(f)                                                                      \
    switch (n) {                                                                          \
    case 1: f(1, U, ld, dinv, y); break;                                                  \
    case 2: f(2, U, ld, dinv, y); break;                                                  \
    case 3: f(3, U, ld, dinv, y); break;                                                  \
    case 4: f(4, U, ld, dinv, y); break;                                                  \
    case 5: f(5, U, ld, dinv, y); break;                                                  \
    case 6: f(6, U, ld, dinv, y); break;                                                  \
    case 7: f(7, U, ld, dinv, y); break;                                                  \
    case 8: f(8, U, ld, dinv, y); break;                                                  \
    default: f(n, U, ld, dinv, y); break;                                                 \
    }

static inline ALWAYS_INLINE void tri_solve_t(size_t n, const double *U, size_t ld,
                                             const double *dinv, double *y)
{
    TRI_CASES(tri_solve_t_n)
}

static inline ALWAYS_INLINE void tri_solve(size_t n, const double *U, size_t ld,
                                           const double *dinv, double *y)
{
    TRI_CASES(tri_solve_n)
}

/* Backward solve for the linear terms and forward rollout: writes the
 * Newton target (xp, up). With barrier, the stage gradient gets -a_i gam_i. */
HOT static void riccati_solve(gait_mpc *m, const double *x0, int mode)
{
    int barrier = mode == 1;
    size_t nx = m->nx, nu = m->nu, nz = m->nz, N = m->N, ng = m->ng, ld = m->ld;
    stage *t = &m->st[N];
    copy_vec(nx, t->p, t->q);
    for (size_t kk = N; kk-- > 0;) {
        stage *g = &m->st[kk];
        stage *gn = &m->st[kk + 1];
        const double *Lp = kk + 1 == N ? gn->L : gn->L + nu * ld + nu;
        /* pe = P_{k+1} b + p_{k+1} = Lp (Lp^T b) + p */
        double *pe = m->pe;
        p_times(nx, Lp, ld, g->b, gn->p, m->tmp, pe);
        /* gz = [r; q] - sum a_i gam_i + [B A]^T pe */
        double *gz = m->gz;
        for (size_t j = 0; j < nu; j++)
            gz[j] = g->r[j];
        for (size_t j = 0; j < nx; j++)
            gz[nu + j] = g->q[j];
        if (barrier) {
            for (size_t i = 0; i < nu; i++)
                gz[i] -= g->gam[i];
            for (size_t r = 0; r < ng; r++) {
                double c = g->gam[nu + r];
                if (c == 0)
                    continue;
                for (size_t j = 0; j < nu; j++)
                    gz[j] -= c * g->E[r * nu + j];
                for (size_t j = 0; j < nx; j++)
                    gz[nu + j] -= c * g->D[r * nx + j];
            }
        }
        row_accum(nz, gz, nx, 1.0, pe, 1, g->BA, ld);
        if (mode == 2 && g->lmode == 2) { /* a stage with no input fixed: no wc (see factorize) */
            for (size_t j = 0; j < nz; j++)
                gz[j] += g->wc[j];
            for (size_t i = 0; i < nu; i++)
                if (g->fix[i])
                    gz[i] = -(g->fix[i] < 0 ? g->lo[i] : g->hi[i]);
        }
        /* y1 = L11^{-1} g_u = U11^{-T} g_u (column-wise along the rows of
         * U11); p_k = g_x - L21 y1 = g_x - U12^T y1 */
        const double *U = g->L;
        double *y1 = g->y1;
        copy_vec(nu, y1, gz);
        tri_solve_t(nu, U, ld, g->Ldi, y1);
        copy_vec(nx, g->p, gz + nu);
        row_accum(nx, g->p, nu, -1.0, y1, 1, U + nu, ld);
    }
    /* forward: u = -L11^{-T} (L21^T x + y1) = -U11^{-1} (U12 x + y1), x+ = A x + B u + b */
    copy_vec(nx, m->st[0].xp, x0);
    for (size_t kk = 0; kk < N; kk++) {
        stage *g = &m->st[kk];
        const double *U = g->L;
        double *u = g->up, *x = g->xp;
        /* u = y1 + L21^T x = y1 + U12 x, then U11 u' = u (back substitution
         * along the rows of U11) */
        matvec(nu, nx, U + nu, ld, x, g->y1, u);
        tri_solve(nu, U, ld, g->Ldi, u);
        for (size_t i = 0; i < nu; i++)
            u[i] = -u[i];
        /* x+ = b + [B A] z, z = [u; x] = up (contiguous, see stage) */
        double *xn = m->st[kk + 1].xp;
        matvec(nx, nz, g->BA, ld, u, g->b, xn);
    }
}

/* J = sum_{k<N} (1/2 z_k^T H_k z_k + [r; q]_k^T z_k) + 1/2 x_N^T Q_N x_N + q_N^T x_N,
 * z = [u; x], with H z as dot products along the rows of the (symmetric,
 * both triangles) H, four rows at a time (matvec: the stages' sums are
 * independent, a row accumulation chained each over all nz rows): the
 * lower triangles of R, Q as the solver reads them. */
HOT static double objective(const gait_mpc *m)
{
    size_t nx = m->nx, nu = m->nu, nz = m->nz, ld = m->ld;
    double J = 0, *w = m->gz;
    for (size_t k = 0; k <= m->N; k++) {
        const stage *g = &m->st[k];
        const double *Hx = g->H + nu * ld;
        if (g->hdiag) {
            /* diagonal Q, R and no S (the tracking costs): 1/2 H_ii z_i^2 */
            const double *hx = g->hd + nu;
            double Ju = 0, Jx = 0;
            for (size_t i = 0; i < nx; i++)
                Jx += g->x[i] * (0.5 * hx[i] * g->x[i] + g->q[i]);
            if (k == m->N) {
                J += Jx;
                break;
            }
            for (size_t i = 0; i < nu; i++)
                Ju += g->u[i] * (0.5 * g->hd[i] * g->u[i] + g->r[i]);
            J += Ju + Jx;
            continue;
        }
        if (k == m->N) {
            matvec(nx, nx, Hx + nu, ld, g->x, NULL, w);
            for (size_t i = 0; i < nx; i++)
                J += g->x[i] * (0.5 * w[i] + g->q[i]);
            break;
        }
        matvec(nz, nz, g->H, ld, g->u, NULL, w); /* z = [u; x] = u */
        double Ju = 0, Jx = 0;
        for (size_t i = 0; i < nu; i++)
            Ju += g->u[i] * (0.5 * w[i] + g->r[i]);
        for (size_t i = 0; i < nx; i++)
            Jx += g->x[i] * (0.5 * w[nu + i] + g->q[i]);
        J += Ju + Jx;
    }
    return J;
}

/* fmax(acc, v) for an acc that is not NaN (a NaN v leaves acc), inline:
 * fmax is a libm call here, and these run over every bound of every stage */
static inline double max_acc(double acc, double v)
{
    return v > acc ? v : acc;
}

static int finite_vec(size_t n, const double *v)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

/* Largest alpha in (0, 1] with s + alpha ds >= 0 and l + alpha dl >= 0. */
HOT static double max_step(const gait_mpc *m, int use_aff)
{
    double a = 1.0;
    for (size_t k = 0; k < m->N; k++) {
        const stage *g = &m->st[k];
        for (size_t i = 0; i < m->nc; i++) {
            const double *ds[2] = { g->dsl, g->dsu }, *dl[2] = { g->dll, g->dlu };
            const double *s[2] = { g->sl, g->su }, *l[2] = { g->ll, g->lu };
            int fin[2] = { isfinite(g->lo[i]), isfinite(g->hi[i]) };
            (void)use_aff;
            for (int side = 0; side < 2; side++) {
                if (!fin[side])
                    continue;
                if (ds[side][i] < 0 && -s[side][i] / ds[side][i] < a)
                    a = -s[side][i] / ds[side][i];
                if (dl[side][i] < 0 && -l[side][i] / dl[side][i] < a)
                    a = -l[side][i] / dl[side][i];
            }
        }
    }
    return a;
}

/* Steps of slacks and multipliers from the Newton target (xp, up):
 *   ds_l = r_l + dv, ds_u = r_u - dv, dl = (-rc - l ds) / s
 * with rc = l s + corr - sigma mu (the caller's complementarity target). */
HOT static void slack_steps(gait_mpc *m, int corrector, double sigma_mu)
{
    for (size_t k = 0; k < m->N; k++) {
        stage *g = &m->st[k];
        for (size_t i = 0; i < m->nc; i++) {
            double vp = row_value(m, g, i, g->up, g->xp);
            double dv = vp - g->v[i];
            if (isfinite(g->lo[i])) {
                double rl = g->v[i] - g->lo[i] - g->sl[i];
                double rc = g->ll[i] * g->sl[i];
                if (corrector)
                    rc += g->dll[i] * g->dsl[i] - sigma_mu;
                double ds = rl + dv;
                g->dll[i] = (-rc - g->ll[i] * ds) / g->sl[i];
                g->dsl[i] = ds;
            } else {
                g->dsl[i] = g->dll[i] = 0;
            }
            if (isfinite(g->hi[i])) {
                double ru = g->hi[i] - g->v[i] - g->su[i];
                double rc = g->lu[i] * g->su[i];
                if (corrector)
                    rc += g->dlu[i] * g->dsu[i] - sigma_mu;
                double ds = ru - dv;
                g->dlu[i] = (-rc - g->lu[i] * ds) / g->su[i];
                g->dsu[i] = ds;
            } else {
                g->dsu[i] = g->dlu[i] = 0;
            }
        }
    }
}

/* Barrier weights and the linear corrections gam for a complementarity
 * target: gam = sig v + l_l - l_u - (rc_l + l_l r_l)/s_l + (rc_u + l_u r_u)/s_u
 * (rc = l s + corr - sigma mu; the affine predictor has corr = 0, sigma = 0). */
HOT static void barrier_terms(gait_mpc *m, int corrector, double sigma_mu)
{
    for (size_t k = 0; k < m->N; k++) {
        stage *g = &m->st[k];
        for (size_t i = 0; i < m->nc; i++) {
            double sig = 0, gam = 0, v = g->v[i];
            if (isfinite(g->lo[i])) {
                double w = g->ll[i] / g->sl[i];
                double rl = v - g->lo[i] - g->sl[i];
                double rc = g->ll[i] * g->sl[i];
                if (corrector)
                    rc += g->dll[i] * g->dsl[i] - sigma_mu;
                sig += w;
                gam += w * v + g->ll[i] - (rc + g->ll[i] * rl) / g->sl[i];
            }
            if (isfinite(g->hi[i])) {
                double w = g->lu[i] / g->su[i];
                double ru = g->hi[i] - v - g->su[i];
                double rc = g->lu[i] * g->su[i];
                if (corrector)
                    rc += g->dlu[i] * g->dsu[i] - sigma_mu;
                sig += w;
                gam += w * v - g->lu[i] + (rc + g->lu[i] * ru) / g->su[i];
            }
            g->sig[i] = sig;
            g->gam[i] = gam;
        }
    }
}

/* Primal-dual active-set rounds (Hintermueller, Ito & Kunisch 2002) from
 * the guess in g->fix: solve the equality-constrained QP with u_F = c_F
 * (one Riccati pass, factorize mode 2), then check KKT:
 *   primal: lo_i <= u_i <= hi_i for the free inputs, lg <= D x + E u <= ug;
 *   dual:   the multiplier of each fixed bound >= 0, from stationarity
 *           R_i u + S_i x + r_i + B_i^T lambda_{k+1} + mu_u - mu_l = 0,
 *           lambda_{k+1} = P_{k+1} x_{k+1} + p_{k+1} (the adjoint).
 * Both hold: (xp, up) is the exact optimum, 1 return. Otherwise violated
 * free bounds are fixed and wrong-signed fixed ones freed, up to `rounds`
 * times; 0 (and the interior point runs) if no round passes, or a general
 * row is violated (rows are never fixed). The multipliers go to dll / dlu
 * (the interior point's scratch). Writes L, xp, up only. */
HOT static int active_set_solve(gait_mpc *m, const double *x0, double tolg, int rounds)
{
    size_t nx = m->nx, nu = m->nu, ld = m->ld, N = m->N, nc = m->nc;
    int last = 0;
    for (int rd = 0; rd < rounds; rd++) {
        if (factorize(m, 2))
            return 0;
        riccati_solve(m, x0, 2);
        int changed = 0;
        for (size_t k = 0; k < N; k++) {
            stage *g = &m->st[k], *gn = &m->st[k + 1];
            if (!finite_vec(nu, g->up) || !finite_vec(nx, gn->xp))
                return 0;
            for (size_t i = nu; i < nc; i++) {
                double v = row_value(m, g, i, g->up, g->xp);
                if (v < g->lo[i] || v > g->hi[i])
                    return 0;
                g->dll[i] = g->dlu[i] = 0;
            }
            int anyfix = 0;
            for (size_t i = 0; i < nu; i++)
                anyfix |= g->fix[i];
            if (anyfix) {
                /* lambda = Lp (Lp^T x+) + p+ */
                const double *Lp = k + 1 == N ? gn->L : gn->L + nu * ld + nu;
                p_times(nx, Lp, ld, gn->xp, gn->p, m->tmp, m->pe);
            }
            for (size_t i = 0; i < nu; i++) {
                double u = g->up[i];
                g->dll[i] = g->dlu[i] = 0;
                if (g->fix[i]) {
                    const double *h = g->H + i * ld;
                    double gr = g->r[i];
                    for (size_t j = 0; j < nu; j++)
                        gr += h[j] * g->up[j];
                    for (size_t j = 0; j < nx; j++)
                        gr += h[nu + j] * g->xp[j];
                    for (size_t l = 0; l < nx; l++)
                        gr += g->BA[l * ld + i] * m->pe[l];
                    double mult = g->fix[i] < 0 ? gr : -gr;
                    if (mult < -tolg) {
                        g->fix[i] = 0;
                        changed++;
                    } else if (g->fix[i] < 0) {
                        g->dll[i] = max_acc(0.0, mult);
                    } else {
                        g->dlu[i] = max_acc(0.0, mult);
                    }
                } else if (u < g->lo[i]) {
                    g->fix[i] = -1;
                    changed++;
                } else if (u > g->hi[i]) {
                    g->fix[i] = 1;
                    changed++;
                }
            }
        }
        if (!changed)
            return 1;
        if (rd > 0 && changed >= last) /* not converging: leave it to the interior point */
            return 0;
        last = changed;
    }
    return 0;
}

/* The Newton target (xp, up) becomes the iterate (x, u): the buffers are
 * swapped, not copied (xp, up are scratch for the next solve). */
static void take_target(gait_mpc *m)
{
    for (size_t k = 0; k <= m->N; k++) {
        stage *g = &m->st[k];
        double *t = g->x;
        g->x = g->xp;
        g->xp = t;
        t = g->u;
        g->u = g->up;
        g->up = t;
    }
}

/* The active-set solution (xp, up, fix, dll, dlu) becomes the result. */
static void accept_active_set(gait_mpc *m, gait_mpc_info *info)
{
    size_t nu = m->nu, N = m->N, nc = m->nc, nact = 0;
    take_target(m);
    for (size_t k = 0; k < N; k++) {
        stage *g = &m->st[k];
        for (size_t i = 0; i < nc; i++) {
            double v = row_value(m, g, i, g->u, g->x);
            g->act[i] = i < nu ? g->fix[i] : 0;
            nact += g->act[i] != 0;
            g->ll[i] = isfinite(g->lo[i]) ? g->dll[i] : 0;
            g->lu[i] = isfinite(g->hi[i]) ? g->dlu[i] : 0;
            g->sl[i] = isfinite(g->lo[i]) ? v - g->lo[i] : 0;
            g->su[i] = isfinite(g->hi[i]) ? g->hi[i] - v : 0;
        }
    }
    m->have_warm = 1;
    info->status = GAIT_MPC_SOLVED;
    info->iter = 0;
    info->mu = 0;
    info->n_active = nact;
    info->active_set = 1;
    info->objective = objective(m);
}

/* Active-set rounds before the interior point, one factorisation each.
 * Rounds stop early when the number of changed bounds does not shrink (the
 * iteration cycles on heavily saturated problems, e.g. the benchmark's 98
 * of 120 inputs at a limit), so a bad guess costs about two. Measured on
 * the 7-link 0.4 s step: 4 rounds 48 factorisations per run, 2: 83, 1: 129. */
#define AS_ROUNDS 8

HOT static int solve(gait_mpc *m, const double *x0, gait_mpc_info *info)
{
    size_t nx = m->nx, nu = m->nu, N = m->N, nc = m->nc;
    info->iter = 0;
    info->mu = 0;
    info->n_active = 0;
    info->objective = NAN;
    info->active_set = 0;
    if (!finite_vec(nx, x0)) {
        info->status = GAIT_MPC_NONFINITE;
        return GAIT_OK;
    }
    size_t n_fin = 0; /* one-sided finite bounds */
    for (size_t k = 0; k < N; k++) {
        const stage *g = &m->st[k];
        if (g->bad_box || g->bad_gen) {
            info->status = GAIT_MPC_INFEASIBLE;
            return GAIT_OK;
        }
        n_fin += g->nfin_box + g->nfin_gen;
    }
    double gscale = 1.0; /* the tolerances' scale: needed with bounds only */
    for (size_t k = 0; k <= N && n_fin > 0; k++) {
        for (size_t i = 0; i < nx; i++)
            gscale = max_acc(gscale, fabs(m->st[k].q[i]));
        if (k < N)
            for (size_t i = 0; i < nu; i++)
                gscale = max_acc(gscale, fabs(m->st[k].r[i]));
    }
    double tol = m->set.tol;
    /* 0. the previous active set shifted one stage (the horizon moved by
     * one step), solved by active-set rounds: exact when KKT holds */
    int tried = 0;
    if (n_fin > 0 && m->set.warm_start && m->set.active_set) {
        int any = 0;
        for (size_t k = 0; k < N; k++) {
            stage *g = &m->st[k];
            const signed char *src = m->st[k + 1 < N ? k + 1 : k].gact;
            for (size_t i = 0; i < nu; i++) {
                g->fix[i] = (src[i] < 0 && isfinite(g->lo[i])) ? -1
                            : (src[i] > 0 && isfinite(g->hi[i])) ? 1 : 0;
                any |= g->fix[i];
            }
        }
        if (any) {
            tried = 1;
            if (active_set_solve(m, x0, tol * gscale, AS_ROUNDS)) {
                accept_active_set(m, info);
                return GAIT_OK;
            }
        }
    }
    /* 1. equality-constrained solution (the factorisation is kept while
     * A, B, Q, S, R do not change) */
    if (factorize(m, 0)) {
        info->status = GAIT_MPC_NOT_PD;
        return GAIT_OK;
    }
    riccati_solve(m, x0, 0);
    int feasible = 1, finite = 1;
    for (size_t k = 0; k <= N && finite; k++) {
        stage *g = &m->st[k];
        if (!finite_vec(nx, g->xp) || (k < N && !finite_vec(nu, g->up)))
            finite = 0;
        if (k == N || !finite || n_fin == 0)
            continue;
        for (size_t i = 0; i < nc && feasible; i++) {
            if (!isfinite(g->lo[i]) && !isfinite(g->hi[i]))
                continue;
            double v = row_value(m, g, i, g->up, g->xp);
            if (!(v > g->lo[i] && v < g->hi[i]))
                feasible = 0;
        }
    }
    if (!finite) {
        info->status = GAIT_MPC_NONFINITE;
        return GAIT_OK;
    }
    take_target(m);
    if (feasible || n_fin == 0) {
        for (size_t k = 0; k < N; k++) {
            memset(m->st[k].act, 0, nc);
            for (size_t i = 0; i < nc; i++)
                m->st[k].ll[i] = m->st[k].lu[i] = 0;
        }
        m->have_warm = 0;
        info->status = GAIT_MPC_SOLVED;
        info->objective = objective(m);
        return GAIT_OK;
    }
    /* 1b. active-set rounds from the bounds the equality solution violates */
    if (!tried && m->set.active_set) {
        int any = 0;
        for (size_t k = 0; k < N; k++) {
            stage *g = &m->st[k];
            for (size_t i = 0; i < nu; i++) {
                g->fix[i] = g->u[i] < g->lo[i] ? -1 : g->u[i] > g->hi[i] ? 1 : 0;
                any |= g->fix[i];
            }
        }
        if (any && active_set_solve(m, x0, tol * gscale, AS_ROUNDS)) {
            accept_active_set(m, info);
            return GAIT_OK;
        }
    }

    /* 2. interior point from the equality solution. Slacks at least kappa
     * inside (kappa = 0.2 of the bound span); multipliers warm-started
     * (shifted one stage) when the last solve was constrained, else 10.
     * Both picked on the benchmark problem and the tracking runs (kappa
     * 0.05 -> 0.2 and lambda 1 -> 10 cut the iterations by a third, random
     * test problems unchanged). (An estimate from the curvature of the
     * reduced cost, W_uu,ii times the violation, was tried: it overshoots
     * by orders of magnitude because clipping one input re-plans the whole
     * horizon, and doubled the iterations.) */
    for (size_t k = 0; k < N; k++) {
        stage *g = &m->st[k];
        const stage *src = (m->set.warm_start && m->have_warm) ? &m->st[k + 1 < N ? k + 1 : k] : NULL;
        for (size_t i = 0; i < nc; i++) {
            double v = row_value(m, g, i, g->u, g->x);
            g->v[i] = v;
            double span = (isfinite(g->lo[i]) && isfinite(g->hi[i])) ? g->hi[i] - g->lo[i] : 1.0;
            double kap = 0.2 * span;
            if (kap < 1e-6)
                kap = 1e-6;
            double wl = src ? max_acc(1e-2, src->ll[i]) : 10.0, wu = src ? max_acc(1e-2, src->lu[i]) : 10.0;
            g->sl[i] = isfinite(g->lo[i]) ? max_acc(kap, v - g->lo[i]) : 0;
            g->su[i] = isfinite(g->hi[i]) ? max_acc(kap, g->hi[i] - v) : 0;
            g->ll[i] = isfinite(g->lo[i]) ? wl : 0;
            g->lu[i] = isfinite(g->hi[i]) ? wu : 0;
        }
    }
    /* Initial stationarity residual: the equality solution is stationary
     * with zero multipliers, so r_d = sum a_i (l_u - l_l). It then shrinks
     * by (1 - alpha) per step, exactly, since stationarity is linear. */
    for (size_t k = 0; k < N; k++)
        memset(m->st[k].pfix, 2, nu); /* no iterate yet */
    double rd = 0;
    for (size_t k = 0; k < N; k++) {
        const stage *g = &m->st[k];
        for (size_t i = 0; i < nc; i++) {
            double d = fabs(g->lu[i] - g->ll[i]);
            if (i >= nu) {
                double an = 0;
                for (size_t j = 0; j < nu; j++)
                    an = max_acc(an, fabs(g->E[(i - nu) * nu + j]));
                for (size_t j = 0; j < nx; j++)
                    an = max_acc(an, fabs(g->D[(i - nu) * nx + j]));
                d *= an;
            }
            rd = max_acc(rd, d);
        }
    }
    gait_mpc_status status = GAIT_MPC_MAX_ITER;
    double mu = 0;
    int it;
    for (it = 0; it < m->set.max_iter; it++) {
        /* residuals and complementarity at the current iterate */
        double rp = 0, bscale = 1.0;
        mu = 0;
        for (size_t k = 0; k < N; k++) {
            stage *g = &m->st[k];
            for (size_t i = 0; i < nc; i++) {
                double v = row_value(m, g, i, g->u, g->x);
                g->v[i] = v;
                if (isfinite(g->lo[i])) {
                    rp = max_acc(rp, fabs(v - g->lo[i] - g->sl[i]));
                    mu += g->ll[i] * g->sl[i];
                    bscale = max_acc(bscale, fabs(g->lo[i]));
                }
                if (isfinite(g->hi[i])) {
                    rp = max_acc(rp, fabs(g->hi[i] - v - g->su[i]));
                    mu += g->lu[i] * g->su[i];
                    bscale = max_acc(bscale, fabs(g->hi[i]));
                }
            }
        }
        mu /= (double)n_fin;
        if (!isfinite(mu) || !isfinite(rp)) {
            status = GAIT_MPC_NONFINITE;
            break;
        }
        if (mu < tol * gscale && rp < tol * bscale && rd < tol * gscale) {
            status = GAIT_MPC_SOLVED;
            break;
        }
        /* predictor */
        barrier_terms(m, 0, 0);
        if (factorize(m, 1)) {
            status = GAIT_MPC_NOT_PD;
            break;
        }
        riccati_solve(m, x0, 1);
        slack_steps(m, 0, 0);
        double a_aff = max_step(m, 1);
        double mu_aff = 0;
        for (size_t k = 0; k < N; k++) {
            const stage *g = &m->st[k];
            for (size_t i = 0; i < nc; i++) {
                if (isfinite(g->lo[i]))
                    mu_aff += (g->ll[i] + a_aff * g->dll[i]) * (g->sl[i] + a_aff * g->dsl[i]);
                if (isfinite(g->hi[i]))
                    mu_aff += (g->lu[i] + a_aff * g->dlu[i]) * (g->su[i] + a_aff * g->dsu[i]);
            }
        }
        mu_aff /= (double)n_fin;
        double sg = mu_aff / mu;
        sg = sg * sg * sg;
        /* corrector: same matrix, new right-hand side */
        barrier_terms(m, 1, sg * mu);
        riccati_solve(m, x0, 1);
        slack_steps(m, 1, sg * mu);
        double a = 0.995 * max_step(m, 0);
        if (a > 1.0)
            a = 1.0;
        for (size_t k = 0; k <= N; k++) {
            stage *g = &m->st[k];
            for (size_t i = 0; i < nx; i++)
                g->x[i] += a * (g->xp[i] - g->x[i]);
            if (k == N)
                break;
            for (size_t i = 0; i < nu; i++)
                g->u[i] += a * (g->up[i] - g->u[i]);
            for (size_t i = 0; i < nc; i++) {
                g->sl[i] += a * g->dsl[i];
                g->su[i] += a * g->dsu[i];
                g->ll[i] += a * g->dll[i];
                g->lu[i] += a * g->dlu[i];
            }
        }
        rd *= 1.0 - a;
        if (!(a > 1e-12)) {
            status = GAIT_MPC_INFEASIBLE;
            it++;
            break;
        }
        /* Crossover: once the iterates' active set (l > s) has stopped
         * changing, solve the equality QP with it fixed; if that meets KKT
         * it is the exact optimum and the remaining iterations (which only
         * shrink mu towards tol) are skipped. One factorisation per try. */
        int same = 1, rows_active = 0;
        for (size_t k = 0; k < N; k++) {
            stage *g = &m->st[k];
            for (size_t i = 0; i < nc; i++) {
                signed char c = (isfinite(g->lo[i]) && g->ll[i] > g->sl[i]) ? -1
                                : (isfinite(g->hi[i]) && g->lu[i] > g->su[i]) ? 1 : 0;
                if (i >= nu) {
                    rows_active |= c != 0;
                    continue;
                }
                same &= c == g->pfix[i];
                g->pfix[i] = c;
            }
        }
        if (same && !rows_active && it >= 1 && m->set.active_set) {
            for (size_t k = 0; k < N; k++)
                memcpy(m->st[k].fix, m->st[k].pfix, nu);
            if (active_set_solve(m, x0, tol * gscale, 1)) {
                accept_active_set(m, info);
                info->iter = it + 1;
                return GAIT_OK;
            }
        }
    }
    info->iter = it;
    info->mu = mu;
    info->status = status;
    size_t nact = 0;
    for (size_t k = 0; k < N; k++) {
        stage *g = &m->st[k];
        for (size_t i = 0; i < nc; i++) {
            signed char a = 0;
            if (isfinite(g->lo[i]) && g->ll[i] > g->sl[i])
                a = -1;
            else if (isfinite(g->hi[i]) && g->lu[i] > g->su[i])
                a = 1;
            g->act[i] = a;
            nact += a != 0;
        }
    }
    info->n_active = nact;
    info->objective = objective(m);
    m->have_warm = status == GAIT_MPC_SOLVED;
    return GAIT_OK;
}

int gait_mpc_solve(gait_mpc *m, const double *x0, gait_mpc_info *info)
{
    if (!m || !x0 || !info)
        return GAIT_EINVAL;
    m->n_factor = 0;
    int rc = solve(m, x0, info);
    info->n_factor = m->n_factor;
    /* remember the box activity for the next guess, unless this problem
     * had no input bounds at all (then the last bounded one stays) */
    if (info->status == GAIT_MPC_SOLVED) {
        int bounded = 0;
        for (size_t k = 0; k < m->N; k++)
            bounded |= m->st[k].nfin_box > 0;
        if (bounded)
            for (size_t k = 0; k < m->N; k++)
                memcpy(m->st[k].gact, m->st[k].act, m->nu);
    }
    return rc;
}
