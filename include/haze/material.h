/* haze/material.h: what the density means optically.
 *
 * Extinction at a point is sigma * density * absorption[c] per world unit, per channel c. The
 * emission-absorption model adds emitted radiance sigma * density * emission[c] per world unit.
 * Voxel values that are NaN, infinite or negative count as zero: the density field is the
 * reconstruction of the cleaned voxels (so every estimator integrates the same field), and
 * samples that read such a voxel are counted (haze_counters.bad_samples).
 *
 * Fire (any model but absorption, when the volume has a temperature grid and fire.intensity > 0)
 * adds emitted radiance per world unit fire.intensity * B(T) * (T / fire.reference_kelvin)^4,
 * with T = value * temperature_scale + temperature_offset in kelvin and B the blackbody color
 * normalized to luminance 1 (blackbody.h); the fourth power is Stefan-Boltzmann's.
 *
 * A color grid (haze_volume.color, a vec3 grid as three trees) multiplies, per channel, the
 * sources proportional to density under the emitting models: emission and albedo (integrator.h).
 *
 * The transfer_function model is the classic visualization look: a transfer function maps the
 * density value to color and opacity per sample; the opacity is per `opacity_step_voxels` of
 * path and is corrected for other lengths (exact exponential compositing does that: extinction
 * -ln(1 - opacity) / that length), and with shading on the color is lit by Blinn-Phong from the
 * density gradient (two-sided), by the scene's directional lights or else a headlight. Its
 * illustration effects (silhouettes, boundaries, tone shading, distance blending, halos) change
 * each sample's opacity and color as illustration.h defines. */
#ifndef HAZE_MATERIAL_H
#define HAZE_MATERIAL_H

#include <stdbool.h>

#include "haze/illustration.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum haze_model {
    HAZE_MODEL_ABSORPTION = 0,      /* transmittance only, like an X-ray: color stays 0 */
    HAZE_MODEL_EMISSION_ABSORPTION, /* self-lit medium */
    HAZE_MODEL_SINGLE_SCATTER,      /* lights, shadows and a phase function (plus emission) */
    HAZE_MODEL_TRANSFER_FUNCTION,   /* classification: transfer function (+ gradient shading) */
} haze_model;

typedef struct haze_fire {
    double intensity;                             /* 0: no fire */
    double temperature_scale, temperature_offset; /* kelvin = value * scale + offset */
    double reference_kelvin;                      /* brightness 1 at this temperature, > 0 */
} haze_fire;

typedef struct haze_shading {
    bool enabled;
    float ambient, diffuse, specular, shininess;
} haze_shading;

typedef struct haze_material {
    haze_model model;
    double sigma;        /* extinction per unit density per world unit, > 0 */
    float absorption[3]; /* per-channel factor on sigma; (1,1,1) is grey */
    float emission[3];   /* emitted radiance per unit density per world unit, over sigma */
    float albedo[3];     /* single_scatter: scattering over extinction, in [0, 1] */
    float phase_g;       /* single_scatter: Henyey-Greenstein asymmetry in (-1, 1) */
    haze_fire fire;
    haze_shading shading;       /* transfer_function */
    double opacity_step_voxels; /* transfer_function: the length its opacities are for */
    double emission_scale; /* emission grid: radiance per world unit per grid unit (x emission) */
    haze_illustration illustration; /* transfer_function: non-photorealistic effects, all off */
} haze_material;

#define HAZE_MATERIAL_DEFAULT                                                                      \
    {                                                                                              \
        HAZE_MODEL_EMISSION_ABSORPTION, 1.0, {1.0f, 1.0f, 1.0f}, {1.0f, 1.0f, 1.0f},               \
            {1.0f, 1.0f, 1.0f}, 0.0f, {0.0, 1.0, 0.0, 1500.0}, {0, 0.2f, 0.8f, 0.4f, 32.0f}, 1.0,  \
            1.0, HAZE_ILLUSTRATION_DEFAULT                                                         \
    }

/* Parses "absorption", "emission_absorption", "single_scatter" or "transfer_function"; returns -1
 * when unknown. */
int haze_model_parse(const char *name);

/* The name haze_model_parse reads. */
const char *haze_model_name(haze_model m);

/* Whether the model emits light, so that the emission, temperature and color grids matter:
 * emission_absorption and single_scatter. */
bool haze_model_emits(haze_model m);

#ifdef __cplusplus
}
#endif
#endif
