/* Light caches (light_cache.h) against exact integrals: a constant box under a directional light
 * (T = exp(-sigma d) at every point, d the distance to the box's face along the light), a dense
 * smooth field under directional, point and spot lights, outside and inside the volume, where the
 * cache at factor 1 must be no less accurate than shadow rays marched at step 1; and the build's
 * work: a bounded number of samples per cache voxel, whatever the length of the rays, and none
 * where the field is a tile's constant. */
#include "support/unit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "haze/integrator.h"
#include "haze/light_cache.h"
#include "haze/sampler.h"
#include "haze/tree.h"
#include "light_cache_segment.h"
#include "support/fields.h"
#include "support/trees.h"

static double urand(void)
{
    return (double)rnd() / 4294967296.0;
}

static haze_light directional(double x, double y, double z)
{
    double d[3] = {x, y, z};
    fields_unit(d);
    haze_light l = {HAZE_LIGHT_DIRECTIONAL, {d[0], d[1], d[2]}, {0, 0, 0}, {1, 1, 1}, 0, 0};
    return l;
}

static haze_light point(double x, double y, double z)
{
    haze_light l = {HAZE_LIGHT_POINT, {0, 0, 0}, {x, y, z}, {1, 1, 1}, 0, 0};
    return l;
}

/* The cache's depth at world point p (no extent map, the trilinear field). */
static double cached(const haze_light_cache *c, const haze_tree *density, const double p[3])
{
    haze_accessor ca, da;
    haze_accessor_init(&ca, c->tree);
    haze_accessor_init(&da, density);
    uint64_t samples = 0;
    return haze_light_cache_depth(c, &ca, &da, p, &samples);
}

/* The exact depth from p toward light l: sigma times the trilinear field's integral. */
static double exact(const haze_tree *t, field_fn fn, const void *ctx, const haze_light *l,
                    double sigma, const double p[3])
{
    haze_ray ray = {{p[0], p[1], p[2]}, {0, 0, 0}};
    double dist;
    assert_true(haze_light_toward(l, p, ray.dir, &dist));
    return fields_sigma_tau(t, fn, ctx, &ray, sigma, 0.0,
                            dist < 200.0 ? dist : 200.0); /* past the grid */
}

/* A shadow ray marched at step 1 voxel with jitter u (the render's shadow rays at step 1). */
static double marched(const haze_volume *vol, const haze_light *l, const double p[3], double u)
{
    haze_integrate_options o = fields_options(HAZE_ESTIMATOR_MARCH);
    haze_volume sv;
    haze_integrate_options so;
    haze_shadow_setup(vol, &o, &sv, &so);
    so.step_voxels = 1.0;
    haze_ray ray = {{p[0], p[1], p[2]}, {0, 0, 0}};
    double dist;
    assert_true(haze_light_toward(l, p, ray.dir, &dist));
    haze_ray_result r;
    haze_integrate_shadow_ray(&sv, &so, &ray, 0.0, dist, HUGE_VAL, u, &r, NULL);
    return r.optical_depth[0];
}

static haze_light_cache *build(const haze_volume *vol, haze_light_cache_info *info)
{
    const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_MARCH);
    haze_light_cache *c = NULL;
    haze_counters counters;
    memset(&counters, 0, sizeof counters);
    assert_int_equal(haze_light_cache_build(vol, 0, &o, 1, 0, NULL, &c, &counters, info, NULL),
                     HAZE_OK);
    assert_int_equal(info->factor, 1);
    assert_true(info->swept);
    /* The sweep's work per voxel is bounded: a few density samples per cache voxel, not a ray. */
    print_message("  cache: %llu voxels, %.2f samples per voxel, %llu rays\n",
                  (unsigned long long)info->voxels,
                  (double)counters.shadow_samples / (double)info->voxels,
                  (unsigned long long)info->rays);
    assert_true((double)counters.shadow_samples < 12.0 * (double)info->voxels);
    assert_int_equal(counters.light_cache_voxels, info->voxels);
    return c;
}

/* A box of density 1 over [0, 48)^3, sigma 0.05 per voxel, lit along oblique and axis directions:
 * at points inside the plateau the depth is sigma times the distance to the face plus the half
 * voxel of the trilinear ramp beyond it, exp(-sigma d) the transmittance. */
static void box_depth_is_exact(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {48, 48, 48};
    haze_tree *t = fields_box_tree(lo, hi, 1.0f, 0, NULL);
    const box_ctx box = {{0, 0, 0}, {48, 48, 48}, 1.0};
    const double sigma = 0.05;
    const haze_light lights[3] = {directional(-0.3, -0.8, 0.5), directional(0, -1, 0),
                                  directional(0.6, 0.6, -0.53)};
    for (int i = 0; i < 3; ++i) {
        haze_volume vol = fields_volume(t, HAZE_MODEL_SINGLE_SCATTER, sigma);
        vol.lights = &lights[i];
        vol.light_count = 1;
        haze_light_cache_info info;
        haze_light_cache *c = build(&vol, &info);
        assert_int_equal(info.rays, 0);
        double worst[2] = {0.0, 0.0}; /* near an edge, through a face's interior */
        int interiors = 0;
        for (int n = 0; n < 2000; ++n) {
            const double p[3] = {1.0 + 46.0 * urand(), 1.0 + 46.0 * urand(), 1.0 + 46.0 * urand()};
            /* Distance to the plateau's end (index 47) along the light, plus the ramp's half. */
            double d = HUGE_VAL, ramp = 0.0;
            int face = 0;
            for (int a = 0; a < 3; ++a) {
                const double w = -lights[i].direction[a];
                if (w == 0.0)
                    continue;
                const double s = w > 0.0 ? (47.0 - p[a]) / w : (0.0 - p[a]) / w;
                if (s < d) {
                    d = s;
                    face = a;
                    ramp = 0.5 / fabs(w);
                }
            }
            /* Where the ray leaves through a face's interior, the closed form holds; near an edge
             * the ramps of two faces meet, and the exact integral of the field decides (there the
             * depth has a kink across the light's rays, which interpolation rounds off). */
            double exit[3];
            bool interior = d > 3.0; /* a cache cell from the lit face the field has a kink */
            for (int a = 0; a < 3; ++a) {
                exit[a] = p[a] - lights[i].direction[a] * d;
                interior &= a == face || (exit[a] > 2.0 && exit[a] < 45.0);
            }
            const double got = cached(c, t, p);
            const double want =
                interior ? sigma * (d + ramp) : exact(t, box_fn, &box, &lights[i], sigma, p);
            const double err = fabs(exp(-got) - exp(-want));
            worst[interior] = err > worst[interior] ? err : worst[interior];
            interiors += interior;
        }
        print_message("box, light %d: largest |T - exp(-sigma d)| %.2e through a face's interior "
                      "(%d of 2000 points), %.2e near its edges\n",
                      i, worst[1], interiors, worst[0]);
        assert_true(interiors > 500);
        assert_true(worst[1] < 1e-6);
        assert_true(worst[0] < 1e-2);
        haze_light_cache_destroy(c);
    }
    haze_tree_destroy(t);
}

/* A dense smooth field: 0.5 to 3.5 over [0, 40)^3, sigma 0.15 per voxel (optical depths of 0
 * to about 10 across it). */
static double wavy(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    (void)ctx;
    if (i < 0 || j < 0 || k < 0 || i >= 40 || j >= 40 || k >= 40)
        return 0.0;
    return 2.0 + 1.5 * sin(0.31 * i + 0.5) * cos(0.23 * j) * sin(0.27 * k + 1.0);
}

/* Directional, point and spot lights, outside the volume and inside it: over random points of
 * the field, the transmittance's RMS error against the exact integral is at most that of shadow
 * rays marched at step 1 voxel (jittered). */
static void dense_field_no_worse_than_march(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {39, 39, 39};
    haze_tree *t = fields_leaf_tree(lo, hi, wavy, NULL, NULL, false);
    const double sigma = 0.15;
    haze_light lights[5] = {directional(-0.3, -0.8, 0.5), directional(0.7, 0.1, 0.7),
                            point(20.3, 70.0, 10.0), point(19.6, 21.2, 18.9),
                            point(-30.0, 45.0, 60.0)};
    lights[4].type = HAZE_LIGHT_SPOT;
    lights[4].direction[0] = 0.6;
    lights[4].direction[1] = -0.3;
    lights[4].direction[2] = -0.74;
    fields_unit(lights[4].direction);
    lights[4].cos_inner = 0.9;
    lights[4].cos_outer = 0.8;
    for (int i = 0; i < 5; ++i) {
        haze_volume vol = fields_volume(t, HAZE_MODEL_SINGLE_SCATTER, sigma);
        vol.lights = &lights[i];
        vol.light_count = 1;
        haze_light_cache_info info;
        haze_light_cache *c = build(&vol, &info);
        double e_cache = 0.0, e_march = 0.0;
        const int points = 1500;
        for (int n = 0; n < points; ++n) {
            const double p[3] = {1.0 + 37.0 * urand(), 1.0 + 37.0 * urand(), 1.0 + 37.0 * urand()};
            const double dx = p[0] - lights[i].position[0], dy = p[1] - lights[i].position[1],
                         dz = p[2] - lights[i].position[2];
            if (lights[i].type != HAZE_LIGHT_DIRECTIONAL && dx * dx + dy * dy + dz * dz < 1.0)
                continue; /* at the light itself */
            const double want = exp(-exact(t, wavy, NULL, &lights[i], sigma, p));
            const double a = exp(-cached(c, t, p)) - want;
            const double b = exp(-marched(&vol, &lights[i], p, urand())) - want;
            e_cache += a * a;
            e_march += b * b;
        }
        e_cache = sqrt(e_cache / points);
        e_march = sqrt(e_march / points);
        print_message("dense field, light %d: transmittance RMS error cache %.2e, march step 1 "
                      "%.2e\n",
                      i, e_cache, e_march);
        assert_true(e_cache <= e_march);
        assert_true(e_cache < 5e-3);
        haze_light_cache_destroy(c);
    }
    haze_tree_destroy(t);
}

/* A box of 128^3 tiles (density 1 over [0, 256)^3, sigma 0.01 per voxel) under a directional
 * light (cache factor 16) and a distant point light (factor 32: its shells' segments cross the
 * tiles in one step): the depths are the exact integral's, and neither the build nor a lookup
 * reconstructs the field where it is the tiles' constant (only in their last cell layer). */
static void tiled_box_is_exact_without_samples(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {256, 256, 256};
    haze_tree *t = fields_box_tree(lo, hi, 1.0f, 2, NULL);
    const box_ctx box = {{0, 0, 0}, {256, 256, 256}, 1.0};
    const double sigma = 0.01;
    const haze_light lights[2] = {directional(-0.3, -0.8, 0.5), point(128.3, 700.0, 90.0)};
    const int factors[2] = {16, 32};
    for (int i = 0; i < 2; ++i) {
        haze_volume vol = fields_volume(t, HAZE_MODEL_SINGLE_SCATTER, sigma);
        vol.lights = &lights[i];
        vol.light_count = 1;
        const haze_integrate_options o = fields_options(HAZE_ESTIMATOR_MARCH);
        haze_light_cache *c = NULL;
        haze_light_cache_info info;
        haze_counters counters;
        memset(&counters, 0, sizeof counters);
        assert_int_equal(
            haze_light_cache_build(&vol, 0, &o, factors[i], 0, NULL, &c, &counters, &info, NULL),
            HAZE_OK);
        assert_true(info.swept);
        assert_int_equal(info.factor, factors[i]);
        haze_accessor ca, da;
        haze_accessor_init(&ca, c->tree);
        haze_accessor_init(&da, t);
        uint64_t lookups = 0;
        double worst = 0.0;
        int kept = 0;
        const int points = 500;
        for (int n = 0; n < points; ++n) {
            const double p[3] = {8.0 + 480.0 * urand(), 8.0 + 480.0 * urand(),
                                 8.0 + 480.0 * urand()}; /* urand is in [0, 1/2) */
            haze_ray ray = {{p[0], p[1], p[2]}, {0, 0, 0}};
            double dist;
            assert_true(haze_light_toward(&lights[i], p, ray.dir, &dist));
            /* Where the ray leaves through the top face's interior, two cache voxels from its
             * edges and from p: the depth is smooth across the cache cells there (at the edges
             * and the lit face it has kinks a coarse cache rounds off, as any interpolation). */
            const double s = (256.0 - p[1]) / ray.dir[1], m = 2.0 * factors[i];
            const double ex = p[0] + s * ray.dir[0], ez = p[2] + s * ray.dir[2];
            if (!(ray.dir[1] > 0.0 && p[1] < 256.0 - m && ex > m && ex < 256.0 - m && ez > m &&
                  ez < 256.0 - m))
                continue;
            ++kept;
            const double want =
                fields_sigma_tau(t, box_fn, &box, &ray, sigma, 0.0, dist < 1e3 ? dist : 1e3);
            const double got = haze_light_cache_depth(c, &ca, &da, p, &lookups);
            const double err = fabs(exp(-got) - exp(-want));
            worst = err > worst ? err : worst;
        }
        print_message("tiled box, light %d (factor %d): %.3f samples per cache voxel to build, "
                      "%.3f per lookup, largest |T - T_exact| %.2e (%d points)\n",
                      i, factors[i], (double)counters.shadow_samples / (double)info.voxels,
                      (double)lookups / points, worst, kept);
        /* Sampling every cell costs 2 per cell face crossed: 50 and more per voxel, 5 per lookup.
         */
        assert_true((double)counters.shadow_samples < 2.0 * (double)info.voxels);
        assert_true((double)lookups < 0.5 * points);
        assert_true(kept > 50);
        assert_true(worst < 5e-3); /* the cache at these factors, sampled or not */
        haze_light_cache_destroy(c);
    }
    haze_tree_destroy(t);
}

/* A lookup's segment depth by 2-point Gauss nodes, from points in the data, in the dense field
 * and across its edge (nodes in tiles and background): the sum of haze_sample_trilinear_clean at
 * the rule's nodes, in order, bit for bit, and every node counted (the batched kernel's path). */
static void segment_gauss_is_the_rule_bit_for_bit(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {39, 39, 39};
    haze_tree *t = fields_leaf_tree(lo, hi, wavy, NULL, NULL, false);
    haze_accessor acc, ref;
    haze_accessor_init(&acc, t);
    haze_accessor_init(&ref, t);
    const double g = 0.5 / sqrt(3.0);
    for (int r = 0; r < 2000; ++r) {
        double a[3], b[3], span = 0.0;
        for (int k = 0; k < 3; ++k) {
            a[k] = 1.0 + 76.0 * urand(); /* in [1, 39): in a leaf */
            b[k] = a[k] + (r % 3 == 0 ? 30.0 : 9.0) * (2.0 * urand() - 0.5);
            span = fabs(b[k] - a[k]) > span ? fabs(b[k] - a[k]) : span;
        }
        const int n = span < 1.0 ? 1 : (int)ceil(span);
        double want = 0.0;
        for (int i = 0; i < n; ++i)
            for (int s = -1; s <= 1; s += 2) {
                const double u = ((double)i + 0.5 + s * g) / n;
                const double p[3] = {a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]),
                                     a[2] + u * (b[2] - a[2])};
                bool bad = false;
                want += haze_sample_trilinear_clean(&ref, p, &bad);
            }
        want /= 2.0 * n;
        uint64_t samples = 0;
        const double got = haze_segment_density_gauss(&acc, a, b, &samples);
        if (got != want)
            fail_msg("segment (%.17g %.17g %.17g)-(%.17g %.17g %.17g): %.17g, want %.17g", a[0],
                     a[1], a[2], b[0], b[1], b[2], got, want);
        assert_int_equal(samples, (uint64_t)(2 * n));
    }
    haze_tree_destroy(t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(box_depth_is_exact),
        cmocka_unit_test(dense_field_no_worse_than_march),
        cmocka_unit_test(tiled_box_is_exact_without_samples),
        cmocka_unit_test(segment_gauss_is_the_rule_bit_for_bit),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
