#include "dense_qp.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int dense_condense(const dense_ocp *p, const double *x0, double *H, double *f)
{
    size_t nx = p->nx, nu = p->nu, N = p->N, NU = N * nu;
    /* x_k = Xu U + xc, built forward from x_{k+1} = A x_k + B u_k + b */
    double *Xu = calloc(nx * NU, sizeof *Xu), *Xn = calloc(nx * NU, sizeof *Xn);
    double *xc = malloc(nx * sizeof *xc), *xn = malloc(nx * sizeof *xn);
    double *QX = malloc(nx * NU * sizeof *QX);
    if (!Xu || !Xn || !xc || !xn || !QX)
        return -1;
    memcpy(xc, x0, nx * sizeof *xc);
    memset(H, 0, NU * NU * sizeof *H);
    memset(f, 0, NU * sizeof *f);
    for (size_t k = 0; k <= N; k++) {
        const double *Q = p->Q[k], *q = p->q[k];
        /* 1/2 x^T Q x + q^T x with x = Xu U + xc */
        for (size_t i = 0; i < nx; i++)
            for (size_t j = 0; j < NU; j++) {
                double s = 0;
                for (size_t l = 0; l < nx; l++)
                    s += Q[i * nx + l] * Xu[l * NU + j];
                QX[i * NU + j] = s;
            }
        for (size_t i = 0; i < NU; i++)
            for (size_t j = 0; j < NU; j++) {
                double s = 0;
                for (size_t l = 0; l < nx; l++)
                    s += Xu[l * NU + i] * QX[l * NU + j];
                H[i * NU + j] += s;
            }
        for (size_t j = 0; j < NU; j++) {
            double s = 0;
            for (size_t l = 0; l < nx; l++) {
                double qx = q[l];
                for (size_t m = 0; m < nx; m++)
                    qx += Q[l * nx + m] * xc[m];
                s += Xu[l * NU + j] * qx;
            }
            f[j] += s;
        }
        if (k == N)
            break;
        const double *S = p->S[k], *R = p->R[k], *r = p->r[k];
        size_t o = k * nu;
        /* 1/2 u^T R u + u^T S x + r^T u */
        for (size_t i = 0; i < nu; i++) {
            for (size_t j = 0; j < nu; j++)
                H[(o + i) * NU + o + j] += R[i * nu + j];
            for (size_t j = 0; j < NU; j++) {
                double s = 0;
                for (size_t l = 0; l < nx; l++)
                    s += S[i * nx + l] * Xu[l * NU + j];
                H[(o + i) * NU + j] += s;
                H[j * NU + o + i] += s;
            }
            double s = r[i];
            for (size_t l = 0; l < nx; l++)
                s += S[i * nx + l] * xc[l];
            f[o + i] += s;
        }
        /* propagate */
        const double *A = p->A[k], *B = p->B[k], *b = p->b[k];
        for (size_t i = 0; i < nx; i++) {
            for (size_t j = 0; j < NU; j++) {
                double s = 0;
                for (size_t l = 0; l < nx; l++)
                    s += A[i * nx + l] * Xu[l * NU + j];
                Xn[i * NU + j] = s;
            }
            for (size_t j = 0; j < nu; j++)
                Xn[i * NU + o + j] += B[i * nu + j];
            double s = b ? b[i] : 0;
            for (size_t l = 0; l < nx; l++)
                s += A[i * nx + l] * xc[l];
            xn[i] = s;
        }
        memcpy(Xu, Xn, nx * NU * sizeof *Xu);
        memcpy(xc, xn, nx * sizeof *xc);
    }
    free(Xu);
    free(Xn);
    free(xc);
    free(xn);
    free(QX);
    return 0;
}

static int chol(size_t n, double *A)
{
    for (size_t j = 0; j < n; j++) {
        double d = A[j * n + j];
        for (size_t l = 0; l < j; l++)
            d -= A[j * n + l] * A[j * n + l];
        if (!(d > 0))
            return -1;
        d = sqrt(d);
        A[j * n + j] = d;
        for (size_t i = j + 1; i < n; i++) {
            double s = A[i * n + j];
            for (size_t l = 0; l < j; l++)
                s -= A[i * n + l] * A[j * n + l];
            A[i * n + j] = s / d;
        }
    }
    return 0;
}

static void chol_solve(size_t n, const double *L, double *x)
{
    for (size_t i = 0; i < n; i++) {
        double s = x[i];
        for (size_t l = 0; l < i; l++)
            s -= L[i * n + l] * x[l];
        x[i] = s / L[i * n + i];
    }
    for (size_t i = n; i-- > 0;) {
        double s = x[i];
        for (size_t l = i + 1; l < n; l++)
            s -= L[l * n + i] * x[l];
        x[i] = s / L[i * n + i];
    }
}

int dense_solve_unconstrained(size_t n, const double *H, const double *f, double *U)
{
    double *L = malloc(n * n * sizeof *L);
    if (!L)
        return -1;
    memcpy(L, H, n * n * sizeof *L);
    if (chol(n, L)) {
        free(L);
        return -1;
    }
    for (size_t i = 0; i < n; i++)
        U[i] = -f[i];
    chol_solve(n, L, U);
    free(L);
    return 0;
}

static double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

double dense_kkt_residual(size_t n, const double *H, const double *f, const double *lb,
                          const double *ub, const double *U)
{
    /* || U - P(U - grad) ||_inf : zero exactly at the box-QP optimum */
    double r = 0;
    for (size_t i = 0; i < n; i++) {
        double g = f[i];
        for (size_t j = 0; j < n; j++)
            g += H[i * n + j] * U[j];
        double lo = lb ? lb[i] : -INFINITY, hi = ub ? ub[i] : INFINITY;
        r = fmax(r, fabs(U[i] - clampd(U[i] - g, lo, hi)));
    }
    return r;
}

double dense_solve_box(size_t n, const double *H, const double *f, const double *lb,
                       const double *ub, double *U)
{
    /* Projected gradient with step 1/Lip (Lip >= lambda_max(H) by the
     * Gershgorin bound): monotone descent, converges for convex H. */
    double Lip = 0;
    for (size_t i = 0; i < n; i++) {
        double s = 0;
        for (size_t j = 0; j < n; j++)
            s += fabs(H[i * n + j]);
        Lip = fmax(Lip, s);
    }
    double *g = malloc(n * sizeof *g), *L = malloc(n * n * sizeof *L), *rhs = malloc(n * sizeof *rhs);
    size_t *fr = malloc(n * sizeof *fr);
    for (size_t i = 0; i < n; i++)
        U[i] = clampd(0, lb ? lb[i] : -INFINITY, ub ? ub[i] : INFINITY);
    for (int outer = 0; outer < 50; outer++) {
        for (int it = 0; it < 20000; it++) {
            for (size_t i = 0; i < n; i++) {
                double s = f[i];
                for (size_t j = 0; j < n; j++)
                    s += H[i * n + j] * U[j];
                g[i] = s;
            }
            for (size_t i = 0; i < n; i++)
                U[i] = clampd(U[i] - g[i] / Lip, lb ? lb[i] : -INFINITY, ub ? ub[i] : INFINITY);
        }
        /* exact solve on the active set found: free variables solve
         * H_ff U_f = -(f_f + H_fa U_a) */
        size_t nf = 0;
        for (size_t i = 0; i < n; i++) {
            double lo = lb ? lb[i] : -INFINITY, hi = ub ? ub[i] : INFINITY;
            if (U[i] > lo && U[i] < hi)
                fr[nf++] = i;
        }
        for (size_t a = 0; a < nf; a++) {
            double s = f[fr[a]];
            for (size_t j = 0; j < n; j++) {
                int isfree = 0;
                for (size_t c = 0; c < nf; c++)
                    if (fr[c] == j)
                        isfree = 1;
                if (!isfree)
                    s += H[fr[a] * n + j] * U[j];
            }
            rhs[a] = -s;
            for (size_t c = 0; c < nf; c++)
                L[a * nf + c] = H[fr[a] * n + fr[c]];
        }
        if (nf && chol(nf, L) == 0) {
            chol_solve(nf, L, rhs);
            int ok = 1;
            for (size_t a = 0; a < nf; a++) {
                double lo = lb ? lb[fr[a]] : -INFINITY, hi = ub ? ub[fr[a]] : INFINITY;
                if (rhs[a] < lo || rhs[a] > hi)
                    ok = 0;
            }
            if (ok) {
                double *Ut = malloc(n * sizeof *Ut);
                memcpy(Ut, U, n * sizeof *Ut);
                for (size_t a = 0; a < nf; a++)
                    Ut[fr[a]] = rhs[a];
                if (dense_kkt_residual(n, H, f, lb, ub, Ut) < dense_kkt_residual(n, H, f, lb, ub, U))
                    memcpy(U, Ut, n * sizeof *U);
                free(Ut);
            }
        }
        if (dense_kkt_residual(n, H, f, lb, ub, U) < 1e-11)
            break;
    }
    free(g);
    free(L);
    free(rhs);
    free(fr);
    return dense_kkt_residual(n, H, f, lb, ub, U);
}
