/* Qualisys Track Manager's real-time protocol (QTM RT, version 1.x), the
 * client side that `gait bridge --qtm` needs: a TCP connection to QTM's
 * little-endian port, its commands, the parameters of a measurement (rate,
 * vertical, the labels of the 3D markers, from QTM's XML) and the labelled
 * 3D markers of each data packet.
 *
 * A packet is u32 size (the whole packet, this header included), u32 type,
 * then the body; integers little endian on the port used here (22223 by
 * default; 22222 is QTM's legacy port, 22224 its big-endian one). The
 * parsers are pure functions over a packet's bytes (fuzzed:
 * tests/fuzz/fuzz_qtm.c); the connection holds one receive buffer, sized at
 * connect and grown only for a larger packet than any before (at most
 * QRT_PACKET_MAX). */
#ifndef GAIT_CLIENT_QTMRT_H
#define GAIT_CLIENT_QTMRT_H

#include <stddef.h>
#include <stdint.h>

#include "bridgein.h"

#define QRT_PORT 22223                 /* QTM's little-endian port */
#define QRT_VERSION "1.24"             /* the protocol version asked for */
#define QRT_PACKET_MAX (16u << 20)     /* bytes: a packet claiming more ends the connection */

typedef enum qrt_type {
    QRT_ERROR = 0,   /* body: the server's message */
    QRT_COMMAND = 1, /* body: a command's answer, NUL-terminated */
    QRT_XML = 2,     /* body: parameters, NUL-terminated */
    QRT_DATA = 3,    /* body: one frame's components */
    QRT_NO_MORE_DATA = 4,
    QRT_C3D_FILE = 5,
    QRT_EVENT = 6, /* body: one byte, the event */
    QRT_DISCOVER = 7,
    QRT_QTM_FILE = 8,
    QRT_NONE = 9
} qrt_type;

/* QTM's events (an Event packet's byte) that end or begin a measurement. */
enum {
    QRT_EV_CONNECTED = 1,
    QRT_EV_CONNECTION_CLOSED = 2,
    QRT_EV_CAPTURE_STARTED = 3,
    QRT_EV_CAPTURE_STOPPED = 4,
    QRT_EV_RT_FILE_STARTED = 8,
    QRT_EV_RT_FILE_STOPPED = 9,
    QRT_EV_CAMERA_SETTINGS_CHANGED = 11,
    QRT_EV_QTM_SHUTTING_DOWN = 12
};

#define QRT_SKELETONS_MAX 16 /* skeletons of a measurement (subjects) */
#define QRT_SEGMENTS_MAX 64  /* segments of a skeleton */

/* A skeleton of QTM's solver (its own, or a markerless system's such as
 * Theia3D): its segments' names and ids; a segment's position in the data
 * (Skeleton:global) is its origin, the joint with its parent. */
typedef struct qrt_skeleton {
    char name[GB_LABEL_MAX];
    int n_segments;
    uint32_t id[QRT_SEGMENTS_MAX];
    char segment[QRT_SEGMENTS_MAX][GB_LABEL_MAX];
} qrt_skeleton;

/* What GetParameters asks for, and parsing requires (QRT_WANT_FORCE:
 * asked for, not required: a lab without plates has none). */
enum { QRT_WANT_3D = 1, QRT_WANT_SKELETON = 2, QRT_WANT_FORCE = 4 };

#define QRT_PLATES_MAX GB_PLATES /* force plates taken (a gait/v1 Frame's PLATES_MAX) */

/* A force plate of QTM's Force settings. */
typedef struct qrt_plate {
    uint32_t id;             /* Plate_ID (Force_Plate_Index before 1.8): the data's Force Plate ID */
    char name[GB_LABEL_MAX]; /* Name ("#n" when none) */
    double rate_hz;          /* Frequency */
    /* Location/Corner1..4 X Y Z, metres, the lab frame, numbered by the
     * quadrants of the plate's x-y plane (gait_plate_frame); NaN when
     * QTM sent none */
    double corners[12];
} qrt_plate;

/* A measurement's parameters, from GetParameters General 3D [Skeleton]. */
typedef struct qrt_params {
    double rate_hz;   /* General/Frequency; NaN when absent */
    int up_axis;      /* The_3D/AxisUpwards: 0, 1, 2 for X, Y, Z; -1 when absent */
    int up_sign;      /* +1 or -1 */
    int n_labels;     /* The_3D's Label elements, in the order of the data's markers */
    char label[GB_MARKERS_MAX][GB_LABEL_MAX];
    int n_skeletons;  /* Skeletons/Skeleton elements */
    qrt_skeleton skeleton[QRT_SKELETONS_MAX];
    int n_plates;     /* Force/Plate elements, the first QRT_PLATES_MAX */
    int plates_total; /* Force/Plate elements (beyond QRT_PLATES_MAX: not taken) */
    double force_m;   /* metres per Force/Unit_Length (the data's application points) */
    qrt_plate plate[QRT_PLATES_MAX];
} qrt_params;

/* One data packet's labelled markers. */
typedef struct qrt_frame {
    int64_t timestamp_us; /* QTM's capture time, microseconds */
    uint32_t number;      /* QTM's frame number */
    int n_markers;
    double xyz[GB_MARKERS_MAX][3]; /* metres (QTM sends millimetres); NaN where missing */
} qrt_frame;

/* The parameters' XML (an XML packet's body, n bytes, NUL or not) into p:
 * 0, or -1 with the reason in msg (not XML, no The_3D with QRT_WANT_3D in
 * want, no Skeletons with QRT_WANT_SKELETON, a label or name too long,
 * more than GB_MARKERS_MAX labels, QRT_SKELETONS_MAX skeletons or
 * QRT_SEGMENTS_MAX segments, a Labels count that the Label elements
 * contradict, a segment without its id or with another's, a frequency out
 * of (0, 100 kHz], a plate without its id or with another's, or a rate out
 * of (0, 100 kHz], a Unit_Length none of mm, cm, m, a Unit_Force not N). Skeletons in either of QTM's layouts: segments nested
 * in their parents under Segments (protocol 1.21 on), or listed in the
 * Skeleton with their Parent_ID (1.20 and before). p untouched on
 * failure. */
int qrt_parse_params(const char *xml, size_t n, int want, qrt_params *p, char *msg, size_t cap);

/* A data packet's body (after the 8-byte header) into f: the 3D component
 * (labelled, with or without residuals) whose marker count must be
 * n_labels. 0; 1 when the packet holds no labelled 3D component; -1 with
 * the reason in msg (a component that overruns the packet, a marker count
 * other than n_labels: the labels have changed). f unspecified unless 0. */
int qrt_parse_data(const uint8_t *body, size_t n, int n_labels, qrt_frame *f, char *msg,
                   size_t cap);

/* A data packet's body into f: the skeleton component's skeleton number
 * which (0-based, in the parameters' order), its segments' positions in
 * the order of sk's segments (metres; NaN for a segment the packet lacks
 * or does not solve), f->n_markers = sk->n_segments. 0; 1 when the packet
 * holds no skeleton component; -1 with the reason (the component overruns
 * the packet, no skeleton number which, a segment id sk does not list:
 * the skeletons have changed). */
int qrt_parse_skeleton(const uint8_t *body, size_t n, int which, const qrt_skeleton *sk,
                       qrt_frame *f, char *msg, size_t cap);

#define QRT_FORCE_SAMPLES_MAX 256 /* a plate's samples taken from one packet (the latest) */

/* One data packet's force samples per plate of the parameters (by index):
 * a plate's n samples numbered first, first + 1, ... (QTM's Force Number,
 * counting at the plate's rate), each F x y z (N) and the force's
 * application point x y z (metres), in the frame QTM sends them in (its
 * plate's, or the lab's: QTM's Force data setting), the force as QTM
 * gives it (the force on the plate, QTM's documents say). The moments are
 * not taken. */
typedef struct qrt_force {
    struct {
        int n;
        uint32_t first;
        float v[QRT_FORCE_SAMPLES_MAX][6];
    } plate[QRT_PLATES_MAX];
} qrt_force;

/* A data packet's body into f: its Force component (type 4), a plate of
 * p by its id (a plate not in p skipped), NaN values kept. 0; 1 when the
 * packet holds no Force component; -1 with the reason (the component
 * overruns the packet). A plate with more than QRT_FORCE_SAMPLES_MAX
 * samples keeps its latest. f unspecified unless 0. */
int qrt_parse_force(const uint8_t *body, size_t n, const qrt_params *p, qrt_force *f, char *msg,
                    size_t cap);

typedef struct qrt_conn {
    int fd;
    uint8_t *buf; /* the last packet received */
    size_t cap, have, used;
} qrt_conn;

/* host[:port] (port QRT_PORT when absent; [v6]:port) into host and port:
 * 0 or -1 with the reason. */
int qrt_parse_address(const char *s, char *host, size_t host_cap, int *port, char *msg,
                      size_t cap);
/* Connect within timeout_s and read QTM's greeting; then set the protocol
 * version (QRT_VERSION). 0 or -1 with the reason in msg (c closed). */
int qrt_connect(qrt_conn *c, const char *host, int port, double timeout_s, char *msg, size_t cap);
/* GetParameters General, and 3D, Skeleton, Force as want says, answered
 * (data and events in between are skipped): 0, or -1 with the reason
 * (QTM's error, the XML's). */
int qrt_get_params(qrt_conn *c, double timeout_s, int want, qrt_params *p, char *msg,
                   size_t cap);
/* A command packet (text without its NUL): 0 or -1 with the reason. */
int qrt_send(qrt_conn *c, const char *text, char *msg, size_t cap);
/* The next packet: 1 with *type, *body and *n (valid until the next call),
 * 0 when none came within timeout_s or a signal interrupted the wait, -1
 * when the connection ended or broke (the reason in msg). */
int qrt_recv(qrt_conn *c, double timeout_s, int *type, const uint8_t **body, size_t *n,
             char *msg, size_t cap);
void qrt_close(qrt_conn *c); /* a closed or never opened c accepted */

#endif
