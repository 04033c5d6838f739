/* Energy criteria J2..J4, centre of mass from the ground reaction forces,
 * energetics of a double step, stride summaries and the comparison of two
 * sessions. After "Investigation of amputee walking on the above-knee
 * prosthesis"; see gait/invdyn.h for the symbols and units. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait/invdyn.h"
#include "dyn/dyn_internal.h"

#define FSJ(f, s, j) ((((f) * 2) + (s)) * GAIT_DYN_MAX_JOINTS + (j))

int gait_dyn_criteria_compute(const double *M, size_t n, size_t stride, double dt,
                              double weight_n, double step_length_m, gait_dyn_criteria *out,
                              gait_error *err)
{
    if (!M || !out || n < 2 || stride == 0)
        return gait_error_set(err, GAIT_EINVAL, "criteria: NULL argument or %zu samples", n);
    if (!(dt > 0.0) || !(weight_n > 0.0) || !(step_length_m > 0.0) || !isfinite(dt) ||
        !isfinite(weight_n) || !isfinite(step_length_m))
        return gait_error_set(err, GAIT_EINVAL,
                              "criteria: dt %g s, weight %g N, double step %g m must be > 0",
                              dt, weight_n, step_length_m);
    /* J2 = int_0^T |M| dt (trapezoid), Q = int_0^T M^2 dt */
    double j2 = 0.0, q = 0.0;
    for (size_t i = 0; i < n; i++) {
        double v = M[i * stride];
        if (!isfinite(v))
            return gait_error_set(err, GAIT_ENONFINITE, "criteria: moment sample %zu is %g", i, v);
        double wgt = (i == 0 || i + 1 == n) ? 0.5 : 1.0;
        j2 += wgt * fabs(v);
        q += wgt * v * v;
    }
    j2 *= dt;
    q *= dt;
    /* K = T / (P L): s / (N m) */
    double T = (double)(n - 1) * dt;
    double K = T / (weight_n * step_length_m);
    out->J2 = j2;     /* N m s */
    out->J3 = K * j2; /* s^2 */
    out->J4 = K * q;  /* N m s^2 */
    return GAIT_OK;
}

int gait_dyn_com_integrate(const double *fx, const double *fy, size_t n, double dt,
                           double mass, double gravity, double S, double x0, double y_mean,
                           double *x, double *y, double *vx, double *vy, double *weight_ratio,
                           gait_error *err)
{
    if (!fx || !fy || !x || !y || n < 3)
        return gait_error_set(err, GAIT_EINVAL, "com integrate: NULL argument or %zu samples", n);
    if (!(dt > 0.0) || !(mass > 0.0) || !(gravity > 0.0) || !isfinite(S) || !isfinite(x0) ||
        !isfinite(y_mean) || !isfinite(dt) || !isfinite(mass))
        return gait_error_set(err, GAIT_EINVAL,
                              "com integrate: dt %g, mass %g, g %g, S %g, x0 %g, y %g", dt, mass,
                              gravity, S, x0, y_mean);
    double mfy = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(fx[i]) || !isfinite(fy[i]))
            return gait_error_set(err, GAIT_ENONFINITE, "com integrate: force sample %zu is NaN",
                                  i);
        mfy += ((i == 0 || i + 1 == n) ? 0.5 : 1.0) * fy[i];
    }
    double T = (double)(n - 1) * dt;
    mfy *= dt / T;
    /* M y'' = R_y - P: over a periodic stride the mean of y'' is zero, so a
     * mean R_y != P is the body-weight mismatch; it is removed so that y and
     * y' come back to their start values. */
    double P = mass * gravity;
    double ay_off = (mfy - P) / mass;
    /* cumulative trapezoids: V = int a, X = int V, from 0 */
    double Vx = 0.0, Vy = 0.0, Xx = 0.0, Xy = 0.0;
    double ax_prev = fx[0] / mass, ay_prev = (fy[0] - P) / mass - ay_off;
    x[0] = 0.0;
    y[0] = 0.0;
    double *ux = vx ? vx : NULL, *uy = vy ? vy : NULL;
    if (ux)
        ux[0] = 0.0;
    if (uy)
        uy[0] = 0.0;
    for (size_t i = 1; i < n; i++) {
        double ax = fx[i] / mass, ay = (fy[i] - P) / mass - ay_off;
        double Vx1 = Vx + 0.5 * dt * (ax_prev + ax), Vy1 = Vy + 0.5 * dt * (ay_prev + ay);
        Xx += 0.5 * dt * (Vx + Vx1);
        Xy += 0.5 * dt * (Vy + Vy1);
        Vx = Vx1;
        Vy = Vy1;
        ax_prev = ax;
        ay_prev = ay;
        x[i] = Xx;
        y[i] = Xy;
        if (ux)
            ux[i] = Vx;
        if (uy)
            uy[i] = Vy;
    }
    /* initial velocities from the boundary conditions:
     *   x(T) - x(0) = S  ->  vx0 = (S - X(T)) / T
     *   y(T) = y(0)      ->  vy0 = -Y(T) / T */
    double vx0 = (S - Xx) / T, vy0 = -Xy / T;
    double ym = 0.0;
    for (size_t i = 0; i < n; i++) {
        double t = (double)i * dt;
        x[i] = x0 + vx0 * t + x[i];
        y[i] = vy0 * t + y[i];
        ym += ((i == 0 || i + 1 == n) ? 0.5 : 1.0) * y[i];
        if (ux)
            ux[i] += vx0;
        if (uy)
            uy[i] += vy0;
    }
    ym *= dt / T;
    for (size_t i = 0; i < n; i++)
        y[i] += y_mean - ym;
    if (weight_ratio)
        *weight_ratio = mfy / P;
    return GAIT_OK;
}

int gait_dyn_com_energetics_compute(const double *x, const double *y, const double *vx,
                                    const double *vy, const double *fx, const double *fy,
                                    const double *fleg, size_t n, double dt, double mass,
                                    double gravity, gait_dyn_com_energetics *out,
                                    gait_error *err)
{
    if (!x || !y || !vx || !vy || !fx || !fy || !out || n < 2)
        return gait_error_set(err, GAIT_EINVAL, "com energetics: NULL argument or %zu samples",
                              n);
    if (!(dt > 0.0) || !(mass > 0.0) || !(gravity > 0.0))
        return gait_error_set(err, GAIT_EINVAL, "com energetics: dt %g, mass %g, g %g", dt, mass,
                              gravity);
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i]) || !isfinite(y[i]) || !isfinite(vx[i]) || !isfinite(vy[i]) ||
            !isfinite(fx[i]) || !isfinite(fy[i]))
            return gait_error_set(err, GAIT_ENONFINITE, "com energetics: sample %zu is NaN", i);
    gait_dyn_com_energetics e;
    memset(&e, 0, sizeof e);
    double P = mass * gravity;
    double ymin = y[0], ymax = y[0], mfy = 0.0;
    for (size_t i = 0; i + 1 < n; i++) {
        /* dT = M/2 [v^2(t + dt) - v^2(t)],  dPi = P [z(t + dt) - z(t)] */
        double v0 = vx[i] * vx[i] + vy[i] * vy[i], v1 = vx[i + 1] * vx[i + 1] + vy[i + 1] * vy[i + 1];
        double dT = 0.5 * mass * (v1 - v0), dPi = P * (y[i + 1] - y[i]);
        if (dT > 0.0)
            e.kinetic_pos += dT;
        if (dPi < 0.0)
            e.potential_neg -= dPi;
    }
    e.loss_lower_limit = e.kinetic_pos + e.potential_neg;
    for (size_t i = 0; i < n; i++) {
        double wgt = ((i == 0 || i + 1 == n) ? 0.5 : 1.0) * dt;
        if (y[i] < ymin)
            ymin = y[i];
        if (y[i] > ymax)
            ymax = y[i];
        mfy += wgt * fy[i];
        /* external power of the ground force on the centre of mass: F . v */
        double p = fx[i] * vx[i] + fy[i] * vy[i];
        if (p > 0.0)
            e.work_pos += wgt * p;
        else
            e.work_neg += wgt * p;
        for (int s = 0; s < 2; s++) {
            if (!fleg)
                continue;
            const double *fl = &fleg[(i * 2 + (size_t)s) * 2];
            double q = fl[0] * vx[i] + fl[1] * vy[i];
            if (!isfinite(q))
                continue;
            if (q > 0.0)
                e.work_pos_leg[s] += wgt * q;
            else
                e.work_neg_leg[s] += wgt * q;
        }
    }
    if (!fleg)
        for (int s = 0; s < 2; s++)
            e.work_pos_leg[s] = e.work_neg_leg[s] = NAN;
    e.y_excursion = ymax - ymin;
    e.weight_ratio = mfy / ((double)(n - 1) * dt) / P;
    e.rms_kin[0] = e.rms_kin[1] = NAN;
    *out = e;
    return GAIT_OK;
}

static void joint_nan(gait_dyn_joint_summary *j)
{
    j->peak_max = j->peak_min = j->work_pos = j->work_neg = NAN;
    j->work_pos_phase[0] = j->work_pos_phase[1] = NAN;
    j->work_neg_phase[0] = j->work_neg_phase[1] = NAN;
    j->crit.J2 = j->crit.J3 = j->crit.J4 = NAN;
}

static void com_nan(gait_dyn_com_energetics *e)
{
    e->weight_ratio = e->y_excursion = e->kinetic_pos = e->potential_neg = NAN;
    e->loss_lower_limit = e->work_pos = e->work_neg = NAN;
    e->work_pos_leg[0] = e->work_pos_leg[1] = e->work_neg_leg[0] = e->work_neg_leg[1] = NAN;
    e->rms_kin[0] = e->rms_kin[1] = NAN;
}

/* Stride COM: integrate the summed ground force over frames f0..f1. */
static int stride_com(const gait_dyn_result *r, const gait_dyn_body *body, size_t f0, size_t f1,
                      double L, double S, double *scratch, gait_dyn_com_energetics *e,
                      gait_error *err)
{
    size_t n = f1 - f0 + 1;
    double dt = 1.0 / r->rate_hz;
    /* scratch on the heap once per stride (not per frame), or the caller's */
    double *buf = scratch ? scratch : malloc(n * 11 * sizeof *buf); /* fx fy x y vx vy, fleg (4 n), ux */
    if (!buf)
        return gait_error_set(err, GAIT_ENOMEM, "stride: no memory for %zu frames", n);
    double *fx = buf, *fy = buf + n, *x = buf + 2 * n, *y = buf + 3 * n, *vx = buf + 4 * n,
           *vy = buf + 5 * n, *fl = buf + 6 * n;
    for (size_t i = 0; i < n; i++) {
        size_t f = f0 + i;
        fx[i] = fy[i] = 0.0;
        for (int s = 0; s < 2; s++) {
            const double *g = &r->grf[(f * 2 + (size_t)s) * 3];
            fx[i] += g[0];
            fy[i] += g[1];
            fl[(i * 2 + (size_t)s) * 2] = g[0];
            fl[(i * 2 + (size_t)s) * 2 + 1] = g[1];
        }
    }
    /* x0 and the mean height from the kinematic centre of mass when known */
    int have_kin = 1;
    double ym = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(r->com[(f0 + i) * 2]) || !isfinite(r->com[(f0 + i) * 2 + 1]))
            have_kin = 0;
        else
            ym += ((i == 0 || i + 1 == n) ? 0.5 : 1.0) * r->com[(f0 + i) * 2 + 1];
    }
    ym = have_kin ? ym / (double)(n - 1) : 0.0;
    double x0 = have_kin ? r->com[f0 * 2] : 0.0;
    double wr;
    int rc = gait_dyn_com_integrate(fx, fy, n, dt, body->mass, body->gravity, S, x0, ym, x, y, vx,
                                    vy, &wr, err);
    if (!rc) {
        /* energetics in the frame in which the centre of mass progresses
         * by the double step L (the belt's frame on a treadmill, where the
         * lab shift S is 0): vx + (L - S) / T */
        double T = (double)(n - 1) * dt, dv = (L - S) / T;
        double *ux = buf + 10 * n;
        for (size_t i = 0; i < n; i++)
            ux[i] = vx[i] + dv;
        rc = gait_dyn_com_energetics_compute(x, y, ux, vy, fx, fy, fl, n, dt, body->mass,
                                             body->gravity, e, err);
    }
    if (!rc && have_kin) {
        /* the kinematic COM's own start is noisy: match x by the mean offset too */
        double ox = 0.0;
        for (size_t i = 0; i < n; i++)
            ox += r->com[(f0 + i) * 2] - x[i];
        ox /= (double)n;
        double sx = 0.0, sy = 0.0;
        for (size_t i = 0; i < n; i++) {
            double dx = x[i] + ox - r->com[(f0 + i) * 2];
            double dy = y[i] - r->com[(f0 + i) * 2 + 1];
            sx += dx * dx;
            sy += dy * dy;
        }
        e->rms_kin[0] = sqrt(sx / (double)n);
        e->rms_kin[1] = sqrt(sy / (double)n);
    }
    if (!scratch)
        free(buf);
    return rc;
}

int gait_dyn_stride(const gait_dyn_result *r, const gait_dyn_body *body, size_t f0, size_t f1,
                    double step_length_m, double com_shift_m, gait_dyn_stride_summary *out,
                    gait_error *err)
{
    return dyn_stride_summarise(r, body, f0, f1, step_length_m, com_shift_m, NULL, out, err);
}

int dyn_stride_summarise(const gait_dyn_result *r, const gait_dyn_body *body, size_t f0,
                         size_t f1, double step_length_m, double com_shift_m, double *buf,
                         gait_dyn_stride_summary *out, gait_error *err)
{
    if (!r || !body || !out)
        return gait_error_set(err, GAIT_EINVAL, "stride: NULL argument");
    if (f1 >= r->n_frames || f1 < f0 + 2)
        return gait_error_set(err, GAIT_EINVAL, "stride: frames %zu..%zu of %zu", f0, f1,
                              r->n_frames);
    if (!(step_length_m > 0.0) || !isfinite(step_length_m))
        return gait_error_set(err, GAIT_EINVAL, "stride: double-step length %g m",
                              step_length_m);
    if (isnan(com_shift_m))
        com_shift_m = step_length_m;
    if (!isfinite(com_shift_m))
        return gait_error_set(err, GAIT_EINVAL, "stride: centre-of-mass shift %g m", com_shift_m);
    if (!(body->mass > 0.0) || !(body->gravity > 0.0))
        return gait_error_set(err, GAIT_EINVAL, "stride: body mass %g kg, g %g", body->mass,
                              body->gravity);
    for (size_t f = f0; f <= f1; f++)
        if (r->flags[f] & GAIT_DYN_FLAG_GAP)
            return gait_error_set(err, GAIT_ENODATA,
                                  "stride %zu..%zu: frame %zu (t = %.3f s) has missing kinematics",
                                  f0, f1, f, r->start_time_s + (double)f / r->rate_hz);
    gait_dyn_stride_summary s;
    memset(&s, 0, sizeof s);
    double dt = 1.0 / r->rate_hz;
    size_t n = f1 - f0 + 1;
    s.f0 = f0;
    s.f1 = f1;
    s.t0 = r->start_time_s + (double)f0 * dt;
    s.t1 = r->start_time_s + (double)f1 * dt;
    s.T = (double)(n - 1) * dt;
    s.L = step_length_m;
    s.P = body->mass * body->gravity;
    s.K = s.T / (s.P * s.L);
    s.total.J2 = s.total.J3 = s.total.J4 = 0.0;
    size_t n_noforce = 0;
    for (size_t f = f0; f <= f1; f++) {
        for (int sd = 0; sd < 2; sd++)
            if ((r->legs >> sd) & 1u)
                s.source_mask |= (unsigned char)(1u << r->source[f * 2 + (size_t)sd]);
        if (r->flags[f] & GAIT_DYN_FLAG_ESTIMATED)
            s.flags |= GAIT_DYN_STRIDE_ESTIMATED;
        if (r->flags[f] & GAIT_DYN_FLAG_NO_TRUNK)
            s.flags |= GAIT_DYN_STRIDE_NO_TRUNK;
        if (r->flags[f] & GAIT_DYN_FLAG_NO_FORCE) {
            s.flags |= GAIT_DYN_STRIDE_PARTIAL_FORCE;
            n_noforce++;
        }
        for (int sd = 0; sd < 2; sd++) {
            s.no_force[sd] += r->no_force[f * 2 + (size_t)sd];
            s.est_frames[sd] += r->source[f * 2 + (size_t)sd] == GAIT_DYN_SRC_ESTIMATED;
            s.cop_clamped[sd] += r->cop_clamped[f * 2 + (size_t)sd];
        }
        if (fabs(r->cop_excess[f]) > s.cop_excess_max)
            s.cop_excess_max = fabs(r->cop_excess[f]);
    }
    /* a leg whose estimated centre of pressure sat at its foot's edge on
     * most of its stance: said so, the figures kept (the caller judges) */
    for (int sd = 0; sd < 2; sd++)
        if ((double)s.cop_clamped[sd] > GAIT_DYN_COP_CLAMP_MAX * (double)s.est_frames[sd]) {
            s.cop_legs |= 1u << sd;
            s.flags |= GAIT_DYN_STRIDE_COP_CLAMPED;
        }
    /* a leg down without its ground reaction (no trunk to estimate it by,
     * no plate under it) beyond a few frames: its moments miss the load
     * that made them, so neither they nor the totals are given */
    for (int sd = 0; sd < 2; sd++)
        if ((double)s.no_force[sd] > GAIT_DYN_NO_FORCE_MAX * (double)n) {
            s.legs_unknown |= 1u << sd;
            s.flags |= GAIT_DYN_STRIDE_LEG_UNKNOWN;
        }
    for (int sd = 0; sd < 2; sd++)
        for (int j = 0; j < GAIT_DYN_MAX_JOINTS; j++) {
            gait_dyn_joint_summary *js = &s.joint[sd][j];
            joint_nan(js);
            if (!((r->legs >> sd) & 1u) || (size_t)j >= r->n_links || ((s.legs_unknown >> sd) & 1u))
                continue;
            int rc = gait_dyn_criteria_compute(&r->moment[FSJ(f0, (size_t)sd, (size_t)j)], n,
                                               2 * GAIT_DYN_MAX_JOINTS, dt, s.P, s.L, &js->crit,
                                               err);
            if (rc)
                return gait_error_prefix(err, "stride %zu..%zu, %s %s: ", f0, f1,
                                         sd ? "right" : "left", gait_dyn_joint_name(j));
            s.total.J2 += js->crit.J2;
            s.total.J3 += js->crit.J3;
            s.total.J4 += js->crit.J4;
            js->peak_max = -INFINITY;
            js->peak_min = INFINITY;
            double wp = 0.0, wn = 0.0, pp[2] = { 0, 0 }, pn[2] = { 0, 0 };
            int have_power = 1;
            for (size_t i = 0; i < n; i++) {
                size_t f = f0 + i;
                double M = r->moment[FSJ(f, (size_t)sd, (size_t)j)];
                if (M > js->peak_max)
                    js->peak_max = M;
                if (M < js->peak_min)
                    js->peak_min = M;
                double P = r->power[FSJ(f, (size_t)sd, (size_t)j)];
                if (!isfinite(P)) {
                    have_power = 0;
                    continue;
                }
                double wgt = ((i == 0 || i + 1 == n) ? 0.5 : 1.0) * dt;
                int ph = r->source[f * 2 + (size_t)sd] != GAIT_DYN_SRC_NONE ? 0 : 1;
                if (P > 0.0) {
                    wp += wgt * P;
                    pp[ph] += wgt * P;
                } else {
                    wn += wgt * P;
                    pn[ph] += wgt * P;
                }
            }
            if (have_power) {
                js->work_pos = wp;
                js->work_neg = wn;
                for (int k = 0; k < 2; k++) {
                    js->work_pos_phase[k] = pp[k];
                    js->work_neg_phase[k] = pn[k];
                }
            }
        }
    if (s.legs_unknown)
        s.total.J2 = s.total.J3 = s.total.J4 = NAN;
    com_nan(&s.com);
    if (20 * n_noforce <= n) {
        int rc = stride_com(r, body, f0, f1, step_length_m, com_shift_m, buf, &s.com, err);
        if (rc)
            return gait_error_prefix(err, "stride %zu..%zu: centre of mass: ", f0, f1);
    }
    *out = s;
    return GAIT_OK;
}

int gait_dyn_signature_energy(const gait_dyn_stride_summary *s, double body_mass_kg,
                              double out[GAIT_DYN_N_SIG_ENERGY], gait_error *err)
{
    if (!s || !out)
        return gait_error_set(err, GAIT_EINVAL, "signature energy: NULL argument");
    if (!(body_mass_kg > 0.0) || !isfinite(body_mass_kg))
        return gait_error_set(err, GAIT_EINVAL, "signature energy: body mass %g kg", body_mass_kg);
    double v[GAIT_DYN_N_SIG_ENERGY];
    for (int j = 0; j < 3; j++) {
        /* a joint counts when both legs have it (NaN propagates otherwise) */
        v[j] = (s->joint[0][j].crit.J2 + s->joint[1][j].crit.J2) / body_mass_kg;
    }
    v[3] = s->total.J3;
    v[4] = s->total.J4 / body_mass_kg;
    double wp = 0.0, wn = 0.0;
    int any = 0;
    for (int sd = 0; sd < 2; sd++)
        for (int j = 0; j < GAIT_DYN_MAX_JOINTS; j++) {
            if (!isfinite(s->joint[sd][j].crit.J2))
                continue; /* joint absent */
            any = 1;
            wp += s->joint[sd][j].work_pos; /* NaN (no hip power) propagates */
            wn += s->joint[sd][j].work_neg;
        }
    v[5] = any ? wp / body_mass_kg : NAN;
    v[6] = any ? wn / body_mass_kg : NAN;
    v[7] = s->com.loss_lower_limit / body_mass_kg;
    memcpy(out, v, sizeof v);
    return GAIT_OK;
}

/* ------------------------------------------------------------------------
 * Two sessions
 * ------------------------------------------------------------------------ */

static void mean_sd(const double *v, size_t n, double *mean, double *sd, size_t *cnt)
{
    double m = 0.0;
    size_t k = 0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(v[i])) {
            m += v[i];
            k++;
        }
    *cnt = k;
    if (k == 0) {
        *mean = *sd = NAN;
        return;
    }
    m /= (double)k;
    double q = 0.0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(v[i]))
            q += (v[i] - m) * (v[i] - m);
    *mean = m;
    *sd = k > 1 ? sqrt(q / (double)(k - 1)) : NAN;
}

typedef double (*stride_getter)(const gait_dyn_stride_summary *s, int side, int joint);

static double g_j2(const gait_dyn_stride_summary *s, int sd, int j) { return s->joint[sd][j].crit.J2; }
static double g_j3(const gait_dyn_stride_summary *s, int sd, int j) { return s->joint[sd][j].crit.J3; }
static double g_j4(const gait_dyn_stride_summary *s, int sd, int j) { return s->joint[sd][j].crit.J4; }
static double g_pmax(const gait_dyn_stride_summary *s, int sd, int j) { return s->joint[sd][j].peak_max; }
static double g_pmin(const gait_dyn_stride_summary *s, int sd, int j) { return s->joint[sd][j].peak_min; }
static double g_wpos(const gait_dyn_stride_summary *s, int sd, int j) { return s->joint[sd][j].work_pos; }
static double g_wneg(const gait_dyn_stride_summary *s, int sd, int j) { return s->joint[sd][j].work_neg; }
static double g_tj2(const gait_dyn_stride_summary *s, int sd, int j) { (void)sd; (void)j; return s->total.J2; }
static double g_tj3(const gait_dyn_stride_summary *s, int sd, int j) { (void)sd; (void)j; return s->total.J3; }
static double g_tj4(const gait_dyn_stride_summary *s, int sd, int j) { (void)sd; (void)j; return s->total.J4; }
static double g_loss(const gait_dyn_stride_summary *s, int sd, int j) { (void)sd; (void)j; return s->com.loss_lower_limit; }
static double g_kin(const gait_dyn_stride_summary *s, int sd, int j) { (void)sd; (void)j; return s->com.kinetic_pos; }
static double g_pot(const gait_dyn_stride_summary *s, int sd, int j) { (void)sd; (void)j; return s->com.potential_neg; }
static double g_cwp(const gait_dyn_stride_summary *s, int sd, int j) { (void)sd; (void)j; return s->com.work_pos; }
static double g_cwn(const gait_dyn_stride_summary *s, int sd, int j) { (void)sd; (void)j; return s->com.work_neg; }
static double g_yex(const gait_dyn_stride_summary *s, int sd, int j) { (void)sd; (void)j; return s->com.y_excursion; }
static double g_T(const gait_dyn_stride_summary *s, int sd, int j) { (void)sd; (void)j; return s->T; }

int gait_dyn_compare(const gait_dyn_stride_summary *a, size_t na,
                     const gait_dyn_stride_summary *b, size_t nb, gait_dyn_compare_row *rows,
                     size_t cap, size_t *n_rows, gait_error *err)
{
    if (!a || !b || !n_rows || (!rows && cap) || na == 0 || nb == 0)
        return gait_error_set(err, GAIT_EINVAL, "compare: NULL argument or no stride (%zu, %zu)",
                              na, nb);
    static const struct {
        const char *name, *unit;
        stride_getter get;
        int per_joint;
    } defs[] = {
        { "J2", "N m s", g_j2, 1 },        { "J3", "s^2", g_j3, 1 },
        { "J4", "N m s^2", g_j4, 1 },      { "peak_max", "N m", g_pmax, 1 },
        { "peak_min", "N m", g_pmin, 1 },  { "work_pos", "J", g_wpos, 1 },
        { "work_neg", "J", g_wneg, 1 },    { "J2 total", "N m s", g_tj2, 0 },
        { "J3 total", "s^2", g_tj3, 0 },   { "J4 total", "N m s^2", g_tj4, 0 },
        { "loss_lower_limit", "J", g_loss, 0 }, { "com kinetic_pos", "J", g_kin, 0 },
        { "com potential_neg", "J", g_pot, 0 }, { "com work_pos", "J", g_cwp, 0 },
        { "com work_neg", "J", g_cwn, 0 }, { "com y_excursion", "m", g_yex, 0 },
        { "stride_time", "s", g_T, 0 },
    };
    size_t nmax = na > nb ? na : nb;
    double *va = malloc(2 * nmax * sizeof *va);
    if (!va)
        return gait_error_set(err, GAIT_ENOMEM, "compare: no memory");
    double *vb = va + nmax;
    size_t k = 0;
    /* pass 0 counts the rows (nothing is written when they do not fit),
     * pass 1 writes them */
    for (int pass = 0; pass < 2; pass++) {
        if (pass == 1) {
            if (k > cap) {
                free(va);
                return gait_error_set(err, GAIT_ERANGE, "compare: %zu rows, room for %zu", k, cap);
            }
            k = 0;
        }
        for (size_t d = 0; d < sizeof defs / sizeof defs[0]; d++) {
            int nsd = defs[d].per_joint ? 2 : 1, nj = defs[d].per_joint ? GAIT_DYN_MAX_JOINTS : 1;
            for (int sd = 0; sd < nsd; sd++)
                for (int j = 0; j < nj; j++) {
                    for (size_t i = 0; i < na; i++)
                        va[i] = defs[d].get(&a[i], sd, j);
                    for (size_t i = 0; i < nb; i++)
                        vb[i] = defs[d].get(&b[i], sd, j);
                    gait_dyn_compare_row row;
                    memset(&row, 0, sizeof row);
                    mean_sd(va, na, &row.mean[0], &row.sd[0], &row.n[0]);
                    mean_sd(vb, nb, &row.mean[1], &row.sd[1], &row.n[1]);
                    if (row.n[0] == 0 && row.n[1] == 0)
                        continue; /* joint absent in both */
                    if (defs[d].per_joint)
                        snprintf(row.name, sizeof row.name, "%s %s_%c", defs[d].name,
                                 gait_dyn_joint_name(j), sd ? 'r' : 'l');
                    else
                        snprintf(row.name, sizeof row.name, "%s", defs[d].name);
                    row.unit = defs[d].unit;
                    row.diff = row.mean[1] - row.mean[0];
                    /* Welch: t = (m1 - m0) / sqrt(s0^2/n0 + s1^2/n1), df by Welch-Satterthwaite */
                    row.welch_t = row.welch_df = NAN;
                    if (row.n[0] > 1 && row.n[1] > 1) {
                        double q0 = row.sd[0] * row.sd[0] / (double)row.n[0];
                        double q1 = row.sd[1] * row.sd[1] / (double)row.n[1];
                        if (q0 + q1 > 0.0) {
                            row.welch_t = row.diff / sqrt(q0 + q1);
                            row.welch_df = (q0 + q1) * (q0 + q1) /
                                           (q0 * q0 / (double)(row.n[0] - 1) +
                                            q1 * q1 / (double)(row.n[1] - 1));
                        }
                    }
                    if (pass == 1)
                        rows[k] = row;
                    k++;
                }
        }
    }
    free(va);
    *n_rows = k;
    return GAIT_OK;
}
