/* gait replay: recorded trials as live capture streams (the stand-in for a
 * capture system). */
#include <malloc.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "gait/io.h"
#include "ddsclient.h"
#include "kinopts.h"
#include "replay.h"

static void replay_help(FILE *f)
{
    fprintf(f,
            "usage: gait replay [OPTIONS] FILE...\n"
            "Publish recorded trials (C3D, TRC, Kinect CSV) as live Frame streams, each\n"
            "announced by its StreamInfo first: the stand-in for a capture system.\n"
            "  --rate X               speed factor (1 = real time, the default; 2 = twice)\n"
            "  --as-fast-as-possible  no pacing (gaitd's reliable readers throttle)\n"
            "  --streams N            N streams at once (files used round-robin; default:\n"
            "                         one stream per file)\n"
            "  --loop K               play each trial K times (time and seq keep growing)\n"
            "  --stream-prefix P      stream ids P0, P1, ... (default \"replay-\")\n"
            "  --stream-id ID         the id of a single stream (instead of the prefix)\n"
            "  --subject ID           StreamInfo.claimed_subject_id (an enrollment walk)\n"
            GR_BODY_USAGE
            "  --forces FILE          the ground reaction forces (MOT/STO) of a single trial;\n"
            "                         a trial with force plates (C3D, or with this file) sends\n"
            "                         them per foot in each Frame (StreamInfo.has_forces): the\n"
            "                         strides' kinetics take them as measured\n"
            "  --no-forces            send no forces (the kinetics estimate them)\n"
            "  --plates               send the plates as they are (Frame.plates), not per foot:\n"
            "                         gaitd gives them to the feet (a capture system that\n"
            "                         does not assign them)\n"
            "  --stagger S            start offset between streams, seconds (default 0)\n"
            "  --linger S             keep the streams announced S s after the last frame\n"
            "  --no-dispose           do not dispose the streams at the end\n");
    fputs(GC_KIN_OPTIONS_SHORT, f);
    gc_common_help(f);
}

static void on_signal(int sig)
{
    (void)sig;
    gr_request_stop();
}

int gait_cmd_replay(int argc, char **argv)
{
    const char *cmd = "replay";
    gc_opts o;
    gc_opts_default(&o);
    gr_opts ro = { .speed = 1.0, .loops = 1, .stagger_s = 0, .linger_s = 0.5, .dispose = 1 };
    gr_body body;
    gr_body_init(&body);
    ro.body = &body;
    gait_kin_options ko;
    gait_kin_options_default(&ko);
    gc_static kst;
    memset(&kst, 0, sizeof kst);
    int kr;
    long n_streams = 0, loops = 1;
    const char *prefix = "replay-", *single_id = NULL, *subject = "", *forces = NULL;
    int no_forces = 0, raw_plates = 0;
    char **files = calloc((size_t)argc + 1, sizeof *files);
    int n_files = 0, rc = GAIT_EXIT_USAGE;
    gc_frames *frames = NULL;
    gr_stream *streams = NULL;
    if (!files)
        return GAIT_EXIT_FAIL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int c = gc_parse_common(&o, argc, argv, &i, cmd);
        if (c < 0)
            goto out;
        if (c)
            continue;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            replay_help(stdout);
            rc = GAIT_EXIT_OK;
            goto out;
        }
        int has_val = i + 1 < argc;
        if (!strcmp(a, "--rate") && has_val) {
            if (gc_parse_double(argv[++i], 0.01, 1000, &ro.speed, "--rate", cmd))
                goto out;
        } else if (!strcmp(a, "--as-fast-as-possible")) {
            ro.speed = 0;
        } else if (!strcmp(a, "--streams") && has_val) {
            if (gc_parse_long(argv[++i], 1, 100000, &n_streams, "--streams", cmd))
                goto out;
        } else if (!strcmp(a, "--loop") && has_val) {
            if (gc_parse_long(argv[++i], 1, 1000000, &loops, "--loop", cmd))
                goto out;
        } else if (!strcmp(a, "--stream-prefix") && has_val) {
            prefix = argv[++i];
        } else if (!strcmp(a, "--stream-id") && has_val) {
            single_id = argv[++i];
        } else if (!strcmp(a, "--subject") && has_val) {
            subject = argv[++i];
        } else if (!strcmp(a, "--stagger") && has_val) {
            if (gc_parse_double(argv[++i], 0, 3600, &ro.stagger_s, "--stagger", cmd))
                goto out;
        } else if (!strcmp(a, "--linger") && has_val) {
            if (gc_parse_double(argv[++i], 0, 3600, &ro.linger_s, "--linger", cmd))
                goto out;
        } else if (!strcmp(a, "--no-dispose")) {
            ro.dispose = 0;
        } else if (!strcmp(a, "--forces") && has_val) {
            forces = argv[++i];
        } else if (!strcmp(a, "--no-forces")) {
            no_forces = 1;
        } else if (!strcmp(a, "--plates")) {
            raw_plates = 1;
        } else if ((kr = gr_body_option(&body, cmd, argc, argv, &i)) != 0 ||
                   (kr = gc_kin_option(cmd, argc, argv, &i, &ko)) != 0 ||
                   (kr = gc_static_option(cmd, argc, argv, &i, "--static", &kst)) != 0) {
            if (kr < 0)
                goto out;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "gait %s: unknown option or missing value: %s\n", cmd, a);
            goto out;
        } else {
            files[n_files++] = argv[i];
        }
    }
    if (!n_files) {
        fprintf(stderr, "gait %s: give at least one trial FILE (see --help)\n", cmd);
        goto out;
    }
    if (ko.events != GAIT_EVENTS_AUTO) {
        fprintf(stderr, "gait %s: --events: gaitd finds a live stream's events itself\n", cmd);
        goto out;
    }
    if (n_streams == 0)
        n_streams = n_files;
    if (single_id && (n_streams != 1 || !gc_valid_id(single_id))) {
        fprintf(stderr, "gait %s: --stream-id needs a single stream and a valid id\n", cmd);
        goto out;
    }
    if (*subject && !gc_valid_id(subject)) {
        fprintf(stderr, "gait %s: invalid --subject '%s'\n", cmd, subject);
        goto out;
    }
    if (raw_plates && no_forces) {
        fprintf(stderr, "gait %s: --plates and --no-forces exclude each other\n", cmd);
        goto out;
    }
    if (forces && (n_files != 1 || no_forces)) {
        fprintf(stderr, "gait %s: --forces goes with a single trial and not with --no-forces\n",
                cmd);
        goto out;
    }
    ro.loops = (unsigned)loops;
    ro.progress = gc_progress_enabled(&o);

    rc = GAIT_EXIT_FAIL;
    frames = calloc((size_t)n_files, sizeof *frames);
    streams = calloc((size_t)n_streams, sizeof *streams);
    if (!frames || !streams)
        goto out;
    for (int i = 0; i < n_files; i++) {
        gait_trial *t = NULL;
        gait_kin_options fo;
        int sr = gc_kin_file_options(cmd, &ko, &kst, files[i], &fo, NULL);
        if (sr != 0) {
            rc = sr;
            goto out;
        }
        if ((rc = gc_trial_read(files[i], &t, cmd)) != 0)
            goto out;
        gait_error ge;
        if (forces && gait_trial_attach_grf(t, forces, &ge)) {
            fprintf(stderr, "gait %s: --forces %s: %s\n", cmd, forces, ge.msg);
            gait_trial_free(t);
            rc = GAIT_EXIT_FAIL;
            goto out;
        }
        int r = gc_frames_from_trial(t, &fo, &frames[i], cmd, files[i]);
        /* its plates per foot, as a capture system streams them (a trial
         * whose plates cannot be assigned goes without) */
        if (r == 0 && raw_plates)
            (void)gc_frames_plates(t, &frames[i], cmd, files[i]);
        else if (r == 0 && !no_forces)
            (void)gc_frames_foot_forces(t, &fo, &frames[i], cmd, files[i]);
        gait_trial_free(t);
        if (r != 0)
            goto out;
    }
    for (long k = 0; k < n_streams; k++) {
        gr_stream *s = &streams[k];
        if (single_id)
            snprintf(s->id, sizeof s->id, "%s", single_id);
        else
            snprintf(s->id, sizeof s->id, "%s%ld", prefix, k);
        if (!gc_valid_id(s->id)) {
            fprintf(stderr, "gait %s: stream id '%s' is invalid (prefix too long?)\n", cmd, s->id);
            rc = GAIT_EXIT_USAGE;
            goto out;
        }
        s->src = &frames[k % n_files];
        snprintf(s->claimed_subject, sizeof s->claimed_subject, "%s", subject);
    }
    /* A publisher of many streams: Cyclone's write batching (the frames of
     * one round packed into few datagrams, sent at dds_write_flush) on top
     * of the configuration, and freed memory kept in the process (a
     * sample is allocated per write and freed at its acknowledgement;
     * glibc's trimming turns that into page faults: about 40 % of the
     * publisher's CPU time at 50k frames/s). One malloc arena: the
     * writing thread allocates, Cyclone's receive thread frees at the
     * acknowledgement, and with an arena per thread a 1000-stream
     * publisher settled, from run to run, at 290 or at 550 MB and at 6-7
     * or 11-14 us a frame; with one, 291 MB and 5-7 us every time. */
    mallopt(M_MMAP_THRESHOLD, 4 << 20);
    mallopt(M_TRIM_THRESHOLD, 64 << 20);
    mallopt(M_TOP_PAD, 4 << 20);
    mallopt(M_ARENA_MAX, 1);
    static char uri[8192];
    const char *base = getenv("CYCLONEDDS_URI");
    if (base && *base && strlen(base) < sizeof uri - 128 && !strstr(base, "WriteBatch")) {
        snprintf(uri, sizeof uri, "%s,<Internal><WriteBatch>true</WriteBatch></Internal>", base);
        setenv("CYCLONEDDS_URI", uri, 1);
    }
    gc_ctx ctx;
    if (gc_open(&ctx, &o, cmd) != 0)
        goto out;
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    gr_stats st;
    rc = gr_run(&ctx, streams, (size_t)n_streams, &ro, NULL, NULL, &st);
    gc_close(&ctx);
    if (rc == GAIT_EXIT_OK || st.frames_sent) {
        if (o.json)
            printf("{\"streams\":%ld,\"frames_sent\":%llu,\"write_errors\":%llu,\"elapsed_s\":%.3f,"
                   "\"frames_per_s\":%.1f}\n",
                   n_streams, (unsigned long long)st.frames_sent,
                   (unsigned long long)st.write_errors, st.elapsed_s, st.frames_per_s);
        else if (!o.quiet)
            fprintf(stderr, "gait %s: %ld streams, %llu frames in %.2f s (%.0f frames/s), %llu "
                            "write errors\n",
                    cmd, n_streams, (unsigned long long)st.frames_sent, st.elapsed_s,
                    st.frames_per_s, (unsigned long long)st.write_errors);
    }
out:
    if (frames)
        for (int i = 0; i < n_files; i++)
            gc_frames_free(&frames[i]);
    free(frames);
    free(streams);
    free(files);
    return rc;
}
