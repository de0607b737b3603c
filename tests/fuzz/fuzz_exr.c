/* libFuzzer target for the OpenEXR reader (what haze compare reads): the input bytes are an .exr
 * file. It is read whole with haze_exr_read, and two header attributes with haze_exr_read_attr
 * (one haze writes, one OpenEXR requires). Any error status is fine; a crash, a leak, a sanitizer
 * report or a hang is a bug, as is a failure without a message or an image that breaks its own
 * invariants. The same file builds the corpus replay (replay_main.c) without libFuzzer. */
#include "fuzz_temp.h"
#include "haze/exr.h"
#include "haze/image.h"

#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_error(haze_status s, const haze_error *err)
{
    if (s != HAZE_OK && err->message[0] == '\0')
        abort(); /* every failure must say what went wrong */
}

/* A read image has a size within the limits, named channels and every sample in memory (the
 * last sample of each channel is touched, so ASan sees a short buffer). */
static void check_image(const haze_image *img)
{
    if (img->width < 1 || img->height < 1 || img->width > HAZE_IMAGE_MAX_SIDE ||
        img->height > HAZE_IMAGE_MAX_SIDE || img->channel_count < 1 ||
        img->channel_count > HAZE_IMAGE_MAX_CHANNELS)
        abort();
    const size_t n = (size_t)img->width * (size_t)img->height;
    volatile float sink = 0.0f;
    for (int c = 0; c < img->channel_count; ++c) {
        if (img->channel_names[c][0] == '\0' || img->channels[c] == NULL)
            abort();
        sink += img->channels[c][0] + img->channels[c][n - 1];
    }
    (void)sink;
}

static void read_attr(const char *path, const char *name)
{
    haze_attr attr;
    haze_error err;
    memset(&attr, 0, sizeof attr);
    const haze_status s = haze_exr_read_attr(path, name, &attr, &err);
    if (s == HAZE_ERR_NOT_FOUND)
        return;
    check_error(s, &err);
    if (s == HAZE_OK && attr.type == HAZE_ATTR_STRING &&
        memchr(attr.v.s, '\0', sizeof attr.v.s) == NULL)
        abort(); /* strings come back NUL-terminated */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = haze_fuzz_write_temp(0, "exr", ".exr", data, size);
    if (path == NULL)
        return 0;
    haze_image *img = NULL;
    haze_error err;
    const haze_status s = haze_exr_read(path, &img, &err);
    check_error(s, &err);
    if ((s == HAZE_OK) != (img != NULL))
        abort(); /* an image exactly when the read succeeded */
    if (img != NULL)
        check_image(img);
    haze_image_destroy(img);
    read_attr(path, "haze:scene");
    read_attr(path, "screenWindowWidth");
    return 0;
}
