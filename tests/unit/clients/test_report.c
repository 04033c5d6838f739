/* `gait report` on simulated walkers (gait synth): the same walker with and
 * without an induced right-leg asymmetry (its excursions shrunk by 0.3, its
 * swing steps longer), a normative reference from six other simulated
 * walkers (gait normative).
 *
 *   - the asymmetric session against the normal one as its baseline: the
 *     right hip and knee deviate more from the baseline than the left, the
 *     right stance is shorter (the leg offloaded), the baseline's own
 *     stance is symmetric;
 *   - the normal session against itself: a few degrees (stride-to-stride
 *     variation), far below the asymmetric session's;
 *   - the figures agree with the same computations done here from the JSON
 *     of the parts (overall = RMS over the joints of each stride, so the
 *     mean overall lies between the joints' smallest and largest);
 *   - the HTML holds six embedded PNGs (four joints, two profiles) that
 *     decode to PNG images of the plotted size;
 *   - --fit: the session's strides fitted as one walk with a prosthetic
 *     shank held, the segment masses adding up to the body mass given;
 *   - bad input: an unreadable normative file, a session without strides
 *     and an unwritable output each fail with a message naming them, and
 *     leave no report behind. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "testutil.h"

static char out[1 << 16], err[1 << 14];

static int run(const char *args)
{
    /* stderr into a file of this process: two test runs on one machine
     * (a CI clone beside a developer's build) must not read each other's */
    char a[16384], ep[64];
    snprintf(ep, sizeof ep, "/tmp/gait_report_err.%ld.txt", (long)getpid());
    snprintf(a, sizeof a, "%s 2>%s", args, ep);
    int rc = gait_test_run_gait(a, out, sizeof out);
    FILE *f = fopen(ep, "r");
    err[0] = 0;
    if (f) {
        size_t n = fread(err, 1, sizeof err - 1, f);
        err[n] = 0;
        fclose(f);
        remove(ep);
    }
    return rc;
}

/* In a report's JSON, inside the object that follows section
 * ("own_baseline", "deviation"): the object "key":{...} and in it, with
 * joint, the side's object's number joint, else the number side. */
static double value(const char *json, const char *section, const char *key, const char *side,
                    const char *joint)
{
    const char *names[3] = { section, key, joint ? side : NULL };
    const char *p = json;
    char pat[96];
    for (int i = 0; i < 3 && names[i] && p; i++) {
        snprintf(pat, sizeof pat, "\"%s\":{", names[i]);
        p = strstr(p, pat);
    }
    return p ? gait_test_json_number(p, joint ? joint : side) : NAN;
}

static double joint_value(const char *json, const char *section, const char *key,
                          const char *side, const char *joint)
{
    return value(json, section, key, side, joint);
}

static double side_value(const char *json, const char *section, const char *key,
                         const char *side)
{
    return value(json, section, key, side, NULL);
}

static int b64(int c)
{
    return c >= 'A' && c <= 'Z'   ? c - 'A'
           : c >= 'a' && c <= 'z' ? c - 'a' + 26
           : c >= '0' && c <= '9' ? c - '0' + 52
           : c == '+'             ? 62
           : c == '/'             ? 63
                                  : -1;
}

/* Decode the first 24 bytes of a base64 run (PNG signature and IHDR). */
static int decode_head(const char *s, unsigned char *b)
{
    for (int i = 0; i < 8; i++) {
        int v[4];
        for (int k = 0; k < 4; k++)
            if ((v[k] = b64((unsigned char)s[4 * i + k])) < 0)
                return -1;
        unsigned x = (unsigned)v[0] << 18 | (unsigned)v[1] << 12 | (unsigned)v[2] << 6 | (unsigned)v[3];
        b[3 * i] = (unsigned char)(x >> 16);
        b[3 * i + 1] = (unsigned char)(x >> 8);
        b[3 * i + 2] = (unsigned char)x;
    }
    return 0;
}

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (s && fread(s, 1, (size_t)n, f) != (size_t)n) {
        free(s);
        s = NULL;
    }
    if (s)
        s[n] = 0;
    fclose(f);
    return s;
}

int main(void)
{
    char dir[] = "/tmp/gait_reportXXXXXX", a[16384];
    if (!mkdtemp(dir))
        return 1;
    snprintf(a, sizeof a, "synth --subjects 1 --strides 8 --out '%s/n' --seed 5", dir);
    GAIT_CHECK(run(a) == 0, "synth: %s", err);
    snprintf(a, sizeof a, "synth --subjects 1 --strides 8 --out '%s/a' --seed 5 "
             "--asymmetry right:0.3", dir);
    GAIT_CHECK(run(a) == 0, "synth asym: %s", err);
    snprintf(a, sizeof a, "synth --subjects 6 --strides 6 --out '%s/h' --seed 11", dir);
    GAIT_CHECK(run(a) == 0, "synth healthy: %s", err);
    snprintf(a, sizeof a, "normative --out '%s/norm.json' '%s'/h/synth_00*.c3d", dir, dir);
    GAIT_CHECK(run(a) == 0, "normative: %s", err);

    /* the asymmetric session against the normal one */
    snprintf(a, sizeof a, "report --normative '%s/norm.json' --baseline '%s/n/synth_000.c3d' "
             "'%s/a/synth_000.c3d' --out '%s/r.html' --title 'Walker 5, follow-up' --json",
             dir, dir, dir, dir);
    GAIT_CHECK(run(a) == 0, "report: %s", err);
    static char js[1 << 16];
    snprintf(js, sizeof js, "%s", out);
    double hip[2], knee[2];
    for (int sd = 0; sd < 2; sd++) {
        const char *side = sd ? "right" : "left";
        hip[sd] = joint_value(js, "own_baseline", "gps_deg", side, "hip");
        knee[sd] = joint_value(js, "own_baseline", "gps_deg", side, "knee");
    }
    printf("against the baseline: hip L %.2f R %.2f, knee L %.2f R %.2f deg\n", hip[0], hip[1],
           knee[0], knee[1]);
    GAIT_CHECK(hip[1] > hip[0] + 1.0 && knee[1] > knee[0] + 1.0,
               "the right leg deviates more from its baseline: hip %.2f/%.2f knee %.2f/%.2f",
               hip[0], hip[1], knee[0], knee[1]);
    const char *stance = strstr(js, "\"session\":");
    stance = stance ? strstr(stance, "\"stance_pct\":") : NULL;
    double st_l = stance ? gait_test_json_number(stance, "left") : NAN;
    double st_r = stance ? gait_test_json_number(stance, "right") : NAN;
    const char *bst = strstr(js, "\"baseline\":");
    bst = bst ? strstr(bst, "\"stance_pct\":") : NULL;
    double bl = bst ? gait_test_json_number(bst, "left") : NAN;
    double br = bst ? gait_test_json_number(bst, "right") : NAN;
    printf("stance: session L %.1f R %.1f, baseline L %.1f R %.1f %%\n", st_l, st_r, bl, br);
    GAIT_CHECK(st_r < st_l - 3.0, "right stance %.1f not shorter than left %.1f", st_r, st_l);
    GAIT_CHECK(fabs(bl - br) < 2.0, "baseline stance asymmetric: %.1f %.1f", bl, br);
    /* the overall score of each stride is the RMS over its joints: its
     * mean over strides lies within the joints' range */
    for (int sd = 0; sd < 2; sd++) {
        const char *side = sd ? "right" : "left";
        double ov = side_value(js, "own_baseline", "gps_overall_deg", side);
        double an = joint_value(js, "own_baseline", "gps_deg", side, "ankle");
        double lo = fmin(fmin(hip[sd], knee[sd]), an), hi = fmax(fmax(hip[sd], knee[sd]), an);
        GAIT_CHECK(ov >= lo - 1e-3 && ov <= hi + 1e-3, "%s overall %.3f outside [%.3f, %.3f]",
                   side, ov, lo, hi);
        double g = side_value(js, "deviation", "gdi", side);
        GAIT_CHECK(g > 0 && g < 110, "%s GDI-scale index %.1f", side, g);
    }
    GAIT_CHECK(strstr(js, "\"attribution\":{\"side\":") != NULL, "no attribution: %.300s", js);

    /* the HTML: six plots that are PNGs of the plotted size */
    char path[1200];
    snprintf(path, sizeof path, "%s/r.html", dir);
    char *html = slurp(path);
    GAIT_CHECK(html != NULL, "no %s", path);
    int n_img = 0;
    for (const char *p = html; p && (p = strstr(p, "data:image/png;base64,")); n_img++) {
        p += strlen("data:image/png;base64,");
        unsigned char h[24];
        GAIT_CHECK(decode_head(p, h) == 0, "image %d: not base64", n_img);
        GAIT_CHECK(!memcmp(h, "\x89PNG\r\n\x1a\n", 8) && !memcmp(h + 12, "IHDR", 4),
                   "image %d: not a PNG", n_img);
        unsigned w = (unsigned)h[16] << 24 | (unsigned)h[17] << 16 | (unsigned)h[18] << 8 | h[19];
        GAIT_CHECK(w == 640 || w == 560, "image %d: width %u", n_img, w);
    }
    GAIT_CHECK(n_img == 6, "%d images in the report", n_img);
    GAIT_CHECK(html && strstr(html, "<title>Walker 5, follow-up</title>"), "title");
    GAIT_CHECK(html && strstr(html, "Spatiotemporal parameters") && strstr(html, "sagittal "
               "indices"), "sections");
    free(html);
    snprintf(path, sizeof path, "%s/r.html.tmp", dir);
    GAIT_CHECK(access(path, F_OK) != 0, "a temporary file was left");

    /* the normal session against itself: stride-to-stride variation only */
    snprintf(a, sizeof a, "report --baseline '%s/n/synth_000.c3d' '%s/n/synth_000.c3d' "
             "--out '%s/self.html' --json", dir, dir, dir);
    GAIT_CHECK(run(a) == 0, "self report: %s", err);
    double self_k = joint_value(out, "own_baseline", "gps_deg", "right", "knee");
    printf("normal session against itself: right knee %.2f deg\n", self_k);
    GAIT_CHECK(self_k < 3.0 && self_k < 0.5 * knee[1], "self right knee %.2f (asym %.2f)",
               self_k, knee[1]);
    GAIT_CHECK(!strstr(out, "\"deviation\":"), "deviation without a reference");
    GAIT_CHECK(!strstr(out, "\"model_fit\""), "a model fit without --fit");

    /* --fit: the session's strides as one walk, a right prosthetic shank
     * held: the 64 kg given are the trunk, both thighs and feet, the
     * biological shank and the 1.2 kg prosthetic one */
    snprintf(a, sizeof a, "report --fit --body-mass 64 --segment r,shank,1.2,0.30,0.012 "
             "'%s/n/synth_000.c3d' --out '%s/fit.html' --json", dir, dir);
    GAIT_CHECK(run(a) == 0, "report --fit: %s", err);
    const char *mf = strstr(out, "\"model_fit\":{");
    const char *sm = mf ? strstr(mf, "\"segment_mass_kg\":{") : NULL;
    double mt = sm ? gait_test_json_number(sm, "trunk") : NAN, mth = sm ? gait_test_json_number(sm, "thigh") : NAN;
    double msh = sm ? gait_test_json_number(sm, "shank") : NAN, mft = sm ? gait_test_json_number(sm, "foot") : NAN;
    double used = mf ? gait_test_json_number(mf, "n_used") : NAN;
    printf("report --fit: %g strides used, trunk %.2f thigh %.2f shank %.2f foot %.2f kg\n", used, mt, mth, msh, mft);
    GAIT_CHECK(mf && (strstr(mf, "\"status\":\"converged\"") || strstr(mf, "\"status\":\"iteration limit\"")) &&
                   strstr(mf, "\"prosthesis\":true") && strstr(mf, "\"mass_source\":\"given\""),
               "report --fit: %.400s", mf ? mf : out);
    GAIT_CHECK(used >= 4 && used <= 8, "report --fit: %g strides used", used);
    GAIT_CHECK(fabs(mt + 2 * mth + msh + 2 * mft + 1.2 - 64.0) < 0.01,
               "report --fit: the masses do not add up to 64 kg");
    snprintf(path, sizeof path, "%s/fit.html", dir);
    char *fh = slurp(path);
    GAIT_CHECK(fh && strstr(fh, "<h2>Body model fit</h2>") && strstr(fh, "as one walk") &&
                   strstr(fh, "the prosthetic segments held"),
               "report --fit: no body model section");
    free(fh);

    /* a session folder: its walks (the 6 healthy walkers' files), and no
     * static trial beside them, said */
    snprintf(a, sizeof a, "report '%s/h' --out '%s/h.html' --json", dir, dir);
    GAIT_CHECK(run(a) == 0 && strstr(out, "\"trials\":6,") && strstr(err, "no static trial beside") &&
                   strstr(out, "\"static_calibration\":null"),
               "report of a folder: %.200s %s", out, err);
    snprintf(a, sizeof a, "mkdir -p '%s/empty'", dir);
    GAIT_CHECK(system(a) == 0, "mkdir");
    snprintf(a, sizeof a, "report '%s/empty' --out '%s/e.html'", dir, dir);
    GAIT_CHECK(run(a) == 1 && strstr(err, "no walk"), "report of an empty folder: %s", err);

    /* bad input */
    snprintf(a, sizeof a, "report --normative '%s/missing.json' '%s/n/synth_000.c3d' --out "
             "'%s/x.html'", dir, dir, dir);
    GAIT_CHECK(run(a) == 4 && strstr(err, "missing.json: no such file (--normative)"),
               "missing reference: %s", err);
    snprintf(path, sizeof path, "%s/x.html", dir);
    GAIT_CHECK(access(path, F_OK) != 0, "a report was written without its reference");
    /* a named --forces file that does not exist (4) or cannot be used (1:
     * not a GRF table): an error, no report without the kinetics asked
     * for (it was written, exit 0, kinetics "left out") */
    snprintf(a, sizeof a, "report --forces '%s/none.mot' '%s/n/synth_000.c3d' --out '%s/x.html'",
             dir, dir, dir);
    GAIT_CHECK(run(a) == 4 && strstr(err, "none.mot: no such file (--forces)"), "missing --forces: %s",
               err);
    GAIT_CHECK(access(path, F_OK) != 0, "a report was written without its --forces");
    snprintf(a, sizeof a, "report --forces '%s/norm.json' '%s/n/synth_000.c3d' --out '%s/x.html'",
             dir, dir, dir);
    GAIT_CHECK(run(a) == 1 && strstr(err, "--forces: ") && strstr(err, "norm.json"),
               "unusable --forces: %s", err);
    GAIT_CHECK(access(path, F_OK) != 0, "a report was written without its --forces");
    snprintf(a, sizeof a, "report '%s/norm.json' --out '%s/x.html'", dir, dir);
    GAIT_CHECK(run(a) == 1 && strstr(err, "norm.json") && strstr(err, "no usable stride"),
               "no strides: %s", err);
    snprintf(a, sizeof a, "report '%s/n/synth_000.c3d' --out /dev/full", dir);
    GAIT_CHECK(run(a) == 1 && strstr(err, "/dev/full") && strstr(err, "write failed"),
               "full disk: %s", err);
    GAIT_CHECK(run("report") == 2, "no trial: usage");
    GAIT_CHECK(run("report --bogus x.c3d") == 2, "unknown option: usage");
    GAIT_CHECK(run("report --out '' x.c3d") == 2 && strstr(err, "--out needs a file name"),
               "empty --out: usage, named");
    GAIT_CHECK(run("report --identify --top 0 x.c3d") == 2, "--top 0: usage");
    GAIT_CHECK(run("report --identify --subject 'no spaces' x.c3d") == 2 &&
                   strstr(err, "invalid subject id"), "bad subject id: %s", err);
    /* --identify without a daemon (domain 72 has none; loopback only, as
     * test_env sets CYCLONEDDS_URI): the report is written all the same,
     * says so, and the exit code is 3 */
    snprintf(a, sizeof a, "report --identify --domain 72 --timeout 0.3 '%s/n/synth_000.c3d' "
             "--out '%s/i.html' --json", dir, dir);
    int irc = run(a);
    snprintf(path, sizeof path, "%s/i.html", dir);
    char *ih = slurp(path);
    GAIT_CHECK(irc == 3 && strstr(out, "\"identification\":{\"domain\":72,\"answered\":false}") &&
                   strstr(err, "no gaitd answered") && ih &&
                   strstr(ih, "gaitd gave no answer on DDS domain 72"),
               "--identify without gaitd: exit %d, %.300s", irc, err);
    free(ih);

    /* the subject's measurements: metres, bounded; the joint centres said */
    GAIT_CHECK(run("report --knee-width 101 x.c3d") == 2 && strstr(err, "metres in 0.04..0.25"),
               "--knee-width in mm: %s", err);
    GAIT_CHECK(run("report --hjc ellipse x.c3d") == 2 && strstr(err, "--hjc auto|harrington|davis"),
               "bad --hjc: %s", err);
    const char *data = getenv("GAIT_DATA");
    if (data && *data) {
        /* gait-pig.c3d with the widths its lab's model used (recovered
         * from its knee and ankle centres, tests/data/kin): the chord
         * function's centres and Plug-in Gait's Davis hip, as asked */
        snprintf(a, sizeof a, "report --knee-width 0.101 --ankle-width 0.071,0.0712 --hjc davis "
                 "--foot-flat '%s/c3d/gait-pig.c3d' --out '%s/p.html' --json", data, dir);
        GAIT_CHECK(run(a) == 0 &&
                       strstr(out, "\"joint_centres\":{\"hip\":\"davis\",\"knee\":[\"chord\","
                                   "\"chord\"],\"ankle\":[\"chord\",\"chord\"]") &&
                       strstr(out, "\"ankle_width_m\":{\"left\":0.0710,\"right\":0.0712},"
                                   "\"thigh_rotation_deg\":{\"left\":0.0000,\"right\":0.0000},"
                                   "\"shank_rotation_deg\":{\"left\":0.0000,\"right\":0.0000},"
                                   "\"foot\":\"ankle_toe_levelled\"") &&
                       strstr(out, "\"static_calibration\":null"),
                   "report with widths: %.400s %s", out, err);
        snprintf(path, sizeof path, "%s/p.html", dir);
        char *ph = slurp(path);
        GAIT_CHECK(ph && strstr(ph, "Knee centre: Plug-in Gait's chord function (knee width 101 mm)") &&
                       strstr(ph, "ankle width 71 / 71.2 mm") && strstr(ph, "estimated from the markers"),
                   "report with widths: the joint centres not said");
        free(ph);
        snprintf(a, sizeof a, "report '%s/c3d/gait-pig.c3d' --out '%s/q.html' --json", data, dir);
        GAIT_CHECK(run(a) == 0 &&
                       strstr(out, "\"joint_centres\":{\"hip\":\"harrington\",\"knee\":[\"marker\","
                                   "\"marker\"]") && strstr(out, "\"foot\":\"ankle_toe\""),
                   "report without widths: %.400s %s", out, err);
    } else {
        printf("GAIT_DATA not set: the joint centres of gait-pig.c3d not checked\n");
    }

    snprintf(a, sizeof a, "rm -rf '%s'", dir);
    if (system(a) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return gait_test_report();
}
