/* `gait bridge --qtm`'s force plates: the samples QTM streams per plate
 * (qrt_force) into each frame's plates in the lab (gait/v1 Frame.plates:
 * the ground's reaction on the walker, its centre of pressure), averaged
 * over the frame's interval as the analysis of a recording resamples its
 * plates (gait_dyn_plate_mean), so that a live measurement's kinetics are
 * those of its file.
 *
 * What QTM's protocol leaves unsaid, decided from the data:
 *  - the frame of the values: QTM sends them in its plate's frame or in
 *    the lab's, as its Force data setting says (Local by default), and
 *    does not tell which. With mode QPL_AUTO the first loaded sample
 *    (|F| >= QPL_DECIDE_N) of each plate decides: the frame in which its
 *    centre of pressure lies on the plate (within QPL_MARGIN_M of the
 *    plate's outline and surface); both (a plate at the lab's origin, its
 *    axes the lab's): the plate's, QTM's default; neither: not yet, the
 *    frame's plate dropped and counted;
 *  - the force's direction: QTM gives the force on the plate, its
 *    documents say; the reaction on the walker points up, and the sign
 *    that makes the decided sample's vertical force upward is kept for
 *    the measurement.
 *  - the time of a sample: a frame's samples are taken to begin at the
 *    frame (sample numbers count at the plate's rate from the first
 *    packet's first sample, frame numbers at the capture rate from its
 *    frame), as a C3D file's analog samples of a frame do. A frame's
 *    interval reaching past the samples received is cut there (counted).
 * A plate's centre of pressure in its own frame is taken from the centre
 * of its surface (QTM's Origin, the offset of the plate's sensors, is not
 * in the RT parameters), then put on the surface.
 * No allocation: the state is a plain struct, its rings inside. */
#ifndef GAIT_CLIENT_QTMFORCE_H
#define GAIT_CLIENT_QTMFORCE_H

#include <stdint.h>

#include "gait/trial.h"
#include "qtmrt.h"

#define QPL_RING 1024        /* samples kept per plate */
#define QPL_DECIDE_N 100.0   /* N: a sample that decides a plate's frame */
#define QPL_MARGIN_M 0.05    /* m: a centre of pressure this far off its plate still on it */
#define QPL_LOADED_N 10.0    /* N: a sample below this (upward) has no centre of pressure */

typedef enum { QPL_AUTO = 0, QPL_PLATE, QPL_LAB } qpl_mode;

typedef struct qpl_plate {
    int frame;       /* -1 undecided, QPL_PLATE or QPL_LAB */
    double sign;     /* +1, or -1 (QTM gave the force on the plate); 0 undecided */
    int geom;        /* R, c, n, half from its corners */
    double R[9], c[3], n[3], half[2];
    double rate_hz;
    int have_origin; /* its first samples seen: s0 at frame f0 */
    int64_t s0;
    uint32_t f0;
    int64_t latest;  /* the latest sample number received */
    int64_t num[QPL_RING]; /* the samples' numbers, counted on from s0 */
    float v[QPL_RING][6]; /* F (N), the application point (m), as QTM sends them */
    unsigned head, count;
} qpl_plate;

typedef struct qpl_state {
    qpl_mode mode;
    int n;                  /* the measurement's plates (qrt_params.n_plates) */
    double up[3];           /* the lab's vertical */
    double cam_rate, period; /* frame numbers' rate (QTM's capture rate); a frame's interval */
    int have_frame0;
    uint32_t frame0;        /* the first frame with a force component */
    qpl_plate p[QRT_PLATES_MAX];
    /* counted over the bridge's run (qpl_setup keeps them; zero at first) */
    unsigned long long loaded;    /* frames x plates sent with a load */
    unsigned long long undecided; /* loaded, dropped: the plate's frame not yet known */
    unsigned long long cut;       /* frames x plates whose interval the samples did not reach */
    gait_force_sample w[QPL_RING]; /* scratch: an interval's samples in the lab */
} qpl_state;

/* A measurement's plates (p's), their values taken as mode says, up the
 * lab's vertical (unit), cam_rate the rate of QTM's frame numbers (its
 * capture rate), period a streamed frame's interval (s). 0, or -1 with
 * the reason in msg (mode QPL_PLATE and a plate without its Location). */
int qpl_setup(qpl_state *s, const qrt_params *p, qpl_mode mode, const double up[3],
              double cam_rate, double period, char *msg, size_t cap);

/* Frame number frame's plates: f (NULL: the packet had no force
 * component) added to the rings, then each plate's interval around the
 * frame averaged into out[k] (force N, centre of pressure m, lab frame),
 * bit k of *mask set for a loaded plate. The plates whose frame is
 * decided now are said in note (else ""; cut at cap: 1024 bytes hold 4). */
void qpl_frame(qpl_state *s, uint32_t frame, const qrt_force *f, double out[QRT_PLATES_MAX][6],
               unsigned *mask, const qrt_params *p, char *note, size_t cap);

#endif
