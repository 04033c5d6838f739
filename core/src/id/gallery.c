/* Gallery of templates, open-set identification, fusion over strides
 * (gait/ident.h). */
#include "gait/ident.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/match.h"
#include "idutil.h"

struct gait_gallery {
    size_t stride, n, cap, n_subj, cap_subj;
    float *data;      /* cap x stride, 64-byte aligned */
    int64_t *subject; /* per template */
    uint32_t *slot;   /* per template: index into ids */
    int64_t *ids;     /* per subject slot */
};

int gait_gallery_create(size_t stride, gait_gallery **out, gait_error *err)
{
    if (!out || stride == 0 || stride % GAIT_MATCH_ALIGN_FLOATS || stride > 4096)
        return gait_error_set(err, GAIT_EINVAL, "gait_gallery_create: stride %zu (a multiple of %u "
                              "up to 4096)", stride, GAIT_MATCH_ALIGN_FLOATS);
    gait_gallery *g = calloc(1, sizeof *g);
    if (!g)
        return gait_error_set(err, GAIT_ENOMEM, "gait_gallery_create: out of memory");
    g->stride = stride;
    *out = g;
    return GAIT_OK;
}

void gait_gallery_free(gait_gallery *g)
{
    if (!g)
        return;
    gait_match_free(g->data);
    free(g->subject);
    free(g->slot);
    free(g->ids);
    free(g);
}

static int grow(gait_gallery *g, size_t need, gait_error *err)
{
    if (need <= g->cap)
        return GAIT_OK;
    size_t cap = g->cap ? g->cap * 2 : 64;
    while (cap < need)
        cap *= 2;
    if (cap > (size_t)UINT32_MAX)
        return gait_error_set(err, GAIT_ERANGE, "gallery: more than 2^32 templates");
    float *d = gait_match_alloc(cap * g->stride);
    int64_t *s = malloc(cap * sizeof *s);
    uint32_t *sl = malloc(cap * sizeof *sl);
    int64_t *ids = malloc(cap * sizeof *ids);
    if (!d || !s || !sl || !ids) {
        gait_match_free(d);
        free(s);
        free(sl);
        free(ids);
        return gait_error_set(err, GAIT_ENOMEM, "gallery: out of memory (%zu templates)", cap);
    }
    if (g->n) {
        memcpy(d, g->data, g->n * g->stride * sizeof *d);
        memcpy(s, g->subject, g->n * sizeof *s);
        memcpy(sl, g->slot, g->n * sizeof *sl);
    }
    if (g->n_subj)
        memcpy(ids, g->ids, g->n_subj * sizeof *ids);
    gait_match_free(g->data);
    free(g->subject);
    free(g->slot);
    free(g->ids);
    g->data = d;
    g->subject = s;
    g->slot = sl;
    g->ids = ids;
    g->cap = cap;
    return GAIT_OK;
}

int gait_gallery_add(gait_gallery *g, int64_t subject, const float *tmpl, gait_error *err)
{
    if (!g || !tmpl)
        return gait_error_set(err, GAIT_EINVAL, "gait_gallery_add: NULL argument");
    for (size_t k = 0; k < g->stride; k++)
        if (!isfinite(tmpl[k]))
            return gait_error_set(err, GAIT_ENONFINITE, "gait_gallery_add: template entry %zu is "
                                  "not finite", k);
    int rc = grow(g, g->n + 1, err);
    if (rc)
        return rc;
    size_t s = 0;
    while (s < g->n_subj && g->ids[s] != subject)
        s++;
    if (s == g->n_subj)
        g->ids[g->n_subj++] = subject;
    memcpy(g->data + g->n * g->stride, tmpl, g->stride * sizeof *tmpl);
    g->subject[g->n] = subject;
    g->slot[g->n] = (uint32_t)s;
    g->n++;
    return GAIT_OK;
}

int gait_gallery_reserve(gait_gallery *g, size_t n_templates, gait_error *err)
{
    if (!g)
        return gait_error_set(err, GAIT_EINVAL, "gait_gallery_reserve: NULL gallery");
    return grow(g, n_templates, err);
}

int gait_gallery_remove(gait_gallery *g, int64_t subject, gait_error *err)
{
    if (!g)
        return gait_error_set(err, GAIT_EINVAL, "gait_gallery_remove: NULL gallery");
    size_t s = 0;
    while (s < g->n_subj && g->ids[s] != subject)
        s++;
    if (s == g->n_subj)
        return gait_error_set(err, GAIT_ENOTFOUND, "gallery: no subject %lld", (long long)subject);
    size_t w = 0;
    for (size_t i = 0; i < g->n; i++) {
        if (g->subject[i] == subject)
            continue;
        if (w != i)
            memmove(g->data + w * g->stride, g->data + i * g->stride, g->stride * sizeof *g->data);
        g->subject[w] = g->subject[i];
        g->slot[w] = g->slot[i] > s ? g->slot[i] - 1 : g->slot[i];
        w++;
    }
    g->n = w;
    memmove(g->ids + s, g->ids + s + 1, (g->n_subj - s - 1) * sizeof *g->ids);
    g->n_subj--;
    return GAIT_OK;
}

size_t gait_gallery_n(const gait_gallery *g) { return g ? g->n : 0; }
size_t gait_gallery_n_subjects(const gait_gallery *g) { return g ? g->n_subj : 0; }
size_t gait_gallery_stride(const gait_gallery *g) { return g ? g->stride : 0; }
const float *gait_gallery_data(const gait_gallery *g) { return g ? g->data : NULL; }

int64_t gait_gallery_subject_of(const gait_gallery *g, size_t i)
{
    return (g && i < g->n) ? g->subject[i] : -1;
}

int64_t gait_gallery_subject_id(const gait_gallery *g, size_t s)
{
    return (g && s < g->n_subj) ? g->ids[s] : -1;
}

static const char gal_magic[8] = { 'G', 'A', 'I', 'T', 'G', 'A', 'L', '1' };

static void gal_write(const gait_gallery *g, gait_blob *b)
{
    gait_blob_put(b, gal_magic, 8);
    gait_blob_u32(b, (uint32_t)g->stride);
    gait_blob_u64(b, g->n);
    for (size_t i = 0; i < g->n; i++)
        gait_blob_u64(b, (uint64_t)g->subject[i]);
    for (size_t i = 0; i < g->n * g->stride; i++) {
        uint32_t u;
        memcpy(&u, &g->data[i], 4);
        gait_blob_u32(b, u);
    }
}

int gait_gallery_save(const gait_gallery *g, void *buf, size_t cap, size_t *len, gait_error *err)
{
    if (!g || !len)
        return gait_error_set(err, GAIT_EINVAL, "gait_gallery_save: NULL argument");
    gait_blob c = { .buf = NULL, .ok = 1 };
    gal_write(g, &c);
    size_t need = c.pos + 8;
    if (!buf) {
        *len = need;
        return GAIT_OK;
    }
    if (cap < need)
        return gait_error_set(err, GAIT_ERANGE, "gait_gallery_save: %zu bytes needed, %zu given",
                              need, cap);
    gait_blob b = { .buf = buf, .cap = cap, .ok = 1 };
    gal_write(g, &b);
    gait_blob_u64(&b, gait_fnv1a(buf, b.pos));
    *len = b.pos;
    return GAIT_OK;
}

int gait_gallery_load(const void *buf, size_t len, gait_gallery **out, gait_error *err)
{
    if (!buf || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_gallery_load: NULL argument");
    if (len < 28 || memcmp(buf, gal_magic, 8))
        return gait_error_set(err, GAIT_EFORMAT, "gallery: not a gaitid gallery blob");
    gait_blob ck = { .rbuf = (const unsigned char *)buf + len - 8, .cap = 8, .ok = 1 };
    if (gait_blob_get_u64(&ck) != gait_fnv1a(buf, len - 8))
        return gait_error_set(err, GAIT_EFORMAT, "gallery: checksum mismatch");
    gait_blob b = { .rbuf = buf, .cap = len - 8, .ok = 1 };
    char mg[8];
    gait_blob_get(&b, mg, 8);
    size_t stride = gait_blob_get_u32(&b);
    uint64_t n = gait_blob_get_u64(&b);
    if (!b.ok || stride == 0 || stride % GAIT_MATCH_ALIGN_FLOATS || stride > 4096 ||
        n > (len / (stride * 4 + 8)))
        return gait_error_set(err, GAIT_EFORMAT, "gallery: bad header");
    gait_gallery *g;
    int rc = gait_gallery_create(stride, &g, err);
    if (rc)
        return rc;
    int64_t *subj = malloc((n ? n : 1) * sizeof *subj);
    float *row = gait_match_alloc(stride);
    if (!subj || !row) {
        free(subj);
        gait_match_free(row);
        gait_gallery_free(g);
        return gait_error_set(err, GAIT_ENOMEM, "gallery: out of memory");
    }
    for (size_t i = 0; i < n; i++)
        subj[i] = (int64_t)gait_blob_get_u64(&b);
    for (size_t i = 0; i < n && rc == GAIT_OK; i++) {
        for (size_t k = 0; k < stride; k++) {
            uint32_t u = gait_blob_get_u32(&b);
            memcpy(&row[k], &u, 4);
        }
        if (!b.ok)
            break;
        rc = gait_gallery_add(g, subj[i], row, err);
    }
    free(subj);
    gait_match_free(row);
    if (rc == GAIT_OK && (!b.ok || b.pos != b.cap))
        rc = gait_error_set(err, GAIT_EFORMAT, "gallery: truncated or trailing bytes");
    if (rc) {
        gait_gallery_free(g);
        return rc;
    }
    *out = g;
    return GAIT_OK;
}

/* ---- identification ---- */
struct gait_ident_ws {
    size_t cap_t, cap_s;
    float *d2;       /* per template */
    double *sdist;   /* per subject: best distance */
    float *sf;       /* per subject, float copy for the top-k */
    uint32_t *idx;   /* top-k scratch */
    float *best;
};

int gait_ident_ws_create(size_t cap_templates, size_t cap_subjects, gait_ident_ws **out,
                         gait_error *err)
{
    if (!out || cap_templates == 0 || cap_subjects == 0)
        return gait_error_set(err, GAIT_EINVAL, "gait_ident_ws_create: zero capacity");
    gait_ident_ws *ws = calloc(1, sizeof *ws);
    if (!ws)
        return gait_error_set(err, GAIT_ENOMEM, "gait_ident_ws_create: out of memory");
    ws->cap_t = cap_templates;
    ws->cap_s = cap_subjects;
    ws->d2 = gait_match_alloc(cap_templates);
    ws->sdist = malloc(cap_subjects * sizeof *ws->sdist);
    ws->sf = malloc(cap_subjects * sizeof *ws->sf);
    ws->idx = malloc(cap_subjects * sizeof *ws->idx);
    ws->best = malloc(cap_subjects * sizeof *ws->best);
    if (!ws->d2 || !ws->sdist || !ws->sf || !ws->idx || !ws->best) {
        gait_ident_ws_free(ws);
        return gait_error_set(err, GAIT_ENOMEM, "gait_ident_ws_create: out of memory");
    }
    *out = ws;
    return GAIT_OK;
}

void gait_ident_ws_free(gait_ident_ws *ws)
{
    if (!ws)
        return;
    gait_match_free(ws->d2);
    free(ws->sdist);
    free(ws->sf);
    free(ws->idx);
    free(ws->best);
    free(ws);
}

const double *gait_ident_ws_subject_dist(const gait_ident_ws *ws)
{
    return ws ? ws->sdist : NULL;
}

/* Top-k of per-subject distances sdist (n_subj) into candidates, and the
 * open-set decision on the best. */
static void decide(const gait_idmodel *m, const gait_gallery *g, const double *sdist, float *sf,
                   uint32_t *idx, float *best, size_t k, gait_candidate *out, size_t *n_out,
                   gait_decision *dec)
{
    for (size_t s = 0; s < g->n_subj; s++)
        sf[s] = (float)sdist[s];
    size_t cap = k < g->n_subj ? k : g->n_subj;
    size_t got = gait_match_topk(sf, g->n_subj, cap, idx, best);
    double a, b;
    gait_idmodel_calibration(m, &a, &b);
    for (size_t i = 0; i < got; i++) {
        double d = sdist[idx[i]];
        out[i].subject = g->ids[idx[i]];
        out[i].distance = d;
        out[i].llr = a + b * d;
        out[i].score = 1.0 / (1.0 + exp(-out[i].llr));
    }
    if (n_out)
        *n_out = got;
    if (dec) {
        double thr = gait_idmodel_threshold(m);
        dec->threshold = thr;
        if (got) {
            dec->subject = out[0].subject;
            dec->distance = out[0].distance;
            dec->score = out[0].score;
            dec->accepted = out[0].distance <= thr;
        } else {
            dec->subject = -1;
            dec->distance = INFINITY;
            dec->score = 0.0;
            dec->accepted = 0;
        }
    }
}

int gait_identify(const gait_idmodel *m, const gait_gallery *g, const float *probe, size_t k,
                  gait_ident_ws *ws, gait_candidate *out, size_t *n_out, gait_decision *dec,
                  gait_error *err)
{
    if (!m || !g || !probe || !ws || !out || k == 0)
        return gait_error_set(err, GAIT_EINVAL, "gait_identify: NULL argument or k = 0");
    if (g->stride != gait_idmodel_stride(m))
        return gait_error_set(err, GAIT_EINVAL, "gait_identify: gallery stride %zu, model stride "
                              "%zu", g->stride, gait_idmodel_stride(m));
    if (g->n > ws->cap_t || g->n_subj > ws->cap_s)
        return gait_error_set(err, GAIT_ERANGE, "gait_identify: gallery of %zu templates / %zu "
                              "subjects outgrew the workspace (%zu / %zu)", g->n, g->n_subj,
                              ws->cap_t, ws->cap_s);
    if (g->n == 0)
        return gait_error_set(err, GAIT_ENODATA, "gait_identify: empty gallery");
    gait_match_dist2(g->data, g->n, g->stride, probe, ws->d2);
    /* per subject: d_s = min over its templates of |t - probe| */
    for (size_t s = 0; s < g->n_subj; s++)
        ws->sdist[s] = INFINITY;
    for (size_t i = 0; i < g->n; i++) {
        double d = ws->d2[i];
        if (d < ws->sdist[g->slot[i]])
            ws->sdist[g->slot[i]] = d;
    }
    for (size_t s = 0; s < g->n_subj; s++)
        ws->sdist[s] = sqrt(ws->sdist[s]);
    decide(m, g, ws->sdist, ws->sf, ws->idx, ws->best, k, out, n_out, dec);
    return GAIT_OK;
}

/* ---- fusion ---- */
struct gait_fusion {
    size_t K, cap_s, n_subj, count, pos;
    double *ring; /* K x cap_s per-subject distances */
    double *mean;
    float *sf, *best;
    uint32_t *idx;
};

int gait_fusion_setup(gait_fusion **out, size_t k_strides, size_t cap_subjects, gait_error *err)
{
    if (!out || k_strides == 0 || cap_subjects == 0 || k_strides > 1024)
        return gait_error_set(err, GAIT_EINVAL, "gait_fusion_setup: K %zu (1..1024), %zu subjects",
                              k_strides, cap_subjects);
    gait_fusion *f = calloc(1, sizeof *f);
    if (!f)
        return gait_error_set(err, GAIT_ENOMEM, "gait_fusion_setup: out of memory");
    f->K = k_strides;
    f->cap_s = cap_subjects;
    f->ring = malloc(k_strides * cap_subjects * sizeof *f->ring);
    f->mean = malloc(cap_subjects * sizeof *f->mean);
    f->sf = malloc(cap_subjects * sizeof *f->sf);
    f->best = malloc(cap_subjects * sizeof *f->best);
    f->idx = malloc(cap_subjects * sizeof *f->idx);
    if (!f->ring || !f->mean || !f->sf || !f->best || !f->idx) {
        gait_fusion_cleanup(f);
        return gait_error_set(err, GAIT_ENOMEM, "gait_fusion_setup: out of memory");
    }
    *out = f;
    return GAIT_OK;
}

void gait_fusion_reset(gait_fusion *f)
{
    if (f) {
        f->count = 0;
        f->pos = 0;
        f->n_subj = 0;
    }
}

size_t gait_fusion_count(const gait_fusion *f)
{
    return f ? f->count : 0;
}

int gait_fusion_update(gait_fusion *f, const gait_gallery *g, const gait_ident_ws *ws,
                       gait_error *err)
{
    if (!f || !g || !ws)
        return gait_error_set(err, GAIT_EINVAL, "gait_fusion_update: NULL argument");
    if (g->n_subj > f->cap_s)
        return gait_error_set(err, GAIT_ERANGE, "gait_fusion_update: %zu subjects, capacity %zu",
                              g->n_subj, f->cap_s);
    /* the slots mean other subjects once the gallery changed: start over */
    if (f->count && f->n_subj != g->n_subj)
        gait_fusion_reset(f);
    f->n_subj = g->n_subj;
    memcpy(f->ring + f->pos * f->cap_s, ws->sdist, g->n_subj * sizeof *f->ring);
    f->pos = (f->pos + 1) % f->K;
    if (f->count < f->K)
        f->count++;
    return GAIT_OK;
}

int gait_fusion_solve(gait_fusion *f, const gait_idmodel *m, const gait_gallery *g, size_t k,
                      gait_candidate *out, size_t *n_out, gait_decision *dec, gait_error *err)
{
    if (!f || !m || !g || !out || k == 0)
        return gait_error_set(err, GAIT_EINVAL, "gait_fusion_solve: NULL argument or k = 0");
    if (f->count == 0)
        return gait_error_set(err, GAIT_ESTATE, "gait_fusion_solve: no stride yet");
    if (f->n_subj != g->n_subj)
        return gait_error_set(err, GAIT_ESTATE, "gait_fusion_solve: the gallery changed since the "
                              "last update");
    /* d_s = (1/K') sum over the last K' <= K strides of d_s,stride */
    for (size_t s = 0; s < f->n_subj; s++) {
        double acc = 0.0;
        for (size_t r = 0; r < f->count; r++)
            acc += f->ring[r * f->cap_s + s];
        f->mean[s] = acc / (double)f->count;
    }
    decide(m, g, f->mean, f->sf, f->idx, f->best, k, out, n_out, dec);
    return GAIT_OK;
}

void gait_fusion_cleanup(gait_fusion *f)
{
    if (!f)
        return;
    free(f->ring);
    free(f->mean);
    free(f->sf);
    free(f->best);
    free(f->idx);
    free(f);
}
