/* haze/illustration.h: non-photorealistic effects of illustrative volume rendering.
 *
 * Under the transfer_function model each sample's classified opacity o (per opacity_step_voxels
 * of path) and color c may be changed by these effects, in this order: boundary enhancement and
 * silhouette enhancement (opacity), tone shading (color, in place of Blinn-Phong), feature halos
 * (a dark or bright layer composited into the sample) and distance color blending (color). Each
 * is off unless its block says so; with all off a render is what it was without them. The
 * definitions, units and their reasoning are in docs/illustration.md; the functions below are
 * those definitions, the integrator calls them per sample (src/integrator/illustrate.c).
 *
 * Notation: g is the density gradient's magnitude in density units per voxel length (the world
 * gradient times the voxel size), n = -grad / |grad| the outward normal, v the unit ray
 * direction, l the unit direction toward the light. */
#ifndef HAZE_ILLUSTRATION_H
#define HAZE_ILLUSTRATION_H

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/* o' = min(1, o (1 + strength |n x v|^exponent)): o where the normal faces the eye, raised
 * toward the silhouette. */
typedef struct haze_silhouette {
    bool enabled;
    double strength; /* >= 0 */
    double exponent; /* > 0 */
} haze_silhouette;

/* o' = min(1, o (constant + scale g^exponent)). */
typedef struct haze_boundary {
    bool enabled;
    double constant; /* >= 0: what is kept of the opacity where the field is flat */
    double scale;    /* >= 0 */
    double exponent; /* > 0 */
} haze_boundary;

/* Gooch: with w = (1 + n.l) / 2, c' = w (warm + warm_base c) + (1 - w) (cool + cool_base c). */
typedef struct haze_tone {
    bool enabled;
    float warm[3], cool[3];      /* finite, >= 0 */
    double warm_base, cool_base; /* >= 0: how much of the classified color each adds */
} haze_tone;

/* With f = clamp((depth - start) / (end - start), 0, 1)^exponent, c' = (1 - f) c + f color; depth
 * is the distance from the ray's origin (the eye) in world units. */
typedef struct haze_distance_blend {
    bool enabled;
    double start, end; /* 0 <= start < end, finite */
    double exponent;   /* > 0 */
    float color[3];    /* finite, >= 0 */
} haze_distance_blend;

/* h = min(1, strength max(0, G - g)^exponent), G the largest g on a ring of radius_voxels around
 * the sample in the plane perpendicular to v (HAZE_HALO_RING points); composited into the sample
 * as a layer of opacity h and this color: o' = o + h (1 - o), c' = (o c + h (1 - o) color) / o'. */
typedef struct haze_halo {
    bool enabled;
    double strength;      /* >= 0 */
    double exponent;      /* > 0 */
    double radius_voxels; /* > 0, at most HAZE_HALO_MAX_RADIUS */
    float color[3];       /* finite, >= 0 */
} haze_halo;

#define HAZE_HALO_RING 8 /* at angles 2 pi k / 8 */
#define HAZE_HALO_MAX_RADIUS 64.0

typedef struct haze_illustration {
    haze_silhouette silhouette;
    haze_boundary boundary;
    haze_tone tone;
    haze_distance_blend distance;
    haze_halo halo;
} haze_illustration;

/* Every effect off; the parameters are the defaults a scene block starts from. */
#define HAZE_ILLUSTRATION_DEFAULT                                                                  \
    {                                                                                              \
        {false, 2.0, 4.0}, {false, 0.0, 1.0, 1.0},                                                 \
            {false, {0.4f, 0.4f, 0.0f}, {0.0f, 0.0f, 0.4f}, 0.6, 0.2},                             \
            {false, 0.0, 1.0, 1.0, {0.0f, 0.0f, 0.0f}},                                            \
        {                                                                                          \
            false, 1.0, 1.0, 2.0,                                                                  \
            {                                                                                      \
                0.0f, 0.0f, 0.0f                                                                   \
            }                                                                                      \
        }                                                                                          \
    }

/* Whether any effect is on. */
bool haze_illustration_active(const haze_illustration *il);

/* Whether an effect that is on reads the density gradient (all but distance blending). */
bool haze_illustration_needs_gradient(const haze_illustration *il);

/* The definitions above; opacities in [0, 1]. nxv is |n x v| in [0, 1]. */
double haze_silhouette_opacity(const haze_silhouette *s, double opacity, double nxv);
double haze_boundary_opacity(const haze_boundary *b, double opacity, double g);
void haze_tone_color(const haze_tone *t, const double base[3], double nl, double out[3]);
double haze_distance_weight(const haze_distance_blend *d, double depth); /* f */
void haze_distance_color(const haze_distance_blend *d, const double c[3], double depth,
                         double out[3]);
double haze_halo_strength(const haze_halo *h, double ring_max, double g); /* h */
/* Composites a halo layer of opacity h into (opacity, color) in place. */
void haze_halo_composite(const haze_halo *halo, double h, double *opacity, double color[3]);

#ifdef __cplusplus
}
#endif
#endif
