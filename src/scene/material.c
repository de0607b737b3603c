/* The scene's material section: the model, extinction and colors, fire, shading and the
 * transfer function. */
#include "scene_parse.h"

#include "haze/ranges.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static haze_status parse_fire(const scene_ctx *c, const cJSON *o, haze_fire *f)
{
    static const char *const keys[] = {"intensity", "temperature_scale", "temperature_offset",
                                       "reference_kelvin", NULL};
    const char *path = "material.fire";
    if (!cJSON_IsObject(o))
        return scene_bad(c, path, "an object", o);
    haze_status s = scene_known_keys(c, path, o, keys);
    if (s == HAZE_OK)
        s = scene_get_number(c, o, path, "intensity", 0.0, false, HUGE_VAL, true,
                             "a non-negative emission scale", &f->intensity);
    if (s == HAZE_OK)
        s = scene_get_number(c, o, path, "temperature_scale", 0.0, true, HUGE_VAL, true,
                             "a positive number of kelvin per grid unit", &f->temperature_scale);
    if (s == HAZE_OK)
        s = scene_get_number(c, o, path, "temperature_offset", -HUGE_VAL, true, HUGE_VAL, true,
                             "a number of kelvin", &f->temperature_offset);
    if (s == HAZE_OK)
        s = scene_get_number(c, o, path, "reference_kelvin", 0.0, true, HUGE_VAL, true,
                             "a positive temperature in kelvin", &f->reference_kelvin);
    return s;
}

static haze_status parse_shading(const scene_ctx *c, const cJSON *o, haze_shading *sh)
{
    static const char *const keys[] = {"ambient", "diffuse", "specular", "shininess", NULL};
    const char *path = "material.shading";
    if (cJSON_IsBool(o)) {
        sh->enabled = cJSON_IsTrue(o);
        return HAZE_OK;
    }
    if (!cJSON_IsObject(o))
        return scene_bad(c, path, "true, false or an object", o);
    haze_status s = scene_known_keys(c, path, o, keys);
    double v[4] = {(double)sh->ambient, (double)sh->diffuse, (double)sh->specular,
                   (double)sh->shininess};
    for (int i = 0; i < 3 && s == HAZE_OK; ++i)
        s = scene_get_number(c, o, path, keys[i], 0.0, false, HUGE_VAL, true,
                             "a non-negative number", &v[i]);
    if (s == HAZE_OK)
        s = scene_get_number(c, o, path, "shininess", 0.0, true, 10000.0, false,
                             "a positive exponent up to 10000", &v[3]);
    sh->enabled = true;
    sh->ambient = (float)v[0];
    sh->diffuse = (float)v[1];
    sh->specular = (float)v[2];
    sh->shininess = (float)v[3];
    return s;
}

/* [{"value": v, "color": [r, g, b], "opacity": a}, ...] */
static haze_status parse_transfer(const scene_ctx *c, const cJSON *arr, haze_transfer *tf)
{
    static const char *const keys[] = {"value", "color", "opacity", NULL};
    const char *path = "material.transfer_function";
    if (!cJSON_IsArray(arr) || cJSON_GetArraySize(arr) < 1 ||
        cJSON_GetArraySize(arr) > HAZE_TRANSFER_MAX_POINTS)
        return scene_bad(c, path, "an array of 1 to 64 control points", arr);
    haze_transfer_point pts[HAZE_TRANSFER_MAX_POINTS];
    const int n = cJSON_GetArraySize(arr);
    for (int i = 0; i < n; ++i) {
        char p[64];
        snprintf(p, sizeof p, "%s[%d]", path, i);
        const cJSON *o = cJSON_GetArrayItem(arr, i);
        if (!cJSON_IsObject(o))
            return scene_bad(c, p, "an object with value, color and opacity", o);
        haze_status s = scene_known_keys(c, p, o, keys);
        for (int k = 0; k < 3 && s == HAZE_OK; ++k) {
            if (!cJSON_HasObjectItem(o, keys[k])) {
                char pk[80];
                snprintf(pk, sizeof pk, "%s.%s", p, keys[k]);
                return scene_bad(c, pk, "a value (required)", NULL);
            }
        }
        double value = 0.0, col[3] = {0, 0, 0}, op = 0.0;
        if (s == HAZE_OK)
            s = scene_get_number(c, o, p, "value", -HUGE_VAL, true, HUGE_VAL, true,
                                 "a finite number", &value);
        if (s == HAZE_OK)
            s = scene_get_vec3(c, o, p, "color", 0.0, "an array of 3 non-negative numbers", col);
        if (s == HAZE_OK)
            s = scene_get_number(c, o, p, "opacity", 0.0, false, 1.0, false, "an opacity in [0, 1]",
                                 &op);
        if (s != HAZE_OK)
            return s;
        if (i > 0 && !(value > pts[i - 1].value)) {
            char pk[80];
            snprintf(pk, sizeof pk, "%s.value", p);
            return scene_bad(c, pk, "a value above the previous point's",
                             cJSON_GetObjectItemCaseSensitive(o, "value"));
        }
        pts[i].value = value;
        pts[i].r = (float)col[0];
        pts[i].g = (float)col[1];
        pts[i].b = (float)col[2];
        pts[i].opacity = (float)op;
    }
    haze_error e;
    if (haze_transfer_init(tf, pts, n, &e) != HAZE_OK)
        return haze_fail(c->err, HAZE_ERR_PARSE, "%s: %s: %s", c->file, path, e.message);
    return HAZE_OK;
}

static const char *model_name(int v)
{
    return haze_model_name((haze_model)v);
}

haze_status scene_parse_material(const scene_ctx *c, const cJSON *m, haze_scene *scene)
{
    static const char *const keys[] = {"model",
                                       "sigma",
                                       "sigma_per_voxel",
                                       "absorption",
                                       "emission",
                                       "albedo",
                                       "phase_g",
                                       "fire",
                                       "transfer_function",
                                       "shading",
                                       "opacity_step_voxels",
                                       "emission_scale",
                                       "illustration",
                                       NULL};
    static const scene_enum models = {haze_model_parse, model_name};
    haze_material *mat = &scene->material;
    haze_status s = scene_known_keys(c, "material", m, keys);
    int model = (int)mat->model;
    if (s == HAZE_OK)
        s = scene_get_enum(c, m, "material", "model", &models, &model);
    mat->model = (haze_model)model;
    const bool both = cJSON_HasObjectItem(m, "sigma") && cJSON_HasObjectItem(m, "sigma_per_voxel");
    if (s == HAZE_OK && both)
        return haze_fail(c->err, HAZE_ERR_PARSE,
                         "%s: material: give sigma (per world unit) or sigma_per_voxel, not both",
                         c->file);
    if (s == HAZE_OK && cJSON_HasObjectItem(m, "sigma")) {
        s = scene_get_number(c, m, "material", "sigma", 0.0, true, HUGE_VAL, true,
                             "a positive extinction per unit density per world unit", &mat->sigma);
        scene->sigma_per_voxel = false;
    }
    if (s == HAZE_OK && cJSON_HasObjectItem(m, "sigma_per_voxel")) {
        s = scene_get_number(c, m, "material", "sigma_per_voxel", 0.0, true, HUGE_VAL, true,
                             "a positive extinction per unit density per voxel length",
                             &mat->sigma);
        scene->sigma_per_voxel = true;
    }
    double a[3] = {(double)mat->absorption[0], (double)mat->absorption[1],
                   (double)mat->absorption[2]};
    double e[3] = {(double)mat->emission[0], (double)mat->emission[1], (double)mat->emission[2]};
    if (s == HAZE_OK)
        s = scene_get_vec3(c, m, "material", "absorption", 0.0,
                           "an array of 3 non-negative numbers", a);
    if (s == HAZE_OK)
        s = scene_get_vec3(c, m, "material", "emission", 0.0, "an array of 3 non-negative numbers",
                           e);
    double al[3] = {(double)mat->albedo[0], (double)mat->albedo[1], (double)mat->albedo[2]};
    if (s == HAZE_OK)
        s = scene_get_vec3(c, m, "material", "albedo", 0.0, "an array of 3 numbers in [0, 1]", al);
    for (int k = 0; k < 3 && s == HAZE_OK; ++k)
        if (al[k] > 1.0) {
            char p[64];
            snprintf(p, sizeof p, "material.albedo[%d]", k);
            return scene_bad(c, p, "an array of 3 numbers in [0, 1]",
                             cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(m, "albedo"), k));
        }
    double g = (double)mat->phase_g;
    if (s == HAZE_OK)
        s = scene_get_number(c, m, "material", "phase_g", -1.0, true, 1.0, true,
                             "a Henyey-Greenstein asymmetry in (-1, 1)", &g);
    mat->phase_g = (float)g;
    for (int k = 0; k < 3; ++k) {
        mat->absorption[k] = (float)a[k];
        mat->emission[k] = (float)e[k];
        mat->albedo[k] = (float)al[k];
    }
    if (s == HAZE_OK)
        s = scene_get_number(c, m, "material", "opacity_step_voxels", HAZE_STEP_VOXELS_MIN, false,
                             HAZE_STEP_VOXELS_MAX, false, HAZE_STEP_VOXELS_RANGE,
                             &mat->opacity_step_voxels);
    if (s == HAZE_OK)
        s = scene_get_number(c, m, "material", "emission_scale", 0.0, false, HUGE_VAL, true,
                             "a non-negative radiance per grid unit", &mat->emission_scale);
    const cJSON *obj = cJSON_GetObjectItemCaseSensitive(m, "fire");
    if (s == HAZE_OK && obj != NULL)
        s = parse_fire(c, obj, &mat->fire);
    obj = cJSON_GetObjectItemCaseSensitive(m, "shading");
    if (s == HAZE_OK && obj != NULL)
        s = parse_shading(c, obj, &mat->shading);
    obj = cJSON_GetObjectItemCaseSensitive(m, "transfer_function");
    if (s == HAZE_OK && obj != NULL) {
        s = parse_transfer(c, obj, &scene->transfer);
        scene->has_transfer = s == HAZE_OK;
    }
    obj = cJSON_GetObjectItemCaseSensitive(m, "illustration");
    if (s == HAZE_OK && obj != NULL)
        s = scene_parse_illustration(c, obj, &mat->illustration);
    if (s == HAZE_OK && haze_illustration_active(&mat->illustration)) {
        if (mat->model != HAZE_MODEL_TRANSFER_FUNCTION)
            return haze_fail(c->err, HAZE_ERR_PARSE,
                             "%s: material.illustration: needs the transfer_function model, not %s",
                             c->file, haze_model_name(mat->model));
        if (mat->illustration.tone.enabled && mat->shading.enabled)
            return haze_fail(c->err, HAZE_ERR_PARSE,
                             "%s: material.illustration.tone: takes the place of material.shading "
                             "(Blinn-Phong); give one of them",
                             c->file);
    }
    if (s == HAZE_OK && mat->model == HAZE_MODEL_TRANSFER_FUNCTION && !scene->has_transfer)
        return scene_bad(c, "material.transfer_function",
                         "a list of control points (the transfer_function model needs one)", NULL);
    return s;
}
