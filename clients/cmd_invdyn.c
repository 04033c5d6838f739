/* gait invdyn: joint moments, powers, work, the energy criteria J2..J4 and
 * centre-of-mass energetics of a trial, per stride; optionally the curves
 * as CSV and a comparison of two sessions (e.g. two prostheses). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait/error.h"
#include "gait/invdyn.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "gait/trial.h"
#include "commands.h"
#include "ddsclient.h" /* gc_json_num, gc_json_str */
#include "dynsession.h"
#include "kinopts.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gait invdyn FILE [--forces FILE] [--body-mass KG] [--height M]\n"
            "                   [--table deleva-male|deleva-female|dempster]\n"
            "                   [--cutoff HZ] [--segment SIDE,LINK,MASS,COM,INERTIA]...\n"
            "                   [--hjc H] [--leg-length M[,M]] [--knee-width M[,M]]\n"
            "                   [--ankle-width M[,M]] [--marker-diameter M] [--foot-flat]\n"
            "                   [--static STATIC] [--csv OUT] [--compare FILE2\n"
            "                   [--compare-static STATIC2]] [--json]\n"
            "\n"
            "Sagittal inverse dynamics (bottom-up Newton-Euler, Winter's convention:\n"
            "hip and knee extensor +, ankle plantarflexor +) with the trial's force\n"
            "plates (C3D) or an OpenSim GRF file (--forces); without plates the ground\n"
            "force is estimated from whole-body dynamics (flagged). Per stride and\n"
            "joint: peak moments (N m), positive and negative work (J), the criteria\n"
            "J2 = int |M| dt (N m s), J3 = K J2 (s^2), J4 = K int M^2 dt (N m s^2)\n"
            "with K = T / (P L); centre-of-mass energetics from the ground forces.\n"
            "  --forces FILE   ground reaction forces (MOT/STO) replacing the plates\n"
            "  --body-mass KG  body mass (default: the C3D's PROCESSING:Bodymass, else\n"
            "                  mean vertical force / g when the forces cover the trial,\n"
            "                  else 70 kg, reported as assumed)\n"
            "  --height M      stature for the segment tables (default: the C3D's\n"
            "                  PROCESSING:Height, else 1.75)\n"
            "  --table T       segment table: deleva-male (default), deleva-female,\n"
            "                  dempster (Dempster via Winter)\n"
            "  --cutoff HZ     low-pass of markers and forces (default 6)\n"
            "  --segment S,L,M,C,I  override one link of one side (a stump-prosthesis\n"
            "                  shank, say): side l|r, link thigh|shank|foot, mass kg\n"
            "                  (0..50), COM from the proximal joint (a fraction, 0..1),\n"
            "                  inertia kg m^2 (0..10); each link of a side once, at most %d\n",
            DY_MAX_OVERRIDES);
    fputs(GC_KIN_OPTIONS_USAGE, f);
    fprintf(f,
            "  --csv OUT       per-frame moment, power and ground-force curves\n"
            "  --compare FILE2 a second session: every criterion side by side with\n"
            "                  mean, SD over strides, difference and Welch t\n"
            "  --compare-static FILE  the second session's standing trial (--static is\n"
            "                  the first's); --compare-subject-file FILE|auto alike\n"
            "  --json          one JSON object on stdout\n"
            "exit codes: 0 ok, 1 failed (a file that cannot be read: empty, truncated, a\n"
            "folder; no stride), 2 usage, 4 a file named does not exist (FILE, FILE2,\n"
            "--forces, a static or subject file)\n");
}

typedef struct opts {
    dy_opts d;
    int links, json;
    const char *csv;
} opts;

static const char *src_name(unsigned char mask)
{
    int plate = (mask >> GAIT_DYN_SRC_PLATE) & 1, est = (mask >> GAIT_DYN_SRC_ESTIMATED) & 1;
    return plate && est ? "plates+estimated" : plate ? "plates" : est ? "estimated" : "none";
}

/* JSON numbers: NaN as null */
static void jnum(FILE *f, double v)
{
    gc_json_num(f, "%.6g", v);
}

static void print_text(const dy_session *s, const gc_static *st)
{
    printf("%s: %zu frames at %.0f Hz, body mass %.1f kg (%s), height %.2f m, %zu strides",
           s->path, s->r->n_frames, s->r->rate_hz, s->body.mass, s->mass_source, s->height_m,
           s->n);
    if (s->n_rejected)
        printf(" (%zu rejected: %s)", s->n_rejected, s->first_reject);
    printf("\n");
    gc_result_centres_line(stdout, s->k);
    gc_static_line(stdout, st);
    gc_subject_line(stdout, st);
    for (size_t i = 0; i < s->n; i++) {
        const gait_dyn_stride_summary *ss = &s->s[i];
        char unknown[160] = "";
        if (ss->flags & GAIT_DYN_STRIDE_LEG_UNKNOWN)
            snprintf(unknown, sizeof unknown,
                     " (feet down without a force: left %zu, right %zu of %zu frames; a leg "
                     "beyond %.0f %%: its joints and the totals not given)",
                     ss->no_force[0], ss->no_force[1], ss->f1 - ss->f0 + 1,
                     100.0 * GAIT_DYN_NO_FORCE_MAX);
        printf("stride %zu (%s) %.3f-%.3f s: T %.3f s, L %.3f m%s, K %.4g s/(N m), forces: %s%s%s%s\n",
               i + 1, s->side[i] == GAIT_SIDE_LEFT ? "left" : "right", ss->t0, ss->t1, ss->T,
               ss->L, s->treadmill ? " (treadmill belt)" : "", ss->K, src_name(ss->source_mask),
               (ss->flags & GAIT_DYN_STRIDE_PARTIAL_FORCE)
                   ? " (partial: a foot down had no force; COM figures withheld when > 5 %)" : "",
               unknown,
               !(ss->flags & GAIT_DYN_STRIDE_NO_TRUNK) ? ""
               : isfinite(ss->joint[s->side[i] == GAIT_SIDE_RIGHT][0].work_pos)
                   ? " (no trunk: hip power against the pelvis)"
                   : " (no trunk: hip power unknown)");
        printf("  %-8s %9s %9s %8s %8s %9s %9s %10s\n", "joint", "peak+", "peak-", "W+ J",
               "W- J", "J2 Nms", "J3 s^2", "J4 Nms^2");
        for (int sd = 0; sd < 2; sd++)
            for (int j = 0; j < GAIT_DYN_MAX_JOINTS; j++) {
                const gait_dyn_joint_summary *js = &ss->joint[sd][j];
                if (!isfinite(js->crit.J2))
                    continue;
                printf("  %-5s_%c  %9.1f %9.1f %8.2f %8.2f %9.2f %9.5f %10.4f\n",
                       gait_dyn_joint_name(j), sd ? 'r' : 'l', js->peak_max, js->peak_min,
                       js->work_pos, js->work_neg, js->crit.J2, js->crit.J3, js->crit.J4);
            }
        printf("  total    J2 %.2f N m s, J3 %.5f s^2, J4 %.4f N m s^2\n", ss->total.J2,
               ss->total.J3, ss->total.J4);
        printf("  COM: lower limit of losses %.1f J (kinetic +%.1f, potential -%.1f), external "
               "work +%.1f/%.1f J, excursion %.1f cm, mean Fy/P %.3f, vs kinematics RMS %.1f/%.1f cm\n",
               ss->com.loss_lower_limit, ss->com.kinetic_pos, ss->com.potential_neg,
               ss->com.work_pos, ss->com.work_neg, 100.0 * ss->com.y_excursion,
               ss->com.weight_ratio, 100.0 * ss->com.rms_kin[0], 100.0 * ss->com.rms_kin[1]);
    }
}

static void print_json_session(FILE *f, const dy_session *s, const gc_static *st)
{
    fprintf(f, "{\"file\":");
    gc_json_str(f, s->path);
    fprintf(f, ",\"frames\":%zu,\"rate_hz\":%g,\"body_mass_kg\":%g,"
               "\"mass_assumed\":%s,\"mass_source\":\"%s\",\"height_m\":%g,"
               "\"rejected\":%zu,\"joint_centres\":",
            s->r->n_frames, s->r->rate_hz, s->body.mass,
            s->mass_assumed ? "true" : "false", s->mass_source, s->height_m, s->n_rejected);
    gc_result_centres_json(f, s->k);
    fputs(",\"static_calibration\":", f);
    gc_static_json(f, st);
    fputs(",\"subject_file\":", f);
    gc_subject_json(f, st);
    fputs(",\"strides\":[", f);
    for (size_t i = 0; i < s->n; i++) {
        const gait_dyn_stride_summary *ss = &s->s[i];
        fprintf(f, "%s{\"side\":\"%s\",\"t0\":%.4f,\"t1\":%.4f,\"T\":%.4f,\"L\":%.4f,\"K\":",
                i ? "," : "", s->side[i] == GAIT_SIDE_LEFT ? "left" : "right", ss->t0, ss->t1,
                ss->T, ss->L);
        jnum(f, ss->K);
        fprintf(f, ",\"forces\":\"%s\",\"partial_force\":%s,\"no_trunk\":%s,"
                   "\"down_without_force\":[%zu,%zu],\"leg_unknown\":%s,\"joints\":{",
                src_name(ss->source_mask),
                (ss->flags & GAIT_DYN_STRIDE_PARTIAL_FORCE) ? "true" : "false",
                (ss->flags & GAIT_DYN_STRIDE_NO_TRUNK) ? "true" : "false", ss->no_force[0],
                ss->no_force[1], (ss->flags & GAIT_DYN_STRIDE_LEG_UNKNOWN) ? "true" : "false");
        int first = 1;
        for (int sd = 0; sd < 2; sd++)
            for (int j = 0; j < GAIT_DYN_MAX_JOINTS; j++) {
                const gait_dyn_joint_summary *js = &ss->joint[sd][j];
                if (!isfinite(js->crit.J2))
                    continue;
                fprintf(f, "%s\"%s_%c\":{\"peak_max\":", first ? "" : ",",
                        gait_dyn_joint_name(j), sd ? 'r' : 'l');
                first = 0;
                jnum(f, js->peak_max);
                fprintf(f, ",\"peak_min\":");
                jnum(f, js->peak_min);
                fprintf(f, ",\"work_pos\":");
                jnum(f, js->work_pos);
                fprintf(f, ",\"work_neg\":");
                jnum(f, js->work_neg);
                fprintf(f, ",\"work_stance\":[");
                jnum(f, js->work_pos_phase[0]);
                fprintf(f, ",");
                jnum(f, js->work_neg_phase[0]);
                fprintf(f, "],\"work_swing\":[");
                jnum(f, js->work_pos_phase[1]);
                fprintf(f, ",");
                jnum(f, js->work_neg_phase[1]);
                fprintf(f, "],\"J2\":");
                jnum(f, js->crit.J2);
                fprintf(f, ",\"J3\":");
                jnum(f, js->crit.J3);
                fprintf(f, ",\"J4\":");
                jnum(f, js->crit.J4);
                fprintf(f, "}");
            }
        fprintf(f, "},\"total\":{\"J2\":");
        jnum(f, ss->total.J2);
        fprintf(f, ",\"J3\":");
        jnum(f, ss->total.J3);
        fprintf(f, ",\"J4\":");
        jnum(f, ss->total.J4);
        fprintf(f, "},\"com\":{\"loss_lower_limit\":");
        jnum(f, ss->com.loss_lower_limit);
        fprintf(f, ",\"kinetic_pos\":");
        jnum(f, ss->com.kinetic_pos);
        fprintf(f, ",\"potential_neg\":");
        jnum(f, ss->com.potential_neg);
        fprintf(f, ",\"work_pos\":");
        jnum(f, ss->com.work_pos);
        fprintf(f, ",\"work_neg\":");
        jnum(f, ss->com.work_neg);
        fprintf(f, ",\"y_excursion\":");
        jnum(f, ss->com.y_excursion);
        fprintf(f, ",\"weight_ratio\":");
        jnum(f, ss->com.weight_ratio);
        fprintf(f, "}}");
    }
    fprintf(f, "]}");
}

static int write_csv(const char *path, const gait_dyn_result *r, gait_error *err)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return gait_error_set(err, GAIT_EIO, "%s: cannot open for writing", path);
    fprintf(f, "time_s");
    for (int s = 0; s < 2; s++)
        for (size_t j = 0; j < r->n_links; j++)
            fprintf(f, ",%s_%c_moment_Nm,%s_%c_power_W", gait_dyn_joint_name((int)j),
                    s ? 'r' : 'l', gait_dyn_joint_name((int)j), s ? 'r' : 'l');
    fprintf(f, ",grf_l_x_N,grf_l_y_N,grf_r_x_N,grf_r_y_N,source_l,source_r,flags\n");
    for (size_t fr = 0; fr < r->n_frames; fr++) {
        fprintf(f, "%.5f", r->start_time_s + (double)fr / r->rate_hz);
        for (int s = 0; s < 2; s++)
            for (size_t j = 0; j < r->n_links; j++) {
                size_t k = (fr * 2 + (size_t)s) * GAIT_DYN_MAX_JOINTS + j;
                fprintf(f, ",%.4f,%.4f", r->moment[k], r->power[k]);
            }
        for (int s = 0; s < 2; s++)
            fprintf(f, ",%.3f,%.3f", r->grf[(fr * 2 + (size_t)s) * 3],
                    r->grf[(fr * 2 + (size_t)s) * 3 + 1]);
        fprintf(f, ",%d,%d,%u\n", r->source[fr * 2], r->source[fr * 2 + 1], r->flags[fr]);
    }
    int bad = ferror(f);
    if (fclose(f) != 0 || bad)
        return gait_error_set(err, GAIT_EIO, "%s: write failed", path);
    return GAIT_OK;
}

int gait_cmd_invdyn(int argc, char **argv)
{
    opts o;
    memset(&o, 0, sizeof o);
    dy_opts_default(&o.d);
    o.links = 7;
    const char *file = NULL, *file2 = NULL;
    gc_static st[2];
    memset(st, 0, sizeof st);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc, kr;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return GAIT_EXIT_OK;
        } else if (!strcmp(a, "--json")) {
            o.json = 1;
        } else if (!strcmp(a, "--forces") && has) {
            o.d.forces = argv[++i];
        } else if (!strcmp(a, "--csv") && has) {
            o.csv = argv[++i];
        } else if (!strcmp(a, "--compare") && has) {
            file2 = argv[++i];
        } else if ((!strcmp(a, "--body-mass") || !strcmp(a, "--height") ||
                    !strcmp(a, "--cutoff")) && has) {
            char *end;
            double v = strtod(argv[++i], &end);
            if (*end || !(v > 0.0) || !isfinite(v)) {
                fprintf(stderr, "gait invdyn: %s needs a positive number, not '%s'\n", a, argv[i]);
                return GAIT_EXIT_USAGE;
            }
            if (!strcmp(a, "--body-mass"))
                o.d.mass = v;
            else if (!strcmp(a, "--height"))
                o.d.height = v;
            else
                o.d.cutoff = v;
        } else if (!strcmp(a, "--segment") && has) {
            if (dy_segment_option("invdyn", argv[++i], o.d.over, &o.d.n_over))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(a, "--table") && has) {
            const char *v = argv[++i];
            o.d.table = !strcmp(v, "deleva-male") ? 0 : !strcmp(v, "deleva-female") ? 1
                      : !strcmp(v, "dempster") ? 2 : -1;
            if (o.d.table < 0) {
                fprintf(stderr, "gait invdyn: unknown table '%s'\n", v);
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--links") && has) {
            o.links = atoi(argv[++i]);
            if (o.links != 7) {
                fprintf(stderr, "gait invdyn: only --links 7 is available from marker files "
                                "(the kinematics give hip, knee, ankle, toe)\n");
                return GAIT_EXIT_USAGE;
            }
        } else if ((kr = gc_kin_option("invdyn", argc, argv, &i, &o.d.kin)) != 0 ||
                   (kr = gc_static_option("invdyn", argc, argv, &i, "--static", &st[0])) != 0 ||
                   (kr = gc_static_option("invdyn", argc, argv, &i, "--compare-static", &st[1])) != 0) {
            if (kr < 0)
                return GAIT_EXIT_USAGE;
        } else if (a[0] == '-') {
            fprintf(stderr, "gait invdyn: unknown or incomplete option '%s'\n\n", a);
            usage(stderr);
            return GAIT_EXIT_USAGE;
        } else if (!file) {
            file = a;
        } else {
            fprintf(stderr, "gait invdyn: one FILE only ('%s')\n", a);
            return GAIT_EXIT_USAGE;
        }
    }
    if (!file || (st[1].path && !file2)) {
        usage(stderr);
        return GAIT_EXIT_USAGE;
    }
    /* the files named: 4 when one does not exist, 1 when it cannot be read
     * (a folder, a pipe), before any work; a read failure after that is 1 */
    {
        int in = gc_input_file("invdyn", file, NULL);
        if (!in && file2)
            in = gc_input_file("invdyn", file2, NULL);
        if (!in && o.d.forces)
            in = gc_input_file("invdyn", o.d.forces, "--forces");
        if (in)
            return in;
    }
    /* each session with its own standing trial */
    dy_opts od[2] = {o.d, o.d};
    for (int k = 0; k < 2; k++) {
        int rc = gc_static_apply("invdyn", &st[k], &od[k].kin, k ? file2 : file);
        if (rc)
            return rc;
        od[k].file_mass = gc_subject_mass(&st[k]);
        od[k].file_height = gc_subject_height(&st[k]);
    }
    dy_session *s[2] = { calloc(1, sizeof(dy_session)), file2 ? calloc(1, sizeof(dy_session)) : NULL };
    if (!s[0] || (file2 && !s[1])) {
        fprintf(stderr, "gait invdyn: out of memory\n");
        free(s[0]);
        free(s[1]);
        return GAIT_EXIT_FAIL;
    }
    s[0]->path = file;
    if (s[1])
        s[1]->path = file2;
    int code = GAIT_EXIT_OK;
    gait_error err = { 0, "" };
    for (int k = 0; k < 2 && code == GAIT_EXIT_OK; k++) {
        if (!s[k])
            continue;
        int rc = dy_run(s[k], &od[k], &err);
        if (rc) {
            gc_file_error("invdyn", NULL, s[k]->path, err.msg);
            code = GAIT_EXIT_FAIL;
        }
    }
    if (code == GAIT_EXIT_OK && o.csv) {
        int rc = write_csv(o.csv, s[0]->r, &err);
        if (rc) {
            fprintf(stderr, "gait invdyn: %s\n", err.msg);
            code = GAIT_EXIT_FAIL;
        }
    }
    gait_dyn_compare_row rows[GAIT_DYN_COMPARE_MAX_ROWS];
    size_t nr = 0;
    if (code == GAIT_EXIT_OK && s[1]) {
        if (s[0]->n == 0 || s[1]->n == 0) {
            fprintf(stderr, "gait invdyn: compare: no stride in %s\n",
                    s[0]->n == 0 ? s[0]->path : s[1]->path);
            code = GAIT_EXIT_FAIL;
        } else if (gait_dyn_compare(s[0]->s, s[0]->n, s[1]->s, s[1]->n, rows,
                                    GAIT_DYN_COMPARE_MAX_ROWS, &nr, &err)) {
            fprintf(stderr, "gait invdyn: compare: %s\n", err.msg);
            code = GAIT_EXIT_FAIL;
        }
    }
    if (code == GAIT_EXIT_OK) {
        if (o.json) {
            printf("{\"sessions\":[");
            print_json_session(stdout, s[0], &st[0]);
            if (s[1]) {
                printf(",");
                print_json_session(stdout, s[1], &st[1]);
            }
            printf("]");
            if (s[1]) {
                printf(",\"compare\":[");
                for (size_t i = 0; i < nr; i++) {
                    printf("%s{\"name\":", i ? "," : "");
                    gc_json_str(stdout, rows[i].name);
                    printf(",\"unit\":");
                    gc_json_str(stdout, rows[i].unit);
                    printf(",\"mean\":[");
                    jnum(stdout, rows[i].mean[0]);
                    printf(",");
                    jnum(stdout, rows[i].mean[1]);
                    printf("],\"sd\":[");
                    jnum(stdout, rows[i].sd[0]);
                    printf(",");
                    jnum(stdout, rows[i].sd[1]);
                    printf("],\"n\":[%zu,%zu],\"diff\":", rows[i].n[0], rows[i].n[1]);
                    jnum(stdout, rows[i].diff);
                    printf(",\"welch_t\":");
                    jnum(stdout, rows[i].welch_t);
                    printf(",\"welch_df\":");
                    jnum(stdout, rows[i].welch_df);
                    printf("}");
                }
                printf("]");
            }
            printf("}\n");
        } else {
            print_text(s[0], &st[0]);
            if (s[1]) {
                print_text(s[1], &st[1]);
                printf("\ncomparison (A = %s, B = %s; mean +- SD over strides)\n", s[0]->path,
                       s[1]->path);
                printf("  %-22s %-8s %20s %20s %10s %8s %6s\n", "criterion", "unit", "A",
                       "B", "B - A", "Welch t", "df");
                for (size_t i = 0; i < nr; i++)
                    printf("  %-22s %-8s %10.4g +- %-7.3g %10.4g +- %-7.3g %10.4g %8.2f %6.1f\n",
                           rows[i].name, rows[i].unit, rows[i].mean[0], rows[i].sd[0],
                           rows[i].mean[1], rows[i].sd[1], rows[i].diff, rows[i].welch_t,
                           rows[i].welch_df);
            }
        }
    }
    for (int k = 0; k < 2; k++)
        if (s[k]) {
            dy_free(s[k]);
            free(s[k]);
        }
    return code;
}
