/* Fuzz target: side tables (gait/fgdi.h: `gait eval deviation --dataset
 * fgdi --sides`, the walker -> deviating side CSV). Any text is an error
 * with a message, or a table of at most GAIT_FGDI_MAX_SIDE_ROWS walkers
 * whose every lookup, of any session name (here: pieces of the input
 * itself), is -1, 0 or 1. The input's length modulo 4 picks the side
 * column: auto (twice: NULL and ""), or a name the seeds use. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"
#include "gait/fgdi.h"

const char *const fuzz_corpus_dir = "fgdi";
const char *const fuzz_corpus_suffix = ".csv";
const size_t fuzz_corpus_max = 2;
const char fuzz_seed[] =
    "Subject Code,Age(yrs),Amputation side,Note\n"
    "TF01,26,Right,\"a, b\"\n"
    "TF05,72,Left,\n"
    "TF06,60,-\n"
    ",,,\n";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;
unsigned char *fuzz_extra_seed(size_t *len)
{
    static const char pd[] = "\xEF\xBB\xBFID,ON - UPDRS-III asymmetry,OFF - UPDRS-III asymmetry\n"
                             "SUB01,Left,Right\nSUB02,Undetermined,L\n";
    unsigned char *p = malloc(sizeof pd - 1);
    if (!p) {
        *len = 0;
        return NULL;
    }
    memcpy(p, pd, sizeof pd - 1);
    *len = sizeof pd - 1;
    return p;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const columns[4] = { NULL, "Amputation side", "OFF - UPDRS-III asymmetry",
                                            "" };
    const char *column = columns[size % 4];
    const char *text = (const char *)data;
    size_t n = size;
    gait_error e;
    gait_fgdi_sides *t = NULL;
    if (gait_fgdi_sides_parse(text, n, "fuzz.csv", column, &t, &e)) {
        if (!e.msg[0])
            abort();
        return 0;
    }
    if (gait_fgdi_sides_n(t) == 0 || gait_fgdi_sides_n(t) > GAIT_FGDI_MAX_SIDE_ROWS)
        abort();
    static const char *const fixed[] = { "TF01", "SUB01_off", "SUB01_on", "SUB02_ON", "x_", "_",
                                         "a_b_c", "" };
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++) {
        int s = gait_fgdi_sides_lookup(t, fixed[i]);
        if (s < -1 || s > 1)
            abort();
    }
    /* the input's own words as session names: its keys among them */
    char w[64];
    size_t k = 0;
    for (size_t i = 0; i <= n && i < 4096; i++) {
        char c = i < n ? text[i] : ',';
        if (c == ',' || c == '\n' || k == sizeof w - 1) {
            w[k] = 0;
            int s = gait_fgdi_sides_lookup(t, w);
            if (s < -1 || s > 1)
                abort();
            k = 0;
        } else {
            w[k++] = c ? c : ' ';
        }
    }
    gait_fgdi_sides_free(t);
    return 0;
}
