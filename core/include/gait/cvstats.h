/* gaitid core: the OpenCV statistics shim (C++ behind extern "C").
 *
 * The only door from C to OpenCV's statistics: PCA (cv::PCA), symmetric
 * eigen-decomposition (cv::eigen), LDA (cv::LDA, unregularised; the
 * identification code uses its own regularised LDA on top of
 * gait_cv_eigen_sym), and the matching peers used by the benchmarks
 * (cv::BFMatcher NORM_L2 and cv::FlannBasedMatcher, knnMatch).
 *
 * All matrices are row-major, caller-owned; nothing here keeps state except
 * the opaque peer matcher. Exceptions never cross the boundary: an OpenCV
 * error becomes GAIT_ESINGULAR / GAIT_ENOMEM / GAIT_EINVAL with its message.
 */
#ifndef GAIT_CVSTATS_H
#define GAIT_CVSTATS_H

#include <stddef.h>

#include "gait/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* PCA of the n x d rows X (cv::PCA, DATA_AS_ROW). Keeps the smallest k such
 * that the first k eigenvalues hold at least `retain` (0..1] of the total
 * variance, and at most k_max (<= min(n, d)). Outputs: mean (d), basis
 * (k_max x d, rows = unit eigenvectors, descending eigenvalues), eigval
 * (k_max), *k_out = k. Rows beyond k are left untouched. */
int gait_cv_pca(const double *X, size_t n, size_t d, size_t k_max, double retain,
                double *mean, double *basis, double *eigval, size_t *k_out, gait_error *err);

/* Eigen-decomposition of the symmetric n x n A (cv::eigen): eigval
 * descending (n), eigvec rows (n x n) the unit eigenvectors. */
int gait_cv_eigen_sym(const double *A, size_t n, double *eigval, double *eigvec, gait_error *err);

/* Plain Fisher LDA (cv::LDA) of n x d rows with integer labels, k
 * components: W is k x d (rows = discriminant directions), eigval k.
 * Fails (GAIT_ESINGULAR) when the within-class scatter is singular, which
 * it is whenever n - classes < d: use the regularised LDA in gait/ident.h. */
int gait_cv_lda(const double *X, const int *labels, size_t n, size_t d, size_t k,
                double *W, double *eigval, gait_error *err);

/* Peer matchers for benchmarks and cross-checks. */
typedef enum gait_cv_matcher_kind {
    GAIT_CV_BF_L2 = 0, /* cv::BFMatcher(NORM_L2) */
    GAIT_CV_FLANN = 1  /* cv::FlannBasedMatcher (KD-trees, default parameters) */
} gait_cv_matcher_kind;

typedef struct gait_cv_matcher gait_cv_matcher;

/* Train on n rows of d floats (row stride `stride` floats, >= d). */
int gait_cv_matcher_setup(gait_cv_matcher **out, gait_cv_matcher_kind kind, const float *data,
                          size_t n, size_t d, size_t stride, gait_error *err);
/* k nearest rows of one query: idx (k), dist (k, Euclidean, not squared),
 * ascending. *n_out = number found (<= k). */
int gait_cv_matcher_knn(gait_cv_matcher *m, const float *query, size_t k, int *idx, float *dist,
                        size_t *n_out, gait_error *err);
void gait_cv_matcher_cleanup(gait_cv_matcher *m);

/* OpenCV's own worker threads (cv::setNumThreads; 0 = sequential, < 0 =
 * OpenCV's default); returns the previous count. Benchmarks use 0 to
 * compare single-thread throughput. */
int gait_cv_set_threads(int n);

#ifdef __cplusplus
}
#endif

#endif
