/* Per-light optical depth volumes. See light_cache.h. */
#include "haze/light_cache.h"

#include "haze/shadow_extent.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

/* A fine (density) index box whose points may see density: [lo, hi] per axis, inclusive. */
typedef struct region {
    int64_t lo[3], hi[3];
} region;

typedef struct regions {
    region *items;
    size_t count, cap;
} regions;

static bool push(void *ctx, const int64_t lo[3], const int64_t hi[3])
{
    regions *r = ctx;
    if (r->count == r->cap) {
        const size_t cap = r->cap ? r->cap * 2 : 1024;
        region *grown = realloc(r->items, cap * sizeof *grown);
        if (grown == NULL)
            return false;
        r->items = grown;
        r->cap = cap;
    }
    region *g = &r->items[r->count++];
    memcpy(g->lo, lo, sizeof g->lo);
    memcpy(g->hi, hi, sizeof g->hi);
    return true;
}

static bool collect(const haze_tree *t, regions *r)
{
    return haze_tree_field_regions(t, push, r);
}

static int64_t floor_div(int64_t x, int64_t f)
{
    return x >= 0 ? x / f : -((-x + f - 1) / f);
}

/* Cache voxels a region needs at factor f: floor(lo/f) .. floor(hi/f) + 1 (the trilinear
 * footprint of the coarse lookup). */
static void coarse_range(const region *g, int64_t f, int64_t lo[3], int64_t hi[3])
{
    for (int a = 0; a < 3; ++a) {
        lo[a] = floor_div(g->lo[a], f);
        hi[a] = floor_div(g->hi[a], f) + 1;
    }
}

typedef struct key3 {
    int64_t v[3];
} key3;

static int key_cmp(const void *a, const void *b)
{
    const key3 *x = a, *y = b;
    for (int i = 0; i < 3; ++i)
        if (x->v[i] != y->v[i])
            return x->v[i] < y->v[i] ? -1 : 1;
    return 0;
}

/* Distinct cache leaves the regions need at factor f; stops counting past `limit` (returns
 * limit + 1 then). -1 when out of memory. */
static int64_t count_leaves(const regions *r, int64_t f, int64_t limit)
{
    size_t cap = 4096, n = 0;
    key3 *keys = malloc(cap * sizeof *keys);
    if (keys == NULL)
        return -1;
    for (size_t i = 0; i < r->count; ++i) {
        int64_t lo[3], hi[3];
        coarse_range(&r->items[i], f, lo, hi);
        for (int64_t x = floor_div(lo[0], 8); x <= floor_div(hi[0], 8); ++x)
            for (int64_t y = floor_div(lo[1], 8); y <= floor_div(hi[1], 8); ++y)
                for (int64_t z = floor_div(lo[2], 8); z <= floor_div(hi[2], 8); ++z) {
                    if (n == cap) {
                        /* Compact before growing: most keys repeat across neighboring leaves. */
                        qsort(keys, n, sizeof *keys, key_cmp);
                        size_t u = 0;
                        for (size_t k = 0; k < n; ++k)
                            if (u == 0 || key_cmp(&keys[u - 1], &keys[k]) != 0)
                                keys[u++] = keys[k];
                        n = u;
                        if ((int64_t)n > limit) {
                            free(keys);
                            return limit + 1;
                        }
                        if (n * 2 > cap) {
                            key3 *grown = realloc(keys, cap * 2 * sizeof *keys);
                            if (grown == NULL) {
                                free(keys);
                                return -1;
                            }
                            keys = grown;
                            cap *= 2;
                        }
                    }
                    keys[n].v[0] = x;
                    keys[n].v[1] = y;
                    keys[n].v[2] = z;
                    ++n;
                }
    }
    qsort(keys, n, sizeof *keys, key_cmp);
    int64_t u = 0;
    for (size_t k = 0; k < n; ++k)
        if (k == 0 || key_cmp(&keys[k - 1], &keys[k]) != 0)
            ++u;
    free(keys);
    return u;
}

typedef struct fill_job {
    const haze_volume *vol;
    haze_medium shadow; /* the shadow rays', per unit absorption */
    const haze_light *light;
    const haze_shadow_extent *extent; /* the light's, or NULL */
    haze_tree_builder *b;
    double f;
    atomic_uint_fast64_t samples, nodes, rays;
} fill_job;

static void fill_leaves(void *ctx, int64_t begin, int64_t end)
{
    fill_job *job = ctx;
    const double(*m)[4] = job->vol->density->index_to_world;
    haze_counters c;
    memset(&c, 0, sizeof c);
    for (int64_t i = begin; i < end; ++i) {
        haze_leaf *leaf = haze_tree_builder_leaf(job->b, (uint32_t)i);
        for (uint32_t n = 0; n < HAZE_LEAF_SIZE; ++n) {
            const double idx[3] = {(leaf->origin[0] + (int32_t)(n >> 6)) * job->f,
                                   (leaf->origin[1] + (int32_t)((n >> 3) & 7u)) * job->f,
                                   (leaf->origin[2] + (int32_t)(n & 7u)) * job->f};
            double p[3];
            haze_affine_point(m, idx, p);
            haze_ray ray;
            double dist;
            memcpy(ray.origin, p, sizeof p);
            if (!haze_light_toward(job->light, p, ray.dir, &dist)) {
                leaf->values[n] = 0.0f; /* at the light itself */
                continue;
            }
            double reach = HUGE_VAL; /* where the light's extent map says the data ends */
            if (job->extent != NULL) {
                reach = haze_shadow_extent_reach(job->extent, p);
                if (!(reach > 0.0)) {
                    leaf->values[n] = 0.0f; /* nothing toward the light */
                    continue;
                }
            }
            haze_ray_result res;
            haze_medium_shadow_ray(&job->shadow, &ray, 0.0, dist, reach, 0.5, &res, &c);
            const double tau = res.optical_depth[0];
            leaf->values[n] = isfinite(tau) && tau < 3.0e38 ? (float)tau : 3.0e38f;
        }
        for (int w = 0; w < HAZE_LEAF_SIZE / 64; ++w)
            haze_tree_builder_leaf_mask(job->b, leaf)[w] = ~UINT64_C(0);
    }
    atomic_fetch_add(&job->samples, c.samples);
    atomic_fetch_add(&job->nodes, c.nodes_visited);
    atomic_fetch_add(&job->rays, c.rays);
}

/* The cache factor: the power of two from factor on, doubled until the cache's leaves fit in
 * max_voxels (0: 2^26) or it reaches 4096; -1 when out of memory. */
static int64_t cache_factor(const regions *r, int factor, uint64_t max_voxels)
{
    int64_t f = 1;
    while (f < factor)
        f *= 2;
    const int64_t limit = (int64_t)((max_voxels ? max_voxels : (uint64_t)1 << 26) / HAZE_LEAF_SIZE);
    for (;;) {
        const int64_t n = count_leaves(r, f, limit);
        if (n < 0)
            return -1;
        if (n <= limit || f >= 4096)
            return f;
        f *= 2;
    }
}

/* Adds a leaf for every cache block the regions cover at factor f; *leaves is their count. */
static haze_status add_leaves(haze_tree_builder *b, const regions *r, int64_t f, uint32_t *leaves,
                              haze_error *err)
{
    haze_status s = HAZE_OK;
    for (size_t i = 0; s == HAZE_OK && i < r->count; ++i) {
        int64_t lo[3], hi[3];
        coarse_range(&r->items[i], f, lo, hi);
        for (int64_t x = floor_div(lo[0], 8) * 8; s == HAZE_OK && x <= hi[0]; x += 8)
            for (int64_t y = floor_div(lo[1], 8) * 8; s == HAZE_OK && y <= hi[1]; y += 8)
                for (int64_t z = floor_div(lo[2], 8) * 8; s == HAZE_OK && z <= hi[2]; z += 8) {
                    const int32_t o[3] = {(int32_t)x, (int32_t)y, (int32_t)z};
                    uint32_t index = 0;
                    s = haze_tree_builder_add_leaf(b, o, &index, err);
                    if (s == HAZE_OK && index + 1 > *leaves)
                        *leaves = index + 1;
                }
    }
    return s;
}

haze_status haze_light_cache_build(const haze_volume *vol, int light,
                                   const haze_integrate_options *opts, int factor,
                                   uint64_t max_voxels, const haze_executor *ex, haze_tree **out,
                                   haze_counters *counters, haze_light_cache_info *info,
                                   haze_error *err)
{
    *out = NULL;
    if (light < 0 || light >= vol->light_count || vol->lights[light].type == HAZE_LIGHT_AMBIENT)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "light cache: light %d casts no shadow", light);
    if (factor < 1)
        factor = 1;
    regions r = {NULL, 0, 0};
    if (!collect(vol->density, &r)) {
        free(r.items);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "light cache: out of memory");
    }
    const int64_t f = cache_factor(&r, factor, max_voxels);
    if (f < 0) {
        free(r.items);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "light cache: out of memory");
    }
    haze_tree_builder *b = NULL;
    haze_status s = haze_tree_builder_create(0.0f, &b, err);
    uint32_t leaves = 0;
    if (s == HAZE_OK)
        s = add_leaves(b, &r, f, &leaves, err);
    free(r.items);
    if (s == HAZE_OK) {
        double m[4][4];
        const double(*src)[4] = vol->density->index_to_world;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j)
                m[i][j] = j < 3 ? src[i][j] * (double)f : src[i][j];
        s = haze_tree_builder_set_transform(b, (const double(*)[4])m, err);
    }
    if (s != HAZE_OK) {
        haze_tree_builder_destroy(b);
        return s;
    }
    fill_job job;
    memset(&job, 0, sizeof job);
    job.vol = vol;
    job.light = &vol->lights[light];
    job.extent = vol->shadow_extent != NULL ? vol->shadow_extent[light] : NULL;
    job.b = b;
    job.f = (double)f;
    haze_volume sv;
    haze_integrate_options so;
    haze_shadow_setup(vol, opts, &sv, &so);
    sv.material.absorption[0] = sv.material.absorption[1] = sv.material.absorption[2] =
        1.0f; /* tau per unit absorption */
    if (so.estimator == HAZE_ESTIMATOR_RATIO)
        so.estimator = HAZE_ESTIMATOR_EXACT; /* a cache wants no noise */
    haze_medium_init(&job.shadow, &sv, &so, true);
    atomic_init(&job.samples, 0);
    atomic_init(&job.nodes, 0);
    atomic_init(&job.rays, 0);
    haze_executor_run(ex, leaves, 16, fill_leaves, &job);
    haze_tree_builder_set_meta(b, "light_cache", "float", HAZE_GRID_FOG_VOLUME);
    s = haze_tree_builder_finish(b, ex, out, err);
    if (s != HAZE_OK)
        return s;
    if (counters) {
        counters->shadow_samples += atomic_load(&job.samples);
        counters->nodes_visited += atomic_load(&job.nodes);
        counters->shadow_rays += atomic_load(&job.rays);
    }
    if (info) {
        info->factor = (int)f;
        info->voxels = (uint64_t)leaves * HAZE_LEAF_SIZE;
        info->leaves = leaves;
    }
    return HAZE_OK;
}
