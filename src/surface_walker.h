/* The surface walk's state and its test of one cell: the corners' range, then the cubic along the
 * ray and its first root. Private to surface.c (the block walks around it); surface.h. */
#ifndef HAZE_SURFACE_WALKER_H
#define HAZE_SURFACE_WALKER_H

#include "haze/sampler.h"
#include "haze/surface.h"

#include "surface_cubic.h"
#include "surface_range.h"

#include <math.h>
#include <string.h>

typedef struct walker {
    const haze_surface_index *index;
    const haze_tree *tree;
    haze_accessor acc;
    double o[3], d[3]; /* the ray in index space; t stays the world distance */
    double inv[3];     /* 1 / d (0 where d is 0): a face at x is crossed at (x - o) * inv */
    int step[3];       /* the sign of d: the DDA's step per axis */
    int up[3];         /* 1 where d > 0: a block's exit face is its upper one */
    double iso;
    bool any; /* an occlusion query: whether there is a crossing, not where */
    int sign; /* sign of field - iso where the walk is (0: not known yet) */
    /* The nodes around the block being walked: the upper node of the 4096^3 block, the lower node
     * of the 128^3 block, the leaf of the 8^3 block; NULL where that block is a tile. */
    const haze_upper *upper;
    uint32_t upper_index;
    const haze_lower *lower;
    uint32_t lower_index;
    const haze_leaf *leaf;
    uint32_t leaf_index;
    /* The constant tile the block being walked lies in (when in_tile): [tile_lo, tile_end). */
    bool in_tile;
    int64_t tile_lo[3], tile_end[3];
    float tile_value;
    bool found;
    bool hit_in_cell; /* the hit came from a cell's cubic (hit_cell, hit_corner) */
    double t_hit;
    int32_t hit_cell[3];
    float hit_corner[8];
    haze_surface_stats st;
} walker;

static inline int haze_sign_of(double v)
{
    return (v > 0.0) - (v < 0.0);
}

/* The 8 corner values of the cell at integer corner c (ordered dx*4 + dy*2 + dz): from the leaf
 * and its neighbor blocks, from the tile when the cell is inside it, else through the accessor.
 * True when they are all the tile's value. */
static inline bool haze_walker_cell_corners(walker *w, const int64_t c[3], float f[8])
{
    if (w->leaf != NULL) {
        haze_leaf_cell(w->tree, w->leaf, (int32_t)c[0], (int32_t)c[1], (int32_t)c[2], f);
        return false;
    }
    if (w->in_tile && c[0] + 1 < w->tile_end[0] && c[1] + 1 < w->tile_end[1] &&
        c[2] + 1 < w->tile_end[2]) {
        for (int n = 0; n < 8; ++n)
            f[n] = w->tile_value;
        return true;
    }
    for (int n = 0; n < 8; ++n)
        f[n] = haze_accessor_value(&w->acc, (int32_t)(c[0] + ((n >> 2) & 1)),
                                   (int32_t)(c[1] + ((n >> 1) & 1)), (int32_t)(c[2] + (n & 1)));
    return false;
}

/* The cell at integer corner (i, j, k) over t in [ta, tb]. */
static inline bool haze_walker_visit_cell(walker *w, const int64_t cell[3], double ta, double tb)
{
    float f[8];
    float lo, hi;
    if (haze_walker_cell_corners(w, cell, f)) {
        lo = haze_surface_lesser(INFINITY, f[0]);
        hi = haze_surface_greater(-INFINITY, f[0]);
    } else {
        lo = INFINITY;
        hi = -INFINITY;
        for (int n = 0; n < 8; ++n) {
            lo = haze_surface_lesser(lo, f[n]);
            hi = haze_surface_greater(hi, f[n]);
        }
    }
    /* The field is a convex combination of the corners: all on one side, no crossing. */
    if ((double)lo > w->iso || (double)hi < w->iso) {
        w->sign = (double)lo > w->iso ? 1 : -1;
        return false;
    }
    w->st.cells++;
    double a[3];
    for (int ax = 0; ax < 3; ++ax)
        a[ax] = (w->o[ax] - (double)cell[ax]) + w->d[ax] * ta;
    double c[4];
    haze_cell_cubic(f, w->iso, a, w->d, c);
    const int s0 = haze_sign_of(c[0]);
    double s = -1.0;
    if (w->sign != 0 && s0 != 0 && s0 != w->sign) {
        s = 0.0; /* the sign flipped on the face between the last cell and this one */
    } else if (w->any) {
        const int s1 = haze_sign_of(haze_cubic_at(c, tb - ta));
        if ((s0 != 0 && s1 != 0 && s0 != s1) || haze_cubic_has_root(c, tb - ta))
            s = 0.0; /* somewhere in the cell: enough for an occlusion query */
    } else {
        s = haze_cubic_first_root(c, tb - ta);
    }
    if (s < 0.0) {
        const int s1 = haze_sign_of(haze_cubic_at(c, tb - ta));
        if (s1 != 0)
            w->sign = s1;
        return false;
    }
    w->found = true;
    w->hit_in_cell = true;
    w->t_hit = ta + s;
    memcpy(w->hit_cell, (int32_t[3]){(int32_t)cell[0], (int32_t)cell[1], (int32_t)cell[2]},
           sizeof w->hit_cell);
    memcpy(w->hit_corner, f, sizeof f);
    return true;
}

#endif
