/* The raw gait signature (gait/signature.h). */
#include "gait/signature.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

void gait_sig_input_init(gait_sig_input *in)
{
    if (!in)
        return;
    double *p = (double *)in;
    /* every member is a double except the two counts, set after */
    size_t nd = offsetof(gait_sig_input, n_model) / sizeof(double);
    for (size_t i = 0; i < nd; i++)
        p[i] = NAN;
    in->n_model = 0;
    for (size_t i = 0; i < GAIT_SIG_N_ENERGY; i++)
        in->energy[i] = NAN;
    in->n_energy = 0;
}

static int out_of(double v, double lo, double hi)
{
    return !isnan(v) && (v < lo || v > hi);
}

static double ratio(double a, double b)
{
    return (isfinite(a) && isfinite(b) && b > 0.0) ? a / b : NAN;
}

int gait_sig_check(const gait_sig_input *in, gait_error *err)
{
    if (!in)
        return gait_error_set(err, GAIT_EINVAL, "gait_sig_check: NULL argument");
    const double h = in->stature_m;
    if (out_of(h, 0.5, 2.6))
        return gait_error_set(err, GAIT_ERANGE, "stride: stature %.2f m", h);
    if (out_of(ratio(in->stride_length_m, h), 0.2, 1.5))
        return gait_error_set(err, GAIT_ERANGE, "stride: stride length %.2f m", in->stride_length_m);
    if (out_of(ratio(in->speed_mps, h), 0.1, 1.5))
        return gait_error_set(err, GAIT_ERANGE, "stride: speed %.2f m/s", in->speed_mps);
    if (out_of(in->cadence_spm, 40.0, 200.0))
        return gait_error_set(err, GAIT_ERANGE, "stride: cadence %.1f steps/min", in->cadence_spm);
    const double seg[7] = { in->thigh_m[0], in->thigh_m[1], in->shank_m[0], in->shank_m[1],
                            in->foot_m[0], in->foot_m[1], in->trunk_m };
    for (int i = 0; i < 7; i++)
        if (out_of(ratio(seg[i], h), i >= 4 && i < 6 ? 0.02 : 0.1, i == 6 ? 0.6 : 0.4))
            return gait_error_set(err, GAIT_ERANGE, "stride: segment %d of %.3f m for a stature of "
                                  "%.2f m", i, seg[i], h);
    static const double lim[3][2] = { { -90, 130 }, { -60, 140 }, { -100, 100 } };
    static const char *const nm[3] = { "hip", "knee", "ankle" };
    for (int sd = 0; sd < 2; sd++)
        for (int c = 0; c < 3; c++)
            for (int t = 0; t < GAIT_SIG_POINTS; t++)
                if (out_of(in->curve[sd][c][t], lim[c][0], lim[c][1]))
                    return gait_error_set(err, GAIT_ERANGE, "stride: %s angle %.1f deg at %d %%",
                                          nm[c], in->curve[sd][c][t], t);
    return GAIT_OK;
}

int gait_sig_build(const gait_sig_input *in, unsigned groups, double *raw, size_t *n_nan,
                   gait_error *err)
{
    if (!in || !raw)
        return gait_error_set(err, GAIT_EINVAL, "gait_sig_build: NULL argument");
    for (size_t i = 0; i < GAIT_SIG_DIM; i++)
        raw[i] = NAN;
    const double h = in->stature_m;
    if (groups & GAIT_FEAT_LENGTHS) {
        /* Stature in metres, the segments over stature: proportions are
         * scale-free, stature carries the size. */
        double *o = raw + GAIT_SIG_OFF_LENGTHS;
        o[0] = (isfinite(h) && h > 0.0) ? h : NAN;
        o[1] = ratio(in->thigh_m[0], h);
        o[2] = ratio(in->thigh_m[1], h);
        o[3] = ratio(in->shank_m[0], h);
        o[4] = ratio(in->shank_m[1], h);
        o[5] = ratio(in->foot_m[0], h);
        o[6] = ratio(in->foot_m[1], h);
        o[7] = ratio(in->trunk_m, h);
        o[8] = ratio(in->hip_width_m, h);
        o[9] = ratio(in->shoulder_width_m, h);
    }
    if (groups & GAIT_FEAT_ANGLES)
        memcpy(raw + GAIT_SIG_OFF_ANGLES, in->curve, sizeof in->curve);
    if (groups & GAIT_FEAT_SPATIOTEMPORAL) {
        double *o = raw + GAIT_SIG_OFF_SPATIOTEMPORAL;
        o[0] = in->cadence_spm;
        o[1] = ratio(in->stride_length_m, h);
        o[2] = ratio(in->speed_mps, h);
        o[3] = in->stance_pct[0];
        o[4] = in->stance_pct[1];
        o[5] = in->double_support_pct;
        o[6] = in->symmetry;
        o[7] = in->stride_time_s;
    }
    if (groups & GAIT_FEAT_MODEL)
        for (size_t i = 0; i < in->n_model && i < GAIT_SIG_N_MODEL; i++)
            raw[GAIT_SIG_OFF_MODEL + i] = in->model[i];
    if (groups & GAIT_FEAT_ENERGY)
        for (size_t i = 0; i < in->n_energy && i < GAIT_SIG_N_ENERGY; i++)
            raw[GAIT_SIG_OFF_ENERGY + i] = in->energy[i];
    /* non-finite (inf) values are treated as missing as well */
    for (size_t i = 0; i < GAIT_SIG_DIM; i++)
        if (!isfinite(raw[i]))
            raw[i] = NAN;
    if (n_nan) {
        size_t c = 0;
        for (unsigned gb = 1; gb <= GAIT_FEAT_ENERGY; gb <<= 1) {
            size_t off, cnt;
            if (!(groups & gb) || gait_sig_group_range(gb, &off, &cnt))
                continue;
            if (gb == GAIT_FEAT_MODEL)
                cnt = in->n_model < cnt ? in->n_model : cnt;
            if (gb == GAIT_FEAT_ENERGY)
                cnt = in->n_energy < cnt ? in->n_energy : cnt;
            for (size_t i = 0; i < cnt; i++)
                c += isnan(raw[off + i]) ? 1u : 0u;
        }
        *n_nan = c;
    }
    return GAIT_OK;
}

int gait_sig_mean(const double *raw, size_t n, double *out, gait_error *err)
{
    if (!raw || !out || n == 0)
        return gait_error_set(err, GAIT_EINVAL, "gait_sig_mean: no signature");
    for (size_t j = 0; j < GAIT_SIG_DIM; j++) {
        double s = 0.0;
        size_t c = 0;
        for (size_t i = 0; i < n; i++) {
            double v = raw[i * GAIT_SIG_DIM + j];
            if (!isnan(v)) {
                s += v;
                c++;
            }
        }
        out[j] = c ? s / (double)c : NAN;
    }
    return GAIT_OK;
}

static const struct {
    const char *name;
    unsigned bit;
} group_names[] = {
    { "lengths", GAIT_FEAT_LENGTHS },
    { "angles", GAIT_FEAT_ANGLES },
    { "spatiotemporal", GAIT_FEAT_SPATIOTEMPORAL },
    { "st", GAIT_FEAT_SPATIOTEMPORAL },
    { "model", GAIT_FEAT_MODEL },
    { "energy", GAIT_FEAT_ENERGY },
    { "all", GAIT_FEAT_ALL },
};

int gait_sig_parse_groups(const char *s, unsigned *groups, gait_error *err)
{
    if (!s || !groups)
        return gait_error_set(err, GAIT_EINVAL, "feature groups: NULL argument");
    unsigned g = 0;
    const char *p = s;
    while (*p) {
        const char *e = strchr(p, ',');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        int neg = 0;
        if (len && (*p == '-' || *p == '!')) {
            neg = 1;
            p++;
            len--;
        }
        unsigned bit = 0;
        for (size_t i = 0; i < sizeof group_names / sizeof group_names[0]; i++)
            if (strlen(group_names[i].name) == len && !strncasecmp(p, group_names[i].name, len))
                bit = group_names[i].bit;
        if (!bit)
            return gait_error_set(err, GAIT_EINVAL,
                                  "feature groups '%s': unknown group '%.*s' (lengths, angles, "
                                  "spatiotemporal, model, energy, all)",
                                  s, (int)len, p);
        g = neg ? (g & ~bit) : (g | bit);
        p += len;
        if (*p == ',')
            p++;
    }
    if (!g)
        return gait_error_set(err, GAIT_EINVAL, "feature groups '%s': none selected", s);
    *groups = g;
    return GAIT_OK;
}

const char *gait_sig_groups_name(unsigned groups, char *buf, size_t cap)
{
    if (!buf || cap == 0)
        return "";
    buf[0] = 0;
    if ((groups & GAIT_FEAT_ALL) == GAIT_FEAT_ALL) {
        snprintf(buf, cap, "all");
        return buf;
    }
    size_t used = 0;
    static const unsigned order[] = { GAIT_FEAT_LENGTHS, GAIT_FEAT_ANGLES, GAIT_FEAT_SPATIOTEMPORAL,
                                      GAIT_FEAT_MODEL, GAIT_FEAT_ENERGY };
    static const char *const names[] = { "lengths", "angles", "spatiotemporal", "model", "energy" };
    for (size_t i = 0; i < 5; i++)
        if (groups & order[i]) {
            int w = snprintf(buf + used, cap - used, "%s%s", used ? "+" : "", names[i]);
            if (w < 0 || (size_t)w >= cap - used)
                break;
            used += (size_t)w;
        }
    return buf;
}

int gait_sig_group_range(unsigned group_bit, size_t *offset, size_t *count)
{
    size_t o, c;
    switch (group_bit) {
    case GAIT_FEAT_LENGTHS: o = GAIT_SIG_OFF_LENGTHS; c = GAIT_SIG_N_LENGTHS; break;
    case GAIT_FEAT_ANGLES: o = GAIT_SIG_OFF_ANGLES; c = GAIT_SIG_N_ANGLES; break;
    case GAIT_FEAT_SPATIOTEMPORAL: o = GAIT_SIG_OFF_SPATIOTEMPORAL; c = GAIT_SIG_N_SPATIOTEMPORAL; break;
    case GAIT_FEAT_MODEL: o = GAIT_SIG_OFF_MODEL; c = GAIT_SIG_N_MODEL; break;
    case GAIT_FEAT_ENERGY: o = GAIT_SIG_OFF_ENERGY; c = GAIT_SIG_N_ENERGY; break;
    default: return GAIT_EINVAL;
    }
    if (offset)
        *offset = o;
    if (count)
        *count = c;
    return GAIT_OK;
}
