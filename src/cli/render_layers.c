/* haze render's image channels and AOV header attributes. See render_layers.h. */
#include "render_layers.h"

#include "haze/exr_deep.h"

#include <stdio.h>
#include <string.h>

haze_status haze_cli_layers_prepare(haze_scene *scene, haze_error *err)
{
    const char *group[HAZE_SCENE_MAX_LIGHTS];
    for (int i = 0; i < scene->light_count; ++i)
        group[i] = scene->light_group[i];
    return haze_aovs_set_groups(&scene->render.aovs, scene->light_count, group, err);
}

haze_status haze_cli_layers_image(const haze_scene *scene, int width, int height, haze_image **out,
                                  int *aov_channels, haze_error *err)
{
    static char aov[HAZE_AOV_MAX_CHANNELS][40];
    const char *names[5 + HAZE_AOV_MAX_CHANNELS] = {"R", "G", "B", "A", "Z"};
    const int n = haze_aovs_channels(&scene->render.aovs, aov);
    for (int c = 0; c < n; ++c)
        names[5 + c] = aov[c];
    *aov_channels = n;
    return haze_image_create(width, height, 5 + n, names, out, err);
}

haze_status haze_cli_layers_deep(const haze_scene *scene, const char *output, int width, int height,
                                 haze_deep_image **out, haze_error *err)
{
    *out = NULL;
    const size_t n = strlen(output), k = strlen(".deep.exr");
    const bool named = n >= k && strcmp(output + n - k, ".deep.exr") == 0;
    if (!scene->deep && !named)
        return HAZE_OK;
    const char *why = NULL;
    if (scene->render.spp != 1)
        why = "one ray per pixel (--spp 1): the rays of a pixel would overlap";
    else if (scene->render.integrate.estimator == HAZE_ESTIMATOR_RATIO)
        why = "march, exact or reference: ratio's roulette raises the transmittance";
    if (why != NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: deep output needs %s", output, why);
    haze_error bad;
    if (haze_exr_deep_check_compression(scene->compression, &bad) != HAZE_OK)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: %s", output, bad.message);
    /* The compressed deep path wrote one bad pixel in a test (docs/deep.md): until it is found,
     * a user's deep file is uncompressed rather than possibly wrong. */
    if (scene->compression == HAZE_EXR_COMPRESSION_RLE ||
        scene->compression == HAZE_EXR_COMPRESSION_ZIPS)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: deep output is written uncompressed for now (--compression none): "
                         "its %s path has a known defect",
                         output, haze_exr_compression_name(scene->compression));
    haze_status s = haze_deep_image_create(width, height, out, err);
    /* Every sample carries the AOV layers' channels, in the flat image's order. */
    char aov[HAZE_AOV_MAX_CHANNELS][40];
    const char *names[HAZE_AOV_MAX_CHANNELS];
    const int count = haze_aovs_channels(&scene->render.aovs, aov);
    for (int c = 0; c < count; ++c)
        names[c] = aov[c];
    if (s == HAZE_OK && count > 0)
        s = haze_deep_image_add_aovs(*out, count, names, err);
    if (s != HAZE_OK) {
        haze_deep_image_destroy(*out);
        *out = NULL;
    }
    return s;
}

int haze_cli_layers_attrs(const haze_scene *scene, haze_attr *attrs)
{
    const haze_aovs *a = &scene->render.aovs;
    int n = 0;
    for (int k = 0; k < HAZE_AOV_KIND_COUNT; ++k) {
        if (!haze_aovs_has(a, (haze_aov_kind)k))
            continue;
        const int layers = k == HAZE_AOV_LIGHT ? a->group_count : 1;
        for (int g = 0; g < layers; ++g) {
            haze_attr *t = &attrs[n++];
            memset(t, 0, sizeof *t);
            t->type = HAZE_ATTR_STRING;
            if (k == HAZE_AOV_LIGHT) {
                snprintf(t->name, sizeof t->name, "haze:aov:light.%s", a->group_name[g]);
                int m =
                    snprintf(t->v.s, sizeof t->v.s, "%s; lights", haze_aov_meaning(HAZE_AOV_LIGHT));
                for (int i = 0; i < 32 && m > 0 && m < (int)sizeof t->v.s; ++i)
                    if ((a->group_lights[g] >> i) & 1u)
                        m += snprintf(t->v.s + m, sizeof t->v.s - (size_t)m, " %d", i);
            } else {
                snprintf(t->name, sizeof t->name, "haze:aov:%s", haze_aov_name((haze_aov_kind)k));
                snprintf(t->v.s, sizeof t->v.s, "%s", haze_aov_meaning((haze_aov_kind)k));
            }
        }
    }
    return n;
}
