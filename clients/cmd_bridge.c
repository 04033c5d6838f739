/* gait bridge: a live text stream of joint or marker positions
 * (bridgein.h) as one capture stream: the way in for a capture system that
 * gaitid has no DDS publisher for, through a script around the vendor's
 * SDK; or Qualisys Track Manager's own real-time protocol (qtmrt.h), a
 * stream per measurement. Markers become joint centres here, frame by frame
 * (gait_kin_markers), with the subject's measurements and static
 * calibration of the offline commands. */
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
#include "qtmforce.h"
#include "qtmrt.h"
#include "replay.h"

static void bridge_help(FILE *f)
{
    fprintf(f,
            "usage: gait bridge --rate HZ [OPTIONS] [FILE|-]\n"
            "       gait bridge --qtm HOST[:PORT] [--once] [--skeleton NAME|any] [OPTIONS]\n"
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
            "  --stream-id ID   the stream's id (default bridge-HOST-PID, qtm-HOST-PID)\n"
            "  --subject ID     StreamInfo.claimed_subject_id (an enrollment walk)\n"
            "  --source NAME    StreamInfo.source_system (default \"bridge\")\n"
            "  --pace / --no-pace  publish each frame at its time (default for a regular\n"
            "                   FILE) or as it is read (default for a pipe: a live source\n"
            "                   sets the pace; gaitd refuses frames far above --rate)\n"
            "  --speed X        with --pace, X times the frames' own pace (default 1)\n"
            "  --qtm HOST[:PORT]  read Qualisys Track Manager's real-time server instead (QTM RT\n"
            "                   protocol %s, its little-endian port, %d by default): each\n"
            "                   measurement (a capture, or RT from a file) is a stream of its\n"
            "                   labelled 3D markers at QTM's frequency and vertical (--up\n"
            "                   overrides it), the N-th with the id ID-N; until interrupted\n"
            "  --once           with --qtm: end after the first measurement\n"
            "  --max-rate HZ    gaitd's max_frame_rate (default 250): frames held for\n"
            "                   --functional self go out within it, and with --qtm a faster\n"
            "                   capture is asked of QTM as every n-th frame\n"
            "  --skeleton NAME  with --qtm: the joints of QTM's skeleton NAME (any: the only one;\n"
            "                   QTM's solver, or a markerless system through QTM) instead of\n"
            "                   markers: Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase, ...\n"
            "  --qtm-forces auto|plate|lab|off  with --qtm: QTM's force plates (up to 8) as the\n"
            "                   frames' plates, for gaitd to give to the feet; QTM sends them\n"
            "                   in the plate's frame or the lab's (its Force data setting):\n"
            "                   auto (default) finds which from each plate's first load\n",
            QRT_VERSION, QRT_PORT);
    fputs("Marker columns only: the joint centres (Harrington hip unless both leg lengths\n"
            "are given; knee and ankle by Plug-in Gait's chord function with the widths):\n"
            "  --hjc H, --leg-length M[,M], --knee-width M[,M], --ankle-width M[,M],\n"
            "  --marker-diameter M, --thigh-rotation DEG[,DEG], --shank-rotation DEG[,DEG],\n"
            "  --static FILE|auto, --subject-file FILE|auto  as gait inspect's (auto: beside\n"
            "                   FILE); a live stream has no trial to estimate a leg length\n"
            "                   over, so Davis and Hara need both lengths given\n"
            "  --markers-of S   the markers of subject S (labels S:LASI ...) when the columns\n"
            "                   hold several subjects' (refused without: one walker a stream)\n"
            "  --functional FILE|self[:S]  the OpenSim set: its knee and ankle centres are the\n"
            "                   points fixed in the thigh, shank and foot clusters (SCoRE),\n"
            "                   fitted over FILE, a trial of the session with these markers\n"
            "                   (a functional trial, or an earlier walk), or over the stream's\n"
            "                   own first S seconds (default 10; its frames held until then,\n"
            "                   sent after at up to 4x); required for that set\n"
            "Exit 0 when frames were published, 1 when none was (or the header is wrong),\n"
            "3 when no gaitd matched within the timeout.\n", f);
    fputs("The walker's body (gaitd's signature and its strides' kinetics; height and mass\n"
          "from --subject-file when not given):\n" GR_BODY_USAGE
          "Force plates, assigned to the feet by the capture system: columns force_l.x|y|z\n"
          "(N, on the foot) and cop_l.x|y|z (the centre of pressure, in --units), the same\n"
          "with _r; an empty field: no force on that foot. Or the plates as they are, for\n"
          "gaitd to give to the feet: plate1_force.x|y|z and plate1_cop.x|y|z, ... plate8.\n"
          "gaitd's kinetics take them as measured (StreamInfo.has_forces).\n", f);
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
/* Seconds to wait for QTM: its greeting and answers (a measurement's
 * packets come whenever QTM measures). */
#define BRIDGE_QTM_TIMEOUT_S 5.0

/* What one stream's joint centres are computed with: the options, given
 * once for every stream of the bridge. */
typedef struct bridge_kin {
    gait_kin_options ko;
    gc_static kst;
    int static_done;           /* the static's and subject file's measurements applied */
    const char *kin_opt;       /* the first joint centre option given */
    const char *markers_of;    /* --markers-of: one subject's markers of several */
    const char *functional;    /* --functional: the OpenSim set's calibration trial */
    double self_s;             /* --functional self[:S]: on the stream's first S s (0: a file) */
    gait_trial *calib;         /* read at the first stream that needs it */
} bridge_kin;

/* One capture stream: its columns, joint centres and publication. */
typedef struct bridge_stream {
    const char *cmd, *name;    /* the command and the source, for messages */
    const char *path;          /* the input file, for --static auto (NULL: none) */
    gb_format *fmt;
    gait_kin_markers *km;
    int used[GB_MARKERS_MAX], n_used; /* the marker columns of the stream's subject */
    uint32_t joint_mask;
    dds_entity_t wf, wi;
    int open;                  /* its StreamInfo written, not yet disposed */
    char id[64];
    double rate, speed, max_rate;
    int pace, up;
    gr_body body;              /* --height, --body-mass, --prosthesis */
    gait_v1_FootForce fbuf[gait_v1_FOOT_COUNT]; /* the frame's forces per foot */
    gait_v1_PlateForce pbuf[gait_v1_PLATES_MAX]; /* and its plates */
    double *held_f;            /* [held_cap][BRIDGE_FV] the held frames' forces */
    gait_v1_Frame fr;
    gait_v1_JointPosition jbuf[gait_v1_JOINT_COUNT];
    double last[gait_v1_JOINT_COUNT * 3];
    int64_t t0_ns;
    double wall0, t_first, t_prev;
    uint64_t seq;
    unsigned long long sent, werr; /* over the bridge's streams */
    unsigned long long sent0;      /* sent when this stream began */
    uint64_t n_in;                 /* frames taken (the time of a stream without times) */
    /* --functional self: the OpenSim set's centres fitted on the stream's
     * own first seconds; its frames held until then (the used markers, in
     * a ring), sent after it at catchup frames per frame taken */
    double self_s;
    int holding, attempts, catchup;
    const char *lab[GB_MARKERS_MAX];
    double *held, *held_t;
    size_t held_cap, held_head, held_n;
} bridge_stream;

/* A frame's forces: [GB_FORCE_ITEMS][GAIT_DYN_FOOT_VALUES], the feet
 * then the plates (NaN: none) */
#define BRIDGE_FV (GB_FORCE_ITEMS * GAIT_DYN_FOOT_VALUES)

/* How many times the first S seconds a stream's frames are held for the
 * calibration, at most: a walker who has not walked by then is told so. */
#define BRIDGE_SELF_TRIES 4

/* The stream's joints: from the columns, or the markers' joint centres
 * (b->km), fixed for the stream; the joints the legs lack said. A
 * GAIT_EXIT_* code. */
static int bridge_joints(bridge_stream *b, bridge_kin *k, int quiet)
{
    const char *cmd = b->cmd, *name = b->name;
    gb_format *fmt = b->fmt;
    b->joint_mask = fmt->joint_mask;
    b->n_used = 0;
    if (fmt->markers) {
        /* the marker columns' joint centres, fixed now for the stream */
        if (!k->static_done) {
            int sr = gc_static_apply(cmd, &k->kst, &k->ko, b->path);
            if (sr != 0)
                return sr;
            k->static_done = 1;
            /* the subject file's body mass and height (Nexus .mp, .vsk)
             * for StreamInfo, unless given */
            double hm = gc_subject_height(&k->kst), mk = gc_subject_mass(&k->kst);
            if (!(b->body.height_m > 0.0) && hm >= 0.5 && hm <= 2.5)
                b->body.height_m = hm;
            if (!(b->body.body_mass_kg > 0.0) && mk >= 10.0 && mk <= 300.0)
                b->body.body_mass_kg = mk;
        }
        /* Vicon names a subject's markers SUBJECT:LABEL: several subjects
         * in one header are several walkers, one stream each */
        const char *lab[GB_MARKERS_MAX];
        char first[GB_LABEL_MAX] = "", other[GB_LABEL_MAX] = "";
        for (int i = 0; i < fmt->n_items; i++) {
            const char *c = strrchr(fmt->label[i], ':');
            size_t pl = c ? (size_t)(c - fmt->label[i]) : 0;
            char pre[GB_LABEL_MAX];
            snprintf(pre, sizeof pre, "%.*s", (int)pl, fmt->label[i]);
            if (k->markers_of ? !strcmp(pre, k->markers_of) : 1) {
                b->used[b->n_used] = i;
                lab[b->n_used++] = fmt->label[i];
            }
            /* subjects: the prefixes (an unprefixed label, "*7", is none) */
            if (pre[0] && !first[0])
                snprintf(first, sizeof first, "%s", pre);
            else if (pre[0] && strcmp(pre, first) != 0 && !other[0])
                snprintf(other, sizeof other, "%s", pre);
        }
        if (!k->markers_of && other[0]) {
            fprintf(stderr,
                    "gait %s: %s: the marker columns are of several subjects ('%s', '%s', ...): "
                    "one stream per walker, --markers-of SUBJECT\n",
                    cmd, name, first, other);
            return GAIT_EXIT_USAGE;
        }
        if (!b->n_used) {
            fprintf(stderr, "gait %s: %s: no marker column of subject '%s' (%s:LABEL.x)\n", cmd,
                    name, k->markers_of, k->markers_of);
            return GAIT_EXIT_USAGE;
        }
        gait_error err;
        gait_error_clear(&err);
        gait_kin_markers_cleanup(b->km);
        b->km = NULL;
        if (gait_kin_markers_setup(&b->km, lab, (size_t)b->n_used, b->rate, &k->ko, &err) !=
            GAIT_OK) {
            fprintf(stderr, "gait %s: %s: the %d marker columns: %s\n", cmd, name, b->n_used,
                    err.msg);
            return GAIT_EXIT_FAIL;
        }
        /* the OpenSim set's functional centres: fitted over a calibration
         * trial before the first frame */
        if (gait_kin_markers_set(b->km) == GAIT_MARKERSET_OPENSIM && !k->functional) {
            fprintf(stderr,
                    "gait %s: %s: the OpenSim marker set's knee and ankle centres are functional "
                    "(SCoRE, fitted to the clusters' motion): give --functional FILE, a trial of "
                    "the session with these markers (a functional trial, or an earlier walk), "
                    "or --functional self to fit them on the stream's first seconds\n",
                    cmd, name);
            return GAIT_EXIT_USAGE;
        }
        b->self_s = 0;
        b->holding = 0;
        for (int i = 0; i < b->n_used; i++)
            b->lab[i] = lab[i];
        if (k->functional && k->self_s > 0 &&
            gait_kin_markers_set(b->km) == GAIT_MARKERSET_OPENSIM) {
            /* the stream's own first seconds: a ring for them */
            size_t cap = (size_t)ceil(BRIDGE_SELF_TRIES * k->self_s * b->rate) + 8;
            double *h = realloc(b->held, cap * (size_t)b->n_used * 3 * sizeof *h);
            double *ht = h ? realloc(b->held_t, cap * sizeof *ht) : NULL;
            double *hf = ht && fmt->force_sides ? realloc(b->held_f, cap * BRIDGE_FV * sizeof *hf) : NULL;
            if (h)
                b->held = h;
            if (ht)
                b->held_t = ht;
            if (hf)
                b->held_f = hf;
            if (!h || !ht || (fmt->force_sides && !hf)) {
                fprintf(stderr, "gait %s: %s: no memory to hold %zu frames for the calibration\n",
                        cmd, name, cap);
                return GAIT_EXIT_FAIL;
            }
            b->held_cap = cap;
            b->held_head = b->held_n = 0;
            b->self_s = k->self_s;
            b->attempts = 0;
            b->holding = 1;
        } else if (k->functional) {
            if (gait_kin_markers_set(b->km) != GAIT_MARKERSET_OPENSIM) {
                fprintf(stderr, "gait %s: %s: --functional applies to the OpenSim marker set, "
                                "not to the %s set's columns\n",
                        cmd, name, gait_markerset_name(gait_kin_markers_set(b->km)));
                return GAIT_EXIT_USAGE;
            }
            if ((!k->calib && gait_trial_read(k->functional, &k->calib, &err) != GAIT_OK) ||
                gait_kin_markers_calibrate(b->km, k->calib, &err) != GAIT_OK) {
                fprintf(stderr, "gait %s: --functional %s: %s\n", cmd, k->functional, err.msg);
                return GAIT_EXIT_FAIL;
            }
        }

        unsigned present = gait_kin_markers_present(b->km);
        b->joint_mask = 0;
        for (int j = 0; j < GAIT_JOINT_COUNT; j++) {
            int w = gc_wire_of_kin(j);
            if (w >= 0 && (present & (1u << j)))
                b->joint_mask |= 1u << w;
        }
        if (!quiet && b->holding) {
            fprintf(stderr, "gait %s: %d markers, %s set; knee and ankle centres to be fitted "
                            "on the stream's first %g s (its frames held until then)\n",
                    cmd, b->n_used, gait_markerset_name(gait_kin_markers_set(b->km)), b->self_s);
        } else if (!quiet) {
            const gait_kin_centres *c = gait_kin_markers_centres(b->km);
            fprintf(stderr,
                    "gait %s: %d markers, %s set; joint centres: hip %s, knee %s / %s, ankle %s / "
                    "%s (left / right)\n",
                    cmd, b->n_used, gait_markerset_name(gait_kin_markers_set(b->km)),
                    gc_hip_name(c->hip), gc_centre_name(c->knee[0]), gc_centre_name(c->knee[1]),
                    gc_centre_name(c->ankle[0]), gc_centre_name(c->ankle[1]));
        }
    } else if (k->kin_opt || k->markers_of) {
        fprintf(stderr, "gait %s: %s: the columns are joints; %s applies to marker columns\n", cmd,
                name, k->kin_opt ? k->kin_opt : "--markers-of");
        return GAIT_EXIT_USAGE;
    }
    static const int legs[] = { gait_v1_JOINT_HIP_L, gait_v1_JOINT_HIP_R, gait_v1_JOINT_KNEE_L,
                                gait_v1_JOINT_KNEE_R, gait_v1_JOINT_ANKLE_L,
                                gait_v1_JOINT_ANKLE_R };
    char lacking[128] = "";
    for (size_t i = 0; i < sizeof legs / sizeof legs[0]; i++)
        if (!(b->joint_mask & (1u << legs[i])))
            snprintf(lacking + strlen(lacking), sizeof lacking - strlen(lacking), " %s",
                     gait_proto_joint_name((gait_v1_Joint)legs[i]));
    if (lacking[0] && !quiet)
        fprintf(stderr, "gait %s: note: no %s for%s: gaitd finds strides from the hips, "
                        "knees and ankles of both legs\n",
                cmd, fmt->markers ? "joint centres" : "columns", lacking);
    return GAIT_EXIT_OK;
}

/* The stream's StreamInfo, its frame clock reset: 0, or -1 (said). */
static int bridge_begin(bridge_stream *b, const char *source, const char *subject)
{
    gait_v1_StreamInfo si;
    const char *base = strrchr(b->name, '/');
    gr_stream_info(&si, b->id, source, base ? base + 1 : b->name, b->rate, b->up, b->joint_mask,
                   subject);
    gr_body_apply(&b->body, &si);
    si.has_forces = b->fmt && b->fmt->force_sides != 0;
    dds_return_t wr = gait_proto_write(b->wi, &gait_v1_StreamInfo_desc, &si);
    if (wr < 0) {
        fprintf(stderr, "gait %s: StreamInfo of %s refused: %s\n", b->cmd, b->id,
                dds_strretcode(wr));
        return -1;
    }
    dds_wait_for_acks(b->wi, DDS_SECS(2));
    memset(&b->fr, 0, sizeof b->fr);
    snprintf(b->fr.stream_id, sizeof b->fr.stream_id, "%s", b->id);
    for (size_t i = 0; i < sizeof b->last / sizeof b->last[0]; i++)
        b->last[i] = NAN;
    b->t0_ns = 0;
    b->wall0 = 0;
    b->t_first = b->t_prev = NAN;
    b->seq = 1;
    b->n_in = 0;
    b->sent0 = b->sent;
    /* the frames held for a calibration go out at up to 4x the stream's
     * rate, within gaitd's max_frame_rate (its default: a bridge's
     * --max-rate) */
    b->catchup = (int)floor(0.9 * b->max_rate / b->rate);
    b->catchup = b->catchup < 1 ? 1 : b->catchup > 4 ? 4 : b->catchup;
    b->open = 1;
    return 0;
}

/* A frame out: its joints (from the used markers' xyz, or the row's
 * joints) at time t and its forces (fv: BRIDGE_FV, per foot then plate:
 * force N, centre of pressure m, free moment; NaN none; or NULL),
 * published (or a write error counted). */
static void bridge_emit(bridge_stream *b, double t, const double *xyz, const double *fv)
{
    b->fr.seq = b->seq++;
    b->fr.capture_time_ns = b->t0_ns + (int64_t)llround((t - b->t_first) * 1e9);
    double wire[gait_v1_JOINT_COUNT][3];
    if (b->km) {
        /* the frame's joint centres, in the wire's joints */
        gait_kin_frame kf;
        if (gait_kin_markers_solve(b->km, xyz, t, &kf) != GAIT_OK)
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
    gr_fill_joints(&b->fr, b->jbuf, b->last, b->joint_mask, xyz);
    gr_fill_forces(&b->fr, b->fbuf, fv);
    gr_fill_plates(&b->fr, b->pbuf, fv ? fv + 2 * GAIT_DYN_FOOT_VALUES : NULL, GB_PLATES);
    if (dds_write(b->wf, &b->fr) < 0)
        b->werr++;
    else
        b->sent++;
}

/* The held frames' oldest out. */
static void bridge_emit_held(bridge_stream *b)
{
    size_t i = b->held_head, m = 3 * (size_t)b->n_used;
    bridge_emit(b, b->held_t[i], b->held + i * m,
                b->held_f ? b->held_f + i * BRIDGE_FV : NULL);
    b->held_head = (i + 1) % b->held_cap;
    b->held_n--;
}

/* --functional self: the OpenSim set's centres fitted on the frames held
 * (all of them, final, at the stream's end or the ring full; else once
 * they span the next multiple of self_s): 0 fitted or not due yet, -1
 * when it cannot be (said: the stream cannot go on). */
static int bridge_self_calibrate(bridge_stream *b, int final)
{
    size_t m = 3 * (size_t)b->n_used, n = b->held_n;
    if (!n)
        return final ? (fprintf(stderr, "gait %s: %s: no frame to fit the knee and ankle "
                                        "centres on\n",
                                b->cmd, b->name),
                        -1)
                     : 0;
    double t0 = b->held_t[b->held_head], t1 = b->held_t[(b->held_head + n - 1) % b->held_cap];
    if (!final && n < b->held_cap && t1 - t0 < b->self_s * (b->attempts + 1))
        return 0;
    gait_trial *t = NULL;
    gait_error err;
    gait_error_clear(&err);
    int rc = gait_trial_create(&t, n, (size_t)b->n_used, b->rate, &err);
    for (int i = 0; rc == GAIT_OK && i < b->n_used; i++)
        rc = gait_trial_set_label(t, (size_t)i, b->lab[i], &err);
    char what[64];
    snprintf(what, sizeof what, "the stream's first %.1f s", t1 - t0);
    if (rc == GAIT_OK) {
        gait_trial_set_name(t, what);
        double *xyz = gait_trial_xyz(t);
        for (size_t f = 0; f < n; f++)
            memcpy(xyz + f * m, b->held + ((b->held_head + f) % b->held_cap) * m,
                   m * sizeof *xyz);
        rc = gait_kin_markers_calibrate(b->km, t, &err);
    }
    gait_trial_free(t);
    if (rc == GAIT_OK) {
        const gait_kin_centres *c = gait_kin_markers_centres(b->km);
        fprintf(stderr,
                "gait %s: %s: knee and ankle centres fitted on the stream's first %.2f s (%zu "
                "frames): knee %s / %s, ankle %s / %s; the frames held go out at %dx\n",
                b->cmd, b->name, t1 - t0 + 1.0 / b->rate, n, gc_centre_name(c->knee[0]),
                gc_centre_name(c->knee[1]), gc_centre_name(c->ankle[0]),
                gc_centre_name(c->ankle[1]), b->catchup);
        b->holding = 0;
        return 0;
    }
    if (rc == GAIT_ENODATA && !final && n < b->held_cap && ++b->attempts < BRIDGE_SELF_TRIES) {
        fprintf(stderr, "gait %s: %s: %s: holding on\n", b->cmd, b->name, err.msg);
        return 0;
    }
    fprintf(stderr, "gait %s: %s: %s: the knee and ankle centres cannot be fitted, the stream "
                    "ends\n",
            b->cmd, b->name, err.msg);
    /* nothing of it goes out */
    b->holding = 0;
    b->held_n = 0;
    return -1;
}

/* One frame of the stream: 0 when taken (published, a write error
 * counted, or held for the calibration), -1 when refused (the reason in
 * msg), -2 when the stream cannot go on (said). */
static int bridge_frame(bridge_stream *b, const gb_row *row, char *msg, size_t cap)
{
    if (b->fmt->time_col >= 0 && isfinite(b->t_prev) && !(row->t > b->t_prev)) {
        snprintf(msg, cap, "time %.6f s is not after the previous frame's %.6f s", row->t,
                 b->t_prev);
        return -1;
    }
    /* the frame's time: its own, else its number at the rate; the
     * stream's clock starts at this machine's time of the first one */
    double t = b->fmt->time_col >= 0 ? row->t : (double)b->n_in / b->rate;
    if (b->n_in++ == 0) {
        b->t0_ns = gc_realtime_ns();
        b->wall0 = gc_now();
        b->t_first = t;
    }
    if (b->pace) {
        double wait = (t - b->t_first) / b->speed - (gc_now() - b->wall0);
        if (wait > 0)
            gc_sleep(wait);
    }
    b->t_prev = row->t;
    const double *xyz = &row->xyz[0][0];
    double sub[GB_MARKERS_MAX][3];
    if (b->km && b->n_used != b->fmt->n_items) {
        /* --markers-of: its subject's columns, in their order */
        for (int k = 0; k < b->n_used; k++)
            memcpy(sub[k], row->xyz[b->used[k]], sizeof sub[k]);
        xyz = &sub[0][0];
    }
    /* the row's forces per foot and plate (the free moment not sent: 0) */
    double fv[BRIDGE_FV];
    const double *fvp = NULL;
    if (b->fmt->force_sides) {
        for (int sd = 0; sd < GB_FORCE_ITEMS; sd++)
            for (int k = 0; k < GAIT_DYN_FOOT_VALUES; k++)
                fv[sd * GAIT_DYN_FOOT_VALUES + k] =
                    (row->force_mask >> sd) & 1u ? (k < 6 ? row->force[sd][k] : 0.0) : NAN;
        fvp = fv;
    }
    if (!b->holding && !b->held_n) {
        bridge_emit(b, t, xyz, fvp);
        return 0;
    }
    /* held: behind the calibration, or behind the frames still held */
    size_t m = 3 * (size_t)b->n_used, at = (b->held_head + b->held_n) % b->held_cap;
    memcpy(b->held + at * m, xyz, m * sizeof *xyz);
    if (b->held_f)
        memcpy(b->held_f + at * BRIDGE_FV, fv, sizeof fv);
    b->held_t[at] = t;
    b->held_n++;
    if (b->holding && bridge_self_calibrate(b, 0) != 0)
        return -2;
    for (int k = 0; k < b->catchup && !b->holding && b->held_n; k++)
        bridge_emit_held(b);
    return 0;
}

/* The stream has ended: its frames delivered, gaitd finishes it (its last
 * stride). */
static void bridge_end(bridge_stream *b)
{
    if (!b->open)
        return;
    /* the held frames: fitted on all of them if it has not been done, then
     * out at the catch-up pace */
    if (b->holding && bridge_self_calibrate(b, 1) != 0)
        b->held_n = 0;
    b->holding = 0;
    while (b->held_n && !stop) {
        bridge_emit_held(b);
        gc_sleep(1.0 / (b->catchup * b->rate));
    }
    b->held_n = 0;
    dds_write_flush(b->wf);
    dds_wait_for_acks(b->wf, DDS_SECS(5));
    gr_dispose(b->wi, b->id);
    dds_wait_for_acks(b->wi, DDS_SECS(2));
    b->open = 0;
}

/* Live from Qualisys Track Manager (qtmrt.h): each measurement QTM runs
 * (a capture, or RT from a file) is a stream, its labelled 3D markers the
 * columns (millimetres, QTM's frequency and vertical), id base for the
 * first and base-N for the N-th. Until interrupted, or with once the
 * first measurement's end, or QTM closing. A GAIT_EXIT_* code. */
/* The joints a QTM skeleton's segments begin at (a segment's position is
 * its origin, the joint with its parent): QTM's skeleton names, which
 * markerless systems streaming through QTM (Theia3D) use too. */
static const struct {
    const char *segment;
    int joint;
} qtm_segment_joint[] = {
    { "Hips", gait_v1_JOINT_PELVIS },          { "Spine1", gait_v1_JOINT_SPINE_MID },
    { "Neck", gait_v1_JOINT_NECK },            { "Head", gait_v1_JOINT_HEAD },
    { "LeftArm", gait_v1_JOINT_SHOULDER_L },   { "RightArm", gait_v1_JOINT_SHOULDER_R },
    { "LeftUpLeg", gait_v1_JOINT_HIP_L },      { "RightUpLeg", gait_v1_JOINT_HIP_R },
    { "LeftLeg", gait_v1_JOINT_KNEE_L },       { "RightLeg", gait_v1_JOINT_KNEE_R },
    { "LeftFoot", gait_v1_JOINT_ANKLE_L },     { "RightFoot", gait_v1_JOINT_ANKLE_R },
    { "LeftToeBase", gait_v1_JOINT_TOE_L },    { "RightToeBase", gait_v1_JOINT_TOE_R },
};

/* The skeleton of qp that --skeleton names (any: the only one), its
 * segments' wire joints in slot[]: its index, or -1 (said). */
static int qtm_skeleton(const char *cmd, const char *name, const qrt_params *qp,
                        const char *want, int slot[QRT_SEGMENTS_MAX], uint32_t *mask)
{
    int which = -1;
    char names[256] = "";
    for (int i = 0; i < qp->n_skeletons; i++) {
        if (!strcmp(want, "any") ? qp->n_skeletons == 1 : !strcmp(qp->skeleton[i].name, want))
            which = i;
        if (strlen(names) < sizeof names - GB_LABEL_MAX - 8)
            snprintf(names + strlen(names), sizeof names - strlen(names), "%s'%s'", i ? ", " : "",
                     qp->skeleton[i].name);
    }
    if (which < 0) {
        if (!qp->n_skeletons)
            fprintf(stderr, "gait %s: %s: QTM defines no skeleton (its skeleton solver, or a "
                            "markerless system's, is off)\n",
                    cmd, name);
        else if (!strcmp(want, "any"))
            fprintf(stderr, "gait %s: %s: QTM has %d skeletons (%s): one stream per walker, "
                            "--skeleton NAME\n",
                    cmd, name, qp->n_skeletons, names);
        else
            fprintf(stderr, "gait %s: %s: no skeleton '%s' in QTM's %s\n", cmd, name, want,
                    names);
        return -1;
    }
    const qrt_skeleton *sk = &qp->skeleton[which];
    *mask = 0;
    for (int k = 0; k < sk->n_segments; k++) {
        slot[k] = -1;
        for (size_t j = 0; j < sizeof qtm_segment_joint / sizeof qtm_segment_joint[0]; j++)
            if (!strcmp(sk->segment[k], qtm_segment_joint[j].segment))
                slot[k] = qtm_segment_joint[j].joint;
        if (slot[k] >= 0)
            *mask |= 1u << slot[k];
    }
    static const int legs = (1 << gait_v1_JOINT_HIP_L) | (1 << gait_v1_JOINT_HIP_R) |
                            (1 << gait_v1_JOINT_KNEE_L) | (1 << gait_v1_JOINT_KNEE_R) |
                            (1 << gait_v1_JOINT_ANKLE_L) | (1 << gait_v1_JOINT_ANKLE_R);
    if ((*mask & legs) != (uint32_t)legs) {
        fprintf(stderr, "gait %s: %s: skeleton '%s' lacks the legs' segments (LeftUpLeg, LeftLeg, "
                        "LeftFoot and the right's): not a skeleton to find strides in\n",
                cmd, name, sk->name);
        return -1;
    }
    return which;
}

static int bridge_qtm(bridge_stream *b, bridge_kin *k, qrt_conn *cp, const char *name,
                      const char *base_id, int up_given, const char *subject, const char *source,
                      int once, double max_rate, const char *skeleton, int forces,
                      const gc_opts *o, gb_format *fmt, gb_row *row)
{
    const char *cmd = b->cmd;
    char msg[512];
    qrt_conn *c = cp;
    b->name = name;
    b->path = NULL;
    int rc = GAIT_EXIT_FAIL, streams = 0, need_params = 1, ended = 0, fatal = 0;
    unsigned long long packets = 0, refused = 0;
    /* some 90 kB of labels and skeletons, and a frame: off the stack */
    static qrt_params qp;
    static qrt_frame qf;
    /* the force plates' samples and rings (forces: a qpl_mode, -1 none) */
    static qrt_force qfo;
    static qpl_state qs;
    qs.loaded = qs.undecided = qs.cut = 0; /* this run's (qpl_setup keeps them) */
    int n_plates = 0;
    unsigned long long force_refused = 0;
    int want = (skeleton ? QRT_WANT_SKELETON : QRT_WANT_3D) | (forces >= 0 ? QRT_WANT_FORCE : 0);
    int which = -1;
    int slot[QRT_SEGMENTS_MAX];
    while (!stop && !ended) {
        if (need_params) {
            /* a new measurement's markers: QTM's parameters now */
            int pr = qrt_send(c, "StreamFrames Stop", msg, sizeof msg) != 0
                         ? -1
                         : qrt_get_params(c, BRIDGE_QTM_TIMEOUT_S, want, &qp, msg, sizeof msg);
            if (pr != 0 && (want & QRT_WANT_FORCE) && c->fd >= 0) {
                /* a QTM that will not give its Force settings: the markers
                 * without the plates */
                fprintf(stderr, "gait %s: %s: %s: asked again without the force plates\n", cmd,
                        name, msg);
                want &= ~QRT_WANT_FORCE;
                pr = qrt_get_params(c, BRIDGE_QTM_TIMEOUT_S, want, &qp, msg, sizeof msg);
            }
            if (pr != 0) {
                fprintf(stderr, "gait %s: %s: %s\n", cmd, name, msg);
                break;
            }
            if (!(qp.rate_hz > 0)) {
                fprintf(stderr, "gait %s: %s: the parameters give no frequency\n", cmd, name);
                break;
            }
            memset(fmt, 0, sizeof *fmt);
            fmt->time_col = 0; /* QTM's timestamps */
            fmt->scale = 1e-3;
            if (skeleton) {
                /* the skeleton's segments are joints already */
                if ((which = qtm_skeleton(cmd, name, &qp, skeleton, slot, &fmt->joint_mask)) < 0)
                    break;
                fmt->n_items = gait_v1_JOINT_COUNT;
            } else {
                fmt->markers = 1;
                fmt->n_items = qp.n_labels;
                for (int i = 0; i < qp.n_labels; i++)
                    memcpy(fmt->label[i], qp.label[i], GB_LABEL_MAX);
            }
            /* a capture faster than gaitd takes (its max_frame_rate): every
             * n-th frame, QTM's FrequencyDivisor */
            int div = (int)ceil(qp.rate_hz / max_rate - 1e-9);
            div = div < 1 ? 1 : div;
            b->rate = qp.rate_hz / div;
            if (div > 1 && !o->quiet)
                fprintf(stderr, "gait %s: %s: QTM captures at %g Hz, above --max-rate %g: every "
                                "%d%s frame, %g Hz\n",
                        cmd, name, qp.rate_hz, max_rate, div, div == 2 ? "nd" : div == 3 ? "rd" : "th",
                        b->rate);
            if (!up_given && qp.up_axis >= 0)
                b->up = gait_v1_AXIS_X_POS + 2 * qp.up_axis + (qp.up_sign < 0);
            /* the force plates, as the plates' columns of a text stream:
             * Frame.plates, for gaitd to give to the feet */
            n_plates = forces >= 0 ? qp.n_plates : 0;
            if (n_plates) {
                double upv[3] = { 0, 0, 0 };
                int ua = (b->up - gait_v1_AXIS_X_POS) / 2;
                upv[ua] = (b->up - gait_v1_AXIS_X_POS) % 2 ? -1.0 : 1.0;
                if (qpl_setup(&qs, &qp, (qpl_mode)forces, upv, qp.rate_hz, 1.0 / b->rate, msg,
                              sizeof msg) != 0) {
                    fprintf(stderr, "gait %s: %s: %s\n", cmd, name, msg);
                    break;
                }
                for (int p = 0; p < n_plates; p++)
                    fmt->force_sides |= 1u << (2 + p);
                if (!o->quiet)
                    fprintf(stderr, "gait %s: %s: %d force plates%s (their values: %s)\n", cmd,
                            name, n_plates,
                            qp.plates_total > n_plates ? ", the first of more: a frame carries "
                                                         "8"
                                                       : "",
                            forces == QPL_PLATE ? "the plate's frame"
                            : forces == QPL_LAB ? "the lab's frame"
                                                : "their frame found from their first load");
            }
            int jr = skeleton || qp.n_labels ? bridge_joints(b, k, o->quiet) : GAIT_EXIT_FAIL;
            if (!skeleton && !qp.n_labels)
                fprintf(stderr, "gait %s: %s: no labelled 3D markers in QTM's parameters\n",
                        cmd, name);
            if (jr != GAIT_EXIT_OK) {
                rc = jr;
                break;
            }
            /* a skeleton's segments in the lab's frame, not their parents' */
            const char *comp = skeleton ? "Skeleton:global" : "3D";
            char sf[80];
            if (div > 1)
                snprintf(sf, sizeof sf, "StreamFrames FrequencyDivisor:%d %s%s", div, comp,
                         n_plates ? " Force" : "");
            else
                snprintf(sf, sizeof sf, "StreamFrames AllFrames %s%s", comp,
                         n_plates ? " Force" : "");
            if (qrt_send(c, sf, msg, sizeof msg) != 0) {
                fprintf(stderr, "gait %s: %s: %s\n", cmd, name, msg);
                break;
            }
            need_params = 0;
        }
        int type;
        const uint8_t *body;
        size_t n;
        int r = qrt_recv(c, 1.0, &type, &body, &n, msg, sizeof msg);
        if (r < 0) {
            if (!stop)
                fprintf(stderr, "gait %s: %s: %s\n", cmd, name, msg);
            break;
        }
        if (r == 0)
            continue; /* waiting for a measurement (or a signal) */
        if (type == QRT_DATA) {
            packets++;
            int pr = skeleton ? qrt_parse_skeleton(body, n, which, &qp.skeleton[which], &qf, msg,
                                                   sizeof msg)
                              : qrt_parse_data(body, n, qp.n_labels, &qf, msg, sizeof msg);
            if (pr == 0) {
                row->t = 1e-6 * (double)qf.timestamp_us;
                if (skeleton) {
                    for (int j = 0; j < gait_v1_JOINT_COUNT; j++)
                        row->xyz[j][0] = row->xyz[j][1] = row->xyz[j][2] = NAN;
                    for (int s = 0; s < qf.n_markers; s++)
                        if (slot[s] >= 0)
                            memcpy(row->xyz[slot[s]], qf.xyz[s], sizeof row->xyz[0]);
                } else {
                    memcpy(row->xyz, qf.xyz, sizeof qf.xyz[0] * (size_t)qf.n_markers);
                }
                row->force_mask = 0;
                if (n_plates) {
                    /* the plates' samples in the lab, a frame's interval
                     * each (a force component refused: the frame's plates
                     * from the samples so far) */
                    char fmsg[256], note[1024];
                    int fr = qrt_parse_force(body, n, &qp, &qfo, fmsg, sizeof fmsg);
                    if (fr < 0 && ++force_refused <= BRIDGE_SAY_MAX)
                        fprintf(stderr, "gait %s: %s, frame %u: its forces refused: %s%s\n", cmd,
                                name, qf.number, fmsg,
                                force_refused == BRIDGE_SAY_MAX ? " (further refusals only counted)"
                                                                : "");
                    double pv[QRT_PLATES_MAX][6];
                    unsigned pm;
                    qpl_frame(&qs, qf.number, fr == 0 ? &qfo : NULL, pv, &pm, &qp, note,
                              sizeof note);
                    if (note[0] && !o->quiet)
                        fprintf(stderr, "gait %s: %s: %s\n", cmd, name, note);
                    for (int p = 0; p < n_plates; p++)
                        if (pm & (1u << p)) {
                            memcpy(row->force[2 + p], pv[p], sizeof row->force[0]);
                            row->force_mask |= 1u << (2 + p);
                        }
                }
                if (!b->open) {
                    if (streams == 0)
                        snprintf(b->id, sizeof b->id, "%s", base_id);
                    else
                        snprintf(b->id, sizeof b->id, "%.50s-%d", base_id, streams + 1);
                    if (bridge_begin(b, source, subject) != 0)
                        break;
                    streams++;
                    if (!o->quiet && skeleton)
                        fprintf(stderr, "gait %s: %s: skeleton '%s' (%d segments) at %g Hz: "
                                        "stream %s\n",
                                cmd, name, qp.skeleton[which].name,
                                qp.skeleton[which].n_segments, b->rate, b->id);
                    else if (!o->quiet)
                        fprintf(stderr, "gait %s: %s: %d markers at %g Hz: stream %s\n", cmd,
                                name, qp.n_labels, b->rate, b->id);
                }
                int fr = bridge_frame(b, row, msg, sizeof msg);
                if (fr == 0)
                    continue;
                if (fr == -2) {
                    rc = GAIT_EXIT_FAIL;
                    fatal = 1;
                    break;
                }
            }
            if (pr > 0)
                snprintf(msg, sizeof msg, "no %s (StreamFrames asked for it)",
                         skeleton ? "skeleton" : "labelled 3D markers");
            if (++refused <= BRIDGE_SAY_MAX)
                fprintf(stderr, "gait %s: %s, frame %u refused: %s%s\n", cmd, name,
                        n >= 12 ? (unsigned)(body[8] | body[9] << 8 | body[10] << 16 |
                                             (unsigned)body[11] << 24)
                                : 0u,
                        msg, refused == BRIDGE_SAY_MAX ? " (further refusals only counted)" : "");
            /* markers that the labels (segments the skeletons) no longer
             * describe: QTM's settings changed, its parameters again */
            if (strstr(msg, "have changed)")) {
                if (b->open && !o->quiet)
                    fprintf(stderr, "gait %s: %s: stream %s ended at the change, %llu frames\n",
                            cmd, name, b->id, b->sent - b->sent0);
                bridge_end(b);
                need_params = 1;
            }
        } else if (type == QRT_NO_MORE_DATA ||
                   (type == QRT_EVENT && n >= 1 &&
                    (body[0] == QRT_EV_CAPTURE_STOPPED || body[0] == QRT_EV_RT_FILE_STOPPED))) {
            /* the measurement has ended: so has its stream */
            if (b->open) {
                bridge_end(b);
                if (!o->quiet)
                    fprintf(stderr, "gait %s: %s: stream %s ended, %llu frames\n", cmd, name,
                            b->id, b->sent - b->sent0);
                ended = once;
            }
        } else if (type == QRT_EVENT && n >= 1 &&
                   (body[0] == QRT_EV_CAPTURE_STARTED || body[0] == QRT_EV_RT_FILE_STARTED ||
                    body[0] == QRT_EV_CAMERA_SETTINGS_CHANGED)) {
            bridge_end(b);
            ended = once && streams > 0;
            need_params = !ended;
        } else if (type == QRT_EVENT && n >= 1 &&
                   (body[0] == QRT_EV_QTM_SHUTTING_DOWN ||
                    body[0] == QRT_EV_CONNECTION_CLOSED)) {
            if (!o->quiet)
                fprintf(stderr, "gait %s: %s: QTM %s\n", cmd, name,
                        body[0] == QRT_EV_QTM_SHUTTING_DOWN ? "is shutting down"
                                                            : "closed the measurement's connection");
            break;
        } else if (type == QRT_ERROR) {
            size_t l = strnlen((const char *)body, n);
            fprintf(stderr, "gait %s: %s: QTM: %.*s\n", cmd, name, (int)(l < 300 ? l : 300),
                    (const char *)body);
        }
    }
    bridge_end(b);
    if (stop)
        (void)qrt_send(c, "StreamFrames Stop", msg, sizeof msg);
    if ((streams || b->sent) && !fatal)
        rc = rc == GAIT_EXIT_FAIL ? (b->sent ? GAIT_EXIT_OK : GAIT_EXIT_FAIL) : rc;
    if (o->json) {
        printf("{\"stream\":");
        gc_json_str(stdout, streams ? base_id : "");
        printf(",\"streams\":%d,\"markers\":%d,\"marker_set\":", streams, b->n_used);
        if (b->km)
            gc_json_str(stdout, gait_markerset_name(gait_kin_markers_set(b->km)));
        else
            fputs("null", stdout);
        fputs(",\"skeleton\":", stdout);
        if (which >= 0)
            gc_json_str(stdout, qp.skeleton[which].name);
        else
            fputs("null", stdout);
        printf(",\"packets\":%llu,\"frames_sent\":%llu,\"packets_refused\":%llu,"
               "\"write_errors\":%llu,\"plates\":%d,\"plate_frames\":%llu,"
               "\"plate_frames_undecided\":%llu,\"plate_intervals_cut\":%llu,"
               "\"forces_refused\":%llu,\"interrupted\":%s}\n",
               packets, b->sent, refused, b->werr, n_plates, qs.loaded, qs.undecided, qs.cut,
               force_refused, stop ? "true" : "false");
    } else if (!o->quiet) {
        fprintf(stderr, "gait %s: %s: %d streams, %llu frames published, %llu packets refused, "
                        "%llu write errors%s\n",
                cmd, name, streams, b->sent, refused, b->werr, stop ? " (interrupted)" : "");
        if (n_plates)
            fprintf(stderr, "gait %s: %s: %d force plates: %llu plate-frames loaded, %llu dropped "
                            "before their plate's frame was known, %llu intervals cut, %llu force "
                            "components refused\n",
                    cmd, name, n_plates, qs.loaded, qs.undecided, qs.cut, force_refused);
    }
    return rc;
}

int gait_cmd_bridge(int argc, char **argv)
{
    const char *cmd = "bridge";
    gc_opts o;
    gc_opts_default(&o);
    double rate = 0, scale = 1.0, speed = 1.0, max_rate = 250.0;
    int up = gait_v1_AXIS_Z_POS, pace = -1, up_given = 0, once = 0;
    const char *qtm_opt = NULL; /* --once, --skeleton: QTM's */
    const char *skeleton = NULL; /* --skeleton NAME|any: its segments, not markers */
    int forces = QPL_AUTO;       /* --qtm-forces: a qpl_mode, -1 off */
    const char *path = NULL, *stream_id = NULL, *subject = "", *source = NULL, *qtm = NULL;
    const char *server_opt = NULL; /* --rate, --units, --pace ... given with --qtm */
    static bridge_kin k;
    static bridge_stream b;
    memset(&k, 0, sizeof k);
    memset(&b, 0, sizeof b);
    gr_body_init(&b.body);
    gait_kin_options_default(&k.ko);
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
            server_opt = a;
            if (gc_parse_double(argv[++i], 1, 10000, &rate, "--rate", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--units") && has_val) {
            server_opt = a;
            const char *u = argv[++i];
            scale = !strcmp(u, "m") ? 1.0 : !strcmp(u, "mm") ? 1e-3 : !strcmp(u, "cm") ? 1e-2 : NAN;
            if (isnan(scale)) {
                fprintf(stderr, "gait %s: --units '%s': m, mm or cm\n", cmd, u);
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--up") && has_val) {
            up_given = 1;
            if (parse_up(argv[++i], &up) != 0) {
                fprintf(stderr, "gait %s: --up '%s': +x, -x, +y, -y, +z or -z\n", cmd, argv[i]);
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--stream-id") && has_val) {
            stream_id = argv[++i];
        } else if (!strcmp(a, "--subject") && has_val) {
            subject = argv[++i];
        } else if ((kr = gr_body_option(&b.body, cmd, argc, argv, &i)) != 0) {
            if (kr < 0)
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--source") && has_val) {
            source = argv[++i];
        } else if (!strcmp(a, "--speed") && has_val) {
            server_opt = a;
            if (gc_parse_double(argv[++i], 0.01, 1000, &speed, "--speed", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--pace")) {
            server_opt = a;
            pace = 1;
        } else if (!strcmp(a, "--no-pace")) {
            server_opt = a;
            pace = 0;
        } else if (!strcmp(a, "--qtm") && has_val) {
            qtm = argv[++i];
        } else if (!strcmp(a, "--once")) {
            once = 1;
            qtm_opt = a;
        } else if (!strcmp(a, "--skeleton") && has_val) {
            qtm_opt = a;
            skeleton = argv[++i];
        } else if (!strcmp(a, "--qtm-forces") && has_val) {
            qtm_opt = a;
            const char *v = argv[++i];
            forces = !strcmp(v, "auto")    ? QPL_AUTO
                     : !strcmp(v, "plate") ? QPL_PLATE
                     : !strcmp(v, "lab")   ? QPL_LAB
                     : !strcmp(v, "off")   ? -1
                                           : -2;
            if (forces == -2) {
                fprintf(stderr, "gait %s: --qtm-forces %s: auto, plate, lab or off\n", cmd, v);
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--max-rate") && has_val) {
            if (gc_parse_double(argv[++i], 1, 10000, &max_rate, "--max-rate", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--markers-of") && has_val) {
            k.markers_of = argv[++i];
        } else if (!strcmp(a, "--functional") && has_val) {
            k.functional = argv[++i];
            /* self[:S]: the stream's own first S seconds */
            if (!strncmp(k.functional, "self", 4) &&
                (k.functional[4] == '\0' || k.functional[4] == ':')) {
                k.self_s = 10.0;
                if (k.functional[4] == ':' &&
                    gc_parse_double(k.functional + 5, 0.5, 60, &k.self_s, "--functional self:S",
                                    cmd))
                    return GAIT_EXIT_USAGE;
            }
            if (!k.kin_opt)
                k.kin_opt = a;
        } else if ((kr = gc_kin_option(cmd, argc, argv, &i, &k.ko)) != 0 ||
                   (kr = gc_static_option(cmd, argc, argv, &i, "--static", &k.kst)) != 0) {
            if (kr < 0)
                return GAIT_EXIT_USAGE;
            if (!k.kin_opt)
                k.kin_opt = a;
        } else if ((a[0] == '-' && a[1]) || path) {
            fprintf(stderr, "gait %s: unknown option, missing value or second input: %s\n", cmd, a);
            return GAIT_EXIT_USAGE;
        } else {
            path = a;
        }
    }
    if (qtm && (path || server_opt)) {
        fprintf(stderr, "gait %s: --qtm takes the frames, their rate, units and pace from QTM: "
                        "not %s\n",
                cmd, path ? path : server_opt);
        return GAIT_EXIT_USAGE;
    }
    if (qtm_opt && !qtm) {
        fprintf(stderr, "gait %s: %s applies to --qtm (a file or pipe is one stream at its "
                        "--rate)\n",
                cmd, qtm_opt);
        return GAIT_EXIT_USAGE;
    }
    if (rate <= 0 && !qtm) {
        fprintf(stderr, "gait %s: give the capture rate, --rate HZ (see --help)\n", cmd);
        return GAIT_EXIT_USAGE;
    }
    if (k.ko.foot_flat || k.ko.foot_offset_deg[0] != 0 || k.ko.foot_offset_deg[1] != 0) {
        fprintf(stderr, "gait %s: --foot-flat and --foot-offset act on a stride's foot angle, "
                        "which gaitd computes: not a stream's\n", cmd);
        return GAIT_EXIT_USAGE;
    }
    if (!source)
        source = qtm ? "qtm" : "bridge";
    char id[64];
    if (stream_id)
        snprintf(id, sizeof id, "%s", stream_id);
    else {
        char host[32];
        gc_host_id(host, sizeof host);
        snprintf(id, sizeof id, "%s-%s-%ld", qtm ? "qtm" : "bridge", host, (long)getpid());
    }
    /* a QTM stream's id takes -N from its second measurement on */
    if (!gc_valid_id(id) || (qtm && strlen(id) > 50) || (*subject && !gc_valid_id(subject)) ||
        strlen(source) > 63 || !*source) {
        fprintf(stderr, "gait %s: invalid --stream-id, --subject or --source\n", cmd);
        return GAIT_EXIT_USAGE;
    }
    static gb_format fmt;
    static gb_row row;
    b.cmd = cmd;
    b.fmt = &fmt;
    b.rate = rate;
    b.speed = speed;
    b.max_rate = max_rate;
    b.up = up;
    snprintf(b.id, sizeof b.id, "%s", id);
    int rc = GAIT_EXIT_FAIL;
    char *line = NULL;
    FILE *in = NULL;
    /* no SA_RESTART: a signal ends a read that waits on a silent source */
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    gc_ctx ctx;
    qrt_conn qc = { .fd = -1 };
    if (qtm) {
        /* QTM first: a wrong address is said at once, not after DDS */
        char host[256], qmsg[512], qname[300];
        int port;
        if (qrt_parse_address(qtm, host, sizeof host, &port, qmsg, sizeof qmsg) != 0) {
            fprintf(stderr, "gait %s: --qtm %s\n", cmd, qmsg);
            return GAIT_EXIT_USAGE;
        }
        if (qrt_connect(&qc, host, port, BRIDGE_QTM_TIMEOUT_S, qmsg, sizeof qmsg) != 0) {
            fprintf(stderr, "gait %s: QTM at %s: %s\n", cmd, qtm, qmsg);
            return GAIT_EXIT_FAIL;
        }
        if (!o.quiet)
            fprintf(stderr, "gait %s: connected to QTM at %s:%d (RT protocol %s)\n", cmd, host,
                    port, QRT_VERSION);
        snprintf(qname, sizeof qname, "QTM %s:%d", host, port);
        if (gc_open(&ctx, &o, cmd) != 0)
            goto done;
        if ((rc = gr_writers(&ctx, cmd, &b.wf, &b.wi)) != GAIT_EXIT_OK)
            goto close;
        sigaction(SIGINT, &sa, NULL);
        sigaction(SIGTERM, &sa, NULL);
        signal(SIGPIPE, SIG_IGN);
        rc = bridge_qtm(&b, &k, &qc, qname, id, up_given, subject, source, once, max_rate,
                        skeleton, forces, &o, &fmt, &row);
        goto close;
    }

    in = stdin;
    const char *name = "standard input";
    if (path && strcmp(path, "-") != 0) {
        in = fopen(path, "r");
        if (!in) {
            fprintf(stderr, "gait %s: %s: %s\n", cmd, path, strerror(errno));
            return GAIT_EXIT_NOTFOUND;
        }
        name = path;
        b.path = path;
    }
    b.name = name;
    if (pace < 0) {
        struct stat sb;
        pace = fstat(fileno(in), &sb) == 0 && S_ISREG(sb.st_mode);
    }
    b.pace = pace;

    size_t cap = 0;
    ssize_t len;
    unsigned long long lineno = 0, refused = 0;
    int fatal = 0; /* the stream could not go on */
    char msg[512];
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
    int jr = bridge_joints(&b, &k, o.quiet);
    if (jr != GAIT_EXIT_OK) {
        rc = jr;
        goto done;
    }

    if (gc_open(&ctx, &o, cmd) != 0)
        goto done;
    if ((rc = gr_writers(&ctx, cmd, &b.wf, &b.wi)) != GAIT_EXIT_OK)
        goto close;
    rc = GAIT_EXIT_FAIL;
    if (bridge_begin(&b, source, subject) != 0)
        goto close;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    while (!stop && (len = getline(&line, &cap, in)) >= 0) {
        lineno++;
        if (gb_skip(line, (size_t)len))
            continue;
        int fr = gb_row_parse(&fmt, line, (size_t)len, &row, msg, sizeof msg) != 0
                     ? -1
                     : bridge_frame(&b, &row, msg, sizeof msg);
        if (fr == -2) {
            fatal = 1;
            break;
        }
        if (fr != 0) {
            if (++refused <= BRIDGE_SAY_MAX)
                fprintf(stderr, "gait %s: %s, line %llu refused: %s%s\n", cmd, name, lineno, msg,
                        refused == BRIDGE_SAY_MAX ? " (further refusals only counted)" : "");
            continue;
        }
    }
    if (ferror(in) && !stop)
        fprintf(stderr, "gait %s: %s, after line %llu: %s\n", cmd, name, lineno, strerror(errno));
    bridge_end(&b);
    rc = b.sent && !fatal ? GAIT_EXIT_OK : GAIT_EXIT_FAIL;
    if (o.json) {
        printf("{\"stream\":");
        gc_json_str(stdout, id);
        printf(",\"markers\":%d,\"marker_set\":", fmt.markers ? b.n_used : 0);
        if (b.km)
            gc_json_str(stdout, gait_markerset_name(gait_kin_markers_set(b.km)));
        else
            fputs("null", stdout);
        printf(",\"lines\":%llu,\"frames_sent\":%llu,\"lines_refused\":%llu,\"write_errors\":%llu,"
               "\"interrupted\":%s}\n",
               lineno, b.sent, refused, b.werr, stop ? "true" : "false");
    } else if (!o.quiet) {
        fprintf(stderr, "gait %s: %s: %llu frames published, %llu lines refused, %llu write errors%s\n",
                cmd, id, b.sent, refused, b.werr, stop ? " (interrupted)" : "");
    }
close:
    gc_close(&ctx);
done:
    qrt_close(&qc);
    gait_kin_markers_cleanup(b.km);
    free(b.held);
    free(b.held_t);
    free(b.held_f);
    gait_trial_free(k.calib);
    free(line);
    if (in && in != stdin)
        fclose(in);
    return rc;
}
