/* haze render's motion blur: the shutter in seconds, the velocity grid and its motion, the moving
 * camera, and a sequence frame's velocity check. See render_load.h and docs/motion_blur.md. */
#define _POSIX_C_SOURCE 200809L
#include "render_load.h"

#include "haze/motion.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Frames per second: the scene's, else the file's "fps" metadata, else 24. */
static double frames_per_second(const haze_scene *scene, const char *volume_path)
{
    if (scene->shutter.fps > 0.0)
        return scene->shutter.fps;
    haze_vdb_grid_info *info = NULL;
    int count = 0;
    haze_error ignored = {0};
    double fps = HAZE_SCENE_DEFAULT_FPS;
    if (haze_vdb_list(volume_path, &info, &count, &ignored) == HAZE_OK && count > 0 &&
        info[0].fps > 0.0)
        fps = info[0].fps;
    free(info);
    return fps;
}

haze_status haze_cli_load_motion(const haze_cli_render_args *args, haze_scene *scene,
                                 const char *volume_path, const haze_executor *ex,
                                 haze_cli_grids *grids, haze_error *err)
{
    (void)args;
    const char *name = scene->volume.velocity_grid;
    haze_scene_shutter *sh = &scene->shutter;
    if (!sh->given && name[0] != '\0') {
        sh->open = -HAZE_SCENE_DEFAULT_SHUTTER;
        sh->close = HAZE_SCENE_DEFAULT_SHUTTER;
    }
    if (!(sh->open < sh->close) || grids->density == NULL ||
        (name[0] == '\0' && !haze_scene_camera_moves(scene)))
        return HAZE_OK; /* closed, or nothing to move: nothing is loaded */
    if (sh->fps <= 0.0)
        sh->fps = frames_per_second(scene, volume_path);
    scene->render.shutter_open_s = sh->open / sh->fps;
    scene->render.shutter_close_s = sh->close / sh->fps;
    if (name[0] == '\0')
        return HAZE_OK; /* the camera alone may move */
    haze_vdb_load_stats st = {0};
    haze_status s = haze_vdb_load_velocity(volume_path, name, ex, grids->velocity, &st, err);
    grids->stats.read_s += st.read_s;
    grids->stats.convert_s += st.convert_s;
    for (int c = 0; c < 3 && s == HAZE_OK; ++c)
        s = haze_tree_place(grids->velocity[c], (const double(*)[4])scene->volume.placement, err);
    if (s != HAZE_OK)
        return s;
    /* The placement moves the vectors too (its linear part: a scale of 0.01 makes cm/s m/s). */
    double to_world[3][3];
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            to_world[r][c] = scene->volume.placement[r][c];
    const haze_tree *reached[3] = {grids->density, grids->temperature, grids->emission};
    const haze_tree *const v[3] = {grids->velocity[0], grids->velocity[1], grids->velocity[2]};
    haze_motion *m = NULL;
    s = haze_motion_create(v, (const double(*)[3])to_world, scene->render.shutter_open_s,
                           scene->render.shutter_close_s, reached, &m, err);
    if (s != HAZE_OK) {
        char msg[HAZE_ERROR_MESSAGE_SIZE];
        snprintf(msg, sizeof msg, "%s", err->message);
        return haze_fail(err, s, "%s: grid '%s': %s", volume_path, name, msg);
    }
    grids->motion = m;
    return HAZE_OK;
}

static bool camera_at(const void *ctx, double time_s, haze_camera *out)
{
    const haze_cli_camera_motion *cm = ctx;
    haze_camera_desc d = cm->desc;
    haze_scene_camera_at(cm->scene, cm->frame + time_s * cm->fps, &d);
    return haze_camera_init(out, &d, NULL) == HAZE_OK;
}

void haze_cli_camera_motion_init(const haze_cli_render_args *args, haze_scene *scene,
                                 const haze_camera *cam, haze_cli_camera_motion *cm)
{
    const haze_render_options *o = &scene->render;
    if (!(o->shutter_open_s < o->shutter_close_s) || !haze_scene_camera_moves(scene))
        return;
    cm->scene = scene;
    cm->fps = scene->shutter.fps;
    cm->frame = args->has_frame ? (double)args->frame : haze_scene_first_frame(scene);
    /* The render's camera with what auto framing filled in. */
    haze_camera_desc d = scene->camera;
    for (int a = 0; a < 3; ++a) {
        if (isnan(d.eye[a]))
            d.eye[a] = cam->eye[a];
        if (isnan(d.lookat[a]))
            d.lookat[a] = cam->eye[a] + cam->lookat_distance * cam->forward[a];
    }
    if (isnan(d.ortho_width))
        d.ortho_width = 2.0 * cam->half_x;
    cm->desc = d;
    scene->render.camera_at = camera_at;
    scene->render.camera_ctx = cm;
}

int haze_cli_check_velocity_meta(int frame, const char *path, const haze_vdb_grid_info *grids,
                                 int count, const char *velocity)
{
    if (velocity == NULL || velocity[0] == '\0')
        return 0;
    const int g = haze_vdb_find(grids, count, velocity);
    if (g < 0) {
        fprintf(stderr,
                "haze: frame %d: %s: no velocity grid '%s' (Houdini names it 'vel', Blender "
                "'velocity')\n",
                frame, path, velocity);
        return 1;
    }
    if (strcmp(grids[g].value_type, "vec3s") != 0 && strcmp(grids[g].value_type, "vec3d") != 0) {
        fprintf(stderr, "haze: frame %d: %s: velocity grid '%s' is %s, not vec3s or vec3d\n", frame,
                path, velocity, grids[g].value_type);
        return 1;
    }
    return 0;
}
