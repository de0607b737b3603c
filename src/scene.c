/* Scene files: JSON through cJSON, validated field by field with the JSON path in every error. */
#include "haze/scene.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_SCENE_BYTES (16u << 20)

/* What parsing needs to report an error: the file and the buffer for the JSON path. */
typedef struct ctx {
    const char *file;
    haze_error *err;
} ctx;

static const char *type_name(const cJSON *v)
{
    if (v == NULL)
        return "nothing";
    if (cJSON_IsBool(v))
        return "a boolean";
    if (cJSON_IsNull(v))
        return "null";
    if (cJSON_IsNumber(v))
        return "a number";
    if (cJSON_IsString(v))
        return "a string";
    if (cJSON_IsArray(v))
        return "an array";
    if (cJSON_IsObject(v))
        return "an object";
    return "an unknown value";
}

static haze_status bad(const ctx *c, const char *path, const char *expected, const cJSON *got)
{
    if (got != NULL && cJSON_IsNumber(got))
        return haze_fail(c->err, HAZE_ERR_PARSE, "%s: %s: expected %s, got %g", c->file, path,
                         expected, got->valuedouble);
    if (got != NULL && cJSON_IsString(got))
        return haze_fail(c->err, HAZE_ERR_PARSE, "%s: %s: expected %s, got \"%.60s\"", c->file,
                         path, expected, got->valuestring);
    return haze_fail(c->err, HAZE_ERR_PARSE, "%s: %s: expected %s, got %s", c->file, path, expected,
                     type_name(got));
}

/* Fails on any key of obj not in the NULL-terminated list. */
static haze_status known_keys(const ctx *c, const char *path, const cJSON *obj,
                              const char *const *keys)
{
    for (const cJSON *k = obj->child; k != NULL; k = k->next) {
        bool ok = false;
        for (int i = 0; keys[i] && !ok; ++i)
            ok = strcmp(k->string, keys[i]) == 0;
        if (!ok) {
            char names[256] = "";
            for (int i = 0; keys[i]; ++i) {
                strncat(names, i ? ", " : "", sizeof names - strlen(names) - 1);
                strncat(names, keys[i], sizeof names - strlen(names) - 1);
            }
            return haze_fail(c->err, HAZE_ERR_PARSE,
                             "%s: %s%s%s: unknown key (expected one of: %s)", c->file, path,
                             *path ? "." : "", k->string, names);
        }
    }
    return HAZE_OK;
}

static void join(char *out, size_t n, const char *path, const char *key)
{
    snprintf(out, n, "%s%s%s", path, *path ? "." : "", key);
}

/* A number in [lo, hi] (open ends when lo_open / hi_open). Absent keys keep *v. */
static haze_status get_number(const ctx *c, const cJSON *obj, const char *path, const char *key,
                              double lo, bool lo_open, double hi, bool hi_open,
                              const char *expected, double *v)
{
    const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (item == NULL)
        return HAZE_OK;
    char p[256];
    join(p, sizeof p, path, key);
    if (!cJSON_IsNumber(item) || !isfinite(item->valuedouble))
        return bad(c, p, expected, item);
    const double x = item->valuedouble;
    if ((lo_open ? !(x > lo) : !(x >= lo)) || (hi_open ? !(x < hi) : !(x <= hi)))
        return bad(c, p, expected, item);
    *v = x;
    return HAZE_OK;
}

static haze_status get_int(const ctx *c, const cJSON *obj, const char *path, const char *key,
                           double lo, double hi, const char *expected, double *v)
{
    double x = *v;
    haze_status s = get_number(c, obj, path, key, lo, false, hi, false, expected, &x);
    if (s != HAZE_OK)
        return s;
    if (x != floor(x)) {
        char p[256];
        join(p, sizeof p, path, key);
        return bad(c, p, expected, cJSON_GetObjectItemCaseSensitive(obj, key));
    }
    *v = x;
    return HAZE_OK;
}

static haze_status get_vec3(const ctx *c, const cJSON *obj, const char *path, const char *key,
                            double lo, const char *expected, double v[3])
{
    const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (item == NULL)
        return HAZE_OK;
    char p[256];
    join(p, sizeof p, path, key);
    if (!cJSON_IsArray(item) || cJSON_GetArraySize(item) != 3)
        return bad(c, p, expected, item);
    for (int a = 0; a < 3; ++a) {
        const cJSON *e = cJSON_GetArrayItem(item, a);
        char pe[300];
        snprintf(pe, sizeof pe, "%s[%d]", p, a);
        if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble) || !(e->valuedouble >= lo))
            return bad(c, pe, expected, e);
        v[a] = e->valuedouble;
    }
    return HAZE_OK;
}

/* A string from a fixed set; *index gets its position. */
static haze_status get_choice(const ctx *c, const cJSON *obj, const char *path, const char *key,
                              const char *const *choices, int *index)
{
    const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (item == NULL)
        return HAZE_OK;
    char p[256], expected[256] = "one of";
    join(p, sizeof p, path, key);
    for (int i = 0; choices[i]; ++i) {
        if (cJSON_IsString(item) && strcmp(item->valuestring, choices[i]) == 0) {
            *index = i;
            return HAZE_OK;
        }
        strncat(expected, i ? ", \"" : " \"", sizeof expected - strlen(expected) - 1);
        strncat(expected, choices[i], sizeof expected - strlen(expected) - 1);
        strncat(expected, "\"", sizeof expected - strlen(expected) - 1);
    }
    return bad(c, p, expected, item);
}

static haze_status get_object(const ctx *c, const cJSON *root, const char *key, const cJSON **out)
{
    *out = cJSON_GetObjectItemCaseSensitive(root, key);
    if (*out != NULL && !cJSON_IsObject(*out))
        return bad(c, key, "an object", *out);
    return HAZE_OK;
}

static void mat_identity(double m[4][4])
{
    for (int r = 0; r < 4; ++r)
        for (int k = 0; k < 4; ++k)
            m[r][k] = r == k ? 1.0 : 0.0;
}

static void mat_mul(double out[4][4], double a[4][4], double b[4][4])
{
    double t[4][4];
    for (int r = 0; r < 4; ++r)
        for (int k = 0; k < 4; ++k)
            t[r][k] = a[r][0] * b[0][k] + a[r][1] * b[1][k] + a[r][2] * b[2][k] + a[r][3] * b[3][k];
    memcpy(out, t, sizeof t);
}

/* placement: scale, then rotate about x, y, z (degrees), then translate. */
static haze_status parse_placement(const ctx *c, const cJSON *obj, double m[4][4])
{
    static const char *const keys[] = {"translate", "rotate_deg", "scale", NULL};
    const char *path = "volume.placement";
    haze_status s = known_keys(c, path, obj, keys);
    double t[3] = {0, 0, 0}, r[3] = {0, 0, 0}, sc[3] = {1, 1, 1};
    if (s == HAZE_OK)
        s = get_vec3(c, obj, path, "translate", -HUGE_VAL, "an array of 3 numbers", t);
    if (s == HAZE_OK)
        s = get_vec3(c, obj, path, "rotate_deg", -HUGE_VAL, "an array of 3 numbers", r);
    const cJSON *scale = cJSON_GetObjectItemCaseSensitive(obj, "scale");
    if (s == HAZE_OK && scale != NULL) {
        if (cJSON_IsNumber(scale)) {
            if (!(scale->valuedouble > 0.0) || !isfinite(scale->valuedouble))
                return bad(c, "volume.placement.scale", "a positive number or 3 of them", scale);
            sc[0] = sc[1] = sc[2] = scale->valuedouble;
        } else {
            s = get_vec3(c, obj, path, "scale", 1e-300, "a positive number or 3 of them", sc);
        }
    }
    if (s != HAZE_OK)
        return s;
    mat_identity(m);
    double S[4][4];
    mat_identity(S);
    for (int a = 0; a < 3; ++a)
        S[a][a] = sc[a];
    mat_mul(m, S, m);
    for (int axis = 0; axis < 3; ++axis) {
        const double rad = r[axis] * 3.14159265358979323846 / 180.0;
        const double cs = cos(rad), sn = sin(rad);
        double R[4][4];
        mat_identity(R);
        const int i = (axis + 1) % 3, j = (axis + 2) % 3;
        R[i][i] = cs;
        R[i][j] = -sn;
        R[j][i] = sn;
        R[j][j] = cs;
        mat_mul(m, R, m);
    }
    for (int a = 0; a < 3; ++a)
        m[a][3] += t[a];
    return HAZE_OK;
}

/* The models that read the emission, temperature and color grids. */
static bool emitting_model(haze_model m)
{
    return m == HAZE_MODEL_EMISSION_ABSORPTION || m == HAZE_MODEL_SINGLE_SCATTER;
}

/* volume.<key>, a grid name, into dst (left as is when the key is absent). */
static haze_status grid_name(const ctx *c, const cJSON *v, const char *key, char *dst, size_t size)
{
    const cJSON *g = cJSON_GetObjectItemCaseSensitive(v, key);
    if (g == NULL)
        return HAZE_OK;
    if (!cJSON_IsString(g) || g->valuestring[0] == '\0' || strlen(g->valuestring) >= size) {
        char path[64];
        snprintf(path, sizeof path, "volume.%s", key);
        return bad(c, path, "a grid name", g);
    }
    strcpy(dst, g->valuestring);
    return HAZE_OK;
}

static haze_status parse_volume(const ctx *c, const cJSON *v, haze_scene *scene)
{
    static const char *const keys[] = {
        "file", "grid", "temperature_grid", "emission_grid", "color_grid", "placement", NULL};
    haze_status s = known_keys(c, "volume", v, keys);
    if (s != HAZE_OK)
        return s;
    const cJSON *file = cJSON_GetObjectItemCaseSensitive(v, "file");
    if (!cJSON_IsString(file) || file->valuestring[0] == '\0')
        return bad(c, "volume.file", "the path of a .vdb file", file);
    if (strlen(file->valuestring) >= sizeof scene->volume.file)
        return bad(c, "volume.file", "a shorter path", NULL);
    strcpy(scene->volume.file, file->valuestring);
    haze_scene_volume *vol = &scene->volume;
    if ((s = grid_name(c, v, "grid", vol->density_grid, sizeof vol->density_grid)) != HAZE_OK ||
        (s = grid_name(c, v, "temperature_grid", vol->temperature_grid,
                       sizeof vol->temperature_grid)) != HAZE_OK ||
        (s = grid_name(c, v, "emission_grid", vol->emission_grid, sizeof vol->emission_grid)) !=
            HAZE_OK ||
        (s = grid_name(c, v, "color_grid", vol->color_grid, sizeof vol->color_grid)) != HAZE_OK)
        return s;
    const cJSON *pl = cJSON_GetObjectItemCaseSensitive(v, "placement");
    if (pl != NULL) {
        if (!cJSON_IsObject(pl))
            return bad(c, "volume.placement", "an object", pl);
        return parse_placement(c, pl, scene->volume.placement);
    }
    return HAZE_OK;
}

static haze_status parse_camera(const ctx *c, const cJSON *cam, haze_scene *scene)
{
    static const char *const keys[] = {"projection", "eye",         "lookat",      "up", "fov_deg",
                                       "focal_mm",   "aperture_mm", "ortho_width", NULL};
    static const char *const projections[] = {"perspective", "orthographic", NULL};
    haze_camera_desc *d = &scene->camera;
    haze_status s = known_keys(c, "camera", cam, keys);
    int proj = (int)d->projection;
    if (s == HAZE_OK)
        s = get_choice(c, cam, "camera", "projection", projections, &proj);
    d->projection = (haze_projection)proj;
    if (s == HAZE_OK)
        s = get_vec3(c, cam, "camera", "eye", -HUGE_VAL, "an array of 3 numbers", d->eye);
    if (s == HAZE_OK)
        s = get_vec3(c, cam, "camera", "lookat", -HUGE_VAL, "an array of 3 numbers", d->lookat);
    if (s == HAZE_OK)
        s = get_vec3(c, cam, "camera", "up", -HUGE_VAL, "an array of 3 numbers", d->up);
    if (s == HAZE_OK)
        s = get_number(c, cam, "camera", "fov_deg", 0.0, true, 180.0, true, "degrees in (0, 180)",
                       &d->fov_y_deg);
    if (s == HAZE_OK)
        s = get_number(c, cam, "camera", "focal_mm", 0.0, true, HUGE_VAL, true,
                       "a positive focal length in mm", &d->focal_mm);
    if (s == HAZE_OK)
        s = get_number(c, cam, "camera", "aperture_mm", 0.0, true, HUGE_VAL, true,
                       "a positive film width in mm", &d->aperture_mm);
    if (s == HAZE_OK)
        s = get_number(c, cam, "camera", "ortho_width", 0.0, true, HUGE_VAL, true,
                       "a positive width in world units", &d->ortho_width);
    return s;
}

static haze_status parse_fire(const ctx *c, const cJSON *o, haze_fire *f)
{
    static const char *const keys[] = {"intensity", "temperature_scale", "temperature_offset",
                                       "reference_kelvin", NULL};
    const char *path = "material.fire";
    if (!cJSON_IsObject(o))
        return bad(c, path, "an object", o);
    haze_status s = known_keys(c, path, o, keys);
    if (s == HAZE_OK)
        s = get_number(c, o, path, "intensity", 0.0, false, HUGE_VAL, true,
                       "a non-negative emission scale", &f->intensity);
    if (s == HAZE_OK)
        s = get_number(c, o, path, "temperature_scale", 0.0, true, HUGE_VAL, true,
                       "a positive number of kelvin per grid unit", &f->temperature_scale);
    if (s == HAZE_OK)
        s = get_number(c, o, path, "temperature_offset", -HUGE_VAL, true, HUGE_VAL, true,
                       "a number of kelvin", &f->temperature_offset);
    if (s == HAZE_OK)
        s = get_number(c, o, path, "reference_kelvin", 0.0, true, HUGE_VAL, true,
                       "a positive temperature in kelvin", &f->reference_kelvin);
    return s;
}

static haze_status parse_shading(const ctx *c, const cJSON *o, haze_shading *sh)
{
    static const char *const keys[] = {"ambient", "diffuse", "specular", "shininess", NULL};
    const char *path = "material.shading";
    if (cJSON_IsBool(o)) {
        sh->enabled = cJSON_IsTrue(o);
        return HAZE_OK;
    }
    if (!cJSON_IsObject(o))
        return bad(c, path, "true, false or an object", o);
    haze_status s = known_keys(c, path, o, keys);
    double v[4] = {sh->ambient, sh->diffuse, sh->specular, sh->shininess};
    for (int i = 0; i < 3 && s == HAZE_OK; ++i)
        s = get_number(c, o, path, keys[i], 0.0, false, HUGE_VAL, true, "a non-negative number",
                       &v[i]);
    if (s == HAZE_OK)
        s = get_number(c, o, path, "shininess", 0.0, true, 10000.0, false,
                       "a positive exponent up to 10000", &v[3]);
    sh->enabled = 1;
    sh->ambient = (float)v[0];
    sh->diffuse = (float)v[1];
    sh->specular = (float)v[2];
    sh->shininess = (float)v[3];
    return s;
}

/* [{"value": v, "color": [r, g, b], "opacity": a}, ...] */
static haze_status parse_transfer(const ctx *c, const cJSON *arr, haze_transfer *tf)
{
    static const char *const keys[] = {"value", "color", "opacity", NULL};
    const char *path = "material.transfer_function";
    if (!cJSON_IsArray(arr) || cJSON_GetArraySize(arr) < 1 ||
        cJSON_GetArraySize(arr) > HAZE_TRANSFER_MAX_POINTS)
        return bad(c, path, "an array of 1 to 64 control points", arr);
    haze_transfer_point pts[HAZE_TRANSFER_MAX_POINTS];
    const int n = cJSON_GetArraySize(arr);
    for (int i = 0; i < n; ++i) {
        char p[64];
        snprintf(p, sizeof p, "%s[%d]", path, i);
        const cJSON *o = cJSON_GetArrayItem(arr, i);
        if (!cJSON_IsObject(o))
            return bad(c, p, "an object with value, color and opacity", o);
        haze_status s = known_keys(c, p, o, keys);
        for (int k = 0; k < 3 && s == HAZE_OK; ++k) {
            if (!cJSON_HasObjectItem(o, keys[k])) {
                char pk[80];
                snprintf(pk, sizeof pk, "%s.%s", p, keys[k]);
                return bad(c, pk, "a value (required)", NULL);
            }
        }
        double value = 0.0, col[3] = {0, 0, 0}, op = 0.0;
        if (s == HAZE_OK)
            s = get_number(c, o, p, "value", -HUGE_VAL, true, HUGE_VAL, true, "a finite number",
                           &value);
        if (s == HAZE_OK)
            s = get_vec3(c, o, p, "color", 0.0, "an array of 3 non-negative numbers", col);
        if (s == HAZE_OK)
            s = get_number(c, o, p, "opacity", 0.0, false, 1.0, false, "an opacity in [0, 1]", &op);
        if (s != HAZE_OK)
            return s;
        if (i > 0 && !(value > pts[i - 1].value)) {
            char pk[80];
            snprintf(pk, sizeof pk, "%s.value", p);
            return bad(c, pk, "a value above the previous point's",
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

static haze_status parse_material(const ctx *c, const cJSON *m, haze_scene *scene)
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
                                       NULL};
    static const char *const models[] = {"absorption", "emission_absorption", "single_scatter",
                                         "transfer_function", NULL};
    haze_material *mat = &scene->material;
    haze_status s = known_keys(c, "material", m, keys);
    int model = (int)mat->model;
    if (s == HAZE_OK)
        s = get_choice(c, m, "material", "model", models, &model);
    mat->model = (haze_model)model;
    const bool both = cJSON_HasObjectItem(m, "sigma") && cJSON_HasObjectItem(m, "sigma_per_voxel");
    if (s == HAZE_OK && both)
        return haze_fail(c->err, HAZE_ERR_PARSE,
                         "%s: material: give sigma (per world unit) or sigma_per_voxel, not both",
                         c->file);
    if (s == HAZE_OK && cJSON_HasObjectItem(m, "sigma")) {
        s = get_number(c, m, "material", "sigma", 0.0, true, HUGE_VAL, true,
                       "a positive extinction per unit density per world unit", &mat->sigma);
        scene->sigma_per_voxel = false;
    }
    if (s == HAZE_OK && cJSON_HasObjectItem(m, "sigma_per_voxel")) {
        s = get_number(c, m, "material", "sigma_per_voxel", 0.0, true, HUGE_VAL, true,
                       "a positive extinction per unit density per voxel length", &mat->sigma);
        scene->sigma_per_voxel = true;
    }
    double a[3] = {mat->absorption[0], mat->absorption[1], mat->absorption[2]};
    double e[3] = {mat->emission[0], mat->emission[1], mat->emission[2]};
    if (s == HAZE_OK)
        s = get_vec3(c, m, "material", "absorption", 0.0, "an array of 3 non-negative numbers", a);
    if (s == HAZE_OK)
        s = get_vec3(c, m, "material", "emission", 0.0, "an array of 3 non-negative numbers", e);
    double al[3] = {mat->albedo[0], mat->albedo[1], mat->albedo[2]};
    if (s == HAZE_OK)
        s = get_vec3(c, m, "material", "albedo", 0.0, "an array of 3 numbers in [0, 1]", al);
    for (int k = 0; k < 3 && s == HAZE_OK; ++k)
        if (al[k] > 1.0) {
            char p[64];
            snprintf(p, sizeof p, "material.albedo[%d]", k);
            return bad(c, p, "an array of 3 numbers in [0, 1]",
                       cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(m, "albedo"), k));
        }
    double g = mat->phase_g;
    if (s == HAZE_OK)
        s = get_number(c, m, "material", "phase_g", -1.0, true, 1.0, true,
                       "a Henyey-Greenstein asymmetry in (-1, 1)", &g);
    mat->phase_g = (float)g;
    for (int k = 0; k < 3; ++k) {
        mat->absorption[k] = (float)a[k];
        mat->emission[k] = (float)e[k];
        mat->albedo[k] = (float)al[k];
    }
    if (s == HAZE_OK)
        s = get_number(c, m, "material", "opacity_step_voxels", 0.0, true, HUGE_VAL, true,
                       "a positive number of voxels", &mat->opacity_step_voxels);
    if (s == HAZE_OK)
        s = get_number(c, m, "material", "emission_scale", 0.0, false, HUGE_VAL, true,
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
    if (s == HAZE_OK && mat->model == HAZE_MODEL_TRANSFER_FUNCTION && !scene->has_transfer)
        return bad(c, "material.transfer_function",
                   "a list of control points (the transfer_function model needs one)", NULL);
    return s;
}

static haze_status parse_render(const ctx *c, const cJSON *r, haze_scene *scene)
{
    static const char *const keys[] = {"resolution",
                                       "spp",
                                       "step_voxels",
                                       "estimator",
                                       "traversal",
                                       "filter",
                                       "seed",
                                       "t_min",
                                       "z_alpha",
                                       "half",
                                       "shadow_step_voxels",
                                       "shadows",
                                       "light_cache_factor",
                                       "compositing",
                                       "reference_subdivisions",
                                       "shadow_estimator",
                                       "scatter_step_voxels",
                                       NULL};
    static const char *const estimators[] = {"march", "exact", "ratio", "reference", NULL};
    static const char *const traversals[] = {"sparse", "dense", NULL};
    static const char *const filters[] = {"nearest", "trilinear", "tricubic", NULL};
    static const char *const shadows[] = {"marched", "cached", NULL};
    static const char *const compositing[] = {"front_to_back", "back_to_front", NULL};
    haze_render_options *o = &scene->render;
    haze_status s = known_keys(c, "render", r, keys);
    const cJSON *res = cJSON_GetObjectItemCaseSensitive(r, "resolution");
    if (s == HAZE_OK && res != NULL) {
        if (!cJSON_IsArray(res) || cJSON_GetArraySize(res) != 2)
            return bad(c, "render.resolution", "[width, height]", res);
        int *dims[2] = {&scene->camera.width, &scene->camera.height};
        for (int i = 0; i < 2; ++i) {
            const cJSON *e = cJSON_GetArrayItem(res, i);
            char p[64];
            snprintf(p, sizeof p, "render.resolution[%d]", i);
            if (!cJSON_IsNumber(e) || e->valuedouble != floor(e->valuedouble) ||
                e->valuedouble < 1 || e->valuedouble > HAZE_IMAGE_MAX_SIDE)
                return bad(c, p, "a whole number from 1 to 65536", e);
            *dims[i] = (int)e->valuedouble;
        }
    }
    double spp = o->spp, seed = (double)o->seed;
    if (s == HAZE_OK)
        s = get_int(c, r, "render", "spp", 1, 1 << 20, "a whole number from 1 to 1048576", &spp);
    if (s == HAZE_OK)
        s = get_int(c, r, "render", "seed", 0, 9007199254740992.0, "a whole number >= 0", &seed);
    o->spp = (int)spp;
    o->seed = (uint64_t)seed;
    if (s == HAZE_OK)
        s = get_number(c, r, "render", "step_voxels", 0.0, true, HUGE_VAL, true,
                       "a positive number of voxels", &o->integrate.step_voxels);
    if (s == HAZE_OK)
        s = get_number(c, r, "render", "shadow_step_voxels", 0.0, true, HUGE_VAL, true,
                       "a positive number of voxels", &scene->shadow_step_voxels);
    if (s == HAZE_OK)
        s = get_number(c, r, "render", "scatter_step_voxels", 0.0, false, HUGE_VAL, true,
                       "a number of voxels >= 0", &o->integrate.scatter_step_voxels);
    if (s == HAZE_OK)
        s = get_number(c, r, "render", "t_min", 0.0, false, 1.0, true, "a transmittance in [0, 1)",
                       &o->integrate.t_min);
    if (s == HAZE_OK)
        s = get_number(c, r, "render", "z_alpha", 0.0, true, 1.0, false, "an alpha in (0, 1]",
                       &o->integrate.z_alpha);
    int est = (int)o->integrate.estimator, trav = (int)o->integrate.traversal,
        filt = (int)o->integrate.filter, shad = (int)o->shadows,
        comp = (int)o->integrate.compositing;
    double factor = o->light_cache_factor, subdiv = o->integrate.reference_subdivisions;
    if (s == HAZE_OK)
        s = get_choice(c, r, "render", "estimator", estimators, &est);
    if (s == HAZE_OK)
        s = get_choice(c, r, "render", "shadows", shadows, &shad);
    int shadow_est = o->integrate.shadow_estimator - 1;
    if (s == HAZE_OK)
        s = get_choice(c, r, "render", "shadow_estimator", estimators, &shadow_est);
    o->integrate.shadow_estimator = shadow_est + 1;
    if (s == HAZE_OK)
        s = get_choice(c, r, "render", "compositing", compositing, &comp);
    if (s == HAZE_OK)
        s = get_int(c, r, "render", "light_cache_factor", 0, 64, "a whole number from 0 to 64",
                    &factor);
    if (s == HAZE_OK)
        s = get_int(c, r, "render", "reference_subdivisions", 1, 256,
                    "a whole number from 1 to 256", &subdiv);
    o->integrate.estimator = (haze_estimator)est;
    o->shadows = (haze_shadows)shad;
    o->integrate.compositing = (haze_compositing)comp;
    o->light_cache_factor = (int)factor;
    o->integrate.reference_subdivisions = (int)subdiv;
    if (s == HAZE_OK)
        s = get_choice(c, r, "render", "traversal", traversals, &trav);
    if (s == HAZE_OK)
        s = get_choice(c, r, "render", "filter", filters, &filt);
    o->integrate.traversal = (haze_traversal)trav;
    o->integrate.filter = (haze_filter)filt;
    const cJSON *half = cJSON_GetObjectItemCaseSensitive(r, "half");
    if (s == HAZE_OK && half != NULL) {
        if (!cJSON_IsBool(half))
            return bad(c, "render.half", "true or false", half);
        scene->half = cJSON_IsTrue(half);
    }
    return s;
}

static haze_status parse_light(const ctx *c, const cJSON *o, int index, haze_light *l)
{
    static const char *const keys[] = {"type",      "direction", "position",  "color",
                                       "intensity", "cone_deg",  "inner_deg", NULL};
    static const char *const types[] = {"directional", "point", "spot", "ambient", NULL};
    char path[32];
    snprintf(path, sizeof path, "lights[%d]", index);
    if (!cJSON_IsObject(o))
        return bad(c, path, "an object", o);
    haze_status s = known_keys(c, path, o, keys);
    int type = -1;
    if (s == HAZE_OK && !cJSON_HasObjectItem(o, "type")) {
        char p[48];
        snprintf(p, sizeof p, "%s.type", path);
        return bad(c, p, "one of \"directional\", \"point\", \"spot\", \"ambient\"", NULL);
    }
    if (s == HAZE_OK)
        s = get_choice(c, o, path, "type", types, &type);
    if (s != HAZE_OK)
        return s;
    memset(l, 0, sizeof *l);
    l->type = (haze_light_type)type;
    double color[3] = {1, 1, 1}, intensity = 1.0;
    s = get_vec3(c, o, path, "color", 0.0, "an array of 3 non-negative numbers", color);
    if (s == HAZE_OK)
        s = get_number(c, o, path, "intensity", 0.0, false, HUGE_VAL, true,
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
            return bad(c, p, "an array of 3 numbers (required for this light type)", NULL);
        }
    }
    if (s == HAZE_OK && aimed) {
        s = get_vec3(c, o, path, "direction", -HUGE_VAL, "a non-zero array of 3 numbers",
                     l->direction);
        const double n =
            sqrt(l->direction[0] * l->direction[0] + l->direction[1] * l->direction[1] +
                 l->direction[2] * l->direction[2]);
        if (s == HAZE_OK && !(n > 0.0)) {
            char p[48];
            snprintf(p, sizeof p, "%s.direction", path);
            return bad(c, p, "a non-zero array of 3 numbers", NULL);
        }
        for (int a = 0; a < 3 && s == HAZE_OK; ++a)
            l->direction[a] /= n;
    }
    if (s == HAZE_OK && placed)
        s = get_vec3(c, o, path, "position", -HUGE_VAL, "an array of 3 numbers", l->position);
    if (s == HAZE_OK && type == HAZE_LIGHT_SPOT) {
        double cone = 30.0, inner = -1.0;
        s = get_number(c, o, path, "cone_deg", 0.0, true, 180.0, true, "degrees in (0, 180)",
                       &cone);
        if (s == HAZE_OK)
            s = get_number(c, o, path, "inner_deg", 0.0, false, cone, true,
                           "degrees in [0, cone_deg)", &inner);
        if (inner < 0.0)
            inner = 0.8 * cone;
        const double deg = 3.14159265358979323846 / 360.0; /* half angle, in radians */
        l->cos_outer = cos(cone * deg);
        l->cos_inner = cos(inner * deg);
    }
    return s;
}

static haze_status parse_lights(const ctx *c, const cJSON *arr, haze_scene *scene)
{
    if (!cJSON_IsArray(arr))
        return bad(c, "lights", "an array of lights", arr);
    const int n = cJSON_GetArraySize(arr);
    if (n > HAZE_SCENE_MAX_LIGHTS)
        return haze_fail(c->err, HAZE_ERR_PARSE, "%s: lights: at most %d lights, got %d", c->file,
                         HAZE_SCENE_MAX_LIGHTS, n);
    for (int i = 0; i < n; ++i) {
        const haze_status s = parse_light(c, cJSON_GetArrayItem(arr, i), i, &scene->lights[i]);
        if (s != HAZE_OK)
            return s;
    }
    scene->light_count = n;
    return HAZE_OK;
}

void haze_scene_defaults(haze_scene *scene)
{
    memset(scene, 0, sizeof *scene);
    mat_identity(scene->volume.placement);
    const haze_camera_desc cam = HAZE_CAMERA_DESC_AUTO;
    scene->camera = cam;
    const haze_material mat = HAZE_MATERIAL_DEFAULT;
    scene->material = mat;
    scene->material.sigma = 0.05;
    scene->sigma_per_voxel = true;
    const haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    scene->render = ro;
    scene->shadow_step_voxels = 3.0;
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
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithOpts(text, &end, true);
    haze_status s = HAZE_OK;
    ctx c = {path, err};
    if (root == NULL) {
        const size_t at = end ? (size_t)(end - text) : 0;
        s = haze_fail(err, HAZE_ERR_PARSE, "%s:%d: malformed JSON near \"%.20s\"", path,
                      line_of(text, at), at < n ? text + at : "");
        goto done;
    }
    if (!cJSON_IsObject(root)) {
        s = bad(&c, "(top level)", "an object", root);
        goto done;
    }
    static const char *const keys[] = {"description", "volume", "camera", "material",
                                       "render",      "lights", NULL};
    if ((s = known_keys(&c, "", root, keys)) != HAZE_OK)
        goto done;
    if (cJSON_HasObjectItem(root, "lights") &&
        (s = parse_lights(&c, cJSON_GetObjectItemCaseSensitive(root, "lights"), scene)) != HAZE_OK)
        goto done;
    const cJSON *desc = cJSON_GetObjectItemCaseSensitive(root, "description");
    if (desc != NULL && !cJSON_IsString(desc)) {
        s = bad(&c, "description", "a string", desc);
        goto done;
    }
    const cJSON *obj;
    if ((s = get_object(&c, root, "volume", &obj)) != HAZE_OK)
        goto done;
    if (obj == NULL) {
        s = haze_fail(err, HAZE_ERR_PARSE, "%s: volume: missing (a scene needs a volume)", path);
        goto done;
    }
    if ((s = parse_volume(&c, obj, scene)) != HAZE_OK)
        goto done;
    if ((s = get_object(&c, root, "camera", &obj)) != HAZE_OK ||
        (obj && (s = parse_camera(&c, obj, scene)) != HAZE_OK))
        goto done;
    if ((s = get_object(&c, root, "material", &obj)) != HAZE_OK ||
        (obj && (s = parse_material(&c, obj, scene)) != HAZE_OK))
        goto done;
    if ((s = get_object(&c, root, "render", &obj)) != HAZE_OK ||
        (obj && (s = parse_render(&c, obj, scene)) != HAZE_OK))
        goto done;
    if (scene->material.model == HAZE_MODEL_SINGLE_SCATTER && scene->light_count == 0)
        s = haze_fail(err, HAZE_ERR_PARSE,
                      "%s: material.model: single_scatter needs at least one entry in lights",
                      path);
    else if (scene->material.model == HAZE_MODEL_TRANSFER_FUNCTION && !scene->has_transfer)
        s = haze_fail(err, HAZE_ERR_PARSE,
                      "%s: material.transfer_function: missing (the transfer_function model "
                      "needs control points)",
                      path);
    else if (scene->volume.temperature_grid[0] != '\0' &&
             (!(scene->material.fire.intensity > 0.0) || !emitting_model(scene->material.model)))
        s = haze_fail(err, HAZE_ERR_PARSE,
                      "%s: volume.temperature_grid: unused (it needs material.fire.intensity > 0 "
                      "and an emitting model: emission_absorption or single_scatter)",
                      path);
    else if (scene->volume.emission_grid[0] != '\0' && !emitting_model(scene->material.model))
        s = haze_fail(err, HAZE_ERR_PARSE,
                      "%s: volume.emission_grid: unused (it needs an emitting model: "
                      "emission_absorption or single_scatter)",
                      path);
    else if (scene->volume.color_grid[0] != '\0' && !emitting_model(scene->material.model))
        s = haze_fail(err, HAZE_ERR_PARSE,
                      "%s: volume.color_grid: unused (it tints emission and scattering: it needs "
                      "emission_absorption or single_scatter)",
                      path);
done:
    cJSON_Delete(root);
    free(text);
    return s;
}
