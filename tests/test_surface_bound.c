/* The per-pixel depth bound of a surface: no ray of a pixel (anywhere in it, its corners too)
 * hits the surface before its bound, a pixel without one sees no surface, the walk started at the
 * bound finds the whole walk's hit to the bit, and the bound is close (a few voxels) in front of
 * the hits. Perspective and orthographic cameras, 2^3 and 8^3 grids, a rotated non-uniformly
 * scaled grid; no bound without a grid or with the eye among the blocks. */
#include "support/unit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/camera.h"
#include "haze/surface.h"
#include "haze/surface_bound.h"
#include "haze/tree.h"
#include "support/trees.h"

static double urand(void)
{
    return (double)rnd() / 2147483648.0;
}

static haze_camera camera(haze_projection p, const double eye[3], const double at[3], int w, int h,
                          double fov_y_deg)
{
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.projection = p;
    memcpy(d.eye, eye, sizeof d.eye);
    memcpy(d.lookat, at, sizeof d.lookat);
    d.fov_y_deg = fov_y_deg;
    d.ortho_width = 60.0;
    d.width = w;
    d.height = h;
    haze_camera cam;
    assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
    return cam;
}

/* Whether the hit is inside the index's grid box (where the bound holds for it). */
static bool hit_in_grid(const haze_surface_index *ix, const haze_surface_hit *h)
{
    for (int a = 0; a < 3; ++a)
        if (!(h->index_pos[a] >= (double)ix->grid_box_min[a] &&
              h->index_pos[a] <= (double)ix->grid_box_max[a]))
            return false;
    return true;
}

typedef struct bound_stats {
    int hits, covered, pixels_hit;
    double gap_sum; /* sum of (hit t - bound) / voxel over hit rays */
} bound_stats;

/* Every pixel of region [x0, x1) x [y0, y1): its 4 corners (just inside) and `inner` random
 * positions, each ray walked whole and from the bound. */
static bound_stats check_bound(const haze_surface_index *ix, const haze_camera *cam, int x0, int y0,
                               int x1, int y1, int inner, double voxel, bool want_whole)
{
    bool whole = false;
    float *bound = haze_surface_depth_bound(ix, cam, x0, y0, x1, y1, NULL, &whole);
    assert_non_null(bound);
    assert_int_equal(whole, want_whole);
    bound_stats st = {0, 0, 0, 0.0};
    const double in = 1.0 - 1e-9;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const double b = bound[(size_t)(y - y0) * (size_t)(x1 - x0) + (size_t)(x - x0)];
            st.covered += isfinite(b);
            bool any = false;
            for (int r = 0; r < 4 + inner; ++r) {
                const double px = x + (r < 4 ? (r & 1) * in : urand());
                const double py = y + (r < 4 ? (r >> 1) * in : urand());
                haze_ray ray;
                haze_camera_ray(cam, px, py, &ray);
                haze_surface_hit hit, from;
                const bool fw = haze_surface_index_intersect(ix, &ray, 0.0, HUGE_VAL, &hit, NULL);
                const bool ff =
                    haze_surface_index_intersect_from(ix, &ray, 0.0, HUGE_VAL, b, &from, NULL);
                if (fw && want_whole && !isfinite(b))
                    fail_msg("pixel %d %d at %.12g %.12g: hit at t %.17g, but no bound", x, y, px,
                             py, hit.t);
                if (fw && !(hit.t >= b) && (want_whole || hit_in_grid(ix, &hit)))
                    fail_msg("pixel %d %d at %.12g %.12g: hit at t %.17g before its bound %.9g", x,
                             y, px, py, hit.t, b);
                if (fw != ff ||
                    (fw && (hit.t != from.t || memcmp(hit.normal, from.normal, sizeof hit.normal))))
                    fail_msg("pixel %d %d: the walk from the bound %s at %.17g, the whole walk %s "
                             "at %.17g",
                             x, y, ff ? "hits" : "misses", ff ? from.t : 0.0,
                             fw ? "hits" : "misses", fw ? hit.t : 0.0);
                if (fw) {
                    st.hits++;
                    st.gap_sum += (hit.t - b) / voxel;
                    any = true;
                }
            }
            st.pixels_hit += any;
        }
    free(bound);
    return st;
}

/* A sphere of radius 20 voxels seen whole at 96x72 by both projections: bounded hits, covered
 * pixels close to the hit ones, the bound a few voxels in front of the hits. Its grid does not
 * hold the whole surface: the root blocks across x = 0 straddle by their coarse footprint. */
static void test_sphere_both_projections(void **state)
{
    (void)state;
    trees_seed(31);
    sphere s;
    haze_tree *t = sphere_at_node_corner(&s);
    haze_surface_index *ix = NULL;
    assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &ix, NULL), HAZE_OK);
    assert_int_equal(ix->grid_lg, 1);
    const double eye[3] = {60.0, 50.0, 90.0};
    for (int p = 0; p < 2; ++p) {
        const haze_camera cam =
            camera(p ? HAZE_PROJECTION_ORTHOGRAPHIC : HAZE_PROJECTION_PERSPECTIVE, eye, s.center,
                   96, 72, 30.0);
        const bound_stats st = check_bound(ix, &cam, 0, 0, 96, 72, 6, 1.0, false);
        print_message("%s: %d hits over %d pixels, %d covered, bound %.2f voxels in front\n",
                      p ? "orthographic" : "perspective", st.hits, st.pixels_hit, st.covered,
                      st.gap_sum / st.hits);
        assert_true(st.hits > 2000);
        /* The covered pixels are the hit ones and a rim of a block and a pixel or two (the
         * sphere is 40 pixels across); the bound is a block's depth and the rim's in front. */
        assert_true(st.covered >= st.pixels_hit);
        assert_true(st.covered < st.pixels_hit * 8 / 5);
        assert_true(st.gap_sum / st.hits < 6.0);
        /* A region: its own pixels, the same bounds. */
        const bound_stats sr = check_bound(ix, &cam, 23, 17, 71, 50, 2, 1.0, false);
        assert_true(sr.hits > 500);
    }
    haze_surface_index_destroy(ix);
    haze_tree_destroy(t);
}

/* A rotated, non-uniformly scaled grid far from the origin: the blocks' corners go through its
 * transform. */
static void test_transformed_grid(void **state)
{
    (void)state;
    trees_seed(32);
    const double a = 0.6, sc[3] = {0.5, 1.3, 0.8};
    const double R[3][3] = {{cos(a), -sin(a), 0},
                            {sin(a) * 0.6, cos(a) * 0.6, -0.8},
                            {sin(a) * 0.8, cos(a) * 0.8, 0.6}};
    const int32_t ic[3] = {5000, -3000, 700};
    const double wc[3] = {1.0e3, -2.0e3, 3.0e2};
    double m[4][4];
    affine_placed(R, sc, ic, wc, m);
    const sphere s = {{wc[0], wc[1], wc[2]}, 10.0};
    const int32_t lo[3] = {ic[0] - 26, ic[1] - 12, ic[2] - 17};
    const int32_t hi[3] = {ic[0] + 26, ic[1] + 12, ic[2] + 17};
    haze_tree *t = sphere_level_set(&s, lo, hi, 1.5, (const double(*)[4])m);
    haze_surface_index *ix = NULL;
    assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &ix, NULL), HAZE_OK);
    assert_non_null(ix->grid);
    const double eye[3] = {wc[0] + 30.0, wc[1] - 25.0, wc[2] + 40.0};
    const haze_camera cam = camera(HAZE_PROJECTION_PERSPECTIVE, eye, s.center, 80, 60, 30.0);
    const bound_stats st = check_bound(ix, &cam, 0, 0, 80, 60, 6, 1.0, true);
    print_message("transformed: %d hits over %d pixels, %d covered, bound %.2f world units in "
                  "front\n",
                  st.hits, st.pixels_hit, st.covered, st.gap_sum / st.hits);
    assert_true(st.hits > 1000);
    assert_true(st.covered < st.pixels_hit * 2);
    /* Within the world box of a 2^3 block (about 5 units across under this transform). */
    assert_true(st.gap_sum / st.hits < 5.0);
    haze_surface_index_destroy(ix);
    haze_tree_destroy(t);
}

/* Two spheres about f voxels apart on each axis, in bands of 3 voxels. */
static haze_tree *two_spheres(double f, sphere s[2])
{
    s[0] = (sphere){{-3.7, 2.2, 5.1}, 12.0};
    s[1] = (sphere){{f + 2.5, f - 1.9, f + 5.9}, 14.0};
    const int32_t lo[2][3] = {{-20, -20, -20}, {(int32_t)f - 20, (int32_t)f - 24, (int32_t)f - 16}};
    const int32_t hi[2][3] = {{20, 20, 25}, {(int32_t)f + 24, (int32_t)f + 20, (int32_t)f + 28}};
    return spheres_level_set(s, 2, lo, hi, 3.0, NULL);
}

/* Two spheres 400 voxels apart: a grid of 8^3 blocks, the bound from them (tiles around it
 * straddle by their coarse footprint: not the whole surface). */
static void test_block_grid(void **state)
{
    (void)state;
    trees_seed(33);
    const double f = 400.0;
    sphere s[2];
    haze_tree *t = two_spheres(f, s);
    haze_surface_index *ix = NULL;
    assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &ix, NULL), HAZE_OK);
    assert_int_equal(ix->grid_lg, 3);
    const double eye[3] = {512.5, 288.0, 445.9};
    const haze_camera cam = camera(HAZE_PROJECTION_PERSPECTIVE, eye, s[1].center, 128, 96, 30.0);
    const bound_stats st = check_bound(ix, &cam, 0, 0, 128, 96, 4, 1.0, false);
    print_message("8^3 blocks: %d hits over %d pixels, %d covered, bound %.2f voxels in front\n",
                  st.hits, st.pixels_hit, st.covered, st.gap_sum / st.hits);
    assert_true(st.hits > 1000);
    assert_true(st.covered < st.pixels_hit * 3);
    assert_true(st.gap_sum / st.hits < 12.0);
    haze_surface_index_destroy(ix);
    haze_tree_destroy(t);
}

/* No bound: without a grid (spheres too far apart), with the eye inside the surface's blocks. */
static void test_no_bound(void **state)
{
    (void)state;
    trees_seed(34);
    const double f = 3000.0;
    sphere s[2];
    haze_tree *t = two_spheres(f, s);
    haze_surface_index *ix = NULL;
    assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &ix, NULL), HAZE_OK);
    assert_null(ix->grid);
    bool whole = true;
    const double eye[3] = {0.0, 0.0, 100.0}, at[3] = {0.0, 0.0, 0.0};
    haze_camera cam = camera(HAZE_PROJECTION_PERSPECTIVE, eye, at, 16, 12, 30.0);
    assert_null(haze_surface_depth_bound(ix, &cam, 0, 0, 16, 12, NULL, &whole));
    haze_surface_index_destroy(ix);
    haze_tree_destroy(t);

    sphere one;
    t = sphere_at_node_corner(&one);
    assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &ix, NULL), HAZE_OK);
    const double on_surface[3] = {148.3, -0.6, 0.35}, away[3] = {300.0, 0.0, 0.0};
    cam = camera(HAZE_PROJECTION_PERSPECTIVE, on_surface, away, 16, 12, 30.0);
    assert_null(haze_surface_depth_bound(ix, &cam, 0, 0, 16, 12, NULL, &whole));
    haze_surface_index_destroy(ix);
    haze_tree_destroy(t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sphere_both_projections),
        cmocka_unit_test(test_transformed_grid),
        cmocka_unit_test(test_block_grid),
        cmocka_unit_test(test_no_bound),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
