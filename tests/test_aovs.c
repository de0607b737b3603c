/* AOV layers: emission plus the light layers add up to the beauty for every estimator and
 * compositing, with shadows marched, cached and through the light lattice; scatter is the sum of
 * the light layers; the beauty does not change when layers are asked; transmittance, optical
 * depth and the depths of the visible medium match a uniform box's closed forms. */
#include "support/fields.h"
#include "support/unit.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "haze/aov.h"
#include "haze/render.h"
#include "haze/surface_index.h"

#define N 32
#define RES 10

static haze_tree *box(void)
{
    const int32_t lo[3] = {0, 0, 0}, hi[3] = {N, N, N};
    return fields_box_tree(lo, hi, 1.0f, 1, NULL);
}

static haze_camera camera(haze_projection p)
{
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.projection = p;
    d.eye[0] = d.lookat[0] = 15.5;
    d.eye[1] = d.lookat[1] = 15.5;
    d.eye[2] = 100.0;
    d.lookat[2] = 0.0;
    d.ortho_width = 20.0;
    d.fov_y_deg = 12.0;
    d.width = d.height = RES;
    haze_camera cam;
    assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
    return cam;
}

static haze_image *image(const haze_aovs *a)
{
    static char aov[HAZE_AOV_MAX_CHANNELS][40];
    const char *names[5 + HAZE_AOV_MAX_CHANNELS] = {"R", "G", "B", "A", "Z"};
    const int n = haze_aovs_channels(a, aov);
    for (int c = 0; c < n; ++c)
        names[5 + c] = aov[c];
    haze_image *img = NULL;
    assert_int_equal(haze_image_create(RES, RES, 5 + n, names, &img, NULL), HAZE_OK);
    return img;
}

static double at(const haze_image *img, const char *name, int i)
{
    const float *c = haze_image_channel(img, name);
    assert_non_null(c);
    return (double)c[i];
}

/* Three lights in two groups: "key" (directional and point) and "fill" (ambient). */
static const haze_light lights[3] = {
    {HAZE_LIGHT_DIRECTIONAL, {0.6, -0.48, -0.64}, {0, 0, 0}, {3.0, 2.5, 2.0}, 0, 0},
    {HAZE_LIGHT_POINT, {0, 0, 0}, {40.0, 20.0, 40.0}, {900.0, 700.0, 500.0}, 0, 0},
    {HAZE_LIGHT_AMBIENT, {0, 0, 0}, {0, 0, 0}, {0.1, 0.15, 0.2}, 0, 0},
};

static void layers_add_up_to_the_beauty(void **state)
{
    (void)state;
    haze_tree *t = box();
    haze_volume vol = fields_volume(t, HAZE_MODEL_SINGLE_SCATTER, 0.08);
    const float em[3] = {0.3f, 0.2f, 0.1f}, ab[3] = {1.0f, 0.8f, 0.6f};
    memcpy(vol.material.emission, em, sizeof em);
    memcpy(vol.material.absorption, ab, sizeof ab);
    vol.material.albedo[0] = vol.material.albedo[1] = vol.material.albedo[2] = 0.8f;
    vol.lights = lights;
    vol.light_count = 3;
    haze_aovs a = {0};
    assert_int_equal(haze_aovs_add_list(&a, "emission,scatter,light", NULL), HAZE_OK);
    const char *group[3] = {"key", "key", "fill"};
    assert_int_equal(haze_aovs_set_groups(&a, 3, group, NULL), HAZE_OK);
    assert_int_equal(a.group_count, 2);
    const haze_estimator es[] = {HAZE_ESTIMATOR_MARCH, HAZE_ESTIMATOR_EXACT, HAZE_ESTIMATOR_RATIO,
                                 HAZE_ESTIMATOR_REFERENCE};
    for (int e = 0; e < 4; ++e)
        for (int variant = 0; variant < 4; ++variant) {
            const haze_camera cam = camera(HAZE_PROJECTION_PERSPECTIVE);
            haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
            ro.integrate.estimator = es[e];
            ro.spp = 2;
            ro.integrate.reference_subdivisions = 2;
            if (variant == 1)
                ro.integrate.compositing = HAZE_COMPOSITE_BACK_TO_FRONT;
            if (variant == 2)
                ro.shadows = HAZE_SHADOWS_CACHED;
            if (variant == 3)
                ro.integrate.scatter_step_voxels = 2.0;
            haze_image *plain = image(&(haze_aovs){0});
            assert_int_equal(haze_render(&vol, &cam, &ro, NULL, plain, NULL, NULL, NULL, NULL),
                             HAZE_OK);
            ro.aovs = a;
            haze_image *img = image(&a);
            assert_int_equal(haze_render(&vol, &cam, &ro, NULL, img, NULL, NULL, NULL, NULL),
                             HAZE_OK);
            const char *rgb[] = {"R", "G", "B"};
            double most = 0.0;
            for (int i = 0; i < RES * RES; ++i)
                for (int c = 0; c < 3; ++c) {
                    char n[3][40];
                    snprintf(n[0], 40, "emission.%s", rgb[c]);
                    snprintf(n[1], 40, "light.key.%s", rgb[c]);
                    snprintf(n[2], 40, "light.fill.%s", rgb[c]);
                    const double beauty = at(img, rgb[c], i);
                    assert_true(beauty == at(plain, rgb[c], i)); /* asking changes nothing */
                    const double lit = at(img, n[1], i) + at(img, n[2], i);
                    const double sum = at(img, n[0], i) + lit;
                    assert_true(fabs(sum - beauty) <= 1e-6 * fabs(beauty) + 1e-12);
                    char sc[40];
                    snprintf(sc, 40, "scatter.%s", rgb[c]);
                    assert_true(fabs(at(img, sc, i) - lit) <= 1e-6 * fabs(lit) + 1e-12);
                    /* ratio may leave a pixel's delta path unscattered */
                    assert_true(es[e] == HAZE_ESTIMATOR_RATIO ||
                                (at(img, n[0], i) > 0.0 && at(img, n[1], i) > 0.0 &&
                                 at(img, n[2], i) > 0.0));
                    most = beauty > most ? beauty : most;
                }
            assert_true(most > 0.05);
            haze_image_destroy(img);
            haze_image_destroy(plain);
        }
    haze_tree_destroy(t);
}

/* Down the axis of an absorbing box: tau = sigma (n) per channel (trilinear ramps hold half a
 * voxel each), T = e^-tau, and alpha 1 - e^-tau(D) reaches 1% and 99% of its final value where
 * the closed form says (the entry ramp holds sigma x^2 / 2 over its first x voxels). */
static void transmittance_tau_and_depths_of_a_box(void **state)
{
    (void)state;
    haze_tree *t = box();
    const double sigma = 0.1;
    haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, sigma);
    const double ab[3] = {1.0, 0.5, 0.25};
    for (int c = 0; c < 3; ++c)
        vol.material.absorption[c] = (float)ab[c];
    haze_aovs a = {0};
    assert_int_equal(
        haze_aovs_add_list(&a, "transmittance,tau,depth_front,depth_back,normal,position", NULL),
        HAZE_OK);
    haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    ro.integrate.estimator = HAZE_ESTIMATOR_EXACT;
    ro.integrate.t_min = 0.0;
    ro.aovs = a;
    const haze_camera cam = camera(HAZE_PROJECTION_ORTHOGRAPHIC);
    haze_image *img = image(&a);
    assert_int_equal(haze_render(&vol, &cam, &ro, NULL, img, NULL, NULL, NULL, NULL), HAZE_OK);
    const char *rgb[] = {"R", "G", "B"};
    const double Tm = (exp(-sigma * N) + exp(-sigma * N * 0.5) + exp(-sigma * N * 0.25)) / 3.0;
    const double final = 1.0 - Tm, entry = 100.0 - N;
    for (int i = 0; i < RES * RES; ++i) {
        for (int c = 0; c < 3; ++c) {
            char n[40];
            snprintf(n, 40, "tau.%s", rgb[c]);
            assert_true(fabs(at(img, n, i) - sigma * N * ab[c]) <= 1e-5);
            snprintf(n, 40, "transmittance.%s", rgb[c]);
            assert_true(fabs(at(img, n, i) - exp(-sigma * N * ab[c])) <= 1e-6);
        }
        assert_true(fabs(1.0 - at(img, "A", i) - Tm) <= 1e-6);
        /* Bisect the closed-form depth where the mean alpha reaches f of its final value. */
        const double fractions[2] = {HAZE_AOV_FRONT_FRACTION, HAZE_AOV_BACK_FRACTION};
        const char *names[2] = {"depth_front.Z", "depth_back.Z"};
        for (int e = 0; e < 2; ++e) {
            double lo = entry, hi = entry + N + 1.0;
            for (int it = 0; it < 60; ++it) {
                const double D = 0.5 * (lo + hi), x = D - entry;
                const double m = x < 1.0 ? x * x / 2.0 : x - 0.5; /* density integral to D */
                double A = 0.0;
                for (int c = 0; c < 3; ++c)
                    A += (1.0 - exp(-sigma * ab[c] * m)) / 3.0;
                if (A >= fractions[e] * final)
                    hi = D;
                else
                    lo = D;
            }
            /* Inside a cell Z takes tau as linear (composite.h): exact where the density is
             * constant (the back), within a third of a voxel on the entry ramp (the front). */
            assert_true(fabs(at(img, names[e], i) - hi) <= (e == 0 ? 0.3 : 1e-3));
        }
        assert_true(at(img, "depth_front.Z", i) < at(img, "Z", i));
        assert_true(at(img, "Z", i) < at(img, "depth_back.Z", i));
        assert_true(at(img, "normal.X", i) == 0.0 && at(img, "position.Z", i) == 0.0);
    }
    haze_image_destroy(img);
    haze_tree_destroy(t);
}

/* A cap of a sphere of radius R = 1000 voxels, centre (0, 0, -R), as a narrow-band level set
 * (world = index, band 3) over voxels x, y in [-40, 40], z in [-8, 8]: the trilinear surface
 * stays within h^2 / (8 R) of the sphere and its gradient within about h / (2 R) rad. */
#define CAP_R 1000.0
static haze_tree *sphere_cap(void)
{
    haze_tree_builder *b = NULL;
    assert_int_equal(haze_tree_builder_create(3.0f, &b, NULL), HAZE_OK);
    haze_tree_builder_set_meta(b, "surface", "float", HAZE_GRID_LEVEL_SET);
    for (int32_t x = -40; x <= 40; x += 8)
        for (int32_t y = -40; y <= 40; y += 8)
            for (int32_t z = -8; z <= 8; z += 8) {
                const int32_t o[3] = {x, y, z};
                uint32_t li;
                assert_int_equal(haze_tree_builder_add_leaf(b, o, &li, NULL), HAZE_OK);
                haze_leaf *leaf = haze_tree_builder_leaf(b, li);
                for (int n = 0; n < 512; ++n) {
                    const double p[3] = {x + (n >> 6), y + ((n >> 3) & 7), z + (n & 7) + CAP_R};
                    double d = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - CAP_R;
                    d = d > 3.0 ? 3.0 : (d < -3.0 ? -3.0 : d);
                    leaf->values[n] = (float)d;
                    if (fabs(d) < 3.0)
                        haze_tree_builder_leaf_mask(b, leaf)[n >> 6] |= 1ull << (n & 63);
                }
            }
    haze_tree *t = NULL;
    assert_int_equal(haze_tree_builder_finish(b, NULL, &t, NULL), HAZE_OK);
    return t;
}

/* normal and position come from the surface the beauty ray hits: against the analytic sphere,
 * within 0.1 degree and 1e-3 voxel at every pixel. With four rays per pixel they are the mean of
 * the rays' hits, which lies off the curved surface by at most (pixel diagonal / 2)^2 / (2 R). */
static void normal_and_position_of_a_sphere(void **state)
{
    (void)state;
    haze_tree *t = sphere_cap();
    haze_surface_index *ix = NULL;
    assert_int_equal(haze_surface_index_build(t, 0.0, NULL, &ix, NULL), HAZE_OK);
    haze_surface sf = {t, 0.0, HAZE_SHADER_MATTE, {1, 1, 1}, {-40, -40, -8}, {40, 40, 8}, ix};
    haze_volume vol = fields_volume(t, HAZE_MODEL_ABSORPTION, 0.05);
    vol.density = NULL;
    vol.surface = &sf;
    haze_aovs a = {0};
    assert_int_equal(haze_aovs_add_list(&a, "normal,position", NULL), HAZE_OK);
    haze_camera_desc d = HAZE_CAMERA_DESC_DEFAULT;
    d.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
    d.eye[0] = d.lookat[0] = 0.3;
    d.eye[1] = d.lookat[1] = -0.7;
    d.eye[2] = 50.0;
    d.lookat[2] = 0.0;
    d.ortho_width = 60.0;
    d.width = d.height = RES;
    haze_camera cam;
    assert_int_equal(haze_camera_init(&cam, &d, NULL), HAZE_OK);
    for (int spp = 1; spp <= 4; spp += 3) {
        haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
        ro.aovs = a;
        ro.spp = spp;
        haze_image *img = image(&a);
        assert_int_equal(haze_render(&vol, &cam, &ro, NULL, img, NULL, NULL, NULL, NULL), HAZE_OK);
        double worst_deg = 0.0, worst_vox = 0.0;
        for (int i = 0; i < RES * RES; ++i) {
            const double n[3] = {at(img, "normal.X", i), at(img, "normal.Y", i),
                                 at(img, "normal.Z", i)};
            const double p[3] = {at(img, "position.X", i), at(img, "position.Y", i),
                                 at(img, "position.Z", i)};
            assert_true(fabs(n[0] * n[0] + n[1] * n[1] + n[2] * n[2] - 1.0) < 1e-6);
            /* The sphere's point below (x, y) and its normal there. */
            const double z = sqrt(CAP_R * CAP_R - p[0] * p[0] - p[1] * p[1]) - CAP_R;
            const double m[3] = {p[0] / CAP_R, p[1] / CAP_R, (z + CAP_R) / CAP_R};
            const double c = n[0] * m[0] + n[1] * m[1] + n[2] * m[2];
            const double deg = acos(c > 1.0 ? 1.0 : c) * 180.0 / 3.14159265358979323846;
            worst_deg = fmax(worst_deg, deg);
            worst_vox = fmax(worst_vox, fabs(p[2] - z));
            if (spp == 1) { /* the pixel centre's ray: x and y are the ray's */
                const int x = i % RES, y = i / RES;
                haze_ray ray;
                haze_camera_ray(&cam, x + 0.5, y + 0.5, &ray);
                assert_true(fabs(p[0] - ray.origin[0]) < 1e-6);
                assert_true(fabs(p[1] - ray.origin[1]) < 1e-6);
            }
        }
        print_message("sphere cap, spp %d: normal within %.3g deg, position within %.3g voxel\n",
                      spp, worst_deg, worst_vox);
        assert_true(worst_deg < 0.1);
        const double half_diagonal = 0.5 * sqrt(2.0) * d.ortho_width / RES;
        assert_true(worst_vox < (spp == 1 ? 1e-3 : half_diagonal * half_diagonal / (2.0 * CAP_R)));
        haze_image_destroy(img);
    }
    haze_surface_index_destroy(ix);
    haze_tree_destroy(t);
}

/* Lists and groups: unknown names and bad group names are one error; light layers follow the
 * order of their first light. */
static void names_and_groups(void **state)
{
    (void)state;
    haze_aovs a = {0};
    haze_error err;
    assert_int_equal(haze_aovs_add_list(&a, "emission,bogus", &err), HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "bogus"));
    assert_int_equal(a.kinds, 0);
    assert_int_equal(haze_aovs_add_list(&a, "", &err), HAZE_ERR_INVALID_ARG);
    assert_int_equal(haze_aovs_add_list(&a, "light,tau", &err), HAZE_OK);
    const char *bad[1] = {"has.dot"};
    assert_int_equal(haze_aovs_set_groups(&a, 1, bad, &err), HAZE_ERR_INVALID_ARG);
    const char *group[4] = {"", "rim", NULL, "rim"};
    assert_int_equal(haze_aovs_set_groups(&a, 4, group, &err), HAZE_OK);
    assert_int_equal(a.group_count, 3);
    assert_string_equal(a.group_name[0], "0");
    assert_string_equal(a.group_name[1], "rim");
    assert_string_equal(a.group_name[2], "2");
    assert_int_equal(a.group_lights[1], 0xa);
    char ch[HAZE_AOV_MAX_CHANNELS][40];
    assert_int_equal(haze_aovs_channels(&a, ch), 12);
    assert_string_equal(ch[3], "light.rim.R");
    assert_string_equal(ch[11], "tau.B");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(layers_add_up_to_the_beauty),
        cmocka_unit_test(transmittance_tau_and_depths_of_a_box),
        cmocka_unit_test(normal_and_position_of_a_sphere),
        cmocka_unit_test(names_and_groups),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
