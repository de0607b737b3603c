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

int haze_cli_render_attrs(const haze_camera *cam, const haze_scene *scene, const char *input,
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
    const size_t used = strlen(buf);
    if (scene->light_gain > 0.0) /* vdb_render's non-physical gain: said only when on */
        snprintf(buf + used, sizeof buf - used, " light_gain=%g", scene->light_gain);
    attr_string(&attrs[na++], "haze:estimator", buf);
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
    /* Names as the user wrote them, never this machine's absolute paths: the input as given on
     * the command line, the volume as the scene names it. */
    const char *volume = scene->path[0] != '\0' ? scene->volume.file : input;
    snprintf(buf, sizeof buf, "%.180s grid '%.60s'", volume, grid_name);
    attr_string(&attrs[na++], "haze:volume", buf);
    snprintf(buf, sizeof buf, "%.250s", input);
    attr_string(&attrs[na++], "haze:input", buf);
    snprintf(buf, sizeof buf,
             "camera-space depth where alpha first reaches %g; %g where it never does", io->z_alpha,
             (double)HAZE_Z_FAR);
    attr_string(&attrs[na++], "haze:z", buf);
    if (ro->shutter_open_s < ro->shutter_close_s) { /* motion blur: only when it was on */
        const haze_scene_shutter *sh = &scene->shutter;
        snprintf(buf, sizeof buf, "shutter %g,%g frames at %g fps; velocity %s%.60s%s%s", sh->open,
                 sh->close, sh->fps, scene->volume.velocity_grid[0] ? "'" : "",
                 scene->volume.velocity_grid[0] ? scene->volume.velocity_grid : "none",
                 scene->volume.velocity_grid[0] ? "'" : "",
                 ro->camera_at != NULL ? "; the camera moves (its keys)" : "");
        attr_string(&attrs[na++], "haze:motion_blur", buf);
    }
    /* Last, the budget's choice; with no budget (--quality fixed, a surface alone) nothing: the
     * header is then as it was before budgets. */
    if (budget->max_error > 0.0) {
        haze_cli_budget_text(budget, buf, sizeof buf);
        attr_string(&attrs[na++], "haze:budget", buf);
    }
    return na;
}

int haze_cli_surface_attrs(const haze_surface *sf, haze_attr *attrs)
{
    char buf[256];
    snprintf(buf, sizeof buf, "grid '%.60s' (%s) isovalue=%g shader=%s color=%g,%g,%g",
             sf->grid->name, haze_grid_class_name(sf->grid->grid_class), sf->isovalue,
             haze_shader_name(sf->shader), sf->color[0], sf->color[1], sf->color[2]);
    attr_string(&attrs[0], "haze:surface", buf);
    attr_string(&attrs[1], "haze:coverage",
                "A is the fraction of the pixel's rays that hit the surface (or the fog's alpha "
                "where they miss it); Z is the nearest hit's depth");
    return 2;
}

void haze_cli_render_stats(FILE *out, const haze_counters *c, haze_estimator estimator,
                           const haze_cli_render_times *t, const haze_work_estimate *e,
                           const haze_budget_result *budget)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    /* The light caches' build, and the render's time after it (where the lookups happen). */
    const double cache_s = (double)c->light_cache_build_ns * 1e-9;
    const double lookup_s = t->render_s - cache_s;
    fprintf(out,
            "{\"rays\":%llu,\"samples\":%llu,\"shadow_samples\":%llu,\"shadow_rays\":%llu,"
            "\"nodes_visited\":%llu,"
            "\"tile_intervals\":%llu,\"bad_samples\":%llu,\"temperature_lookups\":%llu,"
            "\"light_cache_lookups\":%llu,\"tentative_collisions\":%llu,"
            "\"emission_lookups\":%llu,\"color_lookups\":%llu,\"culled_rays\":%llu,"
            "\"illustrated_samples\":%llu,\"surface_cells\":%llu,"
            "\"estimator\":\"%s\",\"aov_channels\":%d,\"deep_samples\":%llu,"
            "\"load_s\":%.6f,\"read_s\":%.6f,"
            "\"convert_s\":%.6f,\"render_s\":%.6f,\"write_s\":%.6f,\"budget_s\":%.6f,"
            "\"load_overlapped\":%s,\"cpu_s\":%.3f,\"parallel_cpu_s\":%.3f,\"peak_rss_bytes\":%lld,"
            "\"work_estimate\":{\"primary_rays\":%.0f,\"primary_samples\":%.0f,"
            "\"shadow_rays\":%.0f,\"shadow_samples\":%.0f,\"cache_voxels\":%.0f,\"work\":%.0f,"
            "\"image_bytes\":%.0f,\"cache_bytes\":%.0f,\"grid_bytes\":%.0f,"
            "\"memory_bytes\":%.0f},"
            "\"light_cache_voxels\":%llu,\"light_cache_build_s\":%.6f,"
            "\"light_cache_build_s_per_mvoxel\":%.6f,\"light_cache_lookups_per_s\":%.0f,"
            "\"work\":%.6g,",
            (unsigned long long)c->rays, (unsigned long long)c->samples,
            (unsigned long long)c->shadow_samples, (unsigned long long)c->shadow_rays,
            (unsigned long long)c->nodes_visited, (unsigned long long)c->tile_intervals,
            (unsigned long long)c->bad_samples, (unsigned long long)c->temperature_lookups,
            (unsigned long long)c->light_cache_lookups, (unsigned long long)c->tentative,
            (unsigned long long)c->emission_lookups, (unsigned long long)c->color_lookups,
            (unsigned long long)c->culled_rays, (unsigned long long)c->illustrated_samples,
            (unsigned long long)c->surface_cells, haze_estimator_name(estimator), t->aov_channels,
            (unsigned long long)t->deep_samples, t->load_s, t->read_s, t->convert_s, t->render_s,
            t->write_s, t->budget_s, t->load_overlapped ? "true" : "false",
            (double)(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                (double)(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6,
            t->parallel_cpu_s, (long long)ru.ru_maxrss * 1024, e->primary_rays, e->primary_samples,
            e->shadow_rays, e->shadow_samples, e->cache_voxels, e->work, e->image_bytes,
            e->cache_bytes, e->grid_bytes, e->memory_bytes,
            (unsigned long long)c->light_cache_voxels, cache_s,
            c->light_cache_voxels ? cache_s / ((double)c->light_cache_voxels * 1e-6) : 0.0,
            lookup_s > 0.0 ? (double)c->light_cache_lookups / lookup_s : 0.0, haze_work_units(c));
    haze_cli_budget_json(out, budget);
    fputs("}\n", out);
}

/* The first offending value of R, G, B, A and how many there are: non-finite ones, or with half
 * finite ones beyond the largest half. */
typedef struct bad_values {
    size_t count;
    int channel, x, y;
    float value;
} bad_values;

static bad_values find_bad(const haze_image *img, bool over_half)
{
    static const char *const names[] = {"R", "G", "B", "A"};
    bad_values b = {0, 0, 0, 0, 0.0f};
    const size_t n = (size_t)img->width * (size_t)img->height;
    for (int c = 0; c < 4; ++c) {
        const float *p = haze_image_channel(img, names[c]);
        for (size_t i = 0; p != NULL && i < n; ++i) {
            const bool bad = over_half ? isfinite(p[i]) && fabsf(p[i]) > 65504.0f : !isfinite(p[i]);
            if (bad && b.count++ == 0) {
                b.channel = c;
                b.x = (int)(i % (size_t)img->width);
                b.y = (int)(i / (size_t)img->width);
                b.value = p[i];
            }
        }
    }
    return b;
}

haze_status haze_cli_check_image(const haze_image *img, bool half, const char *exr_path, FILE *warn,
                                 haze_error *err)
{
    static const char *const names[] = {"R", "G", "B", "A"};
    const bad_values nf = find_bad(img, false);
    if (nf.count > 0)
        return haze_fail(err, HAZE_ERR_LIMIT,
                         "render: %zu pixel value%s not finite (%s at pixel (%d, %d) is %g): the "
                         "emission, lights or density overflow float; scale them down",
                         nf.count, nf.count == 1 ? " is" : "s are", names[nf.channel], nf.x, nf.y,
                         (double)nf.value);
    const bad_values big = half ? find_bad(img, true) : nf;
    if (big.count > 0)
        fprintf(warn,
                "haze: warning: %s: %zu value%s above 65504, the largest half (%s at pixel (%d, "
                "%d) is %g), clamped to it; render without --half to keep them\n",
                exr_path, big.count, big.count == 1 ? " is" : "s are", names[big.channel], big.x,
                big.y, (double)big.value);
    return HAZE_OK;
}
