/* Per-light optical depth volumes: where the cache lies and how it is built. See light_cache.h. */
#include "haze/light_cache.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "haze/shadow_extent.h"
#include "light_cache_sweep.h"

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

/* Where the cache lies: its index-to-world map, the map from density index to cache index, and
 * how many cache voxels each region's box is grown by beyond its trilinear footprint. */
typedef struct frame {
    double index_to_world[4][4];
    double density_to_cache[4][4];
    int64_t grow;
} frame;

static void mat_mul(const double a[4][4], const double b[4][4], double out[4][4])
{
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            double s = 0.0;
            for (int k = 0; k < 4; ++k)
                s += a[i][k] * b[k][j];
            out[i][j] = s;
        }
}

/* The inverse of an affine map (last row 0 0 0 1); false when singular. */
static bool affine_inverse(const double m[4][4], double out[4][4])
{
    const double a = m[0][0], b = m[0][1], c = m[0][2], d = m[1][0], e = m[1][1], f = m[1][2],
                 g = m[2][0], h = m[2][1], i = m[2][2];
    const double A = e * i - f * h, B = f * g - d * i, C = d * h - e * g;
    const double det = a * A + b * B + c * C;
    if (!(fabs(det) > 0.0) || !isfinite(det))
        return false;
    const double r[3][3] = {{A, c * h - b * i, b * f - c * e},
                            {B, a * i - c * g, c * d - a * f},
                            {C, b * g - a * h, a * e - b * d}};
    for (int j = 0; j < 3; ++j) {
        for (int k = 0; k < 3; ++k)
            out[j][k] = r[j][k] / det;
        out[j][3] = -(out[j][0] * m[0][3] + out[j][1] * m[1][3] + out[j][2] * m[2][3]);
    }
    out[3][0] = out[3][1] = out[3][2] = 0.0;
    out[3][3] = 1.0;
    return true;
}

/* Directional: index axes u, v, w (w toward the light) in cubes of f mean voxels, its origin at
 * the data box's corner. Point and spot: the density's index space scaled by f. */
static bool frame_at(const haze_volume *vol, const haze_light *l, int64_t f, frame *fr)
{
    const haze_tree *t = vol->density;
    const double(*src)[4] = (const double(*)[4])t->index_to_world;
    double(*m)[4] = fr->index_to_world;
    memset(fr, 0, sizeof *fr);
    m[3][3] = 1.0;
    if (l->type == HAZE_LIGHT_DIRECTIONAL) {
        double w[3], axis[3] = {0.0, 0.0, 0.0}, u[3], v[3], size = 0.0;
        const double len =
            sqrt(l->direction[0] * l->direction[0] + l->direction[1] * l->direction[1] +
                 l->direction[2] * l->direction[2]);
        if (!(len > 0.0))
            return false;
        for (int k = 0; k < 3; ++k)
            w[k] = -l->direction[k] / len;
        int least = 0;
        for (int k = 1; k < 3; ++k)
            least = fabs(w[k]) < fabs(w[least]) ? k : least;
        axis[least] = 1.0;
        u[0] = w[1] * axis[2] - w[2] * axis[1];
        u[1] = w[2] * axis[0] - w[0] * axis[2];
        u[2] = w[0] * axis[1] - w[1] * axis[0];
        const double ul = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        for (int k = 0; k < 3; ++k)
            u[k] /= ul;
        v[0] = w[1] * u[2] - w[2] * u[1];
        v[1] = w[2] * u[0] - w[0] * u[2];
        v[2] = w[0] * u[1] - w[1] * u[0];
        for (int c = 0; c < 3; ++c)
            size += sqrt(src[0][c] * src[0][c] + src[1][c] * src[1][c] + src[2][c] * src[2][c]);
        const double cell = size / 3.0 * (double)f;
        const double corner[3] = {(double)t->data_bbox.min[0], (double)t->data_bbox.min[1],
                                  (double)t->data_bbox.min[2]};
        double origin[3];
        haze_affine_point(src, corner, origin);
        for (int r = 0; r < 3; ++r) {
            m[r][0] = u[r] * cell;
            m[r][1] = v[r] * cell;
            m[r][2] = w[r] * cell;
            m[r][3] = origin[r];
        }
    } else {
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 4; ++j)
                m[i][j] = j < 3 ? src[i][j] * (double)f : src[i][j];
        fr->grow = 1; /* a lookup's plane may lie a voxel aside */
    }
    double inv[4][4];
    if (!affine_inverse((const double(*)[4])m, inv))
        return false;
    mat_mul((const double(*)[4])inv, src, fr->density_to_cache);
    return true;
}

static int64_t floor_div8(int64_t x)
{
    return x >= 0 ? x / 8 : -((-x + 7) / 8);
}

/* Cache voxels a region needs: floor(lo) .. floor(hi) + 1 of its box's image, grown. */
static void cache_range(const frame *fr, const region *g, int64_t lo[3], int64_t hi[3])
{
    double mn[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, mx[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (int c = 0; c < 8; ++c) {
        const double p[3] = {(double)(c & 4 ? g->hi[0] : g->lo[0]),
                             (double)(c & 2 ? g->hi[1] : g->lo[1]),
                             (double)(c & 1 ? g->hi[2] : g->lo[2])};
        double q[3];
        haze_affine_point((const double(*)[4])fr->density_to_cache, p, q);
        for (int a = 0; a < 3; ++a) {
            mn[a] = q[a] < mn[a] ? q[a] : mn[a];
            mx[a] = q[a] > mx[a] ? q[a] : mx[a];
        }
    }
    for (int a = 0; a < 3; ++a) {
        const double slack = 1e-9 * (fabs(mn[a]) + fabs(mx[a]) + 1.0); /* rounding of the map */
        lo[a] = (int64_t)floor(mn[a] - slack) - fr->grow;
        hi[a] = (int64_t)floor(mx[a] + slack) + 1 + fr->grow;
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

static size_t unique(key3 *keys, size_t n)
{
    qsort(keys, n, sizeof *keys, key_cmp);
    size_t u = 0;
    for (size_t k = 0; k < n; ++k)
        if (u == 0 || key_cmp(&keys[u - 1], &keys[k]) != 0)
            keys[u++] = keys[k];
    return u;
}

/* The distinct cache leaves (origins / 8) the regions need; *n their count. NULL with *n = 0 when
 * out of memory, or with *n = limit + 1 when there are more than limit. */
static key3 *cache_leaves(const frame *fr, const regions *r, int64_t limit, size_t *n)
{
    size_t cap = 4096;
    *n = 0;
    key3 *keys = malloc(cap * sizeof *keys);
    if (keys == NULL)
        return NULL;
    for (size_t i = 0; i < r->count; ++i) {
        int64_t lo[3], hi[3];
        cache_range(fr, &r->items[i], lo, hi);
        for (int64_t x = floor_div8(lo[0]); x <= floor_div8(hi[0]); ++x)
            for (int64_t y = floor_div8(lo[1]); y <= floor_div8(hi[1]); ++y)
                for (int64_t z = floor_div8(lo[2]); z <= floor_div8(hi[2]); ++z) {
                    if (*n == cap) {
                        /* Compact before growing: most keys repeat across neighboring regions. */
                        *n = unique(keys, *n);
                        if ((int64_t)*n > limit) {
                            free(keys);
                            *n = (size_t)limit + 1;
                            return NULL;
                        }
                        if (*n * 2 > cap) {
                            key3 *grown = realloc(keys, cap * 2 * sizeof *keys);
                            if (grown == NULL) {
                                free(keys);
                                *n = 0;
                                return NULL;
                            }
                            keys = grown;
                            cap *= 2;
                        }
                    }
                    keys[*n].v[0] = x;
                    keys[*n].v[1] = y;
                    keys[*n].v[2] = z;
                    ++*n;
                }
    }
    *n = unique(keys, *n);
    if ((int64_t)*n > limit) {
        free(keys);
        *n = (size_t)limit + 1;
        return NULL;
    }
    return keys;
}

/* The sweep reads the trilinear field of cleaned voxels with nothing outside the field's boxes.
 * A light gain weighs density by its distance from each voxel, so one voxel's depth does not
 * continue another's: each traces its own ray, and lookups interpolate them (no segment). */
static bool sweepable(const haze_volume *vol, const haze_integrate_options *opts)
{
    return opts->filter == HAZE_FILTER_TRILINEAR && vol->surface == NULL &&
           vol->density->background <= 0.0f && !(vol->light_gain > 0.0);
}

static haze_status fill(haze_cache_fill *f, const haze_light *l, bool sweep, haze_error *err)
{
    if (!sweep) {
        haze_cache_trace(f);
        return HAZE_OK;
    }
    return l->type == HAZE_LIGHT_DIRECTIONAL ? haze_cache_sweep_columns(f, err)
                                             : haze_cache_sweep_shells(f, err);
}

haze_status haze_light_cache_build(const haze_volume *vol, int light,
                                   const haze_integrate_options *opts, int factor,
                                   uint64_t max_voxels, const haze_executor *ex,
                                   haze_light_cache **out, haze_counters *counters,
                                   haze_light_cache_info *info, haze_error *err)
{
    *out = NULL;
    if (light < 0 || light >= vol->light_count || vol->lights[light].type == HAZE_LIGHT_AMBIENT)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "light cache: light %d casts no shadow", light);
    const haze_light *l = &vol->lights[light];
    regions r = {NULL, 0, 0};
    if (!haze_tree_field_regions(vol->density, push, &r)) {
        free(r.items);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "light cache: out of memory");
    }
    /* The factor: the power of two from factor on, doubled until the cache's leaves fit in
     * max_voxels (0: 2^26) or it reaches 4096. */
    int64_t f = 1;
    while (f < factor)
        f *= 2;
    const int64_t limit = (int64_t)((max_voxels ? max_voxels : (uint64_t)1 << 26) / HAZE_LEAF_SIZE);
    frame fr;
    key3 *keys = NULL;
    size_t n = 0;
    for (;;) {
        if (!frame_at(vol, l, f, &fr)) {
            free(r.items);
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "light cache: degenerate light or grid");
        }
        keys = cache_leaves(&fr, &r, f >= 4096 ? INT64_MAX / 2 : limit, &n);
        if (keys != NULL || n == 0)
            break;
        f *= 2;
    }
    free(r.items);
    if (keys == NULL)
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "light cache: out of memory");
    haze_tree_builder *b = NULL;
    haze_status s = haze_tree_builder_create(0.0f, &b, err);
    for (size_t i = 0; s == HAZE_OK && i < n; ++i) {
        const int32_t o[3] = {(int32_t)(keys[i].v[0] * 8), (int32_t)(keys[i].v[1] * 8),
                              (int32_t)(keys[i].v[2] * 8)};
        uint32_t index = 0;
        s = haze_tree_builder_add_leaf(b, o, &index, err);
    }
    free(keys);
    if (s == HAZE_OK)
        s = haze_tree_builder_set_transform(b, (const double(*)[4])fr.index_to_world, err);
    haze_light_cache *c = calloc(1, sizeof *c);
    if (s == HAZE_OK && c == NULL)
        s = haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "light cache: out of memory");
    if (s != HAZE_OK) {
        haze_tree_builder_destroy(b);
        free(c);
        return s;
    }
    /* Exact shadow rays per unit absorption, for the fallback and where a sweep cannot go on. */
    haze_volume sv;
    haze_integrate_options so;
    haze_shadow_setup(vol, opts, &sv, &so);
    sv.material.absorption[0] = sv.material.absorption[1] = sv.material.absorption[2] = 1.0f;
    so.estimator = HAZE_ESTIMATOR_EXACT; /* a cache wants neither noise nor a step's error */
    haze_medium shadow;
    haze_medium_init(&shadow, &sv, &so, true);
    const bool sweep = sweepable(vol, opts);
    haze_cache_fill job;
    memset(&job, 0, sizeof job);
    job.b = b;
    job.leaves = (uint32_t)n;
    memcpy(job.index_to_world, fr.index_to_world, sizeof job.index_to_world);
    job.sigma = shadow.k_sigma[0];
    job.density = vol->density;
    job.shadow = &shadow;
    job.light = l;
    job.extent = vol->shadow_extent != NULL ? vol->shadow_extent[light] : NULL;
    double inv[4][4];
    affine_inverse((const double(*)[4])fr.index_to_world, inv);
    haze_affine_point((const double(*)[4])inv, l->position, job.light_index);
    job.ex = ex;
    atomic_init(&job.samples, 0);
    atomic_init(&job.rays, 0);
    atomic_init(&job.nodes, 0);
    s = fill(&job, l, sweep, err);
    haze_tree_builder_set_meta(b, "light_cache", "float", HAZE_GRID_FOG_VOLUME);
    if (s == HAZE_OK)
        s = haze_tree_builder_finish(b, ex, &c->tree, err);
    else
        haze_tree_builder_destroy(b);
    if (s != HAZE_OK) {
        free(c);
        return s;
    }
    c->light = *l;
    c->aligned = l->type == HAZE_LIGHT_DIRECTIONAL;
    c->segment = sweep;
    c->sigma = job.sigma;
    memcpy(c->light_index, job.light_index, sizeof c->light_index);
    *out = c;
    if (counters) {
        counters->shadow_samples += atomic_load(&job.samples);
        counters->nodes_visited += atomic_load(&job.nodes);
        counters->shadow_rays += atomic_load(&job.rays);
        counters->light_cache_voxels += (uint64_t)n * HAZE_LEAF_SIZE;
    }
    if (info) {
        info->factor = (int)f;
        info->voxels = (uint64_t)n * HAZE_LEAF_SIZE;
        info->leaves = (uint32_t)n;
        info->rays = atomic_load(&job.rays);
        info->swept = sweep;
    }
    return HAZE_OK;
}

double haze_light_cache_sweep_samples(haze_light_type type, int factor)
{
    /* A segment is one cache voxel along the light (directional) or three along an axis (point,
     * spot: at most 3 sqrt(3) long); Simpson reads 2 samples per piece, plus its first. */
    const double len = (type == HAZE_LIGHT_DIRECTIONAL ? 1.0 : 3.0 * sqrt(3.0)) *
                       (double)(factor > 1 ? factor : 1);
    return 1.0 + 2.0 * (3.0 * (ceil(len) + 1.0) + 1.0);
}

void haze_light_cache_destroy(haze_light_cache *c)
{
    if (c == NULL)
        return;
    haze_tree_destroy(c->tree);
    free(c);
}
