/* Private to haze render: the flags that carry vdb_render's options with vdb_render's meaning
 * (README's table maps each one). The setters check a value and write it into the scene, like the
 * other scene flags; the post-pass combines those that only mean something together. */
#ifndef HAZE_CLI_VDB_RENDER_FLAGS_H
#define HAZE_CLI_VDB_RENDER_FLAGS_H

#include <stdbool.h>

#include "haze/light.h"
#include "haze/scene.h"

/* Scene flags: NULL when the value is good, else what was expected. */
const char *haze_cli_set_fov_axis(haze_scene *s, const char *v);
const char *haze_cli_set_sigma_per_voxel(haze_scene *s, const char *v);
const char *haze_cli_set_absorb(haze_scene *s, const char *v);
const char *haze_cli_set_scatter(haze_scene *s, const char *v);
const char *haze_cli_set_cutoff(haze_scene *s, const char *v);
/* -gain F: vdb_render's light gain, shadow density weighed by 1 / (1 + F s), s in voxels. */
const char *haze_cli_set_gain(haze_scene *s, const char *v);
/* -near and -far: the clipping planes' camera-space depths. */
const char *haze_cli_set_near(haze_scene *s, const char *v);
const char *haze_cli_set_far(haze_scene *s, const char *v);

/* -rotate X,Y,Z: the camera's rotation in degrees, about world X, then Y, then Z (OpenVDB's
 * BaseCamera), as the view direction and up it gives (the camera looks down its -Z, up is its
 * +Y). Returns NULL, else what was expected. */
const char *haze_cli_parse_rotate(const char *v, double forward[3], double up[3]);

/* After every scene flag is written: --fov-axis x turns the --fov just written into the vertical
 * fov of the image's aspect, and --absorb/--scatter (vdb_render's per-voxel coefficients, each
 * defaulting to vdb_render's 0.1 and 1.5) become sigma per voxel, absorption and albedo.
 * absorb and scatter are the flags' values or NULL. */
void haze_cli_vdb_render_combine(haze_scene *s, const char *fov_axis, const char *absorb,
                                 const char *scatter);

/* --light X,Y,Z[,R,G,B] (directional, toward the light, vdb_render's), --point-light
 * X,Y,Z[,R,G,B] and --spot-light X,Y,Z,DX,DY,DZ[,R,G,B] (at X,Y,Z, pointing along D, a 30 degree
 * cone): the light, or what was expected. Colors are vdb_render's (haze's times 1 / 4 pi). */
typedef enum haze_cli_light_flag {
    HAZE_CLI_LIGHT_DIRECTIONAL,
    HAZE_CLI_LIGHT_POINT,
    HAZE_CLI_LIGHT_SPOT
} haze_cli_light_flag;
const char *haze_cli_parse_light(haze_cli_light_flag kind, const char *v, haze_light *out);

#endif
