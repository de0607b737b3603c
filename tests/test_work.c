/* What haze will not compute or store silently. The work estimate against the counters of real
 * renders (it bounds them, within a small factor where the bound is tight); haze render refusing
 * work and memory beyond its limits before anything is allocated or written; and pixel values
 * float or half cannot hold, named. argv[1] is the haze binary, argv[2] the generated volumes. */
#define _DEFAULT_SOURCE
#include "support/scratch.h"
#include "support/unit.h"

#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "haze/exr.h"
#include "haze/render.h"
#include "haze/work_estimate.h"
#include "support/fields.h"

static const char *g_haze;
static const char *g_volumes;

/* An n^3 box of density 1 seen along -z by an orthographic camera filling the frame with it. */
typedef struct box_view {
    haze_tree *tree;
    haze_camera cam;
} box_view;

static box_view box_view_make(int n, int pixels)
{
    box_view v;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {n, n, n};
    v.tree = fields_box_tree(lo, hi, 1.0f, 0, NULL);
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
    d.eye[0] = d.lookat[0] = d.eye[1] = d.lookat[1] = 0.5 * (n - 1);
    d.eye[2] = 3.0 * n;
    d.lookat[2] = 0.0;
    d.ortho_width = 0.8 * n;
    d.width = d.height = pixels;
    assert_int_equal(haze_camera_init(&v.cam, &d, NULL), HAZE_OK);
    return v;
}

static haze_counters render(const haze_volume *vol, const haze_camera *cam,
                            const haze_render_options *ro)
{
    const char *names[] = {"R", "G", "B", "A", "Z"};
    haze_image *img = NULL;
    assert_int_equal(haze_image_create(cam->width, cam->height, 5, names, &img, NULL), HAZE_OK);
    haze_counters c;
    assert_int_equal(haze_render(vol, cam, ro, NULL, img, &c, NULL, NULL, NULL), HAZE_OK);
    haze_image_destroy(img);
    return c;
}

/* A march straight through the box takes n / step samples per ray; the estimate takes the box's
 * diagonal (sqrt 3 times longer): it bounds the count and stays within a factor of 2 of it. */
static void estimate_bounds_primary_samples(void **state)
{
    (void)state;
    box_view v = box_view_make(32, 16);
    haze_volume vol = fields_volume(v.tree, HAZE_MODEL_ABSORPTION, 0.01);
    haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    ro.integrate.t_min = 0.0;
    const double steps[] = {0.5, 0.1, 2.0};
    for (int i = 0; i < 3; ++i) {
        ro.integrate.step_voxels = steps[i];
        haze_work_estimate e;
        haze_work_estimate_compute(&vol, &v.cam, &ro, &e);
        const haze_counters c = render(&vol, &v.cam, &ro);
        assert_true(e.primary_rays == 16.0 * 16.0 && (double)c.rays == e.primary_rays);
        if (!((double)c.samples <= e.primary_samples && e.primary_samples <= 2.0 * c.samples))
            fail_msg("step %g: %llu samples, estimated %g", steps[i], (unsigned long long)c.samples,
                     e.primary_samples);
        assert_true(e.shadow_samples == 0.0 && e.work == e.primary_samples);
        assert_true(e.image_bytes >= 16.0 * 16.0 * 5.0 * 4.0);
        assert_true(e.grid_bytes == (double)haze_tree_memory_bytes(v.tree));
    }
    haze_tree_destroy(v.tree);
}

/* A lit box: marched shadows cost a shadow ray per lit sample, cached ones one per cache voxel;
 * both estimates bound the renders' shadow counters. */
static void estimate_bounds_shadow_work(void **state)
{
    (void)state;
    box_view v = box_view_make(32, 12);
    haze_volume vol = fields_volume(v.tree, HAZE_MODEL_SINGLE_SCATTER, 0.01);
    haze_light light = {.type = HAZE_LIGHT_POINT, .position = {16, 80, 16}, .color = {1, 1, 1}};
    vol.lights = &light;
    vol.light_count = 1;
    haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    ro.integrate.t_min = 0.0;
    for (int cached = 0; cached <= 1; ++cached) {
        ro.shadows = cached ? HAZE_SHADOWS_CACHED : HAZE_SHADOWS_MARCHED;
        haze_work_estimate e;
        haze_work_estimate_compute(&vol, &v.cam, &ro, &e);
        const haze_counters c = render(&vol, &v.cam, &ro);
        if (!((double)c.shadow_rays <= e.shadow_rays &&
              (double)c.shadow_samples <= e.shadow_samples))
            fail_msg("cached %d: %llu shadow rays, %llu samples; estimated %g, %g", cached,
                     (unsigned long long)c.shadow_rays, (unsigned long long)c.shadow_samples,
                     e.shadow_rays, e.shadow_samples);
        assert_true(e.shadow_rays <= 4.0 * (double)c.shadow_rays);
        assert_true(cached ? e.cache_voxels > 0.0 && e.cache_bytes > 0.0 : e.cache_voxels == 0.0);
        assert_true(e.work == e.primary_samples + e.shadow_samples);
    }
    /* Limits: the check passes at the estimate, and fails one below with the flag named. */
    haze_work_estimate e;
    haze_work_estimate_compute(&vol, &v.cam, &ro, &e);
    haze_error err = {0};
    assert_int_equal(haze_work_estimate_check(&e, e.work, e.memory_bytes, &err), HAZE_OK);
    assert_int_equal(haze_work_estimate_check(&e, e.work - 1.0, 0.0, &err), HAZE_ERR_LIMIT);
    assert_non_null(strstr(err.message, "raise --max-work"));
    assert_int_equal(haze_work_estimate_check(&e, 0.0, e.memory_bytes - 1.0, &err), HAZE_ERR_LIMIT);
    assert_non_null(strstr(err.message, "raise --max-memory"));
    assert_true(haze_work_default_max_memory() > 1e8 && haze_work_default_max_work() >= 1e11);
    haze_tree_destroy(v.tree);
}

/* Runs haze with args in s->dir; stderr into s->err; returns the exit code. */
static int run(scratch *s, const char *const *args)
{
    char err_path[600];
    snprintf(err_path, sizeof err_path, "%s/stderr.txt", s->dir);
    const pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        const int fe = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
        if (fe < 0 || chdir(s->dir) != 0)
            _exit(127);
        dup2(fe, 2);
        const char *argv[32] = {g_haze};
        for (int i = 0; i < 30 && args[i]; ++i)
            argv[i + 1] = args[i];
        execv(g_haze, (char *const *)argv);
        _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    FILE *f = fopen(err_path, "rb");
    assert_non_null(f);
    const size_t n = fread(s->err, 1, sizeof s->err - 1, f);
    s->err[n] = '\0';
    fclose(f);
    unlink(err_path);
    assert_true(WIFEXITED(status));
    return WEXITSTATUS(status);
}

/* Beyond --max-work or --max-memory: exit 1, one line with the estimate and the flag, no file. */
static void render_refuses_beyond_its_limits(void **state)
{
    scratch *s = *state;
    char vdb[512];
    snprintf(vdb, sizeof vdb, "%s/cloud.vdb", g_volumes);
    const char *work[] = {"render", vdb,          "-o",   "a.exr",   "--res",
                          "32x32",  "--max-work", "1000", "--quiet", NULL};
    assert_int_equal(run(s, work), 1);
    if (strstr(s->err, "more than --max-work 1000") == NULL ||
        strstr(s->err, "raise --max-work") == NULL || strchr(s->err, '\n') != strrchr(s->err, '\n'))
        fail_msg("stderr '%s'", s->err);
    /* 16384^2 pixels: 10 GB of image, refused before it is allocated. */
    const char *memory[] = {"render",       vdb,  "-o",      "a.exr", "--res", "16384x16384",
                            "--max-memory", "1G", "--quiet", NULL};
    assert_int_equal(run(s, memory), 1);
    if (strstr(s->err, "more than --max-memory 1.07 GB") == NULL)
        fail_msg("stderr '%s'", s->err);
    assert_int_equal(access(scratch_at(s, "a.exr"), F_OK), -1);
    scratch_entries_without_temporaries(s->dir);
    /* Bad limit values are usage errors. */
    const char *bad[] = {"render", vdb, "-o", "a.exr", "--max-memory", "8X", NULL};
    assert_int_equal(run(s, bad), 2);
    assert_non_null(strstr(s->err, "--max-memory '8X': expected a number of bytes"));
    /* Within the limits (the defaults), the estimate is in --stats. */
    const char *ok[] = {"render", vdb, "-o", "a.exr", "--res", "24x16", "--stats", "--quiet", NULL};
    assert_int_equal(run(s, ok), 0);
    if (strstr(s->err, "\"work_estimate\":{\"primary_rays\":384,") == NULL)
        fail_msg("stderr '%s'", s->err);
}

/* Writes a scene emitting `emission` (red) per unit of fire.vdb's temperature into the scratch. */
static const char *emission_scene(scratch *s, const char *emission)
{
    const char *path = scratch_at(s, "emit.json");
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f,
            "{\"volume\": {\"file\": \"%s/fire.vdb\", \"emission_grid\": \"temperature\"},\n"
            " \"material\": {\"model\": \"emission_absorption\", \"emission\": [%s, 1, 1],\n"
            "              \"emission_scale\": %s}}\n",
            g_volumes, emission, emission);
    fclose(f);
    return path;
}

/* Radiance beyond float (1e30 x 1e30 per unit temperature) is an error naming a pixel, with no
 * file written, never the black it once was; beyond half's 65504 with --half, a warning naming
 * the file and how many values were clamped. */
static void values_that_cannot_be_stored_are_named(void **state)
{
    scratch *s = *state;
    const char *over[] = {
        "render", emission_scene(s, "1e30"), "-o", "a.exr", "--res", "32x18", "--quiet", NULL};
    assert_int_equal(run(s, over), 1);
    if (strstr(s->err, "haze: render: ") != s->err || strstr(s->err, "not finite") == NULL ||
        strstr(s->err, "is inf)") == NULL || strchr(s->err, '\n') != strrchr(s->err, '\n'))
        fail_msg("stderr '%s'", s->err);
    assert_int_equal(access(scratch_at(s, "a.exr"), F_OK), -1);
    const char *half[] = {
        "render", emission_scene(s, "1e3"), "-o", "h.exr", "--res", "32x18", "--half", "--quiet",
        NULL};
    assert_int_equal(run(s, half), 0);
    if (strstr(s->err, "haze: warning: h.exr: ") != s->err ||
        strstr(s->err, "above 65504, the largest half") == NULL)
        fail_msg("stderr '%s'", s->err);
    haze_image *img = NULL;
    assert_int_equal(haze_exr_read(scratch_at(s, "h.exr"), &img, NULL), HAZE_OK);
    float top = 0.0f;
    for (int i = 0; i < img->width * img->height; ++i)
        top = fmaxf(top, haze_image_channel(img, "R")[i]);
    assert_true(top == 65504.0f); /* clamped, as the warning says */
    haze_image_destroy(img);
    const char *full[] = {
        "render", emission_scene(s, "1e3"), "-o", "f.exr", "--res", "32x18", "--quiet", NULL};
    assert_int_equal(run(s, full), 0);
    assert_string_equal(s->err, ""); /* float holds them: nothing to say */
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_work HAZE VOLUME_DIR\n");
        return 2;
    }
    g_haze = argv[1];
    g_volumes = argv[2];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(estimate_bounds_primary_samples),
        cmocka_unit_test(estimate_bounds_shadow_work),
        cmocka_unit_test_setup_teardown(render_refuses_beyond_its_limits, scratch_setup,
                                        scratch_teardown),
        cmocka_unit_test_setup_teardown(values_that_cannot_be_stored_are_named, scratch_setup,
                                        scratch_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
