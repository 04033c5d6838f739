/* The options of the commands that analyse marker files (inspect, invdyn,
 * report): the hip centre and the subject's Plug-in Gait measurements,
 * which override what the file stores (C3D PROCESSING). */
#ifndef GAIT_CLIENT_KINOPTS_H
#define GAIT_CLIENT_KINOPTS_H

#include <stdio.h>

#include "gait/kin.h"
#include "gait/subject.h"

/* The help of these options, in pieces: the events, the joint centres'
 * measurements, foot flat, the static trial, the wand rotations, the
 * subject file; GC_KIN_OPTIONS_USAGE all of them (gait calibrate, whose
 * STATIC is the standing trial itself, shows its own selection). */
#define GC_KIN_EVENTS_USAGE                                                           \
    "  --events auto|coord|velocity|force|file\n"                                     \
    "                  the gait events that bound the strides: auto (coord, the\n"   \
    "                  force plates' reported beside), Zeni 2008's coordinate or\n"  \
    "                  velocity method, the force plates' (strides only over\n"      \
    "                  them), or the file's own (C3D EVENT: a lab's checked Foot\n"  \
    "                  Strike and Foot Off, at the nearest frame)\n"
#define GC_KIN_CENTRES_USAGE                                                          \
    "  --hjc auto|harrington|davis|hara\n"                                            \
    "                  hip joint centre (auto: Davis, as Plug-in Gait, when both\n"   \
    "                  leg lengths are measured, else Harrington; hara: Hara 2016,\n" \
    "                  CGM2's, from the leg length)\n"                                 \
    "  --leg-length M[,M]  ASIS-malleolus leg length, metres (left[,right])\n"        \
    "  --knee-width M[,M]  knee width, metres: the knee centre by Plug-in Gait's\n"   \
    "                  chord function (hip centre, KNE, THI wand)\n"                  \
    "  --ankle-width M[,M] ankle width, metres: the ankle centre alike (knee\n"       \
    "                  centre, ANK, TIB wand)\n"                                      \
    "  --marker-diameter M marker diameter, metres (else the file's, else 0.014)\n"   \
    "                  the measurements default to the C3D file's PROCESSING\n"       \
    "                  values (LLegLength, LKneeWidth, ... as Vicon Nexus writes);\n" \
    "                  without widths the centres are the KNE and ANK markers\n"
#define GC_KIN_FOOT_FLAT_USAGE                                                        \
    "  --foot-flat     without heel markers, level each foot (ankle->toe line) at\n"  \
    "                  mid-stance, as Plug-in Gait's foot-flat static calibration\n"  \
    "                  does (else the ankle reads that line's 10-20 deg of\n"         \
    "                  plantarflexion); not for a foot that is never flat (equinus);\n" \
    "                  with --static: the foot is levelled in the static instead\n"
#define GC_KIN_STATIC_USAGE                                                           \
    "  --static FILE|auto  the session's standing trial (Plug-in Gait markers):\n"  \
    "                  knee and ankle centres from medial markers (LKNM/LMED ...)\n"  \
    "                  as nodes of the wands, widths, wand rotations, foot\n"         \
    "                  offsets (see gait calibrate); options given here win; auto:\n" \
    "                  the one .c3d named like \"Static\" or \"Cal 01\" beside the walk\n"
#define GC_KIN_WANDS_USAGE                                                            \
    "  --thigh-rotation DEG[,DEG]  THI wand offset from the knee axis, posterior\n"   \
    "                  positive (a static's; the chord turned back by it)\n"         \
    "  --shank-rotation DEG[,DEG]  the TIB wand's from the ankle axis\n"              \
    "  --foot-offset DEG[,DEG]     added to the foot angle without heel markers\n"
#define GC_KIN_SUBJECT_USAGE                                                          \
    "  --subject-file FILE|auto    the subject's Vicon parameters (.mp or .vsk):\n"   \
    "                  body mass, height, leg lengths, widths, marker diameter,\n"   \
    "                  over the file's PROCESSING (options given here win); auto\n"  \
    "                  (also with --static auto): the one .mp, else .vsk, beside\n"  \
    "                  the walk\n"
#define GC_KIN_OPTIONS_USAGE                                                          \
    GC_KIN_EVENTS_USAGE GC_KIN_CENTRES_USAGE GC_KIN_FOOT_FLAT_USAGE GC_KIN_STATIC_USAGE \
        GC_KIN_WANDS_USAGE GC_KIN_SUBJECT_USAGE

/* argv[*i] one of these options: 1 (its value consumed, *i advanced), 0
 * when it is none of them, -1 when its value is missing or malformed (the
 * message, naming cmd, printed on stderr). */
int gc_kin_option(const char *cmd, int argc, char **argv, int *i, gait_kin_options *o);

/* A session's calibration: its standing trial, --static FILE (or another
 * option name), and the subject's parameters file, --subject-file FILE
 * (the option named alike: --compare-static, --compare-subject-file). */
typedef struct gc_static {
    const char *path; /* NULL: none given; "auto": found beside the walk */
    int done;         /* calibrated and applied */
    gait_kin_static cal;
    char found[4096]; /* the file "auto" found */
    const char *sub_path; /* NULL: none given (with path "auto": looked for, quietly); "auto" */
    int sub_done;         /* read and applied */
    gait_subject_params sub;
    char sub_found[4096];
} gc_static;

/* argv[*i] is name (or its subject-file twin) with its file: 1 (consumed),
 * 0 not it, -1 missing. */
int gc_static_option(const char *cmd, int argc, char **argv, int *i, const char *name,
                     gc_static *st);
/* After every option (o then holds the hip centre, the measurements and
 * foot flat): the subject file's measurements into o where o has none,
 * then calibrate on st->path and apply into o. 0 (also without either),
 * else the exit code (4 no such file, 1 refused) with the reason on
 * stderr. "auto": the one static trial (subject file) beside walk
 * (gc_static_find); none, or several, is said on stderr and the walk goes
 * on without. */
int gc_static_apply(const char *cmd, gc_static *st, gait_kin_options *o, const char *walk);
/* The session's standing trial beside a walk: the one .c3d file in its
 * folder, other than the walk, named like a static ("static" anywhere in
 * the name, or "cal" as a word at its start: "Static 01.c3d", "Cal 1.c3d").
 * 0 and its path in out, or -1 and why (none, several, no folder). */
int gc_static_find(const char *walk, char *out, size_t cap, char *why, size_t wcap);
/* The calibration as a JSON object ({"file", "frames", "motion_mm",
 * widths, rotations, torsion, foot offsets, nodes}; null without) and as
 * one text line. */
void gc_static_json(FILE *f, const gc_static *st);
void gc_static_line(FILE *f, const gc_static *st);
/* The subject file read: {"file", "format", body mass, height, leg
 * lengths, widths, marker diameter} or null; one text line (none without). */
void gc_subject_json(FILE *f, const gc_static *st);
void gc_subject_line(FILE *f, const gc_static *st);
/* The subject file's body mass and height, NaN without. */
double gc_subject_mass(const gc_static *st);
double gc_subject_height(const gc_static *st);
/* sub not NULL: its "subject_file" (gc_subject_json) in the object too */
void gc_static_cal_json(FILE *f, const char *path, const gait_kin_static *c, const gc_static *sub);
/* The static calibration's per-side measures, one table for the JSON, gait
 * calibrate, the one-line summary and the report: key (JSON, SI units),
 * label and note (its sign convention or line: "label (note)"), the unit
 * shown and the scale from SI to it; shown 0: JSON only; brief 1: in the
 * one-line summary too. */
typedef struct gc_static_row {
    const char *key, *label, *note, *unit;
    const double *v; /* [left, right] */
    double scale;
    int shown, brief;
} gc_static_row;
#define GC_STATIC_ROWS 12
void gc_static_rows(const gait_kin_static *c, gc_static_row rows[GC_STATIC_ROWS]);

/* A GAIT_STATIC_* warning as a sentence for the user. */
const char *gc_static_warning(unsigned w);
/* What located a static's centre (gait_static_axis), NULL for none;
 * brief: one word. */
const char *gc_static_axis_name(int axis, int brief);
void gc_static_cal_line(FILE *f, const char *path, const gait_kin_static *c);

/* A session's trial arguments with each folder among them replaced by its
 * walks: the .c3d files in it that are not named like a static (sorted by
 * name). *out (n_out entries, at most cap) is new, its strings too
 * (gc_session_free); *had_dir 1 when a folder was given. 0, or -1 (said:
 * a folder unreadable or without walks, over cap, no memory). */
int gc_session_files(const char *cmd, char **in, int n_in, int cap, char ***out, int *n_out,
                     int *had_dir);
void gc_session_free(char **v, int n);

/* The options of one file of several: base with st's static applied
 * (each file its own with "auto"); 0, else the exit code (said);
 * *calibrated (NULL: not wanted) 1 when a static was applied. */
int gc_kin_file_options(const char *cmd, const gait_kin_options *base, const gc_static *st,
                        const char *file, gait_kin_options *out, int *calibrated);

/* The joint centre options in a daemon command's help (enroll, identify,
 * replay): named, with gait inspect --help for the details. */
#define GC_KIN_OPTIONS_SHORT                                                        \
    "  --events E, --hjc H, --leg-length M[,M], --knee-width M[,M],\n"             \
    "  --ankle-width M[,M], --marker-diameter M, --foot-flat, --static FILE|auto,\n" \
    "  --thigh-rotation, --shank-rotation, --foot-offset, --subject-file FILE|auto\n" \
    "                     the events and joint centres of marker files, as gait\n" \
    "                     report's (gait inspect --help)\n"

/* "marker", "medial", "chord", "functional", "static" */
const char *gc_centre_name(gait_centre_method m);
/* The hip centre of gait_kin_centres.hip for people: "Harrington", "Davis",
 * "Hara", or "recorded" (the marker set's own hip joint) */
const char *gc_hip_name(int hip);
/* The foot axis of strides with these flags (GAIT_STRIDE_*) counted over
 * n strides: "heel" (heel -> toe), "ankle_toe", "ankle_toe_levelled"
 * (foot flat), "mixed", "none" (n 0). */
const char *gc_foot_axis(size_t n, size_t n_no_heel, size_t n_levelled);
/* The joint centres as one JSON object: {"hip":"harrington"|"davis"|"hara"|
 * "recorded"|"none" (c NULL), "knee":[L,R], "ankle":[L,R], "leg_length_m",
 * "knee_width_m", "ankle_width_m" ({"left":..,"right":..}, null unknown),
 * "foot" (gc_foot_axis), "mixed"} */
void gc_centres_json(FILE *f, const gait_kin_centres *c, const char *foot, int mixed);

/* The same of a kinematics result: its centres and its strides' foot axis
 * as JSON, and as one text line "joint centres: hip Harrington, knee chord /
 * chord, ankle ... (left / right); foot axis heel" */
const char *gc_result_foot_axis(const gait_kin_result *k);
void gc_result_centres_json(FILE *f, const gait_kin_result *k);
void gc_result_centres_line(FILE *f, const gait_kin_result *k);

#endif
