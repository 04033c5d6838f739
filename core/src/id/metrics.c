/* Performance figures (gait/eval.h), after ISO/IEC 19795-1. */
#include "gait/eval.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "idutil.h"

double gait_eval_fmr(const double *imp, size_t n, double t)
{
    if (!imp || n == 0)
        return NAN;
    size_t c = 0;
    for (size_t i = 0; i < n; i++)
        c += imp[i] <= t;
    return (double)c / (double)n;
}

double gait_eval_fnmr(const double *gen, size_t n, double t)
{
    if (!gen || n == 0)
        return NAN;
    size_t c = 0;
    for (size_t i = 0; i < n; i++)
        c += !(gen[i] <= t);
    return (double)c / (double)n;
}

/* Sorted copy of both sets and the merged thresholds. */
static int sorted_pair(const double *gen, size_t ng, const double *imp, size_t ni, double **g,
                       double **im, gait_error *err, const char *who)
{
    if (!gen || !imp || ng == 0 || ni == 0)
        return gait_error_set(err, GAIT_ENODATA, "%s: %zu genuine, %zu impostor comparisons",
                              who, ng, ni);
    *g = malloc(ng * sizeof **g);
    *im = malloc(ni * sizeof **im);
    if (!*g || !*im) {
        free(*g);
        free(*im);
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", who);
    }
    memcpy(*g, gen, ng * sizeof **g);
    memcpy(*im, imp, ni * sizeof **im);
    gait_sort_doubles(*g, ng);
    gait_sort_doubles(*im, ni);
    return GAIT_OK;
}

/* #{x <= t} in a sorted array (upper bound). */
static size_t count_le(const double *x, size_t n, double t)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (x[mid] <= t)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

int gait_eval_eer(const double *gen, size_t ng, const double *imp, size_t ni, double *eer,
                  double *thr, gait_error *err)
{
    double *g, *im;
    int rc = sorted_pair(gen, ng, imp, ni, &g, &im, err, "EER");
    if (rc)
        return rc;
    /* Sweep the thresholds at every observed distance (and below all):
     * FMR rises, FNMR falls; take the crossing between consecutive
     * thresholds t0 < t1 where FNMR - FMR changes sign, and interpolate
     * linearly in the difference. */
    size_t nt = ng + ni + 1;
    double prev_t = -INFINITY, prev_fmr = 0.0, prev_fnmr = 1.0;
    double best_e = 0.5 * (prev_fmr + prev_fnmr), best_t = prev_t, best_gap = 1.0;
    size_t ig = 0, ii = 0;
    for (size_t s = 1; s < nt; s++) {
        double t;
        if (ig < ng && (ii >= ni || g[ig] <= im[ii]))
            t = g[ig++];
        else
            t = im[ii++];
        double fmr = (double)count_le(im, ni, t) / (double)ni;
        double fnmr = 1.0 - (double)count_le(g, ng, t) / (double)ng;
        double d0 = prev_fnmr - prev_fmr, d1 = fnmr - fmr;
        if (d0 >= 0.0 && d1 <= 0.0) {
            double w = (d0 - d1) > 0.0 ? d0 / (d0 - d1) : 0.0;
            best_e = prev_fmr + w * (fmr - prev_fmr);
            double e2 = prev_fnmr + w * (fnmr - prev_fnmr);
            best_e = 0.5 * (best_e + e2);
            best_t = isfinite(prev_t) ? prev_t + w * (t - prev_t) : t;
            break;
        }
        if (fabs(d1) < best_gap) {
            best_gap = fabs(d1);
            best_e = 0.5 * (fmr + fnmr);
            best_t = t;
        }
        prev_t = t;
        prev_fmr = fmr;
        prev_fnmr = fnmr;
    }
    free(g);
    free(im);
    if (eer)
        *eer = best_e;
    if (thr)
        *thr = best_t;
    return GAIT_OK;
}

int gait_eval_fnmr_at_fmr(const double *gen, size_t ng, const double *imp, size_t ni,
                          double target, double *fnmr, double *thr, gait_error *err)
{
    double *g, *im;
    int rc = sorted_pair(gen, ng, imp, ni, &g, &im, err, "FNMR at FMR");
    if (rc)
        return rc;
    /* largest t with #{imp <= t} / ni <= target: just below the
     * (floor(target ni) + 1)-th smallest impostor distance */
    size_t k = (size_t)floor(target * (double)ni + 1e-12);
    double t;
    if (k >= ni)
        t = im[ni - 1];
    else {
        /* the largest genuine distance below im[k] (or just below im[k]) */
        t = nextafter(im[k], -INFINITY);
        while (k > 0 && im[k - 1] == im[k]) /* ties: all of them would match */
            t = nextafter(im[--k], -INFINITY);
    }
    double f = 1.0 - (double)count_le(g, ng, t) / (double)ng;
    free(g);
    free(im);
    if (fnmr)
        *fnmr = f;
    if (thr)
        *thr = t;
    return GAIT_OK;
}

int gait_eval_det(const double *gen, size_t ng, const double *imp, size_t ni, size_t n_pts,
                  double *fmr, double *fnmr, gait_error *err)
{
    if (!fmr || !fnmr || n_pts < 2)
        return gait_error_set(err, GAIT_EINVAL, "DET: need >= 2 points");
    double *g, *im;
    int rc = sorted_pair(gen, ng, imp, ni, &g, &im, err, "DET");
    if (rc)
        return rc;
    double lo = fmin(g[0], im[0]), hi = fmax(g[ng - 1], im[ni - 1]);
    for (size_t p = 0; p < n_pts; p++) {
        double t = lo + (hi - lo) * (double)p / (double)(n_pts - 1);
        fmr[p] = (double)count_le(im, ni, t) / (double)ni;
        fnmr[p] = 1.0 - (double)count_le(g, ng, t) / (double)ng;
    }
    free(g);
    free(im);
    return GAIT_OK;
}

int gait_eval_cmc(const size_t *rank, size_t n, size_t max_rank, double *cmc, gait_error *err)
{
    if (!rank || !cmc || n == 0 || max_rank == 0)
        return gait_error_set(err, GAIT_EINVAL, "CMC: no probe");
    for (size_t r = 0; r < max_rank; r++) {
        size_t c = 0;
        for (size_t i = 0; i < n; i++)
            c += rank[i] >= 1 && rank[i] <= r + 1;
        cmc[r] = (double)c / (double)n;
    }
    return GAIT_OK;
}

int gait_eval_dir_at_fpir(const int *known_correct, const double *known_best, size_t n_known,
                          const double *unknown_best, size_t n_unk, double target, double *dir,
                          double *thr, gait_error *err)
{
    if (!known_correct || !known_best || !unknown_best || n_known == 0 || n_unk == 0)
        return gait_error_set(err, GAIT_ENODATA, "DIR at FPIR: %zu known, %zu unknown probes",
                              n_known, n_unk);
    double *u = malloc(n_unk * sizeof *u);
    if (!u)
        return gait_error_set(err, GAIT_ENOMEM, "DIR at FPIR: out of memory");
    memcpy(u, unknown_best, n_unk * sizeof *u);
    gait_sort_doubles(u, n_unk);
    size_t k = (size_t)floor(target * (double)n_unk + 1e-12);
    double t;
    if (k >= n_unk)
        t = u[n_unk - 1];
    else {
        t = nextafter(u[k], -INFINITY);
        while (k > 0 && u[k - 1] == u[k])
            t = nextafter(u[--k], -INFINITY);
    }
    free(u);
    size_t c = 0;
    for (size_t i = 0; i < n_known; i++)
        c += known_correct[i] && known_best[i] <= t;
    if (dir)
        *dir = (double)c / (double)n_known;
    if (thr)
        *thr = t;
    return GAIT_OK;
}

int gait_eval_auc(const double *pos, size_t np, const double *neg, size_t nn, double *auc,
                  gait_error *err)
{
    if (!pos || !neg || np == 0 || nn == 0)
        return gait_error_set(err, GAIT_ENODATA, "AUC: %zu positive, %zu negative", np, nn);
    double *p, *q;
    int rc = sorted_pair(pos, np, neg, nn, &p, &q, err, "AUC");
    if (rc)
        return rc;
    /* U = sum over positives of #{neg < p} + 0.5 #{neg == p} */
    double u = 0.0;
    for (size_t i = 0; i < np; i++) {
        size_t le = count_le(q, nn, p[i]);
        size_t lt = le;
        while (lt > 0 && q[lt - 1] == p[i])
            lt--;
        u += (double)lt + 0.5 * (double)(le - lt);
    }
    free(p);
    free(q);
    if (auc)
        *auc = u / ((double)np * (double)nn);
    return GAIT_OK;
}
