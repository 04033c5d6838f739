/* gait eval identify (eval.h): the identification protocol of ISO/IEC
 * 19795-1 on an ev_set. Models and galleries trained on the gallery runs,
 * a probe run's strides fused (by mean distance, or --stride-fusion,
 * --side-match, --fusion), closed-set rank and CMC, verification EER and
 * FNMR at FMR, open-set DIR at FPIR with leave-one-subject-out unknowns;
 * the DET and CMC plots. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "eval.h"
#include "gait/error.h"
#include "gait/eval.h"
#include "gait/ident.h"
#include "gait/match.h"
#include "gait/plot.h"
#include "gait/signature.h"
#include "ddsclient.h" /* gc_json_str */

typedef struct probe_unit {
    int subject, run;
    size_t first, n; /* indices into an index array */
} probe_unit;

/* Train a model on the gallery strides (subject != skip) and fill a gallery. */
static int build_gallery(const gait_idmodel_config *cfg, const ev_set *set, const size_t *gi,
                         size_t ng, int skip, gait_idmodel **mo, gait_gallery **go, gait_error *err)
{
    double *raw = malloc((ng ? ng : 1) * GAIT_SIG_DIM * sizeof *raw);
    int64_t *subj = malloc((ng ? ng : 1) * sizeof *subj);
    if (!raw || !subj) {
        free(raw);
        free(subj);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    size_t n = 0;
    for (size_t i = 0; i < ng; i++) {
        const ev_stride *s = &set->s[gi[i]];
        if (s->subject == skip)
            continue;
        memcpy(raw + n * GAIT_SIG_DIM, s->raw, sizeof s->raw);
        subj[n++] = s->subject;
    }
    gait_idmodel *m = NULL;
    int rc = gait_idmodel_train(cfg, raw, subj, n, &m, err);
    gait_gallery *g = NULL;
    if (!rc)
        rc = gait_gallery_create(gait_idmodel_stride(m), &g, err);
    float *t = rc ? NULL : gait_match_alloc(gait_idmodel_stride(m));
    if (!rc && !t)
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    for (size_t i = 0; !rc && i < n; i++) {
        rc = gait_idmodel_project(m, raw + i * GAIT_SIG_DIM, t, NULL, err);
        if (!rc)
            rc = gait_gallery_add(g, subj[i], t, err);
    }
    gait_match_free(t);
    free(raw);
    free(subj);
    if (rc) {
        gait_idmodel_free(m);
        gait_gallery_free(g);
        return rc;
    }
    *mo = m;
    *go = g;
    return GAIT_OK;
}

/* Fused per-subject distances of one probe unit (mean over its strides). */
static int probe_distances(const gait_idmodel *m, const gait_gallery *g, const ev_set *set,
                           const size_t *pi, const probe_unit *u, gait_ident_ws *ws,
                           gait_fusion *fu, gait_candidate *cand, size_t *n_cand,
                           gait_decision *dec, gait_candidate *stride_top, gait_error *err)
{
    float *t = gait_match_alloc(gait_idmodel_stride(m));
    if (!t)
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    gait_fusion_reset(fu);
    int rc = GAIT_OK;
    gait_candidate c1;
    size_t got;
    gait_decision d1;
    for (size_t k = 0; k < u->n && !rc; k++) {
        rc = gait_idmodel_project(m, set->s[pi[u->first + k]].raw, t, NULL, err);
        if (!rc)
            rc = gait_identify(m, g, t, 1, ws, &c1, &got, &d1, err);
        if (!rc)
            rc = gait_fusion_update(fu, g, ws, err);
        if (!rc && stride_top)
            stride_top[k] = c1;
    }
    if (!rc)
        rc = gait_fusion_solve(fu, m, g, gait_gallery_n_subjects(g), cand, n_cand, dec, err);
    gait_match_free(t);
    return rc;
}


static int cmp_cand(const void *a, const void *b)
{
    double x = ((const gait_candidate *)a)->distance, y = ((const gait_candidate *)b)->distance;
    return (x > y) - (x < y);
}

/* Other fusions of a probe's strides (--stride-fusion; experimental):
 * per stride, the per-subject best distances d_ks; then per subject
 *   median: the median over strides of d_ks;
 *   znorm:  the mean over strides of (d_ks - mu_s) / sd_s, mu_s and sd_s the
 *           mean and SD of subject s's best distances from the other
 *           subjects' gallery strides (an impostor cohort of the gallery
 *           only; Auckenthaler et al. 2000 z-norm);
 *   rank:   the mean over strides of the rank of s among the subjects
 *           (Borda count), ties broken by the mean distance. */
static int znorm_stats(const gait_idmodel *m, const gait_gallery *g, double *mu, double *sd,
                       gait_error *err)
{
    size_t n = gait_gallery_n(g), S = gait_gallery_n_subjects(g), st = gait_gallery_stride(g);
    size_t dim = gait_idmodel_dim(m);
    const float *d = gait_gallery_data(g);
    double *best = malloc((S ? S : 1) * sizeof *best);
    size_t *cnt = calloc(S ? S : 1, sizeof *cnt);
    if (!best || !cnt) {
        free(best); free(cnt);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    for (size_t s = 0; s < S; s++)
        mu[s] = sd[s] = 0.0;
    for (size_t i = 0; i < n; i++) {
        int64_t a = gait_gallery_subject_of(g, i);
        for (size_t s = 0; s < S; s++)
            best[s] = INFINITY;
        for (size_t j = 0; j < n; j++) {
            int64_t b = gait_gallery_subject_of(g, j);
            if (b == a)
                continue;
            double q = 0.0;
            for (size_t k = 0; k < dim; k++) {
                double e = (double)d[i * st + k] - (double)d[j * st + k];
                q += e * e;
            }
            size_t slot = 0;
            while (slot < S && gait_gallery_subject_id(g, slot) != b)
                slot++;
            if (slot < S && q < best[slot])
                best[slot] = q;
        }
        for (size_t s = 0; s < S; s++)
            if (isfinite(best[s])) {
                double v = sqrt(best[s]);
                mu[s] += v;
                sd[s] += v * v;
                cnt[s]++;
            }
    }
    for (size_t s = 0; s < S; s++) {
        double c = (double)(cnt[s] ? cnt[s] : 1);
        mu[s] /= c;
        sd[s] = sqrt(fmax(sd[s] / c - mu[s] * mu[s], 1e-12));
    }
    free(best); free(cnt);
    return GAIT_OK;
}

static int probe_distances_alt(const gait_idmodel *m, const gait_gallery *g, const ev_set *set,
                               const size_t *pi, const probe_unit *u, gait_ident_ws *ws, int mode,
                               gait_candidate *cand, size_t *n_cand, gait_decision *dec,
                               gait_candidate *stride_top, gait_error *err)
{
    size_t S = gait_gallery_n_subjects(g);
    float *t = gait_match_alloc(gait_idmodel_stride(m));
    double *D = malloc((u->n ? u->n : 1) * S * sizeof *D), *mu = malloc(S * sizeof *mu),
           *sd = malloc(S * sizeof *sd), *col = malloc((u->n ? u->n : 1) * sizeof *col);
    int rc = (!t || !D || !mu || !sd || !col) ? gait_error_set(err, GAIT_ENOMEM, "eval: out of memory") : GAIT_OK;
    if (!rc && mode == FUSE_ZNORM)
        rc = znorm_stats(m, g, mu, sd, err);
    for (size_t k = 0; k < u->n && !rc; k++) {
        gait_candidate c1;
        size_t got;
        gait_decision d1;
        rc = gait_idmodel_project(m, set->s[pi[u->first + k]].raw, t, NULL, err);
        if (!rc)
            rc = gait_identify(m, g, t, 1, ws, &c1, &got, &d1, err);
        if (!rc) {
            memcpy(D + k * S, gait_ident_ws_subject_dist(ws), S * sizeof *D);
            if (stride_top)
                stride_top[k] = c1;
        }
    }
    if (!rc && mode == FUSE_CENTROID) {
        /* the probe's templates averaged, matched once */
        size_t st = gait_idmodel_stride(m);
        float *c = gait_match_alloc(st);
        if (!c)
            rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        for (size_t j = 0; !rc && j < st; j++)
            c[j] = 0.0f;
        for (size_t k = 0; k < u->n && !rc; k++) {
            rc = gait_idmodel_project(m, set->s[pi[u->first + k]].raw, t, NULL, err);
            for (size_t j = 0; !rc && j < st; j++)
                c[j] += t[j] / (float)u->n;
        }
        gait_candidate c1;
        size_t got;
        gait_decision d1;
        if (!rc)
            rc = gait_identify(m, g, c, 1, ws, &c1, &got, &d1, err);
        for (size_t k = 0; !rc && k < u->n; k++)
            memcpy(D + k * S, gait_ident_ws_subject_dist(ws), S * sizeof *D);
        gait_match_free(c);
    }
    if (!rc) {
        for (size_t s = 0; s < S; s++) {
            double v = 0.0, mean = 0.0;
            for (size_t k = 0; k < u->n; k++)
                mean += D[k * S + s] / (double)u->n;
            if (mode == FUSE_MEDIAN) {
                for (size_t k = 0; k < u->n; k++)
                    col[k] = D[k * S + s];
                qsort(col, u->n, sizeof *col, ev_cmp_double);
                v = u->n % 2 ? col[u->n / 2] : 0.5 * (col[u->n / 2 - 1] + col[u->n / 2]);
            } else if (mode == FUSE_ZNORM) {
                v = (mean - mu[s]) / sd[s];
            } else if (mode == FUSE_RANK) {
                for (size_t k = 0; k < u->n; k++) {
                    size_t r = 0;
                    for (size_t o = 0; o < S; o++)
                        r += D[k * S + o] < D[k * S + s];
                    v += (double)r / (double)u->n;
                }
                v += 1e-6 * mean;
            } else {
                v = mean;
            }
            cand[s].subject = gait_gallery_subject_id(g, s);
            cand[s].distance = v;
            cand[s].score = gait_idmodel_score(m, mean);
            cand[s].llr = 0.0;
        }
        qsort(cand, S, sizeof *cand, cmp_cand);
        *n_cand = S;
        dec->subject = cand[0].subject;
        dec->distance = cand[0].distance;
        dec->score = cand[0].score;
        dec->threshold = gait_idmodel_threshold(m);
        /* the model's threshold is a distance: it means nothing to z-norm
         * and rank scores */
        dec->accepted = mode == FUSE_MEDIAN && cand[0].distance <= dec->threshold;
    }
    gait_match_free(t);
    free(D); free(mu); free(sd); free(col);
    return rc;
}

/* Side-separated matching (--side-match min; off by default): an abnormality
 * of one leg perturbs that leg's curves in every stride, as the
 * ipsilateral curves of its own strides and the contralateral ones of the
 * other side's. Here the model learns the gallery strides with their
 * contralateral curves left out (NaN: unused columns), so that a template
 * of a left stride describes the left leg (and the trunk, the lengths and
 * the spatiotemporal parameters) only; each side has a gallery of its own
 * strides. A probe's distance to a subject is, per side, the mean over the
 * probe's strides of that side of the best distance to the subject's
 * templates of the same side, and then the smaller of the two sides: the
 * unaffected leg decides. The rule is fixed a priori (no parameter, nothing
 * fitted on probes). */
static void mask_contralateral(double *raw)
{
    for (size_t j = GAIT_SIG_OFF_ANGLES + GAIT_SIG_N_CURVES * GAIT_SIG_POINTS;
         j < GAIT_SIG_OFF_ANGLES + GAIT_SIG_N_ANGLES; j++)
        raw[j] = NAN;
}

static int build_side_galleries(const gait_idmodel_config *cfg, const ev_set *set,
                                const size_t *gi, size_t ng, int skip, gait_idmodel **mo,
                                gait_gallery *go[2], gait_error *err)
{
    double *raw = malloc((ng ? ng : 1) * GAIT_SIG_DIM * sizeof *raw);
    int64_t *subj = malloc((ng ? ng : 1) * sizeof *subj);
    int *side = malloc((ng ? ng : 1) * sizeof *side);
    if (!raw || !subj || !side) {
        free(raw); free(subj); free(side);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    size_t n = 0;
    for (size_t i = 0; i < ng; i++) {
        const ev_stride *s = &set->s[gi[i]];
        if (s->subject == skip)
            continue;
        memcpy(raw + n * GAIT_SIG_DIM, s->raw, sizeof s->raw);
        mask_contralateral(raw + n * GAIT_SIG_DIM);
        side[n] = s->side;
        subj[n++] = s->subject;
    }
    gait_idmodel *m = NULL;
    gait_gallery *g[2] = { NULL, NULL };
    int rc = gait_idmodel_train(cfg, raw, subj, n, &m, err);
    for (int k = 0; k < 2 && !rc; k++)
        rc = gait_gallery_create(gait_idmodel_stride(m), &g[k], err);
    float *t = rc ? NULL : gait_match_alloc(gait_idmodel_stride(m));
    if (!rc && !t)
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    for (size_t i = 0; !rc && i < n; i++) {
        rc = gait_idmodel_project(m, raw + i * GAIT_SIG_DIM, t, NULL, err);
        if (!rc)
            rc = gait_gallery_add(g[side[i]], subj[i], t, err);
    }
    gait_match_free(t);
    free(raw); free(subj); free(side);
    if (!rc && (gait_gallery_n(g[0]) == 0 || gait_gallery_n(g[1]) == 0))
        rc = gait_error_set(err, GAIT_ENODATA, "eval: no gallery stride of one side");
    if (rc) {
        gait_idmodel_free(m);
        gait_gallery_free(g[0]);
        gait_gallery_free(g[1]);
        return rc;
    }
    *mo = m;
    go[0] = g[0];
    go[1] = g[1];
    return GAIT_OK;
}


/* Score fusion over feature groups (--fusion G1+G2..., off by default): one
 * model per group set (e.g. lengths+all: a lengths-only expert beside the
 * full signature; each its own LDA, calibration and threshold, learned on
 * the gallery by leave-one-subject-out), a probe's
 * per-subject fused distance per model as in probe_distances, and the
 * log-likelihood ratios a_k + b_k d_k summed over the models (the fusion
 * of independent calibrated experts; no weight is fitted on probes: the
 * calibrations come from the gallery alone). The fused "distance" of a
 * subject is -sum_k llr_k, so that smaller is better as elsewhere. */
typedef struct fuse_set {
    size_t k;
    gait_idmodel *m[MAX_FUSE];
    gait_gallery *g[MAX_FUSE];
} fuse_set;

static void fuse_free(fuse_set *f)
{
    for (size_t i = 0; i < f->k; i++) {
        gait_idmodel_free(f->m[i]);
        gait_gallery_free(f->g[i]);
    }
    f->k = 0;
}

static int fuse_build(const gait_idmodel_config *cfg, const unsigned *groups, size_t k,
                      const ev_set *set, const size_t *gi, size_t ng, int skip, fuse_set *f,
                      gait_error *err)
{
    memset(f, 0, sizeof *f);
    for (size_t i = 0; i < k; i++) {
        gait_idmodel_config c = *cfg;
        c.groups = groups[i];
        int rc = build_gallery(&c, set, gi, ng, skip, &f->m[i], &f->g[i], err);
        if (rc) {
            fuse_free(f);
            return rc;
        }
        f->k = i + 1;
    }
    return GAIT_OK;
}

static int probe_distances_fused(const fuse_set *f, const ev_set *set, const size_t *pi,
                                 const probe_unit *u, gait_ident_ws *ws, gait_fusion *fu,
                                 gait_candidate *cand, size_t *n_cand, gait_decision *dec,
                                 gait_candidate *stride_top, gait_error *err)
{
    size_t S = gait_gallery_n_subjects(f->g[0]);
    gait_candidate *c = malloc((S ? S : 1) * sizeof *c);
    gait_candidate *acc = malloc((S ? S : 1) * sizeof *acc);
    if (!c || !acc) {
        free(c); free(acc);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    int rc = GAIT_OK;
    double thr = 0.0;
    for (size_t s = 0; s < S; s++) {
        acc[s].subject = gait_gallery_subject_id(f->g[0], s);
        acc[s].llr = 0.0;
    }
    for (size_t k = 0; k < f->k && !rc; k++) {
        size_t nc = 0;
        gait_decision d1;
        rc = probe_distances(f->m[k], f->g[k], set, pi, u, ws, fu, c, &nc, &d1,
                             k == 0 ? stride_top : NULL, err);
        if (rc)
            break;
        double a, b;
        gait_idmodel_calibration(f->m[k], &a, &b);
        thr += a + b * gait_idmodel_threshold(f->m[k]);
        for (size_t j = 0; j < nc; j++)
            for (size_t s = 0; s < S; s++)
                if (acc[s].subject == c[j].subject)
                    acc[s].llr += a + b * c[j].distance;
    }
    if (!rc) {
        for (size_t s = 0; s < S; s++) {
            acc[s].distance = -acc[s].llr;
            acc[s].score = 1.0 / (1.0 + exp(-acc[s].llr));
        }
        qsort(acc, S, sizeof *acc, cmp_cand);
        memcpy(cand, acc, S * sizeof *acc);
        *n_cand = S;
        dec->subject = acc[0].subject;
        dec->distance = acc[0].distance;
        dec->score = acc[0].score;
        /* accept when the fused LLR beats the sum of the models' own
         * threshold LLRs (each at its gallery-set false-match rate) */
        dec->threshold = -thr;
        dec->accepted = acc[0].distance <= dec->threshold;
    }
    free(c); free(acc);
    return rc;
}

/* Candidates of one probe unit by side-separated matching (see above):
 * cand receives every subject of either gallery, ascending distance. */
static int probe_distances_side(const gait_idmodel *m, gait_gallery *const g[2], const ev_set *set,
                                const size_t *pi, const probe_unit *u, gait_ident_ws *ws,
                                gait_fusion *fu, gait_candidate *cand, size_t *n_cand,
                                gait_decision *dec, gait_candidate *stride_top, gait_error *err)
{
    float *t = gait_match_alloc(gait_idmodel_stride(m));
    size_t cap = gait_gallery_n_subjects(g[0]) + gait_gallery_n_subjects(g[1]);
    gait_candidate *sc = malloc((cap ? cap : 1) * sizeof *sc);
    double *raw = malloc(GAIT_SIG_DIM * sizeof *raw);
    if (!t || !sc || !raw) {
        gait_match_free(t); free(sc); free(raw);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    int rc = GAIT_OK;
    size_t nc = 0;
    for (int side = 0; side < 2 && !rc; side++) {
        gait_fusion_reset(fu);
        size_t used = 0;
        for (size_t k = 0; k < u->n && !rc; k++) {
            const ev_stride *s = &set->s[pi[u->first + k]];
            if (s->side != side)
                continue;
            gait_candidate c1;
            size_t got;
            gait_decision d1;
            memcpy(raw, s->raw, GAIT_SIG_DIM * sizeof *raw);
            mask_contralateral(raw);
            rc = gait_idmodel_project(m, raw, t, NULL, err);
            if (!rc)
                rc = gait_identify(m, g[side], t, 1, ws, &c1, &got, &d1, err);
            if (!rc)
                rc = gait_fusion_update(fu, g[side], ws, err);
            if (!rc && stride_top)
                stride_top[k] = c1;
            used++;
        }
        if (rc || !used)
            continue;
        size_t ns = gait_gallery_n_subjects(g[side]), got = 0;
        gait_decision d1;
        rc = gait_fusion_solve(fu, m, g[side], ns, sc + nc, &got, &d1, err);
        if (rc)
            break;
        /* merge: the smaller distance of the two sides per subject */
        size_t w = nc;
        for (size_t c = nc; c < nc + got; c++) {
            size_t o = 0;
            while (o < nc && sc[o].subject != sc[c].subject)
                o++;
            if (o < nc) {
                if (sc[c].distance < sc[o].distance)
                    sc[o] = sc[c];
            } else {
                sc[w++] = sc[c];
            }
        }
        nc = w;
    }
    if (!rc && nc == 0)
        rc = gait_error_set(err, GAIT_ENODATA, "eval: probe sub%d run%d: no stride", u->subject, u->run);
    if (!rc) {
        qsort(sc, nc, sizeof *sc, cmp_cand);
        for (size_t c = 0; c < nc; c++) {
            sc[c].score = gait_idmodel_score(m, sc[c].distance);
            double a, b;
            gait_idmodel_calibration(m, &a, &b);
            sc[c].llr = a + b * sc[c].distance;
            cand[c] = sc[c];
        }
        *n_cand = nc;
        dec->subject = sc[0].subject;
        dec->distance = sc[0].distance;
        dec->score = sc[0].score;
        dec->threshold = gait_idmodel_threshold(m);
        dec->accepted = sc[0].distance <= dec->threshold;
    }
    gait_match_free(t); free(sc); free(raw);
    return rc;
}

static int write_plots(const char *dir, const double *gen, size_t ng, const double *imp, size_t ni,
                       const double *cmc, size_t max_rank, const char *tag, gait_error *err)
{
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return gait_error_set(err, GAIT_EIO, "%s: %s", dir, strerror(errno));
    enum { NP = 400 };
    double fmr[NP], fnmr[NP];
    int rc = gait_eval_det(gen, ng, imp, ni, NP, fmr, fnmr, err);
    if (rc)
        return rc;
    /* DET on log-log axes: log10 of the rates, zeros clipped to 1e-4 */
    double lx[NP], ly[NP];
    for (int i = 0; i < NP; i++) {
        lx[i] = log10(fmax(fmr[i], 1e-4));
        ly[i] = log10(fmax(fnmr[i], 1e-4));
    }
    char path[4096], title[256];
    gait_plot *p = NULL;
    if ((rc = gait_plot_create(&p, 800, 600, err)))
        return rc;
    snprintf(title, sizeof title, "DET (%s)", tag);
    gait_plot_set_title(p, title);
    gait_plot_set_labels(p, "log10 FMR", "log10 FNMR");
    rc = gait_plot_add_line(p, lx, ly, NP, 0x1f77b4, 2, GAIT_PLOT_SOLID, tag, err);
    snprintf(path, sizeof path, "%s/det.png", dir);
    if (!rc)
        rc = gait_plot_save_png(p, path, err);
    gait_plot_free(p);
    if (rc)
        return rc;
    double rx[64];
    for (size_t r = 0; r < max_rank; r++)
        rx[r] = (double)(r + 1);
    if ((rc = gait_plot_create(&p, 800, 600, err)))
        return rc;
    snprintf(title, sizeof title, "CMC (%s)", tag);
    gait_plot_set_title(p, title);
    gait_plot_set_labels(p, "rank", "identification rate");
    gait_plot_set_ylim(p, 0.0, 1.0);
    rc = gait_plot_add_line(p, rx, cmc, max_rank, 0xd62728, 2, GAIT_PLOT_SOLID, tag, err);
    snprintf(path, sizeof path, "%s/cmc.png", dir);
    if (!rc)
        rc = gait_plot_save_png(p, path, err);
    gait_plot_free(p);
    return rc;
}

/* The nuisance set of a model (--nuisance): the strides flagged in nflag
 * of every subject but skip (the probe walker), in cfg's nuisance fields;
 * *buf and *sub are allocated (freed by the caller). */
static int nuisance_cfg(const ev_set *set, const unsigned char *nflag, int skip,
                        gait_idmodel_config *cfg, double **buf, int64_t **sub, gait_error *err)
{
    size_t n = 0;
    for (size_t i = 0; i < set->n; i++)
        n += nflag[i] && set->s[i].subject != skip;
    double *r = malloc((n ? n : 1) * GAIT_SIG_DIM * sizeof *r);
    int64_t *q = malloc((n ? n : 1) * sizeof *q);
    if (!r || !q) {
        free(r);
        free(q);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    n = 0;
    for (size_t i = 0; i < set->n; i++)
        if (nflag[i] && set->s[i].subject != skip) {
            memcpy(r + n * GAIT_SIG_DIM, set->s[i].raw, sizeof set->s[i].raw);
            q[n++] = set->s[i].subject;
        }
    cfg->nuisance_raw = r;
    cfg->nuisance_subject = q;
    cfg->n_nuisance = n;
    *buf = r;
    *sub = q;
    return GAIT_OK;
}

/* Whether the gallery strides gi[0..ng) without subject skip (-1: none
 * left out) can train a model: >= 2 subjects, >= 3 strides, one subject
 * with >= 2 (gait_idmodel_train's needs); their counts in *n_subj,
 * *n_strides. */
static int gallery_enough(const ev_set *set, const size_t *gi, size_t ng, int skip, size_t *n_subj,
                          size_t *n_strides)
{
    size_t sg = 0, multi = 0, n = 0;
    for (size_t i = 0; i < ng; i++) {
        int subj = set->s[gi[i]].subject, first = 1;
        if (subj == skip)
            continue;
        n++;
        size_t c = 0;
        for (size_t j = 0; j < ng; j++) {
            first &= !(j < i && set->s[gi[j]].subject == subj);
            c += set->s[gi[j]].subject == subj;
        }
        sg += (size_t)first;
        multi += first && c >= 2;
    }
    if (n_subj)
        *n_subj = sg;
    if (n_strides)
        *n_strides = n;
    return sg >= 2 && n >= 3 && multi;
}

int ev_identify(const ev_set *set, const unsigned char *gruns, const unsigned char *pruns,
                const gait_idmodel_config *cfg0, int side_match, const unsigned *fg,
                size_t nfg, int stride_fusion, int nuis_mode, const unsigned char *nuis_runs,
                const char *plot_dir, int json, int verbose, gait_error *err)
{
    gait_idmodel_config cfgv = *cfg0;
    unsigned char *nuis = NULL; /* per stride: in the nuisance set */
    size_t n_nuis = 0;
    if (nfg || side_match)
        nuis_mode = NUIS_OFF; /* those build their own models */
    if (nuis_mode != NUIS_OFF && !nfg && !side_match) {
        unsigned gcond = 0;
        for (size_t i = 0; i < set->n; i++)
            if (gruns[set->s[i].run] && set->s[i].condition >= 0 && set->s[i].condition < 32)
                gcond |= 1u << set->s[i].condition;
        nuis = calloc(set->n ? set->n : 1, 1);
        if (!nuis)
            return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        for (size_t i = 0; i < set->n; i++) {
            const ev_stride *q = &set->s[i];
            if (nuis_mode == NUIS_AUTO)
                nuis[i] = pruns[q->run] && !gruns[q->run] && q->condition >= 0 &&
                          q->condition < 32 && !(gcond & (1u << q->condition));
            else
                nuis[i] = nuis_runs[q->run];
            n_nuis += nuis[i];
        }
        if (!n_nuis) {
            free(nuis);
            nuis = NULL;
        }
    }
    const gait_idmodel_config *cfg = &cfgv;
    double *nbuf = NULL;
    int64_t *nsub = NULL;
    int nuis_subject = -1; /* the probe walker the model m was built without */
    fuse_set fs, fs2;
    memset(&fs, 0, sizeof fs);
    int rc = GAIT_OK;
    /* calloc: gallery_enough reads gi through a const pointer */
    size_t *gi = calloc(set->n ? set->n : 1, sizeof *gi), *pi = malloc(set->n * sizeof *pi);
    probe_unit *units = malloc(set->n * sizeof *units);
    if (!gi || !pi || !units) {
        free(gi); free(pi); free(units); free(nuis);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    size_t ng = 0, np = 0, nu = 0;
    for (size_t i = 0; i < set->n; i++)
        if (gruns[set->s[i].run])
            gi[ng++] = i;
    /* probe units: strides of one (subject, run), in load order */
    for (size_t i = 0; i < set->n; i++) {
        const ev_stride *s = &set->s[i];
        if (!pruns[s->run] || gruns[s->run])
            continue;
        if (!nu || units[nu - 1].subject != s->subject || units[nu - 1].run != s->run) {
            units[nu].subject = s->subject;
            units[nu].run = s->run;
            units[nu].first = np;
            units[nu].n = 0;
            nu++;
        }
        pi[np++] = i;
        units[nu - 1].n++;
    }
    {
        /* enough for an identification figure? a model needs >= 2 gallery
         * subjects, >= 3 gallery strides, one subject with >= 2; a figure
         * needs a probe of an enrolled subject. Otherwise say so (status
         * "insufficient") rather than fail: a small C3D folder is a valid
         * dataset. */
        size_t sg = 0, nprobe = 0;
        int enough = gallery_enough(set, gi, ng, -1, &sg, NULL);
        for (size_t u = 0; u < nu; u++)
            for (size_t i = 0; i < ng; i++)
                if (set->s[gi[i]].subject == units[u].subject) {
                    nprobe++;
                    break;
                }
        if (!enough || !nprobe) {
            char why[256];
            if (!enough)
                snprintf(why, sizeof why, "identification needs >= 2 subjects with strides in the "
                         "gallery runs (>= 3 strides, one subject with >= 2): found %zu subjects, "
                         "%zu strides", sg, ng);
            else
                snprintf(why, sizeof why, "no probe run of a gallery subject: %zu probe runs, none "
                         "of the %zu gallery subjects", nu, sg);
            if (json) {
                printf("{\"protocol\": \"identify\", \"dataset\": \"%s\", \"status\": "
                       "\"insufficient\", \"note\": ", set->c3d ? "c3d" : "kinect");
                gc_json_str(stdout, why);
                printf(", \"n_subjects\": %zu, \"n_probes\": %zu, "
                       "\"n_gallery_strides\": %zu, \"n_probe_strides\": %zu, \"n_files\": %zu, "
                       "\"n_files_failed\": %zu, \"rank1\": null, \"eer\": null, "
                       "\"fnmr_at_fmr_1pct\": null, \"dir_at_fpir_1pct\": null",
                       sg, nprobe, ng, np, set->files,
                       set->failed);
                if (set->c3d)
                    ev_c3d_json_subjects(set);
                printf("}\n");
            } else {
                printf("identification: not enough data: %s\n", why);
            }
            goto out_free;
        }
    }
    gait_idmodel *m = NULL;
    gait_gallery *g = NULL;
    gait_idmodel *ms = NULL;
    gait_gallery *gs[2] = { NULL, NULL };
    if (nuis && (rc = nuisance_cfg(set, nuis, -1, &cfgv, &nbuf, &nsub, err)))
        goto out_free;
    rc = build_gallery(cfg, set, gi, ng, -1, &m, &g, err);
    if (!rc && nfg)
        rc = fuse_build(cfg, fg, nfg, set, gi, ng, -1, &fs, err);
    else if (!rc && side_match)
        rc = build_side_galleries(cfg, set, gi, ng, -1, &ms, gs, err);
    if (rc) {
        gait_idmodel_free(m);
        gait_gallery_free(g);
        goto out_free;
    }
    size_t S = gait_gallery_n_subjects(g);
    gait_ident_ws *ws = NULL;
    gait_fusion *fu = NULL;
    gait_candidate *cand = malloc(S * sizeof *cand), *stop = malloc((np ? np : 1) * sizeof *stop);
    double *gen = malloc((nu ? nu : 1) * sizeof *gen), *imp = malloc((nu ? nu : 1) * S * sizeof *imp);
    double *kbest = malloc((nu ? nu : 1) * sizeof *kbest), *ubest = malloc((nu ? nu : 1) * sizeof *ubest);
    int *kcorr = malloc((nu ? nu : 1) * sizeof *kcorr), *kacc = malloc((nu ? nu : 1) * sizeof *kacc);
    size_t *rank = malloc((nu ? nu : 1) * sizeof *rank);
    if (!cand || !stop || !gen || !imp || !kbest || !ubest || !kcorr || !kacc || !rank) {
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        goto out;
    }
    if ((rc = gait_ident_ws_create(gait_gallery_n(g) + 1, S + 1, &ws, err)) ||
        (rc = gait_fusion_setup(&fu, 1024, S + 1, err)))
        goto out;
    size_t nk = 0, ngen = 0, nimp = 0, stride_ok = 0, stride_n = 0, n_unenrolled = 0;
    for (size_t u = 0; u < nu; u++) {
        int enrolled = 0;
        for (size_t s = 0; s < S; s++)
            enrolled |= gait_gallery_subject_id(g, s) == units[u].subject;
        if (!enrolled) {
            n_unenrolled++;
            continue;
        }
        size_t nc = 0;
        gait_decision dec;
        if (nuis && units[u].subject != nuis_subject) {
            /* the model that scores this walker never saw its nuisance runs */
            free(nbuf);
            free(nsub);
            nbuf = NULL;
            nsub = NULL;
            gait_idmodel_free(m);
            gait_gallery_free(g);
            m = NULL;
            g = NULL;
            if ((rc = nuisance_cfg(set, nuis, units[u].subject, &cfgv, &nbuf, &nsub, err)) ||
                (rc = build_gallery(cfg, set, gi, ng, -1, &m, &g, err)))
                goto out;
            nuis_subject = units[u].subject;
        }
        if (nfg)
            rc = probe_distances_fused(&fs, set, pi, &units[u], ws, fu, cand, &nc, &dec,
                                       stop + units[u].first, err);
        else if (side_match)
            rc = probe_distances_side(ms, gs, set, pi, &units[u], ws, fu, cand, &nc, &dec,
                                      stop + units[u].first, err);
        else if (stride_fusion)
            rc = probe_distances_alt(m, g, set, pi, &units[u], ws, stride_fusion, cand, &nc, &dec,
                                     stop + units[u].first, err);
        else
            rc = probe_distances(m, g, set, pi, &units[u], ws, fu, cand, &nc, &dec,
                                 stop + units[u].first, err);
        if (rc)
            goto out;
        size_t r = 0;
        for (size_t c = 0; c < nc; c++) {
            if (cand[c].subject == units[u].subject) {
                r = c + 1;
                gen[ngen++] = cand[c].distance;
            } else {
                imp[nimp++] = cand[c].distance;
            }
        }
        for (size_t k = 0; k < units[u].n; k++) {
            stride_ok += stop[units[u].first + k].subject == units[u].subject;
            stride_n++;
        }
        if (verbose)
            fprintf(stderr, "probe sub%d run%d: %zu strides, rank %zu, best sub%lld d %.3f (%s), "
                    "true d %.3f\n", units[u].subject, units[u].run, units[u].n, r,
                    (long long)cand[0].subject, cand[0].distance, dec.accepted ? "accepted" : "unknown",
                    r ? cand[r - 1].distance : NAN);
        rank[nk] = r;
        kcorr[nk] = r == 1;
        kbest[nk] = cand[0].distance;
        kacc[nk] = r == 1 && dec.accepted;
        nk++;
    }
    if (nk == 0) {
        rc = gait_error_set(err, GAIT_ENODATA, "eval: no probe of an enrolled subject");
        goto out;
    }
    /* unknowns: each gallery subject removed from model and gallery in turn
     * (its nuisance rows, if any, are ignored: it is not in the training);
     * none when the others cannot train a model alone (two subjects: the
     * open-set figures null, as n_unknown_probes 0 says) */
    if (nuis) {
        free(nbuf);
        free(nsub);
        nbuf = NULL;
        nsub = NULL;
        if ((rc = nuisance_cfg(set, nuis, -1, &cfgv, &nbuf, &nsub, err)))
            goto out;
    }
    size_t nun = 0, un_acc = 0;
    for (size_t s = 0; s < S && !rc; s++) {
        int subj = (int)gait_gallery_subject_id(g, s);
        if (!gallery_enough(set, gi, ng, subj, NULL, NULL))
            continue;
        gait_idmodel *m2 = NULL;
        gait_gallery *g2 = NULL, *gs2[2] = { NULL, NULL };
        memset(&fs2, 0, sizeof fs2);
        if (nfg)
            rc = fuse_build(cfg, fg, nfg, set, gi, ng, subj, &fs2, err);
        else if (side_match)
            rc = build_side_galleries(cfg, set, gi, ng, subj, &m2, gs2, err);
        else
            rc = build_gallery(cfg, set, gi, ng, subj, &m2, &g2, err);
        if (rc)
            break;
        for (size_t u = 0; u < nu && !rc; u++) {
            if (units[u].subject != subj)
                continue;
            size_t nc = 0;
            gait_decision dec;
            if (nfg)
                rc = probe_distances_fused(&fs2, set, pi, &units[u], ws, fu, cand, &nc, &dec, NULL, err);
            else if (side_match)
                rc = probe_distances_side(m2, gs2, set, pi, &units[u], ws, fu, cand, &nc, &dec, NULL, err);
            else if (stride_fusion)
                rc = probe_distances_alt(m2, g2, set, pi, &units[u], ws, stride_fusion, cand, &nc, &dec, NULL, err);
            else
                rc = probe_distances(m2, g2, set, pi, &units[u], ws, fu, cand, &nc, &dec, NULL, err);
            if (!rc) {
                ubest[nun++] = cand[0].distance;
                un_acc += dec.accepted;
            }
        }
        gait_idmodel_free(m2);
        gait_gallery_free(g2);
        gait_gallery_free(gs2[0]);
        gait_gallery_free(gs2[1]);
        fuse_free(&fs2);
    }
    if (rc)
        goto out;
    double cmc[64];
    size_t max_rank = S < 10 ? S : 10;
    gait_eval_cmc(rank, nk, max_rank, cmc, NULL);
    double eer = NAN, fnmr1 = NAN, dir1 = NAN;
    gait_eval_eer(gen, ngen, imp, nimp, &eer, NULL, NULL);
    gait_eval_fnmr_at_fmr(gen, ngen, imp, nimp, 0.01, &fnmr1, NULL, NULL);
    if (nun)
        gait_eval_dir_at_fpir(kcorr, kbest, nk, ubest, nun, 0.01, &dir1, NULL, NULL);
    size_t nacc = 0;
    for (size_t i = 0; i < nk; i++)
        nacc += (size_t)kacc[i];
    char gname[128];
    gait_sig_groups_name(cfg->groups, gname, sizeof gname);
    int few = S < 5 || nk < 5;
    int first = 1;
    if (json)
        printf("{\"protocol\": \"identify\", \"dataset\": \"%s\", \"status\": \"%s\", "
               "%s\"features\": \"%s\", \"upper_lengths\": %s, \"stride_fusion\": \"%s\", "
               "\"side_match\": \"%s\", \"nuisance\": \"%s\", "
               "\"space\": \"%s\", ", set->c3d ? "c3d" : "kinect", few ? "too_few" : "ok",
               few ? "\"note\": \"fewer than 5 subjects or 5 probe runs: the figures are computed "
                     "but say little\", " : "", gname, set->upper_lengths ? "true" : "false",
               (const char *[]){ "mean", "median", "znorm", "rank", "centroid" }[stride_fusion],
               side_match ? "min" : "off",
               nuis_mode == NUIS_OFF ? "off" : nuis_mode == NUIS_AUTO ? "auto" : "runs",
               cfg->space == GAIT_ID_SPACE_LDA ? "lda" : cfg->space == GAIT_ID_SPACE_WCCN ? "wccn" : "plain");
    else
        printf("identification, features %s%s\n", gname,
               few ? " (fewer than 5 subjects or 5 probe runs: the figures say little)" : "");
    ev_json_or_text(json, &first, "n_subjects", (double)S);
    ev_json_or_text(json, &first, "n_probes", (double)nk);
    ev_json_or_text(json, &first, "n_gallery_strides", (double)gait_gallery_n(g));
    ev_json_or_text(json, &first, "n_probe_strides", (double)stride_n);
    ev_json_or_text(json, &first, "n_nuisance_strides", (double)n_nuis);
    ev_json_or_text(json, &first, "template_dim", (double)gait_idmodel_dim(side_match ? ms : m));
    ev_json_or_text(json, &first, "rank1", cmc[0]);
    ev_json_or_text(json, &first, "rank5", cmc[max_rank >= 5 ? 4 : max_rank - 1]);
    ev_json_or_text(json, &first, "rank1_per_stride", stride_n ? (double)stride_ok / (double)stride_n : NAN);
    ev_json_or_text(json, &first, "eer", eer);
    ev_json_or_text(json, &first, "fnmr_at_fmr_1pct", fnmr1);
    ev_json_or_text(json, &first, "dir_at_fpir_1pct", dir1);
    ev_json_or_text(json, &first, "n_unknown_probes", (double)nun);
    ev_json_or_text(json, &first, "model_threshold", gait_idmodel_threshold(side_match ? ms : m));
    ev_json_or_text(json, &first, "dir_at_model_threshold", (double)nacc / (double)nk);
    ev_json_or_text(json, &first, "fpir_at_model_threshold", nun ? (double)un_acc / (double)nun : NAN);
    ev_json_or_text(json, &first, "n_unenrolled_probes", (double)n_unenrolled);
    ev_json_or_text(json, &first, "n_rejected_strides", (double)set->rejected);
    /* null: the energy group is out (not computed) */
    ev_json_or_text(json, &first, "n_strides_energy", set->dynw ? (double)set->energy_ok : NAN);
    ev_json_or_text(json, &first, "n_strides_energy_failed", set->dynw ? (double)set->energy_failed : NAN);
    if (set->fit) {
        ev_json_or_text(json, &first, "n_strides_fitted", (double)set->fit_ok);
        if (set->walk) {
            ev_json_or_text(json, &first, "n_walks_fitted", (double)set->walk_runs);
            ev_json_or_text(json, &first, "n_strides_from_walks", (double)set->walk_strides);
        }
        ev_json_or_text(json, &first, "n_strides_fit_failed", (double)set->fit_failed);
        ev_json_or_text(json, &first, "fit_seconds_per_stride",
                        set->fit_ok + set->fit_failed ? set->fit_seconds / (double)(set->fit_ok + set->fit_failed) : NAN);
    }
    ev_json_or_text(json, &first, "n_duplicate_subjects_left_out",
                    set->keep_duplicates ? 0.0 : (double)set->n_duplicates);
    ev_json_or_text(json, &first, "n_duplicate_runs_left_out",
                    set->keep_duplicates ? 0.0 : (double)set->n_dup_runs);
    if (json) {
        printf(", \"cmc\": [");
        for (size_t r = 0; r < max_rank; r++)
            printf("%s%.4f", r ? ", " : "", cmc[r]);
        printf("]");
        if (set->c3d)
            ev_c3d_json_subjects(set);
        printf("}\n");
    }
    if (plot_dir)
        rc = write_plots(plot_dir, gen, ngen, imp, nimp, cmc, max_rank, gname, err);
out:
    gait_fusion_cleanup(fu);
    gait_ident_ws_free(ws);
    free(cand); free(stop); free(gen); free(imp); free(kbest); free(ubest); free(kcorr);
    free(kacc); free(rank);
    gait_idmodel_free(m);
    gait_gallery_free(g);
    gait_idmodel_free(ms);
    gait_gallery_free(gs[0]);
    gait_gallery_free(gs[1]);
out_free:
    free(nbuf);
    free(nsub);
    free(nuis);
    fuse_free(&fs);
    free(gi); free(pi); free(units);
    return rc;
}
