/* Screen coverage of a render: the pixels whose rays can see anything. Private to render.c. */
#ifndef HAZE_RENDER_COVERAGE_H
#define HAZE_RENDER_COVERAGE_H

#include "haze/render.h"

#include <stdint.h>

/* The pixels to trace, or NULL for all of them (coverage off, or out of memory). bound is the
 * surface's depth bound over the region rg when it holds the whole surface, or NULL. */
uint8_t *haze_render_coverage_mask(const haze_volume *vol, const haze_camera *cam,
                                   const haze_render_options *opts, const float *bound,
                                   const haze_pixel_region *rg);

#endif
