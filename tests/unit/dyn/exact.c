#include <string.h>

#include "exact.h"


static void perp(const double r[2], double o[2])
{
    o[0] = -r[1];
    o[1] = r[0];
}

/* a_P = a_ref + alpha perp(P - ref) - omega^2 (P - ref), both points on seg */
static void acc_on(const double *zd, const double *zdd, int seg, const double aref[2],
                   const double pref[2], const double p[2], double out[2])
{
    double r[2] = { p[0] - pref[0], p[1] - pref[1] }, q[2];
    perp(r, q);
    out[0] = aref[0] + zdd[seg] * q[0] - zd[seg] * zd[seg] * r[0];
    out[1] = aref[1] + zdd[seg] * q[1] - zd[seg] * zd[seg] * r[1];
}

const int exact_leg_seg[2][4] = {
    { GAIT_SEG_THIGH1, GAIT_SEG_SHANK1, GAIT_SEG_FOOT1, GAIT_SEG_TOE1 },
    { GAIT_SEG_THIGH2, GAIT_SEG_SHANK2, GAIT_SEG_FOOT2, GAIT_SEG_TOE2 },
};
const int exact_leg_pt[2][5] = {
    { GAIT_PT_HIP, GAIT_PT_KNEE1, GAIT_PT_ANKLE1, GAIT_PT_MTP1, GAIT_PT_TOE1 },
    { GAIT_PT_HIP, GAIT_PT_KNEE2, GAIT_PT_ANKLE2, GAIT_PT_MTP2, GAIT_PT_TOE2 },
};

int exact_state(const gait_model *m, gait_model_data *d, const double *z, const double *zd,
                const double *zdd, exact *e)
{
    gait_error err;
    if (gait_model_points(m, d, z, e->pts, &err) != 0)
        return -1;
    size_t nseg = gait_model_nseg(m);
    size_t nl = nseg == 5 ? 2 : nseg == 7 ? 3 : 4;
    double ahip[2];
    if (gait_model_get_contact(m) == GAIT_CONTACT_FLOATING) {
        ahip[0] = zdd[nseg];
        ahip[1] = zdd[nseg + 1];
    } else {
        /* the contact point is fixed: walk up the stance leg */
        double a0[2] = { 0, 0 }, a1[2], a2[2];
        const double *C = e->pts[GAIT_PT_CONTACT];
        if (nl == 2) {
            acc_on(zd, zdd, GAIT_SEG_SHANK1, a0, C, e->pts[GAIT_PT_KNEE1], a1);
        } else {
            acc_on(zd, zdd, GAIT_SEG_FOOT1, a0, C, e->pts[GAIT_PT_ANKLE1], a2);
            acc_on(zd, zdd, GAIT_SEG_SHANK1, a2, e->pts[GAIT_PT_ANKLE1], e->pts[GAIT_PT_KNEE1], a1);
        }
        acc_on(zd, zdd, GAIT_SEG_THIGH1, a1, e->pts[GAIT_PT_KNEE1], e->pts[GAIT_PT_HIP], ahip);
    }
    acc_on(zd, zdd, GAIT_SEG_TRUNK, ahip, e->pts[GAIT_PT_HIP], e->pts[GAIT_PT_SEG_COM0], e->acom[0]);
    for (int L = 0; L < 2; L++) {
        double aprox[2] = { ahip[0], ahip[1] };
        for (size_t i = 0; i < nl; i++) {
            int sg = exact_leg_seg[L][i];
            const double *O = e->pts[exact_leg_pt[L][i]];
            acc_on(zd, zdd, sg, aprox, O, e->pts[GAIT_PT_SEG_COM0 + sg], e->acom[sg]);
            if (i + 1 < nl) {
                double an[2];
                acc_on(zd, zdd, sg, aprox, O, e->pts[exact_leg_pt[L][i + 1]], an);
                aprox[0] = an[0];
                aprox[1] = an[1];
            }
        }
    }
    return 0;
}

/* Link states of model leg L (0 = leg 1) for gait_dyn_chain. */
void exact_leg_states(size_t nl, const exact *e, const double *zd, const double *zdd, int L,
                      gait_dyn_link_state *st)
{
    for (size_t i = 0; i < nl; i++) {
        int sg = exact_leg_seg[L][i];
        int pd = (i + 1 < nl) ? exact_leg_pt[L][i + 1] : (nl == 2 ? exact_leg_pt[L][2] : exact_leg_pt[L][4]);
        if (nl == 3 && i == 2)
            pd = exact_leg_pt[L][4];
        memcpy(st[i].prox, e->pts[exact_leg_pt[L][i]], sizeof st[i].prox);
        memcpy(st[i].dist, e->pts[pd], sizeof st[i].dist);
        st[i].com_acc[0] = e->acom[sg][0];
        st[i].com_acc[1] = e->acom[sg][1];
        st[i].omega = zd[sg];
        st[i].alpha = zdd[sg];
    }
}

/* Whole-body external load the motion needs: F = sum m (a - g),
 * M0 = sum [I alpha + c x m (a - g)] (about the origin). */
void exact_whole_body_load(const gait_model_spec *sp, size_t nseg, const exact *e,
                           const double *zdd, double ext[3])
{
    ext[0] = ext[1] = ext[2] = 0.0;
    for (size_t k = 0; k < nseg; k++) {
        const gait_segment_params *p = &sp->seg[k];
        double f[2] = { p->mass * e->acom[k][0], p->mass * (e->acom[k][1] + sp->gravity) };
        const double *c = e->pts[GAIT_PT_SEG_COM0 + k];
        ext[0] += f[0];
        ext[1] += f[1];
        ext[2] += p->inertia * zdd[k] + c[0] * f[1] - c[1] * f[0];
    }
}

