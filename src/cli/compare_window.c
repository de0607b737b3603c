/* haze compare: reading two parts onto the union of their data windows (compare_window.h). */
#include "compare_window.h"

#include <string.h>

/* img (whose data window is info's) on the grid `window`, zero outside its own window. */
static haze_status place(const haze_image *img, const haze_exr_part_info *info, const int window[4],
                         haze_image **out, haze_error *err)
{
    const char *names[HAZE_IMAGE_MAX_CHANNELS];
    for (int c = 0; c < img->channel_count; ++c)
        names[c] = img->channel_names[c];
    const int w = window[2] - window[0] + 1, h = window[3] - window[1] + 1;
    haze_status s = haze_image_create(w, h, img->channel_count, names, out, err);
    const int dx = info->data_x0 - window[0], dy = info->data_y0 - window[1];
    for (int c = 0; c < img->channel_count && s == HAZE_OK; ++c)
        for (int y = 0; y < img->height; ++y)
            memcpy((*out)->channels[c] + (size_t)(dy + y) * (size_t)w + (size_t)dx,
                   img->channels[c] + (size_t)y * (size_t)img->width,
                   sizeof(float) * (size_t)img->width);
    return s;
}

static int min_int(int a, int b)
{
    return a < b ? a : b;
}

static int max_int(int a, int b)
{
    return a > b ? a : b;
}

haze_status haze_cli_compare_read_pair(const char *const path[2], const int part[2],
                                       haze_image *img[2], int union_window[4], haze_error *err)
{
    haze_exr_part_info info[2];
    img[0] = img[1] = NULL;
    for (int k = 0; k < 2; ++k) {
        const haze_status s = haze_exr_read_part(path[k], part[k], &img[k], &info[k], err);
        if (s != HAZE_OK)
            return s;
    }
    const int w[2] = {info[0].display_x1 - info[0].display_x0 + 1,
                      info[1].display_x1 - info[1].display_x0 + 1};
    const int h[2] = {info[0].display_y1 - info[0].display_y0 + 1,
                      info[1].display_y1 - info[1].display_y0 + 1};
    if (w[0] != w[1] || h[0] != h[1])
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: size %dx%d differs from %dx%d of %s",
                         path[1], w[1], h[1], w[0], h[0], path[0]);
    if (info[0].display_x0 != info[1].display_x0 || info[0].display_y0 != info[1].display_y0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: display window starts at (%d,%d), %s's at (%d,%d)", path[1],
                         info[1].display_x0, info[1].display_y0, path[0], info[0].display_x0,
                         info[0].display_y0);
    union_window[0] = min_int(info[0].data_x0, info[1].data_x0);
    union_window[1] = min_int(info[0].data_y0, info[1].data_y0);
    union_window[2] = max_int(info[0].data_x1, info[1].data_x1);
    union_window[3] = max_int(info[0].data_y1, info[1].data_y1);
    if ((long long)union_window[2] - union_window[0] + 1 > HAZE_IMAGE_MAX_SIDE ||
        (long long)union_window[3] - union_window[1] + 1 > HAZE_IMAGE_MAX_SIDE)
        return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                         "%s: the data windows of %s and %s span more than %d pixels on a side",
                         path[1], path[0], path[1], HAZE_IMAGE_MAX_SIDE);
    for (int k = 0; k < 2; ++k) {
        haze_image *placed = NULL;
        const haze_status s = place(img[k], &info[k], union_window, &placed, err);
        haze_image_destroy(img[k]);
        img[k] = placed;
        if (s != HAZE_OK)
            return s;
    }
    return HAZE_OK;
}
