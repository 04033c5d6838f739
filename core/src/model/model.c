/* Planar body model: validation, tree layout, queries and kinematics.
 * Conventions and symbols: gait/model.h; layout: model/model_int.h. */
/* sincos (glibc): one call per angle instead of two */
#define _GNU_SOURCE
#include "model/model_int.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "base/la.h"

static const char *const seg_names[GM_NS] = {
    "trunk", "thigh1", "thigh2", "shank1", "shank2", "foot1", "foot2", "toe1", "toe2"};
static const char *const joint_names[GAIT_MODEL_MAX_JOINT] = {
    "hip1", "hip2", "knee1", "knee2", "ankle1", "ankle2", "mtp1", "mtp2"};
static const char *const point_names[GAIT_PT_SEG_COM0] = {
    "hip", "trunk_top", "knee1", "knee2", "ankle1", "ankle2", "heel1", "heel2",
    "mtp1", "mtp2", "toe1", "toe2", "contact", "com"};

const char *gait_segment_name(int seg)
{
    return (seg >= 0 && seg < GM_NS) ? seg_names[seg] : "?";
}

const char *gait_joint_name(int joint)
{
    return (joint >= 0 && joint < GAIT_MODEL_MAX_JOINT) ? joint_names[joint] : "?";
}

const char *gait_model_point_name(int point)
{
    static const char *const com_names[GM_NS] = {
        "com_trunk", "com_thigh1", "com_thigh2", "com_shank1", "com_shank2",
        "com_foot1", "com_foot2", "com_toe1", "com_toe2"};
    if (point >= 0 && point < GAIT_PT_SEG_COM0)
        return point_names[point];
    if (point >= GAIT_PT_SEG_COM0 && point < GAIT_PT_COUNT)
        return com_names[point - GAIT_PT_SEG_COM0];
    return "?";
}

int gait_segment_index(const char *name)
{
    if (name)
        for (int s = 0; s < GM_NS; s++)
            if (strcasecmp(name, seg_names[s]) == 0)
                return s;
    return GAIT_ENOTFOUND;
}

/* Reference direction of each segment's local first axis at angle 0:
 * trunk up (+90 deg), thighs and shanks down (-90 deg), feet and toes
 * forward (0). */
double gm_zero_angle(int seg)
{
    const double half_pi = 1.57079632679489661923;
    if (seg == GAIT_SEG_TRUNK)
        return half_pi;
    if (seg <= GAIT_SEG_SHANK2)
        return -half_pi;
    return 0.0;
}

static void rot(double ang, const double v[2], double out[2])
{
    double c = cos(ang), s = sin(ang);
    double x = c * v[0] - s * v[1];
    double y = s * v[0] + c * v[1];
    out[0] = x;
    out[1] = y;
}

/* Anatomical proximal neighbour: thighs -> trunk, shank -> thigh, foot ->
 * shank, toes -> foot (same side). */
static int anat_parent_of(int s)
{
    if (s == GAIT_SEG_TRUNK)
        return -1;
    if (s <= GAIT_SEG_THIGH2)
        return GAIT_SEG_TRUNK;
    return s - 2;
}

/* Local point (in the anatomical parent's frame) of the joint that joins
 * segment c to its anatomical parent: the hip is the trunk's origin, the
 * knee and ankle the distal ends of thigh and shank, the MTP the distal end
 * of the foot's sole. */
static void joint_in_parent(const gait_model_spec *sp, int c, double out[2])
{
    int p = anat_parent_of(c);
    if (p <= GAIT_SEG_TRUNK) { /* the hip (the trunk has no parent: unused) */
        out[0] = 0.0;
        out[1] = 0.0;
    } else if (p == GAIT_SEG_FOOT1 || p == GAIT_SEG_FOOT2) {
        out[0] = sp->seg[p].heel[0] + sp->seg[p].length;
        out[1] = sp->seg[p].heel[1];
    } else {
        out[0] = sp->seg[p].length;
        out[1] = 0.0;
    }
}

static int finite2(const double v[2])
{
    return isfinite(v[0]) && isfinite(v[1]);
}

static int validate(const gait_model_spec *sp, gait_error *err)
{
    if (sp->variant != GAIT_MODEL_5LINK && sp->variant != GAIT_MODEL_7LINK &&
        sp->variant != GAIT_MODEL_9LINK)
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_create: unknown variant %d (expected 5, 7 or 9 links)",
                              (int)sp->variant);
    if (sp->contact != GAIT_CONTACT_PINNED && sp->contact != GAIT_CONTACT_FLOATING)
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_create: unknown contact configuration %d",
                              (int)sp->contact);
    if (!isfinite(sp->gravity) || sp->gravity < 0.0)
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_create: gravity %g must be finite and >= 0",
                              sp->gravity);
    if (sp->contact == GAIT_CONTACT_PINNED) {
        if (!finite2(sp->ground))
            return gait_error_set(err, GAIT_ENONFINITE,
                                  "gait_model_create: ground point is not finite");
        if (sp->variant != GAIT_MODEL_5LINK &&
            (!isfinite(sp->contact_fraction) || sp->contact_fraction < 0.0 ||
             sp->contact_fraction > 1.0))
            return gait_error_set(err, GAIT_EINVAL,
                                  "gait_model_create: contact_fraction %g outside [0, 1]",
                                  sp->contact_fraction);
    }
    int n = (int)sp->variant;
    for (int s = 0; s < n; s++) {
        const gait_segment_params *g = &sp->seg[s];
        if (!isfinite(g->mass) || !(g->mass > 0.0))
            return gait_error_set(err, GAIT_EINVAL,
                                  "gait_model_create: segment %d (%s): mass %g must be > 0",
                                  s, seg_names[s], g->mass);
        if (!isfinite(g->length) || !(g->length > 0.0))
            return gait_error_set(err, GAIT_EINVAL,
                                  "gait_model_create: segment %d (%s): length %g must be > 0",
                                  s, seg_names[s], g->length);
        if (!isfinite(g->inertia) || g->inertia < 0.0)
            return gait_error_set(err, GAIT_EINVAL,
                                  "gait_model_create: segment %d (%s): inertia %g must be >= 0",
                                  s, seg_names[s], g->inertia);
        if (!finite2(g->com))
            return gait_error_set(err, GAIT_ENONFINITE,
                                  "gait_model_create: segment %d (%s): COM is not finite",
                                  s, seg_names[s]);
        if ((s == GAIT_SEG_FOOT1 || s == GAIT_SEG_FOOT2) && !finite2(g->heel))
            return gait_error_set(err, GAIT_ENONFINITE,
                                  "gait_model_create: segment %d (%s): heel is not finite",
                                  s, seg_names[s]);
    }
    return GAIT_OK;
}

/* Zero-pose vector of local point v of segment s. */
static void zp(int s, const double v[2], double out[2])
{
    rot(gm_zero_angle(s), v, out);
}

static void build_tree(gait_model *m)
{
    const gait_model_spec *sp = &m->spec;
    int n = m->nseg;
    double attach[GM_NS][2]; /* zero-pose, on the tree parent */
    memset(attach, 0, sizeof attach);
    for (int s = 0; s < n; s++)
        m->anat_parent[s] = anat_parent_of(s);

    int k = 0;
    if (m->floating) {
        /* Root: the trunk at the hip; every edge anatomical. */
        m->root = GAIT_SEG_TRUNK;
        m->parent[GAIT_SEG_TRUNK] = -1;
        m->reversed[GAIT_SEG_TRUNK] = 0;
        m->entry[GAIT_SEG_TRUNK][0] = m->entry[GAIT_SEG_TRUNK][1] = 0.0;
        m->order[k++] = GAIT_SEG_TRUNK;
        for (int s = 1; s < n; s++) {
            m->parent[s] = m->anat_parent[s];
            m->reversed[s] = 0;
            m->order[k++] = s; /* anatomical parents have lower indices */
        }
    } else {
        /* Root: the stance segment hinged at the contact point, then up the
         * stance leg (reversed edges) to the trunk, then down leg 2. */
        int stance[4];
        int ns = 0;
        if (n >= 7)
            stance[ns++] = GAIT_SEG_FOOT1;
        stance[ns++] = GAIT_SEG_SHANK1;
        stance[ns++] = GAIT_SEG_THIGH1;
        stance[ns++] = GAIT_SEG_TRUNK;
        m->root = stance[0];
        m->parent[m->root] = -1;
        m->reversed[m->root] = 0;
        for (int i = 0; i < ns; i++) {
            m->order[k++] = stance[i];
            if (i > 0) {
                m->parent[stance[i]] = stance[i - 1];
                m->reversed[stance[i]] = 1;
            }
        }
        if (n == 9) { /* stance toes hang from the stance foot */
            m->parent[GAIT_SEG_TOE1] = GAIT_SEG_FOOT1;
            m->reversed[GAIT_SEG_TOE1] = 0;
            m->order[k++] = GAIT_SEG_TOE1;
        }
        int swing[4] = {GAIT_SEG_THIGH2, GAIT_SEG_SHANK2, GAIT_SEG_FOOT2, GAIT_SEG_TOE2};
        int nsw = n == 5 ? 2 : (n == 7 ? 3 : 4);
        for (int i = 0; i < nsw; i++) {
            int s = swing[i];
            m->parent[s] = m->anat_parent[s];
            m->reversed[s] = 0;
            m->order[k++] = s;
        }
        /* Root entry: the contact point. */
        double v[2];
        if (n == 5) {
            v[0] = sp->seg[GAIT_SEG_SHANK1].length; /* stance ankle */
            v[1] = 0.0;
        } else {
            const gait_segment_params *f = &sp->seg[GAIT_SEG_FOOT1];
            v[0] = f->heel[0] + sp->contact_fraction * f->length;
            v[1] = f->heel[1];
        }
        zp(m->root, v, m->entry[m->root]);
    }

    /* Entries and attachment points of the non-root segments. */
    for (int i = 1; i < n; i++) {
        int s = m->order[i], p = m->parent[s];
        double jp[2], z0[2] = {0.0, 0.0};
        if (!m->reversed[s]) {
            /* Joint = origin of s, and the joint point on p. */
            joint_in_parent(sp, s, jp);
            zp(s, z0, m->entry[s]);
            zp(p, jp, attach[s]);
            m->joint_of[s] = s - 1;
        } else {
            /* p is the anatomical child of s: joint = origin of p. */
            joint_in_parent(sp, p, jp);
            zp(s, jp, m->entry[s]);
            zp(p, z0, attach[s]);
            m->joint_of[s] = p - 1;
        }
    }
    m->joint_of[m->root] = -1;

    /* Ancestors and levers. */
    memset(m->anc, 0, sizeof m->anc);
    memset(m->a, 0, sizeof m->a);
    for (int s = 0; s < n; s++) {
        double loc[2];
        loc[0] = sp->seg[s].com[0];
        loc[1] = sp->seg[s].com[1];
        zp(s, loc, m->com0[s]);
        m->a[s][s][0] = m->com0[s][0] - m->entry[s][0];
        m->a[s][s][1] = m->com0[s][1] - m->entry[s][1];
        m->anc[s][s] = 1;
        int child = s;
        for (int p = m->parent[s]; p >= 0; child = p, p = m->parent[p]) {
            m->anc[s][p] = 1;
            m->a[s][p][0] = attach[child][0] - m->entry[p][0];
            m->a[s][p][1] = attach[child][1] - m->entry[p][1];
        }
    }

    /* Mass-matrix constants: B_ij = P_ij cos(th_j - th_i) - X_ij sin(th_j - th_i). */
    m->total_mass = 0.0;
    for (int s = 0; s < n; s++) {
        m->mass[s] = sp->seg[s].mass;
        m->inertia[s] = sp->seg[s].inertia;
        m->total_mass += m->mass[s];
    }
    for (int i = 0; i < n; i++) {
        m->Am[i][0] = m->Am[i][1] = 0.0;
        for (int j = 0; j < n; j++) {
            double P = 0.0, X = 0.0;
            for (int s = 0; s < n; s++) {
                if (!m->anc[s][i] || !m->anc[s][j])
                    continue;
                const double *ai = m->a[s][i], *aj = m->a[s][j];
                P += m->mass[s] * (ai[0] * aj[0] + ai[1] * aj[1]);
                X += m->mass[s] * (ai[0] * aj[1] - ai[1] * aj[0]);
            }
            m->P[i][j] = P + (i == j ? m->inertia[i] : 0.0);
            m->X[i][j] = (i == j) ? 0.0 : X;
        }
        for (int s = 0; s < n; s++) {
            if (!m->anc[s][i])
                continue;
            m->Am[i][0] += m->mass[s] * m->a[s][i][0];
            m->Am[i][1] += m->mass[s] * m->a[s][i][1];
        }
    }

    /* Input map Q = C u: joint j acts +1 on its distal segment j + 1, -1 on
     * the anatomical parent; the ground torque +1 on the root segment. */
    memset(m->C, 0, sizeof m->C);
    for (int j = 0; j < m->nj; j++) {
        int c = j + 1;
        m->C[c][j] = 1.0;
        m->C[m->anat_parent[c]][j] = -1.0;
    }
    if (m->has_p2)
        m->C[m->root][m->nu - 1] = 1.0;

    /* Named points. */
    for (int p = 0; p < GAIT_PT_SEG_COM0; p++)
        m->pt_seg[p] = -1;
    double v[2];
#define SETPT(pt, seg, x, y)          \
    do {                              \
        v[0] = (x);                   \
        v[1] = (y);                   \
        m->pt_seg[pt] = (seg);        \
        zp((seg), v, m->pt0[pt]);     \
    } while (0)
    SETPT(GAIT_PT_HIP, GAIT_SEG_TRUNK, 0.0, 0.0);
    SETPT(GAIT_PT_TRUNK_TOP, GAIT_SEG_TRUNK, sp->seg[0].length, 0.0);
    for (int side = 0; side < 2; side++) {
        int sh = GAIT_SEG_SHANK1 + side;
        SETPT(GAIT_PT_KNEE1 + side, sh, 0.0, 0.0);
        SETPT(GAIT_PT_ANKLE1 + side, sh, sp->seg[sh].length, 0.0);
        if (n >= 7) {
            int f = GAIT_SEG_FOOT1 + side;
            const gait_segment_params *fp = &sp->seg[f];
            SETPT(GAIT_PT_HEEL1 + side, f, fp->heel[0], fp->heel[1]);
            if (n == 7) {
                SETPT(GAIT_PT_TOE1 + side, f, fp->heel[0] + fp->length, fp->heel[1]);
            } else {
                int t = GAIT_SEG_TOE1 + side;
                SETPT(GAIT_PT_MTP1 + side, f, fp->heel[0] + fp->length, fp->heel[1]);
                SETPT(GAIT_PT_TOE1 + side, t, sp->seg[t].length, 0.0);
            }
        }
    }
#undef SETPT
    if (!m->floating) {
        m->pt_seg[GAIT_PT_CONTACT] = m->root;
        m->pt0[GAIT_PT_CONTACT][0] = m->entry[m->root][0];
        m->pt0[GAIT_PT_CONTACT][1] = m->entry[m->root][1];
    }
}

int gait_model_create(const gait_model_spec *spec, gait_model **out, gait_error *err)
{
    if (!spec || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_create: NULL argument");
    int rc = validate(spec, err);
    if (rc)
        return rc;
    gait_model *m = calloc(1, sizeof *m);
    if (!m)
        return gait_error_set(err, GAIT_ENOMEM, "gait_model_create: out of memory");
    m->spec = *spec;
    /* Unused segments are cleared so that a spec read back is tidy. */
    for (int s = (int)spec->variant; s < GM_NS; s++)
        memset(&m->spec.seg[s], 0, sizeof m->spec.seg[s]);
    m->nseg = (int)spec->variant;
    m->floating = spec->contact == GAIT_CONTACT_FLOATING;
    m->nq = m->nseg + (m->floating ? 2 : 0);
    m->nj = m->nseg - 1;
    m->has_p2 = !m->floating && spec->contact_torque_input != 0;
    m->spec.contact_torque_input = m->has_p2;
    m->nu = m->nj + m->has_p2;
    build_tree(m);

    /* B must be positive definite (e.g. a massless-looking segment with its
     * COM on its joint and no inertia is not). B(0) is enough: B(z) is PD
     * for every z when it is at one (kinetic energy of independent links). */
    gait_model_data *d = NULL;
    rc = gait_model_data_create(m, &d, err);
    if (rc) {
        free(m);
        return rc;
    }
    double z[GM_NQ] = {0};
    (void)gait_model_mass_matrix(m, d, z, d->L, NULL);
    int ch = gait_la_chol((size_t)m->nq, d->L);
    gait_model_data_free(d);
    if (ch != 0) {
        free(m);
        return gait_error_set(err, GAIT_ESINGULAR,
                              "gait_model_create: mass matrix not positive definite "
                              "(check inertias and COM positions)");
    }
    *out = m;
    return GAIT_OK;
}

void gait_model_free(gait_model *m)
{
    free(m);
}

int gait_model_data_create(const gait_model *m, gait_model_data **out, gait_error *err)
{
    if (!m || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_data_create: NULL argument");
    gait_model_data *d = calloc(1, sizeof *d);
    if (!d)
        return gait_error_set(err, GAIT_ENOMEM, "gait_model_data_create: out of memory");
    d->m = m;
    *out = d;
    return GAIT_OK;
}

void gait_model_data_free(gait_model_data *d)
{
    free(d);
}

size_t gait_model_nseg(const gait_model *m) { return m ? (size_t)m->nseg : 0; }
size_t gait_model_nq(const gait_model *m) { return m ? (size_t)m->nq : 0; }
size_t gait_model_njoint(const gait_model *m) { return m ? (size_t)m->nj : 0; }
size_t gait_model_nu(const gait_model *m) { return m ? (size_t)m->nu : 0; }
gait_model_variant gait_model_get_variant(const gait_model *m)
{
    return m ? m->spec.variant : (gait_model_variant)0;
}
gait_model_contact gait_model_get_contact(const gait_model *m)
{
    return m ? m->spec.contact : GAIT_CONTACT_PINNED;
}
const gait_model_spec *gait_model_get_spec(const gait_model *m) { return m ? &m->spec : NULL; }
double gait_model_total_mass(const gait_model *m) { return m ? m->total_mass : 0.0; }

void gait_model_input_map(const gait_model *m, double *C)
{
    for (int i = 0; i < m->nq; i++)
        for (int j = 0; j < m->nu; j++)
            C[i * m->nu + j] = m->C[i][j];
}

static const char *coord_name(const gait_model *m, int i)
{
    if (i < m->nseg)
        return seg_names[i];
    return i == m->nseg ? "root x" : "root y";
}

int gm_check_state(const gait_model *m, const double *z, const double *zd, const char *fn,
                   gait_error *err)
{
    if (!z)
        return gait_error_set(err, GAIT_EINVAL, "%s: NULL state", fn);
    for (int i = 0; i < m->nq; i++)
        if (!isfinite(z[i]))
            return gait_error_set(err, GAIT_ENONFINITE, "%s: z[%d] (%s) is not finite", fn, i,
                                  coord_name(m, i));
    if (zd)
        for (int i = 0; i < m->nq; i++)
            if (!isfinite(zd[i]))
                return gait_error_set(err, GAIT_ENONFINITE,
                                      "%s: velocity z'[%d] (%s) is not finite", fn, i,
                                      coord_name(m, i));
    return GAIT_OK;
}

int gm_check_forces(const gait_model *m, const gait_model_force *f, size_t nf, const char *fn,
                    gait_error *err)
{
    if (nf == 0)
        return GAIT_OK;
    if (!f)
        return gait_error_set(err, GAIT_EINVAL, "%s: NULL forces with nf = %zu", fn, nf);
    if (nf > GAIT_MODEL_MAX_FORCES)
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu external forces (at most %d)", fn, nf,
                              GAIT_MODEL_MAX_FORCES);
    for (size_t i = 0; i < nf; i++) {
        if (f[i].segment < 0 || f[i].segment >= m->nseg)
            return gait_error_set(err, GAIT_EINVAL,
                                  "%s: force %zu: segment %d not in the %d-link model", fn, i,
                                  f[i].segment, m->nseg);
        if (!finite2(f[i].point) || !finite2(f[i].force) || !isfinite(f[i].moment))
            return gait_error_set(err, GAIT_ENONFINITE,
                                  "%s: force %zu on %s: not finite", fn, i,
                                  seg_names[f[i].segment]);
    }
    return GAIT_OK;
}

/* E_root = r0 (ground point or hip position); E_s = E_p + R(th_p) lev. */
/* sin x and cos x together. x = q pi/2 + r, |r| <= pi/4: q rounded by the
 * 1.5 2^52 trick, r by Cody-Waite with pi/2 in three parts of 33 bits (the
 * products q P1, q P2 exact for |q| < 2^20), then fdlibm's __kernel_sin and
 * __kernel_cos on r (errors below 1 ulp; cos as w + ((1 - w) - z/2 + z r)
 * with w = 1 - z/2, which keeps the rounding of 1 - z/2) and the quadrant
 * q mod 4. About a quarter of glibc's sincos instructions and no call; for
 * |x| >= 1e5 (no body angle) glibc's. Hand-written hot kernel: 7 of them
 * per forward-dynamics call, 4 calls per RK4 step of the simulator. */
void gm_sincos(double x, double *sn, double *cs)
{
    if (!(fabs(x) < 1e5)) {
#ifdef __GLIBC__
        sincos(x, sn, cs);
#else
        *sn = sin(x);
        *cs = cos(x);
#endif
        return;
    }
    static const double two_pi = 6.36619772367581382433e-01; /* 2 / pi */
    static const double p1 = 1.57079632673412561417e+00;     /* first 33 bits of pi/2 */
    static const double p2 = 6.07710050630396597660e-11;     /* next 33 bits */
    static const double p3 = 2.02226624879595063154e-21;     /* pi/2 - p1 - p2 */
    static const double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                        S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                        S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
    static const double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                        C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                        C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
    volatile double shift = 0x1.8p52; /* volatile: the rounding must not be folded away */
    double q = (x * two_pi + shift) - shift;
    double r = ((x - q * p1) - q * p2) - q * p3;
    double z = r * r, w = z * z;
    /* sin r = r + r^3 (S1 + z R_s),  cos r = 1 - z/2 + z^2 R_c */
    double rs = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    double s = r + z * r * (S1 + z * rs);
    double rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    double hz = 0.5 * z, one_hz = 1.0 - hz;
    double c = one_hz + (((1.0 - one_hz) - hz) + z * rc);
    switch ((int)(long long)q & 3) {
    case 0: *sn = s; *cs = c; break;
    case 1: *sn = c; *cs = -s; break;
    case 2: *sn = -s; *cs = -c; break;
    default: *sn = -c; *cs = s; break;
    }
}

void gm_trig(const gait_model *m, gait_model_data *d, const double *z)
{
    for (int s = 0; s < m->nseg; s++)
        gm_sincos(z[s], &d->s[s], &d->c[s]);
}

void gm_prepare(const gait_model *m, gait_model_data *d, const double *z)
{
    int n = m->nseg;
    gm_trig(m, d, z);
    int r = m->root;
    if (m->floating) {
        d->E[r][0] = z[n];
        d->E[r][1] = z[n + 1];
    } else {
        d->E[r][0] = m->spec.ground[0];
        d->E[r][1] = m->spec.ground[1];
    }
    for (int i = 1; i < n; i++) {
        int s = m->order[i], p = m->parent[s];
        /* a[s][p] is the lever of p towards s's entry (COM-independent). */
        const double *l = m->a[s][p];
        d->E[s][0] = d->E[p][0] + d->c[p] * l[0] - d->s[p] * l[1];
        d->E[s][1] = d->E[p][1] + d->s[p] * l[0] + d->c[p] * l[1];
    }
}

void gm_world_point(const gait_model *m, const gait_model_data *d, int s, const double v[2],
                    double out[2])
{
    double x = v[0] - m->entry[s][0], y = v[1] - m->entry[s][1];
    out[0] = d->E[s][0] + d->c[s] * x - d->s[s] * y;
    out[1] = d->E[s][1] + d->s[s] * x + d->c[s] * y;
}

int gait_model_points(const gait_model *m, gait_model_data *d, const double *z,
                      double pts[][2], gait_error *err)
{
    if (!m || !d || !pts)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_points: NULL argument");
    int rc = gm_check_state(m, z, NULL, "gait_model_points", err);
    if (rc)
        return rc;
    gm_prepare(m, d, z);
    for (int p = 0; p < GAIT_PT_SEG_COM0; p++) {
        if (m->pt_seg[p] < 0) {
            pts[p][0] = pts[p][1] = NAN;
            continue;
        }
        gm_world_point(m, d, m->pt_seg[p], m->pt0[p], pts[p]);
    }
    double cx = 0.0, cy = 0.0;
    for (int s = 0; s < GM_NS; s++) {
        double *o = pts[GAIT_PT_SEG_COM0 + s];
        if (s >= m->nseg) {
            o[0] = o[1] = NAN;
            continue;
        }
        gm_world_point(m, d, s, m->com0[s], o);
        cx += m->mass[s] * o[0];
        cy += m->mass[s] * o[1];
    }
    pts[GAIT_PT_COM][0] = cx / m->total_mass;
    pts[GAIT_PT_COM][1] = cy / m->total_mass;
    return GAIT_OK;
}

int gait_model_segment_point(const gait_model *m, gait_model_data *d, const double *z,
                             int seg, const double local[2], double out[2], gait_error *err)
{
    if (!m || !d || !local || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_segment_point: NULL argument");
    if (seg < 0 || seg >= m->nseg)
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_segment_point: segment %d not in the %d-link model",
                              seg, m->nseg);
    int rc = gm_check_state(m, z, NULL, "gait_model_segment_point", err);
    if (rc)
        return rc;
    if (!finite2(local))
        return gait_error_set(err, GAIT_ENONFINITE,
                              "gait_model_segment_point: local point on %s not finite",
                              seg_names[seg]);
    gm_prepare(m, d, z);
    double v[2];
    zp(seg, local, v);
    gm_world_point(m, d, seg, v, out);
    return GAIT_OK;
}

/* Column k of the Jacobian of a material point p of segment s, for k an
 * ancestor-or-self of s: d p / d th_k = S v_k with v_k the world vector from
 * E_k to the next entry on the path (to p itself for k = s) and S the +90
 * degree rotation; root columns are the identity. */
int gait_model_point_jacobian(const gait_model *m, gait_model_data *d, const double *z,
                              int seg, const double p[2], double *J, gait_error *err)
{
    if (!m || !d || !p || !J)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_point_jacobian: NULL argument");
    if (seg < 0 || seg >= m->nseg)
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_point_jacobian: segment %d not in the %d-link model",
                              seg, m->nseg);
    int rc = gm_check_state(m, z, NULL, "gait_model_point_jacobian", err);
    if (rc)
        return rc;
    if (!finite2(p))
        return gait_error_set(err, GAIT_ENONFINITE,
                              "gait_model_point_jacobian: point on %s not finite",
                              seg_names[seg]);
    gm_prepare(m, d, z);
    int nq = m->nq;
    for (int i = 0; i < 2 * nq; i++)
        J[i] = 0.0;
    double nx = p[0], ny = p[1];
    for (int k = seg; k >= 0; k = m->parent[k]) {
        double vx = nx - d->E[k][0], vy = ny - d->E[k][1];
        J[k] = -vy;
        J[nq + k] = vx;
        nx = d->E[k][0];
        ny = d->E[k][1];
    }
    if (m->floating) {
        J[m->nseg] = 1.0;
        J[nq + m->nseg + 1] = 1.0;
    }
    return GAIT_OK;
}

/* p'' = a_root + sum_k (S v_k th_k'' - v_k th_k'^2) over the ancestors k of
 * seg (v_k as in the Jacobian): the rigid-body acceleration of each lever. */
int gait_model_point_acc(const gait_model *m, gait_model_data *d, const double *z,
                         const double *zd, const double *zdd, int seg, const double p[2],
                         double acc[2], gait_error *err)
{
    if (!m || !d || !p || !acc || !zd)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_point_acc: NULL argument");
    if (seg < 0 || seg >= m->nseg)
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_point_acc: segment %d not in the %d-link model", seg,
                              m->nseg);
    int rc = gm_check_state(m, z, zd, "gait_model_point_acc", err);
    if (rc)
        return rc;
    if (zdd)
        for (int i = 0; i < m->nq; i++)
            if (!isfinite(zdd[i]))
                return gait_error_set(err, GAIT_ENONFINITE,
                                      "gait_model_point_acc: acceleration z''[%d] (%s) is not finite",
                                      i, coord_name(m, i));
    if (!finite2(p))
        return gait_error_set(err, GAIT_ENONFINITE, "gait_model_point_acc: point on %s not finite",
                              seg_names[seg]);
    gm_prepare(m, d, z);
    double ax = 0.0, ay = 0.0;
    if (m->floating && zdd) {
        ax = zdd[m->nseg];
        ay = zdd[m->nseg + 1];
    }
    double nx = p[0], ny = p[1];
    for (int k = seg; k >= 0; k = m->parent[k]) {
        double vx = nx - d->E[k][0], vy = ny - d->E[k][1];
        double w2 = zd[k] * zd[k], al = zdd ? zdd[k] : 0.0;
        ax += -vy * al - vx * w2;
        ay += vx * al - vy * w2;
        nx = d->E[k][0];
        ny = d->E[k][1];
    }
    acc[0] = ax;
    acc[1] = ay;
    return GAIT_OK;
}

int gait_model_com(const gait_model *m, gait_model_data *d, const double *z,
                   const double *zd, double pos[2], double vel[2], gait_error *err)
{
    if (!m || !d || !pos)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_com: NULL argument");
    int rc = gm_check_state(m, z, vel ? zd : NULL, "gait_model_com", err);
    if (rc)
        return rc;
    if (vel && !zd)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_com: velocity wanted, zd NULL");
    gm_prepare(m, d, z);
    int n = m->nseg;
    /* M r_com = M r0 + sum_i R(th_i) A_i; M v_com = M r0' + sum_i R(th_i) S A_i th_i'. */
    double px = m->total_mass * d->E[m->root][0], py = m->total_mass * d->E[m->root][1];
    double vx = 0.0, vy = 0.0;
    if (m->floating && vel) {
        vx = m->total_mass * zd[n];
        vy = m->total_mass * zd[n + 1];
    }
    for (int i = 0; i < n; i++) {
        double ax = m->Am[i][0], ay = m->Am[i][1];
        double wx = d->c[i] * ax - d->s[i] * ay, wy = d->s[i] * ax + d->c[i] * ay;
        px += wx;
        py += wy;
        if (vel) {
            vx += -wy * zd[i];
            vy += wx * zd[i];
        }
    }
    pos[0] = px / m->total_mass;
    pos[1] = py / m->total_mass;
    if (vel) {
        vel[0] = vx / m->total_mass;
        vel[1] = vy / m->total_mass;
    }
    return GAIT_OK;
}
