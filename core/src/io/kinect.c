/* Kinect v2 CSV reader (UCalgary gait dataset) and dataset enumeration.
 * Layout: see gait/kinect.h. */
#include "gait/kinect.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "io/ioutil.h"

static const char *const joint_labels[GAIT_KINECT_N_JOINTS] = {
    GAIT_KINECT_LABEL_FOOT_L,     GAIT_KINECT_LABEL_ANKLE_L,    GAIT_KINECT_LABEL_KNEE_L,
    GAIT_KINECT_LABEL_HIP_L,      GAIT_KINECT_LABEL_FOOT_R,     GAIT_KINECT_LABEL_ANKLE_R,
    GAIT_KINECT_LABEL_KNEE_R,     GAIT_KINECT_LABEL_HIP_R,      GAIT_KINECT_LABEL_SPINE_BASE,
    GAIT_KINECT_LABEL_SPINE_MID,  GAIT_KINECT_LABEL_NECK,       GAIT_KINECT_LABEL_HEAD,
    GAIT_KINECT_LABEL_SHOULDER_L, GAIT_KINECT_LABEL_SHOULDER_R, GAIT_KINECT_LABEL_WRIST_L,
    GAIT_KINECT_LABEL_WRIST_R,    GAIT_KINECT_LABEL_ELBOW_L,    GAIT_KINECT_LABEL_ELBOW_R,
};

static const char *const distance_labels[GAIT_KINECT_N_DISTANCES] = {
    "SholdD", "LSHD", "RSHD", "HIPD", "LWristSpineD", "RWristSpineD", "ShoulDX", "HipDX",
};

const char *gait_kinect_joint_label(int joint)
{
    return (joint >= 0 && joint < GAIT_KINECT_N_JOINTS) ? joint_labels[joint] : NULL;
}

const char *gait_kinect_distance_label(int i)
{
    return (i >= 0 && i < GAIT_KINECT_N_DISTANCES) ? distance_labels[i] : NULL;
}

const char *gait_kinect_condition_name(gait_kinect_condition c)
{
    static const char *const names[] = { "N", "AR", "AL", "OA" };
    return ((int)c >= 0 && (int)c < 4) ? names[c] : NULL;
}

#define N_XYZ (3 * GAIT_KINECT_N_JOINTS)
#define N_COLS (N_XYZ + GAIT_KINECT_N_DISTANCES)

/* Parse text (NUL-terminated, len bytes). */
static int parse(const char *text, size_t len, const char *name, gait_trial **out, gait_error *err)
{
    gait_io_lines c;
    const char *s;
    size_t n;
    const char *f[N_COLS + 1];
    size_t fn[N_COLS + 1];

    /* Pass 1: header and the number of data rows (so that the trial is
     * allocated once, at its final size). */
    gait_io_lines_init(&c, text, len);
    size_t rows = 0, first_data_line = 0;
    int header_seen = 0;
    while (gait_io_next_line(&c, &s, &n)) {
        if (gait_io_blank(s, n))
            continue;
        if (!header_seen && !first_data_line) {
            double v;
            size_t k = gait_io_split(s, n, ",", 0, f, fn, N_COLS);
            if (k == 0 || gait_io_field_number(f[0], fn[0], &v) < 0) {
                header_seen = 1; /* the column-name line */
                continue;
            }
        }
        if (!first_data_line)
            first_data_line = c.line;
        rows++;
        if (rows > GAIT_TRIAL_MAX_FRAMES)
            return gait_error_set(err, GAIT_ERANGE, "%s: more than %u frames", name,
                                  GAIT_TRIAL_MAX_FRAMES);
    }
    if (rows == 0)
        return gait_error_set(err, GAIT_ENODATA, "%s: no data rows (%s)", name,
                              len == 0 ? "empty file" : "header only");

    gait_trial *t = NULL;
    int rc = gait_trial_create(&t, rows, GAIT_KINECT_N_JOINTS, GAIT_KINECT_RATE_HZ, err);
    if (rc)
        return gait_error_prefix(err, "%s: ", name), rc;
    for (int j = 0; j < GAIT_KINECT_N_JOINTS; j++)
        gait_trial_set_label(t, (size_t)j, joint_labels[j], NULL);

    /* Pass 2: values. The column count is fixed by the first data row:
     * 54 (joints only) or 62 (with the derived distances). */
    size_t ncols = 0;
    double *xyz = gait_trial_xyz(t);
    double *an = NULL;
    size_t frame = 0;
    gait_io_lines_init(&c, text, len);
    while (gait_io_next_line(&c, &s, &n)) {
        if (c.line < first_data_line || gait_io_blank(s, n))
            continue;
        size_t k = gait_io_split(s, n, ",", 0, f, fn, N_COLS);
        /* A trailing comma gives an empty last field: ignore it. */
        if (k > 0 && k <= N_COLS && fn[k - 1] == 0 && (k - 1 == N_XYZ || k - 1 == N_COLS))
            k--;
        if (frame == 0) {
            if (k != N_XYZ && k != N_COLS) {
                rc = gait_error_set(err, GAIT_EFORMAT,
                                    "%s: line %zu: %s%zu columns, expected %d (18 joints x XYZ) or %d "
                                    "(with 8 distances)",
                                    name, c.line, k > N_COLS ? "more than " : "",
                                    k > N_COLS ? (size_t)N_COLS : k, N_XYZ, N_COLS);
                goto fail;
            }
            ncols = k;
            if (ncols == N_COLS) {
                if ((rc = gait_trial_set_analog(t, GAIT_KINECT_N_DISTANCES, 1, err)))
                    goto fail;
                for (int i = 0; i < GAIT_KINECT_N_DISTANCES; i++)
                    gait_trial_set_analog_label(t, (size_t)i, distance_labels[i], "m", NULL);
                an = gait_trial_analog(t);
            }
        } else if (k != ncols) {
            rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu (frame %zu): %s%zu columns, expected %zu",
                                name, c.line, frame + 1, k > N_COLS ? "more than " : "",
                                k > N_COLS ? (size_t)N_COLS : k, ncols);
            goto fail;
        }
        double *row = xyz + frame * N_XYZ;
        for (size_t j = 0; j < ncols; j++) {
            double v = NAN;
            int r = gait_io_field_number(f[j], fn[j], &v);
            if (r < 0) {
                rc = gait_error_set(err, GAIT_EFORMAT, "%s: line %zu (frame %zu), column %zu: '%.*s' is not a number",
                                    name, c.line, frame + 1, j + 1, (int)(fn[j] > 32 ? 32 : fn[j]), f[j]);
                goto fail;
            }
            if (r == 0 || !isfinite(v))
                v = NAN;
            if (j < N_XYZ)
                row[j] = v;
            else
                an[frame * GAIT_KINECT_N_DISTANCES + (j - N_XYZ)] = v;
        }
        /* A joint with any missing coordinate is missing as a whole; so is
         * one at (0, 0, 0) (the SDK's "not tracked") or nearer than the
         * sensor can measure (tracking glitches in the dataset put whole
         * skeletons at 0.2 m). */
        for (size_t p = 0; p < GAIT_KINECT_N_JOINTS; p++) {
            double *q = row + 3 * p;
            if (isnan(q[0]) || isnan(q[1]) || isnan(q[2]) || (q[0] == 0.0 && q[1] == 0.0 && q[2] == 0.0) ||
                q[2] < GAIT_KINECT_MIN_DEPTH_M)
                q[0] = q[1] = q[2] = NAN;
        }
        frame++;
    }
    gait_trial_set_up_axis(t, 1, +1);
    gait_trial_set_source(t, "kinect");
    gait_trial_set_name(t, name);
    *out = t;
    return GAIT_OK;
fail:
    gait_trial_free(t);
    return rc;
}

int gait_kinect_read_mem(const void *buf, size_t len, const char *name, gait_trial **out, gait_error *err)
{
    return gait_io_text_read_mem(parse, "gait_kinect_read_mem", buf, len, name, out, err);
}

int gait_kinect_read(const char *path, gait_trial **out, gait_error *err)
{
    return gait_io_text_read_file(parse, "gait_kinect_read", path, out, err);
}

/* ---- dataset enumeration ---------------------------------------------- */

#define MAX_ENTRIES 100000u

typedef struct entry_list {
    gait_kinect_entry *v;
    size_t n, cap;
} entry_list;

static int push(entry_list *l, const gait_kinect_entry *e)
{
    if (l->n >= MAX_ENTRIES)
        return GAIT_ERANGE;
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 64;
        gait_kinect_entry *v = realloc(l->v, cap * sizeof *v);
        if (!v)
            return GAIT_ENOMEM;
        l->v = v;
        l->cap = cap;
    }
    l->v[l->n++] = *e;
    return GAIT_OK;
}

/* "prefix<digits>" exactly; returns the number or -1. */
static int numbered(const char *s, const char *prefix)
{
    size_t m = strlen(prefix);
    if (strncmp(s, prefix, m) != 0 || !s[m])
        return -1;
    long v = 0;
    for (const char *p = s + m; *p; p++) {
        if (*p < '0' || *p > '9' || v > 100000)
            return -1;
        v = v * 10 + (*p - '0');
    }
    return (int)v;
}

/* subjectN_Seq_M_Gen_G_GeometricPositions_C.csv */
static int parse_name(const char *fname, gait_kinect_entry *e)
{
    int subj, run, used = 0;
    char g, cond[4];
    if (sscanf(fname, "subject%d_Seq_%d_Gen_%c_GeometricPositions_%3[A-Z].csv%n", &subj, &run, &g, cond,
               &used) != 4 || fname[used] != '\0' || used == 0)
        return -1;
    static const char *const names[] = { "N", "AR", "AL", "OA" };
    int ci = -1;
    for (int i = 0; i < 4; i++)
        if (!strcmp(cond, names[i]))
            ci = i;
    if (ci < 0)
        return -1;
    e->subject = subj;
    e->run = run;
    e->condition = (gait_kinect_condition)ci;
    e->gender = (g == 'F' || g == 'M') ? g : '?';
    return 0;
}

static int cmp_entry(const void *a, const void *b)
{
    const gait_kinect_entry *x = a, *y = b;
    if (x->subject != y->subject)
        return (x->subject > y->subject) - (x->subject < y->subject);
    if (x->run != y->run)
        return (x->run > y->run) - (x->run < y->run);
    return strcmp(x->path, y->path);
}

static int scan_run(const char *rundir, entry_list *l, gait_error *err)
{
    DIR *d = opendir(rundir);
    if (!d)
        return GAIT_OK; /* not a folder: ignore */
    struct dirent *de;
    int rc = GAIT_OK;
    while ((de = readdir(d)) != NULL) {
        gait_kinect_entry e;
        memset(&e, 0, sizeof e);
        if (parse_name(de->d_name, &e) != 0)
            continue;
        int w = snprintf(e.path, sizeof e.path, "%s/%s", rundir, de->d_name);
        if (w < 0 || (size_t)w >= sizeof e.path) {
            rc = gait_error_set(err, GAIT_ERANGE, "%s/%s: path longer than %d characters", rundir,
                                de->d_name, GAIT_KINECT_PATH_MAX - 1);
            break;
        }
        struct stat st;
        if (stat(e.path, &st) != 0 || !S_ISREG(st.st_mode))
            continue;
        e.bytes = (size_t)st.st_size;
        if ((rc = push(l, &e))) {
            rc = gait_error_set(err, rc, "%s: too many entries (limit %u) or out of memory", rundir,
                                MAX_ENTRIES);
            break;
        }
    }
    closedir(d);
    return rc;
}

int gait_kinect_dataset_scan(const char *dir, gait_kinect_entry **out, size_t *n, gait_error *err)
{
    if (!dir || !out || !n)
        return gait_error_set(err, GAIT_EINVAL, "gait_kinect_dataset_scan: NULL argument");
    DIR *d = opendir(dir);
    if (!d)
        return gait_error_set(err, GAIT_EIO, "%s: cannot open the dataset folder", dir);
    entry_list l = { NULL, 0, 0 };
    int rc = GAIT_OK;
    struct dirent *sd;
    while (rc == GAIT_OK && (sd = readdir(d)) != NULL) {
        if (numbered(sd->d_name, "sub") < 0)
            continue;
        char sub[GAIT_KINECT_PATH_MAX];
        int w = snprintf(sub, sizeof sub, "%s/%s", dir, sd->d_name);
        if (w < 0 || (size_t)w >= sizeof sub)
            continue;
        DIR *sdir = opendir(sub);
        if (!sdir)
            continue;
        struct dirent *rd;
        while (rc == GAIT_OK && (rd = readdir(sdir)) != NULL) {
            if (numbered(rd->d_name, "Run") < 0)
                continue;
            char rdir[GAIT_KINECT_PATH_MAX];
            w = snprintf(rdir, sizeof rdir, "%s/%s", sub, rd->d_name);
            if (w < 0 || (size_t)w >= sizeof rdir)
                continue;
            rc = scan_run(rdir, &l, err);
        }
        closedir(sdir);
    }
    closedir(d);
    if (rc) {
        free(l.v);
        return rc;
    }
    if (l.n == 0) {
        free(l.v);
        return gait_error_set(err, GAIT_ENODATA, "%s: no subN/RunM/*_GeometricPositions_*.csv file", dir);
    }
    qsort(l.v, l.n, sizeof *l.v, cmp_entry);
    *out = l.v;
    *n = l.n;
    return GAIT_OK;
}

void gait_kinect_entries_free(gait_kinect_entry *entries) { free(entries); }
