/* vdb_render's light gain (haze_volume.light_gain) against its closed form. A shadow ray weighs
 * the density at s voxels from its start by 1 / (1 + g s). Through a constant box lit along +y,
 * from a point d voxels below the plateau's end (the trilinear field is 1 up to index 47 and
 * falls linearly to 0 at 48), the depth per unit sigma and voxel length is
 *   ln(A) / g + (A + g) / g^2 ln(1 + g / A) - 1 / g,   A = 1 + g d
 * (the plateau, then the ramp: (1 - u) / (A + g u) = (A + g) / (g (A + g u)) - 1 / g). Checked for
 * marched and exact shadow rays and for the light cache, on voxels half a world unit wide (the
 * gain counts voxels, not world units); gain 0 is the physical depth. */
#include "support/unit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "haze/integrator.h"
#include "haze/light_cache.h"
#include "haze/tree.h"
#include "support/fields.h"
#include "support/trees.h"

#define VOXEL 0.5 /* world units per voxel */
#define SIGMA 0.1 /* per world unit */

/* The closed form above, per unit sigma, in world units (times the voxel length). */
static double depth_closed_form(double g, double d)
{
    if (g == 0.0)
        return VOXEL * (d + 0.5);
    const double A = 1.0 + g * d;
    return VOXEL * (log(A) / g + (A + g) / (g * g) * log1p(g / A) - 1.0 / g);
}

static haze_tree *box(void)
{
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {48, 48, 48};
    const double m[4][4] = {{VOXEL, 0, 0, 0}, {0, VOXEL, 0, 0}, {0, 0, VOXEL, 0}, {0, 0, 0, 1}};
    return fields_box_tree(lo, hi, 1.0f, 0, m);
}

/* The light shines down -y: shadow rays go up +y. */
static const haze_light up_light = {HAZE_LIGHT_DIRECTIONAL, {0, -1, 0}, {0, 0, 0}, {1, 1, 1}, 0, 0};

static haze_volume lit_box(const haze_tree *t, double gain)
{
    haze_volume vol = fields_volume(t, HAZE_MODEL_SINGLE_SCATTER, SIGMA);
    vol.lights = &up_light;
    vol.light_count = 1;
    vol.light_gain = gain;
    return vol;
}

/* A shadow ray from world point p toward the light: its optical depth. */
static double shadow_depth(const haze_volume *vol, haze_estimator e, double step, const double p[3])
{
    haze_integrate_options o = fields_options(e);
    haze_volume sv;
    haze_integrate_options so;
    haze_shadow_setup(vol, &o, &sv, &so);
    so.step_voxels = step;
    const haze_ray ray = {{p[0], p[1], p[2]}, {0, 1, 0}};
    haze_ray_result r;
    haze_integrate_shadow_ray(&sv, &so, &ray, 0.0, HUGE_VAL, HUGE_VAL, 0.5, &r, NULL);
    return r.optical_depth[0];
}

/* World points inside the box's plateau across x and z, d voxels from its end along y. */
static void point_at(double d, int n, double p[3])
{
    p[0] = VOXEL * (3.0 + 41.0 * (double)(n % 7) / 6.0);
    p[1] = VOXEL * (47.0 - d);
    p[2] = VOXEL * (5.0 + 37.0 * (double)(n % 5) / 4.0);
}

static void rays_match_closed_form(void **state)
{
    (void)state;
    haze_tree *t = box();
    const double gains[3] = {0.0, 0.2, 1.0};
    for (int gi = 0; gi < 3; ++gi) {
        const haze_volume vol = lit_box(t, gains[gi]);
        double worst[2] = {0.0, 0.0};
        for (int n = 0; n < 40; ++n) {
            const double d = 0.37 + 44.0 * (double)n / 39.0;
            double p[3];
            point_at(d, n, p);
            const double want = SIGMA * depth_closed_form(gains[gi], d);
            /* Marched at a tenth of a voxel: exact on the plateau, the ramp's midpoints within
             * about 5e-4 of it; exact shadows: Simpson on the field times the weight. */
            const double got[2] = {shadow_depth(&vol, HAZE_ESTIMATOR_MARCH, 0.1, p),
                                   shadow_depth(&vol, HAZE_ESTIMATOR_EXACT, 1.0, p)};
            for (int k = 0; k < 2; ++k)
                worst[k] = fmax(worst[k], fabs(got[k] - want) / want);
        }
        print_message("  gain %g: worst relative error march %.2e, exact %.2e\n", gains[gi],
                      worst[0], worst[1]);
        assert_true(worst[0] < 2e-3);
        assert_true(worst[1] < 2e-3);
    }
    haze_tree_destroy(t);
}

/* The gain thins shadows as the closed form says: against gain 0, the depth from 20 voxels below
 * the end with gain 0.2 is about a third (ln(5) / 0.2 against 20), not the same. */
static void gain_changes_the_depth(void **state)
{
    (void)state;
    haze_tree *t = box();
    const haze_volume v0 = lit_box(t, 0.0), v1 = lit_box(t, 0.2);
    double p[3];
    point_at(20.0, 3, p);
    const double d0 = shadow_depth(&v0, HAZE_ESTIMATOR_EXACT, 1.0, p),
                 d1 = shadow_depth(&v1, HAZE_ESTIMATOR_EXACT, 1.0, p);
    print_message("  depth gain 0: %.5f, gain 0.2: %.5f\n", d0, d1);
    assert_true(fabs(d0 - SIGMA * VOXEL * 20.5) < 1e-6);
    assert_true(d1 < 0.5 * d0 && d1 > 0.3 * d0);
    haze_tree_destroy(t);
}

static double cached(const haze_light_cache *c, const haze_tree *density, const double p[3])
{
    haze_accessor ca, da;
    haze_accessor_init(&ca, c->tree);
    haze_accessor_init(&da, density);
    uint64_t samples = 0;
    return haze_light_cache_depth(c, &ca, &da, p, &samples);
}

/* The cache with a gain: each voxel's own exact ray (a sweep cannot continue a weighted depth),
 * read by interpolation; within 1% of the closed form where the field is smooth toward the light
 * (d >= 2 voxels), and the same as the sweep's closed form at gain 0. */
static void cache_matches_closed_form(void **state)
{
    (void)state;
    haze_tree *t = box();
    const double gains[2] = {0.0, 0.2};
    for (int gi = 0; gi < 2; ++gi) {
        const haze_volume vol = lit_box(t, gains[gi]);
        const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_MARCH);
        haze_light_cache *c = NULL;
        haze_light_cache_info info;
        assert_int_equal(haze_light_cache_build(&vol, 0, &o, 1, 0, NULL, &c, NULL, &info, NULL),
                         HAZE_OK);
        assert_int_equal(info.factor, 1);
        assert_true(info.swept == (gains[gi] == 0.0));
        double worst = 0.0;
        for (int n = 0; n < 60; ++n) {
            const double d = 2.0 + 42.0 * (double)n / 59.0;
            double p[3];
            point_at(d, n, p);
            /* The cache holds depth per unit absorption: sigma times the integral. */
            const double want = SIGMA * depth_closed_form(gains[gi], d);
            worst = fmax(worst, fabs(cached(c, t, p) - want) / want);
        }
        print_message("  cache, gain %g: worst relative error %.2e\n", gains[gi], worst);
        assert_true(worst < 1e-2);
        haze_light_cache_destroy(c);
    }
    haze_tree_destroy(t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(rays_match_closed_form),
        cmocka_unit_test(gain_changes_the_depth),
        cmocka_unit_test(cache_matches_closed_form),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
