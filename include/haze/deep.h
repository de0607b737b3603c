/* haze/deep.h: deep images, each pixel a list of volumetric samples.
 *
 *   haze_deep_image
 *   +-- width, height
 *   +-- counts[y*width + x]   samples in the pixel
 *   +-- pixels[y*width + x]   counts[i] haze_deep_sample, sorted front to back, non-overlapping
 *
 *   +-- aov_count, aov_names  AOV channels every sample carries (0: none)
 *   +-- aov[y*width + x]      counts[i] * aov_count floats, sample by sample
 *
 * A sample covers the depths [z, z_back] and holds premultiplied R, G, B and the alpha of its own
 * segment, as OpenEXR's "Interpreting OpenEXR Deep Pixels" defines them: compositing the samples
 * front to back with "over" (haze_deep_flatten) gives the flat image. docs/deep.md says how haze
 * makes them, what merging them costs a holdout, and what each AOV channel holds in a sample. */
#ifndef HAZE_DEEP_H
#define HAZE_DEEP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "haze/image.h"
#include "haze/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The default bound on the opacity a sample adds to its pixel (haze render --deep-alpha-step). */
#define HAZE_DEEP_ALPHA_STEP_DEFAULT 0.2

typedef struct haze_deep_sample {
    float z, z_back; /* camera depth (the integrator's: t along the ray) */
    float rgba[4];   /* premultiplied color, and the segment's own alpha */
} haze_deep_sample;

/* A growable list of samples (one ray's, or a pixel's). items is malloc'd; free it. */
typedef struct haze_deep_samples {
    haze_deep_sample *items;
    size_t count, cap;
    int failed; /* out of memory: the list is incomplete */
} haze_deep_samples;

/* Appends s; false when out of memory (then failed is set and the list stays as it was). */
int haze_deep_samples_push(haze_deep_samples *list, const haze_deep_sample *s);

/* A growable list of floats (the AOV values of a list of samples). items is malloc'd; free it. */
typedef struct haze_deep_values {
    float *items;
    size_t count, cap;
    int failed;
} haze_deep_values;

/* Appends n zeros and returns them, or NULL when out of memory (then failed is set). */
float *haze_deep_values_grow(haze_deep_values *list, size_t n);

#define HAZE_DEEP_AOV_NAME_SIZE 40

typedef struct haze_deep_image {
    int width, height;
    uint32_t *counts;
    haze_deep_sample **pixels; /* NULL where counts is 0 */
    int aov_count;             /* AOV channels per sample */
    char (*aov_names)[HAZE_DEEP_AOV_NAME_SIZE];
    float **aov; /* per pixel: counts[i] * aov_count values; NULL where none */
} haze_deep_image;

/* A width x height image of empty pixels. Caller owns *out (haze_deep_image_destroy). */
haze_status haze_deep_image_create(int width, int height, haze_deep_image **out, haze_error *err);
void haze_deep_image_destroy(haze_deep_image *img); /* NULL is a no-op */

/* Gives every sample count AOV channels named names ("emission.R", ...; at most 39 bytes each),
 * before any pixel is set. HAZE_ERR_INVALID_ARG when a name is too long or channels exist. */
haze_status haze_deep_image_add_aovs(haze_deep_image *img, int count, const char *const *names,
                                     haze_error *err);

/* Copies n samples into pixel (x, y), replacing what it held (its AOV values become 0); false
 * when out of memory. Calls on distinct pixels may run on any threads at once. */
int haze_deep_image_set(haze_deep_image *img, int x, int y, const haze_deep_sample *s, size_t n);

/* Copies the pixel's AOV values (counts * aov_count floats, sample by sample), after
 * haze_deep_image_set; false when out of memory. */
int haze_deep_image_set_aovs(haze_deep_image *img, int x, int y, const float *values);

/* The total number of samples. */
uint64_t haze_deep_image_samples(const haze_deep_image *img);

/* Composites each pixel's samples front to back ("over") into flat's R, G, B, A (which must be
 * the deep image's size): C = sum_i c_i prod_{j<i} (1 - a_j), A likewise. Each AOV channel that
 * flat also has is flattened by its layer's rule (haze_aov_deep_rule_of): radiance with "over",
 * transmittance as a product, optical depth as a sum, the pixel's depths from any sample, a
 * surface's normal and position from its opaque sample. */
haze_status haze_deep_flatten(const haze_deep_image *img, haze_image *flat, haze_error *err);

/* ---- A ray's stretches, before they are merged into samples --------------------------------- */

/* One stretch the integrator composited (a march step, a voxel cell, a quadrature piece). */
typedef struct haze_deep_stretch {
    double ta, tb; /* t along the ray */
    double T[3];   /* the ray's transmittance per channel after it */
    double C[3];   /* radiance it added, already weighted by the transmittance in front of it */
} haze_deep_stretch;

/* A ray's stretches, front to back. items is malloc'd; free it. */
typedef struct haze_deep_log {
    haze_deep_stretch *items;
    size_t count, cap;
    int failed; /* out of memory: the log is incomplete */
} haze_deep_log;

/* Appends s; false when out of memory (then failed is set). */
int haze_deep_log_push(haze_deep_log *log, const haze_deep_stretch *s);

/* What ends a ray opaquely: a surface at t (its sample has alpha 1 and no depth), or none. */
typedef struct haze_deep_surface {
    bool found;
    double t;
    double rgb[3]; /* what the surface sends (before the fog in front of it) */
} haze_deep_surface;

#define HAZE_DEEP_MAX_LAYERS 18 /* emission, scatter and 16 light groups */

/* The AOV values haze_deep_build gives each sample, at these offsets in a sample's stride floats:
 * per radiance layer its R, G, B from its own log of the same ray (the layers' rays take the
 * beauty's steps), the sample's own per-channel transmittance and optical depth. Channels the
 * build does not know stay 0. */
typedef struct haze_deep_layers {
    int stride;
    int count;                         /* radiance layers, at offsets 0, 3, ... */
    const haze_deep_log *logs;         /* per layer */
    const haze_deep_surface *surfaces; /* per layer: what it sees on the surface */
    int T_offset, tau_offset;          /* -1: not asked */
    double ray_tau[3]; /* the ray's optical depth (its flat tau), which the samples' add up to */
} haze_deep_layers;

/* Merges a ray's log into samples appended to out (z and z_back in t), each adding at most
 * alpha_step opacity to the pixel (docs/deep.md), then the surface's opaque sample. With layers
 * (NULL: none), each sample's stride AOV values are appended to values. */
void haze_deep_build(const haze_deep_log *log, const haze_deep_surface *surface, double alpha_step,
                     const haze_deep_layers *layers, haze_deep_samples *out,
                     haze_deep_values *values);

#ifdef __cplusplus
}
#endif
#endif
