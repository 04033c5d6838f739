/* gait report --fit: the body model fitted to the session's strides as one
 * walk (core gait/fit.h, gait_fit_walk), for the report's HTML and JSON. */
#ifndef GAIT_CLIENT_REPORTFIT_H
#define GAIT_CLIENT_REPORTFIT_H

#include <stddef.h>
#include <stdio.h>

#include "dynsession.h"
#include "gait/fit.h"
#include "gait/kin.h"

typedef struct rp_fit {
    int asked;                  /* --fit */
    int rc;                     /* 0: fitted (r), else the failure in why */
    char why[GAIT_ERROR_MSG_MAX];
    gait_fit_walk_result r;
    size_t n_session;           /* the session's strides (the first GAIT_FIT_WALK_MAX are fitted) */
    double mass_kg;
    const char *mass_source;    /* "given", "subject file", "file", the kinetics' ("plates"),
                                   "assumed" */
    int prosthesis;             /* the session's --segment links held as a prosthesis */
    int overrides_ignored;      /* --segment of both sides: not a prosthesis the fit holds */
    int side[GAIT_FIT_WALK_MAX]; /* gait_side of the walk's strides */
    size_t index[GAIT_FIT_WALK_MAX]; /* and their index among the session's */
    double cpu_ms;
} rp_fit;

/* Fit the session's strides (st[0..n)) as one walk: the body mass given,
 * else the subject file's, else the trial's own (file_mass, NaN none),
 * else kin_mass (the kinetics': the plates'), else 70 kg assumed; the
 * --segment links (o) as a prosthesis when they are of one side.
 * GAIT_ENOMEM is returned; any other failure is kept in f. */
int rp_fit_compute(rp_fit *f, const gait_stride *st, size_t n, const dy_opts *o, double file_mass,
                   double kin_mass, const char *kin_mass_source);
void rp_fit_html(FILE *out, const rp_fit *f);
/* ,"model_fit":{...} */
void rp_fit_json(FILE *out, const rp_fit *f);

/* The report's HTML helpers (cmd_report.c's too): text escaped (< > & "),
 * and a table cell of v in fmt, a dash when v is not finite. */
void rp_html_text(FILE *out, const char *s);
void rp_html_cell(FILE *out, double v, const char *fmt);

#endif
