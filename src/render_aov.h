/* The AOV layers of a render: one extra integration of each pixel ray per radiance layer (the
 * beauty's ray with a part of its sources) and per depth, and the beauty ray's transmittance and
 * optical depth. Private to render.c. See docs/aovs.md. */
#ifndef HAZE_RENDER_AOV_H
#define HAZE_RENDER_AOV_H

#include "haze/aov.h"
#include "haze/image.h"
#include "haze/render.h"

#define AOV_RGB_LAYERS (2 + HAZE_AOV_MAX_GROUPS) /* emission, scatter, the light groups */

typedef struct haze_aov_job {
    int rgb_count;
    haze_integrator rgb[AOV_RGB_LAYERS]; /* one per radiance layer */
    float *rgb_out[AOV_RGB_LAYERS][3];
    haze_integrator depth; /* the depths' rays: alpha without any source */
    float *T_out[3], *tau_out[3], *front_out, *back_out;
    float *normal_out[3], *position_out[3]; /* a surface hit's, from the beauty ray */
    const haze_camera *cam;
} haze_aov_job;

/* What one pixel's rays gathered. */
typedef struct haze_aov_sums {
    double rgb[AOV_RGB_LAYERS][3];
    double T[3], tau[3];
    double front, back;            /* nearest front and farthest back over the pixel's rays */
    double normal[3], position[3]; /* summed over the rays that hit a surface */
    int surface_hits;
} haze_aov_sums;

/* Prepares the layers of opts->aovs for img (which must have their channels, haze_aovs_channels).
 * vol is the render's (with its shadow aids). job is NULL-safe to keep unused: rgb_count 0. */
haze_status haze_aov_job_init(haze_aov_job *job, const haze_volume *vol,
                              const haze_render_options *opts, const haze_camera *cam,
                              haze_image *img, haze_error *err);

/* The number of AOV channels job writes. */
int haze_aov_job_channels(const haze_aov_job *job);

void haze_aov_sums_clear(haze_aov_sums *s);

/* Adds one pixel ray's layers (beauty is its beauty result, at shutter time time_s) into s. */
void haze_aov_job_ray(const haze_aov_job *job, const haze_ray *ray, double u, double time_s,
                      const haze_ray_result *beauty, haze_aov_sums *s, haze_counters *c);

/* haze_aov_job_ray for a deep ray: each radiance layer's ray also logs its stretches into
 * logs[l] and what it sees on a surface into surfaces[l] (rgb_count of each; NULL: neither). */
void haze_aov_job_ray_logged(const haze_aov_job *job, const haze_ray *ray, double u, double time_s,
                             const haze_ray_result *beauty, haze_aov_sums *s, haze_deep_log *logs,
                             haze_deep_surface *surfaces, haze_counters *c);

/* Stores the pixel's layers at index i, averaged over rays. */
void haze_aov_job_store(const haze_aov_job *job, size_t i, const haze_aov_sums *s, int rays);

#endif
