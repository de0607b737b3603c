/* The AVX2 sample kernel. Compiled with -mavx2 (and no FMA) for this file alone; called only when
 * the CPU has AVX2 (sample_kernels.c). See sample_kernels.h.
 *
 * Samples go four at a time while their cells' lower corners lie in one leaf (the common case
 * inside data): positions, floors and fractions in one vector per axis, one test for all four,
 * the corner addresses of all four from the leaf and its 7 neighbor blocks (tree.h's neighbor
 * table, a block per crossing code, so a cell that crosses the leaf's upper x or y faces needs no
 * branch), the corners as 4 pairs of z-adjacent floats (one 64-bit load each), transposed so that
 * the lerps run on the four samples at once. A cell crossing the upper z face reads its corners
 * one by one; a sample outside the leaf moves the accessor, or takes the one-sample path. Every
 * operation is the scalar path's (haze_index_cell, haze_clean_corners, haze_trilerp_d: the same
 * IEEE operations in the same order), so the results agree bit for bit. */
#include "haze/sample_kernels.h"

#include <immintrin.h>
#include <stddef.h>

#include "haze/sampler.h"

/* Floats from one block to the next in tree->leaves, and from a block to its values. */
#define LEAF_FLOATS ((int32_t)(sizeof(haze_leaf) / sizeof(float)))
#define VALUES_AT ((int32_t)(offsetof(haze_leaf, values) / sizeof(float)))

/* The current leaf's 8 blocks (itself, then its neighbors by crossing code) as float offsets of
 * their values from tree->leaves, in a vector and in memory. */
typedef struct leaf_blocks {
    const haze_leaf *leaf; /* NULL: none yet */
    int32_t key[3];        /* its origin */
    __m256i at;
    int32_t at_s[8];
} leaf_blocks;

static void blocks_set(leaf_blocks *b, const haze_tree *tree, const haze_leaf *leaf)
{
    b->leaf = leaf;
    for (int a = 0; a < 3; ++a)
        b->key[a] = leaf->origin[a];
    b->at_s[0] = (int32_t)(leaf - tree->leaves) * LEAF_FLOATS + VALUES_AT;
    for (int n = 1; n < 8; ++n)
        b->at_s[n] = (int32_t)leaf->neighbors[n - 1] * LEAF_FLOATS + VALUES_AT;
    b->at = _mm256_loadu_si256((const __m256i *)(const void *)b->at_s);
}

/* The leaf holding cell corner ijk, through the accessor (which caches it); NULL for a tile. */
static const haze_leaf *leaf_of(haze_accessor *acc, const int32_t ijk[3])
{
    if (haze_accessor_leaf_hit(acc, ijk[0], ijk[1], ijk[2]))
        return acc->leaf;
    const haze_leaf *leaf = haze_accessor_leaf_in_lower(acc, ijk[0], ijk[1], ijk[2]);
    if (leaf == NULL && !haze_accessor_lower_hit(acc, ijk[0], ijk[1], ijk[2]))
        leaf = haze_accessor_leaf(acc, ijk[0], ijk[1], ijk[2]); /* another lower node */
    return leaf;
}

/* The leaf whose window of upper neighbors holds cell ijk and the most of the ray after it:
 * the block below along each axis the ray descends, when that is a leaf and holds the cell's
 * corners; else the cell's own leaf (NULL for a tile). *again: a later cell of the ray would have
 * a longer window (a descending axis at the top of its block). */
static const haze_leaf *window_leaf(haze_accessor *acc, const haze_iray *ray, const int32_t ijk[3],
                                    bool *again)
{
    int32_t at[3];
    bool below = false;
    *again = false;
    for (int a = 0; a < 3; ++a) {
        const bool descends = ray->dir[a] < 0.0;
        const bool down = descends && (ijk[a] & 7) != 7;
        at[a] = (ijk[a] & ~7) - (down ? 8 : 0);
        below |= down;
        *again |= descends && !down;
    }
    if (below) {
        const haze_leaf *leaf = leaf_of(acc, at);
        if (leaf != NULL)
            return leaf;
        *again = false;
    }
    return leaf_of(acc, ijk);
}

/* The 8 corners of the cell at (lx, ly, lz) from the current leaf's origin (each 0..14), one by
 * one. */
static __m256 corners_one_by_one(const float *base, const leaf_blocks *b, uint32_t lx, uint32_t ly,
                                 uint32_t lz)
{
    float c[8];
    for (uint32_t n = 0; n < 8; ++n) {
        const uint32_t ax = lx + (n >> 2), ay = ly + ((n >> 1) & 1u), az = lz + (n & 1u);
        const uint32_t code = (ax >> 3) | ((ay >> 3) << 1) | ((az >> 3) << 2);
        c[n] = base[b->at_s[code] + (int32_t)(((ax & 7u) << 6) | ((ay & 7u) << 3) | (az & 7u))];
    }
    return _mm256_loadu_ps(c);
}

/* One sample at p, as haze_sample_trilinear_clean, its corners from the current leaf's blocks
 * when its cell's corner lies in a leaf. */
static double sample_one(haze_accessor *acc, leaf_blocks *b, const float *base, const double p[3],
                         bool *bad)
{
    int32_t ijk[3];
    double f[3];
    haze_index_cell(p, ijk, f);
    const haze_leaf *leaf = leaf_of(acc, ijk);
    if (leaf == NULL || base == NULL)
        return haze_sample_trilinear_clean(acc, p, bad); /* a tile or nothing holds the corner */
    if (leaf != b->leaf)
        blocks_set(b, acc->tree, leaf);
    float c[8];
    _mm256_storeu_ps(c, corners_one_by_one(base, b, (uint32_t)ijk[0] & 7u, (uint32_t)ijk[1] & 7u,
                                           (uint32_t)ijk[2] & 7u));
    if (haze_clean_corners(c))
        *bad = true;
    return haze_trilerp_d(c, f[0], f[1], f[2]);
}

/* Loads a pair of adjacent floats into the low or high half of a vector. */
static __m128 pair_lo(const float *v)
{
    return _mm_castsi128_ps(_mm_loadl_epi64((const __m128i *)(const void *)v));
}

static __m128 pair_hi(__m128 a, const float *v)
{
    return _mm_loadh_pi(a, (const __m64 *)(const void *)v);
}

/* The ray's origin and direction, broadcast. */
typedef struct ray_vectors {
    __m256d o[3], d[3];
} ray_vectors;

/* Four samples at t[0..3]: how many from the first on have their cells in the current
 * leaf's window (0 to 4), their values in out[] and their bad-corner bits in *bad_bits; ijk0 is the
 * first sample's cell. The lanes after those are computed from voxel 0 and meaningless. */
static int four(const ray_vectors *rv, const leaf_blocks *b, const float *base, const double t[4],
                double out[4], uint64_t *bad_bits, int32_t ijk0[3])
{
    const __m256d tv = _mm256_loadu_pd(t);
    __m128i c[3];
    __m256d f[3];
    for (int a = 0; a < 3; ++a) {
        const __m256d p = _mm256_add_pd(rv->o[a], _mm256_mul_pd(tv, rv->d[a]));
        c[a] = _mm256_cvttpd_epi32(_mm256_floor_pd(p));
        f[a] = _mm256_sub_pd(p, _mm256_cvtepi32_pd(c[a]));
    }
    ijk0[0] = _mm_cvtsi128_si32(c[0]);
    ijk0[1] = _mm_cvtsi128_si32(c[1]);
    ijk0[2] = _mm_cvtsi128_si32(c[2]);
    if (b->leaf == NULL)
        return 0;
    /* Coordinates from the leaf's origin: the cell's 8 corners lie in the leaf and its upper
     * neighbors (the block table's 16^3 window) where all three are 0..14 (unsigned). */
    __m128i x = _mm_sub_epi32(c[0], _mm_set1_epi32(b->key[0]));
    __m128i y = _mm_sub_epi32(c[1], _mm_set1_epi32(b->key[1]));
    __m128i z = _mm_sub_epi32(c[2], _mm_set1_epi32(b->key[2]));
    const __m128i far = _mm_max_epu32(_mm_max_epu32(x, y), z);
    const __m128i m = _mm_cmpeq_epi32(_mm_min_epu32(far, _mm_set1_epi32(14)), far);
    const int inside = _mm_movemask_ps(_mm_castsi128_ps(m));
    if ((inside & 1) == 0)
        return 0;
    const int taken = inside == 0xf ? 4 : __builtin_ctz((unsigned)~inside);
    x = _mm_and_si128(x, m); /* lanes outside read voxel 0 of the leaf, and are dropped */
    y = _mm_and_si128(y, m);
    z = _mm_and_si128(z, m);
    const __m128i seven = _mm_set1_epi32(7);
    const __m128i z_in = _mm_and_si128(z, seven);
    const int z_cross = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(z_in, seven)));
    /* The 4 z-pairs of each cell: (dx, dy) = (0,0) (0,1) in i0's lanes 0-3 and 4-7, (1,0) (1,1)
     * in i1's; a pair's block by its crossing code, its offset in the block. */
    const __m256i seven8 = _mm256_set1_epi32(7);
    const __m128i z_code = _mm_slli_epi32(_mm_srli_epi32(z, 3), 2);
    const __m256i x0 = _mm256_set_m128i(x, x);
    const __m256i x1 = _mm256_add_epi32(x0, _mm256_set1_epi32(1));
    const __m256i yy = _mm256_set_m128i(_mm_add_epi32(y, _mm_set1_epi32(1)), y);
    const __m256i yz_code = _mm256_or_si256(_mm256_slli_epi32(_mm256_srli_epi32(yy, 3), 1),
                                            _mm256_set_m128i(z_code, z_code));
    const __m256i yz_off = _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(yy, seven8), 3),
                                           _mm256_set_m128i(z_in, z_in));
    const __m256i i0 = _mm256_add_epi32(
        _mm256_permutevar8x32_epi32(b->at, _mm256_or_si256(_mm256_srli_epi32(x0, 3), yz_code)),
        _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(x0, seven8), 6), yz_off));
    const __m256i i1 = _mm256_add_epi32(
        _mm256_permutevar8x32_epi32(b->at, _mm256_or_si256(_mm256_srli_epi32(x1, 3), yz_code)),
        _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(x1, seven8), 6), yz_off));
    int32_t at[16] __attribute__((aligned(32)));
    _mm256_store_si256((__m256i *)(void *)at, i0);
    _mm256_store_si256((__m256i *)(void *)(at + 8), i1);
    /* Each sample's 8 corners, c[dx*4 + dy*2 + dz] in lane order. */
    __m256 s[4];
    int32_t lx[4], ly[4], lz[4];
    if (z_cross != 0) {
        _mm_storeu_si128((__m128i *)(void *)lx, x);
        _mm_storeu_si128((__m128i *)(void *)ly, y);
        _mm_storeu_si128((__m128i *)(void *)lz, z);
    }
    for (int j = 0; j < 4; ++j) {
        if ((z_cross >> j) & 1) { /* the pairs straddle the z face */
            s[j] = corners_one_by_one(base, b, (uint32_t)lx[j], (uint32_t)ly[j], (uint32_t)lz[j]);
            continue;
        }
        const __m128 lo = pair_hi(pair_lo(base + at[j]), base + at[j + 4]);
        const __m128 hi = pair_hi(pair_lo(base + at[j + 8]), base + at[j + 12]);
        s[j] = _mm256_set_m128(hi, lo);
    }
    /* Transpose: v[k] holds corners k (low half) and k + 4 (high half) of the four samples. */
    const __m256 t0 = _mm256_unpacklo_ps(s[0], s[1]), t1 = _mm256_unpackhi_ps(s[0], s[1]);
    const __m256 t2 = _mm256_unpacklo_ps(s[2], s[3]), t3 = _mm256_unpackhi_ps(s[2], s[3]);
    __m256 v[4] = {_mm256_shuffle_ps(t0, t2, 0x44), _mm256_shuffle_ps(t0, t2, 0xee),
                   _mm256_shuffle_ps(t1, t3, 0x44), _mm256_shuffle_ps(t1, t3, 0xee)};
    /* Clean-up, as haze_clean_corners: NaN, infinite and negative count as 0. */
    const __m256 zero = _mm256_setzero_ps(), big = _mm256_set1_ps(FLT_MAX);
    __m256 not_ok[4];
    for (int k = 0; k < 4; ++k)
        not_ok[k] = _mm256_or_ps(_mm256_cmp_ps(v[k], zero, _CMP_NGE_UQ),
                                 _mm256_cmp_ps(v[k], big, _CMP_NLE_UQ));
    const int any = _mm256_movemask_ps(
        _mm256_or_ps(_mm256_or_ps(not_ok[0], not_ok[1]), _mm256_or_ps(not_ok[2], not_ok[3])));
    if (any != 0) {
        for (int k = 0; k < 4; ++k)
            v[k] = _mm256_andnot_ps(not_ok[k], v[k]);
        *bad_bits = (uint64_t)((any | (any >> 4)) & 0xf);
    } else {
        *bad_bits = 0;
    }
    /* haze_trilerp_d's lerps on four samples at once: z, then y, then x. */
    __m256d d[8];
    for (int k = 0; k < 4; ++k) {
        d[k] = _mm256_cvtps_pd(_mm256_castps256_ps128(v[k]));
        d[k + 4] = _mm256_cvtps_pd(_mm256_extractf128_ps(v[k], 1));
    }
    const __m256d c00 = _mm256_add_pd(d[0], _mm256_mul_pd(_mm256_sub_pd(d[1], d[0]), f[2]));
    const __m256d c01 = _mm256_add_pd(d[2], _mm256_mul_pd(_mm256_sub_pd(d[3], d[2]), f[2]));
    const __m256d c10 = _mm256_add_pd(d[4], _mm256_mul_pd(_mm256_sub_pd(d[5], d[4]), f[2]));
    const __m256d c11 = _mm256_add_pd(d[6], _mm256_mul_pd(_mm256_sub_pd(d[7], d[6]), f[2]));
    const __m256d c0 = _mm256_add_pd(c00, _mm256_mul_pd(_mm256_sub_pd(c01, c00), f[1]));
    const __m256d c1 = _mm256_add_pd(c10, _mm256_mul_pd(_mm256_sub_pd(c11, c10), f[1]));
    _mm256_storeu_pd(out, _mm256_add_pd(c0, _mm256_mul_pd(_mm256_sub_pd(c1, c0), f[0])));
    return taken;
}

static void trilinear_avx2(haze_accessor *acc, const haze_iray *ray, const double *ts, int n,
                           double *out, uint64_t *bad)
{
    const haze_tree *tree = acc->tree;
    /* Corner offsets are int32 floats from tree->leaves; a tree without leaves has no base (its
     * samples never reach one). Beyond either, the scalar path. */
    const bool fits = (uint64_t)tree->block_count * (uint64_t)LEAF_FLOATS < (uint64_t)INT32_MAX;
    const float *base =
        tree->leaves != NULL && fits ? (const float *)(const void *)tree->leaves : NULL;
    ray_vectors rv;
    for (int a = 0; a < 3; ++a) {
        rv.o[a] = _mm256_set1_pd(ray->origin[a]);
        rv.d[a] = _mm256_set1_pd(ray->dir[a]);
    }
    leaf_blocks b = {.leaf = NULL};
    if (base != NULL && acc->leaf != NULL)
        blocks_set(&b, tree, acc->leaf);
    uint64_t mask = 0;
    bool again = false;
    int s = 0;
    while (s < n) {
        const int left = n - s;
        double tt[4], r[4];
        const double *t4 = ts + s;
        if (left < 4) { /* the last few: repeat the last time, keep only the real ones */
            for (int j = 0; j < 4; ++j)
                tt[j] = ts[s + (j < left ? j : left - 1)];
            t4 = tt;
        }
        int taken = 0;
        uint64_t bits = 0;
        int32_t ijk0[3];
        if (base != NULL)
            taken = four(&rv, &b, base, t4, r, &bits, ijk0);
        if (taken == 0) {
            /* The first sample is outside the current window: a new one, or a tile. */
            if (base != NULL) {
                const haze_leaf *leaf = window_leaf(acc, ray, ijk0, &again);
                if (leaf != NULL && leaf != b.leaf) {
                    blocks_set(&b, tree, leaf);
                    continue;
                }
            }
            const double t = ts[s];
            const double p[3] = {ray->origin[0] + t * ray->dir[0], ray->origin[1] + t * ray->dir[1],
                                 ray->origin[2] + t * ray->dir[2]};
            bool one_bad = false;
            out[s] = sample_one(acc, &b, base, p, &one_bad);
            mask |= (uint64_t)one_bad << s;
            ++s;
            continue;
        }
        if (taken > left)
            taken = left;
        for (int j = 0; j < taken; ++j)
            out[s + j] = r[j];
        mask |= (bits & ((1u << taken) - 1u)) << s;
        s += taken;
        if (again && s < n) {
            /* The window was short: the next cell may anchor a longer one. */
            const double t = ts[s];
            const double p[3] = {ray->origin[0] + t * ray->dir[0], ray->origin[1] + t * ray->dir[1],
                                 ray->origin[2] + t * ray->dir[2]};
            int32_t ijk[3];
            double f[3];
            haze_index_cell(p, ijk, f);
            const haze_leaf *leaf = window_leaf(acc, ray, ijk, &again);
            if (leaf != NULL && leaf != b.leaf)
                blocks_set(&b, tree, leaf);
        }
    }
    *bad = mask;
}

const haze_sample_kernels haze_sample_kernels_avx2_table = {"avx2", trilinear_avx2};
