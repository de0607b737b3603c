/* Deep images: per-pixel sample lists and their flattening. See deep.h. */
#include "haze/deep.h"

#include <stdlib.h>
#include <string.h>

int haze_deep_samples_push(haze_deep_samples *list, const haze_deep_sample *s)
{
    if (list->count == list->cap) {
        const size_t cap = list->cap ? 2 * list->cap : 32;
        haze_deep_sample *grown = realloc(list->items, cap * sizeof *grown);
        if (grown == NULL) {
            list->failed = 1;
            return 0;
        }
        list->items = grown;
        list->cap = cap;
    }
    list->items[list->count++] = *s;
    return 1;
}

haze_status haze_deep_image_create(int width, int height, haze_deep_image **out, haze_error *err)
{
    *out = NULL;
    if (width < 1 || height < 1 || width > HAZE_IMAGE_MAX_SIDE || height > HAZE_IMAGE_MAX_SIDE)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "deep image: bad size %dx%d", width, height);
    haze_deep_image *img = calloc(1, sizeof *img);
    const size_t n = (size_t)width * (size_t)height;
    if (img != NULL) {
        img->counts = calloc(n, sizeof *img->counts);
        img->pixels = calloc(n, sizeof *img->pixels);
    }
    if (img == NULL || img->counts == NULL || img->pixels == NULL) {
        haze_deep_image_destroy(img);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "deep image: out of memory");
    }
    img->width = width;
    img->height = height;
    *out = img;
    return HAZE_OK;
}

void haze_deep_image_destroy(haze_deep_image *img)
{
    if (img == NULL)
        return;
    if (img->pixels != NULL)
        for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; ++i)
            free(img->pixels[i]);
    free(img->pixels);
    free(img->counts);
    free(img);
}

int haze_deep_image_set(haze_deep_image *img, int x, int y, const haze_deep_sample *s, size_t n)
{
    const size_t i = (size_t)y * (size_t)img->width + (size_t)x;
    free(img->pixels[i]);
    img->pixels[i] = NULL;
    img->counts[i] = 0;
    if (n == 0)
        return 1;
    if (n > UINT32_MAX / 2 || (img->pixels[i] = malloc(n * sizeof *s)) == NULL)
        return 0;
    memcpy(img->pixels[i], s, n * sizeof *s);
    img->counts[i] = (uint32_t)n;
    return 1;
}

uint64_t haze_deep_image_samples(const haze_deep_image *img)
{
    uint64_t n = 0;
    for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; ++i)
        n += img->counts[i];
    return n;
}

haze_status haze_deep_flatten(const haze_deep_image *img, haze_image *flat, haze_error *err)
{
    float *ch[4] = {haze_image_channel(flat, "R"), haze_image_channel(flat, "G"),
                    haze_image_channel(flat, "B"), haze_image_channel(flat, "A")};
    if (flat->width != img->width || flat->height != img->height || !ch[0] || !ch[1] || !ch[2] ||
        !ch[3])
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "deep flatten: the flat image needs R, G, B, A and the deep image's size");
    for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; ++i) {
        double acc[4] = {0, 0, 0, 0}, T = 1.0;
        for (uint32_t k = 0; k < img->counts[i]; ++k) {
            const haze_deep_sample *s = &img->pixels[i][k];
            for (int c = 0; c < 4; ++c)
                acc[c] += T * (double)s->rgba[c];
            T *= 1.0 - (double)s->rgba[3];
        }
        for (int c = 0; c < 4; ++c)
            ch[c][i] = (float)acc[c];
    }
    return HAZE_OK;
}
