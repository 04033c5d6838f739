/* gaitd: deviation from a walker's own enrolled baseline (baseline.h). */
#include "baseline.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine.h"
#include "log.h"
#include "gait/signature.h"

/* the curves gait/deviation.h scores and where the signature keeps them
 * (the own-side curves, gait/signature.h); the pelvis has none live */
static const int sig_curve[GAIT_DEV_N_JOINTS] = { -1, GAIT_SIG_HIP, GAIT_SIG_KNEE, GAIT_SIG_ANKLE };
static const int kin_angle[GAIT_DEV_N_JOINTS] = { -1, GAIT_ANGLE_HIP_L, GAIT_ANGLE_KNEE_L,
                                                  GAIT_ANGLE_ANKLE_L };

typedef struct acc {
    gait_dev_strides part[2]; /* [1]: templates enrolled as the baseline, [0]: the others */
    const gait_devmodel *dev;
    double raw[GAIT_SIG_DIM];
    int oom;
} acc;

static int add_template(const gd_template_info *ti, const char *sid, const void *data,
                        size_t len, void *arg)
{
    (void) sid;
    acc *a = arg;
    int side = ti->side;
    /* a template of another version or of an unknown side is no baseline */
    if ((side != 0 && side != 1) || ti->sig_version != GAIT_SIG_VERSION ||
        gd_template_decode(data, len, a->raw))
        return 0;
    double curves[GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS], z[GAIT_DEV_N_JOINTS];
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        for (int p = 0; p < GAIT_DEV_POINTS; p++)
            curves[j * GAIT_DEV_POINTS + p] =
                sig_curve[j] < 0
                    ? NAN
                    : a->raw[GAIT_SIG_OFF_ANGLES + (size_t) sig_curve[j] * GAIT_SIG_POINTS +
                             (size_t) p];
    gait_dev_score sc;
    int scored = a->dev && gait_dev_score_stride(a->dev, curves, &sc, NULL) == 0;
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        z[j] = scored ? sc.z[j] : NAN;
    if (gait_dev_strides_add(&a->part[ti->baseline != 0], curves, side, z, NULL)) {
        a->oom = 1;
        return 1; /* stops the walk over the templates */
    }
    return 0;
}

static void acc_free(acc *a)
{
    gait_dev_strides_free(&a->part[0]);
    gait_dev_strides_free(&a->part[1]);
}

int gd_baseline_current(const gd_baseline *b, const char *subject, uint64_t ver)
{
    return b->resolved && b->version == ver && !strcmp(b->subject, subject);
}

int gd_baseline_resolve(gd_baseline *b, gd_store *s, const gait_devmodel *dev,
                        const char *subject, uint64_t ver, char *msg, size_t cap)
{
    if (gd_baseline_current(b, subject, ver))
        return 0;
    acc a;
    memset(&a, 0, sizeof a);
    a.dev = dev;
    b->resolved = 0;
    int rc = gd_store_each_template_of(s, subject, add_template, &a, msg, cap);
    if (a.oom) {
        acc_free(&a);
        snprintf(msg, cap, "out of memory");
        return GAIT_ENOMEM;
    }
    if (rc && rc != GAIT_ENOTFOUND) {
        acc_free(&a);
        return rc;
    }
    /* the templates enrolled as the baseline when there are any (of
     * either side: a baseline session is the reference of both legs),
     * else all of them; an unknown subject resolves to an empty baseline
     * (until it enrolls, which changes its version) */
    int marked = a.part[1].n > 0;
    const gait_dev_strides *pt = &a.part[marked];
    rc = gait_dev_baseline_build(pt->curves, pt->sides, pt->z, pt->n, &b->own, NULL);
    acc_free(&a);
    if (rc) {
        snprintf(msg, cap, "own baseline: %s", gait_strerror(rc));
        return rc;
    }
    snprintf(b->subject, sizeof b->subject, "%s", subject);
    b->version = ver;
    b->marked = marked;
    b->resolved = 1;
    return 0;
}

int gd_baseline_update(gd_baseline *b, gd_engine *e, gd_store *s, pthread_mutex_t *store_lock,
                       const char *subject, int64_t wait_ns, char *msg, size_t cap)
{
    uint64_t gen = gd_engine_generation(e);
    if (b->resolved && b->seen_gen == gen && !strcmp(b->subject, subject))
        return 0;
    uint64_t ver = gd_engine_subject_version(e, subject);
    if (!gd_baseline_current(b, subject, ver)) {
        if (gd_mutex_lock_for(store_lock, wait_ns) != 0) {
            snprintf(msg, cap, "the store is busy");
            return GAIT_ESTATE;
        }
        int rc = gd_baseline_resolve(b, s, gd_engine_normative(e), subject, ver, msg, cap);
        pthread_mutex_unlock(store_lock);
        if (rc)
            return rc;
    }
    b->seen_gen = gen;
    return 0;
}

static int joint_of_channel(gait_v1_AngleChannel ch)
{
    switch (ch) {
    case gait_v1_ANGLE_PELVIS: return GAIT_DEV_PELVIS;
    case gait_v1_ANGLE_HIP: return GAIT_DEV_HIP;
    case gait_v1_ANGLE_KNEE: return GAIT_DEV_KNEE;
    case gait_v1_ANGLE_ANKLE: return GAIT_DEV_ANKLE;
    default: return -1;
    }
}

size_t gd_baseline_score(const gd_baseline *b, const gait_stride *st, int side,
                         const gait_v1_Deviation *norm, size_t n_norm, gait_v1_Deviation *out,
                         size_t cap, float *gps_overall)
{
    *gps_overall = NAN;
    if (!b->resolved || (side != 0 && side != 1) || !b->own.n[side])
        return 0;
    /* the stride's own-side curves and normative z as the core scores them */
    double curves[GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS], z[GAIT_DEV_N_JOINTS];
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        z[j] = NAN;
        for (int p = 0; p < GAIT_DEV_POINTS; p++)
            curves[j * GAIT_DEV_POINTS + p] =
                kin_angle[j] < 0 ? NAN : st->joint_deg[kin_angle[j] + (side ? 3 : 0)][p];
    }
    int listed[GAIT_DEV_N_JOINTS] = { 0 };
    for (size_t i = 0; i < n_norm; i++) {
        int j = joint_of_channel(norm[i].channel);
        if (j >= 0 && kin_angle[j] >= 0 && norm[i].reference == gait_v1_REFERENCE_NORMATIVE) {
            z[j] = norm[i].z;
            listed[j] = 1;
        }
    }
    /* only the joints the normative scores list (those gaitd reports) */
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        if (!listed[j])
            for (int p = 0; p < GAIT_DEV_POINTS; p++)
                curves[j * GAIT_DEV_POINTS + p] = NAN;
    gait_dev_own_score os;
    if (gait_dev_baseline_score(&b->own, side, curves, z, &os, NULL))
        return 0;
    size_t m = 0;
    for (size_t i = 0; i < n_norm && m < cap; i++) {
        int j = joint_of_channel(norm[i].channel);
        if (j < 0 || !listed[j] || norm[i].reference != gait_v1_REFERENCE_NORMATIVE ||
            !isfinite(os.gps[j]))
            continue;
        out[m] = norm[i];
        out[m].gps_deg = (float) os.gps[j];
        out[m].z = (float) os.dz[j];
        out[m].reference = gait_v1_REFERENCE_OWN_BASELINE;
        m++;
    }
    if (m)
        *gps_overall = (float) os.gps_overall;
    return m;
}
