/* The deep record of a ray: the stretches it composites, as volumetric samples that each add at
 * most a given opacity to the pixel (docs/deep.md). The compositing calls feed it; NULL in rays
 * without one. */
#ifndef HAZE_INTEGRATOR_DEEP_RECORD_H
#define HAZE_INTEGRATOR_DEEP_RECORD_H

#include "ray_state.h"

/* Starts recording into out (z and z_back in t along the ray). step in (0, 1]: a sample's alpha
 * times the transmittance in front of it stays at most step (unless one stretch alone adds more
 * and cannot be cut: a fully opaque one). */
void haze_deep_record_init(haze_deep_record *r, haze_deep_samples *out, double step);

/* Radiance the ray just gathered (already weighted by its transmittance). */
static inline void haze_deep_record_add(haze_deep_record *r, const double rgb[3])
{
    for (int c = 0; c < 3; ++c)
        r->pending[c] += rgb[c];
}

/* The ray went through [ta, tb]: what was added since the last mark, and the change of its
 * transmittance rs->sum.T since then, are that stretch's. */
void haze_deep_record_mark(haze_deep_record *r, const haze_ray_state *rs, double ta, double tb);

/* Emits the open sample. */
void haze_deep_record_finish(haze_deep_record *r);

#endif
