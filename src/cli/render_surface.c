/* haze render's surfaces: how each grid is drawn (volume.use, else its class), the separate
 * surface grid, the checks that keep a level set from rendering as a white frame, and the default
 * light of a surface. See render_load.h. */
#define _POSIX_C_SOURCE 200809L
#include "render_load.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

/* Loads grid of path under the scene's placement (as fog when fog). */
static haze_status load_placed(const char *path, const char *grid, bool fog,
                               const haze_scene *scene, const haze_executor *ex, haze_tree **out,
                               haze_cli_grids *grids, haze_error *err)
{
    haze_vdb_load_stats st = {0};
    haze_status s = fog ? haze_vdb_load_fog(path, grid, ex, out, &st, err)
                        : haze_vdb_load(path, grid, ex, out, &st, err);
    if (s == HAZE_OK)
        s = haze_tree_place(*out, (const double(*)[4])scene->volume.placement, err);
    grids->stats.read_s += st.read_s;
    grids->stats.convert_s += st.convert_s;
    return s;
}

/* The checks of a grid drawn as a surface: a level set with a narrow band, a fog volume only at a
 * given isovalue, an isovalue the grid's values reach. */
static haze_status check_surface(const char *path, const haze_tree *t, const haze_scene_surface *sf,
                                 haze_error *err)
{
    if (t->grid_class == HAZE_GRID_FOG_VOLUME && !sf->has_isovalue)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: grid '%s' is a fog volume, not a level set: it has no surface; draw "
                         "it as density, or give an isovalue (--isovalue) for an isosurface",
                         path, t->name);
    if (t->grid_class == HAZE_GRID_LEVEL_SET && t->active_voxel_count == 0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: level set '%s' has no narrow band (no active voxels): there is no "
                         "surface to draw",
                         path, t->name);
    if (!((double)t->min <= sf->isovalue && sf->isovalue <= (double)t->max))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: grid '%s': isovalue %g is outside the grid's values [%g, %g]: the "
                         "surface is nowhere",
                         path, t->name, sf->isovalue, (double)t->min, (double)t->max);
    return HAZE_OK;
}

haze_status haze_cli_resolve_uses(const haze_cli_render_args *args, const haze_scene *scene,
                                  const char *volume_path, const haze_executor *ex,
                                  haze_cli_grids *grids, haze_error *err)
{
    haze_tree *d = grids->density;
    const haze_grid_use use = haze_grid_use_resolve(scene->volume.use, d->grid_class);
    haze_status s = HAZE_OK;
    const char *surface_path = volume_path;
    char second[HAZE_SCENE_PATH_SIZE];
    if (use == HAZE_GRID_USE_SURFACE) {
        grids->surface = d;
        grids->density = NULL;
    } else if (use == HAZE_GRID_USE_FOG) {
        char name[sizeof d->name];
        snprintf(name, sizeof name, "%s", args->grid ? args->grid : d->name);
        haze_tree_destroy(d);
        grids->density = NULL;
        if ((s = load_placed(volume_path, name, true, scene, ex, &grids->density, grids, err)) !=
            HAZE_OK)
            return s;
    } else if (d->background != 0.0f) {
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: grid '%s' (%s) has background %g: drawn as density it would fill "
                         "all space; draw it as a surface (volume.use \"surface\", --use surface) "
                         "or as fog (\"fog\")",
                         volume_path, d->name, haze_grid_class_name(d->grid_class),
                         (double)d->background);
    }
    /* A second grid drawn as the surface, beside the volume's fog. */
    if (grids->surface == NULL && scene->surface.file[0] != '\0') {
        if ((s = haze_cli_resolve_path(scene, scene->surface.file, "surface.file", second,
                                       sizeof second, err)) != HAZE_OK ||
            (s = load_placed(second, scene->surface.grid[0] ? scene->surface.grid : NULL, false,
                             scene, ex, &grids->surface, grids, err)) != HAZE_OK)
            return s;
        surface_path = second;
    }
    if (grids->surface == NULL)
        return HAZE_OK;
    if ((s = check_surface(surface_path, grids->surface, &scene->surface, err)) != HAZE_OK)
        return s;
    /* The blocks the surface can cross, once for the whole render: counted as conversion. */
    struct timespec c0, c1;
    clock_gettime(CLOCK_MONOTONIC, &c0);
    if ((s = haze_surface_index_build(grids->surface, scene->surface.isovalue, ex,
                                      &grids->surface_index, err)) != HAZE_OK)
        return s;
    clock_gettime(CLOCK_MONOTONIC, &c1);
    const double index_s =
        (double)(c1.tv_sec - c0.tv_sec) + 1e-9 * (double)(c1.tv_nsec - c0.tv_nsec);
    grids->stats.convert_s += index_s;
    grids->load_s += index_s;
    haze_surface *sd = &grids->surface_desc;
    memset(sd, 0, sizeof *sd);
    sd->grid = grids->surface;
    sd->index = grids->surface_index;
    sd->isovalue = scene->surface.isovalue;
    sd->shader = scene->surface.shader;
    memcpy(sd->color, scene->surface.color, sizeof sd->color);
    return HAZE_OK;
}

void haze_cli_surface_finish(haze_scene *scene, const haze_camera *cam, haze_cli_grids *grids)
{
    if (grids->surface == NULL)
        return;
    haze_surface *sd = &grids->surface_desc;
    const haze_tree *t = grids->surface;
    if (!haze_ibox_world_bounds(t->index_to_world, &t->active_bbox, sd->box_lo, sd->box_hi))
        (void)haze_ibox_world_bounds(t->index_to_world, &t->data_bbox, sd->box_lo, sd->box_hi);
    if (scene->light_count > 0)
        return;
    /* The key light travels from above the camera's left shoulder toward the subject. */
    const double *fwd = cam->forward, *up = cam->up, *right = cam->right;
    haze_light *key = &scene->lights[scene->light_count++];
    memset(key, 0, sizeof *key);
    key->type = HAZE_LIGHT_DIRECTIONAL;
    double len = 0.0;
    for (int a = 0; a < 3; ++a) {
        key->direction[a] = fwd[a] - 0.8 * up[a] + 0.6 * right[a];
        len += key->direction[a] * key->direction[a];
    }
    for (int a = 0; a < 3; ++a) {
        key->direction[a] /= sqrt(len);
        key->color[a] = 0.75 * 3.14159265358979323846; /* white facing it: 0.75 */
    }
    haze_light *fill = &scene->lights[scene->light_count++];
    memset(fill, 0, sizeof *fill);
    fill->type = HAZE_LIGHT_AMBIENT;
    for (int a = 0; a < 3; ++a)
        fill->color[a] = 0.15;
}
