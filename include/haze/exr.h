/* haze/exr.h: OpenEXR files of haze images: writing one (with header attributes), reading one
 * back, reading a header attribute. Implemented on OpenEXR's C core (exr_write.c, exr_read.c);
 * no other file includes openexr.h.
 *
 * The writer never emits NaN or inf (such samples become 0) and never modifies the image; it
 * writes a temporary file beside the target and renames it only when everything succeeded
 * (haze/output.h). Functions here keep no hidden state: calls on different images or paths
 * may run on any threads at once. */
#ifndef HAZE_EXR_H
#define HAZE_EXR_H

#include <stdbool.h>
#include <stddef.h>

#include "haze/image.h"
#include "haze/parallel.h"
#include "haze/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum haze_attr_type {
    HAZE_ATTR_STRING, /* OpenEXR "string" */
    HAZE_ATTR_FLOAT,  /* "float" */
    HAZE_ATTR_INT,    /* "int" */
    HAZE_ATTR_V2F,    /* "v2f" */
    HAZE_ATTR_M44F,   /* "m44f" */
} haze_attr_type;

/* One header attribute, held by value. */
typedef struct haze_attr {
    char name[64]; /* e.g. "worldToCamera", "screenWindowWidth", "haze:scene" */
    haze_attr_type type;
    union {
        char s[256]; /* NUL-terminated */
        float f;
        int i;
        float v2[2];
        float m44[16]; /* row-major, as OpenEXR stores m44f (Imath M44f x[row][col]) */
    } v;
} haze_attr;

typedef struct haze_exr_options {
    /* HALF channels instead of FLOAT. Depth ("Z" or a name ending in ".Z") stays FLOAT because half
     * keeps only 11 bits; other finite samples beyond the half range are clamped to +-65504. */
    bool half;
    const haze_attr *attrs; /* attr_count header attributes, written with their OpenEXR types */
    int attr_count;
    /* Compresses chunks in parallel through this (NULL: on the calling thread); the file is the
     * same byte for byte either way. */
    const haze_executor *executor;
    /* Raw bytes of the chunks compressed at once before they are written (0: 64 MiB); bounds the
     * memory the compressed copies take. */
    size_t batch_bytes;
} haze_exr_options;

#define HAZE_EXR_OPTIONS_DEFAULT                                                                   \
    {                                                                                              \
        false, NULL, 0, NULL, 0                                                                    \
    }

/* Writes img to path as a single-part scanline OpenEXR: ZIP compression, data and display window
 * (0,0)-(w-1,h-1), INCREASING_Y (file y 0 is image row 0, the top), channels added in the image's
 * order (the header lists them sorted by name, as OpenEXR requires). opts NULL means defaults.
 * Non-finite samples are written as 0; img is not modified. Atomic: temp file, then rename. The
 * caller keeps img and opts. Thread-safe for distinct paths. */
haze_status haze_exr_write(const haze_image *img, const char *path, const haze_exr_options *opts,
                           haze_error *err);

/* The same file into out's temporary, which stays uncommitted: the caller finishes and commits it
 * (or discards it, as it must on failure), e.g. together with other files of a set. */
haze_status haze_exr_write_output(const haze_image *img, haze_output *out,
                                  const haze_exr_options *opts, haze_error *err);

/* Reads the first part of a scanline or tiled (level 0) OpenEXR file into a new float image: the
 * data window becomes the image, its top row row 0; channels come in header (sorted) order; HALF,
 * FLOAT and UINT samples are converted to float, values unchanged (NaN stays NaN; see
 * haze_image_sanitize). Deep, subsampled and over-96-channel files are HAZE_ERR_UNSUPPORTED. Caller
 * owns *out (haze_image_destroy). Thread-safe. */
haze_status haze_exr_read(const char *path, haze_image **out, haze_error *err);

/* Reads header attribute name of the first part into *out. HAZE_ERR_NOT_FOUND when absent,
 * HAZE_ERR_UNSUPPORTED when its type is none of haze_attr_type or its string does not fit in
 * 255 bytes. Thread-safe. */
haze_status haze_exr_read_attr(const char *path, const char *name, haze_attr *out, haze_error *err);

#ifdef __cplusplus
}
#endif
#endif
