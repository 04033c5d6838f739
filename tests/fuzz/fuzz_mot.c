/* Fuzz target: MOT/STO table reader and GRF -> force plates. */
#include "fuzz.h"
#include "gait/trc.h"

const char *const fuzz_corpus_dir = "opensim";
const char *const fuzz_corpus_suffix = "mot";
const size_t fuzz_corpus_max = 8;
const char fuzz_seed[] = "grf\nversion=1\nnRows=3\nnColumns=4\ninDegrees=yes\nendheader\n"
                         "time\tground_force_vx\tground_force_vy\tground_force_vz\n"
                         "0\t1\t700\t2\n0.1\t1\t710\t2\n0.2\t1\t720\t2\n";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;
unsigned char *fuzz_extra_seed(size_t *len)
{
    *len = 0;
    return NULL;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gait_error e;
    gait_table *g = NULL;
    if (gait_table_read_mem(data, size, "fuzz.mot", &g, &e) == 0) {
        gait_trial *t = NULL;
        if (gait_trial_create(&t, 10, 1, 100.0, &e) == 0) {
            gait_table_to_plates(g, t, &e);
            gait_trial_free(t);
        }
        gait_table_free(g);
    }
    return 0;
}
