/* Private to the scene parser: the error context, the JSON field readers every section uses,
 * and one parser per top-level section. Each reader leaves its output as it is when the key is
 * absent, and reports "<file>: <json path>: expected <what>, got <value>" otherwise. */
#ifndef HAZE_SCENE_PARSE_H
#define HAZE_SCENE_PARSE_H

#include <cjson/cJSON.h>
#include <stdbool.h>

#include "haze/scene.h"

/* What parsing needs to report an error: the file and where the error goes. */
typedef struct scene_ctx {
    const char *file;
    haze_error *err;
} scene_ctx;

/* ---- JSON field readers (json.c) ------------------------------------------------------------ */

/* Fails with "expected <expected>, got <got>" at path. */
haze_status scene_bad(const scene_ctx *c, const char *path, const char *expected, const cJSON *got);

/* Fails on any key of obj not in the NULL-terminated list. */
haze_status scene_known_keys(const scene_ctx *c, const char *path, const cJSON *obj,
                             const char *const *keys);

/* A number in [lo, hi] (open ends when lo_open / hi_open). */
haze_status scene_get_number(const scene_ctx *c, const cJSON *obj, const char *path,
                             const char *key, double lo, bool lo_open, double hi, bool hi_open,
                             const char *expected, double *v);

/* A whole number in [lo, hi]. */
haze_status scene_get_int(const scene_ctx *c, const cJSON *obj, const char *path, const char *key,
                          double lo, double hi, const char *expected, double *v);

/* An array of 3 finite numbers, each >= lo. */
haze_status scene_get_vec3(const scene_ctx *c, const cJSON *obj, const char *path, const char *key,
                           double lo, const char *expected, double v[3]);

/* A string from a fixed NULL-terminated set; *index gets its position. */
haze_status scene_get_choice(const scene_ctx *c, const cJSON *obj, const char *path,
                             const char *key, const char *const *choices, int *index);

/* An enum's parse/name pair (name takes the value as an int; it returns "unknown" past the last
 * value, which ends the list of choices in the error message). */
typedef struct scene_enum {
    int (*parse)(const char *name);
    const char *(*name)(int value);
} scene_enum;

/* One of an enum's names; *value gets the enum value. */
haze_status scene_get_enum(const scene_ctx *c, const cJSON *obj, const char *path, const char *key,
                           const scene_enum *e, int *value);

/* root.key, which must be an object when present (*out NULL when absent). */
haze_status scene_get_object(const scene_ctx *c, const cJSON *root, const char *key,
                             const cJSON **out);

/* ---- Sections ---------------------------------------------------------------------------------
 */

void scene_mat_identity(double m[4][4]);

/* volume (required) and camera (volume.c). */
haze_status scene_parse_volume(const scene_ctx *c, const cJSON *v, haze_scene *scene);
haze_status scene_parse_camera(const scene_ctx *c, const cJSON *cam, haze_scene *scene);

/* material, with fire, shading and the transfer function (material.c). */
haze_status scene_parse_material(const scene_ctx *c, const cJSON *m, haze_scene *scene);

/* material.illustration (illustration.c). */
haze_status scene_parse_illustration(const scene_ctx *c, const cJSON *il, haze_illustration *out);
/* lights (lights.c). */
haze_status scene_parse_lights(const scene_ctx *c, const cJSON *arr, haze_scene *scene);

/* surface, and volume.use / volume.isovalue (surface.c). */
haze_status scene_parse_surface(const scene_ctx *c, const cJSON *sf, haze_scene *scene);
haze_status scene_parse_volume_use(const scene_ctx *c, const cJSON *v, haze_scene *scene);
/* camera.keys and lights[index].keys with their interpolation (animation.c). */
haze_status scene_parse_camera_keys(const scene_ctx *c, const cJSON *cam, haze_scene *scene);
haze_status scene_parse_light_keys(const scene_ctx *c, const cJSON *o, int index,
                                   haze_scene *scene);

/* render (render.c). */
haze_status scene_parse_render(const scene_ctx *c, const cJSON *r, haze_scene *scene);

/* render.quality and render.max_error (the error budget), and the pins of the render keys the
 * budget must keep (budget.c). */
haze_status scene_parse_budget(const scene_ctx *c, const cJSON *r, haze_scene *scene);
/* render's output keys: half, compression, tiled, region (output.c). */
haze_status scene_parse_output(const scene_ctx *c, const cJSON *r, haze_scene *scene);

#endif
