/* gait eval deviation (eval.h): the deviation protocols on an ev_set. Kinect
 * or C3D runs: GDI against a leave-one-subject-out normative model, AUC
 * between abnormal and normal runs, the side that deviates against the
 * truth; an FGDI table: test strides against the reference subjects' model,
 * AUC, the side per walker-visit against a side table. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "eval.h"
#include "gait/deviation.h"
#include "gait/error.h"
#include "gait/eval.h"
#include "gait/fgdi.h"
#include "gait/kinect.h"

/* Train a deviation model on the strides selected by take(i) != 0. */
static int train_dev(const ev_set *set, const unsigned char *take, unsigned joints, int whiten,
                     gait_devmodel **out, gait_error *err)
{
    double *cv = malloc((set->n ? set->n : 1) * DEV_PER * sizeof *cv);
    if (!cv)
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    size_t n = 0;
    for (size_t i = 0; i < set->n; i++)
        if (take[i])
            memcpy(cv + n++ * DEV_PER, set->s[i].dev, sizeof set->s[i].dev);
    gait_devmodel_config cfg;
    gait_devmodel_config_default(&cfg);
    cfg.joints = joints;
    cfg.whiten = whiten;
    int rc = gait_devmodel_train(&cfg, cv, n, out, err);
    free(cv);
    return rc;
}

/* Mean over the strides of subject s in the runs of runs[] (or run r when
 * runs is NULL) of the right-minus-left difference of leg feature f (NaN
 * when none). */
static double leg_asym(const ev_set *set, int s, const unsigned char *runs, int r, int f)
{
    double acc = 0.0;
    size_t c = 0;
    for (size_t i = 0; i < set->n; i++) {
        const ev_stride *q = &set->s[i];
        if (q->subject != s || (runs ? !runs[q->run] : q->run != r))
            continue;
        double d = q->leg[1][f] - q->leg[0][f];
        if (isfinite(d)) {
            acc += d;
            c++;
        }
    }
    return c ? acc / (double)c : NAN;
}

int ev_dev_kinect(const ev_set *set, const unsigned char *nruns, const unsigned char *aruns,
                  int own_baseline, unsigned joints, int whiten, int json, gait_error *err)
{
    int rc = GAIT_OK;
    unsigned char *take = malloc(set->n);
    gait_dev_score *sc = malloc(set->n * sizeof *sc), *sc_opp = malloc(set->n * sizeof *sc_opp);
    int *ok = calloc(set->n, sizeof *ok), *ok_opp = calloc(set->n, sizeof *ok_opp);
    double *pos = malloc(set->n * sizeof *pos), *neg = malloc(set->n * sizeof *neg);
    double *spos = malloc(set->n * sizeof *spos), *sneg = malloc(set->n * sizeof *sneg);
    if (!take || !sc || !ok || !sc_opp || !ok_opp || !pos || !neg || !spos || !sneg) {
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        goto out;
    }
    int maxs = 0;
    size_t n_unscored = 0;
    for (size_t i = 0; i < set->n; i++)
        maxs = set->s[i].subject > maxs ? set->s[i].subject : maxs;
    /* leave-one-subject-out: the model that scores subject s never saw it */
    for (int s = 0; s <= maxs; s++) {
        int any = 0;
        for (size_t i = 0; i < set->n; i++) {
            take[i] = set->s[i].subject != s && nruns[set->s[i].run];
            any |= set->s[i].subject == s;
        }
        if (!any)
            continue;
        gait_devmodel *dm = NULL;
        if ((rc = train_dev(set, take, joints, whiten, &dm, err))) {
            if (rc != GAIT_ENODATA)
                goto out;
            /* too few normative strides without this walker (a small C3D
             * folder): its runs are not scored, and the JSON says so */
            fprintf(stderr, "gait eval: subject %d not scored: %s\n", s, err->msg);
            n_unscored++;
            rc = GAIT_OK;
            continue;
        }
        for (size_t i = 0; i < set->n; i++)
            if (set->s[i].subject == s && (nruns[set->s[i].run] || aruns[set->s[i].run])) {
                ok[i] = gait_dev_score_stride(dm, set->s[i].dev, &sc[i], NULL) == GAIT_OK;
                ok_opp[i] = set->s[i].has_opp &&
                            gait_dev_score_stride(dm, set->s[i].dev_opp, &sc_opp[i], NULL) == GAIT_OK;
            }
        gait_devmodel_free(dm);
    }
    /* per run: mean deviation (100 - GDI) and the side attribution */
    size_t npos = 0, nneg = 0, nsp = 0, nsn = 0, side_ok = 0, side_n = 0, side_ok_pop = 0;
    gait_dev_score buf[256];
    int sides[256];
    size_t side_ok_curve = 0, side_ok_curve_z = 0, side_ok_ownleg = 0, side_ok_vote = 0;
    /* per subject and side, the mean normal-run curve (for the
     * within-walker SD of each curve point, pooled over the other walkers) */
    double *smean = calloc((size_t)(maxs + 1) * 2 * DEV_PER, sizeof *smean);
    size_t *scnt = calloc((size_t)(maxs + 1) * 2, sizeof *scnt);
    if (!smean || !scnt) {
        free(smean); free(scnt);
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        goto out;
    }
    for (size_t i = 0; i < set->n; i++)
        if (ok[i] && nruns[set->s[i].run] && set->s[i].subject >= 0) {
            size_t o = (size_t)set->s[i].subject * 2 + (size_t)set->s[i].side;
            for (size_t j = 0; j < DEV_PER; j++)
                smean[o * DEV_PER + j] += set->s[i].dev[j];
            scnt[o]++;
        }
    for (size_t o = 0; o < (size_t)(maxs + 1) * 2; o++)
        for (size_t j = 0; j < DEV_PER; j++)
            smean[o * DEV_PER + j] = scnt[o] ? smean[o * DEV_PER + j] / (double)scnt[o] : NAN;
    for (int s = 0; s <= maxs; s++) {
        /* within-walker variance of each curve point over the normal runs
         * of the other walkers (leave-one-subject-out) */
        static double wvar[DEV_PER];
        {
            static size_t wc[DEV_PER];
            memset(wvar, 0, sizeof wvar);
            memset(wc, 0, sizeof wc);
            for (size_t i = 0; i < set->n; i++)
                if (ok[i] && nruns[set->s[i].run] && set->s[i].subject >= 0 && set->s[i].subject != s) {
                    size_t o = (size_t)set->s[i].subject * 2 + (size_t)set->s[i].side;
                    if (scnt[o] < 2)
                        continue;
                    for (size_t j = 0; j < DEV_PER; j++) {
                        double d = set->s[i].dev[j] - smean[o * DEV_PER + j];
                        if (isfinite(d)) {
                            wvar[j] += d * d;
                            wc[j]++;
                        }
                    }
                }
            for (size_t j = 0; j < DEV_PER; j++)
                wvar[j] = wc[j] > 1 ? wvar[j] / (double)(wc[j] - 1) : NAN;
        }
        /* own curves: per side, the mean of each selected joint's curve
         * over the subject's normal-run strides of that side */
        static double ncur[2][DEV_PER];
        size_t ncn[2] = { 0, 0 };
        memset(ncur, 0, sizeof ncur);
        for (size_t i = 0; i < set->n; i++)
            if (set->s[i].subject == s && nruns[set->s[i].run] && ok[i]) {
                int sd = set->s[i].side;
                for (size_t j = 0; j < DEV_PER; j++)
                    ncur[sd][j] += set->s[i].dev[j];
                ncn[sd]++;
            }
        for (int sd = 0; sd < 2; sd++)
            for (size_t j = 0; j < DEV_PER; j++)
                ncur[sd][j] = ncn[sd] ? ncur[sd][j] / (double)ncn[sd] : NAN;
        /* own baseline: per-side mean z over the subject's normal runs */
        /* [0]: the strides' own legs only; [1]: both legs of every stride
         * (the opposite leg's cycle within the stride too, the default) */
        double base[2][2] = { { 0, 0 }, { 0, 0 } };
        size_t bn[2][2] = { { 0, 0 }, { 0, 0 } };
        for (size_t i = 0; i < set->n; i++)
            if (ok[i] && set->s[i].subject == s && nruns[set->s[i].run]) {
                gait_dev_attribution a1;
                int sd = set->s[i].side;
                if (!gait_dev_attribute(&sc[i], &sd, 1, &a1, NULL) && isfinite(a1.side_score[sd]))
                    for (int v = 0; v < 2; v++) {
                        base[v][sd] += a1.side_score[sd];
                        bn[v][sd]++;
                    }
                sd = 1 - sd;
                if (ok_opp[i] && !gait_dev_attribute(&sc_opp[i], &sd, 1, &a1, NULL) &&
                    isfinite(a1.side_score[sd])) {
                    base[1][sd] += a1.side_score[sd];
                    bn[1][sd]++;
                }
            }
        for (int r = 0; r <= MAX_RUN; r++) {
            if (!nruns[r] && !aruns[r])
                continue;
            size_t n = 0;
            double dsum = 0.0;
            int cond = -1;
            for (size_t i = 0; i < set->n && n < 256; i++)
                if (ok[i] && set->s[i].subject == s && set->s[i].run == r) {
                    buf[n] = sc[i];
                    sides[n] = set->s[i].side;
                    dsum += 100.0 - sc[i].gdi;
                    cond = set->s[i].condition;
                    if (aruns[r])
                        spos[nsp++] = 100.0 - sc[i].gdi;
                    else
                        sneg[nsn++] = 100.0 - sc[i].gdi;
                    n++;
                }
            if (!n)
                continue;
            if (aruns[r])
                pos[npos++] = dsum / (double)n;
            else
                neg[nneg++] = dsum / (double)n;
            size_t n_own = n;
            for (size_t i = 0; i < set->n && n < 256; i++)
                if (ok_opp[i] && set->s[i].subject == s && set->s[i].run == r) {
                    buf[n] = sc_opp[i];
                    sides[n] = 1 - set->s[i].side;
                    n++;
                }
            if (!aruns[r] || (cond != GAIT_KINECT_ABNORMAL_LEFT && cond != GAIT_KINECT_ABNORMAL_RIGHT))
                continue;
            gait_dev_attribution at, at_own;
            if (gait_dev_attribute(buf, sides, n, &at, NULL) ||
                gait_dev_attribute(buf, sides, n_own, &at_own, NULL))
                continue;
            int truth = cond == GAIT_KINECT_ABNORMAL_RIGHT ? 1 : 0;
            {
                /* the strides' own legs only (the attribution before both legs) */
                double l0 = at_own.side_score[0], r0 = at_own.side_score[1];
                if (own_baseline) {
                    l0 -= bn[0][0] ? base[0][0] / (double)bn[0][0] : 0.0;
                    r0 -= bn[0][1] ? base[0][1] / (double)bn[0][1] : 0.0;
                }
                int side0 = (isnan(l0) || isnan(r0)) ? at_own.side : (r0 > l0 ? 1 : 0);
                side_ok_ownleg += side0 == truth;
            }
            double l = at.side_score[0], rr = at.side_score[1];
            /* population: the side with the larger mean joint z */
            int side_pop = (isnan(l) || isnan(rr)) ? at.side : (rr > l ? 1 : 0);
            if (own_baseline) {
                l -= bn[1][0] ? base[1][0] / (double)bn[1][0] : 0.0;
                rr -= bn[1][1] ? base[1][1] / (double)bn[1][1] : 0.0;
            }
            int side = (isnan(l) || isnan(rr)) ? at.side : (rr > l ? 1 : 0);
            side_n++;
            side_ok += side == truth;
            {
                /* the vote: the joint z above, a stiffer knee (its flexion
                 * range fell against the other knee's, relative to the
                 * walker's own normal runs) and a shorter stance (the leg
                 * offloaded); each a sign, the majority decides, a tie the
                 * joint z */
                double dk = leg_asym(set, s, NULL, r, GAIT_LEGF_KNEE_ROM) -
                            leg_asym(set, s, nruns, -1, GAIT_LEGF_KNEE_ROM);
                double dst = leg_asym(set, s, NULL, r, GAIT_LEGF_STANCE) -
                             leg_asym(set, s, nruns, -1, GAIT_LEGF_STANCE);
                int vz = side ? 1 : -1;
                int vk = isfinite(dk) ? (dk < 0.0) - (dk > 0.0) : 0;
                int vs = isfinite(dst) ? (dst < 0.0) - (dst > 0.0) : 0;
                int sum = vz + vk + vs;
                int side_v = sum > 0 ? 1 : sum < 0 ? 0 : side;
                side_ok_vote += side_v == truth;
                if (set->verbose)
                    fprintf(stderr, "run sub%d run%d: vote %s (z %s, knee range R-L %+.1f deg, "
                            "stance R-L %+.3f against the normal runs)\n", s, r,
                            side_v ? "right" : "left", side ? "right" : "left", dk, dst);
            }
            if (set->verbose)
                fprintf(stderr, "run sub%d run%d: truth %s, own baseline %s (L %.2f R %.2f), "
                        "population %s\n", s, r, truth ? "right" : "left", side ? "right" : "left",
                        l, rr, side_pop ? "right" : "left");
            side_ok_pop += side_pop == truth;
            /* which leg's curves moved more from the walker's own normal
             * runs: per side, the RMS over the selected joints and the cycle
             * of the run's mean curve minus the normal runs' mean curve */
            {
                static double acur[2][DEV_PER];
                size_t acn[2] = { 0, 0 };
                memset(acur, 0, sizeof acur);
                for (size_t i = 0; i < set->n; i++)
                    if (ok[i] && set->s[i].subject == s && set->s[i].run == r) {
                        int sd = set->s[i].side;
                        for (size_t j = 0; j < DEV_PER; j++)
                            acur[sd][j] += set->s[i].dev[j];
                        acn[sd]++;
                    }
                double rms[2] = { NAN, NAN }, rz[2] = { NAN, NAN };
                for (int sd = 0; sd < 2; sd++) {
                    if (!acn[sd] || !ncn[sd])
                        continue;
                    double ss = 0.0, sz = 0.0;
                    size_t c = 0, cz = 0;
                    for (int jt = 0; jt < GAIT_DEV_N_JOINTS; jt++) {
                        if (!(joints & (1u << jt)))
                            continue;
                        for (int t = 0; t < GAIT_DEV_POINTS; t++) {
                            size_t j = (size_t)jt * GAIT_DEV_POINTS + (size_t)t;
                            double d = acur[sd][j] / (double)acn[sd] - ncur[sd][j];
                            if (isfinite(d)) {
                                ss += d * d;
                                c++;
                                if (wvar[j] > 0.0) {
                                    sz += d * d / wvar[j];
                                    cz++;
                                }
                            }
                        }
                    }
                    rms[sd] = c ? sqrt(ss / (double)c) : NAN;
                    rz[sd] = cz ? sqrt(sz / (double)cz) : NAN;
                }
                int side_z = (isnan(rz[0]) || isnan(rz[1])) ? side : (rz[1] > rz[0] ? 1 : 0);
                side_ok_curve_z += side_z == truth;
                int side_c = (isnan(rms[0]) || isnan(rms[1])) ? side : (rms[1] > rms[0] ? 1 : 0);
                side_ok_curve += side_c == truth;
            }
        }
    }
    double auc = NAN, sauc = NAN;
    gait_eval_auc(pos, npos, neg, nneg, &auc, NULL);
    gait_eval_auc(spos, nsp, sneg, nsn, &sauc, NULL);
    int first = 1;
    if (json)
        printf("{\"protocol\": \"deviation\", \"dataset\": \"%s\", \"baseline\": \"%s\", ",
               set->c3d ? "c3d" : "kinect", own_baseline ? "own" : "population");
    ev_json_or_text(json, &first, "n_normal_runs", (double)nneg);
    ev_json_or_text(json, &first, "n_abnormal_runs", (double)npos);
    ev_json_or_text(json, &first, "auc", auc);
    ev_json_or_text(json, &first, "auc_per_stride", sauc);
    ev_json_or_text(json, &first, "side_accuracy", side_n ? (double)side_ok / (double)side_n : NAN);
    ev_json_or_text(json, &first, "side_accuracy_population", side_n ? (double)side_ok_pop / (double)side_n : NAN);
    ev_json_or_text(json, &first, "side_accuracy_vote", side_n ? (double)side_ok_vote / (double)side_n : NAN);
    ev_json_or_text(json, &first, "side_accuracy_own_legs_only", side_n ? (double)side_ok_ownleg / (double)side_n : NAN);
    ev_json_or_text(json, &first, "side_accuracy_curves", side_n ? (double)side_ok_curve / (double)side_n : NAN);
    ev_json_or_text(json, &first, "side_accuracy_curves_z", side_n ? (double)side_ok_curve_z / (double)side_n : NAN);
    ev_json_or_text(json, &first, "n_side_runs", (double)side_n);
    ev_json_or_text(json, &first, "n_subjects_unscored", (double)n_unscored);
    ev_json_or_text(json, &first, "n_duplicate_runs_left_out",
                    set->keep_duplicates ? 0.0 : (double)set->n_dup_runs);
    if (json) {
        if (!npos || !nneg)
            printf(", \"note\": \"no AUC: %zu normal and %zu abnormal runs scored\"", nneg, npos);
        if (set->c3d)
            ev_c3d_json_subjects(set);
        printf("}\n");
    }
    free(smean);
    free(scnt);
out:
    free(take); free(sc); free(ok); free(sc_opp); free(ok_opp); free(pos); free(neg); free(spos); free(sneg);
    return rc;
}

/* The walker and visit of an FGDI stride, as a side table names it: its
 * SessionID, else its SubjectStudyID. */
static void fgdi_unit(const ev_stride *r, char *key, size_t cap)
{
    if (r->unit[0])
        snprintf(key, cap, "%s", r->unit);
    else
        snprintf(key, cap, "%d", r->subject);
}

typedef struct side_figures {
    size_t units;       /* test walker-visits with a known side and scored strides */
    size_t right;       /* the attribution's side (gait_dev_attribute) is the table's */
    size_t right_gdi;   /* the side of the lower mean GDI is */
    size_t undecided;   /* the attribution had no side (strides of one side only) */
    size_t unknown;     /* test walker-visits the table gives no side for */
    /* the joint of the highest mean z on the table's side (which joint
     * deviates there), per joint of gait/normative.h */
    size_t worst[GAIT_DEV_N_JOINTS];
} side_figures;

/* Side attribution per test walker-visit against the side table: the
 * strides scored by the reference model (sc, ok), grouped by fgdi_unit. */
static int fgdi_sides(const ev_set *set, const unsigned char *test, const gait_dev_score *sc,
                      const unsigned char *ok, const gait_fgdi_sides *sides, int verbose,
                      side_figures *f, gait_error *err)
{
    memset(f, 0, sizeof *f);
    unsigned char *done = calloc(set->n ? set->n : 1, 1);
    gait_dev_score *buf = malloc((set->n ? set->n : 1) * sizeof *buf);
    int *sd = malloc((set->n ? set->n : 1) * sizeof *sd);
    if (!done || !buf || !sd) {
        free(done); free(buf); free(sd);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    for (size_t i = 0; i < set->n; i++) {
        if (done[i] || !ok[i] || set->s[i].subject >= MAX_ID || !test[set->s[i].subject])
            continue;
        char key[64], other[64];
        fgdi_unit(&set->s[i], key, sizeof key);
        size_t n = 0;
        for (size_t j = i; j < set->n; j++) {
            if (done[j] || !ok[j])
                continue;
            fgdi_unit(&set->s[j], other, sizeof other);
            if (strcmp(key, other))
                continue;
            done[j] = 1;
            buf[n] = sc[j];
            sd[n++] = set->s[j].side;
        }
        int truth = gait_fgdi_sides_lookup(sides, key);
        if (truth < 0 && set->s[i].unit[0]) {
            snprintf(other, sizeof other, "%d", set->s[i].subject);
            truth = gait_fgdi_sides_lookup(sides, other);
        }
        gait_dev_attribution at;
        int have = !gait_dev_attribute(buf, sd, n, &at, NULL);
        int by_gdi = have && isfinite(at.gdi[0]) && isfinite(at.gdi[1]) && at.gdi[0] != at.gdi[1]
                         ? (at.gdi[0] < at.gdi[1] ? 0 : 1)
                         : -1;
        int side = have ? at.side : -1;
        if (verbose)
            fprintf(stderr, "side %s: %zu strides, table %s, attribution %s (z %.2f / %.2f), "
                    "GDI %.1f / %.1f\n", key, n, truth < 0 ? "-" : truth ? "right" : "left",
                    side < 0 ? "-" : side ? "right" : "left", have ? at.side_score[0] : NAN,
                    have ? at.side_score[1] : NAN, have ? at.gdi[0] : NAN, have ? at.gdi[1] : NAN);
        if (truth < 0) {
            f->unknown++;
            continue;
        }
        f->units++;
        f->right += side == truth;
        f->right_gdi += by_gdi == truth;
        f->undecided += side < 0;
        int wj = -1;
        for (int j = 0; have && j < GAIT_DEV_N_JOINTS; j++)
            if (isfinite(at.z[truth][j]) && (wj < 0 || at.z[truth][j] > at.z[truth][wj]))
                wj = j;
        if (wj >= 0)
            f->worst[wj]++;
    }
    free(done); free(buf); free(sd);
    return GAIT_OK;
}

int ev_dev_fgdi(const ev_set *set, const unsigned char *ref, const unsigned char *test,
                unsigned joints, int whiten, const gait_fgdi_sides *sides, int json,
                int verbose, gait_error *err)
{
    int rc = GAIT_OK;
    unsigned char *take = malloc(set->n), *ok = calloc(set->n ? set->n : 1, 1);
    double *pos = malloc(set->n * sizeof *pos), *neg = malloc(set->n * sizeof *neg);
    gait_dev_score *tsc = malloc((set->n ? set->n : 1) * sizeof *tsc);
    if (!take || !pos || !neg || !ok || !tsc) {
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        goto out;
    }
    size_t np = 0, nn = 0;
    gait_dev_score sc;
    /* test strides: the model of all reference subjects */
    for (size_t i = 0; i < set->n; i++)
        take[i] = set->s[i].subject < MAX_ID && ref[set->s[i].subject];
    gait_devmodel *dm = NULL;
    if ((rc = train_dev(set, take, joints, whiten, &dm, err)))
        goto out;
    double gdi_test = 0.0;
    for (size_t i = 0; i < set->n; i++)
        if (set->s[i].subject < MAX_ID && test[set->s[i].subject] &&
            !gait_dev_score_stride(dm, set->s[i].dev, &tsc[i], NULL)) {
            ok[i] = 1;
            pos[np++] = 100.0 - tsc[i].gdi;
            gdi_test += tsc[i].gdi;
        }
    gait_devmodel_free(dm);
    side_figures sf;
    if (sides && (rc = fgdi_sides(set, test, tsc, ok, sides, verbose, &sf, err)))
        goto out;
    /* reference strides: leave-one-subject-out */
    double gdi_ref = 0.0;
    for (size_t i = 0; i < set->n; i++) {
        int s = set->s[i].subject;
        if (s >= MAX_ID || !ref[s])
            continue;
        /* one model per subject: train when meeting its first stride */
        size_t first = 0;
        while (set->s[first].subject != s)
            first++;
        if (first != i)
            continue;
        for (size_t j = 0; j < set->n; j++)
            take[j] = set->s[j].subject < MAX_ID && ref[set->s[j].subject] && set->s[j].subject != s;
        if ((rc = train_dev(set, take, joints, whiten, &dm, err)))
            goto out;
        for (size_t j = 0; j < set->n; j++)
            if (set->s[j].subject == s && !gait_dev_score_stride(dm, set->s[j].dev, &sc, NULL)) {
                neg[nn++] = 100.0 - sc.gdi;
                gdi_ref += sc.gdi;
            }
        gait_devmodel_free(dm);
    }
    double auc = NAN;
    gait_eval_auc(pos, np, neg, nn, &auc, NULL);
    int first = 1;
    if (json)
        printf("{\"protocol\": \"deviation\", \"dataset\": \"fgdi\", ");
    ev_json_or_text(json, &first, "n_reference_strides", (double)nn);
    ev_json_or_text(json, &first, "n_test_strides", (double)np);
    ev_json_or_text(json, &first, "auc", auc);
    ev_json_or_text(json, &first, "mean_gdi_reference_cv", nn ? gdi_ref / (double)nn : NAN);
    ev_json_or_text(json, &first, "mean_gdi_test", np ? gdi_test / (double)np : NAN);
    ev_json_or_text(json, &first, "n_rejected_strides", (double)set->rejected);
    if (sides) {
        double u = (double)sf.units;
        ev_json_or_text(json, &first, "side_accuracy", sf.units ? (double)sf.right / u : NAN);
        ev_json_or_text(json, &first, "side_accuracy_gdi", sf.units ? (double)sf.right_gdi / u : NAN);
        ev_json_or_text(json, &first, "n_side_units", u);
        ev_json_or_text(json, &first, "n_side_undecided", (double)sf.undecided);
        ev_json_or_text(json, &first, "n_side_unknown", (double)sf.unknown);
        /* which joint deviates most on the table's side, over the scored visits */
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
            char nm[48];
            snprintf(nm, sizeof nm, "n_worst_joint_%s", gait_dev_joint_name(j));
            ev_json_or_text(json, &first, nm, (double)sf.worst[j]);
        }
    }
    if (json)
        printf("}\n");
out:
    free(take); free(pos); free(neg); free(ok); free(tsc);
    return rc;
}
