/* gaitd: deviation from a walker's own enrolled baseline (baseline.h). */
#include "baseline.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "engine.h"
#include "log.h"
#include "gait/signature.h"

/* the curves gait/deviation.h scores and where the signature keeps them
 * (the own-side curves, gait/signature.h); the pelvis has none live */
static const int sig_curve[GAIT_DEV_N_JOINTS] = { -1, GAIT_SIG_HIP, GAIT_SIG_KNEE, GAIT_SIG_ANKLE };
static const int kin_angle[GAIT_DEV_N_JOINTS] = { -1, GAIT_ANGLE_HIP_L, GAIT_ANGLE_KNEE_L,
                                                  GAIT_ANGLE_ANKLE_L };

/* sums of one set of templates (the marked baseline, or all others) */
typedef struct acc_part {
    double sum[2][GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS];
    uint32_t cnt[2][GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS];
    double zsum[2][GAIT_DEV_N_JOINTS];
    uint32_t zn[2][GAIT_DEV_N_JOINTS];
    uint32_t n[2];
} acc_part;

typedef struct acc {
    acc_part part[2]; /* [1]: templates enrolled as the baseline */
    const gait_devmodel *dev;
    double raw[GAIT_SIG_DIM];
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
    acc_part *pt = &a->part[ti->baseline != 0];
    double curves[GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS];
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        for (int p = 0; p < GAIT_DEV_POINTS; p++) {
            double v = sig_curve[j] < 0
                           ? NAN
                           : a->raw[GAIT_SIG_OFF_ANGLES + (size_t) sig_curve[j] * GAIT_SIG_POINTS +
                                    (size_t) p];
            curves[j][p] = v;
            if (isfinite(v)) {
                pt->sum[side][j][p] += v;
                pt->cnt[side][j][p]++;
            }
        }
    pt->n[side]++;
    gait_dev_score sc;
    if (a->dev && gait_dev_score_stride(a->dev, &curves[0][0], &sc, NULL) == 0)
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
            if (isfinite(sc.z[j])) {
                pt->zsum[side][j] += sc.z[j];
                pt->zn[side][j]++;
            }
    return 0;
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
    /* some 30 kB of sums and a raw signature: per thread, not on the
     * worker's stack */
    static _Thread_local acc a;
    memset(&a, 0, sizeof a);
    a.dev = dev;
    b->resolved = 0;
    int rc = gd_store_each_template_of(s, subject, add_template, &a, msg, cap);
    if (rc && rc != GAIT_ENOTFOUND)
        return rc;
    /* an unknown subject resolves to an empty baseline (until it enrolls,
     * which changes its version) */
    snprintf(b->subject, sizeof b->subject, "%s", subject);
    b->version = ver;
    b->resolved = 1;
    /* the templates enrolled as the baseline when there are any (of
     * either side: a baseline session is the reference of both legs),
     * else all of them */
    b->marked = a.part[1].n[0] + a.part[1].n[1] > 0;
    const acc_part *pt = &a.part[b->marked];
    for (int sd = 0; sd < 2; sd++) {
        b->n[sd] = pt->n[sd];
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
            for (int p = 0; p < GAIT_DEV_POINTS; p++)
                b->mean[sd][j][p] =
                    pt->cnt[sd][j][p] ? (float) (pt->sum[sd][j][p] / pt->cnt[sd][j][p]) : NAN;
            b->z[sd][j] = pt->zn[sd][j] ? (float) (pt->zsum[sd][j] / pt->zn[sd][j]) : NAN;
        }
    }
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
        struct timespec until = gd_realtime_in(wait_ns);
        if (pthread_mutex_timedlock(store_lock, &until) != 0) {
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
    if (!b->resolved || (side != 0 && side != 1) || !b->n[side])
        return 0;
    size_t m = 0;
    double sq = 0.0;
    for (size_t i = 0; i < n_norm && m < cap; i++) {
        int j = joint_of_channel(norm[i].channel);
        if (j < 0 || kin_angle[j] < 0 || norm[i].reference != gait_v1_REFERENCE_NORMATIVE)
            continue;
        /* own GPS_j = sqrt(mean_t (theta_j(t) - mean_baseline_j(t))^2), over
         * the points both have */
        const double *x = st->joint_deg[kin_angle[j] + (side ? 3 : 0)];
        double ss = 0.0;
        int c = 0;
        for (int p = 0; p < GAIT_DEV_POINTS; p++) {
            double dlt = x[p] - (double) b->mean[side][j][p];
            if (isfinite(dlt)) {
                ss += dlt * dlt;
                c++;
            }
        }
        if (!c)
            continue;
        double g = sqrt(ss / c);
        out[m] = norm[i];
        out[m].gps_deg = (float) g;
        out[m].z = isfinite(b->z[side][j]) ? norm[i].z - b->z[side][j] : NAN;
        out[m].reference = gait_v1_REFERENCE_OWN_BASELINE;
        sq += g * g;
        m++;
    }
    if (m)
        *gps_overall = (float) sqrt(sq / (double) m);
    return m;
}
