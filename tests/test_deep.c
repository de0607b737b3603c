/* Deep output: a uniform box's deep samples flatten to the flat render, are sorted, disjoint and
 * within the opacity step; a holdout inside the box matches the closed form (our own merge and
 * oiiotool's --deepholdout; --deepmerge's known misordering is predicted exactly); a smooth
 * field's holdout error stays within the stated bound; the deep EXR reads back sample for
 * sample. */
#include "support/fields.h"
#include "support/scratch.h"
#include "support/unit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/aov.h"
#include "haze/deep.h"
#include "haze/exr.h"
#include "haze/exr_deep.h"
#include "haze/render.h"

#define N 64 /* box voxels per side: [0, N)^3, trilinear ramps one voxel wide at the faces */
#define SIGMA 0.05
#define EYE_Z 200.0
#define RES 12

static const float emission[3] = {0.8f, 0.5f, 0.2f};
#define EM(c) ((double)emission[c])

/* The box as level-1 tiles (constant inside), world = index. */
static haze_tree *box(void)
{
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {N, N, N};
    return fields_box_tree(lo, hi, 1.0f, 1, NULL);
}

/* An orthographic camera down -z over the box's interior: each ray enters the density at depth
 * EYE_Z - N (the top face's ramp spans one voxel). */
static haze_camera camera(void)
{
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
    d.eye[0] = d.lookat[0] = 31.5;
    d.eye[1] = d.lookat[1] = 31.5;
    d.eye[2] = EYE_Z;
    d.lookat[2] = 0.0;
    d.ortho_width = 40.0;
    d.width = d.height = RES;
    haze_camera cam;
    assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
    return cam;
}

/* Optical depth from the eye to camera depth D inside the box's interior: the ramp holds half a
 * voxel of density, then every voxel one. */
static double tau_at(double D)
{
    return SIGMA * (D - (EYE_Z - N) - 0.5);
}

static haze_volume volume(const haze_tree *t)
{
    haze_volume v = fields_volume(t, HAZE_MODEL_EMISSION_ABSORPTION, SIGMA);
    memcpy(v.material.emission, emission, sizeof emission);
    return v;
}

static haze_image *flat_image(void)
{
    const char *names[] = {"R", "G", "B", "A", "Z"};
    haze_image *img = NULL;
    assert_int_equal(haze_image_create(RES, RES, 5, names, &img, NULL), HAZE_OK);
    return img;
}

/* Renders the box flat, and deep with the given step into *deep (NULL: flat only). */
static haze_image *render(const haze_volume *vol, haze_estimator e, double step,
                          haze_deep_image **deep)
{
    const haze_camera cam = camera();
    haze_image *img = flat_image();
    haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    ro.integrate.estimator = e;
    ro.integrate.t_min = 0.0;
    if (deep != NULL) {
        assert_int_equal(haze_deep_image_create(RES, RES, deep, NULL), HAZE_OK);
        ro.deep = *deep;
        ro.deep_alpha_step = step;
    }
    assert_int_equal(haze_render(vol, &cam, &ro, NULL, img, NULL, NULL, NULL, NULL), HAZE_OK);
    return img;
}

/* What compositing a pixel's samples in front of depth D gives, a sample that straddles D cut
 * as OpenEXR's deep merging cuts it (uniform inside: alpha 1 - (1 - a)^x for the fraction x). */
static void holdout(const haze_deep_sample *s, uint32_t n, double D, double out[4])
{
    double T = 1.0;
    out[0] = out[1] = out[2] = out[3] = 0.0;
    for (uint32_t k = 0; k < n && (double)s[k].z < D; ++k) {
        const double z = s[k].z, zb = s[k].z_back;
        double a = s[k].rgba[3], scale = 1.0;
        if (zb > D) {
            const double x = (D - z) / (zb - z);
            const double ax = a < 1.0 ? -expm1(x * log1p(-a)) : 1.0;
            scale = a > 0.0 ? ax / a : x;
            a = ax;
        }
        for (int c = 0; c < 3; ++c)
            out[c] += T * (double)s[k].rgba[c] * scale;
        out[3] += T * a;
        T *= 1.0 - a;
    }
}

static void deep_flattens_to_the_flat_render(void **state)
{
    (void)state;
    haze_tree *t = box();
    const haze_volume vol = volume(t);
    const haze_estimator es[] = {HAZE_ESTIMATOR_MARCH, HAZE_ESTIMATOR_EXACT,
                                 HAZE_ESTIMATOR_REFERENCE};
    const double steps[] = {0.02, 0.2, 1.0};
    for (int e = 0; e < 3; ++e)
        for (int k = 0; k < 3; ++k) {
            haze_image *flat = render(&vol, es[e], 0.0, NULL);
            haze_deep_image *deep = NULL;
            haze_image *with = render(&vol, es[e], steps[k], &deep);
            haze_image *flattened = flat_image();
            assert_int_equal(haze_deep_flatten(deep, flattened, NULL), HAZE_OK);
            const char *ch[] = {"R", "G", "B", "A"};
            for (int c = 0; c < 4; ++c)
                for (int i = 0; i < RES * RES; ++i) {
                    /* The deep ray is the flat ray: the beauty does not change. */
                    assert_true(haze_image_channel(with, ch[c])[i] ==
                                haze_image_channel(flat, ch[c])[i]);
                    assert_true(fabsf(haze_image_channel(flattened, ch[c])[i] -
                                      haze_image_channel(flat, ch[c])[i]) <= 1e-5f);
                }
            for (int i = 0; i < RES * RES; ++i) {
                const haze_deep_sample *s = deep->pixels[i];
                double T = 1.0;
                for (uint32_t j = 0; j < deep->counts[i]; ++j) {
                    assert_true(s[j].z <= s[j].z_back);
                    assert_true(j == 0 || s[j - 1].z_back <= s[j].z);
                    const double a = s[j].rgba[3];
                    assert_true(a >= 0.0 && a <= 1.0);
                    assert_true(T * a <= steps[k] + 1e-6); /* what it adds to the pixel */
                    T *= 1.0 - a;
                }
                /* The box's alpha 1 - e^-3.2 = 0.96 takes at least alpha / step samples. */
                assert_true(deep->counts[i] >= (uint32_t)floor(-expm1(-SIGMA * N) / steps[k]));
            }
            haze_image_destroy(flat);
            haze_image_destroy(with);
            haze_image_destroy(flattened);
            haze_deep_image_destroy(deep);
        }
    haze_tree_destroy(t);
}

/* Inside the uniform box a holdout at D composites to the closed form q (1 - e^-tau(D)) with
 * q = emission / absorption, whatever the step: the split of a uniform sample is exact. The
 * depths keep the cut sample off the faces' ramps (a sample holds up to -ln(1 - 0.5) / SIGMA =
 * 14 voxels at the coarsest step). */
static void holdout_in_a_uniform_box_is_the_closed_form(void **state)
{
    (void)state;
    haze_tree *t = box();
    const haze_volume vol = volume(t);
    const double steps[] = {0.02, 0.2, 0.5};
    const double depths[] = {EYE_Z - N + 20.3, EYE_Z - N / 2 + 0.71, EYE_Z - 20.2};
    for (int k = 0; k < 3; ++k) {
        haze_deep_image *deep = NULL;
        haze_image *flat = render(&vol, HAZE_ESTIMATOR_EXACT, steps[k], &deep);
        for (int d = 0; d < 3; ++d)
            for (int i = 0; i < RES * RES; ++i) {
                double out[4];
                holdout(deep->pixels[i], deep->counts[i], depths[d], out);
                const double a = -expm1(-tau_at(depths[d]));
                for (int c = 0; c < 3; ++c)
                    assert_true(fabs(out[c] - EM(c) * a) <= 2e-6);
                assert_true(fabs(out[3] - a) <= 2e-6);
            }
        haze_image_destroy(flat);
        haze_deep_image_destroy(deep);
    }
    haze_tree_destroy(t);
}

/* A field that varies inside a sample: the holdout's alpha error is at most the straddling
 * sample's alpha times the transmittance in front of it, which the step bounds. */
static double ramp_fn(const void *ctx, int32_t i, int32_t j, int32_t k)
{
    (void)ctx;
    (void)i;
    (void)j;
    return k >= 0 && k < N ? 0.05 + 2.0 * (double)k * k / (N * N) : 0.0;
}

static void holdout_error_stays_within_the_step(void **state)
{
    (void)state;
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {N - 1, N - 1, N - 1};
    haze_tree *t = fields_leaf_tree(lo, hi, ramp_fn, NULL, NULL, true);
    const haze_volume vol = volume(t);
    haze_integrator in;
    haze_integrate_options io = fields_options(HAZE_ESTIMATOR_EXACT);
    haze_integrator_init(&in, &vol, &io);
    const haze_ray ray = {{31.5, 31.5, EYE_Z}, {0.0, 0.0, -1.0}};
    const double steps[] = {0.05, 0.2, 0.5};
    for (int k = 0; k < 3; ++k) {
        double worst = 0.0;
        for (int d = 1; d < 200; ++d) {
            const double D = EYE_Z - N + (N + 1.0) * d / 200.0;
            haze_deep_samples list = {NULL, 0, 0, 0};
            haze_ray_result full, cut;
            haze_integrator_ray_deep(&in, &ray, 0.0, HUGE_VAL, 0.5, steps[k], &list, &full, NULL);
            haze_integrator_ray(&in, &ray, 0.0, D, 0.5, &cut, NULL); /* the volume cut at D */
            double out[4];
            holdout(list.items, (uint32_t)list.count, D, out);
            const double err = fabs(out[3] - (double)cut.alpha);
            assert_true(err <= steps[k] + 1e-6);
            for (int c = 0; c < 3; ++c)
                assert_true(fabs(out[c] - (double)cut.rgb[c]) <= steps[k] * EM(c) + 1e-6);
            worst = err > worst ? err : worst;
            free(list.items);
        }
        /* The bound is about merging: the coarser the step, the larger the error seen. */
        assert_true(worst > 1e-4 * steps[k]);
    }
    haze_tree_destroy(t);
}

static void deep_exr_reads_back_sample_for_sample(void **state)
{
    scratch *s = *state;
    haze_tree *t = box();
    const haze_volume vol = volume(t);
    haze_deep_image *deep = NULL;
    haze_image *flat = render(&vol, HAZE_ESTIMATOR_MARCH, 0.2, &deep);
    /* An empty row, as the background gives: written with the core's null sample, read without. */
    for (int x = 0; x < RES; ++x)
        assert_true(haze_deep_image_set(deep, x, 3, NULL, 0));
    /* Each compression deep parts allow (ZIP, the default, is written as ZIPS): the same samples
     * back, through the core's decode pipeline where compressed; and OpenImageIO reads each. */
    const haze_exr_compression cs[] = {HAZE_EXR_COMPRESSION_NONE, HAZE_EXR_COMPRESSION_RLE,
                                       HAZE_EXR_COMPRESSION_ZIPS, HAZE_EXR_COMPRESSION_ZIP};
    const char *path = scratch_at(s, "box.deep.exr");
    haze_deep_image *back = NULL;
    haze_error err;
    long size[4];
    for (int k = 0; k < 4; ++k) {
        haze_exr_options o = HAZE_EXR_OPTIONS_DEFAULT;
        o.compression = cs[k];
        assert_int_equal(haze_exr_write_deep(deep, path, &o, NULL), HAZE_OK);
        FILE *f = fopen(path, "rb");
        assert_non_null(f);
        fseek(f, 0, SEEK_END);
        size[k] = ftell(f);
        fclose(f);
        assert_int_equal(haze_exr_read_deep(path, &back, &err), HAZE_OK);
        assert_int_equal(back->width, RES);
        assert_int_equal(back->height, RES);
        for (int i = 0; i < RES * RES; ++i) {
            assert_int_equal(back->counts[i], deep->counts[i]);
            if (deep->counts[i] > 0)
                assert_memory_equal(back->pixels[i], deep->pixels[i],
                                    deep->counts[i] * sizeof(haze_deep_sample));
        }
        haze_deep_image_destroy(back);
        if (system("command -v oiiotool >/dev/null 2>&1") != 0)
            continue;
        char cmd[1024], out[512];
        snprintf(out, sizeof out, "%s", scratch_at(s, "flattened.exr"));
        snprintf(cmd, sizeof cmd, "oiiotool %s --flatten -d float -o %s", path, out);
        assert_int_equal(system(cmd), 0);
        haze_image *theirs = NULL, *ours = flat_image();
        assert_int_equal(haze_exr_read(out, &theirs, NULL), HAZE_OK);
        assert_int_equal(haze_deep_flatten(deep, ours, NULL), HAZE_OK);
        for (int i = 0; i < RES * RES; ++i)
            assert_true(fabsf(haze_image_channel(theirs, "R")[i] -
                              haze_image_channel(ours, "R")[i]) <= 1e-6f);
        haze_image_destroy(theirs);
        haze_image_destroy(ours);
    }
    print_message("deep file bytes: none %ld, rle %ld, zips %ld\n", size[0], size[1], size[2]);
    assert_true(size[2] < size[0] / 2 && size[1] < size[0]); /* the box compresses well */
    assert_true(size[3] == size[0]); /* the default stays uncompressed (docs/deep.md) */
    haze_exr_options piz = HAZE_EXR_OPTIONS_DEFAULT;
    piz.compression = HAZE_EXR_COMPRESSION_PIZ;
    assert_int_equal(haze_exr_write_deep(deep, path, &piz, &err), HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "none, rle or zips"));
    /* A flat file is not deep. */
    assert_int_equal(haze_exr_write(flat, scratch_at(s, "flat.exr"), NULL, NULL), HAZE_OK);
    assert_int_equal(haze_exr_read_deep(scratch_at(s, "flat.exr"), &back, &err) == HAZE_OK, 0);
    haze_deep_image_destroy(back);
    haze_deep_image_destroy(deep);
    haze_image_destroy(flat);
    haze_tree_destroy(t);
}

/* oiiotool's OP (--deepholdout or --deepmerge) of deep with an opaque black plane at depth D,
 * both written by our writer, flattened and read back. */
static haze_image *oiiotool_with_plane(scratch *s, const haze_deep_image *deep, double D,
                                       const char *op)
{
    char box_path[512], plane_path[512], out_path[512], cmd[2048];
    snprintf(box_path, sizeof box_path, "%s", scratch_at(s, "box.deep.exr"));
    snprintf(plane_path, sizeof plane_path, "%s", scratch_at(s, "plane.deep.exr"));
    snprintf(out_path, sizeof out_path, "%s", scratch_at(s, "flattened.exr"));
    assert_int_equal(haze_exr_write_deep(deep, box_path, NULL, NULL), HAZE_OK);
    haze_deep_image *plane = NULL;
    assert_int_equal(haze_deep_image_create(RES, RES, &plane, NULL), HAZE_OK);
    const haze_deep_sample wall = {(float)D, (float)D, {0.0f, 0.0f, 0.0f, 1.0f}};
    for (int y = 0; y < RES; ++y)
        for (int x = 0; x < RES; ++x)
            assert_true(haze_deep_image_set(plane, x, y, &wall, 1));
    assert_int_equal(haze_exr_write_deep(plane, plane_path, NULL, NULL), HAZE_OK);
    haze_deep_image_destroy(plane);
    snprintf(cmd, sizeof cmd, "oiiotool %s %s %s --flatten -d float -o %s", box_path, plane_path,
             op, out_path);
    assert_int_equal(system(cmd), 0);
    haze_image *flat = NULL;
    assert_int_equal(haze_exr_read(out_path, &flat, NULL), HAZE_OK);
    return flat;
}

/* OpenImageIO's deep holdout of the box by an opaque plane at D (written by our writer),
 * flattened: the closed form in front of D. (OpenImageIO 2.4's --deepmerge splits the box at D
 * too, but sorts the box's piece that starts at D before the plane that also starts there, so
 * its flattening lets that piece through; docs/deep.md.) */
static void oiiotool_holdout_is_the_closed_form(void **state)
{
    scratch *s = *state;
    if (system("command -v oiiotool >/dev/null 2>&1") != 0)
        skip();
    haze_tree *t = box();
    const haze_volume vol = volume(t);
    haze_deep_image *deep = NULL;
    haze_image *flat = render(&vol, HAZE_ESTIMATOR_EXACT, 0.2, &deep);
    const double depths[2] = {EYE_Z - N / 2 + 0.71, EYE_Z - 21.37};
    for (int d = 0; d < 2; ++d) {
        const double D = depths[d];
        haze_image *held = oiiotool_with_plane(s, deep, D, "--deepholdout");
        const double a = -expm1(-tau_at((double)(float)D));
        const char *ch[] = {"R", "G", "B"};
        for (int i = 0; i < RES * RES; ++i) {
            for (int c = 0; c < 3; ++c)
                assert_true(fabs((double)haze_image_channel(held, ch[c])[i] - EM(c) * a) <= 1e-5);
            assert_true(fabs((double)haze_image_channel(held, "A")[i] - a) <= 1e-5);
        }
        haze_image_destroy(held);
    }
    haze_deep_image_destroy(deep);
    haze_image_destroy(flat);
    haze_tree_destroy(t);
}

/* oiiotool --deepmerge of the box with an opaque black plane at D, flattened, as OpenImageIO 2.4
 * (Debian bookworm) computes it: its DeepData::sort breaks a tie in Z with the Z channel again
 * where it means ZBack, so the stable sort keeps the box's piece [D, ZBack] (split off and
 * inserted right after its front part) in front of the plane [D, D], and the flattening adds that
 * piece. This test predicts exactly that leak from the box's samples; once OpenImageIO sorts ties
 * by ZBack (fixed upstream: AcademySoftwareFoundation/OpenImageIO pull request 5241) the merge
 * gives the closed form instead and this test fails, saying so: then test the holdout through
 * --deepmerge as well. docs/deep.md. */
static void oiiotool_deepmerge_leaks_the_piece_behind_a_tie(void **state)
{
    scratch *s = *state;
    if (system("command -v oiiotool >/dev/null 2>&1") != 0)
        skip();
    haze_tree *t = box();
    const haze_volume vol = volume(t);
    haze_deep_image *deep = NULL;
    haze_image *flat = render(&vol, HAZE_ESTIMATOR_EXACT, 0.2, &deep);
    const double D = EYE_Z - N / 2 + 0.71;
    haze_image *merged = oiiotool_with_plane(s, deep, D, "--deepmerge");
    const double a = -expm1(-tau_at((double)(float)D));
    const char *ch[] = {"R", "G", "B"};
    double worst_bug = 0.0, least_leak = HUGE_VAL;
    for (int i = 0; i < RES * RES; ++i) {
        /* The sample that straddles D, its transmittance in front, and the piece behind D. */
        const haze_deep_sample *p = deep->pixels[i];
        double T = 1.0, leak[3] = {0, 0, 0};
        bool straddled = false;
        for (uint32_t k = 0; k < deep->counts[i] && (double)p[k].z < D; ++k) {
            const double z = p[k].z, zb = p[k].z_back, ak = p[k].rgba[3];
            if (zb > D) {
                const double xf = (D - z) / (zb - z), xb = (zb - D) / (zb - z);
                const double af = -expm1(xf * log1p(-ak)), ab = -expm1(xb * log1p(-ak));
                for (int c = 0; c < 3; ++c)
                    leak[c] = T * (1.0 - af) * (double)p[k].rgba[c] * ab / ak;
                straddled = true;
            }
            T *= 1.0 - ak;
        }
        assert_true(straddled);
        for (int c = 0; c < 3; ++c) {
            const double got = (double)haze_image_channel(merged, ch[c])[i];
            worst_bug = fmax(worst_bug, fabs(got - (EM(c) * a + leak[c])));
            least_leak = fmin(least_leak, fabs(got - EM(c) * a));
        }
        assert_true(fabs((double)haze_image_channel(merged, "A")[i] - 1.0) <= 1e-6);
    }
    print_message("oiiotool --deepmerge: within %.3g of the predicted leak, at least %.3g off the "
                  "closed form\n",
                  worst_bug, least_leak);
    if (worst_bug > 1e-5 && least_leak < 1e-5)
        fail_msg("oiiotool --deepmerge now gives the closed form: OpenImageIO sorts ties by ZBack; "
                 "test the holdout through --deepmerge and drop this test (docs/deep.md)");
    assert_true(worst_bug <= 1e-5);
    assert_true(least_leak > 1e-4);
    haze_image_destroy(merged);
    haze_deep_image_destroy(deep);
    haze_image_destroy(flat);
    haze_tree_destroy(t);
}

/* With AOV layers every sample carries them: flattening by each layer's rule (deep.h) gives the
 * flat layers within 1e-5 (radiance by "over", transmittance as a product, optical depth as a
 * sum, the depths from any sample), in memory and after a round trip through the EXR file, for
 * every deterministic estimator, a chromatic medium and two opacity steps. */
static void deep_aovs_flatten_to_the_flat_layers(void **state)
{
    scratch *sc = *state;
    haze_tree *t = box();
    haze_volume vol = volume(t);
    const float ab[3] = {1.0f, 0.6f, 0.3f};
    memcpy(vol.material.absorption, ab, sizeof ab);
    haze_aovs a = {0};
    assert_int_equal(
        haze_aovs_add_list(&a, "emission,transmittance,tau,depth_front,depth_back", NULL), HAZE_OK);
    char aov[HAZE_AOV_MAX_CHANNELS][40];
    const char *names[5 + HAZE_AOV_MAX_CHANNELS] = {"R", "G", "B", "A", "Z"};
    const int n = haze_aovs_channels(&a, aov);
    for (int c = 0; c < n; ++c)
        names[5 + c] = aov[c];
    const haze_estimator es[] = {HAZE_ESTIMATOR_MARCH, HAZE_ESTIMATOR_EXACT,
                                 HAZE_ESTIMATOR_REFERENCE};
    const double steps[] = {0.05, 0.2};
    const haze_camera cam = camera();
    for (int e = 0; e < 3; ++e)
        for (int k = 0; k < 2; ++k) {
            haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
            ro.integrate.estimator = es[e];
            ro.integrate.t_min = 0.0;
            ro.aovs = a;
            haze_image *flat = NULL, *with = NULL, *flattened = NULL, *again = NULL;
            assert_int_equal(haze_image_create(RES, RES, 5 + n, names, &flat, NULL), HAZE_OK);
            assert_int_equal(haze_image_create(RES, RES, 5 + n, names, &with, NULL), HAZE_OK);
            assert_int_equal(haze_image_create(RES, RES, 5 + n, names, &flattened, NULL), HAZE_OK);
            assert_int_equal(haze_image_create(RES, RES, 5 + n, names, &again, NULL), HAZE_OK);
            assert_int_equal(haze_render(&vol, &cam, &ro, NULL, flat, NULL, NULL, NULL, NULL),
                             HAZE_OK);
            haze_deep_image *deep = NULL, *back = NULL;
            assert_int_equal(haze_deep_image_create(RES, RES, &deep, NULL), HAZE_OK);
            assert_int_equal(haze_deep_image_add_aovs(deep, n, names + 5, NULL), HAZE_OK);
            ro.deep = deep;
            ro.deep_alpha_step = steps[k];
            assert_int_equal(haze_render(&vol, &cam, &ro, NULL, with, NULL, NULL, NULL, NULL),
                             HAZE_OK);
            assert_int_equal(haze_deep_flatten(deep, flattened, NULL), HAZE_OK);
            const char *path = scratch_at(sc, "aovs.deep.exr");
            assert_int_equal(haze_exr_write_deep(deep, path, NULL, NULL), HAZE_OK);
            assert_int_equal(haze_exr_read_deep(path, &back, NULL), HAZE_OK);
            assert_int_equal(back->aov_count, n);
            assert_int_equal(haze_deep_flatten(back, again, NULL), HAZE_OK);
            double worst = 0.0;
            for (int c = 0; c < 5 + n; ++c) {
                if (strcmp(names[c], "Z") == 0)
                    continue; /* flattening has no Z */
                const float *f = haze_image_channel(flat, names[c]);
                const float *w = haze_image_channel(with, names[c]);
                const float *g = haze_image_channel(flattened, names[c]);
                const float *h = haze_image_channel(again, names[c]);
                for (int i = 0; i < RES * RES; ++i) {
                    assert_true(w[i] == f[i]); /* deep output changes no flat layer */
                    assert_true(h[i] == g[i]); /* the file holds the samples' values exactly */
                    worst = fmax(worst, fabs((double)g[i] - (double)f[i]));
                }
            }
            print_message("%s, step %g: deep AOVs flatten to the flat layers within %.3g\n",
                          haze_estimator_name(es[e]), steps[k], worst);
            assert_true(worst <= 1e-5);
            haze_image_destroy(flat);
            haze_image_destroy(with);
            haze_image_destroy(flattened);
            haze_image_destroy(again);
            haze_deep_image_destroy(deep);
            haze_deep_image_destroy(back);
        }
    haze_tree_destroy(t);
}

int main(void)
{
#define SCRATCH(f) cmocka_unit_test_setup_teardown(f, scratch_setup, scratch_teardown)
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(deep_flattens_to_the_flat_render),
        cmocka_unit_test(holdout_in_a_uniform_box_is_the_closed_form),
        cmocka_unit_test(holdout_error_stays_within_the_step),
        SCRATCH(deep_exr_reads_back_sample_for_sample),
        SCRATCH(deep_aovs_flatten_to_the_flat_layers),
        SCRATCH(oiiotool_holdout_is_the_closed_form),
        SCRATCH(oiiotool_deepmerge_leaks_the_piece_behind_a_tie),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
