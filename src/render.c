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

/* ---- Screen coverage ------------------------------------------------------------------------
 * A primary ray that misses the reach of every stored value sees a field of 0 all along: sparse
 * traversal would walk it to emit only EMPTY spans. Before the image, every lower node's
 * superblock field boxes (or the nodes' own boxes, when superblocks are many) and the non-zero
 * 128^3 and root tiles, grown by the filter's reach, are projected to the screen; pixels no box
 * covers (with a pixel's margin) are not traced. A superblock's box holds its own values' reach
 * within it, so grown by one voxel it holds all of their reach. Off for
 * dense traversal (it samples everything, as a reference), tricubic filtering (its EMPTY spans
 * are sampled), a non-zero background, and when a box reaches behind the eye plane. */

typedef struct coverage {
    const haze_camera *cam;
    uint8_t *mask; /* per pixel: 1 = trace */
    bool all;      /* a box reached behind the eye: trace everything */
} coverage;

/* Marks the pixels the index box [lo, hi] of tree can reach. */
static void cover_box(coverage *cv, const haze_tree *tree, const double lo[3], const double hi[3])
{
    const haze_camera *cam = cv->cam;
    double x0 = HUGE_VAL, x1 = -HUGE_VAL, y0 = HUGE_VAL, y1 = -HUGE_VAL, deepest = -HUGE_VAL;
    int behind = 0;
    for (int c = 0; c < 8; ++c) {
        const double q[3] = {c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]};
        double w[3];
        haze_affine_point((const double(*)[4])tree->index_to_world, q, w);
        deepest = fmax(deepest, haze_camera_depth(cam, w));
        double px, py;
        if (!haze_camera_project(cam, w, &px, &py) || !isfinite(px) || !isfinite(py)) {
            behind++;
            continue;
        }
        x0 = fmin(x0, px);
        x1 = fmax(x1, px);
        y0 = fmin(y0, py);
        y1 = fmax(y1, py);
    }
    /* Wholly behind the eye plane: no ray reaches it, unless it touches the eye plane. */
    if (behind == 8 && cam->projection == HAZE_PROJECTION_PERSPECTIVE && deepest < 0.0)
        return;
    if (behind > 0) {
        cv->all = true;
        return;
    }
    const double W = cam->width, H = cam->height;
    if (x1 < -1.0 || y1 < -1.0 || x0 > W + 1.0 || y0 > H + 1.0)
        return;
    const int ix0 = x0 < 1.0 ? 0 : (int)x0 - 1, iy0 = y0 < 1.0 ? 0 : (int)y0 - 1;
    const int ix1 = x1 >= W - 1.0 ? cam->width - 1 : (int)x1 + 1;
    const int iy1 = y1 >= H - 1.0 ? cam->height - 1 : (int)y1 + 1;
    for (int y = iy0; y <= iy1; ++y)
        memset(cv->mask + (size_t)y * (size_t)cam->width + (size_t)ix0, 1, (size_t)(ix1 - ix0 + 1));
}

/* The boxes of one tree, grown by `reach` voxels. */
static void cover_tree(coverage *cv, const haze_tree *tree, double reach)
{
    if (tree == NULL)
        return;
    if (tree->background != 0.0f) {
        cv->all = true;
        return;
    }
    const uint64_t pixels = (uint64_t)cv->cam->width * (uint64_t)cv->cam->height;
    const bool super = (uint64_t)tree->lower_count * 64u <= pixels / 4u + 64u;
    for (uint32_t i = 0; i < tree->lower_count && !cv->all; ++i) {
        const haze_lower *l = &tree->lowers[i];
        for (uint32_t sb = 0; sb < (super ? 64u : 1u); ++sb) {
            const int8_t *slo = l->super_lo[sb], *shi = l->super_hi[sb];
            double lo[3], hi[3];
            bool empty = false;
            for (int a = 0; a < 3; ++a) {
                const double o = (double)l->origin[a];
                if (super) {
                    const uint32_t b =
                        a == 0 ? (sb >> 4) & 3u : (a == 1 ? (sb >> 2) & 3u : sb & 3u);
                    lo[a] = o + 32.0 * b + slo[a] - reach;
                    hi[a] = o + 32.0 * b + shi[a] + reach;
                    empty = empty || slo[a] > shi[a];
                } else {
                    lo[a] = o + l->field_lo[a] - reach;
                    hi[a] = o + l->field_hi[a] + reach;
                    empty = empty || l->field_lo[a] > l->field_hi[a];
                }
            }
            if (!empty)
                cover_box(cv, tree, lo, hi);
        }
    }
    for (uint32_t i = 0; i < tree->upper_count && !cv->all; ++i) {
        const haze_upper *u = &tree->uppers[i];
        for (uint32_t n = 0; n < HAZE_UPPER_SIZE && !cv->all; ++n) {
            if (haze_mask_on(u->child_mask, n) || u->slots[n].value == 0.0f)
                continue;
            const uint32_t b[3] = {n >> 10, (n >> 5) & 31u, n & 31u};
            double lo[3], hi[3];
            for (int a = 0; a < 3; ++a) {
                lo[a] = (double)u->origin[a] + 128.0 * b[a] - 1.0 - reach;
                hi[a] = (double)u->origin[a] + 128.0 * b[a] + 128.0 + reach;
            }
            cover_box(cv, tree, lo, hi);
        }
    }
    for (uint32_t r = 0; r < tree->root_count && !cv->all; ++r) {
        const haze_root_entry *e = &tree->roots[r];
        if (e->child != HAZE_NO_CHILD || e->value == 0.0f)
            continue;
        double lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = (double)e->origin[a] - 1.0 - reach;
            hi[a] = (double)e->origin[a] + 4096.0 + reach;
        }
        cover_box(cv, tree, lo, hi);
    }
}

/* The boxes a surface can be hit in (its index's straddling 32^3 superblocks, or per lower node
 * their union when there are many; straddling tiles), grown by `reach` voxels. */
static void cover_surface(coverage *cv, const haze_surface_index *ix, double reach)
{
    const haze_tree *tree = ix->tree;
    const uint64_t pixels = (uint64_t)cv->cam->width * (uint64_t)cv->cam->height;
    const bool super = (uint64_t)tree->lower_count * 64u <= pixels / 4u + 64u;
    for (uint32_t i = 0; i < tree->lower_count && !cv->all; ++i) {
        const haze_lower *l = &tree->lowers[i];
        const uint64_t straddle = ix->lowers[i].super_straddle;
        double ulo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, uhi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
        for (uint32_t sb = 0; sb < 64; ++sb) {
            if (!(straddle >> sb & 1u))
                continue;
            const uint32_t b[3] = {sb >> 4, (sb >> 2) & 3u, sb & 3u};
            double lo[3], hi[3];
            for (int a = 0; a < 3; ++a) {
                lo[a] = (double)l->origin[a] + 32.0 * b[a] - reach;
                hi[a] = (double)l->origin[a] + 32.0 * b[a] + 32.0 + reach;
                ulo[a] = fmin(ulo[a], lo[a]);
                uhi[a] = fmax(uhi[a], hi[a]);
            }
            if (super)
                cover_box(cv, tree, lo, hi);
        }
        if (!super && straddle != 0)
            cover_box(cv, tree, ulo, uhi);
    }
    for (uint32_t i = 0; i < tree->upper_count && !cv->all; ++i) {
        const haze_upper *u = &tree->uppers[i];
        for (uint32_t n = 0; n < HAZE_UPPER_SIZE && !cv->all; ++n) {
            if (haze_mask_on(u->child_mask, n) || !haze_mask_on(ix->uppers[i].straddle, n))
                continue;
            const uint32_t b[3] = {n >> 10, (n >> 5) & 31u, n & 31u};
            double lo[3], hi[3];
            for (int a = 0; a < 3; ++a) {
                lo[a] = (double)u->origin[a] + 128.0 * b[a] - reach;
                hi[a] = (double)u->origin[a] + 128.0 * b[a] + 128.0 + reach;
            }
            cover_box(cv, tree, lo, hi);
        }
    }
    for (uint32_t r = 0; r < ix->root_count && !cv->all; ++r) {
        const haze_surface_root_block *rb = &ix->roots[r];
        if (!rb->straddle || (rb->entry >= 0 && tree->roots[rb->entry].child != HAZE_NO_CHILD))
            continue;
        double lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = (double)rb->origin[a] - reach;
            hi[a] = (double)rb->origin[a] + 4096.0 + reach;
        }
        cover_box(cv, tree, lo, hi);
    }
    if (ix->outside_side == 0) /* the background is on the surface: no bound */
        cv->all = true;
}

/* The pixels to trace, or NULL for all of them (coverage off, or out of memory). bound is the
 * surface's depth bound over the region rg when it holds the whole surface, or NULL. */
static uint8_t *coverage_mask(const haze_volume *vol, const haze_camera *cam,
                              const haze_render_options *opts, const float *bound,
                              const haze_pixel_region *rg)
{
    const bool surface = vol->surface != NULL && vol->surface->index != NULL;
    if (vol->density == NULL && !surface)
        return NULL;
    if (vol->density != NULL && (opts->integrate.traversal == HAZE_TRAVERSAL_DENSE ||
                                 opts->integrate.filter == HAZE_FILTER_TRICUBIC))
        return NULL;
    if (opts->camera_at != NULL && opts->shutter_open_s < opts->shutter_close_s)
        return NULL; /* a moving camera sees what its first position does not */
    coverage cv = {cam, calloc((size_t)cam->width * (size_t)cam->height, 1), false};
    if (cv.mask == NULL)
        return NULL;
    /* A value reaches one voxel (trilinear, nearest); one more voxel for rounding. Blurred, the
     * grids reach as far as their motion's reach trees. */
    const double reach = 1.0;
    const haze_motion *m = haze_motion_moves(vol->motion) ? vol->motion : NULL;
    cover_tree(&cv, m != NULL ? m->reach[0] : vol->density, reach);
    cover_tree(&cv, m != NULL && m->reach[1] != NULL ? m->reach[1] : vol->temperature, reach);
    cover_tree(&cv, m != NULL && m->reach[2] != NULL ? m->reach[2] : vol->emission, reach);
    if (surface && bound != NULL) { /* the surface's pixels: those its bound reaches */
        const int w = rg->x1 - rg->x0;
        for (int y = rg->y0; y < rg->y1; ++y)
            for (int x = rg->x0; x < rg->x1; ++x)
                if (isfinite(bound[(size_t)(y - rg->y0) * (size_t)w + (size_t)(x - rg->x0)]))
                    cv.mask[(size_t)y * (size_t)cam->width + (size_t)x] = 1;
    } else if (surface) { /* rays that meet no straddling block see no surface */
        cover_surface(&cv, vol->surface->index, reach);
    }
    if (cv.all) {
        free(cv.mask);
        return NULL;
    }
    return cv.mask;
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
    uint8_t *trace = coverage_mask(&aids.vol, cam, opts, whole ? bound : NULL, &rg);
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
