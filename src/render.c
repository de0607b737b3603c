/* Image rendering: tiles in parallel through the caller's executor. */
#include "haze/render.h"
#include "enum_names.h"

#include "haze/light_cache.h"
#include "haze/motion.h"
#include "haze/shadow_extent.h"
#include "haze/surface_bound.h"
#include "haze/surface_index.h"
#include "haze/work_estimate.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "render_aov.h"
#include "render_coverage.h"
#include "render_deep.h"
#include "splitmix64.h"

/* haze_hash_uniform in steps: the state after (seed, a), after b, and the value for c. A pixel's
 * rays share the first, a ray's draws the second. */
static inline uint64_t hash_ab(uint64_t seed, uint64_t a)
{
    const uint64_t h = haze_splitmix64_next(&seed);
    return haze_splitmix64_mix(h ^ (a + 0x632be59bd9b4e019ull));
}

static inline uint64_t hash_b(uint64_t h, uint64_t b)
{
    return haze_splitmix64_mix(h ^ (b + 0x85ebca77c2b2ae63ull));
}

static inline double hash_c(uint64_t h, uint64_t c)
{
    return haze_unit_double(haze_splitmix64_mix(h ^ (c + 0x27d4eb2f165667c5ull)));
}

double haze_hash_uniform(uint64_t seed, uint64_t a, uint64_t b, uint64_t c)
{
    return hash_c(hash_b(hash_ab(seed, a), b), c);
}

bool haze_pixel_region_is_whole(const haze_pixel_region *r)
{
    return r->x0 == 0 && r->y0 == 0 && r->x1 == 0 && r->y1 == 0;
}

static const char *const shadows_names[] = {"marched", "cached"};

int haze_shadows_parse(const char *name)
{
    return haze_enum_parse(shadows_names, HAZE_ENUM_COUNT(shadows_names), name);
}

const char *haze_shadows_name(haze_shadows v)
{
    return haze_enum_name(shadows_names, HAZE_ENUM_COUNT(shadows_names), (int)v);
}

typedef struct render_job {
    haze_integrator integrator; /* prepared once, read by every tile */
    const haze_camera *cam;
    const haze_render_options *opts;
    float *r, *g, *b, *a, *z; /* the region's pixels, row by row */
    haze_pixel_region region; /* the pixels rendered, in the camera's image */
    int tiles_x;
    haze_counters *tile_counters;
    atomic_llong pixels_done;
    int64_t pixels_total;
    haze_progress_fn progress;
    void *progress_ctx;
    const uint8_t *trace;       /* coverage: per pixel, 0 = nothing to see; NULL: trace all */
    const float *surface_bound; /* per region pixel, where its rays' surface walks start, or NULL */
    const haze_aov_job *aov;    /* NULL: no AOV layers */
    bool timed;                 /* motion blur: each ray at its own shutter time */
    atomic_bool deep_failed;    /* a pixel's deep samples did not fit in memory */
    haze_render_deep deep;      /* deep output's AOV channels */
} render_job;

static void render_pixel(render_job *job, int x, int y, haze_counters *c)
{
    const haze_render_options *o = job->opts;
    const uint64_t pixel = (uint64_t)y * (uint64_t)job->cam->width + (uint64_t)x;
    double rgb[3] = {0, 0, 0}, alpha = 0.0, z = HUGE_VAL;
    const int spp = job->trace == NULL || job->trace[pixel] ? o->spp : 0;
    c->rays += (uint64_t)(o->spp - spp);
    c->culled_rays += (uint64_t)(o->spp - spp);
    haze_aov_sums aov_sums;
    if (job->aov != NULL)
        haze_aov_sums_clear(&aov_sums);
    haze_deep_samples deep_list = {NULL, 0, 0, 0};
    haze_deep_values deep_values = {NULL, 0, 0, 0};
    const haze_pixel_region *rg = &job->region;
    const size_t i = (size_t)(y - rg->y0) * (size_t)(rg->x1 - rg->x0) + (size_t)(x - rg->x0);
    const double t_skip = job->surface_bound != NULL ? (double)job->surface_bound[i] : -HUGE_VAL;
    haze_ray ray;
    const uint64_t h_pixel = hash_ab(o->seed, pixel);
    for (int s = 0; s < spp; ++s) {
        const uint64_t h_ray = hash_b(h_pixel, (uint64_t)s); /* haze_hash_uniform's, in steps */
        double px = x + 0.5, py = y + 0.5;
        if (o->spp > 1 && !o->pixel_center) {
            px = x + hash_c(h_ray, 1);
            py = y + hash_c(h_ray, 2);
        }
        const double u = hash_c(h_ray, 0);
        const haze_integrator *in = &job->integrator;
        haze_integrator at; /* motion blur: the integrator at this ray's time */
        double time_s = 0.0;
        if (job->timed) {
            /* Stratified over the pixel's rays; its own hash, so nothing else changes. */
            const double xi = ((double)s + hash_c(h_ray, 3)) / (double)o->spp;
            time_s = o->shutter_open_s + (o->shutter_close_s - o->shutter_open_s) * xi;
            haze_integrator_at(in, time_s, &at);
            in = &at;
        }
        haze_camera moved;
        const haze_camera *cam = job->cam;
        if (job->timed && o->camera_at != NULL && o->camera_at(o->camera_ctx, time_s, &moved))
            cam = &moved;
        haze_camera_ray(cam, px, py, &ray);
        haze_ray_result res;
        double t0, t1; /* --near/--far */
        haze_camera_ray_range(cam, &ray, &t0, &t1);
        if (o->deep != NULL) { /* spp 1: one ray */
            haze_render_deep_ray(&job->deep, in, job->aov, o, &ray, t0, t1, u, time_s, &res,
                                 &aov_sums, &deep_list, &deep_values, c);
        } else {
            haze_integrator_ray_from(in, &ray, t0, t1, t_skip, u, &res, c);
            if (job->aov != NULL)
                haze_aov_job_ray(job->aov, &ray, u, time_s, &res, &aov_sums, c);
        }
        for (int ch = 0; ch < 3; ++ch)
            rgb[ch] += (double)res.rgb[ch];
        alpha += (double)res.alpha;
        if (res.t_z >= 0.0) {
            double p[3];
            for (int a = 0; a < 3; ++a)
                p[a] = ray.origin[a] + res.t_z * ray.dir[a];
            const double depth = haze_camera_depth(job->cam, p);
            if (depth < z)
                z = depth;
        }
    }
    const double inv = 1.0 / o->spp;
    job->r[i] = (float)(rgb[0] * inv);
    job->g[i] = (float)(rgb[1] * inv);
    job->b[i] = (float)(rgb[2] * inv);
    job->a[i] = (float)(alpha * inv);
    job->z[i] = z < (double)HAZE_Z_FAR ? (float)z : HAZE_Z_FAR;
    if (job->aov != NULL) /* a culled pixel (spp 0) stores the empty values: 0, T 1 */
        haze_aov_job_store(job->aov, i, &aov_sums, spp);
    if (o->deep != NULL && spp > 0 &&
        !haze_render_deep_store(&job->deep, job->cam, o->deep, &ray, x, y, i, &deep_list,
                                &deep_values))
        atomic_store(&job->deep_failed, true);
    free(deep_list.items);
    free(deep_values.items);
}

static void render_tiles(void *ctx, int64_t begin, int64_t end)
{
    render_job *job = ctx;
    const int ts = job->opts->tile_size;
    for (int64_t t = begin; t < end; ++t) {
        const int tx = (int)(t % job->tiles_x), ty = (int)(t / job->tiles_x);
        haze_counters *c = &job->tile_counters[t];
        memset(c, 0, sizeof *c);
        const haze_pixel_region *rg = &job->region;
        const int x0 = rg->x0 + tx * ts, y0 = rg->y0 + ty * ts;
        const int x1 = x0 + ts < rg->x1 ? x0 + ts : rg->x1;
        const int y1 = y0 + ts < rg->y1 ? y0 + ts : rg->y1;
        long long work = 1; /* a tile's work: its traced pixels, and one for the tile itself */
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                render_pixel(job, x, y, c);
                work += job->trace == NULL || job->trace[(size_t)y * job->cam->width + x];
            }
        const long long done = atomic_fetch_add(&job->pixels_done, work) + work;
        if (job->progress)
            job->progress(job->progress_ctx, done, job->pixels_total);
    }
}

/* What shadow rays use besides the density, made before the image and freed after: directional
 * lights' extent maps (shadow rays end where their column's data ends) and, for cached shadows,
 * one optical depth volume per shadow-casting light. vol is the render's volume with them. */
typedef struct shadow_aids {
    haze_volume vol;
    haze_shadow_extent **extents; /* per light, or NULL */
    haze_light_cache **caches;    /* per light, or NULL */
    int light_count;
    haze_counters counters; /* the caches' shadow rays */
} shadow_aids;

static void shadow_aids_free(shadow_aids *a)
{
    for (int i = 0; i < a->light_count; ++i) {
        if (a->extents != NULL)
            haze_shadow_extent_destroy(a->extents[i]);
        if (a->caches != NULL)
            haze_light_cache_destroy(a->caches[i]);
    }
    free(a->extents);
    free(a->caches);
}

static haze_status shadow_aids_build(shadow_aids *a, const haze_volume *vol, const haze_camera *cam,
                                     const haze_render_options *opts, const haze_executor *ex,
                                     haze_error *err)
{
    memset(a, 0, sizeof *a);
    a->vol = *vol;
    a->light_count = vol->light_count;
    /* A surface occludes where no density is: no extent maps with one (a cache's shadow rays
     * see the surface, so its opaque depth is cached with the fog's). */
    const bool lit = haze_volume_scatters(vol) && vol->density != NULL;
    if (lit && vol->shadow_extent == NULL && vol->surface == NULL) {
        a->extents = calloc((size_t)vol->light_count, sizeof *a->extents);
        if (a->extents == NULL)
            return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "render: out of memory");
        for (int i = 0; i < vol->light_count; ++i)
            if (vol->lights[i].type == HAZE_LIGHT_DIRECTIONAL) {
                const haze_status s = haze_shadow_extent_build(
                    haze_motion_moves(vol->motion) ? vol->motion->reach[0] : vol->density,
                    vol->lights[i].direction, &a->extents[i], err);
                if (s != HAZE_OK)
                    return s;
            }
        a->vol.shadow_extent = (const haze_shadow_extent *const *)a->extents;
    }
    if (opts->shadows == HAZE_SHADOWS_CACHED && vol->light_cache == NULL && lit) {
        a->caches = calloc((size_t)vol->light_count, sizeof *a->caches);
        if (a->caches == NULL)
            return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "render: out of memory");
        int factor;
        uint64_t max_voxels;
        haze_light_cache_budget(cam, opts, &factor, &max_voxels);
        struct timespec t0, t1;
        timespec_get(&t0, TIME_UTC);
        for (int i = 0; i < vol->light_count; ++i) {
            if (vol->lights[i].type == HAZE_LIGHT_AMBIENT)
                continue;
            const haze_status s =
                haze_light_cache_build(&a->vol, i, &opts->integrate, factor, max_voxels, ex,
                                       &a->caches[i], &a->counters, NULL, err);
            if (s != HAZE_OK)
                return s;
        }
        timespec_get(&t1, TIME_UTC);
        const double ns = ((double)t1.tv_sec - (double)t0.tv_sec) * 1e9 +
                          ((double)t1.tv_nsec - (double)t0.tv_nsec);
        a->counters.light_cache_build_ns += ns > 0.0 ? (uint64_t)ns : 0;
        a->vol.light_cache = (const haze_light_cache *const *)a->caches;
    }
    return HAZE_OK;
}

haze_status haze_render(const haze_volume *vol, const haze_camera *cam,
                        const haze_render_options *opts, const haze_executor *ex, haze_image *img,
                        haze_counters *counters, haze_progress_fn progress, void *progress_ctx,
                        haze_error *err)
{
    if (opts->spp < 1)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "render: spp must be at least 1 (got %d)",
                         opts->spp);
    if (!(opts->integrate.step_voxels > 0.0) || !isfinite(opts->integrate.step_voxels))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "render: step must be a positive number of voxels");
    if (opts->tile_size < 1)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "render: tile size must be positive");
    if (opts->deep != NULL &&
        (opts->spp != 1 || opts->integrate.estimator == HAZE_ESTIMATOR_RATIO ||
         opts->deep->width != cam->width || opts->deep->height != cam->height ||
         !haze_pixel_region_is_whole(&opts->region)))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "render: deep output needs spp 1, an estimator other than ratio, the "
                         "camera's size and no region");
    const bool timed = opts->shutter_open_s < opts->shutter_close_s;
    if (!(isfinite(opts->shutter_open_s) && isfinite(opts->shutter_close_s)) ||
        opts->shutter_open_s > opts->shutter_close_s)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "render: the shutter opens at %g s, after it closes at %g s",
                         opts->shutter_open_s, opts->shutter_close_s);
    if (haze_motion_moves(vol->motion) && (opts->shutter_open_s < vol->motion->open_s ||
                                           opts->shutter_close_s > vol->motion->close_s))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "render: the shutter [%g, %g] s is wider than the motion's [%g, %g] s",
                         opts->shutter_open_s, opts->shutter_close_s, vol->motion->open_s,
                         vol->motion->close_s);
    if (haze_motion_moves(vol->motion) && timed && opts->shadows == HAZE_SHADOWS_CACHED &&
        haze_volume_scatters(vol))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "render: cached shadows hold one instant and cannot follow motion blur; "
                         "use marched shadows");
    haze_pixel_region rg = opts->region;
    if (haze_pixel_region_is_whole(&rg)) {
        rg.x1 = cam->width;
        rg.y1 = cam->height;
    } else if (rg.x0 < 0 || rg.y0 < 0 || rg.x0 >= rg.x1 || rg.y0 >= rg.y1 || rg.x1 > cam->width ||
               rg.y1 > cam->height) {
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "render: region %d,%d,%d,%d is empty or not inside the %dx%d image", rg.x0,
                         rg.y0, rg.x1, rg.y1, cam->width, cam->height);
    }
    if (img->width != rg.x1 - rg.x0 || img->height != rg.y1 - rg.y0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "render: image is %dx%d, camera %dx%d%s",
                         img->width, img->height, rg.x1 - rg.x0, rg.y1 - rg.y0,
                         haze_pixel_region_is_whole(&opts->region) ? "" : " in its region");
    render_job job;
    memset(&job, 0, sizeof job);
    job.region = rg;
    job.timed = timed;
    job.cam = cam;
    job.opts = opts;
    job.r = haze_image_channel(img, "R");
    job.g = haze_image_channel(img, "G");
    job.b = haze_image_channel(img, "B");
    job.a = haze_image_channel(img, "A");
    job.z = haze_image_channel(img, "Z");
    if (!job.r || !job.g || !job.b || !job.a || !job.z)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "render: image needs channels R, G, B, A and Z");
    const int ts = opts->tile_size;
    job.tiles_x = (rg.x1 - rg.x0 + ts - 1) / ts;
    const int tiles_y = (rg.y1 - rg.y0 + ts - 1) / ts;
    const int64_t tiles = (int64_t)job.tiles_x * tiles_y;
    job.tile_counters = calloc((size_t)tiles, sizeof *job.tile_counters);
    if (job.tile_counters == NULL)
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "render: out of memory");
    atomic_init(&job.pixels_done, 0);
    atomic_init(&job.deep_failed, false);
    job.pixels_total = (int64_t)(rg.x1 - rg.x0) * (rg.y1 - rg.y0);
    job.progress = progress;
    job.progress_ctx = progress_ctx;

    shadow_aids aids;
    const haze_status s = shadow_aids_build(&aids, vol, cam, opts, ex, err);
    if (s != HAZE_OK) {
        shadow_aids_free(&aids);
        free(job.tile_counters);
        return s;
    }
    haze_integrator_init(&job.integrator, &aids.vol, &opts->integrate);
    haze_aov_job *aov = NULL;
    if (opts->aovs.kinds != 0) {
        aov = malloc(sizeof *aov);
        const haze_status as = aov == NULL
                                   ? haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "render: out of memory")
                                   : haze_aov_job_init(aov, &aids.vol, opts, cam, img, err);
        if (as != HAZE_OK) {
            free(aov);
            shadow_aids_free(&aids);
            free(job.tile_counters);
            return as;
        }
        job.aov = aov;
    }
    const haze_status ds = haze_render_deep_init(&job.deep, opts->deep, aov, img, err);
    if (ds != HAZE_OK) {
        free(aov);
        shadow_aids_free(&aids);
        free(job.tile_counters);
        return ds;
    }
    /* Where each pixel's surface walks can start; not for a moving eye or a blurred volume. */
    float *bound = NULL;
    bool whole = false; /* and where it is infinite, no surface */
    if (aids.vol.surface != NULL && aids.vol.surface->index != NULL && !timed)
        bound = haze_surface_depth_bound(aids.vol.surface->index, cam, rg.x0, rg.y0, rg.x1, rg.y1,
                                         ex, &whole);
    job.surface_bound = bound;
    uint8_t *trace = haze_render_coverage_mask(&aids.vol, cam, opts, whole ? bound : NULL, &rg);
    job.trace = trace;
    /* Progress counts work, not pixels: culled pixels cost next to nothing, so counting them
     * would make the first tiles (often culled borders) promise too early an end. */
    job.pixels_total = tiles;
    for (size_t i = 0; i < (size_t)cam->width * (size_t)cam->height; ++i)
        job.pixels_total += trace == NULL || trace[i];
    haze_executor_run(ex, tiles, 1, render_tiles, &job);
    free(trace);
    free(bound);
    free(aov);
    if (counters) {
        *counters = aids.counters;
        for (int64_t t = 0; t < tiles; ++t)
            haze_counters_add(counters, &job.tile_counters[t]);
    }
    shadow_aids_free(&aids);
    free(job.tile_counters);
    if (atomic_load(&job.deep_failed))
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "render: out of memory for deep samples");
    return HAZE_OK;
}
