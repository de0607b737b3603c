/* haze/light_cache.h: a per-light volume of optical depth toward the light, built once per render.
 *
 * For a directional, point or spot light, the cache holds at each of its voxels the optical depth
 * per unit absorption, sigma * (integral of density) from the voxel's center to the light, found by
 * a shadow ray with the render's shadow settings. Its voxels are `factor` density voxels wide
 * (factor a power of two, raised until the cache fits in max_voxels), and it is stored as a haze
 * tree over every density leaf and non-zero tile (grown by the trilinear footprint), so the same
 * sampler reads it: a shadow becomes one trilinear lookup, exp(-absorption[c] * tau), instead of a
 * ray, traded for the error of interpolating the cached depth. */
#ifndef HAZE_LIGHT_CACHE_H
#define HAZE_LIGHT_CACHE_H

#include <stdint.h>

#include "haze/integrator.h"
#include "haze/parallel.h"
#include "haze/status.h"
#include "haze/tree.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct haze_light_cache_info {
    int factor;      /* density voxels per cache voxel, as built */
    uint64_t voxels; /* cache voxels computed (one shadow ray each) */
    uint32_t leaves; /* cache leaves */
} haze_light_cache_info;

/* Builds the cache of vol->lights[light] (not ambient). opts gives the shadow rays' estimator and
 * filter (their step is vol->shadow_step_voxels). ex may be NULL (serial); counters (may be NULL)
 * receive the shadow rays' work; info may be NULL. The tree is the caller's (haze_tree_destroy). */
haze_status haze_light_cache_build(const haze_volume *vol, int light,
                                   const haze_integrate_options *opts, int factor,
                                   uint64_t max_voxels, const haze_executor *ex, haze_tree **out,
                                   haze_counters *counters, haze_light_cache_info *info,
                                   haze_error *err);

#ifdef __cplusplus
}
#endif
#endif
