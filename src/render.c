/* Image rendering: tiles in parallel through the caller's executor. */
#include "haze/render.h"

#include "haze/light_cache.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

static uint64_t mix64(uint64_t x)
{
    /* splitmix64's finalizer: a bijection with good avalanche. */
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    x ^= x >> 31;
    return x;
}

double haze_hash_uniform(uint64_t seed, uint64_t a, uint64_t b, uint64_t c)
{
    uint64_t h = mix64(seed + 0x9e3779b97f4a7c15ull);
    h = mix64(h ^ (a + 0x632be59bd9b4e019ull));
    h = mix64(h ^ (b + 0x85ebca77c2b2ae63ull));
    h = mix64(h ^ (c + 0x27d4eb2f165667c5ull));
    return (double)(h >> 11) * (1.0 / 9007199254740992.0);
}

typedef struct render_job {
    const haze_volume *vol;
    const haze_camera *cam;
    const haze_render_options *opts;
    float *r, *g, *b, *a, *z;
    int tiles_x;
    haze_counters *tile_counters;
    atomic_llong pixels_done;
    int64_t pixels_total;
    haze_progress_fn progress;
    void *progress_ctx;
} render_job;

static void render_pixel(render_job *job, int x, int y, haze_counters *c)
{
    const haze_render_options *o = job->opts;
    const uint64_t pixel = (uint64_t)y * (uint64_t)job->cam->width + (uint64_t)x;
    double rgb[3] = {0, 0, 0}, alpha = 0.0, z = HUGE_VAL;
    for (int s = 0; s < o->spp; ++s) {
        double px = x + 0.5, py = y + 0.5;
        if (o->spp > 1 && !o->pixel_center) {
            px = x + haze_hash_uniform(o->seed, pixel, (uint64_t)s, 1);
            py = y + haze_hash_uniform(o->seed, pixel, (uint64_t)s, 2);
        }
        const double u = haze_hash_uniform(o->seed, pixel, (uint64_t)s, 0);
        haze_ray ray;
        haze_camera_ray(job->cam, px, py, &ray);
        haze_ray_result res;
        haze_integrate_ray(job->vol, &o->integrate, &ray, 0.0, HUGE_VAL, u, &res, c);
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
    const size_t i = (size_t)pixel;
    job->r[i] = (float)(rgb[0] * inv);
    job->g[i] = (float)(rgb[1] * inv);
    job->b[i] = (float)(rgb[2] * inv);
    job->a[i] = (float)(alpha * inv);
    job->z[i] = z < (double)HAZE_Z_FAR ? (float)z : HAZE_Z_FAR;
}

static void render_tiles(void *ctx, int64_t begin, int64_t end)
{
    render_job *job = ctx;
    const int ts = job->opts->tile_size;
    for (int64_t t = begin; t < end; ++t) {
        const int tx = (int)(t % job->tiles_x), ty = (int)(t / job->tiles_x);
        haze_counters *c = &job->tile_counters[t];
        memset(c, 0, sizeof *c);
        const int x0 = tx * ts, y0 = ty * ts;
        const int x1 = x0 + ts < job->cam->width ? x0 + ts : job->cam->width;
        const int y1 = y0 + ts < job->cam->height ? y0 + ts : job->cam->height;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x)
                render_pixel(job, x, y, c);
        const long long done =
            atomic_fetch_add(&job->pixels_done, (long long)(x1 - x0) * (y1 - y0)) +
            (long long)(x1 - x0) * (y1 - y0);
        if (job->progress)
            job->progress(job->progress_ctx, done, job->pixels_total);
    }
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
    if (img->width != cam->width || img->height != cam->height)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "render: image is %dx%d, camera %dx%d",
                         img->width, img->height, cam->width, cam->height);
    render_job job;
    memset(&job, 0, sizeof job);
    job.vol = vol;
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
    job.tiles_x = (cam->width + ts - 1) / ts;
    const int tiles_y = (cam->height + ts - 1) / ts;
    const int64_t tiles = (int64_t)job.tiles_x * tiles_y;
    job.tile_counters = calloc((size_t)tiles, sizeof *job.tile_counters);
    if (job.tile_counters == NULL)
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "render: out of memory");
    atomic_init(&job.pixels_done, 0);
    job.pixels_total = (int64_t)cam->width * cam->height;
    job.progress = progress;
    job.progress_ctx = progress_ctx;
    /* Cached shadows: one optical depth volume per shadow-casting light, built up front. */
    haze_counters cache_counters;
    memset(&cache_counters, 0, sizeof cache_counters);
    haze_volume cached = *vol;
    haze_tree **caches = NULL;
    if (opts->shadows == HAZE_SHADOWS_CACHED && vol->light_cache == NULL &&
        vol->material.model == HAZE_MODEL_SINGLE_SCATTER && vol->light_count > 0) {
        caches = calloc((size_t)vol->light_count, sizeof *caches);
        if (caches == NULL) {
            free(job.tile_counters);
            return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "render: out of memory");
        }
        for (int i = 0; i < vol->light_count; ++i) {
            if (vol->lights[i].type == HAZE_LIGHT_AMBIENT)
                continue;
            /* The cache costs one shadow ray per voxel: keep it at most about one per primary
             * ray (the factor grows until it fits), so building it never dominates the image. */
            uint64_t budget = (uint64_t)cam->width * (uint64_t)cam->height * (uint64_t)opts->spp;
            if (budget < (1u << 18))
                budget = 1u << 18;
            const bool automatic = opts->light_cache_factor <= 0;
            const haze_status s = haze_light_cache_build(
                vol, i, &opts->integrate, automatic ? 2 : opts->light_cache_factor,
                automatic ? budget : (uint64_t)1 << 26, ex, &caches[i], &cache_counters, NULL, err);
            if (s != HAZE_OK) {
                for (int j = 0; j < vol->light_count; ++j)
                    haze_tree_destroy(caches[j]);
                free(caches);
                free(job.tile_counters);
                return s;
            }
        }
        cached.light_cache = (const haze_tree *const *)caches;
        job.vol = &cached;
    }
    haze_executor_run(ex, tiles, 1, render_tiles, &job);
    if (counters) {
        *counters = cache_counters;
        for (int64_t t = 0; t < tiles; ++t)
            haze_counters_add(counters, &job.tile_counters[t]);
    }
    if (caches) {
        for (int j = 0; j < vol->light_count; ++j)
            haze_tree_destroy(caches[j]);
        free(caches);
    }
    free(job.tile_counters);
    return HAZE_OK;
}
