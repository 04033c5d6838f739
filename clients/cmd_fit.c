/* gait fit: the subject-specific body model fitted to every stride of a
 * recording by MPC-driven simulation (core gait/fit.h, what gaitd's
 * refinement runs live): per stride the outcome, the residual, each
 * parameter with its uncertainty, the masses and the step times, on the
 * 5- or 7-link model and with a prosthesis' segments when given. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gait/error.h"
#include "gait/fit.h"
#include "gait/kin.h"
#include "gait/trial.h"
#include "commands.h"
#include "ddsclient.h" /* gc_json_num, gc_json_str, gc_trial_read */
#include "dynsession.h" /* dy_segment_option: --segment as gait invdyn's */
#include "kinopts.h"

#define FIT_MAX_STRIDES 64

/* this process' CPU seconds: the fit's cost, not the machine's load */
static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gait fit FILE [--model 5|7] [--body-mass KG]\n"
            "                [--segment SIDE,LINK,MASS,COM,INERTIA]... [--max-strides N]\n"
            "                [--control-hz HZ] [--fine-control K] [--keyframes N]\n"
            "                [--stance-knee ballistic|held] [--walk]\n"
            "                [joint centre options] [--json]\n"
            "\n"
            "Fits the body model to each stride of FILE by simulating its two\n"
            "single-support steps (the ballistic reference tracked by the MPC on the\n"
            "nonlinear model) and minimising the difference to the observed segment\n"
            "angles and joint paths (Levenberg-Marquardt, priors from the segment\n"
            "tables): the mass scales of thigh, shank and foot, how the walker trades\n"
            "tracking against effort, the planned step times and end poses, each with\n"
            "its 1-sigma uncertainty. What gaitd's refinement runs on a live stride.\n"
            "The MPC runs at 50 Hz; a stride that diverges there at every planned step\n"
            "time is simulated at 5 x 50 = 250 Hz (said; JSON control_hz, flag\n"
            "fine_control), compared at the same 50 Hz samples.\n"
            "  --model 5|7      the body model (default 7; 5: no feet, the foot mass in\n"
            "                   the shank's)\n"
            "  --body-mass KG   body mass, a prosthesis included (default: the subject\n"
            "                   file's, else the C3D's, else 70 kg, said to be assumed)\n"
            "  --segment S,L,M,C,I  a prosthetic link held in the fit, as gait invdyn's\n"
            "                   (side l|r, link thigh|shank|foot, mass kg (0..50), centre\n"
            "                   of mass from the proximal joint as a fraction (0..1),\n"
            "                   inertia kg m^2 (0..10); each link once); the links of one side\n"
            "  --max-strides N  fit the first N strides (default all, at most %d)\n"
            "  --control-hz HZ  the MPC's rate and the samples compared (default 50,\n"
            "                   10..500)\n"
            "  --fine-control K the rate of a stride that diverges at every step time:\n"
            "                   K x HZ, at most 500 Hz (default 5; 1: none)\n"
            "  --keyframes N    observed poses inside each step the reference passes\n"
            "                   (0..3, default 2; 0: one ballistic arc, the paper's)\n"
            "  --stance-knee HOW  ballistic (default, the paper's reduction: the stance\n"
            "                   knee a mode of the reference) or held (its flexion blends\n"
            "                   between the keyframes, the stance leg one rigid link in\n"
            "                   each piece: lower residuals, fewer strides at the fine\n"
            "                   rate; JSON stance_knee)\n"
            "  --walk           also fit the strides together, as one walk (the first %d\n"
            "                   that load): the body's mass scales and tracking/effort\n"
            "                   shared, each stride's step times and poses its own; the\n"
            "                   shared parameters with their joint uncertainty beside the\n"
            "                   strides' own estimates combined (JSON walk)\n",
            FIT_MAX_STRIDES, GAIT_FIT_WALK_MAX);
    fputs(GC_KIN_OPTIONS_SHORT, f);
    fprintf(f, "  --json           one JSON object on stdout\n"
               "exit codes: 0 at least one stride fitted, 1 none (or a file that cannot be read:\n"
               "empty, truncated, a folder), 2 usage, 4 a file named does not exist\n");
}

static const char *const flag_names[] = { "symmetry", "no_trunk", "no_feet", "default_events",
                                          "ref_velocity", "prosthesis", "5_link", "fine_control",
                                          "treadmill" };

static void json_flags(FILE *f, unsigned flags)
{
    fputc('[', f);
    int first = 1;
    for (size_t b = 0; b < sizeof flag_names / sizeof flag_names[0]; b++)
        if (flags & (1u << b)) {
            fprintf(f, "%s\"%s\"", first ? "" : ",", flag_names[b]);
            first = 0;
        }
    fputc(']', f);
}

static void jnum(FILE *f, const char *name, double v, int comma)
{
    fprintf(f, "\"%s\":", name);
    gc_json_num(f, "%.6g", v);
    if (comma)
        fputc(',', f);
}

/* "name":{"trunk":v[0],"thigh":v[1],"shank":v[2],"foot":v[3]} */
static void json_segments(FILE *f, const char *name, const double *v)
{
    fprintf(f, "\"%s\":{", name);
    jnum(f, "trunk", v[0], 1);
    jnum(f, "thigh", v[1], 1);
    jnum(f, "shank", v[2], 1);
    jnum(f, "foot", v[3], 0);
    fputc('}', f);
}

typedef struct fitted {
    int rc;                   /* of update / solve */
    char why[GAIT_ERROR_MSG_MAX];
    gait_fit_result r;
    double cpu_ms;
    const gait_stride *st;
} fitted;

static int usable(const fitted *x)
{
    return x->rc == 0 && (x->r.status == GAIT_FIT_CONVERGED || x->r.status == GAIT_FIT_MAX_ITER);
}

/* the walk's fit (gait_fit_walk): which strides (idx, 0-based, of x) */
typedef struct walked {
    int done;
    size_t n, idx[GAIT_FIT_WALK_MAX];
    gait_fit_walk_result r;
    double cpu_ms;
} walked;

static void print_walk_json(FILE *f, const walked *w)
{
    const gait_fit_walk_result *r = &w->r;
    fprintf(f, ",\"walk\":{\"status\":\"%s\",\"n_strides\":%zu,\"n_used\":%zu,\"iterations\":%d,",
            gait_fit_status_name(r->status), r->n_strides, r->n_used, r->iterations);
    fprintf(f, "\"simulated_steps\":%zu,\"start\":\"%s\",", r->n_sims,
            r->start == GAIT_FIT_WALK_START_STRIDE    ? "stride"
            : r->start == GAIT_FIT_WALK_START_REDUCED ? "reduced"
                                                      : "combined");
    if (r->start == GAIT_FIT_WALK_START_STRIDE && r->start_stride >= 0 && (size_t)r->start_stride < w->n)
        fprintf(f, "\"start_stride\":%zu,", w->idx[r->start_stride] + 1);
    jnum(f, "cpu_ms", w->cpu_ms, 1);
    jnum(f, "rms_angle_deg", r->rms_angle_deg, 1);
    jnum(f, "rms_pos_cm", r->rms_pos_cm, 1);
    jnum(f, "rms_angle_deg_start", r->rms_angle_deg_init, 1);
    jnum(f, "rms_pos_cm_start", r->rms_pos_cm_init, 1);
    jnum(f, "cost", r->cost, 1);
    jnum(f, "tau", r->tau, 1);
    fprintf(f, "\"params\":{");
    for (size_t p = 0; p < GAIT_FIT_N_SHARED; p++) {
        fprintf(f, "%s\"%s\":{", p ? "," : "", gait_fit_param_name(p));
        jnum(f, "value", r->fitted[p] ? r->theta[p] : NAN, 1);
        jnum(f, "sigma", r->sigma[p], 1);
        jnum(f, "separate", r->fitted[p] ? r->theta_separate[p] : NAN, 1);
        jnum(f, "separate_sigma", r->sigma_separate[p], 1);
        fprintf(f, "\"at_bound\":%s}", r->at_bound[p] ? "true" : "false");
    }
    fprintf(f, "},");
    json_segments(f, "masses_kg", r->seg_mass_kg);
    fprintf(f, ",\"strides\":[");
    for (size_t k = 0; k < w->n; k++) {
        const gait_fit_result *s = &r->stride[k];
        fprintf(f, "%s{\"stride\":%zu,\"used\":%s,", k ? "," : "", w->idx[k] + 1, r->used[k] ? "true" : "false");
        jnum(f, "rms_angle_deg", r->used[k] ? s->rms_angle_deg : NAN, 1);
        jnum(f, "rms_pos_cm", r->used[k] ? s->rms_pos_cm : NAN, 1);
        fprintf(f, "\"step_time_s\":[");
        gc_json_num(f, "%.6g", r->used[k] ? s->step_time_s[0] : NAN);
        fputc(',', f);
        gc_json_num(f, "%.6g", r->used[k] ? s->step_time_s[1] : NAN);
        fprintf(f, "]}");
    }
    fprintf(f, "]}");
}

static void print_walk_text(const walked *w)
{
    const gait_fit_walk_result *r = &w->r;
    printf("walk: %zu strides fitted together (%zu used), %s, %d iterations, %.0f ms CPU; angles %.2f deg "
           "RMS (the strides' own fits combined: %.2f), paths %.2f cm (%.2f)\n",
           r->n_strides, r->n_used, gait_fit_status_name(r->status), r->iterations, w->cpu_ms,
           r->rms_angle_deg, r->rms_angle_deg_init, r->rms_pos_cm, r->rms_pos_cm_init);
    if (r->status == GAIT_FIT_SIM_FAILED || r->status == GAIT_FIT_CANCELLED)
        return;
    for (size_t p = 0; p < GAIT_FIT_N_SHARED; p++) {
        if (!r->fitted[p])
            continue;
        printf("   %s %.3f+-%.3f%s (the strides' own, combined: %.3f+-%.3f)\n", gait_fit_param_name(p),
               r->theta[p], r->sigma[p], r->at_bound[p] ? " (bound)" : "", r->theta_separate[p],
               r->sigma_separate[p]);
    }
    printf("   masses: trunk %.1f, thigh %.2f, shank %.2f, foot %.2f kg\n", r->seg_mass_kg[0],
           r->seg_mass_kg[1], r->seg_mass_kg[2], r->seg_mass_kg[3]);
}

static void print_json(const char *path, const gait_fit_body *b, double mass, const char *mass_src,
                       const gc_static *cal, int knee_held, const fitted *x, size_t n, size_t n_all,
                       const walked *w)
{
    FILE *f = stdout;
    fprintf(f, "{\"file\":");
    gc_json_str(f, path);
    fprintf(f, ",\"model\":\"%d-link\",\"body_mass_kg\":%.6g,\"mass_source\":\"%s\",\"prosthesis\":%s,"
               "\"stance_knee\":\"%s\",\"static_calibration\":",
            b->variant, mass, mass_src, b->prosthetic_mask ? "true" : "false", knee_held ? "held" : "ballistic");
    gc_static_json(f, cal);
    fputs(",\"subject_file\":", f);
    gc_subject_json(f, cal);
    fputc(',', f);
    size_t ok = 0;
    for (size_t i = 0; i < n; i++)
        ok += usable(&x[i]);
    fprintf(f, "\"n_strides\":%zu,\"n_fitted\":%zu,\"strides\":[", n_all, ok);
    for (size_t i = 0; i < n; i++) {
        const gait_fit_result *r = &x[i].r;
        const gait_stride *st = x[i].st;
        fprintf(f, "%s{\"stride\":%zu,\"side\":\"%s\",", i ? "," : "", i + 1,
                st->side == GAIT_SIDE_LEFT ? "left" : "right");
        jnum(f, "t0", st->start_time_s, 1);
        jnum(f, "t1", st->end_time_s, 1);
        if (x[i].rc) {
            fprintf(f, "\"status\":\"not usable\",\"reason\":");
            gc_json_str(f, x[i].why);
            fputc('}', f);
            continue;
        }
        fprintf(f, "\"status\":\"%s\",\"flags\":", gait_fit_status_name(r->status));
        json_flags(f, r->flags);
        fprintf(f, ",\"iterations\":%d,\"simulated_steps\":%zu,\"failed_steps\":%zu,", r->iterations, r->n_sims,
                r->n_sim_failed);
        jnum(f, "cpu_ms", x[i].cpu_ms, 1);
        jnum(f, "control_hz", r->control_hz, 1);
        /* the frame its paths were compared in: the belt's on a treadmill */
        jnum(f, "belt_speed_m_s", (r->flags & GAIT_FIT_FLAG_TREADMILL) ? st->st.belt_speed_m_s : 0.0, 1);
        jnum(f, "rms_angle_deg", r->rms_angle_deg, 1);
        jnum(f, "rms_pos_cm", r->rms_pos_cm, 1);
        jnum(f, "rms_angle_deg_start", r->rms_angle_deg_init, 1);
        jnum(f, "rms_pos_cm_start", r->rms_pos_cm_init, 1);
        jnum(f, "cost", r->cost, 1);
        /* the residuals' serial correlation the sigmas include */
        jnum(f, "tau", r->tau, 1);
        /* trunk, then per step's stance (1) and swing (2) leg */
        static const char *const ang[7] = { "trunk", "thigh_stance", "thigh_swing", "shank_stance",
                                            "shank_swing", "foot_stance", "foot_swing" };
        fprintf(f, "\"rms_by_angle_deg\":{");
        for (int q = 0; q < 7; q++)
            jnum(f, ang[q], r->rms_by_angle_deg[q], q < 6);
        fprintf(f, "},\"params\":{");
        for (size_t p = 0; p < GAIT_FIT_N_PARAMS; p++) {
            fprintf(f, "%s\"%s\":{", p ? "," : "", gait_fit_param_name(p));
            jnum(f, "value", r->fitted[p] ? r->theta[p] : NAN, 1);
            jnum(f, "sigma", r->sigma[p], 1);
            fprintf(f, "\"at_bound\":%s}", r->at_bound[p] ? "true" : "false");
        }
        fprintf(f, "},");
        json_segments(f, "masses_kg", r->seg_mass_kg);
        fputc(',', f);
        json_segments(f, "lengths_m", r->lengths_m);
        fprintf(f, ",\"step_time_s\":[");
        gc_json_num(f, "%.6g", r->step_time_s[0]);
        fputc(',', f);
        gc_json_num(f, "%.6g", r->step_time_s[1]);
        fprintf(f, "],\"step_time_obs_s\":[");
        gc_json_num(f, "%.6g", r->step_time_obs_s[0]);
        fputc(',', f);
        gc_json_num(f, "%.6g", r->step_time_obs_s[1]);
        fprintf(f, "]}");
    }
    fprintf(f, "]");
    if (w->done)
        print_walk_json(f, w);
    fprintf(f, "}\n");
}

static void print_text(const char *path, const gait_fit_body *b, double mass, const char *mass_src,
                       const gc_static *cal, int knee_held, const fitted *x, size_t n, size_t n_all,
                       double base_hz, const walked *w)
{
    printf("%s: %zu strides, %d-link model, body mass %.1f kg (%s)%s%s\n", path, n_all, b->variant, mass,
           mass_src, b->prosthetic_mask ? ", prosthetic segments held" : "",
           knee_held ? ", stance knee held in the reference" : "");
    gc_static_line(stdout, cal);
    gc_subject_line(stdout, cal);
    size_t ok = 0;
    for (size_t i = 0; i < n; i++) {
        const gait_fit_result *r = &x[i].r;
        const gait_stride *st = x[i].st;
        printf("stride %zu (%s) %.3f-%.3f s: ", i + 1, st->side == GAIT_SIDE_LEFT ? "left" : "right",
               st->start_time_s, st->end_time_s);
        if (x[i].rc) {
            printf("not usable: %s\n", x[i].why);
            continue;
        }
        ok += usable(&x[i]);
        char cpu[48];
        if (isfinite(x[i].cpu_ms))
            snprintf(cpu, sizeof cpu, "%.0f ms CPU", x[i].cpu_ms);
        else
            snprintf(cpu, sizeof cpu, "fitted in the walk's first step");
        printf("%s, %d iterations, %s; angles %.2f deg RMS (start %.2f), paths %.2f cm (start %.2f)\n",
               gait_fit_status_name(r->status), r->iterations, cpu, r->rms_angle_deg,
               r->rms_angle_deg_init, r->rms_pos_cm, r->rms_pos_cm_init);
        if (r->flags & GAIT_FIT_FLAG_FINE_CONTROL)
            printf("   diverged at every planned step time at %.0f Hz: simulated at %.0f Hz\n",
                   base_hz, r->control_hz);
        if (r->status == GAIT_FIT_SIM_FAILED)
            continue;
        printf("  ");
        for (size_t p = 0; p <= GAIT_FIT_P_STEP_TIME_B; p++) {
            if (!r->fitted[p])
                continue;
            printf(" %s %.3f+-%.3f%s", gait_fit_param_name(p), r->theta[p], r->sigma[p],
                   r->at_bound[p] ? " (bound)" : "");
        }
        printf("\n   masses: trunk %.1f, thigh %.2f, shank %.2f, foot %.2f kg; step times %.3f/%.3f s "
               "(observed %.3f/%.3f)\n",
               r->seg_mass_kg[0], r->seg_mass_kg[1], r->seg_mass_kg[2], r->seg_mass_kg[3], r->step_time_s[0],
               r->step_time_s[1], r->step_time_obs_s[0], r->step_time_obs_s[1]);
    }
    printf("%zu of %zu strides fitted\n", ok, n);
    if (w->done)
        print_walk_text(w);
}

int gait_cmd_fit(int argc, char **argv)
{
    const char *cmd = "fit", *path = NULL;
    int json = 0, walk = 0, rc = GAIT_EXIT_USAGE;
    long max_strides = FIT_MAX_STRIDES, fine = 5, keyframes = 2;
    int knee_held = 0;
    double control_hz = 50.0;
    double mass = NAN;
    gait_fit_body body;
    gait_fit_body_default(&body);
    gait_kin_options ko;
    gait_kin_options_default(&ko);
    gc_static kst;
    memset(&kst, 0, sizeof kst);
    dy_override over[DY_MAX_OVERRIDES];
    size_t n_over = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc, kr;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            usage(stdout);
            return GAIT_EXIT_OK;
        } else if (!strcmp(a, "--json")) {
            json = 1;
        } else if (!strcmp(a, "--walk")) {
            walk = 1;
        } else if (!strcmp(a, "--model") && has) {
            const char *v = argv[++i];
            if (strcmp(v, "5") && strcmp(v, "7")) {
                fprintf(stderr, "gait fit: --model 5 or 7, not '%s' (a 9-link prosthetic foot and toes: "
                                "give them as one foot)\n", v);
                return GAIT_EXIT_USAGE;
            }
            body.variant = atoi(v);
        } else if (!strcmp(a, "--body-mass") && has) {
            if (gc_parse_double(argv[++i], 10.0, 400.0, &mass, "--body-mass", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--max-strides") && has) {
            if (gc_parse_long(argv[++i], 1, FIT_MAX_STRIDES, &max_strides, "--max-strides", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--control-hz") && has) {
            if (gc_parse_double(argv[++i], 10.0, 500.0, &control_hz, "--control-hz", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--keyframes") && has) {
            if (gc_parse_long(argv[++i], 0, 3, &keyframes, "--keyframes", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--stance-knee") && has) {
            static const char *const how[2] = { "ballistic", "held" };
            if (gc_parse_choice(argv[++i], how, 2, &knee_held, "--stance-knee", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--fine-control") && has) {
            if (gc_parse_long(argv[++i], 1, 10, &fine, "--fine-control", cmd))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--segment") && has) {
            /* gait invdyn's parser and rules, then the fit's own: one side */
            if (dy_segment_option(cmd, argv[++i], over, &n_over))
                return GAIT_EXIT_USAGE;
            const dy_override ov = over[n_over - 1];
            int side = ov.side ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
            if (body.prosthetic_mask && body.prosthetic_side != side) {
                fprintf(stderr, "gait fit: --segment '%s': the fit holds the links of one side "
                                "only (a prosthesis), not both\n", argv[i]);
                return GAIT_EXIT_USAGE;
            }
            body.prosthetic_side = side;
            body.prosthetic_mask |= 1u << ov.link;
            body.prosthetic[ov.link] =
                (gait_fit_prosthetic_segment){ ov.seg.mass, ov.seg.com_long, ov.seg.inertia };
        } else if ((kr = gc_kin_option(cmd, argc, argv, &i, &ko)) != 0 ||
                   (kr = gc_static_option(cmd, argc, argv, &i, "--static", &kst)) != 0) {
            if (kr < 0)
                return GAIT_EXIT_USAGE;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "gait fit: unknown option or missing value: %s (see --help)\n", a);
            return GAIT_EXIT_USAGE;
        } else if (!path) {
            path = a;
        } else {
            fprintf(stderr, "gait fit: one FILE only\n");
            return GAIT_EXIT_USAGE;
        }
    }
    if (!path) {
        usage(stderr);
        return GAIT_EXIT_USAGE;
    }
    /* the static and the subject file applied to kst itself (not a copy,
     * as gc_kin_file_options' of several files): the subject file's body
     * mass below */
    gait_kin_options fo = ko;
    int sr = gc_input_file(cmd, path, NULL);
    if (sr == 0)
        sr = gc_static_apply(cmd, &kst, &fo, path);
    if (sr != 0)
        return sr;
    gait_trial *t = NULL;
    if ((sr = gc_trial_read(path, &t, cmd)) != 0)
        return sr;
    /* the body mass: given, the subject file's, the C3D's, else assumed (as
     * gait invdyn's, without its plates: the fit reads the kinematics) */
    const char *mass_src;
    mass = dy_body_mass(t, mass, gc_subject_mass(&kst), NULL, &mass_src);
    body.mass_kg = mass;
    gait_error err;
    gait_error_clear(&err);
    gait_kin_result *k = NULL;
    gait_fit *fit = NULL;
    gait_fit_walk *gw = NULL;
    static fitted x[FIT_MAX_STRIDES];
    static walked w;
    memset(&w, 0, sizeof w);
    rc = GAIT_EXIT_FAIL;
    if (gait_kin_analyse_trial(t, &fo, &k, &err)) {
        gc_file_error(cmd, NULL, path, err.msg);
        goto out;
    }
    gait_fit_options fopt;
    gait_fit_options_default(&fopt);
    fopt.control_hz = control_hz;
    fopt.fine_control = (int)fine;
    fopt.mid_keyframe = (int)keyframes;
    fopt.stance_knee_held = knee_held;
    if (gait_fit_setup(&fit, &fopt, &err) || gait_fit_set_body(fit, &body, &err)) {
        fprintf(stderr, "gait fit: %s\n", err.msg);
        goto out;
    }
    /* --walk: the first GAIT_FIT_WALK_MAX strides that load go to the walk,
     * whose first step fits each of them alone (their results below) */
    if (walk && (gait_fit_walk_setup(&gw, &fopt, &err) || gait_fit_walk_set_body(gw, &body, &err))) {
        fprintf(stderr, "gait fit: %s\n", err.msg);
        goto out;
    }
    size_t n_all = gait_kin_result_n_strides(k), n = n_all < (size_t)max_strides ? n_all : (size_t)max_strides;
    for (size_t i = 0; i < n; i++) {
        x[i].st = gait_kin_result_stride(k, i);
        if (gw && w.n < GAIT_FIT_WALK_MAX) {
            x[i].rc = gait_fit_walk_add(gw, x[i].st, &err);
            x[i].cpu_ms = NAN; /* within the walk's */
            if (!x[i].rc)
                w.idx[w.n++] = i;
            snprintf(x[i].why, sizeof x[i].why, "%s", x[i].rc ? err.msg : "");
            continue;
        }
        x[i].rc = gait_fit_update(fit, x[i].st, &err);
        if (!x[i].rc) {
            double t0 = cpu_s();
            x[i].rc = gait_fit_solve(fit, &x[i].r, &err);
            x[i].cpu_ms = 1e3 * (cpu_s() - t0);
        }
        snprintf(x[i].why, sizeof x[i].why, "%s", x[i].rc ? err.msg : "");
    }
    if (walk) {
        if (w.n) {
            double t0 = cpu_s();
            if (gait_fit_walk_solve(gw, &w.r, &err)) {
                fprintf(stderr, "gait fit: the walk: %s\n", err.msg);
                goto out;
            }
            w.cpu_ms = 1e3 * (cpu_s() - t0);
            w.done = 1;
            for (size_t q = 0; q < w.n; q++)
                x[w.idx[q]].r = w.r.own[q];
        } else {
            fprintf(stderr, "gait fit: %s: no stride for the walk's fit\n", path);
        }
    }
    if (json)
        print_json(path, &body, mass, mass_src, &kst, knee_held, x, n, n_all, &w);
    else
        print_text(path, &body, mass, mass_src, &kst, knee_held, x, n, n_all, control_hz, &w);
    rc = GAIT_EXIT_FAIL;
    for (size_t i = 0; i < n; i++)
        if (usable(&x[i]))
            rc = GAIT_EXIT_OK;
    if (rc != GAIT_EXIT_OK)
        fprintf(stderr, "gait fit: %s: no stride could be fitted (%zu strides)\n", path, n_all);
out:
    gait_fit_walk_cleanup(gw);
    gait_fit_cleanup(fit);
    gait_kin_result_free(k);
    gait_trial_free(t);
    return rc;
}
