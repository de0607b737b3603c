/* Private to haze render: what it writes besides the pixels. The EXR header attributes that say
 * what was rendered, and the --stats JSON line. */
#ifndef HAZE_CLI_RENDER_OUTPUT_H
#define HAZE_CLI_RENDER_OUTPUT_H

#include <stdio.h>

#include "haze/camera.h"
#include "haze/exr.h"
#include "haze/scene.h"

#define HAZE_CLI_RENDER_ATTRS 16

/* Wall and phase times of a render, in seconds. */
typedef struct haze_cli_render_times {
    double load_s, read_s, convert_s, render_s, write_s;
} haze_cli_render_times;

/* Fills attrs with the camera (worldToCamera, screenWindowCenter/Width, fov, projection) and what
 * was rendered (estimator and its options, sampling, material, the volume as the scene names it,
 * the input as given, Z); returns the count. The scene is the one rendered: flags applied, sigma
 * per world unit. */
int haze_cli_render_attrs(const haze_camera *cam, const haze_scene *scene, const char *input,
                          const char *grid_name, haze_attr attrs[HAZE_CLI_RENDER_ATTRS]);

/* Prints one JSON line of the counters, the estimator, the times and the peak RSS to out. */
void haze_cli_render_stats(FILE *out, const haze_counters *counters, haze_estimator estimator,
                           const haze_cli_render_times *times);

#endif
