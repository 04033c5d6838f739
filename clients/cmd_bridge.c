/* gait bridge: a live text stream of joint or marker positions
 * (bridgein.h) as one capture stream: the way in for a capture system that
 * gaitid has no DDS publisher for, through a script around the vendor's
 * SDK. Markers become joint centres here, frame by frame (gait_kin_markers),
 * with the subject's measurements and static calibration of the offline
 * commands. */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gait_proto.h"

#include "gait/io.h"
#include "gait/kin.h"

#include "bridgein.h"
#include "commands.h"
#include "ddsclient.h"
#include "kinopts.h"
#include "replay.h"

static void bridge_help(FILE *f)
{
    fprintf(f,
            "usage: gait bridge --rate HZ [OPTIONS] [FILE|-]\n"
            "Publish a live text stream of joint or marker positions (standard input, or\n"
            "FILE) as one capture stream: StreamInfo, then a Frame per line. A header line\n"
            "names the columns: time (seconds, optional), frame (ignored), and JOINT.x\n"
            "JOINT.y JOINT.z for each joint sent (pelvis, spine_mid, neck, head,\n"
            "shoulder_l|r, hip_l|r, knee_l|r, ankle_l|r, heel_l|r, toe_l|r, pelvis_up), or,\n"
            "when no column names a joint, MARKER.x MARKER.y MARKER.z for each labelled\n"
            "marker (Plug-in Gait LASI RASI LPSI RPSI|SACR LKNE LTHI LANK LTIB LHEE LTOE ...,\n"
            "a Vicon subject prefix allowed; or a body tracker's HipLeft KneeLeft ...; at\n"
            "most 256): the joint centres are then computed from each frame's markers, as\n"
            "gait inspect computes them from a trial's. Columns are separated by commas,\n"
            "semicolons, tabs or blanks. An empty field, nan or - is a missing value (the\n"
            "joint or marker is missing in that frame). A line that cannot be read is\n"
            "refused with its number and the reason, counted, and the stream goes on.\n"
            "  --rate HZ        the capture rate (StreamInfo.frame_rate_hz; required)\n"
            "  --units U        m (default), mm or cm\n"
            "  --up AXIS        the lab's vertical: +z (default: Vicon, QTM, Cortex), +y (Kinect,\n"
            "                   OpenSim), -y, +x, ...\n"
            "  --stream-id ID   the stream's id (default bridge-HOST-PID)\n"
            "  --subject ID     StreamInfo.claimed_subject_id (an enrollment walk)\n"
            "  --source NAME    StreamInfo.source_system (default \"bridge\")\n"
            "  --pace / --no-pace  publish each frame at its time (default for a regular\n"
            "                   FILE) or as it is read (default for a pipe: a live source\n"
            "                   sets the pace; gaitd refuses frames far above --rate)\n"
            "  --speed X        with --pace, X times the frames' own pace (default 1)\n"
            "Marker columns only: the joint centres (Harrington hip unless both leg lengths\n"
            "are given; knee and ankle by Plug-in Gait's chord function with the widths):\n"
            "  --hjc H, --leg-length M[,M], --knee-width M[,M], --ankle-width M[,M],\n"
            "  --marker-diameter M, --thigh-rotation DEG[,DEG], --shank-rotation DEG[,DEG],\n"
            "  --static FILE|auto, --subject-file FILE|auto  as gait inspect's (auto: beside\n"
            "                   FILE); a live stream has no trial to estimate a leg length\n"
            "                   over, so Davis and Hara need both lengths given\n"
            "  --markers-of S   the markers of subject S (labels S:LASI ...) when the columns\n"
            "                   hold several subjects' (refused without: one walker a stream)\n"
            "  --functional FILE  the OpenSim set: its knee and ankle centres are the points\n"
            "                   fixed in the thigh, shank and foot clusters (SCoRE), fitted\n"
            "                   over FILE, a trial of the session with these markers (a\n"
            "                   functional trial, or an earlier walk); required for that set\n"
            "Exit 0 when frames were published, 1 when none was (or the header is wrong),\n"
            "3 when no gaitd matched within the timeout.\n");
    gc_common_help(f);
}

static volatile sig_atomic_t stop;
static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static int parse_up(const char *s, int *axis)
{
    int neg = 0;
    if (*s == '+' || *s == '-')
        neg = *s++ == '-';
    if (s[0] == '\0' || s[1] != '\0')
        return -1;
    int k = s[0] == 'x' || s[0] == 'X' ? 0 : s[0] == 'y' || s[0] == 'Y' ? 1
            : s[0] == 'z' || s[0] == 'Z' ? 2 : -1;
    if (k < 0)
        return -1;
    *axis = gait_v1_AXIS_X_POS + 2 * k + neg;
    return 0;
}

/* The reasons of the first refused lines are printed; the rest counted. */
#define BRIDGE_SAY_MAX 10

int gait_cmd_bridge(int argc, char **argv)
{
    const char *cmd = "bridge";
    gc_opts o;
    gc_opts_default(&o);
    double rate = 0, scale = 1.0, speed = 1.0;
    int up = gait_v1_AXIS_Z_POS, pace = -1;
    const char *path = NULL, *stream_id = NULL, *subject = "", *source = "bridge";
    gait_kin_options ko;
    gait_kin_options_default(&ko);
    gc_static kst;
    memset(&kst, 0, sizeof kst);
    const char *kin_opt = NULL; /* the first joint centre option given */
    gait_kin_markers *km = NULL;
    const char *markers_of = NULL; /* --markers-of: one subject's markers of several */
    const char *functional = NULL; /* --functional: the OpenSim set's calibration trial */
    gait_trial *calib = NULL;
    int used[GB_MARKERS_MAX], n_used = 0; /* the marker columns of the stream's subject */
    int kr;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int c = gc_parse_common(&o, argc, argv, &i, cmd);
        if (c < 0)
            return GAIT_EXIT_USAGE;
        if (c)
            continue;
        int has_val = i + 1 < argc;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            bridge_help(stdout);
            return GAIT_EXIT_OK;
        } else if (!strcmp(a, "--rate") && has_val) {
            if (gc_parse_double(argv[++i], 1, 10000, &rate, "--rate", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--units") && has_val) {
            const char *u = argv[++i];
            scale = !strcmp(u, "m") ? 1.0 : !strcmp(u, "mm") ? 1e-3 : !strcmp(u, "cm") ? 1e-2 : NAN;
            if (isnan(scale)) {
                fprintf(stderr, "gait %s: --units '%s': m, mm or cm\n", cmd, u);
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--up") && has_val) {
            if (parse_up(argv[++i], &up) != 0) {
                fprintf(stderr, "gait %s: --up '%s': +x, -x, +y, -y, +z or -z\n", cmd, argv[i]);
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--stream-id") && has_val) {
            stream_id = argv[++i];
        } else if (!strcmp(a, "--subject") && has_val) {
            subject = argv[++i];
        } else if (!strcmp(a, "--source") && has_val) {
            source = argv[++i];
        } else if (!strcmp(a, "--speed") && has_val) {
            if (gc_parse_double(argv[++i], 0.01, 1000, &speed, "--speed", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--pace")) {
            pace = 1;
        } else if (!strcmp(a, "--no-pace")) {
            pace = 0;
        } else if (!strcmp(a, "--markers-of") && has_val) {
            markers_of = argv[++i];
        } else if (!strcmp(a, "--functional") && has_val) {
            functional = argv[++i];
            if (!kin_opt)
                kin_opt = a;
        } else if ((kr = gc_kin_option(cmd, argc, argv, &i, &ko)) != 0 ||
                   (kr = gc_static_option(cmd, argc, argv, &i, "--static", &kst)) != 0) {
            if (kr < 0)
                return GAIT_EXIT_USAGE;
            if (!kin_opt)
                kin_opt = a;
        } else if ((a[0] == '-' && a[1]) || path) {
            fprintf(stderr, "gait %s: unknown option, missing value or second input: %s\n", cmd, a);
            return GAIT_EXIT_USAGE;
        } else {
            path = a;
        }
    }
    if (rate <= 0) {
        fprintf(stderr, "gait %s: give the capture rate, --rate HZ (see --help)\n", cmd);
        return GAIT_EXIT_USAGE;
    }
    if (ko.foot_flat || ko.foot_offset_deg[0] != 0 || ko.foot_offset_deg[1] != 0) {
        fprintf(stderr, "gait %s: --foot-flat and --foot-offset act on a stride's foot angle, "
                        "which gaitd computes: not a stream's\n", cmd);
        return GAIT_EXIT_USAGE;
    }
    char id[64];
    if (stream_id)
        snprintf(id, sizeof id, "%s", stream_id);
    else {
        char host[32];
        gc_host_id(host, sizeof host);
        snprintf(id, sizeof id, "bridge-%s-%ld", host, (long)getpid());
    }
    if (!gc_valid_id(id) || (*subject && !gc_valid_id(subject)) || strlen(source) > 63 ||
        !*source) {
        fprintf(stderr, "gait %s: invalid --stream-id, --subject or --source\n", cmd);
        return GAIT_EXIT_USAGE;
    }
    FILE *in = stdin;
    const char *name = "standard input";
    if (path && strcmp(path, "-") != 0) {
        in = fopen(path, "r");
        if (!in) {
            fprintf(stderr, "gait %s: %s: %s\n", cmd, path, strerror(errno));
            return GAIT_EXIT_NOTFOUND;
        }
        name = path;
    }
    if (pace < 0) {
        struct stat sb;
        pace = fstat(fileno(in), &sb) == 0 && S_ISREG(sb.st_mode);
    }

    int rc = GAIT_EXIT_FAIL;
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    unsigned long long lineno = 0, refused = 0, sent = 0, werr = 0;
    char msg[512];
    gb_format fmt;
    gb_row row;
    /* the header: the first line that is not empty or a comment */
    int have_header = 0;
    while (!have_header && (len = getline(&line, &cap, in)) >= 0) {
        lineno++;
        if (gb_skip(line, (size_t)len))
            continue;
        if (gb_header(&fmt, line, (size_t)len, msg, sizeof msg) != 0) {
            fprintf(stderr, "gait %s: %s, line %llu: %s\n", cmd, name, lineno, msg);
            goto done;
        }
        have_header = 1;
    }
    if (!have_header) {
        fprintf(stderr, "gait %s: %s: no header line (the column names) before the end\n", cmd,
                name);
        goto done;
    }
    fmt.scale = scale;
    uint32_t joint_mask = fmt.joint_mask;
    if (fmt.markers) {
        /* the marker columns' joint centres, fixed now for the stream */
        int sr = gc_static_apply(cmd, &kst, &ko, path && strcmp(path, "-") != 0 ? path : NULL);
        if (sr != 0) {
            rc = sr;
            goto done;
        }
        /* Vicon names a subject's markers SUBJECT:LABEL: several subjects
         * in one header are several walkers, one stream each */
        const char *lab[GB_MARKERS_MAX];
        char first[GB_LABEL_MAX] = "", other[GB_LABEL_MAX] = "";
        for (int k = 0; k < fmt.n_items; k++) {
            const char *c = strrchr(fmt.label[k], ':');
            size_t pl = c ? (size_t)(c - fmt.label[k]) : 0;
            char pre[GB_LABEL_MAX];
            snprintf(pre, sizeof pre, "%.*s", (int)pl, fmt.label[k]);
            if (markers_of ? !strcmp(pre, markers_of) : 1) {
                used[n_used] = k;
                lab[n_used++] = fmt.label[k];
            }
            /* subjects: the prefixes (an unprefixed label, "*7", is none) */
            if (pre[0] && !first[0])
                snprintf(first, sizeof first, "%s", pre);
            else if (pre[0] && strcmp(pre, first) != 0 && !other[0])
                snprintf(other, sizeof other, "%s", pre);
        }
        if (!markers_of && other[0]) {
            fprintf(stderr,
                    "gait %s: %s: the marker columns are of several subjects ('%s', '%s', ...): "
                    "one stream per walker, --markers-of SUBJECT\n",
                    cmd, name, first, other);
            rc = GAIT_EXIT_USAGE;
            goto done;
        }
        if (!n_used) {
            fprintf(stderr, "gait %s: %s: no marker column of subject '%s' (%s:LABEL.x)\n", cmd,
                    name, markers_of, markers_of);
            rc = GAIT_EXIT_USAGE;
            goto done;
        }
        gait_error err;
        gait_error_clear(&err);
        if (gait_kin_markers_setup(&km, lab, (size_t)n_used, rate, &ko, &err) != GAIT_OK) {
            fprintf(stderr, "gait %s: %s: the %d marker columns: %s\n", cmd, name, n_used,
                    err.msg);
            goto done;
        }
        /* the OpenSim set's functional centres: fitted over a calibration
         * trial before the first frame */
        if (gait_kin_markers_set(km) == GAIT_MARKERSET_OPENSIM && !functional) {
            fprintf(stderr,
                    "gait %s: %s: the OpenSim marker set's knee and ankle centres are functional "
                    "(SCoRE, fitted to the clusters' motion): give --functional FILE, a trial of "
                    "the session with these markers (a functional trial, or an earlier walk)\n",
                    cmd, name);
            rc = GAIT_EXIT_USAGE;
            goto done;
        }
        if (functional) {
            if (gait_kin_markers_set(km) != GAIT_MARKERSET_OPENSIM) {
                fprintf(stderr, "gait %s: %s: --functional applies to the OpenSim marker set, "
                                "not to the %s set's columns\n",
                        cmd, name, gait_markerset_name(gait_kin_markers_set(km)));
                rc = GAIT_EXIT_USAGE;
                goto done;
            }
            if (gait_trial_read(functional, &calib, &err) != GAIT_OK ||
                gait_kin_markers_calibrate(km, calib, &err) != GAIT_OK) {
                fprintf(stderr, "gait %s: --functional %s: %s\n", cmd, functional, err.msg);
                goto done;
            }
        }
        unsigned present = gait_kin_markers_present(km);
        joint_mask = 0;
        for (int j = 0; j < GAIT_JOINT_COUNT; j++) {
            int w = gc_wire_of_kin(j);
            if (w >= 0 && (present & (1u << j)))
                joint_mask |= 1u << w;
        }
        if (!o.quiet) {
            const gait_kin_centres *c = gait_kin_markers_centres(km);
            fprintf(stderr,
                    "gait %s: %d markers, %s set; joint centres: hip %s, knee %s / %s, ankle %s / "
                    "%s (left / right)\n",
                    cmd, n_used, gait_markerset_name(gait_kin_markers_set(km)),
                    gc_hip_name(c->hip), gc_centre_name(c->knee[0]), gc_centre_name(c->knee[1]),
                    gc_centre_name(c->ankle[0]), gc_centre_name(c->ankle[1]));
        }
    } else if (kin_opt || markers_of) {
        fprintf(stderr, "gait %s: %s: the columns are joints; %s applies to marker columns\n", cmd,
                name, kin_opt ? kin_opt : "--markers-of");
        rc = GAIT_EXIT_USAGE;
        goto done;
    }
    static const int legs[] = { gait_v1_JOINT_HIP_L, gait_v1_JOINT_HIP_R, gait_v1_JOINT_KNEE_L,
                                gait_v1_JOINT_KNEE_R, gait_v1_JOINT_ANKLE_L,
                                gait_v1_JOINT_ANKLE_R };
    char lacking[128] = "";
    for (size_t k = 0; k < sizeof legs / sizeof legs[0]; k++)
        if (!(joint_mask & (1u << legs[k])))
            snprintf(lacking + strlen(lacking), sizeof lacking - strlen(lacking), " %s",
                     gait_proto_joint_name((gait_v1_Joint)legs[k]));
    if (lacking[0] && !o.quiet)
        fprintf(stderr, "gait %s: note: no %s for%s: gaitd finds strides from the hips, "
                        "knees and ankles of both legs\n",
                cmd, fmt.markers ? "joint centres" : "columns", lacking);

    gc_ctx ctx;
    if (gc_open(&ctx, &o, cmd) != 0)
        goto done;
    dds_entity_t wf, wi;
    if ((rc = gr_writers(&ctx, cmd, &wf, &wi)) != GAIT_EXIT_OK)
        goto close;
    rc = GAIT_EXIT_FAIL;
    gait_v1_StreamInfo si;
    const char *base = strrchr(name, '/');
    gr_stream_info(&si, id, source, base ? base + 1 : name, rate, up, joint_mask, subject);
    dds_return_t wr = gait_proto_write(wi, &gait_v1_StreamInfo_desc, &si);
    if (wr < 0) {
        fprintf(stderr, "gait %s: StreamInfo of %s refused: %s\n", cmd, id, dds_strretcode(wr));
        goto close;
    }
    dds_wait_for_acks(wi, DDS_SECS(2));
    /* no SA_RESTART: a signal ends a read that waits on a silent source */
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    gait_v1_Frame fr;
    memset(&fr, 0, sizeof fr);
    snprintf(fr.stream_id, sizeof fr.stream_id, "%s", id);
    gait_v1_JointPosition jbuf[gait_v1_JOINT_COUNT];
    double last[gait_v1_JOINT_COUNT * 3], wire[gait_v1_JOINT_COUNT][3];
    for (size_t k = 0; k < sizeof last / sizeof last[0]; k++)
        last[k] = NAN;
    int64_t t0_ns = 0;
    double wall0 = 0, t_first = NAN, t_prev = NAN;
    uint64_t seq = 1;
    while (!stop && (len = getline(&line, &cap, in)) >= 0) {
        lineno++;
        if (gb_skip(line, (size_t)len))
            continue;
        int bad = gb_row_parse(&fmt, line, (size_t)len, &row, msg, sizeof msg) != 0;
        if (!bad && fmt.time_col >= 0 && isfinite(t_prev) && !(row.t > t_prev)) {
            snprintf(msg, sizeof msg, "time %.6f s is not after the previous frame's %.6f s",
                     row.t, t_prev);
            bad = 1;
        }
        if (bad) {
            if (++refused <= BRIDGE_SAY_MAX)
                fprintf(stderr, "gait %s: %s, line %llu refused: %s%s\n", cmd, name, lineno, msg,
                        refused == BRIDGE_SAY_MAX ? " (further refusals only counted)" : "");
            continue;
        }
        /* the frame's time: its own, else its number at the rate; the
         * stream's clock starts at this machine's time of the first one */
        double t = fmt.time_col >= 0 ? row.t : (double)(seq - 1) / rate;
        if (seq == 1) {
            t0_ns = gc_realtime_ns();
            wall0 = gc_now();
            t_first = t;
        }
        if (pace) {
            double wait = (t - t_first) / speed - (gc_now() - wall0);
            if (wait > 0)
                gc_sleep(wait);
        }
        t_prev = row.t;
        fr.seq = seq++;
        fr.capture_time_ns = t0_ns + (int64_t)llround((t - t_first) * 1e9);
        const double *xyz = &row.xyz[0][0];
        if (km) {
            /* the frame's joint centres, in the wire's joints */
            gait_kin_frame kf;
            double sub[GB_MARKERS_MAX][3];
            if (n_used != fmt.n_items) {
                /* --markers-of: its subject's columns, in their order */
                for (int k = 0; k < n_used; k++)
                    memcpy(sub[k], row.xyz[used[k]], sizeof sub[k]);
                xyz = &sub[0][0];
            }
            if (gait_kin_markers_solve(km, xyz, t, &kf) != GAIT_OK)
                kf.valid = 0; /* not reached: a set that needs a calibration has it */
            for (int w = 0; w < gait_v1_JOINT_COUNT; w++)
                wire[w][0] = wire[w][1] = wire[w][2] = NAN;
            for (int j = 0; j < GAIT_JOINT_COUNT; j++) {
                int w = gc_wire_of_kin(j);
                if (w >= 0 && (kf.valid & (1u << j)))
                    memcpy(wire[w], kf.xyz[j], sizeof wire[w]);
            }
            xyz = &wire[0][0];
        }
        gr_fill_joints(&fr, jbuf, last, joint_mask, xyz);
        if (dds_write(wf, &fr) < 0)
            werr++;
        else
            sent++;
    }
    if (ferror(in) && !stop)
        fprintf(stderr, "gait %s: %s, after line %llu: %s\n", cmd, name, lineno, strerror(errno));
    dds_write_flush(wf);
    dds_wait_for_acks(wf, DDS_SECS(5));
    /* the stream has ended: gaitd finishes it (its last stride) */
    gr_dispose(wi, id);
    dds_wait_for_acks(wi, DDS_SECS(2));
    rc = sent ? GAIT_EXIT_OK : GAIT_EXIT_FAIL;
    if (o.json) {
        printf("{\"stream\":");
        gc_json_str(stdout, id);
        printf(",\"markers\":%d,\"marker_set\":", fmt.markers ? n_used : 0);
        if (km)
            gc_json_str(stdout, gait_markerset_name(gait_kin_markers_set(km)));
        else
            fputs("null", stdout);
        printf(",\"lines\":%llu,\"frames_sent\":%llu,\"lines_refused\":%llu,\"write_errors\":%llu,"
               "\"interrupted\":%s}\n",
               lineno, sent, refused, werr, stop ? "true" : "false");
    } else if (!o.quiet) {
        fprintf(stderr, "gait %s: %s: %llu frames published, %llu lines refused, %llu write errors%s\n",
                cmd, id, sent, refused, werr, stop ? " (interrupted)" : "");
    }
close:
    gc_close(&ctx);
done:
    gait_kin_markers_cleanup(km);
    gait_trial_free(calib);
    free(line);
    if (in != stdin)
        fclose(in);
    return rc;
}
