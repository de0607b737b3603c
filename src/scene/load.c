/* Scene files: reading the JSON, the sections in order, and the checks that span sections.
 * Defaults for every field are set here, in haze_scene_defaults. */
#include "scene_parse.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_SCENE_BYTES (16u << 20)

void haze_scene_defaults(haze_scene *scene)
{
    memset(scene, 0, sizeof *scene);
    scene_mat_identity(scene->volume.placement);
    const haze_camera_desc cam = HAZE_CAMERA_DESC_AUTO;
    scene->camera = cam;
    const haze_material mat = HAZE_MATERIAL_DEFAULT;
    scene->material = mat;
    scene->material.sigma = 0.05;
    scene->sigma_per_voxel = true;
    const haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    scene->render = ro;
    scene->shadow_step_voxels = HAZE_SHADOW_STEP_VOXELS;
    scene->max_error = HAZE_BUDGET_PREVIEW;
    /* Surfaces: a light grey diffuse at isovalue 0. */
    scene->surface.shader = HAZE_SHADER_DIFFUSE;
    scene->surface.color[0] = scene->surface.color[1] = scene->surface.color[2] = 0.8;
    strcpy(scene->dir, ".");
}

/* The line of byte offset `at` in text, from 1. */
static int line_of(const char *text, size_t at)
{
    int line = 1;
    for (size_t i = 0; i < at && text[i]; ++i)
        line += text[i] == '\n';
    return line;
}

/* The whole file as a NUL-terminated string (caller frees *out), refusing more than 16 MiB. */
static haze_status read_text(const char *path, char **out, size_t *size, haze_error *err)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return haze_fail(err, HAZE_ERR_IO, "%s: %s", path, strerror(errno));
    /* The buffer fits the file (a scene is small; a huge file is refused below). */
    long guess = -1;
    if (fseek(f, 0, SEEK_END) == 0)
        guess = ftell(f);
    rewind(f);
    const size_t cap = guess >= 0 && guess <= (long)MAX_SCENE_BYTES ? (size_t)guess + 1
                                                                    : (size_t)MAX_SCENE_BYTES + 1;
    char *text = malloc(cap + 1);
    if (text == NULL) {
        fclose(f);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    const size_t n = fread(text, 1, cap, f);
    const bool read_error = ferror(f) != 0;
    fclose(f);
    if (read_error || n > MAX_SCENE_BYTES) {
        free(text);
        return haze_fail(err, read_error ? HAZE_ERR_IO : HAZE_ERR_PARSE, "%s: %s", path,
                         read_error ? "cannot read file (is it a directory?)"
                                    : "larger than 16 MiB, not a scene file");
    }
    text[n] = '\0';
    *out = text;
    *size = n;
    return HAZE_OK;
}

/* The rules that span sections: what the model needs, and grids it would not read. */
static haze_status check_across_sections(const haze_scene *scene, haze_error *err)
{
    if (scene->material.model == HAZE_MODEL_SINGLE_SCATTER && scene->light_count == 0)
        return haze_fail(err, HAZE_ERR_PARSE,
                         "%s: material.model: single_scatter needs at least one entry in lights",
                         scene->path);
    if (scene->material.model == HAZE_MODEL_TRANSFER_FUNCTION && !scene->has_transfer)
        return haze_fail(err, HAZE_ERR_PARSE,
                         "%s: material.transfer_function: missing (the transfer_function model "
                         "needs control points)",
                         scene->path);
    if (scene->volume.temperature_grid[0] != '\0' &&
        (!(scene->material.fire.intensity > 0.0) || !haze_model_emits(scene->material.model)))
        return haze_fail(
            err, HAZE_ERR_PARSE,
            "%s: volume.temperature_grid: unused (it needs material.fire.intensity > 0 "
            "and an emitting model: emission_absorption or single_scatter)",
            scene->path);
    if (scene->volume.emission_grid[0] != '\0' && !haze_model_emits(scene->material.model))
        return haze_fail(err, HAZE_ERR_PARSE,
                         "%s: volume.emission_grid: unused (it needs an emitting model: "
                         "emission_absorption or single_scatter)",
                         scene->path);
    if (scene->volume.color_grid[0] != '\0' && !haze_model_emits(scene->material.model))
        return haze_fail(
            err, HAZE_ERR_PARSE,
            "%s: volume.color_grid: unused (it tints emission and scattering: it needs "
            "emission_absorption or single_scatter)",
            scene->path);
    return HAZE_OK;
}

haze_status haze_scene_load(const char *path, haze_scene *scene, haze_error *err)
{
    haze_scene_defaults(scene);
    if (strlen(path) >= sizeof scene->path)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%.200s...: path too long", path);
    strcpy(scene->path, path);
    const char *slash = strrchr(path, '/');
    if (slash != NULL) {
        const size_t n = (size_t)(slash - path);
        memcpy(scene->dir, path, n ? n : 1);
        scene->dir[n ? n : 1] = '\0';
    }
    char *text = NULL;
    size_t n = 0;
    haze_status s = read_text(path, &text, &n, err);
    if (s != HAZE_OK)
        return s;
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithOpts(text, &end, true);
    scene_ctx c = {path, err};
    if (root == NULL) {
        const size_t at = end ? (size_t)(end - text) : 0;
        s = haze_fail(err, HAZE_ERR_PARSE, "%s:%d: malformed JSON near \"%.20s\"", path,
                      line_of(text, at), at < n ? text + at : "");
        goto done;
    }
    if (!cJSON_IsObject(root)) {
        s = scene_bad(&c, "(top level)", "an object", root);
        goto done;
    }
    static const char *const keys[] = {"description", "volume", "camera",  "material",
                                       "render",      "lights", "surface", NULL};
    if ((s = scene_known_keys(&c, "", root, keys)) != HAZE_OK)
        goto done;
    if (cJSON_HasObjectItem(root, "lights") &&
        (s = scene_parse_lights(&c, cJSON_GetObjectItemCaseSensitive(root, "lights"), scene)) !=
            HAZE_OK)
        goto done;
    const cJSON *desc = cJSON_GetObjectItemCaseSensitive(root, "description");
    if (desc != NULL && !cJSON_IsString(desc)) {
        s = scene_bad(&c, "description", "a string", desc);
        goto done;
    }
    const cJSON *obj;
    if ((s = scene_get_object(&c, root, "volume", &obj)) != HAZE_OK)
        goto done;
    if (obj == NULL) {
        s = haze_fail(err, HAZE_ERR_PARSE, "%s: volume: missing (a scene needs a volume)", path);
        goto done;
    }
    if ((s = scene_parse_volume(&c, obj, scene)) != HAZE_OK)
        goto done;
    if ((s = scene_get_object(&c, root, "camera", &obj)) != HAZE_OK ||
        (obj && (s = scene_parse_camera(&c, obj, scene)) != HAZE_OK))
        goto done;
    if ((s = scene_get_object(&c, root, "material", &obj)) != HAZE_OK ||
        (obj && (s = scene_parse_material(&c, obj, scene)) != HAZE_OK))
        goto done;
    if ((s = scene_get_object(&c, root, "surface", &obj)) != HAZE_OK ||
        (obj && (s = scene_parse_surface(&c, obj, scene)) != HAZE_OK))
        goto done;
    if ((s = scene_get_object(&c, root, "render", &obj)) != HAZE_OK ||
        (obj && (s = scene_parse_render(&c, obj, scene)) != HAZE_OK))
        goto done;
    s = check_across_sections(scene, err);
    if (s == HAZE_OK)
        haze_scene_at_frame(scene, -HUGE_VAL); /* without a frame: as at the first keys */
done:
    cJSON_Delete(root);
    free(text);
    return s;
}
