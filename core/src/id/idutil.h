/* Internal helpers of the identification area: byte blobs, small sorts. */
#ifndef GAIT_ID_IDUTIL_H
#define GAIT_ID_IDUTIL_H

#include <stddef.h>
#include <stdint.h>

/* A bounded little-endian writer/reader over a caller's buffer. With buf
 * NULL the writer only counts. ok drops to 0 on overflow. */
typedef struct gait_blob {
    unsigned char *buf;
    const unsigned char *rbuf;
    size_t cap, pos;
    int ok;
} gait_blob;

void gait_blob_put(gait_blob *b, const void *p, size_t n);
void gait_blob_u32(gait_blob *b, uint32_t v);
void gait_blob_u64(gait_blob *b, uint64_t v);
void gait_blob_f64(gait_blob *b, double v);
void gait_blob_get(gait_blob *b, void *p, size_t n);
uint32_t gait_blob_get_u32(gait_blob *b);
uint64_t gait_blob_get_u64(gait_blob *b);
double gait_blob_get_f64(gait_blob *b);

/* FNV-1a 64 of n bytes. */
uint64_t gait_fnv1a(const void *p, size_t n);

/* Ascending sort of doubles (NaN last). */
void gait_sort_doubles(double *x, size_t n);

#endif
