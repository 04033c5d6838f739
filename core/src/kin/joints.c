/* Canonical joints from the marker sets we meet; names; options. */
#include <ctype.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/kin.h"
#include "base/la.h"
#include "kin/kin_internal.h"

static const char *const joint_names[GAIT_JOINT_COUNT] = {
    "pelvis", "neck",
    "hip_l", "knee_l", "ankle_l", "heel_l", "toe_l", "shoulder_l",
    "hip_r", "knee_r", "ankle_r", "heel_r", "toe_r", "shoulder_r", "pelvis_up"};

const char *gait_kin_joint_name(int joint)
{
    return (joint >= 0 && joint < GAIT_JOINT_COUNT) ? joint_names[joint] : NULL;
}

int gait_joint_side(int left_joint, gait_side side)
{
    if (left_joint < GAIT_JOINT_HIP_L || left_joint > GAIT_JOINT_SHOULDER_L)
        return left_joint;
    return side == GAIT_SIDE_RIGHT ? left_joint + GAIT_JOINT_SIDE_OFFSET : left_joint;
}

const char *gait_markerset_name(gait_markerset m)
{
    switch (m) {
    case GAIT_MARKERSET_PIG: return "pig";
    case GAIT_MARKERSET_WINTER: return "winter";
    case GAIT_MARKERSET_OPENSIM: return "opensim";
    case GAIT_MARKERSET_KINECT: return "kinect";
    case GAIT_MARKERSET_CANONICAL: return "canonical";
    case GAIT_MARKERSET_UNKNOWN: break;
    }
    return "unknown";
}

void gait_kin_options_default(gait_kin_options *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->cutoff_hz = 6.0;
    o->max_gap_frames = 10;
    o->resample_hz = 0.0;
    o->events = GAIT_EVENTS_AUTO;
    o->force_threshold_n = 20.0;
    o->up_axis = -1;
    o->up_sign = 0;
    o->hjc = GAIT_HJC_AUTO;
    for (int s = 0; s < 2; s++) {
        o->leg_length_m[s] = NAN;
        o->knee_width_m[s] = NAN;
        o->ankle_width_m[s] = NAN;
    }
    o->marker_radius_m = NAN;
    for (int s = 0; s < 2; s++)
        for (int k = 0; k < 3; k++)
            o->knee_node_m[s][k] = o->ankle_node_m[s][k] = NAN;
    o->min_stride_s = 0.6;
    o->max_stride_s = 2.5;
}

void kin_centres_unknown(gait_kin_centres *c)
{
    memset(c, 0, sizeof *c);
    for (int s = 0; s < 2; s++)
        c->leg_length_m[s] = c->knee_width_m[s] = c->ankle_width_m[s] = c->thigh_rotation_deg[s] =
            c->shank_rotation_deg[s] = NAN;
    c->marker_radius_m = NAN;
}

int gait_kin_joints_create(gait_kin_joints **out, size_t n_frames, double rate_hz, gait_error *err)
{
    if (!out || !(rate_hz > 0.0))
        return gait_error_set(err, GAIT_EINVAL, "kin joints: NULL output or rate %g Hz", rate_hz);
    if (n_frames > GAIT_TRIAL_MAX_FRAMES)
        return gait_error_set(err, GAIT_ERANGE, "kin joints: %zu frames over the cap %u",
                              n_frames, GAIT_TRIAL_MAX_FRAMES);
    gait_kin_joints *j = calloc(1, sizeof *j);
    double *xyz = malloc((n_frames ? n_frames : 1) * KIN_J * 3 * sizeof *xyz);
    if (!j || !xyz) {
        free(j);
        free(xyz);
        return gait_error_set(err, GAIT_ENOMEM, "kin joints: no memory for %zu frames", n_frames);
    }
    for (size_t i = 0; i < n_frames * KIN_J * 3; i++)
        xyz[i] = NAN;
    j->n_frames = n_frames;
    j->rate_hz = rate_hz;
    j->up_axis = -1;
    j->xyz = xyz;
    kin_centres_unknown(&j->centres);
    *out = j;
    return GAIT_OK;
}

void gait_kin_joints_free(gait_kin_joints *j)
{
    if (!j)
        return;
    free(j->xyz);
    free(j);
}

void gait_kin_joints_frame(const gait_kin_joints *j, size_t f, gait_kin_frame *out)
{
    out->time_s = j->start_time_s + (double)f / j->rate_hz;
    out->valid = 0;
    const double *p = j->xyz + f * KIN_J * 3;
    for (int k = 0; k < KIN_J; k++) {
        out->xyz[k][0] = p[3 * k];
        out->xyz[k][1] = p[3 * k + 1];
        out->xyz[k][2] = p[3 * k + 2];
        if (isfinite(p[3 * k]) && isfinite(p[3 * k + 1]) && isfinite(p[3 * k + 2]))
            out->valid |= 1u << k;
    }
}

/* ---- label lookup ---------------------------------------------------- */

/* Normalised label: the part after a subject prefix "Bob:", lower case,
 * letters and digits only ("R.Thigh.Upper" -> "rthighupper"). */
static void norm_label(const char *in, char *out, size_t cap)
{
    const char *c = strrchr(in, ':');
    if (c)
        in = c + 1;
    size_t k = 0;
    for (; *in && k + 1 < cap; in++)
        if (isalnum((unsigned char)*in))
            out[k++] = (char)tolower((unsigned char)*in);
    out[k] = '\0';
}

typedef struct labels {
    size_t n;
    char (*norm)[GAIT_LABEL_MAX];
} labels;

static int labels_load(const gait_trial *t, labels *L)
{
    L->n = gait_trial_n_points(t);
    L->norm = calloc(L->n ? L->n : 1, sizeof *L->norm);
    if (!L->norm)
        return GAIT_ENOMEM;
    for (size_t i = 0; i < L->n; i++) {
        const char *s = gait_trial_label(t, i);
        norm_label(s ? s : "", L->norm[i], GAIT_LABEL_MAX);
    }
    return GAIT_OK;
}

/* Index of the first label among a '|'-separated list of normalised
 * aliases, -1 when none is present. */
static int find_any(const labels *L, const char *aliases)
{
    char want[GAIT_LABEL_MAX];
    const char *p = aliases;
    while (kin_alias_next(&p, want, sizeof want))
        for (size_t i = 0; i < L->n; i++)
            if (strcmp(L->norm[i], want) == 0)
                return (int)i;
    return -1;
}

/* ---- marker set tables ------------------------------------------------ */

/* Point aliases per canonical joint for the sets where a joint is one
 * point (Kinect, Winter, canonical); NULL when the set lacks the joint. */
static const char *const kinect_map[GAIT_JOINT_COUNT] = {
    "spinebase", "neck",
    "hipl|hipleft", "kneel|kneeleft", "anklel|ankleleft", NULL, "footl|footleft",
    "shoulderl|shoulderleft|shouldl",
    "hipr|hipright", "kneer|kneeright", "ankler|ankleright", NULL, "footr|footright",
    "shoulderr|shoulderright|shouldr"};

static const char *const winter_map[GAIT_JOINT_COUNT] = {
    "righthip", "ribcage",
    NULL, NULL, NULL, NULL, NULL, NULL,
    "righthip", "rightknee", "rightankle", "rightheel", "righttoe", NULL};

static int has_all(const labels *L, const char *const *list, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (find_any(L, list[i]) < 0)
            return 0;
    return 1;
}

static const char *const pig_req[] = {"lasi", "rasi", "lkne", "rkne", "lank", "rank"};
static const char *const osim_req[] = {"rasis", "lasis", "vsacral", "rheel", "lheel", "rtoetip",
                                       "ltoetip", "rshankupper", "lshankupper"};
static const char *const kinect_req[] = {"hipl|hipleft", "kneel|kneeleft", "anklel|ankleleft",
                                         "hipr|hipright", "kneer|kneeright", "ankler|ankleright",
                                         "spinebase"};
static const char *const winter_req[] = {"righthip", "rightknee", "rightankle", "rightheel",
                                         "righttoe"};

static gait_markerset detect(const labels *L)
{
    /* canonical names: "pelvis" plus the leg joints ("hip_l" normalises
     * like Kinect's "HipL", so "pelvis" tells them apart) */
    int canon = find_any(L, "pelvis") >= 0;
    for (int j = GAIT_JOINT_HIP_L; j <= GAIT_JOINT_ANKLE_R; j++) {
        char nm[GAIT_LABEL_MAX];
        norm_label(joint_names[j], nm, sizeof nm);
        if (j == GAIT_JOINT_SHOULDER_L || j == GAIT_JOINT_HEEL_L || j == GAIT_JOINT_TOE_L)
            continue;
        if (find_any(L, nm) < 0)
            canon = 0;
    }
    if (canon)
        return GAIT_MARKERSET_CANONICAL;
    if (has_all(L, pig_req, sizeof pig_req / sizeof *pig_req))
        return GAIT_MARKERSET_PIG;
    if (has_all(L, osim_req, sizeof osim_req / sizeof *osim_req))
        return GAIT_MARKERSET_OPENSIM;
    if (has_all(L, kinect_req, sizeof kinect_req / sizeof *kinect_req))
        return GAIT_MARKERSET_KINECT;
    if (has_all(L, winter_req, sizeof winter_req / sizeof *winter_req))
        return GAIT_MARKERSET_WINTER;
    return GAIT_MARKERSET_UNKNOWN;
}

gait_markerset gait_markerset_detect(const gait_trial *t)
{
    labels L;
    if (!t || labels_load(t, &L) != GAIT_OK)
        return GAIT_MARKERSET_UNKNOWN;
    gait_markerset m = detect(&L);
    free(L.norm);
    return m;
}

/* ---- small vector helpers -------------------------------------------- */

static void set_nan3(double *p)
{
    p[0] = p[1] = p[2] = NAN;
}
static void mid3(const double *a, const double *b, double *r)
{
    if (!kin_fin3(a) || !kin_fin3(b)) {
        set_nan3(r);
        return;
    }
    r[0] = 0.5 * (a[0] + b[0]);
    r[1] = 0.5 * (a[1] + b[1]);
    r[2] = 0.5 * (a[2] + b[2]);
}

/* Point sample scaled to metres (the trial holds metres already). */
static const double *pt(const gait_trial *t, int idx, size_t f)
{
    return idx < 0 ? NULL : gait_trial_point(t, f, (size_t)idx);
}

/* ---- pelvis-based sets (Plug-in Gait, OpenSim) ----------------------- */

typedef struct pelvis_ids {
    int lasi, rasi, lpsi, rpsi, sacr;
} pelvis_ids;

/* Pelvis frame (Plug-in Gait / ISB): origin mid-ASIS, y to the left
 * (RASI -> LASI), x forward (from the PSIS midpoint or SACR, made
 * orthogonal to y), z = x X y up. Returns -1 when markers are missing. */
static int pelvis_frame(const gait_trial *t, const pelvis_ids *id, size_t f, double O[3],
                        double ex[3], double ey[3], double ez[3], double *pw, double *pd)
{
    const double *la = pt(t, id->lasi, f), *ra = pt(t, id->rasi, f);
    double back[3];
    if (!kin_fin3(la) || !kin_fin3(ra))
        return -1;
    const double *lp = pt(t, id->lpsi, f), *rp = pt(t, id->rpsi, f), *sc = pt(t, id->sacr, f);
    if (kin_fin3(lp) && kin_fin3(rp))
        mid3(lp, rp, back);
    else if (kin_fin3(sc))
        memcpy(back, sc, sizeof back);
    else
        return -1;
    mid3(la, ra, O);
    kin_sub3(la, ra, ey);
    *pw = sqrt(kin_dot3(ey, ey));
    if (kin_unit3(ey) != 0)
        return -1;
    double v[3];
    kin_sub3(O, back, v);
    *pd = sqrt(kin_dot3(v, v));
    double d = kin_dot3(v, ey);
    for (int k = 0; k < 3; k++)
        ex[k] = v[k] - d * ey[k];
    if (kin_unit3(ex) != 0)
        return -1;
    kin_cross3(ex, ey, ez);
    return 0;
}

/* Hip joint centres in the pelvis frame (x forward, y left, z up), metres.
 *
 * Hara et al. 2016 (CT of 157 pelves, leg length LL alone; mm, from the
 * mid-ASIS, the ASIS bone: the markers sit mr and a 2 mm base plate
 * anterior of it, as pyCGM2 takes it):
 *   x = 11 - 0.063 LL - mr - 2,  y = +-(8 + 0.086 LL),  z = -9 - 0.078 LL
 *
 * Harrington et al. 2007 (ISB frame x anterior, y superior, z right; mm):
 *   x = -0.24 PD - 9.9,  y = -0.30 PW - 10.9,  z = +-(0.33 PW + 7.3)
 * with PW the inter-ASIS distance and PD the mid-ASIS to mid-PSIS depth.
 *
 * Davis et al. 1991 (Plug-in Gait): with leg length L, C = 0.115 L - 0.0153,
 * theta = 0.5 rad, beta = 0.314 rad, xdis = 0.1288 L - 0.04856 (ASIS to
 * trochanter), mr the marker radius, aa = PW / 2:
 *   x = C cos(theta) sin(beta) - (xdis + mr) cos(beta)
 *   y = -(C sin(theta) - aa)   (left hip; negated for the right)
 *   z = -C cos(theta) cos(beta) - (xdis + mr) sin(beta) */
static void hjc_local(gait_hjc_method hm, double pw, double pd, double leg, double mr, int left,
                      double out[3])
{
    if (hm == GAIT_HJC_HARA) {
        double LL = leg * 1000.0;
        out[0] = (11.0 - 0.063 * LL - 1000.0 * mr - 2.0) / 1000.0;
        out[1] = (left ? 1.0 : -1.0) * (8.0 + 0.086 * LL) / 1000.0;
        out[2] = (-9.0 - 0.078 * LL) / 1000.0;
    } else if (hm == GAIT_HJC_HARRINGTON) {
        double PW = pw * 1000.0, PD = pd * 1000.0;
        out[0] = (-0.24 * PD - 9.9) / 1000.0;
        out[1] = (left ? 1.0 : -1.0) * (0.33 * PW + 7.3) / 1000.0;
        out[2] = (-0.30 * PW - 10.9) / 1000.0;
    } else {
        const double th = 0.5, be = 0.314;
        double C = 0.115 * leg - 0.0153;
        double xdis = 0.1288 * leg - 0.04856;
        double aa = 0.5 * pw;
        out[0] = C * cos(th) * sin(be) - (xdis + mr) * cos(be);
        out[1] = (left ? 1.0 : -1.0) * (aa - C * sin(th));
        out[2] = -C * cos(th) * cos(be) - (xdis + mr) * sin(be);
    }
}

/* Medial offset of a lateral marker (knee, ankle) by half the joint width
 * plus the marker radius, along the pelvis lateral axis towards the
 * midline: the medial direction of the shank axis is close to it in gait. */
static void medial_offset(double *p, const double ey[3], int left, double width, double mr)
{
    if (!isfinite(width) || !kin_fin3(p))
        return;
    double d = 0.5 * width + mr;
    double s = left ? -1.0 : 1.0; /* left leg: towards -y (right) */
    for (int k = 0; k < 3; k++)
        p[k] += s * d * ey[k];
}

/* J on the Thales circle over P-M (right angle at J) at |J - M| = d: with
 * L = |P - M|, u = (P - M) / L and v the unit vector of the P, M, W plane
 * orthogonal to u on the medial side, turned about u by beta (turn =
 * {cos beta, sin beta}, taken once per trial, not per frame),
 *   v' = cos(beta) v + sin(beta) (u x v),
 *   J = M + (d^2 / L) u + d sqrt(1 - d^2 / L^2) v',
 * the closed form of the point Vicon's chord function iterates to (beta:
 * its rotation of the wand plane by the static trial's offset). */
int kin_chord(const double P[3], const double M[3], const double W[3], double d,
              const double medial[3], const double turn[2], double J[3])
{
    if (!kin_fin3(P) || !kin_fin3(M) || !kin_fin3(W) || !kin_fin3(medial) || !(d > 0.0) ||
        (turn && !(isfinite(turn[0]) && isfinite(turn[1]))))
        return -1;
    double u[3], w[3], n[3], v[3];
    kin_sub3(P, M, u);
    double L = sqrt(kin_dot3(u, u));
    if (!(L > d) || kin_unit3(u) != 0)
        return -1;
    kin_sub3(W, M, w);
    kin_cross3(u, w, n);
    if (kin_unit3(n) != 0)
        return -1;
    kin_cross3(n, u, v);
    if (kin_dot3(v, medial) < 0.0)
        for (int k = 0; k < 3; k++)
            v[k] = -v[k];
    if (turn && (turn[1] != 0.0 || turn[0] != 1.0)) {
        double uv[3];
        const double cb = turn[0], sb = turn[1];
        kin_cross3(u, v, uv);
        for (int k = 0; k < 3; k++)
            v[k] = cb * v[k] + sb * uv[k];
    }
    double a = d * d / L, b = d * sqrt(1.0 - (d / L) * (d / L));
    for (int k = 0; k < 3; k++)
        J[k] = M[k] + a * u[k] + b * v[k];
    return 0;
}

/* The frame of a chord at M: e1 = u = (P - M) / |P - M|, e2 the medial
 * unit across u in the plane of P, M, W, e3 = e1 x e2. -1 when degenerate. */
static int node_frame(const double P[3], const double M[3], const double W[3], const double medial[3],
                      double e1[3], double e2[3], double e3[3])
{
    if (!kin_fin3(P) || !kin_fin3(M) || !kin_fin3(W) || !kin_fin3(medial))
        return -1;
    double w[3], n[3];
    kin_sub3(P, M, e1);
    if (kin_unit3(e1) != 0)
        return -1;
    kin_sub3(W, M, w);
    kin_cross3(e1, w, n);
    if (kin_unit3(n) != 0)
        return -1;
    kin_cross3(n, e1, e2);
    if (kin_dot3(e2, medial) < 0.0)
        for (int k = 0; k < 3; k++)
            e2[k] = -e2[k];
    kin_cross3(e1, e2, e3);
    return 0;
}

/* A centre fixed in the segment's markers (a static trial's, measured
 * there from medial markers): J = M + x e1 + y e2 + z e3 in the chord's
 * frame, with node = (x, y, z) = ((C - M) . e1, (C - M) . e2, (C - M) . e3)
 * in the static. The chord is its special case x = d^2 / L, z = 0 (turned
 * by beta: z != 0); a malleolar axis inclined to the shank (the centre off
 * the Thales circle) needs the general one. */
int kin_node(const double P[3], const double M[3], const double W[3], const double medial[3],
             const double node[3], double J[3])
{
    double e1[3], e2[3], e3[3];
    if (!kin_fin3(node) || node_frame(P, M, W, medial, e1, e2, e3) != 0)
        return -1;
    for (int k = 0; k < 3; k++)
        J[k] = M[k] + node[0] * e1[k] + node[1] * e2[k] + node[2] * e3[k];
    return 0;
}

int kin_node_of(const double P[3], const double M[3], const double W[3], const double medial[3],
                const double C[3], double node[3])
{
    double e1[3], e2[3], e3[3], d[3];
    if (!kin_fin3(C) || node_frame(P, M, W, medial, e1, e2, e3) != 0)
        return -1;
    kin_sub3(C, M, d);
    node[0] = kin_dot3(d, e1);
    node[1] = kin_dot3(d, e2);
    node[2] = kin_dot3(d, e3);
    return 0;
}

/* A wand turned by alpha posterior of the flexion axis turns the chord's
 * medial direction the same way about u = P - M (up the segment): u x v
 * points forward on the left (u up, v to the right), back on the right,
 * so the medial direction is found again by beta = -alpha on the left and
 * +alpha on the right. */
void kin_wand_turn(double alpha_deg, int left, double turn[2])
{
    double b = alpha_deg * M_PI / 180.0;
    if (left)
        b = -b;
    turn[0] = cos(b);
    turn[1] = sin(b);
}

int kin_measured(const gait_trial *t, int idx)
{
    for (size_t f = 0; idx >= 0 && f < gait_trial_n_frames(t); f++)
        if (kin_fin3(gait_trial_point(t, f, (size_t)idx)))
            return 1;
    return 0;
}

int kin_up_check(const double b_in[3], int *axis, int *sign)
{
    double b[3] = {b_in[0], b_in[1], b_in[2]};
    if (*axis < 0 || *axis > 2 || kin_unit3(b) != 0 || (double)*sign * b[*axis] >= 0.5)
        return 0;
    int ax = 0;
    for (int k = 1; k < 3; k++)
        if (fabs(b[k]) > fabs(b[ax]))
            ax = k;
    if (fabs(b[ax]) >= 0.8) {
        *axis = ax;
        *sign = b[ax] > 0 ? 1 : -1;
    } else {
        *axis = -1;
        *sign = 0;
    }
    return 1;
}

/* A declared vertical the body contradicts: a format's convention rather
 * than the lab's (TRC files are Y-up by OpenSim's, but Nexus, QTM and
 * Cortex write theirs in a Z-up lab frame, and a walk read Y-up has its hip
 * at -158 deg): b the mean direction from the ankles to the pelvis over
 * the frames (kin_up_check). */
static void check_up(gait_kin_joints *J)
{
    if (J->up_axis < 0 || !J->present[GAIT_JOINT_PELVIS] || !J->present[GAIT_JOINT_ANKLE_L] ||
        !J->present[GAIT_JOINT_ANKLE_R])
        return;
    double b[3] = {0, 0, 0};
    size_t m = 0;
    for (size_t f = 0; f < J->n_frames; f++) {
        const double *row = J->xyz + f * KIN_J * 3, *p = row + 3 * GAIT_JOINT_PELVIS,
                     *al = row + 3 * GAIT_JOINT_ANKLE_L, *ar = row + 3 * GAIT_JOINT_ANKLE_R;
        if (!kin_fin3(p) || !kin_fin3(al) || !kin_fin3(ar))
            continue;
        for (int k = 0; k < 3; k++)
            b[k] += p[k] - 0.5 * (al[k] + ar[k]);
        m++;
    }
    if (m)
        J->up_contradicted = kin_up_check(b, &J->up_axis, &J->up_sign);
}

/* Mean distance between two points over the frames where both are valid. */
static double mean_dist(const gait_trial *t, int a, int b, size_t n)
{
    double s = 0.0;
    size_t m = 0;
    for (size_t f = 0; f < n; f++) {
        const double *p = pt(t, a, f), *q = pt(t, b, f);
        if (!kin_fin3(p) || !kin_fin3(q))
            continue;
        double v[3];
        kin_sub3(p, q, v);
        s += sqrt(kin_dot3(v, v));
        m++;
    }
    return m ? s / (double)m : NAN;
}

typedef struct leg_ids {
    int knee, ankle, heel, toe, shoulder; /* markers; toe may be a midpoint pair */
    int toe2;                             /* second toe marker to average, -1 */
    int thigh, tibia;                     /* Plug-in Gait's wands THI, TIB, -1 */
} leg_ids;

/* What a pelvis-based set's joints are made of, fixed before the first
 * frame: the markers, the hip centre method and the subject's measurements,
 * which centres have their wand. One trial's (batch) or one stream's
 * (gait_kin_markers): the frame step below is the same for both. */
typedef struct pelvis_plan {
    pelvis_ids id;
    leg_ids leg[2];
    int c7, trunk_markers, pig, harrington;
    gait_hjc_method hm;
    double legl[2], kw[2], aw[2], mr;
    int chord[2][2], node[2][2];  /* [side][knee, ankle] */
    double turn[2][2][2];         /* [side][thigh, shank]: cos, sin of the chord's beta */
    double knee_node[2][3], ankle_node[2][3];
} pelvis_plan;

/* A marker is measured: in a trial, when some frame has it; in a stream,
 * when it is declared (a frame without it is then a gap, as in a trial). */
static int measured(const gait_trial *t, int idx, int stream)
{
    return stream ? idx >= 0 : kin_measured(t, idx);
}

static int pelvis_plan_make(const gait_trial *t, const labels *L, gait_markerset ms,
                            const gait_kin_options *o, int stream, pelvis_plan *P,
                            gait_kin_joints *J, gait_error *err)
{
    pelvis_ids id;
    leg_ids leg[2];
    int c7 = -1, lsho, rsho;
    if (ms == GAIT_MARKERSET_PIG) {
        id.lasi = find_any(L, "lasi");
        id.rasi = find_any(L, "rasi");
        id.lpsi = find_any(L, "lpsi");
        id.rpsi = find_any(L, "rpsi");
        id.sacr = find_any(L, "sacr|sacrum|vsac");
        leg[0] = (leg_ids){find_any(L, "lkne"), find_any(L, "lank"), find_any(L, "lhee"),
                           find_any(L, "ltoe"), -1, -1, find_any(L, "lthi"), find_any(L, "ltib")};
        leg[1] = (leg_ids){find_any(L, "rkne"), find_any(L, "rank"), find_any(L, "rhee"),
                           find_any(L, "rtoe"), -1, -1, find_any(L, "rthi"), find_any(L, "rtib")};
        c7 = find_any(L, "c7");
        lsho = find_any(L, "lsho");
        rsho = find_any(L, "rsho");
    } else {
        /* OpenSim subject01: no knee or ankle markers in the walking trial;
         * Shank.Upper and Midfoot.Lat stand in here and are replaced by the
         * functional (SCoRE) centres afterwards when the clusters allow. */
        id.lasi = find_any(L, "lasis");
        id.rasi = find_any(L, "rasis");
        id.lpsi = find_any(L, "lpsis");
        id.rpsi = find_any(L, "rpsis");
        id.sacr = find_any(L, "vsacral|sacral|vsac");
        leg[0] = (leg_ids){find_any(L, "lshankupper"), find_any(L, "lmidfootlat"),
                           find_any(L, "lheel"), find_any(L, "ltoetip"), -1, -1, -1, -1};
        leg[1] = (leg_ids){find_any(L, "rshankupper"), find_any(L, "rmidfootlat"),
                           find_any(L, "rheel"), find_any(L, "rtoetip"), -1, -1, -1, -1};
        lsho = find_any(L, "lacromium|lacromion");
        rsho = find_any(L, "racromium|racromion");
    }
    leg[0].shoulder = lsho;
    leg[1].shoulder = rsho;
    int have_back = (id.lpsi >= 0 && id.rpsi >= 0) || id.sacr >= 0;
    /* the subject's measurements: as the options give them, else as the
     * trial stores them (C3D PROCESSING), else estimated or left out */
    gait_trial_measures tm;
    gait_trial_measures_get(t, &tm);
    double legl[2], kw[2], aw[2];
    int leg_given[2];
    const double mr = isfinite(o->marker_radius_m)       ? o->marker_radius_m
                      : isfinite(tm.marker_diameter_m) ? 0.5 * tm.marker_diameter_m
                                                       : 0.007;
    for (int s = 0; s < 2; s++) {
        kw[s] = isfinite(o->knee_width_m[s]) ? o->knee_width_m[s] : tm.knee_width_m[s];
        aw[s] = isfinite(o->ankle_width_m[s]) ? o->ankle_width_m[s] : tm.ankle_width_m[s];
        legl[s] = isfinite(o->leg_length_m[s]) ? o->leg_length_m[s] : tm.leg_length_m[s];
        leg_given[s] = isfinite(legl[s]);
    }
    gait_hjc_method hm;
    if (o->hjc == GAIT_HJC_HARRINGTON) {
        if (!have_back)
            return gait_error_set(err, GAIT_ENOTFOUND,
                                  "%s: Harrington hip centre needs LPSI/RPSI or SACR",
                                  gait_trial_name(t));
        hm = GAIT_HJC_HARRINGTON;
    } else if (o->hjc == GAIT_HJC_DAVIS || o->hjc == GAIT_HJC_HARA) {
        hm = o->hjc;
    } else {
        /* a measured leg length is the lab's Plug-in Gait input: its own
         * (Davis) hip centre then, so that the angles are the lab's */
        hm = have_back && !(leg_given[0] && leg_given[1]) ? GAIT_HJC_HARRINGTON : GAIT_HJC_DAVIS;
    }
    const int harrington = hm == GAIT_HJC_HARRINGTON;
    if (!have_back)
        return gait_error_set(err, GAIT_ENOTFOUND,
                              "%s: the pelvis frame needs LPSI/RPSI or SACR markers",
                              gait_trial_name(t));
    size_t n = J->n_frames;
    const int trunk_markers =
        measured(t, c7, stream) || (measured(t, lsho, stream) && measured(t, rsho, stream));
    for (int s = 0; s < 2; s++) {
        if (isfinite(legl[s]) || harrington)
            continue;
        /* Leg length stands in as the mean ASIS-to-ankle-marker distance
         * over the trial (the clinical ASIS-malleolus measure), for Davis
         * and Hara only; a stream has no trial to take it over. */
        if (stream)
            return gait_error_set(err, GAIT_EINVAL,
                                  "%s: the %s hip centre of a live stream needs both leg lengths "
                                  "(measured, or a subject file's), or Harrington's",
                                  gait_trial_name(t), hm == GAIT_HJC_HARA ? "Hara" : "Davis");
        legl[s] = mean_dist(t, s == 0 ? id.lasi : id.rasi, leg[s].ankle, n);
    }
    memset(P, 0, sizeof *P);
    P->id = id;
    P->c7 = c7;
    P->trunk_markers = trunk_markers;
    P->pig = ms == GAIT_MARKERSET_PIG;
    P->harrington = harrington;
    P->hm = hm;
    P->mr = mr;
    for (int s = 0; s < 2; s++) {
        P->leg[s] = leg[s];
        P->legl[s] = legl[s];
        P->kw[s] = kw[s];
        P->aw[s] = aw[s];
        P->chord[s][0] = isfinite(kw[s]) && measured(t, leg[s].thigh, stream);
        P->chord[s][1] = isfinite(aw[s]) && measured(t, leg[s].tibia, stream);
        /* a static trial's centres as nodes of the wand frames: they need
         * the wand, and the ankle's the knee's (its proximal point) */
        P->node[s][0] = kin_fin3(o->knee_node_m[s]) && measured(t, leg[s].thigh, stream);
        P->node[s][1] = kin_fin3(o->ankle_node_m[s]) && measured(t, leg[s].tibia, stream);
        memcpy(P->knee_node[s], o->knee_node_m[s], sizeof P->knee_node[s]);
        memcpy(P->ankle_node[s], o->ankle_node_m[s], sizeof P->ankle_node[s]);
    }
    gait_kin_centres *ce = &J->centres;
    ce->hip = (int)hm;
    ce->marker_radius_m = mr;
    for (int s = 0; s < 2; s++) {
        J->present[gait_joint_side(GAIT_JOINT_HIP_L, s == 0 ? GAIT_SIDE_LEFT : GAIT_SIDE_RIGHT)] = 1;
        int pig = P->pig;
        ce->knee[s] = pig && P->node[s][0] ? GAIT_CENTRE_STATIC
                      : !pig || !isfinite(kw[s]) ? GAIT_CENTRE_MARKER
                      : P->chord[s][0]         ? GAIT_CENTRE_CHORD
                                               : GAIT_CENTRE_MEDIAL;
        ce->ankle[s] = pig && P->node[s][1] ? GAIT_CENTRE_STATIC
                       : !pig || !isfinite(aw[s]) ? GAIT_CENTRE_MARKER
                       : P->chord[s][1]         ? GAIT_CENTRE_CHORD
                                                : GAIT_CENTRE_MEDIAL;
        ce->leg_length_m[s] = harrington ? NAN : legl[s];
        ce->leg_measured[s] = !harrington && leg_given[s];
        ce->knee_width_m[s] = ce->knee[s] ? kw[s] : NAN;
        ce->ankle_width_m[s] = ce->ankle[s] ? aw[s] : NAN;
        ce->thigh_rotation_deg[s] = ce->knee[s] == GAIT_CENTRE_CHORD ? o->thigh_rotation_deg[s] : NAN;
        ce->shank_rotation_deg[s] = ce->ankle[s] == GAIT_CENTRE_CHORD ? o->shank_rotation_deg[s] : NAN;
        kin_wand_turn(o->thigh_rotation_deg[s], s == 0, P->turn[s][0]);
        kin_wand_turn(o->shank_rotation_deg[s], s == 0, P->turn[s][1]);
    }
    J->present[GAIT_JOINT_PELVIS] = 1;
    J->present[GAIT_JOINT_PELVIS_UP] = 1;
    const int jl[5] = {GAIT_JOINT_KNEE_L, GAIT_JOINT_ANKLE_L, GAIT_JOINT_HEEL_L, GAIT_JOINT_TOE_L,
                       GAIT_JOINT_SHOULDER_L};
    for (int s = 0; s < 2; s++) {
        const int ids[5] = {leg[s].knee, leg[s].ankle, leg[s].heel, leg[s].toe, leg[s].shoulder};
        for (int q = 0; q < 5; q++)
            if (ids[q] >= 0)
                J->present[gait_joint_side(jl[q], s == 0 ? GAIT_SIDE_LEFT : GAIT_SIDE_RIGHT)] = 1;
    }
    J->present[GAIT_JOINT_NECK] = (unsigned char)trunk_markers;
    return GAIT_OK;
}

/* A joint with a coordinate that is not finite (markers so far out that
 * the arithmetic overflows) is invalid: NaN in all three, as every
 * invalid sample is. */
static void row_invalid_nan(double *row)
{
    for (int k = 0; k < KIN_J; k++)
        if (!kin_fin3(row + 3 * k))
            set_nan3(row + 3 * k);
}

/* The canonical joints of frame f of t into row ([joint][xyz]): frame-local
 * (a pelvis frame, regressions, chords), so that a trial's and a stream's
 * joints are the same numbers. No allocation. */
static void pelvis_plan_frame(const pelvis_plan *P, const gait_trial *t, size_t f, double *row)
{
    const int harrington = P->harrington;
    double O[3] = {0}, ex[3] = {0}, ey[3] = {0}, ez[3] = {0}, pw = 0, pd = 0;
    int okp = pelvis_frame(t, &P->id, f, O, ex, ey, ez, &pw, &pd) == 0;
    for (int s = 0; s < 2; s++) {
        int left = s == 0;
        const leg_ids *leg = &P->leg[s];
        gait_side side = left ? GAIT_SIDE_LEFT : GAIT_SIDE_RIGHT;
        double *hip = row + 3 * gait_joint_side(GAIT_JOINT_HIP_L, side);
        if (okp && (harrington || isfinite(P->legl[s]))) {
            double h[3];
            hjc_local(P->hm, pw, pd, P->legl[s], P->mr, left, h);
            for (int k = 0; k < 3; k++)
                hip[k] = O[k] + h[0] * ex[k] + h[1] * ey[k] + h[2] * ez[k];
        } else {
            set_nan3(hip);
        }
        const int ids[5] = {leg->knee, leg->ankle, leg->heel, leg->toe, leg->shoulder};
        const int js[5] = {GAIT_JOINT_KNEE_L, GAIT_JOINT_ANKLE_L, GAIT_JOINT_HEEL_L,
                           GAIT_JOINT_TOE_L, GAIT_JOINT_SHOULDER_L};
        for (int q = 0; q < 5; q++) {
            double *dst = row + 3 * gait_joint_side(js[q], side);
            const double *src = pt(t, ids[q], f);
            if (kin_fin3(src))
                memcpy(dst, src, 3 * sizeof *dst);
            else
                set_nan3(dst);
        }
        if (okp && P->pig) {
            /* Plug-in Gait's knee centre from the hip centre, KNE and
             * the thigh wand, its ankle centre from the knee centre,
             * ANK and the tibia wand (chord function); without a wand
             * the marker moved medially along the pelvis axis */
            double med[3];
            for (int k = 0; k < 3; k++)
                med[k] = left ? -ey[k] : ey[k];
            double *kj = row + 3 * gait_joint_side(GAIT_JOINT_KNEE_L, side);
            double *aj = row + 3 * gait_joint_side(GAIT_JOINT_ANKLE_L, side);
            double kne[3], ank[3];
            memcpy(kne, kj, sizeof kne);
            memcpy(ank, aj, sizeof ank);
            /* a frame without its wand is a gap, filled as one: the
             * fallback there would jump by the wand's sagittal share */
            if (P->node[s][0]) {
                if (kin_node(hip, kne, pt(t, leg->thigh, f), med, P->knee_node[s], kj) != 0)
                    set_nan3(kj);
            } else if (!P->chord[s][0])
                medial_offset(kj, ey, left, P->kw[s], P->mr);
            else if (kin_chord(hip, kne, pt(t, leg->thigh, f), 0.5 * P->kw[s] + P->mr, med,
                               P->turn[s][0], kj) != 0)
                set_nan3(kj);
            if (P->node[s][1]) {
                if (kin_node(kj, ank, pt(t, leg->tibia, f), med, P->ankle_node[s], aj) != 0)
                    set_nan3(aj);
            } else if (!P->chord[s][1])
                medial_offset(aj, ey, left, P->aw[s], P->mr);
            else if (kin_chord(kj, ank, pt(t, leg->tibia, f), 0.5 * P->aw[s] + P->mr, med,
                               P->turn[s][1], aj) != 0)
                set_nan3(aj);
        }
    }
    mid3(row + 3 * GAIT_JOINT_HIP_L, row + 3 * GAIT_JOINT_HIP_R, row + 3 * GAIT_JOINT_PELVIS);
    /* the pelvis axis, PELVIS_UP = O_pelvis + 0.5 e_z (O the hip
     * centres' midpoint) */
    double *pu = row + 3 * GAIT_JOINT_PELVIS_UP;
    const double *pc0 = row + 3 * GAIT_JOINT_PELVIS;
    if (okp && kin_fin3(pc0))
        for (int k = 0; k < 3; k++)
            pu[k] = pc0[k] + 0.5 * ez[k];
    else
        set_nan3(pu);
    const double *c = pt(t, P->c7, f);
    if (kin_fin3(c)) {
        memcpy(row + 3 * GAIT_JOINT_NECK, c, 3 * sizeof(double));
    } else if (!P->trunk_markers) {
        /* a lower-body set: no trunk (hip flexion against PELVIS_UP) */
        set_nan3(row + 3 * GAIT_JOINT_NECK);
    } else {
        mid3(row + 3 * GAIT_JOINT_SHOULDER_L, row + 3 * GAIT_JOINT_SHOULDER_R,
             row + 3 * GAIT_JOINT_NECK);
    }
    row_invalid_nan(row);
}

static int fill_pelvis_set(const gait_trial *t, const labels *L, gait_markerset ms,
                           const gait_kin_options *o, gait_kin_joints *J, gait_error *err)
{
    pelvis_plan P;
    int rc = pelvis_plan_make(t, L, ms, o, 0, &P, J, err);
    if (rc != GAIT_OK)
        return rc;
    for (size_t f = 0; f < J->n_frames; f++)
        pelvis_plan_frame(&P, t, f, J->xyz + f * KIN_J * 3);
    return GAIT_OK;
}

/* ---- functional joint centres (SCoRE) ---------------------------------- */

/* Orthonormal frame of a 3-marker cluster: origin the centroid, e1 along
 * m0 -> m1, e2 the part of m0 -> m2 orthogonal to e1, e3 = e1 x e2; R holds
 * e1 e2 e3 as columns (local -> lab). -1 when a marker is missing or the
 * markers are collinear. */
static int cluster_frame(const gait_trial *t, const int id[3], size_t f, double R[9], double o[3])
{
    const double *m[3];
    for (int q = 0; q < 3; q++) {
        m[q] = pt(t, id[q], f);
        if (!kin_fin3(m[q]))
            return -1;
    }
    double e1[3], e2[3], e3[3];
    kin_sub3(m[1], m[0], e1);
    kin_sub3(m[2], m[0], e2);
    if (kin_unit3(e1) != 0)
        return -1;
    double d = kin_dot3(e2, e1);
    for (int k = 0; k < 3; k++)
        e2[k] -= d * e1[k];
    if (kin_unit3(e2) != 0)
        return -1;
    kin_cross3(e1, e2, e3);
    for (int k = 0; k < 3; k++) {
        R[3 * k] = e1[k];
        R[3 * k + 1] = e2[k];
        R[3 * k + 2] = e3[k];
        o[k] = (m[0][k] + m[1][k] + m[2][k]) / 3.0;
    }
    return 0;
}

/* Symmetrical centre of rotation estimation (Ehrig et al. 2006, J Biomech
 * 39:2798): the point fixed in both segments, c_A in A and c_B in B, with
 *   R_A(t) c_A + o_A(t) = R_B(t) c_B + o_B(t)  for all frames t,
 * solved by least squares through the 6 x 6 normal equations of
 * [R_A  -R_B] [c_A; c_B] = o_B - o_A. The joint centre of a frame is the
 * mean of its two images. Writes joint dst of J where both clusters are
 * valid; returns -1 (J untouched) when too few frames or the motion does
 * not determine the point (no rotation). */
/* The least relative rotation between the clusters, over the frames, for
 * which the fit is taken: below it the point is the Tikhonov term's, not
 * the motion's (a walker standing still, clusters that do not turn; the
 * conditioning test cannot tell, its floor is the term). A walk's knee
 * turns 60 deg, its ankle 25. */
#define SCORE_MIN_ROTATION_RAD (10.0 * M_PI / 180.0)

static int score_fit(const gait_trial *t, const int a[3], const int b[3], size_t n_frames,
                     double r[6])
{
    double N[36] = {0};
    memset(r, 0, 6 * sizeof *r);
    size_t used = 0;
    /* Q = R_A^T R_B, B's orientation in A: its first value, and the
     * largest angle of Q_0^T Q from it (cos of it the least) */
    double Q0[9], cos_min = 1.0;
    for (size_t f = 0; f < n_frames; f++) {
        double RA[9], RB[9], oA[3], oB[3];
        if (cluster_frame(t, a, f, RA, oA) != 0 || cluster_frame(t, b, f, RB, oB) != 0)
            continue;
        double Q[9];
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < 3; k++)
                Q[3 * i + k] = RA[i] * RB[k] + RA[3 + i] * RB[3 + k] + RA[6 + i] * RB[6 + k];
        if (!used) {
            memcpy(Q0, Q, sizeof Q);
        } else {
            /* angle of Q_0^T Q: (trace - 1) / 2 = cos */
            double tr = 0;
            for (int i = 0; i < 9; i++)
                tr += Q0[i] * Q[i];
            double c = 0.5 * (tr - 1.0);
            cos_min = c < cos_min ? c : cos_min;
        }
        double M[18]; /* 3 x 6 */
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < 3; k++) {
                M[6 * i + k] = RA[3 * i + k];
                M[6 * i + 3 + k] = -RB[3 * i + k];
            }
        double d[3] = {oB[0] - oA[0], oB[1] - oA[1], oB[2] - oA[2]};
        for (int p = 0; p < 6; p++) {
            for (int q = 0; q < 6; q++)
                for (int i = 0; i < 3; i++)
                    N[6 * p + q] += M[6 * i + p] * M[6 * i + q];
            for (int i = 0; i < 3; i++)
                r[p] += M[6 * i + p] * d[i];
        }
        used++;
    }
    if (used < 20 || !(cos_min < cos(SCORE_MIN_ROTATION_RAD)))
        return -1;
    /* Tikhonov term 1e-6 of the mean diagonal: a rank-deficient motion
     * (pure translation) fails the conditioning test below instead. */
    double tr = 0;
    for (int p = 0; p < 6; p++)
        tr += N[7 * p];
    double Nc[36];
    memcpy(Nc, N, sizeof N);
    for (int p = 0; p < 6; p++)
        Nc[7 * p] += 1e-6 * tr / 6.0;
    if (gait_la_chol(6, Nc) != 0)
        return -1;
    /* smallest pivot against the largest: a hinge that hardly moved leaves
     * its axis undetermined */
    double pmin = INFINITY, pmax = 0;
    for (int p = 0; p < 6; p++) {
        double v = Nc[7 * p] * Nc[7 * p];
        pmin = v < pmin ? v : pmin;
        pmax = v > pmax ? v : pmax;
    }
    if (!(pmin > 1e-8 * pmax))
        return -1;
    gait_la_chol_solve(6, Nc, r);
    return 0;
}

/* The centre in frame f: the mean of R_A c_A + o_A and R_B c_B + o_B (NaN
 * where a cluster is incomplete). */
static void score_point(const gait_trial *t, const int a[3], const int b[3], const double r[6],
                        size_t f, double out[3])
{
    double RA[9], RB[9], oA[3], oB[3];
    if (cluster_frame(t, a, f, RA, oA) != 0 || cluster_frame(t, b, f, RB, oB) != 0) {
        set_nan3(out);
        return;
    }
    for (int i = 0; i < 3; i++) {
        double pa = oA[i], pb = oB[i];
        for (int k = 0; k < 3; k++) {
            pa += RA[3 * i + k] * r[k];
            pb += RB[3 * i + k] * r[3 + k];
        }
        out[i] = 0.5 * (pa + pb);
    }
}

static int score_centre(const gait_trial *t, const int a[3], const int b[3], gait_kin_joints *J,
                        int dst)
{
    double r[6];
    if (score_fit(t, a, b, J->n_frames, r) != 0)
        return -1;
    for (size_t f = 0; f < J->n_frames; f++)
        score_point(t, a, b, r, f, J->xyz + (f * KIN_J + (size_t)dst) * 3);
    J->present[dst] = 1;
    return 0;
}

/* OpenSim subject01: the walking trial has no knee or ankle markers; the
 * knee is the SCoRE centre of the thigh and shank clusters, the ankle that
 * of the shank and foot clusters (heel, midfoot superior and lateral). */
static void opensim_clusters(const labels *L, int s, int id[9])
{
    static const char *const sides[2] = {"l", "r"};
    static const char *const parts[9] = {"thighupper", "thighfront", "thighrear",
                                         "shankupper", "shankfront", "shankrear",
                                         "heel",       "midfootsup", "midfootlat"};
    for (int q = 0; q < 9; q++) {
        char nm[GAIT_LABEL_MAX];
        snprintf(nm, sizeof nm, "%s%s", sides[s], parts[q]);
        id[q] = find_any(L, nm);
    }
}

/* the clusters of the knee (j 0: thigh, shank) or of the ankle (j 1:
 * shank, foot) all labelled: id + 3 j and id + 3 j + 3 */
static int opensim_has(const int id[9], int j)
{
    for (int q = 3 * j; q < 3 * j + 6; q++)
        if (id[q] < 0)
            return 0;
    return 1;
}

/* the canonical joint of functional centre j (0 knee, 1 ankle) of side s */
static int opensim_joint(int j, int s)
{
    return gait_joint_side(j ? GAIT_JOINT_ANKLE_L : GAIT_JOINT_KNEE_L,
                           s ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT);
}

static void opensim_functional(const gait_trial *t, const labels *L, gait_kin_joints *J)
{
    for (int s = 0; s < 2; s++) {
        int id[9];
        opensim_clusters(L, s, id);
        for (int j = 0; j < 2; j++)
            if (opensim_has(id, j) &&
                score_centre(t, id + 3 * j, id + 3 * j + 3, J, opensim_joint(j, s)) == 0) {
                if (j)
                    J->centres.ankle[s] = GAIT_CENTRE_FUNCTIONAL;
                else
                    J->centres.knee[s] = GAIT_CENTRE_FUNCTIONAL;
            }
    }
}

/* The point of each canonical joint for the sets where a joint is one
 * point; the set's joints present in J. */
static void point_set_ids(const labels *L, const char *const *map, int idx[GAIT_JOINT_COUNT],
                          gait_kin_joints *J)
{
    for (int k = 0; k < KIN_J; k++) {
        idx[k] = map[k] ? find_any(L, map[k]) : -1;
        J->present[k] = idx[k] >= 0;
    }
}

static void point_set_frame(const int idx[GAIT_JOINT_COUNT], const gait_trial *t, size_t f,
                            double *row)
{
    for (int k = 0; k < KIN_J; k++) {
        const double *p = pt(t, idx[k], f);
        if (kin_fin3(p))
            memcpy(row + 3 * k, p, 3 * sizeof(double));
        else
            set_nan3(row + 3 * k);
    }
}

/* The canonical set's map, normalised like the labels. */
static void canonical_map(char buf[GAIT_JOINT_COUNT][GAIT_LABEL_MAX],
                          const char *canon[GAIT_JOINT_COUNT])
{
    for (int k = 0; k < KIN_J; k++) {
        norm_label(joint_names[k], buf[k], GAIT_LABEL_MAX);
        canon[k] = buf[k];
    }
}

static int fill_point_set(const gait_trial *t, const labels *L, const char *const *map,
                          gait_kin_joints *J)
{
    int idx[GAIT_JOINT_COUNT];
    point_set_ids(L, map, idx, J);
    for (size_t f = 0; f < J->n_frames; f++)
        point_set_frame(idx, t, f, J->xyz + f * KIN_J * 3);
    return GAIT_OK;
}

static int unknown_set(gait_error *err, const char *name, size_t n)
{
    return gait_error_set(err, GAIT_ENOTFOUND,
                          "%s: no known marker set among %zu point labels (need Plug-in "
                          "Gait LASI RASI LKNE RKNE LANK RANK, Kinect HipL KneeL AnkleL "
                          "SpineBase, OpenSim R.ASIS L.ASIS V.Sacral, Winter RIGHT HIP "
                          "RIGHT KNEE RIGHT ANKLE RIGHT HEEL RIGHT TOE, or canonical names)",
                          name, n);
}

int gait_kin_joints_from_trial(const gait_trial *t, const gait_kin_options *o,
                               gait_kin_joints **out, gait_error *err)
{
    gait_kin_options def;
    if (!t || !out)
        return gait_error_set(err, GAIT_EINVAL, "kin joints: NULL trial or output");
    if (!o) {
        gait_kin_options_default(&def);
        o = &def;
    }
    labels L;
    if (labels_load(t, &L) != GAIT_OK)
        return gait_error_set(err, GAIT_ENOMEM, "kin joints: no memory for labels");
    gait_markerset ms = detect(&L);
    const char *name = gait_trial_name(t) ? gait_trial_name(t) : "trial";
    if (ms == GAIT_MARKERSET_UNKNOWN) {
        free(L.norm);
        return unknown_set(err, name, L.n);
    }
    gait_kin_joints *J;
    int rc = gait_kin_joints_create(&J, gait_trial_n_frames(t), gait_trial_rate(t), err);
    if (rc != GAIT_OK) {
        free(L.norm);
        return rc;
    }
    J->markerset = ms;
    J->start_time_s = gait_trial_start_time(t);
    int sign = 0;
    J->up_axis = gait_trial_up_axis(t, &sign);
    J->up_sign = sign;
    if (J->up_axis < 0 || J->up_axis > 2 || (sign != 1 && sign != -1)) {
        J->up_axis = -1;
        J->up_sign = 0;
    }
    switch (ms) {
    case GAIT_MARKERSET_PIG:
        rc = fill_pelvis_set(t, &L, ms, o, J, err);
        break;
    case GAIT_MARKERSET_OPENSIM:
        rc = fill_pelvis_set(t, &L, ms, o, J, err);
        if (rc == GAIT_OK)
            opensim_functional(t, &L, J);
        break;
    case GAIT_MARKERSET_KINECT:
        rc = fill_point_set(t, &L, kinect_map, J);
        break;
    case GAIT_MARKERSET_WINTER:
        rc = fill_point_set(t, &L, winter_map, J);
        break;
    case GAIT_MARKERSET_CANONICAL: {
        const char *canon[GAIT_JOINT_COUNT];
        char buf[GAIT_JOINT_COUNT][GAIT_LABEL_MAX];
        canonical_map(buf, canon);
        rc = fill_point_set(t, &L, canon, J);
        break;
    }
    case GAIT_MARKERSET_UNKNOWN:
        break;
    }
    free(L.norm);
    if (rc != GAIT_OK) {
        gait_kin_joints_free(J);
        return rc;
    }
    check_up(J);
    *out = J;
    return GAIT_OK;
}

/* ---- live marker streams ---------------------------------------------- */

struct gait_kin_markers {
    gait_markerset ms;
    size_t n_markers;
    gait_trial *t;        /* one frame: the stream's labels and this frame's markers */
    gait_kin_joints *J;   /* one frame: its joints, the centres, the joints present */
    pelvis_plan plan;     /* Plug-in Gait, OpenSim */
    int idx[GAIT_JOINT_COUNT]; /* the point sets' */
    /* OpenSim: the thigh, shank and foot clusters per side (the stream's
     * marker indices) and the functional centres fitted over a calibration
     * trial: [side][0 knee, 1 ankle] */
    int cl[2][9];
    int fitted[2][2];     /* none before gait_kin_markers_calibrate */
    double r[2][2][6];
};

int gait_kin_markers_setup(gait_kin_markers **out, const char *const *label, size_t n_markers,
                           double rate_hz, const gait_kin_options *o, gait_error *err)
{
    static const char name[] = "marker stream";
    gait_kin_options def;
    if (!out || !label)
        return gait_error_set(err, GAIT_EINVAL, "%s: NULL labels or output", name);
    if (!n_markers)
        return gait_error_set(err, GAIT_EINVAL, "%s: no markers", name);
    if (!o) {
        gait_kin_options_default(&def);
        o = &def;
    }
    gait_kin_markers *k = calloc(1, sizeof *k);
    if (!k)
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    k->n_markers = n_markers;
    labels L = {0, NULL};
    int rc = gait_trial_create(&k->t, 1, n_markers, rate_hz, err);
    for (size_t i = 0; rc == GAIT_OK && i < n_markers; i++)
        rc = gait_trial_set_label(k->t, i, label[i] ? label[i] : "", err);
    if (rc == GAIT_OK) {
        gait_trial_set_name(k->t, name);
        rc = gait_kin_joints_create(&k->J, 1, rate_hz, err);
    }
    if (rc == GAIT_OK && labels_load(k->t, &L) != GAIT_OK)
        rc = gait_error_set(err, GAIT_ENOMEM, "%s: no memory for labels", name);
    if (rc == GAIT_OK) {
        k->ms = detect(&L);
        k->J->markerset = k->ms;
        switch (k->ms) {
        case GAIT_MARKERSET_PIG:
            rc = pelvis_plan_make(k->t, &L, k->ms, o, 1, &k->plan, k->J, err);
            break;
        case GAIT_MARKERSET_OPENSIM:
            /* its knee and ankle are functional centres, fitted to the
             * clusters' motion over a trial: gait_kin_markers_calibrate */
            rc = pelvis_plan_make(k->t, &L, k->ms, o, 1, &k->plan, k->J, err);
            for (int sd = 0; sd < 2; sd++)
                opensim_clusters(&L, sd, k->cl[sd]);
            break;
        case GAIT_MARKERSET_KINECT:
            point_set_ids(&L, kinect_map, k->idx, k->J);
            break;
        case GAIT_MARKERSET_WINTER:
            point_set_ids(&L, winter_map, k->idx, k->J);
            break;
        case GAIT_MARKERSET_CANONICAL: {
            const char *canon[GAIT_JOINT_COUNT];
            char buf[GAIT_JOINT_COUNT][GAIT_LABEL_MAX];
            canonical_map(buf, canon);
            point_set_ids(&L, canon, k->idx, k->J);
            break;
        }
        case GAIT_MARKERSET_UNKNOWN:
            rc = unknown_set(err, name, L.n);
            break;
        }
    }
    free(L.norm);
    if (rc != GAIT_OK) {
        gait_kin_markers_cleanup(k);
        return rc;
    }
    *out = k;
    return GAIT_OK;
}

int gait_kin_markers_calibrate(gait_kin_markers *k, const gait_trial *calib, gait_error *err)
{
    if (!k || !calib)
        return gait_error_set(err, GAIT_EINVAL, "marker stream calibration: NULL argument");
    if (k->ms != GAIT_MARKERSET_OPENSIM)
        return gait_error_set(err, GAIT_EINVAL,
                              "marker stream calibration: the %s set has no functional centres",
                              gait_markerset_name(k->ms));
    labels L = {0, NULL};
    if (labels_load(calib, &L) != GAIT_OK)
        return gait_error_set(err, GAIT_ENOMEM, "%s: no memory for labels", gait_trial_name(calib));
    /* R_A c_A + o_A = R_B c_B + o_B over the calibration trial's frames
     * (score_fit, as the batch fits a walk's own), with its own indices of
     * the stream's cluster markers */
    int fitted[2][2] = {{0, 0}, {0, 0}};
    double r[2][2][6];
    size_t nf = gait_trial_n_frames(calib);
    for (int sd = 0; sd < 2; sd++) {
        int id[9];
        opensim_clusters(&L, sd, id);
        for (int j = 0; j < 2; j++)
            fitted[sd][j] = opensim_has(id, j) && opensim_has(k->cl[sd], j) &&
                            score_fit(calib, id + 3 * j, id + 3 * j + 3, nf, r[sd][j]) == 0;
    }
    free(L.norm);
    if (!fitted[0][0] && !fitted[0][1] && !fitted[1][0] && !fitted[1][1])
        return gait_error_set(err, GAIT_ENODATA,
                              "%s: no knee or ankle centre fitted (the thigh, shank and foot "
                              "clusters complete in at least 20 frames that move the joints)",
                              gait_trial_name(calib));
    memcpy(k->fitted, fitted, sizeof fitted);
    memcpy(k->r, r, sizeof r);
    for (int sd = 0; sd < 2; sd++) {
        k->J->centres.knee[sd] = fitted[sd][0] ? GAIT_CENTRE_FUNCTIONAL : GAIT_CENTRE_MARKER;
        k->J->centres.ankle[sd] = fitted[sd][1] ? GAIT_CENTRE_FUNCTIONAL : GAIT_CENTRE_MARKER;
    }
    return GAIT_OK;
}

int gait_kin_markers_solve(gait_kin_markers *k, const double *xyz, double time_s,
                           gait_kin_frame *out)
{
    if (!k || !xyz || !out)
        return GAIT_EINVAL;
    if (k->ms == GAIT_MARKERSET_OPENSIM &&
        !(k->fitted[0][0] || k->fitted[0][1] || k->fitted[1][0] || k->fitted[1][1]))
        return GAIT_ESTATE; /* not calibrated: a calibration fits one at least */
    memcpy(gait_trial_xyz(k->t), xyz, k->n_markers * 3 * sizeof *xyz);
    if (k->ms == GAIT_MARKERSET_PIG || k->ms == GAIT_MARKERSET_OPENSIM)
        pelvis_plan_frame(&k->plan, k->t, 0, k->J->xyz);
    else
        point_set_frame(k->idx, k->t, 0, k->J->xyz);
    for (int sd = 0; k->ms == GAIT_MARKERSET_OPENSIM && sd < 2; sd++)
        for (int j = 0; j < 2; j++)
            if (k->fitted[sd][j])
                score_point(k->t, k->cl[sd] + 3 * j, k->cl[sd] + 3 * j + 3, k->r[sd][j], 0,
                            k->J->xyz + (size_t)opensim_joint(j, sd) * 3);
    k->J->start_time_s = time_s;
    gait_kin_joints_frame(k->J, 0, out);
    return GAIT_OK;
}

gait_markerset gait_kin_markers_set(const gait_kin_markers *k)
{
    return k ? k->ms : GAIT_MARKERSET_UNKNOWN;
}

unsigned gait_kin_markers_present(const gait_kin_markers *k)
{
    unsigned m = 0;
    for (int j = 0; k && j < KIN_J; j++)
        if (k->J->present[j])
            m |= 1u << j;
    return m;
}

const gait_kin_centres *gait_kin_markers_centres(const gait_kin_markers *k)
{
    return k ? &k->J->centres : NULL;
}

size_t gait_kin_markers_count(const gait_kin_markers *k)
{
    return k ? k->n_markers : 0;
}

void gait_kin_markers_cleanup(gait_kin_markers *k)
{
    if (!k)
        return;
    gait_trial_free(k->t);
    gait_kin_joints_free(k->J);
    free(k);
}
