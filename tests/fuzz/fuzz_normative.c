/* Fuzz target: the normative reference reader (Schwartz2008.json layout,
 * cJSON): gaitd's normative_file and `gait normative`, a file a lab may
 * build itself, and its kinetics (`gait report`'s corridors). Any text is
 * an error with a message, or a reference whose every value is finite with
 * non-negative SDs. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fuzz.h"
#include "gait/normative.h"

const char *const fuzz_corpus_dir = "normative";
const char *const fuzz_corpus_suffix = ".json";
const size_t fuzz_corpus_max = 2;
const char fuzz_seed[] =
    "{\"Schwartz2008\": {\"Free\": {\"KneeAngles\": {\"X\": [[0, 1, 3], [50, 2, 6], [100, 1, 3]]},"
    " \"HipAngles\": {\"X\": [[0, 20, 30], [100, 20, 30]]}, \"AnkleAngles\": {\"X\": [[0, -5, 5]]},"
    " \"PelvisAngles\": {\"X\": [[0, 8, 12], [100, 8, 12]]},"
    " \"AnkleMoment\": {\"X\": [[0, -12, 7], [50, 948, 1424], [100, 0, 1]]},"
    " \"HipPower\": {\"Z\": [[0, -0.2, 0.3], [100, 0, 0.1]]}}}}";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;
unsigned char *fuzz_extra_seed(size_t *len)
{
    *len = 0;
    return NULL;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static gait_normative ref;
    static gait_normative_kinetics kin;
    gait_error e;
    if (gait_normative_parse_schwartz_kinetics((const char *) data, size, "fuzz.json", "Free",
                                               &kin, &e) == 0)
        for (int j = 0; j < GAIT_NORM_KJ; j++)
            for (int k = 0; k < 2; k++)
                for (int p = 0; p < GAIT_DEV_POINTS && (kin.present & (1u << (2 * j + k))); p++)
                    if (!isfinite(kin.mean[j][k][p]) || !isfinite(kin.sd[j][k][p]) ||
                        kin.sd[j][k][p] < 0) {
                        fprintf(stderr, "kinetics %d/%d point %d: mean %g sd %g accepted\n", j,
                                k, p, kin.mean[j][k][p], kin.sd[j][k][p]);
                        abort();
                    }
    if (gait_normative_parse_schwartz((const char *) data, size, "fuzz.json", "Free", &ref, &e))
        return 0;
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        if (!(ref.joints & (1u << j)))
            continue;
        for (int p = 0; p < GAIT_DEV_POINTS; p++)
            if (!isfinite(ref.mean[j][p]) || !isfinite(ref.sd[j][p]) || ref.sd[j][p] < 0) {
                fprintf(stderr, "joint %d point %d: mean %g sd %g accepted\n", j, p,
                        ref.mean[j][p], ref.sd[j][p]);
                abort();
            }
    }
    return 0;
}
