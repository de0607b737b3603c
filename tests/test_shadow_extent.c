/* Shadow extent maps (shadow_extent.h): exact reach for a single leaf; conservative on random
 * trees under identity and rotated, scaled, far-placed transforms for axis-aligned, diagonal and
 * random light directions (no density beyond the reach, checked by an independent integral and by
 * the exact estimator); shadow rays cut there give bit-identical optical depth with march and
 * exact; the cases where no map is built. */
#include "support/unit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "haze/integrator.h"
#include "haze/shadow_extent.h"
#include "haze/tree.h"
#include "support/fields.h"
#include "support/trees.h"

static double urand(void)
{
    return (double)rnd() / 4294967296.0;
}

static void unit(double d[3])
{
    const double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int a = 0; a < 3; ++a)
        d[a] /= l;
}

/* One leaf [0, 8)^3 of density 1, light travelling -z (w = +z): the field reaches z = 8. */
static void single_leaf_reach(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {8, 8, 8};
    haze_tree *t = fields_box_tree(lo, hi, 1.0f, 0, NULL);
    const double down[3] = {0.0, 0.0, -1.0};
    haze_shadow_extent *e = NULL;
    assert_int_equal(haze_shadow_extent_build(t, down, &e, NULL), HAZE_OK);
    assert_non_null(e);
    const double below[3] = {4.0, 4.0, -10.0}, above[3] = {4.0, 4.0, 20.0},
                 far_off[3] = {500.0, 500.0, 0.0};
    const double r = haze_shadow_extent_reach(e, below);
    assert_true(r >= 18.0 && r <= 18.0 + 1e-6);
    assert_true(haze_shadow_extent_reach(e, above) <= 0.0);
    assert_true(haze_shadow_extent_reach(e, far_off) == HUGE_VAL); /* off the map: no clip */
    /* A column beside the leaf but on the map holds nothing. */
    const double beside[3] = {4.0 + 8.0 + 2.0 * 2.0 + 0.5, 4.0, -10.0};
    const double rb = haze_shadow_extent_reach(e, beside);
    assert_true(rb == -HUGE_VAL || rb == HUGE_VAL);
    haze_shadow_extent_destroy(e);
    haze_tree_destroy(t);
}

/* One leaf [0, 8)^3 of density 1, all active, over the given background, from the builder. */
static haze_tree *leaf_over(float background)
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(background, &b, NULL), HAZE_OK);
    fields_add_box_leaves(b, (int32_t[3]){0, 0, 0}, (int32_t[3]){8, 8, 8}, 1.0f);
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    return t;
}

/* No map where it cannot help: an empty tree; a zero, infinite or NaN direction; a background
 * that is not 0 or below (positive or NaN: unstored space would have density). Each case
 * succeeds and clears *out; the same leaf over a 0 background toward the same light gets a map,
 * so each refusal comes from its own condition. */
static void no_map_when_useless(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    haze_tree *empty = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    assert_int_equal(haze_tree_builder_finish(b, NULL, &empty, NULL), HAZE_OK);
    haze_tree *leaf = leaf_over(0.0f), *positive = leaf_over(0.5f), *nan = leaf_over(NAN);
    const double d[3] = {1.0, -1.0, 0.0}, zero[3] = {0.0, 0.0, 0.0}, inf[3] = {HUGE_VAL, 0.0, 0.0},
                 not_a_number[3] = {0.0, (double)NAN, 1.0};
    const struct {
        const haze_tree *tree;
        const double *dir;
        bool map;
    } cases[] = {
        {leaf, d, true},    {empty, d, false},           {leaf, zero, false},
        {leaf, inf, false}, {leaf, not_a_number, false}, {positive, d, false},
        {nan, d, false},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        haze_shadow_extent *e = (haze_shadow_extent *)&e; /* must be overwritten */
        assert_int_equal(haze_shadow_extent_build(cases[c].tree, cases[c].dir, &e, NULL), HAZE_OK);
        if (cases[c].map) {
            assert_non_null(e);
            haze_shadow_extent_destroy(e);
        } else {
            assert_null(e);
        }
    }
    haze_tree_destroy(nan);
    haze_tree_destroy(positive);
    haze_tree_destroy(leaf);
    haze_tree_destroy(empty);
}

/* A world point inside the data box of t. */
static void point_in_data(const haze_tree *t, double p[3])
{
    const haze_ibox *b = &t->data_bbox;
    double idx[3];
    for (int a = 0; a < 3; ++a)
        idx[a] = b->min[a] + urand() * (double)(b->max[a] - b->min[a] + 1);
    for (int r = 0; r < 3; ++r) {
        const double *m = t->index_to_world[r];
        p[r] = m[0] * idx[0] + m[1] * idx[1] + m[2] * idx[2] + m[3];
    }
}

/* The light directions: the six axes, a diagonal, and random ones. */
static void direction(int k, double d[3])
{
    memset(d, 0, 3 * sizeof *d);
    if (k < 6) {
        d[k / 2] = k % 2 ? -1.0 : 1.0;
        return;
    }
    if (k == 6) {
        d[0] = d[1] = d[2] = -1.0;
    } else {
        for (int a = 0; a < 3; ++a)
            d[a] = urand() * 2.0 - 1.0;
    }
    unit(d);
}

/* Conservative: the field is 0 beyond the reach, for points in and around the data; and shadow
 * rays cut at the reach give the whole ray's optical depth bit for bit. */
static void reach_is_conservative_and_cuts_change_nothing(void **state)
{
    (void)state;
    trees_seed(77);
    int checked = 0, cut = 0, nothing = 0;
    for (int tree_n = 0; tree_n < 6; ++tree_n) {
        ref_model model;
        haze_tree *t = random_tree(&model, NULL, 40, tree_n % 3 == 0 ? 0 : 6);
        if (tree_n % 2 == 1) {
            /* Rotated, scaled non-uniformly, and placed far from the origin. */
            const double c = cos(0.7), s = sin(0.7);
            const double place[4][4] = {{0.5 * c, -1.0 * s, 0.0, 1e5},
                                        {0.5 * s, 1.0 * c, 0.0, -3e4},
                                        {0.0, 0.0, 2.0, 50.0},
                                        {0.0, 0.0, 0.0, 1.0}};
            assert_int_equal(haze_tree_place(t, place, NULL), HAZE_OK);
        }
        haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, 0.05);
        for (int k = 0; k < 10; ++k) {
            double dir[3];
            direction(k, dir);
            haze_shadow_extent *e = NULL;
            assert_int_equal(haze_shadow_extent_build(t, dir, &e, NULL), HAZE_OK);
            assert_non_null(e);
            for (int n = 0; n < 40; ++n) {
                double p[3];
                point_in_data(t, p);
                const double reach = haze_shadow_extent_reach(e, p);
                haze_ray ray = {{p[0], p[1], p[2]}, {-dir[0], -dir[1], -dir[2]}};
                /* Beyond the reach there is no density: independently on the first 48 world
                 * units past it, and by the exact estimator to the end. */
                const double from = reach > 0.0 ? reach : 0.0;
                if (reach != HUGE_VAL) {
                    double io[3], id[3];
                    fields_to_index(t, ray.origin, ray.dir, io, id);
                    const long double near_tail =
                        fields_ray_integral(fields_tree_voxel, t, io, id, from, from + 48.0);
                    assert_true(near_tail == 0.0L);
                    haze_integrate_options o = fields_options(HAZE_ESTIMATOR_EXACT);
                    haze_ray_result r;
                    haze_integrate_ray(&vol, &o, &ray, from, HUGE_VAL, 0.5, &r, NULL);
                    assert_true(r.optical_depth[0] == 0.0);
                }
                /* Cut shadow rays: the same optical depth, bit for bit. */
                if (reach > 0.0 && reach != HUGE_VAL) {
                    for (int est = 0; est < 2; ++est) {
                        haze_integrate_options o =
                            fields_options(est ? HAZE_ESTIMATOR_EXACT : HAZE_ESTIMATOR_MARCH);
                        haze_volume sv;
                        haze_integrate_options so;
                        haze_shadow_setup(&vol, &o, &sv, &so);
                        const double u = urand();
                        haze_ray_result whole, part;
                        haze_integrate_shadow_ray(&sv, &so, &ray, 0.0, HUGE_VAL, HUGE_VAL, u,
                                                  &whole, NULL);
                        haze_integrate_shadow_ray(&sv, &so, &ray, 0.0, HUGE_VAL, reach, u, &part,
                                                  NULL);
                        assert_memory_equal(whole.optical_depth, part.optical_depth,
                                            sizeof whole.optical_depth);
                    }
                    ++cut;
                }
                nothing += reach <= 0.0;
                ++checked;
            }
            haze_shadow_extent_destroy(e);
        }
        free(model.items);
        haze_tree_destroy(t);
    }
    print_message("shadow extent: %d points checked: %d shadow rays cut, %d with nothing toward "
                  "the light\n",
                  checked, cut, nothing);
    assert_true(cut >= 200 && nothing >= 200); /* both outcomes are exercised */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(single_leaf_reach),
        cmocka_unit_test(no_map_when_useless),
        cmocka_unit_test(reach_is_conservative_and_cuts_change_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
