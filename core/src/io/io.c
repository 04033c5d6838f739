/* gait_trial_read: dispatch on content, then extension (see gait/io.h). */
#include "gait/io.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait/c3d.h"
#include "gait/kinect.h"
#include "gait/trc.h"
#include "gait/winter.h"
#include "io/ioutil.h"

const char *gait_format_name(gait_file_format f)
{
    switch (f) {
    case GAIT_FORMAT_C3D: return "c3d";
    case GAIT_FORMAT_TRC: return "trc";
    case GAIT_FORMAT_MOT: return "mot";
    case GAIT_FORMAT_WINTER: return "winter";
    case GAIT_FORMAT_KINECT: return "kinect";
    default: return "unknown";
    }
}

static int starts_with_ci(const unsigned char *s, size_t n, const char *p)
{
    size_t m = strlen(p);
    if (n < m)
        return 0;
    for (size_t i = 0; i < m; i++) {
        unsigned char a = s[i], b = (unsigned char)p[i];
        if (a >= 'A' && a <= 'Z')
            a = (unsigned char)(a - 'A' + 'a');
        if (b >= 'A' && b <= 'Z')
            b = (unsigned char)(b - 'A' + 'a');
        if (a != b)
            return 0;
    }
    return 1;
}

static int contains(const unsigned char *s, size_t n, const char *p)
{
    size_t m = strlen(p);
    for (size_t i = 0; i + m <= n; i++)
        if (!memcmp(s + i, p, m))
            return 1;
    return 0;
}

gait_file_format gait_detect_format(const void *head, size_t n, const char *name)
{
    const unsigned char *s = head;
    if (!s)
        n = 0;
    /* C3D: parameter block number then the key 0x50 ('P') */
    if (n >= 2 && s[1] == 0x50 && s[0] >= 1 && s[0] < 0x20)
        return GAIT_FORMAT_C3D;
    if (starts_with_ci(s, n, "PathFileType"))
        return GAIT_FORMAT_TRC;
    size_t lim = n < 4096 ? n : 4096;
    if (starts_with_ci(s, n, "'FRAME'"))
        return GAIT_FORMAT_WINTER;
    if (contains(s, lim, "\nendheader") || contains(s, lim, "\rendheader"))
        return GAIT_FORMAT_MOT;
    if (contains(s, lim, "Foot Left") || contains(s, lim, "FootLeft"))
        return GAIT_FORMAT_KINECT;
    if (name) {
        if (gait_io_has_suffix(name, ".c3d"))
            return GAIT_FORMAT_C3D;
        if (gait_io_has_suffix(name, ".trc"))
            return GAIT_FORMAT_TRC;
        if (gait_io_has_suffix(name, ".mot") || gait_io_has_suffix(name, ".sto"))
            return GAIT_FORMAT_MOT;
        if (gait_io_has_suffix(name, ".csv"))
            return GAIT_FORMAT_KINECT;
    }
    return GAIT_FORMAT_UNKNOWN;
}

/* Unit of a MOT column when inDegrees=yes: forces, positions and torques
 * are not angles. */
static const char *mot_unit(const char *label, int in_degrees)
{
    if (strstr(label, "force_v"))
        return "N";
    if (strstr(label, "force_p") || strstr(label, "_tx") || strstr(label, "_ty") || strstr(label, "_tz"))
        return "m";
    if (strstr(label, "torque") || strstr(label, "moment"))
        return "N m";
    if (strstr(label, "_force"))
        return "N";
    return in_degrees == 1 ? "deg" : "";
}

static int table_to_trial(const gait_table *tb, const char *name, gait_trial **out, gait_error *err)
{
    size_t rows = gait_table_n_rows(tb), cols = gait_table_n_cols(tb);
    int tc = gait_table_find(tb, "time");
    if (tc < 0)
        return gait_error_set(err, GAIT_EFORMAT, "%s: no 'time' column", name);
    if (rows < 2)
        return gait_error_set(err, GAIT_ENODATA, "%s: %zu rows, need at least 2 for a rate", name, rows);
    double t0 = gait_table_value(tb, 0, (size_t)tc), t1 = gait_table_value(tb, rows - 1, (size_t)tc);
    double rate = (double)(rows - 1) / (t1 - t0);
    if (!(rate > 0) || !isfinite(rate))
        return gait_error_set(err, GAIT_EFORMAT, "%s: time column %g..%g gives no rate", name, t0, t1);
    gait_trial *t = NULL;
    int rc = gait_trial_create(&t, rows, 0, rate, err);
    if (rc)
        return rc;
    size_t nch = cols - 1;
    if (nch > GAIT_TRIAL_MAX_ANALOG)
        nch = GAIT_TRIAL_MAX_ANALOG;
    if (nch && (rc = gait_trial_set_analog(t, nch, 1, err)))
        goto fail;
    double *an = gait_trial_analog(t);
    size_t k = 0;
    for (size_t c = 0; c < cols && k < nch; c++) {
        if ((int)c == tc)
            continue;
        const char *lab = gait_table_label(tb, c);
        gait_trial_set_analog_label(t, k, lab, mot_unit(lab, gait_table_in_degrees(tb)), NULL);
        for (size_t r = 0; r < rows; r++)
            an[r * nch + k] = gait_table_value(tb, r, c);
        k++;
    }
    gait_trial_set_start_time(t, t0);
    gait_trial_set_up_axis(t, 1, +1);
    rc = gait_table_to_plates(tb, t, err);
    if (rc == GAIT_ENOTFOUND) {
        rc = GAIT_OK;
        if (err)
            gait_error_clear(err);
    }
    if (rc)
        goto fail;
    gait_trial_set_source(t, "mot");
    gait_trial_set_name(t, gait_io_basename(name));
    *out = t;
    return GAIT_OK;
fail:
    gait_trial_free(t);
    return rc;
}

int gait_trial_read_mem(const void *buf, size_t len, const char *name, gait_trial **out, gait_error *err)
{
    if (!out || (!buf && len))
        return gait_error_set(err, GAIT_EINVAL, "gait_trial_read_mem: NULL argument");
    if (!name)
        name = "(memory)";
    gait_file_format f = gait_detect_format(buf, len, name);
    switch (f) {
    case GAIT_FORMAT_C3D:
        return gait_c3d_read_mem(buf, len, name, out, err);
    case GAIT_FORMAT_TRC:
        return gait_trc_read_mem(buf, len, name, out, err);
    case GAIT_FORMAT_WINTER:
        return gait_winter_read_mem(buf, len, name, out, err);
    case GAIT_FORMAT_KINECT:
        return gait_kinect_read_mem(buf, len, name, out, err);
    case GAIT_FORMAT_MOT: {
        gait_table *tb = NULL;
        int rc = gait_table_read_mem(buf, len, name, &tb, err);
        if (rc)
            return rc;
        rc = table_to_trial(tb, name, out, err);
        gait_table_free(tb);
        return rc;
    }
    default:
        if (len == 0)
            return gait_error_set(err, GAIT_ENODATA, "%s: empty file", name);
        return gait_error_set(err, GAIT_EUNSUPPORTED,
                              "%s: unknown file format (not C3D, TRC, MOT/STO, Winter table or Kinect CSV)", name);
    }
}

int gait_trial_read(const char *path, gait_trial **out, gait_error *err)
{
    if (!path || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_trial_read: NULL argument");
    unsigned char *buf = NULL;
    size_t len = 0;
    int rc = gait_io_slurp(path, GAIT_IO_MAX_FILE_BYTES, &buf, &len, err);
    if (rc)
        return rc;
    gait_trial *t = NULL;
    rc = gait_trial_read_mem(buf, len, path, &t, err);
    free(buf);
    if (rc)
        return rc;
    gait_trial_set_name(t, gait_io_basename(path));
    *out = t;
    return GAIT_OK;
}

int gait_trial_attach_grf(gait_trial *t, const char *grf_path, gait_error *err)
{
    if (!t || !grf_path)
        return gait_error_set(err, GAIT_EINVAL, "gait_trial_attach_grf: NULL argument");
    gait_table *tb = NULL;
    int rc = gait_table_read(grf_path, &tb, err);
    if (rc)
        return rc;
    rc = gait_table_to_plates(tb, t, err);
    if (rc)
        gait_error_prefix(err, "%s: ", grf_path);
    gait_table_free(tb);
    return rc;
}
