/* QTM RT protocol, the client side of `gait bridge --qtm` (qtmrt.h).
 * Written from the protocol's description (Qualisys's QTM RT protocol
 * documentation, version 1.x); the parameters' XML through libxml2. */
#define _POSIX_C_SOURCE 200809L
#include "qtmrt.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <netdb.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <libxml/parser.h>
#include <libxml/tree.h>

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static float lef32(const uint8_t *p)
{
    uint32_t u = le32(p);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* ---- parameters ---------------------------------------------------------- */

static void xml_quiet(void *user, const char *m, ...)
{
    (void)user;
    (void)m;
}

static void xml_quiet_structured(void *user, xmlErrorPtr e)
{
    (void)user;
    (void)e;
}

static const xmlNode *child(const xmlNode *n, const char *name)
{
    for (const xmlNode *c = n ? n->children : NULL; c; c = c->next)
        if (c->type == XML_ELEMENT_NODE && !xmlStrcmp(c->name, BAD_CAST name))
            return c;
    return NULL;
}

/* An element's text, trimmed, into out: its length, or -1 when it does not
 * fit (or the element has none). */
static int text_of(const xmlNode *n, char *out, size_t cap)
{
    if (!n)
        return -1;
    xmlChar *s = xmlNodeGetContent(n);
    if (!s)
        return -1;
    const char *a = (const char *)s;
    while (*a == ' ' || *a == '\t' || *a == '\r' || *a == '\n')
        a++;
    size_t m = strlen(a);
    while (m && (a[m - 1] == ' ' || a[m - 1] == '\t' || a[m - 1] == '\r' || a[m - 1] == '\n'))
        m--;
    int r = -1;
    if (m < cap) {
        memcpy(out, a, m);
        out[m] = '\0';
        r = (int)m;
    }
    xmlFree(s);
    return r;
}

/* An attribute of n as unsigned, or a child element of that name: 0, or
 * -1 when neither is a number. */
static int uint_of(const xmlNode *n, const char *name, uint32_t *out)
{
    char v[32] = "";
    xmlChar *a = xmlGetProp(n, BAD_CAST name);
    if (a) {
        snprintf(v, sizeof v, "%s", (const char *)a);
        xmlFree(a);
    } else if (text_of(child(n, name), v, sizeof v) < 0) {
        return -1;
    }
    char *e;
    unsigned long u = strtoul(v, &e, 10);
    if (!v[0] || *e || v[0] == '-' || u > 0xffffffffUL)
        return -1;
    *out = (uint32_t)u;
    return 0;
}

/* A Name attribute into out (trimmed): 0, -1 too long, 1 none. */
static int name_of(const xmlNode *n, char *out, size_t cap)
{
    xmlChar *a = xmlGetProp(n, BAD_CAST "Name");
    if (!a)
        return 1;
    const char *s = (const char *)a;
    while (*s == ' ')
        s++;
    size_t m = strlen(s);
    while (m && s[m - 1] == ' ')
        m--;
    int r = m < cap ? 0 : -1;
    if (!r) {
        memcpy(out, s, m);
        out[m] = '\0';
    }
    xmlFree(a);
    return r;
}

/* One Segment element into sk, then (nested layout) its child segments,
 * depth first without recursion: a hostile document's depth costs no
 * stack. */
static int take_segments(const xmlNode *first, int nested, qrt_skeleton *sk, char *msg,
                         size_t cap)
{
    const xmlNode *n = first, *top = first ? first->parent : NULL;
    while (n) {
        if (n->type == XML_ELEMENT_NODE && !xmlStrcmp(n->name, BAD_CAST "Segment")) {
            if (sk->n_segments == QRT_SEGMENTS_MAX) {
                snprintf(msg, cap, "parameters: skeleton '%s': more than %d segments", sk->name,
                         QRT_SEGMENTS_MAX);
                return -1;
            }
            int k = sk->n_segments;
            int r = name_of(n, sk->segment[k], GB_LABEL_MAX);
            if (r < 0) {
                snprintf(msg, cap, "parameters: skeleton '%s': segment %d: a name of %d bytes "
                         "or more",
                         sk->name, k + 1, GB_LABEL_MAX);
                return -1;
            }
            if (r > 0)
                snprintf(sk->segment[k], GB_LABEL_MAX, "*%d", k);
            if (uint_of(n, "ID", &sk->id[k]) != 0) {
                snprintf(msg, cap, "parameters: skeleton '%s': segment '%s' without its ID",
                         sk->name, sk->segment[k]);
                return -1;
            }
            for (int j = 0; j < k; j++)
                if (sk->id[j] == sk->id[k]) {
                    snprintf(msg, cap, "parameters: skeleton '%s': segments '%s' and '%s' have "
                             "ID %u",
                             sk->name, sk->segment[j], sk->segment[k], sk->id[k]);
                    return -1;
                }
            sk->n_segments++;
            if (nested && n->children) {
                n = n->children;
                continue;
            }
        }
        /* the next sibling, else (nested) the next of an ancestor below
         * the container */
        while (n && !n->next) {
            if (!nested)
                return 0;
            n = n->parent;
            if (n == top)
                return 0;
        }
        n = n ? n->next : NULL;
    }
    return 0;
}

static int take_skeletons(const xmlNode *sks, qrt_params *w, char *msg, size_t cap)
{
    for (const xmlNode *c = sks->children; c; c = c->next) {
        if (c->type != XML_ELEMENT_NODE || xmlStrcmp(c->name, BAD_CAST "Skeleton") != 0)
            continue;
        if (w->n_skeletons == QRT_SKELETONS_MAX) {
            snprintf(msg, cap, "parameters: more than %d skeletons", QRT_SKELETONS_MAX);
            return -1;
        }
        qrt_skeleton *sk = &w->skeleton[w->n_skeletons];
        int r = name_of(c, sk->name, sizeof sk->name);
        if (r < 0) {
            snprintf(msg, cap, "parameters: skeleton %d: a name of %d bytes or more",
                     w->n_skeletons + 1, GB_LABEL_MAX);
            return -1;
        }
        if (r > 0)
            snprintf(sk->name, sizeof sk->name, "*%d", w->n_skeletons);
        w->n_skeletons++;
        /* 1.21 on: Segments holds the root segment, children nested;
         * before: the segments listed in the Skeleton, Parent_ID beside */
        const xmlNode *segs = child(c, "Segments");
        if (segs ? take_segments(segs->children, 1, sk, msg, cap)
                 : take_segments(c->children, 0, sk, msg, cap))
            return -1;
    }
    return 0;
}

/* A child element's text as a finite number: 0, or -1 (absent, not a
 * number). */
static int number_of(const xmlNode *n, const char *name, double *out)
{
    char v[64];
    if (text_of(child(n, name), v, sizeof v) <= 0)
        return -1;
    char *e;
    double d = strtod(v, &e);
    if (*e || !isfinite(d))
        return -1;
    *out = d;
    return 0;
}

/* The Force element: its units, then each Plate (the first
 * QRT_PLATES_MAX taken, all counted): id (Plate_ID, or Force_Plate_Index
 * before protocol 1.8), Frequency, Name, the corners of Location. */
static int take_plates(const xmlNode *force, qrt_params *w, char *msg, size_t cap)
{
    char v[GB_LABEL_MAX];
    if (text_of(child(force, "Unit_Length"), v, sizeof v) > 0) {
        if (!strcmp(v, "mm"))
            w->force_m = 1e-3;
        else if (!strcmp(v, "cm"))
            w->force_m = 1e-2;
        else if (!strcmp(v, "m"))
            w->force_m = 1.0;
        else {
            snprintf(msg, cap, "parameters: Force/Unit_Length '%s' is none of mm, cm, m", v);
            return -1;
        }
    }
    if (text_of(child(force, "Unit_Force"), v, sizeof v) > 0 && strcmp(v, "N") != 0) {
        snprintf(msg, cap, "parameters: Force/Unit_Force '%s' is not N", v);
        return -1;
    }
    for (const xmlNode *c = force->children; c; c = c->next) {
        if (c->type != XML_ELEMENT_NODE || xmlStrcmp(c->name, BAD_CAST "Plate") != 0)
            continue;
        int k = w->plates_total++;
        if (k >= QRT_PLATES_MAX)
            continue;
        qrt_plate *pl = &w->plate[k];
        if (uint_of(c, "Plate_ID", &pl->id) != 0 && uint_of(c, "Force_Plate_Index", &pl->id) != 0) {
            snprintf(msg, cap, "parameters: force plate %d without its Plate_ID", k + 1);
            return -1;
        }
        for (int j = 0; j < k; j++)
            if (w->plate[j].id == pl->id) {
                snprintf(msg, cap, "parameters: force plates %d and %d have Plate_ID %u", j + 1,
                         k + 1, pl->id);
                return -1;
            }
        if (number_of(c, "Frequency", &pl->rate_hz) != 0 || !(pl->rate_hz > 0 && pl->rate_hz <= 1e5)) {
            snprintf(msg, cap, "parameters: force plate %u: no Frequency in (0, 100000] Hz", pl->id);
            return -1;
        }
        int r = text_of(child(c, "Name"), pl->name, sizeof pl->name);
        if (r <= 0)
            snprintf(pl->name, sizeof pl->name, "#%u", pl->id);
        const xmlNode *loc = child(c, "Location");
        int have = loc != NULL;
        for (int q = 0; q < 4 && have; q++) {
            char cn[16];
            snprintf(cn, sizeof cn, "Corner%d", q + 1);
            const xmlNode *cr = child(loc, cn);
            for (int a = 0; a < 3 && have; a++) {
                const char ax[2] = { (char)('X' + a), '\0' };
                double d = NAN;
                have = cr && number_of(cr, ax, &d) == 0;
                pl->corners[3 * q + a] = d * w->force_m;
            }
        }
        if (!have)
            for (int q = 0; q < 12; q++)
                pl->corners[q] = NAN;
        w->n_plates++;
    }
    return 0;
}

int qrt_parse_params(const char *xml, size_t n, int want, qrt_params *p, char *msg, size_t cap)
{
    /* the packet's NUL terminator (and any padding after it) is not XML */
    size_t len = strnlen(xml, n);
    if (len > 0x7fffffff) {
        snprintf(msg, cap, "parameters of %zu bytes: too large", len);
        return -1;
    }
    xmlGenericErrorFunc old_g = xmlGenericError;
    void *old_gc = xmlGenericErrorContext;
    xmlStructuredErrorFunc old_s = xmlStructuredError;
    void *old_sc = xmlStructuredErrorContext;
    xmlSetGenericErrorFunc(NULL, xml_quiet);
    xmlSetStructuredErrorFunc(NULL, xml_quiet_structured);
    int rc = -1;
    /* 16 kB of labels: off the stack */
    qrt_params *w = malloc(sizeof *w);
    /* no network, no entities, no DTD: the server's data only */
    xmlDocPtr doc = w ? xmlReadMemory(xml, (int)len, "QTM parameters", NULL,
                                      XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING)
                      : NULL;
    if (!w) {
        snprintf(msg, cap, "out of memory");
        goto out;
    }
    if (!doc) {
        const xmlError *xe = xmlGetLastError();
        snprintf(msg, cap, "parameters not XML: %s", xe && xe->message ? xe->message : "");
        size_t m = strlen(msg);
        while (m && (msg[m - 1] == '\n' || msg[m - 1] == ' ' || msg[m - 1] == ':'))
            msg[--m] = '\0';
        goto out;
    }
    memset(w, 0, sizeof *w);
    w->rate_hz = NAN;
    w->up_axis = -1;
    w->up_sign = 1;
    const xmlNode *root = xmlDocGetRootElement(doc);
    if (!root || xmlStrncmp(root->name, BAD_CAST "QTM_Parameters", 14) != 0) {
        snprintf(msg, cap, "parameters: the root element is <%s>, not <QTM_Parameters_Ver_...>",
                 root ? (const char *)root->name : "");
        goto out;
    }
    char v[GB_LABEL_MAX];
    const xmlNode *gen = child(root, "General");
    if (gen && text_of(child(gen, "Frequency"), v, sizeof v) > 0) {
        char *e;
        double f = strtod(v, &e);
        if (*e || !(f > 0 && f <= 1e5)) {
            snprintf(msg, cap, "parameters: General/Frequency '%s' is no rate in (0, 100000] Hz",
                     v);
            goto out;
        }
        w->rate_hz = f;
    }
    const xmlNode *force = child(root, "Force");
    w->force_m = 1e-3; /* QTM's unit when Force says none */
    if (force && take_plates(force, w, msg, cap) != 0)
        goto out;
    const xmlNode *sks = child(root, "Skeletons");
    if (sks && take_skeletons(sks, w, msg, cap) != 0)
        goto out;
    if ((want & QRT_WANT_SKELETON) && !sks) {
        snprintf(msg, cap, "parameters: no Skeletons element (QTM sent no skeleton settings)");
        goto out;
    }
    const xmlNode *d3 = child(root, "The_3D");
    if (!d3 && (want & QRT_WANT_3D)) {
        snprintf(msg, cap, "parameters: no The_3D element (QTM sent no 3D settings)");
        goto out;
    }
    if (d3 && text_of(child(d3, "AxisUpwards"), v, sizeof v) > 0) {
        /* "+Z", "-Y", ... */
        const char *a = v;
        int sign = 1;
        if (*a == '+' || *a == '-')
            sign = *a++ == '-' ? -1 : 1;
        int ax = (a[0] | 0x20) - 'x';
        if (a[0] == '\0' || a[1] != '\0' || ax < 0 || ax > 2) {
            snprintf(msg, cap, "parameters: The_3D/AxisUpwards '%s' is none of +X ... -Z", v);
            goto out;
        }
        w->up_axis = ax;
        w->up_sign = sign;
    }
    long declared = -1;
    if (d3 && text_of(child(d3, "Labels"), v, sizeof v) > 0) {
        char *e;
        declared = strtol(v, &e, 10);
        if (*e || declared < 0) {
            snprintf(msg, cap, "parameters: The_3D/Labels '%s' is no count", v);
            goto out;
        }
    }
    for (const xmlNode *c = d3 ? d3->children : NULL; c; c = c->next) {
        if (c->type != XML_ELEMENT_NODE || xmlStrcmp(c->name, BAD_CAST "Label") != 0)
            continue;
        if (w->n_labels == GB_MARKERS_MAX) {
            snprintf(msg, cap, "parameters: more than %d labelled markers", GB_MARKERS_MAX);
            goto out;
        }
        const xmlNode *nm = child(c, "Name");
        int l = text_of(nm, w->label[w->n_labels], GB_LABEL_MAX);
        if (l < 0 && nm) {
            snprintf(msg, cap, "parameters: label %d: a name of %d bytes or more", w->n_labels + 1,
                     GB_LABEL_MAX);
            goto out;
        }
        /* the data's markers come in the labels' order: one without a
         * name still holds its place */
        if (l <= 0)
            snprintf(w->label[w->n_labels], GB_LABEL_MAX, "*%d", w->n_labels);
        w->n_labels++;
    }
    if (declared >= 0 && declared != w->n_labels) {
        snprintf(msg, cap, "parameters: The_3D/Labels says %ld, %d Label elements follow",
                 declared, w->n_labels);
        goto out;
    }
    *p = *w;
    rc = 0;
out:
    xmlFreeDoc(doc);
    free(w);
    xmlSetGenericErrorFunc(old_gc, old_g);
    xmlSetStructuredErrorFunc(old_sc, old_s);
    return rc;
}

/* ---- data ---------------------------------------------------------------- */

enum {
    COMP_3D = 1,
    COMP_3D_NO_LABELS = 2,
    COMP_FORCE = 4,
    COMP_3D_RES = 9,
    COMP_3D_NO_LABELS_RES = 10,
    COMP_SKELETON = 18
};

/* A data packet's first component of a type in want (bit 1 << type):
 * 1 with its body (after its 8-byte header) in *c, *len and its type;
 * 0 when the packet has none (*seen: a bit per type it has); -1 with the
 * reason (a header or a component that overruns the packet). The packet:
 * i64 timestamp (us), u32 frame number, u32 component count, then per
 * component u32 size (its header included), u32 type, its data. */
static int component(const uint8_t *body, size_t n, uint32_t want, const uint8_t **c, size_t *len,
                     uint32_t *type, uint32_t *seen, char *msg, size_t cap)
{
    *seen = 0;
    if (n < 16) {
        snprintf(msg, cap, "data packet of %zu bytes: shorter than its header (16)", n);
        return -1;
    }
    uint32_t count = le32(body + 12);
    size_t at = 16;
    for (uint32_t k = 0; k < count; k++) {
        if (n - at < 8) {
            snprintf(msg, cap, "data packet: component %u of %u starts past its end", k + 1,
                     count);
            return -1;
        }
        uint32_t size = le32(body + at), t = le32(body + at + 4);
        if (size < 8 || size > n - at) {
            snprintf(msg, cap, "data packet: component %u (type %u) of %u bytes overruns the "
                     "packet's %zu",
                     k + 1, t, size, n - at);
            return -1;
        }
        uint32_t bit = t < 32 ? 1u << t : 0;
        *seen |= bit;
        if (want & bit) {
            *c = body + at + 8;
            *len = size - 8;
            *type = t;
            return 1;
        }
        at += size;
    }
    return 0;
}

int qrt_parse_data(const uint8_t *body, size_t n, int n_labels, qrt_frame *f, char *msg,
                   size_t cap)
{
    const uint8_t *c;
    size_t cn;
    uint32_t type, seen;
    int r = component(body, n, 1u << COMP_3D | 1u << COMP_3D_RES, &c, &cn, &type, &seen, msg,
                      cap);
    if (r < 0)
        return -1;
    if (r == 0) {
        if (!(seen & (1u << COMP_3D_NO_LABELS | 1u << COMP_3D_NO_LABELS_RES)))
            return 1;
        snprintf(msg, cap, "data packet: unlabelled 3D markers only (identify the markers in "
                 "QTM: an AIM model)");
        return -1;
    }
    /* u32 marker count, u16 2D drop rate, u16 2D out-of-sync rate (QTM's
     * 2D statistics), then f32 x y z (mm) per marker, and f32 residual
     * with type 9 */
    size_t stride = type == COMP_3D ? 12 : 16;
    if (cn < 8) {
        snprintf(msg, cap, "data packet: 3D component of %zu bytes: no marker count", cn + 8);
        return -1;
    }
    uint32_t m = le32(c);
    if (m != (uint32_t)n_labels) {
        snprintf(msg, cap, "data packet: %u markers, the parameters label %d (the labels "
                 "have changed)",
                 m, n_labels);
        return -1;
    }
    if ((cn - 8) / stride < m) {
        snprintf(msg, cap, "data packet: %u markers do not fit the 3D component's %zu bytes", m,
                 cn + 8);
        return -1;
    }
    c += 8;
    for (uint32_t i = 0; i < m; i++, c += stride)
        for (int a = 0; a < 3; a++) {
            float v = lef32(c + 4 * a);
            f->xyz[i][a] = isfinite(v) ? (double)v * 1e-3 : NAN;
        }
    f->timestamp_us = (int64_t)((uint64_t)le32(body) | (uint64_t)le32(body + 4) << 32);
    f->number = le32(body + 8);
    f->n_markers = (int)m;
    return 0;
}

int qrt_parse_skeleton(const uint8_t *body, size_t n, int which, const qrt_skeleton *sk,
                       qrt_frame *f, char *msg, size_t cap)
{
    const uint8_t *c;
    size_t cn;
    uint32_t type, seen;
    int r = component(body, n, 1u << COMP_SKELETON, &c, &cn, &type, &seen, msg, cap);
    if (r <= 0)
        return r < 0 ? -1 : 1;
    /* u32 skeletons; each: u32 segments, then per segment u32 id, f32 x y
     * z (mm), f32 qx qy qz qw */
    const uint8_t *end = c + cn;
    if (cn < 4) {
        snprintf(msg, cap, "data packet: skeleton component of %zu bytes: no count", cn + 8);
        return -1;
    }
    uint32_t ns = le32(c);
    c += 4;
    if ((uint32_t)which >= ns) {
        snprintf(msg, cap, "data packet: %u skeletons, not skeleton %d (the skeletons have "
                 "changed)",
                 ns, which + 1);
        return -1;
    }
    for (int i = 0; i < sk->n_segments; i++)
        f->xyz[i][0] = f->xyz[i][1] = f->xyz[i][2] = NAN;
    for (uint32_t s = 0; s <= (uint32_t)which; s++) {
        if (end - c < 4) {
            snprintf(msg, cap, "data packet: skeleton %u of %u past the component's end", s + 1,
                     ns);
            return -1;
        }
        uint32_t m = le32(c);
        c += 4;
        if ((size_t)(end - c) / 32 < m) {
            snprintf(msg, cap, "data packet: skeleton %u's %u segments do not fit the "
                     "component's %zu bytes",
                     s + 1, m, cn + 8);
            return -1;
        }
        if (s != (uint32_t)which) {
            c += 32 * (size_t)m;
            continue;
        }
        for (uint32_t j = 0; j < m; j++, c += 32) {
            uint32_t id = le32(c);
            int slot = -1;
            for (int q = 0; q < sk->n_segments && slot < 0; q++)
                if (sk->id[q] == id)
                    slot = q;
            if (slot < 0) {
                snprintf(msg, cap, "data packet: skeleton '%s' has no segment of id %u (the "
                         "skeletons have changed)",
                         sk->name, id);
                return -1;
            }
            for (int a = 0; a < 3; a++) {
                float v = lef32(c + 4 + 4 * a);
                f->xyz[slot][a] = isfinite(v) ? (double)v * 1e-3 : NAN;
            }
        }
    }
    f->timestamp_us = (int64_t)((uint64_t)le32(body) | (uint64_t)le32(body + 4) << 32);
    f->number = le32(body + 8);
    f->n_markers = sk->n_segments;
    return 0;
}

int qrt_parse_force(const uint8_t *body, size_t n, const qrt_params *p, qrt_force *f, char *msg,
                    size_t cap)
{
    const uint8_t *c;
    size_t cn;
    uint32_t type, seen;
    int r = component(body, n, 1u << COMP_FORCE, &c, &cn, &type, &seen, msg, cap);
    if (r <= 0)
        return r < 0 ? -1 : 1;
    for (int k = 0; k < QRT_PLATES_MAX; k++)
        f->plate[k].n = 0;
    /* u32 plates; each: u32 id, u32 force count, u32 force number (of its
     * first), then per force f32 Fx Fy Fz, Mx My Mz, the application
     * point x y z */
    if (cn < 4) {
        snprintf(msg, cap, "data packet: force component of %zu bytes: no plate count", cn + 8);
        return -1;
    }
    const uint8_t *end = c + cn;
    uint32_t np = le32(c);
    c += 4;
    for (uint32_t q = 0; q < np; q++) {
        if (end - c < 12) {
            snprintf(msg, cap, "data packet: force plate %u of %u past the component's end",
                     q + 1, np);
            return -1;
        }
        uint32_t id = le32(c), cnt = le32(c + 4), num = le32(c + 8);
        c += 12;
        if ((size_t)(end - c) / 36 < cnt) {
            snprintf(msg, cap, "data packet: force plate %u's %u samples do not fit the "
                     "component's %zu bytes",
                     id, cnt, cn + 8);
            return -1;
        }
        int k = -1;
        for (int j = 0; j < p->n_plates && k < 0; j++)
            if (p->plate[j].id == id)
                k = j;
        if (k >= 0) {
            uint32_t skip = cnt > QRT_FORCE_SAMPLES_MAX ? cnt - QRT_FORCE_SAMPLES_MAX : 0;
            f->plate[k].n = (int)(cnt - skip);
            f->plate[k].first = num + skip;
            for (uint32_t i = skip; i < cnt; i++) {
                const uint8_t *v = c + 36 * (size_t)i;
                float *o = f->plate[k].v[i - skip];
                for (int a = 0; a < 3; a++) {
                    o[a] = lef32(v + 4 * a);
                    o[3 + a] = (float)((double)lef32(v + 24 + 4 * a) * p->force_m);
                }
            }
        }
        c += 36 * (size_t)cnt;
    }
    return 0;
}

/* ---- connection ---------------------------------------------------------- */

int qrt_parse_address(const char *s, char *host, size_t host_cap, int *port, char *msg,
                      size_t cap)
{
    const char *colon, *h = s;
    size_t hl;
    if (*s == '[') {
        const char *e = strchr(s, ']');
        if (!e || (e[1] && e[1] != ':')) {
            snprintf(msg, cap, "'%s': [IPv6]:PORT", s);
            return -1;
        }
        h = s + 1;
        hl = (size_t)(e - h);
        colon = e[1] ? e + 1 : NULL;
    } else {
        colon = strchr(s, ':');
        if (colon && strchr(colon + 1, ':')) /* a bare IPv6 address */
            colon = NULL;
        hl = colon ? (size_t)(colon - s) : strlen(s);
    }
    if (hl == 0 || hl >= host_cap) {
        snprintf(msg, cap, "'%s': no host, or a host name too long", s);
        return -1;
    }
    long pv = QRT_PORT;
    if (colon) {
        char *e;
        pv = strtol(colon + 1, &e, 10);
        if (!colon[1] || *e || pv < 1 || pv > 65535) {
            snprintf(msg, cap, "'%s': the port must be 1 to 65535", s);
            return -1;
        }
    }
    memcpy(host, h, hl);
    host[hl] = '\0';
    *port = (int)pv;
    return 0;
}

static double mono(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int poll_ms(double left_s)
{
    return left_s <= 0 ? 0 : left_s > 3600 ? 3600000 : (int)ceil(left_s * 1e3);
}

void qrt_close(qrt_conn *c)
{
    if (c->fd >= 0)
        close(c->fd);
    c->fd = -1;
    free(c->buf);
    c->buf = NULL;
    c->cap = c->have = c->used = 0;
}

int qrt_send(qrt_conn *c, const char *text, char *msg, size_t cap)
{
    size_t len = strlen(text) + 1, total = 8 + len;
    uint8_t pk[512];
    if (total > sizeof pk) {
        snprintf(msg, cap, "command '%.40s...' too long", text);
        return -1;
    }
    for (int i = 0; i < 4; i++) {
        pk[i] = (uint8_t)(total >> 8 * i);
        pk[4 + i] = (uint8_t)((unsigned)QRT_COMMAND >> 8 * i);
    }
    memcpy(pk + 8, text, len);
    for (size_t off = 0; off < total;) {
        ssize_t w = send(c->fd, pk + off, total - off, MSG_NOSIGNAL);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            snprintf(msg, cap, "sending '%s': %s", text, strerror(errno));
            return -1;
        }
        off += (size_t)w;
    }
    return 0;
}

int qrt_recv(qrt_conn *c, double timeout_s, int *type, const uint8_t **body, size_t *n,
             char *msg, size_t cap)
{
    if (c->used) {
        memmove(c->buf, c->buf + c->used, c->have - c->used);
        c->have -= c->used;
        c->used = 0;
    }
    double deadline = mono() + timeout_s;
    for (;;) {
        if (c->have >= 8) {
            uint32_t size = le32(c->buf);
            if (size < 8 || size > QRT_PACKET_MAX) {
                uint32_t be = (uint32_t)c->buf[0] << 24 | (uint32_t)c->buf[1] << 16 |
                              (uint32_t)c->buf[2] << 8 | c->buf[3];
                if (be >= 8 && be <= QRT_PACKET_MAX)
                    snprintf(msg, cap, "the server speaks big endian: connect to QTM's "
                             "little-endian port (%d by default)", QRT_PORT);
                else
                    snprintf(msg, cap, "a packet of %u bytes (type %u): not QTM RT", size,
                             le32(c->buf + 4));
                return -1;
            }
            if (c->have >= size) {
                *type = (int)le32(c->buf + 4);
                *body = c->buf + 8;
                *n = size - 8;
                c->used = size;
                return 1;
            }
            if (size > c->cap) {
                uint8_t *nb = realloc(c->buf, size);
                if (!nb) {
                    snprintf(msg, cap, "out of memory for a packet of %u bytes", size);
                    return -1;
                }
                c->buf = nb;
                c->cap = size;
            }
        }
        struct pollfd pf = { .fd = c->fd, .events = POLLIN };
        int pr = poll(&pf, 1, poll_ms(deadline - mono()));
        if (pr < 0 && errno == EINTR)
            return 0;
        if (pr < 0) {
            snprintf(msg, cap, "poll: %s", strerror(errno));
            return -1;
        }
        if (pr == 0)
            return 0;
        ssize_t r = recv(c->fd, c->buf + c->have, c->cap - c->have, 0);
        if (r < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK))
            continue;
        if (r < 0) {
            snprintf(msg, cap, "receive: %s", strerror(errno));
            return -1;
        }
        if (r == 0) {
            snprintf(msg, cap, "the server closed the connection%s",
                     c->have ? " in the middle of a packet" : "");
            return -1;
        }
        c->have += (size_t)r;
    }
}

/* The answer to a command: the next packet of type want, or an Error
 * (events and data in between are skipped: a measurement may run). 0
 * with its body in *b, *n (valid until the next receive), -1 with the
 * reason; what names "no " what within the time. */
static int answer(qrt_conn *c, double timeout_s, int want, const char *what,
                  const uint8_t **b, size_t *n, char *msg, size_t cap)
{
    double deadline = mono() + timeout_s;
    for (;;) {
        int type;
        double left = deadline - mono();
        int r = left > 0 ? qrt_recv(c, left, &type, b, n, msg, cap) : 0;
        if (r < 0)
            return -1;
        if (r == 0) {
            if (mono() < deadline)
                continue; /* a signal: the wait goes on (answers are short) */
            snprintf(msg, cap, "no %s within %.0f s", what, timeout_s);
            return -1;
        }
        if (type == QRT_ERROR) {
            size_t l = strnlen((const char *)*b, *n);
            snprintf(msg, cap, "QTM: %.*s", (int)(l < 300 ? l : 300), (const char *)*b);
            return -1;
        }
        if (type == want)
            return 0;
    }
}

/* A Command answer's text into out. */
static int answer_text(qrt_conn *c, double timeout_s, char *out, size_t out_cap, char *msg,
                       size_t cap)
{
    const uint8_t *b;
    size_t n;
    if (answer(c, timeout_s, QRT_COMMAND, "answer", &b, &n, msg, cap) != 0)
        return -1;
    snprintf(out, out_cap, "%.*s", (int)strnlen((const char *)b, n), (const char *)b);
    return 0;
}

int qrt_connect(qrt_conn *c, const char *host, int port, double timeout_s, char *msg, size_t cap)
{
    memset(c, 0, sizeof *c);
    c->fd = -1;
    char ps[16];
    snprintf(ps, sizeof ps, "%d", port);
    struct addrinfo hints, *ai = NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_socktype = SOCK_STREAM;
    int g = getaddrinfo(host, ps, &hints, &ai);
    if (g != 0) {
        snprintf(msg, cap, "%s: %s", host, gai_strerror(g));
        return -1;
    }
    double deadline = mono() + timeout_s;
    snprintf(msg, cap, "%s:%d: no address", host, port);
    for (struct addrinfo *a = ai; a && c->fd < 0; a = a->ai_next) {
        int fd = socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
        if (fd < 0)
            continue;
        int fl = fcntl(fd, F_GETFL);
        fcntl(fd, F_SETFL, fl | O_NONBLOCK);
        int r = connect(fd, a->ai_addr, a->ai_addrlen), e = errno;
        if (r < 0 && e == EINPROGRESS) {
            struct pollfd pf = { .fd = fd, .events = POLLOUT };
            int pr;
            do
                pr = poll(&pf, 1, poll_ms(deadline - mono()));
            while (pr < 0 && errno == EINTR && mono() < deadline);
            socklen_t sl = sizeof e;
            if (pr > 0 && getsockopt(fd, SOL_SOCKET, SO_ERROR, &e, &sl) == 0)
                r = e ? -1 : 0;
            else
                e = pr == 0 ? ETIMEDOUT : errno;
        }
        if (r == 0) {
            fcntl(fd, F_SETFL, fl);
            c->fd = fd;
        } else {
            snprintf(msg, cap, "%s:%d: %s", host, port, strerror(e));
            close(fd);
        }
    }
    freeaddrinfo(ai);
    if (c->fd < 0)
        return -1;
    c->cap = 64 * 1024;
    c->buf = malloc(c->cap);
    if (!c->buf) {
        snprintf(msg, cap, "out of memory");
        qrt_close(c);
        return -1;
    }
    char text[256], why[300];
    double left = deadline - mono();
    if (answer_text(c, left > 1 ? left : 1, text, sizeof text, why, sizeof why) != 0) {
        snprintf(msg, cap, "%s:%d: no QTM greeting: %s", host, port, why);
        qrt_close(c);
        return -1;
    }
    if (strncasecmp(text, "QTM RT Interface connected", 26) != 0) {
        snprintf(msg, cap, "%s:%d: greeted with '%.80s', not QTM RT's", host, port, text);
        qrt_close(c);
        return -1;
    }
    left = deadline - mono();
    if (qrt_send(c, "Version " QRT_VERSION, why, sizeof why) != 0 ||
        answer_text(c, left > 1 ? left : 1, text, sizeof text, why, sizeof why) != 0 ||
        strncasecmp(text, "Version set to", 14) != 0) {
        snprintf(msg, cap, "%s:%d: protocol version " QRT_VERSION ": %s", host, port,
                 strncasecmp(text, "Version set to", 14) ? why : text);
        qrt_close(c);
        return -1;
    }
    return 0;
}

int qrt_get_params(qrt_conn *c, double timeout_s, int want, qrt_params *p, char *msg,
                   size_t cap)
{
    char cmd[64];
    snprintf(cmd, sizeof cmd, "GetParameters General%s%s%s", want & QRT_WANT_3D ? " 3D" : "",
             want & QRT_WANT_SKELETON ? " Skeleton" : "", want & QRT_WANT_FORCE ? " Force" : "");
    const uint8_t *b;
    size_t n;
    if (qrt_send(c, cmd, msg, cap) != 0 ||
        answer(c, timeout_s, QRT_XML, "parameters", &b, &n, msg, cap) != 0)
        return -1;
    return qrt_parse_params((const char *)b, n, want, p, msg, cap);
}
