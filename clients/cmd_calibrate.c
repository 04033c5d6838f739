/* gait calibrate: what a session's standing trial measures (Plug-in Gait
 * markers): the knee and ankle centres and widths from medial markers,
 * the wands' rotation offsets, tibial torsion and the foot offsets, which
 * inspect, invdyn and report apply to the session's walks with --static. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "commands.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "kinopts.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gait calibrate STATIC [--foot-flat] [--hjc H] [--leg-length M[,M]]\n"
            "                      [--marker-diameter M] [--subject-file FILE|auto] [--json]\n"
            "\n"
            "Calibrates on a standing trial of Plug-in Gait markers (the subject still;\n"
            "a walk is refused): with medial markers (LKNM, LMKNE or LKNEM at the knee,\n"
            "LMED, LMMA or LANKM at the ankle; R alike) the knee and ankle centres lie\n"
            "midway and the widths are the markers' distance less a marker diameter;\n"
            "with a knee alignment device (LKAX, LKD1, LKD2 in place of LKNE) the knee\n"
            "centre lies on its axis (the knee width needed: the trial's or\n"
            "--knee-width), and so does the ankle's without a medial malleolus marker;\n"
            "against those the THI and TIB wands' rotation offsets (posterior\n"
            "positive) and the tibial torsion (external positive); the foot offsets\n"
            "that level a walk's foot line as this trial's heel-to-toe line (or, with\n"
            "--foot-flat, the floor) reads. The session's walks take them with\n"
            "gait inspect|invdyn|report --static STATIC.\n"
            "  --json          one JSON object on stdout\n"
            "  (the measurements the centres take, as the walks' options:)\n");
    /* not --static (STATIC is the standing trial) nor --events (it has no
     * strides): the walks' other options */
    fputs(GC_KIN_CENTRES_USAGE, f);
    fputs("  --foot-flat     the foot offsets level each foot's ankle->toe line on the\n"
          "                  floor (a foot-flat static) rather than as the heel->toe line\n"
          "                  reads\n", f);
    fputs(GC_KIN_WANDS_USAGE, f);
    fputs("  --subject-file FILE|auto    the subject's Vicon parameters (.mp or .vsk):\n"
          "                  leg lengths, widths, marker diameter, over the file's\n"
          "                  PROCESSING (options given here win); auto: the one .mp,\n"
          "                  else .vsk, beside STATIC\n", f);
    fprintf(f, "exit codes: 0 ok, 1 refused (not a standing Plug-in Gait trial, unreadable),\n"
               "2 usage, 4 file not found\n");
}

static void side_line(const gc_static_row *r)
{
    printf("  %-22s", r->label);
    for (int s = 0; s < 2; s++) {
        if (isfinite(r->v[s]))
            printf(" %9.2f", r->scale * r->v[s]);
        else
            printf(" %9s", "-");
    }
    if (r->note)
        printf("  %s (%s)\n", r->unit, r->note);
    else
        printf("  %s\n", r->unit);
}

int gait_cmd_calibrate(int argc, char **argv)
{
    const char *path = NULL;
    int json = 0, kr;
    const char *sub = NULL;
    gait_kin_options o;
    gait_kin_options_default(&o);
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return GAIT_EXIT_OK;
        } else if (!strcmp(argv[i], "--json")) {
            json = 1;
        } else if (!strcmp(argv[i], "--subject-file")) {
            if (i + 1 >= argc || !argv[i + 1][0]) {
                fprintf(stderr, "gait calibrate: --subject-file needs a file (.mp, .vsk) or auto\n");
                return GAIT_EXIT_USAGE;
            }
            sub = argv[++i];
        } else if (!strcmp(argv[i], "--static") || !strcmp(argv[i], "--events")) {
            fprintf(stderr, "gait calibrate: %s is not an option here: %s\n", argv[i],
                    !strcmp(argv[i], "--static") ? "STATIC, the standing trial, is the file "
                                                   "calibrated (gait calibrate STATIC)"
                                                 : "a standing trial has no strides");
            return GAIT_EXIT_USAGE;
        } else if ((kr = gc_kin_option("calibrate", argc, argv, &i, &o)) != 0) {
            if (kr < 0)
                return GAIT_EXIT_USAGE;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "gait calibrate: unknown option '%s'\n\n", argv[i]);
            usage(stderr);
            return GAIT_EXIT_USAGE;
        } else if (!path) {
            path = argv[i];
        } else {
            fprintf(stderr, "gait calibrate: one static trial ('%s')\n", argv[i]);
            return GAIT_EXIT_USAGE;
        }
    }
    if (!path) {
        usage(stderr);
        return GAIT_EXIT_USAGE;
    }
    gc_static st;
    memset(&st, 0, sizeof st);
    st.path = path;
    st.sub_path = sub;
    int rc = gc_static_apply("calibrate", &st, &o, path);
    if (rc)
        return rc;
    const gait_kin_static *c = &st.cal;
    if (json) {
        gc_static_cal_json(stdout, path, c, &st);
        fputc('\n', stdout);
    } else {
        printf("static trial %s: %zu frames, markers still within %.1f mm RMS, marker "
               "diameter %.1f mm\n", path, c->n_frames, 1e3 * c->motion_m, 2e3 * c->marker_radius_m);
        gc_subject_line(stdout, &st);
        printf("  %-22s %9s %9s\n", "", "left", "right");
        gc_static_row rows[GC_STATIC_ROWS];
        gc_static_rows(c, rows);
        for (int q = 0; q < GC_STATIC_ROWS; q++)
            if (rows[q].shown)
                side_line(&rows[q]);
        printf("  %-22s %9.2f            deg (anterior +)\n", "standing pelvic tilt",
               c->standing_pelvic_tilt_deg);
        for (int q = 0; q < 2; q++) {
            const int *ax = q ? c->ankle_axis : c->knee_axis;
            const char *n[2] = {gc_static_axis_name(ax[0], 1), gc_static_axis_name(ax[1], 1)};
            if (n[0] || n[1])
                printf("  %-22s %9s %9s\n", q ? "ankle centre from" : "knee centre from",
                       n[0] ? n[0] : "-", n[1] ? n[1] : "-");
        }
        for (int q = 0; q < GAIT_STATIC_N_WARNINGS; q++)
            if (c->warnings & (1u << q))
                printf("  warning: %s\n", gc_static_warning(1u << q));
        for (int s = 0; s < 2; s++)
            for (int q = 0; q < 2; q++) {
                const double *n = q ? c->ankle_node_m[s] : c->knee_node_m[s];
                if (isfinite(n[0]) && isfinite(n[1]) && isfinite(n[2]))
                    printf("  %s %s centre: %.1f mm along the segment, %.1f medial, %.1f across "
                           "the wand plane, from the %s marker\n",
                           s ? "right" : "left", q ? "ankle" : "knee", 1e3 * n[0], 1e3 * n[1],
                           1e3 * n[2],
                           q ? "ANK" : c->knee_axis[s] == GAIT_STATIC_AXIS_KAD ? "KNE (KAD apex)" : "KNE");
            }
    }
    return ferror(stdout) ? GAIT_EXIT_FAIL : GAIT_EXIT_OK;
}
