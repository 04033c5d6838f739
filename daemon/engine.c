#include "engine.h"

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <errno.h>
#include <fcntl.h>
#include <time.h>
#include <unistd.h>

#include "gait/deviation.h"
#include "gait/error.h"
#include "gait/ident.h"
#include "gait/normative.h"
#include "gait_wire.h"
#include "validate.h"

#define TEMPLATE_MAGIC 0x31475347u /* "GSG1" little-endian */

struct gd_engine {
    pthread_rwlock_t lock;
    double target_fmr;
    /* under lock */
    gait_idmodel *model;
    gait_gallery *gallery;
    char (*slot_ids)[64]; /* subject_id by gallery subject label (store rowid) */
    int64_t *slot_rowid;
    uint64_t *slot_ver;   /* changes when the subject's templates do */
    size_t n_slots;
    /* hash indexes of the slots by subject_id and by rowid (slot + 1, 0
     * empty; open addressing, ix_cap a power of 2): the first ix_n slots
     * are in them, any later ones (an index that could not grow) are
     * looked up linearly */
    uint32_t *ix_id, *ix_row;
    size_t ix_cap, ix_n;
    uint32_t n_subjects, n_templates;
    atomic_size_t bad_templates;
    atomic_ullong generation;
    /* Subjects removed (gd_engine_remove) while a retraining may hold
     * templates loaded before: each removal's row id with its sequence
     * number (removals, counted under the write lock). A retraining that
     * loaded at sequence q drops, when it installs, the subjects removed
     * after q; tombstones at or below the last installed load are no
     * longer needed. tomb_lost: the last removal whose tombstone could not
     * be kept (out of memory): a retraining loaded before it is not
     * installed at all. */
    atomic_ullong removals;
    int64_t *tomb_row;
    uint64_t *tomb_seq;
    size_t n_tomb, cap_tomb;
    uint64_t tomb_lost, installed_seq;
    const atomic_int *cancel; /* set: a retraining in progress gives up */
    gait_devmodel *dev; /* const once built: GPS and band z */
    gait_devmodel *gdi; /* const once built: the GDI-scale index (gait_devmodel_gdi_from_normative) */
    gait_devmodel *tilt; /* const once built: the pelvic tilt's GPS and band z (NULL when the
                            reference has none); not part of the overall GPS or the index */
};

static atomic_size_t fusion_strides = 4;

size_t gd_engine_fusion_strides(void)
{
    return atomic_load(&fusion_strides);
}

void gd_engine_set_fusion_strides(size_t k)
{
    atomic_store(&fusion_strides, k ? k : 1);
}

/* splitmix64: the subjects' template versions (an order-free hash) */
static uint64_t sm64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

int gd_engine_create(gd_engine **out, const gd_engine_config *cfg, char *msg, size_t cap)
{
    *out = NULL;
    gd_engine *e = calloc(1, sizeof *e);
    if (!e) {
        snprintf(msg, cap, "out of memory");
        return GAIT_ENOMEM;
    }
    pthread_rwlock_init(&e->lock, NULL);
    e->target_fmr = cfg->target_fmr;
    atomic_init(&e->generation, 1);
    atomic_init(&e->bad_templates, 0);
    if (cfg->normative_file && cfg->normative_file[0]) {
        gait_error err;
        gait_error_clear(&err);
        gait_normative ref;
        int rc = gait_normative_load_schwartz(cfg->normative_file,
                                              cfg->normative_speed ? cfg->normative_speed : "Free",
                                              &ref, &err);
        gait_devmodel_config dc;
        gait_devmodel_config_default(&dc);
        dc.joints = (1u << GAIT_DEV_HIP) | (1u << GAIT_DEV_KNEE) | (1u << GAIT_DEV_ANKLE);
        if (!rc)
            rc = gait_devmodel_from_normative(&dc, &ref, &e->dev, &err);
        if (!rc)
            rc = gait_devmodel_gdi_from_normative(&dc, &ref, &e->gdi, &err);
        /* the pelvic tilt of strides whose pelvis markers measure it (a
         * lower-body marker set), scored apart: the overall score and the
         * index stay those of the joints every stride has */
        if (!rc && (ref.joints & (1u << GAIT_DEV_PELVIS))) {
            dc.joints = 1u << GAIT_DEV_PELVIS;
            rc = gait_devmodel_from_normative(&dc, &ref, &e->tilt, &err);
        }
        if (rc) {
            snprintf(msg, cap, "normative reference: %s", err.msg);
            gd_engine_free(e);
            return rc;
        }
    }
    *out = e;
    return 0;
}

/* FNV-1a of a subject id, and a 64-bit mix of a row id */
static uint64_t hash_id(const char *id)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    for (const unsigned char *p = (const unsigned char *) id; *p; p++)
        h = (h ^ *p) * 0x100000001b3ULL;
    return h;
}

static uint64_t hash_row(int64_t rowid)
{
    uint64_t z = (uint64_t) rowid * 0x9e3779b97f4a7c15ULL;
    return z ^ (z >> 29);
}

static void index_put(uint32_t *ix, size_t cap, uint64_t h, size_t slot)
{
    size_t m = cap - 1, i = (size_t) h & m;
    while (ix[i])
        i = (i + 1) & m;
    ix[i] = (uint32_t) slot + 1;
}

/* Index the slots not yet indexed (after slots were appended, or all of
 * them after index_clear; under the write lock). Load at most 1/2; grown
 * by doubling, so that enrolling subjects one by one rebuilds it O(log n)
 * times. Out of memory keeps the old index: the slots beyond it are found
 * linearly. Hand-written (a few lines) rather than a library: lookups run
 * on the result path, under the engine's read lock, and allocate nothing. */
static void index_slots(gd_engine *e)
{
    size_t cap = e->ix_cap;
    if (cap < 2 * e->n_slots || !e->ix_id) {
        cap = 64;
        while (cap < 2 * e->n_slots)
            cap *= 2;
        uint32_t *a = calloc(cap, sizeof *a), *b = calloc(cap, sizeof *b);
        if (!a || !b || e->n_slots > UINT32_MAX - 1) {
            free(a);
            free(b);
            return;
        }
        free(e->ix_id);
        free(e->ix_row);
        e->ix_id = a;
        e->ix_row = b;
        e->ix_cap = cap;
        e->ix_n = 0;
    }
    for (size_t k = e->ix_n; k < e->n_slots; k++) {
        index_put(e->ix_id, cap, hash_id(e->slot_ids[k]), k);
        index_put(e->ix_row, cap, hash_row(e->slot_rowid[k]), k);
    }
    e->ix_n = e->n_slots;
}

static void index_clear(gd_engine *e)
{
    if (e->ix_id) {
        memset(e->ix_id, 0, e->ix_cap * sizeof *e->ix_id);
        memset(e->ix_row, 0, e->ix_cap * sizeof *e->ix_row);
    }
    e->ix_n = 0;
}

/* The slot of a subject id / row id, or n_slots (under a lock). */
static size_t slot_of_id(const gd_engine *e, const char *id)
{
    if (e->ix_n) {
        size_t m = e->ix_cap - 1;
        for (size_t i = (size_t) hash_id(id) & m; e->ix_id[i]; i = (i + 1) & m)
            if (!strcmp(e->slot_ids[e->ix_id[i] - 1], id))
                return e->ix_id[i] - 1;
    }
    for (size_t k = e->ix_n; k < e->n_slots; k++)
        if (!strcmp(e->slot_ids[k], id))
            return k;
    return e->n_slots;
}

static size_t slot_of_row(const gd_engine *e, int64_t rowid)
{
    if (e->ix_n) {
        size_t m = e->ix_cap - 1;
        for (size_t i = (size_t) hash_row(rowid) & m; e->ix_row[i]; i = (i + 1) & m)
            if (e->slot_rowid[e->ix_row[i] - 1] == rowid)
                return e->ix_row[i] - 1;
    }
    for (size_t k = e->ix_n; k < e->n_slots; k++)
        if (e->slot_rowid[k] == rowid)
            return k;
    return e->n_slots;
}

static void drop_space(gd_engine *e)
{
    gait_idmodel_free(e->model);
    gait_gallery_free(e->gallery);
    free(e->slot_ids);
    free(e->slot_rowid);
    free(e->slot_ver);
    e->model = NULL;
    e->gallery = NULL;
    e->slot_ids = NULL;
    e->slot_rowid = NULL;
    e->slot_ver = NULL;
    e->n_slots = 0;
    index_clear(e);
}

void gd_engine_free(gd_engine *e)
{
    if (!e)
        return;
    drop_space(e);
    free(e->ix_id);
    free(e->ix_row);
    free(e->tomb_row);
    free(e->tomb_seq);
    gait_devmodel_free(e->dev);
    gait_devmodel_free(e->gdi);
    gait_devmodel_free(e->tilt);
    pthread_rwlock_destroy(&e->lock);
    free(e);
}

size_t gd_template_size(void)
{
    return 8 + GAIT_SIG_DIM * sizeof(double);
}

void gd_template_encode(const double *raw, unsigned char *out)
{
    uint32_t h[2] = { TEMPLATE_MAGIC, GAIT_SIG_DIM };
    memcpy(out, h, sizeof h);
    memcpy(out + 8, raw, GAIT_SIG_DIM * sizeof(double));
}

int gd_template_decode(const void *data, size_t len, double *raw)
{
    uint32_t h[2];
    if (!data || len != gd_template_size())
        return GAIT_EFORMAT;
    memcpy(h, data, sizeof h);
    if (h[0] != TEMPLATE_MAGIC || h[1] != GAIT_SIG_DIM)
        return GAIT_EFORMAT;
    memcpy(raw, (const unsigned char *) data + 8, GAIT_SIG_DIM * sizeof(double));
    return 0;
}

typedef struct loaded {
    double *raw;
    int64_t *label;
    size_t n, cap;
    char (*ids)[64];
    int64_t *rowids;
    uint64_t *ver; /* per subject: a hash of its set of template ids */
    size_t n_ids, cap_ids;
    int bad;
} loaded;

static int load_cb(const gd_template_info *ti, const char *subject_id, const void *data,
                   size_t len, void *arg)
{
    loaded *l = arg;
    if (l->n == l->cap) {
        size_t nc = l->cap ? 2 * l->cap : 64;
        double *r = realloc(l->raw, nc * GAIT_SIG_DIM * sizeof(double));
        if (!r)
            return GAIT_ENOMEM;
        l->raw = r;
        int64_t *lb = realloc(l->label, nc * sizeof(int64_t));
        if (!lb)
            return GAIT_ENOMEM;
        l->label = lb;
        l->cap = nc;
    }
    /* a template of another signature version holds features that mean
     * something else (version 1: sagittal per-stride lengths, no widths),
     * even when its size matches: not matched against this gaitd's probes */
    if (ti->sig_version != GAIT_SIG_VERSION ||
        gd_template_decode(data, len, l->raw + l->n * GAIT_SIG_DIM)) {
        l->bad++;
        return 0;
    }
    l->label[l->n++] = ti->subject_rowid;
    size_t k = l->n_ids ? l->n_ids - 1 : 0;
    if (!l->n_ids || l->rowids[k] != ti->subject_rowid) {
        for (k = 0; k < l->n_ids; k++)
            if (l->rowids[k] == ti->subject_rowid)
                break;
        if (k == l->n_ids) {
            if (l->n_ids == l->cap_ids) {
                size_t nc = l->cap_ids ? 2 * l->cap_ids : 16;
                char (*ids)[64] = realloc(l->ids, nc * sizeof *ids);
                if (!ids)
                    return GAIT_ENOMEM;
                l->ids = ids;
                int64_t *rw = realloc(l->rowids, nc * sizeof *rw);
                if (!rw)
                    return GAIT_ENOMEM;
                l->rowids = rw;
                uint64_t *v = realloc(l->ver, nc * sizeof *v);
                if (!v)
                    return GAIT_ENOMEM;
                l->ver = v;
                l->cap_ids = nc;
            }
            snprintf(l->ids[l->n_ids], 64, "%s", subject_id);
            l->ver[l->n_ids] = 0;
            l->rowids[l->n_ids++] = ti->subject_rowid;
        }
    }
    /* an order-free hash of the subject's template ids: any template added
     * or deleted changes it */
    uint64_t x = (uint64_t) ti->template_id;
    l->ver[k] += sm64(&x);
    return 0;
}

void gd_engine_set_cancel(gd_engine *e, const atomic_int *flag)
{
    e->cancel = flag;
}

static int train_cancelled(void *arg)
{
    const atomic_int *flag = arg;
    return flag && atomic_load(flag);
}

/* Training takes seconds on a large gallery (leave-one-subject-out
 * calibration): the core polls the engine's cancel flag between its
 * projections, so that a shutdown stops it within one of them. */
static int train_model(gd_engine *e, const gait_idmodel_config *ic, const double *raw,
                       const int64_t *label, size_t n, gait_idmodel **out, gait_error *err)
{
    gait_idmodel_config c = *ic;
    c.cancelled = train_cancelled;
    c.cancel_arg = (void *) e->cancel;
    int rc = gait_idmodel_train(&c, raw, label, n, out, err);
    if (rc == GAIT_ESTATE && e->cancel && atomic_load(e->cancel))
        rc = gait_error_set(err, GAIT_ESTATE, "training cancelled (shutdown)");
    return rc;
}

static void loaded_free(loaded *l)
{
    free(l->raw);
    free(l->label);
    free(l->ids);
    free(l->rowids);
    free(l->ver);
    memset(l, 0, sizeof *l);
}

/* The gallery of the loaded templates in model's space: each projected and
 * added under its subject's label. */
static int project_all(const gait_idmodel *model, const loaded *l, gait_gallery **out,
                       gait_error *err)
{
    gait_gallery *g = NULL;
    float *t = NULL;
    int rc = gait_gallery_create(gait_idmodel_stride(model), &g, err);
    if (!rc && !(t = calloc(gait_idmodel_stride(model), sizeof *t)))
        rc = gait_error_set(err, GAIT_ENOMEM, "out of memory");
    for (size_t i = 0; !rc && i < l->n; i++) {
        rc = gait_idmodel_project(model, l->raw + i * GAIT_SIG_DIM, t, NULL, err);
        if (!rc)
            rc = gait_gallery_add(g, l->label[i], t, err);
    }
    free(t);
    if (rc) {
        gait_gallery_free(g);
        return rc;
    }
    *out = g;
    return 0;
}

/* The subjects removed after a load at sequence seq (gd_engine_remove:
 * tombstones) taken out of what that load brought, gallery and subjects,
 * before it is installed (under the write lock; allocates nothing). */
static void drop_removed(gd_engine *e, gait_gallery *gallery, loaded *l, uint64_t seq)
{
    for (size_t t = 0; t < e->n_tomb; t++) {
        if (e->tomb_seq[t] <= seq)
            continue;
        int64_t row = e->tomb_row[t];
        gait_error err;
        gait_error_clear(&err);
        if (gallery)
            gait_gallery_remove(gallery, row, &err); /* GAIT_ENOTFOUND: not loaded */
        /* the labels only: the raw signatures are done with (projected) */
        size_t w = 0;
        for (size_t i = 0; i < l->n; i++)
            if (l->label[i] != row)
                l->label[w++] = l->label[i];
        l->n = w;
        w = 0;
        for (size_t k = 0; k < l->n_ids; k++)
            if (l->rowids[k] != row) {
                if (w != k) {
                    memcpy(l->ids[w], l->ids[k], sizeof l->ids[w]);
                    l->rowids[w] = l->rowids[k];
                    l->ver[w] = l->ver[k];
                }
                w++;
            }
        l->n_ids = w;
    }
}

/* Swap in model, gallery and the loaded subjects (their slots taken from l,
 * its templates freed) under the write lock; a new generation for the
 * streams' fusion states. seq: the removal sequence when the templates
 * were loaded: subjects removed since are left out (a retraining that
 * loaded before a deletion must not bring the subject back), and when one
 * of those removals could not be recorded, or a later load was installed
 * already, nothing is installed: GAIT_ESTATE (model, gallery and l freed;
 * the deletion asked for another retraining). */
static int install(gd_engine *e, gait_idmodel *model, gait_gallery *gallery, loaded *l,
                   uint64_t seq)
{
    pthread_rwlock_wrlock(&e->lock);
    if (e->tomb_lost > seq || e->installed_seq > seq) {
        pthread_rwlock_unlock(&e->lock);
        gait_idmodel_free(model);
        gait_gallery_free(gallery);
        loaded_free(l);
        return GAIT_ESTATE;
    }
    drop_removed(e, gallery, l, seq);
    /* the tombstones this load saw the effect of are done with: every
     * later install loaded after them */
    size_t w = 0;
    for (size_t t = 0; t < e->n_tomb; t++)
        if (e->tomb_seq[t] > seq) {
            e->tomb_row[w] = e->tomb_row[t];
            e->tomb_seq[w++] = e->tomb_seq[t];
        }
    e->n_tomb = w;
    e->installed_seq = seq;
    drop_space(e);
    e->model = model;
    e->gallery = gallery;
    e->slot_ids = l->ids;
    e->slot_rowid = l->rowids;
    e->slot_ver = l->ver;
    e->n_slots = l->n_ids;
    index_slots(e);
    e->n_subjects = (uint32_t) l->n_ids;
    e->n_templates = (uint32_t) l->n;
    atomic_fetch_add(&e->generation, 1);
    pthread_rwlock_unlock(&e->lock);
    l->ids = NULL;
    l->rowids = NULL;
    l->ver = NULL;
    loaded_free(l);
    return 0;
}

/* The trained model into the store (a failure costs a retraining at the
 * next start, nothing else: not reported). */
/* 0, or why the model was not saved (msg): the engine works without,
 * the next start retrains. */
/* A model trained on templates loaded before a removal (seq: the removal
 * sequence at the load) holds statistics of the removed subject, whose
 * saved model its deletion erased: not saved (GAIT_ESTATE; checked under
 * the store's lock, which removals are made under). */
static int save_model(gd_engine *e, gd_store *s, gd_store_lock_fn lock, void *lock_arg,
                      const gait_idmodel *model, const loaded *l, uint64_t seq, char *msg,
                      size_t cap)
{
    gait_error err;
    gait_error_clear(&err);
    size_t len = 0;
    int rc = gait_idmodel_save(model, NULL, 0, &len, &err);
    void *buf = rc ? NULL : malloc(len ? len : 1);
    if (!rc && !buf)
        rc = gait_error_set(&err, GAIT_ENOMEM, "out of memory (%zu bytes)", len);
    if (!rc)
        rc = gait_idmodel_save(model, buf, len, &len, &err);
    if (rc) {
        snprintf(msg, cap, "%s", err.msg);
    } else {
        if (lock)
            lock(lock_arg, 1);
        struct timespec now;
        clock_gettime(CLOCK_REALTIME, &now);
        if (atomic_load(&e->removals) != seq) {
            snprintf(msg, cap, "a subject was deleted during the training");
            rc = GAIT_ESTATE;
        } else {
            rc = gd_store_save_model(s, buf, len, (uint32_t) l->n_ids, (uint32_t) l->n,
                                     (int64_t) now.tv_sec * 1000000000 + now.tv_nsec, msg, cap);
        }
        if (lock)
            lock(lock_arg, 0);
    }
    free(buf);
    return rc;
}

int gd_engine_rebuild(gd_engine *e, gd_store *s, gd_store_lock_fn lock, void *lock_arg,
                      char *msg, size_t cap)
{
    loaded l;
    memset(&l, 0, sizeof l);
    if (cap)
        msg[0] = '\0';
    if (lock)
        lock(lock_arg, 1);
    /* under the store's lock, as removals are: the templates loaded are
     * those of the store after exactly seq removals */
    uint64_t seq = atomic_load(&e->removals);
    int rc = gd_store_each_template(s, load_cb, &l, msg, cap);
    if (lock)
        lock(lock_arg, 0);
    atomic_store(&e->bad_templates, (size_t) l.bad);
    if (rc) {
        loaded_free(&l);
        return rc;
    }
    if (l.n_ids < 2) {
        /* nothing to learn from: no model, the subjects still counted */
        if (install(e, NULL, NULL, &l, seq)) {
            snprintf(msg, cap, "the gallery changed during the reload: not installed");
            return GAIT_ESTATE;
        }
        return 0;
    }
    gait_idmodel *model = NULL;
    gait_gallery *gallery = NULL;
    gait_error err;
    gait_error_clear(&err);
    gait_idmodel_config ic;
    gait_idmodel_config_default(&ic);
    ic.groups = GAIT_FEAT_LENGTHS | GAIT_FEAT_ANGLES | GAIT_FEAT_SPATIOTEMPORAL;
    ic.target_fmr = e->target_fmr;
    rc = train_model(e, &ic, l.raw, l.label, l.n, &model, &err);
    if (rc) {
        snprintf(msg, cap, "training the identification model on %zu templates of %zu "
                           "subjects: %s", l.n, l.n_ids, err.msg);
    } else if ((rc = project_all(model, &l, &gallery, &err))) {
        snprintf(msg, cap, "gallery: %s", err.msg);
        gait_idmodel_free(model);
    }
    if (rc) {
        loaded_free(&l);
        return rc;
    }
    char sm[GAIT_ERROR_MSG_MAX];
    if (s && save_model(e, s, lock, lock_arg, model, &l, seq, sm, sizeof sm))
        snprintf(msg, cap, "trained, not saved (the next start retrains): %s", sm);
    if (install(e, model, gallery, &l, seq)) {
        snprintf(msg, cap, "the gallery changed during the training (a deletion): not "
                           "installed");
        return GAIT_ESTATE;
    }
    return 0;
}

int gd_engine_load(gd_engine *e, gd_store *s, char *msg, size_t cap)
{
    loaded l;
    memset(&l, 0, sizeof l);
    uint32_t ms = 0, mt = 0;
    void *blob = NULL;
    size_t blen = 0;
    uint64_t seq = atomic_load(&e->removals);
    int rc = gd_store_each_template(s, load_cb, &l, msg, cap);
    atomic_store(&e->bad_templates, (size_t) l.bad);
    if (!rc)
        rc = gd_store_model_counts(s, &ms, &mt, msg, cap);
    if (!rc)
        rc = gd_store_load_model(s, &blob, &blen, msg, cap);
    if (rc == GAIT_ENOTFOUND) {
        snprintf(msg, cap, "no saved model");
        rc = GAIT_ENODATA;
    }
    if (!rc) {
        gait_idmodel *model = NULL;
        gait_gallery *gallery = NULL;
        gait_error err;
        gait_error_clear(&err);
        rc = gait_idmodel_load(blob, blen, &model, &err);
        if (!rc)
            rc = project_all(model, &l, &gallery, &err);
        if (!rc && l.n_ids >= 2) {
            /* the saved model covers what is stored, or a retraining follows */
            int covered = ms == l.n_ids && mt == l.n;
            if (!covered)
                snprintf(msg, cap, "the saved model is of %u subjects, %u templates; the store "
                                   "holds %zu, %zu", ms, mt, l.n_ids, l.n);
            free(blob);
            if (install(e, model, gallery, &l, seq)) {
                snprintf(msg, cap, "the gallery changed during the load: not installed");
                return GAIT_ESTATE;
            }
            return covered ? 0 : GAIT_ENODATA;
        }
        if (rc)
            snprintf(msg, cap, "saved model: %s", err.msg);
        else {
            snprintf(msg, cap, "%zu usable subjects: no model", l.n_ids);
            rc = GAIT_ENODATA;
        }
        gait_idmodel_free(model);
        gait_gallery_free(gallery);
    }
    free(blob);
    loaded_free(&l);
    return rc;
}

int gd_engine_add(gd_engine *e, int64_t subject_rowid, const char *subject_id, const double *raw,
                  size_t n, int replace, char *msg, size_t cap)
{
    pthread_rwlock_wrlock(&e->lock);
    if (!e->model || !e->gallery) {
        pthread_rwlock_unlock(&e->lock);
        return 0;
    }
    gait_error err;
    gait_error_clear(&err);
    /* All or nothing: the new templates projected and the room for them
     * (and for a new subject's slot) taken before the gallery changes, so
     * that a failure leaves the subject's old templates answering until
     * the retraining that follows. */
    size_t stride = gait_idmodel_stride(e->model);
    float *t = n ? malloc(n * stride * sizeof *t) : NULL;
    int rc = n && !t ? gait_error_set(&err, GAIT_ENOMEM, "out of memory") : 0;
    for (size_t i = 0; !rc && i < n; i++) {
        float *ti = t + i * stride;
        rc = gait_idmodel_project(e->model, raw + i * GAIT_SIG_DIM, ti, NULL, &err);
        for (size_t j = 0; !rc && j < stride; j++)
            if (!isfinite(ti[j]))
                rc = gait_error_set(&err, GAIT_ENONFINITE, "template %zu projects to a "
                                    "non-finite entry %zu", i, j);
    }
    if (!rc)
        rc = gait_gallery_reserve(e->gallery, gait_gallery_n(e->gallery) + n, &err);
    size_t k = slot_of_row(e, subject_rowid);
    if (!rc && k == e->n_slots) {
        char (*ids)[64] = realloc(e->slot_ids, (e->n_slots + 1) * sizeof *ids);
        if (ids)
            e->slot_ids = ids;
        int64_t *rw = ids ? realloc(e->slot_rowid, (e->n_slots + 1) * sizeof *rw) : NULL;
        if (rw)
            e->slot_rowid = rw;
        uint64_t *v = rw ? realloc(e->slot_ver, (e->n_slots + 1) * sizeof *v) : NULL;
        if (v)
            e->slot_ver = v;
        if (!ids || !rw || !v) {
            rc = gait_error_set(&err, GAIT_ENOMEM, "out of memory");
        } else {
            snprintf(e->slot_ids[k], 64, "%s", subject_id);
            e->slot_rowid[k] = subject_rowid;
            e->slot_ver[k] = 0;
            e->n_slots++;
            index_slots(e);
            e->n_subjects++;
        }
    } else if (!rc && replace) {
        size_t before = gait_gallery_n(e->gallery);
        if (gait_gallery_remove(e->gallery, subject_rowid, &err) == 0)
            e->n_templates -= (uint32_t) (before - gait_gallery_n(e->gallery));
        gait_error_clear(&err);
    }
    for (size_t i = 0; !rc && i < n; i++) {
        rc = gait_gallery_add(e->gallery, subject_rowid, t + i * stride, &err); /* reserved */
        if (!rc)
            e->n_templates++;
    }
    free(t);
    /* the subject's templates changed (in the store, whatever happened
     * here): a new version (the retraining that follows sets the one of
     * its stored templates) */
    if (k < e->n_slots) {
        uint64_t x = e->slot_ver[k] ^ (atomic_load(&e->generation) + 1);
        e->slot_ver[k] += sm64(&x) | 1u;
    }
    atomic_fetch_add(&e->generation, 1);
    pthread_rwlock_unlock(&e->lock);
    if (rc)
        snprintf(msg, cap, "gallery: %s", err.msg[0] ? err.msg : gait_strerror(rc));
    return rc;
}

size_t gd_engine_remove(gd_engine *e, int64_t subject_rowid)
{
    size_t removed = 0;
    pthread_rwlock_wrlock(&e->lock);
    /* the tombstone first: a retraining that loaded the subject before
     * this must leave it out when it installs */
    uint64_t seq = atomic_load(&e->removals) + 1;
    if (e->n_tomb == e->cap_tomb) {
        size_t nc = e->cap_tomb ? 2 * e->cap_tomb : 16;
        int64_t *r = realloc(e->tomb_row, nc * sizeof *r);
        if (r)
            e->tomb_row = r;
        uint64_t *q = r ? realloc(e->tomb_seq, nc * sizeof *q) : NULL;
        if (q) {
            e->tomb_seq = q;
            e->cap_tomb = nc;
        }
    }
    if (e->n_tomb < e->cap_tomb) {
        e->tomb_row[e->n_tomb] = subject_rowid;
        e->tomb_seq[e->n_tomb++] = seq;
    } else {
        e->tomb_lost = seq; /* no room: such a retraining is not installed at all */
    }
    atomic_store(&e->removals, seq);
    if (e->gallery) {
        size_t before = gait_gallery_n(e->gallery);
        gait_error err;
        gait_error_clear(&err);
        if (gait_gallery_remove(e->gallery, subject_rowid, &err) == 0)
            removed = before - gait_gallery_n(e->gallery);
        e->n_templates -= (uint32_t) removed;
    }
    size_t k = slot_of_row(e, subject_rowid);
    if (k < e->n_slots) {
        /* the slots stay in order; the indexes are rebuilt in place (their
         * capacity only had to hold more) */
        size_t tail = e->n_slots - k - 1;
        memmove(e->slot_ids + k, e->slot_ids + k + 1, tail * sizeof *e->slot_ids);
        memmove(e->slot_rowid + k, e->slot_rowid + k + 1, tail * sizeof *e->slot_rowid);
        memmove(e->slot_ver + k, e->slot_ver + k + 1, tail * sizeof *e->slot_ver);
        e->n_slots--;
        index_clear(e);
        index_slots(e);
        e->n_subjects--;
        if (!e->n_subjects)
            e->n_templates = 0;
    }
    atomic_fetch_add(&e->generation, 1);
    pthread_rwlock_unlock(&e->lock);
    return removed;
}

uint64_t gd_engine_subject_version(gd_engine *e, const char *subject_id)
{
    uint64_t v = 0;
    pthread_rwlock_rdlock(&e->lock);
    size_t k = slot_of_id(e, subject_id);
    if (k < e->n_slots)
        v = e->slot_ver[k];
    pthread_rwlock_unlock(&e->lock);
    return v;
}

uint64_t gd_engine_generation(gd_engine *e)
{
    return atomic_load(&e->generation);
}

void gd_engine_size(gd_engine *e, uint32_t *subjects, uint32_t *templates, int *trained)
{
    pthread_rwlock_rdlock(&e->lock);
    if (subjects)
        *subjects = e->n_subjects;
    if (templates)
        *templates = e->n_templates;
    if (trained)
        *trained = e->model != NULL;
    pthread_rwlock_unlock(&e->lock);
}

size_t gd_engine_bad_templates(gd_engine *e)
{
    return atomic_load(&e->bad_templates);
}

/* A live stride's signature goes through its wire form, as an enrolled
 * file's strides do (StrideRecord): templates and probes then carry the
 * same information (the record has no opposite-side stance, for one; a
 * feature finite in probes and missing in every template would dominate
 * the distance). */
int gd_engine_signature(const gait_stride *s, double height_m, double *raw, char *msg,
                        size_t cap)
{
    gait_v1_StrideRecord w;
    gait_v1_AngleCurve curves[gait_v1_CURVES_MAX];
    gait_wire_stride_to_record(s, 0, &w, curves, gait_v1_CURVES_MAX);
    return gd_signature_from_wire(&w, height_m, raw, msg, cap);
}

static const char *slot_name(const gd_engine *e, int64_t rowid)
{
    size_t k = slot_of_row(e, rowid);
    return k < e->n_slots ? e->slot_ids[k] : "";
}

void gd_engine_fusion_reset(gd_fusion_state *fs)
{
    if (fs->fusion)
        gait_fusion_reset(fs->fusion);
}

void gd_engine_fusion_free(gd_fusion_state *fs)
{
    if (fs->fusion)
        gait_fusion_cleanup(fs->fusion);
    fs->fusion = NULL;
    fs->generation = 0;
    fs->cap_subjects = 0;
}

struct gd_engine_ws {
    float *probe;
    size_t probe_cap;
    gait_ident_ws *iw;
    size_t cap_templates, cap_subjects;
    size_t grown;
};

/* (Re)size ws for n_t templates, n_s subjects and a probe of stride floats,
 * with headroom so that a growing gallery regrows it rarely. */
static int ws_fit(gd_engine_ws *ws, size_t stride, size_t n_t, size_t n_s, gait_error *err)
{
    if (stride > ws->probe_cap) {
        size_t c = stride < 256 ? 256 : stride;
        float *p = calloc(c, sizeof *p);
        if (!p)
            return gait_error_set(err, GAIT_ENOMEM, "identify: out of memory (probe)");
        free(ws->probe);
        ws->probe = p;
        ws->probe_cap = c;
        ws->grown++;
    }
    if (!ws->iw || n_t > ws->cap_templates || n_s > ws->cap_subjects) {
        size_t ct = 2 * n_t < 1024 ? 1024 : 2 * n_t, cs = 2 * n_s < 128 ? 128 : 2 * n_s;
        gait_ident_ws *w = NULL;
        int rc = gait_ident_ws_create(ct, cs, &w, err);
        if (rc)
            return rc;
        gait_ident_ws_free(ws->iw);
        ws->iw = w;
        ws->cap_templates = ct;
        ws->cap_subjects = cs;
        ws->grown++;
    }
    return 0;
}

int gd_engine_ws_create(gd_engine *e, gd_engine_ws **out)
{
    *out = NULL;
    gd_engine_ws *ws = calloc(1, sizeof *ws);
    if (!ws)
        return GAIT_ENOMEM;
    gait_error err;
    gait_error_clear(&err);
    pthread_rwlock_rdlock(&e->lock);
    size_t stride = e->model ? gait_idmodel_stride(e->model) : 0;
    size_t n_t = e->gallery ? gait_gallery_n(e->gallery) : 0;
    size_t n_s = e->gallery ? gait_gallery_n_subjects(e->gallery) : 0;
    pthread_rwlock_unlock(&e->lock);
    int rc = ws_fit(ws, stride, n_t, n_s, &err);
    if (rc) {
        gd_engine_ws_free(ws);
        return rc;
    }
    ws->grown = 0;
    *out = ws;
    return 0;
}

void gd_engine_ws_free(gd_engine_ws *ws)
{
    if (!ws)
        return;
    free(ws->probe);
    gait_ident_ws_free(ws->iw);
    free(ws);
}

size_t gd_engine_ws_grown(const gd_engine_ws *ws)
{
    return ws->grown;
}

int gd_engine_match(gd_engine *e, gd_engine_ws *ws, const double *raw, size_t k,
                    gd_fusion_state *fs, gd_match *out, char *msg, size_t cap)
{
    memset(out, 0, sizeof *out);
    if (k > gait_v1_TOPK_MAX)
        k = gait_v1_TOPK_MAX;
    if (k == 0)
        k = 1;
    out->target_fmr = (float) e->target_fmr;
    out->threshold = NAN;
    pthread_rwlock_rdlock(&e->lock);
    if (!e->model || !e->gallery || gait_gallery_n(e->gallery) == 0) {
        pthread_rwlock_unlock(&e->lock);
        out->decision = gait_v1_DECISION_NO_GALLERY;
        return 0;
    }
    gait_error err;
    gait_error_clear(&err);
    size_t n_t = gait_gallery_n(e->gallery), n_s = gait_gallery_n_subjects(e->gallery);
    gait_candidate cand[gait_v1_TOPK_MAX];
    size_t n = 0;
    gait_decision dec;
    /* the worker's scratch: regrown only when the gallery outgrew it */
    int rc = ws ? ws_fit(ws, gait_idmodel_stride(e->model), n_t, n_s, &err)
                : gait_error_set(&err, GAIT_EINVAL, "no workspace");
    if (!rc)
        rc = gait_idmodel_project(e->model, raw, ws->probe, NULL, &err);
    if (!rc)
        rc = gait_identify(e->model, e->gallery, ws->probe, k, ws->iw, cand, &n, &dec, &err);
    if (!rc && fs) {
        uint64_t gen = atomic_load(&e->generation);
        if (fs->fusion && fs->generation != gen && fs->cap_subjects >= n_s) {
            /* the gallery changed: the fused distances start again */
            gait_fusion_reset(fs->fusion);
            fs->generation = gen;
        } else if (!fs->fusion || fs->generation != gen) {
            gd_engine_fusion_free(fs);
            size_t cs = 2 * n_s < 64 ? 64 : 2 * n_s;
            gait_fusion *f = NULL;
            rc = gait_fusion_setup(&f, gd_engine_fusion_strides(), cs, &err);
            if (!rc) {
                fs->fusion = f;
                fs->generation = gen;
                fs->cap_subjects = cs;
            }
        }
        if (!rc)
            rc = gait_fusion_update(fs->fusion, e->gallery, ws->iw, &err);
        if (!rc)
            rc = gait_fusion_solve(fs->fusion, e->model, e->gallery, k, cand, &n, &dec, &err);
    }
    if (!rc) {
        out->decision = dec.accepted ? gait_v1_DECISION_MATCH : gait_v1_DECISION_UNKNOWN;
        /* The core's threshold is a distance (accept when d <= t); the
         * wire's threshold is in the unit of Candidate.score (a calibrated
         * probability): the score of a candidate at distance t. With the
         * calibration's b < 0, d <= t exactly when score >= this. */
        out->threshold = (float) gait_idmodel_score(e->model, dec.threshold);
        out->n = n;
        for (size_t i = 0; i < n; i++) {
            snprintf(out->cand[i].subject_id, sizeof out->cand[i].subject_id, "%s",
                     slot_name(e, cand[i].subject));
            out->cand[i].score = (float) cand[i].score;
            out->cand[i].distance = (float) cand[i].distance;
        }
    } else {
        snprintf(msg, cap, "identify: %s", err.msg[0] ? err.msg : gait_strerror(rc));
    }
    pthread_rwlock_unlock(&e->lock);
    return rc;
}

const gait_devmodel *gd_engine_normative(const gd_engine *e)
{
    return e->dev;
}

int gd_engine_deviation(gd_engine *e, const gait_stride *s, gait_v1_Deviation *out, size_t cap,
                        size_t *n, float *gps_overall, float *gdi, char *msg, size_t cap_msg)
{
    *n = 0;
    *gps_overall = NAN;
    *gdi = NAN;
    if (!e->dev)
        return GAIT_EUNSUPPORTED;
    double curves[GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS];
    int off = s->side == GAIT_SIDE_RIGHT ? 3 : 0;
    for (int p = 0; p < GAIT_DEV_POINTS; p++) {
        curves[GAIT_DEV_PELVIS][p] = NAN;
        curves[GAIT_DEV_HIP][p] = s->joint_deg[GAIT_ANGLE_HIP_L + off][p];
        curves[GAIT_DEV_KNEE][p] = s->joint_deg[GAIT_ANGLE_KNEE_L + off][p];
        curves[GAIT_DEV_ANKLE][p] = s->joint_deg[GAIT_ANGLE_ANKLE_L + off][p];
    }
    gait_dev_score sc;
    gait_error err;
    gait_error_clear(&err);
    int rc = gait_dev_score_stride(e->dev, &curves[0][0], &sc, &err);
    if (rc) {
        snprintf(msg, cap_msg, "deviation: %s", err.msg);
        return rc;
    }
    static const gait_v1_AngleChannel ch[GAIT_DEV_N_JOINTS] = {
        gait_v1_ANGLE_PELVIS, gait_v1_ANGLE_HIP, gait_v1_ANGLE_KNEE, gait_v1_ANGLE_ANKLE
    };
    for (int j = 0; j < GAIT_DEV_N_JOINTS && *n < cap; j++) {
        if (!isfinite(sc.gps[j]))
            continue;
        out[*n].channel = ch[j];
        out[*n].side = s->side == GAIT_SIDE_RIGHT ? gait_v1_SIDE_RIGHT : gait_v1_SIDE_LEFT;
        out[*n].gps_deg = (float) sc.gps[j];
        out[*n].z = (float) sc.z[j];
        out[*n].reference = gait_v1_REFERENCE_NORMATIVE;
        (*n)++;
    }
    *gps_overall = (float) sc.gps_overall;
    /* the band model has no features: the index comes from the model
     * trained on strides drawn from the band (gait_devmodel_gdi_from_normative) */
    gait_dev_score sg;
    if (e->gdi && gait_dev_score_stride(e->gdi, &curves[0][0], &sg, &err) == 0)
        *gdi = (float) sg.gdi;
    /* the measured pelvic tilt: one more deviation, of the stride's side */
    if (e->tilt && (s->quality.flags & GAIT_STRIDE_PELVIS_TILT) && *n < cap) {
        for (int p = 0; p < GAIT_DEV_POINTS; p++)
            curves[GAIT_DEV_PELVIS][p] = s->pelvis_tilt_deg[p];
        gait_dev_score st;
        if (gait_dev_score_stride(e->tilt, &curves[0][0], &st, &err) == 0 &&
            isfinite(st.gps[GAIT_DEV_PELVIS])) {
            out[*n].channel = gait_v1_ANGLE_PELVIS;
            out[*n].side = s->side == GAIT_SIDE_RIGHT ? gait_v1_SIDE_RIGHT : gait_v1_SIDE_LEFT;
            out[*n].gps_deg = (float) st.gps[GAIT_DEV_PELVIS];
            out[*n].z = (float) st.z[GAIT_DEV_PELVIS];
            out[*n].reference = gait_v1_REFERENCE_NORMATIVE;
            (*n)++;
        }
    }
    return 0;
}

/* ------------------------------------------------------------ wire strides */

int gd_signature_from_wire(const gait_v1_StrideRecord *w, double height_m, double *raw,
                           char *msg, size_t cap)
{
    /* a stride's worth of scratch per thread (about 70 kB): the live path
     * calls this for every stride and must not allocate */
    static _Thread_local gait_stride scratch;
    gait_stride *s = &scratch;
    gait_wire_stride_from_record(w, s);
    gait_sig_input in;
    gait_error err;
    gait_error_clear(&err);
    int rc = gait_sig_from_stride(s, &in, &err);
    if (!rc) {
        /* lengths and widths: the record's, through s->dims (the stature
         * from them, gait_body_dims_stature, unless the stream gives it) */
        if (height_m > 0)
            in.stature_m = height_m;
        rc = gait_sig_check(&in, &err);
    }
    if (!rc)
        rc = gait_sig_build(&in, GAIT_FEAT_LENGTHS | GAIT_FEAT_ANGLES | GAIT_FEAT_SPATIOTEMPORAL,
                            raw, NULL, &err);
    if (rc)
        snprintf(msg, cap, "signature: %s", err.msg);
    return rc;
}

