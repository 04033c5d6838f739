/* Small dense kernels shared by mpc.c and sim.c (internal header). */
#ifndef GAIT_SIM_KERNELS_H
#define GAIT_SIM_KERNELS_H

#include <stddef.h>
#include <string.h>

/* w[0..n) += alpha sum_{l < nl} c[l cs] r[l ld + 0..n): a row of a matrix
 * product accumulated in registers, 16, 8 and 4 columns at a time (GCC
 * vector extensions: ymm registers in the AVX2 clone, pairs of xmm in the
 * portable one). Hand-written hot kernel: GCC does not keep the row in
 * registers across l for a run-time n. Measured on the 14-state, 6-input,
 * N = 20 benchmark: one unconstrained solve 46.9 -> 27.5 us (thread CPU,
 * min of 20 x 200), with the upper-triangle Cholesky of mpc.c. */
#if defined(__GNUC__)
typedef double v4d __attribute__((vector_size(32)));
#endif

#if defined(__GNUC__)
#define ALWAYS_INLINE __attribute__((always_inline))
#else
#define ALWAYS_INLINE
#endif
/* always inlined: so that each clone of its callers gets its own copy */
static inline ALWAYS_INLINE void row_accum(size_t n, double *restrict w, size_t nl, double alpha,
                             const double *restrict c, size_t cs, const double *restrict r,
                             size_t ld)
{
    size_t j = 0;
#if defined(__GNUC__)
    /* independent accumulators: the FMA latency, not the arithmetic,
     * bounds a single chain over l */
    for (; j + 16 <= n; j += 16) {
        v4d a0, a1, a2, a3, r0, r1, r2, r3;
        memcpy(&a0, w + j, sizeof a0);
        memcpy(&a1, w + j + 4, sizeof a1);
        memcpy(&a2, w + j + 8, sizeof a2);
        memcpy(&a3, w + j + 12, sizeof a3);
        for (size_t l = 0; l < nl; l++) {
            double cl = alpha * c[l * cs];
            v4d cv = { cl, cl, cl, cl };
            const double *rl = r + l * ld + j;
            memcpy(&r0, rl, sizeof r0);
            memcpy(&r1, rl + 4, sizeof r1);
            memcpy(&r2, rl + 8, sizeof r2);
            memcpy(&r3, rl + 12, sizeof r3);
            a0 += cv * r0;
            a1 += cv * r1;
            a2 += cv * r2;
            a3 += cv * r3;
        }
        memcpy(w + j, &a0, sizeof a0);
        memcpy(w + j + 4, &a1, sizeof a1);
        memcpy(w + j + 8, &a2, sizeof a2);
        memcpy(w + j + 12, &a3, sizeof a3);
    }
    for (; j + 8 <= n; j += 8) {
        v4d a0, a1, b0 = { 0, 0, 0, 0 }, b1 = { 0, 0, 0, 0 }, r0, r1;
        memcpy(&a0, w + j, sizeof a0);
        memcpy(&a1, w + j + 4, sizeof a1);
        size_t l = 0;
        for (; l + 2 <= nl; l += 2) {
            double cl = alpha * c[l * cs], cm = alpha * c[(l + 1) * cs];
            v4d cv = { cl, cl, cl, cl }, cw = { cm, cm, cm, cm };
            memcpy(&r0, r + l * ld + j, sizeof r0);
            memcpy(&r1, r + l * ld + j + 4, sizeof r1);
            a0 += cv * r0;
            a1 += cv * r1;
            memcpy(&r0, r + (l + 1) * ld + j, sizeof r0);
            memcpy(&r1, r + (l + 1) * ld + j + 4, sizeof r1);
            b0 += cw * r0;
            b1 += cw * r1;
        }
        for (; l < nl; l++) {
            double cl = alpha * c[l * cs];
            v4d cv = { cl, cl, cl, cl };
            memcpy(&r0, r + l * ld + j, sizeof r0);
            memcpy(&r1, r + l * ld + j + 4, sizeof r1);
            a0 += cv * r0;
            a1 += cv * r1;
        }
        a0 += b0;
        a1 += b1;
        memcpy(w + j, &a0, sizeof a0);
        memcpy(w + j + 4, &a1, sizeof a1);
    }
    for (; j + 4 <= n; j += 4) {
        v4d a0, b0 = { 0, 0, 0, 0 }, r0;
        memcpy(&a0, w + j, sizeof a0);
        size_t l = 0;
        for (; l + 2 <= nl; l += 2) {
            double cl = alpha * c[l * cs], cm = alpha * c[(l + 1) * cs];
            v4d cv = { cl, cl, cl, cl }, cw = { cm, cm, cm, cm };
            memcpy(&r0, r + l * ld + j, sizeof r0);
            a0 += cv * r0;
            memcpy(&r0, r + (l + 1) * ld + j, sizeof r0);
            b0 += cw * r0;
        }
        for (; l < nl; l++) {
            double cl = alpha * c[l * cs];
            v4d cv = { cl, cl, cl, cl };
            memcpy(&r0, r + l * ld + j, sizeof r0);
            a0 += cv * r0;
        }
        a0 += b0;
        memcpy(w + j, &a0, sizeof a0);
    }
#endif
    for (; j < n; j++) {
        /* four partial sums, again for the latency */
        double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
        size_t l = 0;
        for (; l + 4 <= nl; l += 4) {
            a0 += c[l * cs] * r[l * ld + j];
            a1 += c[(l + 1) * cs] * r[(l + 1) * ld + j];
            a2 += c[(l + 2) * cs] * r[(l + 2) * ld + j];
            a3 += c[(l + 3) * cs] * r[(l + 3) * ld + j];
        }
        double t = 0;
        for (; l < nl; l++)
            t += c[l * cs] * r[l * ld + j];
        w[j] += alpha * ((a0 + a1) + (a2 + a3) + t);
    }
}

#endif
