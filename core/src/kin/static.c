/* Static (standing) trial calibration of a Plug-in Gait marker set: the
 * knee and ankle widths and centres from medial markers, the wands'
 * rotation offsets, the tibial torsion and the foot offsets, which the
 * walks of the same session then take (gait_kin_static_apply). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gait/kin.h"
#include "kin/kin_internal.h"

#define RAD2DEG_S (180.0 / M_PI)

/* The subject stands still: a marker that moves more than this (the RMS
 * of its distance from its mean position) is not a standing trial. */
#define STATIC_MAX_MOTION_M 0.05

/* a minus its component along the unit u, made unit; -1 when none is left */
static int perp(const double *a, const double *u, double *r)
{
    double d = kin_dot3(a, u);
    for (int k = 0; k < 3; k++)
        r[k] = a[k] - d * u[k];
    return kin_unit3(r);
}

/* The first of '|'-separated labels the trial has, -1 when none. */
static int find_alias(const gait_trial *t, const char *aliases)
{
    char want[GAIT_LABEL_MAX];
    const char *p = aliases;
    while (kin_alias_next(&p, want, sizeof want)) {
        int i = gait_trial_find(t, want);
        if (i >= 0)
            return i;
    }
    return -1;
}

/* The frames averaged: where every marker the calibration uses is
 * measured (one pose for all, not each marker's own frames, which a
 * subject's sway would set apart), else (none such) each marker's own. */
typedef struct frame_set {
    const int *ids; /* the markers used */
    int n_ids;
    int common;     /* 1: only the frames with all of them */
} frame_set;

static int frame_used(const gait_trial *t, const frame_set *fs, size_t f)
{
    for (int q = 0; fs->common && q < fs->n_ids; q++)
        if (!kin_fin3(gait_trial_point(t, f, (size_t)fs->ids[q])))
            return 0;
    return 1;
}

/* Mean position of point idx over the frames used where it is valid, and
 * the RMS distance of those samples from it; NaN when absent. */
static void mean_point(const gait_trial *t, const frame_set *fs, int idx, double out[3],
                       double *rms, size_t *n_out)
{
    out[0] = out[1] = out[2] = NAN;
    *rms = NAN;
    *n_out = 0;
    if (idx < 0)
        return;
    size_t n = gait_trial_n_frames(t), m = 0;
    double s[3] = {0, 0, 0};
    for (size_t f = 0; f < n; f++) {
        const double *p = gait_trial_point(t, f, (size_t)idx);
        if (!kin_fin3(p) || !frame_used(t, fs, f))
            continue;
        for (int k = 0; k < 3; k++)
            s[k] += p[k];
        m++;
    }
    if (!m)
        return;
    for (int k = 0; k < 3; k++)
        out[k] = s[k] / (double)m;
    double e = 0.0;
    for (size_t f = 0; f < n; f++) {
        const double *p = gait_trial_point(t, f, (size_t)idx);
        if (!kin_fin3(p) || !frame_used(t, fs, f))
            continue;
        double d[3];
        kin_sub3(p, out, d);
        e += kin_dot3(d, d);
    }
    *rms = sqrt(e / (double)m);
    *n_out = m;
}

/* Mean of joint jx of J over the frames used where it is valid. */
static void mean_joint(const gait_kin_joints *J, const gait_trial *t, const frame_set *fs, int jx,
                       double out[3])
{
    double s[3] = {0, 0, 0};
    size_t m = 0;
    for (size_t f = 0; f < J->n_frames; f++) {
        const double *p = J->xyz + (f * KIN_J + (size_t)jx) * 3;
        if (!kin_fin3(p) || !frame_used(t, fs, f))
            continue;
        for (int k = 0; k < 3; k++)
            s[k] += p[k];
        m++;
    }
    for (int k = 0; k < 3; k++)
        out[k] = m ? s[k] / (double)m : NAN;
}

/* The angle of a direction w from a reference lateral direction l about
 * the segment axis u (both first projected orthogonal to u), positive
 * when w lies posterior of l:
 *   alpha = atan2(-(w . a), w . l),  a = u x m (left), m x u (right),
 * with m = -l the medial direction and a the anterior one (u up the
 * segment: on the left u x m points forward). Degrees; NaN when a
 * direction vanishes along u. */
static double rotation_about(const double u[3], const double w_in[3], const double l_in[3], int left)
{
    double w[3], l[3], m[3], a[3];
    if (perp(w_in, u, w) != 0 || perp(l_in, u, l) != 0)
        return NAN;
    for (int k = 0; k < 3; k++)
        m[k] = -l[k];
    if (left)
        kin_cross3(u, m, a);
    else
        kin_cross3(m, u, a);
    return atan2(-kin_dot3(w, a), kin_dot3(w, l)) * RAD2DEG_S;
}

/* A wand's rotation offset: the chord plane of P (proximal centre), M
 * (lateral marker), W (wand) against the plane of P, M and the true
 * centre C, about u = P - M. Its lateral line is the component of W - M
 * orthogonal to u, oriented away from C as kin_chord orients it. */
static double wand_offset(const double P[3], const double M[3], const double W[3], const double C[3],
                          int left)
{
    double u[3] = {P[0] - M[0], P[1] - M[1], P[2] - M[2]};
    if (kin_unit3(u) != 0)
        return NAN;
    double w[3] = {W[0] - M[0], W[1] - M[1], W[2] - M[2]};
    double l[3] = {M[0] - C[0], M[1] - C[1], M[2] - C[2]};
    double wp[3], lp[3];
    if (perp(w, u, wp) != 0 || perp(l, u, lp) != 0)
        return NAN;
    if (kin_dot3(wp, lp) < 0.0) /* a line: the lateral of its two directions */
        for (int k = 0; k < 3; k++)
            wp[k] = -wp[k];
    return rotation_about(u, wp, lp, left);
}

/* Foot line angle in the static's sagittal plane (forward fw, up up):
 * atan2(d . up, d . fw), degrees, the gait_kin.h foot convention. */
static double foot_line(const double a[3], const double b[3], const double fw[3], const double up[3])
{
    double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    return atan2(kin_dot3(d, up), kin_dot3(d, fw)) * RAD2DEG_S;
}

void gait_kin_static_apply(const gait_kin_static *c, gait_kin_options *o)
{
    if (!c || !o)
        return;
    for (int s = 0; s < 2; s++) {
        if (!isfinite(o->knee_width_m[s]))
            o->knee_width_m[s] = c->measures.knee_width_m[s];
        if (!isfinite(o->ankle_width_m[s]))
            o->ankle_width_m[s] = c->measures.ankle_width_m[s];
        if (!isfinite(o->leg_length_m[s]))
            o->leg_length_m[s] = c->measures.leg_length_m[s];
        if (isfinite(c->thigh_rotation_deg[s]))
            o->thigh_rotation_deg[s] = c->thigh_rotation_deg[s];
        if (isfinite(c->shank_rotation_deg[s]))
            o->shank_rotation_deg[s] = c->shank_rotation_deg[s];
        if (kin_fin3(c->knee_node_m[s]))
            memcpy(o->knee_node_m[s], c->knee_node_m[s], sizeof o->knee_node_m[s]);
        if (kin_fin3(c->ankle_node_m[s]))
            memcpy(o->ankle_node_m[s], c->ankle_node_m[s], sizeof o->ankle_node_m[s]);
        if (isfinite(c->foot_offset_deg[s]))
            o->foot_offset_deg[s] = c->foot_offset_deg[s];
        if (isfinite(c->heel_offset_deg[s]))
            o->heel_offset_deg[s] = c->heel_offset_deg[s];
    }
    if (!isfinite(o->marker_radius_m))
        o->marker_radius_m = c->marker_radius_m;
    /* the foot is levelled in the static now, not in each stride */
    if (isfinite(c->foot_offset_deg[0]) || isfinite(c->foot_offset_deg[1]))
        o->foot_flat = 0;
}

/* ---- knee alignment device ------------------------------------------- */

/* The KAD's three markers sit at the ends of three mutually orthogonal
 * arms of length a from its apex (on the condyle, where the walks' KNE
 * goes): the corners of an equilateral triangle of side a sqrt 2, whose
 * centroid G lies a / sqrt 3 from the apex along the triangle's normal n:
 *   a = (|KAX - KD1| + |KAX - KD2| + |KD1 - KD2|) / (3 sqrt 2),
 *   KNE = G - sign(n . l) (a / sqrt 3) n,
 * l the side's lateral direction (the ASIS line): the apex lies medial of
 * the triangle, whichever way round KD1 and KD2 are labelled. A triangle
 * whose sides differ by more than KAD_SHAPE of their mean (a marker
 * mislabelled or lost under another) gives no apex in that frame; so does
 * a device seen edge-on from the side (|n . l| < KAD_MIN_LATERAL). */
#define KAD_SHAPE 0.10
#define KAD_MIN_LATERAL 0.2

static int kad_apex(const double *kax, const double *kd1, const double *kd2, const double lat[3],
                    double apex[3], double *arm)
{
    if (!kin_fin3(kax) || !kin_fin3(kd1) || !kin_fin3(kd2) || !kin_fin3(lat))
        return -1;
    double e1[3], e2[3], e3[3], n[3];
    kin_sub3(kax, kd1, e1);
    kin_sub3(kax, kd2, e2);
    kin_sub3(kd1, kd2, e3);
    const double d[3] = {sqrt(kin_dot3(e1, e1)), sqrt(kin_dot3(e2, e2)), sqrt(kin_dot3(e3, e3))};
    const double mean = (d[0] + d[1] + d[2]) / 3.0;
    for (int q = 0; q < 3; q++)
        if (!(fabs(d[q] - mean) <= KAD_SHAPE * mean))
            return -1;
    kin_sub3(kd2, kd1, e2);
    kin_sub3(kax, kd1, e1);
    kin_cross3(e2, e1, n);
    if (kin_unit3(n) != 0)
        return -1;
    double nl = kin_dot3(n, lat);
    if (!(fabs(nl) >= KAD_MIN_LATERAL))
        return -1;
    const double a = mean / M_SQRT2, h = (nl > 0 ? -1.0 : 1.0) * a / sqrt(3.0);
    for (int k = 0; k < 3; k++)
        apex[k] = (kax[k] + kd1[k] + kd2[k]) / 3.0 + h * n[k];
    *arm = a;
    return 0;
}

/* A static with a KAD on a side (its three markers measured) becomes a
 * copy of t whose KNE of that side is the apex, frame by frame (a label
 * KNE the trial has is overwritten, else a point added): the rest of the
 * calibration then reads the KAD's static as a KNE marker's. *out NULL
 * when no side has a KAD. kad[s] the sides done, arm[s] their mean arm. */
static int kad_trial(const gait_trial *t, const char *name, gait_trial **out, int kad[2],
                     double arm[2], gait_error *err)
{
    static const char *const lbl[2][4] = {{"LKAX", "LKD1", "LKD2", "LKNE"},
                                          {"RKAX", "RKD1", "RKD2", "RKNE"}};
    int id[2][4], add = 0;
    *out = NULL;
    const int lasi = gait_trial_find(t, "LASI"), rasi = gait_trial_find(t, "RASI");
    for (int s = 0; s < 2; s++) {
        kad[s] = lasi >= 0 && rasi >= 0;
        arm[s] = NAN;
        for (int q = 0; q < 4; q++)
            id[s][q] = gait_trial_find(t, lbl[s][q]);
        for (int q = 0; q < 3; q++)
            kad[s] = kad[s] && kin_measured(t, id[s][q]);
        add += kad[s] && id[s][3] < 0;
    }
    if (!kad[0] && !kad[1])
        return GAIT_OK;
    const size_t nf = gait_trial_n_frames(t), np = gait_trial_n_points(t);
    gait_trial *w = NULL;
    int rc = gait_trial_clone_points(t, (size_t)add, &w, err);
    if (rc != GAIT_OK)
        return rc;
    double *x = gait_trial_xyz(w);
    size_t next = np;
    for (int s = 0; s < 2 && rc == GAIT_OK; s++)
        if (kad[s] && id[s][3] < 0) {
            id[s][3] = (int)next;
            rc = gait_trial_set_label(w, next++, lbl[s][3], err);
        }
    if (rc != GAIT_OK) {
        gait_trial_free(w);
        return rc;
    }
    gait_trial_set_name(w, name);
    for (int s = 0; s < 2; s++) {
        if (!kad[s])
            continue;
        double sum = 0.0;
        size_t got = 0;
        for (size_t f = 0; f < nf; f++) {
            const double *la = gait_trial_point(t, f, (size_t)lasi), *ra = gait_trial_point(t, f, (size_t)rasi);
            double lat[3], a;
            kin_sub3(s ? ra : la, s ? la : ra, lat);
            double *kne = x + (f * (np + (size_t)add) + (size_t)id[s][3]) * 3;
            if (kin_unit3(lat) == 0 &&
                kad_apex(gait_trial_point(t, f, (size_t)id[s][0]), gait_trial_point(t, f, (size_t)id[s][1]),
                         gait_trial_point(t, f, (size_t)id[s][2]), lat, kne, &a) == 0) {
                sum += a;
                got++;
            } else {
                kne[0] = kne[1] = kne[2] = NAN;
            }
        }
        if (!got) {
            /* the sides of the first frame with all three, to say why */
            double d[3] = {NAN, NAN, NAN};
            for (size_t f = 0; f < nf && !isfinite(d[0]); f++) {
                const double *p[3];
                for (int q = 0; q < 3; q++)
                    p[q] = gait_trial_point(t, f, (size_t)id[s][q]);
                if (!kin_fin3(p[0]) || !kin_fin3(p[1]) || !kin_fin3(p[2]))
                    continue;
                for (int q = 0; q < 3; q++) {
                    double e[3];
                    kin_sub3(p[q], p[(q + 1) % 3], e);
                    d[q] = sqrt(kin_dot3(e, e));
                }
            }
            gait_trial_free(w);
            return gait_error_set(err, GAIT_EINVAL,
                                  "%s: %s, %s, %s are no knee alignment device's equilateral "
                                  "triangle facing sideways in any frame (sides %.0f, %.0f, %.0f "
                                  "mm): markers mislabelled?",
                                  name, lbl[s][0], lbl[s][1], lbl[s][2], 1e3 * d[0], 1e3 * d[1],
                                  1e3 * d[2]);
        }
        arm[s] = sum / (double)got;
    }
    *out = w;
    return GAIT_OK;
}

/* A centre midway between the lateral marker M and the medial one N, the
 * width their distance less a marker diameter (a caliper's width, bone to
 * bone, as Plug-in Gait's KneeWidth and AnkleWidth). */
static void medial_centre(const double M[3], const double N[3], double mr, double C[3], double *width)
{
    double d[3];
    for (int k = 0; k < 3; k++)
        C[k] = 0.5 * (M[k] + N[k]);
    kin_sub3(M, N, d);
    *width = sqrt(kin_dot3(d, d)) - 2.0 * mr;
}

/* A centre on a KAD's axis: the chord in the plane of the proximal
 * centre P, the lateral marker M and KAX, with the width given (w_opt),
 * else the trial's (*width, which takes the one used). 0, or -1 (C
 * untouched) without a width or on degenerate points. */
static int kad_centre(const double P[3], const double M[3], const double kax[3], double w_opt, double mr,
                      const double med[3], double C[3], double *width)
{
    const double w = isfinite(w_opt) ? w_opt : *width;
    if (!isfinite(w) || kin_chord(P, M, kax, 0.5 * w + mr, med, NULL, C) != 0)
        return -1;
    *width = w;
    return 0;
}

static int not_pig(gait_error *err, const char *name, gait_markerset ms)
{
    return gait_error_set(err, GAIT_EINVAL,
                          "%s: a static calibration needs a Plug-in Gait marker set (LASI, RASI, "
                          "LKNE, RKNE, LANK, RANK, ...), not '%s'",
                          name, gait_markerset_name(ms));
}

static int calibrate(const gait_trial *t, const char *name, const int kad[2], const double kad_arm[2],
                     const gait_kin_options *opt, gait_kin_static *out, gait_error *err)
{
    /* UNKNOWN also when the label table could not be allocated: the
     * joints below tell that apart (GAIT_ENOMEM) */
    gait_markerset ms = gait_markerset_detect(t);
    if (ms != GAIT_MARKERSET_PIG && ms != GAIT_MARKERSET_UNKNOWN)
        return not_pig(err, name, ms);
    gait_kin_options o;
    if (opt)
        o = *opt;
    else
        gait_kin_options_default(&o);
    gait_kin_static c;
    memset(&c, 0, sizeof c);
    gait_trial_measures_get(t, &c.measures);
    c.foot_flat = o.foot_flat != 0;
    for (int s = 0; s < 2; s++) {
        c.kad_arm_m[s] = kad[s] ? kad_arm[s] : NAN;
        c.thigh_rotation_deg[s] = c.shank_rotation_deg[s] = c.tibial_torsion_deg[s] = NAN;
        c.foot_offset_deg[s] = c.heel_offset_deg[s] = NAN;
        for (int k = 0; k < 3; k++)
            c.knee_node_m[s][k] = c.ankle_node_m[s][k] = NAN;
    }
    c.marker_radius_m = isfinite(o.marker_radius_m)         ? o.marker_radius_m
                        : isfinite(c.measures.marker_diameter_m) ? 0.5 * c.measures.marker_diameter_m
                                                                 : 0.007;
    const double mr = c.marker_radius_m;

    /* the markers, averaged over the standing frames */
    static const char *const names[2][10] = {
        {"LASI", "LKNE", "LKNM|LMKNE|LMKN|LKNEM|LMFC|LKNEEMED", "LTHI", "LANK",
         "LMED|LMMA|LMMAL|LANKM|LANM|LMMALL", "LTIB", "LHEE", "LTOE", "LKAX"},
        {"RASI", "RKNE", "RKNM|RMKNE|RMKN|RKNEM|RMFC|RKNEEMED", "RTHI", "RANK",
         "RMED|RMMA|RMMAL|RANKM|RANM|RMMALL", "RTIB", "RHEE", "RTOE", "RKAX"}};
    enum { ASI, KNE, KNM, THI, ANK, MED, TIB, HEE, TOE, KAX, NM };
    double P[2][NM][3];
    int have[2][NM], idx[2][NM], used[2 * NM], n_used = 0;
    size_t frames = 0;
    /* which markers the trial has (measured in any frame), then their
     * means over the frames that have all of them */
    frame_set fs = {used, 0, 0};
    for (int s = 0; s < 2; s++)
        for (int q = 0; q < NM; q++) {
            idx[s][q] = q == KAX && !kad[s] ? -1 : find_alias(t, names[s][q]);
            if ((have[s][q] = kin_measured(t, idx[s][q])))
                used[n_used++] = idx[s][q];
            else
                P[s][q][0] = P[s][q][1] = P[s][q][2] = NAN;
        }
    fs.n_ids = n_used;
    fs.common = 1;
    size_t n_common = 0;
    for (size_t f = 0; f < gait_trial_n_frames(t); f++)
        n_common += (size_t)frame_used(t, &fs, f);
    fs.common = n_common > 0;
    c.motion_m = 0.0;
    for (int s = 0; s < 2; s++)
        for (int q = 0; q < NM; q++) {
            double rms;
            size_t m;
            if (!have[s][q])
                continue;
            mean_point(t, &fs, idx[s][q], P[s][q], &rms, &m);
            c.motion_m = fmax(c.motion_m, rms);
            if (q == ASI)
                frames = frames > m ? frames : m;
        }
    if (!have[0][ASI] || !have[1][ASI] || !have[0][KNE] || !have[1][KNE] || !have[0][ANK] ||
        !have[1][ANK])
        return ms == GAIT_MARKERSET_UNKNOWN ? not_pig(err, name, ms)
                                            : gait_error_set(err, GAIT_ENOTFOUND,
                              "%s: no frame of the pelvis, knee and ankle markers to calibrate on",
                              name);
    if (c.motion_m > STATIC_MAX_MOTION_M)
        return gait_error_set(err, GAIT_EINVAL,
                              "%s: not a standing trial: a marker moves %.0f mm RMS about its "
                              "mean (at most %.0f mm for a static calibration)",
                              name, 1e3 * c.motion_m, 1e3 * STATIC_MAX_MOTION_M);
    c.n_frames = frames;

    /* the static's own joint centres (its hip centre; the knee and ankle
     * where no medial marker is), from its measurements */
    gait_kin_options jo = o;
    jo.foot_flat = 0;
    jo.marker_radius_m = mr;
    for (int s = 0; s < 2; s++) {
        jo.thigh_rotation_deg[s] = jo.shank_rotation_deg[s] = 0.0;
        for (int k = 0; k < 3; k++)
            jo.knee_node_m[s][k] = jo.ankle_node_m[s][k] = NAN;
    }
    gait_kin_joints *J = NULL;
    int rc = gait_kin_joints_from_trial(t, &jo, &J, err);
    if (rc == GAIT_ENOTFOUND && ms == GAIT_MARKERSET_UNKNOWN)
        return not_pig(err, name, ms);
    if (rc != GAIT_OK)
        return rc;
    if (J->markerset != GAIT_MARKERSET_PIG) {
        ms = J->markerset;
        gait_kin_joints_free(J);
        return not_pig(err, name, ms);
    }
    c.centres = J->centres;
    double pel_up[3], pel_c[3];
    mean_joint(J, t, &fs, GAIT_JOINT_PELVIS_UP, pel_up);
    mean_joint(J, t, &fs, GAIT_JOINT_PELVIS, pel_c);
    double hjc[2][3], kjc_j[2][3], ajc_j[2][3];
    for (int s = 0; s < 2; s++) {
        gait_side sd = s ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        mean_joint(J, t, &fs, gait_joint_side(GAIT_JOINT_HIP_L, sd), hjc[s]);
        mean_joint(J, t, &fs, gait_joint_side(GAIT_JOINT_KNEE_L, sd), kjc_j[s]);
        mean_joint(J, t, &fs, gait_joint_side(GAIT_JOINT_ANKLE_L, sd), ajc_j[s]);
    }
    int up_axis = J->up_axis, up_sign = J->up_sign;
    gait_kin_joints_free(J);

    /* the static's sagittal plane: up the lab's vertical (the trial's, else
     * the lab axis nearest the pelvis' up axis), forward the ASIS line's
     * horizontal normal pointing away from the back */
    double pu[3];
    kin_sub3(pel_up, pel_c, pu);
    if (!kin_fin3(pu) || kin_unit3(pu) != 0)
        return gait_error_set(err, GAIT_EINVAL, "%s: no pelvis frame in the static trial", name);
    double up[3] = {0, 0, 0};
    if (up_axis >= 0 && up_axis <= 2 && (up_sign == 1 || up_sign == -1)) {
        up[up_axis] = up_sign;
    } else {
        int ax = 0;
        for (int k = 1; k < 3; k++)
            if (fabs(pu[k]) > fabs(pu[ax]))
                ax = k;
        up[ax] = pu[ax] > 0 ? 1.0 : -1.0;
    }
    double yl[3]; /* to the left */
    kin_sub3(P[0][ASI], P[1][ASI], yl);
    double fw[3];
    kin_cross3(yl, up, fw); /* y x z = x: forward */
    if (perp(fw, up, fw) != 0)
        return gait_error_set(err, GAIT_EINVAL, "%s: the ASIS line is vertical", name);

    /* sagittal angles of the standing pose, gait_kin.h's conventions in
     * the plane (fw, up): theta_leg = atan2(d . fw, -d . up) for a segment
     * from its proximal to its distal joint, theta_pelvis = atan2(-d . fw,
     * d . up) for the pelvis axis, pelvic tilt = -theta_pelvis */
    const double th_pel = atan2(-kin_dot3(pu, fw), kin_dot3(pu, up)) * RAD2DEG_S;
    c.standing_pelvic_tilt_deg = -th_pel;
    for (int s = 0; s < 2; s++) {
        int left = s == 0;
        double kjc[3], ajc[3];
        /* the side's medial direction, across the ASIS line */
        double med[3];
        for (int k = 0; k < 3; k++)
            med[k] = left ? -yl[k] : yl[k];
        /* the knee: midway to a medial marker; else on a KAD's axis (its
         * KAX arm lies along the flexion axis, pyCGM2's Kad decorator
         * alike); else the walk's own centre */
        if (have[s][KNM]) {
            medial_centre(P[s][KNE], P[s][KNM], mr, kjc, &c.measures.knee_width_m[s]);
            c.knee_axis[s] = GAIT_STATIC_AXIS_MEDIAL;
        } else if (have[s][KAX] && kad_centre(hjc[s], P[s][KNE], P[s][KAX], o.knee_width_m[s], mr, med,
                                              kjc, &c.measures.knee_width_m[s]) == 0) {
            c.knee_axis[s] = GAIT_STATIC_AXIS_KAD;
        } else {
            memcpy(kjc, kjc_j[s], sizeof kjc);
            if (have[s][KAX])
                c.warnings |= GAIT_STATIC_KAD_WIDTH;
        }
        /* the ankle alike: with a KAD and no medial malleolus, the ankle
         * axis parallel to the knee's (Plug-in Gait's KAD static without
         * tibial torsion), the chord in the plane of the knee centre, ANK
         * and KAX */
        const int kad_knee = c.knee_axis[s] == GAIT_STATIC_AXIS_KAD;
        if (have[s][MED]) {
            medial_centre(P[s][ANK], P[s][MED], mr, ajc, &c.measures.ankle_width_m[s]);
            c.ankle_axis[s] = GAIT_STATIC_AXIS_MEDIAL;
        } else if (kad_knee && kad_centre(kjc, P[s][ANK], P[s][KAX], o.ankle_width_m[s], mr, med, ajc,
                                          &c.measures.ankle_width_m[s]) == 0) {
            c.ankle_axis[s] = GAIT_STATIC_AXIS_KAD;
        } else {
            memcpy(ajc, ajc_j[s], sizeof ajc);
            if (kad_knee)
                c.warnings |= GAIT_STATIC_KAD_WIDTH;
        }
        /* the centres as nodes of the walk's wand frames, exact whatever
         * the anatomy (a malleolar axis inclined to the shank puts the
         * ankle centre off the chord's right angle by 10 deg and more);
         * left NaN where the points are degenerate */
        if (c.knee_axis[s] && have[s][THI])
            (void)kin_node_of(hjc[s], P[s][KNE], P[s][THI], med, kjc, c.knee_node_m[s]);
        if (c.ankle_axis[s] && have[s][TIB])
            (void)kin_node_of(kjc, P[s][ANK], P[s][TIB], med, ajc, c.ankle_node_m[s]);
        /* the wands against the flexion axes the static located */
        if (c.knee_axis[s] && have[s][THI] && kin_fin3(hjc[s]))
            c.thigh_rotation_deg[s] = wand_offset(hjc[s], P[s][KNE], P[s][THI], kjc, left);
        if (c.ankle_axis[s] && have[s][TIB] && kin_fin3(kjc))
            c.shank_rotation_deg[s] = wand_offset(kjc, P[s][ANK], P[s][TIB], ajc, left);
        /* tibial torsion: the ankle axis' lateral direction from the
         * knee's (KNE - medial marker, or the KAD's KAX arm) about the
         * shank, posterior (external) positive */
        if (c.knee_axis[s] && have[s][MED]) {
            double u[3], lk[3], la[3];
            kin_sub3(kjc, ajc, u);
            kin_sub3(c.knee_axis[s] == GAIT_STATIC_AXIS_KAD ? P[s][KAX] : P[s][KNE],
                     c.knee_axis[s] == GAIT_STATIC_AXIS_KAD ? P[s][KNE] : P[s][KNM], lk);
            kin_sub3(P[s][ANK], P[s][MED], la);
            if (kin_unit3(u) == 0)
                c.tibial_torsion_deg[s] = rotation_about(u, la, lk, left);
        }
        /* the foot: Plug-in Gait's static plantarflexion offset. The
         * reference is the heel->toe line, or the floor (foot flat: the
         * heel taken at the toe's height); a walk's foot line (ankle->toe
         * without heel markers, heel->toe with them) reads that reference
         * in the static:
         *   offset = theta_ref - theta_line(static) */
        double ref = NAN;
        if (have[s][TOE] && kin_fin3(ajc)) {
            ref = c.foot_flat         ? 0.0
                  : have[s][HEE] ? foot_line(P[s][HEE], P[s][TOE], fw, up)
                                 : NAN;
            c.foot_offset_deg[s] = ref - foot_line(ajc, P[s][TOE], fw, up);
            if (have[s][HEE])
                c.heel_offset_deg[s] = ref - foot_line(P[s][HEE], P[s][TOE], fw, up);
        }
        double dt[3], ds[3];
        kin_sub3(kjc, hjc[s], dt);
        kin_sub3(ajc, kjc, ds);
        const double th_t = atan2(kin_dot3(dt, fw), -kin_dot3(dt, up)) * RAD2DEG_S;
        const double th_s = atan2(kin_dot3(ds, fw), -kin_dot3(ds, up)) * RAD2DEG_S;
        c.standing_hip_deg[s] = th_t - th_pel;
        c.standing_knee_deg[s] = th_t - th_s;
        c.standing_ankle_deg[s] = ref - th_s;
    }
    /* plausibility: a medial marker mislabelled gives a width no knee has
     * (dropped, as gait_trial_set_measures drops one); an implausible foot
     * or wand figure is kept and said */
    for (int s = 0; s < 2; s++) {
        double *kw = &c.measures.knee_width_m[s], *aw = &c.measures.ankle_width_m[s];
        if (isfinite(*kw) && !(*kw >= 0.04 && *kw <= 0.25)) {
            *kw = NAN;
            c.warnings |= GAIT_STATIC_WIDTH_RANGE;
        }
        if (isfinite(*aw) && !(*aw >= 0.03 && *aw <= 0.20)) {
            *aw = NAN;
            c.warnings |= GAIT_STATIC_WIDTH_RANGE;
        }
        const double fo[2] = {c.foot_offset_deg[s], c.heel_offset_deg[s]};
        for (int q = 0; q < 2; q++)
            if (isfinite(fo[q]) && !(fo[q] >= -5.0 && fo[q] <= 40.0))
                c.warnings |= GAIT_STATIC_FOOT_RANGE;
        if (fabs(c.thigh_rotation_deg[s]) > 45.0 || fabs(c.shank_rotation_deg[s]) > 45.0)
            c.warnings |= GAIT_STATIC_WAND_RANGE;
    }
    *out = c;
    return GAIT_OK;
}

int gait_kin_static_calibrate(const gait_trial *t, const gait_kin_options *opt, gait_kin_static *out,
                              gait_error *err)
{
    if (!t || !out)
        return gait_error_set(err, GAIT_EINVAL, "static calibration: NULL trial or output");
    const char *name = gait_trial_name(t);
    if (!name || !*name)
        name = "static trial";
    gait_trial *w = NULL;
    int kad[2];
    double arm[2];
    int rc = kad_trial(t, name, &w, kad, arm, err);
    if (rc != GAIT_OK)
        return rc;
    rc = calibrate(w ? w : t, name, kad, arm, opt, out, err);
    gait_trial_free(w);
    return rc;
}
