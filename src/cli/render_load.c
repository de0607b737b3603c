/* Loading a render: the scene and the flags on top of it, then its grids and the camera. */
#define _POSIX_C_SOURCE 200809L
#include "render_load.h"

#include "frames.h"

#include "haze/motion.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

haze_status haze_cli_resolve_path(const haze_scene *scene, const char *file, const char *key,
                                  char *out, size_t n, haze_error *err)
{
    if (file[0] == '/') {
        snprintf(out, n, "%s", file);
        return HAZE_OK;
    }
    if (snprintf(out, n, "%s/%s", scene->dir, file) < (int)n && access(out, F_OK) == 0)
        return HAZE_OK;
    char exe[HAZE_SCENE_PATH_SIZE];
    const ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len > 0) {
        exe[len] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash != NULL) {
            *slash = '\0';
            char alt[2 * HAZE_SCENE_PATH_SIZE + 16];
            snprintf(alt, sizeof alt, "%s/volumes/%s", exe, file);
            if (strlen(alt) < n && access(alt, F_OK) == 0) {
                snprintf(out, n, "%s", alt);
                return HAZE_OK;
            }
        }
    }
    return haze_fail(err, HAZE_ERR_IO,
                     "%s: %s: '%s' is neither beside the scene nor among the generated "
                     "volumes (build/volumes)",
                     scene->path, key, file);
}

bool haze_cli_is_scene_file(const char *path)
{
    const size_t len = strlen(path);
    return len >= 5 && strcmp(path + len - 5, ".json") == 0;
}

haze_status haze_cli_load_scene(const haze_cli_render_args *args, haze_scene *scene,
                                char *volume_path, size_t size, haze_error *err)
{
    const char *input = args->input;
    if (haze_cli_is_scene_file(input)) {
        haze_status s = haze_scene_load(input, scene, err);
        if (s == HAZE_OK && args->has_frame)
            haze_scene_at_frame(scene, args->frame);
        if (s == HAZE_OK && args->has_frame && haze_cli_frames_is_pattern(scene->volume.file)) {
            char file[sizeof scene->volume.file];
            if (!haze_cli_frames_path(scene->volume.file, args->frame, file, sizeof file))
                return haze_fail(err, HAZE_ERR_INVALID_ARG,
                                 "%s: volume.file: the path of frame %d is too long", input,
                                 args->frame);
            memcpy(scene->volume.file, file, sizeof file);
        }
        if (s == HAZE_OK)
            s = haze_cli_resolve_path(scene, scene->volume.file, "volume.file", volume_path, size,
                                      err);
        if (s != HAZE_OK)
            return s;
    } else {
        /* A .vdb alone: the lit preview (look.h), unless --model asks for another. */
        haze_scene_defaults(scene);
        scene->material.model = HAZE_MODEL_SINGLE_SCATTER;
        snprintf(volume_path, size, "%s", input);
        haze_cli_render_apply(args, scene);
        if (scene->material.model == HAZE_MODEL_SINGLE_SCATTER)
            for (int c = 0; c < 3; ++c)
                scene->material.emission[c] = 0.0f; /* lit by the lights only */
        return HAZE_OK;
    }
    haze_cli_render_apply(args, scene);
    return HAZE_OK;
}

/* Loads a grid of the volume file (with color, the vec3 color grid into out[0..2]) under the
 * scene's placement, adding its times to grids. */
static haze_status load_grid(const char *path, const char *grid, bool color,
                             const haze_scene *scene, const haze_executor *ex, haze_tree **out,
                             haze_cli_grids *grids, haze_error *err)
{
    const double t0 = now_s();
    haze_vdb_load_stats gs = {0};
    haze_status s = color ? haze_vdb_load_color(path, grid, ex, out, &gs, err)
                          : haze_vdb_load(path, grid, ex, out, &gs, err);
    for (int c = 0; c < (color ? 3 : 1) && s == HAZE_OK; ++c)
        s = haze_tree_place(out[c], (const double(*)[4])scene->volume.placement, err);
    grids->stats.read_s += gs.read_s;
    grids->stats.convert_s += gs.convert_s;
    grids->load_s += now_s() - t0;
    return s;
}

const char *haze_cli_density_grid(const haze_cli_render_args *args, const haze_scene *scene)
{
    if (args->grid == NULL && scene->volume.density_grid[0] != '\0')
        return scene->volume.density_grid;
    return args->grid;
}

haze_status haze_cli_load_density(const haze_cli_render_args *args, const haze_scene *scene,
                                  const char *volume_path, const haze_executor *ex,
                                  haze_cli_grids *grids, haze_error *err)
{
    const double t0 = now_s();
    haze_status s = haze_vdb_load(volume_path, haze_cli_density_grid(args, scene), ex,
                                  &grids->density, &grids->stats, err);
    if (s != HAZE_OK)
        return s;
    s = haze_cli_place_density(args, scene, grids, err);
    if (s == HAZE_OK)
        grids->load_s += now_s() - t0;
    return s;
}

haze_status haze_cli_place_density(const haze_cli_render_args *args, const haze_scene *scene,
                                   haze_cli_grids *grids, haze_error *err)
{
    const haze_status s =
        haze_tree_place(grids->density, (const double(*)[4])scene->volume.placement, err);
    if (s != HAZE_OK) {
        char msg[HAZE_ERROR_MESSAGE_SIZE];
        snprintf(msg, sizeof msg, "%s", err->message);
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: volume.placement: %s", args->input, msg);
    }
    return HAZE_OK;
}

/* --rotate: the camera looks along args' rotated -Z with its +Y up, from the eye given, else from
 * where the automatic framing would put it at the same distance from the box's center. */
static haze_status rotated_camera(const haze_cli_render_args *args, haze_camera_desc *cd,
                                  const double lo[3], const double hi[3], haze_camera *cam,
                                  haze_error *err)
{
    const double *f = args->rotate_forward;
    memcpy(cd->up, args->rotate_up, sizeof cd->up);
    if (isnan(cd->eye[0])) {
        haze_camera_desc framed = *cd;
        for (int a = 0; a < 3; ++a)
            framed.lookat[a] = HAZE_CAMERA_AUTO;
        const double y_up[3] = {0.0, 1.0, 0.0}, z_up[3] = {0.0, 0.0, 1.0};
        memcpy(framed.up, fabs(args->rotate_up[1]) > 0.5 ? y_up : z_up, sizeof framed.up);
        const haze_status s = haze_camera_frame_bbox(&framed, lo, hi, err);
        if (s != HAZE_OK)
            return s;
        double d = 0.0;
        for (int a = 0; a < 3; ++a)
            d += (framed.eye[a] - framed.lookat[a]) * (framed.eye[a] - framed.lookat[a]);
        d = sqrt(d);
        for (int a = 0; a < 3; ++a)
            cd->eye[a] = framed.lookat[a] - d * f[a];
        if (isnan(cd->ortho_width))
            cd->ortho_width = framed.ortho_width;
    }
    if (isnan(cd->ortho_width)) {
        haze_camera_desc framed = *cd;
        for (int a = 0; a < 3; ++a)
            framed.lookat[a] = cd->eye[a] + f[a];
        const haze_status s = haze_camera_frame_bbox(&framed, lo, hi, err);
        if (s != HAZE_OK)
            return s;
        cd->ortho_width = framed.ortho_width;
    }
    for (int a = 0; a < 3; ++a)
        cd->lookat[a] = cd->eye[a] + f[a];
    return haze_camera_init(cam, cd, err);
}

haze_status haze_cli_make_camera(const haze_cli_render_args *args, const haze_scene *scene,
                                 const haze_tree *density, haze_camera *cam, haze_error *err)
{
    /* World bounds of the active index box (voxel centers), else of the data box; a sequence's
     * bounds over all its frames, so that the camera stays put. */
    double lo[3], hi[3];
    if (args->has_sequence_bounds) {
        memcpy(lo, args->sequence_lo, sizeof lo);
        memcpy(hi, args->sequence_hi, sizeof hi);
    } else if (!haze_ibox_world_bounds(density->index_to_world, &density->active_bbox, lo, hi) &&
               !haze_ibox_world_bounds(density->index_to_world, &density->data_bbox, lo, hi)) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = -1.0;
            hi[a] = 1.0;
        }
    }
    haze_camera_desc cd = scene->camera;
    if (args->has_rotate) /* the view direction and up from --rotate: lookat follows from them */
        return rotated_camera(args, &cd, lo, hi, cam, err);
    const haze_status s = haze_camera_frame_bbox(&cd, lo, hi, err);
    return s != HAZE_OK ? s : haze_camera_init(cam, &cd, err);
}

static double mean_voxel_size(const haze_tree *t)
{
    double sum = 0.0;
    for (int c = 0; c < 3; ++c)
        sum += sqrt(t->index_to_world[0][c] * t->index_to_world[0][c] +
                    t->index_to_world[1][c] * t->index_to_world[1][c] +
                    t->index_to_world[2][c] * t->index_to_world[2][c]);
    return sum / 3.0;
}

haze_status haze_cli_load_material(const haze_cli_render_args *args, haze_scene *scene,
                                   const char *volume_path, const haze_executor *ex,
                                   haze_cli_grids *grids, haze_error *err)
{
    haze_material *mat = &scene->material;
    if (grids->density == NULL) /* a surface alone: no fog to shade */
        return HAZE_OK;
    if (scene->sigma_per_voxel) {
        mat->sigma /= mean_voxel_size(grids->density);
        scene->sigma_per_voxel = false;
    }
    mat->sigma *= args->density_scale;
    /* A scene file already refuses these; only --model can still ask for them. */
    if (mat->model == HAZE_MODEL_SINGLE_SCATTER && scene->light_count == 0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: --model single_scatter needs lights: give them in a scene file",
                         args->input);
    if (mat->model == HAZE_MODEL_TRANSFER_FUNCTION && !scene->has_transfer)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: --model transfer_function needs a transfer function: give it in a "
                         "scene file",
                         args->input);
    const haze_scene_volume *v = &scene->volume;
    const bool emits = haze_model_emits(mat->model);
    /* Fire: the temperature grid, only when the scene names it and the model emits. */
    if (emits && v->temperature_grid[0] != '\0' && mat->fire.intensity > 0.0) {
        haze_status s = load_grid(volume_path, v->temperature_grid, false, scene, ex,
                                  &grids->temperature, grids, err);
        if (s != HAZE_OK)
            return s;
        grids->blackbody = malloc(sizeof *grids->blackbody);
        if (grids->blackbody == NULL)
            return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "out of memory");
        haze_blackbody_table_init(grids->blackbody);
    }
    /* The emission grid, likewise. */
    if (emits && v->emission_grid[0] != '\0' && mat->emission_scale > 0.0) {
        haze_status s = load_grid(volume_path, v->emission_grid, false, scene, ex, &grids->emission,
                                  grids, err);
        if (s != HAZE_OK)
            return s;
    }
    /* The color grid: only where it tints something, with an emitting model. */
    if (emits && v->color_grid[0] != '\0')
        return load_grid(volume_path, v->color_grid, true, scene, ex, grids->color, grids, err);
    return HAZE_OK;
}

haze_volume haze_cli_volume(const haze_cli_grids *grids, const haze_scene *scene)
{
    const haze_volume vol = {.density = grids->density,
                             .temperature = grids->temperature,
                             .emission = grids->emission,
                             .blackbody = grids->blackbody,
                             .transfer = scene->has_transfer ? &scene->transfer : NULL,
                             .material = scene->material,
                             .lights = scene->lights,
                             .light_count = scene->light_count,
                             .shadow_step_voxels = scene->shadow_step_voxels,
                             .light_gain = scene->light_gain,
                             .color = {grids->color[0], grids->color[1], grids->color[2]},
                             .surface = grids->surface ? &grids->surface_desc : NULL,
                             .motion = grids->motion};
    return vol;
}

void haze_cli_grids_destroy(haze_cli_grids *grids)
{
    haze_tree_destroy(grids->density);
    haze_surface_index_destroy(grids->surface_index);
    haze_tree_destroy(grids->surface);
    haze_tree_destroy(grids->temperature);
    haze_tree_destroy(grids->emission);
    for (int c = 0; c < 3; ++c) {
        haze_tree_destroy(grids->color[c]);
        haze_tree_destroy(grids->velocity[c]);
    }
    haze_motion_destroy(grids->motion);
    free(grids->blackbody);
    memset(grids, 0, sizeof *grids);
}
