/* A synthetic stride for the fitting tests and benchmark: normal-gait
 * segment angles (periodic cubic through keypoints after Winter's normal
 * sagittal curves), both sides (the other half a cycle later), raw joint
 * positions by forward kinematics of the measured-length chain. */
#ifndef FIT_SYNTH_H
#define FIT_SYNTH_H

#include "gait/kin.h"

/* Right stride, 1.1 s, raw at 100 Hz, events: foot off 0.62, opposite off
 * 0.12, opposite strike 0.5. Thigh 0.42 m, shank 0.42 m, foot 0.25 m. */
void fit_synth_stride(gait_stride *s);

#endif
