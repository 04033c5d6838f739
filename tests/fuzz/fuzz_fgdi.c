/* Fuzz target: FGDI stride tables (gait/fgdi.h: `gait eval deviation
 * --dataset fgdi`, `gait normative --fgdi`). Any text is an error with a
 * message, or strides whose every curve value is NaN or an angle within
 * GAIT_FGDI_MAX_ABS_DEG, each of side 0 or 1. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fuzz.h"
#include "gait/fgdi.h"

const char *const fuzz_corpus_dir = "fgdi";
const char *const fuzz_corpus_suffix = ".csv";
const size_t fuzz_corpus_max = 2;
const char fuzz_seed[] =
    "SubjectStudyID,SessionName,TrialName,Side,VariableName,Dim,StrideID,GCpc_0,GCpc_1,GCpc_2,"
    "GCpc_3,GCpc_4,GCpc_5,GCpc_6,GCpc_7,GCpc_8,GCpc_9,GCpc_10,GCpc_11,GCpc_12,GCpc_13,GCpc_14,"
    "GCpc_15,GCpc_16,GCpc_17,GCpc_18,GCpc_19,GCpc_20,GCpc_21,GCpc_22,GCpc_23,GCpc_24,GCpc_25,"
    "GCpc_26,GCpc_27,GCpc_28,GCpc_29,GCpc_30,GCpc_31,GCpc_32,GCpc_33,GCpc_34,GCpc_35,GCpc_36,"
    "GCpc_37,GCpc_38,GCpc_39,GCpc_40,GCpc_41,GCpc_42,GCpc_43,GCpc_44,GCpc_45,GCpc_46,GCpc_47,"
    "GCpc_48,GCpc_49,GCpc_50,GCpc_51,GCpc_52,GCpc_53,GCpc_54,GCpc_55,GCpc_56,GCpc_57,GCpc_58,"
    "GCpc_59,GCpc_60,GCpc_61,GCpc_62,GCpc_63,GCpc_64,GCpc_65,GCpc_66,GCpc_67,GCpc_68,GCpc_69,"
    "GCpc_70,GCpc_71,GCpc_72,GCpc_73,GCpc_74,GCpc_75,GCpc_76,GCpc_77,GCpc_78,GCpc_79,GCpc_80,"
    "GCpc_81,GCpc_82,GCpc_83,GCpc_84,GCpc_85,GCpc_86,GCpc_87,GCpc_88,GCpc_89,GCpc_90,GCpc_91,"
    "GCpc_92,GCpc_93,GCpc_94,GCpc_95,GCpc_96,GCpc_97,GCpc_98,GCpc_99,GCpc_100\n"
    "1,\"S\",T,L,KneeAngles,2,1,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20,21,22,23,24,"
    "25,26,27,28,29,30,31,32,33,34,35,36,37,38,39,40,41,42,43,44,45,46,47,48,49,50,51,52,53,54,"
    "55,56,57,58,59,60,61,62,63,64,65,66,67,68,69,70,71,72,73,74,75,76,77,78,79,80,81,82,83,84,"
    "85,86,87,88,89,90,91,92,93,94,95,96,97,98,99,100,\n";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;
unsigned char *fuzz_extra_seed(size_t *len)
{
    *len = 0;
    return NULL;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gait_error e;
    gait_fgdi *t = NULL;
    if (gait_fgdi_parse((const char *)data, size, "fuzz.csv", &t, &e))
        return 0;
    for (size_t i = 0; i < gait_fgdi_n(t); i++) {
        const gait_fgdi_stride *s = gait_fgdi_get(t, i);
        if (s->side != 0 && s->side != 1)
            abort();
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
            for (int p = 0; p < GAIT_DEV_POINTS; p++)
                if (!isnan(s->curves[j][p]) && !(fabs(s->curves[j][p]) <= GAIT_FGDI_MAX_ABS_DEG)) {
                    fprintf(stderr, "stride %zu joint %d point %d: %g accepted\n", i, j, p,
                            s->curves[j][p]);
                    abort();
                }
    }
    gait_fgdi_free(t);
    return 0;
}
