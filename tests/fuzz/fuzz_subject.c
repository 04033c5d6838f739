/* Fuzz target: Vicon subject parameters files (gait/subject.h: .mp lines
 * and .vsk XML through libxml2). Any input is an error with a message, or
 * parameters each NaN or within the plausible range the reader promises
 * (so that gait_trial_set_measures keeps them). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"
#include "gait/subject.h"

const char *const fuzz_corpus_dir = "none";
const char *const fuzz_corpus_suffix = ".none";
const size_t fuzz_corpus_max = 0;
const char fuzz_seed[] = "$Bodymass = 72.5\r\n$Height = 1780\r\n$LeftLegLength = 870\r\n"
                         "$RightLegLength = 875\r\n$LeftKneeWidth = 101\r\n$RightKneeWidth = 0\r\n"
                         "$LeftAnkleWidth = 70\r\n$MarkerDiameter = 14\r\n";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;

/* the same as a .vsk */
unsigned char *fuzz_extra_seed(size_t *len)
{
    static const char v[] =
        "<?xml version=\"1.0\"?><KinematicModel><Parameters>"
        "<Parameter NAME=\"Bodymass\" VALUE=\"72.5\"/><Parameter NAME=\"Height\" VALUE=\"1780\"/>"
        "<StaticParameter NAME=\"LeftKneeWidth\" VALUE=\"101\"/>"
        "<Parameter NAME=\"RightAnkleWidth\" VALUE=\"71\"/></Parameters></KinematicModel>";
    unsigned char *b = malloc(sizeof v - 1);
    if (b)
        memcpy(b, v, sizeof v - 1);
    *len = b ? sizeof v - 1 : 0;
    return b;
}

static void in(double v, double lo, double hi, const char *what)
{
    if (!isnan(v) && !(v >= lo && v <= hi)) {
        fprintf(stderr, "%s %g accepted\n", what, v);
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gait_error e;
    gait_subject_params p;
    if (gait_subject_params_read_mem(data, size, "fuzz.mp", &p, &e))
        return 0;
    in(p.mass_kg, 20.0, 300.0, "mass");
    in(p.height_m, 0.5, 2.5, "height");
    for (int s = 0; s < 2; s++) {
        in(p.measures.leg_length_m[s], 0.3, 1.4, "leg length");
        in(p.measures.knee_width_m[s], 0.04, 0.25, "knee width");
        in(p.measures.ankle_width_m[s], 0.03, 0.2, "ankle width");
    }
    in(p.measures.marker_diameter_m, 0.003, 0.05, "marker diameter");
    return 0;
}
