/* gait enroll / identify / list / show / delete / watch / status: the
 * commands that talk to a running gaitd over DDS (see clients/README.md). */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gait_proto.h"

#include "commands.h"
#include "ddsclient.h"
#include "kinopts.h"
#include "gait/trial.h"

/* The options every daemon command shares, and --help, at argv[*i]:
 * ARG_ERROR (a bad common option, said), ARG_DONE (consumed: go on),
 * ARG_HELP (help printed to stdout: exit 0) or ARG_OWN (the command's
 * own). */
enum { ARG_ERROR = -1, ARG_OWN = 0, ARG_DONE = 1, ARG_HELP = 2 };
static int common_arg(gc_opts *o, int argc, char **argv, int *i, const char *cmd,
                      void (*help)(FILE *))
{
    int c = gc_parse_common(o, argc, argv, i, cmd);
    if (c < 0)
        return ARG_ERROR;
    if (c)
        return ARG_DONE;
    if (!strcmp(argv[*i], "-h") || !strcmp(argv[*i], "--help")) {
        help(stdout);
        return ARG_HELP;
    }
    return ARG_OWN;
}

static void print_time_ns(FILE *f, int64_t ns)
{
    if (ns <= 0) {
        fputs("-", f);
        return;
    }
    time_t s = (time_t)(ns / 1000000000LL);
    struct tm tm;
    gmtime_r(&s, &tm);
    char buf[32];
    strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    fputs(buf, f);
}

/* Strides of the files, for enroll and identify; returns the count, or
 * minus the exit code (said: 4 a file or static that does not exist, 1
 * one that cannot be read). */
static int strides_of_files(char **files, int n_files, const gait_kin_options *ko,
                            const gc_static *st, gait_v1_StrideRecord *out, size_t cap,
                            const char *cmd, int progress)
{
    size_t k = 0;
    for (int i = 0; i < n_files; i++) {
        if (progress)
            fprintf(stderr, "\rgait %s: reading %d/%d %s\033[K", cmd, i + 1, n_files, files[i]);
        gait_trial *t = NULL;
        gait_kin_options fo;
        int code = gc_kin_file_options(cmd, ko, st, files[i], &fo, NULL);
        if (!code)
            code = gc_trial_read(files[i], &t, cmd);
        if (code) {
            gc_strides_free(out, k);
            return -code;
        }
        int n = gc_trial_strides(t, &fo, out + k, cap - k, cmd, files[i]);
        gait_trial_free(t);
        if (n < 0) {
            gc_strides_free(out, k);
            return -GAIT_EXIT_FAIL;
        }
        k += (size_t)n;
        if (k >= cap)
            break;
    }
    if (progress)
        fprintf(stderr, "\r\033[K");
    return (int)k;
}

/* The strides of the trial files, in a new array (*out, gc_strides_free
 * and free it): their number, or minus the exit code (said) when none was
 * read. */
static int load_strides(char **files, int n_files, const gait_kin_options *ko,
                        const gc_static *st, const char *cmd, int progress,
                        gait_v1_StrideRecord **out)
{
    gait_v1_StrideRecord *strides = calloc(gait_v1_STRIDES_MAX, sizeof *strides);
    *out = NULL;
    if (!strides)
        return -GAIT_EXIT_FAIL;
    /* every file there before the first is read: a missing one is exit 4 */
    int n = gc_input_files(cmd, files, n_files, NULL);
    if (n)
        n = -n;
    else
        n = strides_of_files(files, n_files, ko, st, strides, gait_v1_STRIDES_MAX, cmd, progress);
    if (n == 0)
        fprintf(stderr, "gait %s: no stride found in the file(s)\n", cmd);
    if (n <= 0) {
        free(strides);
        return n ? n : -GAIT_EXIT_FAIL;
    }
    *out = strides;
    return n;
}

/* --height and --mass, the walker's hints: 1 consumed, 0 not these, -1
 * a bad value (said). */
static int hint_arg(char **argv, int *i, int has_val, double *height, double *mass,
                    const char *cmd)
{
    const char *a = argv[*i];
    if (!strcmp(a, "--height") && has_val)
        return gc_parse_double(argv[++*i], 0.3, 3, height, "--height", cmd) ? -1 : 1;
    if (!strcmp(a, "--mass") && has_val)
        return gc_parse_double(argv[++*i], 1, 500, mass, "--mass", cmd) ? -1 : 1;
    return 0;
}

/* ------------------------------------------------------------ enroll */

static void enroll_help(FILE *f)
{
    fprintf(f,
            "usage: gait enroll --subject ID [OPTIONS] FILE...\n"
            "       gait enroll --subject ID --stream NAME [--strides N] [OPTIONS]\n"
            "Enroll a subject in gaitd's gallery, from the strides of trial files (C3D, TRC,\n"
            "Kinect CSV; at most 32 strides) or from the next N good strides of a live stream.\n"
            "  --subject ID       subject id (1..63 of [A-Za-z0-9._:@/-])\n"
            "  --name TEXT        display name\n"
            "  --replace          replace the subject's templates (default: add)\n"
            "  --baseline         these strides become the subject's own baseline: its\n"
            "                     deviation reference from now on (e.g. the session before\n"
            "                     a treatment; the previous baseline still identifies)\n"
            "  --stream NAME      enroll from a live stream\n"
            "  --strides N        strides to collect from the stream (default: gaitd's)\n"
            "  --enroll-timeout S live enrollment deadline (default: gaitd's)\n"
            "  --height M, --mass KG  subject hints\n"
            "  --dry-run          only compute and summarise the strides (no gaitd)\n");
    fputs(GC_KIN_OPTIONS_SHORT, f);
    gc_common_help(f);
}

static void strides_summary(const gait_v1_StrideRecord *s, int n, int json)
{
    for (int i = 0; i < n; i++) {
        if (json)
            printf("{\"stride\":%d,\"side\":\"%s\",\"start_s\":%.3f,\"time_s\":%.3f,"
                   "\"speed_mps\":%.3f,\"quality\":%.3f,\"curves\":%u}\n",
                   i, gc_side_name(s[i].side), (double)s[i].start_ns * 1e-9, s[i].stride_time_s,
                   s[i].speed_mps, (double)s[i].quality, s[i].curves._length);
        else
            printf("stride %2d %-5s start %7.3f s  time %.3f s  speed %.2f m/s  quality %.2f  "
                   "%u curves\n",
                   i, gc_side_name(s[i].side), (double)s[i].start_ns * 1e-9, s[i].stride_time_s,
                   s[i].speed_mps, (double)s[i].quality, s[i].curves._length);
    }
}

int gait_cmd_enroll(int argc, char **argv)
{
    const char *cmd = "enroll";
    gc_opts o;
    gc_opts_default(&o);
    gait_kin_options ko;
    gait_kin_options_default(&ko);
    gc_static st;
    memset(&st, 0, sizeof st);
    const char *subject = NULL, *name = "", *stream = NULL;
    long n_strides = 0;
    double enroll_timeout = 0, height = 0, mass = 0;
    int replace = 0, baseline = 0, dry_run = 0;
    char **files = calloc((size_t)argc + 1, sizeof *files);
    int n_files = 0;
    if (!files)
        return GAIT_EXIT_FAIL;
    int rc = GAIT_EXIT_USAGE;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int c = common_arg(&o, argc, argv, &i, cmd, enroll_help);
        if (c == ARG_HELP)
            rc = GAIT_EXIT_OK;
        if (c == ARG_ERROR || c == ARG_HELP)
            goto out;
        if (c == ARG_DONE)
            continue;
        int has_val = i + 1 < argc, h;
        if (!strcmp(a, "--replace")) {
            replace = 1;
        } else if (!strcmp(a, "--baseline")) {
            baseline = 1;
        } else if (!strcmp(a, "--dry-run")) {
            dry_run = 1;
        } else if (!strcmp(a, "--subject") && has_val) {
            subject = argv[++i];
        } else if (!strcmp(a, "--name") && has_val) {
            name = argv[++i];
        } else if (!strcmp(a, "--stream") && has_val) {
            stream = argv[++i];
        } else if (!strcmp(a, "--strides") && has_val) {
            if (gc_parse_long(argv[++i], 1, 1000, &n_strides, "--strides", cmd))
                goto out;
        } else if (!strcmp(a, "--enroll-timeout") && has_val) {
            if (gc_parse_double(argv[++i], 0.1, 86400, &enroll_timeout, "--enroll-timeout", cmd))
                goto out;
        } else if ((h = hint_arg(argv, &i, has_val, &height, &mass, cmd)) != 0 ||
                   (h = gc_kin_option(cmd, argc, argv, &i, &ko)) != 0 ||
                   (h = gc_static_option(cmd, argc, argv, &i, "--static", &st)) != 0) {
            if (h < 0)
                goto out;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "gait %s: unknown option or missing value: %s\n", cmd, a);
            goto out;
        } else {
            files[n_files++] = argv[i];
        }
    }
    if (!subject || !gc_valid_id(subject)) {
        fprintf(stderr, "gait %s: --subject ID is required (1..63 of [A-Za-z0-9._:@/-])\n", cmd);
        goto out;
    }
    if (!stream && n_files == 0) {
        fprintf(stderr, "gait %s: give trial FILEs or --stream NAME\n", cmd);
        goto out;
    }
    if (stream && n_files) {
        fprintf(stderr, "gait %s: --stream and FILEs are exclusive\n", cmd);
        goto out;
    }
    if (stream && !gc_valid_id(stream)) {
        fprintf(stderr, "gait %s: invalid stream id '%s'\n", cmd, stream);
        goto out;
    }
    int progress = gc_progress_enabled(&o);

    gait_v1_EnrollRequest req;
    memset(&req, 0, sizeof req);
    gait_v1_StrideRecord *strides = NULL;
    int n = 0;
    if (!stream) {
        n = load_strides(files, n_files, &ko, &st, cmd, progress, &strides);
        if (n < 0) {
            rc = -n;
            goto out;
        }
        if (dry_run) {
            strides_summary(strides, n, o.json);
            gc_strides_free(strides, (size_t)n);
            free(strides);
            rc = GAIT_EXIT_OK;
            goto out;
        }
    }

    gc_ctx ctx;
    rc = GAIT_EXIT_FAIL;
    if (gc_open(&ctx, &o, cmd) != 0)
        goto out_strides;
    gc_rpc rpc;
    if (gc_rpc_open(&rpc, &ctx, &gait_v1_EnrollRequest_desc,
                    gait_proto_topic_name(GAIT_TOPIC_ENROLL_REQUEST), &gait_v1_EnrollReply_desc,
                    gait_proto_topic_name(GAIT_TOPIC_ENROLL_REPLY)) != 0)
        goto out_ctx;
    if (gc_rpc_wait_daemon(&rpc, o.timeout_s) != 0) {
        rc = gc_no_daemon(&ctx, cmd);
        goto out_ctx;
    }
    snprintf(req.client_id, sizeof req.client_id, "%s", ctx.client_id);
    req.request_id = ctx.next_request_id++;
    snprintf(req.subject_id, sizeof req.subject_id, "%s", subject);
    if (gait_proto_set_string(req.display_name, sizeof req.display_name, name) != 0) {
        fprintf(stderr, "gait %s: --name is longer than %d characters\n", cmd, gait_v1_NAME_LEN);
        rc = GAIT_EXIT_USAGE;
        goto out_ctx;
    }
    req.replace = replace;
    req.baseline = baseline;
    req.height_m = height;
    req.body_mass_kg = mass;
    if (stream) {
        req.source = gait_v1_ENROLL_FROM_STREAM;
        snprintf(req.stream_id, sizeof req.stream_id, "%s", stream);
        req.n_strides = (uint32_t)n_strides;
        req.timeout_ms = (uint32_t)(enroll_timeout * 1000.0);
    } else {
        req.source = gait_v1_ENROLL_FROM_STRIDES;
        req.strides._buffer = strides;
        req.strides._length = req.strides._maximum = (uint32_t)n;
        req.strides._release = false;
    }
    dds_return_t wr = gait_proto_write(rpc.req_w, &gait_v1_EnrollRequest_desc, &req);
    if (wr < 0) {
        fprintf(stderr, "gait %s: cannot send the request: %s\n", cmd, dds_strretcode(wr));
        goto out_rpc;
    }
    /* Live enrollment: intermediate IN_PROGRESS replies, then the final one. */
    double wait_s = o.timeout_s + (stream ? (enroll_timeout > 0 ? enroll_timeout : 120.0) : 0);
    double t_end = gc_now() + wait_s;
    gait_v1_EnrollReply rep;
    int got = 0;
    for (;;) {
        memset(&rep, 0, sizeof rep);
        double left = t_end - gc_now();
        if (left <= 0 || gc_rpc_wait_reply(&rpc, req.request_id, &rep, sizeof rep,
                                           &gait_v1_EnrollReply_desc, left) != 0)
            break;
        got = 1;
        if (rep.status != gait_v1_STATUS_IN_PROGRESS)
            break;
        if (progress)
            fprintf(stderr, "\rgait %s: %s: %u/%u strides from %s\033[K", cmd, subject,
                    rep.strides_collected, rep.strides_needed, stream ? stream : "files");
        if (o.json) {
            printf("{\"event\":\"progress\",\"subject\":");
            gc_json_str(stdout, subject);
            printf(",\"collected\":%u,\"needed\":%u}\n", rep.strides_collected,
                   rep.strides_needed);
            fflush(stdout);
        }
        dds_sample_free(&rep, &gait_v1_EnrollReply_desc, DDS_FREE_CONTENTS);
        got = 0;
    }
    if (progress)
        fprintf(stderr, "\r\033[K");
    if (!got) {
        fprintf(stderr, "gait %s: no reply from gaitd on domain %d within %g s\n", cmd, o.domain,
                wait_s);
        rc = GAIT_EXIT_NODAEMON;
        goto out_rpc;
    }
    if (o.json) {
        printf("{\"subject\":");
        gc_json_str(stdout, rep.subject_id[0] ? rep.subject_id : subject);
        printf(",\"status\":\"%s\",\"reason\":", gc_status_name(rep.status));
        gc_json_str(stdout, rep.reason);
        printf(",\"strides_sent\":%d,\"strides_used\":%u,\"templates_stored\":%u,\"verdicts\":[",
               n, rep.strides_collected, rep.templates_stored);
        for (uint32_t i = 0; i < rep.verdicts._length; i++)
            printf("%s{\"index\":%u,\"reason\":\"%s\",\"quality\":%.3f}", i ? "," : "",
                   rep.verdicts._buffer[i].index, gc_reason_name(rep.verdicts._buffer[i].reason),
                   (double)rep.verdicts._buffer[i].quality);
        printf("]}\n");
    } else if (rep.status == gait_v1_STATUS_OK) {
        if (!o.quiet)
            printf("enrolled %s: %u strides used, %u templates stored\n", subject,
                   rep.strides_collected, rep.templates_stored);
    } else {
        fprintf(stderr, "gait %s: %s: %s%s%s\n", cmd, subject, gc_status_name(rep.status),
                rep.reason[0] ? ": " : "", rep.reason);
        for (uint32_t i = 0; i < rep.verdicts._length; i++)
            if (rep.verdicts._buffer[i].reason != gait_v1_REASON_NONE)
                fprintf(stderr, "  stride %u: %s (quality %.2f)\n", rep.verdicts._buffer[i].index,
                        gc_reason_name(rep.verdicts._buffer[i].reason),
                        (double)rep.verdicts._buffer[i].quality);
    }
    rc = gc_exit_for_status(rep.status);
    dds_sample_free(&rep, &gait_v1_EnrollReply_desc, DDS_FREE_CONTENTS);
out_rpc:
    gc_rpc_close(&rpc);
out_ctx:
    gc_close(&ctx);
out_strides:
    if (strides) {
        gc_strides_free(strides, (size_t)n);
        free(strides);
    }
out:
    free(files);
    return rc;
}

/* ------------------------------------------------------------ identify */

static void json_or_null(FILE *f, double v, const char *fmt)
{
    if (isfinite(v))
        fprintf(f, fmt, v);
    else
        fputs("null", f);
}

/* The walk's deviation of an IdentifyReply, one line per reference and
 * side: the joints' GPS (deg) and, against the normative reference, z. */
static void print_walk_deviation(const gait_v1_IdentifyReply *rep)
{
    if (!rep->deviations._length) {
        printf("deviation: none (gaitd has no normative_file)\n");
        return;
    }
    printf("deviation (mean over the strides): GPS %.1f deg, GDI %.1f\n",
           (double)rep->gps_overall_deg, (double)rep->gdi);
    for (int ref = 0; ref < 2; ref++) {
        if (ref && rep->baseline_subject[0])
            printf("against %s's own baseline: GPS %.1f deg\n", rep->baseline_subject,
                   (double)rep->baseline_gps_deg);
        for (int side = gait_v1_SIDE_LEFT; side <= gait_v1_SIDE_RIGHT; side++) {
            char line[256];
            size_t len = 0;
            for (uint32_t i = 0; i < rep->deviations._length; i++) {
                const gait_v1_Deviation *d = &rep->deviations._buffer[i];
                if ((int)d->reference != ref || (int)d->side != side)
                    continue;
                int w = ref ? snprintf(line + len, sizeof line - len, "  %s %.1f deg",
                                       gc_channel_name(d->channel), (double)d->gps_deg)
                            : snprintf(line + len, sizeof line - len, "  %s %.1f deg z %.1f",
                                       gc_channel_name(d->channel), (double)d->gps_deg,
                                       (double)d->z);
                if (w > 0 && (size_t)w < sizeof line - len)
                    len += (size_t)w;
            }
            if (len)
                printf("  %-6s%s\n", gc_side_name(side), line);
        }
    }
}

static void identify_help(FILE *f)
{
    fprintf(f,
            "usage: gait identify [OPTIONS] FILE...\n"
            "Identify the walker of trial files (C3D, TRC, Kinect CSV) against gaitd's\n"
            "gallery (open set), with the walk's sagittal deviation per joint and side\n"
            "against gaitd's normative reference and against the walker's own enrolled\n"
            "strides. Exit 0 when recognised, 6 when not (unknown), 5 refused.\n"
            "  --top K            candidates to show (default: gaitd's)\n"
            "  --subject ID       who is walking, when known (a clinic visit): the own-\n"
            "                     baseline deviation is that subject's (default: the match's)\n"
            "  --height M, --mass KG  subject hints\n");
    fputs(GC_KIN_OPTIONS_SHORT, f);
    gc_common_help(f);
}

int gait_cmd_identify(int argc, char **argv)
{
    const char *cmd = "identify";
    gc_opts o;
    gc_opts_default(&o);
    gait_kin_options ko;
    gait_kin_options_default(&ko);
    gc_static st;
    memset(&st, 0, sizeof st);
    long top_k = 0;
    double height = 0, mass = 0;
    const char *claimed = "";
    char **files = calloc((size_t)argc + 1, sizeof *files);
    int n_files = 0, rc = GAIT_EXIT_USAGE;
    gait_v1_StrideRecord *strides = NULL;
    int n = 0;
    if (!files)
        return GAIT_EXIT_FAIL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int c = common_arg(&o, argc, argv, &i, cmd, identify_help);
        if (c == ARG_HELP)
            rc = GAIT_EXIT_OK;
        if (c == ARG_ERROR || c == ARG_HELP)
            goto out;
        if (c == ARG_DONE)
            continue;
        int has_val = i + 1 < argc, h;
        if (!strcmp(a, "--top") && has_val) {
            if (gc_parse_long(argv[++i], 1, gait_v1_TOPK_MAX, &top_k, "--top", cmd))
                goto out;
        } else if (!strcmp(a, "--subject") && has_val) {
            claimed = argv[++i];
            if (!gait_proto_id_valid(claimed)) {
                fprintf(stderr, "gait %s: invalid subject id: %s\n", cmd, claimed);
                goto out;
            }
        } else if ((h = hint_arg(argv, &i, has_val, &height, &mass, cmd)) != 0 ||
                   (h = gc_kin_option(cmd, argc, argv, &i, &ko)) != 0 ||
                   (h = gc_static_option(cmd, argc, argv, &i, "--static", &st)) != 0) {
            if (h < 0)
                goto out;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "gait %s: unknown option or missing value: %s\n", cmd, a);
            goto out;
        } else {
            files[n_files++] = argv[i];
        }
    }
    if (!n_files) {
        fprintf(stderr, "gait %s: give at least one trial FILE\n", cmd);
        goto out;
    }
    rc = GAIT_EXIT_FAIL;
    n = load_strides(files, n_files, &ko, &st, cmd, gc_progress_enabled(&o), &strides);
    if (n < 0) {
        rc = -n;
        n = 0;
        goto out;
    }
    gc_ctx ctx;
    if (gc_open(&ctx, &o, cmd) != 0)
        goto out;
    gc_identify_args ia = { claimed, (uint32_t)top_k, height, mass };
    gait_v1_IdentifyReply rep;
    if ((rc = gc_identify(&ctx, cmd, strides, (uint32_t)n, &ia, &rep)) != 0)
        goto out_ctx;
    const char *best = rep.candidates._length ? rep.candidates._buffer[0].subject_id : "";
    if (o.json) {
        printf("{\"status\":\"%s\",\"reason\":", gc_status_name(rep.status));
        gc_json_str(stdout, rep.reason);
        printf(",\"decision\":\"%s\",\"subject\":", gc_decision_name(rep.decision));
        gc_json_str(stdout, rep.decision == gait_v1_DECISION_MATCH ? best : "");
        printf(",\"threshold\":");
        json_or_null(stdout, rep.threshold, "%.4f");
        printf(",\"target_fmr\":%.5f,\"strides\":%d,\"candidates\":", (double)rep.target_fmr, n);
        gc_print_candidates_json(stdout, &rep.candidates);
        printf(",\"per_stride\":[");
        for (uint32_t i = 0; i < rep.strides._length; i++) {
            const gait_v1_StrideMatch *m = &rep.strides._buffer[i];
            printf("%s{\"index\":%u,\"decision\":\"%s\",\"reason\":\"%s\",\"subject\":", i ? "," : "",
                   m->index, gc_decision_name(m->decision), gc_reason_name(m->reason));
            gc_json_str(stdout, m->subject_id);
            printf(",\"score\":");
            json_or_null(stdout, m->score, "%.4f"); /* NaN: a refused stride */
            putchar('}');
        }
        printf("],\"gps_deg\":");
        json_or_null(stdout, rep.gps_overall_deg, "%.3f");
        printf(",\"gdi\":");
        json_or_null(stdout, rep.gdi, "%.2f");
        printf(",\"baseline_subject\":");
        gc_json_str(stdout, rep.baseline_subject);
        printf(",\"baseline_gps_deg\":");
        json_or_null(stdout, rep.baseline_gps_deg, "%.3f");
        printf(",\"deviations\":");
        gc_print_deviations_json(stdout, rep.deviations._buffer, rep.deviations._length);
        printf("}\n");
    } else if (rep.status == gait_v1_STATUS_OK) {
        if (rep.decision == gait_v1_DECISION_MATCH)
            printf("recognised: %s (score %.3f, threshold %.3f, %d strides)\n", best,
                   rep.candidates._length ? (double)rep.candidates._buffer[0].score : 0.0,
                   (double)rep.threshold, n);
        else
            printf("not recognised: %s (%d strides)\n", gc_decision_name(rep.decision), n);
        for (uint32_t i = 0; i < rep.candidates._length; i++)
            printf("  %2u. %-24s score %.3f  distance %.3f\n", i + 1,
                   rep.candidates._buffer[i].subject_id, (double)rep.candidates._buffer[i].score,
                   (double)rep.candidates._buffer[i].distance);
        print_walk_deviation(&rep);
    } else {
        fprintf(stderr, "gait %s: %s%s%s\n", cmd, gc_status_name(rep.status),
                rep.reason[0] ? ": " : "", rep.reason);
    }
    if (rep.status != gait_v1_STATUS_OK)
        rc = gc_exit_for_status(rep.status);
    else if (rep.decision == gait_v1_DECISION_MATCH)
        rc = GAIT_EXIT_OK;
    else if (rep.decision == gait_v1_DECISION_REJECTED)
        rc = GAIT_EXIT_REFUSED;
    else
        rc = GAIT_EXIT_UNKNOWN;
    dds_sample_free(&rep, &gait_v1_IdentifyReply_desc, DDS_FREE_CONTENTS);
out_ctx:
    gc_close(&ctx);
out:
    if (strides) {
        gc_strides_free(strides, (size_t)(n > 0 ? n : 0));
        free(strides);
    }
    free(files);
    return rc;
}

/* ------------------------------------------------------------ gallery */

/* One gallery request, a GalleryQuery (op: LIST, SHOW) or a GalleryDelete
 * (op GALLERY_DELETE, with its reason); fills rep (caller frees) and
 * returns an exit code. */
static int gallery_query(const gc_opts *o, const char *cmd, int op, const char *subject,
                         uint32_t offset, uint32_t limit, const char *reason,
                         gait_v1_GalleryReply *rep)
{
    gc_ctx ctx;
    if (gc_open(&ctx, o, cmd) != 0)
        return GAIT_EXIT_FAIL;
    int rc = GAIT_EXIT_FAIL;
    /* deleting has a topic of its own (per-topic permissions) */
    gait_proto_topic topic = op == gait_v1_GALLERY_DELETE ? GAIT_TOPIC_GALLERY_DELETE
                                                          : GAIT_TOPIC_GALLERY_QUERY;
    const dds_topic_descriptor_t *desc = gait_proto_topic_desc(topic);
    gc_rpc rpc;
    if (gc_rpc_open(&rpc, &ctx, desc, gait_proto_topic_name(topic), &gait_v1_GalleryReply_desc,
                    gait_proto_topic_name(GAIT_TOPIC_GALLERY_REPLY)) != 0)
        goto out;
    if (gc_rpc_wait_daemon(&rpc, o->timeout_s) != 0) {
        rc = gc_no_daemon(&ctx, cmd);
        goto out;
    }
    gait_v1_GalleryQuery q;
    gait_v1_GalleryDelete del;
    memset(&q, 0, sizeof q);
    memset(&del, 0, sizeof del);
    uint64_t request_id = ctx.next_request_id++;
    void *sample = &q;
    if (topic == GAIT_TOPIC_GALLERY_DELETE) {
        snprintf(del.client_id, sizeof del.client_id, "%s", ctx.client_id);
        del.request_id = request_id;
        snprintf(del.subject_id, sizeof del.subject_id, "%s", subject);
        snprintf(del.reason, sizeof del.reason, "%s", reason ? reason : "");
        sample = &del;
    } else {
        snprintf(q.client_id, sizeof q.client_id, "%s", ctx.client_id);
        q.request_id = request_id;
        q.op = (gait_v1_GalleryOp)op;
        if (subject)
            snprintf(q.subject_id, sizeof q.subject_id, "%s", subject);
        q.offset = offset;
        q.limit = limit;
    }
    if ((rc = gc_rpc_call(&rpc, desc, sample, request_id, rep, sizeof *rep,
                          &gait_v1_GalleryReply_desc, "query", cmd)) != 0)
        goto out;
    rc = gc_exit_for_status(rep->status);
out:
    gc_rpc_close(&rpc);
    gc_close(&ctx);
    return rc;
}

static void subject_json(const gait_v1_SubjectSummary *s)
{
    printf("{\"subject\":");
    gc_json_str(stdout, s->subject_id);
    printf(",\"name\":");
    gc_json_str(stdout, s->display_name);
    printf(",\"templates\":%u,\"enrolled_ns\":%lld,\"updated_ns\":%lld,\"height_m\":%.3f,"
           "\"body_mass_kg\":%.1f}",
           s->n_templates, (long long)s->enrolled_ns, (long long)s->updated_ns, s->height_m,
           s->body_mass_kg);
}

/* reason not NULL: --reason TEXT accepted into it */
static int simple_parse(int argc, char **argv, const char *cmd, gc_opts *o, const char **pos,
                        int want_pos, void (*help)(FILE *), const char **reason)
{
    gc_opts_default(o);
    int n_pos = 0;
    for (int i = 1; i < argc; i++) {
        int c = common_arg(o, argc, argv, &i, cmd, help);
        if (c == ARG_ERROR)
            return GAIT_EXIT_USAGE;
        if (c == ARG_HELP)
            return -1;
        if (c == ARG_DONE)
            continue;
        if (reason && !strcmp(argv[i], "--reason") && i + 1 < argc) {
            *reason = argv[++i];
            if (strlen(*reason) > gait_v1_TEXT_LEN) {
                fprintf(stderr, "gait %s: --reason: at most %d characters\n", cmd,
                        gait_v1_TEXT_LEN);
                return GAIT_EXIT_USAGE;
            }
            continue;
        }
        if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "gait %s: unknown option %s\n", cmd, argv[i]);
            return GAIT_EXIT_USAGE;
        }
        if (n_pos >= want_pos) {
            fprintf(stderr, "gait %s: unexpected argument %s\n", cmd, argv[i]);
            return GAIT_EXIT_USAGE;
        }
        pos[n_pos++] = argv[i];
    }
    if (n_pos < want_pos) {
        fprintf(stderr, "gait %s: missing argument (see gait %s --help)\n", cmd, cmd);
        return GAIT_EXIT_USAGE;
    }
    if (want_pos && !gc_valid_id(pos[0])) {
        fprintf(stderr, "gait %s: invalid subject id '%s'\n", cmd, pos[0]);
        return GAIT_EXIT_USAGE;
    }
    return 0;
}

static void list_help(FILE *f)
{
    fprintf(f, "usage: gait list [OPTIONS]\nList the subjects of gaitd's gallery.\n");
    gc_common_help(f);
}

int gait_cmd_list(int argc, char **argv)
{
    const char *cmd = "list";
    gc_opts o;
    int rc = simple_parse(argc, argv, cmd, &o, NULL, 0, list_help, NULL);
    if (rc)
        return rc < 0 ? GAIT_EXIT_OK : rc;
    uint32_t offset = 0, total = 0;
    do {
        gait_v1_GalleryReply rep;
        memset(&rep, 0, sizeof rep);
        rc = gallery_query(&o, cmd, gait_v1_GALLERY_LIST, NULL, offset, gait_v1_PAGE_MAX, NULL, &rep);
        if (rc == GAIT_EXIT_NODAEMON || !rep.client_id[0])
            return rc;
        if (rc != GAIT_EXIT_OK) {
            fprintf(stderr, "gait %s: %s %s\n", cmd, gc_status_name(rep.status), rep.reason);
            dds_sample_free(&rep, &gait_v1_GalleryReply_desc, DDS_FREE_CONTENTS);
            return rc;
        }
        total = rep.total;
        /* the header once gaitd answered: a refusal prints no table */
        if (!o.json && offset == 0)
            printf("%-24s %-24s %9s  %s\n", "SUBJECT", "NAME", "TEMPLATES", "UPDATED");
        for (uint32_t i = 0; i < rep.subjects._length; i++) {
            const gait_v1_SubjectSummary *s = &rep.subjects._buffer[i];
            if (o.json) {
                subject_json(s);
                putchar('\n');
            } else {
                printf("%-24s %-24s %9u  ", s->subject_id, s->display_name[0] ? s->display_name : "-",
                       s->n_templates);
                print_time_ns(stdout, s->updated_ns);
                putchar('\n');
            }
        }
        uint32_t got = rep.subjects._length;
        dds_sample_free(&rep, &gait_v1_GalleryReply_desc, DDS_FREE_CONTENTS);
        if (got == 0)
            break;
        offset += got;
    } while (offset < total);
    if (!o.json && !o.quiet)
        fprintf(stderr, "%u subject%s\n", total, total == 1 ? "" : "s");
    return GAIT_EXIT_OK;
}

static void show_help(FILE *f)
{
    fprintf(f, "usage: gait show [OPTIONS] ID\nOne subject of the gallery and its templates.\n"
               "Exit 4 when the subject is not enrolled.\n");
    gc_common_help(f);
}

/* show and delete: parse "[OPTIONS] ID" and query. *have_reply when gaitd
 * answered (a refusal is reported on stderr, except for delete --json,
 * whose JSON carries it). Returns the exit code; rep is the caller's to
 * free. */
static int subject_query(int argc, char **argv, const char *cmd, int op, void (*help)(FILE *),
                         gc_opts *o, const char **id, gait_v1_GalleryReply *rep, int *have_reply)
{
    *have_reply = 0;
    memset(rep, 0, sizeof *rep);
    const char *reason = NULL;
    int rc = simple_parse(argc, argv, cmd, o, id, 1, help,
                          op == gait_v1_GALLERY_DELETE ? &reason : NULL);
    if (rc)
        return rc < 0 ? GAIT_EXIT_OK : rc;
    rc = gallery_query(o, cmd, op, id[0], 0, 0, reason, rep);
    *have_reply = rc != GAIT_EXIT_NODAEMON && rep->client_id[0];
    if (rc != GAIT_EXIT_OK && *have_reply && !(o->json && op == gait_v1_GALLERY_DELETE))
        fprintf(stderr, "gait %s: %s: %s%s%s\n", cmd, id[0], gc_status_name(rep->status),
                rep->reason[0] ? ": " : "", rep->reason);
    return rc;
}

int gait_cmd_show(int argc, char **argv)
{
    gc_opts o;
    const char *id[1] = { NULL };
    gait_v1_GalleryReply rep;
    int have_reply;
    int rc = subject_query(argc, argv, "show", gait_v1_GALLERY_SHOW, show_help, &o, id, &rep,
                           &have_reply);
    if (!have_reply || rc != GAIT_EXIT_OK) {
        dds_sample_free(&rep, &gait_v1_GalleryReply_desc, DDS_FREE_CONTENTS);
        return rc;
    }
    if (o.json) {
        printf("{\"subject\":");
        if (rep.subjects._length)
            subject_json(&rep.subjects._buffer[0]);
        else
            printf("null");
        printf(",\"templates\":[");
        for (uint32_t i = 0; i < rep.templates._length; i++) {
            const gait_v1_TemplateSummary *t = &rep.templates._buffer[i];
            printf("%s{\"id\":%llu,\"created_ns\":%lld,\"strides\":%u,\"quality\":%.3f,"
                   "\"side\":\"%s\",\"baseline\":%s,\"source\":",
                   i ? "," : "", (unsigned long long)t->template_id, (long long)t->created_ns,
                   t->n_strides, (double)t->quality,
                   t->side == gait_v1_SIDE_NONE ? "unknown" : gc_side_name(t->side),
                   t->baseline ? "true" : "false");
            gc_json_str(stdout, t->source);
            printf("}");
        }
        printf("]}\n");
    } else {
        if (rep.subjects._length) {
            const gait_v1_SubjectSummary *s = &rep.subjects._buffer[0];
            printf("subject   %s\nname      %s\ntemplates %u\nenrolled  ", s->subject_id,
                   s->display_name[0] ? s->display_name : "-", s->n_templates);
            print_time_ns(stdout, s->enrolled_ns);
            printf("\nupdated   ");
            print_time_ns(stdout, s->updated_ns);
            printf("\nheight    %.2f m\nmass      %.1f kg\n", s->height_m, s->body_mass_kg);
        }
        for (uint32_t i = 0; i < rep.templates._length; i++) {
            const gait_v1_TemplateSummary *t = &rep.templates._buffer[i];
            printf("  template %llu: %u stride%s (%s%s), quality %.2f, from %s, ",
                   (unsigned long long)t->template_id, t->n_strides, t->n_strides == 1 ? "" : "s",
                   t->side == gait_v1_SIDE_NONE ? "side unknown" : gc_side_name(t->side),
                   t->baseline ? ", baseline" : "", (double)t->quality, t->source);
            print_time_ns(stdout, t->created_ns);
            putchar('\n');
        }
    }
    dds_sample_free(&rep, &gait_v1_GalleryReply_desc, DDS_FREE_CONTENTS);
    return GAIT_EXIT_OK;
}

static void delete_help(FILE *f)
{
    fprintf(f, "usage: gait delete [OPTIONS] [--reason TEXT] ID\n"
               "Delete a subject and all its templates (erased from gaitd's store files), over\n"
               "gait/v1/GalleryDelete: under DDS Security an identity with the kit's admin role.\n"
               "  --reason TEXT  why (an erasure request's reference, at most 255 characters):\n"
               "                 kept in gaitd's audit trail with the deletion\n"
               "Exit 4 when the subject is not enrolled.\n");
    gc_common_help(f);
}

int gait_cmd_delete(int argc, char **argv)
{
    gc_opts o;
    const char *id[1] = { NULL };
    gait_v1_GalleryReply rep;
    int have_reply;
    int rc = subject_query(argc, argv, "delete", gait_v1_GALLERY_DELETE, delete_help, &o, id, &rep,
                           &have_reply);
    if (have_reply && o.json) {
        printf("{\"subject\":");
        gc_json_str(stdout, id[0]);
        printf(",\"status\":\"%s\",\"reason\":", gc_status_name(rep.status));
        gc_json_str(stdout, rep.reason);
        printf(",\"deleted_templates\":%u}\n", rep.deleted_templates);
    } else if (have_reply && rc == GAIT_EXIT_OK && !o.quiet) {
        printf("deleted %s (%u templates)\n", id[0], rep.deleted_templates);
    }
    dds_sample_free(&rep, &gait_v1_GalleryReply_desc, DDS_FREE_CONTENTS);
    return rc;
}

/* ------------------------------------------------------------ watch */

static volatile sig_atomic_t watch_stop;

static void on_sigint(int sig)
{
    (void)sig;
    watch_stop = 1;
}

static void watch_help(FILE *f)
{
    fprintf(f,
            "usage: gait watch [OPTIONS]\n"
            "Print live identification results (one line per stride result).\n"
            "  --count N     stop after N results (exit 0), else run until Ctrl-C\n"
            "  --stream S    only results of stream S\n"
            "  --final       only final revisions\n"
            "  --duration S  stop after S seconds (exit 0 when at least one result, else 1)\n"
            "A line's rN is the revision: r0 the kinematic result, r1 the refined one (the\n"
            "model fit) or the rescored one (R: a stride early in its stream answered again\n"
            "with the whole walk's body dimensions); F marks the final revision.\n"
            "The timeout applies to finding gaitd's result writer (exit 3).\n");
    gc_common_help(f);
}

int gait_cmd_watch(int argc, char **argv)
{
    const char *cmd = "watch";
    gc_opts o;
    gc_opts_default(&o);
    long count = 0;
    double duration = 0;
    const char *stream = NULL;
    int final_only = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int c = common_arg(&o, argc, argv, &i, cmd, watch_help);
        if (c == ARG_ERROR)
            return GAIT_EXIT_USAGE;
        if (c == ARG_HELP)
            return GAIT_EXIT_OK;
        if (c == ARG_DONE)
            continue;
        int has_val = i + 1 < argc;
        if (!strcmp(a, "--count") && has_val) {
            if (gc_parse_long(argv[++i], 1, 1000000000L, &count, "--count", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--duration") && has_val) {
            if (gc_parse_double(argv[++i], 0.01, 1e7, &duration, "--duration", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--stream") && has_val) {
            stream = argv[++i];
        } else if (!strcmp(a, "--final")) {
            final_only = 1;
        } else {
            fprintf(stderr, "gait %s: unknown option or missing value: %s\n", cmd, a);
            return GAIT_EXIT_USAGE;
        }
    }
    gc_ctx ctx;
    if (gc_open(&ctx, &o, cmd) != 0)
        return GAIT_EXIT_FAIL;
    int rc = GAIT_EXIT_FAIL;
    dds_entity_t t = gc_topic(&ctx, &gait_v1_IdentifyResult_desc,
                              gait_proto_topic_name(GAIT_TOPIC_IDENTIFY_RESULT));
    dds_entity_t rd = t < 0 ? t : gc_reader(&ctx, t, GC_QOS_RESULT);
    if (rd < 0)
        goto out;
    if (gc_wait_matched(0, rd, o.timeout_s) != 0) {
        rc = gc_no_daemon(&ctx, cmd);
        goto out;
    }
    signal(SIGINT, on_sigint);
    signal(SIGTERM, on_sigint);
    dds_entity_t ws = dds_create_waitset(ctx.pp);
    dds_entity_t rc_cond = dds_create_readcondition(rd, DDS_ANY_STATE);
    dds_waitset_attach(ws, rc_cond, 0);
    long seen = 0;
    double t_end = duration > 0 ? gc_now() + duration : 0;
    gait_v1_IdentifyResult *buf = gait_v1_IdentifyResult__alloc();
    while (!watch_stop && (count == 0 || seen < count) && (t_end == 0 || gc_now() < t_end)) {
        dds_waitset_wait(ws, NULL, 0, DDS_MSECS(200));
        for (;;) {
            void *ptrs[1] = { buf };
            dds_sample_info_t info;
            int n = dds_take(rd, ptrs, &info, 1, 1);
            if (n <= 0)
                break;
            if (!info.valid_data)
                continue;
            if (stream && strcmp(buf->stream_id, stream))
                continue;
            if (final_only && !buf->final)
                continue;
            gc_print_result(stdout, buf, o.json);
            fflush(stdout);
            if (count && ++seen >= count)
                break;
            if (!count)
                seen++;
        }
    }
    gait_v1_IdentifyResult_free(buf, DDS_FREE_ALL);
    rc = (count && seen < count) || (duration > 0 && seen == 0 && !watch_stop) ? GAIT_EXIT_FAIL
                                                                             : GAIT_EXIT_OK;
out:
    gc_close(&ctx);
    return rc;
}

/* ------------------------------------------------------------ status */

static void status_help(FILE *f)
{
    fprintf(f, "usage: gait status [OPTIONS]\n"
               "gaitd's health and counters (its periodic DaemonStatus). Exit 0 when healthy,\n"
               "1 when degraded or stopping, 3 when no gaitd answers.\n");
    gc_common_help(f);
}

/* DaemonStatus.security: a JSON word, or a line for people */
static const char *security_name(gait_v1_SecurityState s, int json)
{
    switch (s) {
    case gait_v1_SECURITY_OPEN:
        return json ? "open" : "open: no DDS Security access control on this domain";
    case gait_v1_SECURITY_ACCESS_CONTROLLED:
        return json ? "access_controlled" : "DDS Security access control (topics by permission)";
    default:
        return json ? "unknown" : "not reported (an older gaitd)";
    }
}

int gait_cmd_status(int argc, char **argv)
{
    const char *cmd = "status";
    gc_opts o;
    int rc = simple_parse(argc, argv, cmd, &o, NULL, 0, status_help, NULL);
    if (rc)
        return rc < 0 ? GAIT_EXIT_OK : rc;
    gc_ctx ctx;
    if (gc_open(&ctx, &o, cmd) != 0)
        return GAIT_EXIT_FAIL;
    gait_v1_DaemonStatus st;
    if (gc_get_status(&ctx, &st, o.timeout_s) != 0) {
        rc = gc_no_daemon(&ctx, cmd);
        gc_close(&ctx);
        return rc;
    }
    if (o.json) {
        printf("{\"daemon\":");
        gc_json_str(stdout, st.daemon_id);
        printf(",\"version\":");
        gc_json_str(stdout, st.version);
        printf(",\"health\":\"%s\",\"health_reason\":", gc_health_name(st.health));
        gc_json_str(stdout, st.health_reason);
        printf(",\"uptime_s\":%.1f,\"streams\":%u,\"workers\":%u,\"queue_used\":%u,"
               "\"queue_capacity\":%u,\"gallery_subjects\":%u,\"gallery_templates\":%u,"
               "\"frames_received\":%llu,\"frames_accepted\":%llu,\"strides\":%llu,"
               "\"results_published\":%llu,\"requests\":%llu,\"enrollments\":%llu,\"rejected\":{",
               (double)(st.now_ns - st.started_ns) * 1e-9, st.streams, st.workers, st.queue_used,
               st.queue_capacity, st.gallery_subjects, st.gallery_templates,
               (unsigned long long)st.frames_received, (unsigned long long)st.frames_accepted,
               (unsigned long long)st.strides, (unsigned long long)st.results_published,
               (unsigned long long)st.requests, (unsigned long long)st.enrollments);
        for (uint32_t i = 0; i < st.rejected._length; i++)
            printf("%s\"%s\":%llu", i ? "," : "", gc_reason_name(st.rejected._buffer[i].reason),
                   (unsigned long long)st.rejected._buffer[i].count);
        printf("},\"results_late\":%llu,\"model_generation\":%llu,\"model_pending\":%u,"
               "\"model_templates\":%u,\"retraining\":%s",
               (unsigned long long)st.results_late, (unsigned long long)st.model_generation,
               st.model_pending, st.model_templates, st.retraining ? "true" : "false");
        printf(",\"stream_status\":[");
        for (uint32_t i = 0; i < st.stream_status._length; i++) {
            const gait_v1_StreamStatus *s = &st.stream_status._buffer[i];
            printf("%s{\"stream\":", i ? "," : "");
            gc_json_str(stdout, s->stream_id);
            printf(",\"frames\":%llu,\"dropped\":%llu,\"strides\":%u,\"rate_hz\":%.2f}",
                   (unsigned long long)s->frames, (unsigned long long)s->dropped, s->strides,
                   (double)s->frame_rate_hz);
        }
        printf("],\"results_refined\":%llu,\"refine_dropped\":%llu,\"results_rescored\":%llu,"
               "\"rescore_no_slot\":%llu,\"security\":\"%s\"}\n",
               (unsigned long long)st.results_refined, (unsigned long long)st.refine_dropped,
               (unsigned long long)st.results_rescored, (unsigned long long)st.rescore_no_slot,
               security_name(st.security, 1));
    } else {
        printf("gaitd %s (version %s) on domain %d: %s%s%s\n", st.daemon_id, st.version, o.domain,
               gc_health_name(st.health), st.health_reason[0] ? ": " : "", st.health_reason);
        printf("  security     %s\n", security_name(st.security, 0));
        printf("  uptime       %.1f s\n", (double)(st.now_ns - st.started_ns) * 1e-9);
        printf("  streams      %u   workers %u   queue %u/%u\n", st.streams, st.workers,
               st.queue_used, st.queue_capacity);
        printf("  gallery      %u subjects, %u templates\n", st.gallery_subjects,
               st.gallery_templates);
        printf("  model        generation %llu, %u changes pending%s\n",
               (unsigned long long)st.model_generation, st.model_pending,
               st.retraining ? ", retraining" : "");
        printf("  frames       %llu received, %llu accepted\n",
               (unsigned long long)st.frames_received, (unsigned long long)st.frames_accepted);
        printf("  strides      %llu   results %llu   requests %llu   enrollments %llu\n",
               (unsigned long long)st.strides, (unsigned long long)st.results_published,
               (unsigned long long)st.requests, (unsigned long long)st.enrollments);
        /* revisions 1: the model fits, the first strides of streams
         * rescored with their walk's body dimensions */
        printf("  revisions    %llu refined (%llu not: fit queue full, shed or stopping), %llu "
               "rescored (%llu streams without a slot), %llu results late\n",
               (unsigned long long)st.results_refined, (unsigned long long)st.refine_dropped,
               (unsigned long long)st.results_rescored, (unsigned long long)st.rescore_no_slot,
               (unsigned long long)st.results_late);
        for (uint32_t i = 0; i < st.rejected._length; i++)
            printf("  rejected     %-18s %llu\n", gc_reason_name(st.rejected._buffer[i].reason),
                   (unsigned long long)st.rejected._buffer[i].count);
        for (uint32_t i = 0; i < st.stream_status._length; i++) {
            const gait_v1_StreamStatus *s = &st.stream_status._buffer[i];
            printf("  stream %-24s %llu frames, %llu dropped, %u strides, %.1f Hz\n", s->stream_id,
                   (unsigned long long)s->frames, (unsigned long long)s->dropped, s->strides,
                   (double)s->frame_rate_hz);
        }
    }
    rc = st.health == gait_v1_HEALTH_OK || st.health == gait_v1_HEALTH_STARTING ? GAIT_EXIT_OK
                                                                              : GAIT_EXIT_FAIL;
    dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    gc_close(&ctx);
    return rc;
}
