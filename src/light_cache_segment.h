/* The exact optical depth of short segments through the density, shared by the light cache's
 * sweep and its lookups. Private to src/light_cache*.c. */
#ifndef HAZE_LIGHT_CACHE_SEGMENT_H
#define HAZE_LIGHT_CACHE_SEGMENT_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/tree.h"

/* Within this many cache voxels of a point or spot light (along the dominant axis), the depth is
 * integrated all the way to the light: where the rays fan out fastest, interpolating across them
 * would cost accuracy, and the segment is short. */
#define HAZE_LIGHT_CACHE_NEAR 8.0

/* The mean of density's trilinear field (cleaned voxels) over the index-space segment [a, b]:
 * its integral over t in [0, 1] of a + t (b - a), exact. *samples counts the reconstructions. */
double haze_segment_density(haze_accessor *density, const double a[3], const double b[3],
                            uint64_t *samples);

/* The same mean by 2-point Gauss-Legendre on pieces at most a voxel long (2 samples per voxel of
 * the segment's longest axis, at most 64 pieces): exact but for the kinks at the cells' faces,
 * for lookups, where the segment is short and paid for per sample. */
double haze_segment_density_gauss(haze_accessor *density, const double a[3], const double b[3],
                                  uint64_t *samples);

/* sigma times the density's integral over the world segment between the index points q0 and q1
 * of a cache whose index-to-world map is index_to_world (per unit absorption, as the cache holds
 * it); exact: by haze_segment_density, else by haze_segment_density_gauss. */
double haze_light_segment_depth(const double (*index_to_world)[4], double sigma,
                                haze_accessor *density, const double q0[3], const double q1[3],
                                bool exact, uint64_t *samples);

#endif
