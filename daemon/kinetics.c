/* gaitd: the kinetics of a stream's strides (kinetics.h). */
#include "kinetics.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int gd_force_hist_reserve(gd_force_hist *h, double rate_hz, double s)
{
    size_t cap = (size_t)ceil(rate_hz * s) + 2;
    if (h->cap >= cap) {
        h->rate_hz = rate_hz;
        return GAIT_OK;
    }
    double *t = malloc(cap * sizeof *t), *v = malloc(cap * GD_FOOT_VALUES * sizeof *v);
    unsigned char *wire = malloc(cap);
    if (!t || !v || !wire) {
        free(t);
        free(v);
        free(wire);
        return GAIT_ENOMEM;
    }
    gd_force_hist_free(h);
    h->t = t;
    h->v = v;
    h->wire = wire;
    h->cap = cap;
    h->rate_hz = rate_hz;
    return GAIT_OK;
}

void gd_force_hist_free(gd_force_hist *h)
{
    free(h->t);
    free(h->v);
    free(h->wire);
    memset(h, 0, sizeof *h);
}

void gd_force_hist_push(gd_force_hist *h, double t, const double v[GD_FOOT_VALUES],
                        unsigned wire)
{
    if (!h->cap)
        return;
    size_t at = (h->head + h->n) % h->cap;
    if (h->n == h->cap) {
        at = h->head;
        h->head = (h->head + 1) % h->cap;
    } else {
        h->n++;
    }
    h->t[at] = t;
    h->wire[at] = (unsigned char)wire;
    memcpy(&h->v[at * GD_FOOT_VALUES], v, GD_FOOT_VALUES * sizeof *v);
}

void gd_force_hist_backfill(gd_force_hist *h, const gait_dyn_live_backfill *bf, const double up[3])
{
    for (size_t i = 0; bf && i < bf->n; i++) {
        /* age 1: the newest frame pushed */
        size_t a = bf->e[i].age;
        int s = bf->e[i].side;
        if (a < 1 || a > h->n || s < 0 || s > 1)
            continue;
        size_t at = (h->head + h->n - a) % h->cap;
        if (h->wire[at] & (1u << s))
            continue;
        gait_dyn_foot_merge(&h->v[at * GD_FOOT_VALUES + (size_t)s * GAIT_DYN_FOOT_VALUES],
                            bf->e[i].v, up);
    }
}

_Static_assert(GAIT_DYN_LIVE_PLATES == gait_v1_PLATES_MAX, "core's live plates are the wire's");

/* A wire force (a FootForce's or a PlateForce's) as GAIT_DYN_FOOT_VALUES
 * values in metres */
static void wire_values(const double force[3], const double cop[3], double free_moment,
                        double unit_scale, double out[GAIT_DYN_FOOT_VALUES])
{
    for (int k = 0; k < 3; k++) {
        out[k] = force[k];
        out[3 + k] = cop[k] * unit_scale;
    }
    out[6] = free_moment;
}

void gd_frame_forces_from_wire(const gait_v1_Frame *f, double unit_scale,
                               double out[GD_FRAME_FORCE_VALUES])
{
    for (size_t i = 0; i < GD_FRAME_FORCE_VALUES; i++)
        out[i] = NAN;
    for (uint32_t i = 0; i < f->forces._length; i++) {
        const gait_v1_FootForce *ff = &f->forces._buffer[i];
        wire_values(ff->force, ff->cop, ff->free_moment, unit_scale,
                    &out[(ff->side == gait_v1_SIDE_RIGHT ? 1 : 0) * GAIT_DYN_FOOT_VALUES]);
    }
    /* the checks (validate.c) refused a plate out of range or twice */
    for (uint32_t i = 0; i < f->plates._length; i++) {
        const gait_v1_PlateForce *pf = &f->plates._buffer[i];
        if (pf->plate < GAIT_DYN_LIVE_PLATES)
            wire_values(pf->force, pf->cop, pf->free_moment, unit_scale,
                        &out[GD_FOOT_VALUES + (size_t)pf->plate * GAIT_DYN_FOOT_VALUES]);
    }
}

void gd_foot_values(const double in[GD_FRAME_FORCE_VALUES], const gait_kin_frame *kf,
                    const double up[3], gait_dyn_live_plates *lp, double out[GD_FOOT_VALUES],
                    unsigned *wire, gait_dyn_live_backfill *bf)
{
    /* the plates first (lp sees every frame, with or without them), then
     * the FootForces over them */
    unsigned idx[GAIT_DYN_LIVE_PLATES];
    double vals[GAIT_DYN_LIVE_PLATES][GAIT_DYN_FOOT_VALUES], feet[2][3][3];
    size_t n = 0;
    for (unsigned p = 0; p < GAIT_DYN_LIVE_PLATES; p++) {
        const double *v = &in[GD_FOOT_VALUES + (size_t)p * GAIT_DYN_FOOT_VALUES];
        if (!isfinite(v[0]))
            continue;
        idx[n] = p;
        memcpy(vals[n++], v, sizeof vals[0]);
    }
    static const int jn[2][3] = { { GAIT_JOINT_ANKLE_L, GAIT_JOINT_HEEL_L, GAIT_JOINT_TOE_L },
                                  { GAIT_JOINT_ANKLE_R, GAIT_JOINT_HEEL_R, GAIT_JOINT_TOE_R } };
    for (int s = 0; s < 2; s++)
        for (int q = 0; q < 3; q++)
            for (int c = 0; c < 3; c++)
                feet[s][q][c] = (kf->valid & (1u << jn[s][q])) ? kf->xyz[jn[s][q]][c] : NAN;
    /* out is [side][GAIT_DYN_FOOT_VALUES]; the checks (validate.c) refused
     * what the core would: rc < 0 leaves it all NaN */
    (void) gait_dyn_live_plates_frame(lp, n, idx, (const double (*)[GAIT_DYN_FOOT_VALUES]) vals,
                                      (const double (*)[3][3]) feet, up,
                                      (double (*)[GAIT_DYN_FOOT_VALUES]) out, NULL);
    if (bf)
        (void) gait_dyn_live_plates_backfill(lp, bf);
    *wire = 0;
    for (int s = 0; s < 2; s++)
        if (isfinite(in[s * GAIT_DYN_FOOT_VALUES])) {
            memcpy(&out[s * GAIT_DYN_FOOT_VALUES], &in[s * GAIT_DYN_FOOT_VALUES],
                   GAIT_DYN_FOOT_VALUES * sizeof *out);
            *wire |= 1u << s;
        }
}

size_t gd_force_hist_stride(const gd_force_hist *h, const gait_stride *st, double *grf)
{
    const size_t n = st->n_raw;
    for (size_t q = 0; q < (size_t)GAIT_STRIDE_MAX_RAW * 2 * 3; q++)
        grf[q] = NAN;
    if (!h->n || !(h->rate_hz > 0.0) || n > GAIT_STRIDE_MAX_RAW)
        return 0;
    const double tol = 0.5 / h->rate_hz;
    size_t got = 0, lo = 0; /* index into the history in time order */
    for (size_t i = 0; i < n; i++) {
        double t = st->start_time_s + (double)i * st->raw_dt_s;
        /* times increase along the history and along the samples: walk on */
        while (lo + 1 < h->n && h->t[(h->head + lo + 1) % h->cap] <= t)
            lo++;
        size_t best = lo;
        if (lo + 1 < h->n && fabs(h->t[(h->head + lo + 1) % h->cap] - t) <
                                 fabs(h->t[(h->head + lo) % h->cap] - t))
            best = lo + 1;
        size_t at = (h->head + best) % h->cap;
        if (!(fabs(h->t[at] - t) <= tol))
            continue;
        int any = 0;
        for (int s = 0; s < 2; s++) {
            const double *v = &h->v[at * GD_FOOT_VALUES + (size_t)s * GAIT_DYN_FOOT_VALUES];
            if (!isfinite(v[0]))
                continue;
            if (gait_dyn_stride_grf_from_lab(st, i, v, v + 3, &grf[(i * 2 + (size_t)s) * 3], NULL) ==
                GAIT_OK)
                any = 1;
        }
        got += (size_t)any;
    }
    return got;
}

void gd_body_hints_from_info(const gait_v1_StreamInfo *si, gd_body_hints *h)
{
    memset(h, 0, sizeof *h);
    h->model = si->model == gait_v1_MODEL_5_LINK ? 5 : si->model == gait_v1_MODEL_9_LINK ? 9 : 7;
    h->height_m = si->height_m > 0.0 ? si->height_m : 0.0;
    h->body_mass_kg = si->body_mass_kg > 0.0 ? si->body_mass_kg : 0.0;
    h->prosthetic_side = si->prosthetic_side == gait_v1_SIDE_LEFT    ? 0
                         : si->prosthetic_side == gait_v1_SIDE_RIGHT ? 1
                                                                     : -1;
    for (uint32_t i = 0; h->prosthetic_side >= 0 && i < si->prosthetic_segments._length &&
                         h->n_segments < 4;
         i++) {
        const gait_v1_SegmentParams *p = &si->prosthetic_segments._buffer[i];
        int link = p->segment == gait_v1_SEGMENT_THIGH   ? 0
                   : p->segment == gait_v1_SEGMENT_SHANK ? 1
                   : p->segment == gait_v1_SEGMENT_FOOT  ? 2
                                                         : 3;
        h->segment[h->n_segments].link = link;
        h->segment[h->n_segments].length_m = p->length_m;
        h->segment[h->n_segments].seg = (gait_dyn_segment){ p->mass_kg, p->com_fraction, 0.0,
                                                             p->inertia_kgm2 };
        h->n_segments++;
    }
}

/* The prosthetic side's links (0 thigh, 1 shank, 2 foot) the hints give:
 * the returned mask, bit l for leg[l]. A 9-link prosthetic foot (ankle ->
 * MTP) and toes (MTP -> tip) become the 7-link foot (ankle -> tip,
 * gait_dyn_segment_join); toes without a foot are not used. */
static unsigned prosthetic_leg(const gd_body_hints *h, gait_dyn_segment leg[3])
{
    unsigned mask = 0;
    if (h->prosthetic_side < 0)
        return 0;
    int have_foot = -1, have_toes = -1;
    for (unsigned i = 0; i < h->n_segments; i++) {
        int l = h->segment[i].link;
        if (l <= 1) {
            leg[l] = h->segment[i].seg;
            mask |= 1u << l;
        } else if (l == 2) {
            have_foot = (int)i;
        } else {
            have_toes = (int)i;
        }
    }
    if (have_foot >= 0) {
        gait_dyn_segment f = h->segment[have_foot].seg;
        /* StreamInfo's checks make both valid (masses, lengths > 0) */
        if (have_toes >= 0)
            (void)gait_dyn_segment_join(&h->segment[have_foot].seg, h->segment[have_foot].length_m,
                                        &h->segment[have_toes].seg, h->segment[have_toes].length_m, &f,
                                        NULL);
        leg[2] = f;
        mask |= 1u << 2;
    }
    return mask;
}

void gd_fit_body(const gd_body_hints *h, gait_fit_body *b)
{
    gait_fit_body_default(b);
    b->variant = h->model == 5 ? 5 : 7;
    b->mass_kg = h->body_mass_kg >= 10.0 && h->body_mass_kg <= 400.0 ? h->body_mass_kg : 0.0;
    gait_dyn_segment pl[3];
    unsigned mask = prosthetic_leg(h, pl);
    if (!mask)
        return;
    b->prosthetic_side = h->prosthetic_side == 0 ? GAIT_SIDE_LEFT : GAIT_SIDE_RIGHT;
    b->prosthetic_mask = mask;
    for (int l = 0; l < GAIT_FIT_N_LINKS; l++)
        if (mask & (1u << l))
            b->prosthetic[l] = (gait_fit_prosthetic_segment){ pl[l].mass, pl[l].com_long, pl[l].inertia };
}

int gd_kinetics_body(const gd_body_hints *h, const gait_stride *st, gait_dyn_body *body,
                     int *prosthesis, gait_error *err)
{
    double height = h->height_m;
    if (!(height > 0.0)) {
        /* the stride's stature, as the signature's */
        gait_body_dims bd;
        gait_stride_body_dims(st, &bd);
        height = gait_body_dims_stature(&bd);
    }
    if (!(height >= 0.5 && height <= 2.5))
        return gait_error_set(err, GAIT_ENODATA, "kinetics: stature %g m unknown or implausible",
                              height);
    double mass = h->body_mass_kg > 0.0 ? h->body_mass_kg : 70.0;
    gait_dyn_body b;
    int rc = gait_dyn_body_default(&b, 7, 2, height, mass, err);
    if (rc)
        return rc;
    gait_dyn_segment pl[3];
    unsigned mask = prosthetic_leg(h, pl);
    int used = mask != 0;
    if (h->prosthetic_side >= 0) {
        gait_dyn_segment *leg = b.leg[h->prosthetic_side];
        for (int l = 0; l < 3; l++)
            if (mask & (1u << l))
                leg[l] = pl[l];
        double sum = b.trunk.mass;
        for (int s = 0; s < 2; s++)
            for (size_t l = 0; l < b.n_links; l++)
                sum += b.leg[s][l].mass;
        /* the given body mass holds the prosthesis; without one, the sum */
        b.mass = h->body_mass_kg > 0.0 && h->body_mass_kg >= sum ? h->body_mass_kg : sum;
        if ((rc = gait_dyn_body_check(&b, err)))
            return rc;
    }
    *body = b;
    *prosthesis = used;
    return GAIT_OK;
}

void gd_kinetics_nan(gait_v1_StrideKinetics *k)
{
    for (int s = 0; s < 2; s++)
        k->j2_hip[s] = k->j2_knee[s] = k->j2_ankle[s] = k->work_pos[s] = k->work_neg[s] = NAN;
    k->j3_total = k->j4_total = k->com_loss = NAN;
    k->prosthesis = false;
    k->measured = 0.0f;
}

int gd_kinetics_fill(gait_dyn_stride_work *w, const gd_body_hints *h, const gait_stride *st,
                     const double *grf, gait_v1_StrideKinetics *k, gait_error *err)
{
    gd_kinetics_nan(k);
    gait_dyn_body body;
    int pro = 0;
    int rc = gd_kinetics_body(h, st, &body, &pro, err);
    double ev[GAIT_DYN_N_SIG_ENERGY];
    gait_dyn_stride_summary s;
    if (!rc)
        rc = gait_dyn_stride_energy_body(w, st, &body, grf, ev, &s, err);
    if (rc)
        return rc;
    const double M = body.mass;
    /* a leg down without a force (a lower-body set off the plates, no
     * trunk to estimate it by) beyond GAIT_DYN_NO_FORCE_MAX of the stride:
     * core gives its figures and the totals as NaN; both: nothing known */
    if ((s.legs_unknown & 3u) == 3u)
        return gait_error_set(err, GAIT_ENODATA, "kinetics: both feet down without a force "
                              "(%zu and %zu of %zu samples): no trunk to estimate it by, no "
                              "plate under them", s.no_force[0], s.no_force[1], st->n_raw);
    for (int sd = 0; sd < 2; sd++) {
        k->j2_hip[sd] = (float)(s.joint[sd][GAIT_DYN_HIP].crit.J2 / M);
        k->j2_knee[sd] = (float)(s.joint[sd][GAIT_DYN_KNEE].crit.J2 / M);
        k->j2_ankle[sd] = (float)(s.joint[sd][GAIT_DYN_ANKLE].crit.J2 / M);
        double wp = 0.0, wn = 0.0;
        for (int j = 0; j < 3; j++) {
            wp += s.joint[sd][j].work_pos;
            wn += s.joint[sd][j].work_neg;
        }
        k->work_pos[sd] = (float)(wp / M);
        k->work_neg[sd] = (float)(wn / M);
    }
    k->j3_total = (float)ev[3];
    k->j4_total = (float)ev[4];
    k->com_loss = (float)ev[7];
    k->prosthesis = pro != 0;
    /* the feet down whose force was measured, over all the feet down */
    const gait_dyn_result *r = gait_dyn_stride_work_result(w);
    size_t down = 0, meas = 0;
    for (size_t i = 0; r && i < r->n_frames * 2; i++) {
        down += r->source[i] != GAIT_DYN_SRC_NONE;
        meas += r->source[i] == GAIT_DYN_SRC_PLATE;
    }
    down += s.no_force[0] + s.no_force[1]; /* down without a force: not measured either */
    k->measured = down ? (float)((double)meas / (double)down) : 0.0f;
    return GAIT_OK;
}
