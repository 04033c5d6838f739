/* Integration: `gait bridge` of labelled markers, as a script around Vicon
 * DataStream or QTM RT prints them: the joint centres computed frame by
 * frame in the bridge (gait_kin_markers). Two recorded Plug-in Gait walks
 * (GAIT_DATA c3d/gait-pig.c3d, c3d/gait-pig-nz.c3d) enrolled from their
 * files; the first then published five ways:
 *  - `gait replay` of its file (the reference: joints from the whole trial);
 *  - `gait bridge` of its markers written as text at full precision, which
 *    must give the reference's strides, decisions and scores exactly;
 *  - `gait inspect --csv FILE | gait bridge --pace`, the documented pipe
 *    (markers rounded to 0.1 um): the same strides and decisions;
 *  - `gait bridge --markers-of B7` of its markers twice in one header, as
 *    subjects A22 and B7 (refused without the option): the reference's;
 *  - `gait bridge` of a damaged copy in millimetres (a knee marker occluded
 *    for 6 frames of the stride, a line of garbage): the garbage refused by
 *    its number, the walker still found.
 * And OpenSim's subject01 walk (opensim/subject01_walk.trc, enrolled too):
 * its markers through `gait bridge --functional` (knee and ankle fitted by
 * SCoRE over the walk's TRC) give the replay's strides, decisions and
 * scores exactly; so does `--functional self` (fitted on the stream's own
 * frames, held until then: all of the walk within the 10 s), and with
 * `--functional self:1.5` (its first 1.5 s) the walker is still found.
 * Refused before any DDS: marker columns of no known set, the OpenSim set
 * without --functional (its centres are functional), a joint centre option
 * with joint columns. Skipped without GAIT_DATA. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gait/io.h"
#include "gait_proto.h"

#include "ithelp.h"

#define MAX_STRIDES IT_MAX_STRIDES

enum { REF, EXACT, PIPE, DIRTY, TWIN, OSREF, OSEXACT, OSSELF, OSHALF, N_RUNS };
static const char *const run_prefix[N_RUNS] = { "ref-",    "exact-",  "pipe-",  "dirty-",
                                                 "twin-",   "osref-",  "osexact-",
                                                 "osself-", "oshalf-" };

static void on_result(const gait_v1_IdentifyResult *r, void *arg)
{
    it_seen *runs = arg;
    for (int k = 0; k < N_RUNS; k++)
        if (!strncmp(r->stream_id, run_prefix[k], strlen(run_prefix[k])))
            it_seen_add(&runs[k], r);
}

/* t's markers as bridge text: values in unit (m per value), %.17g for
 * unit 1 (the trial's doubles exactly); damage: a line of garbage before
 * frame 50 and point `hide` empty in frames 40..45 (within the stride);
 * twin not NULL: every point a second time as subject twin's
 * (twin:LABEL), a second walker in the same frames */
static void write_markers(const char *path, const gait_trial *t, double unit, int damage, int hide,
                          const char *twin)
{
    FILE *o = fopen(path, "w");
    if (!o)
        it_fail("write %s", path);
    size_t np = gait_trial_n_points(t), nf = gait_trial_n_frames(t);
    int copies = twin ? 2 : 1;
    fprintf(o, "frame,time");
    for (int c = 0; c < copies; c++)
        for (size_t p = 0; p < np; p++) {
            const char *l = gait_trial_label(t, p), *colon = strrchr(l, ':');
            for (int a = 0; a < 3; a++)
                if (c)
                    fprintf(o, ",%s:%s.%c", twin, colon ? colon + 1 : l, "xyz"[a]);
                else
                    fprintf(o, ",%s.%c", l, "xyz"[a]);
        }
    fputc('\n', o);
    for (size_t f = 0; f < nf; f++) {
        if (damage && f == 50)
            fprintf(o, "garbage\n");
        fprintf(o, "%zu,%.17g", f, (double)f / gait_trial_rate(t));
        const double *q = gait_trial_point(t, f, 0);
        for (int c = 0; c < copies; c++)
            for (size_t i = 0; i < 3 * np; i++) {
                int gap = damage && (int)(i / 3) == hide && f >= 40 && f < 46;
                if (gap || !isfinite(q[i]))
                    fputc(',', o);
                else if (unit == 1.0)
                    fprintf(o, ",%.17g", q[i]);
                else
                    fprintf(o, ",%.6f", q[i] / unit);
            }
        fputc('\n', o);
    }
    if (fclose(o) != 0)
        it_fail("write %s", path);
}

static void refused(const it_env *e, const char *dir, const char *name, const char *header,
                    const char *opt, int want_rc, const char *want)
{
    char path[IT_PATH_MAX + 32], out[4096], err[8192], dom[16];
    snprintf(path, sizeof path, "%s/%s.txt", dir, name);
    snprintf(dom, sizeof dom, "%d", e->domain);
    FILE *f = fopen(path, "w");
    if (!f)
        it_fail("write %s", path);
    fprintf(f, "%s\n0,1,2,3,4,5,6\n", header);
    fclose(f);
    const char *argv[] = { e->gait, "bridge", "--rate", "100", "--domain", dom, path,
                           opt ? opt : NULL, opt ? "0.1" : NULL, NULL };
    int rc = it_run(argv, 20, out, sizeof out, err, sizeof err);
    if (rc != want_rc || !strstr(err, want))
        it_fail("bridge of %s: exit %d (want %d), no '%s' in: %s", name, rc, want_rc, want, err);
    it_log("refused before DDS: %s (exit %d)", name, rc);
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "bridge_markers", 170);
    const char *data = getenv("GAIT_DATA");
    char walk[2][IT_PATH_MAX];
    if (!data || !*data)
        it_skip("GAIT_DATA not set: no Plug-in Gait recordings to stream");
    snprintf(walk[0], sizeof walk[0], "%s/c3d/gait-pig.c3d", data);
    snprintf(walk[1], sizeof walk[1], "%s/c3d/gait-pig-nz.c3d", data);
    if (access(walk[0], R_OK) != 0 || access(walk[1], R_OK) != 0)
        it_skip("%s lacks c3d/gait-pig.c3d or c3d/gait-pig-nz.c3d", data);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "bridge_markers");
    char dom[16];
    snprintf(dom, sizeof dom, "%d", e.domain);

    refused(&e, dir, "unknown-set", "time,A.x,A.y,A.z,B.x,B.y,B.z", NULL, 1,
            "no known marker set among 2 point labels");
    refused(&e, dir, "opensim", "time,R.ASIS.x,R.ASIS.y,R.ASIS.z,L.ASIS.x,L.ASIS.y,L.ASIS.z,"
                                "V.Sacral.x,V.Sacral.y,V.Sacral.z,R.Heel.x,R.Heel.y,R.Heel.z,"
                                "L.Heel.x,L.Heel.y,L.Heel.z,R.Toe.Tip.x,R.Toe.Tip.y,R.Toe.Tip.z,"
                                "L.Toe.Tip.x,L.Toe.Tip.y,L.Toe.Tip.z,R.Shank.Upper.x,"
                                "R.Shank.Upper.y,R.Shank.Upper.z,L.Shank.Upper.x,"
                                "L.Shank.Upper.y,L.Shank.Upper.z",
            NULL, 2, "--functional FILE");
    refused(&e, dir, "joints-with-width", "time,hip_l.x,hip_l.y,hip_l.z",
            "--knee-width", 2, "applies to marker columns");

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    it_daemon d;
    it_gaitd_start(&d, &e, &ctx, state, NULL, 20);
    static const char *const ids[3] = { "pig", "pignz", "osim" };
    char osim[IT_PATH_MAX];
    snprintf(osim, sizeof osim, "%s/opensim/subject01_walk.trc", data);
    int have_osim = access(osim, R_OK) == 0;
    const char *const files[3] = { walk[0], walk[1], osim };
    unsigned templates = it_enroll_files(&e, &ctx, ids, files, 2 + have_osim);
    it_log("enrolled %s, %s%s%s: %u templates in the model", ids[0], ids[1],
           have_osim ? " and " : "", have_osim ? ids[2] : "", templates);
    dds_entity_t rd = it_result_reader(&ctx);

    gait_trial *t = NULL;
    gait_error ge;
    if (gait_trial_read(walk[0], &t, &ge) != 0)
        it_fail("read %s: %s", walk[0], ge.msg);
    char exact[IT_PATH_MAX + 16], dirty[IT_PATH_MAX + 16];
    snprintf(exact, sizeof exact, "%s/exact.txt", dir);
    snprintf(dirty, sizeof dirty, "%s/dirty.txt", dir);
    int lkne = -1; /* labelled "A22:LKNE": a subject's prefix */
    for (size_t i = 0; i < gait_trial_n_points(t) && lkne < 0; i++) {
        const char *l = gait_trial_label(t, i);
        size_t n = strlen(l);
        if (n >= 4 && !strcmp(l + n - 4, "LKNE"))
            lkne = (int)i;
    }
    if (lkne < 0)
        it_fail("%s: no LKNE", walk[0]);
    char twin[IT_PATH_MAX + 16];
    snprintf(twin, sizeof twin, "%s/twin.txt", dir);
    write_markers(exact, t, 1.0, 0, -1, NULL);
    write_markers(dirty, t, 1e-3, 1, lkne, NULL);
    write_markers(twin, t, 1.0, 0, -1, "B7");
    size_t nf = gait_trial_n_frames(t), np = gait_trial_n_points(t);
    char rate[32];
    snprintf(rate, sizeof rate, "%g", gait_trial_rate(t));
    gait_trial_free(t);

    static it_seen R[N_RUNS];
    char logp[N_RUNS][IT_PATH_MAX + 32];
    for (int k = 0; k < N_RUNS; k++)
        snprintf(logp[k], sizeof logp[k], "%s/%s.log", dir, run_prefix[k]);
    pid_t p = it_spawn((const char *const[]){ e.gait, "replay", "--domain", dom, "--rate", "2",
                                              "--stream-id", "ref-0", walk[0], NULL },
                       logp[REF]);
    it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
    p = it_spawn((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", rate,
                                        "--speed", "2", "--stream-id", "exact-0", exact, NULL },
                 logp[EXACT]);
    it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
    /* the pipe of the documentation, through a shell */
    char sh[3 * IT_PATH_MAX + 256];
    snprintf(sh, sizeof sh,
             "'%s' inspect '%s' --csv | '%s' bridge --domain %s --rate %s --pace --speed 2 "
             "--stream-id pipe-0 --json",
             e.gait, walk[0], e.gait, dom, rate);
    p = it_spawn((const char *const[]){ "/bin/sh", "-c", sh, NULL }, logp[PIPE]);
    it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
    p = it_spawn((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", rate,
                                        "--units", "mm", "--speed", "2", "--stream-id",
                                        "dirty-0", "--json", dirty, NULL },
                 logp[DIRTY]);
    it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
    /* two walkers' markers in one header: refused before DDS without
     * --markers-of, one stream with it */
    {
        char eo[4096], ee[8192];
        int trc = it_run((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", rate,
                                                twin, NULL },
                         20, eo, sizeof eo, ee, sizeof ee);
        if (trc != 2 || !strstr(ee, "several subjects ('A22', 'B7'"))
            it_fail("two subjects' markers without --markers-of: exit %d: %s", trc, ee);
    }
    p = it_spawn((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", rate,
                                        "--speed", "2", "--stream-id", "twin-0", "--markers-of",
                                        "B7", twin, NULL },
                 logp[TWIN]);
    it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
    /* OpenSim's set: the replay of the TRC, and its markers through the
     * bridge with the walk as the functional calibration (Y up, as the
     * format's convention and the replay say) */
    if (have_osim) {
        gait_trial *ot = NULL;
        if (gait_trial_read(osim, &ot, &ge) != 0)
            it_fail("read %s: %s", osim, ge.msg);
        char osx[IT_PATH_MAX + 16], orate[32];
        snprintf(osx, sizeof osx, "%s/osim.txt", dir);
        write_markers(osx, ot, 1.0, 0, -1, NULL);
        snprintf(orate, sizeof orate, "%g", gait_trial_rate(ot));
        /* a walker standing still: every frame the first one's */
        char still[IT_PATH_MAX + 16];
        snprintf(still, sizeof still, "%s/still.txt", dir);
        {
            size_t onp = gait_trial_n_points(ot), onf = gait_trial_n_frames(ot);
            double *x = gait_trial_xyz(ot);
            for (size_t f = 1; f < onf; f++)
                memcpy(x + f * 3 * onp, x, 3 * onp * sizeof *x);
            write_markers(still, ot, 1.0, 0, -1, NULL);
        }
        gait_trial_free(ot);
        p = it_spawn((const char *const[]){ e.gait, "replay", "--domain", dom, "--rate", "2",
                                            "--stream-id", "osref-0", osim, NULL },
                     logp[OSREF]);
        it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
        p = it_spawn((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", orate,
                                            "--up", "+y", "--speed", "2", "--stream-id",
                                            "osexact-0", "--functional", osim, osx, NULL },
                     logp[OSEXACT]);
        it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
        /* calibrated on the stream's own first seconds: all of the walk
         * (2.5 s, within the 10 s held: the same fit as above), and its
         * first 1.5 s */
        p = it_spawn((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", orate,
                                            "--up", "+y", "--speed", "2", "--stream-id",
                                            "osself-0", "--functional", "self", osx, NULL },
                     logp[OSSELF]);
        it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
        p = it_spawn((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", orate,
                                            "--up", "+y", "--speed", "2", "--stream-id",
                                            "oshalf-0", "--functional", "self:1.5", "--json",
                                            osx, NULL },
                     logp[OSHALF]);
        it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
        /* no motion to fit the centres on: said, exit 1, no frame sent */
        char so[4096], se[8192];
        int src = it_run((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate",
                                                orate, "--up", "+y", "--no-pace", "--json",
                                                "--functional", "self:0.5", still, NULL },
                         30, so, sizeof so, se, sizeof se);
        if (src != 1 || !strstr(se, "first 2.0 s: no knee or ankle centre fitted") ||
            !strstr(se, "cannot be fitted, the stream ends") || !strstr(se, "holding on") ||
            !strstr(so, "\"frames_sent\":0,"))
            it_fail("a still walker with --functional self: exit %d: %s%s", src, so, se);
        it_log("a still walker with --functional self:0.5: exit 1, nothing sent: %s", se);
    } else {
        it_log("%s missing: the OpenSim set's stream not checked", osim);
    }
    it_log("final results: replay %d, markers exact %d, inspect pipe %d, damaged %d, second "
           "subject's %d, OpenSim replay %d, OpenSim markers %d",
           R[REF].n, R[EXACT].n, R[PIPE].n, R[DIRTY].n, R[TWIN].n, R[OSREF].n, R[OSEXACT].n);

    /* exact markers: the replay's strides, decisions and scores; the
     * pipe's: the same strides and decisions */
    /* every stride of the walk: the last one too, held back by the
     * analysis margin until the stream's end */
    int batch = it_batch_strides(walk[0]);
    if (R[REF].n != batch)
        it_fail("the replay of %s: %d strides answered, the batch analysis finds %d", walk[0],
                R[REF].n, batch);
    if (have_osim && (R[OSREF].n == 0 || R[OSREF].n != it_batch_strides(osim)))
        it_fail("the replay of %s: %d strides answered, the batch analysis finds %d", osim,
                R[OSREF].n, it_batch_strides(osim));
    static const int same_runs[] = { EXACT, PIPE, TWIN, OSEXACT, OSSELF };
    for (size_t ri = 0; ri < sizeof same_runs / sizeof same_runs[0]; ri++) {
        int run = same_runs[ri], ref = run >= OSEXACT ? OSREF : REF;
        if (run >= OSEXACT && !have_osim)
            continue;
        double dmax = 0;
        for (int k = 0; k < MAX_STRIDES; k++) {
            if (R[ref].has[k] != R[run].has[k])
                it_fail("%s: stride %d in one stream only", run_prefix[run], k);
            if (!R[ref].has[k])
                continue;
            if (strcmp(R[ref].top[k], R[run].top[k]) != 0)
                it_fail("%s stride %d: replay ranks %s first, bridge %s", run_prefix[run], k,
                        R[ref].top[k], R[run].top[k]);
            double dd = fabs(R[ref].score[k] - R[run].score[k]);
            dmax = dd > dmax ? dd : dmax;
        }
        double tol = run == PIPE ? 1e-3 : 0.0;
        if (!(dmax <= tol))
            it_fail("%s: scores differ from replay's by up to %g (tolerance %g)", run_prefix[run],
                    dmax, tol);
        it_log("%s = replay: %d strides, top %s, scores within %.1e", run_prefix[run], R[run].n,
               R[ref].top[0][0] ? R[ref].top[0] : R[ref].top[1], dmax);
    }
    static char text[1 << 16];
    /* the first 1.5 s: held, fitted, sent after; the walker found */
    if (have_osim) {
        it_read_text(logp[OSHALF], text, sizeof text);
        int right = 0;
        for (int k = 0; k < MAX_STRIDES; k++)
            right += R[OSHALF].has[k] && !strcmp(R[OSHALF].top[k], ids[2]);
        if (!strstr(text, "knee and ankle centres fitted on the stream's first 1.52 s (91 frames)") ||
            !strstr(text, "\"frames_sent\":151,") || R[OSHALF].n != R[OSREF].n ||
            right != R[OSHALF].n)
            it_fail("OpenSim set fitted on its first 1.5 s: %s first on %d of %d strides (want "
                    "%d), in:\n%s",
                    ids[2], right, R[OSHALF].n, R[OSREF].n, text);
        double dh = 0;
        for (int k = 0; k < MAX_STRIDES; k++)
            if (R[OSHALF].has[k])
                dh = fmax(dh, fabs(R[OSHALF].score[k] - R[OSREF].score[k]));
        it_log("OpenSim set fitted on the stream's first 1.5 s: %s first on %d of %d strides, "
               "scores within %.1e of the replay's",
               ids[2], right, R[OSHALF].n, dh);
    }
    it_read_text(logp[PIPE], text, sizeof text);
    char want[160];
    snprintf(want, sizeof want, "\"markers\":%zu,\"marker_set\":\"pig\",", np);
    if (!strstr(text, want) || !strstr(text, "joint centres: hip Harrington"))
        it_fail("inspect pipe: no '%s' or joint centres line in:\n%s", want, text);

    /* the damaged copy: the garbage refused by its number (header line 1,
     * frame f at line 2 + f, the garbage before frame 50), every frame sent
     * (the knee's gap filled by gaitd), the walker found */
    it_read_text(logp[DIRTY], text, sizeof text);
    snprintf(want, sizeof want, "line %d refused", 2 + 50);
    if (!strstr(text, want))
        it_fail("damaged bridge: no '%s' in:\n%s", want, text);
    snprintf(want, sizeof want, "\"frames_sent\":%zu,\"lines_refused\":1,", nf);
    if (!strstr(text, want))
        it_fail("damaged bridge: want %s in:\n%s", want, text);
    int right = 0;
    for (int k = 0; k < MAX_STRIDES; k++)
        right += R[DIRTY].has[k] && !strcmp(R[DIRTY].top[k], ids[0]);
    if (R[DIRTY].n != batch || right != R[DIRTY].n)
        it_fail("damaged bridge: %s first on %d of %d strides", ids[0], right, R[DIRTY].n);
    it_log("damaged bridge: 1 line refused, %zu frames sent, %s first on %d of %d strides", nf,
           ids[0], right, R[DIRTY].n);

    gc_close(&ctx);
    it_gaitd_stop_clean(&d, 10);
    return 0;
}
