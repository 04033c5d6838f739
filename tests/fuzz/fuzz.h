/* Fuzz targets of the readers. Each target file defines the libFuzzer
 * entry point and, for the corpus-replay driver (driver.c, used when the
 * meson option `fuzzing` is false), where its corpus lives. */
#ifndef GAIT_FUZZ_H
#define GAIT_FUZZ_H

#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Corpus for the driver: files under GAIT_DATA/<fuzz_corpus_dir> (searched
 * two levels deep) whose names end in fuzz_corpus_suffix, at most
 * fuzz_corpus_max of them, plus the built-in seed. */
extern const char *const fuzz_corpus_dir;
extern const char *const fuzz_corpus_suffix;
extern const size_t fuzz_corpus_max;
extern const char fuzz_seed[];
extern const size_t fuzz_seed_len;
/* Extra seeds made at run time (e.g. a small C3D written by the library's
 * writer: cheap to mutate, and it holds every section). Returns a malloc'd
 * buffer or NULL. */
unsigned char *fuzz_extra_seed(size_t *len);

/* The daemon targets read their input as a stream of operations: bytes,
 * integers and raw IEEE bits, zero once the input is spent. */
typedef struct fuzz_in {
    const uint8_t *p;
    size_t n;
} fuzz_in;

static inline unsigned fuzz_u8(fuzz_in *b)
{
    if (!b->n)
        return 0;
    b->n--;
    return *b->p++;
}

static inline uint64_t fuzz_u64(fuzz_in *b)
{
    uint64_t u = 0;
    for (int i = 0; i < 8; i++)
        u = u << 8 | fuzz_u8(b);
    return u;
}

static inline double fuzz_f64(fuzz_in *b)
{
    uint64_t u = fuzz_u64(b);
    double d;
    __builtin_memcpy(&d, &u, sizeof d);
    return d;
}

static inline float fuzz_f32(fuzz_in *b)
{
    uint32_t u = (uint32_t) fuzz_u64(b);
    float x;
    __builtin_memcpy(&x, &u, sizeof x);
    return x;
}

#endif
