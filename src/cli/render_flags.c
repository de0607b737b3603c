/* haze render's flags: the usage text, one table of the flags that change the scene, and the
 * two passes over it (check while parsing, apply after loading). */
#include "render_flags.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "haze/budget.h"
#include "haze/image.h"
#include "haze/ranges.h"
#include "look.h"
#include "options.h"
#include "vdb_render_flags.h"

static void usage(FILE *out)
{
    fputs("usage: haze render FILE.vdb|SCENE.json -o OUT.exr|OUT.png [options]\n"
          "  --grid NAME            density grid (default: 'density', else the first scalar grid)\n"
          "                         NAME[N]: the N-th of several grids named NAME, from 0\n"
          "  --res WxH              image size (default 640x360)\n"
          "  --spp N                rays per pixel (default 1)\n",
          out);
    /* error budget */
    fputs("  --quality draft|preview|final|fixed   error budget (default preview): haze picks\n"
          "                         estimator, steps and shadows itself; fixed: march step 0.5\n"
          "  --max-error E          error budget: RMSE of RGB and of alpha against `reference`\n"
          "                         (draft 1e-2, preview 2e-3, final 5e-4); the flags below win\n",
          out);
    fputs("  --step VOXELS          march step in voxels (default: from the budget)\n"
          "  --traversal sparse|dense\n"
          "  --estimator NAME       march, exact, ratio or reference (default: the budget's)\n"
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
          "                         (default for a .vdb: single_scatter, the lit preview; for\n"
          "                         the old self-lit look: emission_absorption)\n"
          "  --up-axis y|z          the lit preview's up axis (default: what the file says)\n"
          "  --exposure EV          scale R, G, B by 2^EV (default for the lit preview: auto)\n"
          "  --density-scale F      multiply sigma (chosen, given or the scene's) by F\n"
          "  --sigma S              extinction per unit density per world unit (default: the lit\n"
          "                         preview's from the file, else 0.05 per voxel length)\n"
          "  --t-min T              early termination transmittance (default 1e-4)\n"
          "  --z-alpha A            Z is where alpha first reaches A (default 0.5)\n"
          "  --use auto|density|fog|surface   how the grid is drawn (default auto: a level set\n"
          "                         as a surface, anything else as density)\n"
          "  --shader diffuse|matte|normal|position   the surface's shading (default diffuse)\n"
          "  --isovalue X           the surface where the field equals X (default 0)\n"
          "  --surface-color R,G,B  the surface's color or reflectance (default 0.8,0.8,0.8)\n"
          "  --half [color|all|none]   half-float channels: color (what --half alone means;\n"
          "                         Z stays float), all (Z too) or none (default)\n"
          "  -o OUT.exr|OUT.png     the extension picks the output type\n"
          "  --compression NAME     EXR compression: zip (default), none, rle, zips, piz\n"
          "                         (lossless), pxr24 (float to 24 bits), b44, b44a (lossy,\n"
          "                         with --half all); OpenEXR 3.1 cannot write dwaa, dwab\n"
          "  --tiled N|WxH          tiled EXR with N x N (or W x H) pixel tiles\n"
          "  --region X0,Y0,X1,Y1   render only these pixels (corners, X1 and Y1 exclusive,\n"
          "                         row 0 at the top): the EXR's data window inside the full\n"
          "                         image, each pixel as a full render makes it; the camera\n"
          "                         and its framing do not change (this is not a crop)\n"
          "  --aov NAME[,NAME...]   AOV layers: emission, scatter, light (one per light group),\n"
          "                         transmittance, tau, depth_front, depth_back, normal, position\n"
          "  --deep                 deep EXR of volumetric samples (also: -o OUT.deep.exr)\n"
          "  --deep-alpha-step A    deep: each sample adds at most opacity A (default 0.2)\n",
          out);
    fputs("vdb_render's options, with its meanings:\n"
          "  --light X,Y,Z[,R,G,B]  a directional light toward X,Y,Z (repeatable; color 0.7)\n"
          "  --point-light X,Y,Z[,R,G,B]   a point light at X,Y,Z (repeatable; color 1)\n"
          "  --spot-light X,Y,Z,DX,DY,DZ[,R,G,B]   a 30 degree spot at X,Y,Z along D\n"
          "                         (light colors as vdb_render's; the flags replace a scene's)\n"
          "  --absorb R,G,B --scatter R,G,B   per-voxel coefficients (0.1 and 1.5 when only\n"
          "                         one is given): sigma_t = absorb + scatter\n"
          "  --sigma-per-voxel S    extinction per unit density per voxel length\n"
          "  --samples N            --spp\n"
          "  --fov-axis x|y         --fov is across the width (x) or the height (y, default)\n"
          "  --cutoff F             stop a ray where vdb_render's cutoff would: T < sqrt(F/3)\n"
          "  --near D --far D       clip the medium to camera-space depths D (default: none)\n"
          "  --gain F               thin shadows with their length, as vdb_render's -gain does\n"
          "                         (not physical; default 0: none)\n"
          "  --rotate X,Y,Z         aim the camera by rotating its -Z view (and +Y up) X, Y, Z\n"
          "                         degrees about world x, y, z (instead of --lookat, --up)\n"
          "  --png FILE             sRGB preview over black\n"
          "  --frames LIST          a sequence: 1-240, 1-240x2 or 1,5,9-12; paths name the frame\n"
          "                         by ####, %04d or $F4 (default: the frames the input has)\n"
          "  --frame F              only frame F of the sequence, framed as in the whole of it\n"
          "                         (what one farm task renders)\n"
          "  --skip-missing         render the frames whose files exist, list the others\n"
          "  --skip-existing        leave frames whose outputs exist (resumes a sequence)\n"
          "  --no-overlap           load each frame after the one before it has rendered\n"
          "                         (default: the next frame loads while this one renders)\n"
          "  --stats                one JSON line of counters and timings on stderr\n"
          "  --quiet                no progress bar\n",
          out);
    fputs("  --velocity-grid NAME   motion blur from this vec3 grid, world units per second\n"
          "                         (Houdini: vel, Blender: velocity)\n"
          "  --shutter OPEN,CLOSE   shutter in frames from the frame's time (default with a\n"
          "                         velocity grid -0.25,0.25; 0,0 is closed)\n"
          "  --fps N                frames per second (default: the file's, else 24)\n",
          out);
    fputs("  --max-work SAMPLES     refuse a render estimated above this many samples\n"
          "                         (default 1e11 per processor)\n"
          "  --max-memory BYTES     refuse a render estimated to hold more (K, M, G, T suffixes;\n"
          "                         default three quarters of physical memory)\n",
          out);
}

/* ---- Scene flags: each writes its value into the scene, or returns what it expected ------- */

typedef const char *(*scene_flag_fn)(haze_scene *s, const char *v);

/* A positive number (at most HAZE_NUMBER_MAX) through *out; NULL on success, else expected. */
static const char *positive(const char *v, double *out, const char *expected)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0))
        return expected;
    if (x > HAZE_NUMBER_MAX)
        return HAZE_NUMBER_RANGE;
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
    if ((long long)w * h > HAZE_IMAGE_MAX_PIXELS)
        return "WxH of at most 268435456 pixels (16384x16384)";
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

/* X,Y,Z, each at most HAZE_NUMBER_MAX in magnitude, through out. */
static const char *vec3(const char *v, double out[3])
{
    double x[3];
    if (!haze_cli_parse_vec3(v, x))
        return "X,Y,Z";
    for (int a = 0; a < 3; ++a)
        if (!(fabs(x[a]) <= HAZE_NUMBER_MAX))
            return "X,Y,Z of magnitude at most 1e30";
    memcpy(out, x, sizeof x);
    return NULL;
}

static const char *set_eye(haze_scene *s, const char *v)
{
    return vec3(v, s->camera.eye);
}

static const char *set_lookat(haze_scene *s, const char *v)
{
    return vec3(v, s->camera.lookat);
}

static const char *set_up(haze_scene *s, const char *v)
{
    return vec3(v, s->camera.up);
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

/* A march step in voxels within HAZE_STEP_VOXELS_MIN..MAX (or 0 when zero_ok) through *out. */
static const char *step_voxels(const char *v, bool zero_ok, double *out)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) ||
        !((x >= HAZE_STEP_VOXELS_MIN && x <= HAZE_STEP_VOXELS_MAX) || (zero_ok && x == 0.0)))
        return zero_ok ? "0 or " HAZE_STEP_VOXELS_RANGE : HAZE_STEP_VOXELS_RANGE;
    *out = x;
    return NULL;
}

static const char *set_step(haze_scene *s, const char *v)
{
    return step_voxels(v, false, &s->render.integrate.step_voxels);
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

/* AOV layers: the list replaces the scene's render.aovs. */
static const char *set_aov(haze_scene *s, const char *v)
{
    haze_aovs a = s->render.aovs;
    a.kinds = 0;
    if (haze_aovs_add_list(&a, v, NULL) != HAZE_OK)
        return "a list of emission, scatter, light, transmittance, tau, depth_front, "
               "depth_back, normal, position";
    s->render.aovs = a;
    return NULL;
}

static const char *set_deep(haze_scene *s, const char *v)
{
    (void)v;
    s->deep = true;
    return NULL;
}

static const char *set_deep_alpha_step(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0 && x <= 1.0))
        return "an opacity in (0, 1]";
    s->render.deep_alpha_step = x;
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
    return step_voxels(v, false, &s->shadow_step_voxels);
}

static const char *set_scatter_step(haze_scene *s, const char *v)
{
    return step_voxels(v, true, &s->render.integrate.scatter_step_voxels);
}

static const char *set_pixel_center(haze_scene *s, const char *v)
{
    (void)v;
    s->render.pixel_center = 1;
    return NULL;
}

/* ---- Output flags: the region and how the EXR stores it ---------------------------------- */

static const char *set_half(haze_scene *s, const char *v)
{
    const int h = v[0] == '\0' ? HAZE_EXR_HALF_COLOR : haze_exr_half_parse(v);
    if (h < 0)
        return "color, all or none";
    s->half = (haze_exr_half)h;
    return NULL;
}

static const char *set_compression(haze_scene *s, const char *v)
{
    const int c = haze_exr_compression_parse(v);
    if (c < 0)
        return "none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa or dwab";
    s->compression = (haze_exr_compression)c;
    return NULL;
}

static const char *set_tiled(haze_scene *s, const char *v)
{
    long w = 0, h = 0;
    if (strchr(v, 'x') == NULL) {
        if (!haze_cli_parse_long(v, 1, HAZE_IMAGE_MAX_SIDE, &w))
            return "a tile side N or WxH, from 1 to 65536";
        h = w;
    } else if (haze_cli_parse_size(v, HAZE_IMAGE_MAX_SIDE, &w, &h) != HAZE_CLI_SIZE_OK) {
        return "a tile side N or WxH, from 1 to 65536";
    }
    s->tile_width = (int)w;
    s->tile_height = (int)h;
    return NULL;
}

static const char *set_region(haze_scene *s, const char *v)
{
    static const char *const expected =
        "X0,Y0,X1,Y1 with 0 <= X0 < X1 and 0 <= Y0 < Y1 (pixel corners, X1 and Y1 exclusive)";
    long c[4] = {0, 0, 0, 0};
    const char *p = v;
    for (int i = 0; i < 4; ++i) {
        const char *end = i < 3 ? strchr(p, ',') : p + strlen(p);
        char buf[16];
        if (end == NULL || (size_t)(end - p) >= sizeof buf)
            return expected;
        memcpy(buf, p, (size_t)(end - p));
        buf[end - p] = '\0';
        if (!haze_cli_parse_long(buf, 0, HAZE_IMAGE_MAX_SIDE, &c[i]))
            return expected;
        p = end + 1;
    }
    if (c[0] >= c[2] || c[1] >= c[3])
        return expected;
    const haze_pixel_region r = {(int)c[0], (int)c[1], (int)c[2], (int)c[3]};
    s->render.region = r;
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
    return positive(v, &s->max_error, "a positive RMSE");
}

/* Surfaces. */
static const char *set_use(haze_scene *s, const char *v)
{
    const int u = haze_grid_use_parse(v);
    if (u < 0)
        return "auto, density, fog or surface";
    s->volume.use = (haze_grid_use)u;
    return NULL;
}

static const char *set_shader(haze_scene *s, const char *v)
{
    const int k = haze_shader_parse(v);
    if (k < 0)
        return "diffuse, matte, normal or position";
    s->surface.shader = (haze_shader)k;
    return NULL;
}

static const char *set_isovalue(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !isfinite(x))
        return "a finite number";
    s->surface.isovalue = x;
    s->surface.has_isovalue = true;
    return NULL;
}

static const char *set_surface_color(haze_scene *s, const char *v)
{
    double c[3];
    if (!haze_cli_parse_vec3(v, c) || !(c[0] >= 0.0 && c[1] >= 0.0 && c[2] >= 0.0))
        return "R,G,B, each >= 0";
    memcpy(s->surface.color, c, sizeof c);
    return NULL;
}

/* Motion blur: the velocity grid, the shutter in frames, frames per second. */
static const char *set_velocity_grid(haze_scene *s, const char *v)
{
    if (v[0] == '\0' || strlen(v) >= sizeof s->volume.velocity_grid)
        return "a grid name (Houdini writes 'vel', Blender 'velocity')";
    snprintf(s->volume.velocity_grid, sizeof s->volume.velocity_grid, "%s", v);
    return NULL;
}

static const char *set_shutter(haze_scene *s, const char *v)
{
    const char *expected = "OPEN,CLOSE in frames with OPEN <= CLOSE, each within 1000 (e.g. "
                           "-0.25,0.25)";
    char *end = NULL;
    const double a = strtod(v, &end);
    if (end == v || *end != ',')
        return expected;
    const char *rest = end + 1;
    const double b = strtod(rest, &end);
    if (end == rest || *end != '\0' || !(fabs(a) <= 1000.0) || !(fabs(b) <= 1000.0) || a > b)
        return expected;
    s->shutter.open = a;
    s->shutter.close = b;
    s->shutter.given = true;
    return NULL;
}

static const char *set_fps(haze_scene *s, const char *v)
{
    double x = 0.0;
    if (!haze_cli_parse_double(v, &x) || !(x > 0.0) || !(x <= 1e6))
        return "frames per second, > 0";
    s->shutter.fps = x;
    return NULL;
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
    {"--half", false, set_half}, /* takes color|all|none when one follows */
    /* output flags */
    {"--compression", true, set_compression},
    {"--tiled", true, set_tiled},
    {"--region", true, set_region},
    {"--model", true, set_model},
    {"--sigma", true, set_sigma},
    /* error budget */
    {"--quality", true, set_quality},
    {"--max-error", true, set_max_error},
    /* AOV layers and deep output */
    {"--aov", true, set_aov},
    {"--deep", false, set_deep},
    {"--deep-alpha-step", true, set_deep_alpha_step},
    /* vdb_render's options, with its meanings (vdb_render_flags.c). */
    {"--samples", true, set_spp},
    {"--fov-axis", true, haze_cli_set_fov_axis},
    {"--sigma-per-voxel", true, haze_cli_set_sigma_per_voxel},
    {"--absorb", true, haze_cli_set_absorb},
    {"--scatter", true, haze_cli_set_scatter},
    {"--cutoff", true, haze_cli_set_cutoff},
    {"--near", true, haze_cli_set_near},
    {"--far", true, haze_cli_set_far},
    {"--gain", true, haze_cli_set_gain},
    /* surfaces */
    {"--use", true, set_use},
    {"--shader", true, set_shader},
    {"--isovalue", true, set_isovalue},
    {"--surface-color", true, set_surface_color},
    /* motion blur */
    {"--velocity-grid", true, set_velocity_grid},
    {"--shutter", true, set_shutter},
    {"--fps", true, set_fps},
};
#define SCENE_FLAGS ((int)(sizeof scene_flags / sizeof scene_flags[0]))
_Static_assert(SCENE_FLAGS <= HAZE_CLI_SCENE_FLAG_COUNT, "scene_flags outgrew the args struct");

/* --max-work and --max-memory: a positive number, for memory with an optional K, M, G or T
 * (powers of 1024). NULL on success, else what was expected. */
static const char *work_limit(const char *v, bool bytes, double *out)
{
    char *end = NULL;
    double x = strtod(v, &end);
    if (bytes && end != v && end[0] != '\0' && end[1] == '\0') {
        const char *units = "KMGT", *u = strchr(units, end[0]);
        for (long k = u != NULL ? u - units + 1 : 0; k > 0; --k)
            x *= 1024.0;
        end += u != NULL;
    }
    if (end == v || *end != '\0' || !(x >= 1.0) || !isfinite(x))
        return bytes ? "a number of bytes >= 1, e.g. 8G" : "a number of samples >= 1, e.g. 1e12";
    *out = x;
    return NULL;
}

/* The index of the scene flag called name, or -1. */
static int find_scene_flag(const char *name)
{
    for (int k = 0; k < SCENE_FLAGS; ++k)
        if (strcmp(name, scene_flags[k].name) == 0)
            return k;
    return -1;
}

/* ---- The two passes ------------------------------------------------------------------------ */

/* Flags that say what to load and how to run, rather than what to render. */
typedef enum run_flag {
    RUN_OUTPUT,
    RUN_GRID,
    RUN_PNG,
    RUN_THREADS,
    RUN_STATS,
    RUN_QUIET,
    RUN_FRAMES,
    RUN_FRAME,
    RUN_SKIP_MISSING,
    RUN_SKIP_EXISTING,
    RUN_NO_OVERLAP, /* load overlap */
    RUN_MAX_WORK,   /* work limits */
    RUN_MAX_MEMORY,
    RUN_HELP,
    RUN_UP_AXIS, /* the default look's */
    RUN_EXPOSURE,
    RUN_DENSITY_SCALE,
    RUN_LIGHT, /* vdb_render's -light, and point and spot lights */
    RUN_POINT_LIGHT,
    RUN_SPOT_LIGHT,
    RUN_ROTATE, /* vdb_render's -rotate */
} run_flag;

static const struct {
    haze_cli_option option;
    run_flag kind;
} run_flags[] = {
    {{"--output", 'o', "a value"}, RUN_OUTPUT},
    {{"--grid", 0, "a value"}, RUN_GRID},
    {{"--png", 0, "a value"}, RUN_PNG},
    {{"--threads", 0, "a value"}, RUN_THREADS},
    {{"--stats", 0, NULL}, RUN_STATS},
    {{"--quiet", 0, NULL}, RUN_QUIET},
    {{"--frames", 0, "a value"}, RUN_FRAMES},
    {{"--frame", 0, "a value"}, RUN_FRAME},
    {{"--skip-missing", 0, NULL}, RUN_SKIP_MISSING},
    {{"--skip-existing", 0, NULL}, RUN_SKIP_EXISTING},
    {{"--no-overlap", 0, NULL}, RUN_NO_OVERLAP},  /* load overlap */
    {{"--max-work", 0, "a value"}, RUN_MAX_WORK}, /* work limits */
    {{"--max-memory", 0, "a value"}, RUN_MAX_MEMORY},
    {{"--help", 'h', NULL}, RUN_HELP},
    /* The default look. */
    {{"--up-axis", 0, "a value"}, RUN_UP_AXIS},
    {{"--exposure", 0, "a value"}, RUN_EXPOSURE},
    {{"--density-scale", 0, "a value"}, RUN_DENSITY_SCALE},
    /* Lights, each use one more (they replace a scene's lights). */
    {{"--light", 0, "a value"}, RUN_LIGHT},
    {{"--point-light", 0, "a value"}, RUN_POINT_LIGHT},
    {{"--spot-light", 0, "a value"}, RUN_SPOT_LIGHT},
    {{"--rotate", 0, "a value"}, RUN_ROTATE},
};
#define RUN_FLAGS ((int)(sizeof run_flags / sizeof run_flags[0]))

/* Writes a run flag's value into *args; NULL on success, else what it expected. */
static const char *set_run_flag(run_flag kind, const char *v, haze_cli_render_args *args)
{
    long threads = 0;
    switch (kind) {
    case RUN_OUTPUT:
        args->output = v;
        break;
    case RUN_GRID:
        args->grid = v;
        break;
    case RUN_PNG:
        args->png = v;
        break;
    case RUN_THREADS:
        if (!haze_cli_parse_long(v, 1, 4096, &threads))
            return "a whole number from 1 to 4096";
        args->threads = (int)threads;
        break;
    case RUN_STATS:
        args->stats = true;
        break;
    case RUN_QUIET:
        args->quiet = true;
        break;
    case RUN_FRAMES:
        args->frames = v;
        break;
    case RUN_FRAME:
        if (!haze_cli_parse_long(v, -1000000000, 1000000000, &threads))
            return "a frame number";
        args->only_frame = (int)threads;
        args->has_only_frame = true;
        break;
    case RUN_SKIP_MISSING:
        args->skip_missing = true;
        break;
    case RUN_SKIP_EXISTING:
        args->skip_existing = true;
        break;
    case RUN_NO_OVERLAP: /* load overlap */
        args->no_overlap = true;
        break;
    case RUN_MAX_WORK: /* work limits */
        return work_limit(v, false, &args->max_work);
    case RUN_MAX_MEMORY:
        return work_limit(v, true, &args->max_memory);
    case RUN_HELP:
        break;
    case RUN_UP_AXIS:
        if (strcmp(v, "y") == 0)
            args->up_axis = HAZE_CLI_UP_Y;
        else if (strcmp(v, "z") == 0)
            args->up_axis = HAZE_CLI_UP_Z;
        else
            return "y or z";
        break;
    case RUN_EXPOSURE:
        if (!haze_cli_parse_double(v, &args->exposure_ev) || fabs(args->exposure_ev) > 64.0)
            return "stops from -64 to 64";
        args->has_exposure = true;
        break;
    case RUN_LIGHT:
    case RUN_POINT_LIGHT:
    case RUN_SPOT_LIGHT: {
        if (args->light_count == HAZE_SCENE_MAX_LIGHTS)
            return "at most 16 lights";
        const haze_cli_light_flag k = kind == RUN_LIGHT         ? HAZE_CLI_LIGHT_DIRECTIONAL
                                      : kind == RUN_POINT_LIGHT ? HAZE_CLI_LIGHT_POINT
                                                                : HAZE_CLI_LIGHT_SPOT;
        const char *bad = haze_cli_parse_light(k, v, &args->lights[args->light_count]);
        if (bad != NULL)
            return bad;
        args->light_count++;
        break;
    }
    case RUN_ROTATE: {
        const char *bad = haze_cli_parse_rotate(v, args->rotate_forward, args->rotate_up);
        if (bad != NULL)
            return bad;
        args->has_rotate = true;
        break;
    }
    case RUN_DENSITY_SCALE:
        if (!haze_cli_parse_double(v, &args->density_scale) || !(args->density_scale > 0.0))
            return "a positive factor";
        break;
    }
    return NULL;
}

/* Flags that set one thing two ways: an error naming both, as neither may silently win. */
static bool conflict(const haze_cli_render_args *args)
{
    static const char *const pairs[][2] = {
        {"--fov", "--focal"},
        {"--fov", "--ortho"},
        {"--focal", "--ortho"},
        {"--aperture", "--ortho"},
        {"--spp", "--samples"},
        {"--sigma", "--sigma-per-voxel"},
        {"--sigma", "--absorb"},
        {"--sigma", "--scatter"},
        {"--sigma-per-voxel", "--absorb"},
        {"--sigma-per-voxel", "--scatter"},
        {"--t-min", "--cutoff"},
        {"--fov-axis", "--focal"},
    };
    /* --rotate sets the view direction and up, as vdb_render's -rotate does without -lookat. */
    static const char *const with_rotate[] = {"--lookat", "--up"};
    for (int i = 0; i < 2 && args->has_rotate; ++i)
        if (haze_cli_render_given(args, with_rotate[i])) {
            fprintf(stderr, "haze render: --rotate and %s conflict: give one of them\n",
                    with_rotate[i]);
            return true;
        }
    const char *near = haze_cli_render_flag(args, "--near"),
               *far = haze_cli_render_flag(args, "--far");
    if (near != NULL && far != NULL && !(strtod(far, NULL) > strtod(near, NULL))) {
        fprintf(stderr, "haze render: --far %s must be beyond --near %s\n", far, near);
        return true;
    }
    for (size_t i = 0; i < sizeof pairs / sizeof pairs[0]; ++i)
        if (haze_cli_render_given(args, pairs[i][0]) && haze_cli_render_given(args, pairs[i][1])) {
            fprintf(stderr, "haze render: %s and %s conflict: give one of them\n", pairs[i][0],
                    pairs[i][1]);
            return true;
        }
    if (haze_cli_render_given(args, "--fov-axis") && !haze_cli_render_given(args, "--fov")) {
        fprintf(stderr, "haze render: --fov-axis says how to read --fov: give --fov too\n");
        return true;
    }
    return false;
}

int haze_cli_render_parse(int argc, char **argv, haze_scene *scratch, haze_cli_render_args *args)
{
    memset(args, 0, sizeof *args);
    args->density_scale = 1.0;
    haze_scene_defaults(scratch);
    /* One table for getopt_long: the scene flags (at their own indices), then the run flags. */
    static const char *const needs_value = "a value";
    haze_cli_option table[SCENE_FLAGS + RUN_FLAGS];
    for (int k = 0; k < SCENE_FLAGS; ++k)
        table[k] = (haze_cli_option){scene_flags[k].name, 0,
                                     scene_flags[k].takes_value ? needs_value : NULL};
    for (int r = 0; r < RUN_FLAGS; ++r)
        table[SCENE_FLAGS + r] = run_flags[r].option;
    haze_cli_options p;
    haze_cli_options_begin(&p, "haze render", argc, argv, table, SCENE_FLAGS + RUN_FLAGS);
    const int half_flag = find_scene_flag("--half");
    bool half_pending = false; /* the last argument was --half */
    for (;;) {
        const char *v = "";
        const int k = haze_cli_options_next(&p, &v);
        if (k == HAZE_CLI_OPT_END)
            break;
        if (k == HAZE_CLI_OPT_ERROR)
            return 2;
        if (k == HAZE_CLI_OPT_OPERAND) {
            /* --half alone means color; a half mode right after it is its value. */
            if (half_pending && !p.scanned && haze_exr_half_parse(v) >= 0) {
                (void)set_half(scratch, v);
                args->scene_flags[half_flag] = v;
                half_pending = false;
                continue;
            }
            if (args->input != NULL) {
                fprintf(stderr, "haze render: more than one input given ('%s')\n", v);
                return 2;
            }
            args->input = v;
            half_pending = false;
            continue;
        }
        half_pending = k == half_flag;
        const char *expected = NULL;
        if (k < SCENE_FLAGS) {
            expected = scene_flags[k].set(scratch, v);
            args->scene_flags[k] = v;
        } else if (run_flags[k - SCENE_FLAGS].kind == RUN_HELP) {
            usage(stdout);
            return 0;
        } else {
            expected = set_run_flag(run_flags[k - SCENE_FLAGS].kind, v, args);
        }
        if (expected != NULL) {
            fprintf(stderr, "haze render: %s '%s': expected %s\n", table[k].name, v, expected);
            return 2;
        }
    }
    if (conflict(args))
        return 2;
    if (args->input == NULL || args->output == NULL) {
        fprintf(stderr,
                "haze render: %s (usage: haze render FILE.vdb -o OUT.exr; haze render --help)\n",
                args->input == NULL ? "no input given" : "no output given: -o OUT.exr");
        return 2;
    }
    return -1;
}

static const char *flag_value(const haze_cli_render_args *args, const char *flag)
{
    for (int k = 0; k < SCENE_FLAGS; ++k)
        if (strcmp(scene_flags[k].name, flag) == 0)
            return args->scene_flags[k];
    return NULL;
}

bool haze_cli_render_given(const haze_cli_render_args *args, const char *flag)
{
    return flag_value(args, flag) != NULL;
}

const char *haze_cli_render_flag(const haze_cli_render_args *args, const char *name)
{
    return flag_value(args, name);
}

void haze_cli_render_apply(const haze_cli_render_args *args, haze_scene *scene)
{
    for (int k = 0; k < SCENE_FLAGS; ++k)
        if (args->scene_flags[k] != NULL)
            (void)scene_flags[k].set(scene, args->scene_flags[k]); /* checked while parsing */
    haze_cli_vdb_render_combine(scene, flag_value(args, "--fov-axis"), flag_value(args, "--absorb"),
                                flag_value(args, "--scatter"));
    if (args->light_count > 0) { /* the flags' lights replace the scene's */
        memcpy(scene->lights, args->lights, (size_t)args->light_count * sizeof args->lights[0]);
        scene->light_count = args->light_count;
    }
}

bool haze_cli_render_flag_given(const haze_cli_render_args *args, const char *name)
{
    for (int k = 0; k < SCENE_FLAGS; ++k)
        if (strcmp(scene_flags[k].name, name) == 0)
            return args->scene_flags[k] != NULL;
    return false;
}
