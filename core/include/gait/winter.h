/* gaitid core: D. A. Winter's Table A.1 (Biomechanics and Motor Control of
 * Human Movement): raw 2D sagittal marker coordinates of one walking stride
 * (GAIT_DATA/bmc/WinterTableA1.txt).
 *
 * Layout, blank separated:
 *   line 1  'FRAME' 'TIME' '<marker>' ... (quoted labels: 'RIB CAGE',
 *           'RIGHT HIP', 'RIGHT KNEE', 'RIGHT FIBULA', 'RIGHT ANKLE',
 *           'RIGHT HEEL', 'RIGHT MT5', 'RIGHT TOE')
 *   line 2  'N' 'S' 'X' 'Y' 'X' 'Y' ... (units line, not used)
 *   then    frame, time in s, X and Y in cm for each marker.
 * The trial has one point per marker, labelled as in the file, in metres:
 * x = X (progression), y = Y (up), z = 0; up axis +Y; rate from the time
 * column ((frames - 1) / time span; the table is at about 70 Hz, its times
 * rounded to 1 ms); start time the first TIME; source "winter".
 */
#ifndef GAIT_WINTER_H
#define GAIT_WINTER_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/trial.h"

#ifdef __cplusplus
extern "C" {
#endif

int gait_winter_read(const char *path, gait_trial **out, gait_error *err);
int gait_winter_read_mem(const void *buf, size_t len, const char *name, gait_trial **out,
                         gait_error *err);

#ifdef __cplusplus
}
#endif

#endif
