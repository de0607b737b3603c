/* Compositing: what a stretch of medium adds to the ray and takes from it, front to back or, for
 * the march, recorded and blended back to front. */
#ifndef HAZE_INTEGRATOR_COMPOSITE_H
#define HAZE_INTEGRATOR_COMPOSITE_H

#include "deep_record.h"
#include "ray_state.h"

/* Composites constant properties over [ta, tb] and updates Z and early termination (a shadow
 * ray's light gain, haze_volume.light_gain, weighs the stretch by its exact mean). */
void haze_ray_composite(haze_ray_state *rs, const haze_props *p, double ta, double tb);

/* A shadow ray's light gain at t from its start: 1 / (1 + light_gain s), s in voxels. */
double haze_ray_gain(const haze_ray_state *rs, double t);

/* Attenuates by optical depth dtau[c] over [ta, tb] (Z assumes tau grows linearly inside); a
 * light gain is the caller's to weigh into dtau. */
void haze_ray_attenuate(haze_ray_state *rs, const double dtau[3], double ta, double tb);

/* Adds radiance that the caller integrated itself (already weighted by transmittance). */
static inline void haze_ray_add(haze_ray_state *rs, const double rgb[3])
{
    for (int c = 0; c < 3; ++c)
        rs->sum.rgb[c] += rgb[c];
    if (rs->deep != NULL)
        haze_deep_record_add(rs->deep, rgb);
}

/* Starts an empty back-to-front record in r (its first 64 stretches live inside it). */
void haze_recorder_init(haze_recorder *r);

/* Blends r's stretches from the far end into the ray's radiance and frees r's memory. */
void haze_recorder_finish(haze_recorder *r, haze_ray_state *rs);

#endif
