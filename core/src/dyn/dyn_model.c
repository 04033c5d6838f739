/* Segment parameters for inverse dynamics from a body-model spec
 * (gait/model.h): the tables (de Leva, Dempster/Winter) and per-side
 * overrides such as a stump-prosthesis shank. */
#include <math.h>
#include <string.h>

#include "gait/invdyn.h"
#include "gait/model.h"

/* A model segment's COM, given in its local frame (origin at the proximal
 * joint), as fractions of the proximal -> distal vector u (local). */
static void to_fractions(const gait_segment_params *p, const double u[2], gait_dyn_segment *o)
{
    double uu = u[0] * u[0] + u[1] * u[1];
    o->mass = p->mass;
    o->inertia = p->inertia;
    /* c = l u + q perp(u): l = c.u / |u|^2, q = c.perp(u) / |u|^2, perp(u) = (-u_y, u_x) */
    o->com_long = (p->com[0] * u[0] + p->com[1] * u[1]) / uu;
    o->com_perp = (-p->com[0] * u[1] + p->com[1] * u[0]) / uu;
}

int gait_dyn_body_from_model(const struct gait_model_spec *spec, gait_side leg1_side,
                             gait_dyn_body *out, gait_error *err)
{
    if (!spec || !out)
        return gait_error_set(err, GAIT_EINVAL, "dyn body from model: NULL argument");
    if (leg1_side != GAIT_SIDE_LEFT && leg1_side != GAIT_SIDE_RIGHT)
        return gait_error_set(err, GAIT_EINVAL, "dyn body from model: leg 1 side %d",
                              (int)leg1_side);
    size_t nl;
    switch (spec->variant) {
    case GAIT_MODEL_5LINK: nl = 2; break;
    case GAIT_MODEL_7LINK: nl = 3; break;
    case GAIT_MODEL_9LINK: nl = 4; break;
    default:
        return gait_error_set(err, GAIT_EINVAL, "dyn body from model: variant %d",
                              (int)spec->variant);
    }
    gait_dyn_body b;
    memset(&b, 0, sizeof b);
    b.n_links = nl;
    b.gravity = spec->gravity;
    static const int segs[2][GAIT_DYN_MAX_LINKS] = {
        { GAIT_SEG_THIGH1, GAIT_SEG_SHANK1, GAIT_SEG_FOOT1, GAIT_SEG_TOE1 },
        { GAIT_SEG_THIGH2, GAIT_SEG_SHANK2, GAIT_SEG_FOOT2, GAIT_SEG_TOE2 },
    };
    double sum = 0.0;
    for (int leg = 0; leg < 2; leg++) {
        int side = (leg == 0) == (leg1_side == GAIT_SIDE_LEFT) ? 0 : 1;
        for (size_t i = 0; i < nl; i++) {
            const gait_segment_params *p = &spec->seg[segs[leg][i]];
            if (!(p->length > 0.0) || !isfinite(p->length))
                return gait_error_set(err, GAIT_EINVAL, "dyn body from model: %s length %g m",
                                      gait_segment_name(segs[leg][i]), p->length);
            double u[2] = { p->length, 0.0 };
            if (i == 2) {
                /* foot: ankle -> distal end of the sole (toe tip, MTP with 9 links) */
                u[0] = p->heel[0] + p->length;
                u[1] = p->heel[1];
            }
            to_fractions(p, u, &b.leg[side][i]);
            sum += p->mass;
        }
    }
    const gait_segment_params *t = &spec->seg[GAIT_SEG_TRUNK];
    double ut[2] = { t->length, 0.0 };
    if (!(t->length > 0.0))
        return gait_error_set(err, GAIT_EINVAL, "dyn body from model: trunk length %g m",
                              t->length);
    to_fractions(t, ut, &b.trunk);
    sum += t->mass;
    b.mass = sum;
    int rc = gait_dyn_body_check(&b, err);
    if (rc)
        return rc;
    *out = b;
    return GAIT_OK;
}

int gait_dyn_body_default(gait_dyn_body *out, int variant, int table, double height_m,
                          double mass_kg, gait_error *err)
{
    if (!out)
        return gait_error_set(err, GAIT_EINVAL, "dyn body: NULL output");
    if (variant != 5 && variant != 7 && variant != 9)
        return gait_error_set(err, GAIT_EINVAL, "dyn body: variant %d (5, 7 or 9 links)",
                              variant);
    if (table < 0 || table > 2)
        return gait_error_set(err, GAIT_EINVAL, "dyn body: table %d (0, 1 or 2)", table);
    gait_model_spec sp;
    int rc = gait_model_spec_default(&sp, (gait_model_variant)variant, GAIT_CONTACT_FLOATING,
                                     (gait_bsp_table)table, height_m, mass_kg, err);
    if (rc)
        return rc;
    gait_dyn_body b;
    rc = gait_dyn_body_from_model(&sp, GAIT_SIDE_LEFT, &b, err);
    if (rc)
        return rc;
    if (mass_kg > b.mass)
        b.mass = mass_kg;
    *out = b;
    return GAIT_OK;
}
