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
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "ddsclient.h"
#include "gait/deviation.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "gait/normative.h"
#include "gait/signature.h"
#include "normbuild.h"

#define PER (GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS)

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gait normative --out FILE [--speed NAME] [--json] TRIAL...\n"
            "\n"
            "Builds a normative reference (mean and SD of trunk tilt, hip, knee and ankle\n"
            "angles over the gait cycle) from the strides of healthy walkers' trials\n"
            "(C3D, TRC, Kinect CSV) and writes it as a Schwartz2008.json-layout file for\n"
            "gaitd's normative_file, under speed NAME (default Free: normative_speed).\n"
            "Use it when the capture system is not a marker-based 3D lab (Kinect).\n"
            "  --json   one JSON summary on stdout\n"
            "exit codes: 0 ok, 1 failed (no usable stride, unwritable file), 2 usage\n");
}

int gn_add_trial(gn_builder *b, const gait_trial *t, double until_s, const char *name)
{
    gait_kin_options o;
    gait_kin_options_default(&o);
    gait_kin_result *res = NULL;
    gait_error err;
    gait_error_clear(&err);
    if (gait_kin_analyse_trial(t, &o, &res, &err)) {
        fprintf(stderr, "gait normative: %s: %s\n", name, err.msg);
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
        if (b->n == b->cap) {
            size_t nc = b->cap ? 2 * b->cap : 64;
            double *c = realloc(b->curves, nc * PER * sizeof *c);
            if (!c) {
                gait_kin_result_free(res);
                return -1;
            }
            b->curves = c;
            b->cap = nc;
        }
        gait_dev_curves_from_stride(s, b->curves + b->n * PER);
        b->n++;
    }
    gait_kin_result_free(res);
    return 0;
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
    const char *out = NULL, *speed = "Free";
    int json = 0, n_files = 0;
    char **files = calloc((size_t)argc + 1, sizeof *files);
    if (!files)
        return GAIT_EXIT_FAIL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            free(files);
            return GAIT_EXIT_OK;
        } else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(argv[i], "--speed") && i + 1 < argc) {
            speed = argv[++i];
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
    if (!out || !n_files || !*speed) {
        usage(stderr);
        free(files);
        return GAIT_EXIT_USAGE;
    }
    gn_builder b;
    memset(&b, 0, sizeof b);
    int rc = GAIT_EXIT_OK;
    for (int k = 0; k < n_files && rc == GAIT_EXIT_OK; k++) {
        gait_trial *t = NULL;
        gait_error err;
        gait_error_clear(&err);
        if (gait_trial_read(files[k], &t, &err)) {
            fprintf(stderr, "gait normative: %s\n", err.msg);
            b.n_files_failed++;
            continue;
        }
        if (gn_add_trial(&b, t, 0, files[k]))
            rc = GAIT_EXIT_FAIL;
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
                   "\"mean_sd_deg\":{",
                   n_files, b.n_files_failed, b.n, b.n_refused);
            for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
                double s = 0;
                for (int p = 0; p < GAIT_DEV_POINTS; p++)
                    s += ref.sd[j][p];
                printf("%s\"%s\":%.2f", j ? "," : "", gait_dev_joint_name(j), s / GAIT_DEV_POINTS);
            }
            printf("}}\n");
        } else {
            printf("%s: %zu strides of %d files (%zu refused by the plausibility gate, %zu files "
                   "unreadable); mean SD",
                   out, b.n, n_files, b.n_refused, b.n_files_failed);
            for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
                double s = 0;
                for (int p = 0; p < GAIT_DEV_POINTS; p++)
                    s += ref.sd[j][p];
                printf(" %s %.1f", gait_dev_joint_name(j), s / GAIT_DEV_POINTS);
            }
            printf(" deg\n");
        }
    }
    gn_free(&b);
    free(files);
    return rc;
}
