/* Signal processing on single series: zero-lag Butterworth, gap filling,
 * resampling, time normalisation. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/kin.h"
#include "kin/kin_internal.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* (sqrt(2) - 1)^(1/4): the frequency ratio at which the squared magnitude
 * of a 2nd-order Butterworth, 1 / (1 + r^4)^2, equals 1/2 (Winter's 0.802). */
#define KIN_FILTFILT_CORR 0.8022440138

int gait_butter2_design(double fc_hz, double rate_hz, double b[3], double a[3], gait_error *err)
{
    if (!b || !a || !(rate_hz > 0.0) || !(fc_hz > 0.0) || !(fc_hz < 0.5 * rate_hz))
        return gait_error_set(err, GAIT_EINVAL,
                              "butterworth: cut-off %g Hz must lie in (0, %g) at %g Hz",
                              fc_hz, 0.5 * rate_hz, rate_hz);
    /* Bilinear transform of H(s) = 1 / (s^2 + sqrt(2) s + 1) with the
     * pre-warped cut-off K = tan(pi fc / fs):
     *   H(z) = K^2 (1 + 2 z^-1 + z^-2) /
     *          ((1 + sqrt2 K + K^2) + 2 (K^2 - 1) z^-1 + (1 - sqrt2 K + K^2) z^-2) */
    kin_butter2_k(tan(M_PI * fc_hz / rate_hz), b, a);
    return GAIT_OK;
}

void kin_butter2_k(double K, double b[3], double a[3])
{
    double K2 = K * K, s2 = sqrt(2.0);
    double norm = 1.0 / (1.0 + s2 * K + K2);
    b[0] = K2 * norm;
    b[1] = 2.0 * b[0];
    b[2] = b[0];
    a[0] = 1.0;
    a[1] = 2.0 * (K2 - 1.0) * norm;
    a[2] = (1.0 - s2 * K + K2) * norm;
}

double gait_filtfilt_design_cutoff(double fc_hz, double rate_hz)
{
    if (!(rate_hz > 0.0) || !(fc_hz > 0.0) || !(fc_hz < 0.5 * rate_hz))
        return NAN;
    return rate_hz / M_PI * atan(tan(M_PI * fc_hz / rate_hz) / KIN_FILTFILT_CORR);
}

size_t gait_filtfilt_work_size(size_t n)
{
    return 3 * n + 4;
}

int kin_filter_setup(kin_filter *f, double fc_hz, double rate_hz)
{
    if (!(rate_hz > 0.0) || !(fc_hz > 0.0) || !(fc_hz < 0.5 * rate_hz))
        return GAIT_EINVAL;
    kin_butter2_k(tan(M_PI * fc_hz / rate_hz) / KIN_FILTFILT_CORR, f->b, f->a);
    /* 2 periods of the cut-off: the start transient of the pass (time
     * constant 1 / (zeta omega_c) = sqrt(2) / (2 pi fp), 0.17 periods of fc)
     * has decayed to exp(-12) ~ 6e-6 of the mismatch at the end by then. */
    f->pad = (size_t)ceil(2.0 * rate_hz / fc_hz);
    return GAIT_OK;
}

/* One causal pass over y[0..m) in place (direct form II transposed), the
 * state started in the steady state of y[0]:
 *   z2 = (b2 - a2) u, z1 = (b1 + b2 - a1 - a2) u  gives y = u for x = u. */
static void pass_fwd(const kin_filter *f, double *y, size_t m)
{
    const double b0 = f->b[0], b1 = f->b[1], b2 = f->b[2], a1 = f->a[1], a2 = f->a[2];
    double u = y[0];
    double z2 = (b2 - a2) * u, z1 = (b1 + b2 - a1 - a2) * u;
    for (size_t i = 0; i < m; i++) {
        double x = y[i];
        double o = b0 * x + z1;
        z1 = b1 * x - a1 * o + z2;
        z2 = b2 * x - a2 * o;
        y[i] = o;
    }
}

static void pass_bwd(const kin_filter *f, double *y, size_t m)
{
    const double b0 = f->b[0], b1 = f->b[1], b2 = f->b[2], a1 = f->a[1], a2 = f->a[2];
    double u = y[m - 1];
    double z2 = (b2 - a2) * u, z1 = (b1 + b2 - a1 - a2) * u;
    for (size_t i = m; i-- > 0;) {
        double x = y[i];
        double o = b0 * x + z1;
        z1 = b1 * x - a1 * o + z2;
        z2 = b2 * x - a2 * o;
        y[i] = o;
    }
}

void kin_filtfilt_run(const kin_filter *f, double *x, size_t n, size_t stride, double *work)
{
    if (n < 2)
        return;
    size_t pad = f->pad < n - 1 ? f->pad : n - 1;
    size_t m = n + 2 * pad;
    double *y = work;
    /* Odd reflection about the end samples: x(-k) = 2 x(0) - x(k), which
     * continues the local slope so that the pass starts without a step. */
    double x0 = x[0], xn = x[(n - 1) * stride];
    for (size_t k = 0; k < pad; k++)
        y[k] = 2.0 * x0 - x[(pad - k) * stride];
    for (size_t i = 0; i < n; i++)
        y[pad + i] = x[i * stride];
    for (size_t k = 0; k < pad; k++)
        y[pad + n + k] = 2.0 * xn - x[(n - 2 - k) * stride];
    pass_fwd(f, y, m);
    pass_bwd(f, y, m);
    for (size_t i = 0; i < n; i++)
        x[i * stride] = y[pad + i];
}

/* The same on L interleaved series at once, x[i * L + l]: one pass over the
 * frames updates the independent states of all lanes, which the compiler
 * vectorises (the recursion of one series alone is latency bound). Lanes
 * must be finite over [0, n) (a NaN stays in its own lane). work: (n + 2
 * pad) * L + 2 L doubles. Same arithmetic, lane by lane, as
 * kin_filtfilt_run. The forward pass reads the series in place (only the
 * reflected pads are built in work) and the backward pass writes the
 * series in place: no copy of the window in and out. */
/* One step of the direct form II transposed on the KIN_LANES lanes of a
 * frame, from in to out (rows that do not overlap), or in place. */
static inline void lanes_step(const kin_filter *f, const double *restrict in,
                              double *restrict out, double *restrict z1, double *restrict z2)
{
    const double b0 = f->b[0], b1 = f->b[1], b2 = f->b[2], a1 = f->a[1], a2 = f->a[2];
    for (size_t l = 0; l < KIN_LANES; l++) {
        double xi = in[l];
        double o = b0 * xi + z1[l];
        z1[l] = b1 * xi - a1 * o + z2[l];
        z2[l] = b2 * xi - a2 * o;
        out[l] = o;
    }
}

static inline void lanes_step_inplace(const kin_filter *f, double *restrict row,
                                      double *restrict z1, double *restrict z2)
{
    const double b0 = f->b[0], b1 = f->b[1], b2 = f->b[2], a1 = f->a[1], a2 = f->a[2];
    for (size_t l = 0; l < KIN_LANES; l++) {
        double xi = row[l];
        double o = b0 * xi + z1[l];
        z1[l] = b1 * xi - a1 * o + z2[l];
        z2[l] = b2 * xi - a2 * o;
        row[l] = o;
    }
}

KIN_HOT_CLONES
static void filtfilt_lanes(const kin_filter *f, double *x, size_t n, double *work)
{
    /* a compile-time lane count: the lane loops vectorise without remainder */
    enum { L = KIN_LANES };
    if (n < 2)
        return;
    const double b1 = f->b[1], b2 = f->b[2], a1 = f->a[1], a2 = f->a[2];
    size_t pad = f->pad < n - 1 ? f->pad : n - 1;
    size_t m = n + 2 * pad;
    double *restrict y = work;
    double z1[L], z2[L];
    for (size_t k = 0; k < pad; k++)
        for (size_t l = 0; l < L; l++)
            y[k * L + l] = 2.0 * x[l] - x[(pad - k) * L + l];
    for (size_t k = 0; k < pad; k++)
        for (size_t l = 0; l < L; l++)
            y[(pad + n + k) * L + l] = 2.0 * x[(n - 1) * L + l] - x[(n - 2 - k) * L + l];
    /* the steady state of the first input sample (the first pad sample, or
     * x[0] without pad) */
    for (size_t l = 0; l < L; l++) {
        double u = pad ? y[l] : x[l];
        z2[l] = (b2 - a2) * u;
        z1[l] = (b1 + b2 - a1 - a2) * u;
    }
    /* forward: input row i of the padded series is y[i] in the pads and
     * x[i - pad] inside; the output goes to y[i] */
    for (size_t i = 0; i < pad; i++)
        lanes_step_inplace(f, y + i * L, z1, z2);
    for (size_t i = pad; i < pad + n; i++)
        lanes_step(f, x + (i - pad) * L, y + i * L, z1, z2);
    for (size_t i = pad + n; i < m; i++)
        lanes_step_inplace(f, y + i * L, z1, z2);
    for (size_t l = 0; l < L; l++) {
        double u = y[(m - 1) * L + l];
        z2[l] = (b2 - a2) * u;
        z1[l] = (b1 + b2 - a1 - a2) * u;
    }
    /* backward over the end pad (its output is not kept: written in
     * place), then over the series, written back to x */
    for (size_t i = m; i-- > pad + n;)
        lanes_step_inplace(f, y + i * L, z1, z2);
    for (size_t i = pad + n; i-- > pad;)
        lanes_step(f, y + i * L, x + (i - pad) * L, z1, z2);
}

/* The clones are dispatched inside this file: clang before 17 names the
 * dispatcher of a cloned function "<name>.ifunc", so that other files
 * could not call it by its name. */
void kin_filtfilt_lanes(const kin_filter *f, double *x, size_t n, double *work)
{
    filtfilt_lanes(f, x, n, work);
}

int gait_filtfilt(double *x, size_t n, size_t stride, double fc_hz, double rate_hz, double *work,
                  gait_error *err)
{
    kin_filter f;
    if (!x || stride == 0)
        return gait_error_set(err, GAIT_EINVAL, "filtfilt: NULL series or zero stride");
    if (kin_filter_setup(&f, fc_hz, rate_hz) != GAIT_OK)
        return gait_error_set(err, GAIT_EINVAL,
                              "filtfilt: cut-off %g Hz must lie in (0, %g) at %g Hz", fc_hz,
                              0.5 * rate_hz, rate_hz);
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i * stride]))
            return gait_error_set(err, GAIT_ENONFINITE,
                                  "filtfilt: sample %zu is not finite (fill gaps first)", i);
    double *own = NULL;
    if (!work) {
        own = malloc(gait_filtfilt_work_size(n) * sizeof *own);
        if (!own)
            return gait_error_set(err, GAIT_ENOMEM, "filtfilt: no memory for %zu samples", n);
        work = own;
    }
    kin_filtfilt_run(&f, x, n, stride, work);
    free(own);
    return GAIT_OK;
}

/* Lagrange interpolation through (t[k], v[k]), k < m, evaluated at s. */
static double lagrange(const double *t, const double *v, int m, double s)
{
    double r = 0.0;
    for (int k = 0; k < m; k++) {
        double l = 1.0;
        for (int q = 0; q < m; q++)
            if (q != k)
                l *= (s - t[q]) / (t[k] - t[q]);
        r += l * v[k];
    }
    return r;
}

void gait_fill_gaps(double *x, size_t n, size_t stride, size_t max_gap, size_t *n_filled)
{
    size_t filled = 0;
    size_t i = 0;
    while (i < n) {
        if (isfinite(x[i * stride])) {
            i++;
            continue;
        }
        size_t g0 = i;
        while (i < n && !isfinite(x[i * stride]))
            i++;
        size_t g1 = i; /* gap [g0, g1) */
        if (g0 == 0 || g1 == n || g1 - g0 > max_gap)
            continue;
        /* The cubic through the two valid samples each side of the gap
         * reproduces any cubic exactly; with one valid sample on a side the
         * order drops (quadratic, then linear). */
        double t[4], v[4];
        int m = 0;
        if (g0 >= 2 && isfinite(x[(g0 - 2) * stride])) {
            t[m] = (double)(g0 - 2);
            v[m++] = x[(g0 - 2) * stride];
        }
        t[m] = (double)(g0 - 1);
        v[m++] = x[(g0 - 1) * stride];
        t[m] = (double)g1;
        v[m++] = x[g1 * stride];
        if (g1 + 1 < n && isfinite(x[(g1 + 1) * stride])) {
            t[m] = (double)(g1 + 1);
            v[m++] = x[(g1 + 1) * stride];
        }
        for (size_t k = g0; k < g1; k++)
            x[k * stride] = lagrange(t, v, m, (double)k);
        filled += g1 - g0;
    }
    if (n_filled)
        *n_filled = filled;
}

void gait_resample(const double *x, size_t n, double rate_in, double *y, size_t ny, double rate_out)
{
    if (!x || !y || n == 0 || !(rate_in > 0.0) || !(rate_out > 0.0)) {
        for (size_t i = 0; y && i < ny; i++)
            y[i] = NAN;
        return;
    }
    for (size_t i = 0; i < ny; i++) {
        double s = (double)i * rate_in / rate_out;
        if (s > (double)(n - 1)) {
            y[i] = NAN;
            continue;
        }
        size_t k = (size_t)s;
        if (k >= n - 1) {
            y[i] = x[n - 1];
            continue;
        }
        double u = s - (double)k;
        /* Catmull-Rom: cubic Hermite with slopes (x[k+1] - x[k-1]) / 2;
         * one-sided at the ends. */
        double p1 = x[k], p2 = x[k + 1];
        double p0 = k > 0 ? x[k - 1] : 2.0 * p1 - p2;
        double p3 = k + 2 < n ? x[k + 2] : 2.0 * p2 - p1;
        double u2 = u * u, u3 = u2 * u;
        y[i] = 0.5 * ((2.0 * p1) + (-p0 + p2) * u + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u2 +
                      (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * u3);
    }
}

void gait_time_normalise(const double *x, size_t n, size_t stride, double *y, size_t m)
{
    if (m == 0)
        return;
    if (n == 0) {
        for (size_t i = 0; i < m; i++)
            y[i] = NAN;
        return;
    }
    for (size_t i = 0; i < m; i++) {
        double s = m > 1 ? (double)i * (double)(n - 1) / (double)(m - 1) : 0.0;
        size_t k = (size_t)s;
        if (k >= n - 1) {
            y[i] = x[(n - 1) * stride];
            continue;
        }
        double u = s - (double)k;
        y[i] = (1.0 - u) * x[k * stride] + u * x[(k + 1) * stride];
    }
}

void kin_tn_setup(kin_tn_table *t, size_t n, size_t m)
{
    t->n = n;
    t->m = m < GAIT_STRIDE_POINTS ? m : GAIT_STRIDE_POINTS;
    for (size_t i = 0; i < t->m; i++) {
        double s = t->m > 1 ? (double)i * (double)(n - 1) / (double)(t->m - 1) : 0.0;
        size_t k = (size_t)s;
        t->k[i] = k;
        t->u[i] = s - (double)k;
    }
}

void kin_tn_apply(const kin_tn_table *t, const double *x, size_t stride, double *y)
{
    const size_t n = t->n;
    for (size_t i = 0; i < t->m; i++) {
        size_t k = t->k[i];
        if (k >= n - 1) {
            y[i] = x[(n - 1) * stride];
            continue;
        }
        double u = t->u[i];
        y[i] = (1.0 - u) * x[k * stride] + u * x[(k + 1) * stride];
    }
}
