/* gait eval's internal header (cmd_eval.c, eval_data.c, eval_identify.c,
 * eval_deviation.c): the strides of a dataset and their set, the limits and
 * option values the files share, the loaders, the output helpers and the
 * protocols (ev_ prefixed). */
#ifndef GAIT_CLIENT_EVAL_H
#define GAIT_CLIENT_EVAL_H

#include <stddef.h>

#include "gait/deviation.h"
#include "gait/error.h"
#include "gait/fgdi.h"
#include "gait/fit.h"
#include "gait/ident.h"
#include "gait/invdyn.h"
#include "gait/signature.h"

#define MAX_RUN 31
#define MAX_ID 4096
#define DEV_PER (GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS)

/* --subject-from: the rule naming a C3D file's subject (eval_data.c) */
enum { SUBJ_AUTO = 0, SUBJ_PARAM = 1, SUBJ_DIR = 2, SUBJ_NAME = 3 };
/* --nuisance and --stride-fusion (eval_identify.c) */
enum { NUIS_AUTO = 0, NUIS_OFF = 1, NUIS_RUNS = 2 };
enum { FUSE_MEAN = 0, FUSE_MEDIAN = 1, FUSE_ZNORM = 2, FUSE_RANK = 3, FUSE_CENTROID = 4 };
/* --fusion: at most this many group sets, one model each (eval_identify.c) */
#define MAX_FUSE 4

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
    int fit_knee_held;      /* --fit-stance-knee held: options.stance_knee_held */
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

/* eval_data.c: the strides of a dataset's runs flagged in runs (0..MAX_RUN)
 * into set, whose options the caller has filled in (keep_duplicates,
 * verbose, fit, fit_knee_held, walk, dynw, subject_rule, upper_lengths). */
/* The fit's options of the set's --fit flags (fit_knee_held). */
void ev_fit_options(const ev_set *set, gait_fit_options *o);
int ev_load_kinect(const char *dir, const unsigned char *runs, ev_set *set, gait_error *err);
int ev_load_c3d(const char *dir, const unsigned char *runs, ev_set *set, gait_error *err);
/* FGDI layout (gait/fgdi.h): every stride of the table. */
int ev_load_fgdi(const char *path, ev_set *set, gait_error *err);
/* qsort's comparison of doubles, ascending. */
int ev_cmp_double(const void *a, const void *b);
/* The subjects of a C3D folder as JSON (a ", \"subjects\": [...]" member). */
void ev_c3d_json_subjects(const ev_set *set);
/* One figure: a JSON member ("name": v, null when not finite; *first: no
 * comma before it) or a text line. */
void ev_json_or_text(int json, int *first, const char *name, double v);

/* eval_identify.c: the identification protocol (gallery runs against probe
 * runs), its figures on stdout. */
int ev_identify(const ev_set *set, const unsigned char *gruns, const unsigned char *pruns,
                const gait_idmodel_config *cfg0, int side_match, const unsigned *fg,
                size_t nfg, int stride_fusion, int nuis_mode, const unsigned char *nuis_runs,
                const char *plot_dir, int json, int verbose, gait_error *err);

/* eval_deviation.c: the deviation protocols, their figures on stdout. */
int ev_dev_kinect(const ev_set *set, const unsigned char *nruns, const unsigned char *aruns,
                  int own_baseline, unsigned joints, int whiten, int json, gait_error *err);
int ev_dev_fgdi(const ev_set *set, const unsigned char *ref, const unsigned char *test,
                unsigned joints, int whiten, const gait_fgdi_sides *sides, int json,
                int verbose, gait_error *err);

#endif
