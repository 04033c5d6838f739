/* Hip centre and subject measurement options (kinopts.h). */
#include "kinopts.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <ctype.h>
#include <dirent.h>
#include <strings.h>
#include <sys/stat.h>
#include <errno.h>
#include <string.h>
#include <unistd.h>

#include "commands.h" /* gc_parse_choice */
#include "ddsclient.h" /* gc_json_str, gc_json_num */
#include "gait/io.h"

/* "V" or "L,R" in [lo, hi] metres into out[0], out[1]; -1 when malformed */
static int parse_pair(const char *s, double lo, double hi, double out[2])
{
    char *end;
    double a = strtod(s, &end), b = a;
    if (end == s)
        return -1;
    if (*end == ',') {
        const char *r = end + 1;
        b = strtod(r, &end);
        if (end == r)
            return -1;
    }
    if (*end || !(a >= lo && a <= hi) || !(b >= lo && b <= hi))
        return -1;
    out[0] = a;
    out[1] = b;
    return 0;
}

int gc_kin_option(const char *cmd, int argc, char **argv, int *i, gait_kin_options *o)
{
    /* each with an example of its own within its range */
    static const struct {
        const char *name;
        double lo, hi;
        const char *example;
    } pairs[] = {{"--leg-length", 0.3, 1.4, "0.86,0.87"}, {"--knee-width", 0.04, 0.25, "0.102,0.104"},
                 {"--ankle-width", 0.03, 0.20, "0.072,0.070"}, {"--marker-diameter", 0.003, 0.05, "0.014"}};
    static const char *const angles[] = {"--thigh-rotation", "--shank-rotation", "--foot-offset"};
    const char *a = argv[*i];
    if (!strcmp(a, "--foot-flat")) {
        o->foot_flat = 1;
        return 1;
    }
    if (!strcmp(a, "--events")) {
        /* the order of gait_event_method */
        static const char *const names[] = { "auto", "coord", "velocity", "force", "file" };
        int k;
        if (gc_parse_choice(*i + 1 < argc ? argv[*i + 1] : "", names, 5, &k, "--events", cmd))
            return -1;
        o->events = (gait_event_method)k;
        ++*i;
        return 1;
    }
    for (int k = 0; k < 3; k++) {
        if (strcmp(a, angles[k]))
            continue;
        double p[2];
        if (*i + 1 >= argc || parse_pair(argv[*i + 1], -90.0, 90.0, p) != 0) {
            fprintf(stderr, "gait %s: %s DEG[,DEG] (left[,right]), degrees in -90..90 (e.g. "
                            "8.5,-3), not '%s'\n", cmd, a, *i + 1 < argc ? argv[*i + 1] : "");
            return -1;
        }
        ++*i;
        double *dst = k == 0 ? o->thigh_rotation_deg : k == 1 ? o->shank_rotation_deg : o->foot_offset_deg;
        dst[0] = p[0];
        dst[1] = p[1];
        return 1;
    }
    int q = -1;
    for (int k = 0; k < 4; k++)
        if (!strcmp(a, pairs[k].name))
            q = k;
    if (q < 0 && strcmp(a, "--hjc"))
        return 0;
    if (*i + 1 >= argc) {
        fprintf(stderr, "gait %s: %s needs a value\n", cmd, a);
        return -1;
    }
    const char *v = argv[++*i];
    if (q < 0) {
        int h = !strcmp(v, "auto") ? GAIT_HJC_AUTO
              : !strcmp(v, "harrington") ? GAIT_HJC_HARRINGTON
              : !strcmp(v, "davis") ? GAIT_HJC_DAVIS
              : !strcmp(v, "hara") ? GAIT_HJC_HARA : -1;
        if (h < 0) {
            fprintf(stderr, "gait %s: --hjc auto|harrington|davis|hara, not '%s'\n", cmd, v);
            return -1;
        }
        o->hjc = (gait_hjc_method)h;
        return 1;
    }
    double p[2];
    if (parse_pair(v, pairs[q].lo, pairs[q].hi, p) != 0 || (q == 3 && strchr(v, ','))) {
        fprintf(stderr, "gait %s: %s %s, metres in %g..%g (e.g. %s), not '%s'\n", cmd, a,
                q == 3 ? "M" : "M[,M] (left[,right])", pairs[q].lo, pairs[q].hi, pairs[q].example, v);
        return -1;
    }
    double *dst = q == 0 ? o->leg_length_m : q == 1 ? o->knee_width_m : q == 2 ? o->ankle_width_m : NULL;
    if (dst) {
        dst[0] = p[0];
        dst[1] = p[1];
    } else {
        o->marker_radius_m = 0.5 * p[0];
    }
    return 1;
}

const char *gc_centre_name(gait_centre_method m)
{
    switch (m) {
    case GAIT_CENTRE_MEDIAL: return "medial";
    case GAIT_CENTRE_CHORD: return "chord";
    case GAIT_CENTRE_FUNCTIONAL: return "functional";
    case GAIT_CENTRE_STATIC: return "static";
    case GAIT_CENTRE_MARKER: break;
    }
    return "marker";
}

static void sides(FILE *f, const double v[2])
{
    fputs("{\"left\":", f);
    for (int s = 0; s < 2; s++) {
        if (s)
            fputs(",\"right\":", f);
        if (isfinite(v[s]))
            fprintf(f, "%.4f", v[s]);
        else
            fputs("null", f);
    }
    fputc('}', f);
}

const char *gc_foot_axis(size_t n, size_t n_no_heel, size_t n_levelled)
{
    if (!n)
        return "none";
    if (!n_no_heel)
        return "heel";
    if (n_no_heel == n && n_levelled == n)
        return "ankle_toe_levelled";
    if (n_no_heel == n && !n_levelled)
        return "ankle_toe";
    return "mixed";
}

void gc_centres_json(FILE *f, const gait_kin_centres *c, const char *foot, int mixed)
{
    gait_kin_centres none;
    if (!c) {
        memset(&none, 0, sizeof none);
        for (int s = 0; s < 2; s++)
            none.leg_length_m[s] = none.knee_width_m[s] = none.ankle_width_m[s] =
                none.thigh_rotation_deg[s] = none.shank_rotation_deg[s] = NAN;
    }
    const gait_kin_centres *k = c ? c : &none;
    fprintf(f, "{\"hip\":\"%s\",\"knee\":[\"%s\",\"%s\"],\"ankle\":[\"%s\",\"%s\"],\"leg_length_m\":",
            !c ? "none" : k->hip == GAIT_HJC_HARRINGTON ? "harrington"
                        : k->hip == GAIT_HJC_DAVIS     ? "davis"
                        : k->hip == GAIT_HJC_HARA      ? "hara" : "recorded",
            gc_centre_name(k->knee[0]), gc_centre_name(k->knee[1]), gc_centre_name(k->ankle[0]),
            gc_centre_name(k->ankle[1]));
    sides(f, k->leg_length_m);
    const struct {
        const char *key;
        const double *v;
    } rows[] = {{"knee_width_m", k->knee_width_m},
                {"ankle_width_m", k->ankle_width_m},
                {"thigh_rotation_deg", k->thigh_rotation_deg},
                {"shank_rotation_deg", k->shank_rotation_deg}};
    for (size_t q = 0; q < sizeof rows / sizeof rows[0]; q++) {
        fprintf(f, ",\"%s\":", rows[q].key);
        sides(f, rows[q].v);
    }
    fprintf(f, ",\"foot\":\"%s\",\"mixed\":%s}", foot ? foot : "none", mixed ? "true" : "false");
}

const char *gc_result_foot_axis(const gait_kin_result *k)
{
    size_t n = gait_kin_result_n_strides(k), nh = 0, nl = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned fl = gait_kin_result_stride(k, i)->quality.flags;
        nh += (fl & GAIT_STRIDE_NO_HEEL) != 0;
        nl += (fl & GAIT_STRIDE_FOOT_FLAT) != 0;
    }
    return gc_foot_axis(n, nh, nl);
}

void gc_result_centres_json(FILE *f, const gait_kin_result *k)
{
    gait_kin_centres c;
    gait_kin_result_centres(k, &c);
    gc_centres_json(f, &c, gc_result_foot_axis(k), 0);
}

const char *gc_hip_name(int hip)
{
    return hip == GAIT_HJC_HARRINGTON ? "Harrington"
           : hip == GAIT_HJC_DAVIS    ? "Davis"
           : hip == GAIT_HJC_HARA     ? "Hara"
                                      : "recorded";
}

void gc_result_centres_line(FILE *f, const gait_kin_result *k)
{
    gait_kin_centres c;
    gait_kin_result_centres(k, &c);
    fprintf(f, "joint centres: hip %s, knee %s / %s, ankle %s / %s (left / right); foot axis %s\n",
            gc_hip_name(c.hip), gc_centre_name(c.knee[0]), gc_centre_name(c.knee[1]), gc_centre_name(c.ankle[0]),
            gc_centre_name(c.ankle[1]), gc_result_foot_axis(k));
}

/* ---- a session's static trial ---------------------------------------------- */

int gc_static_option(const char *cmd, int argc, char **argv, int *i, const char *name,
                     gc_static *st)
{
    /* the subject file's option: name with "static" read "subject-file" */
    char twin[64] = "";
    const char *at = strstr(name, "static");
    if (at)
        snprintf(twin, sizeof twin, "%.*ssubject-file%s", (int)(at - name), name, at + 6);
    int sub = twin[0] && !strcmp(argv[*i], twin);
    if (!sub && strcmp(argv[*i], name))
        return 0;
    if (*i + 1 >= argc || !argv[*i + 1][0]) {
        fprintf(stderr, "gait %s: %s needs a file (%s)\n", cmd, argv[*i],
                sub ? "the subject's .mp or .vsk" : "the session's standing trial");
        return -1;
    }
    if (sub)
        st->sub_path = argv[++*i];
    else
        st->path = argv[++*i];
    return 1;
}

/* Whether a file name (no folder) reads like a static trial's: "static"
 * anywhere, or "cal" as a word at the start ("Cal 01.c3d", "cal_1.c3d"),
 * case-insensitive, a .c3d file. */
static int static_name(const char *n)
{
    char low[256];
    size_t k = 0;
    for (; n[k] && k + 1 < sizeof low; k++)
        low[k] = (char)tolower((unsigned char)n[k]);
    low[k] = '\0';
    if (k < 5 || strcmp(low + k - 4, ".c3d"))
        return 0;
    return strstr(low, "static") || (!strncmp(low, "cal", 3) && !isalpha((unsigned char)low[3]));
}

static int subject_apply(const char *cmd, gc_static *st, gait_kin_options *o, const char *walk);

int gc_static_apply(const char *cmd, gc_static *st, gait_kin_options *o, const char *walk)
{
    int src = subject_apply(cmd, st, o, walk);
    if (src)
        return src;
    if (!st->path)
        return 0;
    if (!strcmp(st->path, "auto")) {
        char why[512];
        if (!walk || gc_static_find(walk, st->found, sizeof st->found, why, sizeof why) != 0) {
            /* the walk without one, said */
            fprintf(stderr, "gait %s: --static auto: %s; the walk's own measurements used\n", cmd,
                    walk ? why : "no trial");
            return 0;
        }
        st->path = st->found;
    }
    gait_trial *t = NULL;
    gait_error e = {0};
    int in = gc_input_file(cmd, st->path, "the static trial");
    if (in)
        return in; /* 4 no such file, 1 not one that can be read */
    if (gait_trial_read(st->path, &t, &e) != 0 ||
        gait_kin_static_calibrate(t, o, &st->cal, &e) != 0) {
        fprintf(stderr, "gait %s: static trial: %s\n", cmd, e.msg);
        gait_trial_free(t);
        return 1; /* GAIT_EXIT_FAIL */
    }
    gait_trial_free(t);
    gait_kin_static_apply(&st->cal, o);
    st->done = 1;
    return 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

void gc_session_free(char **v, int n)
{
    for (int i = 0; v && i < n; i++)
        free(v[i]);
    free(v);
}

/* path appended to v (n of cap): 0, -1 over cap or out of memory */
static int push_path(char ***v, int *n, int *room, int cap, const char *path)
{
    if (*n >= cap)
        return -1;
    if (*n == *room) {
        int nr = *room ? 2 * *room : 16;
        char **nv = realloc(*v, (size_t)nr * sizeof *nv);
        if (!nv)
            return -1;
        *v = nv;
        *room = nr;
    }
    if (!((*v)[*n] = strdup(path)))
        return -1;
    (*n)++;
    return 0;
}

/* The files of a session folder by kind. */
enum { F_WALK, F_STATIC, F_MP, F_VSK };
static int file_kind(const char *name, int kind)
{
    size_t len = strlen(name);
    switch (kind) {
    case F_MP: return len > 3 && !strcasecmp(name + len - 3, ".mp");
    case F_VSK: return len > 4 && !strcasecmp(name + len - 4, ".vsk");
    case F_STATIC: return static_name(name);
    }
    return len >= 5 && !strcasecmp(name + len - 4, ".c3d") && !static_name(name);
}

/* The files of folder dir of a kind (F_*: walks, the .c3d files not named
 * like a static; statics; .mp; .vsk), but skip, appended to v sorted by
 * name: 0, -1 the folder unreadable (errno), -2 over cap or out of
 * memory. */
static int session_files(const char *dir, int kind, const char *skip, char ***v, int *n, int *room,
                         int cap)
{
    DIR *d = opendir(dir[0] ? dir : "/");
    if (!d)
        return -1;
    const int first = *n;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (!file_kind(e->d_name, kind) || (skip && !strcmp(e->d_name, skip)))
            continue;
        char path[4096];
        int pl = snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        if (pl < 0 || (size_t)pl >= sizeof path)
            continue; /* longer than PATH_MAX: no open() would take it */
        if (push_path(v, n, room, cap, path) != 0) {
            closedir(d);
            return -2;
        }
    }
    closedir(d);
    if (*n > first)
        qsort(*v + first, (size_t)(*n - first), sizeof **v, cmp_str);
    return 0;
}

/* The one file of a kind beside walk (kinds tried in turn: the first
 * that has any decides): 0 and its path in out, -1 and why; *none 1 when
 * there was none at all. */
static int find_beside(const char *walk, const int *kinds, int n_kinds, const char *what,
                       const char *option, char *out, size_t cap, char *why, size_t wcap, int *none)
{
    char dir[4096];
    const char *slash = strrchr(walk, '/');
    if (slash)
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - walk), walk);
    else
        snprintf(dir, sizeof dir, ".");
    char **v = NULL;
    int n = 0, room = 0, rc = 0;
    for (int k = 0; k < n_kinds && rc == 0 && n == 0; k++)
        rc = session_files(dir, kinds[k], slash ? slash + 1 : walk, &v, &n, &room, 1024);
    *none = rc == 0 && n == 0;
    if (rc == -1)
        snprintf(why, wcap, "%s: %s", dir, strerror(errno));
    else if (rc == -2)
        snprintf(why, wcap, "%s: too many %s files, or out of memory", dir, what);
    else if (n == 1)
        snprintf(out, cap, "%s", v[0]);
    else if (n == 0)
        snprintf(why, wcap, "no %s beside %s (in %s)", what, walk, dir);
    else
        snprintf(why, wcap, "%d %ss beside %s (%s, %s%s): name one with %s FILE", n, what, walk,
                 strrchr(v[0], '/') + 1, strrchr(v[1], '/') + 1, n > 2 ? ", ..." : "", option);
    gc_session_free(v, n);
    return rc == 0 && n == 1 ? 0 : -1;
}

int gc_static_find(const char *walk, char *out, size_t cap, char *why, size_t wcap)
{
    static const int kinds[] = {F_STATIC};
    int none;
    return find_beside(walk, kinds, 1, "static trial", "--static", out, cap, why, wcap, &none);
}

/* The subject file into o where o has no measurement of its own (the
 * command line's win); the mass and height stay in st for the kinetics. */
static int subject_apply(const char *cmd, gc_static *st, gait_kin_options *o, const char *walk)
{
    const char *path = st->sub_path;
    int implied = !path && st->path && !strcmp(st->path, "auto");
    if (!path && !implied)
        return 0;
    if (implied || !strcmp(path, "auto")) {
        static const int kinds[] = {F_MP, F_VSK};
        char why[512];
        int none = 1;
        if (!walk || find_beside(walk, kinds, 2, "subject file (.mp, .vsk)", "--subject-file",
                                 st->sub_found, sizeof st->sub_found, why, sizeof why, &none) != 0) {
            /* --static auto looks for one quietly: a session need not have it */
            if (!implied || !none)
                fprintf(stderr, "gait %s: --subject-file auto: %s; the walk's own measurements "
                                "used\n", cmd, walk ? why : "no trial");
            return 0;
        }
        path = st->sub_found;
    }
    int in = gc_input_file(cmd, path, "the subject's parameters");
    if (in)
        return in; /* 4 no such file, 1 not one that can be read */
    gait_error e = {0};
    if (gait_subject_params_read(path, &st->sub, &e) != 0) {
        fprintf(stderr, "gait %s: subject file: %s\n", cmd, e.msg);
        return 1; /* GAIT_EXIT_FAIL */
    }
    st->sub_path = path;
    const gait_trial_measures *m = &st->sub.measures;
    for (int s = 0; s < 2; s++) {
        if (!isfinite(o->leg_length_m[s]))
            o->leg_length_m[s] = m->leg_length_m[s];
        if (!isfinite(o->knee_width_m[s]))
            o->knee_width_m[s] = m->knee_width_m[s];
        if (!isfinite(o->ankle_width_m[s]))
            o->ankle_width_m[s] = m->ankle_width_m[s];
    }
    if (!isfinite(o->marker_radius_m) && isfinite(m->marker_diameter_m))
        o->marker_radius_m = 0.5 * m->marker_diameter_m;
    st->sub_done = 1;
    return 0;
}

double gc_subject_mass(const gc_static *st)
{
    return st && st->sub_done ? st->sub.mass_kg : NAN;
}

double gc_subject_height(const gc_static *st)
{
    return st && st->sub_done ? st->sub.height_m : NAN;
}

static void num_or_null(FILE *f, double v)
{
    gc_json_num(f, "%.4f", v);
}

void gc_subject_json(FILE *f, const gc_static *st)
{
    if (!st || !st->sub_done) {
        fputs("null", f);
        return;
    }
    const gait_subject_params *p = &st->sub;
    fputs("{\"file\":", f);
    gc_json_str(f, st->sub_path);
    fprintf(f, ",\"format\":\"%s\",\"body_mass_kg\":", p->vsk ? "vsk" : "mp");
    num_or_null(f, p->mass_kg);
    fputs(",\"height_m\":", f);
    num_or_null(f, p->height_m);
    fputs(",\"leg_length_m\":", f);
    sides(f, p->measures.leg_length_m);
    fputs(",\"knee_width_m\":", f);
    sides(f, p->measures.knee_width_m);
    fputs(",\"ankle_width_m\":", f);
    sides(f, p->measures.ankle_width_m);
    fputs(",\"marker_diameter_m\":", f);
    num_or_null(f, p->measures.marker_diameter_m);
    fputc('}', f);
}

int gc_session_files(const char *cmd, char **in, int n_in, int cap, char ***out, int *n_out,
                     int *had_dir)
{
    char **v = NULL;
    int n = 0, room = 0;
    *had_dir = 0;
    for (int i = 0; i < n_in; i++) {
        struct stat sb;
        if (stat(in[i], &sb) != 0 || !S_ISDIR(sb.st_mode)) {
            if (push_path(&v, &n, &room, cap, in[i]) != 0)
                goto full;
            continue;
        }
        *had_dir = 1;
        int first = n, rc = session_files(in[i], F_WALK, NULL, &v, &n, &room, cap);
        if (rc == -2)
            goto full;
        if (rc == -1) {
            fprintf(stderr, "gait %s: %s: %s\n", cmd, in[i], strerror(errno));
            gc_session_free(v, n);
            return -1;
        }
        if (n == first) {
            fprintf(stderr, "gait %s: %s: no walk (.c3d not named like a static) in the folder\n",
                    cmd, in[i]);
            gc_session_free(v, n);
            return -1;
        }
    }
    *out = v;
    *n_out = n;
    return 0;
full:
    fprintf(stderr, "gait %s: more than %d trials, or out of memory\n", cmd, cap);
    gc_session_free(v, n);
    return -1;
}

int gc_kin_file_options(const char *cmd, const gait_kin_options *base, const gc_static *st,
                        const char *file, gait_kin_options *out, int *calibrated)
{
    *out = *base;
    if (calibrated)
        *calibrated = 0;
    if (!st || (!st->path && !st->sub_path))
        return 0;
    gc_static s = *st;
    int rc = gc_static_apply(cmd, &s, out, file);
    if (calibrated)
        *calibrated = s.done;
    return rc;
}

static void node_json(FILE *f, const double n[2][3])
{
    fputs("{\"left\":", f);
    for (int s = 0; s < 2; s++) {
        if (s)
            fputs(",\"right\":", f);
        if (isfinite(n[s][0]) && isfinite(n[s][1]) && isfinite(n[s][2]))
            fprintf(f, "[%.5f,%.5f,%.5f]", n[s][0], n[s][1], n[s][2]);
        else
            fputs("null", f);
    }
    fputc('}', f);
}

const char *gc_static_warning(unsigned w)
{
    switch (w) {
    case GAIT_STATIC_WIDTH_RANGE: return "a width from the medial markers implausible: not used";
    case GAIT_STATIC_FOOT_RANGE: return "a foot offset outside -5..40 deg: is the foot flat?";
    case GAIT_STATIC_WAND_RANGE: return "a wand rotation beyond 45 deg: is the wand in place?";
    case GAIT_STATIC_KAD_WIDTH:
        return "a knee alignment device without the knee or ankle width (--knee-width, "
               "--ankle-width): that centre not located";
    }
    return "";
}

const char *gc_static_axis_name(int axis, int brief)
{
    switch (axis) {
    case GAIT_STATIC_AXIS_MEDIAL: return brief ? "medial" : "medial markers";
    case GAIT_STATIC_AXIS_KAD: return "KAD";
    }
    return NULL;
}

static void axis_json(FILE *f, const int a[2])
{
    fputs("{\"left\":", f);
    for (int s = 0; s < 2; s++) {
        const char *n = a[s] == GAIT_STATIC_AXIS_MEDIAL ? "medial" : a[s] == GAIT_STATIC_AXIS_KAD ? "kad" : NULL;
        if (s)
            fputs(",\"right\":", f);
        if (n)
            fprintf(f, "\"%s\"", n);
        else
            fputs("null", f);
    }
    fputc('}', f);
}

void gc_static_rows(const gait_kin_static *c, gc_static_row rows[GC_STATIC_ROWS])
{
    const gc_static_row r[GC_STATIC_ROWS] = {
        {"knee_width_m", "knee width", NULL, "mm", c->measures.knee_width_m, 1e3, 1, 1},
        {"ankle_width_m", "ankle width", NULL, "mm", c->measures.ankle_width_m, 1e3, 1, 1},
        {"leg_length_m", "leg length", NULL, "mm", c->measures.leg_length_m, 1e3, 0, 0},
        {"thigh_rotation_deg", "thigh wand rotation", "posterior +", "deg", c->thigh_rotation_deg,
         1.0, 1, 1},
        {"shank_rotation_deg", "shank wand rotation", "posterior +", "deg", c->shank_rotation_deg,
         1.0, 1, 1},
        {"tibial_torsion_deg", "tibial torsion", "external +", "deg", c->tibial_torsion_deg, 1.0, 1,
         1},
        {"foot_offset_deg", c->foot_flat ? "foot offset, foot flat" : "foot offset", "ankle->toe line",
         "deg", c->foot_offset_deg, 1.0, 1, 1},
        {"heel_offset_deg", "heel offset", "heel->toe line", "deg", c->heel_offset_deg, 1.0, 1, 0},
        {"standing_hip_deg", "standing hip flexion", "against the pelvis", "deg", c->standing_hip_deg,
         1.0, 1, 0},
        {"standing_knee_deg", "standing knee flexion", NULL, "deg", c->standing_knee_deg, 1.0, 1, 0},
        {"standing_ankle_deg", "standing ankle", "dorsiflexion +", "deg", c->standing_ankle_deg, 1.0,
         1, 0},
        {"kad_arm_m", "KAD arm", "apex to marker", "mm", c->kad_arm_m, 1e3,
         isfinite(c->kad_arm_m[0]) || isfinite(c->kad_arm_m[1]), 0},
    };
    memcpy(rows, r, sizeof r);
}

void gc_static_cal_json(FILE *f, const char *path, const gait_kin_static *c, const gc_static *sub)
{
    fputs("{\"file\":", f);
    gc_json_str(f, path);
    fprintf(f, ",\"frames\":%zu,\"motion_mm\":%.2f,\"marker_diameter_m\":%.4f,\"foot_flat\":%s",
            c->n_frames, 1e3 * c->motion_m, 2.0 * c->marker_radius_m, c->foot_flat ? "true" : "false");
    gc_static_row rows[GC_STATIC_ROWS];
    gc_static_rows(c, rows);
    for (int q = 0; q < GC_STATIC_ROWS; q++) {
        fprintf(f, ",\"%s\":", rows[q].key);
        sides(f, rows[q].v);
    }
    fputs(",\"standing_pelvic_tilt_deg\":", f);
    num_or_null(f, c->standing_pelvic_tilt_deg);
    fputs(",\"knee_centre\":", f);
    axis_json(f, c->knee_axis);
    fputs(",\"ankle_centre\":", f);
    axis_json(f, c->ankle_axis);
    fputs(",\"knee_node_m\":", f);
    node_json(f, c->knee_node_m);
    fputs(",\"ankle_node_m\":", f);
    node_json(f, c->ankle_node_m);
    fputs(",\"warnings\":[", f);
    for (int q = 0, n = 0; q < GAIT_STATIC_N_WARNINGS; q++)
        if (c->warnings & (1u << q))
            fprintf(f, "%s\"%s\"", n++ ? "," : "", gc_static_warning(1u << q));
    fputc(']', f);
    if (sub) {
        fputs(",\"subject_file\":", f);
        gc_subject_json(f, sub);
    }
    fputc('}', f);
}

void gc_static_json(FILE *f, const gc_static *st)
{
    if (!st || !st->done) {
        fputs("null", f);
        return;
    }
    gc_static_cal_json(f, st->path, &st->cal, NULL);
}

static void side_pair(FILE *f, const char *what, const double v[2], double scale, const char *unit)
{
    if (!isfinite(v[0]) && !isfinite(v[1]))
        return;
    fprintf(f, ", %s ", what);
    for (int s = 0; s < 2; s++) {
        if (s)
            fputs(" / ", f);
        if (isfinite(v[s]))
            fprintf(f, "%.1f", scale * v[s]);
        else
            fputs("-", f);
    }
    fprintf(f, " %s", unit);
}

void gc_static_cal_line(FILE *f, const char *path, const gait_kin_static *c)
{
    fprintf(f, "static trial %s: %zu frames, markers still within %.1f mm RMS", path, c->n_frames,
            1e3 * c->motion_m);
    gc_static_row rows[GC_STATIC_ROWS];
    gc_static_rows(c, rows);
    for (int q = 0; q < GC_STATIC_ROWS; q++)
        if (rows[q].brief)
            side_pair(f, rows[q].label, rows[q].v, rows[q].scale, rows[q].unit);
    fputs(" (left / right)", f);
    for (int q = 0; q < GAIT_STATIC_N_WARNINGS; q++)
        if (c->warnings & (1u << q))
            fprintf(f, "; %s", gc_static_warning(1u << q));
    fputc('\n', f);
}

void gc_static_line(FILE *f, const gc_static *st)
{
    if (st && st->done)
        gc_static_cal_line(f, st->path, &st->cal);
}

void gc_subject_line(FILE *f, const gc_static *st)
{
    if (!st || !st->sub_done)
        return;
    const gait_subject_params *p = &st->sub;
    fprintf(f, "subject file %s", st->sub_path);
    if (isfinite(p->mass_kg))
        fprintf(f, ", body mass %.1f kg", p->mass_kg);
    if (isfinite(p->height_m))
        fprintf(f, ", height %.0f mm", 1e3 * p->height_m);
    side_pair(f, "leg length", p->measures.leg_length_m, 1e3, "mm");
    side_pair(f, "knee width", p->measures.knee_width_m, 1e3, "mm");
    side_pair(f, "ankle width", p->measures.ankle_width_m, 1e3, "mm");
    if (isfinite(p->measures.marker_diameter_m))
        fprintf(f, ", marker diameter %.1f mm", 1e3 * p->measures.marker_diameter_m);
    fputs(" (left / right)\n", f);
}
