/* Motion blur along a ray: every grid read at x - v(x) t (docs/motion_blur.md). */
#ifndef HAZE_INTEGRATOR_BLUR_H
#define HAZE_INTEGRATOR_BLUR_H

#include "ray_state.h"

/* Prepares the ray's blur for the world ray at time_s through motion (which moves). */
void haze_ray_blur_init(haze_ray_blur *b, const struct haze_motion *motion, double time_s,
                        const haze_ray *ray_ws);

/* Moves p, an index point of tree at the ray's t, back along the velocity there:
 * p -= world_to_index(v(x(t))) time_s, v read trilinearly (0 outside the velocity's data). */
void haze_ray_blur_displace(haze_ray_blur *b, const haze_tree *tree, double t, double p[3]);

#endif
