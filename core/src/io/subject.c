/* Vicon subject parameters: Nexus's .mp text and the .vsk XML (parsed by
 * libxml2, a well-kept parser of a standard format; the .mp's
 * "$Name = value" lines are read here). See gait/subject.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <libxml/parser.h>
#include <libxml/tree.h>

#include "gait/subject.h"
#include "io/ioutil.h"

#define SUBJECT_MAX_BYTES ((size_t)16 << 20)

/* The parameters read, their unit's scale to SI and plausible range (in
 * the file's unit): a value outside is a typing error, not a walker. */
enum { P_MASS, P_HEIGHT, P_LEG_L, P_LEG_R, P_KNEE_L, P_KNEE_R, P_ANKLE_L, P_ANKLE_R, P_MARKER, P_N };
static const struct {
    const char *name;
    double scale, lo, hi;
    const char *unit;
} params[P_N] = {
    /* the ranges the trial keeps (gait_trial_set_measures, _set_subject) */
    [P_MASS] = {"Bodymass", 1.0, 20.0, 300.0, "kg"},
    [P_HEIGHT] = {"Height", 1e-3, 500.0, 2500.0, "mm"},
    [P_LEG_L] = {"LeftLegLength", 1e-3, 300.0, 1400.0, "mm"},
    [P_LEG_R] = {"RightLegLength", 1e-3, 300.0, 1400.0, "mm"},
    [P_KNEE_L] = {"LeftKneeWidth", 1e-3, 40.0, 250.0, "mm"},
    [P_KNEE_R] = {"RightKneeWidth", 1e-3, 40.0, 250.0, "mm"},
    [P_ANKLE_L] = {"LeftAnkleWidth", 1e-3, 30.0, 200.0, "mm"},
    [P_ANKLE_R] = {"RightAnkleWidth", 1e-3, 30.0, 200.0, "mm"},
    [P_MARKER] = {"MarkerDiameter", 1e-3, 3.0, 50.0, "mm"},
};

static void unknown(gait_subject_params *p)
{
    memset(p, 0, sizeof *p);
    p->mass_kg = p->height_m = NAN;
    gait_trial_measures_unknown(&p->measures);
}

static double *slot(gait_subject_params *p, int q)
{
    switch (q) {
    case P_MASS: return &p->mass_kg;
    case P_HEIGHT: return &p->height_m;
    case P_LEG_L: return &p->measures.leg_length_m[0];
    case P_LEG_R: return &p->measures.leg_length_m[1];
    case P_KNEE_L: return &p->measures.knee_width_m[0];
    case P_KNEE_R: return &p->measures.knee_width_m[1];
    case P_ANKLE_L: return &p->measures.ankle_width_m[0];
    case P_ANKLE_R: return &p->measures.ankle_width_m[1];
    default: return &p->measures.marker_diameter_m;
    }
}

/* One NAME = value: ignored when the name is none of ours; 0 Nexus's "not
 * measured"; else checked and stored. */
static int take(gait_subject_params *p, const char *name, size_t nlen, const char *val, size_t vlen,
                const char *file, long line, gait_error *err)
{
    int q = 0;
    while (q < P_N && !(strlen(params[q].name) == nlen && !strncasecmp(params[q].name, name, nlen)))
        q++;
    if (q == P_N)
        return GAIT_OK;
    while (vlen && (*val == ' ' || *val == '\t')) {
        val++;
        vlen--;
    }
    double v;
    int r = gait_io_field_number(val, vlen, &v);
    if (r <= 0 || !isfinite(v))
        return gait_error_set(err, GAIT_EFORMAT, "%s:%ld: %s: '%.*s' is not a number", file, line,
                              params[q].name, (int)(vlen > 40 ? 40 : vlen), val);
    p->n_read++;
    if (v == 0.0) /* Nexus leaves what was not measured at 0 */
        return GAIT_OK;
    if (!(v >= params[q].lo && v <= params[q].hi))
        return gait_error_set(err, GAIT_EFORMAT,
                              "%s:%ld: %s %g %s is outside %g..%g %s: a typing error? (not used)",
                              file, line, params[q].name, v, params[q].unit, params[q].lo,
                              params[q].hi, params[q].unit);
    *slot(p, q) = v * params[q].scale;
    return GAIT_OK;
}

/* .mp: "$Name = value" per line; other lines (blank, comments, Nexus's
 * own headers) are not ours. */
static int parse_mp(const char *text, size_t len, const char *name, gait_subject_params *p,
                    gait_error *err)
{
    gait_io_lines c;
    gait_io_lines_init(&c, text, len);
    const char *s;
    size_t n;
    while (gait_io_next_line(&c, &s, &n)) {
        const char *e = s + n, *eq = memchr(s, '=', n);
        while (s < e && (*s == ' ' || *s == '\t'))
            s++;
        if (!eq || s >= eq || *s != '$')
            continue;
        const char *k = s + 1, *ke = eq;
        while (ke > k && (ke[-1] == ' ' || ke[-1] == '\t'))
            ke--;
        int rc = take(p, k, (size_t)(ke - k), eq + 1, (size_t)(e - (eq + 1)), name, (long)c.line, err);
        if (rc != GAIT_OK)
            return rc;
    }
    return GAIT_OK;
}

/* libxml2 reports its errors through this thread's handlers (its global
 * state is per thread): while a .vsk is parsed they are ours, silent (the
 * core never writes to stderr), and note an allocation failure wherever
 * libxml2 met it (its last error may be a later one). */
typedef struct vsk_errors {
    int oom;
} vsk_errors;

static void vsk_structured(void *user, xmlErrorPtr e)
{
    vsk_errors *v = user;
    if (e && (e->code == XML_ERR_NO_MEMORY || e->domain == XML_FROM_MEMORY))
        v->oom = 1;
}

static void vsk_generic(void *user, const char *msg, ...)
{
    (void)user;
    (void)msg;
}

/* .vsk: every Parameter or StaticParameter element, at any depth (the
 * subject's KinematicModel/Parameters in Nexus's files). Iterative, so a
 * deeply nested file cannot exhaust the stack. */
static int parse_vsk(const char *text, size_t len, const char *name, gait_subject_params *p,
                     gait_error *err)
{
    if (len > (size_t)0x7fffffff)
        return gait_error_set(err, GAIT_ERANGE, "%s: too large for a .vsk", name);
    vsk_errors ve = {0};
    xmlGenericErrorFunc old_g = xmlGenericError;
    void *old_gc = xmlGenericErrorContext;
    xmlStructuredErrorFunc old_s = xmlStructuredError;
    void *old_sc = xmlStructuredErrorContext;
    xmlSetGenericErrorFunc(NULL, vsk_generic);
    xmlSetStructuredErrorFunc(&ve, vsk_structured);
    int rc = GAIT_OK;
    xmlDocPtr doc = NULL;
    xmlNodePtr n = NULL;
    xmlParserCtxtPtr ctx = xmlNewParserCtxt();
    if (!ctx) {
        rc = gait_error_set(err, GAIT_ENOMEM, "%s: out of memory (XML parser)", name);
        goto out;
    }
    /* no network, no entity substitution, no DTD loading: a file's data only */
    doc = xmlCtxtReadMemory(ctx, text, (int)len, name, NULL, XML_PARSE_NONET);
    if (!doc || ve.oom) {
        const xmlError *xe = xmlCtxtGetLastError(ctx);
        char msg[200] = "not well-formed";
        if (xe && xe->message) {
            snprintf(msg, sizeof msg, "%s", xe->message);
            size_t m = strlen(msg);
            while (m && (msg[m - 1] == '\n' || msg[m - 1] == ' '))
                msg[--m] = '\0';
        }
        if (ve.oom)
            rc = gait_error_set(err, GAIT_ENOMEM, "%s: out of memory (XML parser)", name);
        else
            rc = gait_error_set(err, GAIT_EFORMAT, "%s:%d: not a .vsk (XML): %s", name,
                                xe ? xe->line : 0, msg);
        goto out;
    }
    n = xmlDocGetRootElement(doc);
    while (n && rc == GAIT_OK) {
        if (n->type == XML_ELEMENT_NODE &&
            (!xmlStrcmp(n->name, BAD_CAST "Parameter") || !xmlStrcmp(n->name, BAD_CAST "StaticParameter"))) {
            xmlChar *k = xmlGetProp(n, BAD_CAST "NAME"), *v = xmlGetProp(n, BAD_CAST "VALUE");
            if (ve.oom) /* an attribute lost to memory, not to the file */
                rc = gait_error_set(err, GAIT_ENOMEM, "%s: out of memory (XML parser)", name);
            else if (k && v)
                rc = take(p, (const char *)k, strlen((const char *)k), (const char *)v,
                          strlen((const char *)v), name, xmlGetLineNo(n), err);
            xmlFree(k);
            xmlFree(v);
        }
        /* depth first: child, else next sibling, else the next of an ancestor */
        if (n->children && n->type == XML_ELEMENT_NODE) {
            n = n->children;
            continue;
        }
        while (n && !n->next)
            n = n->parent && n->parent->type == XML_ELEMENT_NODE ? n->parent : NULL;
        if (n)
            n = n->next;
    }
out:
    xmlFreeDoc(doc);
    xmlFreeParserCtxt(ctx);
    xmlSetGenericErrorFunc(old_gc, old_g);
    xmlSetStructuredErrorFunc(old_sc, old_s);
    return rc;
}

int gait_subject_params_read_mem(const void *buf, size_t len, const char *name,
                                 gait_subject_params *out, gait_error *err)
{
    if (!out || (!buf && len))
        return gait_error_set(err, GAIT_EINVAL, "gait_subject_params_read_mem: NULL argument");
    if (!name)
        name = "(memory)";
    if (len > SUBJECT_MAX_BYTES)
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu bytes, more than a subject file holds (%zu)",
                              name, len, SUBJECT_MAX_BYTES);
    char *text = gait_io_strndup(buf, len);
    if (!text)
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    gait_subject_params p;
    unknown(&p);
    /* a UTF-8 byte order mark (Windows editors write one) is not text */
    const size_t bom = len >= 3 && !memcmp(text, "\xef\xbb\xbf", 3) ? 3 : 0;
    size_t i = bom;
    while (i < len && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r' || text[i] == '\n'))
        i++;
    p.vsk = i < len && text[i] == '<';
    int rc = p.vsk ? parse_vsk(text + bom, len - bom, name, &p, err)
                   : parse_mp(text + bom, len - bom, name, &p, err);
    free(text);
    if (rc != GAIT_OK)
        return rc;
    if (!p.n_read)
        return gait_error_set(err, GAIT_ENODATA,
                              "%s: no subject parameter (Bodymass, LeftLegLength, LeftKneeWidth, ...) "
                              "in this %s", name, p.vsk ? ".vsk" : ".mp");
    *out = p;
    return GAIT_OK;
}

int gait_subject_params_read(const char *path, gait_subject_params *out, gait_error *err)
{
    if (!path || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_subject_params_read: NULL argument");
    unsigned char *buf = NULL;
    size_t len = 0;
    int rc = gait_io_slurp(path, SUBJECT_MAX_BYTES, &buf, &len, err);
    if (rc != GAIT_OK)
        return rc;
    rc = gait_subject_params_read_mem(buf, len, path, out, err);
    free(buf);
    return rc;
}

void gait_subject_params_apply(const gait_subject_params *p, gait_trial *t)
{
    if (!p || !t)
        return;
    gait_trial_measures m;
    gait_trial_measures_get(t, &m);
    for (int s = 0; s < 2; s++) {
        if (isfinite(p->measures.leg_length_m[s]))
            m.leg_length_m[s] = p->measures.leg_length_m[s];
        if (isfinite(p->measures.knee_width_m[s]))
            m.knee_width_m[s] = p->measures.knee_width_m[s];
        if (isfinite(p->measures.ankle_width_m[s]))
            m.ankle_width_m[s] = p->measures.ankle_width_m[s];
    }
    if (isfinite(p->measures.marker_diameter_m))
        m.marker_diameter_m = p->measures.marker_diameter_m;
    gait_trial_set_measures(t, &m);
    double mass, height;
    gait_trial_subject(t, &mass, &height);
    gait_trial_set_subject(t, isfinite(p->mass_kg) ? p->mass_kg : mass,
                           isfinite(p->height_m) ? p->height_m : height);
}
