/* Private to haze render: the setters of its scene flags, one file per concept (camera_flags.c,
 * sampling_flags.c, output_flags.c, material_flags.c; vdb_render's in vdb_render_flags.c), and the
 * value readers they share (flag_values.c). A setter checks a flag's value and writes it into the
 * scene: NULL when the value is good, else what was expected. render_flags.c's table orders them.
 */
#ifndef HAZE_CLI_SCENE_FLAGS_H
#define HAZE_CLI_SCENE_FLAGS_H

#include <stdbool.h>

#include "haze/scene.h"

/* A positive number (at most HAZE_NUMBER_MAX) through *out; NULL on success, else expected. */
const char *haze_cli_flag_positive(const char *v, double *out, const char *expected);
/* A whole number in [lo, hi] through *out; NULL on success, else expected. */
const char *haze_cli_flag_whole(const char *v, long lo, long hi, int *out, const char *expected);
/* A march step in voxels within HAZE_STEP_VOXELS_MIN..MAX (or 0 when zero_ok) through *out. */
const char *haze_cli_flag_step(const char *v, bool zero_ok, double *out);
/* X,Y,Z, each at most HAZE_NUMBER_MAX in magnitude, through out. */
const char *haze_cli_flag_vec3(const char *v, double out[3]);

const char *haze_cli_set_aov(haze_scene *s, const char *v);
const char *haze_cli_set_aperture(haze_scene *s, const char *v);
const char *haze_cli_set_cache_factor(haze_scene *s, const char *v);
const char *haze_cli_set_compositing(haze_scene *s, const char *v);
const char *haze_cli_set_compression(haze_scene *s, const char *v);
const char *haze_cli_set_deep(haze_scene *s, const char *v);
const char *haze_cli_set_deep_alpha_step(haze_scene *s, const char *v);
const char *haze_cli_set_estimator(haze_scene *s, const char *v);
const char *haze_cli_set_eye(haze_scene *s, const char *v);
const char *haze_cli_set_filter(haze_scene *s, const char *v);
const char *haze_cli_set_focal(haze_scene *s, const char *v);
const char *haze_cli_set_fov(haze_scene *s, const char *v);
const char *haze_cli_set_fps(haze_scene *s, const char *v);
const char *haze_cli_set_half(haze_scene *s, const char *v);
const char *haze_cli_set_isovalue(haze_scene *s, const char *v);
const char *haze_cli_set_lookat(haze_scene *s, const char *v);
const char *haze_cli_set_max_error(haze_scene *s, const char *v);
const char *haze_cli_set_model(haze_scene *s, const char *v);
const char *haze_cli_set_ortho(haze_scene *s, const char *v);
const char *haze_cli_set_pixel_center(haze_scene *s, const char *v);
const char *haze_cli_set_quality(haze_scene *s, const char *v);
const char *haze_cli_set_region(haze_scene *s, const char *v);
const char *haze_cli_set_res(haze_scene *s, const char *v);
const char *haze_cli_set_scatter_step(haze_scene *s, const char *v);
const char *haze_cli_set_seed(haze_scene *s, const char *v);
const char *haze_cli_set_shader(haze_scene *s, const char *v);
const char *haze_cli_set_shadow_estimator(haze_scene *s, const char *v);
const char *haze_cli_set_shadow_step(haze_scene *s, const char *v);
const char *haze_cli_set_shadows(haze_scene *s, const char *v);
const char *haze_cli_set_shutter(haze_scene *s, const char *v);
const char *haze_cli_set_sigma(haze_scene *s, const char *v);
const char *haze_cli_set_spp(haze_scene *s, const char *v);
const char *haze_cli_set_step(haze_scene *s, const char *v);
const char *haze_cli_set_subdivisions(haze_scene *s, const char *v);
const char *haze_cli_set_surface_color(haze_scene *s, const char *v);
const char *haze_cli_set_t_min(haze_scene *s, const char *v);
const char *haze_cli_set_tiled(haze_scene *s, const char *v);
const char *haze_cli_set_traversal(haze_scene *s, const char *v);
const char *haze_cli_set_up(haze_scene *s, const char *v);
const char *haze_cli_set_use(haze_scene *s, const char *v);
const char *haze_cli_set_velocity_grid(haze_scene *s, const char *v);
const char *haze_cli_set_z_alpha(haze_scene *s, const char *v);

#endif
