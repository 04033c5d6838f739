/* Sagittal inverse dynamics of a trial: segment kinematics from joint
 * trajectories, ground reaction forces from plates (or estimated), bottom-up
 * Newton-Euler per leg, the trunk from the hips. See gait/invdyn.h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/invdyn.h"
#include "gait/kin.h"
#include "dyn/dyn_internal.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

const char *gait_dyn_joint_name(int joint)
{
    static const char *const names[GAIT_DYN_MAX_JOINTS] = { "hip", "knee", "ankle", "mtp" };
    return joint >= 0 && joint < GAIT_DYN_MAX_JOINTS ? names[joint] : "?";
}

int gait_dyn_clinical_sign(int joint)
{
    /* Seen from the right with x forward: a hip extensor turns the thigh
     * backwards (clockwise), a knee extensor swings the shank forward
     * (counter-clockwise), a plantarflexor drops the toes (clockwise). */
    return joint == GAIT_DYN_KNEE ? 1 : -1;
}

void gait_dyn_options_default(gait_dyn_options *o)
{
    if (!o)
        return;
    o->kin_cutoff_hz = 6.0;
    o->force_cutoff_hz = NAN;
    o->contact_threshold_n = 20.0;
    o->contact_max_dist_m = 0.25;
    o->estimate_forces = 1;
    o->cop_on_foot = 1;
}

static int seg_ok(const gait_dyn_segment *s, int need_mass)
{
    if (!isfinite(s->mass) || !isfinite(s->com_long) || !isfinite(s->com_perp) ||
        !isfinite(s->inertia))
        return 0;
    if (s->inertia < 0.0 || s->mass < 0.0)
        return 0;
    return need_mass ? s->mass > 0.0 : 1;
}

int gait_dyn_segment_join(const gait_dyn_segment *a, double la, const gait_dyn_segment *b,
                          double lb, gait_dyn_segment *out, gait_error *err)
{
    if (!a || !b || !out)
        return gait_error_set(err, GAIT_EINVAL, "segment join: NULL argument");
    if (!(a->mass > 0.0) || !(b->mass > 0.0) || !(la > 0.0) || !(lb > 0.0) || !isfinite(a->mass + b->mass) ||
        !isfinite(la + lb) || !isfinite(a->com_long + a->com_perp + a->inertia) ||
        !isfinite(b->com_long + b->com_perp + b->inertia))
        return gait_error_set(err, GAIT_EINVAL,
                              "segment join: masses %g, %g kg and lengths %g, %g m (all > 0 and finite)",
                              a->mass, b->mass, la, lb);
    double m = a->mass + b->mass, L = la + lb;
    double xa = a->com_long * la, xb = la + b->com_long * lb, xc = (a->mass * xa + b->mass * xb) / m;
    double ya = a->com_perp * la, yb = b->com_perp * lb, yc = (a->mass * ya + b->mass * yb) / m;
    gait_dyn_segment o;
    o.mass = m;
    o.com_long = xc / L;
    o.com_perp = yc / L;
    o.inertia = a->inertia + a->mass * ((xa - xc) * (xa - xc) + (ya - yc) * (ya - yc)) + b->inertia +
                b->mass * ((xb - xc) * (xb - xc) + (yb - yc) * (yb - yc));
    *out = o;
    return GAIT_OK;
}

int gait_dyn_body_check(const gait_dyn_body *b, gait_error *err)
{
    if (!b)
        return gait_error_set(err, GAIT_EINVAL, "dyn body: NULL");
    if (b->n_links < 2 || b->n_links > GAIT_DYN_MAX_LINKS)
        return gait_error_set(err, GAIT_EINVAL, "dyn body: %zu links per leg (2 to %d)",
                              b->n_links, GAIT_DYN_MAX_LINKS);
    if (!isfinite(b->gravity) || b->gravity < 0.0)
        return gait_error_set(err, GAIT_EINVAL, "dyn body: gravity %g", b->gravity);
    double sum = 0.0;
    for (int s = 0; s < 2; s++)
        for (size_t i = 0; i < b->n_links; i++) {
            if (!seg_ok(&b->leg[s][i], 1))
                return gait_error_set(err, GAIT_EINVAL,
                                      "dyn body: %s leg link %zu: mass %g, com %g/%g, inertia %g"
                                      " (need mass > 0, inertia >= 0, finite)",
                                      s ? "right" : "left", i, b->leg[s][i].mass,
                                      b->leg[s][i].com_long, b->leg[s][i].com_perp,
                                      b->leg[s][i].inertia);
            sum += b->leg[s][i].mass;
        }
    if (!seg_ok(&b->trunk, 0))
        return gait_error_set(err, GAIT_EINVAL, "dyn body: trunk parameters invalid");
    sum += b->trunk.mass;
    if (!isfinite(b->mass) || !(b->mass > 0.0))
        return gait_error_set(err, GAIT_EINVAL, "dyn body: body mass %g kg", b->mass);
    if (b->trunk.mass > 0.0 && b->mass < 0.999 * sum)
        return gait_error_set(err, GAIT_EINVAL,
                              "dyn body: body mass %g kg below the sum of the segments %g kg",
                              b->mass, sum);
    return GAIT_OK;
}

int gait_dyn_motion_alloc(gait_dyn_motion *m, size_t n_frames, double rate_hz, size_t n_links,
                          int with_trunk, int with_heel, int with_contact, gait_error *err)
{
    if (!m || n_frames == 0 || !(rate_hz > 0.0) || !isfinite(rate_hz) || n_links < 2 ||
        n_links > GAIT_DYN_MAX_LINKS)
        return gait_error_set(err, GAIT_EINVAL,
                              "dyn motion: %zu frames at %g Hz with %zu links", n_frames,
                              rate_hz, n_links);
    if (n_frames > GAIT_TRIAL_MAX_FRAMES)
        return gait_error_set(err, GAIT_ERANGE, "dyn motion: %zu frames (max %u)", n_frames,
                              GAIT_TRIAL_MAX_FRAMES);
    size_t nl = n_frames * 2 * GAIT_DYN_LEG_POINTS * 2;
    double *leg = malloc(nl * sizeof *leg);
    double *trunk = with_trunk ? malloc(n_frames * 2 * sizeof *trunk) : NULL;
    double *heel = with_heel ? malloc(n_frames * 4 * sizeof *heel) : NULL;
    unsigned char *contact = with_contact ? calloc(n_frames * 2, 1) : NULL;
    if (!leg || (with_trunk && !trunk) || (with_heel && !heel) || (with_contact && !contact)) {
        free(leg);
        free(trunk);
        free(heel);
        free(contact);
        return gait_error_set(err, GAIT_ENOMEM, "dyn motion: no memory for %zu frames",
                              n_frames);
    }
    for (size_t i = 0; i < nl; i++)
        leg[i] = NAN;
    for (size_t i = 0; trunk && i < n_frames * 2; i++)
        trunk[i] = NAN;
    for (size_t i = 0; heel && i < n_frames * 4; i++)
        heel[i] = NAN;
    memset(m, 0, sizeof *m);
    m->n_frames = n_frames;
    m->rate_hz = rate_hz;
    m->n_links = n_links;
    m->legs = 3u;
    m->leg_xy = leg;
    m->trunk_xy = trunk;
    m->heel_xy = heel;
    m->contact = contact;
    return GAIT_OK;
}

void gait_dyn_motion_release(gait_dyn_motion *m)
{
    if (!m)
        return;
    free(m->leg_xy);
    free(m->trunk_xy);
    free(m->heel_xy);
    free(m->contact);
    free(m->pelvis_axis_xy);
    memset(m, 0, sizeof *m);
}

/* The arrays of a result (dyn_alloc's), not the result itself. */
static void result_arrays_free(gait_dyn_result *r)
{
    free(r->moment);
    free(r->moment_raw);
    free(r->power);
    free(r->omega);
    free(r->reaction);
    free(r->grf);
    free(r->source);
    free(r->no_force);
    free(r->cop_clamped);
    free(r->cop_excess);
    free(r->flags);
    free(r->com);
    free(r->com_acc);
    free(r->residual);
}

void gait_dyn_result_free(gait_dyn_result *r)
{
    if (!r)
        return;
    result_arrays_free(r);
    free(r);
}

/* ------------------------------------------------------------------------
 * The Newton-Euler kernel
 * ------------------------------------------------------------------------ */

static double cross2(const double a[2], const double b[2])
{
    return a[0] * b[1] - a[1] * b[0];
}

void dyn_link_com(const gait_dyn_segment *s, const double p[2], const double d[2], double c[2])
{
    double v[2] = { d[0] - p[0], d[1] - p[1] };
    /* c = p + l v + q perp(v), perp(v) = (-v_y, v_x): +90 degrees */
    c[0] = p[0] + s->com_long * v[0] - s->com_perp * v[1];
    c[1] = p[1] + s->com_long * v[1] + s->com_perp * v[0];
}

/* Hand-written on purpose: a 2D recursion over at most five links, run for
 * every frame and side, allocation-free (a library call would cost more
 * than the arithmetic). */
int gait_dyn_chain(const gait_dyn_segment *seg, const gait_dyn_link_state *st, size_t n,
                   double gravity, const double ext[3], size_t ext_link, double *moment,
                   double (*force)[2], gait_error *err)
{
    if (!seg || !st || !moment || n == 0 || n > GAIT_DYN_MAX_LINKS + 1)
        return gait_error_set(err, GAIT_EINVAL, "dyn chain: NULL argument or %zu links", n);
    if (ext && ext_link >= n)
        return gait_error_set(err, GAIT_EINVAL, "dyn chain: external force on link %zu of %zu",
                              ext_link, n);
    double Fp[GAIT_DYN_MAX_LINKS + 1][2], Mp[GAIT_DYN_MAX_LINKS + 1];
    double Fd[2] = { 0.0, 0.0 }, Md = 0.0; /* load on link i at its distal point */
    for (size_t k = n; k-- > 0;) {
        const gait_dyn_link_state *s = &st[k];
        const gait_dyn_segment *p = &seg[k];
        double c[2];
        dyn_link_com(p, s->prox, s->dist, c);
        double Fe[2] = { 0.0, 0.0 }, Me = 0.0;
        if (ext && ext_link == k) {
            Fe[0] = ext[0];
            Fe[1] = ext[1];
            /* moment about c of a load given by its moment about the origin */
            Me = ext[2] - cross2(c, Fe);
        }
        /* m a_c = F_p + F_d + F_e + m g */
        double F[2] = { p->mass * s->com_acc[0] - Fd[0] - Fe[0],
                        p->mass * (s->com_acc[1] + gravity) - Fd[1] - Fe[1] };
        /* I alpha = M_p + M_d + (p - c) x F_p + (d - c) x F_d + M_e(c) */
        double rp[2] = { s->prox[0] - c[0], s->prox[1] - c[1] };
        double rd[2] = { s->dist[0] - c[0], s->dist[1] - c[1] };
        double M = p->inertia * s->alpha - Md - cross2(rp, F) - cross2(rd, Fd) - Me;
        if (!isfinite(M) || !isfinite(F[0]) || !isfinite(F[1]))
            return gait_error_set(err, GAIT_ENONFINITE, "dyn chain: link %zu: non-finite load", k);
        Fp[k][0] = F[0];
        Fp[k][1] = F[1];
        Mp[k] = M;
        /* the proximal neighbour feels the opposite load at its distal point */
        Fd[0] = -F[0];
        Fd[1] = -F[1];
        Md = -M;
    }
    for (size_t k = 0; k < n; k++) {
        moment[k] = Mp[k];
        if (force) {
            force[k][0] = Fp[k][0];
            force[k][1] = Fp[k][1];
        }
    }
    return GAIT_OK;
}

/* ------------------------------------------------------------------------
 * Trial pipeline
 * ------------------------------------------------------------------------ */

/* Proximal and distal point of link i of a leg with n links. */
void dyn_link_points(size_t n, size_t i, int *p, int *d)
{
    static const int prox[GAIT_DYN_MAX_LINKS] = { GAIT_DYN_PT_HIP, GAIT_DYN_PT_KNEE,
                                                  GAIT_DYN_PT_ANKLE, GAIT_DYN_PT_MTP };
    *p = prox[i];
    if (i + 1 < n)
        *d = prox[i + 1];
    else
        *d = (n == 2) ? GAIT_DYN_PT_ANKLE : GAIT_DYN_PT_TOE;
}

#define LP(f, s, pt, k) (((((f) * 2 + (s)) * GAIT_DYN_LEG_POINTS) + (pt)) * 2 + (k))
#define FSJ(f, s, j) ((((f) * 2) + (s)) * GAIT_DYN_MAX_JOINTS + (j))

/* Workspace of one solve: every array sized once. */
typedef struct dyn_ws {
    size_t n;
    double *pts;     /* filtered leg points, like motion->leg_xy */
    double *trunk;   /* filtered trunk top [f][2] */
    double *pel;     /* filtered pelvis axis top [f][2] (its angles in slot side 1 of the trunk link), or NULL */
    unsigned char *valid; /* [f] all needed points finite */
    unsigned char *valid_ref; /* [f] valid and the pelvis axis finite, or NULL */
    /* segment kinematics: [f][s][link] (link GAIT_DYN_MAX_LINKS = trunk, side 0) */
    double *theta, *omega, *alpha;
    double *com;     /* [f][s][link][2] */
    double *acc;     /* [f][s][link][2] */
    double *series;  /* n doubles */
    double *work;    /* filtfilt work */
    /* plates resampled to frames: [plate][f][4]: Fx, Fy, M0, COP x (sagittal) */
    double *plate;
    unsigned char *loaded; /* [plate][f] */
    double *ext;     /* [f][3] whole-body external load */
} dyn_ws;

#define NLK (GAIT_DYN_MAX_LINKS + 1)
#define SK(f, s, l) ((((f) * 2) + (s)) * NLK + (l))

static void ws_free(dyn_ws *w)
{
    free(w->pts);
    free(w->trunk);
    free(w->pel);
    free(w->valid);
    free(w->valid_ref);
    free(w->theta);
    free(w->omega);
    free(w->alpha);
    free(w->com);
    free(w->acc);
    free(w->series);
    free(w->work);
    free(w->plate);
    free(w->loaded);
    free(w->ext);
}

/* Central differences inside runs of valid frames: second order inside,
 * one-sided second order at the run ends. x[i * stride]. */
static void diff_run(const double *x, size_t stride, size_t a, size_t b, double dt, double *v,
                     double *acc, size_t ostride)
{
    size_t m = b - a;
    for (size_t i = a; i < b; i++) {
        double vi, ai;
        if (i > a && i + 1 < b) {
            double xm = x[(i - 1) * stride], x0 = x[i * stride], xp = x[(i + 1) * stride];
            vi = (xp - xm) / (2.0 * dt);
            ai = (xp - 2.0 * x0 + xm) / (dt * dt);
        } else if (i == a) {
            double x0 = x[i * stride], x1 = x[(i + 1) * stride], x2 = x[(i + 2) * stride];
            double x3 = m > 3 ? x[(i + 3) * stride] : 3.0 * x2 - 3.0 * x1 + x0;
            vi = (-3.0 * x0 + 4.0 * x1 - x2) / (2.0 * dt);
            ai = (2.0 * x0 - 5.0 * x1 + 4.0 * x2 - x3) / (dt * dt);
        } else {
            double x0 = x[i * stride], x1 = x[(i - 1) * stride], x2 = x[(i - 2) * stride];
            double x3 = m > 3 ? x[(i - 3) * stride] : 3.0 * x2 - 3.0 * x1 + x0;
            vi = (3.0 * x0 - 4.0 * x1 + x2) / (2.0 * dt);
            ai = (2.0 * x0 - 5.0 * x1 + 4.0 * x2 - x3) / (dt * dt);
        }
        if (v)
            v[i * ostride] = vi;
        if (acc)
            acc[i * ostride] = ai;
    }
}

/* Link l of side s over frames [a, b): its angle unwrapped within the run
 * (so that differences are smooth), then omega and alpha. */
static void angle_rates(dyn_ws *w, int s, size_t l, size_t a, size_t b, double dt)
{
    for (size_t f = a + 1; f < b; f++) {
        double d = w->theta[SK(f, s, l)] - w->theta[SK(f - 1, s, l)];
        w->theta[SK(f, s, l)] -= 2.0 * M_PI * floor(d / (2.0 * M_PI) + 0.5);
    }
    diff_run(&w->theta[SK(0, s, l)], 2 * NLK, a, b, dt, &w->omega[SK(0, s, l)],
             &w->alpha[SK(0, s, l)], 2 * NLK);
}

static int leg_present(const gait_dyn_motion *m, int s)
{
    return (m->legs >> s) & 1u;
}

/* The plate samples [*k0, *k1) of the frame interval around time tf
 * (frame period dt): the samples a frame's mean takes. */
static void frame_samples(const gait_trial *t, double tf, double dt, long *k0, long *k1)
{
    double pr = gait_trial_plate_rate(t), t0 = gait_trial_start_time(t);
    double lo = (tf - 0.5 * dt - t0) * pr, hi = (tf + 0.5 * dt - t0) * pr;
    *k0 = (long)ceil(lo);
    *k1 = (long)ceil(hi);
    if (*k1 <= *k0)
        *k1 = *k0 + 1;
}

/* Sample k of a plate, or NULL outside the recording or without a centre
 * of pressure (below the plate's own threshold). */
static const gait_force_sample *plate_sample(const gait_force_sample *fs, size_t ns, long k)
{
    if (k < 0 || (size_t)k >= ns)
        return NULL;
    const gait_force_sample *q = &fs[k];
    if (!isfinite(q->force[0]) || !isfinite(q->force[1]) || !isfinite(q->force[2]) ||
        !isfinite(q->cop[0]) || !isfinite(q->cop[1]) || !isfinite(q->cop[2]))
        return NULL;
    return q;
}

/* Resample plate p of t to the motion's frames in the sagittal plane: mean
 * force and mean moment about the sagittal origin over each frame interval
 * (which is the moment-weighted mean centre of pressure). */
static void resample_plate(const gait_trial *t, size_t p, const gait_dyn_motion *m,
                           const gait_dyn_plane *pl, double *out)
{
    const gait_force_sample *fs = gait_trial_plate_const(t, p);
    size_t ns = gait_trial_plate_samples(t);
    double dt = 1.0 / m->rate_hz;
    const int per_frame = pl->frames && pl->n_frames == m->n_frames;
    for (size_t f = 0; f < m->n_frames; f++) {
        /* the joints' projection of this frame (gait_dyn_plane):
         *   x = p . fw + xs, lat = fw x up, and about the sagittal origin
         *   M0 = (r x F + T n) . lat + xs F_y */
        const double *fw = per_frame ? pl->frames + 4 * f : pl->forward;
        const double xs = per_frame ? pl->frames[4 * f + 3] : 0.0;
        double lat[3] = { fw[1] * pl->up[2] - fw[2] * pl->up[1], fw[2] * pl->up[0] - fw[0] * pl->up[2],
                          fw[0] * pl->up[1] - fw[1] * pl->up[0] };
        long k0, k1;
        frame_samples(t, m->start_time_s + (double)f * dt, dt, &k0, &k1);
        double sfx = 0.0, sfy = 0.0, sm = 0.0, sw = 0.0, scx = 0.0;
        long cnt = 0;
        for (long k = k0; k < k1; k++) {
            cnt++;
            const gait_force_sample *q = plate_sample(fs, ns, k);
            if (!q)
                continue;
            double F[3] = { q->force[0], q->force[1], q->force[2] };
            double r[3];
            for (int i = 0; i < 3; i++)
                r[i] = q->cop[i] - pl->floor_up * pl->up[i];
            double M[3] = { r[1] * F[2] - r[2] * F[1], r[2] * F[0] - r[0] * F[2],
                            r[0] * F[1] - r[1] * F[0] };
            double fm = isfinite(q->free_moment) ? q->free_moment : 0.0;
            double fx = 0.0, fy = 0.0, m0 = 0.0, cx = 0.0;
            for (int i = 0; i < 3; i++) {
                fx += F[i] * fw[i];
                fy += F[i] * pl->up[i];
                /* (r x F + T n) . (forward x up) = r_x F_y - r_y F_x (+ T n . lat) */
                m0 += (M[i] + fm * pl->up[i]) * lat[i];
                cx += q->cop[i] * fw[i];
            }
            m0 += xs * fy;
            cx += xs;
            sfx += fx;
            sfy += fy;
            sm += m0;
            double w = fabs(fy);
            scx += w * cx;
            sw += w;
        }
        double inv = cnt > 0 ? 1.0 / (double)cnt : 0.0;
        out[f * 4 + 0] = sfx * inv;
        out[f * 4 + 1] = sfy * inv;
        out[f * 4 + 2] = sm * inv;
        out[f * 4 + 3] = sw > 0.0 ? scx / sw : NAN;
    }
}

/* How far the foot of side s at frame f is from a centre of pressure at x
 * on the floor: the horizontal gap between x and the foot's extent (heel,
 * ankle, toe) plus the height of its lowest point, so that a foot standing
 * over the point scores its marker height and a swing foot passing over it
 * scores its clearance on top. */
static double foot_dist(const gait_dyn_motion *m, const dyn_ws *w, size_t f, int s,
                        double copx)
{
    int tip = m->n_links == 2 ? GAIT_DYN_PT_ANKLE : GAIT_DYN_PT_TOE;
    const double *an = &w->pts[LP(f, s, GAIT_DYN_PT_ANKLE, 0)];
    const double *to = &w->pts[LP(f, s, tip, 0)];
    double lo = fmin(an[0], to[0]), hi = fmax(an[0], to[0]), low = fmin(an[1], to[1]);
    if (m->heel_xy) {
        const double *he = &m->heel_xy[(f * 2 + (size_t)s) * 2];
        if (isfinite(he[0]) && isfinite(he[1])) {
            lo = fmin(lo, he[0]);
            hi = fmax(hi, he[0]);
            low = fmin(low, he[1]);
        }
    }
    double gap = copx < lo ? lo - copx : copx > hi ? copx - hi : 0.0;
    double d = gap + fmax(low, 0.0);
    return isfinite(d) ? d : INFINITY;
}

/* The next run of set flags at or after frame a: its first frame (n when
 * none), *b one past its last. */
static size_t next_run(const unsigned char *v, size_t n, size_t a, size_t *b)
{
    while (a < n && !v[a])
        a++;
    *b = a;
    while (*b < n && v[*b])
        (*b)++;
    return a;
}

static int filter_runs(double *x, size_t n, size_t stride, const unsigned char *valid,
                       double fc, double rate, double *work, gait_error *err)
{
    if (!(fc > 0.0))
        return GAIT_OK;
    size_t a = 0;
    while (a < n) {
        size_t b;
        a = next_run(valid, n, a, &b);
        if (b - a >= 4) {
            int rc = gait_filtfilt(x + a * stride, b - a, stride, fc, rate, work, err);
            if (rc)
                return rc;
        }
        a = b;
    }
    return GAIT_OK;
}

static int point_used(size_t nlk, int p)
{
    if (p == GAIT_DYN_PT_MTP)
        return nlk == 4;
    if (p == GAIT_DYN_PT_TOE)
        return nlk >= 3;
    return 1;
}

/* Bottom of the trunk: the midpoint of the hips (or the one hip). */
static void trunk_base(const gait_dyn_motion *m, const double *pts, size_t f, double base[2])
{
    if ((m->legs & 3u) == 3u) {
        base[0] = 0.5 * (pts[LP(f, 0, GAIT_DYN_PT_HIP, 0)] + pts[LP(f, 1, GAIT_DYN_PT_HIP, 0)]);
        base[1] = 0.5 * (pts[LP(f, 0, GAIT_DYN_PT_HIP, 1)] + pts[LP(f, 1, GAIT_DYN_PT_HIP, 1)]);
    } else {
        int s = (m->legs & 1u) ? 0 : 1;
        base[0] = pts[LP(f, s, GAIT_DYN_PT_HIP, 0)];
        base[1] = pts[LP(f, s, GAIT_DYN_PT_HIP, 1)];
    }
}

/* Whole-body centre of mass (needs the trunk and both legs) and the total
 * external load the motion requires, from Newton and Euler for the whole
 * body about the origin:
 *   F_ext = sum m_i (a_i - g),  M0_ext = sum [I_i alpha_i + c_i x m_i (a_i - g)]
 * with g = (0, -g). ext gets [f][3] (NaN where unknown). */
static void whole_body(const gait_dyn_body *body, const gait_dyn_motion *m, const dyn_ws *w,
                       int have_trunk, gait_dyn_result *r, double *ext)
{
    size_t n = m->n_frames;
    for (size_t f = 0; f < n; f++) {
        ext[f * 3] = ext[f * 3 + 1] = ext[f * 3 + 2] = NAN;
        if (!w->valid[f] || !have_trunk || (m->legs & 3u) != 3u)
            continue;
        double ms = 0.0, c[2] = { 0, 0 }, a[2] = { 0, 0 }, F[2] = { 0, 0 }, M0 = 0.0;
        for (int s = 0; s < 2; s++)
            for (size_t l = 0; l < NLK; l++) {
                const gait_dyn_segment *sg;
                if (l < body->n_links)
                    sg = &body->leg[s][l];
                else if (l == GAIT_DYN_MAX_LINKS && s == 0)
                    sg = &body->trunk;
                else
                    continue;
                const double *ci = &w->com[SK(f, s, l) * 2], *ai = &w->acc[SK(f, s, l) * 2];
                double fi[2] = { sg->mass * ai[0], sg->mass * (ai[1] + body->gravity) };
                ms += sg->mass;
                c[0] += sg->mass * ci[0];
                c[1] += sg->mass * ci[1];
                a[0] += sg->mass * ai[0];
                a[1] += sg->mass * ai[1];
                F[0] += fi[0];
                F[1] += fi[1];
                M0 += sg->inertia * w->alpha[SK(f, s, l)] + cross2(ci, fi);
            }
        r->com[f * 2] = c[0] / ms;
        r->com[f * 2 + 1] = c[1] / ms;
        r->com_acc[f * 2] = a[0] / ms;
        r->com_acc[f * 2 + 1] = a[1] / ms;
        ext[f * 3] = F[0];
        ext[f * 3 + 1] = F[1];
        ext[f * 3 + 2] = M0;
    }
}

/* Frames since the current contact of side s began (contact[f][s] = 1). */
static size_t contact_start(const gait_dyn_motion *m, size_t f, int s)
{
    size_t a = f;
    while (a > 0 && m->contact[(a - 1) * 2 + (size_t)s])
        a--;
    return a;
}

/* The middle of the foot of side s at frame f along the progression,
 * x = (x_ankle + x_tip) / 2 (tip: the toe, the ankle for a 2-link leg):
 * the point the double-support split keeps each centre of pressure near. */
static double foot_mid(const gait_dyn_motion *m, const dyn_ws *w, size_t f, int s)
{
    int tip = m->n_links == 2 ? GAIT_DYN_PT_ANKLE : GAIT_DYN_PT_TOE;
    return 0.5 * (w->pts[LP(f, s, GAIT_DYN_PT_ANKLE, 0)] + w->pts[LP(f, s, tip, 0)]);
}

/* The trailing foot of the double support at frame f, which began at
 * frame a (the later of the two contacts' starts a0, a1): the foot whose
 * contact began first. When both began on the same frame (in practice
 * the record's first: a stride record starts at its own foot's strike,
 * the other foot down since before it, and contact_start stops at 0 for
 * both), the foot further back along the progression at a: at a heel
 * strike the striking foot is the one ahead. */
static int trailing_foot(const gait_dyn_motion *m, const dyn_ws *w, size_t f, size_t a,
                         size_t a0, size_t a1)
{
    if (a0 != a1)
        return a0 < a1 ? 0 : 1;
    size_t fa = w->valid[a] ? a : f;
    return foot_mid(m, w, fa, 0) <= foot_mid(m, w, fa, 1) ? 0 : 1;
}

/* The foot's extent on the floor along the progression, which an
 * estimated centre of pressure must not leave, from the points the motion
 * has (ankle, toe, heel when given) with margins for what they do not
 * mark; an adult foot is l_f ~ 0.27 m long (0.152 of stature), its ankle
 * centre ~0.22 l_f from the heel's back:
 *   lo = min(x_ankle - 0.09, x_heel - 0.02, x_toe),
 *   hi = max(x_ankle + 0.18, x_toe + 0.05, x_heel).
 * Behind: the heel's back (a shoe's) 0.06-0.08 m behind the ankle centre,
 * plus 0.01-0.03 m for the joint centre's error; a heel marker sits on it
 * (the centre of pressure at most 0.02 m behind it). Ahead: the centre of
 * pressure leaves the foot under the hallux's pad, at ~0.9 l_f, 0.18 m
 * ahead of the ankle, and at most ~0.05 m ahead of a toe marker (on the
 * metatarsal heads or the shoe's tip); the ankle's term holds when the
 * toe point is nearer the ankle (a Kinect's foot joint, ~0.09 m ahead of
 * it) or absent (a 2-link leg, tip = ankle). Checked on subject01's
 * plates (181 foot-frames over 100 N): the measured centre of pressure
 * between 0.069 m behind and 0.121 m ahead of the ankle, 0.005 m or more
 * ahead of the heel marker, at most 0.017 m ahead of the toe marker. A
 * loose bound on purpose: it catches the whole-body estimate's gross
 * errors (its moment carries every segment's second derivatives), it does
 * not model the roll-over. */
#define COP_BACK_ANKLE 0.09
#define COP_BACK_HEEL 0.02
#define COP_FRONT_ANKLE 0.18
#define COP_FRONT_TOE 0.05

static void foot_extent(const gait_dyn_motion *m, const dyn_ws *w, size_t f, int s, double *lo,
                        double *hi)
{
    int tip = m->n_links == 2 ? GAIT_DYN_PT_ANKLE : GAIT_DYN_PT_TOE;
    double xa = w->pts[LP(f, s, GAIT_DYN_PT_ANKLE, 0)], xt = w->pts[LP(f, s, tip, 0)];
    double l = fmin(xa - COP_BACK_ANKLE, xt), h = fmax(xa + COP_FRONT_ANKLE, xt + COP_FRONT_TOE);
    if (m->heel_xy) {
        double xh = m->heel_xy[(f * 2 + (size_t)s) * 2];
        if (isfinite(xh)) {
            l = fmin(l, xh - COP_BACK_HEEL);
            h = fmax(h, xh);
        }
    }
    *lo = l;
    *hi = h;
}

static double clampd(double x, double lo, double hi)
{
    return x < lo ? lo : x > hi ? hi : x;
}

/* Centres of pressure x_i (on the floor, y = 0) of k = 1 or 2 estimated
 * feet with vertical forces F_i that make the moment M about the origin
 * the whole-body dynamics ask of them, each nearest its foot's middle xm_i
 * and within its extent [lo_i, hi_i]:
 *   min sum (x_i - xm_i)^2  s.t.  sum F_i x_i = M,  lo_i <= x_i <= hi_i.
 * Without the bounds x_i = xm_i + lam F_i, lam = (M - sum F_i xm_i) /
 * sum F_i^2 (the split the estimate has always made, kept as it is when it
 * stays on the feet). With them (KKT) x_i(lam) = clamp(xm_i + lam F_i),
 * and g(lam) = sum F_i x_i(lam) is continuous, piecewise linear and
 * non-decreasing (slope sum F_i^2 over the feet not at a bound), its
 * breakpoints where a foot reaches a bound: lam solves g(lam) = M on the
 * segment that brackets M, or, M beyond g's range (no placement on the
 * feet makes it), the nearest end, every foot at a bound. Returns the
 * excess M - sum F_i x_i (0 when the feet make M), the moment the ground
 * cannot give, which the trunk residual then carries; at[i] = 1 for a
 * foot at a bound. */
static double cop_place(int k, const double *F, const double *xm, const double *lo,
                        const double *hi, double M, double *x, unsigned char *at)
{
    double sf2 = 0.0, sm = 0.0;
    for (int i = 0; i < k; i++) {
        sf2 += F[i] * F[i];
        sm += F[i] * xm[i];
    }
    double lam = sf2 > 1e-9 ? (M - sm) / sf2 : 0.0;
    int inside = 1;
    for (int i = 0; i < k; i++) {
        x[i] = xm[i] + lam * F[i];
        at[i] = 0;
        inside &= x[i] >= lo[i] && x[i] <= hi[i];
    }
    if (inside)
        return sf2 > 1e-9 ? 0.0 : M - sm;
    /* breakpoints (at most 2 k), sorted by insertion */
    double bp[4];
    int nb = 0;
    for (int i = 0; i < k; i++) {
        if (F[i] == 0.0)
            continue;
        double e[2] = { (lo[i] - xm[i]) / F[i], (hi[i] - xm[i]) / F[i] };
        for (int q = 0; q < 2; q++) {
            int j = nb++;
            while (j > 0 && bp[j - 1] > e[q]) {
                bp[j] = bp[j - 1];
                j--;
            }
            bp[j] = e[q];
        }
    }
    if (nb == 0) { /* no vertical force: no centre of pressure to place */
        for (int i = 0; i < k; i++)
            x[i] = clampd(xm[i], lo[i], hi[i]);
        return M;
    }
    double gb[4];
    for (int j = 0; j < nb; j++) {
        gb[j] = 0.0;
        for (int i = 0; i < k; i++)
            gb[j] += F[i] * clampd(xm[i] + bp[j] * F[i], lo[i], hi[i]);
    }
    if (M <= gb[0] || M >= gb[nb - 1]) {
        /* beyond what the feet can make: each at the bound nearest it (F_i
         * x_i at its largest when M is above, at its smallest below) */
        int up = M >= gb[nb - 1];
        double got = 0.0;
        for (int i = 0; i < k; i++) {
            at[i] = F[i] != 0.0;
            x[i] = !at[i] ? clampd(xm[i], lo[i], hi[i]) : (F[i] > 0.0) == up ? hi[i] : lo[i];
            got += F[i] * x[i];
        }
        return M - got;
    }
    int j = 0;
    while (j + 2 < nb && gb[j + 1] < M)
        j++;
    double dg = gb[j + 1] - gb[j];
    lam = dg > 0.0 ? bp[j] + (M - gb[j]) / dg * (bp[j + 1] - bp[j]) : bp[j];
    for (int i = 0; i < k; i++) {
        x[i] = clampd(xm[i] + lam * F[i], lo[i], hi[i]);
        at[i] = F[i] != 0.0 && (x[i] <= lo[i] || x[i] >= hi[i]);
    }
    /* on a bracketed segment the feet make M: the excess is rounding only */
    return 0.0;
}

/* Ground force where a foot is on the ground without a plate: the part of
 * the whole-body load the plates do not explain; with both feet unmeasured,
 * the vertical force split by a cosine weight from the trailing to the
 * leading foot over the double support, w_trail = (1 + cos(pi tau)) / 2,
 * the moment split so that each centre of pressure stays nearest its
 * foot's middle and on the foot (cop_place: the moment a centre of
 * pressure off the foot would need is left to the trunk residual, the
 * frame flagged), and the horizontal force along each centre of
 * pressure's line to the centre of mass (below). */
static void estimate_forces(const gait_dyn_motion *m, const dyn_ws *w, const double *ext,
                            int on_foot, gait_dyn_result *r)
{
    size_t n = m->n_frames;
    for (size_t f = 0; f < n; f++) {
        if (!w->valid[f] || !isfinite(ext[f * 3]))
            continue;
        int unm[2], nu = 0;
        double R[3] = { ext[f * 3], ext[f * 3 + 1], ext[f * 3 + 2] };
        for (int s = 0; s < 2; s++) {
            const double *g = &r->grf[(f * 2 + (size_t)s) * 3];
            if (r->source[f * 2 + (size_t)s] == GAIT_DYN_SRC_PLATE) {
                R[0] -= g[0];
                R[1] -= g[1];
                R[2] -= g[2];
            } else if (m->contact[f * 2 + (size_t)s]) {
                unm[nu++] = s;
            }
        }
        if (nu == 0)
            continue;
        double lo[2], hi[2], xr[2], cop[2], excess = 0.0;
        unsigned char at[2] = { 0, 0 };
        for (int k = 0; k < nu; k++) {
            if (on_foot) {
                foot_extent(m, w, f, unm[k], &lo[k], &hi[k]);
            } else {
                lo[k] = -INFINITY;
                hi[k] = INFINITY;
            }
            xr[k] = foot_mid(m, w, f, unm[k]);
        }
        if (nu == 1) {
            /* the one foot takes the rest of the load: its centre of
             * pressure x = M0 / F_y, held on the foot (M0 = x F_y); without
             * a vertical force none, the moment stays a couple */
            double *g = &r->grf[(f * 2 + (size_t)unm[0]) * 3];
            g[0] = R[0];
            g[1] = R[1];
            g[2] = R[2];
            double x = R[1] != 0.0 ? R[2] / R[1] : xr[0];
            if (!(x >= lo[0] && x <= hi[0])) {
                excess = cop_place(1, &R[1], xr, lo, hi, R[2], cop, at);
                g[2] = cop[0] * R[1];
            }
        } else {
            /* the double support runs over frames a..b */
            size_t a0 = contact_start(m, f, 0), a1 = contact_start(m, f, 1);
            size_t a = a0 > a1 ? a0 : a1, b = f;
            while (b + 1 < n && m->contact[(b + 1) * 2] && m->contact[(b + 1) * 2 + 1])
                b++;
            int trail = trailing_foot(m, w, f, a, a0, a1);
            /* tau = (f - a) / (b - a), 0 at the leading foot's strike, 1
             * when the trailing foot leaves. A one-frame double support cut
             * by the record's end (a stride record's last sample: its own
             * foot strikes again there) is a strike: tau = 0, as on the
             * first frame of every double support (the next stride's first
             * sample gives that foot nothing either); one inside the record
             * (the strike and the other foot's toe off on one frame) is
             * taken halfway. */
            double tau = b > a ? (double)(f - a) / (double)(b - a) : b + 1 == n ? 0.0 : 0.5;
            double wt[2];
            wt[trail] = 0.5 * (1.0 + cos(M_PI * tau));
            wt[1 - trail] = 1.0 - wt[trail];
            double fyv[2] = { wt[0] * R[1], wt[1] * R[1] }, sf2 = 0.0;
            for (int s = 0; s < 2; s++)
                sf2 += fyv[s] * fyv[s];
            /* no vertical force (the body falling freely): no centre of
             * pressure, the moment as a couple by the weights, below */
            if (sf2 > 1e-9) {
                excess = cop_place(2, fyv, xr, lo, hi, R[2], cop, at);
            } else {
                cop[0] = xr[0];
                cop[1] = xr[1];
            }
            /* Horizontal: along the line from each centre of pressure to
             * the centre of mass c (the legs' forces of an inverted
             * pendulum: the trailing foot pushes, the leading one brakes),
             *   F_x,i = F_y,i (c_x - x_cop,i) / c_y,
             * then the rest of R_x by the same weights so that the sum is
             * the whole-body load. Weights alone would give both feet the
             * same sign, which is wrong for most of double support. */
            const double *c = &r->com[f * 2];
            int toward = isfinite(c[0]) && c[1] > 0.1 && sf2 > 1e-9;
            double fx[2] = { wt[0] * R[0], wt[1] * R[0] };
            if (toward) {
                double hs = 0.0;
                for (int s = 0; s < 2; s++) {
                    fx[s] = fyv[s] * (c[0] - cop[s]) / c[1];
                    hs += fx[s];
                }
                for (int s = 0; s < 2; s++)
                    fx[s] += wt[s] * (R[0] - hs);
            }
            for (int s = 0; s < 2; s++) {
                double *g = &r->grf[(f * 2 + (size_t)s) * 3];
                g[0] = fx[s];
                g[1] = fyv[s];
                /* M0 = x F_y - y F_x at (x_cop, 0) */
                g[2] = sf2 > 1e-9 ? cop[s] * fyv[s] : wt[s] * R[2];
            }
        }
        for (int k = 0; k < nu; k++) {
            r->source[f * 2 + (size_t)unm[k]] = GAIT_DYN_SRC_ESTIMATED;
            if (at[k]) {
                r->cop_clamped[f * 2 + (size_t)unm[k]] = 1;
                r->flags[f] |= GAIT_DYN_FLAG_COP_CLAMPED;
            }
        }
        r->cop_excess[f] = excess;
        r->flags[f] |= GAIT_DYN_FLAG_ESTIMATED;
    }
}

/* The checks of a solve; *o and *pl get the options and plane it runs with. */
static int dyn_check(const gait_dyn_body *body, const gait_dyn_motion *motion,
                     const gait_trial *plates, const gait_dyn_plane *plane,
                     const gait_dyn_options *opt, gait_dyn_options *o_out, gait_dyn_plane *pl_out,
                     gait_error *err)
{
    int rc = gait_dyn_body_check(body, err);
    if (rc)
        return rc;
    if (!motion || !motion->leg_xy)
        return gait_error_set(err, GAIT_EINVAL, "dyn solve: no motion");
    const gait_dyn_motion *m = motion;
    if (m->n_links != body->n_links)
        return gait_error_set(err, GAIT_EINVAL, "dyn solve: motion has %zu links, body %zu",
                              m->n_links, body->n_links);
    if (!(m->rate_hz > 0.0) || !isfinite(m->rate_hz) || !isfinite(m->start_time_s))
        return gait_error_set(err, GAIT_EINVAL, "dyn solve: motion rate %g Hz", m->rate_hz);
    if ((m->legs & 3u) == 0)
        return gait_error_set(err, GAIT_EINVAL, "dyn solve: no leg in the motion");
    if (m->n_frames < 4)
        return gait_error_set(err, GAIT_ENODATA, "dyn solve: %zu frames (need 4)", m->n_frames);
    if (m->n_frames > GAIT_TRIAL_MAX_FRAMES)
        return gait_error_set(err, GAIT_ERANGE, "dyn solve: %zu frames", m->n_frames);
    gait_dyn_options o;
    gait_dyn_options_default(&o);
    if (opt)
        o = *opt;
    if (isnan(o.force_cutoff_hz))
        o.force_cutoff_hz = o.kin_cutoff_hz;
    if (!(o.contact_threshold_n >= 0.0) || !(o.contact_max_dist_m > 0.0) ||
        isnan(o.kin_cutoff_hz) || (o.kin_cutoff_hz > 0.0 && o.kin_cutoff_hz >= 0.5 * m->rate_hz))
        return gait_error_set(err, GAIT_EINVAL,
                              "dyn solve: options: cut-off %g Hz at %g Hz, threshold %g N, "
                              "distance %g m", o.kin_cutoff_hz, m->rate_hz,
                              o.contact_threshold_n, o.contact_max_dist_m);
    if (isnan(o.force_cutoff_hz) || (o.force_cutoff_hz > 0.0 && o.force_cutoff_hz >= 0.5 * m->rate_hz))
        return gait_error_set(err, GAIT_EINVAL,
                              "dyn solve: options: force cut-off %g Hz at %g Hz (below half the "
                              "frame rate, or <= 0 for none)", o.force_cutoff_hz, m->rate_hz);
    gait_dyn_plane pl = { { 1.0, 0.0, 0.0 }, { 0.0, 1.0, 0.0 }, 0.0, NULL, 0 };
    if (plane)
        pl = *plane;
    {
        double nf = sqrt(pl.forward[0] * pl.forward[0] + pl.forward[1] * pl.forward[1] +
                         pl.forward[2] * pl.forward[2]);
        double nu = sqrt(pl.up[0] * pl.up[0] + pl.up[1] * pl.up[1] + pl.up[2] * pl.up[2]);
        double dp = pl.forward[0] * pl.up[0] + pl.forward[1] * pl.up[1] + pl.forward[2] * pl.up[2];
        if (!(fabs(nf - 1.0) < 1e-6) || !(fabs(nu - 1.0) < 1e-6) || !(fabs(dp) < 1e-6) ||
            !isfinite(pl.floor_up))
            return gait_error_set(err, GAIT_EINVAL,
                                  "dyn solve: plane axes must be orthonormal (|f| %g, |u| %g, f.u %g)",
                                  nf, nu, dp);
    }
    size_t n_plates = plates ? gait_trial_n_plates(plates) : 0;
    if (n_plates > 0 && (!(gait_trial_plate_rate(plates) > 0.0) ||
                         gait_trial_plate_samples(plates) == 0))
        return gait_error_set(err, GAIT_EINVAL, "dyn solve: plates without samples or rate");
    *o_out = o;
    *pl_out = pl;
    return GAIT_OK;
}

/* Arrays of a solve of up to n frames with n_plates plates (and the
 * pelvis axis' when axis): w's and r's, r itself zeroed by the caller.
 * GAIT_ENOMEM leaves whatever was allocated for ws_free and
 * gait_dyn_result_free. */
static int dyn_alloc(dyn_ws *w, gait_dyn_result *r, size_t n, size_t n_plates, int axis)
{
    memset(w, 0, sizeof *w);
    w->n = n;
    size_t npts = n * 2 * GAIT_DYN_LEG_POINTS * 2;
    w->pts = malloc(npts * sizeof *w->pts);
    w->trunk = malloc(n * 2 * sizeof *w->trunk);
    w->valid = calloc(n, 1);
    w->valid_ref = axis ? calloc(n, 1) : NULL;
    w->pel = axis ? malloc(n * 2 * sizeof *w->pel) : NULL;
    w->theta = malloc(n * 2 * NLK * sizeof(double));
    w->omega = malloc(n * 2 * NLK * sizeof(double));
    w->alpha = malloc(n * 2 * NLK * sizeof(double));
    w->com = malloc(n * 2 * NLK * 2 * sizeof(double));
    w->acc = malloc(n * 2 * NLK * 2 * sizeof(double));
    w->series = malloc(n * sizeof(double));
    w->work = malloc(gait_filtfilt_work_size(n) * sizeof(double));
    w->plate = n_plates ? malloc(n_plates * n * 4 * sizeof(double)) : NULL;
    w->loaded = n_plates ? calloc(n_plates * n, 1) : NULL;
    w->ext = malloc(n * 3 * sizeof(double));
    size_t nj = n * 2 * GAIT_DYN_MAX_JOINTS;
    r->moment = malloc(nj * sizeof(double));
    r->moment_raw = malloc(nj * sizeof(double));
    r->power = malloc(nj * sizeof(double));
    r->omega = malloc(nj * sizeof(double));
    r->reaction = malloc(nj * 2 * sizeof(double));
    r->grf = malloc(n * 2 * 3 * sizeof(double));
    r->source = calloc(n * 2, 1);
    r->no_force = calloc(n * 2, 1);
    r->cop_clamped = calloc(n * 2, 1);
    r->cop_excess = malloc(n * sizeof(double));
    r->flags = calloc(n, 1);
    r->com = malloc(n * 2 * sizeof(double));
    r->com_acc = malloc(n * 2 * sizeof(double));
    r->residual = malloc(n * 3 * sizeof(double));
    if (!w->pts || !w->trunk || !w->valid || (axis && (!w->valid_ref || !w->pel)) || !w->theta ||
        !w->omega || !w->alpha || !w->com || !w->acc || !w->series || !w->work || !w->ext ||
        (n_plates && (!w->plate || !w->loaded)) || !r->moment || !r->moment_raw || !r->power ||
        !r->omega || !r->reaction || !r->grf || !r->source || !r->no_force || !r->cop_clamped ||
        !r->cop_excess || !r->flags || !r->com || !r->com_acc || !r->residual)
        return GAIT_ENOMEM;
    return GAIT_OK;
}

/* The solve proper on arrays sized for at least motion->n_frames frames
 * (dyn_alloc), after dyn_check: no allocation here, so that a workspace
 * can run it per stride. foot_grf (or NULL): forces measured per foot and
 * frame, [f][side][3] Fx, Fy, M0 in the sagittal frame (NaN: none), as
 * a plate's once assigned to the foot. */
static int dyn_run(const gait_dyn_body *body, const gait_dyn_motion *motion,
                   const gait_trial *plates, const double *foot_grf,
                   const gait_dyn_plane *plane, const gait_dyn_options *opt, const dyn_ws *ws,
                   gait_dyn_result *r, gait_error *err)
{
    const gait_dyn_motion *m = motion;
    const gait_dyn_options o = *opt;
    const gait_dyn_plane pl = *plane;
    size_t n_plates = plates ? gait_trial_n_plates(plates) : 0;
    int rc = GAIT_OK;
    const size_t n = m->n_frames, nlk = body->n_links;
    const double dt = 1.0 / m->rate_hz;
    const int have_trunk = m->trunk_xy && body->trunk.mass > 0.0;
    /* the pelvis axis (pelvis markers): the hip's reference for omega_hip
     * = omega_thigh - omega_pelvis (Plug-in Gait's hip power), nothing else
     * (no mass, no COM), its angles in slot side 1 of the trunk link; else
     * the trunk is the hip's reference */
    const double *axis = m->pelvis_axis_xy;

    dyn_ws w = *ws;
    w.n = n;
    memset(r->source, 0, n * 2);
    memset(r->no_force, 0, n * 2);
    memset(r->cop_clamped, 0, n * 2);
    memset(r->flags, 0, n);
    r->n_frames = n;
    r->rate_hz = m->rate_hz;
    r->start_time_s = m->start_time_s;
    r->n_links = nlk;
    r->legs = m->legs & 3u;
    {
        size_t nj = n * 2 * GAIT_DYN_MAX_JOINTS;
        for (size_t i = 0; i < nj; i++)
            r->moment[i] = r->moment_raw[i] = r->power[i] = r->omega[i] = NAN;
        for (size_t i = 0; i < 2 * nj; i++)
            r->reaction[i] = NAN;
        for (size_t i = 0; i < n * 6; i++)
            r->grf[i] = 0.0;
        for (size_t i = 0; i < n * 2; i++)
            r->com[i] = r->com_acc[i] = NAN;
        for (size_t i = 0; i < n; i++)
            r->cop_excess[i] = 0.0;
        for (size_t i = 0; i < n * 3; i++)
            r->residual[i] = NAN;
    }

    /* 1. Valid frames: every point the present legs and the trunk need. */
    const size_t npts = n * 2 * GAIT_DYN_LEG_POINTS * 2;
    memcpy(w.pts, m->leg_xy, npts * sizeof *w.pts);
    for (size_t f = 0; f < n; f++) {
        int ok = 1;
        for (int s = 0; s < 2 && ok; s++) {
            if (!leg_present(m, s))
                continue;
            for (size_t i = 0; i < nlk && ok; i++) {
                int p, d;
                dyn_link_points(nlk, i, &p, &d);
                for (int k = 0; k < 2; k++)
                    if (!isfinite(w.pts[LP(f, s, p, k)]) || !isfinite(w.pts[LP(f, s, d, k)]))
                        ok = 0;
            }
        }
        if (have_trunk) {
            w.trunk[f * 2] = m->trunk_xy[f * 2];
            w.trunk[f * 2 + 1] = m->trunk_xy[f * 2 + 1];
            if (!isfinite(w.trunk[f * 2]) || !isfinite(w.trunk[f * 2 + 1]))
                ok = 0;
        }
        if (axis) { /* a frame without it loses its hip power only */
            w.pel[f * 2] = axis[f * 2];
            w.pel[f * 2 + 1] = axis[f * 2 + 1];
        }
        w.valid[f] = (unsigned char)ok;
    }
    /* runs shorter than 4 frames cannot be differentiated: invalid */
    for (size_t a = 0; a < n;) {
        size_t b;
        a = next_run(w.valid, n, a, &b);
        if (b - a < 4)
            for (size_t f = a; f < b; f++)
                w.valid[f] = 0;
        a = b;
    }

    /* 2. Zero-lag filter of every coordinate within the runs (the same
     * filter as the kinematics: 2nd-order Butterworth forward and back). */
    for (int s = 0; s < 2; s++) {
        if (!leg_present(m, s))
            continue;
        for (int p = 0; p < GAIT_DYN_LEG_POINTS; p++) {
            if (!point_used(nlk, p))
                continue;
            for (int k = 0; k < 2; k++) {
                rc = filter_runs(&w.pts[LP(0, s, p, k)], n, 2 * GAIT_DYN_LEG_POINTS * 2,
                                 w.valid, o.kin_cutoff_hz, m->rate_hz, w.work, err);
                if (rc)
                    goto fail;
            }
        }
    }
    for (size_t f = 0; axis && f < n; f++)
        w.valid_ref[f] = w.valid[f] && isfinite(w.pel[f * 2]) && isfinite(w.pel[f * 2 + 1]);
    for (int k = 0; k < 2; k++) {
        if (axis && (rc = filter_runs(&w.pel[k], n, 2, w.valid_ref, o.kin_cutoff_hz, m->rate_hz,
                                      w.work, err)))
            goto fail;
        if (have_trunk && (rc = filter_runs(&w.trunk[k], n, 2, w.valid, o.kin_cutoff_hz,
                                            m->rate_hz, w.work, err)))
            goto fail;
    }

    /* 3. Segment angles and centres of mass, then their derivatives. */
    for (size_t f = 0; f < n; f++)
        for (int s = 0; s < 2; s++)
            for (size_t l = 0; l < NLK; l++) {
                w.theta[SK(f, s, l)] = NAN;
                w.com[SK(f, s, l) * 2] = w.com[SK(f, s, l) * 2 + 1] = NAN;
            }
    for (size_t f = 0; f < n; f++) {
        if (!w.valid[f])
            continue;
        for (int s = 0; s < 2; s++) {
            if (!leg_present(m, s))
                continue;
            for (size_t i = 0; i < nlk; i++) {
                int p, d;
                dyn_link_points(nlk, i, &p, &d);
                const double *P = &w.pts[LP(f, s, p, 0)], *D = &w.pts[LP(f, s, d, 0)];
                w.theta[SK(f, s, i)] = atan2(D[1] - P[1], D[0] - P[0]);
                dyn_link_com(&body->leg[s][i], P, D, &w.com[SK(f, s, i) * 2]);
            }
        }
        if (have_trunk || axis) {
            double base[2];
            trunk_base(m, w.pts, f, base);
            if (have_trunk) {
                const double *T = &w.trunk[f * 2];
                w.theta[SK(f, 0, GAIT_DYN_MAX_LINKS)] = atan2(T[1] - base[1], T[0] - base[0]);
                dyn_link_com(&body->trunk, base, T, &w.com[SK(f, 0, GAIT_DYN_MAX_LINKS) * 2]);
            }
            if (axis) {
                const double *P = &w.pel[f * 2];
                w.theta[SK(f, 1, GAIT_DYN_MAX_LINKS)] = atan2(P[1] - base[1], P[0] - base[0]);
            }
        }
    }
    for (size_t a = 0; a < n;) {
        size_t b;
        a = next_run(w.valid, n, a, &b);
        if (b > a) {
            r->flags[a] |= GAIT_DYN_FLAG_EDGE;
            r->flags[b - 1] |= GAIT_DYN_FLAG_EDGE;
            for (int s = 0; s < 2; s++)
                for (size_t l = 0; l < NLK; l++) {
                    int used = (l < nlk && leg_present(m, s)) ||
                               (l == GAIT_DYN_MAX_LINKS && s == 0 && have_trunk);
                    if (!used)
                        continue;
                    angle_rates(&w, s, l, a, b, dt);
                    for (int k = 0; k < 2; k++)
                        diff_run(&w.com[SK(0, s, l) * 2 + (size_t)k], 2 * NLK * 2, a, b, dt, NULL,
                                 &w.acc[SK(0, s, l) * 2 + (size_t)k], 2 * NLK * 2);
                }
        }
        a = b;
    }
    if (axis) {
        /* the pelvis axis' angle and rate over its own runs (it may miss
         * frames the legs have: their hip power stays NaN) */
        for (size_t f = 0; f < n; f++)
            w.omega[SK(f, 1, GAIT_DYN_MAX_LINKS)] = w.alpha[SK(f, 1, GAIT_DYN_MAX_LINKS)] = NAN;
        for (size_t a = 0; a < n;) {
            size_t b;
            a = next_run(w.valid_ref, n, a, &b);
            if (b - a >= 4)
                angle_rates(&w, 1, GAIT_DYN_MAX_LINKS, a, b, dt);
            a = b;
        }
    }

    /* 4. Plates: resample, filter, find the loaded intervals, assign each
     * to the foot nearest its centre of pressure at the onset. */
    for (size_t p = 0; p < n_plates; p++) {
        double *pd = &w.plate[p * n * 4];
        resample_plate(plates, p, m, &pl, pd);
        for (size_t f = 0; f < n; f++)
            w.loaded[p * n + f] = pd[f * 4 + 1] > o.contact_threshold_n && isfinite(pd[f * 4 + 3]);
        /* loaded intervals -> side + 1 in loaded[] (0 = unassigned) */
        for (size_t a = 0; a < n;) {
            size_t b;
            if ((a = next_run(&w.loaded[p * n], n, a, &b)) >= n)
                break;
            /* onset: the first frame with valid kinematics where the force
             * has reached a quarter of the interval's peak (near the
             * threshold the centre of pressure is mostly noise) */
            int side = -1;
            double best = INFINITY, peak = 0.0;
            for (size_t f = a; f < b; f++)
                if (pd[f * 4 + 1] > peak)
                    peak = pd[f * 4 + 1];
            size_t fon = a;
            while (fon < b && (!w.valid[fon] || pd[fon * 4 + 1] < 0.25 * peak))
                fon++;
            if (fon >= b) {
                fon = a;
                while (fon < b && !w.valid[fon])
                    fon++;
            }
            if (fon < b) {
                for (int s = 0; s < 2; s++) {
                    if (!leg_present(m, s))
                        continue;
                    double d = foot_dist(m, &w, fon, s, pd[fon * 4 + 3]);
                    if (d < best) {
                        best = d;
                        side = s;
                    }
                }
                if ((side < 0 || !(best <= o.contact_max_dist_m)) &&
                    peak < 5.0 * o.contact_threshold_n) {
                    /* a brief touch of a few tens of newtons far from both
                     * feet (a plate edge, noise): dropped, and said so */
                    for (size_t f = a; f < b; f++)
                        r->flags[f] |= GAIT_DYN_FLAG_PLATE_DROPPED;
                    side = -1;
                } else if (side < 0 || !(best <= o.contact_max_dist_m)) {
                    rc = gait_error_set(err, GAIT_EINVAL,
                                        "dyn solve: plate %zu: a load of %.0f N from t = %.3f s (frame %zu) "
                                        "with no foot within %.2f m of the centre of pressure "
                                        "(nearest %.2f m): a force without a contact",
                                        p + 1, peak, m->start_time_s + (double)fon * dt,
                                        fon, o.contact_max_dist_m, best);
                    goto fail;
                }
            }
            for (size_t f = a; f < b; f++)
                w.loaded[p * n + f] = (unsigned char)(side + 1);
            a = b;
        }
        if (o.force_cutoff_hz > 0.0 && n >= 4)
            for (int k = 0; k < 3; k++) {
                rc = gait_filtfilt(pd + k, n, 4, o.force_cutoff_hz, m->rate_hz, w.work, err);
                if (rc) {
                    gait_error_prefix(err, "dyn solve: plate %zu: ", p);
                    goto fail;
                }
            }
        for (size_t f = 0; f < n; f++) {
            int side = (int)w.loaded[p * n + f] - 1;
            if (side < 0)
                continue;
            double *g = &r->grf[(f * 2 + (size_t)side) * 3];
            g[0] += pd[f * 4];
            g[1] += pd[f * 4 + 1];
            g[2] += pd[f * 4 + 2];
            r->source[f * 2 + (size_t)side] = GAIT_DYN_SRC_PLATE;
            r->flags[f] |= GAIT_DYN_FLAG_PLATE;
        }
    }

    /* 4'. Forces measured per foot (a capture system that assigned its
     * plates to the feet): as a plate's. */
    for (size_t f = 0; foot_grf && f < n; f++)
        for (int s = 0; s < 2; s++) {
            const double *g = &foot_grf[(f * 2 + (size_t)s) * 3];
            if (!leg_present(m, s) || !isfinite(g[0]) || !isfinite(g[1]) || !isfinite(g[2]))
                continue;
            double *gr = &r->grf[(f * 2 + (size_t)s) * 3];
            gr[0] += g[0];
            gr[1] += g[1];
            gr[2] += g[2];
            r->source[f * 2 + (size_t)s] = GAIT_DYN_SRC_PLATE;
            r->flags[f] |= GAIT_DYN_FLAG_PLATE;
        }

    /* 5. Whole-body dynamics: centre of mass, total external load, and the
     * estimate where a foot on the ground has no plate. */
    whole_body(body, m, &w, have_trunk, r, w.ext);
    if (o.estimate_forces && have_trunk && m->contact && (m->legs & 3u) == 3u)
        estimate_forces(m, &w, w.ext, o.cop_on_foot, r);

    if (m->contact)
        for (size_t f = 0; f < n; f++)
            for (int s = 0; s < 2; s++)
                if (leg_present(m, s) && m->contact[f * 2 + (size_t)s] &&
                    r->source[f * 2 + (size_t)s] == GAIT_DYN_SRC_NONE) {
                    r->flags[f] |= GAIT_DYN_FLAG_NO_FORCE;
                    r->no_force[f * 2 + (size_t)s] = 1;
                }

    /* 6. Newton-Euler per leg and frame, then the trunk from the hips. */
    for (size_t f = 0; f < n; f++) {
        if (!w.valid[f]) {
            r->flags[f] |= GAIT_DYN_FLAG_GAP;
            continue;
        }
        if (!have_trunk)
            r->flags[f] |= GAIT_DYN_FLAG_NO_TRUNK;
        double hipF[2][2] = { { 0, 0 }, { 0, 0 } }, hipM[2] = { 0, 0 };
        for (int s = 0; s < 2; s++) {
            if (!leg_present(m, s))
                continue;
            gait_dyn_link_state st[GAIT_DYN_MAX_LINKS];
            for (size_t i = 0; i < nlk; i++) {
                int p, d;
                dyn_link_points(nlk, i, &p, &d);
                memcpy(st[i].prox, &w.pts[LP(f, s, p, 0)], sizeof st[i].prox);
                memcpy(st[i].dist, &w.pts[LP(f, s, d, 0)], sizeof st[i].dist);
                st[i].com_acc[0] = w.acc[SK(f, s, i) * 2];
                st[i].com_acc[1] = w.acc[SK(f, s, i) * 2 + 1];
                st[i].omega = w.omega[SK(f, s, i)];
                st[i].alpha = w.alpha[SK(f, s, i)];
            }
            const double *g = &r->grf[(f * 2 + (size_t)s) * 3];
            int loaded = r->source[f * 2 + (size_t)s] != GAIT_DYN_SRC_NONE;
            size_t el = nlk - 1;
            if (nlk == 4 && loaded && fabs(g[1]) > 0.0) {
                /* centre of pressure beyond the MTP joint: the toes carry it */
                double cop[2] = { g[2] / g[1], 0.0 };
                const double *A = st[2].prox, *B = st[2].dist;
                double v[2] = { B[0] - A[0], B[1] - A[1] };
                double q = ((cop[0] - A[0]) * v[0] + (cop[1] - A[1]) * v[1]) /
                           (v[0] * v[0] + v[1] * v[1]);
                el = q > 1.0 ? 3 : 2;
            } else if (nlk == 4) {
                el = 2;
            }
            double M[GAIT_DYN_MAX_LINKS], F[GAIT_DYN_MAX_LINKS][2];
            rc = gait_dyn_chain(body->leg[s], st, nlk, body->gravity, loaded ? g : NULL, el, M,
                                F, err);
            if (rc) {
                gait_error_prefix(err, "dyn solve: frame %zu, %s leg: ", f, s ? "right" : "left");
                goto fail;
            }
            for (size_t j = 0; j < nlk; j++) {
                r->moment_raw[FSJ(f, s, j)] = M[j];
                r->moment[FSJ(f, s, j)] = gait_dyn_clinical_sign((int)j) * M[j];
                r->reaction[FSJ(f, s, j) * 2] = F[j][0];
                r->reaction[FSJ(f, s, j) * 2 + 1] = F[j][1];
                double wp = j == 0 ? (axis ? w.omega[SK(f, 1, GAIT_DYN_MAX_LINKS)]
                                      : have_trunk ? w.omega[SK(f, 0, GAIT_DYN_MAX_LINKS)] : NAN)
                                   : w.omega[SK(f, s, j - 1)];
                double om = w.omega[SK(f, s, j)] - wp;
                r->omega[FSJ(f, s, j)] = om;
                r->power[FSJ(f, s, j)] = M[j] * om;
            }
            hipF[s][0] = F[0][0];
            hipF[s][1] = F[0][1];
            hipM[s] = M[0];
        }
        if (have_trunk && (m->legs & 3u) == 3u) {
            /* trunk: the thighs push on it with -F_hip, -M_hip at the hips */
            const gait_dyn_segment *t = &body->trunk;
            const double *c = &w.com[SK(f, 0, GAIT_DYN_MAX_LINKS) * 2];
            const double *a = &w.acc[SK(f, 0, GAIT_DYN_MAX_LINKS) * 2];
            double Fr[2] = { t->mass * a[0] + hipF[0][0] + hipF[1][0],
                             t->mass * (a[1] + body->gravity) + hipF[0][1] + hipF[1][1] };
            double Mr = t->inertia * w.alpha[SK(f, 0, GAIT_DYN_MAX_LINKS)] + hipM[0] + hipM[1];
            for (int s = 0; s < 2; s++) {
                const double *h = &w.pts[LP(f, s, GAIT_DYN_PT_HIP, 0)];
                double rh[2] = { h[0] - c[0], h[1] - c[1] };
                double mF[2] = { -hipF[s][0], -hipF[s][1] };
                Mr -= cross2(rh, mF);
            }
            r->residual[f * 3] = Fr[0];
            r->residual[f * 3 + 1] = Fr[1];
            r->residual[f * 3 + 2] = Mr;
        }
    }
    return GAIT_OK;
fail:
    return rc;
}

int gait_dyn_solve(const gait_dyn_body *body, const gait_dyn_motion *motion,
                   const gait_trial *plates, const gait_dyn_plane *plane,
                   const gait_dyn_options *opt, gait_dyn_result **out, gait_error *err)
{
    if (!out)
        return gait_error_set(err, GAIT_EINVAL, "dyn solve: NULL output");
    gait_dyn_options o;
    gait_dyn_options_default(&o);
    gait_dyn_plane pl = { { 1.0, 0.0, 0.0 }, { 0.0, 1.0, 0.0 }, 0.0, NULL, 0 };
    int rc = dyn_check(body, motion, plates, plane, opt, &o, &pl, err);
    if (rc)
        return rc;
    size_t n = motion->n_frames, n_plates = plates ? gait_trial_n_plates(plates) : 0;
    dyn_ws w;
    memset(&w, 0, sizeof w);
    gait_dyn_result *r = calloc(1, sizeof *r);
    if (!r || dyn_alloc(&w, r, n, n_plates, motion->pelvis_axis_xy != NULL)) {
        ws_free(&w);
        gait_dyn_result_free(r);
        return gait_error_set(err, GAIT_ENOMEM, "dyn solve: no memory for %zu frames", n);
    }
    rc = dyn_run(body, motion, plates, NULL, &pl, &o, &w, r, err);
    ws_free(&w);
    if (rc) {
        gait_dyn_result_free(r);
        return rc;
    }
    *out = r;
    return GAIT_OK;
}

/* ------------------------------------------------------------------------
 * One stride on its own
 * ------------------------------------------------------------------------ */

struct gait_dyn_stride_work {
    gait_dyn_motion motion; /* arrays for GAIT_STRIDE_MAX_RAW frames */
    double *axis;           /* the pelvis axis' storage (motion.pelvis_axis_xy when used) */
    double *trunk;          /* the trunk's storage (motion.trunk_xy unless a lower-body set) */
    dyn_ws ws;
    gait_dyn_result result;
    double *com_buf;        /* dyn_stride_summarise's scratch */
    int solved;
};

int gait_dyn_stride_work_setup(gait_dyn_stride_work **out, gait_error *err)
{
    if (!out)
        return gait_error_set(err, GAIT_EINVAL, "stride dynamics: NULL output");
    const size_t n = GAIT_STRIDE_MAX_RAW;
    gait_dyn_stride_work *w = calloc(1, sizeof *w);
    if (!w)
        return gait_error_set(err, GAIT_ENOMEM, "stride dynamics: no memory");
    int rc = gait_dyn_motion_alloc(&w->motion, n, 100.0, 3, 1, 0, 1, err);
    if (rc) {
        free(w);
        return rc;
    }
    w->trunk = w->motion.trunk_xy;
    w->axis = malloc(n * 2 * sizeof *w->axis);
    w->com_buf = malloc(n * 11 * sizeof *w->com_buf);
    if (!w->axis || !w->com_buf || dyn_alloc(&w->ws, &w->result, n, 0, 1)) {
        gait_dyn_stride_work_cleanup(w);
        return gait_error_set(err, GAIT_ENOMEM, "stride dynamics: no memory for %zu frames", n);
    }
    *out = w;
    return GAIT_OK;
}

void gait_dyn_stride_work_cleanup(gait_dyn_stride_work *w)
{
    if (!w)
        return;
    w->motion.pelvis_axis_xy = NULL; /* w->axis, freed below */
    w->motion.trunk_xy = w->trunk;
    gait_dyn_motion_release(&w->motion);
    ws_free(&w->ws);
    result_arrays_free(&w->result);
    free(w->axis);
    free(w->com_buf);
    free(w);
}

int gait_dyn_stride_work_solve(gait_dyn_stride_work *w, const gait_dyn_body *body,
                               const struct gait_stride *st, const double *grf,
                               const gait_dyn_options *opt, gait_dyn_stride_summary *out,
                               gait_error *err)
{
    if (!w || !body || !st || !out)
        return gait_error_set(err, GAIT_EINVAL, "stride dynamics: NULL argument");
    if (body->n_links != 3)
        return gait_error_set(err, GAIT_EINVAL,
                              "stride dynamics: a body of %zu links per leg (a stride has "
                              "thigh, shank and foot: 3)", body->n_links);
    if (!(st->st.stride_length_m > 0.0) || !isfinite(st->st.stride_length_m))
        return gait_error_set(err, GAIT_ENODATA, "stride dynamics: stride length %g m",
                              st->st.stride_length_m);
    w->solved = 0;
    double S = 0.0;
    int rc = dyn_motion_from_stride(st, &w->motion, w->trunk, w->axis, &S, err);
    if (rc)
        return rc;
    gait_dyn_options o0;
    gait_dyn_options_default(&o0);
    o0.kin_cutoff_hz = 0.0; /* raw_xy is the pipeline's filtered signal */
    o0.force_cutoff_hz = 0.0;
    gait_dyn_options o;
    gait_dyn_plane pl = { { 1.0, 0.0, 0.0 }, { 0.0, 1.0, 0.0 }, 0.0, NULL, 0 };
    gait_dyn_options_default(&o);
    if ((rc = dyn_check(body, &w->motion, NULL, NULL, opt ? opt : &o0, &o, &pl, err)))
        return rc;
    /* without plates nothing allocates below (dyn_alloc sized it) */
    if ((rc = dyn_run(body, &w->motion, NULL, grf, &pl, &o, &w->ws, &w->result, err)))
        return rc;
    gait_dyn_stride_summary s;
    rc = dyn_stride_summarise(&w->result, body, 0, st->n_raw - 1, st->st.stride_length_m, S,
                              w->com_buf, &s, err);
    if (rc)
        return rc;
    w->solved = 1;
    *out = s;
    return GAIT_OK;
}

const gait_dyn_result *gait_dyn_stride_work_result(const gait_dyn_stride_work *w)
{
    return w && w->solved ? &w->result : NULL;
}

int gait_dyn_stride_energy(gait_dyn_stride_work *w, const struct gait_stride *st,
                           double height_m, double out[GAIT_DYN_N_SIG_ENERGY],
                           gait_dyn_stride_summary *summary, gait_error *err)
{
    if (!w || !st || !out)
        return gait_error_set(err, GAIT_EINVAL, "stride energy: NULL argument");
    if (!(height_m >= 0.5 && height_m <= 2.5))
        return gait_error_set(err, GAIT_EINVAL, "stride energy: stature %g m (0.5 to 2.5)",
                              height_m);
    /* nominal mass: the features are per kilogram (see invdyn.h) */
    const double mass = 70.0;
    gait_dyn_body body;
    int rc = gait_dyn_body_default(&body, 7, 2, height_m, mass, err);
    if (rc)
        return rc;
    return gait_dyn_stride_energy_body(w, st, &body, NULL, out, summary, err);
}

int gait_dyn_stride_energy_body(gait_dyn_stride_work *w, const struct gait_stride *st,
                                const gait_dyn_body *body, const double *grf,
                                double out[GAIT_DYN_N_SIG_ENERGY],
                                gait_dyn_stride_summary *summary, gait_error *err)
{
    if (!w || !st || !body || !out)
        return gait_error_set(err, GAIT_EINVAL, "stride energy: NULL argument");
    gait_dyn_stride_summary s;
    int rc = gait_dyn_stride_work_solve(w, body, st, grf, NULL, &s, err);
    if (rc)
        return rc;
    double v[GAIT_DYN_N_SIG_ENERGY];
    if ((rc = gait_dyn_signature_energy(&s, body->mass, v, err)))
        return rc;
    memcpy(out, v, sizeof v);
    if (summary)
        *summary = s;
    return GAIT_OK;
}

int gait_dyn_stride_grf_from_lab(const struct gait_stride *st, size_t sample, const double force[3],
                                 const double cop[3], double out[3], gait_error *err)
{
    if (!st || !force || !cop || !out)
        return gait_error_set(err, GAIT_EINVAL, "stride force: NULL argument");
    if (sample >= st->n_raw || sample >= GAIT_STRIDE_MAX_RAW)
        return gait_error_set(err, GAIT_EINVAL, "stride force: sample %zu of %zu", sample, st->n_raw);
    /* the joints' projection at that sample (gait_stride.raw_frame) */
    const double *h = st->raw_frame[sample], *u = st->up;
    double nh = h[0] * h[0] + h[1] * h[1] + h[2] * h[2], nu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    if (!(fabs(nh - 1.0) < 1e-3) || !(fabs(nu - 1.0) < 1e-6) || !isfinite(h[3]))
        return gait_error_set(err, GAIT_ENODATA,
                              "stride force: the stride has no lab frame (built from the wire?)");
    double fx = force[0] * h[0] + force[1] * h[1] + force[2] * h[2];
    double fy = force[0] * u[0] + force[1] * u[1] + force[2] * u[2];
    double x = cop[0] * h[0] + cop[1] * h[1] + cop[2] * h[2] + h[3];
    double y = cop[0] * u[0] + cop[1] * u[1] + cop[2] * u[2] - st->floor_y;
    /* M0 = r x F about the sagittal origin, r = (x, y) */
    out[0] = fx;
    out[1] = fy;
    out[2] = x * fy - y * fx;
    return GAIT_OK;
}

int gait_dyn_plate_at(const gait_trial *t, size_t p, double tf, double dt, const double up[3],
                      double out[GAIT_DYN_FOOT_VALUES], double *load_n, gait_error *err)
{
    if (!t || !up || !out || !load_n)
        return gait_error_set(err, GAIT_EINVAL, "plate: NULL argument");
    const size_t np = gait_trial_n_plates(t), ns = gait_trial_plate_samples(t);
    if (p >= np || !(dt > 0.0) || !isfinite(tf))
        return gait_error_set(err, GAIT_EINVAL, "plate %zu of %zu, frame period %g s, time %g s", p, np, dt, tf);
    for (int i = 0; i < GAIT_DYN_FOOT_VALUES; i++)
        out[i] = NAN;
    *load_n = 0.0;
    if (ns == 0 || !(gait_trial_plate_rate(t) > 0.0))
        return GAIT_OK;
    long k0, k1;
    frame_samples(t, tf, dt, &k0, &k1);
    long a = k0 < 0 ? 0 : k0, b = k1 > (long)ns ? (long)ns : k1;
    return gait_dyn_plate_mean(gait_trial_plate_const(t, p) + (b > a ? a : 0),
                               b > a ? (size_t)(b - a) : 0, (size_t)(k1 - k0), up, out, load_n,
                               err);
}

int gait_dyn_plate_mean(const gait_force_sample *s, size_t n, size_t n_window, const double up[3],
                        double out[GAIT_DYN_FOOT_VALUES], double *load_n, gait_error *err)
{
    if ((!s && n) || !up || !out || !load_n || n > n_window)
        return gait_error_set(err, GAIT_EINVAL, "plate mean: %zu samples of a window of %zu%s", n,
                              n_window, (!s && n) || !up || !out || !load_n ? ", a NULL argument" : "");
    for (int i = 0; i < GAIT_DYN_FOOT_VALUES; i++)
        out[i] = NAN;
    *load_n = 0.0;
    /* F = sum F_k / n, c = sum |F_k . up| c_k / sum |F_k . up|, T = sum T_k / n
     * over the n samples of the frame's interval */
    double F[3] = { 0, 0, 0 }, C[3] = { 0, 0, 0 }, T = 0.0, w = 0.0;
    for (size_t k = 0; k < n; k++) {
        const gait_force_sample *q = plate_sample(s, n, (long)k);
        if (!q)
            continue;
        double fz = fabs(q->force[0] * up[0] + q->force[1] * up[1] + q->force[2] * up[2]);
        for (int i = 0; i < 3; i++) {
            F[i] += q->force[i];
            C[i] += fz * q->cop[i];
        }
        T += isfinite(q->free_moment) ? q->free_moment : 0.0;
        w += fz;
    }
    if (!(w > 0.0))
        return GAIT_OK;
    double inv = 1.0 / (double)n_window;
    for (int i = 0; i < 3; i++) {
        out[i] = F[i] * inv;
        out[3 + i] = C[i] / w;
    }
    out[6] = T * inv;
    *load_n = w * inv;
    return GAIT_OK;
}

/* Add a plate's values v (load w: its vertical force) to a foot's o
 * (NaN: none yet; *wsum its load so far): forces and free moments add, the
 * centres of pressure weighted by vertical force. */
static void foot_add(double *o, double *wsum, const double *v, double w)
{
    if (!isfinite(o[0])) {
        for (int i = 0; i < GAIT_DYN_FOOT_VALUES; i++)
            o[i] = 0.0;
        *wsum = 0.0;
    }
    for (int i = 0; i < 3; i++) {
        o[3 + i] = (o[3 + i] * *wsum + v[3 + i] * w) / (*wsum + w);
        o[i] += v[i];
    }
    o[6] += v[6];
    *wsum += w;
}

int gait_dyn_foot_forces(const gait_trial *t, const gait_dyn_plane *plane,
                         const gait_dyn_motion *m, const gait_dyn_result *r, double *out,
                         gait_error *err)
{
    if (!t || !plane || !m || !r || !out || !m->leg_xy)
        return gait_error_set(err, GAIT_EINVAL, "foot forces: NULL argument");
    if (r->n_frames != m->n_frames)
        return gait_error_set(err, GAIT_EINVAL, "foot forces: result of %zu frames, motion %zu",
                              r->n_frames, m->n_frames);
    const size_t n = m->n_frames, np = gait_trial_n_plates(t), ns = gait_trial_plate_samples(t);
    const double pr = gait_trial_plate_rate(t);
    const double dt = 1.0 / m->rate_hz;
    for (size_t q = 0; q < n * 2 * GAIT_DYN_FOOT_VALUES; q++)
        out[q] = NAN;
    if (np == 0 || ns == 0 || !(pr > 0.0))
        return GAIT_OK;
    gait_dyn_options od;
    gait_dyn_options_default(&od);
    for (size_t f = 0; f < n; f++) {
        double wsum[2] = { 0.0, 0.0 };
        for (size_t p = 0; p < np; p++) {
            double v[GAIT_DYN_FOOT_VALUES], w;
            int rc = gait_dyn_plate_at(t, p, m->start_time_s + (double)f * dt, dt, plane->up, v, &w, err);
            if (rc)
                return rc;
            if (!(w > od.contact_threshold_n))
                continue; /* not loaded: gait_dyn_solve's threshold */
            /* the measured foot nearest the centre of pressure (the
             * sagittal coordinate of its ankle) */
            const int pf = plane->frames && plane->n_frames == n;
            const double *fw = pf ? plane->frames + 4 * f : plane->forward;
            double cx = v[3] * fw[0] + v[4] * fw[1] + v[5] * fw[2] + (pf ? plane->frames[4 * f + 3] : 0.0);
            int side = -1;
            double best = INFINITY;
            for (int s = 0; s < 2; s++) {
                if (r->source[f * 2 + (size_t)s] != GAIT_DYN_SRC_PLATE)
                    continue;
                double ax = m->leg_xy[LP(f, s, GAIT_DYN_PT_ANKLE, 0)];
                if (isfinite(ax) && fabs(cx - ax) < best) {
                    best = fabs(cx - ax);
                    side = s;
                }
            }
            if (side < 0)
                continue;
            foot_add(&out[(f * 2 + (size_t)side) * GAIT_DYN_FOOT_VALUES], &wsum[side], v, w);
        }
    }
    return GAIT_OK;
}

void gait_dyn_live_plates_init(gait_dyn_live_plates *lp)
{
    gait_dyn_options od;
    gait_dyn_options_default(&od);
    memset(lp, 0, sizeof *lp);
    lp->threshold_n = od.contact_threshold_n;
    lp->decide_n = 5.0 * od.contact_threshold_n;
    lp->max_dist_m = od.contact_max_dist_m;
    for (int i = 0; i < GAIT_DYN_LIVE_PLATES; i++)
        lp->side[i] = -2;
}

size_t gait_dyn_live_plates_backfill(const gait_dyn_live_plates *lp, gait_dyn_live_backfill *bf)
{
    if (!bf)
        return 0;
    bf->n = 0;
    if (!lp)
        return 0;
    for (unsigned p = 0; p < GAIT_DYN_LIVE_PLATES; p++) {
        if (!(lp->decided_now & (1u << p)) || lp->side[p] < 0)
            continue;
        unsigned np = lp->n_pending[p];
        for (unsigned j = 0; j < np; j++) {
            bf->e[bf->n].age = np - j;
            bf->e[bf->n].side = lp->side[p];
            memcpy(bf->e[bf->n].v, lp->pending[p][j], sizeof bf->e[bf->n].v);
            bf->n++;
        }
    }
    return bf->n;
}

void gait_dyn_foot_merge(double o[GAIT_DYN_FOOT_VALUES], const double v[GAIT_DYN_FOOT_VALUES],
                         const double up[3])
{
    if (!isfinite(o[0])) {
        memcpy(o, v, GAIT_DYN_FOOT_VALUES * sizeof *o);
        return;
    }
    double wo = fabs(o[0] * up[0] + o[1] * up[1] + o[2] * up[2]);
    double wv = fabs(v[0] * up[0] + v[1] * up[1] + v[2] * up[2]);
    if (wo + wv > 0.0) {
        foot_add(o, &wo, v, wv);
    } else {
        for (int i = 0; i < 3; i++)
            o[i] += v[i];
        o[6] += v[6];
    }
}

/* gait_dyn_solve's foot distance (foot_dist) in 3D: with h(v) = v - (v . up) up
 * the horizontal part, the distance from h(c) to the nearest of the foot's
 * segments (ankle-heel, heel-toe, ankle-toe: its extent on the floor) plus
 * the height of its lowest point above c, max((p - c) . up, 0). INFINITY
 * when the foot has no point. */
static double foot_dist3(const double pts[3][3], const double c[3], const double up[3])
{
    int ok[3];
    double h[3][3], hc[3], cu = c[0] * up[0] + c[1] * up[1] + c[2] * up[2], low = INFINITY;
    for (int i = 0; i < 3; i++)
        hc[i] = c[i] - cu * up[i];
    for (int k = 0; k < 3; k++) {
        ok[k] = isfinite(pts[k][0]) && isfinite(pts[k][1]) && isfinite(pts[k][2]);
        if (!ok[k])
            continue;
        double pu = pts[k][0] * up[0] + pts[k][1] * up[1] + pts[k][2] * up[2];
        for (int i = 0; i < 3; i++)
            h[k][i] = pts[k][i] - pu * up[i];
        if (pu - cu < low)
            low = pu - cu;
    }
    double gap = INFINITY;
    for (int a = 0; a < 3; a++)
        for (int b = a; b < 3; b++) {
            if (!ok[a] || !ok[b])
                continue;
            /* nearest point of segment [h_a, h_b] to h(c) */
            double d[3], e[3], dd = 0.0, de = 0.0;
            for (int i = 0; i < 3; i++) {
                d[i] = h[b][i] - h[a][i];
                e[i] = hc[i] - h[a][i];
                dd += d[i] * d[i];
                de += d[i] * e[i];
            }
            double u = dd > 0.0 ? de / dd : 0.0;
            u = u < 0.0 ? 0.0 : u > 1.0 ? 1.0 : u;
            double q = 0.0;
            for (int i = 0; i < 3; i++) {
                double x = e[i] - u * d[i];
                q += x * x;
            }
            if (sqrt(q) < gap)
                gap = sqrt(q);
        }
    return isfinite(gap) ? gap + fmax(low, 0.0) : INFINITY;
}

int gait_dyn_live_plates_frame(gait_dyn_live_plates *lp, size_t n, const unsigned *index,
                               const double (*values)[GAIT_DYN_FOOT_VALUES],
                               const double feet[2][3][3], const double up[3],
                               double out[2][GAIT_DYN_FOOT_VALUES], gait_error *err)
{
    if (out)
        for (int s = 0; s < 2; s++)
            for (int i = 0; i < GAIT_DYN_FOOT_VALUES; i++)
                out[s][i] = NAN;
    if (!lp || !feet || !up || !out || (n && (!index || !values)))
        return gait_error_set(err, GAIT_EINVAL, "live plates: NULL argument");
    if (n > GAIT_DYN_LIVE_PLATES)
        return gait_error_set(err, GAIT_EINVAL, "live plates: %zu plates (at most %d)", n, GAIT_DYN_LIVE_PLATES);
    double un = sqrt(up[0] * up[0] + up[1] * up[1] + up[2] * up[2]);
    if (!(fabs(un - 1.0) < 1e-6))
        return gait_error_set(err, GAIT_EINVAL, "live plates: up vector of length %g", un);
    unsigned seen = 0;
    for (size_t i = 0; i < n; i++) {
        if (index[i] >= GAIT_DYN_LIVE_PLATES || (seen & (1u << index[i])))
            return gait_error_set(err, GAIT_EINVAL, "live plates: plate %u %s", index[i],
                                  index[i] >= GAIT_DYN_LIVE_PLATES ? "out of range" : "given twice");
        seen |= 1u << index[i];
        for (int k = 0; k < GAIT_DYN_FOOT_VALUES; k++)
            if (!isfinite(values[i][k]))
                return gait_error_set(err, GAIT_EINVAL, "live plates: plate %u: value %d not finite", index[i], k);
    }
    /* the last frame's decisions have been given back; a plate the frame
     * does not carry is unloaded */
    for (unsigned p = 0; p < GAIT_DYN_LIVE_PLATES; p++)
        if (lp->decided_now & (1u << p))
            lp->n_pending[p] = 0;
    lp->decided_now = 0;
    for (unsigned p = 0; p < GAIT_DYN_LIVE_PLATES; p++)
        if (!(seen & (1u << p))) {
            lp->side[p] = -2;
            lp->n_pending[p] = 0;
        }
    double wsum[2] = { 0.0, 0.0 };
    int got = 0;
    for (size_t i = 0; i < n; i++) {
        const double *v = values[i];
        signed char *sd = &lp->side[index[i]];
        double w = fabs(v[0] * up[0] + v[1] * up[1] + v[2] * up[2]);
        unsigned pi = index[i];
        if (!(w > lp->threshold_n)) {
            *sd = -2;
            lp->n_pending[pi] = 0;
            continue;
        }
        if (*sd == -2)
            *sd = -1;
        if (*sd == -1 && w >= lp->decide_n) {
            double d0 = foot_dist3(feet[0], v + 3, up), d1 = foot_dist3(feet[1], v + 3, up);
            double best = fmin(d0, d1);
            if (best <= lp->max_dist_m) {
                *sd = d0 <= d1 ? 0 : 1;
                lp->n_assigned++;
                if (lp->n_pending[pi])
                    lp->decided_now |= 1u << pi;
            } else if (isfinite(best)) {
                *sd = -3; /* a load far from both feet: not a foot's */
                lp->n_dropped++;
                lp->n_pending[pi] = 0;
            } /* else no foot known yet: decided later */
        }
        if (*sd == -1) {
            /* undecided: kept, for the foot it will go to (the latest
             * GAIT_DYN_LIVE_PENDING frames) */
            unsigned char *np = &lp->n_pending[pi];
            if (*np == GAIT_DYN_LIVE_PENDING) {
                memmove(lp->pending[pi][0], lp->pending[pi][1],
                        (GAIT_DYN_LIVE_PENDING - 1) * sizeof lp->pending[pi][0]);
                (*np)--;
            }
            memcpy(lp->pending[pi][*np], v, sizeof lp->pending[pi][0]);
            (*np)++;
        }
        if (*sd < 0)
            continue;
        if (!isfinite(out[*sd][0]))
            got++;
        foot_add(out[*sd], &wsum[(int)*sd], v, w);
    }
    return got;
}
