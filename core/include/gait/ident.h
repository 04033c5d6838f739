/* gaitid core: learned matching space, gallery of templates, open-set
 * identification with calibrated scores, fusion over consecutive strides.
 *
 * Three objects:
 *   gait_idmodel  (const once trained) maps a raw signature (gait/signature.h)
 *                 to a template: per-feature normalisation, PCA of the
 *                 angle curves (whitened), then regularised LDA or
 *                 within-class whitening, composed into one affine map
 *                 t = A (x - mu). It also holds the score calibration and the
 *                 open-set threshold, both learned on the training (gallery)
 *                 data only, by leave-one-subject-out. Serialisable to bytes.
 *   gait_gallery  templates (floats, contiguous, row stride padded to
 *                 GAIT_MATCH_ALIGN_FLOATS, 64-byte aligned) with a subject id
 *                 each; several templates per subject. Serialisable to bytes.
 *   gait_ident_ws scratch for one query (distances, per-subject best); the
 *                 query path (gait_identify) allocates nothing.
 *   gait_fusion   per-stream state: mean of per-subject distances over the
 *                 last K strides (OSQP-like lifecycle).
 *
 * Distances are Euclidean in template space. The calibrated score of a
 * distance d is p = 1 / (1 + exp(-(a + b d))), a logistic fit of genuine vs
 * impostor distances with equal class weights (a probability at even prior);
 * a + b d is the log-likelihood ratio. A probe is accepted when its best
 * distance is <= the threshold chosen for the model's target false-match
 * rate on the impostor distances of the training data (by default per
 * probe, i.e. a false-positive identification rate for a gallery the size
 * of the training set; a larger gallery raises the FPIR).
 */
#ifndef GAIT_IDENT_H
#define GAIT_IDENT_H

#include <stddef.h>
#include <stdint.h>

#include "gait/error.h"
#include "gait/signature.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum gait_id_space {
    GAIT_ID_SPACE_LDA = 0,   /* regularised Fisher LDA (at most classes - 1 dims) */
    GAIT_ID_SPACE_WCCN = 1,  /* within-class whitening, all dims kept */
    GAIT_ID_SPACE_PLAIN = 2  /* normalised features only (no learned metric) */
} gait_id_space;

typedef struct gait_idmodel_config {
    unsigned groups;        /* GAIT_FEAT_* mask */
    gait_id_space space;
    size_t angle_pcs;       /* max principal components of the curves (default 12) */
    double angle_retain;    /* variance kept by the curve PCA (default 0.95) */
    double reg;             /* shrinkage of the within-class scatter towards
                               its mean diagonal, 0..1 (default 0.2) */
    size_t out_dims;        /* max template dims (0 = all the space allows; cap 256) */
    double target_fmr;      /* open-set false-match rate (default 0.01) */
    int per_probe;          /* 1 (default): the threshold holds the rate per
                               probe (FPIR: an unknown walker's best match
                               over the whole training gallery); 0: per
                               comparison (FMR of one template pair) */
    int calib_loso;         /* 1: calibrate on leave-one-subject-out projections
                               (default); 0: on the trained projection */
    /* Optional (NULL by default): polled before each of the training's
     * projections (one per held-out subject in the calibration); non-zero
     * stops it with GAIT_ESTATE, *out untouched. For a service that must
     * stop within a bounded time while a large gallery trains. */
    int (*cancelled)(void *arg);
    void *cancel_arg;
    /* Optional nuisance variation (NULL / 0 by default): n_nuisance raw
     * signatures of training subjects (nuisance_subject) recorded under
     * conditions the matching should ignore (an induced abnormality, a
     * brace, a load). Their scatter around their subject's training mean,
     * Sn = sum (m - mean_c)(m - mean_c)^T / (rows used) in the normalised
     * space, joins the within-class scatter, Sw + nuisance_weight Sn, before
     * the shrinkage (LDA and WCCN): directions along which a condition moves
     * a walker weigh less. Rows of subjects absent from the training set are
     * ignored (so that the calibration's held-out subject stays unseen); a
     * weight <= 0 ignores them all. The model keeps no reference to them. */
    const double *nuisance_raw;
    const int64_t *nuisance_subject;
    size_t n_nuisance;
    double nuisance_weight; /* default 1 */
} gait_idmodel_config;

void gait_idmodel_config_default(gait_idmodel_config *cfg);

typedef struct gait_idmodel gait_idmodel;

/* Train on n raw signatures (n x GAIT_SIG_DIM, row-major) with subject
 * labels; needs >= 2 subjects and >= 1 subject with >= 2 signatures. */
int gait_idmodel_train(const gait_idmodel_config *cfg, const double *raw, const int64_t *subject,
                       size_t n, gait_idmodel **out, gait_error *err);
void gait_idmodel_free(gait_idmodel *m);

size_t gait_idmodel_dim(const gait_idmodel *m);    /* template dimension */
size_t gait_idmodel_stride(const gait_idmodel *m); /* padded row stride */
unsigned gait_idmodel_groups(const gait_idmodel *m);
double gait_idmodel_threshold(const gait_idmodel *m); /* accept when d <= this */
double gait_idmodel_target_fmr(const gait_idmodel *m);
/* Calibration: logit = a + b d (b < 0). */
void gait_idmodel_calibration(const gait_idmodel *m, double *a, double *b);
double gait_idmodel_score(const gait_idmodel *m, double dist); /* calibrated, 0..1 */

/* Raw signature -> template (stride floats, padding zeroed). NaN entries are
 * imputed with the training mean; *n_nan (when not NULL) counts them.
 * Allocates nothing. */
int gait_idmodel_project(const gait_idmodel *m, const double *raw, float *tmpl, size_t *n_nan,
                         gait_error *err);

/* Serialise: with buf NULL, *len receives the size needed. The format is
 * versioned, little-endian, with a checksum. */
int gait_idmodel_save(const gait_idmodel *m, void *buf, size_t cap, size_t *len, gait_error *err);
int gait_idmodel_load(const void *buf, size_t len, gait_idmodel **out, gait_error *err);

/* ---- gallery ---- */
typedef struct gait_gallery gait_gallery;

int gait_gallery_create(size_t stride, gait_gallery **out, gait_error *err);
void gait_gallery_free(gait_gallery *g);
/* Append one template (stride floats) of a subject (allocates when full). */
int gait_gallery_add(gait_gallery *g, int64_t subject, const float *tmpl, gait_error *err);
/* Room for n_templates in all: the adds up to that many allocate nothing
 * and cannot fail for want of memory (a replacement made atomic: reserve,
 * remove, add). 0 or GAIT_ENOMEM, the gallery unchanged on failure. */
int gait_gallery_reserve(gait_gallery *g, size_t n_templates, gait_error *err);
/* Remove every template of a subject; GAIT_ENOTFOUND when it has none. */
int gait_gallery_remove(gait_gallery *g, int64_t subject, gait_error *err);
size_t gait_gallery_n(const gait_gallery *g);          /* templates */
size_t gait_gallery_n_subjects(const gait_gallery *g);
size_t gait_gallery_stride(const gait_gallery *g);
const float *gait_gallery_data(const gait_gallery *g); /* n x stride, 64-byte aligned */
int64_t gait_gallery_subject_of(const gait_gallery *g, size_t template_index);
int64_t gait_gallery_subject_id(const gait_gallery *g, size_t subject_slot);
int gait_gallery_save(const gait_gallery *g, void *buf, size_t cap, size_t *len, gait_error *err);
int gait_gallery_load(const void *buf, size_t len, gait_gallery **out, gait_error *err);

/* ---- identification ---- */
typedef struct gait_candidate {
    int64_t subject;
    double distance; /* best (or fused) distance over the subject's templates */
    double score;    /* calibrated, 0..1 */
    double llr;      /* a + b d */
} gait_candidate;

typedef struct gait_decision {
    int accepted;      /* 1: the best candidate is accepted; 0: "unknown" */
    int64_t subject;   /* the best candidate (even when not accepted), -1 if none */
    double distance, score, threshold;
} gait_decision;

typedef struct gait_ident_ws gait_ident_ws;

/* Scratch for galleries up to cap_templates templates and cap_subjects subjects. */
int gait_ident_ws_create(size_t cap_templates, size_t cap_subjects, gait_ident_ws **out,
                         gait_error *err);
void gait_ident_ws_free(gait_ident_ws *ws);

/* Identify one template: top-k candidates (out has k entries, *n_out
 * found) and the open-set decision. GAIT_ERANGE when the gallery outgrew
 * ws. Allocates nothing. */
int gait_identify(const gait_idmodel *m, const gait_gallery *g, const float *probe, size_t k,
                  gait_ident_ws *ws, gait_candidate *out, size_t *n_out, gait_decision *dec,
                  gait_error *err);
/* After gait_identify: per-subject best distances (n_subjects, by slot). */
const double *gait_ident_ws_subject_dist(const gait_ident_ws *ws);

/* ---- fusion over consecutive strides of one stream ---- */
typedef struct gait_fusion gait_fusion;

/* K strides (>= 1) for galleries up to cap_subjects subjects. */
int gait_fusion_setup(gait_fusion **out, size_t k_strides, size_t cap_subjects, gait_error *err);
/* Add the per-subject distances of the last gait_identify (ws). */
int gait_fusion_update(gait_fusion *f, const gait_gallery *g, const gait_ident_ws *ws,
                       gait_error *err);
/* Candidates and decision from the mean distance over the last K strides. */
int gait_fusion_solve(gait_fusion *f, const gait_idmodel *m, const gait_gallery *g,
                      size_t k, gait_candidate *out, size_t *n_out, gait_decision *dec,
                      gait_error *err);
size_t gait_fusion_count(const gait_fusion *f); /* strides held (<= K) */
void gait_fusion_reset(gait_fusion *f);          /* a new walker, or the gallery changed */
void gait_fusion_cleanup(gait_fusion *f);

#ifdef __cplusplus
}
#endif

#endif
