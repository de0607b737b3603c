/* Illustration effects: each definition's defining property, on its own (illustration.h) and
 * through the integrator on fields where the gradient is known exactly (a linear ramp, a slab's
 * edge), against closed forms. */
#include "support/unit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "haze/illustration.h"
#include "haze/integrator.h"
#include "haze/transfer.h"
#include "haze/tree.h"
#include "support/fields.h"

static const haze_illustration defaults = HAZE_ILLUSTRATION_DEFAULT;

/* ---- The definitions ------------------------------------------------------------------------ */

static void silhouette_rises_with_nxv_from_the_base(void **state)
{
    (void)state;
    haze_silhouette s = defaults.silhouette;
    s.enabled = true;
    s.strength = 1.5;
    s.exponent = 3.0;
    const double base = 0.3;
    /* |n x v| = 0: the normal faces the eye, the opacity is the base's exactly. */
    assert_true(haze_silhouette_opacity(&s, base, 0.0) == base);
    double last = base;
    for (int i = 1; i <= 100; ++i) {
        const double nxv = i / 100.0, o = haze_silhouette_opacity(&s, base, nxv);
        assert_true(o > last); /* strictly: 0.3 * 2.5 stays below 1 */
        assert_close(o, base * (1.0 + 1.5 * nxv * nxv * nxv), 1e-15);
        last = o;
    }
    /* Clamped at 1; zero stays zero (empty space gets no silhouette). */
    s.strength = 10.0;
    assert_true(haze_silhouette_opacity(&s, 0.5, 1.0) == 1.0);
    assert_true(haze_silhouette_opacity(&s, 0.0, 1.0) == 0.0);
}

static void boundary_scales_with_gradient_power(void **state)
{
    (void)state;
    haze_boundary b = defaults.boundary;
    b.enabled = true;
    b.constant = 0.0;
    b.scale = 2.0;
    b.exponent = 1.7;
    const double base = 0.2;
    /* o' / o = scale g^p: doubling g multiplies it by 2^p. */
    for (double g = 0.01; g < 0.5; g *= 1.5) {
        const double o1 = haze_boundary_opacity(&b, base, g);
        const double o2 = haze_boundary_opacity(&b, base, 2.0 * g);
        assert_close(o1, base * 2.0 * pow(g, 1.7), 1e-15);
        assert_close(o2 / o1, pow(2.0, 1.7), 1e-12);
    }
    /* Flat: the constant's share. */
    b.constant = 0.25;
    assert_true(haze_boundary_opacity(&b, base, 0.0) == base * 0.25);
    assert_true(haze_boundary_opacity(&b, 0.9, 10.0) == 1.0);
}

static void tone_is_warm_facing_and_cool_away(void **state)
{
    (void)state;
    haze_tone t = defaults.tone;
    t.enabled = true;
    t.warm_base = 0.0;
    t.cool_base = 0.0;
    const double base[3] = {0.3, 0.6, 0.9};
    double c[3];
    haze_tone_color(&t, base, 1.0, c);
    for (int k = 0; k < 3; ++k)
        assert_true(c[k] == (double)t.warm[k]);
    haze_tone_color(&t, base, -1.0, c);
    for (int k = 0; k < 3; ++k)
        assert_true(c[k] == (double)t.cool[k]);
    /* With the classified color mixed in (Gooch's alpha and beta), and linear in n.l between. */
    t.warm_base = 0.6;
    t.cool_base = 0.2;
    haze_tone_color(&t, base, 1.0, c);
    for (int k = 0; k < 3; ++k)
        assert_close(c[k], (double)t.warm[k] + 0.6 * base[k], 1e-15);
    haze_tone_color(&t, base, -1.0, c);
    for (int k = 0; k < 3; ++k)
        assert_close(c[k], (double)t.cool[k] + 0.2 * base[k], 1e-15);
    haze_tone_color(&t, base, 0.5, c);
    for (int k = 0; k < 3; ++k)
        assert_close(c[k],
                     0.75 * ((double)t.warm[k] + 0.6 * base[k]) +
                         0.25 * ((double)t.cool[k] + 0.2 * base[k]),
                     1e-15);
    /* In place. */
    double in_place[3] = {base[0], base[1], base[2]};
    haze_tone_color(&t, in_place, 0.5, in_place);
    for (int k = 0; k < 3; ++k)
        assert_true(in_place[k] == c[k]);
}

static void distance_blend_ends_at_the_color(void **state)
{
    (void)state;
    haze_distance_blend d = defaults.distance;
    d.enabled = true;
    d.start = 2.0;
    d.end = 10.0;
    d.exponent = 2.0;
    d.color[0] = 0.1f;
    d.color[1] = 0.2f;
    d.color[2] = 0.7f;
    const double c[3] = {0.9, 0.5, 0.3};
    double out[3];
    for (double depth = 0.0; depth <= 2.0; depth += 0.5) {
        haze_distance_color(&d, c, depth, out);
        for (int k = 0; k < 3; ++k)
            assert_true(out[k] == c[k]);
    }
    for (double depth = 10.0; depth < 1e6; depth *= 3.0) {
        haze_distance_color(&d, c, depth, out);
        for (int k = 0; k < 3; ++k)
            assert_true(out[k] == (double)d.color[k]);
    }
    /* Halfway: f = 0.5^2; monotone between. */
    haze_distance_color(&d, c, 6.0, out);
    for (int k = 0; k < 3; ++k)
        assert_close(out[k], 0.75 * c[k] + 0.25 * (double)d.color[k], 1e-15);
    double last = 0.0;
    for (double depth = 2.0; depth <= 10.0; depth += 0.25) {
        const double f = haze_distance_weight(&d, depth);
        assert_true(f >= last);
        last = f;
    }
}

static void halo_strength_and_compositing(void **state)
{
    (void)state;
    haze_halo h = defaults.halo;
    h.enabled = true;
    h.strength = 0.8;
    h.exponent = 2.0;
    h.color[0] = 1.0f;
    h.color[1] = 0.5f;
    h.color[2] = 0.0f;
    /* Only where the ring holds a stronger gradient than the sample: s (G - g)^p. */
    assert_true(haze_halo_strength(&h, 0.3, 0.3) == 0.0);
    assert_true(haze_halo_strength(&h, 0.2, 0.3) == 0.0);
    assert_close(haze_halo_strength(&h, 0.5, 0.1), 0.8 * 0.16, 1e-15);
    assert_true(haze_halo_strength(&h, 100.0, 0.0) == 1.0);
    /* In empty space the halo is the sample: its opacity and its color. */
    double o = 0.0, c[3] = {0.2, 0.2, 0.2};
    haze_halo_composite(&h, 0.25, &o, c);
    assert_true(o == 0.25);
    for (int k = 0; k < 3; ++k)
        assert_true(c[k] == (double)h.color[k]);
    /* Over an opaque sample it changes nothing; in between it is the union of two layers. */
    o = 1.0;
    double d[3] = {0.2, 0.3, 0.4};
    haze_halo_composite(&h, 0.5, &o, d);
    assert_true(o == 1.0 && d[0] == 0.2 && d[1] == 0.3 && d[2] == 0.4);
    o = 0.5;
    haze_halo_composite(&h, 0.5, &o, d);
    assert_close(o, 0.75, 1e-15);
    assert_close(d[0], (0.5 * 0.2 + 0.25 * 1.0) / 0.75, 1e-15);
}

/* ---- Through the integrator ---------------------------------------------------------------- */

/* d = 0.1 + slope x over [0, 63]^3: the gradient is (slope, 0, 0) per voxel everywhere 2 voxels
 * inside. */
static double ramp(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    (void)j;
    (void)k;
    return 0.1 + *(const double *)ctx * i;
}

/* 1 for x <= 32, 0 from 33 on: the trilinear field falls over [32, 33]; its central-difference
 * gradient has magnitude 0.5 on [32, 33], (34 - x) / 2 on [33, 34] and 0 from 34 on. */
static double slab(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    (void)ctx;
    (void)j;
    (void)k;
    return i <= 32 ? 1.0 : 0.0;
}

typedef struct fixture {
    haze_tree *tree;
    haze_transfer tf;
    haze_volume vol;
    haze_integrate_options opts;
    haze_light light;
} fixture;

/* A transfer function of one color at every value, opacity `opacity` from value 0.05 on (0 at
 * and below 0, so that the slab's empty side is empty). */
static void fixture_init(fixture *f, field_fn fn, const void *ctx, double voxel, float opacity)
{
    memset(f, 0, sizeof *f);
    const double m[4][4] = {{voxel, 0, 0, 0}, {0, voxel, 0, 0}, {0, 0, voxel, 0}, {0, 0, 0, 1}};
    f->tree = fields_leaf_tree((int32_t[3]){0, 0, 0}, (int32_t[3]){63, 63, 63}, fn, ctx, m, false);
    assert_non_null(f->tree);
    const haze_transfer_point pts[] = {{0.0, 0.2f, 0.5f, 0.8f, 0.0f},
                                       {0.05, 0.2f, 0.5f, 0.8f, opacity},
                                       {10.0, 0.2f, 0.5f, 0.8f, opacity}};
    assert_int_equal(haze_transfer_init(&f->tf, pts, 3, NULL), HAZE_OK);
    f->vol = fields_volume(f->tree, HAZE_MODEL_TRANSFER_FUNCTION, 1.0);
    f->vol.transfer = &f->tf;
    f->opts = fields_options(HAZE_ESTIMATOR_EXACT);
}

/* One ray from o along d (normalized) over [t0, t1]. */
static haze_ray_result trace(const fixture *f, const double o[3], const double d[3], double t0,
                             double t1, haze_counters *c)
{
    haze_ray ray = {{o[0], o[1], o[2]}, {d[0], d[1], d[2]}};
    fields_unit(ray.dir);
    haze_ray_result r;
    haze_integrate_ray(&f->vol, &f->opts, &ray, t0, t1, 0.5, &r, c);
    return r;
}

/* The color a ray of one constant color shows: rgb over alpha. */
static void expect_color(const haze_ray_result *r, const double want[3], double eps)
{
    assert_true(r->alpha > 0.01f);
    for (int k = 0; k < 3; ++k)
        if (!(fabs((double)r->rgb[k] / (double)r->alpha - want[k]) <= eps))
            fail_msg("channel %d: %.9g, want %.9g", k, (double)r->rgb[k] / (double)r->alpha,
                     want[k]);
}

static const double base_color[3] = {0.2f, 0.5f, 0.8f};

/* On the ramp the outward normal is -x everywhere: a light travelling +x faces it (n.l = 1), one
 * travelling -x is behind it (-1), one travelling +y is side-on (0). */
static void tone_through_the_integrator(void **state)
{
    (void)state;
    const double slope = 0.01;
    fixture f;
    fixture_init(&f, ramp, &slope, 1.0, 0.05f);
    haze_tone *t = &f.vol.material.illustration.tone;
    *t = defaults.tone;
    t->enabled = true;
    f.vol.lights = &f.light;
    f.vol.light_count = 1;
    f.light.type = HAZE_LIGHT_DIRECTIONAL;
    const double o[3] = {32.3, 32.1, -10.0}, d[3] = {0, 0, 1};
    const double dirs[3][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}};
    const double w[3] = {1.0, 0.0, 0.5};
    for (int i = 0; i < 3; ++i) {
        memcpy(f.light.direction, dirs[i], sizeof dirs[i]);
        haze_counters c = {0};
        const haze_ray_result r = trace(&f, o, d, 18.0, 66.0, &c);
        double want[3];
        for (int k = 0; k < 3; ++k)
            want[k] = w[i] * ((double)t->warm[k] + t->warm_base * base_color[k]) +
                      (1.0 - w[i]) * ((double)t->cool[k] + t->cool_base * base_color[k]);
        expect_color(&r, want, 1e-5);
        assert_true(c.illustrated_samples > 0);
    }
    /* Off: the transfer function's color, and nothing counted. */
    t->enabled = false;
    haze_counters c = {0};
    const haze_ray_result r = trace(&f, o, d, 18.0, 66.0, &c);
    expect_color(&r, base_color, 1e-5);
    assert_true(c.illustrated_samples == 0);
    haze_tree_destroy(f.tree);
}

/* The optical depth over L world units of a per-voxel opacity o with 1-voxel opacity steps. */
static double depth_of(double o, double L, double voxel)
{
    return -log1p(-o) * L / voxel;
}

/* Rays at angle phi to the ramp's gradient: |n x v| = sin phi, and the opacity per voxel is
 * o (1 + s sin^p phi), so the optical depth over L is -ln(1 - that) L exactly. */
static void silhouette_through_the_integrator(void **state)
{
    (void)state;
    const double slope = 0.01;
    fixture f;
    fixture_init(&f, ramp, &slope, 1.0, 0.05f);
    haze_silhouette *s = &f.vol.material.illustration.silhouette;
    *s = defaults.silhouette;
    s->enabled = true;
    s->strength = 3.0;
    s->exponent = 2.0;
    const double c0[3] = {32.2, 32.3, 32.1}, L = 40.0;
    double last = 0.0;
    for (int i = 0; i <= 6; ++i) {
        const double phi = i * (3.14159265358979323846 / 12.0);
        const double d[3] = {cos(phi), 0.0, sin(phi)};
        const double o[3] = {c0[0] - 20.0 * d[0], c0[1], c0[2] - 20.0 * d[2]};
        const haze_ray_result r = trace(&f, o, d, 0.0, L, NULL);
        const double sn = sin(phi);
        const double want = depth_of(0.05 * (1.0 + 3.0 * sn * sn), L, 1.0);
        assert_close(r.optical_depth[0], want, 1e-6 * want);
        assert_true(r.optical_depth[0] > last || i == 0);
        last = r.optical_depth[0];
    }
    /* Along the gradient (phi = 0): the base opacity's depth. */
    const haze_ray_result r =
        trace(&f, (double[3]){12.2, 32.3, 32.1}, (double[3]){1, 0, 0}, 0.0, L, NULL);
    assert_close(r.optical_depth[0], depth_of(0.05f, L, 1.0), 1e-6);
    haze_tree_destroy(f.tree);
}

/* Ramps of two slopes in a grid of half-unit voxels: the gradient per voxel is the slope, and the
 * opacity per voxel o (constant + scale slope^p). */
static void boundary_through_the_integrator(void **state)
{
    (void)state;
    const double slopes[2] = {0.01, 0.03}, voxel = 0.5, L = 20.0;
    for (int i = 0; i < 2; ++i) {
        fixture f;
        fixture_init(&f, ramp, &slopes[i], voxel, 0.5f);
        haze_boundary *b = &f.vol.material.illustration.boundary;
        *b = defaults.boundary;
        b->enabled = true;
        b->constant = 0.1;
        b->scale = 20.0;
        b->exponent = 1.5;
        const haze_ray_result r =
            trace(&f, (double[3]){16.1, 16.2, 0.0}, (double[3]){0, 0, 1}, 6.0, 6.0 + L, NULL);
        const double o = 0.5 * (0.1 + 20.0 * pow(slopes[i], 1.5));
        assert_close(r.optical_depth[0], depth_of(o, L, voxel), 1e-6 * depth_of(o, L, voxel));
        haze_tree_destroy(f.tree);
    }
}

/* A ray whose whole stretch lies beyond end shows the blend color; before start, the original. */
static void distance_through_the_integrator(void **state)
{
    (void)state;
    const double slope = 0.01;
    fixture f;
    fixture_init(&f, ramp, &slope, 1.0, 0.05f);
    haze_distance_blend *d = &f.vol.material.illustration.distance;
    *d = defaults.distance;
    d->enabled = true;
    d->start = 5.0;
    d->end = 20.0;
    d->color[0] = 0.9f;
    d->color[1] = 0.1f;
    d->color[2] = 0.3f;
    const double o[3] = {32.3, 32.1, -10.0}, dir[3] = {0, 0, 1};
    const double far[3] = {0.9f, 0.1f, 0.3f};
    haze_ray_result r = trace(&f, o, dir, 20.0, 60.0, NULL);
    expect_color(&r, far, 1e-6);
    d->start = 70.0;
    d->end = 80.0;
    r = trace(&f, o, dir, 20.0, 60.0, NULL);
    expect_color(&r, base_color, 1e-6);
    haze_tree_destroy(f.tree);
}

/* The slab's edge seen along z from x0: the ring of radius 2 in the xy plane reaches x0 - 2,
 * where the gradient is (34 - (x0 - 2)) / 2 while the sample's own is 0. From x0 = 35.5 the halo
 * is s 0.25^p per voxel of the halo's color; from 36.5 the ring misses the edge and there is none;
 * and seen along x (the ring in the yz plane) there is none even 1.5 voxels from the edge. */
static void halo_through_the_integrator(void **state)
{
    (void)state;
    fixture f;
    fixture_init(&f, slab, NULL, 1.0, 0.5f);
    haze_halo *h = &f.vol.material.illustration.halo;
    *h = defaults.halo;
    h->enabled = true;
    h->strength = 0.8;
    h->exponent = 1.0;
    h->radius_voxels = 2.0;
    h->color[0] = 1.0f;
    h->color[1] = 0.75f;
    h->color[2] = 0.5f;
    const double z[3] = {0, 0, 1}, L = 40.0;
    /* Every estimator walks the empty side when halos are on (sparse traversal skips it else). */
    const haze_estimator estimators[] = {HAZE_ESTIMATOR_EXACT, HAZE_ESTIMATOR_MARCH,
                                         HAZE_ESTIMATOR_REFERENCE, HAZE_ESTIMATOR_RATIO};
    for (int e = 0; e < 4; ++e) {
        f.opts = fields_options(estimators[e]);
        haze_counters c = {0};
        haze_ray_result r = trace(&f, (double[3]){35.5, 30.3, -10.0}, z, 20.0, 20.0 + L, &c);
        assert_close(r.optical_depth[0], depth_of(0.8 * 0.25, L, 1.0), 1e-6);
        expect_color(&r, (double[3]){1.0, 0.75, 0.5}, 1e-6);
        assert_true(c.illustrated_samples > 0);
        r = trace(&f, (double[3]){36.5, 30.3, -10.0}, z, 20.0, 20.0 + L, NULL);
        assert_true(r.alpha == 0.0f);
        r = trace(&f, (double[3]){60.0, 30.3, 30.1}, (double[3]){-1, 0, 0}, 0.0, 25.0, NULL);
        assert_true(r.alpha == 0.0f);
    }
    /* The same with the empty leaves left out (x >= 40): where the ring's neighbourhood holds no
     * data the ring is not read, and the result is the same to the bit. */
    f.opts = fields_options(HAZE_ESTIMATOR_EXACT);
    const haze_ray_result full = trace(&f, (double[3]){35.5, 30.3, -10.0}, z, 20.0, 20.0 + L, NULL);
    const haze_tree *whole = f.vol.density;
    haze_tree *sparse =
        fields_leaf_tree((int32_t[3]){0, 0, 0}, (int32_t[3]){63, 63, 63}, slab, NULL, NULL, true);
    assert_non_null(sparse);
    f.vol.density = sparse;
    haze_ray_result r = trace(&f, (double[3]){35.5, 30.3, -10.0}, z, 20.0, 20.0 + L, NULL);
    assert_true(r.optical_depth[0] == full.optical_depth[0] && r.rgb[0] == full.rgb[0]);
    r = trace(&f, (double[3]){45.5, 30.3, -10.0}, z, 20.0, 20.0 + L, NULL);
    assert_true(r.alpha == 0.0f);
    f.vol.density = whole;
    haze_tree_destroy(sparse);
    /* Halo off: the empty side is empty. */
    h->enabled = false;
    r = trace(&f, (double[3]){35.5, 30.3, -10.0}, z, 20.0, 20.0 + L, NULL);
    assert_true(r.alpha == 0.0f);
    haze_tree_destroy(f.tree);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(silhouette_rises_with_nxv_from_the_base),
        cmocka_unit_test(boundary_scales_with_gradient_power),
        cmocka_unit_test(tone_is_warm_facing_and_cool_away),
        cmocka_unit_test(distance_blend_ends_at_the_color),
        cmocka_unit_test(halo_strength_and_compositing),
        cmocka_unit_test(tone_through_the_integrator),
        cmocka_unit_test(silhouette_through_the_integrator),
        cmocka_unit_test(boundary_through_the_integrator),
        cmocka_unit_test(distance_through_the_integrator),
        cmocka_unit_test(halo_through_the_integrator),
    };
    return cmocka_run_group_tests_name("illustration", tests, NULL, NULL);
}
