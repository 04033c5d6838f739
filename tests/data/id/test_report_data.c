/* `gait report` on real recordings (GAIT_DATA; skip without it).
 *
 *   Kinect sub1, Run3 (an induced right-leg abnormality) against its
 *   normal Run1 as the baseline, with a normative reference built from
 *   Run1 of sub2..sub10 (`gait normative`): the right knee lies further
 *   from its baseline than the left (the figures gaitd gives for the same
 *   walk, `gait identify --subject sub1`, README: 14.0 and 9.0 deg), and
 *   the right knee deviates most from the reference.
 *   OpenSim subject01 (TRC + GRF file, a treadmill: the belt's speed is
 *   in the stride length): the report's kinetics are gait invdyn's (the
 *   same pipeline: the right ankle's peak moment to 1e-4, the JSON's
 *   digits), within 35 % of OpenSim's own inverse dynamics (a 10-dof 3D
 *   model: 130 N m plantarflexor), and the stride is not refused for its
 *   length; with --events force the strides by the GRF file's plates,
 *   those gait invdyn finds.
 *   gait-raw.c3d (two force plates, no body mass): the left stride's leg
 *   was on a plate, the kinetics are per kg of an assumed 70 kg, and the
 *   ankle's plantarflexor peak lies within 2 SD of the published one
 *   (Schwartz 2008, free speed: the report's corridor). Against gait-pig.c3d
 *   (the same walk, processed by Plug-in Gait) as the baseline: the left
 *   leg's energy criterion J3 of the ankle within 10 %, and no figure of
 *   the right leg, which stepped off the plates in that stride. A lighter
 *   left shank (--segment, a prosthesis) changes the left knee's moment,
 *   not the ankle's (bottom-up: the foot comes first). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gait/normative.h"
#include "testutil.h"

static char out[1 << 17];

/* the number at path "a" > "b" > ... > key, each the key of an object
 * found in turn after the previous */
static double at(const char *json, const char *const *path, const char *key)
{
    const char *p = json;
    char pat[96];
    for (; *path && p; path++) {
        snprintf(pat, sizeof pat, "\"%s\":%s", *path,
                 !strcmp(*path, "strides") && strstr(json, "\"sessions\"") ? "[" : "{");
        p = strstr(p, pat);
    }
    return p ? gait_test_json_number(p, key) : NAN;
}

int main(void)
{
    gait_test_require_data();
    const char *data = gait_test_data_dir();
    char dir[] = "/tmp/gait_report_dataXXXXXX", a[16384], kin[600];
    if (!mkdtemp(dir))
        return 1;
    snprintf(kin, sizeof kin, "%s/kinect-ucalgary", data);

    int n = snprintf(a, sizeof a, "normative --out '%s/kn.json'", dir);
    for (int s = 2; s <= 10; s++)
        n += snprintf(a + n, sizeof a - (size_t)n, " '%s'/sub%d/Run1/*GeometricPositions*", kin, s);
    GAIT_CHECK(gait_test_run_gait(a, out, sizeof out) == 0, "gait normative");
    snprintf(a, sizeof a, "report --normative '%s/kn.json' --baseline '%s'/sub1/Run1/*Geometric* "
             "'%s'/sub1/Run3/*Geometric* --out '%s/k.html' --json", dir, kin, kin, dir);
    GAIT_CHECK(gait_test_run_gait(a, out, sizeof out) == 0, "report sub1 Run3");
    const char *own_l[] = { "own_baseline", "gps_deg", "left", NULL };
    const char *own_r[] = { "own_baseline", "gps_deg", "right", NULL };
    double kl = at(out, own_l, "knee"), kr = at(out, own_r, "knee");
    printf("Kinect sub1 Run3 against Run1: knee left %.1f, right %.1f deg from the baseline\n",
           kl, kr);
    GAIT_CHECK(fabs(kl - 9.0) < 0.5 && fabs(kr - 14.0) < 0.5,
               "own-baseline knee %.1f / %.1f, gaitd's 9.0 / 14.0", kl, kr);
    GAIT_CHECK(strstr(out, "\"attribution\":{\"side\":\"right\",\"joint\":\"knee\"}") != NULL,
               "attribution: %.200s", strstr(out, "\"attribution\"") ? strstr(out, "\"attribution\"") : "none");
    /* no pelvis markers: the first curve is the trunk's lean */
    GAIT_CHECK(strstr(out, "\"pelvis_curve\":\"trunk_lean\"") != NULL, "Kinect: not the trunk's lean");

    /* OpenSim: the report's kinetics against gait invdyn and OpenSim */
    snprintf(a, sizeof a, "report '%s/opensim/subject01_walk.trc' --forces "
             "'%s/opensim/subject01_walk_grf.mot' --out '%s/o.html' --json", data, data, dir);
    GAIT_CHECK(gait_test_run_gait(a, out, sizeof out) == 0, "report OpenSim");
    const char *kr_ankle[] = { "kinetics", "right", "ankle", NULL };
    const char *kmass[] = { "kinetics", NULL };
    double mass = at(out, kmass, "body_mass_kg");
    double rp = at(out, kr_ankle, "peak_max_nm_kg") * mass;
    static char inv[1 << 17];
    snprintf(a, sizeof a, "invdyn '%s/opensim/subject01_walk.trc' --forces "
             "'%s/opensim/subject01_walk_grf.mot' --json", data, data);
    GAIT_CHECK(gait_test_run_gait(a, inv, sizeof inv) == 0, "invdyn OpenSim");
    const char *ia[] = { "strides", "ankle_r", NULL };
    double ip = at(inv, ia, "peak_max");
    printf("OpenSim subject01: right ankle plantarflexor peak %.1f N m (gait invdyn %.1f, "
           "OpenSim ID 130.3), body mass %.1f kg\n", rp, ip, mass);
    GAIT_CHECK(fabs(rp - ip) < 1e-4 * (1 + fabs(ip)), "report %.4f vs invdyn %.4f", rp,
               ip);
    GAIT_CHECK(fabs(rp - 130.3) < 0.35 * 130.3, "ankle peak %.1f vs OpenSim 130.3", rp);
    const char *ssl[] = { "session", "stride_length_m", NULL };
    double L = at(out, ssl, "right");
    GAIT_CHECK(L > 1.2 && L < 1.6, "treadmill stride length %.3f m", L);

    /* --events force with --forces: the strides by the GRF file's plates,
     * as gait invdyn finds them (the file is in the trial before its
     * kinematics), the session's and the kinetics' alike */
    snprintf(a, sizeof a, "report '%s/opensim/subject01_walk.trc' --forces "
             "'%s/opensim/subject01_walk_grf.mot' --events force --out '%s/of.html' --json",
             data, data, dir);
    int frc = gait_test_run_gait(a, out, sizeof out);
    snprintf(a, sizeof a, "invdyn '%s/opensim/subject01_walk.trc' --forces "
             "'%s/opensim/subject01_walk_grf.mot' --events force --json", data, data);
    GAIT_CHECK(gait_test_run_gait(a, inv, sizeof inv) == 0, "invdyn --events force");
    size_t n_inv = 0;
    for (const char *p = inv; (p = strstr(p, "{\"side\":")) != NULL; p++)
        n_inv++;
    const char *sst[] = { "session", "strides", NULL }, *kst[] = { "kinetics", "strides", NULL };
    double sl = at(out, sst, "left"), sr = at(out, sst, "right");
    double kl2 = at(out, kst, "left"), kr2 = at(out, kst, "right");
    printf("OpenSim subject01 --events force: report %g + %g strides (kinetics %g + %g), gait "
           "invdyn %zu\n", sl, sr, kl2, kr2, n_inv);
    GAIT_CHECK(frc == 0 && n_inv >= 2 && sl + sr == (double)n_inv && kl2 + kr2 == (double)n_inv,
               "report --events force: exit %d, %g + %g strides, kinetics %g + %g, invdyn %zu", frc,
               sl, sr, kl2, kr2, n_inv);

    /* gait-raw.c3d: force plates, no body mass */
    snprintf(a, sizeof a, "report '%s/c3d/gait-raw.c3d' --out '%s/g.html' --json", data, dir);
    GAIT_CHECK(gait_test_run_gait(a, out, sizeof out) == 0, "report gait-raw");
    const char *kl_ankle[] = { "kinetics", "left", "ankle", NULL };
    double gp = at(out, kl_ankle, "peak_max_nm_kg");
    char sch[700];
    snprintf(sch, sizeof sch, "%s/normative/Schwartz2008.json", data);
    gait_normative_kinetics nk;
    gait_error err;
    GAIT_CHECK(gait_normative_load_schwartz_kinetics(sch, "Free", &nk, &err) == 0 &&
               (nk.present & (1u << 4)), "Schwartz kinetics: %s", err.msg);
    int pk = 0;
    for (int p = 1; p < GAIT_DEV_POINTS; p++)
        if (nk.mean[2][0][p] > nk.mean[2][0][pk])
            pk = p;
    double pm = nk.mean[2][0][pk], ps = nk.sd[2][0][pk];
    printf("gait-raw.c3d: left ankle plantarflexor peak %.2f N m/kg (Schwartz 2008: %.2f +- "
           "%.2f at %d %%)\n", gp, pm, ps, pk);
    GAIT_CHECK(strstr(out, "\"mass_assumed\":true") != NULL, "mass not marked as assumed");
    /* a lower-body marker set: hip against the pelvis, said so, and the
     * left hip's power known (its work finite) */
    GAIT_CHECK(strstr(out, "\"hip_reference\":\"pelvis\"") != NULL, "hip reference not the pelvis");
    /* and its pelvic tilt measured (kin_data checks the curve against
     * Plug-in Gait's, on gait-pig.c3d: within 0.2 deg RMS) */
    const char *ptm[] = { "session", "pelvic_tilt_mean_deg", NULL };
    double tl = at(out, ptm, "left"), tr = at(out, ptm, "right");
    printf("gait-raw.c3d: pelvic tilt over the cycle, mean left %.1f, right %.1f deg\n", tl, tr);
    GAIT_CHECK(strstr(out, "\"pelvis_curve\":\"pelvic_tilt\"") != NULL && tl > 0 && tl < 20 &&
                   tr > 0 && tr < 20, "gait-raw: pelvic tilt %g / %g", tl, tr);
    /* scored against Schwartz's pelvic band, apart from the overall score:
     * its mean tilt is about 12 deg, this walker's 4 */
    snprintf(a, sizeof a, "report --normative '%s' '%s/c3d/gait-raw.c3d' --out '%s/g2.html' "
             "--json", sch, data, dir);
    GAIT_CHECK(gait_test_run_gait(a, out, sizeof out) == 0, "report gait-raw --normative");
    const char *ptg[] = { "deviation", "pelvic_tilt", "gps_deg", NULL };
    double pg = at(out, ptg, "left");
    printf("gait-raw.c3d: pelvic tilt against Schwartz 2008: GPS left %.1f deg\n", pg);
    GAIT_CHECK(pg > 4 && pg < 12, "gait-raw: pelvic tilt GPS %g", pg);
    double hw = at(out, (const char *[]){ "kinetics", "left", "hip", NULL }, "work_pos_j_kg");
    printf("gait-raw.c3d: hip flexion against the pelvis; left hip positive work %.3f J/kg\n", hw);
    GAIT_CHECK(isfinite(hw) && hw > 0, "left hip work %g", hw);
    GAIT_CHECK(fabs(gp - pm) < 2 * ps, "left ankle peak %.2f N m/kg, published %.2f +- %.2f", gp,
               pm, ps);

    double knee_peak = at(out, (const char *[]){ "kinetics", "left", "knee", NULL },
                          "peak_max_nm_kg");
    snprintf(a, sizeof a, "report '%s/c3d/gait-raw.c3d' --baseline '%s/c3d/gait-pig.c3d' "
             "--out '%s/gb.html' --json", data, data, dir);
    GAIT_CHECK(gait_test_run_gait(a, out, sizeof out) == 0, "report gait-raw vs gait-pig");
    const char *j3 = strstr(out, "\"name\":\"J3 ankle_l\"");
    double j3b = j3 ? gait_test_json_number(j3, "baseline") : NAN;
    double j3s = j3 ? gait_test_json_number(j3, "session") : NAN;
    printf("gait-raw against gait-pig: left ankle J3 %.5f against %.5f s^2\n", j3s, j3b);
    GAIT_CHECK(fabs(j3s - j3b) < 0.1 * j3b, "J3 ankle_l %.5f vs %.5f", j3s, j3b);
    GAIT_CHECK(strstr(out, "\"name\":\"J3 ankle_r\"") == NULL ||
               strstr(strstr(out, "\"name\":\"J3 ankle_r\""), "\"session\":null") != NULL,
               "a right-leg figure from a stride without its forces");
    snprintf(a, sizeof a, "report '%s/c3d/gait-raw.c3d' --segment l,shank,1.2,0.30,0.010 "
             "--out '%s/gs.html' --json", data, dir);
    GAIT_CHECK(gait_test_run_gait(a, out, sizeof out) == 0, "report --segment");
    double knee_seg = at(out, (const char *[]){ "kinetics", "left", "knee", NULL },
                         "peak_max_nm_kg");
    double ankle_seg = at(out, kl_ankle, "peak_max_nm_kg");
    printf("--segment l,shank: left knee peak %.4f N m/kg (default %.4f), ankle %.4f (%.4f)\n",
           knee_seg, knee_peak, ankle_seg, gp);
    GAIT_CHECK(fabs(ankle_seg - gp) < 1e-6 && fabs(knee_seg - knee_peak) > 1e-3,
               "--segment: knee %.4f/%.4f ankle %.4f/%.4f", knee_seg, knee_peak, ankle_seg, gp);

    snprintf(a, sizeof a, "rm -rf '%s'", dir);
    if (system(a) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return gait_test_report();
}
