/* Shading building blocks: transfer functions, opacity correction and extinction, and gradients
 * of the reconstructed field. */
#include "support/unit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "haze/sampler.h"
#include "haze/transfer.h"
#include "haze/tree.h"
#include "support/trees.h"

/* ---- Transfer functions ------------------------------------------------------------------ */

static void expect_rgba(const haze_transfer *tf, double value, float r, float g, float b,
                        float opacity, float eps)
{
    float rgb[3], a;
    haze_transfer_eval(tf, value, rgb, &a);
    if (!(fabsf(rgb[0] - r) <= eps && fabsf(rgb[1] - g) <= eps && fabsf(rgb[2] - b) <= eps &&
          fabsf(a - opacity) <= eps))
        fail_msg("at %g: %g %g %g %g, want %g %g %g %g", value, (double)rgb[0], (double)rgb[1],
                 (double)rgb[2], (double)a, (double)r, (double)g, (double)b, (double)opacity);
}

static void transfer_interpolates_and_clamps(void **state)
{
    (void)state;
    const haze_transfer_point pts[] = {
        {-1.0, 0.0f, 0.0f, 1.0f, 0.0f},
        {0.5, 1.0f, 0.5f, 0.0f, 0.5f},
        {2.0, 4.0f, 0.5f, 2.0f, 1.0f},
    };
    haze_transfer *tf = malloc(sizeof *tf);
    assert_non_null(tf);
    assert_int_equal(haze_transfer_init(tf, pts, 3, NULL), HAZE_OK);
    /* At the points: their values exactly. */
    expect_rgba(tf, -1.0, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f);
    expect_rgba(tf, 0.5, 1.0f, 0.5f, 0.0f, 0.5f, 0.0f);
    expect_rgba(tf, 2.0, 4.0f, 0.5f, 2.0f, 1.0f, 0.0f);
    /* Between: linear. A quarter of the way from -1 to 0.5 is -0.625. */
    expect_rgba(tf, -0.625, 0.25f, 0.125f, 0.75f, 0.125f, 1e-6f);
    /* Two thirds of the way from 0.5 to 2 is 1.5. */
    expect_rgba(tf, 1.5, 3.0f, 0.5f, 4.0f / 3.0f, 5.0f / 6.0f, 1e-6f);
    /* Outside: the end points; infinities too. */
    expect_rgba(tf, -7.0, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f);
    expect_rgba(tf, -HUGE_VAL, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f);
    expect_rgba(tf, 1e300, 4.0f, 0.5f, 2.0f, 1.0f, 0.0f);
    expect_rgba(tf, HUGE_VAL, 4.0f, 0.5f, 2.0f, 1.0f, 0.0f);
    /* NaN: nothing. */
    expect_rgba(tf, (double)NAN, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f);

    /* The fast table agrees within its computed error, and the error is small (the kink at 0.5
     * falls between entries 0.5 apart in 1023ths of the range). */
    print_message("transfer table error for 3 points: %.3g\n", (double)tf->fast_error);
    assert_true(tf->fast_error < 2e-3f);
    trees_seed(3);
    for (int s = 0; s < 100000; ++s) {
        const double v = -1.5 + 4.0 * (double)(rnd() % 1000000) / 1e6;
        float a[3], b[3], oa, ob;
        haze_transfer_eval(tf, v, a, &oa);
        haze_transfer_eval_fast(tf, v, b, &ob);
        for (int c = 0; c < 3; ++c)
            assert_true(fabsf(a[c] - b[c]) <= tf->fast_error + 1e-6f);
        assert_true(fabsf(oa - ob) <= tf->fast_error + 1e-6f);
    }
    float rgb[3], a;
    haze_transfer_eval_fast(tf, (double)NAN, rgb, &a);
    assert_true(rgb[0] == 0.0f && rgb[1] == 0.0f && rgb[2] == 0.0f && a == 0.0f);
    haze_transfer_eval_fast(tf, 1e300, rgb, &a);
    assert_true(rgb[0] == 4.0f && a == 1.0f);
    haze_transfer_eval_fast(tf, -1e300, rgb, &a);
    assert_true(rgb[2] == 1.0f && a == 0.0f);
    free(tf);
}

/* Points on table entries make the table exact: 1024 entries over [0, 1023] sit on integers. */
static void transfer_table_is_exact_on_entries(void **state)
{
    (void)state;
    const haze_transfer_point pts[] = {
        {0.0, 0.0f, 0.0f, 0.0f, 0.0f},
        {100.0, 1.0f, 0.0f, 0.0f, 1.0f},
        {101.0, 0.0f, 1.0f, 0.0f, 0.25f},
        {1023.0, 0.0f, 0.0f, 1.0f, 0.5f},
    };
    haze_transfer *tf = malloc(sizeof *tf);
    assert_non_null(tf);
    assert_int_equal(haze_transfer_init(tf, pts, 4, NULL), HAZE_OK);
    assert_true(tf->fast_error < 1e-6f);
    free(tf);
}

static void transfer_single_point_is_constant(void **state)
{
    (void)state;
    const haze_transfer_point pt = {3.0, 0.25f, 0.5f, 0.75f, 0.125f};
    haze_transfer *tf = malloc(sizeof *tf);
    assert_non_null(tf);
    assert_int_equal(haze_transfer_init(tf, &pt, 1, NULL), HAZE_OK);
    const double values[] = {-1e30, 2.999, 3.0, 3.001, 1e30};
    for (size_t n = 0; n < 5; ++n) {
        expect_rgba(tf, values[n], 0.25f, 0.5f, 0.75f, 0.125f, 0.0f);
        float rgb[3], a;
        haze_transfer_eval_fast(tf, values[n], rgb, &a);
        assert_true(rgb[0] == 0.25f && rgb[1] == 0.5f && rgb[2] == 0.75f && a == 0.125f);
    }
    assert_true(tf->fast_error == 0.0f);
    free(tf);
}

static void transfer_rejects_bad_points(void **state)
{
    (void)state;
    haze_transfer *tf = malloc(sizeof *tf);
    assert_non_null(tf);
    const haze_transfer_point good = {0.0, 1.0f, 1.0f, 1.0f, 0.5f};
    struct {
        haze_transfer_point second;
        const char *message;
    } cases[] = {
        {{0.0, 1.0f, 1.0f, 1.0f, 0.5f}, "point 1: value is not greater"},
        {{-1.0, 1.0f, 1.0f, 1.0f, 0.5f}, "point 1: value is not greater"},
        {{(double)NAN, 1.0f, 1.0f, 1.0f, 0.5f}, "point 1: value is not finite"},
        {{HUGE_VAL, 1.0f, 1.0f, 1.0f, 0.5f}, "point 1: value is not finite"},
        {{1.0, -0.5f, 1.0f, 1.0f, 0.5f}, "point 1: colour must be finite and >= 0"},
        {{1.0, 1.0f, NAN, 1.0f, 0.5f}, "point 1: colour must be finite and >= 0"},
        {{1.0, 1.0f, 1.0f, INFINITY, 0.5f}, "point 1: colour must be finite and >= 0"},
        {{1.0, 1.0f, 1.0f, 1.0f, 1.5f}, "point 1: opacity must be in [0, 1]"},
        {{1.0, 1.0f, 1.0f, 1.0f, -0.1f}, "point 1: opacity must be in [0, 1]"},
        {{1.0, 1.0f, 1.0f, 1.0f, NAN}, "point 1: opacity must be in [0, 1]"},
    };
    for (size_t n = 0; n < sizeof cases / sizeof cases[0]; ++n) {
        const haze_transfer_point pts[2] = {good, cases[n].second};
        haze_error err;
        haze_error_clear(&err);
        assert_int_equal(haze_transfer_init(tf, pts, 2, &err), HAZE_ERR_INVALID_ARG);
        assert_int_equal(err.status, HAZE_ERR_INVALID_ARG);
        if (strstr(err.message, cases[n].message) == NULL)
            fail_msg("case %zu: message \"%s\", want \"%s\"", n, err.message, cases[n].message);
        assert_non_null(strstr(err.message, "transfer function: "));
    }
    /* Counts. */
    haze_error err;
    haze_transfer_point many[HAZE_TRANSFER_MAX_POINTS + 1];
    for (int n = 0; n <= HAZE_TRANSFER_MAX_POINTS; ++n)
        many[n] = (haze_transfer_point){(double)n, 0.0f, 0.0f, 0.0f, 0.0f};
    assert_int_equal(haze_transfer_init(tf, many, 0, &err), HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "needs 1 to 64 points (got 0)"));
    assert_int_equal(haze_transfer_init(tf, many, HAZE_TRANSFER_MAX_POINTS + 1, &err),
                     HAZE_ERR_INVALID_ARG);
    assert_int_equal(haze_transfer_init(tf, NULL, 3, NULL), HAZE_ERR_INVALID_ARG);
    assert_int_equal(haze_transfer_init(tf, many, HAZE_TRANSFER_MAX_POINTS, NULL), HAZE_OK);
    /* A range whose width overflows a double. */
    const haze_transfer_point wide[2] = {{-1e308, 0.0f, 0.0f, 0.0f, 0.0f},
                                         {1e308, 0.0f, 0.0f, 0.0f, 0.0f}};
    assert_int_equal(haze_transfer_init(tf, wide, 2, &err), HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "too wide"));
    free(tf);
}

/* ---- Opacity ----------------------------------------------------------------------------- */

static void opacity_correction_identities(void **state)
{
    (void)state;
    const double ops[] = {1e-12, 1e-6, 0.01, 0.3, 0.5, 0.9, 0.999999};
    for (size_t n = 0; n < sizeof ops / sizeof ops[0]; ++n) {
        const double a = ops[n];
        /* The reference step gives the opacity itself. */
        assert_true(haze_opacity_correct(a, 0.5, 0.5) == a);
        /* Two half steps compose to one full step: 1 - (1 - h)^2 = a. */
        const double h = haze_opacity_correct(a, 0.25, 0.5);
        assert_close(1.0 - (1.0 - h) * (1.0 - h), a, 1e-15 + 1e-13 * a);
        /* ...and a double step is two steps. */
        assert_close(haze_opacity_correct(a, 1.0, 0.5), 1.0 - (1.0 - a) * (1.0 - a),
                     1e-15 + 1e-13 * a);
        /* Small opacities keep their relative precision (1 - pow would lose it). */
        if (a < 1e-5)
            assert_close(haze_opacity_correct(a, 0.05, 0.5) / a, 0.1, 1e-6);
    }
    /* 0 and 1 are exact at any step. */
    const double steps[] = {1e-9, 0.1, 0.5, 3.0, 1e9};
    for (size_t n = 0; n < sizeof steps / sizeof steps[0]; ++n) {
        assert_true(haze_opacity_correct(0.0, steps[n], 0.5) == 0.0);
        assert_true(haze_opacity_correct(1.0, steps[n], 0.5) == 1.0);
    }
    /* No step, no opacity; out-of-range opacities clamp. */
    assert_true(haze_opacity_correct(0.7, 0.0, 0.5) == 0.0);
    assert_true(haze_opacity_correct(1.2, 0.3, 0.5) == 1.0);
    assert_true(haze_opacity_correct(-0.2, 0.3, 0.5) == 0.0);
    assert_true(haze_opacity_correct((double)NAN, 0.3, 0.5) == 0.0);
}

static void extinction_round_trips(void **state)
{
    (void)state;
    const double ref = 0.5;
    const double ops[] = {0.0, 1e-12, 1e-6, 0.01, 0.3, 0.5, 0.9, 0.999999};
    for (size_t n = 0; n < sizeof ops / sizeof ops[0]; ++n) {
        const double a = ops[n];
        const double sigma = haze_opacity_to_extinction(a, ref);
        assert_true(sigma >= 0.0);
        /* exp(-sigma ref) = 1 - a: the opacity over ref, through expm1 to keep small ones. */
        assert_close(-expm1(-sigma * ref), a, 1e-15 + 1e-13 * a);
        /* Over any other step, exact exponential compositing gives the corrected opacity. */
        assert_close(-expm1(-sigma * 0.2), haze_opacity_correct(a, 0.2, ref), 1e-15 + 1e-13 * a);
    }
    /* Opacity 1: large and finite, opaque in float and double. */
    const double s1 = haze_opacity_to_extinction(1.0, ref);
    assert_true(isfinite(s1));
    assert_close(s1, HAZE_OPACITY_MAX_TAU / ref, 0.0);
    assert_true(exp(-s1 * ref) == 0.0 && expf(-(float)(s1 * ref)) == 0.0f);
    /* Monotone up to the cap: the largest opacity below 1 stays below it. */
    assert_true(haze_opacity_to_extinction(nextafter(1.0, 0.0), ref) < s1);
    assert_true(haze_opacity_to_extinction(-0.5, ref) == 0.0);
    assert_true(haze_opacity_to_extinction(2.0, ref) == s1);
}

/* ---- Gradients --------------------------------------------------------------------------- */

/* A Gaussian blob exp(-|p - c|^2 / s^2) stored in leaves covering [-48, 48)^3, index space. */
static const double blob_center[3] = {0.3, -0.7, 0.45};
#define BLOB_S 8.0

static haze_tree *blob_tree(void)
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    for (int32_t x = -48; x < 48; x += 8)
        for (int32_t y = -48; y < 48; y += 8)
            for (int32_t z = -48; z < 48; z += 8) {
                uint32_t li;
                assert_int_equal(haze_tree_builder_add_leaf(b, (int32_t[3]){x, y, z}, &li, NULL),
                                 HAZE_OK);
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                for (int v = 0; v < HAZE_LEAF_SIZE; ++v) {
                    const double p[3] = {x + (v >> 6), y + ((v >> 3) & 7), z + (v & 7)};
                    double r2 = 0.0;
                    for (int a = 0; a < 3; ++a)
                        r2 += (p[a] - blob_center[a]) * (p[a] - blob_center[a]);
                    leaf->values[v] = (float)exp(-r2 / (BLOB_S * BLOB_S));
                }
                memset(haze_tree_builder_leaf_mask(b, leaf), 0xff, HAZE_LEAF_MASK_WORDS * 8);
            }
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    return t;
}

/* Largest angle (degrees) between -gradient and the outward radial direction, over points on
 * spheres of radius 3, 6 and 12 voxels around the centre (Fibonacci directions). */
static double worst_gradient_angle(haze_accessor *acc, haze_filter filter)
{
    const double radii[] = {3.0, 6.0, 12.0};
    const int count = 400;
    double worst = 0.0;
    for (int r = 0; r < 3; ++r)
        for (int n = 0; n < count; ++n) {
            const double zc = 1.0 - 2.0 * (n + 0.5) / count, rho = sqrt(1.0 - zc * zc);
            const double phi = 2.399963229728653 * n; /* golden angle */
            const double dir[3] = {rho * cos(phi), rho * sin(phi), zc};
            float g[3];
            haze_sample_gradient(acc, filter, (float)(blob_center[0] + radii[r] * dir[0]),
                                 (float)(blob_center[1] + radii[r] * dir[1]),
                                 (float)(blob_center[2] + radii[r] * dir[2]), g);
            const double gd[3] = {(double)g[0], (double)g[1], (double)g[2]};
            const double len = sqrt(gd[0] * gd[0] + gd[1] * gd[1] + gd[2] * gd[2]);
            assert_true(len > 0.0);
            double cosine = -(gd[0] * dir[0] + gd[1] * dir[1] + gd[2] * dir[2]) / len;
            cosine = cosine > 1.0 ? 1.0 : cosine;
            worst = fmax(worst, acos(cosine) * (180.0 / 3.14159265358979323846));
        }
    return worst;
}

static void gradient_of_a_blob_points_outward(void **state)
{
    (void)state;
    haze_tree *t = blob_tree();
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    const double tri = worst_gradient_angle(&acc, HAZE_FILTER_TRILINEAR);
    const double cubic = worst_gradient_angle(&acc, HAZE_FILTER_TRICUBIC);
    const double nearest = worst_gradient_angle(&acc, HAZE_FILTER_NEAREST);
    print_message("blob normals: worst angle %.3f deg trilinear, %.3f tricubic, %.3f nearest\n",
                  tri, cubic, nearest);
    /* Measured 0.50 and 0.37 degrees; nearest (about 15) is a staircase and is not held to it. */
    assert_true(tri < 1.0);
    assert_true(cubic < 1.0);
    /* The magnitude at the centre is ~0 and at radius s it is 2 r / s^2 exp(-r^2 / s^2) (the
     * difference over +-1 voxel shrinks it by a little; the B-spline's blur by more). */
    float g[3];
    haze_sample_gradient(&acc, HAZE_FILTER_TRILINEAR, (float)(blob_center[0] + BLOB_S),
                         (float)blob_center[1], (float)blob_center[2], g);
    assert_close(g[0], -2.0 / BLOB_S * exp(-1.0), 0.02 * 2.0 / BLOB_S * exp(-1.0));
    /* NaN positions give 0; so does a point out of range (every sample reads the background). */
    haze_sample_gradient(&acc, HAZE_FILTER_TRICUBIC, NAN, 0.0f, 0.0f, g);
    assert_true(g[0] == 0.0f && g[1] == 0.0f && g[2] == 0.0f);
    haze_sample_gradient(&acc, HAZE_FILTER_TRILINEAR, 3e9f, 0.0f, 0.0f, g);
    assert_true(g[0] == 0.0f && g[1] == 0.0f && g[2] == 0.0f);
    haze_tree_destroy(t);
}

/* A linear ramp v = 2x - y + 0.5z inside one block of leaves: every filter's central difference
 * (trilinear and tricubic reproduce the ramp; nearest's voxel difference is the same slope) is
 * exactly (2, -1, 0.5). */
static void gradient_of_a_ramp_is_exact(void **state)
{
    (void)state;
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    for (int32_t x = 0; x < 32; x += 8)
        for (int32_t y = 0; y < 32; y += 8)
            for (int32_t z = 0; z < 32; z += 8) {
                uint32_t li;
                assert_int_equal(haze_tree_builder_add_leaf(b, (int32_t[3]){x, y, z}, &li, NULL),
                                 HAZE_OK);
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                for (int v = 0; v < HAZE_LEAF_SIZE; ++v)
                    leaf->values[v] = (float)(2 * (x + (v >> 6)) - (y + ((v >> 3) & 7))) +
                                      0.5f * (float)(z + (v & 7));
            }
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    const haze_filter filters[] = {HAZE_FILTER_NEAREST, HAZE_FILTER_TRILINEAR,
                                   HAZE_FILTER_TRICUBIC};
    trees_seed(11);
    for (int f = 0; f < 3; ++f)
        for (int s = 0; s < 2000; ++s) {
            /* Stay 3 voxels inside, so +-1 and the B-spline's footprint see only the ramp. */
            float p[3];
            for (int a = 0; a < 3; ++a)
                p[a] = 3.0f + 25.0f * (float)(rnd() % 100000) / 1e5f;
            float g[3];
            haze_sample_gradient(&acc, filters[f], p[0], p[1], p[2], g);
            assert_float_equal(g[0], 2.0f, 1e-4f);
            assert_float_equal(g[1], -1.0f, 1e-4f);
            assert_float_equal(g[2], 0.5f, 1e-4f);
        }
    haze_tree_destroy(t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(transfer_interpolates_and_clamps),
        cmocka_unit_test(transfer_table_is_exact_on_entries),
        cmocka_unit_test(transfer_single_point_is_constant),
        cmocka_unit_test(transfer_rejects_bad_points),
        cmocka_unit_test(opacity_correction_identities),
        cmocka_unit_test(extinction_round_trips),
        cmocka_unit_test(gradient_of_a_blob_points_outward),
        cmocka_unit_test(gradient_of_a_ramp_is_exact),
    };
    return cmocka_run_group_tests_name("shading", tests, NULL, NULL);
}
