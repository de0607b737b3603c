/* The medium's optical properties at a point of the ray: extinction and the sources (emission,
 * fire, the emission grid, in-scattered light, a transfer function's shaded color). */
#ifndef HAZE_INTEGRATOR_MEDIUM_H
#define HAZE_INTEGRATOR_MEDIUM_H

#include "lights.h"

/* Optical properties at t for density d (cleaned): haze_medium_constant plus the in-scattered
 * light (into q) and haze_ray_grid_emission (into j0), the density's sources tinted by the color
 * grid; or the transfer function and shading when the medium classifies. */
void haze_ray_props(haze_ray_state *rs, double t, double d, haze_props *p);

/* The parts of the physical models' properties that depend on density alone: extinction and
 * emission proportional to density. */
void haze_medium_constant(const haze_medium *md, double d, haze_props *p);

/* Radiance per unit length from the emission and temperature grids at t; 0 without them. */
void haze_ray_grid_emission(haze_ray_state *rs, double t, double jf[3]);

#endif
