/* Deep images: per-pixel sample lists and their flattening. See deep.h. */
#include "haze/deep.h"

#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/aov.h"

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

float *haze_deep_values_grow(haze_deep_values *list, size_t n)
{
    if (list->count + n > list->cap) {
        size_t cap = list->cap ? 2 * list->cap : 64;
        while (cap < list->count + n)
            cap *= 2;
        float *grown = realloc(list->items, cap * sizeof *grown);
        if (grown == NULL) {
            list->failed = 1;
            return NULL;
        }
        list->items = grown;
        list->cap = cap;
    }
    float *v = list->items + list->count;
    memset(v, 0, n * sizeof *v);
    list->count += n;
    return v;
}

int haze_deep_log_push(haze_deep_log *log, const haze_deep_stretch *s)
{
    if (log->count == log->cap) {
        const size_t cap = log->cap ? 2 * log->cap : 64;
        haze_deep_stretch *grown = realloc(log->items, cap * sizeof *grown);
        if (grown == NULL) {
            log->failed = 1;
            return 0;
        }
        log->items = grown;
        log->cap = cap;
    }
    log->items[log->count++] = *s;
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
    for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; ++i) {
        if (img->pixels != NULL)
            free(img->pixels[i]);
        if (img->aov != NULL)
            free(img->aov[i]);
    }
    free(img->pixels);
    free(img->aov);
    free(img->aov_names);
    free(img->counts);
    free(img);
}

haze_status haze_deep_image_add_aovs(haze_deep_image *img, int count, const char *const *names,
                                     haze_error *err)
{
    if (img->aov_count != 0 || count < 1 || count > 1024)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "deep image: cannot add %d AOV channels",
                         count);
    for (int k = 0; k < count; ++k)
        if (names[k] == NULL || strlen(names[k]) >= HAZE_DEEP_AOV_NAME_SIZE)
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "deep image: bad AOV channel name");
    const size_t n = (size_t)img->width * (size_t)img->height;
    img->aov_names = calloc((size_t)count, sizeof *img->aov_names);
    img->aov = calloc(n, sizeof *img->aov);
    if (img->aov_names == NULL || img->aov == NULL) {
        free(img->aov_names);
        free(img->aov);
        img->aov_names = NULL;
        img->aov = NULL;
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "deep image: out of memory");
    }
    for (int k = 0; k < count; ++k)
        snprintf(img->aov_names[k], HAZE_DEEP_AOV_NAME_SIZE, "%s", names[k]);
    img->aov_count = count;
    return HAZE_OK;
}

int haze_deep_image_set(haze_deep_image *img, int x, int y, const haze_deep_sample *s, size_t n)
{
    const size_t i = (size_t)y * (size_t)img->width + (size_t)x;
    free(img->pixels[i]);
    img->pixels[i] = NULL;
    img->counts[i] = 0;
    if (img->aov != NULL) {
        free(img->aov[i]);
        img->aov[i] = NULL;
    }
    if (n == 0)
        return 1;
    if (n > UINT32_MAX / 2 || (img->pixels[i] = malloc(n * sizeof *s)) == NULL)
        return 0;
    if (img->aov != NULL &&
        (img->aov[i] = calloc(n * (size_t)img->aov_count, sizeof *img->aov[i])) == NULL) {
        free(img->pixels[i]);
        img->pixels[i] = NULL;
        return 0;
    }
    memcpy(img->pixels[i], s, n * sizeof *s);
    img->counts[i] = (uint32_t)n;
    return 1;
}

int haze_deep_image_set_aovs(haze_deep_image *img, int x, int y, const float *values)
{
    const size_t i = (size_t)y * (size_t)img->width + (size_t)x;
    if (img->aov == NULL || img->counts[i] == 0)
        return 1;
    memcpy(img->aov[i], values, (size_t)img->counts[i] * (size_t)img->aov_count * sizeof *values);
    return 1;
}

uint64_t haze_deep_image_samples(const haze_deep_image *img)
{
    uint64_t n = 0;
    for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; ++i)
        n += img->counts[i];
    return n;
}

/* AOV channel k of every pixel, flattened by its rule (deep.h). */
static void flatten_aov(const haze_deep_image *img, int k, haze_aov_deep_rule rule, float *out)
{
    const size_t stride = (size_t)img->aov_count;
    for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; ++i) {
        const uint32_t n = img->counts[i];
        const float *v = img->aov[i] != NULL ? img->aov[i] + k : NULL;
        double acc = rule == HAZE_AOV_DEEP_PRODUCT ? 1.0 : 0.0, T = 1.0;
        if (rule == HAZE_AOV_DEEP_PIXEL)
            acc = n > 0 && v != NULL ? (double)v[0] : (double)FLT_MAX;
        for (uint32_t j = 0; v != NULL && j < n; ++j) {
            const double x = (double)v[j * stride], a = (double)img->pixels[i][j].rgba[3];
            if (rule == HAZE_AOV_DEEP_OVER)
                acc += T * x;
            else if (rule == HAZE_AOV_DEEP_PRODUCT)
                acc *= x;
            else if (rule == HAZE_AOV_DEEP_SUM)
                acc += x;
            else if (rule == HAZE_AOV_DEEP_SURFACE && a >= 1.0) {
                acc = x;
                break;
            }
            T *= 1.0 - a;
        }
        out[i] = (float)acc;
    }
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
    for (int k = 0; k < img->aov_count; ++k) {
        float *out = haze_image_channel(flat, img->aov_names[k]);
        if (out != NULL)
            flatten_aov(img, k, haze_aov_deep_rule_of(img->aov_names[k]), out);
    }
    return HAZE_OK;
}
