/* Keyframes in scenes: camera.keys and lights[i].keys, and the scene at a frame. Each key is an
 * object with a frame and any of the values it animates; each value's curve is made of the keys
 * that give it (scenes/README.md). */
#include "scene_parse.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* One value of one key: appended to its curve when the key has it. */
typedef struct key_value {
    const char *key;
    int dims;           /* 1 or 3 */
    double lo;          /* each component >= lo (or > lo when lo_open) */
    bool lo_open, unit; /* unit: a non-zero direction, stored normalized */
    double hi;          /* 1 component: < hi (HUGE_VAL: none) */
    const char *expected;
    haze_curve *curve;
} key_value;

static haze_status parse_key(const scene_ctx *c, const cJSON *k, const char *path,
                             key_value *values, int n_values)
{
    if (!cJSON_IsObject(k))
        return scene_bad(c, path, "an object with a frame", k);
    const cJSON *frame = cJSON_GetObjectItemCaseSensitive(k, "frame");
    char p[128];
    snprintf(p, sizeof p, "%s.frame", path);
    if (!cJSON_IsNumber(frame) || !isfinite(frame->valuedouble))
        return scene_bad(c, p, "a frame number", frame);
    for (int i = 0; i < n_values; ++i) {
        key_value *kv = &values[i];
        if (!cJSON_HasObjectItem(k, kv->key))
            continue;
        double v[3] = {0, 0, 0};
        haze_status s = kv->dims == 3
                            ? scene_get_vec3(c, k, path, kv->key, kv->unit ? -HUGE_VAL : kv->lo,
                                             kv->expected, v)
                            : scene_get_number(c, k, path, kv->key, kv->lo, kv->lo_open, kv->hi,
                                               true, kv->expected, &v[0]);
        if (s != HAZE_OK)
            return s;
        snprintf(p, sizeof p, "%s.%s", path, kv->key);
        if (kv->unit) {
            const double len = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            if (!(len > 0.0))
                return scene_bad(c, p, kv->expected, cJSON_GetObjectItemCaseSensitive(k, kv->key));
            for (int a = 0; a < 3; ++a)
                v[a] /= len;
        }
        const haze_curve *cv = kv->curve;
        if (cv->count == HAZE_CURVE_MAX_KEYS)
            return haze_fail(c->err, HAZE_ERR_PARSE, "%s: %s: more than %d keys", c->file, p,
                             HAZE_CURVE_MAX_KEYS);
        if (!haze_curve_add(kv->curve, frame->valuedouble, v)) {
            snprintf(p, sizeof p, "%s.frame", path);
            char want[96];
            snprintf(want, sizeof want, "a frame after the previous %s key's (%g)", kv->key,
                     cv->frame[cv->count - 1]);
            return scene_bad(c, p, want, frame);
        }
    }
    return HAZE_OK;
}

static const char *interpolation_name(int v)
{
    return haze_interpolation_name((haze_interpolation)v);
}

/* obj.keys (an array of keys) and obj.interpolation, at path. */
static haze_status parse_keys(const scene_ctx *c, const cJSON *obj, const char *path,
                              const char *const *key_names, key_value *values, int n_values,
                              haze_interpolation *interpolation)
{
    static const scene_enum interpolations = {haze_interpolation_parse, interpolation_name};
    int interp = (int)*interpolation;
    haze_status s = scene_get_enum(c, obj, path, "interpolation", &interpolations, &interp);
    *interpolation = (haze_interpolation)interp;
    const cJSON *keys = cJSON_GetObjectItemCaseSensitive(obj, "keys");
    if (s != HAZE_OK || keys == NULL)
        return s;
    char p[96];
    snprintf(p, sizeof p, "%s.keys", path);
    if (!cJSON_IsArray(keys) || cJSON_GetArraySize(keys) == 0)
        return scene_bad(c, p, "an array of keys", keys);
    const int n = cJSON_GetArraySize(keys);
    for (int i = 0; i < n && s == HAZE_OK; ++i) {
        char pk[112];
        snprintf(pk, sizeof pk, "%s[%d]", p, i);
        const cJSON *k = cJSON_GetArrayItem(keys, i);
        s = cJSON_IsObject(k) ? scene_known_keys(c, pk, k, key_names) : HAZE_OK;
        if (s == HAZE_OK)
            s = parse_key(c, k, pk, values, n_values);
    }
    return s;
}

haze_status scene_parse_camera_keys(const scene_ctx *c, const cJSON *cam, haze_scene *scene)
{
    static const char *const names[] = {"frame", "eye", "lookat", "up", "fov_deg", NULL};
    haze_scene_animation *a = &scene->animation;
    key_value values[] = {
        {"eye", 3, -HUGE_VAL, false, false, HUGE_VAL, "an array of 3 numbers", &a->eye},
        {"lookat", 3, -HUGE_VAL, false, false, HUGE_VAL, "an array of 3 numbers", &a->lookat},
        {"up", 3, 0, false, true, HUGE_VAL, "a non-zero array of 3 numbers", &a->up},
        {"fov_deg", 1, 0.0, true, false, 180.0, "degrees in (0, 180)", &a->fov_deg},
    };
    return parse_keys(c, cam, "camera", names, values, 4, &a->camera_interpolation);
}

haze_status scene_parse_light_keys(const scene_ctx *c, const cJSON *o, int index, haze_scene *scene)
{
    static const char *const names[] = {"frame", "direction", "position", "intensity", NULL};
    haze_scene_animation *a = &scene->animation;
    haze_scene_light_keys *lk = &a->lights[index];
    /* The color before intensity, which the keys scale. */
    lk->color[0] = lk->color[1] = lk->color[2] = 1.0;
    (void)scene_get_vec3(c, o, "", "color", 0.0, "", lk->color); /* parse_light checked it */
    key_value values[] = {
        {"direction", 3, 0, false, true, HUGE_VAL, "a non-zero array of 3 numbers", &lk->direction},
        {"position", 3, -HUGE_VAL, false, false, HUGE_VAL, "an array of 3 numbers", &lk->position},
        {"intensity", 1, 0.0, false, false, HUGE_VAL, "a non-negative intensity", &lk->intensity},
    };
    char path[32];
    snprintf(path, sizeof path, "lights[%d]", index);
    return parse_keys(c, o, path, names, values, 3, &lk->interpolation);
}

static void eval(const haze_curve *c, haze_interpolation i, double frame, double *out, int dims)
{
    if (c->count == 0)
        return;
    double v[3];
    haze_curve_eval(c, i, frame, v);
    memcpy(out, v, (size_t)dims * sizeof *out);
}

static void normalize(double v[3])
{
    const double len = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (len > 0.0)
        for (int a = 0; a < 3; ++a)
            v[a] /= len;
}

void haze_scene_at_frame(haze_scene *scene, double frame)
{
    const haze_scene_animation *a = &scene->animation;
    haze_camera_desc *cam = &scene->camera;
    const haze_interpolation ci = a->camera_interpolation;
    eval(&a->eye, ci, frame, cam->eye, 3);
    eval(&a->lookat, ci, frame, cam->lookat, 3);
    eval(&a->up, ci, frame, cam->up, 3);
    if (a->fov_deg.count > 0) {
        eval(&a->fov_deg, ci, frame, &cam->fov_y_deg, 1);
        cam->focal_mm = 0.0; /* an animated field of view wins over a lens */
    }
    for (int i = 0; i < scene->light_count; ++i) {
        const haze_scene_light_keys *lk = &a->lights[i];
        haze_light *l = &scene->lights[i];
        eval(&lk->direction, lk->interpolation, frame, l->direction, 3);
        if (lk->direction.count > 0)
            normalize(l->direction); /* between keys the spline leaves the sphere */
        eval(&lk->position, lk->interpolation, frame, l->position, 3);
        if (lk->intensity.count > 0) {
            double intensity = 0.0;
            eval(&lk->intensity, lk->interpolation, frame, &intensity, 1);
            intensity = intensity > 0.0 ? intensity : 0.0; /* a spline may overshoot below 0 */
            for (int k = 0; k < 3; ++k)
                l->color[k] = lk->color[k] * intensity;
        }
    }
}

bool haze_scene_camera_moves(const haze_scene *scene)
{
    const haze_scene_animation *a = &scene->animation;
    return a->eye.count > 1 || a->lookat.count > 1 || a->up.count > 1 || a->fov_deg.count > 1;
}

double haze_scene_first_frame(const haze_scene *scene)
{
    const haze_scene_animation *a = &scene->animation;
    const haze_curve *cs[4] = {&a->eye, &a->lookat, &a->up, &a->fov_deg};
    double first = HUGE_VAL;
    for (int i = 0; i < 4; ++i)
        if (cs[i]->count > 0 && cs[i]->frame[0] < first)
            first = cs[i]->frame[0];
    return isfinite(first) ? first : 0.0;
}

void haze_scene_camera_at(const haze_scene *scene, double frame, haze_camera_desc *desc)
{
    const haze_scene_animation *a = &scene->animation;
    const haze_interpolation ci = a->camera_interpolation;
    eval(&a->eye, ci, frame, desc->eye, 3);
    eval(&a->lookat, ci, frame, desc->lookat, 3);
    eval(&a->up, ci, frame, desc->up, 3);
    if (a->fov_deg.count > 0) {
        eval(&a->fov_deg, ci, frame, &desc->fov_y_deg, 1);
        desc->focal_mm = 0.0;
    }
}
