/* gaitd configuration: one table (name, section, type, bounds, default,
 * meaning) drives the INI parser, the command-line overrides, --dump-config
 * (deploy/gaitd.conf is its output) and --check-config. Every value a
 * client can make gaitd spend memory or time on is capped here. */
#ifndef GAITD_CONFIG_H
#define GAITD_CONFIG_H

#include <stddef.h>
#include <stdio.h>

#define GD_PATH_MAX 1024
#define GD_NAME_MAX 64

typedef struct gd_config {
    /* [dds] */
    long domain_id;
    char daemon_id[GD_NAME_MAX];
    /* [daemon] */
    char state_dir[GD_PATH_MAX];
    char store_file[GD_NAME_MAX];
    long store_max_mb;
    long audit_retention_days;
    int gallery_query_delete;
    long workers;
    long receive_nice;
    char log_level[16];
    long log_burst;
    long log_interval_ms;
    long status_period_ms;
    long shutdown_timeout_ms;
    /* [limits] */
    long max_streams;
    double max_frame_rate;
    long queue_depth;
    long request_queue;
    long max_request_strides;
    long max_clients;
    long reply_cache;
    /* [identify] */
    long top_k;
    double target_fmr;
    long fusion_strides;
    long rescore_strides;
    long rescore_pool;
    long result_latency_ms;
    int kinetics;
    int refine;
    long refine_queue;
    double refine_max_cpu_pressure;
    long refine_max_delay_ms;
    int refine_stance_knee_held;
    double min_stride_quality;
    int foot_flat;
    char normative_file[GD_PATH_MAX];
    char normative_speed[16];
    /* [enroll] */
    long enroll_strides;
    long enroll_timeout_ms;
    long max_templates;
    long max_subjects;
} gd_config;

typedef enum gd_opt_type {
    GD_OPT_INT,
    GD_OPT_DOUBLE,
    GD_OPT_BOOL,
    GD_OPT_STRING
} gd_opt_type;

typedef struct gd_option {
    const char *name;      /* key in the file, --set name=value, --name value */
    const char *section;   /* INI section */
    gd_opt_type type;
    size_t offset;         /* in gd_config */
    size_t size;           /* strings: capacity */
    double min, max;       /* numbers: inclusive bounds; strings: max length in max */
    const char *def;       /* default, as text */
    const char *help;      /* one line meaning */
} gd_option;

/* The table, in file order; *n gets its length. */
const gd_option *gd_config_options(size_t *n);
const gd_option *gd_config_find(const char *name);

/* Every option at its default. */
void gd_config_default(gd_config *c);
/* Set one option from text, checking type and bounds. 0, or GAIT_ENOTFOUND
 * (unknown key) / GAIT_EINVAL (bad value) / GAIT_ERANGE (out of bounds), with
 * a message in msg. */
int gd_config_set(gd_config *c, const char *name, const char *value, char *msg, size_t cap);
/* Parse INI text (name for messages): "[section]", "key = value", "#" or
 * ";" comments. A key in the wrong section is an error, as is an unknown
 * key. 0 or a negative code with "name:line: ..." in msg. */
int gd_config_parse(gd_config *c, const char *text, size_t len, const char *name, char *msg,
                    size_t cap);
int gd_config_load(gd_config *c, const char *path, char *msg, size_t cap);
/* Cross-option checks (e.g. a state directory is needed). */
int gd_config_validate(const gd_config *c, char *msg, size_t cap);
/* INI text of c: each option with its meaning, bounds and default; values
 * equal to the default are commented out. With c at its defaults this is
 * deploy/gaitd.conf. */
void gd_config_dump(const gd_config *c, FILE *f);
/* The value of one option as text. */
void gd_config_format(const gd_config *c, const gd_option *o, char *buf, size_t cap);

#endif
