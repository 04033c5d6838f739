/* gaitid core: line plots to PNG (the plot half of the OpenCV shim).
 *
 * A small C API over OpenCV drawing (cv::line, cv::putText, cv::imwrite):
 * create a figure of w x h pixels, add line series (x, y arrays, an RGB
 * colour, a label, solid or dashed), shaded bands and bars, set a title,
 * axis labels and named x ticks, save a PNG (or encode one in memory) with
 * axes, ticks at "nice" values, grid and a legend. Axis limits
 * follow the data (NaN samples break a line) unless set.
 */
#ifndef GAIT_PLOT_H
#define GAIT_PLOT_H

#include <stddef.h>

#include "gait/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gait_plot gait_plot;

typedef enum gait_plot_style {
    GAIT_PLOT_SOLID = 0,
    GAIT_PLOT_DASHED = 1,
    GAIT_PLOT_DOTTED = 2
} gait_plot_style;

/* A figure of w x h pixels (64..8192 each). */
int gait_plot_create(gait_plot **out, int w, int h, gait_error *err);
void gait_plot_free(gait_plot *p);

/* Title and axis labels (copied; NULL clears). */
void gait_plot_set_title(gait_plot *p, const char *title);
void gait_plot_set_labels(gait_plot *p, const char *xlabel, const char *ylabel);
/* Fixed axis limits (NaN for either end: from the data). */
void gait_plot_set_xlim(gait_plot *p, double lo, double hi);
void gait_plot_set_ylim(gait_plot *p, double lo, double hi);

/* A line series of n points (copied). rgb = 0xRRGGBB; width in pixels. */
int gait_plot_add_line(gait_plot *p, const double *x, const double *y, size_t n,
                       unsigned rgb, int width, gait_plot_style style, const char *label,
                       gait_error *err);

/* A shaded band between lo[i] and hi[i] over x[i] (n points copied; a NaN
 * breaks it), drawn beneath bars and lines at 30 % opacity: a normative
 * corridor. */
int gait_plot_add_band(gait_plot *p, const double *x, const double *lo, const double *hi,
                       size_t n, unsigned rgb, const char *label, gait_error *err);
/* Bars from 0 to y[i] centred on x[i], width in x units (n copied). */
int gait_plot_add_bars(gait_plot *p, const double *x, const double *y, size_t n, double width,
                       unsigned rgb, const char *label, gait_error *err);
/* Labelled ticks on the x axis at at[i] (copied), in place of the numeric
 * ones (n = 0: numeric again). */
int gait_plot_set_xticks(gait_plot *p, const double *at, const char *const *labels, size_t n,
                         gait_error *err);

/* The legend in the right margin (the plot area narrows) instead of the
 * top right corner of the plot area, where it may hide data. */
void gait_plot_set_legend_outside(gait_plot *p, int outside);

/* Draw and write a PNG. GAIT_EIO when the file cannot be written. */
int gait_plot_save_png(const gait_plot *p, const char *path, gait_error *err);
/* Draw and encode a PNG in memory: *buf malloc'ed (the caller frees), *len
 * bytes; outputs untouched on failure. */
int gait_plot_encode_png(const gait_plot *p, unsigned char **buf, size_t *len, gait_error *err);

#ifdef __cplusplus
}
#endif

#endif
