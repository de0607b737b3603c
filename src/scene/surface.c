/* The scene's surfaces: volume.use and volume.isovalue, and the "surface" section (a second grid
 * drawn as a surface, and the shading of whichever grid is one). */
#include "scene_parse.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../enum_names.h"

static const char *const use_names[] = {"auto", "density", "fog", "surface"};

int haze_grid_use_parse(const char *name)
{
    return haze_enum_parse(use_names, HAZE_ENUM_COUNT(use_names), name);
}

const char *haze_grid_use_name(haze_grid_use u)
{
    return haze_enum_name(use_names, HAZE_ENUM_COUNT(use_names), (int)u);
}

haze_grid_use haze_grid_use_resolve(haze_grid_use u, haze_grid_class c)
{
    if (u != HAZE_GRID_USE_AUTO)
        return u;
    return c == HAZE_GRID_LEVEL_SET ? HAZE_GRID_USE_SURFACE : HAZE_GRID_USE_DENSITY;
}

static const char *use_name(int v)
{
    return haze_grid_use_name((haze_grid_use)v);
}

static const char *shader_name(int v)
{
    return haze_shader_name((haze_shader)v);
}

/* An isovalue at path.isovalue: any finite number. */
static haze_status isovalue(const scene_ctx *c, const cJSON *obj, const char *path,
                            haze_scene_surface *sf)
{
    if (!cJSON_HasObjectItem(obj, "isovalue"))
        return HAZE_OK;
    sf->has_isovalue = true;
    return scene_get_number(c, obj, path, "isovalue", -HUGE_VAL, true, HUGE_VAL, true,
                            "a finite number", &sf->isovalue);
}

haze_status scene_parse_volume_use(const scene_ctx *c, const cJSON *v, haze_scene *scene)
{
    static const scene_enum uses = {haze_grid_use_parse, use_name};
    int use = (int)scene->volume.use;
    haze_status s = scene_get_enum(c, v, "volume", "use", &uses, &use);
    scene->volume.use = (haze_grid_use)use;
    if (s == HAZE_OK)
        s = isovalue(c, v, "volume", &scene->surface);
    return s;
}

haze_status scene_parse_surface(const scene_ctx *c, const cJSON *sf, haze_scene *scene)
{
    static const char *const keys[] = {"file", "grid", "isovalue", "shader", "color", NULL};
    static const scene_enum shaders = {haze_shader_parse, shader_name};
    haze_scene_surface *out = &scene->surface;
    haze_status s = scene_known_keys(c, "surface", sf, keys);
    if (s != HAZE_OK)
        return s;
    const cJSON *file = cJSON_GetObjectItemCaseSensitive(sf, "file");
    if (file != NULL) {
        if (!cJSON_IsString(file) || file->valuestring[0] == '\0' ||
            strlen(file->valuestring) >= sizeof out->file)
            return scene_bad(c, "surface.file", "the path of a .vdb file", file);
        strcpy(out->file, file->valuestring);
    }
    const cJSON *grid = cJSON_GetObjectItemCaseSensitive(sf, "grid");
    if (grid != NULL) {
        if (!cJSON_IsString(grid) || strlen(grid->valuestring) >= sizeof out->grid)
            return scene_bad(c, "surface.grid", "a grid name", grid);
        snprintf(out->grid, sizeof out->grid, "%s",
                 grid->valuestring[0] == '\0' ? "[0]" : grid->valuestring);
        if (out->file[0] == '\0') /* a grid of the volume's file */
            snprintf(out->file, sizeof out->file, "%s", scene->volume.file);
    }
    int shader = (int)out->shader;
    if ((s = isovalue(c, sf, "surface", out)) != HAZE_OK ||
        (s = scene_get_enum(c, sf, "surface", "shader", &shaders, &shader)) != HAZE_OK)
        return s;
    out->shader = (haze_shader)shader;
    return scene_get_vec3(c, sf, "surface", "color", 0.0, "an array of 3 numbers >= 0", out->color);
}
