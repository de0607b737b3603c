/* haze/light_cache.h: a per-light volume of optical depth toward the light, built once per render.
 *
 * For a directional, point or spot light, the cache holds at each of its voxels the optical depth
 * per unit absorption, sigma * (integral of density) from the voxel's center to the light. Its
 * voxels are `factor` density voxels wide (factor a power of two, raised until the cache fits in
 * max_voxels), and it is stored as a haze tree over the space where the density's field may be
 * non-zero (grown by the trilinear footprint), so the same sampler reads it.
 *
 * A directional light's cache is aligned with the light (index z points toward it), so each of
 * its (i, j) columns is one ray and is integrated exactly, voxel to voxel, in one sweep; a point
 * or spot light's is aligned with the density and swept shell by shell outward from the light,
 * each voxel's depth continued from the plane three voxels nearer the light. A lookup takes the
 * depth on the cache plane nearest p toward the light and adds the exact depth of the short
 * segment from p to it (docs/estimators.md, "The light cache"). */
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

/* A built cache: read-only, so any number of threads may look it up at once. */
typedef struct haze_light_cache {
    haze_tree *tree;       /* the optical depth per unit absorption at each cache voxel */
    haze_light light;      /* a copy of the light it was built for */
    bool aligned;          /* index z points toward the (directional) light */
    bool segment;          /* lookups add the exact depth from p to the plane they read */
    double sigma;          /* extinction per unit density (the segment's) */
    double light_index[3]; /* point and spot: the light in the cache's index space */
} haze_light_cache;

typedef struct haze_light_cache_info {
    int factor;      /* density voxels per cache voxel, as built */
    uint64_t voxels; /* cache voxels computed */
    uint32_t leaves; /* cache leaves */
    uint64_t rays;   /* full shadow rays the build traced (where a sweep could not continue) */
    bool swept;      /* built by the sweep (false: one shadow ray per voxel) */
} haze_light_cache_info;

/* Builds the cache of vol->lights[light] (not ambient). opts gives the filter: the sweep needs
 * trilinear, no surface and a zero background, else each voxel traces an exact shadow ray (their
 * step is irrelevant: the cache is exact along its rays). ex may be NULL (serial); counters (may
 * be NULL) receive the build's samples and rays; info may be NULL. The cache is the caller's
 * (haze_light_cache_destroy). */
haze_status haze_light_cache_build(const haze_volume *vol, int light,
                                   const haze_integrate_options *opts, int factor,
                                   uint64_t max_voxels, const haze_executor *ex,
                                   haze_light_cache **out, haze_counters *counters,
                                   haze_light_cache_info *info, haze_error *err);

void haze_light_cache_destroy(haze_light_cache *c);

/* A bound on the density samples the sweep reads per cache voxel for a light of this type at this
 * factor (for work estimates): its segments cross at most 3 (len + 1) cell faces. */
double haze_light_cache_sweep_samples(haze_light_type type, int factor);

/* The optical depth per unit absorption from world point p to the light. cache_acc is an accessor
 * of c->tree and density_acc one of the density tree (both the caller's, one per thread);
 * *samples counts the density samples of the segment. */
double haze_light_cache_depth(const haze_light_cache *c, haze_accessor *cache_acc,
                              haze_accessor *density_acc, const double p[3], uint64_t *samples);

#ifdef __cplusplus
}
#endif
#endif
