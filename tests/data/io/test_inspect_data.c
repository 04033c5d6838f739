/* `gait inspect` on real files: --csv gives the same columns and values
 * (to 1e-4 of the scale) for every processor variant of a recording,
 * (the reader tests compare all six; here two per recording), --json holds
 * the expected counts, the strides between the file's own events
 * (--events file), exit codes, a truncated TRC refused. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "testutil.h"

static char gait_bin[4096];

/* Run `gait inspect <args>`, stdout into a malloc'd buffer; exit status. */
static int run(const char *args, char **out, size_t *len)
{
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "'%s' inspect %s 2>/dev/null", gait_bin, args);
    FILE *p = popen(cmd, "r");
    if (!p)
        return -1;
    size_t cap = 1 << 16, n = 0;
    char *b = malloc(cap);
    size_t r;
    while ((r = fread(b + n, 1, cap - n - 1, p)) > 0) {
        n += r;
        if (n + 1 >= cap) {
            cap *= 2;
            b = realloc(b, cap);
        }
    }
    b[n] = '\0';
    int st = pclose(p);
    if (out) {
        *out = b;
        *len = n;
    } else
        free(b);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Compare two CSV outputs: same header, same number of rows, values within
 * tol (empty fields must match). Returns the worst difference. */
static double csv_diff(const char *a, const char *b, double tol, const char *what)
{
    const char *ea = strchr(a, '\n'), *eb = strchr(b, '\n');
    GAIT_CHECK(ea && eb && ea - a == eb - b && !memcmp(a, b, (size_t)(ea - a)), "%s: headers differ", what);
    if (!ea || !eb)
        return INFINITY;
    double worst = 0;
    const char *p = ea + 1, *q = eb + 1;
    while (*p && *q) {
        /* field by field */
        while (*p && *p != '\n' && *q && *q != '\n') {
            char *pe, *qe;
            int ep = (*p == ',' || *p == '\n'), eq = (*q == ',' || *q == '\n');
            if (ep || eq) {
                GAIT_CHECK(ep && eq, "%s: missing sample in one file only", what);
                if (!(ep && eq))
                    return INFINITY;
            } else {
                double x = strtod(p, &pe), y = strtod(q, &qe);
                if (fabs(x - y) > worst)
                    worst = fabs(x - y);
                p = pe;
                q = qe;
            }
            if (*p == ',')
                p++;
            if (*q == ',')
                q++;
        }
        GAIT_CHECK(*p == *q, "%s: rows of different length", what);
        if (*p != *q)
            return INFINITY;
        if (*p)
            p++;
        if (*q)
            q++;
    }
    GAIT_CHECK(!*p && !*q, "%s: different row counts", what);
    GAIT_CHECK(worst <= tol, "%s: worst difference %g > %g", what, worst, tol);
    return worst;
}

int main(void)
{
    gait_test_require_data();
    const char *br = getenv("GAIT_BUILD_ROOT");
    snprintf(gait_bin, sizeof gait_bin, "%s/clients/gait", br ? br : ".");
    char d[4096];
    gait_test_data_path(d, sizeof d, "c3d");

    /* Each set: an Intel file and a file of another processor and storage (a process
     * start of `gait` costs about a second on a loaded machine). */
    static const char *const eb[2] = { "Eb015pi", "Eb015sr" };
    static const char *const s2[2] = { "pc_real", "dec_int" };
    const char *const *sets[2] = { eb, s2 };
    double scale[2] = { 0.0833333e-3, 0.281182e-3 };
    for (int k = 0; k < 2; k++) {
        char *ref = NULL, *o = NULL;
        size_t n;
        char args[4400];
        snprintf(args, sizeof args, "'%s/%s.c3d' --csv", d, sets[k][0]);
        GAIT_CHECK(run(args, &ref, &n) == 0 && n > 100, "%s --csv", sets[k][0]);
        double worst = 0;
        for (int i = 1; i < 2 && ref; i++) {
            snprintf(args, sizeof args, "'%s/%s.c3d' --csv", d, sets[k][i]);
            GAIT_CHECK(run(args, &o, &n) == 0, "%s --csv", sets[k][i]);
            /* integer vs float storage: integer storage rounds to the scale
             * (sample02: one scale unit, as in the files themselves) */
            double tol = (k == 1 ? 1.0001 : 0.5001) * scale[k];
            double w = csv_diff(ref, o, tol + 1e-7 /* %.7f */, sets[k][i]);
            if (w > worst)
                worst = w;
            free(o);
            o = NULL;
        }
        printf("inspect --csv: %s vs %s: same columns, worst difference %.3g m\n", sets[k][0], sets[k][1], worst);
        free(ref);
    }

    char *o = NULL;
    size_t n;
    char args[4400];
    snprintf(args, sizeof args, "'%s/gait-pig.c3d' --json", d);
    GAIT_CHECK(run(args, &o, &n) == 0, "--json exit");
    GAIT_CHECK(o && o[0] == '{' && strstr(o, "\"frames\":142") && strstr(o, "\"count\":2") && strstr(o, "Foot Strike"),
               "--json content");
    free(o);
    /* --events file: the strides between Vicon's own Foot Strike events
     * (0.57, 1.036, 1.52, 2.0, 2.48 s), at their nearest 50 Hz frames: one
     * more than the detection finds, its strikes 20 ms before Vicon's */
    snprintf(args, sizeof args, "'%s/gait-pig.c3d' --events file --json", d);
    GAIT_CHECK(run(args, &o, &n) == 0, "--events file exit");
    GAIT_CHECK(o && strstr(o, "\"count\":3") && strstr(o, "\"start_s\":0.56,") && strstr(o, "\"start_s\":1.04,") &&
                   strstr(o, "\"start_s\":1.52,") && strstr(o, "\"events\":\"file\""),
               "--events file: the strides between the file's strikes: %.300s", o ? strstr(o, "\"strides\"") : "");
    free(o);
    o = NULL;
    /* a file without events: said, no strides */
    snprintf(args, sizeof args, "'%s/newwalk.c3d' --events file --json", d);
    GAIT_CHECK(run(args, &o, &n) == 0 && o && strstr(o, "\"available\":false") &&
                   strstr(o, "no side has both foot strike and foot off"),
               "--events file on newwalk.c3d");
    free(o);
    GAIT_CHECK(run("--events fft x.c3d", NULL, NULL) == 2, "--events fft: exit 2");
    snprintf(args, sizeof args, "'%s/bad_parameter_section.c3d'", d);
    GAIT_CHECK(run(args, NULL, NULL) == 1, "malformed file: exit 1");
    GAIT_CHECK(run("/nonexistent/x.c3d", NULL, NULL) == 4, "missing file: exit 4");
    /* subject01_walk.trc cut short: mid-row (its first 100000 bytes) and
     * at a row's end (its first 50 lines): exit 1, the line named */
    {
        char src[4096], cut[2][256], msg[4096];
        gait_test_data_path(src, sizeof src, "opensim/subject01_walk.trc");
        FILE *in = fopen(src, "rb");
        static char text[1 << 20];
        size_t len = in ? fread(text, 1, sizeof text, in) : 0;
        if (in)
            fclose(in);
        GAIT_CHECK(len > 100000, "%s: %zu bytes", src, len);
        size_t at[2] = { 100000, 0 };
        for (size_t q = 0, lines = 0; q < len && lines < 50; q++)
            if (text[q] == '\n' && ++lines == 50)
                at[1] = q + 1;
        static const char *const says[2] = {
            "line 78 (frame 72): 92 fields, expected 125", "line 50: the file ends after 44 frames, "
                                                           "NumFrames (line 3) says 151" };
        for (int k = 0; k < 2 && len > 100000; k++) {
            snprintf(cut[k], sizeof cut[k], "/tmp/gait_trunc_%d_%ld.trc", k, (long)getpid());
            FILE *w = fopen(cut[k], "wb");
            GAIT_CHECK(w && fwrite(text, 1, at[k], w) == at[k], "%s", cut[k]);
            if (w)
                fclose(w);
            snprintf(args, sizeof args, "inspect '%s' 2>&1", cut[k]);
            int rc = gait_test_run_gait(args, msg, sizeof msg);
            GAIT_CHECK(rc == 1 && strstr(msg, cut[k]) && strstr(msg, says[k]) && strstr(msg, "truncated"),
                       "a truncated TRC: exit %d, %s", rc, msg);
            remove(cut[k]);
        }
    }
    GAIT_CHECK(run("--bogus", NULL, NULL) == 2, "bad option: exit 2");
    return gait_test_report();
}
