/* gait report: a gait report of one session from its trial files, as one
 * self-contained HTML page (the plots embedded as PNG), for the clinical
 * record, and as JSON for scripts.
 *
 *   gait report [--normative FILE [--speed NAME]] [--baseline TRIAL]...
 *               [--forces FILE] [--body-mass KG] [--height M]
 *               [--title TEXT] [--out FILE] [--json] TRIAL...
 *
 * What it holds, every figure computed by core/ as gaitd computes it:
 *   - the strides found (kinematics pipeline, gaitd's plausibility gate),
 *     per side;
 *   - spatiotemporal parameters per side, symmetry indices;
 *   - sagittal kinematics over the gait cycle per joint: the mean of each
 *     side with +-1 SD, toe off, the normative corridor (mean +- 1 SD) and
 *     the baseline session's means;
 *   - with a normative reference: the sagittal gait profile score per joint
 *     and side (RMS from the normative mean, deg) and its z, the overall
 *     score, the sagittal GDI-scale index (gait_devmodel_gdi_from_normative,
 *     as gaitd), the side and joint that deviate most, and a movement
 *     analysis profile (bars, after Baker et al. 2009);
 *   - with a baseline session (an earlier visit): per joint and side the RMS
 *     from the baseline's mean curve and the change of z
 *     (gait_dev_baseline_*, as gaitd's own baseline), and the change of the
 *     spatiotemporal parameters;
 *   - with measured ground forces (force plates, a GRF file): per side the
 *     joint moments and powers over the cycle per kg, peaks, work and the
 *     energy criteria J2-J4 of the strides whose forces were all measured
 *     (dynsession.h, as gait invdyn).
 * These are sagittal indices: the clinical GPS and GDI use 3D variables.
 */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gait_proto.h"

#include "commands.h"
#include "ddsclient.h"
#include "dynsession.h"
#include "reportfit.h"
#include "kinopts.h"
#include "gait/deviation.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "gait/normative.h"
#include "gait/plot.h"
#include "gait/signature.h"

#define PER (GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS)
#define MAX_FILES 256

/* the joints gaitd scores (its live strides have no pelvis: the trunk's
 * tilt stands in for it and is plotted, not scored) */
#define SCORED_JOINTS ((1u << GAIT_DEV_HIP) | (1u << GAIT_DEV_KNEE) | (1u << GAIT_DEV_ANKLE))

static const char *const side_name[2] = { "left", "right" };
/* the scored joints in order, and the same joints of the dynamics (their
 * kinetics: gait_normative_kinetics' order) */
static const int scored_joint[3] = { GAIT_DEV_HIP, GAIT_DEV_KNEE, GAIT_DEV_ANKLE };
static const int dyn_joint[GAIT_NORM_KJ] = { GAIT_DYN_HIP, GAIT_DYN_KNEE, GAIT_DYN_ANKLE };
/* clinical convention: left red, right green */
static const unsigned side_rgb[2] = { 0xd62728, 0x2ca02c };
static const unsigned side_rgb_light[2] = { 0xf09a9a, 0x98d898 };

/* A mean over the finite values added. */
typedef struct rp_avg {
    double sum;
    size_t n;
} rp_avg;

static void avg_add(rp_avg *a, double v)
{
    if (isfinite(v)) {
        a->sum += v;
        a->n++;
    }
}

static double avg_get(const rp_avg *a)
{
    return a->n ? a->sum / (double)a->n : NAN;
}

/* gaitd's identification of the session's walker (--identify): over DDS,
 * the session's strides in one IdentifyRequest, as gait identify sends a
 * trial's. */
typedef struct rp_ident {
    int asked;                 /* --identify */
    int rc;                    /* 0 answered (rep), else the exit code */
    int domain;
    uint32_t n_sent;           /* strides sent */
    gait_v1_IdentifyReply rep; /* when rc is 0 */
} rp_ident;

typedef struct rp_session {
    gait_stride *st;      /* accepted strides, copies */
    gait_dev_strides set; /* their curves (trunk tilt, hip, knee, ankle of the stride's
                             side) and sides */
    size_t n, cap;
    int n_files;
    size_t files_failed, n_refused;
    /* per side and joint: mean and SD over the strides, toe off */
    double mean[2][GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS], sd[2][GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS];
    double foot_off[2];
    size_t n_side[2];
    gait_spatiotemporal_summary sts;
    int have_sts;
    rp_ident ident;       /* the session's (not the baseline's) */
    gait_kin_centres centres; /* the first trial's joint centres; mixed: others differ */
    gait_markerset markerset; /* the first trial's */
    int n_centres, centres_mixed;
    const gc_static *stat; /* the session's standing trial, or NULL */
    double file_mass_kg;   /* the first trial's own body mass (C3D PROCESSING), NaN none */
} rp_session;

typedef struct rp_dev {
    int have;
    char ref_name[512];
    gait_normative ref;
    gait_dev_score *score; /* per session stride */
    double z[2][GAIT_DEV_N_JOINTS], gps[2][GAIT_DEV_N_JOINTS], overall[2], gdi[2];
    gait_dev_attribution attr;
    int have_attr;
    /* the measured pelvic tilt (strides of a lower-body marker set) against
     * the reference's pelvic band, per side, as gaitd scores it: outside
     * the overall score, the index and the attribution; NaN when not
     * measured or the reference has none */
    double tilt_gps[2], tilt_z[2];
} rp_dev;

/* Kinetics of the strides whose ground forces were all measured (force
 * plates, a GRF file): per side the clinical moment and power of hip, knee
 * and ankle over the cycle, per kg of body mass, and the stride summaries
 * (peaks, work, the energy criteria J2-J4, centre-of-mass energetics) of
 * the stride's own leg. */
typedef struct rp_kin {
    int have;
    size_t n_side[2], n_estimated, n_trials;
    double mass_kg, height_m;
    int mass_assumed;
    const char *mass_source;
    /* means over the side's strides */
    double m[2][GAIT_NORM_KJ][GAIT_DEV_POINTS], pw[2][GAIT_NORM_KJ][GAIT_DEV_POINTS];
    double peak_max[2][GAIT_NORM_KJ], peak_min[2][GAIT_NORM_KJ], work_pos[2][GAIT_NORM_KJ], work_neg[2][GAIT_NORM_KJ];
    double J2[2][GAIT_NORM_KJ], J3[2][GAIT_NORM_KJ], J4[2][GAIT_NORM_KJ], tot_J3[2], tot_J4[2], loss[2];
    gait_normative_kinetics norm; /* corridors of the normative file (present 0: none) */
    gait_dyn_stride_summary *kept; /* the strides counted, for the comparison of sessions */
    size_t n_kept;
} rp_kin;

/* rp_kin's sums while its trials are added */
typedef struct rp_kin_acc {
    rp_avg m[2][GAIT_NORM_KJ][GAIT_DEV_POINTS], pw[2][GAIT_NORM_KJ][GAIT_DEV_POINTS];
    rp_avg peak_max[2][GAIT_NORM_KJ], peak_min[2][GAIT_NORM_KJ], work_pos[2][GAIT_NORM_KJ], work_neg[2][GAIT_NORM_KJ];
    rp_avg J2[2][GAIT_NORM_KJ], J3[2][GAIT_NORM_KJ], J4[2][GAIT_NORM_KJ], tot_J3[2], tot_J4[2], loss[2];
    size_t cnt[2];
} rp_kin_acc;

typedef struct rp_own {
    int have;
    gait_dev_baseline base;
    double gps[2][GAIT_DEV_N_JOINTS], dz[2][GAIT_DEV_N_JOINTS], overall[2];
} rp_own;

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gait report [--normative FILE [--speed NAME]] [--baseline TRIAL]...\n"
            "                   [--forces FILE] [--body-mass KG] [--height M]\n"
            "                   [--segment S,L,M,C,I]... [--fit]\n"
            "                   [--hjc H] [--leg-length M[,M]] [--knee-width M[,M]]\n"
            "                   [--ankle-width M[,M]] [--marker-diameter M] [--foot-flat]\n"
            "                   [--static STATIC] [--baseline-static STATIC]\n"
            "                   [--subject-file F] [--baseline-subject-file F]\n"
            "                   [--identify [--subject ID] [--top K] [--domain N]\n"
            "                    [--timeout S]]\n"
            "                   [--title TEXT] [--out FILE] [--json|--quiet] TRIAL...\n"
            "\n"
            "A gait report of one session from its trial files (C3D, TRC, Kinect CSV; a\n"
            "folder: its .c3d walks, calibrated on its static trial, --static auto): the\n"
            "strides found, spatiotemporal parameters, sagittal joint angles over the gait\n"
            "cycle per side, and with a reference their sagittal deviation. Written as one\n"
            "self-contained HTML page (plots embedded).\n"
            "  --normative FILE  normative reference (Schwartz2008.json layout, or the\n"
            "                    output of gait normative): corridors, profile scores per\n"
            "                    joint and side, the GDI-scale index, the deviating side\n"
            "  --speed NAME      the reference's speed (default Free)\n"
            "  --baseline TRIAL  a trial of the walker's baseline session (repeat for\n"
            "                    several): its curves beside the session's, the RMS from\n"
            "                    them per joint and side, changes of the parameters\n"
            "  --forces FILE     ground reaction forces (MOT/STO) of the one session trial;\n"
            "                    trials with force plates (C3D) need none: kinetics of the\n"
            "                    strides with measured forces (moments, powers, work, the\n"
            "                    energy criteria J2-J4, as gait invdyn)\n"
            "  --segment S,L,M,C,I  a link of one side for the kinetics (a prosthesis:\n"
            "                    side l|r, link thigh|shank|foot, mass kg (0..50), COM from\n"
            "                    the proximal joint as a fraction (0..1), inertia kg m^2\n"
            "                    (0..10); each link of a side once), as gait invdyn\n"
            "  --body-mass KG, --height M  for the kinetics (default: the C3D's\n"
            "                    PROCESSING:Bodymass and Height, else the mass from the\n"
            "                    plates or 70 kg, reported as assumed, and 1.75 m)\n"
            "  (the walker's measurements, for the joint centres of all its trials:)\n");
    fputs(GC_KIN_OPTIONS_USAGE, f);
    fprintf(f,
            "  --identify        ask gaitd (over DDS, as gait identify) who walks: its\n"
            "                    decision (open set: unknown is an answer), score and\n"
            "                    candidates in the report; --subject ID the walker when\n"
            "                    known (a clinic visit), --top K candidates, --domain N\n"
            "                    and --timeout S as the daemon commands'\n"
            "  --fit             the body model fitted to the session's strides as one walk\n"
            "                    (the first %d; gait fit --walk): mass scales, tracking/\n"
            "                    effort, step times, segment masses, with sigmas (slower:\n"
            "                    ~0.1-0.5 s a stride)\n"
            "  --title TEXT      the report's title (default: the first trial's name)\n"
            "  --out FILE        the HTML file (default gait-report.html)\n"
            "  --json            a JSON summary of the figures on stdout\n"
            "  --quiet           no summary line on stdout (the report only)\n"
            "exit codes: 0 ok, 1 failed (no usable stride, a file that cannot be read: a\n"
            "folder, --forces or the reference malformed; unwritable output), 2 usage,\n"
            "3 (--identify) no daemon answered: the report is written and says so, 4 a file\n"
            "named does not exist (a trial, --baseline, --forces, --normative, a static or\n"
            "subject file)\n", GAIT_FIT_WALK_MAX);
}

/* ------------------------------------------------------------ strides */

static int session_add(rp_session *s, const gait_stride *st)
{
    if (s->n == s->cap) {
        size_t nc = s->cap ? 2 * s->cap : 16;
        gait_stride *a = realloc(s->st, nc * sizeof *a);
        if (!a)
            return -1;
        s->st = a;
        s->cap = nc;
    }
    double c[PER];
    gait_dev_curves_from_stride(st, c);
    if (gait_dev_strides_add(&s->set, c, st->side == GAIT_SIDE_RIGHT, NULL, NULL))
        return -1;
    s->st[s->n++] = *st;
    return 0;
}

/* The kinetics of one trial's dynamics session d (dy_run or
 * dy_run_trial gave rc), added to k; d freed. */
static void kin_take(rp_kin *k, rp_kin_acc *a, dy_session *d, int rc, const gait_error *err);

/* The strides of the trials that pass gaitd's plausibility gate. -1 on
 * out of memory; unreadable files and refused strides are counted. A GRF
 * file (o->forces, one trial) is attached to the trial before its
 * kinematics, as gait invdyn does (--events force takes its plates); one
 * that cannot be read is -2 (said): the kinetics asked for would be
 * missing, as gait invdyn fails. With
 * k (and its sums a, and the dynamics options o): the kinetics of the
 * trials with force plates, from the trial and kinematics already in
 * hand. */
static int session_load(rp_session *s, char **files, int n_files, const char *what, rp_kin *k,
                        rp_kin_acc *a, const dy_opts *o)
{
    s->n_files = n_files;
    s->file_mass_kg = NAN;
    dy_session *d = k ? calloc(1, sizeof *d) : NULL;
    if (k && !d)
        return -1;
    for (int f = 0; f < n_files; f++) {
        gait_trial *t = NULL;
        gait_error err;
        gait_error_clear(&err);
        if (gait_trial_read(files[f], &t, &err)) {
            fprintf(stderr, "gait report: %s trial %s\n", what, err.msg);
            s->files_failed++;
            continue;
        }
        int forces = 0; /* o->forces attached */
        if (o->forces) {
            if (gait_trial_attach_grf(t, o->forces, &err)) {
                fprintf(stderr, "gait report: --forces: %s\n", err.msg); /* it names the file */
                gait_trial_free(t);
                free(d);
                return -2;
            }
            forces = 1;
        }
        double fm, fh;
        gait_trial_subject(t, &fm, &fh);
        if (!isfinite(s->file_mass_kg) && fm > 0.0)
            s->file_mass_kg = fm;
        gait_kin_options ko;
        dy_kin_options(o, &ko);
        gait_kin_result *res = NULL;
        int rc = gait_kin_analyse_trial(t, &ko, &res, &err);
        if (rc) {
            gait_trial_free(t);
            char wt[32];
            snprintf(wt, sizeof wt, "%s trial", what);
            gc_file_error("report", wt, files[f], err.msg);
            s->files_failed++;
            continue;
        }
        size_t n = gait_kin_result_n_strides(res), used = 0, refused = 0;
        char why[GAIT_ERROR_MSG_MAX] = "";
        gait_kin_centres ce;
        gait_kin_result_centres(res, &ce);
        if (!s->n_centres++) {
            s->centres = ce;
            s->markerset = gait_kin_result_markerset(res);
        }
        else if (ce.hip != s->centres.hip || memcmp(ce.knee, s->centres.knee, sizeof ce.knee) ||
                 memcmp(ce.ankle, s->centres.ankle, sizeof ce.ankle))
            s->centres_mixed = 1;
        for (size_t i = 0; i < n && rc == 0; i++) {
            const gait_stride *st = gait_kin_result_stride(res, i);
            gait_sig_input in;
            gait_error e2;
            if (gait_sig_from_stride(st, &in, &e2) || gait_sig_check(&in, &e2)) {
                if (!refused++)
                    snprintf(why, sizeof why, "%s", e2.msg);
                s->n_refused++;
                continue;
            }
            if (session_add(s, st))
                rc = -1;
            used++;
        }
        if (!rc && k && (forces || (!o->forces && gait_trial_n_plates(t) > 0))) {
            memset(d, 0, sizeof *d);
            d->path = files[f];
            gait_error ed;
            gait_error_clear(&ed);
            /* the GRF file is in the trial already, its kinematics by it */
            dy_opts on = *o;
            on.forces = NULL;
            kin_take(k, a, d, dy_run_trial(d, t, res, &on, &ed), &ed);
            t = NULL;
            res = NULL;
        }
        gait_trial_free(t);
        gait_kin_result_free(res);
        if (rc) {
            free(d);
            return -1;
        }
        if (refused)
            fprintf(stderr, "gait report: %s trial %s: %zu of %zu strides refused by the "
                            "plausibility gate (first: %s)\n", what, files[f], refused, n, why);
        if (!used)
            fprintf(stderr, "gait report: %s trial %s: no usable stride\n", what, files[f]);
    }
    free(d);
    return 0;
}

/* Mean and SD per side, joint and point (NaN-aware), toe off, the
 * spatiotemporal summary. */
static void session_stats(rp_session *s)
{
    for (int sd = 0; sd < 2; sd++) {
        double fo = 0;
        size_t nfo = 0;
        s->n_side[sd] = 0;
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
            for (int p = 0; p < GAIT_DEV_POINTS; p++) {
                double sum = 0, sq = 0;
                size_t c = 0;
                for (size_t i = 0; i < s->n; i++) {
                    double v = s->set.curves[i * PER + (size_t)j * GAIT_DEV_POINTS + (size_t)p];
                    if (s->set.sides[i] != sd || !isfinite(v))
                        continue;
                    sum += v;
                    sq += v * v;
                    c++;
                }
                double m = c ? sum / (double)c : NAN;
                s->mean[sd][j][p] = m;
                s->sd[sd][j][p] = c > 1 ? sqrt(fmax(0.0, (sq - c * m * m) / (double)(c - 1))) : NAN;
            }
        for (size_t i = 0; i < s->n; i++)
            if (s->set.sides[i] == sd) {
                s->n_side[sd]++;
                if (isfinite(s->st[i].foot_off)) {
                    fo += s->st[i].foot_off;
                    nfo++;
                }
            }
        s->foot_off[sd] = nfo ? 100.0 * fo / (double)nfo : NAN;
    }
    gait_error err;
    s->have_sts = s->n && gait_spatiotemporal_summarise(s->st, s->n, &s->sts, &err) == 0;
}

/* free s and what it holds (NULL: nothing) */
/* Whether the session's hip flexion is against the pelvis (pelvis markers:
 * GAIT_STRIDE_HIP_PELVIS) rather than the trunk. */
static int hip_pelvis(const rp_session *s)
{
    for (size_t i = 0; i < s->n; i++)
        if (s->st[i].quality.flags & GAIT_STRIDE_HIP_PELVIS)
            return 1;
    return 0;
}

/* Whether the session has strides without trunk markers (a lower-body
 * set) */
static int no_trunk(const rp_session *s)
{
    for (size_t i = 0; i < s->n; i++)
        if (s->st[i].quality.flags & GAIT_STRIDE_NO_TRUNK)
            return 1;
    return 0;
}

/* What the session's pelvis slot holds (gait_dev_curves_from_stride): 1
 * the pelvic tilt of every stride (the pelvis markers measured it), 0 the
 * trunk's tilt of every stride, -1 some of each (trials of two marker sets). */
static int pelvis_slot(const rp_session *s)
{
    size_t n = 0;
    for (size_t i = 0; i < s->n; i++)
        n += (s->st[i].quality.flags & GAIT_STRIDE_PELVIS_TILT) != 0;
    return n == 0 ? 0 : n == s->n ? 1 : -1;
}

static void session_free(rp_session *s)
{
    if (!s)
        return;
    if (s->ident.asked && s->ident.rc == 0)
        dds_sample_free(&s->ident.rep, &gait_v1_IdentifyReply_desc, DDS_FREE_CONTENTS);
    free(s->st);
    gait_dev_strides_free(&s->set);
    free(s);
}

static void dev_free(rp_dev *d)
{
    if (d)
        free(d->score);
    free(d);
}

static void kin_free(rp_kin *k)
{
    if (k)
        free(k->kept);
    free(k);
}

/* ------------------------------------------------------------ deviation */

/* The session's deviation from the reference at path; each stride's
 * normative z also into s->set.z (the own baseline's input). */
static int deviation_compute(rp_dev *d, rp_session *s, const char *path, const char *speed)
{
    gait_error err;
    gait_error_clear(&err);
    if (gait_normative_load_schwartz(path, speed, &d->ref, &err)) {
        fprintf(stderr, "gait report: normative reference: %s\n", err.msg);
        return -1;
    }
    snprintf(d->ref_name, sizeof d->ref_name, "%s (%s)", path, speed);
    gait_devmodel_config dc;
    gait_devmodel_config_default(&dc);
    dc.joints = SCORED_JOINTS;
    gait_devmodel *band = NULL, *gdi = NULL, *tilt = NULL;
    int rc = gait_devmodel_from_normative(&dc, &d->ref, &band, &err);
    if (!rc)
        rc = gait_devmodel_gdi_from_normative(&dc, &d->ref, &gdi, &err);
    if (!rc && (d->ref.joints & (1u << GAIT_DEV_PELVIS)) && pelvis_slot(s) != 0) {
        dc.joints = 1u << GAIT_DEV_PELVIS;
        rc = gait_devmodel_from_normative(&dc, &d->ref, &tilt, &err);
    }
    if (!rc && !(d->score = calloc(s->n ? s->n : 1, sizeof *d->score)))
        rc = gait_error_set(&err, GAIT_ENOMEM, "out of memory");
    if (rc) {
        gc_file_error("report", "normative reference", path, err.msg);
        gait_devmodel_free(band);
        gait_devmodel_free(gdi);
        gait_devmodel_free(tilt);
        return -1;
    }
    rp_avg z[2][GAIT_DEV_N_JOINTS], g[2][GAIT_DEV_N_JOINTS], ov[2], gd[2], tg[2], tz[2];
    memset(z, 0, sizeof z);
    memset(g, 0, sizeof g);
    memset(ov, 0, sizeof ov);
    memset(gd, 0, sizeof gd);
    memset(tg, 0, sizeof tg);
    memset(tz, 0, sizeof tz);
    for (size_t i = 0; i < s->n; i++) {
        gait_dev_score *sc = &d->score[i];
        gait_error e2;
        gait_dev_score st;
        if (tilt && (s->st[i].quality.flags & GAIT_STRIDE_PELVIS_TILT) &&
            gait_dev_score_stride(tilt, s->set.curves + i * PER, &st, &e2) == 0) {
            avg_add(&tg[s->set.sides[i]], st.gps[GAIT_DEV_PELVIS]);
            avg_add(&tz[s->set.sides[i]], st.z[GAIT_DEV_PELVIS]);
        }
        if (gait_dev_score_stride(band, s->set.curves + i * PER, sc, &e2)) {
            for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
                sc->z[j] = sc->gps[j] = NAN;
            sc->gdi = sc->gps_overall = NAN;
            continue;
        }
        gait_dev_score sg;
        sc->gdi = gait_dev_score_stride(gdi, s->set.curves + i * PER, &sg, &e2) == 0 ? sg.gdi : NAN;
        int sd = s->set.sides[i];
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
            s->set.z[i * GAIT_DEV_N_JOINTS + (size_t)j] = sc->z[j];
            avg_add(&z[sd][j], sc->z[j]);
            avg_add(&g[sd][j], sc->gps[j]);
        }
        avg_add(&ov[sd], sc->gps_overall);
        avg_add(&gd[sd], sc->gdi);
    }
    for (int sd = 0; sd < 2; sd++) {
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
            d->z[sd][j] = avg_get(&z[sd][j]);
            d->gps[sd][j] = avg_get(&g[sd][j]);
        }
        d->overall[sd] = avg_get(&ov[sd]);
        d->gdi[sd] = avg_get(&gd[sd]);
        d->tilt_gps[sd] = avg_get(&tg[sd]);
        d->tilt_z[sd] = avg_get(&tz[sd]);
    }
    d->have_attr = gait_dev_attribute(d->score, s->set.sides, s->n, &d->attr, &err) == 0;
    gait_devmodel_free(band);
    gait_devmodel_free(gdi);
    gait_devmodel_free(tilt);
    d->have = 1;
    return 0;
}

/* The session's strides against the baseline session's (with their
 * normative z, which deviation_compute put in the sets, when there is a
 * reference). */
static int own_compute(rp_own *o, const rp_session *s, const rp_session *b)
{
    gait_error err;
    if (gait_dev_baseline_build(b->set.curves, b->set.sides, b->set.z, b->n, &o->base, &err))
        return -1;
    /* only the joints gaitd scores: the trunk is not a baseline joint there */
    for (int sd = 0; sd < 2; sd++) {
        for (int p = 0; p < GAIT_DEV_POINTS; p++)
            o->base.mean[sd][GAIT_DEV_PELVIS][p] = NAN;
        o->base.z[sd][GAIT_DEV_PELVIS] = NAN;
    }
    rp_avg g[2][GAIT_DEV_N_JOINTS], dz[2][GAIT_DEV_N_JOINTS], ov[2];
    memset(g, 0, sizeof g);
    memset(dz, 0, sizeof dz);
    memset(ov, 0, sizeof ov);
    for (size_t i = 0; i < s->n; i++) {
        int sd = s->set.sides[i];
        gait_dev_own_score r;
        if (gait_dev_baseline_score(&o->base, sd, s->set.curves + i * PER,
                                    s->set.z + i * GAIT_DEV_N_JOINTS, &r, &err))
            continue;
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
            avg_add(&g[sd][j], r.gps[j]);
            avg_add(&dz[sd][j], r.dz[j]);
        }
        avg_add(&ov[sd], r.gps_overall);
    }
    for (int sd = 0; sd < 2; sd++) {
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
            o->gps[sd][j] = avg_get(&g[sd][j]);
            o->dz[sd][j] = avg_get(&dz[sd][j]);
        }
        o->overall[sd] = avg_get(&ov[sd]);
    }
    o->have = 1;
    return 0;
}

/* ------------------------------------------------------------ kinetics */

/* x over frames f0..f1 (inclusive, stride s of frames) linearly onto 101
 * points of the cycle */
static void cycle_of(const double *v, size_t f0, size_t f1, int side, int joint, double *out)
{
    size_t n = f1 - f0;
    for (int p = 0; p < GAIT_DEV_POINTS; p++) {
        double u = (double)p / (GAIT_DEV_POINTS - 1) * (double)n;
        size_t i = (size_t)u;
        if (i >= n)
            i = n - 1;
        double w = u - (double)i;
        double a = v[((f0 + i) * 2 + (size_t)side) * GAIT_DYN_MAX_JOINTS + (size_t)joint];
        double b = v[((f0 + i + 1) * 2 + (size_t)side) * GAIT_DYN_MAX_JOINTS + (size_t)joint];
        out[p] = a + w * (b - a);
    }
}

/* The stride's own leg (side sd) had its ground force measured while its
 * foot was down: its moments need no other force (bottom-up from that
 * foot), the other foot stepping off the plates does not matter. At least
 * 90 % of its foot-down frames measured (a plate's load passes the contact
 * threshold a frame or two after the kinematic strike; a GRF file's feet
 * are assigned from the centre of pressure, which may miss the edges). */
static int own_leg_measured(const dy_session *d, const gait_dyn_stride_summary *ss, int sd)
{
    if (ss->f1 <= ss->f0 + 2 || ss->f1 >= d->r->n_frames)
        return 0;
    size_t plate = 0, est = 0, down = 0, plate_down = 0;
    for (size_t f = ss->f0; f <= ss->f1; f++) {
        unsigned src = d->r->source[f * 2 + (size_t)sd];
        int dn = d->m.contact ? d->m.contact[f * 2 + (size_t)sd] != 0 : 0;
        plate += src == GAIT_DYN_SRC_PLATE;
        est += src == GAIT_DYN_SRC_ESTIMATED;
        down += dn;
        plate_down += dn && src == GAIT_DYN_SRC_PLATE;
    }
    if (!d->m.contact)
        return plate > 0 && !est;
    return plate > 0 && (double)plate_down >= 0.9 * (double)down;
}

/* A stride summary without the figures of leg sd and of all joints
 * together (NaN: "the stride does not tell"), for a leg whose forces were
 * not measured. */
static void mask_leg(gait_dyn_stride_summary *c, int sd)
{
    for (int j = 0; j < GAIT_DYN_MAX_JOINTS; j++) {
        gait_dyn_joint_summary *js = &c->joint[sd][j];
        js->peak_max = js->peak_min = js->work_pos = js->work_neg = NAN;
        js->work_pos_phase[0] = js->work_pos_phase[1] = NAN;
        js->work_neg_phase[0] = js->work_neg_phase[1] = NAN;
        js->crit.J2 = js->crit.J3 = js->crit.J4 = NAN;
    }
    c->total.J2 = c->total.J3 = c->total.J4 = NAN;
}

static void kin_add_trial(rp_kin *k, rp_kin_acc *a, const dy_session *d)
{
    double mass = d->body.mass;
    for (size_t i = 0; i < d->n; i++) {
        const gait_dyn_stride_summary *ss = &d->s[i];
        int sd = d->side[i] == GAIT_SIDE_RIGHT;
        if (!own_leg_measured(d, ss, sd)) {
            k->n_estimated++;
            continue;
        }
        double c[GAIT_DEV_POINTS];
        for (int q = 0; q < GAIT_NORM_KJ; q++) {
            const gait_dyn_joint_summary *js = &ss->joint[sd][dyn_joint[q]];
            cycle_of(d->r->moment, ss->f0, ss->f1, sd, dyn_joint[q], c);
            for (int p = 0; p < GAIT_DEV_POINTS; p++)
                avg_add(&a->m[sd][q][p], c[p] / mass);
            cycle_of(d->r->power, ss->f0, ss->f1, sd, dyn_joint[q], c);
            for (int p = 0; p < GAIT_DEV_POINTS; p++)
                avg_add(&a->pw[sd][q][p], c[p] / mass);
            avg_add(&a->peak_max[sd][q], js->peak_max / mass);
            avg_add(&a->peak_min[sd][q], js->peak_min / mass);
            avg_add(&a->work_pos[sd][q], js->work_pos / mass);
            avg_add(&a->work_neg[sd][q], js->work_neg / mass);
            avg_add(&a->J2[sd][q], js->crit.J2);
            avg_add(&a->J3[sd][q], js->crit.J3);
            avg_add(&a->J4[sd][q], js->crit.J4);
        }
        /* the other leg's figures over this stride (and the sums over all
         * joints) only when its forces were measured too */
        int other = own_leg_measured(d, ss, 1 - sd);
        gait_dyn_stride_summary *nk = realloc(k->kept, (k->n_kept + 1) * sizeof *nk);
        if (nk) {
            k->kept = nk;
            gait_dyn_stride_summary *kc = &k->kept[k->n_kept++];
            *kc = *ss;
            if (!other)
                mask_leg(kc, 1 - sd);
        }
        if (other) {
            avg_add(&a->tot_J3[sd], ss->total.J3);
            avg_add(&a->tot_J4[sd], ss->total.J4);
        }
        avg_add(&a->loss[sd], ss->com.loss_lower_limit / mass);
        a->cnt[sd]++;
    }
}

static void kin_finish(rp_kin *k, const rp_kin_acc *a)
{
    for (int sd = 0; sd < 2; sd++) {
        k->n_side[sd] = a->cnt[sd];
        for (int q = 0; q < GAIT_NORM_KJ; q++) {
            for (int p = 0; p < GAIT_DEV_POINTS; p++) {
                k->m[sd][q][p] = avg_get(&a->m[sd][q][p]);
                k->pw[sd][q][p] = avg_get(&a->pw[sd][q][p]);
            }
            k->peak_max[sd][q] = avg_get(&a->peak_max[sd][q]);
            k->peak_min[sd][q] = avg_get(&a->peak_min[sd][q]);
            k->work_pos[sd][q] = avg_get(&a->work_pos[sd][q]);
            k->work_neg[sd][q] = avg_get(&a->work_neg[sd][q]);
            k->J2[sd][q] = avg_get(&a->J2[sd][q]);
            k->J3[sd][q] = avg_get(&a->J3[sd][q]);
            k->J4[sd][q] = avg_get(&a->J4[sd][q]);
        }
        k->tot_J3[sd] = avg_get(&a->tot_J3[sd]);
        k->tot_J4[sd] = avg_get(&a->tot_J4[sd]);
        k->loss[sd] = avg_get(&a->loss[sd]);
    }
    k->have = a->cnt[0] + a->cnt[1] > 0;
}

/* A trial without forces, or whose dynamics fail, is left out with a
 * message: the kinematic report stands without it. */
static void kin_take(rp_kin *k, rp_kin_acc *a, dy_session *d, int rc, const gait_error *err)
{
    if (rc) {
        fprintf(stderr, "gait report: kinetics of %s: %s (left out)\n", d->path, err->msg);
    } else {
        kin_add_trial(k, a, d);
        k->n_trials++;
        k->mass_kg = d->body.mass;
        k->height_m = d->height_m;
        k->mass_source = d->mass_source;
        k->mass_assumed |= d->mass_assumed;
    }
    dy_free(d);
}

/* ------------------------------------------------------------ identification */

/* Ask gaitd who walks the session (its first STRIDES_MAX strides): the
 * exit code (0 answered; said on stderr otherwise), kept in s->ident. */
static int ident_run(rp_session *s, const gc_opts *go, const gc_identify_args *ia)
{
    rp_ident *id = &s->ident;
    id->domain = go->domain;
    size_t n = s->n < gait_v1_STRIDES_MAX ? s->n : gait_v1_STRIDES_MAX, k = 0;
    gait_v1_StrideRecord *w = calloc(n ? n : 1, sizeof *w);
    for (; w && k < n; k++)
        if (gc_stride_record(&s->st[k], &w[k]))
            break;
    if (!w || k < n) {
        fprintf(stderr, "gait report: out of memory\n");
        id->rc = GAIT_EXIT_FAIL;
    } else {
        gc_ctx ctx;
        id->rc = GAIT_EXIT_FAIL;
        if (gc_open(&ctx, go, "report") == 0) {
            id->rc = gc_identify(&ctx, "report", w, (uint32_t)n, ia, &id->rep);
            gc_close(&ctx);
        }
        id->n_sent = (uint32_t)n;
    }
    if (w) {
        gc_strides_free(w, k);
        free(w);
    }
    return id->rc;
}

/* ------------------------------------------------------------ plots */

typedef struct rp_png {
    unsigned char *buf;
    size_t len;
    char caption[160];
} rp_png;

static void range_of(const double *v, size_t n, double *lo, double *hi)
{
    for (size_t i = 0; i < n; i++)
        if (isfinite(v[i])) {
            *lo = fmin(*lo, v[i]);
            *hi = fmax(*hi, v[i]);
        }
}

/* The joint's curves: normative corridor, each side's mean and +-1 SD,
 * the baseline's means (dashed), toe off (dotted verticals). */
static int plot_joint(const rp_session *s, const rp_session *b, const rp_dev *d, int j,
                      rp_png *out, gait_error *err)
{
    static const char *const title[GAIT_DEV_N_JOINTS] = {
        "Pelvic tilt (anterior +)", "Hip flexion (+) / extension", "Knee flexion (+)",
        "Ankle dorsiflexion (+) / plantarflexion"
    };
    double x[GAIT_DEV_POINTS], lo_band[GAIT_DEV_POINTS], hi_band[GAIT_DEV_POINTS];
    double up[GAIT_DEV_POINTS], dn[GAIT_DEV_POINTS], mean[GAIT_DEV_POINTS];
    for (int p = 0; p < GAIT_DEV_POINTS; p++)
        x[p] = p;
    /* The pelvis slot holds the trunk's tilt where no pelvis markers
     * measure the pelvis: drawn as a lean, forward + (minus the kinematics'
     * convention, gait/kin.h), without the normative pelvic corridor, which
     * is not a norm of the trunk. */
    const char *t = title[j];
    int ps = j == GAIT_DEV_PELVIS ? pelvis_slot(s) : 1;
    double sg = ps == 0 ? -1.0 : 1.0;
    if (ps == 0)
        t = "Trunk lean (forward +; no pelvis markers)";
    else if (ps < 0)
        t = "Pelvic tilt and trunk lean (trials of two marker sets)";
    gait_plot *pl = NULL;
    int rc = gait_plot_create(&pl, 640, 340, err);
    if (rc)
        return rc;
    gait_plot_set_legend_outside(pl, 1);
    gait_plot_set_title(pl, t);
    gait_plot_set_labels(pl, "% gait cycle", "deg");
    gait_plot_set_xlim(pl, 0, 100);
    double ylo = INFINITY, yhi = -INFINITY;
    int band = d->have && (d->ref.joints & (1u << j)) && ps == 1;
    if (band) {
        for (int p = 0; p < GAIT_DEV_POINTS; p++) {
            lo_band[p] = d->ref.mean[j][p] - d->ref.sd[j][p];
            hi_band[p] = d->ref.mean[j][p] + d->ref.sd[j][p];
        }
        range_of(lo_band, GAIT_DEV_POINTS, &ylo, &yhi);
        range_of(hi_band, GAIT_DEV_POINTS, &ylo, &yhi);
        rc = gait_plot_add_band(pl, x, lo_band, hi_band, GAIT_DEV_POINTS, 0x707070,
                                "normative +-1 SD", err);
    }
    for (int sd = 0; !rc && sd < 2; sd++) {
        if (!s->n_side[sd])
            continue;
        for (int p = 0; p < GAIT_DEV_POINTS; p++) {
            mean[p] = sg * s->mean[sd][j][p];
            up[p] = mean[p] + s->sd[sd][j][p];
            dn[p] = mean[p] - s->sd[sd][j][p];
        }
        range_of(up, GAIT_DEV_POINTS, &ylo, &yhi);
        range_of(dn, GAIT_DEV_POINTS, &ylo, &yhi);
        range_of(mean, GAIT_DEV_POINTS, &ylo, &yhi);
        char label[32];
        snprintf(label, sizeof label, "%s (%zu)", side_name[sd], s->n_side[sd]);
        rc = gait_plot_add_line(pl, x, mean, GAIT_DEV_POINTS, side_rgb[sd], 2,
                                GAIT_PLOT_SOLID, label, err);
        if (!rc)
            rc = gait_plot_add_line(pl, x, up, GAIT_DEV_POINTS, side_rgb_light[sd], 1,
                                    GAIT_PLOT_DOTTED, NULL, err);
        if (!rc)
            rc = gait_plot_add_line(pl, x, dn, GAIT_DEV_POINTS, side_rgb_light[sd], 1,
                                    GAIT_PLOT_DOTTED, NULL, err);
    }
    /* the baseline's curve when it holds the same (pelvis or trunk) */
    int same = j != GAIT_DEV_PELVIS || (b && ps >= 0 && pelvis_slot(b) == ps);
    for (int sd = 0; !rc && b && same && sd < 2; sd++) {
        if (!b->n_side[sd])
            continue;
        for (int p = 0; p < GAIT_DEV_POINTS; p++)
            mean[p] = sg * b->mean[sd][j][p];
        range_of(mean, GAIT_DEV_POINTS, &ylo, &yhi);
        char label[32];
        snprintf(label, sizeof label, "%s baseline", side_name[sd]);
        rc = gait_plot_add_line(pl, x, mean, GAIT_DEV_POINTS, side_rgb_light[sd], 2,
                                GAIT_PLOT_DASHED, label, err);
    }
    if (!isfinite(ylo)) {
        ylo = -1;
        yhi = 1;
    }
    double pad = 0.08 * (yhi - ylo) + 0.5;
    ylo -= pad;
    yhi += pad;
    gait_plot_set_ylim(pl, ylo, yhi);
    for (int sd = 0; !rc && sd < 2; sd++)
        if (s->n_side[sd] && isfinite(s->foot_off[sd])) {
            double vx[2] = { s->foot_off[sd], s->foot_off[sd] }, vy[2] = { ylo, yhi };
            rc = gait_plot_add_line(pl, vx, vy, 2, side_rgb[sd], 1, GAIT_PLOT_DOTTED, NULL, err);
        }
    if (!rc)
        rc = gait_plot_encode_png(pl, &out->buf, &out->len, err);
    gait_plot_free(pl);
    snprintf(out->caption, sizeof out->caption, "%s over the gait cycle (heel strike to heel "
             "strike of the same side); dotted verticals: toe off", t);
    return rc;
}

/* A kinetic curve per side (moment or power per kg) over the cycle. */
static int plot_kinetic(const rp_kin *k, const rp_kin *kb, int q, int power, rp_png *out,
                        gait_error *err)
{
    static const char *const mt[GAIT_NORM_KJ] = { "Hip moment (extensor +)", "Knee moment (extensor +)",
                                           "Ankle moment (plantarflexor +)" };
    static const char *const pt[GAIT_NORM_KJ] = { "Hip power (generation +)", "Knee power (generation +)",
                                           "Ankle power (generation +)" };
    double x[GAIT_DEV_POINTS];
    for (int p = 0; p < GAIT_DEV_POINTS; p++)
        x[p] = p;
    gait_plot *pl = NULL;
    int rc = gait_plot_create(&pl, 640, 300, err);
    if (rc)
        return rc;
    gait_plot_set_legend_outside(pl, 1);
    gait_plot_set_title(pl, power ? pt[q] : mt[q]);
    gait_plot_set_labels(pl, "% gait cycle", power ? "W/kg" : "N m/kg");
    gait_plot_set_xlim(pl, 0, 100);
    double zero[2] = { 0, 0 }, zx[2] = { 0, 100 };
    int finite = 0;
    for (int sd = 0; sd < 2; sd++)
        for (int p = 0; p < GAIT_DEV_POINTS && k->n_side[sd]; p++)
            finite |= isfinite(power ? k->pw[sd][q][p] : k->m[sd][q][p]);
    if (!finite) { /* the hip's power without a trunk: no figure */
        gait_plot_free(pl);
        return 0;
    }
    rc = gait_plot_add_line(pl, zx, zero, 2, 0x909090, 1, GAIT_PLOT_SOLID, NULL, err);
    if (!rc && (k->norm.present & (1u << (2 * q + power)))) {
        double lo[GAIT_DEV_POINTS], hi[GAIT_DEV_POINTS];
        for (int p = 0; p < GAIT_DEV_POINTS; p++) {
            lo[p] = k->norm.mean[q][power][p] - k->norm.sd[q][power][p];
            hi[p] = k->norm.mean[q][power][p] + k->norm.sd[q][power][p];
        }
        rc = gait_plot_add_band(pl, x, lo, hi, GAIT_DEV_POINTS, 0x707070, "normative +-1 SD",
                                err);
    }
    for (int sd = 0; !rc && sd < 2; sd++) {
        if (!k->n_side[sd])
            continue;
        char label[32];
        snprintf(label, sizeof label, "%s (%zu)", side_name[sd], k->n_side[sd]);
        rc = gait_plot_add_line(pl, x, power ? k->pw[sd][q] : k->m[sd][q], GAIT_DEV_POINTS,
                                side_rgb[sd], 2, GAIT_PLOT_SOLID, label, err);
    }
    for (int sd = 0; !rc && kb && kb->have && sd < 2; sd++) {
        if (!kb->n_side[sd])
            continue;
        char label[32];
        snprintf(label, sizeof label, "%s baseline", side_name[sd]);
        rc = gait_plot_add_line(pl, x, power ? kb->pw[sd][q] : kb->m[sd][q], GAIT_DEV_POINTS,
                                side_rgb_light[sd], 2, GAIT_PLOT_DASHED, label, err);
    }
    if (!rc)
        rc = gait_plot_encode_png(pl, &out->buf, &out->len, err);
    gait_plot_free(pl);
    snprintf(out->caption, sizeof out->caption, "%s over the gait cycle, per kg of body mass "
             "(strides with measured ground forces)", power ? pt[q] : mt[q]);
    return rc;
}

/* Movement analysis profile: the profile score per joint and side, and
 * overall (after Baker et al. 2009), against reference ref ("normative" or
 * "own baseline"). */
static int plot_map(const double *gps, const double overall[2],
                    const char *what, rp_png *out, gait_error *err)
{
    static const char *const names[4] = { "hip", "knee", "ankle", "overall" };
    double at[4] = { 0, 1, 2, 3 };
    gait_plot *pl = NULL;
    int rc = gait_plot_create(&pl, 560, 300, err);
    if (rc)
        return rc;
    char title[96];
    snprintf(title, sizeof title, "Profile score against the %s", what);
    gait_plot_set_title(pl, title);
    gait_plot_set_labels(pl, NULL, "RMS deg");
    gait_plot_set_xlim(pl, -0.6, 3.6);
    rc = gait_plot_set_xticks(pl, at, names, 4, err);
    double ymax = 1;
    for (int sd = 0; !rc && sd < 2; sd++) {
        double bx[4], by[4];
        for (int k = 0; k < 4; k++) {
            bx[k] = k + (sd ? 0.18 : -0.18);
            by[k] = k < 3 ? gps[sd * GAIT_DEV_N_JOINTS + scored_joint[k]] : overall[sd];
            if (isfinite(by[k]))
                ymax = fmax(ymax, by[k]);
        }
        rc = gait_plot_add_bars(pl, bx, by, 4, 0.34, side_rgb[sd], side_name[sd], err);
    }
    gait_plot_set_ylim(pl, 0, 1.25 * ymax);
    if (!rc)
        rc = gait_plot_encode_png(pl, &out->buf, &out->len, err);
    gait_plot_free(pl);
    snprintf(out->caption, sizeof out->caption, "Movement analysis profile against the %s: "
             "RMS difference over the cycle per joint and side (deg)", what);
    return rc;
}

/* ------------------------------------------------------------ output */

/* Who walks, as gaitd's gallery says (open set: "unknown" is an answer). */
static void html_ident(FILE *f, const rp_ident *id)
{
    fputs("<h2>Identification</h2>\n<p>", f);
    if (id->rc != 0) {
        fprintf(f, "gaitd gave no answer on DDS domain %d (%s).</p>\n", id->domain,
                id->rc == GAIT_EXIT_NODAEMON ? "no daemon answered" : "the request failed");
        return;
    }
    const gait_v1_IdentifyReply *r = &id->rep;
    if (r->status != gait_v1_STATUS_OK) {
        fprintf(f, "gaitd refused the request: %s", gc_status_name(r->status));
        if (r->reason[0]) {
            fputs(": ", f);
            rp_html_text(f, r->reason);
        }
        fputs(".</p>\n", f);
        return;
    }
    const gait_v1_Candidate *c =
        r->candidates._length && r->candidates._buffer ? &r->candidates._buffer[0] : NULL;
    if (r->decision == gait_v1_DECISION_MATCH && c) {
        fputs("Recognised by gaitd's gallery as <b>", f);
        rp_html_text(f, c->subject_id);
        fprintf(f, "</b> (score %.3f, threshold %.3f", (double)c->score, (double)r->threshold);
    } else {
        fprintf(f, "Not recognised: %s (threshold %.3f", gc_decision_name(r->decision),
                (double)r->threshold);
    }
    fprintf(f, " for a false-match rate of %.2g %%; %u strides sent, DDS domain %d).",
            100.0 * (double)r->target_fmr, id->n_sent, id->domain);
    fputs("</p>\n", f);
    if (c) {
        fputs("<table><tr><th>rank</th><th>subject</th><th>score</th><th>distance</th></tr>\n", f);
        for (uint32_t i = 0; i < r->candidates._length; i++) {
            fprintf(f, "<tr><td>%u</td><td>", i + 1);
            rp_html_text(f, r->candidates._buffer[i].subject_id);
            fprintf(f, "</td><td>%.3f</td><td>%.3f</td></tr>\n",
                    (double)r->candidates._buffer[i].score,
                    (double)r->candidates._buffer[i].distance);
        }
        fputs("</table>\n", f);
    }
    fputs("<p class=\"note\">Scores are calibrated estimates of a true match; below the "
          "threshold the answer is unknown (open set). The rest of this page is computed "
          "from the trials themselves.</p>\n", f);
}

static void base64(FILE *f, const unsigned char *b, size_t n)
{
    static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (size_t i = 0; i < n; i += 3) {
        unsigned v = (unsigned)b[i] << 16 | (i + 1 < n ? (unsigned)b[i + 1] << 8 : 0) |
                     (i + 2 < n ? b[i + 2] : 0);
        fputc(t[v >> 18 & 63], f);
        fputc(t[v >> 12 & 63], f);
        fputc(i + 1 < n ? t[v >> 6 & 63] : '=', f);
        fputc(i + 2 < n ? t[v & 63] : '=', f);
    }
}


typedef struct st_row {
    const char *name, *unit, *fmt;
    size_t off; /* offsetof in gait_spatiotemporal */
} st_row;

#define ST(field) offsetof(gait_spatiotemporal, field)
static const st_row st_rows[] = {
    { "Stride time", "s", "%.3f", ST(stride_time_s) },
    { "Cadence", "steps/min", "%.1f", ST(cadence_steps_min) },
    { "Speed", "m/s", "%.2f", ST(speed_m_s) },
    { "Stride length", "m", "%.3f", ST(stride_length_m) },
    { "Step length", "m", "%.3f", ST(step_length_m) },
    { "Step time", "s", "%.3f", ST(step_time_s) },
    { "Stance", "% cycle", "%.1f", ST(stance_pct) },
    { "Double support", "% cycle", "%.1f", ST(double_support_pct) },
    { "Single support", "% cycle", "%.1f", ST(single_support_pct) },
};
#define N_ST (sizeof st_rows / sizeof st_rows[0])

static double st_value(const rp_session *s, int sd, const st_row *r)
{
    if (!s || !s->have_sts || !s->sts.n_strides[sd])
        return NAN;
    double v;
    memcpy(&v, (const char *)&s->sts.side[sd] + r->off, sizeof v);
    return v;
}

static void figure(FILE *f, const rp_png *png)
{
    if (!png->buf)
        return;
    fputs("<figure><img width=\"570\" alt=\"", f);
    rp_html_text(f, png->caption);
    fputs("\" src=\"data:image/png;base64,", f);
    base64(f, png->buf, png->len);
    fputs("\"><figcaption>", f);
    rp_html_text(f, png->caption);
    fputs("</figcaption></figure>\n", f);
}

/* The criteria of the session's strides against the baseline session's
 * (gait_dyn_compare, as gait invdyn --compare): two prostheses, or before
 * and after a treatment. */
static void kin_compare_table(FILE *f, const gait_dyn_compare_row *rows, size_t n)
{
    fputs("<h3>Against the baseline session</h3>\n<table><tr><th>criterion</th><th>unit</th>"
          "<th>baseline</th><th>session</th><th>difference</th><th>Welch t</th></tr>\n",
          f);
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(rows[i].mean[0]) || !isfinite(rows[i].mean[1]))
            continue;
        fputs("<tr><td>", f);
        rp_html_text(f, rows[i].name);
        fprintf(f, "</td><td>%s</td>", rows[i].unit);
        for (int k = 0; k < 2; k++) {
            fprintf(f, "<td>%.4g", rows[i].mean[k]);
            if (isfinite(rows[i].sd[k]))
                fprintf(f, " &plusmn; %.3g", rows[i].sd[k]);
            fprintf(f, " (%zu)</td>", rows[i].n[k]);
        }
        rp_html_cell(f, rows[i].diff, "%+.4g");
        rp_html_cell(f, rows[i].welch_t, "%.2f");
        fputs("</tr>\n", f);
    }
    fputs("</table>\n<p class=\"note\">Mean &plusmn; SD over the strides (their number); "
          "Welch's t of the difference where both sessions have two strides or more.</p>\n",
          f);
}

/* metres as mm to 0.1 mm, "101" rather than "101.0" */
static void mm(FILE *f, double m)
{
    char b[32];
    snprintf(b, sizeof b, "%.1f", 1e3 * m);
    size_t n = strlen(b);
    if (n > 2 && !strcmp(b + n - 2, ".0"))
        b[n - 2] = 0;
    fputs(b, f);
}

/* "Knee centre: Plug-in Gait's chord function (knee width 101 / 102 mm)."
 * and the like, for one joint of both sides (left / right) */
static void centre_one(FILE *f, const char *joint, const char *marker, int pig,
                       gait_centre_method m, const double *w)
{
    switch (m) {
    case GAIT_CENTRE_CHORD:
    case GAIT_CENTRE_MEDIAL:
        if (m == GAIT_CENTRE_CHORD)
            fputs("Plug-in Gait's chord function", f);
        else
            fprintf(f, "the %s marker moved medially (no wand marker)", marker);
        fprintf(f, " (%s width ", joint);
        mm(f, w[0]);
        if (w[1] != w[0]) {
            fputs(" / ", f);
            mm(f, w[1]);
        }
        fputs(" mm)", f);
        break;
    case GAIT_CENTRE_FUNCTIONAL:
        fputs("functional (SCoRE, from the segments' marker clusters)", f);
        break;
    case GAIT_CENTRE_STATIC:
        fputs("the static trial's (between the lateral and medial markers, or on a knee "
              "alignment device's axis), carried by the wand", f);
        break;
    case GAIT_CENTRE_MARKER:
        if (pig)
            fprintf(f, "the %s marker", marker);
        else
            fprintf(f, "the recording's %s point", joint);
        break;
    }
}

static void centre_text(FILE *f, const char *joint, const char *marker, int pig,
                        const gait_centre_method m[2], const double w[2])
{
    fprintf(f, " %c%s centre: ", joint[0] - 'a' + 'A', joint + 1);
    if (m[0] == m[1]) {
        centre_one(f, joint, marker, pig, m[0], w);
    } else {
        fputs("left ", f);
        centre_one(f, joint, marker, pig, m[0], w);
        fputs(", right ", f);
        centre_one(f, joint, marker, pig, m[1], w + 1);
    }
    fputc('.', f);
}

static const char *session_foot(const rp_session *s)
{
    size_t nh = 0, nl = 0;
    for (size_t i = 0; i < s->n; i++) {
        nh += (s->st[i].quality.flags & GAIT_STRIDE_NO_HEEL) != 0;
        nl += (s->st[i].quality.flags & GAIT_STRIDE_FOOT_FLAT) != 0;
    }
    return gc_foot_axis(s->n, nh, nl);
}

/* The session's static trial, as gait calibrate prints it: per measure
 * and side. */
static void static_table(FILE *f, const rp_session *s)
{
    if (!s->stat || !s->stat->done)
        return;
    const gait_kin_static *c = &s->stat->cal;
    gc_static_row rows[GC_STATIC_ROWS];
    gc_static_rows(c, rows);
    fputs("<h3>Static trial</h3>\n<table><tr><th>measure</th><th>unit</th><th>left</th>"
          "<th>right</th></tr>\n", f);
    for (int q = 0; q < GC_STATIC_ROWS; q++) {
        if (!rows[q].shown || (!isfinite(rows[q].v[0]) && !isfinite(rows[q].v[1])))
            continue;
        fputs("<tr><td>", f);
        rp_html_text(f, rows[q].label);
        if (rows[q].note) {
            fputs(" (", f);
            rp_html_text(f, rows[q].note);
            fputc(')', f);
        }
        fprintf(f, "</td><td>%s</td>", rows[q].unit);
        for (int sd = 0; sd < 2; sd++)
            if (isfinite(rows[q].v[sd]))
                fprintf(f, "<td>%.1f</td>", rows[q].scale * rows[q].v[sd]);
            else
                fputs("<td>&ndash;</td>", f);
        fputs("</tr>\n", f);
    }
    for (int q = 0; q < 2; q++) {
        const int *ax = q ? c->ankle_axis : c->knee_axis;
        if (!ax[0] && !ax[1])
            continue;
        fprintf(f, "<tr><td>%s centre from</td><td></td>", q ? "ankle" : "knee");
        for (int sd = 0; sd < 2; sd++) {
            const char *n = gc_static_axis_name(ax[sd], 0);
            fprintf(f, "<td>%s</td>", n ? n : "&ndash;");
        }
        fputs("</tr>\n", f);
    }
    int nodes = 0;
    for (int sd = 0; sd < 2; sd++)
        nodes += isfinite(c->knee_node_m[sd][0]) + isfinite(c->ankle_node_m[sd][0]);
    fprintf(f, "</table>\n<p class=\"note\">%zu frames averaged, every marker still within "
               "%.1f mm RMS; standing pelvic tilt %.1f deg (anterior +).%s</p>\n", c->n_frames,
            1e3 * c->motion_m, c->standing_pelvic_tilt_deg,
            nodes ? " Where the static located them (medial markers, a knee alignment device) "
                    "and had wands, the walks' knee and ankle centres are the static's, carried "
                    "by the wands."
                  : "");
    for (int q = 0; q < GAIT_STATIC_N_WARNINGS; q++)
        if (c->warnings & (1u << q))
            fprintf(f, "<p class=\"note\">Static trial: %s</p>\n", gc_static_warning(1u << q));
}

/* How the joint centres were found: the angles of a Plug-in Gait set match
 * the lab's own only with its measured knee and ankle widths. */
static void centres_note(FILE *f, const rp_session *s)
{
    if (!s->n_centres)
        return;
    const gait_kin_centres *c = &s->centres;
    fputs(" Joint centres", f);
    if (s->centres_mixed)
        fputs(" (of the first trial; the others' differ)", f);
    fputc(':', f);
    if (c->hip == GAIT_HJC_HARRINGTON)
        fputs(" hip by Harrington's regression on the pelvis markers.", f);
    else if (c->hip == GAIT_HJC_DAVIS && isfinite(c->leg_length_m[0]) &&
             isfinite(c->leg_length_m[1]))
        fprintf(f, " hip by Davis's regression (Plug-in Gait's; leg length %.0f / %.0f mm%s).",
                1e3 * c->leg_length_m[0], 1e3 * c->leg_length_m[1],
                c->leg_measured[0] && c->leg_measured[1] ? "" : ", estimated from the markers");
    else if (c->hip == GAIT_HJC_DAVIS)
        fputs(" hip by Davis's regression (Plug-in Gait's; a leg length unknown).", f);
    else if (c->hip == GAIT_HJC_HARA && isfinite(c->leg_length_m[0]) && isfinite(c->leg_length_m[1]))
        fprintf(f, " hip by Hara's regression (CT of 157 pelves, CGM2's; leg length %.0f / %.0f mm%s).",
                1e3 * c->leg_length_m[0], 1e3 * c->leg_length_m[1],
                c->leg_measured[0] && c->leg_measured[1] ? "" : ", estimated from the markers");
    else if (c->hip == GAIT_HJC_HARA)
        fputs(" hip by Hara's regression (a leg length unknown).", f);
    else
        fputs(" hip as the recording's joint.", f);
    int pig = s->markerset == GAIT_MARKERSET_PIG;
    centre_text(f, "knee", "KNE", pig, c->knee, c->knee_width_m);
    centre_text(f, "ankle", "ANK", pig, c->ankle, c->ankle_width_m);
    const char *foot = session_foot(s);
    const gc_static *st = s->stat && s->stat->done ? s->stat : NULL;
    if (st) {
        fputs(" Calibrated on the static trial ", f);
        rp_html_text(f, st->path);
        fputs(" (its figures below).", f);
    }
    if (s->stat && s->stat->sub_done) {
        fputs(" The subject's measurements from ", f);
        rp_html_text(f, s->stat->sub_path);
        fputs(" (the command line's win).", f);
    }
    if (st && (isfinite(st->cal.foot_offset_deg[0]) || isfinite(st->cal.foot_offset_deg[1])) &&
        strcmp(foot, "heel"))
        fprintf(f, " Foot axis: the ankle-to-toe line (no heel marker), levelled as the static "
                   "trial's %s.", st->cal.foot_flat ? "foot, flat on the floor" : "heel-to-toe line");
    else if (!strcmp(foot, "ankle_toe") && pig)
        fputs(" Foot axis: the ankle-to-toe line (no heel marker), not levelled: the ankle "
              "reads that line's plantarflexion, 10-20 deg below a foot levelled in a "
              "static trial (--foot-flat levels it at mid-stance).", f);
    else if (!strcmp(foot, "ankle_toe"))
        fputs(" Foot axis: the ankle-to-toe line (no heel point), not levelled: the ankle "
              "angle includes that line's inclination (--foot-flat levels it at "
              "mid-stance).", f);
    else if (!strcmp(foot, "ankle_toe_levelled"))
        fputs(" Foot axis: the ankle-to-toe line (no heel marker), levelled at mid-stance "
              "of each stride (--foot-flat): a foot that is never flat reads as flat.", f);
    else if (!strcmp(foot, "mixed"))
        fputs(" Foot axis: heel-to-toe where heel markers exist, else the ankle-to-toe "
              "line.", f);
    if (pig && c->knee[0] == GAIT_CENTRE_MARKER && c->knee[1] == GAIT_CENTRE_MARKER)
        fputs(" Without the knee widths (the subject's measurements: a C3D file's "
              "PROCESSING, or --knee-width) the knee centre is the lateral marker, and "
              "knee flexion reads several degrees above Plug-in Gait's.", f);
}

static void kin_table(FILE *f, const rp_kin *k)
{
    fprintf(f, "<h2>Kinetics</h2>\n<p>Sagittal inverse dynamics (bottom-up Newton-Euler, "
               "7-link body from the segment tables, body mass %.1f kg (%s), height %.2f m) of "
               "the %zu strides "
               "whose leg had measured ground forces (<span class=\"l\">left %zu</span>, "
               "<span class=\"r\">right %zu</span>) in %zu trial%s; %zu others left out. "
               "Moments per kg, Winter's convention (hip and knee extensor +, ankle "
               "plantarflexor +); the energy criteria J2 = &int;|M| dt, J3 = K J2, J4 = K "
               "&int;M&sup2; dt with K = T / (P L) over the stride.</p>\n",
            k->mass_kg, k->mass_source ? k->mass_source : "", k->height_m,
            k->n_side[0] + k->n_side[1],
            k->n_side[0], k->n_side[1], k->n_trials, k->n_trials == 1 ? "" : "s",
            k->n_estimated);
    fputs("<table><tr><th>joint</th><th>side</th><th>peak + (N m/kg)</th><th>peak &minus; "
          "(N m/kg)</th><th>W+ (J/kg)</th><th>W&minus; (J/kg)</th><th>J2 (N m s)</th>"
          "<th>J3 (s&sup2;)</th><th>J4 (N m s&sup2;)</th></tr>\n",
          f);
    for (int q = 0; q < GAIT_NORM_KJ; q++)
        for (int sd = 0; sd < 2; sd++) {
            if (!k->n_side[sd])
                continue;
            fprintf(f, "<tr><td>%s</td><td class=\"%c\">%s</td>", gait_dyn_joint_name(dyn_joint[q]), sd ? 'r' : 'l',
                    side_name[sd]);
            rp_html_cell(f, k->peak_max[sd][q], "%.2f");
            rp_html_cell(f, k->peak_min[sd][q], "%.2f");
            rp_html_cell(f, k->work_pos[sd][q], "%.3f");
            rp_html_cell(f, k->work_neg[sd][q], "%.3f");
            rp_html_cell(f, k->J2[sd][q], "%.1f");
            rp_html_cell(f, k->J3[sd][q], "%.5f");
            rp_html_cell(f, k->J4[sd][q], "%.4f");
            fputs("</tr>\n", f);
        }
    fputs("</table>\n<p class=\"note\">Per stride, all joints of the body (where both legs' "
          "forces were measured): J3", f);
    for (int sd = 0; sd < 2; sd++)
        if (k->n_side[sd] && isfinite(k->tot_J3[sd]))
            fprintf(f, " %.5f s&sup2; (%s strides)", k->tot_J3[sd], side_name[sd]);
    fputs("; centre-of-mass lower limit of losses (the amputee study's measure of the "
          "energy expended)",
          f);
    int any = 0;
    for (int sd = 0; sd < 2; sd++)
        if (k->n_side[sd] && isfinite(k->loss[sd]))
            fprintf(f, "%s %.2f J/kg (%s strides)", any++ ? "," : "", k->loss[sd], side_name[sd]);
    if (!any)
        fputs(" unknown (a foot's force was not measured over the whole stride)", f);
    fputs(".</p>\n", f);
}

/* png: the GAIT_DEV_N_JOINTS joints' figures, the profiles, then the
 * kinetics' (n_png in all; n_prof profiles) */
static int write_html(FILE *f, const char *title, char **files, int n_files, char **bfiles,
                      int n_bfiles, const rp_session *s, const rp_session *b, const rp_dev *d,
                      const rp_own *o, const rp_kin *kn, const gait_dyn_compare_row *cmp,
                      size_t n_cmp, const rp_png *png, int n_png, int n_prof, const rp_fit *fit)
{
    char when[64];
    time_t now = time(NULL);
    struct tm tm;
    strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", gmtime_r(&now, &tm));
    fputs("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>", f);
    rp_html_text(f, title);
    fputs("</title>\n<style>\n"
          "body{font-family:sans-serif;max-width:1180px;margin:1em auto;color:#222}\n"
          "h1{font-size:1.5em}h2{font-size:1.15em;border-bottom:1px solid #bbb;margin-top:1.6em}\n"
          "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;"
          "padding:3px 8px;text-align:right}th{background:#f0f0f0}td:first-child,"
          "th:first-child{text-align:left}\n.l{color:#d62728}.r{color:#2ca02c}"
          ".note{color:#555;font-size:.9em}\nfigure{display:inline-block;margin:.4em;"
          "vertical-align:top;width:570px}figcaption{font-size:.8em;color:#555}\n"
          "</style></head><body>\n<h1>", f);
    rp_html_text(f, title);
    fprintf(f, "</h1>\n<p>Gait report by gaitid, %s. Session: %d trial%s", when, n_files,
            n_files == 1 ? "" : "s");
    for (int k = 0; k < n_files; k++) {
        fputs(k ? ", " : " (", f);
        rp_html_text(f, files[k]);
    }
    fprintf(f, "); %zu strides used (<span class=\"l\">left %zu</span>, <span class=\"r\">"
               "right %zu</span>), %zu refused by the plausibility gate, %zu trial%s "
               "unreadable.",
            s->n, s->n_side[0], s->n_side[1], s->n_refused, s->files_failed,
            s->files_failed == 1 ? "" : "s");
    if (b) {
        fprintf(f, " Baseline session: %d trial%s (", n_bfiles, n_bfiles == 1 ? "" : "s");
        for (int k = 0; k < n_bfiles; k++) {
            if (k)
                fputs(", ", f);
            rp_html_text(f, bfiles[k]);
        }
        fprintf(f, "), %zu strides (left %zu, right %zu).", b->n, b->n_side[0], b->n_side[1]);
    }
    fputs("</p>\n", f);
    if (s->ident.asked)
        html_ident(f, &s->ident);

    if (d->have) {
        fputs("<h2>Summary</h2>\n<p>", f);
        if (d->have_attr && d->attr.side >= 0)
            fprintf(f, "Largest deviation from the normative reference: <b>%s %s</b> "
                       "(mean z %.2f). ",
                    side_name[d->attr.side], gait_dev_joint_name(d->attr.joint),
                    d->attr.z[d->attr.side][d->attr.joint]);
        fprintf(f, "Sagittal profile score: left %.1f&deg;, right %.1f&deg;; sagittal "
                   "GDI-scale index: left %.1f, right %.1f (100 = the reference's mean, 10 "
                   "points = 1 SD).",
                d->overall[0], d->overall[1], d->gdi[0], d->gdi[1]);
        if (o->have)
            fprintf(f, " Against the baseline session: left %.1f&deg;, right %.1f&deg;.",
                    o->overall[0], o->overall[1]);
        fputs("</p>\n", f);
    } else if (o->have) {
        fprintf(f, "<h2>Summary</h2>\n<p>Profile score against the baseline session: left "
                   "%.1f&deg;, right %.1f&deg;.</p>\n",
                o->overall[0], o->overall[1]);
    }

    fputs("<h2>Spatiotemporal parameters</h2>\n<table><tr><th>parameter</th><th>unit</th>"
          "<th class=\"l\">left</th><th class=\"r\">right</th>",
          f);
    if (b)
        fputs("<th class=\"l\">left, baseline</th><th class=\"r\">right, baseline</th>", f);
    fputs("</tr>\n", f);
    for (size_t k = 0; k < N_ST; k++) {
        fprintf(f, "<tr><td>%s</td><td>%s</td>", st_rows[k].name, st_rows[k].unit);
        for (int sd = 0; sd < 2; sd++)
            rp_html_cell(f, st_value(s, sd, &st_rows[k]), st_rows[k].fmt);
        for (int sd = 0; b && sd < 2; sd++)
            rp_html_cell(f, st_value(b, sd, &st_rows[k]), st_rows[k].fmt);
        fputs("</tr>\n", f);
    }
    fputs("</table>\n", f);
    if (s->have_sts)
        fprintf(f, "<p class=\"note\">Symmetry index 100 (L &minus; R) / (&frac12; (L + R)) "
                   "(Robinson et al. 1987): step length %.1f %%, stance %.1f %%, stride time "
                   "%.1f %%. Speed over all strides %.2f m/s, cadence %.1f steps/min.</p>\n",
                s->sts.symmetry_step_length_pct, s->sts.symmetry_stance_pct,
                s->sts.symmetry_stride_time_pct, s->sts.speed_m_s, s->sts.cadence_steps_min);

    if (d->have || o->have) {
        fputs("<h2>Deviation per joint and side</h2>\n<table><tr><th>joint</th>", f);
        for (int sd = 0; d->have && sd < 2; sd++)
            fprintf(f, "<th class=\"%c\">%s GPS (deg)</th><th class=\"%c\">%s z</th>",
                    sd ? 'r' : 'l', side_name[sd], sd ? 'r' : 'l', side_name[sd]);
        for (int sd = 0; o->have && sd < 2; sd++)
            fprintf(f, "<th class=\"%c\">%s vs baseline (deg)</th>%s", sd ? 'r' : 'l',
                    side_name[sd],
                    d->have ? (sd ? "<th class=\"r\">right &Delta;z</th>"
                                  : "<th class=\"l\">left &Delta;z</th>")
                            : "");
        fputs("</tr>\n", f);
        for (int k = 0; k < 3; k++) {
            int j = scored_joint[k];
            fprintf(f, "<tr><td>%s</td>", gait_dev_joint_name(j));
            for (int sd = 0; d->have && sd < 2; sd++) {
                rp_html_cell(f, d->gps[sd][j], "%.1f");
                rp_html_cell(f, d->z[sd][j], "%.2f");
            }
            for (int sd = 0; o->have && sd < 2; sd++) {
                rp_html_cell(f, o->gps[sd][j], "%.1f");
                if (d->have)
                    rp_html_cell(f, o->dz[sd][j], "%+.2f");
            }
            fputs("</tr>\n", f);
        }
        fputs("<tr><td>overall</td>", f);
        for (int sd = 0; d->have && sd < 2; sd++) {
            rp_html_cell(f, d->overall[sd], "%.1f");
            rp_html_cell(f, NAN, "");
        }
        for (int sd = 0; o->have && sd < 2; sd++) {
            rp_html_cell(f, o->overall[sd], "%.1f");
            if (d->have)
                rp_html_cell(f, NAN, "");
        }
        fputs("</tr>\n", f);
        if (d->have && (isfinite(d->tilt_gps[0]) || isfinite(d->tilt_gps[1]))) {
            fputs("<tr><td>pelvic tilt (not in overall)</td>", f);
            for (int sd = 0; sd < 2; sd++) {
                rp_html_cell(f, d->tilt_gps[sd], "%.1f");
                rp_html_cell(f, d->tilt_z[sd], "%.2f");
            }
            for (int sd = 0; o->have && sd < 2; sd++) {
                rp_html_cell(f, NAN, "");
                rp_html_cell(f, NAN, "");
            }
            fputs("</tr>\n", f);
        }
        fputs("</table>\n<p class=\"note\">", f);
        if (d->have) {
            fputs("Against the normative reference ", f);
            rp_html_text(f, d->ref_name);
            fputs(": GPS is the RMS difference from its mean over the cycle (a sagittal gait "
                  "variable score, after Baker et al. 2009), z that score against the "
                  "reference's spread, each the mean over the side's strides. ",
                  f);
        }
        if (o->have)
            fputs("Against the baseline session: the RMS difference from the baseline's mean "
                  "curve of the same side, and the change of z. ",
                  f);
        fputs("These are sagittal indices: the clinical GPS and GDI use 3D variables.</p>\n", f);
        for (int q = GAIT_DEV_N_JOINTS; q < GAIT_DEV_N_JOINTS + n_prof && q < n_png; q++)
            figure(f, &png[q]);
    }

    fputs("<h2>Kinematics</h2>\n", f);
    for (int q = 0; q < GAIT_DEV_N_JOINTS && q < n_png; q++)
        figure(f, &png[q]);
    fputs("<p class=\"note\">Angles in the sagittal plane as gaitid's kinematics pipeline "
          "derives them from the joint centres (core/include/gait/kin.h). The first is the "
          "pelvic tilt where pelvis markers measure it (Plug-in Gait, OpenSim sets), else "
          "the trunk's lean, which is no pelvic measure and has no corridor; neither is "
          "scored. Normative data: Schwartz, "
          "Rozumalski, Trost 2008 (J Biomech 41:1639) when that table is the reference, "
          "else the lab's own healthy walkers (gait normative).",
          f);
    if (hip_pelvis(s))
        fputs(" Hip flexion is the thigh's against the pelvis, as Plug-in Gait defines "
              "it.", f);
    else
        fputs(" Without pelvis markers hip flexion is the thigh's against the trunk "
              "(pelvis to neck), which reads the pelvic tilt's difference from the trunk's "
              "lean higher than the clinical definition.", f);
    if (no_trunk(s))
        fputs(" This is a lower-body marker set (no trunk markers): the trunk's lean is "
              "unknown.", f);
    centres_note(f, s);
    fputs("</p>\n", f);
    static_table(f, s);
    if (kn->have) {
        kin_table(f, kn);
        if (n_cmp)
            kin_compare_table(f, cmp, n_cmp);
        for (int q = GAIT_DEV_N_JOINTS + n_prof; q < n_png; q++)
            figure(f, &png[q]);
    }
    rp_fit_html(f, fit);
    fputs("</body></html>\n", f);
    return ferror(f) ? -1 : 0;
}

static void json_num(double v, const char *fmt)
{
    gc_json_num(stdout, fmt, v);
}

static void json_joints(const double *v, const char *fmt)
{
    printf("{");
    for (int sd = 0; sd < 2; sd++) {
        printf("%s\"%s\":{", sd ? "," : "", side_name[sd]);
        for (int k = 0; k < 3; k++) {
            printf("%s\"%s\":", k ? "," : "", gait_dev_joint_name(scored_joint[k]));
            json_num(v[sd * GAIT_DEV_N_JOINTS + scored_joint[k]], fmt);
        }
        printf("}");
    }
    printf("}");
}

static void json_sides(const double v[2], const char *fmt)
{
    printf("{\"left\":");
    json_num(v[0], fmt);
    printf(",\"right\":");
    json_num(v[1], fmt);
    printf("}");
}

static void json_session(const rp_session *s)
{
    printf("{\"trials\":%d,\"trials_failed\":%zu,\"strides\":{\"left\":%zu,\"right\":%zu},"
           "\"refused\":%zu,\"spatiotemporal\":{",
           s->n_files, s->files_failed, s->n_side[0], s->n_side[1], s->n_refused);
    static const char *const key[N_ST] = { "stride_time_s", "cadence_steps_min", "speed_m_s",
                                           "stride_length_m", "step_length_m", "step_time_s",
                                           "stance_pct", "double_support_pct",
                                           "single_support_pct" };
    for (size_t k = 0; k < N_ST; k++) {
        double v[2] = { st_value(s, 0, &st_rows[k]), st_value(s, 1, &st_rows[k]) };
        printf("%s\"%s\":", k ? "," : "", key[k]);
        json_sides(v, "%.4f");
    }
    /* the first kinematic curve (pelvis_slot), and the mean pelvic tilt
     * over the cycle per side where it is measured */
    int ps = pelvis_slot(s);
    double tilt[2] = { NAN, NAN };
    for (int sd = 0; ps == 1 && sd < 2; sd++) {
        double sum = 0;
        int m = 0;
        for (int p = 0; p < GAIT_DEV_POINTS; p++)
            if (isfinite(s->mean[sd][GAIT_DEV_PELVIS][p])) {
                sum += s->mean[sd][GAIT_DEV_PELVIS][p];
                m++;
            }
        tilt[sd] = m ? sum / m : NAN;
    }
    printf("},\"hip_reference\":\"%s\",\"pelvis_curve\":\"%s\",\"pelvic_tilt_mean_deg\":",
           hip_pelvis(s) ? "pelvis" : "trunk",
           ps == 1 ? "pelvic_tilt" : ps == 0 ? "trunk_lean" : "mixed");
    json_sides(tilt, "%.2f");
    printf(",\"joint_centres\":");
    gc_centres_json(stdout, s->n_centres ? &s->centres : NULL, session_foot(s), s->centres_mixed);
    printf(",\"static_calibration\":");
    gc_static_json(stdout, s->stat);
    printf(",\"subject_file\":");
    gc_subject_json(stdout, s->stat);
    printf("}");
}

static void json_ident(const rp_ident *id)
{
    printf(",\"identification\":{\"domain\":%d,\"answered\":%s", id->domain,
           id->rc == 0 ? "true" : "false");
    if (id->rc == 0) {
        const gait_v1_IdentifyReply *r = &id->rep;
        const char *best = r->candidates._length ? r->candidates._buffer[0].subject_id : "";
        printf(",\"status\":\"%s\",\"reason\":", gc_status_name(r->status));
        gc_json_str(stdout, r->reason);
        printf(",\"decision\":\"%s\",\"subject\":", gc_decision_name(r->decision));
        gc_json_str(stdout, r->decision == gait_v1_DECISION_MATCH ? best : "");
        printf(",\"threshold\":%.4f,\"target_fmr\":%.5f,\"strides\":%u,\"candidates\":",
               (double)r->threshold, (double)r->target_fmr, id->n_sent);
        gc_print_candidates_json(stdout, &r->candidates);
    }
    printf("}");
}

static void json_out(const char *out, const rp_session *s, const rp_session *b, const rp_dev *d,
                     const rp_own *o, const rp_kin *k, const gait_dyn_compare_row *cmp,
                     size_t n_cmp, const rp_fit *fit)
{
    printf("{\"out\":");
    gc_json_str(stdout, out);
    printf(",\"session\":");
    json_session(s);
    if (s->ident.asked)
        json_ident(&s->ident);
    if (b) {
        printf(",\"baseline\":");
        json_session(b);
    }
    if (d->have) {
        printf(",\"deviation\":{\"reference\":");
        gc_json_str(stdout, d->ref_name);
        printf(",\"gps_deg\":");
        json_joints(&d->gps[0][0], "%.3f");
        printf(",\"z\":");
        json_joints(&d->z[0][0], "%.3f");
        printf(",\"gps_overall_deg\":");
        json_sides(d->overall, "%.3f");
        printf(",\"gdi\":");
        json_sides(d->gdi, "%.2f");
        printf(",\"attribution\":");
        if (d->have_attr && d->attr.side >= 0)
            printf("{\"side\":\"%s\",\"joint\":\"%s\"}", side_name[d->attr.side],
                   gait_dev_joint_name(d->attr.joint));
        else
            printf("null");
        /* the measured pelvic tilt's, apart (null when not measured) */
        printf(",\"pelvic_tilt\":{\"gps_deg\":");
        json_sides(d->tilt_gps, "%.3f");
        printf(",\"z\":");
        json_sides(d->tilt_z, "%.3f");
        printf("}}");
    }
    if (k->have) {
            printf(",\"kinetics\":{\"trials\":%zu,\"strides\":{\"left\":%zu,\"right\":%zu},"
               "\"strides_without_measured_forces\":%zu,\"body_mass_kg\":%.2f,"
               "\"mass_assumed\":%s,\"mass_source\":\"%s\",\"height_m\":%.3f",
               k->n_trials, k->n_side[0], k->n_side[1], k->n_estimated, k->mass_kg,
               k->mass_assumed ? "true" : "false", k->mass_source ? k->mass_source : "",
               k->height_m);
        for (int sd = 0; sd < 2; sd++) {
            printf(",\"%s\":{", side_name[sd]);
            for (int q = 0; q < GAIT_NORM_KJ; q++) {
                const struct {
                    const char *name;
                    double v;
                } f[] = { { "peak_max_nm_kg", k->peak_max[sd][q] },
                          { "peak_min_nm_kg", k->peak_min[sd][q] },
                          { "work_pos_j_kg", k->work_pos[sd][q] },
                          { "work_neg_j_kg", k->work_neg[sd][q] },
                          { "J2", k->J2[sd][q] },
                          { "J3", k->J3[sd][q] },
                          { "J4", k->J4[sd][q] } };
                printf("%s\"%s\":{", q ? "," : "", gait_dyn_joint_name(dyn_joint[q]));
                for (size_t t = 0; t < sizeof f / sizeof f[0]; t++) {
                    printf("%s\"%s\":", t ? "," : "", f[t].name);
                    json_num(f[t].v, "%.6f");
                }
                printf("}");
            }
            printf(",\"total_J3\":");
            json_num(k->tot_J3[sd], "%.6f");
            printf(",\"total_J4\":");
            json_num(k->tot_J4[sd], "%.6f");
            printf(",\"com_loss_lower_limit_j_kg\":");
            json_num(k->loss[sd], "%.4f");
            printf("}");
        }
        printf("}");
    }
    if (n_cmp) {
        printf(",\"kinetics_against_baseline\":[");
        for (size_t i = 0; i < n_cmp; i++) {
            printf("%s{\"name\":", i ? "," : "");
            gc_json_str(stdout, cmp[i].name);
            printf(",\"unit\":");
            gc_json_str(stdout, cmp[i].unit);
            printf(",\"baseline\":");
            json_num(cmp[i].mean[0], "%.6g");
            printf(",\"session\":");
            json_num(cmp[i].mean[1], "%.6g");
            printf(",\"n\":[%zu,%zu],\"diff\":", cmp[i].n[0], cmp[i].n[1]);
            json_num(cmp[i].diff, "%.6g");
            printf(",\"welch_t\":");
            json_num(cmp[i].welch_t, "%.4g");
            printf("}");
        }
        printf("]");
    }
    if (o->have) {
        printf(",\"own_baseline\":{\"gps_deg\":");
        json_joints(&o->gps[0][0], "%.3f");
        printf(",\"dz\":");
        json_joints(&o->dz[0][0], "%.3f");
        printf(",\"gps_overall_deg\":");
        json_sides(o->overall, "%.3f");
        printf("}");
    }
    rp_fit_json(stdout, fit);
    printf("}\n");
}

/* ------------------------------------------------------------ main */

int gait_cmd_report(int argc, char **argv)
{
    const char *out = "gait-report.html", *normative = NULL, *speed = "Free", *title = NULL;
    dy_opts dyo;
    dy_opts_default(&dyo);
    int json = 0, quiet = 0, n_files = 0, n_bfiles = 0, identify = 0, do_fit = 0;
    gc_static st, bst;
    memset(&st, 0, sizeof st);
    memset(&bst, 0, sizeof bst);
    gc_opts go; /* --identify: DDS domain and timeout */
    gc_opts_default(&go);
    long top_k = 0;
    gc_identify_args ia = { "", 0, 0, 0 };
    char **files = calloc((size_t)argc + 1, sizeof *files);
    char **bfiles = calloc((size_t)argc + 1, sizeof *bfiles);
    if (!files || !bfiles) {
        free(files);
        free(bfiles);
        fprintf(stderr, "gait report: out of memory\n");
        return GAIT_EXIT_FAIL;
    }
    int rc = GAIT_EXIT_OK;
    for (int i = 1; i < argc && rc == GAIT_EXIT_OK; i++) {
        const char *a = argv[i];
        int has_val = i + 1 < argc, kr;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            free(files);
            free(bfiles);
            return GAIT_EXIT_OK;
        } else if (!strcmp(a, "--out") && has_val) {
            out = argv[++i];
        } else if (!strcmp(a, "--normative") && has_val) {
            normative = argv[++i];
        } else if (!strcmp(a, "--speed") && has_val) {
            speed = argv[++i];
        } else if (!strcmp(a, "--title") && has_val) {
            title = argv[++i];
        } else if (!strcmp(a, "--baseline") && has_val) {
            bfiles[n_bfiles++] = argv[++i];
        } else if (!strcmp(a, "--forces") && has_val) {
            dyo.forces = argv[++i];
        } else if ((!strcmp(a, "--body-mass") || !strcmp(a, "--height")) && has_val) {
            double v;
            if (gc_parse_double(argv[++i], !strcmp(a, "--height") ? 0.5 : 10,
                                !strcmp(a, "--height") ? 2.5 : 400, &v, a, "report"))
                rc = GAIT_EXIT_USAGE;
            else if (!strcmp(a, "--height"))
                dyo.height = v;
            else
                dyo.mass = v;
        } else if (!strcmp(a, "--segment") && has_val) {
            if (dy_segment_option("report", argv[++i], dyo.over, &dyo.n_over))
                rc = GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--json")) {
            json = 1;
        } else if (!strcmp(a, "--quiet")) {
            quiet = 1;
        } else if (!strcmp(a, "--identify")) {
            identify = 1;
        } else if (!strcmp(a, "--fit")) {
            do_fit = 1;
        } else if (!strcmp(a, "--subject") && has_val) {
            ia.claimed = argv[++i];
            if (!gait_proto_id_valid(ia.claimed)) {
                fprintf(stderr, "gait report: invalid subject id: %s\n", ia.claimed);
                rc = GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--top") && has_val) {
            if (gc_parse_long(argv[++i], 1, gait_v1_TOPK_MAX, &top_k, "--top", "report"))
                rc = GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--domain") || !strcmp(a, "--timeout")) {
            if (gc_parse_common(&go, argc, argv, &i, "report") != 1)
                rc = GAIT_EXIT_USAGE;
        } else if ((kr = gc_kin_option("report", argc, argv, &i, &dyo.kin)) != 0 ||
                   (kr = gc_static_option("report", argc, argv, &i, "--static", &st)) != 0 ||
                   (kr = gc_static_option("report", argc, argv, &i, "--baseline-static", &bst)) != 0) {
            if (kr < 0)
                rc = GAIT_EXIT_USAGE;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "gait report: unknown option or missing value: %s\n", a);
            rc = GAIT_EXIT_USAGE;
        } else {
            files[n_files++] = argv[i];
        }
    }
    if (rc == GAIT_EXIT_OK && (!out || !*out)) {
        fprintf(stderr, "gait report: --out needs a file name\n");
        rc = GAIT_EXIT_USAGE;
    }
    /* a session folder stands for its walks, calibrated on its static
     * trial unless one is named (a Nexus session: walks and a static) */
    {
        char **sv = NULL, **bv = NULL;
        int ns = 0, nb = 0, dir_s = 0, dir_b = 0;
        if (rc == GAIT_EXIT_OK &&
            (gc_session_files("report", files, n_files, MAX_FILES, &sv, &ns, &dir_s) != 0 ||
             gc_session_files("report", bfiles, n_bfiles, MAX_FILES, &bv, &nb, &dir_b) != 0)) {
            gc_session_free(sv, ns);
            rc = GAIT_EXIT_FAIL;
        }
        free(files);
        free(bfiles);
        if (rc != GAIT_EXIT_OK)
            return rc;
        files = sv;
        n_files = ns;
        bfiles = bv;
        n_bfiles = nb;
        if (dir_s && !st.path)
            st.path = "auto";
        if (dir_b && !bst.path)
            bst.path = "auto";
    }
    if (rc == GAIT_EXIT_OK && (!n_files || !*out || !*speed)) {
        usage(stderr);
        rc = GAIT_EXIT_USAGE;
    }
    if (rc == GAIT_EXIT_OK && bst.path && !n_bfiles) {
        fprintf(stderr, "gait report: --baseline-static goes with --baseline trials\n");
        rc = GAIT_EXIT_USAGE;
    }
    if (rc == GAIT_EXIT_OK && dyo.forces && n_files != 1) {
        fprintf(stderr, "gait report: --forces goes with one trial (the one it was recorded "
                        "with)\n");
        rc = GAIT_EXIT_USAGE;
    }
    if (rc == GAIT_EXIT_OK && (n_files > MAX_FILES || n_bfiles > MAX_FILES)) {
        fprintf(stderr, "gait report: at most %d trials per session\n", MAX_FILES);
        rc = GAIT_EXIT_USAGE;
    }
    /* every file named must be there (4) and be a file (1), before any
     * work: a report without one of its trials, its forces or its
     * reference is not the one asked for */
    if (rc == GAIT_EXIT_OK)
        rc = gc_input_files("report", files, n_files, NULL);
    if (rc == GAIT_EXIT_OK)
        rc = gc_input_files("report", bfiles, n_bfiles, "--baseline");
    if (rc == GAIT_EXIT_OK && dyo.forces)
        rc = gc_input_file("report", dyo.forces, "--forces");
    if (rc == GAIT_EXIT_OK && normative)
        rc = gc_input_file("report", normative, "--normative");
    if (rc != GAIT_EXIT_OK) {
        gc_session_free(files, n_files);
        gc_session_free(bfiles, n_bfiles);
        return rc;
    }

    rp_session *s = calloc(1, sizeof *s), *b = n_bfiles ? calloc(1, sizeof *b) : NULL;
    rp_dev *d = calloc(1, sizeof *d), *db = calloc(1, sizeof *db);
    rp_own *o = calloc(1, sizeof *o);
    rp_fit *fit = calloc(1, sizeof *fit);
    rp_kin *k = calloc(1, sizeof *k), *kb = calloc(1, sizeof *kb);
    rp_kin_acc *ka = calloc(1, sizeof *ka), *kba = calloc(1, sizeof *kba);
    gait_dyn_compare_row *cmp = NULL;
    size_t n_cmp = 0;
    rp_png png[GAIT_DEV_N_JOINTS + 2 + 2 * GAIT_NORM_KJ];
    memset(png, 0, sizeof png);
    int n_png = 0;
    char *tmp = NULL;
    FILE *f = NULL;
    if (!s || (n_bfiles && !b) || !d || !db || !o || !fit || !k || !kb || !ka || !kba) {
        fprintf(stderr, "gait report: out of memory\n");
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    /* the baseline's kinetics only beside the session's; its forces are
     * its own trials' (--forces is the session's) */
    dy_opts bo = dyo;
    bo.forces = NULL;
    /* each session with its own standing trial */
    if ((rc = gc_static_apply("report", &st, &dyo.kin, files[0])) != 0 ||
        (rc = gc_static_apply("report", &bst, &bo.kin, n_bfiles ? bfiles[0] : NULL)) != 0)
        goto done;
    dyo.file_mass = gc_subject_mass(&st);
    dyo.file_height = gc_subject_height(&st);
    bo.file_mass = gc_subject_mass(&bst);
    bo.file_height = gc_subject_height(&bst);
    s->stat = &st;
    if (b)
        b->stat = &bst;
    int sl = session_load(s, files, n_files, "session", k, ka, &dyo);
    if (sl) {
        if (sl == -1)
            fprintf(stderr, "gait report: out of memory\n");
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    kin_finish(k, ka);
    if (b && session_load(b, bfiles, n_bfiles, "baseline", k->have ? kb : NULL, kba, &bo)) {
        fprintf(stderr, "gait report: out of memory\n");
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    if (b && k->have)
        kin_finish(kb, kba);
    if (!s->n) {
        fprintf(stderr, "gait report: no usable stride in the session's %d trial%s\n", n_files,
                n_files == 1 ? "" : "s");
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    if (b && !b->n) {
        fprintf(stderr, "gait report: no usable stride in the baseline's %d trial%s\n",
                n_bfiles, n_bfiles == 1 ? "" : "s");
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    session_stats(s);
    if (b)
        session_stats(b);
    /* who walks, by gaitd's gallery: a report without an answer is still
     * written (and says so), and the exit code tells */
    int ident_rc = 0;
    if (identify) {
        ia.top_k = (uint32_t)top_k;
        ia.height_m = isfinite(dyo.height) ? dyo.height : 0;
        ia.body_mass_kg = isfinite(dyo.mass) ? dyo.mass : 0;
        s->ident.asked = 1;
        ident_rc = ident_run(s, &go, &ia);
    }
    /* --fit: the session's strides as one walk (the body mass the kinetics
     * took when they ran) */
    fit->asked = do_fit;
    if (do_fit && rp_fit_compute(fit, s->st, s->n, &dyo, s->file_mass_kg, k->have ? k->mass_kg : NAN,
                                 k->have ? k->mass_source : NULL)) {
        fprintf(stderr, "gait report: out of memory\n");
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    if (do_fit && fit->rc)
        fprintf(stderr, "gait report: the body model fit: %s (the report says so)\n", fit->why);
    if (normative && (deviation_compute(d, s, normative, speed) ||
                      (b && deviation_compute(db, b, normative, speed)))) {
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    if (b && own_compute(o, s, b)) {
        fprintf(stderr, "gait report: out of memory\n");
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    if (k->have && b) {
        if (kb->have && (cmp = calloc(GAIT_DYN_COMPARE_MAX_ROWS, sizeof *cmp)) != NULL) {
            gait_error ec;
            if (gait_dyn_compare(kb->kept, kb->n_kept, k->kept, k->n_kept, cmp,
                                 GAIT_DYN_COMPARE_MAX_ROWS, &n_cmp, &ec)) {
                fprintf(stderr, "gait report: kinetics against the baseline: %s\n", ec.msg);
                n_cmp = 0;
            }
        }
    }
    if (k->have && normative) {
        gait_error ek;
        gait_error_clear(&ek);
        if (gait_normative_load_schwartz_kinetics(normative, speed, &k->norm, &ek))
            fprintf(stderr, "gait report: normative kinetics: %s (no corridors)\n", ek.msg);
    }
    gait_error err;
    gait_error_clear(&err);
    for (int j = 0; j < GAIT_DEV_N_JOINTS && rc == GAIT_EXIT_OK; j++)
        if (plot_joint(s, b, d, j, &png[n_png++], &err))
            rc = GAIT_EXIT_FAIL;
    if (rc == GAIT_EXIT_OK && d->have && plot_map(&d->gps[0][0], d->overall, "normative reference",
                                                  &png[n_png++], &err))
        rc = GAIT_EXIT_FAIL;
    if (rc == GAIT_EXIT_OK && o->have &&
        plot_map(&o->gps[0][0], o->overall, "baseline session", &png[n_png++], &err))
        rc = GAIT_EXIT_FAIL;
    int n_prof = n_png - GAIT_DEV_N_JOINTS;
    for (int q = 0; k->have && q < 2 * GAIT_NORM_KJ && rc == GAIT_EXIT_OK; q++)
        if (plot_kinetic(k, kb, q % GAIT_NORM_KJ, q / GAIT_NORM_KJ, &png[n_png++], &err))
            rc = GAIT_EXIT_FAIL;
    if (rc != GAIT_EXIT_OK) {
        fprintf(stderr, "gait report: %s\n", err.msg);
        goto done;
    }
    /* written beside the target and renamed: a full disk leaves no
     * half-written report under the name */
    size_t tl = strlen(out) + 8;
    if (!(tmp = malloc(tl))) {
        fprintf(stderr, "gait report: out of memory\n");
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    snprintf(tmp, tl, "%s.tmp", out);
    int to_dev = !strncmp(out, "/dev/", 5);
    if (!(f = fopen(to_dev ? out : tmp, "w"))) {
        fprintf(stderr, "gait report: %s: %s\n", out, strerror(errno));
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    const char *base = strrchr(files[0], '/');
    char deftitle[600];
    snprintf(deftitle, sizeof deftitle, "Gait report: %s", base ? base + 1 : files[0]);
    int wr = write_html(f, title ? title : deftitle, files, n_files, bfiles, n_bfiles, s, b, d,
                        o, k, cmp, n_cmp, png, n_png, n_prof, fit);
    int cl = fclose(f);
    f = NULL;
    if (wr || cl) {
        fprintf(stderr, "gait report: %s: write failed (%s)\n", out, strerror(errno));
        if (!to_dev)
            remove(tmp);
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    if (!to_dev && rename(tmp, out)) {
        fprintf(stderr, "gait report: %s: %s\n", out, strerror(errno));
        remove(tmp);
        rc = GAIT_EXIT_FAIL;
        goto done;
    }
    if (json)
        json_out(out, s, b, d, o, k, cmp, n_cmp, fit);
    else if (!quiet)
        printf("%s: %zu strides (left %zu, right %zu)%s%s\n", out, s->n, s->n_side[0],
               s->n_side[1], d->have ? ", deviation from the normative reference" : "",
               o->have ? ", against the baseline session" : "");
    if (fflush(stdout) || ferror(stdout)) {
        fprintf(stderr, "gait report: writing the output failed\n");
        rc = GAIT_EXIT_FAIL;
    }
    if (rc == GAIT_EXIT_OK)
        rc = ident_rc;
done:
    if (f)
        fclose(f);
    free(tmp);
    for (int q = 0; q < n_png; q++)
        free(png[q].buf);
    session_free(s);
    session_free(b);
    dev_free(d);
    dev_free(db);
    free(o);
    free(fit);
    kin_free(k);
    kin_free(kb);
    free(ka);
    free(kba);
    free(cmp);
    gc_session_free(files, n_files);
    gc_session_free(bfiles, n_bfiles);
    return rc;
}
