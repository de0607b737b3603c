/* Reading a light cache: the cached depth on the cache plane nearest p toward the light, plus the
 * exact depth of the segment from p to that plane. See light_cache.h and docs/estimators.md. */
#include "light_cache_segment.h"

#include "haze/light_cache.h"

#include <float.h>
#include <math.h>

#include "haze/sample_kernels.h"
#include "haze/sampler.h"

#include "integrator/sample.h"

/* The cells [lo, hi) of one tree node's block, over which the trilinear field is exactly value
 * when uniform, else sampled (a leaf); empty: none yet. A tile's field is its value on the cells
 * whose corners it holds all of, [lo, lo + size - 1), and on all its cells when the tile's
 * footprint across its upper faces holds the same value (its node's uniform mask). */
typedef struct field_block {
    int64_t lo[3], hi[3];
    bool uniform;
    double value;
} field_block;

static bool block_holds(const field_block *bk, const int32_t c[3])
{
    for (int k = 0; k < 3; ++k)
        if (c[k] < bk->lo[k] || c[k] >= bk->hi[k])
            return false;
    return true;
}

static void find_block(haze_accessor *acc, const int32_t c[3], field_block *bk)
{
    if (haze_accessor_leaf_hit(acc, c[0], c[1], c[2])) {
        for (int k = 0; k < 3; ++k) {
            bk->lo[k] = c[k] & ~7;
            bk->hi[k] = bk->lo[k] + 8;
        }
        bk->uniform = false;
        return;
    }
    const haze_probe p = haze_accessor_probe(acc, c[0], c[1], c[2]);
    const int64_t size = p.level == HAZE_LEVEL_LEAF    ? 8
                         : p.level == HAZE_LEVEL_LOWER ? 8
                         : p.level == HAZE_LEVEL_UPPER ? 128
                                                       : 4096;
    bool whole = false;
    if (p.level == HAZE_LEVEL_LOWER)
        whole = haze_mask_on(p.lower->uniform_mask, haze_lower_offset(c[0], c[1], c[2]));
    else if (p.level == HAZE_LEVEL_UPPER)
        whole = haze_mask_on(p.upper->uniform_mask, haze_upper_offset(c[0], c[1], c[2]));
    for (int k = 0; k < 3; ++k) {
        bk->lo[k] = (int64_t)c[k] & ~(size - 1);
        bk->hi[k] = bk->lo[k] + size - (whole ? 0 : 1);
    }
    /* The last cell layer of a tile that is not whole, or a leaf: sampled. */
    bk->uniform = p.level != HAZE_LEVEL_LEAF && block_holds(bk, c);
    if (!bk->uniform)
        for (int k = 0; k < 3; ++k) {
            bk->lo[k] = c[k];
            bk->hi[k] = (int64_t)c[k] + (p.level == HAZE_LEVEL_LEAF ? 0 : 1);
        }
    /* The trilinear reconstruction of 8 equal cleaned corners: that value, exactly. */
    bk->value = p.value >= 0.0f && p.value <= FLT_MAX ? (double)p.value : 0.0;
}

/* The field at p: known in a uniform block, else sampled (counted in *n). */
static double field_at(haze_accessor *acc, field_block *bk, const double p[3], uint64_t *n)
{
    const double lim = HAZE_SAMPLE_INDEX_LIMIT;
    if (fabs(p[0]) < lim && fabs(p[1]) < lim && fabs(p[2]) < lim) {
        int32_t c[3];
        double f[3];
        haze_index_cell(p, c, f);
        if (!block_holds(bk, c))
            find_block(acc, c, bk);
        if (bk->uniform)
            return bk->value;
    }
    ++*n;
    bool bad = false;
    return haze_sample_clean(acc, p, false, &bad);
}

/* Cell faces a uniform block must reach past a piece for the segment to leave it in one step:
 * short stretches (a zero 8^3 tile, a cache voxel of a fine cache) are walked face by face, so
 * such sums stay those of the piecewise rule bit for bit. */
#define JUMP_CELLS 64.0

/* Where the segment a + t d leaves bk's cells (at most 1), when that is more than JUMP_CELLS cell
 * faces past t1 along its longest axis; else t1. */
static double block_exit(const field_block *bk, const double a[3], const double d[3], double t1)
{
    double t_exit = 1.0, longest = 0.0;
    for (int k = 0; k < 3; ++k) {
        if (d[k] == 0.0)
            continue;
        const double face = (double)(d[k] > 0.0 ? bk->hi[k] : bk->lo[k]);
        const double te = (face - a[k]) / d[k];
        t_exit = te < t_exit ? te : t_exit;
        longest = fabs(d[k]) > longest ? fabs(d[k]) : longest;
    }
    return (t_exit - t1) * longest > JUMP_CELLS ? t_exit : t1;
}

/* Simpson's rule between the crossings of the density's cell faces: the trilinear field is a
 * cubic along the segment inside each cell, so each piece is exact. Inside a uniform block the
 * field is known without a sample, so a long segment through tiles or empty space costs its
 * face crossings, not reconstructions (and the sums are bit for bit those of sampling). */
double haze_segment_density(haze_accessor *density, const double a[3], const double b[3],
                            uint64_t *samples)
{
    double d[3], next[3], step[3];
    for (int k = 0; k < 3; ++k) {
        d[k] = b[k] - a[k];
        if (d[k] != 0.0) {
            const double face = d[k] > 0.0 ? floor(a[k]) + 1.0 : ceil(a[k]) - 1.0;
            next[k] = (face - a[k]) / d[k];
            step[k] = 1.0 / fabs(d[k]);
        } else {
            next[k] = step[k] = HUGE_VAL;
        }
    }
    field_block bk = {{0, 0, 0}, {0, 0, 0}, false, 0.0};
    uint64_t n = 0;
    double t = 0.0, f0 = field_at(density, &bk, a, &n), sum = 0.0;
    while (t < 1.0) {
        int k = next[0] < next[1] ? 0 : 1;
        k = next[2] < next[k] ? 2 : k;
        const double t1 = next[k] < 1.0 ? next[k] : 1.0;
        if (t1 > t) {
            const double tm = 0.5 * (t + t1);
            const double pm[3] = {a[0] + tm * d[0], a[1] + tm * d[1], a[2] + tm * d[2]};
            const double p1[3] = {a[0] + t1 * d[0], a[1] + t1 * d[1], a[2] + t1 * d[2]};
            const double fm = field_at(density, &bk, pm, &n);
            const double jump = bk.uniform ? block_exit(&bk, a, d, t1) : t1;
            if (jump > t1) {
                /* A long stretch of one value: integrated at once, the faces found again past it.
                 */
                sum += bk.value * (jump - t);
                f0 = bk.value;
                t = jump;
                for (int c = 0; c < 3; ++c)
                    if (d[c] != 0.0) {
                        const double x = a[c] + t * d[c];
                        const double face = d[c] > 0.0 ? floor(x) + 1.0 : ceil(x) - 1.0;
                        next[c] = (face - a[c]) / d[c];
                        while (next[c] <= t)
                            next[c] += step[c];
                    }
                continue;
            }
            const double f1 = field_at(density, &bk, p1, &n);
            sum += (t1 - t) * (f0 + 4.0 * fm + f1) / 6.0;
            f0 = f1;
        }
        t = t1;
        for (int c = 0; c < 3; ++c)
            while (next[c] <= t)
                next[c] += step[c];
    }
    *samples += n;
    return sum;
}

double haze_segment_density_gauss(haze_accessor *density, const double a[3], const double b[3],
                                  uint64_t *samples)
{
    double span = 0.0, reach = 0.0;
    for (int k = 0; k < 3; ++k) {
        span = fabs(b[k] - a[k]) > span ? fabs(b[k] - a[k]) : span;
        reach = fabs(a[k]) > reach ? fabs(a[k]) : reach;
        reach = fabs(b[k]) > reach ? fabs(b[k]) : reach;
    }
    const int n = span < 1.0 ? 1 : (span < 64.0 ? (int)ceil(span) : 64);
    const double g = 0.5 / sqrt(3.0); /* 2-point Gauss-Legendre nodes at 1/2 -+ g */
    double sum = 0.0;
    int32_t cell[3];
    double frac[3];
    const bool near_leaf =
        reach < HAZE_SAMPLE_INDEX_LIMIT - 16.0 &&
        (haze_index_cell(a, cell, frac), haze_accessor_leaf(density, cell[0], cell[1], cell[2]));
    if (near_leaf) {
        /* From a leaf (inside data): the nodes as points a + t (b - a) of one ray, through the
         * batched sample kernel, the same values as field_at's bit for bit, summed in the same
         * order. Elsewhere field_at's uniform blocks read tiles without reconstructions. */
        const haze_iray ray = {{a[0], a[1], a[2]}, {b[0] - a[0], b[1] - a[1], b[2] - a[2]}};
        const haze_sample_kernels *kernels = haze_sample_kernels_get();
        double ts[HAZE_SAMPLE_BATCH], v[HAZE_SAMPLE_BATCH];
        for (int first = 0; first < 2 * n; first += HAZE_SAMPLE_BATCH) {
            const int count = 2 * n - first < HAZE_SAMPLE_BATCH ? 2 * n - first : HAZE_SAMPLE_BATCH;
            for (int j = 0; j < count; ++j) {
                const int i = (first + j) >> 1, s = (first + j) & 1 ? 1 : -1;
                ts[j] = ((double)i + 0.5 + s * g) / n;
            }
            uint64_t bad = 0;
            kernels->trilinear(density, &ray, ts, count, v, &bad);
            for (int j = 0; j < count; ++j)
                sum += v[j];
        }
        *samples += (uint64_t)(2 * n);
        return sum / (2.0 * n);
    }
    field_block bk = {{0, 0, 0}, {0, 0, 0}, false, 0.0};
    uint64_t reads = 0;
    for (int i = 0; i < n; ++i)
        for (int s = -1; s <= 1; s += 2) {
            const double t = ((double)i + 0.5 + s * g) / n;
            const double p[3] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]),
                                 a[2] + t * (b[2] - a[2])};
            sum += field_at(density, &bk, p, &reads);
        }
    *samples += reads;
    return sum / (2.0 * n);
}

static double length3(const double v[3])
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

double haze_light_segment_depth(const double (*index_to_world)[4], double sigma,
                                haze_accessor *density, const double q0[3], const double q1[3],
                                bool exact, uint64_t *samples)
{
    const haze_tree *dt = density->tree;
    double w0[3], w1[3], a[3], b[3], dw[3];
    haze_affine_point(index_to_world, q0, w0);
    haze_affine_point(index_to_world, q1, w1);
    haze_affine_point((const double(*)[4])dt->world_to_index, w0, a);
    haze_affine_point((const double(*)[4])dt->world_to_index, w1, b);
    for (int k = 0; k < 3; ++k)
        dw[k] = w1[k] - w0[k];
    const double len = length3(dw);
    if (!(len > 0.0))
        return 0.0;
    return sigma * len *
           (exact ? haze_segment_density(density, a, b, samples)
                  : haze_segment_density_gauss(density, a, b, samples));
}

double haze_light_cache_depth(const haze_light_cache *c, haze_accessor *cache_acc,
                              haze_accessor *density_acc, const double p[3], uint64_t *samples)
{
    const double(*m)[4] = (const double(*)[4])c->tree->index_to_world;
    double q[3];
    haze_affine_point((const double(*)[4])c->tree->world_to_index, p, q);
    bool bad = false;
    if (!c->segment)
        return haze_sample_clean(cache_acc, q, false, &bad);
    /* Toward the light in the cache's index space; the plane across its dominant axis. */
    double d[3] = {0.0, 0.0, 1.0};
    if (!c->aligned)
        for (int k = 0; k < 3; ++k)
            d[k] = c->light_index[k] - q[k];
    int a = fabs(d[0]) > fabs(d[1]) ? 0 : 1;
    a = fabs(d[2]) > fabs(d[a]) ? 2 : a;
    if (d[a] == 0.0 || !(fabs(q[a]) < 1e15))
        return haze_sample_clean(cache_acc, q, false, &bad); /* at the light, or out of range */
    if (!c->aligned && fabs(d[a]) <= HAZE_LIGHT_CACHE_NEAR)  /* near the light: all of it */
        return haze_light_segment_depth(m, c->sigma, density_acc, q, c->light_index, false,
                                        samples);
    const double plane = d[a] > 0.0 ? ceil(q[a]) : floor(q[a]);
    const double s = (plane - q[a]) / d[a];
    double r[3];
    for (int k = 0; k < 3; ++k)
        r[k] = q[k] + s * d[k];
    r[a] = plane;
    return haze_sample_clean(cache_acc, r, false, &bad) +
           haze_light_segment_depth(m, c->sigma, density_acc, q, r, false, samples);
}
