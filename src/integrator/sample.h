/* Reconstructing the grids along a ray: the configured filter over cleaned voxels. */
#ifndef HAZE_INTEGRATOR_SAMPLE_H
#define HAZE_INTEGRATOR_SAMPLE_H

#include "ray_state.h"

/* Trilinear reconstruction of acc's tree at index point p from cleaned voxels; *bad when a corner
 * needed cleaning. in_range: p is known to be within the sampler's coordinate limit. */
double haze_sample_clean(haze_accessor *acc, const double p[3], bool in_range, bool *bad);

/* The filter's cleaned reconstruction of g's tree at g's ray at t; *bad as above. */
double haze_grid_sample(haze_grid_ray *g, double t, haze_filter filter, bool in_range, bool *bad);

/* Cleaned density at t; counted. */
double haze_ray_density(haze_ray_state *rs, double t);

/* The color grid's three channels at t (cleaned); counted. */
void haze_ray_color(haze_ray_state *rs, double t, double col[3]);

/* World-space gradient of the density's reconstruction at index point p: haze_sample_gradient
 * (central differences, one voxel) mapped by the transpose of world_to_index; counted as its six
 * samples. haze_ray_gradient takes the point at the ray's t. */
void haze_density_gradient(haze_ray_state *rs, const double p[3], double g_ws[3]);
void haze_ray_gradient(haze_ray_state *rs, double t, double g_ws[3]);

/* Points the density accessor at the leaf a DATA span starts in (the DDA found it already). */
void haze_ray_hint(haze_ray_state *rs, const haze_span *s);

#endif
