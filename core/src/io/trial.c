#include "gait/trial.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/ioutil.h"

typedef struct plate {
    gait_force_sample *samples;
    double corners[12];
    int type;
} plate;

struct gait_trial {
    size_t n_frames, n_points;
    double rate, start_time;
    double subject_mass, subject_height; /* NaN unknown */
    gait_trial_measures measures;
    double *xyz;
    char (*labels)[GAIT_LABEL_MAX];
    unsigned char *kinds; /* gait_point_kind per point */
    int up_axis, up_sign;

    size_t n_analog, analog_per_frame;
    double *analog;
    char (*analog_labels)[GAIT_LABEL_MAX];
    char (*analog_units)[16];

    size_t n_plates, plate_samples;
    double plate_rate;
    plate *plates;

    gait_event *events;
    size_t n_events, cap_events;

    char source[256];
    char name[256];
};

static void copy_str(char *dst, size_t cap, const char *src)
{
    if (!src)
        src = "";
    size_t n = strlen(src);
    if (n >= cap)
        n = cap - 1;
    memcpy(dst, src, n);
    dst[n] = '\0';
}

int gait_trial_create(gait_trial **out, size_t n_frames, size_t n_points, double rate_hz,
                      gait_error *err)
{
    if (!out)
        return gait_error_set(err, GAIT_EINVAL, "gait_trial_create: out is NULL");
    if (!(rate_hz > 0.0) || !isfinite(rate_hz))
        return gait_error_set(err, GAIT_EINVAL, "trial: frame rate %g Hz is not positive", rate_hz);
    if (n_frames > GAIT_TRIAL_MAX_FRAMES || n_points > GAIT_TRIAL_MAX_POINTS)
        return gait_error_set(err, GAIT_ERANGE,
                              "trial: %zu frames x %zu points exceeds the limits (%u frames, %u points)",
                              n_frames, n_points, GAIT_TRIAL_MAX_FRAMES, GAIT_TRIAL_MAX_POINTS);
    if (n_points && n_frames > GAIT_TRIAL_MAX_VALUES / 3 / n_points)
        return gait_error_set(err, GAIT_ERANGE, "trial: %zu frames x %zu points is too large",
                              n_frames, n_points);
    gait_trial *t = calloc(1, sizeof *t);
    if (!t)
        return gait_error_set(err, GAIT_ENOMEM, "trial: out of memory");
    t->n_frames = n_frames;
    t->n_points = n_points;
    t->rate = rate_hz;
    t->up_axis = -1;
    t->subject_mass = t->subject_height = NAN;
    gait_trial_measures_unknown(&t->measures);
    t->up_sign = 1;
    size_t nv = n_frames * n_points * 3;
    t->xyz = malloc((nv ? nv : 1) * sizeof *t->xyz);
    t->labels = calloc(n_points ? n_points : 1, sizeof *t->labels);
    t->kinds = calloc(n_points ? n_points : 1, 1);
    if (!t->xyz || !t->labels || !t->kinds) {
        gait_trial_free(t);
        return gait_error_set(err, GAIT_ENOMEM, "trial: out of memory for %zu values", nv);
    }
    for (size_t i = 0; i < nv; i++)
        t->xyz[i] = NAN;
    for (size_t i = 0; i < n_points; i++)
        snprintf(t->labels[i], GAIT_LABEL_MAX, "P%zu", i + 1);
    *out = t;
    return GAIT_OK;
}

static void free_plates(gait_trial *t)
{
    if (t->plates)
        for (size_t i = 0; i < t->n_plates; i++)
            free(t->plates[i].samples);
    free(t->plates);
    t->plates = NULL;
    t->n_plates = 0;
}

void gait_trial_free(gait_trial *t)
{
    if (!t)
        return;
    free(t->xyz);
    free(t->labels);
    free(t->kinds);
    free(t->analog);
    free(t->analog_labels);
    free(t->analog_units);
    free_plates(t);
    free(t->events);
    free(t);
}

int gait_trial_clone(const gait_trial *t, gait_trial **out, gait_error *err)
{
    return gait_trial_clone_points(t, 0, out, err);
}

int gait_trial_clone_points(const gait_trial *t, size_t n_extra, gait_trial **out,
                            gait_error *err)
{
    if (!t || !out)
        return gait_error_set(err, GAIT_EINVAL, "gait_trial_clone: NULL argument");
    if (n_extra > GAIT_TRIAL_MAX_POINTS)
        return gait_error_set(err, GAIT_ERANGE, "gait_trial_clone: %zu extra points", n_extra);
    gait_trial *c = NULL;
    const size_t np = t->n_points + n_extra;
    int rc = gait_trial_create(&c, t->n_frames, np, t->rate, err);
    if (rc)
        return rc;
    if (n_extra == 0)
        memcpy(c->xyz, t->xyz, t->n_frames * t->n_points * 3 * sizeof *t->xyz);
    else
        for (size_t f = 0; f < t->n_frames; f++)
            memcpy(c->xyz + f * np * 3, t->xyz + f * t->n_points * 3,
                   t->n_points * 3 * sizeof *t->xyz);
    memcpy(c->labels, t->labels, t->n_points * sizeof *t->labels);
    if (t->n_points)
        memcpy(c->kinds, t->kinds, t->n_points);
    c->start_time = t->start_time;
    c->subject_mass = t->subject_mass;
    c->subject_height = t->subject_height;
    c->measures = t->measures;
    c->up_axis = t->up_axis;
    c->up_sign = t->up_sign;
    if (t->n_analog && (rc = gait_trial_set_analog(c, t->n_analog, t->analog_per_frame, err)))
        goto fail;
    if (t->n_analog) {
        memcpy(c->analog, t->analog, t->n_frames * t->analog_per_frame * t->n_analog * sizeof(double));
        memcpy(c->analog_labels, t->analog_labels, t->n_analog * sizeof *t->analog_labels);
        memcpy(c->analog_units, t->analog_units, t->n_analog * sizeof *t->analog_units);
    }
    if (t->n_plates && (rc = gait_trial_set_plates(c, t->n_plates, t->plate_samples, t->plate_rate, err)))
        goto fail;
    for (size_t p = 0; p < t->n_plates; p++) {
        memcpy(c->plates[p].samples, t->plates[p].samples, t->plate_samples * sizeof(gait_force_sample));
        memcpy(c->plates[p].corners, t->plates[p].corners, sizeof c->plates[p].corners);
        c->plates[p].type = t->plates[p].type;
    }
    for (size_t i = 0; i < t->n_events; i++)
        if ((rc = gait_trial_add_event(c, &t->events[i], err)))
            goto fail;
    memcpy(c->source, t->source, sizeof c->source);
    memcpy(c->name, t->name, sizeof c->name);
    *out = c;
    return GAIT_OK;
fail:
    gait_trial_free(c);
    return rc;
}

size_t gait_trial_n_frames(const gait_trial *t) { return t ? t->n_frames : 0; }
size_t gait_trial_n_points(const gait_trial *t) { return t ? t->n_points : 0; }
double gait_trial_rate(const gait_trial *t) { return t ? t->rate : 0.0; }
double gait_trial_start_time(const gait_trial *t) { return t ? t->start_time : 0.0; }

void gait_trial_set_subject(gait_trial *t, double mass_kg, double height_m)
{
    if (!t)
        return;
    t->subject_mass = gait_io_plausible_mass(mass_kg);
    t->subject_height = gait_io_plausible_height(height_m);
}

void gait_trial_subject(const gait_trial *t, double *mass_kg, double *height_m)
{
    if (mass_kg)
        *mass_kg = t ? t->subject_mass : NAN;
    if (height_m)
        *height_m = t ? t->subject_height : NAN;
}
void gait_trial_measures_unknown(gait_trial_measures *m)
{
    if (!m)
        return;
    for (int s = 0; s < 2; s++)
        m->leg_length_m[s] = m->knee_width_m[s] = m->ankle_width_m[s] = NAN;
    m->marker_diameter_m = NAN;
}

static double within(double v, double lo, double hi)
{
    return v >= lo && v <= hi ? v : NAN;
}

void gait_trial_set_measures(gait_trial *t, const gait_trial_measures *m)
{
    if (!t)
        return;
    if (!m) {
        gait_trial_measures_unknown(&t->measures);
        return;
    }
    for (int s = 0; s < 2; s++) {
        t->measures.leg_length_m[s] = within(m->leg_length_m[s], 0.3, 1.4);
        t->measures.knee_width_m[s] = within(m->knee_width_m[s], 0.04, 0.25);
        t->measures.ankle_width_m[s] = within(m->ankle_width_m[s], 0.03, 0.20);
    }
    t->measures.marker_diameter_m = within(m->marker_diameter_m, 0.003, 0.05);
}

void gait_trial_measures_get(const gait_trial *t, gait_trial_measures *out)
{
    if (!out)
        return;
    if (t)
        *out = t->measures;
    else
        gait_trial_measures_unknown(out);
}

void gait_trial_set_start_time(gait_trial *t, double s)
{
    if (t)
        t->start_time = s;
}

int gait_trial_set_label(gait_trial *t, size_t point, const char *label, gait_error *err)
{
    if (!t || !label || point >= t->n_points)
        return gait_error_set(err, GAIT_EINVAL, "trial: point %zu out of range", point);
    /* Labels are stored trimmed: C3D pads them with blanks. */
    while (*label == ' ')
        label++;
    size_t n = strlen(label);
    while (n && (label[n - 1] == ' ' || label[n - 1] == '\0'))
        n--;
    if (n >= GAIT_LABEL_MAX)
        n = GAIT_LABEL_MAX - 1;
    memcpy(t->labels[point], label, n);
    t->labels[point][n] = '\0';
    return GAIT_OK;
}

const char *gait_trial_label(const gait_trial *t, size_t point)
{
    return (t && point < t->n_points) ? t->labels[point] : NULL;
}

static int ieq(const char *a, const char *b)
{
    for (; *a && *b; a++, b++)
        if (tolower((unsigned char)*a) != tolower((unsigned char)*b))
            return 0;
    return *a == *b;
}

int gait_trial_find(const gait_trial *t, const char *label)
{
    if (!t || !label)
        return GAIT_EINVAL;
    for (size_t i = 0; i < t->n_points; i++)
        if (ieq(t->labels[i], label))
            return (int)i;
    for (size_t i = 0; i < t->n_points; i++) {
        const char *c = strrchr(t->labels[i], ':');
        if (c && ieq(c + 1, label))
            return (int)i;
    }
    return GAIT_ENOTFOUND;
}

void gait_trial_set_point_kind(gait_trial *t, size_t point, gait_point_kind kind)
{
    if (t && point < t->n_points && (int)kind >= GAIT_POINT_MARKER && (int)kind <= GAIT_POINT_SCALAR)
        t->kinds[point] = (unsigned char)kind;
}

gait_point_kind gait_trial_point_kind(const gait_trial *t, size_t point)
{
    return (t && point < t->n_points) ? (gait_point_kind)t->kinds[point] : GAIT_POINT_MARKER;
}

double *gait_trial_xyz(gait_trial *t) { return t ? t->xyz : NULL; }
const double *gait_trial_xyz_const(const gait_trial *t) { return t ? t->xyz : NULL; }

const double *gait_trial_point(const gait_trial *t, size_t frame, size_t point)
{
    if (!t || frame >= t->n_frames || point >= t->n_points)
        return NULL;
    return t->xyz + (frame * t->n_points + point) * 3;
}

void gait_trial_set_up_axis(gait_trial *t, int axis, int sign)
{
    if (!t)
        return;
    t->up_axis = (axis >= 0 && axis <= 2) ? axis : -1;
    t->up_sign = sign < 0 ? -1 : 1;
}

int gait_trial_up_axis(const gait_trial *t, int *sign)
{
    if (sign)
        *sign = t ? t->up_sign : 1;
    return t ? t->up_axis : -1;
}

int gait_trial_set_analog(gait_trial *t, size_t n_channels, size_t samples_per_frame, gait_error *err)
{
    if (!t)
        return gait_error_set(err, GAIT_EINVAL, "trial: NULL");
    if (n_channels > GAIT_TRIAL_MAX_ANALOG || samples_per_frame > 1000 ||
        (n_channels && samples_per_frame == 0))
        return gait_error_set(err, GAIT_ERANGE, "trial: %zu analog channels x %zu samples per frame exceeds the limits",
                              n_channels, samples_per_frame);
    size_t per = n_channels * samples_per_frame;
    if (per && t->n_frames > GAIT_TRIAL_MAX_VALUES / per)
        return gait_error_set(err, GAIT_ERANGE, "trial: analog data of %zu frames x %zu values is too large",
                              t->n_frames, per);
    size_t nv = t->n_frames * per;
    double *a = calloc(nv ? nv : 1, sizeof *a);
    char(*lab)[GAIT_LABEL_MAX] = calloc(n_channels ? n_channels : 1, sizeof *lab);
    char(*unit)[16] = calloc(n_channels ? n_channels : 1, sizeof *unit);
    if (!a || !lab || !unit) {
        free(a);
        free(lab);
        free(unit);
        return gait_error_set(err, GAIT_ENOMEM, "trial: out of memory for analog data");
    }
    for (size_t i = 0; i < n_channels; i++)
        snprintf(lab[i], GAIT_LABEL_MAX, "A%zu", i + 1);
    free(t->analog);
    free(t->analog_labels);
    free(t->analog_units);
    t->analog = a;
    t->analog_labels = lab;
    t->analog_units = unit;
    t->n_analog = n_channels;
    t->analog_per_frame = samples_per_frame;
    return GAIT_OK;
}

size_t gait_trial_n_analog(const gait_trial *t) { return t ? t->n_analog : 0; }
size_t gait_trial_analog_per_frame(const gait_trial *t) { return t ? t->analog_per_frame : 0; }
double *gait_trial_analog(gait_trial *t) { return t ? t->analog : NULL; }
const double *gait_trial_analog_const(const gait_trial *t) { return t ? t->analog : NULL; }

int gait_trial_set_analog_label(gait_trial *t, size_t ch, const char *label, const char *unit,
                                gait_error *err)
{
    if (!t || ch >= t->n_analog)
        return gait_error_set(err, GAIT_EINVAL, "trial: analog channel %zu out of range", ch);
    if (label) {
        while (*label == ' ')
            label++;
        copy_str(t->analog_labels[ch], GAIT_LABEL_MAX, label);
        for (size_t n = strlen(t->analog_labels[ch]); n && t->analog_labels[ch][n - 1] == ' '; n--)
            t->analog_labels[ch][n - 1] = '\0';
    }
    if (unit) {
        while (*unit == ' ')
            unit++;
        copy_str(t->analog_units[ch], 16, unit);
        for (size_t n = strlen(t->analog_units[ch]); n && t->analog_units[ch][n - 1] == ' '; n--)
            t->analog_units[ch][n - 1] = '\0';
    }
    return GAIT_OK;
}

const char *gait_trial_analog_label(const gait_trial *t, size_t ch)
{
    return (t && ch < t->n_analog) ? t->analog_labels[ch] : NULL;
}

const char *gait_trial_analog_unit(const gait_trial *t, size_t ch)
{
    return (t && ch < t->n_analog) ? t->analog_units[ch] : NULL;
}

int gait_trial_set_plates(gait_trial *t, size_t n_plates, size_t n_samples, double rate_hz, gait_error *err)
{
    if (!t)
        return gait_error_set(err, GAIT_EINVAL, "trial: NULL");
    if (n_plates > GAIT_TRIAL_MAX_PLATES || n_samples > GAIT_TRIAL_MAX_VALUES / 8 ||
        (n_plates && !(rate_hz > 0.0)))
        return gait_error_set(err, GAIT_ERANGE, "trial: %zu force plates x %zu samples at %g Hz is out of limits",
                              n_plates, n_samples, rate_hz);
    plate *p = calloc(n_plates ? n_plates : 1, sizeof *p);
    if (!p)
        return gait_error_set(err, GAIT_ENOMEM, "trial: out of memory for force plates");
    for (size_t i = 0; i < n_plates; i++) {
        p[i].samples = calloc(n_samples ? n_samples : 1, sizeof *p[i].samples);
        if (!p[i].samples) {
            for (size_t j = 0; j < i; j++)
                free(p[j].samples);
            free(p);
            return gait_error_set(err, GAIT_ENOMEM, "trial: out of memory for force plates");
        }
        for (size_t k = 0; k < n_samples; k++)
            for (int c = 0; c < 3; c++)
                p[i].samples[k].cop[c] = NAN;
        for (int c = 0; c < 12; c++)
            p[i].corners[c] = NAN;
    }
    free_plates(t);
    t->plates = p;
    t->n_plates = n_plates;
    t->plate_samples = n_samples;
    t->plate_rate = rate_hz;
    return GAIT_OK;
}

size_t gait_trial_n_plates(const gait_trial *t) { return t ? t->n_plates : 0; }
size_t gait_trial_plate_samples(const gait_trial *t) { return t ? t->plate_samples : 0; }
double gait_trial_plate_rate(const gait_trial *t) { return t ? t->plate_rate : 0.0; }

gait_force_sample *gait_trial_plate(gait_trial *t, size_t plate_i)
{
    return (t && plate_i < t->n_plates) ? t->plates[plate_i].samples : NULL;
}

const gait_force_sample *gait_trial_plate_const(const gait_trial *t, size_t plate_i)
{
    return (t && plate_i < t->n_plates) ? t->plates[plate_i].samples : NULL;
}

double *gait_trial_plate_corners(gait_trial *t, size_t plate_i)
{
    return (t && plate_i < t->n_plates) ? t->plates[plate_i].corners : NULL;
}

const double *gait_trial_plate_corners_const(const gait_trial *t, size_t plate_i)
{
    return (t && plate_i < t->n_plates) ? t->plates[plate_i].corners : NULL;
}

int gait_plate_frame(const double corners[12], double R[9], double centre[3])
{
    if (!corners || !R || !centre)
        return GAIT_EINVAL;
    const double *cn = corners;
    double x[3], y[3], z[3];
    for (int i = 0; i < 3; i++) {
        x[i] = cn[i] - cn[3 + i]; /* c1 - c2 */
        y[i] = cn[i] - cn[9 + i]; /* c1 - c4 */
    }
    double nx = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    double ny = sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
    if (!(nx > 0) || !(ny > 0) || !isfinite(nx + ny) || !isfinite(cn[6] + cn[7] + cn[8]))
        return GAIT_EINVAL;
    for (int i = 0; i < 3; i++) {
        x[i] /= nx;
        y[i] /= ny;
    }
    z[0] = x[1] * y[2] - x[2] * y[1];
    z[1] = x[2] * y[0] - x[0] * y[2];
    z[2] = x[0] * y[1] - x[1] * y[0];
    double nz = sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
    if (!(nz > 1e-6))
        return GAIT_EINVAL;
    for (int i = 0; i < 3; i++) {
        R[3 * i] = x[i];
        R[3 * i + 1] = y[i];
        R[3 * i + 2] = z[i] / nz;
        centre[i] = 0.5 * (cn[i] + cn[6 + i]);
    }
    return GAIT_OK;
}

void gait_trial_set_plate_type(gait_trial *t, size_t plate_i, int type)
{
    if (t && plate_i < t->n_plates)
        t->plates[plate_i].type = type;
}

int gait_trial_plate_type(const gait_trial *t, size_t plate_i)
{
    return (t && plate_i < t->n_plates) ? t->plates[plate_i].type : 0;
}

int gait_trial_add_event(gait_trial *t, const gait_event *ev, gait_error *err)
{
    if (!t || !ev)
        return gait_error_set(err, GAIT_EINVAL, "trial: NULL event");
    if (!isfinite(ev->time_s))
        return gait_error_set(err, GAIT_ENONFINITE, "trial: event '%s' has a non-finite time", ev->label);
    if (t->n_events >= GAIT_TRIAL_MAX_EVENTS)
        return gait_error_set(err, GAIT_ERANGE, "trial: more than %u events", GAIT_TRIAL_MAX_EVENTS);
    if (t->n_events == t->cap_events) {
        size_t cap = t->cap_events ? t->cap_events * 2 : 16;
        gait_event *e = realloc(t->events, cap * sizeof *e);
        if (!e)
            return gait_error_set(err, GAIT_ENOMEM, "trial: out of memory for events");
        t->events = e;
        t->cap_events = cap;
    }
    t->events[t->n_events] = *ev;
    t->events[t->n_events].label[GAIT_LABEL_MAX - 1] = '\0';
    t->n_events++;
    return GAIT_OK;
}

size_t gait_trial_n_events(const gait_trial *t) { return t ? t->n_events : 0; }

const gait_event *gait_trial_event(const gait_trial *t, size_t i)
{
    return (t && i < t->n_events) ? &t->events[i] : NULL;
}

static int cmp_event(const void *a, const void *b)
{
    double ta = ((const gait_event *)a)->time_s, tb = ((const gait_event *)b)->time_s;
    return (ta > tb) - (ta < tb);
}

void gait_trial_sort_events(gait_trial *t)
{
    if (t && t->n_events > 1)
        qsort(t->events, t->n_events, sizeof *t->events, cmp_event);
}

void gait_trial_set_source(gait_trial *t, const char *source)
{
    if (t)
        copy_str(t->source, sizeof t->source, source);
}

const char *gait_trial_source(const gait_trial *t) { return t ? t->source : ""; }

void gait_trial_set_name(gait_trial *t, const char *name)
{
    if (t)
        copy_str(t->name, sizeof t->name, name);
}

const char *gait_trial_name(const gait_trial *t) { return t ? t->name : ""; }
