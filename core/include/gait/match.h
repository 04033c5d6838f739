/* gaitid core: brute-force nearest-template search over a contiguous array.
 *
 * Templates are float rows, row-major, each row `stride` floats apart, with
 * stride a multiple of GAIT_MATCH_ALIGN_FLOATS (the padding floats must be
 * zero in both the templates and the query, so that they add nothing to the
 * distances). The array should be 64-byte aligned (gait_match_alloc).
 *
 * Nothing here allocates: the caller owns every buffer; the top-k selection
 * keeps its heap in the caller's output arrays.
 */
#ifndef GAIT_MATCH_H
#define GAIT_MATCH_H

#include <stddef.h>
#include <stdint.h>

#include "gait/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GAIT_MATCH_ALIGN_FLOATS 16u /* 64 bytes: one cache line, one AVX-512 register */
#define GAIT_MATCH_ALIGN_BYTES 64u

/* Row stride (floats) for templates of dimension dim: dim rounded up to a
 * multiple of GAIT_MATCH_ALIGN_FLOATS. */
size_t gait_match_stride(size_t dim);

/* 64-byte-aligned, zeroed buffer of n floats (free with gait_match_free);
 * NULL on failure. For set-up, not for the per-query path. */
float *gait_match_alloc(size_t n);
void gait_match_free(float *p);

/* Squared Euclidean distances of one query to all n rows: d2 has n entries. */
void gait_match_dist2(const float *gallery, size_t n, size_t stride, const float *query,
                      float *d2);

/* The k nearest rows (squared Euclidean), ascending by distance, ties by
 * index. idx and d2 have k entries; returns the number found, min(k, n). */
size_t gait_match_knn(const float *gallery, size_t n, size_t stride, const float *query, size_t k,
                      uint32_t *idx, float *d2);

/* Top-k of n scores where smaller is better, ascending: the selection used
 * by gait_match_knn, for a caller's own score array. */
size_t gait_match_topk(const float *score, size_t n, size_t k, uint32_t *idx, float *best);

#ifdef __cplusplus
}
#endif

#endif
