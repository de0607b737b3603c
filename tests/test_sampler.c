/* Reconstruction: trilinear, nearest and tricubic against a brute-force evaluation through plain
 * lookups. The fast paths (inside a leaf, across its faces through the neighbor table, tiles)
 * must give the same float as the slow definition (tricubic: to the rounding of a double sum). */
#include "support/unit.h"

#include <math.h>
#include <stdlib.h>

#include "haze/sample_kernels.h"
#include "haze/sampler.h"
#include "haze/tree.h"
#include "support/fields.h"
#include "support/trees.h"

/* The definition: the 8 corners through haze_tree_value, lerped in the same order. */
static float brute_trilinear(const haze_tree *t, float x, float y, float z)
{
    const float fx = floorf(x), fy = floorf(y), fz = floorf(z);
    const int32_t i = (int32_t)fx, j = (int32_t)fy, k = (int32_t)fz;
    float c[8];
    for (int n = 0; n < 8; ++n)
        c[n] = haze_tree_value(t, i + (n >> 2), j + ((n >> 1) & 1), k + (n & 1));
    return haze_trilerp(c, x - fx, y - fy, z - fz);
}

static float frand(void)
{
    return (float)(rnd() % 1000000) / 1000000.0f;
}

static void trilinear_matches_the_definition_everywhere(void **state)
{
    (void)state;
    trees_seed(7);
    ref_model m;
    haze_tree *t = random_tree(&m, NULL, 400, 150);
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    long checked = 0;
    /* Around every item: inside, on its faces, across its upper faces and corners. */
    for (int n = 0; n < m.count; ++n) {
        const ref_item *it = &m.items[n];
        const int32_t d = ref_dim_of(it->level) > 128 ? 128 : ref_dim_of(it->level);
        for (int s = 0; s < 300; ++s) {
            float p[3];
            for (int a = 0; a < 3; ++a) {
                const float f = frand();
                /* A third of the coordinates sit within a voxel of a face. */
                const float off =
                    s % 3 == 0 ? (float)d - 1.0f + f : (s % 3 == 1 ? -1.0f + f : f * (float)d);
                p[a] = (float)it->origin[a] + off;
            }
            const float want = brute_trilinear(t, p[0], p[1], p[2]);
            const float got = haze_sample_trilinear(&acc, p[0], p[1], p[2]);
            if (want != got)
                fail_msg("trilinear at (%g, %g, %g): %.9g, want %.9g", (double)p[0], (double)p[1],
                         (double)p[2], (double)got, (double)want);
            ++checked;
        }
    }
    /* Coherent rays through everything: the access pattern of the marcher. */
    for (int r = 0; r < 200; ++r) {
        float p[3] = {(float)rnd_range(-350, 350) + frand(), (float)rnd_range(-350, 350) + frand(),
                      -400.0f};
        const float dir[3] = {0.013f * (float)(r % 7), -0.021f * (float)(r % 5), 0.5f};
        for (int s = 0; s < 1600; ++s) {
            const float want = brute_trilinear(t, p[0], p[1], p[2]);
            const float got = haze_sample_trilinear(&acc, p[0], p[1], p[2]);
            if (want != got)
                fail_msg("ray sample %d: %.9g, want %.9g", s, (double)got, (double)want);
            if (haze_sample_trilinear_in_range(&acc, p[0], p[1], p[2]) != want)
                fail_msg("unchecked ray sample %d differs", s);
            for (int a = 0; a < 3; ++a)
                p[a] += dir[a];
            ++checked;
        }
    }
    assert_true(checked > 400000);
    haze_tree_destroy(t);
    free(m.items);
}

static void nearest_reads_the_rounded_voxel(void **state)
{
    (void)state;
    trees_seed(8);
    ref_model m;
    haze_tree *t = random_tree(&m, NULL, 100, 30);
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    for (int s = 0; s < 100000; ++s) {
        const float p[3] = {(float)rnd_range(-330, 330) + frand(),
                            (float)rnd_range(-330, 330) + frand(),
                            (float)rnd_range(-330, 330) + frand()};
        const float want =
            haze_tree_value(t, (int32_t)floorf(p[0] + 0.5f), (int32_t)floorf(p[1] + 0.5f),
                            (int32_t)floorf(p[2] + 0.5f));
        assert_true(haze_sample_nearest(&acc, p[0], p[1], p[2]) == want);
    }
    haze_tree_destroy(t);
    free(m.items);
}

/* A leaf next to constant tiles: the neighbor table points at constant blocks with the tile's
 * value, and a linear ramp is reproduced exactly where the cell is inside the leaf. */
static void leaf_beside_tiles_and_background(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(-1.0f, &b, NULL), HAZE_OK);
    uint32_t li;
    assert_int_equal(haze_tree_builder_add_leaf(b, (int32_t[3]){0, 0, 0}, &li, NULL), HAZE_OK);
    assert_int_equal(
        haze_tree_builder_add_tile(b, HAZE_LEVEL_LOWER, (int32_t[3]){8, 0, 0}, 5.0f, true, NULL),
        HAZE_OK);
    haze_leaf *leaf = haze_tree_builder_leaf(b, li);
    for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
        leaf->values[v] = (float)(v >> 6); /* value = x */
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    /* Two distinct constant neighbors (5 from the tile, -1 background): two constant blocks. */
    assert_int_equal(t->block_count, t->leaf_count + 2);
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    /* Inside: value = x exactly. */
    assert_float_equal(haze_sample_trilinear(&acc, 3.25f, 2.5f, 4.75f), 3.25f, 1e-6f);
    /* Across the +x face into the tile: lerp between 7 and 5. */
    assert_float_equal(haze_sample_trilinear(&acc, 7.5f, 2.0f, 3.0f), 6.0f, 1e-6f);
    /* Across +y into background: between 4 and -1. */
    assert_float_equal(haze_sample_trilinear(&acc, 4.0f, 7.25f, 3.0f), 4.0f * 0.75f - 0.25f, 1e-6f);
    /* Out of range and NaN give the background, never NaN. */
    assert_float_equal(haze_sample_trilinear(&acc, 3e9f, 0.0f, 0.0f), -1.0f, 0.0f);
    assert_float_equal(haze_sample_trilinear(&acc, NAN, 0.0f, 0.0f), -1.0f, 0.0f);
    assert_float_equal(haze_sample_nearest(&acc, 0.0f, -INFINITY, 0.0f), -1.0f, 0.0f);
    /* Negative coordinates floor correctly: (-0.5) is between voxel -1 (background) and 0. */
    assert_float_equal(haze_sample_trilinear(&acc, -0.5f, 1.0f, 1.0f), -0.5f, 1e-6f);
    assert_int_equal(haze_floor_i32(-0.5f), -1);
    assert_int_equal(haze_floor_i32(-1.0f), -1);
    assert_int_equal(haze_floor_i32(2.999f), 2);
    haze_tree_destroy(t);
}

/* The tricubic definition: the double sum of B-spline weights times the 64 values. */
static void brute_weights(double t, double w[4])
{
    w[0] = (1.0 - t) * (1.0 - t) * (1.0 - t) / 6.0;
    w[1] = (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0;
    w[2] = (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0;
    w[3] = t * t * t / 6.0;
}

static double brute_tricubic(const haze_tree *t, float x, float y, float z)
{
    const double fx = floor((double)x), fy = floor((double)y), fz = floor((double)z);
    double wx[4], wy[4], wz[4];
    brute_weights((double)x - fx, wx);
    brute_weights((double)y - fy, wy);
    brute_weights((double)z - fz, wz);
    double sum = 0.0;
    for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b)
            for (int c = 0; c < 4; ++c)
                sum += wx[a] * wy[b] * wz[c] *
                       (double)haze_tree_value(t, (int32_t)fx - 1 + a, (int32_t)fy - 1 + b,
                                               (int32_t)fz - 1 + c);
    return sum;
}

static void tricubic_matches_the_definition_everywhere(void **state)
{
    (void)state;
    trees_seed(9);
    ref_model m;
    haze_tree *t = random_tree(&m, NULL, 400, 150);
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    long checked = 0;
    double worst = 0.0;
    /* Around every item: inside, within two voxels of its faces on both sides (where the 4^3
     * footprint crosses into neighbors, tiles and background), and anywhere in it. */
    for (int n = 0; n < m.count; ++n) {
        const ref_item *it = &m.items[n];
        const int32_t d = ref_dim_of(it->level) > 128 ? 128 : ref_dim_of(it->level);
        for (int s = 0; s < 200; ++s) {
            float p[3];
            for (int a = 0; a < 3; ++a) {
                const float f = 2.0f * frand();
                const float off = s % 3 == 0 ? (float)d - 2.0f + f
                                             : (s % 3 == 1 ? -2.0f + f : 0.5f * f * (float)d);
                p[a] = (float)it->origin[a] + off;
            }
            const double want = brute_tricubic(t, p[0], p[1], p[2]);
            const float got = haze_sample_tricubic(&acc, p[0], p[1], p[2]);
            const double e = fabs((double)got - want);
            worst = fmax(worst, e / fmax(1.0, fabs(want)));
            /* Both sums are double; the result is rounded once to float (half an ulp, 2^-24
             * relative), plus the different summation order. */
            if (e > 1.2e-7 * fmax(1.0, fabs(want)))
                fail_msg("tricubic at (%.9g, %.9g, %.9g): %.9g, want %.12g", (double)p[0],
                         (double)p[1], (double)p[2], (double)got, want);
            ++checked;
        }
    }
    /* Coherent rays: the marcher's access pattern. */
    for (int r = 0; r < 100; ++r) {
        float p[3] = {(float)rnd_range(-350, 350) + frand(), (float)rnd_range(-350, 350) + frand(),
                      -400.0f};
        const float dir[3] = {0.017f * (float)(r % 7), -0.023f * (float)(r % 5), 0.5f};
        for (int s = 0; s < 1600; ++s) {
            const double want = brute_tricubic(t, p[0], p[1], p[2]);
            const float got = haze_sample_tricubic(&acc, p[0], p[1], p[2]);
            if (fabs((double)got - want) > 1.2e-7 * fmax(1.0, fabs(want)))
                fail_msg("ray sample %d: %.9g, want %.12g", s, (double)got, want);
            for (int a = 0; a < 3; ++a)
                p[a] += dir[a];
            ++checked;
        }
    }
    print_message("tricubic: %ld points, worst relative difference %.3g\n", checked, worst);
    assert_true(checked > 200000);
    /* Out of range and NaN give the background (0 here). */
    assert_true(haze_sample_tricubic(&acc, 3e9f, 0.0f, 0.0f) == t->background);
    assert_true(haze_sample_tricubic(&acc, 0.0f, -1.5e9f, 0.0f) == t->background);
    assert_true(haze_sample_tricubic(&acc, 0.0f, 0.0f, NAN) == t->background);
    assert_true(haze_sample_tricubic(&acc, INFINITY, 0.0f, 0.0f) == t->background);
    haze_tree_destroy(t);
    free(m.items);
}

/* Leaves, tiles and background all holding 0.3: the B-spline's weights sum to 1, so the field
 * comes back exactly, across every kind of block border. */
static void tricubic_reproduces_a_constant_exactly(void **state)
{
    (void)state;
    const float c = 0.3f;
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(c, &b, NULL), HAZE_OK);
    for (int32_t x = 0; x < 24; x += 8)
        for (int32_t y = 0; y < 24; y += 8) {
            uint32_t li;
            assert_int_equal(haze_tree_builder_add_leaf(b, (int32_t[3]){x, y, 0}, &li, NULL),
                             HAZE_OK);
            haze_leaf *leaf = haze_tree_builder_leaf(b, li);
            for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
                leaf->values[v] = c;
        }
    assert_int_equal(
        haze_tree_builder_add_tile(b, HAZE_LEVEL_LOWER, (int32_t[3]){0, 0, 8}, c, true, NULL),
        HAZE_OK);
    assert_int_equal(
        haze_tree_builder_add_tile(b, HAZE_LEVEL_UPPER, (int32_t[3]){128, 0, 0}, c, true, NULL),
        HAZE_OK);
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    trees_seed(10);
    for (int s = 0; s < 200000; ++s) {
        const float p[3] = {(float)rnd_range(-20, 150) + frand(),
                            (float)rnd_range(-20, 40) + frand(),
                            (float)rnd_range(-20, 40) + frand()};
        const float got = haze_sample_tricubic(&acc, p[0], p[1], p[2]);
        if (got != c)
            fail_msg("at (%g, %g, %g): %.9g", (double)p[0], (double)p[1], (double)p[2],
                     (double)got);
    }
    haze_tree_destroy(t);
}

/* v = 0.5x - 0.25y + 0.125z + 2 (exact in float at every voxel) over 4x4x4 leaves: a cubic
 * B-spline reproduces linear functions, so the sample is the ramp at p, to float rounding. */
static void tricubic_reproduces_a_linear_field(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    for (int32_t x = -16; x < 16; x += 8)
        for (int32_t y = -16; y < 16; y += 8)
            for (int32_t z = -16; z < 16; z += 8) {
                uint32_t li;
                assert_int_equal(haze_tree_builder_add_leaf(b, (int32_t[3]){x, y, z}, &li, NULL),
                                 HAZE_OK);
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
                    leaf->values[v] = 0.5f * (float)(x + (v >> 6)) -
                                      0.25f * (float)(y + ((v >> 3) & 7)) +
                                      0.125f * (float)(z + (v & 7)) + 2.0f;
            }
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    trees_seed(12);
    for (int s = 0; s < 100000; ++s) {
        /* Footprints stay inside [-16, 16): p in [-15, 13). Every eighth point sits on a leaf
         * border plane, half of them exactly on a voxel. */
        float p[3];
        for (int a = 0; a < 3; ++a)
            p[a] = -15.0f + 28.0f * frand();
        if (s % 8 == 0)
            p[s % 3] = (s % 16 == 0) ? 0.0f : -0.5f;
        const double want = 0.5 * (double)p[0] - 0.25 * (double)p[1] + 0.125 * (double)p[2] + 2.0;
        const float got = haze_sample_tricubic(&acc, p[0], p[1], p[2]);
        if (fabs((double)got - want) > 1.2e-7 * fmax(1.0, fabs(want)))
            fail_msg("at (%.9g, %.9g, %.9g): %.9g, want %.12g", (double)p[0], (double)p[1],
                     (double)p[2], (double)got, want);
    }
    /* On a voxel the ramp is the stored value itself. */
    assert_true(haze_sample_tricubic(&acc, 3.0f, -2.0f, 5.0f) ==
                0.5f * 3.0f + 0.5f + 0.625f + 2.0f);
    haze_tree_destroy(t);
}

/* The marcher's sample by definition: 8 corners through haze_tree_value, cleaned, lerped in
 * double in haze_trilerp_d's order. */
static double brute_clean(const haze_tree *t, const double p[3], bool *bad)
{
    int32_t ijk[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
        ijk[a] = (int32_t)floor(p[a]);
        f[a] = p[a] - floor(p[a]);
    }
    float c[8];
    for (int n = 0; n < 8; ++n)
        c[n] = haze_tree_value(t, ijk[0] + (n >> 2), ijk[1] + ((n >> 1) & 1), ijk[2] + (n & 1));
    *bad = haze_clean_corners(c);
    return haze_trilerp_d(c, f[0], f[1], f[2]);
}

/* Smooth data with a NaN every 97th voxel and a negative value every 89th. */
static double spotted(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    (void)ctx;
    const uint32_t h =
        ((uint32_t)i * 73856093u) ^ ((uint32_t)j * 19349663u) ^ ((uint32_t)k * 83492791u);
    if (h % 97u == 0u)
        return (double)NAN;
    if (h % 89u == 0u)
        return -1.0;
    return 1.0 + 0.5 * sin(0.3 * i) * cos(0.2 * j + 0.1 * k);
}

/* Each kernel's batches on rays of every direction through a tree: the definition bit for bit,
 * the same bad samples. */
static void check_kernel(const haze_sample_kernels *k, const haze_tree *t, double extent)
{
    long checked = 0;
    for (int r = 0; r < 300; ++r) {
        haze_iray ray;
        for (int a = 0; a < 3; ++a) {
            ray.origin[a] = extent * (2.0 * frand() - 1.0);
            ray.dir[a] = 2.0 * frand() - 1.0;
        }
        if (r % 10 == 0)
            ray.dir[r % 3] = 0.0; /* on a lattice plane's direction */
        fields_unit(ray.dir);
        haze_accessor acc;
        haze_accessor_init(&acc, t);
        double ts[HAZE_SAMPLE_BATCH], out[HAZE_SAMPLE_BATCH];
        double at = 0.0;
        for (int b = 0; b < 20; ++b) {
            const int n = 1 + (int)(rnd() % HAZE_SAMPLE_BATCH);
            for (int i = 0; i < n; ++i) {
                ts[i] = at;
                at += 0.25 + frand();
            }
            uint64_t bad = 0;
            k->trilinear(&acc, &ray, ts, n, out, &bad);
            for (int i = 0; i < n; ++i) {
                const double p[3] = {ray.origin[0] + ts[i] * ray.dir[0],
                                     ray.origin[1] + ts[i] * ray.dir[1],
                                     ray.origin[2] + ts[i] * ray.dir[2]};
                bool want_bad = false;
                const double want = brute_clean(t, p, &want_bad);
                if (want != out[i] || want_bad != (((bad >> i) & 1u) != 0u))
                    fail_msg("%s kernel at (%.17g, %.17g, %.17g): %.17g (bad %d), want %.17g (%d)",
                             k->name, p[0], p[1], p[2], out[i], (int)((bad >> i) & 1u), want,
                             (int)want_bad);
                ++checked;
            }
        }
    }
    assert_true(checked > 100000);
}

static void sample_kernels_agree_bit_for_bit(void **state)
{
    (void)state;
    trees_seed(11);
    ref_model m;
    haze_tree *sparse = random_tree(&m, NULL, 400, 150);
    const int32_t lo[3] = {-40, -40, -40}, hi[3] = {40, 40, 40};
    haze_tree *dense = fields_leaf_tree(lo, hi, spotted, NULL, NULL, false);
    const haze_sample_kernels *kernels[2] = {haze_sample_kernels_scalar(),
                                             haze_sample_kernels_avx2()};
    for (int i = 0; i < 2; ++i) {
        if (kernels[i] == NULL)
            continue; /* no AVX2 here: the scalar kernel is the one that runs */
        check_kernel(kernels[i], sparse, 350.0);
        check_kernel(kernels[i], dense, 30.0);
    }
    /* The choice is one of them: AVX2 wherever the CPU has it. */
    const haze_sample_kernels *best = haze_sample_kernels_get();
    assert_true(best == kernels[0] || best == kernels[1]);
    assert_true(kernels[1] == NULL || best == kernels[1]);
    haze_tree_destroy(sparse);
    haze_tree_destroy(dense);
    free(m.items);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(trilinear_matches_the_definition_everywhere),
        cmocka_unit_test(nearest_reads_the_rounded_voxel),
        cmocka_unit_test(leaf_beside_tiles_and_background),
        cmocka_unit_test(tricubic_matches_the_definition_everywhere),
        cmocka_unit_test(tricubic_reproduces_a_constant_exactly),
        cmocka_unit_test(tricubic_reproduces_a_linear_field),
        cmocka_unit_test(sample_kernels_agree_bit_for_bit),
    };
    return cmocka_run_group_tests_name("sampler", tests, NULL, NULL);
}
