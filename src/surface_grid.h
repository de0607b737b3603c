/* The surface index's block grid: every 8^3 block of the surface box, with its chessboard distance
 * to the nearest straddling block, so a ray leaps over cubes of blocks that cannot cross the
 * isovalue. Private to surface_index.c and surface.c; surface_index.h has the fields. */
#ifndef HAZE_SURFACE_GRID_H
#define HAZE_SURFACE_GRID_H

#include "haze/parallel.h"
#include "haze/surface_index.h"

/* Builds index->grid over the index's box when the box is at most HAZE_SURFACE_GRID_MAX_BLOCKS
 * blocks and the outside is off the surface; otherwise (or out of memory) leaves it NULL and the
 * walk goes down the tree's levels instead. */
void haze_surface_grid_build(haze_surface_index *index, const haze_executor *ex);

/* The grid's byte of the block at block coordinate b (inside [grid_lo, grid_hi]). */
static inline uint8_t haze_surface_grid_at(const haze_surface_index *ix, const int64_t b[3])
{
    const int64_t x = b[0] - ix->grid_lo[0], y = b[1] - ix->grid_lo[1], z = b[2] - ix->grid_lo[2];
    return ix->grid[(x * ix->grid_n[1] + y) * ix->grid_n[2] + z];
}

/* The leaf index of the 8^3 block holding the 2^3-cell block b of a leaf_of grid. */
static inline uint32_t haze_surface_grid_leaf(const haze_surface_index *ix, const int64_t b[3])
{
    const int64_t x = (b[0] >> 2) - ix->leaf_lo[0], y = (b[1] >> 2) - ix->leaf_lo[1],
                  z = (b[2] >> 2) - ix->leaf_lo[2];
    return ix->leaf_of[(x * ix->leaf_n[1] + y) * ix->leaf_n[2] + z];
}

#endif
