/* C3D reader: header, parameter section, point and analog data, force
 * plates, events. Format and conventions: see gait/c3d.h. */
#include "gait/c3d.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/c3d_internal.h"
#include "io/ioutil.h"

/* ---- numbers in the three processor formats ---------------------------- */

uint16_t gait_c3d_u16(const gait_c3d *c, size_t off)
{
    const unsigned char *b = c->buf + off;
    if (c->proc == GAIT_C3D_MIPS)
        return (uint16_t)((b[0] << 8) | b[1]);
    return (uint16_t)(b[0] | (b[1] << 8));
}

int16_t gait_c3d_i16(const gait_c3d *c, size_t off)
{
    uint16_t u = gait_c3d_u16(c, off);
    return (int16_t)(u >= 0x8000u ? (int)u - 0x10000 : (int)u);
}

/* VAX F_floating, as DEC stores it: two little-endian 16-bit words, the
 * first holding sign (bit 15), exponent (bits 14-7, bias 128) and the top 7
 * fraction bits, the second the low 16 fraction bits; value
 * 0.1f x 2^(e - 128) = 1.f x 2^(e - 129). Exponent 0 is zero (or, with the
 * sign set, the reserved operand: returned as NaN). Computed with ldexp so
 * that no intermediate IEEE float can overflow. */
double gait_c3d_vax_to_double(const unsigned char b[4])
{
    unsigned w0 = (unsigned)b[0] | ((unsigned)b[1] << 8);
    unsigned w1 = (unsigned)b[2] | ((unsigned)b[3] << 8);
    int sign = (w0 >> 15) & 1;
    int e = (int)((w0 >> 7) & 0xff);
    unsigned long frac = ((unsigned long)(w0 & 0x7f) << 16) | w1;
    if (e == 0)
        return sign ? NAN : 0.0;
    double v = ldexp(1.0 + (double)frac / 8388608.0, e - 129);
    return sign ? -v : v;
}

void gait_c3d_double_to_vax(double v, unsigned char b[4])
{
    memset(b, 0, 4);
    if (v == 0.0 || !isfinite(v))
        return;
    int sign = v < 0;
    int ex;
    double m = frexp(fabs(v), &ex); /* v = m 2^ex, m in [0.5, 1) */
    /* VAX: 0.1f x 2^(e-128): m = 0.1f, so e = ex + 128 */
    int e = ex + 128;
    unsigned long frac = (unsigned long)llround((m * 2.0 - 1.0) * 8388608.0);
    if (frac >= 8388608ul) { /* rounding carried into the exponent */
        frac = 0;
        e++;
    }
    if (e <= 0)
        return; /* underflow: zero */
    if (e > 255) {
        e = 255;
        frac = 8388607ul;
    }
    unsigned w0 = ((unsigned)sign << 15) | ((unsigned)e << 7) | (unsigned)(frac >> 16);
    unsigned w1 = (unsigned)(frac & 0xffff);
    b[0] = (unsigned char)(w0 & 0xff);
    b[1] = (unsigned char)(w0 >> 8);
    b[2] = (unsigned char)(w1 & 0xff);
    b[3] = (unsigned char)(w1 >> 8);
}

double gait_c3d_f32(const gait_c3d *c, size_t off)
{
    const unsigned char *b = c->buf + off;
    if (c->proc == GAIT_C3D_DEC)
        return gait_c3d_vax_to_double(b);
    uint32_t u;
    if (c->proc == GAIT_C3D_MIPS)
        u = ((uint32_t)b[0] << 24) | ((uint32_t)b[1] << 16) | ((uint32_t)b[2] << 8) | b[3];
    else
        u = ((uint32_t)b[3] << 24) | ((uint32_t)b[2] << 16) | ((uint32_t)b[1] << 8) | b[0];
    float f;
    memcpy(&f, &u, sizeof f);
    return (double)f;
}

/* ---- header and parameter section --------------------------------------- */

void gait_c3d_clear(gait_c3d *c)
{
    free(c->params);
    free(c->groups);
    free(c->owned);
    memset(c, 0, sizeof *c);
}

static void copy_name(char *dst, size_t cap, const unsigned char *src, size_t n)
{
    size_t k = 0;
    for (size_t i = 0; i < n && k + 1 < cap; i++) {
        unsigned char ch = src[i];
        dst[k++] = (ch >= 32 && ch < 127) ? (char)ch : '?';
    }
    dst[k] = '\0';
    while (k && dst[k - 1] == ' ')
        dst[--k] = '\0';
}

static int ieq(const char *a, const char *b)
{
    for (; *a && *b; a++, b++)
        if (toupper((unsigned char)*a) != toupper((unsigned char)*b))
            return 0;
    return *a == *b;
}

int gait_c3d_parse_view(const unsigned char *buf, size_t len, const char *name, gait_c3d *c,
                        gait_error *err)
{
    memset(c, 0, sizeof *c);
    snprintf(c->name, sizeof c->name, "%s", name ? name : "(memory)");
    name = c->name;
    c->buf = buf;
    c->len = len;
    if (len == 0)
        return gait_error_set(err, GAIT_EFORMAT, "%s: empty file (0 bytes), not a C3D file", name);
    if (len < C3D_BLOCK)
        return gait_error_set(err, GAIT_EFORMAT, "%s: %zu bytes, shorter than the 512-byte C3D header", name, len);
    if (buf[1] != C3D_KEY)
        return gait_error_set(err, GAIT_EFORMAT, "%s: byte 2 is 0x%02x, not the C3D key 0x50", name, buf[1]);
    unsigned pblock = buf[0];
    if (pblock == 0)
        return gait_error_set(err, GAIT_EFORMAT, "%s: byte 1: parameter section at block 0", name);
    size_t poff = (size_t)(pblock - 1) * C3D_BLOCK;
    if (poff + 4 > len)
        return gait_error_set(err, GAIT_EFORMAT,
                              "%s: byte 1: parameter section at block %u (byte %zu) is beyond the end of the file (%zu bytes)",
                              name, pblock, poff, len);
    c->param_off = poff;
    int proc = buf[poff + 3];
    if (proc < GAIT_C3D_INTEL || proc > GAIT_C3D_MIPS)
        return gait_error_set(err, GAIT_EFORMAT,
                              "%s: byte %zu: processor type %d (expected 84 Intel, 85 DEC or 86 SGI/MIPS)", name,
                              poff + 3, proc);
    c->proc = proc;
    /* header words, now that the byte order is known */
    c->hdr_points = gait_c3d_u16(c, 2);
    c->hdr_analog_total = gait_c3d_u16(c, 4);
    c->hdr_first = gait_c3d_u16(c, 6);
    c->hdr_last = gait_c3d_u16(c, 8);
    c->hdr_scale = gait_c3d_f32(c, 12);
    c->hdr_data_block = gait_c3d_u16(c, 16);
    c->hdr_analog_per_frame = gait_c3d_u16(c, 18);
    c->hdr_rate = gait_c3d_f32(c, 20);

    /* The section's size in blocks (byte 3) bounds the records; files that
     * understate or overstate it exist, so the bound is the larger of the
     * declared end and the data start (when that follows), never past the
     * end of the file. */
    size_t nblocks = buf[poff + 2];
    size_t end = poff + nblocks * C3D_BLOCK;
    if (c->hdr_data_block > pblock) {
        size_t dend = (size_t)(c->hdr_data_block - 1) * C3D_BLOCK;
        if (dend > end)
            end = dend;
    }
    if (end > len || nblocks == 0)
        end = len;

    size_t pos = poff + 4;
    while (pos + 2 <= end) {
        int nlen = (int)(signed char)buf[pos];
        int gid = (int)(signed char)buf[pos + 1];
        if (nlen == 0 || gid == 0)
            break; /* end of the records */
        int locked = nlen < 0;
        size_t n = (size_t)(nlen < 0 ? -nlen : nlen);
        size_t offf = pos + 2 + n;
        if (offf + 2 > end)
            return gait_error_set(err, GAIT_EFORMAT, "%s: byte %zu: parameter record runs past the section end (byte %zu)",
                                  name, pos, end);
        char nm[128];
        copy_name(nm, sizeof nm, buf + pos + 2, n);
        int next = gait_c3d_i16(c, offf);
        size_t body = offf + 2;
        if (gid < 0) {
            if (c->n_groups >= GAIT_C3D_MAX_GROUPS)
                return gait_error_set(err, GAIT_ERANGE, "%s: byte %zu: more than %u groups", name, pos,
                                      GAIT_C3D_MAX_GROUPS);
            if (c->n_groups == c->cap_groups) {
                size_t cap = c->cap_groups ? 2 * c->cap_groups : 16;
                c3d_group *g = realloc(c->groups, cap * sizeof *g);
                if (!g)
                    return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
                c->groups = g;
                c->cap_groups = cap;
            }
            c3d_group *g = &c->groups[c->n_groups++];
            memset(g, 0, sizeof *g);
            g->id = -gid;
            g->locked = locked;
            snprintf(g->name, sizeof g->name, "%s", nm);
            if (body < end) {
                size_t dl = buf[body];
                if (body + 1 + dl <= end)
                    copy_name(g->description, sizeof g->description, buf + body + 1, dl);
            }
        } else {
            if (body + 2 > end)
                return gait_error_set(err, GAIT_EFORMAT, "%s: byte %zu: parameter '%s' is truncated", name, pos, nm);
            int type = (int)(signed char)buf[body];
            int nd = buf[body + 1];
            if (type != -1 && type != 1 && type != 2 && type != 4)
                return gait_error_set(err, GAIT_EFORMAT, "%s: byte %zu: parameter '%s' has type %d (expected -1, 1, 2 or 4)",
                                      name, body, nm, type);
            if (nd > 7)
                return gait_error_set(err, GAIT_EFORMAT, "%s: byte %zu: parameter '%s' has %d dimensions (at most 7)",
                                      name, body + 1, nm, nd);
            if (body + 2 + (size_t)nd > end)
                return gait_error_set(err, GAIT_EFORMAT, "%s: byte %zu: parameter '%s': dimensions run past the section",
                                      name, body + 2, nm);
            size_t ne = 1;
            int dims[7] = { 0 };
            for (int d = 0; d < nd; d++) {
                dims[d] = buf[body + 2 + d];
                ne *= (size_t)dims[d]; /* at most 255^7 < 2^56: no overflow */
            }
            size_t esz = (size_t)(type < 0 ? 1 : type);
            size_t doff = body + 2 + (size_t)nd;
            if (ne > (end - doff) / esz)
                return gait_error_set(err, GAIT_EFORMAT,
                                      "%s: byte %zu: parameter '%s': %zu values of %zu bytes run past the section end (byte %zu)",
                                      name, doff, nm, ne, esz, end);
            if (c->n_params >= GAIT_C3D_MAX_PARAMS)
                return gait_error_set(err, GAIT_ERANGE, "%s: byte %zu: more than %u parameters", name, pos,
                                      GAIT_C3D_MAX_PARAMS);
            if (c->n_params == c->cap_params) {
                size_t cap = c->cap_params ? 2 * c->cap_params : 64;
                c3d_param *p = realloc(c->params, cap * sizeof *p);
                if (!p)
                    return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
                c->params = p;
                c->cap_params = cap;
            }
            c3d_param *p = &c->params[c->n_params++];
            memset(p, 0, sizeof *p);
            p->group_id = gid;
            p->locked = locked;
            snprintf(p->name, sizeof p->name, "%s", nm);
            p->type = type;
            p->n_dims = nd;
            memcpy(p->dims, dims, sizeof dims);
            p->n_elems = ne;
            p->data_off = doff;
            p->record_off = pos;
            size_t dpos = doff + ne * esz;
            if (dpos < end) {
                size_t dl = buf[dpos];
                if (dpos + 1 + dl <= end)
                    copy_name(p->description, sizeof p->description, buf + dpos + 1, dl);
            }
        }
        if (next == 0)
            break;
        if (next < 0)
            return gait_error_set(err, GAIT_EFORMAT, "%s: byte %zu: record '%s' has a negative offset %d to the next",
                                  name, offf, nm, next);
        size_t npos = offf + (size_t)next;
        if (npos >= end)
            break; /* the last record points to the end of the section */
        pos = npos;
    }
    /* Resolve the group names (groups may follow their parameters). */
    for (size_t i = 0; i < c->n_params; i++) {
        c->params[i].group_name = "";
        for (size_t g = 0; g < c->n_groups; g++)
            if (c->groups[g].id == c->params[i].group_id) {
                c->params[i].group_name = c->groups[g].name;
                break;
            }
    }
    return GAIT_OK;
}

int gait_c3d_parse_mem(const void *buf, size_t len, const char *name, gait_c3d **out, gait_error *err)
{
    if (!out || (!buf && len))
        return gait_error_set(err, GAIT_EINVAL, "gait_c3d_parse_mem: NULL argument");
    if (len > GAIT_IO_MAX_FILE_BYTES)
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu bytes is larger than the limit", name ? name : "(memory)", len);
    gait_c3d *c = calloc(1, sizeof *c);
    unsigned char *copy = malloc(len ? len : 1);
    if (!c || !copy) {
        free(c);
        free(copy);
        return gait_error_set(err, GAIT_ENOMEM, "C3D: out of memory");
    }
    if (len)
        memcpy(copy, buf, len);
    int rc = gait_c3d_parse_view(copy, len, name, c, err);
    c->owned = copy;
    if (rc) {
        gait_c3d_clear(c);
        free(c);
        return rc;
    }
    *out = c;
    return GAIT_OK;
}

void gait_c3d_free(gait_c3d *c)
{
    if (!c)
        return;
    gait_c3d_clear(c);
    free(c);
}

int gait_c3d_processor(const gait_c3d *c) { return c ? c->proc : 0; }
size_t gait_c3d_n_params(const gait_c3d *c) { return c ? c->n_params : 0; }
size_t gait_c3d_n_groups(const gait_c3d *c) { return c ? c->n_groups : 0; }

int gait_c3d_group_at(const gait_c3d *c, size_t i, const char **name, const char **description, int *locked)
{
    if (!c || i >= c->n_groups)
        return GAIT_EINVAL;
    if (name)
        *name = c->groups[i].name;
    if (description)
        *description = c->groups[i].description;
    if (locked)
        *locked = c->groups[i].locked;
    return GAIT_OK;
}

int gait_c3d_param_info_at(const gait_c3d *c, size_t i, gait_c3d_param_info *info)
{
    if (!c || !info || i >= c->n_params)
        return GAIT_EINVAL;
    const c3d_param *p = &c->params[i];
    info->group = p->group_name;
    info->name = p->name;
    info->description = p->description;
    info->type = (gait_c3d_type)p->type;
    info->n_dims = p->n_dims;
    memcpy(info->dims, p->dims, sizeof info->dims);
    info->n_elems = p->n_elems;
    info->locked = p->locked;
    return GAIT_OK;
}

int gait_c3d_find(const gait_c3d *c, const char *group, const char *name)
{
    if (!c || !group || !name)
        return GAIT_EINVAL;
    for (size_t i = 0; i < c->n_params; i++)
        if (ieq(c->params[i].name, name) && ieq(c->params[i].group_name, group))
            return (int)i;
    return GAIT_ENOTFOUND;
}

double gait_c3d_number(const gait_c3d *c, int param, size_t k)
{
    if (!c || param < 0 || (size_t)param >= c->n_params)
        return NAN;
    const c3d_param *p = &c->params[param];
    if (k >= p->n_elems)
        return NAN;
    switch (p->type) {
    case 1:
        return (double)(signed char)c->buf[p->data_off + k];
    case 2:
        return (double)gait_c3d_i16(c, p->data_off + 2 * k);
    case 4:
        return gait_c3d_f32(c, p->data_off + 4 * k);
    default:
        return NAN;
    }
}

void gait_c3d_subject(const gait_c3d *c, double *mass_kg, double *height_m)
{
    double m = NAN, h = NAN;
    if (c) {
        int p = gait_c3d_find(c, "PROCESSING", "Bodymass");
        if (p >= 0)
            m = gait_c3d_number(c, p, 0);
        p = gait_c3d_find(c, "PROCESSING", "Height");
        if (p >= 0)
            h = gait_c3d_number(c, p, 0);
        if (h > 3.0)
            h /= 1000.0; /* Plug-in Gait stores mm */
    }
    if (mass_kg)
        *mass_kg = gait_io_plausible_mass(m);
    if (height_m)
        *height_m = gait_io_plausible_height(h);
}

void gait_c3d_measures(const gait_c3d *c, gait_trial_measures *out)
{
    if (!out)
        return;
    gait_trial_measures_unknown(out);
    static const char *const nm[7] = {"LLegLength",  "RLegLength",  "LKneeWidth", "RKneeWidth",
                                      "LAnkleWidth", "RAnkleWidth", "MarkerDiameter"};
    double *dst[7] = {&out->leg_length_m[0],  &out->leg_length_m[1],  &out->knee_width_m[0],
                      &out->knee_width_m[1],  &out->ankle_width_m[0], &out->ankle_width_m[1],
                      &out->marker_diameter_m};
    for (int q = 0; c && q < 7; q++) {
        int p = gait_c3d_find(c, "PROCESSING", nm[q]);
        double v = p >= 0 ? gait_c3d_number(c, p, 0) : NAN;
        *dst[q] = v > 2.5 ? v / 1000.0 : v;
    }
}

size_t gait_c3d_n_strings(const gait_c3d *c, int param)
{
    if (!c || param < 0 || (size_t)param >= c->n_params)
        return 0;
    const c3d_param *p = &c->params[param];
    if (p->type != -1)
        return 0;
    if (p->n_dims <= 1)
        return 1;
    return p->dims[0] ? p->n_elems / (size_t)p->dims[0] : 0;
}

int gait_c3d_string(const gait_c3d *c, int param, size_t k, char *buf, size_t cap)
{
    if (!buf || cap == 0)
        return GAIT_EINVAL;
    buf[0] = '\0';
    if (k >= gait_c3d_n_strings(c, param))
        return GAIT_ENOTFOUND;
    const c3d_param *p = &c->params[param];
    size_t w = p->n_dims == 0 ? 1 : (size_t)p->dims[0];
    const unsigned char *s = c->buf + p->data_off + k * w;
    size_t a = 0, b = w;
    while (a < b && (s[a] == ' ' || s[a] == '\0'))
        a++;
    while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\0'))
        b--;
    size_t m = 0;
    for (size_t i = a; i < b && m + 1 < cap; i++)
        buf[m++] = (s[i] >= 32 && s[i] < 127) ? (char)s[i] : '?';
    buf[m] = '\0';
    return GAIT_OK;
}

/* ---- helpers over parameter families (NAME, NAME2, NAME3, ...) --------- */

static int find_nth(const gait_c3d *c, const char *group, const char *name, int n)
{
    if (n == 1)
        return gait_c3d_find(c, group, name);
    char nm[64];
    snprintf(nm, sizeof nm, "%s%d", name, n);
    return gait_c3d_find(c, group, nm);
}

static size_t family_count_strings(const gait_c3d *c, const char *group, const char *name)
{
    size_t total = 0;
    for (int n = 1; n < 100; n++) {
        int p = find_nth(c, group, name, n);
        if (p < 0)
            break;
        total += gait_c3d_n_strings(c, p);
    }
    return total;
}

static double family_number(const gait_c3d *c, const char *group, const char *name, size_t i)
{
    for (int n = 1; n < 100; n++) {
        int p = find_nth(c, group, name, n);
        if (p < 0)
            return NAN;
        size_t m = c->params[p].type == -1 ? 0 : c->params[p].n_elems;
        if (i < m)
            return gait_c3d_number(c, p, i);
        i -= m;
    }
    return NAN;
}

static double param_number(const gait_c3d *c, const char *group, const char *name, size_t k)
{
    return gait_c3d_number(c, gait_c3d_find(c, group, name), k);
}

static int param_string(const gait_c3d *c, const char *group, const char *name, char *buf, size_t cap)
{
    int p = gait_c3d_find(c, group, name);
    if (p < 0) {
        buf[0] = '\0';
        return p;
    }
    return gait_c3d_string(c, p, 0, buf, cap);
}

/* A count stored as int16: values above 32767 were written as negative
 * numbers by writers that treat the word as unsigned. */
static double as_count(double v)
{
    if (isfinite(v) && v < 0 && v >= -32768)
        return v + 65536.0;
    return v;
}

/* A parameter value as an int, dflt when missing or out of int range
 * (casting NaN or 1e30 to int is undefined behaviour). */
static int to_int(double v, int dflt)
{
    return (isfinite(v) && v >= -1e9 && v <= 1e9) ? (int)v : dflt;
}

/* ---- the trial ---------------------------------------------------------- */

static double length_scale(const char *u)
{
    if (!u[0] || ieq(u, "mm"))
        return 1e-3;
    if (ieq(u, "m"))
        return 1.0;
    if (ieq(u, "cm"))
        return 1e-2;
    if (ieq(u, "in") || ieq(u, "inch") || ieq(u, "inches"))
        return 0.0254;
    return 0.0; /* unknown */
}

/* All strings of a family (NAME, NAME2, ...), at most max, into a malloc'd
 * array (*out, count returned); one pass instead of a lookup per string. */
typedef char label_t[GAIT_LABEL_MAX];

static size_t collect_family(const gait_c3d *c, const char *group, const char *name, size_t max, label_t **out)
{
    size_t total = family_count_strings(c, group, name);
    if (total > max)
        total = max;
    *out = NULL;
    if (total == 0)
        return 0;
    label_t *v = calloc(total, sizeof *v);
    if (!v)
        return 0;
    size_t k = 0;
    for (int n = 1; n < 100 && k < total; n++) {
        int p = find_nth(c, group, name, n);
        if (p < 0)
            break;
        size_t m = gait_c3d_n_strings(c, p);
        for (size_t i = 0; i < m && k < total; i++)
            gait_c3d_string(c, p, i, v[k++], GAIT_LABEL_MAX);
    }
    *out = v;
    return k;
}

/* A plate's frame in the lab (gait_plate_frame). */
typedef struct plate_geom {
    double R[9]; /* row-major: R[3*i + j], columns are the plate axes */
    double t[3]; /* surface centre, m */
    int have;
} plate_geom;

#define COP_MIN_FORCE_N 10.0

static int read_plates(const gait_c3d *c, gait_trial *t, double pt_scale, gait_error *err)
{
    int pu = gait_c3d_find(c, "FORCE_PLATFORM", "USED");
    if (pu < 0)
        return GAIT_OK;
    double used = gait_c3d_number(c, pu, 0);
    if (!(used >= 1))
        return GAIT_OK;
    if (used > GAIT_TRIAL_MAX_PLATES)
        return gait_error_set(err, GAIT_ERANGE, "%s: FORCE_PLATFORM:USED = %g exceeds the limit of %u", c->name, used,
                              GAIT_TRIAL_MAX_PLATES);
    size_t np = (size_t)used;
    size_t nch_an = gait_trial_n_analog(t), spf = gait_trial_analog_per_frame(t);
    if (nch_an == 0)
        return gait_error_set(err, GAIT_EFORMAT, "%s: FORCE_PLATFORM:USED = %zu but there are no analog channels",
                              c->name, np);
    int pch = gait_c3d_find(c, "FORCE_PLATFORM", "CHANNEL");
    if (pch < 0 || c->params[pch].type == -1)
        return gait_error_set(err, GAIT_EFORMAT, "%s: FORCE_PLATFORM:USED = %zu without FORCE_PLATFORM:CHANNEL", c->name,
                              np);
    size_t step = c->params[pch].n_dims >= 1 ? (size_t)c->params[pch].dims[0] : 1;
    int ptype = gait_c3d_find(c, "FORCE_PLATFORM", "TYPE");
    int pcor = gait_c3d_find(c, "FORCE_PLATFORM", "CORNERS");
    int pori = gait_c3d_find(c, "FORCE_PLATFORM", "ORIGIN");
    int pcal = gait_c3d_find(c, "FORCE_PLATFORM", "CAL_MATRIX");
    int pzero = gait_c3d_find(c, "FORCE_PLATFORM", "ZERO");
    size_t cal_step = 0;
    if (pcal >= 0 && c->params[pcal].n_dims >= 2)
        cal_step = (size_t)c->params[pcal].dims[0] * (size_t)c->params[pcal].dims[1];

    size_t nf = gait_trial_n_frames(t);
    size_t ns = nf * spf;
    double arate = gait_trial_rate(t) * (double)spf;
    /* Check every plate's type and channels before allocating the samples
     * (a damaged USED must not cost 32 plates' worth of memory first). */
    for (size_t p = 0; p < np; p++) {
        int type = ptype >= 0 ? to_int(gait_c3d_number(c, ptype, p), 0) : 2;
        int nch = type == 3 ? 8 : 6;
        if (type < 1 || type > 4)
            return gait_error_set(err, GAIT_EUNSUPPORTED,
                                  "%s: FORCE_PLATFORM:TYPE of plate %zu is %d (1 to 4 are supported)", c->name, p + 1,
                                  type);
        if (step < (size_t)nch)
            return gait_error_set(err, GAIT_EFORMAT, "%s: FORCE_PLATFORM:CHANNEL has %zu rows, type %d needs %d",
                                  c->name, step, type, nch);
        for (int k = 0; k < nch; k++) {
            double v = gait_c3d_number(c, pch, p * step + (size_t)k);
            if (!(v >= 1 && v <= (double)nch_an))
                return gait_error_set(err, GAIT_EFORMAT,
                                      "%s: FORCE_PLATFORM:CHANNEL of plate %zu, row %d: channel %g is not in 1..%zu",
                                      c->name, p + 1, k + 1, v, nch_an);
        }
    }
    int rc = gait_trial_set_plates(t, np, ns, arate, err);
    if (rc)
        return rc;
    int up_sign = 1;
    int up = gait_trial_up_axis(t, &up_sign);
    double upv[3] = { 0, 0, 0 };
    if (up < 0) {
        up = 2; /* C3D labs are Z up unless POINT:Y_SCREEN says otherwise */
        up_sign = 1;
    }
    upv[up] = up_sign;
    const double *an = gait_trial_analog_const(t);

    for (size_t p = 0; p < np; p++) {
        int type = ptype >= 0 ? to_int(gait_c3d_number(c, ptype, p), 0) : 2;
        gait_trial_set_plate_type(t, p, type);
        int nch = type == 3 ? 8 : 6;
        if (type < 1 || type > 4)
            return gait_error_set(err, GAIT_EUNSUPPORTED, "%s: FORCE_PLATFORM:TYPE of plate %zu is %d (1 to 4 are supported)",
                                  c->name, p + 1, type);
        if (step < (size_t)nch)
            return gait_error_set(err, GAIT_EFORMAT, "%s: FORCE_PLATFORM:CHANNEL has %zu rows, type %d needs %d", c->name,
                                  step, type, nch);
        size_t ch[8];
        for (int k = 0; k < nch; k++) {
            double v = gait_c3d_number(c, pch, p * step + (size_t)k);
            if (!(v >= 1 && v <= (double)nch_an))
                return gait_error_set(err, GAIT_EFORMAT,
                                      "%s: FORCE_PLATFORM:CHANNEL of plate %zu, row %d: channel %g is not in 1..%zu", c->name,
                                      p + 1, k + 1, v, nch_an);
            ch[k] = (size_t)v - 1;
        }
        /* geometry (point units -> m) */
        double *cn = gait_trial_plate_corners(t, p);
        plate_geom g = { { 1, 0, 0, 0, 1, 0, 0, 0, 1 }, { 0, 0, 0 }, 0 };
        if (pcor >= 0 && c->params[pcor].n_elems >= 12 * (p + 1)) {
            for (int k = 0; k < 12; k++)
                cn[k] = gait_c3d_number(c, pcor, 12 * p + (size_t)k) * pt_scale;
            g.have = gait_plate_frame(cn, g.R, g.t) == GAIT_OK;
        }
        if (!g.have) {
            for (int k = 0; k < 12; k++)
                cn[k] = NAN;
            memset(g.R, 0, sizeof g.R);
            g.R[0] = g.R[4] = g.R[8] = 1.0;
            g.t[0] = g.t[1] = g.t[2] = 0.0;
        }
        double o[3] = { 0, 0, 0 };
        if (pori >= 0 && c->params[pori].n_elems >= 3 * (p + 1))
            for (int k = 0; k < 3; k++) {
                o[k] = gait_c3d_number(c, pori, 3 * p + (size_t)k) * pt_scale;
                if (!isfinite(o[k]))
                    o[k] = 0.0;
            }
        double ab[2] = { o[0], o[1] }; /* Kistler sensor offsets */
        /* ORIGIN is the vector from the plate's origin to the centre of the
         * surface in some files and the reverse in others; the surface is
         * above the origin, so its z (plate z down) must be negative. */
        if (type == 3) {
            o[0] = o[1] = 0.0;
            if (o[2] > 0)
                o[2] = -o[2];
        } else if (o[2] > 0) {
            o[0] = -o[0];
            o[1] = -o[1];
            o[2] = -o[2];
        }
        /* Moments are in N x POINT:UNITS (N mm in a mm file), whatever
         * ANALOG:UNITS says: Vicon labels N mm channels "Nm" (gait-raw.c3d:
         * MX2 = 61095 "Nm" under a 568 N load). */
        double mscale = pt_scale;
        double cal[64];
        if (type == 4) {
            if (pcal < 0 || cal_step < 36 || c->params[pcal].n_elems < cal_step * (p + 1))
                return gait_error_set(err, GAIT_EFORMAT, "%s: plate %zu of type 4 has no 6x6 FORCE_PLATFORM:CAL_MATRIX",
                                      c->name, p + 1);
            size_t rows = (size_t)c->params[pcal].dims[0];
            for (size_t i = 0; i < 6; i++)     /* row */
                for (size_t j = 0; j < 6; j++) /* column */
                    cal[6 * i + j] = gait_c3d_number(c, pcal, cal_step * p + i + rows * j);
        }
        /* FORCE_PLATFORM:ZERO = [first, last] point frames (1-based) of an
         * unloaded baseline: its mean is subtracted from each plate channel.
         * A first frame of 0 means the data are already zeroed (Vicon writes
         * [0, 10] after zeroing, [1, 10] when it has not), as BTK reads it. */
        double base[8] = { 0, 0, 0, 0, 0, 0, 0, 0 };
        if (pzero >= 0 && c->params[pzero].n_elems >= 2) {
            double z0 = gait_c3d_number(c, pzero, 0), z1 = gait_c3d_number(c, pzero, 1);
            if (z0 >= 1 && z1 >= z0 && z1 <= (double)nf) {
                size_t a0 = ((size_t)z0 - 1) * spf, a1 = (size_t)z1 * spf;
                for (int q = 0; q < nch; q++) {
                    double sum = 0.0;
                    size_t cnt = 0;
                    for (size_t k = a0; k < a1; k++)
                        if (isfinite(an[k * nch_an + ch[q]])) {
                            sum += an[k * nch_an + ch[q]];
                            cnt++;
                        }
                    base[q] = cnt ? sum / (double)cnt : 0.0;
                }
            }
        }
        gait_force_sample *fs = gait_trial_plate(t, p);
        for (size_t k = 0; k < ns; k++) {
            double raw[8];
            for (int q = 0; q < nch; q++)
                raw[q] = an[k * nch_an + ch[q]] - base[q];
            double F[3], M[3], P[2];
            int have_cop = 0;
            if (type == 1) {
                F[0] = raw[0], F[1] = raw[1], F[2] = raw[2];
                P[0] = raw[3] * pt_scale, P[1] = raw[4] * pt_scale;
                M[0] = M[1] = 0.0;
                M[2] = raw[5] * mscale;
                have_cop = 1;
            } else if (type == 3) {
                /* Kistler: Fx12 Fx34 Fy14 Fy23 Fz1 Fz2 Fz3 Fz4, sensors at
                 * (+-a, +-b) */
                F[0] = raw[0] + raw[1];
                F[1] = raw[2] + raw[3];
                F[2] = raw[4] + raw[5] + raw[6] + raw[7];
                M[0] = ab[1] * (raw[4] + raw[5] - raw[6] - raw[7]);
                M[1] = ab[0] * (raw[5] + raw[6] - raw[4] - raw[7]);
                M[2] = ab[1] * (raw[1] - raw[0]) + ab[0] * (raw[2] - raw[3]);
            } else {
                double v[6];
                if (type == 4) {
                    for (int i = 0; i < 6; i++) {
                        v[i] = 0.0;
                        for (int j = 0; j < 6; j++)
                            v[i] += cal[6 * i + j] * raw[j];
                    }
                } else
                    memcpy(v, raw, sizeof v);
                F[0] = v[0], F[1] = v[1], F[2] = v[2];
                M[0] = v[3] * mscale, M[1] = v[4] * mscale, M[2] = v[5] * mscale;
            }
            double Tz;
            if (!have_cop) {
                /* transport to the surface centre S: M_S = M_O + F x o */
                double Ms[3] = { M[0] + F[1] * o[2] - F[2] * o[1], M[1] + F[2] * o[0] - F[0] * o[2],
                                 M[2] + F[0] * o[1] - F[1] * o[0] };
                /* COP on the surface: the moment about it has no x, y part */
                P[0] = -Ms[1] / F[2];
                P[1] = Ms[0] / F[2];
                Tz = Ms[2] - (P[0] * F[1] - P[1] * F[0]);
            } else
                Tz = M[2] - (P[0] * F[1] - P[1] * F[0]);
            /* To the lab. Plates output the reaction (the force of the plate
             * on the subject) in their own frame: with an AMTI plate (z
             * down) a standing subject gives Fz < 0, i.e. up in the lab. */
            double Fl[3], Pl[3], nl[3];
            for (int i = 0; i < 3; i++) {
                Fl[i] = g.R[3 * i] * F[0] + g.R[3 * i + 1] * F[1] + g.R[3 * i + 2] * F[2];
                Pl[i] = g.t[i] + g.R[3 * i] * P[0] + g.R[3 * i + 1] * P[1];
                nl[i] = g.R[3 * i + 2];
            }
            gait_force_sample *s = &fs[k];
            double fup = Fl[0] * upv[0] + Fl[1] * upv[1] + Fl[2] * upv[2];
            memcpy(s->force, Fl, sizeof Fl);
            if (fabs(fup) >= COP_MIN_FORCE_N && isfinite(Pl[0]) && isfinite(Pl[1]) && isfinite(Pl[2])) {
                memcpy(s->cop, Pl, sizeof Pl);
                s->free_moment = Tz * (nl[0] * upv[0] + nl[1] * upv[1] + nl[2] * upv[2]);
            } else {
                s->cop[0] = s->cop[1] = s->cop[2] = NAN;
                s->free_moment = 0.0;
            }
        }
    }
    return GAIT_OK;
}

static void read_events(const gait_c3d *c, gait_trial *t, double start)
{
    int pt = gait_c3d_find(c, "EVENT", "TIMES");
    int pl = gait_c3d_find(c, "EVENT", "LABELS");
    int pc = gait_c3d_find(c, "EVENT", "CONTEXTS");
    if (pt >= 0 && c->params[pt].type != -1) {
        size_t n = c->params[pt].n_elems / 2;
        double used = param_number(c, "EVENT", "USED", 0);
        if (isfinite(used) && as_count(used) >= 0 && as_count(used) < (double)n)
            n = (size_t)as_count(used);
        for (size_t i = 0; i < n && i < GAIT_TRIAL_MAX_EVENTS; i++) {
            gait_event ev;
            memset(&ev, 0, sizeof ev);
            double mi = gait_c3d_number(c, pt, 2 * i), se = gait_c3d_number(c, pt, 2 * i + 1);
            ev.time_s = 60.0 * mi + se - start;
            char lab[GAIT_LABEL_MAX] = "", ctx[GAIT_LABEL_MAX] = "";
            if (pl >= 0)
                gait_c3d_string(c, pl, i, lab, sizeof lab);
            if (pc >= 0)
                gait_c3d_string(c, pc, i, ctx, sizeof ctx);
            snprintf(ev.label, sizeof ev.label, "%s", lab);
            ev.kind = ieq(lab, "Foot Strike") ? GAIT_EVENT_HEEL_STRIKE
                      : ieq(lab, "Foot Off")  ? GAIT_EVENT_TOE_OFF
                                              : GAIT_EVENT_OTHER;
            ev.side = (ctx[0] == 'L' || ctx[0] == 'l')   ? GAIT_SIDE_LEFT
                      : (ctx[0] == 'R' || ctx[0] == 'r') ? GAIT_SIDE_RIGHT
                                                         : GAIT_SIDE_NONE;
            if (isfinite(ev.time_s))
                gait_trial_add_event(t, &ev, NULL);
        }
    } else if (gait_c3d_i16(c, 298) == C3D_EVENT_KEY) {
        /* header event block: word 150 key, 151 count, 153.. times,
         * 189.. display flags, 199.. 4-char labels */
        int n = gait_c3d_i16(c, 300);
        if (n > C3D_MAX_HEADER_EVENTS)
            n = C3D_MAX_HEADER_EVENTS;
        for (int i = 0; i < n; i++) {
            gait_event ev;
            memset(&ev, 0, sizeof ev);
            ev.time_s = gait_c3d_f32(c, 304 + 4 * (size_t)i) - start;
            copy_name(ev.label, sizeof ev.label, c->buf + 396 + 4 * i, 4);
            if (isfinite(ev.time_s))
                gait_trial_add_event(t, &ev, NULL);
        }
    }
    gait_trial_sort_events(t);
}

static int to_trial(const gait_c3d *c, gait_trial **out, gait_error *err)
{
    const char *name = c->name;
    int rc;
    /* geometry of the data section */
    size_t np = c->hdr_points;
    size_t a_total = c->hdr_analog_total;
    double scale = c->hdr_scale;
    double ps = param_number(c, "POINT", "SCALE", 0);
    if (isfinite(ps) && ps != 0.0)
        scale = ps;
    if (!isfinite(scale) || scale == 0.0)
        return gait_error_set(err, GAIT_EFORMAT, "%s: POINT:SCALE / header scale %g is not usable", name, scale);
    int is_float = scale < 0;
    size_t vsz = is_float ? 4 : 2;
    double rate = param_number(c, "POINT", "RATE", 0);
    if (!(rate > 0) || !isfinite(rate))
        rate = c->hdr_rate;
    if (!(rate > 0) || !isfinite(rate) || rate > 1e6)
        return gait_error_set(err, GAIT_EFORMAT, "%s: frame rate %g (POINT:RATE, header words 11-12) is not usable", name,
                              rate);
    size_t first = c->hdr_first, last = c->hdr_last;
    /* frame numbers beyond 65535 live in TRIAL:ACTUAL_START_FIELD/END_FIELD
     * (two 16-bit words each, low word first) */
    int ps_f = gait_c3d_find(c, "TRIAL", "ACTUAL_START_FIELD");
    int pe_f = gait_c3d_find(c, "TRIAL", "ACTUAL_END_FIELD");
    if (ps_f >= 0 && pe_f >= 0 && c->params[ps_f].n_elems >= 2 && c->params[pe_f].n_elems >= 2 &&
        c->params[ps_f].type == 2 && c->params[pe_f].type == 2 && last == 65535) {
        double s0 = as_count(gait_c3d_number(c, ps_f, 0)) + 65536.0 * as_count(gait_c3d_number(c, ps_f, 1));
        double e0 = as_count(gait_c3d_number(c, pe_f, 0)) + 65536.0 * as_count(gait_c3d_number(c, pe_f, 1));
        if (s0 >= 1 && e0 >= s0 && e0 - s0 < (double)GAIT_TRIAL_MAX_FRAMES) {
            first = (size_t)s0;
            last = (size_t)e0;
        }
    }
    size_t nf = (last >= first && first > 0) ? last - first + 1 : (last >= first ? last - first + 1 : 0);
    if (first == 0 && last == 0)
        nf = 0;
    if (nf > GAIT_TRIAL_MAX_FRAMES)
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu frames exceed the limit of %u", name, nf, GAIT_TRIAL_MAX_FRAMES);
    if (np > GAIT_TRIAL_MAX_POINTS)
        return gait_error_set(err, GAIT_ERANGE, "%s: header word 2: %zu points exceed the limit of %u", name, np,
                              GAIT_TRIAL_MAX_POINTS);
    /* analog layout */
    size_t n_an = 0, spf = 0;
    if (a_total > 0) {
        double au = param_number(c, "ANALOG", "USED", 0);
        if (isfinite(au) && as_count(au) >= 1) {
            if (as_count(au) > GAIT_TRIAL_MAX_ANALOG)
                return gait_error_set(err, GAIT_ERANGE, "%s: ANALOG:USED = %g exceeds the limit of %u", name, au,
                                      GAIT_TRIAL_MAX_ANALOG);
            n_an = (size_t)as_count(au);
            if (a_total % n_an != 0)
                return gait_error_set(err, GAIT_EFORMAT,
                                      "%s: header word 3: %zu analog samples per frame is not a multiple of ANALOG:USED = %zu",
                                      name, a_total, n_an);
            spf = a_total / n_an;
        } else if (c->hdr_analog_per_frame > 0 && a_total % c->hdr_analog_per_frame == 0) {
            spf = c->hdr_analog_per_frame;
            n_an = a_total / spf;
        } else {
            n_an = a_total;
            spf = 1;
        }
        if (n_an > GAIT_TRIAL_MAX_ANALOG || spf > 1000)
            return gait_error_set(err, GAIT_ERANGE, "%s: %zu analog channels x %zu samples per frame exceed the limits",
                                  name, n_an, spf);
    }
    size_t dblock = c->hdr_data_block;
    if (dblock == 0) {
        double d = as_count(param_number(c, "POINT", "DATA_START", 0));
        dblock = (isfinite(d) && d >= 1 && d <= 65535.0 * 65536.0) ? (size_t)d : 0;
    }
    if (dblock == 0)
        return gait_error_set(err, GAIT_EFORMAT, "%s: header word 9: data section at block 0", name);
    size_t doff = (dblock - 1) * C3D_BLOCK;
    size_t fsz = (4 * np + a_total) * vsz;
    if (nf && doff < c->param_off + 4)
        return gait_error_set(err, GAIT_EFORMAT, "%s: header word 9: data block %zu overlaps the parameter section",
                              name, dblock);
    if (nf && (doff > c->len || (fsz && nf > (c->len - doff) / fsz)))
        return gait_error_set(err, GAIT_EFORMAT,
                              "%s: data section: %zu frames of %zu bytes from byte %zu need %zu bytes, the file has %zu",
                              name, nf, fsz, doff, nf * fsz, c->len > doff ? c->len - doff : 0);

    gait_trial *t = NULL;
    if ((rc = gait_trial_create(&t, nf, np, rate, err)))
        return gait_error_prefix(err, "%s: ", name), rc;

    /* labels, kinds, units */
    char u[32];
    param_string(c, "POINT", "UNITS", u, sizeof u);
    double pt_scale = length_scale(u);
    if (pt_scale == 0.0) {
        gait_trial_free(t);
        return gait_error_set(err, GAIT_EUNSUPPORTED, "%s: POINT:UNITS '%s' is not a length unit (mm, cm, m, in)", name,
                              u);
    }
    static const char *const kind_params[] = { "ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS" };
    unsigned char *marker_scale = calloc(np ? np : 1, 1);
    if (!marker_scale) {
        gait_trial_free(t);
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    }
    label_t *labs = NULL, *kl[5] = { NULL };
    size_t nlabs = collect_family(c, "POINT", "LABELS", np, &labs), nk[5];
    for (int k = 0; k < 5; k++)
        nk[k] = collect_family(c, "POINT", kind_params[k], GAIT_TRIAL_MAX_POINTS, &kl[k]);
    for (size_t i = 0; i < np; i++) {
        if (i < nlabs && labs[i][0])
            gait_trial_set_label(t, i, labs[i], NULL);
        marker_scale[i] = 1;
        const char *lab = gait_trial_label(t, i);
        for (int k = 0; k < 5 && marker_scale[i]; k++)
            for (size_t j = 0; j < nk[k]; j++)
                if (kl[k][j][0] && !strcmp(kl[k][j], lab)) {
                    gait_trial_set_point_kind(t, i, (gait_point_kind)(k + 1));
                    marker_scale[i] = 0;
                    break;
                }
    }
    free(labs);
    for (int k = 0; k < 5; k++)
        free(kl[k]);
    if (n_an && (rc = gait_trial_set_analog(t, n_an, spf, err))) {
        free(marker_scale);
        gait_trial_free(t);
        return gait_error_prefix(err, "%s: ", name), rc;
    }
    double gen = param_number(c, "ANALOG", "GEN_SCALE", 0);
    if (!isfinite(gen) || gen == 0.0)
        gen = 1.0;
    char fmt[32];
    param_string(c, "ANALOG", "FORMAT", fmt, sizeof fmt);
    int is_unsigned = ieq(fmt, "UNSIGNED");
    double *an_scale = malloc((n_an ? n_an : 1) * 2 * sizeof(double));
    if (!an_scale) {
        free(marker_scale);
        gait_trial_free(t);
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    }
    double *an_off = an_scale + (n_an ? n_an : 1);
    label_t *alabs = NULL, *aunits = NULL;
    size_t nal = collect_family(c, "ANALOG", "LABELS", n_an, &alabs);
    size_t nau = collect_family(c, "ANALOG", "UNITS", n_an, &aunits);
    for (size_t i = 0; i < n_an; i++) {
        const char *lab = i < nal && alabs[i][0] ? alabs[i] : NULL;
        char un[16] = "";
        if (i < nau)
            snprintf(un, sizeof un, "%.15s", aunits[i]);
        gait_trial_set_analog_label(t, i, lab, un, NULL);
        double s = family_number(c, "ANALOG", "SCALE", i);
        double o = family_number(c, "ANALOG", "OFFSET", i);
        an_scale[i] = isfinite(s) ? s * gen : gen;
        if (!isfinite(o))
            o = 0.0;
        if (is_unsigned && o < 0)
            o += 65536.0; /* an unsigned offset written as int16 */
        an_off[i] = o;
    }
    free(alabs);
    free(aunits);

    /* data */
    double *xyz = gait_trial_xyz(t);
    double *an = gait_trial_analog(t);
    double ascale = fabs(scale);
    for (size_t f = 0; f < nf; f++) {
        size_t base = doff + f * fsz;
        for (size_t p = 0; p < np; p++) {
            size_t o = base + 4 * p * vsz;
            double v[3], res;
            if (is_float) {
                for (int k = 0; k < 3; k++)
                    v[k] = gait_c3d_f32(c, o + 4 * (size_t)k);
                res = gait_c3d_f32(c, o + 12);
            } else {
                for (int k = 0; k < 3; k++)
                    v[k] = gait_c3d_i16(c, o + 2 * (size_t)k) * ascale;
                res = gait_c3d_i16(c, o + 6);
            }
            double *q = xyz + (f * np + p) * 3;
            double ms = marker_scale[p] ? pt_scale : 1.0;
            if (res < 0 || !isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]) || isnan(res))
                q[0] = q[1] = q[2] = NAN;
            else
                for (int k = 0; k < 3; k++)
                    q[k] = v[k] * ms;
        }
        size_t ab = base + 4 * np * vsz;
        for (size_t s = 0; s < spf; s++)
            for (size_t ch = 0; ch < n_an; ch++) {
                size_t o = ab + (s * n_an + ch) * vsz;
                double raw;
                if (is_float)
                    raw = gait_c3d_f32(c, o);
                else
                    raw = is_unsigned ? (double)gait_c3d_u16(c, o) : (double)gait_c3d_i16(c, o);
                an[(f * spf + s) * n_an + ch] = (raw - an_off[ch]) * an_scale[ch];
            }
    }
    free(marker_scale);
    free(an_scale);

    double start = first > 0 ? (double)(first - 1) / rate : 0.0;
    gait_trial_set_start_time(t, start);
    /* up axis: POINT:Y_SCREEN is the screen's vertical */
    char ys[16];
    if (param_string(c, "POINT", "Y_SCREEN", ys, sizeof ys) == 0 && strlen(ys) == 2 && (ys[0] == '+' || ys[0] == '-')) {
        int ax = toupper((unsigned char)ys[1]) - 'X';
        if (ax >= 0 && ax <= 2)
            gait_trial_set_up_axis(t, ax, ys[0] == '-' ? -1 : 1);
    }
    if (n_an && (rc = read_plates(c, t, pt_scale, err))) {
        gait_trial_free(t);
        return rc;
    }
    read_events(c, t, start);
    double mass, height;
    gait_c3d_subject(c, &mass, &height);
    gait_trial_set_subject(t, mass, height);
    gait_trial_measures ms;
    gait_c3d_measures(c, &ms);
    gait_trial_set_measures(t, &ms);
    gait_trial_set_source(t, "c3d");
    gait_trial_set_name(t, gait_io_basename(name));
    *out = t;
    return GAIT_OK;
}

int gait_c3d_read_mem(const void *buf, size_t len, const char *name, gait_trial **out, gait_error *err)
{
    if (!out || (!buf && len))
        return gait_error_set(err, GAIT_EINVAL, "gait_c3d_read_mem: NULL argument");
    gait_c3d c;
    int rc = gait_c3d_parse_view(buf, len, name, &c, err);
    if (rc == 0)
        rc = to_trial(&c, out, err);
    gait_c3d_clear(&c);
    return rc;
}

int gait_c3d_parse(const char *path, gait_c3d **out, gait_error *err)
{
    if (!path || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_c3d_parse: NULL argument");
    unsigned char *buf = NULL;
    size_t len = 0;
    int rc = gait_io_slurp(path, GAIT_IO_MAX_FILE_BYTES, &buf, &len, err);
    if (rc)
        return rc;
    rc = gait_c3d_parse_mem(buf, len, path, out, err);
    free(buf);
    return rc;
}

int gait_c3d_read(const char *path, gait_trial **out, gait_error *err)
{
    if (!path || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_c3d_read: NULL argument");
    unsigned char *buf = NULL;
    size_t len = 0;
    int rc = gait_io_slurp(path, GAIT_IO_MAX_FILE_BYTES, &buf, &len, err);
    if (rc)
        return rc;
    rc = gait_c3d_read_mem(buf, len, path, out, err);
    free(buf);
    return rc;
}
