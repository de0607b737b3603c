/* CTest `motion`: motion blur from a velocity grid and from a moving camera (docs/motion_blur.md).
 *
 * The scene: a box of density 1 on voxels [0, 16)^3 (index = world), so its trilinear field is
 * p(x) p(y) p(z) with p the profile 1 on [0, 15], ramps to 0 over [-1, 0] and [15, 16]; a ray along
 * z at lateral (x, y) inside the plateau in y has optical depth sigma * 16 * p(x). Velocity
 * (20, 0, 0) world units per second everywhere: at time t the field is the box moved by 20t along
 * x, so the ray's transmittance is exp(-16 sigma p(x - 20t)) exactly. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "support/unit.h"

#include "haze/motion.h"
#include "haze/render.h"
#include "support/fields.h"

#define SIGMA 0.2
#define SPEED 20.0

static double profile(double u)
{
    if (u <= -1.0 || u >= 16.0)
        return 0.0;
    if (u < 0.0)
        return u + 1.0;
    if (u > 15.0)
        return 16.0 - u;
    return 1.0;
}

/* The time average over the shutter [0, 1] s of the ray's transmittance at lateral x: the closed
 * form exp(-16 sigma p(x - 20t)) integrated over t (piecewise, by a fine midpoint sum). */
static double mean_transmittance(double x)
{
    const int n = 200000;
    double sum = 0.0;
    for (int i = 0; i < n; ++i)
        sum += exp(-16.0 * SIGMA * profile(x - SPEED * (i + 0.5) / n));
    return sum / n;
}

typedef struct world {
    haze_tree *box;
    haze_tree *vel[3];
    haze_motion *motion;
} world;

/* A tree of background v and no nodes: the same value everywhere. */
static haze_tree *uniform_tree(float v)
{
    haze_tree_builder *b = NULL;
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_create(v, &b, NULL), HAZE_OK);
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    return t;
}

static void world_make(world *w, double vx, double open_s, double close_s)
{
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {16, 16, 16};
    w->box = fields_box_tree(lo, hi, 1.0f, 0, NULL);
    w->vel[0] = uniform_tree((float)vx);
    w->vel[1] = uniform_tree(0.0f);
    w->vel[2] = uniform_tree(0.0f);
    const haze_tree *const grids[3] = {w->box, NULL, NULL};
    const haze_tree *const v[3] = {w->vel[0], w->vel[1], w->vel[2]};
    haze_error err = {0};
    assert_int_equal(haze_motion_create(v, NULL, open_s, close_s, grids, &w->motion, &err),
                     HAZE_OK);
}

static void world_free(world *w)
{
    haze_motion_destroy(w->motion);
    haze_tree_destroy(w->box);
    for (int c = 0; c < 3; ++c)
        haze_tree_destroy(w->vel[c]);
}

/* An orthographic camera looking down z at the box: 64 x 8 pixels of one world unit, pixel i's
 * center at x = i - 23.5 (eye_x 8), the rows inside the box's plateau in y. */
static haze_camera camera_at_x(double eye_x)
{
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
    const double eye[3] = {eye_x, 8.0, 40.0}, look[3] = {eye_x, 8.0, 0.0};
    memcpy(d.eye, eye, sizeof eye);
    memcpy(d.lookat, look, sizeof look);
    d.ortho_width = 64.0;
    d.width = 64;
    d.height = 8;
    haze_camera cam;
    assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
    return cam;
}

static haze_image *render(const haze_volume *vol, const haze_camera *cam,
                          const haze_render_options *o)
{
    haze_image *img = NULL;
    const char *names[5] = {"R", "G", "B", "A", "Z"};
    assert_int_equal(haze_image_create(cam->width, cam->height, 5, names, &img, NULL), HAZE_OK);
    haze_error err = {0};
    const haze_status s = haze_render(vol, cam, o, NULL, img, NULL, NULL, NULL, &err);
    if (s != HAZE_OK)
        fail_msg("render: %s", err.message);
    return img;
}

static haze_render_options blur_options(int spp, double open_s, double close_s)
{
    haze_render_options o = HAZE_RENDER_OPTIONS_DEFAULT;
    o.spp = spp;
    o.pixel_center = true; /* only the time differs between a pixel's rays */
    o.integrate.estimator = HAZE_ESTIMATOR_EXACT;
    o.integrate.t_min = 0.0;
    o.shutter_open_s = open_s;
    o.shutter_close_s = close_s;
    return o;
}

/* At each time the ray sees the box moved by v t: T = exp(-16 sigma p(x - 8t)), exactly with the
 * exact estimator (the moved field is still trilinear along the ray, so Simpson per cell is exact),
 * and march within its step's error. */
static void uniform_velocity_moves_the_box(void **state)
{
    (void)state;
    world w;
    world_make(&w, SPEED, 0.0, 1.0);
    assert_true(haze_motion_moves(w.motion));
    assert_float_equal(w.motion->max_displacement, SPEED, 1e-9);
    haze_volume vol = fields_volume(w.box, HAZE_MODEL_ABSORPTION, SIGMA);
    vol.motion = w.motion;
    const double times[] = {0.0, 0.1, 0.3, 0.5, 0.75, 1.0};
    const double xs[] = {-0.5, 0.5, 3.25, 7.5, 15.5, 17.0, 19.6, 23.5, 30.25, 35.5};
    const haze_estimator es[2] = {HAZE_ESTIMATOR_EXACT, HAZE_ESTIMATOR_MARCH};
    for (int e = 0; e < 2; ++e) {
        const haze_integrate_options opts = fields_options(es[e]);
        haze_integrator in;
        haze_integrator_init(&in, &vol, &opts);
        for (size_t i = 0; i < sizeof times / sizeof times[0]; ++i)
            for (size_t k = 0; k < sizeof xs / sizeof xs[0]; ++k) {
                haze_integrator at;
                haze_integrator_at(&in, times[i], &at);
                const haze_ray ray = {{xs[k], 7.5, -10.0}, {0.0, 0.0, 1.0}};
                haze_ray_result r;
                haze_integrator_ray(&at, &ray, 0.0, HUGE_VAL, 0.5, &r, NULL);
                const double tau = 16.0 * SIGMA * profile(xs[k] - SPEED * times[i]);
                assert_float_equal(r.optical_depth[0], tau, e == 0 ? 1e-9 : 2e-2 * tau + 1e-12);
            }
    }
    world_free(&w);
}

/* The rendered pixel is the time average of the moved box: 1 - alpha is the mean of the closed
 * form over the shutter, within the stratified time sampling's error (64 strata: at most 1/64 of
 * the transmittance's total variation over the shutter, 2 (1 - e^-3.2) / 64 = 0.03). */
static void render_is_the_time_average(void **state)
{
    (void)state;
    world w;
    world_make(&w, SPEED, 0.0, 1.0);
    haze_volume vol = fields_volume(w.box, HAZE_MODEL_ABSORPTION, SIGMA);
    vol.motion = w.motion;
    const haze_camera cam = camera_at_x(8.0);
    const haze_render_options o = blur_options(64, 0.0, 1.0);
    haze_image *img = render(&vol, &cam, &o);
    const float *a = haze_image_channel(img, "A");
    double worst = 0.0;
    for (int i = 0; i < 64; ++i) {
        const double expected = 1.0 - mean_transmittance(i - 23.5);
        const double d = fabs((double)a[3 * 64 + i] - expected);
        worst = d > worst ? d : worst;
    }
    assert_true(worst < 0.03);
    haze_image_destroy(img);
    world_free(&w);
}

/* Pixels with any opacity in a row: the blur's extent. */
static int covered(const haze_image *img)
{
    const float *a = haze_image_channel(img, "A");
    int n = 0;
    for (int i = 0; i < img->width; ++i)
        n += a[3 * img->width + i] > 1e-6f;
    return n;
}

/* The blur widens the box by |v| x shutter: 20 world units, 20 pixels. The box's field reaches
 * pixel centers -0.5 .. 15.5 (17); moved by up to 20 it reaches 35.5 (37). Pixels beyond the
 * box's own reach (and its 8^3 blocks, to 24) are seen only if the empty-space skipping grew its
 * bounds by the displacement. */
static void extent_is_speed_times_shutter(void **state)
{
    (void)state;
    world w;
    world_make(&w, SPEED, 0.0, 1.0);
    haze_volume vol = fields_volume(w.box, HAZE_MODEL_ABSORPTION, SIGMA);
    const haze_camera cam = camera_at_x(8.0);
    const haze_estimator es[3] = {HAZE_ESTIMATOR_EXACT, HAZE_ESTIMATOR_MARCH, HAZE_ESTIMATOR_RATIO};
    for (int e = 0; e < 3; ++e) {
        haze_render_options o = blur_options(64, 0.0, 1.0);
        o.integrate.estimator = es[e];
        vol.motion = NULL;
        haze_image *still = render(&vol, &cam, &o);
        vol.motion = w.motion;
        haze_image *blurred = render(&vol, &cam, &o);
        assert_int_equal(covered(still), 17);
        assert_int_equal(covered(blurred) - covered(still), (int)SPEED);
        haze_image_destroy(still);
        haze_image_destroy(blurred);
    }
    world_free(&w);
}

/* A velocity of zero (stored as voxels, not only as the background), or a closed shutter: the
 * unblurred image, bit for bit. */
static double zero_field(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    (void)ctx, (void)i, (void)j, (void)k;
    return 0.0;
}

static void still_motion_is_bit_identical(void **state)
{
    (void)state;
    const int32_t lo[3] = {-8, -8, -8}, hi[3] = {31, 31, 31};
    haze_tree *zero[3];
    for (int c = 0; c < 3; ++c)
        zero[c] = fields_leaf_tree(lo, hi, zero_field, NULL, NULL, false);
    assert_true(zero[0]->leaf_count > 0);
    world w;
    world_make(&w, SPEED, 0.0, 0.0); /* closed: [0, 0] */
    assert_false(haze_motion_moves(w.motion));
    const haze_tree *const grids[3] = {w.box, NULL, NULL};
    haze_motion *still = NULL;
    assert_int_equal(
        haze_motion_create((const haze_tree *const *)zero, NULL, -0.5, 0.5, grids, &still, NULL),
        HAZE_OK);
    assert_false(haze_motion_moves(still));
    haze_volume vol = fields_volume(w.box, HAZE_MODEL_ABSORPTION, SIGMA);
    const haze_camera cam = camera_at_x(8.0);
    const haze_render_options plain = blur_options(4, 0.0, 0.0);
    haze_image *ref = render(&vol, &cam, &plain);
    const haze_motion *ms[2] = {w.motion, still};
    for (int m = 0; m < 2; ++m) {
        vol.motion = ms[m];
        const haze_render_options o =
            m == 0 ? blur_options(4, 0.0, 0.0) : blur_options(4, -0.5, 0.5);
        haze_image *img = render(&vol, &cam, &o);
        for (int c = 0; c < 5; ++c)
            assert_memory_equal(img->channels[c], ref->channels[c], sizeof(float) * 64u * 8u);
        haze_image_destroy(img);
    }
    haze_image_destroy(ref);
    haze_motion_destroy(still);
    for (int c = 0; c < 3; ++c)
        haze_tree_destroy(zero[c]);
    world_free(&w);
}

/* Camera motion blur: the eye moves 8 units along x over the shutter [0, 1] s (the box does not
 * move: the volume has no motion). */
static bool moving_camera(const void *ctx, double time_s, haze_camera *out)
{
    (void)ctx;
    *out = camera_at_x(4.0 + 8.0 * time_s);
    return true;
}

/* A static box seen by a moving camera equals the average of still renders at the shutter's times
 * (the 32 strata's midpoints): each blurred ray's time is jittered in its stratum, so a pixel
 * differs by at most 1/32 of its alpha's total variation over the shutter (the box's edge crosses
 * a pixel at most twice: 2 (1 - e^-3.2) / 32 = 0.06); the mean difference is far smaller. */
static void camera_blur_is_the_average_of_stills(void **state)
{
    (void)state;
    world w;
    world_make(&w, 0.0, 0.0, 1.0);
    haze_volume vol = fields_volume(w.box, HAZE_MODEL_ABSORPTION, SIGMA);
    const haze_camera cam = camera_at_x(4.0);
    const int n = 32;
    haze_render_options o = blur_options(n, 0.0, 1.0);
    o.camera_at = moving_camera;
    haze_image *blurred = render(&vol, &cam, &o);
    double mean[64 * 8] = {0};
    for (int k = 0; k < n; ++k) {
        const haze_camera still = camera_at_x(4.0 + 8.0 * (k + 0.5) / n);
        const haze_render_options so = blur_options(1, 0.0, 0.0);
        haze_image *img = render(&vol, &still, &so);
        const float *a = haze_image_channel(img, "A");
        for (int i = 0; i < 64 * 8; ++i)
            mean[i] += (double)a[i] / n;
        haze_image_destroy(img);
    }
    const float *a = haze_image_channel(blurred, "A");
    double worst = 0.0, sum = 0.0, moved = 0.0;
    const haze_camera first = camera_at_x(4.0);
    const haze_render_options so = blur_options(1, 0.0, 0.0);
    haze_image *start = render(&vol, &first, &so);
    const float *a0 = haze_image_channel(start, "A");
    for (int i = 0; i < 64 * 8; ++i) {
        const double d = fabs((double)a[i] - mean[i]);
        worst = d > worst ? d : worst;
        sum += d;
        moved += fabs((double)a0[i] - mean[i]);
    }
    assert_true(worst < 0.06);
    assert_true(sum / (64 * 8) < 0.005);
    assert_true(moved / (64 * 8) > 0.05); /* the blur is there: a still camera is far off */
    haze_image_destroy(start);
    haze_image_destroy(blurred);
    world_free(&w);
}

/* Bad velocity and shutters: an error naming the problem, no motion. */
static void bad_motion_is_refused(void **state)
{
    (void)state;
    world w;
    world_make(&w, SPEED, 0.0, 1.0);
    const haze_tree *const grids[3] = {w.box, NULL, NULL};
    const haze_tree *v[3] = {w.vel[0], w.vel[1], w.vel[2]};
    haze_motion *m = (haze_motion *)1;
    haze_error err = {0};
    assert_int_equal(haze_motion_create(v, NULL, 0.5, 0.25, grids, &m, &err), HAZE_ERR_INVALID_ARG);
    assert_null(m);
    assert_non_null(strstr(err.message, "open before it closes"));
    /* A NaN voxel in a component. */
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {7, 7, 7};
    haze_tree *nan_tree = fields_leaf_tree(lo, hi, zero_field, NULL, NULL, false);
    nan_tree->leaves[0].values[5] = NAN;
    haze_tree *others[2] = {fields_leaf_tree(lo, hi, zero_field, NULL, NULL, false),
                            fields_leaf_tree(lo, hi, zero_field, NULL, NULL, false)};
    const haze_tree *bad[3] = {others[0], nan_tree, others[1]};
    assert_int_equal(haze_motion_create(bad, NULL, 0.0, 1.0, grids, &m, &err),
                     HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "not finite"));
    /* Components on different transforms. */
    const double scaled[4][4] = {{2, 0, 0, 0}, {0, 2, 0, 0}, {0, 0, 2, 0}, {0, 0, 0, 1}};
    assert_int_equal(haze_tree_place(others[0], scaled, NULL), HAZE_OK);
    const haze_tree *skew[3] = {w.vel[0], others[0], w.vel[2]};
    assert_int_equal(haze_motion_create(skew, NULL, 0.0, 1.0, grids, &m, &err),
                     HAZE_ERR_INVALID_ARG);
    /* A render's shutter wider than its motion's. */
    haze_volume vol = fields_volume(w.box, HAZE_MODEL_ABSORPTION, SIGMA);
    vol.motion = w.motion;
    const haze_camera cam = camera_at_x(8.0);
    const haze_render_options o = blur_options(1, 0.0, 2.0);
    haze_image *img = NULL;
    const char *names[5] = {"R", "G", "B", "A", "Z"};
    assert_int_equal(haze_image_create(64, 8, 5, names, &img, NULL), HAZE_OK);
    assert_int_equal(haze_render(&vol, &cam, &o, NULL, img, NULL, NULL, NULL, &err),
                     HAZE_ERR_INVALID_ARG);
    haze_image_destroy(img);
    haze_tree_destroy(nan_tree);
    haze_tree_destroy(others[0]);
    haze_tree_destroy(others[1]);
    world_free(&w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(uniform_velocity_moves_the_box),
        cmocka_unit_test(render_is_the_time_average),
        cmocka_unit_test(extent_is_speed_times_shutter),
        cmocka_unit_test(still_motion_is_bit_identical),
        cmocka_unit_test(camera_blur_is_the_average_of_stills),
        cmocka_unit_test(bad_motion_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
