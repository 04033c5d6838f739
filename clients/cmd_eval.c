/* gait eval: identification and deviation figures on a dataset, in the
 * manner of ISO/IEC 19795-1 (closed-set rank-1 and CMC, verification EER
 * and FNMR at FMR, open-set DIR at FPIR with leave-one-subject-out
 * unknowns) and ROC AUC / side accuracy for deviation scores.
 *
 * Every figure is cross-validated: models are trained on gallery (or
 * reference) data only, thresholds never see a probe, and a walker scored
 * as unknown or as a reference stride is left out of the model that
 * scores it. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/stat.h>
#include <time.h>

#include "commands.h"
#include "gait/c3d.h"
#include "gait/deviation.h"
#include "gait/error.h"
#include "gait/eval.h"
#include "gait/fgdi.h"
#include "gait/fit.h"
#include "gait/ident.h"
#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/kinect.h"
#include "gait/match.h"
#include "gait/normative.h"
#include "gait/plot.h"
#include "gait/signature.h"

#define MAX_RUN 31
#define MAX_ID 4096
/* --fit-walk: strides of one trial looked at for its walk (the first
 * GAIT_FIT_WALK_MAX that load are fitted together) */
#define WALK_SLOTS 64
#define DEV_PER (GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS)

static void usage(FILE *f)
{
    fprintf(f,
        "usage: gait eval identify --dataset kinect DIR --gallery-runs LIST --probe-runs LIST\n"
        "                          [--features all|lengths|angles|spatiotemporal|model|energy[,..]]\n"
        "                          [--space lda|wccn|plain] [--reg R] [--angle-pcs K]\n"
        "                          [--side-match off|min] [--fusion G1+G2[+..]]\n"
        "                          [--upper-lengths] [--stride-fusion mean|median|znorm|rank]\n"
        "                          [--nuisance auto|off|LIST]\n"
        "                          [--fit|--fit-walk] [--plot-dir DIR] [--keep-duplicates]\n"
        "                          [--verbose] [--json]\n"
        "       gait eval identify --dataset c3d DIR --gallery-runs LIST --probe-runs LIST\n"
        "                          [--subject-from auto|param|dir|name] [options as for kinect]\n"
        "       gait eval deviation --dataset kinect|c3d DIR --normal-runs LIST --abnormal-runs LIST\n"
        "                          [--baseline population|own] [--joints LIST] [--distance D] [--json]\n"
        "       gait eval deviation --dataset fgdi FILE --reference-ids RANGE --test-ids RANGE\n"
        "                          [--joints LIST] [--distance euclidean|mahalanobis]\n"
        "                          [--sides FILE [--side-column NAME]] [--verbose] [--json]\n"
        "\n"
        "identify: gallery = strides of the gallery runs (the model, its calibration and\n"
        "  open-set threshold are learned on them only, leave-one-subject-out); a probe =\n"
        "  one run of one subject, its strides fused (mean distance). Prints rank-1, CMC,\n"
        "  EER and FNMR at FMR = 1 %% (probe x subject comparisons), DIR at FPIR = 1 %% (each\n"
        "  subject in turn removed from model and gallery and probed as an unknown), and\n"
        "  the rates at the model's own gallery-set threshold.\n"
        "--features: the signature's groups (default all,-energy: the energy group, joint\n"
        "  moments' criteria from forces estimated by whole-body dynamics, measured to\n"
        "  lower the open-set rate; `all` takes it in)\n"
        "--nuisance auto|off|LIST: the identification model also learns, as within-\n"
        "  walker scatter, how a condition moves each walker (gait/ident.h): the strides\n"
        "  of the other walkers' probe runs recorded in a condition the gallery runs do not\n"
        "  have (auto, the default: Kinect _AR/_AL runs against an _N gallery; nothing when\n"
        "  all runs share a condition, as Run1 -> Run2 or C3D), or of the runs in LIST.\n"
        "  Leave-one-subject-out: the model that scores a walker's probes never saw that\n"
        "  walker's nuisance strides. Not with --fusion or --side-match.\n"
        "--side-match min: the model and the galleries (one per side) learn each stride's\n"
        "  own-side curves only (contralateral curves left out); a probe's distance to a\n"
        "  subject is the smaller of its two sides' fused distances (robust to one leg's\n"
        "  abnormality in principle; off by default: it did not help on Kinect Run3-6).\n"
        "--fusion G1+G2: one model per group set (e.g. lengths+all), the gallery-calibrated\n"
        "  log-likelihood ratios summed per subject (fused distance = -sum LLR).\n"
        );
    fprintf(f,
        "deviation (kinect): sagittal GDI of each stride against a normative model built\n"
        "  from the normal runs of the other subjects (leave-one-subject-out); AUC of\n"
        "  100 - GDI per run between abnormal and normal runs; the side that deviates most\n"
        "  (runs 3, 4: right; 5, 6: left) against the truth: by default (--baseline own)\n"
        "  each side's mean joint z minus the walker's own normal runs' (their own\n"
        "  asymmetry removed); --baseline population takes the raw z (both are printed);\n"
        "  both legs of every stride are scored (a stride holds one cycle of each leg;\n"
        "  side_accuracy_own_legs_only: each stride's own leg only);\n"
        "  side_accuracy_vote: the majority of three signs, that joint z, the knee whose\n"
        "  flexion range fell more and the leg whose stance share fell more (right minus\n"
        "  left against the walker's own normal runs; a tie: the joint z);\n"
        "  side_accuracy_curves: the side whose mean curves moved more (RMS) from the\n"
        "  walker's own normal runs' mean curves of that side; side_accuracy_curves_z: the\n"
        "  same with each curve point over its within-walker SD (the other walkers' normal\n"
        "  runs, leave-one-subject-out).\n"
        "deviation (fgdi): sagittal GDI (pelvis, hip, knee, ankle) of each stride against\n"
        "  a model of the reference subjects' strides (a reference subject's own strides\n"
        "  are scored by the model without it); AUC between test and reference strides.\n"
        "--sides FILE (fgdi): the side each test walker deviates on (an amputation side, a\n"
        "  more affected side: a CSV, the walker in its first column, as the FGDI\n"
        "  repository's Amp_Info.csv or PDGinfo.csv; gait/fgdi.h); per walker and visit\n"
        "  (SessionID) side_accuracy: the attribution's side (the higher mean joint z, as\n"
        "  gaitd and gait report attribute) against the table's; side_accuracy_gdi: the\n"
        "  side of the lower mean GDI. --side-column NAME: the table's side column\n"
        "  (default: the one whose name holds 'side' or 'asymmetry'; with several, the\n"
        "  one that begins with the SessionID's suffix: SUB01_off -> 'OFF - ...').\n"
        "--joints: of pelvis,hip,knee,ankle (kinect default hip,knee: the Kinect foot joint\n"
        "  is too noisy for the ankle; fgdi default all four, pelvis = pelvic tilt).\n"
        "--distance: euclidean (the GDI's, kinect default) or mahalanobis in the features\n"
        "  (each over its normative SD, plus the residual; fgdi default).\n"
        "LIST: runs like 1,2 or 3-6.  RANGE: ids like 1-42 or 1,3,5-9.\n"
        "--fit fits the 7-link model to every stride by simulation (gait/fit.h) and puts its\n"
        "  dimensionless parameters in the signature's model group (slow: ~0.1-0.5 s a stride);\n"
        "  --fit-walk fits each run's strides together (gait_fit_walk: one body, each stride\n"
        "  its own step times) and puts the walk's body with the stride's step times there.\n"
        );
    fprintf(f,
        "--upper-lengths (kinect): upper-body segment lengths over stature (upper arm,\n"
        "  forearm per side, neck-head, spine base-mid, spine mid-neck, shoulder width;\n"
        "  median over the run's frames) join the signature, in the model group's slots\n"
        "  (not with --fit; the signature layout has no lengths slot for them yet).\n"
        "--stride-fusion mean|median|znorm|rank: a probe run's strides fused by the mean\n"
        "  (default) or median of the per-subject distances, the mean z-normed distance\n"
        "  (each subject's impostor mean and SD from the other gallery subjects' strides)\n"
        "  or the mean rank (Borda); not with --fusion or --side-match.\n"
        "--plot-dir DIR writes det.png and cmc.png (identify); --verbose prints each probe.\n"
        );
    fprintf(f,
        "c3d: DIR/*.c3d and DIR/NAME/*.c3d; a file's subject is (--subject-from auto: the\n"
        "  first that applies) param: the C3D parameter SUBJECTS:NAMES; dir: the subfolder\n"
        "  NAME; name: the file name up to its first '_' (S01_walk2.c3d: S01). A subject's\n"
        "  files in path order are its runs 1, 2, ...; a file without strides (no known\n"
        "  marker set) is skipped but keeps its number. The JSON lists the subjects; with\n"
        "  too few subjects or no probe of a gallery subject it says status \"insufficient\"\n"
        "  and why (exit 0). Deviation side accuracy needs Kinect conditions (null here).\n"
        "A Kinect subject whose files are byte-identical to another subject's (UCalgary\n"
        "sub10 = sub4) is reported and left out unless --keep-duplicates; so is a run\n"
        "byte-identical to another run of the same subject (sub6 Run6 = Run5).\n"
        "exit codes: 0 ok, 1 failed, 2 usage.\n");
}

/* "1,2,5-7" into a bitmap over 0..cap-1. */
int gc_parse_set(const char *s, unsigned char *set, size_t cap)
{
    memset(set, 0, cap);
    const char *p = s;
    int any = 0;
    while (*p) {
        char *e;
        errno = 0;
        long a = strtol(p, &e, 10), b = a;
        if (e == p || errno)
            return -1;
        p = e;
        if (*p == '-') {
            p++;
            b = strtol(p, &e, 10);
            if (e == p || errno)
                return -1;
            p = e;
        }
        if (a < 0 || b < a || (size_t)b >= cap)
            return -1;
        for (long i = a; i <= b; i++)
            set[i] = 1;
        any = 1;
        if (*p == ',')
            p++;
        else if (*p)
            return -1;
    }
    return any ? 0 : -1;
}

/* ---------------------------------------------------------------- data -- */

typedef struct ev_stride {
    int subject, run, side; /* side 0 left, 1 right */
    int condition;
    double raw[GAIT_SIG_DIM];
    double dev[DEV_PER];
    double dev_opp[DEV_PER];  /* the opposite leg's cycle within the stride */
    int has_opp;
    double leg[2][GAIT_DEV_LEG_N]; /* per-leg features (knee range, stance) */
    char unit[48];            /* fgdi: the SessionID (walker and visit), "" unknown */
} ev_stride;

typedef struct ev_set {
    ev_stride *s;
    size_t n, cap;
    size_t files, empty, failed, no_stride, rejected;
    int keep_duplicates, verbose, fit;
    size_t fit_ok, fit_failed;
    double fit_seconds;
    /* --fit-walk: a run's strides fitted as one walk (gait_fit_walk) */
    gait_fit_walk *walk;
    gait_fit_walk_result *walk_res;
    size_t walk_strides, walk_runs;
    gait_dyn_stride_work *dynw; /* the energy group: inverse dynamics per stride */
    size_t energy_ok, energy_failed;
    int dup_of[MAX_ID];     /* subject -> the subject it duplicates (0: none) */
    size_t n_duplicates;
    unsigned char *dup_run; /* kinect entry -> a copy of another run of its subject */
    size_t n_dup_runs;
    int subject_rule;       /* c3d: SUBJ_* */
    int upper_lengths;      /* kinect: --upper-lengths */
    struct c3d_file *c3d;   /* c3d: the files, their subjects and runs */
    size_t n_c3d;
} ev_set;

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

static int cmp_double(const void *a, const void *b)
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
        qsort(v, n, sizeof *v, cmp_double);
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
            qsort(v, n, sizeof *v, cmp_double);
            out[k] = v[n / 2];
        } else {
            out[k] = NAN;
        }
    }
    free(v);
}

/* FNV-1a 64 of a file's bytes (0 when unreadable). */
static uint64_t file_hash(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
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
    int walked = 0;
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
        walked = gait_fit_walk_n(set->walk) > 0 &&
                 !gait_fit_walk_solve(set->walk, set->walk_res, &e2) &&
                 set->walk_res->status != GAIT_FIT_SIM_FAILED &&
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

static int load_kinect(const char *dir, const unsigned char *runs, ev_set *set, gait_error *err)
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
    if (set->fit && (rc = gait_fit_setup(&fit, NULL, err))) {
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
enum { SUBJ_AUTO = 0, SUBJ_PARAM = 1, SUBJ_DIR = 2, SUBJ_NAME = 3 };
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

static int load_c3d(const char *dir, const unsigned char *runs, ev_set *set, gait_error *err)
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
    if (set->fit && (rc = gait_fit_setup(&fit, NULL, err))) {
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
static void c3d_json_subjects(const ev_set *set)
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
        printf("%s{\"id\": %d, \"name\": \"", firsts ? "" : ", ", f->id);
        for (const char *c = f->subject; *c; c++)
            if (*c == '"' || *c == '\\')
                printf("\\%c", *c);
            else if ((unsigned char)*c >= 0x20)
                putchar(*c);
        printf("\", \"rule\": \"%s\", \"runs\": %d, \"strides\": %zu}", f->rule, runs, strides);
        firsts = 0;
    }
    printf("]");
}

/* FGDI layout (gait/fgdi.h): the sagittal curves of each stride. */
static int load_fgdi(const char *path, ev_set *set, gait_error *err)
{
    gait_fgdi *t = NULL;
    int rc = gait_fgdi_read(path, &t, err);
    if (rc)
        return rc;
    for (size_t i = 0; i < gait_fgdi_n(t); i++) {
        const gait_fgdi_stride *fs = gait_fgdi_get(t, i);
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

/* ------------------------------------------------------------- identify -- */

typedef struct probe_unit {
    int subject, run;
    size_t first, n; /* indices into an index array */
} probe_unit;

/* Train a model on the gallery strides (subject != skip) and fill a gallery. */
static int build_gallery(const gait_idmodel_config *cfg, const ev_set *set, const size_t *gi,
                         size_t ng, int skip, gait_idmodel **mo, gait_gallery **go, gait_error *err)
{
    double *raw = malloc((ng ? ng : 1) * GAIT_SIG_DIM * sizeof *raw);
    int64_t *subj = malloc((ng ? ng : 1) * sizeof *subj);
    if (!raw || !subj) {
        free(raw);
        free(subj);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    size_t n = 0;
    for (size_t i = 0; i < ng; i++) {
        const ev_stride *s = &set->s[gi[i]];
        if (s->subject == skip)
            continue;
        memcpy(raw + n * GAIT_SIG_DIM, s->raw, sizeof s->raw);
        subj[n++] = s->subject;
    }
    gait_idmodel *m = NULL;
    int rc = gait_idmodel_train(cfg, raw, subj, n, &m, err);
    gait_gallery *g = NULL;
    if (!rc)
        rc = gait_gallery_create(gait_idmodel_stride(m), &g, err);
    float *t = rc ? NULL : gait_match_alloc(gait_idmodel_stride(m));
    if (!rc && !t)
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    for (size_t i = 0; !rc && i < n; i++) {
        rc = gait_idmodel_project(m, raw + i * GAIT_SIG_DIM, t, NULL, err);
        if (!rc)
            rc = gait_gallery_add(g, subj[i], t, err);
    }
    gait_match_free(t);
    free(raw);
    free(subj);
    if (rc) {
        gait_idmodel_free(m);
        gait_gallery_free(g);
        return rc;
    }
    *mo = m;
    *go = g;
    return GAIT_OK;
}

/* Fused per-subject distances of one probe unit (mean over its strides). */
static int probe_distances(const gait_idmodel *m, const gait_gallery *g, const ev_set *set,
                           const size_t *pi, const probe_unit *u, gait_ident_ws *ws,
                           gait_fusion *fu, gait_candidate *cand, size_t *n_cand,
                           gait_decision *dec, gait_candidate *stride_top, gait_error *err)
{
    float *t = gait_match_alloc(gait_idmodel_stride(m));
    if (!t)
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    gait_fusion_reset(fu);
    int rc = GAIT_OK;
    gait_candidate c1;
    size_t got;
    gait_decision d1;
    for (size_t k = 0; k < u->n && !rc; k++) {
        rc = gait_idmodel_project(m, set->s[pi[u->first + k]].raw, t, NULL, err);
        if (!rc)
            rc = gait_identify(m, g, t, 1, ws, &c1, &got, &d1, err);
        if (!rc)
            rc = gait_fusion_update(fu, g, ws, err);
        if (!rc && stride_top)
            stride_top[k] = c1;
    }
    if (!rc)
        rc = gait_fusion_solve(fu, m, g, gait_gallery_n_subjects(g), cand, n_cand, dec, err);
    gait_match_free(t);
    return rc;
}


static int cmp_cand(const void *a, const void *b)
{
    double x = ((const gait_candidate *)a)->distance, y = ((const gait_candidate *)b)->distance;
    return (x > y) - (x < y);
}

/* Other fusions of a probe's strides (--stride-fusion; experimental):
 * per stride, the per-subject best distances d_ks; then per subject
 *   median: the median over strides of d_ks;
 *   znorm:  the mean over strides of (d_ks - mu_s) / sd_s, mu_s and sd_s the
 *           mean and SD of subject s's best distances from the other
 *           subjects' gallery strides (an impostor cohort of the gallery
 *           only; Auckenthaler et al. 2000 z-norm);
 *   rank:   the mean over strides of the rank of s among the subjects
 *           (Borda count), ties broken by the mean distance. */
enum { NUIS_AUTO = 0, NUIS_OFF = 1, NUIS_RUNS = 2 };
enum { FUSE_MEAN = 0, FUSE_MEDIAN = 1, FUSE_ZNORM = 2, FUSE_RANK = 3, FUSE_CENTROID = 4 };

static int znorm_stats(const gait_idmodel *m, const gait_gallery *g, double *mu, double *sd,
                       gait_error *err)
{
    size_t n = gait_gallery_n(g), S = gait_gallery_n_subjects(g), st = gait_gallery_stride(g);
    size_t dim = gait_idmodel_dim(m);
    const float *d = gait_gallery_data(g);
    double *best = malloc((S ? S : 1) * sizeof *best);
    size_t *cnt = calloc(S ? S : 1, sizeof *cnt);
    if (!best || !cnt) {
        free(best); free(cnt);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    for (size_t s = 0; s < S; s++)
        mu[s] = sd[s] = 0.0;
    for (size_t i = 0; i < n; i++) {
        int64_t a = gait_gallery_subject_of(g, i);
        for (size_t s = 0; s < S; s++)
            best[s] = INFINITY;
        for (size_t j = 0; j < n; j++) {
            int64_t b = gait_gallery_subject_of(g, j);
            if (b == a)
                continue;
            double q = 0.0;
            for (size_t k = 0; k < dim; k++) {
                double e = (double)d[i * st + k] - (double)d[j * st + k];
                q += e * e;
            }
            size_t slot = 0;
            while (slot < S && gait_gallery_subject_id(g, slot) != b)
                slot++;
            if (slot < S && q < best[slot])
                best[slot] = q;
        }
        for (size_t s = 0; s < S; s++)
            if (isfinite(best[s])) {
                double v = sqrt(best[s]);
                mu[s] += v;
                sd[s] += v * v;
                cnt[s]++;
            }
    }
    for (size_t s = 0; s < S; s++) {
        double c = (double)(cnt[s] ? cnt[s] : 1);
        mu[s] /= c;
        sd[s] = sqrt(fmax(sd[s] / c - mu[s] * mu[s], 1e-12));
    }
    free(best); free(cnt);
    return GAIT_OK;
}

static int probe_distances_alt(const gait_idmodel *m, const gait_gallery *g, const ev_set *set,
                               const size_t *pi, const probe_unit *u, gait_ident_ws *ws, int mode,
                               gait_candidate *cand, size_t *n_cand, gait_decision *dec,
                               gait_candidate *stride_top, gait_error *err)
{
    size_t S = gait_gallery_n_subjects(g);
    float *t = gait_match_alloc(gait_idmodel_stride(m));
    double *D = malloc((u->n ? u->n : 1) * S * sizeof *D), *mu = malloc(S * sizeof *mu),
           *sd = malloc(S * sizeof *sd), *col = malloc((u->n ? u->n : 1) * sizeof *col);
    int rc = (!t || !D || !mu || !sd || !col) ? gait_error_set(err, GAIT_ENOMEM, "eval: out of memory") : GAIT_OK;
    if (!rc && mode == FUSE_ZNORM)
        rc = znorm_stats(m, g, mu, sd, err);
    for (size_t k = 0; k < u->n && !rc; k++) {
        gait_candidate c1;
        size_t got;
        gait_decision d1;
        rc = gait_idmodel_project(m, set->s[pi[u->first + k]].raw, t, NULL, err);
        if (!rc)
            rc = gait_identify(m, g, t, 1, ws, &c1, &got, &d1, err);
        if (!rc) {
            memcpy(D + k * S, gait_ident_ws_subject_dist(ws), S * sizeof *D);
            if (stride_top)
                stride_top[k] = c1;
        }
    }
    if (!rc && mode == FUSE_CENTROID) {
        /* the probe's templates averaged, matched once */
        size_t st = gait_idmodel_stride(m);
        float *c = gait_match_alloc(st);
        if (!c)
            rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        for (size_t j = 0; !rc && j < st; j++)
            c[j] = 0.0f;
        for (size_t k = 0; k < u->n && !rc; k++) {
            rc = gait_idmodel_project(m, set->s[pi[u->first + k]].raw, t, NULL, err);
            for (size_t j = 0; !rc && j < st; j++)
                c[j] += t[j] / (float)u->n;
        }
        gait_candidate c1;
        size_t got;
        gait_decision d1;
        if (!rc)
            rc = gait_identify(m, g, c, 1, ws, &c1, &got, &d1, err);
        for (size_t k = 0; !rc && k < u->n; k++)
            memcpy(D + k * S, gait_ident_ws_subject_dist(ws), S * sizeof *D);
        gait_match_free(c);
    }
    if (!rc) {
        for (size_t s = 0; s < S; s++) {
            double v = 0.0, mean = 0.0;
            for (size_t k = 0; k < u->n; k++)
                mean += D[k * S + s] / (double)u->n;
            if (mode == FUSE_MEDIAN) {
                for (size_t k = 0; k < u->n; k++)
                    col[k] = D[k * S + s];
                qsort(col, u->n, sizeof *col, cmp_double);
                v = u->n % 2 ? col[u->n / 2] : 0.5 * (col[u->n / 2 - 1] + col[u->n / 2]);
            } else if (mode == FUSE_ZNORM) {
                v = (mean - mu[s]) / sd[s];
            } else if (mode == FUSE_RANK) {
                for (size_t k = 0; k < u->n; k++) {
                    size_t r = 0;
                    for (size_t o = 0; o < S; o++)
                        r += D[k * S + o] < D[k * S + s];
                    v += (double)r / (double)u->n;
                }
                v += 1e-6 * mean;
            } else {
                v = mean;
            }
            cand[s].subject = gait_gallery_subject_id(g, s);
            cand[s].distance = v;
            cand[s].score = gait_idmodel_score(m, mean);
            cand[s].llr = 0.0;
        }
        qsort(cand, S, sizeof *cand, cmp_cand);
        *n_cand = S;
        dec->subject = cand[0].subject;
        dec->distance = cand[0].distance;
        dec->score = cand[0].score;
        dec->threshold = gait_idmodel_threshold(m);
        /* the model's threshold is a distance: it means nothing to z-norm
         * and rank scores */
        dec->accepted = mode == FUSE_MEDIAN && cand[0].distance <= dec->threshold;
    }
    gait_match_free(t);
    free(D); free(mu); free(sd); free(col);
    return rc;
}

/* Side-separated matching (--side-match min; off by default): an abnormality
 * of one leg perturbs that leg's curves in every stride, as the
 * ipsilateral curves of its own strides and the contralateral ones of the
 * other side's. Here the model learns the gallery strides with their
 * contralateral curves left out (NaN: unused columns), so that a template
 * of a left stride describes the left leg (and the trunk, the lengths and
 * the spatiotemporal parameters) only; each side has a gallery of its own
 * strides. A probe's distance to a subject is, per side, the mean over the
 * probe's strides of that side of the best distance to the subject's
 * templates of the same side, and then the smaller of the two sides: the
 * unaffected leg decides. The rule is fixed a priori (no parameter, nothing
 * fitted on probes). */
static void mask_contralateral(double *raw)
{
    for (size_t j = GAIT_SIG_OFF_ANGLES + GAIT_SIG_N_CURVES * GAIT_SIG_POINTS;
         j < GAIT_SIG_OFF_ANGLES + GAIT_SIG_N_ANGLES; j++)
        raw[j] = NAN;
}

static int build_side_galleries(const gait_idmodel_config *cfg, const ev_set *set,
                                const size_t *gi, size_t ng, int skip, gait_idmodel **mo,
                                gait_gallery *go[2], gait_error *err)
{
    double *raw = malloc((ng ? ng : 1) * GAIT_SIG_DIM * sizeof *raw);
    int64_t *subj = malloc((ng ? ng : 1) * sizeof *subj);
    int *side = malloc((ng ? ng : 1) * sizeof *side);
    if (!raw || !subj || !side) {
        free(raw); free(subj); free(side);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    size_t n = 0;
    for (size_t i = 0; i < ng; i++) {
        const ev_stride *s = &set->s[gi[i]];
        if (s->subject == skip)
            continue;
        memcpy(raw + n * GAIT_SIG_DIM, s->raw, sizeof s->raw);
        mask_contralateral(raw + n * GAIT_SIG_DIM);
        side[n] = s->side;
        subj[n++] = s->subject;
    }
    gait_idmodel *m = NULL;
    gait_gallery *g[2] = { NULL, NULL };
    int rc = gait_idmodel_train(cfg, raw, subj, n, &m, err);
    for (int k = 0; k < 2 && !rc; k++)
        rc = gait_gallery_create(gait_idmodel_stride(m), &g[k], err);
    float *t = rc ? NULL : gait_match_alloc(gait_idmodel_stride(m));
    if (!rc && !t)
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    for (size_t i = 0; !rc && i < n; i++) {
        rc = gait_idmodel_project(m, raw + i * GAIT_SIG_DIM, t, NULL, err);
        if (!rc)
            rc = gait_gallery_add(g[side[i]], subj[i], t, err);
    }
    gait_match_free(t);
    free(raw); free(subj); free(side);
    if (!rc && (gait_gallery_n(g[0]) == 0 || gait_gallery_n(g[1]) == 0))
        rc = gait_error_set(err, GAIT_ENODATA, "eval: no gallery stride of one side");
    if (rc) {
        gait_idmodel_free(m);
        gait_gallery_free(g[0]);
        gait_gallery_free(g[1]);
        return rc;
    }
    *mo = m;
    go[0] = g[0];
    go[1] = g[1];
    return GAIT_OK;
}


/* Score fusion over feature groups (--fusion G1+G2..., off by default): one
 * model per group set (e.g. lengths+all: a lengths-only expert beside the
 * full signature; each its own LDA, calibration and threshold, learned on
 * the gallery by leave-one-subject-out), a probe's
 * per-subject fused distance per model as in probe_distances, and the
 * log-likelihood ratios a_k + b_k d_k summed over the models (the fusion
 * of independent calibrated experts; no weight is fitted on probes: the
 * calibrations come from the gallery alone). The fused "distance" of a
 * subject is -sum_k llr_k, so that smaller is better as elsewhere. */
#define MAX_FUSE 4

typedef struct fuse_set {
    size_t k;
    gait_idmodel *m[MAX_FUSE];
    gait_gallery *g[MAX_FUSE];
} fuse_set;

static void fuse_free(fuse_set *f)
{
    for (size_t i = 0; i < f->k; i++) {
        gait_idmodel_free(f->m[i]);
        gait_gallery_free(f->g[i]);
    }
    f->k = 0;
}

static int fuse_build(const gait_idmodel_config *cfg, const unsigned *groups, size_t k,
                      const ev_set *set, const size_t *gi, size_t ng, int skip, fuse_set *f,
                      gait_error *err)
{
    memset(f, 0, sizeof *f);
    for (size_t i = 0; i < k; i++) {
        gait_idmodel_config c = *cfg;
        c.groups = groups[i];
        int rc = build_gallery(&c, set, gi, ng, skip, &f->m[i], &f->g[i], err);
        if (rc) {
            fuse_free(f);
            return rc;
        }
        f->k = i + 1;
    }
    return GAIT_OK;
}

static int probe_distances_fused(const fuse_set *f, const ev_set *set, const size_t *pi,
                                 const probe_unit *u, gait_ident_ws *ws, gait_fusion *fu,
                                 gait_candidate *cand, size_t *n_cand, gait_decision *dec,
                                 gait_candidate *stride_top, gait_error *err)
{
    size_t S = gait_gallery_n_subjects(f->g[0]);
    gait_candidate *c = malloc((S ? S : 1) * sizeof *c);
    gait_candidate *acc = malloc((S ? S : 1) * sizeof *acc);
    if (!c || !acc) {
        free(c); free(acc);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    int rc = GAIT_OK;
    double thr = 0.0;
    for (size_t s = 0; s < S; s++) {
        acc[s].subject = gait_gallery_subject_id(f->g[0], s);
        acc[s].llr = 0.0;
    }
    for (size_t k = 0; k < f->k && !rc; k++) {
        size_t nc = 0;
        gait_decision d1;
        rc = probe_distances(f->m[k], f->g[k], set, pi, u, ws, fu, c, &nc, &d1,
                             k == 0 ? stride_top : NULL, err);
        if (rc)
            break;
        double a, b;
        gait_idmodel_calibration(f->m[k], &a, &b);
        thr += a + b * gait_idmodel_threshold(f->m[k]);
        for (size_t j = 0; j < nc; j++)
            for (size_t s = 0; s < S; s++)
                if (acc[s].subject == c[j].subject)
                    acc[s].llr += a + b * c[j].distance;
    }
    if (!rc) {
        for (size_t s = 0; s < S; s++) {
            acc[s].distance = -acc[s].llr;
            acc[s].score = 1.0 / (1.0 + exp(-acc[s].llr));
        }
        qsort(acc, S, sizeof *acc, cmp_cand);
        memcpy(cand, acc, S * sizeof *acc);
        *n_cand = S;
        dec->subject = acc[0].subject;
        dec->distance = acc[0].distance;
        dec->score = acc[0].score;
        /* accept when the fused LLR beats the sum of the models' own
         * threshold LLRs (each at its gallery-set false-match rate) */
        dec->threshold = -thr;
        dec->accepted = acc[0].distance <= dec->threshold;
    }
    free(c); free(acc);
    return rc;
}

/* Candidates of one probe unit by side-separated matching (see above):
 * cand receives every subject of either gallery, ascending distance. */
static int probe_distances_side(const gait_idmodel *m, gait_gallery *const g[2], const ev_set *set,
                                const size_t *pi, const probe_unit *u, gait_ident_ws *ws,
                                gait_fusion *fu, gait_candidate *cand, size_t *n_cand,
                                gait_decision *dec, gait_candidate *stride_top, gait_error *err)
{
    float *t = gait_match_alloc(gait_idmodel_stride(m));
    size_t cap = gait_gallery_n_subjects(g[0]) + gait_gallery_n_subjects(g[1]);
    gait_candidate *sc = malloc((cap ? cap : 1) * sizeof *sc);
    double *raw = malloc(GAIT_SIG_DIM * sizeof *raw);
    if (!t || !sc || !raw) {
        gait_match_free(t); free(sc); free(raw);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    int rc = GAIT_OK;
    size_t nc = 0;
    for (int side = 0; side < 2 && !rc; side++) {
        gait_fusion_reset(fu);
        size_t used = 0;
        for (size_t k = 0; k < u->n && !rc; k++) {
            const ev_stride *s = &set->s[pi[u->first + k]];
            if (s->side != side)
                continue;
            gait_candidate c1;
            size_t got;
            gait_decision d1;
            memcpy(raw, s->raw, GAIT_SIG_DIM * sizeof *raw);
            mask_contralateral(raw);
            rc = gait_idmodel_project(m, raw, t, NULL, err);
            if (!rc)
                rc = gait_identify(m, g[side], t, 1, ws, &c1, &got, &d1, err);
            if (!rc)
                rc = gait_fusion_update(fu, g[side], ws, err);
            if (!rc && stride_top)
                stride_top[k] = c1;
            used++;
        }
        if (rc || !used)
            continue;
        size_t ns = gait_gallery_n_subjects(g[side]), got = 0;
        gait_decision d1;
        rc = gait_fusion_solve(fu, m, g[side], ns, sc + nc, &got, &d1, err);
        if (rc)
            break;
        /* merge: the smaller distance of the two sides per subject */
        size_t w = nc;
        for (size_t c = nc; c < nc + got; c++) {
            size_t o = 0;
            while (o < nc && sc[o].subject != sc[c].subject)
                o++;
            if (o < nc) {
                if (sc[c].distance < sc[o].distance)
                    sc[o] = sc[c];
            } else {
                sc[w++] = sc[c];
            }
        }
        nc = w;
    }
    if (!rc && nc == 0)
        rc = gait_error_set(err, GAIT_ENODATA, "eval: probe sub%d run%d: no stride", u->subject, u->run);
    if (!rc) {
        qsort(sc, nc, sizeof *sc, cmp_cand);
        for (size_t c = 0; c < nc; c++) {
            sc[c].score = gait_idmodel_score(m, sc[c].distance);
            double a, b;
            gait_idmodel_calibration(m, &a, &b);
            sc[c].llr = a + b * sc[c].distance;
            cand[c] = sc[c];
        }
        *n_cand = nc;
        dec->subject = sc[0].subject;
        dec->distance = sc[0].distance;
        dec->score = sc[0].score;
        dec->threshold = gait_idmodel_threshold(m);
        dec->accepted = sc[0].distance <= dec->threshold;
    }
    gait_match_free(t); free(sc); free(raw);
    return rc;
}
static void json_or_text(int json, int *first, const char *name, double v)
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

static int write_plots(const char *dir, const double *gen, size_t ng, const double *imp, size_t ni,
                       const double *cmc, size_t max_rank, const char *tag, gait_error *err)
{
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return gait_error_set(err, GAIT_EIO, "%s: %s", dir, strerror(errno));
    enum { NP = 400 };
    double fmr[NP], fnmr[NP];
    int rc = gait_eval_det(gen, ng, imp, ni, NP, fmr, fnmr, err);
    if (rc)
        return rc;
    /* DET on log-log axes: log10 of the rates, zeros clipped to 1e-4 */
    double lx[NP], ly[NP];
    for (int i = 0; i < NP; i++) {
        lx[i] = log10(fmax(fmr[i], 1e-4));
        ly[i] = log10(fmax(fnmr[i], 1e-4));
    }
    char path[4096], title[256];
    gait_plot *p = NULL;
    if ((rc = gait_plot_create(&p, 800, 600, err)))
        return rc;
    snprintf(title, sizeof title, "DET (%s)", tag);
    gait_plot_set_title(p, title);
    gait_plot_set_labels(p, "log10 FMR", "log10 FNMR");
    rc = gait_plot_add_line(p, lx, ly, NP, 0x1f77b4, 2, GAIT_PLOT_SOLID, tag, err);
    snprintf(path, sizeof path, "%s/det.png", dir);
    if (!rc)
        rc = gait_plot_save_png(p, path, err);
    gait_plot_free(p);
    if (rc)
        return rc;
    double rx[64];
    for (size_t r = 0; r < max_rank; r++)
        rx[r] = (double)(r + 1);
    if ((rc = gait_plot_create(&p, 800, 600, err)))
        return rc;
    snprintf(title, sizeof title, "CMC (%s)", tag);
    gait_plot_set_title(p, title);
    gait_plot_set_labels(p, "rank", "identification rate");
    gait_plot_set_ylim(p, 0.0, 1.0);
    rc = gait_plot_add_line(p, rx, cmc, max_rank, 0xd62728, 2, GAIT_PLOT_SOLID, tag, err);
    snprintf(path, sizeof path, "%s/cmc.png", dir);
    if (!rc)
        rc = gait_plot_save_png(p, path, err);
    gait_plot_free(p);
    return rc;
}

/* The nuisance set of a model (--nuisance): the strides flagged in nflag
 * of every subject but skip (the probe walker), in cfg's nuisance fields;
 * *buf and *sub are allocated (freed by the caller). */
static int nuisance_cfg(const ev_set *set, const unsigned char *nflag, int skip,
                        gait_idmodel_config *cfg, double **buf, int64_t **sub, gait_error *err)
{
    size_t n = 0;
    for (size_t i = 0; i < set->n; i++)
        n += nflag[i] && set->s[i].subject != skip;
    double *r = malloc((n ? n : 1) * GAIT_SIG_DIM * sizeof *r);
    int64_t *q = malloc((n ? n : 1) * sizeof *q);
    if (!r || !q) {
        free(r);
        free(q);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    n = 0;
    for (size_t i = 0; i < set->n; i++)
        if (nflag[i] && set->s[i].subject != skip) {
            memcpy(r + n * GAIT_SIG_DIM, set->s[i].raw, sizeof set->s[i].raw);
            q[n++] = set->s[i].subject;
        }
    cfg->nuisance_raw = r;
    cfg->nuisance_subject = q;
    cfg->n_nuisance = n;
    *buf = r;
    *sub = q;
    return GAIT_OK;
}

static int eval_identify(const ev_set *set, const unsigned char *gruns, const unsigned char *pruns,
                         const gait_idmodel_config *cfg0, int side_match, const unsigned *fg,
                         size_t nfg, int stride_fusion, int nuis_mode, const unsigned char *nuis_runs,
                         const char *plot_dir, int json, int verbose, gait_error *err)
{
    gait_idmodel_config cfgv = *cfg0;
    unsigned char *nuis = NULL; /* per stride: in the nuisance set */
    size_t n_nuis = 0;
    if (nfg || side_match)
        nuis_mode = NUIS_OFF; /* those build their own models */
    if (nuis_mode != NUIS_OFF && !nfg && !side_match) {
        unsigned gcond = 0;
        for (size_t i = 0; i < set->n; i++)
            if (gruns[set->s[i].run] && set->s[i].condition >= 0 && set->s[i].condition < 32)
                gcond |= 1u << set->s[i].condition;
        nuis = calloc(set->n ? set->n : 1, 1);
        if (!nuis)
            return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        for (size_t i = 0; i < set->n; i++) {
            const ev_stride *q = &set->s[i];
            if (nuis_mode == NUIS_AUTO)
                nuis[i] = pruns[q->run] && !gruns[q->run] && q->condition >= 0 &&
                          q->condition < 32 && !(gcond & (1u << q->condition));
            else
                nuis[i] = nuis_runs[q->run];
            n_nuis += nuis[i];
        }
        if (!n_nuis) {
            free(nuis);
            nuis = NULL;
        }
    }
    const gait_idmodel_config *cfg = &cfgv;
    double *nbuf = NULL;
    int64_t *nsub = NULL;
    int nuis_subject = -1; /* the probe walker the model m was built without */
    fuse_set fs, fs2;
    memset(&fs, 0, sizeof fs);
    int rc = GAIT_OK;
    size_t *gi = malloc(set->n * sizeof *gi), *pi = malloc(set->n * sizeof *pi);
    probe_unit *units = malloc(set->n * sizeof *units);
    if (!gi || !pi || !units) {
        free(gi); free(pi); free(units); free(nuis);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    size_t ng = 0, np = 0, nu = 0;
    for (size_t i = 0; i < set->n; i++)
        if (gruns[set->s[i].run])
            gi[ng++] = i;
    /* probe units: strides of one (subject, run), in load order */
    for (size_t i = 0; i < set->n; i++) {
        const ev_stride *s = &set->s[i];
        if (!pruns[s->run] || gruns[s->run])
            continue;
        if (!nu || units[nu - 1].subject != s->subject || units[nu - 1].run != s->run) {
            units[nu].subject = s->subject;
            units[nu].run = s->run;
            units[nu].first = np;
            units[nu].n = 0;
            nu++;
        }
        pi[np++] = i;
        units[nu - 1].n++;
    }
    {
        /* enough for an identification figure? a model needs >= 2 gallery
         * subjects, >= 3 gallery strides, one subject with >= 2; a figure
         * needs a probe of an enrolled subject. Otherwise say so (status
         * "insufficient") rather than fail: a small C3D folder is a valid
         * dataset. */
        size_t sg = 0, multi = 0, nprobe = 0;
        for (size_t i = 0; i < ng; i++) {
            int subj = set->s[gi[i]].subject, first = 1;
            size_t c = 0;
            for (size_t j = 0; j < ng; j++) {
                first &= !(j < i && set->s[gi[j]].subject == subj);
                c += set->s[gi[j]].subject == subj;
            }
            sg += (size_t)first;
            multi += first && c >= 2;
        }
        for (size_t u = 0; u < nu; u++)
            for (size_t i = 0; i < ng; i++)
                if (set->s[gi[i]].subject == units[u].subject) {
                    nprobe++;
                    break;
                }
        if (sg < 2 || ng < 3 || !multi || !nprobe) {
            char why[256];
            if (sg < 2 || ng < 3 || !multi)
                snprintf(why, sizeof why, "identification needs >= 2 subjects with strides in the "
                         "gallery runs (>= 3 strides, one subject with >= 2): found %zu subjects, "
                         "%zu strides", sg, ng);
            else
                snprintf(why, sizeof why, "no probe run of a gallery subject: %zu probe runs, none "
                         "of the %zu gallery subjects", nu, sg);
            if (json) {
                printf("{\"protocol\": \"identify\", \"dataset\": \"%s\", \"status\": "
                       "\"insufficient\", \"note\": \"%s\", \"n_subjects\": %zu, \"n_probes\": %zu, "
                       "\"n_gallery_strides\": %zu, \"n_probe_strides\": %zu, \"n_files\": %zu, "
                       "\"n_files_failed\": %zu, \"rank1\": null, \"eer\": null, "
                       "\"fnmr_at_fmr_1pct\": null, \"dir_at_fpir_1pct\": null",
                       set->c3d ? "c3d" : "kinect", why, sg, nprobe, ng, np, set->files,
                       set->failed);
                if (set->c3d)
                    c3d_json_subjects(set);
                printf("}\n");
            } else {
                printf("identification: not enough data: %s\n", why);
            }
            goto out_free;
        }
    }
    gait_idmodel *m = NULL;
    gait_gallery *g = NULL;
    gait_idmodel *ms = NULL;
    gait_gallery *gs[2] = { NULL, NULL };
    if (nuis && (rc = nuisance_cfg(set, nuis, -1, &cfgv, &nbuf, &nsub, err)))
        goto out_free;
    rc = build_gallery(cfg, set, gi, ng, -1, &m, &g, err);
    if (!rc && nfg)
        rc = fuse_build(cfg, fg, nfg, set, gi, ng, -1, &fs, err);
    else if (!rc && side_match)
        rc = build_side_galleries(cfg, set, gi, ng, -1, &ms, gs, err);
    if (rc) {
        gait_idmodel_free(m);
        gait_gallery_free(g);
        goto out_free;
    }
    size_t S = gait_gallery_n_subjects(g);
    gait_ident_ws *ws = NULL;
    gait_fusion *fu = NULL;
    gait_candidate *cand = malloc(S * sizeof *cand), *stop = malloc((np ? np : 1) * sizeof *stop);
    double *gen = malloc((nu ? nu : 1) * sizeof *gen), *imp = malloc((nu ? nu : 1) * S * sizeof *imp);
    double *kbest = malloc((nu ? nu : 1) * sizeof *kbest), *ubest = malloc((nu ? nu : 1) * sizeof *ubest);
    int *kcorr = malloc((nu ? nu : 1) * sizeof *kcorr), *kacc = malloc((nu ? nu : 1) * sizeof *kacc);
    size_t *rank = malloc((nu ? nu : 1) * sizeof *rank);
    if (!cand || !stop || !gen || !imp || !kbest || !ubest || !kcorr || !kacc || !rank) {
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        goto out;
    }
    if ((rc = gait_ident_ws_create(gait_gallery_n(g) + 1, S + 1, &ws, err)) ||
        (rc = gait_fusion_setup(&fu, 1024, S + 1, err)))
        goto out;
    size_t nk = 0, ngen = 0, nimp = 0, stride_ok = 0, stride_n = 0, n_unenrolled = 0;
    for (size_t u = 0; u < nu; u++) {
        int enrolled = 0;
        for (size_t s = 0; s < S; s++)
            enrolled |= gait_gallery_subject_id(g, s) == units[u].subject;
        if (!enrolled) {
            n_unenrolled++;
            continue;
        }
        size_t nc = 0;
        gait_decision dec;
        if (nuis && units[u].subject != nuis_subject) {
            /* the model that scores this walker never saw its nuisance runs */
            free(nbuf);
            free(nsub);
            nbuf = NULL;
            nsub = NULL;
            gait_idmodel_free(m);
            gait_gallery_free(g);
            m = NULL;
            g = NULL;
            if ((rc = nuisance_cfg(set, nuis, units[u].subject, &cfgv, &nbuf, &nsub, err)) ||
                (rc = build_gallery(cfg, set, gi, ng, -1, &m, &g, err)))
                goto out;
            nuis_subject = units[u].subject;
        }
        if (nfg)
            rc = probe_distances_fused(&fs, set, pi, &units[u], ws, fu, cand, &nc, &dec,
                                       stop + units[u].first, err);
        else if (side_match)
            rc = probe_distances_side(ms, gs, set, pi, &units[u], ws, fu, cand, &nc, &dec,
                                      stop + units[u].first, err);
        else if (stride_fusion)
            rc = probe_distances_alt(m, g, set, pi, &units[u], ws, stride_fusion, cand, &nc, &dec,
                                     stop + units[u].first, err);
        else
            rc = probe_distances(m, g, set, pi, &units[u], ws, fu, cand, &nc, &dec,
                                 stop + units[u].first, err);
        if (rc)
            goto out;
        size_t r = 0;
        for (size_t c = 0; c < nc; c++) {
            if (cand[c].subject == units[u].subject) {
                r = c + 1;
                gen[ngen++] = cand[c].distance;
            } else {
                imp[nimp++] = cand[c].distance;
            }
        }
        for (size_t k = 0; k < units[u].n; k++) {
            stride_ok += stop[units[u].first + k].subject == units[u].subject;
            stride_n++;
        }
        if (verbose)
            fprintf(stderr, "probe sub%d run%d: %zu strides, rank %zu, best sub%lld d %.3f (%s), "
                    "true d %.3f\n", units[u].subject, units[u].run, units[u].n, r,
                    (long long)cand[0].subject, cand[0].distance, dec.accepted ? "accepted" : "unknown",
                    r ? cand[r - 1].distance : NAN);
        rank[nk] = r;
        kcorr[nk] = r == 1;
        kbest[nk] = cand[0].distance;
        kacc[nk] = r == 1 && dec.accepted;
        nk++;
    }
    if (nk == 0) {
        rc = gait_error_set(err, GAIT_ENODATA, "eval: no probe of an enrolled subject");
        goto out;
    }
    /* unknowns: each gallery subject removed from model and gallery in turn
     * (its nuisance rows, if any, are ignored: it is not in the training) */
    if (nuis) {
        free(nbuf);
        free(nsub);
        nbuf = NULL;
        nsub = NULL;
        if ((rc = nuisance_cfg(set, nuis, -1, &cfgv, &nbuf, &nsub, err)))
            goto out;
    }
    size_t nun = 0, un_acc = 0;
    for (size_t s = 0; s < S && !rc; s++) {
        int subj = (int)gait_gallery_subject_id(g, s);
        gait_idmodel *m2 = NULL;
        gait_gallery *g2 = NULL, *gs2[2] = { NULL, NULL };
        memset(&fs2, 0, sizeof fs2);
        if (nfg)
            rc = fuse_build(cfg, fg, nfg, set, gi, ng, subj, &fs2, err);
        else if (side_match)
            rc = build_side_galleries(cfg, set, gi, ng, subj, &m2, gs2, err);
        else
            rc = build_gallery(cfg, set, gi, ng, subj, &m2, &g2, err);
        if (rc)
            break;
        for (size_t u = 0; u < nu && !rc; u++) {
            if (units[u].subject != subj)
                continue;
            size_t nc = 0;
            gait_decision dec;
            if (nfg)
                rc = probe_distances_fused(&fs2, set, pi, &units[u], ws, fu, cand, &nc, &dec, NULL, err);
            else if (side_match)
                rc = probe_distances_side(m2, gs2, set, pi, &units[u], ws, fu, cand, &nc, &dec, NULL, err);
            else if (stride_fusion)
                rc = probe_distances_alt(m2, g2, set, pi, &units[u], ws, stride_fusion, cand, &nc, &dec, NULL, err);
            else
                rc = probe_distances(m2, g2, set, pi, &units[u], ws, fu, cand, &nc, &dec, NULL, err);
            if (!rc) {
                ubest[nun++] = cand[0].distance;
                un_acc += dec.accepted;
            }
        }
        gait_idmodel_free(m2);
        gait_gallery_free(g2);
        gait_gallery_free(gs2[0]);
        gait_gallery_free(gs2[1]);
        fuse_free(&fs2);
    }
    if (rc)
        goto out;
    double cmc[64];
    size_t max_rank = S < 10 ? S : 10;
    gait_eval_cmc(rank, nk, max_rank, cmc, NULL);
    double eer = NAN, fnmr1 = NAN, dir1 = NAN;
    gait_eval_eer(gen, ngen, imp, nimp, &eer, NULL, NULL);
    gait_eval_fnmr_at_fmr(gen, ngen, imp, nimp, 0.01, &fnmr1, NULL, NULL);
    if (nun)
        gait_eval_dir_at_fpir(kcorr, kbest, nk, ubest, nun, 0.01, &dir1, NULL, NULL);
    size_t nacc = 0;
    for (size_t i = 0; i < nk; i++)
        nacc += (size_t)kacc[i];
    char gname[128];
    gait_sig_groups_name(cfg->groups, gname, sizeof gname);
    int few = S < 5 || nk < 5;
    int first = 1;
    if (json)
        printf("{\"protocol\": \"identify\", \"dataset\": \"%s\", \"status\": \"%s\", "
               "%s\"features\": \"%s\", \"upper_lengths\": %s, \"stride_fusion\": \"%s\", "
               "\"side_match\": \"%s\", \"nuisance\": \"%s\", "
               "\"space\": \"%s\", ", set->c3d ? "c3d" : "kinect", few ? "too_few" : "ok",
               few ? "\"note\": \"fewer than 5 subjects or 5 probe runs: the figures are computed "
                     "but say little\", " : "", gname, set->upper_lengths ? "true" : "false",
               (const char *[]){ "mean", "median", "znorm", "rank", "centroid" }[stride_fusion],
               side_match ? "min" : "off",
               nuis_mode == NUIS_OFF ? "off" : nuis_mode == NUIS_AUTO ? "auto" : "runs",
               cfg->space == GAIT_ID_SPACE_LDA ? "lda" : cfg->space == GAIT_ID_SPACE_WCCN ? "wccn" : "plain");
    else
        printf("identification, features %s%s\n", gname,
               few ? " (fewer than 5 subjects or 5 probe runs: the figures say little)" : "");
    json_or_text(json, &first, "n_subjects", (double)S);
    json_or_text(json, &first, "n_probes", (double)nk);
    json_or_text(json, &first, "n_gallery_strides", (double)gait_gallery_n(g));
    json_or_text(json, &first, "n_probe_strides", (double)stride_n);
    json_or_text(json, &first, "n_nuisance_strides", (double)n_nuis);
    json_or_text(json, &first, "template_dim", (double)gait_idmodel_dim(side_match ? ms : m));
    json_or_text(json, &first, "rank1", cmc[0]);
    json_or_text(json, &first, "rank5", cmc[max_rank >= 5 ? 4 : max_rank - 1]);
    json_or_text(json, &first, "rank1_per_stride", stride_n ? (double)stride_ok / (double)stride_n : NAN);
    json_or_text(json, &first, "eer", eer);
    json_or_text(json, &first, "fnmr_at_fmr_1pct", fnmr1);
    json_or_text(json, &first, "dir_at_fpir_1pct", dir1);
    json_or_text(json, &first, "n_unknown_probes", (double)nun);
    json_or_text(json, &first, "model_threshold", gait_idmodel_threshold(side_match ? ms : m));
    json_or_text(json, &first, "dir_at_model_threshold", (double)nacc / (double)nk);
    json_or_text(json, &first, "fpir_at_model_threshold", nun ? (double)un_acc / (double)nun : NAN);
    json_or_text(json, &first, "n_unenrolled_probes", (double)n_unenrolled);
    json_or_text(json, &first, "n_rejected_strides", (double)set->rejected);
    /* null: the energy group is out (not computed) */
    json_or_text(json, &first, "n_strides_energy", set->dynw ? (double)set->energy_ok : NAN);
    json_or_text(json, &first, "n_strides_energy_failed", set->dynw ? (double)set->energy_failed : NAN);
    if (set->fit) {
        json_or_text(json, &first, "n_strides_fitted", (double)set->fit_ok);
        if (set->walk) {
            json_or_text(json, &first, "n_walks_fitted", (double)set->walk_runs);
            json_or_text(json, &first, "n_strides_from_walks", (double)set->walk_strides);
        }
        json_or_text(json, &first, "n_strides_fit_failed", (double)set->fit_failed);
        json_or_text(json, &first, "fit_seconds_per_stride",
                     set->fit_ok + set->fit_failed ? set->fit_seconds / (double)(set->fit_ok + set->fit_failed) : NAN);
    }
    json_or_text(json, &first, "n_duplicate_subjects_left_out",
                 set->keep_duplicates ? 0.0 : (double)set->n_duplicates);
    json_or_text(json, &first, "n_duplicate_runs_left_out",
                 set->keep_duplicates ? 0.0 : (double)set->n_dup_runs);
    if (json) {
        printf(", \"cmc\": [");
        for (size_t r = 0; r < max_rank; r++)
            printf("%s%.4f", r ? ", " : "", cmc[r]);
        printf("]");
        if (set->c3d)
            c3d_json_subjects(set);
        printf("}\n");
    }
    if (plot_dir)
        rc = write_plots(plot_dir, gen, ngen, imp, nimp, cmc, max_rank, gname, err);
out:
    gait_fusion_cleanup(fu);
    gait_ident_ws_free(ws);
    free(cand); free(stop); free(gen); free(imp); free(kbest); free(ubest); free(kcorr);
    free(kacc); free(rank);
    gait_idmodel_free(m);
    gait_gallery_free(g);
    gait_idmodel_free(ms);
    gait_gallery_free(gs[0]);
    gait_gallery_free(gs[1]);
out_free:
    free(nbuf);
    free(nsub);
    free(nuis);
    fuse_free(&fs);
    free(gi); free(pi); free(units);
    return rc;
}

/* ------------------------------------------------------------ deviation -- */

/* Train a deviation model on the strides selected by take(i) != 0. */
static int train_dev(const ev_set *set, const unsigned char *take, unsigned joints, int whiten,
                     gait_devmodel **out, gait_error *err)
{
    double *cv = malloc((set->n ? set->n : 1) * DEV_PER * sizeof *cv);
    if (!cv)
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    size_t n = 0;
    for (size_t i = 0; i < set->n; i++)
        if (take[i])
            memcpy(cv + n++ * DEV_PER, set->s[i].dev, sizeof set->s[i].dev);
    gait_devmodel_config cfg;
    gait_devmodel_config_default(&cfg);
    cfg.joints = joints;
    cfg.whiten = whiten;
    int rc = gait_devmodel_train(&cfg, cv, n, out, err);
    free(cv);
    return rc;
}

/* Mean over the strides of subject s in the runs of runs[] (or run r when
 * runs is NULL) of the right-minus-left difference of leg feature f (NaN
 * when none). */
static double leg_asym(const ev_set *set, int s, const unsigned char *runs, int r, int f)
{
    double acc = 0.0;
    size_t c = 0;
    for (size_t i = 0; i < set->n; i++) {
        const ev_stride *q = &set->s[i];
        if (q->subject != s || (runs ? !runs[q->run] : q->run != r))
            continue;
        double d = q->leg[1][f] - q->leg[0][f];
        if (isfinite(d)) {
            acc += d;
            c++;
        }
    }
    return c ? acc / (double)c : NAN;
}

static int eval_dev_kinect(const ev_set *set, const unsigned char *nruns, const unsigned char *aruns,
                           int own_baseline, unsigned joints, int whiten, int json, gait_error *err)
{
    int rc = GAIT_OK;
    unsigned char *take = malloc(set->n);
    gait_dev_score *sc = malloc(set->n * sizeof *sc), *sc_opp = malloc(set->n * sizeof *sc_opp);
    int *ok = calloc(set->n, sizeof *ok), *ok_opp = calloc(set->n, sizeof *ok_opp);
    double *pos = malloc(set->n * sizeof *pos), *neg = malloc(set->n * sizeof *neg);
    double *spos = malloc(set->n * sizeof *spos), *sneg = malloc(set->n * sizeof *sneg);
    if (!take || !sc || !ok || !sc_opp || !ok_opp || !pos || !neg || !spos || !sneg) {
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        goto out;
    }
    int maxs = 0;
    size_t n_unscored = 0;
    for (size_t i = 0; i < set->n; i++)
        maxs = set->s[i].subject > maxs ? set->s[i].subject : maxs;
    /* leave-one-subject-out: the model that scores subject s never saw it */
    for (int s = 0; s <= maxs; s++) {
        int any = 0;
        for (size_t i = 0; i < set->n; i++) {
            take[i] = set->s[i].subject != s && nruns[set->s[i].run];
            any |= set->s[i].subject == s;
        }
        if (!any)
            continue;
        gait_devmodel *dm = NULL;
        if ((rc = train_dev(set, take, joints, whiten, &dm, err))) {
            if (rc != GAIT_ENODATA)
                goto out;
            /* too few normative strides without this walker (a small C3D
             * folder): its runs are not scored, and the JSON says so */
            fprintf(stderr, "gait eval: subject %d not scored: %s\n", s, err->msg);
            n_unscored++;
            rc = GAIT_OK;
            continue;
        }
        for (size_t i = 0; i < set->n; i++)
            if (set->s[i].subject == s && (nruns[set->s[i].run] || aruns[set->s[i].run])) {
                ok[i] = gait_dev_score_stride(dm, set->s[i].dev, &sc[i], NULL) == GAIT_OK;
                ok_opp[i] = set->s[i].has_opp &&
                            gait_dev_score_stride(dm, set->s[i].dev_opp, &sc_opp[i], NULL) == GAIT_OK;
            }
        gait_devmodel_free(dm);
    }
    /* per run: mean deviation (100 - GDI) and the side attribution */
    size_t npos = 0, nneg = 0, nsp = 0, nsn = 0, side_ok = 0, side_n = 0, side_ok_pop = 0;
    gait_dev_score buf[256];
    int sides[256];
    size_t side_ok_curve = 0, side_ok_curve_z = 0, side_ok_ownleg = 0, side_ok_vote = 0;
    /* per subject and side, the mean normal-run curve (for the
     * within-walker SD of each curve point, pooled over the other walkers) */
    double *smean = calloc((size_t)(maxs + 1) * 2 * DEV_PER, sizeof *smean);
    size_t *scnt = calloc((size_t)(maxs + 1) * 2, sizeof *scnt);
    if (!smean || !scnt) {
        free(smean); free(scnt);
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        goto out;
    }
    for (size_t i = 0; i < set->n; i++)
        if (ok[i] && nruns[set->s[i].run] && set->s[i].subject >= 0) {
            size_t o = (size_t)set->s[i].subject * 2 + (size_t)set->s[i].side;
            for (size_t j = 0; j < DEV_PER; j++)
                smean[o * DEV_PER + j] += set->s[i].dev[j];
            scnt[o]++;
        }
    for (size_t o = 0; o < (size_t)(maxs + 1) * 2; o++)
        for (size_t j = 0; j < DEV_PER; j++)
            smean[o * DEV_PER + j] = scnt[o] ? smean[o * DEV_PER + j] / (double)scnt[o] : NAN;
    for (int s = 0; s <= maxs; s++) {
        /* within-walker variance of each curve point over the normal runs
         * of the other walkers (leave-one-subject-out) */
        static double wvar[DEV_PER];
        {
            static size_t wc[DEV_PER];
            memset(wvar, 0, sizeof wvar);
            memset(wc, 0, sizeof wc);
            for (size_t i = 0; i < set->n; i++)
                if (ok[i] && nruns[set->s[i].run] && set->s[i].subject >= 0 && set->s[i].subject != s) {
                    size_t o = (size_t)set->s[i].subject * 2 + (size_t)set->s[i].side;
                    if (scnt[o] < 2)
                        continue;
                    for (size_t j = 0; j < DEV_PER; j++) {
                        double d = set->s[i].dev[j] - smean[o * DEV_PER + j];
                        if (isfinite(d)) {
                            wvar[j] += d * d;
                            wc[j]++;
                        }
                    }
                }
            for (size_t j = 0; j < DEV_PER; j++)
                wvar[j] = wc[j] > 1 ? wvar[j] / (double)(wc[j] - 1) : NAN;
        }
        /* own curves: per side, the mean of each selected joint's curve
         * over the subject's normal-run strides of that side */
        static double ncur[2][DEV_PER];
        size_t ncn[2] = { 0, 0 };
        memset(ncur, 0, sizeof ncur);
        for (size_t i = 0; i < set->n; i++)
            if (set->s[i].subject == s && nruns[set->s[i].run] && ok[i]) {
                int sd = set->s[i].side;
                for (size_t j = 0; j < DEV_PER; j++)
                    ncur[sd][j] += set->s[i].dev[j];
                ncn[sd]++;
            }
        for (int sd = 0; sd < 2; sd++)
            for (size_t j = 0; j < DEV_PER; j++)
                ncur[sd][j] = ncn[sd] ? ncur[sd][j] / (double)ncn[sd] : NAN;
        /* own baseline: per-side mean z over the subject's normal runs */
        /* [0]: the strides' own legs only; [1]: both legs of every stride
         * (the opposite leg's cycle within the stride too, the default) */
        double base[2][2] = { { 0, 0 }, { 0, 0 } };
        size_t bn[2][2] = { { 0, 0 }, { 0, 0 } };
        for (size_t i = 0; i < set->n; i++)
            if (ok[i] && set->s[i].subject == s && nruns[set->s[i].run]) {
                gait_dev_attribution a1;
                int sd = set->s[i].side;
                if (!gait_dev_attribute(&sc[i], &sd, 1, &a1, NULL) && isfinite(a1.side_score[sd]))
                    for (int v = 0; v < 2; v++) {
                        base[v][sd] += a1.side_score[sd];
                        bn[v][sd]++;
                    }
                sd = 1 - sd;
                if (ok_opp[i] && !gait_dev_attribute(&sc_opp[i], &sd, 1, &a1, NULL) &&
                    isfinite(a1.side_score[sd])) {
                    base[1][sd] += a1.side_score[sd];
                    bn[1][sd]++;
                }
            }
        for (int r = 0; r <= MAX_RUN; r++) {
            if (!nruns[r] && !aruns[r])
                continue;
            size_t n = 0;
            double dsum = 0.0;
            int cond = -1;
            for (size_t i = 0; i < set->n && n < 256; i++)
                if (ok[i] && set->s[i].subject == s && set->s[i].run == r) {
                    buf[n] = sc[i];
                    sides[n] = set->s[i].side;
                    dsum += 100.0 - sc[i].gdi;
                    cond = set->s[i].condition;
                    if (aruns[r])
                        spos[nsp++] = 100.0 - sc[i].gdi;
                    else
                        sneg[nsn++] = 100.0 - sc[i].gdi;
                    n++;
                }
            if (!n)
                continue;
            if (aruns[r])
                pos[npos++] = dsum / (double)n;
            else
                neg[nneg++] = dsum / (double)n;
            size_t n_own = n;
            for (size_t i = 0; i < set->n && n < 256; i++)
                if (ok_opp[i] && set->s[i].subject == s && set->s[i].run == r) {
                    buf[n] = sc_opp[i];
                    sides[n] = 1 - set->s[i].side;
                    n++;
                }
            if (!aruns[r] || (cond != GAIT_KINECT_ABNORMAL_LEFT && cond != GAIT_KINECT_ABNORMAL_RIGHT))
                continue;
            gait_dev_attribution at, at_own;
            if (gait_dev_attribute(buf, sides, n, &at, NULL) ||
                gait_dev_attribute(buf, sides, n_own, &at_own, NULL))
                continue;
            int truth = cond == GAIT_KINECT_ABNORMAL_RIGHT ? 1 : 0;
            {
                /* the strides' own legs only (the attribution before both legs) */
                double l0 = at_own.side_score[0], r0 = at_own.side_score[1];
                if (own_baseline) {
                    l0 -= bn[0][0] ? base[0][0] / (double)bn[0][0] : 0.0;
                    r0 -= bn[0][1] ? base[0][1] / (double)bn[0][1] : 0.0;
                }
                int side0 = (isnan(l0) || isnan(r0)) ? at_own.side : (r0 > l0 ? 1 : 0);
                side_ok_ownleg += side0 == truth;
            }
            double l = at.side_score[0], rr = at.side_score[1];
            /* population: the side with the larger mean joint z */
            int side_pop = (isnan(l) || isnan(rr)) ? at.side : (rr > l ? 1 : 0);
            if (own_baseline) {
                l -= bn[1][0] ? base[1][0] / (double)bn[1][0] : 0.0;
                rr -= bn[1][1] ? base[1][1] / (double)bn[1][1] : 0.0;
            }
            int side = (isnan(l) || isnan(rr)) ? at.side : (rr > l ? 1 : 0);
            side_n++;
            side_ok += side == truth;
            {
                /* the vote: the joint z above, a stiffer knee (its flexion
                 * range fell against the other knee's, relative to the
                 * walker's own normal runs) and a shorter stance (the leg
                 * offloaded); each a sign, the majority decides, a tie the
                 * joint z */
                double dk = leg_asym(set, s, NULL, r, GAIT_LEGF_KNEE_ROM) -
                            leg_asym(set, s, nruns, -1, GAIT_LEGF_KNEE_ROM);
                double dst = leg_asym(set, s, NULL, r, GAIT_LEGF_STANCE) -
                             leg_asym(set, s, nruns, -1, GAIT_LEGF_STANCE);
                int vz = side ? 1 : -1;
                int vk = isfinite(dk) ? (dk < 0.0) - (dk > 0.0) : 0;
                int vs = isfinite(dst) ? (dst < 0.0) - (dst > 0.0) : 0;
                int sum = vz + vk + vs;
                int side_v = sum > 0 ? 1 : sum < 0 ? 0 : side;
                side_ok_vote += side_v == truth;
                if (set->verbose)
                    fprintf(stderr, "run sub%d run%d: vote %s (z %s, knee range R-L %+.1f deg, "
                            "stance R-L %+.3f against the normal runs)\n", s, r,
                            side_v ? "right" : "left", side ? "right" : "left", dk, dst);
            }
            if (set->verbose)
                fprintf(stderr, "run sub%d run%d: truth %s, own baseline %s (L %.2f R %.2f), "
                        "population %s\n", s, r, truth ? "right" : "left", side ? "right" : "left",
                        l, rr, side_pop ? "right" : "left");
            side_ok_pop += side_pop == truth;
            /* which leg's curves moved more from the walker's own normal
             * runs: per side, the RMS over the selected joints and the cycle
             * of the run's mean curve minus the normal runs' mean curve */
            {
                static double acur[2][DEV_PER];
                size_t acn[2] = { 0, 0 };
                memset(acur, 0, sizeof acur);
                for (size_t i = 0; i < set->n; i++)
                    if (ok[i] && set->s[i].subject == s && set->s[i].run == r) {
                        int sd = set->s[i].side;
                        for (size_t j = 0; j < DEV_PER; j++)
                            acur[sd][j] += set->s[i].dev[j];
                        acn[sd]++;
                    }
                double rms[2] = { NAN, NAN }, rz[2] = { NAN, NAN };
                for (int sd = 0; sd < 2; sd++) {
                    if (!acn[sd] || !ncn[sd])
                        continue;
                    double ss = 0.0, sz = 0.0;
                    size_t c = 0, cz = 0;
                    for (int jt = 0; jt < GAIT_DEV_N_JOINTS; jt++) {
                        if (!(joints & (1u << jt)))
                            continue;
                        for (int t = 0; t < GAIT_DEV_POINTS; t++) {
                            size_t j = (size_t)jt * GAIT_DEV_POINTS + (size_t)t;
                            double d = acur[sd][j] / (double)acn[sd] - ncur[sd][j];
                            if (isfinite(d)) {
                                ss += d * d;
                                c++;
                                if (wvar[j] > 0.0) {
                                    sz += d * d / wvar[j];
                                    cz++;
                                }
                            }
                        }
                    }
                    rms[sd] = c ? sqrt(ss / (double)c) : NAN;
                    rz[sd] = cz ? sqrt(sz / (double)cz) : NAN;
                }
                int side_z = (isnan(rz[0]) || isnan(rz[1])) ? side : (rz[1] > rz[0] ? 1 : 0);
                side_ok_curve_z += side_z == truth;
                int side_c = (isnan(rms[0]) || isnan(rms[1])) ? side : (rms[1] > rms[0] ? 1 : 0);
                side_ok_curve += side_c == truth;
            }
        }
    }
    double auc = NAN, sauc = NAN;
    gait_eval_auc(pos, npos, neg, nneg, &auc, NULL);
    gait_eval_auc(spos, nsp, sneg, nsn, &sauc, NULL);
    int first = 1;
    if (json)
        printf("{\"protocol\": \"deviation\", \"dataset\": \"%s\", \"baseline\": \"%s\", ",
               set->c3d ? "c3d" : "kinect", own_baseline ? "own" : "population");
    json_or_text(json, &first, "n_normal_runs", (double)nneg);
    json_or_text(json, &first, "n_abnormal_runs", (double)npos);
    json_or_text(json, &first, "auc", auc);
    json_or_text(json, &first, "auc_per_stride", sauc);
    json_or_text(json, &first, "side_accuracy", side_n ? (double)side_ok / (double)side_n : NAN);
    json_or_text(json, &first, "side_accuracy_population", side_n ? (double)side_ok_pop / (double)side_n : NAN);
    json_or_text(json, &first, "side_accuracy_vote", side_n ? (double)side_ok_vote / (double)side_n : NAN);
    json_or_text(json, &first, "side_accuracy_own_legs_only", side_n ? (double)side_ok_ownleg / (double)side_n : NAN);
    json_or_text(json, &first, "side_accuracy_curves", side_n ? (double)side_ok_curve / (double)side_n : NAN);
    json_or_text(json, &first, "side_accuracy_curves_z", side_n ? (double)side_ok_curve_z / (double)side_n : NAN);
    json_or_text(json, &first, "n_side_runs", (double)side_n);
    json_or_text(json, &first, "n_subjects_unscored", (double)n_unscored);
    json_or_text(json, &first, "n_duplicate_runs_left_out",
                 set->keep_duplicates ? 0.0 : (double)set->n_dup_runs);
    if (json) {
        if (!npos || !nneg)
            printf(", \"note\": \"no AUC: %zu normal and %zu abnormal runs scored\"", nneg, npos);
        if (set->c3d)
            c3d_json_subjects(set);
        printf("}\n");
    }
    free(smean);
    free(scnt);
out:
    free(take); free(sc); free(ok); free(sc_opp); free(ok_opp); free(pos); free(neg); free(spos); free(sneg);
    return rc;
}

/* The walker and visit of an FGDI stride, as a side table names it: its
 * SessionID, else its SubjectStudyID. */
static void fgdi_unit(const ev_stride *r, char *key, size_t cap)
{
    if (r->unit[0])
        snprintf(key, cap, "%s", r->unit);
    else
        snprintf(key, cap, "%d", r->subject);
}

typedef struct side_figures {
    size_t units;       /* test walker-visits with a known side and scored strides */
    size_t right;       /* the attribution's side (gait_dev_attribute) is the table's */
    size_t right_gdi;   /* the side of the lower mean GDI is */
    size_t undecided;   /* the attribution had no side (strides of one side only) */
    size_t unknown;     /* test walker-visits the table gives no side for */
} side_figures;

/* Side attribution per test walker-visit against the side table: the
 * strides scored by the reference model (sc, ok), grouped by fgdi_unit. */
static int fgdi_sides(const ev_set *set, const unsigned char *test, const gait_dev_score *sc,
                      const unsigned char *ok, const gait_fgdi_sides *sides, int verbose,
                      side_figures *f, gait_error *err)
{
    memset(f, 0, sizeof *f);
    unsigned char *done = calloc(set->n ? set->n : 1, 1);
    gait_dev_score *buf = malloc((set->n ? set->n : 1) * sizeof *buf);
    int *sd = malloc((set->n ? set->n : 1) * sizeof *sd);
    if (!done || !buf || !sd) {
        free(done); free(buf); free(sd);
        return gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
    }
    for (size_t i = 0; i < set->n; i++) {
        if (done[i] || !ok[i] || set->s[i].subject >= MAX_ID || !test[set->s[i].subject])
            continue;
        char key[64], other[64];
        fgdi_unit(&set->s[i], key, sizeof key);
        size_t n = 0;
        for (size_t j = i; j < set->n; j++) {
            if (done[j] || !ok[j])
                continue;
            fgdi_unit(&set->s[j], other, sizeof other);
            if (strcmp(key, other))
                continue;
            done[j] = 1;
            buf[n] = sc[j];
            sd[n++] = set->s[j].side;
        }
        int truth = gait_fgdi_sides_lookup(sides, key);
        if (truth < 0 && set->s[i].unit[0]) {
            snprintf(other, sizeof other, "%d", set->s[i].subject);
            truth = gait_fgdi_sides_lookup(sides, other);
        }
        gait_dev_attribution at;
        int have = !gait_dev_attribute(buf, sd, n, &at, NULL);
        int by_gdi = have && isfinite(at.gdi[0]) && isfinite(at.gdi[1]) && at.gdi[0] != at.gdi[1]
                         ? (at.gdi[0] < at.gdi[1] ? 0 : 1)
                         : -1;
        int side = have ? at.side : -1;
        if (verbose)
            fprintf(stderr, "side %s: %zu strides, table %s, attribution %s (z %.2f / %.2f), "
                    "GDI %.1f / %.1f\n", key, n, truth < 0 ? "-" : truth ? "right" : "left",
                    side < 0 ? "-" : side ? "right" : "left", have ? at.side_score[0] : NAN,
                    have ? at.side_score[1] : NAN, have ? at.gdi[0] : NAN, have ? at.gdi[1] : NAN);
        if (truth < 0) {
            f->unknown++;
            continue;
        }
        f->units++;
        f->right += side == truth;
        f->right_gdi += by_gdi == truth;
        f->undecided += side < 0;
    }
    free(done); free(buf); free(sd);
    return GAIT_OK;
}

static int eval_dev_fgdi(const ev_set *set, const unsigned char *ref, const unsigned char *test,
                         unsigned joints, int whiten, const gait_fgdi_sides *sides, int json,
                         int verbose, gait_error *err)
{
    int rc = GAIT_OK;
    unsigned char *take = malloc(set->n), *ok = calloc(set->n ? set->n : 1, 1);
    double *pos = malloc(set->n * sizeof *pos), *neg = malloc(set->n * sizeof *neg);
    gait_dev_score *tsc = malloc((set->n ? set->n : 1) * sizeof *tsc);
    if (!take || !pos || !neg || !ok || !tsc) {
        rc = gait_error_set(err, GAIT_ENOMEM, "eval: out of memory");
        goto out;
    }
    size_t np = 0, nn = 0;
    gait_dev_score sc;
    /* test strides: the model of all reference subjects */
    for (size_t i = 0; i < set->n; i++)
        take[i] = set->s[i].subject < MAX_ID && ref[set->s[i].subject];
    gait_devmodel *dm = NULL;
    if ((rc = train_dev(set, take, joints, whiten, &dm, err)))
        goto out;
    double gdi_test = 0.0;
    for (size_t i = 0; i < set->n; i++)
        if (set->s[i].subject < MAX_ID && test[set->s[i].subject] &&
            !gait_dev_score_stride(dm, set->s[i].dev, &tsc[i], NULL)) {
            ok[i] = 1;
            pos[np++] = 100.0 - tsc[i].gdi;
            gdi_test += tsc[i].gdi;
        }
    gait_devmodel_free(dm);
    side_figures sf;
    if (sides && (rc = fgdi_sides(set, test, tsc, ok, sides, verbose, &sf, err)))
        goto out;
    /* reference strides: leave-one-subject-out */
    double gdi_ref = 0.0;
    for (size_t i = 0; i < set->n; i++) {
        int s = set->s[i].subject;
        if (s >= MAX_ID || !ref[s])
            continue;
        /* one model per subject: train when meeting its first stride */
        size_t first = 0;
        while (set->s[first].subject != s)
            first++;
        if (first != i)
            continue;
        for (size_t j = 0; j < set->n; j++)
            take[j] = set->s[j].subject < MAX_ID && ref[set->s[j].subject] && set->s[j].subject != s;
        if ((rc = train_dev(set, take, joints, whiten, &dm, err)))
            goto out;
        for (size_t j = 0; j < set->n; j++)
            if (set->s[j].subject == s && !gait_dev_score_stride(dm, set->s[j].dev, &sc, NULL)) {
                neg[nn++] = 100.0 - sc.gdi;
                gdi_ref += sc.gdi;
            }
        gait_devmodel_free(dm);
    }
    double auc = NAN;
    gait_eval_auc(pos, np, neg, nn, &auc, NULL);
    int first = 1;
    if (json)
        printf("{\"protocol\": \"deviation\", \"dataset\": \"fgdi\", ");
    json_or_text(json, &first, "n_reference_strides", (double)nn);
    json_or_text(json, &first, "n_test_strides", (double)np);
    json_or_text(json, &first, "auc", auc);
    json_or_text(json, &first, "mean_gdi_reference_cv", nn ? gdi_ref / (double)nn : NAN);
    json_or_text(json, &first, "mean_gdi_test", np ? gdi_test / (double)np : NAN);
    if (sides) {
        double u = (double)sf.units;
        json_or_text(json, &first, "side_accuracy", sf.units ? (double)sf.right / u : NAN);
        json_or_text(json, &first, "side_accuracy_gdi", sf.units ? (double)sf.right_gdi / u : NAN);
        json_or_text(json, &first, "n_side_units", u);
        json_or_text(json, &first, "n_side_undecided", (double)sf.undecided);
        json_or_text(json, &first, "n_side_unknown", (double)sf.unknown);
    }
    if (json)
        printf("}\n");
out:
    free(take); free(pos); free(neg); free(ok); free(tsc);
    return rc;
}

/* ----------------------------------------------------------------- main -- */

/* The index of v among names (n of them), or -1 after a usage message
 * naming the choices: for the options that take one of a few words. */
static int pick(const char *opt, const char *v, const char *const *names, int n)
{
    for (int k = 0; k < n; k++)
        if (!strcmp(v, names[k]))
            return k;
    fprintf(stderr, "gait eval: %s ", opt);
    for (int k = 0; k < n; k++)
        fprintf(stderr, "%s%s", k ? "|" : "", names[k]);
    fprintf(stderr, ", not '%s'\n", v);
    return -1;
}
#define PICK(dst, opt, ...)                                                           \
    do {                                                                           \
        static const char *const names_[] = { __VA_ARGS__ };                       \
        int k_ = pick(opt, v, names_, (int)(sizeof names_ / sizeof names_[0]));    \
        if (k_ < 0)                                                                \
            return GAIT_EXIT_USAGE;                                                \
        dst = k_;                                                                  \
    } while (0)

int gait_cmd_eval(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? GAIT_EXIT_USAGE : GAIT_EXIT_OK;
    }
    const char *mode = argv[1];
    if (strcmp(mode, "identify") && strcmp(mode, "deviation")) {
        fprintf(stderr, "gait eval: unknown protocol '%s' (identify, deviation)\n", mode);
        return GAIT_EXIT_USAGE;
    }
    const char *dataset = NULL, *path = NULL, *plot_dir = NULL;
    const char *gl = NULL, *pl = NULL, *nl = NULL, *al = NULL, *rl = NULL, *tl = NULL;
    const char *sides_path = NULL, *side_column = NULL;
    int json = 0, own = 1, keep_dup = 0, do_fit = 0, whiten = -1, verbose = 0, side_match = 0;
    int subject_rule = SUBJ_AUTO, stride_fusion = FUSE_MEAN, upper_lengths = 0;
    int nuis_mode = NUIS_AUTO;
    static unsigned char nuis_runs[MAX_RUN + 1];
    unsigned fg[MAX_FUSE];
    size_t nfg = 0;
    const char *fusion = NULL;
    unsigned joints = 0;
    gait_idmodel_config cfg;
    gait_idmodel_config_default(&cfg);
    /* the energy group stays out unless asked for: with forces estimated
     * from a skeleton it lowered the normal protocol's DIR at FPIR 1 %
     * (the rule fixed before measuring; README) */
    cfg.groups &= ~(unsigned)GAIT_FEAT_ENERGY;
    gait_error err;
    gait_error_clear(&err);
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define NEEDV()                                                                      \
    do {                                                                             \
        if (!v) {                                                                    \
            fprintf(stderr, "gait eval: %s needs a value\n", a);                    \
            return GAIT_EXIT_USAGE;                                                  \
        }                                                                            \
        i++;                                                                         \
    } while (0)
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return GAIT_EXIT_OK;
        } else if (!strcmp(a, "--json")) {
            json = 1;
        } else if (!strcmp(a, "--verbose") || !strcmp(a, "-v")) {
            verbose = 1;
        } else if (!strcmp(a, "--stride-fusion")) {
            NEEDV(); /* in the order of the FUSE_* values */
            PICK(stride_fusion, "--stride-fusion", "mean", "median", "znorm", "rank", "centroid");
        } else if (!strcmp(a, "--upper-lengths")) {
            upper_lengths = 1;
        } else if (!strcmp(a, "--nuisance")) {
            NEEDV();
            if (!strcmp(v, "auto"))
                nuis_mode = NUIS_AUTO;
            else if (!strcmp(v, "off"))
                nuis_mode = NUIS_OFF;
            else if (!gc_parse_set(v, nuis_runs, sizeof nuis_runs))
                nuis_mode = NUIS_RUNS;
            else {
                fprintf(stderr, "gait eval: --nuisance takes auto, off or a run LIST, not '%s'\n", v);
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--fit")) {
            do_fit = do_fit ? do_fit : 1;
        } else if (!strcmp(a, "--fit-walk")) {
            do_fit = 2;
        } else if (!strcmp(a, "--keep-duplicates")) {
            keep_dup = 1;
        } else if (!strcmp(a, "--dataset")) {
            if (!v || i + 2 >= argc) {
                fprintf(stderr, "gait eval: --dataset needs a kind and a path\n");
                return GAIT_EXIT_USAGE;
            }
            dataset = argv[i + 1];
            path = argv[i + 2];
            i += 2;
        } else if (!strcmp(a, "--gallery-runs")) {
            NEEDV(); gl = v;
        } else if (!strcmp(a, "--probe-runs")) {
            NEEDV(); pl = v;
        } else if (!strcmp(a, "--normal-runs")) {
            NEEDV(); nl = v;
        } else if (!strcmp(a, "--abnormal-runs")) {
            NEEDV(); al = v;
        } else if (!strcmp(a, "--reference-ids")) {
            NEEDV(); rl = v;
        } else if (!strcmp(a, "--sides")) {
            NEEDV(); sides_path = v;
        } else if (!strcmp(a, "--side-column")) {
            NEEDV(); side_column = v;
        } else if (!strcmp(a, "--test-ids")) {
            NEEDV(); tl = v;
        } else if (!strcmp(a, "--fusion")) {
            NEEDV(); fusion = v;
        } else if (!strcmp(a, "--side-match")) {
            NEEDV();
            PICK(side_match, "--side-match", "off", "min");
        } else if (!strcmp(a, "--subject-from")) {
            NEEDV(); /* in the order of the SUBJ_* values */
            PICK(subject_rule, "--subject-from", "auto", "param", "dir", "name");
        } else if (!strcmp(a, "--plot-dir")) {
            NEEDV(); plot_dir = v;
        } else if (!strcmp(a, "--baseline")) {
            NEEDV();
            PICK(own, "--baseline", "population", "own");
        } else if (!strcmp(a, "--distance")) {
            NEEDV();
            PICK(whiten, "--distance", "euclidean", "mahalanobis");
        } else if (!strcmp(a, "--joints")) {
            NEEDV();
            joints = 0;
            for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
                if (strstr(v, gait_dev_joint_name(j)))
                    joints |= 1u << j;
            if (!joints) {
                fprintf(stderr, "gait eval: --joints pelvis,hip,knee,ankle\n");
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--features")) {
            NEEDV();
            if (gait_sig_parse_groups(v, &cfg.groups, &err)) {
                fprintf(stderr, "gait eval: %s\n", err.msg);
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--reg")) {
            NEEDV();
            cfg.reg = strtod(v, NULL);
        } else if (!strcmp(a, "--angle-pcs")) {
            NEEDV();
            cfg.angle_pcs = (size_t)strtoul(v, NULL, 10);
        } else if (!strcmp(a, "--space")) {
            NEEDV();
            int sp; /* in the order of gait_id_space */
            PICK(sp, "--space", "lda", "wccn", "plain");
            cfg.space = (gait_id_space)sp;
        } else {
            fprintf(stderr, "gait eval: unknown option '%s'\n", a);
            return GAIT_EXIT_USAGE;
        }
#undef NEEDV
    }
    if (fusion && strcmp(fusion, "off")) {
        char buf[256];
        snprintf(buf, sizeof buf, "%s", fusion);
        for (char *tok = strtok(buf, "+"); tok; tok = strtok(NULL, "+")) {
            if (nfg == MAX_FUSE || gait_sig_parse_groups(tok, &fg[nfg], &err)) {
                fprintf(stderr, "gait eval: --fusion: up to %d groups like lengths+angles+st\n", MAX_FUSE);
                return GAIT_EXIT_USAGE;
            }
            nfg++;
        }
    }
    if (upper_lengths && do_fit) {
        fprintf(stderr, "gait eval: --upper-lengths and --fit both use the model group\n");
        return GAIT_EXIT_USAGE;
    }
    if (nuis_mode == NUIS_RUNS && (side_match || fusion)) {
        fprintf(stderr, "gait eval: --nuisance LIST is not supported with --side-match or --fusion\n");
        return GAIT_EXIT_USAGE;
    }
    if (stride_fusion != FUSE_MEAN && (side_match || fusion)) {
        fprintf(stderr, "gait eval: --stride-fusion goes with neither --fusion nor --side-match\n");
        return GAIT_EXIT_USAGE;
    }
    if (!dataset) {
        fprintf(stderr, "gait eval: --dataset KIND PATH is required\n");
        return GAIT_EXIT_USAGE;
    }
    if ((sides_path || side_column) && (strcmp(mode, "deviation") || strcmp(dataset, "fgdi"))) {
        fprintf(stderr, "gait eval: --sides and --side-column go with deviation --dataset fgdi\n");
        return GAIT_EXIT_USAGE;
    }
    if (side_column && !sides_path) {
        fprintf(stderr, "gait eval: --side-column needs --sides FILE\n");
        return GAIT_EXIT_USAGE;
    }
    unsigned char s1[MAX_RUN + 1], s2[MAX_RUN + 1], all[MAX_RUN + 1];
    static unsigned char r1[MAX_ID], r2[MAX_ID];
    static ev_set set;
    memset(&set, 0, sizeof set);
    set.keep_duplicates = keep_dup;
    set.verbose = verbose;
    set.fit = do_fit;
    static gait_fit_walk_result walk_res;
    if (do_fit == 2 && gait_fit_walk_setup(&set.walk, NULL, &err)) {
        fprintf(stderr, "gait eval: %s\n", err.msg);
        return GAIT_EXIT_FAIL;
    }
    set.walk_res = &walk_res;
    int rc;
    set.subject_rule = subject_rule;
    set.upper_lengths = upper_lengths;
    /* the strides' inverse dynamics only when the energy group is in */
    if ((cfg.groups & GAIT_FEAT_ENERGY) && (rc = gait_dyn_stride_work_setup(&set.dynw, &err))) {
        fprintf(stderr, "gait eval: %s\n", err.msg);
        return GAIT_EXIT_FAIL;
    }
    int is_c3d = !strcmp(dataset, "c3d");
    if (!strcmp(mode, "identify")) {
        if (strcmp(dataset, "kinect") && !is_c3d) {
            fprintf(stderr, "gait eval identify: dataset '%s' not supported (kinect, c3d)\n", dataset);
            return GAIT_EXIT_USAGE;
        }
        if (!gl || !pl || gc_parse_set(gl, s1, sizeof s1) || gc_parse_set(pl, s2, sizeof s2)) {
            fprintf(stderr, "gait eval identify: --gallery-runs LIST and --probe-runs LIST are required\n");
            return GAIT_EXIT_USAGE;
        }
        for (int r = 0; r <= MAX_RUN; r++)
            all[r] = s1[r] || s2[r];
        rc = is_c3d ? load_c3d(path, all, &set, &err) : load_kinect(path, all, &set, &err);
        if (!rc)
            rc = eval_identify(&set, s1, s2, &cfg, side_match, fg, nfg, stride_fusion,
                               nuis_mode, nuis_runs, plot_dir, json,
                               verbose, &err);
    } else if (!strcmp(dataset, "kinect") || is_c3d) {
        if (!nl || !al || gc_parse_set(nl, s1, sizeof s1) || gc_parse_set(al, s2, sizeof s2)) {
            fprintf(stderr, "gait eval deviation: --normal-runs LIST and --abnormal-runs LIST are required\n");
            return GAIT_EXIT_USAGE;
        }
        for (int r = 0; r <= MAX_RUN; r++)
            all[r] = s1[r] || s2[r];
        rc = is_c3d ? load_c3d(path, all, &set, &err) : load_kinect(path, all, &set, &err);
        if (!rc)
            rc = eval_dev_kinect(&set, s1, s2, own,
                                 joints ? joints : (1u << GAIT_DEV_HIP) | (1u << GAIT_DEV_KNEE),
                                 whiten < 0 ? 0 : whiten, json, &err);
    } else if (!strcmp(dataset, "fgdi")) {
        if (!rl || !tl || gc_parse_set(rl, r1, sizeof r1) || gc_parse_set(tl, r2, sizeof r2)) {
            fprintf(stderr, "gait eval deviation: --reference-ids RANGE and --test-ids RANGE are required\n");
            return GAIT_EXIT_USAGE;
        }
        gait_fgdi_sides *sides = NULL;
        rc = sides_path ? gait_fgdi_sides_read(sides_path, side_column, &sides, &err) : GAIT_OK;
        if (!rc)
            rc = load_fgdi(path, &set, &err);
        if (!rc)
            rc = eval_dev_fgdi(&set, r1, r2, joints ? joints : 0xFu, whiten < 0 ? 1 : whiten, sides,
                               json, verbose, &err);
        gait_fgdi_sides_free(sides);
    } else {
        fprintf(stderr, "gait eval deviation: dataset '%s' not supported (kinect, c3d, fgdi)\n", dataset);
        return GAIT_EXIT_USAGE;
    }
    free(set.s);
    gait_fit_walk_cleanup(set.walk);
    gait_dyn_stride_work_cleanup(set.dynw);
    free(set.c3d);
    free(set.dup_run);
    if (rc) {
        fprintf(stderr, "gait eval: %s\n", err.msg);
        return rc == GAIT_ENOTFOUND ? GAIT_EXIT_NOTFOUND : GAIT_EXIT_FAIL;
    }
    return GAIT_EXIT_OK;
}
