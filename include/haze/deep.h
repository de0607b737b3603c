/* haze/deep.h: deep images, each pixel a list of volumetric samples.
 *
 *   haze_deep_image
 *   +-- width, height
 *   +-- counts[y*width + x]   samples in the pixel
 *   +-- pixels[y*width + x]   counts[i] haze_deep_sample, sorted front to back, non-overlapping
 *
 * A sample covers the depths [z, z_back] and holds premultiplied R, G, B and the alpha of its own
 * segment, as OpenEXR's "Interpreting OpenEXR Deep Pixels" defines them: compositing the samples
 * front to back with "over" (haze_deep_flatten) gives the flat image. docs/deep.md says how haze
 * makes them and what merging them costs a holdout. */
#ifndef HAZE_DEEP_H
#define HAZE_DEEP_H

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

typedef struct haze_deep_image {
    int width, height;
    uint32_t *counts;
    haze_deep_sample **pixels; /* NULL where counts is 0 */
} haze_deep_image;

/* A width x height image of empty pixels. Caller owns *out (haze_deep_image_destroy). */
haze_status haze_deep_image_create(int width, int height, haze_deep_image **out, haze_error *err);
void haze_deep_image_destroy(haze_deep_image *img); /* NULL is a no-op */

/* Copies n samples into pixel (x, y), replacing what it held; false when out of memory. Calls on
 * distinct pixels may run on any threads at once. */
int haze_deep_image_set(haze_deep_image *img, int x, int y, const haze_deep_sample *s, size_t n);

/* The total number of samples. */
uint64_t haze_deep_image_samples(const haze_deep_image *img);

/* Composites each pixel's samples front to back ("over") into flat's R, G, B, A (which must be
 * the deep image's size): C = sum_i c_i prod_{j<i} (1 - a_j), A likewise. */
haze_status haze_deep_flatten(const haze_deep_image *img, haze_image *flat, haze_error *err);

#ifdef __cplusplus
}
#endif
#endif
