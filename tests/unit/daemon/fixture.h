/* Fixtures of the daemon's unit tests (test_engine, test_oom). */
#ifndef GAITD_TEST_FIXTURE_H
#define GAITD_TEST_FIXTURE_H

#include <stddef.h>
#include <stdint.h>

#include "engine.h"
#include "gait/kin.h"
#include "store.h"

/* A left stride of made-up sinusoidal curves (the right ankle unknown). */
void dfx_make_stride(gait_stride *s);
/* A standard normal draw (splitmix64 and Box-Muller, state *x). */
double dfx_gauss(uint64_t *x);
/* Random raw signatures around per-subject means (means: ns x
 * GAIT_SIG_DIM, filled): ns subjects "s00".. x nt templates (sides
 * alternating) into DIR/g.db, the last n_old subjects under the previous
 * signature version, then e trained on them. The store stays open. */
gd_store *dfx_gallery_v(gd_engine *e, const char *dir, size_t ns, size_t nt, double *means,
                        uint64_t *seed, size_t n_old);
gd_store *dfx_gallery(gd_engine *e, const char *dir, size_t ns, size_t nt, double *means,
                      uint64_t *seed);
/* Close the store, delete its files and dir, free means. */
void dfx_gallery_free(gd_store *st, const char *dir, double *means);
/* A Schwartz-like normative band (rows [percent, lo, hi]) into a new
 * temporary file (path: a mkstemp template, filled in). */
void dfx_write_band(char *path);
/* The same with a row every step percent (2: 51 rows, 20: 6). */
void dfx_write_band_rows(char *path, int step);

#endif
