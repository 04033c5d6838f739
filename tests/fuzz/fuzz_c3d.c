/* Fuzz target: C3D reader (header, parameters, data, plates, events), the
 * parameter accessors, and the writer on whatever the reader accepted
 * (inputs up to 128 KiB: the round trip doubles the cost of a run). */
#include <stdlib.h>

#include "fuzz.h"
#include "gait/c3d.h"

const char *const fuzz_corpus_dir = "c3d";
const char *const fuzz_corpus_suffix = ".c3d";
const size_t fuzz_corpus_max = 32;
/* header only: parameter block 2, key, nothing else */
const char fuzz_seed[] = "\x02\x50";
const size_t fuzz_seed_len = 2;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gait_error e;
    gait_c3d *c = NULL;
    if (gait_c3d_parse_mem(data, size, "fuzz.c3d", &c, &e) == 0) {
        for (size_t i = 0; i < gait_c3d_n_params(c); i++) {
            gait_c3d_param_info in;
            gait_c3d_param_info_at(c, i, &in);
            (void)gait_c3d_number(c, (int)i, 0);
            char s[64];
            size_t n = gait_c3d_n_strings(c, (int)i);
            if (n)
                gait_c3d_string(c, (int)i, n - 1, s, sizeof s);
        }
        gait_c3d_free(c);
    }
    gait_trial *t = NULL;
    if (gait_c3d_read_mem(data, size, "fuzz.c3d", &t, &e) == 0 && size <= (128u << 10)) {
        unsigned char *buf = NULL;
        size_t len = 0;
        if (gait_c3d_write_mem(t, &buf, &len, &e) == 0) {
            gait_trial *r = NULL;
            if (gait_c3d_read_mem(buf, len, "fuzz-rt.c3d", &r, &e) == 0)
                gait_trial_free(r);
            free(buf);
        }
    }
    gait_trial_free(t);
    return 0;
}
