/* Per-leg features of a stride, for telling which leg deviates
 * (gait/deviation.h). */
#include <math.h>

#include "gait/deviation.h"
#include "gait/kin.h"

void gait_dev_leg_features(const struct gait_stride *s, double out[2][GAIT_DEV_LEG_N])
{
    for (int leg = 0; leg < 2; leg++)
        for (int f = 0; f < GAIT_DEV_LEG_N; f++)
            out[leg][f] = NAN;
    if (!s)
        return;
    int own = s->side == GAIT_SIDE_LEFT ? 0 : 1;
    for (int leg = 0; leg < 2; leg++) {
        /* knee flexion range over the stride: one full cycle of either leg */
        const double *knee = s->joint_deg[leg ? GAIT_ANGLE_KNEE_R : GAIT_ANGLE_KNEE_L];
        double lo = INFINITY, hi = -INFINITY;
        for (int t = 0; t < GAIT_STRIDE_POINTS; t++)
            if (isfinite(knee[t])) {
                lo = fmin(lo, knee[t]);
                hi = fmax(hi, knee[t]);
            }
        out[leg][GAIT_LEGF_KNEE_ROM] = hi >= lo ? hi - lo : NAN;
        /* stance: own leg from its strike (0) to its toe off; the opposite
         * leg from its strike to its toe off in the next cycle, the stride's
         * opposite toe off + 1 (steady walking) */
        double st = leg == own ? s->foot_off : s->opp_foot_off + 1.0 - s->opp_foot_strike;
        out[leg][GAIT_LEGF_STANCE] = isfinite(st) && st > 0.0 && st < 1.0 ? st : NAN;
    }
}
