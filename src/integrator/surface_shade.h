/* The surface inside a ray: where a primary ray meets it, and its shading there, lit by the
 * scene's lights through the fog (shadow rays stop at the surface too). See docs/surfaces.md. */
#ifndef HAZE_INTEGRATOR_SURFACE_SHADE_H
#define HAZE_INTEGRATOR_SURFACE_SHADE_H

#include "ray_state.h"

/* The first hit of the world ray on md's surface over [t0, t1], its walk over the block grid
 * from t_skip when later (no straddling block of the grid is before it); false without one.
 * Counts its blocks and cells into c. */
bool haze_ray_surface_hit(const haze_medium *md, const haze_ray *ray, double t0, double t1,
                          double t_skip, haze_surface_hit *hit, haze_counters *c);

/* Whether the world ray meets md's surface anywhere over [t0, t1] (a shadow ray: no root is
 * refined, no normal computed). Counts into c. */
bool haze_ray_surface_occluded(const haze_medium *md, const haze_ray *ray, double t0, double t1,
                               haze_counters *c);

/* The radiance the surface sends back along ray at hit with md's shader: for diffuse, each light
 * (ambient unshadowed) through a shadow ray of the shadow medium from just off the surface. */
void haze_ray_surface_shade(const haze_medium *md, const haze_medium *shadow,
                            haze_shadow_ray_fn trace_shadow, const haze_ray *ray,
                            const haze_surface_hit *hit, double u, double rgb[3], haze_counters *c);

#endif
