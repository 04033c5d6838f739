/* gait eval's datasets (eval.h): a Kinect tree, a folder of C3D files or an
 * FGDI table loaded into an ev_set, one row per stride (kinematics,
 * signature, deviation curves), the duplicate recordings found and left
 * out; the output helpers the protocols share. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <time.h>

#include "eval.h"
#include "ddsclient.h" /* gc_json_str */
#include "gait/c3d.h"
#include "gait/deviation.h"
#include "gait/error.h"
#include "gait/fgdi.h"
#include "gait/fit.h"
#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/kinect.h"
#include "gait/signature.h"

/* --fit-walk: strides of one trial looked at for its walk (the first
 * GAIT_FIT_WALK_MAX that load are fitted together) */
#define WALK_SLOTS 64

/* Room for one more element in arr (n used of *cap, each size bytes):
 * doubled when full (first: the first capacity). The array, moved or not,
 * or NULL when out of memory (arr is then still valid). */
static void *grow(void *arr, size_t n, size_t *cap, size_t size, size_t first)
{
    if (n < *cap)
        return arr;
    size_t nc = *cap ? 2 * *cap : first;
    void *p = realloc(arr, nc * size);
    if (p)
        *cap = nc;
    return p;
}

/* The fit's options of the set's --fit flags. */
void ev_fit_options(const ev_set *set, gait_fit_options *o)
{
    gait_fit_options_default(o);
    o->stance_knee_held = set->fit_knee_held;
}

static ev_stride *ev_push(ev_set *set)
{
    ev_stride *ns = grow(set->s, set->n, &set->cap, sizeof *set->s, 256);
    if (!ns)
        return NULL;
    set->s = ns;
    ev_stride *r = &set->s[set->n++];
    memset(r, 0, sizeof *r);
    return r;
}

int ev_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Stature proxy of a Kinect trial: median over frames of the head joint's
 * height above the lower foot joint (the Kinect head joint sits near the
 * middle of the head: a size measure, not the clinical height). */
static double kinect_stature(const gait_trial *t)
{
    size_t nf = gait_trial_n_frames(t);
    double *v = malloc((nf ? nf : 1) * sizeof *v);
    size_t n = 0;
    if (!v)
        return NAN;
    for (size_t f = 0; f < nf; f++) {
        const double *h = gait_trial_point(t, f, GAIT_KINECT_HEAD);
        const double *a = gait_trial_point(t, f, GAIT_KINECT_FOOT_L);
        const double *b = gait_trial_point(t, f, GAIT_KINECT_FOOT_R);
        if (!h || !a || !b)
            continue;
        double d = h[1] - fmin(a[1], b[1]);
        if (isfinite(d))
            v[n++] = d;
    }
    double r = NAN;
    if (n) {
        qsort(v, n, sizeof *v, ev_cmp_double);
        r = v[n / 2];
    }
    free(v);
    return r;
}

/* Upper-body segment lengths of a Kinect trial (median over frames of
 * each 3D joint distance, m): upper arm L/R (shoulder-elbow), forearm L/R
 * (elbow-wrist), neck-head, spine base-mid, spine mid-neck, shoulder
 * width. A leg's abnormality leaves them alone. */
#define N_UPPER 8
static void kinect_upper_lengths(const gait_trial *t, double *out)
{
    static const int pair[N_UPPER][2] = {
        { GAIT_KINECT_SHOULDER_L, GAIT_KINECT_ELBOW_L }, { GAIT_KINECT_SHOULDER_R, GAIT_KINECT_ELBOW_R },
        { GAIT_KINECT_ELBOW_L, GAIT_KINECT_WRIST_L },    { GAIT_KINECT_ELBOW_R, GAIT_KINECT_WRIST_R },
        { GAIT_KINECT_NECK, GAIT_KINECT_HEAD },          { GAIT_KINECT_SPINE_BASE, GAIT_KINECT_SPINE_MID },
        { GAIT_KINECT_SPINE_MID, GAIT_KINECT_NECK },     { GAIT_KINECT_SHOULDER_L, GAIT_KINECT_SHOULDER_R },
    };
    size_t nf = gait_trial_n_frames(t);
    double *v = malloc((nf ? nf : 1) * sizeof *v);
    for (int k = 0; k < N_UPPER; k++) {
        size_t n = 0;
        for (size_t f = 0; v && f < nf; f++) {
            const double *a = gait_trial_point(t, f, (size_t)pair[k][0]);
            const double *b = gait_trial_point(t, f, (size_t)pair[k][1]);
            if (!a || !b)
                continue;
            double d = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                            (a[2] - b[2]) * (a[2] - b[2]));
            if (isfinite(d))
                v[n++] = d;
        }
        if (n) {
            qsort(v, n, sizeof *v, ev_cmp_double);
            out[k] = v[n / 2];
        } else {
            out[k] = NAN;
        }
    }
    free(v);
}

/* FNV-1a 64 of a file's bytes (0 when unreadable or not a regular file:
 * a named pipe in the folder is not waited on). */
static uint64_t file_hash(const char *path)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    struct stat sb;
    if (fd < 0)
        return 0;
    FILE *f = fstat(fd, &sb) == 0 && S_ISREG(sb.st_mode) ? fdopen(fd, "rb") : NULL;
    if (!f) {
        close(fd);
        return 0;
    }
    uint64_t h = 1469598103934665603ULL;
    unsigned char buf[8192];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        for (size_t i = 0; i < n; i++) {
            h ^= buf[i];
            h *= 1099511628211ULL;
        }
    fclose(f);
    return h;
}

/* A subject whose recordings are byte-identical to another subject's is
 * the same recording filed twice (UCalgary: sub10 = sub4, every run):
 * identity cannot be told apart there, so the later subject is left out
 * (and reported) unless keep_duplicates. */
static void find_duplicates(const gait_kinect_entry *e, size_t ne, ev_set *set)
{
    uint64_t *h = calloc(ne ? ne : 1, sizeof *h);
    if (!h)
        return;
    for (size_t i = 0; i < ne; i++)
        h[i] = e[i].bytes ? file_hash(e[i].path) : 0;
    for (size_t i = 0; i < ne; i++)
        for (size_t j = 0; j < i; j++)
            if (h[i] && h[i] == h[j] && e[i].subject == e[j].subject && e[i].run != e[j].run &&
                e[i].run >= 0 && e[i].run <= MAX_RUN && !set->dup_run[i]) {
                /* one walker's run filed twice (UCalgary sub6: Run6 = Run5):
                 * one recording, counted once (the later run left out) */
                set->dup_run[i] = 1;
                set->n_dup_runs++;
                fprintf(stderr, "gait eval: %s is byte-identical to run %d of the same subject%s\n",
                        e[i].path, e[j].run, set->keep_duplicates ? "" : ": left out (--keep-duplicates keeps it)");
            } else if (h[i] && h[i] == h[j] && e[i].subject != e[j].subject && e[i].subject < MAX_ID &&
                !set->dup_of[e[i].subject]) {
                int a = e[i].subject < e[j].subject ? e[i].subject : e[j].subject;
                int b = e[i].subject < e[j].subject ? e[j].subject : e[i].subject;
                if (!set->dup_of[b]) {
                    set->dup_of[b] = a;
                    set->n_duplicates++;
                    fprintf(stderr, "gait eval: sub%d holds the same recordings as sub%d (%s)", b,
                            a, e[i].path);
                    if (set->keep_duplicates)
                        fprintf(stderr, "\n");
                    else
                        fprintf(stderr, ": sub%d left out (--keep-duplicates keeps it)\n", b);
                }
            }
    free(h);
}

/* The strides of one trial into set (subject, run, condition given):
 * kinematics, signatures (3D segment lengths over the whole trial; the
 * stature when the caller knows it, else NaN: thigh + shank + trunk),
 * deviation curves. GAIT_ENOMEM is fatal; any other failure means the
 * trial was skipped (counted in set->failed, message in err). */
static int add_trial(ev_set *set, const gait_trial *t, gait_fit *fit, int subject, int run,
                     int condition, double stature, const double *upper, const char *path,
                     gait_error *err)
{
    gait_kin_options o;
    gait_kin_options_default(&o);
    gait_kin_result *kr = NULL;
    gait_error e2;
    if (gait_kin_analyse_trial(t, &o, &kr, &e2)) {
        gait_error_set(err, GAIT_ENODATA, "%s", e2.msg);
        set->failed++;
        return GAIT_ENODATA;
    }
    size_t ns = gait_kin_result_n_strides(kr);
    if (ns == 0)
        set->no_stride++;
    /* --fit-walk: the run's strides (the first GAIT_FIT_WALK_MAX that load)
     * fitted together; slot[k] the walk's index of stride k, -1 none */
    int slot[WALK_SLOTS];
    int walked = 0, solved = 0; /* the joint fit ran; the walk's solve returned (its own fits) */
    for (size_t k = 0; k < ns && k < WALK_SLOTS; k++)
        slot[k] = -1;
    if (fit && set->walk) {
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        gait_fit_walk_reset(set->walk);
        for (size_t k = 0; k < ns && k < WALK_SLOTS; k++)
            if (gait_fit_walk_n(set->walk) < GAIT_FIT_WALK_MAX &&
                !gait_fit_walk_add(set->walk, gait_kin_result_stride(kr, k), NULL))
                slot[k] = (int)gait_fit_walk_n(set->walk) - 1;
        solved = gait_fit_walk_n(set->walk) > 0 && !gait_fit_walk_solve(set->walk, set->walk_res, &e2);
        walked = solved && set->walk_res->status != GAIT_FIT_SIM_FAILED &&
                 set->walk_res->status != GAIT_FIT_CANCELLED;
        clock_gettime(CLOCK_MONOTONIC, &t1);
        set->fit_seconds += (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
        set->walk_runs += (size_t)walked;
    }
    for (size_t k = 0; k < ns; k++) {
        const gait_stride *st = gait_kin_result_stride(kr, k);
        gait_sig_input in;
        if (gait_sig_from_stride(st, &in, &e2))
            continue;
        /* the lengths are the stride's 3D dims, over the whole run (as
         * gaitd measures a template sent from a file) */
        if (isfinite(stature))
            in.stature_m = stature;
        if (set->dynw) {
            /* the energy group: the stride's inverse dynamics, ground
             * reaction estimated from whole-body dynamics (gaitd's
             * estimate for a stream without plates), per kilogram */
            double ev[GAIT_DYN_N_SIG_ENERGY];
            if (isfinite(in.stature_m) &&
                gait_dyn_stride_energy(set->dynw, st, in.stature_m, ev, NULL, &e2) == 0) {
                in.n_energy = GAIT_DYN_N_SIG_ENERGY;
                for (int q = 0; q < GAIT_DYN_N_SIG_ENERGY; q++)
                    in.energy[q] = ev[q];
                set->energy_ok++;
            } else {
                if (set->verbose)
                    fprintf(stderr, "gait eval: %s: energy: %s\n", path, e2.msg);
                set->energy_failed++;
            }
        }
        if (upper && set->upper_lengths) {
            /* --upper-lengths: over stature, in the model group's slots
             * (the signature layout has no place for them yet) */
            in.n_model = N_UPPER;
            for (int q = 0; q < N_UPPER; q++)
                in.model[q] = upper[q] / in.stature_m;
        }
        if (fit) {
            /* the model group: dimensionless parameters of the 7-link
             * model fitted to this stride by simulation (gait/fit.h) */
            gait_fit_result fr;
            float fv[GAIT_FIT_N_FEATURES];
            int nf = -1;
            int sl = k < WALK_SLOTS ? slot[k] : -1;
            if (walked && sl >= 0 && set->walk_res->used[sl]) {
                /* the walk's body (theta_0..3), the stride's own step times */
                nf = gait_fit_features(&set->walk_res->stride[sl], fv, GAIT_FIT_N_FEATURES);
                set->walk_strides++;
            } else if (solved && sl >= 0) {
                /* not in the joint fit: its own, which the walk's first step made */
                nf = gait_fit_features(&set->walk_res->own[sl], fv, GAIT_FIT_N_FEATURES);
            } else {
                struct timespec t0, t1;
                clock_gettime(CLOCK_MONOTONIC, &t0);
                int frc = gait_fit_update(fit, st, &e2);
                if (!frc)
                    frc = gait_fit_solve(fit, &fr, &e2);
                nf = frc ? -1 : gait_fit_features(&fr, fv, GAIT_FIT_N_FEATURES);
                clock_gettime(CLOCK_MONOTONIC, &t1);
                set->fit_seconds += (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
            }
            if (nf > 0) {
                in.n_model = (size_t)nf < GAIT_SIG_N_MODEL ? (size_t)nf : GAIT_SIG_N_MODEL;
                for (size_t m = 0; m < in.n_model; m++)
                    in.model[m] = fv[m];
                set->fit_ok++;
            } else {
                set->fit_failed++;
            }
        }
        if (gait_sig_check(&in, &e2)) {
            if (set->verbose)
                fprintf(stderr, "gait eval: %s: %s: rejected\n", path, e2.msg);
            set->rejected++;
            continue;
        }
        ev_stride *r = ev_push(set);
        if (!r) {
            gait_kin_result_free(kr);
            return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        }
        r->subject = subject;
        r->run = run;
        r->condition = condition;
        r->side = st->side == GAIT_SIDE_LEFT ? 0 : 1;
        gait_sig_build(&in, GAIT_FEAT_ALL, r->raw, NULL, NULL);
        gait_dev_curves_from_stride(st, r->dev);
        r->has_opp = gait_dev_curves_opposite(st, r->dev_opp) == 0;
        gait_dev_leg_features(st, r->leg);
    }
    gait_kin_result_free(kr);
    return GAIT_OK;
}

int ev_load_kinect(const char *dir, const unsigned char *runs, ev_set *set, gait_error *err)
{
    gait_kinect_entry *e = NULL;
    size_t ne = 0;
    int rc = gait_kinect_dataset_scan(dir, &e, &ne, err);
    if (rc)
        return rc;
    set->dup_run = calloc(ne ? ne : 1, 1);
    if (!set->dup_run) {
        gait_kinect_entries_free(e);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    find_duplicates(e, ne, set);
    gait_fit *fit = NULL;
    gait_fit_options fo;
    ev_fit_options(set, &fo);
    if (set->fit && (rc = gait_fit_setup(&fit, &fo, err))) {
        gait_kinect_entries_free(e);
        return rc;
    }
    for (size_t i = 0; i < ne; i++) {
        if (e[i].run < 0 || e[i].run > MAX_RUN || !runs[e[i].run])
            continue;
        if (!set->keep_duplicates && e[i].subject > 0 && e[i].subject < MAX_ID &&
            set->dup_of[e[i].subject])
            continue;
        if (!set->keep_duplicates && set->dup_run[i])
            continue;
        set->files++;
        if (e[i].bytes == 0) {
            fprintf(stderr, "gait eval: %s: empty file, skipped\n", e[i].path);
            set->empty++;
            continue;
        }
        gait_trial *t = NULL;
        gait_error e2;
        if (gait_kinect_read(e[i].path, &t, &e2)) {
            fprintf(stderr, "gait eval: %s, skipped\n", e2.msg);
            set->failed++;
            continue;
        }
        double upper[N_UPPER];
        kinect_upper_lengths(t, upper);
        int ar = add_trial(set, t, fit, e[i].subject, e[i].run, (int)e[i].condition,
                           kinect_stature(t), upper, e[i].path, &e2);
        gait_trial_free(t);
        if (ar == GAIT_ENOMEM) {
            gait_fit_cleanup(fit);
            gait_kinect_entries_free(e);
            return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        }
        if (ar)
            fprintf(stderr, "gait eval: %s, skipped\n", e2.msg);
    }
    gait_fit_cleanup(fit);
    gait_kinect_entries_free(e);
    if (set->n == 0)
        return gait_error_set(err, GAIT_ENODATA, "%s: no stride in the selected runs", dir);
    return GAIT_OK;
}

/* A folder of C3D files (--dataset c3d DIR). The files: DIR/F.c3d and
 * DIR/NAME/F.c3d (one level of subfolders; the extension in any case).
 * The subject of a file, by the first rule that applies (--subject-from
 * auto), or by the rule named:
 *   param  the C3D parameter SUBJECTS:NAMES (its first name; Vicon Nexus
 *          writes it), when present and not blank;
 *   dir    the subfolder of DIR holding the file (DIR/NAME/x.c3d: NAME);
 *   name   the file name up to its first '_' (S01_walk2.c3d: S01), the
 *          whole name without the extension when it has no '_'.
 * Runs (the protocol units of --gallery-runs, --probe-runs, --normal-runs,
 * --abnormal-runs) are a subject's files in the byte order of their
 * paths, numbered 1, 2, ... (at most MAX_RUN); a file without a usable
 * stride (no known marker set, no walk) is reported and skipped but keeps
 * its number. Subject ids are 1, 2, ... in the order of the names. */
#define C3D_NAME_MAX 256

typedef struct c3d_file {
    char path[4096];
    char subject[C3D_NAME_MAX];
    const char *rule;
    int id, run;
} c3d_file;

static int has_c3d_ext(const char *n)
{
    size_t l = strlen(n);
    return l > 4 && n[l - 4] == '.' && (n[l - 3] | 32) == 'c' && n[l - 2] == '3' && (n[l - 1] | 32) == 'd';
}

static int cmp_c3d_path(const void *a, const void *b)
{
    return strcmp(((const c3d_file *)a)->path, ((const c3d_file *)b)->path);
}

static int cmp_c3d_subject(const void *a, const void *b)
{
    const c3d_file *x = *(const c3d_file *const *)a, *y = *(const c3d_file *const *)b;
    int c = strcmp(x->subject, y->subject);
    return c ? c : strcmp(x->path, y->path);
}

/* SUBJECTS:NAMES[0] of a C3D file into buf (0), or -1. */
static int c3d_subject_param(const char *path, char *buf, size_t cap)
{
    int rc = -1;
    gait_c3d *p = NULL;
    if (gait_c3d_parse(path, &p, NULL) == GAIT_OK) {
        int k = gait_c3d_find(p, "SUBJECTS", "NAMES");
        if (k >= 0 && gait_c3d_n_strings(p, k) > 0 && gait_c3d_string(p, k, 0, buf, cap) == GAIT_OK &&
            buf[0])
            rc = 0;
        gait_c3d_free(p);
    }
    return rc;
}

/* Enumerate the C3D files of dir with their subjects and runs (sorted by path). */
static int c3d_scan(const char *dir, int rule, c3d_file **out, size_t *n_out, size_t *n_names,
                    gait_error *err)
{
    c3d_file *fs = NULL;
    size_t n = 0, cap = 0;
    DIR *d = opendir(dir);
    if (!d)
        return gait_error_set(err, errno == ENOENT ? GAIT_ENOTFOUND : GAIT_EIO, "%s: %s", dir,
                              strerror(errno));
    struct dirent *de;
    int rc = GAIT_OK;
    while (!rc && (de = readdir(d))) {
        if (de->d_name[0] == '.')
            continue;
        char p[4096];
        snprintf(p, sizeof p, "%s/%s", dir, de->d_name);
        struct stat sb;
        if (stat(p, &sb))
            continue;
        /* files of DIR itself (sub = NULL) or of one subfolder */
        DIR *d2 = S_ISDIR(sb.st_mode) ? opendir(p) : NULL;
        struct dirent *de2 = NULL;
        for (;;) {
            const char *fname, *sub = NULL;
            if (S_ISDIR(sb.st_mode)) {
                if (!d2 || !(de2 = readdir(d2)))
                    break;
                fname = de2->d_name;
                sub = de->d_name;
            } else {
                fname = de->d_name;
            }
            if (fname[0] != '.' && has_c3d_ext(fname)) {
                c3d_file *nf = grow(fs, n, &cap, sizeof *fs, 64);
                if (!nf) {
                    rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
                    break;
                }
                fs = nf;
                c3d_file *f = &fs[n];
                memset(f, 0, sizeof *f);
                if (sub)
                    snprintf(f->path, sizeof f->path, "%s/%s/%s", dir, sub, fname);
                else
                    snprintf(f->path, sizeof f->path, "%s/%s", dir, fname);
                struct stat fb;
                if (!stat(f->path, &fb) && S_ISREG(fb.st_mode)) {
                    if ((rule == SUBJ_AUTO || rule == SUBJ_PARAM) &&
                        !c3d_subject_param(f->path, f->subject, sizeof f->subject)) {
                        f->rule = "param";
                    } else if ((rule == SUBJ_AUTO || rule == SUBJ_DIR) && sub) {
                        snprintf(f->subject, sizeof f->subject, "%s", sub);
                        f->rule = "dir";
                    } else if (rule == SUBJ_AUTO || rule == SUBJ_NAME) {
                        snprintf(f->subject, sizeof f->subject, "%s", fname);
                        char *u = strchr(f->subject, '_');
                        if (u && u != f->subject)
                            *u = 0;
                        else
                            f->subject[strlen(f->subject) - 4] = 0;
                        f->rule = "name";
                    }
                    if (f->rule)
                        n++;
                    else
                        fprintf(stderr, "gait eval: %s: no subject by the rule asked, skipped\n", f->path);
                }
            }
            if (!S_ISDIR(sb.st_mode))
                break;
        }
        if (d2)
            closedir(d2);
    }
    closedir(d);
    if (rc) {
        free(fs);
        return rc;
    }
    if (n == 0) {
        free(fs);
        return gait_error_set(err, GAIT_ENODATA, "%s: no .c3d file (in it or its subfolders)", dir);
    }
    qsort(fs, n, sizeof *fs, cmp_c3d_path);
    /* subject ids in name order, runs in path order within a subject:
     * a stable order by (name, path) numbers both */
    c3d_file **by = malloc(n * sizeof *by);
    if (!by) {
        free(fs);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    for (size_t i = 0; i < n; i++)
        by[i] = &fs[i];
    qsort(by, n, sizeof *by, cmp_c3d_subject);
    size_t nn = 0;
    for (size_t i = 0; i < n; i++) {
        int same = i > 0 && !strcmp(by[i - 1]->subject, by[i]->subject);
        if (!same)
            nn++;
        by[i]->id = (int)(nn < (size_t)MAX_ID ? nn : (size_t)MAX_ID);
        by[i]->run = same ? by[i - 1]->run + 1 : 1;
    }
    free(by);
    *out = fs;
    *n_out = n;
    *n_names = nn;
    return GAIT_OK;
}

int ev_load_c3d(const char *dir, const unsigned char *runs, ev_set *set, gait_error *err)
{
    c3d_file *fs = NULL;
    size_t nf = 0, nn = 0;
    int rc = c3d_scan(dir, set->subject_rule, &fs, &nf, &nn, err);
    if (rc)
        return rc;
    if (nn >= MAX_ID) {
        free(fs);
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu subjects (at most %d)", dir, nn, MAX_ID - 1);
    }
    gait_fit *fit = NULL;
    gait_fit_options fo;
    ev_fit_options(set, &fo);
    if (set->fit && (rc = gait_fit_setup(&fit, &fo, err))) {
        free(fs);
        return rc;
    }
    set->c3d = fs;
    set->n_c3d = nf;
    for (size_t i = 0; i < nf; i++) {
        c3d_file *f = &fs[i];
        if (f->run > MAX_RUN) {
            fprintf(stderr, "gait eval: %s: run %d of %s beyond %d, skipped\n", f->path, f->run,
                    f->subject, MAX_RUN);
            continue;
        }
        if (!runs[f->run])
            continue;
        set->files++;
        gait_trial *t = NULL;
        gait_error e2;
        if (gait_c3d_read(f->path, &t, &e2)) {
            fprintf(stderr, "gait eval: %s, skipped\n", e2.msg);
            set->failed++;
            continue;
        }
        size_t before = set->n;
        int ar = add_trial(set, t, fit, f->id, f->run, 0, NAN, NULL, f->path, &e2);
        gait_trial_free(t);
        if (ar == GAIT_ENOMEM) {
            gait_fit_cleanup(fit);
            return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        }
        if (ar)
            fprintf(stderr, "gait eval: %s, skipped\n", e2.msg);
        else if (set->verbose)
            fprintf(stderr, "gait eval: %s: subject %s (%s), run %d: %zu strides\n", f->path,
                    f->subject, f->rule, f->run, set->n - before);
    }
    gait_fit_cleanup(fit);
    if (set->n == 0)
        return gait_error_set(err, GAIT_ENODATA, "%s: no usable stride in the selected runs of "
                              "%zu C3D files", dir, nf);
    return GAIT_OK;
}

/* The subjects of a C3D folder as JSON: name, id, naming rule, runs found,
 * strides kept. */
void ev_c3d_json_subjects(const ev_set *set)
{
    printf(", \"subjects\": [");
    int firsts = 1;
    for (int id = 1; id < MAX_ID; id++) {
        const c3d_file *f = NULL;
        for (size_t j = 0; j < set->n_c3d && !f; j++)
            if (set->c3d[j].id == id)
                f = &set->c3d[j];
        if (!f)
            break;
        int runs = 0;
        for (size_t j = 0; j < set->n_c3d; j++)
            runs += set->c3d[j].id == f->id;
        size_t strides = 0;
        for (size_t j = 0; j < set->n; j++)
            strides += set->s[j].subject == f->id;
        printf("%s{\"id\": %d, \"name\": ", firsts ? "" : ", ", f->id);
        gc_json_str(stdout, f->subject);
        printf(", \"rule\": \"%s\", \"runs\": %d, \"strides\": %zu}", f->rule, runs, strides);
        firsts = 0;
    }
    printf("]");
}

/* FGDI layout (gait/fgdi.h): the sagittal curves of each stride. */
int ev_load_fgdi(const char *path, ev_set *set, gait_error *err)
{
    gait_fgdi *t = NULL;
    int rc = gait_fgdi_read(path, &t, err);
    if (rc)
        return rc;
    for (size_t i = 0; i < gait_fgdi_n(t); i++) {
        const gait_fgdi_stride *fs = gait_fgdi_get(t, i);
        if (fs->subject < 1 || fs->subject >= MAX_ID) {
            /* the id ranges and per-subject tables hold 1..MAX_ID - 1 */
            fprintf(stderr, "gait eval: %s:%zu: SubjectStudyID %d outside 1..%d: stride left out\n", path,
                    fs->line, fs->subject, MAX_ID - 1);
            set->rejected++;
            continue;
        }
        ev_stride *r = ev_push(set);
        if (!r) {
            rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
            break;
        }
        r->subject = fs->subject;
        r->side = fs->side;
        memcpy(r->unit, fs->session_id, sizeof r->unit);
        memcpy(r->dev, fs->curves, sizeof fs->curves);
        for (size_t j = 0; j < GAIT_SIG_DIM; j++)
            r->raw[j] = NAN;
    }
    gait_fgdi_free(t);
    set->files = 1;
    return rc;
}

void ev_json_or_text(int json, int *first, const char *name, double v)
{
    if (json) {
        if (isfinite(v))
            printf("%s\"%s\": %.6g", *first ? "" : ", ", name, v);
        else
            printf("%s\"%s\": null", *first ? "" : ", ", name);
    } else {
        printf("%-28s %.4f\n", name, v);
    }
    *first = 0;
}
