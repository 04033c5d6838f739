#include "config.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gait/error.h"

/* The offset of a field that has the type its option is read and written
 * as (long, double, int, char[]): a mismatch does not compile (an int
 * field written as a long clobbers its neighbour). */
#define OFF_AS(f, T)                                                                    \
    (offsetof(gd_config, f) +                                                           \
     0 * sizeof(struct { int type_ok : _Generic(((gd_config *) 0)->f, T: 1, default: -1); }))
#define SZ(f) sizeof(((gd_config *) 0)->f)

static const gd_option options[] = {
    { "domain_id", "dds", GD_OPT_INT, OFF_AS(domain_id, long), 0, 0, 232, "0",
      "DDS domain id of the participant" },
    { "daemon_id", "dds", GD_OPT_STRING, OFF_AS(daemon_id, char *), SZ(daemon_id), 1, 63, "gaitd",
      "key of this daemon's DaemonStatus (id rule of proto/README.md)" },

    { "receive_nice", "dds", GD_OPT_INT, OFF_AS(receive_nice, long), 0, -20, 19, "-5",
      "nice value of Cyclone DDS's receive and event threads (recv, recvUC, tev: they "
      "receive and acknowledge the frames), ahead of the analysis; below the process's own "
      "it needs CAP_SYS_NICE or an RLIMIT_NICE (systemd LimitNICE=), else they stay and "
      "gaitd says so" },

    { "state_dir", "daemon", GD_OPT_STRING, OFF_AS(state_dir, char *), SZ(state_dir), 1, GD_PATH_MAX - 1,
      "/var/lib/gaitid",
      "directory of the gallery store; $STATE_DIRECTORY (systemd) replaces the default" },
    { "store_file", "daemon", GD_OPT_STRING, OFF_AS(store_file, char *), SZ(store_file), 1, 63, "gallery.db",
      "SQLite file of the gallery in state_dir (with its -wal and -shm files)" },
    { "store_max_mb", "daemon", GD_OPT_INT, OFF_AS(store_max_mb, long), 0, 0, 1048576, "0",
      "cap on the gallery store's file, MiB (0: the disk's room only); at the cap, as on a "
      "full disk, an enrollment is refused with STATUS_LIMIT and stores nothing, until "
      "deletes or more room" },
    { "audit_retention_days", "daemon", GD_OPT_INT, OFF_AS(audit_retention_days, long), 0, 0, 36500, "90",
      "audit records (enroll, delete, identify) older than this are deleted, oldest first "
      "(0: kept for ever); a live stream adds an identify record whenever the walker it "
      "recognises changes, an identify request one each" },
    { "gallery_query_delete", "daemon", GD_OPT_BOOL, OFF_AS(gallery_query_delete, int), 0, 0, 1, "true",
      "a deletion also through GalleryQuery (GALLERY_DELETE, the older form) besides "
      "gait/v1/GalleryDelete; false where DDS Security separates who may erase subjects "
      "(the kit's admin role): an operator then lists and shows, and cannot delete" },
    { "workers", "daemon", GD_OPT_INT, OFF_AS(workers, long), 0, 1, 64, "3",
      "worker threads (stride analysis, identification, requests); 3 on 2 cores: a stride's "
      "urgent work starts while two run other streams' frames" },
    { "log_level", "daemon", GD_OPT_STRING, OFF_AS(log_level, char *), SZ(log_level), 1, 15, "info",
      "err, warning, notice, info or debug" },
    { "log_burst", "daemon", GD_OPT_INT, OFF_AS(log_burst, long), 0, 1, 1000, "10",
      "messages about bad client input allowed per log_interval_ms and kind" },
    { "log_interval_ms", "daemon", GD_OPT_INT, OFF_AS(log_interval_ms, long), 0, 100, 3600000, "10000",
      "window of the bad-input log rate limit, ms" },
    { "status_period_ms", "daemon", GD_OPT_INT, OFF_AS(status_period_ms, long), 0, 100, 60000, "1000",
      "DaemonStatus publication period, ms" },
    { "shutdown_timeout_ms", "daemon", GD_OPT_INT, OFF_AS(shutdown_timeout_ms, long), 0, 100, 4000, "3000",
      "time allowed to finish work in progress at SIGTERM before it is dropped, ms" },

    { "max_streams", "limits", GD_OPT_INT, OFF_AS(max_streams, long), 0, 1, 4096, "256",
      "capture streams served at once; further streams are refused (too_many_streams)" },
    { "max_frame_rate", "limits", GD_OPT_DOUBLE, OFF_AS(max_frame_rate, double), 0, 1, 2000, "250",
      "frames per second accepted per stream (nominal rate, and the rate of their send times); more is dropped (rate)" },
    { "queue_depth", "limits", GD_OPT_INT, OFF_AS(queue_depth, long), 0, 8, 65536, "256",
      "frames waiting for analysis per stream; beyond it frames are dropped (queue_full)" },
    { "request_queue", "limits", GD_OPT_INT, OFF_AS(request_queue, long), 0, 1, 1024, "64",
      "requests waiting for a worker; beyond it requests are refused (limit)" },
    { "max_request_strides", "limits", GD_OPT_INT, OFF_AS(max_request_strides, long), 0, 1, 32, "32",
      "strides accepted in one EnrollRequest or IdentifyRequest" },
    { "max_clients", "limits", GD_OPT_INT, OFF_AS(max_clients, long), 0, 1, 1024, "64",
      "client ids with requests outstanding (reader resource limit)" },
    { "reply_cache", "limits", GD_OPT_INT, OFF_AS(reply_cache, long), 0, 16, 4096, "256",
      "replies kept for late-joining reply readers before they are unregistered" },

    { "top_k", "identify", GD_OPT_INT, OFF_AS(top_k, long), 0, 1, 10, "5",
      "candidates in results and replies (a request may ask for fewer)" },
    { "target_fmr", "identify", GD_OPT_DOUBLE, OFF_AS(target_fmr, double), 0, 1e-6, 0.5, "0.01",
      "open-set false-match rate the acceptance threshold is calibrated for" },
    { "fusion_strides", "identify", GD_OPT_INT, OFF_AS(fusion_strides, long), 0, 1, 32, "4",
      "consecutive strides of a stream fused for a live decision" },
    { "rescore_strides", "identify", GD_OPT_INT, OFF_AS(rescore_strides, long), 0, 0, 32, "8",
      "strides at a stream's start, answered at once with the body dimensions of its frames so far "
      "(not final), answered again with the whole walk's (final, rescored): at the stream's end, or "
      "once its 6.5 s buffer is full; 0: every result final at once" },
    { "rescore_pool", "identify", GD_OPT_INT, OFF_AS(rescore_pool, long), 0, 0, 4096, "64",
      "strides held for rescoring over all streams (85 kB each, allocated at start); a stream "
      "that finds none free is rescored with the frames it has and answers the rest at once" },
    { "result_latency_ms", "identify", GD_OPT_INT, OFF_AS(result_latency_ms, long), 0, 10, 60000, "500",
      "latency budget of a kinematic result after its stride ends; later ones are counted late" },
    { "kinetics", "identify", GD_OPT_BOOL, OFF_AS(kinetics, int), 0, 0, 1, "true",
      "each result carries its stride's inverse dynamics (IdentifyResult.kinetics: about 50 us a "
      "stride at 100 Hz, 15 us at 30 Hz); false: NaN, not computed" },
    { "refine", "identify", GD_OPT_BOOL, OFF_AS(refine, int), 0, 0, 1, "true",
      "publish a refined result (revision 1) after fitting the stream's body model (StreamInfo: 5 or 7 links, a prosthesis) to each stride" },
    { "refine_queue", "identify", GD_OPT_INT, OFF_AS(refine_queue, long), 0, 1, 1024, "32",
      "strides waiting for the model fit; when full a new stride is not refined (its kinematic result is final)" },
    { "refine_max_cpu_pressure", "identify", GD_OPT_DOUBLE, OFF_AS(refine_max_cpu_pressure, double), 0, 0, 1,
      "0.1",
      "a model fit starts only while the share of time tasks waited for a CPU "
      "(/proc/pressure/cpu, some) stays below this: the fits are shed under load; 1: never" },
    { "refine_max_delay_ms", "identify", GD_OPT_INT, OFF_AS(refine_max_delay_ms, long), 0, 100, 600000,
      "2000",
      "a stride whose model fit has not started this long after its kinematic result is "
      "published final without the fit (shed), so that a loaded machine still completes every result" },
    { "refine_stance_knee_held", "identify", GD_OPT_BOOL, OFF_AS(refine_stance_knee_held, int), 0, 0, 1,
      "false",
      "the model fit's reference holds the stance knee's flexion between its keyframes (closer "
      "paths, no stride at the fine control rate, but the masses less well determined); "
      "false: the paper's reduction" },
    { "min_stride_quality", "identify", GD_OPT_DOUBLE, OFF_AS(min_stride_quality, double), 0, 0, 1, "0.5",
      "strides of lower quality are refused (stride_quality)" },
    { "foot_flat", "identify", GD_OPT_BOOL, OFF_AS(foot_flat, int), 0, 0, 1, "false",
      "streams without heel points: each foot's ankle-to-toe line levelled at mid-stance, as "
      "`gait report --foot-flat` does (take the same choice there); a foot never flat reads as flat" },
    { "normative_file", "identify", GD_OPT_STRING, OFF_AS(normative_file, char *), SZ(normative_file), 0,
      GD_PATH_MAX - 1, "",
      "deviation reference, Schwartz 2008 JSON (or `gait normative` of healthy walkers); "
      "empty: none" },
    { "normative_speed", "identify", GD_OPT_STRING, OFF_AS(normative_speed, char *), SZ(normative_speed), 1,
      15, "Free", "speed band of normative_file: VerySlow, Slow, Free, Fast, VeryFast" },

    { "enroll_strides", "enroll", GD_OPT_INT, OFF_AS(enroll_strides, long), 0, 1, 32, "6",
      "good strides collected from a live stream for one enrollment (at most max_request_strides)" },
    { "enroll_timeout_ms", "enroll", GD_OPT_INT, OFF_AS(enroll_timeout_ms, long), 0, 1000, 600000, "60000",
      "time allowed to collect them, ms" },
    { "max_templates", "enroll", GD_OPT_INT, OFF_AS(max_templates, long), 0, 1, 1000, "64",
      "templates kept per subject (oldest dropped beyond it)" },
    { "max_subjects", "enroll", GD_OPT_INT, OFF_AS(max_subjects, long), 0, 1, 10000000, "100000",
      "subjects the gallery holds at most; an enrollment of a new subject beyond it is refused "
      "(STATUS_LIMIT, nothing stored, counted request_limit); the enrolled ones may still add "
      "templates, and deletes make room" },
};

const gd_option *gd_config_options(size_t *n)
{
    *n = sizeof options / sizeof options[0];
    return options;
}

const gd_option *gd_config_find(const char *name)
{
    for (size_t i = 0; i < sizeof options / sizeof options[0]; i++)
        if (!strcmp(options[i].name, name))
            return &options[i];
    return NULL;
}

static int set_option(gd_config *c, const gd_option *o, const char *value, char *msg, size_t cap)
{
    char *p = (char *) c + o->offset;
    switch (o->type) {
    case GD_OPT_INT: {
        char *end;
        errno = 0;
        long long v = strtoll(value, &end, 10);
        if (errno || end == value || *end) {
            snprintf(msg, cap, "%s: '%s' is not an integer", o->name, value);
            return GAIT_EINVAL;
        }
        if ((double) v < o->min || (double) v > o->max) {
            snprintf(msg, cap, "%s: %lld is out of bounds [%.0f, %.0f]", o->name, v, o->min, o->max);
            return GAIT_ERANGE;
        }
        *(long *) (void *) p = (long) v;
        return 0;
    }
    case GD_OPT_DOUBLE: {
        char *end;
        errno = 0;
        double v = strtod(value, &end);
        if (errno || end == value || *end || !isfinite(v)) {
            snprintf(msg, cap, "%s: '%s' is not a finite number", o->name, value);
            return GAIT_EINVAL;
        }
        if (v < o->min || v > o->max) {
            snprintf(msg, cap, "%s: %g is out of bounds [%g, %g]", o->name, v, o->min, o->max);
            return GAIT_ERANGE;
        }
        *(double *) (void *) p = v;
        return 0;
    }
    case GD_OPT_BOOL:
        if (!strcmp(value, "true") || !strcmp(value, "yes") || !strcmp(value, "on") ||
            !strcmp(value, "1"))
            *(int *) (void *) p = 1;
        else if (!strcmp(value, "false") || !strcmp(value, "no") || !strcmp(value, "off") ||
                 !strcmp(value, "0"))
            *(int *) (void *) p = 0;
        else {
            snprintf(msg, cap, "%s: '%s' is not a boolean (true/false)", o->name, value);
            return GAIT_EINVAL;
        }
        return 0;
    case GD_OPT_STRING: {
        size_t n = strlen(value);
        if ((double) n < o->min || (double) n > o->max || n >= o->size) {
            snprintf(msg, cap, "%s: length %zu is out of bounds [%.0f, %.0f]", o->name, n, o->min,
                     o->max);
            return GAIT_ERANGE;
        }
        for (size_t i = 0; i < n; i++)
            if ((unsigned char) value[i] < 0x20) {
                snprintf(msg, cap, "%s: control character in the value", o->name);
                return GAIT_EINVAL;
            }
        memcpy(p, value, n + 1);
        return 0;
    }
    }
    return GAIT_EINVAL;
}

void gd_config_default(gd_config *c)
{
    char msg[256];
    memset(c, 0, sizeof *c);
    for (size_t i = 0; i < sizeof options / sizeof options[0]; i++) {
        int rc = set_option(c, &options[i], options[i].def, msg, sizeof msg);
        (void) rc; /* defaults are in bounds (tested) */
    }
}

int gd_config_set(gd_config *c, const char *name, const char *value, char *msg, size_t cap)
{
    const gd_option *o = gd_config_find(name);
    if (!o) {
        snprintf(msg, cap, "unknown option '%s'", name);
        return GAIT_ENOTFOUND;
    }
    return set_option(c, o, value, msg, cap);
}

static char *trim(char *s)
{
    while (isspace((unsigned char) *s))
        s++;
    size_t n = strlen(s);
    while (n && isspace((unsigned char) s[n - 1]))
        s[--n] = '\0';
    return s;
}

#define GD_CONFIG_MAX_BYTES (1u << 20)
#define GD_LINE_MAX 4096

int gd_config_parse(gd_config *c, const char *text, size_t len, const char *name, char *msg,
                    size_t cap)
{
    char section[64] = "";
    char line[GD_LINE_MAX];
    size_t lineno = 0, i = 0;
    if (len > GD_CONFIG_MAX_BYTES) {
        snprintf(msg, cap, "%s: larger than %u bytes", name, GD_CONFIG_MAX_BYTES);
        return GAIT_ERANGE;
    }
    while (i < len) {
        size_t j = i;
        while (j < len && text[j] != '\n')
            j++;
        lineno++;
        if (j - i >= sizeof line) {
            snprintf(msg, cap, "%s:%zu: line too long", name, lineno);
            return GAIT_EFORMAT;
        }
        memcpy(line, text + i, j - i);
        line[j - i] = '\0';
        i = j + 1;
        char *s = trim(line);
        if (!*s || *s == '#' || *s == ';')
            continue;
        if (*s == '[') {
            char *e = strchr(s, ']');
            if (!e || e[1] != '\0') {
                snprintf(msg, cap, "%s:%zu: malformed section header", name, lineno);
                return GAIT_EFORMAT;
            }
            *e = '\0';
            char *sec = trim(s + 1);
            int known = 0;
            for (size_t k = 0; k < sizeof options / sizeof options[0]; k++)
                if (!strcmp(options[k].section, sec))
                    known = 1;
            if (!known || strlen(sec) >= sizeof section) {
                snprintf(msg, cap, "%s:%zu: unknown section [%s]", name, lineno, sec);
                return GAIT_ENOTFOUND;
            }
            strcpy(section, sec);
            continue;
        }
        char *eq = strchr(s, '=');
        if (!eq) {
            snprintf(msg, cap, "%s:%zu: expected 'key = value'", name, lineno);
            return GAIT_EFORMAT;
        }
        *eq = '\0';
        char *key = trim(s), *val = trim(eq + 1);
        size_t vn = strlen(val);
        if (vn >= 2 && val[0] == '"' && val[vn - 1] == '"') {
            val[vn - 1] = '\0';
            val++;
        }
        const gd_option *o = gd_config_find(key);
        if (!o) {
            snprintf(msg, cap, "%s:%zu: unknown option '%s'", name, lineno, key);
            return GAIT_ENOTFOUND;
        }
        if (strcmp(o->section, section)) {
            snprintf(msg, cap, "%s:%zu: option '%s' belongs in section [%s]", name, lineno, key,
                     o->section);
            return GAIT_EFORMAT;
        }
        char m[256];
        int rc = set_option(c, o, val, m, sizeof m);
        if (rc) {
            snprintf(msg, cap, "%s:%zu: %s", name, lineno, m);
            return rc;
        }
    }
    return 0;
}

int gd_config_load(gd_config *c, const char *path, char *msg, size_t cap)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        int e = errno;
        snprintf(msg, cap, "%s: %s", path, strerror(e));
        return gait_errno_code(e);
    }
    char *buf = malloc(GD_CONFIG_MAX_BYTES + 1);
    if (!buf) {
        fclose(f);
        snprintf(msg, cap, "%s: out of memory", path);
        return GAIT_ENOMEM;
    }
    size_t n = fread(buf, 1, GD_CONFIG_MAX_BYTES + 1, f);
    int err = ferror(f);
    fclose(f);
    int rc;
    if (err) {
        snprintf(msg, cap, "%s: read error", path);
        rc = GAIT_EIO;
    } else if (memchr(buf, '\0', n)) {
        snprintf(msg, cap, "%s: NUL byte in the file", path);
        rc = GAIT_EFORMAT;
    } else {
        rc = gd_config_parse(c, buf, n, path, msg, cap);
    }
    free(buf);
    return rc;
}

int gd_config_validate(const gd_config *c, char *msg, size_t cap)
{
    for (const char *p = c->daemon_id; *p; p++)
        if (!(isalnum((unsigned char) *p) || strchr("._:@/-", *p))) {
            snprintf(msg, cap, "daemon_id: '%s' has characters outside [A-Za-z0-9._:@/-]",
                     c->daemon_id);
            return GAIT_EINVAL;
        }
    if (strchr(c->store_file, '/')) {
        snprintf(msg, cap, "store_file: '%s' must be a file name, not a path", c->store_file);
        return GAIT_EINVAL;
    }
    int lvl = -1;
    static const char *const levels[] = { "err", "error", "warning", "warn", "notice", "info",
                                          "debug" };
    for (size_t i = 0; i < sizeof levels / sizeof levels[0]; i++)
        if (!strcmp(c->log_level, levels[i]))
            lvl = (int) i;
    if (lvl < 0) {
        snprintf(msg, cap, "log_level: '%s' is not one of err, warning, notice, info, debug",
                 c->log_level);
        return GAIT_EINVAL;
    }
    static const char *const speeds[] = { "VerySlow", "Slow", "Free", "Fast", "VeryFast" };
    int sp = 0;
    for (size_t i = 0; i < sizeof speeds / sizeof speeds[0]; i++)
        if (!strcmp(c->normative_speed, speeds[i]))
            sp = 1;
    if (!sp) {
        snprintf(msg, cap, "normative_speed: '%s' is not one of VerySlow, Slow, Free, Fast, VeryFast",
                 c->normative_speed);
        return GAIT_EINVAL;
    }
    if (c->state_dir[0] != '/') {
        snprintf(msg, cap, "state_dir: '%s' must be an absolute path", c->state_dir);
        return GAIT_EINVAL;
    }
    /* a live enrollment asks for enroll_strides when its n_strides is 0
     * (the default): above the cap, every such enrollment is refused */
    if (c->enroll_strides > c->max_request_strides) {
        snprintf(msg, cap, "enroll_strides: %ld is above max_request_strides (%ld): every live "
                           "enrollment with the default number of strides would be refused",
                 c->enroll_strides, c->max_request_strides);
        return GAIT_EINVAL;
    }
    return 0;
}

void gd_config_format(const gd_config *c, const gd_option *o, char *buf, size_t cap)
{
    const char *p = (const char *) c + o->offset;
    switch (o->type) {
    case GD_OPT_INT:
        snprintf(buf, cap, "%ld", *(const long *) (const void *) p);
        break;
    case GD_OPT_DOUBLE:
        snprintf(buf, cap, "%.17g", *(const double *) (const void *) p);
        /* shortest text that round-trips */
        for (int prec = 1; prec <= 17; prec++) {
            char t[64];
            snprintf(t, sizeof t, "%.*g", prec, *(const double *) (const void *) p);
            if (strtod(t, NULL) == *(const double *) (const void *) p) {
                snprintf(buf, cap, "%s", t);
                break;
            }
        }
        break;
    case GD_OPT_BOOL:
        snprintf(buf, cap, "%s", *(const int *) (const void *) p ? "true" : "false");
        break;
    case GD_OPT_STRING:
        snprintf(buf, cap, "%s", p);
        break;
    }
}

static const char *type_name(gd_opt_type t)
{
    switch (t) {
    case GD_OPT_INT: return "integer";
    case GD_OPT_DOUBLE: return "number";
    case GD_OPT_BOOL: return "boolean";
    case GD_OPT_STRING: return "string";
    }
    return "?";
}

void gd_config_dump(const gd_config *c, FILE *f)
{
    gd_config def;
    gd_config_default(&def);
    fprintf(f, "# gaitd configuration (generated by `gaitd --no-config --dump-config`).\n"
               "#\n"
               "# Every option with its meaning, type, bounds and default; a commented-out\n"
               "# line shows the default. Command-line overrides: --set key=value or\n"
               "# --key value. Check a file with `gaitd --check-config FILE`.\n");
    const char *section = "";
    for (size_t i = 0; i < sizeof options / sizeof options[0]; i++) {
        const gd_option *o = &options[i];
        if (strcmp(section, o->section)) {
            section = o->section;
            fprintf(f, "\n[%s]\n", section);
        }
        char v[GD_PATH_MAX + 32], d[GD_PATH_MAX + 32];
        gd_config_format(c, o, v, sizeof v);
        gd_config_format(&def, o, d, sizeof d);
        fprintf(f, "\n# %s\n", o->help);
        if (o->type == GD_OPT_STRING)
            fprintf(f, "# %s, length %.0f..%.0f, default \"%s\"\n", type_name(o->type), o->min,
                    o->max, d);
        else if (o->type == GD_OPT_BOOL)
            fprintf(f, "# %s, default %s\n", type_name(o->type), d);
        else if (o->type == GD_OPT_INT)
            fprintf(f, "# %s, %.0f..%.0f, default %s\n", type_name(o->type), o->min, o->max, d);
        else
            fprintf(f, "# %s, %g..%g, default %s\n", type_name(o->type), o->min, o->max, d);
        /* quoted when the parser would otherwise change it: it trims
         * blanks and takes one pair of quotes off (found by fuzz_config) */
        size_t n = strlen(v);
        int quote = o->type == GD_OPT_STRING && n &&
                    (v[0] == ' ' || v[n - 1] == ' ' || (n >= 2 && v[0] == '"' && v[n - 1] == '"'));
        fprintf(f, "%s%s = %s%s%s\n", strcmp(v, d) ? "" : "#", o->name, quote ? "\"" : "", v,
                quote ? "\"" : "");
    }
}
