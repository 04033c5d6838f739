/* gaitd identification engine: the trained matching space, the in-memory
 * gallery built from the store's templates, open-set decisions, fusion per
 * stream, deviation scores. Wraps gait/ident.h, gait/signature.h and
 * gait/deviation.h; logs nothing (the caller logs once per failure).
 *
 * Templates in the store are raw signatures (GAIT_SIG_DIM doubles), so that
 * the space can be retrained whenever the gallery changes; the trained
 * model (with its normalisation statistics) is saved next to them.
 * Thread-safe: matching takes a read lock, a rebuild swaps under a write
 * lock. */
#ifndef GAITD_ENGINE_H
#define GAITD_ENGINE_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include "gait.h"
#include "gait/deviation.h"
#include "gait/kin.h"
#include "gait/signature.h"
#include "store.h"

typedef struct gd_engine gd_engine;

typedef struct gd_engine_config {
    double target_fmr;
    const char *normative_file;  /* "" or NULL: no deviation scores */
    const char *normative_speed;
} gd_engine_config;

typedef struct gd_match {
    gait_v1_Decision decision;
    size_t n;
    struct {
        char subject_id[64];
        float score, distance;
    } cand[gait_v1_TOPK_MAX];
    float threshold, target_fmr;
} gd_match;

/* Per-stream fusion state (zero-initialise; gd_engine_fusion_free). */
typedef struct gd_fusion_state {
    void *fusion;        /* gait_fusion */
    uint64_t generation; /* of the gallery it was set up for */
    size_t cap_subjects;
} gd_fusion_state;

int gd_engine_create(gd_engine **out, const gd_engine_config *cfg, char *msg, size_t cap);
void gd_engine_free(gd_engine *e);

/* Reload every template from the store and retrain, then save the model
 * in the store; lock(lock_arg, 1/0) is called around each use of the store
 * (training runs without it, polling gd_engine_set_cancel's flag). Fewer than 2 subjects: no model (matching
 * answers DECISION_NO_GALLERY). On success msg is empty, or says why the
 * model trained and installed was not saved (a warning: the next start
 * retrains; a subject deleted during the training: the model is not
 * saved, its subjects installed without the deleted one). GAIT_ESTATE:
 * cancelled, or a later retraining was installed already, or a deletion
 * during the training could not be recorded: the previous space stays. */
typedef int (*gd_store_lock_fn)(void *arg, int lock);
int gd_engine_rebuild(gd_engine *e, gd_store *s, gd_store_lock_fn lock, void *lock_arg,
                      char *msg, size_t cap);
/* A flag (e.g. the daemon's stopping flag) that makes a retraining in
 * progress give up within one of the core's projections: gd_engine_rebuild then returns
 * GAIT_ESTATE and the engine keeps its previous space. */
void gd_engine_set_cancel(gd_engine *e, const atomic_int *flag);
/* Start-up without training: the saved model with the stored templates
 * projected. 0 when the saved model covers exactly the stored templates;
 * GAIT_ENODATA when there is none or it is stale (the caller then retrains,
 * in the background). */
int gd_engine_load(gd_engine *e, gd_store *s, char *msg, size_t cap);
/* Right after a committed enrollment: the new templates (raw signatures)
 * projected with the current space and added to the in-memory gallery
 * (replacing the subject's templates when replace), so that the subject is
 * recognised before the background retraining ends. No-op (0) without a
 * trained space. */
int gd_engine_add(gd_engine *e, int64_t subject_rowid, const char *subject_id, const double *raw,
                  size_t n, int replace, char *msg, size_t cap);
/* Right after a committed deletion (under the same store lock as the
 * delete, so that a retraining's load sees both or neither): the subject's
 * templates (by its store row id) out of the in-memory gallery, its slot
 * out of the indexes, a new generation, so that no match names it from
 * here on, before the retraining that follows. A retraining that loaded
 * its templates before leaves them out when it installs (gd_engine_rebuild
 * does not save such a model, which holds the subject's statistics).
 * Allocates at most a tombstone (out of memory: such a retraining is not
 * installed at all, GAIT_ESTATE); never fails. The number of templates
 * taken out of the gallery (0 without a trained space). */
size_t gd_engine_remove(gd_engine *e, int64_t subject_rowid);
/* A value that changes whenever the templates of subject_id change (an
 * enrollment, a replacement, a deletion): 0 for a subject the gallery does
 * not hold. A hash lookup. */
uint64_t gd_engine_subject_version(gd_engine *e, const char *subject_id);
uint64_t gd_engine_generation(gd_engine *e);
void gd_engine_size(gd_engine *e, uint32_t *subjects, uint32_t *templates, int *trained);

/* Raw signature of a live stride (hint height_m > 0 replaces the
 * estimate), computed from its wire form exactly as an enrolled
 * StrideRecord's (gd_signature_from_wire), after the core's plausibility
 * gate: GAIT_ERANGE (message) when the stride fails it. */
int gd_engine_signature(const gait_stride *s, double height_m, double *raw, char *msg,
                        size_t cap);
/* Templates in the store that could not be used (another signature version
 * or layout). */
size_t gd_engine_bad_templates(gd_engine *e);

/* Scratch of gd_engine_match (the projected probe, the identification
 * workspace): one per worker thread, created when the thread starts, sized
 * for the current gallery with headroom. A match regrows it only when the
 * gallery has outgrown it (after enrollments: counted by
 * gd_engine_ws_grown), so that matching allocates nothing otherwise. */
typedef struct gd_engine_ws gd_engine_ws;
int gd_engine_ws_create(gd_engine *e, gd_engine_ws **out);
void gd_engine_ws_free(gd_engine_ws *ws);
size_t gd_engine_ws_grown(const gd_engine_ws *ws);

/* Match one raw signature: top-k and the open-set decision. With fs, the
 * decision is fused over the stream's last strides (its state is set up
 * when the stream's first stride is matched, reset when the gallery
 * changes). */
int gd_engine_match(gd_engine *e, gd_engine_ws *ws, const double *raw, size_t k,
                    gd_fusion_state *fs, gd_match *out, char *msg, size_t cap);
void gd_engine_fusion_free(gd_fusion_state *fs);
/* the next match starts a new fusion (a stream's strides scored again) */
void gd_engine_fusion_reset(gd_fusion_state *fs);
size_t gd_engine_fusion_strides(void);
void gd_engine_set_fusion_strides(size_t k);

/* Deviation of a stride (needs a normative file): per joint of the
 * stride's side into out (cap entries), *n written. GAIT_EUNSUPPORTED
 * without a normative reference. */
/* The normative deviation model (gait/deviation.h), NULL without a
 * normative reference; const for the engine's life. */
const gait_devmodel *gd_engine_normative(const gd_engine *e);
int gd_engine_deviation(gd_engine *e, const gait_stride *s, gait_v1_Deviation *out, size_t cap,
                        size_t *n, float *gps_overall, float *gdi, char *msg, size_t cap_msg);

/* Template bytes of a raw signature (and back). */
size_t gd_template_size(void);
void gd_template_encode(const double *raw, unsigned char *out);
int gd_template_decode(const void *data, size_t len, double *raw);

/* A wire stride's raw signature: gait_wire_stride_from_record (proto/
 * gait_wire.h), the wire's segment lengths and widths, the signature. */
int gd_signature_from_wire(const gait_v1_StrideRecord *w, double height_m, double *raw,
                           char *msg, size_t cap);

#endif
