/* haze/image.h: float images with named channels, their PNG preview, and files written whole.
 *
 *   haze_image
 *   +-- width, height, channel_count
 *   +-- channel_names[c]   "R" "G" "B" "A" "Z" "emission.R" ...
 *   +-- channels[c]        width*height floats, index y*width + x, row 0 is the TOP row
 *
 * Each channel is its own allocation, owned by the image. Outputs (OpenEXR files: exr.h):
 *   - haze_png_write: an 8-bit sRGB preview of R,G,B(,A) composited over a background.
 * Writers never emit NaN or inf (such samples become 0) and never modify the image. They write
 * whole files (haze/output.h): a temporary renamed over the target only when everything
 * succeeded, and never over anything but a regular file.
 *
 * Functions here keep no hidden state: calls on different images or paths may run on any threads
 * at once; an image may be read by many threads while nobody writes it. */
#ifndef HAZE_IMAGE_H
#define HAZE_IMAGE_H

#include <stdbool.h>
#include <stddef.h>

#include "haze/output.h"
#include "haze/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HAZE_IMAGE_MAX_CHANNELS 96 /* R G B A Z and every AOV layer (aov.h) */
#define HAZE_IMAGE_MAX_SIDE 65536
#define HAZE_IMAGE_NAME_SIZE 32 /* channel names are shorter than this */

typedef struct haze_image {
    int width, height, channel_count;
    char channel_names[HAZE_IMAGE_MAX_CHANNELS][HAZE_IMAGE_NAME_SIZE];
    float *channels[HAZE_IMAGE_MAX_CHANNELS]; /* width*height floats each; row 0 is the top row */
} haze_image;

/* ---- Images ------------------------------------------------------------------------------ */

/* Makes a zero-filled width x height image with channel_count channels named names[0..count-1].
 * Sizes must be 1..HAZE_IMAGE_MAX_SIDE, 1..HAZE_IMAGE_MAX_CHANNELS channels; names non-empty,
 * unique, shorter than HAZE_IMAGE_NAME_SIZE (names are copied). Caller owns *out and frees it with
 * haze_image_destroy. Thread-safe. */
haze_status haze_image_create(int width, int height, int channel_count, const char *const *names,
                              haze_image **out, haze_error *err);

/* Frees the image and its channels. NULL is a no-op. */
void haze_image_destroy(haze_image *img);

/* The channel called name (exact match), or NULL when absent. Owned by the image; valid until
 * haze_image_destroy. Thread-safe. */
float *haze_image_channel(const haze_image *img, const char *name);

/* Replaces every NaN and infinite sample by 0 in place and returns how many it replaced. Not safe
 * while another thread uses the image. */
size_t haze_image_sanitize(haze_image *img);

/* ---- PNG preview --------------------------------------------------------------------------- */

/* Writes an 8-bit RGB sRGB PNG of the image's premultiplied R, G, B composited over background
 * (linear RGB; NULL is black): out = rgb + (1 - A) * bg, A = 1 when there is no A channel, clamped
 * to [0,1], encoded with the exact sRGB curve and rounded. Non-finite samples count as 0. Fails
 * with HAZE_ERR_INVALID_ARG when R, G or B is missing. Atomic (haze_output). Thread-safe for
 * distinct paths. */
haze_status haze_png_write(const haze_image *img, const char *path, const float background[3],
                           haze_error *err);

/* The same PNG into out's temporary, which stays uncommitted: the caller finishes and commits
 * it (or discards it, as it must on failure), e.g. together with other files of a set. */
haze_status haze_png_write_output(const haze_image *img, haze_output *out,
                                  const float background[3], haze_error *err);

/* The 8-bit sRGB code of a linear value: clamp to [0,1], 12.92 x up to 0.0031308, else
 * 1.055 x^(1/2.4) - 0.055, times 255, rounded to nearest. NaN gives 0. Pure; thread-safe. */
unsigned char haze_srgb_byte(float linear);

#ifdef __cplusplus
}
#endif
#endif
