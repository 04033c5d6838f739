/* gait eval: identification and deviation figures on a dataset, in the
 * manner of ISO/IEC 19795-1 (closed-set rank-1 and CMC, verification EER
 * and FNMR at FMR, open-set DIR at FPIR with leave-one-subject-out
 * unknowns) and ROC AUC / side accuracy for deviation scores.
 *
 * Every figure is cross-validated: models are trained on gallery (or
 * reference) data only, thresholds never see a probe, and a walker scored
 * as unknown or as a reference stride is left out of the model that
 * scores it.
 *
 * Here: the usage, the options and the entry point; the datasets load in
 * eval_data.c, the protocols run in eval_identify.c and eval_deviation.c
 * (eval.h). */
#include <errno.h>
#include <sys/stat.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "ddsclient.h" /* gc_parse_double, gc_parse_long */
#include "eval.h"
#include "gait/deviation.h"
#include "gait/error.h"
#include "gait/fgdi.h"
#include "gait/fit.h"
#include "gait/ident.h"
#include "gait/invdyn.h"
#include "gait/signature.h"

static void usage(FILE *f)
{
    fprintf(f,
        "usage: gait eval identify --dataset kinect DIR --gallery-runs LIST --probe-runs LIST\n"
        "                          [--features all|lengths|angles|spatiotemporal|model|energy[,..]]\n"
        "                          [--space lda|wccn|plain] [--reg R] [--angle-pcs K]\n"
        "                          [--side-match off|min] [--fusion G1+G2[+..]]\n"
        "                          [--upper-lengths] [--stride-fusion mean|median|znorm|rank]\n"
        "                          [--nuisance auto|off|LIST]\n"
        "                          [--fit|--fit-walk [--fit-stance-knee held|ballistic]]\n"
        "                          [--plot-dir DIR] [--keep-duplicates]\n"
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
        "--space lda|wccn|plain: the learned metric (default lda); --reg R: the shrinkage\n"
        "  of the within-walker scatter towards its mean diagonal, 0..1 (default 0.2);\n"
        "  --angle-pcs K: at most K principal components of the curves, 1..64 (default 12)\n"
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
        "  side of the lower mean GDI; n_worst_joint_*: the joint of the highest mean z on\n"
        "  the table's side. --side-column NAME: the table's side column\n"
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
        "  --fit-stance-knee held: those fits' reference holds the stance knee (gait fit's\n"
        "  --stance-knee); default ballistic.\n"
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
        "identify (kinect, c3d): one gallery subject gives \"insufficient\"; fewer than 5\n"
        "  subjects or probe runs \"too_few\" (figures that say little; with 2 subjects\n"
        "  the open-set ones null: one subject left cannot train a model).\n"
        "A Kinect subject whose files are byte-identical to another subject's (UCalgary\n"
        "sub10 = sub4) is reported and left out unless --keep-duplicates; so is a run\n"
        "byte-identical to another run of the same subject (sub6 Run6 = Run5).\n"
        "exit codes: 0 ok, 1 failed (a dataset or table that cannot be read), 2 usage,\n"
        "4 the dataset folder or file, or the --sides table, does not exist.\n");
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

/* A LIST (runs) or RANGE (ids) option's value into set (cap entries):
 * 0, else -1 after a message that names the option and says what is
 * wrong: missing, or the value that is not such a list. */
static int parse_list(const char *cmd, const char *opt, const char *v, unsigned char *set, size_t cap)
{
    const char *kind = cap == MAX_RUN + 1 ? "LIST" : "RANGE";
    if (!v) {
        fprintf(stderr, "gait %s: %s %s is required\n", cmd, opt, kind);
        return -1;
    }
    if (gc_parse_set(v, set, cap)) {
        fprintf(stderr, "gait %s: %s '%s': not a %s of %s in 0..%zu, like %s\n", cmd, opt, v, kind,
                cap == MAX_RUN + 1 ? "runs" : "ids", cap - 1,
                cap == MAX_RUN + 1 ? "1,2 or 3-6" : "1-42 or 1,3,5-9");
        return -1;
    }
    return 0;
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

/* The dataset (a folder; fgdi: a file) and the side table, after the
 * usage checks and before any work: 0, 4 when one does not exist, 1 when
 * it is not what it should be (said). */
static int dataset_check(const char *dataset, const char *path, const char *sides_path)
{
    int in = 0;
    if (!strcmp(dataset, "fgdi")) {
        in = gc_input_file("eval", path, "--dataset fgdi");
    } else {
        struct stat sb;
        int there = stat(path, &sb) == 0, e = errno;
        if (!there || !S_ISDIR(sb.st_mode)) {
            int missing = !there && (e == ENOENT || e == ENOTDIR);
            fprintf(stderr, "gait eval: %s: %s (--dataset %s: a folder)\n", path,
                    missing ? "no such folder" : "not a folder", dataset);
            in = missing ? GAIT_EXIT_NOTFOUND : GAIT_EXIT_FAIL;
        }
    }
    if (!in && sides_path)
        in = gc_input_file("eval", sides_path, "--sides");
    return in;
}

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
    int json = 0, own = 1, keep_dup = 0, do_fit = 0, fit_knee = -1, whiten = -1, verbose = 0, side_match = 0;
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
        } else if (!strcmp(a, "--fit-stance-knee") && i + 1 < argc) {
            static const char *const how[2] = { "ballistic", "held" };
            if (gc_parse_choice(argv[++i], how, 2, &fit_knee, "--fit-stance-knee", "eval"))
                return GAIT_EXIT_USAGE;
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
            if (gc_parse_double(v, 0.0, 1.0, &cfg.reg, "--reg", "eval"))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--angle-pcs")) {
            NEEDV();
            long k;
            if (gc_parse_long(v, 1, 64, &k, "--angle-pcs", "eval"))
                return GAIT_EXIT_USAGE;
            cfg.angle_pcs = (size_t)k;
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
    if (fit_knee >= 0 && !do_fit) {
        fprintf(stderr, "gait eval: --fit-stance-knee needs --fit or --fit-walk\n");
        return GAIT_EXIT_USAGE;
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
    set.fit_knee_held = fit_knee == 1;
    static gait_fit_walk_result walk_res;
    gait_fit_options fo;
    ev_fit_options(&set, &fo);
    if (do_fit == 2 && gait_fit_walk_setup(&set.walk, &fo, &err)) {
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
    int is_c3d = !strcmp(dataset, "c3d"), code = 0;
    if (!strcmp(mode, "identify")) {
        if (strcmp(dataset, "kinect") && !is_c3d) {
            fprintf(stderr, "gait eval identify: dataset '%s' not supported (kinect, c3d)\n", dataset);
            return GAIT_EXIT_USAGE;
        }
        if (parse_list("eval identify", "--gallery-runs", gl, s1, sizeof s1) ||
            parse_list("eval identify", "--probe-runs", pl, s2, sizeof s2))
            return GAIT_EXIT_USAGE;
        for (int r = 0; r <= MAX_RUN; r++)
            all[r] = s1[r] || s2[r];
        rc = (code = dataset_check(dataset, path, NULL)) ? GAIT_OK
             : is_c3d ? ev_load_c3d(path, all, &set, &err) : ev_load_kinect(path, all, &set, &err);
        if (!rc && !code)
            rc = ev_identify(&set, s1, s2, &cfg, side_match, fg, nfg, stride_fusion,
                             nuis_mode, nuis_runs, plot_dir, json,
                             verbose, &err);
    } else if (!strcmp(dataset, "kinect") || is_c3d) {
        if (parse_list("eval deviation", "--normal-runs", nl, s1, sizeof s1) ||
            parse_list("eval deviation", "--abnormal-runs", al, s2, sizeof s2))
            return GAIT_EXIT_USAGE;
        for (int r = 0; r <= MAX_RUN; r++)
            all[r] = s1[r] || s2[r];
        rc = (code = dataset_check(dataset, path, NULL)) ? GAIT_OK
             : is_c3d ? ev_load_c3d(path, all, &set, &err) : ev_load_kinect(path, all, &set, &err);
        if (!rc && !code)
            rc = ev_dev_kinect(&set, s1, s2, own,
                               joints ? joints : (1u << GAIT_DEV_HIP) | (1u << GAIT_DEV_KNEE),
                               whiten < 0 ? 0 : whiten, json, &err);
    } else if (!strcmp(dataset, "fgdi")) {
        if (parse_list("eval deviation", "--reference-ids", rl, r1, sizeof r1) ||
            parse_list("eval deviation", "--test-ids", tl, r2, sizeof r2))
            return GAIT_EXIT_USAGE;
        gait_fgdi_sides *sides = NULL;
        code = dataset_check(dataset, path, sides_path);
        rc = sides_path && !code ? gait_fgdi_sides_read(sides_path, side_column, &sides, &err) : GAIT_OK;
        if (!rc && !code)
            rc = ev_load_fgdi(path, &set, &err);
        if (!rc && !code)
            rc = ev_dev_fgdi(&set, r1, r2, joints ? joints : 0xFu, whiten < 0 ? 1 : whiten, sides,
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
    if (code)
        return code; /* dataset_check's, said */
    if (rc) {
        fprintf(stderr, "gait eval: %s\n", err.msg);
        return rc == GAIT_ENOTFOUND ? GAIT_EXIT_NOTFOUND : GAIT_EXIT_FAIL;
    }
    return GAIT_EXIT_OK;
}
