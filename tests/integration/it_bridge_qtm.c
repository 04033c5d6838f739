/* Integration: `gait bridge --qtm`, live from Qualisys Track Manager's
 * real-time server. QTM is played by qtmfake.c (written from the
 * protocol's description, apart from the bridge's client): two recorded
 * Plug-in Gait walks (GAIT_DATA c3d/gait-pig.c3d, c3d/gait-pig-nz.c3d),
 * enrolled from their files, served as two measurements of RT from file,
 * their markers in millimetres as float32 as QTM sends them.
 *  - one bridge across both measurements: a stream each (ID, ID-2), each
 *    with its replay's strides, decisions and scores exactly;
 *  - a 3D component whose size overruns its packet: the packet refused
 *    and counted, the walker still found;
 *  - a frame of one marker fewer than the labels (QTM's settings changed):
 *    the stream ended, the parameters asked again, a new stream;
 *  - QTM gone in the middle of a measurement: what came is a stream,
 *    ended, exit 0;
 *  - a 120 Hz capture under --max-rate 100: QTM asked for every 2nd
 *    frame, a 60 Hz stream, the walker found;
 *  - QTM's skeleton of the walk (--skeleton any: its segments at the
 *    batch's joint centres, as a skeleton solver or a markerless system
 *    streams them, no heel): the replay's strides and decisions, scores
 *    within 1e-3;
 *  - QTM's force plates (GAIT_DATA c3d/gait-raw.c3d, two plates at
 *    800 Hz under a 50 Hz walk): sent in the plate's frame as the force
 *    on the plate (QTM's default), and in the lab's frame: the bridge
 *    finds which and turns the force, gaitd gives the plates to the feet,
 *    and each stride's kinetics (measured share, J2 per joint and side)
 *    are those of `gait replay --plates` of the file, within 1e-4; a QTM
 *    that refuses its Force settings: asked again without them, the
 *    walk's strides as the replay's;
 *  - refused with a message: no server at the address (at once, before
 *    DDS), --qtm with a file, --once without --qtm.
 * Skipped without GAIT_DATA. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gait/io.h"
#include "gait_proto.h"

#include "ithelp.h"
#include "qtmfake.h"

#define MAX_STRIDES IT_MAX_STRIDES

enum { REF, REF2, QTM1, QTM2, SIZE, COUNT1, COUNT2, CLOSE, HALF, SKEL, REFRAW, FPLATE, FLAB,
       NOFORCE, N_RUNS };
/* longest first: a stream counts under the first prefix it matches */
static const char *const run_id[N_RUNS] = { "ref-0",     "ref2-0",     "qtm-0",    "qtm-0-2",
                                            "qtmsize-0", "qtmcount-0", "qtmcount-0-2",
                                            "qtmclose-0", "qtmhalf-0", "qtmskel-0",
                                            "refraw-0", "qtmforce-0", "qtmforcelab-0",
                                            "qtmnoforce-0" };

static it_seen R[N_RUNS];
/* the results' kinetics, per run and stride */
static gait_v1_StrideKinetics K[N_RUNS][MAX_STRIDES];
static int has_k[N_RUNS][MAX_STRIDES];

static void on_result(const gait_v1_IdentifyResult *r, void *arg)
{
    it_seen *runs = arg;
    for (int k = 0; k < N_RUNS; k++)
        if (!strcmp(r->stream_id, run_id[k])) {
            it_seen_add(&runs[k], r);
            /* the same in every revision: the first's */
            if (r->stride_index < MAX_STRIDES && !has_k[k][r->stride_index]) {
                K[k][r->stride_index] = r->kinetics;
                has_k[k][r->stride_index] = 1;
            }
        }
}

/* run's strides' kinetics against ref's: the same strides, measured share
 * and J2 within tol (relative, the share absolute); the strides measured */
static int same_kinetics(int run, int ref, double tol)
{
    int measured = 0;
    double dmax = 0;
    for (int k = 0; k < MAX_STRIDES; k++) {
        if (has_k[ref][k] != has_k[run][k])
            it_fail("%s: stride %d's kinetics in one stream only", run_id[run], k);
        if (!has_k[ref][k])
            continue;
        const gait_v1_StrideKinetics *a = &K[ref][k], *b = &K[run][k];
        if (!(fabs(a->measured - b->measured) <= tol))
            it_fail("%s stride %d: measured share %.4f, %s's %.4f", run_id[run], k, b->measured,
                    run_id[ref], a->measured);
        measured += a->measured > 0.0f;
        it_log("%s stride %d: measured %.4f (%s %.4f), hip J2 %.4f %.4f (%.4f %.4f)", run_id[run],
               k, b->measured, run_id[ref], a->measured, b->j2_hip[0], b->j2_hip[1], a->j2_hip[0],
               a->j2_hip[1]);
        for (int sd = 0; sd < 2; sd++) {
            const float ja[3] = { a->j2_hip[sd], a->j2_knee[sd], a->j2_ankle[sd] };
            const float jb[3] = { b->j2_hip[sd], b->j2_knee[sd], b->j2_ankle[sd] };
            for (int j = 0; j < 3; j++) {
                if (!isfinite(ja[j]) && !isfinite(jb[j]))
                    continue;
                double d = fabs(ja[j] - jb[j]) / (fabs(ja[j]) > 1e-3 ? fabs(ja[j]) : 1e-3);
                if (!(d <= tol))
                    it_fail("%s stride %d: J2 of joint %d side %d %.5f, %s's %.5f", run_id[run],
                            k, j, sd, jb[j], run_id[ref], ja[j]);
                dmax = d > dmax ? d : dmax;
            }
        }
    }
    it_log("%s = %s: kinetics of %d strides (%d with measured forces), J2 within %.1e", run_id[run],
           run_id[ref], R[run].n, measured, dmax);
    return measured;
}

static int want_qtm1, want_qtm2;
static int both_in(void *arg)
{
    (void)arg;
    return R[QTM1].n >= want_qtm1 && R[QTM2].n >= want_qtm2;
}

/* The bridge p against a fake QTM serving trials: results taken until
 * done() (or quiet_s without one), then QTM closed; the bridge's exit
 * awaited. */
static void serve(dds_entity_t rd, const gait_trial *const *trials, size_t n, qf_fault fault,
                  size_t fault_frame, const it_env *e, const char *id, int once, const char *log,
                  int (*done)(void *), qf_stats *st, const char *opt, const char *val,
                  const char *skeleton, int force_lab)
{
    qf_options qo;
    memset(&qo, 0, sizeof qo);
    qo.trials = trials;
    qo.n_trials = n;
    qo.speed = 2.0;
    qo.gap_s = 0.5;
    qo.fault = fault;
    qo.fault_frame = fault_frame;
    qo.skeleton = skeleton;
    qo.force_lab = force_lab > 0;
    qo.refuse_force = force_lab == 2;
    qf_server *q = NULL;
    int port;
    if (qf_start(&q, &qo, &port) != 0)
        it_fail("the fake QTM did not start");
    char addr[64], dom[16];
    snprintf(addr, sizeof addr, "127.0.0.1:%d", port);
    snprintf(dom, sizeof dom, "%d", e->domain);
    /* opt: an option and its value, or with force_lab the walker's
     * height and mass (the kinetics need them) */
    const char *av[24] = { e->gait, "bridge", "--domain", dom, "--qtm", addr, "--stream-id", id,
                           "--json" };
    int na = 9;
    if (once)
        av[na++] = "--once";
    if (opt) {
        av[na++] = opt;
        av[na++] = val;
    }
    if (force_lab >= 0 && !opt) {
        av[na++] = "--height";
        av[na++] = "1.75";
        av[na++] = "--body-mass";
        av[na++] = "70";
    }
    av[na] = NULL;
    pid_t p = it_spawn(av, log);
    if (!once) {
        /* a live bridge runs until interrupted: until the results are in */
        double t_end = it_now() + 60;
        while (!done(NULL) && it_now() < t_end) {
            it_take_available(rd, on_result, R);
            it_sleep(0.1);
        }
        if (!done(NULL))
            it_fail("%s: the strides of both measurements did not come within 60 s", id);
        kill(p, SIGINT);
    }
    it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
    qf_stop(q, st);
}

/* run's strides, decisions and scores against ref's (within tol) */
static void same(int run, int ref, double tol)
{
    double dmax = 0;
    for (int k = 0; k < MAX_STRIDES; k++) {
        if (R[ref].has[k] != R[run].has[k])
            it_fail("%s: stride %d in one stream only", run_id[run], k);
        if (!R[ref].has[k])
            continue;
        if (strcmp(R[ref].top[k], R[run].top[k]) != 0)
            it_fail("%s stride %d: replay ranks %s first, QTM's %s", run_id[run], k,
                    R[ref].top[k], R[run].top[k]);
        double dd = fabs(R[ref].score[k] - R[run].score[k]);
        dmax = dd > dmax ? dd : dmax;
    }
    if (!(dmax <= tol))
        it_fail("%s: scores differ from %s's by up to %g (tolerance %g)", run_id[run],
                run_id[ref], dmax, tol);
    it_log("%s = %s: %d strides, top %s, scores within %.1e", run_id[run], run_id[ref], R[run].n,
           R[ref].top[0][0] ? R[ref].top[0] : R[ref].top[1], dmax);
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "bridge_qtm", 280);
    const char *data = getenv("GAIT_DATA");
    char walk[2][IT_PATH_MAX];
    if (!data || !*data)
        it_skip("GAIT_DATA not set: no Plug-in Gait recordings for the fake QTM to play");
    snprintf(walk[0], sizeof walk[0], "%s/c3d/gait-pig.c3d", data);
    snprintf(walk[1], sizeof walk[1], "%s/c3d/gait-pig-nz.c3d", data);
    if (access(walk[0], R_OK) != 0 || access(walk[1], R_OK) != 0)
        it_skip("%s lacks c3d/gait-pig.c3d or c3d/gait-pig-nz.c3d", data);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "bridge_qtm");
    char dom[16];
    snprintf(dom, sizeof dom, "%d", e.domain);

    /* refused with a message: no server (at once, before any DDS), a file
     * besides QTM, --once of a file */
    {
        char out[4096], err[8192];
        double t0 = it_now();
        int rc = it_run((const char *const[]){ e.gait, "bridge", "--domain", dom, "--qtm",
                                               "127.0.0.1:9", NULL },
                        20, out, sizeof out, err, sizeof err);
        if (rc != 1 || !strstr(err, "QTM at 127.0.0.1:9: 127.0.0.1:9: Connection refused"))
            it_fail("--qtm to a closed port: exit %d: %s", rc, err);
        it_log("no QTM at 127.0.0.1:9: exit 1 after %.2f s: %s", it_now() - t0, err);
        rc = it_run((const char *const[]){ e.gait, "bridge", "--domain", dom, "--qtm",
                                           "127.0.0.1", walk[0], NULL },
                    20, out, sizeof out, err, sizeof err);
        if (rc != 2 || !strstr(err, "--qtm takes the frames"))
            it_fail("--qtm with a file: exit %d: %s", rc, err);
        rc = it_run((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", "100",
                                           "--once", walk[0], NULL },
                    20, out, sizeof out, err, sizeof err);
        if (rc != 2 || !strstr(err, "--once applies to --qtm"))
            it_fail("--once without --qtm: exit %d: %s", rc, err);
    }

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    it_daemon d;
    it_gaitd_start(&d, &e, &ctx, state, NULL, 20);
    static const char *const ids[2] = { "pig", "pignz" };
    const char *const files[2] = { walk[0], walk[1] };
    it_enroll_files(&e, &ctx, ids, files, 2);
    dds_entity_t rd = it_result_reader(&ctx);

    gait_trial *t[2] = { NULL, NULL };
    gait_error ge;
    for (int k = 0; k < 2; k++)
        if (gait_trial_read(walk[k], &t[k], &ge) != 0)
            it_fail("read %s: %s", walk[k], ge.msg);
    char logp[N_RUNS][IT_PATH_MAX + 32];
    for (int k = 0; k < N_RUNS; k++)
        snprintf(logp[k], sizeof logp[k], "%s/%s.log", dir, run_id[k]);

    for (int k = 0; k < 2; k++) {
        pid_t p = it_spawn((const char *const[]){ e.gait, "replay", "--domain", dom, "--rate",
                                                  "2", "--stream-id", run_id[REF + k], walk[k],
                                                  NULL },
                           logp[REF + k]);
        it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, R);
    }
    int batch[2] = { it_batch_strides(walk[0]), it_batch_strides(walk[1]) };
    for (int k = 0; k < 2; k++)
        if (R[REF + k].n != batch[k])
            it_fail("the replay of %s: %d strides answered, the batch analysis finds %d",
                    walk[k], R[REF + k].n, batch[k]);
    want_qtm1 = batch[0];
    want_qtm2 = batch[1];

    /* one live bridge, two measurements */
    const gait_trial *const both[2] = { t[0], t[1] };
    qf_stats qs;
    serve(rd, both, 2, QF_FAULT_NONE, 0, &e, "qtm-0", 0, logp[QTM1], both_in, &qs, NULL, NULL,
          NULL, -1);
    it_log("fake QTM: %zu measurements, %zu + %zu frames, %zu parameter requests", qs.measurements,
           qs.frames_sent[0], qs.frames_sent[1], qs.param_requests);
    /* the file's markers are float32 millimetres, QTM sends the same
     * floats, and both readers take them times 1e-3: the same doubles */
    same(QTM1, REF, 0.0);
    same(QTM2, REF2, 0.0);
    static char text[1 << 16];
    it_read_text(logp[QTM1], text, sizeof text);
    it_log("the bridge across both measurements said:\n%s", text);
    char want[200];
    snprintf(want, sizeof want, "\"streams\":2,\"markers\":%zu,\"marker_set\":\"pig\",",
             gait_trial_n_points(t[1]));
    char ended[80];
    snprintf(ended, sizeof ended, "stream qtm-0-2 ended, %zu frames", gait_trial_n_frames(t[1]));
    if (!strstr(text, want) || !strstr(text, "\"packets_refused\":0,") ||
        !strstr(text, "\"interrupted\":true") || !strstr(text, ended))
        it_fail("the two measurements' bridge: want %s, '%s', no packet refused, interrupted, "
                "in:\n%s",
                want, ended, text);
    snprintf(want, sizeof want, "\"frames_sent\":%zu,",
             gait_trial_n_frames(t[0]) + gait_trial_n_frames(t[1]));
    if (!strstr(text, want))
        it_fail("the two measurements' bridge: want %s in:\n%s", want, text);

    /* a packet whose component overruns it: refused, counted */
    const gait_trial *const one[1] = { t[0] };
    serve(rd, one, 1, QF_FAULT_COMPONENT_SIZE, 60, &e, "qtmsize-0", 1, logp[SIZE], NULL, &qs,
          NULL, NULL, NULL, -1);
    it_read_text(logp[SIZE], text, sizeof text);
    snprintf(want, sizeof want, "\"frames_sent\":%zu,\"packets_refused\":1,",
             gait_trial_n_frames(t[0]) - 1);
    if (!strstr(text, "frame 61 refused: data packet: component 1 (type 1) of 1000000 bytes "
                      "overruns") ||
        !strstr(text, want))
        it_fail("overrunning component: want 'frame 61 refused' and %s in:\n%s", want, text);
    int right = 0;
    for (int k = 0; k < MAX_STRIDES; k++)
        right += R[SIZE].has[k] && !strcmp(R[SIZE].top[k], ids[0]);
    if (R[SIZE].n != batch[0] || right != R[SIZE].n)
        it_fail("overrunning component: %s first on %d of %d strides (want %d)", ids[0], right,
                R[SIZE].n, batch[0]);
    it_log("a component overrunning its packet: refused, %s first on %d of %d strides", ids[0],
           right, R[SIZE].n);

    /* one marker fewer than the labels: a new stream after new parameters
     * (the fake plays its measurement again from its first frame) */
    serve(rd, one, 1, QF_FAULT_MARKER_COUNT, 60, &e, "qtmcount-0", 1, logp[COUNT1], NULL, &qs,
          NULL, NULL, NULL, -1);
    it_read_text(logp[COUNT1], text, sizeof text);
    it_log("the bridge given a marker fewer said:\n%s", text);
    if (!strstr(text, "labels have changed") || !strstr(text, "\"streams\":2,") ||
        !strstr(text, "stream qtmcount-0 ended at the change, 60 frames") ||
        !strstr(text, "\"packets_refused\":1,") || qs.param_requests != 2)
        it_fail("a marker fewer: want the labels changed, 2 streams, 1 refusal, 2 parameter "
                "requests (%zu) in:\n%s",
                qs.param_requests, text);
    same(COUNT2, REF, 0.0);

    /* QTM gone in a measurement: the frames so far, a stream ended */
    serve(rd, one, 1, QF_FAULT_CLOSE, 100, &e, "qtmclose-0", 1, logp[CLOSE], NULL, &qs,
          NULL, NULL, NULL, -1);
    it_read_text(logp[CLOSE], text, sizeof text);
    if (!strstr(text, "the server closed the connection") ||
        !strstr(text, "\"frames_sent\":100,") || !strstr(text, "\"interrupted\":false"))
        it_fail("QTM gone: want its closing said, 100 frames sent, in:\n%s", text);
    it_log("QTM gone after 100 frames: exit 0, %d strides answered of its stream", R[CLOSE].n);

    /* 120 Hz above --max-rate 100: QTM's every 2nd frame, a 60 Hz stream */
    const gait_trial *const nz[1] = { t[1] };
    serve(rd, nz, 1, QF_FAULT_NONE, 0, &e, "qtmhalf-0", 1, logp[HALF], NULL, &qs, "--max-rate",
          "100", NULL, -1);
    it_read_text(logp[HALF], text, sizeof text);
    snprintf(want, sizeof want, "\"frames_sent\":%zu,", (gait_trial_n_frames(t[1]) + 1) / 2);
    if (!strstr(text, "QTM captures at 120 Hz, above --max-rate 100: every 2nd frame, 60 Hz") ||
        !strstr(text, want))
        it_fail("120 Hz under --max-rate 100: want every 2nd frame and %s in:\n%s", want, text);
    right = 0;
    for (int k = 0; k < MAX_STRIDES; k++)
        right += R[HALF].has[k] && !strcmp(R[HALF].top[k], ids[1]);
    if (R[HALF].n < 1 || right != R[HALF].n)
        it_fail("120 Hz at 60: %s first on %d of %d strides", ids[1], right, R[HALF].n);
    it_log("120 Hz under --max-rate 100: every 2nd frame, %s first on %d of %d strides (%d at "
           "120 Hz)",
           ids[1], right, R[HALF].n, R[REF2].n);

    /* QTM's skeleton of the walk (its segments at the joint centres the
     * batch computes): the joints streamed as they are, no heel */
    serve(rd, one, 1, QF_FAULT_NONE, 0, &e, "qtmskel-0", 1, logp[SKEL], NULL, &qs, "--skeleton",
          "any", "pig", -1);
    it_read_text(logp[SKEL], text, sizeof text);
    it_log("the skeleton's bridge said:\n%s", text);
    snprintf(want, sizeof want, "\"frames_sent\":%zu,", gait_trial_n_frames(t[0]));
    if (!strstr(text, "skeleton 'pig' (13 segments) at 50 Hz: stream qtmskel-0") ||
        !strstr(text, want) || !strstr(text, "\"skeleton\":\"pig\""))
        it_fail("the skeleton's bridge: want its stream and %s in:\n%s", want, text);
    same(SKEL, REF, 1e-3);

    /* QTM's force plates: gait-raw.c3d's two plates, in the plate's frame
     * as the force on the plate (QTM's default), then in the lab's; the
     * kinetics those of replay --plates of the file */
    char raw[IT_PATH_MAX];
    snprintf(raw, sizeof raw, "%s/c3d/gait-raw.c3d", data);
    gait_trial *tr = NULL;
    if (gait_trial_read(raw, &tr, &ge) != 0)
        it_fail("read %s: %s", raw, ge.msg);
    if (gait_trial_n_plates(tr) != 2)
        it_fail("%s: %zu force plates, 2 expected", raw, gait_trial_n_plates(tr));
    /* the strides' kinetics need the walker's height (no head) and mass */
    pid_t rp = it_spawn((const char *const[]){ e.gait, "replay", "--domain", dom, "--rate", "2",
                                               "--plates", "--height", "1.75", "--body-mass",
                                               "70", "--stream-id", run_id[REFRAW], raw, NULL },
                        logp[REFRAW]);
    it_take_results(rd, rp, 90, 3.0, 10.0, on_result, NULL, R);
    const gait_trial *const rw[1] = { tr };
    static const char *const frame_said[2] = {
        "values in the plate's frame, the force on the plate (turned into the reaction on the "
        "walker)",
        "values in the lab's frame, the force on the plate (turned into the reaction on the "
        "walker)"
    };
    for (int lab = 0; lab < 2; lab++) {
        int run = lab ? FLAB : FPLATE;
        serve(rd, rw, 1, QF_FAULT_NONE, 0, &e, run_id[run], 1, logp[run], NULL, &qs, NULL,
              NULL, NULL, lab);
        it_read_text(logp[run], text, sizeof text);
        it_log("the force plates' bridge (%s frame) said:\n%s", lab ? "lab" : "plate", text);
        /* a plate's frames loaded below 100 N before its first load
         * above (its frame not known yet, the frames before heel strike)
         * dropped: at most one each here */
        const char *q = strstr(text, "\"plate_frames_undecided\":");
        int undecided = q ? atoi(q + strlen("\"plate_frames_undecided\":")) : -1;
        if (!strstr(text, "2 force plates (their values: their frame found from their first "
                          "load)") ||
            !strstr(text, frame_said[lab]) || !strstr(text, "\"plates\":2,") ||
            undecided < 0 || undecided > 2 ||
            !strstr(text, "\"plate_intervals_cut\":0,\"forces_refused\":0,"))
            it_fail("the force plates' bridge: want 2 plates, '%s', at most 2 frames "
                    "undecided, none cut or refused in:\n%s",
                    frame_said[lab], text);
        if (same_kinetics(run, REFRAW, 1e-4) < 1)
            it_fail("%s: no stride's forces measured", run_id[run]);
    }
    /* a QTM that will not give its Force settings: asked again without
     * them, the markers streamed, the walk's strides as the replay's */
    serve(rd, rw, 1, QF_FAULT_NONE, 0, &e, run_id[NOFORCE], 1, logp[NOFORCE], NULL, &qs, NULL,
          NULL, NULL, 2);
    it_read_text(logp[NOFORCE], text, sizeof text);
    if (!strstr(text, "QTM: Parse error: asked again without the force plates") ||
        !strstr(text, "\"plates\":0,"))
        it_fail("a QTM refusing its Force settings: want them asked again without, no plates, "
                "in:\n%s",
                text);
    same(NOFORCE, REFRAW, 1e-4);
    gait_trial_free(tr);

    for (int k = 0; k < 2; k++)
        gait_trial_free(t[k]);
    gc_close(&ctx);
    it_gaitd_stop_clean(&d, 10);
    return 0;
}
