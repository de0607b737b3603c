/* Blackbody colour: chromaticity against published Planckian-locus values, the RGB's hue and
 * luminance, the lookup table against the direct function, and the zero rules. */
#include "support/unit.h"

#include <math.h>
#include <stdlib.h>

#include "haze/blackbody.h"

/* Planckian-locus chromaticities, CIE 1931 2-degree observer. All but illuminant A are from John
 * Walker's "Colour Rendering of Spectra" (fourmilab.ch/documents/specrend, 1996; the table in
 * specrend.c, computed with c2 = 1.4388e-2 m K and the CIE table at 5 nm over 380..780 nm),
 * printed to 4 decimals. Illuminant A is from CIE 15:2004: x = 0.44757, y = 0.40745, a
 * Planckian radiator at 2856 K (2848 K with the older c2 = 1.435e-2 that defines it). */
static const double locus[][3] = {
    {1000.0, 0.6528, 0.3444},   {1500.0, 0.5857, 0.3931}, {2000.0, 0.5267, 0.4133},
    {2856.0, 0.44757, 0.40745}, {3000.0, 0.4369, 0.4041}, {4000.0, 0.3805, 0.3768},
    {5000.0, 0.3451, 0.3516},   {6500.0, 0.3135, 0.3237}, {8000.0, 0.2952, 0.3048},
    {10000.0, 0.2807, 0.2884},
};

/* Measured: at most 1.2e-4 (10000 K, y); the 4-decimal rounding of the table alone is 5e-5. */
#define XY_TOLERANCE 2e-4

static double luminance(const float rgb[3])
{
    return 0.2126 * (double)rgb[0] + 0.7152 * (double)rgb[1] + 0.0722 * (double)rgb[2];
}

static void xy_matches_the_planckian_locus(void **state)
{
    (void)state;
    for (size_t n = 0; n < sizeof locus / sizeof locus[0]; ++n) {
        double xy[2];
        haze_blackbody_xy(locus[n][0], xy);
        if (fabs(xy[0] - locus[n][1]) > XY_TOLERANCE || fabs(xy[1] - locus[n][2]) > XY_TOLERANCE)
            fail_msg("%g K: xy (%.5f, %.5f), published (%.5f, %.5f)", locus[n][0], xy[0], xy[1],
                     locus[n][1], locus[n][2]);
    }
    /* Clamping: below 500 K and above 40000 K the colour stops changing. */
    double a[2], b[2];
    haze_blackbody_xy(100.0, a);
    haze_blackbody_xy(500.0, b);
    assert_true(a[0] == b[0] && a[1] == b[1]);
    haze_blackbody_xy(1e9, a);
    haze_blackbody_xy(40000.0, b);
    assert_true(a[0] == b[0] && a[1] == b[1]);
}

static void rgb_is_warm_then_blue_with_unit_luminance(void **state)
{
    (void)state;
    for (double k = 500.0; k <= 40000.0; k *= 1.01) {
        float rgb[3];
        haze_blackbody_rgb(k, rgb);
        /* Components are clipped, never negative, and scaled to luminance 1 everywhere. */
        assert_true(rgb[0] >= 0.0f && rgb[1] >= 0.0f && rgb[2] >= 0.0f);
        assert_close(luminance(rgb), 1.0, 1e-6);
        if (k < 5000.0 && k > 1901.0 && !(rgb[0] > rgb[1] && rgb[1] > rgb[2]))
            fail_msg("%g K is not warm: %g %g %g", k, (double)rgb[0], (double)rgb[1],
                     (double)rgb[2]);
        /* Below 1901 K blue is clipped to 0: still red over green over (zero) blue. */
        if (k <= 1901.0 && !(rgb[0] > rgb[1] && rgb[2] == 0.0f))
            fail_msg("%g K: %g %g %g", k, (double)rgb[0], (double)rgb[1], (double)rgb[2]);
        if (k > 8000.0 && !(rgb[2] > rgb[1] && rgb[1] > rgb[0]))
            fail_msg("%g K is not bluish: %g %g %g", k, (double)rgb[0], (double)rgb[1],
                     (double)rgb[2]);
    }
    /* Near D65's temperature the colour is close to white (6504 K: D65 lies a little off the
     * locus, so not exactly). */
    float w[3];
    haze_blackbody_rgb(6504.0, w);
    for (int c = 0; c < 3; ++c)
        assert_close(w[c], 1.0, 0.07);
}

static void table_is_within_its_stated_error(void **state)
{
    (void)state;
    haze_blackbody_table *t = malloc(sizeof *t);
    assert_non_null(t);
    haze_blackbody_table_init(t);
    double worst = 0.0, worst_above_2000 = 0.0;
    /* Dense in log T, so every table interval is sampled many times. */
    for (double k = 450.0; k <= 45000.0; k *= 1.0002) {
        float want[3], got[3];
        haze_blackbody_rgb(k, want);
        haze_blackbody_lookup(t, k, got);
        for (int c = 0; c < 3; ++c) {
            const double e = fabs((double)want[c] - (double)got[c]);
            worst = fmax(worst, e);
            if (k >= 2000.0)
                worst_above_2000 = fmax(worst_above_2000, e);
        }
    }
    print_message("blackbody table: max error %.3g overall, %.3g from 2000 K\n", worst,
                  worst_above_2000);
    assert_true(worst <= HAZE_BLACKBODY_TABLE_ERROR);
    assert_true(worst_above_2000 <= 2e-5);
    /* The ends are the entries themselves. */
    float a[3], b[3];
    haze_blackbody_rgb(500.0, a);
    haze_blackbody_lookup(t, 500.0, b);
    for (int c = 0; c < 3; ++c)
        assert_float_equal(a[c], b[c], 1e-6f);
    haze_blackbody_lookup(t, 1e-300, b); /* 1e306 mired: clamps, no overflow */
    for (int c = 0; c < 3; ++c)
        assert_float_equal(a[c], b[c], 1e-6f);
    haze_blackbody_rgb(40000.0, a);
    haze_blackbody_lookup(t, 1e12, b);
    for (int c = 0; c < 3; ++c)
        assert_float_equal(a[c], b[c], 1e-6f);
    free(t);
}

static void bad_temperatures_give_zero(void **state)
{
    (void)state;
    static haze_blackbody_table t;
    haze_blackbody_table_init(&t);
    const double bad[] = {0.0, -0.0, -300.0, (double)NAN, HUGE_VAL, -HUGE_VAL};
    for (size_t n = 0; n < sizeof bad / sizeof bad[0]; ++n) {
        float rgb[3] = {9.0f, 9.0f, 9.0f}, lut[3] = {9.0f, 9.0f, 9.0f};
        double xy[2] = {9.0, 9.0};
        haze_blackbody_rgb(bad[n], rgb);
        haze_blackbody_lookup(&t, bad[n], lut);
        haze_blackbody_xy(bad[n], xy);
        for (int c = 0; c < 3; ++c) {
            assert_true(rgb[c] == 0.0f);
            assert_true(lut[c] == 0.0f);
        }
        assert_true(xy[0] == 0.0 && xy[1] == 0.0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(xy_matches_the_planckian_locus),
        cmocka_unit_test(rgb_is_warm_then_blue_with_unit_luminance),
        cmocka_unit_test(table_is_within_its_stated_error),
        cmocka_unit_test(bad_temperatures_give_zero),
    };
    return cmocka_run_group_tests_name("blackbody", tests, NULL, NULL);
}
