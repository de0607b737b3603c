/* The scene's lights: directional, point, spot and ambient. */
#include "scene_parse.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The light's AOV layer name: "group", else "name", else "" (haze_aovs_set_groups). */
static haze_status parse_group(const scene_ctx *c, const cJSON *o, const char *path,
                               char group[HAZE_AOV_GROUP_NAME_SIZE])
{
    group[0] = '\0';
    static const char *const keys[] = {"name", "group"};
    for (int k = 0; k < 2; ++k) {
        const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, keys[k]);
        if (v == NULL)
            continue;
        char p[48];
        snprintf(p, sizeof p, "%s.%s", path, keys[k]);
        haze_aovs probe = {0};
        const char *name = cJSON_IsString(v) ? v->valuestring : NULL;
        if (name == NULL || haze_aovs_set_groups(&probe, 1, &name, NULL) != HAZE_OK)
            return scene_bad(c, p, "a name of 1 to 23 letters, digits, '_' or '-'", v);
        snprintf(group, HAZE_AOV_GROUP_NAME_SIZE, "%s", name);
    }
    return HAZE_OK;
}

static haze_status parse_light(const scene_ctx *c, const cJSON *o, int index, haze_light *l,
                               char group[HAZE_AOV_GROUP_NAME_SIZE])
{
    static const char *const keys[] = {"type",          "direction", "position",  "color",
                                       "intensity",     "cone_deg",  "inner_deg", "keys",
                                       "interpolation", "name",      "group",     NULL};
    static const char *const types[] = {"directional", "point", "spot", "ambient", NULL};
    char path[32];
    snprintf(path, sizeof path, "lights[%d]", index);
    if (!cJSON_IsObject(o))
        return scene_bad(c, path, "an object", o);
    haze_status s = scene_known_keys(c, path, o, keys);
    int type = -1;
    if (s == HAZE_OK && !cJSON_HasObjectItem(o, "type")) {
        char p[48];
        snprintf(p, sizeof p, "%s.type", path);
        return scene_bad(c, p, "one of \"directional\", \"point\", \"spot\", \"ambient\"", NULL);
    }
    if (s == HAZE_OK)
        s = scene_get_choice(c, o, path, "type", types, &type);
    if (s == HAZE_OK)
        s = parse_group(c, o, path, group);
    if (s != HAZE_OK)
        return s;
    memset(l, 0, sizeof *l);
    l->type = (haze_light_type)type;
    double color[3] = {1, 1, 1}, intensity = 1.0;
    s = scene_get_vec3(c, o, path, "color", 0.0, "an array of 3 non-negative numbers", color);
    if (s == HAZE_OK)
        s = scene_get_number(c, o, path, "intensity", 0.0, false, HUGE_VAL, true,
                             "a non-negative intensity", &intensity);
    for (int a = 0; a < 3; ++a)
        l->color[a] = color[a] * intensity;
    const bool aimed = type == HAZE_LIGHT_DIRECTIONAL || type == HAZE_LIGHT_SPOT;
    const bool placed = type == HAZE_LIGHT_POINT || type == HAZE_LIGHT_SPOT;
    const char *need[2] = {aimed ? "direction" : NULL, placed ? "position" : NULL};
    for (int n = 0; n < 2 && s == HAZE_OK; ++n) {
        if (need[n] != NULL && !cJSON_HasObjectItem(o, need[n])) {
            char p[48];
            snprintf(p, sizeof p, "%s.%s", path, need[n]);
            return scene_bad(c, p, "an array of 3 numbers (required for this light type)", NULL);
        }
    }
    if (s == HAZE_OK && aimed) {
        s = scene_get_vec3(c, o, path, "direction", -HUGE_VAL, "a non-zero array of 3 numbers",
                           l->direction);
        const double n =
            sqrt(l->direction[0] * l->direction[0] + l->direction[1] * l->direction[1] +
                 l->direction[2] * l->direction[2]);
        if (s == HAZE_OK && !(n > 0.0)) {
            char p[48];
            snprintf(p, sizeof p, "%s.direction", path);
            return scene_bad(c, p, "a non-zero array of 3 numbers", NULL);
        }
        for (int a = 0; a < 3 && s == HAZE_OK; ++a)
            l->direction[a] /= n;
    }
    if (s == HAZE_OK && placed)
        s = scene_get_vec3(c, o, path, "position", -HUGE_VAL, "an array of 3 numbers", l->position);
    if (s == HAZE_OK && type == HAZE_LIGHT_SPOT) {
        double cone = 30.0, inner = -1.0;
        s = scene_get_number(c, o, path, "cone_deg", 0.0, true, 180.0, true, "degrees in (0, 180)",
                             &cone);
        if (s == HAZE_OK)
            s = scene_get_number(c, o, path, "inner_deg", 0.0, false, cone, true,
                                 "degrees in [0, cone_deg)", &inner);
        if (inner < 0.0)
            inner = 0.8 * cone;
        const double deg = 3.14159265358979323846 / 360.0; /* half angle, in radians */
        l->cos_outer = cos(cone * deg);
        l->cos_inner = cos(inner * deg);
    }
    return s;
}

haze_status scene_parse_lights(const scene_ctx *c, const cJSON *arr, haze_scene *scene)
{
    if (!cJSON_IsArray(arr))
        return scene_bad(c, "lights", "an array of lights", arr);
    const int n = cJSON_GetArraySize(arr);
    if (n > HAZE_SCENE_MAX_LIGHTS)
        return haze_fail(c->err, HAZE_ERR_PARSE, "%s: lights: at most %d lights, got %d", c->file,
                         HAZE_SCENE_MAX_LIGHTS, n);
    for (int i = 0; i < n; ++i) {
        const cJSON *o = cJSON_GetArrayItem(arr, i);
        haze_status s = parse_light(c, o, i, &scene->lights[i], scene->light_group[i]);
        if (s == HAZE_OK)
            s = scene_parse_light_keys(c, o, i, scene);
        if (s != HAZE_OK)
            return s;
    }
    scene->light_count = n;
    return HAZE_OK;
}
