/* The AVX2 sample kernel. Compiled with -mavx2 (and no FMA) for this file alone; called only when
 * the CPU has AVX2 (sample_kernels.c). See sample_kernels.h.
 *
 * A sample's 8 corners come from one gather, without a branch on whether the cell crosses the
 * leaf's upper faces: the leaf and its 7 neighbor blocks (tree.h's neighbor table) are held as 8
 * block indices, a corner's block is a permute of them by its crossing code, and its voxel is
 * the in-block offset. The lerps are haze_trilerp_d's, lane for lane, so the result is the
 * scalar path's bit for bit. */
#include "haze/sample_kernels.h"

#include <immintrin.h>
#include <stddef.h>

#include "haze/sampler.h"

/* Floats from one block to the next in tree->leaves, and from a block to its values. */
#define LEAF_FLOATS ((int32_t)(sizeof(haze_leaf) / sizeof(float)))
#define VALUES_AT ((int32_t)(offsetof(haze_leaf, values) / sizeof(float)))

/* The blocks of the current leaf: its index and its neighbors', one per crossing code. */
static __m256i leaf_blocks(const haze_tree *tree, const haze_leaf *leaf)
{
    const int32_t self = (int32_t)(leaf - tree->leaves);
    const uint32_t *n = leaf->neighbors;
    return _mm256_setr_epi32(self, (int32_t)n[0], (int32_t)n[1], (int32_t)n[2], (int32_t)n[3],
                             (int32_t)n[4], (int32_t)n[5], (int32_t)n[6]);
}

static void trilinear_avx2(haze_accessor *acc, const haze_iray *ray, const double *ts, int n,
                           double *out, uint64_t *bad)
{
    const haze_tree *tree = acc->tree;
    /* Corner indices are int32 floats from tree->leaves: beyond that, the scalar path. */
    const bool fits = (uint64_t)tree->block_count * (uint64_t)LEAF_FLOATS < (uint64_t)INT32_MAX;
    /* A tree without leaves has no base (its samples never reach one). */
    const float *base =
        tree->leaves != NULL ? (const float *)(const void *)tree->leaves + VALUES_AT : NULL;
    /* Corner n = dx*4 + dy*2 + dz in lane n. */
    const __m256i dx = _mm256_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1);
    const __m256i dy = _mm256_setr_epi32(0, 0, 1, 1, 0, 0, 1, 1);
    const __m256i dz = _mm256_setr_epi32(0, 1, 0, 1, 0, 1, 0, 1);
    const __m256i seven = _mm256_set1_epi32(7), stride = _mm256_set1_epi32(LEAF_FLOATS);
    /* Even corners (z = 0) to the low half, odd ones to the high half: the z lerp's operands. */
    const __m256i by_z = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
    const __m256 zero = _mm256_setzero_ps(), big = _mm256_set1_ps(FLT_MAX);
    const haze_leaf *cur = NULL;
    __m256i blocks = _mm256_setzero_si256();
    uint64_t mask = 0;
    for (int s = 0; s < n; ++s) {
        const double t = ts[s];
        const double p[3] = {ray->origin[0] + t * ray->dir[0], ray->origin[1] + t * ray->dir[1],
                             ray->origin[2] + t * ray->dir[2]};
        int32_t ijk[3];
        double f[3];
        for (int a = 0; a < 3; ++a) {
            const int32_t tr = (int32_t)p[a];
            ijk[a] = tr - (p[a] < (double)tr);
            f[a] = p[a] - (double)ijk[a];
        }
        const haze_leaf *leaf = NULL;
        if (haze_accessor_leaf_hit(acc, ijk[0], ijk[1], ijk[2]))
            leaf = acc->leaf;
        else
            leaf = haze_accessor_leaf_in_lower(acc, ijk[0], ijk[1], ijk[2]);
        if (leaf == NULL && !haze_accessor_lower_hit(acc, ijk[0], ijk[1], ijk[2]))
            leaf = haze_accessor_leaf(acc, ijk[0], ijk[1], ijk[2]); /* another lower node */
        if (leaf == NULL || !fits) {
            /* A tile or nothing holds the corner: the scalar path. */
            bool b = false;
            out[s] = haze_sample_trilinear_clean(acc, p, &b);
            mask |= (uint64_t)b << s;
            continue;
        }
        if (leaf != cur) {
            cur = leaf;
            blocks = leaf_blocks(tree, leaf);
        }
        /* Per corner: its coordinate in the leaf (0..8), its block, its offset there. */
        const __m256i ax = _mm256_add_epi32(_mm256_set1_epi32(ijk[0] & 7), dx);
        const __m256i ay = _mm256_add_epi32(_mm256_set1_epi32(ijk[1] & 7), dy);
        const __m256i az = _mm256_add_epi32(_mm256_set1_epi32(ijk[2] & 7), dz);
        const __m256i code =
            _mm256_or_si256(_mm256_srli_epi32(ax, 3),
                            _mm256_or_si256(_mm256_slli_epi32(_mm256_srli_epi32(ay, 3), 1),
                                            _mm256_slli_epi32(_mm256_srli_epi32(az, 3), 2)));
        const __m256i off =
            _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(ax, seven), 6),
                            _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(ay, seven), 3),
                                            _mm256_and_si256(az, seven)));
        const __m256i block = _mm256_permutevar8x32_epi32(blocks, code);
        const __m256i idx = _mm256_add_epi32(_mm256_mullo_epi32(block, stride), off);
        int32_t at[8] __attribute__((aligned(32)));
        _mm256_store_si256((__m256i *)(void *)at, idx);
        __m256 c = _mm256_setr_ps(base[at[0]], base[at[1]], base[at[2]], base[at[3]], base[at[4]],
                                  base[at[5]], base[at[6]], base[at[7]]);
        /* Clean-up, as haze_clean_corners: NaN, infinite and negative count as 0. */
        const __m256 ok =
            _mm256_and_ps(_mm256_cmp_ps(c, zero, _CMP_GE_OQ), _mm256_cmp_ps(c, big, _CMP_LE_OQ));
        if (_mm256_movemask_ps(ok) != 0xff) {
            c = _mm256_and_ps(c, ok);
            mask |= (uint64_t)1 << s;
        }
        /* haze_trilerp_d's lerps: z (four at once), then y (two), then x. */
        c = _mm256_permutevar8x32_ps(c, by_z);
        const __m256d lo = _mm256_cvtps_pd(_mm256_castps256_ps128(c));
        const __m256d hi = _mm256_cvtps_pd(_mm256_extractf128_ps(c, 1));
        const __m256d zl = _mm256_add_pd(
            lo, _mm256_mul_pd(_mm256_sub_pd(hi, lo), _mm256_set1_pd(f[2]))); /* c00 c01 c10 c11 */
        const __m128d y0 =
            _mm_unpacklo_pd(_mm256_castpd256_pd128(zl), _mm256_extractf128_pd(zl, 1)); /* c00 c10 */
        const __m128d y1 =
            _mm_unpackhi_pd(_mm256_castpd256_pd128(zl), _mm256_extractf128_pd(zl, 1)); /* c01 c11 */
        const __m128d yl =
            _mm_add_pd(y0, _mm_mul_pd(_mm_sub_pd(y1, y0), _mm_set1_pd(f[1]))); /* c0 c1 */
        const double c0 = _mm_cvtsd_f64(yl), c1 = _mm_cvtsd_f64(_mm_unpackhi_pd(yl, yl));
        out[s] = c0 + (c1 - c0) * f[0];
    }
    *bad = mask;
}

const haze_sample_kernels haze_sample_kernels_avx2_table = {"avx2", trilinear_avx2};
