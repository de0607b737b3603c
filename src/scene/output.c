/* The scene's output keys in its render section: which pixels (region) and how the EXR stores
 * them (half, compression, tiles). */
#include "scene_parse.h"

#include <math.h>
#include <stdio.h>

static const char *compression_name(int v)
{
    return haze_exr_compression_name((haze_exr_compression)v);
}

/* A whole number in [lo, hi], or false. */
static bool whole(const cJSON *e, double lo, double hi, int *out)
{
    if (!cJSON_IsNumber(e) || e->valuedouble != floor(e->valuedouble) || e->valuedouble < lo ||
        e->valuedouble > hi)
        return false;
    *out = (int)e->valuedouble;
    return true;
}

/* render.half: true or false (color channels, as before), or "none", "color", "all". */
static haze_status parse_half(const scene_ctx *c, const cJSON *r, haze_scene *scene)
{
    const cJSON *half = cJSON_GetObjectItemCaseSensitive(r, "half");
    if (half == NULL)
        return HAZE_OK;
    if (cJSON_IsBool(half)) {
        scene->half = cJSON_IsTrue(half) ? HAZE_EXR_HALF_COLOR : HAZE_EXR_HALF_NONE;
        return HAZE_OK;
    }
    const int h = cJSON_IsString(half) ? haze_exr_half_parse(half->valuestring) : -1;
    if (h < 0)
        return scene_bad(c, "render.half",
                         cJSON_IsString(half) ? "\"none\", \"color\" or \"all\"" : "true or false",
                         half);
    scene->half = (haze_exr_half)h;
    return HAZE_OK;
}

/* render.tiled: a tile side, or [width, height]. */
static haze_status parse_tiled(const scene_ctx *c, const cJSON *r, haze_scene *scene)
{
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(r, "tiled");
    if (t == NULL)
        return HAZE_OK;
    int w = 0, h = 0;
    const bool ok = cJSON_IsArray(t) ? cJSON_GetArraySize(t) == 2 &&
                                           whole(cJSON_GetArrayItem(t, 0), 1, 65536, &w) &&
                                           whole(cJSON_GetArrayItem(t, 1), 1, 65536, &h)
                                     : whole(t, 1, 65536, &w) && (h = w) > 0;
    if (!ok)
        return scene_bad(c, "render.tiled", "a tile side or [width, height], from 1 to 65536", t);
    scene->tile_width = w;
    scene->tile_height = h;
    return HAZE_OK;
}

/* render.region: [x0, y0, x1, y1], pixel corners, x1 and y1 exclusive; whether it fits the image
 * is checked once the resolution is final (flags may change it). */
static haze_status parse_region(const scene_ctx *c, const cJSON *r, haze_scene *scene)
{
    const cJSON *g = cJSON_GetObjectItemCaseSensitive(r, "region");
    if (g == NULL)
        return HAZE_OK;
    int v[4] = {0, 0, 0, 0};
    bool ok = cJSON_IsArray(g) && cJSON_GetArraySize(g) == 4;
    for (int i = 0; i < 4 && ok; ++i)
        ok = whole(cJSON_GetArrayItem(g, i), 0, 65536, &v[i]);
    if (!ok || v[0] >= v[2] || v[1] >= v[3])
        return scene_bad(c, "render.region",
                         "[x0, y0, x1, y1] with 0 <= x0 < x1 and 0 <= y0 < y1 (x1, y1 exclusive)",
                         g);
    const haze_pixel_region region = {v[0], v[1], v[2], v[3]};
    scene->render.region = region;
    return HAZE_OK;
}

haze_status scene_parse_output(const scene_ctx *c, const cJSON *r, haze_scene *scene)
{
    static const scene_enum compressions = {haze_exr_compression_parse, compression_name};
    haze_status s = parse_half(c, r, scene);
    int comp = (int)scene->compression;
    if (s == HAZE_OK)
        s = scene_get_enum(c, r, "render", "compression", &compressions, &comp);
    scene->compression = (haze_exr_compression)comp;
    if (s == HAZE_OK)
        s = parse_tiled(c, r, scene);
    if (s == HAZE_OK)
        s = parse_region(c, r, scene);
    return s;
}
