/* C3D writer: Intel processor, float storage (layout in gait/c3d.h).
 *
 * Force plates are written as type 2 (Fx Fy Fz Mx My Mz at the plate's
 * surface centre, ORIGIN 0) by inverting the reader's processing:
 *   F_plate = R^-1 F_lab, (Px, Py) = R^-1 (COP - centre),
 *   Mx = Py Fz, My = -Px Fz, Mz = Tz + Px Fy - Py Fx,
 * with R the plate frame from CORNERS (x = c1 - c2, y = c1 - c4) and Tz
 * the free moment about the plate normal, so that reading the file back
 * gives the same force, COP and free moment. Moments are written in N mm
 * (POINT:UNITS mm).
 */
#include "gait/c3d.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <errno.h>
#include <string.h>

#include "io/c3d_internal.h"

typedef struct wbuf {
    unsigned char *p;
    size_t n, cap;
    int oom;
} wbuf;

static void put(wbuf *b, const void *d, size_t n)
{
    if (b->oom)
        return;
    if (b->n + n > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + n)
            cap *= 2;
        unsigned char *q = realloc(b->p, cap);
        if (!q) {
            b->oom = 1;
            return;
        }
        b->p = q;
        b->cap = cap;
    }
    memcpy(b->p + b->n, d, n);
    b->n += n;
}

static void put_u8(wbuf *b, int v)
{
    unsigned char c = (unsigned char)v;
    put(b, &c, 1);
}

static void put_i16(wbuf *b, int v)
{
    unsigned u = (unsigned)v & 0xffffu;
    unsigned char c[2] = { (unsigned char)(u & 0xff), (unsigned char)(u >> 8) };
    put(b, c, 2);
}

static void put_f32(wbuf *b, double v)
{
    float f = (float)v;
    uint32_t u;
    memcpy(&u, &f, 4);
    unsigned char c[4] = { (unsigned char)(u & 0xff), (unsigned char)((u >> 8) & 0xff),
                           (unsigned char)((u >> 16) & 0xff), (unsigned char)(u >> 24) };
    put(b, c, 4);
}

static void set_i16(wbuf *b, size_t off, int v)
{
    if (b->oom || off + 2 > b->n)
        return;
    unsigned u = (unsigned)v & 0xffffu;
    b->p[off] = (unsigned char)(u & 0xff);
    b->p[off + 1] = (unsigned char)(u >> 8);
}

static void set_f32(wbuf *b, size_t off, double v)
{
    if (b->oom || off + 4 > b->n)
        return;
    float f = (float)v;
    uint32_t u;
    memcpy(&u, &f, 4);
    for (int i = 0; i < 4; i++)
        b->p[off + (size_t)i] = (unsigned char)((u >> (8 * i)) & 0xff);
}

static void pad_block(wbuf *b)
{
    static const unsigned char z[C3D_BLOCK] = { 0 };
    size_t r = b->n % C3D_BLOCK;
    if (r)
        put(b, z, C3D_BLOCK - r);
}

/* Parameter records. `last_next` is the offset field of the previous
 * record, patched when the next record starts. */
typedef struct pwriter {
    wbuf *b;
    size_t last_next;
    int have_last;
} pwriter;

static void start_record(pwriter *w, const char *name, int id)
{
    size_t n = strlen(name);
    if (w->have_last)
        set_i16(w->b, w->last_next, (int)(w->b->n - w->last_next));
    put_u8(w->b, (int)n);
    put_u8(w->b, id);
    put(w->b, name, n);
    w->last_next = w->b->n;
    w->have_last = 1;
    put_i16(w->b, 0);
}

static void put_desc(wbuf *b, const char *d)
{
    size_t n = strlen(d);
    if (n > 127)
        n = 127;
    put_u8(b, (int)n);
    put(b, d, n);
}

static void group(pwriter *w, const char *name, int id, const char *desc)
{
    start_record(w, name, -id);
    put_desc(w->b, desc);
}

static void param_head(pwriter *w, const char *name, int id, int type, int nd, const int *dims)
{
    start_record(w, name, id);
    put_u8(w->b, type);
    put_u8(w->b, nd);
    for (int i = 0; i < nd; i++)
        put_u8(w->b, dims[i]);
}

static void p_i16(pwriter *w, const char *name, int id, int v)
{
    param_head(w, name, id, 2, 0, NULL);
    put_i16(w->b, v);
    put_desc(w->b, "");
}

static void p_f32(pwriter *w, const char *name, int id, double v)
{
    param_head(w, name, id, 4, 0, NULL);
    put_f32(w->b, v);
    put_desc(w->b, "");
}

static void p_str(pwriter *w, const char *name, int id, const char *s)
{
    int n = (int)strlen(s);
    if (n > 255)
        n = 255;
    int dims[1] = { n };
    param_head(w, name, id, -1, 1, dims);
    put(w->b, s, (size_t)n);
    put_desc(w->b, "");
}

/* A family NAME, NAME2, ... of string arrays of width `width`, at most 255
 * strings each (a dimension is one byte). */
typedef const char *(*str_at)(const void *ctx, size_t i, char *tmp, size_t cap);

static void p_strs(pwriter *w, const char *name, int id, int width, size_t n, str_at get, const void *ctx)
{
    size_t done = 0;
    int part = 1;
    do {
        size_t k = n - done > 255 ? 255 : n - done;
        char nm[40];
        if (part == 1)
            snprintf(nm, sizeof nm, "%s", name);
        else
            snprintf(nm, sizeof nm, "%s%d", name, part);
        int dims[2] = { width, (int)k };
        param_head(w, nm, id, -1, 2, dims);
        for (size_t i = 0; i < k; i++) {
            char s[256];
            memset(s, ' ', sizeof s);
            char tmp[64];
            const char *v = get(ctx, done + i, tmp, sizeof tmp);
            size_t m = v ? strlen(v) : 0;
            if (m > (size_t)width)
                m = (size_t)width;
            if (m)
                memcpy(s, v, m);
            put(w->b, s, (size_t)width);
        }
        put_desc(w->b, "");
        done += k;
        part++;
    } while (done < n);
}

/* n copies of one value as a float (elem 4) or int16 (elem 2) parameter,
 * split into NAME, NAME2, ... of at most 255 values (the C3D dimension cap). */
static void p_filled(pwriter *w, const char *name, int id, size_t n, int elem, double v)
{
    size_t done = 0;
    int part = 1;
    do {
        size_t k = n - done > 255 ? 255 : n - done;
        char nm[40];
        if (part == 1)
            snprintf(nm, sizeof nm, "%s", name);
        else
            snprintf(nm, sizeof nm, "%s%d", name, part);
        int dims[1] = { (int)k };
        param_head(w, nm, id, elem, 1, dims);
        for (size_t i = 0; i < k; i++) {
            if (elem == 4)
                put_f32(w->b, v);
            else
                put_i16(w->b, (int)v);
        }
        put_desc(w->b, "");
        done += k;
        part++;
    } while (done < n);
}

static void p_floats(pwriter *w, const char *name, int id, size_t n, double v)
{
    p_filled(w, name, id, n, 4, v);
}

static void p_int16s(pwriter *w, const char *name, int id, size_t n, int v)
{
    p_filled(w, name, id, n, 2, v);
}

/* ---- string sources ---- */

typedef struct lab_ctx {
    const gait_trial *t;
    size_t n_an;
    size_t n_plates;
    int kind; /* for point-kind lists */
    const size_t *idx;
} lab_ctx;

static const char *point_label(const void *ctx, size_t i, char *tmp, size_t cap)
{
    (void)tmp;
    (void)cap;
    const lab_ctx *c = ctx;
    return gait_trial_label(c->t, i);
}

static const char *kind_label(const void *ctx, size_t i, char *tmp, size_t cap)
{
    (void)tmp;
    (void)cap;
    const lab_ctx *c = ctx;
    return gait_trial_label(c->t, c->idx[i]);
}

static const char *plate_channel_names[6] = { "Fx", "Fy", "Fz", "Mx", "My", "Mz" };

static const char *analog_label(const void *ctx, size_t i, char *tmp, size_t cap)
{
    const lab_ctx *c = ctx;
    if (i < c->n_an)
        return gait_trial_analog_label(c->t, i);
    size_t k = i - c->n_an;
    snprintf(tmp, cap, "%s%zu", plate_channel_names[k % 6], k / 6 + 1);
    return tmp;
}

static const char *analog_unit(const void *ctx, size_t i, char *tmp, size_t cap)
{
    (void)tmp;
    (void)cap;
    const lab_ctx *c = ctx;
    if (i < c->n_an)
        return gait_trial_analog_unit(c->t, i);
    return (i - c->n_an) % 6 < 3 ? "N" : "Nmm";
}

static const char *event_label(const void *ctx, size_t i, char *tmp, size_t cap)
{
    (void)tmp;
    (void)cap;
    const lab_ctx *c = ctx;
    return gait_trial_event(c->t, i)->label;
}

static const char *event_context(const void *ctx, size_t i, char *tmp, size_t cap)
{
    (void)tmp;
    (void)cap;
    const lab_ctx *c = ctx;
    gait_side s = gait_trial_event(c->t, i)->side;
    return s == GAIT_SIDE_LEFT ? "Left" : s == GAIT_SIDE_RIGHT ? "Right" : "General";
}

/* ---- plate geometry (gait_plate_frame, as the reader) ---- */

/* Inverse of a 3x3 (row-major); the plate frame from measured corners is
 * not exactly orthogonal, so its transpose is not its inverse. */
static int inv3(const double A[9], double B[9])
{
    double d = A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6]) +
               A[2] * (A[3] * A[7] - A[4] * A[6]);
    if (!(fabs(d) > 1e-9))
        return -1;
    B[0] = (A[4] * A[8] - A[5] * A[7]) / d;
    B[1] = (A[2] * A[7] - A[1] * A[8]) / d;
    B[2] = (A[1] * A[5] - A[2] * A[4]) / d;
    B[3] = (A[5] * A[6] - A[3] * A[8]) / d;
    B[4] = (A[0] * A[8] - A[2] * A[6]) / d;
    B[5] = (A[2] * A[3] - A[0] * A[5]) / d;
    B[6] = (A[3] * A[7] - A[4] * A[6]) / d;
    B[7] = (A[1] * A[6] - A[0] * A[7]) / d;
    B[8] = (A[0] * A[4] - A[1] * A[3]) / d;
    return 0;
}

/* Corners for a plate that has none (forces from a MOT file): a 0.6 x 0.4 m
 * horizontal plate centred on the mean COP, plate z down as on AMTI plates. */
static void default_corners(const gait_trial *t, size_t p, int up, double cn[12])
{
    const gait_force_sample *s = gait_trial_plate_const(t, p);
    double c[3] = { 0, 0, 0 };
    size_t n = 0;
    for (size_t k = 0; k < gait_trial_plate_samples(t); k++)
        if (isfinite(s[k].cop[0]) && isfinite(s[k].cop[1]) && isfinite(s[k].cop[2])) {
            for (int i = 0; i < 3; i++)
                c[i] += s[k].cop[i];
            n++;
        }
    if (n)
        for (int i = 0; i < 3; i++)
            c[i] /= (double)n;
    int a = (up + 1) % 3, b = (up + 2) % 3; /* horizontal axes */
    static const double sx[4] = { 1, -1, -1, 1 }, sy[4] = { -1, -1, 1, 1 };
    for (int k = 0; k < 4; k++) {
        cn[3 * k + a] = c[a] + 0.3 * sx[k];
        cn[3 * k + b] = c[b] + 0.2 * sy[k];
        cn[3 * k + up] = c[up];
    }
}

int gait_c3d_write_mem(const gait_trial *t, unsigned char **out, size_t *out_len, gait_error *err)
{
    if (!t || !out || !out_len)
        return gait_error_set(err, GAIT_EINVAL, "gait_c3d_write_mem: NULL argument");
    size_t nf = gait_trial_n_frames(t), np = gait_trial_n_points(t);
    size_t n_an = gait_trial_n_analog(t), spf = gait_trial_analog_per_frame(t);
    size_t n_pl = gait_trial_n_plates(t);
    double rate = gait_trial_rate(t);
    const char *nm = gait_trial_name(t)[0] ? gait_trial_name(t) : "trial";
    if (nf > 65535)
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu frames: the C3D writer stops at 65535", nm, nf);
    if (np > 65535)
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu points", nm, np);
    size_t spf_pl = 0;
    if (n_pl) {
        double r = gait_trial_plate_rate(t) / rate;
        spf_pl = (size_t)llround(r);
        if (spf_pl == 0 || fabs(r - (double)spf_pl) > 1e-6 * r || gait_trial_plate_samples(t) != nf * spf_pl)
            return gait_error_set(err, GAIT_EUNSUPPORTED,
                                  "%s: force plates at %g Hz with %zu samples do not fit %zu frames at %g Hz", nm,
                                  gait_trial_plate_rate(t), gait_trial_plate_samples(t), nf, rate);
        if (n_an && spf != spf_pl)
            return gait_error_set(err, GAIT_EUNSUPPORTED, "%s: plates at %zu and analog at %zu samples per frame", nm,
                                  spf_pl, spf);
        spf = spf_pl;
    }
    size_t n_ch = n_an + 6 * n_pl;
    if (n_ch == 0)
        spf = 0;
    size_t a_total = n_ch * spf;
    if (a_total > 65535)
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu analog samples per frame", nm, a_total);
    int sign = 1;
    int up = gait_trial_up_axis(t, &sign);
    int up_known = up >= 0;
    if (!up_known) {
        up = 2;
        sign = 1;
    }
    double upv[3] = { 0, 0, 0 };
    upv[up] = sign;

    /* plate geometry (mm corners), checked before anything is written */
    double *geo = calloc(n_pl ? n_pl : 1, 33 * sizeof(double)); /* 12 corners, R, t, R^-1 */
    if (!geo)
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", nm);
    for (size_t p = 0; p < n_pl; p++) {
        double *cn = geo + 33 * p, *R = cn + 12, *tc = cn + 21, *Ri = cn + 24;
        const double *c0 = gait_trial_plate_corners_const(t, p);
        int ok = 1;
        for (int k = 0; k < 12; k++)
            ok &= isfinite(c0[k]);
        if (ok)
            memcpy(cn, c0, 12 * sizeof(double));
        else
            default_corners(t, p, up, cn);
        if (gait_plate_frame(cn, R, tc) != GAIT_OK || inv3(R, Ri) != 0 || fabs(R[2] * upv[0] + R[5] * upv[1] + R[8] * upv[2]) < 0.5) {
            free(geo);
            return gait_error_set(err, GAIT_EUNSUPPORTED, "%s: plate %zu: corners do not make a horizontal plate", nm,
                                  p + 1);
        }
    }

    wbuf b = { NULL, 0, 0, 0 };
    /* one allocation for the whole file in the common case: header, a
     * generous parameter estimate, data */
    {
        size_t est = C3D_BLOCK * 2 + (np + n_ch + gait_trial_n_events(t) + 64) * 96 + nf * (4 * np + a_total) * 4 + C3D_BLOCK;
        b.p = malloc(est);
        if (b.p)
            b.cap = est;
    }
    /* header block (data start patched below) */
    unsigned char hdr[C3D_BLOCK];
    memset(hdr, 0, sizeof hdr);
    put(&b, hdr, sizeof hdr);
    const double scale = -0.1; /* float storage; residual unit 0.1 mm */
    double f0 = gait_trial_start_time(t) * rate;
    long first = (isfinite(f0) && fabs(f0) < 1e6) ? llround(f0) + 1 : 1;
    if (first < 1 || first + (long)nf - 1 > 65535)
        first = 1;
    if (b.oom) { /* the header did not fit: nothing to patch (scan-build: geo leaked) */
        free(geo);
        free(b.p);
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", nm);
    }
    b.p[0] = 2;
    b.p[1] = C3D_KEY;
    set_i16(&b, 2, (int)np);
    set_i16(&b, 4, (int)a_total);
    set_i16(&b, 6, (int)first);
    set_i16(&b, 8, (int)(first + (long)nf - 1));
    set_i16(&b, 10, 10);
    set_f32(&b, 12, scale);
    set_i16(&b, 18, (int)spf);
    set_f32(&b, 20, rate);
    size_t n_ev = gait_trial_n_events(t);
    if (n_ev > 255)
        n_ev = 255; /* EVENT dims are one byte */
    set_i16(&b, 298, C3D_EVENT_KEY);
    size_t n_hev = n_ev < C3D_MAX_HEADER_EVENTS ? n_ev : C3D_MAX_HEADER_EVENTS;
    set_i16(&b, 300, (int)n_hev);
    double start = (double)(first - 1) / rate;
    for (size_t i = 0; i < n_hev; i++) {
        const gait_event *ev = gait_trial_event(t, i);
        set_f32(&b, 304 + 4 * i, ev->time_s + start);
        b.p[376 + i] = 0; /* displayed */
        for (size_t k = 0; k < 4; k++)
            b.p[396 + 4 * i + k] = (unsigned char)(k < strlen(ev->label) ? ev->label[k] : ' ');
    }

    /* parameter section */
    size_t psec = b.n;
    put_u8(&b, 1);
    put_u8(&b, C3D_KEY);
    put_u8(&b, 0); /* block count, patched */
    put_u8(&b, GAIT_C3D_INTEL);
    pwriter w = { &b, 0, 0 };
    lab_ctx lc = { t, n_an, n_pl, 0, NULL };

    group(&w, "POINT", 1, "3-D point parameters");
    p_i16(&w, "USED", 1, (int)np);
    p_f32(&w, "SCALE", 1, scale);
    p_f32(&w, "RATE", 1, rate);
    size_t data_start_field = 0;
    param_head(&w, "DATA_START", 1, 2, 0, NULL);
    data_start_field = b.n;
    put_i16(&b, 0);
    put_desc(&b, "");
    p_i16(&w, "FRAMES", 1, (int)nf);
    p_str(&w, "UNITS", 1, "mm");
    p_strs(&w, "LABELS", 1, 32, np, point_label, &lc);
    if (up_known) {
        char ys[3] = { sign < 0 ? '-' : '+', (char)('X' + up), 0 };
        char xs[3] = { '+', (char)('X' + (up == 0 ? 1 : 0)), 0 };
        p_str(&w, "X_SCREEN", 1, xs);
        p_str(&w, "Y_SCREEN", 1, ys);
    }
    static const char *const kind_names[] = { "ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS" };
    size_t *idx = malloc((np ? np : 1) * sizeof *idx);
    if (!idx) {
        free(geo);
        free(b.p);
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", nm);
    }
    for (int k = 0; k < 5; k++) {
        size_t m = 0;
        for (size_t i = 0; i < np; i++)
            if ((int)gait_trial_point_kind(t, i) == k + 1)
                idx[m++] = i;
        if (m) {
            lc.idx = idx;
            p_strs(&w, kind_names[k], 1, 32, m, kind_label, &lc);
        }
    }
    free(idx);

    group(&w, "ANALOG", 2, "analog channels");
    p_i16(&w, "USED", 2, (int)n_ch);
    p_f32(&w, "RATE", 2, rate * (double)spf);
    p_f32(&w, "GEN_SCALE", 2, 1.0);
    if (n_ch) {
        p_floats(&w, "SCALE", 2, n_ch, 1.0);
        p_int16s(&w, "OFFSET", 2, n_ch, 0);
        p_strs(&w, "LABELS", 2, 32, n_ch, analog_label, &lc);
        p_strs(&w, "UNITS", 2, 16, n_ch, analog_unit, &lc);
    }
    p_str(&w, "FORMAT", 2, "SIGNED");

    if (n_pl) {
        group(&w, "FORCE_PLATFORM", 3, "force plates");
        p_i16(&w, "USED", 3, (int)n_pl);
        int d1[1] = { (int)n_pl };
        param_head(&w, "TYPE", 3, 2, 1, d1);
        for (size_t p = 0; p < n_pl; p++)
            put_i16(&b, 2);
        put_desc(&b, "");
        int dz[1] = { 2 };
        param_head(&w, "ZERO", 3, 2, 1, dz);
        put_i16(&b, 0);
        put_i16(&b, 0);
        put_desc(&b, "");
        int dc[3] = { 3, 4, (int)n_pl };
        param_head(&w, "CORNERS", 3, 4, 3, dc);
        for (size_t p = 0; p < n_pl; p++)
            for (int k = 0; k < 12; k++)
                put_f32(&b, geo[33 * p + (size_t)k] * 1000.0);
        put_desc(&b, "");
        int dor[2] = { 3, (int)n_pl };
        param_head(&w, "ORIGIN", 3, 4, 2, dor);
        for (size_t p = 0; p < 3 * n_pl; p++)
            put_f32(&b, 0.0);
        put_desc(&b, "");
        int dch[2] = { 6, (int)n_pl };
        param_head(&w, "CHANNEL", 3, 2, 2, dch);
        for (size_t p = 0; p < n_pl; p++)
            for (int k = 0; k < 6; k++)
                put_i16(&b, (int)(n_an + 6 * p + (size_t)k + 1));
        put_desc(&b, "");
    }

    if (n_ev) {
        group(&w, "EVENT", 4, "events");
        p_i16(&w, "USED", 4, (int)n_ev);
        p_strs(&w, "LABELS", 4, 32, n_ev, event_label, &lc);
        p_strs(&w, "CONTEXTS", 4, 16, n_ev, event_context, &lc);
        int dt[2] = { 2, (int)n_ev };
        param_head(&w, "TIMES", 4, 4, 2, dt);
        for (size_t i = 0; i < n_ev; i++) {
            double tt = gait_trial_event(t, i)->time_s + start;
            double mi = floor(tt / 60.0);
            put_f32(&b, mi);
            put_f32(&b, tt - 60.0 * mi);
        }
        put_desc(&b, "");
    }
    double sub_mass, sub_height;
    gait_trial_subject(t, &sub_mass, &sub_height);
    gait_trial_measures sm;
    gait_trial_measures_get(t, &sm);
    static const char *const ms_name[7] = {"LLegLength",  "RLegLength",  "LKneeWidth",
                                           "RKneeWidth",  "LAnkleWidth", "RAnkleWidth",
                                           "MarkerDiameter"};
    const double ms_val[7] = {sm.leg_length_m[0],  sm.leg_length_m[1],  sm.knee_width_m[0],
                              sm.knee_width_m[1],  sm.ankle_width_m[0], sm.ankle_width_m[1],
                              sm.marker_diameter_m};
    int any_ms = 0;
    for (int q = 0; q < 7; q++)
        any_ms |= isfinite(ms_val[q]);
    if (isfinite(sub_mass) || isfinite(sub_height) || any_ms) {
        /* as Plug-in Gait stores the walker: kg and mm */
        group(&w, "PROCESSING", 5, "subject measurements");
        if (isfinite(sub_mass))
            p_f32(&w, "Bodymass", 5, sub_mass);
        if (isfinite(sub_height))
            p_f32(&w, "Height", 5, 1000.0 * sub_height);
        for (int q = 0; q < 7; q++)
            if (isfinite(ms_val[q]))
                p_f32(&w, ms_name[q], 5, 1000.0 * ms_val[q]);
    }
    /* the last record: its offset stays 0 (end of the records) */
    pad_block(&b);
    size_t pblocks = (b.n - psec) / C3D_BLOCK;
    if (pblocks > 255) {
        free(geo);
        free(b.p);
        return gait_error_set(err, GAIT_ERANGE, "%s: parameter section of %zu blocks (limit 255)", nm, pblocks);
    }
    if (!b.oom)
        b.p[psec + 2] = (unsigned char)pblocks;
    size_t dblock = b.n / C3D_BLOCK + 1;
    if (dblock > 65535) {
        free(geo);
        free(b.p);
        return gait_error_set(err, GAIT_ERANGE, "%s: data block %zu", nm, dblock);
    }
    set_i16(&b, 16, (int)dblock);
    set_i16(&b, data_start_field, (int)dblock);

    /* data */
    const double *xyz = gait_trial_xyz_const(t);
    const double *an = gait_trial_analog_const(t);
    double ms = 1000.0;
    for (size_t f = 0; f < nf && !b.oom; f++) {
        for (size_t p = 0; p < np; p++) {
            const double *q = xyz + (f * np + p) * 3;
            double s = gait_trial_point_kind(t, p) == GAIT_POINT_MARKER ? ms : 1.0;
            if (isfinite(q[0]) && isfinite(q[1]) && isfinite(q[2])) {
                put_f32(&b, q[0] * s);
                put_f32(&b, q[1] * s);
                put_f32(&b, q[2] * s);
                put_f32(&b, 0.0);
            } else {
                put_f32(&b, 0.0);
                put_f32(&b, 0.0);
                put_f32(&b, 0.0);
                put_f32(&b, -1.0);
            }
        }
        for (size_t s = 0; s < spf; s++) {
            size_t k = f * spf + s;
            for (size_t c = 0; c < n_an; c++)
                put_f32(&b, an[k * n_an + c]);
            for (size_t p = 0; p < n_pl; p++) {
                const gait_force_sample *fs = gait_trial_plate_const(t, p) + k;
                const double *R = geo + 33 * p + 12, *tc = geo + 33 * p + 21, *Ri = geo + 33 * p + 24;
                double F[3], d[3], P[2] = { 0, 0 }, Tz = 0.0;
                for (int i = 0; i < 3; i++) {
                    F[i] = Ri[3 * i] * fs->force[0] + Ri[3 * i + 1] * fs->force[1] + Ri[3 * i + 2] * fs->force[2];
                    d[i] = fs->cop[i] - tc[i];
                }
                if (isfinite(d[0]) && isfinite(d[1]) && isfinite(d[2])) {
                    P[0] = Ri[0] * d[0] + Ri[1] * d[1] + Ri[2] * d[2];
                    P[1] = Ri[3] * d[0] + Ri[4] * d[1] + Ri[5] * d[2];
                    double nu = R[2] * upv[0] + R[5] * upv[1] + R[8] * upv[2];
                    Tz = fs->free_moment / (nu > 0 ? 1.0 : -1.0);
                }
                double Mx = P[1] * F[2], My = -P[0] * F[2], Mz = Tz + P[0] * F[1] - P[1] * F[0];
                put_f32(&b, F[0]);
                put_f32(&b, F[1]);
                put_f32(&b, F[2]);
                put_f32(&b, Mx * 1000.0);
                put_f32(&b, My * 1000.0);
                put_f32(&b, Mz * 1000.0);
            }
        }
    }
    pad_block(&b);
    free(geo);
    if (b.oom) {
        free(b.p);
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory writing the C3D", nm);
    }
    *out = b.p;
    *out_len = b.n;
    return GAIT_OK;
}

int gait_c3d_write(const char *path, const gait_trial *t, gait_error *err)
{
    if (!path || !t)
        return gait_error_set(err, GAIT_EINVAL, "gait_c3d_write: NULL argument");
    unsigned char *buf = NULL;
    size_t len = 0;
    int rc = gait_c3d_write_mem(t, &buf, &len, err);
    if (rc)
        return rc;
    FILE *f = fopen(path, "wb");
    if (!f) {
        free(buf);
        return gait_error_set(err, gait_errno_code(errno), "%s: cannot create: %s", path,
                              strerror(errno));
    }
    size_t wr = fwrite(buf, 1, len, f);
    int bad = ferror(f);
    if (fclose(f) != 0)
        bad = 1;
    free(buf);
    if (wr != len || bad)
        return gait_error_set(err, GAIT_EIO, "%s: write failed (%zu of %zu bytes)", path, wr, len);
    return GAIT_OK;
}
