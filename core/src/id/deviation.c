/* Sagittal deviation scores (gait/deviation.h). */
#include "gait/deviation.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "gait/cvstats.h"
#include "idutil.h"

#define MAX_FEATURES 64
#define PER_STRIDE ((size_t)GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS)

struct gait_devmodel {
    unsigned joints;
    gait_normative ref;
    int band_only;                       /* built from a table: band z, no GDI */
    double gps_mean[GAIT_DEV_N_JOINTS];  /* GPS_j of the normative strides */
    double gps_sd[GAIT_DEV_N_JOINTS];
    size_t nf, dimv;                     /* features; gait-vector length */
    double *feat;                        /* nf x dimv, orthonormal rows */
    double lnd_mean, lnd_sd;             /* ln distance of the normative strides */
    int residual, whiten;
    double ev[MAX_FEATURES];  /* feature variances */
    double res_mean;          /* mean residual energy of the normative strides */
};

void gait_devmodel_config_default(gait_devmodel_config *cfg)
{
    if (!cfg)
        return;
    cfg->joints = (1u << GAIT_DEV_HIP) | (1u << GAIT_DEV_KNEE) | (1u << GAIT_DEV_ANKLE);
    cfg->n_features = 15;
    cfg->retain = 0.98;
    cfg->residual = 1;
    cfg->whiten = 0;
}

void gait_devmodel_free(gait_devmodel *m)
{
    if (!m)
        return;
    free(m->feat);
    free(m);
}

const gait_normative *gait_devmodel_normative(const gait_devmodel *m) { return m ? &m->ref : NULL; }
unsigned gait_devmodel_joints(const gait_devmodel *m) { return m ? m->joints : 0; }
size_t gait_devmodel_n_features(const gait_devmodel *m) { return m ? m->nf : 0; }

/* GPS_j = sqrt( (1/T) sum_t (x_t - mean_t)^2 ) over the finite samples. */
static double joint_gps(const double *x, const double *mean, size_t *n_nan)
{
    double s = 0.0;
    size_t c = 0;
    for (size_t t = 0; t < GAIT_DEV_POINTS; t++) {
        if (!isfinite(x[t])) {
            (*n_nan)++;
            continue;
        }
        double d = x[t] - mean[t];
        s += d * d;
        c++;
    }
    return c ? sqrt(s / (double)c) : NAN;
}

/* Band z of a table model: sqrt( (1/T) sum_t ((x_t - mean_t) / sd_t)^2 ). */
static double joint_band_z(const double *x, const double *mean, const double *sd)
{
    double s = 0.0;
    size_t c = 0;
    for (size_t t = 0; t < GAIT_DEV_POINTS; t++) {
        if (!isfinite(x[t]) || !(sd[t] > 1e-6))
            continue;
        double d = (x[t] - mean[t]) / sd[t];
        s += d * d;
        c++;
    }
    return c ? sqrt(s / (double)c) : NAN;
}

/* The gait vector of a stride: selected joints concatenated, NaN samples
 * imputed by the normative mean (so that they add no distance). */
static size_t gait_vector(const gait_devmodel *m, const double *curves, double *v, size_t *n_nan)
{
    size_t k = 0;
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        if (!(m->joints & (1u << j)))
            continue;
        for (size_t t = 0; t < GAIT_DEV_POINTS; t++) {
            double x = curves[(size_t)j * GAIT_DEV_POINTS + t];
            if (!isfinite(x)) {
                x = m->ref.mean[j][t];
                if (n_nan)
                    (*n_nan)++;
            }
            v[k++] = x - m->ref.mean[j][t];
        }
    }
    return k;
}

static double feature_distance(const gait_devmodel *m, const double *v)
{
    /* d = | F (v - mean) |, F the orthonormal features; with the residual,
     * d^2 = |F (v - mean)|^2 + |(I - F^T F)(v - mean)|^2 = |v - mean|^2 */
    if (m->whiten) {
        /* d^2 = sum_k c_k^2 / lambda_k + |r|^2 / mean |r_N|^2 */
        double s = 0.0, tot = 0.0;
        for (size_t i = 0; i < m->dimv; i++)
            tot += v[i] * v[i];
        double proj = 0.0;
        for (size_t f = 0; f < m->nf; f++) {
            double c = 0.0;
            for (size_t i = 0; i < m->dimv; i++)
                c += m->feat[f * m->dimv + i] * v[i];
            s += c * c / m->ev[f];
            proj += c * c;
        }
        if (m->residual && m->res_mean > 0.0)
            s += fmax(tot - proj, 0.0) / m->res_mean;
        return sqrt(s);
    }
    if (m->residual) {
        double s = 0.0;
        for (size_t i = 0; i < m->dimv; i++)
            s += v[i] * v[i];
        return sqrt(s);
    }
    double s = 0.0;
    for (size_t f = 0; f < m->nf; f++) {
        double c = 0.0;
        for (size_t i = 0; i < m->dimv; i++)
            c += m->feat[f * m->dimv + i] * v[i];
        s += c * c;
    }
    return sqrt(s);
}

static int stride_usable(unsigned joints, const double *c)
{
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        if (!(joints & (1u << j)))
            continue;
        size_t fin = 0;
        for (size_t t = 0; t < GAIT_DEV_POINTS; t++)
            fin += isfinite(c[(size_t)j * GAIT_DEV_POINTS + t]) ? 1u : 0u;
        if (fin * 10 < GAIT_DEV_POINTS * 9) /* at least 90 % of the cycle */
            return 0;
    }
    return 1;
}

int gait_devmodel_train(const gait_devmodel_config *cfg_in, const double *curves, size_t n,
                        gait_devmodel **out, gait_error *err)
{
    if (!curves || !out)
        return gait_error_set(err, GAIT_EINVAL, "deviation model: NULL argument");
    gait_devmodel_config cfg;
    if (cfg_in)
        cfg = *cfg_in;
    else
        gait_devmodel_config_default(&cfg);
    cfg.joints &= (1u << GAIT_DEV_N_JOINTS) - 1u;
    if (!cfg.joints)
        return gait_error_set(err, GAIT_EINVAL, "deviation model: no joint selected");
    int rc = GAIT_OK;
    double *use = malloc((n ? n : 1) * PER_STRIDE * sizeof *use);
    gait_devmodel *m = calloc(1, sizeof *m);
    double *X = NULL, *pm = NULL, *basis = NULL, *ev = NULL;
    if (!use || !m) {
        rc = gait_error_set(err, GAIT_ENOMEM, "deviation model: out of memory");
        goto fail;
    }
    size_t nu = 0;
    for (size_t i = 0; i < n; i++)
        if (stride_usable(cfg.joints, curves + i * PER_STRIDE))
            memcpy(use + nu++ * PER_STRIDE, curves + i * PER_STRIDE, PER_STRIDE * sizeof *use);
    if (nu < 3) {
        rc = gait_error_set(err, GAIT_ENODATA, "deviation model: %zu usable normative strides of "
                            "%zu (need >= 3)", nu, n);
        goto fail;
    }
    rc = gait_normative_from_strides(use, nu, &m->ref, err);
    if (rc)
        goto fail;
    if ((m->ref.joints & cfg.joints) != cfg.joints) {
        rc = gait_error_set(err, GAIT_ENODATA, "deviation model: a selected joint is absent from "
                            "the normative strides");
        goto fail;
    }
    m->joints = cfg.joints;
    m->residual = cfg.residual;
    /* per-joint GPS distribution of the normative strides */
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        if (!(m->joints & (1u << j)))
            continue;
        double s = 0.0, s2 = 0.0;
        size_t nn = 0;
        for (size_t i = 0; i < nu; i++)
            s += joint_gps(use + i * PER_STRIDE + (size_t)j * GAIT_DEV_POINTS, m->ref.mean[j], &nn);
        double mu = s / (double)nu;
        for (size_t i = 0; i < nu; i++) {
            double g = joint_gps(use + i * PER_STRIDE + (size_t)j * GAIT_DEV_POINTS, m->ref.mean[j], &nn);
            s2 += (g - mu) * (g - mu);
        }
        m->gps_mean[j] = mu;
        m->gps_sd[j] = sqrt(s2 / (double)(nu - 1));
        if (!(m->gps_sd[j] > 1e-9))
            m->gps_sd[j] = 1e-9 + 0.1 * mu;
    }
    /* GDI features: PCA of the normative gait vectors */
    size_t nj = 0;
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        nj += (m->joints >> j) & 1u;
    m->dimv = nj * GAIT_DEV_POINTS;
    X = malloc(nu * m->dimv * sizeof *X);
    if (!X) {
        rc = gait_error_set(err, GAIT_ENOMEM, "deviation model: out of memory");
        goto fail;
    }
    for (size_t i = 0; i < nu; i++)
        gait_vector(m, use + i * PER_STRIDE, X + i * m->dimv, NULL);
    size_t kmax = cfg.n_features ? cfg.n_features : 15;
    if (kmax > MAX_FEATURES)
        kmax = MAX_FEATURES;
    if (kmax > nu - 1)
        kmax = nu - 1;
    pm = malloc(m->dimv * sizeof *pm);
    basis = malloc(kmax * m->dimv * sizeof *basis);
    ev = malloc(kmax * sizeof *ev);
    if (!pm || !basis || !ev) {
        rc = gait_error_set(err, GAIT_ENOMEM, "deviation model: out of memory");
        goto fail;
    }
    size_t k = 0;
    double retain = cfg.retain > 0.0 && cfg.retain <= 1.0 ? cfg.retain : 0.98;
    rc = gait_cv_pca(X, nu, m->dimv, kmax, retain, pm, basis, ev, &k, err);
    if (rc)
        goto fail;
    while (k > 1 && !(ev[k - 1] > 1e-12 * ev[0]))
        k--;
    m->nf = k;
    m->feat = basis;
    basis = NULL;
    for (size_t f = 0; f < k; f++)
        m->ev[f] = ev[f] > 0.0 ? ev[f] : 1e-12;
    {
        /* residual energy of the normative strides, outside the features */
        double acc = 0.0;
        for (size_t i = 0; i < nu; i++) {
            const double *x = X + i * m->dimv;
            double tot = 0.0, proj = 0.0;
            for (size_t a = 0; a < m->dimv; a++)
                tot += x[a] * x[a];
            for (size_t f = 0; f < k; f++) {
                double c = 0.0;
                for (size_t a = 0; a < m->dimv; a++)
                    c += m->feat[f * m->dimv + a] * x[a];
                proj += c * c;
            }
            acc += fmax(tot - proj, 0.0);
        }
        m->res_mean = acc / (double)nu;
    }
    m->whiten = cfg.whiten;
    /* ln d of the normative strides themselves: the GDI's reference scale */
    double s = 0.0, s2 = 0.0;
    for (size_t i = 0; i < nu; i++)
        s += log(fmax(feature_distance(m, X + i * m->dimv), 1e-12));
    m->lnd_mean = s / (double)nu;
    for (size_t i = 0; i < nu; i++) {
        double l = log(fmax(feature_distance(m, X + i * m->dimv), 1e-12)) - m->lnd_mean;
        s2 += l * l;
    }
    m->lnd_sd = sqrt(s2 / (double)(nu - 1));
    if (!(m->lnd_sd > 1e-12))
        m->lnd_sd = 1e-12;
    *out = m;
    m = NULL;
fail:
    gait_devmodel_free(m);
    free(use);
    free(X);
    free(pm);
    free(basis);
    free(ev);
    return rc;
}

int gait_devmodel_from_normative(const gait_devmodel_config *cfg_in, const gait_normative *ref,
                                 gait_devmodel **out, gait_error *err)
{
    if (!ref || !out)
        return gait_error_set(err, GAIT_EINVAL, "deviation model: NULL argument");
    gait_devmodel_config cfg;
    if (cfg_in)
        cfg = *cfg_in;
    else
        gait_devmodel_config_default(&cfg);
    unsigned j = cfg.joints & ref->joints;
    if (!j)
        return gait_error_set(err, GAIT_ENODATA, "deviation model: the reference has none of the "
                              "selected joints");
    gait_devmodel *m = calloc(1, sizeof *m);
    if (!m)
        return gait_error_set(err, GAIT_ENOMEM, "deviation model: out of memory");
    m->ref = *ref;
    m->joints = j;
    m->band_only = 1;
    *out = m;
    return GAIT_OK;
}


/* splitmix64 and Box-Muller: a fixed sequence, so that every caller (gaitd,
 * `gait report`, the tests) builds the same index from the same band. */
static uint64_t band_sm64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static double band_gauss(uint64_t *x)
{
    double u = ((double) (band_sm64(x) >> 11) + 0.5) * 0x1p-53;
    double v = ((double) (band_sm64(x) >> 11) + 0.5) * 0x1p-53;
    return sqrt(-2.0 * log(u)) * cos(2.0 * M_PI * v);
}

#define GDI_STRIDES 256
#define GDI_HARMONICS 5

/* A published band (mean, SD per point) has no strides, and the GDI needs
 * the principal components of normative strides and the spread of their
 * distances. We draw GDI_STRIDES normative strides from the band, per
 * joint independently:
 *
 *   x_i(t) = mean(t) + sd(t) g_i(t),
 *   g_i(t) = w_0 a_0 + sum_{h=1..H} w_h (a_h cos 2 pi h t + b_h sin 2 pi h t),
 *   a, b ~ N(0, 1),  w_h proportional to 1 / (1 + h),  sum_h w_h^2 = 1,
 *
 * so that g has unit variance at every t (the band's SD is reproduced
 * pointwise) and is smooth over the cycle (harmonics up to H = 5, as gait
 * curves are), then train the core's deviation model on them
 * (gait_devmodel_train). The index is on the GDI scale of that population:
 * 100 at the band's mean curves, 10 points per SD of ln d over strides
 * drawn from the band. */
int gait_devmodel_gdi_from_normative(const gait_devmodel_config *dc, const gait_normative *ref,
                                     gait_devmodel **out, gait_error *err)
{
    if (!ref || !out)
        return gait_error_set(err, GAIT_EINVAL, "GDI index: NULL argument");
    const size_t per = (size_t) GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS;
    double *cv = malloc(GDI_STRIDES * per * sizeof *cv);
    if (!cv)
        return gait_error_set(err, GAIT_ENOMEM, "GDI index: out of memory");
    double w[GDI_HARMONICS + 1], sw = 0;
    for (int h = 0; h <= GDI_HARMONICS; h++) {
        w[h] = 1.0 / (1.0 + h);
        sw += w[h] * w[h];
    }
    for (int h = 0; h <= GDI_HARMONICS; h++)
        w[h] /= sqrt(sw);
    uint64_t seed = 0x6761697464676469ULL; /* "gaitdgdi" */
    for (size_t i = 0; i < GDI_STRIDES; i++)
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
            double *x = cv + i * per + (size_t) j * GAIT_DEV_POINTS;
            double a[GDI_HARMONICS + 1], b[GDI_HARMONICS + 1];
            for (int h = 0; h <= GDI_HARMONICS; h++) {
                a[h] = band_gauss(&seed);
                b[h] = band_gauss(&seed);
            }
            for (int p = 0; p < GAIT_DEV_POINTS; p++) {
                if (!(ref->joints & (1u << j))) {
                    x[p] = NAN;
                    continue;
                }
                double t = (double) p / (GAIT_DEV_POINTS - 1), g = w[0] * a[0];
                for (int h = 1; h <= GDI_HARMONICS; h++)
                    g += w[h] * (a[h] * cos(2 * M_PI * h * t) + b[h] * sin(2 * M_PI * h * t));
                x[p] = ref->mean[j][p] + ref->sd[j][p] * g;
            }
        }
    int rc = gait_devmodel_train(dc, cv, GDI_STRIDES, out, err);
    free(cv);
    return rc;
}

int gait_dev_score_stride(const gait_devmodel *m, const double *curves, gait_dev_score *out,
                          gait_error *err)
{
    if (!m || !curves || !out)
        return gait_error_set(err, GAIT_EINVAL, "deviation score: NULL argument");
    gait_dev_score r;
    size_t n_nan = 0;
    double sq = 0.0;
    size_t nj = 0;
    r.worst_joint = -1;
    r.z_max = NAN;
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        r.gps[j] = NAN;
        r.z[j] = NAN;
        if (!(m->joints & (1u << j)))
            continue;
        const double *x = curves + (size_t)j * GAIT_DEV_POINTS;
        double g = joint_gps(x, m->ref.mean[j], &n_nan);
        if (isnan(g))
            return gait_error_set(err, GAIT_ENODATA, "deviation score: no finite %s sample",
                                  gait_dev_joint_name(j));
        r.gps[j] = g;
        r.z[j] = m->band_only ? joint_band_z(x, m->ref.mean[j], m->ref.sd[j])
                              : (g - m->gps_mean[j]) / m->gps_sd[j];
        sq += g * g;
        nj++;
        if (r.worst_joint < 0 || r.z[j] > r.z_max) {
            r.z_max = r.z[j];
            r.worst_joint = j;
        }
    }
    /* overall GPS: RMS of the joint scores */
    r.gps_overall = nj ? sqrt(sq / (double)nj) : NAN;
    r.gdi = NAN;
    r.gdi_distance = NAN;
    if (m->nf > 0) {
        double v[PER_STRIDE];
        gait_vector(m, curves, v, NULL);
        double d = feature_distance(m, v);
        r.gdi_distance = d;
        /* GDI = 100 - 10 (ln d - mean ln d_N) / sd ln d_N */
        r.gdi = 100.0 - 10.0 * (log(fmax(d, 1e-12)) - m->lnd_mean) / m->lnd_sd;
    }
    r.n_nan = n_nan;
    *out = r;
    return GAIT_OK;
}

int gait_dev_attribute(const gait_dev_score *s, const int *sides, size_t n,
                       gait_dev_attribution *out, gait_error *err)
{
    if (!s || !sides || !out)
        return gait_error_set(err, GAIT_EINVAL, "deviation attribution: NULL argument");
    gait_dev_attribution a;
    size_t cnt[2][GAIT_DEV_N_JOINTS] = { { 0 } }, gc[2] = { 0, 0 };
    double zs[2][GAIT_DEV_N_JOINTS] = { { 0 } }, gs[2] = { 0, 0 };
    for (size_t i = 0; i < n; i++) {
        int sd = sides[i];
        if (sd != 0 && sd != 1)
            continue;
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
            if (isfinite(s[i].z[j])) {
                zs[sd][j] += s[i].z[j];
                cnt[sd][j]++;
            }
        if (isfinite(s[i].gdi)) {
            gs[sd] += s[i].gdi;
            gc[sd]++;
        }
    }
    for (int sd = 0; sd < 2; sd++) {
        double acc = 0.0;
        size_t c = 0;
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
            a.z[sd][j] = cnt[sd][j] ? zs[sd][j] / (double)cnt[sd][j] : NAN;
            if (cnt[sd][j]) {
                acc += a.z[sd][j];
                c++;
            }
        }
        a.side_score[sd] = c ? acc / (double)c : NAN;
        a.gdi[sd] = gc[sd] ? gs[sd] / (double)gc[sd] : NAN;
    }
    if (isnan(a.side_score[0]) && isnan(a.side_score[1]))
        return gait_error_set(err, GAIT_ENODATA, "deviation attribution: no scored stride");
    if (isnan(a.side_score[1]))
        a.side = 0;
    else if (isnan(a.side_score[0]))
        a.side = 1;
    else
        a.side = a.side_score[1] > a.side_score[0] ? 1 : (a.side_score[0] > a.side_score[1] ? 0 : -1);
    a.joint = -1;
    if (a.side >= 0) {
        double best = -INFINITY;
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
            if (isfinite(a.z[a.side][j]) && a.z[a.side][j] > best) {
                best = a.z[a.side][j];
                a.joint = j;
            }
    }
    *out = a;
    return GAIT_OK;
}

/* ---- serialisation ---- */
static const char dev_magic[8] = { 'G', 'A', 'I', 'T', 'D', 'E', 'V', '1' };

static void dev_write(const gait_devmodel *m, gait_blob *b)
{
    gait_blob_put(b, dev_magic, 8);
    gait_blob_u32(b, m->joints);
    gait_blob_u32(b, (uint32_t)m->band_only);
    gait_blob_u32(b, (uint32_t)m->residual);
    gait_blob_u32(b, (uint32_t)m->whiten);
    gait_blob_u32(b, m->ref.joints);
    gait_blob_u64(b, m->ref.n_strides);
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        for (int t = 0; t < GAIT_DEV_POINTS; t++) {
            gait_blob_f64(b, m->ref.mean[j][t]);
            gait_blob_f64(b, m->ref.sd[j][t]);
        }
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        gait_blob_f64(b, m->gps_mean[j]);
        gait_blob_f64(b, m->gps_sd[j]);
    }
    gait_blob_u32(b, (uint32_t)m->nf);
    gait_blob_u32(b, (uint32_t)m->dimv);
    for (size_t i = 0; i < m->nf * m->dimv; i++)
        gait_blob_f64(b, m->feat[i]);
    for (size_t f = 0; f < m->nf; f++)
        gait_blob_f64(b, m->ev[f]);
    gait_blob_f64(b, m->lnd_mean);
    gait_blob_f64(b, m->lnd_sd);
    gait_blob_f64(b, m->res_mean);
}

int gait_devmodel_save(const gait_devmodel *m, void *buf, size_t cap, size_t *len, gait_error *err)
{
    if (!m || !len)
        return gait_error_set(err, GAIT_EINVAL, "gait_devmodel_save: NULL argument");
    gait_blob c = { .buf = NULL, .ok = 1 };
    dev_write(m, &c);
    size_t need = c.pos + 8;
    if (!buf) {
        *len = need;
        return GAIT_OK;
    }
    if (cap < need)
        return gait_error_set(err, GAIT_ERANGE, "gait_devmodel_save: %zu bytes needed, %zu given",
                              need, cap);
    gait_blob b = { .buf = buf, .cap = cap, .ok = 1 };
    dev_write(m, &b);
    gait_blob_u64(&b, gait_fnv1a(buf, b.pos));
    *len = b.pos;
    return GAIT_OK;
}

int gait_devmodel_load(const void *buf, size_t len, gait_devmodel **out, gait_error *err)
{
    if (!buf || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_devmodel_load: NULL argument");
    if (len < 16 || memcmp(buf, dev_magic, 8))
        return gait_error_set(err, GAIT_EFORMAT, "deviation model: not a gaitid deviation blob");
    gait_blob ck = { .rbuf = (const unsigned char *)buf + len - 8, .cap = 8, .ok = 1 };
    if (gait_blob_get_u64(&ck) != gait_fnv1a(buf, len - 8))
        return gait_error_set(err, GAIT_EFORMAT, "deviation model: checksum mismatch");
    gait_blob b = { .rbuf = buf, .cap = len - 8, .ok = 1 };
    char mg[8];
    gait_blob_get(&b, mg, 8);
    gait_devmodel *m = calloc(1, sizeof *m);
    if (!m)
        return gait_error_set(err, GAIT_ENOMEM, "deviation model: out of memory");
    m->joints = gait_blob_get_u32(&b);
    m->band_only = (int)gait_blob_get_u32(&b);
    m->residual = (int)gait_blob_get_u32(&b);
    m->whiten = (int)gait_blob_get_u32(&b);
    m->ref.joints = gait_blob_get_u32(&b);
    m->ref.n_strides = gait_blob_get_u64(&b);
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        for (int t = 0; t < GAIT_DEV_POINTS; t++) {
            m->ref.mean[j][t] = gait_blob_get_f64(&b);
            m->ref.sd[j][t] = gait_blob_get_f64(&b);
        }
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        m->gps_mean[j] = gait_blob_get_f64(&b);
        m->gps_sd[j] = gait_blob_get_f64(&b);
    }
    m->nf = gait_blob_get_u32(&b);
    m->dimv = gait_blob_get_u32(&b);
    if (!b.ok || m->nf > MAX_FEATURES || m->dimv > PER_STRIDE ||
        (m->joints & ~((1u << GAIT_DEV_N_JOINTS) - 1u))) {
        free(m);
        return gait_error_set(err, GAIT_EFORMAT, "deviation model: bad header");
    }
    if (m->nf) {
        m->feat = malloc(m->nf * m->dimv * sizeof *m->feat);
        if (!m->feat) {
            free(m);
            return gait_error_set(err, GAIT_ENOMEM, "deviation model: out of memory");
        }
        for (size_t i = 0; i < m->nf * m->dimv; i++)
            m->feat[i] = gait_blob_get_f64(&b);
    }
    for (size_t f = 0; f < m->nf; f++)
        m->ev[f] = gait_blob_get_f64(&b);
    m->lnd_mean = gait_blob_get_f64(&b);
    m->lnd_sd = gait_blob_get_f64(&b);
    m->res_mean = gait_blob_get_f64(&b);
    if (!b.ok || b.pos != b.cap) {
        gait_devmodel_free(m);
        return gait_error_set(err, GAIT_EFORMAT, "deviation model: truncated or trailing bytes");
    }
    *out = m;
    return GAIT_OK;
}
