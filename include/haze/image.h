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
 * to a temporary file beside the target and rename it over the target only when everything
 * succeeded, so a failed write leaves neither a partial file nor a stray temporary behind.
 *
 * Functions here keep no hidden state: calls on different images or paths may run on any threads
 * at once; an image may be read by many threads while nobody writes it. */
#ifndef HAZE_IMAGE_H
#define HAZE_IMAGE_H

#include <stdbool.h>
#include <stddef.h>

#include "haze/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HAZE_IMAGE_MAX_CHANNELS 16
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

/* The 8-bit sRGB code of a linear value: clamp to [0,1], 12.92 x up to 0.0031308, else
 * 1.055 x^(1/2.4) - 0.055, times 255, rounded to nearest. NaN gives 0. Pure; thread-safe. */
unsigned char haze_srgb_byte(float linear);

/* ---- Files written whole -------------------------------------------------------------------- */

/* A temporary file beside path ("<path>.tmp.<pid>.<n>", created exclusively with mode 0666 less the
 * umask) that becomes path only on haze_output_commit. Used by the writers above; caller owns the
 * struct, usually on the stack. One thread at a time per struct. */
typedef struct haze_output {
    int fd;           /* open for writing until commit or discard; -1 after */
    const char *path; /* the target; borrowed from the caller, must outlive the struct's use */
    char *temp_path;  /* owned; NULL after commit or discard */
} haze_output;

/* Creates the temporary file. On failure nothing is left on disk and o needs no discard. */
haze_status haze_output_open(haze_output *o, const char *path, haze_error *err);

/* Writes size bytes at byte offset (retries short writes and EINTR). On failure reports
 * "<path>: cannot write: <reason>"; the caller should then discard. */
haze_status haze_output_write_at(haze_output *o, const void *data, size_t size, size_t offset,
                                 haze_error *err);

/* Flushes to disk, closes and renames the temporary over path. On failure the temporary is
 * removed. Either way o is finished (a later discard is a no-op). */
haze_status haze_output_commit(haze_output *o, haze_error *err);

/* Closes and removes the temporary. Safe to call twice, or after commit (then a no-op). */
void haze_output_discard(haze_output *o);

#ifdef __cplusplus
}
#endif
#endif
