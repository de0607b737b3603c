/* Private to haze compare: two images of one part each, put on one grid of pixels.
 *
 * OpenEXR images are data windows inside a display window. Two parts are comparable when their
 * display windows are the same; their pixels are then compared over the union of the two data
 * windows, a sample outside its own file's data window counting as 0 (transparent black), as
 * OpenImageIO's idiff and oiiotool --diff do. */
#ifndef HAZE_CLI_COMPARE_WINDOW_H
#define HAZE_CLI_COMPARE_WINDOW_H

#include "haze/exr.h"
#include "haze/image.h"

/* Part part[k] of path[k], k = 0, 1, as two images of the same size covering the union of
 * their data windows (union_window: x0, y0, x1, y1 inclusive). Fails, naming path[1], when the
 * display windows differ ("size WxH differs from ..." when their sizes do). Caller owns img[0]
 * and img[1] (also on failure: they are NULL or images to destroy). */
haze_status haze_cli_compare_read_pair(const char *const path[2], const int part[2],
                                       haze_image *img[2], int union_window[4], haze_error *err);

#endif
