/* The options of the commands that analyse marker files (inspect, invdyn,
 * report): the hip centre and the subject's Plug-in Gait measurements,
 * which override what the file stores (C3D PROCESSING). */
#ifndef GAIT_CLIENT_KINOPTS_H
#define GAIT_CLIENT_KINOPTS_H

#include <stdio.h>

#include "gait/kin.h"

#define GC_KIN_OPTIONS_USAGE                                                          \
    "  --hjc auto|harrington|davis\n"                                                 \
    "                  hip joint centre (auto: Davis, as Plug-in Gait, when both\n"   \
    "                  leg lengths are measured, else Harrington)\n"                  \
    "  --leg-length M[,M]  ASIS-malleolus leg length, metres (left[,right])\n"        \
    "  --knee-width M[,M]  knee width, metres: the knee centre by Plug-in Gait's\n"   \
    "                  chord function (hip centre, KNE, THI wand)\n"                  \
    "  --ankle-width M[,M] ankle width, metres: the ankle centre alike (knee\n"       \
    "                  centre, ANK, TIB wand)\n"                                      \
    "  --marker-diameter M marker diameter, metres (else the file's, else 0.014)\n"   \
    "                  the measurements default to the C3D file's PROCESSING\n"       \
    "                  values (LLegLength, LKneeWidth, ... as Vicon Nexus writes);\n" \
    "                  without widths the centres are the KNE and ANK markers\n"

/* argv[*i] one of these options: 1 (its value consumed, *i advanced), 0
 * when it is none of them, -1 when its value is missing or malformed (the
 * message, naming cmd, printed on stderr). */
int gc_kin_option(const char *cmd, int argc, char **argv, int *i, gait_kin_options *o);

/* "marker", "medial", "chord", "functional" */
const char *gc_centre_name(gait_centre_method m);
/* The joint centres as one JSON object: {"hip":"harrington"|"davis"|
 * "recorded"|"none" (c NULL), "knee":[L,R], "ankle":[L,R], "leg_length_m",
 * "knee_width_m", "ankle_width_m" ({"left":..,"right":..}, null unknown),
 * "mixed"} */
void gc_centres_json(FILE *f, const gait_kin_centres *c, int mixed);

#endif
