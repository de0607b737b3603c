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

/* Which channels are stored as HALF. Depth ("Z" or a name ending in ".Z") is a position, where
 * half's 11 bits cost too much, so COLOR keeps it FLOAT; ALL makes it half too. The values keep
 * the old bool meaning: false is NONE, true is COLOR. */
typedef enum haze_exr_half {
    HAZE_EXR_HALF_NONE = 0,
    HAZE_EXR_HALF_COLOR = 1,
    HAZE_EXR_HALF_ALL = 2,
} haze_exr_half;

/* "none", "color", "all": the value, or -1 when unknown (or NULL); the name, or "unknown". */
int haze_exr_half_parse(const char *name);
const char *haze_exr_half_name(haze_exr_half h);

/* The compressions OpenEXR 3.1's core writes, ZIP (16 lines per chunk) first as the default.
 * NONE, RLE, ZIPS, ZIP and PIZ are lossless; PXR24 rounds FLOAT to 24 bits (HALF is lossless);
 * B44 and B44A are lossy on HALF channels; DWAA and DWAB are named (files may use them) but the
 * core cannot write them (haze_exr_check_compression). */
typedef enum haze_exr_compression {
    HAZE_EXR_COMPRESSION_ZIP = 0,
    HAZE_EXR_COMPRESSION_NONE,
    HAZE_EXR_COMPRESSION_RLE,
    HAZE_EXR_COMPRESSION_ZIPS,
    HAZE_EXR_COMPRESSION_PIZ,
    HAZE_EXR_COMPRESSION_PXR24,
    HAZE_EXR_COMPRESSION_B44,
    HAZE_EXR_COMPRESSION_B44A,
    HAZE_EXR_COMPRESSION_DWAA,
    HAZE_EXR_COMPRESSION_DWAB,
} haze_exr_compression;

/* Lower-case names as above ("zip", "dwaa"): the value, or -1 when unknown (or NULL); the name,
 * or "unknown". The OpenEXR header stores the same names' upper-case attribute value. */
int haze_exr_compression_parse(const char *name);
const char *haze_exr_compression_name(haze_exr_compression c);

/* Whether OpenEXR 3.1's core writes compression c correctly for these channels: it cannot
 * write DWAA or DWAB at all, and stores FLOAT channels under B44 and B44A in a layout other
 * readers (OpenEXR's C++ library, OpenImageIO) decode wrong, so those two need every channel
 * HALF (any_float false). HAZE_ERR_UNSUPPORTED with the reason otherwise. Pure; thread-safe. */
haze_status haze_exr_check_compression(haze_exr_compression c, bool any_float, haze_error *err);

typedef struct haze_exr_options {
    /* HALF channels instead of FLOAT (see haze_exr_half); finite samples beyond the half range
     * are clamped to +-65504. */
    haze_exr_half half;
    const haze_attr *attrs; /* attr_count header attributes, written with their OpenEXR types */
    int attr_count;
    /* Compresses chunks in parallel through this (NULL: on the calling thread); the file is the
     * same byte for byte either way. */
    const haze_executor *executor;
    /* Raw bytes of the chunks compressed at once before they are written (0: 64 MiB); bounds the
     * memory the compressed copies take. */
    size_t batch_bytes;
    haze_exr_compression compression;
    /* Tiled output (one level, tiles of tile_width x tile_height pixels) when both are positive;
     * 0, 0: scanlines. */
    int tile_width, tile_height;
    /* The display window is (0,0)-(display_width-1, display_height-1) and the image is the data
     * window starting at pixel (data_x, data_y) of it, row 0 at the top; 0, 0 for the display
     * size means the image's own size (and data_x, data_y must then be 0). */
    int display_width, display_height;
    int data_x, data_y;
} haze_exr_options;

#define HAZE_EXR_OPTIONS_DEFAULT                                                                   \
    {                                                                                              \
        HAZE_EXR_HALF_NONE, NULL, 0, NULL, 0, HAZE_EXR_COMPRESSION_ZIP, 0, 0, 0, 0, 0, 0           \
    }

/* Writes img to path as a single-part OpenEXR: scanlines or tiles, the options' compression (ZIP
 * by default), display window and data window (by default both (0,0)-(w-1,h-1)), INCREASING_Y (file
 * y 0 is image row 0, the top), channels added in the image's order (the header lists them sorted
 * by name, as OpenEXR requires). opts NULL means defaults. Non-finite samples are written as 0; img
 * is not modified. Atomic: temp file, then rename. The caller keeps img and opts. Thread-safe for
 * distinct paths. */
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

/* Where one part's pixels sit and how they are stored. Windows are OpenEXR's, inclusive corners
 * in file pixel coordinates (y down: INCREASING_Y files store row 0 first). */
typedef struct haze_exr_part_info {
    char name[64]; /* the part's "name" attribute, "" when it has none (or it is longer) */
    int data_x0, data_y0, data_x1, data_y1;
    int display_x0, display_y0, display_x1, display_y1;
    int tile_width, tile_height; /* 0, 0: scanlines */
    bool deep;
    int compression; /* haze_exr_compression, or -1 for one haze does not name */
} haze_exr_part_info;

/* The number of parts in path (1 for a single-part file). Thread-safe. */
haze_status haze_exr_part_count(const char *path, int *count, haze_error *err);

/* Reads part `part` (from 0) of path like haze_exr_read, and its windows and storage into *info
 * (may be NULL). With out NULL only the header is read. Caller owns *out. Thread-safe. */
haze_status haze_exr_read_part(const char *path, int part, haze_image **out,
                               haze_exr_part_info *info, haze_error *err);

/* Reads header attribute name of the first part into *out. HAZE_ERR_NOT_FOUND when absent,
 * HAZE_ERR_UNSUPPORTED when its type is none of haze_attr_type or its string does not fit in
 * 255 bytes. Thread-safe. */
haze_status haze_exr_read_attr(const char *path, const char *name, haze_attr *out, haze_error *err);

/* A part's header as haze writes it back: the attributes of part 0 other than those OpenEXR's
 * writer sets from the options (channels, compression, windows, line order, pixel aspect ratio,
 * tiles, ...), in file order, and the half mode its channel types are. */
#define HAZE_EXR_HEADER_MAX_ATTRS 64
typedef struct haze_exr_header {
    haze_attr attrs[HAZE_EXR_HEADER_MAX_ATTRS];
    int attr_count;
    haze_exr_half half;
} haze_exr_header;

/* Reads path's header into *out (about 20 KB: not for the stack of a worker thread). An
 * attribute haze_attr cannot hold, or channel types no half mode gives, is
 * HAZE_ERR_UNSUPPORTED naming it. Thread-safe. */
haze_status haze_exr_read_header(const char *path, haze_exr_header *out, haze_error *err);

#ifdef __cplusplus
}
#endif
#endif
