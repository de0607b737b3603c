/* haze render FILE.vdb -o OUT.exr [flags]: parse flags, load, render, write. No rendering logic. */
#define _POSIX_C_SOURCE 200809L
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "haze/deep.h"
#include "haze/exr.h"
#include "haze/exr_deep.h"
#include "haze/image.h"
#include "haze/light_cache.h"
#include "haze/render.h"
#include "haze/work_estimate.h"
#include "look.h"
#include "output_set.h"
#include "parallel_time.h"
#include "render_budget.h"
#include "render_flags.h"
#include "render_layers.h"
#include "render_load.h"
#include "render_output.h"
#include "render_prefetch.h"
#include "render_sequence.h"
#include "signals.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* The progress bar on stderr (a terminal). Workers report work done in any order; one of them at
 * a time draws the furthest report so far, and a report that finds another one drawing leaves
 * its count for the next (or for progress_finish), so the bar never goes backwards. */
typedef struct progress_state {
    double t0;
    int last_percent; /* drawn, under busy */
    atomic_flag busy;
    atomic_llong done; /* the furthest report */
    int64_t total;
} progress_state;

static void draw_progress(progress_state *p, long long done)
{
    const int percent = (int)(100 * done / (p->total > 0 ? p->total : 1));
    if (percent <= p->last_percent)
        return;
    p->last_percent = percent;
    const double elapsed = now_s() - p->t0;
    const double eta = done > 0 ? elapsed * (double)(p->total - done) / (double)done : 0.0;
    char bar[41];
    for (int i = 0; i < 40; ++i)
        bar[i] = i < percent * 40 / 100 ? '#' : ' ';
    bar[40] = '\0';
    fprintf(stderr, "\rrender [%s] %3d%%  ETA %5.1fs ", bar, percent, eta);
    if (percent == 100)
        fputc('\n', stderr);
    fflush(stderr);
}

static void print_progress(void *ctx, int64_t done, int64_t total)
{
    progress_state *p = ctx;
    long long seen = atomic_load(&p->done);
    while (done > seen && !atomic_compare_exchange_weak(&p->done, &seen, (long long)done)) {
    }
    if (atomic_flag_test_and_set(&p->busy))
        return;
    p->total = total;
    draw_progress(p, atomic_load(&p->done));
    atomic_flag_clear(&p->busy);
}

/* After the render, on this thread alone: draws the last report if a worker could not. */
static void progress_finish(progress_state *p)
{
    if (p->total > 0)
        draw_progress(p, atomic_load(&p->done));
}

/* -o's type, from its extension (any case). */
typedef enum output_type { OUTPUT_UNKNOWN, OUTPUT_EXR, OUTPUT_PNG } output_type;

static output_type output_type_of(const char *path)
{
    const char *dot = strrchr(path, '.');
    if (dot == NULL || strchr(dot, '/') != NULL)
        return OUTPUT_UNKNOWN;
    return strcasecmp(dot, ".exr") == 0
               ? OUTPUT_EXR
               : (strcasecmp(dot, ".png") == 0 ? OUTPUT_PNG : OUTPUT_UNKNOWN);
}

/* Usage errors of the output: -o's type, EXR-only flags on a PNG. Checked after the refusals
 * to overwrite what is not a regular file or an input (those name the bigger danger), before
 * any work. */
static haze_status check_output_flags(const haze_cli_render_args *args, const haze_scene *scene,
                                      haze_error *err)
{
    const output_type type = output_type_of(args->output);
    if (type == OUTPUT_UNKNOWN)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "-o '%s': the extension says what to write: .exr (OpenEXR) or .png "
                         "(8-bit sRGB preview)",
                         args->output);
    static const char *const exr_only[] = {"--half", "--compression", "--tiled"};
    for (int i = 0; type == OUTPUT_PNG && i < 3; ++i)
        if (haze_cli_render_flag(args, exr_only[i]) != NULL)
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "%s applies to EXR output, and -o '%s' is a PNG", exr_only[i],
                             args->output);
    /* A compression the core cannot write for these channels (Z is FLOAT unless --half all). */
    haze_error why;
    if (type == OUTPUT_EXR &&
        haze_exr_check_compression(scene->compression, scene->half != HAZE_EXR_HALF_ALL, &why) !=
            HAZE_OK) {
        const bool flag = haze_cli_render_flag(args, "--compression") != NULL;
        /* why reads "compression NAME: reason". */
        return flag ? haze_fail(err, why.status, "--%s", why.message)
                    : haze_fail(err, why.status, "%s: render.%s", scene->path, why.message);
    }
    return HAZE_OK;
}

/* A region must lie inside the final image (flags may change both): a flag's is a usage error
 * (2), a scene's a bad scene (1). Returns -1 to go on. */
static int check_region(const haze_cli_render_args *args, const haze_scene *scene)
{
    const haze_pixel_region *r = &scene->render.region;
    const int w = scene->camera.width, h = scene->camera.height;
    if (haze_pixel_region_is_whole(r) || (r->x1 <= w && r->y1 <= h))
        return -1;
    const char *flag = haze_cli_render_flag(args, "--region");
    if (flag != NULL) {
        fprintf(stderr, "haze render: --region '%s': outside the %dx%d image\n", flag, w, h);
        return 2;
    }
    fprintf(stderr, "haze: %s: render.region [%d, %d, %d, %d]: outside the %dx%d image\n",
            scene->path, r->x0, r->y0, r->x1, r->y1, w, h);
    return 1;
}

/* A light gain needs shadows that sum optical depth (march, exact, or the cache built from exact
 * rays); ratio tracking has no depth to weigh. A flag's is a usage error (2), a scene's a bad
 * scene (1). Returns -1 to go on. */
static int check_gain(const haze_cli_render_args *args, const haze_scene *scene)
{
    const haze_integrate_options *o = &scene->render.integrate;
    const int shadow = o->shadow_estimator > 0 ? o->shadow_estimator - 1 : (int)o->estimator;
    if (!(scene->light_gain > 0.0) || scene->render.shadows == HAZE_SHADOWS_CACHED ||
        shadow != HAZE_ESTIMATOR_RATIO)
        return -1;
    if (haze_cli_render_given(args, "--gain")) {
        fprintf(stderr, "haze render: --gain needs march or exact shadows, not ratio: give "
                        "--shadow-estimator march|exact\n");
        return 2;
    }
    fprintf(stderr, "haze: %s: render.light_gain needs march or exact shadows, not ratio\n",
            scene->path);
    return 1;
}

/* The PNG of a region: the whole frame, black and transparent outside the region. */
static haze_status png_frame(const haze_image *img, const haze_camera *cam,
                             const haze_pixel_region *r, haze_image **out, haze_error *err)
{
    const char *names[HAZE_IMAGE_MAX_CHANNELS];
    for (int c = 0; c < img->channel_count; ++c)
        names[c] = img->channel_names[c];
    haze_status s = haze_image_create(cam->width, cam->height, img->channel_count, names, out, err);
    for (int c = 0; c < img->channel_count && s == HAZE_OK; ++c)
        for (int y = 0; y < img->height; ++y)
            memcpy((*out)->channels[c] + (size_t)(r->y0 + y) * (size_t)cam->width + (size_t)r->x0,
                   img->channels[c] + (size_t)y * (size_t)img->width,
                   sizeof(float) * (size_t)img->width);
    return s;
}

/* Writes -o (an EXR with the header attributes, or a PNG) and the optional PNG preview into the
 * set's temporaries; haze_cli_outputs_commit makes them the files. */
static haze_status write_images(haze_cli_output_set *outputs, const haze_image *img,
                                const haze_deep_image *deep, const haze_camera *cam,
                                const haze_scene *scene, const haze_cli_look *look,
                                const haze_cli_render_args *args, const haze_cli_grids *grids,
                                const haze_budget_result *budget, const haze_executor *ex,
                                haze_error *err)
{
    const haze_pixel_region *r = &scene->render.region;
    const bool whole = haze_pixel_region_is_whole(r);
    const float black[3] = {0.0f, 0.0f, 0.0f};
    haze_status s = HAZE_OK;
    haze_image *frame = NULL; /* a region's PNG */
    if (!whole && (outputs->has_png || output_type_of(args->output) == OUTPUT_PNG))
        s = png_frame(img, cam, r, &frame, err);
    const haze_image *png = frame != NULL ? frame : img;
    if (s == HAZE_OK && output_type_of(args->output) == OUTPUT_PNG) {
        s = haze_png_write_output(png, &outputs->exr, black, err);
    } else if (s == HAZE_OK) {
        haze_attr attrs[HAZE_CLI_RENDER_ATTRS + 1 + HAZE_CLI_LAYER_ATTRS];
        haze_exr_options xo = HAZE_EXR_OPTIONS_DEFAULT;
        xo.half = scene->half;
        xo.compression = scene->compression;
        xo.tile_width = scene->tile_width;
        xo.tile_height = scene->tile_height;
        if (!whole) {
            xo.display_width = cam->width;
            xo.display_height = cam->height;
            xo.data_x = r->x0;
            xo.data_y = r->y0;
        }
        xo.attrs = attrs;
        const haze_tree *named = grids->density ? grids->density : grids->surface;
        xo.attr_count = haze_cli_render_attrs(cam, scene, args->input, named->name, budget, attrs);
        if (grids->surface != NULL)
            xo.attr_count += haze_cli_surface_attrs(&grids->surface_desc, attrs + xo.attr_count);
        if (look->lit || look->framed || look->exposed) { /* what the default look chose */
            haze_attr *a = &attrs[xo.attr_count++];
            memset(a, 0, sizeof *a);
            snprintf(a->name, sizeof a->name, "haze:look");
            a->type = HAZE_ATTR_STRING;
            haze_cli_look_describe(look, scene, a->v.s, sizeof a->v.s);
        }
        xo.attr_count += haze_cli_layers_attrs(scene, attrs + xo.attr_count);
        xo.executor = ex;
        s = deep != NULL ? haze_exr_write_deep_output(deep, &outputs->exr, &xo, err)
                         : haze_exr_write_output(img, &outputs->exr, &xo, err);
    }
    if (s == HAZE_OK && outputs->has_png)
        s = haze_png_write_output(png, &outputs->png, black, err);
    haze_image_destroy(frame);
    return s == HAZE_OK ? haze_cli_outputs_commit(outputs, err) : s;
}

/* Refuses outputs that would overwrite the input, or the volume a scene reads. */
static haze_status check_inputs(const haze_cli_render_args *args, const char *volume_path,
                                haze_error *err)
{
    haze_status s = haze_cli_outputs_check_input(args, args->input, "the input of the render", err);
    if (s == HAZE_OK && volume_path != NULL)
        s = haze_cli_outputs_check_input(args, volume_path, "the volume the scene reads", err);
    return s;
}

/* What the frames of a sequence share: the next frame's load, and the budget's one choice. */
typedef struct sequence_context {
    haze_cli_prefetch prefetch;
    haze_cli_budget_choice choice;
} sequence_context;

/* One frame (or the one picture): load, render, write. ctx is the sequence's sequence_context
 * (NULL: one picture, no overlap, the budget chooses for it alone). */
static int render_frame(const haze_cli_render_args *frame_args, void *ctx)
{
    sequence_context *sc = ctx;
    haze_cli_prefetch *prefetch = sc != NULL ? &sc->prefetch : NULL;
    haze_cli_budget_choice *choice = sc != NULL ? &sc->choice : NULL;
    static haze_scene scene; /* large (paths); one frame at a time */
    const haze_cli_render_args args = *frame_args;
    haze_error err = {0};
    haze_cli_grids grids = {0};
    haze_image *img = NULL;
    haze_deep_image *deep = NULL;
    haze_cli_output_set outputs = {0};
    haze_budget_result budget = {0};
    int code = 1;
    haze_cli_signals_install();
    haze_cli_parallel_time timing; /* --stats: the CPU time inside parallel-fors */
    haze_cli_parallel_time_init(&timing, haze_tbb_executor(args.threads));
    const haze_executor ex = haze_cli_parallel_time_executor(&timing);

    /* Outputs: refuse to overwrite an input, then create the temporaries before any work. */
    char volume_path[HAZE_SCENE_PATH_SIZE];
    if (check_inputs(&args, NULL, &err) != HAZE_OK ||
        haze_cli_load_scene(&args, &scene, volume_path, sizeof volume_path, &err) != HAZE_OK ||
        check_inputs(&args, volume_path, &err) != HAZE_OK)
        goto fail;
    if (args.budget_only && (choice == NULL || scene.max_error == 0.0))
        return 0; /* a sequence's key frame, with no budget to choose */
    int region_code = check_region(&args, &scene);
    if (region_code < 0)
        region_code = check_gain(&args, &scene);
    if (region_code >= 0) {
        haze_image_destroy(img);
        return region_code;
    }
    if (!args.budget_only && haze_cli_outputs_open(&outputs, &args, &err) != HAZE_OK)
        goto fail;
    if (check_output_flags(&args, &scene, &err) != HAZE_OK) {
        code = err.status == HAZE_ERR_UNSUPPORTED &&
                       haze_cli_render_flag(&args, "--compression") == NULL
                   ? 1
                   : 2;
        goto fail;
    }

    /* Load: the grids of the scene (or of the defaults around a .vdb), with the flags on top. */
    haze_camera cam;
    haze_cli_look look;
    memset(&look, 0, sizeof look); /* a surface alone never reaches haze_cli_look_frame */
    bool overlapped = false;
    if (haze_cli_prefetch_load_density(prefetch, &args, &scene, volume_path, &ex, &grids,
                                       &overlapped, &err) != HAZE_OK ||
        haze_cli_resolve_uses(&args, &scene, volume_path, &ex, &grids, &err) != HAZE_OK ||
        (grids.density != NULL && /* a surface alone has its own default light */
         haze_cli_look_frame(&args, &scene, volume_path, grids.density, &look, &err) != HAZE_OK) ||
        haze_cli_make_camera(&args, &scene, grids.density ? grids.density : grids.surface, &cam,
                             &err) != HAZE_OK)
        goto fail;
    if (grids.density != NULL)
        haze_cli_look_light(&args, &scene, grids.density, &cam, &look);
    haze_cli_camera_motion camera_motion;
    if (haze_cli_load_material(&args, &scene, volume_path, &ex, &grids, &err) != HAZE_OK ||
        haze_cli_load_motion(&args, &scene, volume_path, &ex, &grids, &err) != HAZE_OK)
        goto fail;
    haze_cli_camera_motion_init(&args, &scene, &cam, &camera_motion);
    haze_cli_surface_finish(&scene, &cam, &grids);
    /* What no choice of the budget changes (the image and the grids) is checked before it
     * calibrates: a frame too large to hold is refused at once, not after the probe renders. */
    const haze_volume probed = haze_cli_volume(&grids, &scene);
    const double max_memory =
        args.max_memory > 0.0 ? args.max_memory : haze_work_default_max_memory();
    haze_work_estimate held;
    haze_work_estimate_compute(&probed, &cam, &scene.render, &held);
    held.memory_bytes -= held.cache_bytes;
    held.cache_bytes = 0.0;
    if (haze_work_estimate_check(&held, 0.0, max_memory, &err) != HAZE_OK)
        goto fail;
    /* The error budget chooses what the flags and the scene left open. */
    const double t_budget = now_s();
    if (choice != NULL && choice->chosen && grids.density != NULL) {
        haze_cli_budget_reuse(choice, &scene, &budget); /* the sequence's choice */
    } else {
        if (haze_cli_budget_apply(&args, &scene, &probed, &cam, &look, &ex, &budget, &err) !=
            HAZE_OK)
            goto fail;
        if (choice != NULL)
            haze_cli_budget_keep(choice, &scene, &budget);
    }
    const double budget_s = now_s() - t_budget;
    if (args.budget_only) {
        code = 0;
        goto fail; /* the key frame chose; its frame renders in its turn */
    }
    haze_volume vol = haze_cli_volume(&grids, &scene);
    if (budget.light_caches != NULL)
        vol.light_cache = (const haze_light_cache *const *)budget.light_caches;

    /* Refuse what would not finish or fit, before any pixel is allocated. */
    haze_work_estimate estimate;
    haze_work_estimate_compute(&vol, &cam, &scene.render, &estimate);
    if (haze_work_estimate_check(&estimate,
                                 args.max_work > 0.0 ? args.max_work : haze_work_default_max_work(),
                                 max_memory, &err) != HAZE_OK)
        goto fail;

    /* Render. */
    const haze_pixel_region *region = &scene.render.region;
    const bool whole = haze_pixel_region_is_whole(region);
    int aov_channels = 0;
    if (haze_cli_layers_prepare(&scene, &err) != HAZE_OK ||
        haze_cli_layers_image(&scene, whole ? cam.width : region->x1 - region->x0,
                              whole ? cam.height : region->y1 - region->y0, &img, &aov_channels,
                              &err) != HAZE_OK)
        goto fail;
    if (haze_cli_layers_deep(&scene, args.output, cam.width, cam.height, &deep, &err) != HAZE_OK) {
        if (err.status == HAZE_ERR_INVALID_ARG)
            code = 2; /* flags that do not go together */
        goto fail;
    }
    scene.render.deep = deep;
    progress_state prog = {.t0 = now_s(), .last_percent = -1, .busy = ATOMIC_FLAG_INIT};
    atomic_init(&prog.done, 0);
    const bool show = !args.quiet && isatty(STDERR_FILENO);
    haze_counters counters;
    haze_cli_render_times times = {.load_s = grids.load_s,
                                   .read_s = grids.stats.read_s,
                                   .convert_s = grids.stats.convert_s,
                                   .aov_channels = aov_channels,
                                   .load_overlapped = overlapped};
    /* The next frame's load runs beside this render and its write. */
    if (prefetch != NULL && args.next_frame != NULL && !args.no_overlap)
        haze_cli_prefetch_next(prefetch, args.next_frame, volume_path,
                               haze_cli_density_grid(&args, &scene));
    const double t_render = now_s();
    if (haze_render(&vol, &cam, &scene.render, &ex, img, &counters, show ? print_progress : NULL,
                    &prog, &err) != HAZE_OK)
        goto fail;
    times.render_s = now_s() - t_render;
    times.budget_s = budget_s;
    if (show)
        progress_finish(&prog);
    haze_image *probe = NULL;
    if (haze_cli_look_probe(&args, &look, &vol, &cam, &scene.render, &ex, &probe, &err) != HAZE_OK)
        goto fail;
    haze_cli_look_expose(&args, img, deep, probe, &look);
    haze_image_destroy(probe);
    times.deep_samples = deep != NULL ? haze_deep_image_samples(deep) : 0;
    if (haze_cli_check_image(img, scene.half, args.output, stderr, &err) != HAZE_OK)
        goto fail;

    /* Write. */
    const double t_write = now_s();
    if (write_images(&outputs, img, deep, &cam, &scene, &look, &args, &grids, &budget, &ex, &err) !=
        HAZE_OK)
        goto fail;
    times.write_s = now_s() - t_write;
    times.parallel_cpu_s = timing.parallel_cpu_s;
    if (args.stats)
        haze_cli_render_stats(stderr, &counters, scene.render.integrate.estimator, &times,
                              &estimate, &budget);
    code = 0;
fail:
    if (code != 0)
        fprintf(stderr, "haze: %s\n", err.message);
    haze_cli_outputs_discard(&outputs);
    if (haze_cli_signals_caught() != 0)
        code = 128 + haze_cli_signals_caught(); /* the files are complete, or were removed */
    haze_image_destroy(img);
    haze_budget_result_free(&budget);
    haze_deep_image_destroy(deep);
    haze_cli_grids_destroy(&grids);
    return code;
}

int haze_cmd_render(int argc, char **argv)
{
    static haze_scene scratch; /* large (paths); checks the flags' values */
    haze_cli_render_args args;
    const int usage_code = haze_cli_render_parse(argc, argv, &scratch, &args);
    if (usage_code >= 0)
        return usage_code;
    if (haze_cli_budget_check_flags(&args) >= 0)
        return 2;
    static sequence_context sc; /* one configuration for the sequence, and its overlap */
    memset(&sc, 0, sizeof sc);
    const int code = haze_cli_render_sequence(&args, render_frame, &sc, NULL);
    haze_cli_prefetch_drop(&sc.prefetch);
    return code >= 0 ? code : render_frame(&args, NULL);
}
