/* Integration: enroll, identify, list, show, delete, status through `gait`
 * against a real gaitd over loopback DDS; exit codes and --json output;
 * the "no gaitd answered" path (exit 3). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "gait/io.h"
#include "ithelp.h"

#define N_SUBJ 3

static void expect_rc(int rc, int want, const char *what)
{
    if (rc != want)
        it_fail("%s: exit %d, expected %d", what, rc, want);
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

/* The kinetics of the first result of a replay of file as stream id with
 * the body options given (NULL-terminated) into k (the JSON object, "" when
 * none came). */
static void live_kinetics_cmd(it_env *e, const char *cmd, const char *dir, const char *id,
                              const char *file, const char *const *body, char *k, size_t cap);
static void live_object(it_env *e, const char *cmd, const char *dir, const char *id,
                        const char *file, const char *const *body, const char *key, int final,
                        char *k, size_t cap);

static void live_kinetics(it_env *e, const char *dir, const char *id, const char *file,
                          const char *const *body, char *k, size_t cap)
{
    live_kinetics_cmd(e, "replay", dir, id, file, body, k, cap);
}

/* the same with gait bridge (cmd "bridge": body holds its --rate, --up) */
static void live_kinetics_cmd(it_env *e, const char *cmd, const char *dir, const char *id,
                              const char *file, const char *const *body, char *k, size_t cap)
{
    live_object(e, cmd, dir, id, file, body, "\"kinetics\":{", 0, k, cap);
}

/* the first result's JSON object `key` ("\"kinetics\":{"; with final, of
 * the first final revision that has it) of stream id sent by gait cmd */
static void live_object(it_env *e, const char *cmd, const char *dir, const char *id,
                        const char *file, const char *const *body, const char *key, int final,
                        char *k, size_t cap)
{
    char dom[16], logp[IT_PATH_MAX + 32], wlog[IT_PATH_MAX + 32];
    snprintf(dom, sizeof dom, "%d", e->domain);
    snprintf(logp, sizeof logp, "%s/replay-%s.log", dir, id);
    snprintf(wlog, sizeof wlog, "%s/watch-%s.log", dir, id);
    /* final: behind the model fits (seconds each under the sanitizers) */
    const char *wv[] = { e->gait, "watch", "--domain", dom, "--count", final ? "2" : "1", "--json",
                         "--stream", id, "--timeout", final ? "60" : "20", final ? "--final" : NULL, NULL };
    pid_t wp = it_spawn(wv, wlog);
    it_sleep(1.0);
    int replay = !strcmp(cmd, "replay");
    const char *rv[24] = { e->gait, cmd, "--domain", dom, "--stream-id", id, "--timeout", "20",
                           replay ? "--rate" : NULL, "4" };
    size_t n = replay ? 10 : 8;
    for (size_t i = 0; body[i] && n < 22; i++)
        rv[n++] = body[i];
    rv[n++] = file;
    rv[n] = NULL;
    pid_t rp = it_spawn(rv, logp);
    int rrc = it_wait(rp, 60), wrc = it_wait(wp, final ? 70 : 30);
    k[0] = '\0';
    FILE *f = fopen(wlog, "r");
    char line[16384];
    while (f && fgets(line, sizeof line, f)) {
        const char *a = strstr(line, key);
        const char *b = a ? strchr(a, '}') : NULL;
        if (a && b && !k[0])
            snprintf(k, cap, "%.*s", (int)(b - a + 1), a);
    }
    if (f)
        fclose(f);
    it_log("%s: %s exit %d, watch exit %d: %.300s", id, cmd, rrc, wrc, k);
    if (rrc != 0 || wrc != 0 || !k[0])
        it_fail("%s: no result with %s (%s exit %d, watch exit %d)", id, key, cmd, rrc, wrc);
}

/* fr as gait bridge's text at path: its joints, and its plates per foot
 * (force_l.x ... cop_r.z) or, with plates, its plates as they are
 * (plate1_force.x ... plateN_cop.z), to 9 digits; -1 when not written */
static int write_bridge_text(const char *path, const gc_frames *fr, int plates)
{
    FILE *o = fopen(path, "w");
    if (!o)
        return -1;
    fprintf(o, "time");
    for (int j = 0; j < gait_v1_JOINT_COUNT; j++)
        if (fr->joint_mask & (1u << j))
            for (int a = 0; a < 3; a++)
                fprintf(o, ",%s.%c", gait_proto_joint_name((gait_v1_Joint)j), "xyz"[a]);
    size_t items = plates ? fr->n_plates : 2;
    for (size_t k = 0; k < items; k++)
        for (int q = 0; q < 6; q++) {
            if (plates)
                fprintf(o, ",plate%zu_%s.%c", k + 1, q < 3 ? "force" : "cop", "xyz"[q % 3]);
            else
                fprintf(o, ",%s_%c.%c", q < 3 ? "force" : "cop", k ? 'r' : 'l', "xyz"[q % 3]);
        }
    fputc('\n', o);
    const double *fv = plates ? fr->plates : fr->foot;
    for (size_t i = 0; fv && i < fr->n_frames; i++) {
        fprintf(o, "%.9f", (double)i / fr->rate_hz);
        for (int j = 0; j < gait_v1_JOINT_COUNT; j++)
            if (fr->joint_mask & (1u << j))
                for (int a = 0; a < 3; a++) {
                    double v = fr->xyz[(i * gait_v1_JOINT_COUNT + (size_t)j) * 3 + (size_t)a];
                    if (isfinite(v))
                        fprintf(o, ",%.9f", v);
                    else
                        fprintf(o, ",");
                }
        for (size_t k = 0; k < items; k++)
            for (int q = 0; q < 6; q++) {
                const double *v = &fv[(i * items + k) * GAIT_DYN_FOOT_VALUES];
                if (isfinite(v[0]) && isfinite(v[q]))
                    fprintf(o, ",%.9f", v[q]);
                else
                    fprintf(o, ",");
            }
        fputc('\n', o);
    }
    return fclose(o) == 0 && fv ? 0 : -1;
}

/* replay --plates's kinetics (the plates given to the feet by gaitd) */
static char k_unassigned[2048];

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "roundtrip", 170);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "roundtrip");

    /* subjects: Kinect Run1 / Run2 when GAIT_DATA has them, else synthetic */
    char paths[N_SUBJ][2][IT_PATH_MAX];
    char ids[N_SUBJ][64];
    const char *data = getenv("GAIT_DATA");
    int real = 0;
    if (data && *data) {
        real = 1;
        int subj[N_SUBJ] = { 1, 2, 3 };
        for (int k = 0; k < N_SUBJ && real; k++)
            for (int r = 1; r <= 2; r++) {
                snprintf(paths[k][r - 1], IT_PATH_MAX,
                         "%s/kinect-ucalgary/sub%d/Run%d/subject%d_Seq_%d_Gen_%c_GeometricPositions_N.csv",
                         data, subj[k], r, subj[k], r, 'F');
                struct stat sb;
                if (stat(paths[k][r - 1], &sb) != 0 || sb.st_size == 0) {
                    snprintf(paths[k][r - 1], IT_PATH_MAX,
                             "%s/kinect-ucalgary/sub%d/Run%d/subject%d_Seq_%d_Gen_%c_GeometricPositions_N.csv",
                             data, subj[k], r, subj[k], r, 'M');
                    if (stat(paths[k][r - 1], &sb) != 0 || sb.st_size == 0)
                        real = 0;
                }
            }
        for (int k = 0; k < N_SUBJ; k++)
            snprintf(ids[k], sizeof ids[k], "sub%d", subj[k]);
    }
    if (!real) {
        it_log("using built-in synthetic walkers (GAIT_DATA %s)", data ? "lacks the files" : "unset");
        it_synth_population(dir, N_SUBJ, 10.0, paths);
        for (int k = 0; k < N_SUBJ; k++)
            snprintf(ids[k], sizeof ids[k], "synth%02d", k + 1);
    }

    /* with the data, Schwartz 2008 as gaitd's normative reference (it has
     * the pelvic tilt's band) */
    char norm[IT_PATH_MAX], pig[IT_PATH_MAX], full[IT_PATH_MAX];
    /* the model fits never shed (refine_max_cpu_pressure 1): the 5-link
     * stream below waits for its refined results, which under the
     * sanitizers' load would otherwise go out unrefined */
    const char *extra[] = { "--normative_file", norm, "--refine_max_cpu_pressure", "1", NULL };
    const char *extra_synth[] = { "--refine_max_cpu_pressure", "1", NULL };
    if (real) {
        snprintf(norm, sizeof norm, "%s/normative/Schwartz2008.json", data);
        snprintf(pig, sizeof pig, "%s/c3d/gait-pig.c3d", data);
        snprintf(full, sizeof full, "%s/opensim/subject01_walk.trc", data);
    }
    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    it_daemon d;
    it_gaitd_start(&d, &e, &ctx, state, real ? extra : extra_synth, 30);

    static char out[1 << 16];
    expect_rc(it_gait(&e, 20, out, sizeof out, "status", "--json", NULL), 0, "status");
    /* plain loopback DDS: gaitd says so */
    if (!strstr(out, "\"security\":\"open\""))
        it_fail("status: no \"security\":\"open\" on plain DDS: %s", out);
    if (!strstr(out, "\"health\":\"ok\"") && !strstr(out, "\"health\""))
        it_fail("status --json without health: %s", out);

    expect_rc(it_gait(&e, 20, out, sizeof out, "list", "--json", NULL), 0, "list (empty)");
    if (count_lines(out) != 0)
        it_fail("empty gallery listed %d subjects", count_lines(out));

    int rc = it_gait(&e, 30, out, sizeof out, "identify", "--json", paths[0][1], NULL);
    if (rc != 6 && rc != 5)
        it_fail("identify with an empty gallery: exit %d, expected 6 (unknown)", rc);

    for (int k = 0; k < N_SUBJ; k++) {
        char name[80];
        snprintf(name, sizeof name, "walker %d", k + 1);
        expect_rc(it_gait(&e, 30, out, sizeof out, "enroll", "--subject", ids[k], "--name", name,
                          "--json", paths[k][0], NULL),
                  0, "enroll");
        if (!strstr(out, "\"status\":\"ok\""))
            it_fail("enroll --json: %s", out);
    }
    expect_rc(it_gait(&e, 20, out, sizeof out, "list", "--json", NULL), 0, "list");
    if (count_lines(out) != N_SUBJ)
        it_fail("list: %d subjects, expected %d:\n%s", count_lines(out), N_SUBJ, out);
    for (int k = 0; k < N_SUBJ; k++) {
        char want[256];
        snprintf(want, sizeof want, "\"subject\":\"%s\"", ids[k]);
        if (!strstr(out, want))
            it_fail("list lacks %s", ids[k]);
    }
    expect_rc(it_gait(&e, 20, out, sizeof out, "show", ids[0], "--json", NULL), 0, "show");
    if (!strstr(out, ids[0]) || !strstr(out, "\"templates\":["))
        it_fail("show --json: %s", out);

    /* identify each probe walk (Run2): the open-set decision (exit 0 and
     * the subject) and the rank-1 candidate */
    int correct = 0, rank1 = 0;
    for (int k = 0; k < N_SUBJ; k++) {
        rc = it_gait(&e, 30, out, sizeof out, "identify", "--json", paths[k][1], NULL);
        char want[256];
        snprintf(want, sizeof want, "\"subject\":\"%s\"", ids[k]);
        int ok = rc == 0 && strstr(out, want) != NULL;
        snprintf(want, sizeof want, "\"candidates\":[{\"subject\":\"%s\"", ids[k]);
        int r1 = strstr(out, want) != NULL;
        it_log("identify %s: exit %d, %s, rank-1 %s", ids[k], rc, ok ? "recognised" : "not recognised",
               r1 ? "correct" : "wrong");
        if (rc != 0 && rc != 6)
            it_fail("identify: exit %d", rc);
        if (!strstr(out, "\"decision\":"))
            it_fail("identify --json without a decision: %s", out);
        correct += ok;
        rank1 += r1;
    }
    it_log("recognised %d/%d probe walks (open set), rank-1 correct %d/%d", correct, N_SUBJ,
           rank1, N_SUBJ);
    if (rank1 < N_SUBJ - 1)
        it_fail("rank-1 candidate wrong for %d of %d probe walks", N_SUBJ - rank1, N_SUBJ);
    /* a lower-body Plug-in Gait walk: its pelvic tilt crosses the wire
     * (ANGLE_PELVIS) and comes back scored against the pelvic band, beside
     * hip, knee and ankle; the Kinect walks have none */
    if (real) {
        rc = it_gait(&e, 30, out, sizeof out, "identify", "--json", pig, NULL);
        const char *pt = strstr(out, "{\"reference\":\"normative\",\"channel\":\"pelvis\"");
        it_log("identify gait-pig.c3d: exit %d, pelvic tilt %.120s", rc, pt ? pt : "none");
        if ((rc != 0 && rc != 6) || !pt || !strstr(out, "\"channel\":\"knee\""))
            it_fail("gait-pig.c3d: no pelvic tilt deviation: %.400s", out);
        rc = it_gait(&e, 30, out, sizeof out, "identify", "--json", paths[0][1], NULL);
        if ((rc != 0 && rc != 6) || strstr(out, "\"channel\":\"pelvis\""))
            it_fail("a Kinect walk: exit %d, or with a pelvic tilt deviation: %.400s", rc, out);
        /* a full-body set with pelvis markers (OpenSim subject01: the
         * trunk measured too) has its pelvic tilt measured and scored */
        rc = it_gait(&e, 30, out, sizeof out, "identify", "--json", full, NULL);
        pt = strstr(out, "{\"reference\":\"normative\",\"channel\":\"pelvis\"");
        it_log("identify subject01_walk.trc: exit %d, pelvic tilt %.120s", rc, pt ? pt : "none");
        if ((rc != 0 && rc != 6) || !pt)
            it_fail("subject01_walk.trc: no pelvic tilt deviation: %.400s", out);
    }

    /* the model fit honours the declared body: a 5-link stream with a
     * prosthesis gets refined results of the 5-link model. The first live
     * stream, so that no other stream's strides wait for the fit before
     * its own (a fit takes seconds under the thread sanitizer) */
    {
        static char f5[512];
        const char *b5[] = { "--height", "1.75", "--body-mass", "75", "--model", "5", "--prosthesis",
                             "r,shank,1.2,0.35,0.012,0.42", NULL };
        live_object(&e, "replay", dir, "fit-5", paths[1][0], b5, "\"fit\":{", 1, f5, sizeof f5);
        if (!strstr(f5, "\"model\":\"5-link\""))
            it_fail("a 5-link stream's refined result: %s", f5);
        /* what was fitted, as gait watch prints it: no foot (its scale
         * null), and the 75 kg are the trunk, both thighs, the biological
         * shank (its foot lumped in) and the 1.2 kg prosthetic shank */
        const char *sm = strstr(f5, "\"segment_mass_kg\":{\"trunk\":");
        const char *th = sm ? strstr(sm, "\"thigh\":") : NULL, *sh = sm ? strstr(sm, "\"shank\":") : NULL;
        double mt = sm ? strtod(sm + strlen("\"segment_mass_kg\":{\"trunk\":"), NULL) : NAN;
        double mth = th ? strtod(th + 8, NULL) : NAN, msh = sh ? strtod(sh + 8, NULL) : NAN;
        it_log("5-link fit: trunk %g, thigh %g, shank %g kg", mt, mth, msh);
        if (!(fabs(mt + 2 * mth + msh + 1.2 - 75.0) < 0.01) || !strstr(f5, "\"mass_scale_log\":[") ||
            !strstr(f5, ",null],\"mass_scale_log_sigma\"") || !strstr(f5, "\"foot\":null}") ||
            !strstr(f5, "\"at_bound\":["))
            it_fail("a 5-link stream's fitted body: %s", f5);
    }

    /* live enrollment from a replayed stream, watched by `gait watch` */
    {
        char dom[16], logp[IT_PATH_MAX + 32], wlog[IT_PATH_MAX + 32];
        snprintf(dom, sizeof dom, "%d", e.domain);
        snprintf(logp, sizeof logp, "%s/replay.log", dir);
        snprintf(wlog, sizeof wlog, "%s/watch.log", dir);
        const char *wv[] = { e.gait, "watch", "--domain", dom, "--count", "3", "--json",
                             "--stream", "live-0", "--timeout", "20", NULL };
        pid_t wp = it_spawn(wv, wlog);
        /* a Kinect walk holds 2-3 strides: loop it */
        const char *rv[] = { e.gait, "replay", "--domain", dom, "--stream-id", "live-0",
                             "--rate", "2", "--loop", real ? "4" : "1", "--timeout", "20",
                             paths[1][0], NULL };
        pid_t rp = it_spawn(rv, logp);
        it_sleep(1.0);
        rc = it_gait(&e, 60, out, sizeof out, "enroll", "--subject", "live01", "--stream", "live-0",
                     "--strides", "3", "--enroll-timeout", "30", "--json", NULL);
        int rrc = it_wait(rp, 60);
        int wrc = it_wait(wp, 30);
        it_log("live enrollment: exit %d (%s), replay exit %d, watch exit %d", rc, out, rrc, wrc);
        if (rc != 0 || !strstr(out, "\"status\":\"ok\""))
            it_fail("enroll --stream: exit %d", rc);
        if (rrc != 0)
            it_fail("gait replay --stream-id: exit %d", rrc);
        if (wrc != 0)
            it_fail("gait watch --count 3: exit %d", wrc);
        FILE *f = fopen(wlog, "r");
        int lines = 0, kin = 0;
        char line[8192];
        while (f && fgets(line, sizeof line, f)) {
            if (!strstr(line, "\"stream\":\"live-0\""))
                continue;
            lines++;
            /* each stride's kinetics, forces estimated: a number, not null */
            const char *k = strstr(line, "\"kinetics\":{\"j2_hip\":");
            double j2a = NAN;
            const char *a = k ? strstr(k, "\"j2_ankle\":") : NULL;
            if (a && sscanf(a, "\"j2_ankle\":[%lf", &j2a) == 1 && j2a > 0.05 && j2a < 5.0)
                kin++;
        }
        if (f)
            fclose(f);
        if (lines != 3)
            it_fail("gait watch printed %d result lines for live-0, expected 3", lines);
        it_log("live-0: %d of %d results with kinetics", kin, lines);
        if (kin == 0)
            it_fail("no live-0 result carried the stride's kinetics (ankle J2 per kg)");
        expect_rc(it_gait(&e, 20, out, sizeof out, "show", "live01", "--json", NULL), 0,
                  "show live01");
        expect_rc(it_gait(&e, 20, out, sizeof out, "delete", "live01", NULL), 0, "delete live01");
    }

    /* the walker's body over StreamInfo (gait replay --body-mass,
     * --prosthesis): per kilogram the kinetics do not depend on the body
     * mass (the table's segments scale with it), a prosthetic shank
     * changes them and says so */
    {
        static char k50[2048], k90[2048], kp[2048];
        const char *b50[] = { "--height", "1.75", "--body-mass", "50", NULL };
        const char *b90[] = { "--height", "1.75", "--body-mass", "90", NULL };
        const char *bp[] = { "--height", "1.75", "--body-mass", "75", "--prosthesis",
                             "r,shank,1.2,0.35,0.012,0.42", NULL };
        live_kinetics(&e, dir, "body-50", paths[1][0], b50, k50, sizeof k50);
        live_kinetics(&e, dir, "body-90", paths[1][0], b90, k90, sizeof k90);
        live_kinetics(&e, dir, "body-pro", paths[1][0], bp, kp, sizeof kp);
        if (strcmp(k50, k90))
            it_fail("kinetics per kg differ between 50 and 90 kg: %s / %s", k50, k90);
        if (!strstr(kp, "\"prosthesis\":true") || !strstr(k50, "\"prosthesis\":false") ||
            !strcmp(kp, k50))
            it_fail("a prosthetic shank not in the kinetics: %s / %s", kp, k50);
    }

    /* force plates live: gait replay sends subject01's plates per foot
     * (Frame.forces, as a capture system that assigns them streams
     * them); the stride's kinetics take them as measured and agree with
     * `gait invdyn` on the file with the same body, per joint and leg
     * within 3 % (estimated: the hip's 30 % lower) */
    if (real) {
        char mot[IT_PATH_MAX];
        snprintf(mot, sizeof mot, "%s/opensim/subject01_walk_grf.mot", data);
        static char km[2048], inv[1 << 16], ierr[4096];
        const char *bm[] = { "--height", "1.8", "--body-mass", "72.6", "--forces", mot, NULL };
        live_kinetics(&e, dir, "plates-0", full, bm, km, sizeof km);
        const char *iv[] = { e.gait, "invdyn", full, "--forces", mot, "--table", "dempster",
                             "--height", "1.8", "--body-mass", "72.6", "--json", NULL };
        int irc = it_run(iv, 30, inv, sizeof inv, ierr, sizeof ierr);
        double meas = NAN;
        const char *mp = strstr(km, "\"measured\":");
        if (mp)
            sscanf(mp, "\"measured\":%lf", &meas);
        if (irc != 0 || !(meas > 0.8))
            it_fail("plates live: invdyn exit %d, measured share %g: %s", irc, meas, km);
        static const char *const jn[3] = { "hip", "knee", "ankle" };
        for (int j = 0; j < 3 && irc == 0; j++) {
            char key[32];
            snprintf(key, sizeof key, "\"j2_%s\":[", jn[j]);
            const char *kp = strstr(km, key);
            double live[2] = { NAN, NAN };
            if (kp)
                sscanf(kp + strlen(key), "%lf,%lf", &live[0], &live[1]);
            for (int sd = 0; sd < 2; sd++) {
                snprintf(key, sizeof key, "\"%s_%c\":{", jn[j], sd ? 'r' : 'l');
                const char *q = strstr(inv, key), *j2 = q ? strstr(q, "\"J2\":") : NULL;
                double off = j2 ? strtod(j2 + 5, NULL) / 72.6 : NAN;
                it_log("plates live %s %c: J2 %.4f N m s/kg, gait invdyn %.4f", jn[j],
                       sd ? 'r' : 'l', live[sd], off);
                if (!(fabs(live[sd] - off) <= 0.03 * off))
                    it_fail("plates live: %s %c J2 %.4f against gait invdyn's %.4f", jn[j],
                            sd ? 'r' : 'l', live[sd], off);
            }
        }
        /* the plates as they are (`--plates`: Frame.plates, as a capture
         * system that does not assign them streams them): gaitd gives them
         * to the feet itself (gait_dyn_live_plates_frame), a contact's
         * first frames given to its foot once decided
         * (gait_dyn_live_plates_backfill): the same kinetics and measured
         * share as the per-foot stream's, to the JSON's 4 digits */
        char *ku = k_unassigned;
        const size_t ku_cap = sizeof k_unassigned;
        const char *bu[] = { "--height", "1.8", "--body-mass", "72.6", "--forces", mot, "--plates", NULL };
        live_kinetics(&e, dir, "plates-u", full, bu, ku, ku_cap);
        double measu = NAN;
        const char *mu = strstr(ku, "\"measured\":");
        if (mu)
            sscanf(mu, "\"measured\":%lf", &measu);
        double measa = NAN;
        const char *ma = strstr(km, "\"measured\":");
        if (ma)
            sscanf(ma, "\"measured\":%lf", &measa);
        if (!(measu > 0.75) || !(fabs(measu - measa) <= 2e-4))
            it_fail("plates unassigned: measured share %g, per foot %g: %s", measu, measa, ku);
        for (int j = 0; j < 3; j++) {
            char key[32];
            snprintf(key, sizeof key, "\"j2_%s\":[", jn[j]);
            const char *pa = strstr(km, key), *pu = strstr(ku, key);
            double a[2] = { NAN, NAN }, u[2] = { NAN, NAN };
            if (pa)
                sscanf(pa + strlen(key), "%lf,%lf", &a[0], &a[1]);
            if (pu)
                sscanf(pu + strlen(key), "%lf,%lf", &u[0], &u[1]);
            for (int sd = 0; sd < 2; sd++) {
                it_log("plates unassigned %s %c: J2 %.4f, per foot %.4f", jn[j], sd ? 'r' : 'l', u[sd], a[sd]);
                if (!(fabs(u[sd] - a[sd]) <= 1e-3 * a[sd]))
                    it_fail("plates unassigned: %s %c J2 %.4f against %.4f per foot", jn[j], sd ? 'r' : 'l',
                            u[sd], a[sd]);
            }
        }
    }

    /* the same walk as gait bridge's text, its plates per foot as force
     * columns (force_l.x ... cop_r.z, as a capture script prints them):
     * the same kinetics as the replay's, to the text's digits */
    if (real) {
        char mot[IT_PATH_MAX], txt[IT_PATH_MAX + 16];
        snprintf(mot, sizeof mot, "%s/opensim/subject01_walk_grf.mot", data);
        snprintf(txt, sizeof txt, "%s/plates.txt", dir);
        gait_trial *t = NULL;
        gait_error ge;
        gc_frames fr;
        memset(&fr, 0, sizeof fr);
        if (gait_trial_read(full, &t, &ge) || gait_trial_attach_grf(t, mot, &ge) ||
            gc_frames_from_trial(t, NULL, &fr, "it", full) ||
            gc_frames_foot_forces(t, NULL, &fr, "it", full) || !fr.foot)
            it_fail("subject01 with its plates per foot: %s", ge.msg);
        char txtp[IT_PATH_MAX + 16];
        snprintf(txtp, sizeof txtp, "%s/plates-u.txt", dir);
        gc_frames_plates(t, &fr, "it", full);
        gait_trial_free(t);
        if (write_bridge_text(txt, &fr, 0) || write_bridge_text(txtp, &fr, 1))
            it_fail("write %s, %s", txt, txtp);
        char rate[32];
        snprintf(rate, sizeof rate, "%g", fr.rate_hz);
        const char *up = fr.up_axis == gait_v1_AXIS_Y_POS ? "+y" : "+z";
        gc_frames_free(&fr);
        static char kb[2048], kr[2048];
        const char *bb[] = { "--rate", rate, "--up", up, "--height", "1.8", "--body-mass", "72.6",
                             NULL };
        live_kinetics_cmd(&e, "bridge", dir, "plates-b", txt, bb, kb, sizeof kb);
        const char *br[] = { "--height", "1.8", "--body-mass", "72.6", "--forces", mot, NULL };
        live_kinetics(&e, dir, "plates-1", full, br, kr, sizeof kr);
        double mb = NAN, mr = NAN, hb = NAN, hr = NAN;
        const char *q = strstr(kb, "\"measured\":");
        if (q)
            sscanf(q, "\"measured\":%lf", &mb);
        q = strstr(kr, "\"measured\":");
        if (q)
            sscanf(q, "\"measured\":%lf", &mr);
        q = strstr(kb, "\"j2_hip\":[");
        if (q)
            sscanf(q, "\"j2_hip\":[%lf", &hb);
        q = strstr(kr, "\"j2_hip\":[");
        if (q)
            sscanf(q, "\"j2_hip\":[%lf", &hr);
        it_log("bridge text with force columns: measured %.3f, hip J2 %.4f; replay %.3f, %.4f",
               mb, hb, mr, hr);
        if (!(mb > 0.8) || !(fabs(mb - mr) < 0.02) || !(fabs(hb - hr) <= 0.005 * hr))
            it_fail("bridge with force columns: %s against the replay's %s", kb, kr);
        /* the plates as they are, as plate columns: gaitd assigns them, the
         * kinetics those of replay --plates (to the text's digits) */
        static char kp[2048];
        live_kinetics_cmd(&e, "bridge", dir, "plates-bu", txtp, bb, kp, sizeof kp);
        double mp = NAN, hp = NAN, mu = NAN, hu = NAN;
        if ((q = strstr(kp, "\"measured\":")))
            sscanf(q, "\"measured\":%lf", &mp);
        if ((q = strstr(kp, "\"j2_hip\":[")))
            sscanf(q, "\"j2_hip\":[%lf", &hp);
        if ((q = strstr(k_unassigned, "\"measured\":")))
            sscanf(q, "\"measured\":%lf", &mu);
        if ((q = strstr(k_unassigned, "\"j2_hip\":[")))
            sscanf(q, "\"j2_hip\":[%lf", &hu);
        it_log("bridge text with plate columns: measured %.3f, hip J2 %.4f; replay --plates %.3f, %.4f",
               mp, hp, mu, hu);
        if (!(mp > 0.75) || !(fabs(mp - mu) < 0.02) || !(fabs(hp - hu) <= 0.005 * hu))
            it_fail("bridge with plate columns: %s against replay --plates' %s", kp, k_unassigned);
    }

    /* the same lower-body walk live: gait replay sends its pelvis axis as
     * JOINT_PELVIS_UP and no neck, and gaitd's stride results score the
     * pelvic tilt */
    if (real) {
        char dom[16], logp[IT_PATH_MAX + 32], wlog[IT_PATH_MAX + 32];
        snprintf(dom, sizeof dom, "%d", e.domain);
        snprintf(logp, sizeof logp, "%s/replay-pig.log", dir);
        snprintf(wlog, sizeof wlog, "%s/watch-pig.log", dir);
        const char *wv[] = { e.gait, "watch", "--domain", dom, "--count", "1", "--json",
                             "--stream", "pig-0", "--timeout", "20", NULL };
        pid_t wp = it_spawn(wv, wlog);
        it_sleep(1.0);
        const char *rv[] = { e.gait, "replay", "--domain", dom, "--stream-id", "pig-0", "--rate", "2",
                             "--loop", "2", "--timeout", "20", pig, NULL };
        pid_t rp = it_spawn(rv, logp);
        int rrc = it_wait(rp, 60);
        int wrc = it_wait(wp, 30);
        FILE *f = fopen(wlog, "r");
        char line[16384];
        int pelvis = 0, knee = 0, n = 0, pig_kin = 0;
        while (f && fgets(line, sizeof line, f)) {
            if (!strstr(line, "\"stream\":\"pig-0\""))
                continue;
            n++;
            pelvis += strstr(line, "\"channel\":\"pelvis\"") != NULL;
            knee += strstr(line, "\"channel\":\"knee\"") != NULL;
            /* a lower-body set has no trunk to estimate the ground's
             * reaction by: a leg's kinetics only where its plates
             * measured it (the replay sends gait-pig's two plates per
             * foot), null elsewhere */
            const char *kq = strstr(line, "\"kinetics\":{");
            double meas = -1;
            const char *mq = kq ? strstr(kq, "\"measured\":") : NULL;
            if (mq)
                meas = atof(mq + strlen("\"measured\":"));
            if (!kq || !mq ||
                (!strstr(kq, "\"kinetics\":{\"j2_hip\":[null,null]") && !(meas > 0.5)))
                it_fail("pig-0: kinetics without a trunk, the forces not measured: %.300s", line);
            pig_kin += kq && !strstr(kq, "\"kinetics\":{\"j2_hip\":[null,null]");
        }
        if (f)
            fclose(f);
        it_log("gait-pig.c3d live: replay exit %d, watch exit %d, %d results, pelvic tilt scored "
               "in %d, a leg's kinetics (measured) in %d", rrc, wrc, n, pelvis, pig_kin);
        if (rrc != 0 || wrc != 0 || n < 1 || pelvis < 1 || knee < 1)
            it_fail("gait-pig.c3d live: replay %d, watch %d, %d results, %d with the pelvic tilt",
                    rrc, wrc, n, pelvis);
    }

    expect_rc(it_gait(&e, 20, out, sizeof out, "delete", ids[0], NULL), 0, "delete");
    expect_rc(it_gait(&e, 20, out, sizeof out, "show", ids[0], NULL), 4, "show deleted");
    expect_rc(it_gait(&e, 20, out, sizeof out, "delete", ids[0], NULL), 4, "delete again");
    expect_rc(it_gait(&e, 20, out, sizeof out, "list", "--json", NULL), 0, "list after delete");
    if (count_lines(out) != N_SUBJ - 1)
        it_fail("after delete: %d subjects listed", count_lines(out));
    /* the older form, GalleryQuery's GALLERY_DELETE, still served by
     * default (gallery_query_delete; gait delete uses GalleryDelete) */
    char why[256] = "";
    int qst = it_delete_request(&ctx, GAIT_TOPIC_GALLERY_QUERY, ids[1], why, sizeof why, 10);
    if (qst != gait_v1_STATUS_OK)
        it_fail("GalleryQuery GALLERY_DELETE of %s: status %d (%s)", ids[1], qst, why);
    /* a malformed deletion (an id gait delete would not send): refused,
     * answered, counted */
    qst = it_delete_request(&ctx, GAIT_TOPIC_GALLERY_DELETE, "no such id!", why, sizeof why, 10);
    if (qst != gait_v1_STATUS_INVALID || !strstr(why, "invalid subject id"))
        it_fail("GalleryDelete of an invalid id: status %d (%s)", qst, why);
    expect_rc(it_gait(&e, 20, out, sizeof out, "list", "--json", NULL), 0, "list after delete");
    if (count_lines(out) != N_SUBJ - 2)
        it_fail("after the GalleryQuery delete: %d subjects listed", count_lines(out));
    expect_rc(it_gait(&e, 10, out, sizeof out, "enroll", "--help", NULL), 0, "enroll --help");
    expect_rc(it_gait(&e, 10, out, sizeof out, "enroll", "--bogus", NULL), 2, "usage error");

    /* nobody on another domain: exit 3 with the documented message */
    {
        char dom[16], err[4096];
        snprintf(dom, sizeof dom, "%d", e.domain + 100);
        const char *av[] = { e.gait, "status", "--domain", dom, "--timeout", "1", NULL };
        rc = it_run(av, 20, out, sizeof out, err, sizeof err);
        if (rc != 3 || !strstr(err, "no gaitd answered on domain"))
            it_fail("no daemon: exit %d, stderr '%s'", rc, err);
        it_log("no daemon on domain %s: exit 3, \"%.*s\"", dom, (int)strcspn(err, "\n"), err);
    }

    double el;
    int st = it_daemon_stop(&d, SIGTERM, 10, &el);
    if (st < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        it_daemon_dump_log(&d, 4000);
        it_fail("gaitd did not stop cleanly (status %d)", st);
    }
    it_log("gaitd stopped in %.2f s", el);
    gc_close(&ctx);
    printf("{\"name\":\"roundtrip\",\"data\":\"%s\",\"probes\":%d,\"recognised\":%d,"
           "\"rank1_correct\":%d}\n",
           real ? "kinect-ucalgary" : "synthetic", N_SUBJ, correct, rank1);
    return 0;
}
