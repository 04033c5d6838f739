/* Ballistic reference in closed form: see gait/ballistic.h for the equations. */
#include "gait/ballistic.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

struct gait_ballistic {
    size_t n;
    double B0[GAIT_BALLISTIC_MAX_DOF * GAIT_BALLISTIC_MAX_DOF];
    double R[GAIT_BALLISTIC_MAX_DOF * GAIT_BALLISTIC_MAX_DOF]; /* z = R x */
    double lambda[GAIT_BALLISTIC_MAX_DOF];                      /* Omega = diag */
    /* the solved boundary-value problem */
    gait_ballistic_status status;
    double T;
    double x0[GAIT_BALLISTIC_MAX_DOF], xT[GAIT_BALLISTIC_MAX_DOF];
    double ST[GAIT_BALLISTIC_MAX_DOF]; /* S_lambda(T) per mode */
};

static int all_finite(size_t n, const double *v)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

int gait_ballistic_setup(gait_ballistic **out, size_t n, const double *B0, const double *A0,
                         double g, gait_error *err)
{
    if (!out || !B0 || !A0 || n == 0 || n > GAIT_BALLISTIC_MAX_DOF)
        return gait_error_set(err, GAIT_EINVAL, "ballistic setup: need 1..%d coordinates and B0, A0",
                              GAIT_BALLISTIC_MAX_DOF);
    if (!isfinite(g) || !all_finite(n * n, B0) || !all_finite(n * n, A0))
        return gait_error_set(err, GAIT_ENONFINITE, "ballistic setup: non-finite B0, A0 or g");
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < i; j++)
            if (fabs(B0[i * n + j] - B0[j * n + i]) > 1e-9 * (fabs(B0[i * n + j]) + 1e-12) ||
                fabs(A0[i * n + j] - A0[j * n + i]) > 1e-9 * (fabs(A0[i * n + j]) + 1e-12))
                return gait_error_set(err, GAIT_EINVAL,
                                      "ballistic setup: B0 or A0 not symmetric at (%zu,%zu)", i, j);
    gait_ballistic *b = calloc(1, sizeof *b);
    if (!b)
        return gait_error_set(err, GAIT_ENOMEM, "ballistic setup: out of memory");
    b->n = n;
    memcpy(b->B0, B0, n * n * sizeof *B0);
    /* (g A) r = lambda B r, itype 1; dsygv normalises R^T B R = I. */
    double Bw[GAIT_BALLISTIC_MAX_DOF * GAIT_BALLISTIC_MAX_DOF];
    for (size_t i = 0; i < n * n; i++) {
        b->R[i] = g * A0[i];
        Bw[i] = B0[i];
    }
    lapack_int info = LAPACKE_dsygv(LAPACK_ROW_MAJOR, 1, 'V', 'U', (lapack_int)n, b->R,
                                    (lapack_int)n, Bw, (lapack_int)n, b->lambda);
    if (info != 0) {
        free(b);
        if (info > (lapack_int)n)
            return gait_error_set(err, GAIT_ESINGULAR,
                                  "ballistic setup: mass matrix B0 not positive definite (dsygv info %d)",
                                  (int)info);
        return gait_error_set(err, GAIT_ESINGULAR, "ballistic setup: dsygv failed (info %d)", (int)info);
    }
    b->status = GAIT_BALLISTIC_UNSOLVED;
    *out = b;
    return GAIT_OK;
}

void gait_ballistic_cleanup(gait_ballistic *b) { free(b); }

size_t gait_ballistic_n(const gait_ballistic *b) { return b ? b->n : 0; }
const double *gait_ballistic_lambda(const gait_ballistic *b) { return b ? b->lambda : NULL; }
const double *gait_ballistic_modes(const gait_ballistic *b) { return b ? b->R : NULL; }
gait_ballistic_status gait_ballistic_status_of(const gait_ballistic *b)
{
    return b ? b->status : GAIT_BALLISTIC_UNSOLVED;
}
double gait_ballistic_T(const gait_ballistic *b) { return b ? b->T : 0.0; }

void gait_ballistic_to_modal(const gait_ballistic *b, const double *z, double *x)
{
    /* x = R^T B z, because R^T B R = I. */
    size_t n = b->n;
    double Bz[GAIT_BALLISTIC_MAX_DOF];
    for (size_t i = 0; i < n; i++) {
        double s = 0;
        for (size_t j = 0; j < n; j++)
            s += b->B0[i * n + j] * z[j];
        Bz[i] = s;
    }
    for (size_t i = 0; i < n; i++) {
        double s = 0;
        for (size_t j = 0; j < n; j++)
            s += b->R[j * n + i] * Bz[j];
        x[i] = s;
    }
}

/* S(s) = sin(w s)/w (lambda = w^2 > 0), sh(w s)/w (lambda = -w^2 < 0), and
 * C(s) = S'(s) = cos / ch; S'' = -lambda S. Near lambda s^2 = 0 a series:
 * with u = lambda s^2 < 1e-4 the first omitted term is u^4/9! < 3e-22. */
static void sc(double lambda, double s, double Tref, double *S, double *C)
{
    double w = sqrt(fabs(lambda));
    if (w * Tref < GAIT_BALLISTIC_SERIES_WT) {
        double u = lambda * s * s;
        *S = s * (1.0 - u / 6.0 * (1.0 - u / 20.0 * (1.0 - u / 42.0)));
        *C = 1.0 - u / 2.0 * (1.0 - u / 12.0 * (1.0 - u / 30.0));
    } else if (lambda > 0) {
        *S = sin(w * s) / w;
        *C = cos(w * s);
    } else {
        *S = sinh(w * s) / w;
        *C = cosh(w * s);
    }
}

int gait_ballistic_solve(gait_ballistic *b, const double *z0, const double *zT, double T,
                         gait_ballistic_status *status, int *resonant_mode, gait_error *err)
{
    if (!b || !z0 || !zT || !status)
        return gait_error_set(err, GAIT_EINVAL, "ballistic solve: NULL argument");
    if (!(T > 0) || !isfinite(T))
        return gait_error_set(err, GAIT_EINVAL, "ballistic solve: step time T = %g must be positive", T);
    size_t n = b->n;
    if (!all_finite(n, z0) || !all_finite(n, zT))
        return gait_error_set(err, GAIT_ENONFINITE, "ballistic solve: non-finite boundary pose");
    double ST[GAIT_BALLISTIC_MAX_DOF];
    for (size_t i = 0; i < n; i++) {
        double C;
        sc(b->lambda[i], T, T, &ST[i], &C);
        double w = sqrt(fabs(b->lambda[i]));
        /* sin(w T) = w S(T); only oscillatory modes can vanish. */
        if (b->lambda[i] > 0 && w * T >= GAIT_BALLISTIC_SERIES_WT &&
            fabs(w * ST[i]) < GAIT_BALLISTIC_RESONANCE_TOL) {
            *status = GAIT_BALLISTIC_RESONANT;
            if (resonant_mode)
                *resonant_mode = (int)i;
            return GAIT_OK;
        }
    }
    gait_ballistic_to_modal(b, z0, b->x0);
    gait_ballistic_to_modal(b, zT, b->xT);
    memcpy(b->ST, ST, n * sizeof *ST);
    b->T = T;
    b->status = GAIT_BALLISTIC_OK;
    *status = GAIT_BALLISTIC_OK;
    if (resonant_mode)
        *resonant_mode = -1;
    return GAIT_OK;
}

int gait_ballistic_eval_modal(const gait_ballistic *b, double t, double *x, double *xd, double *xdd)
{
    if (!b || b->status != GAIT_BALLISTIC_OK)
        return GAIT_ESTATE;
    for (size_t i = 0; i < b->n; i++) {
        double St, Ct, Sr, Cr, lam = b->lambda[i];
        sc(lam, t, b->T, &St, &Ct);
        sc(lam, b->T - t, b->T, &Sr, &Cr);
        /* x(t) = [x(T) S(t) + x(0) S(T - t)] / S(T), x'' = -lambda x */
        double xi = (b->xT[i] * St + b->x0[i] * Sr) / b->ST[i];
        if (x)
            x[i] = xi;
        if (xd)
            xd[i] = (b->xT[i] * Ct - b->x0[i] * Cr) / b->ST[i];
        if (xdd)
            xdd[i] = -lam * xi;
    }
    return GAIT_OK;
}

int gait_ballistic_eval(const gait_ballistic *b, double t, double *z, double *zd, double *zdd)
{
    if (!b || b->status != GAIT_BALLISTIC_OK)
        return GAIT_ESTATE;
    size_t n = b->n;
    double x[GAIT_BALLISTIC_MAX_DOF], xd[GAIT_BALLISTIC_MAX_DOF], xdd[GAIT_BALLISTIC_MAX_DOF];
    gait_ballistic_eval_modal(b, t, x, xd, xdd);
    /* z = R x and its derivatives */
    for (size_t i = 0; i < n; i++) {
        double a = 0, v = 0, c = 0;
        for (size_t j = 0; j < n; j++) {
            double r = b->R[i * n + j];
            a += r * x[j];
            v += r * xd[j];
            c += r * xdd[j];
        }
        if (z)
            z[i] = a;
        if (zd)
            zd[i] = v;
        if (zdd)
            zdd[i] = c;
    }
    return GAIT_OK;
}
