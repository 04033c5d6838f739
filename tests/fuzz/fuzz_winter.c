/* Fuzz target: Winter's table reader, and format dispatch on the same
 * bytes (gait_trial_read_mem reaches every reader). */
#include "fuzz.h"
#include "gait/io.h"
#include "gait/winter.h"

const char *const fuzz_corpus_dir = "bmc";
const char *const fuzz_corpus_suffix = "WinterTableA1.txt";
const size_t fuzz_corpus_max = 1;
const char fuzz_seed[] = "'FRAME' 'TIME' 'A' 'B'\n'N' 'S' 'X' 'Y' 'X' 'Y'\n1 0 1 2 3 4\n2 0.014 1 2 3 4\n";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;
unsigned char *fuzz_extra_seed(size_t *len)
{
    *len = 0;
    return NULL;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gait_error e;
    gait_trial *t = NULL;
    if (gait_winter_read_mem(data, size, "fuzz.txt", &t, &e) == 0)
        gait_trial_free(t);
    t = NULL;
    if (gait_trial_read_mem(data, size, "fuzz.txt", &t, &e) == 0)
        gait_trial_free(t);
    return 0;
}
