#include "haze/sampler.h"
#include "enum_names.h"

#include <string.h>

static const char *const filter_names[] = {"nearest", "trilinear", "tricubic"};

int haze_filter_parse(const char *name)
{
    return haze_enum_parse(filter_names, HAZE_ENUM_COUNT(filter_names), name);
}

const char *haze_filter_name(haze_filter v)
{
    return haze_enum_name(filter_names, HAZE_ENUM_COUNT(filter_names), (int)v);
}

/* The value at (i,j,k), read from the cached lower node's slot when it holds it (a leaf's voxel
 * or a tile), else through the accessor: haze_accessor_value's answer without its probe. */
static float value_near(haze_accessor *acc, int32_t i, int32_t j, int32_t k)
{
    if (!haze_accessor_lower_hit(acc, i, j, k))
        return haze_accessor_value(acc, i, j, k);
    const haze_lower *l = acc->lower;
    const uint32_t n = haze_lower_offset(i, j, k);
    if (haze_mask_on(l->child_mask, n))
        return acc->tree->leaves[l->slots[n].child].values[haze_leaf_offset(i, j, k)];
    return l->slots[n].value;
}

void haze_sample_cell_slow(haze_accessor *acc, int32_t i, int32_t j, int32_t k, float c[8])
{
    /* The cached lower node answers for its own slots (a tile beside data, inside a DATA span, is
     * the common case here); only a corner outside it needs a probe. */
    const haze_leaf *leaf = haze_accessor_leaf_in_lower(acc, i, j, k);
    if (leaf == NULL && !haze_accessor_lower_hit(acc, i, j, k))
        leaf = haze_accessor_leaf(acc, i, j, k);
    if (leaf != NULL) {
        haze_leaf_cell(acc->tree, leaf, i, j, k, c);
        return;
    }
    /* A tile or unstored region holds the corner; neighbors across the block may be leaves. */
    if ((i & 7) != 7 && (j & 7) != 7 && (k & 7) != 7) {
        const float t = value_near(acc, i, j, k);
        for (int n = 0; n < 8; ++n)
            c[n] = t;
        return;
    }
    for (int n = 0; n < 8; ++n) {
        /* i + 1 must not overflow: callers keep |i| < HAZE_SAMPLE_INDEX_LIMIT. */
        c[n] = value_near(acc, i + (n >> 2), j + ((n >> 1) & 1), k + (n & 1));
    }
}

/* Uniform cubic B-spline weights at fraction t in [0, 1] for voxels floor-1 .. floor+2. */
static void bspline_weights(float t, double w[4])
{
    const double u = (double)t, u2 = u * u, u3 = u2 * u, s = 1.0 - u;
    w[0] = s * s * s * (1.0 / 6.0);
    w[1] = (3.0 * u3 - 6.0 * u2 + 4.0) * (1.0 / 6.0);
    w[2] = (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) * (1.0 / 6.0);
    w[3] = u3 * (1.0 / 6.0);
}

/* The weighted sum over a 4^3 block of values v[a*sx + b*sy + c] (x, y, z strides). The x and y
 * weights go first, into four independent z lanes (four short dependency chains), then z. */
static float bspline_sum(const float *v, uint32_t sx, uint32_t sy, const double wx[4],
                         const double wy[4], const double wz[4])
{
    double lane[4] = {0.0, 0.0, 0.0, 0.0};
    for (uint32_t a = 0; a < 4; ++a)
        for (uint32_t b = 0; b < 4; ++b) {
            const double w = wx[a] * wy[b];
            const float *row = v + a * sx + b * sy;
            for (uint32_t c = 0; c < 4; ++c)
                lane[c] += w * (double)row[c];
        }
    return (float)(wz[0] * lane[0] + wz[1] * lane[1] + wz[2] * lane[2] + wz[3] * lane[3]);
}

/* The tricubic sum for the cell floor(p) = (fi, fj, fk) at fractions (tx, ty, tz) in [0, 1]; the
 * footprint's corner + 11 must not overflow (|fi| < 2^31 - 12). */
static float tricubic_at(haze_accessor *acc, int32_t fi, int32_t fj, int32_t fk, float tx, float ty,
                         float tz)
{
    double wx[4], wy[4], wz[4];
    bspline_weights(tx, wx);
    bspline_weights(ty, wy);
    bspline_weights(tz, wz);
    /* The footprint's lower corner. */
    const int32_t i0 = fi - 1, j0 = fj - 1, k0 = fk - 1;
    const uint32_t lx = (uint32_t)i0 & 7u, ly = (uint32_t)j0 & 7u, lz = (uint32_t)k0 & 7u;
    const haze_leaf *leaf = haze_accessor_leaf(acc, i0, j0, k0);

    /* ---- Fast path: the footprint lies in the corner's leaf ---- */
    if (leaf != NULL && (lx <= 4u) & (ly <= 4u) & (lz <= 4u))
        return bspline_sum(&leaf->values[(lx << 6) | (ly << 3) | lz], 64u, 8u, wx, wy, wz);

    /* ---- The footprint crosses into up to 7 more 8^3 blocks ---- */
    /* Per axis, which block (0 or 1 from the corner's) and which offset in it each of the four
     * voxels falls on; block codes are dx | dy << 1 | dz << 2. */
    uint32_t xb[4], yb[4], zb[4], xo[4], yo[4], zo[4];
    for (uint32_t a = 0; a < 4; ++a) {
        xb[a] = (lx + a) >> 3;
        yb[a] = ((ly + a) >> 3) << 1;
        zb[a] = ((lz + a) >> 3) << 2;
        xo[a] = ((lx + a) & 7u) << 6;
        yo[a] = ((ly + a) & 7u) << 3;
        zo[a] = (lz + a) & 7u;
    }
    float v[64];
    if (leaf != NULL) {
        /* The corner's leaf and the 7 blocks of its neighbor table (leaves or constant blocks,
         * all full 8^3 arrays) hold the whole footprint. */
        const haze_leaf *blocks = acc->tree->leaves;
        const float *block[8];
        block[0] = leaf->values;
        for (uint32_t c = 1; c < 8; ++c)
            block[c] = blocks[leaf->neighbors[c - 1]].values;
        for (uint32_t a = 0; a < 4; ++a)
            for (uint32_t b = 0; b < 4; ++b) {
                const uint32_t code = xb[a] | yb[b], base = xo[a] | yo[b];
                for (uint32_t c = 0; c < 4; ++c)
                    v[(a << 4) | (b << 2) | c] = block[code | zb[c]][base | zo[c]];
            }
        return bspline_sum(v, 16u, 4u, wx, wy, wz);
    }
    /* No leaf at the corner (a tile or background there): probe each block the footprint
     * reaches. A block without a leaf is one constant (a tile or background), read through a
     * zero offset mask. */
    const uint32_t cross = (lx > 4u) | ((uint32_t)(ly > 4u) << 1) | ((uint32_t)(lz > 4u) << 2);
    const float *block[8];
    uint32_t mask[8];
    float constant[8];
    for (uint32_t c = 0; c < 8; ++c) {
        block[c] = NULL;
        mask[c] = 0u;
        if ((c & ~cross) != 0u) /* not reached by the footprint */
            continue;
        const int32_t bi = (i0 & ~7) + 8 * (int32_t)(c & 1u);
        const int32_t bj = (j0 & ~7) + 8 * (int32_t)((c >> 1) & 1u);
        const int32_t bk = (k0 & ~7) + 8 * (int32_t)(c >> 2);
        const haze_leaf *b = haze_accessor_leaf(acc, bi, bj, bk);
        if (b != NULL) {
            block[c] = b->values;
            mask[c] = 511u;
        } else {
            constant[c] = haze_accessor_value(acc, bi, bj, bk);
            block[c] = &constant[c];
        }
    }
    for (uint32_t a = 0; a < 4; ++a)
        for (uint32_t b = 0; b < 4; ++b)
            for (uint32_t c = 0; c < 4; ++c) {
                const uint32_t code = xb[a] | yb[b] | zb[c];
                v[(a << 4) | (b << 2) | c] = block[code][(xo[a] | yo[b] | zo[c]) & mask[code]];
            }
    return bspline_sum(v, 16u, 4u, wx, wy, wz);
}

float haze_sample_tricubic(haze_accessor *acc, float x, float y, float z)
{
    if (!((fabsf(x) < HAZE_SAMPLE_COORD_LIMIT) & (fabsf(y) < HAZE_SAMPLE_COORD_LIMIT) &
          (fabsf(z) < HAZE_SAMPLE_COORD_LIMIT)))
        return acc->tree->background;
    const int32_t fi = haze_floor_i32(x), fj = haze_floor_i32(y), fk = haze_floor_i32(z);
    return tricubic_at(acc, fi, fj, fk, x - (float)fi, y - (float)fj, z - (float)fk);
}

/* Whether p is within the double samplers' range (NaN is not). */
static bool in_index_range(const double p[3])
{
    const double lim = HAZE_SAMPLE_INDEX_LIMIT;
    return fabs(p[0]) < lim && fabs(p[1]) < lim && fabs(p[2]) < lim;
}

float haze_sample_tricubic_d(haze_accessor *acc, const double p[3])
{
    if (!in_index_range(p))
        return acc->tree->background;
    int32_t f[3];
    float t[3];
    for (int a = 0; a < 3; ++a) {
        const double fl = floor(p[a]);
        f[a] = (int32_t)fl;
        t[a] = (float)(p[a] - fl);
    }
    return tricubic_at(acc, f[0], f[1], f[2], t[0], t[1], t[2]);
}

float haze_sample_nearest_d(haze_accessor *acc, const double p[3])
{
    if (!in_index_range(p))
        return acc->tree->background;
    return haze_accessor_value(acc, (int32_t)floor(p[0] + 0.5), (int32_t)floor(p[1] + 0.5),
                               (int32_t)floor(p[2] + 0.5));
}

static float sample_filtered(haze_accessor *acc, haze_filter filter, float x, float y, float z)
{
    switch (filter) {
    case HAZE_FILTER_NEAREST:
        return haze_sample_nearest(acc, x, y, z);
    case HAZE_FILTER_TRICUBIC:
        return haze_sample_tricubic(acc, x, y, z);
    case HAZE_FILTER_TRILINEAR:
    default:
        return haze_sample_trilinear(acc, x, y, z);
    }
}

void haze_sample_gradient(haze_accessor *acc, haze_filter filter, float x, float y, float z,
                          float g[3])
{
    if (isnan(x) || isnan(y) || isnan(z)) {
        g[0] = g[1] = g[2] = 0.0f;
        return;
    }
    g[0] = 0.5f * (sample_filtered(acc, filter, x + 1.0f, y, z) -
                   sample_filtered(acc, filter, x - 1.0f, y, z));
    g[1] = 0.5f * (sample_filtered(acc, filter, x, y + 1.0f, z) -
                   sample_filtered(acc, filter, x, y - 1.0f, z));
    g[2] = 0.5f * (sample_filtered(acc, filter, x, y, z + 1.0f) -
                   sample_filtered(acc, filter, x, y, z - 1.0f));
}
