/* haze render's error budget: pins from flags and scene keys, the choice, and how it is reported.
 */
#include "render_budget.h"

#include <math.h>
#include <string.h>

/* The flags that fix what the budget would otherwise choose. */
static const struct {
    const char *flag;
    unsigned pin;
} flag_pins[] = {{"--estimator", HAZE_PIN_ESTIMATOR},
                 {"--step", HAZE_PIN_STEP},
                 {"--shadow-estimator", HAZE_PIN_SHADOW_ESTIMATOR},
                 {"--shadows", HAZE_PIN_SHADOWS},
                 {"--light-cache-factor", HAZE_PIN_LIGHT_CACHE_FACTOR},
                 {"--shadow-step", HAZE_PIN_SHADOW_STEP},
                 {"--scatter-step", HAZE_PIN_SCATTER_STEP}};

int haze_cli_budget_check_flags(const haze_cli_render_args *args)
{
    if (haze_cli_render_flag_given(args, "--quality") &&
        haze_cli_render_flag_given(args, "--max-error")) {
        fprintf(stderr, "haze render: --quality and --max-error: give one, not both\n");
        return 2;
    }
    return -1;
}

double haze_cli_budget_gain(const haze_image *reference, void *ctx)
{
    const haze_cli_budget_exposure *e = ctx;
    if (e->args->has_exposure)
        return exp2(e->args->exposure_ev);
    if (e->look == NULL || !e->look->lit)
        return 1.0;
    return exp2(haze_cli_look_auto_ev(reference, HAZE_CLI_LOOK_PERCENTILE, HAZE_CLI_LOOK_WHITE));
}

haze_status haze_cli_budget_apply(const haze_cli_render_args *args, haze_scene *scene,
                                  const haze_volume *vol, const haze_camera *cam,
                                  const haze_cli_look *look, const haze_executor *ex,
                                  haze_budget_result *res, haze_error *err)
{
    unsigned pinned = scene->pinned;
    for (size_t i = 0; i < sizeof flag_pins / sizeof flag_pins[0]; ++i)
        if (haze_cli_render_flag_given(args, flag_pins[i].flag))
            pinned |= flag_pins[i].pin;
    haze_config c = {scene->render, scene->shadow_step_voxels};
    /* A surface alone has no estimator to choose: it renders as it would without a budget. */
    if (scene->max_error == 0.0 || vol->density == NULL) {
        memset(res, 0, sizeof *res);
        res->met = true;
        haze_config_describe(&c, haze_volume_scatters(vol), res->chosen, sizeof res->chosen);
        return HAZE_OK;
    }
    haze_cli_budget_exposure exposure = {args, look};
    const haze_status s = haze_budget_choose_exposed(
        vol, cam, scene->max_error, pinned, haze_cli_budget_gain, &exposure, ex, &c, res, err);
    if (s == HAZE_OK) {
        scene->render = c.render;
        scene->shadow_step_voxels = c.shadow_step_voxels;
    }
    return s;
}

void haze_cli_budget_keep(haze_cli_budget_choice *choice, const haze_scene *scene,
                          const haze_budget_result *res)
{
    if (res->max_error == 0.0)
        return;
    choice->chosen = true;
    choice->config = (haze_config){scene->render, scene->shadow_step_voxels};
    choice->result = *res;
    choice->result.light_caches = NULL;
    choice->result.light_count = 0;
}

void haze_cli_budget_reuse(const haze_cli_budget_choice *choice, haze_scene *scene,
                           haze_budget_result *res)
{
    const haze_render_options *c = &choice->config.render;
    haze_integrate_options *o = &scene->render.integrate;
    o->estimator = c->integrate.estimator;
    o->step_voxels = c->integrate.step_voxels;
    o->shadow_estimator = c->integrate.shadow_estimator;
    o->scatter_step_voxels = c->integrate.scatter_step_voxels;
    o->reference_subdivisions = c->integrate.reference_subdivisions; /* the reference's, lit */
    scene->render.shadows = c->shadows;
    scene->render.light_cache_factor = c->light_cache_factor;
    scene->shadow_step_voxels = choice->config.shadow_step_voxels;
    *res = choice->result;
}

static const char *level_name(double max_error)
{
    const char *name = haze_quality_name(max_error);
    return name != NULL ? name : "max-error";
}

void haze_cli_budget_json(FILE *out, const haze_budget_result *r)
{
    fprintf(out,
            "\"budget\":{\"quality\":\"%s\",\"max_error\":%g,\"calibrated\":%s,\"met\":%s,"
            "\"small_frame\":%s,"
            "\"predicted_error\":%g,\"predicted_work\":%.6g,\"probe\":\"%dx%d\","
            "\"trials\":%d,\"calibrate_s\":%.6f,\"calibrate_work\":%.6g,\"rgb_gain\":%g,"
            "\"chosen\":\"%s\"}",
            level_name(r->max_error), r->max_error, r->calibrated ? "true" : "false",
            r->met ? "true" : "false", r->small_frame ? "true" : "false", r->predicted_error,
            r->predicted_work, r->probe_width, r->probe_height, r->trials, r->calibrate_s,
            r->calibrate_work, r->rgb_gain, r->chosen);
}

void haze_cli_budget_text(const haze_budget_result *r, char *buf, size_t size)
{
    if (r->max_error == 0.0)
        snprintf(buf, size, "fixed (no budget): %s", r->chosen);
    else if (r->small_frame)
        snprintf(buf, size, "%s rgb_rmse<=%g: %s (a frame of at most %d pixels: its own probe)",
                 level_name(r->max_error), r->max_error, r->chosen, HAZE_PROBE_MIN_PIXELS);
    else if (!r->calibrated)
        snprintf(buf, size, "%s rgb_rmse<=%g: %s (the only candidate)", level_name(r->max_error),
                 r->max_error, r->chosen);
    else
        snprintf(buf, size, "%s rgb_rmse<=%g: %s, probe error %.3g on %dx%d (%d trials)%s",
                 level_name(r->max_error), r->max_error, r->chosen, r->predicted_error,
                 r->probe_width, r->probe_height, r->trials, r->met ? "" : ", budget not met");
}
