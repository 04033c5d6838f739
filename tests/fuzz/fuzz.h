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

#endif
