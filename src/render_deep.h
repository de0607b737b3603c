/* Deep output of a render: each pixel ray's stretches, and its AOV layers' rays' stretches,
 * merged into deep samples that carry the layers (docs/deep.md). Private to render.c. */
#ifndef HAZE_RENDER_DEEP_H
#define HAZE_RENDER_DEEP_H

#include "haze/deep.h"
#include "haze/render.h"

#include "render_aov.h"

/* Per render: the deep image's AOV channels, each with the flat image's channel of the same name
 * and its rule, and where the samples' own transmittance and optical depth go (-1: not asked). */
typedef struct haze_render_deep {
    int aov_count;
    const float *flat[HAZE_AOV_MAX_CHANNELS];
    haze_aov_deep_rule rule[HAZE_AOV_MAX_CHANNELS];
    int T_offset, tau_offset;
} haze_render_deep;

/* Matches deep's AOV channels (NULL: no deep output) to the layers of aov (NULL: none) and to
 * img's channels: they must be the flat image's AOV channels, in the layers' order. */
haze_status haze_render_deep_init(haze_render_deep *d, const haze_deep_image *deep,
                                  const haze_aov_job *aov, haze_image *img, haze_error *err);

/* The pixel's one ray through in, and its AOV layers' rays (aov may be NULL), with their deep
 * samples appended to list (t along the ray, within [t0, t1]: --near/--far; time_s: the ray's
 * shutter time) and, with layers, their AOV values to values; res and sums as haze_integrator_ray
 * and haze_aov_job_ray fill them.
 */
void haze_render_deep_ray(const haze_render_deep *d, const haze_integrator *in,
                          const haze_aov_job *aov, const haze_render_options *o,
                          const haze_ray *ray, double t0, double t1, double u, double time_s,
                          haze_ray_result *res, haze_aov_sums *sums, haze_deep_samples *list,
                          haze_deep_values *values, haze_counters *c);

/* Puts the pixel's samples into deep at (x, y), their t turned into camera depth; the AOV
 * channels the merge leaves (the pixel's depths, a surface's normal and position) come from the
 * flat layers at index i. False when out of memory. */
bool haze_render_deep_store(const haze_render_deep *d, const haze_camera *cam,
                            haze_deep_image *deep, const haze_ray *ray, int x, int y, size_t i,
                            haze_deep_samples *list, haze_deep_values *values);

#endif
