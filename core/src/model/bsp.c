/* Body-segment parameters from height and mass: gait_model_spec_default.
 *
 * Sources (fractions; the same numbers are in ../shared/data/bmc/BSP_*.txt,
 * from repository BMClab/BMC, CC BY 4.0):
 *  - P. de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment inertia
 *    parameters", J Biomech 29 (1996) 1223-1230, Table 4: mass fraction,
 *    COM position and radii of gyration as fractions of the segment length,
 *    and the mean segment lengths (mm) of the reference subjects (male
 *    stature 1741 mm, female 1735 mm), used here as fractions of height.
 *    The sagittal-plane radius is the one de Leva calls "transverse" (about
 *    the medio-lateral axis; his "sagittal" radius is about the
 *    antero-posterior axis).
 *  - D. A. Winter, Biomechanics and Motor Control of Human Movement,
 *    Table 4.1 (after Dempster 1955): mass fraction, COM from the proximal
 *    end, radius of gyration about the COM; segment lengths from Winter's
 *    Fig. 4.1 (Drillis and Contini): greater trochanter 0.530 H, knee
 *    0.285 H, ankle 0.039 H, shoulder 0.818 H, foot length 0.152 H.
 *
 * Assumptions (documented, overridable per segment): the heel lies 0.2 foot
 * lengths behind the ankle, the ankle 0.039 H above the sole (Winter Fig.
 * 4.1) for both tables; for 9 links the metatarsophalangeal joint (MTP) is
 * at 0.75 of the heel-toe length and the toes carry 15 % of the foot mass
 * (a uniform rod from MTP to toe tip), the rest keeping the foot's overall
 * COM and inertia. De Leva's HAT is assembled from head (VERT-CERV), trunk
 * (CERV-MIDH), and both arms hanging from the shoulder joint placed at the
 * suprasternale level (SUPR-MIDH above the hip), all on the trunk axis, with
 * the parallel-axis theorem; its length (hip to trunk top) is CERV-MIDH.
 * Dempster/Winter's HAT is Winter's HAT row, greater trochanter to
 * glenohumeral joint, COM 0.626 from the trochanter.
 */
#include <math.h>
#include <string.h>

#include "model/model_int.h"

/* One longitudinal segment: mass fraction, COM from the proximal end as a
 * fraction of its length, sagittal radius of gyration about the COM as a
 * fraction of its length, length as a fraction of height. */
typedef struct bsp_row {
    double mass, com, rg, len;
} bsp_row;

typedef struct bsp_table {
    bsp_row thigh, shank, foot; /* foot: com and rg along heel-toe (de Leva) */
    /* HAT pieces (de Leva) */
    bsp_row head, trunk, uarm, farm, hand;
    double supr_midh; /* SUPR-MIDH length / height (shoulder level) */
} bsp_table;

/* de Leva 1996 Table 4. Lengths: mean lengths (mm) over stature (mm).
 * Head = "Head 2" VERT-CERV (COM from VERT), trunk = "Trunk 2" CERV-MIDH
 * (COM from CERV), hand WJC-MET3, shank KJC-AJC, foot HEEL-TTIP. */
static const bsp_table deleva_male = {
    .thigh = {0.1416, 0.4095, 0.329, 422.2 / 1741.0},
    .shank = {0.0433, 0.4395, 0.246, 434.0 / 1741.0},
    .foot = {0.0137, 0.4415, 0.245, 258.1 / 1741.0},
    .head = {0.0694, 0.5002, 0.315, 242.9 / 1741.0},
    .trunk = {0.4346, 0.5138, 0.306, 603.3 / 1741.0},
    .uarm = {0.0271, 0.5772, 0.269, 281.7 / 1741.0},
    .farm = {0.0162, 0.4574, 0.265, 268.9 / 1741.0},
    .hand = {0.0061, 0.7900, 0.513, 86.2 / 1741.0},
    .supr_midh = 531.9 / 1741.0,
};

static const bsp_table deleva_female = {
    .thigh = {0.1478, 0.3612, 0.364, 368.5 / 1735.0},
    .shank = {0.0481, 0.4352, 0.263, 432.3 / 1735.0},
    .foot = {0.0129, 0.4014, 0.279, 228.3 / 1735.0},
    .head = {0.0668, 0.4841, 0.295, 243.7 / 1735.0},
    .trunk = {0.4257, 0.4964, 0.292, 614.8 / 1735.0},
    .uarm = {0.0255, 0.5754, 0.260, 275.1 / 1735.0},
    .farm = {0.0138, 0.4559, 0.257, 264.3 / 1735.0},
    .hand = {0.0056, 0.7474, 0.454, 78.0 / 1735.0},
    .supr_midh = 529.3 / 1735.0,
};

/* Dempster via Winter Table 4.1: thigh GTR-KJC, leg KJC-MMAL, foot
 * LMAL-MT2 (COM halfway, rg 0.475 of LMAL-MT2), HAT GTR-SJC. */
static const bsp_row dw_thigh = {0.100, 0.433, 0.323, 0.530 - 0.285};
static const bsp_row dw_shank = {0.0465, 0.433, 0.302, 0.285 - 0.039};
static const bsp_row dw_foot = {0.0145, 0.5, 0.475, 0.152};
static const bsp_row dw_hat = {0.678, 0.626, 0.496, 0.818 - 0.530};

#define ANKLE_HEIGHT 0.039 /* x H, Winter Fig. 4.1 */
#define HEEL_BACK 0.2      /* x foot length behind the ankle (assumed) */
#define MTP_AT 0.75        /* x foot length from the heel (assumed) */
#define TOE_MASS 0.15      /* toes' share of the foot mass (assumed) */

static void longseg(gait_segment_params *p, const bsp_row *r, double H, double M)
{
    memset(p, 0, sizeof *p);
    p->mass = r->mass * M;
    p->length = r->len * H;
    p->com[0] = r->com * p->length;
    p->com[1] = 0.0;
    double rg = r->rg * p->length;
    p->inertia = p->mass * rg * rg;
}

/* HAT from head, trunk and two arms on one vertical line through the hip
 * (heights above MIDH): m = sum m_k, c = sum m_k y_k / m,
 * I = sum m_k (rg_k^2 + (y_k - c)^2). */
static void deleva_hat(gait_segment_params *p, const bsp_table *t, double H, double M)
{
    double ys[5], ms[5], rs[5];
    double Lt = t->trunk.len * H, Lh = t->head.len * H;
    double Lu = t->uarm.len * H, Lf = t->farm.len * H, Lw = t->hand.len * H;
    double sj = t->supr_midh * H;
    ms[0] = t->trunk.mass * M;
    ys[0] = Lt * (1.0 - t->trunk.com); /* COM measured from CERV (top) */
    rs[0] = t->trunk.rg * Lt;
    ms[1] = t->head.mass * M;
    ys[1] = Lt + Lh * (1.0 - t->head.com); /* from VERT (top) */
    rs[1] = t->head.rg * Lh;
    ms[2] = 2.0 * t->uarm.mass * M;
    ys[2] = sj - t->uarm.com * Lu;
    rs[2] = t->uarm.rg * Lu;
    ms[3] = 2.0 * t->farm.mass * M;
    ys[3] = sj - Lu - t->farm.com * Lf;
    rs[3] = t->farm.rg * Lf;
    ms[4] = 2.0 * t->hand.mass * M;
    ys[4] = sj - Lu - Lf - t->hand.com * Lw;
    rs[4] = t->hand.rg * Lw;
    double m = 0.0, my = 0.0;
    for (int k = 0; k < 5; k++) {
        m += ms[k];
        my += ms[k] * ys[k];
    }
    double c = my / m, I = 0.0;
    for (int k = 0; k < 5; k++)
        I += ms[k] * (rs[k] * rs[k] + (ys[k] - c) * (ys[k] - c));
    memset(p, 0, sizeof *p);
    p->mass = m;
    p->length = Lt;
    p->com[0] = c;
    p->inertia = I;
}

/* Foot in its local frame (origin ankle, first axis along the sole towards
 * the toes): heel (-b, -h), toe tip (Lf - b, -h). */
static void foot(gait_segment_params *p, double mass, double Lf, double H, double com_x,
                 double com_y, double I)
{
    memset(p, 0, sizeof *p);
    p->mass = mass;
    p->length = Lf;
    p->heel[0] = -HEEL_BACK * Lf;
    p->heel[1] = -ANKLE_HEIGHT * H;
    p->com[0] = com_x;
    p->com[1] = com_y;
    p->inertia = I;
}

/* Split a whole foot into rear foot (heel to MTP) and toes (MTP to tip)
 * keeping total mass, COM and inertia about the COM. */
static void split_toes(gait_segment_params *f, gait_segment_params *t)
{
    double Lf = f->length, Lt = (1.0 - MTP_AT) * Lf;
    double m = f->mass, mt = TOE_MASS * m, mr = m - mt;
    double mtp[2] = {f->heel[0] + MTP_AT * Lf, f->heel[1]};
    double ct[2] = {mtp[0] + 0.5 * Lt, mtp[1]}; /* toes' COM, foot frame */
    double cr[2] = {(m * f->com[0] - mt * ct[0]) / mr, (m * f->com[1] - mt * ct[1]) / mr};
    double It = mt * Lt * Lt / 12.0;
    double dr2 = (cr[0] - f->com[0]) * (cr[0] - f->com[0]) + (cr[1] - f->com[1]) * (cr[1] - f->com[1]);
    double dt2 = (ct[0] - f->com[0]) * (ct[0] - f->com[0]) + (ct[1] - f->com[1]) * (ct[1] - f->com[1]);
    double Ir = f->inertia - It - mr * dr2 - mt * dt2;
    if (Ir < 0.25 * f->inertia) /* keep the rear foot physical */
        Ir = 0.25 * f->inertia;
    memset(t, 0, sizeof *t);
    t->mass = mt;
    t->length = Lt;
    t->com[0] = 0.5 * Lt;
    t->inertia = It;
    f->mass = mr;
    f->length = MTP_AT * Lf;
    f->com[0] = cr[0];
    f->com[1] = cr[1];
    f->inertia = Ir;
}

void gait_model_segment_lump_distal(gait_segment_params *p, double mass)
{
    double m0 = p->mass, c0 = p->com[0], L = p->length;
    double m = m0 + mass, c = (m0 * c0 + mass * L) / m;
    p->inertia += m0 * (c0 - c) * (c0 - c) + mass * (L - c) * (L - c);
    p->mass = m;
    p->com[0] = c;
}

int gait_model_spec_default(gait_model_spec *spec, gait_model_variant variant,
                            gait_model_contact contact, gait_bsp_table table, double height_m,
                            double mass_kg, gait_error *err)
{
    if (!spec)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_spec_default: NULL spec");
    if (variant != GAIT_MODEL_5LINK && variant != GAIT_MODEL_7LINK && variant != GAIT_MODEL_9LINK)
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_spec_default: unknown variant %d (5, 7 or 9 links)",
                              (int)variant);
    if (contact != GAIT_CONTACT_PINNED && contact != GAIT_CONTACT_FLOATING)
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_spec_default: unknown contact configuration %d",
                              (int)contact);
    if (table != GAIT_BSP_DELEVA_MALE && table != GAIT_BSP_DELEVA_FEMALE &&
        table != GAIT_BSP_DEMPSTER_WINTER)
        return gait_error_set(err, GAIT_EINVAL, "gait_model_spec_default: unknown table %d",
                              (int)table);
    if (!isfinite(height_m) || !(height_m > 0.3) || height_m > 3.0)
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_spec_default: height %g m outside (0.3, 3]", height_m);
    if (!isfinite(mass_kg) || !(mass_kg > 1.0) || mass_kg > 500.0)
        return gait_error_set(err, GAIT_EINVAL,
                              "gait_model_spec_default: mass %g kg outside (1, 500]", mass_kg);

    gait_model_spec s;
    memset(&s, 0, sizeof s);
    s.variant = variant;
    s.contact = contact;
    s.contact_torque_input = 1;
    s.contact_fraction = 0.5;
    s.gravity = 9.81;
    double H = height_m, M = mass_kg;
    gait_segment_params th, sh, ft, hat;
    if (table == GAIT_BSP_DEMPSTER_WINTER) {
        longseg(&hat, &dw_hat, H, M);
        longseg(&th, &dw_thigh, H, M);
        longseg(&sh, &dw_shank, H, M);
        double Lf = dw_foot.len * H, h = ANKLE_HEIGHT * H;
        /* LMAL (ankle, origin) to MT2 head (taken at the MTP on the sole). */
        double mt2[2] = {(MTP_AT - HEEL_BACK) * Lf, -h};
        double d = sqrt(mt2[0] * mt2[0] + mt2[1] * mt2[1]);
        double mf = dw_foot.mass * M, rg = dw_foot.rg * d;
        foot(&ft, mf, Lf, H, dw_foot.com * mt2[0], dw_foot.com * mt2[1], mf * rg * rg);
    } else {
        const bsp_table *t = table == GAIT_BSP_DELEVA_MALE ? &deleva_male : &deleva_female;
        deleva_hat(&hat, t, H, M);
        longseg(&th, &t->thigh, H, M);
        longseg(&sh, &t->shank, H, M);
        double Lf = t->foot.len * H, mf = t->foot.mass * M, rg = t->foot.rg * Lf;
        /* COM on the heel-toe line at com * Lf from the heel. */
        foot(&ft, mf, Lf, H, -HEEL_BACK * Lf + t->foot.com * Lf, -ANKLE_HEIGHT * H,
             mf * rg * rg);
    }
    s.seg[GAIT_SEG_TRUNK] = hat;
    s.seg[GAIT_SEG_THIGH1] = s.seg[GAIT_SEG_THIGH2] = th;
    s.seg[GAIT_SEG_SHANK1] = s.seg[GAIT_SEG_SHANK2] = sh;
    if (variant == GAIT_MODEL_5LINK) {
        /* Without feet, the foot mass is lumped at the ankle, inertia
         * moved there by the parallel-axis theorem, so that the total mass
         * is the subject's. */
        for (int side = 0; side < 2; side++)
            gait_model_segment_lump_distal(&s.seg[GAIT_SEG_SHANK1 + side], ft.mass);
    } else {
        s.seg[GAIT_SEG_FOOT1] = s.seg[GAIT_SEG_FOOT2] = ft;
        if (variant == GAIT_MODEL_9LINK) {
            gait_segment_params f = ft, t;
            split_toes(&f, &t);
            s.seg[GAIT_SEG_FOOT1] = s.seg[GAIT_SEG_FOOT2] = f;
            s.seg[GAIT_SEG_TOE1] = s.seg[GAIT_SEG_TOE2] = t;
        }
    }
    *spec = s;
    return GAIT_OK;
}
