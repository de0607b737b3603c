/* The AOV layers of a render. See render_aov.h and docs/aovs.md. */
#include "render_aov.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static haze_status channel(haze_image *img, const char *name, float **out, haze_error *err)
{
    *out = haze_image_channel(img, name);
    if (*out == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "render: image has no AOV channel %s", name);
    return HAZE_OK;
}

static haze_status channels3(haze_image *img, const char *layer, const char *const ch[3],
                             float *out[3], haze_error *err)
{
    for (int c = 0; c < 3; ++c) {
        char name[64];
        snprintf(name, sizeof name, "%.48s.%s", layer, ch[c]);
        const haze_status s = channel(img, name, &out[c], err);
        if (s != HAZE_OK)
            return s;
    }
    return HAZE_OK;
}

haze_status haze_aov_job_init(haze_aov_job *job, const haze_volume *vol,
                              const haze_render_options *opts, const haze_camera *cam,
                              haze_image *img, haze_error *err)
{
    static const char *const rgb[] = {"R", "G", "B"}, *const xyz[] = {"X", "Y", "Z"};
    const haze_aovs *a = &opts->aovs;
    memset(job, 0, sizeof *job);
    job->cam = cam;
    const uint32_t all = vol->light_count >= 32 ? ~0u : (1u << (unsigned)vol->light_count) - 1u;
    haze_status s = HAZE_OK;
    if (haze_aovs_has(a, HAZE_AOV_EMISSION)) {
        haze_integrator_init_layer(&job->rgb[job->rgb_count], vol, &opts->integrate, true, 0u);
        s = channels3(img, "emission", rgb, job->rgb_out[job->rgb_count++], err);
    }
    if (s == HAZE_OK && haze_aovs_has(a, HAZE_AOV_SCATTER)) {
        haze_integrator_init_layer(&job->rgb[job->rgb_count], vol, &opts->integrate, false, all);
        s = channels3(img, "scatter", rgb, job->rgb_out[job->rgb_count++], err);
    }
    for (int g = 0; s == HAZE_OK && haze_aovs_has(a, HAZE_AOV_LIGHT) && g < a->group_count; ++g) {
        char layer[48];
        snprintf(layer, sizeof layer, "light.%s", a->group_name[g]);
        haze_integrator_init_layer(&job->rgb[job->rgb_count], vol, &opts->integrate, false,
                                   a->group_lights[g] & all);
        s = channels3(img, layer, rgb, job->rgb_out[job->rgb_count++], err);
    }
    if (s == HAZE_OK && haze_aovs_has(a, HAZE_AOV_TRANSMITTANCE))
        s = channels3(img, "transmittance", rgb, job->T_out, err);
    if (s == HAZE_OK && haze_aovs_has(a, HAZE_AOV_TAU))
        s = channels3(img, "tau", rgb, job->tau_out, err);
    if (s == HAZE_OK && haze_aovs_has(a, HAZE_AOV_DEPTH_FRONT))
        s = channel(img, "depth_front.Z", &job->front_out, err);
    if (s == HAZE_OK && haze_aovs_has(a, HAZE_AOV_DEPTH_BACK))
        s = channel(img, "depth_back.Z", &job->back_out, err);
    if (s == HAZE_OK && haze_aovs_has(a, HAZE_AOV_NORMAL))
        s = channels3(img, "normal", xyz, job->normal_out, err);
    if (s == HAZE_OK && haze_aovs_has(a, HAZE_AOV_POSITION))
        s = channels3(img, "position", xyz, job->position_out, err);
    /* The depths' rays: no sources at all (alpha does not depend on them). */
    if (job->front_out != NULL || job->back_out != NULL)
        haze_integrator_init_layer(&job->depth, vol, &opts->integrate, false, 0u);
    return s;
}

int haze_aov_job_channels(const haze_aov_job *job)
{
    return 3 * job->rgb_count + (job->T_out[0] ? 3 : 0) + (job->tau_out[0] ? 3 : 0) +
           (job->front_out ? 1 : 0) + (job->back_out ? 1 : 0) + (job->normal_out[0] ? 3 : 0) +
           (job->position_out[0] ? 3 : 0);
}

void haze_aov_sums_clear(haze_aov_sums *s)
{
    memset(s, 0, sizeof *s);
    s->front = HUGE_VAL;
    s->back = -HUGE_VAL;
}

/* The camera depth of the ray's point at t, or HUGE_VAL for none (t < 0). */
static double depth_at(const haze_aov_job *job, const haze_ray *ray, double t)
{
    if (!(t >= 0.0))
        return HUGE_VAL;
    double p[3];
    for (int a = 0; a < 3; ++a)
        p[a] = ray->origin[a] + t * ray->dir[a];
    return haze_camera_depth(job->cam, p);
}

/* in, or (motion blur, time_s not 0) a copy of it at time_s in *at. */
static const haze_integrator *at_time(const haze_integrator *in, double time_s, haze_integrator *at)
{
    if (time_s == 0.0)
        return in;
    haze_integrator_at(in, time_s, at);
    return at;
}

void haze_aov_job_ray(const haze_aov_job *job, const haze_ray *ray, double u, double time_s,
                      const haze_ray_result *beauty, haze_aov_sums *s, haze_counters *c)
{
    haze_aov_job_ray_logged(job, ray, u, time_s, beauty, s, NULL, NULL, c);
}

void haze_aov_job_ray_logged(const haze_aov_job *job, const haze_ray *ray, double u, double time_s,
                             const haze_ray_result *beauty, haze_aov_sums *s, haze_deep_log *logs,
                             haze_deep_surface *surfaces, haze_counters *c)
{
    haze_ray_result r;
    haze_integrator at;
    double t0, t1; /* --near/--far */
    haze_camera_ray_range(job->cam, ray, &t0, &t1);
    for (int l = 0; l < job->rgb_count; ++l) {
        const haze_integrator *in = at_time(&job->rgb[l], time_s, &at);
        if (logs != NULL) {
            haze_integrator_ray_log(in, ray, t0, t1, u, &logs[l], &r, c);
            surfaces[l] = haze_deep_surface_of(&r);
        } else {
            haze_integrator_ray(in, ray, t0, t1, u, &r, c);
        }
        for (int ch = 0; ch < 3; ++ch)
            s->rgb[l][ch] += (double)r.rgb[ch];
    }
    for (int ch = 0; ch < 3; ++ch) {
        s->T[ch] += (double)beauty->transmittance[ch];
        s->tau[ch] += beauty->optical_depth[ch];
    }
    if (beauty->surface.found) {
        s->surface_hits++;
        for (int a = 0; a < 3; ++a) {
            s->normal[a] += beauty->surface.hit.normal[a];
            s->position[a] += beauty->surface.hit.position[a];
        }
    }
    const double alpha = (double)beauty->alpha;
    if ((job->front_out != NULL || job->back_out != NULL) && alpha >= HAZE_AOV_VISIBLE_ALPHA) {
        const double fractions[2] = {HAZE_AOV_FRONT_FRACTION, HAZE_AOV_BACK_FRACTION};
        float *const outs[2] = {job->front_out, job->back_out};
        for (int e = 0; e < 2; ++e) {
            if (outs[e] == NULL)
                continue;
            haze_integrator_ray_z(at_time(&job->depth, time_s, &at), ray, t0, t1, u,
                                  fractions[e] * alpha, &r, c);
            const double d = depth_at(job, ray, r.t_z);
            if (e == 0 && d < s->front)
                s->front = d;
            if (e == 1 && d < HUGE_VAL && d > s->back)
                s->back = d;
        }
    }
}

void haze_aov_job_store(const haze_aov_job *job, size_t i, const haze_aov_sums *s, int rays)
{
    const double inv = rays > 0 ? 1.0 / rays : 0.0;
    for (int l = 0; l < job->rgb_count; ++l)
        for (int ch = 0; ch < 3; ++ch)
            job->rgb_out[l][ch][i] = (float)(s->rgb[l][ch] * inv);
    for (int ch = 0; ch < 3; ++ch) {
        if (job->T_out[ch] != NULL)
            job->T_out[ch][i] = rays > 0 ? (float)(s->T[ch] * inv) : 1.0f;
        if (job->tau_out[ch] != NULL)
            job->tau_out[ch][i] = (float)(s->tau[ch] * inv);
    }
    if (job->front_out != NULL)
        job->front_out[i] = s->front < (double)HAZE_Z_FAR ? (float)s->front : HAZE_Z_FAR;
    if (job->back_out != NULL)
        job->back_out[i] =
            s->back > -HUGE_VAL && s->back < (double)HAZE_Z_FAR ? (float)s->back : HAZE_Z_FAR;
    /* A surface's normal and position: the mean over the rays that hit it (the normal made unit
     * again), unpremultiplied, so that a relight reads them as they are; 0 where none hit. */
    double n[3] = {0, 0, 0}, p[3] = {0, 0, 0};
    if (s->surface_hits > 0) {
        const double len = sqrt(s->normal[0] * s->normal[0] + s->normal[1] * s->normal[1] +
                                s->normal[2] * s->normal[2]);
        for (int a = 0; a < 3; ++a) {
            n[a] = len > 0.0 ? s->normal[a] / len : 0.0;
            p[a] = s->position[a] / s->surface_hits;
        }
    }
    for (int a = 0; a < 3; ++a) {
        if (job->normal_out[a] != NULL)
            job->normal_out[a][i] = (float)n[a];
        if (job->position_out[a] != NULL)
            job->position_out[a][i] = (float)p[a];
    }
}
