/* haze render FILE.vdb -o OUT.exr [flags]: parse flags, load, render, write. No rendering logic. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "haze/blackbody.h"
#include "haze/camera.h"
#include "haze/exr.h"
#include "haze/image.h"
#include "haze/render.h"
#include "haze/scene.h"
#include "haze_bridge.h"

static void usage(FILE *out)
{
    fputs("usage: haze render FILE.vdb -o OUT.exr [options]\n"
          "  --grid NAME            density grid (default: 'density', else the first scalar grid)\n"
          "  --res WxH              image size (default 640x360)\n"
          "  --spp N                rays per pixel (default 1)\n"
          "  --step VOXELS          march step in voxels (default 0.5)\n"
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

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static bool parse_vec3(const char *s, double v[3])
{
    char *end = NULL;
    const char *p = s;
    for (int a = 0; a < 3; ++a) {
        v[a] = strtod(p, &end);
        if (end == p || !isfinite(v[a]))
            return false;
        if (a < 2) {
            if (*end != ',')
                return false;
            p = end + 1;
        }
    }
    return *end == '\0';
}

static bool parse_int(const char *s, long lo, long hi, long *out)
{
    char *end = NULL;
    const long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || v < lo || v > hi)
        return false;
    *out = v;
    return true;
}

typedef struct progress_state {
    double t0;
    atomic_int last_percent;
} progress_state;

static void print_progress(void *ctx, int64_t done, int64_t total)
{
    progress_state *p = ctx;
    const int percent = (int)(100 * done / (total > 0 ? total : 1));
    int last = atomic_load(&p->last_percent);
    /* One thread prints each new percentage. */
    if (percent <= last || !atomic_compare_exchange_strong(&p->last_percent, &last, percent))
        return;
    const double elapsed = now_s() - p->t0;
    const double eta = done > 0 ? elapsed * (double)(total - done) / (double)done : 0.0;
    char bar[41];
    for (int i = 0; i < 40; ++i)
        bar[i] = i < percent * 40 / 100 ? '#' : ' ';
    bar[40] = '\0';
    fprintf(stderr, "\rrender [%s] %3d%%  ETA %5.1fs ", bar, percent, eta);
    if (percent == 100)
        fputc('\n', stderr);
    fflush(stderr);
}

static double mean_voxel_size(const haze_tree *t)
{
    double sum = 0.0;
    for (int c = 0; c < 3; ++c)
        sum += sqrt(t->index_to_world[0][c] * t->index_to_world[0][c] +
                    t->index_to_world[1][c] * t->index_to_world[1][c] +
                    t->index_to_world[2][c] * t->index_to_world[2][c]);
    return sum / 3.0;
}

/* World bounds of the active index box (voxel centers), else of the data box. */
static bool active_world_bbox(const haze_tree *t, double lo[3], double hi[3])
{
    return haze_ibox_world_bounds(t->index_to_world, &t->active_bbox, lo, hi) ||
           haze_ibox_world_bounds(t->index_to_world, &t->data_bbox, lo, hi);
}

/* A scene's relative volume path: beside the scene file, else in the folder `volumes` beside the
 * haze executable (where the build writes the generated volumes). */
static bool resolve_volume(const haze_scene *scene, char *out, size_t n, haze_error *err)
{
    const char *file = scene->volume.file;
    if (file[0] == '/') {
        snprintf(out, n, "%s", file);
        return true;
    }
    if (snprintf(out, n, "%s/%s", scene->dir, file) < (int)n && access(out, F_OK) == 0)
        return true;
    char exe[HAZE_SCENE_PATH_SIZE];
    const ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len > 0) {
        exe[len] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash != NULL) {
            *slash = '\0';
            char alt[2 * HAZE_SCENE_PATH_SIZE + 16];
            snprintf(alt, sizeof alt, "%s/volumes/%s", exe, file);
            if (strlen(alt) < n && access(alt, F_OK) == 0) {
                snprintf(out, n, "%s", alt);
                return true;
            }
        }
    }
    haze_fail(err, HAZE_ERR_IO,
              "%s: volume.file: '%s' is neither beside the scene nor among the generated volumes "
              "(build/volumes)",
              scene->path, file);
    return false;
}

static void attr_string(haze_attr *a, const char *name, const char *value)
{
    memset(a, 0, sizeof *a);
    snprintf(a->name, sizeof a->name, "%s", name);
    a->type = HAZE_ATTR_STRING;
    snprintf(a->v.s, sizeof a->v.s, "%s", value);
}

static void attr_float(haze_attr *a, const char *name, float value)
{
    memset(a, 0, sizeof *a);
    snprintf(a->name, sizeof a->name, "%s", name);
    a->type = HAZE_ATTR_FLOAT;
    a->v.f = value;
}

/* Loads a second grid of the volume file (temperature, emission; with color, the vec3 color grid
 * into out[0..2]) under the scene's placement; its read and conversion times are added to *ls,
 * its wall time to *load_s. */
static haze_status load_extra_grid(const char *path, const char *grid, bool color,
                                   const haze_scene *scene, const haze_executor *ex,
                                   haze_tree **out, haze_vdb_load_stats *ls, double *load_s,
                                   haze_error *err)
{
    const double t0 = now_s();
    haze_vdb_load_stats gs = {0};
    haze_status s = color ? haze_vdb_load_color(path, grid, ex, out, &gs, err)
                          : haze_vdb_load(path, grid, ex, out, &gs, err);
    for (int c = 0; c < (color ? 3 : 1) && s == HAZE_OK; ++c)
        s = haze_tree_place(out[c], (const double(*)[4])scene->volume.placement, err);
    ls->read_s += gs.read_s;
    ls->convert_s += gs.convert_s;
    *load_s += now_s() - t0;
    return s;
}

int haze_cmd_render(int argc, char **argv)
{
    const char *input = NULL, *output = NULL, *grid = NULL, *png = NULL;
    long threads = 0, spp = 1, width = 640, height = 360;
    unsigned long long seed = 0;
    bool stats = false, quiet = false, half = false;
    bool have_eye = false, have_lookat = false, have_up = false, have_sigma = false;
    bool have_res = false, have_spp = false, have_seed = false, have_fov = false;
    bool have_focal = false, have_aperture = false, have_model = false;
    double eye[3], lookat[3], up[3] = {0, 1, 0}, sigma = 0.0;
    double fov = 40.0, focal = 0.0, aperture = 0.0, ortho = 0.0;
    /* Flags override the scene: each one that is given is applied on top of it below. */
    haze_render_options ro = HAZE_RENDER_OPTIONS_DEFAULT;
    bool have_step = false, have_traversal = false, have_filter = false, have_tmin = false;
    bool have_zalpha = false, have_estimator = false, have_subdiv = false, have_shadows = false;
    bool have_cache_factor = false, have_compositing = false, have_shadow_est = false;
    double shadow_step = 0.0, scatter_step = -1.0;
    bool pixel_center = false;
    haze_material mat = HAZE_MATERIAL_DEFAULT;

    for (int i = 1; i < argc; ++i) {
        const char *f = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define NEED_VALUE()                                                                               \
    do {                                                                                           \
        if (v == NULL) {                                                                           \
            fprintf(stderr, "haze render: %s needs a value\n", f);                                 \
            return 2;                                                                              \
        }                                                                                          \
        ++i;                                                                                       \
    } while (0)
#define BAD_VALUE(what)                                                                            \
    do {                                                                                           \
        fprintf(stderr, "haze render: %s '%s': expected %s\n", f, v, what);                        \
        return 2;                                                                                  \
    } while (0)
        if (strcmp(f, "-o") == 0 || strcmp(f, "--output") == 0) {
            NEED_VALUE();
            output = v;
        } else if (strcmp(f, "--grid") == 0) {
            NEED_VALUE();
            grid = v;
        } else if (strcmp(f, "--png") == 0) {
            NEED_VALUE();
            png = v;
        } else if (strcmp(f, "--res") == 0) {
            NEED_VALUE();
            char *x = strchr(v, 'x');
            char wbuf[32];
            if (x == NULL || (size_t)(x - v) >= sizeof wbuf)
                BAD_VALUE("WxH, e.g. 1280x720");
            memcpy(wbuf, v, (size_t)(x - v));
            wbuf[x - v] = '\0';
            if (!parse_int(wbuf, 1, HAZE_IMAGE_MAX_SIDE, &width) ||
                !parse_int(x + 1, 1, HAZE_IMAGE_MAX_SIDE, &height))
                BAD_VALUE("WxH with sides from 1 to 65536");
            have_res = true;
        } else if (strcmp(f, "--spp") == 0) {
            NEED_VALUE();
            if (!parse_int(v, 1, 1 << 20, &spp))
                BAD_VALUE("a whole number from 1 to 1048576");
            have_spp = true;
        } else if (strcmp(f, "--step") == 0) {
            NEED_VALUE();
            if (!haze_cli_parse_double(v, &ro.integrate.step_voxels) ||
                !(ro.integrate.step_voxels > 0.0))
                BAD_VALUE("a positive number of voxels");
            have_step = true;
        } else if (strcmp(f, "--traversal") == 0) {
            NEED_VALUE();
            if (strcmp(v, "sparse") == 0)
                ro.integrate.traversal = HAZE_TRAVERSAL_SPARSE;
            else if (strcmp(v, "dense") == 0)
                ro.integrate.traversal = HAZE_TRAVERSAL_DENSE;
            else
                BAD_VALUE("sparse or dense");
            have_traversal = true;
        } else if (strcmp(f, "--estimator") == 0) {
            NEED_VALUE();
            const int e = haze_estimator_parse(v);
            if (e < 0)
                BAD_VALUE("march, exact, ratio or reference");
            ro.integrate.estimator = (haze_estimator)e;
            have_estimator = true;
        } else if (strcmp(f, "--shadow-estimator") == 0) {
            NEED_VALUE();
            const int e = haze_estimator_parse(v);
            if (e < 0)
                BAD_VALUE("march, exact, ratio or reference");
            ro.integrate.shadow_estimator = e + 1;
            have_shadow_est = true;
        } else if (strcmp(f, "--reference-subdivisions") == 0) {
            NEED_VALUE();
            long n = 0;
            if (!parse_int(v, 1, 256, &n))
                BAD_VALUE("a whole number from 1 to 256");
            ro.integrate.reference_subdivisions = (int)n;
            have_subdiv = true;
        } else if (strcmp(f, "--shadows") == 0) {
            NEED_VALUE();
            if (strcmp(v, "marched") == 0)
                ro.shadows = HAZE_SHADOWS_MARCHED;
            else if (strcmp(v, "cached") == 0)
                ro.shadows = HAZE_SHADOWS_CACHED;
            else
                BAD_VALUE("marched or cached");
            have_shadows = true;
        } else if (strcmp(f, "--light-cache-factor") == 0) {
            NEED_VALUE();
            long n = 0;
            if (!parse_int(v, 1, 64, &n))
                BAD_VALUE("a whole number from 1 to 64");
            ro.light_cache_factor = (int)n;
            have_cache_factor = true;
        } else if (strcmp(f, "--shadow-step") == 0) {
            NEED_VALUE();
            if (!haze_cli_parse_double(v, &shadow_step) || !(shadow_step > 0.0))
                BAD_VALUE("a positive number of voxels");
        } else if (strcmp(f, "--scatter-step") == 0) {
            NEED_VALUE();
            if (!haze_cli_parse_double(v, &scatter_step) || !(scatter_step >= 0.0) ||
                !isfinite(scatter_step))
                BAD_VALUE("a number of voxels >= 0");
        } else if (strcmp(f, "--pixel-center") == 0) {
            pixel_center = true;
        } else if (strcmp(f, "--compositing") == 0) {
            NEED_VALUE();
            if (strcmp(v, "front_to_back") == 0)
                ro.integrate.compositing = HAZE_COMPOSITE_FRONT_TO_BACK;
            else if (strcmp(v, "back_to_front") == 0)
                ro.integrate.compositing = HAZE_COMPOSITE_BACK_TO_FRONT;
            else
                BAD_VALUE("front_to_back or back_to_front");
            have_compositing = true;
        } else if (strcmp(f, "--filter") == 0) {
            NEED_VALUE();
            if (strcmp(v, "trilinear") == 0)
                ro.integrate.filter = HAZE_FILTER_TRILINEAR;
            else if (strcmp(v, "nearest") == 0)
                ro.integrate.filter = HAZE_FILTER_NEAREST;
            else if (strcmp(v, "tricubic") == 0)
                ro.integrate.filter = HAZE_FILTER_TRICUBIC;
            else
                BAD_VALUE("trilinear, nearest or tricubic");
            have_filter = true;
        } else if (strcmp(f, "--threads") == 0) {
            NEED_VALUE();
            if (!parse_int(v, 1, 4096, &threads))
                BAD_VALUE("a whole number from 1 to 4096");
        } else if (strcmp(f, "--seed") == 0) {
            NEED_VALUE();
            char *end = NULL;
            seed = strtoull(v, &end, 10);
            if (end == v || *end != '\0')
                BAD_VALUE("a whole number");
            have_seed = true;
        } else if (strcmp(f, "--eye") == 0) {
            NEED_VALUE();
            if (!parse_vec3(v, eye))
                BAD_VALUE("X,Y,Z");
            have_eye = true;
        } else if (strcmp(f, "--lookat") == 0) {
            NEED_VALUE();
            if (!parse_vec3(v, lookat))
                BAD_VALUE("X,Y,Z");
            have_lookat = true;
        } else if (strcmp(f, "--up") == 0) {
            NEED_VALUE();
            if (!parse_vec3(v, up))
                BAD_VALUE("X,Y,Z");
            have_up = true;
        } else if (strcmp(f, "--fov") == 0) {
            NEED_VALUE();
            if (!haze_cli_parse_double(v, &fov) || !(fov > 0.0 && fov < 180.0))
                BAD_VALUE("degrees in (0, 180)");
            have_fov = true;
        } else if (strcmp(f, "--focal") == 0) {
            NEED_VALUE();
            if (!haze_cli_parse_double(v, &focal) || !(focal > 0.0))
                BAD_VALUE("a positive focal length in mm");
            have_focal = true;
        } else if (strcmp(f, "--aperture") == 0) {
            NEED_VALUE();
            if (!haze_cli_parse_double(v, &aperture) || !(aperture > 0.0))
                BAD_VALUE("a positive film width in mm");
            have_aperture = true;
        } else if (strcmp(f, "--ortho") == 0) {
            NEED_VALUE();
            if (!haze_cli_parse_double(v, &ortho) || !(ortho > 0.0))
                BAD_VALUE("a positive frame width in world units");
        } else if (strcmp(f, "--model") == 0) {
            NEED_VALUE();
            const int m = haze_model_parse(v);
            if (m < 0)
                BAD_VALUE("absorption, emission_absorption or single_scatter");
            mat.model = (haze_model)m;
            have_model = true;
        } else if (strcmp(f, "--sigma") == 0) {
            NEED_VALUE();
            if (!haze_cli_parse_double(v, &sigma) || !(sigma > 0.0))
                BAD_VALUE("a positive extinction");
            have_sigma = true;
        } else if (strcmp(f, "--t-min") == 0) {
            NEED_VALUE();
            if (!haze_cli_parse_double(v, &ro.integrate.t_min) ||
                !(ro.integrate.t_min >= 0.0 && ro.integrate.t_min < 1.0))
                BAD_VALUE("a transmittance in [0, 1)");
            have_tmin = true;
        } else if (strcmp(f, "--z-alpha") == 0) {
            NEED_VALUE();
            if (!haze_cli_parse_double(v, &ro.integrate.z_alpha) ||
                !(ro.integrate.z_alpha > 0.0 && ro.integrate.z_alpha <= 1.0))
                BAD_VALUE("an alpha in (0, 1]");
            have_zalpha = true;
        } else if (strcmp(f, "--half") == 0) {
            half = true;
        } else if (strcmp(f, "--stats") == 0) {
            stats = true;
        } else if (strcmp(f, "--quiet") == 0) {
            quiet = true;
        } else if (strcmp(f, "--help") == 0 || strcmp(f, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (f[0] == '-' && f[1] != '\0') {
            fprintf(stderr, "haze render: unknown option '%s'\n", f);
            return 2;
        } else if (input == NULL) {
            input = f;
        } else {
            fprintf(stderr, "haze render: more than one input given ('%s')\n", f);
            return 2;
        }
#undef NEED_VALUE
#undef BAD_VALUE
    }
    if (input == NULL || output == NULL) {
        usage(stderr);
        return 2;
    }
    haze_error err = {0};
    haze_tree *tree = NULL, *temperature = NULL, *emission = NULL, *color[3] = {NULL, NULL, NULL};
    haze_blackbody_table *bb = NULL;
    haze_image *img = NULL;
    int code = 1;
    const haze_executor ex = haze_tbb_executor((int)threads);

    /* The base: a scene file, or defaults around a .vdb. */
    static haze_scene scene; /* large (paths); one render per process */
    const size_t len = strlen(input);
    char volume_path[HAZE_SCENE_PATH_SIZE];
    if (len >= 5 && strcmp(input + len - 5, ".json") == 0) {
        if (haze_scene_load(input, &scene, &err) != HAZE_OK)
            goto fail;
        if (!resolve_volume(&scene, volume_path, sizeof volume_path, &err))
            goto fail;
    } else {
        haze_scene_defaults(&scene);
        snprintf(volume_path, sizeof volume_path, "%s", input);
    }
    if (grid == NULL && scene.volume.density_grid[0] != '\0')
        grid = scene.volume.density_grid;
    haze_camera_desc cd = scene.camera;
    if (have_res) {
        cd.width = (int)width;
        cd.height = (int)height;
    }
    if (have_fov) {
        cd.fov_y_deg = fov;
        cd.focal_mm = 0.0;
    }
    if (have_focal)
        cd.focal_mm = focal;
    if (have_aperture)
        cd.aperture_mm = aperture;
    if (ortho > 0.0) {
        cd.projection = HAZE_PROJECTION_ORTHOGRAPHIC;
        cd.ortho_width = ortho;
    }
    if (have_eye)
        memcpy(cd.eye, eye, sizeof eye);
    if (have_lookat)
        memcpy(cd.lookat, lookat, sizeof lookat);
    if (have_up)
        memcpy(cd.up, up, sizeof up);
    haze_render_options rs = scene.render;
    if (have_spp)
        rs.spp = (int)spp;
    if (have_seed)
        rs.seed = seed;
    if (have_step)
        rs.integrate.step_voxels = ro.integrate.step_voxels;
    if (have_traversal)
        rs.integrate.traversal = ro.integrate.traversal;
    if (have_filter)
        rs.integrate.filter = ro.integrate.filter;
    if (have_tmin)
        rs.integrate.t_min = ro.integrate.t_min;
    if (have_zalpha)
        rs.integrate.z_alpha = ro.integrate.z_alpha;
    if (have_estimator)
        rs.integrate.estimator = ro.integrate.estimator;
    if (have_subdiv)
        rs.integrate.reference_subdivisions = ro.integrate.reference_subdivisions;
    if (have_shadow_est)
        rs.integrate.shadow_estimator = ro.integrate.shadow_estimator;
    if (have_shadows)
        rs.shadows = ro.shadows;
    if (have_cache_factor)
        rs.light_cache_factor = ro.light_cache_factor;
    if (have_compositing)
        rs.integrate.compositing = ro.integrate.compositing;
    if (shadow_step > 0.0)
        scene.shadow_step_voxels = shadow_step;
    if (scatter_step >= 0.0)
        rs.integrate.scatter_step_voxels = scatter_step;
    if (pixel_center)
        rs.pixel_center = 1;
    ro = rs;
    spp = ro.spp;
    seed = ro.seed;
    half = half || scene.half;
    haze_material sm = scene.material;
    if (have_model)
        sm.model = mat.model;

    /* Load. */
    const double t_load = now_s();
    haze_vdb_load_stats ls = {0};
    if (haze_vdb_load(volume_path, grid, &ex, &tree, &ls, &err) != HAZE_OK)
        goto fail;
    if (haze_tree_place(tree, (const double(*)[4])scene.volume.placement, &err) != HAZE_OK) {
        char msg[HAZE_ERROR_MESSAGE_SIZE];
        snprintf(msg, sizeof msg, "%s", err.message);
        haze_fail(&err, HAZE_ERR_INVALID_ARG, "%s: volume.placement: %s", input, msg);
        goto fail;
    }
    double load_s = now_s() - t_load, extra_load_s = 0.0;

    /* Camera: given, or framed around the active box. */
    double lo[3], hi[3];
    if (!active_world_bbox(tree, lo, hi)) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = -1.0;
            hi[a] = 1.0;
        }
    }
    if (haze_camera_frame_bbox(&cd, lo, hi, &err) != HAZE_OK)
        goto fail;
    haze_camera cam;
    if (haze_camera_init(&cam, &cd, &err) != HAZE_OK)
        goto fail;

    /* Material: sigma per world unit, from a flag, the scene, or per voxel length. */
    mat = sm;
    if (have_sigma)
        mat.sigma = sigma;
    else if (scene.sigma_per_voxel)
        mat.sigma = sm.sigma / mean_voxel_size(tree);
    if (mat.model == HAZE_MODEL_SINGLE_SCATTER && scene.light_count == 0) {
        haze_fail(&err, HAZE_ERR_INVALID_ARG,
                  "%s: --model single_scatter needs lights: give them in a scene file", input);
        goto fail;
    }
    if (mat.model == HAZE_MODEL_TRANSFER_FUNCTION && !scene.has_transfer) {
        haze_fail(&err, HAZE_ERR_INVALID_ARG,
                  "%s: --model transfer_function needs a transfer function: give it in a scene "
                  "file",
                  input);
        goto fail;
    }
    /* Fire: the temperature grid, only when the scene names it and the model emits. */
    const bool fire =
        scene.volume.temperature_grid[0] != '\0' && mat.fire.intensity > 0.0 &&
        (mat.model == HAZE_MODEL_EMISSION_ABSORPTION || mat.model == HAZE_MODEL_SINGLE_SCATTER);
    if (fire) {
        if (load_extra_grid(volume_path, scene.volume.temperature_grid, false, &scene, &ex,
                            &temperature, &ls, &extra_load_s, &err) != HAZE_OK)
            goto fail;
        bb = malloc(sizeof *bb);
        if (bb == NULL) {
            haze_fail(&err, HAZE_ERR_OUT_OF_MEMORY, "out of memory");
            goto fail;
        }
        haze_blackbody_table_init(bb);
    }
    /* The emission grid, likewise. */
    const bool emit_grid =
        scene.volume.emission_grid[0] != '\0' && mat.emission_scale > 0.0 &&
        (mat.model == HAZE_MODEL_EMISSION_ABSORPTION || mat.model == HAZE_MODEL_SINGLE_SCATTER);
    if (emit_grid && load_extra_grid(volume_path, scene.volume.emission_grid, false, &scene, &ex,
                                     &emission, &ls, &extra_load_s, &err) != HAZE_OK)
        goto fail;
    /* The color grid: only where it tints something, with an emitting model. */
    const bool tint =
        scene.volume.color_grid[0] != '\0' &&
        (mat.model == HAZE_MODEL_EMISSION_ABSORPTION || mat.model == HAZE_MODEL_SINGLE_SCATTER);
    if (tint && load_extra_grid(volume_path, scene.volume.color_grid, true, &scene, &ex, color, &ls,
                                &extra_load_s, &err) != HAZE_OK)
        goto fail;
    haze_volume vol = {.density = tree,
                       .temperature = fire ? temperature : NULL,
                       .emission = emit_grid ? emission : NULL,
                       .blackbody = bb,
                       .transfer = scene.has_transfer ? &scene.transfer : NULL,
                       .material = mat,
                       .lights = scene.lights,
                       .light_count = scene.light_count,
                       .shadow_step_voxels = scene.shadow_step_voxels,
                       .color = {color[0], color[1], color[2]}};

    /* Render. */
    const char *names[] = {"R", "G", "B", "A", "Z"};
    if (haze_image_create(cam.width, cam.height, 5, names, &img, &err) != HAZE_OK)
        goto fail;
    progress_state prog;
    prog.t0 = now_s();
    atomic_init(&prog.last_percent, -1);
    const bool show = !quiet && isatty(STDERR_FILENO);
    haze_counters counters;
    const double t_render = now_s();
    if (haze_render(&vol, &cam, &ro, &ex, img, &counters, show ? print_progress : NULL, &prog,
                    &err) != HAZE_OK)
        goto fail;
    const double render_s = now_s() - t_render;
    load_s += extra_load_s;

    /* Write. */
    const double t_write = now_s();
    haze_attr attrs[16];
    int na = 0;
    memset(&attrs[na], 0, sizeof attrs[na]);
    snprintf(attrs[na].name, sizeof attrs[na].name, "worldToCamera");
    attrs[na].type = HAZE_ATTR_M44F;
    haze_camera_world_to_camera(&cam, attrs[na].v.m44);
    na++;
    memset(&attrs[na], 0, sizeof attrs[na]);
    snprintf(attrs[na].name, sizeof attrs[na].name, "screenWindowCenter");
    attrs[na].type = HAZE_ATTR_V2F;
    float swc[2], sww;
    haze_camera_screen_window(&cam, swc, &sww);
    attrs[na].v.v2[0] = swc[0];
    attrs[na].v.v2[1] = swc[1];
    na++;
    attr_float(&attrs[na++], "screenWindowWidth", sww);
    attr_float(&attrs[na++], "haze:fov_y_deg", (float)haze_camera_fov_y_deg(&cam));
    attr_string(&attrs[na++], "haze:projection",
                cam.projection == HAZE_PROJECTION_ORTHOGRAPHIC ? "orthographic" : "perspective");
    char buf[256];
    static const char *const filters[] = {"nearest", "trilinear", "tricubic"};
    snprintf(buf, sizeof buf,
             "%s step_voxels=%g filter=%s traversal=%s t_min=%g reference_subdivisions=%d "
             "compositing=%s shadows=%s light_cache_factor=%d shadow_step_voxels=%g "
             "shadow_estimator=%s scatter_step_voxels=%g",
             haze_estimator_name(ro.integrate.estimator), ro.integrate.step_voxels,
             filters[ro.integrate.filter],
             ro.integrate.traversal == HAZE_TRAVERSAL_DENSE ? "dense" : "sparse",
             ro.integrate.t_min,
             ro.integrate.reference_subdivisions > 0 ? ro.integrate.reference_subdivisions : 8,
             ro.integrate.compositing == HAZE_COMPOSITE_BACK_TO_FRONT ? "back_to_front"
                                                                      : "front_to_back",
             ro.shadows == HAZE_SHADOWS_CACHED ? "cached" : "marched", ro.light_cache_factor,
             vol.shadow_step_voxels,
             haze_estimator_name(ro.integrate.shadow_estimator > 0
                                     ? (haze_estimator)(ro.integrate.shadow_estimator - 1)
                                     : ro.integrate.estimator),
             ro.integrate.scatter_step_voxels);
    attr_string(&attrs[na++], "haze:estimator", buf);
    snprintf(buf, sizeof buf, "spp=%ld seed=%llu", spp, seed);
    attr_string(&attrs[na++], "haze:sampling", buf);
    snprintf(buf, sizeof buf, "%s sigma=%g per world unit", haze_model_name(mat.model), mat.sigma);
    attr_string(&attrs[na++], "haze:material", buf);
    snprintf(buf, sizeof buf, "%.180s grid '%.60s'", volume_path, tree->name);
    attr_string(&attrs[na++], "haze:volume", buf);
    snprintf(buf, sizeof buf,
             "camera-space depth where alpha first reaches %g; %g where it never does",
             ro.integrate.z_alpha, (double)HAZE_Z_FAR);
    attr_string(&attrs[na++], "haze:z", buf);
    haze_exr_options xo = HAZE_EXR_OPTIONS_DEFAULT;
    xo.half = half;
    xo.attrs = attrs;
    xo.attr_count = na;
    xo.executor = &ex;
    if (haze_exr_write(img, output, &xo, &err) != HAZE_OK)
        goto fail;
    if (png != NULL) {
        const float black[3] = {0.0f, 0.0f, 0.0f};
        if (haze_png_write(img, png, black, &err) != HAZE_OK)
            goto fail;
    }
    const double write_s = now_s() - t_write;

    if (stats) {
        struct rusage ru;
        getrusage(RUSAGE_SELF, &ru);
        fprintf(
            stderr,
            "{\"rays\":%llu,\"samples\":%llu,\"shadow_samples\":%llu,\"shadow_rays\":%llu,"
            "\"nodes_visited\":%llu,"
            "\"tile_intervals\":%llu,\"bad_samples\":%llu,\"temperature_lookups\":%llu,"
            "\"light_cache_lookups\":%llu,\"tentative_collisions\":%llu,"
            "\"emission_lookups\":%llu,\"color_lookups\":%llu,\"culled_rays\":%llu,"
            "\"estimator\":\"%s\","
            "\"load_s\":%.6f,\"read_s\":%.6f,"
            "\"convert_s\":%.6f,\"render_s\":%.6f,\"write_s\":%.6f,\"peak_rss_bytes\":%lld}\n",
            (unsigned long long)counters.rays, (unsigned long long)counters.samples,
            (unsigned long long)counters.shadow_samples, (unsigned long long)counters.shadow_rays,
            (unsigned long long)counters.nodes_visited, (unsigned long long)counters.tile_intervals,
            (unsigned long long)counters.bad_samples,
            (unsigned long long)counters.temperature_lookups,
            (unsigned long long)counters.light_cache_lookups,
            (unsigned long long)counters.tentative, (unsigned long long)counters.emission_lookups,
            (unsigned long long)counters.color_lookups, (unsigned long long)counters.culled_rays,
            haze_estimator_name(ro.integrate.estimator), load_s, ls.read_s, ls.convert_s, render_s,
            write_s, (long long)ru.ru_maxrss * 1024);
    }
    code = 0;
fail:
    if (code != 0)
        fprintf(stderr, "haze: %s\n", err.message);
    haze_image_destroy(img);
    haze_tree_destroy(tree);
    haze_tree_destroy(temperature);
    haze_tree_destroy(emission);
    for (int c = 0; c < 3; ++c)
        haze_tree_destroy(color[c]);
    free(bb);
    return code;
}
