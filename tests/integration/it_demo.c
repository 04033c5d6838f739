/* Integration: README command 1's main job, `gait demo`, on the simulated
 * population (`gait synth`: no data needed, as on a fresh machine): gaitd
 * starts, the walkers are enrolled, their probe walks replayed live (x4),
 * every walk answered, the right walker first and recognised at gaitd's
 * threshold for all but at most one, no wrong open-set match, deviation
 * scores present, a gait report of the first walker written (--report),
 * gaitd stopped cleanly (exit 0). With GAIT_DATA, the same
 * on the Kinect walkers (Run1 enrolled, Run2 live x4): every walk
 * answered, the right walker first for all but two of the enrolled ones,
 * no wrong or false match. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ithelp.h"

#define N_WALKERS 6

static long field(const char *line, const char *key)
{
    char pat[64];
    snprintf(pat, sizeof pat, "\"%s\":", key);
    const char *p = strstr(line, pat);
    if (!p)
        it_fail("demo summary has no %s: %s", key, line);
    return strtol(p + strlen(pat), NULL, 10);
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "demo", 240);
    static char out[1 << 16];
    char n[8];
    snprintf(n, sizeof n, "%d", N_WALKERS);
    char report[IT_PATH_MAX];
    snprintf(report, sizeof report, "/tmp/it_demo_report_%d.html", (int)getpid());
    int rc = it_gait(&e, 200, out, sizeof out, "demo", "--synthetic", "--subjects", n, "--rate",
                     "4", "--json", "--gaitd", e.gaitd, "--report", report, NULL);
    if (rc != 0)
        it_fail("gait demo exited %d:\n%s", rc, out);
    const char *sum = strstr(out, "{\"summary\":true");
    if (!sum)
        it_fail("no summary line in:\n%s", out);
    long probes = field(sum, "probes"), answered = field(sum, "answered");
    long rank1 = field(sum, "rank1_correct"), accepts = field(sum, "correct_accepts");
    long wrong = field(sum, "wrong_matches");
    it_log("demo: %ld probes, %ld answered, rank-1 right %ld, recognised %ld, wrong matches %ld",
           probes, answered, rank1, accepts, wrong);
    if (probes != N_WALKERS || answered != probes)
        it_fail("%ld of %ld probe walks answered", answered, probes);
    if (rank1 < probes - 1)
        it_fail("rank-1 right for %ld of %ld walkers", rank1, probes);
    if (accepts < probes - 1)
        it_fail("recognised (open set, FMR 1 %%) %ld of %ld walkers", accepts, probes);
    if (wrong != 0)
        it_fail("%ld wrong open-set matches", wrong);
    if (!strstr(out, "\"gps_deg\":") || strstr(sum, "\"refused_walks\":0") == NULL)
        it_fail("deviation scores missing or walks refused:\n%s", out);
    /* --report: the first enrolled walker's report, its plots embedded */
    static char html[1 << 20];
    long hn = it_read_text(report, html, sizeof html);
    if (hn < 0)
        it_fail("gait demo --report wrote no %s", report);
    remove(report);
    int imgs = 0;
    for (const char *q = html; (q = strstr(q, "data:image/png;base64,")) != NULL; q++)
        imgs++;
    if (!strstr(html, "<title>gait demo: ") || imgs < 5)
        it_fail("the demo's report has %d plots: %.200s", imgs, html);
    it_log("demo --report: %ld bytes, %d plots", hn, imgs);

    const char *gd = getenv("GAIT_DATA");
    char kin[IT_PATH_MAX];
    snprintf(kin, sizeof kin, "%s/kinect-ucalgary", gd ? gd : "");
    if (!gd || access(kin, R_OK) != 0) {
        it_log("no GAIT_DATA/kinect-ucalgary: the Kinect part is skipped");
        it_log("ok");
        return 0;
    }
    rc = it_gait(&e, 200, out, sizeof out, "demo", "--data", kin, "--rate", "4", "--json",
                 "--gaitd", e.gaitd, NULL);
    if (rc != 0)
        it_fail("gait demo (Kinect) exited %d:\n%s", rc, out);
    sum = strstr(out, "{\"summary\":true");
    if (!sum)
        it_fail("no summary line in:\n%s", out);
    probes = field(sum, "probes");
    answered = field(sum, "answered");
    long enrolled = field(sum, "enrolled_probes");
    rank1 = field(sum, "rank1_correct");
    wrong = field(sum, "wrong_matches");
    long false_m = field(sum, "false_matches");
    it_log("demo (Kinect): %ld probes, %ld answered, rank-1 right %ld of %ld enrolled, "
           "recognised %ld, wrong matches %ld, false matches %ld",
           probes, answered, rank1, enrolled, field(sum, "correct_accepts"), wrong, false_m);
    if (answered != probes || probes < 15)
        it_fail("%ld of %ld Kinect walks answered", answered, probes);
    if (rank1 < enrolled - 2)
        it_fail("rank-1 right for %ld of %ld enrolled Kinect walkers", rank1, enrolled);
    if (wrong != 0 || false_m != 0)
        it_fail("%ld wrong and %ld false open-set matches", wrong, false_m);
    /* 8 of 13 measured (Run2 is another session than the enrolled Run1);
     * 1 before the body dimensions were measured over the whole walk */
    long accepts_k = field(sum, "correct_accepts");
    if (2 * accepts_k < enrolled)
        it_fail("recognised (open set, FMR 1 %%) %ld of %ld enrolled Kinect walkers", accepts_k,
                enrolled);
    it_log("ok");
    return 0;
}
