/* haze/surface_bound.h: per pixel, how far a camera ray can go before it can meet a surface.
 *
 * Every straddling block of a surface index's block grid is projected to the screen (the hull of
 * its 8 corners, grown by a pixel) with its distance from the eye (perspective) or its nearest
 * depth (orthographic); each pixel keeps the least distance of the blocks that cover it. No ray
 * through the pixel meets a straddling block of the grid, so no crossing inside the grid, before
 * that distance: the surface walk over the grid starts there. When the grid holds every
 * straddling block of the index, a pixel no block covers sees no surface at all.
 * docs/surfaces.md. */
#ifndef HAZE_SURFACE_BOUND_H
#define HAZE_SURFACE_BOUND_H

#include <stdbool.h>

#include "haze/camera.h"
#include "haze/parallel.h"
#include "haze/surface_index.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Per pixel of the region [x0, x1) x [y0, y1) of cam's image (row by row), a lower bound of the
 * world distance t at which a ray of the pixel (haze_camera_ray, any position inside the pixel)
 * can meet a straddling block of index's grid: INFINITY where none can. *whole says whether the
 * grid holds every straddling block of the index. Built in parallel through ex (NULL: serially).
 * NULL when there is no grid, a block reaches behind a perspective eye, the blocks would cover
 * the region many times over, or out of memory; the caller frees the array with free(). */
float *haze_surface_depth_bound(const haze_surface_index *index, const haze_camera *cam, int x0,
                                int y0, int x1, int y1, const haze_executor *ex, bool *whole);

#ifdef __cplusplus
}
#endif
#endif
