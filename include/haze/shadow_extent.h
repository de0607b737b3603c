/* haze/shadow_extent.h: how far toward a directional light the volume's data reaches.
 *
 * Every shadow ray of a directional light runs along the same direction w (toward the light), so
 * it stays in one column of the plane perpendicular to w. The extent map holds, per cell of that
 * plane, the largest w-coordinate of any point whose trilinear field may be non-zero (the boxes
 * haze_tree_field_regions gives, projected). Beyond that the ray sees no density, so a shadow ray
 * from p needs only [0, reach(p)] instead of walking on to the data box's face. Conservative by
 * construction: a box marks every cell its projection's bounding rectangle touches, with a
 * margin. Built once per render and light; read-only afterwards, so thread-safe. */
#ifndef HAZE_SHADOW_EXTENT_H
#define HAZE_SHADOW_EXTENT_H

#include "haze/status.h"
#include "haze/tree.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct haze_shadow_extent {
    double u[3], v[3], w[3]; /* orthonormal; w points toward the light */
    double u0, v0;           /* plane coordinates of cell (0, 0)'s corner */
    double inv_cell;         /* cells per world unit */
    int nu, nv;
    double *far; /* nu * nv cells: the largest w where the field may be non-zero; -HUGE_VAL when
                  * nothing projects there */
} haze_shadow_extent;

/* Builds the map for light travelling along `direction` (need not be unit) through the tree's
 * field, in world space, with cells of about two voxels (coarser when the map would pass 2^18
 * cells). *out is NULL (and HAZE_OK returned) when the map cannot help: an empty tree, a non-zero
 * background (the field is non-zero wherever nothing is stored), a zero direction. Caller frees
 * with haze_shadow_extent_destroy. */
haze_status haze_shadow_extent_build(const haze_tree *tree, const double direction[3],
                                     haze_shadow_extent **out, haze_error *err);

void haze_shadow_extent_destroy(haze_shadow_extent *e);

/* The distance from world point p along w beyond which the field is 0 on the ray p + t w:
 * HUGE_VAL when p is off the map (no clip), <= 0 when no data lies toward the light in p's
 * column. */
double haze_shadow_extent_reach(const haze_shadow_extent *e, const double p[3]);

#ifdef __cplusplus
}
#endif
#endif
