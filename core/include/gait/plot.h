/* gaitid core: line plots to PNG (the plot half of the OpenCV shim).
 *
 * A small C API over OpenCV drawing (cv::line, cv::putText, cv::imwrite):
 * create a figure of w x h pixels, add line series (x, y arrays, an RGB
 * colour, a label, solid or dashed), set a title and axis labels, save a
 * PNG with axes, ticks at "nice" values, grid and a legend. Axis limits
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

/* Draw and write a PNG. GAIT_EIO when the file cannot be written. */
int gait_plot_save_png(const gait_plot *p, const char *path, gait_error *err);

#ifdef __cplusplus
}
#endif

#endif
