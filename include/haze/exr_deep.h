/* haze/exr_deep.h: deep scanline OpenEXR files of haze deep images (deep.h), written and read
 * through OpenEXR's C core (exr_deep.c, exr_deep_read.c).
 *
 * The file holds one deep scanline part, INCREASING_Y, display and data window
 * (0,0)-(w-1,h-1), FLOAT channels A, B, G, R (premultiplied), Z and ZBack (camera depth), the
 * deep image's AOV channels, and the caller's header attributes; compressed as the options say
 * (NONE, RLE or ZIPS; ZIP, the default, is written as ZIPS; docs/deep.md). Written whole and
 * atomically, like the flat files (output.h). Thread-safe for distinct paths. */
#ifndef HAZE_EXR_DEEP_H
#define HAZE_EXR_DEEP_H

#include "haze/deep.h"
#include "haze/exr.h"

#ifdef __cplusplus
extern "C" {
#endif

/* OpenEXR 3.1's core writes no empty chunk: a scanline without samples gets one null sample (all
 * channels 0, Z and ZBack this far depth) in its first pixel. Compositing never sees it. */
#define HAZE_DEEP_NULL_Z 3.40282347e38f

/* HAZE_ERR_INVALID_ARG, saying which it takes, unless deep output can use compression c: NONE,
 * RLE, ZIPS, or ZIP (written as ZIPS, its one-line form: OpenEXR allows no other for deep). */
haze_status haze_exr_deep_check_compression(haze_exr_compression c, haze_error *err);

/* Writes img to path (opts: only attrs, attr_count and compression are used; NULL: defaults). */
haze_status haze_exr_write_deep(const haze_deep_image *img, const char *path,
                                const haze_exr_options *opts, haze_error *err);

/* The same into out's temporary, which stays uncommitted (the caller commits or discards it). */
haze_status haze_exr_write_deep_output(const haze_deep_image *img, haze_output *out,
                                       const haze_exr_options *opts, haze_error *err);

/* Reads the first part of a deep scanline file (a null sample, as above, is dropped) with channels
 * R, G, B, A, Z and ZBack (HALF, FLOAT or UINT; every other channel becomes an AOV channel of the
 * deep image) into a new deep image.
 * HAZE_ERR_UNSUPPORTED for a file that is not deep scanline or lacks one of those channels. Caller
 * owns *out. */
haze_status haze_exr_read_deep(const char *path, haze_deep_image **out, haze_error *err);

#ifdef __cplusplus
}
#endif
#endif
