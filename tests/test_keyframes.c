/* Keyframes (haze/keyframes.h) and animated scenes (camera.keys, lights[i].keys): values at keys
 * are exact, the Catmull-Rom path is continuous with a continuous first derivative, a camera
 * path through 3 keys has no jump, and bad keys are one line each. */
#define _POSIX_C_SOURCE 200809L
#include "support/scratch.h"
#include "support/unit.h"

#include <stdio.h>
#include <string.h>

#include "haze/keyframes.h"
#include "haze/scene.h"

static haze_curve curve_of(const double *frames, const double *values, int n)
{
    haze_curve c = {0};
    for (int i = 0; i < n; ++i) {
        const double v[3] = {values[i], -values[i], 2 * values[i]};
        assert_true(haze_curve_add(&c, frames[i], v));
    }
    return c;
}

static double at(const haze_curve *c, haze_interpolation i, double frame)
{
    double v[3];
    haze_curve_eval(c, i, frame, v);
    assert_true(v[1] == -v[0] && v[2] == 2 * v[0]); /* components are independent */
    return v[0];
}

static void values_at_keys_are_exact(void **state)
{
    (void)state;
    const double frames[] = {1, 2.5, 7, 8, 20}, values[] = {0.3, -1.7, 4.1, 4.0, 1e-3};
    const haze_curve c = curve_of(frames, values, 5);
    for (int i = 0; i < 5; ++i) {
        assert_true(at(&c, HAZE_INTERPOLATION_CATMULL_ROM, frames[i]) == values[i]);
        assert_true(at(&c, HAZE_INTERPOLATION_LINEAR, frames[i]) == values[i]);
    }
    /* Before the first key and after the last: their values. */
    assert_true(at(&c, HAZE_INTERPOLATION_CATMULL_ROM, -100) == values[0]);
    assert_true(at(&c, HAZE_INTERPOLATION_CATMULL_ROM, 1e9) == values[4]);
    /* Linear: the chord. */
    assert_close(at(&c, HAZE_INTERPOLATION_LINEAR, 4.75), (-1.7 + 4.1) / 2, 1e-15);
}

static void catmull_rom_is_c1_and_keeps_lines(void **state)
{
    (void)state;
    const double frames[] = {0, 1, 4, 5, 9}, values[] = {2, 3, -1, 0.5, 6};
    const haze_curve c = curve_of(frames, values, 5);
    const haze_interpolation cr = HAZE_INTERPOLATION_CATMULL_ROM;
    const double h = 1e-6;
    for (int i = 1; i < 4; ++i) {
        const double f = frames[i];
        const double left = (at(&c, cr, f) - at(&c, cr, f - h)) / h;
        const double right = (at(&c, cr, f + h) - at(&c, cr, f)) / h;
        assert_close(left, right, 1e-4);
        /* the tangent at an interior key: the slope between its neighbours */
        assert_close(right, (values[i + 1] - values[i - 1]) / (frames[i + 1] - frames[i - 1]),
                     1e-4);
    }
    /* Keys on a line, unevenly spaced: the spline is that line. */
    const double lf[] = {0, 0.5, 3, 10}, lv[] = {1, 2, 7, 21};
    const haze_curve line = curve_of(lf, lv, 4);
    for (double f = 0; f <= 10; f += 0.37)
        assert_close(at(&line, cr, f), 1 + 2 * f, 1e-12);
}

static void bad_keys_are_refused(void **state)
{
    (void)state;
    haze_curve c = {0};
    const double v[3] = {0, 0, 0}, nan3[3] = {0, NAN, 0};
    assert_true(haze_curve_add(&c, 1, v));
    assert_false(haze_curve_add(&c, 1, v)); /* not after the last */
    assert_false(haze_curve_add(&c, 0.5, v));
    assert_false(haze_curve_add(&c, NAN, v));
    assert_false(haze_curve_add(&c, 2, nan3));
    for (int i = 2; i <= HAZE_CURVE_MAX_KEYS; ++i)
        assert_true(haze_curve_add(&c, i, v));
    assert_false(haze_curve_add(&c, 1000, v)); /* full */
    assert_int_equal(haze_interpolation_parse("linear"), HAZE_INTERPOLATION_LINEAR);
    assert_int_equal(haze_interpolation_parse("catmull_rom"), HAZE_INTERPOLATION_CATMULL_ROM);
    assert_int_equal(haze_interpolation_parse("cubic"), -1);
}

static const char *write_scene(scratch *s, const char *json)
{
    const char *path = scratch_at(s, "anim.json");
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(json, f);
    fclose(f);
    return path;
}

static const char *const orbit =
    "{\"volume\": {\"file\": \"x.vdb\"},"
    " \"camera\": {\"keys\": [{\"frame\": 1, \"eye\": [0, 0, 9], \"lookat\": [0, 0, 0]},"
    "                        {\"frame\": 5, \"eye\": [9, 0, 0]},"
    "                        {\"frame\": 9, \"eye\": [0, 0, -9], \"fov_deg\": 25}]},"
    " \"lights\": [{\"type\": \"directional\", \"direction\": [0, -1, 0], \"color\": [1, 0.5, "
    "0.25],"
    "              \"interpolation\": \"linear\","
    "              \"keys\": [{\"frame\": 1, \"intensity\": 2, \"direction\": [0, -1, 0]},"
    "                        {\"frame\": 9, \"intensity\": 4,"
    "                        \"direction\": [1, 0, 0]}]}]}";

static void a_camera_path_through_three_keys_is_continuous(void **state)
{
    scratch *s = *state;
    static haze_scene scene;
    haze_error err = {0};
    assert_int_equal(haze_scene_load(write_scene(s, orbit), &scene, &err), HAZE_OK);
    /* Without a frame: as at the first keys. */
    assert_true(scene.camera.eye[2] == 9 && scene.camera.eye[0] == 0);
    assert_true(scene.lights[0].color[0] == 2 && scene.lights[0].color[2] == 0.5);
    const double keys[3][3] = {{0, 0, 9}, {9, 0, 0}, {0, 0, -9}};
    for (int k = 0; k < 3; ++k) {
        haze_scene_at_frame(&scene, 1 + 4 * k);
        for (int a = 0; a < 3; ++a)
            assert_true(scene.camera.eye[a] == keys[k][a]);
    }
    assert_true(scene.camera.fov_y_deg == 25);
    assert_true(scene.lights[0].color[0] == 4 && scene.lights[0].color[1] == 2);
    assert_true(scene.lights[0].direction[0] == 1 && scene.lights[0].direction[1] == 0);
    /* Sampled every 1/100 frame, no step is larger than the path's speed allows. */
    double prev[3];
    haze_scene_at_frame(&scene, 1);
    memcpy(prev, scene.camera.eye, sizeof prev);
    double largest = 0;
    for (int i = 1; i <= 800; ++i) {
        haze_scene_at_frame(&scene, 1 + i / 100.0);
        double d2 = 0;
        for (int a = 0; a < 3; ++a)
            d2 += (scene.camera.eye[a] - prev[a]) * (scene.camera.eye[a] - prev[a]);
        largest = sqrt(d2) > largest ? sqrt(d2) : largest;
        memcpy(prev, scene.camera.eye, sizeof prev);
    }
    assert_true(largest < 0.05); /* about 9 * sqrt(2) / 4 per frame at most: 0.04 per step */
    /* Half way, the linear light: intensity 3, direction normalized. */
    haze_scene_at_frame(&scene, 5);
    assert_close(scene.lights[0].color[0], 3.0, 1e-12);
    const double *d = scene.lights[0].direction;
    assert_close(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], 1.0, 1e-12);
    assert_close(d[0], sqrt(0.5), 1e-12);
}

static void expect_bad_scene(scratch *s, const char *camera, const char *needle)
{
    char json[1024];
    snprintf(json, sizeof json, "{\"volume\": {\"file\": \"x.vdb\"}, \"camera\": %s}", camera);
    static haze_scene scene;
    haze_error err = {0};
    assert_int_not_equal(haze_scene_load(write_scene(s, json), &scene, &err), HAZE_OK);
    if (strstr(err.message, needle) == NULL)
        fail_msg("%s: message '%s' lacks '%s'", camera, err.message, needle);
}

static void bad_scene_keys_are_one_line_each(void **state)
{
    scratch *s = *state;
    expect_bad_scene(
        s, "{\"keys\": [{\"frame\": 2, \"eye\": [0,0,1]}, {\"frame\": 2, \"eye\": [1,0,0]}]}",
        "camera.keys[1].frame: expected a frame after the previous eye key's (2)");
    expect_bad_scene(s, "{\"keys\": [{\"eye\": [0,0,1]}]}",
                     "camera.keys[0].frame: expected a frame");
    expect_bad_scene(s, "{\"keys\": [{\"frame\": 1, \"eyes\": [0,0,1]}]}", "eyes");
    expect_bad_scene(s, "{\"keys\": []}", "camera.keys: expected an array of keys");
    expect_bad_scene(s, "{\"keys\": [{\"frame\": 1, \"fov_deg\": 200}]}",
                     "camera.keys[0].fov_deg: expected degrees in (0, 180)");
    expect_bad_scene(s, "{\"keys\": [{\"frame\": 1, \"up\": [0,0,0]}]}",
                     "camera.keys[0].up: expected a non-zero array of 3 numbers");
    expect_bad_scene(s, "{\"interpolation\": \"cubic\"}", "camera.interpolation");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(values_at_keys_are_exact),
        cmocka_unit_test(catmull_rom_is_c1_and_keeps_lines),
        cmocka_unit_test(bad_keys_are_refused),
        cmocka_unit_test_setup_teardown(a_camera_path_through_three_keys_is_continuous,
                                        scratch_setup, scratch_teardown),
        cmocka_unit_test_setup_teardown(bad_scene_keys_are_one_line_each, scratch_setup,
                                        scratch_teardown),
    };
    return cmocka_run_group_tests_name("keyframes", tests, NULL, NULL);
}
