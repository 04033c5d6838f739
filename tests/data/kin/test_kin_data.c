/* The kinematics pipeline on the real recordings of GAIT_DATA:
 *
 * - every Kinect run (kinect-ucalgary) that holds at least two strides of
 *   walking (a pelvis path of 1.5 m or more: two strides of a slow walker)
 *   gives strides; per-run counts are printed; the streaming pipeline (one
 *   and two strides per analysis) gives
 *   the same strides as the batch one on every run (same events to the
 *   frame, joint angles within 0.01 deg); the detected heel strikes are
 *   compared with the onsets of the "HS" gait-phase labels of the
 *   SmoothedJointAngles files (printed: those labels come in blocks of 4
 *   frames, see the report);
 * - the events of gait-pig.c3d stored by the lab (Vicon) are matched by the
 *   kinematic events within 2 frames, for gait-pig.c3d and for the raw
 *   markers of the same trial (gait-raw.c3d); force plate events agree with
 *   the stored ones within 1 frame;
 * - newwalk.c3d and the OpenSim subject01 trial: kinematic events against
 *   the force plate events (printed, within 3 frames);
 * - Winter's table: the heel strike of the right foot is found;
 * - gait-pig.c3d, a lower-body marker set: hip flexion against the pelvis
 *   axis, hip and knee against the file's own Plug-in Gait angles;
 * - the Kinect runs' body dimensions (left thigh + shank, gait_body_dims)
 *   against the recording software's leg length in the Height files: mean
 *   |difference| under 1 cm, none over 5 cm.
 *
 * Exits 77 (skip) when GAIT_DATA is absent. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gait/c3d.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "gait/kinect.h"
#include "gait/trc.h"
#include "testutil.h"

/* ---- streaming = batch ------------------------------------------------------- */

static gait_stride stream_out[64];

/* Push the joints of a trial frame by frame; compare with the batch
 * strides. Returns the worst joint angle difference (deg). */
static double stream_vs_batch(const char *name, const gait_kin_joints *j,
                              const gait_kin_options *o, const gait_kin_result *r,
                              int per_analysis)
{
    gait_kin_stream *s;
    gait_error e;
    int rc = gait_kin_stream_create(&s, o, j->rate_hz, 0.0, &e);
    GAIT_CHECK(rc == GAIT_OK, "%s: stream: %s", name, e.msg);
    if (rc != GAIT_OK)
        return NAN;
    gait_kin_stream_set_strides_per_analysis(s, per_analysis, NULL);
    size_t ng = 0, n;
    gait_stride out[4];
    gait_kin_frame f;
    for (size_t i = 0; i < j->n_frames; i++) {
        gait_kin_joints_frame(j, i, &f);
        rc = gait_kin_stream_push(s, &f, out, 4, &n, &e);
        GAIT_CHECK(rc == GAIT_OK, "%s: push frame %zu: %s", name, i, e.msg);
        for (size_t k = 0; k < n && ng < 64; k++)
            stream_out[ng++] = out[k];
    }
    do {
        gait_kin_stream_flush(s, out, 4, &n, &e);
        for (size_t k = 0; k < n && ng < 64; k++)
            stream_out[ng++] = out[k];
    } while (n > 0);
    gait_kin_stream_free(s);
    size_t nb = gait_kin_result_n_strides(r);
    GAIT_CHECK(ng == nb, "%s: stream gave %zu strides, batch %zu", name, ng, nb);
    double worst = 0;
    for (size_t i = 0; i < nb; i++) {
        const gait_stride *b = gait_kin_result_stride(r, i), *g = NULL;
        for (size_t k = 0; k < ng; k++)
            if (stream_out[k].side == b->side && stream_out[k].start_frame == b->start_frame &&
                stream_out[k].end_frame == b->end_frame)
                g = &stream_out[k];
        GAIT_CHECK(g != NULL, "%s: batch stride %zu-%zu (side %d) not streamed", name, b->start_frame,
                   b->end_frame, (int)b->side);
        if (!g)
            continue;
        GAIT_CHECK((isnan(g->foot_off) && isnan(b->foot_off)) || fabs(g->foot_off - b->foot_off) < 1e-9,
                   "%s: stride %zu foot off %g vs %g", name, b->start_frame, g->foot_off, b->foot_off);
        for (int a = 0; a < GAIT_ANGLE_COUNT; a++)
            for (int q = 0; q < GAIT_STRIDE_POINTS; q++) {
                double d = fabs(g->joint_deg[a][q] - b->joint_deg[a][q]);
                if (isfinite(d) && d > worst)
                    worst = d;
            }
    }
    GAIT_CHECK(worst < 1e-2, "%s: stream and batch angles differ by %.3g deg", name, worst);
    return worst;
}

/* ---- Kinect ----------------------------------------------------------------------- */

/* Onsets (first frame of a run) of the "HS" label per side from the
 * SmoothedJointAngles file next to a GeometricPositions file (columns 9
 * and 10: LA-GC-Phases, RA-GC-Phases). Returns -1 when absent. */
static int hs_label_onsets(const char *geom, size_t on[2][64], size_t non[2])
{
    char path[GAIT_KINECT_PATH_MAX + 32];
    const char *p = strstr(geom, "GeometricPositions");
    if (!p)
        return -1;
    snprintf(path, sizeof path, "%.*sSmoothedJointAngles%s", (int)(p - geom), geom,
             p + strlen("GeometricPositions"));
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    char line[1024];
    int prev[2] = {0, 0};
    size_t row = 0;
    non[0] = non[1] = 0;
    int header = 1, labelled = 0;
    while (fgets(line, sizeof line, f)) {
        if (header) {
            header = 0;
            labelled = strstr(line, "GC-Phases") != NULL;
            if (!labelled)
                break;
            continue;
        }
        /* fields 9 and 10 (1-based) */
        char *fld[12] = {0};
        int nf = 0;
        char *save = NULL;
        for (char *tok = strtok_r(line, ",\r\n", &save); tok && nf < 12;
             tok = strtok_r(NULL, ",\r\n", &save))
            fld[nf++] = tok;
        if (nf < 10)
            continue;
        for (int s = 0; s < 2; s++) {
            int hs = strncmp(fld[8 + s], "HS", 2) == 0;
            if (hs && !prev[s] && non[s] < 64)
                on[s][non[s]++] = row;
            prev[s] = hs;
        }
        row++;
    }
    fclose(f);
    return labelled ? 0 : -1;
}

static int cmp_dbl(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The recording software's own left leg length of a Kinect run (the
 * Height file beside it: "Left Leg CM", column 9, one row per frame, then
 * spreadsheet formulas), the median over the frames, m; NaN when absent. */
static double kinect_software_leg(const char *geom_path)
{
    char path[4096];
    const char *at = strstr(geom_path, "GeometricPositions");
    if (!at || strlen(geom_path) + 8 >= sizeof path)
        return NAN;
    snprintf(path, sizeof path, "%.*sHeight%s", (int)(at - geom_path), geom_path,
             at + strlen("GeometricPositions"));
    FILE *f = fopen(path, "r");
    if (!f)
        return NAN;
    static double v[4096];
    size_t n = 0;
    char line[512];
    int first = 1;
    while (fgets(line, sizeof line, f) && n < 4096) {
        if (first) {
            first = 0;
            continue;
        }
        if (line[0] == '=')
            break;
        char *p = line;
        for (int c = 0; c < 8 && p; c++) {
            p = strchr(p, ',');
            if (p)
                p++;
        }
        char *end;
        double x = p ? strtod(p, &end) : NAN;
        if (p && end != p && isfinite(x))
            v[n++] = x / 100.0;
    }
    fclose(f);
    if (!n)
        return NAN;
    qsort(v, n, sizeof v[0], cmp_dbl);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static void kinect_runs(void)
{
    char dir[4096];
    gait_test_data_path(dir, sizeof dir, "kinect-ucalgary");
    gait_kinect_entry *en;
    size_t n;
    gait_error e;
    int rc = gait_kinect_dataset_scan(dir, &en, &n, &e);
    GAIT_CHECK(rc == GAIT_OK, "kinect scan: %s", e.msg);
    if (rc != GAIT_OK)
        return;
    size_t runs = 0, total = 0, without = 0, exempt = 0, n_leg = 0;
    double worst = 0, leg_abs = 0, leg_max = 0;
    /* HS labels: histogram of the difference (detected - nearest onset) */
    long hist[21] = {0};
    size_t n_hs = 0, n_lab = 0;
    gait_kin_options o;
    gait_kin_options_default(&o);
    for (size_t i = 0; i < n; i++) {
        char name[64];
        snprintf(name, sizeof name, "sub%d/Run%d", en[i].subject, en[i].run);
        if (en[i].bytes == 0) {
            printf("%s: empty file, skipped\n", name);
            continue;
        }
        gait_trial *t;
        rc = gait_kinect_read(en[i].path, &t, &e);
        if (rc == GAIT_ENODATA) {
            printf("%s: %s, skipped\n", name, e.msg);
            continue;
        }
        GAIT_CHECK(rc == GAIT_OK, "%s: read: %s", name, e.msg);
        if (rc != GAIT_OK)
            continue;
        gait_kin_joints *j;
        gait_kin_result *r;
        rc = gait_kin_joints_from_trial(t, &o, &j, &e);
        GAIT_CHECK(rc == GAIT_OK, "%s: joints: %s", name, e.msg);
        if (rc != GAIT_OK) {
            gait_trial_free(t);
            continue;
        }
        rc = gait_kin_analyse_joints(j, &o, &r, &e);
        GAIT_CHECK(rc == GAIT_OK, "%s: analyse: %s", name, e.msg);
        if (rc == GAIT_OK) {
            size_t ns = gait_kin_result_n_strides(r);
            const gait_sagittal_frame *F = gait_kin_result_frame(r);
            int holds_two = F->path_length_m >= 1.5;
            printf("%s (%s): %zu strides, pelvis path %.2f m%s\n", name,
                   gait_kinect_condition_name(en[i].condition), ns, F->path_length_m,
                   holds_two ? "" : " (under two strides of walking: no stride required)");
            GAIT_CHECK(ns > 0 || !holds_two, "%s: no stride over a %.2f m walk", name,
                       F->path_length_m);
            /* walking towards the camera: progression along -Z */
            GAIT_CHECK(F->forward[2] < -0.95, "%s: forward %.2f %.2f %.2f", name, F->forward[0],
                       F->forward[1], F->forward[2]);
            if (ns > 0) {
                /* the body dimensions against the recording software's
                 * leg length (an independent measurement of the same
                 * skeleton): thigh + shank, left */
                const gait_body_dims *d = &gait_kin_result_stride(r, 0)->dims;
                double sw = kinect_software_leg(en[i].path);
                if (isfinite(sw) && d->n_frames > 0) {
                    double dl = d->thigh_m[0] + d->shank_m[0] - sw;
                    leg_abs += fabs(dl);
                    if (fabs(dl) > leg_max)
                        leg_max = fabs(dl);
                    n_leg++;
                }
            }
            runs++;
            total += ns;
            without += ns == 0;
            exempt += !holds_two;
            /* the stream is told the lab's up axis, as the batch reads it
             * from the trial (a daemon has it from its configuration) */
            gait_kin_options os = o;
            os.up_axis = j->up_axis;
            os.up_sign = j->up_sign;
            for (int pa = 1; pa <= 2; pa++) {
                double w = stream_vs_batch(name, j, &os, r, pa);
                if (w > worst)
                    worst = w;
            }
            size_t on[2][64], non[2];
            if (hs_label_onsets(en[i].path, on, non) == 0) {
                n_lab++;
                for (size_t k = 0; k < gait_kin_result_n_events(r); k++) {
                    const gait_kin_event *ev = gait_kin_result_event(r, k);
                    if (ev->kind != GAIT_EVENT_HEEL_STRIKE)
                        continue;
                    int s = ev->side == GAIT_SIDE_RIGHT;
                    long best = 1000;
                    for (size_t q = 0; q < non[s]; q++) {
                        long d = (long)ev->frame - (long)on[s][q];
                        if (labs(d) < labs(best))
                            best = d;
                    }
                    if (best < 1000) {
                        n_hs++;
                        hist[best < -10 ? 0 : best > 10 ? 20 : best + 10]++;
                    }
                }
            }
            gait_kin_result_free(r);
        }
        gait_kin_joints_free(j);
        gait_trial_free(t);
    }
    gait_kinect_entries_free(en);
    printf("kinect: %zu runs, %zu strides, %zu runs without a stride (%zu under two strides of "
           "walking); stream = batch on every run, worst angle difference %.3g deg\n",
           runs, total, without, exempt, worst);
    printf("kinect body dimensions: left thigh + shank against the recording software's leg "
           "length over %zu runs: mean |difference| %.1f mm, at most %.1f mm\n",
           n_leg, n_leg ? 1e3 * leg_abs / (double)n_leg : NAN, 1e3 * leg_max);
    GAIT_CHECK(n_leg >= 90, "kinect: %zu runs with a software leg length", n_leg);
    GAIT_CHECK(n_leg && leg_abs / (double)n_leg < 0.010, "kinect: leg length off by %.1f mm on average",
               n_leg ? 1e3 * leg_abs / (double)n_leg : NAN);
    GAIT_CHECK(leg_max < 0.05, "kinect: leg length off by %.1f mm in one run", 1e3 * leg_max);
    long within2 = 0;
    for (int d = -2; d <= 2; d++)
        within2 += hist[d + 10];
    printf("kinect HS labels (%zu labelled runs): %zu heel strikes, detected - label onset "
           "(frames):",
           n_lab, n_hs);
    for (int d = -10; d <= 10; d++)
        printf(" %s%d:%ld", d == -10 ? "<=" : d == 10 ? ">=" : "", d, hist[d + 10]);
    printf("; within 2 frames: %.0f %%\n", n_hs ? 100.0 * (double)within2 / (double)n_hs : 0.0);
    GAIT_CHECK(runs >= 90, "only %zu Kinect runs analysed", runs);
}

/* ---- C3D and OpenSim ----------------------------------------------------------- */

/* Largest |frame difference| between each reference event and the nearest
 * detected event of the same kind and side (source filter: src or 0 for
 * all). Only reference events inside [lo, hi] frames count. */
static double match_events(const char *name, const gait_event *ref, size_t nref, double start,
                           double rate, const gait_kin_result *r, int src, double lo, double hi,
                           double tol, int require, size_t *matched)
{
    double worst = 0;
    *matched = 0;
    for (size_t i = 0; i < nref; i++) {
        double fr = (ref[i].time_s - start) * rate;
        if (fr < lo || fr > hi || ref[i].kind == GAIT_EVENT_OTHER)
            continue;
        double best = INFINITY;
        for (size_t k = 0; k < gait_kin_result_n_events(r); k++) {
            const gait_kin_event *ev = gait_kin_result_event(r, k);
            if (ev->kind != ref[i].kind || ev->side != ref[i].side ||
                (src && (int)ev->source != src))
                continue;
            double d = (double)ev->frame - fr;
            if (fabs(d) < fabs(best))
                best = d;
        }
        if (!require && !(fabs(best) <= tol)) {
            printf("  %s %s %-11s at frame %6.1f: none (not on a plate)\n", name,
                   ref[i].side == GAIT_SIDE_LEFT ? "left " : "right",
                   ref[i].kind == GAIT_EVENT_HEEL_STRIKE ? "foot strike" : "foot off", fr);
            continue;
        }
        printf("  %s %s %-11s at frame %6.1f: detected %+.1f frames\n", name,
               ref[i].side == GAIT_SIDE_LEFT ? "left " : "right",
               ref[i].kind == GAIT_EVENT_HEEL_STRIKE ? "foot strike" : "foot off", fr, best);
        GAIT_CHECK(fabs(best) <= tol, "%s: event at frame %.1f missed by %.1f frames (tolerance %g)",
                   name, fr, best, tol);
        if (isfinite(best)) {
            (*matched)++;
            if (fabs(best) > worst)
                worst = fabs(best);
        }
    }
    return worst;
}

static gait_trial *read_trial(const char *rel)
{
    char path[4096];
    gait_test_data_path(path, sizeof path, rel);
    gait_trial *t;
    gait_error e;
    int rc = gait_trial_read(path, &t, &e);
    GAIT_CHECK(rc == GAIT_OK, "%s: %s", rel, e.msg);
    return rc == GAIT_OK ? t : NULL;
}

/* Range of frames where the kinematic events can be seen: the valid
 * sagittal pelvis, less the neighbourhood (half the shortest stride). */
static void event_range(const gait_kin_result *r, const gait_kin_options *o, double *lo,
                        double *hi)
{
    size_t n;
    const double *s = gait_kin_result_sagittal(r, &n);
    double w = 0.2 * gait_kin_result_rate(r); /* the event neighbourhood */
    (void)o;
    size_t a = 0, b = 0;
    int seen = 0;
    for (size_t f = 0; f < n; f++) {
        const double *row = s + f * GAIT_JOINT_COUNT * 2;
        if (isfinite(row[2 * GAIT_JOINT_PELVIS]) && isfinite(row[2 * GAIT_JOINT_TOE_L]) &&
            isfinite(row[2 * GAIT_JOINT_TOE_R])) {
            if (!seen)
                a = f;
            seen = 1;
            b = f;
        }
    }
    *lo = (double)a + w;
    *hi = (double)b - w;
}

static void c3d_events(void)
{
    gait_trial *pig = read_trial("c3d/gait-pig.c3d");
    gait_trial *raw = read_trial("c3d/gait-raw.c3d");
    if (!pig || !raw) {
        gait_trial_free(pig);
        gait_trial_free(raw);
        return;
    }
    size_t nref = gait_trial_n_events(pig);
    GAIT_CHECK(nref >= 4, "gait-pig.c3d: %zu stored events", nref);
    gait_event *ref = calloc(nref ? nref : 1, sizeof *ref);
    for (size_t i = 0; i < nref; i++)
        ref[i] = *gait_trial_event(pig, i);
    double start = gait_trial_start_time(pig), rate = gait_trial_rate(pig);
    gait_trial *ts[2] = {pig, raw};
    const char *names[2] = {"gait-pig.c3d", "gait-raw.c3d"};
    for (int v = 0; v < 2; v++)
        for (int m = 0; m < 2; m++) {
            gait_kin_options o;
            gait_kin_options_default(&o);
            o.events = m ? GAIT_EVENTS_VELOCITY : GAIT_EVENTS_COORD;
            gait_kin_result *r;
            gait_error e;
            int rc = gait_kin_analyse_trial(ts[v], &o, &r, &e);
            GAIT_CHECK(rc == GAIT_OK, "%s: %s", names[v], e.msg);
            if (rc != GAIT_OK)
                continue;
            double lo, hi;
            event_range(r, &o, &lo, &hi);
            char label[64];
            snprintf(label, sizeof label, "%s %s", names[v], m ? "velocity" : "coordinate");
            size_t matched;
            double worst = match_events(label, ref, nref, start, rate, r, 0, lo, hi, 2.0, 1, &matched);
            printf("%s: %zu stored events in frames %.0f..%.0f matched, worst %.1f frames; %zu "
                   "strides\n",
                   label, matched, lo, hi, worst, gait_kin_result_n_strides(r));
            GAIT_CHECK(matched >= 4, "%s: only %zu events matched", label, matched);
            GAIT_CHECK(gait_kin_result_n_strides(r) >= 2, "%s: %zu strides", label,
                       gait_kin_result_n_strides(r));
            gait_kin_result_free(r);
        }
    /* force plates (AUTO reports them): against the stored events */
    gait_kin_options o;
    gait_kin_options_default(&o);
    gait_kin_result *r;
    if (gait_kin_analyse_trial(raw, &o, &r, NULL) == GAIT_OK) {
        size_t matched = 0;
        double worst = match_events("gait-raw.c3d plates", ref, nref, start, rate, r,
                                    GAIT_EVSRC_FORCE, 0, 1e9, 1.0, 0, &matched);
        /* only the contacts on the plates have force events */
        printf("gait-raw.c3d force plates: %zu stored events matched within 1 frame, worst %.1f\n",
               matched, worst);
        GAIT_CHECK(matched >= 3, "gait-raw.c3d: %zu plate events match stored ones", matched);
        gait_kin_result_free(r);
    }
    free(ref);
    gait_trial_free(pig);
    gait_trial_free(raw);
}

/* The pipeline on t with the default options (*o gets them): the result,
 * or NULL after a failed check naming the trial. */
static gait_kin_result *analyse_default(const gait_trial *t, const char *name,
                                        gait_kin_options *o)
{
    gait_kin_options_default(o);
    gait_kin_result *r = NULL;
    gait_error e;
    int rc = gait_kin_analyse_trial(t, o, &r, &e);
    GAIT_CHECK(rc == GAIT_OK, "%s: %s", name, e.msg);
    return rc == GAIT_OK ? r : NULL;
}

/* Kinematic against force plate events of one trial (both from the
 * pipeline with AUTO). */
static void kin_vs_force(const char *name, gait_trial *t, double tol)
{
    gait_kin_options o;
    gait_kin_result *r = analyse_default(t, name, &o);
    if (!r)
        return;
    gait_event ref[64];
    size_t nref = 0;
    for (size_t k = 0; k < gait_kin_result_n_events(r) && nref < 64; k++) {
        const gait_kin_event *ev = gait_kin_result_event(r, k);
        if (ev->source != GAIT_EVSRC_FORCE)
            continue;
        memset(&ref[nref], 0, sizeof ref[nref]);
        ref[nref].kind = ev->kind;
        ref[nref].side = ev->side;
        ref[nref].time_s = ev->time_s;
        nref++;
    }
    double lo, hi;
    event_range(r, &o, &lo, &hi);
    size_t matched;
    char label[96];
    snprintf(label, sizeof label, "%s kinematic vs plates", name);
    double worst = match_events(label, ref, nref, gait_trial_start_time(t), gait_trial_rate(t), r,
                                (int)GAIT_EVSRC_COORD, lo, hi, tol, 1, &matched);
    printf("%s: %zu force plate events, %zu matched by kinematic events, worst %.1f frames; %zu "
           "strides\n",
           name, nref, matched, worst, gait_kin_result_n_strides(r));
    GAIT_CHECK(nref >= 2, "%s: %zu force plate events", name, nref);
    gait_kin_result_free(r);
}

/* The plates' strides (GAIT_EVENTS_FORCE) of a trial whose plates are
 * loaded at its first sample (both feet of subject01 are on the ground at
 * 0 s): that load is no strike, so no stride starts at the first frame and
 * every stride starts at a strike found inside the recording. */
static void force_strides_start_at_strikes(const char *name, const gait_trial *t)
{
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.events = GAIT_EVENTS_FORCE;
    gait_kin_result *r;
    gait_error e;
    int rc = gait_kin_analyse_trial(t, &o, &r, &e);
    GAIT_CHECK(rc == GAIT_OK, "%s (force events): %s", name, e.msg);
    if (rc != GAIT_OK)
        return;
    size_t ns = gait_kin_result_n_strides(r), nhs = 0;
    for (size_t k = 0; k < gait_kin_result_n_events(r); k++) {
        const gait_kin_event *ev = gait_kin_result_event(r, k);
        if (ev->kind == GAIT_EVENT_HEEL_STRIKE) {
            nhs++;
            GAIT_CHECK(ev->frame > 0, "%s: a heel strike at the first frame (%.3f s)", name,
                       ev->time_s);
        }
    }
    for (size_t i = 0; i < ns; i++) {
        const gait_stride *st = gait_kin_result_stride(r, i);
        GAIT_CHECK(st->start_frame > 0, "%s: stride %zu starts at the first frame", name, i + 1);
    }
    printf("%s: %zu plate heel strikes, %zu strides by the plates, none from 0 s\n", name, nhs,
           ns);
    GAIT_CHECK(ns >= 2, "%s: %zu strides by the plates", name, ns);
    gait_kin_result_free(r);
}

static void other_trials(void)
{
    gait_trial *t = read_trial("c3d/newwalk.c3d");
    if (t) {
        kin_vs_force("newwalk.c3d", t, 3.0);
        gait_trial_free(t);
    }
    t = read_trial("opensim/subject01_walk.trc");
    if (t) {
        char grf[4096];
        gait_test_data_path(grf, sizeof grf, "opensim/subject01_walk_grf.mot");
        gait_error e;
        int rc = gait_trial_attach_grf(t, grf, &e);
        GAIT_CHECK(rc == GAIT_OK, "subject01_walk_grf.mot: %s", e.msg);
        GAIT_CHECK(gait_markerset_detect(t) == GAIT_MARKERSET_OPENSIM, "subject01: marker set %s",
                   gait_markerset_name(gait_markerset_detect(t)));
        if (rc == GAIT_OK) {
            kin_vs_force("subject01_walk", t, 3.0);
            force_strides_start_at_strikes("subject01_walk", t);
        }
        gait_trial_free(t);
    }
    t = read_trial("bmc/WinterTableA1.txt");
    if (t) {
        GAIT_CHECK(gait_markerset_detect(t) == GAIT_MARKERSET_WINTER, "Winter: marker set %s",
                   gait_markerset_name(gait_markerset_detect(t)));
        gait_kin_result *r;
        gait_error e;
        int rc = gait_kin_analyse_trial(t, NULL, &r, &e);
        GAIT_CHECK(rc == GAIT_OK, "Winter: %s", e.msg);
        if (rc == GAIT_OK) {
            size_t hs = 0;
            for (size_t k = 0; k < gait_kin_result_n_events(r); k++) {
                const gait_kin_event *ev = gait_kin_result_event(r, k);
                printf("  Winter table: right %s at frame %zu (%.3f s)\n",
                       ev->kind == GAIT_EVENT_HEEL_STRIKE ? "heel strike" : "toe off",
                       ev->frame + 1, ev->time_s);
                hs += ev->kind == GAIT_EVENT_HEEL_STRIKE && ev->side == GAIT_SIDE_RIGHT;
            }
            GAIT_CHECK(hs >= 1, "Winter: no right heel strike");
            gait_kin_result_free(r);
        }
        gait_trial_free(t);
    }
}

/* OpenSim subject01: knee flexion and ankle dorsiflexion of our sagittal
 * joint centres (functional knee and ankle, Harrington hip) against
 * OpenSim's own inverse kinematics of the trial (subject01_walk_IK.mot:
 * knee_angle_* negative in flexion, ankle_angle_* positive in
 * dorsiflexion). Knee: RMS difference within 8 deg (measured 3.3 left, 6.1
 * right; OpenSim's knee is a coupled 1-dof joint fitted to all markers, and
 * the stand-in knee marker gave 18 and 21); ankle: the model's neutral foot
 * differs from our heel->toe line, so the mean offset is removed first, RMS
 * within 6 deg. */
static double leg_deg(const double *p, const double *q)
{
    return atan2(q[0] - p[0], -(q[1] - p[1])) * 180.0 / 3.14159265358979323846;
}

static void opensim_vs_ik(void)
{
    gait_trial *t = read_trial("opensim/subject01_walk.trc");
    if (!t)
        return;
    char path[4096];
    gait_test_data_path(path, sizeof path, "opensim/subject01_walk_IK.mot");
    gait_table *ik;
    gait_error e;
    int rc = gait_table_read(path, &ik, &e);
    GAIT_CHECK(rc == GAIT_OK, "subject01_walk_IK.mot: %s", e.msg);
    gait_kin_result *r = NULL;
    if (rc == GAIT_OK)
        rc = gait_kin_analyse_trial(t, NULL, &r, &e);
    GAIT_CHECK(rc == GAIT_OK, "subject01: %s", e.msg);
    if (rc == GAIT_OK) {
        size_t n;
        const double *sag = gait_kin_result_sagittal(r, &n);
        size_t rows = gait_table_n_rows(ik);
        for (int s = 0; s < 2; s++) {
            int kc = gait_table_find(ik, s ? "knee_angle_r" : "knee_angle_l");
            int ac = gait_table_find(ik, s ? "ankle_angle_r" : "ankle_angle_l");
            GAIT_CHECK(kc >= 0 && ac >= 0, "IK: knee/ankle columns");
            if (kc < 0 || ac < 0)
                continue;
            int off = s * GAIT_JOINT_SIDE_OFFSET;
            int hc = gait_table_find(ik, s ? "hip_flexion_r" : "hip_flexion_l");
            int pc = gait_table_find(ik, "pelvis_tilt");
            GAIT_CHECK(hc >= 0 && pc >= 0, "IK: hip/pelvis columns");
            double sk = 0, sa = 0, sa2 = 0, ma = 0;
            double sh = 0, sh2 = 0, st = 0, st2 = 0, sht = 0, sht2 = 0; /* hip, tilt, hip vs trunk */
            size_t m = 0;
            for (size_t f = 0; f < n && f < rows; f++) {
                const double *row = sag + f * GAIT_JOINT_COUNT * 2;
                const double *hip = row + 2 * (GAIT_JOINT_HIP_L + off);
                const double *kn = row + 2 * (GAIT_JOINT_KNEE_L + off);
                const double *an = row + 2 * (GAIT_JOINT_ANKLE_L + off);
                const double *he = row + 2 * (GAIT_JOINT_HEEL_L + off);
                const double *to = row + 2 * (GAIT_JOINT_TOE_L + off);
                if (!isfinite(hip[0]) || !isfinite(kn[0]) || !isfinite(an[0]) || !isfinite(he[0]) ||
                    !isfinite(to[0]))
                    continue;
                double shank = leg_deg(kn, an);
                double knee = leg_deg(hip, kn) - shank;
                double foot = atan2(to[1] - he[1], to[0] - he[0]) * 180.0 / 3.14159265358979323846;
                double dorsi = foot - shank;
                /* hip flexion against the pelvis axis (PELVIS_UP) as IK's
                 * femur against pelvis, and the pelvic tilt (anterior +, as
                 * OpenSim's pelvis_tilt): the model's pelvis frame sits a
                 * constant 7 deg from the ASIS-sacrum plane that Plug-in
                 * Gait's (and ours) follows, so the offsets are that
                 * definition's and the check is on the RMS about them */
                const double *pe = row + 2 * GAIT_JOINT_PELVIS, *pu = row + 2 * GAIT_JOINT_PELVIS_UP;
                const double *nk = row + 2 * GAIT_JOINT_NECK;
                double pel = atan2(pu[0] - pe[0], pu[1] - pe[1]) * 180.0 / 3.14159265358979323846;
                double trunk = atan2(nk[0] - pe[0], nk[1] - pe[1]) * 180.0 / 3.14159265358979323846;
                double thigh = leg_deg(hip, kn);
                if (hc >= 0 && pc >= 0) {
                    double dh = thigh - pel - gait_table_value(ik, f, (size_t)hc);
                    double dt = -pel - gait_table_value(ik, f, (size_t)pc);
                    double dht = thigh - trunk - gait_table_value(ik, f, (size_t)hc);
                    sh += dh, sh2 += dh * dh, st += dt, st2 += dt * dt, sht += dht, sht2 += dht * dht;
                }
                double dk = knee - (-gait_table_value(ik, f, (size_t)kc));
                double da = dorsi - gait_table_value(ik, f, (size_t)ac);
                sk += dk * dk;
                sa += da;
                sa2 += da * da;
                m++;
            }
            if (!m)
                continue;
            ma = sa / (double)m;
            double rk = sqrt(sk / (double)m), ra = sqrt(sa2 / (double)m - ma * ma);
            printf("subject01 %s vs OpenSim IK over %zu frames: knee flexion RMS %.1f deg; ankle "
                   "dorsiflexion offset %.1f deg, RMS about it %.1f deg\n",
                   s ? "right" : "left", m, rk, ma, ra);
            double mh = sh / (double)m, mt = st / (double)m, mht = sht / (double)m;
            double rh = sqrt(fmax(sh2 / (double)m - mh * mh, 0.0));
            double rt = sqrt(fmax(st2 / (double)m - mt * mt, 0.0));
            double rht = sqrt(fmax(sht2 / (double)m - mht * mht, 0.0));
            printf("subject01 %s vs OpenSim IK: hip flexion against the pelvis offset %+.1f deg, "
                   "RMS about it %.1f deg (against the trunk %+.1f, %.1f); pelvic tilt offset "
                   "%+.1f deg, RMS about it %.1f deg\n", s ? "right" : "left", mh, rh, mht, rht,
                   mt, rt);
            GAIT_CHECK(rh < 3.0 && rt < 2.0 && rh <= rht + 0.05,
                       "subject01 %s: hip RMS %.1f (trunk %.1f), tilt RMS %.1f deg",
                       s ? "right" : "left", rh, rht, rt);
            GAIT_CHECK(m > 100, "subject01: %zu frames compared", m);
            GAIT_CHECK(rk < 8.0, "subject01 %s knee RMS %.1f deg", s ? "right" : "left", rk);
            GAIT_CHECK(ra < 6.0, "subject01 %s ankle RMS %.1f deg", s ? "right" : "left", ra);
        }
        gait_kin_result_free(r);
    }
    if (ik)
        gait_table_free(ik);
    gait_trial_free(t);
}

/* A lower-body Plug-in Gait set (gait-pig.c3d and gait-pig-nz.c3d, two
 * labs: no C7, no shoulders): hip
 * flexion against the pelvis axis (GAIT_STRIDE_HIP_PELVIS, the trunk
 * unknown), and with the knee against the lab's own Plug-in Gait angles
 * stored in the file (Vicon's 3D model, X = flexion), each stride's curve
 * over the same frames, time-normalised alike: correlation and RMS. */
/* Mean distance between points a and b of t (labels), NaN when absent. */
static double label_dist(const gait_trial *t, const char *a, const char *b)
{
    int pa = gait_trial_find(t, a), pb = gait_trial_find(t, b);
    double s = 0.0;
    size_t m = 0;
    for (size_t f = 0; pa >= 0 && pb >= 0 && f < gait_trial_n_frames(t); f++) {
        const double *x = gait_trial_point(t, f, (size_t)pa), *y = gait_trial_point(t, f, (size_t)pb);
        double d = sqrt((x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) +
                        (x[2] - y[2]) * (x[2] - y[2]));
        if (isfinite(d))
            s += d, m++;
    }
    return m ? s / (double)m : NAN;
}

/* The wand rotation offsets a lab's Plug-in Gait model used (a static
 * trial's, which these files do not store), recovered from its own knee
 * and ankle centres (LFEO, LTIO) frame by frame, by a computation of its
 * own: about u = P - M (proximal centre, lateral marker) the angle from
 * the plane through the centre to the wand's, n_c = (M - C) and n_w =
 * (W - M) across u, posterior positive (a turn about u, up the segment,
 * that is positive on the left and negative on the right):
 *   alpha = +-atan2((n_c x n_w) . u, n_c . n_w); the median of the frames. */
static double wand_alpha(const double *P, const double *M, const double *W, const double *C, int left)
{
    double u[3], nc[3], nw[3];
    for (int k = 0; k < 3; k++)
        u[k] = P[k] - M[k], nc[k] = M[k] - C[k], nw[k] = W[k] - M[k];
    double uu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int k = 0; k < 3; k++)
        u[k] /= uu;
    double dc = nc[0] * u[0] + nc[1] * u[1] + nc[2] * u[2];
    double dw = nw[0] * u[0] + nw[1] * u[1] + nw[2] * u[2];
    for (int k = 0; k < 3; k++)
        nc[k] -= dc * u[k], nw[k] -= dw * u[k];
    double x[3] = {nc[1] * nw[2] - nc[2] * nw[1], nc[2] * nw[0] - nc[0] * nw[2],
                   nc[0] * nw[1] - nc[1] * nw[0]};
    double a = atan2(x[0] * u[0] + x[1] * u[1] + x[2] * u[2],
                     nc[0] * nw[0] + nc[1] * nw[1] + nc[2] * nw[2]) * 180.0 / M_PI;
    if (fabs(a) > 90.0) /* the wand's line, oriented laterally */
        a = a > 0 ? a - 180.0 : a + 180.0;
    return left ? a : -a;
}

/* The same centres as nodes of the wand frame at M (e1 along P - M, e2
 * medial across it in the P, M, W plane, e3 = e1 x e2), the medial side
 * that of the pelvis' other hip centre. */
static void wand_node(const double *P, const double *M, const double *W, const double *C,
                      const double *other_hip, double node[3])
{
    double e1[3], e2[3], e3[3], w[3], d[3], m[3];
    for (int k = 0; k < 3; k++)
        e1[k] = P[k] - M[k], w[k] = W[k] - M[k], d[k] = C[k] - M[k], m[k] = other_hip[k] - M[k];
    double n1 = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    for (int k = 0; k < 3; k++)
        e1[k] /= n1;
    double dw = w[0] * e1[0] + w[1] * e1[1] + w[2] * e1[2];
    for (int k = 0; k < 3; k++)
        e2[k] = w[k] - dw * e1[k];
    double n2 = sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
    double sg = (e2[0] * m[0] + e2[1] * m[1] + e2[2] * m[2]) < 0 ? -1.0 : 1.0;
    for (int k = 0; k < 3; k++)
        e2[k] *= sg / n2;
    e3[0] = e1[1] * e2[2] - e1[2] * e2[1];
    e3[1] = e1[2] * e2[0] - e1[0] * e2[2];
    e3[2] = e1[0] * e2[1] - e1[1] * e2[0];
    node[0] = d[0] * e1[0] + d[1] * e1[1] + d[2] * e1[2];
    node[1] = d[0] * e2[0] + d[1] * e2[1] + d[2] * e2[2];
    node[2] = d[0] * e3[0] + d[1] * e3[1] + d[2] * e3[2];
}

static void wand_offsets(const gait_trial *t, gait_kin_options *o, const char *name, int nodes)
{
    gait_kin_joints *j = NULL;
    gait_error e;
    if (gait_kin_joints_from_trial(t, o, &j, &e) != GAIT_OK) {
        GAIT_CHECK(0, "%s: %s", name, e.msg);
        return;
    }
    size_t n = j->n_frames;
    double *a = malloc((n ? n : 1) * 4 * sizeof *a);
    for (int s = 0; s < 2 && a; s++)
        for (int q = 0; q < 2; q++) {
            char lm[8], lw[8], lc[8], lp[8];
            snprintf(lm, sizeof lm, "%c%s", "LR"[s], q ? "ANK" : "KNE");
            snprintf(lw, sizeof lw, "%c%s", "LR"[s], q ? "TIB" : "THI");
            snprintf(lc, sizeof lc, "%c%s", "LR"[s], q ? "TIO" : "FEO");
            snprintf(lp, sizeof lp, "%cFEO", "LR"[s]);
            int im = gait_trial_find(t, lm), iw = gait_trial_find(t, lw), ic = gait_trial_find(t, lc),
                ip = gait_trial_find(t, lp);
            size_t m = 0;
            for (size_t f = 0; im >= 0 && iw >= 0 && ic >= 0 && ip >= 0 && f < n; f++) {
                /* the thigh about our hip centre; the shank about the
                 * lab's knee centre, as its ankle chord took it */
                const double *P = q ? gait_trial_point(t, f, (size_t)ip)
                                    : j->xyz + (f * GAIT_JOINT_COUNT +
                                                gait_joint_side(GAIT_JOINT_HIP_L,
                                                                s ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT)) * 3;
                double v = wand_alpha(P, gait_trial_point(t, f, (size_t)im),
                                      gait_trial_point(t, f, (size_t)iw),
                                      gait_trial_point(t, f, (size_t)ic), s == 0);
                double nd[3];
                wand_node(P, gait_trial_point(t, f, (size_t)im), gait_trial_point(t, f, (size_t)iw),
                          gait_trial_point(t, f, (size_t)ic),
                          j->xyz + (f * GAIT_JOINT_COUNT +
                                    gait_joint_side(GAIT_JOINT_HIP_L, s ? GAIT_SIDE_LEFT : GAIT_SIDE_RIGHT)) * 3,
                          nd);
                if (isfinite(v) && isfinite(nd[0] + nd[1] + nd[2])) {
                    a[m] = v;
                    for (int k = 0; k < 3; k++)
                        a[(size_t)(k + 1) * n + m] = nd[k];
                    m++;
                }
            }
            if (nodes) {
                double *dst = q ? o->ankle_node_m[s] : o->knee_node_m[s];
                for (int k = 0; k < 3; k++) {
                    double *col = a + (size_t)(k + 1) * n;
                    qsort(col, m, sizeof *col, cmp_dbl);
                    dst[k] = m ? col[m / 2] : NAN;
                }
                printf("%s: %s %s centre node (%.1f, %.1f, %.1f) mm (from Plug-in Gait's centres)\n",
                       name, s ? "right" : "left", q ? "ankle" : "knee", 1e3 * dst[0], 1e3 * dst[1],
                       1e3 * dst[2]);
            }
            qsort(a, m, sizeof *a, cmp_dbl);
            double med = m ? a[m / 2] : 0.0, lo = m ? a[m / 20] : 0.0, hi = m ? a[m - 1 - m / 20] : 0.0;
            printf("%s: %s %s wand offset %.2f deg (5-95 %% of %zu frames %.2f..%.2f; from "
                   "Plug-in Gait's centres)\n", name, s ? "right" : "left", q ? "shank" : "thigh",
                   med, m, lo, hi);
            GAIT_CHECK(m > 100 && hi - lo < 1.0, "%s: the %s offset not constant (%.2f..%.2f)", name,
                       q ? "shank" : "thigh", lo, hi);
            (q ? o->shank_rotation_deg : o->thigh_rotation_deg)[s] = med;
        }
    free(a);
    gait_kin_joints_free(j);
}

/* A standing trial made of one frame of the walk (frame f held for 20
 * frames), with the medial markers a static of that lab would carry: each
 * lateral marker mirrored through the lab's own centre (LKNM = 2 LFEO -
 * LKNE, LMED = 2 LTIO - LANK). With kad, a knee alignment device instead
 * of LKNE and LKNM: its apex on LKNE, LKAX 80 mm out along the lab's knee
 * axis (LKNE - LFEO), LKD1 and LKD2 across it; the knee widths (the
 * lab's: |LKNE - LFEO| = width / 2 + 7 mm) in the static's measures, as a
 * lab enters them. NULL when a marker is missing there. */
static gait_trial *frozen_static(const gait_trial *t, size_t f, int kad)
{
    const size_t np = gait_trial_n_points(t), nq = np + 10;
    gait_trial *st = NULL;
    if (gait_trial_create(&st, 20, nq, gait_trial_rate(t), NULL) != GAIT_OK)
        return NULL;
    double *x = gait_trial_xyz(st);
    for (size_t i = 0; i < np; i++) {
        gait_trial_set_label(st, i, gait_trial_label(t, i), NULL);
        for (size_t g = 0; g < 20; g++)
            memcpy(x + (g * nq + i) * 3, gait_trial_point(t, f, i), 3 * sizeof(double));
    }
    static const char *const med[4][3] = {{"LKNM", "LKNE", "LFEO"}, {"RKNM", "RKNE", "RFEO"},
                                           {"LMED", "LANK", "LTIO"}, {"RMED", "RANK", "RTIO"}};
    gait_trial_measures ms;
    gait_trial_measures_unknown(&ms);
    ms.marker_diameter_m = 0.014;
    for (int q = 0; q < 4; q++) {
        int a = gait_trial_find(t, med[q][1]), c = gait_trial_find(t, med[q][2]);
        if (a < 0 || c < 0) {
            gait_trial_free(st);
            return NULL;
        }
        const double *pa = gait_trial_point(t, f, (size_t)a), *pc = gait_trial_point(t, f, (size_t)c);
        if (kad && q < 2) {
            /* the device: e the lab's knee axis, b1, b2 across it */
            double e[3], b1[3] = {0, 0, 1}, b2[3], r = 0.0, d = 0.0;
            for (int k = 0; k < 3; k++)
                e[k] = pa[k] - pc[k], r += e[k] * e[k];
            r = sqrt(r);
            for (int k = 0; k < 3; k++)
                e[k] /= r, d += b1[k] * e[k];
            for (int k = 0; k < 3; k++)
                b1[k] -= d * e[k];
            d = sqrt(b1[0] * b1[0] + b1[1] * b1[1] + b1[2] * b1[2]);
            for (int k = 0; k < 3; k++)
                b1[k] /= d;
            b2[0] = e[1] * b1[2] - e[2] * b1[1];
            b2[1] = e[2] * b1[0] - e[0] * b1[2];
            b2[2] = e[0] * b1[1] - e[1] * b1[0];
            ms.knee_width_m[q] = 2.0 * (r - 0.007);
            char lb[8];
            for (int m = 0; m < 3; m++) {
                snprintf(lb, sizeof lb, "%c%s", "LR"[q], m == 0 ? "KAX" : m == 1 ? "KD1" : "KD2");
                gait_trial_set_label(st, np + 4 + (size_t)(3 * q + m), lb, NULL);
                const double c1 = cos(0.6), s1 = sin(0.6);
                for (size_t g = 0; g < 20; g++)
                    for (int k = 0; k < 3; k++)
                        x[(g * nq + np + 4 + (size_t)(3 * q + m)) * 3 + (size_t)k] =
                            pa[k] + 0.08 * (m == 0 ? e[k] : m == 1 ? c1 * b1[k] + s1 * b2[k]
                                                                   : -s1 * b1[k] + c1 * b2[k]);
            }
            snprintf(lb, sizeof lb, "%cKNX", "LR"[q]);
            gait_trial_set_label(st, (size_t)a, lb, NULL);
            continue;
        }
        gait_trial_set_label(st, np + (size_t)q, med[q][0], NULL);
        for (size_t g = 0; g < 20; g++)
            for (int k = 0; k < 3; k++)
                x[(g * nq + np + (size_t)q) * 3 + (size_t)k] = 2.0 * pc[k] - pa[k];
    }
    int sign;
    int ax = gait_trial_up_axis(t, &sign);
    if (ax >= 0)
        gait_trial_set_up_axis(st, ax, sign);
    gait_trial_set_measures(st, &ms);
    return st;
}

/* The same static as a C3D file beside gait report: the report takes it
 * (--static), says so, and its knee and ankle centres are the static's. */
static void static_report(const char *rel, const char *name, const gait_trial *st, int kad)
{
    if (!getenv("GAIT_BUILD_ROOT")) {
        printf("%s: GAIT_BUILD_ROOT unset: gait report --static not run\n", name);
        return;
    }
    char dir[] = "/tmp/gait_kstaticXXXXXX", sp[64], args[2048], walk[1024];
    static char out[1 << 16];
    gait_error e;
    if (!mkdtemp(dir) || !gait_test_data_path(walk, sizeof walk, rel))
        return;
    snprintf(sp, sizeof sp, "%s/Static.c3d", dir);
    GAIT_CHECK(gait_c3d_write(sp, st, &e) == GAIT_OK, "%s: static C3D: %s", name, e.msg);
    snprintf(args, sizeof args, "report '%s' --static '%s' --hjc davis --foot-flat --out '%s/r.html' "
             "--json", walk, sp, dir);
    int rc = gait_test_run_gait(args, out, sizeof out);
    GAIT_CHECK(rc == 0 && strstr(out, "\"knee\":[\"static\",\"static\"],\"ankle\":[\"static\",\"static\"]") &&
                   strstr(out, "\"static_calibration\":{\"file\""),
               "%s: gait report --static: exit %d, %.300s", name, rc, out);
    snprintf(args, sizeof args, "grep -q 'Calibrated on the static trial' '%s/r.html' && "
             "grep -q '<h3>Static trial</h3>' '%s/r.html'", dir, dir);
    GAIT_CHECK(system(args) == 0, "%s: the report does not say its static trial", name);
    if (kad) {
        snprintf(args, sizeof args, "grep -q '<tr><td>knee centre from</td><td></td><td>KAD</td>"
                 "<td>KAD</td></tr>' '%s/r.html'", dir);
        GAIT_CHECK(system(args) == 0, "%s: the report does not say the KAD located the knees", name);
    }
    printf("%s: gait report --static: exit %d, the knee and ankle centres the static's\n", name, rc);
    snprintf(args, sizeof args, "rm -rf '%s'", dir);
    if (system(args) != 0)
        printf("%s: %s not removed\n", name, dir);
}

static void pig_angles(const char *rel, int measures)
{
    const char *name = strrchr(rel, '/') + 1;
    gait_trial *t = read_trial(rel);
    if (!t)
        return;
    if (measures) {
        /* the knee and ankle widths the lab's model used, which these files
         * do not store: recovered from its own knee and ankle centres
         * (LFEO, LTIO: |KNE - KJC| = width / 2 + marker radius, 7 mm) */
        gait_trial_measures ms;
        gait_trial_measures_unknown(&ms);
        for (int s = 0; s < 2; s++) {
            char a[8], b[8];
            snprintf(a, sizeof a, "%cKNE", "LR"[s]);
            snprintf(b, sizeof b, "%cFEO", "LR"[s]);
            ms.knee_width_m[s] = 2.0 * (label_dist(t, a, b) - 0.007);
            snprintf(a, sizeof a, "%cANK", "LR"[s]);
            snprintf(b, sizeof b, "%cTIO", "LR"[s]);
            ms.ankle_width_m[s] = 2.0 * (label_dist(t, a, b) - 0.007);
        }
        ms.marker_diameter_m = 0.014;
        printf("%s: knee widths %.1f, %.1f mm, ankle widths %.1f, %.1f mm (from Plug-in Gait's "
               "centres)\n", name, 1e3 * ms.knee_width_m[0], 1e3 * ms.knee_width_m[1],
               1e3 * ms.ankle_width_m[0], 1e3 * ms.ankle_width_m[1]);
        gait_trial_set_measures(t, &ms);
    }
    gait_kin_options o;
    gait_kin_result *r = NULL;
    gait_error e;
    if (measures) {
        /* and Plug-in Gait's hip centre (Davis), not the default Harrington */
        gait_kin_options_default(&o);
        o.hjc = GAIT_HJC_DAVIS;
        o.foot_flat = 1;
        if (measures == 2 || measures == 3)
            wand_offsets(t, &o, name, measures > 2);
        if (measures >= 4) {
            /* the calibration itself, on a static made of the walk's middle
             * frame: its nodes must be those the lab's model carried (5:
             * with a knee alignment device) */
            gait_trial *st = frozen_static(t, gait_trial_n_frames(t) / 2, measures == 5);
            gait_kin_static cal;
            gait_kin_options so = o;
            so.foot_flat = 0;
            GAIT_CHECK(st && gait_kin_static_calibrate(st, &so, &cal, &e) == GAIT_OK, "%s: static: %s",
                       name, st ? e.msg : "no frame");
            if (st) {
                printf("%s: static of frame %zu%s: knee widths %.1f / %.1f mm, thigh wand %.2f / %.2f "
                       "deg, shank wand %.2f / %.2f deg, tibial torsion %.1f / %.1f deg\n", name,
                       gait_trial_n_frames(t) / 2, measures == 5 ? " with a KAD" : "",
                       1e3 * cal.measures.knee_width_m[0],
                       1e3 * cal.measures.knee_width_m[1], cal.thigh_rotation_deg[0],
                       cal.thigh_rotation_deg[1], cal.shank_rotation_deg[0], cal.shank_rotation_deg[1],
                       cal.tibial_torsion_deg[0], cal.tibial_torsion_deg[1]);
                gait_kin_static_apply(&cal, &o);
                GAIT_CHECK(o.foot_flat == 1, "%s: no heel marker, no foot offset: still levelled", name);
                GAIT_CHECK(measures == 4 || (cal.knee_axis[0] == GAIT_STATIC_AXIS_KAD &&
                                             cal.knee_axis[1] == GAIT_STATIC_AXIS_KAD &&
                                             fabs(cal.kad_arm_m[0] - 0.08) < 1e-6),
                           "%s: the KAD not taken", name);
                static_report(rel, name, st, measures == 5);
                gait_trial_free(st);
            }
        }
        GAIT_CHECK(gait_kin_analyse_trial(t, &o, &r, &e) == GAIT_OK, "%s: %s", name, e.msg);
    } else {
        r = analyse_default(t, name, &o);
    }
    if (!r) {
        gait_trial_free(t);
        return;
    }
    static const char *lab[2][4] = { { "LHipAngles", "LKneeAngles", "LPelvisAngles", "LAnkleAngles" },
                                     { "RHipAngles", "RKneeAngles", "RPelvisAngles", "RAnkleAngles" } };
    for (size_t i = 0; i < gait_kin_result_n_strides(r); i++) {
        const gait_stride *st = gait_kin_result_stride(r, i);
        int sd = st->side == GAIT_SIDE_RIGHT;
        GAIT_CHECK((st->quality.flags & GAIT_STRIDE_HIP_PELVIS) &&
                       (st->quality.flags & GAIT_STRIDE_NO_TRUNK) &&
                       (st->quality.flags & GAIT_STRIDE_PELVIS_TILT) &&
                       isnan(st->segment_deg[GAIT_KIN_SEG_TRUNK][50]) && isnan(st->dims.trunk_m),
                   "stride %zu: flags %#x, the trunk not unknown", i, st->quality.flags);
        for (int q = 0; q < 4; q++) {
            int pt = gait_trial_find(t, lab[sd][q]);
            GAIT_CHECK(pt >= 0, "no %s", lab[sd][q]);
            if (pt < 0)
                continue;
            size_t n = st->end_frame - st->start_frame + 1;
            double *x = malloc(n * sizeof *x), y[GAIT_STRIDE_POINTS];
            for (size_t f = 0; f < n; f++)
                x[f] = gait_trial_point(t, st->start_frame + f, (size_t)pt)[0];
            gait_time_normalise(x, n, 1, y, GAIT_STRIDE_POINTS);
            free(x);
            const double *ours = q == 2 ? st->pelvis_tilt_deg
                                        : st->joint_deg[(sd ? GAIT_ANGLE_HIP_R : GAIT_ANGLE_HIP_L) +
                                                        (q == 3 ? 2 : q)];
            double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0, se = 0;
            int m = 0;
            for (int p = 0; p < GAIT_STRIDE_POINTS; p++) {
                if (!isfinite(y[p]) || !isfinite(ours[p]))
                    continue;
                sa += ours[p], sb += y[p], saa += ours[p] * ours[p], sbb += y[p] * y[p];
                sab += ours[p] * y[p], se += (ours[p] - y[p]) * (ours[p] - y[p]);
                m++;
            }
            double rr = (sab - sa * sb / m) / sqrt((saa - sa * sa / m) * (sbb - sb * sb / m));
            double rms = sqrt(se / m), off = (sa - sb) / m;
            static const char *what[4] = { "hip", "knee", "pelvic tilt", "ankle" };
            printf("%s %s stride %s against Plug-in Gait: r %.3f, RMS %.1f deg, mean "
                   "offset %+.1f deg (%d points)\n", name, what[q], sd ? "right" : "left",
                   rr, rms, off, m);
            /* without the widths (the default here: these files do not
             * store them) the knee centre is the KNE marker, 3.6-7.9 deg
             * off Plug-in Gait's knee, whose centre lies medially by the
             * chord function; with them (and its Davis hip) gait-pig.c3d's
             * hip and knee are Vicon's within 0.3 and 0.6 deg RMS;
             * gait-pig-nz.c3d's knee stays 2.6-3.3 deg off: its knee
             * centre sits 8-10 mm from the chord's, where its THI wands,
             * turned 8.9 and 7.6 deg about the thigh, put it (a static
             * trial's thigh rotation offsets, not stored: recovered from
             * its centres, measures 2, the knee is Vicon's within 0.6 deg
             * RMS) */
            /* the pelvic tilt ranges over 2-3 deg of a cycle: its RMS
             * is the test, r only that it follows */
            /* the ankle: Plug-in Gait's foot axis is levelled in a
             * static trial, which these files lack; without a heel marker
             * the ankle->toe line is 13-15 deg off it, levelled at
             * mid-stance (foot_flat) within 1.3 deg RMS */
            double lim = q == 3 ? (measures ? 2.0 : 1e9) : q == 2 ? 1.0 : !measures ? (q ? 1e9 : 4.0)
                       : strstr(name, "-nz") ? (q ? (measures > 1 ? 1.0 : 4.0) : 1.5) : (q ? 1.0 : 0.5);
            GAIT_CHECK(m > 80 && rms < lim && rr > (q == 2 ? 0.9 : 0.97),
                       "%s: r %.3f, RMS %.1f (limit %.1f)", lab[sd][q], rr, rms, lim);
        }
    }
    /* live alike: gaitd's stream of the same joints (the pelvis axis as
     * PELVIS_UP, no neck; the up axis from StreamInfo) gives the hip
     * against the pelvis and the pelvic tilt too, the batch's own curves
     * (measured: within 3e-14 deg) */
    gait_kin_joints *j = NULL;
    if (gait_kin_joints_from_trial(t, &o, &j, &e) == GAIT_OK) {
        GAIT_CHECK(!j->present[GAIT_JOINT_NECK] && j->present[GAIT_JOINT_PELVIS_UP],
                   "%s: a neck, or no pelvis axis", name);
        /* the joint centres against Plug-in Gait's own (LFEP hip, LFEO
         * knee, LTIO ankle, in the file): with the widths the chord
         * function's knee and ankle of gait-pig.c3d are Vicon's within a
         * millimetre (measured 0.2-0.3 and 0.1 mm, the hip 1.5-2.0 mm) */
        for (int sd = 0; measures && sd < 2; sd++) {
            static const char *nm[3] = { "FEP", "FEO", "TIO" };
            const int jj[3] = { GAIT_JOINT_HIP_L, GAIT_JOINT_KNEE_L, GAIT_JOINT_ANKLE_L };
            for (int q = 0; q < 3; q++) {
                char lb[8];
                snprintf(lb, sizeof lb, "%c%s", "LR"[sd], nm[q]);
                int pt = gait_trial_find(t, lb);
                int jx = gait_joint_side(jj[q], sd ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT);
                double sum = 0.0;
                size_t m = 0;
                for (size_t f = 0; pt >= 0 && f < j->n_frames; f++) {
                    const double *a = j->xyz + (f * GAIT_JOINT_COUNT + (size_t)jx) * 3;
                    const double *b = gait_trial_point(t, f, (size_t)pt);
                    double d = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                    (a[2] - b[2]) * (a[2] - b[2]));
                    if (isfinite(d))
                        sum += d, m++;
                }
                double mean = m ? sum / (double)m : NAN;
                printf("%s: %s joint centre against Plug-in Gait's %s: %.1f mm mean (%zu "
                       "frames)\n", name, gait_kin_joint_name(jx), lb, 1e3 * mean, m);
                /* gait-pig-nz.c3d's lab turned its wands (8.9 / 7.6 deg
                 * at the thigh) and put its ankle centres off the chord's
                 * right angle (100-104 deg: medial malleoli in its
                 * static): with the wand rotations its knee centres are
                 * Vicon's within 0.5 mm, as nodes (measures 3) its knee
                 * and ankle centres within 0.2 and 0.1 mm */
                int nz = strstr(name, "-nz") != NULL;
                if (!nz || measures >= 3 || (measures == 2 && q == 1))
                    GAIT_CHECK(m > 100 && mean < (q ? 0.001 : nz ? 0.0045 : 0.003), "%s: %s %.1f mm from %s",
                               name, gait_kin_joint_name(jx), 1e3 * mean, lb);
            }
        }
        gait_kin_options so = o;
        /* and the lab's up axis, as StreamInfo tells gaitd (inferred from
         * the frames instead, it tilts every absolute angle by 0.37 deg
         * here, which the joint angles do not see) */
        so.up_axis = j->up_axis;
        so.up_sign = j->up_sign;
        gait_kin_stream *ks = NULL;
        GAIT_CHECK(gait_kin_stream_create(&ks, &so, j->rate_hz, 0.0, &e) == GAIT_OK, "%s", e.msg);
        size_t ng = 0, nn;
        gait_stride out[4];
        gait_kin_frame f;
        for (size_t i = 0; ks && i < j->n_frames; i++) {
            gait_kin_joints_frame(j, i, &f);
            if (gait_kin_stream_push(ks, &f, out, 4, &nn, &e) == GAIT_OK)
                for (size_t k = 0; k < nn && ng < 64; k++)
                    stream_out[ng++] = out[k];
        }
        do {
            nn = 0;
            if (ks)
                gait_kin_stream_flush(ks, out, 4, &nn, &e);
            for (size_t k = 0; k < nn && ng < 64; k++)
                stream_out[ng++] = out[k];
        } while (nn > 0);
        gait_kin_stream_free(ks);
        double worst = 0, worst_tilt = 0;
        size_t matched = 0;
        for (size_t k = 0; k < ng; k++) {
            const gait_stride *g = &stream_out[k];
            GAIT_CHECK((g->quality.flags & GAIT_STRIDE_HIP_PELVIS) &&
                           (g->quality.flags & GAIT_STRIDE_PELVIS_TILT) && isnan(g->dims.trunk_m),
                       "%s stream: flags %#x, trunk %g m", name, g->quality.flags,
                       g->dims.trunk_m);
            for (size_t i = 0; i < gait_kin_result_n_strides(r); i++) {
                const gait_stride *bs = gait_kin_result_stride(r, i);
                if (bs->side != g->side || bs->start_frame != g->start_frame)
                    continue;
                matched++;
                int h = g->side == GAIT_SIDE_RIGHT ? GAIT_ANGLE_HIP_R : GAIT_ANGLE_HIP_L;
                GAIT_CHECK(g->quality.flags == bs->quality.flags, "%s stream: flags %#x, batch %#x",
                           name, g->quality.flags, bs->quality.flags);
                for (int p = 0; p < GAIT_STRIDE_POINTS; p++) {
                    worst = fmax(worst, fabs(g->joint_deg[h][p] - bs->joint_deg[h][p]));
                    for (int a = 0; a < GAIT_ANGLE_COUNT; a++)
                        if (isfinite(bs->joint_deg[a][p]) || isfinite(g->joint_deg[a][p]))
                            worst = fmax(worst, fabs(g->joint_deg[a][p] - bs->joint_deg[a][p]));
                    worst_tilt = fmax(worst_tilt, fabs(g->pelvis_tilt_deg[p] - bs->pelvis_tilt_deg[p]));
                }
            }
        }
        printf("%s: %zu streamed strides, joint angles as the batch's within %.2g deg, "
               "pelvic tilt within %.2g deg\n", name, matched, worst, worst_tilt);
        GAIT_CHECK(matched == gait_kin_result_n_strides(r) && worst < 1e-6 && worst_tilt < 1e-6,
                   "%s stream: %zu strides matched, hip within %g deg, pelvic tilt "
                   "within %g deg", name, matched, worst, worst_tilt);
        gait_kin_joints_free(j);
    }
    gait_kin_result_free(r);
    gait_trial_free(t);
}

/* The same walk declared Y-up, as a TRC reader takes any TRC (OpenSim's
 * convention; Nexus, QTM and Cortex write TRC files in their Z-up lab
 * frame): the body contradicts it, the joints take +Z, and every stride is
 * the C3D's to the bit (before: hip at -158 deg, every stride refused). */
static void up_contradicted(const char *rel)
{
    const char *name = strrchr(rel, '/') + 1;
    gait_trial *t = read_trial(rel);
    if (!t)
        return;
    gait_kin_result *a = NULL, *b = NULL;
    gait_error e;
    GAIT_CHECK(gait_kin_analyse_trial(t, NULL, &a, &e) == GAIT_OK, "%s: %s", name, e.msg);
    gait_trial_set_up_axis(t, 1, 1);
    gait_kin_joints *j = NULL;
    GAIT_CHECK(gait_kin_joints_from_trial(t, NULL, &j, &e) == GAIT_OK && j->up_contradicted &&
                   j->up_axis == 2 && j->up_sign == 1,
               "%s declared +Y: the joints' vertical not corrected", name);
    gait_kin_joints_free(j);
    GAIT_CHECK(gait_kin_analyse_trial(t, NULL, &b, &e) == GAIT_OK, "%s: %s", name, e.msg);
    size_t n = a && b ? gait_kin_result_n_strides(a) : 0, same = 0;
    for (size_t i = 0; b && i < n && i < gait_kin_result_n_strides(b); i++)
        same += !memcmp(gait_kin_result_stride(a, i)->joint_deg, gait_kin_result_stride(b, i)->joint_deg,
                        sizeof gait_kin_result_stride(a, i)->joint_deg);
    printf("%s declared +Y (a Z-up lab's TRC): %zu of %zu strides identical to the C3D's\n", name,
           same, n);
    GAIT_CHECK(n > 0 && same == n && gait_kin_result_n_strides(b) == n, "%s: %zu of %zu strides", name,
               same, n);
    gait_kin_result_free(a);
    gait_kin_result_free(b);
    gait_trial_free(t);
}

/* The subject's Vicon parameters file reaches every command that reads
 * marker files: gait enroll (--dry-run, no daemon) on gait-pig.c3d with a
 * .mp of the lab's widths gives the strides of the same widths given as
 * options (the file was skipped there without --static before). */
static void subject_file_enroll(const char *rel)
{
    const char *name = strrchr(rel, '/') + 1;
    char dir[] = "/tmp/gait_ksubjXXXXXX", mp[64], walk[1024], args[2048];
    static char a[1 << 14], b[1 << 14];
    if (!getenv("GAIT_BUILD_ROOT") || !gait_test_data_path(walk, sizeof walk, rel) || !mkdtemp(dir)) {
        printf("%s: GAIT_BUILD_ROOT unset: gait enroll --subject-file not run\n", name);
        return;
    }
    snprintf(mp, sizeof mp, "%s/Subject.mp", dir);
    FILE *f = fopen(mp, "w");
    GAIT_CHECK(f != NULL, "%s: cannot write", mp);
    if (!f)
        return;
    fputs("$LeftLegLength = 870\n$RightLegLength = 875\n$LeftKneeWidth = 101\n"
          "$RightKneeWidth = 102\n$LeftAnkleWidth = 70\n$RightAnkleWidth = 71\n", f);
    fclose(f);
    snprintf(args, sizeof args, "enroll --subject x --dry-run --json '%s' --subject-file '%s'", walk, mp);
    int ra = gait_test_run_gait(args, a, sizeof a);
    snprintf(args, sizeof args, "enroll --subject x --dry-run --json '%s' --leg-length 0.870,0.875 "
             "--knee-width 0.101,0.102 --ankle-width 0.070,0.071", walk);
    int rb = gait_test_run_gait(args, b, sizeof b);
    printf("%s: gait enroll --dry-run with the subject file: exit %d, %s the options' strides\n", name,
           ra, strcmp(a, b) ? "NOT" : "exactly");
    GAIT_CHECK(ra == 0 && rb == 0 && a[0] && !strcmp(a, b), "%s: enroll --subject-file: %.200s", name, a);
    remove(mp);
    rmdir(dir);
}

int main(void)
{
    gait_test_require_data();
    kinect_runs();
    c3d_events();
    pig_angles("c3d/gait-pig.c3d", 0);
    pig_angles("c3d/gait-pig-nz.c3d", 0);
    pig_angles("c3d/gait-pig.c3d", 1);
    pig_angles("c3d/gait-pig-nz.c3d", 1);
    pig_angles("c3d/gait-pig.c3d", 2);
    pig_angles("c3d/gait-pig-nz.c3d", 2);
    pig_angles("c3d/gait-pig.c3d", 3);
    pig_angles("c3d/gait-pig-nz.c3d", 3);
    pig_angles("c3d/gait-pig.c3d", 4);
    pig_angles("c3d/gait-pig-nz.c3d", 4);
    pig_angles("c3d/gait-pig.c3d", 5);
    pig_angles("c3d/gait-pig-nz.c3d", 5);
    up_contradicted("c3d/gait-pig.c3d");
    subject_file_enroll("c3d/gait-pig.c3d");
    other_trials();
    opensim_vs_ik();
    return gait_test_report();
}
