/* The scene's error budget: render.quality or render.max_error, and which render keys it keeps. */
#include "scene_parse.h"

#include <math.h>

haze_status scene_parse_budget(const scene_ctx *c, const cJSON *r, haze_scene *scene)
{
    static const struct {
        const char *key;
        unsigned pin;
    } pins[] = {{"estimator", HAZE_PIN_ESTIMATOR},
                {"step_voxels", HAZE_PIN_STEP},
                {"shadow_estimator", HAZE_PIN_SHADOW_ESTIMATOR},
                {"shadows", HAZE_PIN_SHADOWS},
                {"light_cache_factor", HAZE_PIN_LIGHT_CACHE_FACTOR},
                {"shadow_step_voxels", HAZE_PIN_SHADOW_STEP},
                {"scatter_step_voxels", HAZE_PIN_SCATTER_STEP}};
    for (size_t i = 0; i < sizeof pins / sizeof pins[0]; ++i)
        if (cJSON_GetObjectItemCaseSensitive(r, pins[i].key) != NULL)
            scene->pinned |= pins[i].pin;
    const cJSON *quality = cJSON_GetObjectItemCaseSensitive(r, "quality");
    const cJSON *max_error = cJSON_GetObjectItemCaseSensitive(r, "max_error");
    if (quality != NULL && max_error != NULL)
        return haze_fail(c->err, HAZE_ERR_PARSE,
                         "%s: render.quality and render.max_error: give one, not both", c->file);
    if (quality != NULL &&
        (!cJSON_IsString(quality) || !haze_quality_parse(quality->valuestring, &scene->max_error)))
        return scene_bad(c, "render.quality", "draft, preview, final or fixed", quality);
    return scene_get_number(c, r, "render", "max_error", 0.0, true, HUGE_VAL, true,
                            "an RGB RMSE > 0", &scene->max_error);
}
