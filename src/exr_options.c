/* The names of the EXR writer's options and their OpenEXR values (exr_stream.h). */
#include "enum_names.h"
#include "exr_stream.h"

static const char *const half_names[] = {"none", "color", "all"};

int haze_exr_half_parse(const char *name)
{
    return haze_enum_parse(half_names, HAZE_ENUM_COUNT(half_names), name);
}

const char *haze_exr_half_name(haze_exr_half h)
{
    return haze_enum_name(half_names, HAZE_ENUM_COUNT(half_names), (int)h);
}

/* Indexed by haze_exr_compression. */
static const char *const compression_names[] = {"zip",   "none", "rle",  "zips", "piz",
                                                "pxr24", "b44",  "b44a", "dwaa", "dwab"};
static const exr_compression_t compression_values[] = {
    EXR_COMPRESSION_ZIP,  EXR_COMPRESSION_NONE,  EXR_COMPRESSION_RLE, EXR_COMPRESSION_ZIPS,
    EXR_COMPRESSION_PIZ,  EXR_COMPRESSION_PXR24, EXR_COMPRESSION_B44, EXR_COMPRESSION_B44A,
    EXR_COMPRESSION_DWAA, EXR_COMPRESSION_DWAB};
_Static_assert(HAZE_ENUM_COUNT(compression_names) == HAZE_ENUM_COUNT(compression_values),
               "one OpenEXR value per compression name");

int haze_exr_compression_parse(const char *name)
{
    return haze_enum_parse(compression_names, HAZE_ENUM_COUNT(compression_names), name);
}

const char *haze_exr_compression_name(haze_exr_compression c)
{
    return haze_enum_name(compression_names, HAZE_ENUM_COUNT(compression_names), (int)c);
}

bool haze_exr_compression_value(haze_exr_compression c, exr_compression_t *out)
{
    if ((int)c < 0 || (int)c >= HAZE_ENUM_COUNT(compression_values))
        return false;
    *out = compression_values[c];
    return true;
}

int haze_exr_compression_from_value(exr_compression_t v)
{
    for (int i = 0; i < HAZE_ENUM_COUNT(compression_values); ++i)
        if (compression_values[i] == v)
            return i;
    return -1;
}

haze_status haze_exr_check_compression(haze_exr_compression c, bool any_float, haze_error *err)
{
    switch (c) {
    case HAZE_EXR_COMPRESSION_DWAA:
    case HAZE_EXR_COMPRESSION_DWAB:
        return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                         "compression %s: OpenEXR 3.1's C core cannot write it",
                         haze_exr_compression_name(c));
    case HAZE_EXR_COMPRESSION_B44:
    case HAZE_EXR_COMPRESSION_B44A:
        if (any_float)
            return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                             "compression %s needs every channel half (--half all): OpenEXR "
                             "3.1's C core stores FLOAT channels under it in a layout other "
                             "readers decode wrong",
                             haze_exr_compression_name(c));
        return HAZE_OK;
    default:
        return haze_exr_compression_value(c, &(exr_compression_t){EXR_COMPRESSION_NONE})
                   ? HAZE_OK
                   : haze_fail(err, HAZE_ERR_INVALID_ARG, "unknown compression %d", (int)c);
    }
}
