/* The scene's volume section (file, grid names, placement) and its camera section. */
#include "scene_parse.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void scene_mat_identity(double m[4][4])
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
static haze_status parse_placement(const scene_ctx *c, const cJSON *obj, double m[4][4])
{
    static const char *const keys[] = {"translate", "rotate_deg", "scale", NULL};
    const char *path = "volume.placement";
    haze_status s = scene_known_keys(c, path, obj, keys);
    double t[3] = {0, 0, 0}, r[3] = {0, 0, 0}, sc[3] = {1, 1, 1};
    if (s == HAZE_OK)
        s = scene_get_vec3(c, obj, path, "translate", -HUGE_VAL, "an array of 3 numbers", t);
    if (s == HAZE_OK)
        s = scene_get_vec3(c, obj, path, "rotate_deg", -HUGE_VAL, "an array of 3 numbers", r);
    const cJSON *scale = cJSON_GetObjectItemCaseSensitive(obj, "scale");
    if (s == HAZE_OK && scale != NULL) {
        if (cJSON_IsNumber(scale)) {
            if (!(scale->valuedouble > 0.0) || !isfinite(scale->valuedouble))
                return scene_bad(c, "volume.placement.scale", "a positive number or 3 of them",
                                 scale);
            sc[0] = sc[1] = sc[2] = scale->valuedouble;
        } else {
            s = scene_get_vec3(c, obj, path, "scale", 1e-300, "a positive number or 3 of them", sc);
        }
    }
    if (s != HAZE_OK)
        return s;
    scene_mat_identity(m);
    double S[4][4];
    scene_mat_identity(S);
    for (int a = 0; a < 3; ++a)
        S[a][a] = sc[a];
    mat_mul(m, S, m);
    for (int axis = 0; axis < 3; ++axis) {
        const double rad = r[axis] * 3.14159265358979323846 / 180.0;
        const double cs = cos(rad), sn = sin(rad);
        double R[4][4];
        scene_mat_identity(R);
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

/* volume.<key>, a grid name, into dst (left as is when the key is absent). OpenVDB allows the
 * empty name; it is stored as "[0]", the loader's name for the first unnamed grid, because an
 * empty dst means the key was not given. */
static haze_status grid_name(const scene_ctx *c, const cJSON *v, const char *key, char *dst,
                             size_t size)
{
    const cJSON *g = cJSON_GetObjectItemCaseSensitive(v, key);
    if (g == NULL)
        return HAZE_OK;
    if (!cJSON_IsString(g) || strlen(g->valuestring) >= size) {
        char path[64];
        snprintf(path, sizeof path, "volume.%s", key);
        return scene_bad(c, path, "a grid name", g);
    }
    snprintf(dst, size, "%s", g->valuestring[0] == '\0' ? "[0]" : g->valuestring);
    return HAZE_OK;
}

haze_status scene_parse_volume(const scene_ctx *c, const cJSON *v, haze_scene *scene)
{
    static const char *const keys[] = {
        "file",      "grid", "temperature_grid", "emission_grid", "color_grid",
        "placement", "use",  "isovalue",         "velocity_grid", NULL};
    haze_status s = scene_known_keys(c, "volume", v, keys);
    if (s != HAZE_OK)
        return s;
    const cJSON *file = cJSON_GetObjectItemCaseSensitive(v, "file");
    if (!cJSON_IsString(file) || file->valuestring[0] == '\0')
        return scene_bad(c, "volume.file", "the path of a .vdb file", file);
    if (strlen(file->valuestring) >= sizeof scene->volume.file)
        return scene_bad(c, "volume.file", "a shorter path", NULL);
    strcpy(scene->volume.file, file->valuestring);
    haze_scene_volume *vol = &scene->volume;
    if ((s = grid_name(c, v, "grid", vol->density_grid, sizeof vol->density_grid)) != HAZE_OK ||
        (s = grid_name(c, v, "temperature_grid", vol->temperature_grid,
                       sizeof vol->temperature_grid)) != HAZE_OK ||
        (s = grid_name(c, v, "emission_grid", vol->emission_grid, sizeof vol->emission_grid)) !=
            HAZE_OK ||
        (s = grid_name(c, v, "color_grid", vol->color_grid, sizeof vol->color_grid)) != HAZE_OK ||
        (s = grid_name(c, v, "velocity_grid", vol->velocity_grid, sizeof vol->velocity_grid)) !=
            HAZE_OK ||
        (s = scene_parse_volume_use(c, v, scene)) != HAZE_OK)
        return s;
    const cJSON *pl = cJSON_GetObjectItemCaseSensitive(v, "placement");
    if (pl != NULL) {
        if (!cJSON_IsObject(pl))
            return scene_bad(c, "volume.placement", "an object", pl);
        return parse_placement(c, pl, scene->volume.placement);
    }
    return HAZE_OK;
}

static const char *projection_name(int v)
{
    return haze_projection_name((haze_projection)v);
}

haze_status scene_parse_camera(const scene_ctx *c, const cJSON *cam, haze_scene *scene)
{
    static const char *const keys[] = {"projection", "eye",           "lookat",      "up",
                                       "fov_deg",    "focal_mm",      "aperture_mm", "ortho_width",
                                       "keys",       "interpolation", NULL};
    static const scene_enum projections = {haze_projection_parse, projection_name};
    haze_camera_desc *d = &scene->camera;
    haze_status s = scene_known_keys(c, "camera", cam, keys);
    int proj = (int)d->projection;
    if (s == HAZE_OK)
        s = scene_get_enum(c, cam, "camera", "projection", &projections, &proj);
    d->projection = (haze_projection)proj;
    if (s == HAZE_OK)
        s = scene_get_vec3(c, cam, "camera", "eye", -HUGE_VAL, "an array of 3 numbers", d->eye);
    if (s == HAZE_OK)
        s = scene_get_vec3(c, cam, "camera", "lookat", -HUGE_VAL, "an array of 3 numbers",
                           d->lookat);
    if (s == HAZE_OK)
        s = scene_get_vec3(c, cam, "camera", "up", -HUGE_VAL, "an array of 3 numbers", d->up);
    if (s == HAZE_OK)
        s = scene_get_number(c, cam, "camera", "fov_deg", 0.0, true, 180.0, true,
                             "degrees in (0, 180)", &d->fov_y_deg);
    if (s == HAZE_OK)
        s = scene_get_number(c, cam, "camera", "focal_mm", 0.0, true, HUGE_VAL, true,
                             "a positive focal length in mm", &d->focal_mm);
    if (s == HAZE_OK)
        s = scene_get_number(c, cam, "camera", "aperture_mm", 0.0, true, HUGE_VAL, true,
                             "a positive film width in mm", &d->aperture_mm);
    if (s == HAZE_OK)
        s = scene_get_number(c, cam, "camera", "ortho_width", 0.0, true, HUGE_VAL, true,
                             "a positive width in world units", &d->ortho_width);
    if (s == HAZE_OK)
        s = scene_parse_camera_keys(c, cam, scene);
    return s;
}
