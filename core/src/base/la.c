#include "base/la.h"

#include <math.h>

void gait_la_gemv(size_t m, size_t n, const double *A, const double *x, double *y)
{
    for (size_t i = 0; i < m; i++) {
        double s = 0.0;
        const double *a = A + i * n;
        for (size_t j = 0; j < n; j++)
            s += a[j] * x[j];
        y[i] = s;
    }
}

void gait_la_gemv_acc(size_t m, size_t n, double alpha, const double *A, const double *x, double *y)
{
    for (size_t i = 0; i < m; i++) {
        double s = 0.0;
        const double *a = A + i * n;
        for (size_t j = 0; j < n; j++)
            s += a[j] * x[j];
        y[i] += alpha * s;
    }
}

void gait_la_gemv_t(size_t m, size_t n, const double *A, const double *x, double *y)
{
    for (size_t j = 0; j < n; j++)
        y[j] = 0.0;
    for (size_t i = 0; i < m; i++) {
        const double *a = A + i * n;
        double xi = x[i];
        for (size_t j = 0; j < n; j++)
            y[j] += a[j] * xi;
    }
}

void gait_la_gemm(size_t m, size_t k, size_t n, const double *A, const double *B, double *C)
{
    for (size_t i = 0; i < m; i++) {
        double *c = C + i * n;
        for (size_t j = 0; j < n; j++)
            c[j] = 0.0;
        for (size_t p = 0; p < k; p++) {
            double a = A[i * k + p];
            const double *b = B + p * n;
            for (size_t j = 0; j < n; j++)
                c[j] += a * b[j];
        }
    }
}

void gait_la_gemm_tn(size_t m, size_t k, size_t n, const double *A, const double *B, double *C)
{
    for (size_t i = 0; i < m * n; i++)
        C[i] = 0.0;
    for (size_t p = 0; p < k; p++) {
        const double *a = A + p * m;
        const double *b = B + p * n;
        for (size_t i = 0; i < m; i++) {
            double ai = a[i];
            double *c = C + i * n;
            for (size_t j = 0; j < n; j++)
                c[j] += ai * b[j];
        }
    }
}

void gait_la_gemm_nt(size_t m, size_t k, size_t n, const double *A, const double *B, double *C)
{
    for (size_t i = 0; i < m; i++)
        for (size_t j = 0; j < n; j++) {
            double s = 0.0;
            for (size_t p = 0; p < k; p++)
                s += A[i * k + p] * B[j * k + p];
            C[i * n + j] = s;
        }
}

/* A = L L^T, column by column (Cholesky-Banachiewicz). */
int gait_la_chol(size_t n, double *A)
{
    for (size_t j = 0; j < n; j++) {
        double d = A[j * n + j];
        for (size_t k = 0; k < j; k++)
            d -= A[j * n + k] * A[j * n + k];
        if (!(d > 0.0))
            return -1;
        d = sqrt(d);
        A[j * n + j] = d;
        for (size_t i = j + 1; i < n; i++) {
            double s = A[i * n + j];
            for (size_t k = 0; k < j; k++)
                s -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = s / d;
        }
    }
    return 0;
}

void gait_la_chol_solve(size_t n, const double *L, double *b)
{
    for (size_t i = 0; i < n; i++) {
        double s = b[i];
        for (size_t k = 0; k < i; k++)
            s -= L[i * n + k] * b[k];
        b[i] = s / L[i * n + i];
    }
    for (size_t ii = n; ii-- > 0;) {
        double s = b[ii];
        for (size_t k = ii + 1; k < n; k++)
            s -= L[k * n + ii] * b[k];
        b[ii] = s / L[ii * n + ii];
    }
}

void gait_la_chol_solve_mat(size_t n, size_t nrhs, const double *L, double *B)
{
    for (size_t c = 0; c < nrhs; c++) {
        for (size_t i = 0; i < n; i++) {
            double s = B[i * nrhs + c];
            for (size_t k = 0; k < i; k++)
                s -= L[i * n + k] * B[k * nrhs + c];
            B[i * nrhs + c] = s / L[i * n + i];
        }
        for (size_t ii = n; ii-- > 0;) {
            double s = B[ii * nrhs + c];
            for (size_t k = ii + 1; k < n; k++)
                s -= L[k * n + ii] * B[k * nrhs + c];
            B[ii * nrhs + c] = s / L[ii * n + ii];
        }
    }
}

int gait_la_lu(size_t n, double *A, int *piv)
{
    for (size_t k = 0; k < n; k++) {
        size_t p = k;
        double best = fabs(A[k * n + k]);
        for (size_t i = k + 1; i < n; i++)
            if (fabs(A[i * n + k]) > best) {
                best = fabs(A[i * n + k]);
                p = i;
            }
        piv[k] = (int)p;
        if (best == 0.0)
            return -1;
        if (p != k)
            for (size_t j = 0; j < n; j++) {
                double t = A[k * n + j];
                A[k * n + j] = A[p * n + j];
                A[p * n + j] = t;
            }
        for (size_t i = k + 1; i < n; i++) {
            double f = A[i * n + k] / A[k * n + k];
            A[i * n + k] = f;
            for (size_t j = k + 1; j < n; j++)
                A[i * n + j] -= f * A[k * n + j];
        }
    }
    return 0;
}

void gait_la_lu_solve(size_t n, const double *LU, const int *piv, double *b)
{
    for (size_t k = 0; k < n; k++) {
        size_t p = (size_t)piv[k];
        if (p != k) {
            double t = b[k];
            b[k] = b[p];
            b[p] = t;
        }
    }
    for (size_t i = 0; i < n; i++)
        for (size_t k = 0; k < i; k++)
            b[i] -= LU[i * n + k] * b[k];
    for (size_t ii = n; ii-- > 0;) {
        for (size_t k = ii + 1; k < n; k++)
            b[ii] -= LU[ii * n + k] * b[k];
        b[ii] /= LU[ii * n + ii];
    }
}

double gait_la_dot(size_t n, const double *a, const double *b)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++)
        s += a[i] * b[i];
    return s;
}

double gait_la_norm2(size_t n, const double *a)
{
    return sqrt(gait_la_dot(n, a, a));
}

double gait_la_max_rel_diff(size_t n, const double *a, const double *b, double floor)
{
    double worst = 0.0;
    for (size_t i = 0; i < n; i++) {
        double s = fmax(fmax(fabs(a[i]), fabs(b[i])), floor);
        double d = fabs(a[i] - b[i]) / s;
        if (d > worst || d != d)
            worst = d;
    }
    return worst;
}

/* k-th smallest of v[0..n) (0-based), v reordered: Wirth's selection,
 * O(n) on average. After it, v[0..k) <= v[k] <= v[k+1..n). */
static double select_kth(double *v, size_t n, size_t k)
{
    size_t lo = 0, hi = n - 1;
    while (lo < hi) {
        double x = v[k];
        size_t i = lo, j = hi;
        do {
            while (v[i] < x)
                i++;
            while (x < v[j])
                j--;
            if (i <= j) {
                double t = v[i];
                v[i] = v[j];
                v[j] = t;
                i++;
                if (j == 0)
                    break;
                j--;
            }
        } while (i <= j);
        if (j < k)
            lo = i;
        if (k < i)
            hi = j;
    }
    return v[k];
}

double gait_la_median(double *v, size_t n)
{
    if (!n)
        return NAN;
    double hi = select_kth(v, n, n / 2);
    if (n % 2)
        return hi;
    /* the lower middle value: the largest of v[0..n/2) */
    double lo = v[0];
    for (size_t i = 1; i < n / 2; i++)
        if (v[i] > lo)
            lo = v[i];
    return 0.5 * (lo + hi);
}
