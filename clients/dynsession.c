/* The inverse-dynamics pipeline of one trial (dynsession.h). */
#include "dynsession.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait/io.h"

void dy_opts_default(dy_opts *o)
{
    memset(o, 0, sizeof *o);
    o->mass = NAN;
    o->file_mass = o->file_height = NAN;
    o->height = NAN;
    o->cutoff = 6.0;
    gait_kin_options_default(&o->kin);
}

/* one number field of v (at *p, up to the next comma or the end) in
 * [lo, hi] (lo itself excluded when open): 0 and *p past it, else -1 */
static int override_number(const char **p, double lo, double hi, int open, double *out)
{
    char *end;
    errno = 0;
    double x = strtod(*p, &end);
    if (end == *p || errno || (*end && *end != ',') || !isfinite(x) || x < lo || x > hi ||
        (open && x == lo))
        return -1;
    *out = x;
    *p = *end ? end + 1 : end;
    return 0;
}

int dy_parse_override(const char *v, dy_override *o, char *why, size_t cap)
{
    static const char *const sides[2] = { "l", "r" }, *const links[3] = { "thigh", "shank", "foot" };
    static const char *const field[3] = { "MASS", "COM", "INERTIA" };
    const double lo[3] = { 0.0, 0.0, 0.0 }, hi[3] = { DY_SEGMENT_MASS_MAX, 1.0, DY_SEGMENT_INERTIA_MAX };
    const char *p = v ? v : "";
    size_t len = strcspn(p, ",");
    int side = -1, link = -1;
    for (int k = 0; k < 2; k++)
        if (len == 1 && tolower((unsigned char)p[0]) == sides[k][0])
            side = k;
    if (side < 0) {
        snprintf(why, cap, "SIDE '%.*s' is not l or r", (int)(len > 16 ? 16 : len), p);
        return -1;
    }
    p += len + (p[len] == ',');
    len = strcspn(p, ",");
    for (int k = 0; k < 3; k++)
        if (len == strlen(links[k]) && !strncmp(p, links[k], len))
            link = k;
    if (link < 0) {
        snprintf(why, cap, "LINK '%.*s' is not thigh, shank or foot", (int)(len > 16 ? 16 : len), p);
        return -1;
    }
    p += len + (p[len] == ',');
    double x[3];
    for (int k = 0; k < 3; k++) {
        const char *at = p;
        len = strcspn(at, ",");
        if (!*at) {
            snprintf(why, cap, "no %s", field[k]);
            return -1;
        }
        if (override_number(&p, lo[k], hi[k], k == 0, &x[k])) {
            snprintf(why, cap, "%s '%.*s' is %s", field[k], (int)(len > 24 ? 24 : len), at,
                     k == 0 ? "not a number in (0, 50] kg"
                     : k == 1 ? "not a fraction in [0, 1]" : "not a number in [0, 10] kg m^2");
            return -1;
        }
        if (k == 2 && *p) {
            snprintf(why, cap, "'%.*s' after INERTIA", (int)(strlen(p) > 24 ? 24 : strlen(p)), p);
            return -1;
        }
    }
    if (p[-1] == ',') {
        snprintf(why, cap, "a comma after INERTIA");
        return -1;
    }
    o->side = side;
    o->link = link;
    o->seg.mass = x[0];
    o->seg.com_long = x[1];
    o->seg.com_perp = 0.0;
    o->seg.inertia = x[2];
    return 0;
}

int dy_segment_option(const char *cmd, const char *v, dy_override *over, size_t *n)
{
    static const char *const sides[2] = { "left", "right" }, *const links[3] = { "thigh", "shank", "foot" };
    char why[160] = "";
    dy_override o;
    int rc = dy_parse_override(v, &o, why, sizeof why);
    for (size_t i = 0; rc == 0 && i < *n; i++)
        if (over[i].side == o.side && over[i].link == o.link) {
            snprintf(why, sizeof why, "the %s %s given twice", sides[o.side], links[o.link]);
            rc = -1;
        }
    if (rc == 0 && *n >= DY_MAX_OVERRIDES) {
        snprintf(why, sizeof why, "more than %d", DY_MAX_OVERRIDES);
        rc = -1;
    }
    if (rc) {
        fprintf(stderr, "gait %s: --segment '%s': %s; --segment " DY_SEGMENT_SYNTAX "\n", cmd,
                v ? v : "", why);
        return -1;
    }
    over[(*n)++] = o;
    return 0;
}

void dy_free(dy_session *s)
{
    gait_dyn_result_free(s->r);
    gait_dyn_motion_release(&s->m);
    gait_kin_result_free(s->k);
    gait_trial_free(s->t);
}

/* Mean total vertical plate force / g, only when the plates carry the
 * subject all the time (a treadmill, an OpenSim GRF file): at least 98 %
 * of the samples above 20 N in total; else NaN. */
static double mass_from_plates(const gait_trial *t, const gait_dyn_plane *pl)
{
    size_t np = gait_trial_n_plates(t), ns = gait_trial_plate_samples(t);
    if (np == 0 || ns == 0)
        return NAN;
    double s = 0.0;
    size_t loaded = 0;
    for (size_t k = 0; k < ns; k++) {
        double fz = 0.0;
        for (size_t p = 0; p < np; p++) {
            const gait_force_sample *f = &gait_trial_plate_const(t, p)[k];
            if (isfinite(f->force[0]) && isfinite(f->force[1]) && isfinite(f->force[2]))
                fz += f->force[0] * pl->up[0] + f->force[1] * pl->up[1] + f->force[2] * pl->up[2];
        }
        s += fz;
        loaded += fz > 20.0;
    }
    if ((double)loaded < 0.98 * (double)ns)
        return NAN;
    double m = s / (double)ns / 9.81;
    return m > 20.0 && m < 250.0 ? m : NAN;
}

double dy_body_mass(const gait_trial *t, double given, double file_mass, const gait_dyn_plane *pl,
                    const char **source)
{
    double fm, fh;
    gait_trial_subject(t, &fm, &fh);
    double mass = given;
    *source = "given";
    if (!(mass > 0.0) && file_mass > 0.0) {
        mass = file_mass;
        *source = "subject file";
    }
    if (!(mass > 0.0)) {
        mass = fm;
        *source = "file";
    }
    if (!(mass > 0.0) && pl) {
        mass = mass_from_plates(t, pl);
        *source = "plates";
    }
    if (!(mass > 0.0)) {
        mass = 70.0;
        *source = "assumed";
    }
    return mass;
}

void dy_kin_options(const dy_opts *o, gait_kin_options *ko)
{
    *ko = o->kin;
    if (o->cutoff > 0.0)
        ko->cutoff_hz = o->cutoff;
}

static int solve(dy_session *s, const dy_opts *o, gait_error *err);

int dy_run(dy_session *s, const dy_opts *o, gait_error *err)
{
    int rc = gait_trial_read(s->path, &s->t, err);
    if (rc)
        return rc;
    if (o->forces) {
        rc = gait_trial_attach_grf(s->t, o->forces, err);
        if (rc)
            return rc;
    }
    gait_kin_options ko;
    dy_kin_options(o, &ko);
    rc = gait_kin_analyse_trial(s->t, &ko, &s->k, err);
    if (rc)
        return rc;
    return solve(s, o, err);
}

int dy_run_trial(dy_session *s, gait_trial *t, gait_kin_result *k, const dy_opts *o,
                 gait_error *err)
{
    s->t = t;
    s->k = k;
    if (o->forces)
        return gait_error_set(err, GAIT_EINVAL, "dy_run_trial: a GRF file needs dy_run");
    return solve(s, o, err);
}

/* motion, body, Newton-Euler and the strides of s->k */
static int solve(dy_session *s, const dy_opts *o, gait_error *err)
{
    int rc;
    rc = gait_dyn_motion_from_kin(s->k, &s->m, &s->plane, err);
    const gait_dyn_plane pl = s->plane;
    if (rc)
        return rc;
    s->m.start_time_s = gait_trial_start_time(s->t);
    /* the subject: as given, else as the lab's model stored it in a C3D
     * file, else (mass) the plates' mean load when they carry the walker
     * throughout, else a default, reported as assumed */
    double height = o->height, fm, fh;
    gait_trial_subject(s->t, &fm, &fh);
    if (!(height > 0.0))
        height = o->file_height;
    double mass = dy_body_mass(s->t, o->mass, o->file_mass, &pl, &s->mass_source);
    s->mass_assumed = !strcmp(s->mass_source, "assumed");
    s->height_m = height > 0.0 ? height : fh > 0.0 ? fh : 1.75;
    rc = gait_dyn_body_default(&s->body, 7, o->table, s->height_m, mass, err);
    if (rc)
        return rc;
    for (size_t i = 0; i < o->n_over; i++)
        s->body.leg[o->over[i].side][o->over[i].link] = o->over[i].seg;
    s->body.mass = mass > s->body.mass ? mass : s->body.mass;
    gait_dyn_options dop;
    gait_dyn_options_default(&dop);
    /* the kinematics pipeline already filtered the joints: differentiate
     * them as they are, filter only the forces alike */
    dop.kin_cutoff_hz = 0.0;
    dop.force_cutoff_hz = o->cutoff > 0.0 ? o->cutoff : 6.0;
    rc = gait_dyn_solve(&s->body, &s->m, s->t, &pl, &dop, &s->r, err);
    if (rc)
        return rc;
    const gait_sagittal_frame *fr = gait_kin_result_frame(s->k);
    int treadmill = fr && fr->treadmill;
    s->treadmill = treadmill;
    size_t ns = gait_kin_result_n_strides(s->k);
    s->n = 0;
    for (size_t i = 0; i < ns && s->n < DY_MAX_STRIDES; i++) {
        const gait_stride *st = gait_kin_result_stride(s->k, i);
        /* the double step, in the belt's frame on a treadmill: the
         * kinematics' one estimate (stride length plus the belt's travel) */
        double L = st->st.stride_length_m;
        gait_error e2;
        if (treadmill && !(st->quality.flags & GAIT_STRIDE_TREADMILL)) {
            if (s->n_rejected++ == 0)
                snprintf(s->first_reject, sizeof s->first_reject,
                         "stride %zu: no belt speed on the treadmill", i);
            continue;
        }
        if (!(L > 0.0)) {
            if (s->n_rejected++ == 0)
                snprintf(s->first_reject, sizeof s->first_reject,
                         "stride %zu: no stride length", i);
            continue;
        }
        if (gait_dyn_stride(s->r, &s->body, st->start_frame, st->end_frame, L,
                            treadmill ? 0.0 : NAN, &s->s[s->n], &e2)) {
            if (s->n_rejected++ == 0)
                snprintf(s->first_reject, sizeof s->first_reject, "%s", e2.msg);
            continue;
        }
        s->side[s->n] = st->side;
        s->n++;
    }
    return GAIT_OK;
}


int dy_trial_foot_forces(gait_trial *t, const gait_kin_options *ko, size_t n_frames,
                         double rate_hz, double **out, gait_error *err)
{
    *out = NULL;
    if (gait_trial_n_plates(t) == 0)
        return GAIT_OK;
    gait_kin_result *k = NULL;
    int rc = gait_kin_analyse_trial(t, ko, &k, err); /* NULL: the defaults */
    if (rc)
        return rc;
    dy_session *s = calloc(1, sizeof *s);
    double *foot = NULL, *res = NULL;
    if (!s) {
        gait_kin_result_free(k);
        return gait_error_set(err, GAIT_ENOMEM, "foot forces: out of memory");
    }
    dy_opts dop;
    dy_opts_default(&dop);
    s->path = "trial";
    rc = dy_run_trial(s, t, k, &dop, err); /* s holds k now; t is given back below */
    size_t nk = s->m.n_frames, per = 2 * GAIT_DYN_FOOT_VALUES;
    if (!rc && (!(foot = malloc(nk * per * sizeof *foot)) ||
                !(res = malloc(n_frames * per * sizeof *res))))
        rc = gait_error_set(err, GAIT_ENOMEM, "foot forces: out of memory");
    if (!rc)
        rc = gait_dyn_foot_forces(t, &s->plane, &s->m, s->r, foot, err);
    for (size_t i = 0; !rc && i < n_frames; i++) {
        /* the kinematics' frames onto the trial's, by time */
        long q = lround((double)i / rate_hz * s->m.rate_hz);
        for (size_t c = 0; c < per; c++)
            res[i * per + c] = q >= 0 && (size_t)q < nk ? foot[(size_t)q * per + c] : NAN;
    }
    s->t = NULL; /* the caller's */
    dy_free(s);
    free(s);
    free(foot);
    if (rc) {
        free(res);
        return rc;
    }
    *out = res;
    return GAIT_OK;
}
