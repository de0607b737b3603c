/* Images: creation, channel lookup, sanitizing; the sRGB PNG preview. */
#define _POSIX_C_SOURCE 200809L

#include "haze/image.h"

#include <math.h>
#include <png.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- Images ------------------------------------------------------------------------------ */

haze_status haze_image_create(int width, int height, int channel_count, const char *const *names,
                              haze_image **out, haze_error *err)
{
    if (out == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "image: out is NULL");
    *out = NULL;
    if (width <= 0 || height <= 0 || width > HAZE_IMAGE_MAX_SIDE || height > HAZE_IMAGE_MAX_SIDE)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "image: size %dx%d is outside 1..%d on a side",
                         width, height, HAZE_IMAGE_MAX_SIDE);
    if (channel_count <= 0 || channel_count > HAZE_IMAGE_MAX_CHANNELS)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "image: %d channels is outside 1..%d",
                         channel_count, HAZE_IMAGE_MAX_CHANNELS);
    /* Each side is at most 2^16, so a channel has at most 2^32 samples; the total must still fit
     * size_t in bytes, which matters on 32-bit hosts. */
    const size_t samples = (size_t)width * (size_t)height;
    if (samples > SIZE_MAX / sizeof(float) / (size_t)channel_count)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "image: %dx%d with %d channels is too large",
                         width, height, channel_count);
    if (names == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "image: channel names are NULL");
    for (int c = 0; c < channel_count; ++c) {
        if (names[c] == NULL || names[c][0] == '\0')
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "image: channel %d has an empty name", c);
        if (strlen(names[c]) >= HAZE_IMAGE_NAME_SIZE)
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "image: channel name '%.40s...' is longer than %d characters",
                             names[c], HAZE_IMAGE_NAME_SIZE - 1);
        for (int d = 0; d < c; ++d)
            if (strcmp(names[c], names[d]) == 0)
                return haze_fail(err, HAZE_ERR_INVALID_ARG,
                                 "image: channel name '%s' appears twice", names[c]);
    }

    haze_image *img = calloc(1, sizeof *img);
    if (img == NULL)
        goto fail;
    img->width = width;
    img->height = height;
    for (int c = 0; c < channel_count; ++c) {
        img->channels[c] = calloc(samples, sizeof(float));
        if (img->channels[c] == NULL)
            goto fail;
        /* Length checked above, so this copies the terminator too. */
        memcpy(img->channel_names[c], names[c], strlen(names[c]) + 1);
        img->channel_count = c + 1;
    }
    *out = img;
    return HAZE_OK;

fail:
    haze_image_destroy(img);
    return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "image: out of memory for %dx%d x %d channels",
                     width, height, channel_count);
}

void haze_image_destroy(haze_image *img)
{
    if (img == NULL)
        return;
    for (int c = 0; c < img->channel_count; ++c)
        free(img->channels[c]);
    free(img);
}

float *haze_image_channel(const haze_image *img, const char *name)
{
    if (img == NULL || name == NULL)
        return NULL;
    for (int c = 0; c < img->channel_count; ++c)
        if (strcmp(img->channel_names[c], name) == 0)
            return img->channels[c];
    return NULL;
}

size_t haze_image_sanitize(haze_image *img)
{
    if (img == NULL)
        return 0;
    const size_t samples = (size_t)img->width * (size_t)img->height;
    size_t replaced = 0;
    for (int c = 0; c < img->channel_count; ++c) {
        float *p = img->channels[c];
        for (size_t n = 0; n < samples; ++n) {
            if (!isfinite(p[n])) {
                p[n] = 0.0f;
                ++replaced;
            }
        }
    }
    return replaced;
}

/* ---- PNG preview ------------------------------------------------------------------------- */

unsigned char haze_srgb_byte(float linear)
{
    /* In double: the curve is evaluated once per preview sample, and 0.5 lands only 0.016 of a
     * code above a rounding boundary (187.516), so float error could flip codes elsewhere. */
    const double x = (double)linear;
    if (!(x > 0.0)) /* also NaN */
        return 0;
    if (x >= 1.0)
        return 255;
    const double v = x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
    return (unsigned char)floor(v * 255.0 + 0.5);
}

typedef struct png_sink {
    haze_output *out;
    size_t offset;
    haze_error io_err; /* the first write failure, reported instead of libpng's wording */
    bool io_failed;
    char message[200]; /* libpng's own error text */
} png_sink;

static void png_sink_write(png_structp png, png_bytep data, size_t size)
{
    png_sink *s = png_get_io_ptr(png);
    if (haze_output_write_at(s->out, data, size, s->offset, &s->io_err) != HAZE_OK) {
        s->io_failed = true;
        png_error(png, "write failed");
    }
    s->offset += size;
}

static void png_sink_flush(png_structp png)
{
    (void)png;
}

static void png_sink_error(png_structp png, png_const_charp message)
{
    png_sink *s = png_get_error_ptr(png);
    snprintf(s->message, sizeof s->message, "%s", message);
    png_longjmp(png, 1);
}

static void png_sink_warning(png_structp png, png_const_charp message)
{
    /* Warnings do not stop the write and have nowhere to go in a one-line error API. */
    (void)png;
    (void)message;
}

static float finite_or_zero(float v)
{
    return isfinite(v) ? v : 0.0f;
}

/* Fills one 8-bit RGB row. */
static void preview_row(const haze_image *img, const float *const rgb[3], const float *alpha,
                        const float bg[3], int y, unsigned char *row)
{
    const size_t base = (size_t)y * (size_t)img->width;
    for (int x = 0; x < img->width; ++x) {
        const size_t n = base + (size_t)x;
        const float a = alpha != NULL ? finite_or_zero(alpha[n]) : 1.0f;
        for (int c = 0; c < 3; ++c) {
            const float v = finite_or_zero(rgb[c][n]) + (1.0f - a) * bg[c];
            row[3 * x + c] = haze_srgb_byte(v);
        }
    }
}

/* The libpng calls, alone in a function so nothing the caller needs after a longjmp changes
 * between setjmp and the jump. Returns 0 on success, 1 when libpng raised an error. */
static int png_encode(png_structp png, png_infop info, const haze_image *img,
                      const float *const rgb[3], const float *alpha, const float bg[3],
                      unsigned char *row)
{
    if (setjmp(png_jmpbuf(png)))
        return 1;
    png_set_IHDR(png, info, (png_uint_32)img->width, (png_uint_32)img->height, 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    for (int y = 0; y < img->height; ++y) {
        preview_row(img, rgb, alpha, bg, y, row);
        png_write_row(png, row);
    }
    png_write_end(png, info);
    return 0;
}

/* Checks the image and the background; the channels and the background to use go to rgb, alpha
 * and bg. */
static haze_status png_inputs(const haze_image *img, const char *path, const float background[3],
                              const float *rgb[3], const float **alpha, float bg[3],
                              haze_error *err)
{
    if (img == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: image is NULL", path);
    static const char *const rgb_names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
        rgb[c] = haze_image_channel(img, rgb_names[c]);
        if (rgb[c] == NULL)
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: image has no %s channel", path,
                             rgb_names[c]);
    }
    *alpha = haze_image_channel(img, "A");
    for (int c = 0; c < 3; ++c) {
        bg[c] = background != NULL ? background[c] : 0.0f;
        if (!isfinite(bg[c]))
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: background is not finite", path);
    }
    return HAZE_OK;
}

haze_status haze_png_write_output(const haze_image *img, haze_output *out,
                                  const float background[3], haze_error *err)
{
    const char *path = out->path;
    const float *rgb[3], *alpha;
    float bg[3];
    haze_status s = png_inputs(img, path, background, rgb, &alpha, bg, err);
    if (s != HAZE_OK)
        return s;
    png_sink sink = {.out = out};
    png_structp png = NULL;
    png_infop info = NULL;
    unsigned char *row = malloc((size_t)img->width * 3);
    if (row == NULL) {
        s = haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
        goto done;
    }
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink, png_sink_error, png_sink_warning);
    if (png != NULL)
        info = png_create_info_struct(png);
    if (png == NULL || info == NULL) {
        s = haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
        goto done;
    }
    png_set_write_fn(png, &sink, png_sink_write, png_sink_flush);
    if (png_encode(png, info, img, rgb, alpha, bg, row) != 0) {
        if (sink.io_failed)
            s = haze_fail(err, sink.io_err.status, "%s", sink.io_err.message);
        else
            s = haze_fail(err, HAZE_ERR_IO, "%s: %s", path, sink.message);
    }
done:
    png_destroy_write_struct(&png, &info);
    free(row);
    return s;
}

haze_status haze_png_write(const haze_image *img, const char *path, const float background[3],
                           haze_error *err)
{
    if (path == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "png: path is NULL");
    /* Check before creating the temporary, so bad arguments touch no file. */
    const float *rgb[3], *alpha;
    float bg[3];
    haze_status s = png_inputs(img, path, background, rgb, &alpha, bg, err);
    if (s != HAZE_OK)
        return s;
    haze_output out;
    s = haze_output_open(&out, path, err);
    if (s == HAZE_OK)
        s = haze_png_write_output(img, &out, background, err);
    if (s == HAZE_OK)
        return haze_output_commit(&out, err);
    haze_output_discard(&out);
    return s;
}
