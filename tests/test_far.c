/* Grids far from the origin: a box at index coordinates near +2e9 and -2e9 renders as it does at
 * the origin (the samplers resolve voxels anywhere in int32's range), and a second cluster 4e9
 * voxels away, which makes the data box span nearly all of index space, changes nothing and costs
 * nothing: no primary, shadow or light-cache ray walks the empty root space between the clusters
 * block by block (each render takes milliseconds; before, minutes). CTest's TIMEOUT guards the
 * time, the comparisons the images. */
#include "support/unit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/render.h"
#include "support/fields.h"

enum { W = 16, H = 12, N = 16 };

/* Adds an N^3 box of density 1 at index origin o (whole leaves). */
static void add_box(haze_tree_builder *b, const int32_t o[3])
{
    fields_add_box_leaves(b, o, (int32_t[3]){o[0] + N, o[1] + N, o[2] + N}, 1.0f);
}

/* The box at index offset `at` (a multiple of 4096 on every axis), placed in the world at the
 * origin; with `far_twin`, a second box at -at - 4096 that no camera or light ray meets. */
static haze_tree *far_tree(int32_t at, bool far_twin)
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(0.0f, &b, NULL), HAZE_OK);
    const int32_t o[3] = {at, at, at};
    add_box(b, o);
    if (far_twin) {
        const int32_t t[3] = {-at - 4096, -at - 4096, -at - 4096};
        add_box(b, t);
    }
    const double m[4][4] = {
        {1, 0, 0, -(double)at}, {0, 1, 0, -(double)at}, {0, 0, 1, -(double)at}, {0, 0, 0, 1}};
    assert_int_equal(haze_tree_builder_set_transform(b, m, NULL), HAZE_OK);
    haze_tree *tree = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &tree, NULL), HAZE_OK);
    return tree;
}

/* A light below the box shining up: its shadow rays run along -y, 1e9 voxels (point, spot) or
 * out of the data box (directional), through the empty root space when the twin is there. */
static haze_light light_of(haze_light_type type);

/* The filter of the next renders (trilinear unless a test says otherwise). */
static haze_filter g_filter = HAZE_FILTER_TRILINEAR;

static haze_light light_of(haze_light_type type)
{
    haze_light l;
    memset(&l, 0, sizeof l);
    l.type = type;
    l.direction[1] = 1.0;
    l.position[0] = l.position[2] = 0.5 * N;
    l.position[1] = -1e9;
    const double c = type == HAZE_LIGHT_DIRECTIONAL ? 2.0 : 2e18; /* 1/d^2 at 1e9 */
    l.color[0] = l.color[1] = l.color[2] = c;
    l.cos_inner = cos(0.001);
    l.cos_outer = cos(0.002);
    return l;
}

/* R, G, B, A of a W x H render of tree from +z with the light; the caller frees it. */
static float *render(const haze_tree *tree, const haze_light *light, haze_shadows shadows,
                     haze_estimator shadow_estimator)
{
    haze_volume vol = fields_volume(tree, HAZE_MODEL_SINGLE_SCATTER, 0.1);
    vol.material.emission[0] = vol.material.emission[1] = vol.material.emission[2] = 0.0f;
    vol.lights = light;
    vol.light_count = 1;
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.eye[0] = d.lookat[0] = d.eye[1] = d.lookat[1] = 0.5 * N;
    d.eye[2] = 6.0 * N;
    d.lookat[2] = 0.5 * N;
    d.fov_y_deg = 20.0;
    d.width = W;
    d.height = H;
    haze_camera cam;
    assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
    const char *names[] = {"R", "G", "B", "A", "Z"};
    haze_image *img = NULL;
    assert_int_equal(haze_image_create(W, H, 5, names, &img, NULL), HAZE_OK);
    haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    ro.shadows = shadows;
    /* Exact primaries: a march's jitter starts where the clip does, which the twin moves. */
    ro.integrate.estimator = HAZE_ESTIMATOR_EXACT;
    ro.integrate.t_min = 0.0;
    ro.integrate.filter = g_filter;
    ro.integrate.shadow_estimator = 1 + (int)shadow_estimator;
    haze_error err = {0};
    if (haze_render(&vol, &cam, &ro, NULL, img, NULL, NULL, NULL, &err) != HAZE_OK)
        fail_msg("render: %s", err.message);
    float *px = malloc(sizeof(float) * 4 * W * H);
    for (int c = 0; c < 4; ++c)
        memcpy(px + c * W * H, haze_image_channel(img, names[c]), sizeof(float) * W * H);
    haze_image_destroy(img);
    return px;
}

static void assert_same_image(const float *a, const float *b, double tol, const char *what)
{
    for (int i = 0; i < 4 * W * H; ++i)
        if (!(fabs((double)a[i] - (double)b[i]) <= tol * (1.0 + fabs((double)a[i]))))
            fail_msg("%s: value %d is %.9g, at the origin %.9g", what, i, (double)b[i],
                     (double)a[i]);
}

static void far_grids_render_as_at_the_origin(void **state)
{
    (void)state;
    const int32_t at = 488281 * 4096; /* about 2e9; -2e9 in the next test */
    const haze_light_type types[] = {HAZE_LIGHT_DIRECTIONAL, HAZE_LIGHT_POINT, HAZE_LIGHT_SPOT};
    const haze_shadows modes[] = {HAZE_SHADOWS_MARCHED, HAZE_SHADOWS_CACHED};
    const haze_estimator shadow_estimators[] = {HAZE_ESTIMATOR_MARCH, HAZE_ESTIMATOR_EXACT};
    haze_tree *origin = far_tree(0, false), *alone = far_tree(at, false),
              *twins = far_tree(at, true);
    for (int t = 0; t < 3; ++t)
        for (int m = 0; m < 2; ++m)
            for (int e = 0; e < 2; ++e) {
                const haze_light l = light_of(types[t]);
                float *ref = render(origin, &l, modes[m], shadow_estimators[e]);
                double lit = 0.0, alpha = 0.0;
                for (int i = 0; i < W * H; ++i) {
                    lit += (double)ref[i];
                    alpha += (double)ref[3 * W * H + i];
                }
                assert_true(lit > 0.01 && alpha > 1.0); /* lit, and not black */
                char what[128];
                snprintf(what, sizeof what, "light %d, shadows %d, estimator %d", t, m, e);
                float *a = render(alone, &l, modes[m], shadow_estimators[e]);
                assert_same_image(ref, a, 1e-4, what);
                float *b = render(twins, &l, modes[m], shadow_estimators[e]);
                /* The twin stretches the clip of the shadow rays past the box: a march's last
                 * step there differs (within its error); exact ones integrate the same field. */
                assert_same_image(a, b, e == 0 ? 2e-2 : 1e-5, what);
                free(ref);
                free(a);
                free(b);
            }
    haze_tree_destroy(alone);
    haze_tree_destroy(twins);
    haze_tree_destroy(origin);
}

/* At -2e9 too, with every filter: nearest and tricubic reconstruct in double beyond 2^20 voxels. */
static void far_grids_filter_as_at_the_origin(void **state)
{
    (void)state;
    const haze_filter filters[] = {HAZE_FILTER_TRILINEAR, HAZE_FILTER_NEAREST,
                                   HAZE_FILTER_TRICUBIC};
    const char *names[] = {"trilinear", "nearest", "tricubic"};
    haze_tree *origin = far_tree(0, false), *far = far_tree(-488282 * 4096, false);
    const haze_light l = light_of(HAZE_LIGHT_DIRECTIONAL);
    for (int f = 0; f < 3; ++f) {
        g_filter = filters[f];
        float *ref = render(origin, &l, HAZE_SHADOWS_MARCHED, HAZE_ESTIMATOR_MARCH);
        float *a = render(far, &l, HAZE_SHADOWS_MARCHED, HAZE_ESTIMATOR_MARCH);
        double alpha = 0.0;
        for (int i = 0; i < W * H; ++i)
            alpha += (double)ref[3 * W * H + i];
        assert_true(alpha > 1.0);
        assert_same_image(ref, a, 1e-4, names[f]);
        free(ref);
        free(a);
    }
    g_filter = HAZE_FILTER_TRILINEAR;
    haze_tree_destroy(origin);
    haze_tree_destroy(far);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(far_grids_render_as_at_the_origin),
        cmocka_unit_test(far_grids_filter_as_at_the_origin),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
