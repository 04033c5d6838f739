/* gait normative: a normative reference of sagittal kinematics built from
 * a lab's own healthy walkers, written in the Schwartz 2008 layout that
 * gaitd reads (normative_file).
 *
 *   gait normative --out FILE [--speed NAME] [--json] TRIAL...
 *
 * The published table (Schwartz, Rozumalski & Trost 2008) comes from
 * marker-based 3D gait analysis; a markerless tracker or another marker set
 * measures the same joints with offsets and noise of its own (Kinect
 * ankles, the trunk for the pelvis), so that healthy walkers score far from
 * it. A reference from healthy walkers captured by the same system is the
 * usual remedy. Every stride the kinematics pipeline finds in the trials
 * and that passes gaitd's plausibility gate (gait_sig_check) counts, each
 * of its own side.
 *
 *   gait normative --out FILE --fgdi TABLE --ids RANGE [--speed NAME] [--json]
 *
 * The same from the strides of a table in the FGDI layout (gait/fgdi.h),
 * those of the subjects in RANGE: with the healthy adults of Fukuchi et al.
 * 2018 (ids 1-42 of the FGDI table) an adult reference, where the
 * published table is of children.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "ddsclient.h"
#include "gait/deviation.h"
#include "gait/fgdi.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "gait/normative.h"
#include "gait/signature.h"
#include "kinopts.h"
#include "normbuild.h"

#define PER (GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS)

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gait normative --out FILE [--speed NAME] [--hjc H] [--foot-flat]\n"
            "                      [--static auto|FILE] [--json] TRIAL|FOLDER...\n"
            "       gait normative --out FILE --fgdi TABLE --ids RANGE [--speed NAME] [--json]\n"
            "\n"
            "Builds a normative reference (mean and SD of trunk tilt, hip, knee and ankle\n"
            "angles over the gait cycle) from the strides of healthy walkers' trials\n"
            "(C3D, TRC, Kinect CSV) and writes it as a Schwartz2008.json-layout file for\n"
            "gaitd's normative_file and gait report --normative, under speed NAME (default\n"
            "Free: normative_speed). Use it when the capture system is not a marker-based\n"
            "3D lab (Kinect), or for adults (the published Schwartz 2008 table is of\n"
            "children).\n"
            "  --hjc auto|harrington|davis|hara, --foot-flat  the joint centres and foot axis of\n"
            "                all trials, as gait report's (use the same choice there); each\n"
            "                walker's measurements come from its C3D file (PROCESSING)\n"
            "  --static auto each trial calibrated on the standing trial beside it (the\n"
            "                one .c3d named like \"Static\" or \"Cal 01\" in its folder: a\n"
            "                Nexus session per walker); FILE: one static for all trials\n"
            "                (one walker's); a trial without one, or whose static is\n"
            "                refused, is used with its own measurements, said on stderr;\n"
            "                a FOLDER (a walker's session) stands for its .c3d walks, with\n"
            "                --static auto unless --static names a file; the subject's\n"
            "                Vicon parameters (.mp, .vsk) beside it, if one, are read too\n"
            "  --subject-file FILE|auto  the walker's Vicon parameters (widths, leg\n"
            "                lengths) over the C3D's PROCESSING\n"
            "  --fgdi TABLE  the strides of a table in the FGDI layout (pelvic tilt, hip,\n"
            "                knee, ankle, sagittal), those of the subjects in --ids RANGE\n"
            "                (like 1-42: the FGDI table's healthy adults)\n"
            "  --json        one JSON summary on stdout\n"
            "a TRIAL that cannot be read (empty, truncated) is said, counted and skipped\n"
            "exit codes: 0 ok, 1 failed (no usable stride, unwritable file, a folder named\n"
            "as --fgdi, --static ...), 2 usage, 4 a file named does not exist (a TRIAL,\n"
            "--fgdi, --static, --subject-file)\n");
}

/* Room for one more stride's curves (counted): where to write them, NULL
 * for want of memory. */
static double *push(gn_builder *b)
{
    if (b->n == b->cap) {
        size_t nc = b->cap ? 2 * b->cap : 64;
        double *c = realloc(b->curves, nc * PER * sizeof *c);
        if (!c)
            return NULL;
        b->curves = c;
        b->cap = nc;
    }
    return b->curves + b->n++ * PER;
}

int gn_add_trial(gn_builder *b, const gait_trial *t, double until_s, const char *name)
{
    gait_kin_options o;
    gait_kin_options_default(&o);
    if (b->kin)
        o = *b->kin;
    gait_kin_result *res = NULL;
    gait_error err;
    gait_error_clear(&err);
    if (gait_kin_analyse_trial(t, &o, &res, &err)) {
        gc_file_error("normative", NULL, name, err.msg);
        b->n_files_failed++;
        return 0;
    }
    size_t n = gait_kin_result_n_strides(res);
    for (size_t i = 0; i < n; i++) {
        const gait_stride *s = gait_kin_result_stride(res, i);
        if (until_s > 0 && s->end_time_s > until_s)
            continue;
        gait_sig_input in;
        gait_error e2;
        if (gait_sig_from_stride(s, &in, &e2) || gait_sig_check(&in, &e2)) {
            b->n_refused++;
            continue;
        }
        double *c = push(b);
        if (!c) {
            gait_kin_result_free(res);
            return -1;
        }
        gait_dev_curves_from_stride(s, c);
        /* the pelvis slot's trunk tilt (no pelvis markers) is no pelvic
         * tilt: a reference has one only from walkers whose pelvis markers
         * measure it */
        if (!(s->quality.flags & GAIT_STRIDE_PELVIS_TILT))
            for (int p = 0; p < GAIT_DEV_POINTS; p++)
                c[GAIT_DEV_PELVIS * GAIT_DEV_POINTS + p] = NAN;
    }
    gait_kin_result_free(res);
    return 0;
}

/* The strides of an FGDI table whose subject is in ids (set[0..cap)) and
 * that have all four joints; *n_table: the table's strides. */
static int gn_add_fgdi(gn_builder *b, const char *path, const unsigned char *ids, size_t cap,
                       size_t *n_table)
{
    gait_fgdi *t = NULL;
    gait_error err;
    gait_error_clear(&err);
    if (gait_fgdi_read(path, &t, &err)) {
        fprintf(stderr, "gait normative: %s\n", err.msg);
        return GAIT_EXIT_FAIL;
    }
    *n_table = gait_fgdi_n(t);
    for (size_t i = 0; i < gait_fgdi_n(t); i++) {
        const gait_fgdi_stride *fs = gait_fgdi_get(t, i);
        if (fs->subject < 0 || (size_t)fs->subject >= cap || !ids[fs->subject])
            continue;
        int whole = 1;
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
            for (int p = 0; p < GAIT_DEV_POINTS; p++)
                whole &= isfinite(fs->curves[j][p]) != 0;
        if (!whole) {
            b->n_refused++;
            continue;
        }
        double *c = push(b);
        if (!c) {
            gait_fgdi_free(t);
            fprintf(stderr, "gait normative: out of memory\n");
            return GAIT_EXIT_FAIL;
        }
        memcpy(c, fs->curves, PER * sizeof *c);
    }
    gait_fgdi_free(t);
    return GAIT_EXIT_OK;
}

int gn_write(const gn_builder *b, const char *speed, const char *path, gait_normative *ref)
{
    gait_error err;
    gait_error_clear(&err);
    if (b->n < 3) {
        fprintf(stderr, "gait normative: %zu usable strides (at least 3 needed)\n", b->n);
        return -1;
    }
    if (gait_normative_from_strides(b->curves, b->n, ref, &err) ||
        gait_normative_save_schwartz(ref, speed, path, &err)) {
        fprintf(stderr, "gait normative: %s\n", err.msg);
        return -1;
    }
    return 0;
}

void gn_free(gn_builder *b)
{
    free(b->curves);
    memset(b, 0, sizeof *b);
}

int gait_cmd_normative(int argc, char **argv)
{
    const char *out = NULL, *speed = "Free", *fgdi = NULL, *ids = NULL;
    int json = 0, n_files = 0, kr;
    gait_kin_options ko;
    gait_kin_options_default(&ko);
    gc_static st;
    memset(&st, 0, sizeof st);
    size_t n_static = 0;
    char **files = calloc((size_t)argc + 1, sizeof *files);
    if (!files)
        return GAIT_EXIT_FAIL;
    for (int i = 1; i < argc; i++) {
        /* the walkers' own measurements come with each trial (PROCESSING);
         * the choices of method are the reference's, for all of them */
        if ((!strcmp(argv[i], "--hjc") || !strcmp(argv[i], "--foot-flat")) &&
            (kr = gc_kin_option("normative", argc, argv, &i, &ko)) != 0) {
            if (kr < 0) {
                free(files);
                return GAIT_EXIT_USAGE;
            }
        } else if ((kr = gc_static_option("normative", argc, argv, &i, "--static", &st)) != 0) {
            if (kr < 0) {
                free(files);
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            free(files);
            return GAIT_EXIT_OK;
        } else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(argv[i], "--speed") && i + 1 < argc) {
            speed = argv[++i];
        } else if (!strcmp(argv[i], "--fgdi") && i + 1 < argc) {
            fgdi = argv[++i];
        } else if (!strcmp(argv[i], "--ids") && i + 1 < argc) {
            ids = argv[++i];
        } else if (!strcmp(argv[i], "--json")) {
            json = 1;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "gait normative: unknown option or missing value: %s\n", argv[i]);
            free(files);
            return GAIT_EXIT_USAGE;
        } else {
            files[n_files++] = argv[i];
        }
    }
    /* a walker's session folder stands for its walks, each calibrated on
     * the folder's static trial unless --static names one */
    {
        char **sv = NULL;
        int ns = 0, had_dir = 0;
        if (gc_session_files("normative", files, n_files, 1 << 16, &sv, &ns, &had_dir) != 0) {
            free(files);
            return GAIT_EXIT_FAIL;
        }
        free(files);
        files = sv;
        n_files = ns;
        if (had_dir && !st.path)
            st.path = "auto";
    }
    static unsigned char idset[1u << 16];
    if (!out || !*speed || (fgdi ? n_files || !ids : !n_files || ids)) {
        usage(stderr);
        gc_session_free(files, n_files);
        return GAIT_EXIT_USAGE;
    }
    if (ids && gc_parse_set(ids, idset, sizeof idset)) {
        fprintf(stderr, "gait normative: --ids %s: not a list of ids like 1-42 or 1,3,5-9\n", ids);
        gc_session_free(files, n_files);
        return GAIT_EXIT_USAGE;
    }
    /* every file named must be there (4) and be a file (1) before any
     * work; one that is there but cannot be read is counted and skipped */
    {
        int in = gc_input_files("normative", files, n_files, NULL);
        if (!in && fgdi)
            in = gc_input_file("normative", fgdi, "--fgdi");
        if (!in && st.path && strcmp(st.path, "auto"))
            in = gc_input_file("normative", st.path, "the static trial");
        if (!in && st.sub_path && strcmp(st.sub_path, "auto")) {
            /* the subject file named, read once: one that does not exist
             * (4) or cannot be used (1) is the same for every trial */
            gc_static probe = st;
            probe.path = NULL;
            gait_kin_options po = ko;
            in = gc_static_apply("normative", &probe, &po, NULL);
        }
        if (in) {
            gc_session_free(files, n_files);
            return in;
        }
    }
    gn_builder b;
    memset(&b, 0, sizeof b);
    b.kin = &ko;
    int rc = GAIT_EXIT_OK;
    size_t n_table = 0;
    if (fgdi)
        rc = gn_add_fgdi(&b, fgdi, idset, sizeof idset, &n_table);
    for (int k = 0; k < n_files && rc == GAIT_EXIT_OK; k++) {
        gait_trial *t = NULL;
        gait_error err;
        gait_error_clear(&err);
        if (gait_trial_read(files[k], &t, &err)) {
            fprintf(stderr, "gait normative: %s\n", err.msg);
            b.n_files_failed++;
            continue;
        }
        /* the trial's own standing trial, when asked for */
        gait_kin_options tko;
        int calibrated = 0;
        if (gc_kin_file_options("normative", &ko, &st, files[k], &tko, &calibrated) != 0) {
            fprintf(stderr, "gait normative: %s: used with its own measurements (its static trial "
                            "refused, said above)\n", files[k]);
            tko = ko;
        }
        n_static += (size_t)calibrated;
        b.kin = &tko;
        if (gn_add_trial(&b, t, 0, files[k]))
            rc = GAIT_EXIT_FAIL;
        b.kin = &ko;
        gait_trial_free(t);
    }
    gait_normative ref;
    if (rc == GAIT_EXIT_OK && gn_write(&b, speed, out, &ref))
        rc = GAIT_EXIT_FAIL;
    if (rc == GAIT_EXIT_OK) {
        if (json) {
            printf("{\"out\":");
            gc_json_str(stdout, out);
            printf(",\"speed\":");
            gc_json_str(stdout, speed);
            printf(",\"files\":%d,\"files_failed\":%zu,\"strides\":%zu,\"strides_refused\":%zu,"
                   "\"static_calibrated\":%zu,",
                   fgdi ? 1 : n_files, b.n_files_failed, b.n, b.n_refused, n_static);
            if (fgdi)
                printf("\"table_strides\":%zu,", n_table);
            printf("\"mean_sd_deg\":{");
            for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
                double s = 0;
                for (int p = 0; p < GAIT_DEV_POINTS; p++)
                    s += ref.sd[j][p];
                printf("%s\"%s\":", j ? "," : "", gait_dev_joint_name(j));
                if (ref.joints & (1u << j))
                    printf("%.2f", s / GAIT_DEV_POINTS);
                else
                    printf("null"); /* no pelvic tilt measured */
            }
            printf("}}\n");
        } else {
            if (fgdi)
                printf("%s: %zu strides of the %zu in %s (%zu without all four joints); mean SD",
                       out, b.n, n_table, fgdi, b.n_refused);
            else
                printf("%s: %zu strides of %d files (%zu refused by the plausibility gate, %zu "
                       "files unreadable); mean SD",
                       out, b.n, n_files, b.n_refused, b.n_files_failed);
            for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
                double s = 0;
                for (int p = 0; p < GAIT_DEV_POINTS; p++)
                    s += ref.sd[j][p];
                if (ref.joints & (1u << j))
                    printf(" %s %.1f", gait_dev_joint_name(j), s / GAIT_DEV_POINTS);
                else
                    printf(" %s -", gait_dev_joint_name(j));
            }
            printf(" deg\n");
        }
    }
    gn_free(&b);
    gc_session_free(files, n_files);
    return rc;
}
