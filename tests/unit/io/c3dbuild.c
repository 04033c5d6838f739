#include "c3dbuild.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

void cb_init(cb *b, int proc)
{
    memset(b, 0, sizeof *b);
    b->proc = proc;
}

void cb_free(cb *b)
{
    free(b->p);
    b->p = NULL;
}

void cb_bytes(cb *b, const void *d, size_t n)
{
    if (b->n + n > b->cap) {
        size_t cap = b->cap ? b->cap : 1024;
        while (cap < b->n + n)
            cap *= 2;
        b->p = realloc(b->p, cap);
        if (!b->p)
            abort();
        b->cap = cap;
    }
    memcpy(b->p + b->n, d, n);
    b->n += n;
}

void cb_u8(cb *b, int v)
{
    unsigned char c = (unsigned char)v;
    cb_bytes(b, &c, 1);
}

static void enc16(const cb *b, int v, unsigned char c[2])
{
    unsigned u = (unsigned)v & 0xffffu;
    if (b->proc == 86) {
        c[0] = (unsigned char)(u >> 8);
        c[1] = (unsigned char)(u & 0xff);
    } else {
        c[0] = (unsigned char)(u & 0xff);
        c[1] = (unsigned char)(u >> 8);
    }
}

void cb_vax(double v, unsigned char out[4])
{
    float f = (float)(v * 4.0);
    uint32_t u;
    memcpy(&u, &f, 4);
    unsigned char le[4] = { (unsigned char)(u & 0xff), (unsigned char)((u >> 8) & 0xff),
                            (unsigned char)((u >> 16) & 0xff), (unsigned char)(u >> 24) };
    out[0] = le[2];
    out[1] = le[3];
    out[2] = le[0];
    out[3] = le[1];
}

static void enc32(const cb *b, double v, unsigned char c[4])
{
    if (b->proc == 85) {
        cb_vax(v, c);
        return;
    }
    float f = (float)v;
    uint32_t u;
    memcpy(&u, &f, 4);
    if (b->proc == 86) {
        c[0] = (unsigned char)(u >> 24);
        c[1] = (unsigned char)((u >> 16) & 0xff);
        c[2] = (unsigned char)((u >> 8) & 0xff);
        c[3] = (unsigned char)(u & 0xff);
    } else {
        c[0] = (unsigned char)(u & 0xff);
        c[1] = (unsigned char)((u >> 8) & 0xff);
        c[2] = (unsigned char)((u >> 16) & 0xff);
        c[3] = (unsigned char)(u >> 24);
    }
}

void cb_i16(cb *b, int v)
{
    unsigned char c[2];
    enc16(b, v, c);
    cb_bytes(b, c, 2);
}

void cb_f32(cb *b, double v)
{
    unsigned char c[4];
    enc32(b, v, c);
    cb_bytes(b, c, 4);
}

void cb_set_i16(cb *b, size_t off, int v) { enc16(b, v, b->p + off); }
void cb_set_f32(cb *b, size_t off, double v) { enc32(b, v, b->p + off); }

void cb_pad(cb *b)
{
    static const unsigned char z[512] = { 0 };
    if (b->n % 512)
        cb_bytes(b, z, 512 - b->n % 512);
}

void cb_header(cb *b, int points, int analog_total, int first, int last, double scale, int analog_per_frame,
               double rate)
{
    static const unsigned char z[512] = { 0 };
    cb_bytes(b, z, 512);
    b->p[0] = 2;
    b->p[1] = 0x50;
    cb_set_i16(b, 2, points);
    cb_set_i16(b, 4, analog_total);
    cb_set_i16(b, 6, first);
    cb_set_i16(b, 8, last);
    cb_set_i16(b, 10, 10);
    cb_set_f32(b, 12, scale);
    cb_set_i16(b, 18, analog_per_frame);
    cb_set_f32(b, 20, rate);
}

void cb_params_begin(cb *b)
{
    b->param_start = b->n;
    cb_u8(b, 1);
    cb_u8(b, 0x50);
    cb_u8(b, 0);
    cb_u8(b, b->proc);
    b->have_last = 0;
}

static void record(cb *b, const char *name, int id, int locked)
{
    int n = (int)strlen(name);
    if (b->have_last)
        cb_set_i16(b, b->last_next, (int)(b->n - b->last_next));
    cb_u8(b, locked ? -n : n);
    cb_u8(b, id);
    cb_bytes(b, name, (size_t)n);
    b->last_next = b->n;
    b->have_last = 1;
    cb_i16(b, 0);
}

static void desc(cb *b, const char *d)
{
    size_t n = d ? strlen(d) : 0;
    cb_u8(b, (int)n);
    if (n)
        cb_bytes(b, d, n);
}

void cb_group(cb *b, const char *name, int id, int locked, const char *d)
{
    record(b, name, -id, locked);
    desc(b, d);
}

void cb_param(cb *b, const char *name, int gid, int locked, int type, int nd, const int *dims, const void *values,
              const char *d)
{
    record(b, name, gid, locked);
    cb_u8(b, type);
    cb_u8(b, nd);
    size_t ne = 1;
    for (int i = 0; i < nd; i++) {
        cb_u8(b, dims[i]);
        ne *= (size_t)dims[i];
    }
    if (type == -1)
        cb_bytes(b, values, ne);
    else {
        const double *v = values;
        for (size_t i = 0; i < ne; i++) {
            if (type == 1)
                cb_u8(b, (int)v[i]);
            else if (type == 2)
                cb_i16(b, (int)v[i]);
            else
                cb_f32(b, v[i]);
        }
    }
    desc(b, d);
}

int cb_params_end(cb *b)
{
    cb_pad(b);
    b->p[b->param_start + 2] = (unsigned char)((b->n - b->param_start) / 512);
    int block = (int)(b->n / 512) + 1;
    cb_set_i16(b, 16, block);
    return block;
}

void cb_param_i16(cb *b, const char *name, int gid, int v)
{
    double d = v;
    cb_param(b, name, gid, 0, 2, 0, NULL, &d, "");
}

void cb_param_f32(cb *b, const char *name, int gid, double v)
{
    cb_param(b, name, gid, 0, 4, 0, NULL, &v, "");
}

void cb_param_str(cb *b, const char *name, int gid, const char *s)
{
    int dims[1] = { (int)strlen(s) };
    cb_param(b, name, gid, 0, -1, 1, dims, s, "");
}

void cb_param_strs(cb *b, const char *name, int gid, int w, int n, const char *const *s)
{
    char *buf = malloc((size_t)(w * n) + 1);
    if (!buf)
        abort();
    memset(buf, ' ', (size_t)(w * n));
    for (int i = 0; i < n; i++) {
        size_t m = strlen(s[i]);
        memcpy(buf + (size_t)(i * w), s[i], m < (size_t)w ? m : (size_t)w);
    }
    int dims[2] = { w, n };
    cb_param(b, name, gid, 0, -1, 2, dims, buf, "");
    free(buf);
}
