/* QTM's real-time protocol (clients/qtmrt.c), parsed alone: a
 * measurement's parameters in the XML QTM writes (and the refusals that
 * name what is wrong, an external entity not followed), data packets built
 * byte by byte from the protocol's layout (3D, 3D with residuals, NaN for a
 * missing marker, components before it, a component that overruns, a
 * marker count the labels do not describe), the packets' framing over a
 * socket pair (a packet in single bytes, two in one write, a big-endian
 * server named, a connection closed in a packet), and the address. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmocka.h>

#include "qtmrt.h"

static const char *const xml_ok =
    "<QTM_Parameters_Ver_1.24>\r\n"
    "    <General>\r\n"
    "        <Frequency>100</Frequency>\r\n"
    "        <Capture_Time>10.000000</Capture_Time>\r\n"
    "    </General>\r\n"
    "    <The_3D>\r\n"
    "        <AxisUpwards>+Z</AxisUpwards>\r\n"
    "        <CalibrationTime>2026-12-24 10:00:00</CalibrationTime>\r\n"
    "        <Labels>3</Labels>\r\n"
    "        <Label>\r\n"
    "            <Name>LASI</Name>\r\n"
    "            <RGBColor>65280</RGBColor>\r\n"
    "        </Label>\r\n"
    "        <Label>\r\n"
    "            <Name> R&amp;ASI </Name>\r\n"
    "            <RGBColor>65280</RGBColor>\r\n"
    "            <Trajectory_Type>Measured</Trajectory_Type>\r\n"
    "        </Label>\r\n"
    "        <Label>\r\n"
    "            <Name>Bob:LKNE</Name>\r\n"
    "        </Label>\r\n"
    "        <Bones/>\r\n"
    "    </The_3D>\r\n"
    "</QTM_Parameters_Ver_1.24>\r\n";

static int params(const char *x, qrt_params *p, char *msg)
{
    /* with its NUL, as the packet carries it */
    return qrt_parse_params(x, strlen(x) + 1, QRT_WANT_3D, p, msg, 256);
}

static void test_params(void **state)
{
    (void)state;
    static qrt_params p;
    char msg[256];
    assert_int_equal(params(xml_ok, &p, msg), 0);
    assert_true(p.rate_hz == 100.0);
    assert_int_equal(p.up_axis, 2);
    assert_int_equal(p.up_sign, 1);
    assert_int_equal(p.n_labels, 3);
    assert_string_equal(p.label[0], "LASI");
    assert_string_equal(p.label[1], "R&ASI"); /* unescaped, trimmed */
    assert_string_equal(p.label[2], "Bob:LKNE");

    /* -Y, no General (rate unknown), a label without a name keeps its place */
    assert_int_equal(params("<QTM_Parameters_Ver_1.10><The_3D><AxisUpwards>-Y</AxisUpwards>"
                            "<Label><Name>A</Name></Label><Label/></The_3D>"
                            "</QTM_Parameters_Ver_1.10>",
                            &p, msg),
                     0);
    assert_true(isnan(p.rate_hz));
    assert_int_equal(p.up_axis, 1);
    assert_int_equal(p.up_sign, -1);
    assert_int_equal(p.n_labels, 2);
    assert_string_equal(p.label[1], "*1");

    /* refusals name what is wrong; p untouched */
    p.n_labels = 77;
    assert_int_equal(params("not xml <", &p, msg), -1);
    assert_non_null(strstr(msg, "not XML"));
    assert_int_equal(params("<Foo/>", &p, msg), -1);
    assert_non_null(strstr(msg, "root element is <Foo>"));
    assert_int_equal(params("<QTM_Parameters_Ver_1.24><General/></QTM_Parameters_Ver_1.24>", &p,
                            msg),
                     -1);
    assert_non_null(strstr(msg, "no The_3D"));
    assert_int_equal(params("<QTM_Parameters_Ver_1.24><General><Frequency>-5</Frequency>"
                            "</General><The_3D/></QTM_Parameters_Ver_1.24>",
                            &p, msg),
                     -1);
    assert_non_null(strstr(msg, "Frequency '-5'"));
    assert_int_equal(params("<QTM_Parameters_Ver_1.24><The_3D><AxisUpwards>up</AxisUpwards>"
                            "</The_3D></QTM_Parameters_Ver_1.24>",
                            &p, msg),
                     -1);
    assert_non_null(strstr(msg, "AxisUpwards 'up'"));
    assert_int_equal(params("<QTM_Parameters_Ver_1.24><The_3D><Labels>2</Labels>"
                            "<Label><Name>A</Name></Label></The_3D></QTM_Parameters_Ver_1.24>",
                            &p, msg),
                     -1);
    assert_non_null(strstr(msg, "Labels says 2, 1 Label"));
    char longname[400];
    snprintf(longname, sizeof longname,
             "<QTM_Parameters_Ver_1.24><The_3D><Label><Name>%0*d</Name></Label></The_3D>"
             "</QTM_Parameters_Ver_1.24>",
             GB_LABEL_MAX, 7);
    assert_int_equal(params(longname, &p, msg), -1);
    assert_non_null(strstr(msg, "label 1: a name of 64 bytes or more"));
    size_t cap = 64 + 40 * (GB_MARKERS_MAX + 2);
    char *many = malloc(cap);
    assert_non_null(many);
    strcpy(many, "<QTM_Parameters_Ver_1.24><The_3D>");
    for (int i = 0; i <= GB_MARKERS_MAX; i++) {
        snprintf(many + strlen(many), cap - strlen(many), "<Label><Name>M%d</Name></Label>", i);
        if (i == GB_MARKERS_MAX - 1) {
            char *end = many + strlen(many);
            strcpy(end, "</The_3D></QTM_Parameters_Ver_1.24>");
            assert_int_equal(params(many, &p, msg), 0);
            assert_int_equal(p.n_labels, GB_MARKERS_MAX);
            *end = '\0';
        }
    }
    strcat(many, "</The_3D></QTM_Parameters_Ver_1.24>");
    assert_int_equal(params(many, &p, msg), -1);
    assert_non_null(strstr(msg, "more than 256"));
    free(many);
    /* an external entity is not followed: the label is not the file's */
    assert_int_equal(params("<?xml version=\"1.0\"?><!DOCTYPE q [<!ENTITY e SYSTEM "
                            "\"file:///etc/hostname\">]><QTM_Parameters_Ver_1.24><The_3D>"
                            "<Label><Name>&e;</Name></Label></The_3D></QTM_Parameters_Ver_1.24>",
                            &p, msg),
                     0);
    assert_int_equal(p.n_labels, 1);
    assert_string_equal(p.label[0], "*0");
}

/* Skeletons in both of QTM's layouts: nested (1.21 on), listed with
 * Parent_ID (before). */
static void test_skeleton_params(void **state)
{
    (void)state;
    static qrt_params p;
    char msg[256];
    static const char nested[] =
        "<QTM_Parameters_Ver_1.25><General><Frequency>100</Frequency></General><Skeletons>"
        "<Skeleton Name=\"Bob\"><Solver>Global Optimization</Solver><Segments>"
        "<Segment Name=\"Hips\" ID=\"7\"><DefaultTransform><Position X=\"0\" Y=\"0\" Z=\"9\"/>"
        "</DefaultTransform><Endpoint/>"
        "<Segment Name=\"LeftUpLeg\" ID=\"3\"><Markers><Marker Name=\"x\"/></Markers>"
        "<Segment Name=\"LeftLeg\" ID=\"12\"/></Segment>"
        "<Segment Name=\"RightUpLeg\" ID=\"4\"/></Segment></Segments></Skeleton>"
        "<Skeleton Name=\"Ann\"><Segments><Segment Name=\"Hips\"><ID>1</ID></Segment>"
        "</Segments></Skeleton></Skeletons></QTM_Parameters_Ver_1.25>";
    assert_int_equal(qrt_parse_params(nested, sizeof nested, QRT_WANT_SKELETON, &p, msg, 256), 0);
    assert_int_equal(p.n_skeletons, 2);
    assert_string_equal(p.skeleton[0].name, "Bob");
    assert_int_equal(p.skeleton[0].n_segments, 4);
    /* depth first: a segment, then its children, then its next sibling */
    static const char *const order[] = { "Hips", "LeftUpLeg", "LeftLeg", "RightUpLeg" };
    static const uint32_t ids[] = { 7, 3, 12, 4 };
    for (int k = 0; k < 4; k++) {
        assert_string_equal(p.skeleton[0].segment[k], order[k]);
        assert_int_equal(p.skeleton[0].id[k], ids[k]);
    }
    assert_int_equal(p.skeleton[1].n_segments, 1);
    assert_int_equal(p.skeleton[1].id[0], 1); /* an ID element, not an attribute */
    assert_int_equal(p.n_labels, 0);
    /* the same asked with 3D: none there, refused */
    assert_int_equal(qrt_parse_params(nested, sizeof nested, QRT_WANT_3D, &p, msg, 256), -1);
    assert_non_null(strstr(msg, "no The_3D"));
    static const char flat[] =
        "<QTM_Parameters_Ver_1.20><Skeletons><Skeleton Name=\"S\">"
        "<Segment Name=\"Hips\" ID=\"1\" Parent_ID=\"-1\"><Position X=\"0\" Y=\"0\" Z=\"0\"/>"
        "</Segment><Segment Name=\"LeftUpLeg\" ID=\"2\" Parent_ID=\"1\"/></Skeleton></Skeletons>"
        "</QTM_Parameters_Ver_1.20>";
    assert_int_equal(qrt_parse_params(flat, sizeof flat, QRT_WANT_SKELETON, &p, msg, 256), 0);
    assert_int_equal(p.n_skeletons, 1);
    assert_int_equal(p.skeleton[0].n_segments, 2);
    assert_string_equal(p.skeleton[0].segment[1], "LeftUpLeg");
    /* refusals */
    static const char only3d[] = "<QTM_Parameters_Ver_1.24><The_3D/></QTM_Parameters_Ver_1.24>";
    assert_int_equal(params(only3d, &p, msg), 0);
    assert_int_equal(qrt_parse_params(only3d, sizeof only3d, QRT_WANT_SKELETON, &p, msg, 256), -1);
    assert_non_null(strstr(msg, "no Skeletons"));
    static const char noid[] = "<QTM_Parameters_Ver_1.24><Skeletons><Skeleton Name=\"S\">"
                               "<Segments><Segment Name=\"Hips\"/></Segments></Skeleton>"
                               "</Skeletons></QTM_Parameters_Ver_1.24>";
    assert_int_equal(qrt_parse_params(noid, sizeof noid, QRT_WANT_SKELETON, &p, msg, 256), -1);
    assert_non_null(strstr(msg, "segment 'Hips' without its ID"));
    static const char dup[] = "<QTM_Parameters_Ver_1.24><Skeletons><Skeleton Name=\"S\">"
                              "<Segments><Segment Name=\"A\" ID=\"5\"><Segment Name=\"B\" "
                              "ID=\"5\"/></Segment></Segments></Skeleton></Skeletons>"
                              "</QTM_Parameters_Ver_1.24>";
    assert_int_equal(qrt_parse_params(dup, sizeof dup, QRT_WANT_SKELETON, &p, msg, 256), -1);
    assert_non_null(strstr(msg, "segments 'A' and 'B' have ID 5"));
    /* more segments than a skeleton holds, nested deep: refused, no
     * recursion to exhaust */
    size_t cap = 128 + 64 * (QRT_SEGMENTS_MAX + 1);
    char *deep = malloc(cap);
    assert_non_null(deep);
    strcpy(deep, "<QTM_Parameters_Ver_1.24><Skeletons><Skeleton Name=\"S\"><Segments>");
    for (int i = 0; i <= QRT_SEGMENTS_MAX; i++)
        snprintf(deep + strlen(deep), cap - strlen(deep), "<Segment Name=\"s%d\" ID=\"%d\">", i, i);
    for (int i = 0; i <= QRT_SEGMENTS_MAX; i++)
        strcat(deep, "</Segment>");
    strcat(deep, "</Segments></Skeleton></Skeletons></QTM_Parameters_Ver_1.24>");
    assert_int_equal(qrt_parse_params(deep, strlen(deep), QRT_WANT_SKELETON, &p, msg, 256), -1);
    assert_non_null(strstr(msg, "more than 64 segments"));
    free(deep);
}

/* ---- data packets, byte by byte ---- */

typedef struct pk {
    uint8_t b[4096];
    size_t n;
} pk;

static void put32(pk *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p->b[p->n++] = (uint8_t)(v >> 8 * i);
}

static void put16(pk *p, uint16_t v)
{
    p->b[p->n++] = (uint8_t)v;
    p->b[p->n++] = (uint8_t)(v >> 8);
}

static void putf(pk *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    put32(p, u);
}

/* A data body: timestamp, frame, then the components given. */
static void body_head(pk *p, int64_t ts, uint32_t frame, uint32_t count)
{
    p->n = 0;
    put32(p, (uint32_t)(uint64_t)ts);
    put32(p, (uint32_t)((uint64_t)ts >> 32));
    put32(p, frame);
    put32(p, count);
}

static void comp_3d(pk *p, uint32_t type, int n, const float (*xyz)[3], uint32_t size_override)
{
    size_t stride = type == 9 ? 16 : 12, size = 8 + 8 + stride * (size_t)n;
    put32(p, size_override ? size_override : (uint32_t)size);
    put32(p, type);
    put32(p, (uint32_t)n);
    put16(p, 3);
    put16(p, 0);
    for (int i = 0; i < n; i++) {
        for (int a = 0; a < 3; a++)
            putf(p, xyz[i][a]);
        if (type == 9)
            putf(p, 0.25f);
    }
}

static void test_data(void **state)
{
    (void)state;
    static qrt_frame f;
    char msg[256];
    const float xyz[3][3] = { { 100.5f, -20.25f, 950.125f },
                              { NAN, NAN, NAN },
                              { 1e-3f, 1234.5f, -0.0f } };
    pk p;
    for (uint32_t type = 1; type <= 9; type += 8) {
        /* an analog component first, skipped by its size */
        body_head(&p, 123456789012LL, 4321, 2);
        put32(&p, 8 + 4);
        put32(&p, 3);
        put32(&p, 0);
        comp_3d(&p, type, 3, xyz, 0);
        assert_int_equal(qrt_parse_data(p.b, p.n, 3, &f, msg, sizeof msg), 0);
        assert_true(f.timestamp_us == 123456789012LL);
        assert_int_equal(f.number, 4321);
        assert_int_equal(f.n_markers, 3);
        /* millimetres to metres: the float's value times 1e-3, as the C3D reader's */
        for (int i = 0; i < 3; i += 2)
            for (int a = 0; a < 3; a++)
                assert_true(f.xyz[i][a] == (double)xyz[i][a] * 1e-3);
        assert_true(isnan(f.xyz[1][0]) && isnan(f.xyz[1][1]) && isnan(f.xyz[1][2]));
    }
    /* the labels have changed: 3 markers, 2 labels */
    body_head(&p, 1, 1, 1);
    comp_3d(&p, 1, 3, xyz, 0);
    assert_int_equal(qrt_parse_data(p.b, p.n, 2, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "labels have changed"));
    /* a component that claims more than the packet holds */
    body_head(&p, 1, 1, 1);
    comp_3d(&p, 1, 3, xyz, 1000000);
    assert_int_equal(qrt_parse_data(p.b, p.n, 3, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "overruns"));
    /* a count of markers beyond the component's bytes */
    body_head(&p, 1, 1, 1);
    comp_3d(&p, 1, 3, xyz, 8 + 8 + 12 * 2);
    assert_int_equal(qrt_parse_data(p.b, p.n, 3, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "do not fit"));
    /* more components announced than there are */
    body_head(&p, 1, 1, 2);
    comp_3d(&p, 7, 0, xyz, 0);
    assert_int_equal(qrt_parse_data(p.b, p.n, 3, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "starts past its end"));
    /* no 3D at all: 1; unlabelled 3D only: refused, named */
    body_head(&p, 1, 1, 0);
    assert_int_equal(qrt_parse_data(p.b, p.n, 3, &f, msg, sizeof msg), 1);
    body_head(&p, 1, 1, 1);
    comp_3d(&p, 2, 0, xyz, 0);
    assert_int_equal(qrt_parse_data(p.b, p.n, 3, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "unlabelled"));
    assert_int_equal(qrt_parse_data(p.b, 15, 3, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "shorter than its header"));
}

static void test_skeleton_data(void **state)
{
    (void)state;
    static qrt_frame f;
    char msg[256];
    qrt_skeleton sk;
    memset(&sk, 0, sizeof sk);
    snprintf(sk.name, sizeof sk.name, "Bob");
    sk.n_segments = 3;
    sk.id[0] = 7;
    sk.id[1] = 3;
    sk.id[2] = 12;
    pk p;
    /* two skeletons, the second one's; its segments in another order than
     * the parameters', one of them (12) absent */
    body_head(&p, 42, 9, 1);
    size_t at = p.n;
    put32(&p, 0); /* size, below */
    put32(&p, 18);
    put32(&p, 2);
    put32(&p, 1); /* skeleton 1: one segment */
    put32(&p, 99);
    for (int k = 0; k < 7; k++)
        putf(&p, 1.0f);
    put32(&p, 2); /* skeleton 2 */
    const float pos[2][3] = { { 150.25f, -80.5f, 1010.0f }, { 100.0f, 40.0f, NAN } };
    static const uint32_t id2[2] = { 3, 7 };
    for (int j = 0; j < 2; j++) {
        put32(&p, id2[j]);
        for (int a = 0; a < 3; a++)
            putf(&p, pos[j][a]);
        for (int a = 0; a < 4; a++)
            putf(&p, a == 3 ? 1.0f : 0.0f);
    }
    uint32_t size = (uint32_t)(p.n - at);
    for (int i = 0; i < 4; i++)
        p.b[at + (size_t)i] = (uint8_t)(size >> 8 * i);
    assert_int_equal(qrt_parse_skeleton(p.b, p.n, 1, &sk, &f, msg, sizeof msg), 0);
    assert_int_equal(f.n_markers, 3);
    assert_true(f.timestamp_us == 42);
    for (int a = 0; a < 3; a++)
        assert_true(f.xyz[1][a] == (double)pos[0][a] * 1e-3); /* id 3: slot 1 */
    assert_true(f.xyz[0][0] == (double)100.0f * 1e-3);      /* id 7: slot 0 */
    assert_true(isnan(f.xyz[0][2]));                        /* not solved */
    assert_true(isnan(f.xyz[2][0]) && isnan(f.xyz[2][1])); /* id 12 absent */
    /* skeleton 1 names an id Bob's parameters do not list */
    assert_int_equal(qrt_parse_skeleton(p.b, p.n, 0, &sk, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "no segment of id 99"));
    assert_int_equal(qrt_parse_skeleton(p.b, p.n, 2, &sk, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "2 skeletons, not skeleton 3"));
    /* a segment count beyond the component */
    p.b[at + 12] = 0xff;
    assert_int_equal(qrt_parse_skeleton(p.b, p.n, 1, &sk, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "do not fit"));
    /* no skeleton component: 1 */
    body_head(&p, 1, 1, 1);
    comp_3d(&p, 1, 0, NULL, 0);
    assert_int_equal(qrt_parse_skeleton(p.b, p.n, 0, &sk, &f, msg, sizeof msg), 1);
}

/* ---- framing over a socket pair ---- */

static void packet(pk *p, uint32_t type, const char *text)
{
    size_t l = strlen(text) + 1;
    p->n = 0;
    put32(p, (uint32_t)(8 + l));
    put32(p, type);
    memcpy(p->b + p->n, text, l);
    p->n += l;
}

static void conn_pair(qrt_conn *c, int *peer)
{
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
    memset(c, 0, sizeof *c);
    c->fd = sv[0];
    c->cap = 16; /* small: the buffer grows for a larger packet */
    c->buf = malloc(c->cap);
    assert_non_null(c->buf);
    *peer = sv[1];
}

static void test_framing(void **state)
{
    (void)state;
    qrt_conn c;
    int peer, type;
    const uint8_t *b;
    size_t n;
    char msg[256];
    conn_pair(&c, &peer);
    /* nothing yet: a timeout, 0 */
    assert_int_equal(qrt_recv(&c, 0.05, &type, &b, &n, msg, sizeof msg), 0);
    /* two packets in one write, the second larger than the buffer */
    pk a, z;
    packet(&a, QRT_COMMAND, "QTM RT Interface connected");
    packet(&z, QRT_XML, "<QTM_Parameters_Ver_1.24><The_3D/></QTM_Parameters_Ver_1.24>");
    uint8_t both[512];
    memcpy(both, a.b, a.n);
    memcpy(both + a.n, z.b, z.n);
    assert_int_equal(write(peer, both, a.n + z.n), (ssize_t)(a.n + z.n));
    assert_int_equal(qrt_recv(&c, 1, &type, &b, &n, msg, sizeof msg), 1);
    assert_int_equal(type, QRT_COMMAND);
    assert_string_equal((const char *)b, "QTM RT Interface connected");
    assert_int_equal(qrt_recv(&c, 1, &type, &b, &n, msg, sizeof msg), 1);
    assert_int_equal(type, QRT_XML);
    assert_int_equal(n, z.n - 8);
    /* a packet in single bytes */
    packet(&a, QRT_EVENT, "");
    a.b[8] = QRT_EV_RT_FILE_STOPPED;
    for (size_t i = 0; i < a.n; i++)
        assert_int_equal(write(peer, a.b + i, 1), 1);
    assert_int_equal(qrt_recv(&c, 1, &type, &b, &n, msg, sizeof msg), 1);
    assert_int_equal(type, QRT_EVENT);
    assert_int_equal(b[0], QRT_EV_RT_FILE_STOPPED);
    /* closed in the middle of a packet */
    packet(&a, QRT_COMMAND, "Version set to 1.24");
    assert_int_equal(write(peer, a.b, 10), 10);
    close(peer);
    assert_int_equal(qrt_recv(&c, 1, &type, &b, &n, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "closed the connection in the middle of a packet"));
    qrt_close(&c);
    qrt_close(&c); /* twice: accepted */

    /* a big-endian server, named */
    conn_pair(&c, &peer);
    const uint8_t be[8] = { 0, 0, 0, 35, 0, 0, 0, 1 };
    assert_int_equal(write(peer, be, 8), 8);
    assert_int_equal(qrt_recv(&c, 1, &type, &b, &n, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "big endian"));
    qrt_close(&c);
    close(peer);
    /* a size beyond any packet, neither way round */
    conn_pair(&c, &peer);
    const uint8_t huge[8] = { 0xff, 0xff, 0xff, 0x7f, 3, 0, 0, 0 };
    assert_int_equal(write(peer, huge, 8), 8);
    assert_int_equal(qrt_recv(&c, 1, &type, &b, &n, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "not QTM RT"));
    qrt_close(&c);
    close(peer);
}

static void test_address(void **state)
{
    (void)state;
    char host[64], msg[256];
    int port;
    assert_int_equal(qrt_parse_address("127.0.0.1", host, sizeof host, &port, msg, 256), 0);
    assert_string_equal(host, "127.0.0.1");
    assert_int_equal(port, QRT_PORT);
    assert_int_equal(qrt_parse_address("qtm-lab:22225", host, sizeof host, &port, msg, 256), 0);
    assert_string_equal(host, "qtm-lab");
    assert_int_equal(port, 22225);
    assert_int_equal(qrt_parse_address("[::1]:4000", host, sizeof host, &port, msg, 256), 0);
    assert_string_equal(host, "::1");
    assert_int_equal(port, 4000);
    assert_int_equal(qrt_parse_address("::1", host, sizeof host, &port, msg, 256), 0);
    assert_string_equal(host, "::1");
    assert_int_equal(port, QRT_PORT);
    assert_int_equal(qrt_parse_address("host:0", host, sizeof host, &port, msg, 256), -1);
    assert_int_equal(qrt_parse_address("host:", host, sizeof host, &port, msg, 256), -1);
    assert_int_equal(qrt_parse_address(":22223", host, sizeof host, &port, msg, 256), -1);
    assert_int_equal(qrt_parse_address("[::1", host, sizeof host, &port, msg, 256), -1);
}

/* QTM's Force settings: units, plates by id, their corners (mm to m) */
static void test_force_params(void **state)
{
    (void)state;
    static qrt_params p;
    char msg[256];
    static char x[16384];
    /* QTM's layout, with the channels and calibration a client skips */
    snprintf(x, sizeof x,
             "<QTM_Parameters_Ver_1.24><General><Frequency>100</Frequency></General>"
             "<The_3D><Labels>0</Labels></The_3D>"
             "<Force><Unit_Length>mm</Unit_Length><Unit_Force>N</Unit_Force>"
             "<Plate><Plate_ID>2</Plate_ID><Analog_Device_ID>1</Analog_Device_ID>"
             "<Frequency>1000</Frequency><Type>AMTI</Type><Name>First force plate</Name>"
             "<Length>600.0</Length><Width>400.0</Width><Location>"
             "<Corner1><X>1300.00</X><Y>1800.00</Y><Z>0.00</Z></Corner1>"
             "<Corner2><X>700.00</X><Y>1800.00</Y><Z>0.00</Z></Corner2>"
             "<Corner3><X>700.00</X><Y>2200.00</Y><Z>0.00</Z></Corner3>"
             "<Corner4><X>1300.00</X><Y>2200.00</Y><Z>0.00</Z></Corner4></Location>"
             "<Origin><X>-4.00</X><Y>5.00</Y><Z>-40.00</Z></Origin>"
             "<Channels><Channel><Channel_No>1</Channel_No><ConversionFactor>4623.454"
             "</ConversionFactor></Channel></Channels><Calibration_Matrix><Rows><Row><Columns>"
             "<Column>1.00</Column></Columns></Row></Rows></Calibration_Matrix></Plate>"
             "<Plate><Force_Plate_Index>7</Force_Plate_Index><Frequency>2000</Frequency></Plate>"
             "</Force></QTM_Parameters_Ver_1.24>");
    assert_int_equal(qrt_parse_params(x, strlen(x) + 1, QRT_WANT_3D | QRT_WANT_FORCE, &p, msg,
                                      sizeof msg),
                     0);
    assert_int_equal(p.n_plates, 2);
    assert_int_equal(p.plates_total, 2);
    assert_true(p.force_m == 1e-3);
    assert_int_equal(p.plate[0].id, 2);
    assert_string_equal(p.plate[0].name, "First force plate");
    assert_true(p.plate[0].rate_hz == 1000.0);
    assert_true(fabs(p.plate[0].corners[0] - 1.3) < 1e-12 && fabs(p.plate[0].corners[10] - 2.2) < 1e-12);
    /* the older index, no name, no Location */
    assert_int_equal(p.plate[1].id, 7);
    assert_string_equal(p.plate[1].name, "#7");
    assert_true(isnan(p.plate[1].corners[0]));
    /* no Force element: no plates, not an error */
    assert_int_equal(params(xml_ok, &p, msg), 0);
    assert_int_equal(p.n_plates, 0);
    /* refused, named */
    static const struct {
        const char *force, *why;
    } bad[] = {
        { "<Unit_Length>in</Unit_Length>", "Unit_Length 'in'" },
        { "<Unit_Force>kN</Unit_Force>", "Unit_Force 'kN'" },
        { "<Plate><Frequency>1000</Frequency></Plate>", "without its Plate_ID" },
        { "<Plate><Plate_ID>1</Plate_ID></Plate>", "no Frequency" },
        { "<Plate><Plate_ID>1</Plate_ID><Frequency>-5</Frequency></Plate>", "no Frequency" },
        { "<Plate><Plate_ID>1</Plate_ID><Frequency>100</Frequency></Plate>"
          "<Plate><Plate_ID>1</Plate_ID><Frequency>100</Frequency></Plate>",
          "have Plate_ID 1" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snprintf(x, sizeof x, "<QTM_Parameters_Ver_1.24><Force>%s</Force></QTM_Parameters_Ver_1.24>",
                 bad[i].force);
        assert_int_equal(qrt_parse_params(x, strlen(x) + 1, QRT_WANT_FORCE, &p, msg, sizeof msg), -1);
        assert_non_null(strstr(msg, bad[i].why));
    }
    /* centimetres; beyond the 8 plates a frame carries: counted, not taken */
    size_t n = (size_t)snprintf(x, sizeof x, "<QTM_Parameters_Ver_1.24><Force><Unit_Length>cm"
                                             "</Unit_Length>");
    for (int k = 0; k < 10; k++)
        n += (size_t)snprintf(x + n, sizeof x - n,
                              "<Plate><Plate_ID>%d</Plate_ID><Frequency>100</Frequency></Plate>", k + 1);
    snprintf(x + n, sizeof x - n, "</Force></QTM_Parameters_Ver_1.24>");
    assert_int_equal(qrt_parse_params(x, strlen(x) + 1, QRT_WANT_FORCE, &p, msg, sizeof msg), 0);
    assert_int_equal(p.n_plates, QRT_PLATES_MAX);
    assert_int_equal(p.plates_total, 10);
    assert_true(p.force_m == 1e-2);
}

/* A Force component: per plate id, count, first number, 9 floats each */
static void comp_force(pk *p, int n_plates, const uint32_t *id, const uint32_t *count,
                       const uint32_t *first, const float (*v)[9], uint32_t size_override)
{
    size_t size = 8 + 4, k = 0;
    for (int q = 0; q < n_plates; q++)
        size += 12 + 36 * (size_t)count[q];
    put32(p, size_override ? size_override : (uint32_t)size);
    put32(p, 4);
    put32(p, (uint32_t)n_plates);
    for (int q = 0; q < n_plates; q++) {
        put32(p, id[q]);
        put32(p, count[q]);
        put32(p, first[q]);
        for (uint32_t i = 0; i < count[q]; i++, k++)
            for (int a = 0; a < 9; a++)
                putf(p, v[k][a]);
    }
}

static void test_force_data(void **state)
{
    (void)state;
    static qrt_params p;
    static qrt_force f;
    char msg[256];
    memset(&p, 0, sizeof p);
    p.n_plates = 2;
    p.plate[0].id = 2;
    p.plate[1].id = 1;
    p.force_m = 1e-3;
    const float v[4][9] = { { 1, 2, 700, 9, 9, 9, 100, 200, 0 },
                            { -3, 4, 650, 9, 9, 9, 110, 210, 0 },
                            { NAN, NAN, NAN, 0, 0, 0, NAN, NAN, NAN },
                            { 5, 6, 7, 0, 0, 0, 8, 9, 10 } };
    /* plate 1 (index 1) first, then an id the parameters lack, then 2 */
    const uint32_t id[3] = { 1, 9, 2 }, count[3] = { 1, 1, 2 }, first[3] = { 77, 0, 500 };
    pk pb;
    body_head(&pb, 1, 10, 2);
    comp_3d(&pb, 1, 0, NULL, 0);
    const float vv[4][9] = { { v[2][0], v[2][1], v[2][2], 0, 0, 0, v[2][6], v[2][7], v[2][8] },
                             { v[3][0], v[3][1], v[3][2], 0, 0, 0, v[3][6], v[3][7], v[3][8] },
                             { v[0][0], v[0][1], v[0][2], 9, 9, 9, v[0][6], v[0][7], v[0][8] },
                             { v[1][0], v[1][1], v[1][2], 9, 9, 9, v[1][6], v[1][7], v[1][8] } };
    comp_force(&pb, 3, id, count, first, vv, 0);
    assert_int_equal(qrt_parse_force(pb.b, pb.n, &p, &f, msg, sizeof msg), 0);
    assert_int_equal(f.plate[0].n, 2);
    assert_int_equal(f.plate[0].first, 500);
    assert_true(f.plate[0].v[1][0] == -3.0f && f.plate[0].v[1][2] == 650.0f);
    /* the application point in metres */
    assert_true(f.plate[0].v[0][3] == (float)(100.0 * 1e-3) && f.plate[0].v[1][4] == (float)(210.0 * 1e-3));
    assert_int_equal(f.plate[1].n, 1);
    assert_int_equal(f.plate[1].first, 77);
    assert_true(isnan(f.plate[1].v[0][0]) && isnan(f.plate[1].v[0][3]));
    /* no force component: 1; one that overruns, or whose samples do not fit */
    body_head(&pb, 1, 10, 1);
    comp_3d(&pb, 1, 0, NULL, 0);
    assert_int_equal(qrt_parse_force(pb.b, pb.n, &p, &f, msg, sizeof msg), 1);
    body_head(&pb, 1, 10, 1);
    comp_force(&pb, 3, id, count, first, vv, 100000);
    assert_int_equal(qrt_parse_force(pb.b, pb.n, &p, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "overruns"));
    /* a plate's count of 50 samples in the bytes of one */
    body_head(&pb, 1, 10, 1);
    put32(&pb, 8 + 4 + 12 + 36);
    put32(&pb, 4);
    put32(&pb, 1);
    put32(&pb, 2);
    put32(&pb, 50);
    put32(&pb, 0);
    for (int a = 0; a < 9; a++)
        putf(&pb, v[0][a]);
    assert_int_equal(qrt_parse_force(pb.b, pb.n, &p, &f, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "do not fit"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_params),
        cmocka_unit_test(test_skeleton_params),
        cmocka_unit_test(test_data),
        cmocka_unit_test(test_skeleton_data),
        cmocka_unit_test(test_framing),
        cmocka_unit_test(test_address),
        cmocka_unit_test(test_force_params),
        cmocka_unit_test(test_force_data),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
