/* The cubic along a ray in one cell of the trilinear field, its first root, and the field's
 * gradient in the cell (docs/surfaces.md). surface_cubic.c; private to the surface's files. */
#ifndef HAZE_SURFACE_CUBIC_H
#define HAZE_SURFACE_CUBIC_H

#include <stdbool.h>

static inline double haze_cubic_at(const double c[4], double s)
{
    return ((c[3] * s + c[2]) * s + c[1]) * s + c[0];
}

/* Whether c has a root in [0, len] (haze_cubic_first_root's bracketing without its refinement). */
bool haze_cubic_has_root(const double c[4], double len);

/* The cubic in s = t - ta of the trilinear field minus iso along the ray in the cell whose corners
 * are f (ordered dx*4 + dy*2 + dz), where the ray at ta is at local position a in [0, 1]^3 and
 * moves by d (index space) per unit of t. */
void haze_cell_cubic(const float f[8], double iso, const double a[3], const double d[3],
                     double c[4]);

/* The trilinear field's gradient in index space at local position a of the cell with corners f. */
void haze_cell_gradient(const float f[8], const double a[3], double g[3]);

#endif
