/* Subject-specific 7-link parameters by MPC-driven simulation and
 * Levenberg-Marquardt. The equations are in gait/fit.h. */
#include "gait/fit.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/kin.h"
#include "gait/model.h"
#include "gait/sim.h"
#include "fit/fit_internal.h"

/* the fastest treadmill belt taken (m/s): a faster one is a measurement
 * gone wrong, treated as unknown */
#define GAIT_FIT_BELT_MAX 10.0

/* ---------------------------------------------------------------------- */

void gait_fit_options_default(gait_fit_options *o)
{
    memset(o, 0, sizeof *o);
    o->mass_kg = 70.0;
    o->control_hz = 50.0;
    o->plant_hz = 500.0;
    o->horizon = 10;
    o->limits = 0;
    o->fit_poses = 1;
    o->mid_keyframe = 2;
    o->use_positions = 1;
    o->sigma_angle_deg = 2.0;
    o->sigma_pos_cm = 2.0;
    o->prior_mass_log = 0.2;
    o->prior_rho_mean = 8.0;
    o->prior_rho_sd = 1.5;
    o->prior_time_log = 0.15;
    o->prior_pose_deg = 3.0;
    o->max_iter = 15;
    o->tol = 1e-3;
    o->max_step_s = 1.2;
    o->fine_control = 5;
}

const char *gait_fit_status_name(gait_fit_status s)
{
    switch (s) {
    case GAIT_FIT_CONVERGED: return "converged";
    case GAIT_FIT_MAX_ITER: return "iteration limit";
    case GAIT_FIT_SIM_FAILED: return "simulation failed";
    case GAIT_FIT_SINGULAR: return "singular";
    case GAIT_FIT_CANCELLED: return "cancelled";
    }
    return "?";
}

static const char *const param_names[NP] = {
    "thigh_mass_log", "shank_mass_log", "foot_mass_log", "track_effort_log10",
    "step_time_a_log", "step_time_b_log",
    "pose_a_trunk", "pose_a_thigh1", "pose_a_thigh2", "pose_a_shank1", "pose_a_shank2",
    "pose_b_trunk", "pose_b_thigh1", "pose_b_thigh2", "pose_b_shank1", "pose_b_shank2",
};

const char *gait_fit_param_name(size_t i) { return i < NP ? param_names[i] : NULL; }

static const char *const feature_names[GAIT_FIT_N_FEATURES] = {
    "thigh_mass_log", "shank_mass_log", "foot_mass_log", "track_effort_log10",
    "step_time_a_log", "step_time_b_log", "step_time_a_froude", "step_time_b_froude",
};

const char *gait_fit_feature_name(size_t i)
{
    return i < GAIT_FIT_N_FEATURES ? feature_names[i] : NULL;
}

double fit_prior_mean(const gait_fit *f, size_t i)
{
    return i == GAIT_FIT_P_TRACK_EFFORT ? f->o.prior_rho_mean : 0.0;
}

double fit_prior_sd(const gait_fit *f, size_t i)
{
    if (i <= GAIT_FIT_P_SHANK_MASS)
        return f->o.prior_mass_log;
    if (i == GAIT_FIT_P_FOOT_MASS)
        return 1.5 * f->o.prior_mass_log; /* feet: tables disagree most */
    if (i == GAIT_FIT_P_TRACK_EFFORT)
        return f->o.prior_rho_sd;
    if (i <= GAIT_FIT_P_STEP_TIME_B)
        return f->o.prior_time_log;
    return f->o.prior_pose_deg * DEG;
}

/* Box bounds (projected LM steps): beyond them the fit would explain model
 * error by absurd bodies (a foot of 6 kg, a walker that stops tracking). */
void fit_bounds(size_t i, double *lo, double *hi)
{
    if (i <= GAIT_FIT_P_FOOT_MASS)
        *lo = -0.7, *hi = 0.7; /* a factor 2 either way */
    else if (i == GAIT_FIT_P_TRACK_EFFORT)
        *lo = 3.0, *hi = 13.0;
    else if (i <= GAIT_FIT_P_STEP_TIME_B)
        *lo = -0.4, *hi = 0.4;
    else
        *lo = -15 * DEG, *hi = 15 * DEG;
}

int fit_is_free(const gait_fit *f, size_t i)
{
    if (i == GAIT_FIT_P_FOOT_MASS && f->body.variant == 5)
        return 0; /* no feet: their mass is in the shanks' */
    return i < GAIT_FIT_P_POSE_A || f->o.fit_poses;
}

void gait_fit_body_default(gait_fit_body *b)
{
    memset(b, 0, sizeof *b);
    b->variant = 7;
    b->prosthetic_side = GAIT_SIDE_NONE;
}

int gait_fit_set_body(gait_fit *f, const gait_fit_body *b, gait_error *err)
{
    gait_fit_body def;
    gait_fit_body_default(&def);
    if (!f)
        return gait_error_set(err, GAIT_EINVAL, "fit body: NULL workspace");
    if (!b)
        b = &def;
    gait_fit_body nb = *b;
    if (!nb.variant)
        nb.variant = 7;
    if (nb.variant != 5 && nb.variant != 7)
        return gait_error_set(err, GAIT_EINVAL, "fit body: variant %d (5 or 7 links)", nb.variant);
    if (nb.mass_kg != 0.0 && !(nb.mass_kg >= 10.0 && nb.mass_kg <= 400.0))
        return gait_error_set(err, GAIT_EINVAL, "fit body: mass %g kg (10..400, or 0 for the options')",
                              nb.mass_kg);
    if (nb.prosthetic_mask & ~((1u << GAIT_FIT_N_LINKS) - 1u))
        return gait_error_set(err, GAIT_EINVAL, "fit body: prosthetic mask 0x%x (thigh, shank, foot: 0x7)",
                              nb.prosthetic_mask);
    if (nb.prosthetic_mask && nb.prosthetic_side != GAIT_SIDE_LEFT && nb.prosthetic_side != GAIT_SIDE_RIGHT)
        return gait_error_set(err, GAIT_EINVAL, "fit body: prosthetic segments without a side (%d)",
                              nb.prosthetic_side);
    static const char *const link_name[GAIT_FIT_N_LINKS] = { "thigh", "shank", "foot" };
    for (int l = 0; l < GAIT_FIT_N_LINKS; l++) {
        const gait_fit_prosthetic_segment *ps = &nb.prosthetic[l];
        if (!(nb.prosthetic_mask & (1u << l)))
            continue;
        if (!(ps->mass_kg > 0.0 && ps->mass_kg < 100.0) || !(ps->com_fraction >= 0.0 && ps->com_fraction <= 1.0) ||
            !(ps->inertia_kgm2 >= 0.0 && ps->inertia_kgm2 < 100.0))
            return gait_error_set(err, GAIT_EINVAL,
                                  "fit body: prosthetic %s: mass %g kg, centre of mass %g, inertia %g kg m^2 "
                                  "(mass > 0, fraction 0..1, inertia >= 0)",
                                  link_name[l], ps->mass_kg, ps->com_fraction, ps->inertia_kgm2);
    }
    if (nb.variant == 5 && (nb.prosthetic_mask & (1u << GAIT_FIT_LINK_FOOT)) &&
        !(nb.prosthetic_mask & (1u << GAIT_FIT_LINK_SHANK)))
        return gait_error_set(err, GAIT_EINVAL,
                              "fit body: 5 links lump the foot into the shank: a prosthetic foot needs the "
                              "prosthetic shank it joins");
    if (!nb.prosthetic_mask)
        nb.prosthetic_side = GAIT_SIDE_NONE;
    f->body = nb;
    f->loaded = 0;
    return GAIT_OK;
}

void gait_fit_prior(const gait_fit *f, double *theta)
{
    for (size_t i = 0; i < NP; i++)
        theta[i] = f ? fit_prior_mean(f, i) : 0.0;
}

/* ---------------------------------------------------------------------- */

void gait_fit_cleanup(gait_fit *f)
{
    if (!f)
        return;
    for (int k = 0; k < 2; k++) {
        gait_sim_cleanup(f->sims[k]);
        gait_model_free(f->ms[k]);
    }
    free(f->stride);
    free(f->pred);
    free(f->obs_mem);
    free(f->scratch);
    free(f->r);
    free(f->rt);
    free(f->rp);
    free(f->J);
    free(f);
}

int gait_fit_setup(gait_fit **out, const gait_fit_options *o, gait_error *err)
{
    if (!out)
        return gait_error_set(err, GAIT_EINVAL, "fit setup: NULL argument");
    gait_fit_options def;
    gait_fit_options_default(&def);
    if (!o)
        o = &def;
    if (!(o->mass_kg > 10 && o->mass_kg < 400) || !(o->control_hz >= 10 && o->control_hz <= 500) ||
        !(o->plant_hz >= o->control_hz) || o->horizon < 2 || o->horizon > 100 ||
        !(o->sigma_angle_deg > 0) || !(o->sigma_pos_cm > 0) || !(o->prior_mass_log > 0) ||
        !(o->prior_rho_sd > 0) || !isfinite(o->prior_rho_mean) || !(o->prior_time_log > 0) ||
        !(o->prior_pose_deg > 0) || o->max_iter < 1 || !(o->tol > 0) ||
        !(o->max_step_s > 0.1 && o->max_step_s <= 3.0) || o->mid_keyframe < 0 || o->mid_keyframe > 3 ||
        o->fine_control < 1 || o->fine_control > 10 || (o->stance_knee_held != 0 && o->stance_knee_held != 1))
        return gait_error_set(err, GAIT_EINVAL,
                              "fit setup: options out of range (mass 10..400 kg, control 10..500 Hz, "
                              "plant >= control, horizon 2..100, positive sigmas and priors, 0..3 keyframes, "
                              "fine control 1..10, stance_knee_held 0 or 1)");
    gait_fit *f = calloc(1, sizeof *f);
    if (!f)
        return gait_error_set(err, GAIT_ENOMEM, "fit setup: out of memory");
    f->o = *o;
    f->mult = 1;
    gait_fit_body_default(&f->body);
    f->n_max = (size_t)ceil(o->max_step_s * o->control_hz) + 2;
    f->rows = 2 * f->n_max * ROWS_PER_SAMPLE + NP;
    f->stride = malloc(sizeof *f->stride);
    f->pred = malloc(sizeof *f->pred);
    f->obs_mem = malloc(2 * f->n_max * ROWS_PER_SAMPLE * sizeof(double));
    f->scratch = malloc(GAIT_STRIDE_MAX_RAW * sizeof(double));
    f->r = calloc(f->rows, sizeof(double));
    f->rt = calloc(f->rows, sizeof(double));
    f->rp = calloc(f->rows, sizeof(double));
    f->J = calloc(f->rows * NP, sizeof(double));
    if (!f->stride || !f->pred || !f->obs_mem || !f->scratch || !f->r || !f->rt || !f->rp || !f->J) {
        gait_fit_cleanup(f);
        return gait_error_set(err, GAIT_ENOMEM, "fit setup: out of memory");
    }
    for (int k = 0; k < 2; k++) {
        f->st[k].ang = f->obs_mem + (size_t)k * f->n_max * ROWS_PER_SAMPLE;
        f->st[k].pos = f->st[k].ang + f->n_max * NQ;
        f->st[k].row0 = (size_t)k * f->n_max * ROWS_PER_SAMPLE;
    }
    *out = f;
    return GAIT_OK;
}

/* ---------------------------------------------------------------------- *
 * Observations
 * ---------------------------------------------------------------------- */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* median over the raw samples of |p_a - p_b| (NaN when too few) */
static double median_dist(const gait_stride *s, int a, int b, double *tmp)
{
    size_t n = 0;
    for (size_t i = 0; i < s->n_raw; i++) {
        double dx = s->raw_xy[i][b][0] - s->raw_xy[i][a][0], dy = s->raw_xy[i][b][1] - s->raw_xy[i][a][1];
        double d = sqrt(dx * dx + dy * dy);
        if (isfinite(d))
            tmp[n++] = d;
    }
    if (n < 3)
        return NAN;
    qsort(tmp, n, sizeof *tmp, cmp_double);
    return tmp[n / 2];
}

/* Segment curve value (deg) at stride fraction phi, linear between the 101
 * points; phi wraps (the cycle is periodic). */
static double curve_at(const double *c, double phi)
{
    phi -= floor(phi);
    double u = phi * (GAIT_STRIDE_POINTS - 1);
    size_t i = (size_t)u;
    if (i >= GAIT_STRIDE_POINTS - 1)
        return c[GAIT_STRIDE_POINTS - 1];
    double w = u - (double)i;
    return (1 - w) * c[i] + w * c[i + 1];
}

static int curve_finite(const double *c)
{
    for (size_t i = 0; i < GAIT_STRIDE_POINTS; i++)
        if (!isfinite(c[i]))
            return 0;
    return 1;
}

/* kin segment of a model angle for a step with the given stance side */
static int kin_seg(int q, gait_side stance)
{
    gait_side side = (q == 0) ? GAIT_SIDE_NONE : ((q % 2 == 1) ? stance
                                                  : (stance == GAIT_SIDE_LEFT ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT));
    if (q == 0)
        return GAIT_KIN_SEG_TRUNK;
    int base = side == GAIT_SIDE_LEFT ? GAIT_SEG_THIGH_L : GAIT_SEG_THIGH_R;
    return base + (q - 1) / 2; /* thigh, shank, foot */
}

/* observed angle (rad) of model coordinate q at stride fraction phi;
 * NaN when unobserved. sym: the segments of side `other` come from the
 * stride side's shifted by half a cycle. */
static double obs_angle(const gait_fit *f, const gait_stride *s, int q, gait_side stance, double phi)
{
    int seg = kin_seg(q, stance);
    if ((f->flags & GAIT_FIT_FLAG_SYMMETRY) && q > 0) {
        int own = s->side == GAIT_SIDE_LEFT ? GAIT_SEG_THIGH_L : GAIT_SEG_THIGH_R;
        int base = seg >= GAIT_SEG_THIGH_R ? GAIT_SEG_THIGH_R : GAIT_SEG_THIGH_L;
        if (base != own) {
            seg = own + (seg - base);
            phi += 0.5;
        }
    }
    if ((f->flags & (GAIT_FIT_FLAG_NO_FEET | GAIT_FIT_FLAG_5_LINK)) && (q == 5 || q == 6))
        return NAN;
    return curve_at(s->segment_deg[seg], phi) * DEG;
}

/* observed joint of a simulated point for a step (-1: not compared) */
static int obs_joint(const gait_fit *f, int p, gait_side stance, gait_side swing)
{
    int no_feet = (f->flags & (GAIT_FIT_FLAG_NO_FEET | GAIT_FIT_FLAG_5_LINK)) != 0;
    switch (p) {
    case GAIT_SIM_PT_HIP: return GAIT_JOINT_PELVIS;
    case GAIT_SIM_PT_KNEE1: return gait_joint_side(GAIT_JOINT_KNEE_L, stance);
    case GAIT_SIM_PT_KNEE2: return gait_joint_side(GAIT_JOINT_KNEE_L, swing);
    case GAIT_SIM_PT_ANKLE1: return gait_joint_side(GAIT_JOINT_ANKLE_L, stance);
    case GAIT_SIM_PT_ANKLE2: return gait_joint_side(GAIT_JOINT_ANKLE_L, swing);
    case GAIT_SIM_PT_HEEL1: return no_feet ? -1 : gait_joint_side(GAIT_JOINT_HEEL_L, stance);
    case GAIT_SIM_PT_HEEL2: return no_feet ? -1 : gait_joint_side(GAIT_JOINT_HEEL_L, swing);
    case GAIT_SIM_PT_TOE1: return no_feet ? -1 : gait_joint_side(GAIT_JOINT_TOE_L, stance);
    case GAIT_SIM_PT_TOE2: return no_feet ? -1 : gait_joint_side(GAIT_JOINT_TOE_L, swing);
    default: return -1; /* trunk top: the model's HAT length is not the neck */
    }
}

/* raw position of joint j at time t (s from the stride's start), linear */
static void raw_at(const gait_stride *s, int j, double t, double xy[2])
{
    xy[0] = xy[1] = NAN;
    if (j < 0 || s->n_raw < 2 || !(s->raw_dt_s > 0))
        return;
    double u = t / s->raw_dt_s;
    if (u < 0 || u > (double)(s->n_raw - 1))
        return;
    size_t i = (size_t)u;
    if (i >= s->n_raw - 1)
        i = s->n_raw - 2;
    double w = u - (double)i;
    for (int k = 0; k < 2; k++)
        xy[k] = (1 - w) * s->raw_xy[i][j][k] + w * s->raw_xy[i + 1][j][k];
}

/* On a treadmill the stance foot rides the belt backwards at v_b while
 * the model's stays pinned: the joint paths are compared in the belt's
 * frame, x_b(t) = x(t) + v_b (t - t_0) (the frame moves uniformly, so the
 * dynamics and the angles are the same). v_b of stride s: 0 over ground,
 * NaN (the paths dropped) for a belt the kinematics could not measure
 * (NaN, the treadmill flag then unset) or one beyond GAIT_FIT_BELT_MAX. */
static double belt_speed(const gait_stride *s)
{
    double v = s->st.belt_speed_m_s;
    if (!(s->quality.flags & GAIT_STRIDE_TREADMILL) && !isnan(v))
        return 0.0;
    return v >= 0.0 && v <= GAIT_FIT_BELT_MAX ? v : NAN;
}

int gait_fit_update(gait_fit *f, const gait_stride *s, gait_error *err)
{
    if (!f || !s)
        return gait_error_set(err, GAIT_EINVAL, "fit update: NULL argument");
    /* a failed update leaves no stride loaded (the old one is overwritten) */
    f->loaded = 0;
    if (s->side != GAIT_SIDE_LEFT && s->side != GAIT_SIDE_RIGHT)
        return gait_error_set(err, GAIT_EINVAL, "fit update: stride side %d", (int)s->side);
    double T = s->st.stride_time_s;
    if (!isfinite(T) || !isfinite(s->raw_dt_s))
        return gait_error_set(err, GAIT_ENONFINITE, "fit update: stride time %g s, raw step %g s", T,
                              s->raw_dt_s);
    if (!(T >= 0.4) || s->n_raw < 4)
        return gait_error_set(err, GAIT_ENODATA,
                              "fit update: stride too short (%g s, %zu raw samples; need >= 0.4 s, 4)",
                              T, s->n_raw);
    if (T > 4.0 || s->n_raw > GAIT_STRIDE_MAX_RAW)
        return gait_error_set(err, GAIT_ERANGE, "fit update: stride of %g s, %zu raw samples", T, s->n_raw);
    gait_side side = s->side, other = side == GAIT_SIDE_LEFT ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
    int own = side == GAIT_SIDE_LEFT ? GAIT_SEG_THIGH_L : GAIT_SEG_THIGH_R;
    int opp = side == GAIT_SIDE_LEFT ? GAIT_SEG_THIGH_R : GAIT_SEG_THIGH_L;
    for (int k = 0; k < 2; k++) {
        const double *c = s->segment_deg[own + k];
        for (size_t i = 0; i < GAIT_STRIDE_POINTS; i++)
            if (!isfinite(c[i]))
                return gait_error_set(err, GAIT_ENONFINITE, "fit update: %s angle NaN at %zu %% of the stride",
                                      gait_kin_segment_name(own + k), i);
    }
    unsigned flags = 0;
    if (!curve_finite(s->segment_deg[opp]) || !curve_finite(s->segment_deg[opp + 1]))
        flags |= GAIT_FIT_FLAG_SYMMETRY;
    if (!curve_finite(s->segment_deg[GAIT_KIN_SEG_TRUNK]))
        flags |= GAIT_FIT_FLAG_NO_TRUNK;
    if ((s->quality.flags & GAIT_STRIDE_NO_HEEL) || !curve_finite(s->segment_deg[own + 2]))
        flags |= GAIT_FIT_FLAG_NO_FEET;
    if (f->body.variant == 5)
        flags |= GAIT_FIT_FLAG_5_LINK;
    if (f->body.prosthetic_mask)
        flags |= GAIT_FIT_FLAG_PROSTHESIS;
    double belt = belt_speed(s);
    if ((s->quality.flags & GAIT_STRIDE_TREADMILL) || isnan(s->st.belt_speed_m_s))
        flags |= GAIT_FIT_FLAG_TREADMILL;
    /* events: the two single-support phases */
    double fo = s->foot_off, ofo = s->opp_foot_off, ofs = s->opp_foot_strike;
    if (!(fo > 0.3 && fo < 0.9))
        fo = 0.62, flags |= GAIT_FIT_FLAG_DEFAULT_EVENTS;
    if (!(ofs > 0.2 && ofs < fo) || !(ofo >= 0 && ofo < ofs)) {
        ofs = 0.5;
        ofo = fo - 0.5 > 0.02 ? fo - 0.5 : 0.02;
        flags |= GAIT_FIT_FLAG_DEFAULT_EVENTS;
    }
    f->flags = flags;
    /* lengths: medians of the joint distances over the stride */
    double *tmp = f->scratch;
    int hip = gait_joint_side(GAIT_JOINT_HIP_L, side), knee = gait_joint_side(GAIT_JOINT_KNEE_L, side);
    int ank = gait_joint_side(GAIT_JOINT_ANKLE_L, side), heel = gait_joint_side(GAIT_JOINT_HEEL_L, side);
    int toe = gait_joint_side(GAIT_JOINT_TOE_L, side);
    double thigh = median_dist(s, hip, knee, tmp);
    if (!isfinite(thigh))
        thigh = median_dist(s, GAIT_JOINT_PELVIS, knee, tmp);
    double shank = median_dist(s, knee, ank, tmp);
    double trunk = median_dist(s, GAIT_JOINT_PELVIS, GAIT_JOINT_NECK, tmp);
    if (!isfinite(thigh) || !isfinite(shank))
        return gait_error_set(err, GAIT_ENONFINITE, "fit update: %s thigh or shank length not measurable",
                              side == GAIT_SIDE_LEFT ? "left" : "right");
    double leg = thigh + shank, H = leg / 0.491;
    gait_sim_body body;
    memset(&body, 0, sizeof body);
    body.mass_kg = f->body.mass_kg > 0.0 ? f->body.mass_kg : f->o.mass_kg;
    body.thigh_m = thigh;
    body.shank_m = shank;
    body.trunk_m = trunk;
    double foot = (flags & GAIT_FIT_FLAG_NO_FEET) ? NAN : median_dist(s, heel, toe, tmp);
    if (!(foot > 0.08 && foot < 0.45))
        foot = 0.152 * H; /* Winter Fig. 4.1 */
    body.foot_m = foot;
    if (!(flags & GAIT_FIT_FLAG_NO_FEET)) {
        /* the ankle in the foot: along heel->toe and above that line */
        size_t na = 0, nb = 0;
        double *ta = tmp, along[GAIT_STRIDE_MAX_RAW];
        for (size_t i = 0; i < s->n_raw; i++) {
            const double *h = s->raw_xy[i][heel], *t = s->raw_xy[i][toe], *a = s->raw_xy[i][ank];
            double ux = t[0] - h[0], uy = t[1] - h[1], L = sqrt(ux * ux + uy * uy);
            double ax = a[0] - h[0], ay = a[1] - h[1];
            if (!(L > 0) || !isfinite(ax) || !isfinite(ay))
                continue;
            along[na++] = (ax * ux + ay * uy) / L;
            ta[nb++] = (ux * ay - uy * ax) / L;
        }
        if (na >= 3) {
            qsort(along, na, sizeof *along, cmp_double);
            qsort(ta, nb, sizeof *ta, cmp_double);
            body.ankle_in_foot[0] = along[na / 2];
            body.ankle_in_foot[1] = ta[nb / 2];
        }
    }
    gait_model *m = NULL;
    int rc = gait_sim_model_create(&m, f->body.variant, &body, 0.5, 1, err);
    if (rc)
        return gait_error_prefix(err, "fit update: ");
    f->base = *gait_model_get_spec(m);
    gait_model_free(m);
    f->lengths[0] = trunk;
    f->lengths[1] = thigh;
    f->lengths[2] = shank;
    f->lengths[3] = foot;
    f->leg_m = leg;
    /* the two steps */
    double ph[2][2] = { { ofo, ofs }, { fo, 1.0 } };
    gait_side stance[2] = { side, other };
    double dtc = 1.0 / f->o.control_hz;
    for (int k = 0; k < 2; k++) {
        fit_step *p = &f->st[k];
        p->stance = stance[k];
        p->swing = stance[k] == GAIT_SIDE_LEFT ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        p->phi0 = ph[k][0];
        p->phi1 = ph[k][1];
        p->t0 = p->phi0 * T;
        p->D = (p->phi1 - p->phi0) * T;
        if (p->D < 4 * dtc)
            return gait_error_set(err, GAIT_ENODATA,
                                  "fit update: single-support phase %c too short (%.3f s < %g control steps)",
                                  'A' + k, p->D, 4.0);
        if (p->D > f->o.max_step_s)
            return gait_error_set(err, GAIT_ERANGE, "fit update: single-support phase %c of %.3f s (max %g s)",
                                  'A' + k, p->D, f->o.max_step_s);
        p->n = (size_t)floor(p->D / dtc + 1e-9) + 1;
        if (p->n > f->n_max)
            p->n = f->n_max;
        double hphi = 0.01;
        for (int q = 0; q < NQ; q++) {
            double a0 = obs_angle(f, s, q, p->stance, p->phi0), a1 = obs_angle(f, s, q, p->stance, p->phi1);
            /* z'(t0) by the second-order backward difference: it uses the
             * phase before the step only (the double support) */
            double am = obs_angle(f, s, q, p->stance, p->phi0 - hphi);
            double am2 = obs_angle(f, s, q, p->stance, p->phi0 - 2 * hphi);
            double v = (3 * a0 - 4 * am + am2) / (2 * hphi * T);
            if (q == 5 && !isfinite(a0)) {
                /* feet unobserved: the stance foot flat and still, the swing
                 * foot square to its shank, moving with it */
                a0 = a1 = v = 0.0;
            } else if (q == 6 && !isfinite(a0)) {
                a0 = p->z0[4];
                a1 = p->zT[4];
                v = p->zd0[4];
            } else if (q == 0 && !isfinite(a0)) {
                a0 = a1 = v = 0.0;
            }
            int nk = f->o.mid_keyframe;
            for (int j = 0; j < nk; j++) {
                double phk = p->phi0 + (p->phi1 - p->phi0) * (double)(j + 1) / (double)(nk + 1);
                double amid = obs_angle(f, s, q, p->stance, phk);
                if (q == 5 && !isfinite(amid))
                    amid = 0.0;
                else if (q == 6 && !isfinite(amid))
                    amid = p->zM[j][4];
                else if (q == 0 && !isfinite(amid))
                    amid = 0.0;
                p->zM[j][q] = amid;
            }
            p->z0[q] = a0;
            p->zT[q] = a1;
            p->zd0[q] = isfinite(v) ? v : 0.0;
        }
        p->n_ang = p->n_pos = 0;
        p->ref_velocity = 0;
        for (size_t i = 0; i < p->n; i++) {
            double phi = p->phi0 + (double)i * dtc / T;
            for (int q = 0; q < NQ; q++) {
                double a = obs_angle(f, s, q, p->stance, phi);
                p->ang[i * NQ + (size_t)q] = a;
                p->n_ang += isfinite(a) && i > 0;
            }
            for (int q = 0; q < NPT; q++) {
                double xy[2];
                raw_at(s, f->o.use_positions ? obs_joint(f, q, p->stance, p->swing) : -1,
                       p->t0 + (double)i * dtc, xy);
                xy[0] += belt * (double)i * dtc;
                p->pos[(i * NPT + (size_t)q) * 2] = xy[0];
                p->pos[(i * NPT + (size_t)q) * 2 + 1] = xy[1];
                p->n_pos += (isfinite(xy[0]) && isfinite(xy[1]) && i > 0) ? 2 : 0;
            }
        }
    }
    *f->stride = *s;
    f->cache_valid[0] = f->cache_valid[1] = 0;
    f->mult = 1;
    f->loaded = 1;
    return GAIT_OK;
}

/* ---------------------------------------------------------------------- *
 * Forward model
 * ---------------------------------------------------------------------- */

/* The body's mass (kg) */
static double body_mass(const gait_fit *f)
{
    return f->body.mass_kg > 0.0 ? f->body.mass_kg : f->o.mass_kg;
}

/* A prosthetic link l in place of the table's segment p (its measured
 * length kept): mass m, centre of mass c L along the proximal -> distal
 * axis (a foot: ankle -> toe tip, the sole's distal end heel + (L, 0)),
 * inertia I about it. With 5 links the foot (l = 2) is lumped at the ankle
 * into the shank p, as gait_model_spec_default lumps the table's
 * (gait_model_segment_lump_distal). */
static void put_prosthetic(gait_segment_params *p, int l, int variant, const gait_fit_prosthetic_segment *ps)
{
    if (l == GAIT_FIT_LINK_FOOT && variant == 5) {
        gait_model_segment_lump_distal(p, ps->mass_kg);
        return;
    }
    double tip[2] = { p->length, 0.0 };
    if (l == GAIT_FIT_LINK_FOOT) {
        tip[0] = p->heel[0] + p->length;
        tip[1] = p->heel[1];
    }
    p->mass = ps->mass_kg;
    p->com[0] = ps->com_fraction * tip[0];
    p->com[1] = ps->com_fraction * tip[1];
    p->inertia = ps->inertia_kgm2;
}

/* Model and MPC workspace of step k for the shared parameters: the table's
 * biological masses m_i = k_i m_i,table (inertia with them, same shape), the
 * prosthetic segments as given, trunk = M - legs; Q = w_angle,
 * R = w_angle / 10^rho. Symmetric legs share slot 0; a prosthesis makes
 * step k's own (slot k), its leg 1 the step's stance side. */
static int ensure_model(gait_fit *f, const double *theta, int k)
{
    int asym = f->body.prosthetic_mask != 0;
    int slot = asym ? k : 0;
    if (f->cache_valid[slot] && !memcmp(f->cache[slot], theta, sizeof f->cache[slot])) {
        f->m = f->ms[slot];
        f->sim = f->sims[slot];
        return 0;
    }
    gait_sim_cleanup(f->sims[slot]);
    gait_model_free(f->ms[slot]);
    f->sims[slot] = NULL;
    f->ms[slot] = NULL;
    f->m = NULL;
    f->sim = NULL;
    f->cache_valid[slot] = 0;
    gait_model_spec sp = f->base;
    double legs = 0.0, M = body_mass(f);
    int nl = f->body.variant == 5 ? 2 : 3; /* 5 links: the foot is in the shank */
    /* leg index (0: leg 1) of the prosthetic side in this step */
    int pleg = !asym ? -1 : (f->body.prosthetic_side == (int)f->st[k].stance ? 0 : 1);
    for (int leg = 0; leg < 2; leg++) {
        for (int l = 0; l < nl; l++) {
            gait_segment_params *p = &sp.seg[GAIT_SEG_THIGH1 + 2 * l + leg];
            if (leg == pleg && (f->body.prosthetic_mask & (1u << l))) {
                put_prosthetic(p, l, f->body.variant, &f->body.prosthetic[l]);
            } else {
                double sc = exp(theta[l]);
                p->mass *= sc;
                p->inertia *= sc;
            }
            if (leg == pleg && nl == 2 && l == 1 && (f->body.prosthetic_mask & (1u << GAIT_FIT_LINK_FOOT)))
                put_prosthetic(p, GAIT_FIT_LINK_FOOT, f->body.variant, &f->body.prosthetic[GAIT_FIT_LINK_FOOT]);
            legs += p->mass;
        }
    }
    double trunk = M - legs;
    if (!(trunk > 0.25 * M) || !isfinite(trunk))
        return -1;
    double kt = trunk / sp.seg[GAIT_SEG_TRUNK].mass;
    sp.seg[GAIT_SEG_TRUNK].mass = trunk;
    sp.seg[GAIT_SEG_TRUNK].inertia *= kt;
    if (gait_model_create(&sp, &f->ms[slot], NULL))
        return -1;
    gait_sim_options so;
    gait_sim_options_default(&so, f->ms[slot]);
    so.control_hz = f->o.control_hz * f->mult;
    so.plant_hz = f->o.plant_hz;
    so.horizon = f->o.horizon;
    so.limits = f->o.limits;
    so.max_duration_s = f->o.max_step_s + 0.1;
    double rho = theta[GAIT_FIT_P_TRACK_EFFORT];
    if (!(rho > 1.0 && rho < 16.0))
        return -1;
    so.w_torque = so.w_angle / pow(10.0, rho);
    if (gait_sim_setup(&f->sims[slot], f->ms[slot], &so, NULL))
        return -1;
    memcpy(f->cache[slot], theta, sizeof f->cache[slot]);
    f->cache_valid[slot] = 1;
    f->m = f->ms[slot];
    f->sim = f->sims[slot];
    return 0;
}

/* Simulate step k at theta; rows (the step's block of the residual) get
 * the weighted differences. pred (may be NULL) receives the simulated
 * curves and paths. Returns 0, or -1 when the simulation failed. */
/* The simulated samples around control step u (>= 0, of control_hz) of
 * step p, for a linear interpolation between the simulation's own samples
 * (f->mult per control step): returns the weight w of *b, (1 - w) of *a. */
static double sample_pair(const gait_fit *f, const fit_step *p, double u,
                          const gait_sim_sample **a, const gait_sim_sample **b)
{
    double uf = u * (double)f->mult;
    size_t i = (size_t)uf, last = (p->n - 1) * (size_t)f->mult;
    if (i >= last)
        i = last - 1;
    *a = gait_sim_sample_at(f->sim, i);
    *b = gait_sim_sample_at(f->sim, i + 1);
    return uf - (double)i;
}

static int eval_step(gait_fit *f, int k, const double *theta, double *rows, gait_stride *pred)
{
    fit_step *p = &f->st[k];
    f->n_sims++;
    if (ensure_model(f, theta, k)) {
        f->n_failed++;
        return -1;
    }
    double zT[NQ];
    memcpy(zT, p->zT, sizeof zT);
    const double *delta = theta + (k == 0 ? GAIT_FIT_P_POSE_A : GAIT_FIT_P_POSE_B);
    for (int q = 0; q < 5; q++)
        zT[q] += delta[q];
    double Tref = p->D * exp(theta[GAIT_FIT_P_STEP_TIME_A + k]);
    gait_sim_reference *ref = NULL;
    gait_ballistic_status bs = GAIT_BALLISTIC_UNSOLVED;
    gait_sim_stats st;
    int rc;
    gait_sim_feet feet = f->o.stance_knee_held
                             ? (gait_sim_feet)(GAIT_SIM_FEET_FOLLOW | GAIT_SIM_STANCE_KNEE_HELD)
                             : GAIT_SIM_FEET_FOLLOW;
    if (f->o.mid_keyframe > 0) {
        /* piecewise ballistic through the observed poses inside the step */
        int nk = f->o.mid_keyframe;
        /* rows of the model's nq angles (5 links: trunk, thighs, shanks) */
        size_t nq = (size_t)f->body.variant;
        double zk[5 * NQ], tk[5];
        memcpy(zk, p->z0, nq * sizeof *zk);
        tk[0] = 0;
        for (int j = 0; j < nk; j++) {
            memcpy(zk + (size_t)(j + 1) * nq, p->zM[j], nq * sizeof *zk);
            tk[j + 1] = Tref * (double)(j + 1) / (double)(nk + 1);
        }
        memcpy(zk + (size_t)(nk + 1) * nq, zT, nq * sizeof *zk);
        tk[nk + 1] = Tref;
        rc = gait_sim_reference_keyframes(&ref, f->m, feet, zk, tk, (size_t)nk + 2, &bs,
                                          NULL);
    } else {
        rc = gait_sim_reference_ballistic(&ref, f->m, feet, p->z0, zT, Tref, &bs, NULL);
    }
    if (!rc && ref)
        rc = gait_sim_run(f->sim, ref, (double)(p->n - 1) / f->o.control_hz + 1e-9, p->z0,
                          p->ref_velocity ? NULL : p->zd0, NULL, &st, NULL);
    gait_sim_reference_free(ref);
    size_t mult = (size_t)f->mult;
    if (rc || !ref || st.status == GAIT_SIM_DIVERGED || gait_sim_n_samples(f->sim) < (p->n - 1) * mult + 1) {
        f->n_failed++;
        return -1;
    }
    const gait_sim_sample *s0 = gait_sim_sample_at(f->sim, 0);
    /* align the simulated stance ankle on the observed one at the start */
    double off[2] = { 0, 0 };
    const double *oa = p->pos + (size_t)GAIT_SIM_PT_ANKLE1 * 2, *oh = p->pos + (size_t)GAIT_SIM_PT_HIP * 2;
    if (isfinite(oa[0]) && isfinite(oa[1])) {
        off[0] = oa[0] - s0->pts[GAIT_SIM_PT_ANKLE1][0];
        off[1] = oa[1] - s0->pts[GAIT_SIM_PT_ANKLE1][1];
    } else if (isfinite(oh[0]) && isfinite(oh[1])) {
        off[0] = oh[0] - s0->pts[GAIT_SIM_PT_HIP][0];
        off[1] = oh[1] - s0->pts[GAIT_SIM_PT_HIP][1];
    }
    double wa = 1.0 / (f->o.sigma_angle_deg * DEG), wp = 100.0 / f->o.sigma_pos_cm;
    if (rows) {
        for (size_t i = 0; i < p->n; i++) {
            const gait_sim_sample *sp = gait_sim_sample_at(f->sim, i * mult);
            double *r = rows + i * ROWS_PER_SAMPLE;
            for (int q = 0; q < NQ; q++) {
                double o = p->ang[i * NQ + (size_t)q];
                r[q] = (i > 0 && q < f->body.variant && isfinite(o)) ? wa * (sp->z[q] - o) : 0.0;
            }
            for (int q = 0; q < NPT; q++)
                for (int c = 0; c < 2; c++) {
                    double o = p->pos[(i * NPT + (size_t)q) * 2 + (size_t)c];
                    double v = sp->pts[q][c] + off[c];
                    r[NQ + 2 * q + c] = (i > 0 && isfinite(o) && isfinite(v)) ? wp * (v - o) : 0.0;
                }
        }
    }
    if (pred) {
        double T = pred->st.stride_time_s, dtc = 1.0 / f->o.control_hz;
        for (size_t j = 0; j < GAIT_STRIDE_POINTS; j++) {
            double phi = (double)j / (GAIT_STRIDE_POINTS - 1);
            double t = (phi - p->phi0) * T;
            /* the end point stays observed: it defines the end pose z_T */
            if (t < 0 || t > (double)(p->n - 1) * dtc || t >= p->D - 1e-9)
                continue;
            const gait_sim_sample *a, *b;
            double w = sample_pair(f, p, t / dtc, &a, &b);
            for (int q = 0; q < f->body.variant; q++)
                pred->segment_deg[kin_seg(q, p->stance)][j] = ((1 - w) * a->z[q] + w * b->z[q]) / DEG;
        }
        double belt = belt_speed(f->stride);
        for (size_t j = 0; j < pred->n_raw; j++) {
            double t = (double)j * pred->raw_dt_s - p->t0;
            if (t < 0 || t > (double)(p->n - 1) * dtc)
                continue;
            const gait_sim_sample *a, *b;
            double w = sample_pair(f, p, t / dtc, &a, &b);
            for (int q = 0; q < NPT; q++) {
                int jt = obs_joint(f, q, p->stance, p->swing);
                if (jt < 0)
                    continue;
                for (int c = 0; c < 2; c++) {
                    /* back from the belt's frame into the stride's (a belt of
                     * unknown speed: the paths were not compared, nor placed) */
                    double v = (1 - w) * a->pts[q][c] + w * b->pts[q][c] + off[c] -
                               (c == 0 ? belt * t : 0.0);
                    if (!isfinite(belt))
                        v = NAN;
                    pred->raw_xy[j][jt][c] = v;
                    /* the model has one hip point: both hips and the pelvis */
                    if (q == GAIT_SIM_PT_HIP) {
                        pred->raw_xy[j][GAIT_JOINT_HIP_L][c] = v;
                        pred->raw_xy[j][GAIT_JOINT_HIP_R][c] = v;
                    }
                }
            }
        }
    }
    return 0;
}

static void prior_rows(const gait_fit *f, const double *theta, double *r)
{
    for (size_t i = 0; i < NP; i++)
        r[i] = fit_is_free(f, i) ? (theta[i] - fit_prior_mean(f, i)) / fit_prior_sd(f, i) : 0.0;
}

int fit_eval_all(gait_fit *f, const double *theta, double *r)
{
    for (int k = 0; k < 2; k++)
        if (eval_step(f, k, theta, r + f->st[k].row0, NULL))
            return -1;
    prior_rows(f, theta, r + f->rows - NP);
    return 0;
}

double fit_half_sq(size_t n, const double *r)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += r[i] * r[i];
    return 0.5 * s;
}

/* RMS per model angle (leg 1 = stance of each step), degrees */
void fit_rms_by_angle(const gait_fit *f, const double *r, double *out)
{
    for (int q = 0; q < NQ; q++) {
        double s2 = 0;
        size_t n = 0;
        for (int k = 0; k < 2; k++) {
            const fit_step *p = &f->st[k];
            for (size_t i = 1; i < p->n; i++) {
                if (!isfinite(p->ang[i * NQ + (size_t)q]))
                    continue;
                double x = r[p->row0 + i * ROWS_PER_SAMPLE + (size_t)q];
                s2 += x * x;
                n++;
            }
        }
        out[q] = n ? sqrt(s2 / (double)n) * f->o.sigma_angle_deg : NAN;
    }
}

/* Serial correlation of the residuals (the variance inflation tau).
 *
 * The rows of one channel (an angle, a joint coordinate) of one step are
 * samples of a smooth curve: where the model misses the walker it misses
 * over many samples, and s^2 (J^T J)^-1, which takes every row as an
 * independent observation, understates the parameters' spread (on gait
 * synth's walkers of known masses the mass scales came back 4-5 of those
 * sigmas off). The residuals taken as a first-order autoregressive series
 * of lag-1 correlation rho (pooled over the channels and both steps), the
 * long-run variance of their mean is tau = (1 + rho) / (1 - rho) times
 * their plain variance: m rows count as m / tau independent ones (the
 * effective sample size of Bretherton et al. 1999, J Climate 12:1990, eq.
 * 30; Bayley and Hammersley 1946), and the covariance is s^2 tau
 * (J^T J)^-1. rho is kept in 0..0.95 (tau <= 39). Why parametric: a step
 * holds 15-25 samples at 50 Hz, too few for a lag-window (Newey-West)
 * estimate, which on these strides came out 2 at rho 0.8 against the
 * AR(1)'s 9. It takes the regressors (the columns of J, sensitivities of
 * simulated paths) to vary slowly against the residuals, as they do over a
 * step; it covers the rows' correlation, not a bias the model would have
 * on every stride. */
void fit_tau_sums(const gait_fit *f, const double *r, double *sxy, double *sxx)
{
    for (int k = 0; k < 2; k++) {
        const fit_step *p = &f->st[k];
        for (size_t i = 1; i < p->n; i++)
            for (size_t c = 0; c < ROWS_PER_SAMPLE; c++) {
                double a = r[p->row0 + i * ROWS_PER_SAMPLE + c], b = r[p->row0 + (i - 1) * ROWS_PER_SAMPLE + c];
                if (a == 0.0 || b == 0.0)
                    continue; /* an unobserved row (and a step's first sample) */
                *sxy += a * b;
                *sxx += 0.5 * (a * a + b * b);
            }
    }
}

double fit_tau_of(double sxy, double sxx)
{
    double rho = sxx > 0 ? sxy / sxx : 0.0;
    rho = rho > 0 ? (rho < 0.95 ? rho : 0.95) : 0.0;
    return (1 + rho) / (1 - rho);
}

/* RMS of the data rows in degrees and cm */
void fit_rms_of(const gait_fit *f, const double *r, double *ang_deg, double *pos_cm)
{
    double sa = 0, sp = 0;
    size_t na = 0, np = 0;
    for (int k = 0; k < 2; k++) {
        const fit_step *p = &f->st[k];
        na += p->n_ang;
        np += p->n_pos;
        for (size_t i = 0; i < p->n; i++) {
            const double *x = r + p->row0 + i * ROWS_PER_SAMPLE;
            for (int q = 0; q < NQ; q++)
                sa += x[q] * x[q];
            for (int q = NQ; q < ROWS_PER_SAMPLE; q++)
                sp += x[q] * x[q];
        }
    }
    *ang_deg = na ? sqrt(sa / (double)na) * f->o.sigma_angle_deg : NAN;
    *pos_cm = np ? sqrt(sp / (double)np) * f->o.sigma_pos_cm : NAN;
}

/* ---------------------------------------------------------------------- *
 * Levenberg-Marquardt
 * ---------------------------------------------------------------------- */

/* Forward-difference Jacobian, column-major J[j * rows + i], columns of
 * the free parameters only; a step's own parameters re-simulate that step
 * only. A failed perturbation tries the other side; then the column is 0
 * (the prior row alone determines that parameter). */
void fit_jacobian(gait_fit *f, const double *theta, const double *r, const size_t *idx, size_t np)
{
    size_t rows = f->rows;
    double th[NP];
    /* per-step parameters first, so that the cached model stays valid */
    for (size_t pass = 0; pass < 2; pass++)
        for (size_t c = 0; c < np; c++) {
            size_t j = idx[c];
            int shared = j <= GAIT_FIT_P_TRACK_EFFORT;
            if ((pass == 0) == shared)
                continue;
            double *col = f->J + c * rows;
            /* h: 1e-3 on the logs and the pose offsets (rad), 1e-2 decades on
             * rho; far above the simulation's rounding (the QP is solved
             * exactly when no bound is active), far below the curvature */
            double h = j == GAIT_FIT_P_TRACK_EFFORT ? 1e-2 : 1e-3;
            int k1 = j == GAIT_FIT_P_STEP_TIME_B || j >= GAIT_FIT_P_POSE_B ? 1 : 0;
            int ok = 0;
            for (int sgn = 0; sgn < 2 && !ok; sgn++) {
                double hh = sgn ? -h : h;
                memcpy(th, theta, sizeof th);
                th[j] += hh;
                memcpy(f->rp, r, rows * sizeof *r);
                ok = 1;
                for (int k = 0; k < 2 && ok; k++) {
                    if (!shared && k != k1)
                        continue;
                    if (eval_step(f, k, th, f->rp + f->st[k].row0, NULL))
                        ok = 0;
                }
                if (ok) {
                    prior_rows(f, th, f->rp + rows - NP);
                    for (size_t i = 0; i < rows; i++)
                        col[i] = (f->rp[i] - r[i]) / hh;
                }
            }
            if (!ok) {
                memset(col, 0, rows * sizeof *col);
                col[rows - NP + j] = 1.0 / fit_prior_sd(f, j);
            }
        }
}

static void normal_eq(const gait_fit *f, size_t np, const double *r, double *A, double *g)
{
    size_t rows = f->rows;
    for (size_t a = 0; a < np; a++) {
        const double *ca = f->J + a * rows;
        double s = 0;
        for (size_t i = 0; i < rows; i++)
            s += ca[i] * r[i];
        g[a] = s;
        for (size_t b = 0; b <= a; b++) {
            const double *cb = f->J + b * rows;
            double t = 0;
            for (size_t i = 0; i < rows; i++)
                t += ca[i] * cb[i];
            A[a * np + b] = A[b * np + a] = t;
        }
    }
}

void fit_fill_physical(const gait_fit *f, const double *theta, gait_fit_result *res)
{
    const gait_model_spec *sp = &f->base;
    int nl = f->body.variant == 5 ? 2 : 3;
    double legs = 0.0;
    for (int l = 0; l < 3; l++) {
        /* the biological side's: the table's scaled */
        double m = l < nl ? sp->seg[GAIT_SEG_THIGH1 + 2 * l].mass * exp(theta[l]) : NAN;
        res->seg_mass_kg[1 + l] = m;
        if (l >= nl)
            continue;
        /* both legs: the other side's the same, or its prosthetic link */
        legs += m + ((f->body.prosthetic_mask & (1u << l)) ? f->body.prosthetic[l].mass_kg : m);
    }
    if (f->body.variant == 5 && (f->body.prosthetic_mask & (1u << GAIT_FIT_LINK_FOOT)))
        legs += f->body.prosthetic[GAIT_FIT_LINK_FOOT].mass_kg;
    res->seg_mass_kg[0] = body_mass(f) - legs;
    memcpy(res->lengths_m, f->lengths, sizeof res->lengths_m);
    for (int s = 0; s < 2; s++) {
        res->step_time_obs_s[s] = f->st[s].D;
        res->step_time_s[s] = f->st[s].D * exp(theta[GAIT_FIT_P_STEP_TIME_A + s]);
    }
    memcpy(res->theta, theta, sizeof res->theta);
}

/* The fine rate's factor: options.fine_control, lowered until the plant
 * takes a whole number (>= 1) of its steps per control period, so that
 * the plant runs at plant_hz whatever the factor (gait/sim.h rounds the
 * steps per period). */
static int fine_mult(const gait_fit *f)
{
    int m = f->o.fine_control;
    for (; m > 1; m--) {
        double q = f->o.plant_hz / (f->o.control_hz * m);
        if (q >= 1.0 - 1e-9 && fabs(q - round(q)) < 1e-9)
            break;
    }
    return m;
}

/* A change of rate needs new MPC workspaces (gait/sim.h binds the rate at
 * setup): the cached ones are dropped. */
static void set_mult(gait_fit *f, int m)
{
    if (f->mult == m)
        return;
    f->mult = m;
    f->cache_valid[0] = f->cache_valid[1] = 0;
}

/* the caller's cancel callback, if any */
int fit_cancel_poll(const gait_fit *f)
{
    return f->o.cancelled && f->o.cancelled(f->o.cancel_arg);
}

int gait_fit_solve(gait_fit *f, gait_fit_result *res, gait_error *err)
{
    if (!f || !res)
        return gait_error_set(err, GAIT_EINVAL, "fit solve: NULL argument");
    if (!f->loaded)
        return gait_error_set(err, GAIT_ESTATE, "fit solve: no stride loaded (gait_fit_update)");
    gait_fit_result out;
    memset(&out, 0, sizeof out);
    out.flags = f->flags;
    out.tau = NAN;
    f->n_sims = f->n_failed = 0;
    size_t idx[NP], np = 0;
    for (size_t i = 0; i < NP; i++) {
        out.fitted[i] = fit_is_free(f, i);
        out.sigma[i] = NAN;
        if (out.fitted[i])
            idx[np++] = i;
    }
    out.n_params = np;
    size_t n_data = 0;
    for (int k = 0; k < 2; k++)
        n_data += f->st[k].n_ang + f->st[k].n_pos;
    out.n_rows = n_data;
    double theta[NP], trial[NP];
    gait_fit_prior(f, theta);
    memset(f->r, 0, f->rows * sizeof *f->r);
    memset(f->rt, 0, f->rows * sizeof *f->rt);
    /* Start: the prior mean, except the planned step times, scanned per
     * step over log(T_ref / T_obs) in {0, +-0.1, ..., +-0.4}: the ballistic
     * path is the most nonlinear in T (near-resonant modes of the swing
     * leg make long steps diverge), and the scan costs 9 simulations per
     * step. A step that diverges at every T from the observed rates (noisy
     * velocities at the events of a marker-less recording) starts from the
     * reference's rates. A stride with a step that diverges at every T
     * either way is scanned again at the fine control rate
     * (options.fine_control). */
    static const double scan[9] = { 0, -0.1, 0.1, -0.2, 0.2, -0.3, 0.3, -0.4, 0.4 };
    int rates[2] = { 1, fine_mult(f) }, start_ok = 0;
    for (int ri = 0; ri < 2 && !start_ok; ri++) {
        if (ri > 0 && rates[ri] == 1)
            break;
        if (ri > 0 && fit_cancel_poll(f)) {
            /* before the fine scan's tens of simulated steps at 5x the cost */
            set_mult(f, 1);
            out.status = GAIT_FIT_CANCELLED;
            fit_fill_physical(f, theta, &out);
            out.rms_angle_deg = out.rms_pos_cm = out.rms_angle_deg_init = out.rms_pos_cm_init = NAN;
            out.cost = out.cost_init = NAN;
            out.control_hz = f->o.control_hz;
            out.n_sims = f->n_sims;
            out.n_sim_failed = f->n_failed;
            *res = out;
            return GAIT_OK;
        }
        set_mult(f, rates[ri]);
        out.flags &= ~(unsigned)GAIT_FIT_FLAG_REF_VELOCITY;
        start_ok = 1;
        for (int k = 0; k < 2; k++) {
            size_t ip = GAIT_FIT_P_STEP_TIME_A + (size_t)k;
            double best = INFINITY, best_v = 0;
            for (int pass = 0; pass < 2 && !isfinite(best); pass++) {
                f->st[k].ref_velocity = pass;
                for (int c = 0; c < 9; c++) {
                    theta[ip] = scan[c];
                    double *rk = f->r + f->st[k].row0;
                    if (eval_step(f, k, theta, rk, NULL))
                        continue;
                    double pr = scan[c] / fit_prior_sd(f, ip);
                    double ck = fit_half_sq(f->n_max * ROWS_PER_SAMPLE, rk) + 0.5 * pr * pr;
                    if (ck < best)
                        best = ck, best_v = scan[c];
                }
            }
            if (f->st[k].ref_velocity)
                out.flags |= GAIT_FIT_FLAG_REF_VELOCITY;
            theta[ip] = best_v;
            start_ok &= isfinite(best);
        }
    }
    if (!start_ok)
        set_mult(f, 1); /* no rate simulates it: the stride's own rate for _predict */
    if (f->mult > 1)
        out.flags |= GAIT_FIT_FLAG_FINE_CONTROL;
    out.control_hz = f->o.control_hz * f->mult;
    if (!start_ok || fit_eval_all(f, theta, f->r)) {
        out.status = GAIT_FIT_SIM_FAILED;
        fit_fill_physical(f, theta, &out);
        out.rms_angle_deg = out.rms_pos_cm = out.rms_angle_deg_init = out.rms_pos_cm_init = NAN;
        out.cost = out.cost_init = NAN;
        out.n_sims = f->n_sims;
        out.n_sim_failed = f->n_failed;
        *res = out;
        return GAIT_OK;
    }
    double cost = fit_half_sq(f->rows, f->r);
    out.cost_init = cost;
    fit_rms_of(f, f->r, &out.rms_angle_deg_init, &out.rms_pos_cm_init);
    double A[NP * NP], g[NP], M[NP * NP], d[NP];
    double lambda = 1e-2, nu = 2.0;
    gait_fit_status status = GAIT_FIT_MAX_ITER;
    /* J by finite differences at the start and every third iteration, by
     * Broyden's rank-one update J += (dr - J d) d^T / d^T d in between
     * (Madsen, Nielsen, Tingleff 2004, sec. 3.4): a full J costs about 20
     * simulated steps, an update nothing. A failed iteration on an updated
     * J recomputes it before the fit may stop. */
    int cancelled = fit_cancel_poll(f);
    if (!cancelled)
        fit_jacobian(f, theta, f->r, idx, np);
    int fresh = 1, since_full = 0, it;
    for (it = 0; it < f->o.max_iter && !cancelled; it++) {
        if ((cancelled = fit_cancel_poll(f)) != 0)
            break;
        normal_eq(f, np, f->r, A, g);
        int accepted = 0, done = 0;
        for (int tries = 0; tries < 8 && !accepted && !done; tries++) {
            /* (J^T J + lambda diag(J^T J)) d = -J^T r */
            memcpy(M, A, np * np * sizeof *M);
            for (size_t a = 0; a < np; a++) {
                M[a * np + a] += lambda * (A[a * np + a] > 1e-12 ? A[a * np + a] : 1e-12);
                d[a] = -g[a];
            }
            if (LAPACKE_dposv(LAPACK_ROW_MAJOR, 'L', (lapack_int)np, 1, M, (lapack_int)np, d, 1)) {
                lambda *= nu;
                nu *= 2;
                continue;
            }
            memcpy(trial, theta, sizeof trial);
            for (size_t a = 0; a < np; a++) {
                double lo, hi, v = theta[idx[a]] + d[a];
                fit_bounds(idx[a], &lo, &hi);
                trial[idx[a]] = v < lo ? lo : v > hi ? hi : v;
                d[a] = trial[idx[a]] - theta[idx[a]];
            }
            /* predicted decrease of the projected step,
             * L(0) - L(d) = -d^T g - 1/2 d^T A d */
            double pred = 0, dmax = 0;
            for (size_t a = 0; a < np; a++) {
                double Ad = 0;
                for (size_t b = 0; b < np; b++)
                    Ad += A[a * np + b] * d[b];
                pred -= d[a] * g[a] + 0.5 * d[a] * Ad;
                if (fabs(d[a]) > dmax)
                    dmax = fabs(d[a]);
            }
            if (dmax < 1e-7) {
                done = 1;
                break;
            }
            double cnew = fit_eval_all(f, trial, f->rt) ? INFINITY : fit_half_sq(f->rows, f->rt);
            if (cnew < cost) {
                double rho = pred > 0 ? (cost - cnew) / pred : 0.5;
                double fac = 1 - pow(2 * rho - 1, 3);
                lambda *= fac > 1.0 / 3 ? fac : 1.0 / 3;
                nu = 2;
                double dec = cost - cnew, dd = 0;
                for (size_t a = 0; a < np; a++)
                    dd += d[a] * d[a];
                /* Broyden: u = (r_new - r) - J d */
                for (size_t i = 0; i < f->rows; i++) {
                    double Jd = 0;
                    for (size_t a = 0; a < np; a++)
                        Jd += f->J[a * f->rows + i] * d[a];
                    f->rp[i] = f->rt[i] - f->r[i] - Jd;
                }
                for (size_t a = 0; a < np; a++) {
                    double w = d[a] / dd;
                    double *col = f->J + a * f->rows;
                    for (size_t i = 0; i < f->rows; i++)
                        col[i] += f->rp[i] * w;
                }
                fresh = 0;
                memcpy(theta, trial, sizeof theta);
                double *sw = f->r;
                f->r = f->rt;
                f->rt = sw;
                cost = cnew;
                accepted = 1;
                if (dec < f->o.tol * cost)
                    done = 1;
            } else {
                lambda *= nu;
                nu *= 2;
            }
        }
        if (!accepted && !fresh && !done) {
            /* the updated J may be poor: a fresh one before giving up */
            fit_jacobian(f, theta, f->r, idx, np);
            fresh = 1;
            since_full = 0;
            continue;
        }
        if (!accepted)
            done = 1; /* no descent at any damping: a (local) minimum */
        if (done) {
            status = GAIT_FIT_CONVERGED;
            it++;
            break;
        }
        if (++since_full >= 3) {
            fit_jacobian(f, theta, f->r, idx, np);
            fresh = 1;
            since_full = 0;
        }
    }
    out.iterations = it;
    if (cancelled) {
        /* the best iterate, without the covariance's extra Jacobian */
        status = GAIT_FIT_CANCELLED;
        for (size_t i = 0; i < NP; i++)
            out.sigma[i] = NAN;
    } else {
        /* the covariance needs the true J at the solution */
        if (!fresh)
            fit_jacobian(f, theta, f->r, idx, np);
        /* The Laplace posterior: Cov = (J_d^T J_d / (s^2 tau) + P_0)^-1,
         * J_d the data rows' Jacobian, s^2 their residual variance (in
         * units of sigma_angle, sigma_pos), tau their serial correlation
         * (fit_tau_sums), P_0 = diag(1 / sd_i^2) the priors' precision,
         * which the data's noise scale does not touch. */
        double sdata = 2.0 * (cost - fit_half_sq(NP, f->r + f->rows - NP));
        double sxy = 0, sxx = 0;
        fit_tau_sums(f, f->r, &sxy, &sxx);
        out.tau = fit_tau_of(sxy, sxx);
        out.s2 = n_data > np ? out.tau * sdata / (double)(n_data - np) : NAN;
        size_t nd = f->rows - NP;
        /* no noise scale (no more rows than parameters, or none off): no sigmas */
        for (size_t a = 0; out.s2 > 0 && isfinite(out.s2) && a < np; a++)
            for (size_t b = 0; b <= a; b++) {
                const double *ca = f->J + a * f->rows, *cb = f->J + b * f->rows;
                double t = 0;
                for (size_t i = 0; i < nd; i++)
                    t += ca[i] * cb[i];
                t /= out.s2;
                if (a == b) {
                    double sd = fit_prior_sd(f, idx[a]);
                    t += 1.0 / (sd * sd);
                }
                M[a * np + b] = M[b * np + a] = t;
            }
        if (!(out.s2 > 0) || !isfinite(out.s2)) {
            /* sigmas NaN */
        } else if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', (lapack_int)np, M, (lapack_int)np) == 0 &&
            LAPACKE_dpotri(LAPACK_ROW_MAJOR, 'L', (lapack_int)np, M, (lapack_int)np) == 0) {
            for (size_t a = 0; a < np; a++)
                out.sigma[idx[a]] = sqrt(M[a * np + a]);
        } else if (status == GAIT_FIT_CONVERGED) {
            status = GAIT_FIT_SINGULAR;
        }
    }
    out.status = status;
    for (size_t i = 0; i < NP; i++) {
        double lo, hi;
        fit_bounds(i, &lo, &hi);
        out.at_bound[i] = out.fitted[i] && (theta[i] <= lo + 1e-9 || theta[i] >= hi - 1e-9);
    }
    fit_fill_physical(f, theta, &out);
    out.cost = cost;
    fit_rms_of(f, f->r, &out.rms_angle_deg, &out.rms_pos_cm);
    fit_rms_by_angle(f, f->r, out.rms_by_angle_deg);
    out.n_sims = f->n_sims;
    out.n_sim_failed = f->n_failed;
    *res = out;
    return GAIT_OK;
}

int gait_fit_predict(gait_fit *f, const double *theta, gait_stride *out, gait_error *err)
{
    if (!f || !theta || !out)
        return gait_error_set(err, GAIT_EINVAL, "fit predict: NULL argument");
    if (!f->loaded)
        return gait_error_set(err, GAIT_ESTATE, "fit predict: no stride loaded (gait_fit_update)");
    *f->pred = *f->stride;
    for (int k = 0; k < 2; k++)
        if (eval_step(f, k, theta, NULL, f->pred))
            return gait_error_set(err, GAIT_ESINGULAR, "fit predict: the simulation of step %c failed "
                                  "(diverged or resonant step time)", 'A' + k);
    *out = *f->pred;
    return GAIT_OK;
}

int gait_fit_features(const gait_fit_result *r, float *out, size_t cap)
{
    if (!r || (!out && cap))
        return GAIT_EINVAL;
    double v[GAIT_FIT_N_FEATURES];
    int ok = r->status != GAIT_FIT_SIM_FAILED;
    for (int i = 0; i < 6; i++)
        v[i] = ok && r->fitted[i] ? r->theta[i] : NAN; /* 5 links: no foot mass */
    /* step time over the pendulum time sqrt(leg / g): a Froude-like number */
    double leg = r->lengths_m[1] + r->lengths_m[2];
    for (int s = 0; s < 2; s++)
        v[6 + s] = ok && leg > 0 ? r->step_time_s[s] / sqrt(leg / 9.81) : NAN;
    for (size_t i = 0; i < cap && i < GAIT_FIT_N_FEATURES; i++)
        out[i] = (float)v[i];
    return GAIT_FIT_N_FEATURES;
}

