/* The lights as the medium sees them: shadow rays, each light's contribution at a point, the
 * light lattice of exact's scatter step, and the in-scattered radiance built from them. */
#ifndef HAZE_INTEGRATOR_LIGHTS_H
#define HAZE_INTEGRATOR_LIGHTS_H

#include "sample.h"

/* In-scattered radiance per unit extinction at t whatever the density there (albedo times the
 * lights through shadow rays; 0 unless the medium scatters): through the light lattice when the
 * ray has one. */
void haze_ray_scatter_field(haze_ray_state *rs, double t, double qs[3]);

/* haze_ray_scatter_field where d > 0, else 0. */
void haze_ray_scatter(haze_ray_state *rs, double t, double d, double qs[3]);

/* Under the light lattice, its first point after t (HUGE_VAL when t is out of its range): the
 * light is smooth between lattice points, so quadrature pieces end there. */
double haze_light_lattice_next(haze_ray_state *rs, double t);

#endif
