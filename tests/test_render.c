/* The integrator and renderer against closed forms: constant boxes (tiles and leaves), a linear
 * ramp, a sphere, depth, sparse against dense, and thread independence. */
#include "support/unit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "haze/integrator.h"
#include "haze/render.h"
#include "haze/tree.h"
#include "support/fields.h"
#include "support/trees.h"

/* A box [0, n)^3 of constant density 1: as 128^3 upper tiles (tiles = 2), 8^3 lower tiles
 * (tiles = 1) or leaves (tiles = 0). */
static haze_tree *box_tree(int n, int tiles, double voxel)
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    const int step = tiles == 2 ? 128 : 8;
    for (int x = 0; x < n; x += step)
        for (int y = 0; y < n; y += step)
            for (int z = 0; z < n; z += step) {
                const int32_t o[3] = {x, y, z};
                if (tiles > 0) {
                    assert_int_equal(
                        haze_tree_builder_add_tile(b, (haze_level)tiles, o, 1.0f, true, NULL),
                        HAZE_OK);
                } else {
                    uint32_t li;
                    assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
                    haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                    for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
                        leaf->values[v] = 1.0f;
                    memset(haze_tree_builder_leaf_mask(b, leaf), 0xff, HAZE_LEAF_MASK_WORDS * 8);
                }
            }
    const double m[4][4] = {{voxel, 0, 0, 0}, {0, voxel, 0, 0}, {0, 0, voxel, 0}, {0, 0, 0, 1}};
    assert_int_equal(haze_tree_builder_set_transform(b, m, NULL), HAZE_OK);
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    return t;
}

/* Rays that start and end inside the plateau of a box, in random directions: the optical depth
 * is sigma * chord exactly, through the tile path (one span, no samples) and through leaves. */
static void box_plateau_is_exact(void **state)
{
    (void)state;
    for (int tiles = 0; tiles <= 2; ++tiles) {
        const int n = tiles == 2 ? 256 : 64;
        haze_tree *t = box_tree(n, tiles, 0.5);
        const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 0.3);
        haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
        o.t_min = 0.0;
        trees_seed(5);
        for (int r = 0; r < 200; ++r) {
            haze_ray ray;
            for (int a = 0; a < 3; ++a) {
                ray.origin[a] = 0.5 * (1.0 + (double)(rnd() % 1000) / 1000.0 * (n - 12));
                ray.dir[a] = (double)(rnd() % 2001) / 1000.0 - 1.0;
            }
            if (r < 6) { /* axis-parallel ones too */
                ray.dir[0] = ray.dir[1] = ray.dir[2] = 0.0;
                ray.dir[r % 3] = r < 3 ? 1.0 : -1.0;
            }
            fields_unit(ray.dir);
            /* Stay inside [0.5, n - 10] voxels on every axis: the last 8^3 block before the
             * box's upper faces borders background, so it is (rightly) sampled, not a tile. */
            double len = HUGE_VAL;
            for (int a = 0; a < 3; ++a) {
                if (ray.dir[a] > 1e-12)
                    len = fmin(len, (0.5 * (n - 10) - ray.origin[a]) / ray.dir[a]);
                else if (ray.dir[a] < -1e-12)
                    len = fmin(len, (0.25 - ray.origin[a]) / ray.dir[a]);
            }
            if (!(len > 0.1))
                continue;
            haze_counters c;
            memset(&c, 0, sizeof c);
            haze_ray_result res;
            haze_integrate_ray(&vol, &o, &ray, 0.0, len, 0.37, &res, &c);
            const double want = 1.0 - exp(-0.3 * len);
            assert_close(res.alpha, want, 1e-6);
            /* Emission E = A = 1: premultiplied color equals alpha. */
            assert_close(res.rgb[0], want, 1e-6);
            if (tiles > 0)
                assert_int_equal(c.samples, 0); /* the tile path takes no samples */
        }
        haze_tree_destroy(t);
    }
}

/* An orthographic camera along z through a box of n voxels: trilinear reconstruction makes the box
 * [-0.5, n - 0.5] with one-voxel linear ramps at the faces, so the exact optical depth is
 * sigma * n voxels. The march samples the ramp intervals at jittered points: each of the two
 * ramps is one interval of step dt, so the depth is within sigma * dt voxels of exact. */
static void box_through_faces_matches_chord(void **state)
{
    (void)state;
    for (int tiles = 0; tiles <= 1; ++tiles) {
        const int n = 64;
        haze_tree *t = box_tree(n, tiles, 1.0);
        const double sigma = 0.02;
        const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, sigma);
        haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
        d.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
        d.eye[0] = d.lookat[0] = 31.5;
        d.eye[1] = d.lookat[1] = 31.5;
        d.eye[2] = 200.0;
        d.lookat[2] = 0.0;
        d.ortho_width = 40.0; /* inside the box's x-y interior */
        d.width = 40;
        d.height = 40;
        haze_camera cam;
        assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
        const char *names[] = {"R", "G", "B", "A", "Z"};
        haze_image *img = NULL;
        assert_int_equal(haze_image_create(40, 40, 5, names, &img, NULL), HAZE_OK);
        haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
        ro.integrate.step_voxels = 0.25;
        ro.integrate.t_min = 0.0;
        assert_int_equal(haze_render(&vol, &cam, &ro, NULL, img, NULL, NULL, NULL, NULL), HAZE_OK);
        const float *a = haze_image_channel(img, "A");
        const double tau = sigma * n;
        for (int i = 0; i < 40 * 40; ++i) {
            const double lo = 1.0 - exp(-(tau - sigma * 0.25)),
                         hi = 1.0 - exp(-(tau + sigma * 0.25));
            assert_true((double)a[i] >= lo - 1e-7 && (double)a[i] <= hi + 1e-7);
        }
        /* Absorption only: no color. */
        assert_float_equal(haze_image_channel(img, "R")[0], 0.0f, 0.0f);
        haze_image_destroy(img);
        haze_tree_destroy(t);
    }
}

/* A sphere of radius R voxels (voxels with |p - c| <= R hold 1): an orthographic view along z
 * sees optical depth sigma * chord(b), chord of the sphere of radius R + 1/2 at distance b from the
 * center, up to the voxel staircase: each voxel column ends at floor(sqrt(R^2 - dx^2 - dy^2)), up
 * to one voxel short of the smooth sphere at each end, so the chord is within 2 voxels. (The march
 * itself is checked against brute-force integration of the same field elsewhere.) */
static void sphere_chords(void **state)
{
    (void)state;
    const int R = 40, c = 64;
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    for (int x = 16; x < 112; x += 8)
        for (int y = 16; y < 112; y += 8)
            for (int z = 16; z < 112; z += 8) {
                uint32_t li;
                assert_int_equal(haze_tree_builder_add_leaf(b, (int32_t[3]){x, y, z}, &li, NULL),
                                 HAZE_OK);
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                for (int v = 0; v < HAZE_LEAF_SIZE; ++v) {
                    const double dx = x + (v >> 6) - c, dy = y + ((v >> 3) & 7) - c,
                                 dz = z + (v & 7) - c;
                    leaf->values[v] = dx * dx + dy * dy + dz * dz <= R * R ? 1.0f : 0.0f;
                }
            }
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    const double sigma = 0.01;
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, sigma);
    haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
    o.step_voxels = 0.25;
    o.t_min = 0.0;
    int checked = 0;
    for (int i = 0; i < 400; ++i) {
        const double bx = (double)(i % 20) * 1.9 + 0.3, by = (double)(i / 20) * 1.7 + 0.2;
        const double bb = sqrt(bx * bx + by * by);
        if (bb > R - 4)
            continue;
        haze_ray ray = {{c + bx, c + by, -10.0}, {0.0, 0.0, 1.0}};
        haze_ray_result res;
        haze_integrate_ray(&vol, &o, &ray, 0.0, HUGE_VAL, 0.5, &res, NULL);
        const double tau = -log(1.0 - (double)res.alpha);
        /* Exact for the voxelized sphere: along z, trilinear is the bilinear blend (in x, y) of the
         * four nearest voxel columns, and each column's integral is its count of 1-voxels. */
        const int ix = (int)floor(bx), iy = (int)floor(by);
        const double fx = bx - ix, fy = by - iy;
        double want = 0.0;
        for (int n = 0; n < 4; ++n) {
            const int dx = ix + (n & 1), dy = iy + (n >> 1);
            const double w = ((n & 1) ? fx : 1.0 - fx) * ((n >> 1) ? fy : 1.0 - fy);
            const int rest = R * R - dx * dx - dy * dy;
            const int half = rest < 0 ? -1 : (int)floor(sqrt((double)rest));
            want += w * (2.0 * half + 1.0);
        }
        assert_close(tau, sigma * want, 1e-5);
        if (bb < R / 2) {
            const double chord = 2.0 * sqrt((R + 0.5) * (R + 0.5) - bb * bb);
            assert_close(tau, sigma * chord, sigma * 2.0);
        }
        ++checked;
    }
    assert_true(checked > 150);
    haze_tree_destroy(t);
}

/* Single scattering in a constant slab under a directional light travelling toward the eye
 * (along -z; the ray looks up +z from inside the plateau of a box of 128^3 tiles). A point at
 * distance s along the ray is seen through optical depth sigma s and lit through the rest of the
 * box above it, sigma (255.5 - z) (the plateau ends at 255, then a one-voxel ramp), so with
 * albedo a and phase p = 1 / 4 pi (g = 0, light and view aligned):
 *   radiance = int_0^L a sigma p E exp(-sigma s) exp(-sigma (255.5 - z0 - s)) ds
 *            = a sigma p E L exp(-sigma (255.5 - z0)).
 * The primary ray takes no density samples (tile path); each shadow ray samples only the last 8^3
 * block below the box's top face. */
static void single_scatter_slab_closed_form(void **state)
{
    (void)state;
    haze_tree *t = box_tree(256, 2, 1.0);
    const double sigma = 0.02, E = 3.0, albedo = 0.8, p = 1.0 / (4.0 * 3.14159265358979323846);
    haze_volume vol = fields_volume(t, HAZE_MODEL_SINGLE_SCATTER, sigma);
    for (int c = 0; c < 3; ++c) {
        vol.material.emission[c] = 0.0f;
        vol.material.albedo[c] = (float)albedo;
    }
    const haze_light sun = {HAZE_LIGHT_DIRECTIONAL, {0, 0, -1}, {0, 0, 0}, {E, E, E}, 0, 0};
    vol.lights = &sun;
    vol.light_count = 1;
    vol.shadow_step_voxels = 0.25; /* the shadow's ramp voxel, integrated to well under 2e-3 */
    haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
    o.step_voxels = 0.05;
    o.t_min = 0.0;
    const double z0 = 10.0, z1 = 110.0, L = z1 - z0;
    haze_ray ray = {{100.5, 100.5, z0}, {0.0, 0.0, 1.0}};
    haze_counters c;
    memset(&c, 0, sizeof c);
    haze_ray_result res;
    haze_integrate_ray(&vol, &o, &ray, 0.0, L, 0.5, &res, &c);
    const double want = albedo * sigma * p * E * L * exp(-sigma * (255.5 - z0));
    /* 2e-3: each 0.05-voxel interval holds the light constant at its sample point. */
    assert_close(res.rgb[0], want, want * 2e-3);
    assert_close(res.alpha, 1.0 - exp(-sigma * L), 1e-6);
    assert_int_equal(c.samples, 0);
    const uint64_t intervals = (uint64_t)(L / 0.05 + 0.5);
    assert_true(c.shadow_samples > 0 && c.shadow_samples <= intervals * (8 / 0.25 + 4));
    /* Without lights: no shadow work at all. */
    vol.light_count = 0;
    memset(&c, 0, sizeof c);
    haze_integrate_ray(&vol, &o, &ray, 0.0, L, 0.5, &res, &c);
    assert_int_equal(c.shadow_samples, 0);
    assert_close(res.rgb[0], 0.0, 0.0);
    haze_tree_destroy(t);
}

/* Density a * x along x (leaves): trilinear reproduces it, and the march with jitter u has error
 * a * |u - 1/2| * dt per unit length, so with dt -> 0 it converges to a (x1^2 - x0^2) / 2. */
static void linear_ramp_converges(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    const double a = 1.0 / 64.0;
    for (int x = 0; x < 64; x += 8)
        for (int y = 0; y < 16; y += 8)
            for (int z = 0; z < 16; z += 8) {
                uint32_t li;
                assert_int_equal(haze_tree_builder_add_leaf(b, (int32_t[3]){x, y, z}, &li, NULL),
                                 HAZE_OK);
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
                    leaf->values[v] = (float)(a * (x + (v >> 6)));
            }
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    /* sigma keeps the optical depth near 0.24, where alpha (a float) resolves it well. */
    const double sigma = 0.01;
    const haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, sigma);
    const double x0 = 3.3, x1 = 55.9;
    const double want_tau = sigma * a * (x1 * x1 - x0 * x0) / 2.0;
    haze_ray ray = {{x0, 7.25, 6.5}, {1.0, 0.0, 0.0}};
    double prev_err = HUGE_VAL;
    for (double step = 1.0; step >= 0.0625; step /= 2.0) {
        haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
        o.step_voxels = step;
        o.t_min = 0.0;
        haze_ray_result res;
        haze_integrate_ray(&vol, &o, &ray, 0.0, x1 - x0, 0.9, &res, NULL);
        const double tau = -log(1.0 - (double)res.alpha);
        const double err = fabs(tau - want_tau);
        assert_true(err <= sigma * a * 0.5 * step * (x1 - x0) + 1e-6);
        assert_true(err <= prev_err + 1e-6);
        prev_err = err;
    }
    /* At u = 1/2 (midpoints) a linear density is integrated exactly. */
    haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
    o.step_voxels = 0.7;
    o.t_min = 0.0;
    haze_ray_result res;
    haze_integrate_ray(&vol, &o, &ray, 0.0, x1 - x0, 0.5, &res, NULL);
    /* The last interval is clipped: its midpoint sample is still exact for a linear density. */
    assert_close(-log(1.0 - (double)res.alpha), want_tau, 1e-6);
    haze_tree_destroy(t);
}

/* Z is the camera depth where alpha reaches z_alpha: inside a plateau with the eye in the box,
 * alpha = 1 - exp(-sigma s), so s = ln 2 / sigma for 0.5. */
static void depth_is_where_alpha_crosses(void **state)
{
    (void)state;
    haze_tree *t = box_tree(256, 2, 1.0);
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 0.05);
    haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
    haze_ray ray = {{100.0, 100.0, 100.0}, {0.0, 0.6, 0.8}};
    haze_ray_result res;
    haze_integrate_ray(&vol, &o, &ray, 0.0, HUGE_VAL, 0.5, &res, NULL);
    assert_close(res.t_z, log(2.0) / 0.05, 1e-9);
    haze_tree_destroy(t);
}

/* Huge and bad densities never produce NaN; NaN voxels are counted and count as zero. */
static void extreme_densities_stay_finite(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    uint32_t li;
    assert_int_equal(haze_tree_builder_add_leaf(b, (int32_t[3]){0, 0, 0}, &li, NULL), HAZE_OK);
    haze_leaf *leaf = haze_tree_builder_leaf(b, li);
    for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
        leaf->values[v] = (v >> 6) < 4 ? 1e30f : NAN;
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 1e4);
    haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
    haze_counters c;
    memset(&c, 0, sizeof c);
    haze_ray ray = {{-5.0, 3.5, 3.5}, {1.0, 0.0, 0.0}};
    haze_ray_result res;
    haze_integrate_ray(&vol, &o, &ray, 0.0, HUGE_VAL, 0.5, &res, &c);
    assert_true(isfinite(res.alpha) && isfinite(res.rgb[0]) && isfinite(res.t_z));
    assert_float_equal(res.alpha, 1.0f, 1e-6f);
    /* From the far side the NaN half comes first: counted, and transparent. */
    haze_ray back = {{12.0, 3.5, 3.5}, {-1.0, 0.0, 0.0}};
    o.t_min = 0.0;
    memset(&c, 0, sizeof c);
    haze_integrate_ray(&vol, &o, &back, 0.0, 6.5, 0.5, &res, &c);
    assert_true(c.bad_samples > 0);
    assert_float_equal(res.alpha, 0.0f, 0.0f);
    haze_tree_destroy(t);
}

/* Sparse and dense see the same densities at the same lattice points. */
static void sparse_equals_dense(void **state)
{
    (void)state;
    trees_seed(11);
    ref_model m;
    haze_tree *t = random_tree(&m, NULL, 300, 120);
    /* Keep densities non-negative: the random model has negatives, which count as 0 anyway. */
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 0.05);
    long compared = 0;
    for (int r = 0; r < 3000; ++r) {
        haze_ray ray;
        /* From far out toward a random point of the data region. */
        for (int a = 0; a < 3; ++a) {
            ray.origin[a] = (double)rnd_range(-900, 900) + 0.37;
            ray.dir[a] = (double)rnd_range(-300, 300) - ray.origin[a];
        }
        if (r % 10 == 0)
            ray.dir[r % 3] = 0.0;
        fields_unit(ray.dir);
        haze_integrate_options o = HAZE_INTEGRATE_OPTIONS_DEFAULT;
        o.step_voxels = 0.7;
        haze_ray_result s, d;
        o.traversal = HAZE_TRAVERSAL_SPARSE;
        haze_integrate_ray(&vol, &o, &ray, 0.0, 4000.0, 0.3, &s, NULL);
        o.traversal = HAZE_TRAVERSAL_DENSE;
        haze_integrate_ray(&vol, &o, &ray, 0.0, 4000.0, 0.3, &d, NULL);
        assert_close(s.alpha, d.alpha, 1e-5);
        for (int ch = 0; ch < 3; ++ch)
            assert_close(s.rgb[ch], d.rgb[ch], 1e-5);
        compared += d.alpha > 0.0f;
    }
    assert_true(compared > 100);
    haze_tree_destroy(t);
    free(m.items);
}

static void reverse_parallel_for(void *self, int64_t count, int64_t grain, haze_range_fn fn,
                                 void *ctx)
{
    (void)self;
    (void)grain;
    for (int64_t end = count; end > 0; end -= 3)
        fn(ctx, end - 3 > 0 ? end - 3 : 0, end);
}

/* Tiles in any order give the same bits. */
static void image_is_independent_of_scheduling(void **state)
{
    (void)state;
    trees_seed(12);
    ref_model m;
    haze_tree *t = random_tree(&m, NULL, 200, 60);
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 0.05);
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.eye[0] = 900;
    d.eye[1] = 300;
    d.eye[2] = 700;
    d.width = 64;
    d.height = 48;
    haze_camera cam;
    assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
    const char *names[] = {"R", "G", "B", "A", "Z"};
    haze_image *a = NULL, *b = NULL;
    assert_int_equal(haze_image_create(64, 48, 5, names, &a, NULL), HAZE_OK);
    assert_int_equal(haze_image_create(64, 48, 5, names, &b, NULL), HAZE_OK);
    haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    ro.spp = 3;
    ro.tile_size = 8;
    const haze_executor ex = {reverse_parallel_for, NULL};
    haze_counters ca, cb;
    assert_int_equal(haze_render(&vol, &cam, &ro, NULL, a, &ca, NULL, NULL, NULL), HAZE_OK);
    assert_int_equal(haze_render(&vol, &cam, &ro, &ex, b, &cb, NULL, NULL, NULL), HAZE_OK);
    for (int c = 0; c < 5; ++c)
        assert_memory_equal(a->channels[c], b->channels[c], 64 * 48 * sizeof(float));
    assert_int_equal(ca.samples, cb.samples);
    assert_int_equal(ca.rays, 64 * 48 * 3);
    float alpha = 0.0f;
    for (int i = 0; i < 64 * 48; ++i) {
        alpha += haze_image_channel(a, "A")[i];
        assert_true(isfinite(haze_image_channel(a, "Z")[i]));
    }
    assert_true(alpha > 1.0f); /* the camera sees something */
    haze_image_destroy(a);
    haze_image_destroy(b);
    haze_tree_destroy(t);
    free(m.items);
}

/* A sparse tree for screen coverage: clusters of 2^3 leaves far apart (one against a lower node's
 * low face with no lower node below it, one against an upper node's), 8^3 and 128^3 tiles, on a
 * rotated grid. */
static haze_tree *coverage_tree(void)
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    const int32_t clusters[][3] = {
        {0, 0, 0}, {128, 40, 16}, {-200, 96, 300}, {4096, 8, 8}, {600, -300, 64}};
    for (size_t i = 0; i < sizeof clusters / sizeof clusters[0]; ++i)
        for (int c = 0; c < 8; ++c) {
            const int32_t o[3] = {clusters[i][0] + 8 * (c & 1), clusters[i][1] + 4 * (c & 2),
                                  clusters[i][2] + 2 * (c & 4)};
            uint32_t li;
            assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
            haze_leaf *leaf = haze_tree_builder_leaf(b, li);
            for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
                leaf->values[v] = 0.5f + 0.5f * (float)((v * 37) % 11) / 11.0f;
            memset(haze_tree_builder_leaf_mask(b, leaf), 0xff, HAZE_LEAF_MASK_WORDS * 8);
        }
    const int32_t t8[3] = {256, 256, -64}, t128[3] = {-512, -384, -256};
    assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_LOWER, t8, 2.0f, true, NULL),
                     HAZE_OK);
    assert_int_equal(haze_tree_builder_add_tile(b, HAZE_LEVEL_UPPER, t128, 0.25f, true, NULL),
                     HAZE_OK);
    const double c = cos(0.4), sn = sin(0.4);
    const double m[4][4] = {{c, -sn, 0, 10}, {sn, c, 0, -20}, {0, 0, 1.25, 5}, {0, 0, 0, 1}};
    assert_int_equal(haze_tree_builder_set_transform(b, m, NULL), HAZE_OK);
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    return t;
}

/* Renders through haze_render (with screen coverage) and checks every pixel against its ray
 * traced directly; returns the counters. */
static haze_counters render_against_rays(const haze_volume *vol, const haze_camera_desc *d,
                                         haze_integrate_options io)
{
    haze_camera cam;
    assert_int_equal(haze_camera_init(&cam, d, NULL), HAZE_OK);
    const char *names[] = {"R", "G", "B", "A", "Z"};
    haze_image *img = NULL;
    assert_int_equal(haze_image_create(d->width, d->height, 5, names, &img, NULL), HAZE_OK);
    haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    ro.integrate = io;
    ro.seed = 5;
    haze_counters c;
    assert_int_equal(haze_render(vol, &cam, &ro, NULL, img, &c, NULL, NULL, NULL), HAZE_OK);
    long seen = 0;
    for (int y = 0; y < d->height; ++y)
        for (int x = 0; x < d->width; ++x) {
            const uint64_t pixel = (uint64_t)y * (uint64_t)d->width + (uint64_t)x;
            haze_ray ray;
            haze_camera_ray(&cam, x + 0.5, y + 0.5, &ray);
            haze_ray_result r;
            haze_integrate_ray(vol, &io, &ray, 0.0, HUGE_VAL, haze_hash_uniform(5, pixel, 0, 0), &r,
                               NULL);
            assert_true(haze_image_channel(img, "R")[pixel] == r.rgb[0]);
            assert_true(haze_image_channel(img, "G")[pixel] == r.rgb[1]);
            assert_true(haze_image_channel(img, "B")[pixel] == r.rgb[2]);
            assert_true(haze_image_channel(img, "A")[pixel] == r.alpha);
            seen += r.alpha > 0.0f;
        }
    assert_true(seen > 20);
    haze_image_destroy(img);
    return c;
}

/* Screen coverage skips only rays that see nothing: every pixel equals its ray traced directly,
 * from outside (perspective and orthographic, many rays culled), from inside (nothing culled),
 * and with dense traversal or tricubic filtering (coverage off). */
static void coverage_skips_only_empty_rays(void **state)
{
    (void)state;
    haze_tree *t = coverage_tree();
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 0.5);
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.width = 96;
    d.height = 64;
    d.fov_y_deg = 25.0;
    /* From above the data, from the side, from inside the 128^3 tile, and close up (a pixel is
     * half a voxel: the box edges, where the field fades to 0, are resolved). */
    const double eyes[4][3] = {
        {300, 200, 2500}, {-2400, 300, -500}, {-278, -488, -350}, {116.6, 77.1, 120}};
    const double looks[4][3] = {{150, 0, 0}, {0, 0, 0}, {0, 0, 0}, {116.6, 77.1, 35}};
    haze_integrate_options io = HAZE_INTEGRATE_OPTIONS_DEFAULT;
    io.step_voxels = 0.5;
    for (int e = 0; e < 4; ++e) {
        for (int proj = 0; proj < 2; ++proj) {
            memcpy(d.eye, eyes[e], sizeof d.eye);
            memcpy(d.lookat, looks[e], sizeof d.lookat);
            d.projection = proj ? HAZE_PROJECTION_ORTHOGRAPHIC : HAZE_PROJECTION_PERSPECTIVE;
            d.ortho_width = e == 3 ? 32.0 : 2500.0;
            const haze_counters c = render_against_rays(&vol, &d, io);
            assert_int_equal(c.rays, 96 * 64);
            if (e == 2 && proj == 0)
                assert_int_equal(c.culled_rays, 0); /* a box straddles the eye plane */
            else if (e != 2)
                assert_true(c.culled_rays > 96 * 64 / (e == 3 ? 8 : 2));
        }
    }
    d.projection = HAZE_PROJECTION_PERSPECTIVE;
    memcpy(d.eye, eyes[0], sizeof d.eye);
    memcpy(d.lookat, looks[0], sizeof d.lookat);
    io.traversal = HAZE_TRAVERSAL_DENSE;
    assert_int_equal(render_against_rays(&vol, &d, io).culled_rays, 0);
    io.traversal = HAZE_TRAVERSAL_SPARSE;
    io.filter = HAZE_FILTER_TRICUBIC;
    assert_int_equal(render_against_rays(&vol, &d, io).culled_rays, 0);
    haze_tree_destroy(t);
}

typedef struct progress_log {
    int64_t calls, last_done, total;
    bool monotonic;
} progress_log;

static void log_progress(void *ctx, int64_t done, int64_t total)
{
    progress_log *p = ctx; /* serial render: no race */
    p->monotonic = p->monotonic && done > p->last_done && (p->total == 0 || total == p->total);
    p->calls++;
    p->last_done = done;
    p->total = total;
}

/* Progress counts work, not pixels: the traced pixels plus one per tile, so the many culled
 * pixels around a small volume do not make the first tiles look like most of the work. */
static void progress_counts_traced_pixels(void **state)
{
    (void)state;
    haze_tree *t = coverage_tree();
    const haze_volume vol = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, 0.5);
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.width = 96;
    d.height = 64;
    d.fov_y_deg = 25.0;
    const double eye[3] = {300, 200, 2500}, look[3] = {150, 0, 0};
    memcpy(d.eye, eye, sizeof eye);
    memcpy(d.lookat, look, sizeof look);
    haze_camera cam;
    assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
    const char *names[] = {"R", "G", "B", "A", "Z"};
    haze_image *img = NULL;
    assert_int_equal(haze_image_create(d.width, d.height, 5, names, &img, NULL), HAZE_OK);
    haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    haze_counters c;
    progress_log log = {0, 0, 0, true};
    assert_int_equal(haze_render(&vol, &cam, &ro, NULL, img, &c, log_progress, &log, NULL),
                     HAZE_OK);
    const int64_t tiles = (int64_t)((96 + ro.tile_size - 1) / ro.tile_size) *
                          ((64 + ro.tile_size - 1) / ro.tile_size);
    assert_int_equal(log.calls, tiles); /* one report per tile, each one further */
    assert_true(log.monotonic);
    assert_true(c.culled_rays > 96 * 64 / 2);
    assert_int_equal(log.total, (int64_t)(c.rays - c.culled_rays) + tiles);
    assert_int_equal(log.last_done, log.total);
    haze_image_destroy(img);
    haze_tree_destroy(t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(box_plateau_is_exact),
        cmocka_unit_test(box_through_faces_matches_chord),
        cmocka_unit_test(sphere_chords),
        cmocka_unit_test(single_scatter_slab_closed_form),
        cmocka_unit_test(linear_ramp_converges),
        cmocka_unit_test(depth_is_where_alpha_crosses),
        cmocka_unit_test(extreme_densities_stay_finite),
        cmocka_unit_test(sparse_equals_dense),
        cmocka_unit_test(image_is_independent_of_scheduling),
        cmocka_unit_test(coverage_skips_only_empty_rays),
        cmocka_unit_test(progress_counts_traced_pixels),
    };
    return cmocka_run_group_tests_name("render", tests, NULL, NULL);
}
