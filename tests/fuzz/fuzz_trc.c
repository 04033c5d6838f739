/* Fuzz target: OpenSim TRC reader. */
#include "fuzz.h"
#include "gait/trc.h"

const char *const fuzz_corpus_dir = "opensim";
const char *const fuzz_corpus_suffix = ".trc";
const size_t fuzz_corpus_max = 8;
const char fuzz_seed[] = "PathFileType\t4\t(X/Y/Z)\ts.trc\n"
                         "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
                         "60\t60\t2\t2\tmm\n"
                         "Frame#\tTime\tA\t\t\tB\t\t\n"
                         "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
                         "\n"
                         "1\t0\t1\t2\t3\t4\t5\t6\n"
                         "2\t0.0167\t1\t2\t3\t\t\t\n";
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
    if (gait_trc_read_mem(data, size, "fuzz.trc", &t, &e) == 0)
        gait_trial_free(t);
    return 0;
}
