/* The light cache's sweeps along the light and its one-ray-per-voxel fallback. See
 * light_cache_sweep.h; the method and its error are in docs/estimators.md. */
#include "light_cache_sweep.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "light_cache_segment.h"

/* Cached depths are floats: the largest kept (an opaque wall is as good as infinite). */
#define DEPTH_MAX 3.0e38

static float depth_value(double tau)
{
    return isfinite(tau) && tau < DEPTH_MAX ? (float)tau : (float)DEPTH_MAX;
}

typedef struct leaf_ref {
    int32_t o[3];
    uint32_t index;
    int64_t shell_lo, shell_hi; /* shells: the voxels' floor(Chebyshev distance to the light) */
} leaf_ref;

static leaf_ref *leaf_refs(const haze_cache_fill *f)
{
    leaf_ref *r = malloc((size_t)(f->leaves ? f->leaves : 1) * sizeof *r);
    if (r == NULL)
        return NULL;
    for (uint32_t i = 0; i < f->leaves; ++i) {
        const haze_leaf *l = haze_tree_builder_leaf(f->b, i);
        memcpy(r[i].o, l->origin, sizeof r[i].o);
        r[i].index = i;
        r[i].shell_lo = r[i].shell_hi = 0;
    }
    return r;
}

static void mark_full(haze_tree_builder *b, const haze_leaf *l)
{
    uint64_t *mask = haze_tree_builder_leaf_mask(b, l);
    for (int w = 0; w < HAZE_LEAF_MASK_WORDS; ++w)
        mask[w] = ~UINT64_C(0);
}

/* ---- Directional: columns ------------------------------------------------------------------ */

static int by_column(const void *x, const void *y)
{
    const leaf_ref *a = x, *b = y;
    for (int k = 0; k < 2; ++k)
        if (a->o[k] != b->o[k])
            return a->o[k] < b->o[k] ? -1 : 1;
    return a->o[2] == b->o[2] ? 0 : (a->o[2] > b->o[2] ? -1 : 1); /* nearest the light first */
}

typedef struct columns_job {
    haze_cache_fill *f;
    const leaf_ref *refs;
    const uint32_t *starts; /* column g is refs[starts[g], starts[g + 1]) */
} columns_job;

/* Every point of the field's support lies in [k, k + 1] along a column between two cached voxels
 * (the cache covers floor(x) and floor(x) + 1 of it), so depth grows only between neighbors and is
 * constant across a gap, and 0 above the column's first voxel. */
static void sweep_columns(void *ctx, int64_t begin, int64_t end)
{
    columns_job *job = ctx;
    haze_cache_fill *f = job->f;
    const double(*m)[4] = (const double(*)[4])f->index_to_world;
    haze_accessor acc;
    haze_accessor_init(&acc, f->density);
    uint64_t samples = 0;
    for (int64_t g = begin; g < end; ++g) {
        const uint32_t s = job->starts[g], e = job->starts[g + 1];
        for (int di = 0; di < 8; ++di)
            for (int dj = 0; dj < 8; ++dj) {
                double tau = 0.0;
                int64_t above = INT64_MAX;
                for (uint32_t r = s; r < e; ++r) {
                    haze_leaf *leaf = haze_tree_builder_leaf(f->b, job->refs[r].index);
                    const double x = (double)leaf->origin[0] + di, y = (double)leaf->origin[1] + dj;
                    for (int dk = 7; dk >= 0; --dk) {
                        const int64_t z = (int64_t)leaf->origin[2] + dk;
                        if (above == z + 1) {
                            const double q0[3] = {x, y, (double)z}, q1[3] = {x, y, (double)z + 1.0};
                            tau +=
                                haze_light_segment_depth(m, f->sigma, &acc, q0, q1, true, &samples);
                        }
                        leaf->values[di * 64 + dj * 8 + dk] = depth_value(tau);
                        above = z;
                    }
                }
            }
        for (uint32_t r = s; r < e; ++r)
            mark_full(f->b, haze_tree_builder_leaf(f->b, job->refs[r].index));
    }
    atomic_fetch_add(&f->samples, samples);
}

haze_status haze_cache_sweep_columns(haze_cache_fill *f, haze_error *err)
{
    leaf_ref *refs = leaf_refs(f);
    uint32_t *starts = malloc(((size_t)f->leaves + 1) * sizeof *starts);
    if (refs == NULL || starts == NULL) {
        free(refs);
        free(starts);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "light cache: out of memory");
    }
    qsort(refs, f->leaves, sizeof *refs, by_column);
    uint32_t n = 0;
    for (uint32_t i = 0; i < f->leaves; ++i)
        if (i == 0 || refs[i].o[0] != refs[i - 1].o[0] || refs[i].o[1] != refs[i - 1].o[1])
            starts[n++] = i;
    starts[n] = f->leaves;
    columns_job job = {f, refs, starts};
    haze_executor_run(f->ex, n, 4, sweep_columns, &job);
    free(refs);
    free(starts);
    return HAZE_OK;
}

/* ---- Point and spot: shells ---------------------------------------------------------------- */

/* Leaf origins to leaves, open addressing. */
typedef struct leaf_map {
    haze_leaf **slots;
    size_t mask;
} leaf_map;

static size_t leaf_hash(int64_t x, int64_t y, int64_t z)
{
    uint64_t h = (uint64_t)x * UINT64_C(0x9E3779B97F4A7C15) ^
                 (uint64_t)y * UINT64_C(0xC2B2AE3D27D4EB4F) ^
                 (uint64_t)z * UINT64_C(0x165667B19E3779F9);
    return (size_t)(h ^ (h >> 31));
}

static bool map_build(leaf_map *map, const haze_cache_fill *f)
{
    size_t cap = 16;
    while (cap < 2 * (size_t)f->leaves)
        cap *= 2;
    map->slots = calloc(cap, sizeof *map->slots);
    map->mask = cap - 1;
    if (map->slots == NULL)
        return false;
    for (uint32_t i = 0; i < f->leaves; ++i) {
        haze_leaf *l = haze_tree_builder_leaf(f->b, i);
        size_t h = leaf_hash(l->origin[0], l->origin[1], l->origin[2]) & map->mask;
        while (map->slots[h] != NULL)
            h = (h + 1) & map->mask;
        map->slots[h] = l;
    }
    return true;
}

/* The cached value at voxel (x, y, z); false when no leaf holds it. */
static bool map_value(const leaf_map *map, const int64_t v[3], double *out)
{
    const int64_t o[3] = {v[0] & ~INT64_C(7), v[1] & ~INT64_C(7), v[2] & ~INT64_C(7)};
    for (size_t h = leaf_hash(o[0], o[1], o[2]) & map->mask;; h = (h + 1) & map->mask) {
        const haze_leaf *l = map->slots[h];
        if (l == NULL)
            return false;
        if (l->origin[0] == o[0] && l->origin[1] == o[1] && l->origin[2] == o[2]) {
            *out = (double)l->values[(v[0] - o[0]) * 64 + (v[1] - o[1]) * 8 + (v[2] - o[2])];
            return true;
        }
    }
}

static double chebyshev(const double d[3])
{
    double c = fabs(d[0]);
    c = fabs(d[1]) > c ? fabs(d[1]) : c;
    return fabs(d[2]) > c ? fabs(d[2]) : c;
}

static int64_t shell_of(double cheb)
{
    return cheb < 9e15 ? (int64_t)floor(cheb) : INT64_C(9000000000000000);
}

/* An exact shadow ray from cache voxel v to the light. */
static double trace_voxel(haze_cache_fill *f, const double v[3], haze_counters *c)
{
    haze_ray ray;
    double dist;
    haze_affine_point((const double(*)[4])f->index_to_world, v, ray.origin);
    if (!haze_light_toward(f->light, ray.origin, ray.dir, &dist))
        return 0.0;          /* at the light itself */
    double reach = HUGE_VAL; /* where the light's extent map says the data ends */
    if (f->extent != NULL) {
        reach = haze_shadow_extent_reach(f->extent, ray.origin);
        if (!(reach > 0.0))
            return 0.0;
    }
    haze_ray_result res;
    haze_medium_shadow_ray(f->shadow, &ray, 0.0, dist, reach, 0.5, &res, c);
    return res.optical_depth[0];
}

/* The plane three voxels nearer the light along the dominant axis holds depths of shells at least
 * two below v's (the other axes shrink in proportion), so they are final when v's shell is. */
enum { HOP = 3 };

static double shell_voxel(haze_cache_fill *f, const leaf_map *map, haze_accessor *acc,
                          const int64_t v[3], uint64_t *samples, haze_counters *c)
{
    const double(*m)[4] = (const double(*)[4])f->index_to_world;
    const double p[3] = {(double)v[0], (double)v[1], (double)v[2]};
    const double d[3] = {f->light_index[0] - p[0], f->light_index[1] - p[1],
                         f->light_index[2] - p[2]};
    int a = fabs(d[0]) > fabs(d[1]) ? 0 : 1;
    a = fabs(d[2]) > fabs(d[a]) ? 2 : a;
    if (fabs(d[a]) <= HAZE_LIGHT_CACHE_NEAR)
        return haze_light_segment_depth(m, f->sigma, acc, p, f->light_index, true, samples);
    const double s = (double)HOP / fabs(d[a]);
    double q[3];
    for (int k = 0; k < 3; ++k)
        q[k] = p[k] + s * d[k];
    q[a] = p[a] + (d[a] > 0.0 ? HOP : -HOP);
    const int b = (a + 1) % 3, e = (a + 2) % 3;
    const double fb = floor(q[b]), fe = floor(q[e]);
    const double wb = q[b] - fb, we = q[e] - fe;
    double vals[4];
    for (int n = 0; n < 4; ++n) {
        int64_t corner[3];
        corner[a] = v[a] + (d[a] > 0.0 ? HOP : -HOP);
        corner[b] = (int64_t)fb + (n & 1);
        corner[e] = (int64_t)fe + (n >> 1);
        if (!map_value(map, corner, &vals[n])) {
            atomic_fetch_add(&f->rays, 1);
            return trace_voxel(f, p, c);
        }
    }
    const double near = (vals[0] * (1.0 - wb) + vals[1] * wb) * (1.0 - we) +
                        (vals[2] * (1.0 - wb) + vals[3] * wb) * we;
    return near + haze_light_segment_depth(m, f->sigma, acc, p, q, true, samples);
}

typedef struct shells_job {
    haze_cache_fill *f;
    const leaf_ref *refs;
    const leaf_map *map;
    int64_t shell;
} shells_job;

static void sweep_shell(void *ctx, int64_t begin, int64_t end)
{
    shells_job *job = ctx;
    haze_cache_fill *f = job->f;
    haze_accessor acc;
    haze_accessor_init(&acc, f->density);
    uint64_t samples = 0;
    haze_counters c;
    memset(&c, 0, sizeof c);
    for (int64_t i = begin; i < end; ++i) {
        const leaf_ref *r = &job->refs[i];
        if (r->shell_hi < job->shell || r->shell_lo > job->shell)
            continue;
        haze_leaf *leaf = haze_tree_builder_leaf(f->b, r->index);
        for (uint32_t n = 0; n < HAZE_LEAF_SIZE; ++n) {
            const int64_t v[3] = {(int64_t)r->o[0] + (n >> 6), (int64_t)r->o[1] + ((n >> 3) & 7u),
                                  (int64_t)r->o[2] + (n & 7u)};
            const double d[3] = {f->light_index[0] - (double)v[0], f->light_index[1] - (double)v[1],
                                 f->light_index[2] - (double)v[2]};
            if (shell_of(chebyshev(d)) != job->shell)
                continue;
            leaf->values[n] = depth_value(shell_voxel(f, job->map, &acc, v, &samples, &c));
        }
    }
    atomic_fetch_add(&f->samples, samples + c.samples);
    atomic_fetch_add(&f->nodes, c.nodes_visited);
}

static int by_shell(const void *x, const void *y)
{
    const leaf_ref *a = x, *b = y;
    return a->shell_lo == b->shell_lo ? 0 : (a->shell_lo < b->shell_lo ? -1 : 1);
}

haze_status haze_cache_sweep_shells(haze_cache_fill *f, haze_error *err)
{
    leaf_ref *refs = leaf_refs(f);
    leaf_map map = {NULL, 0};
    if (refs == NULL || !map_build(&map, f)) {
        free(refs);
        free(map.slots);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "light cache: out of memory");
    }
    int64_t width = 0; /* the most shells one leaf spans, less one */
    for (uint32_t i = 0; i < f->leaves; ++i) {
        double near[3], far[3];
        for (int k = 0; k < 3; ++k) {
            const double lo = (double)refs[i].o[k], hi = lo + 7.0, l = f->light_index[k];
            near[k] = l < lo ? lo - l : (l > hi ? l - hi : 0.0);
            far[k] = fabs(l - lo) > fabs(l - hi) ? fabs(l - lo) : fabs(l - hi);
        }
        refs[i].shell_lo = shell_of(chebyshev(near));
        refs[i].shell_hi = shell_of(chebyshev(far));
        if (refs[i].shell_hi - refs[i].shell_lo > width)
            width = refs[i].shell_hi - refs[i].shell_lo;
    }
    qsort(refs, f->leaves, sizeof *refs, by_shell);
    int64_t last = 0;
    for (uint32_t i = 0; i < f->leaves; ++i)
        last = refs[i].shell_hi > last ? refs[i].shell_hi : last;
    shells_job job = {f, refs, &map, 0};
    uint32_t lo = 0, hi = 0; /* the leaves whose first shell is in [shell - width, shell] */
    for (int64_t shell = f->leaves ? refs[0].shell_lo : 1; shell <= last && f->leaves; ++shell) {
        while (hi < f->leaves && refs[hi].shell_lo <= shell)
            ++hi;
        while (lo < hi && refs[lo].shell_lo < shell - width)
            ++lo;
        if (hi == lo) { /* a gap between shells: jump to the next leaf's first */
            if (hi < f->leaves)
                shell = refs[hi].shell_lo - 1;
            continue;
        }
        job.shell = shell;
        job.refs = refs + lo;
        haze_executor_run(f->ex, hi - lo, 8, sweep_shell, &job);
    }
    for (uint32_t i = 0; i < f->leaves; ++i)
        mark_full(f->b, haze_tree_builder_leaf(f->b, i));
    free(refs);
    free(map.slots);
    return HAZE_OK;
}

/* ---- Fallback: a ray per voxel ------------------------------------------------------------- */

static void trace_leaves(void *ctx, int64_t begin, int64_t end)
{
    haze_cache_fill *f = ctx;
    haze_counters c;
    memset(&c, 0, sizeof c);
    for (int64_t i = begin; i < end; ++i) {
        haze_leaf *leaf = haze_tree_builder_leaf(f->b, (uint32_t)i);
        for (uint32_t n = 0; n < HAZE_LEAF_SIZE; ++n) {
            const double v[3] = {(double)leaf->origin[0] + (n >> 6),
                                 (double)leaf->origin[1] + ((n >> 3) & 7u),
                                 (double)leaf->origin[2] + (n & 7u)};
            leaf->values[n] = depth_value(trace_voxel(f, v, &c));
        }
        mark_full(f->b, leaf);
    }
    atomic_fetch_add(&f->samples, c.samples);
    atomic_fetch_add(&f->nodes, c.nodes_visited);
    atomic_fetch_add(&f->rays, c.rays);
}

void haze_cache_trace(haze_cache_fill *f)
{
    haze_executor_run(f->ex, f->leaves, 16, trace_leaves, f);
}
