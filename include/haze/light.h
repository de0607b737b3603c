/* haze/light.h: lights for single scattering.
 *
 * A directional light has irradiance `color` (already scaled by its intensity) arriving along
 * `direction` (the way the light travels, unit length). A point light has intensity `color` at
 * `position`, falling off as 1/d^2. A spot light is a point light limited to a cone around
 * `direction`, full inside cos_inner and fading smoothly to zero at cos_outer. An ambient light is
 * a constant environment of radiance `color`: it is in-scattered everywhere without shadowing. */
#ifndef HAZE_LIGHT_H
#define HAZE_LIGHT_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum haze_light_type {
    HAZE_LIGHT_DIRECTIONAL = 0,
    HAZE_LIGHT_POINT,
    HAZE_LIGHT_SPOT,
    HAZE_LIGHT_AMBIENT,
} haze_light_type;

typedef struct haze_light {
    haze_light_type type;
    double direction[3];         /* directional and spot: unit, the way the light travels */
    double position[3];          /* point and spot, world space */
    double color[3];             /* color times intensity */
    double cos_inner, cos_outer; /* spot cone */
} haze_light;

/* Henyey-Greenstein phase function for the cosine between the light's travel direction and the
 * direction toward the eye; g in (-1, 1), 0 is isotropic (1 / 4 pi). Pure. */
double haze_phase_hg(double cos_theta, double g);

/* The unit direction from world point p toward light l (not ambient) and the distance to it
 * (infinite for a directional light). False when p is at a point or spot light's position. */
int haze_light_toward(const haze_light *l, const double p[3], double dir[3], double *dist);

#ifdef __cplusplus
}
#endif
#endif
