/* Filling a light cache's leaves: the sweeps along the light and the one-ray-per-voxel fallback.
 * Private to src/light_cache*.c. */
#ifndef HAZE_LIGHT_CACHE_SWEEP_H
#define HAZE_LIGHT_CACHE_SWEEP_H

#include <stdatomic.h>

#include "haze/integrator.h"
#include "haze/parallel.h"
#include "haze/shadow_extent.h"
#include "haze/status.h"
#include "haze/tree.h"

/* What a fill reads and writes: the builder's leaves [0, leaves), already added, are filled with
 * the optical depth per unit absorption toward the light at each voxel. */
typedef struct haze_cache_fill {
    haze_tree_builder *b;
    uint32_t leaves;
    double index_to_world[4][4]; /* the cache's */
    double sigma;                /* extinction per unit density */
    const haze_tree *density;
    const haze_medium *shadow; /* exact shadow rays, per unit absorption */
    const haze_light *light;
    const haze_shadow_extent *extent; /* the light's, or NULL */
    double light_index[3];            /* point and spot: the light in cache index space */
    const haze_executor *ex;
    atomic_uint_fast64_t samples, rays, nodes;
} haze_cache_fill;

/* A directional light's cache whose index z points toward the light: each (i, j) column is
 * integrated exactly from the top down. Needs the trilinear field and a zero background. */
haze_status haze_cache_sweep_columns(haze_cache_fill *f, haze_error *err);

/* A point or spot light's cache: shells of Chebyshev distance from the light, outward, each voxel
 * continued from the plane three voxels nearer the light (an exact shadow ray where that plane
 * is not cached). */
haze_status haze_cache_sweep_shells(haze_cache_fill *f, haze_error *err);

/* One exact shadow ray per voxel (any filter, surfaces, backgrounds). */
void haze_cache_trace(haze_cache_fill *f);

#endif
