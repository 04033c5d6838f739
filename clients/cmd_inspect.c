/* gait inspect: what a trial file holds (points, analog channels, force
 * plates, events, and the strides the kinematics pipeline finds), as text
 * or JSON; or the point data as CSV. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "commands.h"
#include "ddsclient.h" /* gc_json_num */
#include "kinopts.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "gait/trial.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gait inspect FILE [--json | --csv] [--grf GRF.mot] [--no-strides]\n"
            "                    [--hjc H] [--leg-length M[,M]] [--knee-width M[,M]]\n"
            "                    [--ankle-width M[,M]] [--marker-diameter M] [--foot-flat]\n"
            "                    [--static STATIC]\n"
            "\n"
            "Show what a trial file holds: frames, rate, point labels, analog channels,\n"
            "force plates, events and the strides the kinematics pipeline finds.\n"
            "FILE: C3D (Intel, DEC or SGI/MIPS), OpenSim TRC or MOT/STO, Kinect CSV\n"
            "(UCalgary GeometricPositions), Winter's table A.1; the format is taken\n"
            "from the content, then the extension.\n"
            "\n"
            "  --json        one JSON object on stdout instead of text\n"
            "  --csv         the point data as CSV on stdout: a header\n"
            "                frame,time,<label>_x,<label>_y,<label>_z,... then one row per\n"
            "                frame (frame from 0, time in s from the file's start time,\n"
            "                coordinates in metres; an invalid sample is an empty field).\n"
            "                The same columns whatever the C3D processor format.\n"
            "  --grf FILE    attach the force plates of an OpenSim GRF file (MOT/STO)\n"
            "  --no-strides  skip the kinematics (stride detection)\n"
            "  (the joint centres of the strides' kinematics:)\n");
    fputs(GC_KIN_OPTIONS_USAGE, f);
    fprintf(f,
            "  --help        this text\n"
            "\n"
            "exit codes: 0 ok, 1 a file that cannot be read (empty, truncated, a folder),\n"
            "2 usage, 4 a file named does not exist (FILE, --grf, a static or subject file)\n");
}

static void jnum(FILE *f, double v)
{
    gc_json_num(f, "%.10g", v);
}

/* The walker as the file stores it (PROCESSING of a C3D): mass, height and
 * the Plug-in Gait measurements the joint centres use. */
static void subject_json(FILE *f, const gait_trial *t)
{
    double mass, height;
    gait_trial_subject(t, &mass, &height);
    gait_trial_measures m;
    gait_trial_measures_get(t, &m);
    fputs(",\"subject\":{\"mass_kg\":", f);
    jnum(f, mass);
    fputs(",\"height_m\":", f);
    jnum(f, height);
    const struct { const char *k; const double *v; } p[] = {
        { "leg_length_m", m.leg_length_m }, { "knee_width_m", m.knee_width_m },
        { "ankle_width_m", m.ankle_width_m } };
    for (int q = 0; q < 3; q++) {
        fprintf(f, ",\"%s\":[", p[q].k);
        jnum(f, p[q].v[0]);
        fputc(',', f);
        jnum(f, p[q].v[1]);
        fputc(']', f);
    }
    fputs(",\"marker_diameter_m\":", f);
    jnum(f, m.marker_diameter_m);
    fputc('}', f);
}

static void subject_text(const gait_trial *t)
{
    double mass, height;
    gait_trial_subject(t, &mass, &height);
    gait_trial_measures m;
    gait_trial_measures_get(t, &m);
    if (isfinite(mass) || isfinite(height))
        printf("subject:       mass %.1f kg, height %.3f m (NaN: not stored)\n", mass, height);
    const struct { const char *k; const double *v; } p[] = {
        { "leg length", m.leg_length_m }, { "knee width", m.knee_width_m },
        { "ankle width", m.ankle_width_m } };
    for (int q = 0; q < 3; q++)
        if (isfinite(p[q].v[0]) || isfinite(p[q].v[1]))
            printf("  %-12s left %.1f mm, right %.1f mm\n", p[q].k, 1e3 * p[q].v[0],
                   1e3 * p[q].v[1]);
    if (isfinite(m.marker_diameter_m))
        printf("  marker diameter %.1f mm\n", 1e3 * m.marker_diameter_m);
}

static const char *kind_name(gait_point_kind k)
{
    static const char *const n[] = { "marker", "angle", "force", "moment", "power", "scalar" };
    return ((int)k >= 0 && (int)k <= 5) ? n[k] : "marker";
}

static const char *event_name(gait_event_kind k)
{
    return k == GAIT_EVENT_HEEL_STRIKE ? "heel strike" : k == GAIT_EVENT_TOE_OFF ? "toe off" : "other";
}

/* Where a stride's events came from (gait_event_source). */
static const char *events_name(gait_event_source s)
{
    switch (s) {
    case GAIT_EVSRC_COORD: return "coordinate";
    case GAIT_EVSRC_VELOCITY: return "velocity";
    case GAIT_EVSRC_FORCE: return "force";
    case GAIT_EVSRC_FILE: return "file";
    }
    return "unknown";
}

static const char *side_name(gait_side s)
{
    return s == GAIT_SIDE_LEFT ? "left" : s == GAIT_SIDE_RIGHT ? "right" : "none";
}

/* The vertical the kinematics used, as "+Z" (into buf), or "inferred"
 * when it is no lab axis; NULL without kinematics. */
static const char *up_used(const gait_kin_result *kr, char buf[3])
{
    const gait_sagittal_frame *F = kr ? gait_kin_result_frame(kr) : NULL;
    if (!F)
        return NULL;
    for (int k = 0; k < 3; k++)
        if (fabs(F->up[k]) > 0.9999) {
            buf[0] = F->up[k] < 0 ? '-' : '+';
            buf[1] = (char)('X' + k);
            buf[2] = '\0';
            return buf;
        }
    return "inferred";
}

/* Per plate: peak and mean vertical force (up axis, Z when unknown). */
static void plate_stats(const gait_trial *t, size_t p, double *peak, double *mean_loaded)
{
    int sign = 1;
    int up = gait_trial_up_axis(t, &sign);
    if (up < 0) {
        up = 2;
        sign = 1;
    }
    const gait_force_sample *s = gait_trial_plate_const(t, p);
    double pk = 0, sum = 0;
    size_t n = 0;
    for (size_t k = 0; k < gait_trial_plate_samples(t); k++) {
        double v = sign * s[k].force[up];
        if (v > pk)
            pk = v;
        if (v > 20.0) {
            sum += v;
            n++;
        }
    }
    *peak = pk;
    *mean_loaded = n ? sum / (double)n : 0.0;
}

static void csv_label(FILE *f, const char *s)
{
    for (; *s; s++)
        fputc((*s == ',' || *s == '\n' || *s == '\r' || *s == '"') ? '_' : *s, f);
}

static int write_csv(const gait_trial *t)
{
    size_t nf = gait_trial_n_frames(t), np = gait_trial_n_points(t);
    fputs("frame,time", stdout);
    static const char ax[3] = { 'x', 'y', 'z' };
    for (size_t p = 0; p < np; p++)
        for (int k = 0; k < 3; k++) {
            fputc(',', stdout);
            csv_label(stdout, gait_trial_label(t, p));
            printf("_%c", ax[k]);
        }
    fputc('\n', stdout);
    double t0 = gait_trial_start_time(t), rate = gait_trial_rate(t);
    for (size_t f = 0; f < nf; f++) {
        printf("%zu,%.6f", f, t0 + (double)f / rate);
        const double *q = gait_trial_point(t, f, 0);
        for (size_t i = 0; i < 3 * np; i++) {
            if (isnan(q[i]))
                fputc(',', stdout);
            else
                printf(",%.7f", q[i]);
        }
        fputc('\n', stdout);
    }
    return ferror(stdout) ? GAIT_EXIT_FAIL : GAIT_EXIT_OK;
}

int gait_cmd_inspect(int argc, char **argv)
{
    const char *path = NULL, *grf = NULL;
    int json = 0, csv = 0, strides = 1, ko;
    gait_kin_options o;
    gait_kin_options_default(&o);
    gc_static st;
    memset(&st, 0, sizeof st);
    for (int i = 1; i < argc; i++) {
        if ((ko = gc_kin_option("inspect", argc, argv, &i, &o)) != 0 ||
            (ko = gc_static_option("inspect", argc, argv, &i, "--static", &st)) != 0) {
            if (ko < 0)
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return GAIT_EXIT_OK;
        } else if (!strcmp(argv[i], "--json"))
            json = 1;
        else if (!strcmp(argv[i], "--csv"))
            csv = 1;
        else if (!strcmp(argv[i], "--no-strides"))
            strides = 0;
        else if (!strcmp(argv[i], "--grf") && i + 1 < argc)
            grf = argv[++i];
        else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "gait inspect: unknown option '%s'\n\n", argv[i]);
            usage(stderr);
            return GAIT_EXIT_USAGE;
        } else if (!path)
            path = argv[i];
        else {
            fprintf(stderr, "gait inspect: one file at a time ('%s')\n\n", argv[i]);
            usage(stderr);
            return GAIT_EXIT_USAGE;
        }
    }
    if (!path || (json && csv)) {
        usage(stderr);
        return GAIT_EXIT_USAGE;
    }
    int src = gc_input_file("inspect", path, NULL);
    if (!src && grf)
        src = gc_input_file("inspect", grf, "--grf");
    if (!src)
        src = gc_static_apply("inspect", &st, &o, path);
    if (src)
        return src;
    gait_error e = { 0 };
    gait_trial *t = NULL;
    if (gait_trial_read(path, &t, &e) != 0) {
        fprintf(stderr, "gait inspect: %s\n", e.msg);
        return GAIT_EXIT_FAIL;
    }
    if (grf && gait_trial_attach_grf(t, grf, &e) != 0) {
        fprintf(stderr, "gait inspect: %s\n", e.msg);
        gait_trial_free(t);
        return GAIT_EXIT_FAIL;
    }
    if (csv) {
        int rc = write_csv(t);
        gait_trial_free(t);
        return rc;
    }

    /* strides from the kinematics pipeline */
    gait_kin_result *kr = NULL;
    char kin_msg[GAIT_ERROR_MSG_MAX] = "";
    if (strides && gait_trial_n_points(t) > 0) {
        gait_error ke = { 0 };
        if (gait_kin_analyse_trial(t, &o, &kr, &ke) != 0) {
            snprintf(kin_msg, sizeof kin_msg, "%s", ke.msg[0] ? ke.msg : gait_strerror(ke.code));
            kr = NULL;
        }
    } else
        snprintf(kin_msg, sizeof kin_msg, "%s", strides ? "no points" : "not requested");

    size_t nf = gait_trial_n_frames(t), np = gait_trial_n_points(t), na = gait_trial_n_analog(t);
    size_t npl = gait_trial_n_plates(t), nev = gait_trial_n_events(t);
    double rate = gait_trial_rate(t);
    int sign = 1, up = gait_trial_up_axis(t, &sign);
    FILE *f = stdout;
    if (json) {
        fputs("{\"file\":", f);
        gc_json_str(f, path);
        fputs(",\"source\":", f);
        gc_json_str(f, gait_trial_source(t));
        fprintf(f, ",\"frames\":%zu,\"rate_hz\":", nf);
        jnum(f, rate);
        fputs(",\"start_time_s\":", f);
        jnum(f, gait_trial_start_time(t));
        fputs(",\"duration_s\":", f);
        jnum(f, nf ? (double)(nf - 1) / rate : 0.0);
        if (up >= 0)
            fprintf(f, ",\"up_axis\":\"%c%c\"", sign < 0 ? '-' : '+', 'X' + up);
        else
            fputs(",\"up_axis\":null", f);
        char ub[3];
        const char *uu = up_used(kr, ub);
        fputs(",\"up_axis_used\":", f);
        if (uu)
            gc_json_str(f, uu);
        else
            fputs("null", f);
        subject_json(f, t);
        fputs(",\"points\":[", f);
        for (size_t p = 0; p < np; p++) {
            size_t valid = 0;
            for (size_t k = 0; k < nf; k++)
                valid += !isnan(gait_trial_point(t, k, p)[0]);
            fputs(p ? ",{\"label\":" : "{\"label\":", f);
            gc_json_str(f, gait_trial_label(t, p));
            fprintf(f, ",\"kind\":\"%s\",\"valid_frames\":%zu}", kind_name(gait_trial_point_kind(t, p)), valid);
        }
        fprintf(f, "],\"analog\":{\"channels\":%zu,\"samples_per_frame\":%zu,\"rate_hz\":", na,
                gait_trial_analog_per_frame(t));
        jnum(f, rate * (double)gait_trial_analog_per_frame(t));
        fputs(",\"labels\":[", f);
        for (size_t c = 0; c < na; c++) {
            fputs(c ? ",{\"label\":" : "{\"label\":", f);
            gc_json_str(f, gait_trial_analog_label(t, c));
            fputs(",\"unit\":", f);
            gc_json_str(f, gait_trial_analog_unit(t, c));
            fputc('}', f);
        }
        fprintf(f, "]},\"force_plates\":{\"count\":%zu,\"rate_hz\":", npl);
        jnum(f, gait_trial_plate_rate(t));
        fprintf(f, ",\"samples\":%zu,\"plates\":[", gait_trial_plate_samples(t));
        for (size_t p = 0; p < npl; p++) {
            double pk, mean;
            plate_stats(t, p, &pk, &mean);
            const double *cn = gait_trial_plate_corners_const(t, p);
            fprintf(f, "%s{\"type\":%d,\"centre_m\":[", p ? "," : "", gait_trial_plate_type(t, p));
            for (int k = 0; k < 3; k++) {
                if (k)
                    fputc(',', f);
                jnum(f, 0.25 * (cn[k] + cn[3 + k] + cn[6 + k] + cn[9 + k]));
            }
            fputs("],\"peak_vertical_n\":", f);
            jnum(f, pk);
            fputs(",\"mean_loaded_vertical_n\":", f);
            jnum(f, mean);
            fputc('}', f);
        }
        fputs("]},\"events\":[", f);
        for (size_t i = 0; i < nev; i++) {
            const gait_event *ev = gait_trial_event(t, i);
            fputs(i ? ",{\"time_s\":" : "{\"time_s\":", f);
            jnum(f, ev->time_s);
            fprintf(f, ",\"kind\":\"%s\",\"side\":\"%s\",\"label\":", event_name(ev->kind), side_name(ev->side));
            gc_json_str(f, ev->label);
            fputc('}', f);
        }
        fputs("],\"strides\":", f);
        if (!kr) {
            fputs("{\"available\":false,\"reason\":", f);
            gc_json_str(f, kin_msg);
            fputc('}', f);
        } else {
            size_t ns = gait_kin_result_n_strides(kr);
            fprintf(f, "{\"available\":true,\"count\":%zu,\"list\":[", ns);
            for (size_t i = 0; i < ns; i++) {
                const gait_stride *s = gait_kin_result_stride(kr, i);
                fprintf(f, "%s{\"side\":\"%s\",\"start_s\":", i ? "," : "", side_name(s->side));
                jnum(f, s->start_time_s);
                fputs(",\"end_s\":", f);
                jnum(f, s->end_time_s);
                fputs(",\"foot_off\":", f);
                jnum(f, s->foot_off);
                fputs(",\"stride_length_m\":", f);
                jnum(f, s->st.stride_length_m);
                fputs(",\"speed_m_s\":", f);
                jnum(f, s->st.speed_m_s);
                fprintf(f, ",\"events\":\"%s\"}", events_name(s->source));
            }
            fputs("]", f);
            if (ns) {
                /* the walker's body dimensions (the same on every stride) */
                gait_body_dims d;
                gait_stride_body_dims(gait_kin_result_stride(kr, 0), &d);
                const struct { const char *k; double v; } b[] = {
                    { "thigh_l_m", d.thigh_m[0] }, { "thigh_r_m", d.thigh_m[1] },
                    { "shank_l_m", d.shank_m[0] }, { "shank_r_m", d.shank_m[1] },
                    { "foot_l_m", d.foot_m[0] }, { "foot_r_m", d.foot_m[1] },
                    { "trunk_m", d.trunk_m }, { "hip_width_m", d.hip_width_m },
                    { "shoulder_width_m", d.shoulder_width_m } };
                fputs(",\"body\":{", f);
                for (size_t q = 0; q < sizeof b / sizeof b[0]; q++) {
                    fprintf(f, "%s\"%s\":", q ? "," : "", b[q].k);
                    jnum(f, b[q].v);
                }
                fprintf(f, ",\"frames\":%zu}", d.n_frames);
            }
            fputs(",\"joint_centres\":", f);
            gc_result_centres_json(f, kr);
            fputs(",\"static_calibration\":", f);
            gc_static_json(f, &st);
            fputs(",\"subject_file\":", f);
            gc_subject_json(f, &st);
            fputs("}", f);
        }
        fputs("}\n", f);
    } else {
        printf("file:          %s\n", path);
        printf("format:        %s\n", gait_trial_source(t));
        printf("frames:        %zu at %g Hz (%.3f s from %.3f s)\n", nf, rate, nf ? (double)(nf - 1) / rate : 0.0,
               gait_trial_start_time(t));
        char ub[3];
        const char *uu = up_used(kr, ub);
        if (up >= 0)
            printf("up axis:       %c%c", sign < 0 ? '-' : '+', 'X' + up);
        else
            printf("up axis:       not given by the file");
        /* the file's axis, unless the kinematics took another */
        const int same = uu && up >= 0 && uu[0] == (sign < 0 ? '-' : '+') && uu[1] == 'X' + up;
        if (uu && !same)
            printf(" (the walker's vertical: %s%s)", uu,
                   up >= 0 ? ", the file's contradicted by the body" : "");
        putchar('\n');
        subject_text(t);
        printf("points:        %zu\n", np);
        for (size_t p = 0; p < np; p++) {
            size_t valid = 0;
            for (size_t k = 0; k < nf; k++)
                valid += !isnan(gait_trial_point(t, k, p)[0]);
            printf("  %-24s %-7s %zu/%zu frames valid\n", gait_trial_label(t, p),
                   kind_name(gait_trial_point_kind(t, p)), valid, nf);
        }
        printf("analog:        %zu channels x %zu samples per frame (%g Hz)\n", na, gait_trial_analog_per_frame(t),
               rate * (double)gait_trial_analog_per_frame(t));
        for (size_t c = 0; c < na; c++)
            printf("  %-24s %s\n", gait_trial_analog_label(t, c), gait_trial_analog_unit(t, c));
        printf("force plates:  %zu (%zu samples at %g Hz)\n", npl, gait_trial_plate_samples(t),
               gait_trial_plate_rate(t));
        for (size_t p = 0; p < npl; p++) {
            double pk, mean;
            plate_stats(t, p, &pk, &mean);
            const double *cn = gait_trial_plate_corners_const(t, p);
            printf("  plate %zu: type %d, centre (%.3f, %.3f, %.3f) m, peak vertical force %.1f N, mean when "
                   "loaded %.1f N\n",
                   p + 1, gait_trial_plate_type(t, p), 0.25 * (cn[0] + cn[3] + cn[6] + cn[9]),
                   0.25 * (cn[1] + cn[4] + cn[7] + cn[10]), 0.25 * (cn[2] + cn[5] + cn[8] + cn[11]), pk, mean);
        }
        printf("events:        %zu\n", nev);
        for (size_t i = 0; i < nev; i++) {
            const gait_event *ev = gait_trial_event(t, i);
            printf("  %8.3f s  %-5s %-11s %s\n", ev->time_s, side_name(ev->side), event_name(ev->kind), ev->label);
        }
        if (!kr)
            printf("strides:       unavailable (%s)\n", kin_msg);
        else {
            size_t ns = gait_kin_result_n_strides(kr);
            printf("strides:       %zu%s%s\n", ns, ns ? ", events: " : "",
                   ns ? events_name(gait_kin_result_stride(kr, 0)->source) : "");
            for (size_t i = 0; i < ns; i++) {
                const gait_stride *s = gait_kin_result_stride(kr, i);
                printf("  %-5s %7.3f - %7.3f s (%.3f s), foot off at %.0f %%, length %.2f m, speed %.2f m/s\n",
                       side_name(s->side), s->start_time_s, s->end_time_s, s->end_time_s - s->start_time_s,
                       100.0 * s->foot_off, s->st.stride_length_m, s->st.speed_m_s);
            }
            if (ns) {
                gait_body_dims d;
                gait_stride_body_dims(gait_kin_result_stride(kr, 0), &d);
                printf("body:          thigh %.3f / %.3f m, shank %.3f / %.3f m, foot %.3f / %.3f m "
                       "(left / right), trunk %.3f m, hip width %.3f m, shoulders %.3f m "
                       "(3D medians over %zu frames)\n",
                       d.thigh_m[0], d.thigh_m[1], d.shank_m[0], d.shank_m[1], d.foot_m[0],
                       d.foot_m[1], d.trunk_m, d.hip_width_m, d.shoulder_width_m, d.n_frames);
            }
            gc_result_centres_line(stdout, kr);
            gc_static_line(stdout, &st);
            gc_subject_line(stdout, &st);
        }
    }
    gait_kin_result_free(kr);
    gait_trial_free(t);
    return ferror(stdout) ? GAIT_EXIT_FAIL : GAIT_EXIT_OK;
}
