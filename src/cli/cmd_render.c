/* haze render FILE.vdb -o OUT.exr [flags]: parse flags, load, render, write. No rendering logic. */
#define _POSIX_C_SOURCE 200809L
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "haze/exr.h"
#include "haze/image.h"
#include "haze/render.h"
#include "look.h"
#include "output_set.h"
#include "render_budget.h"
#include "render_flags.h"
#include "render_load.h"
#include "render_output.h"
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

/* Writes the EXR (with the header attributes) and the optional PNG preview into the set's
 * temporaries; haze_cli_outputs_commit makes them the files. */
static haze_status write_images(haze_cli_output_set *outputs, const haze_image *img,
                                const haze_camera *cam, const haze_scene *scene,
                                const haze_cli_look *look, const char *volume_path,
                                const haze_tree *density, const haze_budget_result *budget,
                                const haze_executor *ex, haze_error *err)
{
    haze_attr attrs[HAZE_CLI_RENDER_ATTRS + 1];
    haze_exr_options xo = HAZE_EXR_OPTIONS_DEFAULT;
    xo.half = scene->half;
    xo.attrs = attrs;
    xo.attr_count = haze_cli_render_attrs(cam, scene, volume_path, density->name, budget, attrs);
    if (look->lit || look->framed || look->exposed) { /* what the default look chose */
        haze_attr *a = &attrs[xo.attr_count++];
        memset(a, 0, sizeof *a);
        snprintf(a->name, sizeof a->name, "haze:look");
        a->type = HAZE_ATTR_STRING;
        haze_cli_look_describe(look, scene, a->v.s, sizeof a->v.s);
    }
    xo.executor = ex;
    haze_status s = haze_exr_write_output(img, &outputs->exr, &xo, err);
    if (s == HAZE_OK && outputs->has_png) {
        const float black[3] = {0.0f, 0.0f, 0.0f};
        s = haze_png_write_output(img, &outputs->png, black, err);
    }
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

/* One frame (or the one picture): load, render, write. */
static int render_frame(const haze_cli_render_args *frame_args, void *ctx)
{
    (void)ctx;
    static haze_scene scene; /* large (paths); one frame at a time */
    const haze_cli_render_args args = *frame_args;
    haze_error err = {0};
    haze_cli_grids grids = {0};
    haze_image *img = NULL;
    haze_cli_output_set outputs = {0};
    haze_budget_result budget = {0};
    int code = 1;
    haze_cli_signals_install();
    const haze_executor ex = haze_tbb_executor(args.threads);

    /* Outputs: refuse to overwrite an input, then create the temporaries before any work. */
    char volume_path[HAZE_SCENE_PATH_SIZE];
    if (check_inputs(&args, NULL, &err) != HAZE_OK ||
        haze_cli_load_scene(&args, &scene, volume_path, sizeof volume_path, &err) != HAZE_OK ||
        check_inputs(&args, volume_path, &err) != HAZE_OK ||
        haze_cli_outputs_open(&outputs, &args, &err) != HAZE_OK)
        goto fail;

    /* Load: the grids of the scene (or of the defaults around a .vdb), with the flags on top. */
    haze_camera cam;
    haze_cli_look look;
    if (haze_cli_load_density(&args, &scene, volume_path, &ex, &grids, &err) != HAZE_OK ||
        haze_cli_look_frame(&args, &scene, volume_path, grids.density, &look, &err) != HAZE_OK ||
        haze_cli_make_camera(&args, &scene, grids.density, &cam, &err) != HAZE_OK)
        goto fail;
    haze_cli_look_light(&args, &scene, grids.density, &cam, &look);
    if (haze_cli_load_material(&args, &scene, volume_path, &ex, &grids, &err) != HAZE_OK)
        goto fail;
    /* The error budget chooses what the flags and the scene left open. */
    const double t_budget = now_s();
    const haze_volume probed = haze_cli_volume(&grids, &scene);
    if (haze_cli_budget_apply(&args, &scene, &probed, &cam, &ex, &budget, &err) != HAZE_OK)
        goto fail;
    const double budget_s = now_s() - t_budget;
    haze_volume vol = haze_cli_volume(&grids, &scene);
    if (budget.light_caches != NULL)
        vol.light_cache = (const haze_tree *const *)budget.light_caches;

    /* Render. */
    const char *names[] = {"R", "G", "B", "A", "Z"};
    if (haze_image_create(cam.width, cam.height, 5, names, &img, &err) != HAZE_OK)
        goto fail;
    progress_state prog = {.t0 = now_s(), .last_percent = -1, .busy = ATOMIC_FLAG_INIT};
    atomic_init(&prog.done, 0);
    const bool show = !args.quiet && isatty(STDERR_FILENO);
    haze_counters counters;
    haze_cli_render_times times = {
        .load_s = grids.load_s, .read_s = grids.stats.read_s, .convert_s = grids.stats.convert_s};
    const double t_render = now_s();
    if (haze_render(&vol, &cam, &scene.render, &ex, img, &counters, show ? print_progress : NULL,
                    &prog, &err) != HAZE_OK)
        goto fail;
    times.render_s = now_s() - t_render;
    times.budget_s = budget_s;
    if (show)
        progress_finish(&prog);
    haze_cli_look_expose(&args, img, &look);

    /* Write. */
    const double t_write = now_s();
    if (write_images(&outputs, img, &cam, &scene, &look, volume_path, grids.density, &budget, &ex,
                     &err) != HAZE_OK)
        goto fail;
    times.write_s = now_s() - t_write;
    if (args.stats)
        haze_cli_render_stats(stderr, &counters, scene.render.integrate.estimator, &times, &budget);
    code = 0;
fail:
    if (code != 0)
        fprintf(stderr, "haze: %s\n", err.message);
    haze_cli_outputs_discard(&outputs);
    if (haze_cli_signals_caught() != 0)
        code = 128 + haze_cli_signals_caught(); /* the files are complete, or were removed */
    haze_image_destroy(img);
    haze_budget_result_free(&budget);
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
    const int code = haze_cli_render_sequence(&args, render_frame, NULL, NULL);
    return code >= 0 ? code : render_frame(&args, NULL);
}
