/* haze render's flags: the usage text, one table of the flags that change the scene, and the
 * two passes over it (check while parsing, apply after loading). */
#include "render_flags.h"

#include <stdio.h>
#include <string.h>

#include "args.h"
#include "haze/budget.h"
#include "haze/image.h"

static void usage(FILE *out)
{
    fputs("usage: haze render FILE.vdb -o OUT.exr [options]\n"
          "  --grid NAME            density grid (default: 'density', else the first scalar grid)\n"
          "                         NAME[N]: the N-th of several grids named NAME, from 0\n"
          "  --res WxH              image size (default 640x360)\n"
          "  --spp N                rays per pixel (default 1)\n"
          "  --quality draft|preview|final|fixed   error budget (default preview): haze picks\n"
          "                         estimator, steps and shadows itself; fixed: march step 0.5\n"
          "  --max-error E          error budget as an RGB RMSE against `reference`\n"
          "                         (draft 1e-2, preview 2e-3, final 5e-4); the flags below win\n"
          "  --step VOXELS          march step in voxels (default: from the budget)\n"
          "  --traversal sparse|dense\n"
          "  --estimator NAME       march (default), exact, ratio or reference\n"
          "  --reference-subdivisions N   reference: quadrature pieces per voxel cell (8)\n"
          "  --filter trilinear|nearest|tricubic\n"
          "  --shadows marched|cached   shadow rays per sample, or a per-light cache volume\n"
          "  --light-cache-factor N     cached: density voxels per cache voxel (default: auto,\n"
          "                         the finest with about one cache voxel per primary ray)\n"
          "  --shadow-step VOXELS   shadow ray march step (default 3)\n"
          "  --shadow-estimator NAME    shadow rays' estimator (default: the primary's)\n"
          "  --scatter-step VOXELS  exact: light the ray every VOXELS and interpolate\n"
          "                         (default 0: shadow rays at every quadrature node)\n"
          "  --compositing front_to_back|back_to_front\n"
          "  --pixel-center         with --spp N: all rays through the pixel center (benchmarks)\n"
          "  --threads N            worker threads (default: all cores)\n"
          "  --seed N               jitter seed (default 0)\n"
          "  --eye X,Y,Z --lookat X,Y,Z --up X,Y,Z   camera placement (default: frame the grid)\n"
          "  --fov DEG              vertical field of view (default 40)\n"
          "  --focal MM --aperture MM   lens instead of --fov (vdb_render's -focal/-aperture)\n"
          "  --ortho WIDTH          orthographic camera, frame width in world units\n"
          "  --model absorption|emission_absorption|single_scatter|transfer_function\n"
          "                         (lights and transfer functions come from a scene)\n"
          "  --sigma S              extinction per unit density per world unit\n"
          "                         (default 0.05 per voxel length)\n"
          "  --t-min T              early termination transmittance (default 1e-4)\n"
          "  --z-alpha A            Z is where alpha first reaches A (default 0.5)\n"
          "  --half                 half-float color channels (Z stays float)\n"
          "  --png FILE             sRGB preview over black\n"
          "  --stats                one JSON line of counters and timings on stderr\n"
          "  --quiet                no progress bar\n",
          out);
}

/* ---- Scene flags: each writes its value into the scene, or returns what it expected ------- */

typedef const char *(*scene_flag_fn)(haze_scene *s, const char *v);

/* A positive number through *out; NULL on success, else expected. */
static const char *positive(const char *v, double *out, const char *expected)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0))
        return expected;
    *out = x;
    return NULL;
}

/* A whole number in [lo, hi] through *out; NULL on success, else expected. */
static const char *whole(const char *v, long lo, long hi, int *out, const char *expected)
{
    long n = 0;
    if (!haze_cli_parse_long(v, lo, hi, &n))
        return expected;
    *out = (int)n;
    return NULL;
}

static const char *set_res(haze_scene *s, const char *v)
{
    long w = 0, h = 0;
    switch (haze_cli_parse_size(v, HAZE_IMAGE_MAX_SIDE, &w, &h)) {
    case HAZE_CLI_SIZE_NOT_WXH:
        return "WxH, e.g. 1280x720";
    case HAZE_CLI_SIZE_OUT_OF_RANGE:
        return "WxH with sides from 1 to 65536";
    case HAZE_CLI_SIZE_OK:
        break;
    }
    s->camera.width = (int)w;
    s->camera.height = (int)h;
    return NULL;
}

static const char *set_fov(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0 && x < 180.0))
        return "degrees in (0, 180)";
    s->camera.fov_y_deg = x;
    s->camera.focal_mm = 0.0;
    return NULL;
}

static const char *set_focal(haze_scene *s, const char *v)
{
    return positive(v, &s->camera.focal_mm, "a positive focal length in mm");
}

static const char *set_aperture(haze_scene *s, const char *v)
{
    return positive(v, &s->camera.aperture_mm, "a positive film width in mm");
}

static const char *set_ortho(haze_scene *s, const char *v)
{
    const char *bad = positive(v, &s->camera.ortho_width, "a positive frame width in world units");
    if (bad == NULL)
        s->camera.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
    return bad;
}

static const char *set_eye(haze_scene *s, const char *v)
{
    return haze_cli_parse_vec3(v, s->camera.eye) ? NULL : "X,Y,Z";
}

static const char *set_lookat(haze_scene *s, const char *v)
{
    return haze_cli_parse_vec3(v, s->camera.lookat) ? NULL : "X,Y,Z";
}

static const char *set_up(haze_scene *s, const char *v)
{
    return haze_cli_parse_vec3(v, s->camera.up) ? NULL : "X,Y,Z";
}

static const char *set_spp(haze_scene *s, const char *v)
{
    return whole(v, 1, 1 << 20, &s->render.spp, "a whole number from 1 to 1048576");
}

static const char *set_seed(haze_scene *s, const char *v)
{
    unsigned long long seed = 0;
    if (!haze_cli_parse_u64(v, &seed))
        return "a whole number";
    s->render.seed = seed;
    return NULL;
}

static const char *set_step(haze_scene *s, const char *v)
{
    return positive(v, &s->render.integrate.step_voxels, "a positive number of voxels");
}

static const char *set_traversal(haze_scene *s, const char *v)
{
    const int t = haze_traversal_parse(v);
    if (t < 0)
        return "sparse or dense";
    s->render.integrate.traversal = (haze_traversal)t;
    return NULL;
}

static const char *set_filter(haze_scene *s, const char *v)
{
    const int f = haze_filter_parse(v);
    if (f < 0)
        return "trilinear, nearest or tricubic";
    s->render.integrate.filter = (haze_filter)f;
    return NULL;
}

static const char *set_t_min(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x >= 0.0 && x < 1.0))
        return "a transmittance in [0, 1)";
    s->render.integrate.t_min = x;
    return NULL;
}

static const char *set_z_alpha(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0 && x <= 1.0))
        return "an alpha in (0, 1]";
    s->render.integrate.z_alpha = x;
    return NULL;
}

static const char *set_estimator(haze_scene *s, const char *v)
{
    const int e = haze_estimator_parse(v);
    if (e < 0)
        return "march, exact, ratio or reference";
    s->render.integrate.estimator = (haze_estimator)e;
    return NULL;
}

static const char *set_subdivisions(haze_scene *s, const char *v)
{
    return whole(v, 1, 256, &s->render.integrate.reference_subdivisions,
                 "a whole number from 1 to 256");
}

static const char *set_shadow_estimator(haze_scene *s, const char *v)
{
    const int e = haze_estimator_parse(v);
    if (e < 0)
        return "march, exact, ratio or reference";
    s->render.integrate.shadow_estimator = e + 1;
    return NULL;
}

static const char *set_shadows(haze_scene *s, const char *v)
{
    const int m = haze_shadows_parse(v);
    if (m < 0)
        return "marched or cached";
    s->render.shadows = (haze_shadows)m;
    return NULL;
}

static const char *set_cache_factor(haze_scene *s, const char *v)
{
    return whole(v, 1, 64, &s->render.light_cache_factor, "a whole number from 1 to 64");
}

static const char *set_compositing(haze_scene *s, const char *v)
{
    const int c = haze_compositing_parse(v);
    if (c < 0)
        return "front_to_back or back_to_front";
    s->render.integrate.compositing = (haze_compositing)c;
    return NULL;
}

static const char *set_shadow_step(haze_scene *s, const char *v)
{
    return positive(v, &s->shadow_step_voxels, "a positive number of voxels");
}

static const char *set_scatter_step(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x >= 0.0))
        return "a number of voxels >= 0";
    s->render.integrate.scatter_step_voxels = x;
    return NULL;
}

static const char *set_pixel_center(haze_scene *s, const char *v)
{
    (void)v;
    s->render.pixel_center = 1;
    return NULL;
}

static const char *set_half(haze_scene *s, const char *v)
{
    (void)v;
    s->half = true;
    return NULL;
}

static const char *set_model(haze_scene *s, const char *v)
{
    const int m = haze_model_parse(v);
    if (m < 0)
        return "absorption, emission_absorption or single_scatter";
    s->material.model = (haze_model)m;
    return NULL;
}

static const char *set_sigma(haze_scene *s, const char *v)
{
    const char *bad = positive(v, &s->material.sigma, "a positive extinction");
    if (bad == NULL)
        s->sigma_per_voxel = false; /* a flag's sigma is per world unit */
    return bad;
}

/* Error budget: --quality and --max-error (budget.h). */
static const char *set_quality(haze_scene *s, const char *v)
{
    return haze_quality_parse(v, &s->max_error) ? NULL : "draft, preview, final or fixed";
}

static const char *set_max_error(haze_scene *s, const char *v)
{
    return positive(v, &s->max_error, "a positive RGB RMSE");
}

/* Applied in this order after the scene is loaded. */
static const struct scene_flag {
    const char *name;
    bool takes_value;
    scene_flag_fn set;
} scene_flags[] = {
    {"--res", true, set_res},
    {"--fov", true, set_fov},
    {"--focal", true, set_focal},
    {"--aperture", true, set_aperture},
    {"--ortho", true, set_ortho},
    {"--eye", true, set_eye},
    {"--lookat", true, set_lookat},
    {"--up", true, set_up},
    {"--spp", true, set_spp},
    {"--seed", true, set_seed},
    {"--step", true, set_step},
    {"--traversal", true, set_traversal},
    {"--filter", true, set_filter},
    {"--t-min", true, set_t_min},
    {"--z-alpha", true, set_z_alpha},
    {"--estimator", true, set_estimator},
    {"--reference-subdivisions", true, set_subdivisions},
    {"--shadow-estimator", true, set_shadow_estimator},
    {"--shadows", true, set_shadows},
    {"--light-cache-factor", true, set_cache_factor},
    {"--compositing", true, set_compositing},
    {"--shadow-step", true, set_shadow_step},
    {"--scatter-step", true, set_scatter_step},
    {"--pixel-center", false, set_pixel_center},
    {"--half", false, set_half},
    {"--model", true, set_model},
    {"--sigma", true, set_sigma},
    /* error budget */
    {"--quality", true, set_quality},
    {"--max-error", true, set_max_error},
};
#define SCENE_FLAGS ((int)(sizeof scene_flags / sizeof scene_flags[0]))
_Static_assert(SCENE_FLAGS <= HAZE_CLI_SCENE_FLAG_COUNT, "scene_flags outgrew the args struct");

static int find_scene_flag(const char *name)
{
    for (int k = 0; k < SCENE_FLAGS; ++k)
        if (strcmp(name, scene_flags[k].name) == 0)
            return k;
    return -1;
}

/* ---- The two passes ------------------------------------------------------------------------ */

static bool is(const char *f, const char *name)
{
    return strcmp(f, name) == 0;
}

int haze_cli_render_parse(int argc, char **argv, haze_scene *scratch, haze_cli_render_args *args)
{
    memset(args, 0, sizeof *args);
    haze_scene_defaults(scratch);
    for (int i = 1; i < argc; ++i) {
        const char *f = argv[i];
        /* A scene flag, or one that says what to load and how to run. */
        const int k = find_scene_flag(f);
        const bool takes_value = k >= 0 ? scene_flags[k].takes_value
                                        : is(f, "-o") || is(f, "--output") || is(f, "--grid") ||
                                              is(f, "--png") || is(f, "--threads");
        const char *v = "";
        if (takes_value) {
            if (i + 1 >= argc) {
                fprintf(stderr, "haze render: %s needs a value\n", f);
                return 2;
            }
            v = argv[++i];
        }
        long threads = 0;
        const char *expected = NULL;
        if (k >= 0) {
            expected = scene_flags[k].set(scratch, v);
            args->scene_flags[k] = v;
        } else if (is(f, "-o") || is(f, "--output")) {
            args->output = v;
        } else if (is(f, "--grid")) {
            args->grid = v;
        } else if (is(f, "--png")) {
            args->png = v;
        } else if (is(f, "--threads")) {
            if (haze_cli_parse_long(v, 1, 4096, &threads))
                args->threads = (int)threads;
            else
                expected = "a whole number from 1 to 4096";
        } else if (is(f, "--stats")) {
            args->stats = true;
        } else if (is(f, "--quiet")) {
            args->quiet = true;
        } else if (is(f, "--help") || is(f, "-h")) {
            usage(stdout);
            return 0;
        } else if (f[0] == '-' && f[1] != '\0') {
            fprintf(stderr, "haze render: unknown option '%s'\n", f);
            return 2;
        } else if (args->input == NULL) {
            args->input = f;
        } else {
            fprintf(stderr, "haze render: more than one input given ('%s')\n", f);
            return 2;
        }
        if (expected != NULL) {
            fprintf(stderr, "haze render: %s '%s': expected %s\n", f, v, expected);
            return 2;
        }
    }
    if (args->input == NULL || args->output == NULL) {
        usage(stderr);
        return 2;
    }
    return -1;
}

void haze_cli_render_apply(const haze_cli_render_args *args, haze_scene *scene)
{
    for (int k = 0; k < SCENE_FLAGS; ++k)
        if (args->scene_flags[k] != NULL)
            (void)scene_flags[k].set(scene, args->scene_flags[k]); /* checked while parsing */
}

bool haze_cli_render_flag_given(const haze_cli_render_args *args, const char *name)
{
    const int k = find_scene_flag(name);
    return k >= 0 && args->scene_flags[k] != NULL;
}
