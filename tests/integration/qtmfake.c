/* Fake QTM RT server for the integration tests (qtmfake.h).
 *
 * Written from the QTM RT protocol's description (packet framing, the
 * command set, the 3D and 3D-with-residuals components, the events), not
 * from the client under test. One thread owns everything: the listening
 * socket, the one connection, the playback state; qf_stop wakes it through
 * a pipe. Output goes through a buffer flushed on POLLOUT so that a client
 * that stops reading can neither block the thread nor keep qf_stop waiting,
 * and so that commands are still read while frames stream.
 */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "qtmfake.h"

#include "gait/kin.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "gait/trial.h"

enum {
    QF_PKT_ERROR = 0,
    QF_PKT_COMMAND = 1,
    QF_PKT_XML = 2,
    QF_PKT_DATA = 3,
    QF_PKT_NO_MORE_DATA = 4,
    QF_PKT_EVENT = 6
};

enum { QF_EVENT_RT_FILE_STARTED = 8, QF_EVENT_RT_FILE_STOPPED = 9 };
enum { QF_COMP_3D = 1, QF_COMP_FORCE = 4, QF_COMP_3D_RES = 9, QF_COMP_SKELETON = 18 };

/* The skeleton's segments: name, the joint at its origin (-1: none),
 * parent (index), id. */
static const struct {
    const char *name;
    int joint, parent;
    unsigned id;
} qf_seg[] = {
    { "Hips", GAIT_JOINT_PELVIS, -1, 11 },         { "LeftUpLeg", GAIT_JOINT_HIP_L, 0, 14 },
    { "LeftLeg", GAIT_JOINT_KNEE_L, 1, 17 },       { "LeftFoot", GAIT_JOINT_ANKLE_L, 2, 20 },
    { "LeftToeBase", GAIT_JOINT_TOE_L, 3, 23 },    { "RightUpLeg", GAIT_JOINT_HIP_R, 0, 26 },
    { "RightLeg", GAIT_JOINT_KNEE_R, 5, 29 },      { "RightFoot", GAIT_JOINT_ANKLE_R, 6, 32 },
    { "RightToeBase", GAIT_JOINT_TOE_R, 7, 35 },   { "Spine", -1, 0, 38 },
    { "Neck", GAIT_JOINT_NECK, 9, 41 },            { "LeftArm", GAIT_JOINT_SHOULDER_L, 10, 44 },
    { "RightArm", GAIT_JOINT_SHOULDER_R, 10, 47 },
};
#define QF_N_SEG (sizeof qf_seg / sizeof qf_seg[0])

#define QF_MAX_PACKET (1024u * 1024u)
/* Frames are generated only while less than this waits to be sent: the
 * client's reading paces "as fast as possible" and bounds our memory. */
#define QF_OUT_HIGH (256u * 1024u)
#define QF_MAX_WORDS 16
#define QF_N_COUNTED 8

typedef struct qf_buf {
    unsigned char *p;
    size_t len, cap;
    int failed; /* an allocation failed: the connection is dropped */
} qf_buf;

/* One client connection. */
typedef struct qf_conn {
    int fd;
    qf_buf in, out;
    int streaming;
    int comp_type;
    size_t next_frame;
    size_t divisor; /* StreamFrames FrequencyDivisor:n: every n-th frame */
    int force;      /* StreamFrames ... Force */
    double stream_t0;
    int gap_pending; /* the current measurement ended; the next follows at gap_end */
    double gap_end;
    int closing; /* close once out is flushed (QF_FAULT_CLOSE) */
} qf_conn;

struct qf_server {
    const gait_trial **trials;
    size_t n_trials;
    double speed, gap_s;
    int residual;
    qf_fault fault;
    size_t fault_frame;
    char skeleton[64];        /* "" when none */
    int force_lab, refuse_force;
    gait_kin_joints **joints; /* per trial, with a skeleton */

    int listen_fd;
    int wake[2]; /* qf_stop writes to wake[1]; never read, so it stays readable */
    pthread_t thread;

    /* playback, kept across connections */
    size_t cur;      /* measurement being served */
    int cur_ended;   /* its frames were all sent (or the CLOSE fault ended it) */
    int cur_started; /* counted in stats.measurements */
    int fault_done;

    qf_stats stats;
};

static double qf_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void qf_error(qf_server *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void qf_error(qf_server *s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->stats.last_error, sizeof s->stats.last_error, fmt, ap);
    va_end(ap);
}

static int qf_set_fd_flags(int fd, int nonblock)
{
    int fl = fcntl(fd, F_GETFD);
    /* the tests fork the client under test: it must not inherit our sockets */
    if (fl < 0 || fcntl(fd, F_SETFD, fl | FD_CLOEXEC) < 0)
        return -1;
    if (nonblock) {
        fl = fcntl(fd, F_GETFL);
        if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0)
            return -1;
    }
    return 0;
}

/* ---- output ---- */

static int qf_buf_reserve(qf_buf *b, size_t more)
{
    if (b->failed)
        return -1;
    if (b->cap - b->len >= more)
        return 0;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap - b->len < more)
        cap *= 2;
    unsigned char *p = realloc(b->p, cap);
    if (!p) {
        b->failed = 1;
        return -1;
    }
    b->p = p;
    b->cap = cap;
    return 0;
}

static void qf_put(qf_buf *b, const void *src, size_t n)
{
    if (qf_buf_reserve(b, n) != 0)
        return;
    memcpy(b->p + b->len, src, n);
    b->len += n;
}

/* Byte by byte so that the wire stays little endian whatever the host. */
static void qf_put_u16(qf_buf *b, uint16_t v)
{
    unsigned char x[2] = {(unsigned char)v, (unsigned char)(v >> 8)};
    qf_put(b, x, 2);
}

static void qf_put_u32(qf_buf *b, uint32_t v)
{
    unsigned char x[4];
    for (int i = 0; i < 4; i++)
        x[i] = (unsigned char)(v >> (8 * i));
    qf_put(b, x, 4);
}

static void qf_put_u64(qf_buf *b, uint64_t v)
{
    unsigned char x[8];
    for (int i = 0; i < 8; i++)
        x[i] = (unsigned char)(v >> (8 * i));
    qf_put(b, x, 8);
}

static void qf_put_f32(qf_buf *b, float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    qf_put_u32(b, u);
}

static void qf_patch_u32(qf_buf *b, size_t at, uint32_t v)
{
    if (b->failed)
        return;
    for (int i = 0; i < 4; i++)
        b->p[at + (size_t)i] = (unsigned char)(v >> (8 * i));
}

static size_t qf_packet_begin(qf_buf *b, uint32_t type)
{
    size_t at = b->len;
    qf_put_u32(b, 0);
    qf_put_u32(b, type);
    return at;
}

static void qf_packet_end(qf_buf *b, size_t at)
{
    qf_patch_u32(b, at, (uint32_t)(b->len - at));
}

/* Error, Command and XML packets: text with its terminating NUL. */
static void qf_send_text(qf_conn *c, uint32_t type, const char *text, size_t n)
{
    size_t at = qf_packet_begin(&c->out, type);
    qf_put(&c->out, text, n);
    qf_put(&c->out, "", 1);
    qf_packet_end(&c->out, at);
}

static void qf_send_command(qf_conn *c, const char *text)
{
    qf_send_text(c, QF_PKT_COMMAND, text, strlen(text));
}

static void qf_send_error(qf_server *s, qf_conn *c, const char *text)
{
    qf_error(s, "%s", text);
    qf_send_text(c, QF_PKT_ERROR, text, strlen(text));
}

static void qf_send_event(qf_conn *c, unsigned char id)
{
    size_t at = qf_packet_begin(&c->out, QF_PKT_EVENT);
    qf_put(&c->out, &id, 1);
    qf_packet_end(&c->out, at);
}

static void qf_send_no_more_data(qf_conn *c)
{
    size_t at = qf_packet_begin(&c->out, QF_PKT_NO_MORE_DATA);
    qf_packet_end(&c->out, at);
}

/* As much of the output as the socket takes now; -1 when the peer is gone. */
static int qf_flush(qf_server *s, qf_conn *c)
{
    size_t done = 0;
    while (done < c->out.len) {
        ssize_t n = send(c->fd, c->out.p + done, c->out.len - done, MSG_NOSIGNAL);
        if (n > 0) {
            done += (size_t)n;
            continue;
        }
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
            break;
        qf_error(s, "send: %s", n < 0 ? strerror(errno) : "0 bytes");
        return -1;
    }
    memmove(c->out.p, c->out.p + done, c->out.len - done);
    c->out.len -= done;
    return 0;
}

/* ---- parameters ---- */

static void qf_xml_line(qf_buf *b, int level, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static void qf_xml_line(qf_buf *b, int level, const char *fmt, ...)
{
    char line[512];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    if (n < 0)
        return;
    if (b->len > 0)
        qf_put(b, "\r\n", 2);
    for (int i = 0; i < level; i++)
        qf_put(b, "    ", 4);
    qf_put(b, line, (size_t)n < sizeof line ? (size_t)n : sizeof line - 1);
}

static void qf_xml_escape(char *dst, size_t cap, const char *src)
{
    size_t n = 0;
    for (; *src; src++) {
        const char *rep = NULL;
        switch (*src) {
        case '&':
            rep = "&amp;";
            break;
        case '<':
            rep = "&lt;";
            break;
        case '>':
            rep = "&gt;";
            break;
        case '"':
            rep = "&quot;";
            break;
        case '\'':
            rep = "&apos;";
            break;
        default:
            break;
        }
        size_t k = rep ? strlen(rep) : 1;
        if (n + k >= cap)
            break;
        if (rep)
            memcpy(dst + n, rep, k);
        else
            dst[n] = *src;
        n += k;
    }
    dst[n] = '\0';
}

/* Segment i and (nested) its children's, as QTM 1.21 on writes them. */
static void qf_xml_segment(qf_buf *x, size_t i, int level)
{
    qf_xml_line(x, level, "<Segment Name=\"%s\" ID=\"%u\">", qf_seg[i].name, qf_seg[i].id);
    qf_xml_line(x, level + 1, "<Solver>Global Optimization</Solver>");
    qf_xml_line(x, level + 1, "<DefaultTransform>");
    qf_xml_line(x, level + 2, "<Position X=\"0\" Y=\"0\" Z=\"0\"/>");
    qf_xml_line(x, level + 2, "<Rotation X=\"0\" Y=\"0\" Z=\"0\" W=\"1\"/>");
    qf_xml_line(x, level + 1, "</DefaultTransform>");
    qf_xml_line(x, level + 1, "<Endpoint/>");
    for (size_t k = 0; k < QF_N_SEG; k++)
        if (qf_seg[k].parent == (int)i)
            qf_xml_segment(x, k, level + 1);
    qf_xml_line(x, level, "</Segment>");
}

/* Plate p's frame from its corners (C3D's numbering by the plate's
 * quadrants: x along c1 - c2, y along c1 - c4, z = x cross y) as a
 * matrix whose rows are the axes, the inverse of the plate-to-lab map,
 * and the surface centre: 0, or -1 without corners. */
static int qf_plate_axes(const gait_trial *t, size_t p, double A[9], double c[3])
{
    const double *cn = gait_trial_plate_corners_const(t, p);
    double x[3], y[3], R[9];
    for (int i = 0; i < 3; i++) {
        x[i] = cn[i] - cn[3 + i];
        y[i] = cn[i] - cn[9 + i];
        c[i] = 0.25 * (cn[i] + cn[3 + i] + cn[6 + i] + cn[9 + i]);
    }
    double nx = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    double ny = sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
    if (!(nx > 0) || !(ny > 0) || !isfinite(nx + ny + c[0] + c[1] + c[2]))
        return -1;
    double z[3] = { x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0] };
    double nz = sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
    /* R's columns the axes; A = R^-1 (measured corners: not orthogonal) */
    for (int i = 0; i < 3; i++) {
        R[3 * i] = x[i] / nx;
        R[3 * i + 1] = y[i] / ny;
        R[3 * i + 2] = z[i] / nz;
    }
    double d = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
               R[2] * (R[3] * R[7] - R[4] * R[6]);
    if (!(fabs(d) > 1e-9))
        return -1;
    A[0] = (R[4] * R[8] - R[5] * R[7]) / d;
    A[1] = (R[2] * R[7] - R[1] * R[8]) / d;
    A[2] = (R[1] * R[5] - R[2] * R[4]) / d;
    A[3] = (R[5] * R[6] - R[3] * R[8]) / d;
    A[4] = (R[0] * R[8] - R[2] * R[6]) / d;
    A[5] = (R[2] * R[3] - R[0] * R[5]) / d;
    A[6] = (R[3] * R[7] - R[4] * R[6]) / d;
    A[7] = (R[1] * R[6] - R[0] * R[7]) / d;
    A[8] = (R[0] * R[4] - R[1] * R[3]) / d;
    return 0;
}

static void qf_send_parameters(qf_server *s, qf_conn *c, int general, int three_d, int skeleton,
                               int force)
{
    /* between measurements the client asks for what it is about to get */
    size_t m = s->cur_ended && s->cur + 1 < s->n_trials ? s->cur + 1 : s->cur;
    const gait_trial *t = s->trials[m];
    double rate = gait_trial_rate(t);
    qf_buf x = {0};
    qf_xml_line(&x, 0, "<QTM_Parameters_Ver_1.24>");
    if (general) {
        char freq[64];
        if (rate == floor(rate) && rate < 1e9)
            snprintf(freq, sizeof freq, "%lld", (long long)rate);
        else
            snprintf(freq, sizeof freq, "%.9g", rate);
        qf_xml_line(&x, 1, "<General>");
        qf_xml_line(&x, 2, "<Frequency>%s</Frequency>", freq);
        qf_xml_line(&x, 2, "<Capture_Time>%.3f</Capture_Time>",
                    (double)gait_trial_n_frames(t) / rate);
        /* more than the two fields a client needs, nested like QTM's, so
         * that a parser picking by position or depth gets caught */
        qf_xml_line(&x, 2, "<Start_On_External_Trigger>False</Start_On_External_Trigger>");
        qf_xml_line(&x, 2, "<External_Time_Base>");
        qf_xml_line(&x, 3, "<Enabled>False</Enabled>");
        qf_xml_line(&x, 3, "<Frequency_Multiplier>1</Frequency_Multiplier>");
        qf_xml_line(&x, 2, "</External_Time_Base>");
        qf_xml_line(&x, 2, "<Processing_Actions>");
        qf_xml_line(&x, 3, "<Tracking>3D</Tracking>");
        qf_xml_line(&x, 3, "<TwinSystemMerge>False</TwinSystemMerge>");
        qf_xml_line(&x, 2, "</Processing_Actions>");
        qf_xml_line(&x, 1, "</General>");
    }
    if (three_d) {
        int sign = 1;
        int axis = gait_trial_up_axis(t, &sign);
        if (axis < 0 || axis > 2) {
            axis = 2; /* QTM's default lab frame */
            sign = 1;
        }
        size_t np = gait_trial_n_points(t);
        qf_xml_line(&x, 1, "<The_3D>");
        qf_xml_line(&x, 2, "<AxisUpwards>%c%c</AxisUpwards>", sign < 0 ? '-' : '+', "XYZ"[axis]);
        qf_xml_line(&x, 2, "<CalibrationTime>2026-12-24 10:00:00</CalibrationTime>");
        qf_xml_line(&x, 2, "<Labels>%zu</Labels>", np);
        for (size_t i = 0; i < np; i++) {
            const char *l = gait_trial_label(t, i);
            char esc[6 * GAIT_LABEL_MAX + 1];
            qf_xml_escape(esc, sizeof esc, l ? l : "");
            qf_xml_line(&x, 2, "<Label>");
            qf_xml_line(&x, 3, "<Name>%s</Name>", esc);
            qf_xml_line(&x, 3, "<RGBColor>65280</RGBColor>");
            qf_xml_line(&x, 3, "<Trajectory_Type>Measured</Trajectory_Type>");
            qf_xml_line(&x, 2, "</Label>");
        }
        qf_xml_line(&x, 1, "</The_3D>");
    }
    if (skeleton) {
        qf_xml_line(&x, 1, "<Skeletons>");
        if (s->skeleton[0]) {
            char esc[6 * 64 + 1];
            qf_xml_escape(esc, sizeof esc, s->skeleton);
            qf_xml_line(&x, 2, "<Skeleton Name=\"%s\">", esc);
            qf_xml_line(&x, 3, "<Solver>Global Optimization</Solver>");
            qf_xml_line(&x, 3, "<Scale>1.000000</Scale>");
            qf_xml_line(&x, 3, "<Segments>");
            qf_xml_segment(&x, 0, 4);
            qf_xml_line(&x, 3, "</Segments>");
            qf_xml_line(&x, 2, "</Skeleton>");
        }
        qf_xml_line(&x, 1, "</Skeletons>");
    }
    if (force) {
        qf_xml_line(&x, 1, "<Force>");
        qf_xml_line(&x, 2, "<Unit_Length>mm</Unit_Length>");
        qf_xml_line(&x, 2, "<Unit_Force>N</Unit_Force>");
        for (size_t p = 0; p < gait_trial_n_plates(t); p++) {
            const double *cn = gait_trial_plate_corners_const(t, p);
            double A[9], ctr[3];
            int have = qf_plate_axes(t, p, A, ctr) == 0;
            qf_xml_line(&x, 2, "<Plate>");
            qf_xml_line(&x, 3, "<Plate_ID>%zu</Plate_ID>", p + 1);
            qf_xml_line(&x, 3, "<Analog_Device_ID>1</Analog_Device_ID>");
            qf_xml_line(&x, 3, "<Frequency>%.9g</Frequency>", gait_trial_plate_rate(t));
            qf_xml_line(&x, 3, "<Type>AMTI</Type>");
            qf_xml_line(&x, 3, "<Name>Force-plate %zu</Name>", p + 1);
            if (have) {
                double L = 0, W = 0;
                for (int i = 0; i < 3; i++) {
                    L += (cn[i] - cn[3 + i]) * (cn[i] - cn[3 + i]);
                    W += (cn[i] - cn[9 + i]) * (cn[i] - cn[9 + i]);
                }
                qf_xml_line(&x, 3, "<Length>%.3f</Length>", 1e3 * sqrt(L));
                qf_xml_line(&x, 3, "<Width>%.3f</Width>", 1e3 * sqrt(W));
                qf_xml_line(&x, 3, "<Location>");
                for (int q = 0; q < 4; q++) {
                    qf_xml_line(&x, 4, "<Corner%d>", q + 1);
                    for (int a = 0; a < 3; a++)
                        qf_xml_line(&x, 5, "<%c>%.4f</%c>", 'X' + a, 1e3 * cn[3 * q + a], 'X' + a);
                    qf_xml_line(&x, 4, "</Corner%d>", q + 1);
                }
                qf_xml_line(&x, 3, "</Location>");
                qf_xml_line(&x, 3, "<Origin><X>0.00</X><Y>0.00</Y><Z>-40.00</Z></Origin>");
            }
            qf_xml_line(&x, 2, "</Plate>");
        }
        qf_xml_line(&x, 1, "</Force>");
    }
    qf_xml_line(&x, 0, "</QTM_Parameters_Ver_1.24>");
    if (x.failed)
        c->out.failed = 1;
    else
        qf_send_text(c, QF_PKT_XML, (const char *)x.p, x.len);
    free(x.p);
}

/* ---- frames ---- */

static void qf_put_marker(qf_buf *b, const double *xyz, int missing, int residual)
{
    if (!xyz || !isfinite(xyz[0]) || !isfinite(xyz[1]) || !isfinite(xyz[2]))
        missing = 1;
    for (int k = 0; k < 3; k++)
        qf_put_f32(b, missing ? (float)NAN : (float)(xyz[k] * 1000.0));
    if (residual)
        qf_put_f32(b, missing ? (float)NAN : 0.5f);
}

/* A Data packet of frame f begun: i64 timestamp (us; an hour per
 * measurement apart, so that they never repeat), u32 frame number, one
 * component; its offset, for qf_packet_end. */
static size_t qf_frame_begin(qf_server *s, qf_buf *b, const gait_trial *t, size_t f,
                             uint32_t components)
{
    size_t at = qf_packet_begin(b, QF_PKT_DATA);
    int64_t ts = llround((double)f / gait_trial_rate(t) * 1e6) + 3600000000LL * (int64_t)s->cur;
    qf_put_u64(b, (uint64_t)ts);
    qf_put_u32(b, (uint32_t)(f + 1));
    qf_put_u32(b, components);
    return at;
}

/* The Force component of frame f: per plate u32 id, u32 count, u32 the
 * first's number, then per sample f32 F x y z (the force on the plate),
 * M x y z (0), the application point x y z (mm); in the plate's frame
 * (from its surface centre), or with force_lab the lab's. */
static void qf_put_force(qf_server *s, qf_buf *b, const gait_trial *t, size_t f)
{
    size_t np = gait_trial_n_plates(t), ns = gait_trial_plate_samples(t);
    double spf = gait_trial_plate_rate(t) / gait_trial_rate(t);
    size_t k0 = (size_t)ceil((double)f * spf - 1e-9), k1 = (size_t)ceil((double)(f + 1) * spf - 1e-9);
    k0 = k0 > ns ? ns : k0;
    k1 = k1 > ns ? ns : k1;
    size_t at = b->len;
    qf_put_u32(b, 0);
    qf_put_u32(b, QF_COMP_FORCE);
    qf_put_u32(b, (uint32_t)np);
    for (size_t p = 0; p < np; p++) {
        double A[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 }, c[3] = { 0, 0, 0 };
        int local = !s->force_lab && qf_plate_axes(t, p, A, c) == 0;
        const gait_force_sample *fs = gait_trial_plate_const(t, p);
        qf_put_u32(b, (uint32_t)(p + 1));
        qf_put_u32(b, (uint32_t)(k1 - k0));
        qf_put_u32(b, (uint32_t)k0);
        for (size_t k = k0; k < k1; k++) {
            double F[3], P[3];
            for (int i = 0; i < 3; i++) {
                F[i] = -fs[k].force[i];
                P[i] = fs[k].cop[i] - (local ? c[i] : 0.0);
            }
            for (int i = 0; i < 3; i++)
                qf_put_f32(b, (float)(local ? A[3 * i] * F[0] + A[3 * i + 1] * F[1] + A[3 * i + 2] * F[2]
                                            : F[i]));
            for (int i = 0; i < 3; i++)
                qf_put_f32(b, 0.0f);
            for (int i = 0; i < 3; i++)
                qf_put_f32(b, (float)(1e3 * (local ? A[3 * i] * P[0] + A[3 * i + 1] * P[1] + A[3 * i + 2] * P[2]
                                                   : P[i])));
        }
    }
    qf_patch_u32(b, at, (uint32_t)(b->len - at));
}

static void qf_send_frame(qf_server *s, qf_conn *c, size_t f, qf_fault fault)
{
    const gait_trial *t = s->trials[s->cur];
    qf_buf *b = &c->out;
    int force = c->force && gait_trial_n_plates(t) > 0;
    size_t at = qf_frame_begin(s, b, t, f, force ? 2u : 1u);
    if (c->comp_type == QF_COMP_SKELETON) {
        /* one skeleton; per segment u32 id, f32 x y z (mm), f32 qx qy qz qw */
        gait_kin_frame kf;
        gait_kin_joints_frame(s->joints[s->cur], f, &kf);
        qf_put_u32(b, fault == QF_FAULT_COMPONENT_SIZE ? 1000000u
                                                       : (uint32_t)(8 + 4 + 4 + 32 * QF_N_SEG));
        qf_put_u32(b, QF_COMP_SKELETON);
        qf_put_u32(b, 1);
        qf_put_u32(b, (uint32_t)QF_N_SEG);
        for (size_t i = 0; i < QF_N_SEG; i++) {
            double p[3] = { NAN, NAN, NAN };
            int j = qf_seg[i].joint;
            if (j >= 0 && (kf.valid & (1u << j)))
                memcpy(p, kf.xyz[j], sizeof p);
            else if (j < 0 && (kf.valid & (1u << GAIT_JOINT_PELVIS)) &&
                     (kf.valid & (1u << GAIT_JOINT_NECK)))
                for (int a = 0; a < 3; a++)
                    p[a] = 0.5 * (kf.xyz[GAIT_JOINT_PELVIS][a] + kf.xyz[GAIT_JOINT_NECK][a]);
            qf_put_u32(b, qf_seg[i].id);
            qf_put_marker(b, p, fault == QF_FAULT_NAN_FRAME, 0);
            qf_put_f32(b, 0.0f);
            qf_put_f32(b, 0.0f);
            qf_put_f32(b, 0.0f);
            qf_put_f32(b, 1.0f);
        }
    } else {
        size_t np = gait_trial_n_points(t);
        size_t nm = fault == QF_FAULT_MARKER_COUNT && np > 0 ? np - 1 : np;
        int residual = c->comp_type == QF_COMP_3D_RES;
        size_t comp_size = 16 + nm * (residual ? 16u : 12u);
        qf_put_u32(b, fault == QF_FAULT_COMPONENT_SIZE ? 1000000u : (uint32_t)comp_size);
        qf_put_u32(b, (uint32_t)c->comp_type);
        qf_put_u32(b, (uint32_t)nm);
        qf_put_u16(b, 0);
        qf_put_u16(b, 0);
        for (size_t i = 0; i < nm; i++)
            qf_put_marker(b, gait_trial_point(t, f, i), fault == QF_FAULT_NAN_FRAME, residual);
    }
    if (force)
        qf_put_force(s, b, t, f);
    qf_packet_end(b, at);
    if (s->cur < QF_N_COUNTED)
        s->stats.frames_sent[s->cur]++;
}

static void qf_end_measurement(qf_server *s, qf_conn *c)
{
    c->streaming = 0;
    s->cur_ended = 1;
    c->gap_pending = s->cur + 1 < s->n_trials;
    c->gap_end = qf_now() + s->gap_s;
}

/* The frames due by now, as long as the output buffer has room. */
static void qf_stream(qf_server *s, qf_conn *c, double now)
{
    const gait_trial *t = s->trials[s->cur];
    size_t n = gait_trial_n_frames(t);
    double fps = gait_trial_rate(t) * s->speed;
    while (c->streaming && c->out.len < QF_OUT_HIGH) {
        size_t f = c->next_frame;
        if (f >= n) {
            qf_send_no_more_data(c);
            qf_send_event(c, QF_EVENT_RT_FILE_STOPPED);
            qf_end_measurement(s, c);
            break;
        }
        if (s->speed > 0 && now < c->stream_t0 + (double)f / fps)
            break;
        qf_fault fault = QF_FAULT_NONE;
        if (s->cur == 0 && !s->fault_done && f == s->fault_frame && s->fault != QF_FAULT_NONE) {
            fault = s->fault;
            s->fault_done = 1;
        }
        if (fault == QF_FAULT_CLOSE) {
            qf_error(s, "fault: closing the connection at frame %zu", f);
            qf_end_measurement(s, c);
            c->gap_pending = 0;
            c->closing = 1;
            break;
        }
        qf_send_frame(s, c, f, fault);
        c->next_frame = f + (c->divisor ? c->divisor : 1);
    }
}

/* ---- commands ---- */

static int qf_is_version(const char *v)
{
    const char *p = v;
    if (!isdigit((unsigned char)*p))
        return 0;
    while (isdigit((unsigned char)*p))
        p++;
    if (*p++ != '.' || !isdigit((unsigned char)*p))
        return 0;
    while (isdigit((unsigned char)*p))
        p++;
    return *p == '\0';
}

static int qf_is_frequency(const char *w)
{
    if (strncasecmp(w, "Frequency:", 10) != 0 || !w[10])
        return 0;
    for (const char *p = w + 10; *p; p++)
        if (!isdigit((unsigned char)*p))
            return 0;
    return 1;
}

/* FrequencyDivisor:n (n >= 1): its n, else 0 */
static size_t qf_divisor(const char *w)
{
    if (strncasecmp(w, "FrequencyDivisor:", 17) != 0 || !w[17])
        return 0;
    size_t d = 0;
    for (const char *p = w + 17; *p; p++) {
        if (!isdigit((unsigned char)*p) || d > 100000)
            return 0;
        d = 10 * d + (size_t)(*p - '0');
    }
    return d;
}

static void qf_stream_frames(qf_server *s, qf_conn *c, char **w, int n)
{
    if (n == 2 && strcasecmp(w[1], "Stop") == 0) {
        c->streaming = 0;
        return;
    }
    int rate_words = 0, want_3d = 0, want_res = 0, want_skel = 0, want_force = 0;
    size_t divisor = 1;
    for (int i = 1; i < n; i++) {
        if (strcasecmp(w[i], "AllFrames") == 0 || qf_is_frequency(w[i]))
            rate_words++;
        else if (qf_divisor(w[i]))
            rate_words++, divisor = qf_divisor(w[i]);
        else if (strcasecmp(w[i], "3D") == 0)
            want_3d = 1;
        else if (strcasecmp(w[i], "3DRes") == 0)
            want_res = 1;
        else if (strcasecmp(w[i], "Force") == 0)
            want_force = 1;
        else if ((strcasecmp(w[i], "Skeleton") == 0 || strcasecmp(w[i], "Skeleton:global") == 0) &&
                 s->skeleton[0])
            want_skel = 1;
        else
            rate_words = 99;
    }
    if (rate_words != 1 || want_3d + want_res + want_skel != 1) {
        qf_send_error(s, c, "Parse error");
        return;
    }
    s->stats.stream_requests++;
    if (s->cur_ended) {
        /* nothing plays between measurements or after the last one */
        qf_send_no_more_data(c);
        return;
    }
    if (!s->cur_started) {
        s->cur_started = 1;
        s->stats.measurements++;
    }
    c->comp_type = want_skel                 ? QF_COMP_SKELETON
                   : want_res || s->residual ? QF_COMP_3D_RES
                                             : QF_COMP_3D;
    c->streaming = 1;
    c->force = want_force;
    c->next_frame = 0;
    c->divisor = divisor;
    c->stream_t0 = qf_now();
}

static void qf_command(qf_server *s, qf_conn *c, char *text)
{
    char *w[QF_MAX_WORDS];
    int n = 0;
    for (char *p = text; *p;) {
        while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')
            *p++ = '\0';
        if (!*p)
            break;
        if (n == QF_MAX_WORDS) {
            n = 0; /* longer than any command we know */
            break;
        }
        w[n++] = p;
        while (*p && *p != ' ' && *p != '\t' && *p != '\r' && *p != '\n')
            p++;
    }
    if (n == 2 && strcasecmp(w[0], "Version") == 0 && qf_is_version(w[1])) {
        char reply[64];
        snprintf(reply, sizeof reply, "Version set to %s", w[1]);
        qf_send_command(c, reply);
        return;
    }
    if (n >= 2 && strcasecmp(w[0], "GetParameters") == 0) {
        int general = 0, three_d = 0, skeleton = 0, force = 0, ok = 1;
        for (int i = 1; i < n; i++) {
            if (strcasecmp(w[i], "General") == 0)
                general = 1;
            else if (strcasecmp(w[i], "3D") == 0)
                three_d = 1;
            else if (strcasecmp(w[i], "Skeleton") == 0 || strcasecmp(w[i], "Skeleton:global") == 0)
                skeleton = 1;
            else if (strcasecmp(w[i], "Force") == 0)
                force = 1, ok = ok && !s->refuse_force;
            else if (strcasecmp(w[i], "All") == 0)
                general = three_d = skeleton = force = 1;
            else
                ok = 0;
        }
        if (ok) {
            s->stats.param_requests++;
            qf_send_parameters(s, c, general, three_d, skeleton, force);
            return;
        }
    }
    if (n >= 2 && strcasecmp(w[0], "StreamFrames") == 0) {
        qf_stream_frames(s, c, w, n);
        return;
    }
    qf_send_error(s, c, "Parse error");
}

static uint32_t qf_get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* Every complete packet in c->in; -1 to drop the client. */
static int qf_read_packets(qf_server *s, qf_conn *c)
{
    size_t off = 0;
    while (c->in.len - off >= 8) {
        const unsigned char *h = c->in.p + off;
        uint32_t size = qf_get_u32(h);
        uint32_t type = qf_get_u32(h + 4);
        if (size < 8 || size > QF_MAX_PACKET) {
            qf_error(s, "client packet of size %u: closing", (unsigned)size);
            return -1;
        }
        if (c->in.len - off < size)
            break;
        if (type == QF_PKT_COMMAND) {
            s->stats.commands++;
            /* the body's NUL may be missing; the command ends at either */
            size_t len = size - 8;
            char *text = malloc(len + 1);
            if (!text) {
                qf_error(s, "out of memory");
                return -1;
            }
            memcpy(text, h + 8, len);
            text[len] = '\0';
            qf_command(s, c, text);
            free(text);
        } else {
            qf_send_error(s, c, "Parse error");
        }
        off += size;
        if (c->closing)
            break;
    }
    memmove(c->in.p, c->in.p + off, c->in.len - off);
    c->in.len -= off;
    return 0;
}

/* What the socket has; -1 when the client has gone (or must go). */
static int qf_receive(qf_server *s, qf_conn *c)
{
    for (;;) {
        if (qf_buf_reserve(&c->in, 65536) != 0) {
            qf_error(s, "out of memory");
            return -1;
        }
        ssize_t n = recv(c->fd, c->in.p + c->in.len, c->in.cap - c->in.len, 0);
        if (n > 0) {
            c->in.len += (size_t)n;
            if (c->closing) {
                c->in.len = 0;
                continue;
            }
            if (qf_read_packets(s, c) != 0)
                return -1;
            continue;
        }
        if (n == 0)
            return -1;
        if (errno == EINTR)
            continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK)
            return 0;
        qf_error(s, "recv: %s", strerror(errno));
        return -1;
    }
}

/* ---- connection and thread ---- */

static int qf_ms_until(double t, double now)
{
    if (t <= now)
        return 0;
    double ms = ceil((t - now) * 1000.0);
    return ms > 1000 ? 1000 : (int)ms;
}

/* Serve one client until it goes, the CLOSE fault, or qf_stop (1). */
static int qf_serve(qf_server *s, int fd)
{
    qf_conn c = {.fd = fd};
    int stopped = 0;
    if (s->cur_ended && s->cur + 1 < s->n_trials) {
        /* the previous client left between measurements */
        s->cur++;
        s->cur_ended = 0;
        s->cur_started = 0;
    }
    qf_send_command(&c, "QTM RT Interface connected");
    for (;;) {
        double now = qf_now();
        if (c.gap_pending && now >= c.gap_end) {
            c.gap_pending = 0;
            s->cur++;
            s->cur_ended = 0;
            s->cur_started = 0;
            qf_send_event(&c, QF_EVENT_RT_FILE_STARTED);
        }
        if (c.streaming)
            qf_stream(s, &c, now);
        if (c.out.failed) {
            qf_error(s, "out of memory");
            break;
        }
        if (c.out.len > 0 && qf_flush(s, &c) != 0)
            break;
        if (c.closing && c.out.len == 0)
            break;

        int timeout = -1;
        if (c.streaming && c.out.len < QF_OUT_HIGH) {
            const gait_trial *t = s->trials[s->cur];
            size_t f = c.next_frame;
            if (s->speed <= 0 || f >= gait_trial_n_frames(t))
                timeout = 0;
            else
                timeout =
                    qf_ms_until(c.stream_t0 + (double)f / (gait_trial_rate(t) * s->speed), now);
        } else if (c.gap_pending) {
            timeout = qf_ms_until(c.gap_end, now);
        }
        struct pollfd p[2] = {
            {.fd = s->wake[0], .events = POLLIN},
            {.fd = fd, .events = (short)(POLLIN | (c.out.len > 0 ? POLLOUT : 0))},
        };
        int r = poll(p, 2, timeout);
        if (r < 0 && errno != EINTR) {
            qf_error(s, "poll: %s", strerror(errno));
            break;
        }
        if (r <= 0)
            continue;
        if (p[0].revents) {
            stopped = 1;
            break;
        }
        if ((p[1].revents & (POLLIN | POLLHUP | POLLERR)) && qf_receive(s, &c) != 0)
            break;
    }
    if (c.closing) {
        /* unread input would make close() reset the connection and could
         * cost the client the frames it has not read yet */
        shutdown(fd, SHUT_WR);
        char sink[4096];
        while (recv(fd, sink, sizeof sink, 0) > 0)
            ;
    }
    close(fd);
    free(c.in.p);
    free(c.out.p);
    return stopped;
}

static void *qf_thread(void *arg)
{
    qf_server *s = arg;
    for (;;) {
        struct pollfd p[2] = {
            {.fd = s->wake[0], .events = POLLIN},
            {.fd = s->listen_fd, .events = POLLIN},
        };
        if (poll(p, 2, -1) < 0) {
            if (errno == EINTR)
                continue;
            qf_error(s, "poll: %s", strerror(errno));
            break;
        }
        if (p[0].revents)
            break;
        if (!p[1].revents)
            continue;
        int fd = accept(s->listen_fd, NULL, NULL);
        if (fd < 0) {
            if (errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK && errno != ECONNABORTED)
                qf_error(s, "accept: %s", strerror(errno));
            continue;
        }
        if (qf_set_fd_flags(fd, 1) != 0) {
            qf_error(s, "fcntl: %s", strerror(errno));
            close(fd);
            continue;
        }
        if (qf_serve(s, fd))
            break;
    }
    return NULL;
}

static void qf_free(qf_server *s)
{
    if (s->listen_fd >= 0)
        close(s->listen_fd);
    if (s->wake[0] >= 0)
        close(s->wake[0]);
    if (s->wake[1] >= 0)
        close(s->wake[1]);
    if (s->joints)
        for (size_t i = 0; i < s->n_trials; i++)
            gait_kin_joints_free(s->joints[i]);
    free(s->joints);
    free(s->trials);
    free(s);
}

int qf_start(qf_server **out, const qf_options *o, int *port)
{
    if (!out || !o || !o->trials || o->n_trials == 0)
        return -1;
    *out = NULL;
    for (size_t i = 0; i < o->n_trials; i++) {
        double rate = o->trials[i] ? gait_trial_rate(o->trials[i]) : 0;
        if (!(rate > 0) || !isfinite(rate))
            return -1;
    }
    qf_server *s = calloc(1, sizeof *s);
    if (!s)
        return -1;
    s->listen_fd = s->wake[0] = s->wake[1] = -1;
    s->trials = malloc(o->n_trials * sizeof *s->trials);
    if (!s->trials) {
        qf_free(s);
        return -1;
    }
    memcpy(s->trials, o->trials, o->n_trials * sizeof *s->trials);
    s->n_trials = o->n_trials;
    s->speed = o->speed;
    s->gap_s = o->gap_s == 0 ? 0.5 : o->gap_s < 0 ? 0 : o->gap_s;
    s->residual = o->residual;
    s->fault = o->fault;
    s->fault_frame = o->fault_frame;
    s->force_lab = o->force_lab;
    s->refuse_force = o->refuse_force;
    if (o->skeleton) {
        /* the joint centres the segments sit at, as the batch computes them */
        snprintf(s->skeleton, sizeof s->skeleton, "%s", o->skeleton);
        s->joints = calloc(o->n_trials, sizeof *s->joints);
        if (!s->joints) {
            qf_free(s);
            return -1;
        }
        for (size_t i = 0; i < o->n_trials; i++) {
            gait_error e;
            if (gait_kin_joints_from_trial(o->trials[i], NULL, &s->joints[i], &e) != 0) {
                qf_free(s);
                return -1;
            }
        }
    }

    if (pipe(s->wake) != 0 || qf_set_fd_flags(s->wake[0], 1) != 0 ||
        qf_set_fd_flags(s->wake[1], 1) != 0) {
        qf_free(s);
        return -1;
    }
    s->listen_fd = socket(AF_INET, SOCK_STREAM, 0);
    struct sockaddr_in a = {0};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    socklen_t alen = sizeof a;
    if (s->listen_fd < 0 || qf_set_fd_flags(s->listen_fd, 1) != 0 ||
        bind(s->listen_fd, (struct sockaddr *)&a, sizeof a) != 0 || listen(s->listen_fd, 4) != 0 ||
        getsockname(s->listen_fd, (struct sockaddr *)&a, &alen) != 0) {
        qf_free(s);
        return -1;
    }
    if (pthread_create(&s->thread, NULL, qf_thread, s) != 0) {
        qf_free(s);
        return -1;
    }
    if (port)
        *port = ntohs(a.sin_port);
    *out = s;
    return 0;
}

void qf_stop(qf_server *s, qf_stats *stats)
{
    if (!s)
        return;
    ssize_t n;
    do
        n = write(s->wake[1], "x", 1);
    while (n < 0 && errno == EINTR);
    pthread_join(s->thread, NULL);
    if (stats)
        *stats = s->stats;
    qf_free(s);
}
