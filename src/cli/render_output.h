/* Private to haze render: what it writes besides the pixels. The EXR header attributes that say
 * what was rendered, and the --stats JSON line. */
#ifndef HAZE_CLI_RENDER_OUTPUT_H
#define HAZE_CLI_RENDER_OUTPUT_H

#include <stdio.h>

#include "haze/budget.h"
#include "haze/camera.h"
#include "haze/exr.h"
#include "haze/scene.h"

#define HAZE_CLI_RENDER_ATTRS 16

/* Wall and phase times of a render, in seconds. */
typedef struct haze_cli_render_times {
    double load_s, read_s, convert_s, render_s, write_s;
    double budget_s; /* the error budget's probes */
} haze_cli_render_times;

/* Fills attrs with the camera (worldToCamera, screenWindowCenter/Width, fov, projection) and what
 * was rendered (estimator and its options, the budget's choice, sampling, material, volume, Z);
 * returns the count. The scene is the one rendered: flags applied, sigma per world unit. */
int haze_cli_render_attrs(const haze_camera *cam, const haze_scene *scene, const char *volume_path,
                          const char *grid_name, const haze_budget_result *budget,
                          haze_attr attrs[HAZE_CLI_RENDER_ATTRS]);

/* Prints one JSON line of the counters, the estimator, the times, the budget's choice and the
 * peak RSS to out. */
void haze_cli_render_stats(FILE *out, const haze_counters *counters, haze_estimator estimator,
                           const haze_cli_render_times *times, const haze_budget_result *budget);

#endif
