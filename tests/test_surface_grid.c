/* The surface index's block grid: its distances against brute force over the cells, and the walk
 * over it against the walk down the tree's levels (the same hits to the bit) at each of its block
 * sizes, 2^3 cells and 8^3, and past its size limit (no grid). */
#include "support/unit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/surface.h"
#include "haze/tree.h"
#include "support/trees.h"

static double urand(void)
{
    return (double)rnd() / 2147483648.0;
}

static int64_t cheb(const int64_t a[3], const int64_t b[3])
{
    int64_t m = 0;
    for (int i = 0; i < 3; ++i) {
        const int64_t d = a[i] > b[i] ? a[i] - b[i] : b[i] - a[i];
        m = d > m ? d : m;
    }
    return m;
}

static uint8_t grid_byte(const haze_surface_index *ix, int64_t x, int64_t y, int64_t z)
{
    return ix->grid[(x * ix->grid_n[1] + y) * ix->grid_n[2] + z];
}

/* Every cell of a block at distance d > 0 has its corners on the block's side (checked near the
 * surface and on a sample farther out), so every cell that straddles the isovalue is in a block at
 * distance 0; d is the chessboard distance to the nearest block at 0 (capped at
 * HAZE_SURFACE_GRID_FAR). */
static void check_distances(const haze_tree *t, const haze_surface_index *ix)
{
    const int lg = ix->grid_lg, size = 1 << lg;
    const int64_t *n = ix->grid_n;
    int64_t zeros = 0, far = 0;
    int64_t(*zero_at)[3] = malloc((size_t)(n[0] * n[1] * n[2]) * sizeof *zero_at);
    assert_non_null(zero_at);
    for (int64_t x = 0; x < n[0]; ++x)
        for (int64_t y = 0; y < n[1]; ++y)
            for (int64_t z = 0; z < n[2]; ++z) {
                const uint8_t v = grid_byte(ix, x, y, z);
                if ((v & HAZE_SURFACE_GRID_DIST) == 0) {
                    memcpy(zero_at[zeros++], (int64_t[3]){x, y, z}, sizeof *zero_at);
                    continue;
                }
                /* The cells of the blocks near the surface, and of one in 61 farther. */
                if ((v & HAZE_SURFACE_GRID_DIST) > 2 && ((x * n[1] + y) * n[2] + z) % 61 != 0)
                    continue;
                const int64_t o[3] = {(ix->grid_lo[0] + x) * size, (ix->grid_lo[1] + y) * size,
                                      (ix->grid_lo[2] + z) * size};
                for (int c = 0; c < size * size * size; ++c) {
                    const int32_t i = (int32_t)(o[0] + c / (size * size)),
                                  j = (int32_t)(o[1] + (c / size) % size),
                                  k = (int32_t)(o[2] + c % size);
                    float lo = INFINITY, hi = -INFINITY;
                    for (int q = 0; q < 8; ++q) {
                        const float f =
                            haze_tree_value(t, i + (q >> 2), j + ((q >> 1) & 1), k + (q & 1));
                        lo = f < lo ? f : lo;
                        hi = f > hi ? f : hi;
                    }
                    const bool above = (v & HAZE_SURFACE_GRID_ABOVE) != 0;
                    if (above ? !(lo > ix->isovalue) : !(hi < ix->isovalue))
                        fail_msg("cell %d %d %d: corners %g..%g, its block says %s and %d away", i,
                                 j, k, lo, hi, above ? "above" : "below", v & 0x7f);
                }
            }
    assert_true(zeros > 0);
    for (int64_t x = 0; x < n[0]; ++x)
        for (int64_t y = 0; y < n[1]; ++y)
            for (int64_t z = 0; z < n[2]; ++z) {
                const int64_t b[3] = {x, y, z};
                int64_t best = HAZE_SURFACE_GRID_FAR;
                for (int64_t s = 0; s < zeros; ++s) {
                    const int64_t d = cheb(b, zero_at[s]);
                    best = d < best ? d : best;
                }
                far += best == HAZE_SURFACE_GRID_FAR;
                assert_int_equal(grid_byte(ix, x, y, z) & HAZE_SURFACE_GRID_DIST, best);
            }
    print_message("grid of %lld^3-cell blocks %lld x %lld x %lld: %lld straddle, %lld far\n",
                  (long long)size, (long long)n[0], (long long)n[1], (long long)n[2],
                  (long long)zeros, (long long)far);
    free(zero_at);
}

/* The index without its grid: the walk down the levels. */
static haze_surface_index *levels_only(const haze_tree *t)
{
    haze_surface_index *ix = NULL;
    assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &ix, NULL), HAZE_OK);
    free(ix->grid);
    free(ix->leaf_of);
    ix->grid = NULL;
    ix->leaf_of = NULL;
    return ix;
}

/* count rays from random points of the box [lo, hi] (world = index here) toward random points
 * near one of the spheres, some axis-parallel, some starting inside: both walks must agree. */
static void compare_walks(const haze_tree *t, const sphere *sp, int spheres, const double lo[3],
                          const double hi[3], int count, int *hits)
{
    haze_surface_index *grid = NULL;
    assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &grid, NULL), HAZE_OK);
    assert_non_null(grid->grid);
    haze_surface_index *levels = levels_only(t);
    for (int r = 0; r < count; ++r) {
        const sphere *s = &sp[r % spheres];
        haze_ray ray;
        double len = 0.0;
        for (int a = 0; a < 3; ++a) {
            ray.origin[a] = lo[a] + urand() * (hi[a] - lo[a]);
            if (r % 7 == 3) /* inside the sphere */
                ray.origin[a] = s->center[a] + (urand() - 0.5) * s->radius;
            ray.dir[a] = s->center[a] + (urand() - 0.5) * 2.4 * s->radius - ray.origin[a];
        }
        if (r % 5 == 1) /* axis-parallel */
            for (int a = 0; a < 3; ++a)
                if (a != r % 3)
                    ray.dir[a] = 0.0;
        for (int a = 0; a < 3; ++a)
            len += ray.dir[a] * ray.dir[a];
        len = sqrt(len);
        if (!(len > 0.0))
            continue;
        for (int a = 0; a < 3; ++a)
            ray.dir[a] /= len;
        haze_surface_hit hg, hl;
        const bool fg = haze_surface_index_intersect(grid, &ray, 0.0, 1e4, &hg, NULL);
        const bool fl = haze_surface_index_intersect(levels, &ray, 0.0, 1e4, &hl, NULL);
        if (fg != fl || (fg && (hg.t != hl.t || memcmp(hg.normal, hl.normal, sizeof hg.normal))))
            fail_msg("ray %d (origin %.17g %.17g %.17g dir %.17g %.17g %.17g): grid %s t %.17g, "
                     "levels %s t %.17g",
                     r, ray.origin[0], ray.origin[1], ray.origin[2], ray.dir[0], ray.dir[1],
                     ray.dir[2], fg ? "hits" : "misses", fg ? hg.t : 0.0, fl ? "hits" : "misses",
                     fl ? hl.t : 0.0);
        assert_int_equal(haze_surface_occluded(grid, &ray, 0.0, 1e4, NULL),
                         haze_surface_occluded(levels, &ray, 0.0, 1e4, NULL));
        *hits += fg;
    }
    haze_surface_index_destroy(grid);
    haze_surface_index_destroy(levels);
}

static void test_pair_grid(void **state)
{
    (void)state;
    trees_seed(5);
    sphere s;
    haze_tree *t = sphere_at_node_corner(&s);
    haze_surface_index *ix = NULL;
    assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &ix, NULL), HAZE_OK);
    assert_non_null(ix->grid);
    assert_int_equal(ix->grid_lg, 1);
    check_distances(t, ix);
    haze_surface_index_destroy(ix);
    int hits = 0;
    const double blo[3] = {95, -35, -35}, bhi[3] = {165, 35, 35};
    compare_walks(t, &s, 1, blo, bhi, 3000, &hits);
    assert_true(hits > 1000);
    haze_tree_destroy(t);
}

/* Two spheres far apart: too many 2^3 blocks between them for the grid, so 8^3 ones; farther
 * apart, too many of those too, and no grid (the walk down the levels). */
static void test_block_grid_and_none(void **state)
{
    (void)state;
    trees_seed(6);
    const double apart[2] = {400.0, 3000.0};
    for (int k = 0; k < 2; ++k) {
        const double f = apart[k];
        const sphere s[2] = {{{-3.7, 2.2, 5.1}, 12.0}, {{f + 2.5, f - 1.9, f + 5.9}, 14.0}};
        const int32_t lo[2][3] = {{-20, -20, -20},
                                  {(int32_t)f - 20, (int32_t)f - 24, (int32_t)f - 16}};
        const int32_t hi[2][3] = {{20, 20, 25},
                                  {(int32_t)f + 24, (int32_t)f + 20, (int32_t)f + 28}};
        haze_tree *t = spheres_level_set(s, 2, lo, hi, 3.0, NULL);
        haze_surface_index *ix = NULL;
        assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &ix, NULL), HAZE_OK);
        if (k == 0) {
            assert_non_null(ix->grid);
            assert_int_equal(ix->grid_lg, 3);
            assert_null(ix->leaf_of);
            check_distances(t, ix);
            int hits = 0;
            const double blo[3] = {-30, -30, -30}, bhi[3] = {f + 40, f + 40, f + 40};
            compare_walks(t, s, 2, blo, bhi, 3000, &hits);
            assert_true(hits > 1000);
        } else {
            assert_null(ix->grid);
        }
        haze_surface_index_destroy(ix);
        haze_tree_destroy(t);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pair_grid),
        cmocka_unit_test(test_block_grid_and_none),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
