/* Value ranges of blocks and of their footprints, shared by the surface index (which classifies
 * every node's slots once) and the walk (which classifies blocks inside tiles as it meets them).
 * NaN is dropped from every min/max. Private to surface.c and surface_index.c. */
#ifndef HAZE_SURFACE_RANGE_H
#define HAZE_SURFACE_RANGE_H

#include "haze/tree.h"

#include <math.h>

/* min and max inline (the libm calls cost more than the walk around them); NaN is dropped. */
static inline float haze_surface_lesser(float a, float b)
{
    return b < a ? b : a;
}

static inline float haze_surface_greater(float a, float b)
{
    return b > a ? b : a;
}

/* The side of the isovalue a range is on: 1 above, -1 below, 0 straddling (or unordered). */
static inline int haze_surface_side(float lo, float hi, double iso)
{
    if ((double)lo > iso)
        return 1;
    if ((double)hi < iso)
        return -1;
    return 0;
}

/* The value range of the block of edge 2^lg (3, 7 or 12) at origin p: a leaf, node or tile of
 * that size, or a coarser tile or the background around it. */
static inline void haze_surface_block_range(const haze_tree *t, haze_accessor *acc, int lg,
                                            const int64_t p[3], float *lo, float *hi)
{
    for (int a = 0; a < 3; ++a)
        if (p[a] > INT32_MAX || p[a] < INT32_MIN) {
            *lo = *hi = t->background;
            return;
        }
    const haze_probe pr = haze_accessor_probe(acc, (int32_t)p[0], (int32_t)p[1], (int32_t)p[2]);
    const int level = lg == HAZE_UPPER_TOTAL ? 3 : (lg == HAZE_LOWER_TOTAL ? 2 : 1);
    if ((int)pr.level >= level) {
        *lo = *hi = pr.value;
    } else if (level == 3) {
        *lo = pr.upper->min;
        *hi = pr.upper->max;
    } else if (level == 2) {
        *lo = pr.lower->min;
        *hi = pr.lower->max;
    } else {
        *lo = pr.leaf->min;
        *hi = pr.leaf->max;
    }
}

/* The range of the values of the block of edge 2^lg (3, 7 or 12) at p that a block across its
 * lower faces reads: those at local coordinate 0 on the axes whose bit is set in axes (bit a for
 * axis a). Exact for a leaf; a node reads its face slots' ranges. */
static inline void haze_surface_face_range(const haze_tree *t, haze_accessor *acc, int lg,
                                           const int64_t p[3], int axes, float *lo, float *hi)
{
    for (int a = 0; a < 3; ++a)
        if (p[a] > INT32_MAX || p[a] < INT32_MIN) {
            *lo = *hi = t->background;
            return;
        }
    const haze_probe pr = haze_accessor_probe(acc, (int32_t)p[0], (int32_t)p[1], (int32_t)p[2]);
    const int level = lg == HAZE_UPPER_TOTAL ? 3 : (lg == HAZE_LOWER_TOTAL ? 2 : 1);
    if ((int)pr.level >= level) {
        *lo = *hi = pr.value;
        return;
    }
    const int dim_log2 = level == 3 ? HAZE_UPPER_LOG2 : (level == 2 ? HAZE_LOWER_LOG2 : 3);
    const int dim = 1 << dim_log2;
    const int nx = axes & 1 ? 1 : dim, ny = axes & 2 ? 1 : dim, nz = axes & 4 ? 1 : dim;
    float l = INFINITY, h = -INFINITY;
    for (int x = 0; x < nx; ++x)
        for (int y = 0; y < ny; ++y)
            for (int z = 0; z < nz; ++z) {
                const uint32_t n =
                    (uint32_t)x << (2 * dim_log2) | (uint32_t)y << dim_log2 | (uint32_t)z;
                float a, b;
                if (level == 1) {
                    a = b = pr.leaf->values[n];
                } else {
                    const uint64_t *cm = level == 3 ? pr.upper->child_mask : pr.lower->child_mask;
                    const haze_slot *s = level == 3 ? &pr.upper->slots[n] : &pr.lower->slots[n];
                    if (!haze_mask_on(cm, n)) {
                        a = b = s->value;
                    } else if (level == 3) {
                        a = t->lowers[s->child].min;
                        b = t->lowers[s->child].max;
                    } else {
                        a = t->leaves[s->child].min;
                        b = t->leaves[s->child].max;
                    }
                }
                l = haze_surface_lesser(l, a);
                h = haze_surface_greater(h, b);
            }
    *lo = l;
    *hi = h;
}

/* The range of what the cells of the block of edge 2^lg at p read, given the block's own range:
 * with the faces of the 7 blocks across its upper faces. */
static inline void haze_surface_face_footprint(const haze_tree *t, haze_accessor *acc, int lg,
                                               const int64_t p[3], float *lo, float *hi)
{
    const int64_t size = (int64_t)1 << lg;
    for (int c = 1; c < 8; ++c) {
        const int64_t q[3] = {p[0] + size * (c & 1), p[1] + size * ((c >> 1) & 1),
                              p[2] + size * (c >> 2)};
        float a, b;
        haze_surface_face_range(t, acc, lg, q, c, &a, &b);
        *lo = haze_surface_lesser(*lo, a);
        *hi = haze_surface_greater(*hi, b);
    }
}

#endif
