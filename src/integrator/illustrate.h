/* The illustration effects on a classified sample of the ray (haze/illustration.h defines them;
 * docs/illustration.md has the reasoning). */
#ifndef HAZE_INTEGRATOR_ILLUSTRATE_H
#define HAZE_INTEGRATOR_ILLUSTRATE_H

#include "sample.h"

/* Applies the medium's effects that are on to the sample at t, whose world gradient is g (zero
 * when no effect reads it): opacity (per opacity step, in [0, 1]) and color change in place. The
 * halo reads the gradient on its ring (HAZE_HALO_RING more gradients). Counted. */
void haze_ray_illustrate(haze_ray_state *rs, double t, const double g[3], double *opacity,
                         double color[3]);

/* World length of a voxel: the cube root of its volume, from world_to_index (0 if singular). */
double haze_illustrate_voxel_length(const double world_to_index[4][4]);

#endif
