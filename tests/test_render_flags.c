/* haze render's flags reach what they set (src/cli/render_flags.c): each flag is given to the
 * haze binary and read back from the EXR it writes, through the header attributes that say what
 * was rendered or through the pixels. */
#define _POSIX_C_SOURCE 200809L
#include "support/unit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "haze/exr.h"
#include "haze/image.h"

static const char *g_haze, *g_volumes;
static char g_dir[64];

/* Renders the generated fog sphere at 64x40 with extra flags into NAME.exr; its exit code. The
 * flags' meaning is under test, not the error budget's choice (suite error_budget): the knobs stay
 * as given (--quality fixed; a later --quality wins). */
static int render(const char *name, const char *flags)
{
    char cmd[1024];
    snprintf(
        cmd, sizeof cmd,
        "'%s' render '%s/fog_sphere.vdb' -o '%s/%s.exr' --res 64x40 --quiet --quality fixed %s",
        g_haze, g_volumes, g_dir, name, flags);
    const int status = system(cmd);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static void attr_of(const char *name, const char *attr, haze_attr *out)
{
    char path[128];
    snprintf(path, sizeof path, "%s/%s.exr", g_dir, name);
    haze_error err = {0};
    if (haze_exr_read_attr(path, attr, out, &err) != HAZE_OK)
        fail_msg("%s: %s", path, err.message);
}

static haze_image *image_of(const char *name)
{
    char path[128];
    snprintf(path, sizeof path, "%s/%s.exr", g_dir, name);
    haze_image *img = NULL;
    haze_error err = {0};
    if (haze_exr_read(path, &img, &err) != HAZE_OK)
        fail_msg("%s: %s", path, err.message);
    return img;
}

/* The largest |a - b| over the R channel of two renders. */
static double max_red_difference(const char *a, const char *b)
{
    haze_image *ia = image_of(a), *ib = image_of(b);
    const float *ra = haze_image_channel(ia, "R"), *rb = haze_image_channel(ib, "R");
    double worst = 0.0;
    for (int i = 0; i < ia->width * ia->height; ++i)
        worst = fmax(worst, fabs((double)ra[i] - (double)rb[i]));
    haze_image_destroy(ia);
    haze_image_destroy(ib);
    return worst;
}

/* Runs haze with ARGS (a shell fragment) in the scratch folder, stderr into err; its exit code. */
static int haze_in_dir(const char *args, char *err, size_t n)
{
    char cmd[1024], path[128];
    snprintf(path, sizeof path, "%s/stderr.txt", g_dir);
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' %s 2>'%s'", g_dir, g_haze, args, path);
    const int status = system(cmd);
    FILE *f = fopen(path, "r");
    const size_t got = f != NULL ? fread(err, 1, n - 1, f) : 0;
    err[got] = '\0';
    if (f != NULL)
        fclose(f);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/* The whole of a file, malloc'ed, its size in *size. */
static char *slurp(const char *name, long *size)
{
    char path[128];
    snprintf(path, sizeof path, "%s/%s", g_dir, name);
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        fail_msg("%s: cannot open", path);
    fseek(f, 0, SEEK_END);
    *size = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)*size + 1);
    assert_int_equal(fread(buf, 1, (size_t)*size, f), (size_t)*size);
    fclose(f);
    return buf;
}

static void same_bytes(const char *a, const char *b)
{
    long na = 0, nb = 0;
    char *ba = slurp(a, &na), *bb = slurp(b, &nb);
    assert_int_equal(na, nb);
    assert_memory_equal(ba, bb, (size_t)na);
    free(ba);
    free(bb);
}

/* getopt_long's syntax: "--flag=value" is "--flag value", "-oFILE" is "-o FILE", "--" ends the
 * flags (so an input may start with '-'), and every misuse is one line naming the flag, exit 2. */
static void flags_take_getopt_long_syntax(void **state)
{
    (void)state;
    char err[1024], args[512];
    snprintf(args, sizeof args,
             "render '%s/fog_sphere.vdb' -o spaced.exr --res 24x16 --quiet "
             "--spp 2 --seed 3",
             g_volumes);
    assert_int_equal(haze_in_dir(args, err, sizeof err), 0);
    snprintf(args, sizeof args,
             "render --res=24x16 --quiet -oequals.exr --spp=2 --seed=3 "
             "'%s/fog_sphere.vdb'",
             g_volumes);
    assert_int_equal(haze_in_dir(args, err, sizeof err), 0);
    same_bytes("spaced.exr", "equals.exr");
    snprintf(args, sizeof args, "cp '%s/fog_sphere.vdb' '%s/-dash.vdb'", g_volumes, g_dir);
    assert_int_equal(system(args), 0);
    assert_int_equal(haze_in_dir("render -o dashed.exr --res 24x16 --quiet --spp 2 --seed 3 "
                                 "-- -dash.vdb",
                                 err, sizeof err),
                     0);
    assert_true(max_red_difference("spaced", "dashed") == 0.0); /* the header names the input */
    /* Without "--", "-dash.vdb" is an unknown flag. */
    assert_int_equal(haze_in_dir("render -o x.exr -dash.vdb", err, sizeof err), 2);
    assert_non_null(strstr(err, "unknown option '-d'"));

    const char *const misuse[][2] = {
        {"render -- -dash.vdb -o x.exr", "more than one input given ('-o')"},
        {"render -dash.vdb", "unknown option"},
        {"render x.vdb -o", "haze render: -o needs a value"},
        {"render x.vdb -o x.exr --res", "haze render: --res needs a value"},
        {"render x.vdb -o x.exr --quiet=yes", "haze render: --quiet takes no value"},
        {"render x.vdb -o x.exr --qui", "unknown option '--qui' (did you mean --quiet?)"},
        {"render x.vdb -o x.exr --bogus=1", "unknown option '--bogus'"},
        {"render x.vdb -o x.exr --res=0x4", "--res '0x4': expected"},
        {"render x.vdb", "no output given: -o OUT.exr"},
        {"render -o x.exr", "no input given"},
        {"info x.vdb --grid", "haze info: --grid needs a grid name"},
        {"info x.vdb --json=1", "haze info: --json takes no value"},
        {"compare a.exr b.exr --scale", "haze compare: --scale needs a value"},
        {"compare a.exr b.exr --scale=-1", "haze compare: --scale '-1': expected a positive"},
    };
    for (size_t i = 0; i < sizeof misuse / sizeof misuse[0]; ++i) {
        const int code = haze_in_dir(misuse[i][0], err, sizeof err);
        const char *nl = strchr(err, '\n');
        if (code != 2 || strstr(err, misuse[i][1]) == NULL || nl == NULL || nl[1] != '\0')
            fail_msg("haze %s: exit %d, stderr '%s', wanted one line with '%s'", misuse[i][0], code,
                     err, misuse[i][1]);
    }
    char path[128];
    snprintf(path, sizeof path, "%s/x.exr", g_dir);
    assert_int_not_equal(access(path, F_OK), 0);
}

static void sampling_flags_reach_the_header(void **state)
{
    (void)state;
    assert_int_equal(render("sampling", "--spp 3 --seed 7 --step 0.7 --t-min 0.01 --z-alpha 0.4"),
                     0);
    haze_attr a;
    attr_of("sampling", "haze:sampling", &a);
    assert_string_equal(a.v.s, "spp=3 seed=7");
    attr_of("sampling", "haze:estimator", &a);
    assert_non_null(strstr(a.v.s, " step_voxels=0.7 "));
    assert_non_null(strstr(a.v.s, " t_min=0.01 "));
    attr_of("sampling", "haze:z", &a);
    assert_non_null(strstr(a.v.s, "alpha first reaches 0.4;"));
}

static void camera_flags_reach_the_camera(void **state)
{
    (void)state;
    assert_int_equal(render("camera", "--eye 0,0,-50 --lookat 0,0,0 --up 0,1,0 --fov 30"), 0);
    haze_attr a;
    attr_of("camera", "haze:fov_y_deg", &a);
    assert_float_equal(a.v.f, 30.0f, 1e-4f);
    /* Looking down +z from z = -50 with +y up: camera z is world z + 50 (OpenEXR's camera space,
     * +z forward), camera x is world -x; row-major m44f, the translation in the last row. */
    attr_of("camera", "worldToCamera", &a);
    assert_float_equal(a.v.m44[0], -1.0f, 1e-6f); /* right = forward x up = -x */
    assert_float_equal(a.v.m44[10], 1.0f, 1e-6f);
    assert_float_equal(a.v.m44[14], 50.0f, 1e-4f);

    /* A 36 mm film width at 64x40 is 22.5 mm high: 2 atan(11.25 / 50) vertically. */
    assert_int_equal(render("lens", "--focal 50 --aperture 36"), 0);
    attr_of("lens", "haze:fov_y_deg", &a);
    assert_float_equal(a.v.f, (float)(2.0 * atan(11.25 / 50.0) * 57.29577951308232), 1e-3f);

    assert_int_equal(render("ortho", "--ortho 10"), 0);
    attr_of("ortho", "haze:projection", &a);
    assert_string_equal(a.v.s, "orthographic");
    attr_of("ortho", "screenWindowWidth", &a);
    assert_float_equal(a.v.f, 10.0f, 1e-5f);
}

static void pixel_center_and_half_change_the_pixels(void **state)
{
    (void)state;
    /* exact has no jitter of its own: with every ray through the pixel center, 4 rays average to
     * the 1-ray image; jittered over the pixel, the silhouette's pixels change. The fixed
     * configuration: the budget would choose the lit look's shadows per spp. */
    assert_int_equal(render("one", "--estimator exact --quality fixed"), 0);
    assert_int_equal(render("centered", "--estimator exact --spp 4 --pixel-center --quality fixed"),
                     0);
    assert_int_equal(render("jittered", "--estimator exact --spp 4 --quality fixed"), 0);
    assert_true(max_red_difference("one", "centered") < 1e-6);
    assert_true(max_red_difference("one", "jittered") > 1e-3);

    /* Half floats round each value to 11 significant bits. */
    assert_int_equal(render("half", "--estimator exact --half --quality fixed"), 0);
    const double d = max_red_difference("one", "half");
    assert_true(d > 0.0);
    assert_true(d < 1e-3);
}

/* The channel sums of a render, and the largest alpha. */
static void sums_of(const char *name, double rgb[3], double *alpha_max)
{
    haze_image *img = image_of(name);
    const char *ch[3] = {"R", "G", "B"};
    *alpha_max = 0.0;
    for (int c = 0; c < 3; ++c) {
        rgb[c] = 0.0;
        for (int i = 0; i < img->width * img->height; ++i)
            rgb[c] += (double)haze_image_channel(img, ch[c])[i];
    }
    for (int i = 0; i < img->width * img->height; ++i)
        *alpha_max = fmax(*alpha_max, (double)haze_image_channel(img, "A")[i]);
    haze_image_destroy(img);
}

static double sigma_of(const char *name)
{
    haze_attr a;
    attr_of(name, "haze:material", &a);
    const char *p = strstr(a.v.s, "sigma=");
    if (p == NULL)
        fail_msg("%s: haze:material '%s'", name, a.v.s);
    return atof(p + 6);
}

/* vdb_render's options reach what they set, with vdb_render's meanings. */
static void vdb_render_flags_reach_the_render(void **state)
{
    (void)state;
    haze_attr a;
    /* --samples is --spp; --cutoff F ends rays at T = sqrt(F / 3). */
    assert_int_equal(render("samples", "--samples 3 --cutoff 0.03"), 0);
    attr_of("samples", "haze:sampling", &a);
    assert_string_equal(a.v.s, "spp=3 seed=0");
    attr_of("samples", "haze:estimator", &a);
    assert_non_null(strstr(a.v.s, " t_min=0.1 "));
    /* --fov-axis x: --fov across the 64-pixel width, so 2 atan(tan(30) * 40 / 64) vertically. */
    assert_int_equal(render("fovx", "--fov 60 --fov-axis x"), 0);
    attr_of("fovx", "haze:fov_y_deg", &a);
    assert_float_equal(
        a.v.f, (float)(2.0 * atan(tan(0.5235987755982988) * 40.0 / 64.0) * 57.29577951308232),
        1e-3f);
    /* --sigma-per-voxel: the old default look is 0.05 per voxel; --absorb + --scatter is the
     * per-voxel sigma_t, its largest channel (vdb_render's defaults fill the one not given). */
    assert_int_equal(render("old", "--model emission_absorption"), 0);
    assert_int_equal(render("spv", "--model emission_absorption --sigma-per-voxel 0.05"), 0);
    assert_int_equal(render("spv2", "--sigma-per-voxel 1.3 --exposure 0"), 0);
    assert_int_equal(render("coef", "--absorb 0.1,0.2,0.3 --scatter 1,1,1 --exposure 0"), 0);
    assert_int_equal(render("coef2", "--absorb 0.1,0.1,0.1 --exposure 0"), 0);
    assert_true(sigma_of("old") == sigma_of("spv"));
    assert_true(fabs(sigma_of("coef") / sigma_of("spv2") - 1.0) < 1e-5);
    assert_true(fabs(sigma_of("coef2") / sigma_of("old") - 32.0) < 1e-4); /* 1.6 / 0.05 */
    /* No scattering: nothing lights the medium, which still absorbs. */
    double rgb[3], amax = 0.0;
    assert_int_equal(render("black", "--scatter 0,0,0 --absorb 1,1,1 --exposure 0"), 0);
    sums_of("black", rgb, &amax);
    assert_true(rgb[0] == 0.0 && rgb[1] == 0.0 && rgb[2] == 0.0 && amax > 0.3);
    /* --light replaces the default key and sky: one red light, then a red and a green one. */
    assert_int_equal(render("red", "--light 0,1,1,1,0,0 --exposure 0"), 0);
    sums_of("red", rgb, &amax);
    assert_true(rgb[0] > 1.0 && rgb[1] == 0.0 && rgb[2] == 0.0);
    assert_int_equal(render("rg", "--light 0,1,1,1,0,0 --light 0,1,1,0,1,0 --exposure 0"), 0);
    double rg[3];
    sums_of("rg", rg, &amax);
    assert_true(fabs(rg[0] / rgb[0] - 1.0) < 1e-6 && fabs(rg[1] / rgb[0] - 1.0) < 1e-6);
    assert_true(rg[2] == 0.0);
    /* A light behind the sphere lights less of the side the camera sees than one in front. */
    assert_int_equal(render("behind", "--light 0,0,-1,1,0,0 --exposure 0 --eye 0,0,30"), 0);
    assert_int_equal(render("front", "--light 0,0,1,1,0,0 --exposure 0 --eye 0,0,30"), 0);
    double back[3], front[3];
    sums_of("behind", back, &amax);
    sums_of("front", front, &amax);
    assert_true(front[0] > 1.5 * back[0] && back[0] > 0.0);
    /* A point light and a spot aimed at the sphere light it; a spot aimed away does not. */
    assert_int_equal(render("point", "--point-light 0,40,0,0,0,1 --exposure 0"), 0);
    sums_of("point", rgb, &amax);
    assert_true(rgb[2] > 0.0 && rgb[0] == 0.0);
    assert_int_equal(render("spot", "--spot-light 0,40,0,0,-1,0 --exposure 0"), 0);
    assert_int_equal(render("away", "--spot-light 0,40,0,0,1,0 --exposure 0"), 0);
    sums_of("spot", rgb, &amax);
    assert_true(rgb[0] > 0.0);
    sums_of("away", rgb, &amax);
    assert_true(rgb[0] == 0.0);
}

/* vdb_render's -near, -far and -rotate. Clipping splits each ray's medium at a camera depth, so
 * with a deterministic estimator and absorption only, T(all) = T(up to D) * T(beyond D) in every
 * pixel; beyond the data, or before it, nothing is left. */
static void clipping_and_rotation_reach_the_camera(void **state)
{
    (void)state;
    const char *base = "--model absorption --estimator exact --quality fixed --t-min 0 --eye "
                       "0,0,100 --lookat 0,0,0 --exposure 0";
    char flags[512];
    snprintf(flags, sizeof flags, "%s", base);
    assert_int_equal(render("all", flags), 0);
    snprintf(flags, sizeof flags, "%s --far 95", base);
    assert_int_equal(render("front", flags), 0);
    snprintf(flags, sizeof flags, "%s --near 95", base);
    assert_int_equal(render("back", flags), 0);
    snprintf(flags, sizeof flags, "%s --near 200", base);
    assert_int_equal(render("beyond", flags), 0);
    haze_image *all = image_of("all"), *front = image_of("front"), *back = image_of("back"),
               *beyond = image_of("beyond");
    const float *a = haze_image_channel(all, "A"), *f = haze_image_channel(front, "A"),
                *b = haze_image_channel(back, "A"), *n = haze_image_channel(beyond, "A");
    double worst = 0.0, center_front = f[20 * 64 + 32], center_back = b[20 * 64 + 32];
    for (int i = 0; i < 64 * 40; ++i) {
        const double t = (1.0 - (double)f[i]) * (1.0 - (double)b[i]);
        worst = fmax(worst, fabs((1.0 - (double)a[i]) - t));
        assert_true(n[i] == 0.0f);
    }
    assert_true(worst < 1e-5);
    assert_true(center_front > 0.05 && center_back > 0.05); /* both halves hold medium */
    haze_image_destroy(all);
    haze_image_destroy(front);
    haze_image_destroy(back);
    haze_image_destroy(beyond);

    /* -rotate 90,0,90: about x, then z (OpenVDB's BaseCamera order), the view -Z turns to -x and
     * up +Y to +z, so the camera's right is +y (worldToCamera's columns: right, up, forward). */
    assert_int_equal(render("rotated", "--eye 100,0,0 --rotate 90,0,90 --quality fixed"), 0);
    haze_attr m;
    attr_of("rotated", "worldToCamera", &m);
    assert_float_equal(m.v.m44[2], -1.0f, 1e-6f); /* forward.x */
    assert_float_equal(m.v.m44[9], 1.0f, 1e-6f);  /* up.z */
    assert_float_equal(m.v.m44[4], 1.0f, 1e-6f);  /* right.y */
    char err[1024], args[512];
    snprintf(args, sizeof args, "render '%s/fog_sphere.vdb' -o c.exr --near 5 --far 4", g_volumes);
    assert_int_equal(haze_in_dir(args, err, sizeof err), 2);
    assert_non_null(strstr(err, "--far 4 must be beyond --near 5"));
}

/* Flags that set one thing two ways are refused, naming both. */
static void conflicting_flags_name_both(void **state)
{
    (void)state;
    const char *const pairs[][2] = {
        {"--fov 30", "--focal 50"},
        {"--ortho 4", "--fov 30"},
        {"--ortho 4", "--focal 50"},
        {"--ortho 4", "--aperture 36"},
        {"--spp 2", "--samples 2"},
        {"--sigma 1", "--sigma-per-voxel 1"},
        {"--sigma 1", "--absorb 1,1,1"},
        {"--sigma-per-voxel 1", "--scatter 1,1,1"},
        {"--t-min 0.1", "--cutoff 0.01"},
        {"--focal 50", "--fov-axis x"},
        {"--rotate 0,30,0", "--lookat 0,0,0"},
        {"--rotate 0,30,0", "--up 0,0,1"},
    };
    char err[1024], args[512];
    for (size_t i = 0; i < sizeof pairs / sizeof pairs[0]; ++i) {
        snprintf(args, sizeof args, "render '%s/fog_sphere.vdb' -o c.exr %s %s", g_volumes,
                 pairs[i][0], pairs[i][1]);
        const int code = haze_in_dir(args, err, sizeof err);
        char a[32], b[32];
        sscanf(pairs[i][0], "%31s", a);
        sscanf(pairs[i][1], "%31s", b);
        if (code != 2 || strstr(err, "conflict") == NULL ||
            (strstr(err, a) == NULL && strstr(pairs[i][0], " --") == NULL) ||
            strstr(err, b) == NULL)
            fail_msg("%s: exit %d, '%s'", args, code, err);
    }
}

static int remove_dir(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    return system(cmd) == 0 ? 0 : -1;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_render_flags HAZE VOLUME_DIR\n");
        return 2;
    }
    g_haze = argv[1];
    g_volumes = argv[2];
    snprintf(g_dir, sizeof g_dir, "/tmp/haze_flags_XXXXXX");
    if (mkdtemp(g_dir) == NULL)
        return 1;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(flags_take_getopt_long_syntax),
        cmocka_unit_test(sampling_flags_reach_the_header),
        cmocka_unit_test(camera_flags_reach_the_camera),
        cmocka_unit_test(pixel_center_and_half_change_the_pixels),
        cmocka_unit_test(vdb_render_flags_reach_the_render),
        cmocka_unit_test(clipping_and_rotation_reach_the_camera),
        cmocka_unit_test(conflicting_flags_name_both),
    };
    return cmocka_run_group_tests_name("render_flags", tests, NULL, remove_dir);
}
