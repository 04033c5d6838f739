/* Corpus-replay driver for the fuzz targets (when libFuzzer is not used):
 * runs the target on every corpus file, then on deterministic mutations of
 * them (truncations, byte flips, interesting bytes, mostly in the first 4
 * KiB where headers and parameters live) until MUTATIONS runs or BUDGET_S
 * seconds, whichever comes first; smaller inputs are picked more often. A crash or a sanitizer report fails the
 * test; the target's return value is not an error. */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "fuzz.h"

#define MUTATIONS 20000
#define BUDGET_S 3.0
#define MAX_FILES 64
#define MAX_BYTES (4u << 20)

typedef struct input {
    unsigned char *p;
    size_t n;
} input;

static input inputs[MAX_FILES + 1];
static size_t n_inputs;

static int ends_with(const char *s, const char *suf)
{
    size_t n = strlen(s), m = strlen(suf);
    return n >= m && !strcmp(s + n - m, suf);
}

static void add_file(const char *path)
{
    if (n_inputs >= fuzz_corpus_max || n_inputs >= MAX_FILES)
        return;
    FILE *f = fopen(path, "rb");
    if (!f)
        return;
    unsigned char *b = malloc(MAX_BYTES);
    size_t n = b ? fread(b, 1, MAX_BYTES, f) : 0;
    fclose(f);
    if (!b)
        return;
    inputs[n_inputs].p = b;
    inputs[n_inputs].n = n;
    n_inputs++;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* Sorted directory walk, depth <= 2, so that the corpus is deterministic. */
static void walk(const char *dir, int depth)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    char *names[512];
    size_t k = 0;
    struct dirent *de;
    while ((de = readdir(d)) != NULL && k < 512)
        if (de->d_name[0] != '.')
            names[k++] = strdup(de->d_name);
    closedir(d);
    qsort(names, k, sizeof names[0], cmp_str);
    for (size_t i = 0; i < k; i++) {
        char p[4096];
        snprintf(p, sizeof p, "%s/%s", dir, names[i]);
        struct stat st;
        if (stat(p, &st) == 0) {
            if (S_ISDIR(st.st_mode) && depth < 2)
                walk(p, depth + 1);
            else if (S_ISREG(st.st_mode) && ends_with(names[i], fuzz_corpus_suffix))
                add_file(p);
        }
        free(names[i]);
    }
}

static unsigned long long rng = 0x9e3779b97f4a7c15ull;
static unsigned long long next(void)
{
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return rng * 2685821657736338717ull;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(void)
{
    const char *data = getenv("GAIT_DATA");
    if (data && *data) {
        char dir[4096];
        snprintf(dir, sizeof dir, "%s/%s", data, fuzz_corpus_dir);
        walk(dir, 0);
    }
    size_t from_data = n_inputs;
    inputs[n_inputs].p = malloc(fuzz_seed_len + 1);
    memcpy(inputs[n_inputs].p, fuzz_seed, fuzz_seed_len);
    inputs[n_inputs].n = fuzz_seed_len;
    n_inputs++;

    unsigned char *extra;
    size_t extra_len = 0;
    if ((extra = fuzz_extra_seed(&extra_len)) != NULL && n_inputs <= MAX_FILES) {
        inputs[n_inputs].p = extra;
        inputs[n_inputs].n = extra_len;
        n_inputs++;
    }
    double t0 = now();
    for (size_t i = 0; i < n_inputs; i++)
        LLVMFuzzerTestOneInput(inputs[i].p, inputs[i].n);
    LLVMFuzzerTestOneInput((const uint8_t *)"", 0);

    size_t maxn = 0;
    for (size_t i = 0; i < n_inputs; i++)
        if (inputs[i].n > maxn)
            maxn = inputs[i].n;
    unsigned char *m = malloc(maxn + 1);
    static const unsigned char interesting[] = { 0x00, 0xff, 0x7f, 0x80, 0x01, 0xfe, 0x50, 0x54, 0x55, 0x56 };
    /* Small inputs run faster and still reach every code path: pick inputs
     * with weight 1 / (1 + (size / 8 KiB)^2) so that the budget buys more runs;
     * inputs over 256 KiB were replayed once above and are not mutated. */
    double wsum = 0, w[MAX_FILES + 1];
    for (size_t i = 0; i < n_inputs; i++)
        wsum += (w[i] = inputs[i].n > (256u << 10) ? 0.0 : 1.0 / (1.0 + pow((double)inputs[i].n / 8192.0, 2.0)));
    long runs = 0;
    for (; runs < MUTATIONS && now() - t0 < BUDGET_S; runs++) {
        double r = (double)(next() >> 11) / 9007199254740992.0 * wsum;
        size_t pick = 0;
        while (pick + 1 < n_inputs && (r >= w[pick] || w[pick] == 0.0))
            r -= w[pick++];
        const input *in = &inputs[pick];
        if (in->n == 0)
            continue;
        memcpy(m, in->p, in->n);
        size_t n = in->n;
        unsigned kind = (unsigned)(next() % 4);
        if (kind == 0) {
            n = (size_t)(next() % in->n); /* truncation */
        } else {
            int flips = 1 + (int)(next() % 8);
            for (int f = 0; f < flips; f++) {
                size_t head = in->n < 4096 ? in->n : 4096;
                size_t pos = (next() % 4 != 0) ? (size_t)(next() % head) : (size_t)(next() % in->n);
                if (kind == 1)
                    m[pos] = (unsigned char)next();
                else if (kind == 2)
                    m[pos] = interesting[next() % sizeof interesting];
                else
                    m[pos] ^= (unsigned char)(1u << (next() % 8));
            }
        }
        LLVMFuzzerTestOneInput(m, n);
    }
    printf("%s: %zu corpus files (+%zu seeds), %ld mutated inputs in %.2f s\n", fuzz_corpus_dir, from_data,
           n_inputs - from_data, runs, now() - t0);
    free(m);
    for (size_t i = 0; i < n_inputs; i++)
        free(inputs[i].p);
    return 0;
}
