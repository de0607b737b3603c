/* haze/sampler.h: reconstructing the field between voxels.
 *
 * Voxel values sit at integer index coordinates (OpenVDB's convention). Trilinear interpolation at
 * p reads the 8 voxels of the cell floor(p)..floor(p)+1, like OpenVDB's tools::BoxSampler; nearest
 * reads the voxel at round(p), like tools::PointSampler; tricubic is the uniform cubic B-spline
 * over the 4^3 voxels floor(p)-1..floor(p)+2 (smooth, C2, but it blurs: it reproduces linear
 * fields, not the voxel values themselves). Positions are in index space. The float samplers
 * return the background outside +-2^30 (and for NaN); the double ones resolve voxels anywhere in
 * int32's range (+-(2^31 - 16)), for grids far from the origin. Thread-safe with one accessor per
 * thread.
 *
 * The common cases are inline: a cell inside the cached leaf, or one that crosses its upper faces
 * (read through the leaf's neighbor table, with no descent). */
#ifndef HAZE_SAMPLER_H
#define HAZE_SAMPLER_H

#include <float.h>
#include <math.h>
#include <stdbool.h>

#include "haze/tree.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum haze_filter {
    HAZE_FILTER_NEAREST = 0,
    HAZE_FILTER_TRILINEAR,
    HAZE_FILTER_TRICUBIC,
} haze_filter;

/* "nearest", "trilinear", "tricubic": the value, or -1 when unknown (or NULL); the name, or
 * "unknown". */
int haze_filter_parse(const char *name);
const char *haze_filter_name(haze_filter f);

/* Beyond this, float coordinates no longer resolve voxels and int32 conversion could overflow. */
#define HAZE_SAMPLE_COORD_LIMIT 1073741824.0f

/* The double samplers' range: floor(p) + 11 stays within int32. */
#define HAZE_SAMPLE_INDEX_LIMIT 2147483632.0

/* floor(x) as an integer for |x| < 2^30, without a libm call. */
static inline int32_t haze_floor_i32(float x)
{
    const int32_t i = (int32_t)x;
    return i - (x < (float)i);
}

/* The 8 voxel values of the cell with lower corner (i,j,k), ordered c[dx*4 + dy*2 + dz], through
 * the tree (any cell). */
void haze_sample_cell_slow(haze_accessor *acc, int32_t i, int32_t j, int32_t k, float c[8]);

/* The same for a cell whose corner (i,j,k) lies in leaf. */
static inline void haze_leaf_cell(const haze_tree *tree, const haze_leaf *leaf, int32_t i,
                                  int32_t j, int32_t k, float c[8])
{
    const uint32_t lx = (uint32_t)i & 7u, ly = (uint32_t)j & 7u, lz = (uint32_t)k & 7u;
    if ((lx != 7u) & (ly != 7u) & (lz != 7u)) {
        const float *v = &leaf->values[(lx << 6) | (ly << 3) | lz];
        c[0] = v[0];
        c[1] = v[1];
        c[2] = v[8];
        c[3] = v[9];
        c[4] = v[64];
        c[5] = v[65];
        c[6] = v[72];
        c[7] = v[73];
        return;
    }
    const uint32_t base = (lx << 6) | (ly << 3) | lz;
    const uint32_t cross = (lx == 7u) | ((uint32_t)(ly == 7u) << 1) | ((uint32_t)(lz == 7u) << 2);
    if (cross == 4u || cross == 2u || cross == 1u) {
        /* One face crossed (the common case): four corners from one neighbor, which begins
         * 8 steps back along that axis. */
        const uint32_t stride = cross == 1u ? 64u : (cross == 2u ? 8u : 1u);
        const uint32_t bit = cross == 1u ? 4u : (cross == 2u ? 2u : 1u); /* the corner index bit */
        const float *own = &leaf->values[base];
        const float *nb = tree->leaves[leaf->neighbors[cross - 1u]].values;
        static const uint32_t corner[8] = {0, 1, 8, 9, 64, 65, 72, 73};
        for (uint32_t n = 0; n < 8; ++n)
            c[n] = (n & bit) ? nb[base + corner[n] - 8u * stride] : own[corner[n]];
        return;
    }
    /* The footprint crosses two or three upper faces: corners come from up to 8 blocks. */
    const float *block[8];
    block[0] = leaf->values;
    for (uint32_t b = 1; b < 8; ++b)
        block[b] = tree->leaves[leaf->neighbors[b - 1]].values;
    for (uint32_t n = 0; n < 8; ++n) {
        const uint32_t ax = lx + (n >> 2), ay = ly + ((n >> 1) & 1u), az = lz + (n & 1u);
        const uint32_t code = (ax >> 3) | ((ay >> 3) << 1) | ((az >> 3) << 2);
        c[n] = block[code][((ax & 7u) << 6) | ((ay & 7u) << 3) | (az & 7u)];
    }
}

/* Whether the accessor's cached lower node holds (i,j,k) (then its slot there is a leaf or a
 * tile, and no probe is needed to tell which). */
static inline bool haze_accessor_lower_hit(const haze_accessor *acc, int32_t i, int32_t j,
                                           int32_t k)
{
    return ((i & ~127) == acc->lower_key[0]) & ((j & ~127) == acc->lower_key[1]) &
           ((k & ~127) == acc->lower_key[2]);
}

/* The leaf holding (i,j,k) when it is a child of the accessor's cached lower node (a ray
 * leaving one leaf for the next one usually stays in the node), now cached; else NULL and the
 * accessor untouched. The probe's answer for that case, without its descent. */
static inline const haze_leaf *haze_accessor_leaf_in_lower(haze_accessor *acc, int32_t i, int32_t j,
                                                           int32_t k)
{
    if (!haze_accessor_lower_hit(acc, i, j, k))
        return NULL;
    const uint32_t n = haze_lower_offset(i, j, k);
    if (!haze_mask_on(acc->lower->child_mask, n))
        return NULL;
    const haze_leaf *leaf = &acc->tree->leaves[acc->lower->slots[n].child];
    acc->leaf = leaf;
    acc->leaf_key[0] = leaf->origin[0];
    acc->leaf_key[1] = leaf->origin[1];
    acc->leaf_key[2] = leaf->origin[2];
    return leaf;
}

/* The 8 voxel values of the cell with lower corner (i,j,k). */
static inline void haze_sample_cell(haze_accessor *acc, int32_t i, int32_t j, int32_t k, float c[8])
{
    if (haze_accessor_leaf_hit(acc, i, j, k)) {
        haze_leaf_cell(acc->tree, acc->leaf, i, j, k, c);
        return;
    }
    const haze_leaf *leaf = haze_accessor_leaf_in_lower(acc, i, j, k);
    if (leaf != NULL) {
        haze_leaf_cell(acc->tree, leaf, i, j, k, c);
        return;
    }
    haze_sample_cell_slow(acc, i, j, k, c);
}

/* Trilinear interpolation of the 8 corner values at fractions (u, v, w), in BoxSampler's order of
 * lerps: z, then y, then x. */
static inline float haze_trilerp(const float c[8], float u, float v, float w)
{
    const float c00 = c[0] + (c[1] - c[0]) * w;
    const float c01 = c[2] + (c[3] - c[2]) * w;
    const float c10 = c[4] + (c[5] - c[4]) * w;
    const float c11 = c[6] + (c[7] - c[6]) * w;
    const float c0 = c00 + (c01 - c00) * v;
    const float c1 = c10 + (c11 - c10) * v;
    return c0 + (c1 - c0) * u;
}

/* Cleans a cell's 8 corners in place (NaN, infinite and negative values count as 0, material.h);
 * true when any needed it. One test covers the common case. */
static inline bool haze_clean_corners(float c[8])
{
    bool ok = true;
    for (int n = 0; n < 8; ++n)
        ok &= (c[n] >= 0.0f) & (c[n] <= FLT_MAX); /* no branch per corner */
    if (ok)
        return false;
    for (int n = 0; n < 8; ++n)
        if (!(c[n] >= 0.0f && c[n] <= FLT_MAX))
            c[n] = 0.0f;
    return true;
}

/* Trilinear interpolation in double of 8 corners ordered c[dx*4 + dy*2 + dz]. */
static inline double haze_trilerp_d(const float c[8], double u, double v, double w)
{
    const double d0 = (double)c[0], d1 = (double)c[1], d2 = (double)c[2], d3 = (double)c[3],
                 d4 = (double)c[4], d5 = (double)c[5], d6 = (double)c[6], d7 = (double)c[7];
    const double c00 = d0 + (d1 - d0) * w, c01 = d2 + (d3 - d2) * w;
    const double c10 = d4 + (d5 - d4) * w, c11 = d6 + (d7 - d6) * w;
    const double c0 = c00 + (c01 - c00) * v, c1 = c10 + (c11 - c10) * v;
    return c0 + (c1 - c0) * u;
}

/* Trilinear reconstruction at double index point p (within +-HAZE_SAMPLE_INDEX_LIMIT, which the
 * caller checks) from cleaned corners, in double; *bad is set when a corner needed cleaning. The
 * marcher's density sample. */
/* The cell holding double index point p (within +-HAZE_SAMPLE_INDEX_LIMIT) and p's fraction in
 * it: floor without libm (truncate, then step down where truncation rounded up). */
static inline void haze_index_cell(const double p[3], int32_t ijk[3], double f[3])
{
    for (int a = 0; a < 3; ++a) {
        const int32_t t = (int32_t)p[a];
        ijk[a] = t - (p[a] < (double)t);
        f[a] = p[a] - (double)ijk[a];
    }
}

static inline double haze_sample_trilinear_clean(haze_accessor *acc, const double p[3], bool *bad)
{
    int32_t ijk[3];
    double f[3];
    haze_index_cell(p, ijk, f);
    float c[8];
    haze_sample_cell(acc, ijk[0], ijk[1], ijk[2], c);
    if (haze_clean_corners(c))
        *bad = true;
    return haze_trilerp_d(c, f[0], f[1], f[2]);
}

/* Trilinear reconstruction at a point the caller knows is within +-2^30 (the marcher does: it
 * samples only inside the clipped data box, checked once per tree). */
static inline float haze_sample_trilinear_in_range(haze_accessor *acc, float x, float y, float z)
{
    /* floor without libm: truncate, then step down where truncation rounded up. */
    const int32_t ti = (int32_t)x, tj = (int32_t)y, tk = (int32_t)z;
    const float fi = (float)ti, fj = (float)tj, fk = (float)tk;
    const int32_t mi = x < fi, mj = y < fj, mk = z < fk;
    float c[8];
    haze_sample_cell(acc, ti - mi, tj - mj, tk - mk, c);
    return haze_trilerp(c, x - fi + (float)mi, y - fj + (float)mj, z - fk + (float)mk);
}

/* Trilinear reconstruction at index-space point (x, y, z). */
static inline float haze_sample_trilinear(haze_accessor *acc, float x, float y, float z)
{
    if (!((fabsf(x) < HAZE_SAMPLE_COORD_LIMIT) & (fabsf(y) < HAZE_SAMPLE_COORD_LIMIT) &
          (fabsf(z) < HAZE_SAMPLE_COORD_LIMIT)))
        return acc->tree->background;
    return haze_sample_trilinear_in_range(acc, x, y, z);
}

/* Nearest-voxel reconstruction at index-space point (x, y, z). */
static inline float haze_sample_nearest(haze_accessor *acc, float x, float y, float z)
{
    if (!((fabsf(x) < HAZE_SAMPLE_COORD_LIMIT) & (fabsf(y) < HAZE_SAMPLE_COORD_LIMIT) &
          (fabsf(z) < HAZE_SAMPLE_COORD_LIMIT)))
        return acc->tree->background;
    return haze_accessor_value(acc, haze_floor_i32(x + 0.5f), haze_floor_i32(y + 0.5f),
                               haze_floor_i32(z + 0.5f));
}

/* Tricubic B-spline reconstruction at index-space point (x, y, z): the sum over the 4x4x4 voxels
 * floor(p)-1 .. floor(p)+2 of the separable uniform cubic B-spline weights times their values,
 * weights and sum in double, rounded once to float (so a constant field comes back exactly).
 * Reads the values straight from the leaf when the footprint is inside one, else gathers them from
 * at most 8 blocks (through the leaf's neighbor table when floor(p)-1 lies in a leaf). Several
 * times the cost of a trilinear sample (64 voxels instead of 8).
 * The footprint reaches one voxel below floor(p) and two above, wider than trilinear's: the
 * HDDA's constant-block test (and the leaves' neighbor bounds) assume trilinear's, so a marcher
 * sampling tricubic must not skip or integrate spans in closed form on that test. */
float haze_sample_tricubic(haze_accessor *acc, float x, float y, float z);

/* Tricubic and nearest at a double index-space point: the same reconstructions, with the cell and
 * its fractions taken in double, so they hold anywhere within +-HAZE_SAMPLE_INDEX_LIMIT (the float
 * ones resolve a voxel only below about 2^23). Outside, or at NaN, the background. */
float haze_sample_tricubic_d(haze_accessor *acc, const double p[3]);
float haze_sample_nearest_d(haze_accessor *acc, const double p[3]);

/* Index-space gradient of the filter's reconstruction at (x, y, z) by central differences with
 * h = 1 voxel: g[a] = (f(p + e_a) - f(p - e_a)) / 2, six samples. One voxel is the data's own
 * scale: a smaller step only resolves trilinear's kinks at cell faces (its derivative jumps
 * there), a larger one blurs. Map to world with the inverse transpose of the linear part of
 * index_to_world. Samples out of range read the background; NaN positions give 0. An unknown
 * filter counts as trilinear. Thread-safe with one accessor per thread. */
void haze_sample_gradient(haze_accessor *acc, haze_filter filter, float x, float y, float z,
                          float g[3]);

#ifdef __cplusplus
}
#endif
#endif
