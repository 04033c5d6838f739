/* Integration: deviation from the walker's own enrolled baseline. Four
 * synthetic walkers are enrolled from a normal walk; the normative
 * reference is built from those walks (`gait normative`). Walker 1 then
 * walks twice, live: normally, without saying who it is (the baseline is
 * the recognised walker's), and with the right knee stiffened (its flexion
 * halved), its stream claiming walker01 as in a clinic session (the
 * baseline is the claimed subject's, recognised or not: a gait that far
 * from the enrolled one need not be). Every matched stride of the first
 * walk and every scored stride of the second carry baseline_subject
 * walker01 and REFERENCE_OWN_BASELINE deviations: the right knee's
 * profile score against the own baseline is a few degrees in the normal
 * walk and far larger in the stiff one, where the left knee's stays as in
 * the normal walk. The same from files through IdentifyRequests; then a
 * follow-up enrolled as ordinary templates dilutes a baseline of all
 * templates, and a session enrolled with --baseline is the reference
 * again. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"
#include "synthwalk.h"

#include "ithelp.h"

#define N_WALKERS 4

typedef struct own_stats {
    int results[2], matched[2], expected[2], with_baseline[2], wrong_baseline[2];
    double knee_z[2][2]; /* [walk][side]: sums of the own-baseline knee z change */
    double knee_g[2][2]; /* and GPS, deg */
    int knee_n[2][2];
    double gps_own[2];
    int gps_n[2];
} own_stats;

static void on_result(const gait_v1_IdentifyResult *r, void *arg)
{
    own_stats *o = arg;
    int w;
    if (sscanf(r->stream_id, "own-%d", &w) != 1 || w < 0 || w > 1 || !r->final)
        return;
    o->results[w]++;
    int match = r->decision == gait_v1_DECISION_MATCH && r->candidates._length &&
                !strcmp(r->candidates._buffer[0].subject_id, "walker01");
    o->matched[w] += match;
    /* walk 0: the baseline of the match; walk 1: of the claimed subject */
    int expected = w == 0 ? match : r->decision != gait_v1_DECISION_REJECTED;
    o->expected[w] += expected;
    if (!r->baseline_subject[0])
        return;
    o->with_baseline[w]++;
    if (!expected || strcmp(r->baseline_subject, "walker01"))
        o->wrong_baseline[w]++;
    if (isfinite(r->baseline_gps_deg)) {
        o->gps_own[w] += r->baseline_gps_deg;
        o->gps_n[w]++;
    }
    for (uint32_t i = 0; i < r->deviations._length; i++) {
        const gait_v1_Deviation *d = &r->deviations._buffer[i];
        if (d->reference != gait_v1_REFERENCE_OWN_BASELINE || d->channel != gait_v1_ANGLE_KNEE ||
            !isfinite(d->z))
            continue;
        int sd = d->side == gait_v1_SIDE_RIGHT;
        o->knee_z[w][sd] += d->z;
        o->knee_g[w][sd] += d->gps_deg;
        o->knee_n[w][sd]++;
    }
}

/* In a `gait identify --json` reply: the walk's gps_deg of channel on side
 * against reference ("normative", "own_baseline"); NaN when absent. */
static double walk_gps(const char *json, const char *reference, const char *channel,
                       const char *side)
{
    char key[160];
    snprintf(key, sizeof key, "{\"reference\":\"%s\",\"channel\":\"%s\",\"side\":\"%s\","
             "\"gps_deg\":", reference, channel, side);
    const char *p = strstr(json, key);
    double v;
    return p && sscanf(p + strlen(key), "%lf", &v) == 1 ? v : NAN;
}

/* `gait identify --subject walker01 FILE --json` into out (recognised or
 * not: both answer), what: the step, for the failure message */
static void identify_as_walker01(const it_env *e, const char *file, char *out, size_t cap,
                                 const char *what)
{
    int rc = it_gait(e, 30, out, cap, "identify", "--subject", "walker01", file, "--json", NULL);
    if (rc != 0 && rc != 6)
        it_fail("gait identify --subject (%s): exit %d %.400s", what, rc, out);
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "own_baseline", 170);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "ownbase");
    static char paths[N_WALKERS][2][IT_PATH_MAX];
    it_synth_population(dir, N_WALKERS, 10.0, paths);

    /* the two live walks of walker 1: its normal run 2, and run 2 with the
     * right knee stiffened */
    static char live[2][2][IT_PATH_MAX];
    snprintf(live[0][1], IT_PATH_MAX, "%s", paths[0][1]);
    if (snprintf(live[1][1], IT_PATH_MAX, "%s/stiff.csv", dir) >= IT_PATH_MAX)
        it_fail("path too long");
    gait_trial *t = NULL;
    if (gs_synth_walk_stiff_knee(0, 2, 10.0, 1, 0.5, &t) != 0)
        it_fail("stiff-knee walk");
    it_write_kinect_csv(live[1][1], t);
    gait_trial_free(t);

    /* the normative reference from the enrollment walks */
    char norm[IT_PATH_MAX + 32], out[4096], err[8192];
    snprintf(norm, sizeof norm, "%s/normative.json", dir);
    const char *nav[] = { e.gait, "normative", "--out", norm, paths[0][0], paths[1][0],
                          paths[2][0], paths[3][0], NULL };
    if (it_run(nav, 60, out, sizeof out, err, sizeof err) != 0)
        it_fail("gait normative: %s", err);

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    const char *extra[] = { "--normative_file", norm, NULL };
    it_daemon d;
    char ids[N_WALKERS][64];
    dds_entity_t rd = it_gaitd_with_population(&d, &e, &ctx, state, extra, paths, N_WALKERS,
                                               "walker%02d", ids);
    /* the templates know their stride's side (the baseline is per side) */
    char show[65536];
    if (it_gait(&e, 20, show, sizeof show, "show", "walker01", "--json", NULL) != 0 ||
        !strstr(show, "\"side\":\"left\"") || !strstr(show, "\"side\":\"right\""))
        it_fail("gait show walker01: no left and right templates in %.300s", show);
    own_stats o;
    memset(&o, 0, sizeof o);
    /* the normal walk: stream own-0, no claim */
    pid_t rp = it_replay_spawn(&e, live, 1, "own-", "2");
    it_take_results(rd, rp, 60, 3.0, 3.0, on_result, NULL, &o);
    /* the stiff walk: stream own-1, claiming walker01 */
    char dom[16];
    snprintf(dom, sizeof dom, "%d", e.domain);
    const char *rav[] = { e.gait, "replay", "--domain", dom, "--rate", "2", "--stream-id", "own-1",
                          "--subject", "walker01", "--timeout", "20", live[1][1], NULL };
    rp = it_spawn(rav, NULL);
    it_take_results(rd, rp, 60, 3.0, 3.0, on_result, NULL, &o);

    const char *walk[2] = { "normal", "stiff right knee" };
    double kz[2][2], kg[2][2];
    for (int w = 0; w < 2; w++) {
        for (int sd = 0; sd < 2; sd++) {
            kz[w][sd] = o.knee_n[w][sd] ? o.knee_z[w][sd] / o.knee_n[w][sd] : NAN;
            kg[w][sd] = o.knee_n[w][sd] ? o.knee_g[w][sd] / o.knee_n[w][sd] : NAN;
        }
        fprintf(stderr, "  %-17s final %2d matched %2d with baseline %2d of %2d; against the "
                        "own baseline: knee left %.1f deg z %+.2f (%d), right %.1f deg z %+.2f "
                        "(%d), overall GPS %.2f deg\n",
                walk[w], o.results[w], o.matched[w], o.with_baseline[w], o.expected[w], kg[w][0],
                kz[w][0], o.knee_n[w][0], kg[w][1], kz[w][1], o.knee_n[w][1],
                o.gps_n[w] ? o.gps_own[w] / o.gps_n[w] : NAN);
        if (!o.expected[w])
            it_fail("%s walk: no stride %s", walk[w], w ? "scored" : "recognised");
        if (o.with_baseline[w] != o.expected[w] || o.wrong_baseline[w])
            it_fail("%s walk: %d strides expected with a baseline, %d with one, %d wrongly",
                    walk[w], o.expected[w], o.with_baseline[w], o.wrong_baseline[w]);
        if (!o.knee_n[w][1])
            it_fail("%s walk: no own-baseline deviation of the right knee", walk[w]);
    }
    /* the own-baseline GPS of the right knee: a few degrees of day-to-day
     * variation in the normal walk, far more with half its flexion; the
     * left knee as in the normal walk; the normative z up as well */
    if (!(kg[0][1] < 6.0))
        it_fail("normal walk: right knee %.1f deg from its own baseline", kg[0][1]);
    if (!(kg[1][1] > 8.0 && kg[1][1] > kg[0][1] + 5.0 &&
          (!o.knee_n[1][0] || kg[1][1] > kg[1][0] + 5.0) && kz[1][1] > kz[0][1]))
        it_fail("stiff right knee: %.1f deg (z %+.2f) from its own baseline, left knee %.1f deg, "
                "normal walk %.1f deg (z %+.2f)", kg[1][1], kz[1][1], kg[1][0], kg[0][1],
                kz[0][1]);
    /* the same walks as files through an IdentifyRequest: the walk's
     * deviation in the reply, against the match's baseline (the normal
     * walk) and the claimed subject's (the stiff one) */
    static char idn[65536], ids_[65536];
    if (it_gait(&e, 30, idn, sizeof idn, "identify", live[0][1], "--json", NULL) != 0)
        it_fail("gait identify (normal walk): %.400s", idn);
    identify_as_walker01(&e, live[1][1], ids_, sizeof ids_, "stiff walk");
    double fn_r = walk_gps(idn, "own_baseline", "knee", "right");
    double fs_r = walk_gps(ids_, "own_baseline", "knee", "right");
    double fs_l = walk_gps(ids_, "own_baseline", "knee", "left");
    fprintf(stderr, "  identify from files: own-baseline right knee %.1f deg (normal), %.1f deg "
                    "(stiff; left %.1f)\n", fn_r, fs_r, fs_l);
    if (!strstr(idn, "\"baseline_subject\":\"walker01\"") ||
        !strstr(ids_, "\"baseline_subject\":\"walker01\""))
        it_fail("identify replies without walker01's baseline");
    if (!(fn_r < 6.0 && fs_r > 8.0 && fs_r > fn_r + 5.0 && !(fs_l > fs_r - 5.0)))
        it_fail("identify from files: own-baseline right knee %.1f deg normal, %.1f stiff "
                "(left %.1f)", fn_r, fs_r, fs_l);
    if (!(walk_gps(idn, "normative", "knee", "right") > 0))
        it_fail("identify reply without the normative deviation");
    /* the report of the same walk asks gaitd too (--identify): the same
     * strides in one request, so gait identify's answer */
    static char rep[65536];
    char html[IT_PATH_MAX + 16];
    snprintf(html, sizeof html, "%s/report.html", dir);
    if (it_gait(&e, 30, rep, sizeof rep, "report", "--identify", "--out", html, live[0][1],
                "--json", NULL) != 0)
        it_fail("gait report --identify: %.400s", rep);
    const char *ri = strstr(rep, "\"identification\":");
    static const char first[] = "\"candidates\":[{\"subject\":\"walker01\",\"score\":";
    const char *p_id = strstr(idn, first), *p_rep = ri ? strstr(ri, first) : NULL;
    double s_id = NAN, s_rep = NAN;
    if (p_id)
        sscanf(p_id + strlen(first), "%lf", &s_id);
    if (p_rep)
        sscanf(p_rep + strlen(first), "%lf", &s_rep);
    fprintf(stderr, "  gait report --identify: walker01 score %.4f (gait identify %.4f)\n", s_rep,
            s_id);
    if (!ri || !strstr(ri, "\"answered\":true") ||
        !strstr(ri, "\"decision\":\"match\",\"subject\":\"walker01\"") ||
        !(fabs(s_rep - s_id) < 1e-3))
        it_fail("gait report --identify: %.400s", ri ? ri : rep);
    /* and the page says it */
    static char page[1 << 16];
    it_read_text(html, page, sizeof page);
    if (!strstr(page, "<h2>Identification</h2>") ||
        !strstr(page, "Recognised by gaitd's gallery as <b>walker01</b>"))
        it_fail("%s: no identification of walker01", html);

    /* A follow-up session enrolled as ordinary templates (the stiff walk)
     * becomes part of a baseline made of all templates and hides the
     * stiffness; a session enrolled with --baseline (the normal walk
     * again) is the reference from then on, the follow-up still
     * identifies. */
    static char en[8192];
    if (it_gait(&e, 30, en, sizeof en, "enroll", "--subject", "walker01", live[1][1], NULL) != 0)
        it_fail("gait enroll (follow-up): %.400s", en);
    identify_as_walker01(&e, live[1][1], ids_, sizeof ids_, "after the follow-up");
    double mixed_r = walk_gps(ids_, "own_baseline", "knee", "right");
    if (it_gait(&e, 30, en, sizeof en, "enroll", "--subject", "walker01", "--baseline",
                paths[0][0], NULL) != 0)
        it_fail("gait enroll --baseline: %.400s", en);
    identify_as_walker01(&e, live[1][1], ids_, sizeof ids_, "after the baseline");
    double base_r = walk_gps(ids_, "own_baseline", "knee", "right");
    fprintf(stderr, "  stiff walk against all templates after an ordinary follow-up: right knee "
                    "%.1f deg; against the marked baseline: %.1f deg\n", mixed_r, base_r);
    if (!(base_r > 8.0 && fabs(base_r - fs_r) < 3.0 && base_r > mixed_r + 2.0))
        it_fail("own baseline: right knee %.1f deg against the marked baseline, %.1f before "
                "any follow-up, %.1f with the follow-up among the templates", base_r, fs_r,
                mixed_r);
    if (it_gait(&e, 20, show, sizeof show, "show", "walker01", "--json", NULL) != 0 ||
        !strstr(show, "\"baseline\":true") || !strstr(show, "\"baseline\":false"))
        it_fail("gait show walker01: no baseline and ordinary templates in %.300s", show);

    it_gaitd_stop_clean(&d, 10);
    gc_close(&ctx);
    it_log("ok");
    return 0;
}
