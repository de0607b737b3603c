/* haze/work_estimate.h: what a render will cost, known before it starts.
 *
 * From the tree, the camera and the options, without taking a sample: the HDDA walks the rays of
 * up to 32 x 32 pixels spread over the image and, from points in their DATA spans, shadow rays to
 * every light, and what they would sample stands for every ray. The estimate counts density
 * reconstructions (primary samples, shadow rays and their samples, the light caches' voxels, at
 * the most the cache could hold) and the memory held at once (the grids, the image and its
 * encoding, the caches). It ignores early termination, so it errs high. A render beyond a limit
 * is refused before it allocates anything, with the estimate and what to change. docs/ranges.md
 * gives the formulas. */
#ifndef HAZE_WORK_ESTIMATE_H
#define HAZE_WORK_ESTIMATE_H

#include <stdint.h>

#include "haze/camera.h"
#include "haze/integrator.h"
#include "haze/render.h"
#include "haze/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct haze_work_estimate {
    double primary_rays;    /* pixels * spp */
    double primary_samples; /* reconstructions along the primary rays, at most */
    double shadow_rays;     /* one per lit sample and light (marched), or per cache voxel */
    double shadow_samples;  /* reconstructions along the shadow rays, at most */
    double cache_voxels;    /* light cache voxels over all lights (cached shadows) */
    double work;            /* primary_samples + shadow_samples */
    double image_bytes;     /* the image, its encoding and the coverage mask */
    double cache_bytes;     /* light caches and directional extent maps */
    double grid_bytes;      /* the grids the volume holds (already loaded) */
    double memory_bytes;    /* all of the above */
} haze_work_estimate;

/* The light cache's factor and voxel budget haze_render uses: light_cache_factor 0 means
 * automatic, the finest factor from 2 that keeps the cache within max(2^18, width * height * spp)
 * voxels; a given factor is doubled only past 2^26 voxels. */
void haze_light_cache_budget(const haze_camera *cam, const haze_render_options *opts, int *factor,
                             uint64_t *max_voxels);

/* The estimate for rendering vol through cam with opts. Pure. */
void haze_work_estimate_compute(const haze_volume *vol, const haze_camera *cam,
                                const haze_render_options *opts, haze_work_estimate *out);

/* Defaults sized to this machine: memory, three quarters of its physical memory (sysconf); work,
 * 1e11 reconstructions per online processor (tens of minutes of one core at typical speeds). */
double haze_work_default_max_memory(void);
double haze_work_default_max_work(void);

/* HAZE_ERR_LIMIT with one line giving the estimate, the limit and the flag that raises it
 * (`--max-work`, `--max-memory`) when e exceeds max_work or max_memory (0: no limit). */
haze_status haze_work_estimate_check(const haze_work_estimate *e, double max_work,
                                     double max_memory, haze_error *err);

#ifdef __cplusplus
}
#endif
#endif
