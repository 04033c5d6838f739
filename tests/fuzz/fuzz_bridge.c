/* Fuzz target: the text stream of `gait bridge` (clients/bridgein.c), as
 * the command reads it: lines, the first one not skipped the header, the
 * rest rows; a header of joints or of labelled markers (with force
 * columns or not), every value of a parsed row finite or NaN, its valid
 * joints and feet within the header's. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bridgein.h"
#include "fuzz.h"

const char *const fuzz_corpus_dir = "-";
const char *const fuzz_corpus_suffix = "-";
const size_t fuzz_corpus_max = 0;
const char fuzz_seed[] =
    "# seed\n"
    "time,hip_l.x,hip_l.y,hip_l.z,knee_l.x,knee_l.y,knee_l.z,ankle_r_x,ankle_r_y,ankle_r_z\n"
    "0.00,0.1,0.9,0.2,0.1,0.5,0.2,0.3,0.1,0.2\n"
    "0.01,0.1,0.9,,nan,0.5,-,0.3,0.1,0.2\n"
    "0.02;1;2\n"
    "0.03,1e308,1e-308,-0,0x1p3,1,2,3,4,5\n"
    "time,hip_l.x,hip_l.y,hip_l.z,force_l.x,force_l.y,force_l.z,cop_l.x,cop_l.y,cop_l.z\n"
    "0.04,0.1,0.9,0.2,10,700,-5,250,0,40\n"
    "0.05,0.1,0.9,0.2,,,,,,\n";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;
/* a marker header, as `gait inspect --csv` writes one */
unsigned char *fuzz_extra_seed(size_t *len)
{
    static const char m[] =
        "frame,time,Bob:LASI_x,Bob:LASI_y,Bob:LASI_z,RASI.x,RASI.y,RASI.z,SACR:x,SACR:y,SACR:z\n"
        "0,0.00,101.5,900.25,7,-3,,nan,1,2,3\n"
        "1,0.01,101.5,900.25,7,-3,4,5,1,2\n";
    unsigned char *b = malloc(sizeof m - 1);
    if (b)
        memcpy(b, m, sizeof m - 1);
    *len = b ? sizeof m - 1 : 0;
    return b;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gb_format f;
    gb_row r;
    char msg[512];
    int have = 0;
    size_t i = 0;
    while (i < size) {
        const uint8_t *nl = memchr(data + i, '\n', size - i);
        size_t len = nl ? (size_t)(nl - (data + i)) + 1 : size - i;
        const char *line = (const char *)data + i;
        i += len;
        if (gb_skip(line, len))
            continue;
        if (!have) {
            if (gb_header(&f, line, len, msg, sizeof msg) != 0)
                return 0;
            if (f.n_cols < 1 || f.n_cols > GB_COLS_MAX ||
                (f.markers ? f.n_items < 1 || f.n_items > GB_MARKERS_MAX || f.joint_mask
                           : !f.joint_mask || f.n_items != gait_v1_JOINT_COUNT))
                abort();
            for (int k = 0; k < f.n_items && f.markers; k++)
                if (!memchr(f.label[k], '\0', GB_LABEL_MAX) || !f.label[k][0])
                    abort();
            f.scale = 1e-3;
            have = 1;
            continue;
        }
        if (gb_row_parse(&f, line, len, &r, msg, sizeof msg) != 0)
            continue;
        if ((r.valid_mask & ~f.joint_mask) || (f.time_col >= 0 && !isfinite(r.t)))
            abort();
        if (f.markers && r.valid_mask)
            abort();
        if (r.force_mask & ~f.force_sides)
            abort();
        for (int sd = 0; sd < 2; sd++)
            for (int q = 0; q < 6; q++)
                if (isinf(r.force[sd][q]) || (((r.force_mask >> sd) & 1u) && !isfinite(r.force[sd][q])))
                    abort();
        for (int j = 0; j < f.n_items; j++)
            for (int a = 0; a < 3; a++)
                if (isinf(r.xyz[j][a]))
                    abort();
    }
    return 0;
}
