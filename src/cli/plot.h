/* Private to the haze command: a log-log line plot written as a PNG (through haze_png_write, so
 * no plotting tool is needed), with decade grid lines, their labels and a legend. */
#ifndef HAZE_CLI_PLOT_H
#define HAZE_CLI_PLOT_H

#include <stdbool.h>

#include "haze/status.h"

#define HAZE_CLI_PLOT_MAX_POINTS 32

/* One curve: points joined in the order given; values <= 0 are drawn at the axis' floor. */
typedef struct haze_cli_series {
    const char *name;
    bool points_only; /* markers without the joining line */
    int count;
    double x[HAZE_CLI_PLOT_MAX_POINTS], y[HAZE_CLI_PLOT_MAX_POINTS];
} haze_cli_series;

/* Writes the plot of series (count <= 8, each its own color) to path (a PNG), with the axis
 * labels given (lower case letters, digits and punctuation). */
haze_status haze_cli_plot_loglog(const char *path, const haze_cli_series *series, int count,
                                 const char *x_label, const char *y_label, haze_error *err);

#endif
