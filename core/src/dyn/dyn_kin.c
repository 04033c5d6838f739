/* Motion for inverse dynamics from the kinematics pipeline (gait/kin.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/invdyn.h"
#include "gait/kin.h"
#include "dyn/dyn_internal.h"

int gait_dyn_motion_from_kin(const struct gait_kin_result *k, gait_dyn_motion *m,
                             gait_dyn_plane *plane, gait_error *err)
{
    if (!k || !m)
        return gait_error_set(err, GAIT_EINVAL, "dyn motion from kinematics: NULL argument");
    size_t nf = 0;
    const double *sag = gait_kin_result_sagittal(k, &nf);
    double rate = gait_kin_result_rate(k);
    if (!sag || nf < 4)
        return gait_error_set(err, GAIT_ENODATA, "dyn motion from kinematics: %zu frames", nf);
    gait_dyn_motion o;
    int rc = gait_dyn_motion_alloc(&o, nf, rate, 3, 1, 1, 1, err);
    if (rc)
        return rc;
    static const int jl[GAIT_DYN_LEG_POINTS] = { GAIT_JOINT_HIP_L, GAIT_JOINT_KNEE_L,
                                                 GAIT_JOINT_ANKLE_L, -1, GAIT_JOINT_TOE_L };
    unsigned legs = 0;
    int trunk_any = 0;
    for (size_t f = 0; f < nf; f++) {
        for (int s = 0; s < 2; s++) {
            gait_side side = s ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
            for (int p = 0; p < GAIT_DYN_LEG_POINTS; p++) {
                if (jl[p] < 0)
                    continue;
                int j = gait_joint_side(jl[p], side);
                const double *q = &sag[(f * GAIT_JOINT_COUNT + (size_t)j) * 2];
                double *d = &o.leg_xy[(((f * 2 + (size_t)s) * GAIT_DYN_LEG_POINTS) + (size_t)p) * 2];
                d[0] = q[0];
                d[1] = q[1];
                if (isfinite(q[0]))
                    legs |= 1u << s;
            }
            int h = gait_joint_side(GAIT_JOINT_HEEL_L, side);
            o.heel_xy[(f * 2 + (size_t)s) * 2] = sag[(f * GAIT_JOINT_COUNT + (size_t)h) * 2];
            o.heel_xy[(f * 2 + (size_t)s) * 2 + 1] = sag[(f * GAIT_JOINT_COUNT + (size_t)h) * 2 + 1];
        }
        const double *nk = &sag[(f * GAIT_JOINT_COUNT + GAIT_JOINT_NECK) * 2];
        o.trunk_xy[f * 2] = nk[0];
        o.trunk_xy[f * 2 + 1] = nk[1];
        if (isfinite(nk[0]))
            trunk_any = 1;
    }
    o.legs = legs ? legs : 3u;
    if (!trunk_any) {
        free(o.trunk_xy);
        o.trunk_xy = NULL;
    }
    const double *ax = gait_kin_result_pelvis_axis(k);
    if (ax) {
        if (!(o.pelvis_axis_xy = malloc(nf * 2 * sizeof *o.pelvis_axis_xy))) {
            gait_dyn_motion_release(&o);
            return gait_error_set(err, GAIT_ENOMEM, "dyn motion: no memory for %zu frames", nf);
        }
        memcpy(o.pelvis_axis_xy, ax, nf * 2 * sizeof *o.pelvis_axis_xy);
    }
    /* contact: heel strike -> toe off per side, from the events in time order */
    double t0 = 0.0;
    size_t ne = gait_kin_result_n_events(k);
    int known = 0;
    for (size_t i = 0; i < ne; i++) {
        const gait_kin_event *e = gait_kin_result_event(k, i);
        if (!known) {
            t0 = e->time_s - (double)e->frame / rate;
            known = 1;
        }
    }
    o.start_time_s = t0;
    for (int s = 0; s < 2; s++) {
        gait_side side = s ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        long on = -1;
        int first = 1;
        for (size_t i = 0; i < ne; i++) {
            const gait_kin_event *e = gait_kin_result_event(k, i);
            if (e->side != side || e->source == GAIT_EVSRC_FORCE)
                continue;
            if (e->kind == GAIT_EVENT_HEEL_STRIKE) {
                on = (long)e->frame;
            } else if (e->kind == GAIT_EVENT_TOE_OFF) {
                size_t a = on >= 0 ? (size_t)on : (first ? 0 : e->frame);
                for (size_t f = a; f <= e->frame && f < nf; f++)
                    o.contact[f * 2 + (size_t)s] = 1;
                on = -1;
            }
            first = 0;
        }
        if (on >= 0)
            for (size_t f = (size_t)on; f < nf; f++)
                o.contact[f * 2 + (size_t)s] = 1;
    }
    if (plane) {
        const gait_sagittal_frame *fr = gait_kin_result_frame(k);
        if (fr) {
            memcpy(plane->forward, fr->forward, sizeof plane->forward);
            memcpy(plane->up, fr->up, sizeof plane->up);
            plane->floor_up = fr->floor_up;
            size_t nh = 0;
            plane->frames = gait_kin_result_headings(k, &nh);
            plane->n_frames = plane->frames && nh == nf ? nh : 0;
            if (!plane->n_frames)
                plane->frames = NULL;
        }
    }
    *m = o;
    return GAIT_OK;
}

int dyn_motion_from_stride(const struct gait_stride *st, gait_dyn_motion *m, double *trunk_store,
                           double *axis_store, double *com_shift, gait_error *err)
{
    const size_t n = st->n_raw;
    if (n < 4 || n > GAIT_STRIDE_MAX_RAW || !(st->raw_dt_s > 0.0) || !isfinite(st->raw_dt_s))
        return gait_error_set(err, GAIT_ENODATA, "stride dynamics: %zu samples at %g s", n,
                              st->raw_dt_s);
    const double fo = st->foot_off, ofo = st->opp_foot_off, ofs = st->opp_foot_strike;
    if (!(fo > 0.0 && fo < 1.0) || !(ofo >= 0.0 && ofo < 1.0) || !(ofs > ofo && ofs < 1.0))
        return gait_error_set(err, GAIT_ENODATA,
                              "stride dynamics: events unknown or out of order (foot off %g, "
                              "opposite foot off %g, opposite strike %g): the feet on the "
                              "ground are not known", fo, ofo, ofs);
    static const int jl[GAIT_DYN_LEG_POINTS] = { GAIT_JOINT_HIP_L, GAIT_JOINT_KNEE_L,
                                                 GAIT_JOINT_ANKLE_L, -1, GAIT_JOINT_TOE_L };
    static const char *const pname[GAIT_DYN_LEG_POINTS] = { "hip", "knee", "ankle", "mtp", "toe" };
    /* this stride's side is 'own'; the motion's legs are [left, right] */
    const int own = st->side == GAIT_SIDE_RIGHT ? 1 : 0;
    const int pelvis = (st->quality.flags & GAIT_STRIDE_HIP_PELVIS) != 0;
    m->n_frames = n;
    m->rate_hz = 1.0 / st->raw_dt_s;
    m->start_time_s = st->start_time_s;
    m->n_links = 3;
    m->legs = 3u;
    m->heel_xy = NULL;
    m->pelvis_axis_xy = pelvis ? axis_store : NULL;
    /* a lower-body set (no neck in any sample): no trunk, the ground
     * reaction measured or not known; a neck in some samples only: a gap */
    int neck = 0;
    for (size_t i = 0; i < n && !neck; i++)
        neck = isfinite(st->raw_xy[i][GAIT_JOINT_NECK][0]) && isfinite(st->raw_xy[i][GAIT_JOINT_NECK][1]);
    m->trunk_xy = neck ? trunk_store : NULL;
    for (size_t i = 0; i < n; i++) {
        const double(*q)[2] = st->raw_xy[i];
        double frac = (double)i / (double)(n - 1);
        for (int s = 0; s < 2; s++) {
            gait_side side = s ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
            for (int p = 0; p < GAIT_DYN_LEG_POINTS; p++) {
                double *d = &m->leg_xy[(((i * 2 + (size_t)s) * GAIT_DYN_LEG_POINTS) + (size_t)p) * 2];
                if (jl[p] < 0) {
                    d[0] = d[1] = NAN;
                    continue;
                }
                int j = gait_joint_side(jl[p], side);
                if (!isfinite(q[j][0]) || !isfinite(q[j][1]))
                    return gait_error_set(err, GAIT_ENODATA,
                                          "stride dynamics: no %s %s at sample %zu of %zu",
                                          s ? "right" : "left", pname[p], i, n);
                d[0] = q[j][0];
                d[1] = q[j][1];
            }
            /* the feet down, from the stride's events: the own foot from
             * its strike to its toe off and at the end strike, the other
             * from the start (it is down at this strike) to its toe off
             * and from its own strike on */
            int down = s == own ? (frac <= fo || i + 1 == n) : (frac <= ofo || frac >= ofs);
            m->contact[i * 2 + (size_t)s] = (unsigned char)down;
        }
        if (neck && (!isfinite(q[GAIT_JOINT_NECK][0]) || !isfinite(q[GAIT_JOINT_NECK][1])))
            return gait_error_set(err, GAIT_ENODATA,
                                  "stride dynamics: no neck (trunk) at sample %zu of %zu: the "
                                  "ground reaction cannot be estimated", i, n);
        if (neck) {
            m->trunk_xy[i * 2] = q[GAIT_JOINT_NECK][0];
            m->trunk_xy[i * 2 + 1] = q[GAIT_JOINT_NECK][1];
        }
        if (pelvis) {
            axis_store[i * 2] = q[GAIT_JOINT_PELVIS_UP][0];
            axis_store[i * 2 + 1] = q[GAIT_JOINT_PELVIS_UP][1];
        }
    }
    /* S: the hip midpoint's travel (the lab's; ~0 on a treadmill) */
    const double(*a)[2] = st->raw_xy[0], (*b)[2] = st->raw_xy[n - 1];
    *com_shift = 0.5 * ((b[GAIT_JOINT_HIP_L][0] - a[GAIT_JOINT_HIP_L][0]) +
                        (b[GAIT_JOINT_HIP_R][0] - a[GAIT_JOINT_HIP_R][0]));
    return GAIT_OK;
}
