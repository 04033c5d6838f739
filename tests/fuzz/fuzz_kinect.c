/* Fuzz target: Kinect CSV reader. */
#include "fuzz.h"
#include "gait/kinect.h"

const char *const fuzz_corpus_dir = "kinect-ucalgary";
const char *const fuzz_corpus_suffix = "_N.csv";
const size_t fuzz_corpus_max = 6;
const char fuzz_seed[] = "Foot Left X, Y, Z\n"
                         "1,2,3,1,2,3,1,2,3,1,2,3,1,2,3,1,2,3,1,2,3,1,2,3,1,2,3,1,2,3,1,2,3,1,2,3,"
                         "1,2,3,1,2,3,1,2,3,1,2,3,1,2,3,1,2,3,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8\n";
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
    if (gait_kinect_read_mem(data, size, "fuzz.csv", &t, &e) == 0)
        gait_trial_free(t);
    return 0;
}
