#include "iotest.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char dir[256];
static char path[1024];
static char names[64][128];
static int n_names;

const char *iotest_write(const char *name, const void *data, size_t len)
{
    if (!dir[0]) {
        const char *tmp = getenv("TMPDIR");
        snprintf(dir, sizeof dir, "%s/gait-io-XXXXXX", tmp && *tmp ? tmp : "/tmp");
        if (!mkdtemp(dir)) {
            dir[0] = '\0';
            return NULL;
        }
    }
    snprintf(path, sizeof path, "%.255s/%.255s", dir, name);
    FILE *f = fopen(path, "wb");
    if (!f)
        return NULL;
    if (len && fwrite(data, 1, len, f) != len) {
        fclose(f);
        return NULL;
    }
    fclose(f);
    if (n_names < 64)
        snprintf(names[n_names++], sizeof names[0], "%s", name);
    return path;
}

void iotest_cleanup(void)
{
    if (!dir[0])
        return;
    for (int i = 0; i < n_names; i++) {
        snprintf(path, sizeof path, "%.255s/%.127s", dir, names[i]);
        remove(path);
    }
    rmdir(dir);
    dir[0] = '\0';
    n_names = 0;
}
