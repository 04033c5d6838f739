/* Batch pipeline on a whole trial, force plate events. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/kin.h"
#include "kin/kin_internal.h"

struct gait_kin_result {
    gait_stride *strides;
    size_t n_strides, cap_strides;
    gait_kin_event *events;
    size_t n_events;
    gait_sagittal_frame frame;
    double *sag;
    double *axis; /* the pelvis axis' top [frame][2] (PELVIS_UP), else NULL */
    double *heading; /* [frame][4]: the local heading and the x shift (analyse.c) */
    size_t n_frames;
    double rate;
    gait_markerset markerset;
    gait_kin_centres centres;
    size_t n_filled, n_nan;
};

static int result_emit(void *user, const gait_stride *s)
{
    gait_kin_result *r = user;
    if (r->n_strides == r->cap_strides) {
        size_t nc = r->cap_strides ? 2 * r->cap_strides : 8;
        gait_stride *ns = realloc(r->strides, nc * sizeof *ns);
        if (!ns)
            return GAIT_ENOMEM;
        r->strides = ns;
        r->cap_strides = nc;
    }
    r->strides[r->n_strides++] = *s;
    return GAIT_OK;
}

void gait_kin_result_free(gait_kin_result *r)
{
    if (!r)
        return;
    free(r->strides);
    free(r->events);
    free(r->sag);
    free(r->axis);
    free(r->heading);
    free(r);
}

size_t gait_kin_result_n_strides(const gait_kin_result *r)
{
    return r ? r->n_strides : 0;
}
const gait_stride *gait_kin_result_stride(const gait_kin_result *r, size_t i)
{
    return r && i < r->n_strides ? &r->strides[i] : NULL;
}
size_t gait_kin_result_n_events(const gait_kin_result *r)
{
    return r ? r->n_events : 0;
}
const gait_kin_event *gait_kin_result_event(const gait_kin_result *r, size_t i)
{
    return r && i < r->n_events ? &r->events[i] : NULL;
}
const gait_sagittal_frame *gait_kin_result_frame(const gait_kin_result *r)
{
    return r ? &r->frame : NULL;
}
const double *gait_kin_result_pelvis_axis(const gait_kin_result *r)
{
    return r ? r->axis : NULL;
}

const double *gait_kin_result_headings(const gait_kin_result *r, size_t *n_frames)
{
    if (n_frames)
        *n_frames = r ? r->n_frames : 0;
    return r ? r->heading : NULL;
}

const double *gait_kin_result_sagittal(const gait_kin_result *r, size_t *n_frames)
{
    if (n_frames)
        *n_frames = r ? r->n_frames : 0;
    return r ? r->sag : NULL;
}
double gait_kin_result_rate(const gait_kin_result *r)
{
    return r ? r->rate : NAN;
}
void gait_kin_result_centres(const gait_kin_result *r, gait_kin_centres *out)
{
    if (!out)
        return;
    if (r) {
        *out = r->centres;
        return;
    }
    kin_centres_unknown(out);
}

gait_markerset gait_kin_result_markerset(const gait_kin_result *r)
{
    return r ? r->markerset : GAIT_MARKERSET_UNKNOWN;
}
size_t gait_kin_result_n_filled(const gait_kin_result *r)
{
    return r ? r->n_filled : 0;
}
size_t gait_kin_result_n_nan(const gait_kin_result *r)
{
    return r ? r->n_nan : 0;
}

/* Resampled copy of j at rate (gaps filled first so that Catmull-Rom does
 * not widen them). */
static int resample_joints(const gait_kin_joints *j, double rate, size_t max_gap,
                           gait_kin_joints **out, gait_error *err)
{
    size_t n = j->n_frames;
    size_t ny = n ? (size_t)floor((double)(n - 1) * rate / j->rate_hz) + 1 : 0;
    gait_kin_joints *r;
    int rc = gait_kin_joints_create(&r, ny, rate, err);
    if (rc != GAIT_OK)
        return rc;
    r->start_time_s = j->start_time_s;
    r->up_axis = j->up_axis;
    r->up_sign = j->up_sign;
    r->markerset = j->markerset;
    r->centres = j->centres;
    memcpy(r->present, j->present, sizeof r->present);
    double *x = malloc((n + ny + 1) * sizeof *x);
    if (!x) {
        gait_kin_joints_free(r);
        return gait_error_set(err, GAIT_ENOMEM, "kinematics: no memory to resample %zu frames", n);
    }
    double *y = x + n;
    for (int q = 0; q < KIN_J * 3; q++) {
        for (size_t i = 0; i < n; i++)
            x[i] = j->xyz[i * KIN_J * 3 + (size_t)q];
        gait_fill_gaps(x, n, 1, max_gap, NULL);
        gait_resample(x, n, j->rate_hz, y, ny, rate);
        for (size_t i = 0; i < ny; i++)
            r->xyz[i * KIN_J * 3 + (size_t)q] = y[i];
    }
    free(x);
    *out = r;
    return GAIT_OK;
}

/* The trial's foot strikes and foot offs as the window's events, each at
 * its nearest frame of the joints' rate (time_s counts from the trial's
 * first frame); others (general events, no side, outside the frames) are
 * left out. GAIT_ENODATA when no side has both kinds. */
static int file_events(const gait_trial *t, const gait_kin_joints *j, kin_ctx *c)
{
    c->n_ev = 0;
    int kinds[3] = { 0, 0, 0 }; /* bit 1 strike, bit 2 off, per side */
    for (size_t i = 0, n = gait_trial_n_events(t); i < n && c->n_ev < c->ev_cap; i++) {
        const gait_event *e = gait_trial_event(t, i);
        if ((e->kind != GAIT_EVENT_HEEL_STRIKE && e->kind != GAIT_EVENT_TOE_OFF) ||
            (e->side != GAIT_SIDE_LEFT && e->side != GAIT_SIDE_RIGHT) || !isfinite(e->time_s))
            continue;
        double f = floor(e->time_s * j->rate_hz + 0.5);
        if (!(f >= 0) || f >= (double)j->n_frames)
            continue;
        gait_kin_event *k = &c->ev[c->n_ev++];
        k->kind = e->kind;
        k->side = e->side;
        k->frame = (size_t)f;
        k->time_s = j->start_time_s + f / j->rate_hz;
        k->source = GAIT_EVSRC_FILE;
        k->plate = -1;
        kinds[e->side] |= e->kind == GAIT_EVENT_HEEL_STRIKE ? 1 : 2;
    }
    kin_sort_events(c->ev, c->n_ev);
    return kinds[GAIT_SIDE_LEFT] == 3 || kinds[GAIT_SIDE_RIGHT] == 3 ? GAIT_OK : GAIT_ENODATA;
}

static int analyse(const gait_kin_joints *j0, const gait_trial *t, const gait_kin_options *o,
                   gait_kin_result **out, gait_error *err)
{
    gait_kin_options def;
    if (!o) {
        gait_kin_options_default(&def);
        o = &def;
    }
    if (!(o->min_stride_s > 0.0) || !(o->max_stride_s > o->min_stride_s))
        return gait_error_set(err, GAIT_EINVAL, "kinematics: stride limits %g..%g s",
                              o->min_stride_s, o->max_stride_s);
    const gait_kin_joints *j = j0;
    gait_kin_joints *rs = NULL;
    int rc;
    if (o->resample_hz > 0.0 && fabs(o->resample_hz - j0->rate_hz) > 1e-9) {
        rc = resample_joints(j0, o->resample_hz, o->max_gap_frames, &rs, err);
        if (rc != GAIT_OK)
            return rc;
        j = rs;
    }
    gait_kin_result *r = calloc(1, sizeof *r);
    if (!r) {
        gait_kin_joints_free(rs);
        return gait_error_set(err, GAIT_ENOMEM, "kinematics: no memory for the result");
    }
    r->rate = j->rate_hz;
    r->markerset = j->markerset;
    r->centres = j->centres;
    r->n_frames = j->n_frames;
    gait_kin_options oo = *o;
    if (oo.up_axis < 0) {
        oo.up_axis = j->up_axis;
        oo.up_sign = j->up_sign;
    }
    kin_ctx c;
    size_t cap = j->n_frames ? j->n_frames : 1;
    rc = kin_ctx_init(&c, &oo, j->rate_hz, cap, err);
    if (rc != GAIT_OK) {
        gait_kin_result_free(r);
        gait_kin_joints_free(rs);
        return rc;
    }
    kin_src src = {j->xyz, cap};
    kin_window w = {&src, 0, j->n_frames, NULL, j->start_time_s, NULL, NULL, NULL, NULL};
    int use_force = o->events == GAIT_EVENTS_FORCE, use_file = o->events == GAIT_EVENTS_FILE;
    if (use_file && !t) {
        rc = gait_error_set(err, GAIT_EINVAL, "kinematics: the file's events need a trial (not joints alone)");
        goto fail;
    }
    if (j->n_frames == 0) {
        rc = gait_error_set(err, GAIT_ENODATA, "%s: no frames",
                            t && gait_trial_name(t) ? gait_trial_name(t) : "joints");
        goto fail;
    }
    rc = kin_analyse(&c, &w, use_force || use_file ? NULL : result_emit, r, err);
    if (rc != GAIT_OK)
        goto fail;
    r->frame = c.frame;
    r->n_filled = c.n_filled;
    r->n_nan = c.n_nan;
    /* Force plate events (trial time; frames of the trial's own rate). */
    gait_kin_event fev[256];
    size_t nf = 0;
    if (t && gait_trial_n_plates(t) > 0 && (use_force || o->events == GAIT_EVENTS_AUTO) && !rs) {
        rc = gait_kin_force_events(t, j, o->force_threshold_n, fev, 256, &nf, err);
        if (rc != GAIT_OK)
            goto fail;
    }
    if (use_file) {
        rc = file_events(t, j, &c);
        if (rc != GAIT_OK) {
            rc = gait_error_set(err, rc, "no side has both foot strike and foot off events in the file");
            goto fail;
        }
        rc = kin_pair_strides(&c, &w, c.ev, c.n_ev, GAIT_EVSRC_FILE, result_emit, r);
        if (rc < 0) {
            rc = gait_error_set(err, rc, "kinematics: no memory for strides");
            goto fail;
        }
    }
    if (use_force) {
        c.n_ev = 0;
        for (size_t i = 0; i < nf && i < c.ev_cap; i++)
            c.ev[c.n_ev++] = fev[i];
        kin_sort_events(c.ev, c.n_ev);
        rc = kin_pair_strides(&c, &w, c.ev, c.n_ev, GAIT_EVSRC_FORCE, result_emit, r);
        if (rc < 0) {
            rc = gait_error_set(err, rc, "kinematics: no memory for strides");
            goto fail;
        }
        nf = 0;
    }
    /* Body dimensions over the whole trial at its own rate (resampling
     * would interpolate frames that no tracker measured): one walker, one
     * set of proportions for all its strides. */
    if (r->n_strides) {
        gait_body_dims dims;
        rc = gait_kin_joints_body_dims(j0, 0, j0->n_frames, &dims, err);
        if (rc != GAIT_OK)
            goto fail;
        for (size_t i = 0; i < r->n_strides; i++)
            r->strides[i].dims = dims;
    }
    r->n_events = c.n_ev + nf;
    r->events = malloc((r->n_events ? r->n_events : 1) * sizeof *r->events);
    r->sag = malloc(cap * KIN_J * 2 * sizeof *r->sag);
    r->heading = malloc(cap * 4 * sizeof *r->heading);
    if (!r->events || !r->sag || !r->heading) {
        rc = gait_error_set(err, GAIT_ENOMEM, "kinematics: no memory for the result");
        goto fail;
    }
    memcpy(r->events, c.ev, c.n_ev * sizeof *r->events);
    memcpy(r->events + c.n_ev, fev, nf * sizeof *fev);
    memcpy(r->sag, c.b.sag, j->n_frames * KIN_J * 2 * sizeof *r->sag);
    for (size_t i = 0; i < j->n_frames * KIN_J; i++)
        r->sag[2 * i + 1] -= c.frame.floor_up;
    for (size_t f = 0; f < j->n_frames; f++) {
        memcpy(r->heading + 4 * f, c.b.fwd + 3 * f, 3 * sizeof *r->heading);
        r->heading[4 * f + 3] = c.b.xsh[f];
    }
    /* the pelvis axis (PELVIS_UP) of a marker set with pelvis markers */
    if (c.present[GAIT_JOINT_PELVIS_UP]) {
        r->axis = malloc(cap * 2 * sizeof *r->axis);
        if (!r->axis) {
            rc = gait_error_set(err, GAIT_ENOMEM, "kinematics: no memory for the result");
            goto fail;
        }
        for (size_t f = 0; f < j->n_frames; f++) {
            const double *ax = &r->sag[(f * KIN_J + GAIT_JOINT_PELVIS_UP) * 2];
            r->axis[2 * f] = ax[0];
            r->axis[2 * f + 1] = ax[1];
        }
    }
    kin_ctx_cleanup(&c);
    gait_kin_joints_free(rs);
    *out = r;
    return GAIT_OK;
fail:
    kin_ctx_cleanup(&c);
    gait_kin_result_free(r);
    gait_kin_joints_free(rs);
    return rc;
}

int gait_kin_analyse_joints(const gait_kin_joints *j, const gait_kin_options *o,
                            gait_kin_result **out, gait_error *err)
{
    if (!j || !out)
        return gait_error_set(err, GAIT_EINVAL, "kinematics: NULL joints or output");
    return analyse(j, NULL, o, out, err);
}

int gait_kin_analyse_trial(const gait_trial *t, const gait_kin_options *o, gait_kin_result **out,
                           gait_error *err)
{
    if (!t || !out)
        return gait_error_set(err, GAIT_EINVAL, "kinematics: NULL trial or output");
    gait_kin_joints *j;
    int rc = gait_kin_joints_from_trial(t, o, &j, err);
    if (rc != GAIT_OK)
        return rc;
    rc = analyse(j, t, o, out, err);
    gait_kin_joints_free(j);
    if (rc != GAIT_OK && err && t && gait_trial_name(t) && *gait_trial_name(t))
        gait_error_prefix(err, "%s: ", gait_trial_name(t));
    return rc;
}

/* ---- force plates ---------------------------------------------------------- */

int gait_kin_force_events(const gait_trial *t, const gait_kin_joints *j, double threshold_n,
                          gait_kin_event *events, size_t cap, size_t *n, gait_error *err)
{
    if (!t || !j || !n || (cap && !events))
        return gait_error_set(err, GAIT_EINVAL, "force events: NULL argument");
    size_t np = gait_trial_n_plates(t), ns = gait_trial_plate_samples(t);
    double prate = gait_trial_plate_rate(t);
    size_t m = 0;
    if (np == 0 || ns == 0 || !(prate > 0.0)) {
        *n = 0;
        return GAIT_OK;
    }
    gait_sagittal_frame F;
    kin_src src = {j->xyz, j->n_frames ? j->n_frames : 1};
    int rc = kin_frame_estimate(&src, 0, j->n_frames, j->rate_hz, j->up_axis, j->up_sign, &F, err);
    if (rc != GAIT_OK)
        return rc;
    const double *up = F.up;
    for (size_t p = 0; p < np; p++) {
        const gait_force_sample *fs = gait_trial_plate_const(t, p);
        int down = 0, first = 1;
        gait_side side = GAIT_SIDE_NONE;
        for (size_t k = 0; k < ns; k++) {
            /* Vertical component of the ground reaction on the subject. */
            double fz = fs[k].force[0] * up[0] + fs[k].force[1] * up[1] + fs[k].force[2] * up[2];
            if (!isfinite(fz))
                continue;
            int now = fz > threshold_n;
            /* A load already there at the plate's first sample began before
             * the recording: no strike (its foot is still found, for its
             * toe off); one still there at the end gives no toe off. */
            int before = first && now;
            first = 0;
            if (now == down)
                continue;
            down = now;
            double tt = (double)k / prate;
            size_t f = (size_t)lround(tt * j->rate_hz);
            if (f >= j->n_frames)
                f = j->n_frames - 1;
            if (now) {
                /* Assign the contact to the foot nearest the COP (a few
                 * samples in, once the COP has settled). */
                size_t kk = k + (size_t)(0.02 * prate) < ns ? k + (size_t)(0.02 * prate) : k;
                const double *cop = fs[kk].cop;
                double best = INFINITY;
                side = GAIT_SIDE_NONE;
                for (int s = 0; s < 2 && isfinite(cop[0]); s++) {
                    gait_side sd = s == 0 ? GAIT_SIDE_LEFT : GAIT_SIDE_RIGHT;
                    const int js[3] = {gait_joint_side(GAIT_JOINT_HEEL_L, sd),
                                       gait_joint_side(GAIT_JOINT_TOE_L, sd),
                                       gait_joint_side(GAIT_JOINT_ANKLE_L, sd)};
                    double c3[3] = {0, 0, 0};
                    int cnt = 0;
                    const double *row = j->xyz + f * KIN_J * 3;
                    for (int q = 0; q < 3; q++) {
                        const double *pp = row + 3 * js[q];
                        if (isfinite(pp[0]) && isfinite(pp[1]) && isfinite(pp[2])) {
                            for (int d = 0; d < 3; d++)
                                c3[d] += pp[d];
                            cnt++;
                        }
                    }
                    if (!cnt)
                        continue;
                    double dv[3], h = 0;
                    for (int d = 0; d < 3; d++)
                        dv[d] = c3[d] / cnt - cop[d];
                    double u = dv[0] * up[0] + dv[1] * up[1] + dv[2] * up[2];
                    for (int d = 0; d < 3; d++)
                        h += (dv[d] - u * up[d]) * (dv[d] - u * up[d]);
                    if (h < best) {
                        best = h;
                        side = sd;
                    }
                }
            }
            if (side == GAIT_SIDE_NONE || before)
                continue;
            if (m < cap) {
                gait_kin_event *e = &events[m];
                e->kind = now ? GAIT_EVENT_HEEL_STRIKE : GAIT_EVENT_TOE_OFF;
                e->side = side;
                e->frame = f;
                e->time_s = j->start_time_s + tt;
                e->source = GAIT_EVSRC_FORCE;
                e->plate = (int)p;
            }
            m++;
        }
    }
    *n = m < cap ? m : cap;
    if (*n > 1)
        kin_sort_events(events, *n);
    return GAIT_OK;
}
