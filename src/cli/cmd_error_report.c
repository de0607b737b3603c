/* haze error-report FILE.vdb|SCENE.json [options] [render flags]: every estimator across its knobs
 * on the user's data at a small size, measured against `reference` the way the error budget
 * measures its candidates (probe.h): a table, a CSV, a log-log plot, and the cheapest
 * configuration per error level. No rendering logic of its own. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "args.h"
#include "cli.h"
#include "haze/budget.h"
#include "haze/exr.h"
#include "look.h"
#include "plot.h"
#include "render_budget.h"
#include "render_flags.h"
#include "render_load.h"

#define MAX_ROWS 48
#define MAX_RENDER_ARGS 128

static void usage(FILE *out)
{
    fputs("usage: haze error-report FILE.vdb|SCENE.json [options] [render flags]\n"
          "  Renders the file with every estimator across its knobs at a small size, measures\n"
          "  each against `reference` (RGB RMSE) and its work, and names the cheapest\n"
          "  configuration within each error level.\n"
          "  --budget E|draft|preview|final   also this level (an RGB RMSE)\n"
          "  --csv FILE             the table as CSV (default error_report.csv)\n"
          "  --plot FILE            log-log plot of error against time, PNG\n"
          "                         (default error_report.png)\n"
          "  --reference FILE       also the report's reference image, EXR (R, G, B, A, Z)\n"
          "  --res WxH              size of the report's images (default 160x90)\n"
          "  render flags (haze render --help) set the scene: --model, --sigma, --grid, ...\n",
          out);
}

typedef struct row {
    char family[48];
    char knob[96];
    double knob_value;
    haze_config config;
    haze_probe_result r;
    bool budget; /* the budget's choice at a level, not a sweep point */
    bool front;  /* no sweep point has both less work and less error */
} row;

typedef struct report {
    row rows[MAX_ROWS];
    int count;
    double levels[4];
    int level_count;
} report;

typedef struct report_args {
    const char *csv, *plot;
    const char *reference; /* NULL: the reference image is not written */
    double budget;         /* 0: none beyond the three levels */
    int argc;
    char *argv[MAX_RENDER_ARGS];
} report_args;

static bool is(const char *a, const char *b)
{
    return strcmp(a, b) == 0;
}

/* Splits argv into the report's own flags and a `haze render` command line. Returns -1 to go
 * on, else the exit code. */
static int parse(int argc, char **argv, report_args *a)
{
    static char render[] = "render", res_flag[] = "--res", res[] = "160x90", o_flag[] = "-o",
                o_value[] = "error-report.exr";
    memset(a, 0, sizeof *a);
    a->csv = "error_report.csv";
    a->plot = "error_report.png";
    char *head[] = {render, o_flag, o_value, res_flag, res};
    for (int i = 0; i < 5; ++i)
        a->argv[a->argc++] = head[i];
    if (argc < 2 || (argv[1][0] == '-' && !is(argv[1], "--help") && !is(argv[1], "-h"))) {
        usage(stderr); /* the input comes first */
        return 2;
    }
    for (int i = 1; i < argc; ++i) {
        const char *f = argv[i];
        const bool own =
            is(f, "--budget") || is(f, "--csv") || is(f, "--plot") || is(f, "--reference");
        if (is(f, "--help") || is(f, "-h")) {
            usage(stdout);
            return 0;
        }
        if (is(f, "-o") || is(f, "--output") || is(f, "--png")) {
            fprintf(stderr, "haze error-report: %s: the report writes --csv and --plot\n", f);
            return 2;
        }
        if (own && i + 1 >= argc) {
            fprintf(stderr, "haze error-report: %s needs a value\n", f);
            return 2;
        }
        if (is(f, "--budget")) {
            const char *v = argv[++i];
            if (!haze_quality_parse(v, &a->budget) &&
                (!haze_cli_parse_double(v, &a->budget) || !(a->budget > 0.0))) {
                fprintf(stderr,
                        "haze error-report: --budget '%s': expected a positive RGB RMSE or "
                        "draft, preview or final\n",
                        v);
                return 2;
            }
        } else if (is(f, "--csv")) {
            a->csv = argv[++i];
        } else if (is(f, "--plot")) {
            a->plot = argv[++i];
        } else if (is(f, "--reference")) {
            a->reference = argv[++i];
        } else if (a->argc < MAX_RENDER_ARGS - 1) {
            a->argv[a->argc++] = argv[i];
        } else {
            fprintf(stderr, "haze error-report: too many arguments\n");
            return 2;
        }
    }
    /* The files are written beside their paths and renamed over them: never over a device
     * (/dev/null), a folder or anything else that is not a regular file. */
    const char *const outs[3][2] = {
        {"--csv", a->csv}, {"--plot", a->plot}, {"--reference", a->reference}};
    for (int k = 0; k < 3; ++k) {
        struct stat st;
        if (outs[k][1] != NULL && stat(outs[k][1], &st) == 0 && !S_ISREG(st.st_mode)) {
            fprintf(stderr,
                    "haze error-report: %s '%s': not a regular file (the report replaces its "
                    "file whole)\n",
                    outs[k][0], outs[k][1]);
            return 2;
        }
    }
    return -1;
}

/* ---- The sweep ------------------------------------------------------------------------------ */

static row *add(report *rep, const char *family, const char *knob, double knob_value,
                const haze_config *c)
{
    if (rep->count >= MAX_ROWS)
        return NULL;
    row *r = &rep->rows[rep->count++];
    memset(r, 0, sizeof *r);
    snprintf(r->family, sizeof r->family, "%s", family);
    snprintf(r->knob, sizeof r->knob, "%s", knob);
    r->knob_value = knob_value;
    r->config = *c;
    return r;
}

/* base with the estimator, shadows and steps of one sweep point. */
static haze_config point(const haze_config *base, haze_estimator e, haze_estimator shadow_e,
                         haze_shadows shadows, double step, double shadow_step, double scatter)
{
    haze_config c = *base;
    c.render.spp = 1;
    c.render.pixel_center = false;
    c.render.integrate.estimator = e;
    c.render.integrate.shadow_estimator = 1 + (int)shadow_e;
    c.render.shadows = shadows;
    c.render.light_cache_factor = 0;
    c.render.integrate.step_voxels = step;
    c.render.integrate.scatter_step_voxels = scatter;
    c.shadow_step_voxels = shadow_step;
    return c;
}

static void sweep_points(report *rep, const haze_config *base, bool lit)
{
    static const double steps[] = {4, 2, 1, 0.5, 0.25};
    const haze_estimator M = HAZE_ESTIMATOR_MARCH, X = HAZE_ESTIMATOR_EXACT;
    char knob[32];
    for (int i = 0; i < 5; ++i) {
        snprintf(knob, sizeof knob, "step %g", steps[i]);
        const haze_config c = point(base, M, M, HAZE_SHADOWS_MARCHED, steps[i], 2 * steps[i], 0.0);
        add(rep, lit ? "march" : "march", knob, steps[i], &c);
    }
    if (lit) {
        for (int i = 0; i < 3; ++i) {
            snprintf(knob, sizeof knob, "step %g", steps[i]);
            const haze_config c = point(base, M, X, HAZE_SHADOWS_MARCHED, steps[i], 0.0, 0.0);
            add(rep, "march+exact-shadows", knob, steps[i], &c);
        }
        for (int i = 1; i < 4; ++i) {
            snprintf(knob, sizeof knob, "step %g", steps[i]);
            const haze_config c =
                point(base, M, M, HAZE_SHADOWS_CACHED, steps[i], base->shadow_step_voxels, 0.0);
            add(rep, "march+cache", knob, steps[i], &c);
        }
        static const double scatter[] = {4, 2, 1, 0};
        for (int i = 0; i < 4; ++i) {
            snprintf(knob, sizeof knob, scatter[i] > 0 ? "lights every %g" : "lights every node",
                     scatter[i]);
            const haze_config c = point(base, X, X, HAZE_SHADOWS_MARCHED, 0.5, 0.0, scatter[i]);
            add(rep, "exact", knob, scatter[i], &c);
        }
    } else {
        const haze_config c = point(base, X, X, HAZE_SHADOWS_MARCHED, 0.5, 0.0, 0.0);
        add(rep, "exact", "-", 0.0, &c);
    }
    static const int spp[] = {1, 4, 16};
    for (int i = 0; i < 3; ++i) {
        snprintf(knob, sizeof knob, "spp %d", spp[i]);
        haze_config c = point(base, HAZE_ESTIMATOR_RATIO, HAZE_ESTIMATOR_RATIO,
                              HAZE_SHADOWS_MARCHED, 0.5, 0.0, 0.0);
        c.render.spp = spp[i];
        c.render.pixel_center = true; /* only the estimator's own noise differs */
        add(rep, "ratio", knob, spp[i], &c);
    }
}

static void mark_front(report *rep)
{
    for (int i = 0; i < rep->count; ++i) {
        row *a = &rep->rows[i];
        a->front = !a->budget;
        for (int j = 0; j < rep->count && a->front; ++j) {
            const row *b = &rep->rows[j];
            if (j != i && !b->budget && b->r.work <= a->r.work && b->r.error <= a->r.error &&
                (b->r.work < a->r.work || b->r.error < a->r.error))
                a->front = false;
        }
    }
}

/* The sweep point of least work within level, or NULL. */
static const row *best_within(const report *rep, double level)
{
    const row *best = NULL;
    for (int i = 0; i < rep->count; ++i) {
        const row *r = &rep->rows[i];
        if (!r->budget && r->r.error <= level && (best == NULL || r->r.work < best->r.work))
            best = r;
    }
    return best;
}

/* ---- Output --------------------------------------------------------------------------------- */

static const char *level_name(double level, char *buf, size_t n)
{
    const char *name = haze_quality_name(level);
    snprintf(buf, n, "%s", name != NULL ? name : "budget");
    return buf;
}

static void print_table(const report *rep, const char *input, const haze_probe_image *probe)
{
    printf("error report: %s at %dx%d, RGB RMSE against reference (%.2f s)\n", input,
           probe->cam.width, probe->cam.height, probe->reference_s);
    printf("%-22s %-44s %10s %10s %10s %9s %s\n", "family", "knob", "rgb_rmse", "alpha_rmse",
           "work", "time_s", "front");
    for (int i = 0; i < rep->count; ++i) {
        const row *r = &rep->rows[i];
        printf("%-22s %-44s %10.3e %10.3e %10.4g %9.4f %s\n", r->family, r->knob, r->r.rgb_rmse,
               r->r.alpha_rmse, r->r.work, r->r.probe_s, r->front ? "*" : "");
    }
    printf("\ncheapest within each error level (least work; rmse: the larger of RGB and "
           "alpha):\n");
    for (int l = 0; l < rep->level_count; ++l) {
        char name[16];
        const row *b = best_within(rep, rep->levels[l]);
        level_name(rep->levels[l], name, sizeof name);
        if (b == NULL)
            printf("  %-8s rmse <= %-8g none of the sweep (the budget falls back to "
                   "reference)\n",
                   name, rep->levels[l]);
        else
            printf("  %-8s rmse <= %-8g %s %s (rmse %.3e, work %.4g)\n", name, rep->levels[l],
                   b->family, b->knob, b->r.error, b->r.work);
    }
}

static haze_status write_csv(const report *rep, const char *path, haze_error *err)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (f == NULL)
        return haze_fail(err, HAZE_ERR_IO, "%s: cannot write", path);
    fputs("family,knob,knob_value,estimator,shadow_estimator,shadows,step_voxels,"
          "shadow_step_voxels,scatter_step_voxels,spp,rgb_rmse,alpha_rmse,work,time_s,front,"
          "budget\n",
          f);
    for (int i = 0; i < rep->count; ++i) {
        const row *r = &rep->rows[i];
        const haze_integrate_options *o = &r->config.render.integrate;
        haze_integrate_options resolved = *o;
        haze_integrate_options_resolve(&resolved);
        fprintf(f, "%s,\"%s\",%g,%s,%s,%s,%g,%g,%g,%d,%.6e,%.6e,%.6e,%.6f,%d,%d\n", r->family,
                r->knob, r->knob_value, haze_estimator_name(o->estimator),
                haze_estimator_name((haze_estimator)(resolved.shadow_estimator - 1)),
                haze_shadows_name(r->config.render.shadows), o->step_voxels,
                r->config.shadow_step_voxels, o->scatter_step_voxels, r->config.render.spp,
                r->r.rgb_rmse, r->r.alpha_rmse, r->r.work, r->r.probe_s, r->front ? 1 : 0,
                r->budget ? 1 : 0);
    }
    if (fclose(f) != 0 || rename(tmp, path) != 0) {
        remove(tmp);
        return haze_fail(err, HAZE_ERR_IO, "%s: cannot write", path);
    }
    return HAZE_OK;
}

static haze_status write_plot(const report *rep, const char *path, haze_error *err)
{
    static haze_cli_series series[8];
    int n = 0;
    memset(series, 0, sizeof series);
    for (int i = 0; i < rep->count; ++i) {
        const row *r = &rep->rows[i];
        const char *name = r->budget ? "budget" : r->family;
        int k = 0;
        while (k < n && strcmp(series[k].name, name) != 0)
            ++k;
        if (k == n && n == 8)
            continue;
        if (k == n) {
            series[n].points_only = r->budget;
            series[n++].name = name;
        }
        haze_cli_series *s = &series[k];
        if (s->count < HAZE_CLI_PLOT_MAX_POINTS) {
            s->x[s->count] = r->r.probe_s;
            s->y[s->count] = r->r.error;
            ++s->count;
        }
    }
    return haze_cli_plot_loglog(path, series, n, "time (s)", "rmse (rgb, alpha)", err);
}

/* ---- The command ---------------------------------------------------------------------------- */

static haze_status run(const report_args *ra, const haze_cli_render_args *args, haze_scene *scene,
                       haze_error *err)
{
    static report rep;
    memset(&rep, 0, sizeof rep);
    haze_cli_grids grids = {0};
    haze_probe_image probe = {0};
    char volume_path[HAZE_SCENE_PATH_SIZE];
    const haze_executor ex = haze_tbb_executor(args->threads);
    haze_camera cam;
    memset(&cam, 0, sizeof cam); /* read below (its pixel count) even when loading failed */
    haze_status s = haze_cli_load_scene(args, scene, volume_path, sizeof volume_path, err);
    if (s == HAZE_OK)
        s = haze_cli_load_density(args, scene, volume_path, &ex, &grids, err);
    if (s == HAZE_OK)
        s = haze_cli_resolve_uses(args, scene, volume_path, &ex, &grids, err);
    if (s == HAZE_OK && grids.density == NULL)
        s = haze_fail(err, HAZE_ERR_INVALID_ARG,
                      "%s: a surface alone has no estimator to compare (--use fog reports on its "
                      "interior as fog)",
                      args->input);
    /* The same look as haze render: framing, then the default light of a .vdb. */
    haze_cli_look look;
    memset(&look, 0, sizeof look);
    if (s == HAZE_OK)
        s = haze_cli_look_frame(args, scene, volume_path, grids.density, &look, err);
    if (s == HAZE_OK)
        s = haze_cli_make_camera(args, scene, grids.density, &cam, err);
    if (s == HAZE_OK)
        haze_cli_look_light(args, scene, grids.density, &cam, &look);
    if (s == HAZE_OK)
        s = haze_cli_load_material(args, scene, volume_path, &ex, &grids, err);
    if (s == HAZE_OK)
        haze_cli_surface_finish(scene, &cam, &grids);
    const haze_volume vol = haze_cli_volume(&grids, scene);
    const haze_config base = {scene->render, scene->shadow_step_voxels};
    const int64_t pixels = (int64_t)cam.width * cam.height;
    if (s == HAZE_OK)
        s = haze_probe_image_init(&probe, &vol, &cam, pixels, &base, &ex, err);
    /* Errors as haze render's image shows them, after its exposure, as the budget measures. */
    haze_cli_budget_exposure exposure = {args, &look};
    if (s == HAZE_OK)
        probe.rgb_gain = haze_cli_budget_gain(probe.reference, &exposure);
    if (s == HAZE_OK) {
        const bool lit = haze_volume_scatters(&vol);
        sweep_points(&rep, &base, lit);
        rep.levels[rep.level_count++] = HAZE_BUDGET_DRAFT;
        rep.levels[rep.level_count++] = HAZE_BUDGET_PREVIEW;
        rep.levels[rep.level_count++] = HAZE_BUDGET_FINAL;
        if (ra->budget > 0.0 && haze_quality_name(ra->budget) == NULL)
            rep.levels[rep.level_count++] = ra->budget;
        /* What the error budget chooses at each level, measured like the sweep. */
        for (int l = 0; l < rep.level_count && s == HAZE_OK; ++l) {
            haze_config c = base;
            c.render.spp = 1; /* as the sweep: one ray through each pixel center */
            haze_budget_result br;
            s = haze_budget_choose_exposed(&vol, &cam, rep.levels[l], 0, haze_cli_budget_gain,
                                           &exposure, &ex, &c, &br, err);
            haze_budget_result_free(&br);
            char family[16];
            level_name(rep.levels[l], family, sizeof family);
            char label[40];
            snprintf(label, sizeof label, "budget %s", family);
            row *r = s == HAZE_OK ? add(&rep, label, br.chosen, rep.levels[l], &c) : NULL;
            if (r != NULL)
                r->budget = true;
        }
        for (int i = 0; i < rep.count && s == HAZE_OK; ++i)
            s = haze_probe_image_measure(&probe, &rep.rows[i].config, &rep.rows[i].r, err);
    }
    if (s == HAZE_OK) {
        mark_front(&rep);
        print_table(&rep, args->input, &probe);
        s = write_csv(&rep, ra->csv, err);
    }
    if (s == HAZE_OK)
        s = write_plot(&rep, ra->plot, err);
    /* The reference every row was measured against, exposed as the error was measured, for a
     * caller that measures renders of its own at the same size against it (bench/budget). */
    if (s == HAZE_OK && ra->reference != NULL) {
        const size_t n = (size_t)probe.cam.width * (size_t)probe.cam.height;
        for (int ch = 0; ch < 3; ++ch) {
            float *v = probe.reference->channels[ch];
            for (size_t i = 0; i < n; ++i)
                v[i] = (float)((double)v[i] * probe.rgb_gain);
        }
        s = haze_exr_write(probe.reference, ra->reference, NULL, err);
    }
    if (s == HAZE_OK)
        printf("\nwrote %s and %s%s%s\n", ra->csv, ra->plot, ra->reference != NULL ? " and " : "",
               ra->reference != NULL ? ra->reference : "");
    haze_probe_image_destroy(&probe);
    haze_cli_grids_destroy(&grids);
    return s;
}

int haze_cmd_error_report(int argc, char **argv)
{
    static report_args ra;
    static haze_scene scene;
    haze_cli_render_args args;
    int code = parse(argc, argv, &ra);
    if (code >= 0)
        return code;
    ra.argv[ra.argc] = NULL;
    code = haze_cli_render_parse(ra.argc, ra.argv, &scene, &args);
    if (code >= 0)
        return code == 0 ? 0 : 2;
    haze_error err = {0};
    if (run(&ra, &args, &scene, &err) != HAZE_OK) {
        fprintf(stderr, "haze: %s\n", err.message);
        return 1;
    }
    return 0;
}
