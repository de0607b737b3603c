/* haze render's header attributes and --stats line. */
#include "render_output.h"

#include "render_budget.h"

#include <string.h>
#include <sys/resource.h>

static haze_attr *attr(haze_attr *a, const char *name, haze_attr_type type)
{
    memset(a, 0, sizeof *a);
    snprintf(a->name, sizeof a->name, "%s", name);
    a->type = type;
    return a;
}

static void attr_string(haze_attr *a, const char *name, const char *value)
{
    snprintf(attr(a, name, HAZE_ATTR_STRING)->v.s, sizeof a->v.s, "%s", value);
}

static void attr_float(haze_attr *a, const char *name, float value)
{
    attr(a, name, HAZE_ATTR_FLOAT)->v.f = value;
}

int haze_cli_render_attrs(const haze_camera *cam, const haze_scene *scene, const char *volume_path,
                          const char *grid_name, const haze_budget_result *budget,
                          haze_attr attrs[HAZE_CLI_RENDER_ATTRS])
{
    const haze_render_options *ro = &scene->render;
    haze_integrate_options resolved = ro->integrate; /* zero-means-default fields as rendered */
    haze_integrate_options_resolve(&resolved);
    const haze_integrate_options *io = &resolved;
    int na = 0;
    haze_camera_world_to_camera(cam, attr(&attrs[na++], "worldToCamera", HAZE_ATTR_M44F)->v.m44);
    float swc[2], sww;
    haze_camera_screen_window(cam, swc, &sww);
    haze_attr *center = attr(&attrs[na++], "screenWindowCenter", HAZE_ATTR_V2F);
    center->v.v2[0] = swc[0];
    center->v.v2[1] = swc[1];
    attr_float(&attrs[na++], "screenWindowWidth", sww);
    attr_float(&attrs[na++], "haze:fov_y_deg", (float)haze_camera_fov_y_deg(cam));
    attr_string(&attrs[na++], "haze:projection", haze_projection_name(cam->projection));
    char buf[256];
    snprintf(buf, sizeof buf,
             "%s step_voxels=%g filter=%s traversal=%s t_min=%g reference_subdivisions=%d "
             "compositing=%s shadows=%s light_cache_factor=%d shadow_step_voxels=%g "
             "shadow_estimator=%s scatter_step_voxels=%g",
             haze_estimator_name(io->estimator), io->step_voxels, haze_filter_name(io->filter),
             haze_traversal_name(io->traversal), io->t_min, io->reference_subdivisions,
             haze_compositing_name(io->compositing), haze_shadows_name(ro->shadows),
             ro->light_cache_factor, scene->shadow_step_voxels,
             haze_estimator_name((haze_estimator)(io->shadow_estimator - 1)),
             io->scatter_step_voxels);
    attr_string(&attrs[na++], "haze:estimator", buf);
    haze_cli_budget_text(budget, buf, sizeof buf);
    attr_string(&attrs[na++], "haze:budget", buf);
    snprintf(buf, sizeof buf, "spp=%d seed=%llu", ro->spp, (unsigned long long)ro->seed);
    attr_string(&attrs[na++], "haze:sampling", buf);
    int len = snprintf(buf, sizeof buf, "%s sigma=%g per world unit",
                       haze_model_name(scene->material.model), scene->material.sigma);
    /* The illustration effects that were on (transfer_function only), comma-separated. */
    const haze_illustration *il = &scene->material.illustration;
    if (scene->material.model == HAZE_MODEL_TRANSFER_FUNCTION && haze_illustration_active(il) &&
        len > 0 && (size_t)len < sizeof buf) {
        const bool on[5] = {il->silhouette.enabled, il->boundary.enabled, il->tone.enabled,
                            il->distance.enabled, il->halo.enabled};
        static const char *const names[5] = {"silhouette", "boundary", "tone", "distance", "halo"};
        const char *sep = " illustration=";
        for (int k = 0; k < 5; ++k)
            if (on[k] && (size_t)len < sizeof buf) {
                len += snprintf(buf + len, sizeof buf - (size_t)len, "%s%s", sep, names[k]);
                sep = ",";
            }
    }
    attr_string(&attrs[na++], "haze:material", buf);
    snprintf(buf, sizeof buf, "%.180s grid '%.60s'", volume_path, grid_name);
    attr_string(&attrs[na++], "haze:volume", buf);
    snprintf(buf, sizeof buf,
             "camera-space depth where alpha first reaches %g; %g where it never does", io->z_alpha,
             (double)HAZE_Z_FAR);
    attr_string(&attrs[na++], "haze:z", buf);
    return na;
}

void haze_cli_render_stats(FILE *out, const haze_counters *c, haze_estimator estimator,
                           const haze_cli_render_times *t, const haze_budget_result *budget)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    fprintf(out,
            "{\"rays\":%llu,\"samples\":%llu,\"shadow_samples\":%llu,\"shadow_rays\":%llu,"
            "\"nodes_visited\":%llu,"
            "\"tile_intervals\":%llu,\"bad_samples\":%llu,\"temperature_lookups\":%llu,"
            "\"light_cache_lookups\":%llu,\"tentative_collisions\":%llu,"
            "\"emission_lookups\":%llu,\"color_lookups\":%llu,\"culled_rays\":%llu,"
            "\"illustrated_samples\":%llu,"
            "\"estimator\":\"%s\","
            "\"load_s\":%.6f,\"read_s\":%.6f,"
            "\"convert_s\":%.6f,\"render_s\":%.6f,\"write_s\":%.6f,\"budget_s\":%.6f,"
            "\"peak_rss_bytes\":%lld,",
            (unsigned long long)c->rays, (unsigned long long)c->samples,
            (unsigned long long)c->shadow_samples, (unsigned long long)c->shadow_rays,
            (unsigned long long)c->nodes_visited, (unsigned long long)c->tile_intervals,
            (unsigned long long)c->bad_samples, (unsigned long long)c->temperature_lookups,
            (unsigned long long)c->light_cache_lookups, (unsigned long long)c->tentative,
            (unsigned long long)c->emission_lookups, (unsigned long long)c->color_lookups,
            (unsigned long long)c->culled_rays, (unsigned long long)c->illustrated_samples,
            haze_estimator_name(estimator), t->load_s, t->read_s, t->convert_s, t->render_s,
            t->write_s, t->budget_s, (long long)ru.ru_maxrss * 1024);
    haze_cli_budget_json(out, budget);
    fputs("}\n", out);
}
