/* Deep output of a render. See render_deep.h and docs/deep.md. */
#include "render_deep.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

haze_status haze_render_deep_init(haze_render_deep *d, const haze_deep_image *deep,
                                  const haze_aov_job *aov, haze_image *img, haze_error *err)
{
    memset(d, 0, sizeof *d);
    d->T_offset = d->tau_offset = -1;
    const int n = deep != NULL ? deep->aov_count : 0;
    const int want = aov != NULL ? haze_aov_job_channels(aov) : 0;
    if (deep == NULL || (n == 0 && want == 0))
        return HAZE_OK;
    if (n != want || n > HAZE_AOV_MAX_CHANNELS)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "render: the deep image has %d AOV channels, the layers %d", n, want);
    d->aov_count = n;
    for (int k = 0; k < n; ++k) {
        const char *name = deep->aov_names[k];
        d->flat[k] = haze_image_channel(img, name);
        d->rule[k] = haze_aov_deep_rule_of(name);
        if (d->flat[k] == NULL || (k < 3 * aov->rgb_count && d->rule[k] != HAZE_AOV_DEEP_OVER))
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "render: deep AOV channel %s is not the image's", name);
        if (strcmp(name, "transmittance.R") == 0)
            d->T_offset = k;
        if (strcmp(name, "tau.R") == 0)
            d->tau_offset = k;
    }
    return HAZE_OK;
}

void haze_render_deep_ray(const haze_render_deep *d, const haze_integrator *in,
                          const haze_aov_job *aov, const haze_render_options *o,
                          const haze_ray *ray, double t0, double t1, double u, double time_s,
                          haze_ray_result *res, haze_aov_sums *sums, haze_deep_samples *list,
                          haze_deep_values *values, haze_counters *c)
{
    const double step =
        o->deep_alpha_step > 0.0 ? o->deep_alpha_step : HAZE_DEEP_ALPHA_STEP_DEFAULT;
    haze_deep_log log = {NULL, 0, 0, 0};
    haze_integrator_ray_log(in, ray, t0, t1, u, &log, res, c);
    const haze_deep_surface surface = haze_deep_surface_of(res);
    bool failed = log.failed;
    if (aov == NULL) {
        haze_deep_build(&log, &surface, step, NULL, list, NULL);
    } else {
        haze_deep_log logs[AOV_RGB_LAYERS];
        haze_deep_surface surfaces[AOV_RGB_LAYERS];
        memset(logs, 0, sizeof logs);
        haze_aov_job_ray_logged(aov, ray, u, time_s, res, sums, logs, surfaces, c);
        haze_deep_layers layers = {
            d->aov_count,
            aov->rgb_count,
            logs,
            surfaces,
            d->T_offset,
            d->tau_offset,
            {res->optical_depth[0], res->optical_depth[1], res->optical_depth[2]}};
        haze_deep_build(&log, &surface, step, &layers, list, values);
        for (int l = 0; l < aov->rgb_count; ++l) {
            failed = failed || logs[l].failed;
            free(logs[l].items);
        }
    }
    free(log.items);
    if (failed)
        list->failed = 1;
}

bool haze_render_deep_store(const haze_render_deep *d, const haze_camera *cam,
                            haze_deep_image *deep, const haze_ray *ray, int x, int y, size_t i,
                            haze_deep_samples *list, haze_deep_values *values)
{
    for (size_t k = 0; k < list->count; ++k) {
        float *zs[2] = {&list->items[k].z, &list->items[k].z_back};
        for (int e = 0; e < 2; ++e) {
            double p[3];
            for (int a = 0; a < 3; ++a)
                p[a] = ray->origin[a] + (double)*zs[e] * ray->dir[a];
            *zs[e] = (float)haze_camera_depth(cam, p);
        }
    }
    const size_t stride = (size_t)deep->aov_count;
    const bool ok = !list->failed && !values->failed && values->count == list->count * stride;
    for (size_t k = 0; ok && k < list->count; ++k)
        for (size_t a = 0; a < stride; ++a) {
            const haze_aov_deep_rule r = d->rule[a];
            const bool opaque = list->items[k].rgba[3] >= 1.0f;
            if (r == HAZE_AOV_DEEP_PIXEL || (r == HAZE_AOV_DEEP_SURFACE && opaque))
                values->items[k * stride + a] = d->flat[a][i];
        }
    return ok && haze_deep_image_set(deep, x, y, list->items, list->count) &&
           haze_deep_image_set_aovs(deep, x, y, values->items);
}
