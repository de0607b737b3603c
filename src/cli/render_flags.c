/* haze render's flags: one table of the flags that change the scene (their setters by concept,
 * scene_flags.h; the usage text in render_usage.c), and the two passes over it (check while
 * parsing, apply after loading). */
#include "render_flags.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "look.h"
#include "options.h"
#include "scene_flags.h"
#include "vdb_render_flags.h"

/* ---- Scene flags: each writes its value into the scene, or returns what it expected ------- */

typedef const char *(*scene_flag_fn)(haze_scene *s, const char *v);

/* Applied in this order after the scene is loaded. */
static const struct scene_flag {
    const char *name;
    bool takes_value;
    scene_flag_fn set;
} scene_flags[] = {
    {"--res", true, haze_cli_set_res},
    {"--fov", true, haze_cli_set_fov},
    {"--focal", true, haze_cli_set_focal},
    {"--aperture", true, haze_cli_set_aperture},
    {"--ortho", true, haze_cli_set_ortho},
    {"--eye", true, haze_cli_set_eye},
    {"--lookat", true, haze_cli_set_lookat},
    {"--up", true, haze_cli_set_up},
    {"--spp", true, haze_cli_set_spp},
    {"--seed", true, haze_cli_set_seed},
    {"--step", true, haze_cli_set_step},
    {"--traversal", true, haze_cli_set_traversal},
    {"--filter", true, haze_cli_set_filter},
    {"--t-min", true, haze_cli_set_t_min},
    {"--z-alpha", true, haze_cli_set_z_alpha},
    {"--estimator", true, haze_cli_set_estimator},
    {"--reference-subdivisions", true, haze_cli_set_subdivisions},
    {"--shadow-estimator", true, haze_cli_set_shadow_estimator},
    {"--shadows", true, haze_cli_set_shadows},
    {"--light-cache-factor", true, haze_cli_set_cache_factor},
    {"--compositing", true, haze_cli_set_compositing},
    {"--shadow-step", true, haze_cli_set_shadow_step},
    {"--scatter-step", true, haze_cli_set_scatter_step},
    {"--pixel-center", false, haze_cli_set_pixel_center},
    {"--half", false, haze_cli_set_half}, /* takes color|all|none when one follows */
    /* output flags */
    {"--compression", true, haze_cli_set_compression},
    {"--tiled", true, haze_cli_set_tiled},
    {"--region", true, haze_cli_set_region},
    {"--model", true, haze_cli_set_model},
    {"--sigma", true, haze_cli_set_sigma},
    /* error budget */
    {"--quality", true, haze_cli_set_quality},
    {"--max-error", true, haze_cli_set_max_error},
    /* AOV layers and deep output */
    {"--aov", true, haze_cli_set_aov},
    {"--deep", false, haze_cli_set_deep},
    {"--deep-alpha-step", true, haze_cli_set_deep_alpha_step},
    /* vdb_render's options, with its meanings (vdb_render_flags.c). */
    {"--samples", true, haze_cli_set_spp},
    {"--fov-axis", true, haze_cli_set_fov_axis},
    {"--sigma-per-voxel", true, haze_cli_set_sigma_per_voxel},
    {"--absorb", true, haze_cli_set_absorb},
    {"--scatter", true, haze_cli_set_scatter},
    {"--cutoff", true, haze_cli_set_cutoff},
    {"--near", true, haze_cli_set_near},
    {"--far", true, haze_cli_set_far},
    {"--gain", true, haze_cli_set_gain},
    /* surfaces */
    {"--use", true, haze_cli_set_use},
    {"--shader", true, haze_cli_set_shader},
    {"--isovalue", true, haze_cli_set_isovalue},
    {"--surface-color", true, haze_cli_set_surface_color},
    /* motion blur */
    {"--velocity-grid", true, haze_cli_set_velocity_grid},
    {"--shutter", true, haze_cli_set_shutter},
    {"--fps", true, haze_cli_set_fps},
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
                (void)haze_cli_set_half(scratch, v);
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
            haze_cli_render_usage(stdout);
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
