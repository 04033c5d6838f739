#include "idutil.h"

#include <stdlib.h>
#include <string.h>

void gait_blob_put(gait_blob *b, const void *p, size_t n)
{
    if (!b->ok)
        return;
    if (b->buf) {
        if (n > b->cap - b->pos) {
            b->ok = 0;
            return;
        }
        memcpy(b->buf + b->pos, p, n);
    }
    b->pos += n;
}

/* The formats are little-endian; this host order check keeps them portable. */
static int host_le(void)
{
    const uint16_t one = 1;
    unsigned char c;
    memcpy(&c, &one, 1);
    return c == 1;
}

static void swap_bytes(unsigned char *p, size_t n)
{
    for (size_t i = 0; i < n / 2; i++) {
        unsigned char t = p[i];
        p[i] = p[n - 1 - i];
        p[n - 1 - i] = t;
    }
}

void gait_blob_u32(gait_blob *b, uint32_t v)
{
    unsigned char c[4];
    memcpy(c, &v, 4);
    if (!host_le())
        swap_bytes(c, 4);
    gait_blob_put(b, c, 4);
}

void gait_blob_u64(gait_blob *b, uint64_t v)
{
    unsigned char c[8];
    memcpy(c, &v, 8);
    if (!host_le())
        swap_bytes(c, 8);
    gait_blob_put(b, c, 8);
}

void gait_blob_f64(gait_blob *b, double v)
{
    uint64_t u;
    memcpy(&u, &v, 8);
    gait_blob_u64(b, u);
}

void gait_blob_get(gait_blob *b, void *p, size_t n)
{
    if (!b->ok || n > b->cap - b->pos) {
        b->ok = 0;
        memset(p, 0, n);
        return;
    }
    memcpy(p, b->rbuf + b->pos, n);
    b->pos += n;
}

uint32_t gait_blob_get_u32(gait_blob *b)
{
    unsigned char c[4];
    gait_blob_get(b, c, 4);
    if (!host_le())
        swap_bytes(c, 4);
    uint32_t v;
    memcpy(&v, c, 4);
    return v;
}

uint64_t gait_blob_get_u64(gait_blob *b)
{
    unsigned char c[8];
    gait_blob_get(b, c, 8);
    if (!host_le())
        swap_bytes(c, 8);
    uint64_t v;
    memcpy(&v, c, 8);
    return v;
}

double gait_blob_get_f64(gait_blob *b)
{
    uint64_t u = gait_blob_get_u64(b);
    double v;
    memcpy(&v, &u, 8);
    return v;
}

uint64_t gait_fnv1a(const void *p, size_t n)
{
    const unsigned char *c = p;
    uint64_t h = 1469598103934665603ULL;
    for (size_t i = 0; i < n; i++) {
        h ^= c[i];
        h *= 1099511628211ULL;
    }
    return h;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    if (x != x)
        return (y != y) ? 0 : 1;
    if (y != y)
        return -1;
    return (x > y) - (x < y);
}

void gait_sort_doubles(double *x, size_t n)
{
    if (x && n > 1)
        qsort(x, n, sizeof *x, cmp_double);
}
