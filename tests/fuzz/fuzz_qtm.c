/* Fuzz target: what a QTM real-time server sends `gait bridge --qtm`
 * (clients/qtmrt.c): the input is the connection's byte stream, read
 * through qrt_recv over a socket pair as the bridge reads it (the framing,
 * the buffer's growth, a packet split anywhere); each XML packet through
 * qrt_parse_params (3D or skeletons asked, by the packet's length), each
 * data packet through qrt_parse_skeleton (one of the last parameters'
 * skeletons) and qrt_parse_data with the last parameters' labels, and
 * qrt_parse_force with its plates, the samples then windowed into the
 * frame's plates (qtmforce.c, its frame found or given by the packet's
 * length).
 * Checked: the parameters' labels are NUL-terminated and not empty, at
 * most GB_MARKERS_MAX, the rate NaN or in (0, 100 kHz], the vertical an
 * axis or none, skeletons and segments within their caps, segment ids
 * unique; a parsed frame's markers or segments finite (within a float's
 * range in metres) or NaN, as many as the labels or segments; plates
 * within their cap, ids unique, rates in (0, 100 kHz], names
 * NUL-terminated, a packet's samples per plate within theirs, a loaded
 * plate's force and centre of pressure finite. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "fuzz.h"
#include "qtmforce.h"
#include "qtmrt.h"

const char *const fuzz_corpus_dir = "-";
const char *const fuzz_corpus_suffix = "-";
const size_t fuzz_corpus_max = 0;
const char fuzz_seed[] = "\x23\0\0\0\x01\0\0\0QTM RT Interface connected";
const size_t fuzz_seed_len = sizeof fuzz_seed; /* its NUL too */

static void put32(unsigned char *b, size_t *n, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        b[(*n)++] = (unsigned char)(v >> 8 * i);
}

/* a session: greeting, parameters of three markers, two frames (3D, and
 * 3D with residuals after an analog component), NoMoreData, an event */
unsigned char *fuzz_extra_seed(size_t *len)
{
    static const char xml[] = "<QTM_Parameters_Ver_1.24><General><Frequency>100</Frequency>"
                              "</General><The_3D><AxisUpwards>+Z</AxisUpwards><Labels>3</Labels>"
                              "<Label><Name>LASI</Name></Label><Label><Name>RASI</Name></Label>"
                              "<Label><Name>SACR</Name></Label></The_3D><Force><Unit_Length>mm"
                              "</Unit_Length><Plate><Plate_ID>1</Plate_ID><Frequency>1000"
                              "</Frequency><Location><Corner1><X>600</X><Y>400</Y><Z>0</Z>"
                              "</Corner1><Corner2><X>0</X><Y>400</Y><Z>0</Z></Corner2><Corner3>"
                              "<X>0</X><Y>0</Y><Z>0</Z></Corner3><Corner4><X>600</X><Y>0</Y>"
                              "<Z>0</Z></Corner4></Location></Plate></Force>"
                              "</QTM_Parameters_Ver_1.24>";
    unsigned char *b = malloc(4096);
    if (!b) {
        *len = 0;
        return NULL;
    }
    size_t n = 0;
    memcpy(b, fuzz_seed, fuzz_seed_len);
    n = fuzz_seed_len;
    put32(b, &n, (uint32_t)(8 + sizeof xml));
    put32(b, &n, QRT_XML);
    memcpy(b + n, xml, sizeof xml);
    n += sizeof xml;
    for (int k = 0; k < 2; k++) {
        uint32_t stride = k ? 16 : 12, comp = 16 + 3 * stride, extra = k ? 12 : 0;
        put32(b, &n, 8 + 16 + extra + comp);
        put32(b, &n, QRT_DATA);
        put32(b, &n, 1000000u * (uint32_t)(k + 1));
        put32(b, &n, 0);
        put32(b, &n, (uint32_t)k + 1);
        put32(b, &n, (uint32_t)k + 1);
        if (k) { /* analog: no devices */
            put32(b, &n, 12);
            put32(b, &n, 3);
            put32(b, &n, 0);
        }
        put32(b, &n, comp);
        put32(b, &n, k ? 9 : 1);
        put32(b, &n, 3);
        put32(b, &n, 0);
        for (uint32_t i = 0; i < 3 * stride / 4; i++) {
            float f = i == 4 ? NAN : 100.0f * (float)i - 50.0f;
            uint32_t u;
            memcpy(&u, &f, sizeof u);
            put32(b, &n, u);
        }
    }
    /* a frame of the plate: 3D (no markers: refused, its forces still
     * parsed) and a Force component of 10 samples */
    put32(b, &n, 8 + 16 + 16 + 12 + 12 + 10 * 36);
    put32(b, &n, QRT_DATA);
    put32(b, &n, 3000000u);
    put32(b, &n, 0);
    put32(b, &n, 3);
    put32(b, &n, 2);
    put32(b, &n, 16);
    put32(b, &n, 1);
    put32(b, &n, 0);
    put32(b, &n, 0);
    put32(b, &n, 12 + 12 + 10 * 36);
    put32(b, &n, 4);
    put32(b, &n, 1);
    put32(b, &n, 1);
    put32(b, &n, 10);
    put32(b, &n, 30);
    for (int i = 0; i < 10; i++)
        for (int a = 0; a < 9; a++) {
            float f = a == 2 ? -700.0f : a == 6 ? 300.0f : a == 7 ? 200.0f : 5.0f;
            uint32_t u;
            memcpy(&u, &f, sizeof u);
            put32(b, &n, u);
        }
    /* a skeleton (even length: parsed as skeletons asked) and a frame of it */
    static const char sx[] = "<QTM_Parameters_Ver_1.25><Skeletons><Skeleton Name=\"S\"><Segments>"
                             "<Segment Name=\"Hips\" ID=\"4\"><Segment Name=\"LeftUpLeg\" "
                             "ID=\"9\"/></Segment></Segments></Skeleton></Skeletons>"
                             "</QTM_Parameters_Ver_1.25>\0";
    size_t sl = sizeof sx + (sizeof sx & 1);
    put32(b, &n, (uint32_t)(8 + sl));
    put32(b, &n, QRT_XML);
    memset(b + n, 0, sl);
    memcpy(b + n, sx, sizeof sx);
    n += sl;
    put32(b, &n, 8 + 16 + 16 + 2 * 32);
    put32(b, &n, QRT_DATA);
    put32(b, &n, 5000000u);
    put32(b, &n, 0);
    put32(b, &n, 3);
    put32(b, &n, 1);
    put32(b, &n, 16 + 2 * 32);
    put32(b, &n, 18);
    put32(b, &n, 1);
    put32(b, &n, 2);
    for (uint32_t j = 0; j < 2; j++) {
        put32(b, &n, j ? 9 : 4);
        for (int a = 0; a < 7; a++) {
            float f = a == 6 ? 1.0f : a < 3 ? 100.0f * (float)(a + (int)j) : 0.0f;
            uint32_t u;
            memcpy(&u, &f, sizeof u);
            put32(b, &n, u);
        }
    }
    put32(b, &n, 8);
    put32(b, &n, QRT_NO_MORE_DATA);
    put32(b, &n, 9);
    put32(b, &n, QRT_EVENT);
    b[n++] = QRT_EV_RT_FILE_STOPPED;
    *len = n;
    return b;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* the socket pair's buffer holds the whole input: no writer thread */
    if (size > 64 * 1024)
        return 0;
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_STREAM, 0, sv) != 0)
        return 0;
    int sz = 1 << 20;
    setsockopt(sv[1], SOL_SOCKET, SO_SNDBUF, &sz, sizeof sz);
    setsockopt(sv[0], SOL_SOCKET, SO_RCVBUF, &sz, sizeof sz);
    for (size_t off = 0; off < size;) {
        /* in pieces: a packet may arrive split anywhere */
        size_t piece = size - off < 97 ? size - off : 97;
        ssize_t w = write(sv[1], data + off, piece);
        if (w <= 0)
            break;
        off += (size_t)w;
    }
    close(sv[1]);
    qrt_conn c;
    memset(&c, 0, sizeof c);
    c.fd = sv[0];
    c.cap = 64;
    c.buf = malloc(c.cap);
    if (!c.buf) {
        close(sv[0]);
        return 0;
    }
    static qrt_params p;
    static qrt_frame f;
    static qrt_force fo;
    static qpl_state qs;
    int n_labels = 3, n_skel = 0, n_plates = 0;
    char msg[512];
    for (;;) {
        int type;
        const uint8_t *b;
        size_t n;
        int r = qrt_recv(&c, 0.0, &type, &b, &n, msg, sizeof msg);
        if (r <= 0)
            break;
        if (type == QRT_DATA && n_plates > 0) {
            int fr = qrt_parse_force(b, n, &p, &fo, msg, sizeof msg);
            if (fr == 0)
                for (int k = 0; k < n_plates; k++)
                    if (fo.plate[k].n < 0 || fo.plate[k].n > QRT_FORCE_SAMPLES_MAX)
                        abort();
            double out[QRT_PLATES_MAX][6];
            unsigned mask;
            char note[512];
            uint32_t num = n >= 12 ? (uint32_t)b[8] | (uint32_t)b[9] << 8 |
                                         (uint32_t)b[10] << 16 | (uint32_t)b[11] << 24
                                   : 0;
            qpl_frame(&qs, num, fr == 0 ? &fo : NULL, out, &mask, &p, note, sizeof note);
            for (int k = 0; k < n_plates; k++)
                if (mask & (1u << k))
                    for (int a = 0; a < 6; a++)
                        if (!isfinite(out[k][a]))
                            abort();
        }
        int want = (n & 1 ? QRT_WANT_3D : QRT_WANT_SKELETON) | QRT_WANT_FORCE;
        if (type == QRT_XML && qrt_parse_params((const char *)b, n, want, &p, msg, sizeof msg) == 0) {
            if (p.n_labels < 0 || p.n_labels > GB_MARKERS_MAX || p.up_axis < -1 ||
                p.up_axis > 2 || (p.up_sign != 1 && p.up_sign != -1) ||
                !(isnan(p.rate_hz) || (p.rate_hz > 0 && p.rate_hz <= 1e5)))
                abort();
            for (int k = 0; k < p.n_labels; k++)
                if (!memchr(p.label[k], '\0', GB_LABEL_MAX) || !p.label[k][0])
                    abort();
            if (p.n_skeletons < 0 || p.n_skeletons > QRT_SKELETONS_MAX)
                abort();
            for (int k = 0; k < p.n_skeletons; k++) {
                const qrt_skeleton *sk = &p.skeleton[k];
                if (sk->n_segments < 0 || sk->n_segments > QRT_SEGMENTS_MAX ||
                    !memchr(sk->name, '\0', GB_LABEL_MAX))
                    abort();
                for (int i = 0; i < sk->n_segments; i++)
                    for (int j = 0; j < i; j++)
                        if (sk->id[i] == sk->id[j])
                            abort();
            }
            if (p.n_plates < 0 || p.n_plates > QRT_PLATES_MAX || p.plates_total < p.n_plates ||
                (p.n_plates && p.force_m != 1e-3 && p.force_m != 1e-2 && p.force_m != 1.0))
                abort();
            for (int k = 0; k < p.n_plates; k++) {
                if (!(p.plate[k].rate_hz > 0 && p.plate[k].rate_hz <= 1e5) ||
                    !memchr(p.plate[k].name, '\0', GB_LABEL_MAX))
                    abort();
                for (int j = 0; j < k; j++)
                    if (p.plate[k].id == p.plate[j].id)
                        abort();
            }
            n_labels = p.n_labels;
            n_skel = p.n_skeletons;
            /* the plates' frame found, or given, by the packet's length */
            static const double up[3] = { 0, 0, 1 };
            n_plates = qpl_setup(&qs, &p, (qpl_mode)(n % 3), up, 100.0, 0.01, msg, sizeof msg) == 0
                           ? p.n_plates
                           : 0;
            continue;
        } else if (type == QRT_DATA && n_skel > 0 &&
                   qrt_parse_skeleton(b, n, (int)(n % (size_t)n_skel), &p.skeleton[n % (size_t)n_skel],
                                      &f, msg, sizeof msg) == 0) {
            if (f.n_markers != p.skeleton[n % (size_t)n_skel].n_segments)
                abort();
            for (int k = 0; k < f.n_markers; k++)
                for (int a = 0; a < 3; a++)
                    if (!isnan(f.xyz[k][a]) && !(fabs(f.xyz[k][a]) <= 3.5e35))
                        abort();
        } else if (type == QRT_DATA && qrt_parse_data(b, n, n_labels, &f, msg, sizeof msg) == 0) {
            if (f.n_markers != n_labels)
                abort();
            for (int k = 0; k < f.n_markers; k++)
                for (int a = 0; a < 3; a++)
                    if (!isnan(f.xyz[k][a]) && !(fabs(f.xyz[k][a]) <= 3.5e35))
                        abort();
        }
    }
    qrt_close(&c);
    return 0;
}
