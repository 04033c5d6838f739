/* gait report --fit (reportfit.h). */
#include "reportfit.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include "ddsclient.h" /* gc_json_num */

static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

int rp_fit_compute(rp_fit *f, const gait_stride *st, size_t n, const dy_opts *o, double file_mass,
                   double kin_mass, const char *kin_mass_source)
{
    f->n_session = n;
    f->rc = GAIT_EINVAL;
    gait_fit_body body;
    gait_fit_body_default(&body);
    /* the body mass, as the session's kinetics take it when they ran */
    if (isfinite(o->mass))
        f->mass_kg = o->mass, f->mass_source = "given";
    else if (isfinite(o->file_mass))
        f->mass_kg = o->file_mass, f->mass_source = "subject file";
    else if (isfinite(file_mass))
        f->mass_kg = file_mass, f->mass_source = "file";
    else if (isfinite(kin_mass))
        f->mass_kg = kin_mass, f->mass_source = kin_mass_source ? kin_mass_source : "plates";
    else
        f->mass_kg = 70.0, f->mass_source = "assumed";
    body.mass_kg = f->mass_kg >= 10.0 && f->mass_kg <= 400.0 ? f->mass_kg : 0.0;
    /* --segment: a prosthesis when every link replaced is of one side */
    int side = -1, one_side = 1;
    for (size_t i = 0; i < o->n_over; i++) {
        if (side >= 0 && o->over[i].side != side)
            one_side = 0;
        side = o->over[i].side;
    }
    if (o->n_over && one_side) {
        body.prosthetic_side = side ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        for (size_t i = 0; i < o->n_over; i++) {
            const dy_override *v = &o->over[i];
            body.prosthetic_mask |= 1u << v->link;
            body.prosthetic[v->link] =
                (gait_fit_prosthetic_segment){ v->seg.mass, v->seg.com_long, v->seg.inertia };
        }
        f->prosthesis = 1;
    }
    f->overrides_ignored = o->n_over && !one_side;
    gait_error err;
    gait_error_clear(&err);
    gait_fit_walk *w = NULL;
    int rc = gait_fit_walk_setup(&w, NULL, &err);
    if (!rc)
        rc = gait_fit_walk_set_body(w, &body, &err);
    for (size_t i = 0; !rc && i < n && gait_fit_walk_n(w) < GAIT_FIT_WALK_MAX; i++)
        if (gait_fit_walk_add(w, &st[i], NULL) == 0) { /* a stride the fit refuses is left out */
            f->side[gait_fit_walk_n(w) - 1] = st[i].side;
            f->index[gait_fit_walk_n(w) - 1] = i;
        }
    if (!rc && !gait_fit_walk_n(w)) {
        rc = GAIT_ENODATA;
        gait_error_set(&err, rc, "no stride the model fit takes");
    }
    if (!rc) {
        double t0 = cpu_ms();
        rc = gait_fit_walk_solve(w, &f->r, &err);
        f->cpu_ms = cpu_ms() - t0;
    }
    gait_fit_walk_cleanup(w);
    if (!rc && (f->r.status == GAIT_FIT_SIM_FAILED || f->r.status == GAIT_FIT_CANCELLED)) {
        rc = GAIT_ENODATA;
        gait_error_set(&err, rc, "the simulation failed on every stride");
    }
    f->rc = rc;
    snprintf(f->why, sizeof f->why, "%s", rc ? err.msg : "");
    return rc == GAIT_ENOMEM ? rc : 0;
}

static const char *const pretty[GAIT_FIT_N_SHARED] = { "thigh mass scale (log)", "shank mass scale (log)",
                                                      "foot mass scale (log)",
                                                      "tracking / effort, log10(Q/R)" };

void rp_html_text(FILE *out, const char *s)
{
    for (; *s; s++)
        switch (*s) {
        case '<': fputs("&lt;", out); break;
        case '>': fputs("&gt;", out); break;
        case '&': fputs("&amp;", out); break;
        case '"': fputs("&quot;", out); break;
        default: fputc(*s, out);
        }
}

void rp_html_cell(FILE *out, double v, const char *fmt)
{
    fputs("<td>", out);
    if (isfinite(v) && fmt)
        fprintf(out, fmt, v);
    else
        fputs("&ndash;", out);
    fputs("</td>", out);
}

void rp_fit_html(FILE *out, const rp_fit *f)
{
    if (!f->asked)
        return;
    fputs("<h2>Body model fit</h2>\n", out);
    if (f->rc) {
        fputs("<p>Not fitted: ", out);
        rp_html_text(out, f->why);
        fputs(".</p>\n", out);
        return;
    }
    const gait_fit_walk_result *r = &f->r;
    fprintf(out, "<p>The %s-link model fitted to %zu of the session's %zu strides as one walk "
                 "(MPC-driven simulation of each stride's two single-support steps; the body "
                 "shared, each stride's step times and end poses its own): %s after %d "
                 "iterations, segment angles %.2f&deg; RMS and joint paths %.2f cm RMS "
                 "(at its start, the strides' own estimates combined: %.2f&deg;, %.2f cm). "
                 "Body mass %.1f kg (%s)%s.</p>\n",
            r->stride[0].flags & GAIT_FIT_FLAG_5_LINK ? "5" : "7", r->n_used, f->n_session,
            gait_fit_status_name(r->status), r->iterations, r->rms_angle_deg, r->rms_pos_cm,
            r->rms_angle_deg_init, r->rms_pos_cm_init, f->mass_kg, f->mass_source,
            f->prosthesis ? "; the prosthetic segments held at their given parameters" : "");
    fputs("<table><tr><th>parameter</th><th>walk</th><th>&plusmn; 1 sigma</th>"
          "<th>strides' own, combined</th><th>&plusmn; 1 sigma</th><th>note</th></tr>\n", out);
    for (int i = 0; i < GAIT_FIT_N_SHARED; i++) {
        if (!r->fitted[i])
            continue;
        fprintf(out, "<tr><td>%s</td>", pretty[i]);
        rp_html_cell(out, r->theta[i], "%.3f");
        rp_html_cell(out, r->sigma[i], "%.3f");
        rp_html_cell(out, r->theta_separate[i], "%.3f");
        rp_html_cell(out, r->sigma_separate[i], "%.3f");
        fprintf(out, "<td>%s</td></tr>\n", r->at_bound[i] ? "on its bound" : "");
    }
    fputs("</table>\n<table><tr><th>segment</th><th>trunk (HAT)</th><th>thigh</th><th>shank</th>"
          "<th>foot</th></tr>\n<tr><td>mass, kg (one biological side)</td>", out);
    for (int q = 0; q < 4; q++)
        rp_html_cell(out, r->seg_mass_kg[q], "%.2f");
    fputs("</tr></table>\n<table><tr><th>stride</th><th>side</th><th>angles RMS, &deg;</th>"
          "<th>step A planned / observed, s</th><th>step B planned / observed, s</th></tr>\n", out);
    for (size_t k = 0; k < r->n_strides; k++) {
        const gait_fit_result *s = &r->stride[k];
        if (!r->used[k]) {
            fprintf(out, "<tr><td>%zu</td><td colspan=\"4\">left out (%s)</td></tr>\n", f->index[k] + 1,
                    gait_fit_status_name(s->status));
            continue;
        }
        fprintf(out, "<tr><td>%zu</td><td>%s%s</td>", f->index[k] + 1, f->side[k] == GAIT_SIDE_LEFT ? "left" : "right",
                s->flags & GAIT_FIT_FLAG_SYMMETRY ? " (one-sided)" : "");
        rp_html_cell(out, s->rms_angle_deg, "%.2f");
        fprintf(out, "<td>%.3f / %.3f</td><td>%.3f / %.3f</td></tr>\n", s->step_time_s[0],
                s->step_time_obs_s[0], s->step_time_s[1], s->step_time_obs_s[1]);
    }
    int any_bound = 0;
    for (int i = 0; i < GAIT_FIT_N_SHARED; i++)
        any_bound |= r->fitted[i] && r->at_bound[i];
    fputs("</table>\n<p class=\"note\">Mass scales: the log of each segment's mass over the "
          "de Leva table's for the measured lengths (0: the table's); the trunk takes the rest "
          "of the body mass. Kinematics tell the masses only through the model's dynamics, "
          "so their sigmas are wide", out);
    if (any_bound)
        fputs("; a parameter on its bound (a factor 2 either way) is the model's error taken "
              "up, not the walker's segment", out);
    if (f->overrides_ignored)
        fputs("; the --segment links of both sides are not a prosthesis the fit holds: the "
              "table's segments were fitted", out);
    fprintf(out, ". Fitted in %.0f ms CPU (core gait/fit.h, gait_fit_walk).</p>\n", f->cpu_ms);
}

static void num(FILE *out, const char *name, double v, int comma)
{
    fprintf(out, "\"%s\":", name);
    gc_json_num(out, "%.6g", v);
    if (comma)
        fputc(',', out);
}

void rp_fit_json(FILE *out, const rp_fit *f)
{
    if (!f->asked)
        return;
    fprintf(out, ",\"model_fit\":{");
    if (f->rc) {
        fprintf(out, "\"status\":\"not fitted\",\"reason\":");
        gc_json_str(out, f->why);
        fputc('}', out);
        return;
    }
    const gait_fit_walk_result *r = &f->r;
    fprintf(out, "\"status\":\"%s\",\"model\":\"%s-link\",\"n_strides\":%zu,\"n_used\":%zu,"
                 "\"n_session_strides\":%zu,\"iterations\":%d,\"prosthesis\":%s,\"mass_source\":",
            gait_fit_status_name(r->status), r->stride[0].flags & GAIT_FIT_FLAG_5_LINK ? "5" : "7",
            r->n_strides, r->n_used, f->n_session, r->iterations, f->prosthesis ? "true" : "false");
    gc_json_str(out, f->mass_source);
    fputc(',', out);
    num(out, "body_mass_kg", f->mass_kg, 1);
    num(out, "rms_angle_deg", r->rms_angle_deg, 1);
    num(out, "rms_pos_cm", r->rms_pos_cm, 1);
    num(out, "cpu_ms", f->cpu_ms, 1);
    fprintf(out, "\"params\":{");
    for (int i = 0; i < GAIT_FIT_N_SHARED; i++) {
        fprintf(out, "%s\"%s\":{", i ? "," : "", gait_fit_param_name((size_t)i));
        num(out, "value", r->fitted[i] ? r->theta[i] : NAN, 1);
        num(out, "sigma", r->sigma[i], 1);
        fprintf(out, "\"at_bound\":%s}", r->at_bound[i] ? "true" : "false");
    }
    fprintf(out, "},\"segment_mass_kg\":{");
    static const char *const seg[4] = { "trunk", "thigh", "shank", "foot" };
    for (int q = 0; q < 4; q++)
        num(out, seg[q], r->seg_mass_kg[q], q < 3);
    fprintf(out, "}}");
}
