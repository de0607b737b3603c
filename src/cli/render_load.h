/* Private to haze render: loading what the command line names. The scene file (or the defaults
 * around a .vdb) with the flags on top, and the grids that scene reads. */
#ifndef HAZE_CLI_RENDER_LOAD_H
#define HAZE_CLI_RENDER_LOAD_H

#include <stddef.h>

#include "haze/blackbody.h"
#include "haze/camera.h"
#include "haze/integrator.h"
#include "haze/scene.h"
#include "haze/surface_index.h"
#include "haze_bridge.h"
#include "render_flags.h"

/* The grids of one render; owned, freed with haze_cli_grids_destroy. */
typedef struct haze_cli_grids {
    haze_tree *density;
    haze_tree *temperature, *emission; /* NULL unless the scene's material reads them */
    haze_tree *color[3];               /* all three or none */
    haze_blackbody_table *blackbody;   /* with the temperature grid */
    haze_tree *surface;                /* the grid drawn as a surface, or NULL */
    haze_surface surface_desc;         /* its isovalue and shading (grid: surface) */
    haze_surface_index *surface_index; /* the surface's blocks against its isovalue (index) */
    haze_tree *velocity[3];            /* motion blur: the velocity grid, or NULL */
    struct haze_motion *motion;        /* its bounds and reach, when it moves (render_motion.c) */
    haze_vdb_load_stats stats;         /* read and conversion times, summed over the grids */
    double load_s;                     /* wall time of all loads */
} haze_cli_grids;

/* A scene's relative volume path (file, read from the scene's key): beside the scene file, else
 * in the folder `volumes` beside the haze executable (where the build writes the generated
 * volumes). */
haze_status haze_cli_resolve_path(const haze_scene *scene, const char *file, const char *key,
                                  char *out, size_t n, haze_error *err);

/* Whether path names a scene file (it ends in .json) rather than a volume: how every command
 * reads its input. */
bool haze_cli_is_scene_file(const char *path);

/* Loads args->input (a .json scene, else a .vdb with the defaults) into *scene, applies the
 * flags, and writes the density volume's path to volume_path. */
haze_status haze_cli_load_scene(const haze_cli_render_args *args, haze_scene *scene,
                                char *volume_path, size_t size, haze_error *err);

/* The density grid's name as haze_vdb_load reads it: --grid, else the scene's, else NULL (the
 * loader's default). Borrowed from args or scene. */
const char *haze_cli_density_grid(const haze_cli_render_args *args, const haze_scene *scene);

/* Puts grids->density (loaded) under the scene's placement; a bad placement names the input. */
haze_status haze_cli_place_density(const haze_cli_render_args *args, const haze_scene *scene,
                                   haze_cli_grids *grids, haze_error *err);

/* Loads the density grid (args' --grid, else the scene's) under the scene's placement. */
haze_status haze_cli_load_density(const haze_cli_render_args *args, const haze_scene *scene,
                                  const char *volume_path, const haze_executor *ex,
                                  haze_cli_grids *grids, haze_error *err);

/* How the loaded density grid is drawn (volume.use, else by its class): moves it to the surface,
 * turns a level set into fog, or refuses a density with a background (which would fill all
 * space); loads the scene's separate surface grid; checks the surface's isovalue. Each problem
 * is one line naming the file and the grid. (render_surface.c) */
haze_status haze_cli_resolve_uses(const haze_cli_render_args *args, const haze_scene *scene,
                                  const char *volume_path, const haze_executor *ex,
                                  haze_cli_grids *grids, haze_error *err);

/* With a surface and no lights in the scene, the default key light (from above the camera's left
 * shoulder) and a dim ambient fill; the surface's position box. (render_surface.c) */
void haze_cli_surface_finish(haze_scene *scene, const haze_camera *cam, haze_cli_grids *grids);

/* The camera: the scene's, framing the density's active box (a sequence's bounds, when args has
 * them) where it leaves that to us. */
haze_status haze_cli_make_camera(const haze_cli_render_args *args, const haze_scene *scene,
                                 const haze_tree *density, haze_camera *cam, haze_error *err);

/* Turns a per-voxel sigma into per world unit, checks that the model has what it needs, and
 * loads the temperature, emission and color grids the material reads. */
haze_status haze_cli_load_material(const haze_cli_render_args *args, haze_scene *scene,
                                   const char *volume_path, const haze_executor *ex,
                                   haze_cli_grids *grids, haze_error *err);

/* Motion blur (render_motion.c): the shutter in seconds (render.shutter over the scene's fps,
 * else the file's, else 24; a named velocity grid blurs over HAZE_SCENE_DEFAULT_SHUTTER when no
 * shutter is given) into scene->render, and with an open shutter the velocity grid (checked:
 * vec3, finite) and its motion. Each problem is one line naming the file. */
haze_status haze_cli_load_motion(const haze_cli_render_args *args, haze_scene *scene,
                                 const char *volume_path, const haze_executor *ex,
                                 haze_cli_grids *grids, haze_error *err);

/* The moving camera of a scene whose camera keys move it, for haze_render's camera_at: cam (the
 * render's, framed) with its keyed fields at the frame plus the ray's time times the fps. */
typedef struct haze_cli_camera_motion {
    const haze_scene *scene;
    haze_camera_desc desc; /* cam's, every field filled */
    double frame, fps;
} haze_cli_camera_motion;

/* Fills cm and sets scene->render.camera_at when the shutter is open and the camera moves. */
void haze_cli_camera_motion_init(const haze_cli_render_args *args, haze_scene *scene,
                                 const haze_camera *cam, haze_cli_camera_motion *cm);

/* A sequence's frame (render_sequence.c): one line on stderr and 1 when the velocity grid named
 * (NULL or "": none) is missing from the file's grids or not vec3; else 0. */
int haze_cli_check_velocity_meta(int frame, const char *path, const haze_vdb_grid_info *grids,
                                 int count, const char *velocity);

/* The volume to render: borrows the grids and the scene, which must outlive it. */
haze_volume haze_cli_volume(const haze_cli_grids *grids, const haze_scene *scene);

/* Frees every grid. */
void haze_cli_grids_destroy(haze_cli_grids *grids);

#endif
