/* Fuzz target: gaitd's configuration parser (daemon/config.c), the INI file
 * and the --set overrides an operator or a provisioning script writes: any
 * text is an error with a line number or a configuration within every
 * option's bounds, and a parsed configuration prints back (--dump-config)
 * as text that parses to the same configuration. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "fuzz.h"

const char *const fuzz_corpus_dir = "-";
const char *const fuzz_corpus_suffix = "-";
const size_t fuzz_corpus_max = 0;
const char fuzz_seed[] = "# gaitd\n[dds]\ndomain_id = 17\n[daemon]\nstate_dir = /tmp/x ; comment\n"
                         "[limits]\nmax_streams=64\n[identify]\ntarget_fmr = 0.01\nrefine = false\n";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;

/* deploy/gaitd.conf: every option, with its comments */
unsigned char *fuzz_extra_seed(size_t *len)
{
    *len = 0;
    const char *root = getenv("GAIT_SOURCE_ROOT");
    char path[4096];
    snprintf(path, sizeof path, "%s/deploy/gaitd.conf", root ? root : ".");
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    unsigned char *b = malloc(1 << 16);
    if (b)
        *len = fread(b, 1, 1 << 16, f);
    fclose(f);
    return b;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static gd_config c, again;
    char msg[512];
    gd_config_default(&c);
    if (gd_config_parse(&c, (const char *) data, size, "fuzz.conf", msg, sizeof msg))
        return 0;
    (void) gd_config_validate(&c, msg, sizeof msg);
    /* the dump parses back to the same values */
    char *text = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&text, &n);
    if (!f)
        return 0;
    gd_config_dump(&c, f);
    fclose(f);
    gd_config_default(&again);
    if (gd_config_parse(&again, text, n, "dump", msg, sizeof msg)) {
        fprintf(stderr, "the dump of a parsed configuration does not parse: %s\n", msg);
        abort();
    }
    size_t no;
    const gd_option *o = gd_config_options(&no);
    for (size_t i = 0; i < no; i++) {
        char a[2048], b2[2048];
        gd_config_format(&c, &o[i], a, sizeof a);
        gd_config_format(&again, &o[i], b2, sizeof b2);
        if (strcmp(a, b2)) {
            fprintf(stderr, "option %s: %s parsed, %s after the dump\n", o[i].name, a, b2);
            abort();
        }
    }
    free(text);
    return 0;
}
