/* The scene's render section: resolution, sampling, the estimator and its options. */
#include "scene_parse.h"

#include "haze/ranges.h"

#include <math.h>
#include <stdio.h>

static const char *estimator_name(int v)
{
    return haze_estimator_name((haze_estimator)v);
}

static const char *traversal_name(int v)
{
    return haze_traversal_name((haze_traversal)v);
}

static const char *filter_name(int v)
{
    return haze_filter_name((haze_filter)v);
}

static const char *shadows_name(int v)
{
    return haze_shadows_name((haze_shadows)v);
}

static const char *compositing_name(int v)
{
    return haze_compositing_name((haze_compositing)v);
}

/* render.resolution: [width, height], into the camera. */
static haze_status parse_resolution(const scene_ctx *c, const cJSON *r, haze_scene *scene)
{
    const cJSON *res = cJSON_GetObjectItemCaseSensitive(r, "resolution");
    if (res == NULL)
        return HAZE_OK;
    if (!cJSON_IsArray(res) || cJSON_GetArraySize(res) != 2)
        return scene_bad(c, "render.resolution", "[width, height]", res);
    int *dims[2] = {&scene->camera.width, &scene->camera.height};
    for (int i = 0; i < 2; ++i) {
        const cJSON *e = cJSON_GetArrayItem(res, i);
        char p[64];
        snprintf(p, sizeof p, "render.resolution[%d]", i);
        if (!cJSON_IsNumber(e) || e->valuedouble != floor(e->valuedouble) || e->valuedouble < 1 ||
            e->valuedouble > HAZE_IMAGE_MAX_SIDE)
            return scene_bad(c, p, "a whole number from 1 to 65536", e);
        *dims[i] = (int)e->valuedouble;
    }
    if ((long long)scene->camera.width * scene->camera.height > HAZE_IMAGE_MAX_PIXELS)
        return haze_fail(c->err, HAZE_ERR_PARSE,
                         "%s: render.resolution: %dx%d is more than %lld pixels (16384x16384)",
                         c->file, scene->camera.width, scene->camera.height, HAZE_IMAGE_MAX_PIXELS);
    return HAZE_OK;
}

/* render.shutter [open, close] in frames, open <= close; render.fps > 0 (motion blur). */
static haze_status parse_shutter(const scene_ctx *c, const cJSON *r, haze_scene *scene)
{
    const cJSON *sh = cJSON_GetObjectItemCaseSensitive(r, "shutter");
    const char *expected = "[open, close] in frames, open <= close, each within 1000";
    if (sh != NULL) {
        const cJSON *a = cJSON_GetArrayItem(sh, 0), *b = cJSON_GetArrayItem(sh, 1);
        if (!cJSON_IsArray(sh) || cJSON_GetArraySize(sh) != 2 || !cJSON_IsNumber(a) ||
            !cJSON_IsNumber(b) || !(fabs(a->valuedouble) <= 1000.0) ||
            !(fabs(b->valuedouble) <= 1000.0) || a->valuedouble > b->valuedouble)
            return scene_bad(c, "render.shutter", expected, sh);
        scene->shutter.open = a->valuedouble;
        scene->shutter.close = b->valuedouble;
        scene->shutter.given = true;
    }
    return scene_get_number(c, r, "render", "fps", 0.0, true, 1e6, false, "frames per second, > 0",
                            &scene->shutter.fps);
}

haze_status scene_parse_render(const scene_ctx *c, const cJSON *r, haze_scene *scene)
{
    static const char *const keys[] = {
        "resolution", "spp", "step_voxels", "estimator", "traversal", "filter", "seed", "t_min",
        "z_alpha", "half", "shadow_step_voxels", "shadows", "light_cache_factor", "compositing",
        "reference_subdivisions", "shadow_estimator", "scatter_step_voxels", "aovs",
        /* motion blur */
        "shutter", "fps",
        /* output keys (output.c) */
        "compression", "tiled", "region",
        /* error budget (budget.c) */
        "quality", "max_error",
        /* vdb_render's light gain */
        "light_gain", NULL};
    static const scene_enum estimators = {haze_estimator_parse, estimator_name};
    static const scene_enum traversals = {haze_traversal_parse, traversal_name};
    static const scene_enum filters = {haze_filter_parse, filter_name};
    static const scene_enum shadows = {haze_shadows_parse, shadows_name};
    static const scene_enum compositing = {haze_compositing_parse, compositing_name};
    haze_render_options *o = &scene->render;
    haze_status s = scene_known_keys(c, "render", r, keys);
    if (s == HAZE_OK && (s = parse_resolution(c, r, scene)) != HAZE_OK)
        return s;
    double spp = o->spp, seed = (double)o->seed;
    if (s == HAZE_OK)
        s = scene_get_int(c, r, "render", "spp", 1, 1 << 20, "a whole number from 1 to 1048576",
                          &spp);
    if (s == HAZE_OK)
        s = scene_get_int(c, r, "render", "seed", 0, 9007199254740992.0, "a whole number >= 0",
                          &seed);
    o->spp = (int)spp;
    o->seed = (uint64_t)seed;
    if (s == HAZE_OK)
        s = scene_get_number(c, r, "render", "step_voxels", HAZE_STEP_VOXELS_MIN, false,
                             HAZE_STEP_VOXELS_MAX, false, HAZE_STEP_VOXELS_RANGE,
                             &o->integrate.step_voxels);
    if (s == HAZE_OK)
        s = scene_get_number(c, r, "render", "shadow_step_voxels", HAZE_STEP_VOXELS_MIN, false,
                             HAZE_STEP_VOXELS_MAX, false, HAZE_STEP_VOXELS_RANGE,
                             &scene->shadow_step_voxels);
    if (s == HAZE_OK)
        s = scene_get_number(c, r, "render", "scatter_step_voxels", 0.0, false,
                             HAZE_STEP_VOXELS_MAX, false, "0 or " HAZE_STEP_VOXELS_RANGE,
                             &o->integrate.scatter_step_voxels);
    if (s == HAZE_OK && o->integrate.scatter_step_voxels > 0.0 &&
        o->integrate.scatter_step_voxels < HAZE_STEP_VOXELS_MIN)
        return scene_bad(c, "render.scatter_step_voxels", "0 or " HAZE_STEP_VOXELS_RANGE,
                         cJSON_GetObjectItemCaseSensitive(r, "scatter_step_voxels"));
    if (s == HAZE_OK)
        s = scene_get_number(c, r, "render", "light_gain", 0.0, false, 1e6, false,
                             "a light gain from 0 to 1e6 (0: none)", &scene->light_gain);
    if (s == HAZE_OK)
        s = scene_get_number(c, r, "render", "t_min", 0.0, false, 1.0, true,
                             "a transmittance in [0, 1)", &o->integrate.t_min);
    if (s == HAZE_OK)
        s = scene_get_number(c, r, "render", "z_alpha", 0.0, true, 1.0, false, "an alpha in (0, 1]",
                             &o->integrate.z_alpha);
    int est = (int)o->integrate.estimator, trav = (int)o->integrate.traversal,
        filt = (int)o->integrate.filter, shad = (int)o->shadows,
        comp = (int)o->integrate.compositing;
    double factor = o->light_cache_factor, subdiv = o->integrate.reference_subdivisions;
    if (s == HAZE_OK)
        s = scene_get_enum(c, r, "render", "estimator", &estimators, &est);
    if (s == HAZE_OK)
        s = scene_get_enum(c, r, "render", "shadows", &shadows, &shad);
    int shadow_est = o->integrate.shadow_estimator - 1;
    if (s == HAZE_OK)
        s = scene_get_enum(c, r, "render", "shadow_estimator", &estimators, &shadow_est);
    o->integrate.shadow_estimator = shadow_est + 1;
    if (s == HAZE_OK)
        s = scene_get_enum(c, r, "render", "compositing", &compositing, &comp);
    if (s == HAZE_OK)
        s = scene_get_int(c, r, "render", "light_cache_factor", 0, 64,
                          "a whole number from 0 to 64", &factor);
    if (s == HAZE_OK)
        s = scene_get_int(c, r, "render", "reference_subdivisions", 1, 256,
                          "a whole number from 1 to 256", &subdiv);
    o->integrate.estimator = (haze_estimator)est;
    o->shadows = (haze_shadows)shad;
    o->integrate.compositing = (haze_compositing)comp;
    o->light_cache_factor = (int)factor;
    o->integrate.reference_subdivisions = (int)subdiv;
    if (s == HAZE_OK)
        s = scene_get_enum(c, r, "render", "traversal", &traversals, &trav);
    if (s == HAZE_OK)
        s = scene_get_enum(c, r, "render", "filter", &filters, &filt);
    o->integrate.traversal = (haze_traversal)trav;
    o->integrate.filter = (haze_filter)filt;
    if (s == HAZE_OK)
        s = scene_parse_budget(c, r, scene);
    const cJSON *aovs = cJSON_GetObjectItemCaseSensitive(r, "aovs");
    if (s == HAZE_OK && aovs != NULL) {
        if (!cJSON_IsArray(aovs))
            return scene_bad(c, "render.aovs", "an array of AOV names", aovs);
        for (int i = 0; i < cJSON_GetArraySize(aovs); ++i) {
            const cJSON *e = cJSON_GetArrayItem(aovs, i);
            char p[48];
            snprintf(p, sizeof p, "render.aovs[%d]", i);
            if (!cJSON_IsString(e) || haze_aov_parse(e->valuestring) < 0)
                return scene_bad(c, p,
                                 "one of \"emission\", \"scatter\", \"light\", "
                                 "\"transmittance\", \"tau\", \"depth_front\", \"depth_back\", "
                                 "\"normal\", \"position\"",
                                 e);
            o->aovs.kinds |= 1u << (unsigned)haze_aov_parse(e->valuestring);
        }
    }
    if (s == HAZE_OK)
        s = parse_shutter(c, r, scene);
    if (s == HAZE_OK)
        s = scene_parse_output(c, r, scene);
    return s;
}
