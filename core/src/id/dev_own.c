/* Deviation from a walker's own baseline (gait/deviation.h): the one
 * definition that gaitd (its enrolled baseline) and `gait report` (an
 * earlier session's trials) share. */
#include "gait/deviation.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int gait_dev_strides_add(gait_dev_strides *s, const double *curves, int side, const double *z,
                         gait_error *err)
{
    if (!s || !curves)
        return gait_error_set(err, GAIT_EINVAL, "strides: NULL argument");
    const size_t per = (size_t) GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS;
    if (s->n == s->cap) {
        size_t nc = s->cap ? 2 * s->cap : 16;
        double *c = realloc(s->curves, nc * per * sizeof *c);
        if (c)
            s->curves = c;
        double *zz = c ? realloc(s->z, nc * GAIT_DEV_N_JOINTS * sizeof *zz) : NULL;
        if (zz)
            s->z = zz;
        int *sd = zz ? realloc(s->sides, nc * sizeof *sd) : NULL;
        if (sd)
            s->sides = sd;
        if (!sd)
            return gait_error_set(err, GAIT_ENOMEM, "strides: out of memory (%zu)", nc);
        s->cap = nc;
    }
    memcpy(s->curves + s->n * per, curves, per * sizeof *curves);
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        s->z[s->n * GAIT_DEV_N_JOINTS + (size_t) j] = z ? z[j] : NAN;
    s->sides[s->n++] = side;
    return GAIT_OK;
}

void gait_dev_strides_free(gait_dev_strides *s)
{
    if (!s)
        return;
    free(s->curves);
    free(s->z);
    free(s->sides);
    memset(s, 0, sizeof *s);
}

int gait_dev_baseline_build(const double *curves, const int *sides, const double *z, size_t n,
                            gait_dev_baseline *out, gait_error *err)
{
    if (!out || (n && (!curves || !sides)))
        return gait_error_set(err, GAIT_EINVAL, "own baseline: NULL argument");
    const size_t per = (size_t) GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS;
    /* mean_{s,j}(t) = (1 / n_{s,j}(t)) sum_i theta_{i,j}(t) over the
     * strides i of side s finite at t; zbar_{s,j} = mean_i z_{i,j} */
    double sum[2][GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS] = { { { 0 } } };
    size_t cnt[2][GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS] = { { { 0 } } };
    double zs[2][GAIT_DEV_N_JOINTS] = { { 0 } };
    size_t zn[2][GAIT_DEV_N_JOINTS] = { { 0 } };
    size_t ns[2] = { 0, 0 };
    for (size_t i = 0; i < n; i++) {
        int sd = sides[i];
        if (sd != 0 && sd != 1)
            continue;
        const double *c = curves + i * per;
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
            for (int p = 0; p < GAIT_DEV_POINTS; p++) {
                double v = c[j * GAIT_DEV_POINTS + p];
                if (isfinite(v)) {
                    sum[sd][j][p] += v;
                    cnt[sd][j][p]++;
                }
            }
            if (z && isfinite(z[i * GAIT_DEV_N_JOINTS + (size_t) j])) {
                zs[sd][j] += z[i * GAIT_DEV_N_JOINTS + (size_t) j];
                zn[sd][j]++;
            }
        }
        ns[sd]++;
    }
    for (int sd = 0; sd < 2; sd++) {
        out->n[sd] = ns[sd];
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
            for (int p = 0; p < GAIT_DEV_POINTS; p++)
                out->mean[sd][j][p] = cnt[sd][j][p] ? sum[sd][j][p] / (double) cnt[sd][j][p] : NAN;
            out->z[sd][j] = zn[sd][j] ? zs[sd][j] / (double) zn[sd][j] : NAN;
        }
    }
    return GAIT_OK;
}

int gait_dev_baseline_score(const gait_dev_baseline *b, int side, const double *curves,
                            const double *z, gait_dev_own_score *out, gait_error *err)
{
    if (!b || !curves || !out)
        return gait_error_set(err, GAIT_EINVAL, "own baseline score: NULL argument");
    if (side != 0 && side != 1)
        return gait_error_set(err, GAIT_EINVAL, "own baseline score: side %d", side);
    if (!b->n[side])
        return gait_error_set(err, GAIT_ENODATA, "own baseline score: the baseline has no %s "
                              "stride", side ? "right" : "left");
    gait_dev_own_score r;
    double sq = 0.0;
    size_t m = 0;
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        /* own GPS_j = sqrt(mean_t (theta_j(t) - mean_{s,j}(t))^2) over the
         * points both have; dz_j = z_j - zbar_{s,j} */
        double ss = 0.0;
        int c = 0;
        for (int p = 0; p < GAIT_DEV_POINTS; p++) {
            double d = curves[j * GAIT_DEV_POINTS + p] - b->mean[side][j][p];
            if (isfinite(d)) {
                ss += d * d;
                c++;
            }
        }
        r.gps[j] = c ? sqrt(ss / c) : NAN;
        r.dz[j] = z && c && isfinite(z[j]) && isfinite(b->z[side][j]) ? z[j] - b->z[side][j] : NAN;
        if (c) {
            sq += r.gps[j] * r.gps[j];
            m++;
        }
    }
    if (!m)
        return gait_error_set(err, GAIT_ENODATA, "own baseline score: no joint in common with "
                              "the baseline");
    r.gps_overall = sqrt(sq / (double) m);
    *out = r;
    return GAIT_OK;
}
