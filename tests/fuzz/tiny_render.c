/* The fuzz targets' bounded render (tiny_render.h). */
#include "tiny_render.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "haze/image.h"
#include "haze/render.h"
#include "render_load.h"

static void check_error(haze_status s, const haze_error *err)
{
    if (s != HAZE_OK && err->message[0] == '\0')
        abort(); /* every failure must say what went wrong */
}

/* Radiance, alpha and depth are finite (depth may be HAZE_Z_FAR), alpha in [0, 1]. */
static void check_image(const haze_image *img)
{
    const int n = img->width * img->height;
    for (int i = 0; i < n; ++i) {
        for (int c = 0; c < 5; ++c)
            if (!isfinite(img->channels[c][i]))
                abort();
        const float a = img->channels[3][i];
        if (a < 0.0f || a > 1.0f)
            abort();
    }
}

/* Index-space length of the data box's diagonal (the active box's without data), and its
 * world-space length. */
static void box_diagonal(const haze_tree *t, double *voxels, double *world)
{
    const haze_ibox *b =
        t->data_bbox.min[0] <= t->data_bbox.max[0] ? &t->data_bbox : &t->active_bbox;
    double sum = 0.0;
    for (int a = 0; a < 3; ++a) {
        const double n = (double)b->max[a] - (double)b->min[a] + 1.0;
        sum += n > 0.0 ? n * n : 0.0;
    }
    *voxels = sqrt(sum);
    double lo[3], hi[3];
    *world = 0.0;
    if (haze_ibox_world_bounds(t->index_to_world, b, lo, hi))
        *world = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                      (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

/* An upper estimate of the render's density samples: rays cross the data box's diagonal, march
 * at the step (the exact and reference estimators visit every cell, reference in pieces), ratio
 * tracking draws its majorant's tentative collisions (at most 1e6 per span, then the exact walk),
 * and a lit medium adds a shadow ray per light per sample, or per cache voxel. The work budget is
 * what a fuzzed tree costs at 8x8 pixels; a render that asks for more than it (a 4000-voxel box of
 * tiles marched with shadow rays) is correct, only slow, and is skipped. */
static double estimated_samples(const haze_scene *scene, const haze_tree *density)
{
    const haze_render_options *r = &scene->render;
    const haze_integrate_options *o = &r->integrate;
    double voxels, world;
    box_diagonal(density, &voxels, &world);
    const haze_material *m = &scene->material;
    double kmax = 0.0;
    for (int c = 0; c < 3; ++c)
        kmax = fmax(kmax, m->sigma * (double)m->absorption[c]);
    const double majorant = kmax * fmax((double)density->max, 0.0) * world;
    const double tracked = isfinite(majorant) ? fmin(majorant, 1e6) : 1e6;
    const double subdivisions =
        o->estimator == HAZE_ESTIMATOR_REFERENCE
            ? (o->reference_subdivisions > 0 ? o->reference_subdivisions : 8)
            : 1.0;
    double primary = voxels * fmax(1.0 / o->step_voxels, subdivisions);
    if (o->estimator == HAZE_ESTIMATOR_RATIO)
        primary += tracked;
    const int shadow_estimator =
        o->shadow_estimator > 0 ? o->shadow_estimator - 1 : (int)o->estimator;
    const double shadow_step = scene->shadow_step_voxels > 0.0 ? scene->shadow_step_voxels : 3.0;
    double shadow =
        voxels / shadow_step + (shadow_estimator == HAZE_ESTIMATOR_RATIO ? tracked : 0.0);
    const bool lit = scene->light_count > 0 &&
                     (m->model == HAZE_MODEL_SINGLE_SCATTER ||
                      (m->model == HAZE_MODEL_TRANSFER_FUNCTION && m->shading.enabled));
    const double rays = (double)HAZE_FUZZ_RENDER_SIDE * HAZE_FUZZ_RENDER_SIDE * r->spp;
    if (!lit)
        return rays * primary;
    shadow *= scene->light_count;
    if (r->shadows == HAZE_SHADOWS_MARCHED)
        return rays * primary * (1.0 + shadow);
    const double f = r->light_cache_factor > 1 ? r->light_cache_factor : 1.0;
    const double cache_voxels = fmin(pow(voxels / sqrt(3.0) / f + 2.0, 3.0), (double)(1 << 26));
    return rays * primary + cache_voxels * shadow;
}

#define WORK_BUDGET 2e7 /* density samples: about a second under ASan */

void haze_fuzz_tiny_render(const haze_cli_render_args *args, haze_scene *scene,
                           const char *volume_path)
{
    scene->camera.width = HAZE_FUZZ_RENDER_SIDE;
    scene->camera.height = HAZE_FUZZ_RENDER_SIDE;
    if (scene->render.spp > HAZE_FUZZ_RENDER_MAX_SPP)
        scene->render.spp = HAZE_FUZZ_RENDER_MAX_SPP;
    haze_error err = {0};
    haze_cli_grids grids = {0};
    haze_image *img = NULL;
    haze_camera cam;
    haze_status s = haze_cli_load_density(args, scene, volume_path, NULL, &grids, &err);
    if (s == HAZE_OK)
        s = haze_cli_make_camera(args, scene, grids.density, &cam, &err);
    if (s == HAZE_OK)
        s = haze_cli_load_material(args, scene, volume_path, NULL, &grids, &err);
    const char *names[] = {"R", "G", "B", "A", "Z"};
    if (s == HAZE_OK && !(estimated_samples(scene, grids.density) <= WORK_BUDGET)) {
        if (getenv("HAZE_FUZZ_VERBOSE") != NULL)
            fprintf(stderr, "tiny render: over the work budget (%.3g samples)\n",
                    estimated_samples(scene, grids.density));
        haze_cli_grids_destroy(&grids);
        return;
    }
    if (s == HAZE_OK)
        s = haze_image_create(cam.width, cam.height, 5, names, &img, &err);
    if (s == HAZE_OK) {
        const haze_volume vol = haze_cli_volume(&grids, scene);
        haze_counters counters;
        s = haze_render(&vol, &cam, &scene->render, NULL, img, &counters, NULL, NULL, &err);
        if (s == HAZE_OK)
            check_image(img);
    }
    check_error(s, &err);
    if (getenv("HAZE_FUZZ_VERBOSE") != NULL) /* which inputs reach the image (corpus checks) */
        fprintf(stderr, "tiny render: %s\n", s == HAZE_OK ? "rendered" : err.message);
    haze_image_destroy(img);
    haze_cli_grids_destroy(&grids);
}
