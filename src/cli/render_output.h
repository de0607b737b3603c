/* Private to haze render: what it writes besides the pixels. The EXR header attributes that say
 * what was rendered, and the --stats JSON line. */
#ifndef HAZE_CLI_RENDER_OUTPUT_H
#define HAZE_CLI_RENDER_OUTPUT_H

#include <stdint.h>
#include <stdio.h>

#include "haze/budget.h"
#include "haze/camera.h"
#include "haze/exr.h"
#include "haze/scene.h"
#include "haze/work_estimate.h"

#define HAZE_CLI_RENDER_ATTRS 16 /* including haze_cli_surface_attrs' */

/* Wall and phase times of a render, in seconds. */
typedef struct haze_cli_render_times {
    double load_s, read_s, convert_s, render_s, write_s;
    int aov_channels;      /* the AOV layers' channels written (0: none asked) */
    uint64_t deep_samples; /* the deep image's samples (0: no deep output) */
    double budget_s;       /* the error budget's probes */
} haze_cli_render_times;

/* Fills attrs with the camera (worldToCamera, screenWindowCenter/Width, fov, projection) and what
 * was rendered (estimator and its options, the budget's choice unless there was none, sampling,
 * material, the volume as the scene names it, the input as given, Z); returns the count. The scene
 * is the one rendered: flags applied, sigma per world unit. */
int haze_cli_render_attrs(const haze_camera *cam, const haze_scene *scene, const char *input,
                          const char *grid_name, const haze_budget_result *budget,
                          haze_attr attrs[HAZE_CLI_RENDER_ATTRS]);

/* Adds the surface's attributes (haze:surface: grid, isovalue, shader, color; haze:z's meaning
 * with a surface) to attrs; returns the count (at most 2). */
int haze_cli_surface_attrs(const haze_surface *sf, haze_attr *attrs);

/* Prints one JSON line of the counters, the estimator, the times, the peak RSS, the work estimate
 * made before the render and the budget's choice to out. */
void haze_cli_render_stats(FILE *out, const haze_counters *counters, haze_estimator estimator,
                           const haze_cli_render_times *times, const haze_work_estimate *estimate,
                           const haze_budget_result *budget);

/* Values the EXR cannot hold. A non-finite color or alpha (the emission, lights or density
 * overflowed float) is an error naming the first and the count; with half, finite color values
 * beyond 65504 (the largest half, to which they are clamped) are a warning line on warn naming
 * exr_path. */
haze_status haze_cli_check_image(const haze_image *img, bool half, const char *exr_path, FILE *warn,
                                 haze_error *err);

#endif
