/* The deep record of a ray: the stretches it composites, logged front to back for
 * haze_deep_build to merge into volumetric samples (docs/deep.md). The compositing calls feed it;
 * NULL in rays without one. */
#ifndef HAZE_INTEGRATOR_DEEP_RECORD_H
#define HAZE_INTEGRATOR_DEEP_RECORD_H

#include "ray_state.h"

/* Starts recording into log (ta and tb in t along the ray). */
void haze_deep_record_init(haze_deep_record *r, haze_deep_log *log);

/* Radiance the ray just gathered (already weighted by its transmittance). */
static inline void haze_deep_record_add(haze_deep_record *r, const double rgb[3])
{
    for (int c = 0; c < 3; ++c)
        r->pending[c] += rgb[c];
}

/* The ray went through [ta, tb]: what was added since the last mark, and the change of its
 * transmittance rs->sum.T since then, are that stretch's. */
void haze_deep_record_mark(haze_deep_record *r, const haze_ray_state *rs, double ta, double tb);

/* Gives radiance added after the last stretch (none of the estimators leaves any) to it. */
void haze_deep_record_finish(haze_deep_record *r);

#endif
