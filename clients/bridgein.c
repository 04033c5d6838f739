/* The text stream of `gait bridge` (see bridgein.h). Hand-written: one
 * line of a few dozen numbers per frame at up to 1 kHz, parsed in place
 * without allocating; strtod does the numbers. */
#include "bridgein.h"

#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

static int fail(char *msg, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int fail(char *msg, size_t cap, const char *fmt, ...)
{
    if (msg && cap) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(msg, cap, fmt, ap);
        va_end(ap);
    }
    return -1;
}

/* the line without its end (\n, \r\n) */
static size_t trim_end(const char *s, size_t len)
{
    while (len && (s[len - 1] == '\n' || s[len - 1] == '\r'))
        len--;
    return len;
}

int gb_skip(const char *line, size_t len)
{
    len = trim_end(line, len);
    size_t i = 0;
    while (i < len && (line[i] == ' ' || line[i] == '\t'))
        i++;
    return i == len || line[i] == '#';
}

/* Fields of a line: [b, e) pairs, blanks around each trimmed. With sep
 * ' ' a field is a run of non-blanks. At most cap; the count (cap + 1
 * when there are more). */
static int split(const char *s, size_t len, char sep, size_t *b, size_t *e, int cap)
{
    int n = 0;
    size_t i = 0;
    if (sep == ' ') {
        while (i < len) {
            while (i < len && (s[i] == ' ' || s[i] == '\t'))
                i++;
            if (i == len)
                break;
            size_t a = i;
            while (i < len && s[i] != ' ' && s[i] != '\t')
                i++;
            if (n == cap)
                return cap + 1;
            b[n] = a;
            e[n++] = i;
        }
        return n;
    }
    for (;;) {
        size_t a = i;
        while (i < len && s[i] != sep)
            i++;
        size_t z = i;
        while (a < z && (s[a] == ' ' || s[a] == '\t'))
            a++;
        while (z > a && (s[z - 1] == ' ' || s[z - 1] == '\t'))
            z--;
        if (n == cap)
            return cap + 1;
        b[n] = a;
        e[n++] = z;
        if (i == len)
            return n;
        i++; /* past the separator: a trailing one makes an empty last field */
    }
}

/* case-insensitive equality of s[0..n) and the NUL-terminated w */
static int eq(const char *s, size_t n, const char *w)
{
    size_t k = 0;
    for (; k < n && w[k]; k++)
        if (tolower((unsigned char)s[k]) != tolower((unsigned char)w[k]))
            return 0;
    return k == n && !w[k];
}

/* a coordinate column: NAME followed by one of . _ : and the axis; the
 * axis (0..2) and NAME's length, or -1 */
static int coord_col(const char *s, size_t l, size_t *name_len)
{
    if (l < 3 || (s[l - 2] != '.' && s[l - 2] != '_' && s[l - 2] != ':'))
        return -1;
    char a = (char)tolower((unsigned char)s[l - 1]);
    *name_len = l - 2;
    return a == 'x' ? 0 : a == 'y' ? 1 : a == 'z' ? 2 : -1;
}

/* force_l, cop_l, force_r, cop_r, plateN_force, plateN_cop (N 1..8):
 * item * 6 + kind * 3, or -1 */
static int force_of(const char *s, size_t l)
{
    static const char *const names[4] = { "force_l", "cop_l", "force_r", "cop_r" };
    for (int k = 0; k < 4; k++)
        if (eq(s, l, names[k]))
            return (k / 2) * 6 + (k % 2) * 3;
    for (int p = 0; p < GB_PLATES; p++) {
        char nm[2][24];
        snprintf(nm[0], sizeof nm[0], "plate%d_force", p + 1);
        snprintf(nm[1], sizeof nm[1], "plate%d_cop", p + 1);
        for (int k = 0; k < 2; k++)
            if (eq(s, l, nm[k]))
                return (2 + p) * 6 + k * 3;
    }
    return -1;
}

/* the name of force column value q (item * 6 + kind * 3 + axis) */
static void force_name(int q, char *out, size_t cap)
{
    int item = q / 6, kind = q % 6 < 3;
    if (item < 2)
        snprintf(out, cap, "%s_%c.%c", kind ? "force" : "cop", item ? 'r' : 'l', "xyz"[q % 3]);
    else
        snprintf(out, cap, "plate%d_%s.%c", item - 1, kind ? "force" : "cop", "xyz"[q % 3]);
}

static int joint_of(const char *s, size_t l)
{
    for (int k = 0; k < gait_v1_JOINT_COUNT; k++)
        if (eq(s, l, gait_proto_joint_name((gait_v1_Joint)k)))
            return k;
    return -1;
}

/* case-sensitive equality of s[0..n) and the label w */
static int same_label(const char *s, size_t n, const char *w)
{
    return strlen(w) == n && !memcmp(s, w, n);
}

int gb_header(gb_format *f, const char *line, size_t len, char *msg, size_t cap)
{
    memset(f, 0, sizeof *f);
    f->time_col = -1;
    f->scale = 1.0;
    len = trim_end(line, len);
    if (len > GB_LINE_MAX)
        return fail(msg, cap, "header longer than %d bytes", GB_LINE_MAX);
    f->sep = memchr(line, ',', len) ? ',' : memchr(line, ';', len) ? ';'
             : memchr(line, '\t', len) ? '\t' : ' ';
    size_t b[GB_COLS_MAX], e[GB_COLS_MAX];
    int n = split(line, len, f->sep, b, e, GB_COLS_MAX);
    if (n > GB_COLS_MAX)
        return fail(msg, cap, "header: more than %d columns (time, frame and 3 per joint or "
                              "marker, %d markers at most)",
                    GB_COLS_MAX, GB_MARKERS_MAX);
    /* joints, unless no column names one: then markers */
    f->markers = 1;
    for (int c = 0; c < n && f->markers; c++) {
        size_t nl;
        if (coord_col(line + b[c], e[c] - b[c], &nl) >= 0 && joint_of(line + b[c], nl) >= 0)
            f->markers = 0;
    }
    f->n_items = f->markers ? 0 : gait_v1_JOINT_COUNT;
    unsigned char seen[GB_ITEMS_MAX]; /* axes named, bit per axis */
    memset(seen, 0, sizeof seen);
    int frame_col = -1;
    unsigned char fseen[GB_FORCE_ITEMS] = { 0 }; /* force columns named, bit per value */
    for (int c = 0; c < n; c++) {
        const char *s = line + b[c];
        size_t l = e[c] - b[c];
        f->item[c] = -1;
        f->axis[c] = -1;
        f->fvalue[c] = -1;
        if (eq(s, l, "time") || eq(s, l, "t") || eq(s, l, "time_s")) {
            if (f->time_col >= 0)
                return fail(msg, cap, "header: column %d '%.*s': a second time column", c + 1,
                            (int)l, s);
            f->time_col = c;
            continue;
        }
        if (eq(s, l, "frame")) {
            if (frame_col >= 0)
                return fail(msg, cap, "header: column %d: a second frame column", c + 1);
            frame_col = c;
            continue;
        }
        size_t nl = 0;
        int ax = coord_col(s, l, &nl), j = -1;
        int fo = ax >= 0 ? force_of(s, nl) : -1;
        if (fo >= 0) {
            int v = fo + ax, side = v / 6;
            if (fseen[side] & (1u << (v % 6)))
                return fail(msg, cap, "header: column %d '%.*s' repeats a column", c + 1, (int)l,
                            s);
            fseen[side] |= (unsigned char)(1u << (v % 6));
            f->fvalue[c] = (signed char)v;
            continue;
        }
        if (ax >= 0 && !f->markers)
            j = joint_of(s, nl);
        else if (ax >= 0 && nl > 0) {
            if (nl >= GB_LABEL_MAX)
                return fail(msg, cap, "header: column %d: a marker's label longer than %d bytes",
                            c + 1, GB_LABEL_MAX - 1);
            for (int k = 0; k < f->n_items && j < 0; k++)
                if (same_label(s, nl, f->label[k]))
                    j = k;
            if (j < 0) {
                if (f->n_items == GB_MARKERS_MAX)
                    return fail(msg, cap, "header: column %d: more than %d markers", c + 1,
                                GB_MARKERS_MAX);
                j = f->n_items++;
                memcpy(f->label[j], s, nl);
                f->label[j][nl] = '\0';
            }
        }
        if (j < 0)
            return fail(msg, cap,
                        "header: column %d '%.*s' is not time, frame or JOINT.x|y|z (joints: "
                        "pelvis, spine_mid, neck, head, shoulder_l|r, hip_l|r, knee_l|r, "
                        "ankle_l|r, heel_l|r, toe_l|r, pelvis_up; or markers, MARKER.x|y|z, "
                        "when no column names a joint)",
                        c + 1, l > 64 ? 64 : (int)l, s);
        if (seen[j] & (1u << ax))
            return fail(msg, cap, "header: column %d '%.*s' repeats a column", c + 1, (int)l, s);
        seen[j] |= (unsigned char)(1u << ax);
        f->item[c] = (short)j;
        f->axis[c] = (signed char)ax;
    }
    for (int j = 0; j < f->n_items; j++) {
        if (seen[j] == 7) {
            if (!f->markers)
                f->joint_mask |= 1u << j;
        } else if (seen[j]) {
            return fail(msg, cap, "header: %s lacks its %s column",
                        f->markers ? f->label[j] : gait_proto_joint_name((gait_v1_Joint)j),
                        !(seen[j] & 1) ? "x" : !(seen[j] & 2) ? "y" : "z");
        }
    }
    if (!f->markers ? !f->joint_mask : !f->n_items)
        return fail(msg, cap, "header: no joint or marker column (NAME.x, NAME.y, NAME.z)");
    for (int side = 0; side < GB_FORCE_ITEMS; side++) {
        if (fseen[side] == 0x3f)
            f->force_sides |= 1u << side;
        else if (fseen[side] && side < 2)
            return fail(msg, cap, "header: the %s foot's force lacks a column (force_%c.x|y|z "
                                  "and cop_%c.x|y|z together)",
                        side ? "right" : "left", side ? 'r' : 'l', side ? 'r' : 'l');
        else if (fseen[side])
            return fail(msg, cap, "header: plate %d lacks a column (plate%d_force.x|y|z and "
                                  "plate%d_cop.x|y|z together)",
                        side - 1, side - 1, side - 1);
    }
    f->n_cols = n;
    return 0;
}

int gb_row_parse(const gb_format *f, const char *line, size_t len, gb_row *r, char *msg,
                 size_t cap)
{
    len = trim_end(line, len);
    if (len > GB_LINE_MAX)
        return fail(msg, cap, "longer than %d bytes", GB_LINE_MAX);
    size_t b[GB_COLS_MAX], e[GB_COLS_MAX];
    int n = split(line, len, f->sep, b, e, GB_COLS_MAX);
    if (n != f->n_cols)
        return fail(msg, cap, "%s%d fields, the header has %d", n > GB_COLS_MAX ? "more than " : "",
                    n > GB_COLS_MAX ? GB_COLS_MAX : n, f->n_cols);
    r->t = NAN;
    r->valid_mask = 0;
    r->force_mask = 0;
    for (int j = 0; j < f->n_items; j++)
        r->xyz[j][0] = r->xyz[j][1] = r->xyz[j][2] = NAN;
    for (int q = 0; q < 6 * GB_FORCE_ITEMS; q++)
        r->force[q / 6][q % 6] = NAN;
    for (int c = 0; c < n; c++) {
        if (f->item[c] < 0 && c != f->time_col && f->fvalue[c] < 0)
            continue; /* the frame column */
        const char *s = line + b[c];
        size_t l = e[c] - b[c];
        double v = NAN;
        if (l && !eq(s, l, "nan") && !eq(s, l, "-")) {
            char buf[64], *end = NULL;
            if (l >= sizeof buf)
                return fail(msg, cap, "field %d is %zu characters long", c + 1, l);
            memcpy(buf, s, l);
            buf[l] = '\0';
            v = strtod(buf, &end);
            if (end != buf + l || !isfinite(v)) {
                char col[GB_LABEL_MAX + 8] = "time";
                if (f->fvalue[c] >= 0)
                    force_name(f->fvalue[c], col, sizeof col);
                else if (c != f->time_col)
                    snprintf(col, sizeof col, "%s.%c",
                             f->markers ? f->label[f->item[c]]
                                        : gait_proto_joint_name((gait_v1_Joint)f->item[c]),
                             "xyz"[f->axis[c]]);
                return fail(msg, cap, "field %d (%s) '%s' is not a finite number", c + 1, col, buf);
            }
        }
        if (c == f->time_col) {
            if (!isfinite(v))
                return fail(msg, cap, "field %d: no time", c + 1);
            r->t = v;
        } else if (f->fvalue[c] >= 0) {
            /* newtons as given; the centre of pressure in the positions' unit */
            int q = f->fvalue[c];
            r->force[q / 6][q % 6] = q % 6 < 3 ? v : v * f->scale;
        } else {
            r->xyz[f->item[c]][f->axis[c]] = v * f->scale;
        }
    }
    for (int j = 0; !f->markers && j < gait_v1_JOINT_COUNT; j++)
        if ((f->joint_mask & (1u << j)) && isfinite(r->xyz[j][0]) && isfinite(r->xyz[j][1]) &&
            isfinite(r->xyz[j][2]))
            r->valid_mask |= 1u << j;
    for (int side = 0; side < GB_FORCE_ITEMS; side++) {
        int ok = (f->force_sides >> side) & 1u;
        for (int q = 0; ok && q < 6; q++)
            ok = isfinite(r->force[side][q]);
        if (ok)
            r->force_mask |= 1u << side;
    }
    return 0;
}
