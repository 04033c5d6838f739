/* A walk's strides fitted together: the body's parameters shared
 * (gait/fit.h, gait_fit_walk_*), on the stride fit's forward model and
 * residuals (fit/fit_internal.h). */
#include "gait/fit.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/kin.h"
#include "fit/fit_internal.h"

#define NS GAIT_FIT_N_SHARED
#define NWALK GAIT_FIT_WALK_MAX
/* joint parameters at most: the shared ones and each stride's own */
#define NJ (NS + NWALK * (NP - NS))

struct gait_fit_walk {
    gait_fit *f[NWALK]; /* each stride's workspace (options and body: f[0]'s, shared) */
    size_t n;
    /* the joint problem: normal equations (NJ x NJ), gradient, step */
    double *A, *M, g[NJ], d[NJ];
    double th[NWALK][NP], tt[NWALK][NP]; /* each stride's theta: current, trial */
    int jst[NJ], jpar[NJ]; /* joint column -> stride (-1: shared), parameter */
    size_t lidx[NWALK][NP], nl[NWALK]; /* each stride's local columns: shared, then its own */
};

void gait_fit_walk_cleanup(gait_fit_walk *w)
{
    if (!w)
        return;
    for (size_t s = 0; s < NWALK; s++)
        gait_fit_cleanup(w->f[s]);
    free(w->A);
    free(w->M);
    free(w);
}

int gait_fit_walk_setup(gait_fit_walk **out, const gait_fit_options *o, gait_error *err)
{
    if (!out)
        return gait_error_set(err, GAIT_EINVAL, "fit walk setup: NULL argument");
    gait_fit_walk *w = calloc(1, sizeof *w);
    if (!w)
        return gait_error_set(err, GAIT_ENOMEM, "fit walk setup: out of memory");
    int rc = GAIT_OK;
    for (size_t s = 0; s < NWALK && !rc; s++)
        rc = gait_fit_setup(&w->f[s], o, err);
    if (!rc) {
        w->A = malloc(NJ * NJ * sizeof *w->A);
        w->M = malloc(NJ * NJ * sizeof *w->M);
        if (!w->A || !w->M)
            rc = gait_error_set(err, GAIT_ENOMEM, "fit walk setup: out of memory");
    }
    if (rc) {
        gait_fit_walk_cleanup(w);
        return rc;
    }
    *out = w;
    return GAIT_OK;
}

int gait_fit_walk_set_body(gait_fit_walk *w, const gait_fit_body *b, gait_error *err)
{
    if (!w)
        return gait_error_set(err, GAIT_EINVAL, "fit walk body: NULL workspace");
    /* checked on the first stride's workspace, then the same for all */
    int rc = gait_fit_set_body(w->f[0], b, err);
    if (rc)
        return rc;
    for (size_t s = 1; s < NWALK; s++)
        gait_fit_set_body(w->f[s], &w->f[0]->body, NULL);
    w->n = 0;
    return GAIT_OK;
}

int gait_fit_walk_add(gait_fit_walk *w, const gait_stride *s, gait_error *err)
{
    if (!w || !s)
        return gait_error_set(err, GAIT_EINVAL, "fit walk add: NULL argument");
    if (w->n >= NWALK)
        return gait_error_set(err, GAIT_ERANGE, "fit walk add: the walk holds %d strides already", NWALK);
    int rc = gait_fit_update(w->f[w->n], s, err);
    if (rc)
        return rc;
    w->n++;
    return GAIT_OK;
}

size_t gait_fit_walk_n(const gait_fit_walk *w) { return w ? w->n : 0; }

void gait_fit_walk_reset(gait_fit_walk *w)
{
    if (w)
        w->n = 0;
}

/* Stride f's part of the joint cost: its data rows and its own priors
 * (its shared priors' rows, r[rows - NP .. rows - NP + NS), are counted
 * once for the walk). */
static double own_cost(const gait_fit *f, const double *r)
{
    return fit_half_sq(f->rows - NP, r) + fit_half_sq(NP - NS, r + f->rows - NP + NS);
}

/* the shared priors at theta: 1/2 |(theta - mu) / sd|^2 over the free ones */
static double shared_prior_cost(const gait_fit *f, const double *theta)
{
    double c = 0;
    for (size_t i = 0; i < NS; i++)
        if (fit_is_free(f, i)) {
            double z = (theta[i] - fit_prior_mean(f, i)) / fit_prior_sd(f, i);
            c += 0.5 * z * z;
        }
    return c;
}

/* J^T J and J^T r of the walk (np joint columns) from the strides' own
 * Jacobians (fresh: f->J columns lidx) at their residuals f->r; the used
 * strides are those with nl > 0. */
static void walk_normal_eq(gait_fit_walk *w, const int *used, size_t np, const double *theta0, int data_only)
{
    memset(w->A, 0, np * np * sizeof *w->A);
    memset(w->g, 0, np * sizeof *w->g);
    /* joint column of each stride's local column */
    for (size_t s = 0; s < w->n; s++) {
        if (!used[s])
            continue;
        gait_fit *f = w->f[s];
        size_t jc[NP], nl = w->nl[s];
        for (size_t c = 0; c < nl; c++)
            for (size_t a = 0; a < np; a++)
                if (w->jpar[a] == (int)w->lidx[s][c] && (w->jst[a] < 0 || w->jst[a] == (int)s))
                    jc[c] = a;
        size_t rows = f->rows, skip0 = rows - NP, skip1 = data_only ? rows : rows - NP + NS;
        for (size_t a = 0; a < nl; a++) {
            const double *ca = f->J + a * rows;
            double ga = 0;
            for (size_t i = 0; i < rows; i++)
                if (i < skip0 || i >= skip1)
                    ga += ca[i] * f->r[i];
            w->g[jc[a]] += ga;
            for (size_t b = 0; b <= a; b++) {
                const double *cb = f->J + b * rows;
                double t = 0;
                for (size_t i = 0; i < rows; i++)
                    if (i < skip0 || i >= skip1)
                        t += ca[i] * cb[i];
                w->A[jc[a] * np + jc[b]] += t;
                if (jc[a] != jc[b])
                    w->A[jc[b] * np + jc[a]] += t;
            }
        }
    }
    /* the shared priors once: rows (theta_i - mu_i) / sd_i */
    const gait_fit *f0 = w->f[0];
    for (size_t a = 0; !data_only && a < np; a++)
        if (w->jst[a] < 0) {
            size_t i = (size_t)w->jpar[a];
            double sd = fit_prior_sd(f0, i);
            w->A[a * np + a] += 1.0 / (sd * sd);
            w->g[a] += (theta0[i] - fit_prior_mean(f0, i)) / (sd * sd);
        }
}

/* residuals of every used stride at the trial thetas into f->rt; the
 * joint cost, INFINITY when a simulation failed */
static double walk_eval(gait_fit_walk *w, const int *used, double th[][NP], int trial)
{
    double c = 0;
    size_t first = NWALK;
    for (size_t s = 0; s < w->n; s++) {
        if (!used[s])
            continue;
        gait_fit *f = w->f[s];
        double *r = trial ? f->rt : f->r;
        if (fit_eval_all(f, th[s], r))
            return INFINITY;
        c += own_cost(f, r);
        if (first == NWALK)
            first = s;
    }
    return first < NWALK ? c + shared_prior_cost(w->f[first], th[first]) : INFINITY;
}

/* every stride's shared parameters (theta_0..3) set to v's */
static void walk_set_shared(gait_fit_walk *w, const double *v)
{
    for (size_t s = 0; s < w->n; s++)
        memcpy(w->th[s], v, NS * sizeof *v);
}

/* RMS of all used strides' data rows (f->r), degrees and cm */
static void walk_rms(const gait_fit_walk *w, const int *used, double *ang_deg, double *pos_cm)
{
    double sa = 0, sp = 0;
    size_t na = 0, np = 0;
    for (size_t s = 0; s < w->n; s++) {
        if (!used[s])
            continue;
        const gait_fit *f = w->f[s];
        double a, p;
        fit_rms_of(f, f->r, &a, &p);
        size_t ka = f->st[0].n_ang + f->st[1].n_ang, kp = f->st[0].n_pos + f->st[1].n_pos;
        if (ka)
            sa += a * a * (double)ka, na += ka;
        if (kp)
            sp += p * p * (double)kp, np += kp;
    }
    *ang_deg = na ? sqrt(sa / (double)na) : NAN;
    *pos_cm = np ? sqrt(sp / (double)np) : NAN;
}

static void walk_jacobians(gait_fit_walk *w, const int *used)
{
    for (size_t s = 0; s < w->n; s++)
        if (used[s])
            fit_jacobian(w->f[s], w->th[s], w->f[s]->r, w->lidx[s], w->nl[s]);
}

int gait_fit_walk_solve(gait_fit_walk *w, gait_fit_walk_result *res, gait_error *err)
{
    if (!w || !res)
        return gait_error_set(err, GAIT_EINVAL, "fit walk solve: NULL argument");
    if (!w->n)
        return gait_error_set(err, GAIT_ESTATE, "fit walk solve: no stride added (gait_fit_walk_add)");
    gait_fit_walk_result *out = res;
    gait_fit_walk_result tmp;
    memset(&tmp, 0, sizeof tmp);
    out = &tmp;
    out->n_strides = w->n;
    int used[NWALK] = { 0 }, cancelled = 0;
    /* 1. each stride on its own */
    for (size_t s = 0; s < w->n; s++) {
        gait_fit_result *r = &out->stride[s];
        int rc = gait_fit_solve(w->f[s], r, err);
        if (rc)
            return rc;
        if (r->status == GAIT_FIT_CANCELLED) {
            /* the strides not reached: no fit, said so */
            for (size_t k = s + 1; k < w->n; k++) {
                gait_fit_result *u = &out->stride[k];
                u->status = GAIT_FIT_CANCELLED;
                gait_fit_prior(w->f[k], u->theta);
                for (size_t i = 0; i < NP; i++)
                    u->sigma[i] = NAN;
                u->cost = u->cost_init = u->s2 = u->tau = NAN;
                u->rms_angle_deg = u->rms_pos_cm = u->rms_angle_deg_init = u->rms_pos_cm_init = NAN;
            }
            cancelled = 1;
            break;
        }
        used[s] = r->status != GAIT_FIT_SIM_FAILED;
        memcpy(w->th[s], r->theta, sizeof w->th[s]);
        out->n_used += (size_t)used[s];
    }
    memcpy(out->own, out->stride, sizeof out->own);
    const gait_fit *f0 = w->f[0];
    size_t first = 0;
    while (first < w->n && !used[first])
        first++;
    for (size_t i = 0; i < NS; i++) {
        out->fitted[i] = fit_is_free(f0, i);
        out->sigma[i] = out->sigma_separate[i] = NAN;
        out->theta[i] = out->theta_separate[i] = fit_prior_mean(f0, i);
    }
    out->rms_angle_deg = out->rms_pos_cm = out->rms_angle_deg_init = out->rms_pos_cm_init = NAN;
    out->cost = out->cost_init = out->s2 = out->tau = NAN;
    for (int q = 0; q < 4; q++)
        out->seg_mass_kg[q] = NAN;
    if (cancelled || first == w->n) {
        out->status = cancelled ? GAIT_FIT_CANCELLED : GAIT_FIT_SIM_FAILED;
        memcpy(out->used, used, sizeof used);
        *res = *out;
        return GAIT_OK;
    }
    /* 2. the start: the strides' shared estimates combined, their common
     * prior counted once. A stride's precision P_s = 1 / sigma_s^2 holds
     * the prior's P_0 = 1 / sd^2 (fit.c: the posterior's, the prior's
     * precision unscaled); of the K strides' priors K - 1 are taken out:
     *   P = sum_s P_s - (K - 1) P_0,
     *   theta = (sum_s P_s theta_s - (K - 1) P_0 mu) / P
     * (K = 1: the stride's own estimate and sigma). */
    for (size_t i = 0; i < NS; i++) {
        if (!out->fitted[i])
            continue;
        double sd = fit_prior_sd(f0, i), P0 = 1.0 / (sd * sd), mu = fit_prior_mean(f0, i);
        double sp = 0, spt = 0;
        size_t k = 0;
        for (size_t s = 0; s < w->n; s++) {
            double sg = out->stride[s].sigma[i];
            if (!used[s] || !(sg > 0) || !isfinite(sg))
                continue;
            double Ps = 1.0 / (sg * sg);
            sp += Ps;
            spt += Ps * w->th[s][i];
            k++;
        }
        double c = k ? (double)(k - 1) : 0.0, P = sp - c * P0;
        double v = P > 0 ? (spt - c * P0 * mu) / P : mu, lo, hi;
        fit_bounds(i, &lo, &hi);
        out->theta_separate[i] = v < lo ? lo : v > hi ? hi : v;
        out->sigma_separate[i] = P > 0 ? 1.0 / sqrt(P) : sd;
        for (size_t s = 0; s < w->n; s++)
            w->th[s][i] = out->theta_separate[i];
    }
    size_t sims0 = 0, failed0 = 0;
    for (size_t s = 0; s < w->n; s++) {
        sims0 += w->f[s]->n_sims;
        failed0 += w->f[s]->n_failed;
    }
    /* 3. the start: of the combined body and each stride's own, the one of
     * the lowest joint cost that simulates every stride (the joint cost has
     * local minima: a poor stride's own fit, or a combined body between
     * two basins, can hold the walk far from the best); when none does,
     * the combined body without the strides it cannot simulate */
    double comb[NS];
    memcpy(comb, w->th[first], sizeof comb);
    double best = walk_eval(w, used, w->th, 0);
    size_t bs = NWALK; /* NWALK: the combined body */
    for (size_t c = 0; c < w->n; c++) {
        if (!used[c])
            continue;
        walk_set_shared(w, out->stride[c].theta);
        double cc = walk_eval(w, used, w->th, 0);
        if (cc < best)
            best = cc, bs = c;
    }
    walk_set_shared(w, bs < NWALK ? out->stride[bs].theta : comb);
    out->start = bs < NWALK ? GAIT_FIT_WALK_START_STRIDE : GAIT_FIT_WALK_START_COMBINED;
    out->start_stride = bs < NWALK ? (int)bs : -1;
    if (!isfinite(best)) {
        out->start = GAIT_FIT_WALK_START_REDUCED;
        for (size_t c = 0; c < w->n; c++)
            if (used[c] && fit_eval_all(w->f[c], w->th[c], w->f[c]->r)) {
                used[c] = 0;
                out->n_used--;
            }
        first = 0;
        while (first < w->n && !used[first])
            first++;
    }
    /* the residuals of the start chosen (f->r of every used stride) */
    double cost = first < w->n ? walk_eval(w, used, w->th, 0) : INFINITY;
    /* the joint columns: shared, then each used stride's own */
    size_t np = 0, n_data = 0;
    for (size_t i = 0; i < NS; i++)
        if (out->fitted[i]) {
            w->jst[np] = -1;
            w->jpar[np++] = (int)i;
        }
    size_t ns = np;
    for (size_t s = 0; s < w->n; s++) {
        w->nl[s] = 0;
        if (!used[s])
            continue;
        gait_fit *f = w->f[s];
        for (size_t c = 0; c < ns; c++)
            w->lidx[s][w->nl[s]++] = (size_t)w->jpar[c];
        for (size_t i = NS; i < NP; i++)
            if (fit_is_free(f, i)) {
                w->lidx[s][w->nl[s]++] = i;
                w->jst[np] = (int)s;
                w->jpar[np++] = (int)i;
            }
        n_data += f->st[0].n_ang + f->st[0].n_pos + f->st[1].n_ang + f->st[1].n_pos;
    }
    out->n_params = np;
    out->n_rows = n_data;
    /* 4. Levenberg-Marquardt on the joint parameters (a fresh J each
     * iteration: the walk's J costs the same simulations as K strides') */
    gait_fit_status status = GAIT_FIT_MAX_ITER;
    int it = 0, fresh = 0;
    if (isfinite(cost)) {
        out->cost_init = cost;
        walk_rms(w, used, &out->rms_angle_deg_init, &out->rms_pos_cm_init);
        double lambda = 1e-3, nu = 2.0;
        for (it = 0; it < w->f[0]->o.max_iter; it++) {
            if ((cancelled = fit_cancel_poll(f0)) != 0)
                break;
            walk_jacobians(w, used);
            fresh = 1;
            walk_normal_eq(w, used, np, w->th[first], 0);
            int accepted = 0, done = 0;
            for (int tries = 0; tries < 8 && !accepted && !done; tries++) {
                /* (J^T J + lambda diag(J^T J)) d = -J^T r */
                memcpy(w->M, w->A, np * np * sizeof *w->M);
                for (size_t a = 0; a < np; a++) {
                    double Aa = w->A[a * np + a];
                    w->M[a * np + a] += lambda * (Aa > 1e-12 ? Aa : 1e-12);
                    w->d[a] = -w->g[a];
                }
                if (LAPACKE_dposv(LAPACK_ROW_MAJOR, 'L', (lapack_int)np, 1, w->M, (lapack_int)np, w->d, 1)) {
                    lambda *= nu;
                    nu *= 2;
                    continue;
                }
                memcpy(w->tt, w->th, sizeof w->tt);
                for (size_t a = 0; a < np; a++) {
                    int s = w->jst[a];
                    size_t i = (size_t)w->jpar[a];
                    double lo, hi, base = w->th[s < 0 ? first : (size_t)s][i], v = base + w->d[a];
                    fit_bounds(i, &lo, &hi);
                    v = v < lo ? lo : v > hi ? hi : v;
                    w->d[a] = v - base;
                    if (s < 0) {
                        for (size_t k = 0; k < w->n; k++)
                            w->tt[k][i] = v;
                    } else {
                        w->tt[s][i] = v;
                    }
                }
                /* L(0) - L(d) = -d^T g - 1/2 d^T A d */
                double pred = 0, dmax = 0;
                for (size_t a = 0; a < np; a++) {
                    double Ad = 0;
                    for (size_t b = 0; b < np; b++)
                        Ad += w->A[a * np + b] * w->d[b];
                    pred -= w->d[a] * w->g[a] + 0.5 * w->d[a] * Ad;
                    dmax = fmax(dmax, fabs(w->d[a]));
                }
                if (dmax < 1e-7) {
                    done = 1;
                    break;
                }
                double cnew = walk_eval(w, used, w->tt, 1);
                if (cnew < cost) {
                    double rho = pred > 0 ? (cost - cnew) / pred : 0.5;
                    double fac = 1 - pow(2 * rho - 1, 3);
                    lambda *= fac > 1.0 / 3 ? fac : 1.0 / 3;
                    nu = 2;
                    double dec = cost - cnew;
                    memcpy(w->th, w->tt, sizeof w->th);
                    for (size_t s = 0; s < w->n; s++) {
                        if (!used[s])
                            continue;
                        double *sw = w->f[s]->r;
                        w->f[s]->r = w->f[s]->rt;
                        w->f[s]->rt = sw;
                    }
                    cost = cnew;
                    accepted = 1;
                    fresh = 0;
                    if (dec < w->f[0]->o.tol * cost)
                        done = 1;
                } else {
                    lambda *= nu;
                    nu *= 2;
                }
            }
            if (!accepted)
                done = 1; /* no descent at any damping: a (local) minimum */
            if (done) {
                status = GAIT_FIT_CONVERGED;
                it++;
                break;
            }
        }
    } else {
        status = GAIT_FIT_SIM_FAILED;
    }
    out->iterations = it;
    if (cancelled) {
        status = GAIT_FIT_CANCELLED;
    } else if (status != GAIT_FIT_SIM_FAILED) {
        /* Cov = (J_d^T J_d / (s^2 tau) + P_0)^-1 of the joint data rows at
         * the solution (fit.c), tau the serial correlation of all used
         * strides' rows, P_0 the shared priors once and each stride's own */
        if (!fresh)
            walk_jacobians(w, used);
        walk_normal_eq(w, used, np, w->th[first], 1);
        double sdata = 0, sxy = 0, sxx = 0;
        for (size_t s = 0; s < w->n; s++)
            if (used[s]) {
                sdata += 2.0 * fit_half_sq(w->f[s]->rows - NP, w->f[s]->r);
                fit_tau_sums(w->f[s], w->f[s]->r, &sxy, &sxx);
            }
        out->tau = fit_tau_of(sxy, sxx);
        out->s2 = n_data > np ? out->tau * sdata / (double)(n_data - np) : NAN;
        /* the strides' sigmas are the joint covariance's, or none */
        for (size_t k = 0; k < w->n; k++)
            for (size_t i = 0; used[k] && i < NP; i++)
                out->stride[k].sigma[i] = NAN;
        int noise = out->s2 > 0 && isfinite(out->s2);
        for (size_t a = 0; noise && a < np; a++) {
            for (size_t b = 0; b < np; b++)
                w->M[a * np + b] = w->A[a * np + b] / out->s2;
            const gait_fit *fa = w->jst[a] < 0 ? w->f[first] : w->f[w->jst[a]];
            double sd = fit_prior_sd(fa, (size_t)w->jpar[a]);
            w->M[a * np + a] += 1.0 / (sd * sd);
        }
        if (!noise) {
            /* no noise scale: no sigmas */
        } else if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', (lapack_int)np, w->M, (lapack_int)np) == 0 &&
            LAPACKE_dpotri(LAPACK_ROW_MAJOR, 'L', (lapack_int)np, w->M, (lapack_int)np) == 0) {
            for (size_t a = 0; a < np; a++) {
                double sg = sqrt(w->M[a * np + a]);
                int s = w->jst[a];
                size_t i = (size_t)w->jpar[a];
                if (s < 0) {
                    out->sigma[i] = sg;
                    for (size_t k = 0; k < w->n; k++)
                        if (used[k])
                            out->stride[k].sigma[i] = sg;
                } else {
                    out->stride[s].sigma[i] = sg;
                }
            }
        } else if (status == GAIT_FIT_CONVERGED) {
            status = GAIT_FIT_SINGULAR;
        }
    }
    out->status = status;
    /* the strides at the joint solution */
    size_t nm = 0, sims = 0, failed = 0;
    for (size_t s = 0; s < w->n; s++) {
        gait_fit *f = w->f[s];
        gait_fit_result *r = &out->stride[s];
        sims += f->n_sims;
        failed += f->n_failed;
        if (!used[s] || status == GAIT_FIT_SIM_FAILED)
            continue;
        r->status = status;
        fit_fill_physical(f, w->th[s], r);
        for (size_t i = 0; i < NP; i++) {
            double lo, hi;
            fit_bounds(i, &lo, &hi);
            r->at_bound[i] = r->fitted[i] && (w->th[s][i] <= lo + 1e-9 || w->th[s][i] >= hi - 1e-9);
            if (cancelled)
                r->sigma[i] = NAN;
        }
        r->cost = own_cost(f, f->r);
        r->s2 = out->s2;
        r->tau = out->tau;
        r->iterations = out->iterations;
        fit_rms_of(f, f->r, &r->rms_angle_deg, &r->rms_pos_cm);
        fit_rms_by_angle(f, f->r, r->rms_by_angle_deg);
        for (int q = 0; q < 4; q++)
            out->seg_mass_kg[q] = (nm ? out->seg_mass_kg[q] : 0.0) + r->seg_mass_kg[q];
        nm++;
    }
    for (int q = 0; q < 4 && nm; q++)
        out->seg_mass_kg[q] /= (double)nm;
    if (status != GAIT_FIT_SIM_FAILED) {
        out->cost = cost;
        walk_rms(w, used, &out->rms_angle_deg, &out->rms_pos_cm);
        for (size_t i = 0; i < NS; i++)
            out->theta[i] = w->th[first][i];
        for (size_t i = 0; i < NS; i++) {
            double lo, hi;
            fit_bounds(i, &lo, &hi);
            out->at_bound[i] = out->fitted[i] && (out->theta[i] <= lo + 1e-9 || out->theta[i] >= hi - 1e-9);
        }
        if (cancelled)
            for (size_t i = 0; i < NS; i++)
                out->sigma[i] = NAN;
    }
    out->n_sims = sims - sims0;
    out->n_sim_failed = failed - failed0;
    memcpy(out->used, used, sizeof used);
    *res = *out;
    return GAIT_OK;
}
